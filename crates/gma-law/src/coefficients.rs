//! The frozen coefficients of a direction at one `u_el` — the regularised tension/compression
//! switch `H` and Eqns. 21, 22, 35, 36 of docs/model.md §2 — and the undamaged normal spring
//! `f`, `ψ` they define.
//!
//! The coefficients are frozen in the force and the energy, but every residual is a function
//! of `u_el` through them, so their derivatives in `u_el` are carried along for the Newton
//! iterations and the consistent tangent.
//!
//! The update takes the switch's `atan(u_el/α)` from a table of the library's angles instead of
//! calling the library ([`SwitchTable`]): with `s = u_el/α` and a table point `s₀` near it,
//! `atan s = atan s₀ + atan((s − s₀)/(1 + s s₀))`, whose second term has an argument below 1/32
//! and is a short series. The KKT audit, the consistent tangent and `PairLaw::response` keep
//! the library's `atan`; the two agree to an ulp or two (tested).

use std::f64::consts::{FRAC_1_PI, FRAC_2_PI};
use std::sync::OnceLock;

use crate::{Effects, GmaLaw};

/// `a b + c`: fused (one rounding) in the AVX2 + FMA copy of the update (`FAST`,
/// [`crate::isa`]), the product rounded and then the sum otherwise, which are the portable
/// copy's bits. Every use is written so that its portable form is the expression it replaced,
/// operand for operand. Every function generic over `FAST` is `#[inline(always)]`: one left
/// out of line would be compiled for the baseline, where `mul_add` is a call of the software
/// `fma` (the out-of-line safeguarded solves of [`crate::roots`] are therefore given the
/// portable arithmetic in both copies; the bench binaries link no `fma`).
#[inline(always)]
pub(crate) fn madd<const FAST: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FAST { a.mul_add(b, c) } else { a * b + c }
}

/// `c − a b`, as [`madd`] (the portable copy's bits are those of `c - a * b`).
#[inline(always)]
pub(crate) fn nmadd<const FAST: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FAST { (-a).mul_add(b, c) } else { c - a * b }
}

/// `a b − c`, as [`madd`] (the portable copy's bits are those of `a * b - c`).
#[inline(always)]
pub(crate) fn mul_sub<const FAST: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FAST { a.mul_add(b, -c) } else { a * b - c }
}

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
    /// The switch's point at this `u_el`: the reference for coefficients at a nearby one
    /// ([`GmaLaw::frozen_near`]).
    pub(crate) point: SwitchPoint,
}

/// A point `(s, atan s)` of the switch, `s = u_el/α` (`(0, 0)` without the switch).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SwitchPoint {
    /// `s = u_el/α`.
    pub(crate) ratio: f64,
    /// `atan s`.
    pub(crate) angle: f64,
}

impl Frozen {
    /// The undamaged normal force `f(u) = k_η u + k_ηη u³` (docs/model.md §2).
    #[inline(always)]
    pub(crate) fn force<const FAST: bool>(&self, u: f64) -> f64 {
        u * madd::<FAST>(self.k_eta_eta * u, u, self.k_eta)
    }

    /// `f′(u) = df/du`, including the variation of the frozen coefficients.
    #[inline(always)]
    pub(crate) fn force_slope<const FAST: bool>(&self, u: f64) -> f64 {
        let u2 = u * u;
        madd::<FAST>(
            u,
            madd::<FAST>(self.dk_eta_eta, u2, self.dk_eta),
            madd::<FAST>(3.0 * self.k_eta_eta, u2, self.k_eta),
        )
    }

    /// The undamaged normal energy `ψ(u) = ½ k_η u² + ¼ k_ηη u⁴` (docs/model.md §3).
    #[inline(always)]
    pub(crate) fn psi<const FAST: bool>(&self, u: f64) -> f64 {
        let u2 = u * u;
        u2 * madd::<FAST>(0.25 * self.k_eta_eta, u2, 0.5 * self.k_eta)
    }

    /// `ψ′(u) = dψ/du`, including the variation of the frozen coefficients.
    #[inline(always)]
    pub(crate) fn psi_slope<const FAST: bool>(&self, u: f64) -> f64 {
        let u2 = u * u;
        madd::<FAST>(
            u2,
            madd::<FAST>(0.25 * self.dk_eta_eta, u2, 0.5 * self.dk_eta),
            self.force::<FAST>(u),
        )
    }

