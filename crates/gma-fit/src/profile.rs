//! Profile-likelihood intervals: for one free coordinate, the interval around the optimum
//! where the sum of squares, minimised over the other coordinates with this one fixed (the
//! crate's own Levenberg–Marquardt iteration, `lm`), stays within `s² · χ²₁(0.683)` of its
//! minimum (`docs/calibration.md`, "What the numbers mean"). Unlike the standard error it
//! follows the model's nonlinearity: a direction along which the linearisation promises a
//! compensation that the model cannot deliver does not widen it.

use crate::lm::{self, Residuals, Settings};

/// `χ²₁(0.683)`: the quantile of the χ² distribution with one degree of freedom at the
/// probability of ±1 standard deviation of a normal distribution (0.6827), which is 1.
pub const PROFILE_LEVEL: f64 = 1.0;

/// How far from the optimum a profile is followed, in the fitted coordinate (a factor e³ in
/// log space, three times the scale in linear space); an end not reached within it (or
/// within the bounds) is reported as open.
pub const PROFILE_RANGE: f64 = 3.0;

/// An end is accepted when `√(ΔSSR / s²)` is within this of `√PROFILE_LEVEL`.
const END_TOLERANCE: f64 = 0.02;

/// Profile evaluations per side at most.
const MAX_EVALUATIONS: usize = 8;

/// The profile of one coordinate.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Profile {
    /// The lower end, in the coordinate (`None`: open, the profile stays below the level down
    /// to the bound or [`PROFILE_RANGE`], or a refit failed).
    pub lower: Option<f64>,
    /// The upper end, as `lower`.
    pub upper: Option<f64>,
    /// Every evaluation: the coordinate's value and `(SSR − SSR_min) / s²` there.
    pub points: Vec<(f64, f64)>,
    /// The lowest cost found on the way when it is below the optimum's (the optimum was not
    /// the minimum), with the coordinates where it was found.
    pub lower_cost: Option<(f64, Vec<f64>)>,
}

fn with_fixed(y: &[f64], j: usize, value: f64) -> Vec<f64> {
    let mut x = Vec::with_capacity(y.len() + 1);
    x.extend_from_slice(&y[..j]);
    x.push(value);
    x.extend_from_slice(&y[j..]);
    x
}

fn without<T: Copy>(x: &[T], j: usize) -> Vec<T> {
    x.iter().enumerate().filter(|&(i, _)| i != j).map(|(_, &v)| v).collect()
}

