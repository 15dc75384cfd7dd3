//! Tangential plasticity: Coulomb friction at the contact, with dilatancy (docs/model.md §11,
//! beyond the paper).
//!
//! [`Sliding`] wraps the normal law [`GmaLaw`] and adds, per direction, the tangential slip
//! `u_τᵖ` (two components in the direction's tangent basis; one in the plane) and the
//! accumulated slip length `γ = Σ|Δu_τᵖ|`. The tangential force is
//! `T = (1 − D_τ) k_τ (u_τ − u_τᵖ)`, bounded by `|T| ≤ μ N_c + c` with `N_c = max(−N, 0)`
//! the compressive part of the normal force; the slip is along `T` (a radial return in the
//! tangent plane), and dilatancy opens the contact by `tan ψ` per unit slip: the normal
//! problem of docs/model.md §3 is solved, unchanged, at the shifted normal displacement
//! `u_η − tan ψ · γ`. Tangential damage stays driven by the total `u_τ` (§11).
//!
//! The slip increment `Δλ = |Δu_τᵖ|` is the root of `k̃(Δλ)(r − Δλ) − μ N_c(Δλ) − c` on
//! `[0, r]`, `r = |u_τ − u_τᵖ_old|`: closed form without dilatancy (the normal problem does not
//! depend on the slip then), otherwise the bracketed Newton iteration of the other solves,
//! each evaluation the whole normal update (damage and plasticity) from the converged state.

use serde::{Deserialize, Serialize};

use crate::step::{Step, TOL};
use crate::{
    ConsistentTangent, Effects, Full, GmaLaw, KernelPath, KktReport, KktTriple, LawError, PairLaw,
    PairResponse, PairState, Params,
};

/// The converged state of one direction with tangential plasticity: the normal law's state
/// and the slip (72 bytes; the laws without sliding keep their 48-byte [`PairState`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SlidingState {
    /// The state of the normal law and of the damage.
    pub pair: PairState,
    /// The tangential slip `u_τᵖ` (m), components in the direction's tangent basis (the
    /// second is zero in the plane).
    pub slip: [f64; 2],
    /// The accumulated slip length `γ = Σ|Δu_τᵖ|` (m); the dilatant opening is `tan ψ · γ`.
    pub slip_length: f64,
}

impl Default for SlidingState {
    fn default() -> Self {
        Self::VIRGIN
    }
}

impl SlidingState {
    /// The undamaged, unyielded state without slip.
    pub const VIRGIN: Self = Self { pair: PairState::VIRGIN, slip: [0.0; 2], slip_length: 0.0 };

    /// Whether every variable is finite.
    pub fn is_finite(&self) -> bool {
        self.pair.is_finite()
            && self.slip.iter().all(|s| s.is_finite())
            && self.slip_length.is_finite()
    }
}

/// The grain-pair law with tangential plasticity over the normal law with the effects `E`.
#[derive(Debug, Clone)]
pub struct Sliding<E: Effects = Full> {
    law: GmaLaw<E>,
}

/// The KKT audit of one update of [`Sliding`]: the normal law's report at the shifted normal
/// displacement, the Coulomb triple and the flow rule's residual.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SlipKkt {
    /// [`GmaLaw::kkt`] of the normal state at `u_η − tan ψ γ`.
    pub normal: KktReport,
    /// `φ = (|T| − μ N_c − c)/(k_c L)`, `Δ = Δγ / L`.
    pub slip: KktTriple,
    /// `|Δu_τᵖ − Δγ T/|T|| / L`: the slip is along `T` and as long as `Δγ` (zero where
    /// nothing slips).
    pub flow: f64,
}

impl SlipKkt {
    /// The largest violation over every condition.
    pub fn worst(&self) -> f64 {
        self.normal.worst().max(self.slip.violation()).max(self.flow)
    }
}

impl<E: Effects> Sliding<E> {
    /// The law with validated parameters.
    ///
    /// # Errors
    /// [`LawError::InvalidParameter`] from [`Params::validate`].
    pub fn new(p: Params) -> Result<Self, LawError> {
        Ok(Self { law: GmaLaw::new(p)? })
    }

    /// The same law with another iteration cap per scalar solve (at least 1).
    pub fn with_max_iterations(self, max_iterations: usize) -> Self {
        Self { law: self.law.with_max_iterations(max_iterations) }
    }

