//! The optimal law's shooting equations for the globalised Newton method of [`crate::numerics::newton`],
//! and its starts (model §12).
//!
//! - Jacobian: exact (dual arithmetic) at each start and where the updated one fails, Broyden's
//!   update in between while the merit falls 100-fold or more per step ([`BROYDEN_PROGRESS`]);
//!   the line search's trial points are shot in plain arithmetic.
//! - Step limit: the direction angle of lambda_v(0) moves at most [`MAX_ANGLE_STEP`] per step,
//!   on top of the solver's limit on t_f.
//! - Damping: a Levenberg-Marquardt step tries [`LM_MAX_TRIES`] dampings from wherever the damping
//!   stands (1e-6 ... 1e9 from the smallest), without the flat law's ceiling: the shootings are
//!   costlier than the flat law's closed form, so a step gives up after fewer of them.
//! - Converged: every residual within the tolerance (the shooting's RK4 error is far above the
//!   rounding floor, so there is no floor to accept).
//! - Starts: the warm start, then the flat solution of the same start
//!   ([`OptimalProblem::flat_guess`]) with t_f scaled by [`RESTART_SCALES`].

use super::{OptimalGuess, OptimalGuidance, OptimalProblem, OptimalSolution};
use crate::error::GuidanceError;
use crate::numerics::newton::{self, Damping, Equations, JacobianUpdate, M3, Method};

/// Scales of the flat solution's t_f for the starts after the warm one: as it is, 3% shorter and
/// 3% longer.
const RESTART_SCALES: [f64; 3] = [1.0, 0.97, 1.03];
/// Starts a solve may try: the warm start and the scaled flat solutions.
const MAX_STARTS: u32 = 1 + RESTART_SCALES.len() as u32;
/// LM damping at the start of each start.
const LM_LAMBDA_START: f64 = 1e-3;
/// Smallest LM damping: a successful LM step divides the damping by 10, not below this.
const LM_LAMBDA_MIN: f64 = 1e-6;
/// Dampings one Levenberg-Marquardt step tries (1e-6 ... 1e9 by factors of 10 from the smallest).
const LM_MAX_TRIES: u32 = 16;
/// An accepted step that leaves more than this fraction of the merit gets the exact Jacobian at
/// its point (Broyden's update is kept only while it converges fast).
const BROYDEN_PROGRESS: f64 = 1e-2;
/// Largest change of the direction angle of lambda_v(0) in one step, rad.
const MAX_ANGLE_STEP: f64 = 0.5;
/// The optimal law's Newton method.
pub(super) const METHOD: Method = Method {
    max_starts: MAX_STARTS,
    damping: Damping {
        start: LM_LAMBDA_START,
        min: LM_LAMBDA_MIN,
        max: f64::INFINITY,
        max_tries: LM_MAX_TRIES,
    },
    jacobian: JacobianUpdate::Broyden { progress: BROYDEN_PROGRESS },
};

/// The solver's vector as the unknowns.
fn guess(u: &[f64; 3]) -> OptimalGuess {
    OptimalGuess { angle: u[0], lambda_r0: u[1], t_f: u[2] }
}

/// The three target residuals of the shooting from one start.
struct ShootingEquations<'a> {
    p: &'a OptimalProblem,
    /// RK4 steps over [0, t_f].
    steps: u32,
    /// The grid of the current start ([`OptimalProblem::grid`] at its t_f), kept through its
    /// iterations.
    grid: (u32, u32, f64),
    tol: f64,
}

impl Equations<3> for ShootingEquations<'_> {
    fn row_scales(&self) -> [f64; 3] {
        let p = self.p;
        newton::target_scales(p.r0 - p.r_f, p.v_r0, p.v_t0 - p.v_t_f)
    }

    fn begin_start(&mut self, start: &[f64; 3]) {
        self.grid = self.p.grid(start[newton::DURATION], self.steps);
    }

    fn residuals_and_jacobian(&self, u: &[f64; 3]) -> Option<([f64; 3], M3)> {
        self.p.shoot_dual(&guess(u), self.grid)
    }

    fn residuals(&self, u: &[f64; 3]) -> Option<[f64; 3]> {
        self.p.shoot_value(&guess(u), self.grid)
    }

    fn step_limit(&self, d: &[f64; 3]) -> f64 {
        let da = d[0].abs();
        if da > MAX_ANGLE_STEP { MAX_ANGLE_STEP / da } else { 1.0 }
    }

    fn converged(&self, _u: &[f64; 3], f: &[f64; 3]) -> bool {
        newton::max_abs(f) <= self.tol
    }
}

/// [`OptimalGuidance::solve`] on validated input.
pub(super) fn solve(
    g: &OptimalGuidance,
    p: &OptimalProblem,
    warm: Option<OptimalGuess>,
) -> Result<OptimalSolution, GuidanceError> {
    solve_near(g, p, warm, None).map(|(s, _)| s)
}

/// [`solve`], the warm start's first step on `jacobian` where given (a neighbouring solve's,
/// [`newton::solve_near`]); with the Jacobian the last step was taken on.
pub(super) fn solve_near(
    g: &OptimalGuidance,
    p: &OptimalProblem,
    warm: Option<OptimalGuess>,
    jacobian: Option<M3>,
) -> Result<(OptimalSolution, M3), GuidanceError> {
    let steps = if warm.is_some() { g.settings.warm_steps } else { g.settings.steps };
    let mut eq = ShootingEquations { p, steps, grid: (steps, 0, 0.0), tol: g.settings.tolerance };
    let mut flat: Option<Option<OptimalGuess>> = None;
    let start = |idx: u32| {
        let start = match idx.checked_sub(1) {
            None => warm,
            Some(k) => {
                let f = *flat.get_or_insert_with(|| p.flat_guess());
                let scale = RESTART_SCALES.get(k as usize)?;
                f.map(|g| OptimalGuess { t_f: g.t_f * scale, ..g })
            }
        };
        start.map(|s| [s.angle, s.lambda_r0, s.t_f])
    };
    // The Jacobian goes to the first start, the warm one (none without it).
    match newton::solve_near(&mut eq, &METHOD, g.settings.max_iterations, jacobian, start) {
        Ok(c) => Ok((
            OptimalSolution {
                problem: *p,
                angle: libm::remainder(c.u[0], core::f64::consts::TAU),
                lambda_r0: c.u[1],
                t_f: c.u[2],
                lambda_xi: 0.0,
                steps,
                window_steps: eq.grid.1,
                iterations: c.iterations,
                evaluations: c.evaluations,
                residual: c.residual,
            },
            c.jacobian,
        )),
        Err(failure) => Err(failure.into_error("no usable first guess for the optimal law")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bound_counts_two_line_searches_the_dampings_and_two_exact_jacobians() {
        assert_eq!(METHOD.evaluations_per_iteration(), 2 * 11 + 1 + 16 + 1);
        assert_eq!(METHOD.max_evaluations(30), 4 * (1 + 30 * 40));
        assert_eq!(MAX_STARTS, 4);
    }
}
