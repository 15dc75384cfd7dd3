//! The stages of a scene in space (`dimension = 3`, beyond the paper): the laboratory's tests
//! as stage kinds, a general `mixed` stage of six conditions, stops on strain, stress, p, q, η
//! and εv, the run of such a scene, and the columns of its history table (one list, used by
//! the command line and the Python package).

use gma_homogenizer::{Material, SolidGrid};
use gma_solver::{
    Condition, MAX_STAGE_STEPS, MAX_STRAIN_COMPONENT, MIN_MAX_STEP, Measure, Quantity,
    SolidHistoryPoint, SolidPoint, SolidStage, Target,
};
use toml::Value;

use crate::read::{Section, join, number};
use crate::{DEFAULT_MAX_STEP, SceneError};

/// The stage kinds of a scene in space.
pub const SOLID_KINDS: [&str; 7] = [
    "oedometric",
    "isotropic",
    "drained_triaxial",
    "undrained_triaxial",
    "constant_p",
    "simple_shear",
    "mixed",
];

/// The component suffixes in the crate's order (`11, 22, 33, 12, 13, 23`).
const SUFFIX: [&str; 6] = gma_solver::COMPONENTS;

/// The stop keys of `until` in space and the quantity each names.
fn stop_keys() -> Vec<(String, Quantity)> {
    let mut keys = Vec::new();
    for (i, c) in SUFFIX.iter().enumerate() {
        keys.push((format!("g{c}"), Quantity::Strain(i)));
        keys.push((format!("s{c}_pa"), Quantity::Stress(i)));
        keys.push((format!("sigma{c}_kpa"), Quantity::SigmaKpa(i)));
    }
    for (k, q) in [
        ("p_kpa", Quantity::PKpa),
        ("q_kpa", Quantity::QKpa),
        ("eta", Quantity::Eta),
        ("eps1", Quantity::Eps1),
        ("epsv", Quantity::Epsv),
    ] {
        keys.push((k.to_owned(), q));
    }
    keys
}

/// The axial Green strain `G11` of an axial strain `ε1 = 1 − √(1 + 2G11)`.
fn g11_of_eps1(eps1: f64) -> f64 {
    0.5 * ((1.0 - eps1) * (1.0 - eps1) - 1.0)
}

/// Reads the axial drive of a recipe: `g11` (Green) or `eps1` (the axial shortening over the
/// initial height, compression positive), exactly one.
fn axial(s: &Section) -> Result<f64, SceneError> {
    match (s.has("g11"), s.has("eps1")) {
        (true, true) => Err(SceneError::Invalid {
            key: join(s.path, "eps1"),
            value: "given together with ".to_owned() + &join(s.path, "g11"),
            expected: "one axial drive: g11 (Green strain) or eps1 (axial strain)".into(),
        }),
        (false, false) => Err(SceneError::Missing {
            key: join(s.path, "eps1"),
            expected: "the axial strain at the end of the stage: eps1 (compression positive) \
                       or g11 (Green strain)"
                .into(),
        }),
        (true, false) => {
            let g = s.required_f64("g11", "the axial Green strain at the end of the stage")?;
            strain_target(s, "g11", g, true).map(|_| g)
        }
        (false, true) => {
            let e = s.required_f64("eps1", "the axial strain at the end of the stage")?;
            if !(e < 1.0 && e > 1.0 - 3f64.sqrt()) {
                return Err(SceneError::Invalid {
                    key: join(s.path, "eps1"),
                    value: number(e),
                    expected: format!(
                        "an axial strain in ({:.4}, 1): shorter than the whole height, and \
                         |G11| <= {MAX_STRAIN_COMPONENT}",
                        1.0 - 3f64.sqrt()
                    ),
                });
            }
            Ok(g11_of_eps1(e))
        }
    }
}

/// Checks a strain component's target `v` given as `key` (a normal component if `normal`), in
/// the plane's mixed stages and in space: a deformation, and within the range a stage may
/// reach.
pub(crate) fn strain_target(
    s: &Section,
    key: &str,
    v: f64,
    normal: bool,
) -> Result<(), SceneError> {
    if normal && v <= -0.5 {
        return Err(SceneError::Invalid {
            key: join(s.path, key),
            value: number(v),
            expected: format!(
                "{} > -0.5 (a normal strain ≤ −½ is not a deformation)",
                key.to_uppercase()
            ),
        });
    }
    if v.abs() > MAX_STRAIN_COMPONENT {
        return Err(SceneError::Invalid {
            key: join(s.path, key),
            value: number(v),
            expected: format!(
                "|{}| ≤ {MAX_STRAIN_COMPONENT} (the extension at which an unloading stops too; \
                 beyond, a stage could need an unbounded number of steps)",
                key.to_uppercase()
            ),
        });
    }
    Ok(())
}

