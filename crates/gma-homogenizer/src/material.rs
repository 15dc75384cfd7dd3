//! The material as every driver sees it: one object-safe [`Material`] (a homogenised step of
//! every direction from committed to trial states, the stress, the consistent tangent, the
//! energy), the committed/trial state buffers with commit and revert ([`DirectionStates`]),
//! and the one factory ([`build`]) that turns runtime effect flags into a monomorphised
//! per-direction kernel.
//!
//! Everything above this module — the material-point drivers, the scene runner, the command
//! line, the batch, the Python module — holds a `&dyn Material` or `Arc<dyn Material>` and is
//! compiled once; only the orientation loop and the grain-pair law below it are compiled per
//! effect set (32 instantiations of [`LawMaterial`]), so an effect that is off costs nothing
//! per direction.
use std::fmt::Debug;

use gma_law::{
    ConsistentTangent, EffectFlags, EffectSet, GmaLaw, LawError, PairLaw, PairState, Params,
    Sliding,
};

#[cfg(doc)]
use crate::DEFAULT_PARALLEL_THRESHOLD;
use crate::space::{Grid, TangentOf, TensorOf};
use crate::states::{DirectionState, StateKind, States, StatesMut, StatesRef};
use crate::tangent::TangentGeometry;
use crate::{DirectionField, Homogenized, Homogenizer, OrientationGrid, Parallelism, StepError};

/// The error of a material step: the failing direction and the law's reason.
pub type MaterialError = StepError<LawError>;

/// A homogenised material: a grain-pair law on an orientation grid (of the plane, the
/// default, or of the sphere), behind one object-safe interface. Implementations must be
/// deterministic (same inputs, same bits), which is what makes every driver's parallel and
/// sequential results identical.
pub trait Material<G: Grid = OrientationGrid>: Send + Sync + Debug {
    /// The orientation grid (one state per computed node).
    fn grid(&self) -> &G;

    /// The grain-pair distance `L` (m).
    fn pair_length(&self) -> f64;

    /// Whether a step runs its directions on rayon's pool.
    fn runs_parallel(&self) -> bool;

    /// The kind of per-direction state the law carries ([`StateKind::Sliding`] with
    /// tangential plasticity, [`StateKind::Pair`] without).
    fn state_kind(&self) -> StateKind;

    /// The virgin state of every computed direction.
    fn virgin_states(&self) -> States {
        States::virgin(self.state_kind(), self.grid().len())
    }

    /// One step of every direction from the `committed` states to the strain `g`, writing
    /// the trial states into `trial`; returns the stress and the energy density.
    ///
    /// # Errors
    /// The first direction (in grid order) whose update failed, a non-finite strain, or a
    /// shear strain on a quadrant-reduced grid.
    ///
    /// # Panics
    /// If the states are not of [`Material::state_kind`] or do not have one entry per
    /// computed node.
    fn step(
        &self,
        g: &TensorOf<G>,
        committed: StatesRef<'_>,
        trial: StatesMut<'_>,
    ) -> Result<Homogenized<TensorOf<G>>, MaterialError>;

    /// The consistent tangent `dS/dG` of the update `committed → trial` at strain `g`.
    ///
    /// # Panics
    /// As [`Material::step`].
    fn tangent(
        &self,
        g: &TensorOf<G>,
        committed: StatesRef<'_>,
        trial: StatesRef<'_>,
    ) -> TangentOf<G>;

