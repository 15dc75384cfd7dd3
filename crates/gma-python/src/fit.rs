//! `gma.fit` and `gma.FitProblem`: calibration on measured oedometer curves from Python, the
//! same fit as `gma fit` (`docs/calibration.md`), and the residual function itself so that an
//! outside optimiser (SciPy's `least_squares`) can drive exactly the same problem.

use std::path::PathBuf;

use gma_fit::{FitConfig, FitError, JointProblem, Measurements, Problem, Space, TestData};
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyString, PyTuple};

use crate::convert::{RunError, describe, invalid};

/// The configuration argument: None (preset toyoura, the default free set), a path, or TOML
/// text (a str with a newline).
fn config_of(config: Option<&Bound<'_, PyAny>>) -> PyResult<FitConfig> {
    let text = match config {
        None => return Ok(default_config()),
        Some(c) => c,
    };
    if let Ok(s) = text.cast::<PyString>() {
        let s = s.to_str()?;
        if s.contains('\n') {
            return FitConfig::from_toml(s)
                .map_err(|e| PyValueError::new_err(format!("config: {e}")));
        }
        return config_path(PathBuf::from(s));
    }
    match text.extract::<PathBuf>() {
        Ok(p) => config_path(p),
        Err(_) => Err(invalid(
            "config",
            describe(text),
            "None, a FIT.toml path (str or os.PathLike) or its TOML text (a str with newlines)",
        )),
    }
}

fn default_config() -> FitConfig {
    FitConfig::from_toml("[material]\npreset = \"toyoura\"\n").expect("the default is valid")
}

fn config_path(path: PathBuf) -> PyResult<FitConfig> {
    if !path.is_file() {
        return Err(PyFileNotFoundError::new_err(format!("{}: no such file", path.display())));
    }
    FitConfig::from_path(&path)
        .map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))
}

fn data_of(data: &Bound<'_, PyAny>, config: &FitConfig) -> PyResult<Measurements> {
    let path = path_of(data)?;
    Measurements::from_path(&path, config.initial_void_ratio)
        .map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))
}

fn fit_error(e: FitError) -> PyErr {
    if e.is_input() {
        PyValueError::new_err(e.to_string())
    } else {
        RunError::new_err(e.to_string())
    }
}

/// Python's ``json.loads`` of a serialisable value: plain dicts, lists and floats.
fn to_python<'py>(py: Python<'py>, value: &impl serde::Serialize) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value).map_err(|e| PyValueError::new_err(e.to_string()))?;
    py.import("json")?.call_method1("loads", (text,))
}

/// Fits the model to a measured oedometer test, as ``gma fit DATA --config CONFIG`` does,
/// and returns what its ``fit.json`` holds as a dict (``rms_void_ratio``, ``parameters`` with
/// start, final value and standard error, ``correlation``, ``singular_values``,
/// ``not_identifiable``, ``outliers``, ``n_simulations``, ``wall_s``, …), plus
/// ``fitted_scene``: the TOML text of a scene that ``gma.run_scene`` runs to reproduce the
/// fitted curve. The GIL is released while the fit runs.
///
/// ``data``: the CSV file (see docs/calibration.md), or a list of files (oedometer and drained
/// triaxial tests) fitted jointly with one parameter set: then the dict is the joint fit's
/// ``fit.json`` (``tests`` with ``rms_void_ratio``, ``rms_q_kpa``, ``rms_epsv_percent`` each,
/// the same three overall, ``parameters``, …) plus ``fitted_scenes``, one TOML text per test.
/// A triaxial test needs a configuration with ``dimension = 3``. ``config``: None (preset toyoura, the
/// default free parameters), a FIT.toml path, or its TOML text.
///
/// Raises FileNotFoundError, ValueError (bad data or configuration, naming the line, column
/// or key) or gma.RunError (every start failed in the solver).
#[pyfunction]
#[pyo3(signature = (data, config=None))]
pub fn fit<'py>(
    py: Python<'py>,
    data: &Bound<'py, PyAny>,
    config: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let config = config_of(config)?;
    let paths: Vec<PathBuf> = if data.cast::<PyList>().is_ok() || data.cast::<PyTuple>().is_ok() {
        let items: Vec<Bound<'py, PyAny>> = data.try_iter()?.collect::<PyResult<_>>()?;
        items.iter().map(path_of).collect::<PyResult<_>>()?
    } else {
        vec![path_of(data)?]
    };
    let mut tests = Vec::new();
    for path in &paths {
        tests.push(
            TestData::from_path(path, config.initial_void_ratio)
                .map_err(|e| PyValueError::new_err(format!("{}: {e}", path.display())))?,
        );
    }
    let single = data.cast::<PyList>().is_err() && data.cast::<PyTuple>().is_err();
    fit_tests(py, tests, single, &config, None)
}

