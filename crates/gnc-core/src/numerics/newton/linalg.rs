//! The small dense algebra of the Newton solver: N x N systems (N = 3 for the free-range laws,
//! 4 for the site laws) and the max-abs norm.

/// An N x N matrix, rows first.
pub(crate) type Mat<const N: usize> = [[f64; N]; N];

/// A 3x3 matrix, rows first.
pub(crate) type M3 = Mat<3>;

/// Solves the system `a y = b` by Gaussian elimination with partial pivoting; `None` when
/// singular or not finite.
///
/// Pivoting swaps row k with each later row whose entry in column k is larger in magnitude, in
/// order (so the rows below the pivot keep a fixed order of operations); the back substitution
/// divides the last row by its pivot and multiplies the others by the reciprocal computed during
/// elimination.
#[allow(clippy::needless_range_loop)] // the indices are the elimination's
pub(crate) fn solve_linear<const N: usize>(a: Mat<N>, b: [f64; N]) -> Option<[f64; N]> {
    let mut r = a;
    let mut b = b;
    let mut inv = [0.0; N];
    for k in 0..N {
        for i in (k + 1)..N {
            if r[i][k].abs() > r[k][k].abs() {
                r.swap(k, i);
                b.swap(k, i);
            }
        }
        if k + 1 == N {
            break;
        }
        let ik = 1.0 / r[k][k];
        inv[k] = ik;
        for i in (k + 1)..N {
            let f = r[i][k] * ik;
            for j in (k + 1)..N {
                r[i][j] -= f * r[k][j];
            }
            b[i] -= f * b[k];
        }
    }
    let mut y = [0.0; N];
    y[N - 1] = b[N - 1] / r[N - 1][N - 1];
    for k in (0..N - 1).rev() {
        let mut acc = b[k];
        for j in (k + 1)..N {
            acc -= r[k][j] * y[j];
        }
        y[k] = acc * inv[k];
    }
    // A zero pivot (singular matrix) or non-finite input shows up as a non-finite result.
    y.iter().all(|v| v.is_finite()).then_some(y)
}

/// max_i |f_i|.
pub(crate) fn max_abs<const N: usize>(f: &[f64; N]) -> f64 {
    (1..N).fold(f[0].abs(), |acc, i| acc.max(f[i].abs()))
}

/// Whether every entry of `j` is finite.
pub(crate) fn all_finite<const N: usize>(j: &Mat<N>) -> bool {
    j.iter().all(|row| row.iter().all(|v| v.is_finite()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn solve3_solves_a_system_that_needs_pivoting() {
        // The first pivot is zero: the rows must be swapped.
        let a = [[0.0, 2.0, 1.0], [1.0, 1.0, 0.0], [3.0, 0.0, 1.0]];
        let x = [1.0, -2.0, 0.5];
        let b: [f64; 3] = core::array::from_fn(|i| a[i][0] * x[0] + a[i][1] * x[1] + a[i][2] * x[2]);
        let y = solve_linear(a, b).unwrap();
        for k in 0..3 {
            assert!((y[k] - x[k]).abs() < 1e-15, "{y:?}");
        }
    }

    #[test]
    fn solve3_rejects_singular_and_non_finite_systems() {
        let singular = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]];
        assert_eq!(solve_linear(singular, [1.0, 2.0, 3.0]), None);
        let nan = [[1.0, 0.0, 0.0], [0.0, f64::NAN, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(solve_linear(nan, [1.0, 1.0, 1.0]), None);
        assert_eq!(max_abs(&[1.0, -3.0, 2.0]), 3.0);
        assert!(!all_finite(&nan) && all_finite(&singular));
    }

    #[test]
    fn solve_linear_solves_a_four_by_four_system_that_needs_pivoting() {
        let a = [[0.0, 2.0, 1.0, -1.0], [1.0, 1.0, 0.0, 2.0], [3.0, 0.0, 1.0, 0.5], [0.5, -4.0, 2.0, 1.0]];
        let x = [1.0, -2.0, 0.5, 3.0];
        let b: [f64; 4] = core::array::from_fn(|i| (0..4).map(|k| a[i][k] * x[k]).sum());
        let y = solve_linear(a, b).unwrap();
        for k in 0..4 {
            assert!((y[k] - x[k]).abs() < 1e-14, "{y:?}");
        }
        let mut singular = a;
        singular[3] = singular[1];
        assert_eq!(solve_linear(singular, b), None);
    }
}
