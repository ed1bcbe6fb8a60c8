//! A converged extremal of the optimal law (model §12) and what the flight computer reads from
//! it: the state along it, the thrust direction and the commanded attitude.

use super::dual::{Dual3, Num};
use super::problem::{OptimalGuess, OptimalProblem};
use super::shooting::{derivative_xi, rk4};
use super::tilt::smooth_min_derivatives;
use crate::numerics::math::AttitudeCommand;

/// State and costates along an extremal, `t` after its start (model §12; costates with
/// |lambda_v(0)| = 1).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalState {
    /// r, m.
    pub r: f64,
    /// xi - xi(0), rad.
    pub dxi: f64,
    /// v_r, m/s.
    pub v_r: f64,
    /// v_t, m/s.
    pub v_t: f64,
    /// m, kg.
    pub m: f64,
    /// lambda_r.
    pub lambda_r: f64,
    /// lambda_vr.
    pub lambda_vr: f64,
    /// lambda_vt.
    pub lambda_vt: f64,
}

impl OptimalState {
    /// The state of the shooting's vector y = (r, v_r, v_t, m, lambda_r, lambda_vr, lambda_vt,
    /// xi - xi(0)).
    fn of(y: &[f64; 8]) -> Self {
        OptimalState {
            r: y[0],
            dxi: y[7],
            v_r: y[1],
            v_t: y[2],
            m: y[3],
            lambda_r: y[4],
            lambda_vr: y[5],
            lambda_vt: y[6],
        }
    }
}

/// A converged extremal: the problem it solves and its unknowns.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalSolution {
    /// The problem solved (its initial state is the start of the extremal).
    pub problem: OptimalProblem,
    /// Direction angle of lambda_v(0), rad.
    pub angle: f64,
    /// lambda_r(0).
    pub lambda_r0: f64,
    /// Minimum time to the hover target, s.
    pub t_f: f64,
    /// The site's constant costate lambda_xi (model §13; 0 for the free-range problem, where
    /// the final downrange is free).
    pub lambda_xi: f64,
    /// RK4 steps of the shooting over [0, t_f].
    pub steps: u32,
    /// Of those, the steps over the tilt limit's window ([`OptimalProblem::grid`]; 0: one
    /// uniform grid).
    pub window_steps: u32,
    /// Newton/LM steps taken, failed starts included.
    pub iterations: u32,
    /// Shootings spent (at most [`super::OptimalSettings::max_evaluations`]).
    pub evaluations: u32,
    /// Final max-abs residual (m and m/s).
    pub residual: f64,
}

impl OptimalSolution {
    /// The unknowns of this solution as a guess for the same problem.
    pub fn guess(&self) -> OptimalGuess {
        OptimalGuess { angle: self.angle, lambda_r0: self.lambda_r0, t_f: self.t_f }
    }

    /// State and costates `t` seconds after the start, by RK4 in steps of at most the
    /// shooting's step t_f / steps (at t = t_f: the shooting's own end point).
    ///
    /// Worst case: ceil(t steps / t_f) RK4 steps (`t` is clamped to [0, t_f]).
    pub fn state(&self, t: f64) -> OptimalState {
        let p = &self.problem;
        let mut y = self.initial_state();
        let t = self.clamp_time(t);
        let (n1, n2, t_w) = self.grid();
        let lxi = self.lxi();
        // The shooting's grid ([`OptimalProblem::grid`]): the free arc, then the window.
        let d1 = self.t_f - t_w;
        let mut propagate = |t0: f64, span: f64, length: f64, steps: u32| {
            let h_max = length / f64::from(steps.max(1));
            let n = libm::ceil(span / h_max - 1e-9).max(0.0).min(f64::from(steps.max(1)));
            if n >= 1.0 {
                let h = span / n;
                for i in 0..(n as u32) {
                    y = rk4(p, &y, 1.0, h, self.t_f - t0 - f64::from(i) * h, lxi);
                }
            }
        };
        propagate(0.0, t.min(d1), d1, n1);
        if n2 > 0 && t > d1 {
            propagate(d1, t - d1, t_w, n2);
        }
        OptimalState::of(&y)
    }

