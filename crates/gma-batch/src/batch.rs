//! The batch: `n` material points of one material, each with its committed and trial
//! per-direction states, integrated together (rayon over points) with the consistent
//! tangent, and committed or reverted together; written once over the dimension
//! ([`BatchGrid`]: the plane by default, or space).

use gma_homogenizer::{
    DirectionState, Material, MaterialError, OrientationGrid, Parallelism, States, StatesMut,
    StatesRef, StepError, Tensor, TensorOf,
};
use gma_kinematics::Sym2;
use gma_law::LawError;
use gma_scene::Field;
use rayon::prelude::*;

use crate::dimension::{VoigtOf, VoigtTangentOf, tensor_to_voigt, voigt_to_tensor};
use crate::{BatchError, BatchGrid, BatchMaterial};

/// A strain `(ε11, ε22, γ12)` (engineering shear `γ12 = 2 G12`) or a stress `(S11, S22, S12)`
/// (N/m), in Voigt order.
pub type Voigt = [f64; 3];

/// `K[i][j] = ∂S_i/∂ε_j` in Voigt order (N/m): columns `ε11, ε22, γ12`.
pub type VoigtTangent = [[f64; 3]; 3];

/// The Green–St-Venant tensor of a Voigt strain (`G12 = γ12 / 2`).
pub fn voigt_to_strain(e: &Voigt) -> Sym2 {
    Sym2 { xx: e[0], yy: e[1], xy: 0.5 * e[2] }
}

/// The Voigt strain of a Green–St-Venant tensor (`γ12 = 2 G12`).
pub fn strain_to_voigt(g: &Sym2) -> Voigt {
    [g.xx, g.yy, 2.0 * g.xy]
}

/// A strain `(ε11, ε22, ε33, γ12, γ13, γ23)` (engineering shears `γij = 2 Gij`, the order of
/// Abaqus and MFront) or a stress `(S11, S22, S33, S12, S13, S23)` (Pa), in Voigt order.
pub type Voigt6 = [f64; 6];

/// `K[i][j] = ∂S_i/∂ε_j` in the Voigt order of [`Voigt6`] (Pa).
pub type VoigtTangent6 = [[f64; 6]; 6];

/// One failed point: its index and the material's error (the direction, its angle, and the
/// law's reason with the iteration count and residual).
#[derive(Debug, Clone, PartialEq)]
pub struct PointFailure {
    /// The point's index in the batch.
    pub point: usize,
    /// Why it failed.
    pub error: MaterialError,
}

impl PointFailure {
    /// The index of the computed direction that failed, if a direction did.
    pub fn direction(&self) -> Option<usize> {
        match &self.error {
            StepError::Direction { index, .. } | StepError::SphereDirection { index, .. } => {
                Some(*index)
            }
            _ => None,
        }
    }

    /// That direction as a unit vector of space (`(cos θ, sin θ, 0)` in the plane).
    pub fn direction_vector(&self) -> Option<[f64; 3]> {
        match &self.error {
            StepError::Direction { theta_deg, .. } => {
                let t = theta_deg.to_radians();
                Some([t.cos(), t.sin(), 0.0])
            }
            StepError::SphereDirection { n, .. } => Some(*n),
            _ => None,
        }
    }

    /// The angle of that direction in degrees (in the plane).
    pub fn theta_deg(&self) -> Option<f64> {
        match &self.error {
            StepError::Direction { theta_deg, .. } => Some(*theta_deg),
            _ => None,
        }
    }

    /// The smallest non-dimensional KKT residual reached, if the law did not converge.
    pub fn residual(&self) -> Option<f64> {
        match &self.error {
            StepError::Direction { source, .. } | StepError::SphereDirection { source, .. } => {
                match source.as_ref() {
                    LawError::KktNotConverged { residual, .. } => Some(*residual),
                    _ => None,
                }
            }
            _ => None,
        }
    }
}

impl std::fmt::Display for PointFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "point {}: {}", self.point, self.error)
    }
}

/// The trial side of one point, written by [`Batch::integrate`].
#[derive(Debug, Clone)]
struct Slot<G: BatchGrid> {
    strain: TensorOf<G>,
    stress: TensorOf<G>,
    energy: f64,
    tangent: VoigtTangentOf<G>,
    failure: Option<MaterialError>,
}

