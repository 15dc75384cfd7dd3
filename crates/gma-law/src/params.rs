//! Parameters of the grain-pair law (paper Table 1, `MODEL.md` §5), their validation and the
//! three specimen presets.

use serde::{Deserialize, Serialize};

use crate::LawError;

/// The parameters of one grain-pair law, in SI units.
///
/// Names follow `MODEL.md`: `k_c`, `k_t` (normal stiffness in compression and tension, J/m⁴),
/// `k_tau` (tangential stiffness, J/m⁴), `b_c`, `b_t`, `b_tau0` (characteristic damage
/// displacements, m), `alpha` (width of the tension/compression switch, m), `alpha1`
/// (compression factor of `B_τ`), `k_nn` (Duffing factor, dimensionless), `sigma_t`,
/// `sigma_c` (initial plastic thresholds, N/m²), `sigma_tt`, `sigma_cc`, `sigma_tc` (plastic
/// hardening moduli, J/m⁴) and `l` (grain-pair distance `L`, m).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Params {
    /// Undamaged normal stiffness in compression `k_η^c` (J/m⁴).
    pub k_c: f64,
    /// Undamaged normal stiffness in tension `k_η^t` (J/m⁴).
    pub k_t: f64,
    /// Undamaged tangential stiffness `k_τ` (J/m⁴).
    pub k_tau: f64,
    /// Characteristic normal damage displacement in compression `B_η^c` (m).
    pub b_c: f64,
    /// Characteristic normal damage displacement in tension `B_η^t` (m).
    pub b_t: f64,
    /// Characteristic tangential damage displacement `B_τ0` (m).
    pub b_tau0: f64,
    /// Width of the regularised Heaviside switch `α` (m).
    pub alpha: f64,
    /// Factor of `B_τ` in compression `α₁` (Eqn. 36).
    pub alpha1: f64,
    /// Duffing stiffening factor `k_nn` (dimensionless; `k_ηη = k_nn k_η / L²`).
    pub k_nn: f64,
    /// Initial tension plastic threshold `σ_t` (N/m²).
    pub sigma_t: f64,
    /// Initial compression plastic threshold `σ_c` (N/m²).
    pub sigma_c: f64,
    /// Tension hardening modulus `σ_tt` (J/m⁴).
    pub sigma_tt: f64,
    /// Compression hardening modulus `σ_cc` (J/m⁴).
    pub sigma_cc: f64,
    /// Tension–compression coupling modulus `σ_tc` (J/m⁴).
    pub sigma_tc: f64,
    /// Grain-pair distance `L` (m).
    pub l: f64,
}

/// The three specimens of the paper; they differ only in `k_c` (`MODEL.md` §5).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Specimen {
    /// Glass beads, dense: `k_c = 1.6 × 2.93e8` J/m⁴.
    GlassBeads,
    /// Toyoura sand, mid-dense: `k_c = 2.93e8` J/m⁴.
    Toyoura,
    /// Masado sand, loose: `k_c = 0.6 × 2.93e8` J/m⁴.
    Masado,
}

impl Specimen {
    /// All three, densest first.
    pub const ALL: [Specimen; 3] = [Specimen::GlassBeads, Specimen::Toyoura, Specimen::Masado];

    /// The preset's name as written in files (`glass_beads`, `toyoura`, `masado`).
    pub fn name(self) -> &'static str {
        match self {
            Specimen::GlassBeads => "glass_beads",
            Specimen::Toyoura => "toyoura",
            Specimen::Masado => "masado",
        }
    }

    /// The preset with this name.
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The factor on Toyoura's `k_c`.
    pub fn k_c_factor(self) -> f64 {
        match self {
            Specimen::GlassBeads => 1.6,
            Specimen::Toyoura => 1.0,
            Specimen::Masado => 0.6,
        }
    }

    /// The law parameters of this specimen.
    pub fn params(self) -> Params {
        Params::table1(TOYOURA_K_C * self.k_c_factor())
    }
}

/// `k_c` of Toyoura sand (J/m⁴), Table 1.
pub const TOYOURA_K_C: f64 = 2.93e8;

impl Params {
    /// Table 1 with the given compression stiffness `k_c` (J/m⁴): every other stiffness is a
    /// multiple of `k_c`, every length a multiple of `L = 0.01` m.
    pub fn table1(k_c: f64) -> Self {
        let l = 0.01;
        let b_c = 6.08 * l;
        Self {
            k_c,
            k_t: 0.1 * k_c,
            k_tau: 0.1 * k_c,
            b_c,
            b_t: 0.1 * b_c,
            b_tau0: 0.1 * b_c,
            alpha: 2.5e-5,
            alpha1: 10.0,
            k_nn: 5.0e4,
            sigma_t: 0.0,
            sigma_c: 0.34 * k_c * l,
            sigma_tt: 4.55 * k_c,
            sigma_cc: 227.27 * k_c,
            sigma_tc: -2.27 * k_c,
            l,
        }
    }

