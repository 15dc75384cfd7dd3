//! The energy a step dissipates and the energy the plastic variables store (docs/model.md §3,
//! "Dissipation per step"; gma's own, not the paper's).
//!
//! The plastic potential splits as `Φ = Λ + Q`, its linear part `Λ = σ_t λ_t + σ_c λ_c` and its
//! quadratic part `Q = σ_tt λ_t² + σ_cc λ_c² + σ_tc λ_t λ_c`. The stored energy of a direction is
//! `Ψ = U + (1 − D_η)² Q`; the increment of dissipation of a step is each internal variable's
//! increment times its thermodynamic force `−∂Ψ/∂q` at the end of the step (backward Euler),
//! written in the form whose sign is evident where the KKT conditions hold:
//!
//! ```text
//! ΔE_d = [ψ(u_el) + 2(1 − D_η) Q] ΔD_η + ½ k_τ u_τ² ΔD_τ + (1 − D_η)² (σ_c Δλ_c + σ_t Δλ_t)
//! ```
//!
//! Every factor is `≥ 0` for every parameter set `Params::validate` admits, so `ΔE_d ≥ 0` on
//! every update. An effect that is off contributes nothing and is not computed.

use std::f64::consts::FRAC_2_PI;

use crate::{Effects, GmaLaw, PairState};

impl<E: Effects> GmaLaw<E> {
    /// The quadratic part of the plastic potential, `Q = σ_tt λ_t² + σ_cc λ_c² + σ_tc λ_t λ_c`:
    /// `≥ 0` for `λ_t, λ_c ≥ 0` because `σ_tc > −2√(σ_tt σ_cc)`.
    #[inline]
    fn plastic_hardening(&self, lambda_t: f64, lambda_c: f64) -> f64 {
        let p = &self.p;
        lambda_t * (p.sigma_tt * lambda_t + p.sigma_tc * lambda_c)
            + p.sigma_cc * lambda_c * lambda_c
    }

    /// `(1 − D_η)² Q` of `state` ([`crate::PairLaw::hardening_energy`]).
    pub(crate) fn stored_hardening(&self, state: &PairState) -> f64 {
        if !E::PLASTICITY {
            return 0.0;
        }
        let a = state.one_minus_d_eta;
        a * a * self.plastic_hardening(state.lambda_t, state.lambda_c)
    }

    /// The dissipation of the step `old → new` at `(u_η, u_τ²)`
    /// ([`crate::PairLaw::dissipation`]).
    pub(crate) fn step_dissipation(
        &self,
        old: &PairState,
        new: &PairState,
        u_eta: f64,
        u_tau_sq: f64,
    ) -> f64 {
        let p = &self.p;
        let a = new.one_minus_d_eta;
        let mut dissipated = 0.0;
        if E::PLASTICITY {
            let (dlc, dlt) = (new.lambda_c - old.lambda_c, new.lambda_t - old.lambda_t);
            if dlc != 0.0 || dlt != 0.0 {
                dissipated += a * a * (p.sigma_c * dlc + p.sigma_t * dlt);
            }
        }
        if E::NORMAL_DAMAGE && new.tan_d_eta != old.tan_d_eta {
            // ΔD_η = (2/π)(atan y − atan y_old) by the subtraction theorem of atan: no
            // cancellation as D_η → 1, and exactly ≥ 0 whenever y ≥ y_old.
            let (y, y_old) = (new.tan_d_eta, old.tan_d_eta);
            let d_d_eta = FRAC_2_PI * ((y - y_old) / (1.0 + y * y_old)).atan();
            let n = self.normal_at(u_eta, new.lambda_t, new.lambda_c);
            let q = if E::PLASTICITY {
                self.plastic_hardening(new.lambda_t, new.lambda_c)
            } else {
                0.0
            };
            dissipated += (n.coef.psi::<false>(n.u_el) + 2.0 * a * q) * d_d_eta;
        }
        if E::TANGENTIAL_DAMAGE && new.kappa_tau != old.kappa_tau {
            // ΔD_τ = exp(−κ_old) − exp(−κ) = (1 − D_τ,old)(−expm1(−Δκ)), without cancellation.
            let d_d_tau = -old.one_minus_d_tau * (old.kappa_tau - new.kappa_tau).exp_m1();
            dissipated += 0.5 * p.k_tau * u_tau_sq * d_d_tau;
        }
        dissipated
    }
}