impl<G: BatchGrid> Slot<G> {
    fn empty() -> Self {
        Self {
            strain: TensorOf::<G>::default(),
            stress: TensorOf::<G>::default(),
            energy: 0.0,
            tangent: <TensorOf<G> as Tensor>::ZERO_TANGENT,
            failure: None,
        }
    }
}

/// `n` material points of one material, of the plane (the default) or of space
/// (`Batch<SolidGrid>`). Every point has its own committed and trial per-direction states;
/// [`Batch::integrate`] goes from the committed states to trial states at given strains,
/// [`Batch::update`] commits them (and adds the energy each point's step dissipated),
/// [`Batch::revert`] discards them.
///
/// All buffers are allocated once, when the batch is made: an integration allocates nothing
/// (unless a point fails, for its error). The sequential and the parallel integration give
/// the same bits, since every point is computed by the same sequential code.
#[derive(Debug, Clone)]
pub struct Batch<G: BatchGrid = OrientationGrid> {
    material: BatchMaterial<G>,
    n: usize,
    m: usize,
    parallelism: Parallelism,
    committed: States,
    trial: States,
    committed_strain: Vec<TensorOf<G>>,
    committed_stress: Vec<TensorOf<G>>,
    committed_energy: Vec<f64>,
    committed_dissipated: Vec<f64>,
    slots: Vec<Slot<G>>,
    pending: bool,
}

/// Checks one Voigt strain: finite, and the strain of a deformation.
pub(crate) fn check_strain<G: BatchGrid>(
    i: usize,
    e: &VoigtOf<G>,
) -> Result<TensorOf<G>, BatchError> {
    let show = || {
        let parts: Vec<String> = e.as_ref().iter().map(|v| format!("{v:e}")).collect();
        format!("({})", parts.join(", "))
    };
    if !e.as_ref().iter().all(|v| v.is_finite()) {
        return Err(BatchError::invalid(
            format!("strain[{i}]"),
            show(),
            format!("finite numbers ({}): NaN and infinity are not strains", G::STRAIN_NAMES),
        ));
    }
    let g = voigt_to_tensor::<G>(e);
    if let Some(why) = G::deformation_error(&g) {
        return Err(BatchError::invalid(
            format!("strain[{i}]"),
            show(),
            format!(
                "the Green–St-Venant strain of a deformation ({}, {}), with C = I + 2G \
                 positive definite; here {why}",
                G::STRAIN_NAMES,
                G::SHEAR_NOTE
            ),
        ));
    }
    Ok(g)
}

impl<G: BatchGrid> Batch<G> {
    /// `n_points` virgin points of `material`, integrated in parallel over points.
    ///
    /// # Errors
    /// [`BatchError::Invalid`] for `n_points = 0`.
    pub fn new(material: BatchMaterial<G>, n_points: usize) -> Result<Self, BatchError> {
        if n_points == 0 {
            return Err(BatchError::invalid("n_points", 0, "at least one point"));
        }
        let m = material.n_directions();
        let kind = material.material().state_kind();
        let total = n_points.checked_mul(m).filter(|t| *t <= isize::MAX as usize / 128);
        let Some(total) = total else {
            return Err(BatchError::invalid(
                "n_points",
                n_points,
                format!("a batch whose {m} states per point fit in memory"),
            ));
        };
        Ok(Self {
            material,
            n: n_points,
            m,
            parallelism: Parallelism::Rayon,
            committed: States::virgin(kind, total),
            trial: States::virgin(kind, total),
            committed_strain: vec![TensorOf::<G>::default(); n_points],
            committed_stress: vec![TensorOf::<G>::default(); n_points],
            committed_energy: vec![0.0; n_points],
            committed_dissipated: vec![0.0; n_points],
            slots: vec![Slot::empty(); n_points],
            pending: false,
        })
    }

