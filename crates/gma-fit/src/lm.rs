//! A bounded Levenberg–Marquardt iteration for nonlinear least squares, with the linear
//! algebra of faer: each step solves the damped problem `min ‖Jδ + r‖² + λ‖δ‖²` through the
//! SVD of the Jacobian (never the normal equations), so that trying another damping costs no
//! new factorisation. Jacobian columns are forward differences computed in parallel (rayon
//! over the coordinates).
//!
//! - Coordinates: the caller's (`ln p` or `p/scale`, so that they are comparable); no column
//!   scaling. Directions whose singular value is below [`RANK_RCOND`] of the largest are
//!   numerically null (the Jacobian is a finite difference of simulations): no step is taken
//!   along them, which keeps parameters the data do not see from wandering.
//! - Damping: Nielsen's update (`λ ← λ·max(⅓, 1 − (2ρ − 1)³)` after a success, `λ ← λν`,
//!   `ν ← 2ν` after a failure), with `ρ` the ratio of actual to predicted reduction; a step
//!   longer than `MAX_STEP` in some coordinate (a factor e² in a log coordinate) is damped
//!   further until it is not.
//! - Bounds: a coordinate at a bound whose gradient pushes it out is held there for the step
//!   (an active set); the other coordinates take the damped step, which is then projected
//!   into the box. A failed evaluation (a simulation that does not complete, parameters that
//!   are not a valid law) counts as a failed step.
//! - Robust losses: residuals and Jacobian are rescaled as SciPy's `least_squares` does
//!   (`√(ρ' + 2ρ''z)` on the Jacobian rows), so the same loss gives the same iteration.
//! - Stops: SciPy's `ftol`, `xtol` and `gtol`, and a statistical one: an accepted step that
//!   lowers the cost by less than `stat_tol` of the noise level `cost/(m − n)`. Without it
//!   the iteration crawls for many iterations along directions the data barely see (a
//!   parameter that "switches off" as it goes to 0 or ∞), lowering the cost by parts in 10⁶.

use faer::Mat;
use rayon::prelude::*;

use crate::config::Loss;
use crate::stats::RANK_RCOND;

/// The largest change of any coordinate in one step.
pub(crate) const MAX_STEP: f64 = 2.0;

/// Settings of one minimisation.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Settings {
    pub max_iterations: usize,
    pub ftol: f64,
    pub xtol: f64,
    pub gtol: f64,
    pub diff_step: f64,
    pub loss: Loss,
    pub f_scale: f64,
    pub stat_tol: f64,
    pub dof: usize,
}

/// Why an iteration stopped.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// An accepted step lowered the cost by less than `ftol` of it.
    Ftol,
    /// An accepted step lowered the cost by less than `stat_tol` of the noise level
    /// `cost / (m − n)`.
    Noise,
    /// The step became shorter than `xtol` relative to the coordinates.
    Xtol,
    /// The scaled gradient fell below `gtol` relative to the residual norm.
    Gtol,
    /// The residuals are zero.
    ZeroResidual,
    /// No step lowered the cost, however damped.
    NoProgress,
    /// The iteration cap was reached.
    MaxIterations,
    /// The Jacobian could not be computed (a simulation failed on both sides of a point).
    JacobianFailed,
    /// The start could not be evaluated.
    StartFailed,
}

impl Status {
    /// Whether the iteration ended at a (local) optimum.
    pub fn converged(self) -> bool {
        matches!(
            self,
            Status::Ftol
                | Status::Noise
                | Status::Xtol
                | Status::Gtol
                | Status::ZeroResidual
                | Status::NoProgress
        )
    }
}

/// The result of one minimisation.
#[derive(Debug, Clone)]
pub(crate) struct Outcome {
    pub x: Vec<f64>,
    /// The plain residuals at `x`.
    pub r: Vec<f64>,
    pub cost: f64,
    pub iterations: usize,
    pub status: Status,
}

/// The residual function of the coordinates; `None` when it cannot be evaluated there.
pub(crate) trait Residuals: Sync {
    fn eval(&self, x: &[f64]) -> Option<Vec<f64>>;
}

impl<F: Fn(&[f64]) -> Option<Vec<f64>> + Sync> Residuals for F {
    fn eval(&self, x: &[f64]) -> Option<Vec<f64>> {
        self(x)
    }
}

fn finite(r: Option<Vec<f64>>) -> Option<Vec<f64>> {
    r.filter(|v| v.iter().all(|x| x.is_finite()))
}

