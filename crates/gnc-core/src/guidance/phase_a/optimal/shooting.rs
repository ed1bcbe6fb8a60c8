//! The shooting of the optimal law (model §12): the state and costate equations, fixed-step RK4
//! over the scaled time, and the target residuals with their exact Jacobian (dual arithmetic) or
//! without it (plain arithmetic).

use super::dual::{Dual3, Num};
use super::problem::{OptimalGuess, OptimalProblem};

/// The shooting grid gives at least 1/WINDOW_SHARE of its steps to the tilt limit's window.
const WINDOW_SHARE: u32 = 4;

/// Time derivative of y = (r, v_r, v_t, m, lambda_r, lambda_vr, lambda_vt, xi) (model §12),
/// `t_go` before the hover point (where the terminal tilt limit may bind).
#[inline]
pub(super) fn derivative<T: Num>(p: &OptimalProblem, y: &[T; 8], t_go: T) -> [T; 8] {
    let [r, vr, vt, m, lr, lvr, lvt, _] = *y;
    let inv_r = T::cst(1.0) / r;
    let inv_r2 = inv_r * inv_r;
    let grav = inv_r2.scale(p.mu);
    // (3/2) mu R_M^2 J2 / r^4.
    let j2_term = (inv_r2 * inv_r2).scale(1.5 * p.mu * p.radius * p.radius * p.j2);
    let n = (lvr * lvr + lvt * lvt).sqrt();
    // Thrust acceleration: a_T u with u = -lambda_v / |lambda_v|, or on the tilt cone's edge.
    let (acc_r, acc_t) = match p.tilt_limit.edge(lvr, lvt, n, t_go) {
        None => {
            // a_T / |lambda_v|.
            let k = T::cst(p.thrust) / (m * n);
            (-(lvr * k), -(lvt * k))
        }
        Some((ur, ut)) => {
            let a = T::cst(p.thrust) / m;
            (a * ur, a * ut)
        }
    };
    let vt_r = vt * inv_r;
    [
        vr,
        vt * vt_r - grav - j2_term + acc_r,
        -(vr * vt_r) + acc_t,
        T::cst(-p.thrust / p.exhaust_velocity),
        -(lvr * (grav.scale(2.0) * inv_r + j2_term.scale(4.0) * inv_r - vt_r * vt_r)
            + lvt * vr * vt_r * inv_r),
        -lr + lvt * vt_r,
        -(lvr * vt_r).scale(2.0) + lvt * vr * inv_r,
        vt_r,
    ]
}

/// [`derivative`] with the site's constant costate lambda_xi (model §13), when given: H gains
/// lambda_xi v_t / r, so lambda_r' gains + lambda_xi v_t / r^2 and lambda_vt' gains
/// - lambda_xi / r.
#[inline]
pub(super) fn derivative_xi<T: Num>(p: &OptimalProblem, y: &[T; 8], t_go: T, lxi: Option<T>) -> [T; 8] {
    let mut d = derivative(p, y, t_go);
    if let Some(lxi) = lxi {
        let inv_r = T::cst(1.0) / y[0];
        d[4] = d[4] + lxi * y[2] * inv_r * inv_r;
        d[6] = d[6] - lxi * inv_r;
    }
    d
}

/// One RK4 step of length h of y' = k f(y, t_go), the step starting `g0` before the hover point
/// (a stage c h into the step is at t_go = g0 - k c h); `lxi` the site's lambda_xi
/// ([`derivative_xi`]).
#[inline]
pub(super) fn rk4<T: Num>(p: &OptimalProblem, y: &[T; 8], k: T, h: f64, g0: T, lxi: Option<T>) -> [T; 8] {
    let f = |y: &[T; 8], t_go: T| {
        let d = derivative_xi(p, y, t_go, lxi);
        d.map(|di| k * di)
    };
    let add = |y: &[T; 8], d: &[T; 8], c: f64| {
        let mut o = *y;
        for i in 0..8 {
            o[i] = y[i] + d[i].scale(c);
        }
        o
    };
    let g_half = g0 - k.scale(0.5 * h);
    let k1 = f(y, g0);
    let k2 = f(&add(y, &k1, 0.5 * h), g_half);
    let k3 = f(&add(y, &k2, 0.5 * h), g_half);
    let k4 = f(&add(y, &k3, h), g0 - k.scale(h));
    let mut o = *y;
    for i in 0..8 {
        o[i] = y[i] + (k1[i] + (k2[i] + k3[i]).scale(2.0) + k4[i]).scale(h / 6.0);
    }
    o
}

