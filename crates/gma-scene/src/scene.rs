//! The scene file: its types, how it is read from TOML, and the checks that a scene is
//! physical and well-posed before anything runs (`docs/scenes.md` documents every key).

use std::path::Path;

use gma_homogenizer::{
    Grid, Material, MaterialSpec, OrientationGrid, Parallelism, Reduction, SolidGrid, build,
};
use gma_law::{EffectFlags, LawError, Param, Params, Specimen};
use gma_solver::{
    Control, Geometry, MixedStage, PAPER_RADIUS, PAPER_SIDE, PathStage, SolidStage, Stage,
    StageKind, Stop, initial_void_ratio,
};
use serde::Serialize;

use crate::SceneError;
use crate::grid::{Dimension, read_dimension};
use crate::read::{Section, join};
use crate::solid::{read_max_step, read_solid_stage, strain_target};

/// The default number of grain-pair directions `N_θ` (`docs/model.md` §4).
pub const DEFAULT_N_THETA: usize = 360;
/// The default largest strain increment per step, set by the accuracy study
/// (`docs/accuracy.md`): on the paper's two-cycle protocol at N_θ = 360 a step of 1e-3 keeps
/// every quantity within 1e-5 of the reference (the step is a matter of output resolution,
/// 100 points per 0.1 of strain; N_θ is what buys accuracy) at a tenth of the cost of 1e-4.
pub const DEFAULT_MAX_STEP: f64 = 1e-3;
/// The largest `N_θ` a scene accepts (2²⁰ directions on the full circle).
pub const MAX_N_THETA: usize = 1 << 20;
/// The largest iteration cap of a KKT solve a scene accepts.
pub const MAX_ITERATIONS: usize = 10_000;

/// Which symmetry reduction of the orientation grid a scene asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Symmetry {
    /// The best reduction the loading allows: the quadrant while `G12 = 0` throughout, else
    /// the antipodal one.
    Auto,
    /// No reduction: every one of the `N_θ` directions is computed.
    None,
    /// The antipodal reduction (`c ≡ −c`), exact for every loading.
    Antipodal,
    /// The quadrant reduction; needs `N_θ` divisible by 4 and `G12 = 0` throughout.
    Quadrant,
}

/// A per-direction field that a polar output can ask for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Field {
    /// The elastic energy `U` of the direction (Eqn. 20; J/m², before the quadrature weight).
    #[serde(rename = "U")]
    U,
    /// Normal damage `D_η`.
    #[serde(rename = "D_eta")]
    DEta,
    /// Tangential damage `D_τ`.
    #[serde(rename = "D_tau")]
    DTau,
    /// Compression plastic variable `λ_c` (m).
    #[serde(rename = "lambda_c")]
    LambdaC,
    /// Tension plastic variable `λ_t` (m).
    #[serde(rename = "lambda_t")]
    LambdaT,
}

impl Field {
    /// Every field, in the order of the polar CSV columns.
    pub const ALL: [Field; 5] =
        [Field::U, Field::DEta, Field::DTau, Field::LambdaC, Field::LambdaT];

    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            Field::U => "U",
            Field::DEta => "D_eta",
            Field::DTau => "D_tau",
            Field::LambdaC => "lambda_c",
            Field::LambdaT => "lambda_t",
        }
    }

    /// The CSV column name, with its unit.
    pub fn column(self) -> &'static str {
        match self {
            Field::U => "U_J_per_m2",
            Field::DEta => "D_eta",
            Field::DTau => "D_tau",
            Field::LambdaC => "lambda_c_m",
            Field::LambdaT => "lambda_t_m",
        }
    }
}

/// What a run writes.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Output {
    /// Write the history CSV (one row per converged step).
    pub history: bool,
    /// Draw figures (SVG and PNG).
    pub plots: bool,
    /// Polar snapshots, if any are asked for.
    pub polar: Option<PolarOutput>,
}

