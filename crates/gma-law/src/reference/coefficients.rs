//! The frozen coefficients of a direction at one `u_el` — the regularised tension/compression
//! switch `H` and Eqns. 21, 22, 35, 36 of docs/model.md §2 — and the undamaged normal spring
//! `f`, `ψ` they define.
//!
//! The coefficients are frozen in the force and the energy, but every residual is a function
//! of `u_el` through them, so their derivatives in `u_el` are carried along for the Newton
//! iterations and the consistent tangent. Within one update the switch's `atan(u_el/α)` of an
//! iterate follows from the trial state's by the addition theorem ([`GmaLaw::frozen_near`]),
//! so an update costs one library `atan`.

use std::f64::consts::FRAC_1_PI;

use super::{Effects, GmaLaw};

/// The frozen coefficients at one `u_el`, with their derivatives in `u_el`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Frozen {
    /// `k_η(u_el) = k_c + (k_t − k_c) H(u_el)` (Eqn. 21).
    pub(crate) k_eta: f64,
    /// `dk_η/du_el`.
    pub(crate) dk_eta: f64,
    /// `k_ηη = k_nn k_η / L²` (Eqn. 22), zero without Duffing stiffening.
    pub(crate) k_eta_eta: f64,
    /// `dk_ηη/du_el`.
    pub(crate) dk_eta_eta: f64,
    /// `B_η(u_el) = B_c + (B_t − B_c) H(u_el)` (Eqn. 35).
    pub(crate) b_eta: f64,
    /// `dB_η/du_el`.
    pub(crate) db_eta: f64,
    /// `B_τ(u_el) = B_τ0 [α₁ + (1 − α₁) H(u_el)]` (Eqn. 36).
    pub(crate) b_tau: f64,
    /// `dB_τ/du_el` (used by the consistent tangent only).
    pub(crate) db_tau: f64,
    /// The `u_el` these are the coefficients of.
    u_el: f64,
    /// `atan(u_el/α)` (zero without the switch): the reference for coefficients at a nearby
    /// `u_el`.
    angle: f64,
}

impl Frozen {
    /// The undamaged normal force `f(u) = k_η u + k_ηη u³` (docs/model.md §2).
    #[inline]
    pub(crate) fn force(&self, u: f64) -> f64 {
        u * (self.k_eta + self.k_eta_eta * u * u)
    }

    /// `f′(u) = df/du`, including the variation of the frozen coefficients.
    #[inline]
    pub(crate) fn force_slope(&self, u: f64) -> f64 {
        let u2 = u * u;
        self.k_eta + 3.0 * self.k_eta_eta * u2 + u * (self.dk_eta + self.dk_eta_eta * u2)
    }

    /// The undamaged normal energy `ψ(u) = ½ k_η u² + ¼ k_ηη u⁴` (docs/model.md §3).
    #[inline]
    pub(crate) fn psi(&self, u: f64) -> f64 {
        let u2 = u * u;
        u2 * (0.5 * self.k_eta + 0.25 * self.k_eta_eta * u2)
    }

    /// `ψ′(u) = dψ/du`, including the variation of the frozen coefficients.
    #[inline]
    pub(crate) fn psi_slope(&self, u: f64) -> f64 {
        let u2 = u * u;
        self.force(u) + u2 * (0.5 * self.dk_eta + 0.25 * self.dk_eta_eta * u2)
    }

    /// The damage resistance `½ k_η B_η²`: the factor of `tan²(πD_η/2)` in the `D_η` row of
    /// the KKT table (Eqn. 49) and of the potential `W_D^η` (docs/model.md §3).
    #[inline]
    pub(crate) fn damage_resistance(&self) -> f64 {
        0.5 * self.k_eta * self.b_eta * self.b_eta
    }

    /// `d(½ k_η B_η²)/du_el`.
    #[inline]
    pub(crate) fn damage_resistance_slope(&self) -> f64 {
        0.5 * (self.dk_eta * self.b_eta * self.b_eta + 2.0 * self.k_eta * self.b_eta * self.db_eta)
    }
}

/// [`atan_small`] is used for arguments up to this size: there its series, cut after the
/// `z¹³` term, is exact to far below one rounding (the first omitted term is
/// `z¹⁵/15 ≤ 5.6e-23 z`).
pub(crate) const ATAN_SMALL_MAX: f64 = 1.0 / 32.0;

/// `atan z` for `|z| ≤ ATAN_SMALL_MAX` by its Taylor series, in Horner form.
#[inline]
pub(crate) fn atan_small(z: f64) -> f64 {
    let z2 = z * z;
    let tail = 1.0 / 11.0 - z2 * (1.0 / 13.0);
    let tail = 1.0 / 9.0 - z2 * tail;
    let tail = 1.0 / 7.0 - z2 * tail;
    let tail = 1.0 / 5.0 - z2 * tail;
    let tail = 1.0 / 3.0 - z2 * tail;
    z - z * z2 * tail
}

impl<E: Effects> GmaLaw<E> {
    /// The frozen coefficients at `u` (one `atan`, or none without the switch).
    #[inline]
    pub(crate) fn frozen(&self, u: f64) -> Frozen {
        let angle = if E::TENSION_COMPRESSION { (u / self.p.alpha).atan() } else { 0.0 };
        self.frozen_with_angle(u, angle)
    }

    /// The frozen coefficients at `u`, from those at a nearby `u_el` (`near`): the angle
    /// `atan(u/α)` follows from the addition theorem,
    /// `atan(u/α) = atan(u₀/α) + atan(α(u − u₀)/(α² + u u₀))` (exact while `α² + u u₀ > 0`),
    /// whose second term has a small argument within one update and is a short series
    /// ([`atan_small`]). Falls back to the library `atan` otherwise.
    #[inline]
    pub(crate) fn frozen_near(&self, u: f64, near: &Frozen) -> Frozen {
        if !E::TENSION_COMPRESSION {
            return self.frozen_with_angle(u, 0.0);
        }
        let alpha = self.p.alpha;
        let den = alpha * alpha + u * near.u_el;
        let z = alpha * (u - near.u_el) / den;
        let angle = if den > 0.0 && z.abs() <= ATAN_SMALL_MAX {
            near.angle + atan_small(z)
        } else {
            (u / alpha).atan()
        };
        self.frozen_with_angle(u, angle)
    }

    /// The frozen coefficients at `u` with `angle = atan(u/α)` already known: the switch
    /// `H = ½ + angle/π` interpolates between the compression and tension values (Eqns. 21,
    /// 35, 36); without the switch the compression values hold everywhere.
    #[inline]
    fn frozen_with_angle(&self, u: f64, angle: f64) -> Frozen {
        let p = &self.p;
        let (k_eta, dk_eta, b_eta, db_eta, b_tau, db_tau) = if E::TENSION_COMPRESSION {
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
        Frozen {
            k_eta,
            dk_eta,
            k_eta_eta: self.knn_over_l2 * k_eta,
            dk_eta_eta: self.knn_over_l2 * dk_eta,
            b_eta,
            db_eta,
            b_tau,
            db_tau,
            u_el: u,
            angle,
        }
    }
}
