//! The part of a fit that does not depend on what is measured: the seeded multi-start of the
//! bounded Levenberg–Marquardt iteration on a residual function, the analysis of its best
//! optimum (Jacobian, standard errors, profiles) and the report of every parameter. The fit of
//! one oedometer test (`fit.rs`) and the joint fit of several tests (`joint.rs`) share it.

use gma_law::{Param, Params};
use rayon::prelude::*;

use crate::FitError;
use crate::config::FitConfig;
use crate::fit::{
    NotIdentifiable, ParameterReport, ProfilePoint, ProfileReport, StartReport, start_points,
};
use crate::lm::{self, Settings, Status};
use crate::problem::{Coordinate, Space, TiedParam};
use crate::{profile, stats};

/// A residual function of the free parameters' values (SI).
pub(crate) type ResidualFn<'a> = dyn Fn(&[f64]) -> Result<Vec<f64>, FitError> + Sync + 'a;

/// What a running fit reports as it goes (`gma fit` shows it on a terminal, or writes a JSON
/// line per start).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
#[serde(tag = "event", rename_all = "snake_case")]
pub enum FitProgress {
    /// A start accepted a step of its iteration.
    Iteration {
        /// The start (0: the material's values).
        start: usize,
        /// Its iteration (1-based).
        iteration: usize,
        /// The cost after the step.
        cost: f64,
    },
    /// A start ended.
    StartDone {
        /// The start.
        start: usize,
        /// Why it stopped.
        status: Status,
        /// Its iterations.
        iterations: usize,
        /// Its final cost (infinite when it could not start).
        cost: f64,
    },
}

/// Which starts to run, and whom to tell how they go.
#[derive(Clone, Copy)]
pub(crate) struct RunOptions<'a> {
    /// Only these of the seeded starts (all when None).
    pub only: Option<&'a [usize]>,
    /// Called as the starts go.
    pub progress: &'a (dyn Fn(FitProgress) + Sync),
}

/// The best optimum of a multi-start and what its Jacobian says.
pub(crate) struct Optimum {
    /// Every start.
    pub starts: Vec<StartReport>,
    /// The start that reached the lowest cost.
    pub best_start: usize,
    /// Its outcome.
    pub best: lm::Outcome,
    /// The free parameters' values there (SI).
    pub values: Vec<f64>,
    /// Whether each free coordinate ended on a bound.
    pub on_bound: Vec<bool>,
    /// The analysis of the Jacobian there.
    pub analysis: stats::Analysis,
    /// The profile of each parameter with a standard error.
    pub profiles: Vec<Option<profile::Profile>>,
    /// The simulations the profiles took.
    pub profile_simulations: usize,
    /// The cost at the optimum.
    pub cost_hat: f64,
}

/// The starts of a multi-start and the best of them.
pub(crate) struct Starts {
    /// Every start run.
    pub starts: Vec<StartReport>,
    /// The start that reached the lowest cost, and its outcome (None when no start could be
    /// simulated at its first point).
    pub best: Option<(usize, lm::Outcome)>,
}

/// The iteration's settings of `config` for `dof` degrees of freedom.
fn settings(config: &FitConfig, dof: usize) -> Settings {
    Settings {
        max_iterations: config.max_iterations,
        ftol: config.ftol,
        xtol: config.xtol,
        gtol: config.gtol,
        diff_step: config.diff_step,
        loss: config.loss,
        f_scale: config.f_scale,
        stat_tol: config.stat_tol,
        dof,
    }
}

