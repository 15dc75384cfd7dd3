//! Batch integration throughput (direction updates per second) for n = 1, 100, 10⁴ points at
//! N_θ = 64 and 360, sequential and parallel over points, with the consistent tangent
//! (`tangent/…`, what a finite-element Newton iteration calls) and, at n = 10⁴, without it
//! (`stress/…`: the stress only, the difference being the tangent's cost).
//!
//! The points sit along the paper's oedometric loading path (Toyoura sand, every effect on):
//! point i is loaded to G_i = 0.002 (1 + i mod 50), up to G = 0.1, in ten committed steps;
//! the measured call integrates every point one loading step of 1e-3 further (damage and
//! plasticity active in every compressed direction) and is reverted, so every sample does
//! the same work.
//!
//! `solid/…` is the same in space (`Batch<SolidGrid>`, `docs/model.md` §10): Lebedev 302 on the
//! antipodal reduction (151 computed directions), the points along the same oedometric path
//! (ε22 = −G, the other components 0, Voigt of 6), with the tangent, n = 100 and 10⁴; its
//! throughput counts points, not direction updates.
//!
//! With `GMA_CALLGRIND=<n_theta>` (or `<n_theta>,<n>`, default n = 100) the bench instead
//! integrates once with the tangent and once without, sequentially, each in a never-inlined
//! function (`run_tangent`, `run_stress`), for instruction counts that do not depend on the
//! machine's load:
//! `GMA_CALLGRIND=64 valgrind --tool=callgrind --toggle-collect='*run_tangent*' <bench binary>`;
//! divide by `n × N_θ/2` for the count per direction update.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group};
use gma_batch::{
    Batch, BatchMaterial, BatchSpec, Parallelism, SolidGrid, SolidSpec, Voigt, Voigt6,
    VoigtTangent, VoigtTangent6,
};
use gma_homogenizer::{SphereGrid, SphereReduction};
use gma_law::{EffectFlags, Specimen};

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

/// A 3D batch of `n` points on Lebedev `points` (antipodal) loaded along the path, and the
/// strains of the next step.
fn loaded_solid(points: usize, n: usize) -> (Batch<SolidGrid>, Vec<Voigt6>) {
    let sphere = SphereGrid::lebedev(points, SphereReduction::Antipodal).expect("offered");
    let spec = SolidSpec {
        params: Specimen::Toyoura.params(),
        effects: EffectFlags::default(),
        grid: SolidGrid::with_default_density(sphere),
        max_iterations: gma_law::DEFAULT_MAX_ITERATIONS,
    };
    let mut b = Batch::new(BatchMaterial::solid(spec).expect("valid"), n).expect("n ≥ 1");
    let mut s = vec![[0.0; 6]; n];
    let at = |g: f64| [0.0, -g, 0.0, 0.0, 0.0, 0.0];
    for k in 1..=10 {
        let e: Vec<Voigt6> = (0..n).map(|i| at(vertical(i) * k as f64 / 10.0)).collect();
        b.integrate(&e, &mut s, None).expect("the path converges");
        b.update().expect("pending");
    }
    let next = (0..n).map(|i| at(vertical(i) + 1e-3)).collect();
    (b, next)
}

/// The 3D batch with the tangent, sequential and parallel over points.
fn integrate_solid(c: &mut Criterion) {
    let mut group = c.benchmark_group("integrate");
    group.sample_size(10).warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(3));
    for n in [100, 10_000] {
        let (mut b, next) = loaded_solid(302, n);
        group.throughput(Throughput::Elements(n as u64));
        let mut s: Vec<Voigt6> = vec![[0.0; 6]; n];
        let mut k: Vec<VoigtTangent6> = vec![[[0.0; 6]; 6]; n];
        for (name, parallelism) in
            [("sequential", Parallelism::Sequential), ("parallel", Parallelism::Rayon)]
        {
            b.set_parallelism(parallelism);
            let id = BenchmarkId::new(format!("solid/tangent/{name}/lebedev=302"), n);
            group.bench_function(id, |bench| {
                bench.iter(|| {
                    b.integrate(black_box(&next), &mut s, Some(&mut k)).expect("converges");
                    b.revert();
                    black_box((&s, &k));
                })
            });
        }
    }
    group.finish();
}

/// One measured call with the consistent tangent: what is timed, and what callgrind counts.
#[inline(never)]
fn run_tangent(b: &mut Batch, next: &[Voigt], s: &mut [Voigt], k: &mut [VoigtTangent]) {
    b.integrate(black_box(next), s, Some(k)).expect("converges");
    b.revert();
}

