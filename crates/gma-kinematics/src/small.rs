//! Small dense linear systems (n ≤ 6) on the stack: the Newton and implicit-function solves of
//! the law's consistent tangent and of mixed control in the plane and in space, where a general library's setup would
//! cost more than the solve (a test in `gma-solver` checks this one against faer).

/// Solves `a x = b` for the leading `n × n` block (`n ≤ M`) by Gaussian elimination with
/// partial pivoting. Returns `None` for a singular block. The operations touch the leading
/// block only, so the same system gives the same bits in an array of any size `M`.
// Index loops read as the textbook elimination; iterators would hide the pivoting.
#[allow(clippy::needless_range_loop)]
pub fn solve_small<const M: usize>(
    n: usize,
    mut a: [[f64; M]; M],
    mut b: [f64; M],
) -> Option<[f64; M]> {
    for col in 0..n {
        let pivot = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col] == 0.0 || !a[pivot][col].is_finite() {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..n {
            let f = a[row][col] / a[col][col];
            for k in col..n {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0; M];
    for row in (0..n).rev() {
        let mut s = b[row];
        for k in row + 1..n {
            s -= a[row][k] * x[k];
        }
        x[row] = s / a[row][row];
    }
    x.iter().all(|v| v.is_finite()).then_some(x)
}

#[cfg(test)]
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::solve_small;

    #[test]
    fn solves_a_regular_system_and_refuses_a_singular_one() {
        let a = [[4.0, 1.0, 2.0], [1.0, -3.0, 0.5], [2.0, 0.5, 5.0]];
        let x_true = [1.0, -2.0, 0.5];
        let mut b = [0.0; 3];
        for (bi, row) in b.iter_mut().zip(&a) {
            *bi = row.iter().zip(&x_true).map(|(aij, xj)| aij * xj).sum();
        }
        let x = solve_small(3, a, b).unwrap();
        for (xi, ti) in x.iter().zip(&x_true) {
            assert!((xi - ti).abs() < 1e-14, "{x:?}");
        }
        // The leading 2 × 2 block alone.
        let x = solve_small(2, [[2.0, 1.0, 9.0], [1.0, 3.0, 9.0], [9.0; 3]], [3.0, 5.0, 0.0]);
        let x = x.unwrap();
        assert!((x[0] - 0.8).abs() < 1e-15 && (x[1] - 1.4).abs() < 1e-15);
        assert_eq!(solve_small(2, [[1.0, 2.0, 0.0], [2.0, 4.0, 0.0], [0.0; 3]], [1.0; 3]), None);
        // The same 3 × 3 system inside a 6 × 6 array gives the same bits.
        let mut big = [[7.0; 6]; 6];
        let mut rhs = [9.0; 6];
        for i in 0..3 {
            big[i][..3].copy_from_slice(&a[i]);
            rhs[i] = b[i];
        }
        let x6 = solve_small(3, big, rhs).unwrap();
        assert_eq!(x6[..3], solve_small(3, a, b).unwrap()[..]);
        // A 6 × 6 system with a known solution.
        let mut m = [[0.0; 6]; 6];
        let x_true = [1.0, -2.0, 0.5, 3.0, -1.5, 0.25];
        let mut rhs = [0.0; 6];
        for i in 0..6 {
            for j in 0..6 {
                m[i][j] = if i == j { 10.0 } else { 1.0 / (1.0 + (i + 2 * j) as f64) };
            }
            rhs[i] = (0..6).map(|j| m[i][j] * x_true[j]).sum();
        }
        let x = solve_small(6, m, rhs).unwrap();
        for (xi, ti) in x.iter().zip(&x_true) {
            assert!((xi - ti).abs() < 1e-14, "{x:?}");
        }
    }
}
