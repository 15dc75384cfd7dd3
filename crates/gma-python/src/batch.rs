//! `gma.Batch`: many material points of one material, integrated with the GIL released, with
//! commit/revert, per-point energy and fields, and its committed state as bytes (pickling,
//! checkpoints).

use gma_batch::{
    Batch, BatchError, BatchGrid, Field, OrientationGrid, Parallelism, SolidGrid, VoigtOf,
    VoigtTangentOf, nearest, state_dimension,
};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple, PyType};

use crate::convert::{integer, invalid, read_voigt, to_py};
use crate::material::{AnyMaterial, PyMaterial};

/// A batch of one dimension with its scratch buffers (strain in, stress and tangent out).
#[derive(Debug)]
pub(crate) struct Points<G: BatchGrid> {
    pub(crate) batch: Batch<G>,
    pub(crate) strain: Vec<VoigtOf<G>>,
    pub(crate) stress: Vec<VoigtOf<G>>,
    pub(crate) tangent: Vec<VoigtTangentOf<G>>,
}

impl<G: BatchGrid> Points<G> {
    fn new(batch: Batch<G>) -> Self {
        let n = batch.len();
        let zero = gma_homogenizer::Tensor::components(&gma_homogenizer::TensorOf::<G>::default());
        Self {
            strain: vec![zero; n],
            stress: vec![zero; n],
            tangent: vec![
                <gma_homogenizer::TensorOf<G> as gma_homogenizer::Tensor>::ZERO_TANGENT;
                n
            ],
            batch,
        }
    }

    /// Integrates (the caller releases the GIL) into the scratch buffers.
    pub(crate) fn integrate(&mut self, tangent: bool) -> Result<(), BatchError> {
        let Self { batch, strain, stress, tangent: k } = self;
        batch.integrate(strain, stress, if tangent { Some(k) } else { None })
    }
}

/// The batch of either dimension.
#[derive(Debug)]
pub(crate) enum AnyPoints {
    /// 2D.
    Plane(Points<OrientationGrid>),
    /// 3D.
    Solid(Points<SolidGrid>),
}

/// Runs `$body` with `$p` the batch's [`Points`] of either dimension (the code is the same,
/// its types those of the dimension).
macro_rules! each {
    ($points:expr, $p:ident => $body:expr) => {
        match $points {
            $crate::batch::AnyPoints::Plane($p) => $body,
            $crate::batch::AnyPoints::Solid($p) => $body,
        }
    };
}
pub(crate) use each;

/// The Voigt components of a dimension's strain, for messages.
fn strain_names(dimension: usize) -> &'static str {
    if dimension == 3 { SolidGrid::STRAIN_NAMES } else { OrientationGrid::STRAIN_NAMES }
}

/// ``n_points`` material points of one material, each with its own per-direction states,
/// under a general plane deformation (2D) or a general deformation in space (3D): the
/// finite-element protocol of MFront's MGIS.
///
/// ``Batch(material, n_points, parallel=True)``
///
/// - ``integrate(strain)`` goes from the committed states to trial states at the
///   end-of-step strains and returns the stress and the consistent tangent of every point;
/// - ``update()`` commits the trial states, ``revert()`` discards them; integrating twice
///   without ``update()`` starts both times from the committed states.
///
/// Conventions: strains in Voigt order ``(ε11, ε22, γ12)`` with ``γ12 = 2 G12`` (G the
/// Green–St-Venant strain), stresses ``(S11, S22, S12)`` of the second Piola–Kirchhoff stress
/// in N/m (plane), tangents ``K[p, i, j] = ∂S_i/∂ε_j``. Compression is negative. In 3D the
/// order is that of Abaqus and MFront, ``(ε11, ε22, ε33, γ12, γ13, γ23)`` with
/// ``γij = 2 Gij``, stresses ``(S11, S22, S33, S12, S13, S23)`` in Pa, K of shape (n, 6, 6).
///
/// The points are integrated on rayon's thread pool (``parallel=True``) or one after the
/// other; both give the same bits. The GIL is released while Rust computes. A batch is
/// picklable (its committed state travels; a pending trial does not).
#[pyclass(module = "gma", name = "Batch")]
#[derive(Debug)]
pub struct PyBatch {
    pub(crate) points: AnyPoints,
    material: Py<PyMaterial>,
}

