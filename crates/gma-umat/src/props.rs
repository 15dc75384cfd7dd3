//! The PROPS layout of the UMAT (`docs/umat.md`, "PROPS"): reading a caller's PROPS into a
//! material description with an error naming the entry, and writing the PROPS of a material
//! named by a preset, a rule size, effects and parameter overrides (`gma umat props`).

use gma_batch::{SolidSpec, named_material};
use gma_homogenizer::{SolidGrid, SphereGrid, SphereReduction};
use gma_law::{EffectFlags, Param, Params, Specimen};

/// The layout's version, PROPS(1).
pub const LAYOUT_VERSION: f64 = 1.0;

/// The number of fixed entries before the `(k, value)` pairs.
pub const FIXED: usize = 6;

/// The effects in the order of their bits in PROPS(4): bit `2^i` is effect `i`.
pub const EFFECT_BITS: [&str; 6] = EffectFlags::NAMES;

/// The bit of tangential plasticity (sliding) in PROPS(4).
pub const TANGENTIAL_PLASTICITY_BIT: u32 = 32;

/// The caller's order of the three shear components, PROPS(6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ShearOrder {
    /// Abaqus (and MFront, and gma's batch): 11 22 33 12 13 23.
    Abaqus,
    /// Kratos: 11 22 33 12 23 13.
    Kratos,
}

impl ShearOrder {
    /// The value of PROPS(6).
    pub fn code(self) -> f64 {
        match self {
            Self::Abaqus => 0.0,
            Self::Kratos => 1.0,
        }
    }

    /// For each of the caller's six components, the index of gma's Voigt component
    /// `(ε11, ε22, ε33, γ12, γ13, γ23)` it holds.
    pub fn to_gma(self) -> [usize; 6] {
        match self {
            Self::Abaqus => [0, 1, 2, 3, 4, 5],
            Self::Kratos => [0, 1, 2, 3, 5, 4],
        }
    }

    /// The order's name, as `--order` takes it.
    pub fn name(self) -> &'static str {
        match self {
            Self::Abaqus => "abaqus",
            Self::Kratos => "kratos",
        }
    }
}

/// What a PROPS array describes: the material, the caller's shear order and the initial void
/// ratio.
#[derive(Debug, Clone, PartialEq)]
pub struct UmatMaterial {
    /// The 3D material (Lebedev rule, antipodal, the default grain-pair density).
    pub spec: SolidSpec,
    /// The Lebedev rule's number of points, PROPS(3).
    pub points: usize,
    /// The initial void ratio e₀ (PROPS(5), or Eqn. 61 of the parameters where it is 0).
    pub initial_void_ratio: f64,
    /// The caller's shear order, PROPS(6).
    pub order: ShearOrder,
}

impl UmatMaterial {
    /// The number of computed directions (the antipodal half of the rule).
    pub fn n_directions(&self) -> usize {
        self.spec.grid.sphere().len()
    }

    /// The values per direction in STATEV: 6, or 9 with tangential plasticity.
    pub fn per_direction(&self) -> usize {
        crate::statev::per_direction(self.spec.effects.tangential_plasticity)
    }

    /// The NSTATV this material needs: the values of every direction and the trailing
    /// outputs.
    pub fn nstatv(&self) -> usize {
        crate::statev::nstatv(self.n_directions(), self.spec.effects.tangential_plasticity)
    }
}

/// The NSTATV of a material on the Lebedev rule of `points` points (antipodal: `points / 2`
/// directions, six values each or nine with tangential plasticity, and the trailing outputs).
pub fn nstatv_for_points(points: usize, sliding: bool) -> usize {
    crate::statev::nstatv(points / 2, sliding)
}

fn entry(i: usize) -> String {
    format!("PROPS({})", i + 1)
}

fn bad(i: usize, value: f64, expected: impl std::fmt::Display) -> String {
    format!("{} = {value}: expected {expected}", entry(i))
}

/// The integer an entry holds, or an error naming it.
fn integer(props: &[f64], i: usize, what: &str) -> Result<i64, String> {
    let v = props[i];
    if v.is_finite() && v.fract() == 0.0 && v.abs() < 1e15 {
        // An integral f64 below 1e15 converts exactly.
        Ok(v as i64)
    } else {
        Err(bad(i, v, format!("an integer: {what}")))
    }
}

