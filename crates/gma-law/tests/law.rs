//! Tests of the grain-pair law against closed forms, the KKT conditions and irreversibility.

use gma_law::{EffectSet, Effects, Full, GmaLaw, LawError, PairLaw, PairState, Params, Specimen};
use proptest::prelude::*;

fn toyoura() -> Params {
    Specimen::Toyoura.params()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE)
}

/// Runs a history of `(u_η, u_τ²)` and checks the invariants after every step; returns the
/// final state.
fn run_checked<E: Effects>(law: &GmaLaw<E>, path: &[(f64, f64)]) -> PairState {
    let mut st = PairState::VIRGIN;
    for (step, &(u_eta, u_tau_sq)) in path.iter().enumerate() {
        let (new, resp) = law.update(&st, u_eta, u_tau_sq).unwrap_or_else(|e| {
            panic!("step {step} at u_eta = {u_eta:e}: {e}");
        });
        assert!(new.is_finite(), "step {step}: state {new:?}");
        assert!(resp.normal_force.is_finite() && resp.energy.is_finite());
        let kkt = law.kkt(&st, &new, u_eta, u_tau_sq);
        assert!(kkt.worst() <= 1e-10, "step {step}: KKT violated {kkt:?}");
        assert!(new.tan_d_eta >= st.tan_d_eta && new.kappa_tau >= st.kappa_tau);
        assert!(new.lambda_t >= st.lambda_t && new.lambda_c >= st.lambda_c);
        assert!(new.one_minus_d_eta > 0.0 && new.one_minus_d_tau > 0.0);
        st = new;
    }
    st
}

fn linspace(a: f64, b: f64, n: usize) -> Vec<f64> {
    (0..=n).map(|i| a + (b - a) * i as f64 / n as f64).collect()
}

#[test]
fn pure_damage_has_a_closed_form() {
    // Normal damage alone, Duffing and the switch on: φ_D = ψ(u) − ½ k_η B_η² tan²(πD/2), so
    // tan(πD/2) = √(2ψ/(k_η B_η²)) = (|u|/B_η(u)) √(1 + k_nn u²/(2L²)).
    type DamageOnly = EffectSet<true, true, true, false, false>;
    let p = toyoura();
    let law = GmaLaw::<DamageOnly>::new(p).unwrap();
    let h = |u: f64| 0.5 + (u / p.alpha).atan() / std::f64::consts::PI;
    for u in [-1e-3, -4e-4, -5e-5, 2e-5, 1e-4] {
        let (st, _) = law.update(&PairState::VIRGIN, u, 0.0).unwrap();
        let b = p.b_c + (p.b_t - p.b_c) * h(u);
        let expected = u.abs() / b * (1.0 + p.k_nn * u * u / (2.0 * p.l * p.l)).sqrt();
        assert!(rel(st.tan_d_eta, expected) < 1e-12, "u = {u}: {} vs {expected}", st.tan_d_eta);
        // Unloading keeps the damage; reloading below the old maximum does too.
        let (back, _) = law.update(&st, 0.5 * u, 0.0).unwrap();
        assert_eq!(back.tan_d_eta, st.tan_d_eta);
    }
}

#[test]
fn linear_compression_plasticity_has_a_closed_form() {
    // Plasticity alone, linear spring, no switch: −k_c(u + λ_c) − (σ_c + 2σ_cc λ_c) = 0.
    type PlasticLinear = EffectSet<false, false, false, false, true>;
    let p = toyoura();
    let law = GmaLaw::<PlasticLinear>::new(p).unwrap();
    // σ_c = 0.34 k_c L: the linear spring yields beyond |u| = 0.34 L.
    let u = -0.5 * p.l;
    let (st, resp) = law.update(&PairState::VIRGIN, u, 0.0).unwrap();
    let expected = (-p.k_c * u - p.sigma_c) / (p.k_c + 2.0 * p.sigma_cc);
    assert!(expected > 0.0);
    assert!(rel(st.lambda_c, expected) < 1e-12, "{} vs {expected}", st.lambda_c);
    assert_eq!(st.lambda_t, 0.0);
    assert!(rel(resp.normal_force, p.k_c * (u + expected)) < 1e-12);
    // Below the initial threshold nothing yields.
    let small = -0.9 * p.sigma_c / p.k_c;
    assert_eq!(law.update(&PairState::VIRGIN, small, 0.0).unwrap().0.lambda_c, 0.0);
}

