//! The residuals of the KKT table of docs/model.md §3, one function per row — `λ_c`
//! (Eqn. 52), `λ_t` (Eqn. 51), `D_η` (Eqn. 49), `D_τ` (Eqns. 50, 57) — and the pieces they
//! share: the plastic potential `Φ` and its slopes, the plastic Jacobian, and the point of the
//! normal problem they are evaluated at.
//!
//! Every solve, the KKT audit and the consistent tangent use these definitions; none writes a
//! threshold out again. The tests audit updates against their own transcription of the table
//! (`tests/kkt.rs`), so a sign error here cannot pass unseen.

use crate::coefficients::{Frozen, madd, nmadd};
use crate::{Effects, GmaLaw};

/// The normal problem at given plastic variables: the elastic displacement
/// `u_el = u_η − λ_t + λ_c`, its frozen coefficients, and which plastic variables were solved
/// for to get there.
#[derive(Debug, Clone, Copy)]
pub(crate) struct NormalPoint {
    /// `u_el` (m).
    pub(crate) u_el: f64,
    /// `λ_t` (m).
    pub(crate) lambda_t: f64,
    /// `λ_c` (m).
    pub(crate) lambda_c: f64,
    /// The frozen coefficients at `u_el`.
    pub(crate) coef: Frozen,
    /// `λ_t` was solved for (its threshold is zero here).
    pub(crate) active_t: bool,
    /// `λ_c` was solved for (its threshold is zero here).
    pub(crate) active_c: bool,
}

/// The slopes of the plastic potential, `∂Φ/∂λ_c` and `∂Φ/∂λ_t`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PotentialSlopes {
    /// `∂Φ/∂λ_c = σ_c + 2σ_cc λ_c + σ_tc λ_t`.
    pub(crate) c: f64,
    /// `∂Φ/∂λ_t = σ_t + 2σ_tt λ_t + σ_tc λ_c`.
    pub(crate) t: f64,
}

/// The row `λ_c` (Eqn. 52): `φ_c = −f(u_el) − (1 − D_η) ∂Φ/∂λ_c`, from `f = f(u_el)`,
/// `a = 1 − D_η` and `slope_c = ∂Φ/∂λ_c`.
#[inline(always)]
pub(crate) fn compression_threshold<const FAST: bool>(f: f64, a: f64, slope_c: f64) -> f64 {
    nmadd::<FAST>(a, slope_c, -f)
}

/// The row `λ_t` (Eqn. 51): `φ_t = f(u_el) − (1 − D_η) ∂Φ/∂λ_t`, from `f = f(u_el)`,
/// `a = 1 − D_η` and `slope_t = ∂Φ/∂λ_t`.
#[inline(always)]
pub(crate) fn tension_threshold<const FAST: bool>(f: f64, a: f64, slope_t: f64) -> f64 {
    nmadd::<FAST>(a, slope_t, f)
}

/// Both plastic thresholds at one point.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlasticThresholds {
    /// `φ_c` (Eqn. 52).
    pub(crate) c: f64,
    /// `φ_t` (Eqn. 51).
    pub(crate) t: f64,
}

impl PlasticThresholds {
    /// Thresholds that no plastic variable exceeds (plasticity switched off).
    pub(crate) const NEVER: Self = Self { c: f64::NEG_INFINITY, t: f64::NEG_INFINITY };

    /// Both thresholds from `f = f(u_el)`, `a = 1 − D_η` and the potential's slopes.
    #[inline(always)]
    pub(crate) fn at<const FAST: bool>(f: f64, a: f64, slopes: PotentialSlopes) -> Self {
        Self {
            c: compression_threshold::<FAST>(f, a, slopes.c),
            t: tension_threshold::<FAST>(f, a, slopes.t),
        }
    }
}

