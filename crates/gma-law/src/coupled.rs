//! The coupled Newton iteration: normal damage (Eqn. 49) and the plastic variable active with
//! it (Eqn. 51 or 52) solved at once, on both residuals of the KKT table of docs/model.md §3.
//!
//! This is the fast path of the damage solve. It starts near the trial state (or the plastic
//! solution at the old damage): first from the Newton step there at the converged damage,
//! then from the damage the start's energy calls for; for one moving plastic variable the
//! iteration is written out for it ([`GmaLaw::coupled_one`]), and the general iteration
//! decides everything else. A result is kept only if it satisfies every KKT condition;
//! otherwise the bracketed nested solve of [`crate::damage`] takes over. Where the solution is
//! unique both give the same state to the solver tolerance (the test below compares them on
//! 8000 seeded steps per effect set). The frozen coefficients of the iterates come from their
//! start's by the addition theorem of `atan` (or the switch's table) and `1 − D` from the
//! converged value by the same theorem, so an update calls no library arctangent
//! (`docs/performance.md`).

use std::f64::consts::FRAC_2_PI;

use crate::coefficients::{Frozen, madd, mul_sub, nmadd};
use crate::damage::one_minus_d_eta;
use crate::plastic::PlasticBranch;
use crate::residuals::{
    NormalPoint, PlasticThresholds, compression_threshold, damage_energy, damage_threshold,
    tension_threshold,
};
use crate::step::{Iterate, TOL};
use crate::{Effects, GmaLaw, PairState};

/// The most iterations of the coupled damage–plasticity Newton before the nested bracketed
/// solve takes over.
const COUPLED_MAX_ITERATIONS: usize = 12;

/// A converged [`GmaLaw::coupled_one`]: the plastic increment `x`, `y = tan(πD/2)`, the
/// normal point and `1 − D` of the last iterate, and there the threshold of the other plastic
/// variable (from the force and the potential's slopes the iterate has computed already).
pub(crate) type OneSolution = (f64, f64, NormalPoint, f64, f64);

/// The residuals and Jacobian of the coupled damage–plasticity problem at one iterate.
#[derive(Debug, Clone, Copy)]
struct Coupled {
    /// The normal solution at the iterate.
    n: NormalPoint,
    /// Both plastic thresholds.
    thresholds: PlasticThresholds,
    /// The threshold of the moving plastic variable (zero without one).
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

impl<E: Effects> GmaLaw<E> {
    /// The damage residual, the moving plastic residual and their Jacobian at `(x, y)`, with
    /// `x` the increment from `old` of the plastic variable of `branch` (none: damage alone,
    /// at fixed `u_el`) and `y = tan(πD/2)`. The coefficients come from the table of the
    /// switch's angles ([`Self::frozen_fast`]) and `1 − D` from the converged value by the
    /// addition theorem ([`Self::one_minus_d_near`]), so an iterate close to the converged
    /// damage costs no library call.
    fn coupled_at(
        &self,
        old: &PairState,
        u_eta: f64,
        branch: Option<PlasticBranch>,
        x: f64,
        y: f64,
    ) -> Coupled {
        let (lambda_t, lambda_c) = match branch {
            None => (old.lambda_t, old.lambda_c),
            Some(b) => b.moved(old.lambda_t, old.lambda_c, x),
        };
        let n = self.normal_fast::<false>(u_eta, lambda_t, lambda_c);
        let (u, c) = (n.u_el, &n.coef);
        let (a, w) = self.one_minus_d_and_weight_near::<false>(old, y);
        let row = self.damage_row_weighted::<false>(y, a, w, &n);
        let (w, r) = (row.weight, row.resistance);
        let da = -FRAC_2_PI * w;
        let damage = row.weighted();
        let damage_y = (2.0 * da * row.potential - 2.0 * r * y) * w - 2.0 * y * w * damage;
        let slopes = self.potential_slopes::<false>(lambda_t, lambda_c);
        let thresholds = PlasticThresholds::at::<false>(c.force::<false>(u), a, slopes);
        let (plastic, plastic_x, plastic_y, damage_x) = match branch {
            None => (0.0, 1.0, 0.0, 0.0),
            Some(b) => {
                let (phi, dphi) = (b.threshold(thresholds), b.potential_slope(slopes));
                let s = b.u_el_slope();
                let dr = c.damage_resistance_slope::<false>();
                let damage_x = (c.psi_slope::<false>(u) * s + 2.0 * a * dphi - dr * s * y * y) * w;
                let plastic_x = -c.force_slope::<false>(u) - 2.0 * a * b.hardening(&self.p);
                (phi, plastic_x, -da * dphi, damage_x)
            }
        };
        Coupled { n, thresholds, plastic, plastic_x, plastic_y, damage, damage_x, damage_y }
    }

