//! The specimen around the material point and the derived quantities of `docs/model.md` §6.

use gma_law::Params;
use serde::{Deserialize, Serialize};

use crate::SolverError;

/// Radius of the paper's specimen `r = 25.7 mm`, which sets the pseudo-thickness (Eqn. 59).
pub const PAPER_RADIUS: f64 = 0.0257;
/// Side of the paper's square plane specimen `S = 0.1 m`.
pub const PAPER_SIDE: f64 = 0.1;
/// The material constant of the void-ratio relation, Eqn. 61 (J/m²).
pub const VOID_RATIO_A: f64 = 985.0;

/// The specimen: its plane size, the pseudo-thickness that turns the plane stress `S` (N/m)
/// into a 3D stress `σ = −S/t` (Pa), and its initial void ratio.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Geometry {
    /// Side `S` of the square specimen (m).
    pub side: f64,
    /// Pseudo-thickness `t = √(π r²)` (m).
    pub thickness: f64,
    /// Initial void ratio `e₀`.
    pub initial_void_ratio: f64,
}

impl Geometry {
    /// The paper's specimen (`S = 0.1 m`, `r = 25.7 mm`) with `e₀` from Eqns. 60–61.
    pub fn paper(params: &Params) -> Self {
        Self {
            side: PAPER_SIDE,
            thickness: (std::f64::consts::PI * PAPER_RADIUS * PAPER_RADIUS).sqrt(),
            initial_void_ratio: initial_void_ratio(params),
        }
    }

    /// Checks that sizes are positive and `e₀ ≥ 0`.
    ///
    /// # Errors
    /// [`SolverError::InvalidGeometry`] naming the field.
    pub fn validate(&self) -> Result<(), SolverError> {
        for (name, value) in [("side", self.side), ("thickness", self.thickness)] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SolverError::InvalidGeometry { name, value, expected: "a length > 0" });
            }
        }
        let e0 = self.initial_void_ratio;
        if !(e0.is_finite() && e0 >= 0.0) {
            return Err(SolverError::InvalidGeometry {
                name: "initial_void_ratio",
                value: e0,
                expected: "a finite value >= 0",
            });
        }
        Ok(())
    }

    /// The 3D stress `σ = −S/t` in MPa, compression positive (Eqn. 59).
    pub fn sigma_mpa(&self, s: f64) -> f64 {
        -s / self.thickness * 1e-6
    }
}

/// The initial void ratio of Eqns. 60–61: `e₀ = 0.2 + (A/G_2D)^(1/1.8)` with the initial 2D
/// shear modulus `G_2D = (L²/8)(k_c + 4k_τ)`.
pub fn initial_void_ratio(p: &Params) -> f64 {
    let g_2d = p.l * p.l / 8.0 * (p.k_c + 4.0 * p.k_tau);
    0.2 + (VOID_RATIO_A / g_2d).powf(1.0 / 1.8)
}
