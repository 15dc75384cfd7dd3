//! Tests of the mixed-control step control: stress-controlled stages from the unloaded state
//! and releases to zero stress run to their targets, and a target the material cannot reach
//! ends the stage with an error that carries its real numbers, after a bounded number of
//! steps (the bound of `gma_solver::MixedPoint`'s step control).

use gma_homogenizer::{Homogenizer, OrientationGrid, Reduction};
use gma_law::{Full, GmaLaw, Specimen};
use gma_solver::{
    Control, DEFAULT_MAX_CUTS, Geometry, History, MAX_STAGE_TRAVEL, MaterialPoint, MixedError,
    MixedPoint, MixedStage, PathError, PathStage, Program, Stage, Stall, Stop,
};

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

fn path(controls: [Control; 3], max_step: f64) -> MixedStage {
    MixedStage::Path(PathStage { controls, max_step, snapshots: vec![] })
}

/// Every step of a history moves no strain component by more than `max_step`.
fn steps_within(h: &History, max_step: f64) -> bool {
    h.points.windows(2).all(|w| {
        let (a, b) = (w[0].strain, w[1].strain);
        [b.xx - a.xx, b.yy - a.yy, b.xy - a.xy].iter().all(|d| d.abs() <= max_step * (1.0 + 1e-9))
    })
}

#[test]
fn a_stress_driven_oedometer_from_the_unloaded_state_meets_the_piston_driven_one() {
    // The piston-driven oedometer to σ22 = 2 MPa gives the stress; prescribing that S22 with
    // G11 = G12 = 0 from the virgin state must come back to the same strain and lateral
    // stress: monotonic loading does not depend on the steps (docs/model.md §3).
    let p = Specimen::Toyoura.params();
    let law = GmaLaw::<Full>::new(p).unwrap();
    let grid = OrientationGrid::new(72, Reduction::Quadrant).unwrap();
    let hom = Homogenizer::new(&law, &grid);
    let mut oed = MaterialPoint::new(&hom, Geometry::paper(&p)).unwrap();
    let h = oed.run(&Program::new([Stage::load(Stop::Sigma22Mpa(2.0), 1e-4)])).unwrap();
    let want = *h.points.last().unwrap();
    let mut point = MixedPoint::new(&hom, Geometry::paper(&p)).unwrap();
    let stage =
        path([Control::Strain(0.0), Control::Stress(want.stress.yy), Control::Strain(0.0)], 1e-4);
    let got = point.run(&[stage]).unwrap();
    let end = got.points.last().unwrap();
    // The end of the stage is its target, to the Newton tolerance (1e-10 of the stress scale).
    assert!(
        rel(end.stress.yy, want.stress.yy) < 1e-9,
        "S22 {} vs {}",
        end.stress.yy,
        want.stress.yy
    );
    assert!(rel(end.g, want.g) < 1e-8, "G {} vs the oedometer's {}", end.g, want.g);
    assert!(
        rel(end.stress.xx, want.stress.xx) < 1e-8,
        "S11 {} vs {}",
        end.stress.xx,
        want.stress.xx
    );
    assert!(steps_within(&got, 1e-4));
    // Its first steps are short in t (the unloaded material is soft) but full in strain.
    let first = got.points[1];
    assert!(first.stress.yy / want.stress.yy < 1e-3, "first step at S22 = {}", first.stress.yy);
    assert!(first.g > 0.5 * 1e-4, "first step moved G by {}", first.g);
}

#[test]
fn isotropic_compression_by_stress_stays_isotropic_and_releases_to_zero_stress() {
    // An isotropic stress on an isotropic virgin material, on a grid symmetric under
    // θ → π/2 − θ (the quadrant with N_θ divisible by 4): G11 = G22 throughout, to the Newton
    // tolerance, and after the release too.
    let p = Specimen::Toyoura.params();
    let law = GmaLaw::<Full>::new(p).unwrap();
    let grid = OrientationGrid::new(72, Reduction::Quadrant).unwrap();
    let hom = Homogenizer::new(&law, &grid);
    let mut point = MixedPoint::new(&hom, Geometry::paper(&p)).unwrap();
    let s = -2.0e5;
    let stages = [
        path([Control::Stress(s), Control::Stress(s), Control::Strain(0.0)], 1e-4),
        path([Control::Stress(0.0), Control::Stress(0.0), Control::Strain(0.0)], 1e-4),
    ];
    let h = point.run(&stages).unwrap();
    let top = h.points[h.stage_ends[0]];
    assert!(rel(top.stress.xx, s) < 1e-9 && rel(top.stress.yy, s) < 1e-9, "{:?}", top.stress);
    assert!(top.strain.xx < 0.0);
    for q in &h.points {
        assert!(
            (q.strain.xx - q.strain.yy).abs() <= 1e-9 * top.strain.xx.abs(),
            "stage {}: G11 {} vs G22 {}",
            q.stage,
            q.strain.xx,
            q.strain.yy
        );
    }
    let end = h.points.last().unwrap();
    assert!(end.stress.xx.abs() < 1e-9 * s.abs() && end.stress.yy.abs() < 1e-9 * s.abs());
    // Damage and plasticity leave a residual compression, smaller than the peak's.
    assert!(end.strain.xx < 0.0 && end.strain.xx > top.strain.xx, "residual G11 {}", end.strain.xx);
    assert!(steps_within(&h, 1e-4));
}

