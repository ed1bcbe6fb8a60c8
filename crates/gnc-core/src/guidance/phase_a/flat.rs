//! Phase (a): locally-flat near-optimal (minimum-time) guidance, paper Eqs. 3-20 (model §3.1).
//!
//! In the locally flat frame of sample k the minimum-time problem with constant gravity g and
//! constant thrust acceleration a has the thrust direction tan(theta) = s(t) = L3 - L1 t
//! (Eq. 15) and the closed-form state of Eqs. 16-18. [`FlatGuidance::solve`] finds the three
//! unknowns (L1, L3, t_go) that meet the three targets x(t_go) = x_f, v_x(t_go) = 0,
//! v_y(t_go) = v_y,f by a globalised Newton method with the analytic Jacobian.
//!
//! Numerics (model §10): the closed form is evaluated in a form that never divides by L1, so it
//! is exact through L1 = 0 (see `closed_form`); the Jacobian is analytic (the paper's guess has
//! L3 = tan(180 deg) = 0, where relative finite-difference steps break); the Newton iteration
//! is damped by a backtracking line search on a scaled merit function, falls back to
//! Levenberg-Marquardt steps when the line search stalls, and restarts from the paper's guess
//! (Eq. 19) and a few further guesses when a start fails.

pub(crate) mod closed_form;
mod solver;

use core::f64::consts::{FRAC_PI_2, PI};

use crate::error::{GncError, GuidanceError};
use crate::numerics::math::AttitudeCommand;
use crate::numerics::newton;

use closed_form::{Kernel, unit_thrust_displacement, unit_thrust_sensitivity};

/// One guidance problem in the locally-flat frame of sample k (paper Eqs. 3-5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatProblem {
    /// x at t_k (= r_k), m.
    pub x0: f64,
    /// v_x at t_k (= v_r,k), m/s.
    pub vx0: f64,
    /// v_y at t_k (= v_t,k), m/s.
    pub vy0: f64,
    /// Constant gravity g = mu / r_k^2, m/s^2 (>= 0).
    pub g: f64,
    /// Constant thrust acceleration (Eq. 20), m/s^2 (> 0).
    pub a: f64,
    /// Target x_f = R_M + H_int, m.
    pub x_f: f64,
    /// Target v_y,f = omega_M R_M, m/s (v_x,f = 0).
    pub vy_f: f64,
}

/// Flat state (x, v_x, v_y) at some time after t_k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatState {
    /// x, m.
    pub x: f64,
    /// v_x, m/s.
    pub vx: f64,
    /// v_y, m/s.
    pub vy: f64,
}

/// Unknowns of the three equations: (L1, L3, t_go).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatGuess {
    /// L1 = lambda_1,0 / lambda_4,0.
    pub lambda1: f64,
    /// L3 = lambda_3,0 / lambda_4,0.
    pub lambda3: f64,
    /// Time to go, s.
    pub t_go: f64,
}

/// Solver settings of the flat law: the `[phase_a.flat]` section of a configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct FlatSolverSettings {
    /// theta_0^(G) of the first guess (Eq. 19), deg (180).
    pub theta0_guess_deg: f64,
    /// theta_f^(G) of the first guess (Eq. 19), deg (120).
    pub thetaf_guess_deg: f64,
    /// Convergence tolerance on the max-abs residual (m and m/s).
    pub tolerance: f64,
    /// Maximum Newton iterations.
    pub max_iterations: u32,
}

/// A converged solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatSolution {
    /// L1.
    pub lambda1: f64,
    /// L3.
    pub lambda3: f64,
    /// Time to go from t_k, s.
    pub t_go: f64,
    /// Newton iterations used.
    pub iterations: u32,
    /// Residual/Jacobian evaluations ([`FlatProblem::residuals_and_jacobian`]) spent, failed
    /// starts included: at most [`FlatSolverSettings::max_evaluations`].
    pub evaluations: u32,
    /// Final max-abs residual (m and m/s): within the tolerance, or within 64 rounding floors
    /// ([`FlatProblem::rounding_floor`]) where the floor exceeds the tolerance.
    pub residual: f64,
}