/// What a fit is: the one-test fit (one oedometer test given alone, in the plane) or the
/// joint fit of the tests.
enum Fit {
    One(Box<Problem>),
    Joint(Box<JointProblem>),
}

fn plan(mut tests: Vec<TestData>, single: bool, config: &FitConfig) -> Result<Fit, FitError> {
    let plane = matches!(config.base.dimension, gma_scene::Dimension::Plane);
    match (tests.pop(), tests.is_empty()) {
        (Some(TestData::Oedometer(one)), true) if plane && single => {
            Ok(Fit::One(Box::new(Problem::new(one, config)?)))
        }
        (last, _) => {
            tests.extend(last);
            Ok(Fit::Joint(Box::new(JointProblem::new(tests, config)?)))
        }
    }
}

/// Runs the fit of `tests` (all starts, or only `only`) and returns its report as a dict with
/// the fitted scene(s).
fn fit_tests<'py>(
    py: Python<'py>,
    tests: Vec<TestData>,
    single: bool,
    config: &FitConfig,
    only: Option<Vec<usize>>,
) -> PyResult<Bound<'py, PyAny>> {
    let problem = plan(tests, single, config).map_err(fit_error)?;
    let only = only.as_deref();
    match problem {
        Fit::One(problem) => {
            let outcome = py.detach(|| problem.fit_with(only, &|_| {})).map_err(fit_error)?;
            let out = to_python(py, &outcome.report)?;
            let comments = vec![format!("Fitted by gma.fit to {}", outcome.report.test)];
            let scene = gma_fit::scene_toml(&outcome.scene, &comments, &|_| None);
            out.set_item("fitted_scene", scene)?;
            Ok(out)
        }
        Fit::Joint(problem) => {
            let outcome = py.detach(|| problem.fit_with(only, &|_| {})).map_err(fit_error)?;
            let out = to_python(py, &outcome.report)?;
            let scenes: Vec<String> = outcome
                .runs
                .iter()
                .zip(&outcome.report.tests)
                .map(|((scene, _), t)| {
                    let comments =
                        vec![format!("Fitted by gma.fit jointly; this test: {}", t.name)];
                    gma_fit::scene_toml(scene, &comments, &|_| None)
                })
                .collect();
            out.set_item("fitted_scenes", scenes)?;
            Ok(out)
        }
    }
}

/// Tests from `(name, CSV text)` pairs.
fn tests_of_texts(tests: &[(String, String)], config: &FitConfig) -> PyResult<Vec<TestData>> {
    tests
        .iter()
        .map(|(name, text)| {
            TestData::from_text(text, name, config.initial_void_ratio)
                .map_err(|e| PyValueError::new_err(format!("{name}: {e}")))
        })
        .collect()
}

/// The number of starts of the fit of ``tests`` (``(name, CSV text)`` pairs) under
/// ``config`` (None or TOML text), after checking that the fit can be set up: what
/// ``gma.fit(..., client=...)`` validates before it sends one task per start.
#[pyfunction]
#[pyo3(signature = (tests, config, single))]
pub fn _fit_starts(
    tests: Vec<(String, String)>,
    config: Option<&Bound<'_, PyAny>>,
    single: bool,
) -> PyResult<usize> {
    let config = config_of(config)?;
    let data = tests_of_texts(&tests, &config)?;
    plan(data, single, &config).map_err(fit_error)?;
    Ok(config.starts)
}

/// The fit of ``tests`` (``(name, CSV text)`` pairs) under ``config`` from its seeded start
/// number ``start`` alone: one task of ``gma.fit(..., client=...)``. With ``analyse`` the
/// whole report of where that start ends (as ``fit`` gives it); without, only
/// ``{"starts": [its start report], "n_simulations": ...}``.
#[pyfunction]
#[pyo3(signature = (tests, config, single, start, analyse))]
pub fn _fit_start<'py>(
    py: Python<'py>,
    tests: Vec<(String, String)>,
    config: Option<&Bound<'py, PyAny>>,
    single: bool,
    start: usize,
    analyse: bool,
) -> PyResult<Bound<'py, PyAny>> {
    let config = config_of(config)?;
    let data = tests_of_texts(&tests, &config)?;
    if analyse {
        return fit_tests(py, data, single, &config, Some(vec![start]));
    }
    let only = [start];
    let (starts, simulations) = match plan(data, single, &config).map_err(fit_error)? {
        Fit::One(p) => (py.detach(|| p.run_starts(Some(&only))), p.simulations()),
        Fit::Joint(p) => (py.detach(|| p.run_starts(Some(&only))), p.simulations()),
    };
    let starts = starts.map_err(fit_error)?;
    let out = PyDict::new(py);
    out.set_item("starts", to_python(py, &starts)?)?;
    out.set_item("n_simulations", simulations)?;
    Ok(out.into_any())
}