/// Which per-direction snapshots a run keeps.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolarOutput {
    /// Vertical strains `G` at which piston-driven stages take a snapshot.
    pub strains: Vec<f64>,
    /// Fractions of each mixed stage at which it takes a snapshot.
    pub fractions: Vec<f64>,
    /// The fields written.
    pub fields: Vec<Field>,
}

/// Solver settings of a scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SolverSettings {
    /// The iteration cap of each scalar KKT solve ([`gma_law::GmaLaw::with_max_iterations`]).
    pub max_iterations: usize,
    /// How many times a failing step is halved before the run gives up.
    pub max_cuts: usize,
}

/// A validated scene: everything a run needs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Scene {
    /// The scene's name (used for output names).
    pub name: String,
    /// A free description.
    pub description: Option<String>,
    /// The dimension (`dimension = 2 | 3`); in space, the grid of the sphere (`[grid]`).
    pub dimension: Dimension,
    /// The preset the material started from, if any.
    pub preset: Option<Specimen>,
    /// The law parameters after overrides.
    pub params: Params,
    /// The specimen geometry and initial void ratio.
    pub geometry: Geometry,
    /// Full-circle number of directions `N_θ` (2D; the default in a 3D scene).
    pub n_theta: usize,
    /// The requested symmetry.
    pub symmetry: Symmetry,
    /// The effects that are on.
    pub effects: EffectFlags,
    /// Solver settings.
    pub solver: SolverSettings,
    /// The loading program of a plane scene, in order (empty in space).
    pub stages: Vec<MixedStage>,
    /// The loading program of a scene in space, in order (empty in the plane; may be empty
    /// for a scene that only describes a material).
    pub solid_stages: Vec<SolidStage>,
    /// What to write.
    pub output: Output,
}

impl Scene {
    /// Whether every stage keeps `G12 = 0`, so that the quadrant reduction is exact.
    pub fn plane_symmetric(&self) -> bool {
        self.stages.iter().all(|s| match s {
            MixedStage::Oedometric(_) => true,
            MixedStage::Path(p) => p.controls[2] == Control::Strain(0.0),
        })
    }

    /// Whether every stage is piston-driven (the run then uses
    /// [`gma_solver::MaterialPoint`] itself).
    pub fn oedometric_only(&self) -> bool {
        self.stages.iter().all(|s| matches!(s, MixedStage::Oedometric(_)))
    }

    /// The orientation grid the scene runs on.
    ///
    /// # Errors
    /// [`SceneError::Invalid`] for a count or forced symmetry the grid cannot have, or for a
    /// 3D scene (naming `dimension`).
    pub fn grid(&self) -> Result<OrientationGrid, SceneError> {
        if let Dimension::Space(_) = self.dimension {
            return Err(SceneError::Invalid {
                key: "dimension".into(),
                value: "3".into(),
                expected: "2 here: a 3D scene has a grid of the sphere (Scene::solid_grid)".into(),
            });
        }
        let reduction = match self.symmetry {
            Symmetry::Auto => OrientationGrid::best_reduction(self.n_theta, self.plane_symmetric()),
            Symmetry::None => Reduction::Full,
            Symmetry::Antipodal => Reduction::Antipodal,
            Symmetry::Quadrant => Reduction::Quadrant,
        };
        OrientationGrid::new(self.n_theta, reduction).map_err(|e| SceneError::Invalid {
            key: "grid.n_theta".into(),
            value: self.n_theta.to_string(),
            expected: e.to_string(),
        })
    }

    /// The scene's material: its law with the effects it asks for, on its grid, built by the
    /// one factory ([`gma_homogenizer::build`]).
    ///
    /// # Errors
    /// [`SceneError::Invalid`] naming `grid.n_theta` or the `material.` parameter at fault.
    pub fn material(&self) -> Result<Box<dyn Material>, SceneError> {
        self.material_on(self.grid()?)
    }

    /// The scene's law and effects on `grid` of either dimension.
    fn material_on<G: Grid>(&self, grid: G) -> Result<Box<dyn Material<G>>, SceneError> {
        let mut spec = MaterialSpec::new(self.params, grid);
        spec.effects = self.effects;
        spec.max_iterations = self.solver.max_iterations;
        spec.parallelism = Parallelism::Rayon;
        build(&spec).map_err(material_error)
    }

