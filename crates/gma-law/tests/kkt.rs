//! An independent KKT check: the KKT table of docs/model.md §3 and the formulas of §2
//! transcribed here from the document, auditing updates of the law in every regime.
//!
//! Nothing here calls the law's residuals, thresholds or coefficients (nor `GmaLaw::kkt`,
//! which evaluates them): `f`, `ψ`, `Φ`, `k_η`, `k_ηη`, `B_η`, `B_τ` are written again below,
//! so a sign error in the law's thresholds would be seen here even though every solve drives
//! the law's own residuals to zero. Only the update's public outputs are used.

use std::f64::consts::{FRAC_2_PI, PI};

use gma_law::{
    EffectFlags, EffectSet, Effects, Full, GmaLaw, PairLaw, PairResponse, PairState, Params,
    Specimen,
};

/// The tolerance of docs/model.md §3: 1e-10 of the scales `k_c L` (forces) and `k_c L²`
/// (energies); plastic increments are compared over `L`, damage as is.
const TOL: f64 = 1e-10;

/// docs/model.md §2–3 for one set of parameters and the two effects that change its formulas
/// when switched off (`Effects::TENSION_COMPRESSION`: the compression values everywhere;
/// `Effects::DUFFING`: `k_ηη = 0`).
struct Model {
    p: Params,
    duffing: bool,
    switch: bool,
}

impl Model {
    fn new<E: Effects>(p: Params) -> Self {
        let flags = E::flags();
        Self { p, duffing: flags.duffing, switch: flags.tension_compression }
    }

    /// `H(u) = ½ + (1/π) arctan(u/α)`; zero (compression) without the switch.
    fn h(&self, u: f64) -> f64 {
        if self.switch { 0.5 + (u / self.p.alpha).atan() / PI } else { 0.0 }
    }

    /// Eqn. 21.
    fn k_eta(&self, u: f64) -> f64 {
        self.p.k_c + (self.p.k_t - self.p.k_c) * self.h(u)
    }

    /// Eqn. 22.
    fn k_eta_eta(&self, u: f64) -> f64 {
        if self.duffing { self.p.k_nn * self.k_eta(u) / (self.p.l * self.p.l) } else { 0.0 }
    }

    /// Eqn. 35.
    fn b_eta(&self, u: f64) -> f64 {
        self.p.b_c + (self.p.b_t - self.p.b_c) * self.h(u)
    }

    /// Eqn. 36.
    fn b_tau(&self, u: f64) -> f64 {
        self.p.b_tau0 * (self.p.alpha1 + (1.0 - self.p.alpha1) * self.h(u))
    }

    /// `f(u) = k_η u + k_ηη u³` with the coefficients frozen at `u`.
    fn f(&self, u: f64) -> f64 {
        self.k_eta(u) * u + self.k_eta_eta(u) * u.powi(3)
    }

    /// `ψ(u) = ½ k_η u² + ¼ k_ηη u⁴`.
    fn psi(&self, u: f64) -> f64 {
        0.5 * self.k_eta(u) * u * u + 0.25 * self.k_eta_eta(u) * u.powi(4)
    }

    /// `Φ = σ_t λ_t + σ_c λ_c + σ_tt λ_t² + σ_cc λ_c² + σ_tc λ_t λ_c`.
    fn phi_potential(&self, lt: f64, lc: f64) -> f64 {
        let p = &self.p;
        p.sigma_t * lt
            + p.sigma_c * lc
            + p.sigma_tt * lt * lt
            + p.sigma_cc * lc * lc
            + p.sigma_tc * lt * lc
    }

    /// The row `λ_c` (Eqn. 52).
    fn phi_c(&self, u_el: f64, one_minus_d: f64, lt: f64, lc: f64) -> f64 {
        let p = &self.p;
        -self.f(u_el) - one_minus_d * (p.sigma_c + 2.0 * p.sigma_cc * lc + p.sigma_tc * lt)
    }

    /// The row `λ_t` (Eqn. 51).
    fn phi_t(&self, u_el: f64, one_minus_d: f64, lt: f64, lc: f64) -> f64 {
        let p = &self.p;
        self.f(u_el) - one_minus_d * (p.sigma_t + 2.0 * p.sigma_tt * lt + p.sigma_tc * lc)
    }

    /// The row `D_η` (Eqn. 49), with `y = tan(πD_η/2)`.
    fn phi_d(&self, u_el: f64, one_minus_d: f64, y: f64, lt: f64, lc: f64) -> f64 {
        let b = self.b_eta(u_el);
        self.psi(u_el) + 2.0 * one_minus_d * self.phi_potential(lt, lc)
            - 0.5 * self.k_eta(u_el) * b * b * y * y
    }
}

/// `D_η` and `1 − D_η` from the stored `y = tan(πD_η/2)`.
fn d_eta(y: f64) -> (f64, f64) {
    let d = FRAC_2_PI * y.atan();
    (d, 1.0 - d)
}

/// Which variables grew over a step.
#[derive(Debug, Clone, Copy, Default)]
struct Grew {
    lambda_c: bool,
    lambda_t: bool,
    d_eta: bool,
    d_tau: bool,
}

