//! Case 8, grids: `N_θ = 4`, `N_θ = 65536`, and `N_θ` not divisible by 4 (no quadrant
//! reduction).
//!
//! Asserts: the invariants at every step and direction on every grid; with `N_θ = 4` only
//! the vertical pair carries load, so `S22 = π L N(−L G)` from the single-direction law and
//! `S11 = 0` to round-off; `N_θ = 362` (antipodal) and `N_θ = 361` (no reduction at all) give
//! the result of their full-circle sums and sit on the algebraic convergence towards the
//! `N_θ = 65536` reference (error about `C/N_θ²`, `docs/model.md` §4).

use std::f64::consts::PI;

use gma_hardcases::{LawAudit, PointAudit, Stats, linspace, log_case, rel};
use gma_homogenizer::{Homogenizer, OrientationGrid, Reduction};
use gma_law::Full;

use crate::common::{full, toyoura};

/// Loads to G = 0.1 (monotonic, so the step size does not matter) and unloads to G = 0.05,
/// checked; returns the stress at the end and the counts.
fn run(
    law: &gma_law::GmaLaw<Full>,
    grid: &OrientationGrid,
    steps: usize,
) -> (gma_kinematics::Sym2, Stats) {
    let mut audit = PointAudit::new(Homogenizer::new(law, grid));
    let mut path = linspace(0.0, 0.1, steps)[1..].to_vec();
    path.extend(&linspace(0.1, 0.05, 2)[1..]);
    let h = audit.vertical_path(&path).unwrap_or_else(|v| panic!("N_θ = {}: {v}", grid.n_theta()));
    (h.last().unwrap().stress, *audit.stats())
}

#[test]
fn four_directions_reduce_to_the_vertical_pair() {
    let law = full(toyoura());
    let l = law.params().l;
    let mut stats = Stats::default();
    for reduction in [Reduction::Full, Reduction::Antipodal, Reduction::Quadrant] {
        let grid = OrientationGrid::new(4, reduction).unwrap();
        let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
        let mut one = LawAudit::new(&law);
        for g in linspace(0.0, 0.1, 50).into_iter().skip(1) {
            let h = audit.vertical(g).unwrap_or_else(|v| panic!("{v}"));
            let r = one.step(-l * g, 0.0).unwrap();
            let s22 = PI * l * r.normal_force;
            assert!(
                rel(h.stress.yy, s22) < 1e-13,
                "{reduction:?} G = {g}: {} vs {s22}",
                h.stress.yy
            );
            assert!(h.stress.xx.abs() < 1e-13 * s22.abs(), "S11 = {}", h.stress.xx);
        }
        stats.merge(audit.stats());
    }
    log_case("c08 N_theta = 4", &stats, "");
}

#[test]
fn grids_not_divisible_by_four_and_a_very_fine_grid() {
    let law = full(toyoura());
    let mut stats = Stats::default();
    let (reference, s) = run(&law, &OrientationGrid::new(65536, Reduction::Quadrant).unwrap(), 10);
    stats.merge(&s);
    let mut errors = Vec::new();
    for (n, reduction) in [
        (92, Reduction::Quadrant),
        (180, Reduction::Quadrant),
        (360, Reduction::Quadrant),
        (361, Reduction::Full),
        (362, Reduction::Antipodal),
        (720, Reduction::Quadrant),
    ] {
        let (stress, s) = run(&law, &OrientationGrid::new(n, reduction).unwrap(), 10);
        stats.merge(&s);
        let e = rel(stress.yy, reference.yy);
        eprintln!(
            "N_theta = {n} ({reduction:?}): S22 {:.12e}, rel. error vs 65536 {e:.3e}, N^2 e = {:.3}",
            stress.yy,
            e * (n * n) as f64
        );
        errors.push((n, e, stress));
    }
    // 362 antipodal against the same grid without reduction: the symmetry is exact.
    let (unreduced, s) = run(&law, &OrientationGrid::new(362, Reduction::Full).unwrap(), 10);
    stats.merge(&s);
    let s362 = errors[4].2;
    assert!(rel(s362.yy, unreduced.yy) < 1e-12 && rel(s362.xx, unreduced.xx) < 1e-12);
    assert!(unreduced.xy.abs() < 1e-12 * unreduced.yy.abs(), "S12 = {}", unreduced.xy);
    // Algebraic convergence: N² e is of one size from 92 to 720 directions, for the grids
    // divisible by 4 and for the others alike.
    let scaled: Vec<f64> = errors.iter().map(|(n, e, _)| e * (n * n) as f64).collect();
    let top = scaled.iter().copied().fold(0.0, f64::max);
    // Measured: N² e between 0.05 and 0.2 on every grid; allow a factor of about 3.
    assert!(top < 0.5, "errors larger than C/N²: {scaled:?}");
    assert!(scaled.iter().all(|&s| s > 0.0));
    assert!(errors[5].1 < errors[0].1, "no convergence from 92 to 720 directions");
    log_case("c08 grids", &stats, &format!("N^2 e = {scaled:.2?}"));
}
