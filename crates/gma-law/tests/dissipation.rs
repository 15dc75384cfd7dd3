//! The dissipation of a step (`PairLaw::dissipation`) and the hardening energy
//! (`PairLaw::hardening_energy`) of docs/model.md §3, "Dissipation per step": non-negative on
//! every step of the seeded histories of `tests/bits.rs`, zero on elastic ones, the closed
//! forms `W_D^η(D_η)` and `W_D^τ(D_τ)` for monotonic damage, the energy balance
//! work = Δ(U + hardening) + dissipation of a linear spring, and the negative "dissipation"
//! that counting all of `W_pl` as dissipated would give.

use std::f64::consts::FRAC_2_PI;

use gma_law::{EffectSet, Effects, Full, GmaLaw, PairLaw, PairResponse, PairState, Specimen};

#[macro_use]
mod common;
use common::{HISTORIES, STEPS, cases, histories};

/// Counts per case: steps checked, steps failed, steps on which something grew, steps on which `D_η`, `D_τ` or
/// `λ_c` grew, and the largest dissipation of a step over `k_c L²`.
#[derive(Debug, Default, Clone, Copy)]
struct Seen {
    steps: usize,
    failed: usize,
    moving: usize,
    dissipating: usize,
    largest: f64,
}

fn every_step<E: Effects>(out: &mut Vec<(String, Seen)>) {
    for (name, p, max_iterations) in cases() {
        let law = GmaLaw::<E>::new(p).unwrap().with_max_iterations(max_iterations);
        let energy = p.k_c * p.l * p.l;
        let mut seen = Seen::default();
        for history in histories(p.l) {
            let mut st = PairState::VIRGIN;
            for (u_eta, u_tau_sq) in history {
                let Ok((new, _)) = law.update(&st, u_eta, u_tau_sq) else {
                    // A failed step (the 4-iteration case) leaves the state, as in bits.rs.
                    seen.failed += 1;
                    continue;
                };
                let d = law.dissipation(&st, &new, u_eta, u_tau_sq);
                let at = format!(
                    "{name} {:?}: {st:?} -> {new:?} at {u_eta:e}, {u_tau_sq:e}",
                    E::flags()
                );
                assert!(d.is_finite() && d >= 0.0, "dissipation {d:e} at {at}");
                let h = law.hardening_energy(&new);
                assert!(h.is_finite() && h >= 0.0, "hardening energy {h:e} at {at}");
                if !E::PLASTICITY {
                    assert_eq!(h, 0.0, "hardening without plasticity at {at}");
                }
                if new == st {
                    assert_eq!(d, 0.0, "an elastic step dissipated at {at}");
                } else {
                    seen.moving += 1;
                }
                // Every variable but λ_t dissipates a positive energy when it grows; with
                // σ_t = 0 (every case) tension plasticity dissipates nothing: its work is
                // stored in Q.
                assert_eq!(p.sigma_t, 0.0);
                let grew = new.tan_d_eta > st.tan_d_eta
                    || new.kappa_tau > st.kappa_tau
                    || new.lambda_c > st.lambda_c;
                if grew {
                    assert!(d > 0.0, "a growing variable dissipated nothing at {at}");
                    seen.dissipating += 1;
                } else {
                    assert_eq!(d, 0.0, "only λ_t grew (σ_t = 0), yet dissipated at {at}");
                }
                seen.steps += 1;
                seen.largest = seen.largest.max(d / energy);
                st = new;
            }
        }
        out.push((format!("{:?} {name}", E::flags()), seen));
    }
}

#[test]
fn every_step_of_every_effect_set_dissipates_a_non_negative_energy_and_elastic_steps_none() {
    let mut rows = Vec::new();
    every_effect_set!(every_step, rows; ; _ _ _ _ _);
    assert_eq!(rows.len(), 32 * cases().len());
    for (key, seen) in &rows {
        assert_eq!(seen.steps + seen.failed, HISTORIES * STEPS, "{key}: {seen:?}");
        assert!(seen.steps > seen.failed, "{key}: {seen:?}");
        let elastic_only = key.contains("normal_damage: false")
            && key.contains("tangential_damage: false")
            && key.contains(" plasticity: false");
        if elastic_only {
            assert_eq!((seen.moving, seen.largest), (0, 0.0), "{key}");
        } else {
            assert!(seen.moving > 0, "{key}: {seen:?}");
        }
        assert_eq!(seen.dissipating > 0, seen.largest > 0.0, "{key}: {seen:?}");
        // Damage grows somewhere in every history set that has it.
        if key.contains("normal_damage: true") || key.contains("tangential_damage: true") {
            assert!(seen.dissipating > 0, "{key}: {seen:?}");
        }
    }
}

