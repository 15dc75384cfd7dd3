//! The joint fit of several tests with one parameter set: oedometer tests (in the plane or in
//! space) and drained triaxial tests (in space), each test's residuals weighted so that every
//! measured curve counts alike (`docs/calibration.md`, "Several tests, and triaxial tests").

use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use gma_homogenizer::Material;
use gma_homogenizer::SolidGrid;
use gma_law::Params;
use gma_scene::{Dimension, RunOutput, Scene, SceneError, SolidRunOutput, readable};
use gma_solver::{Quantity, SolidHistoryPoint, SolidPoint, SolidStage};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::FitError;
use crate::config::{FitConfig, Loss};
use crate::data::{BranchKind, DataError, Measurements};
use crate::fit::{NotIdentifiable, ParameterReport, StartReport, rms};
use crate::optimum::{FitProgress, RunOptions, optimise, run_starts};
use crate::problem::{
    Coordinate, Problem, TiedParam, check_values, free_coordinates, interpolate, params_with,
    residual_rows, validate,
};
use crate::triaxial::{TriaxialData, is_triaxial_header};

/// The axial strain an oedometric loading in space is driven towards (it stops at its stress
/// long before): half the specimen's height.
const OEDOMETER_DRIVE_EPS1: f64 = 0.5;

/// A measured test of either kind.
#[derive(Debug, Clone, PartialEq)]
pub enum TestData {
    /// An oedometer test (stress, strain and/or void ratio).
    Oedometer(Measurements),
    /// A drained triaxial compression test.
    Triaxial(TriaxialData),
}

impl TestData {
    /// Reads a test file, telling the kind by its header: a triaxial test names
    /// `eps1_percent` or `q_kpa`, an oedometer test its stress column. `initial_void_ratio`
    /// is for oedometer data without a void-ratio column.
    ///
    /// # Errors
    /// A [`DataError`] naming the line, column and value.
    pub fn from_path(
        path: impl AsRef<std::path::Path>,
        initial_void_ratio: Option<f64>,
    ) -> Result<Self, DataError> {
        let (text, name) = crate::data::read_file(path.as_ref())?;
        Self::from_text(&text, &name, initial_void_ratio)
    }

    /// A test from its CSV text, telling the kind by the header as [`TestData::from_path`].
    ///
    /// # Errors
    /// A [`DataError`] naming the line, column and value.
    pub fn from_text(
        text: &str,
        name: &str,
        initial_void_ratio: Option<f64>,
    ) -> Result<Self, DataError> {
        let header: Vec<&str> = text
            .lines()
            .find(|l| !l.trim_start().starts_with('#'))
            .unwrap_or("")
            .split(',')
            .map(str::trim)
            .collect();
        if is_triaxial_header(&header) {
            TriaxialData::from_csv(text, name).map(Self::Triaxial)
        } else {
            Measurements::from_csv(text, name, initial_void_ratio).map(Self::Oedometer)
        }
    }

    /// The test's name.
    pub fn name(&self) -> &str {
        match self {
            Self::Oedometer(m) => &m.name,
            Self::Triaxial(t) => &t.name,
        }
    }
}

/// One test of a joint problem, ready to simulate.
#[derive(Debug)]
enum Part {
    /// An oedometer test in the plane: the one-test problem itself.
    Plane { problem: Box<Problem>, scale: f64 },
    /// An oedometer test in space: `σ₁₁` driven to each turning stress with `ε₂₂ = ε₃₃ = 0`.
    SpaceOedometer { data: Measurements, rows: Vec<usize>, scale: f64 },
    /// A triaxial test: isotropic compression to the cell pressure, then drained shearing to
    /// the last measured `ε₁`.
    Triaxial { data: TriaxialData, q_scale: f64, epsv_scale: f64 },
}

/// What a test's simulation returns.
#[derive(Debug, Clone, PartialEq)]
pub enum TestHistory {
    /// A run in the plane.
    Plane(RunOutput),
    /// A run in space.
    Space(SolidRunOutput),
}

