//! Normal damage: the `D_η` row of the KKT table (Eqn. 49) solved with plasticity re-solved
//! at each damage, by a bracketed Newton iteration in `y = tan(πD_η/2)` (docs/model.md §3,
//! "Normal damage").
//!
//! The residual is the weighted threshold `cos²(πD/2) φ_D` ([`crate::residuals::DamageRow`]),
//! which stays bounded as `D → 1`; its derivative in `y` includes the sensitivity of the
//! plastic solution to the damage. The bracketed solve here is the safeguard of the coupled
//! Newton iteration of [`crate::coupled`], which is tried first. Damage is solved in
//! `y ∈ [y_old, ∞)`, with `1 − D = (2/π) atan2(1, y)` (never a subtraction), so no iterate
//! reaches the spurious roots of the periodic `tan²`.

use std::f64::consts::FRAC_2_PI;

use crate::coefficients::{ATAN_SMALL_MAX, atan_small, two_over_pi_atan2_one};
use crate::plastic::PlasticBranch;
use crate::residuals::{NormalPoint, damage_energy, damage_threshold};
use crate::step::{Step, TOL};
use crate::{Effects, GmaLaw, LawError, PairState};

/// `1 − D_η = (2/π) atan2(1, y)` from `y = tan(πD_η/2) ≥ 0`, without a subtraction, by the
/// switch's table of the library's arctangents (within 2 ulp of the library's `atan2`;
/// [`two_over_pi_atan2_one`]).
#[inline]
pub(crate) fn one_minus_d_eta(y: f64) -> f64 {
    two_over_pi_atan2_one(y)
}

impl<E: Effects> GmaLaw<E> {
    /// The damage residual `cos²(πD/2) φ_D` at `y` for the plastic solution `n` with
    /// `a = 1 − D`, and its derivative in `y`, including the sensitivity of the active plastic
    /// variables of `n` to the damage.
    pub(crate) fn damage_residual(&self, y: f64, a: f64, n: &NormalPoint) -> (f64, f64) {
        let (u, c) = (n.u_el, &n.coef);
        let row = self.damage_row(y, a, n);
        let (w, r) = (row.weight, row.resistance);
        let da = -FRAC_2_PI * w;

        // Sensitivity of the plastic solution to a: J dλ = ∂Φ/∂λ · da.
        let (mut dlc, mut dlt) = (0.0, 0.0);
        let slopes = self.potential_slopes::<false>(n.lambda_t, n.lambda_c);
        if n.active_c || n.active_t {
            let j = self.plastic_jacobian(a, c.force_slope::<false>(u));
            match (n.active_c, n.active_t) {
                (true, false) => dlc = slopes.c * da / j.cc,
                (false, true) => dlt = slopes.t * da / j.tt,
                _ => {
                    let det = j.cc * j.tt - j.ct * j.ct;
                    dlc = (slopes.c * da * j.tt - j.ct * slopes.t * da) / det;
                    dlt = (j.cc * slopes.t * da - j.ct * slopes.c * da) / det;
                }
            }
        }
        let du = dlc - dlt;
        let de = c.psi_slope::<false>(u) * du
            + 2.0 * da * row.potential
            + 2.0 * a * (slopes.c * dlc + slopes.t * dlt);
        let dr = c.damage_resistance_slope::<false>() * du;
        let derivative = (de - dr * y * y - 2.0 * r * y - 2.0 * y * w * row.threshold) * w;
        (row.weighted(), derivative)
    }

    /// Solves normal damage (with plasticity re-solved at each trial damage) from the
    /// converged state of `step`. Returns `(y, 1 − D, normal solution)`.
    ///
    /// `trial` holds the converged plastic variables at the new `u_η`, `start` the plastic
    /// solution at the old damage, where the damage residual is `residual0 > 0`. The coupled
    /// Newton iteration ([`Self::damage_coupled`]) is tried first; the nested bracketed solve
    /// ([`Self::damage_nested`]) is the safeguard.
    pub(crate) fn damage(
        &self,
        step: &Step,
        trial: &NormalPoint,
        start: NormalPoint,
        residual0: f64,
    ) -> Result<(f64, f64, NormalPoint), LawError> {
        let old = step.old;
        let moving = match (start.active_c, start.active_t) {
            (false, false) => Some((None, 0.0)),
            (true, false) => {
                Some((Some(PlasticBranch::Compression), start.lambda_c - old.lambda_c))
            }
            (false, true) => Some((Some(PlasticBranch::Tension), start.lambda_t - old.lambda_t)),
            (true, true) => None,
        };
        let coupled = moving.and_then(|(branch, x)| {
            self.damage_coupled(old, step.u_eta, &start, branch, x, residual0)
        });
        match coupled {
            Some(solved) => Ok(solved),
            None => self.damage_nested(step, trial, start, residual0),
        }
    }

