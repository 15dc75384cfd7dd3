//! Tests of the material point: exact stops, step-size independence of monotonic loading,
//! the universal scaling of the three specimens, derived quantities and the failure path.

use gma_homogenizer::{Homogenizer, OrientationGrid, Reduction, StepError};
use gma_law::{Full, GmaLaw, LawError, PairState, Specimen};
use gma_solver::{
    Geometry, History, MaterialPoint, Program, SolverError, Stage, StageQuantity, Stop,
    initial_void_ratio,
};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

fn run(specimen: Specimen, n_theta: usize, program: &Program) -> (History, Vec<PairState>) {
    let params = specimen.params();
    let law = GmaLaw::<Full>::new(params).unwrap();
    let grid = OrientationGrid::new(n_theta, Reduction::Quadrant).unwrap();
    let material = Homogenizer::new(&law, &grid);
    let mut point = MaterialPoint::new(&material, Geometry::paper(&params)).unwrap();
    let history = point.run(program).unwrap();
    (history, point.states().pairs().copied().collect())
}

#[test]
fn stress_stops_are_met_exactly() {
    let program = Program::new([
        Stage::load(Stop::Sigma22Mpa(22.5), 2e-3),
        Stage::unload(Stop::S22Zero, 2e-3),
        Stage::load(Stop::Sigma22Mpa(10.0), 2e-3),
        Stage::unload(Stop::StartFraction(0.01), 2e-3),
    ]);
    let (h, _) = run(Specimen::Toyoura, 72, &program);
    let peak = h.stage_end(0);
    assert!(rel(peak.sigma22_mpa, 22.5) < 1e-9, "σ22 at the stop: {}", peak.sigma22_mpa);
    let unloaded = h.stage_end(1);
    assert!(unloaded.stress.yy.abs() < 1e-9 * peak.stress.yy.abs(), "S22 = {}", unloaded.stress.yy);
    assert!(unloaded.k0.is_none(), "K0 at S22 = 0 must not be reported: {:?}", unloaded.k0);
    assert!(unloaded.g > 0.0 && unloaded.g < peak.g, "a residual strain remains");
    let reloaded = h.stage_end(2);
    assert!(rel(reloaded.sigma22_mpa, 10.0) < 1e-9);
    let last = h.stage_end(3);
    assert!(rel(last.stress.yy, 0.01 * reloaded.stress.yy) < 1e-9);
    // The stress rose monotonically on the first loading, and no point is beyond the stop.
    let loading = h.stage(0);
    assert!(loading.windows(2).all(|w| w[1].sigma22_mpa > w[0].sigma22_mpa));
    assert!(loading.iter().all(|p| p.sigma22_mpa <= 22.5 * (1.0 + 1e-9)));
}

#[test]
fn monotonic_loading_does_not_depend_on_the_step_size() {
    let one = run(Specimen::Toyoura, 72, &Program::new([Stage::load(Stop::Strain(0.1), 0.1)]));
    let many = run(Specimen::Toyoura, 72, &Program::new([Stage::load(Stop::Strain(0.1), 1e-4)]));
    assert_eq!(one.0.points.len(), 2);
    assert_eq!(many.0.points.len(), 1001);
    let (a, b) = (one.0.stage_end(0), many.0.stage_end(0));
    assert_eq!(a.g, 0.1);
    assert_eq!(b.g, 0.1);
    assert!(rel(a.stress.yy, b.stress.yy) < 1e-9, "{} vs {}", a.stress.yy, b.stress.yy);
    assert!(rel(a.stress.xx, b.stress.xx) < 1e-9, "{} vs {}", a.stress.xx, b.stress.xx);
    for (x, y) in one.1.iter().zip(&many.1) {
        assert!((x.d_eta() - y.d_eta()).abs() < 1e-9);
        assert!((x.lambda_c - y.lambda_c).abs() < 1e-9 * 0.01);
    }
}

