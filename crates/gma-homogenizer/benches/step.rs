//! One homogenised step of the full law at `N_θ` = 90 … 16384, sequential and on rayon's
//! pool: where parallelism pays on this machine, and so where
//! `DEFAULT_PARALLEL_THRESHOLD` belongs.
//!
//! The states are those of an oedometric loading to `G = 0.05` (steps of 1e-3), and the
//! measured step goes on to `G = 0.0501`: the typical loading step, with damage and plasticity
//! active in every compressed direction. The rayon variant forces the parallel path
//! (threshold 0) so that it is measured on small grids too.

use std::hint::black_box;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use gma_homogenizer::{Homogenizer, OrientationGrid, Parallelism};
use gma_kinematics::Sym2;
use gma_law::{Full, GmaLaw, PairState, Specimen};

/// The oedometric strain at vertical strain `g` (`G22 = −G`, no lateral strain).
fn strain(g: f64) -> Sym2 {
    Sym2 { xx: 0.0, yy: -g, xy: 0.0 }
}

/// The converged states after loading to `G = 0.05`.
fn loaded(h: &Homogenizer<'_, GmaLaw<Full>>) -> Vec<PairState> {
    let mut states = h.virgin_states();
    let mut next = states.clone();
    for i in 1..=50 {
        h.step(&strain(1e-3 * i as f64), &states, &mut next).expect("the paper's path converges");
        std::mem::swap(&mut states, &mut next);
    }
    states
}

fn step(c: &mut Criterion) {
    let law = GmaLaw::<Full>::new(Specimen::Toyoura.params()).expect("Table 1 is valid");
    let mut group = c.benchmark_group("step");
    group.sample_size(30).warm_up_time(Duration::from_millis(300));
    group.measurement_time(Duration::from_secs(2));
    for n_theta in [90, 360, 1024, 4096, 16384] {
        let grid = OrientationGrid::new(n_theta, OrientationGrid::best_reduction(n_theta, true))
            .expect("a valid grid");
        group.throughput(Throughput::Elements(grid.len() as u64));
        for (name, parallelism) in
            [("sequential", Parallelism::Sequential), ("rayon", Parallelism::Rayon)]
        {
            let h = Homogenizer::new(&law, &grid)
                .with_parallelism(parallelism)
                .with_parallel_threshold(0);
            let old = loaded(&h);
            let mut new = old.clone();
            let g = strain(0.0501);
            group.bench_with_input(BenchmarkId::new(name, n_theta), &n_theta, |b, _| {
                b.iter(|| black_box(h.step(black_box(&g), &old, &mut new).unwrap()))
            });
        }
    }
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
