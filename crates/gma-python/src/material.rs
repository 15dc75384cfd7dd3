//! `gma.Material`: one material (parameters, effects, iteration cap) on the antipodal grid
//! of the circle (2D, N_θ) or on a grid of the sphere (3D, `docs/model.md` §10) and the
//! specimen's initial void ratio, immutable, picklable (2D by its constructor arguments, 3D
//! by its spec, so that a grid read from a node file travels with its nodes).

use gma_batch::{
    BatchMaterial, BatchSpec, SceneSource, SolidGrid, SolidSpec, effect_flags, load_scene,
    named_material,
};
use gma_homogenizer::SphereRule;
use gma_law::{EffectFlags, Param, Params, Specimen};
use gma_scene::{SolidGridSpec, reduction_name};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyTuple, PyType};

use crate::convert::{grid_table, integer, invalid, number, pairs, to_py};
use crate::scene_source;

/// The built material of either dimension.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum AnyMaterial {
    /// 2D: the antipodal grid of the circle.
    Plane(BatchMaterial),
    /// 3D: a grid of the sphere.
    Solid(BatchMaterial<SolidGrid>),
}

impl AnyMaterial {
    fn params(&self) -> &Params {
        match self {
            Self::Plane(m) => &m.spec().params,
            Self::Solid(m) => &m.spec().params,
        }
    }

    fn effects(&self) -> &EffectFlags {
        match self {
            Self::Plane(m) => &m.spec().effects,
            Self::Solid(m) => &m.spec().effects,
        }
    }

    fn max_iterations(&self) -> usize {
        match self {
            Self::Plane(m) => m.spec().max_iterations,
            Self::Solid(m) => m.spec().max_iterations,
        }
    }

    pub(crate) fn n_directions(&self) -> usize {
        match self {
            Self::Plane(m) => m.n_directions(),
            Self::Solid(m) => m.n_directions(),
        }
    }

    pub(crate) fn dimension(&self) -> usize {
        match self {
            Self::Plane(_) => 2,
            Self::Solid(_) => 3,
        }
    }
}

/// The sphere's grid of a grid dict (the keys of a 3D scene's `[grid]`; a node file relative
/// to the working directory).
fn solid_grid(grid: &Bound<'_, PyDict>) -> PyResult<SolidGrid> {
    let table = grid_table(grid)?;
    SolidGridSpec::from_table(&table, "grid")
        .and_then(|g| g.build("grid"))
        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))
}

/// A grid of the sphere as the dict a constructor takes (a given set as its node count).
fn grid_dict<'py>(py: Python<'py>, grid: &SolidGrid) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    match grid.sphere().rule() {
        SphereRule::Lebedev { points } => {
            d.set_item("kind", "lebedev")?;
            d.set_item("points", points)?;
        }
        SphereRule::Product { polar, azimuthal } => {
            d.set_item("kind", "product")?;
            d.set_item("polar", polar)?;
            d.set_item("azimuth", azimuthal)?;
        }
        SphereRule::Given => {
            d.set_item("kind", "given")?;
            d.set_item("points", grid.sphere().full_len())?;
        }
    }
    d.set_item("reduction", reduction_name(grid.reduction()))?;
    d.set_item("density", grid.density())?;
    Ok(d)
}