#[test]
fn tangential_damage_has_a_closed_form() {
    type TangentialOnly = EffectSet<false, false, false, true, false>;
    let p = toyoura();
    let law = GmaLaw::<TangentialOnly>::new(p).unwrap();
    let u_tau: f64 = 3e-4;
    let (st, resp) = law.update(&PairState::VIRGIN, -1e-4, u_tau * u_tau).unwrap();
    let d = 1.0 - (-u_tau / (p.alpha1 * p.b_tau0)).exp();
    assert!(rel(st.d_tau(), d) < 1e-12);
    assert!(rel(resp.tangential_stiffness, (1.0 - d) * p.k_tau) < 1e-12);
    // A smaller u_τ later does not heal.
    let (again, _) = law.update(&st, -1e-4, 0.25 * u_tau * u_tau).unwrap();
    assert_eq!(again, st);
}

#[test]
fn elastic_response_is_the_energy_derivative_in_u_el_with_frozen_coefficients() {
    // With every dissipative effect off the normal force is k_η u + k_ηη u³ at frozen k_η.
    let p = toyoura();
    let law = GmaLaw::<gma_law::Elastic>::new(p).unwrap();
    let u = -3e-4;
    let (_, r) = law.update(&PairState::VIRGIN, u, 1e-8).unwrap();
    let h = 0.5 + (u / p.alpha).atan() / std::f64::consts::PI;
    let k = p.k_c + (p.k_t - p.k_c) * h;
    let kk = p.k_nn * k / (p.l * p.l);
    assert!(rel(r.normal_force, k * u + kk * u * u * u) < 1e-14);
    let energy = 0.5 * k * u * u + 0.25 * kk * u.powi(4) + 0.5 * p.k_tau * 1e-8;
    assert!(rel(r.energy, energy) < 1e-14);
}

#[test]
fn tension_plasticity_starts_while_the_contact_is_still_in_compression() {
    // Load in compression until λ_c > 0, then unload towards zero: the tension threshold
    // is lowered by σ_tc λ_c < 0, so λ_t starts growing while u_el is still negative.
    let law = GmaLaw::<Full>::new(toyoura()).unwrap();
    let mut path: Vec<(f64, f64)> =
        linspace(0.0, -6e-4, 60).into_iter().map(|u| (u, 0.0)).collect();
    let loaded = run_checked(&law, &path);
    assert!(loaded.lambda_c > 0.0, "no compression plasticity: {loaded:?}");
    path.extend(linspace(-6e-4, 0.0, 600).into_iter().map(|u| (u, 0.0)));
    let mut st = PairState::VIRGIN;
    let mut first_tension_yield = None;
    for &(u, uts) in &path {
        let (new, resp) = law.update(&st, u, uts).unwrap();
        if first_tension_yield.is_none() && new.lambda_t > st.lambda_t {
            first_tension_yield = Some(resp.u_el);
        }
        st = new;
    }
    let u_el = first_tension_yield.expect("λ_t never grew on unloading");
    assert!(u_el < 0.0, "λ_t first grew at u_el = {u_el:e}, expected compression");
}

