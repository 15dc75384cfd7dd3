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

/// A parameter whose component in a null direction of the Jacobian exceeds this moves freely
/// along that direction.
pub const NULL_COMPONENT: f64 = 0.05;

/// A parameter whose standard error in its coordinate exceeds this (a factor e for a log
/// coordinate, 100 % of the scale for a linear one) is not determined by the data.
pub const MAX_COORDINATE_ERROR: f64 = 1.0;

/// Below this, a residual standard deviation (void ratio) is round-off of the simulations, and
/// no point is flagged against it.
pub const SD_FLOOR: f64 = 1e-10;

/// The analysis of a Jacobian at an optimum.
#[derive(Debug, Clone)]
pub(crate) struct Analysis {
    /// Singular values of the (loss-weighted) Jacobian in the fitted coordinates.
    pub singular_values: Vec<f64>,
    /// Residual standard deviation `s` (loss-weighted).
    pub sd: f64,
    /// Degrees of freedom `m − n`.
    pub dof: usize,
    /// Standard errors in the fitted coordinates (`None`: not determined).
    pub se_x: Vec<Option<f64>>,
    /// Correlations (`None` where either parameter has no standard error: it lies in a null
    /// direction or the residuals do not depend on it).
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
/// `names` name the coordinates in messages; `log` says which are log coordinates.
pub(crate) fn analyse(
    jac: &Mat<f64>,
    r: &[f64],
    loss: Loss,
    f_scale: f64,
    names: &[&str],
    log: &[bool],
) -> Option<Analysis> {
    let (m, n) = (jac.nrows(), jac.ncols());
    // IRLS weights of the loss at the optimum: w = ρ'(z).
    let w: Vec<f64> =
        r.iter().map(|&ri| loss.rho((ri / f_scale) * (ri / f_scale))[1].max(0.0)).collect();
    let jw = Mat::<f64>::from_fn(m, n, |i, j| w[i].sqrt() * jac[(i, j)]);
    let dof = m.saturating_sub(n);
    let ssr_w: f64 = r.iter().zip(&w).map(|(ri, wi)| wi * ri * ri).sum();
    let sd = if dof > 0 { (ssr_w / dof as f64).sqrt() } else { f64::NAN };

    let (_, s, v) = svd_parts(&jw)?;
    let s_max = s.first().copied().unwrap_or(0.0);
    let kept: Vec<bool> = s.iter().map(|&sk| sk > RANK_RCOND * s_max && sk > 0.0).collect();
    let column_norms: Vec<f64> =
        (0..n).map(|j| (0..m).map(|i| jw[(i, j)] * jw[(i, j)]).sum::<f64>().sqrt()).collect();
    let largest = column_norms.iter().copied().fold(0.0, f64::max);

    let mut unidentified: Vec<Option<String>> = vec![None; n];
    for j in 0..n {
        let unit = if log[j] { "ln " } else { "" };
        if column_norms[j] <= ZERO_COLUMN * largest || column_norms[j] == 0.0 {
            unidentified[j] = Some(format!(
                "the residuals do not change with it (|∂r/∂{unit}{}| = {:.1e}, {:.1e} of the \
                 largest column): the test does not see it",
                names[j],
                column_norms[j],
                if largest > 0.0 { column_norms[j] / largest } else { 0.0 }
            ));
            continue;
        }
        for k in 0..s.len() {
            if kept[k] || v[(j, k)].abs() <= NULL_COMPONENT {
                continue;
            }
            let partners: Vec<&str> = (0..n)
                .filter(|&i| i != j && v[(i, k)].abs() > NULL_COMPONENT)
                .map(|i| names[i])
                .collect();
            let with = if partners.is_empty() {
                String::new()
            } else {
                format!(" together with {}", partners.join(", "))
            };
            unidentified[j] = Some(format!(
                "it moves{with} along a direction the residuals do not see (singular value \
                 {:.1e}, {:.1e} of the largest)",
                s[k],
                if s_max > 0.0 { s[k] / s_max } else { 0.0 }
            ));
            break;
        }
    }

    // Covariance s² V S⁺² Vᵀ over the kept singular values.
    let cov = |a: usize, b: usize| -> f64 {
        (0..s.len())
            .filter(|&k| kept[k])
            .map(|k| v[(a, k)] * v[(b, k)] / (s[k] * s[k]))
            .sum::<f64>()
            * sd
            * sd
    };
    let mut se_x: Vec<Option<f64>> = (0..n)
        .map(|j| {
            if unidentified[j].is_some() || !sd.is_finite() { None } else { Some(cov(j, j).sqrt()) }
        })
        .collect();
    let correlation: Vec<Vec<Option<f64>>> = (0..n)
        .map(|a| {
            (0..n)
                .map(|b| match (se_x[a], se_x[b]) {
                    (Some(sa), Some(sb)) if sa > 0.0 && sb > 0.0 => {
                        Some((cov(a, b) / (sa * sb)).clamp(-1.0, 1.0))
                    }
                    (Some(_), Some(_)) if a == b => Some(1.0),
                    _ => None,
                })
                .collect()
        })
        .collect();
    for j in 0..n {
        let Some(se) = se_x[j] else { continue };
        if se <= MAX_COORDINATE_ERROR {
            continue;
        }
        let what = if log[j] {
            format!(
                "its standard error in ln {} is {se:.2}: known only within a factor e^{se:.1} \
                 either way",
                names[j]
            )
        } else {
            format!("its standard error is {:.0} % of its scale", 100.0 * se)
        };
        let partner = (0..n)
            .filter(|&k| k != j)
            .filter_map(|k| correlation[j][k].map(|c| (k, c)))
            .max_by(|a, b| a.1.abs().total_cmp(&b.1.abs()));
        let with = match partner {
            Some((k, c)) if c.abs() > 0.9 => {
                format!("; it trades off against {} (correlation {c:+.4})", names[k])
            }
            _ => String::new(),
        };
        unidentified[j] = Some(format!("{what}{with}"));
    }
    for j in 0..n {
        if unidentified[j].is_some() {
            se_x[j] = None;
        }
    }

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

    Some(Analysis { singular_values: s, sd, dof, se_x, correlation, unidentified, studentized })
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
            let an = analyse(&jac, &r, Loss::Linear, 1.0, &["a", "b"], &[false, false]).unwrap();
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
}
