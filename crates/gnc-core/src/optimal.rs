//! The true minimum-time phase (a) (model §12): a point mass in polar coordinates with the
//! J2 radial term, constant thrust T along u = -lambda_v / |lambda_v| and mass depletion, from
//! the measured state to the hover target r = R_M + H_int, v_r = 0, v_t = omega_M R_M.
//!
//! Indirect shooting: the unknowns are the direction angle of lambda_v(0) (|lambda_v(0)| = 1),
//! lambda_r(0) and t_f; the state and costate equations of model §12 are integrated with
//! fixed-step RK4 over the scaled time tau = t / t_f in [0, 1] (`steps` equal steps), and the
//! three target residuals are driven to zero by a globalised Newton method (backtracking line
//! search, Levenberg-Marquardt fallback, restarts), as the flat solver does (model §10).
//!
//! - Jacobian: the integration runs in forward-mode dual arithmetic with three tangents (the
//!   variational equations of the scaled system, t_f a parameter of it), so the Jacobian is the
//!   exact derivative of the discrete RK4 map. Trial points of the line search are shot in plain
//!   arithmetic ([`OptimalProblem::residuals`], about a third of the work), and an accepted step
//!   updates the Jacobian by Broyden's rank-one formula while it converges fast (the merit down
//!   by 100 or more per step); otherwise, and wherever a step on the updated Jacobian fails, the
//!   exact Jacobian is shot again. The converged point is never shot for its Jacobian. A warm
//!   solve is thus one exact shooting and two plain ones.
//! - Step count: 32 steps by default (h = t_f / 32, 11.3 s at periselenium). RK4's global error
//!   goes as h^4 (each halving divides the change of t_f by 16, tested): the minimum time of
//!   the nominal start moves by 4.6e-7 s from 32 to 64 steps and by 2.8e-8 s from 64 to 128,
//!   so 32 steps are within 1e-6 s of the converged value, three orders inside the 1 ms the
//!   optimality gap needs. The flight computer's warm solves use `warm_steps` (16: t_f within
//!   1e-5 s of 64 steps, the attitude command over the next sample within 1e-5 rad on the
//!   minimum-time problem and 1e-3 rad with the terminal tilt limit, tested). At later samples
//!   t_f shrinks and h with it.
//! - First guess: the flat solution (model §3.1) of the same state, lambda_v(0) along (L3, 1),
//!   lambda_r(0) = L1 / |(L3, 1)|, t_f = t_go ([`OptimalGuess::from_flat`]).
//! - Terminal tilt ([`TiltLimit`], the flight law's problem only): the thrust within a cone about
//!   the local vertical that closes towards the hover point, so that phase (b) starts near upright
//!   (the unconstrained extremal arrives 63 deg from vertical). [`TiltLimit::NONE`] is the
//!   minimum-time problem itself, the reference of the optimality gap. With a limit the grid
//!   gives the cone's window (the last seconds, where the thrust turns from the free direction
//!   onto the cone's edge) its own steps ([`OptimalProblem::grid`]), chosen once per start.
//!
//! No allocation, no recursion; every loop has a constant bound.

mod dual;

use crate::error::{GncError, GuidanceError};
use crate::flat::{FlatGuess, FlatGuidance, FlatProblem, mean_thrust_acceleration};
use crate::math::AttitudeCommand;

use dual::{Dual3, Num};

/// Solver settings of the optimal law: the `[phase_a.optimal]` section of a configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct OptimalSettings {
    /// RK4 steps over [0, t_f] of a solve without a warm start (32).
    pub steps: u32,
    /// RK4 steps over [0, t_f] of a solve from a warm start (16): the flight computer's
    /// re-solve at every sample after the first (model §12: against 64 steps, t_f within 1e-5 s
    /// and the attitude command over the next sample within 1e-5 rad; with the terminal tilt
    /// limit within 1e-4 s and 1e-3 rad).
    pub warm_steps: u32,
    /// Convergence tolerance on the max-abs residual (m and m/s) (1e-6).
    pub tolerance: f64,
    /// Maximum Newton iterations per start (30).
    pub max_iterations: u32,
    /// The flight problem's terminal tilt limit (model §12, "Terminal tilt"): the thrust within
    /// this angle of the local vertical at the hover point, deg (35; 180 or more: no limit).
    pub terminal_tilt_deg: f64,
    /// Rate at which the tilt limit closes towards `terminal_tilt_deg`, deg/s (10).
    pub terminal_tilt_rate_deg_s: f64,
    /// Angular deceleration with which the limit comes to rest at the hover point, deg/s^2 (5).
    pub terminal_tilt_accel_deg_s2: f64,
}

impl Default for OptimalSettings {
    /// 32 RK4 steps, residuals within 1e-6 m and m/s (t_f then within ~1e-7 s), at most 30
    /// Newton iterations per start; the terminal tilt limit 35 deg, closing at 10 deg/s and
    /// coming to rest at 5 deg/s^2 (model §12, "Terminal tilt", gives the reasons).
    fn default() -> Self {
        OptimalSettings {
            steps: 32,
            warm_steps: 16,
            tolerance: 1e-6,
            max_iterations: 30,
            terminal_tilt_deg: 35.0,
            terminal_tilt_rate_deg_s: 10.0,
            terminal_tilt_accel_deg_s2: 5.0,
        }
    }
}