#[test]
fn the_three_specimens_scale_exactly() {
    // Every parameter is a multiple of k_c or L: S/(k_c L²), D and λ/L coincide.
    let program =
        Program::new([Stage::load(Stop::Strain(0.1), 2e-3), Stage::unload(Stop::S22Zero, 2e-3)]);
    let runs: Vec<_> = Specimen::ALL
        .iter()
        .map(|&s| {
            let p = s.params();
            (p.k_c * p.l * p.l, run(s, 72, &program))
        })
        .collect();
    let (norm0, (h0, st0)) = &runs[1];
    for (norm, (h, st)) in &runs {
        assert_eq!(h.points.len(), h0.points.len());
        for (a, b) in h.points.iter().zip(&h0.points) {
            assert!((a.stress.yy / norm - b.stress.yy / norm0).abs() < 1e-12 * 30.0);
            assert!((a.stress.xx / norm - b.stress.xx / norm0).abs() < 1e-12 * 30.0);
        }
        // The unloading stop, a root of S22, is at the same strain.
        assert!((h.stage_end(1).g - h0.stage_end(1).g).abs() < 1e-12);
        for (a, b) in st.iter().zip(st0) {
            assert!((a.d_eta() - b.d_eta()).abs() < 1e-12);
            assert!((a.d_tau() - b.d_tau()).abs() < 1e-12);
            assert!((a.lambda_c - b.lambda_c).abs() / 0.01 < 1e-12);
        }
    }
}

#[test]
fn derived_quantities_follow_their_definitions() {
    // e₀ from Eqns. 60–61 (docs/model.md §6): 0.5080, 0.5999, 0.7311.
    let e0: Vec<f64> = Specimen::ALL.iter().map(|s| initial_void_ratio(&s.params())).collect();
    for (e, expected) in e0.iter().zip([0.5080, 0.5999, 0.7311]) {
        assert!((e - expected).abs() < 5e-5, "{e} vs {expected}");
    }
    let (h, _) = run(Specimen::Toyoura, 72, &Program::new([Stage::load(Stop::Strain(0.1), 1e-3)]));
    let geometry = Geometry::paper(&Specimen::Toyoura.params());
    for p in &h.points[1..] {
        let s = p.ubar / geometry.side;
        assert!(rel(p.void_ratio, (1.0 + geometry.initial_void_ratio) * (1.0 + s) - 1.0) < 1e-14);
        assert!(rel(p.sigma22_mpa, -p.stress.yy / geometry.thickness / 1e6) < 1e-14);
        assert!(rel(p.k0.unwrap(), p.sigma11_mpa / p.sigma22_mpa) < 1e-14);
        assert_eq!(p.g_v, p.strain.xx + p.strain.yy);
    }
    // Work is the trapezoid rule of S : dG (only S22 dG22 in the oedometer). With frozen
    // coefficients S is not exactly ∂U/∂G (docs/model.md §9.5), so work − energy is not a
    // dissipation bound at small strain; the identity is what is tested.
    for w in h.points.windows(2) {
        let dw = 0.5 * (w[0].stress.yy + w[1].stress.yy) * (w[1].strain.yy - w[0].strain.yy);
        assert!(rel(w[1].work - w[0].work, dw) < 1e-9);
    }
    assert!((geometry.thickness - 0.045552).abs() < 1e-6);
}

#[test]
fn a_load_unload_cycle_dissipates() {
    let program =
        Program::new([Stage::load(Stop::Strain(0.1), 1e-3), Stage::unload(Stop::S22Zero, 1e-3)]);
    let (h, _) = run(Specimen::Toyoura, 72, &program);
    let loop_work = h.vertical_work(0, 1);
    assert!(loop_work > 0.0);
    // The vertical work equals the total work in the oedometer (G11 = G12 = 0).
    assert!(rel(loop_work, h.stage_end(1).work) < 1e-12);
}