    /// The grid of the sphere of a 3D scene, with its density (a node file read again).
    ///
    /// # Errors
    /// [`SceneError::Invalid`] naming `dimension` for a 2D scene, or the `grid.` key at fault.
    pub fn solid_grid(&self) -> Result<SolidGrid, SceneError> {
        match &self.dimension {
            Dimension::Space(g) => g.build("grid"),
            Dimension::Plane => Err(SceneError::Invalid {
                key: "dimension".into(),
                value: "2".into(),
                expected: "3: a 2D scene has no grid of the sphere".into(),
            }),
        }
    }

    /// The material of a 3D scene: its law with its effects on its grid of the sphere, built
    /// by the one factory ([`gma_homogenizer::build`]).
    ///
    /// # Errors
    /// As [`Scene::solid_grid`], and [`SceneError::Invalid`] naming the `material.`
    /// parameter at fault.
    pub fn solid_material(&self) -> Result<Box<dyn Material<SolidGrid>>, SceneError> {
        self.material_on(self.solid_grid()?)
    }

    /// Reads and validates a scene from TOML text; a 3D grid's node file is relative to the
    /// working directory.
    ///
    /// # Errors
    /// A [`SceneError`] naming the key, the value and what was expected.
    pub fn from_toml(text: &str) -> Result<Self, SceneError> {
        Self::read(text, None)
    }

    /// Reads and validates the text of a scene file in `dir`: a 3D grid's node file is
    /// relative to it.
    ///
    /// # Errors
    /// As [`Scene::from_toml`].
    pub fn from_toml_in(text: &str, dir: &Path) -> Result<Self, SceneError> {
        Self::read(text, Some(dir))
    }

