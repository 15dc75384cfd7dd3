//! Plasticity at fixed damage: the `λ_c` and `λ_t` rows of the KKT table solved for
//! `a = 1 − D_η` held fixed (docs/model.md §3, "How gma solves them").
//!
//! Each plastic threshold is strictly decreasing in its own increment (the undamaged force `f`
//! is increasing), so the trial state tells which variable is active, and that variable has
//! one root in the explicit bracket `[0, φ(0) / (2aσ)]` (`σ = σ_cc` or `σ_tt`). One solve
//! serves both variables, told apart by a [`PlasticBranch`]. The sign of `u_el` never chooses
//! the branch: with `σ_tc < 0` the tension threshold falls once `λ_c > 0`, and `λ_t` grows
//! during unloading while the contact is still in compression. If solving one variable leaves
//! the other's threshold violated (possible only when `σ_tc < −2σ_tt` or `σ_tc < −2σ_cc`),
//! both are solved together by a nested monotone iteration ([`GmaLaw::solve_both`]).

use crate::residuals::{NormalPoint, PlasticThresholds, PotentialSlopes};
use crate::step::{Iterate, Step, TOL};
use crate::{Effects, GmaLaw, LawError, Params};

/// One of the two plastic variables, with what tells their rows of the KKT table apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PlasticBranch {
    /// `λ_c` (Eqn. 52).
    Compression,
    /// `λ_t` (Eqn. 51).
    Tension,
}

impl PlasticBranch {
    /// The other variable.
    #[inline]
    pub(crate) fn other(self) -> Self {
        match self {
            Self::Compression => Self::Tension,
            Self::Tension => Self::Compression,
        }
    }

    /// The variable's name, as errors report it.
    fn name(self) -> &'static str {
        match self {
            Self::Compression => "lambda_c",
            Self::Tension => "lambda_t",
        }
    }

    /// Its hardening modulus, `σ_cc` or `σ_tt`.
    #[inline]
    pub(crate) fn hardening(self, p: &Params) -> f64 {
        match self {
            Self::Compression => p.sigma_cc,
            Self::Tension => p.sigma_tt,
        }
    }

    /// Its threshold, `φ_c` or `φ_t`.
    #[inline]
    pub(crate) fn threshold(self, thresholds: PlasticThresholds) -> f64 {
        match self {
            Self::Compression => thresholds.c,
            Self::Tension => thresholds.t,
        }
    }

    /// Its slope of the plastic potential, `∂Φ/∂λ_c` or `∂Φ/∂λ_t`.
    #[inline]
    pub(crate) fn potential_slope(self, slopes: PotentialSlopes) -> f64 {
        match self {
            Self::Compression => slopes.c,
            Self::Tension => slopes.t,
        }
    }

    /// `du_el` per unit increment of the variable: `+1` for `λ_c`, `−1` for `λ_t`.
    #[inline]
    pub(crate) fn u_el_slope(self) -> f64 {
        match self {
            Self::Compression => 1.0,
            Self::Tension => -1.0,
        }
    }

    /// `(λ_t, λ_c)` with this variable moved by `x`.
    #[inline]
    pub(crate) fn moved(self, lambda_t: f64, lambda_c: f64, x: f64) -> (f64, f64) {
        match self {
            Self::Compression => (lambda_t, lambda_c + x),
            Self::Tension => (lambda_t + x, lambda_c),
        }
    }

    /// Marks the variable as solved for at `n`.
    #[inline]
    pub(crate) fn mark_active(self, n: &mut NormalPoint) {
        match self {
            Self::Compression => n.active_c = true,
            Self::Tension => n.active_t = true,
        }
    }
}

/// The state of [`GmaLaw::solve_one_newton`] between iterates: the bracket known so far,
/// the iterate, its residual and slope, and the previous residual's size.
#[derive(Debug, Clone, Copy)]
struct NewtonOne {
    lo: f64,
    hi: f64,
    x: f64,
    g: f64,
    slope: f64,
    previous: f64,
}

impl<E: Effects> GmaLaw<E> {
    /// Solves plasticity at fixed `a = 1 − D_η` from the converged state of `step`, given the
    /// trial point (the converged plastic variables at the new `u_η`), which does not depend
    /// on `a`.
    pub(crate) fn plastic_from(
        &self,
        a: f64,
        trial: &NormalPoint,
        step: &Step,
    ) -> Result<NormalPoint, LawError> {
        self.plastic_from_body::<false>(a, trial, step)
    }

