//! `gma umat props`: the PROPS and NSTATV of gma's UMAT for a named material
//! (`docs/umat.md`), as JSON, as the `*USER MATERIAL`/`*DEPVAR` block of an Abaqus input file,
//! or as a Kratos material file. Written by the library's own layout (`gma_umat::props_of`),
//! so the defaults — every effect on, the preset's parameters, Lebedev 590 — are those of
//! `gma.Material(preset, dimension=3)`.

use anyhow::anyhow;
use gma_umat::{NamedMaterial, ShearOrder, props_of};

use crate::Failure;

/// `gma umat …`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: UmatCommand,
}

#[derive(Debug, clap::Subcommand)]
enum UmatCommand {
    /// Print the PROPS and NSTATV of a material for the UMAT (docs/umat.md).
    #[command(after_help = "Examples:\n  gma umat props --preset toyoura --points 302\n  \
        gma umat props --preset masado --effects plasticity=false --set k_c=3.1e8\n  \
        gma umat props --preset toyoura --points 302 --format abaqus\n  \
        gma umat props --preset toyoura --points 110 --format kratos --library /opt/libgma_umat.so\n\n\
        PROPS(1) is the layout's version, PROPS(2) the preset, PROPS(3) the Lebedev rule,\n\
        PROPS(4) the effects' bitmask, PROPS(5) e0 (0: Eqn. 61), PROPS(6) the shear order, then\n\
        (row of `gma presets`, value) pairs for the parameters that differ from the preset.")]
    Props(PropsArgs),
}

#[derive(Debug, clap::Args)]
struct PropsArgs {
    /// The preset: glass_beads, toyoura or masado.
    #[arg(long, default_value = "toyoura")]
    preset: String,
    /// The number of points of the Lebedev rule (antipodal: half of them are computed).
    #[arg(long, default_value_t = 590)]
    points: usize,
    /// Effects switched on or off, NAME=true|false separated by commas (those not named stay
    /// on): duffing, tension_compression, normal_damage, tangential_damage, plasticity.
    #[arg(long, value_name = "NAME=BOOL,...")]
    effects: Option<String>,
    /// A parameter overriding the preset, NAME=VALUE in SI (k_c=3.1e8); repeatable.
    #[arg(long = "set", value_name = "NAME=VALUE")]
    sets: Vec<String>,
    /// The initial void ratio e0 [default: Eqn. 61 of the parameters].
    #[arg(long)]
    initial_void_ratio: Option<f64>,
    /// The caller's order of the shear components: abaqus (12 13 23) or kratos (12 23 13)
    /// [default: kratos with --format kratos, else abaqus].
    #[arg(long)]
    order: Option<String>,
    /// What to print: json ({"props": [...], "nstatv": N}), abaqus (*USER MATERIAL and
    /// *DEPVAR) or kratos (a Kratos material file for SmallStrainUMAT3DLaw).
    #[arg(long, default_value = "json")]
    format: String,
    /// With --format kratos: UDSM_NAME, the library's path (or a name on LD_LIBRARY_PATH).
    #[arg(long, default_value = "libgma_umat.so")]
    library: String,
    /// With --format kratos: the constitutive law, 3d (SmallStrainUMAT3DLaw) or plane-strain
    /// (SmallStrainUMAT2DPlaneStrainLaw).
    #[arg(long, default_value = "3d")]
    kratos_law: String,
    /// With --format kratos: the model part the material belongs to.
    #[arg(long, default_value = "PorousDomain.Soil")]
    model_part: String,
}

fn bad(message: String) -> Failure {
    Failure { code: 2, error: anyhow!(message) }
}

/// A `NAME=VALUE` argument.
fn split<'a>(arg: &'a str, option: &str) -> Result<(&'a str, &'a str), Failure> {
    arg.split_once('=')
        .map(|(k, v)| (k.trim(), v.trim()))
        .ok_or_else(|| bad(format!("{option} {arg}: expected NAME=VALUE")))
}

/// A number as an Abaqus data line wants it: integers with a trailing point, others in the
/// shortest form that reads back to the same double.
fn fortran(v: f64) -> String {
    if v.fract() == 0.0 && v.abs() < 1e15 { format!("{v}.") } else { format!("{v:e}") }
}

