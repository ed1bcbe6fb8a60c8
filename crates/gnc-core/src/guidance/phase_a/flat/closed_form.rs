//! The closed form of paper Eqs. 16-18 and its Jacobian, rewritten so that nothing divides by
//! L1 (or L1^2) and nothing cancels catastrophically when L1 t -> 0.
//!
//! # Derivation
//!
//! With s(tau) = L3 - L1 tau the thrust direction of Eq. 15 is sin(theta) = -s / sqrt(1+s^2),
//! cos(theta) = -1 / sqrt(1+s^2). Substitute s = sinh(phi): sin(theta) = -tanh(phi),
//! cos(theta) = -sech(phi). Let phi_0 = asinh(L3), phi_t = asinh(L3 - L1 t) and
//!
//! ```text
//! delta = phi_0 - phi_t,   z = delta / 2,   mu = (phi_0 + phi_t) / 2.
//! ```
//!
//! Every integral of Eq. 4 over [0, t] is then a *mean* of the thrust direction, and the means
//! have exact forms in (mu, z) that are divided differences evaluated without a division:
//!
//! ```text
//! mean sin(theta) = -(f(L3) - f(s)) / (L1 t)            = -tanh(mu)            (f = sqrt(1+s^2))
//! mean cos(theta) = -(asinh(L3) - asinh(s)) / (L1 t)    = -E(z) / cosh(mu)     (E(z) = z / sinh z)
//! x - x0 - vx0 t + g t^2/2 = -(a t^2 / 2) (tanh(mu) + P(delta) / cosh^2(mu)),
//! P(delta) = (sinh(delta) - delta) / (4 sinh^2(delta/2)).
//! ```
//!
//! These are Eqs. 16-18 exactly (expand sinh/cosh of phi_0 +/- phi_t), and at L1 t = 0 they
//! reduce to the constant-direction burn. tanh(mu), cosh^2(mu), sinh(delta), cosh(delta) follow
//! algebraically from L3, s and their square roots (`cosh(2 mu) = rho_0 rho_t + L3 s`, ...), each
//! written so that no two terms of opposite sign are added. The only cancellations left are the
//! one-variable functions `sinh(v) - v` and `z cosh z - sinh z`, which are evaluated by their
//! Taylor series in z for |z| <= 2 (series in L1 t: z = (L1 t) / (2 sqrt(1+L3^2)) + O((L1 t)^2)),
//! and by their closed forms beyond, where the cancellation costs at most a factor ~2. The
//! series are truncated below 1e-17 relative, so both branches agree to rounding at the switch.
//!
//! # Jacobian
//!
//! Differentiating under the integral sign and integrating by parts (again without dividing by
//! L1) gives, with rho_0 = sqrt(1+L3^2), rho_t = sqrt(1+s(t)^2),
//!
//! ```text
//! d vx / d L3 = -a t cosh(z) / (cosh(mu) rho_0 rho_t)
//! d vy / d L3 =  a t tanh(mu) / (rho_0 rho_t)
//! d x  / d L3 = -a t^2 / (2 cosh^2(mu) rho_0)
//! d vx / d L1 =  a t^2 / (2 cosh^2(mu) rho_t)
//! d vy / d L1 =  a t^2 (Q(z) - tanh(mu) E(z)) / (2 cosh(mu) rho_t),  Q(z) = (z cosh z - sinh z) / sinh^2 z
//! d x  / d L1 =  a t^3 (1/2 - P'(delta) - P(delta) tanh(mu)) / (2 cosh^2(mu) rho_t)
//! d (x, vx, vy) / d t = (vx, a sin(theta(t)) - g, a cos(theta(t)))
//! ```
//!
//! with P'(delta) = (z cosh z - sinh z) / (2 sinh^3 z).
//!
//! Validity: |L3| and |L3 - L1 t| below ~1e150 (their squares must not overflow).

/// Number of terms of the two Taylor series (|z| <= [`SERIES_Z_MAX`] = 2): the first omitted
/// term is below 1e-17 relative (16^16 / 35! and 34 4^16 / 35! respectively).
const N_SERIES: usize = 17;

