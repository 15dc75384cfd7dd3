//! An independent KKT check: the KKT table of docs/model.md §3 and the formulas of §2
//! transcribed from the document (`tests/transcription`), auditing updates of the law in every
//! regime.
//!
//! Nothing here or there calls the law's residuals, thresholds or coefficients (nor
//! `GmaLaw::kkt`, which evaluates them): `f`, `ψ`, `Φ`, `k_η`, `k_ηη`, `B_η`, `B_τ` are written
//! again, so a sign error in the law's thresholds would be seen here even though every solve
//! drives the law's own residuals to zero. Only the update's public outputs are used.

use std::f64::consts::{FRAC_2_PI, PI};

use gma_law::{
    EffectFlags, EffectSet, Effects, Full, GmaLaw, PairLaw, PairResponse, PairState, Specimen,
};

// The splitmix64 generator and the effect-set macro of the seeded histories (this file draws
// its own histories from them).
#[allow(dead_code)]
#[macro_use]
mod common;
use common::SplitMix64;

mod transcription;
use transcription::{Grew, Model, audit, d_eta};

/// Runs `path` from `start`, audits every step, and returns the final state and what grew at
/// each step.
fn run<E: Effects>(
    law: &GmaLaw<E>,
    start: PairState,
    path: &[(f64, f64)],
) -> (PairState, Vec<(Grew, PairResponse)>) {
    let m = Model::new::<E>(*law.params());
    let mut st = start;
    let mut grew = Vec::with_capacity(path.len());
    for &(u_eta, u_tau_sq) in path {
        let (new, r) = law.update(&st, u_eta, u_tau_sq).unwrap();
        let g = audit::<E>(&m, &st, &new, &r, u_eta, u_tau_sq).unwrap_or_else(|e| panic!("{e}"));
        grew.push((g, r));
        st = new;
    }
    (st, grew)
}

/// The oedometric pair displacements of direction `θ` at vertical strain `G` (Eqns. 13, 15
/// with G22 = −G, docs/model.md §1): `u_η = −L G sin²θ`, `u_τ² = 4L² G² sin²θ cos²θ`.
fn oedometric(l: f64, theta: f64, g: f64) -> (f64, f64) {
    let (s, c) = theta.sin_cos();
    (-l * g * s * s, 4.0 * l * l * g * g * s * s * c * c)
}

fn loading(l: f64, theta: f64, steps: usize, g_end: f64) -> Vec<(f64, f64)> {
    (1..=steps).map(|i| oedometric(l, theta, g_end * i as f64 / steps as f64)).collect()
}

#[test]
fn coupled_damage_and_compression_plasticity_on_every_loading_step() {
    // The vertical contact of the paper's oedometer with the Toyoura preset: after yield
    // (near G = 0.019), every loading step moves D_η and λ_c together.
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).unwrap();
    let l = law.pair_length();
    let (_, grew) = run(&law, PairState::VIRGIN, &loading(l, PI / 2.0, 100, 0.1));
    for (i, (g, _)) in grew.iter().enumerate().skip(24) {
        assert!(g.d_eta && g.lambda_c && !g.lambda_t, "step {i}: {g:?}");
    }
    assert!(grew[..10].iter().all(|(g, _)| g.d_eta && !g.lambda_c), "damage before yield");
}

#[test]
fn tension_moves_damage_and_tension_plasticity() {
    // σ_t = 0: a stretched virgin contact yields in tension at once, and damages (B_t small).
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).unwrap();
    let l = law.pair_length();
    let path: Vec<_> = (1..=100).map(|i| (2e-4 * l * i as f64, 0.0)).collect();
    let (_, grew) = run(&law, PairState::VIRGIN, &path);
    for (i, (g, r)) in grew.iter().enumerate() {
        assert!(g.d_eta && g.lambda_t && !g.lambda_c, "step {i}: {g:?}");
        assert!(r.u_el > 0.0, "step {i}: u_el = {:e}", r.u_el);
    }
}