    fn read(text: &str, dir: Option<&Path>) -> Result<Self, SceneError> {
        let table: toml::Table = text
            .parse()
            .map_err(|e: toml::de::Error| SceneError::Syntax { message: e.to_string() })?;
        let root = Section::new("", &table);
        root.only(&[
            "name",
            "description",
            "dimension",
            "material",
            "geometry",
            "grid",
            "effects",
            "solver",
            "stage",
            "output",
        ])?;
        let name = root
            .str("name", "the scene's name")?
            .ok_or_else(|| SceneError::Missing { key: "name".into(), expected: "a string".into() })?
            .to_owned();
        if name.is_empty() || name.contains(['/', '\\']) {
            return Err(SceneError::Invalid {
                key: "name".into(),
                value: format!("\"{name}\""),
                expected: "a non-empty name without path separators".into(),
            });
        }
        let description = root.str("description", "free text")?.map(str::to_owned);

        let empty = toml::Table::new();
        let material = Section::new("material", root.table("material")?.unwrap_or(&empty));
        let (preset, params, e0) = read_material(&material, root.has("material"))?;

        let geometry_t = Section::new("geometry", root.table("geometry")?.unwrap_or(&empty));
        geometry_t.only(&["side", "radius", "thickness"])?;
        let grid = Section::new("grid", root.table("grid")?.unwrap_or(&empty));
        let dimension = read_dimension(&root, &grid, &geometry_t, dir)?;
        let side = geometry_t.f64("side", "the specimen side S in m")?.unwrap_or(PAPER_SIDE);
        positive(&geometry_t, "side", side, "a length > 0 (m)")?;
        let thickness = match (geometry_t.f64("radius", "m")?, geometry_t.f64("thickness", "m")?) {
            (Some(_), Some(_)) => {
                return Err(SceneError::Invalid {
                    key: "geometry.thickness".into(),
                    value: "given together with geometry.radius".into(),
                    expected: "either radius or thickness, not both".into(),
                });
            }
            (Some(r), None) => {
                positive(&geometry_t, "radius", r, "a radius > 0 (m)")?;
                (std::f64::consts::PI * r * r).sqrt()
            }
            (None, Some(t)) => {
                positive(&geometry_t, "thickness", t, "a thickness > 0 (m)")?;
                t
            }
            (None, None) => (std::f64::consts::PI * PAPER_RADIUS * PAPER_RADIUS).sqrt(),
        };
        let geometry = Geometry {
            side,
            thickness,
            initial_void_ratio: e0.unwrap_or_else(|| initial_void_ratio(&params)),
        };

        let (n_theta, symmetry) = if dimension.number() == 3 {
            (DEFAULT_N_THETA, Symmetry::Auto)
        } else {
            grid.only(&["n_theta", "symmetry"])?;
            let n_theta = grid
                .usize("n_theta", "the number of directions N_θ ≥ 4")?
                .unwrap_or(DEFAULT_N_THETA);
            if !(4..=MAX_N_THETA).contains(&n_theta) {
                return Err(SceneError::Invalid {
                    key: "grid.n_theta".into(),
                    value: n_theta.to_string(),
                    expected: format!(
                        "between 4 and {MAX_N_THETA} directions (the accuracy study's finest \
                         reference is 131072)"
                    ),
                });
            }
            let symmetry =
                match grid.choice("symmetry", &["auto", "none", "antipodal", "quadrant"])? {
                    None | Some("auto") => Symmetry::Auto,
                    Some("none") => Symmetry::None,
                    Some("antipodal") => Symmetry::Antipodal,
                    _ => Symmetry::Quadrant,
                };
            (n_theta, symmetry)
        };

        let effects =
            read_effects(&Section::new("effects", root.table("effects")?.unwrap_or(&empty)))?;

        let solver_t = Section::new("solver", root.table("solver")?.unwrap_or(&empty));
        solver_t.only(&["max_iterations", "max_cuts"])?;
        let max_iterations = solver_t
            .usize("max_iterations", "iterations per scalar KKT solve, ≥ 1")?
            .unwrap_or(gma_law::DEFAULT_MAX_ITERATIONS);
        if !(1..=MAX_ITERATIONS).contains(&max_iterations) {
            return Err(SceneError::Invalid {
                key: "solver.max_iterations".into(),
                value: max_iterations.to_string(),
                expected: format!(
                    "between 1 and {MAX_ITERATIONS} iterations (a bracketed solve reaches \
                     round-off in about 100)"
                ),
            });
        }
        let max_cuts = solver_t
            .usize("max_cuts", "step halvings before giving up")?
            .unwrap_or(gma_solver::DEFAULT_MAX_CUTS);
        if max_cuts > 60 {
            return Err(SceneError::Invalid {
                key: "solver.max_cuts".into(),
                value: max_cuts.to_string(),
                expected: "at most 60 halvings (beyond, steps fall below round-off)".into(),
            });
        }

        let output_t = Section::new("output", root.table("output")?.unwrap_or(&empty));
        let output = read_output(&output_t)?;

        // In space the stages are read by `solid.rs`; a scene without stages describes a
        // material only (for gma.Batch and gma.Material.from_scene).
        let mut solid_stages = Vec::new();
        if dimension.number() == 3 {
            if output.polar.is_some() {
                return Err(SceneError::Invalid {
                    key: "output.polar".into(),
                    value: "given in a 3D scene".into(),
                    expected: "no polar snapshots with dimension = 3: they are curves over the \
                               circle's θ"
                        .into(),
                });
            }
            for (i, t) in root.tables("stage")?.unwrap_or_default().iter().enumerate() {
                let path = format!("stage[{i}]");
                solid_stages.push(read_solid_stage(&Section::new(&path, t))?);
            }
        }
        let stage_tables =
            if dimension.number() == 3 { Some(Vec::new()) } else { root.tables("stage")? };
        let stage_tables = stage_tables.ok_or_else(|| SceneError::Missing {
            key: "stage".into(),
            expected: "at least one [[stage]] section".into(),
        })?;
        if stage_tables.is_empty() && dimension.number() == 2 {
            return Err(SceneError::Missing {
                key: "stage".into(),
                expected: "at least one [[stage]] section".into(),
            });
        }
        let mut stages = Vec::new();
        let mut g_known = Some(0.0);
        for (i, t) in stage_tables.iter().enumerate() {
            let path = format!("stage[{i}]");
            let stage =
                read_stage(&Section::new(&path, t), &output, &mut g_known, geometry.thickness)?;
            stages.push(stage);
        }

        let scene = Scene {
            name,
            description,
            dimension,
            preset,
            params,
            geometry,
            n_theta,
            symmetry,
            effects,
            solver: SolverSettings { max_iterations, max_cuts },
            stages,
            solid_stages,
            output,
        };
        if scene.dimension.number() == 3 {
            return Ok(scene);
        }
        if scene.symmetry == Symmetry::Quadrant {
            if n_theta % 4 != 0 {
                return Err(SceneError::Invalid {
                    key: "grid.n_theta".into(),
                    value: n_theta.to_string(),
                    expected: "a multiple of 4, as grid.symmetry = \"quadrant\" needs".into(),
                });
            }
            if !scene.plane_symmetric() {
                return Err(SceneError::Invalid {
                    key: "grid.symmetry".into(),
                    value: "\"quadrant\"".into(),
                    expected: "\"auto\" or \"antipodal\": a stage does not keep G12 = 0".into(),
                });
            }
        }
        if scene.symmetry == Symmetry::Antipodal && n_theta % 2 != 0 {
            return Err(SceneError::Invalid {
                key: "grid.n_theta".into(),
                value: n_theta.to_string(),
                expected: "an even number, as grid.symmetry = \"antipodal\" needs".into(),
            });
        }
        scene.grid()?;
        Ok(scene)
    }
}

