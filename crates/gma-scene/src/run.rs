//! Running a scene, or replaying a failed run from its saved state, and the plain data a run
//! returns.

use gma_homogenizer::{DirectionField, OrientationGrid, Reduction, States};
use gma_law::PairState;
use gma_solver::{
    History, HistoryPoint, MixedError, MixedPoint, MixedStage, SolverError, StageQuantity, Stop,
};
use serde::{Deserialize, Serialize};

use crate::{Scene, SceneError};

/// One direction of a polar snapshot, over the full circle.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PolarRow {
    /// The direction θ (radians, in `[0, 2π)`).
    pub theta: f64,
    /// The elastic energy `U` of the direction (J/m², per unit of θ before the weight).
    pub u: f64,
    /// Normal damage `D_η`.
    pub d_eta: f64,
    /// Tangential damage `D_τ`.
    pub d_tau: f64,
    /// Compression plastic variable `λ_c` (m).
    pub lambda_c: f64,
    /// Tension plastic variable `λ_t` (m).
    pub lambda_t: f64,
}

/// The per-direction fields of one converged state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PolarSnapshot {
    /// The stage it was taken in (0-based, in the scene's numbering).
    pub stage: usize,
    /// The vertical strain `G = −G22` it was taken at.
    pub g: f64,
    /// One row per direction of the full circle (`N_θ` rows).
    pub rows: Vec<PolarRow>,
}

/// What a run returns: plain data, no files.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RunOutput {
    /// The initial point (or the resumed one) followed by one point per converged step.
    pub points: Vec<HistoryPoint>,
    /// For each stage run, the index into `points` of its last point.
    pub stage_ends: Vec<usize>,
    /// The scene's index of the first stage run (0, or the resumed stage of a replay).
    pub first_stage: usize,
    /// Polar snapshots in the order they were taken (only if the scene asks for them).
    pub snapshots: Vec<PolarSnapshot>,
    /// For each stage run, the converged state of every computed direction at its end.
    #[serde(skip)]
    pub stage_states: Vec<States>,
    /// `N_θ`.
    pub n_theta: usize,
    /// The symmetry reduction used.
    pub reduction: Reduction,
    /// Converged steps.
    pub steps: usize,
}

/// The converged state of a run before the step that failed: enough to resume it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SavedState {
    /// The scene's name.
    pub scene: String,
    /// The stage (0-based) in which the run failed.
    pub stage: usize,
    /// `N_θ` of the grid the states belong to.
    pub n_theta: usize,
    /// The reduction of that grid.
    pub reduction: Reduction,
    /// The last converged point.
    pub point: HistoryPoint,
    /// The point at which the failing stage began.
    pub stage_start: HistoryPoint,
    /// The largest `|σ22|` (MPa) before the failure.
    pub peak_sigma22_mpa: f64,
    /// The converged state of every computed direction (with the slip, for a law with
    /// tangential plasticity).
    pub states: States,
    /// The error that stopped the run.
    pub error: String,
}

/// Why a run did not complete.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RunError {
    /// The scene asks for something impossible (found only while running, e.g. a stress
    /// target that is not reached before `G = ½`).
    #[error(transparent)]
    Input(#[from] SceneError),
    /// The solver failed; the state before the failing step is saved.
    #[error("{message}")]
    Failed {
        /// The solver's error.
        message: String,
        /// The converged state before the failing step.
        state: Box<SavedState>,
    },
    /// The solver failed on a scene in space (which has no reproducer: replaying a saved
    /// state is for the plane).
    #[error("{message}")]
    FailedInSpace {
        /// The solver's error: the stage, the step, the residual or the direction.
        message: String,
    },
}

/// Runs a scene in space (`dimension = 3`) from the virgin state; `observer` is called after
/// every converged step.
///
/// # Errors
/// [`RunError::Input`] for a plane scene, a scene without stages or a stage the point refuses
/// (naming `stage[k]`), [`RunError::FailedInSpace`] when the solver fails.
pub fn run_space(
    scene: &Scene,
    observer: &mut dyn FnMut(&gma_solver::SolidHistoryPoint),
) -> Result<crate::SolidRunOutput, RunError> {
    if scene.solid_stages.is_empty() {
        return Err(SceneError::Missing {
            key: "stage".into(),
            expected: "at least one [[stage]] to run (a scene in space without stages only \
                       describes a material)"
                .into(),
        }
        .into());
    }
    let material = scene.solid_material()?;
    crate::run_solid(
        material.as_ref(),
        scene.geometry.initial_void_ratio,
        scene.solver.max_cuts,
        &scene.solid_stages,
        observer,
    )
    .map_err(|e| match e {
        gma_solver::SolidError::InvalidStage { stage, field, value, expected } => {
            SceneError::Invalid {
                key: format!("stage[{stage}]"),
                value: format!("{} of {field}", crate::readable(value)),
                expected: expected.to_owned(),
            }
            .into()
        }
        other => RunError::FailedInSpace { message: other.to_string() },
    })
}

