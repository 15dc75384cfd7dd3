//! Every scene of `fixtures/scenes/` runs to completion at its own grid and steps, with the
//! number known for it checked: the paper's scenes against `fixtures/paper/summary.json` (the
//! numbers `xtask reproduce-paper` pins) and the exact stops and the universal scaling of
//! Fig. 9b; the user scenes against their prescribed controls, the symmetry of an isotropic
//! path and, for the elastic-only scene with its nonlinearities off, the closed form of
//! `docs/model.md` §4.

use std::collections::BTreeMap;
use std::path::PathBuf;

use gma_scene::{RunOutput, Scene, run};
use gma_solver::{Control, HistoryPoint, MixedStage};

use crate::{rel, root};

fn scene_paths(paper: bool) -> Vec<PathBuf> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(root().join("fixtures/scenes"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("toml"))
        .filter(|p| p.file_name().unwrap().to_str().unwrap().starts_with("fig") == paper)
        .collect();
    paths.sort();
    paths
}

fn run_scene(scene: &Scene) -> RunOutput {
    let out = run(scene, &mut |_| {}).unwrap_or_else(|e| panic!("{}: {e:?}", scene.name));
    assert_eq!(out.stage_ends.len(), scene.stages.len(), "{}: every stage ran", scene.name);
    for p in &out.points {
        let finite = [p.g, p.stress.xx, p.stress.yy, p.stress.xy, p.void_ratio, p.work];
        assert!(finite.iter().all(|x| x.is_finite()), "{}: {p:?}", scene.name);
    }
    out
}

/// The points of stage `k` (its first point is the end of the stage before).
fn stage(out: &RunOutput, k: usize) -> &[HistoryPoint] {
    let begin = if k == 0 { 0 } else { out.stage_ends[k - 1] };
    &out.points[begin..=out.stage_ends[k]]
}

fn summary() -> serde_json::Value {
    let text = std::fs::read_to_string(root().join("fixtures/paper/summary.json")).unwrap();
    serde_json::from_str(&text).unwrap()
}

fn number(v: &serde_json::Value, path: &[&str]) -> f64 {
    path.iter().fold(v, |v, k| &v[k]).as_f64().unwrap_or_else(|| panic!("summary {path:?}"))
}