/// The effects of a PROPS(4) bitmask.
///
/// # Errors
/// A message naming PROPS(4) for a mask outside `0..64`, or with the bit of an effect this
/// build does not have (tangential plasticity, bit 32: the one place to wire it).
pub fn effects_from_mask(mask: i64) -> Result<EffectFlags, String> {
    if !(0..64).contains(&mask) {
        return Err(format!(
            "PROPS(4) = {mask}: expected the effects as a sum of bits in 0..=63 (1 duffing, 2 \
             tension_compression, 4 normal_damage, 8 tangential_damage, 16 plasticity, 32 \
             tangential_plasticity)"
        ));
    }
    // In range: a u32 of six bits, each the effect of the same index in EffectFlags::NAMES.
    Ok(EffectFlags::from_bits(mask as u32))
}

/// The PROPS(4) bitmask of `effects`.
pub fn mask_of(effects: &EffectFlags) -> u32 {
    effects.bits()
}

/// Reads a caller's PROPS (`props[0]` is PROPS(1)).
///
/// # Errors
/// A message naming the first offending entry, its value and what was expected.
pub fn parse(props: &[f64]) -> Result<UmatMaterial, String> {
    if props.len() < FIXED {
        return Err(format!(
            "NPROPS = {}: expected at least {FIXED} entries (version, preset, Lebedev points, \
             effects, initial void ratio, shear order), then (k, value) pairs",
            props.len()
        ));
    }
    if props[0] != LAYOUT_VERSION {
        return Err(bad(0, props[0], "1, the version of the PROPS layout this library reads"));
    }
    let preset = integer(props, 1, "the preset, 1 glass_beads, 2 toyoura, 3 masado")?;
    let specimen = usize::try_from(preset)
        .ok()
        .and_then(|p| p.checked_sub(1))
        .and_then(|p| Specimen::ALL.get(p).copied())
        .ok_or_else(|| bad(1, props[1], "the preset: 1 glass_beads, 2 toyoura or 3 masado"))?;
    let sizes = SphereGrid::lebedev_sizes();
    let offered = || {
        let s: Vec<String> = sizes.iter().map(usize::to_string).collect();
        s.join(", ")
    };
    let points = integer(props, 2, "the number of points of a Lebedev rule")?;
    let points = usize::try_from(points)
        .ok()
        .filter(|p| sizes.contains(p))
        .ok_or_else(|| bad(2, props[2], format!("the size of a Lebedev rule: {}", offered())))?;
    let effects = effects_from_mask(integer(props, 3, "the effects' bitmask")?)?;
    let e0 = props[4];
    if !(e0.is_finite() && e0 >= 0.0) {
        return Err(bad(4, e0, "the initial void ratio, ≥ 0 (0: Eqn. 61 of the parameters)"));
    }
    let order = match integer(props, 5, "the shear order, 0 Abaqus or 1 Kratos")? {
        0 => ShearOrder::Abaqus,
        1 => ShearOrder::Kratos,
        _ => {
            return Err(bad(
                5,
                props[5],
                "the shear order: 0 Abaqus (12 13 23) or 1 Kratos (12 23 13)",
            ));
        }
    };
    let pairs = &props[FIXED..];
    if pairs.len() % 2 != 0 {
        return Err(format!(
            "NPROPS = {}: expected {FIXED} fixed entries and (k, value) pairs, an even number \
             after PROPS({FIXED}); PROPS({}) has no value",
            props.len(),
            props.len()
        ));
    }
    let mut params: Params = specimen.params();
    let mut given: [Option<usize>; Param::COUNT] = [None; Param::COUNT];
    for (n, pair) in pairs.chunks(2).enumerate() {
        let i = FIXED + 2 * n;
        let rows = format!("the 1-based row of a parameter in `gma presets`, 1..={}", Param::COUNT);
        let k = integer(props, i, &rows)?;
        let row = usize::try_from(k)
            .ok()
            .filter(|k| (1..=Param::COUNT).contains(k))
            .ok_or_else(|| bad(i, pair[0], &rows))?;
        let param = Param::ALL[row - 1];
        if let Some(first) = given[row - 1] {
            return Err(bad(
                i,
                pair[0],
                format!("each parameter once: {} is set by {} already", param.name(), entry(first)),
            ));
        }
        given[row - 1] = Some(i);
        if !pair[1].is_finite() {
            return Err(bad(
                i + 1,
                pair[1],
                format!("a finite {} in {}", param.name(), param.unit()),
            ));
        }
        param.set(&mut params, pair[1]);
    }
    let grid = SphereGrid::lebedev(points, SphereReduction::Antipodal)
        .map_err(|e| bad(2, props[2], e.to_string()))?;
    let spec = SolidSpec::on(
        (params, effects),
        SolidGrid::with_default_density(grid),
        gma_law::DEFAULT_MAX_ITERATIONS,
    )
    .map_err(|e| format!("the parameters of PROPS: {e}"))?;
    let initial_void_ratio =
        if e0 == 0.0 { gma_solver::initial_void_ratio(&spec.params) } else { e0 };
    Ok(UmatMaterial { spec, points, initial_void_ratio, order })
}