/// A factory error as the scene's key.
fn material_error(e: LawError) -> SceneError {
    match e {
        LawError::InvalidParameter { name, value, expected } => SceneError::Invalid {
            key: format!("material.{name}"),
            value: value.to_string(),
            expected: expected.to_owned(),
        },
        other => SceneError::Invalid {
            key: "material".into(),
            value: String::new(),
            expected: other.to_string(),
        },
    }
}

fn positive(s: &Section, key: &str, v: f64, expected: &str) -> Result<(), SceneError> {
    if v > 0.0 {
        Ok(())
    } else {
        Err(SceneError::Invalid {
            key: join(s.path, key),
            value: v.to_string(),
            expected: expected.into(),
        })
    }
}

/// The preset names, for messages.
fn preset_names() -> Vec<&'static str> {
    Specimen::ALL.iter().map(|s| s.name()).collect()
}

fn read_material(
    m: &Section,
    present: bool,
) -> Result<(Option<Specimen>, Params, Option<f64>), SceneError> {
    let names: Vec<&str> = Param::ALL.iter().map(|p| p.name()).collect();
    let mut valid = names.clone();
    valid.extend(["preset", "scale_with_k_c", "initial_void_ratio"]);
    m.only(&valid)?;
    let presets = preset_names();
    let preset = match m.choice("preset", &presets)? {
        Some(name) => Specimen::from_name(name),
        None => None,
    };
    let mut values =
        preset.map(|s| s.params()).unwrap_or_else(|| Params::table1(gma_law::TOYOURA_K_C));
    // The fit's k_c scaling (`FitConfig::with_k_c_scaling`): every parameter that Table 1
    // makes proportional to k_c follows a given k_c (`Params::scaled_to_k_c`); parameters
    // given explicitly still override.
    if m.bool("scale_with_k_c")? == Some(true) {
        if preset.is_none() {
            return Err(SceneError::Invalid {
                key: join(m.path, "scale_with_k_c"),
                value: "true".into(),
                expected: format!(
                    "a preset to scale from (material.preset = one of {})",
                    presets.join(", ")
                ),
            });
        }
        if let Some(k_c) = m.f64("k_c", "k_c in J/m⁴")? {
            if k_c <= 0.0 {
                return Err(SceneError::Invalid {
                    key: join(m.path, "k_c"),
                    value: k_c.to_string(),
                    expected: "k_c > 0 (the preset's parameters are scaled by it)".into(),
                });
            }
            values = values.scaled_to_k_c(k_c);
        }
    }
    for param in Param::ALL {
        let (name, unit) = (param.name(), param.unit());
        match m.f64(name, &format!("{name} in {unit}"))? {
            Some(v) => param.set(&mut values, v),
            None if preset.is_none() && !param.has_default() => {
                return Err(SceneError::Missing {
                    key: join(m.path, name),
                    expected: if present {
                        format!(
                            "a number in {unit}, or material.preset = one of {}",
                            presets.join(", ")
                        )
                    } else {
                        format!("a [material] section with preset = one of {}", presets.join(", "))
                    },
                });
            }
            None => {}
        }
    }
    values.validate().map_err(|e| match e {
        LawError::InvalidParameter { name, value, expected } => SceneError::Invalid {
            key: join(m.path, name),
            value: value.to_string(),
            expected: expected.to_owned(),
        },
        other => SceneError::Invalid {
            key: m.path.to_owned(),
            value: String::new(),
            expected: other.to_string(),
        },
    })?;
    let e0 = m.f64("initial_void_ratio", "e₀ ≥ 0")?;
    if let Some(e0) = e0 {
        if e0 < 0.0 {
            return Err(SceneError::Invalid {
                key: "material.initial_void_ratio".into(),
                value: e0.to_string(),
                expected: "a void ratio ≥ 0".into(),
            });
        }
    }
    Ok((preset, values, e0))
}

