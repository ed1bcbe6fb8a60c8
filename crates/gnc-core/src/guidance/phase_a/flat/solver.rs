//! The flat law's three target equations (paper Eqs. 5, 16-18) for the globalised Newton method
//! of [`crate::numerics::newton`], and its starts.
//!
//! Unknowns u = (L1, L3, t_go), residual F(u) = (x - x_f, v_x, v_y - v_y,f) at t_go, with the
//! analytic Jacobian ([`FlatProblem::residuals_and_jacobian`]) at every point
//! ([`JacobianUpdate::Exact`]).
//!
//! - Merit scales: S_v = |v_x0| + |v_y0 - v_y,f| and S_x = |x0 - x_f| plus 100 m
//!   ([`newton::target_scales`]).
//! - Damping: Levenberg-Marquardt from 1e-3, down to 1e-9 and up to 1e12 ([`METHOD`]).
//! - Restarts: the warm start, then the paper's guess (Eq. 19), then a "bang-bang" guess built
//!   from the vertical minimum-time manoeuvre (for t_go 1x and 1.6x its estimate), which
//!   rescues the starts where Eq. 19 (which looks at v_y only) is far off: low v_y0 with a
//!   climbing or fast-descending start.
//! - Converged: each residual within `max(tolerance, 4 ulps of its largest term)`; a point
//!   where no step reduces the merit any more is accepted within 64 ulps (rounding floor).
//!
//! # Bounded work
//!
//! Every loop has a constant bound, so a solve evaluates the residuals and the Jacobian
//! ([`FlatProblem::residuals_and_jacobian`], the unit of work) at most
//! `MAX_STARTS * (1 + max_iterations * EVALUATIONS_PER_ITERATION)` times
//! ([`super::FlatSolverSettings::max_evaluations`]): each start is evaluated once, and each of its
//! at most `max_iterations` iterations evaluates at most `MAX_BACKTRACKS + 1` points of the line
//! search and, when that stalls, at most `LM_MAX_TRIES` Levenberg-Marquardt points (one per
//! damping from `LM_LAMBDA_MIN` up to `LM_LAMBDA_MAX` by factors of 10). Besides evaluations, a
//! solve computes the paper's guess (two `tan`, two `asinh`) and at most two bang-bang guesses
//! of `BANG_BANG_BISECTIONS` bisection steps each.

use super::{FlatGuess, FlatGuidance, FlatProblem, FlatSolution};
use crate::error::GuidanceError;
use crate::numerics::newton::{self, Damping, Equations, JacobianUpdate, M3, Method};

/// Starts a solve may try: the warm start, the paper's guess (Eq. 19), two bang-bang guesses.
const MAX_STARTS: u32 = 4;
/// LM damping at the start of each start.
const LM_LAMBDA_START: f64 = 1e-3;
/// Smallest LM damping: a successful LM step divides the damping by 10, not below this.
const LM_LAMBDA_MIN: f64 = 1e-9;
/// Largest LM damping tried before a start is given up.
const LM_LAMBDA_MAX: f64 = 1e12;
/// Most dampings one Levenberg-Marquardt step tries (22): from the smallest damping the solver
/// can hold, `LM_LAMBDA_MIN`, up to `LM_LAMBDA_MAX` by factors of 10
/// ([`newton::damping_tries`]).
const LM_MAX_TRIES: u32 = newton::damping_tries(LM_LAMBDA_MIN, LM_LAMBDA_MAX);
/// The flat law's Newton method: exact Jacobians (they are analytic and cheap), the damping
/// capped at `LM_LAMBDA_MAX`.
pub(super) const METHOD: Method = Method {
    max_starts: MAX_STARTS,
    damping: Damping {
        start: LM_LAMBDA_START,
        min: LM_LAMBDA_MIN,
        max: LM_LAMBDA_MAX,
        max_tries: LM_MAX_TRIES,
    },
    jacobian: JacobianUpdate::Exact,
};
/// Residuals within this many rounding floors ([`FlatProblem::rounding_floor`]) are converged.
const CONVERGED_ULPS: f64 = 4.0;
/// Where no step lowers the merit any more, residuals within this many rounding floors are
/// accepted as converged.
const STALLED_ULPS: f64 = 64.0;
/// Bisection steps of one bang-bang guess.
const BANG_BANG_BISECTIONS: u32 = 60;

