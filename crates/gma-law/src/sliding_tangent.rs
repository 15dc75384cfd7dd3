//! The consistent tangent of one converged update of [`Sliding`] (docs/model.md §11,
//! "Consistent tangent"): the derivatives of `(N, T₁, T₂)` with respect to
//! `(u_η, u_τ,1, u_τ,2)`, from the normal law's tangent at the shifted normal displacement
//! and the implicit derivative of the slip condition.

use crate::{ConsistentTangent, Effects, PairTangent, Sliding, SlidingState, TangentialTangent};

impl<E: Effects> ConsistentTangent for Sliding<E> {
    /// The normal law's tangent at the shifted normal displacement (slip held): the
    /// homogenizer differentiates a sliding law through [`Self::tangent_tangential`].
    fn tangent(
        &self,
        old: &SlidingState,
        new: &SlidingState,
        u_eta: f64,
        u_tau_sq: f64,
    ) -> PairTangent {
        let eta = self.shifted(u_eta, new.slip_length);
        self.normal_law().tangent(&old.pair, &new.pair, eta, u_tau_sq)
    }

    fn tangent_tangential(
        &self,
        old: &SlidingState,
        new: &SlidingState,
        u_eta: f64,
        u_tau_sq: f64,
        u_tau: [f64; 2],
    ) -> TangentialTangent {
        let (mu, psi) = (self.params().mu, self.params().psi);
        let d = self.tangent(old, new, u_eta, u_tau_sq);
        let kt = d.tangential_stiffness;
        // k̃ = (1 − D_τ)k_τ depends on u through u_τ² = |u|²: ∂k̃/∂u = 2 k̃_q u.
        let dk_du = [2.0 * d.dkt_du_tau_sq * u_tau[0], 2.0 * d.dkt_du_tau_sq * u_tau[1]];
        let dlam = new.slip_length - old.slip_length;
        if dlam == 0.0 {
            // Stick: T = k̃ (u − u_τᵖ) with the slip held, N of the normal law alone.
            let e = [u_tau[0] - new.slip[0], u_tau[1] - new.slip[1]];
            let mut j = [[d.dn_du_eta, 0.0, 0.0], [0.0; 3], [0.0; 3]];
            for a in 0..2 {
                j[a + 1][0] = e[a] * d.dkt_du_eta;
                for b in 0..2 {
                    j[a + 1][b + 1] = e[a] * dk_du[b] + if a == b { kt } else { 0.0 };
                }
            }
            return TangentialTangent { j };
        }
        // Slip: e_tr = u − u_τᵖ_old = r n̂, |T| = k̃ ρ with ρ = r − Δλ, and the slip condition
        // g = k̃ ρ − μ N_c − c = 0 at η′ = u_η − tan ψ (γ_old + Δλ).
        let e_tr = [u_tau[0] - old.slip[0], u_tau[1] - old.slip[1]];
        let r = e_tr[0].hypot(e_tr[1]);
        let nh = [e_tr[0] / r, e_tr[1] / r];
        let rho = r - dlam;
        let normal = self.response_sliding(new, u_eta, u_tau_sq, u_tau).normal_force;
        let chi = if normal < 0.0 { 1.0 } else { 0.0 };
        let (n_eta, k_eta) = (d.dn_du_eta, d.dkt_du_eta);
        // ∂g/∂Δλ, ∂g/∂u_η, ∂g/∂u.
        let g_lam = -kt - psi * rho * k_eta - mu * chi * psi * n_eta;
        let g_eta = rho * k_eta + mu * chi * n_eta;
        let g_u = [rho * dk_du[0] + kt * nh[0], rho * dk_du[1] + kt * nh[1]];
        // dΔλ/d(u_η, u₁, u₂) and dη′ = du_η − tan ψ dΔλ.
        let dlam_d = [-g_eta / g_lam, -g_u[0] / g_lam, -g_u[1] / g_lam];
        let deta = [1.0 - psi * dlam_d[0], -psi * dlam_d[1], -psi * dlam_d[2]];
        let mut j = [[0.0; 3]; 3];
        for c in 0..3 {
            j[0][c] = n_eta * deta[c];
            // d(k̃ ρ) = ρ (k̃_η dη′ + ∂k̃/∂u du) + k̃ (n̂·du − dΔλ).
            let du_c = |a: usize| if c == a + 1 { 1.0 } else { 0.0 };
            let dk = k_eta * deta[c] + if c > 0 { dk_du[c - 1] } else { 0.0 };
            let proj = nh[0] * du_c(0) + nh[1] * du_c(1);
            let dkrho = rho * dk + kt * (proj - dlam_d[c]);
            for a in 0..2 {
                // dT = n̂ d(k̃ρ) + k̃ (ρ/r)(I − n̂n̂ᵀ) du.
                let perp = du_c(a) - nh[a] * proj;
                j[a + 1][c] = nh[a] * dkrho + kt * rho / r * perp;
            }
        }
        TangentialTangent { j }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Full, PairLaw, Specimen};

