//! The least-squares problem of one test: the scene that runs the test's own loading program,
//! the free parameters and the coordinates they are fitted in, and the residual function
//! `e_model(σᵢ) − eᵢ` that the iteration (and any outside optimiser) drives.

use std::sync::atomic::{AtomicUsize, Ordering};

use gma_law::{LawError, Param, Params};
use gma_scene::{RunError, RunOutput, Scene, readable};
use gma_solver::{HistoryPoint, MixedStage, Stage, Stop};
use serde::{Deserialize, Serialize};

use crate::FitError;
use crate::config::{FitConfig, Loss};
use crate::data::{BranchKind, Measurements};

/// The coordinate a free parameter is fitted in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Space {
    /// `x = ln p`: for parameters that stay positive.
    Log,
    /// `x = p / scale`: for `sigma_tc` (which may be negative) and for parameters whose
    /// start or lower bound is 0.
    Linear,
}

/// A free parameter with its coordinate and bounds.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Coordinate {
    /// The parameter.
    pub param: Param,
    /// Its coordinate.
    pub space: Space,
    /// The scale of a linear coordinate (its unit); 1 for a log coordinate.
    pub scale: f64,
    /// The lower bound, SI (−∞ or 0 when none is given).
    pub lower: f64,
    /// The upper bound, SI (+∞ when none is given).
    pub upper: f64,
    /// The start value, SI.
    pub start: f64,
}

impl Coordinate {
    fn new(param: Param, start: f64, config: &FitConfig) -> Self {
        let bound = config.bound(param);
        let (given_lower, upper) =
            bound.map_or((None, f64::INFINITY), |b| (Some(b.lower), b.upper));
        let may_be_negative = param == Param::SigmaTc;
        let log = !may_be_negative
            && start > 0.0
            && (param.strictly_positive() || given_lower.is_none_or(|l| l > 0.0));
        if log {
            let lower = given_lower.map_or(0.0, |l| l.max(0.0));
            return Self { param, space: Space::Log, scale: 1.0, lower, upper, start };
        }
        let lower = given_lower.unwrap_or(if may_be_negative { f64::NEG_INFINITY } else { 0.0 });
        let scale = if start != 0.0 { start.abs() } else { upper - lower };
        Self { param, space: Space::Linear, scale, lower, upper, start }
    }

    /// The coordinate of a value.
    pub fn to_x(&self, value: f64) -> f64 {
        match self.space {
            Space::Log => value.ln(),
            Space::Linear => value / self.scale,
        }
    }

    /// The value of a coordinate.
    pub fn from_x(&self, x: f64) -> f64 {
        match self.space {
            Space::Log => x.exp(),
            Space::Linear => x * self.scale,
        }
    }

    /// The bounds in the coordinate (`ln 0 = −∞`).
    pub fn x_bounds(&self) -> (f64, f64) {
        match self.space {
            Space::Log => (
                if self.lower > 0.0 { self.lower.ln() } else { f64::NEG_INFINITY },
                self.upper.ln(),
            ),
            Space::Linear => (self.lower / self.scale, self.upper / self.scale),
        }
    }
}

/// A parameter that follows a free one: `value = ratio × target`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TiedParam {
    /// The tied parameter.
    pub param: Param,
    /// The free parameter it follows.
    pub target: Param,
    /// The ratio of their start values.
    pub ratio: f64,
}

/// The fit problem of one test.
#[derive(Debug)]
pub struct Problem {
    data: Measurements,
    scene: Scene,
    config: FitConfig,
    coordinates: Vec<Coordinate>,
    ties: Vec<TiedParam>,
    rows: Vec<usize>,
    simulations: AtomicUsize,
}

