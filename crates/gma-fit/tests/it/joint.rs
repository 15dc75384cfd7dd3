//! The joint fit: triaxial data read and refused as documented, the weighting of several tests
//! (the joint residual is each test's own residual over its scale and √n), and data made by the
//! model in space — a triaxial and an oedometer test — fitted back to the parameters that made
//! them.

use gma_fit::{
    Columns, FitConfig, FitError, JointProblem, Measurements, Problem, TestData, TriaxialData,
};
use gma_law::{Param, Params};
use gma_scene::Scene;
use gma_solver::{Quantity, SolidHistoryPoint, SolidPoint, SolidStage};

use crate::{coarse, kfs, root};

const MAX_STEP: f64 = 2e-3;

/// A fit in space on a small Lebedev rule (the algorithm is the point, not the physics).
fn space_config(fit: &str) -> FitConfig {
    FitConfig::from_toml(&format!(
        "dimension = 3\n[material]\npreset = \"toyoura\"\nk_c = 5.74e7\nk_tau = 6.05e5\n\
         [grid]\nkind = \"lebedev\"\npoints = 50\nreduction = \"octant\"\n\
         [fit]\nmax_step = {MAX_STEP:e}\n{fit}\n"
    ))
    .unwrap()
}

fn material_scene(config: &FitConfig, params: &Params) -> Scene {
    let mut s = config.base.clone();
    s.params = *params;
    s
}

/// A drained triaxial test made by the model: isotropic compression to 150 kPa, then shearing
/// to ε₁ = 8 % counted from there (`docs/calibration.md`: the fit's own protocol), the rows
/// at every other converged step, strains from the start of shearing.
fn synthetic_triaxial(config: &FitConfig, truth: &Params) -> TriaxialData {
    let scene = material_scene(config, truth);
    let material = scene.solid_material().unwrap();
    let mut point = SolidPoint::new(material.as_ref(), 0.8).unwrap();
    point.run(&[SolidStage::isotropic(150.0, MAX_STEP)]).unwrap();
    let start: SolidHistoryPoint = *point.point();
    let l0 = 1.0 - start.eps1;
    let j0 = 1.0 - start.epsv;
    let l_end = l0 * (1.0 - 0.08);
    let shear =
        point.run(&[SolidStage::drained_triaxial(0.5 * (l_end * l_end - 1.0), MAX_STEP)]).unwrap();
    let mut text = String::from("eps1_percent,epsv_percent,q_kpa,p_kpa,void_ratio\n");
    text.push_str(&format!("0,0,0,150,{}\n", start.void_ratio));
    let n = shear.points.len();
    for (k, p) in shear.points.iter().enumerate().skip(1) {
        if k % 2 == 1 || k == n - 1 {
            let e1 = 100.0 * (1.0 - (1.0 - p.eps1) / l0);
            let ev = 100.0 * (1.0 - (1.0 - p.epsv) / j0);
            text.push_str(&format!(
                "{e1:e},{ev:e},{:e},{:e},{:e}\n",
                p.q_kpa, p.p_kpa, p.void_ratio
            ));
        }
    }
    TriaxialData::from_csv(&text, "synthetic-triaxial").unwrap()
}

/// An oedometer test made by the model in space: loading to σ₁₁ = 400 kPa, unloading to
/// S₁₁ = 0, the stages driven as the fit drives them (towards ε₁ = ½, stopped at the stress).
fn synthetic_oedometer(config: &FitConfig, truth: &Params) -> Measurements {
    let scene = material_scene(config, truth);
    let material = scene.solid_material().unwrap();
    let mut point = SolidPoint::new(material.as_ref(), 0.8).unwrap();
    let drive = 0.5 * (0.25 - 1.0);
    let h = point
        .run(&[
            SolidStage::oedometric(drive, MAX_STEP).until(Quantity::SigmaKpa(0), 400.0),
            SolidStage::oedometric(0.0, MAX_STEP).until(Quantity::Stress(0), 0.0),
        ])
        .unwrap();
    let rows: Vec<&SolidHistoryPoint> = h
        .points
        .iter()
        .enumerate()
        .filter(|(k, _)| k % 3 == 0 || h.stage_ends.contains(k))
        .map(|(_, p)| p)
        .collect();
    // The unloading's last row is at S11 = 0: its stress is written as the 0 it is.
    let sigma: Vec<f64> = rows
        .iter()
        .enumerate()
        .map(|(i, p)| if i == rows.len() - 1 { 0.0 } else { p.sigma_kpa.xx.max(0.0) })
        .collect();
    Measurements::from_columns(
        "synthetic-oedometer",
        Columns {
            sigma_kpa: sigma,
            void_ratio: Some(rows.iter().map(|p| p.void_ratio).collect()),
            ..Columns::default()
        },
        None,
    )
    .unwrap()
}

