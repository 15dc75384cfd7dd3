//! The internal state of one grain-pair direction.

use serde::{Deserialize, Serialize};

/// The converged internal variables of one direction, all zero in the virgin state and
/// never decreasing.
///
/// Damage is stored so that `1 − D` keeps its digits as `D → 1`: normal damage as
/// `y = tan(πD_η/2)` with `1 − D_η = (2/π) atan2(1, y)` cached, tangential damage as its
/// history variable `κ = max u_τ / B_τ` with `1 − D_τ = exp(−κ)` cached. `D` itself is
/// recovered without subtraction (`(2/π) atan y`, `−expm1(−κ)`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PairState {
    /// `y = tan(πD_η/2) ≥ 0`.
    pub tan_d_eta: f64,
    /// `1 − D_η`, computed from `y` without cancellation.
    pub one_minus_d_eta: f64,
    /// `κ = −ln(1 − D_τ) ≥ 0`, the largest `u_τ / B_τ` seen.
    pub kappa_tau: f64,
    /// `1 − D_τ = exp(−κ)`.
    pub one_minus_d_tau: f64,
    /// Tension plastic variable `λ_t` (m).
    pub lambda_t: f64,
    /// Compression plastic variable `λ_c` (m).
    pub lambda_c: f64,
}

impl Default for PairState {
    fn default() -> Self {
        Self::VIRGIN
    }
}

impl PairState {
    /// The undamaged, unyielded state.
    pub const VIRGIN: Self = Self {
        tan_d_eta: 0.0,
        one_minus_d_eta: 1.0,
        kappa_tau: 0.0,
        one_minus_d_tau: 1.0,
        lambda_t: 0.0,
        lambda_c: 0.0,
    };

    /// Normal damage `D_η ∈ [0, 1)`.
    pub fn d_eta(&self) -> f64 {
        std::f64::consts::FRAC_2_PI * self.tan_d_eta.atan()
    }

    /// Tangential damage `D_τ ∈ [0, 1)`.
    pub fn d_tau(&self) -> f64 {
        -(-self.kappa_tau).exp_m1()
    }

    /// The plastic normal displacement `u_pl = λ_t − λ_c` (m).
    pub fn u_pl(&self) -> f64 {
        self.lambda_t - self.lambda_c
    }

    /// Whether every variable is finite.
    pub fn is_finite(&self) -> bool {
        [
            self.tan_d_eta,
            self.one_minus_d_eta,
            self.kappa_tau,
            self.one_minus_d_tau,
            self.lambda_t,
            self.lambda_c,
        ]
        .iter()
        .all(|v| v.is_finite())
    }
}
