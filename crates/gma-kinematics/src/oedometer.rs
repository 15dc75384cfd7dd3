//! The one-dimensional (oedometric) compression map of Eqn. 58: a piston displaces the top of
//! a laterally confined square specimen of side `S`.
//!
//! `u₁ = 0`, `u₂ = (ū/S) X₂`, so `F = diag(1, 1 + ū/S)`, `G11 = G12 = 0` and
//! `G22 = ū/S + ½(ū/S)²`. Compression is `ū < 0`; the paper's vertical strain is `G = −G22`,
//! hence `ū/S = −1 + √(1 − 2G)` and `G < ½` for every deformation.

use serde::{Deserialize, Serialize};

use crate::{KinematicsError, Mat2, Sym2};

/// The oedometric map for a specimen of side `S` (metres).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Oedometer {
    side: f64,
}

/// One point of the oedometric path, in every form the rest of the code needs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct OedometricState {
    /// Piston displacement `ū` in metres (negative in compression).
    pub ubar: f64,
    /// Nominal vertical strain `ū/S`.
    pub ubar_over_side: f64,
    /// The paper's vertical strain `G = −G22` (positive in compression).
    pub vertical_strain: f64,
    /// The Green–St-Venant strain tensor (`G11 = G12 = 0`).
    pub strain: Sym2,
}

impl OedometricState {
    /// The deformation gradient `F = diag(1, 1 + ū/S)`.
    pub fn deformation_gradient(&self) -> Mat2 {
        Mat2::diag(1.0, 1.0 + self.ubar_over_side)
    }

    /// `det F = 1 + ū/S`, the ratio of current to initial volume.
    pub fn jacobian(&self) -> f64 {
        1.0 + self.ubar_over_side
    }
}

impl Oedometer {
    /// A map for a specimen of side `side` metres.
    ///
    /// # Errors
    /// [`KinematicsError::InvalidSide`] unless `side` is finite and positive.
    pub fn new(side: f64) -> Result<Self, KinematicsError> {
        if side.is_finite() && side > 0.0 {
            Ok(Self { side })
        } else {
            Err(KinematicsError::InvalidSide { value: side })
        }
    }

    /// The specimen side `S` in metres.
    pub fn side(&self) -> f64 {
        self.side
    }

    /// The state at vertical strain `G` (positive in compression).
    ///
    /// `ū/S = −1 + √(1 − 2G)` is evaluated as `−2G / (1 + √(1 − 2G))`, which has no
    /// cancellation for small `G`.
    ///
    /// # Errors
    /// [`KinematicsError::VerticalStrainOutOfRange`] for `G ≥ ½` and
    /// [`KinematicsError::NotFinite`] for a NaN or infinite `G`.
    pub fn at_vertical_strain(&self, g: f64) -> Result<OedometricState, KinematicsError> {
        if !g.is_finite() {
            return Err(KinematicsError::NotFinite { name: "vertical strain G", value: g });
        }
        if g >= 0.5 {
            return Err(KinematicsError::VerticalStrainOutOfRange { value: g });
        }
        let root = (1.0 - 2.0 * g).sqrt();
        let ubar_over_side = -2.0 * g / (1.0 + root);
        Ok(OedometricState {
            ubar: ubar_over_side * self.side,
            ubar_over_side,
            vertical_strain: g,
            strain: Sym2::new(0.0, -g, 0.0),
        })
    }

    /// The state at piston displacement `ū` metres (negative in compression).
    ///
    /// # Errors
    /// [`KinematicsError::NonPositiveJacobian`] for `ū ≤ −S` and
    /// [`KinematicsError::NotFinite`] for a NaN or infinite `ū`.
    pub fn at_piston(&self, ubar: f64) -> Result<OedometricState, KinematicsError> {
        if !ubar.is_finite() {
            return Err(KinematicsError::NotFinite { name: "piston displacement ū", value: ubar });
        }
        let s = ubar / self.side;
        let det = 1.0 + s;
        if det <= 0.0 {
            return Err(KinematicsError::NonPositiveJacobian { det });
        }
        let g22 = s * (1.0 + 0.5 * s);
        Ok(OedometricState {
            ubar,
            ubar_over_side: s,
            vertical_strain: -g22,
            strain: Sym2::new(0.0, g22, 0.0),
        })
    }
}
