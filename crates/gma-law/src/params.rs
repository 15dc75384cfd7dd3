//! Parameters of the grain-pair law (paper Table 1, docs/model.md §5), their validation and the
//! three specimen presets.

use serde::{Deserialize, Serialize};

use crate::LawError;

/// The parameters of one grain-pair law, in SI units.
///
/// Names follow docs/model.md: `k_c`, `k_t` (normal stiffness in compression and tension, J/m⁴),
/// `k_tau` (tangential stiffness, J/m⁴), `b_c`, `b_t`, `b_tau0` (characteristic damage
/// displacements, m), `alpha` (width of the tension/compression switch, m), `alpha1`
/// (compression factor of `B_τ`), `k_nn` (Duffing factor, dimensionless), `sigma_t`,
/// `sigma_c` (initial plastic thresholds, N/m²), `sigma_tt`, `sigma_cc`, `sigma_tc` (plastic
/// hardening moduli, J/m⁴), `l` (grain-pair distance `L`, m) and, for tangential plasticity
/// only (docs/model.md §11, beyond the paper), `mu` (contact friction coefficient), `c_tau`
/// (contact cohesion, N/m² like the normal force) and `psi` (tan ψ of the contact dilatancy).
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
    /// Contact friction coefficient `μ ≥ 0` of tangential plasticity (dimensionless;
    /// docs/model.md §11). Unused unless that effect is on.
    #[serde(default = "default_mu")]
    pub mu: f64,
    /// Contact cohesion `c ≥ 0` of tangential plasticity, in the units of the normal force
    /// `N` (N/m²; docs/model.md §11). Unused unless that effect is on.
    #[serde(default)]
    pub c_tau: f64,
    /// Contact dilatancy `tan ψ`, `0 ≤ tan ψ ≤ μ` (docs/model.md §11). Unused unless
    /// tangential plasticity is on.
    #[serde(default)]
    pub psi: f64,
}

/// The friction coefficient of a parameter set that does not give one: quartz on quartz
/// (docs/model.md §11).
fn default_mu() -> f64 {
    QUARTZ_MU
}

/// The interparticle friction of quartz, `tan 26°` (Rowe 1962, Proc. R. Soc. A 269:500,
/// φ_μ = 26° for quartz): the friction of the two sand presets (docs/model.md §11).
pub const QUARTZ_MU: f64 = 0.487_732_588_565_861_44;

/// The interparticle friction of glass ballotini, `tan 17°` (Rowe 1962, φ_μ = 17°): the
/// friction of the glass-bead preset (docs/model.md §11).
pub const GLASS_MU: f64 = 0.305_730_681_458_660_4;

/// The three specimens of the paper: Table 1 at three values of `k_c` (docs/model.md §5).
/// The parameters Table 1 gives as multiples of `k_c` ([`Param::scales_with_k_c`]: `k_t`,
/// `k_tau`, `sigma_t`, `sigma_c`, `sigma_tt`, `sigma_cc`, `sigma_tc`) differ with it, in the
/// same ratio ([`Params::scaled_to_k_c`] maps one preset's Table 1 onto another's); the
/// lengths `l`, `b_c`, `b_t`, `b_tau0`, `alpha` and the numbers `alpha1`, `k_nn` are shared.
/// Beyond the paper, the contact friction `mu` of tangential plasticity is the mineral's:
/// quartz ([`QUARTZ_MU`]) for the two sands, glass ([`GLASS_MU`]) for the beads
/// (docs/model.md §11.8); it matters only with that effect on.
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

    /// The law parameters of this specimen (Table 1 at its `k_c`, and the contact friction of
    /// its mineral, docs/model.md §11).
    pub fn params(self) -> Params {
        let mut p = Params::table1(TOYOURA_K_C * self.k_c_factor());
        if self == Specimen::GlassBeads {
            p.mu = GLASS_MU;
        }
        p
    }
}

/// One parameter of [`Params`]: its name, unit and meaning in one table, so that every list of
/// parameters (scene keys, the presets table, fitting, the Python front end) is this one and
/// the compiler checks it is complete (each `match` below is exhaustive).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Param {
    /// [`Params::k_c`].
    KC,
    /// [`Params::k_t`].
    KT,
    /// [`Params::k_tau`].
    KTau,
    /// [`Params::b_c`].
    BC,
    /// [`Params::b_t`].
    BT,
    /// [`Params::b_tau0`].
    BTau0,
    /// [`Params::alpha`].
    Alpha,
    /// [`Params::alpha1`].
    Alpha1,
    /// [`Params::k_nn`].
    KNn,
    /// [`Params::sigma_t`].
    SigmaT,
    /// [`Params::sigma_c`].
    SigmaC,
    /// [`Params::sigma_tt`].
    SigmaTt,
    /// [`Params::sigma_cc`].
    SigmaCc,
    /// [`Params::sigma_tc`].
    SigmaTc,
    /// [`Params::l`].
    L,
    /// [`Params::mu`].
    Mu,
    /// [`Params::c_tau`].
    CTau,
    /// [`Params::psi`].
    Psi,
}