/// The paper's scenes reproduce the pinned summary (the same run path as
/// `xtask reproduce-paper`, so to round-off of the summary's own arithmetic), meet their
/// stops exactly, and scale universally with `k_c` (Fig. 9b: `S22 / (k_c L²)` at a strain is
/// the same for the three specimens, to round-off).
#[test]
fn every_paper_scene_runs_and_reproduces_the_pinned_summary() {
    let summary = summary();
    let mut fig9 = BTreeMap::new();
    let mut checked = 0;
    for path in scene_paths(true) {
        let scene = Scene::from_path(&path).unwrap();
        let out = run_scene(&scene);
        let name = scene.name.as_str();
        let first = stage(&out, 0);
        let peak = *first.last().unwrap();
        let end = *out.points.last().unwrap();
        if let Some(specimen) = name.strip_prefix("fig3-") {
            let s = &summary["specimens"][specimen];
            assert!(rel(peak.sigma22_mpa, 22.5) < 1e-12, "{name}: peak {}", peak.sigma22_mpa);
            assert!(rel(peak.g, number(s, &["strain_at_22_5_mpa"])) < 1e-12, "{name}: {}", peak.g);
            assert!(rel(end.g, number(s, &["residual_strain"])) < 1e-12, "{name}: {}", end.g);
            assert!(rel(peak.k0.unwrap(), number(s, &["k0_at_peak"])) < 1e-12, "{name}");
            assert!(rel(out.points[0].void_ratio, number(s, &["e0"])) < 1e-15, "{name}");
            assert!(end.stress.yy.abs() < 1e-12 * peak.stress.yy.abs(), "{name}: S22 = 0 exactly");
        } else if let Some(rest) = name.strip_prefix("fig7-") {
            // Load to the peak in MPa, unload to S22 = 0: both stops exact.
            let target: f64 = rest.rsplit_once("-peak").unwrap().1.parse().unwrap();
            assert!(rel(peak.sigma22_mpa, target) < 1e-12, "{name}: peak {}", peak.sigma22_mpa);
            assert!(
                end.stress.yy.abs() < 1e-12 * peak.stress.yy.abs(),
                "{name}: S22 {}",
                end.stress.yy
            );
            assert!(end.g > 0.0 && end.g < peak.g, "{name}: a residual strain below the peak's");
        } else if let Some(specimen) = name.strip_prefix("fig9-") {
            let s = &summary["specimens"][specimen];
            let kc_l2 = scene.params.k_c * scene.params.l * scene.params.l;
            let at_05 = stage(&out, 0).last().unwrap();
            let at_10 = stage(&out, 1).last().unwrap();
            assert_eq!((at_05.g, at_10.g), (0.05, 0.1), "{name}: strain stops land exactly");
            let (a, b) = (at_05.stress.yy / kc_l2, at_10.stress.yy / kc_l2);
            assert!(rel(a, number(s, &["s22_over_kc_l2_at_g_0_05"])) < 1e-12, "{name}: {a}");
            assert!(rel(b, number(s, &["s22_over_kc_l2_at_g_0_10"])) < 1e-12, "{name}: {b}");
            fig9.insert(specimen.to_owned(), (a, b));
        } else if name == "fig11-two-cycles-s22-zero" || name == "fig11-two-cycles-peak-fraction" {
            let key = if name.ends_with("s22-zero") {
                "two_cycles"
            } else {
                "two_cycles_stop_at_1_percent"
            };
            let s = &summary[key];
            let (r1, p2, r2) = (
                stage(&out, 1).last().unwrap().g,
                stage(&out, 2).last().unwrap().sigma22_mpa,
                stage(&out, 3).last().unwrap().g,
            );
            assert!(rel(r1, number(s, &["residual_strain_1"])) < 1e-12, "{name}: {r1}");
            assert!(rel(p2, number(s, &["peak2_sigma22_mpa"])) < 1e-12, "{name}: {p2}");
            assert!(rel(r2, number(s, &["residual_strain_2"])) < 1e-12, "{name}: {r2}");
        } else {
            panic!("{name}: a paper scene without a check; add one here");
        }
        checked += 1;
    }
    assert_eq!(checked, 17, "3 fig3, 9 fig7, 3 fig9 and 2 fig11 scenes");
    // Fig. 9b: the three specimens differ only by a factor on k_c-tied parameters, so the
    // normalised stress is one curve (the pinned values agree to 1e-15).
    let values: Vec<_> = fig9.values().collect();
    assert_eq!(values.len(), 3);
    for v in &values[1..] {
        assert!(rel(v.0, values[0].0) < 1e-13 && rel(v.1, values[0].1) < 1e-13, "{fig9:?}");
    }
}

