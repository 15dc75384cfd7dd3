//! Scenes from a front end: read from a path or from TOML text, with material parameters
//! overridden by name (what a parameter sweep varies), run through [`gma_scene::run`] (or
//! [`gma_scene::run_space`] for a scene in space), and returned as the columns of `gma run`'s
//! `history.csv` — same names, same units, same values.

use std::path::Path;

use gma_law::Param;
use gma_scene::{RunError, SOLID_COLUMNS, Scene};
use gma_solver::HistoryPoint;

use crate::BatchError;
use crate::names::hint;

/// Where a scene comes from.
#[derive(Debug, Clone, Copy)]
pub enum SceneSource<'a> {
    /// A scene file.
    Path(&'a Path),
    /// The text of a scene file.
    Toml(&'a str),
}

/// How one column of the history is read off a point.
pub type HistoryColumn = fn(&HistoryPoint) -> f64;

/// The columns of `gma run`'s `history.csv`, in its order, with what each holds: one row per
/// history point (the initial point, then every converged step). `K0` is NaN where the CSV
/// leaves it empty (|σ22| too small for the ratio to mean anything).
pub const HISTORY_COLUMNS: [(&str, HistoryColumn); 19] = [
    ("stage", |q| q.stage as f64),
    ("G", |q| q.g),
    ("G11", |q| q.strain.xx),
    ("G22", |q| q.strain.yy),
    ("G12", |q| q.strain.xy),
    ("ubar_m", |q| q.ubar),
    ("S11_N_per_m", |q| q.stress.xx),
    ("S22_N_per_m", |q| q.stress.yy),
    ("S12_N_per_m", |q| q.stress.xy),
    ("sigma11_MPa", |q| q.sigma11_mpa),
    ("sigma22_MPa", |q| q.sigma22_mpa),
    ("K0", |q| q.k0.unwrap_or(f64::NAN)),
    ("void_ratio", |q| q.void_ratio),
    ("G_V", |q| q.g_v),
    ("elastic_energy_J_per_m2", |q| q.elastic_energy),
    ("work_J_per_m2", |q| q.work),
    ("hardening_energy_J_per_m2", |q| q.hardening_energy),
    ("dissipated_J_per_m2", |q| q.dissipated()),
    ("energy_defect_J_per_m2", |q| q.energy_defect()),
];

/// A run's history as named columns (those of [`HISTORY_COLUMNS`], or of
/// [`gma_scene::SOLID_COLUMNS`] for a scene in space).
#[derive(Debug, Clone, PartialEq)]
pub struct HistoryTable {
    /// `(name, values)` in the order of `history.csv`.
    pub columns: Vec<(&'static str, Vec<f64>)>,
}

impl HistoryTable {
    /// The table of history points.
    pub fn from_points(points: &[HistoryPoint]) -> Self {
        Self {
            columns: HISTORY_COLUMNS
                .iter()
                .map(|(name, f)| (*name, points.iter().map(f).collect()))
                .collect(),
        }
    }

    /// The column of a name.
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.columns.iter().find(|(n, _)| *n == name).map(|(_, v)| v.as_slice())
    }

    /// The number of rows.
    pub fn len(&self) -> usize {
        self.columns.first().map_or(0, |(_, v)| v.len())
    }

    /// Whether there is no row.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Reads a scene and overrides material parameters by name, as if the file's `[material]`
/// table said so: every value is then validated by the scene reader, whose errors name the
/// key (`material.k_c`), and the initial void ratio follows the new parameters unless the
/// scene sets it.
///
/// # Errors
/// [`BatchError::Io`] when the file cannot be read, [`BatchError::Scene`] for an invalid
/// scene or override value, [`BatchError::Invalid`] for an override that is not a parameter
/// (with the nearest parameter name).
pub fn load_scene(source: SceneSource<'_>, overrides: &[(&str, f64)]) -> Result<Scene, BatchError> {
    let owned;
    let dir = match source {
        SceneSource::Path(p) => p.parent(),
        SceneSource::Toml(_) => None,
    };
    let read = |text: &str| match dir {
        Some(d) => Scene::from_toml_in(text, d),
        None => Scene::from_toml(text),
    };
    let text = match source {
        SceneSource::Toml(t) => t,
        SceneSource::Path(p) => {
            owned = std::fs::read_to_string(p).map_err(|e| BatchError::Io {
                path: p.display().to_string(),
                message: e.to_string(),
                not_found: e.kind() == std::io::ErrorKind::NotFound,
            })?;
            &owned
        }
    };
    // The scene as written first: its own errors come before any about the overrides.
    let scene = read(text)?;
    if overrides.is_empty() {
        return Ok(scene);
    }
    let names: Vec<&str> = Param::ALL.iter().map(|p| p.name()).collect();
    let mut table: toml::Table = text.parse().map_err(|e: toml::de::Error| {
        BatchError::Scene(gma_scene::SceneError::Syntax { message: e.to_string() })
    })?;
    let material = table
        .entry("material")
        .or_insert_with(|| toml::Value::Table(toml::Table::new()))
        .as_table_mut()
        .ok_or_else(|| BatchError::invalid("material", "not a table", "a [material] table"))?;
    for &(name, value) in overrides {
        if Param::from_name(name).is_none() {
            return Err(BatchError::invalid(
                "override",
                format!("\"{name}\""),
                format!("a material parameter: one of {}{}", names.join(", "), hint(name, &names)),
            ));
        }
        material.insert(name.to_owned(), toml::Value::Float(value));
    }
    Ok(read(&table.to_string())?)
}

/// Runs a scene from the virgin state (through [`gma_scene::run`], the run path of `gma run`)
/// and returns its history.
///
/// # Errors
/// [`BatchError::Scene`] for a scene that cannot be run as written, [`BatchError::RunFailed`]
/// when the solver fails.
pub fn run_scene(scene: &Scene) -> Result<HistoryTable, BatchError> {
    let failed = |e: RunError| match e {
        RunError::Input(e) => BatchError::Scene(e),
        RunError::Failed { message, .. } | RunError::FailedInSpace { message } => {
            BatchError::RunFailed { message }
        }
    };
    if scene.dimension.number() == 3 {
        // In space: the columns of `gma run`'s history.csv for a scene in space.
        let out = gma_scene::run_space(scene, &mut |_| {}).map_err(failed)?;
        let columns = SOLID_COLUMNS
            .iter()
            .map(|(name, f)| (*name, out.points.iter().map(f).collect()))
            .collect();
        return Ok(HistoryTable { columns });
    }
    let out = gma_scene::run(scene, &mut |_| {}).map_err(failed)?;
    Ok(HistoryTable::from_points(&out.points))
}

#[cfg(test)]
mod tests {
    use super::*;

    const SCENE: &str = r#"
name = "short"
[material]
preset = "toyoura"
[grid]
n_theta = 16
[[stage]]
kind = "load"
until = { strain = 0.004 }
max_step = 1e-3
"#;

    #[test]
    fn overrides_act_as_if_the_file_said_so() {
        let base = load_scene(SceneSource::Toml(SCENE), &[]).unwrap();
        let over = load_scene(SceneSource::Toml(SCENE), &[("k_c", 2.0 * base.params.k_c)]).unwrap();
        assert_eq!(over.params.k_c, 2.0 * base.params.k_c);
        assert_eq!(over.params.k_t, base.params.k_t, "other parameters stay the preset's");
        let written = Scene::from_toml(
            &SCENE.replace("preset = \"toyoura\"", "preset = \"toyoura\"\nk_c = 5.86e8"),
        )
        .unwrap();
        assert_eq!(over.geometry, written.geometry, "e0 follows k_c as in a file");
        assert_ne!(over.geometry.initial_void_ratio, base.geometry.initial_void_ratio);
    }

    #[test]
    fn bad_overrides_name_the_key_or_the_nearest_parameter() {
        let e = load_scene(SceneSource::Toml(SCENE), &[("k_cc", 1.0)]).unwrap_err().to_string();
        assert!(e.contains("\"k_cc\"") && e.contains("did you mean `k_c`"), "{e}");
        let e = load_scene(SceneSource::Toml(SCENE), &[("k_c", -1.0)]).unwrap_err().to_string();
        assert!(e.contains("material.k_c") && e.contains("-1"), "{e}");
        let e =
            load_scene(SceneSource::Path(Path::new("/nonexistent/scene.toml")), &[]).unwrap_err();
        assert!(matches!(e, BatchError::Io { not_found: true, .. }), "{e}");
    }

    #[test]
    fn the_history_has_the_csv_columns_and_one_row_per_point() {
        let scene = load_scene(SceneSource::Toml(SCENE), &[]).unwrap();
        let h = run_scene(&scene).unwrap();
        assert_eq!(h.columns.len(), 19);
        assert_eq!(h.len(), 5, "the initial point and four steps of 1e-3");
        let g = h.column("G").unwrap();
        assert_eq!(g[4], 0.004);
        let g22 = h.column("G22").unwrap();
        assert_eq!(g22[4], -0.004);
        assert!(h.column("K0").unwrap()[0].is_nan(), "no K0 at zero stress");
        assert!(h.column("S22_N_per_m").unwrap()[4] < 0.0);
    }
}