    /// The damage resistance `½ k_η B_η²`: the factor of `tan²(πD_η/2)` in the `D_η` row of
    /// the KKT table (Eqn. 49) and of the potential `W_D^η` (docs/model.md §3).
    #[inline(always)]
    pub(crate) fn damage_resistance<const FAST: bool>(&self) -> f64 {
        0.5 * self.k_eta * self.b_eta * self.b_eta
    }

    /// `d(½ k_η B_η²)/du_el`.
    #[inline(always)]
    pub(crate) fn damage_resistance_slope<const FAST: bool>(&self) -> f64 {
        0.5 * madd::<FAST>(
            2.0 * self.k_eta * self.b_eta,
            self.db_eta,
            self.dk_eta * self.b_eta * self.b_eta,
        )
    }
}

/// [`atan_small`] is used for arguments up to this size: there its series, cut after the
/// `z¹³` term, is exact to far below one rounding (the first omitted term is
/// `z¹⁵/15 ≤ 5.6e-23 z`).
pub(crate) const ATAN_SMALL_MAX: f64 = 1.0 / 32.0;

/// `atan z` for `|z| ≤ ATAN_SMALL_MAX` by its Taylor series, `z (1 + w P(w))` with `w = z²`
/// and `P` of degree 5 in Estrin's form: it lies on the critical path of every iterate, and
/// Estrin's pairs cut that path from six multiply-adds in a row to three.
#[inline(always)]
pub(crate) fn atan_small<const FAST: bool>(z: f64) -> f64 {
    let w = z * z;
    let w2 = w * w;
    let w4 = w2 * w2;
    let p01 = madd::<FAST>(w, 1.0 / 5.0, -1.0 / 3.0);
    let p23 = madd::<FAST>(w, 1.0 / 9.0, -1.0 / 7.0);
    let p45 = madd::<FAST>(w, 1.0 / 13.0, -1.0 / 11.0);
    let p = madd::<FAST>(w4, p45, madd::<FAST>(w2, p23, p01));
    madd::<FAST>(z * w, p, z)
}

/// The library's `atan` at the points `s₀` of a table that covers every `s = u/α`: for
/// `2⁻²⁰ ≤ |s| < 2²⁰`, the midpoints of the intervals that share the exponent and the first four
/// mantissa bits of `|s|`, and `0` below. Then `|s − s₀| ≤ 2ᵉ/32` for `2ᵉ ≤ |s|`, so the argument
/// `(|s| − s₀)/(1 + |s| s₀)` of the addition theorem is at most 1/32 (`2ᵉ/32` below 1, `2⁻ᵉ/32`
/// above, `2⁻²⁰` below the table), where [`atan_small`] is exact to far below one rounding;
/// beyond `2²⁰`, `atan s = π/2 − atan(1/s)`. One table serves every law (it does not depend on
/// `α`); it is built on first use, 640 library calls.
pub(crate) struct SwitchTable {
    /// `atan s₀` for the interval of key `(bits(|s|) >> 48) − KEY_MIN`.
    angles: [f64; SwitchTable::LEN],
}

impl SwitchTable {
    /// The smallest `|s|` looked up in the table: `2⁻²⁰`.
    const S_MIN: f64 = 1.0 / 1_048_576.0;
    /// The end of the table, `2²⁰`.
    const S_MAX: f64 = 1_048_576.0;
    /// The biased exponent and four mantissa bits of `S_MIN`, the first key.
    const KEY_MIN: u64 = (1023 - 20) << 4;
    /// Keys from `2⁻²⁰` up to `2²⁰`: 40 binades of 16 intervals.
    const LEN: usize = 40 * 16;

