//! The grid of a 3D scene, shared with the Python front end: the `[grid]` table of a scene
//! with `dimension = 3` (a Lebedev rule, a Gauss–Legendre × azimuth product rule or a node
//! file, a symmetry reduction and the grain-pair density; `docs/sphere.md`,
//! `docs/model.md` §10, beyond the paper), read key by key with errors naming the key, and
//! built into the homogenizer's [`SolidGrid`].

use std::path::{Path, PathBuf};

use gma_homogenizer::{
    DEFAULT_PAIR_DENSITY, SolidGrid, SphereGrid, SphereGridError, SphereReduction,
};
use serde::{Deserialize, Serialize};

use crate::SceneError;
use crate::read::{Section, join};

/// The reduction a 3D grid uses when `reduction` is not given: the antipodal one, exact for
/// every strain since the law is even in `n` (`docs/sphere.md`).
pub const DEFAULT_SPHERE_REDUCTION: SphereReduction = SphereReduction::Antipodal;

/// The Lebedev rule of a 3D scene without a `[grid]` table: the cheapest rule whose largest
/// error over the quantities of `docs/accuracy-3d.md` is at most 1e-4.
pub const DEFAULT_LEBEDEV_POINTS: usize = 590;

/// The keys of a 3D scene's `[grid]` table.
pub const SOLID_GRID_KEYS: [&str; 7] =
    ["kind", "points", "polar", "azimuth", "path", "reduction", "density"];

/// The keys of a 2D scene's `[grid]` table.
pub(crate) const PLANE_GRID_KEYS: [&str; 2] = ["n_theta", "symmetry"];

/// Which quadrature of the sphere (`grid.kind`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum SphereRuleSpec {
    /// `kind = "lebedev", points = N`: a Lebedev rule of one of the offered sizes.
    Lebedev {
        /// Its number of points.
        points: usize,
    },
    /// `kind = "product", polar = N, azimuth = M`: `N` Gauss–Legendre nodes in `cos θ` times
    /// `M` uniform azimuths.
    Product {
        /// Gauss–Legendre nodes in `cos θ`.
        polar: usize,
        /// Uniform azimuths.
        azimuth: usize,
    },
    /// `kind = "file", path = "..."`: a node file (`n1 n2 n3 weight` a line), relative to the
    /// scene file (to the working directory for a scene given as text).
    File {
        /// The file, as resolved by the reader.
        path: PathBuf,
    },
}

/// A 3D scene's grid: the rule, its reduction and the grain-pair density ρ (m⁻¹).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SolidGridSpec {
    /// The quadrature of the sphere.
    #[serde(flatten)]
    pub rule: SphereRuleSpec,
    /// The exact symmetry reduction (default [`DEFAULT_SPHERE_REDUCTION`]).
    pub reduction: SphereReduction,
    /// The grain-pair density ρ (m⁻¹; default [`DEFAULT_PAIR_DENSITY`] = 1/t of the paper's
    /// specimen, with which the 3D model on a great circle is the paper's).
    pub density: f64,
}

impl Default for SolidGridSpec {
    /// The grid of a 3D scene (or material) that gives none: Lebedev
    /// [`DEFAULT_LEBEDEV_POINTS`], [`DEFAULT_SPHERE_REDUCTION`], [`DEFAULT_PAIR_DENSITY`].
    fn default() -> Self {
        Self {
            rule: SphereRuleSpec::Lebedev { points: DEFAULT_LEBEDEV_POINTS },
            reduction: DEFAULT_SPHERE_REDUCTION,
            density: DEFAULT_PAIR_DENSITY,
        }
    }
}

const KINDS: [&str; 3] = ["lebedev", "product", "file"];

/// The keys each kind takes besides `kind`, `reduction` and `density`.
fn rule_keys(kind: &str) -> &'static [&'static str] {
    match kind {
        "lebedev" => &["points"],
        "product" => &["polar", "azimuth"],
        _ => &["path"],
    }
}