/// A stage's `max_step` (default [`DEFAULT_MAX_STEP`]), in the plane and in space.
pub(crate) fn read_max_step(s: &Section) -> Result<f64, SceneError> {
    let max_step =
        s.f64("max_step", "the largest strain increment per step")?.unwrap_or(DEFAULT_MAX_STEP);
    if !(MIN_MAX_STEP..0.5).contains(&max_step) {
        return Err(SceneError::Invalid {
            key: join(s.path, "max_step"),
            value: number(max_step),
            expected: format!(
                "a strain increment in [{MIN_MAX_STEP:e}, 0.5): a strain component spans at \
                 most 2 in a stage, and a smaller step would need more than {MAX_STAGE_STEPS:e} \
                 steps"
            ),
        });
    }
    Ok(max_step)
}

/// A condition's target: a number, or the string `"hold"`.
fn target(s: &Section, key: &str) -> Result<Target, SceneError> {
    match s.table.get(key) {
        Some(Value::String(h)) if h == "hold" => Ok(Target::Hold),
        _ => {
            s.required_f64(key, "the value at the end of the stage, or \"hold\"").map(Target::Value)
        }
    }
}

/// The six conditions of a `mixed` stage: for each component one of `gIJ` (Green strain),
/// `sIJ_pa` (second Piola–Kirchhoff stress, Pa) or, for a normal component, `sigmaII_kpa`
/// (Cauchy stress, kPa, compression positive); each a number or `"hold"`.
fn mixed(s: &Section) -> Result<Vec<Condition>, SceneError> {
    let mut out = Vec::new();
    for (i, c) in SUFFIX.iter().enumerate() {
        let g = format!("g{c}");
        let st = format!("s{c}_pa");
        let sig = format!("sigma{c}_kpa");
        let mut options = vec![g.clone(), st.clone()];
        if i < 3 {
            options.push(sig.clone());
        }
        let given: Vec<&String> = options.iter().filter(|k| s.has(k)).collect();
        match given.len() {
            0 => {
                return Err(SceneError::Missing {
                    key: join(s.path, &g),
                    expected: format!(
                        "one of {}: the stage is under-determined without a condition on \
                         component {c}",
                        options.join(" | ")
                    ),
                });
            }
            1 => {}
            _ => {
                return Err(SceneError::Invalid {
                    key: join(s.path, given[1]),
                    value: "given together with ".to_owned() + &join(s.path, given[0]),
                    expected: format!("exactly one condition on component {c}"),
                });
            }
        }
        let key = given[0].as_str();
        let t = target(s, key)?;
        let condition = if key == g {
            if let Target::Value(v) = t {
                strain_target(s, key, v, i < 3)?;
            }
            Condition { measure: Measure::Strain(i), target: t }
        } else if key == st {
            Condition { measure: Measure::Stress(i), target: t }
        } else {
            let mut coefficients = [0.0; 3];
            coefficients[i] = 1.0;
            // σ in kPa, compression positive; the condition's measure is in Pa, tension
            // positive.
            let t = match t {
                Target::Value(v) => Target::Value(-1e3 * v),
                Target::Hold => Target::Hold,
            };
            Condition { measure: Measure::Cauchy(coefficients), target: t }
        };
        out.push(condition);
    }
    Ok(out)
}

fn read_stop(s: &Section, path: &str) -> Result<Option<(Quantity, f64)>, SceneError> {
    let Some(until) = s.table("until")? else { return Ok(None) };
    let u = Section::new(path, until);
    let keys = stop_keys();
    let names: Vec<&str> = keys.iter().map(|(k, _)| k.as_str()).collect();
    u.only(&names)?;
    let given: Vec<&(String, Quantity)> = keys.iter().filter(|(k, _)| u.has(k)).collect();
    if given.len() != 1 {
        return Err(SceneError::Invalid {
            key: path.to_owned(),
            value: format!("{} stops", given.len()),
            expected: "exactly one stop, e.g. until = { q_kpa = 300 }".into(),
        });
    }
    let (key, q) = given[0];
    let v = u.required_f64(key, "the value that ends the stage")?;
    Ok(Some((*q, v)))
}

