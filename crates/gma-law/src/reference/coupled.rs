//! The coupled Newton iteration: normal damage (Eqn. 49) and the plastic variable active with
//! it (Eqn. 51 or 52) solved at once, on both residuals of the KKT table of docs/model.md §3.
//!
//! This is the fast path of the damage solve. It starts from the trial state (or from the
//! plastic solution at the old damage) and keeps its result only if it satisfies every KKT
//! condition; otherwise the bracketed nested solve of [`super::damage`] takes over. Where the
//! solution is unique both give the same state to the solver tolerance (the test below
//! compares them on 8000 seeded steps per effect set). Within an update the frozen
//! coefficients and `1 − D` of the iterates follow from the trial state's by the addition
//! theorem of `atan`, so an update costs one library `atan` and one `atan2`
//! (`docs/performance.md`).

use std::f64::consts::FRAC_2_PI;

use super::coefficients::Frozen;
use super::damage::one_minus_d_eta;
use super::law::TOL;
use super::plastic::PlasticBranch;
use super::residuals::{NormalPoint, PlasticThresholds};
use super::{Effects, GmaLaw, PairState};

/// The most iterations of the coupled damage–plasticity Newton before the nested bracketed
/// solve takes over.
const COUPLED_MAX_ITERATIONS: usize = 12;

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
    /// at fixed `u_el`) and `y = tan(πD/2)`. The coefficients come from those of `near` and
    /// `1 − D` from the converged value by addition theorems ([`Self::frozen_near`],
    /// [`Self::one_minus_d_near`]), so an iterate close to both costs no library call.
    fn coupled_at(
        &self,
        old: &PairState,
        near: &Frozen,
        u_eta: f64,
        branch: Option<PlasticBranch>,
        x: f64,
        y: f64,
    ) -> Coupled {
        let (lambda_t, lambda_c) = match branch {
            None => (old.lambda_t, old.lambda_c),
            Some(b) => b.moved(old.lambda_t, old.lambda_c, x),
        };
        let n = self.normal_near(u_eta, lambda_t, lambda_c, near);
        let (u, c) = (n.u_el, &n.coef);
        let a = self.one_minus_d_near(old, y);
        let row = self.damage_row(y, a, &n);
        let (w, r) = (row.weight, row.resistance);
        let da = -FRAC_2_PI * w;
        let damage = row.weighted();
        let damage_y = (2.0 * da * row.potential - 2.0 * r * y) * w - 2.0 * y * w * damage;
        let slopes = self.potential_slopes(lambda_t, lambda_c);
        let thresholds = PlasticThresholds::at(c.force(u), a, slopes);
        let (plastic, plastic_x, plastic_y, damage_x) = match branch {
            None => (0.0, 1.0, 0.0, 0.0),
            Some(b) => {
                let (phi, dphi) = (b.threshold(thresholds), b.potential_slope(slopes));
                let s = b.u_el_slope();
                let dr = c.damage_resistance_slope();
                let damage_x = (c.psi_slope(u) * s + 2.0 * a * dphi - dr * s * y * y) * w;
                let plastic_x = -c.force_slope(u) - 2.0 * a * b.hardening(&self.p);
                (phi, plastic_x, -da * dphi, damage_x)
            }
        };
        Coupled { n, thresholds, plastic, plastic_x, plastic_y, damage, damage_x, damage_y }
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
        mut branch: Option<PlasticBranch>,
        mut x: f64,
        residual0: f64,
    ) -> Option<(f64, f64, NormalPoint)> {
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
            y0 + residual0 / (c.damage_resistance() * (2.0 * y0).max(1e-3))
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
                        // The stored 1 − D is the library's, as everywhere else.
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
}