/// The kind of a test in a report.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TestKind {
    /// An oedometer test.
    Oedometer,
    /// A drained triaxial compression test.
    Triaxial,
}

/// An oedometer row with the model there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OedometerPoint {
    /// Its 0-based data row.
    pub index: usize,
    /// Its line in the file.
    pub line: usize,
    /// Its branch.
    pub branch: usize,
    /// Its stress (kPa).
    pub sigma_kpa: f64,
    /// Its void ratio.
    pub void_ratio: f64,
    /// The model's void ratio at its stress on its branch.
    pub model_void_ratio: f64,
}

/// A triaxial row with the model there.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TriaxialPoint {
    /// Its 0-based data row.
    pub index: usize,
    /// Its line in the file.
    pub line: usize,
    /// Axial strain from the start of shearing (%).
    pub eps1_percent: f64,
    /// Measured deviator (kPa).
    pub q_kpa: f64,
    /// The model's deviator at the row's `ε₁` (kPa).
    pub model_q_kpa: f64,
    /// Measured volumetric strain from the start of shearing (%).
    pub epsv_percent: f64,
    /// The model's volumetric strain at the row's `ε₁` (%).
    pub model_epsv_percent: f64,
}

/// One test of a joint fit at the optimum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TestReport {
    /// Its name (the file stem).
    pub name: String,
    /// Oedometer or triaxial.
    pub kind: TestKind,
    /// The measured void ratio of the first row (for a triaxial test, at the start of
    /// shearing).
    pub initial_void_ratio: f64,
    /// The cell pressure σ₃ of a triaxial test (kPa).
    pub cell_pressure_kpa: Option<f64>,
    /// The RMS of the void-ratio residuals (oedometer tests).
    pub rms_void_ratio: Option<f64>,
    /// The RMS of the deviator residuals (kPa, triaxial tests).
    pub rms_q_kpa: Option<f64>,
    /// The RMS of the volumetric-strain residuals (%, triaxial tests).
    pub rms_epsv_percent: Option<f64>,
    /// The measured peak deviator (kPa, triaxial tests).
    pub peak_q_kpa: Option<f64>,
    /// The model's largest deviator over the measured range of `ε₁` (kPa, triaxial tests).
    pub model_peak_q_kpa: Option<f64>,
    /// The scale each of the test's residuals was divided by, with the square root of the
    /// number of its residuals: the void ratio's range (oedometer), or the peak deviator and
    /// the range of the volumetric strain (triaxial), in the units of the residual.
    pub scales: Vec<(String, f64)>,
    /// Residual rows (for a triaxial test each gives two residuals, q and εv).
    pub n_rows: usize,
    /// The oedometer rows with the model (empty for a triaxial test).
    pub oedometer_points: Vec<OedometerPoint>,
    /// The triaxial rows with the model (empty for an oedometer test).
    pub triaxial_points: Vec<TriaxialPoint>,
}

/// Everything the `fit.json` of a joint fit holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointReport {
    /// The tests, in the order given.
    pub tests: Vec<TestReport>,
    /// The RMS void-ratio residual over every oedometer row of every test.
    pub rms_void_ratio: Option<f64>,
    /// The RMS deviator residual over every triaxial row (kPa).
    pub rms_q_kpa: Option<f64>,
    /// The RMS volumetric-strain residual over every triaxial row (%).
    pub rms_epsv_percent: Option<f64>,
    /// How the residuals were weighted.
    pub weighting: String,
    /// 2 or 3.
    pub dimension: usize,
    /// The loss minimised (on the weighted residuals).
    pub loss: Loss,
    /// Its scale (on the weighted, dimensionless residuals).
    pub f_scale: f64,
    /// The cost at the optimum.
    pub cost: f64,
    /// The residual standard deviation of the weighted residuals.
    pub residual_sd: f64,
    /// Number of residuals.
    pub n_residuals: usize,
    /// Number of free parameters.
    pub n_free: usize,
    /// `m − n`.
    pub dof: usize,
    /// Largest strain step of the simulations.
    pub max_step: f64,
    /// Every parameter of the material, in `Param::ALL` order.
    pub parameters: Vec<ParameterReport>,
    /// The names of the free parameters.
    pub free: Vec<String>,
    /// The correlation matrix of the free parameters.
    pub correlation: Vec<Vec<Option<f64>>>,
    /// Singular values of the Jacobian of the weighted residuals.
    pub singular_values: Vec<f64>,
    /// The free parameters the data do not determine.
    pub not_identifiable: Vec<NotIdentifiable>,
    /// The starts (their `rms_void_ratio` is not given: the residuals are weighted).
    pub starts: Vec<StartReport>,
    /// The start that gave the optimum.
    pub best_start: usize,
    /// Whether it converged.
    pub converged: bool,
    /// Simulations run in all (one per test per evaluation).
    pub n_simulations: usize,
    /// Simulations run for the profiles.
    pub profile_simulations: usize,
    /// Wall time (s).
    pub wall_s: f64,
    /// Things the user should know.
    pub notes: Vec<String>,
}