    /// The coupled Newton iteration of [`Self::damage_coupled`] for one moving plastic
    /// variable (`λ_t` if `TENSION`, else `λ_c`), written out for that variable alone: the
    /// same residuals, Jacobian and steps as [`Self::coupled_at`], with nothing but the two
    /// unknowns carried between iterates ([`Self::coupled_one_iterate`]). Returns the converged
    /// `(x, y)` with the normal point and the `1 − D` of the last iterate, or `None` wherever
    /// the general iteration has a decision to make (a non-finite residual, a singular
    /// Jacobian, damage that would cross its converged value, the iteration cap), which then
    /// starts again from the same point.
    #[inline(always)]
    pub(crate) fn coupled_one<const TENSION: bool, const FAST: bool>(
        &self,
        old: &PairState,
        u_eta: f64,
        near: &Frozen,
        mut x: f64,
        mut y: f64,
    ) -> Option<OneSolution> {
        for _ in 0..self.max_iterations.min(COUPLED_MAX_ITERATIONS) {
            match self.coupled_one_iterate::<TENSION, FAST>(old, u_eta, near, x, y) {
                Iterate::Converged(solution) => return Some(solution),
                Iterate::Next((next_x, next_y)) => (x, y) = (next_x, next_y),
                Iterate::GiveUp => return None,
            }
        }
        None
    }

    /// [`Self::coupled_one`] for the plastic variable of `branch` from `start`, if there is
    /// one: the variable as a constant of each inlined copy.
    #[inline(always)]
    pub(crate) fn coupled_one_for<const FAST: bool>(
        &self,
        branch: PlasticBranch,
        old: &PairState,
        u_eta: f64,
        near: &Frozen,
        start: Option<(f64, f64)>,
    ) -> Option<OneSolution> {
        let (x, y) = start?;
        match branch {
            PlasticBranch::Compression => self.coupled_one::<false, FAST>(old, u_eta, near, x, y),
            PlasticBranch::Tension => self.coupled_one::<true, FAST>(old, u_eta, near, x, y),
        }
    }

    /// [`Self::coupled_one`] for two directions at once, in lockstep: each lane takes exactly
    /// the iterates (and so gives exactly the bits) of [`Self::coupled_one`] from its own
    /// start, and a lane that has converged or given up waits for the other. The two lanes'
    /// iterates are independent chains of divisions and polynomials next to each other in the
    /// instruction stream, which the processor overlaps (docs/performance.md).
    #[inline(always)]
    pub(crate) fn coupled_one_pair<const TENSION: bool, const FAST: bool>(
        &self,
        lanes: [(&PairState, f64, &Frozen); 2],
        start: [(f64, f64); 2],
    ) -> [Option<OneSolution>; 2] {
        let [(old0, u0, near0), (old1, u1, near1)] = lanes;
        let [(mut x0, mut y0), (mut x1, mut y1)] = start;
        let (mut out0, mut out1) = (None, None);
        let (mut live0, mut live1) = (true, true);
        for _ in 0..self.max_iterations.min(COUPLED_MAX_ITERATIONS) {
            if live0 {
                match self.coupled_one_iterate::<TENSION, FAST>(old0, u0, near0, x0, y0) {
                    Iterate::Converged(solution) => (out0, live0) = (Some(solution), false),
                    Iterate::Next((x, y)) => (x0, y0) = (x, y),
                    Iterate::GiveUp => live0 = false,
                }
            }
            if live1 {
                match self.coupled_one_iterate::<TENSION, FAST>(old1, u1, near1, x1, y1) {
                    Iterate::Converged(solution) => (out1, live1) = (Some(solution), false),
                    Iterate::Next((x, y)) => (x1, y1) = (x, y),
                    Iterate::GiveUp => live1 = false,
                }
            }
            if !(live0 || live1) {
                break;
            }
        }
        [out0, out1]
    }