fn read_effects(e: &Section) -> Result<EffectFlags, SceneError> {
    e.only(&EffectFlags::NAMES)?;
    let mut flags = EffectFlags::default();
    for (i, name) in EffectFlags::NAMES.into_iter().enumerate() {
        if let Some(on) = e.bool(name)? {
            flags.set(i, on);
        }
    }
    Ok(flags)
}

fn read_output(o: &Section) -> Result<Output, SceneError> {
    o.only(&["history", "plots", "polar"])?;
    let history = o.bool("history")?.unwrap_or(true);
    let plots = o.bool("plots")?.unwrap_or(true);
    let polar = match o.table("polar")? {
        None => None,
        Some(t) => {
            let p = Section::new("output.polar", t);
            p.only(&["strains", "fractions", "fields"])?;
            let strains = p.f64_array("strains", "vertical strains G < 0.5")?.unwrap_or_default();
            for (i, &g) in strains.iter().enumerate() {
                if g >= 0.5 {
                    return Err(SceneError::Invalid {
                        key: format!("output.polar.strains[{i}]"),
                        value: g.to_string(),
                        expected: "a vertical strain G < 0.5 (G ≥ ½ is not a deformation)".into(),
                    });
                }
            }
            let fractions = p
                .f64_array("fractions", "fractions of a mixed stage in (0, 1]")?
                .unwrap_or_default();
            for (i, &f) in fractions.iter().enumerate() {
                if !(f > 0.0 && f <= 1.0) {
                    return Err(SceneError::Invalid {
                        key: format!("output.polar.fractions[{i}]"),
                        value: f.to_string(),
                        expected: "a fraction of the stage in (0, 1]".into(),
                    });
                }
            }
            let names: Vec<&str> = Field::ALL.iter().map(|f| f.name()).collect();
            let fields = match p.str_array("fields", "U, D_eta, D_tau, lambda_c, lambda_t")? {
                None => Field::ALL.to_vec(),
                Some(list) => list
                    .iter()
                    .enumerate()
                    .map(|(i, s)| {
                        Field::ALL.into_iter().find(|f| f.name() == *s).ok_or_else(|| {
                            SceneError::Invalid {
                                key: format!("output.polar.fields[{i}]"),
                                value: format!("\"{s}\""),
                                expected: match crate::read::nearest(s, &names) {
                                    Some(n) => format!(
                                        "one of {} (did you mean \"{n}\"?)",
                                        names.join(", ")
                                    ),
                                    None => format!("one of {}", names.join(", ")),
                                },
                            }
                        })
                    })
                    .collect::<Result<Vec<_>, _>>()?,
            };
            Some(PolarOutput { strains, fractions, fields })
        }
    };
    Ok(Output { history, plots, polar })
}