/// A completed joint fit.
#[derive(Debug, Clone)]
pub struct JointOutcome {
    /// The report.
    pub report: JointReport,
    /// The fitted parameters.
    pub params: Params,
    /// For each test, the scene that reproduces its fitted curve and the history it gives.
    pub runs: Vec<(Scene, TestHistory)>,
}

/// The least-squares problem of several tests with one parameter set.
#[derive(Debug)]
pub struct JointProblem {
    parts: Vec<Part>,
    config: FitConfig,
    coordinates: Vec<Coordinate>,
    ties: Vec<TiedParam>,
    n_residuals: usize,
    simulations: AtomicUsize,
}

fn data_shape(test: &str, what: String, expected: &str) -> FitError {
    FitError::Data(DataError::Shape { what: format!("{test}: {what}"), expected: expected.into() })
}

/// `max − min` of the values, refused when zero (a curve that does not vary cannot be
/// weighted by its range, and carries no information).
fn range(
    test: &str,
    what: &str,
    values: impl Iterator<Item = f64> + Clone,
) -> Result<f64, FitError> {
    let hi = values.clone().fold(f64::NEG_INFINITY, f64::max);
    let lo = values.fold(f64::INFINITY, f64::min);
    let r = hi - lo;
    if r > 0.0 && r.is_finite() {
        Ok(r)
    } else {
        Err(data_shape(test, format!("{what} does not vary"), "a measured curve that changes"))
    }
}

/// The axial stretch λ₁ and the volume ratio J of a coaxial point.
fn stretch_and_volume(p: &SolidHistoryPoint) -> (f64, f64) {
    (1.0 - p.eps1, 1.0 - p.epsv)
}

impl JointProblem {
    /// The problem of fitting `config` to `tests` jointly. In a plane configuration every test
    /// must be an oedometer test (each runs as in the fit of one test); with `dimension = 3`
    /// oedometer tests run as oedometric stages in space and triaxial tests as isotropic
    /// compression to the cell pressure followed by drained shearing.
    ///
    /// # Errors
    /// [`FitError::Config`] for a triaxial test in a plane configuration or inconsistent
    /// settings, [`FitError::Data`] for a curve that does not vary, [`FitError::TooFewPoints`].
    pub fn new(tests: Vec<TestData>, config: &FitConfig) -> Result<Self, FitError> {
        config.validate()?;
        if tests.is_empty() {
            return Err(FitError::Shape {
                what: "no test".into(),
                expected: "at least one test file".into(),
            });
        }
        let space = matches!(config.base.dimension, Dimension::Space(_));
        let mut parts = Vec::new();
        let mut n_residuals = 0;
        for t in tests {
            let part = match t {
                TestData::Oedometer(data) => {
                    let scale = range(
                        &data.name,
                        "the void ratio",
                        data.points.iter().map(|p| p.void_ratio),
                    )?;
                    if space {
                        let rows = residual_rows(&data);
                        n_residuals += rows.len();
                        Part::SpaceOedometer { data, rows, scale }
                    } else {
                        let problem = Problem::new(data, config)?;
                        n_residuals += problem.residual_rows().len();
                        Part::Plane { problem: Box::new(problem), scale }
                    }
                }
                TestData::Triaxial(data) => {
                    if !space {
                        return Err(FitError::Config(SceneError::Invalid {
                            key: "dimension".into(),
                            value: "2".into(),
                            expected: format!(
                                "dimension = 3 at the top of the configuration: {} is a \
                                 triaxial test, which runs in space",
                                data.name
                            ),
                        }));
                    }
                    let q_scale = data.peak_q_kpa();
                    if q_scale <= 0.0 {
                        return Err(data_shape(
                            &data.name,
                            format!("peak q = {} kPa", readable(q_scale)),
                            "a positive deviator",
                        ));
                    }
                    let epsv_scale = range(
                        &data.name,
                        "the volumetric strain",
                        data.rows.iter().map(|r| r.epsv_percent),
                    )?;
                    n_residuals += 2 * (data.rows.len() - 1);
                    Part::Triaxial { data, q_scale, epsv_scale }
                }
            };
            parts.push(part);
        }
        let (coordinates, ties) = free_coordinates(config);
        if n_residuals <= coordinates.len() {
            return Err(FitError::TooFewPoints { points: n_residuals, free: coordinates.len() });
        }
        Ok(Self {
            parts,
            config: config.clone(),
            coordinates,
            ties,
            n_residuals,
            simulations: AtomicUsize::new(0),
        })
    }