impl OptimalSettings {
    /// Reports every setting out of its bound, naming the field: `steps` in [4, 4096],
    /// `tolerance > 0`, `max_iterations >= 1`.
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_that(
            report,
            (4..=4096).contains(&self.steps),
            "steps",
            f64::from(self.steps),
            "in [4, 4096]",
        );
        GncError::check_that(
            report,
            (4..=4096).contains(&self.warm_steps),
            "warm_steps",
            f64::from(self.warm_steps),
            "in [4, 4096]",
        );
        GncError::check_positive(report, "tolerance", self.tolerance);
        GncError::check_that(
            report,
            self.max_iterations >= 1,
            "max_iterations",
            f64::from(self.max_iterations),
            ">= 1",
        );
        GncError::check_that(
            report,
            self.terminal_tilt_deg > 0.0,
            "terminal_tilt_deg",
            self.terminal_tilt_deg,
            "> 0",
        );
        GncError::check_positive(report, "terminal_tilt_rate_deg_s", self.terminal_tilt_rate_deg_s);
        GncError::check_positive(report, "terminal_tilt_accel_deg_s2", self.terminal_tilt_accel_deg_s2);
    }

    /// The terminal tilt limit of these settings ([`TiltLimit::NONE`] for
    /// `terminal_tilt_deg >= 180`).
    pub fn tilt_limit(&self) -> TiltLimit {
        if self.terminal_tilt_deg >= 180.0 {
            return TiltLimit::NONE;
        }
        TiltLimit {
            final_tilt: self.terminal_tilt_deg.to_radians(),
            rate: self.terminal_tilt_rate_deg_s.to_radians(),
            accel: self.terminal_tilt_accel_deg_s2.to_radians(),
        }
    }

    /// The first violation [`OptimalSettings::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }

    /// The most shootings (integrations of the state, costate and variational equations over
    /// `steps` RK4 steps) one [`OptimalGuidance::solve`] can spend:
    /// `MAX_STARTS * (1 + max_iterations * (MAX_BACKTRACKS + 1 + LM_MAX_TRIES))`.
    pub const fn max_evaluations(&self) -> u64 {
        MAX_STARTS as u64 * (1 + self.max_iterations as u64 * EVALUATIONS_PER_ITERATION as u64)
    }
}

/// One minimum-time problem (model §12): the initial state, the vehicle and the Moon as the
/// solver models them, and the hover target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalProblem {
    /// r(0), m.
    pub r0: f64,
    /// v_r(0), m/s.
    pub v_r0: f64,
    /// v_t(0) (inertial), m/s.
    pub v_t0: f64,
    /// m(0), kg.
    pub m0: f64,
    /// mu, m^3/s^2.
    pub mu: f64,
    /// R_M, m (the J2 term).
    pub radius: f64,
    /// J2.
    pub j2: f64,
    /// Thrust T, N.
    pub thrust: f64,
    /// Exhaust velocity c_M, m/s (m' = -T / c_M).
    pub exhaust_velocity: f64,
    /// Target radius R_M + H_int, m.
    pub r_f: f64,
    /// Target transverse velocity omega_M R_M, m/s (v_r,f = 0).
    pub v_t_f: f64,
    /// The terminal tilt limit ([`TiltLimit::NONE`]: the minimum-time problem of model §12).
    pub tilt_limit: TiltLimit,
}

/// A limit on the thrust's angle from the local vertical that closes towards the hover point
/// (model §12, "Terminal tilt"): |tilt| <= theta_max(t_go) with t_go = t_f - t the time to go and
///
/// ```text
/// theta_max = theta_f + accel t_go^2 / 2                 (t_go <= rate / accel)
/// theta_max = theta_f + rate t_go - rate^2 / (2 accel)   (beyond)
/// ```
///
/// so the limit closes at `rate` and comes to rest at `theta_f` at the hover point (no limit
/// where theta_max >= pi). Where the unconstrained direction -lambda_v / |lambda_v| is outside
/// the cone, the thrust is on its edge on the same side (the Hamiltonian's minimum over the
/// cone), reached through a C1 transition [`TILT_BAND`] wide; the costate equations do not
/// change (the thrust term does not depend on r or v).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TiltLimit {
    /// theta_f, the limit at the hover point, rad (pi or more: no limit).
    pub final_tilt: f64,
    /// Closing rate, rad/s (> 0).
    pub rate: f64,
    /// Angular deceleration at the end, rad/s^2 (> 0).
    pub accel: f64,
}

impl TiltLimit {
    /// No limit: the minimum-time problem of model §12.
    pub const NONE: TiltLimit = TiltLimit { final_tilt: core::f64::consts::PI, rate: 1.0, accel: 1.0 };

    /// Whether the limit can bind anywhere.
    #[inline]
    pub fn is_active(&self) -> bool {
        self.final_tilt < core::f64::consts::PI && self.rate > 0.0 && self.accel > 0.0
    }

    /// Checks the fields, naming the first bad one: `tilt_limit.final_tilt` > 0 (not NaN),
    /// `tilt_limit.rate`, `tilt_limit.accel` finite and > 0.
    pub fn validate(&self) -> Result<(), GncError> {
        if self.final_tilt.is_nan() || self.final_tilt <= 0.0 {
            return Err(GncError { name: "tilt_limit.final_tilt", value: self.final_tilt, bound: "> 0" });
        }
        GncError::positive("tilt_limit.rate", self.rate)?;
        GncError::positive("tilt_limit.accel", self.accel)?;
        Ok(())
    }

    /// theta_max(t_go) (t_go clamped to >= 0) and its first and second derivatives with respect
    /// to t_go.
    pub fn bound(&self, t_go: f64) -> (f64, f64, f64) {
        let tg = t_go.max(0.0);
        let tb = self.rate / self.accel;
        if tg <= tb {
            (self.final_tilt + 0.5 * self.accel * tg * tg, self.accel * tg, self.accel)
        } else {
            (self.final_tilt + self.rate * tg - 0.5 * self.rate * tb, self.rate, 0.0)
        }
    }

    /// The time to go at which theta_max reaches 90 deg, s (0 without a limit or for
    /// theta_f >= 90 deg): the shooting's grid gives this window its own RK4 steps
    /// ([`OptimalProblem::grid`]), so the turn onto the edge is resolved however long the
    /// horizon.
    pub fn window(&self) -> f64 {
        let half = core::f64::consts::FRAC_PI_2;
        if !self.is_active() || self.final_tilt >= half {
            return 0.0;
        }
        let d = half - self.final_tilt;
        let tb = self.rate / self.accel;
        if d <= 0.5 * self.rate * tb {
            libm::sqrt(2.0 * d / self.accel)
        } else {
            (d + 0.5 * self.rate * tb) / self.rate
        }
    }

