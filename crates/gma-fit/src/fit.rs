//! The fit itself: a seeded multi-start of the bounded Levenberg–Marquardt iteration, then the
//! analysis of the best optimum, gathered into a [`FitReport`] (what `fit.json` holds) and a
//! [`FitOutcome`] (the report with the fitted parameters, scene and history).

use std::time::Instant;

use gma_law::Params;
use gma_scene::{RunOutput, Scene, readable};
use serde::{Deserialize, Serialize};

use crate::FitError;
use crate::config::{FitConfig, Loss};
use crate::data::{Branch, BranchKind, Measurements};
use crate::lm::Status;
use crate::optimum::{FitProgress, RunOptions, optimise, run_starts};
use crate::problem::{Coordinate, Problem, Space};

/// One parameter of the fitted material.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParameterReport {
    /// Its name (`Param::name`).
    pub name: String,
    /// Its SI unit.
    pub unit: String,
    /// Whether it was fitted (free).
    pub fitted: bool,
    /// The free parameter it was tied to, if any.
    pub tied_to: Option<String>,
    /// The coordinate it was fitted in (free parameters only).
    pub space: Option<Space>,
    /// The start value (the material's).
    pub start: f64,
    /// The final value.
    pub value: f64,
    /// The lower bound (free parameters; `None`: unbounded below).
    pub lower: Option<f64>,
    /// The upper bound (free parameters; `None`: unbounded above).
    pub upper: Option<f64>,
    /// Whether it ended on a bound: it is held there, gets no standard error or profile, and
    /// the other parameters' are conditional on it.
    pub at_bound: bool,
    /// Its standard error (SI), from the Jacobian at the optimum with the directions the data
    /// do not determine projected out; `None` when not determined, on a bound or not free.
    pub standard_error: Option<f64>,
    /// The standard error over the value.
    pub relative_standard_error: Option<f64>,
    /// The standard error the plain pseudo-inverse `s²(JᵀJ)⁺` gives (every singular value
    /// above `RANK_RCOND` of the largest kept), for comparison: the undetermined directions
    /// leak into it.
    pub unprojected_standard_error: Option<f64>,
    /// Its profile-likelihood interval (identifiable parameters only).
    pub profile: Option<ProfileReport>,
    /// Whether the data determine it (free parameters not on a bound only).
    pub identifiable: Option<bool>,
}

/// The profile-likelihood interval of a parameter: where the sum of squares, minimised over
/// the other free parameters with this one fixed, stays within `level · s²` of its minimum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProfileReport {
    /// The level, `χ²₁(0.683) = 1`: the interval of one standard deviation.
    pub level: f64,
    /// The lower end (SI); `None`: the sum of squares stays within the level down to the
    /// bound or `PROFILE_RANGE` in the fitted coordinate (or a refit failed).
    pub lower: Option<f64>,
    /// The upper end (SI), as `lower`.
    pub upper: Option<f64>,
    /// Half the interval's width in the fitted coordinate (in `ln p` for a log coordinate:
    /// comparable with the relative standard error), when both ends are found.
    pub half_width: Option<f64>,
    /// The refits: the parameter's value and the sum of squares' rise there.
    pub points: Vec<ProfilePoint>,
}

/// One refit of a profile.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProfilePoint {
    /// The parameter's value (SI).
    pub value: f64,
    /// `(SSR − SSR_min) / s²` with the other free parameters refitted.
    pub delta_ssr: f64,
}

/// A parameter the data do not determine.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NotIdentifiable {
    /// Its name.
    pub name: String,
    /// Why.
    pub why: String,
}

/// A point whose residual stands out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Outlier {
    /// Its 0-based data row.
    pub index: usize,
    /// Its line in the file.
    pub line: usize,
    /// Its stress (kPa).
    pub sigma_kpa: f64,
    /// Its measured void ratio.
    pub void_ratio: f64,
    /// The model's void ratio there.
    pub model_void_ratio: f64,
    /// The residual `e_model − e`.
    pub residual: f64,
    /// The externally studentized residual: the residual in standard deviations of the
    /// other points' residuals, corrected for its leverage.
    pub standard_deviations: f64,
}