    /// The table, built on first use: a static, so that a look-up is one load at a fixed
    /// address, not a chain of pointers on the iterations' critical path.
    #[inline(always)]
    pub(crate) fn get() -> &'static Self {
        static TABLE: OnceLock<SwitchTable> = OnceLock::new();
        TABLE.get_or_init(|| {
            let mut angles = [0.0; Self::LEN];
            for (key, angle) in angles.iter_mut().enumerate() {
                *angle = Self::point((Self::KEY_MIN + key as u64) << 48).atan();
            }
            Self { angles }
        })
    }

    /// The table point of the interval whose bits, beyond the first four of the mantissa, are
    /// zero in `bits`: its midpoint.
    #[inline]
    fn point(bits: u64) -> f64 {
        f64::from_bits((bits >> 48 << 48) | 1 << 47)
    }

    /// `atan s`, to an ulp or two of the library's (NaN for NaN).
    #[inline(always)]
    pub(crate) fn atan<const FAST: bool>(&self, s: f64) -> f64 {
        let a = s.abs();
        if a >= Self::S_MAX {
            return (std::f64::consts::FRAC_PI_2 - atan_small::<FAST>(1.0 / a)).copysign(s);
        }
        let (s0, angle0) = if a >= Self::S_MIN {
            let bits = a.to_bits();
            (Self::point(bits), self.angles[((bits >> 48) - Self::KEY_MIN) as usize])
        } else {
            (0.0, 0.0)
        };
        (angle0 + atan_small::<FAST>((a - s0) / madd::<FAST>(a, s0, 1.0))).copysign(s)
    }
}

impl SwitchTable {
    /// `atan s` as [`Self::atan`], and `1/(1 + s²)` (the switch's slope over `1/(πα)`). The
    /// two divisions are independent and overlap; sharing one reciprocal between them (one
    /// division, three more multiplications) was no faster in the kernel bench: it lengthens
    /// the chain every iterate waits on.
    #[inline(always)]
    pub(crate) fn atan_and_slope<const FAST: bool>(&self, s: f64) -> (f64, f64) {
        let a = s.abs();
        let one_plus_s2 = madd::<FAST>(s, s, 1.0);
        if a >= Self::S_MAX {
            let angle = std::f64::consts::FRAC_PI_2 - atan_small::<FAST>(1.0 / a);
            return (angle.copysign(s), 1.0 / one_plus_s2);
        }
        let (s0, angle0) = if a >= Self::S_MIN {
            let bits = a.to_bits();
            (Self::point(bits), self.angles[((bits >> 48) - Self::KEY_MIN) as usize])
        } else {
            (0.0, 0.0)
        };
        let z = (a - s0) / madd::<FAST>(a, s0, 1.0);
        ((angle0 + atan_small::<FAST>(z)).copysign(s), 1.0 / one_plus_s2)
    }
}

/// `(2/π) atan2(1, y)` for `y ≥ 0` from the table: `1 − (2/π) atan y` below 1 (at least ½,
/// so no digits cancel) and `(2/π) atan(1/y)` from 1 on; within 3 ulp of the library's
/// (tested: the hard-case suite allows 4).
#[inline(always)]
pub(crate) fn two_over_pi_atan2_one(y: f64) -> f64 {
    let table = SwitchTable::get();
    if y < 1.0 {
        1.0 - FRAC_2_PI * table.atan::<false>(y)
    } else {
        FRAC_2_PI * table.atan::<false>(1.0 / y)
    }
}

impl SwitchPoint {
    /// `u = 0` (and every point without the switch).
    pub(crate) const ZERO: Self = Self { ratio: 0.0, angle: 0.0 };
}

impl std::fmt::Debug for SwitchTable {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SwitchTable({} points)", Self::LEN)
    }
}

impl<E: Effects> GmaLaw<E> {
    /// The frozen coefficients at `u` with the library's `atan` (or none without the switch):
    /// for the audit, the tangent and the response.
    #[inline]
    pub(crate) fn frozen(&self, u: f64) -> Frozen {
        let point = if E::TENSION_COMPRESSION {
            let ratio = u / self.p.alpha;
            SwitchPoint { ratio, angle: ratio.atan() }
        } else {
            SwitchPoint { ratio: 0.0, angle: 0.0 }
        };
        self.with_slopes::<false>(self.frozen_values::<false>(point), u)
    }

