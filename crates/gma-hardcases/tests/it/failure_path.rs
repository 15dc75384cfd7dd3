//! When the solver does fail: a law capped at one iteration per scalar solve makes every
//! non-trivial update fail, end to end through the homogenizer and the material point.
//!
//! Asserts: the law's error carries the variable, the iteration count (the cap), a finite
//! residual, the step's displacements and the converged state it started from; the
//! homogenizer adds the direction index and θ; the material point halves the step exactly
//! `max_cuts` times and reports stage, step, strains and halvings, with its converged state
//! left as it was before the failing step; the failing update replays from the reported state
//! and displacements with the default cap and then satisfies every invariant; and a moderate
//! cap that fails a large step is rescued by the halvings, giving the uncapped result.

use gma_hardcases::{At, LawAudit, Site, check_direction, log_case, rel};
use gma_homogenizer::{Homogenizer, StepError};
use gma_law::{LawError, PairLaw};
use gma_solver::{Geometry, MaterialPoint, Program, SolverError, Stage, Stop};

use crate::common::{full, quadrant, toyoura};

#[test]
fn a_forced_failure_carries_everything_needed_to_replay_it() {
    let params = toyoura();
    let capped = full(params).with_max_iterations(1);
    let law = full(params);
    let grid = quadrant(72);
    let material = Homogenizer::new(&capped, &grid);
    let mut point =
        MaterialPoint::new(&material, Geometry::paper(&params)).unwrap().with_max_cuts(4);
    let err = point.run(&Program::new([Stage::load(Stop::Strain(0.1), 1e-2)])).unwrap_err();
    let message = err.to_string();
    eprintln!("forced failure: {message}");
    let SolverError::StepFailed { stage, step, g_from, g_to, cuts, source } = err else {
        panic!("expected a step failure, got {err:?}");
    };
    assert_eq!((stage, cuts), (0, 4));
    assert_eq!(step, point.steps() + 1);
    assert_eq!(g_from, point.point().g);
    assert!(rel(g_to - g_from, 1e-2 / 16.0) < 1e-12, "four halvings of the step: {g_to}");
    let StepError::Direction { index, theta_deg, source } = source else {
        panic!("expected a direction failure");
    };
    let node = grid.nodes()[index];
    assert!((theta_deg - node.direction.theta.to_degrees()).abs() < 1e-12);
    let LawError::KktNotConverged { variable, iterations, residual, u_eta, u_tau, state, .. } =
        *source
    else {
        panic!("expected a KKT failure");
    };
    assert_eq!(iterations, 1);
    assert!(["lambda_c", "lambda_t", "d_eta"].contains(&variable));
    assert!(residual.is_finite() && residual > 0.0);
    // The reported state is the converged one of that direction, and the displacements are
    // those of the failing strain.
    assert_eq!(state, *point.states().pair(index));
    let strain = gma_kinematics::Sym2::new(0.0, -g_to, 0.0);
    let (u, uts) = node.direction.pair_displacements(&strain, params.l);
    assert_eq!((u_eta, u_tau), (u, uts.sqrt()));
    for piece in ["stage 0", &format!("step {step}"), "halvings", "θ =", "iterations", "residual"]
    {
        assert!(message.contains(piece), "the message lacks {piece:?}: {message}");
    }
    // Replay with the default cap: it converges and satisfies every invariant.
    let (new, r) = law.update(&state, u_eta, u_tau * u_tau).unwrap();
    let site = Site { step, direction: Some((index, At::Theta(theta_deg))) };
    let kkt = check_direction(&law, site, &state, &new, u_eta, u_tau * u_tau, &r).unwrap();
    let mut audit = LawAudit::from_state(&law, state);
    audit.step(u_eta, u_tau * u_tau).unwrap();
    log_case("failure path (replay)", audit.stats(), &format!("replayed KKT {kkt:.2e}"));
}

#[test]
fn halving_rescues_a_step_a_moderate_cap_cannot_take() {
    let params = toyoura();
    let law = full(params);
    let grid = quadrant(72);
    let program = Program::new([Stage::load(Stop::Strain(0.1), 0.1)]);
    let material = Homogenizer::new(&law, &grid);
    let mut reference = MaterialPoint::new(&material, Geometry::paper(&params)).unwrap();
    let expected = *reference.run(&program).unwrap().stage_end(0);
    // The smallest cap under which the one-step run fails without halving but succeeds with.
    let mut rescued = None;
    for cap in 1..=gma_law::DEFAULT_MAX_ITERATIONS {
        let capped = full(params).with_max_iterations(cap);
        let material = Homogenizer::new(&capped, &grid);
        let run = |cuts| {
            MaterialPoint::new(&material, Geometry::paper(&params))
                .unwrap()
                .with_max_cuts(cuts)
                .run(&program)
                .ok()
        };
        if run(0).is_none()
            && let Some(h) = run(gma_solver::DEFAULT_MAX_CUTS)
        {
            rescued = Some((cap, h));
            break;
        }
    }
    let (cap, h) = rescued.expect("no cap where halving rescues the step");
    let got = h.stage_end(0);
    eprintln!(
        "cap {cap}: rescued by halving in {} steps; S22 {:e} vs {:e}",
        h.points.len() - 1,
        got.stress.yy,
        expected.stress.yy
    );
    assert!(h.points.len() > 2, "the rescued run took more than one step");
    assert_eq!(got.g, 0.1);
    assert!(rel(got.stress.yy, expected.stress.yy) < 1e-9);
}