/// Runs the seeded starts of `config` (those of `run.only`) on `residuals` (a function of the
/// free parameters' values, SI) over `coords`; `dof` is the number of residuals minus the
/// number of free parameters; `rms` is the RMS a start reports (`None`: the residuals are
/// weighted and their RMS means nothing on its own).
///
/// # Errors
/// [`FitError::StartValues`] when the start values cannot be evaluated;
/// [`FitError::Shape`] when `run.only` names no start.
pub(crate) fn run_starts(
    residuals: &ResidualFn<'_>,
    coords: &[Coordinate],
    config: &FitConfig,
    dof: usize,
    rms: Option<fn(&[f64]) -> f64>,
    run: RunOptions<'_>,
) -> Result<Starts, FitError> {
    let RunOptions { only, progress } = run;
    let bounds: Vec<(f64, f64)> = coords.iter().map(|c| c.x_bounds()).collect();
    let values =
        |x: &[f64]| -> Vec<f64> { coords.iter().zip(x).map(|(c, &v)| c.from_x(v)).collect() };

    // The start values must run: anything else is a problem of the input.
    let start: Vec<f64> = coords.iter().map(|c| c.start).collect();
    if let Err(e) = residuals(&start) {
        return Err(FitError::StartValues { input: e.is_input(), message: e.to_string() });
    }
    let residual_fn = |x: &[f64]| residuals(&values(x)).ok();
    let settings = settings(config, dof);
    let mut starts = Vec::new();
    let mut best: Option<(usize, lm::Outcome)> = None;
    // The starts run in parallel (each one's Jacobian columns too): their trial steps are
    // sequential, and another start keeps the cores busy meanwhile. Each start is
    // deterministic, so the result does not depend on the scheduling.
    // `only` picks some of the seeded starts (the same points as in the whole multi-start), so
    // that the starts can run as separate tasks and their best is the whole fit's best.
    let points: Vec<(usize, Vec<f64>)> = start_points(coords, config.starts, config.seed)
        .into_iter()
        .enumerate()
        .filter(|(k, _)| only.is_none_or(|o| o.contains(k)))
        .collect();
    if points.is_empty() {
        return Err(FitError::Shape {
            what: format!("starts {:?}", only.unwrap_or(&[])),
            expected: format!("start numbers below fit.starts = {}", config.starts),
        });
    }
    let outcomes: Vec<lm::Outcome> = points
        .par_iter()
        .map(|(start, x0)| {
            let start = *start;
            let observe =
                |iteration, cost| progress(FitProgress::Iteration { start, iteration, cost });
            let out = lm::minimize_observed(&residual_fn, x0, &bounds, &settings, &observe);
            progress(FitProgress::StartDone {
                start,
                status: out.status,
                iterations: out.iterations,
                cost: out.cost,
            });
            out
        })
        .collect();
    for ((k, x0), out) in points.into_iter().zip(outcomes) {
        let ok = out.status != Status::StartFailed;
        starts.push(StartReport {
            index: k,
            from: values(&x0),
            to: values(&out.x),
            status: out.status,
            converged: out.status.converged(),
            gauss_newton_step: out.stationarity.map(|s| s.step),
            promised_decrease: out.stationarity.and_then(|s| s.promised),
            iterations: out.iterations,
            cost: ok.then_some(out.cost),
            rms_void_ratio: rms.filter(|_| ok).map(|f| f(&out.r)),
        });
        if ok && best.as_ref().is_none_or(|(_, b)| out.cost < b.cost) {
            best = Some((k, out));
        }
    }
    Ok(Starts { starts, best })
}

/// Runs the multi-start ([`run_starts`]) and analyses the best optimum; `simulations` counts
/// the simulations run so far.
///
/// # Errors
/// As [`run_starts`]; [`FitError::Simulation`] when the Jacobian at the optimum cannot be
/// computed; [`FitError::NotFinite`] when its SVD fails.
pub(crate) fn optimise(
    residuals: &ResidualFn<'_>,
    coords: &[Coordinate],
    config: &FitConfig,
    dof: usize,
    simulations: &dyn Fn() -> usize,
    rms: Option<fn(&[f64]) -> f64>,
    run: RunOptions<'_>,
) -> Result<Optimum, FitError> {
    let Starts { starts, best } = run_starts(residuals, coords, config, dof, rms, run)?;
    let Some((best_start, best)) = best else {
        return Err(FitError::Simulation {
            input: false,
            message: "no start could be simulated at its first point".into(),
        });
    };
    let bounds: Vec<(f64, f64)> = coords.iter().map(|c| c.x_bounds()).collect();
    let values =
        |x: &[f64]| -> Vec<f64> { coords.iter().zip(x).map(|(c, &v)| c.from_x(v)).collect() };
    let residual_fn = |x: &[f64]| residuals(&values(x)).ok();
    let settings = settings(config, dof);
    let r = &best.r;
    let names: Vec<&str> = coords.iter().map(|c| c.param.name()).collect();
    let log: Vec<bool> = coords.iter().map(|c| c.space == Space::Log).collect();
    let jac =
        lm::jacobian(&residual_fn, &best.x, r, &bounds, config.diff_step).ok_or_else(|| {
            FitError::Simulation {
                input: false,
                message: "the Jacobian at the optimum cannot be computed (a simulation next to it \
                      fails on both sides)"
                    .into(),
            }
        })?;
    let on_bound: Vec<bool> =
        (0..coords.len()).map(|j| best.x[j] <= bounds[j].0 || best.x[j] >= bounds[j].1).collect();
    let analysis = stats::analyse(&jac, r, config.loss, config.f_scale, &names, &log, &on_bound)
        .ok_or_else(|| FitError::NotFinite {
            what: "the SVD of the Jacobian at the optimum".into(),
        })?;

    // The profile of every parameter with a standard error, in parallel.
    let before_profiles = simulations();
    let cost_hat = crate::problem::cost(config.loss, config.f_scale, r);
    let s2 = analysis.sd * analysis.sd;
    let profiles: Vec<Option<profile::Profile>> = (0..coords.len())
        .into_par_iter()
        .map(|j| {
            let se = analysis.se_x[j]?;
            let slope: Vec<f64> = (0..coords.len())
                .map(|i| analysis.cov_x[i][j] / analysis.cov_x[j][j])
                .map(|v| if v.is_finite() { v } else { 0.0 })
                .collect();
            Some(profile::profile(
                &residual_fn,
                &best.x,
                cost_hat,
                &bounds,
                j,
                &settings,
                s2,
                se,
                &slope,
            ))
        })
        .collect();
    let profile_simulations = simulations() - before_profiles;
    Ok(Optimum {
        starts,
        best_start,
        values: values(&best.x),
        best,
        on_bound,
        analysis,
        profiles,
        profile_simulations,
        cost_hat,
    })
}

