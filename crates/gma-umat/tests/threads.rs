//! `umat_` called from several threads at once, as Kratos does with `number_of_threads` > 1:
//! the materials built on first use under the race and every thread's results are those of
//! the same calls made one after the other, bit for bit.

use gma_umat::umat::umat_3d;

/// One increment through `umat_`: stress, column-major DDSDDE, the STATEV written back.
fn call(props: &[f64], stran: &[f64; 6], dstran: &[f64; 6], statev: &mut [f64]) -> [f64; 42] {
    // PNEWDT NULL, as Kratos passes it.
    let (stress, ddsdde) = umat_3d(props, stran, dstran, statev, None);
    let mut out = [0.0; 42];
    out[..6].copy_from_slice(&stress);
    out[6..].copy_from_slice(&ddsdde);
    out
}

/// A path of `steps` increments for thread `k`, with every component moving.
fn run(props: &[f64], k: usize, steps: usize) -> Vec<[f64; 42]> {
    let nstatv = gma_umat::material(props).unwrap().description.nstatv();
    let mut statev = vec![0.0; nstatv];
    let s = 1.0 + k as f64 / 4.0;
    let d = [-4e-4 * s, -1e-4, -5e-5 * s, 1e-4, -6e-5 * s, 3e-5];
    let mut stran = [0.0; 6];
    let mut out = Vec::new();
    for _ in 0..steps {
        out.push(call(props, &stran, &d, &mut statev));
        for (e, de) in stran.iter_mut().zip(d) {
            *e += de;
        }
    }
    out
}

#[test]
fn threads_calling_the_umat_at_once_get_the_sequential_bits() {
    // PROPS no other test uses, so that the material is built under the race.
    let props = [1.0, 1.0, 50.0, 31.0, 0.61, 1.0, 2.0, 3.0e7];
    let threads = 4;
    let parallel: Vec<Vec<[f64; 42]>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..threads).map(|k| s.spawn(move || run(&props, k, 30))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for (k, got) in parallel.iter().enumerate() {
        let want = run(&props, k, 30);
        assert!(got.iter().flatten().all(|v| v.is_finite()));
        assert!(
            got.iter()
                .flatten()
                .zip(want.iter().flatten())
                .all(|(a, b)| a.to_bits() == b.to_bits()),
            "thread {k}"
        );
    }
    // The threads' paths differ, so the comparison is not between copies of one result.
    assert_ne!(parallel[0][29][2], parallel[3][29][2]);
}