/// Runs `path` from the virgin state; returns the states and responses after each step and
/// the dissipation of each step.
fn run<E: Effects>(
    law: &GmaLaw<E>,
    path: &[(f64, f64)],
) -> (Vec<(PairState, PairResponse)>, Vec<f64>) {
    let mut st = PairState::VIRGIN;
    let (mut out, mut dissipated) = (Vec::new(), Vec::new());
    for &(u_eta, u_tau_sq) in path {
        let (new, r) = law.update(&st, u_eta, u_tau_sq).unwrap();
        dissipated.push(law.dissipation(&st, &new, u_eta, u_tau_sq));
        out.push((new, r));
        st = new;
    }
    (out, dissipated)
}

/// Checks that the backward-Euler sums `s1` (n steps) and `s2` (2n steps) of a monotonic
/// loading approach the closed form `w` from above (the force grows along the path) at first
/// order, and that Richardson's extrapolation `2 s2 − s1` removes the first-order term.
fn converges_from_above(what: &str, s1: f64, s2: f64, w: f64) {
    let (e1, e2, extrapolated) = ((s1 - w) / w, (s2 - w) / w, (2.0 * s2 - s1 - w) / w);
    eprintln!("{what}: relative errors {e1:.3e}, {e2:.3e}, extrapolated {extrapolated:.3e}");
    assert!(e1 > 0.0 && e2 > 0.0, "{what}: backward Euler overestimates: {e1:e}, {e2:e}");
    assert!((e2 / e1 - 0.5).abs() < 0.02, "{what}: first order: {}", e2 / e1);
    assert!(e2 < 5e-3, "{what}: {e2:e}");
    assert!(extrapolated.abs() < 1e-5, "{what}: {extrapolated:e}");
}

#[test]
fn monotonic_normal_damage_of_a_linear_spring_dissipates_w_d_eta() {
    // Duffing, the switch and plasticity off: k_η = k_c, B_η = B_c, and the D_η row is
    // ½ k_c u² = ½ k_c B_c² tan²(πD/2), so y = |u|/B_c. The dissipation ∫ ψ dD along a
    // monotonic loading is W_D^η(D) = ½ k_c B_c² [(2/π) y − D] (docs/model.md §3): the
    // backward-Euler sum approaches it from above, at first order in the step.
    type LinearDamage = EffectSet<false, false, true, false, false>;
    let p = Specimen::Toyoura.params();
    let law = GmaLaw::<LinearDamage>::new(p).unwrap();
    let u_end = -1.5 * p.b_c;
    let y = 1.5;
    let d = FRAC_2_PI * f64::atan(y);
    let w = 0.5 * p.k_c * p.b_c * p.b_c * (FRAC_2_PI * y - d);
    let total = |n: usize| {
        let path: Vec<_> = (1..=n).map(|i| (u_end * i as f64 / n as f64, 0.0)).collect();
        let (states, dissipated) = run(&law, &path);
        let last = states.last().unwrap().0;
        assert!((last.tan_d_eta - y).abs() <= 1e-12 * y, "y = {}", last.tan_d_eta);
        dissipated.iter().sum::<f64>()
    };
    converges_from_above("W_D^eta", total(400), total(800), w);
    // One step from the virgin state: ψ(u) D(u) exactly.
    let (_, one) = run(&law, &[(u_end, 0.0)]);
    let expected = 0.5 * p.k_c * u_end * u_end * d;
    assert!((one[0] - expected).abs() <= 1e-14 * expected, "{} vs {expected}", one[0]);
}

#[test]
fn monotonic_tangential_damage_dissipates_w_d_tau() {
    // Tangential damage alone, u_η = 0: without the switch B_τ = α₁ B_τ0 (its compression
    // value), κ = u_τ / B_τ, and ∫ ½ k_τ u_τ² dD_τ = W_D^τ(D_τ)
    // = ½ k_τ B_τ² [2 − exp(−κ)(2 + 2κ + κ²)] (docs/model.md §3).
    type Tangential = EffectSet<false, false, false, true, false>;
    let p = Specimen::Toyoura.params();
    let law = GmaLaw::<Tangential>::new(p).unwrap();
    let b_tau = p.alpha1 * p.b_tau0;
    let kappa: f64 = 2.0;
    let w = 0.5
        * p.k_tau
        * b_tau
        * b_tau
        * (2.0 - (-kappa).exp() * (2.0 + 2.0 * kappa + kappa * kappa));
    let total = |n: usize| {
        let path: Vec<_> =
            (1..=n).map(|i| (0.0, (kappa * b_tau * i as f64 / n as f64).powi(2))).collect();
        let (states, dissipated) = run(&law, &path);
        let last = states.last().unwrap().0;
        assert!((last.kappa_tau - kappa).abs() <= 1e-14, "κ = {}", last.kappa_tau);
        dissipated.iter().sum::<f64>()
    };
    converges_from_above("W_D^tau", total(400), total(800), w);
}

