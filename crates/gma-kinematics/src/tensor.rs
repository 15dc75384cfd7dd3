//! Small fixed-size tensors of the plane problem: 2×2 matrices, symmetric 2×2 tensors and unit
//! directions, with the grain-pair projections of Eqns. 13 and 15.

use serde::{Deserialize, Serialize};

use crate::KinematicsError;

/// A general 2×2 matrix, e.g. a deformation gradient `F`, stored row-major.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Mat2 {
    /// Row 1, column 1.
    pub a11: f64,
    /// Row 1, column 2.
    pub a12: f64,
    /// Row 2, column 1.
    pub a21: f64,
    /// Row 2, column 2.
    pub a22: f64,
}

impl Mat2 {
    /// The identity.
    pub const IDENTITY: Self = Self { a11: 1.0, a12: 0.0, a21: 0.0, a22: 1.0 };

    /// A diagonal matrix.
    pub const fn diag(a11: f64, a22: f64) -> Self {
        Self { a11, a12: 0.0, a21: 0.0, a22 }
    }

    /// The counter-clockwise rotation by `angle` radians.
    pub fn rotation(angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        Self { a11: c, a12: -s, a21: s, a22: c }
    }

    /// The determinant.
    pub fn det(&self) -> f64 {
        self.a11 * self.a22 - self.a12 * self.a21
    }

    /// The matrix product `self · rhs`.
    pub fn mul(&self, rhs: &Self) -> Self {
        Self {
            a11: self.a11 * rhs.a11 + self.a12 * rhs.a21,
            a12: self.a11 * rhs.a12 + self.a12 * rhs.a22,
            a21: self.a21 * rhs.a11 + self.a22 * rhs.a21,
            a22: self.a21 * rhs.a12 + self.a22 * rhs.a22,
        }
    }

    /// The Green–St-Venant strain `G = ½(FᵀF − I)` of this deformation gradient (Eqn. 10).
    ///
    /// # Errors
    /// [`KinematicsError::NonPositiveJacobian`] when `det F ≤ 0`, and
    /// [`KinematicsError::NotFinite`] for a NaN or infinite entry.
    pub fn green_strain(&self) -> Result<Sym2, KinematicsError> {
        for (name, value) in
            [("F11", self.a11), ("F12", self.a12), ("F21", self.a21), ("F22", self.a22)]
        {
            if !value.is_finite() {
                return Err(KinematicsError::NotFinite { name, value });
            }
        }
        let det = self.det();
        if det <= 0.0 {
            return Err(KinematicsError::NonPositiveJacobian { det });
        }
        // Computed as ½(FᵀF − I) entry by entry; the diagonal is written as a product so that a
        // small stretch keeps its relative accuracy: ½(a² + b² − 1) = ½((a − 1)(a + 1) + b²).
        Ok(Sym2 {
            xx: 0.5 * ((self.a11 - 1.0) * (self.a11 + 1.0) + self.a21 * self.a21),
            yy: 0.5 * ((self.a22 - 1.0) * (self.a22 + 1.0) + self.a12 * self.a12),
            xy: 0.5 * (self.a11 * self.a12 + self.a21 * self.a22),
        })
    }
}

/// A symmetric 2×2 tensor (a strain `G` or a stress `S`), in Cartesian components.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Sym2 {
    /// Component 11.
    pub xx: f64,
    /// Component 22.
    pub yy: f64,
    /// Component 12 (= 21).
    pub xy: f64,
}

impl Sym2 {
    /// The zero tensor.
    pub const ZERO: Self = Self { xx: 0.0, yy: 0.0, xy: 0.0 };

    /// A tensor from its three independent components.
    pub const fn new(xx: f64, yy: f64, xy: f64) -> Self {
        Self { xx, yy, xy }
    }

    /// The trace `T11 + T22`.
    pub fn trace(&self) -> f64 {
        self.xx + self.yy
    }

    /// The double contraction `A : B = A11 B11 + A22 B22 + 2 A12 B12`.
    pub fn ddot(&self, other: &Self) -> f64 {
        self.xx * other.xx + self.yy * other.yy + 2.0 * self.xy * other.xy
    }

    /// Component-wise sum.
    pub fn add(&self, other: &Self) -> Self {
        Self { xx: self.xx + other.xx, yy: self.yy + other.yy, xy: self.xy + other.xy }
    }

    /// Component-wise difference `self − other`.
    pub fn sub(&self, other: &Self) -> Self {
        Self { xx: self.xx - other.xx, yy: self.yy - other.yy, xy: self.xy - other.xy }
    }

    /// Multiplication by a scalar.
    pub fn scale(&self, s: f64) -> Self {
        Self { xx: s * self.xx, yy: s * self.yy, xy: s * self.xy }
    }

    /// The push-forward `R T Rᵀ` by a matrix `R` (for a rotation: the rotated tensor).
    pub fn transform(&self, r: &Mat2) -> Self {
        // R T Rᵀ with T symmetric.
        let t11 = r.a11 * self.xx + r.a12 * self.xy;
        let t12 = r.a11 * self.xy + r.a12 * self.yy;
        let t21 = r.a21 * self.xx + r.a22 * self.xy;
        let t22 = r.a21 * self.xy + r.a22 * self.yy;
        Self {
            xx: t11 * r.a11 + t12 * r.a12,
            yy: t21 * r.a21 + t22 * r.a22,
            xy: t11 * r.a21 + t12 * r.a22,
        }
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.xx.is_finite() && self.yy.is_finite() && self.xy.is_finite()
    }
}

/// A unit grain-pair direction `c(θ) = (cos θ, sin θ)` with its products precomputed, so the
/// per-step projections cost a few multiplications and no trigonometry.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UnitDirection {
    /// The angle θ in radians.
    pub theta: f64,
    /// `c1 = cos θ`.
    pub c1: f64,
    /// `c2 = sin θ`.
    pub c2: f64,
}

impl UnitDirection {
    /// The direction at angle `theta` (radians).
    pub fn new(theta: f64) -> Self {
        let (c2, c1) = theta.sin_cos();
        Self { theta, c1, c2 }
    }

    /// `Gc`, the strain applied to the direction.
    #[inline]
    pub fn apply(&self, g: &Sym2) -> [f64; 2] {
        [g.xx * self.c1 + g.xy * self.c2, g.xy * self.c1 + g.yy * self.c2]
    }

    /// The normal strain `cᵀGc` (dimensionless); `u_η = L cᵀGc` (Eqn. 13).
    #[inline]
    pub fn normal_strain(&self, g: &Sym2) -> f64 {
        let gc = self.apply(g);
        self.c1 * gc[0] + self.c2 * gc[1]
    }

    /// The pair displacements `(u_η, u_τ²)` of a pair at distance `l` (Eqns. 13 and 15).
    ///
    /// `u_τ² = 4L²(|Gc|² − (cᵀGc)²)` is a difference of nearly equal numbers when `Gc` is
    /// almost parallel to `c`; its round-off negatives are clamped to zero (Cauchy–Schwarz
    /// makes the exact value non-negative). The difference is computed as the squared
    /// component of `Gc` orthogonal to `c`, `(c1 (Gc)₂ − c2 (Gc)₁)²`, which is the same
    /// quantity for a unit `c` and does not cancel.
    #[inline]
    pub fn pair_displacements(&self, g: &Sym2, l: f64) -> (f64, f64) {
        let gc = self.apply(g);
        let normal = self.c1 * gc[0] + self.c2 * gc[1];
        let orth = self.c1 * gc[1] - self.c2 * gc[0];
        (l * normal, (4.0 * l * l * orth * orth).max(0.0))
    }
}