    /// The free parameters with their coordinates and bounds.
    pub fn coordinates(&self) -> &[Coordinate] {
        &self.coordinates
    }

    /// How many simulations this problem has run (one per test per evaluation).
    pub fn simulations(&self) -> usize {
        self.simulations.load(Ordering::Relaxed)
    }

    /// The number of residuals.
    pub fn n_residuals(&self) -> usize {
        self.n_residuals
    }

    /// Every parameter for these values of the free ones (as `Problem::params_of`).
    fn params_of(&self, values: &[f64]) -> Params {
        params_with(&self.config.base.params, &self.coordinates, &self.ties, values)
    }

    fn material(&self, params: &Params) -> Result<Box<dyn Material<SolidGrid>>, FitError> {
        let mut scene = self.config.base.clone();
        scene.params = *params;
        scene.solid_material().map_err(FitError::Config)
    }

    fn space_error(name: &str, e: impl std::fmt::Display) -> FitError {
        FitError::Simulation { input: false, message: format!("{name}: {e}") }
    }

    /// The stages of an oedometer test in space: each branch driven to its turning stress
    /// (`σ₁₁`, kPa), an unloading to zero stopping at `S₁₁ = 0`.
    fn oedometer_stages(&self, data: &Measurements) -> Vec<SolidStage> {
        let drive = 0.5 * ((1.0 - OEDOMETER_DRIVE_EPS1) * (1.0 - OEDOMETER_DRIVE_EPS1) - 1.0);
        let step = self.config.max_step;
        data.branches
            .iter()
            .map(|b| match b.kind {
                BranchKind::Loading => {
                    SolidStage::oedometric(drive, step).until(Quantity::SigmaKpa(0), b.end_kpa)
                }
                BranchKind::Unloading if b.end_kpa == 0.0 => {
                    SolidStage::oedometric(0.0, step).until(Quantity::Stress(0), 0.0)
                }
                BranchKind::Unloading => {
                    SolidStage::oedometric(0.0, step).until(Quantity::SigmaKpa(0), b.end_kpa)
                }
            })
            .collect()
    }