/// The forward-difference Jacobian at `x` (with residuals `r`), one column per coordinate in
/// parallel; a step that would leave the box (or fails) is taken backwards instead.
pub(crate) fn jacobian(
    f: &dyn Residuals,
    x: &[f64],
    r: &[f64],
    bounds: &[(f64, f64)],
    h: f64,
) -> Option<Mat<f64>> {
    let columns: Vec<Option<Vec<f64>>> = (0..x.len())
        .into_par_iter()
        .map(|j| {
            let try_step = |step: f64| -> Option<Vec<f64>> {
                let mut y = x.to_vec();
                y[j] += step;
                if y[j] < bounds[j].0 || y[j] > bounds[j].1 {
                    return None;
                }
                let ry = finite(f.eval(&y))?;
                Some(ry.iter().zip(r).map(|(a, b)| (a - b) / step).collect())
            };
            try_step(h).or_else(|| try_step(-h))
        })
        .collect();
    let m = r.len();
    let mut jac = Mat::<f64>::zeros(m, x.len());
    for (j, col) in columns.into_iter().enumerate() {
        let col = col?;
        for i in 0..m {
            jac[(i, j)] = col[i];
        }
    }
    Some(jac)
}

/// Residuals and Jacobian rescaled for a robust loss (SciPy's `scale_for_robust_loss_function`).
fn robust_scale(loss: Loss, fs: f64, r: &[f64], jac: &Mat<f64>) -> (Vec<f64>, Mat<f64>) {
    if loss == Loss::Linear {
        return (r.to_vec(), jac.clone());
    }
    let mut rs = r.to_vec();
    let mut js = jac.clone();
    for i in 0..r.len() {
        let z = (r[i] / fs) * (r[i] / fs);
        let [_, d1, d2] = loss.rho(z);
        let scale = (d1 + 2.0 * d2 * z).max(f64::EPSILON).sqrt();
        rs[i] = r[i] * d1 / scale;
        for j in 0..js.ncols() {
            js[(i, j)] *= scale;
        }
    }
    (rs, js)
}

