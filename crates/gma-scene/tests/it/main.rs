//! Tests of scenes: bit-identity with the core, the bad fixtures, symmetry reductions, polar
//! snapshots and the failure path with its saved state; `fixtures.rs` runs every fixture scene.

use std::path::{Path, PathBuf};

mod fixtures;
mod solid;

use gma_homogenizer::States;
use gma_homogenizer::{Homogenizer, OrientationGrid, Reduction};
use gma_law::{Full, GmaLaw, Specimen};
use gma_scene::{RunError, RunOutput, SavedState, Scene, replay, run};
use gma_solver::{Geometry, MaterialPoint, Program, Stage, Stop};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fixture(name: &str) -> String {
    std::fs::read_to_string(root().join("fixtures").join(name)).unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

fn run_text(text: &str) -> Result<RunOutput, RunError> {
    let scene = Scene::from_toml(text).map_err(RunError::Input)?;
    run(&scene, &mut |_| {})
}

/// Reads and runs a scene of either dimension, for the bad fixtures: only the error matters.
fn run_any(text: &str) -> Result<(), RunError> {
    let scene = Scene::from_toml(text).map_err(RunError::Input)?;
    if scene.dimension.number() == 3 {
        gma_scene::run_space(&scene, &mut |_| {}).map(|_| ())
    } else {
        run(&scene, &mut |_| {}).map(|_| ())
    }
}

#[test]
fn every_effect_on_gives_the_core_bit_for_bit() {
    let out = run_text(&fixture("scenes/fig9-toyoura.toml")).unwrap();
    let params = Specimen::Toyoura.params();
    let law = GmaLaw::<Full>::new(params).unwrap();
    let grid = OrientationGrid::new(360, Reduction::Quadrant).unwrap();
    let material = Homogenizer::new(&law, &grid);
    let mut point = MaterialPoint::new(&material, Geometry::paper(&params)).unwrap();
    let program = Program::new([
        Stage::load(Stop::Strain(0.05), 1e-4),
        Stage::load(Stop::Strain(0.1), 1e-4),
        Stage::unload(Stop::S22Zero, 1e-4),
    ]);
    let core = point.run(&program).unwrap();
    assert_eq!(out.reduction, Reduction::Quadrant, "G12 = 0 throughout: the quadrant is used");
    assert_eq!(out.points, core.points);
    assert_eq!(out.stage_ends, core.stage_ends);
    assert!(out.snapshots.is_empty(), "no polar output asked, no per-direction fields kept");
}

#[test]
fn bad_scenes_are_refused_with_the_expected_message() {
    let dir = root().join("fixtures/bad");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) != Some("toml") {
            continue;
        }
        let expected = std::fs::read_to_string(path.with_extension("expected")).unwrap();
        let expected = expected.trim_end_matches('\n');
        let text = std::fs::read_to_string(&path).unwrap();
        match run_any(&text) {
            Err(RunError::Input(e)) => {
                let message = e.to_string();
                assert!(
                    message.contains(expected),
                    "{}: message\n  {message}\ndoes not contain\n  {expected}",
                    path.display()
                );
            }
            other => panic!("{}: expected bad input, got {other:?}", path.display()),
        }
        count += 1;
    }
    assert!(count >= 15, "only {count} bad fixtures found");
}