fn perturbed(config: &FitConfig, truth: &Params, factor: f64) -> FitConfig {
    let mut c = config.clone();
    for (k, p) in config.free.iter().enumerate() {
        let f = if k % 2 == 0 { factor } else { 1.0 / factor };
        p.set(&mut c.base.params, f * p.get(truth));
    }
    c
}

#[test]
fn triaxial_and_oedometer_data_made_in_space_are_fitted_back_to_their_parameters() {
    let config = space_config("free = [\"k_c\", \"k_tau\"]\nstarts = 1");
    let mut truth = config.base.params;
    Param::KC.set(&mut truth, 8e7);
    Param::KTau.set(&mut truth, 4e6);
    let tests = vec![
        TestData::Triaxial(synthetic_triaxial(&config, &truth)),
        TestData::Oedometer(synthetic_oedometer(&config, &truth)),
    ];
    let start = perturbed(&config, &truth, 1.3);
    let problem = JointProblem::new(tests, &start).unwrap();
    let out = problem.fit().unwrap();
    let r = &out.report;
    assert!(r.converged, "{:?}", r.starts[0].status);
    for p in &config.free {
        let (got, want) = (p.get(&out.params), p.get(&truth));
        assert!(((got - want) / want).abs() < 1e-6, "{p}: {got} vs {want}");
    }
    // The model reproduces its own curves: residuals at the level of the stops' tolerance.
    let tri = &r.tests[0];
    assert!(tri.rms_q_kpa.unwrap() < 1e-5 * tri.peak_q_kpa.unwrap(), "{:?}", tri.rms_q_kpa);
    assert!(tri.rms_epsv_percent.unwrap() < 1e-6, "{:?}", tri.rms_epsv_percent);
    assert!(r.tests[1].rms_void_ratio.unwrap() < 1e-8, "{:?}", r.tests[1].rms_void_ratio);
    assert_eq!(r.rms_q_kpa, tri.rms_q_kpa, "one triaxial test: the overall RMS is its own");
    assert_eq!(r.tests[0].cell_pressure_kpa, Some(150.0));
    // The fitted scene of the triaxial test starts where the isotropic compression ends at
    // the measured void ratio, e = (1 + e0) J - 1 at the start of shearing.
    let (scene, history) = &out.runs[0];
    let gma_fit::TestHistory::Space(run) = history else { panic!("a triaxial test runs in space") };
    let at_shear = &run.points[run.stage_ends[0]];
    let e = (1.0 + scene.geometry.initial_void_ratio) * (1.0 - at_shear.epsv) - 1.0;
    assert!((e - tri.initial_void_ratio).abs() < 1e-12, "{e} vs {}", tri.initial_void_ratio);
    assert!((at_shear.void_ratio - tri.initial_void_ratio).abs() < 1e-12);
}

/// With sliding at the contacts, a triaxial test made by the model gives back the contact
/// friction and dilatancy it was made with (and the stiffness), from a start 20 % off.
#[test]
fn contact_friction_and_dilatancy_are_fitted_back_from_a_triaxial_test() {
    let config = FitConfig::from_toml(&format!(
        "dimension = 3\n[material]\npreset = \"toyoura\"\nk_c = 5.74e7\nk_tau = 6.05e5\n\
         k_t = 5.74e3\n[effects]\ntangential_plasticity = true\n\
         [grid]\nkind = \"lebedev\"\npoints = 50\nreduction = \"octant\"\n\
         [fit]\nmax_step = {MAX_STEP:e}\nfree = [\"k_c\", \"mu\", \"psi\"]\nstarts = 1\n\
         [fit.bounds]\nmu = [0.45, 1.5]\npsi = [0.0, 0.45]\n"
    ))
    .unwrap();
    let mut truth = config.base.params;
    Param::KC.set(&mut truth, 8e7);
    Param::Mu.set(&mut truth, 0.6);
    Param::Psi.set(&mut truth, 0.2);
    let data = synthetic_triaxial(&config, &truth);
    // Without sliding the same parameters make another curve: the data see the friction.
    let mut plain = config.clone();
    plain.base.effects.tangential_plasticity = false;
    let other = synthetic_triaxial(&plain, &truth);
    let q = |d: &TriaxialData| d.rows.last().map(|r| r.q_kpa).unwrap();
    assert!((q(&data) - q(&other)).abs() > 1e-3 * q(&data), "{} vs {}", q(&data), q(&other));
    let start = perturbed(&config, &truth, 1.2);
    let out = JointProblem::new(vec![TestData::Triaxial(data)], &start).unwrap().fit().unwrap();
    for p in &config.free {
        let (got, want) = (p.get(&out.params), p.get(&truth));
        assert!(((got - want) / want).abs() < 1e-5, "{p}: {got} vs {want}");
    }
    let tri = &out.report.tests[0];
    assert!(tri.rms_q_kpa.unwrap() < 1e-4 * tri.peak_q_kpa.unwrap(), "{:?}", tri.rms_q_kpa);
    // And without sliding these parameters are refused: the simulations would not see them.
    let mut off = start.clone();
    off.base.effects.tangential_plasticity = false;
    let e = off.validate().unwrap_err().to_string();
    assert!(e.contains("fit.free[1]") && e.contains("tangential_plasticity = true"), "{e}");
}