    /// The shooting's vector at the start: the problem's state, lambda_r(0) and lambda_v(0) =
    /// (cos angle, sin angle), xi - xi(0) = 0.
    fn initial_state(&self) -> [f64; 8] {
        let p = &self.problem;
        let (s, c) = libm::sincos(self.angle);
        [p.r0, p.v_r0, p.v_t0, p.m0, self.lambda_r0, c, s, 0.0]
    }

    /// The lowest radius along the extremal and when: `(r_min, t)`, over the shooting's grid
    /// nodes (the hover point at t_f included), by one propagation.
    ///
    /// Worst case: `steps` RK4 steps.
    pub fn lowest_radius(&self) -> (f64, f64) {
        self.lowest_radius_and_end().0
    }

    /// [`OptimalSolution::lowest_radius`] and the state at t_f from the same propagation over the
    /// shooting's grid (without a terminal tilt window, [`OptimalSolution::state`] at t_f to the
    /// bit).
    ///
    /// Worst case: `steps` RK4 steps.
    pub fn lowest_radius_and_end(&self) -> ((f64, f64), OptimalState) {
        let p = &self.problem;
        let mut y = self.initial_state();
        let (n1, n2, t_w) = self.grid();
        let lxi = self.lxi();
        let mut best = (p.r0, 0.0);
        let d1 = self.t_f - t_w;
        for (span, steps, t0) in [(d1, n1, 0.0), (t_w, n2, d1)] {
            if steps == 0 {
                continue;
            }
            let h = span / f64::from(steps);
            for i in 0..steps {
                y = rk4(p, &y, 1.0, h, self.t_f - t0 - f64::from(i) * h, lxi);
                if y[0] < best.0 {
                    best = (y[0], t0 + f64::from(i + 1) * h);
                }
            }
        }
        (best, OptimalState::of(&y))
    }

    /// Whether the terminal tilt limit binds `t` seconds after the start (the thrust on the edge
    /// of the cone there). False without a limit, and without propagating where theta_max(t_go)
    /// >= pi.
    ///
    /// Worst case: one [`OptimalSolution::state`].
    pub fn tilt_limit_binds(&self, t: f64) -> bool {
        let tl = &self.problem.tilt_limit;
        let t_go = self.t_f - self.clamp_time(t);
        if !tl.is_active() || tl.bound(t_go).0 >= core::f64::consts::PI {
            return false;
        }
        let s = self.state(t);
        let n = libm::hypot(s.lambda_vr, s.lambda_vt);
        tl.edge(s.lambda_vr, s.lambda_vt, n, t_go).is_some()
    }

    /// The shooting's grid (n1, n2, t_w) of this solution ([`OptimalProblem::grid`]).
    pub fn grid(&self) -> (u32, u32, f64) {
        let steps = self.steps.max(1);
        let t_w = self.problem.tilt_limit.window();
        let longer = self.t_f > t_w;
        if self.window_steps == 0 || self.window_steps >= steps || !longer {
            (steps, 0, 0.0)
        } else {
            (steps - self.window_steps, self.window_steps, t_w)
        }
    }

    /// lambda_xi for the costate equations: `None` for the free-range problem (lambda_xi = 0).
    fn lxi(&self) -> Option<f64> {
        (self.lambda_xi != 0.0).then_some(self.lambda_xi)
    }

    /// `t` clamped to [0, t_f] (NaN: 0).
    fn clamp_time(&self, t: f64) -> f64 {
        if t.is_nan() { 0.0 } else { t.max(0.0).min(self.t_f) }
    }

