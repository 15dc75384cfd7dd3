//! Space (`docs/model.md` §10, beyond the paper): grain-pair directions `n` on the unit
//! sphere as a [`Direction`] (the stress of §10.2 and its consistent tangent of §10.5), and
//! the [`SolidGrid`]: a quadrature of the sphere ([`SphereGrid`]) with the grain-pair density
//! ρ, as a [`Grid`].

use gma_kinematics::{Sym3, UnitVector};
use gma_law::{PairResponse, PairTangent};
use serde::{Deserialize, Serialize};

use crate::space::{Direction, Grid};
use crate::{GridError, Homogenized, Node, SphereGrid, SphereReduction, StepError, Tangent6};

/// The paper's pseudo-thickness `t = √(π r²)`, r = 25.7 mm (Eqn. 59, `docs/model.md` §6), in
/// metres.
pub const PAPER_THICKNESS: f64 = 0.045_552_063_968_271_765;

/// The default grain-pair density ρ = 1/t (m⁻¹): with it the 3D model on the great circle of
/// a 2D grid is the paper's model, `S₃D = S₂D / t` (`docs/model.md` §10.2).
pub const DEFAULT_PAIR_DENSITY: f64 = 1.0 / PAPER_THICKNESS;

/// A quadrature of the sphere and the grain-pair density ρ: the nodes the homogenizer sums,
/// with weights `ρ w_j` (`docs/model.md` §10.2; `S` in Pa, the energy density in J/m³). Its
/// nodes, their count and the symmetry checks are those of [`Grid`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SolidGridSpec", into = "SolidGridSpec")]
pub struct SolidGrid {
    sphere: SphereGrid,
    density: f64,
    nodes: Vec<Node<UnitVector>>,
}

#[derive(Serialize, Deserialize)]
struct SolidGridSpec {
    sphere: SphereGrid,
    density: f64,
}

impl TryFrom<SolidGridSpec> for SolidGrid {
    type Error = GridError;

    fn try_from(spec: SolidGridSpec) -> Result<Self, GridError> {
        Self::new(spec.sphere, spec.density)
    }
}

impl From<SolidGrid> for SolidGridSpec {
    fn from(grid: SolidGrid) -> Self {
        Self { sphere: grid.sphere, density: grid.density }
    }
}

impl SolidGrid {
    /// The grid of `sphere`'s nodes with the grain-pair density `density` (m⁻¹).
    ///
    /// # Errors
    /// [`GridError::InvalidDensity`] unless `density` is finite and positive.
    pub fn new(sphere: SphereGrid, density: f64) -> Result<Self, GridError> {
        if !(density.is_finite() && density > 0.0) {
            return Err(GridError::InvalidDensity { value: density });
        }
        let nodes = sphere
            .nodes()
            .iter()
            .map(|s| Node { direction: UnitVector::new(s.n), weight: density * s.weight })
            .collect();
        Ok(Self { sphere, density, nodes })
    }

    /// The grid of `sphere` with the default density [`DEFAULT_PAIR_DENSITY`].
    pub fn with_default_density(sphere: SphereGrid) -> Self {
        Self::new(sphere, DEFAULT_PAIR_DENSITY).expect("the default density is valid")
    }

    /// The quadrature of the sphere.
    pub fn sphere(&self) -> &SphereGrid {
        &self.sphere
    }

    /// The grain-pair density ρ (m⁻¹).
    pub fn density(&self) -> f64 {
        self.density
    }

    /// The reduction in use.
    pub fn reduction(&self) -> SphereReduction {
        self.sphere.reduction()
    }

    /// A per-node quantity over the full rule: `(n, value)` for each of its nodes, with reduced
    /// nodes copied to the directions they stand for.
    ///
    /// # Panics
    /// If `values` does not have one entry per computed node.
    #[track_caller]
    pub fn expand<T: Copy>(&self, values: &[T]) -> Vec<([f64; 3], T)> {
        self.sphere.expand(values)
    }
}

impl Grid for SolidGrid {
    type Direction = UnitVector;

