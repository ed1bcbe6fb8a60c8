//! The fixed-downrange flat law's solution: its primer, the warm start of the next sample, the
//! thrust direction and the attitude command it flies (model §13.3).

use core::f64::consts::FRAC_PI_2;

use super::closed_form::thrust_direction;
use super::{FlatSiteGuess, FlatSiteProblem, FlatSiteState};
use crate::numerics::math::AttitudeCommand;

/// A converged solution (or, from [`FlatSiteGuidance::solve_or_free_range`], the free-range
/// law's).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatSiteSolution {
    /// phi, rad.
    pub phi: f64,
    /// l1, 1/s.
    pub l1: f64,
    /// l2, 1/s (0 for the free-range law).
    pub l2: f64,
    /// Time to go from t_k, s.
    pub t_go: f64,
    /// Newton/LM steps taken, failed starts included.
    pub iterations: u32,
    /// Residual/Jacobian evaluations spent (at most [`FlatSiteSettings::max_evaluations`]).
    pub evaluations: u32,
    /// Final max-abs residual (m and m/s).
    pub residual: f64,
    /// Whether this is the free-range law's solution (the site is not met).
    pub free_range: bool,
}

impl FlatSiteSolution {
    /// The unknowns as a guess for the same problem.
    pub fn guess(&self) -> FlatSiteGuess {
        FlatSiteGuess { phi: self.phi, l1: self.l1, l2: self.l2, t_go: self.t_go }
    }

    /// The primer p(t) = (sin phi - l1 t, cos phi - l2 t).
    pub fn primer(&self, t: f64) -> [f64; 2] {
        let (s, c) = libm::sincos(self.phi);
        [s - self.l1 * t, c - self.l2 * t]
    }

    /// Warm start for a sample `elapsed` seconds later (principle of optimality): the primer
    /// re-based at `elapsed` and rescaled to unit length, `t_go - elapsed` (may be <= 0: not a
    /// valid guess). With a primer that vanishes there, or that reverses within `elapsed`
    /// (p(0) . p(elapsed) < 0: the thrust turns by more than 90 deg, as for a site barely within
    /// the law's reach, whose every solution turns the thrust in its first seconds), the same
    /// unknowns with t_go shifted: the next solution turns the same way after its own sample,
    /// and the re-based primer lies past the turn (test
    /// `a_primer_that_turns_within_the_sample_warm_starts_unshifted`).
    pub fn shifted(&self, elapsed: f64) -> FlatSiteGuess {
        let p = self.primer(elapsed);
        let n = libm::hypot(p[0], p[1]);
        let p0 = self.primer(0.0);
        if !(n > 0.0 && n.is_finite()) || p[0] * p0[0] + p[1] * p0[1] < 0.0 {
            return FlatSiteGuess { t_go: self.t_go - elapsed, ..self.guess() };
        }
        FlatSiteGuess {
            phi: libm::atan2(p[0], p[1]),
            l1: self.l1 / n,
            l2: self.l2 / n,
            t_go: self.t_go - elapsed,
        }
    }

    /// Thrust direction (sin theta, cos theta) = -p / |p| at `t` (in the flat frame: x, y).
    /// Where the primer vanishes (a measure-zero instant), the direction just before it.
    pub fn thrust_direction(&self, t: f64) -> (f64, f64) {
        let p = self.primer(t);
        let u =
            thrust_direction(p).or_else(|| thrust_direction(self.primer(t - 1e-9))).unwrap_or([0.0, -1.0]);
        (u[0], u[1])
    }

    /// theta(t) in [0, 2 pi): the thrust direction's angle from y towards x (model §3.1's
    /// theta: 180 deg against v_y).
    pub fn theta(&self, t: f64) -> f64 {
        let (s, c) = self.thrust_direction(t);
        let th = libm::atan2(s, c);
        if th < 0.0 { th + core::f64::consts::TAU } else { th }
    }

    /// theta'(t) = w / |p|^2 with w = p_x l2 - p_y l1 (constant along the arc).
    pub fn theta_dot(&self, t: f64) -> f64 {
        let p = self.primer(t);
        let w = p[0] * self.l2 - p[1] * self.l1;
        w / (p[0] * p[0] + p[1] * p[1])
    }

    /// theta''(t) = 2 w (p . l) / |p|^4.
    pub fn theta_ddot(&self, t: f64) -> f64 {
        let p = self.primer(t);
        let w = p[0] * self.l2 - p[1] * self.l1;
        let n2 = p[0] * p[0] + p[1] * p[1];
        2.0 * w * (p[0] * self.l1 + p[1] * self.l2) / (n2 * n2)
    }

    /// Commanded attitude psi_c = xi_k + pi/2 - theta(t) and derivatives (model §3.1), with theta
    /// unwrapped next to pi (psi_c - xi_k in (-3 pi / 2, pi / 2]), so that it is continuous along
    /// the arcs of practice, including those that start thrusting below the horizon.
    ///
    /// Worst case: constant work, one `sincos`, one `sqrt` and one `atan2` (the primer formed
    /// once for the angle and its derivatives; twice where it vanishes at `t`).
    pub fn attitude_command(&self, xi_k: f64, t: f64) -> AttitudeCommand {
        self.attitude_command_from(libm::sincos(self.phi), xi_k, t)
    }

    /// [`FlatSiteSolution::attitude_command`] with p(0) = `primer0`, (sin phi, cos phi) computed
    /// once for the solution (the flight computer's control cycles between two samples): the
    /// same command to the bit.
    pub fn attitude_command_from(&self, primer0: (f64, f64), xi_k: f64, t: f64) -> AttitudeCommand {
        let (sp, cp) = primer0;
        let primer = |t: f64| [sp - self.l1 * t, cp - self.l2 * t];
        let p = primer(t);
        let u = thrust_direction(p).or_else(|| thrust_direction(primer(t - 1e-9))).unwrap_or([0.0, -1.0]);
        // theta in (0, 2 pi], pi for thrust against v_y.
        let th = core::f64::consts::PI + libm::atan2(-u[0], -u[1]);
        // theta' = w / |p|^2 and theta'' = 2 w (p . l) / |p|^4, w = p_x l2 - p_y l1.
        let w = p[0] * self.l2 - p[1] * self.l1;
        let n2 = p[0] * p[0] + p[1] * p[1];
        AttitudeCommand {
            psi: xi_k + FRAC_PI_2 - th,
            psi_dot: -(w / n2),
            psi_ddot: -(2.0 * w * (p[0] * self.l1 + p[1] * self.l2) / (n2 * n2)),
        }
    }

    /// State of `problem` under this solution `t` seconds after t_k (`None` where the closed form
    /// is not defined).
    pub fn state(&self, problem: &FlatSiteProblem, t: f64) -> Option<FlatSiteState> {
        problem.state(&self.guess(), t)
    }
}
