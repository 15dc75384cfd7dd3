//! One homogenised step over all directions: stress (Eqn. 47, frozen coefficients; its 3D
//! form of `docs/model.md` §10.2) and elastic energy density, sequential or rayon-parallel
//! with identical bits, written once over the dimension ([`Grid`]).

use gma_kinematics::Sym2;
use gma_law::{PairLaw, PairResponse};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::slip;
use crate::space::{Direction, Grid, Tensor, TensorOf};
use crate::{Node, OrientationGrid, StepError};

/// How the orientation loop runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Parallelism {
    /// One thread.
    Sequential,
    /// rayon's pool, for grids of at least the homogenizer's parallel threshold.
    Rayon,
}

/// Below this many computed nodes the rayon path runs sequentially. Measured by this crate's
/// `step` bench (a loading step of the full law, 2 cores, an otherwise idle machine, medians;
/// rayon forced on every grid): with the chunks of [`CHUNK`] directions, rayon loses below
/// about a thousand nodes (91 nodes: 11.6 against 11.5 µs; 257 nodes: 62 against 32 µs, where
/// waking the second thread costs more than its share), breaks even at 1025 nodes (119 against
/// 124 µs) and gains 1.48× at 4097 nodes (336 against 496 µs). The threshold therefore sits
/// where a grid has enough chunks, and a step lasts long enough, to keep both cores busy.
pub const DEFAULT_PARALLEL_THRESHOLD: usize = 1024;

/// The directions are summed in fixed chunks of this size, whatever the parallelism, and the
/// chunk sums are added in chunk order: this is what makes the parallel sum bit-identical to
/// the sequential one.
const CHUNK: usize = 128;

/// The homogenised response of one state.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Homogenized<T = Sym2> {
    /// Second Piola–Kirchhoff stress `S` (plane: N/m; space: Pa; compression negative).
    pub stress: T,
    /// Elastic energy density `Σ w U` (plane: J/m²; space: J/m³).
    pub energy: f64,
}

impl<T: Tensor> Homogenized<T> {
    #[inline(always)]
    fn add(&self, other: &Self) -> Self {
        Self { stress: self.stress.plus(&other.stress), energy: self.energy + other.energy }
    }
}

/// One direction's pair displacements, state and response, for per-direction output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectionField<S, D = gma_kinematics::UnitDirection> {
    /// The node.
    pub node: Node<D>,
    /// `u_η` (m).
    pub u_eta: f64,
    /// `u_τ` (m).
    pub u_tau: f64,
    /// The converged state.
    pub state: S,
    /// The law's response.
    pub response: PairResponse,
}

/// The directional homogenizer: a law, a grid (of the plane by default, or of the sphere)
/// and a parallelism.
#[derive(Debug)]
pub struct Homogenizer<'a, L, G = OrientationGrid> {
    law: &'a L,
    grid: &'a G,
    parallelism: Parallelism,
    parallel_threshold: usize,
}

// By hand, not derived: a homogenizer only borrows its law, so it is `Copy` whatever the law.
impl<L, G> Clone for Homogenizer<'_, L, G> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<L, G> Copy for Homogenizer<'_, L, G> {}

impl<'a, L: PairLaw, G: Grid> Homogenizer<'a, L, G> {
    /// A homogenizer that runs in parallel on grids of at least
    /// [`DEFAULT_PARALLEL_THRESHOLD`] nodes.
    pub fn new(law: &'a L, grid: &'a G) -> Self {
        Self {
            law,
            grid,
            parallelism: Parallelism::Rayon,
            parallel_threshold: DEFAULT_PARALLEL_THRESHOLD,
        }
    }

    /// The same homogenizer with another parallelism.
    pub fn with_parallelism(mut self, parallelism: Parallelism) -> Self {
        self.parallelism = parallelism;
        self
    }

    /// The same homogenizer with another parallel threshold (in computed nodes).
    pub fn with_parallel_threshold(mut self, nodes: usize) -> Self {
        self.parallel_threshold = nodes;
        self
    }