    fn build_material(
        spec: &crate::MaterialSpec<Self>,
    ) -> Result<Box<dyn crate::Material<Self>>, gma_law::LawError> {
        crate::material::build_kernel(spec)
    }

    fn nodes(&self) -> &[Node<UnitVector>] {
        &self.nodes
    }

    fn check_symmetry<E>(&self, g: &Sym3) -> Result<(), StepError<E>> {
        if self.reduction() == SphereReduction::Octant {
            for (component, value) in [("G12", g.xy), ("G13", g.xz), ("G23", g.yz)] {
                if value != 0.0 {
                    return Err(StepError::OctantBroken { component, value });
                }
            }
        }
        Ok(())
    }

    /// Completes the octant reduction: each off-diagonal stress contribution `n_a n_b (…)`
    /// changes sign with one coordinate while `G` is diagonal, so over an orbit of sign flips
    /// it cancels exactly; the representatives' weights account for the diagonal only.
    fn symmetrize(&self, mut h: Homogenized<Sym3>) -> Homogenized<Sym3> {
        if self.reduction() == SphereReduction::Octant {
            (h.stress.xy, h.stress.xz, h.stress.yz) = (0.0, 0.0, 0.0);
        }
        h
    }

    /// On an octant-reduced grid the entries coupling to a shear component are not
    /// represented by the reduced sum and are set to zero.
    fn symmetrize_tangent(&self, t: &mut Tangent6) {
        if self.reduction() == SphereReduction::Octant {
            for (i, row) in t.iter_mut().enumerate() {
                for (k, v) in row.iter_mut().enumerate() {
                    if i >= 3 || k >= 3 {
                        *v = 0.0;
                    }
                }
            }
        }
    }
}

/// The index pairs `(a, b)` of the six components, in the crate's order
/// (11, 22, 33, 12, 13, 23).
pub(crate) const PAIRS: [(usize, usize); 6] = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];

/// `(n⊗n)` and `M = (Gn)⊗n + n⊗(Gn) − 2(nᵀGn) n⊗n` in the six components, from `n` and `Gn`.
#[inline(always)]
fn projections(n: &[f64; 3], gn: &[f64; 3]) -> ([f64; 6], [f64; 6]) {
    let q = n[0] * gn[0] + n[1] * gn[1] + n[2] * gn[2];
    let q2 = 2.0 * q;
    let mut p = [0.0; 6];
    let mut m = [0.0; 6];
    for (i, &(a, b)) in PAIRS.iter().enumerate() {
        p[i] = n[a] * n[b];
        m[i] = gn[a] * n[b] + n[a] * gn[b] - q2 * p[i];
    }
    (p, m)
}

/// What one direction's 3D tangent needs of its node alone, by strain column `k`:
/// `∂(nᵀGn)/∂G_k`, `n × ∂(Gn)/∂G_k` and `∂M_i/∂G_k` (each shear counted in both slots).
#[derive(Debug, Clone, Copy)]
pub struct SolidNodeTangent {
    dq: [f64; 6],
    dv: [[f64; 3]; 6],
    dm: [[f64; 6]; 6],
}

impl SolidNodeTangent {
    fn of(node: &Node<UnitVector>) -> Self {
        let d = &node.direction;
        let n = d.components();
        let mut out = Self { dq: [0.0; 6], dv: [[0.0; 3]; 6], dm: [[0.0; 6]; 6] };
        for (k, &(a, b)) in PAIRS.iter().enumerate() {
            // ∂(Gn)/∂G_k: G_aa adds n_a to (Gn)_a; G_ab (a ≠ b) adds n_b to (Gn)_a and n_a
            // to (Gn)_b.
            let mut dgn = [0.0; 3];
            if a == b {
                dgn[a] = n[a];
            } else {
                dgn[a] = n[b];
                dgn[b] = n[a];
            }
            let dq = n[0] * dgn[0] + n[1] * dgn[1] + n[2] * dgn[2];
            out.dq[k] = dq;
            out.dv[k] = d.cross(dgn);
            for (i, &(c, e)) in PAIRS.iter().enumerate() {
                out.dm[k][i] = dgn[c] * n[e] + n[c] * dgn[e] - 2.0 * dq * n[c] * n[e];
            }
        }
        out
    }
}