/// The phase (a) guidance: solver settings plus `solve`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatGuidance {
    /// Settings.
    pub settings: FlatSolverSettings,
}

/// Mean thrust acceleration over one guidance interval (paper Eq. 20):
/// `a = -(c / dt) ln(1 - n dt / c)` with `n = thrust / mass`, the mean of the true
/// `n c / (c - n t)` over `[0, dt]` for a constant-thrust engine of exhaust velocity `c`.
///
/// Errors name the argument: `thrust`, `mass`, `exhaust_velocity`, `dt` must be finite and
/// positive, and the interval must end before the singularity of `n c / (c - n t)`
/// (`n dt < c`, reported against `dt`).
pub fn mean_thrust_acceleration(
    thrust: f64,
    mass: f64,
    exhaust_velocity: f64,
    dt: f64,
) -> Result<f64, GncError> {
    GncError::positive("thrust", thrust)?;
    GncError::positive("mass", mass)?;
    GncError::positive("exhaust_velocity", exhaust_velocity)?;
    GncError::positive("dt", dt)?;
    let n = thrust / mass;
    let ratio = n * dt / exhaust_velocity;
    if ratio >= 1.0 || ratio.is_nan() {
        return Err(GncError { name: "dt", value: dt, bound: "< exhaust_velocity * mass / thrust" });
    }
    // log1p keeps full precision for the small ratios of practice (n dt / c ~ 6e-3).
    let a = -(exhaust_velocity / dt) * libm::log1p(-ratio);
    GncError::positive("thrust", a)
}

impl FlatProblem {
    /// Validated constructor: every argument finite, `g >= 0`, `a > 0`. The error names the
    /// argument (`"x0"`, `"vx0"`, `"vy0"`, `"g"`, `"a"`, `"x_f"`, `"vy_f"`).
    pub fn new(x0: f64, vx0: f64, vy0: f64, g: f64, a: f64, x_f: f64, vy_f: f64) -> Result<Self, GncError> {
        let p = FlatProblem { x0, vx0, vy0, g, a, x_f, vy_f };
        p.validate()?;
        Ok(p)
    }

    /// Builds a problem from `[x0, vx0, vy0, g, a, x_f, vy_f]`, validated as [`FlatProblem::new`].
    pub fn from_slice(v: &[f64; 7]) -> Result<Self, GncError> {
        Self::new(v[0], v[1], v[2], v[3], v[4], v[5], v[6])
    }

