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
//!    (checked by [`crate::Params::validate`]); its first bracket end is twice the Newton step,
//!    since the explicit end can lie orders of magnitude beyond the root with stiff springs.
//! 2. *Normal damage.* The damage residual is solved in `y = tan(πD/2) ∈ [y_old, ∞)`, each
//!    evaluation re-solving step 1 from the converged plastic variables. The residual is
//!    multiplied by `cos²(πD/2) = 1/(1 + y²)`, an equivalent threshold (same sign, same
//!    zeros) that stays bounded as `D → 1`, where `tan²` would swamp the other terms.
//!    A bracketed Newton iteration with the exact derivative (including the plastic
//!    sensitivity) converges in a few steps and cannot reach the spurious roots of `tan²`.
//!
//!    That nested solve is the safeguard. First, damage and the plastic variable active with
//!    it are solved by Newton's method on both residuals at once, from the trial state (or
//!    from the plastic solution at the old damage), and the result is kept only if it
//!    satisfies every KKT condition; both give the same state to the solver tolerance where
//!    the solution is unique (a test compares them on 8000 seeded steps per effect set). Within an update the frozen
//!    coefficients and `1 − D` of the iterates follow from the trial state's by the addition
//!    theorem of `atan`, so an update costs one library `atan` and one `atan2`
//!    (`docs/performance.md`).
//! 3. *Tangential damage* has the closed form `κ = max(κ_old, u_τ / B_τ(u_el))`,
//!    `1 − D_τ = exp(−κ)`, and does not feed back into the normal problem.
//!
//! `k_η(u_el)`, `k_ηη`, `B_η`, `B_τ` are frozen coefficients in the force and the energy (as
//! the paper's Eqns. 27–30 and 47 use them) but the residuals are functions of `u_el` through
//! them, so the Newton derivatives include their variation.

use std::f64::consts::{FRAC_1_PI, FRAC_2_PI};
use std::marker::PhantomData;

use crate::roots::{Root, RootFailure, Settings, decreasing_root, decreasing_root_from};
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
pub(crate) struct Coef {
    /// `k_η(u_el)` (Eqn. 21).
    pub(crate) k: f64,
    /// `dk_η/du_el`.
    pub(crate) dk: f64,
    /// `k_ηη = k_nn k_η / L²` (Eqn. 22).
    pub(crate) kk: f64,
    /// `dk_ηη/du_el`.
    pub(crate) dkk: f64,
    /// `B_η(u_el)` (Eqn. 35).
    pub(crate) b_eta: f64,
    /// `dB_η/du_el`.
    pub(crate) db_eta: f64,
    /// `B_τ(u_el)` (Eqn. 36).
    pub(crate) b_tau: f64,
    /// `dB_τ/du_el` (used by the consistent tangent only).
    pub(crate) db_tau: f64,
    /// The `u_el` these are the coefficients of.
    u: f64,
    /// `atan(u_el/α)` (zero without the switch): the reference for [`Coef`]s at nearby `u_el`.
    angle: f64,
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

/// Which plastic variable moves with damage in the coupled Newton iteration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Branch {
    /// Neither: damage alone, at fixed `u_el`.
    Elastic,
    /// `λ_c`.
    Compression,
    /// `λ_t`.
    Tension,
}

/// The residuals and Jacobian of the coupled damage–plasticity problem at one iterate.
#[derive(Debug, Clone, Copy)]
struct Coupled {
    /// The normal solution at the iterate.
    n: Normal,
    /// The compression threshold.
    phi_c: f64,
    /// The tension threshold.
    phi_t: f64,
    /// The threshold of the active plastic variable (zero without one).
    plastic: f64,
    /// Its derivative in the plastic increment (one without a plastic variable).
    plastic_x: f64,
    /// Its derivative in `y`.
    plastic_y: f64,
    /// The damage residual `cos²(πD/2) φ_D`.
    damage: f64,
    /// Its derivative in the plastic increment.
    damage_x: f64,
    /// Its derivative in `y`.
    damage_y: f64,
}

/// [`atan_small`] is used for arguments up to this size: there its series, cut after the
/// `z¹³` term, is exact to far below one rounding (the first omitted term is
/// `z¹⁵/15 ≤ 5.6e-23 z`).
const ATAN_SMALL_MAX: f64 = 1.0 / 32.0;

