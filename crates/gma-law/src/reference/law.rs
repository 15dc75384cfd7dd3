//! The damage-elasto-plastic grain-pair law [`GmaLaw`] and its per-direction update
//! (paper Eqns. 16–23, 31–57; docs/model.md §2–3).
//!
//! # The update
//! Given the last converged state and the new pair displacements `(u_η, u_τ²)`, the update
//! finds the new `D_η`, `λ_t`, `λ_c`, `D_τ` satisfying the four rows of the KKT table
//! ([`super::residuals`]) against the converged state:
//!
//! 1. *The trial state* — the converged variables at the new displacement — says which
//!    thresholds are exceeded; if none is, the step is elastic.
//! 2. *Damage and plasticity together.* If damage grows already at the trial state, damage
//!    and the plastic variable the trial state activates are solved at once by the coupled
//!    Newton iteration ([`super::coupled`]).
//! 3. *Otherwise, or if that iteration gives up*, plasticity is solved at the old damage
//!    ([`super::plastic`]); if the damage threshold is then exceeded, damage is solved with
//!    plasticity re-solved at each damage ([`super::damage`]).
//! 4. *Tangential damage* has the closed form `κ = max(κ_old, u_τ / B_τ(u_el))`,
//!    `1 − D_τ = exp(−κ)`, and does not feed back into the normal problem.
//!
//! `k_η(u_el)`, `k_ηη`, `B_η`, `B_τ` are frozen coefficients in the force and the energy (as
//! the paper's Eqns. 27–30 and 47 use them) but the residuals are functions of `u_el` through
//! them, so the Newton derivatives include their variation ([`super::coefficients`]).

use std::marker::PhantomData;

use super::coefficients::Frozen;
use super::plastic::PlasticBranch;
use super::residuals::{PlasticThresholds, tangential_damage_history};
use super::roots::{Root, RootFailure, Settings, decreasing_root, decreasing_root_from};
use super::{Effects, Full, LawError, PairLaw, PairResponse, PairState, Params};

/// Residuals are iterated down to this fraction of their scale (`k_c L` for forces,
/// `k_c L²` for energies).
pub(crate) const TOL: f64 = 1e-13;
/// A residual that cannot be reduced further (its bracket is two adjacent floats) is
/// accepted up to this fraction of its scale: the 1e-10 of docs/model.md §3.
const ACCEPT: f64 = 1e-10;
/// The default iteration cap of one scalar solve.
pub const DEFAULT_MAX_ITERATIONS: usize = 100;

/// The grain-pair law with the effects `E` (all of them by default).
#[derive(Debug, Clone)]
pub struct GmaLaw<E: Effects = Full> {
    /// The validated parameters.
    pub(crate) p: Params,
    /// `k_nn / L²`, or zero without Duffing stiffening.
    pub(crate) knn_over_l2: f64,
    /// `k_c L`, the scale of forces.
    pub(crate) force_scale: f64,
    /// `k_c L²`, the scale of energies.
    pub(crate) energy_scale: f64,
    /// The iteration cap of one scalar solve.
    pub(crate) max_iterations: usize,
    effects: PhantomData<E>,
}

/// What every solve of one update needs to know about the step, for its iteration and for the
/// error it may report: the converged state it starts from and the new displacements.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Step<'a> {
    /// The converged state.
    pub(crate) old: &'a PairState,
    /// The new normal displacement `u_η` (m).
    pub(crate) u_eta: f64,
    /// The new squared tangential displacement `u_τ²` (m²).
    pub(crate) u_tau_sq: f64,
}

impl<E: Effects> GmaLaw<E> {
    /// The law with validated parameters.
    ///
    /// # Errors
    /// [`LawError::InvalidParameter`] from [`Params::validate`].
    pub fn new(p: Params) -> Result<Self, LawError> {
        p.validate()?;
        Ok(Self {
            p,
            knn_over_l2: if E::DUFFING { p.k_nn / (p.l * p.l) } else { 0.0 },
            force_scale: p.k_c * p.l,
            energy_scale: p.k_c * p.l * p.l,
            max_iterations: DEFAULT_MAX_ITERATIONS,
            effects: PhantomData,
        })
    }

