//! What the Jacobian at the optimum says about the fit: standard errors and correlations of
//! the parameters, the singular values, which parameters the data cannot determine, and which
//! points stand out (externally studentized residuals).

use faer::Mat;

use crate::config::Loss;

/// Singular values below this fraction of the largest are treated as zero: the Jacobian is a
/// forward difference of simulations (relative accuracy about 1e-6), so smaller ones cannot be
/// told from its error.
pub const RANK_RCOND: f64 = 1e-6;

/// A column whose norm is below this fraction of the largest column's is "no effect".
pub const ZERO_COLUMN: f64 = 1e-10;

/// A parameter whose component in the directions the data do not determine (the norm of its
/// row of `V` over those directions) exceeds this moves with them: it is not identifiable.
/// Below it the parameter's axis lies within 3° of the determined subspace.
pub const NULL_COMPONENT: f64 = 0.05;

/// The statistical cut-off of the covariance: a singular direction `v_k` of the Jacobian (in
/// the fitted coordinates) whose standard deviation `s/σ_k` exceeds this — a factor e either
/// way for a log coordinate, 100 % of the scale for a linear one — is not determined by the
/// data. Its linearised variance describes a compensation over more than a factor e, where
/// the linearisation at the optimum no longer holds (a parameter that "switches off" as it goes
/// to 0 or ∞ does not keep compensating), so it is projected out of the covariance of the
/// others rather than added to it (`docs/calibration.md`, "What the numbers mean").
pub const MAX_COORDINATE_ERROR: f64 = 1.0;

/// Below this, a residual standard deviation (void ratio) is round-off of the simulations, and
/// no point is flagged against it.
pub const SD_FLOOR: f64 = 1e-10;

/// The analysis of a Jacobian at an optimum.
#[derive(Debug, Clone)]
pub(crate) struct Analysis {
    /// Singular values of the (loss-weighted) Jacobian in the fitted coordinates, over the
    /// coordinates not on a bound.
    pub singular_values: Vec<f64>,
    /// Residual standard deviation `s` (loss-weighted).
    pub sd: f64,
    /// Degrees of freedom `m − n`.
    pub dof: usize,
    /// Standard errors in the fitted coordinates (`None`: not determined, or on a bound).
    pub se_x: Vec<Option<f64>>,
    /// The covariance of the fitted coordinates with the undetermined directions projected out
    /// (zero rows and columns for parameters on a bound).
    pub cov_x: Vec<Vec<f64>>,
    /// The standard errors the plain pseudo-inverse `s²(JᵀJ)⁺` (over the singular values
    /// above [`RANK_RCOND`] of the largest) would give, for comparison.
    pub unprojected_se_x: Vec<Option<f64>>,
    /// Correlations (`None` where either parameter has no standard error: it lies in an
    /// undetermined direction, the residuals do not depend on it, or it is on a bound).
    pub correlation: Vec<Vec<Option<f64>>>,
    /// For each parameter, why the data do not determine it.
    pub unidentified: Vec<Option<String>>,
    /// Externally studentized residuals, one per residual (`None` when they cannot be
    /// computed: no degrees of freedom left).
    pub studentized: Vec<Option<f64>>,
}

fn svd_parts(a: &Mat<f64>) -> Option<(Mat<f64>, Vec<f64>, Mat<f64>)> {
    let svd = a.thin_svd().ok()?;
    let n = a.ncols().min(a.nrows());
    let s = (0..n).map(|k| svd.S().column_vector()[k]).collect();
    Some((svd.U().to_owned(), s, svd.V().to_owned()))
}