    /// The stress and energy of converged `states` at strain `g`, without any update.
    ///
    /// # Panics
    /// As [`Material::step`].
    fn evaluate(&self, g: &TensorOf<G>, states: StatesRef<'_>) -> Homogenized<TensorOf<G>>;

    /// Per-direction displacements, states (the normal law's part) and responses of
    /// converged `states` at `g`.
    ///
    /// # Panics
    /// As [`Material::step`].
    fn fields(
        &self,
        g: &TensorOf<G>,
        states: StatesRef<'_>,
    ) -> Vec<DirectionField<PairState, G::Direction>>;

    /// The energy the step `committed → trial` at `g` dissipated (≥ 0) and the hardening
    /// energy stored in `trial` ([`Homogenizer::dissipation`]).
    ///
    /// # Panics
    /// As [`Material::step`].
    fn dissipation(
        &self,
        g: &TensorOf<G>,
        committed: StatesRef<'_>,
        trial: StatesRef<'_>,
    ) -> (f64, f64);
}

/// The law's own states in `s`, or the panic of a caller that mixed up materials.
#[track_caller]
fn view<S: DirectionState>(s: StatesRef<'_>) -> &[S] {
    match S::slice(s) {
        Some(s) => s,
        None => panic!("states of kind {:?} given to a material of kind {:?}", s.kind(), S::KIND),
    }
}

#[track_caller]
fn view_mut<S: DirectionState>(s: StatesMut<'_>) -> &mut [S] {
    let kind = s.kind();
    match S::slice_mut(s) {
        Some(s) => s,
        None => panic!("states of kind {kind:?} given to a material of kind {:?}", S::KIND),
    }
}

/// Anything that lends a [`Homogenizer`] over a law whose state is a [`DirectionState`]: a
/// borrowed `Homogenizer` itself, or a [`LawMaterial`] that owns its law and grid. Every such
/// type is a [`Material`], by one blanket implementation.
pub trait HomogenizerSource: Send + Sync + Debug {
    /// The law's per-direction state.
    type State: DirectionState;
    /// The grain-pair law.
    type Law: ConsistentTangent<State = Self::State, Error = LawError> + Debug;
    /// The grid.
    type Grid: Grid;

    /// The homogenizer to step with.
    fn homogenizer(&self) -> Homogenizer<'_, Self::Law, Self::Grid>;

    /// The consistent tangent of the step `committed → trial` at `g`
    /// ([`Homogenizer::tangent`]); a source that keeps the grid's node-only parts of the
    /// tangent uses them (the same bits).
    fn step_tangent(
        &self,
        g: &TensorOf<Self::Grid>,
        committed: &[Self::State],
        trial: &[Self::State],
    ) -> TangentOf<Self::Grid> {
        self.homogenizer().tangent(g, committed, trial)
    }
}

impl<L, G> HomogenizerSource for Homogenizer<'_, L, G>
where
    L: ConsistentTangent<State: DirectionState, Error = LawError> + Debug,
    G: Grid,
{
    type State = L::State;
    type Law = L;
    type Grid = G;

    fn homogenizer(&self) -> Homogenizer<'_, L, G> {
        *self
    }
}

impl<S: HomogenizerSource> Material<S::Grid> for S {
    fn grid(&self) -> &S::Grid {
        self.homogenizer().grid()
    }

    fn pair_length(&self) -> f64 {
        self.homogenizer().law().pair_length()
    }

    fn runs_parallel(&self) -> bool {
        self.homogenizer().runs_parallel()
    }

    fn state_kind(&self) -> StateKind {
        S::State::KIND
    }

    fn step(
        &self,
        g: &TensorOf<S::Grid>,
        committed: StatesRef<'_>,
        trial: StatesMut<'_>,
    ) -> Result<Homogenized<TensorOf<S::Grid>>, MaterialError> {
        self.homogenizer().step(g, view(committed), view_mut(trial))
    }

    fn tangent(
        &self,
        g: &TensorOf<S::Grid>,
        committed: StatesRef<'_>,
        trial: StatesRef<'_>,
    ) -> TangentOf<S::Grid> {
        self.step_tangent(g, view(committed), view(trial))
    }

    fn evaluate(
        &self,
        g: &TensorOf<S::Grid>,
        states: StatesRef<'_>,
    ) -> Homogenized<TensorOf<S::Grid>> {
        self.homogenizer().evaluate(g, view::<S::State>(states))
    }