    /// Thrust direction (u_r, u_t) `t` seconds after the start: u = -lambda_v / |lambda_v|, or
    /// the edge of the terminal tilt cone where that is outside it ([`super::TiltLimit`]).
    pub fn thrust_direction(&self, t: f64) -> (f64, f64) {
        let s = self.state(t);
        let n = libm::hypot(s.lambda_vr, s.lambda_vt);
        let t_go = self.t_f - self.clamp_time(t);
        self.problem
            .tilt_limit
            .edge(s.lambda_vr, s.lambda_vt, n, t_go)
            .unwrap_or((-s.lambda_vr / n, -s.lambda_vt / n))
    }

    /// The flat thrust angle theta of model §3.1 (thrust = sin theta r_hat + cos theta t_hat)
    /// `t` seconds after the start, in the local frame at that time, rad.
    pub fn theta(&self, t: f64) -> f64 {
        let (ur, ut) = self.thrust_direction(t);
        libm::atan2(ur, ut).rem_euclid_tau()
    }

    /// The warm start of a sample `elapsed` seconds later (principle of optimality): the
    /// extremal propagated to `elapsed`, costates rescaled to |lambda_v| = 1, t_f - elapsed.
    pub fn shifted(&self, elapsed: f64) -> OptimalGuess {
        let s = self.state(elapsed);
        let n = libm::hypot(s.lambda_vr, s.lambda_vt);
        OptimalGuess {
            angle: libm::atan2(s.lambda_vt, s.lambda_vr),
            lambda_r0: s.lambda_r / n,
            t_f: self.t_f - elapsed,
        }
    }

    /// Commanded attitude and its derivatives `tau` after the start, for a start at right
    /// ascension `xi_k`: the body axis along u, psi_c = xi(tau) + atan2(u_t, u_r) (model §2,
    /// psi = xi + pi/2 - theta), with psi_c' and psi_c'' from the state and costate equations
    /// (model §12) and their derivative along the extremal. On the edge of the terminal tilt
    /// cone the thrust is theta_max(t_go) from the vertical, and its derivatives are those of
    /// theta_max ([`super::TiltLimit::bound`]).
    pub fn attitude_command(&self, xi_k: f64, tau: f64) -> AttitudeCommand {
        let s = self.state(tau);
        let t_go = self.t_f - self.clamp_time(tau);
        let y = [s.r, s.v_r, s.v_t, s.m, s.lambda_r, s.lambda_vr, s.lambda_vt, s.dxi];
        let d1 = derivative_xi(&self.problem, &y, t_go, self.lxi());
        // y'' = (df/dy) y' + (df/dt_go) t_go': the derivative of f along the extremal.
        let yd: [Dual3; 8] = core::array::from_fn(|i| Dual3 { v: y[i], d: [d1[i], 0.0, 0.0] });
        let d2 = derivative_xi(
            &self.problem,
            &yd,
            Dual3 { v: t_go, d: [-1.0, 0.0, 0.0] },
            self.lxi().map(Dual3::cst),
        );
        let (a, b) = (s.lambda_vr, s.lambda_vt);
        let n = libm::hypot(a, b);
        let (a1, b1) = (d1[5], d1[6]);
        let (a2, b2) = (d2[5].d[0], d2[6].d[0]);
        let n2 = a * a + b * b;
        let w = a * b1 - b * a1;
        let w1 = a * b2 - b * a2;
        let n21 = 2.0 * (a * a1 + b * b1);
        // The free direction's angle from the vertical and its derivatives.
        let free = (libm::atan2(-b, -a), w / n2, w1 / n2 - w * n21 / (n2 * n2));
        let tl = &self.problem.tilt_limit;
        let (phi, phi1, phi2) = match tl.edge(a, b, n, t_go) {
            None => free,
            Some(_) => {
                // psi - xi = side tilt with tilt = smooth_min(tilt*, theta_max(t_go)), t_go' = -1,
                // tilt* = side phi_free.
                let side = if b > 0.0 { -1.0 } else { 1.0 };
                let (th, th1, th2) = tl.bound(t_go);
                let t =
                    smooth_min_derivatives((side * free.0, side * free.1, side * free.2), (th, -th1, th2));
                (side * t.0, side * t.1, side * t.2)
            }
        };
        let xi1 = s.v_t / s.r;
        let xi2 = d1[2] / s.r - s.v_t * s.v_r / (s.r * s.r);
        AttitudeCommand { psi: xi_k + s.dxi + phi, psi_dot: xi1 + phi1, psi_ddot: xi2 + phi2 }
    }
}

