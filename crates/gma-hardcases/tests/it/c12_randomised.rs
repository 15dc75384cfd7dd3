//! Case 12, randomised: proptest over the law's parameters (each within its valid range,
//! log-uniform where it spans decades) and over random strain histories, for one direction
//! and for a grid, with the same invariants at every step and direction.
//!
//! The case count is `PROPTEST_CASES` (default 256 per property, as in the other crates; a
//! thousand cases take well under a second in release). Failures found are kept in
//! `tests/proptest-regressions/` and re-run first; the one found so far is also a named test.

use gma_hardcases::{LawAudit, Located, PointAudit, log_case};
use gma_homogenizer::{Grid, Homogenizer, TensorOf};
use gma_kinematics::Sym2;
use gma_law::{Full, GmaLaw, Params};
use proptest::prelude::*;

use crate::common::quadrant;

pub(crate) fn cases() -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|s| s.parse().ok()).unwrap_or(256)
}

/// `10^x` for `x` uniform in `[lo, hi]`.
pub(crate) fn log_uniform(lo: f64, hi: f64) -> impl Strategy<Value = f64> {
    (lo..=hi).prop_map(|x| 10f64.powf(x))
}

/// Valid parameters around Table 1, spanning decades: stiffnesses and moduli relative to
/// `k_c`, lengths relative to `L`, `σ_tc` as a fraction of the convexity limit (both signs).
pub(crate) fn params() -> impl Strategy<Value = Params> {
    (
        (
            log_uniform(6.0, 10.0),
            log_uniform(-3.0, -2.0),
            log_uniform(-3.0, 0.0),
            log_uniform(-3.0, 0.0),
        ),
        (
            log_uniform(-1.0, 1.5),
            log_uniform(-2.0, 0.0),
            log_uniform(-2.0, 0.0),
            log_uniform(-9.0, -0.5),
        ),
        (
            log_uniform(0.0, 2.0),
            prop_oneof![Just(0.0), log_uniform(0.0, 8.0)],
            log_uniform(-3.0, 0.0),
        ),
        (
            log_uniform(-1.0, 3.0),
            log_uniform(0.0, 4.0),
            -0.99..0.5f64,
            prop_oneof![Just(0.0), log_uniform(-3.0, -1.0)],
        ),
    )
        .prop_map(
            |(
                (k_c, l, k_t, k_tau),
                (b_c, b_t, b_tau0, alpha),
                (alpha1, k_nn, sigma_c),
                (s_tt, s_cc, tc, sigma_t),
            )| {
                let b_c = b_c * l;
                let sigma_tt = s_tt * k_c;
                let sigma_cc = s_cc * k_c;
                Params {
                    k_c,
                    k_t: k_t * k_c,
                    k_tau: k_tau * k_c,
                    b_c,
                    b_t: b_t * b_c,
                    b_tau0: b_tau0 * b_c,
                    alpha: alpha * l,
                    alpha1,
                    k_nn,
                    sigma_t: sigma_t * k_c * l,
                    sigma_c: sigma_c * k_c * l,
                    sigma_tt,
                    sigma_cc,
                    sigma_tc: tc * 2.0 * (sigma_tt * sigma_cc).sqrt(),
                    l,
                    mu: gma_law::QUARTZ_MU,
                    c_tau: 0.0,
                    psi: 0.0,
                }
            },
        )
}

/// A history of vertical strains: increments of either sign and of sizes from 1e-7 to 0.03,
/// kept within `[−0.02, 0.3]`.
fn strain_history() -> impl Strategy<Value = Vec<f64>> {
    prop::collection::vec((prop::bool::ANY, log_uniform(-7.0, -1.5)), 1..30).prop_map(|incs| {
        let mut g = 0.0f64;
        incs.into_iter()
            .map(|(up, dg)| {
                g = (g + if up { dg } else { -dg }).clamp(-0.02, 0.3);
                g
            })
            .collect()
    })
}

/// A history of pair displacements in units of `L`: normal in `[−0.3, 0.05]`, tangential in
/// `[0, 0.1]`.
fn pair_history() -> impl Strategy<Value = Vec<(f64, f64)>> {
    prop::collection::vec((-0.03..0.02f64, 0.0..0.1f64), 1..40).prop_map(|incs| {
        let mut u = 0.0f64;
        incs.into_iter()
            .map(|(du, ut)| {
                u = (u + du).clamp(-0.3, 0.05);
                (u, ut * ut)
            })
            .collect()
    })
}