    /// Runs a triaxial test: the isotropic stage, then the shearing to the last `ε₁`
    /// counted from its end. Returns the history and the stages as run.
    fn run_triaxial(
        &self,
        material: &dyn Material<SolidGrid>,
        data: &TriaxialData,
        e0: f64,
    ) -> Result<(SolidRunOutput, Vec<SolidStage>), FitError> {
        let mut point = SolidPoint::new(material, e0)
            .map_err(|e| Self::space_error(&data.name, e))?
            .with_max_cuts(self.config.base.solver.max_cuts);
        let iso = SolidStage::isotropic(data.cell_pressure_kpa, self.config.max_step);
        let first =
            point.run(std::slice::from_ref(&iso)).map_err(|e| Self::space_error(&data.name, e))?;
        let (l1, _) = stretch_and_volume(point.point());
        let l1_end = l1 * (1.0 - data.final_eps1_percent() / 100.0);
        let shear =
            SolidStage::drained_triaxial(0.5 * (l1_end * l1_end - 1.0), self.config.max_step);
        let second = point
            .run_observed(std::slice::from_ref(&shear), 1, &mut |_| {})
            .map_err(|e| Self::space_error(&data.name, e))?;
        let mut points = first.points;
        let split = points.len() - 1;
        points.extend(second.points.into_iter().skip(1));
        let output = SolidRunOutput {
            stage_ends: vec![split, points.len() - 1],
            points,
            steps: point.steps(),
            directions: gma_homogenizer::Grid::len(material.grid()),
        };
        Ok((output, vec![iso, shear]))
    }

    /// The model's `(q, εv)` at each row's `ε₁` (kPa, %), counted from the start of shearing.
    fn triaxial_model(data: &TriaxialData, run: &SolidRunOutput) -> Vec<(f64, f64)> {
        let shear = &run.points[run.stage_ends[0]..];
        let (l0, j0) = stretch_and_volume(&shear[0]);
        let eps1 = |p: &SolidHistoryPoint| 100.0 * (1.0 - stretch_and_volume(p).0 / l0);
        let epsv = |p: &SolidHistoryPoint| 100.0 * (1.0 - stretch_and_volume(p).1 / j0);
        data.rows
            .iter()
            .map(|r| {
                (
                    interpolate(shear, r.eps1_percent, eps1, |p| p.q_kpa),
                    interpolate(shear, r.eps1_percent, eps1, epsv),
                )
            })
            .collect()
    }

    /// The model's void ratio at each row of an oedometer test in space.
    fn oedometer_model(data: &Measurements, run: &SolidRunOutput) -> Vec<f64> {
        let stage = |b: usize| -> &[SolidHistoryPoint] {
            let start = if b == 0 { 0 } else { run.stage_ends[b - 1] };
            &run.points[start..=run.stage_ends[b]]
        };
        data.points
            .iter()
            .map(|p| {
                interpolate(stage(p.branch), p.sigma_kpa, |q| q.sigma_kpa.xx, |q| q.void_ratio)
            })
            .collect()
    }

    /// Simulates test `k` with these parameters.
    fn simulate(&self, k: usize, params: &Params) -> Result<TestHistory, FitError> {
        self.simulations.fetch_add(1, Ordering::Relaxed);
        match &self.parts[k] {
            Part::Plane { problem, .. } => problem.simulate(params).map(TestHistory::Plane),
            Part::SpaceOedometer { data, .. } => {
                let material = self.material(params)?;
                gma_scene::run_solid(
                    material.as_ref(),
                    data.initial_void_ratio,
                    self.config.base.solver.max_cuts,
                    &self.oedometer_stages(data),
                    &mut |_| {},
                )
                .map(TestHistory::Space)
                .map_err(|e| Self::space_error(&data.name, e))
            }
            Part::Triaxial { data, .. } => {
                let material = self.material(params)?;
                self.run_triaxial(material.as_ref(), data, data.initial_void_ratio)
                    .map(|(run, _)| TestHistory::Space(run))
            }
        }
    }