impl Param {
    /// How many parameters there are.
    pub const COUNT: usize = 18;

    /// Every parameter, in the declaration order of [`Params`].
    pub const ALL: [Param; Param::COUNT] = [
        Param::KC,
        Param::KT,
        Param::KTau,
        Param::BC,
        Param::BT,
        Param::BTau0,
        Param::Alpha,
        Param::Alpha1,
        Param::KNn,
        Param::SigmaT,
        Param::SigmaC,
        Param::SigmaTt,
        Param::SigmaCc,
        Param::SigmaTc,
        Param::L,
        Param::Mu,
        Param::CTau,
        Param::Psi,
    ];

    /// The name used in scene files, tables and messages (the field name of [`Params`]).
    pub const fn name(self) -> &'static str {
        match self {
            Param::KC => "k_c",
            Param::KT => "k_t",
            Param::KTau => "k_tau",
            Param::BC => "b_c",
            Param::BT => "b_t",
            Param::BTau0 => "b_tau0",
            Param::Alpha => "alpha",
            Param::Alpha1 => "alpha1",
            Param::KNn => "k_nn",
            Param::SigmaT => "sigma_t",
            Param::SigmaC => "sigma_c",
            Param::SigmaTt => "sigma_tt",
            Param::SigmaCc => "sigma_cc",
            Param::SigmaTc => "sigma_tc",
            Param::L => "l",
            Param::Mu => "mu",
            Param::CTau => "c_tau",
            Param::Psi => "psi",
        }
    }

    /// The parameter of a name, if it is one.
    pub fn from_name(name: &str) -> Option<Param> {
        Param::ALL.into_iter().find(|p| p.name() == name)
    }

    /// The SI unit, as written in headers and messages.
    pub const fn unit(self) -> &'static str {
        match self {
            Param::KC
            | Param::KT
            | Param::KTau
            | Param::SigmaTt
            | Param::SigmaCc
            | Param::SigmaTc => "J/m^4",
            Param::BC | Param::BT | Param::BTau0 | Param::Alpha | Param::L => "m",
            Param::SigmaT | Param::SigmaC | Param::CTau => "N/m^2",
            Param::Alpha1 | Param::KNn | Param::Mu | Param::Psi => "1",
        }
    }

    /// Whether the parameter must be `> 0` (the others must be `≥ 0`, except `sigma_tc`, which
    /// is bounded below by convexity; see [`Params::validate`]).
    pub const fn strictly_positive(self) -> bool {
        match self {
            Param::KC
            | Param::KT
            | Param::BC
            | Param::BT
            | Param::BTau0
            | Param::Alpha
            | Param::Alpha1
            | Param::SigmaTt
            | Param::SigmaCc
            | Param::L => true,
            Param::KTau
            | Param::KNn
            | Param::SigmaT
            | Param::SigmaC
            | Param::SigmaTc
            | Param::Mu
            | Param::CTau
            | Param::Psi => false,
        }
    }

    /// Whether the parameter has a default when no preset gives it: the three of tangential
    /// plasticity (beyond the paper, off unless asked for; docs/model.md §11.8), whose
    /// defaults [`Params::table1`] holds. A parameter set without a preset must give every
    /// other parameter.
    pub const fn has_default(self) -> bool {
        matches!(self, Param::Mu | Param::CTau | Param::Psi)
    }

    /// Whether Table 1 makes the parameter proportional to `k_c` (what
    /// [`Params::scaled_to_k_c`] scales).
    pub const fn scales_with_k_c(self) -> bool {
        match self {
            Param::KC
            | Param::KT
            | Param::KTau
            | Param::SigmaT
            | Param::SigmaC
            | Param::SigmaTt
            | Param::SigmaCc
            | Param::SigmaTc => true,
            Param::BC
            | Param::BT
            | Param::BTau0
            | Param::Alpha
            | Param::Alpha1
            | Param::KNn
            | Param::L
            | Param::Mu
            | Param::CTau
            | Param::Psi => false,
        }
    }

    /// The parameter's value in `p`.
    pub fn get(self, p: &Params) -> f64 {
        *Self::slot_ref(self, p)
    }

    /// Sets the parameter's value in `p` (no validation: see [`Params::validate`]).
    pub fn set(self, p: &mut Params, value: f64) {
        *self.slot(p) = value;
    }

    fn slot_ref(self, p: &Params) -> &f64 {
        match self {
            Param::KC => &p.k_c,
            Param::KT => &p.k_t,
            Param::KTau => &p.k_tau,
            Param::BC => &p.b_c,
            Param::BT => &p.b_t,
            Param::BTau0 => &p.b_tau0,
            Param::Alpha => &p.alpha,
            Param::Alpha1 => &p.alpha1,
            Param::KNn => &p.k_nn,
            Param::SigmaT => &p.sigma_t,
            Param::SigmaC => &p.sigma_c,
            Param::SigmaTt => &p.sigma_tt,
            Param::SigmaCc => &p.sigma_cc,
            Param::SigmaTc => &p.sigma_tc,
            Param::L => &p.l,
            Param::Mu => &p.mu,
            Param::CTau => &p.c_tau,
            Param::Psi => &p.psi,
        }
    }

    fn slot(self, p: &mut Params) -> &mut f64 {
        match self {
            Param::KC => &mut p.k_c,
            Param::KT => &mut p.k_t,
            Param::KTau => &mut p.k_tau,
            Param::BC => &mut p.b_c,
            Param::BT => &mut p.b_t,
            Param::BTau0 => &mut p.b_tau0,
            Param::Alpha => &mut p.alpha,
            Param::Alpha1 => &mut p.alpha1,
            Param::KNn => &mut p.k_nn,
            Param::SigmaT => &mut p.sigma_t,
            Param::SigmaC => &mut p.sigma_c,
            Param::SigmaTt => &mut p.sigma_tt,
            Param::SigmaCc => &mut p.sigma_cc,
            Param::SigmaTc => &mut p.sigma_tc,
            Param::L => &mut p.l,
            Param::Mu => &mut p.mu,
            Param::CTau => &mut p.c_tau,
            Param::Psi => &mut p.psi,
        }
    }
}