    /// The same law running the compiled copy `path` of the normal update
    /// ([`GmaLaw::with_kernel_path`]).
    pub fn with_kernel_path(self, path: KernelPath) -> Self {
        Self { law: self.law.with_kernel_path(path) }
    }

    /// The normal law it wraps.
    pub fn normal_law(&self) -> &GmaLaw<E> {
        &self.law
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.law.p
    }

    /// The Coulomb bound `μ N_c + c` of the normal force `N` (`N_c = max(−N, 0)`).
    #[inline]
    pub fn friction_bound(&self, normal_force: f64) -> f64 {
        self.law.p.mu * (-normal_force).max(0.0) + self.law.p.c_tau
    }

    /// The normal displacement the normal law sees, `u_η − tan ψ · γ`.
    #[inline]
    pub fn shifted(&self, u_eta: f64, slip_length: f64) -> f64 {
        if self.law.p.psi == 0.0 { u_eta } else { u_eta - self.law.p.psi * slip_length }
    }

    /// The response with the elastic tangential energy `½(1 − D_τ)k_τ|u_τ − u_τᵖ|²` in place
    /// of the normal law's `½(1 − D_τ)k_τ u_τ²`.
    #[inline]
    fn with_elastic_energy(r: PairResponse, u_tau_sq: f64, e: [f64; 2]) -> PairResponse {
        let k = r.tangential_stiffness;
        let elastic = e[0] * e[0] + e[1] * e[1];
        PairResponse { energy: (r.energy - 0.5 * k * u_tau_sq) + 0.5 * k * elastic, ..r }
    }

    /// One step of the sliding law from `old` to `(u_η, u_τ², u_tau)`.
    ///
    /// # Errors
    /// A non-finite input, or a solve that does not converge.
    pub fn update_sliding(
        &self,
        old: &SlidingState,
        u_eta: f64,
        u_tau_sq: f64,
        u_tau: [f64; 2],
    ) -> Result<(SlidingState, PairResponse), LawError> {
        for (name, value) in [("u_tau_1", u_tau[0]), ("u_tau_2", u_tau[1])] {
            if !value.is_finite() {
                return Err(LawError::NonFiniteInput { name, value });
            }
        }
        let e = [u_tau[0] - old.slip[0], u_tau[1] - old.slip[1]];
        let r = e[0].hypot(e[1]);
        // The stick trial: the normal update at the old slip.
        let (pair, response) =
            self.law.update(&old.pair, self.shifted(u_eta, old.slip_length), u_tau_sq)?;
        let kt = response.tangential_stiffness;
        let excess = kt * r - self.friction_bound(response.normal_force);
        if excess <= TOL * self.law.force_scale {
            let new = SlidingState { pair, ..*old };
            return Ok((new, Self::with_elastic_energy(response, u_tau_sq, e)));
        }
        let (dlam, pair, response) = if self.law.p.psi == 0.0 {
            // The normal problem does not depend on the slip: the closed form.
            (r - self.friction_bound(response.normal_force) / kt, pair, response)
        } else {
            self.slip_root(old, u_eta, u_tau_sq, r, excess)?
        };
        let dlam = dlam.clamp(0.0, r);
        let f = dlam / r;
        let slip = [old.slip[0] + f * e[0], old.slip[1] + f * e[1]];
        let new = SlidingState { pair, slip, slip_length: old.slip_length + dlam };
        let e_new = [u_tau[0] - slip[0], u_tau[1] - slip[1]];
        Ok((new, Self::with_elastic_energy(response, u_tau_sq, e_new)))
    }