    /// One iterate of [`Self::coupled_one`] at `(x, y)`.
    #[inline(always)]
    fn coupled_one_iterate<const TENSION: bool, const FAST: bool>(
        &self,
        old: &PairState,
        u_eta: f64,
        near: &Frozen,
        x: f64,
        y: f64,
    ) -> Iterate<OneSolution> {
        let tol_f = TOL * self.force_scale;
        let tol_e = TOL * self.energy_scale;
        let y0 = old.tan_d_eta;
        let branch = if TENSION { PlasticBranch::Tension } else { PlasticBranch::Compression };
        let hardening = branch.hardening(&self.p);
        let s = branch.u_el_slope();
        let (lambda_t, lambda_c) = branch.moved(old.lambda_t, old.lambda_c, x);
        let u = u_eta - lambda_t + lambda_c;
        let c = self.frozen_near::<FAST>(u, near);
        let (a, w) = self.one_minus_d_and_weight_near::<FAST>(old, y);
        let potential = self.plastic_potential::<FAST>(lambda_t, lambda_c);
        let r = c.damage_resistance::<FAST>();
        let damage =
            damage_threshold::<FAST>(damage_energy::<FAST>(c.psi::<FAST>(u), a, potential), r, y)
                * w;
        let slopes = self.potential_slopes::<FAST>(lambda_t, lambda_c);
        let dphi = branch.potential_slope(slopes);
        let f = c.force::<FAST>(u);
        let plastic = if TENSION {
            tension_threshold::<FAST>(f, a, dphi)
        } else {
            compression_threshold::<FAST>(f, a, dphi)
        };
        if !(damage.is_finite() && plastic.is_finite()) {
            return Iterate::GiveUp;
        }
        if damage.abs() <= tol_e && plastic.abs() <= tol_f {
            let n = NormalPoint {
                u_el: u,
                lambda_t,
                lambda_c,
                coef: c,
                active_t: false,
                active_c: false,
            };
            let other = branch.other().threshold(PlasticThresholds::at::<FAST>(f, a, slopes));
            return Iterate::Converged((x, y, n, a, other));
        }
        let da = -FRAC_2_PI * w;
        let damage_y = nmadd::<FAST>(
            2.0 * y * w,
            damage,
            mul_sub::<FAST>(2.0 * da, potential, 2.0 * r * y) * w,
        );
        let dr = c.damage_resistance_slope::<FAST>();
        let damage_x =
            nmadd::<FAST>(dr * s * y, y, madd::<FAST>(c.psi_slope::<FAST>(u), s, 2.0 * a * dphi))
                * w;
        let plastic_x = nmadd::<FAST>(2.0 * a, hardening, -c.force_slope::<FAST>(u));
        let plastic_y = -da * dphi;
        let det = mul_sub::<FAST>(plastic_x, damage_y, plastic_y * damage_x);
        if !(det.is_finite() && det != 0.0) {
            return Iterate::GiveUp;
        }
        let inv_det = 1.0 / det;
        let dx = mul_sub::<FAST>(damage, plastic_y, plastic * damage_y) * inv_det;
        let dy = mul_sub::<FAST>(plastic, damage_x, damage * plastic_x) * inv_det;
        let next = y + dy;
        if next.is_nan() || next <= y0 {
            return Iterate::GiveUp;
        }
        Iterate::Next((x + dx, next))
    }

    /// The Newton step of the coupled problem from `(x, y₀)`: the point `start` (the plastic
    /// increment `x` of `branch`) at the converged damage, where the damage residual is
    /// `residual0`. Its Jacobian needs only the start point's coefficients and slopes, so this
    /// costs a fraction of an iterate; it is the linearisation of the step about the converged
    /// state and, unlike the damage guess, accounts for the plastic increment from the start.
    /// `None` unless it moves damage up and stays finite.
    #[inline(always)]
    pub(crate) fn newton_from_start<const FAST: bool>(
        &self,
        old: &PairState,
        start: &NormalPoint,
        branch: PlasticBranch,
        x: f64,
        residual0: f64,
    ) -> Option<(f64, f64)> {
        let (u, c) = (start.u_el, &start.coef);
        let (y, a) = (old.tan_d_eta, old.one_minus_d_eta);
        let w = 1.0 / (1.0 + y * y);
        let da = -FRAC_2_PI * w;
        let potential = self.plastic_potential::<FAST>(start.lambda_t, start.lambda_c);
        let slopes = self.potential_slopes::<FAST>(start.lambda_t, start.lambda_c);
        let dphi = branch.potential_slope(slopes);
        let plastic =
            branch.threshold(PlasticThresholds::at::<FAST>(c.force::<FAST>(u), a, slopes));
        let r = c.damage_resistance::<FAST>();
        let s = branch.u_el_slope();
        let damage_y = nmadd::<FAST>(
            2.0 * y * w,
            residual0,
            mul_sub::<FAST>(2.0 * da, potential, 2.0 * r * y) * w,
        );
        let dr = c.damage_resistance_slope::<FAST>();
        let damage_x =
            nmadd::<FAST>(dr * s * y, y, madd::<FAST>(c.psi_slope::<FAST>(u), s, 2.0 * a * dphi))
                * w;
        let hardening = branch.hardening(&self.p);
        let plastic_x = nmadd::<FAST>(2.0 * a, hardening, -c.force_slope::<FAST>(u));
        let plastic_y = -da * dphi;
        let inv_det = 1.0 / mul_sub::<FAST>(plastic_x, damage_y, plastic_y * damage_x);
        let dx = mul_sub::<FAST>(residual0, plastic_y, plastic * damage_y) * inv_det;
        let dy = mul_sub::<FAST>(plastic, damage_x, residual0 * plastic_x) * inv_det;
        (dy > 0.0 && dx.is_finite() && dy.is_finite()).then_some((x + dx, y + dy))
    }

