//! `gma.Batch`: many material points of one material, integrated with the GIL released, with
//! commit/revert, per-point energy and fields, and its committed state as bytes (pickling,
//! checkpoints).

use gma_batch::{Batch, Field, Parallelism, Voigt, VoigtTangent, nearest};
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyTuple, PyType};

use crate::convert::{integer, invalid, read_voigt, to_py};
use crate::material::PyMaterial;

/// ``n_points`` material points of one material, each with its own per-direction states,
/// under a general plane deformation: the finite-element protocol of MFront's MGIS.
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
/// in N/m (plane), tangents ``K[p, i, j] = ∂S_i/∂ε_j``. Compression is negative.
///
/// The points are integrated on rayon's thread pool (``parallel=True``) or one after the
/// other; both give the same bits. The GIL is released while Rust computes. A batch is
/// picklable (its committed state travels; a pending trial does not).
#[pyclass(module = "gma", name = "Batch")]
#[derive(Debug)]
pub struct PyBatch {
    batch: Batch,
    material: Py<PyMaterial>,
    strain: Vec<Voigt>,
    stress: Vec<Voigt>,
    tangent: Vec<VoigtTangent>,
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
        let m = material.get().material.clone();
        let batch = Batch::new(m, n).map_err(|e| to_py(py, e))?.with_parallelism(if parallel {
            Parallelism::Rayon
        } else {
            Parallelism::Sequential
        });
        Ok(Self {
            batch,
            material,
            strain: vec![[0.0; 3]; n],
            stress: vec![[0.0; 3]; n],
            tangent: vec![[[0.0; 3]; 3]; n],
        })
    }

    fn voigt_array<'py>(
        py: Python<'py>,
        values: impl Iterator<Item = Voigt>,
        n: usize,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        PyArray1::from_iter(py, values.flatten()).reshape([n, 3])
    }

    /// Integrates (GIL released) into the scratch buffers.
    pub(crate) fn integrate_scratch(&mut self, py: Python<'_>, tangent: bool) -> PyResult<()> {
        let Self { batch, strain, stress, tangent: k, .. } = self;
        py.detach(|| batch.integrate(strain, stress, if tangent { Some(k) } else { None }))
            .map_err(|e| to_py(py, e))
    }

    pub(crate) fn read_strain(&mut self, strain: &Bound<'_, PyAny>) -> PyResult<()> {
        let n = self.batch.len();
        read_voigt("strain", strain, n, &mut self.strain)
    }

    pub(crate) fn scratch(&mut self) -> (&mut Batch, &[Voigt], &mut [Voigt], &mut [VoigtTangent]) {
        (&mut self.batch, &self.strain, &mut self.stress, &mut self.tangent)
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
    ///
    /// Raises ValueError for a strain of the wrong type, dtype or shape, NaN or infinite, or
    /// not the strain of a deformation (``I + 2G`` positive definite); IntegrationError (with
    /// the failed points) when some points cannot be integrated. Either way no committed state
    /// changes and no trial is pending.
    #[pyo3(signature = (strain, tangent=true))]
    fn integrate<'py>(
        &mut self,
        py: Python<'py>,
        strain: &Bound<'py, PyAny>,
        tangent: bool,
    ) -> PyResult<StressAndTangent<'py>> {
        self.batch.revert();
        self.read_strain(strain)?;
        self.integrate_scratch(py, tangent)?;
        let n = self.batch.len();
        let s = Self::voigt_array(py, self.stress.iter().copied(), n)?;
        let k = if tangent {
            let flat = self.tangent.iter().flat_map(|t| t.iter().flatten().copied());
            Some(PyArray1::from_iter(py, flat).reshape([n, 3, 3])?)
        } else {
            None
        };
        Ok((s, k))
    }

    /// Commits the trial states of the last successful ``integrate``.
    ///
    /// Raises RuntimeError when there is none (nothing changes).
    fn update(&mut self, py: Python<'_>) -> PyResult<()> {
        self.batch.update().map_err(|e| to_py(py, e))
    }

    /// Discards the trial states of the last ``integrate`` (nothing if none is pending).
    fn revert(&mut self) {
        self.batch.revert();
    }

    /// Whether a successful ``integrate`` waits for ``update()`` or ``revert()``.
    #[getter]
    fn pending(&self) -> bool {
        self.batch.pending()
    }

    /// The number of points.
    #[getter]
    fn n_points(&self) -> usize {
        self.batch.len()
    }

    /// The number of computed directions per point (``material.n_directions``).
    #[getter]
    fn n_directions(&self) -> usize {
        self.batch.n_directions()
    }

    /// The material.
    #[getter]
    fn material(&self, py: Python<'_>) -> Py<PyMaterial> {
        self.material.clone_ref(py)
    }

    /// Whether points are integrated on rayon's pool (same results either way).
    #[getter]
    fn parallel(&self) -> bool {
        self.batch.parallelism() == Parallelism::Rayon
    }

    #[setter]
    fn set_parallel(&mut self, parallel: bool) {
        self.batch.set_parallelism(if parallel {
            Parallelism::Rayon
        } else {
            Parallelism::Sequential
        });
    }

    /// The stored elastic energy density ``Σ w U`` (J/m²) of every point's committed state,
    /// shape (n_points,).
    fn energy<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.batch.energy())
    }

    /// The committed strains (Voigt), shape (n_points, 3).
    fn strain<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Self::voigt_array(py, self.batch.strains(), self.batch.len())
    }

    /// The committed stresses (N/m), shape (n_points, 3).
    fn stress<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Self::voigt_array(py, self.batch.stresses(), self.batch.len())
    }

    /// A per-direction field of the committed states, shape (n_points, n_directions):
    /// ``"U"`` (the direction's elastic energy at the committed strain, J/m², before the
    /// quadrature weight), ``"D_eta"``, ``"D_tau"``, ``"lambda_c"`` (m), ``"lambda_t"`` (m).
    /// Column j is the direction ``material.directions[j]``.
    fn field<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let f = field_of(name)?;
        let values = py.detach(|| self.batch.field(f));
        PyArray1::from_vec(py, values).reshape([self.batch.len(), self.batch.n_directions()])
    }

    /// The committed state as bytes (material, strains, stresses, energies, every
    /// direction's internal variables; bit-exact). A pending trial is not saved.
    fn save_state<'py>(&self, py: Python<'py>) -> Bound<'py, PyBytes> {
        let bytes = py.detach(|| self.batch.save());
        PyBytes::new(py, &bytes)
    }

    /// Restores the committed state from ``save_state()`` bytes of a batch of the same
    /// material and size; a pending trial is discarded. Raises ValueError for bytes that are
    /// not such a state (the batch is then unchanged).
    fn load_state(&mut self, py: Python<'_>, state: &[u8]) -> PyResult<()> {
        let batch = &mut self.batch;
        py.detach(|| batch.load(state)).map_err(|e| to_py(py, e))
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
        let restored = py.detach(|| Batch::from_bytes(state)).map_err(|e| to_py(py, e))?;
        // The state holds the law's material, not the specimen's e₀: Eqn. 61's.
        let spec = restored.material().spec().clone();
        let material = Py::new(py, PyMaterial::from_spec(py, spec, None, None)?)?;
        let mut b = Self::make(py, material, restored.len(), parallel)?;
        b.batch = restored.with_parallelism(b.batch.parallelism());
        Ok(b)
    }

    fn __setstate__(&mut self, py: Python<'_>, state: &[u8]) -> PyResult<()> {
        self.load_state(py, state)
    }

    /// Pickling: ``Batch(material, n_points, parallel)`` then its committed state.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<Bound<'py, PyTuple>> {
        let py = slf.py();
        let this = slf.borrow();
        let args = (this.material.clone_ref(py), this.batch.len(), this.parallel());
        let state = this.save_state(py);
        (slf.get_type(), args, state).into_pyobject(py)
    }

    fn __len__(&self) -> usize {
        self.batch.len()
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let m = self.material.bind(py).repr()?;
        Ok(format!(
            "gma.Batch({m}, n_points={}, parallel={}){}",
            self.batch.len(),
            if self.parallel() { "True" } else { "False" },
            if self.batch.pending() { "  # trial pending" } else { "" }
        ))
    }
}
