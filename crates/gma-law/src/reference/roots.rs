//! A safeguarded Newton iteration for the strictly decreasing scalar residuals of the KKT
//! problem (docs/model.md §3).
//!
//! Every residual the law solves is positive at the left end of its admissible interval (the
//! variable is active) and tends to −∞ to the right. The iteration keeps a bracket
//! `[lo, hi]` with `g(lo) > 0 ≥ g(hi)`, takes the Newton step when it stays strictly inside the
//! bracket and shrinks the residual, and bisects otherwise. It therefore cannot land on a
//! spurious root outside the bracket (the failure of the paper's unbracketed Newton in `D`),
//! and it converges even where the supplied derivative is poor.

/// A converged root.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Root {
    /// The abscissa.
    pub x: f64,
}

/// Why a root was not found.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RootFailure {
    /// What went wrong, for the error message.
    pub reason: &'static str,
    /// Iterations spent.
    pub iterations: usize,
    /// The smallest |residual| seen.
    pub residual: f64,
}

/// Settings of one solve.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Settings {
    /// Stop when `|g| ≤ tol`.
    pub tol: f64,
    /// Accept a collapsed bracket (adjacent floats) only when `|g| ≤ accept`.
    pub accept: f64,
    /// Most Newton/bisection iterations.
    pub max_iterations: usize,
}

/// How many times a trial upper end may be doubled before the search gives up.
const MAX_EXPANSIONS: usize = 2100;

/// Finds `x > lo` with `g(x) = 0` for a residual `g` with `g(lo) > 0` that becomes negative
/// to the right.
///
/// `g` returns the residual and its derivative (an approximation is allowed: the bracket
/// guards convergence). `hi_guess > lo` is the first trial upper end; it is moved right by
/// doubling its distance from `lo` until the residual is not positive.
pub(crate) fn decreasing_root<E, F>(
    mut g: F,
    lo: f64,
    g_lo: f64,
    hi_guess: f64,
    settings: Settings,
) -> Result<Result<Root, RootFailure>, E>
where
    F: FnMut(f64) -> Result<(f64, f64), E>,
{
    debug_assert!(g_lo > 0.0 && hi_guess > lo);
    let (mut lo, mut g_lo) = (lo, g_lo);
    let mut hi = hi_guess;
    let (mut g_hi, mut d_hi) = g(hi)?;
    let mut step = hi - lo;
    let mut expansions = 0;
    while g_hi > settings.tol {
        if !g_hi.is_finite() {
            return Ok(Err(RootFailure {
                reason: "the residual is not finite",
                iterations: expansions,
                residual: g_hi,
            }));
        }
        lo = hi;
        g_lo = g_hi;
        step *= 2.0;
        hi = lo + step;
        expansions += 1;
        if expansions > MAX_EXPANSIONS || !hi.is_finite() {
            return Ok(Err(RootFailure {
                reason: "no sign change found: the residual stays positive",
                iterations: expansions,
                residual: g_hi,
            }));
        }
        (g_hi, d_hi) = g(hi)?;
    }
    if g_hi >= -settings.tol {
        return Ok(Ok(Root { x: hi }));
    }
    if !g_hi.is_finite() {
        return Ok(Err(RootFailure {
            reason: "the residual is not finite",
            iterations: expansions,
            residual: g_hi,
        }));
    }

    // Newton from the upper end: the residuals here are convex-like near the root from above
    // (energy terms growing like y², forces like u³), so the first step lands inside.
    let bracket = Bracket { lo, g_lo, hi, g_hi };
    refine(g, bracket, (hi, g_hi, d_hi), (f64::INFINITY, 0.0), settings)
}

