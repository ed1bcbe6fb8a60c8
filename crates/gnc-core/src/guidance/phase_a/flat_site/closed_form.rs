//! The closed form of the fixed-downrange flat problem (model §13) and its exact Jacobian.
//!
//! The primer p(tau) = A - B tau moves along a straight line, so in the axes turned to that line
//! (e1 along B, e2 across it, oriented so that c = A . e2 > 0) it is c (s(tau) e1 + e2) with
//! s = L3 - L1 tau, L3 = (A . e1) / c, L1 = |B| / c: the paper's linear tangent law on the turned
//! axes, whose closed form (the kernel of [`crate::guidance::phase_a::flat`], free of 1/L1) gives the displacement
//! along e1 (x, v_x) and the velocity along e2; the position along e2 is
//! [`unit_thrust_cross_displacement`]. Gravity stays in the untouched frame (it is added by the
//! caller), so nothing else has to be projected.
//!
//! # Jacobian
//!
//! Perturbing A moves (L1, L3) only: dL3 = (dA . e1 - L3 dA . e2) / c, dL1 = -L1 (dA . e2) / c.
//! Perturbing B also turns the axes: with w = (e2 . dB) / |B|, de1 = w e2, de2 = -w e1, hence
//! dL3 = (1 + L3^2) w, dL1 = (e1 . dB) / c + L1 L3 w, and the displacement D = D_1 e1 + D_2 e2
//! gains w (D_1 e2 - D_2 e1). These terms are O(1/|B|) and cancel as |B| -> 0; below
//! |B| dt < [`SMALL_TURN`] |A| the B-columns are taken at B = 0 instead, where
//! du/dB = (I - n n^T) tau / |A| (n = A / |A|) integrates to (I - n n^T) dt^2 / (2 |A|) for the
//! velocity and (I - n n^T) dt^3 / (6 |A|) for the position (relative error O(|B| dt / |A|),
//! which only slows Newton's last step).

use crate::guidance::phase_a::flat::closed_form::{
    Kernel, unit_thrust_cross_displacement, unit_thrust_cross_sensitivity, unit_thrust_displacement,
    unit_thrust_sensitivity,
};

/// A vector of the flat frame (x up, y downrange).
pub(super) type V2 = [f64; 2];
/// A 2x2 matrix, `m[i][j]` = d (component i) / d (argument j).
pub(super) type M2 = [[f64; 2]; 2];

/// |B| dt / |A| below which the B-columns use the constant-direction limit.
const SMALL_TURN: f64 = 1e-7;

/// The unit-thrust displacement (a = 1, no gravity, no initial velocity) of one arc of duration
/// `dt` under the primer A - B tau, and its derivatives.
#[derive(Debug, Clone, Copy)]
pub(super) struct Segment {
    /// Position change (x, y).
    pub dp: V2,
    /// Velocity change (v_x, v_y).
    pub dv: V2,
    /// d dp / d A.
    pub dp_da: M2,
    /// d dp / d B.
    pub dp_db: M2,
    /// d dv / d A.
    pub dv_da: M2,
    /// d dv / d B.
    pub dv_db: M2,
    /// The thrust direction at the end of the arc, -p(dt) / |p(dt)| (d dv / d dt).
    pub u_end: V2,
}

/// |v| for the primer's vectors (of order 1: no overflow, so no `hypot`).
#[inline]
fn norm(v: V2) -> f64 {
    libm::sqrt(v[0] * v[0] + v[1] * v[1])
}

#[inline]
fn dot(a: V2, b: V2) -> f64 {
    a[0] * b[0] + a[1] * b[1]
}

/// Whether every component of `vs` is finite, without a branch per component: x * 0 is +-0
/// for a finite x and NaN otherwise, so the sum is 0 exactly when all are finite.
#[inline]
fn all_finite(vs: &[V2]) -> bool {
    vs.iter().fold(0.0, |acc, v| acc + v[0] * 0.0 + v[1] * 0.0) == 0.0
}

/// Outer product `u v^T`.
#[inline]
fn outer(u: V2, v: V2) -> M2 {
    [[u[0] * v[0], u[0] * v[1]], [u[1] * v[0], u[1] * v[1]]]
}

#[inline]
fn add(a: M2, b: M2) -> M2 {
    [[a[0][0] + b[0][0], a[0][1] + b[0][1]], [a[1][0] + b[1][0], a[1][1] + b[1][1]]]
}