/// The profile of coordinate `j` around the optimum `x_hat` (cost `cost_hat`, noise level
/// `s2 = s²`), inside `bounds`. `se` is the coordinate's standard error (the first trial
/// distance) and `slope[i] = cov(i, j) / var(j)` the linear prediction of how the other
/// coordinates follow it (the refits' start).
#[allow(clippy::too_many_arguments)]
pub(crate) fn profile(
    f: &dyn Residuals,
    x_hat: &[f64],
    cost_hat: f64,
    bounds: &[(f64, f64)],
    j: usize,
    settings: &Settings,
    s2: f64,
    se: f64,
    slope: &[f64],
) -> Profile {
    let sub_bounds = without(bounds, j);
    let mut points = Vec::new();
    let mut lower_cost: Option<(f64, Vec<f64>)> = None;
    let mut ends = [None, None];
    for (side, sign) in [-1.0f64, 1.0].into_iter().enumerate() {
        let limit = PROFILE_RANGE.min(if sign < 0.0 {
            x_hat[j] - bounds[j].0
        } else {
            bounds[j].1 - x_hat[j]
        });
        // (NaN fails every comparison: no profile then either.)
        if [limit, se, s2].iter().any(|v| v.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater))
        {
            continue;
        }
        // The refit at distance t: the others start where the last refit on this side left
        // them, moved along the linear prediction.
        let mut last: (f64, Vec<f64>) = (0.0, x_hat.to_vec());
        let mut evaluate = |t: f64| -> Option<f64> {
            let value = x_hat[j] + sign * t;
            let start: Vec<f64> = (0..x_hat.len())
                .filter(|&i| i != j)
                .map(|i| {
                    let y = last.1[i] + slope[i] * sign * (t - last.0);
                    y.clamp(bounds[i].0, bounds[i].1)
                })
                .collect();
            let sub = |y: &[f64]| f.eval(&with_fixed(y, j, value));
            let out = lm::minimize(&sub, &start, &sub_bounds, settings);
            if !out.cost.is_finite() {
                return None;
            }
            let x = with_fixed(&out.x, j, value);
            if out.cost < cost_hat && lower_cost.as_ref().is_none_or(|(c, _)| out.cost < *c) {
                lower_cost = Some((out.cost, x.clone()));
            }
            let delta = 2.0 * (out.cost - cost_hat) / s2;
            points.push((value, delta));
            last = (t, x);
            Some(delta)
        };
        // √(ΔSSR/s²) is linear in t for a quadratic profile: secant steps through the
        // origin until the level is bracketed, then interpolation inside the bracket.
        let target = PROFILE_LEVEL.sqrt();
        let mut below = (0.0, 0.0);
        let mut above: Option<(f64, f64)> = None;
        let mut t = se.min(limit);
        let mut end = None;
        for _ in 0..MAX_EVALUATIONS {
            let Some(delta) = evaluate(t) else { break };
            let z = delta.max(0.0).sqrt();
            if (z - target).abs() <= END_TOLERANCE {
                end = Some(t);
                break;
            }
            if z < target {
                below = (t, z);
                if t >= limit {
                    break;
                }
            } else {
                above = Some((t, z));
            }
            t = match above {
                Some((ta, za)) => below.0 + (target - below.1) * (ta - below.0) / (za - below.1),
                None if z > 0.0 => (t * target / z).min(4.0 * t),
                None => 4.0 * t,
            }
            .min(limit);
        }
        if end.is_none() {
            // Out of evaluations with a bracket: its interpolation.
            if let Some((ta, za)) = above {
                end = Some(below.0 + (target - below.1) * (ta - below.0) / (za - below.1));
            }
        }
        ends[side] = end.map(|t| x_hat[j] + sign * t);
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    Profile { lower: ends[0], upper: ends[1], points, lower_cost }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Loss;
    use crate::fit::SplitMix64;
    use crate::stats;
    use faer::Mat;

    fn settings(dof: usize) -> Settings {
        Settings {
            max_iterations: 200,
            ftol: 1e-12,
            xtol: 1e-10,
            gtol: 1e-10,
            diff_step: 1e-7,
            loss: Loss::Linear,
            f_scale: 1.0,
            stat_tol: 1e-4,
            dof,
        }
    }

    /// Noise of standard deviation `sd` with its components along `basis` removed (so that
    /// the fit's optimum is known exactly).
    fn noise_orthogonal_to(m: usize, sd: f64, basis: &[&[f64]], seed: u64) -> Vec<f64> {
        let mut rng = SplitMix64::new(seed);
        let mut e: Vec<f64> = (0..m).map(|_| sd * rng.normal()).collect();
        // Gram–Schmidt on the basis, then project out.
        let mut q: Vec<Vec<f64>> = Vec::new();
        for b in basis {
            let mut v = b.to_vec();
            for u in &q {
                let d: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
                v.iter_mut().zip(u).for_each(|(a, b)| *a -= d * b);
            }
            let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
            q.push(v.into_iter().map(|a| a / norm).collect());
        }
        for u in &q {
            let d: f64 = e.iter().zip(u).map(|(a, b)| a * b).sum();
            e.iter_mut().zip(u).for_each(|(a, b)| *a -= d * b);
        }
        e
    }

    fn dot(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).map(|(x, y)| x * y).sum()
    }

    /// A model with a weak direction that cannot compensate: `y = x₀ φ₀ + ε sin(x₁) φ₁`, with
    /// `φ₁` correlated 0.97 with `φ₀` and `ε‖φ₁‖` a tenth of the noise. At the optimum
    /// (`x₁ = 0`) the linearisation says `x₁` can follow any change of `x₀` (its standard
    /// deviation is about 40), which makes the plain pseudo-inverse's standard error of `x₀`
    /// 1/√(1 − 0.97²) = 4.1 times `s/‖φ₀‖`; but `ε sin x₁` is bounded by ε, so the profile of
    /// `x₀` is that of `x₀` alone, slightly widened: `s/‖φ₀‖ · (1 + O(ε‖φ₁‖/s))`.
    #[test]
    fn the_projected_standard_error_matches_the_profile_of_a_problem_with_a_weak_direction() {
        let m = 100;
        let t: Vec<f64> = (0..m).map(|i| i as f64 / (m - 1) as f64).collect();
        let phi0: Vec<f64> = t.iter().map(|&t| 1.0 + t).collect();
        // φ₁ = φ₀ + a multiple of a function orthogonal to it, for a cosine of 0.97.
        let other: Vec<f64> = t.iter().map(|&t| (6.0 * t).cos()).collect();
        let along = dot(&other, &phi0) / dot(&phi0, &phi0);
        let perp: Vec<f64> = other.iter().zip(&phi0).map(|(o, p)| o - along * p).collect();
        let (n0, np) = (dot(&phi0, &phi0).sqrt(), dot(&perp, &perp).sqrt());
        let rho: f64 = 0.97;
        let c = (1.0 - rho * rho).sqrt() / rho * n0 / np;
        let phi1: Vec<f64> = phi0.iter().zip(&perp).map(|(p, q)| p + c * q).collect();
        let n1 = dot(&phi1, &phi1).sqrt();
        assert!((dot(&phi0, &phi1) / (n0 * n1) - rho).abs() < 1e-12);
        let sd = 0.01;
        let eps = 0.1 * sd / n1;
        let noise = noise_orthogonal_to(m, sd, &[&phi0, &phi1], 5);
        let truth = [0.7, 0.0];
        let data: Vec<f64> = (0..m)
            .map(|i| truth[0] * phi0[i] + eps * truth[1].sin() * phi1[i] + noise[i])
            .collect();
        let model = |x: &[f64]| -> Option<Vec<f64>> {
            Some((0..m).map(|i| x[0] * phi0[i] + eps * x[1].sin() * phi1[i] - data[i]).collect())
        };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let bounds = [inf, (-2.0, 2.0)];
        let s = settings(m - 2);
        let out = lm::minimize(&model, &[0.5, 0.0], &bounds, &s);
        assert!(out.status.converged(), "{:?}", out.status);
        // The optimum is the truth: the noise has no component the model can follow.
        assert!((out.x[0] - truth[0]).abs() < 1e-6 && out.x[1].abs() < 1e-3, "{:?}", out.x);
        let jac = lm::jacobian(&model, &out.x, &out.r, &bounds, 1e-7).unwrap();
        let an = stats::analyse(
            &jac,
            &out.r,
            Loss::Linear,
            1.0,
            &["x0", "x1"],
            &[false; 2],
            &[false; 2],
        )
        .unwrap();
        let s_fit = an.sd;
        assert!((s_fit / (dot(&noise, &noise) / (m - 2) as f64).sqrt() - 1.0).abs() < 1e-9);
        // x₁ is not determined; x₀ is, with the standard error of x₀ alone, s/‖φ₀‖.
        assert!(an.unidentified[1].is_some() && an.unidentified[0].is_none());
        let se = an.se_x[0].unwrap();
        let alone = s_fit / n0;
        assert!((se / alone - 1.0).abs() < 0.01, "se {se} vs s/‖φ₀‖ {alone}");
        // The plain pseudo-inverse leaks the weak direction into it: 1/√(1 − ρ²) times.
        let plain = an.unprojected_se_x[0].unwrap();
        let leak = 1.0 / (1.0 - rho * rho).sqrt();
        assert!((plain / alone / leak - 1.0).abs() < 0.01, "{plain} vs {}", alone * leak);

        let cost_hat = out.cost;
        let p = profile(&model, &out.x, cost_hat, &bounds, 0, &s, s_fit * s_fit, se, &[0.0; 2]);
        let (lo, hi) = (p.lower.unwrap(), p.upper.unwrap());
        // The closed form of the profile: with x₀ = x̂₀ + d, ΔSSR(d) = min over |a| ≤ ε of
        // ‖d φ₀ + a φ₁‖², a = −d ρ‖φ₀‖/‖φ₁‖ while it is within ±ε, ∓ε beyond.
        let delta = |d: f64| -> f64 {
            let a = (-d * rho * n0 / n1).clamp(-eps, eps);
            let v: Vec<f64> = phi0.iter().zip(&phi1).map(|(p, q)| d * p + a * q).collect();
            dot(&v, &v) / (s_fit * s_fit)
        };
        // Its ends, by bisection.
        let end = |sign: f64| -> f64 {
            let (mut a, mut b) = (0.0, 10.0 * se);
            for _ in 0..100 {
                let c = 0.5 * (a + b);
                if delta(sign * c) < PROFILE_LEVEL { a = c } else { b = c }
            }
            0.5 * (a + b)
        };
        let (want_lo, want_hi) = (out.x[0] - end(-1.0), out.x[0] + end(1.0));
        assert!(((lo - want_lo) / se).abs() < 0.03, "lower {lo} vs {want_lo}");
        assert!(((hi - want_hi) / se).abs() < 0.03, "upper {hi} vs {want_hi}");
        // The reported standard error matches the profile's half-width within 20 %.
        let half = 0.5 * (hi - lo);
        assert!((se / half - 1.0).abs() < 0.2, "se {se} vs profile half-width {half}");
        assert!((plain / half - 1.0).abs() > 2.0, "the plain pseudo-inverse does not");
        assert!(p.lower_cost.is_none());
    }

    /// For a linear model the profile is exact: its half-width is the standard error.
    #[test]
    fn a_linear_model_s_profile_is_its_standard_error() {
        let m = 40;
        let t: Vec<f64> = (0..m).map(|i| i as f64 / 10.0).collect();
        let mut rng = SplitMix64::new(3);
        let data: Vec<f64> = t.iter().map(|&t| 1.0 + 2.0 * t + 0.1 * rng.normal()).collect();
        let line = |x: &[f64]| -> Option<Vec<f64>> {
            Some(t.iter().zip(&data).map(|(&t, &y)| x[0] + x[1] * t - y).collect())
        };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let s = settings(m - 2);
        let out = lm::minimize(&line, &[0.0, 0.0], &[inf; 2], &s);
        assert!(out.status.converged(), "{:?}", out.status);
        let jac = Mat::<f64>::from_fn(m, 2, |i, j| if j == 0 { 1.0 } else { t[i] });
        let an =
            stats::analyse(&jac, &out.r, Loss::Linear, 1.0, &["a", "b"], &[false; 2], &[false; 2])
                .unwrap();
        for j in 0..2 {
            let se = an.se_x[j].unwrap();
            let slope: Vec<f64> = (0..2).map(|i| an.cov_x[i][j] / an.cov_x[j][j]).collect();
            let sd2 = an.sd * an.sd;
            let p = profile(&line, &out.x, out.cost, &[inf; 2], j, &s, sd2, se, &slope);
            let (lo, hi) = (p.lower.unwrap(), p.upper.unwrap());
            // Symmetric, ±se, to the end tolerance.
            assert!(((out.x[j] - lo) / se - 1.0).abs() < END_TOLERANCE, "{lo}");
            assert!(((hi - out.x[j]) / se - 1.0).abs() < END_TOLERANCE, "{hi}");
        }
    }

    /// An end beyond a bound is open.
    #[test]
    fn an_end_beyond_the_bound_is_open() {
        let line = |x: &[f64]| -> Option<Vec<f64>> {
            Some((0..10).map(|i| x[0] - 1.0 + if i % 2 == 0 { 0.1 } else { -0.1 }).collect())
        };
        let bounds = [(0.98, 2.0)];
        let s = settings(9);
        let out = lm::minimize(&line, &[1.5], &bounds, &s);
        assert!((out.x[0] - 1.0).abs() < 3e-4, "{:?}", out.x);
        // SSR = 10 (x − 1)² + 0.1: s² = 0.1/9, se = s/√10 = 0.0333, so the lower end would
        // be at 0.9667, below the bound.
        let s2: f64 = 0.1 / 9.0;
        let se = (s2 / 10.0).sqrt();
        let p = profile(&line, &out.x, out.cost, &bounds, 0, &s, s2, se, &[0.0]);
        assert_eq!(p.lower, None, "{:?}", p.points);
        assert!((p.upper.unwrap() - (1.0 + se)).abs() < END_TOLERANCE * se, "{:?}", p.upper);
    }
}
