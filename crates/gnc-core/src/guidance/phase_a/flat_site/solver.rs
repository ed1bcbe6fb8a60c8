//! The four target equations of the fixed-downrange flat law (model §13) for the globalised
//! Newton method of [`crate::numerics::newton`], its starts and its continuation.
//!
//! - Merit scales: S_x = |x0 - x_f| + 100 m for both positions (a metre weighs the same across
//!   and along), S_v = |v_x0| + |v_y0 - v_y,f| ([`newton::target_scales`]).
//! - Jacobian: analytic, at every point the iteration steps from
//!   ([`JacobianUpdate::ExactWhereNeeded`]: the iterates of an exact Jacobian at every point);
//!   a trial point is evaluated without it ([`FlatSiteProblem::residuals`]) and an accepted one
//!   that is not converged completes it from the kept closed-form values
//!   ([`FlatSiteProblem::jacobian_kept`]), so the converged point costs no Jacobian. Damping as
//!   the free-range law's.
//! - Step limit: phi moves at most [`MAX_PHI_STEP`] per step.
//! - Starts, each one Newton solve: the warm start; the free-range solution of the same state in
//!   primer form (for the mass-depletion model, re-solved with a over the first 70% of its burn,
//!   as [`crate::guidance::phase_a::optimal::OptimalProblem::flat_guess`]); then the Newton homotopy
//!   F(u) - (1 - lambda) F(u_0) from that start u_0, lambda from 0 to 1 in steps of 1 / K (K =
//!   [`super::FlatSiteSettings::continuation_steps`]), each warm from the last, a failed step
//!   halved (down to 1 / (16 K)) and the step doubled back after a success, at most 3 K solves.

use core::cell::RefCell;

use super::{FlatSiteGuess, FlatSiteGuidance, FlatSiteProblem, FlatSiteSolution, Stage, ThrustModel};
use crate::error::GuidanceError;
use crate::guidance::phase_a::flat::FlatGuidance;
use crate::numerics::newton::{self, Damping, Equations, JacobianUpdate, Mat, Method};

/// Newton solves the homotopy may spend per [`super::FlatSiteSettings::continuation_steps`].
pub(super) const HOMOTOPY_SOLVES_PER_STEP: u32 = 3;
/// Largest change of phi in one step, rad.
const MAX_PHI_STEP: f64 = 0.5;
/// Residuals within this many rounding floors are converged.
const CONVERGED_ULPS: f64 = 4.0;
/// Where no step lowers the merit any more, residuals within this many rounding floors are
/// accepted.
const STALLED_ULPS: f64 = 64.0;
/// Smallest and largest Levenberg-Marquardt damping (the free-range law's).
const LM_LAMBDA_MIN: f64 = 1e-9;
const LM_LAMBDA_MAX: f64 = 1e12;
/// One Newton solve from one start (the solver runs its starts one at a time).
pub(super) const METHOD_ONE_START: Method = Method {
    max_starts: 1,
    damping: Damping {
        start: 1e-3,
        min: LM_LAMBDA_MIN,
        max: LM_LAMBDA_MAX,
        max_tries: newton::damping_tries(LM_LAMBDA_MIN, LM_LAMBDA_MAX),
    },
    jacobian: JacobianUpdate::ExactWhereNeeded,
};

/// The four target equations less `offset` (the homotopy's share of the start's residual).
struct SiteEquations<'a> {
    p: &'a FlatSiteProblem,
    tol: f64,
    offset: [f64; 4],
    /// The last evaluation without the Jacobian, kept for it ([`Equations::jacobian`]).
    stage: RefCell<Stage>,
}

fn guess(u: &[f64; 4]) -> FlatSiteGuess {
    FlatSiteGuess { phi: u[0], l1: u[1], l2: u[2], t_go: u[3] }
}

impl SiteEquations<'_> {
    fn within(&self, u: &[f64; 4], f: &[f64; 4], ulps: f64) -> bool {
        let (fx, fy, fv) = self.p.rounding_floor(u[3]);
        let tx = self.tol.max(ulps * fx);
        let ty = self.tol.max(ulps * fy);
        let tv = self.tol.max(ulps * fv);
        f[0].abs() <= tx && f[1].abs() <= ty && f[2].abs() <= tv && f[3].abs() <= tv
    }
}

impl Equations<4> for SiteEquations<'_> {
    fn row_scales(&self) -> [f64; 4] {
        let p = &self.p.problem;
        let [sx, sv, _] = newton::target_scales(p.x0 - p.x_f, p.vx0, p.vy0 - p.vy_f);
        [sx, sx, sv, sv]
    }

    fn residuals_and_jacobian(&self, u: &[f64; 4]) -> Option<([f64; 4], Mat<4>)> {
        let (mut f, j) = self.p.residuals_and_jacobian(&guess(u))?;
        for (fi, oi) in f.iter_mut().zip(&self.offset) {
            *fi -= oi;
        }
        Some((f, j))
    }

    fn residuals(&self, u: &[f64; 4]) -> Option<[f64; 4]> {
        let mut f = self.p.residuals_kept(&guess(u), &mut self.stage.borrow_mut())?;
        for (fi, oi) in f.iter_mut().zip(&self.offset) {
            *fi -= oi;
        }
        Some(f)
    }

    fn jacobian(&self, u: &[f64; 4]) -> Option<Mat<4>> {
        self.p.jacobian_kept(&guess(u), &self.stage.borrow())
    }

    fn step_limit(&self, d: &[f64; 4]) -> f64 {
        let a = d[0].abs();
        if a > MAX_PHI_STEP { MAX_PHI_STEP / a } else { 1.0 }
    }

    fn converged(&self, u: &[f64; 4], f: &[f64; 4]) -> bool {
        self.within(u, f, CONVERGED_ULPS)
    }

    fn converged_when_stalled(&self, u: &[f64; 4], f: &[f64; 4]) -> bool {
        self.within(u, f, STALLED_ULPS)
    }
}

