//! Data made by the model from known parameters: fitted back exactly from a perturbed start,
//! within three standard errors with noise of known size, and a parameter the test cannot
//! see is flagged instead of reported.

use gma_fit::{FitConfig, SplitMix64, fit};
use gma_law::{Param, Params};

use crate::{coarse, synthetic};

/// The material behind the synthetic tests: Toyoura with the six default free parameters
/// moved to values of the size the KFS fits find (so that the strains are a few percent).
fn truth(config: &FitConfig) -> Params {
    let mut p = config.base.params;
    for (param, v) in [
        (Param::KC, 1e8),
        (Param::BC, 0.0608),
        (Param::SigmaC, 3e4),
        (Param::SigmaCc, 5e9),
        (Param::KNn, 1e6),
        (Param::KTau, 1e7),
    ] {
        param.set(&mut p, v);
    }
    p
}

/// The configuration with its start moved from `truth` by `factor` (up and down in turn).
fn perturbed(mut config: FitConfig, truth: &Params, factor: f64) -> FitConfig {
    let mut start = *truth;
    for (k, p) in config.free.clone().into_iter().enumerate() {
        let f = if k % 2 == 0 { factor } else { 1.0 / factor };
        p.set(&mut start, f * p.get(truth));
    }
    config.base.params = start;
    config
}

#[test]
fn exact_data_are_fitted_back_to_the_parameters_that_made_them() {
    let base = coarse("", "starts = 1");
    let truth = truth(&base);
    let data = synthetic(&base, &truth, &[0.0; 84]);
    let config = perturbed(base, &truth, 1.3);
    let out = fit(data, &config).unwrap();
    let r = &out.report;
    assert!(r.starts[0].status.converged(), "{:?}", r.starts[0].status);
    // The model reproduces its own curve to round-off of the simulations.
    assert!(r.rms_void_ratio < 1e-9, "rms {}", r.rms_void_ratio);
    for p in &config.free {
        let (got, want) = (p.get(&out.params), p.get(&truth));
        assert!(((got - want) / want).abs() < 1e-6, "{p}: {got} vs {want}");
    }
    // What is not free stays exactly where it was.
    for p in Param::ALL.into_iter().filter(|p| !config.free.contains(p)) {
        assert_eq!(p.get(&out.params), p.get(&truth), "{p}");
    }
    // Every free parameter is determined by this curve, and none is flagged.
    assert!(r.not_identifiable.is_empty(), "{:?}", r.not_identifiable);
    assert!(r.outliers.is_empty(), "{:?}", r.outliers);
    assert_eq!(r.singular_values.len(), 6);
    assert!(r.n_simulations > 6, "a Jacobian takes one simulation per parameter");
}

/// One noisy fit: each free parameter's error in standard errors, its relative standard
/// error, and the relative standard error that `s (JᵀJ)⁻¹` gives with a Jacobian of the test's
/// own (central differences in `ln p` at the fitted values); the residual standard deviation
/// and the noise actually drawn.
type NoisyFit = (Vec<(Param, f64, f64, f64)>, f64, f64);

/// One fit of the truth's curve plus Gaussian noise of standard deviation `sigma` drawn from
/// `rng` ([`NoisyFit`]).
fn noisy_fit(rng: &mut SplitMix64, sigma: f64) -> NoisyFit {
    let base = coarse("", "starts = 1");
    let truth = truth(&base);
    let noise: Vec<f64> = (0..84).map(|_| sigma * rng.normal()).collect();
    let data = synthetic(&base, &truth, &noise);
    let config = perturbed(base, &truth, 1.2);
    let out = fit(data.clone(), &config).unwrap();
    let r = &out.report;
    let independent = independent_relative_se(&data, &config, &out.params, r.residual_sd);
    let errors = config
        .free
        .iter()
        .zip(independent)
        .map(|(&p, want)| {
            let report = r.parameters.iter().find(|q| q.name == p.name()).unwrap();
            let se = report.standard_error.unwrap_or_else(|| panic!("{p} has no standard error"));
            (p, (p.get(&out.params) - p.get(&truth)) / se, se / p.get(&out.params), want)
        })
        .collect();
    let drawn = (noise[1..].iter().map(|x| x * x).sum::<f64>() / 83.0).sqrt();
    (errors, r.residual_sd, drawn)
}