#[test]
fn shear_moves_tangential_damage() {
    // The direction at 45°: u_τ² > 0 grows with the loading, and with it D_τ, on every step;
    // the normal problem is coupled damage and compression plasticity after yield.
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).unwrap();
    let l = law.pair_length();
    let (_, grew) = run(&law, PairState::VIRGIN, &loading(l, PI / 4.0, 100, 0.1));
    assert!(grew.iter().all(|(g, _)| g.d_tau && g.d_eta), "{grew:?}");
    assert!(grew.iter().filter(|(g, _)| g.lambda_c).count() > 40);
}

#[test]
fn unloading_is_elastic_first_then_yields_in_tension_while_still_compressed() {
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).unwrap();
    let l = law.pair_length();
    let (loaded, _) = run(&law, PairState::VIRGIN, &loading(l, PI / 2.0, 100, 0.1));
    let unload: Vec<_> =
        (1..=400).map(|i| oedometric(l, PI / 2.0, 0.1 * (1.0 - i as f64 / 400.0))).collect();
    let (_, grew) = run(&law, loaded, &unload);
    let elastic = grew.iter().take_while(|(g, _)| g.none()).count();
    assert!(elastic >= 10, "only {elastic} elastic unloading steps");
    // The elastic steps are strictly inside every threshold: the audit's φ ≤ 0 has content.
    let m = Model::new::<Full>(*law.params());
    let (u_eta, _) = unload[0];
    let (lt, lc) = (loaded.lambda_t, loaded.lambda_c);
    let (_, a) = d_eta(loaded.tan_d_eta);
    let u_el = u_eta - lt + lc;
    assert!(m.phi_c(u_el, a, lt, lc) < -1e-3 * law.params().k_c * l);
    let first_t = grew.iter().position(|(g, _)| g.lambda_t).expect("λ_t never grew");
    let (_, r) = grew[first_t];
    assert!(r.u_el < 0.0, "λ_t first grew at u_el = {:e}, expected compression", r.u_el);
}

#[test]
fn strong_coupling_moves_both_plastic_variables() {
    // σ_tc < −2σ_tt (still convex): stretched first and then compressed, the contact reaches
    // steps where λ_c and λ_t grow together.
    let mut p = Specimen::Toyoura.params();
    p.sigma_tc = -1.8 * (p.sigma_tt * p.sigma_cc).sqrt();
    type PlasticOnly = EffectSet<true, true, false, false, true>;
    let law = GmaLaw::<PlasticOnly>::new(p).unwrap();
    let mut path: Vec<(f64, f64)> = (1..=100).map(|i| (1e-5 * i as f64, 0.0)).collect();
    path.extend((1..=200).map(|i| (1e-3 - 1e-5 * i as f64, 0.0)));
    let (_, grew) = run(&law, PairState::VIRGIN, &path);
    assert!(grew.iter().any(|(g, _)| g.lambda_c && g.lambda_t));
}

/// Random histories of loading, unloading and tension with shear, audited step by step, for
/// one effect set and every specimen; returns how often each variable grew.
fn random_histories<E: Effects>(counts: &mut Vec<(EffectFlags, Specimen, [usize; 4])>) {
    for specimen in Specimen::ALL {
        let law = GmaLaw::<E>::new(specimen.params()).unwrap();
        let l = law.pair_length();
        let mut rng = SplitMix64(0x3c6e_f372_fe94_f82b);
        let mut count = [0; 4];
        for _ in 0..40 {
            let mut u = 0.0f64;
            let path: Vec<_> = (0..50)
                .map(|_| {
                    u = (u + l * (0.03 * rng.uniform() - 0.02)).clamp(-0.1 * l, 0.03 * l);
                    (u, (0.03 * l * rng.uniform()).powi(2))
                })
                .collect();
            for (g, _) in run(&law, PairState::VIRGIN, &path).1 {
                for (n, grew) in count.iter_mut().zip([g.lambda_c, g.lambda_t, g.d_eta, g.d_tau]) {
                    *n += usize::from(grew);
                }
            }
        }
        counts.push((E::flags(), specimen, count));
    }
}

