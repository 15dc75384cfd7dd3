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
//! - Stops: converged only where the projected gradient is small, judged without units (see
//!   [`Stationarity`]): the Gauss–Newton step over the free coordinates is shorter than
//!   `xtol` in every coordinate, or the decrease of the sum of squares it promises is below
//!   `stat_tol` of the noise level `s² = 2 cost/(m − n)`, or the residual's cosine with the
//!   span of the free columns is below `gtol`. Every other stop says why and is not
//!   "converged": an accepted step that lowered the cost by less than `ftol` of it (`Ftol`)
//!   or by less than `stat_tol · s²` (`Noise`: without it the iteration crawls for many
//!   iterations along directions the data barely see, a parameter that "switches off" as it
//!   goes to 0 or ∞), a damped step shorter than `xtol` in every coordinate (`Xtol`), no
//!   step lowering the cost however damped (`NoProgress`), the iteration cap. `Ftol` and
//!   `Noise` are decided at the next point's Jacobian: if that point is stationary, the
//!   iteration converged there.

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

/// Why an iteration stopped. Only [`Status::Converged`] and [`Status::ZeroResidual`] are a
/// (local) optimum; every other status says why the iteration stopped short of one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The projected gradient is small, in one of three unit-free senses (see
    /// [`Stationarity`]): the Gauss–Newton step is shorter than `xtol` in every coordinate, or
    /// the decrease of the sum of squares it promises is below `stat_tol` of the noise
    /// level `s²`, or the residual's cosine with the span of the free Jacobian columns is
    /// below `gtol`.
    Converged,
    /// The residuals are zero.
    ZeroResidual,
    /// Stopped, not converged: an accepted step lowered the cost by less than `ftol` of it,
    /// and the projected gradient is not small.
    Ftol,
    /// Stopped, not converged: an accepted step lowered the sum of squares by less than
    /// `stat_tol` of the noise level `s²`, and the projected gradient is not small (the
    /// iteration crawls along a direction the data barely see).
    Noise,
    /// Stopped, not converged: no step longer than `xtol` in some coordinate lowers the cost
    /// (the damped, bound-projected step shrank below it).
    Xtol,
    /// Stopped, not converged: no step lowered the cost, however damped.
    NoProgress,
    /// Stopped, not converged: the iteration cap was reached.
    MaxIterations,
    /// The Jacobian could not be computed (a simulation failed on both sides of a point).
    JacobianFailed,
    /// The start could not be evaluated.
    StartFailed,
}

impl Status {
    /// Whether the iteration ended at a (local) optimum: the projected gradient is small.
    pub fn converged(self) -> bool {
        matches!(self, Status::Converged | Status::ZeroResidual)
    }

    /// Its name in `fit.json`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Converged => "converged",
            Status::ZeroResidual => "zero_residual",
            Status::Ftol => "ftol",
            Status::Noise => "noise",
            Status::Xtol => "xtol",
            Status::NoProgress => "no_progress",
            Status::MaxIterations => "max_iterations",
            Status::JacobianFailed => "jacobian_failed",
            Status::StartFailed => "start_failed",
        }
    }
}

/// How far a point is from stationary, measured without units: the Gauss–Newton step
/// `δ = −J⁺r` over the free coordinates (those not held at a bound) and the non-null
/// directions of the Jacobian, i.e. the projected gradient `Jᵀr` scaled by the inverse
/// Gauss–Newton Hessian. Its coordinates are relative changes (log space) or changes relative
/// to the parameter's scale (linear space), and the decrease it promises is a sum of squares
/// compared with the noise level: neither depends on the units of the parameters or of the
/// residuals.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Stationarity {
    /// The largest coordinate of the Gauss–Newton step.
    pub step: f64,
    /// The decrease of the sum of squares `‖Jδ + r‖² − ‖r‖²` it promises, over the noise
    /// level `s² = 2 cost / (m − n)` (`None` without degrees of freedom).
    pub promised: Option<f64>,
    /// The cosine of the residual with the span of the free columns, `‖Jδ‖ / ‖r‖`.
    pub cosine: f64,
}

