//! The cost of one UMAT call against the batch's for one point, measured interleaved (one call
//! of each in turn, 2000 times) so that both see the same machine load; prints the medians
//! (`docs/umat.md`, "Cost"): `cargo run --release -p gma-umat --example umat_cost`. The setup is
//! the bench's (`benches/umat.rs`): Lebedev 302, Toyoura, every effect on, one increment of
//! −1e-3 in ε11 from ε11 = −1 %, with the tangent.
use gma_batch::{Batch, Parallelism, SolidGrid};
use gma_umat::umat::umat_3d;
use std::time::Instant;
const PROPS: [f64; 6] = [1.0, 2.0, 302.0, 31.0, 0.0, 0.0];
fn call(stran: &[f64; 6], statev: &mut [f64]) -> f64 {
    let mut pnewdt = 1.0;
    umat_3d(&PROPS, stran, &[-1e-3, 0.0, 0.0, 0.0, 0.0, 0.0], statev, Some(&mut pnewdt)).0[0]
}
fn main() {
    let n = gma_umat::material(&PROPS).unwrap().description.nstatv();
    let mut committed = vec![0.0; n];
    for i in 0..10 {
        call(&[-1e-3 * f64::from(i), 0.0, 0.0, 0.0, 0.0, 0.0], &mut committed);
    }
    let material = gma_umat::material(&PROPS).unwrap().material().clone();
    let mut b: Batch<SolidGrid> =
        Batch::new(material, 1).unwrap().with_parallelism(Parallelism::Sequential);
    let (mut s, mut k) = (vec![[0.0; 6]], vec![[[0.0; 6]; 6]]);
    for i in 1..=10 {
        b.integrate(&[[-1e-3 * f64::from(i), 0.0, 0.0, 0.0, 0.0, 0.0]], &mut s, Some(&mut k))
            .unwrap();
        b.update().unwrap();
    }
    let (mut tu, mut tb) = (vec![], vec![]);
    let mut statev = committed.clone();
    for _ in 0..2000 {
        statev.copy_from_slice(&committed);
        let t = Instant::now();
        std::hint::black_box(call(&[-1e-2, 0.0, 0.0, 0.0, 0.0, 0.0], &mut statev));
        tu.push(t.elapsed().as_secs_f64());
        let t = Instant::now();
        b.integrate(&[[-1.1e-2, 0.0, 0.0, 0.0, 0.0, 0.0]], &mut s, Some(&mut k)).unwrap();
        b.revert();
        tb.push(t.elapsed().as_secs_f64());
    }
    tu.sort_by(f64::total_cmp);
    tb.sort_by(f64::total_cmp);
    println!(
        "median umat_ {:.1} us, batch 1 point {:.1} us, ratio {:.3}",
        tu[1000] * 1e6,
        tb[1000] * 1e6,
        tu[1000] / tb[1000]
    );
}
