//! Directional homogenisation of gma (paper Eqns. 24–30 and 47; `docs/model.md` §4, and in
//! three dimensions §10).
//!
//! An [`OrientationGrid`] is the periodic trapezoid rule over grain-pair directions of the
//! plane, reduced by the exact symmetries the loading allows ([`Reduction`]); a
//! [`SolidGrid`] is a quadrature of the sphere with the grain-pair density. A
//! [`Homogenizer`] runs one step of every direction of a grid through any
//! [`gma_law::PairLaw`] and sums the stress `S` and the elastic energy density, sequentially or
//! on rayon's pool. The directions are summed in fixed chunks whose partial sums are added in
//! order, so both modes give the same bits. The loop, the tangent's sum and the
//! [`Material`] are written once over the dimension ([`Grid`], [`Direction`], [`Tensor`]);
//! the plane and the sphere implement those traits with their own formulas.
//!
//! Architecture invariant: the orientation loop names no item of `gma-law` but the `PairLaw`
//! trait and its `PairResponse` (and, for laws with tangential plasticity,
//! `TangentialTangent`); the factory (`material.rs`) names the laws it builds and `states.rs`
//! the two state types it erases. It knows nothing of loading programs or files.
#![deny(missing_docs)]

mod grid;
mod homogenize;
mod material;
mod plane;
mod slip;
mod solid;
mod space;
mod sphere;
mod states;
mod tangent;

pub use grid::{Node, OrientationGrid, Reduction};
pub use homogenize::{
    DEFAULT_PARALLEL_THRESHOLD, DirectionField, Homogenized, Homogenizer, Parallelism,
};
pub use material::{
    DirectionStates, HomogenizerSource, LawMaterial, Material, MaterialError, MaterialSpec, build,
};
pub use plane::PlaneNodeTangent;
pub use solid::{DEFAULT_PAIR_DENSITY, PAPER_THICKNESS, SolidGrid, SolidNodeTangent};
pub use space::{Direction, Grid, TangentOf, Tensor, TensorOf};
pub use sphere::{
    MAX_PRODUCT_NODES, MAX_PRODUCT_POLAR, NodeAt, SPHERE_TOLERANCE, SphereGrid, SphereGridError,
    SphereNode, SphereReduction, SphereRule, gauss_legendre,
};
pub use states::{DirectionState, StateKind, States, StatesMut, StatesRef};
pub use tangent::{Tangent3, Tangent6};

use gma_kinematics::{Sym2, Sym3};

/// Errors in building an orientation grid.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// A grain-pair density that is not a positive number.
    #[error("pair_density = {value}: expected a finite grain-pair density > 0 in 1/m")]
    InvalidDensity {
        /// The offending density.
        value: f64,
    },
    /// Fewer than two nodes.
    #[error("n_theta = {n_theta}: expected at least 2 directions")]
    TooFewNodes {
        /// The requested count.
        n_theta: usize,
    },
    /// The count does not allow the reduction.
    #[error(
        "n_theta = {n_theta} is not divisible by {divisor}, as the {reduction:?} reduction needs"
    )]
    NotDivisible {
        /// The requested count.
        n_theta: usize,
        /// What it must be divisible by.
        divisor: usize,
        /// The requested reduction.
        reduction: Reduction,
    },
}

/// Errors of a homogenised step.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepError<E> {
    /// A direction's update failed.
    #[error("direction {index} (θ = {theta_deg:.4}°): {source}")]
    Direction {
        /// The index of the computed node.
        index: usize,
        /// Its angle in degrees.
        theta_deg: f64,
        /// The law's error (boxed: it carries the direction's state, and a step's result
        /// stays small on the path that does not fail).
        source: Box<E>,
    },
    /// A direction's update failed, on the sphere.
    #[error("direction {index} (n = ({:.6}, {:.6}, {:.6})): {source}", n[0], n[1], n[2])]
    SphereDirection {
        /// The index of the computed node.
        index: usize,
        /// Its unit vector.
        n: [f64; 3],
        /// The law's error (boxed, as for [`StepError::Direction`]).
        source: Box<E>,
    },
    /// A shear strain on a sphere grid reduced by the octant symmetry, which it breaks.
    #[error(
        "{component} = {value:e} on an octant-reduced grid: that reduction needs a diagonal strain"
    )]
    OctantBroken {
        /// The shear component (`G12`, `G13` or `G23`).
        component: &'static str,
        /// Its value.
        value: f64,
    },
    /// A NaN or infinite strain in space.
    #[error("strain {strain:?} is not finite")]
    NonFiniteStrain3 {
        /// The strain.
        strain: Sym3,
    },
    /// A shear strain on a grid reduced by the `θ ↔ π − θ` symmetry, which it breaks.
    #[error("G12 = {g12:e} on a quadrant-reduced grid: that reduction needs G12 = 0")]
    SymmetryBroken {
        /// The shear strain.
        g12: f64,
    },
    /// A NaN or infinite strain.
    #[error("strain {strain:?} is not finite")]
    NonFiniteStrain {
        /// The strain.
        strain: Sym2,
    },
}
