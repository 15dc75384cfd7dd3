//! The KFS tests: OE4's glitch is flagged and does not drag a robust fit; the fitted scene
//! file reproduces the fit; a single factor on the parameters Table 1 ties to k_c is exactly
//! `Params::scaled_to_k_c`.

use gma_fit::{FitConfig, FitOutcome, Measurements, Problem, fit, scene_toml};
use gma_law::Param;
use gma_scene::Scene;
use gma_solver::{MixedStage, Stop};

use crate::{kfs, root};

fn config(loss: &str) -> FitConfig {
    FitConfig::from_toml(&format!(
        "[material]\npreset = \"toyoura\"\n[grid]\nn_theta = 72\n\
         [fit]\nstarts = 2\nmax_step = 1e-3\nloss = \"{loss}\"\n"
    ))
    .unwrap()
}

/// The model's void ratio at the end of the first unloading (zero stress).
fn end_of_unloading(out: &FitOutcome) -> f64 {
    let b = &out.report.branches[1];
    out.report.points[b.last].model_void_ratio
}

#[test]
fn the_oe4_glitch_is_an_outlier_and_soft_l1_is_not_dragged_by_it() {
    let with = kfs("OE4");
    let text = std::fs::read_to_string(root().join("fixtures/kfs/OE4.csv")).unwrap();
    assert_eq!(text.lines().nth(56), Some("0.000,-2.052,1.01151"), "line 57 is the glitch");
    let clean_text: String =
        text.lines().enumerate().filter(|(i, _)| *i != 56).map(|(_, l)| format!("{l}\n")).collect();
    let without = Measurements::from_csv(&clean_text, "OE4-clean", None).unwrap();

    let linear = fit(with.clone(), &config("linear")).unwrap();
    let r = &linear.report;
    assert_eq!(r.outliers.len(), 1, "{:?}", r.outliers);
    let o = &r.outliers[0];
    assert_eq!((o.index, o.line, o.sigma_kpa, o.void_ratio), (55, 57, 0.0, 1.01151));
    // The model sits near the unloading branch, about 0.08 below the glitch: many standard
    // deviations of the other residuals (a few 1e-3).
    assert!(o.residual < -0.06 && o.standard_deviations < -5.0, "{o:?}");
    assert_eq!(o.residual, o.model_void_ratio - o.void_ratio);
    assert!(
        r.notes.iter().any(|n| n.contains("line 57") && n.contains("soft_l1")),
        "{:?}",
        r.notes
    );

    // How far the glitch moves the fitted curve where it is (the end of the unloading).
    let linear_clean = fit(without.clone(), &config("linear")).unwrap();
    let soft = fit(with, &config("soft_l1")).unwrap();
    let soft_clean = fit(without, &config("soft_l1")).unwrap();
    let drag_linear = end_of_unloading(&linear) - end_of_unloading(&linear_clean);
    let drag_soft = end_of_unloading(&soft) - end_of_unloading(&soft_clean);
    assert!(drag_linear.abs() > 2e-3, "linear least squares follows the glitch: {drag_linear}");
    assert!(drag_soft.abs() < 1e-3, "soft_l1 does not: {drag_soft} (linear {drag_linear})");
    assert!(soft.report.outliers.iter().any(|o| o.line == 57), "still flagged under soft_l1");
}

#[test]
fn the_fitted_scene_file_reproduces_the_fitted_curve() {
    let mut cfg = config("linear");
    cfg.starts = 1;
    let data = kfs("OE12");
    let out = fit(data.clone(), &cfg).unwrap();
    let text = scene_toml(&out.scene, &["a test".to_owned()], &|p| {
        (p == Param::KC).then(|| "fitted".to_owned())
    });
    let scene = Scene::from_toml(&text).unwrap();
    assert_eq!(scene.params, out.params, "every number reads back to the same bits");
    assert_eq!(scene.geometry, out.scene.geometry);
    assert_eq!(scene.stages, out.scene.stages);
    let run = gma_scene::run(&scene, &mut |_| {}).unwrap();
    let problem = Problem::new(data, &cfg).unwrap();
    let model = problem.model_void_ratios(&run).unwrap();
    for p in &out.report.points {
        assert_eq!(model[p.index], p.model_void_ratio, "line {}", p.line);
    }
    assert_eq!(run.points.len(), out.history.points.len());
}

#[test]
fn a_single_k_c_factor_moves_exactly_the_parameters_table_1_ties_to_it() {
    let mut cfg = config("linear").with_k_c_scaling();
    cfg.free = vec![Param::KC];
    cfg.starts = 1;
    let start = cfg.base.params;
    let out = fit(kfs("OE9"), &cfg).unwrap();
    let k_c = out.params.k_c;
    assert!((k_c / start.k_c - 1.0).abs() > 0.01, "the fit moved k_c: {k_c}");
    let expected = start.scaled_to_k_c(k_c);
    for p in Param::ALL {
        let (got, want) = (p.get(&out.params), p.get(&expected));
        assert!((got - want).abs() <= 1e-14 * want.abs(), "{p}: {got} vs {want}");
    }
    let tied: Vec<&str> = out
        .report
        .parameters
        .iter()
        .filter(|p| p.tied_to.as_deref() == Some("k_c"))
        .map(|p| p.name.as_str())
        .collect();
    assert_eq!(tied, ["k_t", "k_tau", "sigma_t", "sigma_c", "sigma_tt", "sigma_cc", "sigma_tc"]);
}

#[test]
fn the_fitted_programs_stops_are_the_measured_turning_stresses_as_written_in_mpa() {
    // Each stage of a KFS test's program stops at its branch's last stress. The expectation
    // is the CSV cell's own text read as MPa (`407.089` kPa → `407.089e-3`, the f64 nearest
    // to 0.407089), not arithmetic on the f64: a stop `kPa × 1e-3` is 0.40708900000000003
    // there, and `fitted.toml` would say so.
    let mut loading_stops = 0;
    for name in ["OE1", "OE4", "OE6", "OE9", "OE12"] {
        let data = kfs(name);
        let text =
            std::fs::read_to_string(root().join(format!("fixtures/kfs/{name}.csv"))).unwrap();
        let problem = Problem::new(data.clone(), &config("linear")).unwrap();
        let stages = &problem.scene().stages;
        assert_eq!(stages.len(), data.branches.len(), "{name}");
        for (b, stage) in data.branches.iter().zip(stages) {
            let line = data.points[b.last].line;
            let cell = text.lines().nth(line - 1).unwrap().split(',').next().unwrap();
            let MixedStage::Oedometric(stage) = stage else { panic!("{name}: {stage:?}") };
            match stage.until {
                Stop::Sigma22Mpa(mpa) => {
                    let want: f64 = format!("{cell}e-3").parse().unwrap();
                    assert_eq!(
                        mpa.to_bits(),
                        want.to_bits(),
                        "{name} line {line}: {mpa} vs {cell} kPa"
                    );
                    loading_stops += 1;
                }
                Stop::S22Zero => {
                    assert_eq!(cell.parse::<f64>().unwrap(), 0.0, "{name} line {line}")
                }
                other => panic!("{name} line {line}: {other:?}"),
            }
        }
    }
    assert!(loading_stops >= 10, "{loading_stops} stress stops checked");
}
