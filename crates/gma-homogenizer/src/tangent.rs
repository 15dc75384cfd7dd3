//! The consistent tangent `dS/dG` of one homogenised step (the derivative of Eqn. 47 through
//! each direction's discrete update; docs/model.md §4), next to the stress it differentiates.

use gma_kinematics::Sym2;
use gma_law::ConsistentTangent;

use crate::{Homogenizer, Reduction};

/// `d(S11, S22, S12)/d(G11, G22, G12)`: row = stress component, column = tensor strain
/// component (N/m). `G12` is the tensor component: the engineering shear is `γ12 = 2 G12`.
pub type Tangent3 = [[f64; 3]; 3];

impl<L: ConsistentTangent> Homogenizer<'_, L> {
    /// The consistent tangent `dS/dG` at strain `g` of the update from the converged `old`
    /// states that produced `new`, summed over the grid in grid order (sequential: it is a
    /// handful of multiply-adds per direction, and no heap is touched).
    ///
    /// On a quadrant-reduced grid the entries coupling to the shear (`S12` or `G12`) are not
    /// represented by the reduced sum and are returned as zero; such grids are used only
    /// while `G12 = 0`, where those entries are not needed.
    ///
    /// # Panics
    /// If `old` or `new` does not have one entry per computed node.
    #[track_caller]
    pub fn tangent(&self, g: &Sym2, old: &[L::State], new: &[L::State]) -> Tangent3 {
        let grid = self.grid();
        let law = self.law();
        assert!(old.len() == grid.len() && new.len() == grid.len(), "one state per node");
        let l = law.pair_length();
        let mut t = [[0.0; 3]; 3];
        for ((node, o), n) in grid.nodes().iter().zip(old).zip(new) {
            let (c1, c2) = (node.direction.c1, node.direction.c2);
            let (u_eta, u_tau_sq) = node.direction.pair_displacements(g, l);
            let r = law.response(n, u_eta, u_tau_sq);
            let d = law.tangent(o, n, u_eta, u_tau_sq);
            let gc = node.direction.apply(g);
            let q = c1 * gc[0] + c2 * gc[1];
            let orth = c1 * gc[1] - c2 * gc[0];
            // dq/dG and d(u_τ²)/dG in the components (G11, G22, G12), G12 counted twice.
            let dq = [c1 * c1, c2 * c2, 2.0 * c1 * c2];
            let dorth = [-c1 * c2, c1 * c2, c1 * c1 - c2 * c2];
            let p = [c1 * c1, c2 * c2, c1 * c2];
            let m = [
                2.0 * gc[0] * c1 - 2.0 * q * c1 * c1,
                2.0 * gc[1] * c2 - 2.0 * q * c2 * c2,
                gc[0] * c2 + gc[1] * c1 - 2.0 * q * c1 * c2,
            ];
            // dM_ij/dG_k, with d(Gc)/dG: (Gc)₁ = G11 c1 + G12 c2, (Gc)₂ = G12 c1 + G22 c2.
            let dgc0 = [c1, 0.0, c2];
            let dgc1 = [0.0, c2, c1];
            let w = node.weight;
            let tk = 2.0 * l * l;
            for k in 0..3 {
                let ds = 8.0 * l * l * orth * dorth[k];
                let dn = d.dn_du_eta * l * dq[k] + d.dn_du_tau_sq * ds;
                let dkt = d.dkt_du_eta * l * dq[k] + d.dkt_du_tau_sq * ds;
                let dm = [
                    2.0 * dgc0[k] * c1 - 2.0 * dq[k] * c1 * c1,
                    2.0 * dgc1[k] * c2 - 2.0 * dq[k] * c2 * c2,
                    dgc0[k] * c2 + dgc1[k] * c1 - 2.0 * dq[k] * c1 * c2,
                ];
                for i in 0..3 {
                    t[i][k] +=
                        w * (l * p[i] * dn + tk * (m[i] * dkt + r.tangential_stiffness * dm[i]));
                }
            }
        }
        if grid.reduction() == Reduction::Quadrant {
            for (i, row) in t.iter_mut().enumerate() {
                for (k, v) in row.iter_mut().enumerate() {
                    if i == 2 || k == 2 {
                        *v = 0.0;
                    }
                }
            }
        }
        t
    }
}