#[test]
fn monotonic_loading_does_not_depend_on_the_step() {
    let law = GmaLaw::<Full>::new(toyoura()).unwrap();
    let (u_end, ut_end) = (-1.0e-3, 4e-8);
    let (one, _) = law.update(&PairState::VIRGIN, u_end, ut_end).unwrap();
    let path: Vec<_> = (1..=1000)
        .map(|i| {
            let s = i as f64 / 1000.0;
            (s * u_end, s * s * ut_end)
        })
        .collect();
    let many = run_checked(&law, &path);
    assert!(one.tan_d_eta > 0.0 && one.lambda_c > 0.0 && one.kappa_tau > 0.0);
    assert!(rel(one.tan_d_eta, many.tan_d_eta) < 1e-9, "{one:?} vs {many:?}");
    assert!(rel(one.lambda_c, many.lambda_c) < 1e-9);
    assert!(rel(one.kappa_tau, many.kappa_tau) < 1e-12);
}

#[test]
fn both_plastic_variables_can_be_active_when_coupling_is_strong() {
    // σ_tc < −2σ_tt (still convex): φ_c + φ_t = −a(σ_c + σ_t + (2σ_cc + σ_tc)λ_c +
    // (2σ_tt + σ_tc)λ_t), so once λ_t is large enough that sum is positive and one threshold
    // alone can no longer hold. Stretching first (λ_t grows) and then compressing gets there.
    let mut p = toyoura();
    p.sigma_tc = -1.8 * (p.sigma_tt * p.sigma_cc).sqrt();
    assert!(p.sigma_tc < -2.0 * p.sigma_tt);
    type PlasticOnly = EffectSet<true, true, false, false, true>;
    let law = GmaLaw::<PlasticOnly>::new(p).unwrap();
    let mut path = Vec::new();
    path.extend(linspace(0.0, 1e-3, 100).into_iter().map(|u| (u, 0.0)));
    path.extend(linspace(1e-3, -1e-3, 200).into_iter().map(|u| (u, 0.0)));
    run_checked(&law, &path);
    let mut st = PairState::VIRGIN;
    let mut both = 0;
    for &(u, uts) in &path {
        let (new, _) = law.update(&st, u, uts).unwrap();
        if new.lambda_t > st.lambda_t && new.lambda_c > st.lambda_c {
            both += 1;
        }
        st = new;
    }
    assert!(both > 0, "the coupled branch was never reached: {st:?}");
}

#[test]
fn an_iteration_cap_makes_the_failure_visible() {
    let law = GmaLaw::<Full>::new(toyoura()).unwrap().with_max_iterations(1);
    match law.update(&PairState::VIRGIN, -1e-3, 0.0) {
        Err(LawError::KktNotConverged { iterations, residual, .. }) => {
            assert_eq!(iterations, 1);
            assert!(residual.is_finite() && residual > 0.0);
        }
        other => panic!("expected a KKT failure, got {other:?}"),
    }
}

#[test]
fn non_finite_input_is_an_error() {
    let law = GmaLaw::<Full>::new(toyoura()).unwrap();
    assert!(matches!(
        law.update(&PairState::VIRGIN, f64::NAN, 0.0),
        Err(LawError::NonFiniteInput { name: "u_eta", .. })
    ));
    assert!(matches!(
        law.update(&PairState::VIRGIN, 0.0, -1.0),
        Err(LawError::NonFiniteInput { .. })
    ));
}

/// Random histories: increments of the normal strain (in units of L) with loading, unloading
/// and tension, with a tangential displacement that follows.
fn history() -> impl Strategy<Value = Vec<(f64, f64)>> {
    prop::collection::vec((-0.03..0.02f64, 0.0..0.02f64), 1..40).prop_map(|incs| {
        let l = 0.01;
        let mut u = 0.0f64;
        incs.into_iter()
            .map(|(du, ut)| {
                u = (u + du * l).clamp(-0.045 * l * 10.0, 0.02 * l);
                (u, (ut * l) * (ut * l))
            })
            .collect()
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(
        std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(256)
    ))]

    #[test]
    fn kkt_and_irreversibility_hold_on_random_histories(
        path in history(),
        specimen in prop::sample::select(Specimen::ALL.to_vec()),
    ) {
        let law = GmaLaw::<Full>::new(specimen.params()).unwrap();
        run_checked(&law, &path);
    }
}