    /// The KKT conditions of a converged [`Self::coupled_one`] beyond its two residuals:
    /// `Some(result)` when they decide (accepted, or refused for the nested solve because the
    /// other plastic threshold is exceeded or damage did not grow), `None` when the plastic
    /// increment came out negative, which the general iteration handles (it drops the
    /// variable).
    #[inline(always)]
    fn accept_one<const FAST: bool>(
        &self,
        old: &PairState,
        branch: PlasticBranch,
        (x, y, mut n, _, other): OneSolution,
    ) -> Option<Option<(f64, f64, NormalPoint)>> {
        if x < 0.0 {
            return None;
        }
        if other > TOL * self.force_scale {
            return Some(None);
        }
        branch.mark_active(&mut n);
        // The stored 1 − D is its definition's, as everywhere else.
        Some((y > old.tan_d_eta).then(|| (y, one_minus_d_eta(y), n)))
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
    pub(crate) fn damage_coupled(
        &self,
        old: &PairState,
        u_eta: f64,
        start: &NormalPoint,
        branch: Option<PlasticBranch>,
        x: f64,
        residual0: f64,
    ) -> Option<(f64, f64, NormalPoint)> {
        self.damage_coupled_in::<false>(old, u_eta, start, branch, x, residual0)
    }

    /// [`Self::damage_coupled`] inlined, in the copy `FAST` ([`crate::isa`]).
    #[inline(always)]
    pub(crate) fn damage_coupled_in<const FAST: bool>(
        &self,
        old: &PairState,
        u_eta: f64,
        start: &NormalPoint,
        branch: Option<PlasticBranch>,
        x: f64,
        residual0: f64,
    ) -> Option<(f64, f64, NormalPoint)> {
        // The common case first: one plastic variable moving with damage, in the iteration
        // written for it, from the Newton step at the start point with the converged damage
        // (whose residuals and Jacobian the start point's coefficients already give).
        // One arm per branch, so that each inlined copy of the iteration knows its variable.
        let fast = match branch {
            Some(b @ PlasticBranch::Compression) => {
                let s = self.newton_from_start::<FAST>(old, start, b, x, residual0);
                self.coupled_one_for::<FAST>(b, old, u_eta, &start.coef, s)
            }
            Some(b @ PlasticBranch::Tension) => {
                let s = self.newton_from_start::<FAST>(old, start, b, x, residual0);
                self.coupled_one_for::<FAST>(b, old, u_eta, &start.coef, s)
            }
            None => None,
        };
        if FAST {
            self.damage_coupled_after_in::<true>(old, u_eta, start, branch, x, residual0, fast)
        } else {
            self.damage_coupled_after(old, u_eta, start, branch, x, residual0, fast)
        }
    }

    /// [`Self::damage_coupled`] after its first attempt, [`Self::coupled_one`] from the Newton
    /// step at the converged damage, gave `fast`: accepts it or goes on from the damage guess.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn damage_coupled_after(
        &self,
        old: &PairState,
        u_eta: f64,
        start: &NormalPoint,
        branch: Option<PlasticBranch>,
        x: f64,
        residual0: f64,
        fast: Option<OneSolution>,
    ) -> Option<(f64, f64, NormalPoint)> {
        self.damage_coupled_after_in::<false>(old, u_eta, start, branch, x, residual0, fast)
    }