#[test]
fn the_quadrant_reduction_equals_the_full_circle() {
    let base = "name = \"sym\"\n[material]\npreset = \"masado\"\n[grid]\nn_theta = 72\n";
    let stages = "[[stage]]\nkind = \"load\"\nuntil = { sigma22_mpa = 8.0 }\nmax_step = 1e-3\n\
                  [[stage]]\nkind = \"unload\"\nuntil = { start_fraction = 0.1 }\nmax_step = 1e-3\n";
    let auto = run_text(&format!("{base}symmetry = \"auto\"\n{stages}")).unwrap();
    let none = run_text(&format!("{base}symmetry = \"none\"\n{stages}")).unwrap();
    assert_eq!((auto.reduction, none.reduction), (Reduction::Quadrant, Reduction::Full));
    let (a, b) = (auto.points.last().unwrap(), none.points.last().unwrap());
    assert!(rel(a.stress.yy, b.stress.yy) < 1e-12 && rel(a.stress.xx, b.stress.xx) < 1e-12);
    assert!(rel(a.g, b.g) < 1e-11, "G {} vs {}", a.g, b.g);
    // A shear stage needs the antipodal grid, which auto picks.
    let shear = Scene::from_toml(&fixture("scenes/simple-shear.toml")).unwrap();
    assert_eq!(shear.grid().unwrap().reduction(), Reduction::Antipodal);
}

#[test]
fn polar_snapshots_land_on_the_requested_levels_over_the_full_circle() {
    let text = fixture("scenes/fig11-two-cycles-peak-fraction.toml").replace("n_theta = 360", "");
    let text = text.replace("[material]", "[grid]\nn_theta = 40\n[material]");
    let scene = Scene::from_toml(&text).unwrap();
    let levels = scene.output.polar.as_ref().unwrap().strains.clone();
    assert_eq!(levels.len(), 37, "10 levels per column, shared column ends counted once");
    let out = run(&scene, &mut |_| {}).unwrap();
    for (k, &end) in out.stage_ends.iter().enumerate() {
        let begin = if k == 0 { 0 } else { out.stage_ends[k - 1] };
        let (lo, hi) = out.points[begin..=end]
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.g), h.max(p.g)));
        let expected = levels.iter().filter(|&&g| g >= lo && g <= hi).count();
        let taken: Vec<_> = out.snapshots.iter().filter(|s| s.stage == k).collect();
        assert_eq!(taken.len(), expected, "stage {k}: levels within [{lo}, {hi}]");
        for s in taken {
            assert!(levels.contains(&s.g), "stage {k}: snapshot at G = {} not requested", s.g);
            assert_eq!(s.rows.len(), 40, "one row per direction of the full circle");
            // θ ↔ π − θ symmetry of the quadrant-reduced grid shows in the expanded rows.
            assert_eq!(s.rows[3].d_eta, s.rows[20 - 3].d_eta);
            assert!(s.rows.iter().all(|r| r.d_eta >= 0.0 && r.d_eta < 1.0));
        }
    }
}

#[test]
fn the_elastic_law_retraces_its_loading() {
    let out = run_text(
        &fixture("scenes/elastic-only.toml")
            .replace("[effects]", "[grid]\nn_theta = 72\n[effects]"),
    )
    .unwrap();
    let end = out.points.last().unwrap();
    // No dissipation: back at zero stress means back at zero strain, and no work is lost.
    assert!(end.g.abs() < 1e-9, "residual strain {}", end.g);
    let peak = out.points[out.stage_ends[0]].work;
    assert!(end.work.abs() < 1e-6 * peak, "work {} of {peak}", end.work);
}