/// |z| up to which the series are used.
pub(crate) const SERIES_Z_MAX: f64 = 2.0;

/// Coefficients of T3(2z) = (sinh(2z) - 2z) / (2z)^3 = sum_k 4^k z^(2k) / (2k+3)!.
const T3_COEFFS: [f64; N_SERIES] = series_coeffs(false);
/// Coefficients of R(z) = (z cosh z - sinh z) / z^3 = sum_k (2k+2) z^(2k) / (2k+3)!.
const R_COEFFS: [f64; N_SERIES] = series_coeffs(true);

const fn series_coeffs(r: bool) -> [f64; N_SERIES] {
    let mut out = [0.0; N_SERIES];
    let mut k = 0;
    while k < N_SERIES {
        // 1 / (2k+3)!
        let mut v = 1.0;
        let mut i = 2;
        while i <= 2 * k + 3 {
            v /= i as f64;
            i += 1;
        }
        if r {
            v *= (2 * k + 2) as f64;
        } else {
            let mut j = 0;
            while j < k {
                v *= 4.0;
                j += 1;
            }
        }
        out[k] = v;
        k += 1;
    }
    out
}

/// Polynomial in y with the coefficients `coeffs`, split into four interleaved Horner chains in
/// y^4 (shorter dependency chain than one Horner recurrence; same accuracy for the positive,
/// fast-decreasing coefficients used here).
#[inline]
fn poly(coeffs: &[f64; N_SERIES], y: f64) -> f64 {
    let y2 = y * y;
    let y4 = y2 * y2;
    let mut acc = [0.0; 4];
    let mut k = N_SERIES;
    while k > 0 {
        k -= 1;
        acc[k % 4] = acc[k % 4] * y4 + coeffs[k];
    }
    // The chains were advanced once per coefficient of their own residue class, so chain j
    // holds sum_i c_{4i+j} y4^i.
    acc[0] + y * acc[1] + y2 * (acc[2] + y * acc[3])
}

/// Everything the state and its Jacobian need at time t, for given (L1, L3).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Kernel {
    /// s(t) = L3 - L1 t = tan(theta(t)).
    pub s: f64,
    /// sqrt(1 + L3^2).
    pub rho0: f64,
    /// sqrt(1 + s(t)^2).
    pub rhot: f64,
    /// tanh(mu) = -(mean of sin(theta) over [0, t]).
    pub th: f64,
    /// 1 / cosh(mu).
    pub ich: f64,
    /// 1 / cosh^2(mu).
    pub ich2: f64,
    /// cosh(z).
    pub cz: f64,
    /// E(z) = z / sinh(z).
    pub e: f64,
    /// P(delta) = (sinh(delta) - delta) / (4 sinh^2(z)).
    pub p: f64,
    /// P'(delta) = (z cosh z - sinh z) / (2 sinh^3 z).
    pub dp: f64,
    /// Q(z) = (z cosh z - sinh z) / sinh^2 z.
    pub q: f64,
}

impl Kernel {
    /// Evaluates the kernel. Finite for finite inputs with |L3|, |L3 - L1 t| < ~1e150.
    #[inline]
    pub(crate) fn new(l1: f64, l3: f64, t: f64) -> Kernel {
        Kernel::with_rho0(l1, l3, t, libm::sqrt(1.0 + l3 * l3))
    }