/// The thrust direction -p / |p|; `None` where the primer vanishes.
#[inline]
pub(super) fn thrust_direction(p: V2) -> Option<V2> {
    let n = norm(p);
    (n > 0.0 && n.is_finite()).then(|| [-p[0] / n, -p[1] / n])
}

/// The primer's line in the turned axes of one arc and the arc's unit-thrust displacement: the
/// values of a [`Segment`], and what its derivatives are formed from.
#[derive(Debug, Clone, Copy)]
pub(super) struct Arc {
    /// |A| at the arc's start.
    na: f64,
    /// L3 at the arc's start.
    l3: f64,
    k: Kernel,
    /// Position along e1 and e2, velocity along e1 and e2.
    dx1: f64,
    dx2: f64,
    dv1: f64,
    dv2: f64,
    /// Position and velocity changes (x, y).
    pub dp: V2,
    pub dv: V2,
}

/// The primer's line a - b tau in the turned axes, shared by every segment of one arc (B is
/// along e1, so c = p(tau) . e2 is the same all along it and only L3 moves, by -L1 tau).
#[derive(Debug, Clone, Copy)]
pub(super) struct Line {
    /// |B|.
    lam: f64,
    /// The turned axes and c = A . e2 > 0.
    e1: V2,
    e2: V2,
    c: f64,
    /// L1, and L3 at tau = 0.
    l1: f64,
    pub l3: f64,
}

impl Arc {
    /// L3 and sqrt(1 + L3^2) at the arc's end, where the next arc on the same line starts.
    #[inline(always)]
    pub(super) fn end(&self) -> (f64, Option<f64>) {
        (self.k.s, Some(self.k.rhot))
    }
}

/// [`Line`] of the primer `a - b tau`; `None` where it passes through the origin (c = 0: the
/// thrust reverses) or `a` vanishes.
#[inline(always)]
pub(super) fn line(a: V2, b: V2) -> Option<Line> {
    let na = norm(a);
    let lam = norm(b);
    if !(na > 0.0 && na.is_finite() && lam.is_finite()) {
        return None;
    }
    // e1 along B; without B any axis across A (then A . e1 = 0, L1 = 0).
    let e1 = if lam > 0.0 { [b[0] / lam, b[1] / lam] } else { [a[1] / na, -a[0] / na] };
    let mut e2 = [-e1[1], e1[0]];
    let mut c = dot(a, e2);
    if c < 0.0 {
        e2 = [-e2[0], -e2[1]];
        c = -c;
    }
    if c.is_nan() || c <= 0.0 {
        return None;
    }
    Some(Line { lam, e1, e2, c, l1: lam / c, l3: dot(a, e1) / c })
}

/// [`Arc`] of `dt` seconds along `line` from its point where L3 = `l3`, `rho0` = sqrt(1 + l3^2)
/// where known (the previous arc's end); |p| there is c rho0.
#[inline(always)]
fn arc_on(line: &Line, l3: f64, rho0: Option<f64>, dt: f64) -> Arc {
    let Line { e1, e2, c, l1, .. } = *line;
    let k = match rho0 {
        Some(r) => Kernel::with_rho0(l1, l3, dt, r),
        None => Kernel::new(l1, l3, dt),
    };
    let (dx1, dv1, dv2) = unit_thrust_displacement(&k, dt);
    let dx2 = unit_thrust_cross_displacement(&k, dt);
    let turn = |p: f64, q: f64| [p * e1[0] + q * e2[0], p * e1[1] + q * e2[1]];
    let dp = turn(dx1, dx2);
    let dv = turn(dv1, dv2);
    Arc { na: c * k.rho0, l3, k, dx1, dx2, dv1, dv2, dp, dv }
}

/// [`Arc`] of `dt` seconds under the primer `a - b tau`; `None` where the primer's line passes
/// through the origin or the primer vanishes.
#[cfg(test)]
fn arc(a: V2, b: V2, dt: f64) -> Option<(Line, Arc)> {
    let line = line(a, b)?;
    Some((line, arc_on(&line, line.l3, None, dt)))
}

/// The values of [`segment`] (its `dp`, `dv`) on `line` from its point where L3 = `l3` (`rho0`
/// as [`arc_on`]'s), without its derivatives, which [`segment_of`] completes; `None` where a
/// value is not finite.
///
/// Worst case: one kernel of [`crate::guidance::phase_a::flat`] and a few multiplications.
pub(super) fn segment_values(line: &Line, l3: f64, rho0: Option<f64>, dt: f64) -> Option<Arc> {
    let s = arc_on(line, l3, rho0, dt);
    all_finite(&[s.dp, s.dv, end_direction(line, &s)]).then_some(s)
}