/// Runs a scene from the virgin state; `observer` is called after every converged step.
///
/// # Errors
/// [`RunError::Input`] for a scene that cannot be run as written, [`RunError::Failed`] with
/// the saved state when the solver fails.
pub fn run(scene: &Scene, observer: &mut dyn FnMut(&HistoryPoint)) -> Result<RunOutput, RunError> {
    run_from(scene, None, observer)
}

/// Resumes a scene from a saved state (the reproducer of a failed run): the failing stage is
/// run again from the converged state before the failing step, then the stages after it.
///
/// # Errors
/// As [`run`]; also [`RunError::Input`] when the state does not fit the scene's grid.
pub fn replay(
    scene: &Scene,
    state: &SavedState,
    observer: &mut dyn FnMut(&HistoryPoint),
) -> Result<RunOutput, RunError> {
    if state.stage >= scene.stages.len() {
        return Err(SceneError::Invalid {
            key: "state.stage".into(),
            value: state.stage.to_string(),
            expected: format!("a stage of the scene (it has {})", scene.stages.len()),
        }
        .into());
    }
    run_from(scene, Some(state), observer)
}

/// A run that stopped: the error, and the converged states and point before the failing step.
type Interrupted = (MixedError, States, HistoryPoint);

/// The one run path: the scene's material from the factory, then its stages from the virgin
/// state or from a saved one.
fn run_from(
    scene: &Scene,
    resume: Option<&SavedState>,
    observer: &mut dyn FnMut(&HistoryPoint),
) -> Result<RunOutput, RunError> {
    let material = scene.material()?;
    let grid = material.grid();
    if let Some(s) = resume {
        if s.n_theta != grid.n_theta()
            || s.reduction != grid.reduction()
            || s.states.len() != grid.len()
        {
            return Err(SceneError::Invalid {
                key: "state.states".into(),
                value: format!(
                    "{} states of N_θ = {} ({:?})",
                    s.states.len(),
                    s.n_theta,
                    s.reduction
                ),
                expected: format!(
                    "the scene's grid: N_θ = {} ({:?}, {} computed directions)",
                    grid.n_theta(),
                    grid.reduction(),
                    grid.len()
                ),
            }
            .into());
        }
    }
    let first = resume.map_or(0, |s| s.stage);
    let initial = resume
        .map_or_else(|| HistoryPoint::initial(scene.geometry.initial_void_ratio), |s| s.point);
    // Every converged point is seen here, so that a failure can still report the stage start
    // and the peak stress of the run so far.
    let mut seen: Vec<HistoryPoint> = vec![initial];
    let mut watch = |p: &HistoryPoint| {
        seen.push(*p);
        observer(p);
    };
    let mut point = match resume {
        None => MixedPoint::new(material.as_ref(), scene.geometry),
        Some(s) => MixedPoint::from_states(
            material.as_ref(),
            scene.geometry,
            s.states.clone(),
            s.point,
            s.peak_sigma22_mpa,
        ),
    }
    .map_err(|e| input_error(scene, &MixedError::Solver(e)))?
    .with_max_cuts(scene.solver.max_cuts);
    let result: Result<(History, usize), Interrupted> = match point.run_observed(
        &scene.stages[first..],
        first,
        resume.map(|s| s.stage_start),
        &mut watch,
    ) {
        Ok(h) => Ok((h, point.steps())),
        Err(e) => Err((e, point.states().to_states(), *point.point())),
    };
    match result {
        Ok((history, steps)) => Ok(RunOutput {
            points: history.points,
            stage_ends: history.stage_ends,
            first_stage: first,
            snapshots: history
                .snapshots
                .iter()
                .map(|s| polar(grid, s.stage, s.g, &s.fields))
                .collect(),
            stage_states: history.stage_states,
            n_theta: grid.n_theta(),
            reduction: grid.reduction(),
            steps,
        }),
        Err((error, states, point)) => {
            if let Some(input) = as_input_error(scene, &error, &seen) {
                return Err(input.into());
            }
            let message = error.to_string();
            let stage = failing_stage(&error).unwrap_or(first);
            let stage_start = if stage == first {
                resume.map_or(seen[0], |s| s.stage_start)
            } else {
                *seen.iter().rev().find(|p| p.stage + 1 == stage).unwrap_or(&seen[0])
            };
            let peak = seen
                .iter()
                .map(|p| p.sigma22_mpa.abs())
                .fold(resume.map_or(0.0, |s| s.peak_sigma22_mpa), f64::max);
            Err(RunError::Failed {
                state: Box::new(SavedState {
                    scene: scene.name.clone(),
                    stage,
                    n_theta: grid.n_theta(),
                    reduction: grid.reduction(),
                    point,
                    stage_start,
                    peak_sigma22_mpa: peak,
                    states,
                    error: message.clone(),
                }),
                message,
            })
        }
    }
}