    /// [`Kernel::new`] with `rho0` = sqrt(1 + L3^2) already known (the previous arc's `rhot`
    /// where this arc starts at its end).
    #[inline(always)]
    pub(crate) fn with_rho0(l1: f64, l3: f64, t: f64, rho0: f64) -> Kernel {
        let c = l3;
        let s = l3 - l1 * t;
        let c2 = c * c;
        let s2 = s * s;
        let rhot = libm::sqrt(1.0 + s2);
        let cs = c * s;
        let pp = rho0 * rhot; // cosh(phi0) cosh(phit)
        // 1 + c^2 + s^2 = (rho0 rhot)^2 - (c s)^2, used to avoid the cancellation in
        // rho0 rhot -/+ c s.
        let sum_sq = 1.0 + c2 + s2;
        let d = c - s; // = L1 t (exact by Sterbenz when close)
        let (cosh_d, sinh_d, cosh_2m, sinh_2m);
        if cs > 0.0 {
            cosh_d = sum_sq / (pp + cs);
            sinh_d = d * (c + s) / (c * rhot + s * rho0);
            cosh_2m = pp + cs;
            sinh_2m = c * rhot + s * rho0;
        } else if cs < 0.0 {
            cosh_d = pp - cs;
            sinh_d = c * rhot - s * rho0;
            cosh_2m = sum_sq / (pp - cs);
            sinh_2m = d * (c + s) / (c * rhot - s * rho0);
        } else {
            // c = 0 or s = 0: all four forms are free of cancellation.
            cosh_d = pp;
            sinh_d = c * rhot - s * rho0;
            cosh_2m = pp;
            sinh_2m = c * rhot + s * rho0;
        }
        let sig = 1.0 + cosh_2m; // 2 cosh^2(mu)
        let th = sinh_2m / sig;
        let ich2 = 2.0 / sig;
        let ich = libm::sqrt(ich2);
        // Half angle z = delta / 2.
        let cz = libm::sqrt(0.5 * (1.0 + cosh_d));
        let sz = sinh_d / (2.0 * cz);
        let asz = libm::fabs(sz);
        // asinh(sz), with sqrt(1 + sz^2) = cz already known.
        let z = libm::copysign(libm::log1p(asz + asz * asz / (1.0 + cz)), sz);
        let (e, p, dp, q) = if libm::fabs(z) <= SERIES_Z_MAX {
            half_angle_series(z, sz)
        } else {
            half_angle_direct(z, sz, cz)
        };
        Kernel { s, rho0, rhot, th, ich, ich2, cz, e, p, dp, q }
    }
}

/// (E, P, P', Q) of z = delta / 2 by the Taylor series (|z| <= 2).
#[inline]
fn half_angle_series(z: f64, sz: f64) -> (f64, f64, f64, f64) {
    let e = if sz == 0.0 { 1.0 } else { z / sz };
    let y = z * z;
    let t3 = poly(&T3_COEFFS, y);
    let r = poly(&R_COEFFS, y);
    let e2 = e * e;
    (e, 2.0 * z * t3 * e2, 0.5 * r * e2 * e, z * r * e2)
}

/// (E, P, P', Q) of z = delta / 2 by their closed forms (|z| > 2; z != 0).
#[inline]
fn half_angle_direct(z: f64, sz: f64, cz: f64) -> (f64, f64, f64, f64) {
    let e = z / sz;
    let coth = cz / sz;
    let isz2 = 1.0 / (sz * sz);
    let zc1 = z * coth - 1.0;
    (e, 0.5 * (coth - z * isz2), 0.5 * zc1 * isz2, zc1 / sz)
}

/// Displacements over [0, t] caused by the thrust alone (a = 1): (x, vx, vy).
#[inline]
pub(crate) fn unit_thrust_displacement(k: &Kernel, t: f64) -> (f64, f64, f64) {
    let dvx = -t * k.th;
    let dvy = -t * k.e * k.ich;
    let dx = -0.5 * t * t * (k.th + k.p * k.ich2);
    (dx, dvx, dvy)
}