/// The three target equations of one problem, with the flat law's convergence test.
struct TargetEquations<'a> {
    p: &'a FlatProblem,
    tol: f64,
}

impl TargetEquations<'_> {
    /// Every residual within `tolerance`, or within `ulps` rounding floors
    /// ([`FlatProblem::rounding_floor`]) when rounding alone exceeds the tolerance.
    fn within(&self, u: &[f64; 3], f: &[f64; 3], ulps: f64) -> bool {
        let (floor_x, floor_v) = self.p.rounding_floor(u[newton::DURATION]);
        let tol_x = self.tol.max(ulps * floor_x);
        let tol_v = self.tol.max(ulps * floor_v);
        f[0].abs() <= tol_x && f[1].abs() <= tol_v && f[2].abs() <= tol_v
    }
}

impl Equations<3> for TargetEquations<'_> {
    fn row_scales(&self) -> [f64; 3] {
        let p = self.p;
        newton::target_scales(p.x0 - p.x_f, p.vx0, p.vy0 - p.vy_f)
    }

    fn residuals_and_jacobian(&self, u: &[f64; 3]) -> Option<([f64; 3], M3)> {
        Some(self.p.residuals_and_jacobian(&FlatGuess { lambda1: u[0], lambda3: u[1], t_go: u[2] }))
    }

    fn converged(&self, u: &[f64; 3], f: &[f64; 3]) -> bool {
        self.within(u, f, CONVERGED_ULPS)
    }

    fn converged_when_stalled(&self, u: &[f64; 3], f: &[f64; 3]) -> bool {
        self.within(u, f, STALLED_ULPS)
    }
}