/// Angle into [0, 2 pi).
trait RemTau {
    fn rem_euclid_tau(self) -> f64;
}

impl RemTau for f64 {
    fn rem_euclid_tau(self) -> f64 {
        let t = core::f64::consts::TAU;
        let r = libm::fmod(self, t);
        if r < 0.0 { r + t } else { r }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guidance::phase_a::optimal::OptimalGuidance;
    use crate::guidance::phase_a::optimal::fixtures::{limited, nominal};

    #[test]
    fn attitude_derivatives_match_finite_differences() {
        let sol = OptimalGuidance::default().solve(&nominal(), None).unwrap();
        for tau in [0.0, 1.3, 4.9, 100.0] {
            let h = 1e-3;
            let c = sol.attitude_command(0.0, tau + h);
            let m = sol.attitude_command(0.0, (tau - h).max(0.0));
            let span = tau + h - (tau - h).max(0.0);
            let c0 = sol.attitude_command(0.0, tau);
            assert!(((c.psi - m.psi) / span - c0.psi_dot).abs() < 1e-7, "{tau}");
            assert!(((c.psi_dot - m.psi_dot) / span - c0.psi_ddot).abs() < 1e-8, "{tau}");
        }
    }

    /// With the terminal tilt limit the thrust stays inside the closing cone all along the
    /// extremal, rides its edge into the hover point (the tilt there is the limit's final
    /// value), and the minimum time grows by a little (the unconstrained extremal ends 63 deg
    /// from vertical).
    #[test]
    fn tilt_limit_holds_along_the_extremal_and_ends_at_its_final_tilt() {
        let gd = OptimalGuidance::default();
        let free = gd.solve(&nominal(), None).unwrap();
        let sol = gd.solve(&limited(), None).unwrap();
        assert!(sol.residual <= 1e-6);
        let tl = sol.problem.tilt_limit;
        assert!(tl.is_active());
        let n = 2000;
        for i in 0..=n {
            let t = sol.t_f * f64::from(i) / f64::from(n);
            let (ur, ut) = sol.thrust_direction(t);
            assert!((ur * ur + ut * ut - 1.0).abs() < 1e-12, "{t}");
            let tilt = libm::atan2(ut.abs(), ur);
            assert!(tilt <= tl.bound(sol.t_f - t).0 + 1e-9, "t {t}: tilt {} deg", tilt.to_degrees());
        }
        let (ur, ut) = sol.thrust_direction(sol.t_f);
        assert!((libm::atan2(ut.abs(), ur) - tl.final_tilt).abs() < 1e-9);
        assert!(sol.tilt_limit_binds(sol.t_f) && sol.tilt_limit_binds(sol.t_f - 1.0));
        assert!(!sol.tilt_limit_binds(0.0) && !free.tilt_limit_binds(free.t_f));
        let (ur, ut) = free.thrust_direction(free.t_f);
        assert!(libm::atan2(ut.abs(), ur).to_degrees() > 60.0, "the free extremal ends tilted");
        let extra = sol.t_f - free.t_f;
        assert!(extra > 0.0 && extra < 0.01 * free.t_f, "{} vs {}", sol.t_f, free.t_f);
    }

    /// The commanded attitude `tau` after the start less its part from xi (the local vertical's
    /// angle and its derivatives): the thrust's tilt and its first two derivatives.
    fn tilt_part(sol: &OptimalSolution, tau: f64) -> (f64, f64, f64) {
        let s = sol.state(tau);
        let c = sol.attitude_command(0.0, tau);
        let y = [s.r, s.v_r, s.v_t, s.m, s.lambda_r, s.lambda_vr, s.lambda_vt, s.dxi];
        let d = super::super::shooting::derivative(&sol.problem, &y, sol.t_f - tau);
        let xi2 = d[2] / s.r - s.v_t * s.v_r / (s.r * s.r);
        (c.psi - s.dxi, c.psi_dot - s.v_t / s.r, c.psi_ddot - xi2)
    }

    /// On the cone's edge the commanded attitude is theta_max(t_go) from the local vertical,
    /// leaning back, and its derivatives are those of the bound (t_go' = -1) on top of xi's:
    /// the tilt part agrees with finite differences of the command.
    #[test]
    fn attitude_command_on_the_cone_edge_follows_the_bound() {
        let sol = OptimalGuidance::default().solve(&limited(), None).unwrap();
        let tl = sol.problem.tilt_limit;
        // Both pieces of the bound (parabolic up to rate / accel, then linear), away from the
        // switch where theta_max'' jumps.
        let tb = tl.rate / tl.accel;
        for t_go in [0.2 * tb, 0.7 * tb, 1.4 * tb] {
            let tau = sol.t_f - t_go;
            assert!(sol.tilt_limit_binds(tau), "{t_go}");
            let tilt = |tau: f64| tilt_part(&sol, tau);
            let (th, th1, th2) = tl.bound(t_go);
            let (p0, p1, p2) = tilt(tau);
            assert!((p0 + th).abs() < 1e-12, "{t_go}: {p0} vs {th}");
            assert!((p1 - th1).abs() < 1e-12 && (p2 + th2).abs() < 1e-12, "{t_go}: {p1} {p2}");
            let h = 1e-4;
            let (pp, pp1, _) = tilt(tau + h);
            let (pm, pm1, _) = tilt(tau - h);
            assert!(((pp - pm) / (2.0 * h) - p1).abs() < 1e-9, "{t_go}");
            assert!(((pp1 - pm1) / (2.0 * h) - p2).abs() < 1e-9, "{t_go}");
        }
    }

    /// Through the band where the tilt passes from the free direction to the cone's edge
    /// (`smooth_min` of the tilt limit), the command's rate and acceleration agree with finite differences of
    /// the command, and the tilt never exceeds the bound.
    #[test]
    fn attitude_command_through_the_band_matches_finite_differences() {
        let sol = OptimalGuidance::default().solve(&limited(), None).unwrap();
        let tl = sol.problem.tilt_limit;
        let tilt = |tau: f64| tilt_part(&sol, tau);
        let mut in_band = 0;
        for i in 0..=40 {
            // Off the bound's own switch at rate / accel = 2 s.
            let t_go = 2.05 + 0.1 * f64::from(i);
            let tau = sol.t_f - t_go;
            let (p0, p1, p2) = tilt(tau);
            let th = tl.bound(t_go).0;
            assert!(p0.abs() <= th + 1e-12, "{t_go}");
            if sol.tilt_limit_binds(tau) && (p0.abs() - th).abs() > 1e-9 {
                in_band += 1;
            }
            let h = 1e-5;
            let (pp, pp1, _) = tilt(tau + h);
            let (pm, pm1, _) = tilt(tau - h);
            assert!(((pp - pm) / (2.0 * h) - p1).abs() < 1e-8, "{t_go}: {} vs {p1}", (pp - pm) / (2.0 * h));
            assert!(
                ((pp1 - pm1) / (2.0 * h) - p2).abs() < 1e-6,
                "{t_go}: {} vs {p2}",
                (pp1 - pm1) / (2.0 * h)
            );
        }
        assert!(in_band >= 2, "{in_band} samples in the band");
    }
}