#[test]
fn a_release_to_zero_stress_after_a_strain_driven_compression_completes() {
    // The oedometer to G = 0.05, then S11 = S22 = 0 by stress: the tail of the release is
    // soft (contacts open), so its last steps are short in t; the stage ends at zero stress.
    let p = Specimen::Toyoura.params();
    let law = GmaLaw::<Full>::new(p).unwrap();
    let grid = OrientationGrid::new(72, Reduction::Quadrant).unwrap();
    let hom = Homogenizer::new(&law, &grid);
    let mut point = MixedPoint::new(&hom, Geometry::paper(&p)).unwrap();
    let stages = [
        MixedStage::Oedometric(Stage::load(Stop::Strain(0.05), 1e-4)),
        path([Control::Stress(0.0), Control::Stress(0.0), Control::Strain(0.0)], 1e-4),
    ];
    let h = point.run(&stages).unwrap();
    let end = h.points.last().unwrap();
    let top = h.points[h.stage_ends[0]];
    let scale = top.stress.yy.abs();
    assert!(end.stress.xx.abs() < 1e-9 * scale && end.stress.yy.abs() < 1e-9 * scale);
    assert!(end.g > 0.0 && end.g < top.g, "residual G {} of {}", end.g, top.g);
    assert!(steps_within(&h, 1e-4));
}

#[test]
fn an_unreachable_target_stalls_with_its_numbers_after_boundedly_many_steps() {
    // Isotropic tension far beyond the strength of damaging contacts: the stress peaks and
    // the stage cannot go on. It must end with an error, not creep: within the bound of the
    // step control, and with the real residual or gap in the message.
    let p = Specimen::Toyoura.params();
    let law = GmaLaw::<Full>::new(p).unwrap();
    let grid = OrientationGrid::new(36, Reduction::Quadrant).unwrap();
    let hom = Homogenizer::new(&law, &grid);
    let max_step = 1e-3;
    let s = 1.0e7;
    let mut point = MixedPoint::new(&hom, Geometry::paper(&p)).unwrap();
    let stage = path([Control::Stress(s), Control::Stress(s), Control::Strain(0.0)], max_step);
    let err = point.run(&[stage]).unwrap_err();
    let steps = point.steps();
    // nominal = 1 (no strain-controlled component moves), no snapshots.
    let floor = 0.5f64.powi(DEFAULT_MAX_CUTS as i32);
    let bound = (1.0 / floor + MAX_STAGE_TRAVEL / (floor * max_step) + 1.0) as usize;
    assert!(steps < bound, "{steps} steps");
    let message = err.to_string();
    assert!(!message.contains(" 0e0 "), "{message}");
    match err {
        MixedError::Path(PathError::NotConverged { cuts, residual, .. }) => {
            assert_eq!(cuts, DEFAULT_MAX_CUTS, "{message}");
            assert!(residual > 0.0 && residual.is_finite(), "{message}");
            assert!(message.contains(&format!("after {DEFAULT_MAX_CUTS} halvings")), "{message}");
        }
        MixedError::Path(PathError::Stalled { gap, why, .. }) => {
            assert!(gap > 0.0 && gap < 2.0 * s, "{message}");
            if let Stall::ShortStep { t_progress, strain_progress, floor: f, .. } = why {
                assert!(t_progress < f && strain_progress < f && f == floor, "{message}");
            }
        }
        other => panic!("expected a stalled or unconverged stage, got {other}"),
    }
    eprintln!("{steps} steps: {message}");
}