#[test]
fn a_failed_run_saves_a_state_that_replays_the_failure_and_resumes_the_run() {
    let text = fixture("bad/solver-failure/iteration-cap.toml");
    let state = match run_text(&text) {
        Err(RunError::Failed { message, state }) => {
            assert!(message.contains("did not converge"), "{message}");
            *state
        }
        other => panic!("expected a solver failure, got {other:?}"),
    };
    assert_eq!((state.stage, state.n_theta, state.states.len()), (0, 36, 10));
    // The state survives its file format bit for bit.
    let json = serde_json::to_string(&state).unwrap();
    let back: SavedState = serde_json::from_str(&json).unwrap();
    assert_eq!(back, state);

    // Replaying the same scene fails the same way, at the same strain.
    let scene = Scene::from_toml(&text).unwrap();
    match replay(&scene, &back, &mut |_| {}) {
        Err(RunError::Failed { state: again, .. }) => {
            assert_eq!(again.point, state.point);
            assert_eq!(again.states, state.states);
        }
        other => panic!("expected the failure again, got {other:?}"),
    }

    // With the iteration cap lifted, the replay completes and meets the uninterrupted run:
    // monotonic loading does not depend on the step size (docs/model.md §3), so the end of the
    // loading agrees to the solver tolerance despite the halved steps before the failure.
    let fixed =
        Scene::from_toml(&text.replace("max_iterations = 1", "max_iterations = 100")).unwrap();
    let resumed = replay(&fixed, &back, &mut |_| {}).unwrap();
    let straight = run(&fixed, &mut |_| {}).unwrap();
    assert_eq!(resumed.first_stage, 0);
    let (a, b) = (resumed.points[resumed.stage_ends[0]], straight.points[straight.stage_ends[0]]);
    assert_eq!(a.g, 0.1);
    assert!(rel(a.stress.yy, b.stress.yy) < 1e-9, "{} vs {}", a.stress.yy, b.stress.yy);
    assert!(rel(a.stress.xx, b.stress.xx) < 1e-9);
    let (a, b) = (resumed.points.last().unwrap(), straight.points.last().unwrap());
    assert!(a.stress.yy.abs() < 1e-9 * 1e6 && b.stress.yy.abs() < 1e-9 * 1e6);
}

#[test]
fn a_run_with_sliding_saves_and_resumes_its_slip_and_a_plain_scene_refuses_it() {
    let plain = fixture("bad/solver-failure/iteration-cap.toml");
    let text = plain.replace("[solver]", "[effects]\ntangential_plasticity = true\n\n[solver]");
    let state = match run_text(&text) {
        Err(RunError::Failed { state, .. }) => *state,
        other => panic!("expected a solver failure, got {other:?}"),
    };
    let States::Sliding(slips) = &state.states else {
        panic!("sliding states: {:?}", state.states)
    };
    assert_eq!(slips.len(), 10);
    // The file format keeps the slip bit for bit; a state without sliding stays the plain list
    // of per-direction states it always was.
    let json = serde_json::to_string(&state).unwrap();
    assert!(json.contains("\"slip_length\""), "{json}");
    assert_eq!(serde_json::from_str::<SavedState>(&json).unwrap(), state);
    let Err(RunError::Failed { state: plain_state, .. }) = run_text(&plain) else {
        panic!("the plain scene fails too")
    };
    let plain_json = serde_json::to_string(&plain_state).unwrap();
    assert!(plain_json.contains("\"states\":[{\"tan_d_eta\""), "{plain_json}");
    // Resumed with the cap lifted, the run with sliding completes. Unlike the law without
    // sliding, its monotonic loading depends on the steps (a contact that slides and sticks
    // again keeps the slip of when it stopped: docs/model.md §11.9), converging as they
    // shrink; the resumed run (halved steps before the failure) meets the uninterrupted one
    // within that discretisation error.
    let fixed =
        |t: &str| Scene::from_toml(&t.replace("max_iterations = 1", "max_iterations = 100"));
    let sliding = fixed(&text).unwrap();
    let resumed = replay(&sliding, &state, &mut |_| {}).unwrap();
    let straight = run(&sliding, &mut |_| {}).unwrap();
    let end = |o: &RunOutput| o.points[o.stage_ends[0]].stress.yy;
    let finer = |step: &str| {
        let scene = fixed(&text.replace("max_step = 1e-2", step)).unwrap();
        end(&run(&scene, &mut |_| {}).unwrap())
    };
    let (f3, f4) = (finer("max_step = 1e-3"), finer("max_step = 1e-4"));
    let coarse = rel(end(&straight), f3);
    assert!(
        rel(f3, f4) < 0.2 * coarse && coarse < 1e-5,
        "converging: {coarse:e}, {:e}",
        rel(f3, f4)
    );
    let (a, b) = (end(&resumed), end(&straight));
    assert!(rel(a, b) <= coarse, "resumed {a} vs straight {b} (discretisation {coarse:e})");
    let without = end(&run(&fixed(&plain).unwrap(), &mut |_| {}).unwrap());
    assert!(rel(b, without) > 1e-6, "sliding changes the oedometric response");
    // States with slip do not resume a scene without sliding: the key and what was expected.
    let Err(RunError::Input(e)) = replay(&fixed(&plain).unwrap(), &state, &mut |_| {}) else {
        panic!("refused")
    };
    let e = e.to_string();
    assert!(e.contains("state.states") && e.contains("without tangential plasticity"), "{e}");
}

