//! The orientation kernel: one per-direction update of the full law in each of its three
//! regimes (elastic, plastic-active, damage-and-plastic-active), in time per direction update.
//!
//! The inputs are the converged states and next displacements of directions along the
//! paper's oedometric path (load to `G = 0.1`, unload to `G = 0.02`, steps of 1e-4), with the
//! directions drawn by a seeded generator, so every run measures the same updates.
//!
//! With `GMA_CALLGRIND=1` the bench runs each batch once (`run_batch`, never inlined) instead
//! of timing it, for an instruction count that does not depend on the machine's load:
//! `GMA_CALLGRIND=1 valgrind --tool=callgrind --toggle-collect='*run_batch*' <bench binary>`,
//! divided by the batch size; `GMA_CALLGRIND=<regime>` (`elastic`, `plastic`,
//! `damage_plastic`) runs that regime alone.
//!
//! Both modes measure the compiled copy of the update the process chooses
//! (`gma_law::kernel_path`: AVX2 + FMA where the processor has it); `GMA_PORTABLE=1` measures
//! the portable one. The copy is printed first.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group};
use gma_law::{Full, GmaLaw, PairLaw, PairState, Specimen};

/// Updates per regime in one measured batch.
const BATCH: usize = 512;

/// One recorded update: the converged state and the displacements of the next step.
#[derive(Debug, Clone, Copy)]
struct Sample {
    old: PairState,
    u_eta: f64,
    u_tau_sq: f64,
}

/// What an update did to the internal variables.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Regime {
    /// No variable moved.
    Elastic,
    /// A plastic variable moved, damage did not.
    Plastic,
    /// Normal damage and a plastic variable moved.
    DamagePlastic,
    /// Anything else (damage alone, tangential damage alone): not benchmarked.
    Other,
}

fn regime(old: &PairState, new: &PairState) -> Regime {
    let damage = new.tan_d_eta != old.tan_d_eta;
    let plastic = new.lambda_c != old.lambda_c || new.lambda_t != old.lambda_t;
    let tangential = new.kappa_tau != old.kappa_tau;
    match (damage, plastic, tangential) {
        (false, false, false) => Regime::Elastic,
        (false, true, _) => Regime::Plastic,
        (true, true, _) => Regime::DamagePlastic,
        _ => Regime::Other,
    }
}

/// A xorshift64* generator: a fixed seed gives the same directions on every machine.
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The oedometric path of vertical strain `G` (load to 0.1, unload to 0.02).
fn path() -> Vec<f64> {
    let load = (0..=1000).map(|i| 1e-4 * i as f64);
    let unload = (1..=800).map(|i| 0.1 - 1e-4 * i as f64);
    load.chain(unload).collect()
}

/// `BATCH` samples of `want`, from directions drawn uniformly on `[0, π/2]`, taking every
/// seventh qualifying step of each direction so the batch spans the whole path.
fn samples(law: &GmaLaw<Full>, want: Regime) -> Vec<Sample> {
    let l = law.pair_length();
    let strains = path();
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut out = Vec::with_capacity(BATCH);
    while out.len() < BATCH {
        let theta = std::f64::consts::FRAC_PI_2 * rng.uniform();
        let (s, c) = theta.sin_cos();
        let mut st = PairState::VIRGIN;
        let mut seen = 0;
        for &g in &strains[1..] {
            // G22 = −G: u_η = L G22 sin²θ, u_τ² = 4L² G22² sin²θ cos²θ.
            let u_eta = -l * g * s * s;
            let u_tau_sq = 4.0 * l * l * g * g * s * s * c * c;
            let (new, _) = law.update(&st, u_eta, u_tau_sq).expect("the paper's path converges");
            if regime(&st, &new) == want {
                if seen % 7 == 0 && out.len() < BATCH {
                    out.push(Sample { old: st, u_eta, u_tau_sq });
                }
                seen += 1;
            }
            st = new;
        }
    }
    out
}

/// The regimes measured, by name.
const REGIMES: [(&str, Regime); 3] = [
    ("elastic", Regime::Elastic),
    ("plastic", Regime::Plastic),
    ("damage_plastic", Regime::DamagePlastic),
];

/// The batch of `want`, checked to fall in its regime when replayed.
fn checked_batch(law: &GmaLaw<Full>, name: &str, want: Regime) -> Vec<Sample> {
    let batch = samples(law, want);
    for s in &batch {
        let (new, _) = law.update(&s.old, s.u_eta, s.u_tau_sq).expect("replay converges");
        assert_eq!(regime(&s.old, &new), want, "{name}: {s:?}");
    }
    batch
}

/// One pass over a batch: what is timed, and what callgrind counts.
#[inline(never)]
fn run_batch(law: &GmaLaw<Full>, batch: &[Sample]) -> f64 {
    let mut sum = 0.0;
    for s in batch {
        let (_, r) = law.update(black_box(&s.old), s.u_eta, s.u_tau_sq).unwrap();
        sum += r.normal_force;
    }
    sum
}

/// One pass over a batch in pairs of updates ([`PairLaw::update_pair`]), as the homogenizer
/// runs them.
#[inline(never)]
fn run_batch_pairs(law: &GmaLaw<Full>, batch: &[Sample]) -> f64 {
    let mut sum = 0.0;
    let mut new = [PairState::VIRGIN; 2];
    for p in batch.chunks_exact(2) {
        let [n0, n1] = &mut new;
        let [r0, r1] = law
            .update_pair(
                black_box([&p[0].old, &p[1].old]),
                [p[0].u_eta, p[1].u_eta],
                [p[0].u_tau_sq, p[1].u_tau_sq],
                [n0, n1],
            )
            .unwrap();
        sum += r0.normal_force + r1.normal_force;
    }
    black_box(&new);
    sum
}

fn kernel(c: &mut Criterion) {
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).expect("Table 1 is valid");
    let mut group = c.benchmark_group("kernel");
    group
        .sample_size(40)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .throughput(Throughput::Elements(BATCH as u64));
    for (name, want) in REGIMES {
        let batch = checked_batch(&law, name, want);
        group.bench_function(name, |b| b.iter(|| black_box(run_batch(&law, &batch))));
        group.bench_function(format!("{name}_pairs"), |b| {
            b.iter(|| black_box(run_batch_pairs(&law, &batch)))
        });
    }
    group.finish();
}

criterion_group!(benches, kernel);

fn main() {
    eprintln!("kernel path: {}", gma_law::kernel_path().name());
    if let Some(which) = std::env::var_os("GMA_CALLGRIND") {
        let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).expect("Table 1 is valid");
        let which = which.to_str().unwrap_or("").to_owned();
        for (name, want) in REGIMES.into_iter().filter(|(n, _)| which == "1" || which == *n) {
            let batch = checked_batch(&law, name, want);
            if std::env::var_os("GMA_CALLGRIND_PAIRS").is_some() {
                let sum = run_batch_pairs(&law, &batch);
                println!("{name} in pairs: {} updates, sum {sum:e}", batch.len());
            } else {
                println!("{name}: {} updates, sum {:e}", batch.len(), run_batch(&law, &batch));
            }
        }
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