    /// The same law with another iteration cap per scalar solve (at least 1). A small cap is
    /// how the failure path of the solvers is tested.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations.max(1);
        self
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.p
    }

    fn settings(&self, scale: f64) -> Settings {
        Settings { tol: TOL * scale, accept: ACCEPT * scale, max_iterations: self.max_iterations }
    }

    fn not_converged(
        &self,
        variable: &'static str,
        fail: RootFailure,
        scale: f64,
        step: &Step,
    ) -> LawError {
        LawError::KktNotConverged {
            variable,
            reason: fail.reason,
            iterations: fail.iterations,
            residual: fail.residual / scale,
            u_eta: step.u_eta,
            u_tau: step.u_tau_sq.sqrt(),
            state: *step.old,
        }
    }

    /// Runs the bracketed Newton iteration from 0, where the residual and its derivative
    /// are `start`, and turns a failure into a [`LawError`].
    pub(crate) fn root_from<F>(
        &self,
        g: F,
        start: (f64, f64),
        hi: f64,
        scale: f64,
        variable: &'static str,
        step: &Step,
    ) -> Result<Root, LawError>
    where
        F: FnMut(f64) -> Result<(f64, f64), LawError>,
    {
        decreasing_root_from(g, 0.0, start, hi, self.settings(scale))?
            .map_err(|fail| self.not_converged(variable, fail, scale, step))
    }

    /// Runs the bracketed iteration from `lo`, where the residual is `g_lo > 0`, and turns a
    /// failure into a [`LawError`].
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn root<F>(
        &self,
        g: F,
        lo: f64,
        g_lo: f64,
        hi: f64,
        scale: f64,
        variable: &'static str,
        step: &Step,
    ) -> Result<Root, LawError>
    where
        F: FnMut(f64) -> Result<(f64, f64), LawError>,
    {
        decreasing_root(g, lo, g_lo, hi, self.settings(scale))?
            .map_err(|fail| self.not_converged(variable, fail, scale, step))
    }

    /// The response of a direction in state `st` at elastic normal displacement `u`.
    #[inline]
    fn respond(&self, st: &PairState, c: &Frozen, u: f64, u_tau_sq: f64) -> PairResponse {
        let tangential_stiffness = st.one_minus_d_tau * self.p.k_tau;
        PairResponse {
            normal_force: st.one_minus_d_eta * c.force(u),
            tangential_stiffness,
            energy: st.one_minus_d_eta * c.psi(u) + 0.5 * tangential_stiffness * u_tau_sq,
            u_el: u,
        }
    }
}

impl<E: Effects> PairLaw for GmaLaw<E> {
    type State = PairState;
    type Error = LawError;

    fn pair_length(&self) -> f64 {
        self.p.l
    }

    fn update(
        &self,
        old: &PairState,
        u_eta: f64,
        u_tau_sq: f64,
    ) -> Result<(PairState, PairResponse), LawError> {
        if !u_eta.is_finite() {
            return Err(LawError::NonFiniteInput { name: "u_eta", value: u_eta });
        }
        if !(u_tau_sq.is_finite() && u_tau_sq >= 0.0) {
            return Err(LawError::NonFiniteInput { name: "u_tau^2", value: u_tau_sq });
        }
        let step = Step { old, u_eta, u_tau_sq };
        let mut new = *old;
        // The trial state: the converged variables at the new displacement (the only
        // library `atan` of an update that stays close to it).
        let trial = self.normal_at(u_eta, old.lambda_t, old.lambda_c);
        let a0 = old.one_minus_d_eta;
        let tol = TOL * self.force_scale;
        let at_trial = if E::PLASTICITY {
            self.plastic_thresholds(a0, &trial)
        } else {
            PlasticThresholds::NEVER
        };
        let damage = if E::NORMAL_DAMAGE { self.damage_exceeded(old, &trial) } else { None };
        let (c, t) = (at_trial.c > tol, at_trial.t > tol);
        // Damage grows already at the trial state: damage and the plastic variable the trial
        // state activates are solved together at once, with the general path below as the
        // fallback.
        let direct = match damage {
            Some(residual) if !(c && t) => {
                let branch = if c {
                    Some(PlasticBranch::Compression)
                } else if t {
                    Some(PlasticBranch::Tension)
                } else {
                    None
                };
                self.damage_coupled(old, u_eta, &trial, branch, 0.0, residual)
            }
            _ => None,
        };
        let n = if !c && !t && damage.is_none() {
            // No threshold is exceeded: the step is elastic.
            trial
        } else if let Some((y, a, solved)) = direct {
            new.tan_d_eta = y;
            new.one_minus_d_eta = a;
            solved
        } else {
            // The general path: plasticity at the old damage decides whether damage grows.
            let mut n = if c || t { self.plastic_from(a0, &trial, &step)? } else { trial };
            let residual =
                if E::NORMAL_DAMAGE && (c || t) { self.damage_exceeded(old, &n) } else { damage };
            if let Some(residual) = residual {
                let (y, a, solved) = self.damage(&step, &trial, n, residual)?;
                new.tan_d_eta = y;
                new.one_minus_d_eta = a;
                n = solved;
            }
            n
        };
        new.lambda_t = n.lambda_t;
        new.lambda_c = n.lambda_c;
        // κ can grow only if u_τ² exceeds (κ_old B_τ)² (up to rounding, hence the margin):
        // the square root and the division are skipped otherwise.
        let b_tau = n.coef.b_tau;
        let reach = old.kappa_tau * b_tau;
        if E::TANGENTIAL_DAMAGE && u_tau_sq > reach * reach * (1.0 - 1e-12) {
            let kappa = tangential_damage_history(u_tau_sq, b_tau);
            if kappa > old.kappa_tau {
                new.kappa_tau = kappa;
                new.one_minus_d_tau = (-kappa).exp();
            }
        }
        Ok((new, self.respond(&new, &n.coef, n.u_el, u_tau_sq)))
    }

    fn response(&self, st: &PairState, u_eta: f64, u_tau_sq: f64) -> PairResponse {
        let n = self.normal_at(u_eta, st.lambda_t, st.lambda_c);
        self.respond(st, &n.coef, n.u_el, u_tau_sq)
    }
}
