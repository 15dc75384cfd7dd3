//! `gma._gma`, the Python extension module of gma (re-exported by the `gma` package in
//! `python/gma`): [`material::PyMaterial`] and [`batch::PyBatch`] over `gma-batch`, scene
//! runs returning the columns of `gma run`'s `history.csv` as numpy arrays, the presets and
//! the parameter table. Built by maturin (`pip install ./python`); the GIL is released while
//! Rust computes.
#![deny(missing_docs)]

use std::path::PathBuf;
use std::time::Instant;

use gma_batch::{HISTORY_COLUMNS, SceneSource, load_scene};
use gma_law::{Param, Specimen};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString};

mod batch;
mod convert;
mod fit;
mod material;

use convert::{describe, integer, invalid, number, pairs, to_py};

/// The scene argument: TOML text (a `str` with a newline) or a path (`str` or `os.PathLike`).
pub(crate) fn scene_source(scene: &Bound<'_, PyAny>) -> PyResult<(String, Option<PathBuf>)> {
    if let Ok(s) = scene.cast::<PyString>() {
        let s = s.to_str()?.to_owned();
        if s.contains('\n') {
            return Ok((s, None));
        }
        return Ok((String::new(), Some(PathBuf::from(s))));
    }
    match scene.extract::<PathBuf>() {
        Ok(p) => Ok((String::new(), Some(p))),
        Err(_) => Err(invalid(
            "scene",
            describe(scene),
            "a scene file's path (str or os.PathLike) or a scene's TOML text (a str with newlines)",
        )),
    }
}

/// Parameter overrides: a dict of parameter name → number.
pub(crate) fn overrides(dict: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<(String, f64)>> {
    pairs("overrides", dict, |k, v| {
        let expected = Param::from_name(k)
            .map_or_else(|| "a number".to_owned(), |p| format!("a number in {}", p.unit()));
        number(&format!("overrides[\"{k}\"]"), v, &expected)
    })
}

fn scene_of(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    over: Option<&Bound<'_, PyDict>>,
) -> PyResult<gma_scene::Scene> {
    let (text, path) = scene_source(scene)?;
    let over = overrides(over)?;
    let over: Vec<(&str, f64)> = over.iter().map(|(k, v)| (k.as_str(), *v)).collect();
    let source = match &path {
        Some(p) => SceneSource::Path(p),
        None => SceneSource::Toml(&text),
    };
    load_scene(source, &over).map_err(|e| to_py(py, e))
}

/// Runs a scene from the virgin state and returns its history: a dict of numpy arrays with
/// exactly the columns of ``gma run``'s ``history.csv`` (same names, units and values; one
/// row per history point; ``K0`` is NaN where the CSV cell is empty).
///
/// ``scene``: a path (str or os.PathLike) or the scene's TOML text (a str with a newline).
/// ``overrides``: material parameters by name, as if the scene's ``[material]`` table set them
/// (the initial void ratio follows them unless the scene sets it).
///
/// Raises FileNotFoundError, ValueError (an invalid scene or override, naming the key and the
/// nearest valid name) or gma.RunError (the solver failed).
#[pyfunction]
#[pyo3(signature = (scene, overrides=None))]
fn run_scene<'py>(
    py: Python<'py>,
    scene: &Bound<'py, PyAny>,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let scene = scene_of(py, scene, overrides)?;
    let table = py.detach(|| gma_batch::run_scene(&scene)).map_err(|e| to_py(py, e))?;
    let out = PyDict::new(py);
    for (name, values) in table.columns {
        out.set_item(name, PyArray1::from_vec(py, values))?;
    }
    Ok(out)
}

/// Reads and validates a scene with overrides without running it; returns the scene's name.
/// Raises as ``run_scene`` does for bad input.
#[pyfunction]
#[pyo3(signature = (scene, overrides=None))]
fn check_scene(
    py: Python<'_>,
    scene: &Bound<'_, PyAny>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<String> {
    Ok(scene_of(py, scene, overrides)?.name)
}

/// The material presets (Table 1): dict of preset name → dict of parameter name → value (SI).
#[pyfunction]
fn presets(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    for s in Specimen::ALL {
        let d = PyDict::new(py);
        for (name, value) in s.params().named() {
            d.set_item(name, value)?;
        }
        out.set_item(s.name(), d)?;
    }
    Ok(out)
}

/// The law's parameters: dict of name → SI unit, in the order of the parameter table.
#[pyfunction]
fn parameters(py: Python<'_>) -> PyResult<Bound<'_, PyDict>> {
    let out = PyDict::new(py);
    for p in Param::ALL {
        out.set_item(p.name(), p.unit())?;
    }
    Ok(out)
}

/// The compiled copy of the per-direction update this process runs: ``"avx2+fma"`` where the
/// processor has both features (unless the environment variable ``GMA_PORTABLE`` is set when
/// gma is first used), ``"portable"`` otherwise. The wheel is built for the x86-64 baseline
/// and chooses at run time; both copies agree to the solver tolerance.
#[pyfunction]
fn kernel_path() -> &'static str {
    gma_law::kernel_path().name()
}

/// For benchmarks: ``repeats`` integrations of ``batch`` at ``strain`` (each reverted),
/// driven from Rust with the strain already converted; the wall time of each in seconds.
/// The Python call's overhead is what ``Batch.integrate`` costs beyond these.
#[pyfunction]
#[pyo3(signature = (batch, strain, repeats, tangent=true))]
fn _rust_integrate_times(
    py: Python<'_>,
    batch: &Bound<'_, batch::PyBatch>,
    strain: &Bound<'_, PyAny>,
    repeats: &Bound<'_, PyAny>,
    tangent: bool,
) -> PyResult<Vec<f64>> {
    let repeats = integer("repeats", repeats, 1, "at least 1")?;
    let mut b = batch.borrow_mut();
    b.read_strain(strain)?;
    let points = &mut b.points;
    py.detach(|| {
        batch::each!(points, p => {
            let mut times = Vec::with_capacity(repeats);
            for _ in 0..repeats {
                let start = Instant::now();
                let r = p.integrate(tangent);
                times.push(start.elapsed().as_secs_f64());
                p.batch.revert();
                r?;
            }
            Ok(times)
        })
    })
    .map_err(|e| to_py(py, e))
}

/// gma's Rust core for Python.
#[pymodule]
fn _gma(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_class::<material::PyMaterial>()?;
    m.add_class::<batch::PyBatch>()?;
    m.add_class::<fit::PyFitProblem>()?;
    m.add_function(wrap_pyfunction!(fit::fit, m)?)?;
    m.add_function(wrap_pyfunction!(fit::_fit_starts, m)?)?;
    m.add_function(wrap_pyfunction!(fit::_fit_start, m)?)?;
    m.add("IntegrationError", py.get_type::<convert::IntegrationError>())?;
    m.add("RunError", py.get_type::<convert::RunError>())?;
    m.add_function(wrap_pyfunction!(run_scene, m)?)?;
    m.add_function(wrap_pyfunction!(check_scene, m)?)?;
    m.add_function(wrap_pyfunction!(presets, m)?)?;
    m.add_function(wrap_pyfunction!(parameters, m)?)?;
    m.add_function(wrap_pyfunction!(kernel_path, m)?)?;
    m.add_function(wrap_pyfunction!(_rust_integrate_times, m)?)?;
    let columns: Vec<&str> = HISTORY_COLUMNS.iter().map(|(n, _)| *n).collect();
    m.add("HISTORY_COLUMNS", pyo3::types::PyTuple::new(py, columns)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
