//! The plane (`docs/model.md` §4): the paper's directions `c(θ) = (cos θ, sin θ)` as a
//! [`Direction`] (the stress of Eqn. 47 and its consistent tangent, term by term as they were
//! first written, so their bits are the paper-era ones) and the periodic trapezoid
//! [`OrientationGrid`] as a [`Grid`].

use gma_kinematics::{Sym2, UnitDirection};
use gma_law::{PairResponse, PairTangent};

use crate::space::{Direction, Grid};
use crate::{Homogenized, Node, OrientationGrid, Reduction, StepError, Tangent3};

/// The stress contribution of one direction with weight `w`:
/// `w [L N c⊗c + 2L²(1 − D_τ)k_τ((Gc)⊗c + c⊗(Gc) − 2(cᵀGc) c⊗c)]`.
#[inline(always)]
fn contribution(node: &Node, g: &Sym2, l: f64, r: &PairResponse) -> Homogenized {
    let (c1, c2) = (node.direction.c1, node.direction.c2);
    let gc = node.direction.apply(g);
    let q = c1 * gc[0] + c2 * gc[1];
    let ln = l * r.normal_force;
    let tk = 2.0 * l * l * r.tangential_stiffness;
    let w = node.weight;
    Homogenized {
        stress: Sym2 {
            xx: w * (ln * c1 * c1 + tk * (2.0 * gc[0] * c1 - 2.0 * q * c1 * c1)),
            yy: w * (ln * c2 * c2 + tk * (2.0 * gc[1] * c2 - 2.0 * q * c2 * c2)),
            xy: w * (ln * c1 * c2 + tk * (gc[0] * c2 + gc[1] * c1 - 2.0 * q * c1 * c2)),
        },
        energy: w * r.energy,
    }
}

impl Direction for UnitDirection {
    type Tensor = Sym2;
    type NodeTangent = PlaneNodeTangent;

    #[inline(always)]
    fn pair_displacements(&self, g: &Sym2, l: f64) -> (f64, f64) {
        UnitDirection::pair_displacements(self, g, l)
    }

    #[inline(always)]
    fn contribution(node: &Node, g: &Sym2, l: f64, r: &PairResponse) -> Homogenized {
        contribution(node, g, l, r)
    }

    #[inline(always)]
    fn node_tangent(node: &Node) -> PlaneNodeTangent {
        PlaneNodeTangent::of(node)
    }

    #[inline(always)]
    fn add_tangent(
        t: &mut Tangent3,
        node: &Node,
        nt: &PlaneNodeTangent,
        g: &Sym2,
        l: f64,
        d: &PairTangent,
    ) {
        add_direction(t, node, nt, g, l, d, d.tangential_stiffness);
    }

    fn failure<E>(&self, index: usize, source: Box<E>) -> StepError<E> {
        StepError::Direction { index, theta_deg: self.theta.to_degrees(), source }
    }

    fn vector(&self) -> [f64; 3] {
        [self.c1, self.c2, 0.0]
    }

    #[inline(always)]
    fn tangent_basis(&self) -> [[f64; 3]; 2] {
        [[-self.c2, self.c1, 0.0], [0.0; 3]]
    }
}

impl Grid for OrientationGrid {
    type Direction = UnitDirection;

    fn build_material(
        spec: &crate::MaterialSpec<Self>,
    ) -> Result<Box<dyn crate::Material<Self>>, gma_law::LawError> {
        crate::material::build_kernel(spec)
    }

    fn nodes(&self) -> &[Node] {
        OrientationGrid::nodes(self)
    }

    fn check_symmetry<E>(&self, g: &Sym2) -> Result<(), StepError<E>> {
        if self.reduction() == Reduction::Quadrant && g.xy != 0.0 {
            return Err(StepError::SymmetryBroken { g12: g.xy });
        }
        Ok(())
    }

    /// Completes the quadrant reduction: a node on `[0, π/2]` stands for `θ` and `π − θ` too,
    /// whose shear contributions cancel exactly (`c1 c2` and `(Gc)₁c2 + (Gc)₂c1` change sign
    /// while `G12 = 0`); the nodes' weights account for the normal components only.
    fn symmetrize(&self, mut h: Homogenized) -> Homogenized {
        if self.reduction() == Reduction::Quadrant {
            h.stress.xy = 0.0;
        }
        h
    }

    /// On a quadrant-reduced grid the entries coupling to the shear (`S12` or `G12`) are not
    /// represented by the reduced sum and are set to zero; such grids are used only while
    /// `G12 = 0`, where those entries are not needed.
    fn symmetrize_tangent(&self, t: &mut Tangent3) {
        if self.reduction() == Reduction::Quadrant {
            for (i, row) in t.iter_mut().enumerate() {
                for (k, v) in row.iter_mut().enumerate() {
                    if i == 2 || k == 2 {
                        *v = 0.0;
                    }
                }
            }
        }
    }
}

