//! Small fixed-size tensors of the three-dimensional problem (`docs/model.md` §10.1, beyond
//! the paper): 3×3 matrices, symmetric 3×3 tensors and unit directions on the sphere, with the
//! grain-pair projections of Eqns. 13 and 15 with `c → n`.

use serde::{Deserialize, Serialize};

use crate::KinematicsError;

/// A general 3×3 matrix, e.g. a deformation gradient `F`, stored row-major (`a[i][j]` is row
/// `i + 1`, column `j + 1`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Mat3 {
    /// The rows.
    pub a: [[f64; 3]; 3],
}

impl Mat3 {
    /// The identity.
    pub const IDENTITY: Self = Self { a: [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] };

    /// A diagonal matrix.
    pub const fn diag(a11: f64, a22: f64, a33: f64) -> Self {
        Self { a: [[a11, 0.0, 0.0], [0.0, a22, 0.0], [0.0, 0.0, a33]] }
    }

    /// The rotation by `angle` radians about the unit `axis` (Rodrigues' formula).
    pub fn rotation(axis: [f64; 3], angle: f64) -> Self {
        let (s, c) = angle.sin_cos();
        let [x, y, z] = axis;
        let t = 1.0 - c;
        Self {
            a: [
                [c + x * x * t, x * y * t - z * s, x * z * t + y * s],
                [y * x * t + z * s, c + y * y * t, y * z * t - x * s],
                [z * x * t - y * s, z * y * t + x * s, c + z * z * t],
            ],
        }
    }

    /// The determinant.
    pub fn det(&self) -> f64 {
        let a = &self.a;
        a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
    }

    /// The matrix product `self · rhs`.
    pub fn mul(&self, rhs: &Self) -> Self {
        let mut out = [[0.0; 3]; 3];
        for (i, row) in out.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (0..3).map(|k| self.a[i][k] * rhs.a[k][j]).sum();
            }
        }
        Self { a: out }
    }

    /// The transpose.
    pub fn transpose(&self) -> Self {
        let a = &self.a;
        Self {
            a: [
                [a[0][0], a[1][0], a[2][0]],
                [a[0][1], a[1][1], a[2][1]],
                [a[0][2], a[1][2], a[2][2]],
            ],
        }
    }

    /// The matrix applied to a vector.
    pub fn apply(&self, v: [f64; 3]) -> [f64; 3] {
        self.a.map(|row| row[0] * v[0] + row[1] * v[1] + row[2] * v[2])
    }

    /// The Green–St-Venant strain `G = ½(FᵀF − I)` of this deformation gradient.
    ///
    /// # Errors
    /// [`KinematicsError::NonPositiveJacobian`] when `det F ≤ 0`, and
    /// [`KinematicsError::NotFinite`] for a NaN or infinite entry.
    pub fn green_strain(&self) -> Result<Sym3, KinematicsError> {
        const NAMES: [[&str; 3]; 3] =
            [["F11", "F12", "F13"], ["F21", "F22", "F23"], ["F31", "F32", "F33"]];
        for (i, row) in self.a.iter().enumerate() {
            for (j, &value) in row.iter().enumerate() {
                if !value.is_finite() {
                    return Err(KinematicsError::NotFinite { name: NAMES[i][j], value });
                }
            }
        }
        let det = self.det();
        if det <= 0.0 {
            return Err(KinematicsError::NonPositiveJacobian { det });
        }
        let a = &self.a;
        // (FᵀF)_ij = Σ_k F_ki F_kj; the diagonal as ½((F_ii − 1)(F_ii + 1) + Σ_{k≠i} F_ki²),
        // so that a small stretch keeps its relative accuracy.
        let diag = |i: usize| {
            let off: f64 = (0..3).filter(|&k| k != i).map(|k| a[k][i] * a[k][i]).sum();
            0.5 * ((a[i][i] - 1.0) * (a[i][i] + 1.0) + off)
        };
        let off = |i: usize, j: usize| 0.5 * (0..3).map(|k| a[k][i] * a[k][j]).sum::<f64>();
        Ok(Sym3 {
            xx: diag(0),
            yy: diag(1),
            zz: diag(2),
            xy: off(0, 1),
            xz: off(0, 2),
            yz: off(1, 2),
        })
    }
}

/// A symmetric 3×3 tensor (a strain `G` or a stress `S`), in Cartesian components, in the
/// order (11, 22, 33, 12, 13, 23) wherever its components are listed.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Sym3 {
    /// Component 11.
    pub xx: f64,
    /// Component 22.
    pub yy: f64,
    /// Component 33.
    pub zz: f64,
    /// Component 12 (= 21).
    pub xy: f64,
    /// Component 13 (= 31).
    pub xz: f64,
    /// Component 23 (= 32).
    pub yz: f64,
}

