//! What the orientation loop needs of the dimension: a symmetric tensor type ([`Tensor`]), a
//! direction type with its projections, stress contribution and tangent parts
//! ([`Direction`]), and a grid of weighted directions with its exact symmetry ([`Grid`]).
//!
//! The loop itself ([`crate::Homogenizer`]), the consistent tangent's sum, the type-erased
//! [`crate::Material`] and the committed/trial state buffers are written once over these
//! traits; the plane (`docs/model.md` §4) and the sphere (§10) implement them
//! (`plane.rs`, `solid.rs`).

use std::fmt::Debug;

use gma_kinematics::{Sym2, Sym3};
use gma_law::{LawError, PairResponse, PairTangent};

use crate::{Homogenized, Material, MaterialSpec, Node, StepError};

/// A symmetric tensor of the dimension: the strain `G` and the stress `S`.
pub trait Tensor: Copy + Default + Debug + PartialEq + Send + Sync + 'static {
    /// `dS/dG`, rows the stress components and columns the tensor strain components, in the
    /// order of [`Tensor::components`].
    type Tangent: Copy + Debug + PartialEq + Send + Sync + 'static;
    /// The independent components, in the order of the crate (`(11, 22, 12)` in the plane,
    /// `(11, 22, 33, 12, 13, 23)` in space).
    type Components: Copy + Debug + PartialEq + AsRef<[f64]> + AsMut<[f64]> + 'static;
    /// The zero tangent.
    const ZERO_TANGENT: Self::Tangent;
    /// The independent components.
    fn components(&self) -> Self::Components;
    /// The tensor of its independent components.
    fn from_components(c: Self::Components) -> Self;
    /// Component-wise sum.
    fn plus(&self, other: &Self) -> Self;
    /// Whether every component is finite.
    fn finite(&self) -> bool;
    /// The error of a non-finite strain.
    fn non_finite<E>(&self) -> StepError<E>;
    /// The index pairs `(a, b)` of the independent components, in their order.
    const PAIRS: &'static [(usize, usize)];
    /// `G v` for a vector `v` of space (in the plane the third component is ignored and zero).
    fn apply3(&self, v: &[f64; 3]) -> [f64; 3];
    /// Adds `v` to the tangent's entry (stress component `i`, strain component `k`).
    fn tangent_add(t: &mut Self::Tangent, i: usize, k: usize, v: f64);
}

impl Tensor for Sym2 {
    type Tangent = [[f64; 3]; 3];
    type Components = [f64; 3];
    const ZERO_TANGENT: Self::Tangent = [[0.0; 3]; 3];

    fn components(&self) -> [f64; 3] {
        [self.xx, self.yy, self.xy]
    }

    fn from_components(c: [f64; 3]) -> Self {
        Sym2::new(c[0], c[1], c[2])
    }

    #[inline(always)]
    fn plus(&self, other: &Self) -> Self {
        self.add(other)
    }

    fn finite(&self) -> bool {
        self.is_finite()
    }

    fn non_finite<E>(&self) -> StepError<E> {
        StepError::NonFiniteStrain { strain: *self }
    }

    const PAIRS: &'static [(usize, usize)] = &[(0, 0), (1, 1), (0, 1)];

    #[inline(always)]
    fn apply3(&self, v: &[f64; 3]) -> [f64; 3] {
        [self.xx * v[0] + self.xy * v[1], self.xy * v[0] + self.yy * v[1], 0.0]
    }

    #[inline(always)]
    fn tangent_add(t: &mut [[f64; 3]; 3], i: usize, k: usize, v: f64) {
        t[i][k] += v;
    }
}

impl Tensor for Sym3 {
    type Tangent = [[f64; 6]; 6];
    type Components = [f64; 6];
    const ZERO_TANGENT: Self::Tangent = [[0.0; 6]; 6];

    fn components(&self) -> [f64; 6] {
        Sym3::components(self)
    }

    fn from_components(c: [f64; 6]) -> Self {
        Sym3::new(c)
    }

    #[inline(always)]
    fn plus(&self, other: &Self) -> Self {
        self.add(other)
    }

    fn finite(&self) -> bool {
        self.is_finite()
    }

    fn non_finite<E>(&self) -> StepError<E> {
        StepError::NonFiniteStrain3 { strain: *self }
    }

    const PAIRS: &'static [(usize, usize)] = &crate::solid::PAIRS;

    #[inline(always)]
    fn apply3(&self, v: &[f64; 3]) -> [f64; 3] {
        [
            self.xx * v[0] + self.xy * v[1] + self.xz * v[2],
            self.xy * v[0] + self.yy * v[1] + self.yz * v[2],
            self.xz * v[0] + self.yz * v[1] + self.zz * v[2],
        ]
    }

    #[inline(always)]
    fn tangent_add(t: &mut [[f64; 6]; 6], i: usize, k: usize, v: f64) {
        t[i][k] += v;
    }
}

