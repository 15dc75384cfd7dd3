//! Case 1, sharp switch: the width `α` of the tension/compression switch from `L` down to
//! `1e-9 L`, on a loading to `G = 0.1` and a full cycle (unload to `S22 = 0`, reload, unload).
//!
//! Asserts: the invariants at every step and direction; the results converge as `α → 0`
//! (successive differences shrink, at the first-order rate `H(u) − step(u) = O(α/u)` of the
//! regularisation); and the solver does not oscillate across `u_el = 0` — the work per update
//! (largest iteration count of a scalar solve) stays bounded as the switch sharpens, where a
//! Newton iteration bouncing between the two sides would hit the cap.

use gma_hardcases::{LawAudit, PointAudit, Stats, linspace, log_case, rel};
use gma_homogenizer::Homogenizer;
use gma_solver::{Program, Stage, Stop};

use crate::common::{full, quadrant, run_checked, toyoura};

/// The exponents k of `α = 10^-k L`.
const EXPONENTS: [i32; 10] = [0, 1, 2, 3, 4, 5, 6, 7, 8, 9];

#[test]
fn loading_and_a_cycle_converge_as_the_switch_sharpens() {
    let grid = quadrant(72);
    let program = Program::new([
        Stage::load(Stop::Strain(0.1), 2e-3),
        Stage::unload(Stop::S22Zero, 2e-3),
        Stage::load(Stop::Strain(0.1), 2e-3),
        Stage::unload(Stop::S22Zero, 2e-3),
    ]);
    let mut stats = Stats::default();
    let mut peak = Vec::new();
    let mut residual = Vec::new();
    let mut second_peak = Vec::new();
    let mut max_iterations = Vec::new();
    for k in EXPONENTS {
        let mut p = toyoura();
        p.alpha = p.l * 10f64.powi(-k);
        let law = full(p);
        let (h, _, s) = run_checked(&law, &grid, &program);
        stats.merge(&s);
        peak.push(h.stage_end(0).stress.yy);
        residual.push(h.stage_end(1).g);
        second_peak.push(h.stage_end(2).stress.yy);
        // The work of every step of the history, from the converged states before it.
        let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
        let mut worst = 0;
        for pt in &h.points[1..] {
            worst = worst.max(audit.iterations_to(&pt.strain).1);
            audit.step_to(&pt.strain).unwrap();
        }
        max_iterations.push(worst);
    }
    let diffs = |v: &[f64]| -> Vec<f64> { v.windows(2).map(|w| rel(w[0], w[1])).collect() };
    let (d_peak, d_res, d_second) = (diffs(&peak), diffs(&residual), diffs(&second_peak));
    for (i, k) in EXPONENTS.iter().enumerate() {
        eprintln!(
            "alpha = 1e-{k} L: S22(G=0.1) = {:.12e}, residual G = {:.12e}, S22 2nd peak = {:.12e}, \
             max iterations {}",
            peak[i], residual[i], second_peak[i], max_iterations[i]
        );
    }
    eprintln!("successive rel. differences: peak {}", gma_hardcases::sci(&d_peak));
    eprintln!("                             residual {}", gma_hardcases::sci(&d_res));
    eprintln!("                             second peak {}", gma_hardcases::sci(&d_second));
    // From α = 1e-4 L on (α well below the |u_el| of the loaded directions), each decade of
    // α shrinks the change by a decade: first-order convergence, H(u) − step(u) ≈ α/(π u).
    // The limit is then within d_last/9 of the α = 1e-9 L result.
    for d in [&d_peak, &d_res, &d_second] {
        for i in 4..d.len() - 1 {
            let ratio = d[i + 1] / d[i];
            assert!(
                (0.07..0.14).contains(&ratio),
                "not first order at i = {i}: {}",
                gma_hardcases::sci(d)
            );
        }
        assert!(
            *d.last().unwrap() < 1e-5,
            "α = 1e-8 L and 1e-9 L differ by {:e}",
            d.last().unwrap()
        );
    }
    // Bounded work: no oscillation across u_el = 0 at any α.
    let table1_like = max_iterations[3];
    assert!(
        max_iterations.iter().all(|&n| n <= 2 * table1_like.max(10)),
        "iterations per update grow as the switch sharpens: {max_iterations:?}"
    );
    log_case("c01 sharp switch (grid)", &stats, &format!("max iterations {max_iterations:?}"));
}

#[test]
fn one_direction_crossing_zero_with_the_sharpest_switch_does_not_oscillate() {
    // One direction cycled through u_el = 0 in steps that land on both sides of it, with
    // α = 1e-9 L: every update needs no more iterations than with Table 1's α.
    let count = |alpha_factor: f64| -> (Stats, usize, Vec<f64>) {
        let mut p = toyoura();
        p.alpha = p.l * alpha_factor;
        let law = full(p);
        let mut audit = LawAudit::new(&law).counting_iterations();
        let l = p.l;
        let mut path = Vec::new();
        for _ in 0..3 {
            path.extend(linspace(0.0, -0.06 * l, 40));
            path.extend(linspace(-0.06 * l, 0.004 * l, 97));
        }
        let uts: Vec<(f64, f64)> = path.iter().map(|&u| (u, 0.0)).collect();
        let out = audit.run(&uts).unwrap_or_else(|v| panic!("{v}"));
        let u_el = out.iter().map(|(_, r)| r.u_el).collect();
        (*audit.stats(), audit.iterations().iter().copied().max().unwrap(), u_el)
    };
    let (s_ref, it_ref, _) = count(2.5e-3);
    let (s_sharp, it_sharp, u_el) = count(1e-9);
    let crossings = u_el.windows(2).filter(|w| w[0] * w[1] < 0.0).count();
    eprintln!(
        "iterations: Table 1 alpha {it_ref}, alpha = 1e-9 L {it_sharp}; {crossings} crossings"
    );
    assert!(crossings >= 5, "the path should cross u_el = 0 repeatedly, crossed {crossings} times");
    assert!(it_sharp <= it_ref.max(10) + 10, "sharp switch: {it_sharp} vs {it_ref} iterations");
    let mut stats = s_ref;
    stats.merge(&s_sharp);
    log_case(
        "c01 sharp switch (one direction)",
        &stats,
        &format!("iterations {it_ref} / {it_sharp}"),
    );
}