impl Sym3 {
    /// The zero tensor.
    pub const ZERO: Self = Self { xx: 0.0, yy: 0.0, zz: 0.0, xy: 0.0, xz: 0.0, yz: 0.0 };

    /// A tensor from its six independent components in the order (11, 22, 33, 12, 13, 23).
    pub const fn new(c: [f64; 6]) -> Self {
        Self { xx: c[0], yy: c[1], zz: c[2], xy: c[3], xz: c[4], yz: c[5] }
    }

    /// The components in the order (11, 22, 33, 12, 13, 23).
    pub const fn components(&self) -> [f64; 6] {
        [self.xx, self.yy, self.zz, self.xy, self.xz, self.yz]
    }

    /// The full matrix.
    pub const fn matrix(&self) -> [[f64; 3]; 3] {
        [[self.xx, self.xy, self.xz], [self.xy, self.yy, self.yz], [self.xz, self.yz, self.zz]]
    }

    /// The tensor of a symmetric matrix (its upper triangle).
    pub const fn from_matrix(m: &[[f64; 3]; 3]) -> Self {
        Self { xx: m[0][0], yy: m[1][1], zz: m[2][2], xy: m[0][1], xz: m[0][2], yz: m[1][2] }
    }

    /// The trace.
    pub fn trace(&self) -> f64 {
        self.xx + self.yy + self.zz
    }

    /// The double contraction `A : B`.
    pub fn ddot(&self, other: &Self) -> f64 {
        self.xx * other.xx
            + self.yy * other.yy
            + self.zz * other.zz
            + 2.0 * (self.xy * other.xy + self.xz * other.xz + self.yz * other.yz)
    }

    /// Component-wise sum.
    pub fn add(&self, o: &Self) -> Self {
        Self {
            xx: self.xx + o.xx,
            yy: self.yy + o.yy,
            zz: self.zz + o.zz,
            xy: self.xy + o.xy,
            xz: self.xz + o.xz,
            yz: self.yz + o.yz,
        }
    }

    /// Multiplication by a scalar.
    pub fn scale(&self, s: f64) -> Self {
        Self::new(self.components().map(|v| s * v))
    }

    /// The push-forward `R T Rᵀ` by a matrix `R` (for a rotation: the rotated tensor).
    pub fn transform(&self, r: &Mat3) -> Self {
        let t = Mat3 { a: self.matrix() };
        Self::from_matrix(&r.mul(&t).mul(&r.transpose()).a)
    }

    /// `det(I + 2G)`, the squared Jacobian `(det F)²` of any deformation with this strain.
    pub fn stretch_determinant(&self) -> f64 {
        let c = Mat3 {
            a: [
                [1.0 + 2.0 * self.xx, 2.0 * self.xy, 2.0 * self.xz],
                [2.0 * self.xy, 1.0 + 2.0 * self.yy, 2.0 * self.yz],
                [2.0 * self.xz, 2.0 * self.yz, 1.0 + 2.0 * self.zz],
            ],
        };
        c.det()
    }

    /// Whether `C = I + 2G` is positive definite (Sylvester's criterion), i.e. whether `G` is
    /// the Green strain of a deformation.
    pub fn is_deformation(&self) -> bool {
        let (c11, c22, c12) = (1.0 + 2.0 * self.xx, 1.0 + 2.0 * self.yy, 2.0 * self.xy);
        self.is_finite()
            && c11 > 0.0
            && c11 * c22 - c12 * c12 > 0.0
            && self.stretch_determinant() > 0.0
    }

    /// Whether every component is finite.
    pub fn is_finite(&self) -> bool {
        self.components().iter().all(|v| v.is_finite())
    }

    /// The eigenvalues and the orthonormal eigenvectors (the columns of the matrix) by cyclic
    /// Jacobi rotations. A diagonal tensor takes no rotation: its eigenvalues are its diagonal
    /// bit for bit.
    pub fn eigen(&self) -> ([f64; 3], Mat3) {
        let mut a = self.matrix();
        let mut v = Mat3::IDENTITY.a;
        for _sweep in 0..32 {
            let off = a[0][1].abs() + a[0][2].abs() + a[1][2].abs();
            let scale = a[0][0].abs() + a[1][1].abs() + a[2][2].abs();
            if off == 0.0 || off <= 1e-17 * scale {
                break;
            }
            for (p, q) in [(0, 1), (0, 2), (1, 2)] {
                if a[p][q] == 0.0 {
                    continue;
                }
                // The rotation that zeroes a[p][q] (Golub & Van Loan, Alg. 8.4.1).
                let tau = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = tau.signum() / (tau.abs() + (1.0 + tau * tau).sqrt());
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = t * c;
                for row in &mut a {
                    let (akp, akq) = (row[p], row[q]);
                    row[p] = c * akp - s * akq;
                    row[q] = s * akp + c * akq;
                }
                let (rp, rq) = (a[p], a[q]);
                for k in 0..3 {
                    a[p][k] = c * rp[k] - s * rq[k];
                    a[q][k] = s * rp[k] + c * rq[k];
                }
                for row in &mut v {
                    let (vp, vq) = (row[p], row[q]);
                    row[p] = c * vp - s * vq;
                    row[q] = s * vp + c * vq;
                }
            }
        }
        ([a[0][0], a[1][1], a[2][2]], Mat3 { a: v })
    }