const OEDOMETRIC_KEYS: [&str; 4] = ["kind", "until", "max_step", "snapshots"];
const MIXED_KEYS: [&str; 11] = [
    "kind",
    "g11",
    "s11",
    "sigma11_mpa",
    "g22",
    "s22",
    "sigma22_mpa",
    "g12",
    "s12",
    "max_step",
    "snapshots",
];

fn read_stage(
    s: &Section,
    output: &Output,
    g_known: &mut Option<f64>,
    thickness: f64,
) -> Result<MixedStage, SceneError> {
    let kind =
        s.choice("kind", &["load", "unload", "mixed"])?.ok_or_else(|| SceneError::Missing {
            key: join(s.path, "kind"),
            expected: "one of \"load\", \"unload\", \"mixed\"".into(),
        })?;
    let max_step = read_max_step(s)?;
    let own = s.f64_array("snapshots", "strains (load/unload) or stage fractions (mixed)")?;
    if kind == "mixed" {
        s.only(&MIXED_KEYS)?;
        *g_known = None;
        return read_mixed(s, max_step, own, output, thickness).map(MixedStage::Path);
    }
    s.only(&OEDOMETRIC_KEYS)?;
    let stage_kind = if kind == "load" { StageKind::Load } else { StageKind::Unload };
    let until_t = s.table("until")?.ok_or_else(|| SceneError::Missing {
        key: join(s.path, "until"),
        expected:
            "a stop: { strain = G } | { sigma22_mpa = σ } | { s22 = 0 } | { start_fraction = f }"
                .into(),
    })?;
    let until_path = join(s.path, "until");
    let until = Section::new(&until_path, until_t);
    until.only(&["strain", "sigma22_mpa", "s22", "start_fraction"])?;
    let given: Vec<&String> = until_t.keys().collect();
    if given.len() != 1 {
        return Err(SceneError::Invalid {
            key: until_path.clone(),
            value: if given.is_empty() {
                "{ }".into()
            } else {
                format!("{{ {} }}", given.iter().map(|k| k.as_str()).collect::<Vec<_>>().join(", "))
            },
            expected: "exactly one stop condition: strain, sigma22_mpa, s22 or start_fraction"
                .into(),
        });
    }
    let bad = |key: &str, v: f64, expected: &str| SceneError::Invalid {
        key: join(&until_path, key),
        value: v.to_string(),
        expected: expected.into(),
    };
    let stop = if let Some(g) =
        until.f64("strain", "the vertical strain G at the end of the stage")?
    {
        if g >= 0.5 {
            return Err(bad(
                "strain",
                g,
                "a vertical strain G < 0.5 (G ≥ ½ is not a deformation: det F = √(1 − 2G))",
            ));
        }
        if let Some(g0) = *g_known {
            let ahead = stage_kind.sign() * (g - g0) > 0.0;
            if !ahead {
                return Err(bad(
                    "strain",
                    g,
                    &format!(
                        "a strain {} the previous stage's end G = {g0} for kind = \"{kind}\"",
                        if stage_kind == StageKind::Load { "above" } else { "below" }
                    ),
                ));
            }
        }
        *g_known = Some(g);
        Stop::Strain(g)
    } else if let Some(t) =
        until.f64("sigma22_mpa", "the vertical stress σ22 in MPa, compression positive")?
    {
        *g_known = None;
        if stage_kind == StageKind::Load && t <= 0.0 {
            return Err(bad(
                "sigma22_mpa",
                t,
                "a compressive stress σ22 > 0 MPa for a loading stage",
            ));
        }
        Stop::Sigma22Mpa(t)
    } else if let Some(v) = until.f64("s22", "0: unload until S22 = 0 exactly")? {
        *g_known = None;
        if v != 0.0 {
            return Err(bad("s22", v, "0 (S22 = 0 exactly; use start_fraction for another level)"));
        }
        if stage_kind == StageKind::Load {
            return Err(bad(
                "s22",
                v,
                "an unloading stage: S22 = 0 ends an unloading (kind = \"unload\")",
            ));
        }
        Stop::S22Zero
    } else {
        let f = until
            .required_f64("start_fraction", "a fraction in (0, 1) of the stage's starting S22")?;
        *g_known = None;
        if stage_kind == StageKind::Load {
            return Err(bad("start_fraction", f, "an unloading stage (kind = \"unload\")"));
        }
        if !(f > 0.0 && f < 1.0) {
            return Err(bad("start_fraction", f, "a fraction in (0, 1)"));
        }
        Stop::StartFraction(f)
    };
    let mut snapshots = own.unwrap_or_default();
    for (i, &g) in snapshots.iter().enumerate() {
        if g >= 0.5 {
            return Err(SceneError::Invalid {
                key: format!("{}.snapshots[{i}]", s.path),
                value: g.to_string(),
                expected: "a vertical strain G < 0.5".into(),
            });
        }
    }
    if let Some(p) = &output.polar {
        snapshots.extend(p.strains.iter().copied());
    }
    let mut stage = Stage { kind: stage_kind, until: stop, max_step, snapshots: Vec::new() };
    if output.polar.is_some() {
        stage = stage.with_snapshots(snapshots);
    }
    Ok(MixedStage::Oedometric(stage))
}