/// Minimises `½ f² Σ ρ((rᵢ/f)²)` from `x0` inside `bounds`.
pub(crate) fn minimize(
    f: &dyn Residuals,
    x0: &[f64],
    bounds: &[(f64, f64)],
    s: &Settings,
) -> Outcome {
    let n = x0.len();
    let mut x: Vec<f64> = x0.iter().zip(bounds).map(|(&v, &(lo, hi))| v.clamp(lo, hi)).collect();
    let cost_of = |r: &[f64]| crate::problem::cost(s.loss, s.f_scale, r);
    let Some(mut r) = finite(f.eval(&x)) else {
        return Outcome {
            x,
            r: Vec::new(),
            cost: f64::INFINITY,
            iterations: 0,
            status: Status::StartFailed,
        };
    };
    let mut cost = cost_of(&r);
    let mut lambda = -1.0;
    let mut nu = 2.0;
    for iteration in 0..s.max_iterations {
        if cost == 0.0 {
            return Outcome { x, r, cost, iterations: iteration, status: Status::ZeroResidual };
        }
        let Some(jac) = jacobian(f, &x, &r, bounds, s.diff_step) else {
            return Outcome { x, r, cost, iterations: iteration, status: Status::JacobianFailed };
        };
        let (rs, js) = robust_scale(s.loss, s.f_scale, &r, &jac);
        let m = rs.len();
        let gradient: Vec<f64> = (0..n).map(|j| (0..m).map(|i| js[(i, j)] * rs[i]).sum()).collect();
        let column_norm: Vec<f64> =
            (0..n).map(|j| (0..m).map(|i| js[(i, j)] * js[(i, j)]).sum::<f64>().sqrt()).collect();
        // Coordinates held at a bound this step: at the bound, pushed outwards by −g. A
        // coordinate the residuals do not depend on at all is held too.
        let active: Vec<usize> = (0..n)
            .filter(|&j| {
                let (lo, hi) = bounds[j];
                !((x[j] <= lo && gradient[j] > 0.0) || (x[j] >= hi && gradient[j] < 0.0))
                    && column_norm[j] > 0.0
            })
            .collect();
        let r_norm = rs.iter().map(|v| v * v).sum::<f64>().sqrt();
        let g_scaled =
            active.iter().map(|&j| (gradient[j] / column_norm[j]).abs()).fold(0.0, f64::max);
        if active.is_empty() || g_scaled <= s.gtol * r_norm {
            return Outcome { x, r, cost, iterations: iteration, status: Status::Gtol };
        }
        let reduced = Mat::<f64>::from_fn(m, active.len(), |i, k| js[(i, active[k])]);
        let Ok(svd) = reduced.thin_svd() else {
            return Outcome { x, r, cost, iterations: iteration, status: Status::JacobianFailed };
        };
        let (u, v) = (svd.U(), svd.V());
        let sv: Vec<f64> = (0..active.len()).map(|k| svd.S().column_vector()[k]).collect();
        let s_max = sv.first().copied().unwrap_or(0.0);
        // Directions below the rank threshold are numerically null (the Jacobian is a finite
        // difference): no step is taken along them.
        let kept: Vec<usize> = (0..sv.len()).filter(|&k| sv[k] > RANK_RCOND * s_max).collect();
        let ur: Vec<f64> =
            (0..active.len()).map(|k| (0..m).map(|i| u[(i, k)] * rs[i]).sum()).collect();
        let lambda_min = f64::EPSILON * s_max * s_max;
        if lambda < 0.0 {
            lambda = 1e-3 * s_max * s_max;
        }
        loop {
            lambda = lambda.max(lambda_min);
            // δ = −Σ_k v_k s_k/(s_k² + λ) (u_kᵀ r) over the kept directions; a step longer
            // than MAX_STEP in some coordinate is damped further until it is not.
            let step = loop {
                let mut step = vec![0.0; n];
                for (a, &j) in active.iter().enumerate() {
                    step[j] = -kept
                        .iter()
                        .map(|&k| v[(a, k)] * sv[k] / (sv[k] * sv[k] + lambda) * ur[k])
                        .sum::<f64>();
                }
                let longest = step.iter().fold(0.0f64, |a, b| a.max(b.abs()));
                if longest <= MAX_STEP || !lambda.is_finite() {
                    break step;
                }
                lambda *= 4.0;
            };
            let trial: Vec<f64> =
                (0..n).map(|j| (x[j] + step[j]).clamp(bounds[j].0, bounds[j].1)).collect();
            let taken: Vec<f64> = (0..n).map(|j| trial[j] - x[j]).collect();
            let step_norm = taken.iter().map(|d| d * d).sum::<f64>().sqrt();
            let x_norm = x.iter().map(|d| d * d).sum::<f64>().sqrt();
            if step_norm <= s.xtol * (s.xtol + x_norm) {
                return Outcome { x, r, cost, iterations: iteration + 1, status: Status::Xtol };
            }
            // Predicted reduction of the (rescaled) linear model.
            let predicted: f64 = {
                let lin: Vec<f64> = (0..m)
                    .map(|i| rs[i] + (0..n).map(|j| js[(i, j)] * taken[j]).sum::<f64>())
                    .collect();
                0.5 * (rs.iter().map(|v| v * v).sum::<f64>()
                    - lin.iter().map(|v| v * v).sum::<f64>())
            };
            let evaluated = finite(f.eval(&trial));
            let new_cost = evaluated.as_deref().map_or(f64::INFINITY, cost_of);
            let actual = cost - new_cost;
            let rho = if predicted > 0.0 { actual / predicted } else { -1.0 };
            if actual > 0.0 && rho > 1e-4 {
                let r_new = evaluated.expect("a finite cost has residuals");
                let reduction = actual / cost;
                x = trial;
                r = r_new;
                cost = new_cost;
                lambda *= (1.0 / 3.0f64).max(1.0 - (2.0 * rho - 1.0).powi(3));
                nu = 2.0;
                if reduction < s.ftol && rho > 0.25 {
                    return Outcome { x, r, cost, iterations: iteration + 1, status: Status::Ftol };
                }
                // The statistical stop: the step lowered the cost by less than `stat_tol`
                // of the noise level cost/(m − n) (one residual's share of it), a change the
                // data cannot tell from noise.
                if s.dof > 0 && actual < s.stat_tol * cost / s.dof as f64 {
                    return Outcome {
                        x,
                        r,
                        cost,
                        iterations: iteration + 1,
                        status: Status::Noise,
                    };
                }
                break;
            }
            lambda *= nu;
            nu *= 2.0;
            if !lambda.is_finite() || lambda > 1e16 * s_max * s_max {
                return Outcome {
                    x,
                    r,
                    cost,
                    iterations: iteration + 1,
                    status: Status::NoProgress,
                };
            }
        }
    }
    Outcome { x, r, cost, iterations: s.max_iterations, status: Status::MaxIterations }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(loss: Loss) -> Settings {
        Settings {
            max_iterations: 200,
            ftol: 1e-14,
            xtol: 1e-14,
            gtol: 1e-14,
            diff_step: 1e-7,
            loss,
            f_scale: 0.1,
            stat_tol: 0.0,
            dof: 0,
        }
    }

    /// The exponential decay y = a exp(−b t) + c, sampled without noise.
    fn decay(x: &[f64]) -> Option<Vec<f64>> {
        let (a, b, c) = (x[0], x[1], x[2]);
        Some(
            (0..30)
                .map(|i| {
                    let t = i as f64 * 0.2;
                    let data = 2.0 * (-1.3 * t).exp() + 0.5;
                    a * (-b * t).exp() + c - data
                })
                .collect(),
        )
    }

    #[test]
    fn recovers_a_zero_residual_fit() {
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let out = minimize(&decay, &[1.0, 0.5, 0.0], &[inf; 3], &settings(Loss::Linear));
        assert!(out.status.converged(), "{:?}", out.status);
        for (got, want) in out.x.iter().zip([2.0, 1.3, 0.5]) {
            assert!((got - want).abs() < 1e-8, "{got} vs {want}");
        }
    }

    #[test]
    fn rosenbrock_reaches_its_minimum() {
        // r = (10(y − x²), 1 − x): the classic curved valley, minimum at (1, 1).
        let rosen = |x: &[f64]| Some(vec![10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]]);
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let out = minimize(&rosen, &[-1.2, 1.0], &[inf; 2], &settings(Loss::Linear));
        assert!((out.x[0] - 1.0).abs() < 1e-7 && (out.x[1] - 1.0).abs() < 1e-7, "{:?}", out.x);
    }

    #[test]
    fn an_active_bound_holds_and_the_rest_is_optimal() {
        // Minimum at (2, 1.3, 0.5); with c ≤ 0.2 the optimum sits on the bound, and a and b
        // are the constrained optimum, which a fine grid scan around it cannot beat.
        let b = [(f64::NEG_INFINITY, f64::INFINITY), (0.0, 10.0), (f64::NEG_INFINITY, 0.2)];
        let out = minimize(&decay, &[1.0, 0.5, 0.0], &b, &settings(Loss::Linear));
        assert_eq!(out.x[2], 0.2);
        let cost = |x: &[f64]| 0.5 * decay(x).unwrap().iter().map(|v| v * v).sum::<f64>();
        let best = cost(&out.x);
        for da in [-1e-3, 0.0, 1e-3] {
            for db in [-1e-3, 0.0, 1e-3] {
                let y = [out.x[0] + da, out.x[1] + db, 0.2];
                assert!(cost(&y) >= best * (1.0 - 1e-12), "{y:?} beats {:?}", out.x);
            }
        }
    }

    #[test]
    fn soft_l1_ignores_one_wild_point_that_pulls_linear_least_squares() {
        // A straight line with one point 5 off: soft_l1 (f = 0.1) stays on the line.
        let line = |x: &[f64]| {
            Some(
                (0..20)
                    .map(|i| {
                        let t = i as f64;
                        let data = 1.0 + 0.5 * t + if i == 7 { 5.0 } else { 0.0 };
                        x[0] + x[1] * t - data
                    })
                    .collect::<Vec<f64>>(),
            )
        };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let robust = minimize(&line, &[0.0, 0.0], &[inf; 2], &settings(Loss::SoftL1));
        let plain = minimize(&line, &[0.0, 0.0], &[inf; 2], &settings(Loss::Linear));
        assert!(
            (robust.x[0] - 1.0).abs() < 0.02 && (robust.x[1] - 0.5).abs() < 0.002,
            "{:?}",
            robust.x
        );
        // Linear least squares moves the intercept by about 5/20 (minus the slope's share).
        assert!((plain.x[0] - 1.0).abs() > 0.1, "{:?}", plain.x);
    }

    #[test]
    fn failed_evaluations_are_rejected_steps() {
        // The residual is undefined for x < 0.5; the minimum of (x − 0.25)² restricted to
        // where it is defined is at the edge, and the iteration never returns NaN.
        let f = |x: &[f64]| if x[0] < 0.5 { None } else { Some(vec![x[0] - 0.25]) };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let out = minimize(&f, &[3.0], &[inf], &settings(Loss::Linear));
        assert!(out.x[0] >= 0.5 && out.x[0] < 0.51, "{:?} {:?}", out.x, out.status);
        assert!(out.cost.is_finite());
    }
}