/// Analyses the Jacobian `jac` (m × n, in the fitted coordinates) of residuals `r`.
/// `names` name the coordinates in messages; `log` says which are log coordinates;
/// `on_bound` which ended on a bound (held there: their columns are left out, they get no
/// standard error, and the others' are conditional on them).
pub(crate) fn analyse(
    jac: &Mat<f64>,
    r: &[f64],
    loss: Loss,
    f_scale: f64,
    names: &[&str],
    log: &[bool],
    on_bound: &[bool],
) -> Option<Analysis> {
    let (m, n) = (jac.nrows(), jac.ncols());
    // IRLS weights of the loss at the optimum: w = ρ'(z).
    let w: Vec<f64> =
        r.iter().map(|&ri| loss.rho((ri / f_scale) * (ri / f_scale))[1].max(0.0)).collect();
    let dof = m.saturating_sub(n);
    let ssr_w: f64 = r.iter().zip(&w).map(|(ri, wi)| wi * ri * ri).sum();
    let sd = if dof > 0 { (ssr_w / dof as f64).sqrt() } else { f64::NAN };
    // The interior coordinates (not on a bound), and the weighted Jacobian over them.
    let cols: Vec<usize> = (0..n).filter(|&j| !on_bound[j]).collect();
    let jw = Mat::<f64>::from_fn(m, cols.len(), |i, a| w[i].sqrt() * jac[(i, cols[a])]);
    let nc = cols.len();

    let (_, s, v) = svd_parts(&jw)?;
    let s_max = s.first().copied().unwrap_or(0.0);
    let numerical: Vec<bool> = s.iter().map(|&sk| sk > RANK_RCOND * s_max && sk > 0.0).collect();
    // The statistical cut-off: directions whose standard deviation exceeds
    // MAX_COORDINATE_ERROR are not determined (and numerically null ones never are).
    let determined: Vec<bool> = s
        .iter()
        .zip(&numerical)
        .map(|(&sk, &num)| num && (sd.is_finite() && sd / sk <= MAX_COORDINATE_ERROR))
        .collect();
    let column_norms: Vec<f64> =
        (0..nc).map(|a| (0..m).map(|i| jw[(i, a)] * jw[(i, a)]).sum::<f64>().sqrt()).collect();
    let largest = column_norms.iter().copied().fold(0.0, f64::max);

    let mut unidentified: Vec<Option<String>> = vec![None; n];
    for (a, &j) in cols.iter().enumerate() {
        let unit = if log[j] { "ln " } else { "" };
        if column_norms[a] <= ZERO_COLUMN * largest || column_norms[a] == 0.0 {
            unidentified[j] = Some(format!(
                "the residuals do not change with it (|∂r/∂{unit}{}| = {:.1e}, {:.1e} of the \
                 largest column): the test does not see it",
                names[j],
                column_norms[a],
                if largest > 0.0 { column_norms[a] / largest } else { 0.0 }
            ));
            continue;
        }
        let component =
            (0..s.len()).filter(|&k| !determined[k]).map(|k| v[(a, k)] * v[(a, k)]).sum::<f64>();
        if component.sqrt() <= NULL_COMPONENT {
            continue;
        }
        // The undetermined direction it has most of its component in, with its partners.
        let k = (0..s.len())
            .filter(|&k| !determined[k])
            .max_by(|&p, &q| v[(a, p)].abs().total_cmp(&v[(a, q)].abs()))
            .expect("a component in some undetermined direction");
        let partners: Vec<&str> = (0..nc)
            .filter(|&b| b != a && v[(b, k)].abs() > NULL_COMPONENT)
            .map(|b| names[cols[b]])
            .collect();
        let with = if partners.is_empty() {
            String::new()
        } else {
            format!(" together with {}", partners.join(", "))
        };
        let size = if numerical[k] {
            format!(
                "standard deviation {:.2e} along it, more than {MAX_COORDINATE_ERROR} in the \
                 fitted coordinates",
                sd / s[k]
            )
        } else {
            "numerically null".to_owned()
        };
        unidentified[j] = Some(format!(
            "it moves{with} along a direction the data do not determine (singular value \
             {:.1e}, {:.1e} of the largest: {size})",
            s[k],
            if s_max > 0.0 { s[k] / s_max } else { 0.0 }
        ));
    }

    // Covariance s² V S⁻² Vᵀ over the determined directions (projected), and over every
    // numerically non-null one (the plain pseudo-inverse, for comparison).
    let cov_over = |a: usize, b: usize, keep: &[bool]| -> f64 {
        (0..s.len())
            .filter(|&k| keep[k])
            .map(|k| v[(a, k)] * v[(b, k)] / (s[k] * s[k]))
            .sum::<f64>()
            * sd
            * sd
    };
    let mut cov_x = vec![vec![0.0; n]; n];
    for (a, &i) in cols.iter().enumerate() {
        for (b, &j) in cols.iter().enumerate() {
            cov_x[i][j] = cov_over(a, b, &determined);
        }
    }
    let position = |j: usize| cols.iter().position(|&c| c == j);
    let se_x: Vec<Option<f64>> = (0..n)
        .map(|j| {
            if on_bound[j] || unidentified[j].is_some() || !sd.is_finite() {
                None
            } else {
                Some(cov_x[j][j].sqrt())
            }
        })
        .collect();
    let unprojected_se_x: Vec<Option<f64>> = (0..n)
        .map(|j| {
            let a = position(j)?;
            (sd.is_finite() && unidentified[j].is_none()).then(|| cov_over(a, a, &numerical).sqrt())
        })
        .collect();
    let correlation: Vec<Vec<Option<f64>>> = (0..n)
        .map(|a| {
            (0..n)
                .map(|b| match (se_x[a], se_x[b]) {
                    (Some(sa), Some(sb)) if sa > 0.0 && sb > 0.0 => {
                        Some((cov_x[a][b] / (sa * sb)).clamp(-1.0, 1.0))
                    }
                    (Some(_), Some(_)) if a == b => Some(1.0),
                    _ => None,
                })
                .collect()
        })
        .collect();

    // Externally studentized residuals of the plain residuals, with the leverages of the
    // plain Jacobian: tᵢ = rᵢ / (s₍ᵢ₎ √(1 − hᵢᵢ)).
    let (u, sp, _) = svd_parts(jac)?;
    let sp_max = sp.first().copied().unwrap_or(0.0);
    let keep_p: Vec<usize> =
        (0..sp.len()).filter(|&k| sp[k] > RANK_RCOND * sp_max && sp[k] > 0.0).collect();
    let p = keep_p.len();
    let ssr: f64 = r.iter().map(|x| x * x).sum();
    let studentized = (0..m)
        .map(|i| {
            if m <= p + 1 {
                return None;
            }
            let h: f64 = keep_p.iter().map(|&k| u[(i, k)] * u[(i, k)]).sum::<f64>().min(1.0);
            if h >= 1.0 - 1e-12 {
                return None;
            }
            let rest = (ssr - r[i] * r[i] / (1.0 - h)).max(0.0) / (m - p - 1) as f64;
            let s_i = rest.sqrt().max(SD_FLOOR);
            Some(r[i] / (s_i * (1.0 - h).sqrt()))
        })
        .collect();

    Some(Analysis {
        singular_values: s,
        sd,
        dof,
        se_x,
        cov_x,
        unprojected_se_x,
        correlation,
        unidentified,
        studentized,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fit::SplitMix64;

    /// A straight line fitted to noisy samples: over many noise draws the errors of the
    /// estimates, in units of their standard errors, have unit variance.
    #[test]
    fn standard_errors_match_the_spread_of_estimates_over_noise_draws() {
        let t: Vec<f64> = (0..40).map(|i| i as f64 / 10.0).collect();
        let jac = Mat::<f64>::from_fn(t.len(), 2, |i, j| if j == 0 { 1.0 } else { t[i] });
        let mut sum_z2 = [0.0; 2];
        let draws = 2000;
        let mut rng = SplitMix64::new(11);
        for _ in 0..draws {
            let noise: Vec<f64> = t.iter().map(|_| 0.1 * rng.normal()).collect();
            // Least squares for y = 1 + 2t + noise, by the normal equations of a 2×2 (exact
            // here, and independent of the code under test).
            let (n, st, stt) =
                (t.len() as f64, t.iter().sum::<f64>(), t.iter().map(|x| x * x).sum::<f64>());
            let y: Vec<f64> = t.iter().zip(&noise).map(|(x, e)| 1.0 + 2.0 * x + e).collect();
            let (sy, sty) =
                (y.iter().sum::<f64>(), t.iter().zip(&y).map(|(x, v)| x * v).sum::<f64>());
            let det = n * stt - st * st;
            let b = (n * sty - st * sy) / det;
            let a = (sy - b * st) / n;
            let r: Vec<f64> = t.iter().zip(&y).map(|(x, v)| a + b * x - v).collect();
            let an =
                analyse(&jac, &r, Loss::Linear, 1.0, &["a", "b"], &[false, false], &[false; 2])
                    .unwrap();
            for (k, est) in [a - 1.0, b - 2.0].into_iter().enumerate() {
                let z = est / an.se_x[k].unwrap();
                sum_z2[k] += z * z;
            }
        }
        for s in sum_z2 {
            let rms = (s / draws as f64).sqrt();
            assert!((rms - 1.0).abs() < 0.05, "rms z = {rms}");
        }
    }

    /// Two columns that differ by 1e-4 t² (a compensating pair the noise hides: s/σ ≈ 30 along
    /// their difference): each is flagged, and its message names the other as its partner, not
    /// itself; the well-determined intercept is not flagged and keeps its standard error.
    #[test]
    fn a_compensating_pair_is_flagged_each_naming_the_other() {
        let t: Vec<f64> = (0..40).map(|i| i as f64 / 10.0).collect();
        let cols = |i: usize, j: usize| match j {
            0 => 1.0,
            1 => t[i],
            _ => t[i] * (1.0 + 1e-4 * t[i]),
        };
        let jac = Mat::<f64>::from_fn(t.len(), 3, cols);
        let mut rng = SplitMix64::new(5);
        let r: Vec<f64> = t.iter().map(|_| 0.1 * rng.normal()).collect();
        let an = analyse(
            &jac,
            &r,
            Loss::Linear,
            1.0,
            &["alpha", "beta", "gamma"],
            &[false; 3],
            &[false; 3],
        )
        .unwrap();
        let weakest = an.singular_values[2];
        assert!(an.sd / weakest > 10.0, "s/σ = {}", an.sd / weakest);
        let why = |j: usize| an.unidentified[j].clone().unwrap_or_default();
        assert!(why(1).starts_with("it moves together with gamma along"), "{}", why(1));
        assert!(why(2).starts_with("it moves together with beta along"), "{}", why(2));
        assert_eq!((an.se_x[1], an.se_x[2]), (None, None));
        assert!(an.unidentified[0].is_none() && an.se_x[0].is_some(), "{:?}", an.unidentified[0]);
    }

    /// Externally studentized residuals of a straight line, against the hat matrix of its
    /// normal equations written out: `tᵢ = rᵢ / (s₍ᵢ₎ √(1 − hᵢᵢ))` with
    /// `s₍ᵢ₎² = (SSR − rᵢ²/(1 − hᵢᵢ)) / (m − p − 1)`; with `m = p + 1` points no degree of
    /// freedom is left once a point is deleted, and none is reported.
    #[test]
    fn studentized_residuals_are_the_deleted_point_formula_and_need_a_spare_point() {
        let line = |t: &[f64], r: &[f64]| {
            let jac = Mat::<f64>::from_fn(t.len(), 2, |i, j| if j == 0 { 1.0 } else { t[i] });
            analyse(&jac, r, Loss::Linear, 1.0, &["a", "b"], &[false; 2], &[false; 2]).unwrap()
        };
        // Three points, two parameters: m − p − 1 = 0.
        let an = line(&[0.0, 1.0, 3.0], &[0.1, -0.2, 0.05]);
        assert!(an.studentized.iter().all(Option::is_none), "{:?}", an.studentized);
        // Five points, with the hat values hᵢᵢ = (Σt² − 2tᵢΣt + m tᵢ²)/det of the line.
        let t = [0.0, 1.0, 2.0, 3.0, 5.0];
        let r = [0.3, -0.5, 0.1, 0.4, -0.3];
        let (n, st, stt) = (5.0, t.iter().sum::<f64>(), t.iter().map(|x| x * x).sum::<f64>());
        let det = n * stt - st * st;
        let ssr: f64 = r.iter().map(|x| x * x).sum();
        let an = line(&t, &r);
        for i in 0..5 {
            let h = (stt - 2.0 * st * t[i] + n * t[i] * t[i]) / det;
            let s_i = ((ssr - r[i] * r[i] / (1.0 - h)) / (5.0 - 2.0 - 1.0)).sqrt();
            let want = r[i] / (s_i * (1.0 - h).sqrt());
            let got = an.studentized[i].unwrap();
            assert!((got - want).abs() < 1e-12 * want.abs(), "point {i}: {got} vs {want}");
        }
    }
}
