//! Case 11, deformation limits: `G → ½` (`det F = √(1 − 2G) → 0`) and a stress target beyond
//! what the material reaches.
//!
//! Asserts: loading to `G = 0.499` is finite and satisfies the invariants at every step and
//! direction; `G = ½` and beyond is refused with an error that names the field and the bound,
//! by the kinematics and by the material point, never a NaN; a NaN strain is refused; a
//! stress target the material cannot reach ends in `StopNotReached` at the strain limit after
//! a bounded number of steps, with a finite converged state.

use gma_hardcases::{PointAudit, log_case};
use gma_homogenizer::{Homogenizer, StepError};
use gma_kinematics::{KinematicsError, Oedometer, Sym2};
use gma_solver::{
    Geometry, MAX_VERTICAL_STRAIN, MaterialPoint, Program, SolverError, Stage, StageQuantity, Stop,
};

use crate::common::{full, quadrant, run_checked, toyoura};

#[test]
fn loading_close_to_g_one_half_stays_finite() {
    let law = full(toyoura());
    let program = Program::new([Stage::load(Stop::Strain(0.499), 1e-2)]);
    let (h, states, stats) = run_checked(&law, &quadrant(72), &program);
    let last = h.stage_end(0);
    eprintln!(
        "G = {}: det F = {}, S22 = {:e}, sigma22 = {} MPa, e = {}",
        last.g,
        1.0 + last.ubar / 0.1,
        last.stress.yy,
        last.sigma22_mpa,
        last.void_ratio
    );
    assert_eq!(last.g, 0.499);
    assert!(last.stress.yy < 0.0 && last.sigma22_mpa.is_finite() && last.k0.unwrap().is_finite());
    assert!(states.iter().all(|s| s.is_finite()));
    log_case("c11 G -> 1/2", &stats, "");
}

#[test]
fn g_one_half_is_refused_with_a_clear_error() {
    let oed = Oedometer::new(0.1).unwrap();
    for g in [0.5, 0.6] {
        let e = oed.at_vertical_strain(g).unwrap_err();
        assert_eq!(e, KinematicsError::VerticalStrainOutOfRange { value: g });
        assert!(e.to_string().contains("G < 0.5"), "{e}");
    }
    assert!(matches!(oed.at_vertical_strain(f64::NAN), Err(KinematicsError::NotFinite { .. })));
    assert!(matches!(oed.at_piston(-0.1), Err(KinematicsError::NonPositiveJacobian { .. })));

    let params = toyoura();
    let law = full(params);
    let grid = quadrant(8);
    for g in [0.5, 0.75] {
        let material = Homogenizer::new(&law, &grid);
        let mut point = MaterialPoint::new(&material, Geometry::paper(&params)).unwrap();
        match point.run(&Program::new([Stage::load(Stop::Strain(g), 1e-2)])) {
            Err(e @ SolverError::InvalidStage { quantity: StageQuantity::StopStrain, .. }) => {
                assert!(e.to_string().contains("G < 0.5"), "{e}");
            }
            other => panic!("G = {g}: expected an invalid stage, got {other:?}"),
        }
    }
    // A NaN strain given to the homogenizer directly is an error, not a NaN stress.
    let h = Homogenizer::new(&law, &grid);
    let old = h.virgin_states();
    let mut new = old.clone();
    let bad = Sym2::new(0.0, f64::NAN, 0.0);
    assert!(matches!(h.step(&bad, &old, &mut new), Err(StepError::NonFiniteStrain { .. })));
    let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
    assert!(audit.vertical(f64::NAN).is_err());
}

#[test]
fn an_unreachable_stress_is_reported_after_a_bounded_number_of_steps() {
    let params = toyoura();
    let law = full(params);
    let grid = quadrant(72);
    let material = Homogenizer::new(&law, &grid);
    let mut point = MaterialPoint::new(&material, Geometry::paper(&params)).unwrap();
    let max_step = 0.02;
    match point.run(&Program::new([Stage::load(Stop::Sigma22Mpa(1e6), max_step)])) {
        Err(e @ SolverError::StopNotReached { stage: 0, .. }) => {
            assert!(e.to_string().contains("sigma22 = 1000000 MPa"), "{e}");
        }
        other => panic!("expected StopNotReached, got {other:?}"),
    }
    let p = point.point();
    eprintln!(
        "unreachable target: stopped at G = {} after {} steps with sigma22 = {} MPa",
        p.g,
        point.steps(),
        p.sigma22_mpa
    );
    assert_eq!(p.g, MAX_VERTICAL_STRAIN);
    assert!(point.steps() <= (MAX_VERTICAL_STRAIN / max_step).ceil() as usize + 1);
    assert!(p.sigma22_mpa.is_finite() && p.sigma22_mpa < 1e6);
    assert!(point.states().pairs().all(|s| s.is_finite()));
}