/// Reads one `[[stage]]` table of a scene in space.
///
/// # Errors
/// A [`SceneError`] naming the key, the value and what was expected.
pub(crate) fn read_solid_stage(s: &Section) -> Result<SolidStage, SceneError> {
    if let Some(k @ ("load" | "unload")) = s.str("kind", "a stage kind")? {
        return Err(SceneError::Invalid {
            key: join(s.path, "kind"),
            value: format!("\"{k}\""),
            expected: format!(
                "a stage kind of a scene in space ({}): \"load\" and \"unload\" drive the \
                 plane model's piston; \"oedometric\" is its counterpart in space",
                SOLID_KINDS.join(", ")
            ),
        });
    }
    let kind = s.choice("kind", &SOLID_KINDS)?.ok_or_else(|| SceneError::Missing {
        key: join(s.path, "kind"),
        expected: format!("one of {}", SOLID_KINDS.join(", ")),
    })?;
    let mut valid = vec!["kind", "max_step", "until"];
    match kind {
        "oedometric" | "drained_triaxial" | "undrained_triaxial" | "constant_p" => {
            valid.extend(["g11", "eps1"])
        }
        "isotropic" => valid.push("p_kpa"),
        "simple_shear" => valid.push("g12"),
        _ => {}
    }
    let mixed_keys: Vec<String> = SUFFIX
        .iter()
        .enumerate()
        .flat_map(|(i, c)| {
            let mut k = vec![format!("g{c}"), format!("s{c}_pa")];
            if i < 3 {
                k.push(format!("sigma{c}_kpa"));
            }
            k
        })
        .collect();
    if kind == "mixed" {
        valid.extend(mixed_keys.iter().map(String::as_str));
    }
    s.only(&valid)?;
    let max_step = read_max_step(s)?;
    let mut stage = match kind {
        "oedometric" => SolidStage::oedometric(axial(s)?, max_step),
        "drained_triaxial" => SolidStage::drained_triaxial(axial(s)?, max_step),
        "undrained_triaxial" => SolidStage::undrained_triaxial(axial(s)?, max_step),
        "constant_p" => SolidStage::constant_p(axial(s)?, max_step),
        "isotropic" => {
            let p = s.required_f64("p_kpa", "the Cauchy pressure at the end of the stage (kPa)")?;
            SolidStage::isotropic(p, max_step)
        }
        "simple_shear" => {
            let g = s.required_f64("g12", "the Green shear strain at the end of the stage")?;
            strain_target(s, "g12", g, false)?;
            SolidStage::simple_shear(g, max_step)
        }
        _ => SolidStage::new(mixed(s)?, max_step),
    };
    if let Some((q, v)) = read_stop(s, &join(s.path, "until"))? {
        stage = stage.until(q, v);
    }
    Ok(stage)
}