    /// theta_max at `t_go` in the arithmetic of the integration (the branch on its value).
    #[inline]
    fn bound_num<T: Num>(&self, t_go: T) -> T {
        let tg = t_go.value();
        let tb = self.rate / self.accel;
        if tg <= 0.0 {
            T::cst(self.final_tilt)
        } else if tg <= tb {
            T::cst(self.final_tilt) + (t_go * t_go).scale(0.5 * self.accel)
        } else {
            T::cst(self.final_tilt - 0.5 * self.rate * tb) + t_go.scale(self.rate)
        }
    }

    /// The thrust direction where the cone binds: `None` where the unconstrained direction
    /// -lambda_v / |lambda_v| (|lambda_v| = `n`) is inside the cone by more than [`TILT_BAND`]
    /// (or there is no limit), else the thrust at the tilt `smooth_min(tilt*, theta_max)` on
    /// the side of u_t = -lambda_vt / n ([`smooth_min`]: the edge itself once the unconstrained
    /// tilt tilt* is outside the cone by more than the band).
    #[inline]
    fn edge<T: Num>(&self, lvr: T, lvt: T, n: T, t_go: T) -> Option<(T, T)> {
        if !self.is_active() {
            return None;
        }
        // Far from the end theta_max >= pi: on the linear piece (t_go accel > rate) that is
        // (theta_f + rate t_go - pi) accel >= rate^2 / 2, tested without a division (this runs
        // at every right-hand side of the shooting).
        let tg = t_go.value();
        if tg * self.accel > self.rate
            && (self.final_tilt + self.rate * tg - core::f64::consts::PI) * self.accel
                >= 0.5 * self.rate * self.rate
        {
            return None;
        }
        let (th, _, _) = self.bound(tg);
        if th >= core::f64::consts::PI {
            return None;
        }
        // Inside by more than the band when u_r = -lambda_vr / n >= cos(theta_max - band).
        let inner = th - TILT_BAND;
        if inner > 0.0 && -lvr.value() >= libm::cos(inner) * n.value() {
            return None;
        }
        let side_negative = lvt.value() > 0.0;
        let ut_abs = if side_negative { lvt } else { -lvt };
        let tilt = smooth_min(ut_abs.atan2(-lvr), self.bound_num(t_go));
        let (sn, cs) = tilt.sin_cos();
        Some((cs, if side_negative { -sn } else { sn }))
    }
}

/// Width of the transition between the free and the limited thrust tilt, rad (2 deg): the
/// tilt is `smooth_min(tilt*, theta_max)`, continuously differentiable, so the shooting map is
/// too (the hard minimum puts a kink in the discrete RK4 map wherever the junction crosses a
/// stage). It departs from the hard minimum by at most a quarter of the band (0.5 deg, where
/// tilt* = theta_max) and never leaves the cone.
pub const TILT_BAND: f64 = 2.0 * core::f64::consts::PI / 180.0;

/// min(a, b) with a C1 transition of width [`TILT_BAND`] = w in d = b - a: a for d >= w, b for
/// d <= -w, a - (w - d)^2 / (4 w) between (<= min(a, b), equal to it and tangent to it at
/// both ends of the band).
#[inline]
fn smooth_min<T: Num>(a: T, b: T) -> T {
    let w = TILT_BAND;
    let d = b - a;
    let dv = d.value();
    if dv >= w {
        a
    } else if dv <= -w {
        b
    } else {
        let e = T::cst(w) - d;
        a - (e * e).scale(0.25 / w)
    }
}

/// smooth_min(a, b) with its first and second time derivatives, from those of a and b.
fn smooth_min_derivatives(a: (f64, f64, f64), b: (f64, f64, f64)) -> (f64, f64, f64) {
    let w = TILT_BAND;
    let d = b.0 - a.0;
    if d >= w {
        a
    } else if d <= -w {
        b
    } else {
        let (e, e1, e2) = (w - d, a.1 - b.1, a.2 - b.2);
        (a.0 - e * e / (4.0 * w), a.1 - e * e1 / (2.0 * w), a.2 - (e1 * e1 + e * e2) / (2.0 * w))
    }
}

/// The unknowns of the shooting: lambda_v(0) = (cos angle, sin angle) in (r_hat, t_hat),
/// lambda_r(0) (for |lambda_v(0)| = 1), and t_f.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalGuess {
    /// Direction angle of lambda_v(0) from r_hat towards t_hat, rad.
    pub angle: f64,
    /// lambda_r(0), 1/s.
    pub lambda_r0: f64,
    /// Time to go t_f, s.
    pub t_f: f64,
}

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
    /// RK4 steps of the shooting over [0, t_f].
    pub steps: u32,
    /// Of those, the steps over the tilt limit's window ([`OptimalProblem::grid`]; 0: one
    /// uniform grid).
    pub window_steps: u32,
    /// Newton/LM steps taken, failed starts included.
    pub iterations: u32,
    /// Shootings spent (at most [`OptimalSettings::max_evaluations`]).
    pub evaluations: u32,
    /// Final max-abs residual (m and m/s).
    pub residual: f64,
}

/// The optimal law: settings plus `solve`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OptimalGuidance {
    /// Settings.
    pub settings: OptimalSettings,
}

/// Starts a solve may try: the warm start, the flat solution, and the flat solution with t_f
/// 3% shorter and 3% longer.
const MAX_STARTS: u32 = 4;
/// Halvings of the line search before the Levenberg-Marquardt fallback.
const MAX_BACKTRACKS: u32 = 10;
/// Dampings of one Levenberg-Marquardt step (1e-6 ... 1e9 by factors of 10).
const LM_MAX_TRIES: u32 = 16;
/// Most shootings of one iteration: a line search on the updated Jacobian, the exact Jacobian
/// at the same point and a second line search, the Levenberg-Marquardt dampings, and the exact
/// Jacobian at the accepted point.
const EVALUATIONS_PER_ITERATION: u32 = 2 * (MAX_BACKTRACKS + 1) + 1 + LM_MAX_TRIES + 1;
/// An accepted step that leaves more than this fraction of the merit gets the exact Jacobian at
/// its point (Broyden's update is kept only while it converges fast).
const BROYDEN_PROGRESS: f64 = 1e-2;
/// The shooting grid gives at least 1/WINDOW_SHARE of its steps to the tilt limit's window.
const WINDOW_SHARE: u32 = 4;
/// Armijo constant.
const ARMIJO: f64 = 1e-4;
/// Largest change of the angle in one step, rad.
const MAX_ANGLE_STEP: f64 = 0.5;