/// A material of gma: the grain-pair law's parameters, which effects are on, and the
/// orientation grid (2D: ``n_theta`` directions over the circle; the batch computes the
/// ``n_theta // 2`` directions of ``[0, π)`` — a pair's direction ``c`` and ``-c`` are the
/// same — so shear is allowed; 3D: a grid of the sphere).
///
/// ``Material(preset="toyoura", n_theta=360, effects=None, max_iterations=100,
/// params=None, initial_void_ratio=None, *, dimension=2, grid=None, scale_with_k_c=False,
/// **overrides)``
///
/// - ``dimension``: 2 (the paper's plane model, the default) or 3 (space, ``docs/model.md``
///   §10: stress in Pa, Voigt vectors of 6 components).
/// - ``grid`` (3D only; default Lebedev 590, antipodal, as in a scene): the grid of the sphere
///   as a dict with the keys of a
///   3D scene's ``[grid]`` table: ``{"kind": "lebedev", "points": 302}``,
///   ``{"kind": "product", "polar": N, "azimuth": M}`` or ``{"kind": "file", "path": ...}``
///   (relative to the working directory), with optional ``"reduction"`` (``"antipodal"`` by
///   default, exact for every strain; ``"full"``; ``"octant"`` only for diagonal strains)
///   and ``"density"`` (the grain-pair density ρ in 1/m, default 1/t of the paper).
///   ``n_theta`` is the circle's and is refused in 3D.
///
/// - ``preset``: ``"glass_beads"``, ``"toyoura"`` or ``"masado"`` (Table 1 of the paper), or
///   None, in which case ``params`` must give every parameter.
/// - ``effects``: a dict of ``duffing``, ``tension_compression``, ``normal_damage``,
///   ``tangential_damage``, ``plasticity``, ``tangential_plasticity`` → bool; effects not
///   named keep their defaults (as in scene files): the paper's five on, sliding at the
///   contacts (``tangential_plasticity``, docs/model.md §11, beyond the paper) off.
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
    pub(crate) material: AnyMaterial,
    preset: Option<&'static str>,
    /// The specimen's initial void ratio e₀ (a scene's, a given one, or Eqn. 61's).
    initial_void_ratio: f64,
}

impl PyMaterial {
    /// The 2D material of `spec`; `initial_void_ratio` None gives Eqn. 61 of its parameters.
    pub(crate) fn from_spec(
        py: Python<'_>,
        spec: BatchSpec,
        preset: Option<&'static str>,
        initial_void_ratio: Option<f64>,
    ) -> PyResult<Self> {
        let material = BatchMaterial::new(spec).map_err(|e| to_py(py, e))?;
        Self::of(AnyMaterial::Plane(material), preset, initial_void_ratio)
    }

    /// The 3D material of `spec`, as [`PyMaterial::from_spec`].
    pub(crate) fn from_solid_spec(
        py: Python<'_>,
        spec: SolidSpec,
        preset: Option<&'static str>,
        initial_void_ratio: Option<f64>,
    ) -> PyResult<Self> {
        let material = BatchMaterial::solid(spec).map_err(|e| to_py(py, e))?;
        Self::of(AnyMaterial::Solid(material), preset, initial_void_ratio)
    }

    fn of(
        material: AnyMaterial,
        preset: Option<&'static str>,
        initial_void_ratio: Option<f64>,
    ) -> PyResult<Self> {
        let e0 =
            initial_void_ratio.unwrap_or_else(|| gma_solver::initial_void_ratio(material.params()));
        if !(e0.is_finite() && e0 >= 0.0) {
            return Err(crate::convert::invalid(
                "initial_void_ratio",
                e0,
                "a finite void ratio ≥ 0",
            ));
        }
        Ok(Self { material, preset, initial_void_ratio: e0 })
    }