    /// Checks the fields as [`FlatProblem::new`] does (the fields are public).
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::finite("x0", self.x0)?;
        GncError::finite("vx0", self.vx0)?;
        GncError::finite("vy0", self.vy0)?;
        GncError::non_negative("g", self.g)?;
        GncError::positive("a", self.a)?;
        GncError::finite("x_f", self.x_f)?;
        GncError::finite("vy_f", self.vy_f)?;
        Ok(())
    }

    /// Closed-form state at time t after t_k (Eqs. 16-18), for thrust direction
    /// tan(theta) = L3 - L1 t (Eq. 15).
    ///
    /// Evaluated without dividing by L1: exact (to rounding, ~1e-15 relative to `a t^2`) for
    /// every L1 including 0 and either sign; see the module `closed_form`. Valid for
    /// |L3|, |L3 - L1 t| < ~1e150.
    pub fn state(&self, lambda1: f64, lambda3: f64, t: f64) -> FlatState {
        let k = Kernel::new(lambda1, lambda3, t);
        let (dx, dvx, dvy) = unit_thrust_displacement(&k, t);
        FlatState {
            x: self.x0 + (self.vx0 * t - 0.5 * self.g * t * t + self.a * dx),
            vx: self.vx0 - self.g * t + self.a * dvx,
            vy: self.vy0 + self.a * dvy,
        }
    }

    /// Rounding floor of the residuals at time to go `t_go`: one ulp (`f64::EPSILON`) of the
    /// largest term each residual is summed from, `(position in m, velocity in m/s)`.
    ///
    /// x(t_go) - x_f sums |x0 - x_f|, |v_x0| t_go and (g + a) t_go^2 / 2; the velocities sum
    /// |v_x0|, |v_y0|, |v_y,f| and (g + a) t_go. No evaluation in f64 can settle a residual
    /// much below a few of these ulps, so [`FlatGuidance::solve`] accepts a residual within
    /// `max(tolerance, 4 floors)` and, where no step improves the merit any more,
    /// `max(tolerance, 64 floors)`. At the nominal periselenium (t_go = 507 s) they are
    /// 1.5e-10 m and 1.0e-12 m/s, far below the tolerance.
    pub fn rounding_floor(&self, t_go: f64) -> (f64, f64) {
        let acc = self.g + self.a;
        let e = f64::EPSILON;
        let x = (self.x0 - self.x_f).abs() + self.vx0.abs() * t_go + 0.5 * acc * t_go * t_go;
        let v = self.vx0.abs() + self.vy0.abs() + self.vy_f.abs() + acc * t_go;
        (e * x, e * v)
    }

    /// Residuals of the three target equations at `u`:
    /// `(x(t_go) - x_f, v_x(t_go) - 0, v_y(t_go) - v_y,f)` in m, m/s, m/s (Eqs. 5, 16-18).
    /// The x residual is formed as `(x0 - x_f) + displacement`, so it keeps its precision far
    /// below the ulp of x (~2e-10 m at the lunar radius).
    pub fn residuals(&self, u: &FlatGuess) -> [f64; 3] {
        self.residuals_and_jacobian(u).0
    }

    /// Analytic Jacobian of [`FlatProblem::residuals`]: row i = residual i, columns =
    /// (L1, L3, t_go). Free of 1/L1, exact through L1 = 0 and at L3 = 0.
    pub fn jacobian(&self, u: &FlatGuess) -> [[f64; 3]; 3] {
        self.residuals_and_jacobian(u).1
    }

    /// [`FlatProblem::residuals`] and [`FlatProblem::jacobian`] in one evaluation: the unit of
    /// work of [`FlatGuidance::solve`], counted in [`FlatSolution::evaluations`].
    ///
    /// Worst case: constant work, no loop but two 17-term polynomials (four `sqrt`, one
    /// `log1p`).
    pub fn residuals_and_jacobian(&self, u: &FlatGuess) -> ([f64; 3], [[f64; 3]; 3]) {
        let t = u.t_go;
        let a = self.a;
        let g = self.g;
        let k = Kernel::new(u.lambda1, u.lambda3, t);
        let (dx, dvx, dvy) = unit_thrust_displacement(&k, t);
        let vx = self.vx0 - g * t + a * dvx;
        let f = [
            (self.x0 - self.x_f) + (self.vx0 * t - 0.5 * g * t * t + a * dx),
            vx,
            (self.vy0 - self.vy_f) + a * dvy,
        ];
        let sens = unit_thrust_sensitivity(&k, t);
        let irt = 1.0 / k.rhot;
        // d/dt of (x, vx, vy) at t: (vx, a sin(theta) - g, a cos(theta)), Eq. 4 with Eq. 15.
        let dt = [vx, -a * k.s * irt - g, -a * irt];
        let mut j = [[0.0; 3]; 3];
        for i in 0..3 {
            j[i] = [a * sens[i][0], a * sens[i][1], dt[i]];
        }
        (f, j)
    }
}