impl Optimum {
    /// The report of every parameter of the material in `Param::ALL` order (`start`: the
    /// material's values, `params`: the fitted ones), the free parameters the data do not
    /// determine, and the notes on bounds and profiles, pushed onto `notes`.
    pub fn parameters(
        &self,
        coords: &[Coordinate],
        ties: &[TiedParam],
        start: &Params,
        params: &Params,
        notes: &mut Vec<String>,
    ) -> (Vec<ParameterReport>, Vec<NotIdentifiable>) {
        let analysis = &self.analysis;
        let s2 = analysis.sd * analysis.sd;
        let mut parameters = Vec::new();
        let mut not_identifiable = Vec::new();
        for p in Param::ALL {
            let value = p.get(params);
            let mut report = ParameterReport {
                name: p.name().into(),
                unit: p.unit().into(),
                fitted: false,
                tied_to: None,
                space: None,
                start: p.get(start),
                value,
                lower: None,
                upper: None,
                at_bound: false,
                standard_error: None,
                relative_standard_error: None,
                unprojected_standard_error: None,
                profile: None,
                identifiable: None,
            };
            if let Some(t) = ties.iter().find(|t| t.param == p) {
                report.tied_to = Some(t.target.name().into());
            }
            if let Some(j) = coords.iter().position(|c| c.param == p) {
                let c = &coords[j];
                report.fitted = true;
                report.space = Some(c.space);
                // A log coordinate's implicit lower bound 0 is no bound in the coordinate.
                let no_lower = c.space == Space::Log && c.lower == 0.0;
                report.lower = (c.lower.is_finite() && !no_lower).then_some(c.lower);
                report.upper = c.upper.is_finite().then_some(c.upper);
                report.at_bound = self.on_bound[j];
                if report.at_bound {
                    notes.push(format!(
                        "{} ended on its bound ({value:e}): it is held there, has no standard \
                         error or profile, and the others' are conditional on it",
                        p.name()
                    ));
                }
                let to_si = |se: f64| match c.space {
                    Space::Log => value * se,
                    Space::Linear => c.scale * se,
                };
                report.standard_error = analysis.se_x[j].map(to_si);
                report.relative_standard_error =
                    report.standard_error.filter(|_| value != 0.0).map(|se| se / value.abs());
                report.unprojected_standard_error = analysis.unprojected_se_x[j].map(to_si);
                if let Some(pr) = &self.profiles[j] {
                    report.profile = Some(ProfileReport {
                        level: profile::PROFILE_LEVEL,
                        lower: pr.lower.map(|x| c.from_x(x)),
                        upper: pr.upper.map(|x| c.from_x(x)),
                        half_width: pr.lower.zip(pr.upper).map(|(a, b)| 0.5 * (b - a)),
                        points: pr
                            .points
                            .iter()
                            .map(|&(x, d)| ProfilePoint { value: c.from_x(x), delta_ssr: d })
                            .collect(),
                    });
                    if let Some((lower, _)) = &pr.lower_cost {
                        notes.push(format!(
                            "the profile of {} found a sum of squares {:.3} s² below the \
                             optimum's: the fit had not reached the minimum",
                            p.name(),
                            2.0 * (self.cost_hat - lower) / s2
                        ));
                    }
                }
                if !self.on_bound[j] {
                    report.identifiable = Some(analysis.unidentified[j].is_none());
                }
                if let Some(why) = &analysis.unidentified[j] {
                    not_identifiable
                        .push(NotIdentifiable { name: p.name().into(), why: why.clone() });
                }
            }
            parameters.push(report);
        }
        (parameters, not_identifiable)
    }

    /// The closing notes: the parameters the data do not determine, and whether the best
    /// start converged.
    pub fn closing_notes(&self, not_identifiable: &[NotIdentifiable], notes: &mut Vec<String>) {
        for u in not_identifiable {
            notes.push(format!("{} is not identifiable: {}", u.name, u.why));
        }
        if !self.best.status.converged() {
            let promise = self
                .best
                .stationarity
                .and_then(|s| s.promised)
                .map(|p| format!(": the Gauss–Newton step still promises {p:.3} s²"))
                .unwrap_or_default();
            notes.push(format!(
                "the best start ({}) stopped ({}) before its projected gradient was small{promise}",
                self.best_start,
                self.best.status.name()
            ));
        }
    }
}
