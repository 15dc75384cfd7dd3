//! `gma.Material`: one material (parameters, effects, N_θ, iteration cap) on the antipodal
//! grid and the specimen's initial void ratio, immutable, picklable by its constructor
//! arguments.

use gma_batch::{BatchMaterial, BatchSpec, SceneSource, effect_flags, load_scene};
use gma_law::{Param, Specimen};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple, PyType};

use crate::convert::{integer, number, pairs, to_py};
use crate::scene_source;

/// A material of gma: the grain-pair law's parameters, which effects are on, and the
/// orientation grid (``n_theta`` directions over the circle; the batch computes the
/// ``n_theta // 2`` directions of ``[0, π)`` — a pair's direction ``c`` and ``-c`` are the
/// same — so shear is allowed).
///
/// ``Material(preset="toyoura", n_theta=360, effects=None, max_iterations=100,
/// params=None, initial_void_ratio=None, *, scale_with_k_c=False, **overrides)``
///
/// - ``preset``: ``"glass_beads"``, ``"toyoura"`` or ``"masado"`` (Table 1 of the paper), or
///   None, in which case ``params`` must give every parameter.
/// - ``effects``: a dict of ``duffing``, ``tension_compression``, ``normal_damage``,
///   ``tangential_damage``, ``plasticity`` → bool; effects not named stay on (as in scene
///   files).
/// - ``params`` and keyword ``overrides``: parameter values in SI units (see
///   ``gma.parameters()``), overriding the preset's.
/// - ``initial_void_ratio``: the specimen's e₀ (≥ 0); by default Eqn. 61 of the parameters
///   (``docs/model.md`` §6), as a scene without ``material.initial_void_ratio`` has it.
///   ``Material.from_scene`` takes the scene's. Front ends that report void ratios
///   (``gma.fe``) start from it.
/// - ``scale_with_k_c``: with a preset and a given ``k_c``, every parameter that Table 1
///   makes proportional to ``k_c`` (``k_t``, ``k_tau``, ``sigma_t``, ``sigma_c``,
///   ``sigma_tt``, ``sigma_cc``, ``sigma_tc``) is scaled with it, as the fit's k_c scaling and
///   a scene's ``material.scale_with_k_c`` do; parameters given explicitly still override.
///
/// Raises ValueError for an unknown preset, parameter or effect (naming the nearest valid
/// one), a missing parameter, or a value out of range.
#[pyclass(module = "gma", name = "Material", frozen)]
#[derive(Debug)]
pub struct PyMaterial {
    pub(crate) material: BatchMaterial,
    preset: Option<&'static str>,
    /// The specimen's initial void ratio e₀ (a scene's, a given one, or Eqn. 61's).
    initial_void_ratio: f64,
}

impl PyMaterial {
    /// The material of `spec`; `initial_void_ratio` None gives Eqn. 61 of its parameters.
    pub(crate) fn from_spec(
        py: Python<'_>,
        spec: BatchSpec,
        preset: Option<&'static str>,
        initial_void_ratio: Option<f64>,
    ) -> PyResult<Self> {
        let e0 = initial_void_ratio.unwrap_or_else(|| gma_solver::initial_void_ratio(&spec.params));
        if !(e0.is_finite() && e0 >= 0.0) {
            return Err(crate::convert::invalid(
                "initial_void_ratio",
                e0,
                "a finite void ratio ≥ 0",
            ));
        }
        let material = BatchMaterial::new(spec).map_err(|e| to_py(py, e))?;
        Ok(Self { material, preset, initial_void_ratio: e0 })
    }

    fn params_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, value) in self.material.spec().params.named() {
            d.set_item(name, value)?;
        }
        Ok(d)
    }

    fn effects_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, on) in effect_flags(&self.material.spec().effects) {
            d.set_item(name, on)?;
        }
        Ok(d)
    }
}