    /// The bracketed nested solve of normal damage: a safeguarded Newton iteration on the
    /// damage residual in `y`, each evaluation re-solving plasticity at that damage from the
    /// converged plastic variables (the irreversibility of a staggered iteration is against
    /// the converged state, not the iterate). The arguments are those of [`Self::damage`].
    pub(crate) fn damage_nested(
        &self,
        step: &Step,
        trial: &NormalPoint,
        start: NormalPoint,
        residual0: f64,
    ) -> Result<(f64, f64, NormalPoint), LawError> {
        let trial = *trial;
        let y0 = step.old.tan_d_eta;
        // The root if neither the energy nor the plastic state moved with D: a good first
        // upper end, since both decrease as damage grows.
        // A NaN guess (e0/r0 undefined) or one at y0 by rounding falls back to a nudge.
        let guess = self.damage_guess::<false>(step.old, &start);
        let hi = if guess > y0 { guess } else { y0 + f64::EPSILON * y0.max(1.0) };
        let mut last = (f64::NAN, start);
        let g = |y: f64| -> Result<(f64, f64), LawError> {
            let a = one_minus_d_eta(y);
            let n = self.plastic_from(a, &trial, step)?;
            last = (y, n);
            Ok(self.damage_residual(y, a, &n))
        };
        let root = self.root(g, y0, residual0, hi, self.energy_scale, "d_eta", step)?;
        let a = one_minus_d_eta(root.x);
        let n = if last.0 == root.x { last.1 } else { self.plastic_from(a, &trial, step)? };
        Ok((root.x, a, n))
    }

    /// `y = √(e/r)`, the root of the damage residual at `n` if neither the energy
    /// `e = ψ + 2(1 − D_old)Φ` nor the resistance `r = ½ k_η B_η²` moved with damage (both
    /// fall as it grows, so this lies above the root when plasticity does not move).
    #[inline(always)]
    pub(crate) fn damage_guess<const FAST: bool>(&self, old: &PairState, n: &NormalPoint) -> f64 {
        let c = &n.coef;
        let potential = self.plastic_potential::<FAST>(n.lambda_t, n.lambda_c);
        let e0 = damage_energy::<FAST>(c.psi::<FAST>(n.u_el), old.one_minus_d_eta, potential);
        (e0 / c.damage_resistance::<FAST>()).sqrt()
    }

    /// [`Self::damage_exceeded`] in the copy `FAST` ([`crate::isa`]): inlined there.
    #[inline(always)]
    pub(crate) fn damage_exceeded_in<const FAST: bool>(
        &self,
        old: &PairState,
        n: &NormalPoint,
    ) -> Option<f64> {
        if FAST { self.damage_exceeded_body::<FAST>(old, n) } else { self.damage_exceeded(old, n) }
    }

    /// The damage residual at `n` with the damage of `old`, if it exceeds the tolerance: the
    /// sign of the residual, without its derivative.
    #[inline]
    pub(crate) fn damage_exceeded(&self, old: &PairState, n: &NormalPoint) -> Option<f64> {
        self.damage_exceeded_body::<false>(old, n)
    }

    /// The body of [`Self::damage_exceeded`].
    #[inline(always)]
    fn damage_exceeded_body<const FAST: bool>(
        &self,
        old: &PairState,
        n: &NormalPoint,
    ) -> Option<f64> {
        let (y, c) = (old.tan_d_eta, &n.coef);
        let potential = self.plastic_potential::<FAST>(n.lambda_t, n.lambda_c);
        let energy = damage_energy::<FAST>(c.psi::<FAST>(n.u_el), old.one_minus_d_eta, potential);
        let excess = damage_threshold::<FAST>(energy, c.damage_resistance::<FAST>(), y);
        // `excess / (1 + y²) > tol`, without the division unless it is.
        let w = 1.0 + y * y;
        (excess > TOL * self.energy_scale * w).then(|| excess / w)
    }

    /// `1 − D` as [`Self::one_minus_d_near`] and the weight `cos²(πD/2) = 1/(1 + y²)`, with one
    /// division for both: `q = 1/((1 + y y₀)(1 + y²))` gives the argument `(y − y₀)(1 + y²) q`
    /// and the weight `(1 + y y₀) q` (two divisions where the product is not finite).
    #[inline(always)]
    pub(crate) fn one_minus_d_and_weight_near<const FAST: bool>(
        &self,
        old: &PairState,
        y: f64,
    ) -> (f64, f64) {
        let y0 = old.tan_d_eta;
        let (den, one_plus_y2) = (1.0 + y * y0, 1.0 + y * y);
        let product = den * one_plus_y2;
        if !product.is_finite() {
            return (self.one_minus_d_near::<FAST>(old, y), 1.0 / one_plus_y2);
        }
        let q = 1.0 / product;
        let z = (y - y0) * one_plus_y2 * q;
        let a = if z.abs() <= ATAN_SMALL_MAX {
            old.one_minus_d_eta - FRAC_2_PI * atan_small::<FAST>(z)
        } else {
            one_minus_d_eta(y)
        };
        (a, den * q)
    }

    /// `1 − D = (2/π) atan2(1, y)` from the converged `y₀` and `1 − D₀`:
    /// `atan2(1, y) = atan2(1, y₀) − atan((y − y₀)/(1 + y y₀))` for `y, y₀ ≥ 0`, whose second
    /// term has a small argument within one update ([`atan_small`]).
    #[inline(always)]
    pub(crate) fn one_minus_d_near<const FAST: bool>(&self, old: &PairState, y: f64) -> f64 {
        let z = (y - old.tan_d_eta) / (1.0 + y * old.tan_d_eta);
        if z.abs() <= ATAN_SMALL_MAX {
            old.one_minus_d_eta - FRAC_2_PI * atan_small::<FAST>(z)
        } else {
            one_minus_d_eta(y)
        }
    }
}