#[test]
fn a_failing_step_is_cut_then_reported_with_its_direction() {
    let params = Specimen::Toyoura.params();
    let law = GmaLaw::<Full>::new(params).unwrap().with_max_iterations(1);
    let grid = OrientationGrid::new(16, Reduction::Quadrant).unwrap();
    let material = Homogenizer::new(&law, &grid);
    let mut point =
        MaterialPoint::new(&material, Geometry::paper(&params)).unwrap().with_max_cuts(3);
    let failed_from = match point.run(&Program::new([Stage::load(Stop::Strain(0.1), 1e-2)])) {
        Err(SolverError::StepFailed { stage, cuts, source, g_from, g_to, .. }) => {
            // Small early steps may converge in one iteration; the first that does not is
            // halved three times before the error.
            assert_eq!((stage, cuts), (0, 3));
            assert!(rel(g_to - g_from, 1e-2 / 8.0) < 1e-12, "three halvings of 1e-2: {g_to}");
            match source {
                StepError::Direction { theta_deg, source, .. } => {
                    assert!((0.0..=90.0).contains(&theta_deg));
                    assert!(matches!(*source, LawError::KktNotConverged { iterations: 1, .. }));
                }
                other => panic!("expected a direction failure, got {other:?}"),
            }
            g_from
        }
        other => panic!("expected a step failure, got {other:?}"),
    };
    // The converged state is the last one before the failing step: nothing was half-applied.
    assert_eq!(point.point().g, failed_from);
}

#[test]
fn impossible_stages_are_refused_with_the_field_named() {
    let cases = [
        (Stage::load(Stop::Strain(0.6), 1e-3), StageQuantity::StopStrain),
        (Stage::load(Stop::Strain(0.1), 0.0), StageQuantity::MaxStep),
        (Stage::load(Stop::Strain(0.1), 1e-300), StageQuantity::MaxStep),
        (Stage::load(Stop::S22Zero, 1e-3), StageQuantity::StopS22Zero),
        (Stage::unload(Stop::S22Zero, 1e-3), StageQuantity::StopS22Zero),
        (Stage::load(Stop::StartFraction(0.5), 1e-3), StageQuantity::StopStartFraction),
        (Stage::unload(Stop::Strain(0.1), 1e-3), StageQuantity::StopStrain),
    ];
    for (stage, field) in cases {
        let program = Program::new([stage]);
        let params = Specimen::Toyoura.params();
        let law = GmaLaw::<Full>::new(params).unwrap();
        let grid = OrientationGrid::new(8, Reduction::Quadrant).unwrap();
        let material = Homogenizer::new(&law, &grid);
        let mut point = MaterialPoint::new(&material, Geometry::paper(&params)).unwrap();
        match point.run(&program) {
            Err(SolverError::InvalidStage { quantity, .. }) => assert_eq!(quantity, field),
            other => panic!("{field}: expected InvalidStage, got {other:?}"),
        }
    }
}

#[test]
fn an_unreachable_stress_is_reported_not_looped_on() {
    let (program, specimen) =
        (Program::new([Stage::load(Stop::Sigma22Mpa(1e9), 0.05)]), Specimen::Masado);
    let params = specimen.params();
    let law = GmaLaw::<Full>::new(params).unwrap();
    let grid = OrientationGrid::new(8, Reduction::Quadrant).unwrap();
    let material = Homogenizer::new(&law, &grid);
    let mut point = MaterialPoint::new(&material, Geometry::paper(&params)).unwrap();
    assert!(matches!(point.run(&program), Err(SolverError::StopNotReached { stage: 0, .. })));
}

#[test]
fn snapshots_land_on_their_strains() {
    let levels = [0.01, 0.025, 0.05];
    let program = Program::new([Stage::load(Stop::Strain(0.05), 0.004).with_snapshots(levels)]);
    let (h, _) = run(Specimen::Toyoura, 72, &program);
    let got: Vec<f64> = h.snapshots.iter().map(|s| s.g).collect();
    assert_eq!(got, levels);
    assert!(h.points.iter().any(|p| p.g == 0.025));
    assert_eq!(h.snapshots[0].fields.len(), 19);
}