    /// The right stretch `U = √(I + 2G)` of the strain (`F = U`: the deformation without
    /// rotation), or `None` if `G` is not the strain of a deformation.
    pub fn right_stretch(&self) -> Option<Sym3> {
        let c = Sym3::new([
            1.0 + 2.0 * self.xx,
            1.0 + 2.0 * self.yy,
            1.0 + 2.0 * self.zz,
            2.0 * self.xy,
            2.0 * self.xz,
            2.0 * self.yz,
        ]);
        let (lambda, v) = c.eigen();
        if !lambda.iter().all(|&l| l > 0.0 && l.is_finite()) {
            return None;
        }
        let mut u = [[0.0; 3]; 3];
        for (i, row) in u.iter_mut().enumerate() {
            for (j, uij) in row.iter_mut().enumerate() {
                *uij = (0..3).map(|k| v.a[i][k] * lambda[k].sqrt() * v.a[j][k]).sum();
            }
        }
        Some(Sym3::from_matrix(&u))
    }

    /// The Cauchy stress `σ = J⁻¹ U S U` of the second Piola–Kirchhoff stress `s` (this
    /// tensor) at strain `g`, for the deformation `F = U` without rotation (any rotation `R`
    /// turns it into `R σ Rᵀ`, with the same invariants). `None` if `g` is not the strain of
    /// a deformation.
    pub fn cauchy(&self, g: &Sym3) -> Option<Sym3> {
        let u = g.right_stretch()?;
        let jacobian = g.stretch_determinant().sqrt();
        let (um, sm) = (Mat3 { a: u.matrix() }, Mat3 { a: self.matrix() });
        Some(Sym3::from_matrix(&um.mul(&sm).mul(&um).a).scale(1.0 / jacobian))
    }
}

/// A unit grain-pair direction `n` on the sphere.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct UnitVector {
    /// `n1`.
    pub n1: f64,
    /// `n2`.
    pub n2: f64,
    /// `n3`.
    pub n3: f64,
}

impl UnitVector {
    /// The direction `n` as given (the caller guarantees `|n| = 1`; the quadrature rules are
    /// checked to 1e-12 when they are built).
    pub const fn new(n: [f64; 3]) -> Self {
        Self { n1: n[0], n2: n[1], n3: n[2] }
    }

    /// The components.
    pub const fn components(&self) -> [f64; 3] {
        [self.n1, self.n2, self.n3]
    }

    /// `Gn`, the strain applied to the direction.
    #[inline]
    pub fn apply(&self, g: &Sym3) -> [f64; 3] {
        [
            g.xx * self.n1 + g.xy * self.n2 + g.xz * self.n3,
            g.xy * self.n1 + g.yy * self.n2 + g.yz * self.n3,
            g.xz * self.n1 + g.yz * self.n2 + g.zz * self.n3,
        ]
    }

    /// The cross product `n × v`.
    #[inline]
    pub fn cross(&self, v: [f64; 3]) -> [f64; 3] {
        [
            self.n2 * v[2] - self.n3 * v[1],
            self.n3 * v[0] - self.n1 * v[2],
            self.n1 * v[1] - self.n2 * v[0],
        ]
    }

    /// The normal strain `nᵀGn` (dimensionless); `u_η = L nᵀGn`.
    #[inline]
    pub fn normal_strain(&self, g: &Sym3) -> f64 {
        let gn = self.apply(g);
        self.n1 * gn[0] + self.n2 * gn[1] + self.n3 * gn[2]
    }

    /// The pair displacements `(u_η, u_τ²)` of a pair at distance `l`: `u_η = L nᵀGn` and
    /// `u_τ² = 4L²(|Gn|² − (nᵀGn)²)`, the latter computed as `4L²|n × Gn|²` (the same number
    /// for a unit `n`, and never negative).
    #[inline]
    pub fn pair_displacements(&self, g: &Sym3, l: f64) -> (f64, f64) {
        let gn = self.apply(g);
        let normal = self.n1 * gn[0] + self.n2 * gn[1] + self.n3 * gn[2];
        let v = self.cross(gn);
        (l * normal, 4.0 * l * l * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]))
    }
}
