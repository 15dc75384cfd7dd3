//! The law against its frozen reference, step by step on the seeded histories of
//! `tests/bits.rs` (every effect set, every parameter case): from the law's own converged
//! state, both updates must succeed or fail together and agree to the solver tolerance, and
//! the law's update must satisfy every KKT condition to 1e-10 (`GmaLaw::kkt`).
//!
//! Each step starts both laws from the same state (the law's), so a difference is the
//! difference of one update and does not compound along the history. The law may solve a step
//! that the reference could not within a small iteration cap (its start is closer to the
//! solution); such a step must satisfy every KKT condition. The converse fails the test. The worst differences
//! are printed (`cargo test --release -p gma-law reference -- --nocapture`).

#[path = "../../tests/common/mod.rs"]
mod common;

use common::{cases, histories};

use super::GmaLaw as Reference;
use crate::law::TOL;
use crate::{ConsistentTangent, EffectSet, Effects, GmaLaw, PairLaw, PairState, Params};

/// The largest difference of one update of the law from the reference's, each over its scale.
#[derive(Debug, Default, Clone, Copy)]
struct Worst {
    /// `|ΔD_η|`.
    d_eta: f64,
    /// `|Δy|` over what the damage residual's tolerance determines, `TOL E / |∂R/∂y| + 1e-12 y`.
    d_eta_in_tol: f64,
    /// `|Δ(1 − D_η)| / (1 − D_η)`.
    one_minus_d_eta: f64,
    /// `|Δλ| / L`, the larger of `λ_c` and `λ_t`.
    lambda: f64,
    /// `|Δλ| / λ`, where `λ > 1e-9 L`.
    lambda_rel: f64,
    /// `|Δκ| / max(κ, 1)`, `|Δ(1 − D_τ)| / (1 − D_τ)`.
    tau: f64,
    /// `|ΔN| / (k_c L)`.
    force: f64,
    /// `|ΔU| / (k_c L²)`.
    energy: f64,
    /// `|Δ(∂N/∂u_η)| / k_c` of the consistent tangents at the two states.
    tangent: f64,
    /// The largest KKT violation of the law's updates.
    kkt: f64,
    /// Updates compared, those whose state and response are the reference's to the bit, and
    /// the steps where both failed.
    compared: usize,
    identical: usize,
    /// Steps the law solved where the reference failed (at a small iteration cap).
    rescued: usize,
    failed_both: usize,
}

impl Worst {
    fn merge(&mut self, o: &Worst) {
        self.d_eta = self.d_eta.max(o.d_eta);
        self.d_eta_in_tol = self.d_eta_in_tol.max(o.d_eta_in_tol);
        self.one_minus_d_eta = self.one_minus_d_eta.max(o.one_minus_d_eta);
        self.lambda = self.lambda.max(o.lambda);
        self.lambda_rel = self.lambda_rel.max(o.lambda_rel);
        self.tau = self.tau.max(o.tau);
        self.force = self.force.max(o.force);
        self.energy = self.energy.max(o.energy);
        self.tangent = self.tangent.max(o.tangent);
        self.kkt = self.kkt.max(o.kkt);
        self.compared += o.compared;
        self.identical += o.identical;
        self.rescued += o.rescued;
        self.failed_both += o.failed_both;
    }
}

fn rel(a: f64, b: f64, scale: f64) -> f64 {
    (a - b).abs() / scale
}

