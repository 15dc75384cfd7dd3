//! The stress contribution and the consistent tangent of a direction whose law has tangential
//! plasticity (`docs/model.md` §11.5, §11.7), written once over the dimension: the law's normal
//! force `N` and tangential force components `T_a` in the direction's tangent basis,
//! `S = w L [N n⊗n + Σ_a T_a (t_a⊗n + n⊗t_a)]`. A law without sliding never reaches this file
//! (`PairLaw::SLIDING` is a constant): its directions keep the formulas of `plane.rs` and
//! `solid.rs`.

use gma_law::{PairResponse, TangentialTangent};

use crate::space::{Direction, Tensor};
use crate::{Homogenized, Node};

#[inline(always)]
fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `w L [N n⊗n + Σ_a T_a (t_a⊗n + n⊗t_a)]` and `w U`.
#[inline(always)]
pub(crate) fn contribution<D: Direction>(
    node: &Node<D>,
    l: f64,
    r: &PairResponse,
    t_force: [f64; 2],
) -> Homogenized<D::Tensor> {
    let n = node.direction.vector();
    let t = node.direction.tangent_basis();
    let wl = node.weight * l;
    let mut c = D::Tensor::default().components();
    for (i, &(a, b)) in D::Tensor::PAIRS.iter().enumerate() {
        let tangential = t_force[0] * (t[0][a] * n[b] + n[a] * t[0][b])
            + t_force[1] * (t[1][a] * n[b] + n[a] * t[1][b]);
        c.as_mut()[i] = wl * (r.normal_force * n[a] * n[b] + tangential);
    }
    Homogenized { stress: D::Tensor::from_components(c), energy: node.weight * r.energy }
}

/// Adds `w L [n⊗n dN/dG_k + Σ_a (t_a⊗n + n⊗t_a) dT_a/dG_k]` for every strain column `k` to
/// `tangent`, from the law's Jacobian `j` of `(N, T₁, T₂)` in `(u_η, u_τ,1, u_τ,2)`, with
/// `du_η/dG_k = L nᵀ(∂G/∂G_k)n` and `du_τ,a/dG_k = 2L t_aᵀ(∂G/∂G_k)n` (each shear counted in
/// both of its slots).
#[inline(always)]
pub(crate) fn add_tangent<D: Direction>(
    tangent: &mut <D::Tensor as Tensor>::Tangent,
    node: &Node<D>,
    l: f64,
    j: &TangentialTangent,
) {
    let n = node.direction.vector();
    let t = node.direction.tangent_basis();
    let wl = node.weight * l;
    let pairs = D::Tensor::PAIRS;
    for (k, &(a, b)) in pairs.iter().enumerate() {
        // (∂G/∂G_k) n.
        let mut dgn = [0.0; 3];
        if a == b {
            dgn[a] = n[a];
        } else {
            dgn[a] = n[b];
            dgn[b] = n[a];
        }
        let du = [l * dot(&n, &dgn), 2.0 * l * dot(&t[0], &dgn), 2.0 * l * dot(&t[1], &dgn)];
        let d = j.j.map(|row| row[0] * du[0] + row[1] * du[1] + row[2] * du[2]);
        for (i, &(c, e)) in pairs.iter().enumerate() {
            let v = n[c] * n[e] * d[0]
                + (t[0][c] * n[e] + n[c] * t[0][e]) * d[1]
                + (t[1][c] * n[e] + n[c] * t[1][e]) * d[2];
            D::Tensor::tangent_add(tangent, i, k, wl * v);
        }
    }
}