/// As [`decreasing_root`], but Newton's method starts at `lo` itself, whose residual and
/// derivative `start = (g(lo), g'(lo))` the caller already has, so a good start costs no
/// evaluation at a trial upper end. `hi_guess > lo` is only evaluated when a Newton step is
/// rejected before any upper end is known; it is then moved right by doubling as in
/// [`decreasing_root`].
pub(crate) fn decreasing_root_from<E, F>(
    g: F,
    lo: f64,
    start: (f64, f64),
    hi_guess: f64,
    settings: Settings,
) -> Result<Result<Root, RootFailure>, E>
where
    F: FnMut(f64) -> Result<(f64, f64), E>,
{
    debug_assert!(start.0 > 0.0 && hi_guess > lo);
    // No upper end is known until a residual ≤ 0 has been seen.
    let bracket = Bracket { lo, g_lo: start.0, hi: f64::INFINITY, g_hi: f64::NEG_INFINITY };
    refine(g, bracket, (lo, start.0, start.1), (hi_guess, hi_guess - lo), settings)
}

/// A bracket `[lo, hi]` with `g(lo) > 0 ≥ g(hi)`; `hi` is infinite while no end is known.
#[derive(Debug, Clone, Copy)]
struct Bracket {
    lo: f64,
    g_lo: f64,
    hi: f64,
    g_hi: f64,
}

/// The safeguarded Newton iteration shared by both entry points: from the point `x` with
/// residual and derivative `(gx, dx)`, take the Newton step when it stays strictly inside the
/// bracket and shrinks the residual, bisect otherwise; while no upper end is known, the
/// trial end `(trial_hi, step)` stands in for the bisection and is doubled ahead of `lo`.
fn refine<E, F>(
    mut g: F,
    bracket: Bracket,
    (mut x, mut gx, mut dx): (f64, f64, f64),
    (mut trial_hi, mut step): (f64, f64),
    settings: Settings,
) -> Result<Result<Root, RootFailure>, E>
where
    F: FnMut(f64) -> Result<(f64, f64), E>,
{
    let Bracket { mut lo, mut g_lo, mut hi, mut g_hi } = bracket;
    let mut best = g_lo.abs().min(g_hi.abs());
    let mut previous_abs = f64::INFINITY;
    let mut expansions = 0;
    for iteration in 1..=settings.max_iterations {
        let newton = x - gx / dx;
        let shrinking = gx.abs() <= 0.5 * previous_abs;
        let next = if dx < 0.0 && newton > lo && newton < hi && shrinking {
            newton
        } else if hi.is_finite() {
            bisect(lo, hi)
        } else {
            trial_hi
        };
        if next <= lo || next >= hi {
            // The bracket is two adjacent floats: the root is resolved to the last bit.
            let (x_best, g_best) = if g_lo.abs() < g_hi.abs() { (lo, g_lo) } else { (hi, g_hi) };
            return Ok(if g_best.abs() <= settings.accept {
                Ok(Root { x: x_best })
            } else {
                Err(RootFailure {
                    reason: "the bracket collapsed with a residual above tolerance",
                    iterations: iteration,
                    residual: g_best,
                })
            });
        }
        previous_abs = gx.abs();
        x = next;
        (gx, dx) = g(x)?;
        if !gx.is_finite() {
            return Ok(Err(RootFailure {
                reason: "the residual is not finite",
                iterations: iteration,
                residual: gx,
            }));
        }
        best = best.min(gx.abs());
        if gx.abs() <= settings.tol {
            return Ok(Ok(Root { x }));
        }
        if gx > 0.0 {
            lo = x;
            g_lo = gx;
            // Keep the trial upper end ahead of the bracket's lower end.
            while !hi.is_finite() && trial_hi <= lo {
                step *= 2.0;
                trial_hi = lo + step;
                expansions += 1;
                if expansions > MAX_EXPANSIONS || !trial_hi.is_finite() {
                    return Ok(Err(RootFailure {
                        reason: "no sign change found: the residual stays positive",
                        iterations: iteration,
                        residual: gx,
                    }));
                }
            }
        } else {
            hi = x;
            g_hi = gx;
        }
    }
    Ok(Err(RootFailure {
        reason: "iteration limit reached",
        iterations: settings.max_iterations,
        residual: best,
    }))
}

/// The bisection point of a bracket: geometric where the bracket spans more than a factor of
/// four of positive numbers (damage in `y = tan(πD/2)` spans decades), arithmetic otherwise.
fn bisect(lo: f64, hi: f64) -> f64 {
    if lo > 0.0 && hi > 4.0 * lo { (lo * hi).sqrt() } else { lo + 0.5 * (hi - lo) }
}