impl Stationarity {
    fn converged(&self, s: &Settings) -> bool {
        self.step <= s.xtol
            || self.cosine <= s.gtol
            || self.promised.is_some_and(|p| p <= s.stat_tol)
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
    /// How far `x` is from stationary (`None` when the Jacobian there was not computed).
    pub stationarity: Option<Stationarity>,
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

/// The linear model of the residuals over the free coordinates: the thin SVD of their
/// Jacobian columns and the residual's components along its left singular vectors.
struct Local {
    /// The free coordinates (indices into `x`).
    free: Vec<usize>,
    v: Mat<f64>,
    sv: Vec<f64>,
    /// The directions above the rank threshold.
    kept: Vec<usize>,
    /// `u_kᵀ r`.
    ur: Vec<f64>,
}

impl Local {
    fn new(js: &Mat<f64>, rs: &[f64], free: Vec<usize>) -> Option<Self> {
        let m = rs.len();
        let reduced = Mat::<f64>::from_fn(m, free.len(), |i, k| js[(i, free[k])]);
        let svd = reduced.thin_svd().ok()?;
        let (u, v) = (svd.U(), svd.V().to_owned());
        let sv: Vec<f64> = (0..free.len()).map(|k| svd.S().column_vector()[k]).collect();
        let s_max = sv.first().copied().unwrap_or(0.0);
        // Directions below the rank threshold are numerically null (the Jacobian is a finite
        // difference): no step is taken along them.
        let kept: Vec<usize> =
            (0..sv.len()).filter(|&k| sv[k] > RANK_RCOND * s_max && sv[k] > 0.0).collect();
        let ur: Vec<f64> =
            (0..free.len()).map(|k| (0..m).map(|i| u[(i, k)] * rs[i]).sum()).collect();
        Some(Self { free, v, sv, kept, ur })
    }

    fn s_max(&self) -> f64 {
        self.sv.first().copied().unwrap_or(0.0)
    }

    /// The damped step `δ = −Σ_k v_k s_k/(s_k² + λ) (u_kᵀ r)` over the kept directions, as a
    /// vector over all `n` coordinates (zero for those not free).
    fn step(&self, n: usize, lambda: f64) -> Vec<f64> {
        let mut step = vec![0.0; n];
        for (a, &j) in self.free.iter().enumerate() {
            step[j] = -self
                .kept
                .iter()
                .map(|&k| {
                    self.v[(a, k)] * self.sv[k] / (self.sv[k] * self.sv[k] + lambda) * self.ur[k]
                })
                .sum::<f64>();
        }
        step
    }

    /// `‖Pr‖²`: the decrease of `‖r‖²` the Gauss–Newton step promises.
    fn promised_decrease(&self) -> f64 {
        self.kept.iter().map(|&k| self.ur[k] * self.ur[k]).sum()
    }
}

/// The free coordinates at `x` and their linear model: every coordinate but those at a bound
/// that the gradient pushes outwards (or whose column is zero); then, as long as the
/// Gauss–Newton step pushes some free coordinate at a bound outwards, that one is held too and
/// the model recomputed, so that neither the step nor the stationarity test is judged on a
/// step that the bounds would clip to nothing.
fn local_model(js: &Mat<f64>, rs: &[f64], x: &[f64], bounds: &[(f64, f64)]) -> Option<Local> {
    let (m, n) = (rs.len(), x.len());
    let gradient: Vec<f64> = (0..n).map(|j| (0..m).map(|i| js[(i, j)] * rs[i]).sum()).collect();
    let column_norm: Vec<f64> =
        (0..n).map(|j| (0..m).map(|i| js[(i, j)] * js[(i, j)]).sum::<f64>().sqrt()).collect();
    let at_lower = |j: usize| x[j] <= bounds[j].0;
    let at_upper = |j: usize| x[j] >= bounds[j].1;
    let mut free: Vec<usize> = (0..n)
        .filter(|&j| {
            !((at_lower(j) && gradient[j] > 0.0) || (at_upper(j) && gradient[j] < 0.0))
                && column_norm[j] > 0.0
        })
        .collect();
    loop {
        let local = Local::new(js, rs, free.clone())?;
        let step = local.step(n, 0.0);
        let out: Vec<usize> = free
            .iter()
            .copied()
            .filter(|&j| (at_lower(j) && step[j] < 0.0) || (at_upper(j) && step[j] > 0.0))
            .collect();
        if out.is_empty() {
            return Some(local);
        }
        free.retain(|j| !out.contains(j));
    }
}

/// Minimises `½ f² Σ ρ((rᵢ/f)²)` from `x0` inside `bounds`.
pub(crate) fn minimize(
    f: &dyn Residuals,
    x0: &[f64],
    bounds: &[(f64, f64)],
    s: &Settings,
) -> Outcome {
    minimize_observed(f, x0, bounds, s, &|_, _| {})
}

/// [`minimize`], calling `observe(iteration, cost)` after every accepted step.
pub(crate) fn minimize_observed(
    f: &dyn Residuals,
    x0: &[f64],
    bounds: &[(f64, f64)],
    s: &Settings,
    observe: &(dyn Fn(usize, f64) + Sync),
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
            stationarity: None,
        };
    };
    let mut cost = cost_of(&r);
    if n == 0 {
        // Nothing to move: the point is its own minimum.
        return Outcome {
            x,
            r,
            cost,
            iterations: 0,
            status: Status::Converged,
            stationarity: None,
        };
    }
    let mut lambda = -1.0;
    let mut nu = 2.0;
    // A stop on the size of an accepted step (ftol, noise) is only a candidate: the next
    // iteration's Jacobian decides whether the point is stationary (converged) or not (the
    // candidate is reported as why it stopped).
    let mut pending: Option<Status> = None;
    let mut iteration = 0;
    loop {
        if cost == 0.0 {
            return Outcome {
                x,
                r,
                cost,
                iterations: iteration,
                status: Status::ZeroResidual,
                stationarity: None,
            };
        }
        let Some(jac) = jacobian(f, &x, &r, bounds, s.diff_step) else {
            return Outcome {
                x,
                r,
                cost,
                iterations: iteration,
                status: Status::JacobianFailed,
                stationarity: None,
            };
        };
        let (rs, js) = robust_scale(s.loss, s.f_scale, &r, &jac);
        let Some(local) = local_model(&js, &rs, &x, bounds) else {
            return Outcome {
                x,
                r,
                cost,
                iterations: iteration,
                status: Status::JacobianFailed,
                stationarity: None,
            };
        };
        let r_norm2 = rs.iter().map(|v| v * v).sum::<f64>();
        let decrease = local.promised_decrease();
        let stationarity = Stationarity {
            step: local.step(n, 0.0).iter().fold(0.0f64, |a, b| a.max(b.abs())),
            promised: (s.dof > 0).then(|| decrease / (2.0 * cost / s.dof as f64)),
            cosine: if r_norm2 > 0.0 { (decrease / r_norm2).sqrt().min(1.0) } else { 0.0 },
        };
        let done = |status: Status, x: Vec<f64>, r: Vec<f64>| Outcome {
            x,
            r,
            cost,
            iterations: iteration,
            status,
            stationarity: Some(stationarity),
        };
        if local.free.is_empty() || stationarity.converged(s) {
            return done(Status::Converged, x, r);
        }
        if let Some(status) = pending {
            return done(status, x, r);
        }
        if iteration >= s.max_iterations {
            return done(Status::MaxIterations, x, r);
        }
        iteration += 1;
        let m = rs.len();
        let s_max = local.s_max();
        let lambda_min = f64::EPSILON * s_max * s_max;
        if lambda < 0.0 {
            lambda = 1e-3 * s_max * s_max;
        }
        loop {
            lambda = lambda.max(lambda_min);
            // A step longer than MAX_STEP in some coordinate is damped further until it is
            // not.
            let step = loop {
                let step = local.step(n, lambda);
                let longest = step.iter().fold(0.0f64, |a, b| a.max(b.abs()));
                if longest <= MAX_STEP || !lambda.is_finite() {
                    break step;
                }
                lambda *= 4.0;
            };
            let trial: Vec<f64> =
                (0..n).map(|j| (x[j] + step[j]).clamp(bounds[j].0, bounds[j].1)).collect();
            let taken: Vec<f64> = (0..n).map(|j| trial[j] - x[j]).collect();
            // The coordinates are unit-free (a relative change in log space, a change
            // relative to the parameter's scale in linear space): xtol bounds each one.
            if taken.iter().all(|d| d.abs() <= s.xtol) {
                return Outcome {
                    x,
                    r,
                    cost,
                    iterations: iteration,
                    status: Status::Xtol,
                    stationarity: Some(stationarity),
                };
            }
            // Predicted reduction of the (rescaled) linear model.
            let predicted: f64 = {
                let lin: Vec<f64> = (0..m)
                    .map(|i| rs[i] + (0..n).map(|j| js[(i, j)] * taken[j]).sum::<f64>())
                    .collect();
                0.5 * (r_norm2 - lin.iter().map(|v| v * v).sum::<f64>())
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
                observe(iteration, cost);
                lambda *= (1.0 / 3.0f64).max(1.0 - (2.0 * rho - 1.0).powi(3));
                nu = 2.0;
                if reduction < s.ftol && rho > 0.25 {
                    pending = Some(Status::Ftol);
                } else if s.dof > 0 && actual < s.stat_tol * cost / s.dof as f64 {
                    // The statistical stop: the step lowered the cost by less than
                    // `stat_tol` of the noise level cost/(m − n) (one residual's share of
                    // it), a change the data cannot tell from noise.
                    pending = Some(Status::Noise);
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
                    iterations: iteration,
                    status: Status::NoProgress,
                    stationarity: Some(stationarity),
                };
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(loss: Loss) -> Settings {
        Settings {
            max_iterations: 200,
            ftol: 1e-14,
            xtol: 1e-10,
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

    /// Residuals of noise level about 1 (fixed values, sum of squares 50 over 49 degrees of
    /// freedom) and one weak residual `k (x − x₀)` pulling x towards a distant minimum.
    fn valley(k: f64, x0: f64) -> impl Fn(&[f64]) -> Option<Vec<f64>> + Sync {
        move |x: &[f64]| {
            let mut r: Vec<f64> = (0..50).map(|i| if i % 2 == 0 { 1.0 } else { -1.0 }).collect();
            r.push(k * (x[0] - x0));
            Some(r)
        }
    }

    #[test]
    fn a_crawl_the_data_cannot_see_stops_as_noise_not_converged() {
        // The minimum is at x = 1000, SSR 50 there and 51 at x = 0 (s² ≈ 1): the linear model
        // promises the whole rise of 1 s², but steps are capped at MAX_STEP = 2 and each
        // lowers the SSR by about 4e-3 s², less than stat_tol = 0.01 of it.
        let s = Settings { stat_tol: 0.01, dof: 50, ..settings(Loss::Linear) };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let out = minimize(&valley(1e-3, 1000.0), &[0.0], &[inf], &s);
        assert_eq!(out.status, Status::Noise);
        assert!(!out.status.converged());
        assert!(out.x[0] > 0.0 && out.x[0] <= MAX_STEP, "one capped step: {:?}", out.x);
        let st = out.stationarity.unwrap();
        // The promise: k²(x − 1000)² over s² = 2·cost/50.
        let want = (1e-3f64 * (out.x[0] - 1000.0)).powi(2) / (2.0 * out.cost / 50.0);
        assert!((st.promised.unwrap() / want - 1.0).abs() < 1e-6, "{st:?} vs {want}");
        assert!(want > 0.9, "{want}");
        // To the accuracy of the forward-difference Jacobian (1e-16/diff_step of k).
        assert!((st.step / (1000.0 - out.x[0]) - 1.0).abs() < 1e-5, "{st:?}");
    }

    #[test]
    fn a_small_relative_decrease_is_ftol_not_converged() {
        // As above with no statistical stop and ftol = 1e-3: the capped step lowers the cost
        // by 8e-5 of it; the minimum is still 998 away.
        let s = Settings { ftol: 1e-3, ..settings(Loss::Linear) };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let out = minimize(&valley(1e-3, 1000.0), &[0.0], &[inf], &s);
        assert_eq!(out.status, Status::Ftol);
        assert!(!out.status.converged());
        assert!(out.x[0] > 0.0 && out.x[0] <= MAX_STEP, "one capped step: {:?}", out.x);
    }

    #[test]
    fn a_minimum_the_data_cannot_tell_from_the_point_is_converged() {
        // The minimum 0.5 away lowers the sum of squares by 2.5e-7 s²: the start has
        // converged. One 1.5 away with k = 0.1 promises 0.022 s²: one step reaches it.
        let s = Settings { stat_tol: 0.01, dof: 50, ..settings(Loss::Linear) };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let out = minimize(&valley(1e-3, 0.5), &[0.0], &[inf], &s);
        assert_eq!((out.status, out.iterations, out.x[0]), (Status::Converged, 0, 0.0));
        let out = minimize(&valley(0.1, 1.5), &[0.0], &[inf], &s);
        assert_eq!((out.status, out.iterations), (Status::Converged, 1));
        assert!((out.x[0] - 1.5).abs() < 2e-3, "{:?}", out.x);
        assert!(out.stationarity.unwrap().promised.unwrap() <= 0.01);
    }

    /// `r = |x| + 1`: the minimum is the kink at 0, where the gradient is not zero; from 0
    /// every step raises the cost.
    fn kink(x: &[f64]) -> Option<Vec<f64>> {
        Some(vec![x[0].abs() + 1.0, 1.0])
    }

    #[test]
    fn a_damped_step_below_xtol_at_a_kink_is_xtol_not_converged() {
        let s = Settings { xtol: 1e-6, ..settings(Loss::Linear) };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let out = minimize(&kink, &[0.0], &[inf], &s);
        assert_eq!(out.status, Status::Xtol);
        assert!(!out.status.converged());
        assert_eq!(out.x[0], 0.0);
    }

    #[test]
    fn no_step_lowering_the_cost_however_damped_is_no_progress() {
        let s = Settings { xtol: 1e-300, ..settings(Loss::Linear) };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let out = minimize(&kink, &[0.0], &[inf], &s);
        assert_eq!(out.status, Status::NoProgress);
        assert!(!out.status.converged());
        assert_eq!(out.x[0], 0.0);
    }

    #[test]
    fn giving_up_on_a_kink_takes_the_same_damping_at_any_scale_of_the_residuals() {
        // The damping λ is measured against s_max² of the Jacobian, so residuals scaled by c
        // (a power of two, so that every product is exact) change no decision: the same
        // evaluations before no_progress, the same x. A cut-off on λ in absolute terms would
        // give up sooner on large residuals and later on small ones.
        use std::sync::atomic::{AtomicUsize, Ordering};
        let s = Settings { xtol: 1e-300, ..settings(Loss::Linear) };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let runs = [1.0, 2f64.powi(40), 2f64.powi(-40)].map(|c| {
            let count = AtomicUsize::new(0);
            let f = |x: &[f64]| {
                count.fetch_add(1, Ordering::Relaxed);
                Some(vec![c * (x[0].abs() + 1.0), c])
            };
            let out = minimize(&f, &[0.0], &[inf], &s);
            (count.into_inner(), out.status, out.x[0])
        });
        assert!(runs[0].0 > 10, "{runs:?}: λ is raised many times before giving up");
        for run in runs {
            assert_eq!(run, (runs[0].0, Status::NoProgress, 0.0));
        }
    }

    #[test]
    fn the_iteration_cap_is_not_convergence() {
        let s = Settings { max_iterations: 1, ..settings(Loss::Linear) };
        let inf = (f64::NEG_INFINITY, f64::INFINITY);
        let out = minimize(&decay, &[1.0, 0.5, 0.0], &[inf; 3], &s);
        assert_eq!(out.status, Status::MaxIterations);
        assert_eq!(out.iterations, 1);
        assert!(!out.status.converged());
    }

    #[test]
    fn a_coordinate_pushed_out_of_its_bound_by_the_gauss_newton_step_is_held() {
        // r = (x + y − 1, 10(x − y − 0.2)) has its minimum at (0.6, 0.4). With y ≤ 0.1 the
        // constrained minimum has y = 0.1 and minimises (x − 0.9)² + 100 (x − 0.3)²: x =
        // 30.9/101. From (0, 0.1) the gradient lets y move inwards, but the Gauss–Newton
        // step (to (0.6, 0.4)) pushes it out: it is held and x takes the step alone.
        let f = |x: &[f64]| Some(vec![x[0] + x[1] - 1.0, 10.0 * (x[0] - x[1] - 0.2)]);
        let b = [(f64::NEG_INFINITY, f64::INFINITY), (f64::NEG_INFINITY, 0.1)];
        let out = minimize(&f, &[0.0, 0.1], &b, &settings(Loss::Linear));
        assert!(out.status.converged(), "{:?}", out.status);
        assert_eq!(out.x[1], 0.1);
        assert!((out.x[0] - 30.9 / 101.0).abs() < 1e-9, "{:?}", out.x);
    }

    #[test]
    fn the_stops_do_not_depend_on_units() {
        // The decay fitted with its amplitude in log space; a change of unit of the amplitude
        // (a factor 1e9) shifts its coordinate by ln 1e9, and one of the residuals (1e6)
        // scales them: neither changes the iterations or the stop.
        let s = Settings { stat_tol: 0.01, dof: 27, xtol: 1e-8, ..settings(Loss::Linear) };
        let shift = 1e9f64.ln();
        let run = |offset: f64, unit: f64| {
            let f = move |x: &[f64]| {
                let z = [(x[0] - offset).exp(), x[1], x[2]];
                decay(&z).map(|r| r.into_iter().map(|v| v * unit).collect::<Vec<f64>>())
            };
            let inf = (f64::NEG_INFINITY, f64::INFINITY);
            minimize(&f, &[offset, 0.5, 0.0], &[inf; 3], &s)
        };
        let plain = run(0.0, 1.0);
        for (offset, unit) in [(shift, 1.0), (0.0, 1e6), (shift, 1e6)] {
            let other = run(offset, unit);
            assert_eq!(other.status, plain.status, "offset {offset}, unit {unit}");
            assert_eq!(other.iterations, plain.iterations, "offset {offset}, unit {unit}");
            assert!((other.x[0] - offset - plain.x[0]).abs() < 1e-6, "{:?}", other.x);
        }
        assert!(plain.status.converged(), "{:?}", plain.status);
    }

    #[test]
    fn status_names_are_those_of_fit_json() {
        for s in [
            Status::Converged,
            Status::ZeroResidual,
            Status::Ftol,
            Status::Noise,
            Status::Xtol,
            Status::NoProgress,
            Status::MaxIterations,
            Status::JacobianFailed,
            Status::StartFailed,
        ] {
            assert_eq!(serde_json::to_value(s).unwrap(), s.name());
        }
    }

    #[test]
    fn a_coordinate_the_gradient_pushes_out_of_its_bound_is_held() {
        // J = [[1, 0.9], [0, √0.19]] (JᵀJ = [[1, 0.9], [0.9, 1]]) and r with gradient
        // g = Jᵀr = ∓(1, 0.1): x₁ sits on its upper (lower) bound and the gradient pushes it
        // out of the box, so the projected-gradient definition of the free set holds it. The
        // Gauss–Newton step over both, −(JᵀJ)⁻¹g = ±(4.789, −4.211), would move x₁ back inside
        // and so cannot tell. Held, the step is −g₀/(JᵀJ)₀₀ = ±1 in x₀ alone.
        let c = 0.19f64.sqrt();
        let js = Mat::<f64>::from_fn(2, 2, |i, j| [[1.0, 0.9], [0.0, c]][i][j]);
        for (sign, bounds) in
            [(1.0, [(-10.0, 10.0), (-10.0, 1.0)]), (-1.0, [(-10.0, 10.0), (1.0, 10.0)])]
        {
            let rs = [-sign, sign * 0.8 / c];
            let g: Vec<f64> = (0..2).map(|j| js[(0, j)] * rs[0] + js[(1, j)] * rs[1]).collect();
            assert!((g[0] + sign).abs() < 1e-15 && (g[1] + sign * 0.1).abs() < 1e-15, "{g:?}");
            let both = Local::new(&js, &rs, vec![0, 1]).unwrap().step(2, 0.0);
            assert!((both[0] - sign * 0.91 / 0.19).abs() < 1e-12, "{both:?}");
            assert!((both[1] + sign * 0.8 / 0.19).abs() < 1e-12, "{both:?}");
            let local = local_model(&js, &rs, &[0.0, 1.0], &bounds).unwrap();
            assert_eq!(local.free, [0], "bounds {bounds:?}");
            let step = local.step(2, 0.0);
            assert!((step[0] - sign).abs() < 1e-14 && step[1] == 0.0, "{step:?}");
        }
    }
}