#[test]
fn the_joint_residual_is_each_tests_own_over_its_range_and_the_root_of_its_count() {
    let config = coarse("", "starts = 1");
    let (a, b) = (kfs("OE6"), kfs("OE9"));
    let joint = JointProblem::new(
        vec![TestData::Oedometer(a.clone()), TestData::Oedometer(b.clone())],
        &config,
    )
    .unwrap();
    let values: Vec<f64> = joint.coordinates().iter().map(|c| 1.1 * c.start).collect();
    let got = joint.residuals(&values).unwrap();
    let mut want = Vec::new();
    for data in [a, b] {
        let (lo, hi) = data.points.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.void_ratio), h.max(p.void_ratio))
        });
        let problem = Problem::new(data, &config).unwrap();
        let r = problem.residuals(&values).unwrap();
        let w = 1.0 / ((hi - lo) * (r.len() as f64).sqrt());
        want.extend(r.iter().map(|x| x * w));
    }
    assert_eq!(got.len(), want.len());
    for (i, (g, w)) in got.iter().zip(&want).enumerate() {
        assert!((g - w).abs() <= 1e-14 * w.abs().max(1e-3), "residual {i}: {g} vs {w}");
    }
    assert_eq!(joint.n_residuals(), got.len());
}

#[test]
fn a_triaxial_test_needs_a_configuration_in_space() {
    let tmd = TriaxialData::from_path(root().join("fixtures/kfs-triaxial/TMD8.csv")).unwrap();
    assert!((tmd.cell_pressure_kpa - (200.11 - 2.83 / 3.0)).abs() < 1e-12);
    assert_eq!(tmd.initial_void_ratio, 0.858911);
    let e = JointProblem::new(vec![TestData::Triaxial(tmd)], &coarse("", "")).unwrap_err();
    let FitError::Config(c) = &e else { panic!("{e:?}") };
    let text = c.to_string();
    assert!(
        text.contains("dimension") && text.contains("TMD8") && text.contains("in space"),
        "{text}"
    );
    assert!(e.is_input());
}

#[test]
fn triaxial_files_are_told_from_oedometer_files_by_their_header() {
    let t = TestData::from_path(root().join("fixtures/kfs-triaxial/TMD2.csv"), None).unwrap();
    assert!(matches!(t, TestData::Triaxial(_)), "{:?}", t.name());
    let o = TestData::from_path(root().join("fixtures/kfs/OE6.csv"), None).unwrap();
    assert!(matches!(o, TestData::Oedometer(_)));
}

#[test]
fn bad_triaxial_data_name_the_line_the_column_and_what_was_expected() {
    let head = "eps1_percent,epsv_percent,q_kpa,p_kpa,void_ratio\n";
    let cases: [(&str, &[&str]); 6] = [
        (
            "0.1,0,0,100,0.8\n0.2,0,5,101,0.8\n0.3,0,6,102,0.8\n",
            &["line 2", "eps1_percent", "0 in the first row"],
        ),
        (
            "0,0,0,100,0.8\n0.2,0,5,101,0.8\n0.1,0,6,102,0.8\n",
            &["line 4", "eps1_percent", "monotonic"],
        ),
        (
            "0,0,0,100,0.8\n0.2,0,5,101,0.8\n0.3,0,6,150,0.8\n",
            &["line 4", "p_kpa", "cell pressure"],
        ),
        ("0,0,0,100,0.8\n0.2,0,x,101,0.8\n0.3,0,6,102,0.8\n", &["line 3", "q_kpa", "\"x\""]),
        ("0,0,0,-5,0.8\n", &["line 2", "p_kpa", "> 0"]),
        ("0,0,0,100,0.8\n0.2,0,5,101,0.8\n", &["1 rows with ε₁ > 0", "at least 2"]),
    ];
    for (body, words) in cases {
        let e = TriaxialData::from_csv(&format!("{head}{body}"), "t").unwrap_err().to_string();
        for w in words {
            assert!(e.contains(w), "{e:?} lacks {w:?}");
        }
    }
    let e = TriaxialData::from_csv("eps1_percent,epsv_percent,q_kpa,p_kpa\n0,0,0,100\n", "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("void_ratio"), "{e}");
    let e = TriaxialData::from_csv("eps1_percent,epsv_percent,q_kpa,p_kPa,void_ratio\n", "t")
        .unwrap_err()
        .to_string();
    assert!(e.contains("p_kPa") && e.contains("did you mean `p_kpa`"), "{e}");
}