/// A construction error: always bad input.
fn input_error(scene: &Scene, e: &MixedError) -> RunError {
    match as_input_error(scene, e, &[]) {
        Some(input) => input.into(),
        None => SceneError::Invalid {
            key: "scene".into(),
            value: String::new(),
            expected: e.to_string(),
        }
        .into(),
    }
}

fn failing_stage(e: &MixedError) -> Option<usize> {
    match e {
        MixedError::Solver(s) => s.stage(),
        MixedError::Path(e) => Some(e.stage()),
    }
}

/// The scene key of a stage quantity.
fn stage_key(scene: &Scene, stage: usize, quantity: StageQuantity) -> String {
    const STRAINS: [&str; 3] = ["g11", "g22", "g12"];
    const STRESSES: [&str; 3] = ["s11", "s22", "s12"];
    let name = match quantity {
        StageQuantity::MaxStep => "max_step".to_owned(),
        StageQuantity::StopStrain => "until.strain".to_owned(),
        StageQuantity::StopSigma22 => "until.sigma22_mpa".to_owned(),
        StageQuantity::StopS22Zero => "until.s22".to_owned(),
        StageQuantity::StopStartFraction => "until.start_fraction".to_owned(),
        StageQuantity::Snapshot(i) => format!("snapshots[{i}]"),
        StageQuantity::StartStrain => "kind".to_owned(),
        StageQuantity::StrainControl(i) => STRAINS[i].to_owned(),
        StageQuantity::StressControl(i) => match scene.stages.get(stage) {
            Some(MixedStage::Path(_)) | None => STRESSES[i].to_owned(),
            Some(MixedStage::Oedometric(_)) => "kind".to_owned(),
        },
        StageQuantity::States => return "state.states".to_owned(),
    };
    format!("stage[{stage}].{name}")
}

/// The quantity a stop condition is.
fn stop_quantity(stop: Stop) -> StageQuantity {
    match stop {
        Stop::Strain(_) => StageQuantity::StopStrain,
        Stop::Sigma22Mpa(_) => StageQuantity::StopSigma22,
        Stop::S22Zero => StageQuantity::StopS22Zero,
        Stop::StartFraction(_) => StageQuantity::StopStartFraction,
    }
}

/// The bad-input error (exit code 2 in the command line) a solver error stands for, if it
/// stands for one; `None` for a solver failure, which gets a reproducer. The match is on the
/// error's type: quantities map to keys, no message is parsed.
fn as_input_error(scene: &Scene, e: &MixedError, seen: &[HistoryPoint]) -> Option<SceneError> {
    match e {
        MixedError::Solver(SolverError::InvalidStage { stage, quantity, value, expected }) => {
            Some(SceneError::Invalid {
                key: stage_key(scene, *stage, *quantity),
                value: value.to_string(),
                expected: (*expected).to_owned(),
            })
        }
        MixedError::Solver(SolverError::InvalidGeometry { name, value, expected }) => {
            Some(SceneError::Invalid {
                key: format!("geometry.{name}"),
                value: value.to_string(),
                expected: (*expected).to_owned(),
            })
        }
        MixedError::Solver(SolverError::StopNotReached { stage, stop, g }) => {
            let reached = seen
                .iter()
                .filter(|p| p.stage == *stage)
                .map(|p| p.sigma22_mpa)
                .fold(f64::NEG_INFINITY, f64::max);
            let value = match stop {
                Stop::Sigma22Mpa(t) | Stop::StartFraction(t) | Stop::Strain(t) => t.to_string(),
                Stop::S22Zero => "0".to_owned(),
            };
            Some(SceneError::Invalid {
                key: stage_key(scene, *stage, stop_quantity(*stop)),
                value,
                expected: format!(
                    "a stop that is reached before G = {g} ({stop} was not: the stage reached at most \
                     sigma22 = {reached:.6} MPa, and G = 0.5 is not a deformation)"
                ),
            })
        }
        _ => None,
    }
}

/// The full-circle polar rows of a snapshot.
fn polar(
    grid: &OrientationGrid,
    stage: usize,
    g: f64,
    fields: &[DirectionField<PairState>],
) -> PolarSnapshot {
    let rows = grid
        .expand(fields)
        .into_iter()
        .map(|(theta, f)| PolarRow {
            theta,
            u: f.response.energy,
            d_eta: f.state.d_eta(),
            d_tau: f.state.d_tau(),
            lambda_c: f.state.lambda_c,
            lambda_t: f.state.lambda_t,
        })
        .collect();
    PolarSnapshot { stage, g, rows }
}