impl FlatSolverSettings {
    /// Reports every setting out of its bound, naming the field: `theta0_guess_deg` and
    /// `thetaf_guess_deg` in (90, 270] and different (Eq. 19 divides by the difference of their
    /// asinh(tan)), `tolerance > 0`, `max_iterations >= 1`.
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        for (name, v) in
            [("theta0_guess_deg", self.theta0_guess_deg), ("thetaf_guess_deg", self.thetaf_guess_deg)]
        {
            GncError::check_finite(report, name, v);
            GncError::check_that(report, !v.is_finite() || (v > 90.0 && v <= 270.0), name, v, "in (90, 270]");
        }
        GncError::check_that(
            report,
            (self.theta0_guess_deg - self.thetaf_guess_deg).abs() > 1e-9
                || !self.thetaf_guess_deg.is_finite(),
            "thetaf_guess_deg",
            self.thetaf_guess_deg,
            "different from theta0_guess_deg",
        );
        newton::check_settings(report, self.tolerance, self.max_iterations);
    }

    /// The first violation [`FlatSolverSettings::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }

    /// The most residual/Jacobian evaluations ([`FlatProblem::residuals_and_jacobian`]) one
    /// [`FlatGuidance::solve`] with these settings can spend, on success or failure:
    /// `4 * (1 + 33 * max_iterations)` (6,604 for the paper's 50 iterations).
    ///
    /// Derived from the loops of the solver (model §10): at most 4 starts (the warm start, the
    /// paper's guess, two bang-bang guesses), each evaluated once; at most `max_iterations`
    /// iterations per start; per iteration at most 11 points of the line search (alpha = 1 and
    /// 10 halvings) and, only when the line search stalls, at most 22 Levenberg-Marquardt points
    /// (one per damping 1e-9, 1e-8, ..., 1e12). The bound is not attained: a Levenberg-Marquardt
    /// step that needs many dampings leaves a large damping for the next one.
    pub const fn max_evaluations(&self) -> u64 {
        solver::METHOD.max_evaluations(self.max_iterations)
    }
}

impl Default for FlatSolverSettings {
    /// The paper's settings: theta_0^(G) = 180 deg, theta_f^(G) = 120 deg (Eq. 19), tolerance
    /// 1e-9 m and m/s, at most 50 Newton iterations per start.
    ///
    /// Tolerance: x ~ 1.74e6 m has an ulp of 2.3e-10 m, and the terms of the x residual
    /// (`v_x0 t`, `g t^2 / 2`, `a t^2 / 2` up to ~1e6 m) carry rounding of a few 1e-10 m, so 1e-9 m
    /// is a few ulps of the problem: the quadratic convergence of Newton reaches it in one
    /// step from ~1e-4 m. When the x terms are so large that rounding alone exceeds the
    /// tolerance, the test is relaxed to 4 ulps of the largest term (see `solve`). 1e-9 is
    /// three orders below the hard requirement (targets met to 1e-6 m, m/s).
    fn default() -> Self {
        FlatSolverSettings {
            theta0_guess_deg: 180.0,
            thetaf_guess_deg: 120.0,
            tolerance: 1e-9,
            max_iterations: 50,
        }
    }
}

impl FlatGuess {
    /// Checks the guess; errors name `guess.lambda1`, `guess.lambda3` (finite) and
    /// `guess.t_go` (finite and > 0).
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::finite("guess.lambda1", self.lambda1)?;
        GncError::finite("guess.lambda3", self.lambda3)?;
        GncError::positive("guess.t_go", self.t_go)?;
        Ok(())
    }
}

impl FlatGuidance {
    /// Guidance with the given settings.
    pub const fn new(settings: FlatSolverSettings) -> Self {
        FlatGuidance { settings }
    }

    /// The paper's first guess (Eq. 19) from theta_0^(G), theta_f^(G) of the settings:
    /// `t_go = (v_y,f - v_y0)/a (tan th0 - tan thf)/(asinh(tan thf) - asinh(tan th0))`,
    /// `L1 = (tan th0 - tan thf)/t_go`, `L3 = tan th0`.
    /// `None` when it is not a usable guess (t_go not finite and > 0, e.g. v_y0 <= v_y,f).
    pub fn paper_guess(&self, problem: &FlatProblem) -> Option<FlatGuess> {
        let tan0 = libm::tan(self.settings.theta0_guess_deg.to_radians());
        let tanf = libm::tan(self.settings.thetaf_guess_deg.to_radians());
        let t_go = (problem.vy_f - problem.vy0) / problem.a * (tan0 - tanf)
            / (libm::asinh(tanf) - libm::asinh(tan0));
        let guess = FlatGuess { lambda1: (tan0 - tanf) / t_go, lambda3: tan0, t_go };
        guess.validate().ok().map(|_| guess)
    }