/// Partial derivatives of (x, vx, vy) at t with respect to (L1, L3), for a = 1.
/// Rows: x, vx, vy; columns: L1, L3.
#[inline]
pub(crate) fn unit_thrust_sensitivity(k: &Kernel, t: f64) -> [[f64; 2]; 3] {
    let t2 = t * t;
    let ir0 = 1.0 / k.rho0;
    let irt = 1.0 / k.rhot;
    let dx_dl1 = 0.5 * t2 * t * k.ich2 * irt * (0.5 - k.dp - k.p * k.th);
    let dx_dl3 = -0.5 * t2 * k.ich2 * ir0;
    let dvx_dl1 = 0.5 * t2 * k.ich2 * irt;
    let dvx_dl3 = -t * k.cz * k.ich * ir0 * irt;
    let dvy_dl1 = 0.5 * t2 * (k.q - k.th * k.e) * k.ich * irt;
    let dvy_dl3 = t * k.th * ir0 * irt;
    [[dx_dl1, dx_dl3], [dvx_dl1, dvx_dl3], [dvy_dl1, dvy_dl3]]
}

/// The position change along the primer's constant axis caused by the thrust alone (a = 1),
/// `dY` (its partial derivatives with respect to (L1, L3): [`unit_thrust_cross_sensitivity`]).
///
/// In the frame of [`unit_thrust_displacement`] the thrust is -(s, 1)/sqrt(1+s^2); the paper
/// never writes the second position, y(t) = integral over [0, t] of (t - tau) cos(theta), which
/// the fixed-downrange problem needs (model §13). In the kernel's variables (no division by L1):
///
/// ```text
/// dY        = -t^2 (rho_t / 2 + s(t) P(delta)) / cosh^2(mu)
/// dY / dL1  = -t^3 tanh(mu) P'(delta) / cosh^2(mu)
/// dY / dL3  = t (d vy / d L3) + d vy / d L1
/// ```
///
/// The first is (rho_0 - rho_t - s(t) (asinh L3 - asinh s(t))) / L1^2 with cosh(phi_0) =
/// cosh(phi_t + delta) expanded; the second differentiates it in eps = L1 t at fixed L3 (dY =
/// t^2 F(eps, L3)), using tanh(mu) - tanh(phi_t) = sinh(z) / (cosh(mu) rho_t) and
/// sinh(z) / 2 - P cosh(z) = sinh(z) P'; the third is the integral of (t - tau) d cos(theta) / ds
/// split as t times that of d cos / ds minus that of tau d cos / ds.
#[inline]
pub(crate) fn unit_thrust_cross_displacement(k: &Kernel, t: f64) -> f64 {
    let t2 = t * t;
    -t2 * k.ich2 * (0.5 * k.rhot + k.s * k.p)
}

