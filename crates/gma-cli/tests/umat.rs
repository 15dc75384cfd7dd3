//! Tests of `gma umat props`: the PROPS of the layout in `docs/umat.md` for the defaults of
//! `gma.Material(preset, dimension=3)` and for overrides, the Abaqus block, the Kratos
//! material file, and exit code 2 with a message for bad input.

use std::process::{Command, Output};

fn gma(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gma")).args(args).output().expect("the binary runs")
}

fn stdout(args: &[&str]) -> String {
    let out = gma(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

fn json(args: &[&str]) -> serde_json::Value {
    serde_json::from_str(&stdout(args)).unwrap()
}

#[test]
fn the_defaults_are_the_preset_with_every_effect_on_lebedev_590_in_abaqus_order() {
    let v = json(&["umat", "props"]);
    assert_eq!(v["props"], serde_json::json!([1.0, 2.0, 590.0, 31.0, 0.0, 0.0]));
    // 295 computed directions (antipodal) × 6, and the three trailing outputs.
    assert_eq!(v["nstatv"], 6 * 295 + 3);
    let v = json(&["umat", "props", "--preset", "masado", "--points", "302"]);
    assert_eq!(v["props"], serde_json::json!([1.0, 3.0, 302.0, 31.0, 0.0, 0.0]));
    assert_eq!(v["nstatv"], 909);
    // With sliding at the contacts: bit 32, and nine values per direction.
    let v = json(&["umat", "props", "--points", "302", "--effects", "tangential_plasticity=true"]);
    assert_eq!(v["props"], serde_json::json!([1.0, 2.0, 302.0, 63.0, 0.0, 0.0]));
    assert_eq!(v["nstatv"], 9 * 151 + 3);
}

#[test]
fn effects_parameters_void_ratio_and_order_are_written_as_the_layout_says() {
    let v = json(&[
        "umat",
        "props",
        "--points",
        "110",
        "--effects",
        "plasticity=false,duffing=false",
        "--set",
        "k_c=3.1e8",
        "--set",
        "l=0.02",
        "--initial-void-ratio",
        "0.7",
        "--order",
        "kratos",
    ]);
    // 31 − 16 (plasticity) − 1 (duffing) = 14; k_c is row 1 of `gma presets`, l row 15.
    assert_eq!(
        v["props"],
        serde_json::json!([1.0, 2.0, 110.0, 14.0, 0.7, 1.0, 1.0, 3.1e8, 15.0, 0.02])
    );
    assert_eq!(v["nstatv"], 6 * 55 + 3);
}

#[test]
fn the_abaqus_block_and_the_kratos_file_carry_the_same_props() {
    let a =
        stdout(&["umat", "props", "--points", "302", "--set", "k_c=3.1e8", "--format", "abaqus"]);
    assert!(
        a.contains(
            "*USER MATERIAL, CONSTANTS=8, UNSYMM\n1., 2., 302., 31., 0., 0., 1., 310000000.\n"
        ),
        "{a}"
    );
    assert!(a.trim_end().ends_with("*DEPVAR\n909,"), "{a}");
    let k = json(&[
        "umat",
        "props",
        "--points",
        "26",
        "--format",
        "kratos",
        "--library",
        "/x/libgma_umat.so",
    ]);
    let m = &k["properties"][0]["Material"];
    assert_eq!(m["constitutive_law"]["name"], "SmallStrainUMAT3DLaw");
    let vars = &m["Variables"];
    assert_eq!(vars["UDSM_NAME"], "/x/libgma_umat.so");
    assert_eq!(vars["IS_FORTRAN_UDSM"], true);
    assert_eq!(vars["UMAT_PARAMETERS"], serde_json::json!([1.0, 2.0, 26.0, 31.0, 0.0, 1.0]));
    assert_eq!(vars["STATE_VARIABLES"].as_array().unwrap().len(), 6 * 13 + 3);
    let k = json(&[
        "umat",
        "props",
        "--points",
        "26",
        "--format",
        "kratos",
        "--kratos-law",
        "plane-strain",
    ]);
    assert_eq!(
        k["properties"][0]["Material"]["constitutive_law"]["name"],
        "SmallStrainUMAT2DPlaneStrainLaw"
    );
}

#[test]
fn bad_input_exits_with_2_and_names_what_was_wrong() {
    for (args, message) in [
        (vec!["--set", "k_cc=1"], "did you mean `k_c`?"),
        (vec!["--set", "k_c=-1"], "k_c = -1: expected a value > 0"),
        (vec!["--points", "300"], "PROPS(3) = 300: expected the size of a Lebedev rule"),
        (vec!["--effects", "plastcity=false"], "did you mean `plasticity`?"),
        (vec!["--effects", "plasticity=maybe"], "expected true or false"),
        (vec!["--effects", "tangential_plastcity=true"], "did you mean `tangential_plasticity`?"),
        (vec!["--order", "fortran"], "--order fortran: expected abaqus or kratos"),
        (vec!["--format", "kratos", "--order", "abaqus"], "PROPS(6) = 1"),
        (vec!["--format", "xml"], "--format xml: expected json, abaqus or kratos"),
        (vec!["--preset", "toyora"], "did you mean `toyoura`?"),
    ] {
        let mut all = vec!["umat", "props"];
        all.extend(&args);
        let out = gma(&all);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(message), "{args:?}: {err}");
    }
}