    /// Solves from `guess` (warm start) or the paper's guess (Eq. 19) when `None`.
    ///
    /// Globalised Newton on the three target equations (Eqs. 5, 16-18) with the analytic
    /// Jacobian; when a start fails (a warm start included) the solver restarts from the
    /// paper's guess and then from a few fallback guesses. Converged when each residual is
    /// within `max(tolerance, 4 ulps of the largest term it is made of)` (the second only
    /// matters for burns so long that rounding of the ~1e6 m terms of x exceeds the tolerance),
    /// or, when no step can reduce the merit any more, within 64 ulps (rounding floor).
    ///
    /// `iterations` of the result counts every Newton/LM step taken, failed starts included,
    /// and `evaluations` every residual/Jacobian evaluation.
    ///
    /// Worst case: at most [`FlatSolverSettings::max_evaluations`] residual/Jacobian
    /// evaluations (6,604 with the default 50 iterations), each a constant amount of work (the
    /// closed form and its Jacobian: four `sqrt`, one `log1p`, two 17-term polynomials or their
    /// closed forms; then at most one 3x3 elimination, or one 3x3 normal-equation build, per
    /// evaluation), plus the start guesses (two `tan` and two `asinh` for Eq. 19; two bang-bang
    /// guesses of 60 bisection steps, each step two `asinh`). No allocation, no recursion.
    ///
    /// Errors: [`GuidanceError::InvalidInput`] naming the argument (problem fields, settings,
    /// `guess.*`); [`GuidanceError::NoConvergence`] when no start converges (`residual` is the
    /// best max-abs residual reached, `inf` if no start could even be evaluated);
    /// [`GuidanceError::Diverged`] when there is no usable start at all (no warm start and
    /// v_y0 <= v_y,f, which the backward-pointing thrust of Eq. 15 cannot reach). Never panics
    /// and never returns a non-finite solution.
    pub fn solve(
        &self,
        problem: &FlatProblem,
        guess: Option<FlatGuess>,
    ) -> Result<FlatSolution, GuidanceError> {
        problem.validate()?;
        self.settings.validate()?;
        if let Some(g) = &guess {
            g.validate()?;
        }
        solver::solve(self, problem, guess)
    }
}

impl Default for FlatGuidance {
    /// Guidance with the paper's settings ([`FlatSolverSettings::default`]).
    fn default() -> Self {
        Self::new(FlatSolverSettings::default())
    }
}

impl FlatSolution {
    /// The solution as a guess for the same problem (unshifted).
    pub fn guess(&self) -> FlatGuess {
        FlatGuess { lambda1: self.lambda1, lambda3: self.lambda3, t_go: self.t_go }
    }

    /// Warm start for a sample `elapsed` seconds later:
    /// `(L1, L3 - L1 elapsed, t_go - elapsed)`.
    ///
    /// The scaled costates obey lambda_1 = const, lambda_3(t) = lambda_3,0 - lambda_1,0 t,
    /// lambda_4 = const (Eqs. 10, 12, 13), so if the vehicle flew this solution the optimal
    /// control from the later state is the rest of the same one (principle of optimality):
    /// same L1, L3 re-based at the new initial time, and `elapsed` less to go. The actual
    /// state differs slightly (attitude dynamics, varying g and a), so this is a guess.
    /// `t_go` of the result may be <= 0 when `elapsed >= t_go` (not a valid guess).
    pub fn shifted(&self, elapsed: f64) -> FlatGuess {
        FlatGuess {
            lambda1: self.lambda1,
            lambda3: self.lambda3 - self.lambda1 * elapsed,
            t_go: self.t_go - elapsed,
        }
    }

    /// tan(theta(t)) = s(t) = L3 - L1 t (Eq. 15).
    pub fn tan_theta(&self, t: f64) -> f64 {
        self.lambda3 - self.lambda1 * t
    }

    /// theta(t) at time t after t_k (Eq. 15): `theta = pi + atan(s)`, in (90 deg, 270 deg),
    /// theta = 180 deg at s = 0 (thrust against v_y).
    pub fn theta(&self, t: f64) -> f64 {
        PI + libm::atan(self.tan_theta(t))
    }

    /// (sin(theta(t)), cos(theta(t))) = (-s, -1) / sqrt(1 + s^2) (Eq. 15).
    pub fn thrust_direction(&self, t: f64) -> (f64, f64) {
        let s = self.tan_theta(t);
        let r = libm::hypot(1.0, s);
        (-s / r, -1.0 / r)
    }

