//! The cost of one UMAT call per point per increment against the batch's per-point cost
//! (`docs/umat.md`, "Cost"): Lebedev 302 (151 computed directions), Toyoura, every effect on,
//! the point loaded oedometrically to ε11 = −1 % in ten committed increments; the measured
//! call integrates one increment of −1e-3 further with the consistent tangent (damage and
//! plasticity active), from the same committed state every sample.
//!
//! - `umat/302`: `umat_` through its C ABI (PROPS lookup, STATEV decode and encode, the step,
//!   the tangent, the dissipation).
//! - `batch/302/1`: `Batch::integrate` of one point (the step and the tangent), then revert.
//! - `batch/302/100`: 100 such points sequentially, per point (throughput in points).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gma_batch::{Batch, Parallelism, SolidGrid};
use gma_umat::umat::umat_3d;

const PROPS: [f64; 6] = [1.0, 2.0, 302.0, 31.0, 0.0, 0.0];
/// The increment of every call.
const DSTRAN: [f64; 6] = [-1e-3, 0.0, 0.0, 0.0, 0.0, 0.0];

/// STATEV after ten increments of −1e-3 in ε11.
fn loaded_statev() -> Vec<f64> {
    let mut statev = vec![0.0; gma_umat::material(&PROPS).unwrap().description.nstatv()];
    for i in 0..10 {
        let stran = [-1e-3 * f64::from(i), 0.0, 0.0, 0.0, 0.0, 0.0];
        call(&stran, &mut statev);
    }
    statev
}

fn call(stran: &[f64; 6], statev: &mut [f64]) -> [f64; 6] {
    let mut pnewdt = 1.0;
    let (stress, _) = umat_3d(&PROPS, stran, &DSTRAN, statev, Some(&mut pnewdt));
    assert_eq!(pnewdt, 1.0);
    stress
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("umat");
    g.measurement_time(Duration::from_secs(4)).sample_size(50);
    let committed = loaded_statev();
    let stran = [-1e-2, 0.0, 0.0, 0.0, 0.0, 0.0];
    g.bench_function("umat/302", |b| {
        let mut statev = committed.clone();
        b.iter(|| {
            statev.copy_from_slice(&committed);
            black_box(call(black_box(&stran), &mut statev))
        });
    });
    let material = gma_umat::material(&PROPS).unwrap().material().clone();
    for n in [1usize, 100] {
        let mut batch: Batch<SolidGrid> =
            Batch::new(material.clone(), n).unwrap().with_parallelism(Parallelism::Sequential);
        let (mut s, mut k) = (vec![[0.0; 6]; n], vec![[[0.0; 6]; 6]; n]);
        for i in 1..=10 {
            let e = vec![[-1e-3 * f64::from(i), 0.0, 0.0, 0.0, 0.0, 0.0]; n];
            batch.integrate(&e, &mut s, Some(&mut k)).unwrap();
            batch.update().unwrap();
        }
        let e = vec![[-1.1e-2, 0.0, 0.0, 0.0, 0.0, 0.0]; n];
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("batch/302/{n}"), |b| {
            b.iter(|| {
                batch.integrate(black_box(&e), &mut s, Some(&mut k)).unwrap();
                batch.revert();
            });
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
