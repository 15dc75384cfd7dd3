//! Case 2, damage close to 1: `B_c = 0.006 L` (with `B_t` and `B_τ0` kept at 0.1 `B_c`) and
//! vertical strains up to `G = 0.45`, then back to `S22 = 0`.
//!
//! Asserts: the invariants at every step and direction (among them `1 − D` equal to its
//! cancellation-free definition to a few ulps, relative, and `D + (1 − D) = 1`); with the full
//! law `1 − D_τ` gets below 1e-15 (where the float `D_τ` is 1 and `exp(−κ)` keeps the digits)
//! while plasticity keeps `1 − D_η` near 1e-3; without plasticity and with `B_c = 6e-6 L`
//! `D_η` gets within 1e-6 of 1 on the grid; against a closed form (damage alone) the stored
//! `1 − D_η` keeps full relative precision down to 2e-7, where `1 − d_eta()` computed by
//! subtraction has lost six digits; the loaded stress stays compressive and the damaged
//! stiffness `(1 − D_η) k_η` positive.

use std::f64::consts::FRAC_2_PI;

use gma_hardcases::{LawAudit, log_case, rel};
use gma_law::{EffectSet, Effects, GmaLaw, Params};
use gma_solver::{Program, Stage, Stop};

use crate::common::{full, max_of, quadrant, run_checked, toyoura};

pub(crate) fn brittle() -> Params {
    let mut p = toyoura();
    p.b_c = 0.006 * p.l;
    p.b_t = 0.1 * p.b_c;
    p.b_tau0 = 0.1 * p.b_c;
    p
}

/// Loads to G = 0.45 and unloads to S22 = 0 on a grid, checked; returns the smallest
/// `1 − D_η` and `1 − D_τ` over the directions at the end and what was checked.
fn grid_run<E: Effects>(law: GmaLaw<E>) -> (f64, f64, gma_hardcases::Stats) {
    let p = *law.params();
    let program =
        Program::new([Stage::load(Stop::Strain(0.45), 5e-3), Stage::unload(Stop::S22Zero, 5e-3)]);
    let (h, states, stats) = run_checked(&law, &quadrant(72), &program);
    let eta = -max_of(&states, |s| -s.one_minus_d_eta);
    let tau = -max_of(&states, |s| -s.one_minus_d_tau);
    eprintln!(
        "B_c = {:e} L: min 1 - D_eta = {eta:e}, min 1 - D_tau = {tau:e}, S22 at G = 0.45: {:e}, residual G {}",
        p.b_c / p.l,
        h.stage_end(0).stress.yy,
        h.stage_end(1).g
    );
    // The loaded stress stays compressive: the damaged stiffness never turned negative.
    assert!(h.stage(0)[1..].iter().all(|p| p.stress.yy < 0.0));
    (eta, tau, stats)
}

#[test]
fn damage_approaches_one_on_the_grid_without_losing_one_minus_d() {
    // B_c = 0.006 L: tangential damage reaches 1 − D_τ ≈ 3e-17 (D_τ rounds to 1 as a float,
    // exp(−κ) keeps the digits); normal damage only gets to 1 − D_η ≈ 1e-3, because the
    // compression plasticity takes most of the displacement out of u_el: as D_η → 1 the
    // threshold (1 − D_η)σ_c vanishes, λ_c takes the displacement and u_el → 0.
    let (eta, tau, mut stats) = grid_run(full(brittle()));
    assert!(tau < 1e-15 && tau > 0.0, "D_tau did not approach 1: 1 - D_tau = {tau:e}");
    assert!(eta > 0.0 && eta < 1e-2);
    // Without plasticity, and with B_c (and B_t) a thousand times smaller, D_η itself gets
    // within 1e-6 of 1. B_τ0 is kept: a thousand times smaller, u_τ/B_τ would pass 745 and
    // exp(−κ) = 1 − D_τ underflow to zero, which the checker refuses.
    type NoPlasticity = EffectSet<true, true, true, true, false>;
    let mut p = brittle();
    p.b_c *= 1e-3;
    p.b_t = 0.1 * p.b_c;
    let (eta, tau, s) = grid_run(GmaLaw::<NoPlasticity>::new(p).unwrap());
    stats.merge(&s);
    assert!(eta < 1e-6 && eta > 0.0, "D_eta never came within 1e-6 of 1: {eta:e}");
    log_case(
        "c02 damage near 1 (grid)",
        &stats,
        &format!("min 1-D_eta {eta:.3e}, 1-D_tau {tau:.3e}"),
    );
}

#[test]
fn one_minus_d_keeps_its_digits_against_a_closed_form() {
    // Damage alone: tan(πD/2) = (|u|/B_η(u)) √(1 + k_nn u²/(2L²)), so
    // 1 − D = (2/π) atan(1/tan(πD/2)) in closed form, without any subtraction.
    type DamageOnly = EffectSet<true, true, true, false, false>;
    // B_c = 1e-5 L, so that damage alone (no plastic energy) gets within 1e-6 of 1.
    let mut p = brittle();
    p.b_c = 1e-5 * p.l;
    p.b_t = 0.1 * p.b_c;
    let law = GmaLaw::<DamageOnly>::new(p).unwrap();
    let mut audit = LawAudit::new(&law);
    let h = |u: f64| 0.5 + (u / p.alpha).atan() / std::f64::consts::PI;
    let mut worst_rel: f64 = 0.0;
    let mut worst_naive: f64 = 0.0;
    let mut smallest = 1.0f64;
    for i in 1..=400 {
        let u = -0.45 * p.l * i as f64 / 400.0;
        let r = audit.step(u, 0.0).unwrap_or_else(|v| panic!("{v}"));
        let st = *audit.state();
        let b = p.b_c + (p.b_t - p.b_c) * h(u);
        let y = u.abs() / b * (1.0 + p.k_nn * u * u / (2.0 * p.l * p.l)).sqrt();
        let exact = FRAC_2_PI * (1.0 / y).atan();
        worst_rel = worst_rel.max(rel(st.one_minus_d_eta, exact));
        worst_naive = worst_naive.max(rel(1.0 - st.d_eta(), exact));
        smallest = smallest.min(st.one_minus_d_eta);
        // Positive damaged stiffness: the force is compressive and (1 − D) k_η > 0.
        assert!(r.normal_force < 0.0 && st.one_minus_d_eta * p.k_c > 0.0);
    }
    eprintln!(
        "smallest 1 - D = {smallest:e}; stored vs closed form {worst_rel:e}, 1 - d_eta() {worst_naive:e}"
    );
    assert!(smallest < 1e-6, "1 - D only reached {smallest:e}");
    // The root is solved to 1e-13 of the energy scale in y; near D = 1, 1 − D ∝ 1/y, so its
    // relative error is that of y: a few 1e-12 at worst.
    assert!(worst_rel < 1e-10, "stored 1 - D vs closed form: {worst_rel:e}");
    // The subtraction loses about log10(1/(1 − D)) digits: this is why 1 − D is stored.
    assert!(worst_naive > 10.0 * worst_rel, "subtraction unexpectedly accurate: {worst_naive:e}");
    log_case("c02 damage near 1 (closed form)", audit.stats(), &format!("min 1-D {smallest:.3e}"));
}
