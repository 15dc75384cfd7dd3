//! Case 7, many cycles: 200 load–unload cycles between `G = 0.015` and `G = 0.1`, low enough that
//! near-vertical contacts enter tension at the bottom of each cycle (`docs/model.md` §7).
//!
//! Asserts: the invariants at every step and direction of every cycle; no drift — the peak
//! stress of the cycles shakes down (its change per cycle falls steadily, to below 1e-5 of the
//! first), `λ_t` and `λ_c` ratchet with a growth per cycle that dies out, `u_pl` stays below
//! the largest compression and `1 − D` stays positive; and the work per cycle is
//! flat: the iterations the updates need (see `gma_hardcases::iterations_needed`) do not grow
//! from the first cycles to the last. Wall time per cycle is printed, never asserted.

use std::time::Instant;

use gma_hardcases::{PointAudit, linspace, log_case, rel};
use gma_homogenizer::Homogenizer;

use crate::common::{full, max_of, quadrant, toyoura};

const CYCLES: usize = 200;
const STEPS_PER_HALF: usize = 10;
const LOW: f64 = 0.015;

#[test]
fn two_hundred_cycles_do_not_drift() {
    let law = full(toyoura());
    let grid = quadrant(72);
    let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
    audit.vertical_path(&linspace(0.0, 0.1, 20)[1..]).unwrap_or_else(|v| panic!("{v}"));
    let mut peaks = Vec::new();
    let mut work = Vec::new();
    let mut seconds = Vec::new();
    let mut lambda_c = Vec::new();
    let mut lambda_t = Vec::new();
    let mut u_pl = Vec::new();
    let mut min_one_minus = f64::INFINITY;
    let down = linspace(0.1, LOW, STEPS_PER_HALF);
    let up = linspace(LOW, 0.1, STEPS_PER_HALF);
    for _ in 0..CYCLES {
        let mut iterations = 0;
        let mut last = None;
        let mut elapsed = 0.0;
        for &g in down[1..].iter().chain(&up[1..]) {
            let strain = gma_kinematics::Sym2::new(0.0, -g, 0.0);
            iterations += audit.iterations_to(&strain).0;
            // The time of the homogenised step alone (the checks on the states come after
            // it inside step_to and are included; the iteration probe above is not).
            let t = Instant::now();
            last = Some(audit.step_to(&strain).unwrap_or_else(|v| panic!("{v}")));
            elapsed += t.elapsed().as_secs_f64();
        }
        seconds.push(elapsed);
        peaks.push(last.unwrap().stress.yy);
        work.push(iterations);
        lambda_c.push(max_of(audit.states(), |s| s.lambda_c));
        lambda_t.push(max_of(audit.states(), |s| s.lambda_t));
        u_pl.push(max_of(audit.states(), |s| s.u_pl().abs()));
        min_one_minus = min_one_minus.min(-max_of(audit.states(), |s| -s.one_minus_d_eta));
    }
    let change: Vec<f64> = peaks.windows(2).map(|w| rel(w[0], w[1])).collect();
    eprintln!(
        "peak S22: cycle 1 {:.12e}, 2 {:.12e}, 10 {:.12e}, 200 {:.12e}",
        peaks[0],
        peaks[1],
        peaks[9],
        peaks[CYCLES - 1]
    );
    eprintln!(
        "peak change per cycle: 1->2 {:e}, 9->10 {:e}, 199->200 {:e}",
        change[0],
        change[8],
        change[CYCLES - 2]
    );
    eprintln!("iterations per cycle: first {:?}, last {:?}", &work[..5], &work[CYCLES - 5..]);
    let mean = |s: &[f64]| s.iter().sum::<f64>() / s.len() as f64 * 1e3;
    eprintln!(
        "ms per cycle (step and checks, 19 directions x 20 steps): cycles 1-10 {:.3}, 91-100 {:.3}, 191-200 {:.3}",
        mean(&seconds[..10]),
        mean(&seconds[90..100]),
        mean(&seconds[190..])
    );
    eprintln!(
        "max lambda_c: cycle 1 {:e}, 200 {:e}; min 1 - D_eta {min_one_minus:e}",
        lambda_c[0],
        lambda_c[CYCLES - 1]
    );
    for c in [0, 1, 9, 49, 99, 149, 198, 199] {
        eprintln!(
            "cycle {}: peak change {:e}, max lambda_c {:e}, max lambda_t {:e}, max |u_pl| {:e}, work {}",
            c + 1,
            change[c.min(CYCLES - 2)],
            lambda_c[c],
            lambda_t[c],
            u_pl[c],
            work[c]
        );
    }
    // Shakedown, not drift: the change of the peak per cycle falls steadily, by orders of
    // magnitude, from the first cycles to the last.
    for w in [0, 9, 49, 99, 149, CYCLES - 2].windows(2) {
        assert!(
            change[w[1]] < change[w[0]],
            "the peak change grows: {}",
            gma_hardcases::sci(&change)
        );
    }
    assert!(
        change[CYCLES - 2] < 1e-5 * change[0],
        "the peak still changes by {:e} per cycle",
        change[CYCLES - 2]
    );
    // Bounded state: λ_t and λ_c both ratchet (the coupling σ_tc < 0 lowers each threshold
    // as the other grows) but their growth per cycle dies out, and u_pl = λ_t − λ_c stays
    // below the largest compression of the loop (0.1 L).
    let growth = |v: &[f64], c: usize| v[c] - v[c - 1];
    for v in [&lambda_c, &lambda_t] {
        assert!(growth(v, CYCLES - 1) < 1e-2 * growth(v, 10), "ratcheting does not die out");
    }
    assert!(u_pl.iter().all(|&u| u < 0.1 * 0.01));
    assert!(min_one_minus > 0.0);
    // Flat work: the last ten cycles need no more iterations than the first ten.
    let sum = |s: &[usize]| s.iter().sum::<usize>();
    assert!(sum(&work[CYCLES - 10..]) <= sum(&work[..10]), "work per cycle grows: {work:?}");
    log_case(
        "c07 many cycles",
        audit.stats(),
        &format!(
            "ms/cycle {:.3} (1-10) {:.3} (191-200); iterations/cycle {} -> {}",
            mean(&seconds[..10]),
            mean(&seconds[190..]),
            work[0],
            work[CYCLES - 1]
        ),
    );
}