/// Runs `gma umat …`.
pub fn run(args: &Args) -> Result<(), Failure> {
    let UmatCommand::Props(a) = &args.command;
    let mut effects = Vec::new();
    for item in a.effects.iter().flat_map(|e| e.split(',')).filter(|s| !s.trim().is_empty()) {
        let (name, value) = split(item, "--effects")?;
        let on = match value {
            "true" | "on" | "1" => true,
            "false" | "off" | "0" => false,
            other => {
                return Err(bad(format!("--effects {name}={other}: expected true or false")));
            }
        };
        effects.push((name, on));
    }
    let mut params = Vec::new();
    for s in &a.sets {
        let (name, value) = split(s, "--set")?;
        let v: f64 = value
            .parse()
            .map_err(|_| bad(format!("--set {name}={value}: expected a number in SI units")))?;
        params.push((name, v));
    }
    let order = match (a.order.as_deref(), a.format.as_str()) {
        (None, "kratos") | (Some("kratos"), _) => ShearOrder::Kratos,
        (None | Some("abaqus"), _) => ShearOrder::Abaqus,
        (Some(other), _) => {
            return Err(bad(format!("--order {other}: expected abaqus or kratos")));
        }
    };
    if a.format == "kratos" && order != ShearOrder::Kratos {
        return Err(bad(
            "--order abaqus with --format kratos: Kratos passes its shears as 12 23 13, so its \
             material file has PROPS(6) = 1 (--order kratos)"
                .to_owned(),
        ));
    }
    let named = NamedMaterial {
        preset: &a.preset,
        points: a.points,
        effects: &effects,
        params: &params,
        initial_void_ratio: a.initial_void_ratio,
        order,
    };
    let (props, nstatv) = props_of(&named).map_err(bad)?;
    let text = match a.format.as_str() {
        "json" => serde_json::json!({ "props": props, "nstatv": nstatv }).to_string(),
        "abaqus" => {
            // UNSYMM: gma's consistent tangent is not symmetric (docs/python.md).
            let mut t = format!(
                "** gma {} on Lebedev {} (docs/umat.md); shear order {}\n*MATERIAL, NAME=GMA_{}\n\
                 *USER MATERIAL, CONSTANTS={}, UNSYMM\n",
                a.preset,
                a.points,
                order.name(),
                a.preset.to_uppercase(),
                props.len()
            );
            for line in props.chunks(8) {
                let v: Vec<String> = line.iter().map(|v| fortran(*v)).collect();
                t.push_str(&format!("{}\n", v.join(", ")));
            }
            t.push_str(&format!("*DEPVAR\n{nstatv},"));
            t
        }
        "kratos" => {
            let law = match a.kratos_law.as_str() {
                "3d" => "SmallStrainUMAT3DLaw",
                "plane-strain" => "SmallStrainUMAT2DPlaneStrainLaw",
                other => {
                    return Err(bad(format!("--kratos-law {other}: expected 3d or plane-strain")));
                }
            };
            // Written by hand so that the two arrays stay on one line each (the file is read
            // by Kratos' JSON parser, which does not care, and by people, who do).
            let string = |v: &str| serde_json::Value::from(v).to_string();
            let array = |v: &[f64]| serde_json::Value::from(v).to_string();
            format!(
                "{{\n  \"properties\": [{{\n    \"model_part_name\": {},\n    \"properties_id\": 1,\n    \
                 \"Material\": {{\n      \"constitutive_law\": {{ \"name\": {} }},\n      \
                 \"Variables\": {{\n        \"UDSM_NAME\": {},\n        \"IS_FORTRAN_UDSM\": true,\n        \
                 \"UMAT_PARAMETERS\": {},\n        \"STATE_VARIABLES\": {}\n      }},\n      \
                 \"Tables\": {{}}\n    }}\n  }}]\n}}",
                string(&a.model_part),
                string(law),
                string(&a.library),
                array(&props),
                array(&vec![0.0; nstatv])
            )
        }
        other => {
            return Err(bad(format!("--format {other}: expected json, abaqus or kratos")));
        }
    };
    println!("{text}");
    Ok(())
}
