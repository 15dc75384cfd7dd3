//! The orientation grid: the periodic trapezoid rule over θ ∈ [0, 2π) and its exact symmetry
//! reductions (`docs/model.md` §4).

use gma_kinematics::UnitDirection;
use serde::{Deserialize, Serialize};

use crate::GridError;

/// Which exact symmetry of the directional sum a grid uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Reduction {
    /// All `N_θ` nodes, weight `2π/N_θ` each.
    Full,
    /// `c` and `−c` are the same pair: `N_θ/2` nodes on `[0, π)`, weight `4π/N_θ`. Exact for
    /// every loading; needs an even `N_θ`.
    Antipodal,
    /// Also `θ ↔ π − θ`: `N_θ/4 + 1` nodes on `[0, π/2]`, interior weight `8π/N_θ`, end weights
    /// halved. Exact while `G12 = 0` along the whole path and the initial state is isotropic;
    /// needs `N_θ` divisible by 4.
    Quadrant,
}

/// One quadrature node: a direction and its weight (in the plane `dl = dθ`, no `1/2π`; on
/// the sphere `dΩ` times the grain-pair density, `docs/model.md` §10.2).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Node<D = UnitDirection> {
    /// The direction.
    pub direction: D,
    /// The quadrature weight, including the multiplicity of the reduction.
    pub weight: f64,
}

/// The nodes of a periodic trapezoid rule with `N_θ` distinct nodes `θ_j = 2πj/N_θ`, possibly
/// reduced by symmetry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OrientationGrid {
    n_theta: usize,
    reduction: Reduction,
    nodes: Vec<Node>,
}

impl OrientationGrid {
    /// The grid of `n_theta` full-circle nodes with the given reduction.
    ///
    /// # Errors
    /// [`GridError`] when `n_theta` is too small or not divisible as the reduction needs.
    pub fn new(n_theta: usize, reduction: Reduction) -> Result<Self, GridError> {
        if n_theta < 2 {
            return Err(GridError::TooFewNodes { n_theta });
        }
        let divisor = match reduction {
            Reduction::Full => 1,
            Reduction::Antipodal => 2,
            Reduction::Quadrant => 4,
        };
        if n_theta % divisor != 0 {
            return Err(GridError::NotDivisible { n_theta, divisor, reduction });
        }
        let w = std::f64::consts::TAU / n_theta as f64;
        let theta = |j: usize| std::f64::consts::TAU * j as f64 / n_theta as f64;
        let nodes = match reduction {
            Reduction::Full => (0..n_theta)
                .map(|j| Node { direction: UnitDirection::new(theta(j)), weight: w })
                .collect(),
            Reduction::Antipodal => (0..n_theta / 2)
                .map(|j| Node { direction: UnitDirection::new(theta(j)), weight: 2.0 * w })
                .collect(),
            Reduction::Quadrant => {
                let q = n_theta / 4;
                (0..=q)
                    .map(|j| {
                        // θ = 0 stands for {0, π}, θ = π/2 for {π/2, 3π/2}, the others for four.
                        let weight = if j == 0 || j == q { 2.0 * w } else { 4.0 * w };
                        Node { direction: UnitDirection::new(theta(j)), weight }
                    })
                    .collect()
            }
        };
        Ok(Self { n_theta, reduction, nodes })
    }

    /// The best reduction for `n_theta` nodes: [`Reduction::Quadrant`] when `G12` stays zero
    /// (`plane_symmetric`) and `n_theta` allows it, else [`Reduction::Antipodal`] when
    /// `n_theta` is even, else [`Reduction::Full`].
    pub fn best_reduction(n_theta: usize, plane_symmetric: bool) -> Reduction {
        if plane_symmetric && n_theta % 4 == 0 {
            Reduction::Quadrant
        } else if n_theta % 2 == 0 {
            Reduction::Antipodal
        } else {
            Reduction::Full
        }
    }

    /// The number of full-circle nodes `N_θ`.
    pub fn n_theta(&self) -> usize {
        self.n_theta
    }

    /// The reduction in use.
    pub fn reduction(&self) -> Reduction {
        self.reduction
    }

    /// The nodes actually computed.
    pub fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    /// The number of nodes actually computed.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the grid has no node (never true for a constructed grid).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The angle of full-circle node `j` (radians) and the index of the computed node that
    /// represents it.
    ///
    /// # Panics
    /// If `j ≥ N_θ`.
    #[track_caller]
    pub fn representative(&self, j: usize) -> (f64, usize) {
        assert!(j < self.n_theta, "node {j} of a grid of {} nodes", self.n_theta);
        let theta = std::f64::consts::TAU * j as f64 / self.n_theta as f64;
        let index = match self.reduction {
            Reduction::Full => j,
            Reduction::Antipodal => j % (self.n_theta / 2),
            Reduction::Quadrant => {
                let half = j % (self.n_theta / 2);
                let q = self.n_theta / 4;
                if half <= q { half } else { self.n_theta / 2 - half }
            }
        };
        (theta, index)
    }

    /// A per-node quantity over the full circle: `(θ, value)` for each of the `N_θ` nodes,
    /// with reduced nodes copied to the directions they stand for.
    ///
    /// # Panics
    /// If `values` does not have one entry per computed node.
    #[track_caller]
    pub fn expand<T: Copy>(&self, values: &[T]) -> Vec<(f64, T)> {
        assert_eq!(values.len(), self.len(), "one value per computed node");
        (0..self.n_theta)
            .map(|j| {
                let (theta, i) = self.representative(j);
                (theta, values[i])
            })
            .collect()
    }
}