#[test]
fn every_fixture_scene_is_valid() {
    for entry in std::fs::read_dir(root().join("fixtures/scenes")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().and_then(|e| e.to_str()) == Some("toml") {
            let scene =
                Scene::from_path(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
            // The paper's protocols use steps of at most 1e-4.
            if scene.name.starts_with("fig") {
                for s in &scene.stages {
                    if let gma_solver::MixedStage::Oedometric(st) = s {
                        assert!(st.max_step <= 1e-4, "{}: max_step {}", scene.name, st.max_step);
                    }
                }
            }
        }
    }
}

/// Every number of every fixture scene replaced, one at a time, by values a typo produces:
/// reading never panics, an accepted scene builds its material, and an accepted scene that is
/// cheap to run either runs to finite numbers or fails with an error — never a panic, never a
/// NaN in the history. (A mutant of this kind, `max_step = 1e-300`, once made `gma run` loop
/// for ever; the bound on `max_step` now refuses it.)
#[test]
fn mutated_fixture_scenes_are_refused_or_run_to_finite_numbers() {
    const VALUES: [&str; 8] = ["0", "-1", "1e-300", "1e300", "0.5", "7", "-0.49", "1e9"];
    let number = |s: &str| {
        let s = s.trim();
        !s.is_empty() && s.parse::<f64>().is_ok()
    };
    let (mut mutants, mut accepted, mut ran) = (0, 0, 0);
    let mut paths: Vec<_> = std::fs::read_dir(root().join("fixtures/scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    paths.sort();
    for path in paths {
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        for (i, line) in lines.iter().enumerate() {
            let Some((key, value)) = line.split_once('=') else { continue };
            if line.trim_start().starts_with('#') || !number(value) {
                continue;
            }
            for v in VALUES {
                mutants += 1;
                let mut mutated = lines.clone();
                let replaced = format!("{key}= {v}");
                mutated[i] = &replaced;
                let text = mutated.join("\n");
                let Ok(mut scene) = Scene::from_toml(&text) else { continue };
                accepted += 1;
                let Ok(material) = scene.material() else { continue };
                // Runs are kept cheap: coarse steps, unless the step itself is the mutant.
                if material.grid().len() > 200 || key.trim() == "max_step" {
                    continue;
                }
                for stage in &mut scene.stages {
                    match stage {
                        gma_solver::MixedStage::Oedometric(s) => s.max_step = s.max_step.max(1e-2),
                        gma_solver::MixedStage::Path(s) => s.max_step = s.max_step.max(1e-2),
                    }
                }
                ran += 1;
                if std::env::var_os("GMA_MUTANT_TRACE").is_some() {
                    eprintln!("{}: line {i}: {replaced}", path.display());
                }
                if let Ok(out) = run(&scene, &mut |_| {}) {
                    for p in &out.points {
                        let finite = [p.g, p.sigma11_mpa, p.sigma22_mpa, p.void_ratio, p.work]
                            .iter()
                            .all(|x| x.is_finite());
                        assert!(finite, "{}: line {i} = {v}: {p:?}", path.display());
                    }
                }
            }
        }
    }
    eprintln!("{mutants} mutants, {accepted} accepted, {ran} run");
    assert!(mutants > 300 && ran > 20, "the test mutates and runs: {mutants} / {ran}");
}
