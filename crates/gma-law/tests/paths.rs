//! The two compiled copies of the update (`KernelPath`: portable and AVX2 + FMA) agree to the
//! solver tolerance (docs/model.md §3, "Tolerance"): on the seeded histories of `tests/bits.rs`
//! (all 32 effect sets × 5 parameter cases), each step of the fast copy is taken from the
//! portable copy's converged state and compared with the portable step, and the KKT audit is
//! run on every update of both. Where the processor lacks AVX2 or FMA the fast copy is not
//! available and `with_kernel_path` must fall back to the portable one (tested too).

use gma_law::{
    DEFAULT_MAX_ITERATIONS, EffectSet, Effects, GmaLaw, KernelPath, PairLaw, PairResponse,
    PairState, Params,
};

#[macro_use]
mod common;
use common::{cases, histories, update_bits};

/// What the comparison of one law saw.
#[derive(Debug, Default, Clone, Copy)]
struct Seen {
    compared: usize,
    identical: usize,
    /// Steps where one copy converged and the other hit the iteration cap.
    one_failed: usize,
    /// The largest difference seen of each quantity of [`QUANTITIES`].
    worst: [f64; 9],
}

/// The largest difference allowed between the copies' results, each over its scale: the
/// residuals are iterated to 1e-13 and accepted to 1e-10 of theirs, and the KKT audit below
/// checks the latter on every update; the states must agree to what those residuals leave.
fn assert_close<E: Effects>(
    law: &GmaLaw<E>,
    a: (&PairState, &PairResponse),
    b: (&PairState, &PairResponse),
    what: &str,
) -> [f64; 9] {
    let p = law.params();
    let (fs, es) = (p.k_c * p.l, p.k_c * p.l * p.l);
    let (sa, ra) = a;
    let (sb, rb) = b;
    let checks = [
        (QUANTITIES[0], (sa.lambda_t - sb.lambda_t) / p.l, 1e-12),
        (QUANTITIES[1], (sa.lambda_c - sb.lambda_c) / p.l, 1e-12),
        // D_η is known to TOL E / |∂R/∂y|, large where the damage residual is flat (small
        // damage, tension); 1e-9 is the band the coupled iteration's own test allows.
        (QUANTITIES[2], sa.one_minus_d_eta - sb.one_minus_d_eta, 1e-9),
        (QUANTITIES[3], sa.one_minus_d_tau - sb.one_minus_d_tau, 1e-12),
        (QUANTITIES[4], (sa.kappa_tau - sb.kappa_tau) / sb.kappa_tau.max(1e-300), 1e-12),
        (QUANTITIES[5], (ra.normal_force - rb.normal_force) / fs, 1e-10),
        (QUANTITIES[6], (ra.energy - rb.energy) / es, 1e-12),
        (QUANTITIES[7], (ra.tangential_stiffness - rb.tangential_stiffness) / p.k_tau, 1e-12),
        (QUANTITIES[8], (ra.u_el - rb.u_el) / p.l, 1e-12),
    ];
    for (name, diff, bound) in checks {
        assert!(
            diff.abs() <= bound,
            "{what}: {name} differs by {diff:e} (> {bound:e}): {a:?} vs {b:?}"
        );
    }
    checks.map(|(_, diff, _)| diff.abs())
}

/// The quantities [`assert_close`] compares, each over its scale.
const QUANTITIES: [&str; 9] = [
    "lambda_t / L",
    "lambda_c / L",
    "1 - D_eta",
    "1 - D_tau",
    "kappa (relative)",
    "N / (k_c L)",
    "U / (k_c L^2)",
    "k_T / k_tau",
    "u_el / L",
];