    /// The same batch integrating its points sequentially or on rayon's pool (the results
    /// are the same bits).
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }

    /// Sets how points are integrated.
    pub fn set_parallelism(&mut self, parallelism: Parallelism) {
        self.parallelism = parallelism;
    }

    /// How points are integrated.
    pub fn parallelism(&self) -> Parallelism {
        self.parallelism
    }

    /// The material.
    pub fn material(&self) -> &BatchMaterial<G> {
        &self.material
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        self.n
    }

    /// Whether the batch has no point (never true for a constructed batch).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// The number of computed directions per point.
    pub fn n_directions(&self) -> usize {
        self.m
    }

    /// Whether a successful integration waits to be committed or reverted.
    pub fn pending(&self) -> bool {
        self.pending
    }

    /// From the committed states, the trial states of every point at the end-of-step
    /// `strain`s (Voigt, one per point), writing each point's stress into `stress` and, if
    /// given, its consistent tangent into `tangent`.
    ///
    /// Integrating again without [`Batch::update`] starts from the committed states again.
    ///
    /// # Errors
    /// [`BatchError::Invalid`] for a strain that is not finite or not a deformation (checked
    /// for every point before anything is computed); [`BatchError::Integration`] listing every
    /// point whose update failed. Either way no committed state changes and no trial is
    /// pending; the output slices are unspecified.
    ///
    /// # Panics
    /// If a slice does not have one entry per point.
    #[track_caller]
    pub fn integrate(
        &mut self,
        strain: &[VoigtOf<G>],
        stress: &mut [VoigtOf<G>],
        tangent: Option<&mut [VoigtTangentOf<G>]>,
    ) -> Result<(), BatchError> {
        assert_eq!(strain.len(), self.n, "one strain per point");
        assert_eq!(stress.len(), self.n, "one stress per point");
        if let Some(t) = &tangent {
            assert_eq!(t.len(), self.n, "one tangent per point");
        }
        self.pending = false;
        for (i, (e, slot)) in strain.iter().zip(&mut self.slots).enumerate() {
            slot.strain = check_strain::<G>(i, e)?;
        }
        let with_tangent = tangent.is_some();
        let m = self.m;
        let parallel_points = self.parallelism == Parallelism::Rayon && self.n > 1;
        // Directions in parallel only where that pays: a large grid and fewer points than
        // threads to share out. Both variants compute the same bits.
        let material: &dyn Material<G> = match self.material.wide() {
            Some(w)
                if self.parallelism == Parallelism::Rayon
                    && self.n < rayon::current_num_threads() =>
            {
                w.as_ref()
            }
            _ => self.material.material().as_ref(),
        };
        let point =
            |committed: StatesRef<'_>, mut trial: StatesMut<'_>, slot: &mut Slot<G>| match material
                .step(&slot.strain, committed, trial.reborrow())
            {
                Ok(h) => {
                    slot.stress = h.stress;
                    slot.energy = h.energy;
                    if with_tangent {
                        slot.tangent = material.tangent(&slot.strain, committed, trial.as_ref());
                    }
                    slot.failure = None;
                }
                Err(e) => slot.failure = Some(e),
            };
        each_point_mut(
            self.committed.as_ref(),
            self.trial.as_mut(),
            m,
            parallel_points,
            &mut self.slots,
            &point,
        );
        if self.slots.iter().any(|s| s.failure.is_some()) {
            let failures = self
                .slots
                .iter_mut()
                .enumerate()
                .filter_map(|(point, s)| {
                    s.failure.take().map(|error| PointFailure { point, error })
                })
                .collect();
            return Err(BatchError::Integration { failures, n_points: self.n });
        }
        for (out, s) in stress.iter_mut().zip(&self.slots) {
            *out = s.stress.components();
        }
        if let Some(t) = tangent {
            for (out, s) in t.iter_mut().zip(&self.slots) {
                *out = G::tangent_to_voigt(&s.tangent);
            }
        }
        self.pending = true;
        Ok(())
    }

    /// Commits the trial states of the last successful [`Batch::integrate`].
    ///
    /// # Errors
    /// [`BatchError::NothingPending`] when there is none (nothing changes).
    pub fn update(&mut self) -> Result<(), BatchError> {
        if !self.pending {
            return Err(BatchError::NothingPending);
        }
        // The energy each point's step dissipated, from its committed and trial states, added
        // once per committed step (the same sequential code per point either way).
        let material = self.material.material().as_ref();
        let m = self.m;
        let slots = &self.slots;
        let add = |i: usize, c: StatesRef<'_>, t: StatesRef<'_>, d: &mut f64| {
            *d += material.dissipation(&slots[i].strain, c, t).0;
        };
        each_point(
            self.committed.as_ref(),
            self.trial.as_ref(),
            m,
            self.parallelism == Parallelism::Rayon && self.n > 1,
            &mut self.committed_dissipated,
            &add,
        );
        std::mem::swap(&mut self.committed, &mut self.trial);
        for (i, s) in self.slots.iter().enumerate() {
            self.committed_strain[i] = s.strain;
            self.committed_stress[i] = s.stress;
            self.committed_energy[i] = s.energy;
        }
        self.pending = false;
        Ok(())
    }

    /// Discards the trial states of the last integration (nothing if none is pending).
    pub fn revert(&mut self) {
        self.pending = false;
    }

    /// The committed states of every point, point after point (`n × n_directions`).
    pub fn committed_states(&self) -> StatesRef<'_> {
        self.committed.as_ref()
    }

    /// The committed states of point `i`.
    ///
    /// # Panics
    /// If `i` is not a point of the batch.
    #[track_caller]
    pub fn point_states(&self, i: usize) -> StatesRef<'_> {
        assert!(i < self.n, "point {i} of a batch of {}", self.n);
        self.committed.as_ref().range(i * self.m..(i + 1) * self.m)
    }

    /// The committed strains (Voigt) of every point.
    pub fn strains(&self) -> impl ExactSizeIterator<Item = VoigtOf<G>> + '_ {
        self.committed_strain.iter().map(tensor_to_voigt::<G>)
    }

    /// The committed stresses (Voigt; N/m in the plane, Pa in space) of every point.
    pub fn stresses(&self) -> impl ExactSizeIterator<Item = VoigtOf<G>> + '_ {
        self.committed_stress.iter().map(Tensor::components)
    }

    /// The stored elastic energy density `Σ w U` (J/m² in the plane, J/m³ in space) of every
    /// point's committed state.
    pub fn energy(&self) -> &[f64] {
        &self.committed_energy
    }

    /// The energy density every point has dissipated so far (J/m² in the plane, J/m³ in
    /// space): the sum over its committed steps of [`Material::dissipation`] (`docs/model.md`
    /// §3, "Dissipation per step"), added by [`Batch::update`] and never by a trial. Each
    /// term is ≥ 0, so it never decreases.
    pub fn dissipated(&self) -> &[f64] {
        &self.committed_dissipated
    }

    /// A per-direction field of every point's committed state into `out` (`n ×
    /// n_directions`, point after point): `U` at the committed strain (J/m², before the
    /// quadrature weight), `D_eta`, `D_tau`, `lambda_c` (m), `lambda_t` (m).
    ///
    /// # Panics
    /// If `out` does not have `n × n_directions` entries.
    #[track_caller]
    pub fn field_into(&self, field: Field, out: &mut [f64]) {
        assert_eq!(out.len(), self.n * self.m, "one value per point and direction");
        let material = self.material.material().as_ref();
        let m = self.m;
        let one = |i: usize, states: StatesRef<'_>, out: &mut [f64]| match field {
            Field::U => {
                for (o, f) in out.iter_mut().zip(material.fields(&self.committed_strain[i], states))
                {
                    *o = f.response.energy;
                }
            }
            _ => {
                for (o, s) in out.iter_mut().zip(states.pairs()) {
                    *o = match field {
                        Field::DEta => s.d_eta(),
                        Field::DTau => s.d_tau(),
                        Field::LambdaC => s.lambda_c,
                        _ => s.lambda_t,
                    };
                }
            }
        };
        let parallel = self.parallelism == Parallelism::Rayon;
        match self.committed.as_ref() {
            StatesRef::Pair(c) => each_chunk(c, m, parallel, out, &one),
            StatesRef::Sliding(c) => each_chunk(c, m, parallel, out, &one),
        }
    }

    /// A per-direction field (see [`Batch::field_into`]) as a new vector.
    pub fn field(&self, field: Field) -> Vec<f64> {
        let mut out = vec![0.0; self.n * self.m];
        self.field_into(field, &mut out);
        out
    }

    /// The committed strains, stresses, energies and states, for the checkpoint.
    pub(crate) fn committed_parts(&self) -> Committed<'_, G> {
        Committed {
            strain: &self.committed_strain,
            stress: &self.committed_stress,
            energy: &self.committed_energy,
            dissipated: &self.committed_dissipated,
            states: self.committed.as_ref(),
        }
    }

    /// Replaces the committed side (already checked by the checkpoint reader); discards any
    /// pending trial.
    pub(crate) fn set_committed(&mut self, c: CommittedOwned<G>) {
        debug_assert!(c.strain.len() == self.n && c.states.len() == self.n * self.m);
        self.committed_strain = c.strain;
        self.committed_stress = c.stress;
        self.committed_energy = c.energy;
        self.committed_dissipated = c.dissipated;
        self.committed = c.states;
        self.pending = false;
    }
}