/// A column of the history table of a run in space: its header (units in the name) and its
/// value at a point.
pub type SolidColumn = (&'static str, fn(&SolidHistoryPoint) -> f64);

/// The history table of a run in space, in order: what `gma run` writes and `gma.run_scene`
/// returns.
pub const SOLID_COLUMNS: &[SolidColumn] = &[
    ("stage", |q| q.stage as f64),
    ("G11", |q| q.strain.xx),
    ("G22", |q| q.strain.yy),
    ("G33", |q| q.strain.zz),
    ("G12", |q| q.strain.xy),
    ("G13", |q| q.strain.xz),
    ("G23", |q| q.strain.yz),
    ("S11_Pa", |q| q.stress.xx),
    ("S22_Pa", |q| q.stress.yy),
    ("S33_Pa", |q| q.stress.zz),
    ("S12_Pa", |q| q.stress.xy),
    ("S13_Pa", |q| q.stress.xz),
    ("S23_Pa", |q| q.stress.yz),
    ("sigma11_kPa", |q| q.sigma_kpa.xx),
    ("sigma22_kPa", |q| q.sigma_kpa.yy),
    ("sigma33_kPa", |q| q.sigma_kpa.zz),
    ("sigma12_kPa", |q| q.sigma_kpa.xy),
    ("sigma13_kPa", |q| q.sigma_kpa.xz),
    ("sigma23_kPa", |q| q.sigma_kpa.yz),
    ("p_kPa", |q| q.p_kpa),
    ("q_kPa", |q| q.q_kpa),
    ("p_MPa", |q| q.p_kpa * 1e-3),
    ("q_MPa", |q| q.q_kpa * 1e-3),
    ("eta", |q| q.eta.unwrap_or(f64::NAN)),
    ("K0", |q| q.k0.unwrap_or(f64::NAN)),
    ("eps1", |q| q.eps1),
    ("epsv", |q| q.epsv),
    ("void_ratio", |q| q.void_ratio),
    ("elastic_energy_J_per_m3", |q| q.elastic_energy),
    ("work_J_per_m3", |q| q.work),
    ("hardening_energy_J_per_m3", |q| q.hardening_energy),
    ("dissipated_J_per_m3", |q| q.dissipated),
    ("energy_defect_J_per_m3", |q| q.energy_defect()),
];

/// What a run in space returns: plain data, no files.
#[derive(Debug, Clone, PartialEq)]
pub struct SolidRunOutput {
    /// The initial point followed by one point per converged step.
    pub points: Vec<SolidHistoryPoint>,
    /// For each stage, the index into `points` of its last point.
    pub stage_ends: Vec<usize>,
    /// Converged steps.
    pub steps: usize,
    /// The number of directions computed per step (after the symmetry reduction).
    pub directions: usize,
}

/// Runs `stages` on `material` from the virgin state at void ratio `e0`, calling `observer`
/// after every converged step.
///
/// # Errors
/// The solver's error, as text that names the stage, the step and the residual.
pub fn run_solid(
    material: &dyn Material<SolidGrid>,
    e0: f64,
    max_cuts: usize,
    stages: &[SolidStage],
    observer: &mut dyn FnMut(&SolidHistoryPoint),
) -> Result<SolidRunOutput, gma_solver::SolidError> {
    use gma_homogenizer::Grid;
    let mut point = SolidPoint::new(material, e0)?.with_max_cuts(max_cuts);
    let history = point.run_observed(stages, 0, observer)?;
    Ok(SolidRunOutput {
        points: history.points,
        stage_ends: history.stage_ends,
        steps: point.steps(),
        directions: material.grid().len(),
    })
}

/// A one-line description of a stage in space: its conditions (the shear strains held at zero
/// of a coaxial stage left out) and its stop.
pub fn describe_solid_stage(stage: &SolidStage) -> String {
    let r = |v: f64| crate::readable_to(v, 6);
    let coaxial = (3..6).all(|i| {
        stage.conditions.iter().any(|c| {
            c.measure == Measure::Strain(i) && matches!(c.target, Target::Value(v) if v == 0.0)
        })
    });
    let mut parts = Vec::new();
    for c in &stage.conditions {
        let (name, scale, unit) = match c.measure {
            Measure::Strain(i) if coaxial && i >= 3 => continue,
            Measure::Strain(i) => (format!("G{}", SUFFIX[i]), 1.0, ""),
            Measure::Stress(i) => (format!("S{}", SUFFIX[i]), 1.0, " Pa"),
            Measure::Cauchy([0.0, 1.0, -1.0]) => {
                parts.push("sigma22 = sigma33".to_owned());
                continue;
            }
            Measure::Cauchy(k) if k.iter().all(|&v| v == 1.0 / 3.0) => ("p".into(), -1e-3, " kPa"),
            Measure::Cauchy(k) => match k.iter().position(|&v| v == 1.0) {
                Some(i) if k.iter().filter(|&&v| v != 0.0).count() == 1 => {
                    (format!("sigma{}", SUFFIX[i]), -1e-3, " kPa")
                }
                _ => (format!("{k:?} . sigma"), -1e-3, " kPa"),
            },
            Measure::Volume => ("volume".into(), 1.0, ""),
        };
        parts.push(match c.target {
            Target::Value(v) => format!("{name} -> {}{unit}", r(scale * v)),
            Target::Hold => format!("{name} held"),
        });
    }
    let mut text = parts.join(", ");
    if let Some(stop) = stage.until {
        text.push_str(&format!(", until {} = {}", stop.quantity, r(stop.value)));
    }
    text
}