/// What `integrate` returns: the stresses and, if asked for, the tangents.
type StressAndTangent<'py> = (Bound<'py, PyArray2<f64>>, Option<Bound<'py, PyArray3<f64>>>);

fn field_of(name: &str) -> PyResult<Field> {
    Field::ALL.into_iter().find(|f| f.name() == name).ok_or_else(|| {
        let names: Vec<&str> = Field::ALL.iter().map(|f| f.name()).collect();
        let hint =
            nearest(name, &names).map(|n| format!(" (did you mean \"{n}\"?)")).unwrap_or_default();
        invalid("field", format!("\"{name}\""), &format!("one of {}{hint}", names.join(", ")))
    })
}

impl PyBatch {
    fn make(py: Python<'_>, material: Py<PyMaterial>, n: usize, parallel: bool) -> PyResult<Self> {
        let parallelism = if parallel { Parallelism::Rayon } else { Parallelism::Sequential };
        let points = match material.get().material.clone() {
            AnyMaterial::Plane(m) => AnyPoints::Plane(Points::new(
                Batch::new(m, n).map_err(|e| to_py(py, e))?.with_parallelism(parallelism),
            )),
            AnyMaterial::Solid(m) => AnyPoints::Solid(Points::new(
                Batch::new(m, n).map_err(|e| to_py(py, e))?.with_parallelism(parallelism),
            )),
        };
        Ok(Self { points, material })
    }

    /// Rows of Voigt vectors as a `(n, width)` array.
    fn voigt_array<'py, const N: usize>(
        py: Python<'py>,
        values: impl Iterator<Item = [f64; N]>,
        n: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        PyArray1::from_iter(py, values.flatten()).reshape([n, N])
    }

    /// Integrates (GIL released) into the scratch buffers.
    pub(crate) fn integrate_scratch(&mut self, py: Python<'_>, tangent: bool) -> PyResult<()> {
        let points = &mut self.points;
        py.detach(|| each!(points, p => p.integrate(tangent))).map_err(|e| to_py(py, e))
    }

    pub(crate) fn read_strain(&mut self, strain: &Bound<'_, PyAny>) -> PyResult<()> {
        let d = self.dimension();
        each!(&mut self.points, p => {
            let n = p.batch.len();
            read_voigt("strain", strain, n, &mut p.strain, strain_names(d))
        })
    }

    fn dimension(&self) -> usize {
        match self.points {
            AnyPoints::Plane(_) => 2,
            AnyPoints::Solid(_) => 3,
        }
    }

    fn len(&self) -> usize {
        each!(&self.points, p => p.batch.len())
    }
}

#[pymethods]
impl PyBatch {
    #[new]
    #[pyo3(signature = (material, n_points, parallel=true))]
    fn new(
        py: Python<'_>,
        material: &Bound<'_, PyAny>,
        n_points: &Bound<'_, PyAny>,
        parallel: bool,
    ) -> PyResult<Self> {
        let material = material
            .cast::<PyMaterial>()
            .map_err(|_| invalid("material", crate::convert::describe(material), "a gma.Material"))?
            .clone()
            .unbind();
        let n = integer("n_points", n_points, 1, "a number of points ≥ 1")?;
        Self::make(py, material, n, parallel)
    }