    /// theta'(t) = -L1 / (1 + s^2) (from tan(theta) = s, s' = -L1).
    pub fn theta_dot(&self, t: f64) -> f64 {
        let s = self.tan_theta(t);
        -self.lambda1 / (1.0 + s * s)
    }

    /// theta''(t) = -2 L1^2 s / (1 + s^2)^2 (d/dt of theta').
    pub fn theta_ddot(&self, t: f64) -> f64 {
        let s = self.tan_theta(t);
        let d = 1.0 + s * s;
        -2.0 * self.lambda1 * self.lambda1 * s / (d * d)
    }

    /// Commanded attitude psi_c = xi_k + pi/2 - theta(t) and derivatives (model §3.1: the thrust
    /// angle theta in the frame turned by xi_k, psi = xi + pi/2 - alpha). Not wrapped: with
    /// theta in (90, 270) deg, psi_c - xi_k is in (-180, 0) deg and continuous in t.
    pub fn attitude_command(&self, xi_k: f64, t: f64) -> AttitudeCommand {
        AttitudeCommand {
            psi: xi_k + FRAC_PI_2 - self.theta(t),
            psi_dot: -self.theta_dot(t),
            psi_ddot: -self.theta_ddot(t),
        }
    }

    /// Closed-form state of `problem` under this solution at time t after t_k (Eqs. 16-18).
    pub fn state(&self, problem: &FlatProblem, t: f64) -> FlatState {
        problem.state(self.lambda1, self.lambda3, t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn periselenium() -> FlatProblem {
        FlatProblem::new(
            1752400.0,
            0.0,
            1692.338352097378,
            1.596532244610463,
            3.69804476478286,
            1737450.0,
            4.6244375799999995,
        )
        .unwrap()
    }

    #[test]
    fn state_at_zero_is_initial() {
        let p = periselenium();
        let s = p.state(1e-3, -0.3, 0.0);
        assert_eq!(s, FlatState { x: p.x0, vx: p.vx0, vy: p.vy0 });
    }

    #[test]
    fn theta_derivatives_match_finite_differences() {
        let sol = FlatSolution {
            lambda1: 0.03,
            lambda3: 0.7,
            t_go: 100.0,
            iterations: 0,
            evaluations: 0,
            residual: 0.0,
        };
        for t in [0.0, 10.0, 23.3, 50.0] {
            let h = 1e-4;
            let fd1 = (sol.theta(t + h) - sol.theta(t - h)) / (2.0 * h);
            let fd2 = (sol.theta_dot(t + h) - sol.theta_dot(t - h)) / (2.0 * h);
            assert!((fd1 - sol.theta_dot(t)).abs() < 1e-9);
            assert!((fd2 - sol.theta_ddot(t)).abs() < 1e-9);
            let (sn, cs) = sol.thrust_direction(t);
            assert!((sn - libm::sin(sol.theta(t))).abs() < 1e-15);
            assert!((cs - libm::cos(sol.theta(t))).abs() < 1e-15);
        }
    }

    #[test]
    fn mean_thrust_acceleration_paper() {
        let a = mean_thrust_acceleration(4730.0, 1283.0, 3000.0, 5.0).unwrap();
        assert!((a - 3.69804476478286).abs() < 1e-13, "{a}");
        assert_eq!(mean_thrust_acceleration(4730.0, 1283.0, 3000.0, 1e4).unwrap_err().name, "dt");
        assert_eq!(mean_thrust_acceleration(0.0, 1283.0, 3000.0, 5.0).unwrap_err().name, "thrust");
        assert_eq!(mean_thrust_acceleration(4730.0, f64::NAN, 3000.0, 5.0).unwrap_err().name, "mass");
        assert_eq!(mean_thrust_acceleration(4730.0, 1283.0, -1.0, 5.0).unwrap_err().name, "exhaust_velocity");
        assert_eq!(mean_thrust_acceleration(4730.0, 1283.0, 3000.0, 0.0).unwrap_err().name, "dt");
    }
}
