//! Case 9, tiny and huge steps: a thousand strain steps of `1e-9`, from the virgin state and
//! from a loaded one, against one step; and steps that reverse the direction of loading.
//!
//! Asserts: the invariants at every step and direction; a thousand steps of 1e-9 end where
//! one step of 1e-6 does (monotonic loading, rate independence): from a loaded state to 1e-9
//! in the state and the stress, from the virgin state — where the damage energy is only a few
//! times the solver's tolerance — in the sense that the tiny-step state is itself a KKT
//! solution (≤ 1e-10) of the single step, so the lag is bounded by the tolerance and does not
//! accumulate; a small reversal from a loaded state is elastic (no internal variable moves)
//! and returning to the reversal point restores state and stress to round-off (1e-14); a
//! huge reversing step (from `G = 0.1` straight to `G = 0.015`, where tension plasticity is
//! active) is KKT-exact and equals the same unloading in 500 steps to 1e-9.

use gma_hardcases::{PointAudit, Stats, linspace, log_case, rel};
use gma_homogenizer::Homogenizer;
use gma_law::PairState;

use crate::common::{full, quadrant, state_difference, toyoura};

fn state_relative_difference(a: &[PairState], b: &[PairState]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| {
            rel(x.tan_d_eta, y.tan_d_eta)
                .max(rel(x.kappa_tau, y.kappa_tau))
                .max(rel(x.lambda_c, y.lambda_c))
                .max(rel(x.lambda_t, y.lambda_t))
        })
        .fold(0.0, f64::max)
}

#[test]
fn a_thousand_steps_of_1e_9_equal_one_step() {
    let law = full(toyoura());
    let grid = quadrant(72);
    let mut stats = Stats::default();
    for start in [0.0, 0.05] {
        let mut one = PointAudit::new(Homogenizer::new(&law, &grid));
        let mut many = PointAudit::new(Homogenizer::new(&law, &grid));
        if start > 0.0 {
            one.vertical(start).unwrap();
            many.vertical(start).unwrap();
        }
        let start_states = one.states().to_vec();
        let end = start + 1e-6;
        let h1 = one.vertical(end).unwrap_or_else(|v| panic!("{v}"));
        let mut hm = None;
        let mut lag = Vec::new();
        for i in 1..=1000 {
            let g = start + 1e-9 * i as f64;
            hm = Some(many.vertical(g).unwrap_or_else(|v| panic!("{v}")));
            if i % 250 == 0 {
                // The same point in one step from the start, for the lag along the way.
                let mut probe = PointAudit::new(Homogenizer::new(&law, &grid));
                if start > 0.0 {
                    probe.vertical(start).unwrap();
                }
                probe.vertical(g).unwrap();
                lag.push(state_difference(probe.states(), many.states()));
            }
        }
        let hm = hm.unwrap();
        let ds = state_difference(one.states(), many.states());
        let dstress = rel(h1.stress.yy, hm.stress.yy);
        eprintln!(
            "start G = {start}: state difference {ds:e}, S22 {dstress:e}, lag along the way {}",
            gma_hardcases::sci(&lag)
        );
        // Damage is resolved to 1e-13 of k_c L² in energy. Near the virgin state (G ≈ 1e-6,
        // ψ ≈ 3e-13 k_c L²) that is a large fraction of D itself, so tiny steps that each
        // leave the damage residual below tolerance lag behind the one-step D. The lag is
        // bounded by the tolerance, not accumulated: the state the tiny steps reach is itself
        // a KKT solution (to 1e-10) of the one step from the start.
        let l = law.params().l;
        let end_strain = gma_kinematics::Sym2::new(0.0, -end, 0.0);
        let mut worst: f64 = 0.0;
        for ((node, s0), sm) in grid.nodes().iter().zip(&start_states).zip(many.states()) {
            let (u, uts) = node.direction.pair_displacements(&end_strain, l);
            worst = worst.max(law.kkt(s0, sm, u, uts).worst());
        }
        eprintln!("   the tiny-step state as a one-step solution: worst KKT {worst:e}");
        assert!(
            worst <= gma_hardcases::KKT_LIMIT,
            "the tiny steps drifted off the one-step solution: {worst:e}"
        );
        assert!(dstress < if start > 0.0 { 1e-9 } else { 1e-6 }, "stress differs by {dstress:e}");
        if start > 0.0 {
            assert!(ds < 1e-9, "tiny steps from a loaded state differ from one step by {ds:e}");
        }
        stats.merge(one.stats());
        stats.merge(many.stats());
    }
    log_case("c09 tiny steps", &stats, "");
}