/// The derivatives of `(φ_c, φ_t)` in `(λ_c, λ_t)` at fixed damage: symmetric, and negative
/// definite while `Φ` is strictly convex.
#[derive(Debug, Clone, Copy)]
pub(crate) struct PlasticJacobian {
    /// `∂φ_c/∂λ_c = −f′ − 2(1 − D_η)σ_cc`.
    pub(crate) cc: f64,
    /// `∂φ_t/∂λ_t = −f′ − 2(1 − D_η)σ_tt`.
    pub(crate) tt: f64,
    /// `∂φ_c/∂λ_t = ∂φ_t/∂λ_c = f′ − (1 − D_η)σ_tc`.
    pub(crate) ct: f64,
}

/// The energy part of the `D_η` row, `ψ(u_el) + 2(1 − D_η) Φ`, from `psi = ψ(u_el)`,
/// `a = 1 − D_η` and `potential = Φ`.
#[inline(always)]
pub(crate) fn damage_energy<const FAST: bool>(psi: f64, a: f64, potential: f64) -> f64 {
    madd::<FAST>(2.0 * a, potential, psi)
}

/// The row `D_η` (Eqn. 49, as ∂(U + W)/∂D_η; docs/model.md §9.1):
/// `φ_D = ψ(u_el) + 2(1 − D_η) Φ − ½ k_η B_η² tan²(πD_η/2)`, from its energy part
/// ([`damage_energy`]), the damage resistance `½ k_η B_η²` ([`Frozen::damage_resistance`]) and
/// `y = tan(πD_η/2)`.
#[inline(always)]
pub(crate) fn damage_threshold<const FAST: bool>(energy: f64, resistance: f64, y: f64) -> f64 {
    nmadd::<FAST>(resistance * y, y, energy)
}

/// The row `D_τ` (Eqns. 50, 57) in closed form: the history variable `κ = u_τ / B_τ(u_el)`
/// the displacement calls for, from `u_τ²`; `D_τ = max(D_τ,old, 1 − exp(−κ))`.
#[inline]
pub(crate) fn tangential_damage_history(u_tau_sq: f64, b_tau: f64) -> f64 {
    u_tau_sq.sqrt() / b_tau
}

/// The parts of the `D_η` row at one point, as the damage solves weight and differentiate it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct DamageRow {
    /// The weight `cos²(πD_η/2) = 1/(1 + y²)`.
    pub(crate) weight: f64,
    /// `Φ` at the point.
    pub(crate) potential: f64,
    /// `½ k_η B_η²`.
    pub(crate) resistance: f64,
    /// `φ_D` ([`damage_threshold`]).
    pub(crate) threshold: f64,
}

impl DamageRow {
    /// The residual the damage solves drive to zero: `cos²(πD_η/2) φ_D`, an equivalent
    /// threshold (same sign, same zero) that stays bounded as `D_η → 1` (docs/model.md §3).
    #[inline]
    pub(crate) fn weighted(&self) -> f64 {
        self.threshold * self.weight
    }
}

impl<E: Effects> GmaLaw<E> {
    /// The plastic potential `Φ = σ_t λ_t + σ_c λ_c + σ_tt λ_t² + σ_cc λ_c² + σ_tc λ_t λ_c`
    /// (docs/model.md §3, without the `(1 − D_η)²` of `W_pl`).
    #[inline(always)]
    pub(crate) fn plastic_potential<const FAST: bool>(&self, lambda_t: f64, lambda_c: f64) -> f64 {
        let p = &self.p;
        madd::<FAST>(
            lambda_t,
            madd::<FAST>(p.sigma_tc, lambda_c, madd::<FAST>(p.sigma_tt, lambda_t, p.sigma_t)),
            lambda_c * madd::<FAST>(p.sigma_cc, lambda_c, p.sigma_c),
        )
    }

    /// `∂Φ/∂λ_c` and `∂Φ/∂λ_t`.
    #[inline(always)]
    pub(crate) fn potential_slopes<const FAST: bool>(
        &self,
        lambda_t: f64,
        lambda_c: f64,
    ) -> PotentialSlopes {
        let p = &self.p;
        PotentialSlopes {
            c: madd::<FAST>(
                p.sigma_tc,
                lambda_t,
                madd::<FAST>(2.0 * p.sigma_cc, lambda_c, p.sigma_c),
            ),
            t: madd::<FAST>(
                p.sigma_tc,
                lambda_c,
                madd::<FAST>(2.0 * p.sigma_tt, lambda_t, p.sigma_t),
            ),
        }
    }