    /// The frozen coefficients at `u` with the angle from the table ([`SwitchTable`]): what the
    /// update's solves use.
    #[inline(always)]
    pub(crate) fn frozen_fast<const FAST: bool>(&self, u: f64) -> Frozen {
        if !E::TENSION_COMPRESSION {
            return self
                .with_switch_slope::<FAST>(self.frozen_values::<FAST>(SwitchPoint::ZERO), 0.0);
        }
        let ratio = u * self.inv_alpha;
        let (angle, inv) = SwitchTable::get().atan_and_slope::<FAST>(ratio);
        let point = SwitchPoint { ratio, angle };
        self.with_switch_slope::<FAST>(
            self.frozen_values::<FAST>(point),
            FRAC_1_PI * self.inv_alpha * inv,
        )
    }

    /// The frozen coefficients at `u` from those at a nearby `u_el` (`near`, within the same
    /// update): `atan s = atan s₀ + atan((s − s₀)/(1 + s s₀))` with the point of `near`, one
    /// division and the short series, without the table's look-up on the iterate's critical
    /// path. The table's when the argument is not small.
    #[inline(always)]
    pub(crate) fn frozen_near<const FAST: bool>(&self, u: f64, near: &Frozen) -> Frozen {
        if !E::TENSION_COMPRESSION {
            return self.frozen_fast::<FAST>(u);
        }
        let (ratio, r0) = (u * self.inv_alpha, near.point);
        let den = madd::<FAST>(ratio, r0.ratio, 1.0);
        let z = (ratio - r0.ratio) / den;
        if !(den > 0.0 && z.abs() <= ATAN_SMALL_MAX) {
            return self.frozen_fast::<FAST>(u);
        }
        let point = SwitchPoint { ratio, angle: r0.angle + atan_small::<FAST>(z) };
        let inv = 1.0 / madd::<FAST>(ratio, ratio, 1.0);
        self.with_switch_slope::<FAST>(
            self.frozen_values::<FAST>(point),
            FRAC_1_PI * self.inv_alpha * inv,
        )
    }

    /// The coefficients of [`Self::frozen_fast`] without their slopes (NaN), which the
    /// thresholds and the response do not need: what an update computes before it knows
    /// whether anything moves. [`Self::with_slopes`] completes them.
    #[inline(always)]
    pub(crate) fn frozen_values_fast<const FAST: bool>(&self, u: f64) -> Frozen {
        if !E::TENSION_COMPRESSION {
            return self.frozen_values::<FAST>(SwitchPoint::ZERO);
        }
        let ratio = u * self.inv_alpha;
        self.frozen_values::<FAST>(SwitchPoint {
            ratio,
            angle: SwitchTable::get().atan::<FAST>(ratio),
        })
    }

    /// The coefficients from the switch's point at `u_el`, their slopes NaN.
    #[inline(always)]
    fn frozen_values<const FAST: bool>(&self, point: SwitchPoint) -> Frozen {
        let (p, angle) = (&self.p, point.angle);
        let (k_eta, b_eta, b_tau) = if E::TENSION_COMPRESSION {
            let h = madd::<FAST>(FRAC_1_PI, angle, 0.5);
            (
                madd::<FAST>(p.k_t - p.k_c, h, p.k_c),
                madd::<FAST>(p.b_t - p.b_c, h, p.b_c),
                p.b_tau0 * madd::<FAST>(1.0 - p.alpha1, h, p.alpha1),
            )
        } else {
            (p.k_c, p.b_c, p.alpha1 * p.b_tau0)
        };
        Frozen {
            k_eta,
            dk_eta: f64::NAN,
            k_eta_eta: self.knn_over_l2 * k_eta,
            dk_eta_eta: f64::NAN,
            b_eta,
            db_eta: f64::NAN,
            b_tau,
            db_tau: f64::NAN,
            point,
        }
    }

    /// `c` with the slopes of its coefficients in `u_el` at `u`.
    #[inline(always)]
    pub(crate) fn with_slopes<const FAST: bool>(&self, c: Frozen, u: f64) -> Frozen {
        let p = &self.p;
        let dh = if E::TENSION_COMPRESSION {
            FRAC_1_PI * p.alpha / madd::<FAST>(u, u, p.alpha * p.alpha)
        } else {
            0.0
        };
        self.with_switch_slope::<FAST>(c, dh)
    }

