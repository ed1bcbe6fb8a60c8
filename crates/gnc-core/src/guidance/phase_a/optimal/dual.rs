//! Forward-mode dual numbers with three tangents: the value of a function and its derivatives
//! along three directions in one evaluation. Integrating the state in this arithmetic carries
//! the variational equations with it, so the sensitivities are the exact derivatives of the
//! discrete RK4 map (model §12).

use core::ops::{Add, Div, Mul, Neg, Sub};

/// Arithmetic the equations of model §12 need: f64 for propagation, [`Dual3`] for shooting.
pub(crate) trait Num:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// A constant (zero tangents).
    fn cst(v: f64) -> Self;
    /// Multiplication by a plain number.
    fn scale(self, k: f64) -> Self;
    /// Square root.
    fn sqrt(self) -> Self;
    /// The value (the tangents dropped): what a branch decides on.
    fn value(self) -> f64;
    /// (sin, cos).
    fn sin_cos(self) -> (Self, Self);
    /// atan2(self, x).
    fn atan2(self, x: Self) -> Self;
}

impl Num for f64 {
    #[inline]
    fn cst(v: f64) -> Self {
        v
    }
    #[inline]
    fn scale(self, k: f64) -> Self {
        self * k
    }
    #[inline]
    fn sqrt(self) -> Self {
        libm::sqrt(self)
    }
    #[inline]
    fn value(self) -> f64 {
        self
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        libm::sincos(self)
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        libm::atan2(self, x)
    }
}

/// v + d . epsilon with N infinitesimal directions (three for the free-range problem's
/// unknowns, four with the site's lambda_xi).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Dual<const N: usize> {
    pub v: f64,
    pub d: [f64; N],
}

/// The free-range problem's dual numbers.
pub(crate) type Dual3 = Dual<3>;

impl<const N: usize> Dual<N> {
    /// The variable number `k` of the N, at value `v`.
    pub fn var(v: f64, k: usize) -> Self {
        let mut d = [0.0; N];
        d[k] = 1.0;
        Dual { v, d }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline]
    fn add(self, o: Self) -> Self {
        Dual { v: self.v + o.v, d: core::array::from_fn(|i| self.d[i] + o.d[i]) }
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline]
    fn sub(self, o: Self) -> Self {
        Dual { v: self.v - o.v, d: core::array::from_fn(|i| self.d[i] - o.d[i]) }
    }
}

// The product rule: the tangents of a product add.
#[allow(clippy::suspicious_arithmetic_impl)]
impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    #[inline]
    fn mul(self, o: Self) -> Self {
        Dual { v: self.v * o.v, d: core::array::from_fn(|i| self.d[i] * o.v + self.v * o.d[i]) }
    }
}

impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    #[inline]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.v;
        let q = self.v * inv;
        Dual { v: q, d: core::array::from_fn(|i| (self.d[i] - q * o.d[i]) * inv) }
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline]
    fn neg(self) -> Self {
        Dual { v: -self.v, d: self.d.map(|x| -x) }
    }
}

impl<const N: usize> Num for Dual<N> {
    #[inline]
    fn cst(v: f64) -> Self {
        Dual { v, d: [0.0; N] }
    }
    #[inline]
    fn scale(self, k: f64) -> Self {
        Dual { v: self.v * k, d: self.d.map(|x| x * k) }
    }
    #[inline]
    fn sqrt(self) -> Self {
        let s = libm::sqrt(self.v);
        let k = 0.5 / s;
        Dual { v: s, d: self.d.map(|x| x * k) }
    }
    #[inline]
    fn value(self) -> f64 {
        self.v
    }
    #[inline]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = libm::sincos(self.v);
        (Dual { v: s, d: self.d.map(|x| x * c) }, Dual { v: c, d: self.d.map(|x| -x * s) })
    }
    #[inline]
    fn atan2(self, x: Self) -> Self {
        // d atan2(y, x) = (x dy - y dx) / (x^2 + y^2).
        let k = 1.0 / (x.v * x.v + self.v * self.v);
        Dual {
            v: libm::atan2(self.v, x.v),
            d: core::array::from_fn(|i| (x.v * self.d[i] - self.v * x.d[i]) * k),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivatives_of_a_rational_and_a_root() {
        // f(x, y, z) = sqrt(x y) / (z - x) at (2, 8, 5): f = 4/3.
        let (x, y, z) = (Dual3::var(2.0, 0), Dual3::var(8.0, 1), Dual3::var(5.0, 2));
        let f = (x * y).sqrt() / (z - x);
        assert!((f.v - 4.0 / 3.0).abs() < 1e-15);
        // df/dx = (y / (2 sqrt(xy))) / (z - x) + sqrt(xy) / (z - x)^2 = 1/3 + 4/9.
        assert!((f.d[0] - (1.0 / 3.0 + 4.0 / 9.0)).abs() < 1e-15);
        // df/dy = (x / (2 sqrt(xy))) / (z - x) = 1/12.
        assert!((f.d[1] - 1.0 / 12.0).abs() < 1e-15);
        // df/dz = -sqrt(xy) / (z - x)^2 = -4/9.
        assert!((f.d[2] + 4.0 / 9.0).abs() < 1e-15);
        assert_eq!((-f).v, -f.v);
        assert_eq!(f.scale(2.0).d[2], 2.0 * f.d[2]);
        // sin and cos of x y at (0.5, 2): d/dx sin(xy) = y cos(xy), d/dy cos(xy) = -x sin(xy).
        let (s, c) = (Dual3::var(0.5, 0) * Dual3::var(2.0, 1)).sin_cos();
        assert!((s.v - libm::sin(1.0)).abs() < 1e-15 && (c.v - libm::cos(1.0)).abs() < 1e-15);
        assert!((s.d[0] - 2.0 * libm::cos(1.0)).abs() < 1e-15);
        assert!((c.d[1] + 0.5 * libm::sin(1.0)).abs() < 1e-15);
        assert_eq!(s.value(), s.v);
        // atan2(y, x) at (1, 2): d/dy = x / (x^2 + y^2) = 0.4, d/dx = -y / (x^2 + y^2) = -0.2.
        let a = Dual3::var(1.0, 0).atan2(Dual3::var(2.0, 1));
        assert!((a.v - libm::atan2(1.0, 2.0)).abs() < 1e-15);
        assert!((a.d[0] - 0.4).abs() < 1e-15 && (a.d[1] + 0.2).abs() < 1e-15 && a.d[2] == 0.0);
    }
}