    fn fields(
        &self,
        g: &TensorOf<S::Grid>,
        states: StatesRef<'_>,
    ) -> Vec<DirectionField<PairState, <S::Grid as Grid>::Direction>> {
        let fields = self.homogenizer().fields(g, view::<S::State>(states));
        fields
            .into_iter()
            .map(|f| DirectionField {
                node: f.node,
                u_eta: f.u_eta,
                u_tau: f.u_tau,
                state: *f.state.pair(),
                response: f.response,
            })
            .collect()
    }

    fn dissipation(
        &self,
        g: &TensorOf<S::Grid>,
        committed: StatesRef<'_>,
        trial: StatesRef<'_>,
    ) -> (f64, f64) {
        self.homogenizer().dissipation(g, view(committed), view(trial))
    }
}

/// A law and a grid owned together: the [`Material`] the factory builds (a [`Homogenizer`]
/// borrows them instead, for code that keeps both itself).
#[derive(Debug, Clone)]
pub struct LawMaterial<L, G: Grid = OrientationGrid> {
    law: L,
    grid: G,
    /// The node-only parts of the consistent tangent, computed once for the grid.
    geometry: TangentGeometry<G::Direction>,
    parallelism: Parallelism,
}

impl<L: PairLaw, G: Grid> LawMaterial<L, G> {
    /// The material of `law` on `grid`, parallel above [`DEFAULT_PARALLEL_THRESHOLD`] nodes.
    pub fn new(law: L, grid: G) -> Self {
        let geometry = TangentGeometry::new(&grid);
        Self { law, grid, geometry, parallelism: Parallelism::Rayon }
    }

    /// The same material with another parallelism.
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }

    /// The law.
    pub fn law(&self) -> &L {
        &self.law
    }
}

impl<L, G> HomogenizerSource for LawMaterial<L, G>
where
    L: ConsistentTangent<State: DirectionState, Error = LawError> + Send + Debug,
    G: Grid,
{
    type State = L::State;
    type Law = L;
    type Grid = G;

    fn homogenizer(&self) -> Homogenizer<'_, L, G> {
        Homogenizer::new(&self.law, &self.grid).with_parallelism(self.parallelism)
    }

    fn step_tangent(
        &self,
        g: &TensorOf<G>,
        committed: &[L::State],
        trial: &[L::State],
    ) -> TangentOf<G> {
        self.homogenizer().tangent_on(&self.geometry, g, committed, trial)
    }
}

/// What a material is made of: everything [`build`] needs. The grid is of the plane by
/// default ([`OrientationGrid`]), or of the sphere ([`crate::SolidGrid`]).
#[derive(Debug, Clone, PartialEq)]
pub struct MaterialSpec<G = OrientationGrid> {
    /// The law's parameters (validated by [`build`]).
    pub params: Params,
    /// The effects that are on.
    pub effects: EffectFlags,
    /// The orientation grid.
    pub grid: G,
    /// The iteration cap of every KKT solve ([`gma_law::DEFAULT_MAX_ITERATIONS`] by default).
    pub max_iterations: usize,
    /// How the orientation loop runs.
    pub parallelism: Parallelism,
}

impl<G> MaterialSpec<G> {
    /// The paper's law (every effect on) with `params` on `grid`, default settings.
    pub fn new(params: Params, grid: G) -> Self {
        Self {
            params,
            effects: EffectFlags::default(),
            grid,
            max_iterations: gma_law::DEFAULT_MAX_ITERATIONS,
            parallelism: Parallelism::Rayon,
        }
    }
}

/// Builds the material of `spec`: the one place where runtime effect flags become a
/// compiled kernel. Each of the 32 combinations of the paper's five effects is its own
/// instantiation of [`LawMaterial`] over `GmaLaw<EffectSet<..>>`, in which the effects that
/// are off do not exist; with tangential plasticity on, the law is `Sliding<EffectSet<..>>`
/// over the same `GmaLaw` (32 more), whose states are [`StateKind::Sliding`].
///
/// # Errors
/// [`LawError::InvalidParameter`] for invalid parameters.
pub fn build<G: Grid>(spec: &MaterialSpec<G>) -> Result<Box<dyn Material<G>>, LawError> {
    G::build_material(spec)
}