fn read_mixed(
    s: &Section,
    max_step: f64,
    own: Option<Vec<f64>>,
    output: &Output,
    thickness: f64,
) -> Result<PathStage, SceneError> {
    // For each pair: the strain key, the stress key in N/m, and the stress key in MPa.
    let pairs: [(&str, &str, Option<&str>); 3] = [
        ("g11", "s11", Some("sigma11_mpa")),
        ("g22", "s22", Some("sigma22_mpa")),
        ("g12", "s12", None),
    ];
    let mut controls = [Control::Strain(0.0); 3];
    for (i, (g, st, mpa)) in pairs.iter().enumerate() {
        let mut given: Vec<&str> =
            [Some(*g), Some(*st), *mpa].into_iter().flatten().filter(|k| s.has(k)).collect();
        if given.is_empty() {
            let options =
                [Some(*g), Some(*st), *mpa].into_iter().flatten().collect::<Vec<_>>().join(" | ");
            return Err(SceneError::Missing {
                key: join(s.path, g),
                expected: format!(
                    "one of {options}: the stage is under-determined without a control of component {}",
                    &g[1..]
                ),
            });
        }
        if given.len() > 1 {
            given.sort();
            return Err(SceneError::Invalid {
                key: join(s.path, given[1]),
                value: "given together with ".to_owned() + &join(s.path, given[0]),
                expected: format!(
                    "exactly one control of component {}: a stage prescribing both strain and stress is over-determined",
                    &g[1..]
                ),
            });
        }
        let key = given[0];
        let v = s.required_f64(key, "the value at the end of the stage")?;
        controls[i] = if key == *g {
            strain_target(s, key, v, i < 2)?;
            Control::Strain(v)
        } else if Some(key) == *mpa {
            // σ = −S/t in MPa, compression positive (Eqn. 59).
            Control::Stress(-v * 1e6 * thickness)
        } else {
            Control::Stress(v)
        };
    }
    let mut snapshots = own.unwrap_or_default();
    for (i, &f) in snapshots.iter().enumerate() {
        if !(f > 0.0 && f <= 1.0) {
            return Err(SceneError::Invalid {
                key: format!("{}.snapshots[{i}]", s.path),
                value: f.to_string(),
                expected: "a fraction of the stage in (0, 1]".into(),
            });
        }
    }
    if let Some(p) = &output.polar {
        snapshots.extend(p.fractions.iter().copied());
    } else {
        snapshots.clear();
    }
    Ok(PathStage { controls, max_step, snapshots })
}