/// Runs `path` on a virgin material of `law` on `grid` (of the plane or of space), every
/// direction checked; a violation fails the case with the parameters and the path.
pub(crate) fn grid_case<G: Grid>(
    law: &GmaLaw<Full>,
    grid: &G,
    path: &[TensorOf<G>],
    case: &str,
) -> Result<(), TestCaseError>
where
    G::Direction: Located,
{
    let mut audit = PointAudit::new(Homogenizer::new(law, grid));
    if let Err(v) = audit.path(path) {
        let p = law.params();
        return Err(TestCaseError::fail(format!("{v}\nparameters {p:?}\npath {path:?}")));
    }
    log_case(case, audit.stats(), "");
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases()))]

    #[test]
    fn one_direction_keeps_every_invariant(p in params(), path in pair_history()) {
        prop_assert!(p.validate().is_ok(), "the strategy made invalid parameters {p:?}");
        let law = GmaLaw::<Full>::new(p).unwrap();
        let l = p.l;
        let scaled: Vec<(f64, f64)> = path.iter().map(|&(u, t)| (u * l, t * l * l)).collect();
        let mut audit = LawAudit::new(&law);
        if let Err(v) = audit.run(&scaled) {
            return Err(TestCaseError::fail(format!("{v}\nparameters {p:?}\npath {scaled:?}")));
        }
        log_case("c12 randomised (one direction)", audit.stats(), "");
    }

    #[test]
    fn a_grid_keeps_every_invariant(
        p in params(),
        path in strain_history(),
        n_theta in prop::sample::select(vec![8usize, 12, 16, 24]),
    ) {
        let law = GmaLaw::<Full>::new(p).unwrap();
        let path: Vec<Sym2> = path.iter().map(|&g| Sym2::new(0.0, -g, 0.0)).collect();
        grid_case(&law, &quadrant(n_theta), &path, "c12 randomised (grid)")?;
    }
}

/// A case proptest found (shrunk): valid parameters with `σ_tc < −2σ_cc` (0.8 of the
/// convexity limit), where compression yielding makes the tension threshold positive too and
/// the law must solve both plastic variables together, from the virgin state.
#[test]
fn regression_strong_coupling_with_stiff_duffing_from_the_virgin_state() {
    let p = Params {
        k_c: 1e6,
        k_t: 1e6,
        k_tau: 1e6,
        b_c: 0.01,
        b_t: 0.01,
        b_tau0: 0.01,
        alpha: 0.0031622776601683794,
        alpha1: 1.0,
        k_nn: 19604250.694226712,
        sigma_t: 0.0,
        sigma_c: 10000.0,
        sigma_tt: 728228543.2537719,
        sigma_cc: 1000000.0,
        sigma_tc: -42967539.26188423,
        l: 0.01,
        mu: gma_law::QUARTZ_MU,
        c_tau: 0.0,
        psi: 0.0,
    };
    p.validate().unwrap();
    let law = GmaLaw::<Full>::new(p).unwrap();
    let mut audit = LawAudit::new(&law);
    audit.step(-2.9874489437160546e-4, 0.0).unwrap_or_else(|v| panic!("{v}"));
    log_case("c12 regression (strong coupling)", audit.stats(), "");
}

/// A case proptest found: stiff Duffing springs (`k_nn = 7.7e7`, `|N| ≈ 310 k_c L` at step 17)
/// whose force the transcription once checked to an absolute 1e-12 `k_c L`; the law and the
/// transcription differ by 3e-13 of `|N|` (round-off of the force itself), which the check now
/// measures against `max(k_c L, |N|)` (`docs/hard-cases.md`, what the suite found, item 7).
#[test]
fn regression_a_stiff_duffing_force_is_checked_relative_to_its_size() {
    let p = Params {
        k_c: 1e6,
        k_t: 1e6,
        k_tau: 1e6,
        b_c: 0.04039089219397371,
        b_t: 0.0007364972252097844,
        b_tau0: 0.04039089219397371,
        alpha: 8.092261893028126e-9,
        alpha1: 1.0,
        k_nn: 77073019.15021545,
        sigma_t: 0.0,
        sigma_c: 1427.5344398802974,
        sigma_tt: 924630045.1889728,
        sigma_cc: 1951668810.55837,
        sigma_tc: -1635552307.841387,
        l: 0.0014275344398802974,
        mu: gma_law::QUARTZ_MU,
        c_tau: 0.0,
        psi: 0.0,
    };
    p.validate().unwrap();
    let law = GmaLaw::<Full>::new(p).unwrap();
    let mut audit = LawAudit::new(&law);
    let path = [
        -0.013407334094096607,
        -0.02529459575125057,
        -0.02529459575125057,
        -0.03579362992232883,
        -0.03579362992232883,
        -0.046664855982866994,
        -0.04832966238766892,
        -0.06130941049681674,
        -0.0757287866829666,
        -0.1038280561784221,
        -0.12385380795130879,
        -0.11496273686474871,
        -0.11496273686474871,
        -0.12037796868948944,
        -0.12037796868948944,
        -0.1385571788656581,
        -0.14716434317469568,
    ];
    let mut largest = 0.0f64;
    for u in path {
        let r = audit.step(u * p.l, 0.0).unwrap_or_else(|v| panic!("{v}"));
        largest = largest.max(r.normal_force.abs() / (p.k_c * p.l));
    }
    // The force the old absolute tolerance could not resolve.
    assert!(largest > 100.0, "|N|/(k_c L) reached only {largest}");
    log_case("c12 regression (stiff Duffing force)", audit.stats(), "");
}