#[test]
fn steps_that_reverse_the_loading() {
    let law = full(toyoura());
    let grid = quadrant(72);
    let mut stats = Stats::default();
    let loaded = || {
        let mut a = PointAudit::new(Homogenizer::new(&law, &grid));
        let h = a.vertical_path(&linspace(0.0, 0.1, 50)[1..]).unwrap();
        (a, *h.last().unwrap())
    };
    // A small reversal and back.
    let (mut a, peak) = loaded();
    let at_peak = a.states().to_vec();
    a.vertical(0.1 - 1e-5).unwrap_or_else(|v| panic!("{v}"));
    let moved = state_difference(&at_peak, a.states());
    let back = a.vertical(0.1).unwrap_or_else(|v| panic!("{v}"));
    eprintln!(
        "reversal of 1e-5: state moved by {moved:e}; stress back at the peak {:e} vs {:e}",
        back.stress.yy, peak.stress.yy
    );
    assert_eq!(moved, 0.0, "a small reversal from a loaded state should be elastic");
    // Back at the same strain, a variable may be recomputed from a u_el one ulp away (the
    // law evaluates the same quantity in other orders): equality to round-off.
    let restored = state_relative_difference(a.states(), &at_peak);
    eprintln!(
        "   back at the peak: state {restored:e}, S22 {:e}",
        rel(back.stress.yy, peak.stress.yy)
    );
    assert!(restored < 1e-14, "returning to the peak changed the state by {restored:e}");
    assert!(
        rel(back.stress.yy, peak.stress.yy) < 1e-14 && rel(back.stress.xx, peak.stress.xx) < 1e-14
    );
    stats.merge(a.stats());

    // One huge reversing step against many.
    let (mut one, _) = loaded();
    let before = one.states().to_vec();
    // Down to G = 0.015, into the tail where λ_t grows and near-vertical contacts damage in
    // tension (from G = 0.1 down to 0.05 the unloading is elastic and would test nothing).
    let h1 = one.vertical(0.015).unwrap_or_else(|v| panic!("{v}"));
    let (mut many, _) = loaded();
    let hm = many.vertical_path(&linspace(0.1, 0.015, 500)[1..]).unwrap();
    let hm = hm.last().unwrap();
    let ds = state_difference(one.states(), many.states());
    let dstress = rel(h1.stress.yy, hm.stress.yy);
    eprintln!("huge reversing step 0.1 -> 0.015 vs 500 steps: state {ds:e}, S22 {dstress:e}");
    let moved_t = one.states().iter().zip(&before).any(|(a, b)| a.lambda_t > b.lambda_t);
    assert!(moved_t, "the reversing step should make λ_t grow somewhere");
    // Along this unloading every active variable moves one way only, so the one-step KKT
    // solution is the many-step one (measured: 1e-13); 1e-9 as for monotonic loading.
    assert!(
        dstress < 1e-9 && ds < 1e-9,
        "huge reversing step vs many: S22 {dstress:e}, state {ds:e}"
    );
    stats.merge(one.stats());
    stats.merge(many.stats());
    log_case("c09 reversing steps", &stats, &format!("huge vs small reversal: S22 {dstress:.2e}"));
}