/// A first guess from the structure of the solution when the vertical manoeuvre matters (low
/// v_y0, climbing or fast-descending starts), where Eq. 19 (which only looks at v_y) can be far
/// off.
///
/// - Vertical: minimum time T_v of the double integrator from (x0 - x_f, v_x0) to (0, 0) with
///   the thrust all vertical: acceleration a - g up or a + g down, one switch at t_1.
/// - Horizontal: T_h = (v_y0 - v_y,f) / a with the thrust all horizontal.
/// - t_go = scale * sqrt(T_h^2 + T_v^2); s = tan(theta) crosses zero (thrust horizontal) at the
///   vertical switch t_1: L3 = L1 t_1, with the sign of L1 giving down-then-up (L1 > 0) or
///   up-then-down (L1 < 0) thrust; |L1| makes the horizontal velocity change right:
///   (a / |L1|) (asinh(|L1| t_1) + asinh(|L1| (t_go - t_1))) = v_y0 - v_y,f (bisection).
///
/// `None` when a <= g or v_y0 <= v_y,f (the thrust of Eq. 15 always opposes v_y, so v_y can
/// only decrease).
pub(super) fn bang_bang_guess(p: &FlatProblem, scale: f64) -> Option<FlatGuess> {
    let up = p.a - p.g;
    let down = p.a + p.g;
    let dvy = p.vy0 - p.vy_f;
    if up.is_nan() || up <= 0.0 || dvy.is_nan() || dvy <= 0.0 {
        return None;
    }
    let h = p.x0 - p.x_f;
    let v = p.vx0;
    let x_stop = if v < 0.0 { h - v * v / (2.0 * up) } else { h + v * v / (2.0 * down) };
    let k = 2.0 * up * down / (up + down);
    let (sign, t1, t_v) = if x_stop > 0.0 {
        // Thrust down, then up: peak descent speed vm.
        let vm = libm::sqrt((h + v * v / (2.0 * down)) * k);
        let t1 = (v + vm) / down;
        (1.0, t1, t1 + vm / up)
    } else {
        let vm = libm::sqrt((v * v / (2.0 * up) - h) * k);
        let t1 = (vm - v) / up;
        (-1.0, t1, t1 + vm / down)
    };
    let t_h = dvy / p.a;
    let t_go = scale * libm::sqrt(t_h * t_h + t_v * t_v);
    if t_go.is_nan() || t_go <= 0.0 || t_go.is_infinite() {
        return None;
    }
    // max/min rather than clamp: no panic on a NaN t1 (extreme inputs).
    let t1 = t1.max(0.0).min(t_go);
    let t2 = t_go - t1;
    // g(L) = (asinh(L t1) + asinh(L t2)) / L decreases from t_go (L -> 0) to 0.
    let target = t_h;
    let gfun = |l: f64| (libm::asinh(l * t1) + libm::asinh(l * t2)) / l;
    let (mut lo, mut hi) = (1e-9 / t_go, 1e9 / t_go);
    if gfun(lo) <= target {
        hi = lo;
    }
    for _ in 0..BANG_BANG_BISECTIONS {
        let mid = libm::sqrt(lo * hi);
        if gfun(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let l1 = sign * libm::sqrt(lo * hi);
    let guess = FlatGuess { lambda1: l1, lambda3: l1 * t1, t_go };
    guess.validate().ok().map(|_| guess)
}

pub(super) fn solve(
    g: &FlatGuidance,
    p: &FlatProblem,
    warm: Option<FlatGuess>,
) -> Result<FlatSolution, GuidanceError> {
    let mut eq = TargetEquations { p, tol: g.settings.tolerance };
    // Starts, computed lazily: warm start, paper's guess (Eq. 19), then the fallbacks.
    let start = |idx: u32| {
        let start = match idx {
            0 => warm,
            1 => g.paper_guess(p),
            2 => bang_bang_guess(p, 1.0),
            _ => bang_bang_guess(p, 1.6),
        };
        start.map(|s| [s.lambda1, s.lambda3, s.t_go])
    };
    match newton::solve(&mut eq, &METHOD, g.settings.max_iterations, start) {
        Ok(c) => Ok(FlatSolution {
            lambda1: c.u[0],
            lambda3: c.u[1],
            t_go: c.u[2],
            iterations: c.iterations,
            evaluations: c.evaluations,
            residual: c.residual,
        }),
        Err(failure) => Err(failure.into_error(
            "no usable first guess: v_y0 <= v_y,f cannot be reached (the thrust of Eq. 15 always opposes v_y)",
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lm_tries_count_the_dampings_of_the_loop() {
        // 1e-9, 1e-8, ..., 1e12: 22 dampings, in the arithmetic of the loop.
        assert_eq!(LM_MAX_TRIES, 22);
        assert_eq!(newton::damping_tries(LM_LAMBDA_START, LM_LAMBDA_MAX), 16);
        assert_eq!(METHOD.evaluations_per_iteration(), 33);
        // A damping just above the smallest one tries no more.
        assert!(newton::damping_tries(LM_LAMBDA_MIN * (1.0 + f64::EPSILON), LM_LAMBDA_MAX) <= LM_MAX_TRIES);
    }

    /// A start at a point where no step lowers the merit (the unreachable v_y0 < v_y,f has no
    /// solution; its merit has a floor) spends at most the bound of one start.
    #[test]
    fn one_failing_start_stays_within_its_bound() {
        let p = FlatProblem::new(1_752_400.0, 0.0, 1.0, 1.6, 3.7, 1_737_450.0, 4.6).unwrap();
        let g = FlatGuidance::default();
        let mut eq = TargetEquations { p: &p, tol: g.settings.tolerance };
        let mut solver = newton::Solver::new(&mut eq, &METHOD, g.settings.max_iterations);
        assert!(solver.run_start([1e-3, 0.0, 100.0]).is_err());
        let per_start = 1 + g.settings.max_iterations * METHOD.evaluations_per_iteration();
        assert!(solver.evaluations >= 1 && solver.evaluations <= per_start);
    }
}