/// `s √[(JᵀJ)⁻¹]ₖₖ` for every free parameter, the linearised standard error of `ln pₖ`,
/// from a Jacobian that does not use the fit's code: central differences of the residuals in
/// `ln p` with steps ±1e-5 at `params`, and the normal equations inverted by Gauss–Jordan.
/// The step is small on purpose: the residuals interpolate the model's history linearly in
/// the stress, so they are smooth only between the parameter values where a history point
/// crosses a measured stress; steps of 1e-3 straddle such kinks and miss the local slope of
/// `k_c` by 1.5 %, steps of 1e-5 to 1e-7 agree with each other.
fn independent_relative_se(
    data: &gma_fit::Measurements,
    config: &FitConfig,
    params: &Params,
    s: f64,
) -> Vec<f64> {
    let problem = gma_fit::Problem::new(data.clone(), config).unwrap();
    let free = problem.free();
    let at: Vec<f64> = free.iter().map(|p| p.get(params)).collect();
    let h = 1e-5;
    let columns: Vec<Vec<f64>> = (0..free.len())
        .map(|k| {
            let moved = |sign: f64| {
                let mut v = at.clone();
                v[k] *= (sign * h).exp();
                problem.residuals(&v).unwrap()
            };
            let (up, down) = (moved(1.0), moved(-1.0));
            up.iter().zip(&down).map(|(a, b)| (a - b) / (2.0 * h)).collect()
        })
        .collect();
    let n = free.len();
    // [JᵀJ | I] → [I | (JᵀJ)⁻¹], with partial pivoting.
    let mut a: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            let mut row: Vec<f64> = (0..n)
                .map(|j| columns[i].iter().zip(&columns[j]).map(|(x, y)| x * y).sum())
                .collect();
            row.extend((0..n).map(|j| f64::from(u8::from(i == j))));
            row
        })
        .collect();
    for c in 0..n {
        let pivot = (c..n).max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs())).unwrap();
        a.swap(c, pivot);
        let d = a[c][c];
        a[c].iter_mut().for_each(|x| *x /= d);
        for i in (0..n).filter(|&i| i != c) {
            let f = a[i][c];
            let row_c = a[c].clone();
            a[i].iter_mut().zip(&row_c).for_each(|(x, y)| *x -= f * y);
        }
    }
    (0..n).map(|k| s * a[k][n + k].sqrt()).collect()
}

#[test]
fn noisy_data_give_every_parameter_within_three_standard_errors() {
    let mut rng = SplitMix64::new(2024);
    for draw in 0..4 {
        let (errors, sd, drawn) = noisy_fit(&mut rng, 3e-5);
        // The residual standard deviation estimates the noise: the sample standard deviation
        // of what was added (83 draws), within the spread of a χ² with 77 degrees of freedom.
        assert!((sd / drawn - 1.0).abs() < 0.15, "draw {draw}: s = {sd} vs {drawn}");
        for (p, z, relative_se, want) in errors {
            // The test would pass trivially with huge errors: they must say something.
            assert!(relative_se < 0.2, "draw {draw}: {p}: relative se {relative_se}");
            assert!(z.abs() < 3.0, "draw {draw}: {p} is {z:.2} standard errors off");
            // And the standard error is the linearised one, bounded from both sides:
            // s √[(JᵀJ)⁻¹]ₖₖ with the test's own central-difference Jacobian. No direction is
            // cut here (every s/σₖ ≤ 1), so the projection changes nothing; what differs is the
            // differencing (the fit's is forward with step 1e-6), measured at most 8.8e-7
            // relative over these 24 standard errors. 1e-4 leaves a hundredfold margin for
            // that and fails any error in the covariance's formula or scale.
            assert!(
                (relative_se / want - 1.0).abs() < 1e-4,
                "draw {draw}: {p}: relative se {relative_se} vs {want} from s (JᵀJ)⁻¹"
            );
        }
    }
}

#[test]
fn standard_errors_match_the_spread_of_the_estimates_over_noise_draws() {
    // Over many draws the errors in standard errors have unit variance (a t-distribution
    // with 77 degrees of freedom: RMS 1.01); with 60 draws the sample RMS is within ±0.1 of
    // it at one sigma. A standard error off by a factor 1.5 either way fails.
    let mut rng = SplitMix64::new(77);
    let draws = 60;
    let mut sum = vec![0.0; 6];
    for _ in 0..draws {
        for (k, (_, z, _, _)) in noisy_fit(&mut rng, 3e-5).0.into_iter().enumerate() {
            sum[k] += z * z;
        }
    }
    for (k, s) in sum.into_iter().enumerate() {
        let rms = (s / draws as f64).sqrt();
        assert!((0.75..1.3).contains(&rms), "parameter {k}: RMS error {rms:.3} standard errors");
    }
}