/// A grain-pair direction of the dimension, with everything the orientation loop computes
/// from it: the pair displacements, the stress contribution and the consistent tangent's
/// parts. Each implementation writes the formulas of its section of `docs/model.md`.
pub trait Direction: Copy + Debug + PartialEq + Send + Sync + 'static {
    /// The strain and stress tensor.
    type Tensor: Tensor;
    /// The node-only parts of the consistent tangent, computed once per grid.
    type NodeTangent: Copy + Debug + Send + Sync + 'static;

    /// `(u_η, u_τ²)` of a pair at distance `l` under the strain `g` (Eqns. 13, 15).
    fn pair_displacements(&self, g: &Self::Tensor, l: f64) -> (f64, f64);

    /// The stress and energy contribution of one node with the law's response `r`.
    fn contribution(
        node: &Node<Self>,
        g: &Self::Tensor,
        l: f64,
        r: &PairResponse,
    ) -> Homogenized<Self::Tensor>;

    /// The node's parts of the consistent tangent.
    fn node_tangent(node: &Node<Self>) -> Self::NodeTangent;

    /// Adds one node's `dS/dG` to `t`, from its parts `nt` and the law's derivatives `d`.
    fn add_tangent(
        t: &mut <Self::Tensor as Tensor>::Tangent,
        node: &Node<Self>,
        nt: &Self::NodeTangent,
        g: &Self::Tensor,
        l: f64,
        d: &PairTangent,
    );

    /// The error of a failed update of computed node `index` in this direction.
    fn failure<E>(&self, index: usize, source: Box<E>) -> StepError<E>;

    /// The direction as a vector of space (`(cos θ, sin θ, 0)` in the plane), for output.
    fn vector(&self) -> [f64; 3];

    /// The fixed orthonormal basis `(t₁, t₂)` of the direction's tangent plane in which a law
    /// with tangential plasticity keeps its slip (`docs/model.md` §11.1): odd in the
    /// direction, `t_a(−n) = −t_a(n)`. In the plane `t₁ = c⊥ = (−sin θ, cos θ, 0)`, `t₂ = 0`.
    fn tangent_basis(&self) -> [[f64; 3]; 2];

    /// The tangential displacement's components in [`Direction::tangent_basis`],
    /// `u_τ,a = 2L t_aᵀ G n` (`docs/model.md` §11.1), of a pair at distance `l`.
    #[inline(always)]
    fn tangential_components(&self, g: &Self::Tensor, l: f64) -> [f64; 2] {
        let gn = g.apply3(&self.vector());
        let t = self.tangent_basis();
        let dot = |a: &[f64; 3]| a[0] * gn[0] + a[1] * gn[1] + a[2] * gn[2];
        [2.0 * l * dot(&t[0]), 2.0 * l * dot(&t[1])]
    }
}

/// A quadrature over the directions of one dimension, with the exact symmetry reduction it
/// uses.
pub trait Grid: Debug + Clone + PartialEq + Send + Sync + 'static {
    /// The direction type of its nodes.
    type Direction: Direction;

    /// The nodes actually computed, weights including the multiplicity of the reduction.
    fn nodes(&self) -> &[Node<Self::Direction>];

    /// Refuses a strain that breaks the grid's reduction.
    ///
    /// # Errors
    /// The [`StepError`] naming the component that breaks it.
    fn check_symmetry<E>(&self, g: &TensorOf<Self>) -> Result<(), StepError<E>>;

    /// Completes the reduction on a summed stress: the components that cancel exactly under it
    /// are set to zero.
    fn symmetrize(&self, h: Homogenized<TensorOf<Self>>) -> Homogenized<TensorOf<Self>>;

    /// Sets the tangent's entries that the reduced sum does not represent to zero.
    fn symmetrize_tangent(&self, t: &mut TangentOf<Self>);

    /// The number of nodes actually computed.
    fn len(&self) -> usize {
        self.nodes().len()
    }

    /// Whether the grid has no node (never true for a constructed grid).
    fn is_empty(&self) -> bool {
        self.nodes().is_empty()
    }

    /// The material of `spec` on this grid: [`crate::build`], whose 64 kernels each grid
    /// instantiates in a non-generic function of this crate, so that they are compiled once
    /// here rather than in every crate that builds a material.
    ///
    /// # Errors
    /// [`LawError::InvalidParameter`] for invalid parameters.
    fn build_material(spec: &MaterialSpec<Self>) -> Result<Box<dyn Material<Self>>, LawError>;
}

/// The tensor type of a grid's dimension.
pub type TensorOf<G> = <<G as Grid>::Direction as Direction>::Tensor;

/// The tangent type of a grid's dimension.
pub type TangentOf<G> = <TensorOf<G> as Tensor>::Tangent;
