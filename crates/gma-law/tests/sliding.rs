//! Tangential plasticity (`gma_law::Sliding`, docs/model.md §11): every update audited by the
//! transcription of §11 (`tests/transcription`, never the law's residuals), each regime
//! reached, the dissipation of every step non-negative, the closed form of a contact sliding
//! under constant compression, and the limit μ → ∞, which is the law without sliding.

use gma_law::{EffectSet, Effects, Full, GmaLaw, PairLaw, Params, Sliding, SlidingState, Specimen};

#[allow(dead_code)]
#[macro_use]
mod common;
use common::SplitMix64;

mod transcription;
use transcription::{Model, Slid, audit_sliding};

/// A seeded history of `(u_η, u_τ)` in units of `L`: compression and unloading into tension,
/// with a tangential displacement that wanders in the plane and reverses.
fn history(rng: &mut SplitMix64, l: f64, steps: usize, planar: bool) -> Vec<(f64, [f64; 2])> {
    let (mut u, mut t) = (0.0f64, [0.0f64; 2]);
    let mut out = Vec::with_capacity(steps);
    let mut left = 0;
    let mut step = (0.0, [0.0; 2]);
    while out.len() < steps {
        if left == 0 {
            left = 1 + (rng.uniform() * 8.0) as usize;
            let target = if rng.uniform() < 0.75 {
                -0.06 * rng.uniform() * l
            } else {
                0.01 * (rng.uniform() - 0.3) * l
            };
            let scale = 0.4 * l * rng.uniform();
            let mut t_target =
                [scale * (2.0 * rng.uniform() - 1.0), scale * (2.0 * rng.uniform() - 1.0)];
            if planar {
                t_target[1] = 0.0;
            }
            let k = left as f64;
            step = ((target - u) / k, [(t_target[0] - t[0]) / k, (t_target[1] - t[1]) / k]);
        }
        u += step.0;
        t = [t[0] + step.1[0], t[1] + step.1[1]];
        out.push((u, t));
        left -= 1;
    }
    out
}

#[derive(Debug, Default)]
struct Regimes {
    stick: usize,
    slip: usize,
    slip_with_damage: usize,
    slip_with_plasticity: usize,
    reversal: usize,
}

/// Runs seeded histories through the sliding law over `E`, audits every step and checks its
/// dissipation; returns the regimes reached.
fn audited_histories<E: Effects>(p: Params, planar: bool) -> Regimes {
    let law = Sliding::<E>::new(p).unwrap();
    let m = Model::new::<E>(p);
    let mut rng = SplitMix64(0xbb67_ae85_84ca_a73b);
    let mut regimes = Regimes::default();
    let cases: usize =
        std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(40);
    for _ in 0..cases {
        let mut st = SlidingState::VIRGIN;
        for (u_eta, u_tau) in history(&mut rng, p.l, 60, planar) {
            let q = u_tau[0] * u_tau[0] + u_tau[1] * u_tau[1];
            let (new, r) = law.update_sliding(&st, u_eta, q, u_tau).unwrap();
            let t = law.tangential_force(&new, &r, u_tau);
            let s: Slid = audit_sliding::<E>(&m, &st, &new, &r, t, u_eta, q, u_tau)
                .unwrap_or_else(|e| panic!("{e}"));
            let own = law.kkt_sliding(&st, &new, u_eta, q, u_tau).worst();
            assert!(own <= 1e-10, "the law's own audit: {own:e}");
            let d = law.dissipation_sliding(&st, &new, u_eta, u_tau);
            let scale = p.k_c * p.l * p.l;
            assert!(d >= -1e-14 * scale, "dissipation {d:e} < 0 at {u_eta:e}, {u_tau:?}");
            let n = s.normal;
            let damage = n.d_eta || n.d_tau;
            let plastic = n.lambda_c || n.lambda_t;
            regimes.stick += usize::from(!s.slipped && q > 0.0);
            regimes.slip += usize::from(s.slipped);
            regimes.slip_with_damage += usize::from(s.slipped && damage);
            regimes.slip_with_plasticity += usize::from(s.slipped && plastic);
            regimes.reversal += usize::from(s.reversed);
            st = new;
        }
    }
    regimes
}

fn friction(mu: f64, psi: f64) -> Params {
    let mut p = Specimen::Toyoura.params();
    p.mu = mu;
    p.psi = psi;
    p
}

#[test]
fn every_update_satisfies_the_transcribed_conditions_and_reaches_every_regime() {
    for (p, what) in [
        (friction(0.1, 0.0), "mu 0.1"),
        (friction(0.1, 0.05), "mu 0.1, dilatancy"),
        (Specimen::Toyoura.params(), "preset mu"),
    ] {
        for planar in [true, false] {
            let r = audited_histories::<Full>(p, planar);
            assert!(r.stick > 0 && r.slip > 0, "{what}: {r:?}");
            assert!(r.slip_with_damage > 0 && r.slip_with_plasticity > 0, "{what}: {r:?}");
            assert!(r.reversal > 0, "{what}: {r:?}");
        }
    }
    // Other effect sets below the slip: the linear spring, damage without plasticity and
    // plasticity without damage.
    let p = friction(0.1, 0.05);
    audited_histories::<EffectSet<false, false, false, false, false>>(p, false);
    audited_histories::<EffectSet<true, true, true, true, false>>(p, false);
    audited_histories::<EffectSet<true, true, false, false, true>>(p, false);
}