fn compare_case<E: Effects>(p: Params, max_iterations: usize, name: &str) -> Seen {
    let portable = GmaLaw::<E>::new(p)
        .unwrap()
        .with_max_iterations(max_iterations)
        .with_kernel_path(KernelPath::Portable);
    let fast = portable.clone().with_kernel_path(KernelPath::Avx2Fma);
    assert_eq!(portable.kernel_path(), KernelPath::Portable);
    let expected =
        if KernelPath::Avx2Fma.is_available() { KernelPath::Avx2Fma } else { KernelPath::Portable };
    assert_eq!(fast.kernel_path(), expected);
    let flags = E::flags();
    let what = format!("{flags:?} {name}");
    let mut seen = Seen::default();
    for (h, history) in histories(p.l).into_iter().enumerate() {
        let mut st = PairState::VIRGIN;
        for (k, (u_eta, u_tau_sq)) in history.into_iter().enumerate() {
            let at = format!(
                "{what}, history {h}, step {k}: u_eta {u_eta:e}, u_tau^2 {u_tau_sq:e}, from {st:?}"
            );
            let (a, b) = (portable.update(&st, u_eta, u_tau_sq), fast.update(&st, u_eta, u_tau_sq));
            for (law, r) in [(&portable, &a), (&fast, &b)] {
                if let Ok((new, _)) = r {
                    let kkt = law.kkt(&st, new, u_eta, u_tau_sq);
                    assert!(
                        kkt.worst() <= 1e-10,
                        "{at}: {:?} path, KKT {kkt:?}",
                        law.kernel_path()
                    );
                }
            }
            match (&a, &b) {
                (Ok((sa, ra)), Ok((sb, rb))) => {
                    let d = assert_close(&portable, (sb, rb), (sa, ra), &at);
                    for (w, d) in seen.worst.iter_mut().zip(d) {
                        *w = w.max(d);
                    }
                    seen.identical += usize::from(update_bits(sa, ra) == update_bits(sb, rb));
                }
                (Err(_), Err(_)) => seen.identical += 1,
                _ => {
                    // Only a solve cut short by a small iteration cap may end differently
                    // (an iterate more or less); the one that converged passed the audit.
                    assert!(max_iterations < DEFAULT_MAX_ITERATIONS, "{at}: {a:?} vs {b:?}");
                    seen.one_failed += 1;
                }
            }
            seen.compared += 1;
            if let Ok((new, _)) = a {
                st = new;
            }
        }
    }
    seen
}

fn compare_all<E: Effects>(out: &mut Vec<Seen>) {
    for (name, p, max_iterations) in cases() {
        out.push(compare_case::<E>(p, max_iterations, name));
    }
}

#[test]
fn the_fast_copy_agrees_with_the_portable_one_to_the_solver_tolerance() {
    let mut seen = Vec::new();
    every_effect_set!(compare_all, seen; ; _ _ _ _ _);
    assert_eq!(seen.len(), 32 * cases().len());
    let total = seen.iter().fold(Seen::default(), |t, s| Seen {
        compared: t.compared + s.compared,
        identical: t.identical + s.identical,
        one_failed: t.one_failed + s.one_failed,
        worst: std::array::from_fn(|i| t.worst[i].max(s.worst[i])),
    });
    assert_eq!(total.compared, seen.len() * common::HISTORIES * common::STEPS);
    eprintln!(
        "{} updates compared ({} path): {} bit-identical, {} converged in one copy only",
        total.compared,
        if KernelPath::Avx2Fma.is_available() { "avx2+fma" } else { "portable only" },
        total.identical,
        total.one_failed
    );
    for (name, w) in QUANTITIES.iter().zip(total.worst) {
        eprintln!("  worst {name}: {w:.2e}");
    }
}

#[test]
fn a_law_built_now_runs_the_process_path_and_can_be_fixed() {
    let law = GmaLaw::<gma_law::Full>::new(gma_law::Specimen::Toyoura.params()).unwrap();
    assert_eq!(law.kernel_path(), gma_law::kernel_path());
    let portable = law.with_kernel_path(KernelPath::Portable);
    assert_eq!(portable.kernel_path(), KernelPath::Portable);
    assert!(KernelPath::Portable.is_available());
    assert_eq!(KernelPath::Avx2Fma.name(), "avx2+fma");
}
