//! Whole runs through the material point: the paper's Fig. 11 protocol (two cycles,
//! `N_θ = 360`, steps of 1e-4), and a loading of the elastic-only law against the full law,
//! per step (what an elastic scene runs).

use std::hint::black_box;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use gma_homogenizer::{Homogenizer, OrientationGrid, Reduction};
use gma_law::{Effects, Elastic, Full, GmaLaw, Specimen};
use gma_solver::{Geometry, MaterialPoint, Program, Stage, Stop};

/// Fig. 11: load to G = 0.1, unload to S22 = 0, reload to G = 0.1, unload to S22 = 0.
fn fig11() -> Program {
    Program::new([
        Stage::load(Stop::Strain(0.1), 1e-4),
        Stage::unload(Stop::S22Zero, 1e-4),
        Stage::load(Stop::Strain(0.1), 1e-4),
        Stage::unload(Stop::S22Zero, 1e-4),
    ])
}

/// Runs `program` from the virgin state and returns the number of steps taken.
fn run<E: Effects>(law: &GmaLaw<E>, grid: &OrientationGrid, program: &Program) -> usize {
    let params = law.params();
    let material = Homogenizer::new(law, grid);
    let mut point = MaterialPoint::new(&material, Geometry::paper(params))
        .expect("the paper's geometry is valid");
    black_box(point.run(program).expect("the paper's protocol converges"));
    point.steps()
}

fn runs(c: &mut Criterion) {
    let params = Specimen::Toyoura.params();
    let full = GmaLaw::<Full>::new(params).expect("Table 1 is valid");
    let elastic = GmaLaw::<Elastic>::new(params).expect("Table 1 is valid");
    let grid = OrientationGrid::new(360, Reduction::Quadrant).expect("a valid grid");

    let mut group = c.benchmark_group("fig11");
    group.sample_size(10).warm_up_time(Duration::from_millis(500));
    group.measurement_time(Duration::from_secs(5));
    let program = fig11();
    group.bench_function("full_360", |b| b.iter(|| run(&full, &grid, &program)));
    group.finish();

    // Loading to G = 0.02 in steps of 1e-4 (about 200; the count is the throughput, so the
    // reported rate is in steps per second).
    let mut group = c.benchmark_group("load_to_0.02");
    group.sample_size(20).warm_up_time(Duration::from_millis(300));
    group.measurement_time(Duration::from_secs(2));
    let program = Program::new([Stage::load(Stop::Strain(0.02), 1e-4)]);
    let steps = run(&full, &grid, &program);
    assert_eq!(steps, run(&elastic, &grid, &program), "both laws take the same steps");
    group.throughput(Throughput::Elements(steps as u64));
    group.bench_function("elastic_360", |b| b.iter(|| run(&elastic, &grid, &program)));
    group.bench_function("full_360", |b| b.iter(|| run(&full, &grid, &program)));
    group.finish();
}

criterion_group!(benches, runs);
criterion_main!(benches);
