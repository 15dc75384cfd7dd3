//! The damage-elasto-plastic grain-pair law and its per-direction KKT update
//! (paper Eqns. 16–23, 31–57; `MODEL.md` §2–3).
//!
//! # The update
//! Given the last converged state and the new pair displacements `(u_η, u_τ²)`, the update
//! finds the new `D_η`, `λ_t`, `λ_c`, `D_τ` satisfying the four KKT triples against the
//! converged state:
//!
//! 1. *Plasticity at fixed damage.* With `a = 1 − D_η` fixed, each plastic residual is strictly
//!    decreasing in its own increment (the undamaged force `f` is increasing), so the trial
//!    state tells which variable is active and that variable has one root in the explicit
//!    bracket `[0, φ(0) / (2aσ)]`. The sign of `u_el` is never used to choose the branch:
//!    with `σ_tc < 0` the tension threshold falls once `λ_c > 0`, and `λ_t` grows during
//!    unloading while the contact is still in compression. If the solution of one variable
//!    leaves the other's threshold violated (possible only when `σ_tc < −2σ_tt` or
//!    `σ_tc < −2σ_cc`), both are solved together by a nested monotone iteration, whose outer
//!    residual is strictly decreasing because the plastic potential is strictly convex
//!    (checked by [`crate::Params::validate`]).
//! 2. *Normal damage.* The damage residual is solved in `y = tan(πD/2) ∈ [y_old, ∞)`, each
//!    evaluation re-solving step 1 from the converged plastic variables. The residual is
//!    multiplied by `cos²(πD/2) = 1/(1 + y²)`, an equivalent threshold (same sign, same
//!    zeros) that stays bounded as `D → 1`, where `tan²` would swamp the other terms.
//!    A bracketed Newton iteration with the exact derivative (including the plastic
//!    sensitivity) converges in a few steps and cannot reach the spurious roots of `tan²`.
//! 3. *Tangential damage* has the closed form `κ = max(κ_old, u_τ / B_τ(u_el))`,
//!    `1 − D_τ = exp(−κ)`, and does not feed back into the normal problem.
//!
//! `k_η(u_el)`, `k_ηη`, `B_η`, `B_τ` are frozen coefficients in the force and the energy (as
//! the paper's Eqns. 27–30 and 47 use them) but the residuals are functions of `u_el` through
//! them, so the Newton derivatives include their variation.

use std::f64::consts::{FRAC_1_PI, FRAC_2_PI};
use std::marker::PhantomData;

use crate::roots::{Root, RootFailure, Settings, decreasing_root};
use crate::{Effects, Full, LawError, PairLaw, PairResponse, PairState, Params};

/// Residuals are iterated down to this fraction of their scale (`k_c L` for forces,
/// `k_c L²` for energies).
const TOL: f64 = 1e-13;
/// A residual that cannot be reduced further (its bracket is two adjacent floats) is
/// accepted up to this fraction of its scale: `MODEL.md` §3's 1e-10.
const ACCEPT: f64 = 1e-10;
/// The default iteration cap of one scalar solve.
pub const DEFAULT_MAX_ITERATIONS: usize = 100;

/// The grain-pair law with the effects `E` (all of them by default).
#[derive(Debug, Clone)]
pub struct GmaLaw<E: Effects = Full> {
    p: Params,
    /// `k_nn / L²`, or zero without Duffing stiffening.
    knn_over_l2: f64,
    /// `k_c L`, the scale of forces.
    force_scale: f64,
    /// `k_c L²`, the scale of energies.
    energy_scale: f64,
    max_iterations: usize,
    effects: PhantomData<E>,
}

/// The frozen coefficients at one `u_el`, with their derivatives in `u_el`.
#[derive(Debug, Clone, Copy)]
struct Coef {
    /// `k_η(u_el)` (Eqn. 21).
    k: f64,
    /// `dk_η/du_el`.
    dk: f64,
    /// `k_ηη = k_nn k_η / L²` (Eqn. 22).
    kk: f64,
    /// `dk_ηη/du_el`.
    dkk: f64,
    /// `B_η(u_el)` (Eqn. 35).
    b_eta: f64,
    /// `dB_η/du_el`.
    db_eta: f64,
    /// `B_τ(u_el)` (Eqn. 36).
    b_tau: f64,
}

impl Coef {
    /// The undamaged normal force `f(u) = k_η u + k_ηη u³`.
    #[inline]
    fn force(&self, u: f64) -> f64 {
        u * (self.k + self.kk * u * u)
    }

