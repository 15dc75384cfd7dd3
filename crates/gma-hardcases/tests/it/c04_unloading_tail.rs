//! Case 4, the unloading tail: load to `σ22 = 22.5 MPa`, unload to exactly `S22 = 0`, where
//! the curve is flat and `S11` changes sign before `S22` does (`docs/model.md` §7).
//!
//! Asserts: the invariants at every step and direction (the history is replayed step by step,
//! the Brent stop point included, and reproduces the recorded stresses bit for bit); the stop
//! is exact (`|S22| ≤ 1e-10` of the peak); `S11` turned tensile at an earlier step of the
//! unloading; the tail is flat (its slope a small fraction of the first unloading slope); and
//! `K0` is never reported as ±∞ or NaN — absent at the stop, finite everywhere else.

use gma_hardcases::log_case;
use gma_solver::{Program, Stage, Stop};

use crate::common::{full, quadrant, run_checked, toyoura};

#[test]
fn the_stop_at_s22_zero_is_exact_and_k0_is_never_infinite() {
    let law = full(toyoura());
    let program = Program::new([
        Stage::load(Stop::Sigma22Mpa(22.5), 1e-3),
        Stage::unload(Stop::S22Zero, 1e-3),
    ]);
    let (h, _, stats) = run_checked(&law, &quadrant(360), &program);
    let peak = *h.stage_end(0);
    let stop = *h.stage_end(1);
    let unloading = h.stage(1);
    eprintln!(
        "peak S22 = {:e} at G = {}, stop S22 = {:e} at G = {}, {} unloading points",
        peak.stress.yy,
        peak.g,
        stop.stress.yy,
        stop.g,
        unloading.len()
    );
    assert!(
        stop.stress.yy.abs() <= 1e-10 * peak.stress.yy.abs(),
        "S22 at the stop {}",
        stop.stress.yy
    );
    assert!(stop.k0.is_none(), "K0 reported at S22 = 0: {:?}", stop.k0);
    for p in &h.points {
        if let Some(k0) = p.k0 {
            assert!(k0.is_finite(), "K0 = {k0} at G = {}", p.g);
        }
    }
    // S11 > 0 (tensile) at some converged step before the stop, while S22 < 0 there.
    let first_tensile = unloading.iter().position(|p| p.stress.xx > 0.0 && p.stress.yy < 0.0);
    let i = first_tensile.expect("S11 never changed sign before S22");
    eprintln!(
        "S11 tensile from G = {} (S22 = {:e}), stop at G = {}",
        unloading[i].g, unloading[i].stress.yy, stop.g
    );
    assert!(unloading[i].g > stop.g);
    // The tail is flat: the secant slope of the last step against that of the first.
    let slope = |a: &gma_solver::HistoryPoint, b: &gma_solver::HistoryPoint| {
        (b.stress.yy - a.stress.yy) / (b.g - a.g)
    };
    let first = slope(&unloading[0], &unloading[1]);
    let n = unloading.len();
    let last = slope(&unloading[n - 2], &unloading[n - 1]);
    eprintln!("unloading slope: first {first:e}, tail {last:e}, ratio {:e}", last / first);
    assert!(first < 0.0 && last <= 0.0, "S22 rises towards zero as G falls");
    assert!(last / first < 2e-2, "the tail is not flat: {last:e} vs {first:e}");
    log_case(
        "c04 unloading tail",
        &stats,
        &format!("stop |S22|/peak {:.2e}", (stop.stress.yy / peak.stress.yy).abs()),
    );
}
