//! Between Python values and gma's: argument checks with the messages of the command line
//! (the name, the value and what was expected), and gma's errors as Python exceptions.

use gma_batch::BatchError;
use numpy::{PyArray2, PyArrayMethods, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList};

pyo3::create_exception!(
    gma,
    IntegrationError,
    PyRuntimeError,
    "Some points of a batch could not be integrated. No committed state changed and no trial \
     is pending, so the caller can cut its step and integrate again.\n\n\
     Attributes: ``points`` (list of int: the failed points' indices, ascending) and \
     ``failures`` (list of dict with ``point``, ``direction``, ``theta_deg``, ``n``, \
     ``residual`` and ``message``; ``n`` is the direction's unit vector (in the plane \
     ``(cos θ, sin θ, 0)``), ``theta_deg`` is None in 3D, and each is None when not known)."
);

pyo3::create_exception!(
    gma,
    RunError,
    PyRuntimeError,
    "A scene's run failed in the solver (the message names the stage, the step, the direction \
     and the residual)."
);

/// gma's error as the Python exception the documentation promises.
pub fn to_py(py: Python<'_>, e: BatchError) -> PyErr {
    match e {
        BatchError::Invalid { .. } | BatchError::Scene(_) => PyValueError::new_err(e.to_string()),
        BatchError::NothingPending => PyRuntimeError::new_err(e.to_string()),
        BatchError::Io { not_found: true, .. } => PyFileNotFoundError::new_err(e.to_string()),
        BatchError::Io { .. } => PyOSError::new_err(e.to_string()),
        BatchError::RunFailed { .. } => RunError::new_err(e.to_string()),
        BatchError::Integration { ref failures, .. } => {
            let err = IntegrationError::new_err(e.to_string());
            let value = err.value(py);
            let attach = || -> PyResult<()> {
                let points = PyList::new(py, failures.iter().map(|f| f.point))?;
                let details = PyList::empty(py);
                for f in failures {
                    let d = PyDict::new(py);
                    d.set_item("point", f.point)?;
                    d.set_item("direction", f.direction())?;
                    d.set_item("theta_deg", f.theta_deg())?;
                    d.set_item("n", f.direction_vector())?;
                    d.set_item("residual", f.residual())?;
                    d.set_item("message", f.error.to_string())?;
                    details.append(d)?;
                }
                value.setattr("points", points)?;
                value.setattr("failures", details)?;
                Ok(())
            };
            match attach() {
                Ok(()) => err,
                Err(other) => other,
            }
        }
    }
}

/// A short description of a Python value for messages: its repr (shortened) and type.
pub fn describe(obj: &Bound<'_, PyAny>) -> String {
    let repr = obj.repr().map(|r| r.to_string()).unwrap_or_else(|_| "?".into());
    let repr = if repr.chars().count() > 60 {
        format!("{}…", repr.chars().take(60).collect::<String>())
    } else {
        repr
    };
    let ty = obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    format!("{repr} ({ty})")
}

/// A ValueError naming the argument, the value and what was expected.
pub fn invalid(name: &str, value: impl std::fmt::Display, expected: &str) -> PyErr {
    PyValueError::new_err(format!("{name} = {value}: expected {expected}"))
}

/// A number (int or float, not bool).
pub fn number(name: &str, obj: &Bound<'_, PyAny>, expected: &str) -> PyResult<f64> {
    if obj.is_instance_of::<PyBool>() {
        return Err(invalid(name, describe(obj), expected));
    }
    obj.extract::<f64>().map_err(|_| invalid(name, describe(obj), expected))
}

/// An integer of at least `min` (an int, not a bool or a float).
pub fn integer(name: &str, obj: &Bound<'_, PyAny>, min: i64, expected: &str) -> PyResult<usize> {
    if obj.is_instance_of::<PyBool>() {
        return Err(invalid(name, describe(obj), expected));
    }
    match obj.extract::<i64>() {
        Ok(v) if v >= min => usize::try_from(v).map_err(|_| invalid(name, v, expected)),
        Ok(v) => Err(invalid(name, v, expected)),
        Err(_) => Err(invalid(name, describe(obj), expected)),
    }
}

/// The `(name, value)` pairs of a dict with string keys, each value read by `read`.
pub fn pairs<T>(
    what: &str,
    dict: Option<&Bound<'_, PyDict>>,
    mut read: impl FnMut(&str, &Bound<'_, PyAny>) -> PyResult<T>,
) -> PyResult<Vec<(String, T)>> {
    let mut out = Vec::new();
    if let Some(d) = dict {
        for (k, v) in d.iter() {
            let key: String =
                k.extract().map_err(|_| invalid(what, describe(&k), "names (str) as keys"))?;
            let value = read(&key, &v)?;
            out.push((key, value));
        }
    }
    Ok(out)
}

/// Copies a `(n, N)` float64 array into `out` (`N` = 3 in the plane, 6 in space), checking
/// type, dtype, shape and values; `components` names a row's components.
pub fn read_voigt<const N: usize>(
    name: &str,
    obj: &Bound<'_, PyAny>,
    n: usize,
    out: &mut [[f64; N]],
    components: &str,
) -> PyResult<()> {
    let expected =
        format!("a numpy float64 array of shape ({n}, {N}): one ({components}) per point");
    let Ok(untyped) = obj.cast::<PyUntypedArray>() else {
        return Err(invalid(name, describe(obj), &expected));
    };
    let dtype = untyped.dtype().to_string();
    let shape = untyped.shape().to_vec();
    let Ok(array) = obj.cast::<PyArray2<f64>>() else {
        return Err(invalid(
            name,
            format!("an array of dtype {dtype} and shape {shape:?}"),
            &format!("{expected} (convert with numpy.asarray(x, dtype=float))"),
        ));
    };
    if shape != [n, N] {
        let why = match shape.get(1) {
            Some(&c) if shape.len() == 2 && c != N => format!(
                "{expected}: a {}D batch wants {N} columns, not {c}",
                if N == 6 { 3 } else { 2 }
            ),
            _ => expected,
        };
        return Err(invalid(name, format!("an array of shape {shape:?}"), &why));
    }
    let view = array.try_readonly().map_err(|e| {
        invalid(name, "an array being written elsewhere", &format!("a readable array ({e})"))
    })?;
    for (row, target) in view.as_array().rows().into_iter().zip(out.iter_mut()) {
        for (t, v) in target.iter_mut().zip(row.iter()) {
            *t = *v;
        }
    }
    Ok(())
}

/// A grid dict of a 3D material (`{"kind": "lebedev", "points": 302, …}`, the keys of a 3D
/// scene's `[grid]` table) as the scene reader's table, so that both read it with the same
/// checks and messages (naming `grid.<key>`).
pub fn grid_table(grid: &Bound<'_, PyDict>) -> PyResult<toml::Table> {
    let mut table = toml::Table::new();
    for (k, v) in grid.iter() {
        let key: String =
            k.extract().map_err(|_| invalid("grid", describe(&k), "names (str) as keys"))?;
        let value = if v.is_instance_of::<PyBool>() {
            toml::Value::Boolean(v.extract()?)
        } else if let Ok(i) = v.extract::<i64>() {
            toml::Value::Integer(i)
        } else if let Ok(x) = v.extract::<f64>() {
            toml::Value::Float(x)
        } else if let Ok(s) = v.extract::<String>() {
            toml::Value::String(s)
        } else {
            return Err(invalid(
                &format!("grid[\"{key}\"]"),
                describe(&v),
                "a number or a string (the keys of a 3D scene's [grid] table)",
            ));
        };
        table.insert(key, value);
    }
    Ok(table)
}
