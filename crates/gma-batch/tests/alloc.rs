//! An integration allocates nothing: a counting global allocator (dhat's, in testing mode)
//! around repeated integrations of a loaded batch, with the stress and with the consistent
//! tangent, sequential and parallel over points.

use gma_batch::{Batch, BatchMaterial, BatchSpec, Parallelism, Voigt, VoigtTangent};
use gma_law::Specimen;

#[global_allocator]
static ALLOC: dhat::Alloc = dhat::Alloc;

fn blocks() -> u64 {
    dhat::HeapStats::get().total_blocks
}

/// Allocations made by `calls` integrations of a loaded batch of `n` points.
fn allocations(parallelism: Parallelism, n: usize, calls: usize) -> u64 {
    let spec = BatchSpec { n_theta: 64, ..BatchSpec::preset(Specimen::Toyoura) };
    let mut b =
        Batch::new(BatchMaterial::new(spec).unwrap(), n).unwrap().with_parallelism(parallelism);
    let mut s: Vec<Voigt> = vec![[0.0; 3]; n];
    let mut k: Vec<VoigtTangent> = vec![[[0.0; 3]; 3]; n];
    let strain: Vec<Voigt> = (0..n).map(|i| [-0.001, -0.03 - 1e-4 * i as f64, 0.002]).collect();
    b.integrate(&strain, &mut s, Some(&mut k)).unwrap();
    b.update().unwrap();
    let next: Vec<Voigt> = strain.iter().map(|e| e.map(|x| 1.01 * x)).collect();
    // Warm-up: rayon's pool and its queues exist after the first parallel call.
    b.integrate(&next, &mut s, Some(&mut k)).unwrap();
    let before = blocks();
    for call in 0..calls {
        let tangent = if call % 2 == 0 { Some(&mut k[..]) } else { None };
        b.integrate(&next, &mut s, tangent).unwrap();
        b.revert();
    }
    blocks() - before
}

#[test]
fn integrating_allocates_nothing() {
    // One test in this binary, so no other test allocates while it counts.
    let _profiler = dhat::Profiler::builder().testing().build();
    assert_eq!(allocations(Parallelism::Sequential, 50, 20), 0, "sequential");
    let parallel = allocations(Parallelism::Rayon, 200, 50);
    // rayon's queues may grow a block now and then; never once per call.
    assert!(parallel < 5, "parallel: {parallel} allocations in 50 calls");
}