    /// Every parameter with its name, in declaration order (for tables and error messages).
    pub fn named(&self) -> [(&'static str, f64); 15] {
        [
            ("k_c", self.k_c),
            ("k_t", self.k_t),
            ("k_tau", self.k_tau),
            ("b_c", self.b_c),
            ("b_t", self.b_t),
            ("b_tau0", self.b_tau0),
            ("alpha", self.alpha),
            ("alpha1", self.alpha1),
            ("k_nn", self.k_nn),
            ("sigma_t", self.sigma_t),
            ("sigma_c", self.sigma_c),
            ("sigma_tt", self.sigma_tt),
            ("sigma_cc", self.sigma_cc),
            ("sigma_tc", self.sigma_tc),
            ("l", self.l),
        ]
    }

    /// The SI unit of a parameter named as in [`Params::named`].
    pub fn unit(name: &str) -> &'static str {
        match name {
            "k_c" | "k_t" | "k_tau" | "sigma_tt" | "sigma_cc" | "sigma_tc" => "J/m^4",
            "b_c" | "b_t" | "b_tau0" | "alpha" | "l" => "m",
            "sigma_t" | "sigma_c" => "N/m^2",
            _ => "1",
        }
    }

    /// Checks that the parameters describe a physical, well-posed law.
    ///
    /// Stiffnesses, lengths and hardening moduli must be positive (`k_tau`, `k_nn`,
    /// `sigma_t`, `sigma_c` may be zero), and the plastic potential
    /// `σ_tt λ_t² + σ_cc λ_c² + σ_tc λ_t λ_c` must be strictly convex,
    /// `σ_tc > −2√(σ_tt σ_cc)`: beyond it the plastic increments are no longer unique.
    ///
    /// # Errors
    /// [`LawError::InvalidParameter`] naming the first offending parameter, its value and what
    /// was expected.
    pub fn validate(&self) -> Result<(), LawError> {
        let bad = |name: &'static str, value: f64, expected: &'static str| {
            Err(LawError::InvalidParameter { name, value, expected })
        };
        for (name, value) in self.named() {
            if !value.is_finite() {
                return bad(name, value, "a finite number");
            }
        }
        let positive = [
            ("k_c", self.k_c),
            ("k_t", self.k_t),
            ("b_c", self.b_c),
            ("b_t", self.b_t),
            ("b_tau0", self.b_tau0),
            ("alpha", self.alpha),
            ("alpha1", self.alpha1),
            ("sigma_tt", self.sigma_tt),
            ("sigma_cc", self.sigma_cc),
            ("l", self.l),
        ];
        for (name, value) in positive {
            if value <= 0.0 {
                return bad(name, value, "a value > 0");
            }
        }
        for (name, value) in [
            ("k_tau", self.k_tau),
            ("k_nn", self.k_nn),
            ("sigma_t", self.sigma_t),
            ("sigma_c", self.sigma_c),
        ] {
            if value < 0.0 {
                return bad(name, value, "a value ≥ 0");
            }
        }
        if self.sigma_tc <= -2.0 * (self.sigma_tt * self.sigma_cc).sqrt() {
            return bad(
                "sigma_tc",
                self.sigma_tc,
                "sigma_tc > -2 sqrt(sigma_tt sigma_cc): a strictly convex plastic potential",
            );
        }
        Ok(())
    }

    /// The same parameters for a specimen whose compression stiffness is `k_c`: every
    /// stiffness and threshold scales with `k_c`, lengths are kept. This is the exact
    /// equivalence class behind the paper's universal scaling (Fig. 9b).
    pub fn scaled_to_k_c(&self, k_c: f64) -> Self {
        let r = k_c / self.k_c;
        Self {
            k_c,
            k_t: r * self.k_t,
            k_tau: r * self.k_tau,
            sigma_t: r * self.sigma_t,
            sigma_c: r * self.sigma_c,
            sigma_tt: r * self.sigma_tt,
            sigma_cc: r * self.sigma_cc,
            sigma_tc: r * self.sigma_tc,
            ..*self
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_are_valid_and_scale_with_k_c() {
        for s in Specimen::ALL {
            let p = s.params();
            p.validate().unwrap();
            assert_eq!(p.k_c, TOYOURA_K_C * s.k_c_factor());
            assert_eq!(Specimen::from_name(s.name()), Some(s));
        }
        let p = Specimen::Toyoura.params();
        assert_eq!(p.sigma_c, 0.34 * 2.93e8 * 0.01);
        assert_eq!(p.b_t, 0.1 * (6.08 * 0.01));
    }

    #[test]
    fn convexity_limit_is_refused() {
        let mut p = Specimen::Toyoura.params();
        p.sigma_tc = -2.0 * (p.sigma_tt * p.sigma_cc).sqrt() * 1.000001;
        match p.validate() {
            Err(LawError::InvalidParameter { name, .. }) => assert_eq!(name, "sigma_tc"),
            other => panic!("expected sigma_tc to be refused, got {other:?}"),
        }
        p.sigma_tc = -2.0 * (p.sigma_tt * p.sigma_cc).sqrt() * 0.999;
        p.validate().unwrap();
    }

    #[test]
    fn non_physical_values_name_the_parameter() {
        let mut p = Specimen::Toyoura.params();
        p.alpha = 0.0;
        assert!(
            matches!(p.validate(), Err(LawError::InvalidParameter { name: "alpha", .. })),
            "alpha = 0"
        );
        let mut p = Specimen::Toyoura.params();
        p.k_c = -1.0;
        assert!(matches!(p.validate(), Err(LawError::InvalidParameter { name: "k_c", .. })));
        let mut p = Specimen::Toyoura.params();
        p.b_t = f64::NAN;
        assert!(matches!(p.validate(), Err(LawError::InvalidParameter { name: "b_t", .. })));
    }
}