    /// Central differences of `(N, T)` of one update from `old`, against the analytic tangent.
    fn check(law: &Sliding<Full>, old: &SlidingState, u_eta: f64, u: [f64; 2], what: &str) {
        let p = law.params();
        let at = |eta: f64, u: [f64; 2]| {
            let q = u[0] * u[0] + u[1] * u[1];
            let (s, r) = law.update_sliding(old, eta, q, u).unwrap();
            let t = law.tangential_force(&s, &r, u);
            [r.normal_force, t[0], t[1]]
        };
        let q = u[0] * u[0] + u[1] * u[1];
        let (new, _) = law.update_sliding(old, u_eta, q, u).unwrap();
        let t = law.tangent_tangential(old, &new, u_eta, q, u);
        let h = 1e-7 * p.l;
        for c in 0..3 {
            let (mut ep, mut em) = ((u_eta, u), (u_eta, u));
            if c == 0 {
                ep.0 += h;
                em.0 -= h;
            } else {
                ep.1[c - 1] += h;
                em.1[c - 1] -= h;
            }
            let (fp, fm) = (at(ep.0, ep.1), at(em.0, em.1));
            for row in 0..3 {
                let fd = (fp[row] - fm[row]) / (2.0 * h);
                let err = (t.j[row][c] - fd).abs() / p.k_c;
                assert!(err < 1e-5, "{what}: J[{row}][{c}] {:e} vs FD {fd:e}", t.j[row][c]);
            }
        }
    }

    #[test]
    fn the_sliding_tangent_matches_central_differences_in_every_regime() {
        let mut p = Specimen::Toyoura.params();
        p.mu = 0.1;
        let l = p.l;
        for (psi, what) in [(0.0, "no dilatancy"), (0.08, "dilatancy")] {
            p.psi = psi;
            let law = Sliding::<Full>::new(p).unwrap();
            let v = SlidingState::VIRGIN;
            // Stick: a small shear under compression.
            check(&law, &v, -2e-3 * l, [1e-3 * l, 2e-4 * l], &format!("{what}, stick"));
            // Slip under compression, the normal spring elastic, tangential damage growing.
            check(&law, &v, -2e-3 * l, [4e-3 * l, -2e-3 * l], &format!("{what}, slip"));
            // Slip with compression plasticity and normal damage.
            let (s, _) =
                law.update_sliding(&v, -3e-2 * l, 2.5 * l * l, [1.5 * l, -0.5 * l]).unwrap();
            assert!(s.pair.lambda_c > 0.0 && s.slip_length > 0.0, "{what}: {s:?}");
            check(&law, &v, -3e-2 * l, [1.5 * l, -0.5 * l], &format!("{what}, plastic slip"));
            // Slip after a first slip, reversed.
            let (s1, _) =
                law.update_sliding(&v, -2e-3 * l, (6e-3 * l).powi(2), [6e-3 * l, 0.0]).unwrap();
            assert!(s1.slip_length > 0.0, "{what}: the first step slips");
            let u = [-3e-3 * l, 2e-3 * l];
            let (s2, _) =
                law.update_sliding(&s1, -2.4e-3 * l, u[0] * u[0] + u[1] * u[1], u).unwrap();
            assert!(s2.slip[0] < s1.slip[0], "{what}: the slip reverses");
            check(&law, &s1, -2.4e-3 * l, u, &format!("{what}, reversal"));
        }
    }
}