/// [`build`], instantiated by each grid's [`Grid::build_material`].
pub(crate) fn build_kernel<G: Grid>(
    spec: &MaterialSpec<G>,
) -> Result<Box<dyn Material<G>>, LawError> {
    let f = spec.effects;
    let index = usize::from(f.duffing)
        | usize::from(f.tension_compression) << 1
        | usize::from(f.normal_damage) << 2
        | usize::from(f.tangential_damage) << 3
        | usize::from(f.plasticity) << 4;
    if f.tangential_plasticity {
        builders::<G, true>()[index](spec)
    } else {
        builders::<G, false>()[index](spec)
    }
}

type Builder<G> = fn(&MaterialSpec<G>) -> Result<Box<dyn Material<G>>, LawError>;

/// `builders()[bits]`, with bit 0 Duffing, 1 the tension/compression switch, 2 normal damage,
/// 3 tangential damage, 4 plasticity (the order of [`EffectSet`]'s parameters); `S` chooses
/// the law with tangential plasticity.
fn builders<G: Grid, const S: bool>() -> [Builder<G>; 32] {
    [
        build_one::<G, S, false, false, false, false, false>, // 00000
        build_one::<G, S, true, false, false, false, false>,  // 00001
        build_one::<G, S, false, true, false, false, false>,  // 00010
        build_one::<G, S, true, true, false, false, false>,   // 00011
        build_one::<G, S, false, false, true, false, false>,  // 00100
        build_one::<G, S, true, false, true, false, false>,   // 00101
        build_one::<G, S, false, true, true, false, false>,   // 00110
        build_one::<G, S, true, true, true, false, false>,    // 00111
        build_one::<G, S, false, false, false, true, false>,  // 01000
        build_one::<G, S, true, false, false, true, false>,   // 01001
        build_one::<G, S, false, true, false, true, false>,   // 01010
        build_one::<G, S, true, true, false, true, false>,    // 01011
        build_one::<G, S, false, false, true, true, false>,   // 01100
        build_one::<G, S, true, false, true, true, false>,    // 01101
        build_one::<G, S, false, true, true, true, false>,    // 01110
        build_one::<G, S, true, true, true, true, false>,     // 01111
        build_one::<G, S, false, false, false, false, true>,  // 10000
        build_one::<G, S, true, false, false, false, true>,   // 10001
        build_one::<G, S, false, true, false, false, true>,   // 10010
        build_one::<G, S, true, true, false, false, true>,    // 10011
        build_one::<G, S, false, false, true, false, true>,   // 10100
        build_one::<G, S, true, false, true, false, true>,    // 10101
        build_one::<G, S, false, true, true, false, true>,    // 10110
        build_one::<G, S, true, true, true, false, true>,     // 10111
        build_one::<G, S, false, false, false, true, true>,   // 11000
        build_one::<G, S, true, false, false, true, true>,    // 11001
        build_one::<G, S, false, true, false, true, true>,    // 11010
        build_one::<G, S, true, true, false, true, true>,     // 11011
        build_one::<G, S, false, false, true, true, true>,    // 11100
        build_one::<G, S, true, false, true, true, true>,     // 11101
        build_one::<G, S, false, true, true, true, true>,     // 11110
        build_one::<G, S, true, true, true, true, true>,      // 11111
    ]
}

fn build_one<
    G: Grid,
    const S: bool,
    const A: bool,
    const B: bool,
    const C: bool,
    const D: bool,
    const E: bool,
>(
    spec: &MaterialSpec<G>,
) -> Result<Box<dyn Material<G>>, LawError> {
    let grid = spec.grid.clone();
    Ok(if S {
        let law = Sliding::<EffectSet<A, B, C, D, E>>::new(spec.params)?
            .with_max_iterations(spec.max_iterations);
        Box::new(LawMaterial::new(law, grid).with_parallelism(spec.parallelism))
    } else {
        let law = GmaLaw::<EffectSet<A, B, C, D, E>>::new(spec.params)?
            .with_max_iterations(spec.max_iterations);
        Box::new(LawMaterial::new(law, grid).with_parallelism(spec.parallelism))
    })
}