impl SolidGridSpec {
    /// Reads a 3D `[grid]` table (`path` is the table's key in messages, `"grid"` in a scene).
    /// A `path` is kept as written; [`SolidGridSpec::resolve`] makes it relative to a
    /// directory.
    ///
    /// # Errors
    /// [`SceneError`] naming the key: an unknown key (the 2D keys `n_theta` and `symmetry`
    /// with the reason), a key of another kind, a missing or unknown kind, a bad count,
    /// reduction or density.
    pub fn from_table(table: &toml::Table, path: &str) -> Result<Self, SceneError> {
        let s = Section::new(path, table);
        for key in PLANE_GRID_KEYS {
            if s.has(key) {
                return Err(SceneError::Invalid {
                    key: join(path, key),
                    value: table[key].to_string(),
                    expected: format!(
                        "no {key} in a 3D grid: it is the circle's ({}); the sphere's grid is \
                         kind = \"lebedev\" (points), \"product\" (polar, azimuth) or \"file\" \
                         (path), with reduction and density",
                        if key == "n_theta" { "N_θ" } else { "its reduction" }
                    ),
                });
            }
        }
        s.only(&SOLID_GRID_KEYS)?;
        let kind = s.choice("kind", &KINDS)?.ok_or_else(|| SceneError::Missing {
            key: join(path, "kind"),
            expected: "one of \"lebedev\", \"product\", \"file\": the quadrature of the sphere \
                       (docs/sphere.md)"
                .into(),
        })?;
        let own = rule_keys(kind);
        for key in ["points", "polar", "azimuth", "path"] {
            if s.has(key) && !own.contains(&key) {
                return Err(SceneError::Invalid {
                    key: join(path, key),
                    value: table[key].to_string(),
                    expected: format!(
                        "no {key} with kind = \"{kind}\", which takes {}",
                        own.join(", ")
                    ),
                });
            }
        }
        let count = |key: &str, what: &str| {
            s.usize(key, what)?.ok_or_else(|| SceneError::Missing {
                key: join(path, key),
                expected: format!("an integer: {what}"),
            })
        };
        let rule = match kind {
            "lebedev" => SphereRuleSpec::Lebedev {
                points: count("points", "the Lebedev rule's number of points, e.g. 302")?,
            },
            "product" => SphereRuleSpec::Product {
                polar: count("polar", "Gauss–Legendre nodes in cos θ, ≥ 1")?,
                azimuth: count("azimuth", "uniform azimuths, ≥ 1")?,
            },
            _ => SphereRuleSpec::File {
                path: PathBuf::from(s.str("path", "a node file")?.ok_or_else(|| {
                    SceneError::Missing {
                        key: join(path, "path"),
                        expected: "a string: a node file of lines `n1 n2 n3 weight`, relative \
                                   to the scene file"
                            .into(),
                    }
                })?),
            },
        };
        let reduction = match s.choice("reduction", &["full", "antipodal", "octant"])? {
            None => DEFAULT_SPHERE_REDUCTION,
            Some("full") => SphereReduction::Full,
            Some("antipodal") => SphereReduction::Antipodal,
            _ => SphereReduction::Octant,
        };
        let density = s
            .f64("density", "the grain-pair density ρ in 1/m, > 0")?
            .unwrap_or(DEFAULT_PAIR_DENSITY);
        if density <= 0.0 {
            return Err(SceneError::Invalid {
                key: join(path, "density"),
                value: density.to_string(),
                expected: "a grain-pair density ρ > 0 (1/m)".into(),
            });
        }
        Ok(Self { rule, reduction, density })
    }

    /// The same grid with a relative node-file path made relative to `dir`.
    pub fn resolve(mut self, dir: &Path) -> Self {
        if let SphereRuleSpec::File { path } = &mut self.rule {
            if path.is_relative() {
                *path = dir.join(&*path);
            }
        }
        self
    }