    /// The plain residuals of test `k` (model − data, in the data's units: void ratio, or q in
    /// kPa and εv in %, interleaved row by row) and the weights they are multiplied by.
    fn plain_residuals(
        &self,
        k: usize,
        run: &TestHistory,
    ) -> Result<(Vec<f64>, Vec<f64>), FitError> {
        let finite = |r: Vec<f64>, name: &str| -> Result<Vec<f64>, FitError> {
            match r.iter().position(|x| !x.is_finite()) {
                Some(i) => {
                    Err(FitError::NotFinite { what: format!("{name}: the model's residual {i}") })
                }
                None => Ok(r),
            }
        };
        match (&self.parts[k], run) {
            (Part::Plane { problem, scale }, TestHistory::Plane(run)) => {
                let model = problem.model_void_ratios(run)?;
                let points = &problem.data().points;
                let r: Vec<f64> = problem
                    .residual_rows()
                    .iter()
                    .map(|&i| model[i] - points[i].void_ratio)
                    .collect();
                let w = 1.0 / (scale * (r.len() as f64).sqrt());
                let n = r.len();
                Ok((r, vec![w; n]))
            }
            (Part::SpaceOedometer { data, rows, scale }, TestHistory::Space(run)) => {
                let model = Self::oedometer_model(data, run);
                let r = finite(
                    rows.iter().map(|&i| model[i] - data.points[i].void_ratio).collect(),
                    &data.name,
                )?;
                let w = 1.0 / (scale * (r.len() as f64).sqrt());
                let n = r.len();
                Ok((r, vec![w; n]))
            }
            (Part::Triaxial { data, q_scale, epsv_scale }, TestHistory::Space(run)) => {
                let model = Self::triaxial_model(data, run);
                let n = (data.rows.len() - 1) as f64;
                let (wq, wv) = (1.0 / (q_scale * n.sqrt()), 1.0 / (epsv_scale * n.sqrt()));
                let mut r = Vec::new();
                let mut w = Vec::new();
                for (row, (q, v)) in data.rows.iter().zip(model).skip(1) {
                    r.extend([q - row.q_kpa, v - row.epsv_percent]);
                    w.extend([wq, wv]);
                }
                Ok((finite(r, &data.name)?, w))
            }
            _ => unreachable!("each part is simulated in its own dimension"),
        }
    }

    /// The weighted residuals of every test, in order, for these values of the free
    /// parameters (SI, in the order of [`JointProblem::coordinates`]). The tests are
    /// simulated in parallel.
    ///
    /// # Errors
    /// [`FitError::Shape`] or [`FitError::Parameter`] for unusable values, else the first
    /// test's simulation error.
    pub fn residuals(&self, values: &[f64]) -> Result<Vec<f64>, FitError> {
        check_values(&self.coordinates, values)?;
        let params = self.params_of(values);
        validate(&params)?;
        let parts: Vec<Result<Vec<f64>, FitError>> = (0..self.parts.len())
            .into_par_iter()
            .map(|k| {
                let run = self.simulate(k, &params)?;
                let (r, w) = self.plain_residuals(k, &run)?;
                Ok(r.iter().zip(&w).map(|(r, w)| r * w).collect())
            })
            .collect();
        let mut out = Vec::with_capacity(self.n_residuals);
        for p in parts {
            out.extend(p?);
        }
        Ok(out)
    }

    /// Runs the multi-start fit and reports every test at the optimum.
    ///
    /// # Errors
    /// As [`JointProblem::residuals`] at the start values ([`FitError::StartValues`]), and
    /// when the optimum cannot be simulated again.
    pub fn fit(&self) -> Result<JointOutcome, FitError> {
        self.fit_with(None, &|_| {})
    }

    /// The seeded starts `only` (all when None) without the analysis of an optimum: the
    /// task of one start when the starts of a fit are spread over several machines (the
    /// best of them is then analysed by [`JointProblem::fit_with`] on that start alone).
    ///
    /// # Errors
    /// When the start values cannot be evaluated, or `only` names no start.
    pub fn run_starts(&self, only: Option<&[usize]>) -> Result<Vec<StartReport>, FitError> {
        let run = RunOptions { only, progress: &|_| {} };
        Ok(run_starts(
            &|v: &[f64]| self.residuals(v),
            &self.coordinates,
            &self.config,
            self.n_residuals - self.coordinates.len(),
            None,
            run,
        )?
        .starts)
    }