    /// [`Self::plastic_from`] in the copy `FAST` ([`crate::isa`]): inlined there, the portable
    /// function otherwise.
    #[inline(always)]
    pub(crate) fn plastic_from_in<const FAST: bool>(
        &self,
        a: f64,
        trial: &NormalPoint,
        step: &Step,
    ) -> Result<NormalPoint, LawError> {
        if FAST {
            self.plastic_from_body::<FAST>(a, trial, step)
        } else {
            self.plastic_from(a, trial, step)
        }
    }

    /// The body of [`Self::plastic_from`].
    #[inline(always)]
    fn plastic_from_body<const FAST: bool>(
        &self,
        a: f64,
        trial: &NormalPoint,
        step: &Step,
    ) -> Result<NormalPoint, LawError> {
        let trial = *trial;
        if !E::PLASTICITY {
            return Ok(trial);
        }
        let tol = TOL * self.force_scale;
        let at_trial = self.plastic_thresholds::<FAST>(a, &trial);
        if at_trial.c <= tol && at_trial.t <= tol {
            return Ok(trial);
        }
        // One call per branch, so that each inlined copy of the solve knows its branch.
        let (branch, n) = if at_trial.c > tol {
            let branch = PlasticBranch::Compression;
            (branch, self.solve_one::<FAST>(branch, a, &trial, at_trial.c, step)?)
        } else {
            let branch = PlasticBranch::Tension;
            (branch, self.solve_one::<FAST>(branch, a, &trial, at_trial.t, step)?)
        };
        self.plastic_after::<FAST>(a, step, branch, n)
    }

    /// [`Self::plastic_from`] once the variable of `branch` is solved for (`n`): done unless
    /// the other threshold is then exceeded, when both are solved together.
    #[inline(always)]
    pub(crate) fn plastic_after<const FAST: bool>(
        &self,
        a: f64,
        step: &Step,
        branch: PlasticBranch,
        n: NormalPoint,
    ) -> Result<NormalPoint, LawError> {
        if branch.other().threshold(self.plastic_thresholds::<FAST>(a, &n))
            <= TOL * self.force_scale
        {
            Ok(n)
        } else {
            self.solve_both(a, step)
        }
    }

    /// The plastic solve of two directions at once, at `a[i] = 1 − D_η` from their trial
    /// points, when the same variable is active in both: [`Self::plastic_from`] for each,
    /// with their Newton iterations in lockstep (the same bits).
    #[inline(always)]
    pub(crate) fn plastic_pair<const FAST: bool>(
        &self,
        a: [f64; 2],
        trial: [&NormalPoint; 2],
        step: [&Step; 2],
    ) -> [Result<NormalPoint, LawError>; 2] {
        let tol = TOL * self.force_scale;
        let at0 = self.plastic_thresholds::<FAST>(a[0], trial[0]);
        let at1 = self.plastic_thresholds::<FAST>(a[1], trial[1]);
        let active = |at: PlasticThresholds| {
            if at.c > tol {
                Some((PlasticBranch::Compression, at.c))
            } else if at.t > tol {
                Some((PlasticBranch::Tension, at.t))
            } else {
                None
            }
        };
        match (active(at0), active(at1)) {
            (Some((b0, phi0)), Some((b1, phi1))) if b0 == b1 => {
                let lanes =
                    [(a[0], trial[0], phi0, step[0].u_eta), (a[1], trial[1], phi1, step[1].u_eta)];
                let [n0, n1] = match b0 {
                    PlasticBranch::Compression => {
                        self.solve_one_newton_pair::<FAST>(PlasticBranch::Compression, lanes)
                    }
                    PlasticBranch::Tension => {
                        self.solve_one_newton_pair::<FAST>(PlasticBranch::Tension, lanes)
                    }
                };
                if FAST {
                    // Written out twice rather than a closure called twice, which the
                    // compiler keeps out of line: compiled for the baseline, not this copy.
                    let n0 = self.solve_one_after::<FAST>(b0, a[0], trial[0], phi0, step[0], n0);
                    let n1 = self.solve_one_after::<FAST>(b0, a[1], trial[1], phi1, step[1], n1);
                    return [
                        n0.and_then(|n| self.plastic_after::<FAST>(a[0], step[0], b0, n)),
                        n1.and_then(|n| self.plastic_after::<FAST>(a[1], step[1], b0, n)),
                    ];
                }
                let lane = |i: usize, n: Option<NormalPoint>, phi: f64| {
                    let n = self.solve_one_after::<FAST>(b0, a[i], trial[i], phi, step[i], n)?;
                    self.plastic_after::<FAST>(a[i], step[i], b0, n)
                };
                [lane(0, n0, phi0), lane(1, n1, phi1)]
            }
            _ => [
                self.plastic_from_in::<FAST>(a[0], trial[0], step[0]),
                self.plastic_from_in::<FAST>(a[1], trial[1], step[1]),
            ],
        }
    }