/// A test file's path (it must exist).
fn path_of(data: &Bound<'_, PyAny>) -> PyResult<PathBuf> {
    let path: PathBuf = data.extract().map_err(|_| {
        invalid(
            "data",
            describe(data),
            "a measured test's CSV file (str or os.PathLike), or a list of them",
        )
    })?;
    if !path.is_file() {
        return Err(PyFileNotFoundError::new_err(format!("{}: no such file", path.display())));
    }
    Ok(path)
}

/// One test's least-squares problem, as ``gma.fit`` solves it: the residual function
/// ``e_model(σᵢ) − eᵢ`` of the free parameters, their coordinates (log for positive
/// parameters) with bounds, and the fit's own start points, so that another optimiser can be
/// compared with ``gma.fit`` on exactly the same problem (``python/benchmarks``).
#[pyclass(name = "FitProblem", module = "gma", frozen)]
#[derive(Debug)]
pub struct PyFitProblem {
    problem: Problem,
}

#[pymethods]
impl PyFitProblem {
    /// The problem of ``data`` (a CSV path) under ``config`` (None, a path or TOML text).
    #[new]
    #[pyo3(signature = (data, config=None))]
    fn new(data: &Bound<'_, PyAny>, config: Option<&Bound<'_, PyAny>>) -> PyResult<Self> {
        let config = config_of(config)?;
        let data = data_of(data, &config)?;
        Ok(Self { problem: Problem::new(data, &config).map_err(fit_error)? })
    }

    /// The free parameters' names, in the order of every vector of this problem.
    #[getter]
    fn free(&self) -> Vec<&'static str> {
        self.problem.free().iter().map(|p| p.name()).collect()
    }

    /// The number of residuals (measured points that are fitted).
    #[getter]
    fn n_residuals(&self) -> usize {
        self.problem.residual_rows().len()
    }

    /// Simulations run so far by this problem (one per residual evaluation).
    #[getter]
    fn simulations(&self) -> usize {
        self.problem.simulations()
    }

    /// The fit's coordinates: a list of dicts with ``name``, ``space`` (``"log"``: x = ln p,
    /// or ``"linear"``: x = p / scale), ``scale``, ``lower``, ``upper`` and ``start`` (SI).
    fn coordinates<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for c in self.problem.coordinates() {
            let d = PyDict::new(py);
            d.set_item("name", c.param.name())?;
            d.set_item("space", if c.space == Space::Log { "log" } else { "linear" })?;
            d.set_item("scale", c.scale)?;
            d.set_item("lower", c.lower)?;
            d.set_item("upper", c.upper)?;
            d.set_item("start", c.start)?;
            out.append(d)?;
        }
        Ok(out)
    }

    /// The start points of the fit's seeded multi-start in the coordinates (``(starts, n)``;
    /// the first is the material's values).
    fn start_points<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let config = self.problem.config();
        let points = gma_fit::start_points(self.problem.coordinates(), config.starts, config.seed);
        let out = PyList::empty(py);
        for p in points {
            out.append(PyArray1::from_vec(py, p))?;
        }
        Ok(out)
    }

    /// The residuals at the free parameters' ``values`` (SI, in the order of ``free``): one
    /// simulation, the GIL released. Raises ValueError for a wrong length, a non-finite or an
    /// invalid value, gma.RunError when the simulation fails.
    fn residuals<'py>(
        &self,
        py: Python<'py>,
        values: PyReadonlyArray1<'py, f64>,
    ) -> PyResult<Bound<'py, PyArray1<f64>>> {
        let values = values.as_slice()?.to_vec();
        let r = py.detach(|| self.problem.residuals(&values)).map_err(fit_error)?;
        Ok(PyArray1::from_vec(py, r))
    }

    /// The cost ``½ f² Σ ρ((rᵢ/f)²)`` of residuals under the problem's loss.
    fn cost(&self, residuals: PyReadonlyArray1<'_, f64>) -> PyResult<f64> {
        Ok(self.problem.cost(residuals.as_slice()?))
    }

    /// The loss of the configuration (``"linear"``, ``"soft_l1"`` or ``"huber"``) and its
    /// ``f_scale``.
    #[getter]
    fn loss(&self) -> (&'static str, f64) {
        (self.problem.config().loss.name(), self.problem.config().f_scale)
    }

    fn __repr__(&self) -> String {
        format!(
            "FitProblem(test={:?}, free={:?}, n_residuals={})",
            self.problem.data().name,
            self.free(),
            self.n_residuals()
        )
    }
}