/// `(dY/dL1, dY/dL3)` of [`unit_thrust_cross_displacement`] (its documentation gives them);
/// `sens` is [`unit_thrust_sensitivity`] of the same kernel.
#[inline]
pub(crate) fn unit_thrust_cross_sensitivity(k: &Kernel, t: f64, sens: &[[f64; 2]; 3]) -> (f64, f64) {
    let t2 = t * t;
    let dy_dl1 = -t2 * t * k.ich2 * k.dp * k.th;
    let dy_dl3 = t * sens[2][1] + sens[2][0];
    (dy_dl1, dy_dl3)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent reference: Taylor series in eps = L1 t around s = L3, from the recurrence of
    /// p(u) = (1+u^2)^(-1/2): (1+u^2) p' = -u p.
    fn series_reference(l1: f64, l3: f64, t: f64) -> (f64, f64, f64) {
        let eps = l1 * t;
        let rho2 = 1.0 + l3 * l3;
        let n = 60;
        let mut p = vec![0.0; n + 1];
        p[0] = 1.0 / libm::sqrt(rho2);
        for k in 0..n {
            let pk1 = if k == 0 { 0.0 } else { p[k - 1] };
            p[k + 1] = -((2 * k + 1) as f64 * l3 * p[k] + k as f64 * pk1) / (rho2 * (k + 1) as f64);
        }
        // q = u p: q_k = c p_k + p_{k-1}
        let (mut sp, mut sq, mut sx) = (0.0, 0.0, 0.0);
        let mut pw = 1.0; // (-eps)^k
        for k in 0..n {
            let qk = l3 * p[k] + if k == 0 { 0.0 } else { p[k - 1] };
            sp += p[k] * pw / (k + 1) as f64;
            sq += qk * pw / (k + 1) as f64;
            sx += qk * pw / ((k + 1) * (k + 2)) as f64;
            pw *= -eps;
        }
        // means: cos = -sp, sin = -sq; x: -t^2 sx
        (-t * t * sx, -t * sq, -t * sp)
    }

    fn naive(l1: f64, l3: f64, t: f64) -> (f64, f64, f64) {
        let s = l3 - l1 * t;
        let f = |u: f64| libm::sqrt(1.0 + u * u);
        let dx = -(f(l3) / l1) * t
            - (1.0 / (l1 * l1)) * (s / 2.0) * f(s)
            - (1.0 / (2.0 * l1 * l1)) * libm::asinh(s)
            + (1.0 / (l1 * l1)) * (l3 / 2.0 * f(l3) + libm::asinh(l3) / 2.0);
        let dvx = (f(s) - f(l3)) / l1;
        let dvy = (libm::asinh(s) - libm::asinh(l3)) / l1;
        (dx, dvx, dvy)
    }

    fn close(a: f64, b: f64, scale: f64, tol: f64) -> bool {
        (a - b).abs() <= tol * scale
    }

    #[test]
    fn coefficients() {
        assert!((T3_COEFFS[0] - 1.0 / 6.0).abs() < 1e-17);
        assert!((T3_COEFFS[1] - 4.0 / 120.0).abs() < 1e-17);
        assert!((R_COEFFS[0] - 1.0 / 3.0).abs() < 1e-17);
        assert!((R_COEFFS[1] - 1.0 / 30.0).abs() < 1e-17);
    }

    #[test]
    fn matches_taylor_reference_for_small_l1t() {
        for &l3 in &[0.0, -1e-300, 1e-8, -0.35, 0.6, 3.8, -12.0] {
            for &eps in &[0.0, 1e-14, -1e-10, 1e-7, -1e-4, 3e-3, -0.02, 0.1, -0.3] {
                let t = 500.0;
                let l1 = eps / t;
                let k = Kernel::new(l1, l3, t);
                let got = unit_thrust_displacement(&k, t);
                let want = series_reference(l1, l3, t);
                let sx = t * t;
                assert!(close(got.0, want.0, sx, 2e-15), "x l3={l3} eps={eps}: {} vs {}", got.0, want.0);
                assert!(close(got.1, want.1, t, 2e-15), "vx l3={l3} eps={eps}");
                assert!(close(got.2, want.2, t, 2e-15), "vy l3={l3} eps={eps}");
            }
        }
    }

    #[test]
    fn matches_naive_formula_where_it_is_accurate() {
        for &l3 in &[0.0, -0.35, 0.6, 3.8, -12.0] {
            for &eps in &[0.7, -1.5, 4.0, -11.0, 25.0] {
                let t = 100.0;
                let l1 = eps / t;
                let k = Kernel::new(l1, l3, t);
                let got = unit_thrust_displacement(&k, t);
                let want = naive(l1, l3, t);
                assert!(close(got.0, want.0, t * t, 1e-12), "x l3={l3} eps={eps}: {} vs {}", got.0, want.0);
                assert!(close(got.1, want.1, t, 1e-13), "vx l3={l3} eps={eps}");
                assert!(close(got.2, want.2, t, 1e-13), "vy l3={l3} eps={eps}");
            }
        }
    }

    #[test]
    fn continuous_across_series_switch() {
        // Both branches at the same z, at and around the switch |z| = 2.
        for &z in &[1.9, 2.0 - 1e-12, 2.0, 2.0 + 1e-12, 2.1, -2.0, -1.95] {
            let sz = libm::sinh(z);
            let cz = libm::cosh(z);
            let a = half_angle_series(z, sz);
            let b = half_angle_direct(z, sz, cz);
            for (u, v) in [(a.0, b.0), (a.1, b.1), (a.2, b.2), (a.3, b.3)] {
                assert!((u - v).abs() <= 4e-16 * u.abs().max(v.abs()) * 4.0, "z={z}: {u} vs {v}");
            }
        }
    }
}