impl Problem {
    /// The problem of fitting `config` to `data`: the scene is the base scene with the test's
    /// own loading program (load to each turning stress, unload to it — to `S22 = 0` exactly
    /// when it is zero — and so on) and the test's e₀.
    ///
    /// # Errors
    /// [`FitError::Config`] for inconsistent settings, [`FitError::TooFewPoints`] when the data
    /// has no more points than free parameters.
    pub fn new(data: Measurements, config: &FitConfig) -> Result<Self, FitError> {
        config.validate()?;
        if let Some(e0) = config.initial_void_ratio {
            if e0 != data.initial_void_ratio || data.void_ratio_measured {
                return Err(FitError::Config(gma_scene::SceneError::Invalid {
                    key: "data.initial_void_ratio".into(),
                    value: e0.to_string(),
                    expected: format!(
                        "the e₀ the data were read with ({}{})",
                        data.initial_void_ratio,
                        if data.void_ratio_measured { ", their first void ratio" } else { "" }
                    ),
                }));
            }
        }
        let mut scene = config.base.clone();
        scene.name = format!("fit-{}", sanitize(&data.name));
        scene.geometry.initial_void_ratio = data.initial_void_ratio;
        scene.output.plots = false;
        scene.output.polar = None;
        scene.stages = data
            .branches
            .iter()
            .map(|b| {
                // Divided by the exact 1e3 (not multiplied by the inexact 1e-3): the MPa of a
                // kPa value as written, 407.089 → 0.407089, not 0.40708900000000003.
                let mpa = b.end_kpa / 1e3;
                MixedStage::Oedometric(match b.kind {
                    BranchKind::Loading => Stage::load(Stop::Sigma22Mpa(mpa), config.max_step),
                    BranchKind::Unloading if b.end_kpa == 0.0 => {
                        Stage::unload(Stop::S22Zero, config.max_step)
                    }
                    BranchKind::Unloading => Stage::unload(Stop::Sigma22Mpa(mpa), config.max_step),
                })
            })
            .collect();
        let rows = residual_rows(&data);
        let n = config.free.len();
        if rows.len() <= n {
            return Err(FitError::TooFewPoints { points: rows.len(), free: n });
        }
        let (coordinates, ties) = free_coordinates(config);
        Ok(Self {
            data,
            scene,
            config: config.clone(),
            coordinates,
            ties,
            rows,
            simulations: AtomicUsize::new(0),
        })
    }

    /// The measured test.
    pub fn data(&self) -> &Measurements {
        &self.data
    }

    /// The scene of the test at the start values.
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// The settings.
    pub fn config(&self) -> &FitConfig {
        &self.config
    }

    /// The free parameters, in the order of [`Problem::residuals`]' argument.
    pub fn free(&self) -> Vec<Param> {
        self.coordinates.iter().map(|c| c.param).collect()
    }

    /// The free parameters with their coordinates and bounds.
    pub fn coordinates(&self) -> &[Coordinate] {
        &self.coordinates
    }

    /// The tied parameters.
    pub fn ties(&self) -> &[TiedParam] {
        &self.ties
    }

    /// The start values of every parameter (the material's).
    pub fn start(&self) -> Params {
        self.scene.params
    }

    /// The start values of the free parameters.
    pub fn start_values(&self) -> Vec<f64> {
        self.coordinates.iter().map(|c| c.start).collect()
    }

    /// The indices (into [`Measurements::points`]) of the rows that are residuals, in the
    /// order of the residual vector: every row but a first row at zero stress.
    pub fn residual_rows(&self) -> &[usize] {
        &self.rows
    }

    /// How many simulations this problem has run.
    pub fn simulations(&self) -> usize {
        self.simulations.load(Ordering::Relaxed)
    }

    /// Every parameter for these values of the free ones (SI, in the order of
    /// [`Problem::free`]): the fixed ones at their start values, the tied ones in the ratio of
    /// their start values to their targets.
    ///
    /// # Panics
    /// If `values` does not have one value per free parameter.
    #[track_caller]
    pub fn params_of(&self, values: &[f64]) -> Params {
        assert_eq!(values.len(), self.coordinates.len(), "one value per free parameter");
        params_with(&self.scene.params, &self.coordinates, &self.ties, values)
    }

