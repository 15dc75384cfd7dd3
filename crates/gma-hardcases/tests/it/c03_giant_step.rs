//! Case 3, one giant step: from the virgin state to `G = 0.1` in one step, against a thousand
//! steps. This is the step where the paper's Newton iteration in `D_η` from the previous value
//! fails: at the virgin state `∂φ/∂D = 0`, and a nudged start lands on a spurious root of the
//! periodic `tan²` (`docs/model.md` §3).
//!
//! Asserts: the invariants at every step and direction of both runs; per direction `D_η`,
//! `D_τ`, `λ_c`, `λ_t` and the stress of the giant step equal the thousand-step ones (rate
//! independence of monotonic loading) to 1e-9; and an unbracketed Newton in `D` on the same
//! residual does not find the law's root, which the law's bracketed solve does.

use std::f64::consts::PI;

use gma_hardcases::{PointAudit, Stats, linspace, log_case, rel};
use gma_homogenizer::Homogenizer;
use gma_law::{EffectSet, GmaLaw};

use crate::common::{full, quadrant, toyoura};

#[test]
fn one_step_to_g_0_1_equals_a_thousand() {
    let law = full(toyoura());
    let grid = quadrant(360);
    let mut one = PointAudit::new(Homogenizer::new(&law, &grid));
    let h1 = one.vertical(0.1).unwrap_or_else(|v| panic!("{v}"));
    let mut many = PointAudit::new(Homogenizer::new(&law, &grid));
    let hs = many.vertical_path(&linspace(0.0, 0.1, 1000)[1..]).unwrap_or_else(|v| panic!("{v}"));
    let hm = hs.last().unwrap();
    let mut worst: f64 = 0.0;
    for (a, b) in one.states().iter().zip(many.states()) {
        worst = worst
            .max((a.d_eta() - b.d_eta()).abs())
            .max((a.d_tau() - b.d_tau()).abs())
            .max((a.lambda_c - b.lambda_c).abs() / 0.01)
            .max((a.lambda_t - b.lambda_t).abs() / 0.01);
    }
    let (ds22, ds11) = (rel(h1.stress.yy, hm.stress.yy), rel(h1.stress.xx, hm.stress.xx));
    eprintln!("giant vs 1000 steps: state {worst:e}, S22 {ds22:e}, S11 {ds11:e}");
    assert!(one.states().iter().any(|s| s.d_eta() > 0.1 && s.lambda_c > 0.0));
    assert!(worst < 1e-9 && ds22 < 1e-9 && ds11 < 1e-9);
    let mut stats = Stats::default();
    stats.merge(one.stats());
    stats.merge(many.stats());
    log_case("c03 giant step", &stats, &format!("max state difference {worst:.2e}"));
}

#[test]
fn the_papers_unbracketed_newton_in_d_goes_astray_where_the_law_does_not() {
    // Damage alone: φ(D) = ψ(u) − ½ k_η B_η² tan²(πD/2), root tan(πD/2) = √(2ψ/(k_η B_η²)).
    type DamageOnly = EffectSet<true, true, true, false, false>;
    let p = toyoura();
    let law = GmaLaw::<DamageOnly>::new(p).unwrap();
    let h = |u: f64| 0.5 + (u / p.alpha).atan() / PI;
    let mut astray = 0;
    let directions = 19;
    for j in 0..directions {
        let theta = 0.5 * PI * j as f64 / (directions - 1) as f64;
        let u = -0.1 * p.l * theta.sin().powi(2);
        if u == 0.0 {
            continue;
        }
        let k = p.k_c + (p.k_t - p.k_c) * h(u);
        let b = p.b_c + (p.b_t - p.b_c) * h(u);
        let psi = 0.5 * k * u * u + 0.25 * p.k_nn * k / (p.l * p.l) * u.powi(4);
        let r = 0.5 * k * b * b;
        let exact = 2.0 / PI * (psi / r).sqrt().atan();
        // The paper's Newton from the previous D = 0: the derivative vanishes there, so the
        // iteration is started at the smallest nudge that gives a finite first step.
        let mut d = 1e-6;
        for _ in 0..100 {
            let t = (0.5 * PI * d).tan();
            let phi = psi - r * t * t;
            let dphi = -r * t * PI * (1.0 + t * t);
            d -= phi / dphi;
            if !d.is_finite() {
                break;
            }
        }
        let (st, _) = gma_law::PairLaw::update(&law, &gma_law::PairState::VIRGIN, u, 0.0).unwrap();
        assert!(rel(st.d_eta(), exact) < 1e-12, "θ = {theta}: law {} vs {exact}", st.d_eta());
        if !(d.is_finite() && (d - exact).abs() < 1e-6) {
            astray += 1;
            if astray == 1 {
                eprintln!("θ = {theta:.3}: Newton from D = 1e-6 ended at D = {d}, root {exact}");
            }
        }
    }
    eprintln!(
        "the unbracketed Newton missed the root in {astray} of {} directions",
        directions - 1
    );
    assert!(astray > 0, "the naive Newton found every root: the case does not show the hazard");
}
