//! Scenes of gma: a TOML file says what to simulate — the material (a preset with overrides,
//! or every parameter), the orientation grid, the effects that are on, the loading program
//! and the outputs — and this crate reads it, validates it, and runs it.
//!
//! - [`Scene::from_toml`] reads a scene key by key: every error names the full key, the value
//!   found and what was expected, and an unknown key comes with the nearest valid one.
//! - `dimension = 2 | 3`: a 2D scene is the paper's plane model on a grid of the circle; a 3D
//!   scene (`docs/model.md` §10) has a grid of the sphere ([`SolidGridSpec`], shared with the
//!   Python front end) and [`Scene::solid_material`] builds its material; its stages
//!   (`solid.rs`: the laboratory's tests, mixed conditions, stops) run through
//!   [`gma_solver::SolidPoint`] with [`run_space`], and [`SOLID_COLUMNS`] is its history
//!   table. A scene in space without stages describes a material only.
//! - [`Scene::material`] builds the scene's material through the one factory of
//!   gma-homogenizer: the runtime [`gma_law::EffectFlags`] pick one of 32 compiled
//!   per-direction kernels, and everything above it (this crate, the solver, the command
//!   line) is compiled once against `dyn Material`.
//! - [`run`] and [`replay`] run a scene (or resume a failed run from a [`SavedState`]) and
//!   return plain data ([`RunOutput`]); they are the one run path of `gma run`,
//!   `xtask reproduce-paper` and `xtask accuracy`. Every scene runs through
//!   [`gma_solver::MixedPoint`], whose piston-driven stages are
//!   [`gma_solver::MaterialPoint`]'s, bit for bit.
//! - Validation happens once, here: [`Scene::from_toml`] checks every key before a run, and
//!   the few conditions only a run can find (a stress that is never reached) come back from
//!   the solver as typed errors, mapped to their keys by type.
//! - [`apply_sets`] applies command-line `KEY=VALUE` overrides (`gma run --set k_c=3.1e8`)
//!   to a scene's text before it is read, so they are validated like the file's own keys.
//! - [`Scene::describe_stage`], [`Scene::check_report`] and [`readable`] are the text meant
//!   for reading (legends, `gma check`), with numbers free of round-off noise.
//!
//! Not for: writing files or drawing (the command line does that with `gma-report`).
#![deny(missing_docs)]

mod describe;
mod grid;
mod read;
mod run;
mod scene;
mod set;
mod solid;

pub use describe::{READABLE_DIGITS, readable, readable_to};
pub use grid::{
    DEFAULT_LEBEDEV_POINTS, DEFAULT_SPHERE_REDUCTION, Dimension, SOLID_GRID_KEYS, SolidGridSpec,
    SphereRuleSpec, reduction_name,
};
pub use read::nearest;
pub use run::{PolarRow, PolarSnapshot, RunError, RunOutput, SavedState, replay, run, run_space};
pub use scene::{
    DEFAULT_MAX_STEP, DEFAULT_N_THETA, Field, MAX_ITERATIONS, MAX_N_THETA, Output, PolarOutput,
    Scene, SolverSettings, Symmetry,
};
pub use set::{SET_SECTIONS, apply_sets};
pub use solid::{
    SOLID_COLUMNS, SOLID_KINDS, SolidColumn, SolidRunOutput, describe_solid_stage, run_solid,
};

fn hint(suggestion: &Option<String>) -> String {
    match suggestion {
        Some(s) => format!(" (did you mean `{s}`?)"),
        None => String::new(),
    }
}

/// What is wrong with a scene. Every variant names the key it is about.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
    },
    /// The text is not valid TOML.
    #[error("TOML syntax error: {message}")]
    Syntax {
        /// The parser's message, with line and column.
        message: String,
    },
    /// A key the scene format does not have.
    #[error("unknown key `{key}`{}; valid keys here: {valid}", hint(.suggestion))]
    UnknownKey {
        /// The full key.
        key: String,
        /// The nearest valid key, if one is close.
        suggestion: Option<String>,
        /// The valid keys of that table.
        valid: String,
    },
    /// A required key is absent.
    #[error("missing required key `{key}`: expected {expected}")]
    Missing {
        /// The full key.
        key: String,
        /// What it should hold.
        expected: String,
    },
    /// A value of the wrong type.
    #[error("`{key}` = {value} is {found}: expected {expected}")]
    WrongType {
        /// The full key.
        key: String,
        /// The value found.
        value: String,
        /// Its type.
        found: &'static str,
        /// What was expected.
        expected: String,
    },
    /// A value of the right type that is not physical or not meaningful here.
    #[error("`{key}` = {value}: expected {expected}")]
    Invalid {
        /// The full key.
        key: String,
        /// The value found.
        value: String,
        /// What was expected.
        expected: String,
    },
}

impl Scene {
    /// Reads and validates a scene file.
    ///
    /// # Errors
    /// [`SceneError::Io`] when the file cannot be read, else as [`Scene::from_toml`] (a 3D
    /// grid's node file relative to the scene file).
    pub fn from_path(path: impl AsRef<std::path::Path>) -> Result<Self, SceneError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::Io {
            path: path.display().to_string(),
            message: e.to_string(),
        })?;
        match path.parent() {
            Some(dir) => Self::from_toml_in(&text, dir),
            None => Self::from_toml(&text),
        }
    }
}