    /// [`JointProblem::fit`], running only the seeded starts `only` (all when None; the
    /// points are those of the whole multi-start, so the best of several runs over disjoint
    /// starts is the whole fit's), and reporting its progress to `progress`.
    ///
    /// # Errors
    /// As [`JointProblem::fit`].
    pub fn fit_with(
        &self,
        only: Option<&[usize]>,
        progress: &(dyn Fn(FitProgress) + Sync),
    ) -> Result<JointOutcome, FitError> {
        let clock = Instant::now();
        let first_simulation = self.simulations();
        let config = &self.config;
        let opt = optimise(
            &|v: &[f64]| self.residuals(v),
            &self.coordinates,
            config,
            self.n_residuals - self.coordinates.len(),
            &|| self.simulations(),
            None,
            RunOptions { only, progress },
        )?;
        let params = self.params_of(&opt.values);
        let mut notes = vec![format!(
            "{} tests fitted jointly in {}D: each test's residuals divided by its scale and by \
             the square root of their number, so that every measured curve counts alike",
            self.parts.len(),
            config.base.dimension.number()
        )];
        let mut tests = Vec::new();
        let mut runs = Vec::new();
        let (mut e_all, mut q_all, mut v_all) = (Vec::new(), Vec::new(), Vec::new());
        for k in 0..self.parts.len() {
            let (report, scene, history) = self.report_test(k, &params)?;
            for p in &report.oedometer_points {
                if p.index != 0 || p.sigma_kpa != 0.0 {
                    e_all.push(p.model_void_ratio - p.void_ratio);
                }
            }
            for p in report.triaxial_points.iter().skip(1) {
                q_all.push(p.model_q_kpa - p.q_kpa);
                v_all.push(p.model_epsv_percent - p.epsv_percent);
            }
            tests.push(report);
            runs.push((scene, history));
        }
        let (parameters, not_identifiable) =
            opt.parameters(&self.coordinates, &self.ties, &config.base.params, &params, &mut notes);
        opt.closing_notes(&not_identifiable, &mut notes);
        let some = |v: &[f64]| (!v.is_empty()).then(|| rms(v));
        let r = &opt.best.r;
        let report = JointReport {
            tests,
            rms_void_ratio: some(&e_all),
            rms_q_kpa: some(&q_all),
            rms_epsv_percent: some(&v_all),
            weighting: "each test's residuals divided by its scale (oedometer: the range of the \
                        measured void ratio; triaxial: the peak q for q, the range of εv for εv) \
                        and by the square root of their number: every curve counts alike, \
                        whatever its length and units"
                .into(),
            dimension: config.base.dimension.number(),
            loss: config.loss,
            f_scale: config.f_scale,
            cost: crate::problem::cost(config.loss, config.f_scale, r),
            residual_sd: opt.analysis.sd,
            n_residuals: r.len(),
            n_free: self.coordinates.len(),
            dof: opt.analysis.dof,
            max_step: config.max_step,
            parameters,
            free: self.coordinates.iter().map(|c| c.param.name().to_owned()).collect(),
            correlation: opt.analysis.correlation.clone(),
            singular_values: opt.analysis.singular_values.clone(),
            not_identifiable,
            starts: opt.starts.clone(),
            best_start: opt.best_start,
            converged: opt.best.status.converged(),
            n_simulations: self.simulations() - first_simulation,
            profile_simulations: opt.profile_simulations,
            wall_s: clock.elapsed().as_secs_f64(),
            notes,
        };
        Ok(JointOutcome { report, params, runs })
    }