    /// The slip increment with dilatancy: the root of
    /// `g(Δλ) = k̃(Δλ)(r − Δλ) − μ N_c(Δλ) − c` in `[0, r]` (`g(0) = excess > 0`,
    /// `g(r) = −μ N_c − c ≤ 0`), each evaluation the normal update at `u_η − tan ψ(γ + Δλ)`
    /// with its consistent tangent for the derivative.
    fn slip_root(
        &self,
        old: &SlidingState,
        u_eta: f64,
        u_tau_sq: f64,
        r: f64,
        excess: f64,
    ) -> Result<(f64, PairState, PairResponse), LawError> {
        let (mu, psi) = (self.law.p.mu, self.law.p.psi);
        let g = |x: f64| -> Result<(f64, f64), LawError> {
            let eta = self.shifted(u_eta, old.slip_length + x);
            let (pair, resp) = self.law.update(&old.pair, eta, u_tau_sq)?;
            let d = self.law.tangent(&old.pair, &pair, eta, u_tau_sq);
            let kt = resp.tangential_stiffness;
            let rho = r - x;
            let chi = if resp.normal_force < 0.0 { 1.0 } else { 0.0 };
            let value = kt * rho - self.friction_bound(resp.normal_force);
            let slope = -kt - psi * rho * d.dkt_du_eta - mu * chi * psi * d.dn_du_eta;
            Ok((value, slope))
        };
        let step = Step { old: &old.pair, u_eta, u_tau_sq };
        let root = self.law.root(g, 0.0, excess, r, self.law.force_scale, "slip", &step)?;
        let eta = self.shifted(u_eta, old.slip_length + root.x);
        let (pair, response) = self.law.update(&old.pair, eta, u_tau_sq)?;
        Ok((root.x, pair, response))
    }

    /// The response of `state` at `(u_η, u_τ², u_tau)`, without any update.
    pub fn response_sliding(
        &self,
        state: &SlidingState,
        u_eta: f64,
        u_tau_sq: f64,
        u_tau: [f64; 2],
    ) -> PairResponse {
        let r = self.law.response(&state.pair, self.shifted(u_eta, state.slip_length), u_tau_sq);
        let e = [u_tau[0] - state.slip[0], u_tau[1] - state.slip[1]];
        Self::with_elastic_energy(r, u_tau_sq, e)
    }

    /// The energy the update `old → new` dissipated (docs/model.md §11, "Dissipation"): the
    /// normal law's, with the tangential damage's force `½ k_τ |u_τ − u_τᵖ|²` of the elastic
    /// tangential displacement, plus the slip's `((μ − tan ψ) N_c + c + tan ψ N_t) Δγ`
    /// (`N_t = max(N, 0)`), every factor at the end of the step and `≥ 0`.
    pub fn dissipation_sliding(
        &self,
        old: &SlidingState,
        new: &SlidingState,
        u_eta: f64,
        u_tau: [f64; 2],
    ) -> f64 {
        let p = &self.law.p;
        let eta = self.shifted(u_eta, new.slip_length);
        let e = [u_tau[0] - new.slip[0], u_tau[1] - new.slip[1]];
        // The normal law's dissipation reads u_τ² only in the tangential damage's force.
        let elastic = e[0] * e[0] + e[1] * e[1];
        let mut dissipated = self.law.dissipation(&old.pair, &new.pair, eta, elastic);
        let dgamma = new.slip_length - old.slip_length;
        if dgamma != 0.0 {
            let n = self.law.response(&new.pair, eta, elastic).normal_force;
            let (n_c, n_t) = ((-n).max(0.0), n.max(0.0));
            dissipated += ((p.mu - p.psi) * n_c + p.c_tau + p.psi * n_t) * dgamma;
        }
        dissipated
    }

    /// The KKT audit of an update from `old` to `new` at `(u_η, u_τ², u_tau)`, by the law's
    /// own residuals (`tests/kkt.rs` checks them against the transcription of §11).
    pub fn kkt_sliding(
        &self,
        old: &SlidingState,
        new: &SlidingState,
        u_eta: f64,
        u_tau_sq: f64,
        u_tau: [f64; 2],
    ) -> SlipKkt {
        let (l, force) = (self.law.p.l, self.law.force_scale);
        let eta = self.shifted(u_eta, new.slip_length);
        let normal = self.law.kkt(&old.pair, &new.pair, eta, u_tau_sq);
        let r = self.response_sliding(new, u_eta, u_tau_sq, u_tau);
        let t = self.tangential_force(new, &r, u_tau);
        let norm = t[0].hypot(t[1]);
        let dgamma = new.slip_length - old.slip_length;
        let slip = KktTriple {
            phi: (norm - self.friction_bound(r.normal_force)) / force,
            delta: dgamma / l,
        };
        let ds = [new.slip[0] - old.slip[0], new.slip[1] - old.slip[1]];
        let dir = if norm > 0.0 { [t[0] / norm, t[1] / norm] } else { [0.0; 2] };
        let flow = if dgamma == 0.0 && ds == [0.0; 2] {
            0.0
        } else if norm > TOL * force {
            (ds[0] - dgamma * dir[0]).hypot(ds[1] - dgamma * dir[1]) / l
        } else {
            // T = 0 (no friction bound): any direction of slip is along T; only its length
            // must be Δγ.
            (ds[0].hypot(ds[1]) - dgamma).abs() / l
        };
        SlipKkt { normal, slip, flow }
    }
}