#[test]
fn random_histories_satisfy_the_transcribed_table_for_every_effect_set() {
    let mut counts = Vec::new();
    every_effect_set!(random_histories, counts; ; _ _ _ _ _);
    assert_eq!(counts.len(), 32 * 3);
    // With every effect on, each variable moves somewhere in the histories.
    for (_, specimen, count) in counts.iter().filter(|(flags, ..)| *flags == Full::flags()) {
        assert!(count.iter().all(|&n| n > 0), "{specimen:?}: {count:?}");
    }
}

#[test]
fn a_coupled_step_of_a_linear_spring_has_the_hand_derived_solution() {
    // Duffing and the switch off, normal damage and plasticity on: k_η = k_c, k_ηη = 0,
    // B_η = B_c. One step from the virgin state to u_η = u < 0, far enough that λ_c yields
    // while D_η grows. With a = 1 − D_η, y = tan(πD_η/2), λ = λ_c, λ_t = 0, u_el = u + λ,
    // the two active rows of docs/model.md §3 are
    //
    //   λ_c (Eqn. 52):  −k_c (u + λ) − a (σ_c + 2σ_cc λ) = 0
    //   D_η (Eqn. 49):  ½ k_c (u + λ)² + 2a (σ_c λ + σ_cc λ²) − ½ k_c B_c² y² = 0.
    //
    // The first is linear in λ: λ(a) = −(k_c u + a σ_c) / (k_c + 2a σ_cc). Substituted into
    // the second it leaves one equation g(y) = 0 in y, with a = 1 − (2/π) atan y. g(0) =
    // ½ k_c (u + λ(1))² + 2Φ(λ(1)) > 0, and g → −∞ as y grows (the other terms stay bounded:
    // a → 0, λ → −u), so bisection on a bracket [0, y_hi] with g(y_hi) < 0 finds it.
    // The third row must stay inactive: φ_t = k_c (u + λ) − a σ_tc λ < 0 (σ_t = 0).
    type LinearDamagePlastic = EffectSet<false, false, true, false, true>;
    let p = Specimen::Toyoura.params();
    let law = GmaLaw::<LinearDamagePlastic>::new(p).unwrap();
    for u in [-0.5 * p.l, -0.8 * p.l] {
        let lambda = |a: f64| -(p.k_c * u + a * p.sigma_c) / (p.k_c + 2.0 * a * p.sigma_cc);
        let one_minus_d = |y: f64| 1.0 - FRAC_2_PI * y.atan();
        let g = |y: f64| {
            let (a, l) = (one_minus_d(y), lambda(one_minus_d(y)));
            0.5 * p.k_c * (u + l) * (u + l) + 2.0 * a * (p.sigma_c * l + p.sigma_cc * l * l)
                - 0.5 * p.k_c * p.b_c * p.b_c * y * y
        };
        assert!(g(0.0) > 0.0);
        let mut hi = 1.0;
        while g(hi) >= 0.0 {
            hi *= 2.0;
        }
        let mut lo = 0.0;
        loop {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if g(mid) > 0.0 { lo = mid } else { hi = mid }
        }
        let y = 0.5 * (lo + hi);
        let (a, l) = (one_minus_d(y), lambda(one_minus_d(y)));
        assert!(l > 0.0 && y > 0.0);
        assert!(p.k_c * (u + l) - a * p.sigma_tc * l < 0.0, "λ_t would be active");

        let (st, r) = law.update(&PairState::VIRGIN, u, 0.0).unwrap();
        let rel = |x: f64, e: f64| (x - e).abs() / e.abs();
        assert!(rel(st.tan_d_eta, y) < 1e-12, "u = {u:e}: y {} vs {y}", st.tan_d_eta);
        assert!(rel(st.lambda_c, l) < 1e-12, "u = {u:e}: λ_c {} vs {l}", st.lambda_c);
        assert_eq!(st.lambda_t, 0.0);
        assert!(rel(r.normal_force, a * p.k_c * (u + l)) < 1e-12, "u = {u:e}: N");
    }
}
