//! The consistent tangent `dS/dG` of one homogenised step (the derivative of Eqn. 47 through
//! each direction's discrete update; `docs/model.md` §4 and, in space, §10.5), next to the
//! stress it differentiates, written once over the dimension.

use gma_law::ConsistentTangent;

use crate::slip;
use crate::space::{Direction, Grid, TangentOf, Tensor, TensorOf};
use crate::{Homogenizer, Node};

/// `d(S11, S22, S12)/d(G11, G22, G12)`: row = stress component, column = tensor strain
/// component (N/m). `G12` is the tensor component: the engineering shear is `γ12 = 2 G12`.
pub type Tangent3 = [[f64; 3]; 3];

/// `d(S11, S22, S33, S12, S13, S23)/d(G11, G22, G33, G12, G13, G23)` in space (Pa): row =
/// stress component, column = tensor strain component (each shear counted in both of its
/// slots, so the engineering shear's column is half of it).
pub type Tangent6 = [[f64; 6]; 6];

impl<L: ConsistentTangent, G: Grid> Homogenizer<'_, L, G> {
    /// The consistent tangent `dS/dG` at strain `g` of the update from the converged `old`
    /// states that produced `new`, summed over the grid in grid order (sequential: it is a
    /// handful of multiply-adds per direction, and no heap is touched).
    ///
    /// On a reduced grid the entries coupling to the components that the reduction sets to
    /// zero (the shear) are not represented by the reduced sum and are returned as zero;
    /// such grids are used only while those strains are zero, where those entries are not
    /// needed.
    ///
    /// # Panics
    /// If `old` or `new` does not have one entry per computed node.
    #[track_caller]
    pub fn tangent(&self, g: &TensorOf<G>, old: &[L::State], new: &[L::State]) -> TangentOf<G> {
        self.tangent_sum(g, old, new, |_, node| Direction::node_tangent(node))
    }

    /// [`Homogenizer::tangent`] with the node-only parts from `geometry`, computed once for
    /// this grid: the same bits.
    ///
    /// # Panics
    /// If `geometry` is not this grid's, or `old` or `new` does not have one entry per node.
    #[track_caller]
    pub(crate) fn tangent_on(
        &self,
        geometry: &TangentGeometry<G::Direction>,
        g: &TensorOf<G>,
        old: &[L::State],
        new: &[L::State],
    ) -> TangentOf<G> {
        assert_eq!(geometry.nodes.len(), self.grid().len(), "the geometry of this grid");
        self.tangent_sum(g, old, new, |j, _| geometry.nodes[j])
    }

    #[inline(always)]
    #[track_caller]
    fn tangent_sum(
        &self,
        g: &TensorOf<G>,
        old: &[L::State],
        new: &[L::State],
        node_tangent: impl Fn(usize, &Node<G::Direction>) -> <G::Direction as Direction>::NodeTangent,
    ) -> TangentOf<G> {
        let grid = self.grid();
        let law = self.law();
        assert!(old.len() == grid.len() && new.len() == grid.len(), "one state per node");
        let l = law.pair_length();
        let mut t = <TensorOf<G> as Tensor>::ZERO_TANGENT;
        if L::SLIDING {
            for ((node, o), n) in grid.nodes().iter().zip(old).zip(new) {
                let (u_eta, u_tau_sq) = node.direction.pair_displacements(g, l);
                let u_tau = node.direction.tangential_components(g, l);
                let j = law.tangent_tangential(o, n, u_eta, u_tau_sq, u_tau);
                slip::add_tangent(&mut t, node, l, &j);
            }
            grid.symmetrize_tangent(&mut t);
            return t;
        }
        for (j, ((node, o), n)) in grid.nodes().iter().zip(old).zip(new).enumerate() {
            let (u_eta, u_tau_sq) = node.direction.pair_displacements(g, l);
            let d = law.tangent(o, n, u_eta, u_tau_sq);
            Direction::add_tangent(&mut t, node, &node_tangent(j, node), g, l, &d);
        }
        grid.symmetrize_tangent(&mut t);
        t
    }
}