/// A material as a front end names it, for [`props_of`].
#[derive(Debug, Clone, PartialEq)]
pub struct NamedMaterial<'a> {
    /// The preset (`glass_beads`, `toyoura`, `masado`).
    pub preset: &'a str,
    /// The Lebedev rule's number of points.
    pub points: usize,
    /// Effects switched on or off by name; those not named stay on (as in `gma.Material`).
    pub effects: &'a [(&'a str, bool)],
    /// Parameters overriding the preset, by name, in SI.
    pub params: &'a [(&'a str, f64)],
    /// The initial void ratio; `None`: Eqn. 61 of the parameters (PROPS(5) = 0).
    pub initial_void_ratio: Option<f64>,
    /// The caller's shear order.
    pub order: ShearOrder,
}

/// The PROPS of a named material and its NSTATV: the preset's defaults (every effect on, the
/// preset's parameters) as `gma.Material` has them, the named effects and parameters over them.
/// Only parameters that differ from the preset are written as pairs.
///
/// # Errors
/// A message naming the unknown preset, effect or parameter (with the nearest valid name), a
/// bad value, or a rule size without a Lebedev rule.
pub fn props_of(m: &NamedMaterial<'_>) -> Result<(Vec<f64>, usize), String> {
    let specimen = Specimen::from_name(m.preset);
    let (params, flags) =
        named_material(Some(m.preset), m.params, m.effects).map_err(|e| e.to_string())?;
    let specimen = specimen.ok_or_else(|| format!("preset = \"{}\": unknown", m.preset))?;
    let preset_index = Specimen::ALL.iter().position(|s| *s == specimen).unwrap_or(0) + 1;
    let e0 = m.initial_void_ratio.unwrap_or(0.0);
    let mut props = vec![
        LAYOUT_VERSION,
        preset_index as f64,
        m.points as f64,
        f64::from(mask_of(&flags)),
        e0,
        m.order.code(),
    ];
    let base = specimen.params();
    for (row, p) in Param::ALL.iter().enumerate() {
        let v = p.get(&params);
        if v.to_bits() != p.get(&base).to_bits() {
            props.push((row + 1) as f64);
            props.push(v);
        }
    }
    // The same reader the library uses checks the result (rule size, ranges, e₀).
    let parsed = parse(&props)?;
    Ok((props, parsed.nstatv()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::statev::TRAILING;

    fn toyoura() -> Vec<f64> {
        vec![1.0, 2.0, 302.0, 31.0, 0.0, 0.0]
    }

    #[test]
    fn the_fixed_entries_give_the_preset_on_the_rule_with_every_effect() {
        let m = parse(&toyoura()).unwrap();
        assert_eq!(m.spec.params, Specimen::Toyoura.params());
        assert_eq!(m.spec.effects, EffectFlags::default());
        assert_eq!(m.n_directions(), 151);
        assert_eq!(m.nstatv(), 6 * 151 + TRAILING);
        assert_eq!(m.nstatv(), nstatv_for_points(302, false));
        assert_eq!(m.order, ShearOrder::Abaqus);
        assert_eq!(m.initial_void_ratio, gma_solver::initial_void_ratio(&m.spec.params));
    }

    #[test]
    fn pairs_set_parameters_by_their_row_in_gma_presets() {
        let mut p = toyoura();
        p.extend([1.0, 3.1e8, 15.0, 0.02]);
        p[4] = 0.7;
        p[5] = 1.0;
        let m = parse(&p).unwrap();
        assert_eq!(m.spec.params.k_c, 3.1e8);
        assert_eq!(m.spec.params.l, 0.02);
        assert_eq!(m.spec.params.k_t, Specimen::Toyoura.params().k_t);
        assert_eq!(m.initial_void_ratio, 0.7);
        assert_eq!(m.order, ShearOrder::Kratos);
        assert_eq!(Param::ALL[0], Param::KC);
    }

    #[test]
    fn every_bad_entry_is_named_with_its_value_and_what_was_expected() {
        let with = |i: usize, v: f64| {
            let mut p = toyoura();
            p[i] = v;
            parse(&p).unwrap_err()
        };
        assert!(parse(&[1.0, 2.0]).unwrap_err().starts_with("NPROPS = 2: expected at least 6"));
        assert!(with(0, 2.0).starts_with("PROPS(1) = 2: expected 1"), "{}", with(0, 2.0));
        assert!(with(1, 4.0).starts_with("PROPS(2) = 4: expected the preset"));
        assert!(with(1, 1.5).starts_with("PROPS(2) = 1.5: expected an integer"));
        assert!(with(2, 300.0).starts_with("PROPS(3) = 300: expected the size of a Lebedev"));
        let sliding = parse(&{
            let mut p = toyoura();
            p[3] = 63.0;
            p
        })
        .unwrap();
        assert!(sliding.spec.effects.tangential_plasticity && sliding.spec.effects.duffing);
        assert_eq!(sliding.nstatv(), 9 * 151 + TRAILING, "nine values per direction");
        assert_eq!(mask_of(&sliding.spec.effects), 63);
        assert!(with(3, 64.0).starts_with("PROPS(4) = 64: expected the effects"));
        assert!(with(4, -0.1).starts_with("PROPS(5) = -0.1: expected the initial void ratio"));
        assert!(with(4, f64::NAN).starts_with("PROPS(5) = NaN"));
        assert!(with(5, 2.0).starts_with("PROPS(6) = 2: expected the shear order"));
        let mut p = toyoura();
        p.push(1.0);
        assert!(parse(&p).unwrap_err().contains("PROPS(7) has no value"));
        p.push(-1.0);
        let m = parse(&p).unwrap_err();
        assert!(m.contains("k_c = -1: expected a value > 0"), "{m}");
        // One past the last row of `gma presets`.
        let past = Param::ALL.len() + 1;
        p.extend([past as f64, 1.0]);
        let m = parse(&p).unwrap_err();
        assert!(m.starts_with(&format!("PROPS(9) = {past}: expected the 1-based row")), "{m}");
        let mut p = toyoura();
        p.extend([1.0, 3e8, 1.0, 3.1e8]);
        let m = parse(&p).unwrap_err();
        assert!(
            m.starts_with("PROPS(9) = 1: expected each parameter once: k_c is set by PROPS(7)")
        );
        let mut p = toyoura();
        p.extend([2.0, f64::INFINITY]);
        assert!(parse(&p).unwrap_err().starts_with("PROPS(8) = inf: expected a finite k_t"));
    }

    #[test]
    fn the_written_props_read_back_as_the_named_material() {
        let named = NamedMaterial {
            preset: "masado",
            points: 110,
            effects: &[("plasticity", false)],
            params: &[("k_c", 3.1e8)],
            initial_void_ratio: None,
            order: ShearOrder::Kratos,
        };
        let (props, nstatv) = props_of(&named).unwrap();
        assert_eq!(props, vec![1.0, 3.0, 110.0, 15.0, 0.0, 1.0, 1.0, 3.1e8]);
        assert_eq!(nstatv, 6 * 55 + TRAILING);
        let m = parse(&props).unwrap();
        assert!(!m.spec.effects.plasticity && m.spec.effects.duffing);
        let plain = NamedMaterial { effects: &[], params: &[], ..named.clone() };
        assert_eq!(props_of(&plain).unwrap().0, vec![1.0, 3.0, 110.0, 31.0, 0.0, 1.0]);
        let typo = NamedMaterial { params: &[("k_cc", 1.0)], ..named.clone() };
        assert!(props_of(&typo).unwrap_err().contains("did you mean `k_c`"));
        let sliding = NamedMaterial { effects: &[("tangential_plasticity", true)], ..named };
        let (props, nstatv) = props_of(&sliding).unwrap();
        assert_eq!(props[3], 63.0, "every effect and sliding");
        assert_eq!(nstatv, 9 * 55 + TRAILING);
    }
}