    /// Solves the threshold of `branch` for its variable from `start`, the other held fixed,
    /// where that threshold is `phi0 > 0`. Newton's method starts at `start` (where the
    /// derivative is already known) inside the bracket `[0, phi0 / (2aσ)]`: `∓f` decreases in
    /// the variable, so `φ(x) ≤ φ(0) − 2aσ x`. Inlined into each caller, whose branch is a
    /// constant there, so that no iteration asks which variable it solves for.
    #[inline(always)]
    fn solve_one<const FAST: bool>(
        &self,
        branch: PlasticBranch,
        a: f64,
        start: &NormalPoint,
        phi0: f64,
        step: &Step,
    ) -> Result<NormalPoint, LawError> {
        let newton = self.solve_one_newton::<FAST>(branch, a, start, phi0, step.u_eta);
        self.solve_one_after::<FAST>(branch, a, start, phi0, step, newton)
    }

    /// [`Self::solve_one`] once its Newton iteration gave `newton`: that, or (`None`) the
    /// safeguarded iteration from `start`.
    #[inline(always)]
    fn solve_one_after<const FAST: bool>(
        &self,
        branch: PlasticBranch,
        a: f64,
        start: &NormalPoint,
        phi0: f64,
        step: &Step,
        newton: Option<NormalPoint>,
    ) -> Result<NormalPoint, LawError> {
        if let Some(n) = newton {
            return Ok(n);
        }
        // The safeguarded iteration runs out of line ([`crate::roots`]), compiled for the
        // baseline in both copies, so its closures keep the portable arithmetic (fused
        // multiply-adds there would be calls of the software `fma`).
        let hardening = 2.0 * a * branch.hardening(&self.p);
        let at = |x: f64| {
            let (lambda_t, lambda_c) = branch.moved(start.lambda_t, start.lambda_c, x);
            self.normal_fast::<false>(step.u_eta, lambda_t, lambda_c)
        };
        let mut last = (0.0, *start);
        let g = |x: f64| -> Result<(f64, f64), LawError> {
            let n = at(x);
            last = (x, n);
            let phi = branch.threshold(self.plastic_thresholds::<false>(a, &n));
            Ok((phi, -n.coef.force_slope::<false>(n.u_el) - hardening))
        };
        let d0 = -start.coef.force_slope::<false>(start.u_el) - hardening;
        let root =
            self.root_from(g, (phi0, d0), phi0 / hardening, self.force_scale, branch.name(), step)?;
        let mut n = if last.0 == root.x { last.1 } else { at(root.x) };
        branch.mark_active(&mut n);
        Ok(n)
    }

    /// The iteration of [`Self::solve_one`] while it takes Newton steps: the same steps under
    /// the same conditions as the safeguarded iteration of [`crate::roots`] (inside the
    /// bracket known so far, halving the residual at least), so where it converges it gives
    /// that iteration's bits, with nothing but the iterate carried between steps. `None`
    /// where the safeguarded iteration would bisect or search for an upper end; it then
    /// starts again from `start`.
    #[inline(always)]
    fn solve_one_newton<const FAST: bool>(
        &self,
        branch: PlasticBranch,
        a: f64,
        start: &NormalPoint,
        phi0: f64,
        u_eta: f64,
    ) -> Option<NormalPoint> {
        let mut at = self.newton_one_start::<FAST>(branch, a, start, phi0);
        for _ in 0..self.max_iterations {
            match self.newton_one_iterate::<FAST>(branch, a, start, u_eta, at) {
                Iterate::Converged(n) => return Some(n),
                Iterate::Next(next) => at = next,
                Iterate::GiveUp => return None,
            }
        }
        None
    }