/// The user scenes run to their targets: every stress-controlled component at its target at
/// the end of its stage (and at every step where it is held), strain controls landing
/// exactly; an isotropic path stays isotropic (`G11 = G22`); the elastic-only scene retraces
/// its loading, and with its nonlinearities off meets the closed form of `docs/model.md` §4.
#[test]
fn every_user_scene_runs_to_its_targets() {
    let mut checked = Vec::new();
    for path in scene_paths(false) {
        let text = std::fs::read_to_string(&path).unwrap();
        let scene = Scene::from_toml(&text).unwrap();
        if scene.dimension.number() == 3 {
            // Scenes in space: `solid.rs`'s `every_scene_in_space_runs_to_its_stops`.
            continue;
        }
        let out = run_scene(&scene);
        let name = scene.name.clone();
        let scale =
            out.points.iter().map(|p| p.stress.xx.abs().max(p.stress.yy.abs())).fold(0.0, f64::max);
        for (k, st) in scene.stages.iter().enumerate() {
            let MixedStage::Path(ps) = st else { continue };
            let pts = stage(&out, k);
            let end = pts.last().unwrap();
            let ends = [end.strain.xx, end.strain.yy, end.strain.xy];
            let stresses = [end.stress.xx, end.stress.yy, end.stress.xy];
            for (i, c) in ps.controls.iter().enumerate() {
                match *c {
                    Control::Strain(g) => assert_eq!(ends[i], g, "{name} stage {k}: G{i} lands"),
                    Control::Stress(s) => {
                        assert!(
                            (stresses[i] - s).abs() <= 1e-9 * scale,
                            "{name} stage {k}: S{i} {} vs target {s}",
                            stresses[i]
                        );
                        // A stress held from the stage's start is at its target at every step.
                        let start = [pts[0].stress.xx, pts[0].stress.yy, pts[0].stress.xy][i];
                        if (start - s).abs() <= 1e-9 * scale {
                            for q in pts {
                                let v = [q.stress.xx, q.stress.yy, q.stress.xy][i];
                                assert!(
                                    (v - s).abs() <= 1e-9 * scale,
                                    "{name} stage {k}: held S{i} {v}"
                                );
                            }
                        }
                    }
                }
            }
        }
        match name.as_str() {
            "isotropic-compression" => {
                // S11 = S22 prescribed on an isotropic material: G11 = G22 at every step
                // (measured 5e-17), and the release returns to zero stress with a residual
                // compression.
                let g_max = out.points.iter().map(|p| p.strain.xx.abs()).fold(0.0, f64::max);
                for p in &out.points {
                    assert!((p.strain.xx - p.strain.yy).abs() <= 1e-9 * g_max, "{name}: {p:?}");
                    assert!((p.stress.xx - p.stress.yy).abs() <= 1e-9 * scale, "{name}: {p:?}");
                }
                let end = out.points.last().unwrap();
                assert!(end.strain.xx < 0.0 && end.strain.xx.abs() < g_max, "{name}: {end:?}");
            }
            "constant-lateral-stress" => {
                // The isotropic first stage is isotropic at its end.
                let top = stage(&out, 0).last().unwrap();
                assert!(rel(top.strain.xx, top.strain.yy) < 1e-9, "{name}: {top:?}");
                assert!(rel(top.sigma11_mpa, 2.0) < 1e-9 && rel(top.sigma22_mpa, 2.0) < 1e-9);
                for q in stage(&out, 1) {
                    assert!(rel(q.sigma11_mpa, 2.0) < 1e-9, "{name}: σ11 {}", q.sigma11_mpa);
                }
            }
            "simple-shear" => {
                // The oedometric first stage stops at 1 MPa exactly; the shear holds it and
                // G11 = 0, and the shear stress is positive for a positive shear strain.
                let top = stage(&out, 0).last().unwrap();
                assert!(rel(top.sigma22_mpa, 1.0) < 1e-12, "{name}: {}", top.sigma22_mpa);
                for q in &stage(&out, 1)[1..] {
                    assert!(rel(q.sigma22_mpa, 1.0) < 1e-9, "{name}: σ22 {}", q.sigma22_mpa);
                    assert!(q.strain.xx == 0.0 && q.stress.xy > 0.0, "{name}: {q:?}");
                }
            }
            "elastic-only" => {
                // No dissipation: back at zero stress is back at zero strain with no work.
                let end = out.points.last().unwrap();
                let peak = stage(&out, 0).last().unwrap().work;
                assert!(end.g.abs() < 1e-9, "{name}: residual strain {}", end.g);
                assert!(end.work.abs() < 1e-6 * peak, "{name}: work {} of {peak}", end.work);
                // With the Duffing term and the switch off too, the springs are linear and
                // S22 = −L² g (3π/4 k_c + π k_τ) (docs/model.md §4) at the end of the loading.
                let linear = text
                    .replace("duffing = true", "duffing = false")
                    .replace("tension_compression = true", "tension_compression = false");
                let linear = Scene::from_toml(&linear).unwrap();
                let lin = run_scene(&linear);
                let top = stage(&lin, 0).last().unwrap();
                let p = linear.params;
                let pi = std::f64::consts::PI;
                let s22 = -p.l * p.l * top.g * (0.75 * pi * p.k_c + pi * p.k_tau);
                let s11 = -p.l * p.l * top.g * 0.25 * pi * (p.k_c - 4.0 * p.k_tau);
                assert!(rel(top.stress.yy, s22) < 1e-12, "{name}: S22 {} vs {s22}", top.stress.yy);
                assert!(rel(top.stress.xx, s11) < 1e-12, "{name}: S11 {} vs {s11}", top.stress.xx);
            }
            other => panic!("{other}: a user scene without a check; add one here"),
        }
        checked.push(name);
    }
    assert_eq!(checked.len(), 4, "{checked:?}");
}