/// The shooting's initial state and costates (model §12): the measured state, lambda_r(0) and
/// lambda_v(0) = (cos, sin) of its direction angle (`lambda_v`: the pair, with its tangents), and
/// xi = 0.
#[inline]
pub(super) fn initial_state<T: Num>(p: &OptimalProblem, lambda_r0: T, lambda_v: (T, T)) -> [T; 8] {
    let (lvr, lvt) = lambda_v;
    [T::cst(p.r0), T::cst(p.v_r0), T::cst(p.v_t0), T::cst(p.m0), lambda_r0, lvr, lvt, T::cst(0.0)]
}

/// The shooting's propagation from `y` at t = 0 to the hover point t = `t_f` on `grid`
/// ((n1, n2, t_w) of [`OptimalProblem::grid`]): n1 RK4 steps in the scaled time over the free
/// arc, t_f - t_w long (its length carries the t_f tangent), then n2 over the tilt limit's
/// window of t_w seconds (n2 = 0: one uniform grid over [0, t_f]). `lambda_xi` is the site's
/// constant costate (model §13; `None` for the free-range problem, [`derivative_xi`]).
///
/// Worst case: `4 (n1 + n2)` evaluations of [`derivative_xi`].
#[inline]
pub(super) fn propagate<T: Num>(
    p: &OptimalProblem,
    mut y: [T; 8],
    t_f: T,
    grid: (u32, u32, f64),
    lambda_xi: Option<T>,
) -> [T; 8] {
    let (n1, n2, t_w) = grid;
    if n2 == 0 {
        let h = 1.0 / f64::from(n1);
        for i in 0..n1 {
            // t_go at the step's start: t_f (1 - tau_i).
            y = rk4(p, &y, t_f, h, t_f.scale(1.0 - f64::from(i) * h), lambda_xi);
        }
    } else {
        let d1 = t_f - T::cst(t_w);
        let h = 1.0 / f64::from(n1);
        for i in 0..n1 {
            y = rk4(p, &y, d1, h, t_f - d1.scale(f64::from(i) * h), lambda_xi);
        }
        let h = 1.0 / f64::from(n2);
        for i in 0..n2 {
            y = rk4(p, &y, T::cst(t_w), h, T::cst(t_w * (1.0 - f64::from(i) * h)), lambda_xi);
        }
    }
    y
}

/// Whether a shooting's end can be used: the residuals `f` (and the Jacobian `j`, when shot
/// with it) finite and mass left (`mass > 0`).
pub(super) fn usable_end<const N: usize>(f: &[f64; N], j: Option<&[[f64; N]; N]>, mass: f64) -> bool {
    f.iter().all(|v| v.is_finite())
        && j.is_none_or(|j| j.iter().all(|row| row.iter().all(|v| v.is_finite())))
        && mass > 0.0
}

impl OptimalProblem {
    /// The shooting's RK4 grid for `t_f` and `steps`: `(n1, n2, t_w)`, n1 equal steps over
    /// [0, t_f - t_w] and n2 over the last t_w seconds. Without a tilt limit, or when t_f is
    /// within the limit's window ([`super::TiltLimit::window`]) or `steps < 8`, one uniform grid:
    /// `(steps, 0, 0)`. Otherwise at least a quarter of the steps, and never a coarser step than
    /// on the free arc, resolve the window (where the thrust turns onto the cone's edge), the
    /// rest the free arc before it. The solver chooses it once per start (from the start's t_f)
    /// and keeps it through the iterations: the split jumps where steps t_w / t_f crosses an
    /// integer.
    pub fn grid(&self, t_f: f64, steps: u32) -> (u32, u32, f64) {
        let t_w = self.tilt_limit.window();
        // (Written so that a NaN t_f gives the uniform grid.)
        let split = t_w > 0.0 && t_f > t_w && steps >= 8;
        if !split {
            return (steps, 0, 0.0);
        }
        // At least a quarter of the steps, and never a coarser step in the window than on the
        // free arc.
        let share = libm::ceil(f64::from(steps) * t_w / t_f) as u32;
        let n2 = (steps / WINDOW_SHARE).max(share).min(steps - 2);
        (steps - n2, n2, t_w)
    }

    /// Residuals `(r(t_f) - r_f, v_r(t_f), v_t(t_f) - v_t,f)` (m, m/s, m/s) of the shooting from
    /// `g` with `steps` RK4 steps, and their exact Jacobian (columns: angle, lambda_r0, t_f).
    /// `None` when the integration is not finite or the mass runs out.
    ///
    /// Worst case: `4 steps` evaluations of the right-hand side in dual arithmetic (one sqrt and
    /// three divisions each).
    pub fn residuals_and_jacobian(&self, g: &OptimalGuess, steps: u32) -> Option<([f64; 3], [[f64; 3]; 3])> {
        self.shoot_dual(g, self.grid(g.t_f, steps))
    }

