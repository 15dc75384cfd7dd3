//! Calibrating the granular-micromechanics model on measured oedometer curves, with the
//! uncertainty of what is found (`docs/calibration.md`).
//!
//! - [`Measurements`] reads a test (CSV: stress, axial strain and/or void ratio, rows in test
//!   order) and splits it into branches where the stress turns; every bad cell, column or
//!   shape is an error naming its line, column and value.
//! - [`FitConfig`] reads `FIT.toml`: the material (start values and fixed values), the grid,
//!   which parameters are free, their bounds and ties, and the iteration's settings.
//! - [`Problem`] is one test's least-squares problem: a [`gma_scene::Scene`] running the test's
//!   own program (load to each turning stress, unload to it, …) with the test's e₀, and the
//!   residual function [`Problem::residuals`], `e_model(σᵢ) − eᵢ` per measured point, public
//!   so that an outside optimiser can drive exactly the same residual.
//! - [`Problem::fit`] (or [`fit`]) runs a seeded multi-start of a bounded
//!   Levenberg–Marquardt iteration (faer SVD of the Jacobian, Jacobian columns by parallel
//!   finite differences), which counts a start as converged only where its projected gradient
//!   is small, and analyses the optimum: standard errors (the directions the data do not
//!   determine projected out), profile-likelihood intervals, correlations, singular values,
//!   parameters the data do not determine or that ended on a bound, outlying points. [`FitReport`] holds all
//!   of it as plain serialisable data; [`FitOutcome`] adds the fitted scene and history.
//! - [`scene_toml`] writes the fitted scene as a scene file that `gma run` reproduces, in the
//!   plane or in space.
//! - [`JointProblem`] fits several tests with one parameter set: oedometer tests (in the plane,
//!   or in space) and drained triaxial tests ([`TriaxialData`], run in space as isotropic
//!   compression and drained shearing), each test's residuals divided by its scale and the
//!   root of their number ([`TestData::from_path`] tells the kinds apart by the header); its
//!   [`JointReport`] has `rms_void_ratio`, `rms_q_kpa` and `rms_epsv_percent` per test and
//!   overall. The multi-start and the analysis of the optimum are shared with [`Problem::fit`].
//!
//! Why hand-written: `levenberg-marquardt` (a MINPACK port) is built on nalgebra and has no
//! bounds; `argmin` has no bounded least squares. `basin` has a bounded Levenberg–Marquardt
//! with a faer 0.24 backend, but it needs Rust 1.87 (the workspace promises 1.85) and went
//! through three major versions within its first year. The iteration here is small, runs the
//! expensive part — one simulation per Jacobian column — in parallel itself, takes no step
//! along numerically null directions, and stops on a statistical criterion (see `lm`), all
//! of which a general optimiser would have to be bent to; it can be swapped for one later
//! behind [`Problem::fit`].
//!
//! Not for: files and figures (the `gma fit` command writes them), or the simulation itself
//! (`gma-scene` runs it; this crate only builds scenes and reads their histories).
#![deny(missing_docs)]

mod config;
mod data;
mod fit;
mod joint;
mod lm;
mod optimum;
mod problem;
mod profile;
mod scene_toml;
mod stats;
mod triaxial;

pub use config::{
    Bound, DEFAULT_DIFF_STEP, DEFAULT_F_SCALE, DEFAULT_FREE, DEFAULT_MAX_ITERATIONS,
    DEFAULT_MAX_STEP, DEFAULT_OUTLIER_THRESHOLD, DEFAULT_STARTS, DEFAULT_STAT_TOL,
    DEFAULT_TOLERANCE, FitConfig, Loss, Tie, fittable,
};
pub use data::{
    Branch, BranchKind, COLUMNS, Columns, DataError, MeasuredPoint, Measurements, STRAIN_COLUMNS,
    STRESS_COLUMNS, VOID_RATIO_COLUMN, axial_strain, green_strain, strain_of_void_ratio,
    void_ratio_of_strain,
};
pub use fit::{
    FitOutcome, FitReport, NotIdentifiable, Outlier, ParameterReport, PointReport, ProfilePoint,
    ProfileReport, SplitMix64, StartReport, fit, start_points,
};
pub use joint::{
    JointOutcome, JointProblem, JointReport, OedometerPoint, TestData, TestHistory, TestKind,
    TestReport, TriaxialPoint,
};
pub use lm::Status;
pub use optimum::FitProgress;
pub use problem::{Coordinate, Problem, Space, TiedParam};
pub use profile::{PROFILE_LEVEL, PROFILE_RANGE};
pub use scene_toml::scene_toml;
pub use stats::{MAX_COORDINATE_ERROR, NULL_COMPONENT, RANK_RCOND, SD_FLOOR, ZERO_COLUMN};
pub use triaxial::{CELL_PRESSURE_TOLERANCE, TRIAXIAL_COLUMNS, TriaxialData, TriaxialRow};

use gma_scene::SceneError;

/// Why a fit could not be made.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// The data file is unusable.
    #[error(transparent)]
    Data(#[from] DataError),
    /// The configuration is unusable (the key, the value and what was expected).
    #[error(transparent)]
    Config(#[from] SceneError),
    /// Not enough points for the free parameters.
    #[error(
        "{points} measured points (residuals) for {free} free parameters: expected more points \
         than free parameters (at least {}), or fewer entries in fit.free", free + 1
    )]
    TooFewPoints {
        /// The number of residuals.
        points: usize,
        /// The number of free parameters.
        free: usize,
    },
    /// A parameter value that is not a valid law.
    #[error("{name} = {value}: expected {expected}")]
    Parameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A call with the wrong shape (e.g. not one value per free parameter).
    #[error("{what}: expected {expected}")]
    Shape {
        /// What was given.
        what: String,
        /// What was expected.
        expected: String,
    },
    /// A simulation did not complete.
    #[error("the simulation did not complete: {message}")]
    Simulation {
        /// Whether it is a problem of the input (a stress the material never reaches, …)
        /// rather than a solver failure.
        input: bool,
        /// The run's message.
        message: String,
    },
    /// The material's own values (the first start) cannot be simulated on the test's
    /// program.
    #[error("the start values (the material's) cannot be simulated on this test: {message}")]
    StartValues {
        /// Whether it is a problem of the input rather than a solver failure.
        input: bool,
        /// Why.
        message: String,
    },
    /// A value that should be a finite number is not.
    #[error("{what} is not a finite number")]
    NotFinite {
        /// What it is.
        what: String,
    },
}

impl FitError {
    /// Whether the error is in the input (data, configuration, parameters) rather than a
    /// failure of the solver: the `gma` command exits with code 2 for these, 1 otherwise.
    pub fn is_input(&self) -> bool {
        match self {
            FitError::Data(_)
            | FitError::Config(_)
            | FitError::TooFewPoints { .. }
            | FitError::Parameter { .. }
            | FitError::Shape { .. } => true,
            FitError::Simulation { input, .. } | FitError::StartValues { input, .. } => *input,
            FitError::NotFinite { .. } => false,
        }
    }
}