    fn params_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, value) in self.material.params().named() {
            d.set_item(name, value)?;
        }
        Ok(d)
    }

    fn effects_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (name, on) in effect_flags(self.material.effects()) {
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
    #[pyo3(signature = (preset=Some("toyoura"), n_theta=None, effects=None, max_iterations=None, params=None, initial_void_ratio=None, *, dimension=None, grid=None, scale_with_k_c=false, **overrides))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        preset: Option<&str>,
        n_theta: Option<&Bound<'_, PyAny>>,
        effects: Option<&Bound<'_, PyDict>>,
        max_iterations: Option<&Bound<'_, PyAny>>,
        params: Option<&Bound<'_, PyDict>>,
        initial_void_ratio: Option<&Bound<'_, PyAny>>,
        dimension: Option<&Bound<'_, PyAny>>,
        grid: Option<&Bound<'_, PyAny>>,
        scale_with_k_c: bool,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let e0 = initial_void_ratio
            .map(|v| number("initial_void_ratio", v, "a finite void ratio ≥ 0"))
            .transpose()?;
        let expected = "2 (the plane, the paper's model) or 3 (space, docs/model.md §10)";
        let dimension = match dimension {
            Some(v) => integer("dimension", v, 2, expected)?,
            None => 2,
        };
        if let (3, Some(n)) = (dimension, n_theta) {
            return Err(invalid(
                "n_theta",
                crate::convert::describe(n),
                "no n_theta with dimension=3: it is the circle's; the sphere's grid is \
                 grid={\"kind\": ...}",
            ));
        }
        let grid = match (dimension, grid) {
            (2, None) => None,
            (2, Some(g)) => {
                return Err(invalid(
                    "grid",
                    crate::convert::describe(g),
                    "no grid with dimension=2: it describes a grid of the sphere (dimension=3); \
                     a 2D material has n_theta",
                ));
            }
            (3, Some(g)) => {
                let g = g.cast::<PyDict>().map_err(|_| {
                    invalid(
                        "grid",
                        crate::convert::describe(g),
                        "a dict such as {\"kind\": \"lebedev\", \"points\": 302}",
                    )
                })?;
                Some(solid_grid(g)?)
            }
            (3, None) => {
                // The scenes' default: Lebedev 590, antipodal (docs/accuracy-3d.md).
                Some(
                    SolidGridSpec::default()
                        .build("grid")
                        .map_err(|e| pyo3::exceptions::PyValueError::new_err(e.to_string()))?,
                )
            }
            (d, _) => return Err(invalid("dimension", d, expected)),
        };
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
        let name = preset.and_then(Specimen::from_name).map(Specimen::name);
        if let Some(grid) = grid {
            let named = named_material(preset, &values, &flags).map_err(|e| to_py(py, e))?;
            let spec = SolidSpec::on(named, grid, max_iterations).map_err(|e| to_py(py, e))?;
            return Self::from_solid_spec(py, spec, name, e0);
        }
        let spec = BatchSpec::from_names(preset, &values, &flags, n_theta, max_iterations)
            .map_err(|e| to_py(py, e))?;
        Self::from_spec(py, spec, name, e0)
    }

    /// A 3D material from its spec as JSON (what pickling writes), with its preset name and
    /// e₀.
    #[classmethod]
    fn _from_solid_json(
        _cls: &Bound<'_, PyType>,
        py: Python<'_>,
        json: &str,
        preset: Option<&str>,
        initial_void_ratio: f64,
    ) -> PyResult<Self> {
        let spec: SolidSpec = serde_json::from_str(json)
            .map_err(|e| invalid("state", "the JSON given", &format!("a 3D material ({e})")))?;
        let preset = preset.and_then(Specimen::from_name).map(Specimen::name);
        Self::from_solid_spec(py, spec, preset, Some(initial_void_ratio))
    }

    /// The material of a scene (a path, or TOML text if the string has a newline): its
    /// parameters after ``overrides``, its effects, ``n_theta`` (2D) or its grid of the sphere
    /// (3D, ``dimension = 3``; a node file relative to the scene file), ``solver.max_iterations``
    /// and its initial void ratio (``material.initial_void_ratio``, else Eqn. 61 of the
    /// parameters after ``overrides``, as ``gma run`` has it).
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
        let (preset, e0) =
            (scene.preset.map(Specimen::name), Some(scene.geometry.initial_void_ratio));
        if scene.dimension.number() == 3 {
            let spec = SolidSpec::from_scene(&scene).map_err(|e| to_py(py, e))?;
            return Self::from_solid_spec(py, spec, preset, e0);
        }
        Self::from_spec(py, BatchSpec::from_scene(&scene), preset, e0)
    }

    /// The dimension: 2 (the plane) or 3 (space).
    #[getter]
    fn dimension(&self) -> usize {
        self.material.dimension()
    }

    /// The grid of the sphere of a 3D material as a dict (``kind``, ``points`` or ``polar``
    /// and ``azimuth``, ``reduction``, ``density``; a grid read from a node file is
    /// ``{"kind": "given", "points": n}``), None in 2D.
    #[getter]
    fn grid<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyDict>>> {
        match &self.material {
            AnyMaterial::Plane(_) => Ok(None),
            AnyMaterial::Solid(m) => grid_dict(py, m.grid()).map(Some),
        }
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

    /// The number of directions over the full circle, N_θ (None in 3D).
    #[getter]
    fn n_theta(&self) -> Option<usize> {
        match &self.material {
            AnyMaterial::Plane(m) => Some(m.spec().n_theta),
            AnyMaterial::Solid(_) => None,
        }
    }

    /// The number of computed directions per point (N_θ/2 in 2D; the reduced grid's nodes in
    /// 3D).
    #[getter]
    fn n_directions(&self) -> usize {
        self.material.n_directions()
    }

    /// The iteration cap of every KKT solve.
    #[getter]
    fn max_iterations(&self) -> usize {
        self.material.max_iterations()
    }

    /// 2D: the angles θ (radians, in [0, π)) of the computed directions, shape
    /// (n_directions,), each standing for θ and θ + π. 3D: their unit vectors, shape
    /// (n_directions, 3) (on the antipodal grid each stands for n and −n).
    #[getter]
    fn directions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.material {
            AnyMaterial::Plane(m) => Ok(PyArray1::from_vec(py, m.directions()).into_any()),
            AnyMaterial::Solid(m) => {
                let v = m.direction_vectors();
                let n = v.len();
                Ok(PyArray1::from_iter(py, v.into_iter().flatten()).reshape([n, 3])?.into_any())
            }
        }
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> bool {
        other.cast::<PyMaterial>().is_ok_and(|o| {
            let o = o.get();
            o.material == self.material
                && o.initial_void_ratio.to_bits() == self.initial_void_ratio.to_bits()
        })
    }

    fn __hash__(&self) -> u64 {
        let m = &self.material;
        let size = self.n_theta().unwrap_or(m.n_directions() << 1 | 1) as u64;
        let mut h = size ^ ((m.max_iterations() as u64) << 20);
        h = h.rotate_left(7) ^ self.initial_void_ratio.to_bits();
        for (_, v) in m.params().named() {
            h = h.rotate_left(7) ^ v.to_bits();
        }
        for (i, (_, on)) in effect_flags(m.effects()).into_iter().enumerate() {
            h ^= u64::from(on) << (50 + i);
        }
        h
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let params = self.material.params();
        let base = self.preset.and_then(Specimen::from_name).map(Specimen::params);
        let changed: Vec<String> = Param::ALL
            .iter()
            .filter(|p| base.is_none_or(|b| p.get(&b) != p.get(params)))
            .map(|p| format!("{}={:e}", p.name(), p.get(params)))
            .collect();
        let defaults = effect_flags(&EffectFlags::default());
        let off: Vec<String> = effect_flags(self.material.effects())
            .iter()
            .zip(defaults)
            .filter(|((_, on), (_, default))| on != default)
            .map(|((n, on), _)| format!("\"{n}\": {}", if *on { "True" } else { "False" }))
            .collect();
        let mut parts = vec![match self.preset {
            Some(p) => format!("preset=\"{p}\""),
            None => "preset=None".to_owned(),
        }];
        match &self.material {
            AnyMaterial::Plane(m) => parts.push(format!("n_theta={}", m.spec().n_theta)),
            AnyMaterial::Solid(m) => {
                parts.push("dimension=3".to_owned());
                parts.push(format!("grid={}", grid_dict(py, m.grid())?.repr()?));
            }
        }
        if !off.is_empty() {
            parts.push(format!("effects={{{}}}", off.join(", ")));
        }
        let max_iterations = self.material.max_iterations();
        if max_iterations != gma_law::DEFAULT_MAX_ITERATIONS {
            parts.push(format!("max_iterations={max_iterations}"));
        }
        parts.extend(changed);
        if self.initial_void_ratio.to_bits() != gma_solver::initial_void_ratio(params).to_bits() {
            parts.push(format!("initial_void_ratio={:e}", self.initial_void_ratio));
        }
        Ok(format!("gma.Material({})", parts.join(", ")))
    }

    /// Pickling: the constructor with every parameter given (2D), the spec as JSON (3D, so a
    /// grid of given nodes travels with them).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let this = slf.get();
        if let AnyMaterial::Solid(m) = &this.material {
            let json = serde_json::to_string(m.spec())
                .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
            let restore = slf.get_type().getattr("_from_solid_json")?;
            return (restore, (json, this.preset, this.initial_void_ratio)).into_pyobject(py);
        }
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