/// The parameter values with the preset's k_c-tied parameters scaled to the given `k_c`
/// ([`gma_law::Params::scaled_to_k_c`]) put first, so that explicit values still override.
/// Without a given `k_c` nothing is scaled; an unknown preset is left to the constructor's
/// own error.
fn scaled_to_k_c(preset: Option<&str>, values: Vec<(String, f64)>) -> PyResult<Vec<(String, f64)>> {
    let Some(name) = preset else {
        return Err(crate::convert::invalid(
            "scale_with_k_c",
            "True",
            "a preset to scale from (preset=\"glass_beads\", \"toyoura\" or \"masado\")",
        ));
    };
    let Some(specimen) = Specimen::from_name(name) else { return Ok(values) };
    let Some(k_c) = values.iter().rev().find(|(k, _)| k == "k_c").map(|(_, v)| *v) else {
        return Ok(values);
    };
    if k_c.is_nan() || k_c <= 0.0 {
        return Err(crate::convert::invalid(
            "k_c",
            k_c,
            "k_c > 0 (the preset's k_c-tied parameters are scaled by it)",
        ));
    }
    let scaled = specimen.params().scaled_to_k_c(k_c);
    let mut out: Vec<(String, f64)> = Param::ALL
        .into_iter()
        .filter(|p| p.scales_with_k_c() && *p != Param::KC)
        .map(|p| (p.name().to_owned(), p.get(&scaled)))
        .collect();
    out.extend(values);
    Ok(out)
}

