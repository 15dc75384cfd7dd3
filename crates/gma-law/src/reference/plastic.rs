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

use super::law::{Step, TOL};
use super::residuals::{NormalPoint, PlasticThresholds, PotentialSlopes};
use super::{Effects, GmaLaw, LawError, Params};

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
        let trial = *trial;
        if !E::PLASTICITY {
            return Ok(trial);
        }
        let tol = TOL * self.force_scale;
        let at_trial = self.plastic_thresholds(a, &trial);
        if at_trial.c <= tol && at_trial.t <= tol {
            return Ok(trial);
        }
        // One call per branch, so that each inlined copy of the solve knows its branch.
        let (branch, n) = if at_trial.c > tol {
            let branch = PlasticBranch::Compression;
            (branch, self.solve_one(branch, a, &trial, at_trial.c, step)?)
        } else {
            let branch = PlasticBranch::Tension;
            (branch, self.solve_one(branch, a, &trial, at_trial.t, step)?)
        };
        if branch.other().threshold(self.plastic_thresholds(a, &n)) <= tol {
            Ok(n)
        } else {
            self.solve_both(a, &trial, step)
        }
    }

    /// Solves the threshold of `branch` for its variable from `start`, the other held fixed,
    /// where that threshold is `phi0 > 0`. Newton's method starts at `start` (where the
    /// derivative is already known) inside the bracket `[0, phi0 / (2aσ)]`: `∓f` decreases in
    /// the variable, so `φ(x) ≤ φ(0) − 2aσ x`. Inlined into each caller, whose branch is a
    /// constant there, so that no iteration asks which variable it solves for.
    #[inline(always)]
    fn solve_one(
        &self,
        branch: PlasticBranch,
        a: f64,
        start: &NormalPoint,
        phi0: f64,
        step: &Step,
    ) -> Result<NormalPoint, LawError> {
        let hardening = 2.0 * a * branch.hardening(&self.p);
        let near = &start.coef;
        let at = |x: f64| {
            let (lambda_t, lambda_c) = branch.moved(start.lambda_t, start.lambda_c, x);
            self.normal_near(step.u_eta, lambda_t, lambda_c, near)
        };
        let mut last = (0.0, *start);
        let g = |x: f64| -> Result<(f64, f64), LawError> {
            let n = at(x);
            last = (x, n);
            let phi = branch.threshold(self.plastic_thresholds(a, &n));
            Ok((phi, -n.coef.force_slope(n.u_el) - hardening))
        };
        let d0 = -near.force_slope(start.u_el) - hardening;
        let root =
            self.root_from(g, (phi0, d0), phi0 / hardening, self.force_scale, branch.name(), step)?;
        let mut n = if last.0 == root.x { last.1 } else { at(root.x) };
        branch.mark_active(&mut n);
        Ok(n)
    }

    /// Both plastic variables: the outer residual `φ_c(Δλ_c, Δλ_t*(Δλ_c))`, with the inner
    /// `Δλ_t*` the solution of the tension problem at that `λ_c`, is strictly decreasing
    /// (its slope is the Schur complement of the negative definite plastic Jacobian).
    fn solve_both(
        &self,
        a: f64,
        trial: &NormalPoint,
        step: &Step,
    ) -> Result<NormalPoint, LawError> {
        let old = step.old;
        let tol = TOL * self.force_scale;
        let inner = |x: f64| -> Result<NormalPoint, LawError> {
            let lambda_c = old.lambda_c + x;
            let n = self.normal_near(step.u_eta, old.lambda_t, lambda_c, &trial.coef);
            let phi_t = self.plastic_thresholds(a, &n).t;
            if phi_t > tol {
                self.solve_one(PlasticBranch::Tension, a, &n, phi_t, step)
            } else {
                Ok(n)
            }
        };
        let outer = |x: f64| -> Result<(f64, f64), LawError> {
            let n = inner(x)?;
            let j = self.plastic_jacobian(a, n.coef.force_slope(n.u_el));
            let phi = self.plastic_thresholds(a, &n).c;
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