/// Time derivative of y = (r, v_r, v_t, m, lambda_r, lambda_vr, lambda_vt, xi) (model §12),
/// `t_go` before the hover point (where the terminal tilt limit may bind).
#[inline]
fn derivative<T: Num>(p: &OptimalProblem, y: &[T; 8], t_go: T) -> [T; 8] {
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

/// One RK4 step of length h of y' = k f(y, t_go), the step starting `g0` before the hover point
/// (a stage c h into the step is at t_go = g0 - k c h).
#[inline]
fn rk4<T: Num>(p: &OptimalProblem, y: &[T; 8], k: T, h: f64, g0: T) -> [T; 8] {
    let f = |y: &[T; 8], t_go: T| {
        let d = derivative(p, y, t_go);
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

impl OptimalProblem {
    /// Checks the fields, naming the first bad one: `r0`, `m0`, `mu`, `radius`, `thrust`,
    /// `exhaust_velocity`, `r_f` finite and > 0; `v_r0`, `v_t0`, `j2`, `v_t_f` finite.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::positive("r0", self.r0)?;
        GncError::finite("v_r0", self.v_r0)?;
        GncError::finite("v_t0", self.v_t0)?;
        GncError::positive("m0", self.m0)?;
        GncError::positive("mu", self.mu)?;
        GncError::positive("radius", self.radius)?;
        GncError::finite("j2", self.j2)?;
        GncError::positive("thrust", self.thrust)?;
        GncError::positive("exhaust_velocity", self.exhaust_velocity)?;
        GncError::positive("r_f", self.r_f)?;
        GncError::finite("v_t_f", self.v_t_f)?;
        self.tilt_limit.validate()?;
        Ok(())
    }

    /// The time at which the mass would reach zero, m0 c_M / T, s: no extremal can be longer.
    pub fn burnout_time(&self) -> f64 {
        self.m0 * self.exhaust_velocity / self.thrust
    }

    /// The shooting's RK4 grid for `t_f` and `steps`: `(n1, n2, t_w)`, n1 equal steps over
    /// [0, t_f - t_w] and n2 over the last t_w seconds. Without a tilt limit, or when t_f is
    /// within the limit's window ([`TiltLimit::window`]) or `steps < 8`, one uniform grid:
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

    /// Whether `g` can be shot on `grid` ((n1, n2, t_w) of [`OptimalProblem::grid`]).
    fn shootable(&self, g: &OptimalGuess, grid: (u32, u32, f64)) -> bool {
        g.angle.is_finite()
            && g.lambda_r0.is_finite()
            && g.t_f.is_finite()
            && g.t_f > 0.0
            && g.t_f < self.burnout_time()
            && grid.0 + grid.1 > 0
            && (grid.1 == 0 || g.t_f > grid.2)
    }

    /// [`OptimalProblem::residuals_and_jacobian`] on a given grid (the solver keeps one grid for
    /// all the iterations of a start, so that the map it solves does not change under it).
    fn shoot_dual(&self, g: &OptimalGuess, grid: (u32, u32, f64)) -> Option<([f64; 3], [[f64; 3]; 3])> {
        if !self.shootable(g, grid) {
            return None;
        }
        let steps = grid.0;
        let (s, c) = libm::sincos(g.angle);
        let mut y = [
            Dual3::cst(self.r0),
            Dual3::cst(self.v_r0),
            Dual3::cst(self.v_t0),
            Dual3::cst(self.m0),
            Dual3::var(g.lambda_r0, 1),
            Dual3 { v: c, d: [-s, 0.0, 0.0] },
            Dual3 { v: s, d: [c, 0.0, 0.0] },
            Dual3::cst(0.0),
        ];
        let tf = Dual3::var(g.t_f, 2);
        let (n1, n2, t_w) = grid;
        if n2 == 0 {
            let h = 1.0 / f64::from(steps);
            for i in 0..steps {
                // t_go at the step's start: t_f (1 - tau_i).
                let g0 = tf.scale(1.0 - f64::from(i) * h);
                y = rk4(self, &y, tf, h, g0);
            }
        } else {
            // The free arc, t_f - t_w long (its length carries the t_f tangent), then the window.
            let d1 = tf - Dual3::cst(t_w);
            let h = 1.0 / f64::from(n1);
            for i in 0..n1 {
                y = rk4(self, &y, d1, h, tf - d1.scale(f64::from(i) * h));
            }
            let h = 1.0 / f64::from(n2);
            for i in 0..n2 {
                y = rk4(self, &y, Dual3::cst(t_w), h, Dual3::cst(t_w * (1.0 - f64::from(i) * h)));
            }
        }
        let f = [y[0].v - self.r_f, y[1].v, y[2].v - self.v_t_f];
        let j = [y[0].d, y[1].d, y[2].d];
        let ok = f.iter().all(|v| v.is_finite())
            && j.iter().all(|row| row.iter().all(|v| v.is_finite()))
            && y[3].v > 0.0;
        ok.then_some((f, j))
    }

    /// Residuals of the shooting from `g` as [`OptimalProblem::residuals_and_jacobian`] gives
    /// them, without the Jacobian: the same RK4 map in plain arithmetic (about a quarter of the
    /// work of the dual one), for the line search's trial points. `None` as there.
    pub fn residuals(&self, g: &OptimalGuess, steps: u32) -> Option<[f64; 3]> {
        self.shoot_value(g, self.grid(g.t_f, steps))
    }

    /// [`OptimalProblem::residuals`] on a given grid.
    fn shoot_value(&self, g: &OptimalGuess, grid: (u32, u32, f64)) -> Option<[f64; 3]> {
        if !self.shootable(g, grid) {
            return None;
        }
        let steps = grid.0;
        let (s, c) = libm::sincos(g.angle);
        let mut y = [self.r0, self.v_r0, self.v_t0, self.m0, g.lambda_r0, c, s, 0.0];
        let (n1, n2, t_w) = grid;
        if n2 == 0 {
            let h = 1.0 / f64::from(steps);
            for i in 0..steps {
                y = rk4(self, &y, g.t_f, h, g.t_f * (1.0 - f64::from(i) * h));
            }
        } else {
            let d1 = g.t_f - t_w;
            let h = 1.0 / f64::from(n1);
            for i in 0..n1 {
                y = rk4(self, &y, d1, h, g.t_f - d1 * (f64::from(i) * h));
            }
            let h = 1.0 / f64::from(n2);
            for i in 0..n2 {
                y = rk4(self, &y, t_w, h, t_w * (1.0 - f64::from(i) * h));
            }
        }
        let f = [y[0] - self.r_f, y[1], y[2] - self.v_t_f];
        (f.iter().all(|v| v.is_finite()) && y[3] > 0.0).then_some(f)
    }

    /// The flat problem (model §3.1) of the same start: g = mu / r0^2 and the mean thrust
    /// acceleration (Eq. 20) over a burn of `burn` seconds.
    fn flat_problem(&self, burn: f64) -> Option<FlatProblem> {
        let a = mean_thrust_acceleration(self.thrust, self.m0, self.exhaust_velocity, burn).ok()?;
        FlatProblem::new(
            self.r0,
            self.v_r0,
            self.v_t0,
            self.mu / (self.r0 * self.r0),
            a,
            self.r_f,
            self.v_t_f,
        )
        .ok()
    }

    /// First guess from the flat solution of the same start ([`OptimalGuess::from_flat`]): the
    /// flat law solved twice, with the thrust acceleration of Eq. 20 averaged first over a
    /// 5 s interval, then over that solution's t_go (the mass burnt over the whole transfer).
    pub fn flat_guess(&self) -> Option<OptimalGuess> {
        let flat = FlatGuidance::default();
        let first = flat.solve(&self.flat_problem(5.0)?, None).ok()?;
        // Averaging over the whole t_go overshoots (the flat t_go with the initial acceleration
        // is the longest); 0.7 t_go is near the optimum's t_f for the paper's vehicle.
        let burn = (0.7 * first.t_go).min(0.9 * self.burnout_time());
        let second = self
            .flat_problem(burn)
            .and_then(|p| flat.solve(&p, Some(first.guess())).ok())
            .map(|s| s.guess())
            .unwrap_or(first.guess());
        let g = OptimalGuess::from_flat(&second);
        g.validate().ok().map(|_| g)
    }
}

impl OptimalGuess {
    /// The flat solution as a guess (model §12): lambda_v(0) along (L3, 1), lambda_r(0) =
    /// L1 / |(L3, 1)|, t_f = t_go.
    pub fn from_flat(g: &FlatGuess) -> Self {
        let n = libm::hypot(g.lambda3, 1.0);
        OptimalGuess { angle: libm::atan2(1.0, g.lambda3), lambda_r0: g.lambda1 / n, t_f: g.t_go }
    }

    /// Checks the guess; errors name `guess.angle`, `guess.lambda_r0` (finite) and
    /// `guess.t_f` (finite and > 0).
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::finite("guess.angle", self.angle)?;
        GncError::finite("guess.lambda_r0", self.lambda_r0)?;
        GncError::positive("guess.t_f", self.t_f)?;
        Ok(())
    }
}

type M3 = [[f64; 3]; 3];

/// Solves `a y = b` (3x3) by Gaussian elimination with partial pivoting; `None` when singular.
#[allow(clippy::needless_range_loop)] // the indices are the algorithm's
fn solve3(mut a: M3, mut b: [f64; 3]) -> Option<[f64; 3]> {
    for col in 0..3 {
        let mut piv = col;
        for row in col + 1..3 {
            if a[row][col].abs() > a[piv][col].abs() {
                piv = row;
            }
        }
        a.swap(col, piv);
        b.swap(col, piv);
        let d = a[col][col];
        if d == 0.0 || !d.is_finite() {
            return None;
        }
        for row in col + 1..3 {
            let f = a[row][col] / d;
            for k in col..3 {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut y = [0.0; 3];
    for i in (0..3).rev() {
        let mut s = b[i];
        for k in i + 1..3 {
            s -= a[i][k] * y[k];
        }
        y[i] = s / a[i][i];
    }
    y.iter().all(|v| v.is_finite()).then_some(y)
}

#[derive(Debug, Clone, Copy)]
struct Point {
    u: OptimalGuess,
    f: [f64; 3],
    /// The exact Jacobian at `u`, or its Broyden update from the last exact one.
    j: M3,
    /// Whether `j` is exact.
    exact: bool,
    m: f64,
}

struct Ctx<'a> {
    p: &'a OptimalProblem,
    steps: u32,
    /// The grid of the current start ([`OptimalProblem::grid`] at its t_f), kept through its
    /// iterations.
    grid: (u32, u32, f64),
    dr: [f64; 3],
    tol: f64,
    max_iterations: u32,
    evaluations: u32,
}

impl Ctx<'_> {
    fn merit(&self, f: &[f64; 3]) -> f64 {
        0.5 * (0..3).map(|i| (f[i] * self.dr[i]) * (f[i] * self.dr[i])).sum::<f64>()
    }

    fn usable(u: &OptimalGuess) -> bool {
        u.angle.is_finite() && u.lambda_r0.is_finite() && u.t_f.is_finite() && u.t_f > 0.0
    }

    /// The shooting with its exact Jacobian.
    fn eval(&mut self, u: OptimalGuess) -> Option<Point> {
        if !Self::usable(&u) {
            return None;
        }
        self.evaluations = self.evaluations.saturating_add(1);
        let (f, j) = self.p.shoot_dual(&u, self.grid)?;
        let m = self.merit(&f);
        m.is_finite().then_some(Point { u, f, j, exact: true, m })
    }

    /// The shooting without the Jacobian (a trial point): residuals and merit.
    fn eval_value(&mut self, u: &OptimalGuess) -> Option<([f64; 3], f64)> {
        if !Self::usable(u) {
            return None;
        }
        self.evaluations = self.evaluations.saturating_add(1);
        let f = self.p.shoot_value(u, self.grid)?;
        let m = self.merit(&f);
        m.is_finite().then_some((f, m))
    }

    /// The trial point `u` accepted from `pt`: Broyden's update of `pt`'s Jacobian with the
    /// step and the change of the residuals, measured in the scaled unknowns (`cs`), and the
    /// exact Jacobian instead where the step made too little progress.
    #[allow(clippy::needless_range_loop)]
    fn accept(&mut self, pt: &Point, u: OptimalGuess, f: [f64; 3], m: f64, cs: &[f64; 3]) -> Option<Point> {
        if self.converged(&f) {
            return Some(Point { u, f, j: pt.j, exact: false, m });
        }
        if m > BROYDEN_PROGRESS * pt.m {
            return self.eval(u);
        }
        let du = [u.angle - pt.u.angle, u.lambda_r0 - pt.u.lambda_r0, u.t_f - pt.u.t_f];
        // Scaled step dy = du / cs; J += (df - J du) (du / cs^2)^T / |dy|^2.
        let dy2: f64 = (0..3).map(|k| (du[k] / cs[k]) * (du[k] / cs[k])).sum();
        if !(dy2.is_finite() && dy2 > 0.0) {
            return self.eval(u);
        }
        let mut j = pt.j;
        for i in 0..3 {
            let r = (f[i] - pt.f[i]) - (j[i][0] * du[0] + j[i][1] * du[1] + j[i][2] * du[2]);
            for k in 0..3 {
                j[i][k] += r * du[k] / (cs[k] * cs[k] * dy2);
            }
        }
        if j.iter().all(|row| row.iter().all(|v| v.is_finite())) {
            Some(Point { u, f, j, exact: false, m })
        } else {
            self.eval(u)
        }
    }

    fn converged(&self, f: &[f64; 3]) -> bool {
        max_abs(f) <= self.tol
    }

    /// Row- and column-equilibrated Jacobian and residual.
    #[allow(clippy::needless_range_loop)]
    fn scaled(&self, pt: &Point) -> Option<(M3, [f64; 3], [f64; 3])> {
        let mut a = [[0.0; 3]; 3];
        for i in 0..3 {
            for k in 0..3 {
                a[i][k] = pt.j[i][k] * self.dr[i];
            }
        }
        let mut cs = [0.0; 3];
        for k in 0..3 {
            let mx = a[0][k].abs().max(a[1][k].abs()).max(a[2][k].abs());
            if !(mx.is_finite() && mx > 0.0) {
                return None;
            }
            cs[k] = 1.0 / mx;
            for row in a.iter_mut() {
                row[k] *= cs[k];
            }
        }
        let r = [pt.f[0] * self.dr[0], pt.f[1] * self.dr[1], pt.f[2] * self.dr[2]];
        Some((a, r, cs))
    }

    fn step_to(pt: &Point, y: &[f64; 3], cs: &[f64; 3], alpha: f64) -> OptimalGuess {
        OptimalGuess {
            angle: pt.u.angle + alpha * y[0] * cs[0],
            lambda_r0: pt.u.lambda_r0 + alpha * y[1] * cs[1],
            t_f: pt.u.t_f + alpha * y[2] * cs[2],
        }
    }

    /// A Newton step on `pt`'s Jacobian with a backtracking line search on value-only trial
    /// points.
    fn newton_step(&mut self, pt: &Point) -> Option<Point> {
        let (a, r, cs) = self.scaled(pt)?;
        let y = solve3(a, [-r[0], -r[1], -r[2]])?;
        let mut alpha: f64 = 1.0;
        let dt = y[2] * cs[2];
        if dt < 0.0 && pt.u.t_f + dt < 0.25 * pt.u.t_f {
            alpha = alpha.min(0.75 * pt.u.t_f / -dt);
        }
        let da = (y[0] * cs[0]).abs();
        if da > MAX_ANGLE_STEP {
            alpha = alpha.min(MAX_ANGLE_STEP / da);
        }
        for _ in 0..=MAX_BACKTRACKS {
            let u = Self::step_to(pt, &y, &cs, alpha);
            if let Some((f, m)) = self.eval_value(&u)
                && m <= (1.0 - 2.0 * ARMIJO * alpha) * pt.m
            {
                return self.accept(pt, u, f, m, &cs);
            }
            alpha *= 0.5;
        }
        None
    }

    fn lm_step(&mut self, pt: &Point, lambda: &mut f64) -> Option<Point> {
        let (a, r, cs) = self.scaled(pt)?;
        let mut ata = [[0.0; 3]; 3];
        let mut g = [0.0; 3];
        for i in 0..3 {
            for k in 0..3 {
                ata[i][k] = a[0][i] * a[0][k] + a[1][i] * a[1][k] + a[2][i] * a[2][k];
            }
            g[i] = -(a[0][i] * r[0] + a[1][i] * r[1] + a[2][i] * r[2]);
        }
        for _ in 0..LM_MAX_TRIES {
            let mut m = ata;
            for (i, row) in m.iter_mut().enumerate() {
                row[i] += *lambda;
            }
            if let Some(y) = solve3(m, g) {
                let u = Self::step_to(pt, &y, &cs, 1.0);
                if u.t_f >= 0.25 * pt.u.t_f
                    && let Some((f, m)) = self.eval_value(&u)
                    && m < pt.m * (1.0 - 1e-9)
                {
                    *lambda = (*lambda * 0.1).max(1e-6);
                    return self.accept(pt, u, f, m, &cs);
                }
            }
            *lambda *= 10.0;
        }
        None
    }

    /// Newton's method from `start`: steps on Broyden's update of the last exact Jacobian while
    /// they converge fast; where a step on the updated Jacobian fails, the exact Jacobian at the
    /// same point and a Newton step on it; then Levenberg-Marquardt.
    fn run(&mut self, start: OptimalGuess) -> Result<(Point, u32), (u32, f64)> {
        self.grid = self.p.grid(start.t_f, self.steps);
        let Some(mut pt) = self.eval(start) else {
            return Err((0, f64::INFINITY));
        };
        let mut lambda = 1e-3;
        for it in 0..self.max_iterations {
            if self.converged(&pt.f) {
                return Ok((pt, it));
            }
            let mut next = self.newton_step(&pt);
            if next.is_none() && !pt.exact {
                match self.eval(pt.u) {
                    Some(q) => pt = q,
                    None => return Err((it + 1, max_abs(&pt.f))),
                }
                next = self.newton_step(&pt);
            }
            let next = match next {
                Some(q) => Some(q),
                None => self.lm_step(&pt, &mut lambda),
            };
            match next {
                Some(q) => pt = q,
                None => return Err((it + 1, max_abs(&pt.f))),
            }
        }
        if self.converged(&pt.f) {
            Ok((pt, self.max_iterations))
        } else {
            Err((self.max_iterations, max_abs(&pt.f)))
        }
    }
}

fn max_abs(f: &[f64; 3]) -> f64 {
    f[0].abs().max(f[1].abs()).max(f[2].abs())
}

impl OptimalGuidance {
    /// Guidance with the given settings.
    pub const fn new(settings: OptimalSettings) -> Self {
        OptimalGuidance { settings }
    }

    /// Solves the minimum-time problem of model §12 from `guess` (warm start) or, when `None` or
    /// when it fails, from the flat solution of the same start ([`OptimalProblem::flat_guess`])
    /// and that guess with t_f 3% shorter and 3% longer.
    ///
    /// Converged when every residual is within `tolerance` (m and m/s).
    ///
    /// Worst case: at most [`OptimalSettings::max_evaluations`] shootings of `steps` RK4 steps
    /// (`warm_steps` when a warm start is given, for every start of the solve), plus two flat
    /// solves for the first guess.
    ///
    /// Errors: [`GuidanceError::InvalidInput`] naming the argument (problem fields, settings,
    /// `guess.*`); [`GuidanceError::NoConvergence`] when no start converges;
    /// [`GuidanceError::Diverged`] when there is no usable start. Never panics, never returns a
    /// non-finite solution.
    pub fn solve(
        &self,
        p: &OptimalProblem,
        guess: Option<OptimalGuess>,
    ) -> Result<OptimalSolution, GuidanceError> {
        p.validate()?;
        self.settings.validate()?;
        if let Some(g) = &guess {
            g.validate()?;
        }
        let sv = (p.v_r0.abs() + (p.v_t0 - p.v_t_f).abs()).max(1.0);
        let sx = (p.r0 - p.r_f).abs() + 100.0;
        let steps = if guess.is_some() { self.settings.warm_steps } else { self.settings.steps };
        let mut ctx = Ctx {
            p,
            steps,
            grid: (steps, 0, 0.0),
            dr: [1.0 / sx, 1.0 / sv, 1.0 / sv],
            tol: self.settings.tolerance,
            max_iterations: self.settings.max_iterations,
            evaluations: 0,
        };
        let mut total = 0u32;
        let mut best = f64::INFINITY;
        let mut any_start = false;
        let mut flat: Option<Option<OptimalGuess>> = None;
        for idx in 0..MAX_STARTS {
            let start = if idx == 0 {
                guess
            } else {
                let f = *flat.get_or_insert_with(|| p.flat_guess());
                let scale = [1.0, 0.97, 1.03][(idx - 1) as usize];
                f.map(|g| OptimalGuess { t_f: g.t_f * scale, ..g })
            };
            let Some(start) = start else { continue };
            any_start = true;
            match ctx.run(start) {
                Ok((pt, it)) => {
                    return Ok(OptimalSolution {
                        problem: *p,
                        angle: libm::remainder(pt.u.angle, core::f64::consts::TAU),
                        lambda_r0: pt.u.lambda_r0,
                        t_f: pt.u.t_f,
                        steps,
                        window_steps: ctx.grid.1,
                        iterations: total + it,
                        evaluations: ctx.evaluations,
                        residual: max_abs(&pt.f),
                    });
                }
                Err((it, res)) => {
                    total += it;
                    if res < best {
                        best = res;
                    }
                }
            }
        }
        if !any_start {
            return Err(GuidanceError::Diverged { reason: "no usable first guess for the optimal law" });
        }
        Err(GuidanceError::NoConvergence { iterations: total, evaluations: ctx.evaluations, residual: best })
    }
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
        let (s, c) = libm::sincos(self.angle);
        let mut y = [p.r0, p.v_r0, p.v_t0, p.m0, self.lambda_r0, c, s, 0.0];
        let t = self.clamp_time(t);
        let (n1, n2, t_w) = self.grid();
        // The shooting's grid ([`OptimalProblem::grid`]): the free arc, then the window.
        let d1 = self.t_f - t_w;
        let mut propagate = |t0: f64, span: f64, length: f64, steps: u32| {
            let h_max = length / f64::from(steps.max(1));
            let n = libm::ceil(span / h_max - 1e-9).max(0.0).min(f64::from(steps.max(1)));
            if n >= 1.0 {
                let h = span / n;
                for i in 0..(n as u32) {
                    y = rk4(p, &y, 1.0, h, self.t_f - t0 - f64::from(i) * h);
                }
            }
        };
        propagate(0.0, t.min(d1), d1, n1);
        if n2 > 0 && t > d1 {
            propagate(d1, t - d1, t_w, n2);
        }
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

    /// `t` clamped to [0, t_f] (NaN: 0).
    fn clamp_time(&self, t: f64) -> f64 {
        if t.is_nan() { 0.0 } else { t.max(0.0).min(self.t_f) }
    }

    /// Thrust direction (u_r, u_t) `t` seconds after the start: u = -lambda_v / |lambda_v|, or
    /// the edge of the terminal tilt cone where that is outside it ([`TiltLimit`]).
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
    /// theta_max ([`TiltLimit::bound`]).
    pub fn attitude_command(&self, xi_k: f64, tau: f64) -> AttitudeCommand {
        let s = self.state(tau);
        let t_go = self.t_f - self.clamp_time(tau);
        let y = [s.r, s.v_r, s.v_t, s.m, s.lambda_r, s.lambda_vr, s.lambda_vt, s.dxi];
        let d1 = derivative(&self.problem, &y, t_go);
        // y'' = (df/dy) y' + (df/dt_go) t_go': the derivative of f along the extremal.
        let yd: [Dual3; 8] = core::array::from_fn(|i| Dual3 { v: y[i], d: [d1[i], 0.0, 0.0] });
        let d2 = derivative(&self.problem, &yd, Dual3 { v: t_go, d: [-1.0, 0.0, 0.0] });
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

    fn nominal() -> OptimalProblem {
        OptimalProblem {
            r0: 1_752_400.0,
            v_r0: 0.0,
            v_t0: 1692.338352097378,
            m0: 1283.0,
            mu: 4.902800066e12,
            radius: 1_737_400.0,
            j2: 2.033e-4,
            thrust: 4730.0,
            exhaust_velocity: 3000.0,
            r_f: 1_737_450.0,
            v_t_f: 2.6617e-6 * 1_737_400.0,
            tilt_limit: TiltLimit::NONE,
        }
    }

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

    /// The default settings' terminal tilt limit on the nominal start.
    fn limited() -> OptimalProblem {
        OptimalProblem { tilt_limit: OptimalSettings::default().tilt_limit(), ..nominal() }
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
            let tilt = |tau: f64| {
                let s = sol.state(tau);
                let c = sol.attitude_command(0.0, tau);
                let y = [s.r, s.v_r, s.v_t, s.m, s.lambda_r, s.lambda_vr, s.lambda_vt, s.dxi];
                let d = derivative(&sol.problem, &y, sol.t_f - tau);
                let xi2 = d[2] / s.r - s.v_t * s.v_r / (s.r * s.r);
                (c.psi - s.dxi, c.psi_dot - s.v_t / s.r, c.psi_ddot - xi2)
            };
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
    /// ([`smooth_min`]), the command's rate and acceleration agree with finite differences of
    /// the command, and the tilt never exceeds the bound.
    #[test]
    fn attitude_command_through_the_band_matches_finite_differences() {
        let sol = OptimalGuidance::default().solve(&limited(), None).unwrap();
        let tl = sol.problem.tilt_limit;
        let tilt = |tau: f64| {
            let s = sol.state(tau);
            let c = sol.attitude_command(0.0, tau);
            let y = [s.r, s.v_r, s.v_t, s.m, s.lambda_r, s.lambda_vr, s.lambda_vt, s.dxi];
            let d = derivative(&sol.problem, &y, sol.t_f - tau);
            let xi2 = d[2] / s.r - s.v_t * s.v_r / (s.r * s.r);
            (c.psi - s.dxi, c.psi_dot - s.v_t / s.r, c.psi_ddot - xi2)
        };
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

    #[test]
    fn tilt_limit_of_the_settings() {
        let s = OptimalSettings { terminal_tilt_deg: 180.0, ..OptimalSettings::default() };
        assert_eq!(s.tilt_limit(), TiltLimit::NONE);
        assert!(!TiltLimit::NONE.is_active());
        let tl = OptimalSettings::default().tilt_limit();
        // Parabolic for t_go <= rate / accel, then linear at `rate`, continuous in value and slope.
        let tb = tl.rate / tl.accel;
        let (a, da, _) = tl.bound(tb - 1e-9);
        let (b, db, _) = tl.bound(tb + 1e-9);
        assert!((a - b).abs() < 1e-9 && (da - db).abs() < 1e-8, "{a} {b} {da} {db}");
        assert_eq!(tl.bound(0.0).0, tl.final_tilt);
        assert_eq!(tl.bound(-1.0), tl.bound(0.0));
        let s = OptimalSettings { terminal_tilt_rate_deg_s: 0.0, ..OptimalSettings::default() };
        assert_eq!(s.validate().unwrap_err().name, "terminal_tilt_rate_deg_s");
        let s = OptimalSettings { terminal_tilt_deg: f64::NAN, ..OptimalSettings::default() };
        assert_eq!(s.validate().unwrap_err().name, "terminal_tilt_deg");
        let s = OptimalSettings { terminal_tilt_accel_deg_s2: -1.0, ..OptimalSettings::default() };
        assert_eq!(s.validate().unwrap_err().name, "terminal_tilt_accel_deg_s2");
        let p = OptimalProblem { tilt_limit: TiltLimit { accel: f64::NAN, ..tl }, ..nominal() };
        let e = OptimalGuidance::default().solve(&p, None).unwrap_err();
        assert!(matches!(e, GuidanceError::InvalidInput(GncError { name: "tilt_limit.accel", .. })));
    }

    #[test]
    fn settings_errors_name_the_field() {
        let s = OptimalSettings { steps: 2, ..OptimalSettings::default() };
        assert_eq!(s.validate().unwrap_err().name, "steps");
        let s = OptimalSettings { tolerance: f64::NAN, ..OptimalSettings::default() };
        assert_eq!(s.validate().unwrap_err().name, "tolerance");
        let s = OptimalSettings { max_iterations: 0, ..OptimalSettings::default() };
        assert_eq!(s.validate().unwrap_err().name, "max_iterations");
        let p = OptimalProblem { m0: f64::NAN, ..nominal() };
        let e = OptimalGuidance::default().solve(&p, None).unwrap_err();
        assert!(matches!(e, GuidanceError::InvalidInput(GncError { name: "m0", .. })));
    }
}