/// The node-only parts of the tangent of every node of one grid, computed once per material
/// rather than once per direction update.
#[derive(Debug, Clone)]
pub(crate) struct TangentGeometry<D: Direction> {
    nodes: Vec<D::NodeTangent>,
}

impl<D: Direction> TangentGeometry<D> {
    /// The parts of every node of `grid`.
    pub(crate) fn new<G: Grid<Direction = D>>(grid: &G) -> Self {
        Self { nodes: grid.nodes().iter().map(D::node_tangent).collect() }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{OrientationGrid, Reduction, Tangent3};
    use gma_kinematics::Sym2;
    use gma_law::{EffectSet, Effects, Elastic, Full, GmaLaw, Specimen};

    /// The tangent as it was first written: the formula term by term, with every product of
    /// `d(Gc)/dG`'s zeros. [`Homogenizer::tangent`] must give its bits.
    fn formula<L: ConsistentTangent>(
        h: &Homogenizer<'_, L, OrientationGrid>,
        g: &Sym2,
        old: &[L::State],
        new: &[L::State],
    ) -> Tangent3 {
        let (grid, law) = (h.grid(), h.law());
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
            let dq = [c1 * c1, c2 * c2, 2.0 * c1 * c2];
            let dorth = [-c1 * c2, c1 * c2, c1 * c1 - c2 * c2];
            let p = [c1 * c1, c2 * c2, c1 * c2];
            let m = [
                2.0 * gc[0] * c1 - 2.0 * q * c1 * c1,
                2.0 * gc[1] * c2 - 2.0 * q * c2 * c2,
                gc[0] * c2 + gc[1] * c1 - 2.0 * q * c1 * c2,
            ];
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

    /// Steps along paths of loading, shear, unloading and tension on every reduction and
    /// compares the tangent of every step with the formula's, bit for bit.
    fn same_bits<E: Effects>(what: &str) {
        let law = GmaLaw::<E>::new(Specimen::Toyoura.params()).unwrap();
        let sheared: Vec<Sym2> = (1..=60)
            .map(|i| {
                let s = if i <= 25 { i as f64 / 25.0 } else { (50 - i) as f64 / 25.0 };
                Sym2::new(-0.004 * s + 0.0005, -0.03 * s, 0.006 * s - 0.002)
            })
            .collect();
        let oedometric: Vec<Sym2> = (1..=60)
            .map(|i| {
                let s = if i <= 25 { i as f64 / 25.0 } else { (50 - i) as f64 / 25.0 };
                Sym2::new(0.0, -0.05 * s + 0.002, 0.0)
            })
            .collect();
        for (reduction, n_theta, path) in [
            (Reduction::Full, 24, &sheared),
            (Reduction::Antipodal, 64, &sheared),
            (Reduction::Quadrant, 36, &oedometric),
        ] {
            let grid = OrientationGrid::new(n_theta, reduction).unwrap();
            let h = Homogenizer::new(&law, &grid);
            let geometry = TangentGeometry::new(&grid);
            let mut old = h.virgin_states();
            let mut new = old.clone();
            for (step, g) in path.iter().enumerate() {
                h.step(g, &old, &mut new).unwrap();
                let slow = formula(&h, g, &old, &new);
                for fast in [h.tangent(g, &old, &new), h.tangent_on(&geometry, g, &old, &new)] {
                    for (i, (a, b)) in fast.iter().flatten().zip(slow.iter().flatten()).enumerate()
                    {
                        assert_eq!(
                            a.to_bits(),
                            b.to_bits(),
                            "{what}, {reduction:?}, step {step}, entry {i}: {a:e} vs {b:e}"
                        );
                    }
                }
                std::mem::swap(&mut old, &mut new);
            }
        }
    }

    #[test]
    fn the_tangent_has_the_bits_of_the_formula_as_written() {
        same_bits::<Full>("full");
        same_bits::<Elastic>("elastic");
        same_bits::<EffectSet<false, false, false, false, false>>("linear");
        same_bits::<EffectSet<true, true, true, true, false>>("damage, no plasticity");
        same_bits::<EffectSet<false, true, false, false, true>>("plasticity, switch");
    }
}
