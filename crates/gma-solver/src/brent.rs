//! Brent's method on a bracketed scalar root, for the stress stops of a stage.

/// Finds `x` in `[a, b]` with `f(x) = 0`, given `f(a)` and `f(b)` of opposite signs (or one
/// of them zero). Stops when `|f| ≤ tol` or the bracket is as small as the floats allow.
/// `f` may fail; its error is passed through. Returns the root and `f` there.
pub(crate) fn brent<E>(
    mut f: impl FnMut(f64) -> Result<f64, E>,
    mut a: f64,
    mut fa: f64,
    mut b: f64,
    mut fb: f64,
    tol: f64,
    max_iterations: usize,
) -> Result<(f64, f64), E> {
    if fa.abs() <= tol {
        return Ok((a, fa));
    }
    if fb.abs() <= tol {
        return Ok((b, fb));
    }
    let (mut c, mut fc) = (a, fa);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..max_iterations {
        if fb.signum() == fc.signum() {
            (c, fc) = (a, fa);
            d = b - a;
            e = d;
        }
        if fc.abs() < fb.abs() {
            (a, fa) = (b, fb);
            (b, fb) = (c, fc);
            (c, fc) = (a, fa);
        }
        let tol_x = 2.0 * f64::EPSILON * b.abs();
        let m = 0.5 * (c - b);
        if fb.abs() <= tol || m.abs() <= tol_x {
            return Ok((b, fb));
        }
        if e.abs() >= tol_x && fa.abs() > fb.abs() {
            // Inverse quadratic interpolation, or the secant when only two points differ.
            let s = fb / fa;
            let (mut p, mut q) = if a == c {
                (2.0 * m * s, 1.0 - s)
            } else {
                let q = fa / fc;
                let r = fb / fc;
                (
                    s * (2.0 * m * q * (q - r) - (b - a) * (r - 1.0)),
                    (q - 1.0) * (r - 1.0) * (s - 1.0),
                )
            };
            if p > 0.0 {
                q = -q;
            } else {
                p = -p;
            }
            if 2.0 * p < (3.0 * m * q - (tol_x * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = m;
                e = m;
            }
        } else {
            d = m;
            e = m;
        }
        (a, fa) = (b, fb);
        b += if d.abs() > tol_x { d } else { tol_x.copysign(m) };
        fb = f(b)?;
    }
    Ok((b, fb))
}

#[cfg(test)]
mod tests {
    use super::brent;

    #[test]
    fn finds_roots_of_flat_and_steep_functions() {
        let f = |x: f64| Ok::<_, ()>(x * x * x - 2.0);
        let (x, _) = brent(f, 0.0, -2.0, 2.0, 6.0, 1e-15, 100).unwrap();
        assert!((x - 2f64.cbrt()).abs() < 1e-14);
        // A flat tail like the end of an unloading: f = 1e-3 (x − 0.3) + (x − 0.3)³.
        let g = |x: f64| Ok::<_, ()>(1e-3 * (x - 0.3) + (x - 0.3f64).powi(3));
        let (x, fx) = brent(g, 0.0, g(0.0).unwrap(), 1.0, g(1.0).unwrap(), 1e-18, 200).unwrap();
        assert!((x - 0.3).abs() < 1e-13 && fx.abs() < 1e-15);
    }
}
