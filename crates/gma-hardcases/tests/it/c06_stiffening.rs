//! Case 6, extreme stiffening: `k_nn = 0` (the linear spring) and `k_nn = 1e8`.
//!
//! Asserts: the invariants at every step and direction of the full law at both extremes, on a
//! load–unload cycle; with `k_nn = 0` the Duffing law is exactly linear — elastic, the
//! homogenised stress is the closed form `S22 = −G L²(3π/4 k_c + π k_τ)`,
//! `S11 = −G L²(π/4 k_c − π k_τ)` (the trapezoid rule is exact for these degree-4 trigonometric
//! polynomials), and with compression plasticity each direction follows
//! `λ_c = max(0, (−k_c u − σ_c)/(k_c + 2σ_cc))`; with very stiff springs the response tends to
//! the rigid-plastic limit: in the vertical direction `u_el/u_η` falls as `k_nn^(−1/3)` and is
//! below 0.1 at `k_nn = 1e8`, and the successive differences of the peak stress shrink as
//! `k_nn` grows by decades.

use std::f64::consts::PI;

use gma_hardcases::{PointAudit, Stats, linspace, log_case, rel};
use gma_homogenizer::Homogenizer;
use gma_law::{EffectSet, GmaLaw, PairLaw};
use gma_solver::{Program, Stage, Stop};

use crate::common::{full, quadrant, run_checked, toyoura};

#[test]
fn k_nn_zero_is_exactly_linear() {
    type Linear = EffectSet<true, false, false, false, false>;
    let mut p = toyoura();
    p.k_nn = 0.0;
    let law = GmaLaw::<Linear>::new(p).unwrap();
    let grid = quadrant(72);
    let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
    let mut worst: f64 = 0.0;
    for g in linspace(0.0, 0.3, 30).into_iter().skip(1) {
        let h = audit.vertical(g).unwrap_or_else(|v| panic!("{v}"));
        let s22 = -g * p.l * p.l * (0.75 * PI * p.k_c + PI * p.k_tau);
        let s11 = -g * p.l * p.l * (0.25 * PI * p.k_c - PI * p.k_tau);
        worst = worst.max(rel(h.stress.yy, s22)).max((h.stress.xx - s11).abs() / s22.abs());
    }
    eprintln!("k_nn = 0, elastic: worst relative deviation from the closed form {worst:e}");
    assert!(worst < 1e-13);
    log_case("c06 k_nn = 0 elastic", audit.stats(), "");
}

#[test]
fn k_nn_zero_with_compression_plasticity_follows_its_closed_form() {
    type PlasticLinear = EffectSet<true, false, false, false, true>;
    let mut p = toyoura();
    p.k_nn = 0.0;
    let law = GmaLaw::<PlasticLinear>::new(p).unwrap();
    let grid = quadrant(72);
    let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
    let mut worst: f64 = 0.0;
    let mut yielded = 0;
    for g in linspace(0.0, 0.45, 45).into_iter().skip(1) {
        audit.vertical(g).unwrap_or_else(|v| panic!("{v}"));
        for (node, st) in grid.nodes().iter().zip(audit.states()) {
            let u = -g * p.l * node.direction.c2 * node.direction.c2;
            let lc = ((-p.k_c * u - p.sigma_c) / (p.k_c + 2.0 * p.sigma_cc)).max(0.0);
            worst = worst.max((st.lambda_c - lc).abs() / p.l);
            assert_eq!(st.lambda_t, 0.0);
            yielded += usize::from(st.lambda_c > 0.0);
        }
    }
    eprintln!(
        "k_nn = 0, plastic: worst |λ_c − closed form|/L = {worst:e}, {yielded} yielded direction-steps"
    );
    assert!(yielded > 0, "σ_c = 0.34 k_c L is passed beyond G ≈ 0.34: expected yield");
    assert!(worst < 1e-13);
    log_case("c06 k_nn = 0 plastic", audit.stats(), "");
}

#[test]
fn the_full_law_is_stable_at_both_extremes_and_tends_to_rigid_plastic() {
    let grid = quadrant(72);
    let program =
        Program::new([Stage::load(Stop::Strain(0.1), 2e-3), Stage::unload(Stop::S22Zero, 2e-3)]);
    let mut stats = Stats::default();
    let mut peaks = Vec::new();
    let mut elastic_part = Vec::new();
    for k_nn in [0.0, 1e6, 1e7, 1e8] {
        let mut p = toyoura();
        p.k_nn = k_nn;
        let law = full(p);
        let (h, _, s) = run_checked(&law, &grid, &program);
        stats.merge(&s);
        // At the peak, the elastic part of the normal displacement where yielded.
        let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
        audit
            .replay(&gma_solver::History {
                points: h.stage(0).to_vec(),
                stage_ends: vec![h.stage_ends[0]],
                snapshots: Vec::new(),
                stage_states: Vec::new(),
            })
            .unwrap();
        let peak = h.stage_end(0);
        // The vertical direction (the last node), the most compressed one.
        let node = grid.nodes().last().unwrap();
        let st = audit.states().last().unwrap();
        let (u_eta, uts) = node.direction.pair_displacements(&peak.strain, p.l);
        let worst_ratio = (law.response(st, u_eta, uts).u_el / u_eta).abs();
        eprintln!(
            "k_nn = {k_nn:e}: S22(G=0.1) = {:.10e}, residual G = {:.6e}, vertical |u_el/u_eta| {worst_ratio:.3e}, lambda_c {:e}",
            peak.stress.yy,
            h.stage_end(1).g,
            st.lambda_c
        );
        if k_nn > 0.0 {
            peaks.push(peak.stress.yy);
            elastic_part.push(worst_ratio);
        }
    }
    let d: Vec<f64> = peaks.windows(2).map(|w| rel(w[0], w[1])).collect();
    eprintln!(
        "successive rel. differences of S22(G=0.1) over k_nn = 1e6, 1e7, 1e8: {}",
        gma_hardcases::sci(&d)
    );
    assert!(d[1] < d[0], "no convergence towards the rigid-plastic limit: {d:?}");
    // At a yield force fixed by the hardening, k_ηη u_el³ ≈ N: u_el ∝ k_nn^(−1/3), a factor
    // 10^(−1/3) ≈ 0.46 per decade once the cubic term dominates.
    for w in elastic_part.windows(2) {
        let r = w[1] / w[0];
        assert!((0.38..0.56).contains(&r), "u_el does not scale as k_nn^(-1/3): {elastic_part:?}");
    }
    assert!(elastic_part[2] < 0.1, "k_nn = 1e8 is not near rigid-plastic: {elastic_part:?}");
    log_case(
        "c06 extreme stiffening (full law)",
        &stats,
        &format!("peak differences {}", gma_hardcases::sci(&d)),
    );
}