/// One measured point with the fitted model there.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PointReport {
    /// Its 0-based data row.
    pub index: usize,
    /// Its line in the file.
    pub line: usize,
    /// Its branch.
    pub branch: usize,
    /// Its stress (kPa).
    pub sigma_kpa: f64,
    /// Its axial strain `Δh/h₀`.
    pub strain: f64,
    /// Its void ratio.
    pub void_ratio: f64,
    /// The model's void ratio at its stress on its branch.
    pub model_void_ratio: f64,
    /// The residual (`None` for the first row, which defines e₀).
    pub residual: Option<f64>,
    /// The residual in standard deviations (as [`Outlier::standard_deviations`]).
    pub standard_deviations: Option<f64>,
}

/// One start of the multi-start.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StartReport {
    /// Its number (0: the material's values).
    pub index: usize,
    /// The free parameters' values it started from (SI).
    pub from: Vec<f64>,
    /// Where it ended (SI).
    pub to: Vec<f64>,
    /// Why it stopped.
    pub status: Status,
    /// Whether it converged: its projected gradient is small (`Status::converged`).
    pub converged: bool,
    /// The largest coordinate of the Gauss–Newton step where it stopped (over the
    /// coordinates not held at a bound).
    pub gauss_newton_step: Option<f64>,
    /// The decrease of the sum of squares that step promises, over `s²`.
    pub promised_decrease: Option<f64>,
    /// Iterations (Jacobians) it took.
    pub iterations: usize,
    /// Its final cost.
    pub cost: Option<f64>,
    /// Its final RMS void-ratio residual.
    pub rms_void_ratio: Option<f64>,
}

/// Everything `fit.json` holds: plain data, serialisable, for any front end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitReport {
    /// The test's name.
    pub test: String,
    /// The RMS of the void-ratio residuals at the optimum.
    pub rms_void_ratio: f64,
    /// The largest |residual|.
    pub max_abs_residual: f64,
    /// The loss minimised.
    pub loss: Loss,
    /// Its scale (void ratio).
    pub f_scale: f64,
    /// The cost at the optimum (`½ f² Σ ρ`).
    pub cost: f64,
    /// The residual standard deviation `s = √(Σ w r² / (m − n))` (weights of the loss).
    pub residual_sd: f64,
    /// Number of residuals `m`.
    pub n_points: usize,
    /// Number of free parameters `n`.
    pub n_free: usize,
    /// `m − n`.
    pub dof: usize,
    /// The initial void ratio (the data's first row).
    pub initial_void_ratio: f64,
    /// `N_θ` of the simulations.
    pub n_theta: usize,
    /// Largest strain step of the simulations.
    pub max_step: f64,
    /// Every parameter of the material, fitted or not, in `Param::ALL` order.
    pub parameters: Vec<ParameterReport>,
    /// The names of the free parameters, the order of `correlation`, `singular_values`
    /// and `StartReport::from`.
    pub free: Vec<String>,
    /// The correlation matrix of the free parameters at the optimum (`None` where one of the
    /// two has no standard error at all: the residuals do not depend on it, or it lies in a
    /// null direction of the Jacobian).
    pub correlation: Vec<Vec<Option<f64>>>,
    /// Singular values of the Jacobian of the (loss-weighted) residuals in the fitted
    /// coordinates (∂r/∂ln p for log coordinates), largest first.
    pub singular_values: Vec<f64>,
    /// The free parameters the data do not determine, with why.
    pub not_identifiable: Vec<NotIdentifiable>,
    /// The points flagged as outliers.
    pub outliers: Vec<Outlier>,
    /// The flag's threshold (standard deviations).
    pub outlier_threshold: f64,
    /// The starts.
    pub starts: Vec<StartReport>,
    /// The start that gave the optimum.
    pub best_start: usize,
    /// Whether that start converged (its projected gradient is small).
    pub converged: bool,
    /// Simulations run in all (the profiles' included).
    pub n_simulations: usize,
    /// Simulations run for the profiles.
    pub profile_simulations: usize,
    /// Wall time of the fit (s).
    pub wall_s: f64,
    /// The test's branches.
    pub branches: Vec<Branch>,
    /// Every data point with the model there.
    pub points: Vec<PointReport>,
    /// Things the user should know (the data's shape, flags, parameters on bounds).
    pub notes: Vec<String>,
}