    /// The scene of the test with these parameters.
    pub fn scene_with(&self, params: &Params) -> Scene {
        let mut s = self.scene.clone();
        s.params = *params;
        s
    }

    /// Runs the test's program with these parameters.
    ///
    /// # Errors
    /// [`FitError::Parameter`] for parameters that are not a valid law,
    /// [`FitError::Simulation`] when the run does not complete.
    pub fn simulate(&self, params: &Params) -> Result<RunOutput, FitError> {
        validate(params)?;
        self.simulations.fetch_add(1, Ordering::Relaxed);
        gma_scene::run(&self.scene_with(params), &mut |_| {}).map_err(|e| match e {
            RunError::Input(e) => FitError::Simulation { input: true, message: e.to_string() },
            RunError::Failed { message, .. } | RunError::FailedInSpace { message } => {
                FitError::Simulation { input: false, message }
            }
        })
    }

    /// The model's void ratio at every data row: the void ratio of the model's history on the
    /// row's branch, interpolated linearly in the stress at the row's stress.
    ///
    /// # Errors
    /// [`FitError::NotFinite`] if the history holds a non-finite value where one is read.
    pub fn model_void_ratios(&self, run: &RunOutput) -> Result<Vec<f64>, FitError> {
        let stage = |b: usize| -> &[HistoryPoint] {
            let start = if b == 0 { 0 } else { run.stage_ends[b - 1] };
            &run.points[start..=run.stage_ends[b]]
        };
        self.data
            .points
            .iter()
            .map(|p| {
                let e = interpolate(
                    stage(p.branch),
                    p.sigma_kpa / 1e3,
                    |q| q.sigma22_mpa,
                    |q| q.void_ratio,
                );
                if e.is_finite() {
                    Ok(e)
                } else {
                    Err(FitError::NotFinite {
                        what: format!(
                            "the model's void ratio at line {} ({} kPa, branch {})",
                            p.line,
                            readable(p.sigma_kpa),
                            p.branch
                        ),
                    })
                }
            })
            .collect()
    }

    /// The residuals `e_model(σᵢ) − eᵢ` of every residual row ([`Problem::residual_rows`]) for
    /// these parameters.
    ///
    /// # Errors
    /// As [`Problem::simulate`] and [`Problem::model_void_ratios`].
    pub fn residuals_of(&self, params: &Params) -> Result<Vec<f64>, FitError> {
        let run = self.simulate(params)?;
        let model = self.model_void_ratios(&run)?;
        Ok(self.rows.iter().map(|&k| model[k] - self.data.points[k].void_ratio).collect())
    }

    /// The residual function of the problem: `e_model(σᵢ) − eᵢ` for every residual row, for
    /// these values of the free parameters (SI, in the order of [`Problem::free`]; fixed and
    /// tied parameters as in [`Problem::params_of`]). This is the function the fit minimises
    /// (with the loss), and the one an outside optimiser should drive to compare with it.
    ///
    /// # Errors
    /// [`FitError::Shape`] for a wrong number of values, else as [`Problem::residuals_of`].
    pub fn residuals(&self, values: &[f64]) -> Result<Vec<f64>, FitError> {
        check_values(&self.coordinates, values)?;
        self.residuals_of(&self.params_of(values))
    }

    /// The cost `½ f² Σ ρ((rᵢ/f)²)` of residuals under the problem's loss (`f = f_scale`;
    /// for the linear loss `½ Σ rᵢ²`).
    pub fn cost(&self, residuals: &[f64]) -> f64 {
        cost(self.config.loss, self.config.f_scale, residuals)
    }
}

/// The rows of an oedometer test that are residuals: every row but a first row at zero
/// stress, which defines e₀ (its residual is zero by construction and carries no
/// information).
pub(crate) fn residual_rows(data: &Measurements) -> Vec<usize> {
    data.points.iter().filter(|p| !(p.index == 0 && p.sigma_kpa == 0.0)).map(|p| p.index).collect()
}