    /// `c` with the slopes of its coefficients from the switch's `dH/du_el = dh`.
    #[inline(always)]
    fn with_switch_slope<const FAST: bool>(&self, c: Frozen, dh: f64) -> Frozen {
        let p = &self.p;
        let (dk_eta, db_eta, db_tau) = if E::TENSION_COMPRESSION {
            ((p.k_t - p.k_c) * dh, (p.b_t - p.b_c) * dh, p.b_tau0 * (1.0 - p.alpha1) * dh)
        } else {
            (0.0, 0.0, 0.0)
        };
        Frozen { dk_eta, dk_eta_eta: self.knn_over_l2 * dk_eta, db_eta, db_tau, ..c }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Full, Specimen};

    #[test]
    fn the_short_arctangent_series_is_exact_to_rounding() {
        for i in -100..=100 {
            let z = ATAN_SMALL_MAX * i as f64 / 100.0;
            assert!(
                (atan_small::<false>(z) - z.atan()).abs() <= 2.0 * f64::EPSILON * z.abs(),
                "{z}"
            );
        }
    }

    #[test]
    fn the_table_gives_the_library_arctangent_to_an_ulp_or_two() {
        let table = SwitchTable::get();
        let mut s = 1e-9;
        let mut worst = 0.0f64;
        while s < 1e9 {
            for x in [s, -s, s * (1.0 + f64::EPSILON), s * (1.0 + 1.0 / 32.0)] {
                let (t, l) = (table.atan::<false>(x), x.atan());
                worst = worst.max((t - l).abs() / l.abs());
            }
            s *= 1.0 + 1.0 / 37.0;
        }
        assert!(worst <= 2.0 * f64::EPSILON, "{worst:e}");
        for x in [0.0, -0.0, 1e-300, 2f64.powi(20), 2f64.powi(-20), f64::MAX, f64::INFINITY] {
            assert!(
                (table.atan::<false>(x) - x.atan()).abs() <= 2.0 * f64::EPSILON * x.atan().abs()
            );
            assert_eq!(table.atan::<false>(x).to_bits() >> 63, x.to_bits() >> 63);
        }
        assert!(table.atan::<false>(f64::NAN).is_nan());
        let mut s = 1e-9;
        while s < 1e9 {
            for x in [s, -s] {
                let (angle, inv) = table.atan_and_slope::<false>(x);
                assert!((angle - x.atan()).abs() <= 2.0 * f64::EPSILON * x.atan().abs(), "{x}");
                let exact = 1.0 / (1.0 + x * x);
                assert!((inv - exact).abs() <= 4.0 * f64::EPSILON * exact, "{x}");
            }
            s *= 1.0 + 1.0 / 37.0;
        }
    }

    #[test]
    fn one_minus_damage_from_the_table_is_within_three_ulp_of_the_library() {
        let mut y = 1e-12;
        let mut worst = 0.0f64;
        while y < 1e12 {
            for x in [y, y * (1.0 + f64::EPSILON), 1.0 / y] {
                let exact = FRAC_2_PI * 1f64.atan2(x);
                worst = worst.max((two_over_pi_atan2_one(x) - exact).abs() / exact);
            }
            y *= 1.0 + 1.0 / 101.0;
        }
        for x in [0.0, 1.0, f64::MAX, f64::INFINITY] {
            let exact = FRAC_2_PI * 1f64.atan2(x);
            assert!((two_over_pi_atan2_one(x) - exact).abs() <= 3.0 * f64::EPSILON * exact);
        }
        println!("worst relative difference {:.2} eps", worst / f64::EPSILON);
        assert!(worst <= 3.0 * f64::EPSILON, "{:e}", worst / f64::EPSILON);
    }

    #[test]
    fn coefficients_from_the_table_match_the_library_ones() {
        let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).unwrap();
        for u in [-3e-4, -2.9e-4, -1e-5, 1e-5, 2e-5, 2.1e-5, -1e-3, -1e-3 + 1e-7, 0.0, 1e-12] {
            let (fast, direct) = (law.frozen_fast::<false>(u), law.frozen(u));
            for (a, b) in [
                (fast.k_eta, direct.k_eta),
                (fast.b_eta, direct.b_eta),
                (fast.b_tau, direct.b_tau),
                (fast.dk_eta, direct.dk_eta),
            ] {
                assert!((a - b).abs() <= 1e-14 * b.abs(), "{u}: {a} {b}");
            }
        }
    }
}