/// The committed side of a batch, borrowed (for the checkpoint writer).
pub(crate) struct Committed<'a, G: BatchGrid> {
    pub strain: &'a [TensorOf<G>],
    pub stress: &'a [TensorOf<G>],
    pub energy: &'a [f64],
    pub dissipated: &'a [f64],
    pub states: StatesRef<'a>,
}

/// The committed side of a batch, owned (from the checkpoint reader).
pub(crate) struct CommittedOwned<G: BatchGrid> {
    pub strain: Vec<TensorOf<G>>,
    pub stress: Vec<TensorOf<G>>,
    pub energy: Vec<f64>,
    pub dissipated: Vec<f64>,
    pub states: States,
}

/// `f(point's committed states, its trial states, its item)` for every point (`m` states
/// each), on rayon's pool if `parallel`: one match on the buffers' kind, then the law's own
/// slices, chunked without allocating.
fn each_point_mut<A: Send>(
    committed: StatesRef<'_>,
    trial: StatesMut<'_>,
    m: usize,
    parallel: bool,
    items: &mut [A],
    f: &(dyn Fn(StatesRef<'_>, StatesMut<'_>, &mut A) + Sync),
) {
    fn typed<S: DirectionState, A: Send>(
        c: &[S],
        t: &mut [S],
        m: usize,
        parallel: bool,
        items: &mut [A],
        f: &(dyn Fn(StatesRef<'_>, StatesMut<'_>, &mut A) + Sync),
    ) {
        if parallel {
            c.par_chunks(m)
                .zip(t.par_chunks_mut(m))
                .zip(items.par_iter_mut())
                .for_each(|((c, t), a)| f(S::wrap(c), S::wrap_mut(t), a));
        } else {
            for ((c, t), a) in c.chunks(m).zip(t.chunks_mut(m)).zip(items.iter_mut()) {
                f(S::wrap(c), S::wrap_mut(t), a);
            }
        }
    }
    match (committed, trial) {
        (StatesRef::Pair(c), StatesMut::Pair(t)) => typed(c, t, m, parallel, items, f),
        (StatesRef::Sliding(c), StatesMut::Sliding(t)) => typed(c, t, m, parallel, items, f),
        _ => unreachable!("a batch's committed and trial states are of its material's kind"),
    }
}