/// The coordinates of the free parameters of `config` (start values: the base material's) and
/// its ties, in the ratio of their start values.
pub(crate) fn free_coordinates(config: &FitConfig) -> (Vec<Coordinate>, Vec<TiedParam>) {
    let start = config.base.params;
    let coordinates =
        config.free.iter().map(|&p| Coordinate::new(p, p.get(&start), config)).collect();
    let ties = config
        .ties
        .iter()
        .map(|t| TiedParam {
            param: t.param,
            target: t.target,
            ratio: t.param.get(&start) / t.target.get(&start),
        })
        .collect();
    (coordinates, ties)
}

/// Every parameter: `base` with the free ones at `values` and the tied ones following them.
pub(crate) fn params_with(
    base: &Params,
    coordinates: &[Coordinate],
    ties: &[TiedParam],
    values: &[f64],
) -> Params {
    let mut p = *base;
    for (c, &v) in coordinates.iter().zip(values) {
        c.param.set(&mut p, v);
    }
    for t in ties {
        let v = t.ratio * t.target.get(&p);
        t.param.set(&mut p, v);
    }
    p
}

/// One finite value per free parameter, or the error that says what is wrong.
pub(crate) fn check_values(coordinates: &[Coordinate], values: &[f64]) -> Result<(), FitError> {
    if values.len() != coordinates.len() {
        return Err(FitError::Shape {
            what: format!("{} values", values.len()),
            expected: format!(
                "one value per free parameter ({}: {})",
                coordinates.len(),
                coordinates.iter().map(|c| c.param.name()).collect::<Vec<_>>().join(", ")
            ),
        });
    }
    if let Some((c, v)) = coordinates.iter().zip(values).find(|(_, v)| !v.is_finite()) {
        return Err(FitError::Parameter {
            name: c.param.name(),
            value: *v,
            expected: "a finite number",
        });
    }
    Ok(())
}

/// The parameters as a valid law, or the error naming the one that is not.
pub(crate) fn validate(params: &Params) -> Result<(), FitError> {
    params.validate().map_err(|e| match e {
        LawError::InvalidParameter { name, value, expected } => {
            FitError::Parameter { name, value, expected }
        }
        other => FitError::Simulation { input: true, message: other.to_string() },
    })
}

/// `½ f² Σ ρ((rᵢ/f)²)`.
pub(crate) fn cost(loss: Loss, f: f64, r: &[f64]) -> f64 {
    match loss {
        Loss::Linear => 0.5 * r.iter().map(|x| x * x).sum::<f64>(),
        _ => 0.5 * f * f * r.iter().map(|x| loss.rho((x / f) * (x / f))[0]).sum::<f64>(),
    }
}

/// A scene name from a file stem: no path separators, never empty.
fn sanitize(name: &str) -> String {
    let s: String = name.chars().map(|c| if c == '/' || c == '\\' { '_' } else { c }).collect();
    if s.is_empty() { "data".into() } else { s }
}

/// The value of a branch's history at `x` of a key that runs monotonically along it,
/// interpolated linearly in the key on the first segment that brackets it; outside the
/// branch's range (by round-off at its ends), the nearer end's value.
pub(crate) fn interpolate<P>(
    branch: &[P],
    x: f64,
    key: impl Fn(&P) -> f64,
    value: impl Fn(&P) -> f64,
) -> f64 {
    for w in branch.windows(2) {
        let (a, b) = (key(&w[0]), key(&w[1]));
        if (a - x) * (b - x) <= 0.0 {
            if a == b {
                return value(&w[0]);
            }
            let t = (x - a) / (b - a);
            return value(&w[0]) + t * (value(&w[1]) - value(&w[0]));
        }
    }
    let nearest = branch.iter().min_by(|p, q| (key(p) - x).abs().total_cmp(&(key(q) - x).abs()));
    nearest.map_or(f64::NAN, value)
}
