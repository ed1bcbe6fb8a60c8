//! The small dense algebra of the Newton solver: 3x3 systems and the max-abs norm.

/// A 3x3 matrix, rows first.
pub(crate) type M3 = [[f64; 3]; 3];

/// Solves the 3x3 system `a y = b` by Gaussian elimination with partial pivoting; `None` when
/// singular or not finite.
pub(crate) fn solve3(a: M3, b: [f64; 3]) -> Option<[f64; 3]> {
    use core::mem::swap;
    // Unrolled, rows held in locals (no indexed row swaps through memory).
    let [mut r0, mut r1, mut r2] = a;
    let [mut b0, mut b1, mut b2] = b;
    if r1[0].abs() > r0[0].abs() {
        swap(&mut r0, &mut r1);
        swap(&mut b0, &mut b1);
    }
    if r2[0].abs() > r0[0].abs() {
        swap(&mut r0, &mut r2);
        swap(&mut b0, &mut b2);
    }
    let i0 = 1.0 / r0[0];
    let f1 = r1[0] * i0;
    let f2 = r2[0] * i0;
    r1[1] -= f1 * r0[1];
    r1[2] -= f1 * r0[2];
    b1 -= f1 * b0;
    r2[1] -= f2 * r0[1];
    r2[2] -= f2 * r0[2];
    b2 -= f2 * b0;
    if r2[1].abs() > r1[1].abs() {
        swap(&mut r1, &mut r2);
        swap(&mut b1, &mut b2);
    }
    let i1 = 1.0 / r1[1];
    let f = r2[1] * i1;
    r2[2] -= f * r1[2];
    b2 -= f * b1;
    let y2 = b2 / r2[2];
    let y1 = (b1 - r1[2] * y2) * i1;
    let y0 = (b0 - r0[1] * y1 - r0[2] * y2) * i0;
    let y = [y0, y1, y2];
    // A zero pivot (singular matrix) or non-finite input shows up as a non-finite result.
    y.iter().all(|v| v.is_finite()).then_some(y)
}

/// max(|f_0|, |f_1|, |f_2|).
pub(crate) fn max_abs(f: &[f64; 3]) -> f64 {
    f[0].abs().max(f[1].abs()).max(f[2].abs())
}

/// Whether every entry of `j` is finite.
pub(crate) fn all_finite(j: &M3) -> bool {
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
        let y = solve3(a, b).unwrap();
        for k in 0..3 {
            assert!((y[k] - x[k]).abs() < 1e-15, "{y:?}");
        }
    }

    #[test]
    fn solve3_rejects_singular_and_non_finite_systems() {
        let singular = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 1.0, 1.0]];
        assert_eq!(solve3(singular, [1.0, 2.0, 3.0]), None);
        let nan = [[1.0, 0.0, 0.0], [0.0, f64::NAN, 0.0], [0.0, 0.0, 1.0]];
        assert_eq!(solve3(nan, [1.0, 1.0, 1.0]), None);
        assert_eq!(max_abs(&[1.0, -3.0, 2.0]), 3.0);
        assert!(!all_finite(&nan) && all_finite(&singular));
    }
}