#[test]
fn a_contact_sliding_under_constant_compression_follows_the_closed_form() {
    // Linear springs (no Duffing, no switch, no damage, no plasticity): N = k_c u_el,
    // T = k_τ (u − s). Under u_η < 0 held and u growing along t₁, once sliding,
    // k_τ (u − s) = μ k_c (tan ψ s − u_η) + c, so s = (k_τ u + μ k_c u_η − c)/(k_τ + μ k_c tan ψ).
    type Linear = EffectSet<false, false, false, false, false>;
    for (psi, c_tau) in [(0.0, 0.0), (0.0, 0.002), (0.2, 0.0), (0.2, 0.001)] {
        let mut p = friction(0.3, psi);
        let l = p.l;
        p.c_tau = c_tau * p.k_c * l;
        let law = Sliding::<Linear>::new(p).unwrap();
        let u_eta = -0.01 * l;
        let mut st = SlidingState::VIRGIN;
        let mut slid = 0;
        for i in 1..=200 {
            let u = 1e-3 * l * i as f64;
            let (new, r) = law.update_sliding(&st, u_eta, u * u, [u, 0.0]).unwrap();
            let t = law.tangential_force(&new, &r, [u, 0.0])[0];
            let onset = (p.mu * p.k_c * -u_eta + p.c_tau) / p.k_tau;
            if u <= onset * (1.0 - 1e-9) {
                assert_eq!(new.slip, [0.0; 2], "stick below the onset");
                assert!((t - p.k_tau * u).abs() <= 1e-12 * p.k_c * l);
            } else if u > onset * (1.0 + 1e-9) {
                slid += 1;
                let s = (p.k_tau * u + p.mu * p.k_c * u_eta - p.c_tau)
                    / (p.k_tau + p.mu * p.k_c * p.psi);
                let bound = p.mu * p.k_c * (p.psi * s - u_eta) + p.c_tau;
                assert!((new.slip[0] - s).abs() <= 1e-12 * l, "s {:e} vs {s:e}", new.slip[0]);
                assert!((t - bound).abs() <= 1e-12 * p.k_c * l, "|T| {t:e} vs {bound:e}");
                // The normal opening grows by tan ψ per unit slip: u_el = u_η − tan ψ s.
                assert!((r.u_el - (u_eta - p.psi * s)).abs() <= 1e-14 * l);
                assert!((r.normal_force - p.k_c * r.u_el).abs() <= 1e-12 * p.k_c * l);
                assert!((new.slip_length - s).abs() <= 1e-12 * l);
            }
            st = new;
        }
        assert!(slid > 100, "psi {psi}: slid on {slid} steps");
    }
}

#[test]
fn an_infinite_friction_is_the_law_without_sliding() {
    // μ = 1e12 on compressed contacts (and c = 1e12 k_c L on every contact) sticks: every
    // result equals the law without sliding to 1e-12.
    let mut rng = SplitMix64(0x3c6e_f372_fe94_f82b);
    for (mu, c_tau) in [(1e12, 0.0), (1e12, 1e12)] {
        let mut p = Specimen::Toyoura.params();
        p.mu = mu;
        p.c_tau = c_tau * p.k_c * p.l;
        let sliding = Sliding::<Full>::new(p).unwrap();
        let plain = GmaLaw::<Full>::new(p).unwrap();
        let (force, energy) = (p.k_c * p.l, p.k_c * p.l * p.l);
        for _ in 0..20 {
            let (mut a, mut b) = (SlidingState::VIRGIN, gma_law::PairState::VIRGIN);
            let mut deepest = -1e-4 * p.l;
            for (u_eta, u_tau) in history(&mut rng, p.l, 60, false) {
                // Without cohesion only compressed contacts are held: load monotonically, so
                // that no contact unloads into tension.
                deepest = deepest.min(u_eta);
                let u_eta = if c_tau == 0.0 { deepest } else { u_eta };
                let q = u_tau[0] * u_tau[0] + u_tau[1] * u_tau[1];
                let (na, ra) = sliding.update_sliding(&a, u_eta, q, u_tau).unwrap();
                let (nb, rb) = plain.update(&b, u_eta, q).unwrap();
                assert_eq!(na.slip, [0.0; 2]);
                assert_eq!(na.pair, nb, "the normal law's state");
                assert!((ra.normal_force - rb.normal_force).abs() <= 1e-12 * force);
                assert!((ra.energy - rb.energy).abs() <= 1e-12 * energy.max(rb.energy));
                let t = sliding.tangential_force(&na, &ra, u_tau);
                let k = rb.tangential_stiffness;
                for i in 0..2 {
                    assert!((t[i] - k * u_tau[i]).abs() <= 1e-12 * force);
                }
                let (da, db) = (
                    sliding.dissipation_sliding(&a, &na, u_eta, u_tau),
                    plain.dissipation(&b, &nb, u_eta, q),
                );
                assert!((da - db).abs() <= 1e-12 * energy.max(db));
                (a, b) = (na, nb);
            }
        }
    }
}

#[test]
fn bad_friction_parameters_are_refused_naming_the_field() {
    for (name, value) in [("mu", -0.1), ("mu", f64::NAN), ("c_tau", -1.0), ("psi", -0.01)] {
        let mut p = Specimen::Toyoura.params();
        gma_law::Param::from_name(name).unwrap().set(&mut p, value);
        let e = Sliding::<Full>::new(p).unwrap_err().to_string();
        assert!(e.contains(name), "{e}");
    }
    // Dilatancy beyond the friction would dissipate a negative energy (docs/model.md §11.5).
    let e = Sliding::<Full>::new(friction(0.3, 0.31)).unwrap_err().to_string();
    assert!(e.contains("psi") && e.contains("mu"), "{e}");
}