impl Grew {
    fn none(&self) -> bool {
        !(self.lambda_c || self.lambda_t || self.d_eta || self.d_tau)
    }
}

/// Checks one complementarity triple `φ ≤ 0, Δ ≥ 0, φ·Δ = 0` in its strong form: a variable
/// that moved has `φ = 0` (to the tolerance), one that did not has `φ ≤ 0`.
fn complementarity(what: &str, phi: f64, delta: f64, at: &str) {
    assert!(delta >= 0.0, "{what}: Δ = {delta:e} < 0 at {at}");
    assert!(phi <= TOL, "{what}: φ = {phi:e} > 0 at {at}");
    if delta > 0.0 {
        assert!(phi.abs() <= TOL, "{what}: moved by {delta:e} with φ = {phi:e} ≠ 0 at {at}");
    }
    assert!((phi * delta).abs() <= TOL, "{what}: φ·Δ = {:e} at {at}", phi * delta);
}

/// Audits the update `old → new` at `(u_η, u_τ²)` with response `r` against the transcribed
/// table, and returns which variables grew.
fn audit<E: Effects>(
    m: &Model,
    old: &PairState,
    new: &PairState,
    r: &PairResponse,
    u_eta: f64,
    u_tau_sq: f64,
) -> Grew {
    let p = &m.p;
    let (force, energy) = (p.k_c * p.l, p.k_c * p.l * p.l);
    let at = format!("u_eta = {u_eta:e}, u_tau^2 = {u_tau_sq:e}, {old:?} -> {new:?}");
    let (lt, lc) = (new.lambda_t, new.lambda_c);
    let u_el = u_eta - (lt - lc);
    let y = new.tan_d_eta;
    let (d_new, a) = d_eta(y);
    let (d_old, _) = d_eta(old.tan_d_eta);
    assert!((new.one_minus_d_eta - a).abs() <= 1e-15, "stored 1 − D_η at {at}");

    let delta_c = (lc - old.lambda_c) / p.l;
    let delta_t = (lt - old.lambda_t) / p.l;
    if E::PLASTICITY {
        complementarity("lambda_c", m.phi_c(u_el, a, lt, lc) / force, delta_c, &at);
        complementarity("lambda_t", m.phi_t(u_el, a, lt, lc) / force, delta_t, &at);
    } else {
        assert_eq!((lt, lc), (0.0, 0.0), "plasticity is off at {at}");
    }
    let delta_d = d_new - d_old;
    if E::NORMAL_DAMAGE {
        // cos²(πD/2) φ_D: the equivalent threshold of §3 (same sign, same zero), bounded as
        // D → 1; cos²(πD/2) = 1/(1 + tan²(πD/2)).
        let weighted = m.phi_d(u_el, a, y, lt, lc) / (1.0 + y * y) / energy;
        complementarity("d_eta", weighted, delta_d, &at);
    } else {
        assert_eq!(y, 0.0, "normal damage is off at {at}");
    }
    // D_τ = max(D_τ,old, 1 − exp(−u_τ / B_τ(u_el))), stored as κ with D_τ = 1 − exp(−κ).
    let d_tau = |kappa: f64| -(-kappa).exp_m1();
    let (d_tau_old, d_tau_new) = (d_tau(old.kappa_tau), d_tau(new.kappa_tau));
    if E::TANGENTIAL_DAMAGE {
        let expected = d_tau_old.max(1.0 - (-u_tau_sq.sqrt() / m.b_tau(u_el)).exp());
        assert!((d_tau_new - expected).abs() <= TOL, "d_tau {d_tau_new} vs {expected} at {at}");
        let stored = new.one_minus_d_tau;
        assert!((stored - (-new.kappa_tau).exp()).abs() <= 1e-15 * stored, "1 − D_τ at {at}");
    } else {
        assert_eq!(new.kappa_tau, 0.0, "tangential damage is off at {at}");
    }

    // The response: N = (1 − D_η) f(u_el), (1 − D_τ) k_τ and U of Eqn. 20.
    let kt = (1.0 - d_tau_new) * p.k_tau;
    let u = a * m.psi(u_el) + 0.5 * kt * u_tau_sq;
    assert!((r.u_el - u_el).abs() <= 1e-15 * p.l, "u_el at {at}");
    assert!((r.normal_force - a * m.f(u_el)).abs() <= 1e-12 * force, "N at {at}");
    assert!((r.tangential_stiffness - kt).abs() <= 1e-12 * p.k_tau, "k_tau at {at}");
    assert!((r.energy - u).abs() <= 1e-12 * energy, "U at {at}");

    Grew {
        lambda_c: delta_c > 0.0,
        lambda_t: delta_t > 0.0,
        d_eta: delta_d > 0.0,
        d_tau: d_tau_new > d_tau_old,
    }
}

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
        grew.push((audit::<E>(&m, &st, &new, &r, u_eta, u_tau_sq), r));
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

/// A splitmix64 generator for the random histories.
struct SplitMix64(u64);

impl SplitMix64 {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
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