    /// The grid.
    pub fn grid(&self) -> &'a G {
        self.grid
    }

    /// The law.
    pub fn law(&self) -> &'a L {
        self.law
    }

    /// Whether a step on this grid runs on rayon's pool.
    pub fn runs_parallel(&self) -> bool {
        self.parallelism == Parallelism::Rayon && self.grid.len() >= self.parallel_threshold
    }

    /// The virgin state of every computed direction.
    pub fn virgin_states(&self) -> Vec<L::State> {
        vec![L::State::default(); self.grid.len()]
    }

    fn check_strain(&self, g: &TensorOf<G>) -> Result<(), StepError<L::Error>> {
        if !g.finite() {
            return Err(g.non_finite());
        }
        self.grid.check_symmetry(g)
    }

    /// One step of every direction from the converged `old` states to the strain `g`,
    /// writing the new states into `new` and returning the homogenised stress and energy.
    ///
    /// # Errors
    /// The direction's [`StepError`] for the first direction (in grid order) whose update
    /// failed, and the grid's symmetry error for a strain that breaks its reduction (a shear
    /// strain on a quadrant- or octant-reduced grid).
    ///
    /// # Panics
    /// If `old` or `new` does not have one entry per computed node.
    #[track_caller]
    pub fn step(
        &self,
        g: &TensorOf<G>,
        old: &[L::State],
        new: &mut [L::State],
    ) -> Result<Homogenized<TensorOf<G>>, StepError<L::Error>> {
        let nodes = self.grid.nodes();
        assert!(old.len() == nodes.len() && new.len() == nodes.len(), "one state per node");
        self.check_strain(g)?;
        let l = self.law.pair_length();
        let chunk_sum = |first: usize,
                         nodes: &[Node<G::Direction>],
                         old: &[L::State],
                         new: &mut [L::State]|
         -> Result<Homogenized<TensorOf<G>>, StepError<L::Error>> {
            let mut sum = Homogenized::default();
            let fail = |i: usize, node: &Node<G::Direction>, source: Box<L::Error>| {
                node.direction.failure(first + i, source)
            };
            if L::SLIDING {
                // A law with tangential plasticity: one by one, with the tangential
                // components in each direction's basis (docs/model.md §11).
                for (i, node) in nodes.iter().enumerate() {
                    let (u_eta, u_tau_sq) = node.direction.pair_displacements(g, l);
                    let u_tau = node.direction.tangential_components(g, l);
                    let (state, r) = self
                        .law
                        .update_tangential(&old[i], u_eta, u_tau_sq, u_tau)
                        .map_err(|e| fail(i, node, Box::new(e)))?;
                    let t = self.law.tangential_force(&state, &r, u_tau);
                    new[i] = state;
                    sum = sum.add(&slip::contribution(node, l, &r, t));
                }
                return Ok(sum);
            }
            // The directions in pairs, which the law may interleave (the same bits as one by
            // one); the contributions are added in grid order either way.
            let pairs = nodes.len() / 2;
            for k in 0..pairs {
                let i = 2 * k;
                let (d0, d1) = (&nodes[i], &nodes[i + 1]);
                let (u0, t0) = d0.direction.pair_displacements(g, l);
                let (u1, t1) = d1.direction.pair_displacements(g, l);
                let [n0, n1] = &mut new[i..i + 2] else { unreachable!("two nodes") };
                let [p0, p1] = self
                    .law
                    .update_pair([&old[i], &old[i + 1]], [u0, u1], [t0, t1], [n0, n1])
                    .map_err(|(lane, e)| fail(i + lane, &nodes[i + lane], e))?;
                sum = sum.add(&Direction::contribution(d0, g, l, &p0));
                sum = sum.add(&Direction::contribution(d1, g, l, &p1));
            }
            if nodes.len() % 2 == 1 {
                let i = nodes.len() - 1;
                let (u_eta, u_tau_sq) = nodes[i].direction.pair_displacements(g, l);
                let (state, r) = self
                    .law
                    .update(&old[i], u_eta, u_tau_sq)
                    .map_err(|e| fail(i, &nodes[i], Box::new(e)))?;
                new[i] = state;
                sum = sum.add(&Direction::contribution(&nodes[i], g, l, &r));
            }
            Ok(sum)
        };
        let mut total = Homogenized::default();
        if self.runs_parallel() {
            let partials: Vec<_> = nodes
                .par_chunks(CHUNK)
                .zip(old.par_chunks(CHUNK))
                .zip(new.par_chunks_mut(CHUNK))
                .enumerate()
                .map(|(c, ((nodes, old), new))| chunk_sum(c * CHUNK, nodes, old, new))
                .collect();
            for partial in partials {
                total = total.add(&partial?);
            }
        } else {
            for (c, ((nodes, old), new)) in
                nodes.chunks(CHUNK).zip(old.chunks(CHUNK)).zip(new.chunks_mut(CHUNK)).enumerate()
            {
                total = total.add(&chunk_sum(c * CHUNK, nodes, old, new)?);
            }
        }
        Ok(self.grid.symmetrize(total))
    }

    /// The homogenised stress and energy of converged `states` at strain `g`, without any
    /// update (sequential; for output, not for the stepping loop).
    ///
    /// # Panics
    /// If `states` does not have one entry per computed node.
    #[track_caller]
    pub fn evaluate(&self, g: &TensorOf<G>, states: &[L::State]) -> Homogenized<TensorOf<G>> {
        if L::SLIDING {
            assert_eq!(states.len(), self.grid.len(), "one state per node");
            let l = self.law.pair_length();
            let mut sum = Homogenized::default();
            for (node, state) in self.grid.nodes().iter().zip(states) {
                let (u_eta, u_tau_sq) = node.direction.pair_displacements(g, l);
                let u_tau = node.direction.tangential_components(g, l);
                let r = self.law.response_tangential(state, u_eta, u_tau_sq, u_tau);
                let t = self.law.tangential_force(state, &r, u_tau);
                sum = sum.add(&slip::contribution(node, l, &r, t));
            }
            return self.grid.symmetrize(sum);
        }
        let sum = self
            .fields(g, states)
            .iter()
            .map(|f| Direction::contribution(&f.node, g, self.law.pair_length(), &f.response))
            .fold(Homogenized::default(), |a, b| a.add(&b));
        self.grid.symmetrize(sum)
    }

    /// The energy the step `old → new` at strain `g` dissipated, `Σ w ΔE_d` (≥ 0, docs/model.md
    /// §3 "Dissipation per step"), and the hardening energy `Σ w (1 − D_η)² Q` stored in the
    /// internal variables of `new`, both in the units of the energy density (sequential, in
    /// grid order; for the history, not for the stepping loop).
    ///
    /// # Panics
    /// If `old` or `new` does not have one entry per computed node.
    #[track_caller]
    pub fn dissipation(&self, g: &TensorOf<G>, old: &[L::State], new: &[L::State]) -> (f64, f64) {
        let nodes = self.grid.nodes();
        assert!(old.len() == nodes.len() && new.len() == nodes.len(), "one state per node");
        let l = self.law.pair_length();
        let (mut dissipated, mut hardening) = (0.0, 0.0);
        for ((node, o), n) in nodes.iter().zip(old).zip(new) {
            let (u_eta, u_tau_sq) = node.direction.pair_displacements(g, l);
            dissipated += node.weight
                * if L::SLIDING {
                    let u_tau = node.direction.tangential_components(g, l);
                    self.law.dissipation_tangential(o, n, u_eta, u_tau_sq, u_tau)
                } else {
                    self.law.dissipation(o, n, u_eta, u_tau_sq)
                };
            hardening += node.weight * self.law.hardening_energy(n);
        }
        (dissipated, hardening)
    }

    /// Per-direction displacements, states and responses of converged `states` at `g`.
    ///
    /// # Panics
    /// If `states` does not have one entry per computed node.
    #[track_caller]
    pub fn fields(
        &self,
        g: &TensorOf<G>,
        states: &[L::State],
    ) -> Vec<DirectionField<L::State, G::Direction>> {
        assert_eq!(states.len(), self.grid.len(), "one state per node");
        let l = self.law.pair_length();
        self.grid
            .nodes()
            .iter()
            .zip(states)
            .map(|(node, state)| {
                let (u_eta, u_tau_sq) = node.direction.pair_displacements(g, l);
                DirectionField {
                    node: *node,
                    u_eta,
                    u_tau: u_tau_sq.sqrt(),
                    state: *state,
                    response: if L::SLIDING {
                        let u_tau = node.direction.tangential_components(g, l);
                        self.law.response_tangential(state, u_eta, u_tau_sq, u_tau)
                    } else {
                        self.law.response(state, u_eta, u_tau_sq)
                    },
                }
            })
            .collect()
    }
}