    /// The quadrature of the sphere (reading the node file of `kind = "file"`).
    ///
    /// # Errors
    /// [`SceneError::Io`] for a node file that cannot be read; [`SceneError::Invalid`] naming
    /// `grid.points` (with the nearest offered Lebedev sizes), `grid.polar`, `grid.azimuth`,
    /// `grid.path` (with the line at fault) or `grid.reduction`.
    pub fn sphere(&self, table: &str) -> Result<SphereGrid, SceneError> {
        let invalid = |key: &str, value: String, e: SphereGridError| SceneError::Invalid {
            key: join(table, key),
            value,
            expected: e.to_string(),
        };
        match &self.rule {
            SphereRuleSpec::Lebedev { points } => SphereGrid::lebedev(*points, self.reduction)
                .map_err(|e| match e {
                    SphereGridError::UnknownLebedevSize { .. }
                    | SphereGridError::NegativeLebedevWeights { .. } => {
                        let m = e.to_string();
                        let prefix = format!("lebedev points = {points}: ");
                        SceneError::Invalid {
                            key: join(table, "points"),
                            value: points.to_string(),
                            expected: format!(
                                "a size with a Lebedev rule ({})",
                                m.strip_prefix(&prefix).unwrap_or(&m)
                            ),
                        }
                    }
                    e => invalid("reduction", format!("\"{}\"", reduction_name(self.reduction)), e),
                }),
            SphereRuleSpec::Product { polar, azimuth } => {
                SphereGrid::product(*polar, *azimuth, self.reduction).map_err(|e| match e {
                    SphereGridError::ProductZero { field: "polar" }
                    | SphereGridError::ProductPolarTooLarge { .. } => {
                        invalid("polar", polar.to_string(), e)
                    }
                    SphereGridError::OddAzimuthal { .. } => {
                        invalid("reduction", format!("\"{}\"", reduction_name(self.reduction)), e)
                    }
                    e => invalid("azimuth", azimuth.to_string(), e),
                })
            }
            SphereRuleSpec::File { path } => {
                let shown = format!("\"{}\"", path.display());
                let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
                    path: path.display().to_string(),
                    message: format!("{e} (the node file of {})", join(table, "path")),
                })?;
                let nodes = SphereGrid::parse_nodes(&text).map_err(|e| SceneError::Invalid {
                    key: join(table, "path"),
                    value: shown.clone(),
                    expected: format!("a node file of lines `n1 n2 n3 weight`; at {e}"),
                })?;
                SphereGrid::from_nodes(nodes, self.reduction).map_err(|e| {
                    invalid("reduction", format!("\"{}\"", reduction_name(self.reduction)), e)
                })
            }
        }
    }

    /// The grid with its density, as the homogenizer sums it.
    ///
    /// # Errors
    /// As [`SolidGridSpec::sphere`].
    pub fn build(&self, table: &str) -> Result<SolidGrid, SceneError> {
        SolidGrid::new(self.sphere(table)?, self.density).map_err(|e| SceneError::Invalid {
            key: join(table, "density"),
            value: self.density.to_string(),
            expected: e.to_string(),
        })
    }
}

/// A scene's dimension (`dimension = 2 | 3`): the plane of the paper, or space with its grid
/// of the sphere.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Dimension {
    /// `dimension = 2` (the default): the paper's plane model on a grid of the circle.
    Plane,
    /// `dimension = 3`: the model in space (`docs/model.md` §10) on a grid of the sphere.
    Space(SolidGridSpec),
}

impl Dimension {
    /// 2 or 3.
    pub fn number(&self) -> usize {
        match self {
            Self::Plane => 2,
            Self::Space(_) => 3,
        }
    }
}

/// The keys of a 2D `[geometry]` table that have no meaning in space (the pseudo-thickness
/// turns the plane stress into a 3D one; in space the stress is in Pa already).
const PLANE_GEOMETRY_KEYS: [&str; 2] = ["radius", "thickness"];

/// Reads `dimension` and the dimension's grid, refusing the keys of the other dimension with
/// the reason. `dir` is the directory a node file is relative to (none: the working
/// directory).
pub(crate) fn read_dimension(
    root: &Section,
    grid: &Section,
    geometry: &Section,
    dir: Option<&Path>,
) -> Result<Dimension, SceneError> {
    let number = root.usize("dimension", "2 (the plane) or 3 (space)")?.unwrap_or(2);
    match number {
        2 => {
            for key in SOLID_GRID_KEYS {
                if grid.has(key) && !PLANE_GRID_KEYS.contains(&key) {
                    return Err(SceneError::Invalid {
                        key: join(grid.path, key),
                        value: "given in a 2D scene".into(),
                        expected: format!(
                            "no {key} here: it describes a grid of the sphere, which needs \
                             dimension = 3; a 2D grid has n_theta and symmetry"
                        ),
                    });
                }
            }
            Ok(Dimension::Plane)
        }
        3 => {
            for key in PLANE_GEOMETRY_KEYS {
                if geometry.has(key) {
                    return Err(SceneError::Invalid {
                        key: join(geometry.path, key),
                        value: "given in a 3D scene".into(),
                        expected: format!(
                            "no {key} with dimension = 3: the pseudo-thickness turns the \
                             plane's stress (N/m) into a 3D one; in space the stress is in Pa"
                        ),
                    });
                }
            }
            let mut spec = match root.table("grid")? {
                Some(table) => SolidGridSpec::from_table(table, "grid")?,
                None => SolidGridSpec::default(),
            };
            if let Some(dir) = dir {
                spec = spec.resolve(dir);
            }
            spec.build("grid")?;
            Ok(Dimension::Space(spec))
        }
        n => Err(SceneError::Invalid {
            key: "dimension".into(),
            value: n.to_string(),
            expected: "2 (the plane, the paper's model) or 3 (space, docs/model.md §10)".into(),
        }),
    }
}