/// A loading, an unloading into tension and a reloading of a linear spring, with shear.
fn cycle(l: f64, n: usize) -> Vec<(f64, f64)> {
    let legs = [(0.0, -0.8), (-0.8, 0.05), (0.05, -1.0)];
    let mut path = Vec::with_capacity(3 * n);
    for (k, (a, b)) in legs.into_iter().enumerate() {
        for i in 1..=n {
            let s = i as f64 / n as f64;
            let progress = (k as f64 + s) / 3.0;
            path.push(((a + (b - a) * s) * l, (0.5 * l * progress).powi(2)));
        }
    }
    path
}

type LinearAll = EffectSet<false, false, true, true, true>;

/// The work `∫ N du_η + T du_τ` of `path` by the trapezoid rule, minus the final elastic and
/// hardening energies and the summed dissipation: the balance's residual.
fn balance(law: &GmaLaw<LinearAll>, path: &[(f64, f64)]) -> (f64, f64) {
    let (states, dissipated) = run(law, path);
    let (mut work, mut before) = (0.0, (0.0, 0.0, 0.0, 0.0));
    for (&(u_eta, u_tau_sq), (_, r)) in path.iter().zip(&states) {
        let u_tau = u_tau_sq.sqrt();
        let now = (u_eta, r.normal_force, u_tau, r.tangential_stiffness * u_tau);
        work += 0.5 * (before.1 + now.1) * (now.0 - before.0)
            + 0.5 * (before.3 + now.3) * (now.2 - before.2);
        before = now;
    }
    let (last, r) = states.last().unwrap();
    let stored = r.energy + law.hardening_energy(last);
    (work - stored - dissipated.iter().sum::<f64>(), work)
}

#[test]
fn the_energy_of_a_linear_spring_balances_with_its_dissipation() {
    // Without Duffing and the switch the force is ∂U/∂u, so work = Δ(U + (1 − D_η)² Q) +
    // Σ dissipation holds in the limit of small steps; backward Euler leaves a first-order
    // residual. The cycle moves D_η, λ_c, λ_t (in compression, on the unloading) and D_τ.
    let p = Specimen::Toyoura.params();
    let law = GmaLaw::<LinearAll>::new(p).unwrap();
    let (states, _) = run(&law, &cycle(p.l, 100));
    let last = states.last().unwrap().0;
    assert!(last.lambda_c > 0.0 && last.lambda_t > 0.0 && last.tan_d_eta > 0.0);
    assert!(last.kappa_tau > 0.0 && law.hardening_energy(&last) > 0.0);
    let (r1, work) = balance(&law, &cycle(p.l, 1000));
    let (r2, _) = balance(&law, &cycle(p.l, 2000));
    eprintln!("balance: residual {:.3e}, {:.3e} of the work", r1 / work, r2 / work);
    assert!(work > 0.0);
    assert!(r2.abs() / work < 1e-3, "residual {r2:e} of work {work:e}");
    assert!((r2 / r1 - 0.5).abs() < 0.05, "first order: {r1:e}, {r2:e}");
}

#[test]
fn counting_all_of_w_pl_as_dissipated_would_dissipate_a_negative_energy_in_unloading() {
    // docs/model.md §3: with Table 1 (σ_t = 0, σ_tc < 0) the tension yield force
    // (1 − D_η)² Φ_t is negative while λ_t < 0.249 λ_c, so λ_t grows under a compressive
    // force on the unloading, and ψ ΔD_η + ½ k_τ u_τ² ΔD_τ − N Δλ_c + N Δλ_t (every X_q Δq
    // with X_q = −∂U/∂q) is negative there. The split of docs/model.md §3 stays ≥ 0.
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).unwrap();
    let l = law.pair_length();
    let mut path: Vec<(f64, f64)> = (1..=100).map(|i| (-0.1 * l * i as f64 / 100.0, 0.0)).collect();
    path.extend((1..=400).map(|i| (-0.1 * l * (1.0 - i as f64 / 400.0), 0.0)));
    let mut st = PairState::VIRGIN;
    let mut negative = 0;
    for &(u_eta, u_tau_sq) in &path {
        let (new, r) = law.update(&st, u_eta, u_tau_sq).unwrap();
        let a = new.one_minus_d_eta;
        let psi = (r.energy - 0.5 * r.tangential_stiffness * u_tau_sq) / a;
        let p = law.params();
        let plain = psi * (new.d_eta() - st.d_eta())
            + 0.5 * p.k_tau * u_tau_sq * (new.d_tau() - st.d_tau())
            - r.normal_force * (new.lambda_c - st.lambda_c)
            + r.normal_force * (new.lambda_t - st.lambda_t);
        let d = law.dissipation(&st, &new, u_eta, u_tau_sq);
        assert!(d >= 0.0);
        if plain < -1e-9 * p.k_c * l * l {
            assert!(new.lambda_t > st.lambda_t && r.normal_force < 0.0, "{st:?} -> {new:?}");
            negative += 1;
        }
        st = new;
    }
    eprintln!("{negative} steps with a negative plain dissipation");
    assert!(negative > 10, "{negative} steps with a negative plain dissipation");
}
