//! Many material points of one gma material at once, as finite-element codes and the Python
//! package need them: a [`Batch`] integrates `n` points from their committed states to trial
//! states at given end-of-step strains (stress and consistent tangent of every point, rayon
//! over points), then commits ([`Batch::update`]) or discards ([`Batch::revert`]) them — the
//! protocol of MFront's MGIS. A point that fails changes no committed state, and the error
//! says which points failed and why.
//!
//! - [`BatchSpec`] / [`BatchMaterial`]: one material (parameters, effects, `N_θ`, iteration
//!   cap) built by [`gma_homogenizer::build`] on the antipodal grid, which allows shear;
//!   [`SolidSpec`] / `BatchMaterial<SolidGrid>` the same in space, on a grid of the sphere.
//! - [`Batch`]: the committed and trial states of every point, [`Batch::integrate`],
//!   [`Batch::update`], [`Batch::revert`], per-point stored and dissipated energy
//!   ([`Batch::dissipated`]) and per-direction fields, and a binary checkpoint
//!   ([`Batch::save`], [`Batch::load`]). `Batch` is the plane's, `Batch<SolidGrid>` space's:
//!   the code is written once over the dimension ([`BatchGrid`]).
//! - [`load_scene`] and [`run_scene`]: a scene file or text with parameter overrides, run
//!   through [`gma_scene::run`], as the columns of `gma run`'s `history.csv`
//!   ([`HISTORY_COLUMNS`]).
//!
//! Conventions (those of finite-element codes): strains in Voigt order `(ε11, ε22, γ12)` with
//! the engineering shear `γ12 = 2 G12` of the Green–St-Venant strain; stresses `(S11, S22,
//! S12)` of the second Piola–Kirchhoff stress in N/m (the plane model's units); tangents
//! `K[i][j] = ∂S_i/∂ε_j` in that order, so the shear column is half of
//! [`gma_homogenizer::Tangent3`]'s `dS/dG12`. In space the order is that of Abaqus and MFront,
//! `(ε11, ε22, ε33, γ12, γ13, γ23)` with `γij = 2 Gij`, stresses `(S11, S22, S33, S12, S13,
//! S23)` in Pa (`docs/model.md` §10), and the three shear columns are half of
//! [`gma_homogenizer::Tangent6`]'s (whose columns count each shear in both slots, §10.5).
#![deny(missing_docs)]

mod batch;
mod checkpoint;
mod dimension;
mod material;
mod names;
mod scene;

pub use batch::{
    Batch, PointFailure, Voigt, Voigt6, VoigtTangent, VoigtTangent6, strain_to_voigt,
    voigt_to_strain,
};
pub use checkpoint::state_dimension;
pub use dimension::{BatchGrid, VoigtOf, VoigtTangentOf, tensor_to_voigt, voigt_to_tensor};
pub use gma_homogenizer::{OrientationGrid, Parallelism, SolidGrid};
pub use gma_scene::Field;
pub use gma_scene::nearest;
pub use material::{
    BatchMaterial, BatchSpec, EFFECT_NAMES, SolidSpec, effect_flags, named_material,
};
pub use scene::{HISTORY_COLUMNS, HistoryColumn, HistoryTable, SceneSource, load_scene, run_scene};

/// What went wrong in a batch call. Every variant names what it is about; none leaves a
/// committed state changed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum BatchError {
    /// Bad input: the name of the argument or field, the value found and what was expected.
    #[error("{name} = {value}: expected {expected}")]
    Invalid {
        /// The argument, parameter or field (`strain[3]`, `k_c`, `n_theta`, …).
        name: String,
        /// The value found, as text.
        value: String,
        /// What was expected.
        expected: String,
    },
    /// Some points could not be integrated; no committed state changed and no trial is
    /// pending.
    #[error("{}", integration_message(.failures, *.n_points))]
    Integration {
        /// The failed points, in point order.
        failures: Vec<PointFailure>,
        /// The batch's number of points.
        n_points: usize,
    },
    /// [`Batch::update`] without a successful [`Batch::integrate`] since the last update or
    /// revert.
    #[error(
        "update() without a successful integrate() since the last update() or revert(): there \
         is no trial state to commit"
    )]
    NothingPending,
    /// The scene cannot be read or is not valid (the message names the key).
    #[error(transparent)]
    Scene(#[from] gma_scene::SceneError),
    /// The scene's file could not be read.
    #[error("cannot read {path}: {message}")]
    Io {
        /// The path.
        path: String,
        /// The operating system's message.
        message: String,
        /// Whether the file does not exist.
        not_found: bool,
    },
    /// A scene run failed in the solver (the message names the stage, the step, the
    /// direction and the residual).
    #[error("the scene's run failed: {message}")]
    RunFailed {
        /// The solver's message.
        message: String,
    },
}

/// At most this many point failures are spelled out in an error message.
const LISTED_FAILURES: usize = 5;

fn integration_message(failures: &[PointFailure], n_points: usize) -> String {
    let points: Vec<String> = failures.iter().map(|f| f.point.to_string()).collect();
    let mut m = format!(
        "integration failed at {} of {n_points} points ({}); no committed state changed",
        failures.len(),
        if points.len() > 20 {
            format!("{}, …", points[..20].join(", "))
        } else {
            points.join(", ")
        }
    );
    for f in failures.iter().take(LISTED_FAILURES) {
        m.push_str("\n  ");
        m.push_str(&f.to_string());
    }
    if failures.len() > LISTED_FAILURES {
        m.push_str(&format!("\n  … and {} more", failures.len() - LISTED_FAILURES));
    }
    m
}

impl BatchError {
    pub(crate) fn invalid(
        name: impl Into<String>,
        value: impl std::fmt::Display,
        expected: impl Into<String>,
    ) -> Self {
        Self::Invalid { name: name.into(), value: value.to_string(), expected: expected.into() }
    }
}