/// The scene's name of a reduction.
pub fn reduction_name(r: SphereReduction) -> &'static str {
    match r {
        SphereReduction::Full => "full",
        SphereReduction::Antipodal => "antipodal",
        SphereReduction::Octant => "octant",
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read(text: &str) -> Result<SolidGridSpec, SceneError> {
        SolidGridSpec::from_table(&text.parse().unwrap(), "grid")
    }

    #[test]
    fn every_kind_reads_with_the_defaults_and_builds() {
        let g = read("kind = \"lebedev\"\npoints = 302").unwrap();
        assert_eq!(g.rule, SphereRuleSpec::Lebedev { points: 302 });
        assert_eq!((g.reduction, g.density), (SphereReduction::Antipodal, DEFAULT_PAIR_DENSITY));
        let built = g.build("grid").unwrap();
        assert_eq!(built.sphere().full_len(), 302);
        assert_eq!(built.sphere().len(), 151, "antipodal: one node per pair");
        let g =
            read("kind = \"product\"\npolar = 4\nazimuth = 8\nreduction = \"full\"\ndensity = 5")
                .unwrap();
        assert_eq!(g.rule, SphereRuleSpec::Product { polar: 4, azimuth: 8 });
        let built = g.build("grid").unwrap();
        assert_eq!((built.sphere().len(), built.density()), (32, 5.0));
    }

    #[test]
    fn bad_tables_are_refused_naming_the_key() {
        let msg = |t: &str| read(t).unwrap_err().to_string();
        let m = msg("kind = \"lebedev\"\npoints = 302\nn_theta = 360");
        assert!(m.starts_with("`grid.n_theta` = 360: expected no n_theta in a 3D grid"), "{m}");
        let m = msg("kind = \"lebedeb\"\npoints = 302");
        assert!(m.contains("`grid.kind`") && m.contains("did you mean \"lebedev\""), "{m}");
        let m = msg("kind = \"lebedev\"\npoints = 302\npolr = 3");
        assert!(m.contains("unknown key `grid.polr`") && m.contains("`grid.polar`"), "{m}");
        let m = msg("kind = \"lebedev\"\npolar = 3");
        assert!(m.contains("`grid.polar` = 3: expected no polar with kind = \"lebedev\""), "{m}");
        let m = msg("points = 302");
        assert!(m.starts_with("missing required key `grid.kind`"), "{m}");
        let m = msg("kind = \"product\"\npolar = 3");
        assert!(m.starts_with("missing required key `grid.azimuth`"), "{m}");
        let m = msg("kind = \"lebedev\"\npoints = 302\nreduction = \"quadrant\"");
        assert!(m.contains("`grid.reduction`") && m.contains("\"octant\""), "{m}");
        let m = msg("kind = \"lebedev\"\npoints = 302\ndensity = 0");
        assert!(m.starts_with("`grid.density` = 0"), "{m}");
        let build = |t: &str| read(t).unwrap().build("grid").unwrap_err().to_string();
        let m = build("kind = \"lebedev\"\npoints = 300");
        assert!(
            m.starts_with("`grid.points` = 300") && m.contains("nearest 194 below and 302 above"),
            "{m}"
        );
        let m = build("kind = \"product\"\npolar = 3\nazimuth = 7");
        assert!(m.starts_with("`grid.reduction` = \"antipodal\""), "{m}");
    }

    #[test]
    fn a_node_file_is_read_relative_to_its_directory_and_errors_name_the_line() {
        let dir = std::env::temp_dir().join(format!("gma-scene-grid-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let w = std::f64::consts::TAU / 3.0;
        std::fs::write(
            dir.join("six.txt"),
            format!("# the octahedron\n1 0 0 {w}\n-1 0 0 {w}\n0 1 0 {w}\n0 -1 0 {w}\n0 0 1 {w}\n0 0 -1 {w}\n"),
        )
        .unwrap();
        std::fs::write(dir.join("bad.txt"), "1 0 0 1\n0 1 0\n").unwrap();
        let g = read("kind = \"file\"\npath = \"six.txt\"").unwrap().resolve(&dir);
        let built = g.build("grid").unwrap();
        assert_eq!(built.sphere().len(), 3, "antipodal pairs of the octahedron");
        let m = read("kind = \"file\"\npath = \"bad.txt\"")
            .unwrap()
            .resolve(&dir)
            .build("grid")
            .unwrap_err()
            .to_string();
        assert!(m.contains("`grid.path`") && m.contains("line 2"), "{m}");
        let m = read("kind = \"file\"\npath = \"none.txt\"")
            .unwrap()
            .resolve(&dir)
            .build("grid")
            .unwrap_err()
            .to_string();
        assert!(m.contains("none.txt") && m.contains("grid.path"), "{m}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
