//! Tests of `gma fit`: a complete result that `gma run` reproduces, and bad input — exit
//! code 2, a message naming what is wrong, nothing written.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gma(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gma")).args(args).output().expect("the binary runs")
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// A scratch directory that is removed when the test ends (pass or fail).
struct Scratch(PathBuf);

impl Scratch {
    fn new(name: &str) -> Self {
        let dir = std::env::temp_dir().join(format!("gma-cli-fit-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Self(dir)
    }

    fn file(&self, name: &str, contents: &str) -> PathBuf {
        let path = self.0.join(name);
        std::fs::write(&path, contents).unwrap();
        path
    }

    fn entries(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

const COARSE: &str = "[material]\npreset = \"toyoura\"\n[grid]\nn_theta = 36\n\
                      [fit]\nstarts = 1\nmax_step = 1e-3\n";

#[test]
fn a_fit_writes_a_complete_result_that_gma_run_reproduces() {
    let dir = Scratch::new("ok");
    let config = dir.file("fit.toml", COARSE);
    let out = dir.0.join("result");
    let data = root().join("fixtures/kfs/OE12.csv");
    let o = gma(&[
        "fit",
        data.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let line: serde_json::Value = serde_json::from_str(text(&o.stdout).trim()).unwrap();
    assert_eq!(line["status"], "ok");
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
    assert_eq!(report["rms_void_ratio"], line["rms_void_ratio"]);
    let rms = report["rms_void_ratio"].as_f64().unwrap();
    // A fit of OE12 with the default free set lands at a few 1e-3 (docs/calibration.md).
    assert!(rms > 5e-4 && rms < 1e-2, "rms {rms}");
    // Every parameter, fitted or not: Table 1 and the three of tangential plasticity.
    assert_eq!(report["parameters"].as_array().unwrap().len(), 18);
    assert_eq!(report["n_points"], 83);
    for key in [
        "correlation",
        "singular_values",
        "not_identifiable",
        "outliers",
        "n_simulations",
        "wall_s",
    ] {
        assert!(!report[key].is_null(), "fit.json has {key}");
    }
    // Every start says why it stopped and whether that is convergence; the line repeats the
    // best start's.
    assert_eq!(line["converged"], report["converged"]);
    for start in report["starts"].as_array().unwrap() {
        let status = start["status"].as_str().unwrap();
        let converged = start["converged"].as_bool().unwrap();
        assert_eq!(converged, status == "converged" || status == "zero_residual", "{start}");
    }
    // Every identifiable parameter has a profile interval, and it contains the value.
    let identifiable: Vec<&serde_json::Value> = report["parameters"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|p| p["identifiable"] == true)
        .collect();
    assert!(!identifiable.is_empty());
    for p in identifiable {
        let v = p["value"].as_f64().unwrap();
        let profile = &p["profile"];
        assert_eq!(profile["level"], 1.0, "{p}");
        assert!(profile["lower"].as_f64().is_none_or(|lo| lo < v), "{p}");
        assert!(profile["upper"].as_f64().is_none_or(|hi| hi > v), "{p}");
        assert!(!profile["points"].as_array().unwrap().is_empty(), "{p}");
    }
    let points = std::fs::read_to_string(out.join("points.csv")).unwrap();
    assert_eq!(points.lines().count(), 1 + 84);
    for stem in ["sigma_strain", "e_log_sigma", "residuals"] {
        for ext in ["svg", "png"] {
            assert!(out.join(format!("figures/{stem}.{ext}")).exists(), "{stem}.{ext}");
        }
    }
    assert_eq!(dir.entries(), ["fit.toml", "result"], "no temporary directory is left");

    // The fitted scene runs, and its history is the fitted one.
    let rerun = dir.0.join("rerun");
    let fitted = out.join("fitted.toml");
    let o = gma(&["run", fitted.to_str().unwrap(), "--out", rerun.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let fitted_history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let run_history = std::fs::read_to_string(rerun.join("history.csv")).unwrap();
    // The same columns, units and numbers: the fit writes `gma run`'s history table.
    assert_eq!(fitted_history.lines().next(), run_history.lines().next());
    assert_eq!(fitted_history, run_history);
}

#[test]
fn bad_input_exits_with_2_names_what_is_wrong_and_writes_nothing() {
    let dir = Scratch::new("bad");
    let good = std::fs::read_to_string(root().join("fixtures/kfs/OE6.csv")).unwrap();
    let with_cell = |line: usize, cell: &str| -> String {
        good.lines()
            .enumerate()
            .map(|(i, l)| {
                if i + 1 == line {
                    let mut cells: Vec<&str> = l.split(',').collect();
                    cells[2] = cell;
                    cells.join(",") + "\n"
                } else {
                    format!("{l}\n")
                }
            })
            .collect()
    };
    // Every line without its first cell (the stress).
    let without_stress: String =
        good.lines().map(|l| l.split_once(',').unwrap().1.to_owned() + "\n").collect();
    let loading_only: String = good.lines().take(29).map(|l| format!("{l}\n")).collect();
    let cases: Vec<(&str, String, String, &str)> = vec![
        ("missing column", without_stress, COARSE.into(), "no stress column"),
        (
            "misnamed column",
            good.replacen("sigma_kpa", "sigma_kPa", 1),
            COARSE.into(),
            "unknown column `sigma_kPa` (did you mean `sigma_kpa`?)",
        ),
        (
            "non-numeric cell",
            with_cell(12, "0.9x"),
            COARSE.into(),
            "line 12 (data row 11), column `void_ratio`: \"0.9x\" is not a number",
        ),
        (
            "NaN",
            with_cell(20, "NaN"),
            COARSE.into(),
            "line 20 (data row 19), column `void_ratio` = NaN",
        ),
        ("one branch only", loading_only, COARSE.into(), "one branch only"),
        (
            "fewer points than free parameters",
            "sigma_kpa,void_ratio\n0,0.9\n10,0.89\n100,0.87\n0,0.88\n".into(),
            COARSE.into(),
            "3 measured points (residuals) for 6 free parameters",
        ),
        (
            "unknown parameter",
            good.clone(),
            COARSE.replace("starts = 1", "free = [\"k_cc\"]"),
            "`fit.free[0]` = \"k_cc\": expected a parameter name (did you mean \"k_c\"?)",
        ),
        (
            "non-fittable parameter",
            good.clone(),
            COARSE.replace("starts = 1", "free = [\"l\"]"),
            "`fit.free[0]` = \"l\": expected a fittable parameter",
        ),
        (
            "bounds that exclude the start",
            good.clone(),
            COARSE.replace("starts = 1", "free = [\"k_c\"]\nbounds = { k_c = [1e6, 1e7] }"),
            "bounds that contain the start value k_c = 2.93e8",
        ),
        (
            "unknown key",
            good.clone(),
            COARSE.replace("starts = 1", "start = 1"),
            "unknown key `fit.start` (did you mean `fit.starts`?)",
        ),
    ];
    for (what, data, config, expected) in cases {
        let data_path = dir.file("data.csv", &data);
        let config_path = dir.file("fit.toml", &config);
        let out = dir.0.join("out");
        let o = gma(&[
            "fit",
            data_path.to_str().unwrap(),
            "--config",
            config_path.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        let stderr = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {stderr}");
        assert!(stderr.contains(expected), "{what}: `{expected}` not in {stderr}");
        assert!(!stderr.contains("panicked"), "{what}: {stderr}");
        assert!(o.stdout.is_empty(), "{what}: {}", text(&o.stdout));
        assert_eq!(dir.entries(), ["data.csv", "fit.toml"], "{what}: nothing is written");
    }
    let o = gma(&["fit", dir.0.join("absent.csv").to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("cannot read"), "{}", text(&o.stderr));
}

#[test]
fn fit_help_shows_an_example() {
    let o = gma(&["fit", "--help"]);
    let help = text(&o.stdout);
    assert!(help.contains("Example") && help.contains("gma fit fixtures/kfs/"), "{help}");
    let o = gma(&["--help"]);
    assert!(text(&o.stdout).contains("fit"));
}

#[test]
fn strain_only_data_take_e0_from_the_configuration() {
    let dir = Scratch::new("strain");
    // OE12 without its void ratio column: e is computed from e₀ and the strain.
    let full = std::fs::read_to_string(root().join("fixtures/kfs/OE12.csv")).unwrap();
    let strain_only: String =
        full.lines().map(|l| l.rsplit_once(',').unwrap().0.to_owned() + "\n").collect();
    let data = dir.file("strain.csv", &strain_only);
    let out = dir.0.join("out");
    let run = |config: &str| {
        let config = dir.file("fit.toml", config);
        gma(&[
            "fit",
            data.to_str().unwrap(),
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let o = run(COARSE);
    assert_eq!(o.status.code(), Some(2));
    assert!(text(&o.stderr).contains("data.initial_void_ratio"), "{}", text(&o.stderr));
    let o = run(&format!("{COARSE}[data]\ninitial_void_ratio = 0.72148\n"));
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
    assert_eq!(report["initial_void_ratio"], 0.72148);
    // e = e₀ − (1 + e₀) ε, the README's relation, to the printed digits of the file.
    let points = report["points"].as_array().unwrap();
    let row = &points[28];
    let expected = 0.72148 - 1.72148 * 0.01097;
    assert!((row["void_ratio"].as_f64().unwrap() - expected).abs() < 1e-12, "{row}");
    assert!((row["void_ratio"].as_f64().unwrap() - 0.70260).abs() < 1e-5, "{row}");
}

const COARSE_3D: &str = "dimension = 3\n[material]\npreset = \"toyoura\"\nk_c = 5.74e7\n\
                         [grid]\nkind = \"lebedev\"\npoints = 50\nreduction = \"octant\"\n\
                         [fit]\nfree = [\"k_c\", \"k_tau\"]\nstarts = 1\nmax_step = 4e-3\n";

#[test]
fn a_joint_fit_of_an_oedometer_and_a_triaxial_test_writes_each_test_that_gma_run_reproduces() {
    let dir = Scratch::new("joint");
    let config = dir.file("fit.toml", COARSE_3D);
    let out = dir.0.join("result");
    let oe = root().join("fixtures/kfs/OE9.csv");
    let tmd = root().join("fixtures/kfs-triaxial/TMD14.csv");
    let o = gma(&[
        "fit",
        oe.to_str().unwrap(),
        tmd.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let line: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(line["tests"], serde_json::json!(["OE9", "TMD14"]));
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
    let tests = report["tests"].as_array().unwrap();
    assert!(tests[0]["rms_void_ratio"].as_f64().unwrap() > 0.0);
    assert!(tests[0]["rms_q_kpa"].is_null());
    assert!(tests[1]["rms_q_kpa"].as_f64().unwrap() > 0.0);
    assert!(tests[1]["rms_epsv_percent"].as_f64().unwrap() > 0.0);
    // One test of each kind: the overall RMS of a quantity is that test's own.
    assert_eq!(report["rms_q_kpa"], tests[1]["rms_q_kpa"]);
    assert_eq!(report["rms_void_ratio"], tests[0]["rms_void_ratio"]);
    // σ3 = p − q/3 of TMD14's first row.
    let s3 = tests[1]["cell_pressure_kpa"].as_f64().unwrap();
    assert!((s3 - (298.97 - 1.6 / 3.0)).abs() < 1e-9, "{s3}");
    for name in ["OE9", "TMD14"] {
        let sub = out.join(name);
        for f in ["fitted.toml", "history.csv", "points.csv"] {
            assert!(sub.join(f).is_file(), "{name}/{f}");
        }
        let again = dir.0.join(format!("again-{name}"));
        let r = gma(&[
            "run",
            sub.join("fitted.toml").to_str().unwrap(),
            "--out",
            again.to_str().unwrap(),
        ]);
        assert!(r.status.success(), "{name}: {}", text(&r.stderr));
        assert_eq!(
            std::fs::read_to_string(sub.join("history.csv")).unwrap(),
            std::fs::read_to_string(again.join("history.csv")).unwrap(),
            "{name}: gma run on the fitted scene gives the fitted history"
        );
    }
    assert!(out.join("TMD14/figures/q_eps1.png").is_file());
    assert!(out.join("OE9/figures/e_log_sigma.png").is_file());
}

#[test]
fn a_triaxial_test_in_a_plane_configuration_exits_with_2_and_writes_nothing() {
    let dir = Scratch::new("tri2d");
    let config = dir.file("fit.toml", COARSE);
    let out = dir.0.join("result");
    let tmd = root().join("fixtures/kfs-triaxial/TMD8.csv");
    let o = gma(&[
        "fit",
        tmd.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    let e = text(&o.stderr);
    assert!(e.contains("dimension = 3") && e.contains("TMD8"), "{e}");
    assert_eq!(dir.entries(), vec!["fit.toml".to_owned()]);
}

#[test]
fn off_a_terminal_each_finished_start_is_one_json_line_on_stderr() {
    let dir = Scratch::new("progress");
    let config = dir.file("fit.toml", &COARSE.replace("starts = 1", "starts = 3"));
    let out = dir.0.join("result");
    let data = root().join("fixtures/kfs/OE12.csv");
    let o = gma(&[
        "fit",
        data.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let lines: Vec<serde_json::Value> = text(&o.stderr)
        .lines()
        .filter(|l| l.starts_with('{'))
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let mut starts: Vec<u64> = lines
        .iter()
        .filter(|l| l["event"] == "start_done")
        .map(|l| l["start"].as_u64().unwrap())
        .collect();
    starts.sort_unstable();
    assert_eq!(starts, vec![0, 1, 2], "{lines:?}");
    // The best start's line has the RMS the report gives.
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("fit.json")).unwrap()).unwrap();
    let best = report["best_start"].as_u64().unwrap();
    let line = lines.iter().find(|l| l["start"] == best).unwrap();
    let (a, b) = (line["rms"].as_f64().unwrap(), report["rms_void_ratio"].as_f64().unwrap());
    assert!((a - b).abs() <= 1e-12 * b, "{a} vs {b}");
    // stdout keeps the one result line.
    assert_eq!(text(&o.stdout).lines().count(), 1);
}