/// A completed fit: the report, and what it describes.
#[derive(Debug, Clone)]
pub struct FitOutcome {
    /// The report.
    pub report: FitReport,
    /// The fitted parameters.
    pub params: Params,
    /// The scene that reproduces the fitted curve (the test's program, the fitted material).
    pub scene: Scene,
    /// The fitted model's history.
    pub history: RunOutput,
}

/// A small seeded generator (SplitMix64) for the starts and for synthetic noise: the same seed
/// gives the same numbers on every platform.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator from a seed.
    pub fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform number in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A standard normal number (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u1 = 1.0 - self.uniform();
        let u2 = self.uniform();
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// How far the random starts go from the material's values: a factor of up to 3 either way in
/// a log coordinate, ±50 % of the scale in a linear one.
const START_SPREAD_LOG: f64 = 1.0986122886681098; // ln 3
const START_SPREAD_LINEAR: f64 = 0.5;

/// The start points of the multi-start, in the fitted coordinates (the first is the
/// material's values; public so that an outside optimiser can start from the same points).
pub fn start_points(coords: &[Coordinate], starts: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rng = SplitMix64::new(seed);
    (0..starts)
        .map(|k| {
            coords
                .iter()
                .map(|c| {
                    let x0 = c.to_x(c.start);
                    let (lo, hi) = c.x_bounds();
                    if k == 0 {
                        return x0;
                    }
                    let spread = match c.space {
                        Space::Log => START_SPREAD_LOG,
                        Space::Linear => START_SPREAD_LINEAR,
                    };
                    (x0 + spread * (2.0 * rng.uniform() - 1.0)).clamp(lo, hi)
                })
                .collect()
        })
        .collect()
}

pub(crate) fn rms(r: &[f64]) -> f64 {
    (r.iter().map(|x| x * x).sum::<f64>() / r.len().max(1) as f64).sqrt()
}

/// Fits the configuration to the data.
///
/// # Errors
/// As [`Problem::new`] and [`Problem::fit`].
pub fn fit(data: Measurements, config: &FitConfig) -> Result<FitOutcome, FitError> {
    Problem::new(data, config)?.fit()
}

impl Problem {
    /// Runs the multi-start fit and analyses its best optimum.
    ///
    /// # Errors
    /// [`FitError::StartValues`] when the material's own values cannot be simulated;
    /// [`FitError::Simulation`] when the optimum cannot be simulated again.
    pub fn fit(&self) -> Result<FitOutcome, FitError> {
        self.fit_with(None, &|_| {})
    }

    /// The seeded starts `only` (all when None) without the analysis of an optimum: the
    /// task of one start when the starts of a fit are spread over several machines (the
    /// best of them is then analysed by [`Problem::fit_with`] on that start alone).
    ///
    /// # Errors
    /// When the start values cannot be evaluated, or `only` names no start.
    pub fn run_starts(&self, only: Option<&[usize]>) -> Result<Vec<StartReport>, FitError> {
        let run = RunOptions { only, progress: &|_| {} };
        Ok(run_starts(
            &|v: &[f64]| self.residuals(v),
            self.coordinates(),
            self.config(),
            self.residual_rows().len() - self.coordinates().len(),
            Some(rms),
            run,
        )?
        .starts)
    }

    /// [`Problem::fit`], running only the seeded starts `only` (all when None; the
    /// points are those of the whole multi-start, so the best of several runs over disjoint
    /// starts is the whole fit's), and reporting its progress to `progress` (from the threads the starts
    /// run on).
    ///
    /// # Errors
    /// As [`Problem::fit`].
    pub fn fit_with(
        &self,
        only: Option<&[usize]>,
        progress: &(dyn Fn(FitProgress) + Sync),
    ) -> Result<FitOutcome, FitError> {
        let clock = Instant::now();
        let first_simulation = self.simulations();
        let coords = self.coordinates().to_vec();
        let config = self.config();
        let opt = optimise(
            &|v: &[f64]| self.residuals(v),
            &coords,
            config,
            self.residual_rows().len() - coords.len(),
            &|| self.simulations(),
            Some(rms),
            RunOptions { only, progress },
        )?;
        let best_start = opt.best_start;
        let analysis = &opt.analysis;
        let params = self.params_of(&opt.values);
        let history = self.simulate(&params)?;
        let model = self.model_void_ratios(&history)?;
        let rows = self.residual_rows();
        let points = &self.data().points;
        let r: Vec<f64> = rows.iter().map(|&k| model[k] - points[k].void_ratio).collect();
        let names: Vec<&str> = coords.iter().map(|c| c.param.name()).collect();

        let mut notes = Vec::new();
        let data = self.data();
        let branch_text: Vec<String> = data
            .branches
            .iter()
            .map(|b| match b.kind {
                BranchKind::Loading => format!("loading to {} kPa", readable(b.end_kpa)),
                BranchKind::Unloading if b.end_kpa == 0.0 => "unloading to 0 (S22 = 0)".to_owned(),
                BranchKind::Unloading => format!("unloading to {} kPa", readable(b.end_kpa)),
            })
            .collect();
        notes.push(format!("{} branches: {}", data.branches.len(), branch_text.join(", ")));
        if rows.len() < points.len() {
            notes.push(format!(
                "line {}: the first row defines e₀ = {} and is not a residual",
                points[0].line, data.initial_void_ratio
            ));
        }
        if !data.void_ratio_measured {
            notes.push(
                "no void_ratio column: void ratios computed from the strain, e = (1 + e₀)(1 − ε) − 1"
                    .into(),
            );
        }
        let (parameters, not_identifiable) =
            opt.parameters(&coords, self.ties(), &self.start(), &params, &mut notes);

        let mut standardized: Vec<Option<f64>> = vec![None; points.len()];
        for (i, &k) in rows.iter().enumerate() {
            standardized[k] = analysis.studentized[i];
        }
        let mut residual_of: Vec<Option<f64>> = vec![None; points.len()];
        for (i, &k) in rows.iter().enumerate() {
            residual_of[k] = Some(r[i]);
        }
        let point_reports: Vec<PointReport> = points
            .iter()
            .map(|p| PointReport {
                index: p.index,
                line: p.line,
                branch: p.branch,
                sigma_kpa: p.sigma_kpa,
                strain: p.strain,
                void_ratio: p.void_ratio,
                model_void_ratio: model[p.index],
                residual: residual_of[p.index],
                standard_deviations: standardized[p.index],
            })
            .collect();
        let outliers: Vec<Outlier> = point_reports
            .iter()
            .filter_map(|p| {
                let z = p.standard_deviations?;
                (z.abs() > config.outlier_threshold).then(|| Outlier {
                    index: p.index,
                    line: p.line,
                    sigma_kpa: p.sigma_kpa,
                    void_ratio: p.void_ratio,
                    model_void_ratio: p.model_void_ratio,
                    residual: p.residual.unwrap_or(0.0),
                    standard_deviations: z,
                })
            })
            .collect();
        for o in &outliers {
            notes.push(format!(
                "line {}: an outlier ({} kPa, e = {}: residual {:+.5}, {:.1} standard deviations){}",
                o.line,
                readable(o.sigma_kpa),
                readable(o.void_ratio),
                o.residual,
                o.standard_deviations,
                if config.loss == Loss::Linear {
                    "; loss = \"soft_l1\" keeps such points from dragging the fit"
                } else {
                    ""
                }
            ));
        }
        opt.closing_notes(&not_identifiable, &mut notes);
        let converged = opt.best.status.converged();
        let scene = self.scene_with(&params);
        let report = FitReport {
            test: data.name.clone(),
            rms_void_ratio: rms(&r),
            max_abs_residual: r.iter().fold(0.0, |a, b| a.max(b.abs())),
            loss: config.loss,
            f_scale: config.f_scale,
            cost: self.cost(&r),
            residual_sd: analysis.sd,
            n_points: r.len(),
            n_free: coords.len(),
            dof: analysis.dof,
            initial_void_ratio: data.initial_void_ratio,
            n_theta: history.n_theta,
            max_step: config.max_step,
            parameters,
            free: names.iter().map(|s| (*s).to_owned()).collect(),
            correlation: analysis.correlation.clone(),
            singular_values: analysis.singular_values.clone(),
            not_identifiable,
            outliers,
            outlier_threshold: config.outlier_threshold,
            starts: opt.starts.clone(),
            best_start,
            converged,
            n_simulations: self.simulations() - first_simulation,
            profile_simulations: opt.profile_simulations,
            wall_s: clock.elapsed().as_secs_f64(),
            branches: data.branches.clone(),
            points: point_reports,
            notes,
        };
        Ok(FitOutcome { report, params, scene, history })
    }
}
