//! Tests of the `gma` binary: exit codes, messages, complete-or-absent outputs, the
//! reproducer of a failed run, and the help texts.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gma(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gma")).args(args).output().expect("the binary runs")
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A fresh scratch directory for one test, removed with everything in it when the test ends
/// (also when it fails).
struct Scratch(PathBuf);

impl Scratch {
    fn join(&self, path: impl AsRef<Path>) -> PathBuf {
        self.0.join(path)
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("gma-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    Scratch(dir)
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn bad_scenes_exit_with_2_a_named_key_and_no_output() {
    let dir = scratch("bad");
    for entry in std::fs::read_dir(root().join("fixtures/bad")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let expected = std::fs::read_to_string(path.with_extension("expected")).unwrap();
        let out = dir.join("out");
        let run_only = path.with_extension("run-only").exists();
        let mut commands =
            vec![vec!["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()]];
        if run_only {
            let o = gma(&["check", path.to_str().unwrap()]);
            assert_eq!(
                o.status.code(),
                Some(0),
                "{}: well-formed, found only by running",
                path.display()
            );
        } else {
            commands.push(vec!["check", path.to_str().unwrap()]);
        }
        for args in commands {
            let o = gma(&args);
            let stderr = text(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{}: {args:?}: {stderr}", path.display());
            assert!(stderr.contains(expected.trim_end()), "{}: {stderr}", path.display());
            assert!(!stderr.contains("panicked"), "{stderr}");
        }
        assert!(!out.exists(), "{}: an output directory was left behind", path.display());
    }
}

#[test]
fn a_run_writes_a_complete_result() {
    let dir = scratch("run");
    let scene = dir.join("small.toml");
    std::fs::write(
        &scene,
        "name = \"small\"\n[material]\npreset = \"glass_beads\"\n[grid]\nn_theta = 40\n\
         [[stage]]\nkind = \"load\"\nuntil = { sigma22_mpa = 5.0 }\nmax_step = 1e-3\n\
         [[stage]]\nkind = \"unload\"\nuntil = { s22 = 0.0 }\nmax_step = 1e-3\n\
         [output]\npolar = { strains = [0.01, 0.02], fields = [\"D_eta\"] }\n",
    )
    .unwrap();
    let out = dir.join("result");
    let o = gma(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    // Not a terminal: one JSON line on stdout.
    let line: serde_json::Value = serde_json::from_str(text(&o.stdout).trim()).unwrap();
    assert_eq!(line["status"], "ok");
    let history = std::fs::read_to_string(out.join("history.csv")).unwrap();
    let header = history.lines().next().unwrap();
    assert!(header.contains("sigma22_MPa") && header.contains("S22_N_per_m"), "{header}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let peak = summary["stages"][0]["end"]["sigma22_MPa"].as_f64().unwrap();
    assert!((peak - 5.0).abs() < 1e-8, "the stop is met exactly: {peak}");
    assert_eq!(history.lines().count() - 1, summary["steps"].as_u64().unwrap() as usize + 1);
    let polar = std::fs::read_to_string(out.join("polar/index.csv")).unwrap();
    assert!(polar.lines().count() >= 3, "{polar}");
    assert!(out.join("figures/sigma22_vs_G.svg").exists());
    assert!(out.join("figures/polar_D_eta.png").exists());
    // No temporary directory is left next to the result.
    let leftovers: Vec<_> = std::fs::read_dir(&dir.0)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains("partial"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn a_failed_run_writes_a_reproducer_and_prints_the_replay_command() {
    let dir = scratch("fail");
    let out = dir.join("cap");
    let scene = root().join("fixtures/bad/solver-failure/iteration-cap.toml");
    let o = gma(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    let stderr = text(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{stderr}");
    assert!(!out.exists(), "no result directory for a failed run");
    let reproducer = dir.join("cap.failed/reproducer");
    assert!(stderr.contains(&format!("gma replay {}", reproducer.display())), "{stderr}");
    assert!(stderr.contains("θ = ") && stderr.contains("iterations"), "{stderr}");
    assert_eq!(
        std::fs::read_to_string(reproducer.join("scene.toml")).unwrap(),
        std::fs::read_to_string(&scene).unwrap()
    );
    // The replay fails the same way; with the cap lifted it completes.
    let o = gma(&["replay", reproducer.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(1), "{}", text(&o.stderr));
    let fixed = std::fs::read_to_string(reproducer.join("scene.toml"))
        .unwrap()
        .replace("max_iterations = 1\n", "max_iterations = 100\n");
    std::fs::write(reproducer.join("scene.toml"), fixed).unwrap();
    let replayed = dir.join("replayed");
    let o = gma(&["replay", reproducer.to_str().unwrap(), "--out", replayed.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    assert!(replayed.join("summary.json").exists());
}

#[test]
fn help_shows_examples_and_presets_list_every_parameter() {
    let o = gma(&["--help"]);
    assert!(text(&o.stdout).contains("gma run fixtures/scenes/"));
    for sub in ["run", "check", "presets", "replay"] {
        let o = gma(&[sub, "--help"]);
        assert!(text(&o.stdout).contains("Example"), "{sub} --help");
    }
    let o = gma(&["presets", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    assert_eq!(v["glass_beads"]["k_c"].as_f64().unwrap(), 1.6 * 2.93e8);
    assert_eq!(v["masado"]["k_c"].as_f64().unwrap(), 0.6 * 2.93e8);
    // Table 1 and the three parameters of tangential plasticity (docs/model.md §11.8).
    assert_eq!(v["toyoura"].as_object().unwrap().len(), 18);
    let o = gma(&["presets"]);
    assert!(text(&o.stdout).contains("sigma_tc"));
}

/// A short scene for the override tests.
const SHORT: &str = "name = \"short\"\n[material]\npreset = \"toyoura\"\n[grid]\nn_theta = 16\n\
                     [[stage]]\nkind = \"load\"\nuntil = { strain = 0.01 }\nmax_step = 1e-3\n\
                     [output]\nplots = false\n";

#[test]
fn set_overrides_act_as_the_edited_file_and_bad_ones_name_key_and_value() {
    let dir = scratch("set");
    let scene = dir.join("short.toml");
    std::fs::write(&scene, SHORT).unwrap();
    let edited = dir.join("edited.toml");
    let edited_text = SHORT
        .replace("preset = \"toyoura\"", "preset = \"toyoura\"\nk_c = 3.1e8\nscale_with_k_c = true")
        .replace("n_theta = 16", "n_theta = 24");
    std::fs::write(&edited, edited_text).unwrap();
    let (a, b) = (dir.join("a"), dir.join("b"));
    let s = scene.to_str().unwrap();
    let o = gma(&[
        "run",
        s,
        "--out",
        a.to_str().unwrap(),
        "--set",
        "k_c=3.1e8",
        "--set",
        "scale_with_k_c=true",
        "--set",
        "grid.n_theta=24",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let o = gma(&["run", edited.to_str().unwrap(), "--out", b.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let history = |d: &Path| std::fs::read_to_string(d.join("history.csv")).unwrap();
    assert_eq!(history(&a), history(&b), "--set is the edited file, bit for bit");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(a.join("summary.json")).unwrap()).unwrap();
    let r = 3.1e8 / 2.93e8;
    assert_eq!(summary["params"]["k_tau"].as_f64().unwrap(), r * (0.1 * 2.93e8));

    for (arg, message) in [
        ("k_c", "`--set` = \"k_c\": expected KEY=VALUE"),
        ("k_c=abc", "`material.k_c` = \"abc\""),
        ("k_c=-1", "`material.k_c` = -1"),
        ("kc=3e8", "did you mean `material.k_c`"),
        ("gird.n_theta=72", "`--set` = \"gird.n_theta=72\""),
    ] {
        let out = dir.join("bad");
        let o = gma(&["run", s, "--out", out.to_str().unwrap(), "--set", arg]);
        assert_eq!(o.status.code(), Some(2), "--set {arg}");
        assert!(text(&o.stderr).contains(message), "--set {arg}: {}", text(&o.stderr));
        assert!(!out.exists(), "--set {arg}: nothing written");
    }
}

#[test]
fn check_prints_readable_text_with_numbers_free_of_round_off() {
    // Every parameter of Masado written out as `gma presets --json` gives it: its sigma_c is
    // 597720.0000000001 in f64, and `gma check` prints it as 597720.
    let dir = scratch("check");
    let o = gma(&["presets", "--json"]);
    let v: serde_json::Value = serde_json::from_str(&text(&o.stdout)).unwrap();
    let masado = v["masado"].as_object().unwrap();
    assert_eq!(masado["sigma_c"].to_string(), "597720.0000000001");
    let params: String = masado.iter().map(|(k, v)| format!("{k} = {v}\n")).collect();
    let scene = dir.join("full.toml");
    std::fs::write(
        &scene,
        format!(
            "name = \"full\"\n[material]\n{params}[effects]\nplasticity = false\n\
             [[stage]]\nkind = \"mixed\"\ns11 = -2e5\ns22 = -2e5\ng12 = 0.0\n"
        ),
    )
    .unwrap();
    let o = gma(&["check", scene.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let out = text(&o.stdout);
    assert!(out.contains("sigma_c = 597720 N/m^2"), "{out}");
    assert!(!out.contains("0000000001") && !out.contains("EffectFlags") && !out.contains('{'));
    assert!(
        out.contains(
            "on: duffing, tension_compression, normal_damage, tangential_damage; off: plasticity"
        ),
        "{out}"
    );
    assert!(out.contains("stage 0     mixed: S11 → -200000 N/m (σ11 4.391 MPa)"), "{out}");
    // The set value shows in the report.
    let fig = root().join("fixtures/scenes/fig3-toyoura.toml");
    let o = gma(&["check", fig.to_str().unwrap(), "--set", "k_c=3.1e8"]);
    let out = text(&o.stdout);
    assert!(out.contains("preset toyoura with k_c = 3.1e8 J/m^4"), "{out}");
    assert!(out.contains("stage 0     load to σ22 = 22.5 MPa"), "{out}");
}

#[test]
fn the_shipped_mixed_scenes_run_and_say_what_their_stages_do() {
    let dir = scratch("mixed");
    let out = dir.join("iso");
    let scene = root().join("fixtures/scenes/isotropic-compression.toml");
    let o = gma(&["run", scene.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o.stderr));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let d = summary["stages"][1]["description"].as_str().unwrap();
    assert_eq!(d, "stage 1: mixed: σ11 → 0 MPa, σ22 → 0 MPa, G12 → 0");
    for f in ["sigma22_vs_G", "S11_vs_S22", "polar_D_eta", "polar_lambda_c"] {
        assert!(out.join(format!("figures/{f}.png")).exists(), "{f}");
    }
}

#[test]
fn a_closed_pipe_ends_the_presets_listing_without_a_panic() {
    // `gma presets | head -0`: the reader is gone before the listing is written.
    let mut child = Command::new(env!("CARGO_BIN_EXE_gma"))
        .arg("presets")
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("the binary runs");
    drop(child.stdout.take());
    let out = child.wait_with_output().expect("it ends");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(out.status.success(), "{:?}: {stderr}", out.status);
}