/// `f(point, its committed states, its trial states, its item)` for every point, read-only
/// states (as [`each_point_mut`]).
fn each_point<A: Send>(
    committed: StatesRef<'_>,
    trial: StatesRef<'_>,
    m: usize,
    parallel: bool,
    items: &mut [A],
    f: &(dyn Fn(usize, StatesRef<'_>, StatesRef<'_>, &mut A) + Sync),
) {
    fn typed<S: DirectionState, A: Send>(
        c: &[S],
        t: &[S],
        m: usize,
        parallel: bool,
        items: &mut [A],
        f: &(dyn Fn(usize, StatesRef<'_>, StatesRef<'_>, &mut A) + Sync),
    ) {
        if parallel {
            c.par_chunks(m)
                .zip(t.par_chunks(m))
                .zip(items.par_iter_mut())
                .enumerate()
                .for_each(|(i, ((c, t), a))| f(i, S::wrap(c), S::wrap(t), a));
        } else {
            for (i, ((c, t), a)) in c.chunks(m).zip(t.chunks(m)).zip(items.iter_mut()).enumerate() {
                f(i, S::wrap(c), S::wrap(t), a);
            }
        }
    }
    match (committed, trial) {
        (StatesRef::Pair(c), StatesRef::Pair(t)) => typed(c, t, m, parallel, items, f),
        (StatesRef::Sliding(c), StatesRef::Sliding(t)) => typed(c, t, m, parallel, items, f),
        _ => unreachable!("a batch's committed and trial states are of its material's kind"),
    }
}

/// `f(point, its states, its `m` outputs)` for every point.
fn each_chunk<S: DirectionState>(
    states: &[S],
    m: usize,
    parallel: bool,
    out: &mut [f64],
    f: &(dyn Fn(usize, StatesRef<'_>, &mut [f64]) + Sync),
) {
    if parallel {
        states
            .par_chunks(m)
            .zip(out.par_chunks_mut(m))
            .enumerate()
            .for_each(|(i, (s, o))| f(i, S::wrap(s), o));
    } else {
        for (i, (s, o)) in states.chunks(m).zip(out.chunks_mut(m)).enumerate() {
            f(i, S::wrap(s), o);
        }
    }
}