fn compare_case<E: Effects>(name: &str, p: Params, max_iterations: usize) -> Worst {
    let law = GmaLaw::<E>::new(p).unwrap().with_max_iterations(max_iterations);
    let reference = Reference::<E>::new(p).unwrap().with_max_iterations(max_iterations);
    let (l, fs, es) = (p.l, p.k_c * p.l, p.k_c * p.l * p.l);
    let mut w = Worst::default();
    for history in histories(l) {
        let mut st = PairState::VIRGIN;
        for (u_eta, u_tau_sq) in history {
            let new = law.update(&st, u_eta, u_tau_sq);
            let old = reference.update(&st, u_eta, u_tau_sq);
            let ((new, r), (old, q)) = match (new, old) {
                (Ok(new), Ok(old)) => (new, old),
                (Err(_), Err(_)) => {
                    w.failed_both += 1;
                    continue;
                }
                // A start closer to the solution may converge within an iteration cap that the
                // reference's did not: accepted if it satisfies every KKT condition.
                (Ok((new, _)), Err(_)) => {
                    let kkt = law.kkt(&st, &new, u_eta, u_tau_sq).worst();
                    assert!(kkt <= 1e-10, "{name}: KKT violation {kkt:e} in {new:?}");
                    w.rescued += 1;
                    st = new;
                    continue;
                }
                (new, old) => panic!(
                    "{name} {:?}: from {st:?} at ({u_eta:e}, {u_tau_sq:e}) the law gave {new:?}, \
                     the reference {old:?}",
                    E::flags()
                ),
            };
            let at =
                || format!("{name} {:?}: from {st:?} at ({u_eta:e}, {u_tau_sq:e})", E::flags());
            let bits = |s: &PairState, r: &crate::PairResponse| {
                [s.tan_d_eta, s.one_minus_d_eta, s.kappa_tau, s.one_minus_d_tau, s.lambda_t]
                    .into_iter()
                    .chain([s.lambda_c, r.normal_force, r.tangential_stiffness, r.energy, r.u_el])
                    .map(f64::to_bits)
                    .collect::<Vec<_>>()
            };
            w.identical += usize::from(bits(&new, &r) == bits(&old, &q));
            // Both damages solve their residual to TOL of its scale E = k_c L², so they can
            // differ by about TOL E / |∂R/∂y| (large where the residual is flat in y, as at small
            // damage): the difference is measured in units of that, plus 1e-12 of y.
            let n = law.normal_at(u_eta, old.lambda_t, old.lambda_c);
            let (_, slope) = law.damage_residual(old.tan_d_eta, old.one_minus_d_eta, &n);
            let dy_tol = TOL * es / slope.abs() + 1e-12 * old.tan_d_eta;
            let dy = (new.tan_d_eta - old.tan_d_eta).abs();
            if dy > 0.0 {
                w.d_eta_in_tol = w.d_eta_in_tol.max(dy / dy_tol);
            }
            w.d_eta = w.d_eta.max((new.d_eta() - old.d_eta()).abs());
            w.one_minus_d_eta = w.one_minus_d_eta.max(rel(
                new.one_minus_d_eta,
                old.one_minus_d_eta,
                old.one_minus_d_eta,
            ));
            for (a, b) in [(new.lambda_c, old.lambda_c), (new.lambda_t, old.lambda_t)] {
                w.lambda = w.lambda.max(rel(a, b, l));
                if b > 1e-9 * l {
                    w.lambda_rel = w.lambda_rel.max(rel(a, b, b));
                }
            }
            w.tau = w.tau.max(rel(new.kappa_tau, old.kappa_tau, old.kappa_tau.max(1.0))).max(rel(
                new.one_minus_d_tau,
                old.one_minus_d_tau,
                old.one_minus_d_tau,
            ));
            w.force = w.force.max(rel(r.normal_force, q.normal_force, fs));
            w.energy = w.energy.max(rel(r.energy, q.energy, es));
            let (tn, to) =
                (law.tangent(&st, &new, u_eta, u_tau_sq), law.tangent(&st, &old, u_eta, u_tau_sq));
            w.tangent = w.tangent.max(rel(tn.dn_du_eta, to.dn_du_eta, p.k_c));
            let kkt = law.kkt(&st, &new, u_eta, u_tau_sq).worst();
            assert!(kkt <= 1e-10, "{}: KKT violation {kkt:e} in {new:?}", at());
            w.kkt = w.kkt.max(kkt);
            w.compared += 1;
            st = new;
        }
    }
    w
}

fn compare_all_params<E: Effects>(out: &mut Vec<(String, Worst)>) {
    for (name, p, max_iterations) in cases() {
        out.push((format!("{:?} {name}", E::flags()), compare_case::<E>(name, p, max_iterations)));
    }
}

/// Calls `$run::<EffectSet<…>>(&mut $out)` for each of the 32 effect sets.
macro_rules! every_effect_set {
    ($run:ident, $out:ident; $($bits:literal),*; ) => {
        $run::<EffectSet<$($bits),*>>(&mut $out)
    };
    ($run:ident, $out:ident; $($bits:literal),*; _ $($rest:tt)*) => {
        every_effect_set!($run, $out; $($bits,)* false; $($rest)*);
        every_effect_set!($run, $out; $($bits,)* true; $($rest)*);
    };
}

#[test]
fn the_law_agrees_with_its_reference_on_the_seeded_histories() {
    let mut rows = Vec::new();
    every_effect_set!(compare_all_params, rows; ; _ _ _ _ _);
    let mut worst = Worst::default();
    for (_, w) in &rows {
        worst.merge(w);
    }
    println!("worst differences from the reference over {} updates: {worst:#?}", worst.compared);
    let steps = worst.compared + worst.failed_both + worst.rescued;
    assert_eq!(steps, rows.len() * common::HISTORIES * common::STEPS);
    // States to 1e-12 of their scale (λ over L, κ over max(κ, 1)), damage to what the tolerance
    // of its residual determines (four times TOL E / |∂R/∂y|: both solutions are within TOL on
    // either side of the root, and the slope is that at fixed plastic variables).
    assert!(worst.d_eta_in_tol <= 4.0, "{worst:?}");
    assert!(worst.lambda <= 1e-12 && worst.tau <= 1e-12, "{worst:?}");
    assert!(worst.force <= 1e-12 && worst.energy <= 1e-12, "{worst:?}");
}