    /// Integrates every point from its committed state to the end-of-step ``strain``.
    ///
    /// ``strain``: float64 array of shape (n_points, 3), Voigt ``(ε11, ε22, γ12)``.
    /// Returns ``(S, K)``: the stresses, shape (n_points, 3), and the consistent tangents
    /// ``K[p, i, j] = ∂S_i/∂ε_j``, shape (n_points, 3, 3) — or None with ``tangent=False``.
    /// In 3D: ``strain`` of shape (n_points, 6), ``(ε11, ε22, ε33, γ12, γ13, γ23)``; S of
    /// shape (n_points, 6) in Pa, K of shape (n_points, 6, 6).
    ///
    /// Raises ValueError for a strain of the wrong type, dtype or shape (naming the number of
    /// columns the batch wants), NaN or infinite, or not the strain of a deformation
    /// (``I + 2G`` positive definite); IntegrationError (with the failed points) when some
    /// points cannot be integrated. Either way no committed state changes and no trial is
    /// pending.
    #[pyo3(signature = (strain, tangent=true))]
    fn integrate<'py>(
        &mut self,
        py: Python<'py>,
        strain: &Bound<'py, PyAny>,
        tangent: bool,
    ) -> PyResult<StressAndTangent<'py>> {
        self.revert();
        self.read_strain(strain)?;
        self.integrate_scratch(py, tangent)?;
        each!(&self.points, p => {
            let n = p.batch.len();
            let s = Self::voigt_array(py, p.stress.iter().copied(), n)?;
            let k = if tangent {
                let w = p.stress[0].len();
                let flat = p.tangent.iter().flat_map(|t| t.iter().flatten().copied());
                Some(PyArray1::from_iter(py, flat).reshape([n, w, w])?)
            } else {
                None
            };
            Ok((s, k))
        })
    }

    /// Commits the trial states of the last successful ``integrate`` and adds the energy
    /// each point's step dissipated to ``dissipated()``.
    ///
    /// Raises RuntimeError when there is none (nothing changes).
    fn update(&mut self, py: Python<'_>) -> PyResult<()> {
        let points = &mut self.points;
        py.detach(|| each!(points, p => p.batch.update())).map_err(|e| to_py(py, e))
    }

    /// Discards the trial states of the last ``integrate`` (nothing if none is pending).
    fn revert(&mut self) {
        each!(&mut self.points, p => p.batch.revert());
    }

    /// Whether a successful ``integrate`` waits for ``update()`` or ``revert()``.
    #[getter]
    fn pending(&self) -> bool {
        each!(&self.points, p => p.batch.pending())
    }

    /// The number of points.
    #[getter]
    fn n_points(&self) -> usize {
        self.len()
    }

    /// The number of computed directions per point (``material.n_directions``).
    #[getter]
    fn n_directions(&self) -> usize {
        each!(&self.points, p => p.batch.n_directions())
    }

    /// The dimension of the material, 2 or 3 (3 or 6 Voigt components).
    #[getter(dimension)]
    fn dimension_py(&self) -> usize {
        self.dimension()
    }

    /// The material.
    #[getter]
    fn material(&self, py: Python<'_>) -> Py<PyMaterial> {
        self.material.clone_ref(py)
    }

    /// Whether points are integrated on rayon's pool (same results either way).
    #[getter]
    fn parallel(&self) -> bool {
        each!(&self.points, p => p.batch.parallelism()) == Parallelism::Rayon
    }

    #[setter]
    fn set_parallel(&mut self, parallel: bool) {
        let parallelism = if parallel { Parallelism::Rayon } else { Parallelism::Sequential };
        each!(&mut self.points, p => p.batch.set_parallelism(parallelism));
    }

    /// The stored elastic energy density ``Σ w U`` of every point's committed state (J/m² in
    /// 2D, J/m³ in 3D), shape (n_points,).
    fn energy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, each!(&self.points, p => p.batch.energy()))
    }

    /// The energy density every point has dissipated so far (J/m² in 2D, J/m³ in 3D), shape
    /// (n_points,): the sum over its committed steps of the material's dissipation
    /// (``docs/model.md`` §3), added by ``update()`` and never by a trial; never decreasing.
    fn dissipated<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, each!(&self.points, p => p.batch.dissipated()))
    }

    /// The committed strains (Voigt), shape (n_points, 3) in 2D, (n_points, 6) in 3D.
    fn strain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        each!(&self.points, p => Self::voigt_array(py, p.batch.strains(), p.batch.len()))
    }

    /// The committed stresses (N/m in 2D, Pa in 3D), shape (n_points, 3) or (n_points, 6).
    fn stress<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        each!(&self.points, p => Self::voigt_array(py, p.batch.stresses(), p.batch.len()))
    }

    /// A per-direction field of the committed states, shape (n_points, n_directions):
    /// ``"U"`` (the direction's elastic energy at the committed strain, J/m², before the
    /// quadrature weight), ``"D_eta"``, ``"D_tau"``, ``"lambda_c"`` (m), ``"lambda_t"`` (m).
    /// Column j is the direction ``material.directions[j]``.
    fn field<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let f = field_of(name)?;
        let points = &self.points;
        let values = py.detach(|| each!(points, p => p.batch.field(f)));
        PyArray1::from_vec(py, values).reshape([self.len(), self.n_directions()])
    }

    /// The committed state as bytes (material, strains, stresses, energies, every
    /// direction's internal variables; bit-exact). A pending trial is not saved.
    fn save_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let points = &self.points;
        let bytes = py.detach(|| each!(points, p => p.batch.save()));
        PyBytes::new(py, &bytes)
    }

    /// Restores the committed state from ``save_state()`` bytes of a batch of the same
    /// material and size; a pending trial is discarded. Raises ValueError for bytes that are
    /// not such a state (the batch is then unchanged).
    fn load_state(&mut self, py: Python<'_>, state: &[u8]) -> PyResult<()> {
        let points = &mut self.points;
        py.detach(|| each!(points, p => p.batch.load(state))).map_err(|e| to_py(py, e))
    }

    /// A new batch (with its own material) from ``save_state()`` bytes.
    #[classmethod]
    #[pyo3(signature = (state, parallel=true))]
    fn from_state(
        _cls: &Bound<'_, PyType>,
        py: Python<'_>,
        state: &[u8],
        parallel: bool,
    ) -> PyResult<Self> {
        let parallelism = if parallel { Parallelism::Rayon } else { Parallelism::Sequential };
        // The state holds the law's material, not the specimen's e₀: Eqn. 61's.
        let (points, material) = if state_dimension(state).map_err(|e| to_py(py, e))? == 3 {
            let b = py.detach(|| Batch::<SolidGrid>::restore(state)).map_err(|e| to_py(py, e))?;
            let spec = b.material().spec().clone();
            let m = PyMaterial::from_solid_spec(py, spec, None, None)?;
            (AnyPoints::Solid(Points::new(b.with_parallelism(parallelism))), m)
        } else {
            let b = py.detach(|| Batch::from_bytes(state)).map_err(|e| to_py(py, e))?;
            let m = PyMaterial::from_spec(py, b.material().spec().clone(), None, None)?;
            (AnyPoints::Plane(Points::new(b.with_parallelism(parallelism))), m)
        };
        Ok(Self { points, material: Py::new(py, material)? })
    }

    fn __setstate__(&mut self, py: Python<'_>, state: &[u8]) -> PyResult<()> {
        self.load_state(py, state)
    }

    /// Pickling: ``Batch(material, n_points, parallel)`` then its committed state.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let this = slf.borrow();
        let args = (this.material.clone_ref(py), this.len(), this.parallel());
        let state = this.save_state(py);
        (slf.get_type(), args, state).into_pyobject(py)
    }

    fn __len__(&self) -> usize {
        self.len()
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let m = self.material.bind(py).repr()?;
        Ok(format!(
            "gma.Batch({m}, n_points={}, parallel={}){}",
            self.len(),
            if self.parallel() { "True" } else { "False" },
            if self.pending() { "  # trial pending" } else { "" }
        ))
    }
}
