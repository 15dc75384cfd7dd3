//! The history-driven material point of gma (`docs/model.md` §6–7).
//!
//! A [`MaterialPoint`] drives the piston of an oedometer through a [`Program`] of
//! [`Stage`]s: each stage moves the vertical strain `G` monotonically in steps of at most
//! `max_step` until its [`Stop`] is met exactly — strain stops by landing on the target,
//! stress stops (`σ22 = value`, `S22 = 0`, a fraction of the stage's starting stress) by
//! Brent's method on the strain inside the step that crosses. It keeps the converged state of
//! every direction between steps, halves a step that fails (a bounded number of times), and
//! records a [`History`] of [`HistoryPoint`]s with the derived quantities of `docs/model.md` §6,
//! plus per-direction [`Snapshot`]s at requested strains.
//!
//! It holds the material as a `&dyn Material` (gma-homogenizer), so it is compiled once for
//! every effect set; it does no I/O and knows nothing of files or plots.
//!
//! ```
//! use gma_homogenizer::{MaterialSpec, OrientationGrid, Reduction, build};
//! use gma_law::Specimen;
//! use gma_solver::{Geometry, MaterialPoint, Program, Stage, Stop};
//!
//! let params = Specimen::Toyoura.params();
//! let grid = OrientationGrid::new(36, Reduction::Quadrant)?;
//! let material = build(&MaterialSpec::new(params, grid))?; // every effect on
//! let mut point = MaterialPoint::new(material.as_ref(), Geometry::paper(&params))?;
//! let history = point.run(&Program::new([
//!     Stage::load(Stop::Sigma22Mpa(5.0), 1e-3),
//!     Stage::unload(Stop::S22Zero, 1e-3),
//! ]))?;
//! let peak = history.stage_end(0);
//! assert!((peak.sigma22_mpa - 5.0).abs() < 1e-9 * 5.0);
//! assert!(history.stage_end(1).g > 0.0, "a residual strain remains");
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![deny(missing_docs)]

mod brent;
mod control;
mod geometry;
mod history;
mod mixed;
mod point;
mod program;
mod solid;

pub use control::{
    Condition, MAX_STAGE_TRAVEL, MAX_STRAIN_COMPONENT, Measure, PathError, Stall, Target,
    stage_travel,
};
pub use geometry::{Geometry, PAPER_RADIUS, PAPER_SIDE, VOID_RATIO_A, initial_void_ratio};
pub use gma_homogenizer::Tangent3;
pub use history::{History, HistoryPoint, Snapshot};
pub use mixed::{Control, MixedError, MixedPoint, MixedStage, PathStage};
pub use point::{
    DEFAULT_MAX_CUTS, MAX_STAGE_STEPS, MAX_VERTICAL_STRAIN, MIN_MAX_STEP, MIN_VERTICAL_STRAIN,
    MaterialPoint,
};
pub use program::{Program, Stage, StageKind, Stop};
pub use solid::{
    COMPONENTS, Quantity, SolidError, SolidField, SolidHistoryPoint, SolidPoint, SolidStage,
    SolidStop,
};

use gma_homogenizer::MaterialError;
use gma_kinematics::KinematicsError;

/// The quantity of a stage (or of a resumed state) that an [`SolverError::InvalidStage`] is
/// about: typed, so that a front end names it in its own terms (a scene key, a Python
/// argument) without parsing messages.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StageQuantity {
    /// The largest strain increment per step, `max_step`.
    MaxStep,
    /// The target `G` of a [`Stop::Strain`].
    StopStrain,
    /// The target `σ22` of a [`Stop::Sigma22Mpa`].
    StopSigma22,
    /// A [`Stop::S22Zero`].
    StopS22Zero,
    /// The fraction of a [`Stop::StartFraction`].
    StopStartFraction,
    /// The `i`-th snapshot of the stage (a strain, or a fraction of a path stage).
    Snapshot(usize),
    /// The strain at the start of a piston-driven stage, which needs `G11 = G12 = 0`.
    StartStrain,
    /// The strain control of component `i` (Voigt order 11, 22, 12) of a path stage.
    StrainControl(usize),
    /// The stress control of component `i` (Voigt order 11, 22, 12) of a path stage.
    StressControl(usize),
    /// The number of per-direction states a point resumes from.
    States,
}

impl std::fmt::Display for StageQuantity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        const COMPONENTS: [&str; 3] = ["11", "22", "12"];
        match self {
            StageQuantity::MaxStep => write!(f, "the step bound max_step"),
            StageQuantity::StopStrain => write!(f, "the strain stop"),
            StageQuantity::StopSigma22 => write!(f, "the sigma22 stop"),
            StageQuantity::StopS22Zero => write!(f, "the S22 = 0 stop"),
            StageQuantity::StopStartFraction => write!(f, "the start-fraction stop"),
            StageQuantity::Snapshot(i) => write!(f, "snapshot {i}"),
            StageQuantity::StartStrain => write!(f, "the strain at the stage's start"),
            StageQuantity::StrainControl(i) => write!(f, "the strain control G{}", COMPONENTS[*i]),
            StageQuantity::StressControl(i) => write!(f, "the stress control S{}", COMPONENTS[*i]),
            StageQuantity::States => write!(f, "the number of states"),
        }
    }
}

/// Errors of a material-point run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolverError {
    /// A stage asks for something impossible or meaningless.
    #[error("stage {stage}: {quantity} = {value}: expected {expected}")]
    InvalidStage {
        /// Index of the stage.
        stage: usize,
        /// The offending quantity.
        quantity: StageQuantity,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A bad specimen geometry.
    #[error("geometry {name} = {value}: expected {expected}")]
    InvalidGeometry {
        /// The field of [`Geometry`].
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A stage's stress stop is not reached before the strain limit.
    #[error("stage {stage}: the stop condition {stop} is not reached before G = {g}")]
    StopNotReached {
        /// Index of the stage.
        stage: usize,
        /// The stop condition.
        stop: Stop,
        /// The strain limit reached.
        g: f64,
    },
    /// A deformation outside the admissible range.
    #[error("stage {stage}: {source}")]
    Kinematics {
        /// Index of the stage.
        stage: usize,
        /// The kinematic error.
        source: KinematicsError,
    },
    /// A step failed after the allowed number of halvings.
    #[error("stage {stage}, step {step} (G {g_from} -> {g_to}, after {cuts} halvings): {source}")]
    StepFailed {
        /// Index of the stage.
        stage: usize,
        /// The global step number (1-based).
        step: usize,
        /// The strain of the converged state.
        g_from: f64,
        /// The strain of the last attempt.
        g_to: f64,
        /// Halvings tried.
        cuts: usize,
        /// The failure of the last attempt: the direction, and the law's residual.
        source: MaterialError,
    },
}

impl SolverError {
    /// The stage the error is about, if it is about one.
    pub fn stage(&self) -> Option<usize> {
        match self {
            SolverError::InvalidStage { stage, .. }
            | SolverError::StopNotReached { stage, .. }
            | SolverError::Kinematics { stage, .. }
            | SolverError::StepFailed { stage, .. } => Some(*stage),
            SolverError::InvalidGeometry { .. } => None,
        }
    }
}
