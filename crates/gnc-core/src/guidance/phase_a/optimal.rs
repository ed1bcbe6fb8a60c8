//! The true minimum-time phase (a) (model §12): a point mass in polar coordinates with the
//! J2 radial term, constant thrust T along u = -lambda_v / |lambda_v| and mass depletion, from
//! the measured state to the hover target r = R_M + H_int, v_r = 0, v_t = omega_M R_M.
//!
//! Indirect shooting: the unknowns are the direction angle of lambda_v(0) (|lambda_v(0)| = 1),
//! lambda_r(0) and t_f; the state and costate equations of model §12 are integrated with
//! fixed-step RK4 over the scaled time tau = t / t_f in [0, 1] (`steps` equal steps), and the
//! three target residuals are driven to zero by the globalised Newton method of both laws
//! (backtracking line search, Levenberg-Marquardt fallback, restarts; model §10).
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
//! - Site ([`OptimalSiteProblem`], [`OptimalGuidance::solve_site`]; model §13): the final
//!   central angle fixed, lambda_xi a constant fourth unknown.
//!
//! No allocation, no recursion; every loop has a constant bound.

mod dual;
#[cfg(test)]
mod fixtures;
mod problem;
mod settings;
mod shooting;
mod site;
mod solution;
mod solver;
mod tilt;

pub use problem::{OptimalGuess, OptimalProblem};
pub use settings::OptimalSettings;
pub use site::{HOMOTOPY_STEPS, OptimalSite, OptimalSiteGuess, OptimalSiteProblem};
pub use solution::{OptimalSolution, OptimalState};
pub use tilt::{TILT_BAND, TiltLimit};

use crate::error::GuidanceError;

/// The optimal law: settings plus `solve`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct OptimalGuidance {
    /// Settings.
    pub settings: OptimalSettings,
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
        solver::solve(self, p, guess)
    }

    /// [`OptimalGuidance::solve`] for a problem near one solved before: warm from `guess`, the
    /// first Newton step on that solve's Jacobian `near` ([`NearJacobian`]) in place of the exact
    /// one, which spares a shooting in dual numbers where the guess is good (the exact Jacobian
    /// is evaluated where a step on it fails; `near` is not used without a guess). Returns the
    /// solution with the Jacobian for the next solve. Errors as [`OptimalGuidance::solve`].
    pub fn solve_near(
        &self,
        p: &OptimalProblem,
        guess: Option<OptimalGuess>,
        near: Option<NearJacobian>,
    ) -> Result<(OptimalSolution, NearJacobian), GuidanceError> {
        p.validate()?;
        self.settings.validate()?;
        if let Some(g) = &guess {
            g.validate()?;
        }
        solver::solve_near(self, p, guess, near.map(|j| j.0)).map(|(s, j)| (s, NearJacobian(j)))
    }
}

/// The Jacobian of the shooting residuals in the unknowns (angle, lambda_r0, t_f) that a solve
/// last stepped on, exact or updated by Broyden's formula: the first Jacobian of a solve near
/// it ([`OptimalGuidance::solve_near`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NearJacobian(crate::numerics::newton::M3);