    /// `φ_c` and `φ_t` at `n` with `1 − D_η = a`.
    #[inline(always)]
    pub(crate) fn plastic_thresholds<const FAST: bool>(
        &self,
        a: f64,
        n: &NormalPoint,
    ) -> PlasticThresholds {
        let f = n.coef.force::<FAST>(n.u_el);
        PlasticThresholds::at::<FAST>(f, a, self.potential_slopes::<FAST>(n.lambda_t, n.lambda_c))
    }

    /// The plastic Jacobian from `f′(u_el)` and `a = 1 − D_η`.
    #[inline]
    pub(crate) fn plastic_jacobian(&self, a: f64, force_slope: f64) -> PlasticJacobian {
        let p = &self.p;
        PlasticJacobian {
            cc: -force_slope - 2.0 * a * p.sigma_cc,
            tt: -force_slope - 2.0 * a * p.sigma_tt,
            ct: force_slope - a * p.sigma_tc,
        }
    }

    /// The `D_η` row at `n` with `y = tan(πD_η/2)` and `a = 1 − D_η`.
    #[inline]
    pub(crate) fn damage_row(&self, y: f64, a: f64, n: &NormalPoint) -> DamageRow {
        self.damage_row_weighted::<false>(y, a, 1.0 / (1.0 + y * y), n)
    }

    /// [`Self::damage_row`] with its weight `1/(1 + y²)` already known.
    #[inline(always)]
    pub(crate) fn damage_row_weighted<const FAST: bool>(
        &self,
        y: f64,
        a: f64,
        weight: f64,
        n: &NormalPoint,
    ) -> DamageRow {
        let potential = self.plastic_potential::<FAST>(n.lambda_t, n.lambda_c);
        let energy = damage_energy::<FAST>(n.coef.psi::<FAST>(n.u_el), a, potential);
        let resistance = n.coef.damage_resistance::<FAST>();
        let threshold = damage_threshold::<FAST>(energy, resistance, y);
        DamageRow { weight, potential, resistance, threshold }
    }

    /// The normal problem at `(λ_t, λ_c)` for the displacement `u_η`.
    #[inline]
    pub(crate) fn normal_at(&self, u_eta: f64, lambda_t: f64, lambda_c: f64) -> NormalPoint {
        let u_el = u_eta - lambda_t + lambda_c;
        let coef = self.frozen(u_el);
        NormalPoint { u_el, lambda_t, lambda_c, coef, active_t: false, active_c: false }
    }

    /// As [`Self::normal_at`], with the coefficients from those at a nearby `u_el`
    /// ([`Self::frozen_near`]).
    #[inline(always)]
    pub(crate) fn normal_near<const FAST: bool>(
        &self,
        u_eta: f64,
        lambda_t: f64,
        lambda_c: f64,
        near: &Frozen,
    ) -> NormalPoint {
        let u_el = u_eta - lambda_t + lambda_c;
        let coef = self.frozen_near::<FAST>(u_el, near);
        NormalPoint { u_el, lambda_t, lambda_c, coef, active_t: false, active_c: false }
    }

    /// As [`Self::normal_at`], with the coefficients from the table of the switch's angles
    /// ([`Self::frozen_fast`]).
    #[inline(always)]
    pub(crate) fn normal_fast<const FAST: bool>(
        &self,
        u_eta: f64,
        lambda_t: f64,
        lambda_c: f64,
    ) -> NormalPoint {
        let u_el = u_eta - lambda_t + lambda_c;
        let coef = self.frozen_fast::<FAST>(u_el);
        NormalPoint { u_el, lambda_t, lambda_c, coef, active_t: false, active_c: false }
    }
}