/// `atan z` for `|z| ≤ ATAN_SMALL_MAX` by its Taylor series, in Horner form.
#[inline]
fn atan_small(z: f64) -> f64 {
    let z2 = z * z;
    let tail = 1.0 / 11.0 - z2 * (1.0 / 13.0);
    let tail = 1.0 / 9.0 - z2 * tail;
    let tail = 1.0 / 7.0 - z2 * tail;
    let tail = 1.0 / 5.0 - z2 * tail;
    let tail = 1.0 / 3.0 - z2 * tail;
    z - z * z2 * tail
}

/// The most iterations of the coupled damage–plasticity Newton before the nested bracketed
/// solve takes over.
const COUPLED_MAX_ITERATIONS: usize = 12;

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
    pub(crate) fn coef(&self, u: f64) -> Coef {
        let angle = if E::TENSION_COMPRESSION { (u / self.p.alpha).atan() } else { 0.0 };
        self.coef_with_angle(u, angle)
    }

    /// The frozen coefficients at `u`, from those at a nearby `u_el` (`near`): the angle
    /// `atan(u/α)` follows from the addition theorem,
    /// `atan(u/α) = atan(u₀/α) + atan(α(u − u₀)/(α² + u u₀))` (exact while `α² + u u₀ > 0`),
    /// whose second term has a small argument within one update and is a short series
    /// ([`atan_small`]). Falls back to the library `atan` otherwise.
    #[inline]
    fn coef_near(&self, u: f64, near: &Coef) -> Coef {
        if !E::TENSION_COMPRESSION {
            return self.coef_with_angle(u, 0.0);
        }
        let alpha = self.p.alpha;
        let den = alpha * alpha + u * near.u;
        let z = alpha * (u - near.u) / den;
        let angle = if den > 0.0 && z.abs() <= ATAN_SMALL_MAX {
            near.angle + atan_small(z)
        } else {
            (u / alpha).atan()
        };
        self.coef_with_angle(u, angle)
    }

    /// The frozen coefficients at `u` with `angle = atan(u/α)` already known.
    #[inline]
    fn coef_with_angle(&self, u: f64, angle: f64) -> Coef {
        let p = &self.p;
        let (k, dk, b_eta, db_eta, b_tau, db_tau) = if E::TENSION_COMPRESSION {
            let h = 0.5 + FRAC_1_PI * angle;
            let dh = FRAC_1_PI * p.alpha / (p.alpha * p.alpha + u * u);
            (
                p.k_c + (p.k_t - p.k_c) * h,
                (p.k_t - p.k_c) * dh,
                p.b_c + (p.b_t - p.b_c) * h,
                (p.b_t - p.b_c) * dh,
                p.b_tau0 * (p.alpha1 + (1.0 - p.alpha1) * h),
                p.b_tau0 * (1.0 - p.alpha1) * dh,
            )
        } else {
            (p.k_c, 0.0, p.b_c, 0.0, p.alpha1 * p.b_tau0, 0.0)
        };
        Coef {
            k,
            dk,
            kk: self.knn_over_l2 * k,
            dkk: self.knn_over_l2 * dk,
            b_eta,
            db_eta,
            b_tau,
            db_tau,
            u,
            angle,
        }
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

    /// As [`Self::normal_at`], with the coefficients from those at a nearby `u_el`
    /// ([`Self::coef_near`]).
    #[inline]
    fn normal_near(&self, u_eta: f64, lambda_t: f64, lambda_c: f64, near: &Coef) -> Normal {
        let u_el = u_eta - lambda_t + lambda_c;
        let coef = self.coef_near(u_el, near);
        Normal { u_el, lambda_t, lambda_c, coef, active_t: false, active_c: false }
    }

    /// Solves plasticity at fixed `a = 1 − D_η` from the converged `old`, given the trial
    /// state (the converged plastic variables at the new `u_η`), which does not depend on `a`.
    fn plastic_from(
        &self,
        a: f64,
        trial: &Normal,
        u_eta: f64,
        u_tau_sq: f64,
        old: &PairState,
    ) -> Result<Normal, LawError> {
        let trial = *trial;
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
            let n = self.solve_c(a, &trial, phi_c, u_eta, u_tau_sq, old)?;
            let phi_t = n.coef.force(n.u_el) - a * self.dphi_plastic_t(n.lambda_t, n.lambda_c);
            (phi_t <= tol).then_some(n)
        } else {
            let n = self.solve_t(a, &trial, phi_t, u_eta, u_tau_sq, old)?;
            let phi_c = -n.coef.force(n.u_el) - a * self.dphi_plastic_c(n.lambda_t, n.lambda_c);
            (phi_c <= tol).then_some(n)
        };
        match single {
            Some(n) => Ok(n),
            None => self.solve_both(a, &trial, u_eta, u_tau_sq, old),
        }
    }

    /// Solves `φ_c = 0` for `λ_c ≥ start.lambda_c` with `λ_t` held at `start.lambda_t`, where
    /// `φ_c(start) = phi0 > 0`. Newton's method starts at `start` (where the derivative is
    /// already known) inside the bracket `[0, phi0 / (2aσ_cc)]`.
    fn solve_c(
        &self,
        a: f64,
        start: &Normal,
        phi0: f64,
        u_eta: f64,
        u_tau_sq: f64,
        old: &PairState,
    ) -> Result<Normal, LawError> {
        let hardening = 2.0 * a * self.p.sigma_cc;
        let (lambda_t, lambda_c0, near) = (start.lambda_t, start.lambda_c, &start.coef);
        let mut last = (0.0, *start);
        let g = |x: f64| -> Result<(f64, f64), LawError> {
            let n = self.normal_near(u_eta, lambda_t, lambda_c0 + x, near);
            last = (x, n);
            let phi = -n.coef.force(n.u_el) - a * self.dphi_plastic_c(lambda_t, lambda_c0 + x);
            Ok((phi, -n.coef.dforce(n.u_el) - hardening))
        };
        let d0 = -near.dforce(start.u_el) - hardening;
        // −f decreases in λ_c, so φ(x) ≤ φ(0) − 2aσ_cc x: the bracket end is explicit.
        let root = self.root_from(
            g,
            (phi0, d0),
            phi0 / hardening,
            self.force_scale,
            "lambda_c",
            (u_eta, u_tau_sq),
            old,
        )?;
        let mut n = if last.0 == root.x {
            last.1
        } else {
            self.normal_near(u_eta, lambda_t, lambda_c0 + root.x, near)
        };
        n.active_c = true;
        Ok(n)
    }

    /// Solves `φ_t = 0` for `λ_t ≥ start.lambda_t` with `λ_c` held at `start.lambda_c`, where
    /// `φ_t(start) = phi0 > 0` (as [`Self::solve_c`]).
    fn solve_t(
        &self,
        a: f64,
        start: &Normal,
        phi0: f64,
        u_eta: f64,
        u_tau_sq: f64,
        old: &PairState,
    ) -> Result<Normal, LawError> {
        let hardening = 2.0 * a * self.p.sigma_tt;
        let (lambda_t0, lambda_c, near) = (start.lambda_t, start.lambda_c, &start.coef);
        let mut last = (0.0, *start);
        let g = |x: f64| -> Result<(f64, f64), LawError> {
            let n = self.normal_near(u_eta, lambda_t0 + x, lambda_c, near);
            last = (x, n);
            let phi = n.coef.force(n.u_el) - a * self.dphi_plastic_t(lambda_t0 + x, lambda_c);
            Ok((phi, -n.coef.dforce(n.u_el) - hardening))
        };
        let d0 = -near.dforce(start.u_el) - hardening;
        let root = self.root_from(
            g,
            (phi0, d0),
            phi0 / hardening,
            self.force_scale,
            "lambda_t",
            (u_eta, u_tau_sq),
            old,
        )?;
        let mut n = if last.0 == root.x {
            last.1
        } else {
            self.normal_near(u_eta, lambda_t0 + root.x, lambda_c, near)
        };
        n.active_t = true;
        Ok(n)
    }

    /// Both plastic variables: the outer residual `φ_c(Δλ_c, Δλ_t*(Δλ_c))`, with the inner
    /// `Δλ_t*` the solution of the tension problem at that `λ_c`, is strictly decreasing
    /// (its slope is the Schur complement of the negative definite plastic Jacobian).
    fn solve_both(
        &self,
        a: f64,
        trial: &Normal,
        u_eta: f64,
        u_tau_sq: f64,
        old: &PairState,
    ) -> Result<Normal, LawError> {
        let tol = TOL * self.force_scale;
        let inner = |x: f64| -> Result<Normal, LawError> {
            let lambda_c = old.lambda_c + x;
            let n = self.normal_near(u_eta, old.lambda_t, lambda_c, &trial.coef);
            let phi_t = n.coef.force(n.u_el) - a * self.dphi_plastic_t(old.lambda_t, lambda_c);
            if phi_t > tol { self.solve_t(a, &n, phi_t, u_eta, u_tau_sq, old) } else { Ok(n) }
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
        let (phi0, slope0) = outer(0.0)?;
        if phi0 <= tol {
            return inner(0.0);
        }
        // The explicit bound φ(0)/(2aσ_cc) ignores the force's own slope; with stiff Duffing
        // springs and a small σ_cc it lies orders of magnitude beyond the root, where the inner
        // tension solve must cancel a huge λ_c by an equally huge λ_t and u_el loses every
        // digit. Twice the Newton step from 0 is near the root; the doubling of the bracket
        // search moves it out if it is short.
        let explicit = phi0 / (2.0 * a * self.p.sigma_cc);
        let hi = if slope0 < 0.0 { (2.0 * phi0 / -slope0).min(explicit) } else { explicit };
        let root =
            self.root(outer, phi0, hi, self.force_scale, "lambda_c", u_eta, u_tau_sq, old)?;
        let mut n = inner(root.x)?;
        n.active_c = true;
        Ok(n)
    }

    /// Runs the bracketed Newton iteration from 0, where the residual and its derivative
    /// are `start`, and turns a failure into a [`LawError`].
    #[allow(clippy::too_many_arguments)]
    fn root_from<F>(
        &self,
        g: F,
        start: (f64, f64),
        hi: f64,
        scale: f64,
        variable: &'static str,
        (u_eta, u_tau_sq): (f64, f64),
        old: &PairState,
    ) -> Result<Root, LawError>
    where
        F: FnMut(f64) -> Result<(f64, f64), LawError>,
    {
        decreasing_root_from(g, 0.0, start, hi, self.settings(scale))?
            .map_err(|fail| self.not_converged(variable, fail, scale, u_eta, u_tau_sq, old))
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
    ///
    /// `trial` holds the converged plastic variables at the new `u_η`, `start` the plastic
    /// solution at the old damage, where the damage residual is `residual0 > 0`. The coupled
    /// Newton iteration ([`Self::damage_coupled`]) is tried first; the nested bracketed solve
    /// below is the safeguard.
    fn damage(
        &self,
        old: &PairState,
        u_eta: f64,
        u_tau_sq: f64,
        trial: &Normal,
        start: Normal,
        residual0: f64,
    ) -> Result<(f64, f64, Normal), LawError> {
        let branch = match (start.active_c, start.active_t) {
            (false, false) => Some((Branch::Elastic, 0.0)),
            (true, false) => Some((Branch::Compression, start.lambda_c - old.lambda_c)),
            (false, true) => Some((Branch::Tension, start.lambda_t - old.lambda_t)),
            (true, true) => None,
        };
        let coupled = branch
            .and_then(|(branch, x)| self.damage_coupled(old, u_eta, &start, branch, x, residual0));
        match coupled {
            Some(solved) => Ok(solved),
            None => self.damage_nested(old, u_eta, u_tau_sq, trial, start, residual0),
        }
    }

    /// The bracketed nested solve of normal damage: a safeguarded Newton iteration on the
    /// damage residual in `y`, each evaluation re-solving plasticity at that damage (the
    /// arguments as [`Self::damage`]).
    fn damage_nested(
        &self,
        old: &PairState,
        u_eta: f64,
        u_tau_sq: f64,
        trial: &Normal,
        start: Normal,
        residual0: f64,
    ) -> Result<(f64, f64, Normal), LawError> {
        let trial = *trial;
        let y0 = old.tan_d_eta;
        let one_minus_d = |y: f64| FRAC_2_PI * 1f64.atan2(y);
        // The root if neither the energy nor the plastic state moved with D: a good first
        // upper end, since both decrease as damage grows.
        // A NaN guess (e0/r0 undefined) or one at y0 by rounding falls back to a nudge.
        let guess = self.damage_guess(old, &start);
        let hi = if guess > y0 { guess } else { y0 + f64::EPSILON * y0.max(1.0) };
        let mut last = (f64::NAN, start);
        let g = |y: f64| -> Result<(f64, f64), LawError> {
            let a = one_minus_d(y);
            let n = self.plastic_from(a, &trial, u_eta, u_tau_sq, old)?;
            last = (y, n);
            Ok(self.damage_residual(y, a, &n))
        };
        let root = decreasing_root(g, y0, residual0, hi, self.settings(self.energy_scale))?
            .map_err(|fail| {
                self.not_converged("d_eta", fail, self.energy_scale, u_eta, u_tau_sq, old)
            })?;
        let a = one_minus_d(root.x);
        let n = if last.0 == root.x {
            last.1
        } else {
            self.plastic_from(a, &trial, u_eta, u_tau_sq, old)?
        };
        Ok((root.x, a, n))
    }

    /// `y = √(e/r)`, the root of the damage residual at `n` if neither the energy
    /// `e = ψ + 2(1 − D_old)Φ` nor `r = ½ k_η B_η²` moved with damage (both fall as it
    /// grows, so this lies above the root when plasticity does not move).
    #[inline]
    fn damage_guess(&self, old: &PairState, n: &Normal) -> f64 {
        let c = &n.coef;
        let e0 = c.psi(n.u_el)
            + 2.0 * old.one_minus_d_eta * self.plastic_potential(n.lambda_t, n.lambda_c);
        let r0 = 0.5 * c.k * c.b_eta * c.b_eta;
        (e0 / r0).sqrt()
    }

    /// Whether the damage threshold is exceeded at `n` with the damage of `old`: the sign of
    /// the damage residual, without its derivative.
    #[inline]
    fn damage_exceeded(&self, old: &PairState, n: &Normal) -> Option<f64> {
        let (y, c) = (old.tan_d_eta, &n.coef);
        let e = c.psi(n.u_el)
            + 2.0 * old.one_minus_d_eta * self.plastic_potential(n.lambda_t, n.lambda_c);
        let excess = e - 0.5 * c.k * c.b_eta * c.b_eta * y * y;
        // `excess / (1 + y²) > tol`, without the division unless it is.
        let w = 1.0 + y * y;
        (excess > TOL * self.energy_scale * w).then(|| excess / w)
    }

    /// The damage residual, the active plastic residual and their Jacobian at `(x, y)`, with
    /// `x` the increment of the plastic variable of `branch` from `old` and `y = tan(πD/2)`.
    /// The coefficients come from those of `near` and `1 − D` from the converged value by
    /// addition theorems ([`Self::coef_near`], [`Self::one_minus_d_near`]), so an iterate
    /// close to both costs no library call.
    fn coupled_at(
        &self,
        old: &PairState,
        near: &Coef,
        u_eta: f64,
        branch: Branch,
        x: f64,
        y: f64,
    ) -> Coupled {
        let p = &self.p;
        let (lambda_t, lambda_c, s) = match branch {
            Branch::Elastic => (old.lambda_t, old.lambda_c, 0.0),
            Branch::Compression => (old.lambda_t, old.lambda_c + x, 1.0),
            Branch::Tension => (old.lambda_t + x, old.lambda_c, -1.0),
        };
        let n = self.normal_near(u_eta, lambda_t, lambda_c, near);
        let (u, c) = (n.u_el, &n.coef);
        let w = 1.0 / (1.0 + y * y);
        let a = self.one_minus_d_near(old, y);
        let da = -FRAC_2_PI * w;
        let phi_pl = self.plastic_potential(lambda_t, lambda_c);
        let e = c.psi(u) + 2.0 * a * phi_pl;
        let r = 0.5 * c.k * c.b_eta * c.b_eta;
        let damage = (e - r * y * y) * w;
        let damage_y = (2.0 * da * phi_pl - 2.0 * r * y) * w - 2.0 * y * w * damage;
        let f = c.force(u);
        let dphi_c = self.dphi_plastic_c(lambda_t, lambda_c);
        let dphi_t = self.dphi_plastic_t(lambda_t, lambda_c);
        let (phi_c, phi_t) = (-f - a * dphi_c, f - a * dphi_t);
        let (plastic, plastic_x, plastic_y, damage_x) = match branch {
            Branch::Elastic => (0.0, 1.0, 0.0, 0.0),
            Branch::Compression | Branch::Tension => {
                let (phi, dphi, hardening) =
                    if s > 0.0 { (phi_c, dphi_c, p.sigma_cc) } else { (phi_t, dphi_t, p.sigma_tt) };
                let dr = 0.5 * (c.dk * c.b_eta * c.b_eta + 2.0 * c.k * c.b_eta * c.db_eta);
                let damage_x = (c.dpsi(u) * s + 2.0 * a * dphi - dr * s * y * y) * w;
                (phi, -c.dforce(u) - 2.0 * a * hardening, -da * dphi, damage_x)
            }
        };
        Coupled { n, phi_c, phi_t, plastic, plastic_x, plastic_y, damage, damage_x, damage_y }
    }

    /// `1 − D = (2/π) atan2(1, y)` from the converged `y₀` and `1 − D₀`:
    /// `atan2(1, y) = atan2(1, y₀) − atan((y − y₀)/(1 + y y₀))` for `y, y₀ ≥ 0`, whose second
    /// term has a small argument within one update ([`atan_small`]).
    #[inline]
    fn one_minus_d_near(&self, old: &PairState, y: f64) -> f64 {
        let z = (y - old.tan_d_eta) / (1.0 + y * old.tan_d_eta);
        if z.abs() <= ATAN_SMALL_MAX {
            old.one_minus_d_eta - FRAC_2_PI * atan_small(z)
        } else {
            FRAC_2_PI * 1f64.atan2(y)
        }
    }

    /// Normal damage and the plastic variable of `branch` (`x` its starting increment), by
    /// Newton's method on both residuals at once, from `start` and the damage
    /// [`Self::damage_guess`] calls for there. Returns `None` (and the bracketed nested solve
    /// of [`Self::damage`] takes over) unless the iteration converges to a point that
    /// satisfies every KKT condition: damage above the converged value, a non-negative
    /// plastic increment, and the other plastic threshold not exceeded. The KKT solution is
    /// unique, so both paths agree to the solver tolerance; this one needs no plastic solve
    /// per damage iterate, and no library call per iterate while the iterates stay close to
    /// `start` and the converged damage.
    fn damage_coupled(
        &self,
        old: &PairState,
        u_eta: f64,
        start: &Normal,
        mut branch: Branch,
        mut x: f64,
        residual0: f64,
    ) -> Option<(f64, f64, Normal)> {
        let tol_f = TOL * self.force_scale;
        let tol_e = TOL * self.energy_scale;
        let y0 = old.tan_d_eta;
        let c = &start.coef;
        let guess = self.damage_guess(old, start);
        // Without a usable guess (e.g. at y0 by rounding), one Newton-like step from y0
        // with the curvature of −r y² alone.
        let mut y = if guess > y0 {
            guess
        } else {
            y0 + residual0 / (0.5 * c.k * c.b_eta * c.b_eta * (2.0 * y0).max(1e-3))
        };
        if !(y > y0 && y.is_finite()) {
            return None;
        }
        let (mut switches, mut clamps) = (0, 0);
        for _ in 0..self.max_iterations.min(COUPLED_MAX_ITERATIONS) {
            let k = self.coupled_at(old, c, u_eta, branch, x, y);
            if !(k.damage.is_finite() && k.plastic.is_finite()) {
                return None;
            }
            if k.damage.abs() <= tol_e && k.plastic.abs() <= tol_f {
                let mut n = k.n;
                match branch {
                    Branch::Elastic if E::PLASTICITY && k.phi_c > tol_f => {
                        branch = Branch::Compression;
                    }
                    Branch::Elastic if E::PLASTICITY && k.phi_t > tol_f => {
                        branch = Branch::Tension;
                    }
                    Branch::Compression if k.phi_t > tol_f => return None,
                    Branch::Tension if k.phi_c > tol_f => return None,
                    _ if x < 0.0 => (branch, x) = (Branch::Elastic, 0.0),
                    _ => {
                        n.active_c = branch == Branch::Compression;
                        n.active_t = branch == Branch::Tension;
                        // The stored 1 − D is the library's, as everywhere else.
                        return (y > y0).then(|| (y, FRAC_2_PI * 1f64.atan2(y), n));
                    }
                }
                switches += 1;
                if switches > 2 {
                    return None;
                }
                continue;
            }
            // Newton on (x, y): J [dx, dy] = −[plastic, damage].
            let det = k.plastic_x * k.damage_y - k.plastic_y * k.damage_x;
            if !(det.is_finite() && det != 0.0) {
                return None;
            }
            let dx = (-k.plastic * k.damage_y + k.damage * k.plastic_y) / det;
            let dy = (-k.damage * k.plastic_x + k.plastic * k.damage_x) / det;
            x += dx;
            // Damage stays above its converged value: halve the distance to y0 instead of
            // crossing it, a few times at most (a root at y0 means damage is not active,
            // which the nested solve decides).
            y = if y + dy > y0 {
                y + dy
            } else {
                clamps += 1;
                if clamps > 2 {
                    return None;
                }
                y0 + 0.5 * (y - y0)
            };
        }
        None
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
        // The trial state: the converged variables at the new displacement (the only
        // library `atan` of an update that stays close to it).
        let trial = self.normal_at(u_eta, old.lambda_t, old.lambda_c);
        let a0 = old.one_minus_d_eta;
        let tol = TOL * self.force_scale;
        let (phi_c, phi_t) = if E::PLASTICITY {
            let f = trial.coef.force(trial.u_el);
            (
                -f - a0 * self.dphi_plastic_c(old.lambda_t, old.lambda_c),
                f - a0 * self.dphi_plastic_t(old.lambda_t, old.lambda_c),
            )
        } else {
            (f64::NEG_INFINITY, f64::NEG_INFINITY)
        };
        let damage = if E::NORMAL_DAMAGE { self.damage_exceeded(old, &trial) } else { None };
        let (c, t) = (phi_c > tol, phi_t > tol);
        // Damage grows already at the trial state: damage and the plastic variable the trial
        // state activates are solved together at once, with the general path below as the
        // fallback.
        let direct = match damage {
            Some(residual) if !(c && t) => {
                let branch = if c {
                    Branch::Compression
                } else if t {
                    Branch::Tension
                } else {
                    Branch::Elastic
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
            let mut n =
                if c || t { self.plastic_from(a0, &trial, u_eta, u_tau_sq, old)? } else { trial };
            let residual =
                if E::NORMAL_DAMAGE && (c || t) { self.damage_exceeded(old, &n) } else { damage };
            if let Some(residual) = residual {
                let (y, a, solved) = self.damage(old, u_eta, u_tau_sq, &trial, n, residual)?;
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
            let kappa = u_tau_sq.sqrt() / b_tau;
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{EffectSet, Elastic, Specimen};

    /// The update as it was before the coupled Newton iteration: plasticity at the old
    /// damage, then the nested bracketed damage solve. An independent path to the same KKT
    /// solution.
    fn nested<E: Effects>(
        law: &GmaLaw<E>,
        old: &PairState,
        u_eta: f64,
        u_tau_sq: f64,
    ) -> (PairState, f64) {
        let trial = law.normal_at(u_eta, old.lambda_t, old.lambda_c);
        let mut n = law.plastic_from(old.one_minus_d_eta, &trial, u_eta, u_tau_sq, old).unwrap();
        let mut new = *old;
        if E::NORMAL_DAMAGE {
            let (residual, _) = law.damage_residual(old.tan_d_eta, old.one_minus_d_eta, &n);
            if residual > TOL * law.energy_scale {
                let (y, a, solved) =
                    law.damage_nested(old, u_eta, u_tau_sq, &trial, n, residual).unwrap();
                (new.tan_d_eta, new.one_minus_d_eta, n) = (y, a, solved);
            }
        }
        new.lambda_t = n.lambda_t;
        new.lambda_c = n.lambda_c;
        (new, new.one_minus_d_eta * n.coef.force(n.u_el))
    }

    /// A xorshift64* generator, so the histories are the same on every run.
    struct Rng(u64);

    impl Rng {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
        }
    }

    /// Random loading, unloading and tension histories: each step of the fast update must
    /// give the state of the nested solve from the same converged state, to the solver
    /// tolerance, and must leave switched-off effects untouched.
    fn agrees_with_the_nested_solve<E: Effects>(what: &str) {
        let law = GmaLaw::<E>::new(Specimen::Toyoura.params()).unwrap();
        let l = law.p.l;
        let mut rng = Rng(0x2545_f491_4f6c_dd1d);
        let mut compared = 0;
        for _ in 0..200 {
            let mut st = PairState::VIRGIN;
            let mut u = 0.0f64;
            for _ in 0..40 {
                u = (u + l * (0.05 * rng.uniform() - 0.03)).clamp(-0.045 * l, 0.02 * l);
                let u_tau_sq = (0.02 * l * rng.uniform()).powi(2);
                let (fast, r) = law.update(&st, u, u_tau_sq).unwrap();
                let (slow, force) = nested(&law, &st, u, u_tau_sq);
                let close = |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-9 * scale;
                // The damage residual is converged to TOL of its scale, so y is known to
                // about TOL E / |∂R/∂y| (large where the residual is flat, as in tension).
                let n = law.normal_at(u, slow.lambda_t, slow.lambda_c);
                let (_, slope) = law.damage_residual(slow.tan_d_eta, slow.one_minus_d_eta, &n);
                let dy = 10.0 * TOL * law.energy_scale / slope.abs() + 1e-12 * slow.tan_d_eta;
                assert!(
                    !E::NORMAL_DAMAGE || (fast.tan_d_eta - slow.tan_d_eta).abs() <= dy,
                    "{what}: {st:?} u {u:e} {u_tau_sq:e}: {fast:?} vs {slow:?}"
                );
                assert!(close(fast.one_minus_d_eta, slow.one_minus_d_eta, 1.0), "{what}");
                assert_eq!(fast.one_minus_d_eta, FRAC_2_PI * 1f64.atan2(fast.tan_d_eta));
                assert!(close(fast.lambda_c, slow.lambda_c, l * 1e-3), "{what}: {fast:?} {slow:?}");
                assert!(close(fast.lambda_t, slow.lambda_t, l * 1e-3), "{what}: {fast:?} {slow:?}");
                assert!(close(r.normal_force, force, law.force_scale * 1e-2), "{what}");
                if !E::NORMAL_DAMAGE {
                    assert_eq!(fast.tan_d_eta, 0.0, "{what}");
                }
                if !E::PLASTICITY {
                    assert_eq!((fast.lambda_t, fast.lambda_c), (0.0, 0.0), "{what}");
                }
                if !E::TANGENTIAL_DAMAGE {
                    assert_eq!(fast.kappa_tau, 0.0, "{what}");
                }
                assert!(law.kkt(&st, &fast, u, u_tau_sq).worst() <= 1e-10, "{what}");
                st = fast;
                compared += 1;
            }
        }
        assert_eq!(compared, 8000);
    }

    #[test]
    fn the_coupled_iteration_agrees_with_the_nested_solve() {
        agrees_with_the_nested_solve::<Full>("full");
        agrees_with_the_nested_solve::<Elastic>("elastic");
        agrees_with_the_nested_solve::<EffectSet<true, true, true, false, false>>("damage only");
        agrees_with_the_nested_solve::<EffectSet<true, true, false, false, true>>("plastic only");
        agrees_with_the_nested_solve::<EffectSet<true, true, true, true, true>>("all");
        agrees_with_the_nested_solve::<EffectSet<false, false, true, true, true>>("no switch");
        agrees_with_the_nested_solve::<EffectSet<false, true, true, false, true>>("no Duffing");
    }

    #[test]
    fn the_short_arctangent_series_is_exact_to_rounding() {
        for i in -100..=100 {
            let z = ATAN_SMALL_MAX * i as f64 / 100.0;
            assert!((atan_small(z) - z.atan()).abs() <= 2.0 * f64::EPSILON * z.abs(), "{z}");
        }
    }

    #[test]
    fn coefficients_from_a_nearby_state_match_the_direct_ones() {
        let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).unwrap();
        for (u0, u) in [(-3e-4, -2.9e-4), (-1e-5, 1e-5), (2e-5, 2.1e-5), (-1e-3, -1e-3 + 1e-7)] {
            let (near, direct) = (law.coef_near(u, &law.coef(u0)), law.coef(u));
            assert!((near.angle - direct.angle).abs() <= 4.0 * f64::EPSILON, "{u0} -> {u}");
            assert!((near.k - direct.k).abs() <= 1e-14 * direct.k);
        }
    }
}
