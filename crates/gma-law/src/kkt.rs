//! The KKT audit of an update: every row of the KKT table of docs/model.md §3 evaluated at
//! the new state, with its increment from the converged one, in non-dimensional form.
//!
//! The audit evaluates the law's own residuals ([`crate::residuals`]), so it shows that the
//! solves converged, not that the residuals are the document's: `tests/kkt.rs` checks that
//! against an independent transcription of the table.

use crate::residuals::tangential_damage_history;
use crate::{Effects, GmaLaw, PairState};

/// The residuals of one KKT triple: threshold `φ ≤ 0`, increment `Δ ≥ 0`, `φ·Δ = 0`, both
/// non-dimensional (forces over `k_c L`, energies over `k_c L²`, plastic increments over
/// `L`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KktTriple {
    /// The threshold function at the new state.
    pub phi: f64,
    /// The increment from the converged state.
    pub delta: f64,
}

impl KktTriple {
    /// The largest violation of `φ ≤ 0`, `Δ ≥ 0`, `φ·Δ = 0`.
    pub fn violation(&self) -> f64 {
        self.phi.max(0.0).max((-self.delta).max(0.0)).max((self.phi * self.delta).abs())
    }
}

/// The KKT residuals of an update, one triple per active effect.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KktReport {
    /// Compression plasticity (Eqn. 52), if on.
    pub lambda_c: Option<KktTriple>,
    /// Tension plasticity (Eqn. 51), if on.
    pub lambda_t: Option<KktTriple>,
    /// Normal damage (Eqn. 49, as `cos²(πD/2) φ_D`), if on; `Δ` is the increment of `D_η`.
    pub d_eta: Option<KktTriple>,
    /// Tangential damage (Eqn. 57, as `1 − exp(−u_τ/B_τ) − D_τ`), if on.
    pub d_tau: Option<KktTriple>,
}

impl KktReport {
    /// The largest violation over every triple (zero when all hold exactly).
    pub fn worst(&self) -> f64 {
        [self.lambda_c, self.lambda_t, self.d_eta, self.d_tau]
            .iter()
            .flatten()
            .map(KktTriple::violation)
            .fold(0.0, f64::max)
    }
}

impl<E: Effects> GmaLaw<E> {
    /// The KKT residuals of an update from `old` to `new` at `(u_η, u_τ²)`, non-dimensional
    /// (see [`KktTriple`]). Used by tests and by anyone who wants to audit a result.
    pub fn kkt(&self, old: &PairState, new: &PairState, u_eta: f64, u_tau_sq: f64) -> KktReport {
        let l = self.p.l;
        let n = self.normal_at(u_eta, new.lambda_t, new.lambda_c);
        let a = new.one_minus_d_eta;
        let plastic = E::PLASTICITY.then(|| self.plastic_thresholds::<false>(a, &n));
        let lambda_c = plastic.map(|phi| KktTriple {
            phi: phi.c / self.force_scale,
            delta: (new.lambda_c - old.lambda_c) / l,
        });
        let lambda_t = plastic.map(|phi| KktTriple {
            phi: phi.t / self.force_scale,
            delta: (new.lambda_t - old.lambda_t) / l,
        });
        let d_eta = E::NORMAL_DAMAGE.then(|| KktTriple {
            phi: self.damage_row(new.tan_d_eta, a, &n).weighted() / self.energy_scale,
            delta: new.d_eta() - old.d_eta(),
        });
        let d_tau = E::TANGENTIAL_DAMAGE.then(|| {
            let kappa = tangential_damage_history(u_tau_sq, n.coef.b_tau);
            KktTriple { phi: -(-kappa).exp_m1() - new.d_tau(), delta: new.d_tau() - old.d_tau() }
        });
        KktReport { lambda_c, lambda_t, d_eta, d_tau }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::damage::one_minus_d_eta;
    use crate::{Full, PairLaw, Specimen};

    #[test]
    fn the_audit_sees_a_state_that_is_not_a_solution() {
        let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).unwrap();
        let old = PairState::VIRGIN;
        let (new, _) = law.update(&old, -4e-4, 1e-9).unwrap();
        assert!(law.kkt(&old, &new, -4e-4, 1e-9).worst() <= 1e-10);
        // Half the damage of the solution: its threshold is exceeded.
        let y = 0.5 * new.tan_d_eta;
        let wrong = PairState { tan_d_eta: y, one_minus_d_eta: one_minus_d_eta(y), ..new };
        let report = law.kkt(&old, &wrong, -4e-4, 1e-9);
        assert!(report.d_eta.unwrap().phi > 1e-6, "{report:?}");
    }
}
