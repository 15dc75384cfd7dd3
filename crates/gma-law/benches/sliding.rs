//! The cost of tangential plasticity per direction update (docs/model.md §11): the same
//! updates — the states and next displacements of directions along a sheared oedometric path
//! (G22 = −g, G12 = 0.6 g, g to 0.02 in steps of 1e-4, then back to 0.01) — by the law
//! without sliding (`GmaLaw<Full>`, at the same normal states) and with it (`Sliding<Full>`,
//! the preset's μ), sticking and slipping, without and with dilatancy (tan ψ = 0.1).
//!
//! With `GMA_CALLGRIND=1` each batch runs once (`run_*`, never inlined) instead of being
//! timed, for instruction counts: `GMA_CALLGRIND=1 valgrind --tool=callgrind
//! --toggle-collect='*run_*' <bench binary>`, each function's count divided by the batch
//! size; `GMA_CALLGRIND=<law>_<regime>` (`psi0_stick`, `psi0_slip`, `psi0.1_stick`,
//! `psi0.1_slip`) runs that batch alone.
//!
//! Both modes measure the compiled copy of the update the process chooses
//! (`gma_law::kernel_path`); `GMA_PORTABLE=1` measures the portable one.

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group};
use gma_law::{Full, GmaLaw, PairLaw, Sliding, SlidingState, Specimen};

/// Updates per batch.
const BATCH: usize = 512;

#[derive(Debug, Clone, Copy)]
struct Sample {
    old: SlidingState,
    u_eta: f64,
    u_tau_sq: f64,
    u_tau: [f64; 2],
}

/// `BATCH` updates that stick (`slip = false`) or slip, every third qualifying step of
/// directions spread over [0, π).
fn samples(law: &Sliding<Full>, slip: bool) -> Vec<Sample> {
    let l = law.pair_length();
    let load = (1..=200).map(|i| 1e-4 * i as f64);
    let strains: Vec<f64> = load.chain((1..=100).map(|i| 0.02 - 1e-4 * i as f64)).collect();
    let mut out = Vec::with_capacity(BATCH);
    let mut k = 0;
    while out.len() < BATCH {
        let theta = std::f64::consts::PI * ((k * 37) % 180) as f64 / 180.0 + 0.01;
        k += 1;
        let (s, c) = theta.sin_cos();
        let mut st = SlidingState::VIRGIN;
        for (i, &g) in strains.iter().enumerate() {
            let (g22, g12) = (-g, 0.6 * g);
            // Gc = (g12 s, g12 c + g22 s); u_η = L c·Gc, u_τ = 2L c⊥·Gc, c⊥ = (−s, c).
            let gc = [g12 * s, g12 * c + g22 * s];
            let u_eta = l * (c * gc[0] + s * gc[1]);
            let u = 2.0 * l * (-s * gc[0] + c * gc[1]);
            let (new, _) = law.update_sliding(&st, u_eta, u * u, [u, 0.0]).unwrap();
            let slipped = new.slip_length > st.slip_length;
            if slipped == slip && i % 3 == 0 && out.len() < BATCH && u != 0.0 {
                out.push(Sample { old: st, u_eta, u_tau_sq: u * u, u_tau: [u, 0.0] });
            }
            st = new;
        }
    }
    out
}

#[inline(never)]
fn run_plain(law: &GmaLaw<Full>, batch: &[Sample]) -> f64 {
    let mut sum = 0.0;
    for s in batch {
        let eta = s.u_eta - law.params().psi * s.old.slip_length;
        sum += law.update(black_box(&s.old.pair), eta, s.u_tau_sq).unwrap().1.normal_force;
    }
    sum
}

#[inline(never)]
fn run_sliding(law: &Sliding<Full>, batch: &[Sample]) -> f64 {
    let mut sum = 0.0;
    for s in batch {
        let (_, r) = law.update_sliding(black_box(&s.old), s.u_eta, s.u_tau_sq, s.u_tau).unwrap();
        sum += r.normal_force;
    }
    sum
}

fn laws() -> Vec<(&'static str, Sliding<Full>)> {
    let p = Specimen::Toyoura.params();
    let mut dilatant = p;
    dilatant.psi = 0.1;
    vec![("psi0", Sliding::new(p).unwrap()), ("psi0.1", Sliding::new(dilatant).unwrap())]
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("sliding");
    group
        .sample_size(30)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2))
        .throughput(Throughput::Elements(BATCH as u64));
    for (name, law) in laws() {
        for (regime, slip) in [("stick", false), ("slip", true)] {
            let batch = samples(&law, slip);
            let plain = law.normal_law().clone();
            group.bench_function(format!("{name}_{regime}_off"), |b| {
                b.iter(|| black_box(run_plain(&plain, &batch)))
            });
            group.bench_function(format!("{name}_{regime}_on"), |b| {
                b.iter(|| black_box(run_sliding(&law, &batch)))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);

fn main() {
    eprintln!("kernel path: {}", gma_law::kernel_path().name());
    if let Some(which) = std::env::var_os("GMA_CALLGRIND") {
        let which = which.to_str().unwrap_or("").to_owned();
        for (name, law) in laws() {
            for (regime, slip) in [("stick", false), ("slip", true)] {
                if which != "1" && which != format!("{name}_{regime}") {
                    continue;
                }
                let batch = samples(&law, slip);
                let off = run_plain(law.normal_law(), &batch);
                let on = run_sliding(&law, &batch);
                println!("{name} {regime}: {} updates, sums {off:e} {on:e}", batch.len());
            }
        }
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