    /// [`Self::solve_one_newton`] for two directions (`(a, start, phi0, u_η)` each) in
    /// lockstep: each lane takes exactly its own iterates, and one that has converged or given
    /// up waits for the other.
    #[inline(always)]
    fn solve_one_newton_pair<const FAST: bool>(
        &self,
        branch: PlasticBranch,
        lanes: [(f64, &NormalPoint, f64, f64); 2],
    ) -> [Option<NormalPoint>; 2] {
        let [(a0, start0, phi0, u0), (a1, start1, phi1, u1)] = lanes;
        let mut at0 = self.newton_one_start::<FAST>(branch, a0, start0, phi0);
        let mut at1 = self.newton_one_start::<FAST>(branch, a1, start1, phi1);
        let (mut out0, mut out1) = (None, None);
        let (mut live0, mut live1) = (true, true);
        for _ in 0..self.max_iterations {
            if live0 {
                match self.newton_one_iterate::<FAST>(branch, a0, start0, u0, at0) {
                    Iterate::Converged(n) => (out0, live0) = (Some(n), false),
                    Iterate::Next(next) => at0 = next,
                    Iterate::GiveUp => live0 = false,
                }
            }
            if live1 {
                match self.newton_one_iterate::<FAST>(branch, a1, start1, u1, at1) {
                    Iterate::Converged(n) => (out1, live1) = (Some(n), false),
                    Iterate::Next(next) => at1 = next,
                    Iterate::GiveUp => live1 = false,
                }
            }
            if !(live0 || live1) {
                break;
            }
        }
        [out0, out1]
    }

    /// The first iterate of [`Self::solve_one_newton`]: the start point.
    #[inline(always)]
    fn newton_one_start<const FAST: bool>(
        &self,
        branch: PlasticBranch,
        a: f64,
        start: &NormalPoint,
        phi0: f64,
    ) -> NewtonOne {
        let hardening = 2.0 * a * branch.hardening(&self.p);
        NewtonOne {
            lo: 0.0,
            hi: f64::INFINITY,
            x: 0.0,
            g: phi0,
            slope: -start.coef.force_slope::<FAST>(start.u_el) - hardening,
            previous: f64::INFINITY,
        }
    }

    /// One step of [`Self::solve_one_newton`] from `at`.
    #[inline(always)]
    fn newton_one_iterate<const FAST: bool>(
        &self,
        branch: PlasticBranch,
        a: f64,
        start: &NormalPoint,
        u_eta: f64,
        at: NewtonOne,
    ) -> Iterate<NormalPoint, NewtonOne> {
        let tol = TOL * self.force_scale;
        let hardening = 2.0 * a * branch.hardening(&self.p);
        let NewtonOne { mut lo, mut hi, x, g, slope, previous } = at;
        let newton = x - g / slope;
        if !(slope < 0.0 && newton > lo && newton < hi && g.abs() <= 0.5 * previous) {
            return Iterate::GiveUp;
        }
        let (previous, x) = (g.abs(), newton);
        let (lambda_t, lambda_c) = branch.moved(start.lambda_t, start.lambda_c, x);
        let mut n = self.normal_near::<FAST>(u_eta, lambda_t, lambda_c, &start.coef);
        let g = branch.threshold(self.plastic_thresholds::<FAST>(a, &n));
        if !g.is_finite() {
            return Iterate::GiveUp;
        }
        if g.abs() <= tol {
            branch.mark_active(&mut n);
            return Iterate::Converged(n);
        }
        let slope = -n.coef.force_slope::<FAST>(n.u_el) - hardening;
        if g > 0.0 {
            lo = x;
        } else {
            hi = x;
        }
        Iterate::Next(NewtonOne { lo, hi, x, g, slope, previous })
    }

    /// Both plastic variables: the outer residual `φ_c(Δλ_c, Δλ_t*(Δλ_c))`, with the inner
    /// `Δλ_t*` the solution of the tension problem at that `λ_c`, is strictly decreasing
    /// (its slope is the Schur complement of the negative definite plastic Jacobian).
    fn solve_both(&self, a: f64, step: &Step) -> Result<NormalPoint, LawError> {
        let old = step.old;
        let tol = TOL * self.force_scale;
        let inner = |x: f64| -> Result<NormalPoint, LawError> {
            let lambda_c = old.lambda_c + x;
            let n = self.normal_fast::<false>(step.u_eta, old.lambda_t, lambda_c);
            let phi_t = self.plastic_thresholds::<false>(a, &n).t;
            if phi_t > tol {
                self.solve_one::<false>(PlasticBranch::Tension, a, &n, phi_t, step)
            } else {
                Ok(n)
            }
        };
        let outer = |x: f64| -> Result<(f64, f64), LawError> {
            let n = inner(x)?;
            let j = self.plastic_jacobian(a, n.coef.force_slope::<false>(n.u_el));
            let phi = self.plastic_thresholds::<false>(a, &n).c;
            let slope = if n.active_t { j.cc - j.ct * j.ct / j.tt } else { j.cc };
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
        let root = self.root(outer, 0.0, phi0, hi, self.force_scale, "lambda_c", step)?;
        let mut n = inner(root.x)?;
        n.active_c = true;
        Ok(n)
    }
}