impl<E: Effects> PairLaw for Sliding<E> {
    type State = SlidingState;
    type Error = LawError;

    const SLIDING: bool = true;

    fn pair_length(&self) -> f64 {
        self.law.p.l
    }

    /// The update with the tangential displacement `(√u_τ², 0)` in the tangent basis: a
    /// law with sliding is driven through [`PairLaw::update_tangential`], which knows its
    /// direction.
    fn update(
        &self,
        old: &SlidingState,
        u_eta: f64,
        u_tau_sq: f64,
    ) -> Result<(SlidingState, PairResponse), LawError> {
        if !(0.0..f64::INFINITY).contains(&u_tau_sq) {
            return Err(LawError::NonFiniteInput { name: "u_tau^2", value: u_tau_sq });
        }
        self.update_sliding(old, u_eta, u_tau_sq, [u_tau_sq.sqrt(), 0.0])
    }

    fn response(&self, state: &SlidingState, u_eta: f64, u_tau_sq: f64) -> PairResponse {
        self.response_sliding(state, u_eta, u_tau_sq, [u_tau_sq.max(0.0).sqrt(), 0.0])
    }

    fn dissipation(
        &self,
        old: &SlidingState,
        new: &SlidingState,
        u_eta: f64,
        u_tau_sq: f64,
    ) -> f64 {
        self.dissipation_sliding(old, new, u_eta, [u_tau_sq.max(0.0).sqrt(), 0.0])
    }

    fn hardening_energy(&self, state: &SlidingState) -> f64 {
        self.law.hardening_energy(&state.pair)
    }

    #[inline]
    fn update_tangential(
        &self,
        old: &SlidingState,
        u_eta: f64,
        u_tau_sq: f64,
        u_tau: [f64; 2],
    ) -> Result<(SlidingState, PairResponse), LawError> {
        self.update_sliding(old, u_eta, u_tau_sq, u_tau)
    }

    #[inline]
    fn tangential_force(
        &self,
        state: &SlidingState,
        response: &PairResponse,
        u_tau: [f64; 2],
    ) -> [f64; 2] {
        let k = response.tangential_stiffness;
        [k * (u_tau[0] - state.slip[0]), k * (u_tau[1] - state.slip[1])]
    }

    fn response_tangential(
        &self,
        state: &SlidingState,
        u_eta: f64,
        u_tau_sq: f64,
        u_tau: [f64; 2],
    ) -> PairResponse {
        self.response_sliding(state, u_eta, u_tau_sq, u_tau)
    }

    fn dissipation_tangential(
        &self,
        old: &SlidingState,
        new: &SlidingState,
        u_eta: f64,
        _u_tau_sq: f64,
        u_tau: [f64; 2],
    ) -> f64 {
        self.dissipation_sliding(old, new, u_eta, u_tau)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Specimen;

    #[test]
    fn the_state_of_a_law_without_sliding_stays_48_bytes() {
        assert_eq!(std::mem::size_of::<PairState>(), 48);
        assert_eq!(std::mem::size_of::<SlidingState>(), 72);
    }

    #[test]
    fn a_frictionless_contact_carries_no_tangential_force() {
        let mut p = Specimen::Toyoura.params();
        p.mu = 0.0;
        let law = Sliding::<Full>::new(p).unwrap();
        let (new, r) =
            law.update_sliding(&SlidingState::VIRGIN, -1e-4, 1e-10, [1e-5, 0.0]).unwrap();
        let t = law.tangential_force(&new, &r, [1e-5, 0.0]);
        assert!(t[0].abs() <= 1e-13 * p.k_c * p.l, "{t:?}");
        assert!((new.slip_length - 1e-5).abs() <= 1e-20);
    }
}
