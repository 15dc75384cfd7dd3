//! Batch integration throughput (direction updates per second, with the consistent tangent)
//! for n = 1, 100, 10⁴ points at N_θ = 64 and 360, sequential and parallel over points.
//!
//! The points sit along the paper's oedometric loading path (Toyoura sand, every effect on):
//! point i is loaded to G_i = 0.002 (1 + i mod 50), up to G = 0.1, in ten committed steps;
//! the measured call integrates every point one loading step of 1e-3 further (damage and
//! plasticity active in every compressed direction) and is reverted, so every sample does
//! the same work.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use gma_batch::{Batch, BatchMaterial, BatchSpec, Parallelism, Voigt, VoigtTangent};
use gma_law::Specimen;

fn vertical(i: usize) -> f64 {
    0.002 * (1 + i % 50) as f64
}

/// A batch of `n` points loaded along the path, and the strains of the next step.
fn loaded(n_theta: usize, n: usize) -> (Batch, Vec<Voigt>) {
    let spec = BatchSpec { n_theta, ..BatchSpec::preset(Specimen::Toyoura) };
    let mut b = Batch::new(BatchMaterial::new(spec).expect("Table 1 is valid"), n).expect("n ≥ 1");
    let mut s = vec![[0.0; 3]; n];
    for k in 1..=10 {
        let e: Vec<Voigt> = (0..n).map(|i| [0.0, -vertical(i) * k as f64 / 10.0, 0.0]).collect();
        b.integrate(&e, &mut s, None).expect("the paper's path converges");
        b.update().expect("pending");
    }
    let next = (0..n).map(|i| [0.0, -(vertical(i) + 1e-3), 0.0]).collect();
    (b, next)
}

fn integrate(c: &mut Criterion) {
    let mut group = c.benchmark_group("integrate");
    group.sample_size(10).warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(3));
    for n_theta in [64, 360] {
        for n in [1, 100, 10_000] {
            let (mut b, next) = loaded(n_theta, n);
            group.throughput(Throughput::Elements((n * b.n_directions()) as u64));
            let mut s: Vec<Voigt> = vec![[0.0; 3]; n];
            let mut k: Vec<VoigtTangent> = vec![[[0.0; 3]; 3]; n];
            for (name, parallelism) in
                [("sequential", Parallelism::Sequential), ("parallel", Parallelism::Rayon)]
            {
                b.set_parallelism(parallelism);
                let id = BenchmarkId::new(format!("{name}/n_theta={n_theta}"), n);
                group.bench_function(id, |bench| {
                    bench.iter(|| {
                        b.integrate(black_box(&next), &mut s, Some(&mut k)).expect("converges");
                        b.revert();
                        black_box(&s);
                    })
                });
            }
        }
    }
    group.finish();
}

criterion_group!(benches, integrate);
criterion_main!(benches);