/// What one direction's tangent needs of its node alone: `dM_i/dG_k` of
/// `M = (Gc)⊗c + c⊗(Gc) − 2(cᵀGc) c⊗c`, stored by column `k` (G11, G22, G12, G12 counted
/// twice), with `(Gc)₁ = G11 c1 + G12 c2`, `(Gc)₂ = G12 c1 + G22 c2`.
#[derive(Debug, Clone, Copy)]
pub struct PlaneNodeTangent {
    pub(crate) dm: [[f64; 3]; 3],
}

impl PlaneNodeTangent {
    /// The node's parts, each product and sum the one of the formula as written term by term
    /// (see [`add_direction`]) but for the products with the structural zeros of `d(Gc)/dG`
    /// (`(Gc)₁` does not depend on G22, `(Gc)₂` not on G11).
    #[inline(always)]
    pub(crate) fn of(node: &Node) -> Self {
        let (c1, c2) = (node.direction.c1, node.direction.c2);
        let dq = [c1 * c1, c2 * c2, 2.0 * c1 * c2];
        Self {
            dm: [
                [
                    2.0 * c1 * c1 - 2.0 * dq[0] * c1 * c1,
                    -(2.0 * dq[0] * c2 * c2),
                    c1 * c2 - 2.0 * dq[0] * c1 * c2,
                ],
                [
                    -(2.0 * dq[1] * c1 * c1),
                    2.0 * c2 * c2 - 2.0 * dq[1] * c2 * c2,
                    c2 * c1 - 2.0 * dq[1] * c1 * c2,
                ],
                [
                    2.0 * c2 * c1 - 2.0 * dq[2] * c1 * c1,
                    2.0 * c1 * c2 - 2.0 * dq[2] * c2 * c2,
                    c2 * c2 + c1 * c1 - 2.0 * dq[2] * c1 * c2,
                ],
            ],
        }
    }
}

/// Adds one direction's `w d(L N c⊗c + 2L²(1 − D_τ)k_τ M)/dG` to `t`, from the node's parts
/// `nt`, the law's derivatives `d` and the damaged tangential stiffness `kt = (1 − D_τ)k_τ`
/// (the stress of Eqn. 47 differentiated, with `dq/dG`, `d(u_τ²)/dG` and `dM/dG` in the
/// components (G11, G22, G12), G12 counted twice).
///
/// Every product and sum is the one of the formula as written term by term, in the same
/// order, so the bits are the formula's; the only terms left out (in [`PlaneNodeTangent::of`]) are
/// the products with the structural zeros of `d(Gc)/dG`. Those products are ±0, and leaving
/// out a ±0 summand changes at most the sign of a zero: a zero term of the direction sum,
/// which adds nothing to the sum (it starts at +0, so it is never −0, and `x + (±0) = x`). The
/// test module holds the formula as written and checks the bits.
#[inline(always)]
pub(crate) fn add_direction(
    t: &mut Tangent3,
    node: &Node,
    nt: &PlaneNodeTangent,
    g: &Sym2,
    l: f64,
    d: &PairTangent,
    kt: f64,
) {
    let (c1, c2) = (node.direction.c1, node.direction.c2);
    let gc = node.direction.apply(g);
    let q = c1 * gc[0] + c2 * gc[1];
    let orth = c1 * gc[1] - c2 * gc[0];
    let (c11, c22, c12) = (c1 * c1, c2 * c2, c1 * c2);
    // dq/dG (so du_η/dG = L dq/dG) and, up to 8L² orth, d(u_τ²)/dG.
    let dq = [c11, c22, 2.0 * c1 * c2];
    let dorth = [-c12, c12, c11 - c22];
    let q2 = 2.0 * q;
    let m = [
        2.0 * gc[0] * c1 - q2 * c1 * c1,
        2.0 * gc[1] * c2 - q2 * c2 * c2,
        gc[0] * c2 + gc[1] * c1 - q2 * c1 * c2,
    ];
    let lp = [l * c11, l * c22, l * c12];
    let w = node.weight;
    let tk = 2.0 * l * l;
    let e = 8.0 * l * l * orth;
    let (an, at) = (d.dn_du_eta * l, d.dkt_du_eta * l);
    for (k, dm) in nt.dm.iter().enumerate() {
        let ds = e * dorth[k];
        let dn = an * dq[k] + d.dn_du_tau_sq * ds;
        let dkt = at * dq[k] + d.dkt_du_tau_sq * ds;
        for i in 0..3 {
            t[i][k] += w * (lp[i] * dn + tk * (m[i] * dkt + kt * dm[i]));
        }
    }
}
