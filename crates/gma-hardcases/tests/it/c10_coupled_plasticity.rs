//! Case 10, coupled plasticity off the paper's values: `σ_tc < −2σ_tt`, where `λ_t` and `λ_c`
//! can be active at once, and `σ_tc` approaching the convexity limit `−2√(σ_tt σ_cc)`, beyond
//! which the plastic increments are no longer unique and the material is refused.
//!
//! Asserts: the invariants at every step (both plastic thresholds at zero within 1e-10 where
//! both variables grew); the both-active branch is reached; with a linear spring and no
//! damage, where both are active the plastic variables equal the solution of the 2×2 linear
//! system of the two thresholds; the same with the full law on a grid; at 0.999 of the limit
//! everything still holds; at and beyond the limit `Params::validate` and `GmaLaw::new`
//! refuse `sigma_tc` with a message that says what is expected.

use gma_hardcases::{LawAudit, PointAudit, Stats, linspace, log_case};
use gma_homogenizer::Homogenizer;
use gma_law::{EffectSet, GmaLaw, LawError, Params};

use crate::common::{full, quadrant, toyoura};

pub(crate) fn coupled(fraction_of_limit: f64) -> Params {
    let mut p = toyoura();
    p.sigma_tc = -fraction_of_limit * 2.0 * (p.sigma_tt * p.sigma_cc).sqrt();
    p
}

/// Stretch (λ_t grows), then compress through zero (λ_c joins it), in units of L.
fn stretch_then_compress(l: f64) -> Vec<(f64, f64)> {
    let mut path: Vec<f64> = linspace(0.0, 0.1 * l, 100);
    path.extend(linspace(0.1 * l, -0.1 * l, 400));
    path.into_iter().map(|u| (u, 0.0)).collect()
}

#[test]
fn both_active_matches_the_linear_closed_form() {
    type PlasticLinear = EffectSet<false, false, false, false, true>;
    let mut stats = Stats::default();
    for fraction in [0.9, 0.999] {
        let p = coupled(fraction);
        assert!(p.sigma_tc < -2.0 * p.sigma_tt);
        let law = GmaLaw::<PlasticLinear>::new(p).unwrap();
        let mut audit = LawAudit::new(&law);
        let mut both = 0;
        let mut worst: f64 = 0.0;
        for (u, uts) in stretch_then_compress(p.l) {
            let old = *audit.state();
            audit.step(u, uts).unwrap_or_else(|v| panic!("fraction {fraction}: {v}"));
            let new = *audit.state();
            if new.lambda_t > old.lambda_t && new.lambda_c > old.lambda_c {
                both += 1;
                // Thresholds at zero with a = 1 and f = k_c u_el:
                //   (k + 2σ_cc) λ_c + (σ_tc − k) λ_t = −k u − σ_c
                //   (k − σ_tc) λ_c − (k + 2σ_tt) λ_t = σ_t − k u
                let k = p.k_c;
                let (a11, a12, b1) = (k + 2.0 * p.sigma_cc, p.sigma_tc - k, -k * u - p.sigma_c);
                let (a21, a22, b2) = (k - p.sigma_tc, -(k + 2.0 * p.sigma_tt), p.sigma_t - k * u);
                let det = a11 * a22 - a12 * a21;
                let lc = (b1 * a22 - a12 * b2) / det;
                let lt = (a11 * b2 - a21 * b1) / det;
                worst =
                    worst.max((new.lambda_c - lc).abs() / p.l).max((new.lambda_t - lt).abs() / p.l);
            }
        }
        eprintln!(
            "sigma_tc at {fraction} of the limit: {both} steps with both active, worst |λ − closed form|/L = {worst:e}"
        );
        assert!(both > 0, "the both-active branch was not reached at {fraction} of the limit");
        // The 2×2 system's condition number grows like 1/(1 − fraction²): allow for it.
        assert!(worst < 1e-12 / (1.0 - fraction * fraction), "fraction {fraction}: {worst:e}");
        stats.merge(audit.stats());
    }
    log_case("c10 coupled plasticity (closed form)", &stats, "");
}

#[test]
fn the_full_law_handles_both_active_near_the_convexity_limit() {
    let mut stats = Stats::default();
    for fraction in [0.9, 0.999] {
        let law = full(coupled(fraction));
        let mut one = LawAudit::new(&law);
        let mut both = 0;
        for (u, uts) in stretch_then_compress(law.params().l) {
            let old = *one.state();
            one.step(u, uts).unwrap_or_else(|v| panic!("fraction {fraction}: {v}"));
            both += usize::from(
                one.state().lambda_t > old.lambda_t && one.state().lambda_c > old.lambda_c,
            );
        }
        // On a grid: extension, then compression to G = 0.1 (every direction checked).
        let grid = quadrant(72);
        let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
        let mut path = linspace(0.0, -0.02, 40);
        path.extend(linspace(-0.02, 0.1, 120));
        audit.vertical_path(&path[1..]).unwrap_or_else(|v| panic!("fraction {fraction}: {v}"));
        eprintln!(
            "full law at {fraction} of the limit: both active at {both} single-direction steps"
        );
        assert!(both > 0);
        stats.merge(one.stats());
        stats.merge(audit.stats());
    }
    log_case("c10 coupled plasticity (full law)", &stats, "");
}

#[test]
fn beyond_the_convexity_limit_the_material_is_refused() {
    for fraction in [1.0, 1.000001, 2.0] {
        let p = coupled(fraction);
        let err = p.validate().unwrap_err();
        match &err {
            LawError::InvalidParameter { name, value, .. } => {
                assert_eq!(*name, "sigma_tc");
                assert_eq!(*value, p.sigma_tc);
            }
            other => panic!("expected sigma_tc to be refused, got {other:?}"),
        }
        let message = err.to_string();
        assert!(
            message.contains("sigma_tc") && message.contains("-2 sqrt(sigma_tt sigma_cc)"),
            "{message}"
        );
        assert_eq!(gma_law::GmaLaw::<gma_law::Full>::new(p).unwrap_err(), err);
    }
    coupled(0.999).validate().unwrap();
}