/// One measured call without the tangent.
#[inline(never)]
fn run_stress(b: &mut Batch, next: &[Voigt], s: &mut [Voigt]) {
    b.integrate(black_box(next), s, None).expect("converges");
    b.revert();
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
                let id = BenchmarkId::new(format!("tangent/{name}/n_theta={n_theta}"), n);
                group.bench_function(id, |bench| {
                    bench.iter(|| {
                        run_tangent(&mut b, &next, &mut s, &mut k);
                        black_box((&s, &k));
                    })
                });
                if n == 10_000 {
                    let id = BenchmarkId::new(format!("stress/{name}/n_theta={n_theta}"), n);
                    group.bench_function(id, |bench| {
                        bench.iter(|| {
                            run_stress(&mut b, &next, &mut s);
                            black_box(&s);
                        })
                    });
                }
            }
        }
    }
    group.finish();
}

/// The callgrind mode: one sequential call with and one without the tangent.
fn callgrind(what: &str) {
    let mut parts = what.split(',').map(|p| p.trim().parse::<usize>());
    let n_theta = match parts.next() {
        Some(Ok(v)) => v,
        _ => 64,
    };
    let n = match parts.next() {
        Some(Ok(v)) => v,
        _ => 100,
    };
    let (mut b, next) = loaded(n_theta, n);
    b.set_parallelism(Parallelism::Sequential);
    let mut s: Vec<Voigt> = vec![[0.0; 3]; n];
    let mut k: Vec<VoigtTangent> = vec![[[0.0; 3]; 3]; n];
    run_tangent(&mut b, &next, &mut s, &mut k);
    run_stress(&mut b, &next, &mut s);
    println!(
        "callgrind: N_θ = {n_theta}, n = {n}, {} direction updates per call",
        n * b.n_directions()
    );
    black_box((&s, &k));
}

/// The process's CPU time (user + system, all threads) in seconds, from `/proc/self/stat`
/// (clock ticks of 1/100 s).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let after = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let f: Vec<f64> = after.split_whitespace().map(|v| v.parse().unwrap_or(0.0)).collect();
    if f.len() > 12 { (f[11] + f[12]) / 100.0 } else { f64::NAN }
}

/// The timing mode: `GMA_TIMING=<n_theta>,<n>,<sequential|parallel>,<tangent|stress>,<s>`
/// runs calls for about `s` seconds and prints the median wall time per call and the process's
/// CPU time per call (which does not count the time the threads were preempted), both per
/// direction update.
fn timing(what: &str) {
    let p: Vec<&str> = what.split(',').map(str::trim).collect();
    let get = |i: usize, d: &'static str| *p.get(i).unwrap_or(&d);
    let n_theta: usize = get(0, "64").parse().expect("n_theta");
    let n: usize = get(1, "10000").parse().expect("n");
    let parallel = get(2, "sequential") == "parallel";
    let with_tangent = get(3, "tangent") == "tangent";
    let seconds: f64 = get(4, "3").parse().expect("seconds");
    let (mut b, next) = loaded(n_theta, n);
    b.set_parallelism(if parallel { Parallelism::Rayon } else { Parallelism::Sequential });
    let mut s: Vec<Voigt> = vec![[0.0; 3]; n];
    let mut k: Vec<VoigtTangent> = vec![[[0.0; 3]; 3]; n];
    let mut call = |b: &mut Batch| {
        if with_tangent {
            run_tangent(b, &next, &mut s, &mut k)
        } else {
            run_stress(b, &next, &mut s)
        }
    };
    call(&mut b);
    let (start, cpu0) = (std::time::Instant::now(), cpu_seconds());
    let mut walls = Vec::new();
    while start.elapsed().as_secs_f64() < seconds || walls.len() < 3 {
        let t = std::time::Instant::now();
        call(&mut b);
        walls.push(t.elapsed().as_secs_f64());
    }
    let cpu = (cpu_seconds() - cpu0) / walls.len() as f64;
    walls.sort_by(f64::total_cmp);
    let per = 1e9 / (n * b.n_directions()) as f64;
    println!(
        "{what}: {} calls, wall median {:.1} ns, cpu {:.1} ns per direction update ({:.3e}/s)",
        walls.len(),
        walls[walls.len() / 2] * per,
        cpu * per,
        1e9 / (walls[walls.len() / 2] * per)
    );
}

criterion_group!(benches, integrate, integrate_solid);

fn main() {
    if let Ok(what) = std::env::var("GMA_CALLGRIND") {
        callgrind(&what);
    } else if let Ok(what) = std::env::var("GMA_TIMING") {
        timing(&what);
    } else {
        benches();
        Criterion::default().configure_from_args().final_summary();
    }
}
