//! The seeded histories and the laws of `tests/bits.rs`, shared with the other integration
//! tests that run them.

use gma_law::{DEFAULT_MAX_ITERATIONS, PairResponse, PairState, Params, Specimen};

/// Calls `$run::<EffectSet<…>>(&mut $out)` for each of the 32 effect sets (`EffectSet` must be
/// in scope where it is called; `#[macro_use] mod common;`).
#[allow(unused_macros)]
macro_rules! every_effect_set {
    ($run:ident, $out:ident; $($bits:literal),*; ) => {
        $run::<EffectSet<$($bits),*>>(&mut $out)
    };
    ($run:ident, $out:ident; $($bits:literal),*; _ $($rest:tt)*) => {
        every_effect_set!($run, $out; $($bits,)* false; $($rest)*);
        every_effect_set!($run, $out; $($bits,)* true; $($rest)*);
    };
}

/// Histories per case, and steps per history: 8000 steps in all.
pub const HISTORIES: usize = 100;
pub const STEPS: usize = 80;

/// The splitmix64 generator: a fixed seed gives the same histories everywhere.
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform on `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// One law of the cases: a name, its parameters and its iteration cap.
pub type Case = (&'static str, Params, usize);

/// The laws: the three specimens; Toyoura with a coupling strong enough that both plastic
/// variables can be active together (`σ_tc < −2σ_tt`, still convex); and Toyoura with so few
/// iterations per solve that the coupled Newton iteration gives up and its bracketed
/// safeguard runs (or the step fails, which is a result too).
pub fn cases() -> Vec<Case> {
    let mut cases: Vec<Case> =
        Specimen::ALL.iter().map(|s| (s.name(), s.params(), DEFAULT_MAX_ITERATIONS)).collect();
    let mut strong = Specimen::Toyoura.params();
    strong.sigma_tc = -1.8 * (strong.sigma_tt * strong.sigma_cc).sqrt();
    cases.push(("toyoura_strong_coupling", strong, DEFAULT_MAX_ITERATIONS));
    cases.push(("toyoura_4_iterations", Specimen::Toyoura.params(), 4));
    cases
}

/// One step of a history: `(u_η, u_τ²)`.
pub type Step = (f64, f64);

/// Seeded histories of loading, unloading, tension and shear, in units of `L`, of two kinds
/// (half each), with `u_τ²` zero a quarter of the time and otherwise drawn up to `(0.03 L)²`:
///
/// - *segments* that move `u_η` in 1 to 12 equal steps to a random target, alternately a
///   compression in `[−0.1 L, 0]` (beyond the history's largest so far or not) and an
///   unloading to `[−0.04 L, 0.03 L]` (into tension a third of the time);
/// - a *random walk* of `u_η` in `[−0.1 L, 0.03 L]` mixing small steps, large loading steps
///   and large steps towards tension, which keeps reloading a yielded contact from tension
///   (where strong coupling activates both plastic variables).
pub fn histories(l: f64) -> Vec<Vec<Step>> {
    let mut rng = SplitMix64(0x6a09_e667_f3bc_c908);
    let shear = |rng: &mut SplitMix64| {
        let s = rng.uniform();
        if s < 0.25 { 0.0 } else { (0.03 * l * s).powi(2) }
    };
    (0..HISTORIES)
        .map(|h| {
            let mut steps = Vec::with_capacity(STEPS);
            let (mut u, mut loading) = (0.0f64, true);
            while steps.len() < STEPS {
                if h % 2 == 0 {
                    let target =
                        if loading { -0.1 * rng.uniform() } else { 0.07 * rng.uniform() - 0.04 };
                    let n = 1 + (12.0 * rng.uniform()) as usize;
                    for i in 1..=n.min(STEPS - steps.len()) {
                        let u_i = u + (target * l - u) * i as f64 / n as f64;
                        steps.push((u_i, shear(&mut rng)));
                    }
                    (u, loading) = (target * l, !loading);
                } else {
                    let (kind, r) = (rng.uniform(), rng.uniform());
                    let du = if kind < 0.4 {
                        1e-3 * (2.0 * r - 1.0)
                    } else if kind < 0.8 {
                        0.02 * (r - 0.65)
                    } else {
                        0.015 * r
                    };
                    u = (u + du * l).clamp(-0.1 * l, 0.03 * l);
                    steps.push((u, shear(&mut rng)));
                }
            }
            steps
        })
        .collect()
}

/// Every number of a state and a response, as bits.
#[allow(dead_code)]
pub fn update_bits(s: &PairState, r: &PairResponse) -> [u64; 10] {
    [
        s.tan_d_eta,
        s.one_minus_d_eta,
        s.kappa_tau,
        s.one_minus_d_tau,
        s.lambda_t,
        s.lambda_c,
        r.normal_force,
        r.tangential_stiffness,
        r.energy,
        r.u_el,
    ]
    .map(f64::to_bits)
}
