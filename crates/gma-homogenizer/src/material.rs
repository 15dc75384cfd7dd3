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
};

#[cfg(doc)]
use crate::DEFAULT_PARALLEL_THRESHOLD;
use crate::space::{Grid, TangentOf, TensorOf};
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

    /// One step of every direction from the `committed` states to the strain `g`, writing
    /// the trial states into `trial`; returns the stress and the energy density.
    ///
    /// # Errors
    /// The first direction (in grid order) whose update failed, a non-finite strain, or a
    /// shear strain on a quadrant-reduced grid.
    ///
    /// # Panics
    /// If a slice does not have one entry per computed node.
    fn step(
        &self,
        g: &TensorOf<G>,
        committed: &[PairState],
        trial: &mut [PairState],
    ) -> Result<Homogenized<TensorOf<G>>, MaterialError>;

    /// The consistent tangent `dS/dG` of the update `committed → trial` at strain `g`.
    ///
    /// # Panics
    /// If a slice does not have one entry per computed node.
    fn tangent(
        &self,
        g: &TensorOf<G>,
        committed: &[PairState],
        trial: &[PairState],
    ) -> TangentOf<G>;

    /// The stress and energy of converged `states` at strain `g`, without any update.
    ///
    /// # Panics
    /// If `states` does not have one entry per computed node.
    fn evaluate(&self, g: &TensorOf<G>, states: &[PairState]) -> Homogenized<TensorOf<G>>;

    /// Per-direction displacements, states and responses of converged `states` at `g`.
    ///
    /// # Panics
    /// If `states` does not have one entry per computed node.
    fn fields(
        &self,
        g: &TensorOf<G>,
        states: &[PairState],
    ) -> Vec<DirectionField<PairState, G::Direction>>;

    /// The energy the step `committed → trial` at `g` dissipated (≥ 0) and the hardening
    /// energy stored in `trial` ([`Homogenizer::dissipation`]).
    ///
    /// # Panics
    /// If a slice does not have one entry per computed node.
    fn dissipation(
        &self,
        g: &TensorOf<G>,
        committed: &[PairState],
        trial: &[PairState],
    ) -> (f64, f64);
}

/// Anything that lends a [`Homogenizer`] over a law of [`PairState`]s: a borrowed
/// `Homogenizer` itself, or a [`LawMaterial`] that owns its law and grid. Every such type is a
/// [`Material`], by one blanket implementation.
pub trait HomogenizerSource: Send + Sync + Debug {
    /// The grain-pair law.
    type Law: ConsistentTangent<State = PairState, Error = LawError> + Debug;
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
        committed: &[PairState],
        trial: &[PairState],
    ) -> TangentOf<Self::Grid> {
        self.homogenizer().tangent(g, committed, trial)
    }
}