#[test]
fn a_parameter_the_test_cannot_see_is_flagged_not_reported() {
    // σ_t is the tension threshold; in this compression test no direction reaches it.
    let base = coarse(
        "sigma_t = 1e5",
        "starts = 1\nfree = [\"k_c\", \"sigma_c\", \"sigma_cc\", \"k_nn\", \"sigma_t\"]",
    );
    let truth = truth(&base);
    let data = synthetic(&base, &truth, &[0.0; 84]);
    let config = perturbed(base, &truth, 1.3);
    let out = fit(data, &config).unwrap();
    let r = &out.report;
    assert_eq!(r.not_identifiable.len(), 1, "{:?}", r.not_identifiable);
    assert_eq!(r.not_identifiable[0].name, "sigma_t");
    assert!(
        r.not_identifiable[0].why.contains("do not change with it"),
        "{}",
        r.not_identifiable[0].why
    );
    let sigma_t = r.parameters.iter().find(|p| p.name == "sigma_t").unwrap();
    assert_eq!(sigma_t.identifiable, Some(false));
    assert_eq!(sigma_t.standard_error, None);
    // No step is taken along a direction the residuals do not see: it stays at its start.
    assert!((sigma_t.value / sigma_t.start - 1.0).abs() < 1e-14, "{}", sigma_t.value);
    // The others are recovered as if it were not there.
    for p in [Param::KC, Param::SigmaC, Param::SigmaCc, Param::KNn] {
        let (got, want) = (p.get(&out.params), p.get(&truth));
        assert!(((got - want) / want).abs() < 1e-6, "{p}: {got} vs {want}");
        let report = r.parameters.iter().find(|q| q.name == p.name()).unwrap();
        assert_eq!(report.identifiable, Some(true), "{p}");
    }
    // Its column of the correlation matrix is empty; the others' diagonal is 1.
    let j = r.free.iter().position(|n| n == "sigma_t").unwrap();
    assert!(r.correlation[j].iter().all(Option::is_none));
    assert_eq!(r.correlation[0][0], Some(1.0));
}

#[test]
fn a_parameter_held_on_its_bound_is_flagged_and_gets_no_interior_standard_error() {
    // σ_cc's lower bound, 6e9, is above the truth's 5e9: the fit ends on it.
    let base = coarse("", "starts = 1\n[fit.bounds]\nsigma_cc = [6e9, 1e11]");
    let truth = truth(&base);
    let mut rng = SplitMix64::new(9);
    let noise: Vec<f64> = (0..84).map(|_| 3e-5 * rng.normal()).collect();
    let data = synthetic(&base, &truth, &noise);
    let mut config = perturbed(base, &truth, 1.2);
    config.base.params.sigma_cc = 7e9;
    let out = fit(data, &config).unwrap();
    let r = &out.report;
    let cc = r.parameters.iter().find(|p| p.name == "sigma_cc").unwrap();
    assert!((cc.value / 6e9 - 1.0).abs() < 1e-14, "{}", cc.value);
    assert!(cc.at_bound);
    assert_eq!((cc.standard_error, cc.identifiable), (None, None));
    assert!(cc.profile.is_none() && cc.unprojected_standard_error.is_none());
    assert!(r.notes.iter().any(|n| n.contains("sigma_cc ended on its bound")), "{:?}", r.notes);
    let j = r.free.iter().position(|n| n == "sigma_cc").unwrap();
    assert!(r.correlation[j].iter().all(Option::is_none));
    // Held there, the rest is an interior optimum: the start converged (the projected gradient
    // is small), and the others have standard errors and profiles.
    assert!(r.starts[0].converged, "{:?}", r.starts[0]);
    assert_eq!(r.singular_values.len(), 5, "its column is left out");
    for p in r.parameters.iter().filter(|p| p.fitted && p.name != "sigma_cc") {
        assert!(p.standard_error.is_some(), "{}: {:?}", p.name, r.not_identifiable);
        assert!(p.profile.is_some(), "{}", p.name);
    }
}
