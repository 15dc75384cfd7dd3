//! The history-driven material point of gma (`MODEL.md` §6–7).
//!
//! A [`MaterialPoint`] drives the piston of an oedometer through a [`Program`] of
//! [`Stage`]s: each stage moves the vertical strain `G` monotonically in steps of at most
//! `max_step` until its [`Stop`] is met exactly — strain stops by landing on the target,
//! stress stops (`σ22 = value`, `S22 = 0`, a fraction of the stage's starting stress) by
//! Brent's method on the strain inside the step that crosses. It keeps the converged state of
//! every direction between steps, halves a step that fails (a bounded number of times), and
//! records a [`History`] of [`HistoryPoint`]s with the derived quantities of `MODEL.md` §6,
//! plus per-direction [`Snapshot`]s at requested strains.
//!
//! Generic over any [`gma_law::PairLaw`]; it does no I/O and knows nothing of files or plots.
//!
//! ```
//! use gma_homogenizer::{Homogenizer, OrientationGrid, Reduction};
//! use gma_law::{Full, GmaLaw, Specimen};
//! use gma_solver::{Geometry, MaterialPoint, Program, Stage, Stop};
//!
//! let params = Specimen::Toyoura.params();
//! let law = GmaLaw::<Full>::new(params)?;
//! let grid = OrientationGrid::new(36, Reduction::Quadrant)?;
//! let mut point = MaterialPoint::new(Homogenizer::new(&law, &grid), Geometry::paper(&params))?;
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
mod geometry;
mod history;
mod mixed;
mod point;
mod program;

pub use geometry::{Geometry, PAPER_RADIUS, PAPER_SIDE, VOID_RATIO_A, initial_void_ratio};
pub use history::{History, HistoryPoint, Snapshot};
pub use mixed::{Control, MixedError, MixedPoint, MixedStage, PathStage, Tangent3};
pub use point::{DEFAULT_MAX_CUTS, MAX_VERTICAL_STRAIN, MIN_VERTICAL_STRAIN, MaterialPoint};
pub use program::{Program, Stage, StageKind, Stop};

use gma_homogenizer::StepError;
use gma_kinematics::KinematicsError;

/// Errors of a material-point run.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SolverError<E> {
    /// A stage asks for something impossible or meaningless.
    #[error("stage {stage}: {field} = {value}: expected {expected}")]
    InvalidStage {
        /// Index of the stage.
        stage: usize,
        /// The offending field.
        field: &'static str,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A bad specimen geometry.
    #[error("geometry {name} = {value}: expected {expected}")]
    InvalidGeometry {
        /// The field.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What was expected.
        expected: &'static str,
    },
    /// A stage's stress stop is not reached before the strain limit.
    #[error("stage {stage}: the stop condition {condition} is not reached before G = {g}")]
    StopNotReached {
        /// Index of the stage.
        stage: usize,
        /// The stop condition.
        condition: String,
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
        /// The failure of the last attempt.
        source: StepError<E>,
    },
}