impl std::fmt::Display for Param {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// `k_c` of Toyoura sand (J/m⁴), Table 1.
pub const TOYOURA_K_C: f64 = 2.93e8;

impl Params {
    /// Table 1 with the given compression stiffness `k_c` (J/m⁴): every other stiffness is a
    /// multiple of `k_c`, every length a multiple of `L = 0.01` m; the friction of tangential
    /// plasticity (beyond the paper) is quartz's, [`QUARTZ_MU`], without cohesion or
    /// dilatancy.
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
            mu: QUARTZ_MU,
            c_tau: 0.0,
            psi: 0.0,
        }
    }

    /// Every parameter with its name, in declaration order (for tables and error messages).
    pub fn named(&self) -> [(&'static str, f64); Param::COUNT] {
        Param::ALL.map(|p| (p.name(), p.get(self)))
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
        for p in Param::ALL {
            let value = p.get(self);
            if !value.is_finite() {
                return bad(p.name(), value, "a finite number");
            }
        }
        for p in Param::ALL {
            let value = p.get(self);
            if p.strictly_positive() && value <= 0.0 {
                return bad(p.name(), value, "a value > 0");
            }
            if !p.strictly_positive() && p != Param::SigmaTc && value < 0.0 {
                return bad(p.name(), value, "a value ≥ 0");
            }
        }
        if self.sigma_tc <= -2.0 * (self.sigma_tt * self.sigma_cc).sqrt() {
            return bad(
                "sigma_tc",
                self.sigma_tc,
                "sigma_tc > -2 sqrt(sigma_tt sigma_cc): a strictly convex plastic potential",
            );
        }
        if self.psi > self.mu {
            return bad(
                "psi",
                self.psi,
                "psi <= mu: a contact dilating faster than its friction would release energy \
                 on sliding (docs/model.md §11)",
            );
        }
        Ok(())
    }

    /// The same parameters for a specimen whose compression stiffness is `k_c`: every
    /// stiffness and threshold scales with `k_c`, lengths are kept. This is the exact
    /// equivalence class behind the paper's universal scaling (Fig. 9b).
    pub fn scaled_to_k_c(&self, k_c: f64) -> Self {
        let r = k_c / self.k_c;
        let mut scaled = *self;
        for p in Param::ALL.into_iter().filter(|p| p.scales_with_k_c() && *p != Param::KC) {
            p.set(&mut scaled, r * p.get(self));
        }
        scaled.k_c = k_c;
        scaled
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
    fn the_parameter_table_names_reads_and_writes_every_field_once() {
        let mut p = Specimen::Toyoura.params();
        for (k, param) in Param::ALL.into_iter().enumerate() {
            assert_eq!(Param::from_name(param.name()), Some(param));
            // A distinct value per parameter: a setter that wrote another field would be seen.
            param.set(&mut p, 1000.0 + k as f64);
        }
        let json = serde_json::to_value(p).unwrap();
        for (k, param) in Param::ALL.into_iter().enumerate() {
            assert_eq!(param.get(&p), 1000.0 + k as f64, "{param}");
            assert_eq!(json[param.name()], 1000.0 + k as f64, "{param} is the field of its name");
        }
        assert_eq!(json.as_object().unwrap().len(), Param::COUNT);
        assert_eq!(Param::from_name("L"), None);
    }

    #[test]
    fn scaling_to_k_c_scales_exactly_the_parameters_table_1_ties_to_it() {
        let p = Specimen::Toyoura.params();
        let q = p.scaled_to_k_c(2.0 * p.k_c);
        for param in Param::ALL {
            let factor = if param.scales_with_k_c() { 2.0 } else { 1.0 };
            assert_eq!(param.get(&q), factor * param.get(&p), "{param}");
        }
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