/// The free-range solution of the same state in primer form (module documentation).
pub(super) fn free_range_start(p: &FlatSiteProblem) -> Option<FlatSiteGuess> {
    let flat = FlatGuidance::default();
    let fp = p.problem;
    let first = flat.solve(&fp, None).ok()?;
    let sol = match p.thrust {
        ThrustModel::Constant => first,
        ThrustModel::MassDepletion { exhaust_velocity: c, .. } => {
            let burn = (0.7 * first.t_go).min(0.9 * c / p.problem.a);
            let a = -(c / burn) * libm::log1p(-p.problem.a * burn / c);
            let fp2 = crate::guidance::phase_a::flat::FlatProblem { a, ..fp };
            flat.solve(&fp2, Some(first.guess())).unwrap_or(first)
        }
    };
    let g = FlatSiteGuess::from_free_range(&sol);
    g.validate().ok().map(|_| g)
}

/// Running totals of the Newton solves of one [`FlatSiteGuidance::solve`].
#[derive(Default)]
struct Totals {
    iterations: u32,
    evaluations: u32,
    /// Best max-abs residual of the failed solves.
    best: f64,
    /// Max-abs residual of the last converged solve.
    last: f64,
}

impl Totals {
    fn run(
        &mut self,
        eq: &mut SiteEquations<'_>,
        max_iterations: u32,
        start: FlatSiteGuess,
    ) -> Option<[f64; 4]> {
        let u0 = [start.phi, start.l1, start.l2, start.t_go];
        match newton::solve(eq, &METHOD_ONE_START, max_iterations, |i| (i == 0).then_some(u0)) {
            Ok(c) => {
                self.iterations = self.iterations.saturating_add(c.iterations);
                self.evaluations = self.evaluations.saturating_add(c.evaluations);
                self.last = c.residual;
                Some(c.u)
            }
            Err(newton::Failure::NoConvergence { iterations, evaluations, residual }) => {
                self.iterations = self.iterations.saturating_add(iterations);
                self.evaluations = self.evaluations.saturating_add(evaluations);
                self.best = self.best.min(residual);
                None
            }
            Err(newton::Failure::NoStart) => None,
        }
    }
}

pub(super) fn solve(
    g: &FlatSiteGuidance,
    p: &FlatSiteProblem,
    warm: Option<FlatSiteGuess>,
) -> Result<FlatSiteSolution, GuidanceError> {
    let s = &g.settings;
    let mut eq = SiteEquations { p, tol: s.tolerance, offset: [0.0; 4], stage: RefCell::new(Stage::EMPTY) };
    let mut tot = Totals { best: f64::INFINITY, ..Totals::default() };
    // The solve that converges last is always on the problem itself (no offset: the warm or
    // free-range start, or the homotopy's last step, lambda = 1), so its residual is the one.
    let done = |u: [f64; 4], tot: &Totals, _p: &FlatSiteProblem| FlatSiteSolution {
        phi: libm::remainder(u[0], core::f64::consts::TAU),
        l1: u[1],
        l2: u[2],
        t_go: u[3],
        iterations: tot.iterations,
        evaluations: tot.evaluations,
        residual: tot.last,
        free_range: false,
    };
    if let Some(w) = warm
        && let Some(u) = tot.run(&mut eq, s.max_iterations, w)
    {
        return Ok(done(u, &tot, p));
    }
    let Some(start) = free_range_start(p) else {
        return Err(if warm.is_some() {
            GuidanceError::NoConvergence {
                iterations: tot.iterations,
                evaluations: tot.evaluations,
                residual: tot.best,
            }
        } else {
            GuidanceError::Diverged {
                reason: "no usable first guess: the free-range problem of the same state has no solution",
            }
        });
    };
    if let Some(u) = tot.run(&mut eq, s.max_iterations, start) {
        return Ok(done(u, &tot, p));
    }
    // Newton homotopy from the free-range start: lambda from 0 to 1 in steps of 1 / K, halved
    // where a step fails (down to 1 / (16 K)) and doubled back after a success, at most
    // HOMOTOPY_SOLVES_PER_STEP K solves.
    if let Some(f0) = p.residuals(&start) {
        let k = f64::from(s.continuation_steps);
        let (step_max, step_min) = (1.0 / k, 1.0 / (16.0 * k));
        let (mut lam, mut step, mut u) = (0.0f64, step_max, start);
        for _ in 0..HOMOTOPY_SOLVES_PER_STEP * s.continuation_steps {
            let next_lam = (lam + step).min(1.0);
            eq.offset = f0.map(|fi| fi * (1.0 - next_lam));
            match tot.run(&mut eq, s.max_iterations, u) {
                Some(next) => {
                    u = guess(&next);
                    lam = next_lam;
                    if lam >= 1.0 {
                        return Ok(done(next, &tot, p));
                    }
                    step = (2.0 * step).min(step_max);
                }
                None => {
                    step *= 0.5;
                    if step < step_min {
                        break;
                    }
                }
            }
        }
    }
    Err(GuidanceError::NoConvergence {
        iterations: tot.iterations,
        evaluations: tot.evaluations,
        residual: tot.best,
    })
}