    /// The report of test `k` at `params`, with the scene that reproduces it and its history.
    fn report_test(
        &self,
        k: usize,
        params: &Params,
    ) -> Result<(TestReport, Scene, TestHistory), FitError> {
        let mut scene = self.config.base.clone();
        scene.params = *params;
        let history = self.simulate(k, params)?;
        let (r, _) = self.plain_residuals(k, &history)?;
        Ok(match (&self.parts[k], history) {
            (Part::Plane { problem, scale }, TestHistory::Plane(run)) => {
                let model = problem.model_void_ratios(&run)?;
                let report = oedometer_report(problem.data(), &model, &r, *scale);
                (report, problem.scene_with(params), TestHistory::Plane(run))
            }
            (Part::SpaceOedometer { data, scale, .. }, TestHistory::Space(run)) => {
                let model = Self::oedometer_model(data, &run);
                scene.name = format!("fit-{}", data.name);
                scene.geometry.initial_void_ratio = data.initial_void_ratio;
                scene.solid_stages = self.oedometer_stages(data);
                (oedometer_report(data, &model, &r, *scale), scene, TestHistory::Space(run))
            }
            (Part::Triaxial { data, q_scale, epsv_scale }, TestHistory::Space(first)) => {
                // The scene starts at the e₀ whose isotropic compression ends at the measured
                // void ratio of the start of shearing, e = (1 + e₀) J − 1.
                let (_, j) = stretch_and_volume(&first.points[first.stage_ends[0]]);
                let e0 = (1.0 + data.initial_void_ratio) / j - 1.0;
                let material = self.material(params)?;
                let (run, stages) = self.run_triaxial(material.as_ref(), data, e0)?;
                let model = Self::triaxial_model(data, &run);
                let n = data.rows.len() - 1;
                let q: Vec<f64> = (0..n).map(|i| r[2 * i]).collect();
                let v: Vec<f64> = (0..n).map(|i| r[2 * i + 1]).collect();
                let shear = &run.points[run.stage_ends[0]..];
                let e1_end = data.final_eps1_percent();
                let (l0, _) = stretch_and_volume(&shear[0]);
                let model_peak = shear
                    .iter()
                    .filter(|p| {
                        100.0 * (1.0 - stretch_and_volume(p).0 / l0) <= e1_end * (1.0 + 1e-12)
                    })
                    .map(|p| p.q_kpa)
                    .fold(f64::NEG_INFINITY, f64::max);
                let report = TestReport {
                    name: data.name.clone(),
                    kind: TestKind::Triaxial,
                    initial_void_ratio: data.initial_void_ratio,
                    cell_pressure_kpa: Some(data.cell_pressure_kpa),
                    rms_void_ratio: None,
                    rms_q_kpa: Some(rms(&q)),
                    rms_epsv_percent: Some(rms(&v)),
                    peak_q_kpa: Some(data.peak_q_kpa()),
                    model_peak_q_kpa: Some(model_peak),
                    scales: vec![("q_kpa".into(), *q_scale), ("epsv_percent".into(), *epsv_scale)],
                    n_rows: n,
                    oedometer_points: Vec::new(),
                    triaxial_points: data
                        .rows
                        .iter()
                        .zip(model)
                        .map(|(row, (q, v))| TriaxialPoint {
                            index: row.index,
                            line: row.line,
                            eps1_percent: row.eps1_percent,
                            q_kpa: row.q_kpa,
                            model_q_kpa: q,
                            epsv_percent: row.epsv_percent,
                            model_epsv_percent: v,
                        })
                        .collect(),
                };
                scene.name = format!("fit-{}", data.name);
                scene.geometry.initial_void_ratio = e0;
                scene.solid_stages = stages;
                (report, scene, TestHistory::Space(run))
            }
            _ => unreachable!("each part is simulated in its own dimension"),
        })
    }
}

/// The report of an oedometer test: `model` the model's void ratio at every row, `r` the
/// residuals of the residual rows.
fn oedometer_report(data: &Measurements, model: &[f64], r: &[f64], scale: f64) -> TestReport {
    TestReport {
        name: data.name.clone(),
        kind: TestKind::Oedometer,
        initial_void_ratio: data.initial_void_ratio,
        cell_pressure_kpa: None,
        rms_void_ratio: Some(rms(r)),
        rms_q_kpa: None,
        rms_epsv_percent: None,
        peak_q_kpa: None,
        model_peak_q_kpa: None,
        scales: vec![("void_ratio".into(), scale)],
        n_rows: r.len(),
        oedometer_points: data
            .points
            .iter()
            .map(|p| OedometerPoint {
                index: p.index,
                line: p.line,
                branch: p.branch,
                sigma_kpa: p.sigma_kpa,
                void_ratio: p.void_ratio,
                model_void_ratio: model[p.index],
            })
            .collect(),
        triaxial_points: Vec::new(),
    }
}