    /// [`Self::damage_coupled_after`] inlined, in the copy `FAST`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn damage_coupled_after_in<const FAST: bool>(
        &self,
        old: &PairState,
        u_eta: f64,
        start: &NormalPoint,
        mut branch: Option<PlasticBranch>,
        mut x: f64,
        residual0: f64,
        fast: Option<OneSolution>,
    ) -> Option<(f64, f64, NormalPoint)> {
        let tol_f = TOL * self.force_scale;
        let tol_e = TOL * self.energy_scale;
        let y0 = old.tan_d_eta;
        if let (Some(solved), Some(b)) = (fast, branch) {
            if let Some(done) = self.accept_one::<FAST>(old, b, solved) {
                return done;
            }
        }
        // Otherwise from the damage the start point's energy calls for.
        let c = &start.coef;
        let guess = self.damage_guess::<FAST>(old, start);
        // Without a usable guess (e.g. at y0 by rounding), one Newton-like step from y0
        // with the curvature of −r y² alone.
        let mut y = if guess > y0 {
            guess
        } else {
            y0 + residual0 / (c.damage_resistance::<FAST>() * (2.0 * y0).max(1e-3))
        };
        if !(y > y0 && y.is_finite()) {
            return None;
        }
        let fast = branch
            .and_then(|b| self.coupled_one_for::<FAST>(b, old, u_eta, &start.coef, Some((x, y))));
        if let (Some(solved), Some(b)) = (fast, branch) {
            if let Some(done) = self.accept_one::<FAST>(old, b, solved) {
                return done;
            }
        }
        // The general iteration decides everything else.
        let (mut switches, mut clamps) = (0, 0);
        for _ in 0..self.max_iterations.min(COUPLED_MAX_ITERATIONS) {
            let k = self.coupled_at(old, u_eta, branch, x, y);
            if !(k.damage.is_finite() && k.plastic.is_finite()) {
                return None;
            }
            if k.damage.abs() <= tol_e && k.plastic.abs() <= tol_f {
                let mut n = k.n;
                match branch {
                    None if E::PLASTICITY && k.thresholds.c > tol_f => {
                        branch = Some(PlasticBranch::Compression);
                    }
                    None if E::PLASTICITY && k.thresholds.t > tol_f => {
                        branch = Some(PlasticBranch::Tension);
                    }
                    Some(b) if b.other().threshold(k.thresholds) > tol_f => return None,
                    _ if x < 0.0 => (branch, x) = (None, 0.0),
                    _ => {
                        if let Some(b) = branch {
                            b.mark_active(&mut n);
                        }
                        // The stored 1 − D is its definition's, as everywhere else.
                        return (y > y0).then(|| (y, one_minus_d_eta(y), n));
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
            // Cramer's rule with one division.
            let inv_det = 1.0 / det;
            let dx = (k.damage * k.plastic_y - k.plastic * k.damage_y) * inv_det;
            let dy = (k.plastic * k.damage_x - k.damage * k.plastic_x) * inv_det;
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
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::step::Step;
    use crate::{EffectSet, Elastic, Full, PairLaw, Specimen};

    /// The update as it was before the coupled Newton iteration: plasticity at the old
    /// damage, then the nested bracketed damage solve. An independent path to the same KKT
    /// solution.
    fn nested<E: Effects>(
        law: &GmaLaw<E>,
        old: &PairState,
        u_eta: f64,
        u_tau_sq: f64,
    ) -> (PairState, f64) {
        let step = Step { old, u_eta, u_tau_sq };
        let trial = law.normal_at(u_eta, old.lambda_t, old.lambda_c);
        let mut n = law.plastic_from(old.one_minus_d_eta, &trial, &step).unwrap();
        let mut new = *old;
        if E::NORMAL_DAMAGE {
            let (residual, _) = law.damage_residual(old.tan_d_eta, old.one_minus_d_eta, &n);
            if residual > TOL * law.energy_scale {
                let (y, a, solved) = law.damage_nested(&step, &trial, n, residual).unwrap();
                (new.tan_d_eta, new.one_minus_d_eta, n) = (y, a, solved);
            }
        }
        new.lambda_t = n.lambda_t;
        new.lambda_c = n.lambda_c;
        (new, new.one_minus_d_eta * n.coef.force::<false>(n.u_el))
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
                assert_eq!(fast.one_minus_d_eta, one_minus_d_eta(fast.tan_d_eta));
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
}