/// [`segment`] on `line` from its point where L3 = `l3` (see [`segment_values`]); the arc's
/// start primer is `a`.
pub(super) fn segment_on(line: &Line, l3: f64, rho0: Option<f64>, a: V2, dt: f64) -> Option<(Arc, Segment)> {
    let s = arc_on(line, l3, rho0, dt);
    Some((s, segment_of(line, &s, a, dt)?))
}

/// The thrust direction at the end of the arc, -p(dt) / |p(dt)|: with p(dt) = c (s e1 + e2)
/// in the turned axes (c > 0), -(s e1 + e2) / sqrt(1 + s^2), from the kernel's values.
#[inline(always)]
fn end_direction(line: &Line, s: &Arc) -> V2 {
    let (sk, rho, e1, e2) = (s.k.s, s.k.rhot, line.e1, line.e2);
    [-(sk * e1[0] + e2[0]) / rho, -(sk * e1[1] + e2[1]) / rho]
}

/// One arc of `dt` seconds under the primer `a - b tau` ([`Segment`]). `None` where the primer's
/// line passes through the origin (c = 0: the thrust reverses) or the primer vanishes.
///
/// Worst case: one kernel of [`crate::guidance::phase_a::flat`] (four `sqrt`, one `log1p`, two 17-term
/// polynomials) and a few dozen multiplications.
#[cfg(test)]
pub(super) fn segment(a: V2, b: V2, dt: f64) -> Option<Segment> {
    let (line, s) = arc(a, b, dt)?;
    segment_of(&line, &s, a, dt)
}