    /// Whether a guess of `unknowns` (t_f among them, the last) can be shot on `grid` ((n1, n2,
    /// t_w) of [`OptimalProblem::grid`]): all finite, 0 < t_f < burnout, a grid of steps that
    /// fits in t_f.
    pub(super) fn shootable(&self, unknowns: &[f64], grid: (u32, u32, f64)) -> bool {
        let t_f = unknowns.last().copied().unwrap_or(f64::NAN);
        unknowns.iter().all(|v| v.is_finite())
            && t_f > 0.0
            && t_f < self.burnout_time()
            && grid.0 + grid.1 > 0
            && (grid.1 == 0 || t_f > grid.2)
    }

    /// [`OptimalProblem::residuals_and_jacobian`] on a given grid (the solver keeps one grid for
    /// all the iterations of a start, so that the map it solves does not change under it).
    pub(super) fn shoot_dual(
        &self,
        g: &OptimalGuess,
        grid: (u32, u32, f64),
    ) -> Option<([f64; 3], [[f64; 3]; 3])> {
        if !self.shootable(&[g.angle, g.lambda_r0, g.t_f], grid) {
            return None;
        }
        let (s, c) = libm::sincos(g.angle);
        let lambda_v = (Dual3 { v: c, d: [-s, 0.0, 0.0] }, Dual3 { v: s, d: [c, 0.0, 0.0] });
        let y0 = initial_state(self, Dual3::var(g.lambda_r0, 1), lambda_v);
        let y = propagate(self, y0, Dual3::var(g.t_f, 2), grid, None);
        let f = [y[0].v - self.r_f, y[1].v, y[2].v - self.v_t_f];
        let j = [y[0].d, y[1].d, y[2].d];
        usable_end(&f, Some(&j), y[3].v).then_some((f, j))
    }

    /// Residuals of the shooting from `g` as [`OptimalProblem::residuals_and_jacobian`] gives
    /// them, without the Jacobian: the same RK4 map in plain arithmetic (about a quarter of the
    /// work of the dual one), for the line search's trial points. `None` as there.
    pub fn residuals(&self, g: &OptimalGuess, steps: u32) -> Option<[f64; 3]> {
        self.shoot_value(g, self.grid(g.t_f, steps))
    }

    /// [`OptimalProblem::residuals`] on a given grid.
    pub(super) fn shoot_value(&self, g: &OptimalGuess, grid: (u32, u32, f64)) -> Option<[f64; 3]> {
        if !self.shootable(&[g.angle, g.lambda_r0, g.t_f], grid) {
            return None;
        }
        let (s, c) = libm::sincos(g.angle);
        let y0 = initial_state(self, g.lambda_r0, (c, s));
        let y = propagate(self, y0, g.t_f, grid, None);
        let f = [y[0] - self.r_f, y[1], y[2] - self.v_t_f];
        usable_end(&f, None, y[3]).then_some(f)
    }
}

#[cfg(test)]
mod tests {
    use crate::guidance::phase_a::optimal::OptimalGuess;
    use crate::guidance::phase_a::optimal::fixtures::nominal;

    #[test]
    fn jacobian_matches_central_differences() {
        let p = nominal();
        let g = OptimalGuess { angle: 1.5, lambda_r0: 0.0021, t_f: 358.0 };
        let (_, j) = p.residuals_and_jacobian(&g, 32).unwrap();
        let hs = [1e-6, 1e-8, 1e-4];
        for k in 0..3 {
            let mut gp = g;
            let mut gm = g;
            match k {
                0 => {
                    gp.angle += hs[0];
                    gm.angle -= hs[0];
                }
                1 => {
                    gp.lambda_r0 += hs[1];
                    gm.lambda_r0 -= hs[1];
                }
                _ => {
                    gp.t_f += hs[2];
                    gm.t_f -= hs[2];
                }
            }
            let fp = p.residuals_and_jacobian(&gp, 32).unwrap().0;
            let fm = p.residuals_and_jacobian(&gm, 32).unwrap().0;
            for i in 0..3 {
                let fd = (fp[i] - fm[i]) / (2.0 * hs[k]);
                assert!(
                    (fd - j[i][k]).abs() <= 1e-5 * j[i][k].abs().max(1.0),
                    "{i} {k}: {fd} vs {}",
                    j[i][k]
                );
            }
        }
    }
}