#[pymethods]
impl PyMaterial {
    #[new]
    #[pyo3(signature = (preset=Some("toyoura"), n_theta=None, effects=None, max_iterations=None, params=None, initial_void_ratio=None, *, scale_with_k_c=false, **overrides))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        preset: Option<&str>,
        n_theta: Option<&Bound<'_, PyAny>>,
        effects: Option<&Bound<'_, PyDict>>,
        max_iterations: Option<&Bound<'_, PyAny>>,
        params: Option<&Bound<'_, PyDict>>,
        initial_void_ratio: Option<&Bound<'_, PyAny>>,
        scale_with_k_c: bool,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let e0 = initial_void_ratio
            .map(|v| number("initial_void_ratio", v, "a finite void ratio ≥ 0"))
            .transpose()?;
        let n_theta = match n_theta {
            Some(v) => integer("n_theta", v, 4, "an even number of directions ≥ 4")?,
            None => gma_scene::DEFAULT_N_THETA,
        };
        let max_iterations = match max_iterations {
            Some(v) => integer("max_iterations", v, 1, "at least 1 iteration per KKT solve")?,
            None => gma_law::DEFAULT_MAX_ITERATIONS,
        };
        let unit = |name: &str| {
            Param::from_name(name)
                .map_or("SI units".to_owned(), |p| format!("a number in {}", p.unit()))
        };
        let mut values = pairs("params", params, |k, v| number(k, v, &unit(k)))?;
        values.extend(pairs("overrides", overrides, |k, v| number(k, v, &unit(k)))?);
        let flags = pairs("effects", effects, |k, v| {
            v.extract::<bool>().map_err(|_| {
                crate::convert::invalid(
                    &format!("effects[\"{k}\"]"),
                    crate::convert::describe(v),
                    "True or False",
                )
            })
        })?;
        if scale_with_k_c {
            values = scaled_to_k_c(preset, values)?;
        }
        let values: Vec<(&str, f64)> = values.iter().map(|(k, v)| (k.as_str(), *v)).collect();
        let flags: Vec<(&str, bool)> = flags.iter().map(|(k, v)| (k.as_str(), *v)).collect();
        let spec = BatchSpec::from_names(preset, &values, &flags, n_theta, max_iterations)
            .map_err(|e| to_py(py, e))?;
        let preset = preset.and_then(Specimen::from_name).map(Specimen::name);
        Self::from_spec(py, spec, preset, e0)
    }

    /// The material of a scene (a path, or TOML text if the string has a newline): its
    /// parameters after ``overrides``, its effects, ``n_theta``, ``solver.max_iterations`` and
    /// its initial void ratio (``material.initial_void_ratio``, else Eqn. 61 of the parameters
    /// after ``overrides``, as ``gma run`` has it).
    #[classmethod]
    #[pyo3(signature = (scene, overrides=None))]
    fn from_scene(
        _cls: &Bound<'_, PyType>,
        py: Python<'_>,
        scene: &Bound<'_, PyAny>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let (text, path) = scene_source(scene)?;
        let over = crate::overrides(overrides)?;
        let over: Vec<(&str, f64)> = over.iter().map(|(k, v)| (k.as_str(), *v)).collect();
        let source = match &path {
            Some(p) => SceneSource::Path(p),
            None => SceneSource::Toml(&text),
        };
        let scene = load_scene(source, &over).map_err(|e| to_py(py, e))?;
        Self::from_spec(
            py,
            BatchSpec::from_scene(&scene),
            scene.preset.map(Specimen::name),
            Some(scene.geometry.initial_void_ratio),
        )
    }

    /// The parameters (dict: name → value in SI units).
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.params_dict(py)
    }

    /// The effects (dict: name → bool).
    #[getter]
    fn effects<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.effects_dict(py)
    }

    /// The specimen's initial void ratio e₀: the scene's or the given one, else Eqn. 61 of the
    /// parameters (``docs/model.md`` §6).
    #[getter]
    fn initial_void_ratio(&self) -> f64 {
        self.initial_void_ratio
    }

    /// The preset the material started from, or None.
    #[getter]
    fn preset(&self) -> Option<&'static str> {
        self.preset
    }

    /// The number of directions over the full circle, N_θ.
    #[getter]
    fn n_theta(&self) -> usize {
        self.material.spec().n_theta
    }

    /// The number of computed directions per point, N_θ/2.
    #[getter]
    fn n_directions(&self) -> usize {
        self.material.n_directions()
    }

    /// The iteration cap of every KKT solve.
    #[getter]
    fn max_iterations(&self) -> usize {
        self.material.spec().max_iterations
    }

    /// The angles θ (radians, in [0, π)) of the computed directions, shape (n_directions,);
    /// each stands for θ and θ + π.
    #[getter]
    fn directions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.material.directions())
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyMaterial>().is_ok_and(|o| {
            let o = o.get();
            o.material == self.material
                && o.initial_void_ratio.to_bits() == self.initial_void_ratio.to_bits()
        })
    }

    fn __hash__(&self) -> u64 {
        let s = self.material.spec();
        let mut h = s.n_theta as u64 ^ ((s.max_iterations as u64) << 20);
        h = h.rotate_left(7) ^ self.initial_void_ratio.to_bits();
        for (_, v) in s.params.named() {
            h = h.rotate_left(7) ^ v.to_bits();
        }
        for (i, (_, on)) in effect_flags(&s.effects).into_iter().enumerate() {
            h ^= u64::from(on) << (50 + i);
        }
        h
    }

    fn __repr__(&self) -> String {
        let s = self.material.spec();
        let base = self.preset.and_then(Specimen::from_name).map(Specimen::params);
        let changed: Vec<String> = Param::ALL
            .iter()
            .filter(|p| base.is_none_or(|b| p.get(&b) != p.get(&s.params)))
            .map(|p| format!("{}={:e}", p.name(), p.get(&s.params)))
            .collect();
        let off: Vec<String> = effect_flags(&s.effects)
            .iter()
            .filter(|(_, on)| !on)
            .map(|(n, _)| format!("\"{n}\": False"))
            .collect();
        let mut parts = vec![match self.preset {
            Some(p) => format!("preset=\"{p}\""),
            None => "preset=None".to_owned(),
        }];
        parts.push(format!("n_theta={}", s.n_theta));
        if !off.is_empty() {
            parts.push(format!("effects={{{}}}", off.join(", ")));
        }
        if s.max_iterations != gma_law::DEFAULT_MAX_ITERATIONS {
            parts.push(format!("max_iterations={}", s.max_iterations));
        }
        parts.extend(changed);
        if self.initial_void_ratio.to_bits() != gma_solver::initial_void_ratio(&s.params).to_bits()
        {
            parts.push(format!("initial_void_ratio={:e}", self.initial_void_ratio));
        }
        format!("gma.Material({})", parts.join(", "))
    }

    /// Pickling: the constructor with every parameter given.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let this = slf.get();
        let args = (
            this.preset,
            this.n_theta(),
            this.effects_dict(py)?,
            this.max_iterations(),
            this.params_dict(py)?,
            this.initial_void_ratio,
        );
        (slf.get_type(), args).into_pyobject(py)
    }
}