impl Direction for UnitVector {
    type Tensor = Sym3;
    type NodeTangent = SolidNodeTangent;

    #[inline(always)]
    fn pair_displacements(&self, g: &Sym3, l: f64) -> (f64, f64) {
        UnitVector::pair_displacements(self, g, l)
    }

    /// `w [L N n⊗n + 2L²(1 − D_τ)k_τ M]` (`docs/model.md` §10.2).
    #[inline(always)]
    fn contribution(
        node: &Node<UnitVector>,
        g: &Sym3,
        l: f64,
        r: &PairResponse,
    ) -> Homogenized<Sym3> {
        let n = node.direction.components();
        let gn = node.direction.apply(g);
        let (p, m) = projections(&n, &gn);
        let ln = l * r.normal_force;
        let tk = 2.0 * l * l * r.tangential_stiffness;
        let w = node.weight;
        let s = std::array::from_fn(|i| w * (ln * p[i] + tk * m[i]));
        Homogenized { stress: Sym3::new(s), energy: w * r.energy }
    }

    fn node_tangent(node: &Node<UnitVector>) -> SolidNodeTangent {
        SolidNodeTangent::of(node)
    }

    /// `w d(L N n⊗n + 2L²(1 − D_τ)k_τ M)/dG_k` for every column `k` (`docs/model.md` §10.5).
    #[inline(always)]
    fn add_tangent(
        t: &mut Tangent6,
        node: &Node<UnitVector>,
        nt: &SolidNodeTangent,
        g: &Sym3,
        l: f64,
        d: &PairTangent,
    ) {
        let n = node.direction.components();
        let gn = node.direction.apply(g);
        let v = node.direction.cross(gn);
        let (p, m) = projections(&n, &gn);
        let w = node.weight;
        let tk = 2.0 * l * l;
        let e = 8.0 * l * l;
        let kt = d.tangential_stiffness;
        let (an, at) = (d.dn_du_eta * l, d.dkt_du_eta * l);
        for (k, ((dq, dv), dm)) in nt.dq.iter().zip(&nt.dv).zip(&nt.dm).enumerate() {
            let ds = e * (v[0] * dv[0] + v[1] * dv[1] + v[2] * dv[2]);
            let dn = an * dq + d.dn_du_tau_sq * ds;
            let dkt = at * dq + d.dkt_du_tau_sq * ds;
            for (i, row) in t.iter_mut().enumerate() {
                row[k] += w * (l * p[i] * dn + tk * (m[i] * dkt + kt * dm[i]));
            }
        }
    }

    fn failure<E>(&self, index: usize, source: Box<E>) -> StepError<E> {
        StepError::SphereDirection { index, n: self.components(), source }
    }

    fn vector(&self) -> [f64; 3] {
        self.components()
    }

    /// `docs/model.md` §11.1: `m = ±n` in the upper half-space, `e` the axis of the smallest
    /// `|n_i|`, `t₁ = e × m / |e × m|`, `t₂ = m × t₁`, and the basis of `n` is `±(t₁, t₂)`
    /// with the sign of `m = ±n`, so that it is odd in `n`.
    fn tangent_basis(&self) -> [[f64; 3]; 2] {
        let n = self.components();
        let upper = n[2] > 0.0 || (n[2] == 0.0 && (n[1] > 0.0 || (n[1] == 0.0 && n[0] > 0.0)));
        let sign = if upper { 1.0 } else { -1.0 };
        let m = n.map(|x| sign * x);
        let mut axis = 0;
        for i in 1..3 {
            if m[i].abs() < m[axis].abs() {
                axis = i;
            }
        }
        let mut e = [0.0; 3];
        e[axis] = 1.0;
        let cross = |a: [f64; 3], b: [f64; 3]| {
            [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
        };
        let c = cross(e, m);
        let norm = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        let t1 = c.map(|x| x / norm);
        let t2 = cross(m, t1);
        [t1.map(|x| sign * x), t2.map(|x| sign * x)]
    }
}