/// The committed and trial states of every direction of one material point: a step writes
/// the trial states from the committed ones, [`DirectionStates::commit`] makes them the new
/// committed states, [`DirectionStates::revert`] discards them. Both are O(1) (a swap, a
/// flag). A failed step never changes the committed states.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectionStates {
    committed: States,
    trial: States,
    /// Whether `trial` holds the result of a successful step not yet committed or reverted.
    pending: bool,
}

impl DirectionStates {
    /// The virgin state of every computed direction of `material`.
    pub fn virgin<G: Grid>(material: &dyn Material<G>) -> Self {
        Self::from_committed(material.virgin_states())
    }

    /// Resumes from converged states.
    pub fn from_committed(committed: impl Into<States>) -> Self {
        let committed = committed.into();
        Self { trial: committed.clone(), committed, pending: false }
    }

    /// The committed states.
    pub fn committed(&self) -> StatesRef<'_> {
        self.committed.as_ref()
    }

    /// The committed states, owned.
    pub fn committed_states(&self) -> &States {
        &self.committed
    }

    /// The trial states of the last successful step, or the committed states when there is
    /// none pending (after a commit, a revert or a failed step).
    pub fn trial(&self) -> StatesRef<'_> {
        if self.pending { self.trial.as_ref() } else { self.committed.as_ref() }
    }

    /// Whether a successful step waits to be committed or reverted.
    pub fn pending(&self) -> bool {
        self.pending
    }

    /// One step of `material` from the committed states to `g`, into the trial states.
    ///
    /// # Errors
    /// As [`Material::step`]; the committed states are untouched either way, and after a
    /// failure no trial is pending.
    ///
    /// # Panics
    /// If the states do not belong to `material`'s grid and law.
    #[track_caller]
    pub fn step<G: Grid>(
        &mut self,
        material: &dyn Material<G>,
        g: &TensorOf<G>,
    ) -> Result<Homogenized<TensorOf<G>>, MaterialError> {
        self.pending = false;
        let h = material.step(g, self.committed.as_ref(), self.trial.as_mut())?;
        self.pending = true;
        Ok(h)
    }

    /// The consistent tangent at `g` of the pending step (committed → trial).
    ///
    /// # Panics
    /// If the states do not belong to `material`'s grid and law.
    #[track_caller]
    pub fn tangent<G: Grid>(&self, material: &dyn Material<G>, g: &TensorOf<G>) -> TangentOf<G> {
        material.tangent(g, self.committed(), self.trial())
    }

    /// The dissipation of the pending step (committed → trial) at `g` and the hardening
    /// energy of its trial states ([`Material::dissipation`]); zeros when none is pending.
    ///
    /// # Panics
    /// If the states do not belong to `material`'s grid and law.
    #[track_caller]
    pub fn dissipation<G: Grid>(&self, material: &dyn Material<G>, g: &TensorOf<G>) -> (f64, f64) {
        if self.pending {
            material.dissipation(g, self.committed(), self.trial.as_ref())
        } else {
            (0.0, material.dissipation(g, self.committed(), self.committed()).1)
        }
    }

    /// Makes the pending trial states the committed ones (nothing if none is pending).
    pub fn commit(&mut self) {
        if self.pending {
            std::mem::swap(&mut self.committed, &mut self.trial);
            self.pending = false;
        }
    }

    /// Discards the pending trial states.
    pub fn revert(&mut self) {
        self.pending = false;
    }

    /// The number of directions.
    pub fn len(&self) -> usize {
        self.committed.len()
    }

    /// Whether there are no directions.
    pub fn is_empty(&self) -> bool {
        self.committed.is_empty()
    }
}