/// [`segment`] from the [`Arc`] of the same `a`, `b`, `dt` ([`segment_values`]).
#[inline(always)]
pub(super) fn segment_of(line: &Line, s: &Arc, a: V2, dt: f64) -> Option<Segment> {
    let Line { lam, e1, e2, c, l1, .. } = *line;
    let Arc { na, l3, k, dx1, dx2, dv1, dv2, dp, dv } = *s;
    let sens = unit_thrust_sensitivity(&k, dt);
    let (dx2_dl1, dx2_dl3) = unit_thrust_cross_sensitivity(&k, dt, &sens);
    // (d/dL1, d/dL3) of the turned components: position along e1, e2; velocity along e1, e2.
    let (p1, p2) = ((sens[0][0], sens[0][1]), (dx2_dl1, dx2_dl3));
    let (v1, v2) = ((sens[1][0], sens[1][1]), (sens[2][0], sens[2][1]));
    // Gradients of L1 and L3 in A.
    let ga_l1 = [-l1 * e2[0] / c, -l1 * e2[1] / c];
    let ga_l3 = [(e1[0] - l3 * e2[0]) / c, (e1[1] - l3 * e2[1]) / c];
    let grad = |g1: V2, g3: V2, s: (f64, f64)| [s.0 * g1[0] + s.1 * g3[0], s.0 * g1[1] + s.1 * g3[1]];
    let along = |s1: (f64, f64), s2: (f64, f64), g1: V2, g3: V2| {
        add(outer(e1, grad(g1, g3, s1)), outer(e2, grad(g1, g3, s2)))
    };
    let dp_da = along(p1, p2, ga_l1, ga_l3);
    let dv_da = along(v1, v2, ga_l1, ga_l3);
    let (dp_db, dv_db) = if lam * dt > SMALL_TURN * na {
        let gb_l3 = [(1.0 + l3 * l3) * e2[0] / lam, (1.0 + l3 * l3) * e2[1] / lam];
        let gb_l1 = [e1[0] / c + l1 * l3 * e2[0] / lam, e1[1] / c + l1 * l3 * e2[1] / lam];
        let e2w = [e2[0] / lam, e2[1] / lam];
        // The turn of the axes: w (D_1 e2 - D_2 e1).
        let frame = |d1: f64, d2: f64| outer([d1 * e2[0] - d2 * e1[0], d1 * e2[1] - d2 * e1[1]], e2w);
        (add(along(p1, p2, gb_l1, gb_l3), frame(dx1, dx2)), add(along(v1, v2, gb_l1, gb_l3), frame(dv1, dv2)))
    } else {
        let n = [a[0] / na, a[1] / na];
        let proj = [[1.0 - n[0] * n[0], -n[0] * n[1]], [-n[1] * n[0], 1.0 - n[1] * n[1]]];
        let scaled = |k: f64| [[proj[0][0] * k, proj[0][1] * k], [proj[1][0] * k, proj[1][1] * k]];
        (scaled(dt * dt * dt / (6.0 * na)), scaled(dt * dt / (2.0 * na)))
    };
    let u_end = end_direction(line, s);
    let all = [dp, dv, u_end, dp_da[0], dp_da[1], dp_db[0], dp_db[1], dv_da[0], dv_da[1], dv_db[0], dv_db[1]];
    all_finite(&all).then_some(Segment { dp, dv, dp_da, dp_db, dv_da, dv_db, u_end })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Independent reference: the unit-thrust arc by composite Simpson quadrature of
    /// u(tau) = -(A - B tau) / |A - B tau| (and (dt - tau) u for the position).
    fn quadrature(a: V2, b: V2, dt: f64) -> (V2, V2) {
        let n = 20_000;
        let h = dt / f64::from(n);
        let (mut p, mut v) = ([0.0; 2], [0.0; 2]);
        for i in 0..=n {
            let tau = f64::from(i) * h;
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let u = thrust_direction([a[0] - b[0] * tau, a[1] - b[1] * tau]).unwrap();
            for k in 0..2 {
                v[k] += w * u[k];
                p[k] += w * (dt - tau) * u[k];
            }
        }
        (p.map(|x| x * h / 3.0), v.map(|x| x * h / 3.0))
    }

    const CASES: [(V2, V2, f64); 6] = [
        ([-0.36, 0.93], [-2.5e-4, 1.2e-3], 507.0),
        ([0.64, 0.77], [0.08, -0.146], 509.0),
        ([0.905, -0.424], [0.104, -0.194], 515.0),
        ([0.6, 0.8], [0.0, 0.0], 100.0),
        ([0.3, -0.95], [1e-12, 3e-12], 50.0),
        ([-0.2, 0.98], [-0.009, 0.006], 158.0),
    ];

    #[test]
    fn segment_matches_quadrature() {
        for (a, b, dt) in CASES {
            let s = segment(a, b, dt).unwrap();
            let (p, v) = quadrature(a, b, dt);
            for k in 0..2 {
                assert!((s.dp[k] - p[k]).abs() < 1e-9 * dt * dt, "{a:?} {b:?}: {:?} vs {p:?}", s.dp);
                assert!((s.dv[k] - v[k]).abs() < 1e-11 * dt, "{a:?} {b:?}: {:?} vs {v:?}", s.dv);
            }
        }
    }

    #[test]
    fn jacobian_matches_central_differences() {
        for (a, b, dt) in CASES {
            let s = segment(a, b, dt).unwrap();
            for j in 0..2 {
                let h = 1e-6;
                let mut ap = a;
                let mut am = a;
                ap[j] += h;
                am[j] -= h;
                let (sp, sm) = (segment(ap, b, dt).unwrap(), segment(am, b, dt).unwrap());
                let hb = 1e-7;
                let mut bp = b;
                let mut bm = b;
                bp[j] += hb;
                bm[j] -= hb;
                let (tp, tm) = (segment(a, bp, dt).unwrap(), segment(a, bm, dt).unwrap());
                for i in 0..2 {
                    let fd = |x: f64, y: f64, step: f64| (x - y) / (2.0 * step);
                    let checks = [
                        (s.dp_da[i][j], fd(sp.dp[i], sm.dp[i], h), dt * dt),
                        (s.dv_da[i][j], fd(sp.dv[i], sm.dv[i], h), dt),
                        (s.dp_db[i][j], fd(tp.dp[i], tm.dp[i], hb), dt * dt * dt),
                        (s.dv_db[i][j], fd(tp.dv[i], tm.dv[i], hb), dt * dt),
                    ];
                    for (n, (got, want, scale)) in checks.iter().enumerate() {
                        assert!(
                            (got - want).abs() <= 1e-6 * scale,
                            "{a:?} {b:?} check {n} [{i}][{j}]: {got} vs {want}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn all_finite_is_the_componentwise_test() {
        assert!(all_finite(&[[0.0, -0.0], [1e308, -5e-324], [-1e308, 3.0]]));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert!(!all_finite(&[[1.0, 2.0], [bad, 0.0]]));
            assert!(!all_finite(&[[0.0, bad], [1e308, 1e308]]));
        }
    }

    #[test]
    fn a_primer_through_the_origin_is_refused() {
        assert!(segment([0.6, 0.8], [0.6, 0.8], 10.0).is_none());
        assert!(segment([0.0, 0.0], [0.1, 0.0], 10.0).is_none());
    }
}