    /// `df/du`, including the variation of the frozen coefficients.
    #[inline]
    fn dforce(&self, u: f64) -> f64 {
        let u2 = u * u;
        self.k + 3.0 * self.kk * u2 + u * (self.dk + self.dkk * u2)
    }

    /// The undamaged normal energy `ψ(u) = ½ k_η u² + ¼ k_ηη u⁴`.
    #[inline]
    fn psi(&self, u: f64) -> f64 {
        let u2 = u * u;
        u2 * (0.5 * self.k + 0.25 * self.kk * u2)
    }

    /// `dψ/du`, including the variation of the frozen coefficients.
    #[inline]
    fn dpsi(&self, u: f64) -> f64 {
        let u2 = u * u;
        self.force(u) + u2 * (0.5 * self.dk + 0.25 * self.dkk * u2)
    }
}

/// The solution of the plastic problem at fixed damage.
#[derive(Debug, Clone, Copy)]
struct Normal {
    u_el: f64,
    lambda_t: f64,
    lambda_c: f64,
    coef: Coef,
    active_t: bool,
    active_c: bool,
}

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
    /// how the failure path of the solvers above is tested.
    pub fn with_max_iterations(mut self, max_iterations: usize) -> Self {
        self.max_iterations = max_iterations.max(1);
        self
    }

    /// The parameters.
    pub fn params(&self) -> &Params {
        &self.p
    }

    /// The frozen coefficients at `u` (one `atan`, or none without the switch).
    #[inline]
    fn coef(&self, u: f64) -> Coef {
        let p = &self.p;
        let (k, dk, b_eta, db_eta, b_tau) = if E::TENSION_COMPRESSION {
            let h = 0.5 + FRAC_1_PI * (u / p.alpha).atan();
            let dh = FRAC_1_PI * p.alpha / (p.alpha * p.alpha + u * u);
            (
                p.k_c + (p.k_t - p.k_c) * h,
                (p.k_t - p.k_c) * dh,
                p.b_c + (p.b_t - p.b_c) * h,
                (p.b_t - p.b_c) * dh,
                p.b_tau0 * (p.alpha1 + (1.0 - p.alpha1) * h),
            )
        } else {
            (p.k_c, 0.0, p.b_c, 0.0, p.alpha1 * p.b_tau0)
        };
        Coef { k, dk, kk: self.knn_over_l2 * k, dkk: self.knn_over_l2 * dk, b_eta, db_eta, b_tau }
    }

    fn settings(&self, scale: f64) -> Settings {
        Settings { tol: TOL * scale, accept: ACCEPT * scale, max_iterations: self.max_iterations }
    }

    /// `∂Φ/∂λ_c = σ_c + 2σ_cc λ_c + σ_tc λ_t`.
    #[inline]
    fn dphi_plastic_c(&self, lambda_t: f64, lambda_c: f64) -> f64 {
        self.p.sigma_c + 2.0 * self.p.sigma_cc * lambda_c + self.p.sigma_tc * lambda_t
    }

    /// `∂Φ/∂λ_t = σ_t + 2σ_tt λ_t + σ_tc λ_c`.
    #[inline]
    fn dphi_plastic_t(&self, lambda_t: f64, lambda_c: f64) -> f64 {
        self.p.sigma_t + 2.0 * self.p.sigma_tt * lambda_t + self.p.sigma_tc * lambda_c
    }

    /// The plastic dissipation potential `Φ` (without the `(1 − D)²` factor).
    #[inline]
    fn plastic_potential(&self, lambda_t: f64, lambda_c: f64) -> f64 {
        let p = &self.p;
        lambda_t * (p.sigma_t + p.sigma_tt * lambda_t + p.sigma_tc * lambda_c)
            + lambda_c * (p.sigma_c + p.sigma_cc * lambda_c)
    }

    fn not_converged(
        &self,
        variable: &'static str,
        fail: RootFailure,
        scale: f64,
        u_eta: f64,
        u_tau_sq: f64,
        state: &PairState,
    ) -> LawError {
        LawError::KktNotConverged {
            variable,
            reason: fail.reason,
            iterations: fail.iterations,
            residual: fail.residual / scale,
            u_eta,
            u_tau: u_tau_sq.sqrt(),
            state: *state,
        }
    }

    fn normal_at(&self, u_eta: f64, lambda_t: f64, lambda_c: f64) -> Normal {
        let u_el = u_eta - lambda_t + lambda_c;
        Normal { u_el, lambda_t, lambda_c, coef: self.coef(u_el), active_t: false, active_c: false }
    }

    /// Solves plasticity at fixed `a = 1 − D_η` from the converged `old`.
    fn plastic(
        &self,
        a: f64,
        u_eta: f64,
        u_tau_sq: f64,
        old: &PairState,
    ) -> Result<Normal, LawError> {
        let trial = self.normal_at(u_eta, old.lambda_t, old.lambda_c);
        if !E::PLASTICITY {
            return Ok(trial);
        }
        let tol = TOL * self.force_scale;
        let f = trial.coef.force(trial.u_el);
        let phi_c = -f - a * self.dphi_plastic_c(old.lambda_t, old.lambda_c);
        let phi_t = f - a * self.dphi_plastic_t(old.lambda_t, old.lambda_c);
        if phi_c <= tol && phi_t <= tol {
            return Ok(trial);
        }
        let single = if phi_c > tol {
            let n = self.solve_c(a, u_eta, old.lambda_t, old.lambda_c, phi_c, u_tau_sq, old)?;
            let phi_t = n.coef.force(n.u_el) - a * self.dphi_plastic_t(n.lambda_t, n.lambda_c);
            (phi_t <= tol).then_some(n)
        } else {
            let n = self.solve_t(a, u_eta, old.lambda_t, old.lambda_c, phi_t, u_tau_sq, old)?;
            let phi_c = -n.coef.force(n.u_el) - a * self.dphi_plastic_c(n.lambda_t, n.lambda_c);
            (phi_c <= tol).then_some(n)
        };
        match single {
            Some(n) => Ok(n),
            None => self.solve_both(a, u_eta, u_tau_sq, old),
        }
    }

    /// Solves `φ_c = 0` for `λ_c ≥ lambda_c0` with `λ_t` held at `lambda_t`.
    #[allow(clippy::too_many_arguments)]
    fn solve_c(
        &self,
        a: f64,
        u_eta: f64,
        lambda_t: f64,
        lambda_c0: f64,
        phi0: f64,
        u_tau_sq: f64,
        old: &PairState,
    ) -> Result<Normal, LawError> {
        let hardening = 2.0 * a * self.p.sigma_cc;
        let g = |x: f64| -> Result<(f64, f64), LawError> {
            let n = self.normal_at(u_eta, lambda_t, lambda_c0 + x);
            let phi = -n.coef.force(n.u_el) - a * self.dphi_plastic_c(lambda_t, lambda_c0 + x);
            Ok((phi, -n.coef.dforce(n.u_el) - hardening))
        };
        // −f decreases in λ_c, so φ(x) ≤ φ(0) − 2aσ_cc x: the bracket end is explicit.
        let root = self.root(
            g,
            phi0,
            phi0 / hardening,
            self.force_scale,
            "lambda_c",
            u_eta,
            u_tau_sq,
            old,
        )?;
        let mut n = self.normal_at(u_eta, lambda_t, lambda_c0 + root.x);
        n.active_c = true;
        Ok(n)
    }

    /// Solves `φ_t = 0` for `λ_t ≥ lambda_t0` with `λ_c` held at `lambda_c`.
    #[allow(clippy::too_many_arguments)]
    fn solve_t(
        &self,
        a: f64,
        u_eta: f64,
        lambda_t0: f64,
        lambda_c: f64,
        phi0: f64,
        u_tau_sq: f64,
        old: &PairState,
    ) -> Result<Normal, LawError> {
        let hardening = 2.0 * a * self.p.sigma_tt;
        let g = |x: f64| -> Result<(f64, f64), LawError> {
            let n = self.normal_at(u_eta, lambda_t0 + x, lambda_c);
            let phi = n.coef.force(n.u_el) - a * self.dphi_plastic_t(lambda_t0 + x, lambda_c);
            Ok((phi, -n.coef.dforce(n.u_el) - hardening))
        };
        let root = self.root(
            g,
            phi0,
            phi0 / hardening,
            self.force_scale,
            "lambda_t",
            u_eta,
            u_tau_sq,
            old,
        )?;
        let mut n = self.normal_at(u_eta, lambda_t0 + root.x, lambda_c);
        n.active_t = true;
        Ok(n)
    }

    /// Both plastic variables: the outer residual `φ_c(Δλ_c, Δλ_t*(Δλ_c))`, with the inner
    /// `Δλ_t*` the solution of the tension problem at that `λ_c`, is strictly decreasing
    /// (its slope is the Schur complement of the negative definite plastic Jacobian).
    fn solve_both(
        &self,
        a: f64,
        u_eta: f64,
        u_tau_sq: f64,
        old: &PairState,
    ) -> Result<Normal, LawError> {
        let tol = TOL * self.force_scale;
        let inner = |x: f64| -> Result<Normal, LawError> {
            let lambda_c = old.lambda_c + x;
            let n = self.normal_at(u_eta, old.lambda_t, lambda_c);
            let phi_t = n.coef.force(n.u_el) - a * self.dphi_plastic_t(old.lambda_t, lambda_c);
            if phi_t > tol {
                self.solve_t(a, u_eta, old.lambda_t, lambda_c, phi_t, u_tau_sq, old)
            } else {
                Ok(n)
            }
        };
        let outer = |x: f64| -> Result<(f64, f64), LawError> {
            let n = inner(x)?;
            let fp = n.coef.dforce(n.u_el);
            let phi = -n.coef.force(n.u_el) - a * self.dphi_plastic_c(n.lambda_t, n.lambda_c);
            let j_cc = -fp - 2.0 * a * self.p.sigma_cc;
            let slope = if n.active_t {
                let j_ct = fp - a * self.p.sigma_tc;
                let j_tt = -fp - 2.0 * a * self.p.sigma_tt;
                j_cc - j_ct * j_ct / j_tt
            } else {
                j_cc
            };
            Ok((phi, slope))
        };
        let (phi0, _) = outer(0.0)?;
        if phi0 <= tol {
            return inner(0.0);
        }
        let hi = phi0 / (2.0 * a * self.p.sigma_cc);
        let root =
            self.root(outer, phi0, hi, self.force_scale, "lambda_c", u_eta, u_tau_sq, old)?;
        let mut n = inner(root.x)?;
        n.active_c = true;
        Ok(n)
    }

    /// Runs the bracketed iteration from 0 and turns a failure into a [`LawError`].
    #[allow(clippy::too_many_arguments)]
    fn root<F>(
        &self,
        g: F,
        g0: f64,
        hi: f64,
        scale: f64,
        variable: &'static str,
        u_eta: f64,
        u_tau_sq: f64,
        old: &PairState,
    ) -> Result<Root, LawError>
    where
        F: FnMut(f64) -> Result<(f64, f64), LawError>,
    {
        decreasing_root(g, 0.0, g0, hi, self.settings(scale))?
            .map_err(|fail| self.not_converged(variable, fail, scale, u_eta, u_tau_sq, old))
    }

    /// The damage residual `cos²(πD/2) φ_D` at `y` for the plastic solution `n`, and its
    /// derivative in `y` (MODEL.md §3, row `D_η`).
    fn damage_residual(&self, y: f64, a: f64, n: &Normal) -> (f64, f64) {
        let p = &self.p;
        let (u, c) = (n.u_el, &n.coef);
        let w = 1.0 / (1.0 + y * y);
        let da = -FRAC_2_PI * w;
        let phi_pl = self.plastic_potential(n.lambda_t, n.lambda_c);
        let e = c.psi(u) + 2.0 * a * phi_pl;
        let r = 0.5 * c.k * c.b_eta * c.b_eta;
        let residual = (e - r * y * y) * w;

        // Sensitivity of the plastic solution to a: J dλ = ∂Φ/∂λ · da.
        let (mut dlc, mut dlt) = (0.0, 0.0);
        let phi_c = self.dphi_plastic_c(n.lambda_t, n.lambda_c);
        let phi_t = self.dphi_plastic_t(n.lambda_t, n.lambda_c);
        if n.active_c || n.active_t {
            let fp = c.dforce(u);
            let j_cc = -fp - 2.0 * a * p.sigma_cc;
            let j_tt = -fp - 2.0 * a * p.sigma_tt;
            let j_ct = fp - a * p.sigma_tc;
            match (n.active_c, n.active_t) {
                (true, false) => dlc = phi_c * da / j_cc,
                (false, true) => dlt = phi_t * da / j_tt,
                _ => {
                    let det = j_cc * j_tt - j_ct * j_ct;
                    dlc = (phi_c * da * j_tt - j_ct * phi_t * da) / det;
                    dlt = (j_cc * phi_t * da - j_ct * phi_c * da) / det;
                }
            }
        }
        let du = dlc - dlt;
        let de = c.dpsi(u) * du + 2.0 * da * phi_pl + 2.0 * a * (phi_c * dlc + phi_t * dlt);
        let dr = 0.5 * (c.dk * c.b_eta * c.b_eta + 2.0 * c.k * c.b_eta * c.db_eta) * du;
        let derivative = (de - dr * y * y - 2.0 * r * y - 2.0 * y * w * (e - r * y * y)) * w;
        (residual, derivative)
    }

    /// Solves normal damage (with plasticity re-solved at each trial damage) from `old`,
    /// given the trial solution at the old damage. Returns `(y, 1 − D, normal solution)`.
    fn damage(
        &self,
        old: &PairState,
        u_eta: f64,
        u_tau_sq: f64,
        trial: Normal,
        residual0: f64,
    ) -> Result<(f64, f64, Normal), LawError> {
        let y0 = old.tan_d_eta;
        let one_minus_d = |y: f64| FRAC_2_PI * 1f64.atan2(y);
        // The root if neither the energy nor the plastic state moved with D: a good first
        // upper end, since both decrease as damage grows.
        let c = &trial.coef;
        let e0 = c.psi(trial.u_el)
            + 2.0 * old.one_minus_d_eta * self.plastic_potential(trial.lambda_t, trial.lambda_c);
        let r0 = 0.5 * c.k * c.b_eta * c.b_eta;
        // A NaN guess (e0/r0 undefined) or one at y0 by rounding falls back to a nudge.
        let guess = (e0 / r0).sqrt();
        let hi = if guess > y0 { guess } else { y0 + f64::EPSILON * y0.max(1.0) };
        let mut last = (f64::NAN, trial);
        let g = |y: f64| -> Result<(f64, f64), LawError> {
            let a = one_minus_d(y);
            let n = self.plastic(a, u_eta, u_tau_sq, old)?;
            last = (y, n);
            Ok(self.damage_residual(y, a, &n))
        };
        let root = decreasing_root(g, y0, residual0, hi, self.settings(self.energy_scale))?
            .map_err(|fail| {
                self.not_converged("d_eta", fail, self.energy_scale, u_eta, u_tau_sq, old)
            })?;
        let a = one_minus_d(root.x);
        let n = if last.0 == root.x { last.1 } else { self.plastic(a, u_eta, u_tau_sq, old)? };
        Ok((root.x, a, n))
    }

    /// The response of a direction in state `st` at elastic normal displacement `u`.
    #[inline]
    fn respond(&self, st: &PairState, c: &Coef, u: f64, u_tau_sq: f64) -> PairResponse {
        let tangential_stiffness = st.one_minus_d_tau * self.p.k_tau;
        PairResponse {
            normal_force: st.one_minus_d_eta * c.force(u),
            tangential_stiffness,
            energy: st.one_minus_d_eta * c.psi(u) + 0.5 * tangential_stiffness * u_tau_sq,
            u_el: u,
        }
    }

    /// The KKT residuals of an update from `old` to `new` at `(u_η, u_τ²)`, non-dimensional
    /// (see [`KktTriple`]). Used by tests and by anyone who wants to audit a result.
    pub fn kkt(&self, old: &PairState, new: &PairState, u_eta: f64, u_tau_sq: f64) -> KktReport {
        let p = &self.p;
        let n = self.normal_at(u_eta, new.lambda_t, new.lambda_c);
        let a = new.one_minus_d_eta;
        let f = n.coef.force(n.u_el);
        let plastic = E::PLASTICITY;
        let lambda_c = plastic.then(|| KktTriple {
            phi: (-f - a * self.dphi_plastic_c(new.lambda_t, new.lambda_c)) / self.force_scale,
            delta: (new.lambda_c - old.lambda_c) / p.l,
        });
        let lambda_t = plastic.then(|| KktTriple {
            phi: (f - a * self.dphi_plastic_t(new.lambda_t, new.lambda_c)) / self.force_scale,
            delta: (new.lambda_t - old.lambda_t) / p.l,
        });
        let d_eta = E::NORMAL_DAMAGE.then(|| KktTriple {
            phi: self.damage_residual(new.tan_d_eta, a, &n).0 / self.energy_scale,
            delta: new.d_eta() - old.d_eta(),
        });
        let d_tau = E::TANGENTIAL_DAMAGE.then(|| KktTriple {
            phi: -(-u_tau_sq.sqrt() / n.coef.b_tau).exp_m1() - new.d_tau(),
            delta: new.d_tau() - old.d_tau(),
        });
        KktReport { lambda_c, lambda_t, d_eta, d_tau }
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
        let mut new = *old;
        let mut n = self.plastic(old.one_minus_d_eta, u_eta, u_tau_sq, old)?;
        if E::NORMAL_DAMAGE {
            let (residual, _) = self.damage_residual(old.tan_d_eta, old.one_minus_d_eta, &n);
            if residual > TOL * self.energy_scale {
                let (y, a, solved) = self.damage(old, u_eta, u_tau_sq, n, residual)?;
                new.tan_d_eta = y;
                new.one_minus_d_eta = a;
                n = solved;
            }
        }
        new.lambda_t = n.lambda_t;
        new.lambda_c = n.lambda_c;
        if E::TANGENTIAL_DAMAGE {
            let kappa = u_tau_sq.sqrt() / n.coef.b_tau;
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