impl<L, G> HomogenizerSource for Homogenizer<'_, L, G>
where
    L: ConsistentTangent<State = PairState, Error = LawError> + Debug,
    G: Grid,
{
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

    fn step(
        &self,
        g: &TensorOf<S::Grid>,
        committed: &[PairState],
        trial: &mut [PairState],
    ) -> Result<Homogenized<TensorOf<S::Grid>>, MaterialError> {
        self.homogenizer().step(g, committed, trial)
    }

    fn tangent(
        &self,
        g: &TensorOf<S::Grid>,
        committed: &[PairState],
        trial: &[PairState],
    ) -> TangentOf<S::Grid> {
        self.step_tangent(g, committed, trial)
    }

    fn evaluate(
        &self,
        g: &TensorOf<S::Grid>,
        states: &[PairState],
    ) -> Homogenized<TensorOf<S::Grid>> {
        self.homogenizer().evaluate(g, states)
    }

    fn fields(
        &self,
        g: &TensorOf<S::Grid>,
        states: &[PairState],
    ) -> Vec<DirectionField<PairState, <S::Grid as Grid>::Direction>> {
        self.homogenizer().fields(g, states)
    }

    fn dissipation(
        &self,
        g: &TensorOf<S::Grid>,
        committed: &[PairState],
        trial: &[PairState],
    ) -> (f64, f64) {
        self.homogenizer().dissipation(g, committed, trial)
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
    L: ConsistentTangent<State = PairState, Error = LawError> + Send + Debug,
    G: Grid,
{
    type Law = L;
    type Grid = G;

    fn homogenizer(&self) -> Homogenizer<'_, L, G> {
        Homogenizer::new(&self.law, &self.grid).with_parallelism(self.parallelism)
    }

    fn step_tangent(
        &self,
        g: &TensorOf<G>,
        committed: &[PairState],
        trial: &[PairState],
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
/// compiled kernel. Each of the 32 flag combinations is its own instantiation of
/// [`LawMaterial`] over `GmaLaw<EffectSet<..>>`, in which the effects that are off do not
/// exist.
///
/// # Errors
/// [`LawError::InvalidParameter`] for invalid parameters.
pub fn build<G: Grid>(spec: &MaterialSpec<G>) -> Result<Box<dyn Material<G>>, LawError> {
    let f = spec.effects;
    let index = usize::from(f.duffing)
        | usize::from(f.tension_compression) << 1
        | usize::from(f.normal_damage) << 2
        | usize::from(f.tangential_damage) << 3
        | usize::from(f.plasticity) << 4;
    builders::<G>()[index](spec)
}

type Builder<G> = fn(&MaterialSpec<G>) -> Result<Box<dyn Material<G>>, LawError>;

/// `builders()[bits]`, with bit 0 Duffing, 1 the tension/compression switch, 2 normal damage,
/// 3 tangential damage, 4 plasticity (the order of [`EffectSet`]'s parameters).
fn builders<G: Grid>() -> [Builder<G>; 32] {
    [
        build_one::<G, false, false, false, false, false>, // 00000
        build_one::<G, true, false, false, false, false>,  // 00001
        build_one::<G, false, true, false, false, false>,  // 00010
        build_one::<G, true, true, false, false, false>,   // 00011
        build_one::<G, false, false, true, false, false>,  // 00100
        build_one::<G, true, false, true, false, false>,   // 00101
        build_one::<G, false, true, true, false, false>,   // 00110
        build_one::<G, true, true, true, false, false>,    // 00111
        build_one::<G, false, false, false, true, false>,  // 01000
        build_one::<G, true, false, false, true, false>,   // 01001
        build_one::<G, false, true, false, true, false>,   // 01010
        build_one::<G, true, true, false, true, false>,    // 01011
        build_one::<G, false, false, true, true, false>,   // 01100
        build_one::<G, true, false, true, true, false>,    // 01101
        build_one::<G, false, true, true, true, false>,    // 01110
        build_one::<G, true, true, true, true, false>,     // 01111
        build_one::<G, false, false, false, false, true>,  // 10000
        build_one::<G, true, false, false, false, true>,   // 10001
        build_one::<G, false, true, false, false, true>,   // 10010
        build_one::<G, true, true, false, false, true>,    // 10011
        build_one::<G, false, false, true, false, true>,   // 10100
        build_one::<G, true, false, true, false, true>,    // 10101
        build_one::<G, false, true, true, false, true>,    // 10110
        build_one::<G, true, true, true, false, true>,     // 10111
        build_one::<G, false, false, false, true, true>,   // 11000
        build_one::<G, true, false, false, true, true>,    // 11001
        build_one::<G, false, true, false, true, true>,    // 11010
        build_one::<G, true, true, false, true, true>,     // 11011
        build_one::<G, false, false, true, true, true>,    // 11100
        build_one::<G, true, false, true, true, true>,     // 11101
        build_one::<G, false, true, true, true, true>,     // 11110
        build_one::<G, true, true, true, true, true>,      // 11111
    ]
}

fn build_one<G: Grid, const A: bool, const B: bool, const C: bool, const D: bool, const E: bool>(
    spec: &MaterialSpec<G>,
) -> Result<Box<dyn Material<G>>, LawError> {
    let law = GmaLaw::<EffectSet<A, B, C, D, E>>::new(spec.params)?
        .with_max_iterations(spec.max_iterations);
    Ok(Box::new(LawMaterial::new(law, spec.grid.clone()).with_parallelism(spec.parallelism)))
}

/// The committed and trial states of every direction of one material point: a step writes
/// the trial states from the committed ones, [`DirectionStates::commit`] makes them the new
/// committed states, [`DirectionStates::revert`] discards them. Both are O(1) (a swap, a
/// flag). A failed step never changes the committed states.
#[derive(Debug, Clone, PartialEq)]
pub struct DirectionStates {
    committed: Vec<PairState>,
    trial: Vec<PairState>,
    /// Whether `trial` holds the result of a successful step not yet committed or reverted.
    pending: bool,
}

impl DirectionStates {
    /// The virgin state of every computed direction of `material`.
    pub fn virgin<G: Grid>(material: &dyn Material<G>) -> Self {
        Self::from_committed(vec![PairState::VIRGIN; material.grid().len()])
    }

    /// Resumes from converged states.
    pub fn from_committed(committed: Vec<PairState>) -> Self {
        Self { trial: committed.clone(), committed, pending: false }
    }

    /// The committed states.
    pub fn committed(&self) -> &[PairState] {
        &self.committed
    }

    /// The trial states of the last successful step, or the committed states when there is
    /// none pending (after a commit, a revert or a failed step).
    pub fn trial(&self) -> &[PairState] {
        if self.pending { &self.trial } else { &self.committed }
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
    /// If the states do not belong to `material`'s grid.
    #[track_caller]
    pub fn step<G: Grid>(
        &mut self,
        material: &dyn Material<G>,
        g: &TensorOf<G>,
    ) -> Result<Homogenized<TensorOf<G>>, MaterialError> {
        self.pending = false;
        let h = material.step(g, &self.committed, &mut self.trial)?;
        self.pending = true;
        Ok(h)
    }

    /// The consistent tangent at `g` of the pending step (committed → trial).
    ///
    /// # Panics
    /// If the states do not belong to `material`'s grid.
    #[track_caller]
    pub fn tangent<G: Grid>(&self, material: &dyn Material<G>, g: &TensorOf<G>) -> TangentOf<G> {
        material.tangent(g, &self.committed, self.trial())
    }

    /// The dissipation of the pending step (committed → trial) at `g` and the hardening
    /// energy of its trial states ([`Material::dissipation`]); zeros when none is pending.
    ///
    /// # Panics
    /// If the states do not belong to `material`'s grid.
    #[track_caller]
    pub fn dissipation<G: Grid>(&self, material: &dyn Material<G>, g: &TensorOf<G>) -> (f64, f64) {
        if self.pending {
            material.dissipation(g, &self.committed, &self.trial)
        } else {
            (0.0, material.dissipation(g, &self.committed, &self.committed).1)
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
