//! The globalised Newton method of both phase (a) laws (model §10): three equations F(u) = 0 in
//! three unknowns u, the last of which is a duration (the flat law's t_go, the optimal law's
//! t_f), so it must stay > 0.
//!
//! - Merit: m(u) = |D F(u)|^2 / 2 with D = diag(1/S_x, 1/S_v, 1/S_v) ([`target_scales`]), so that
//!   the three target equations weigh alike whatever the altitude and speed.
//! - Direction: the Newton step, solved by Gaussian elimination with partial pivoting
//!   ([`solve_linear`]) after equilibrating rows (D) and columns (the columns of the laws differ by
//!   ~1e8).
//! - Line search: backtracking (halving, at most [`MAX_BACKTRACKS`] times) with the Armijo test
//!   m(u + alpha d) <= (1 - 2 [`ARMIJO`] alpha) m(u); alpha is first limited so that the duration
//!   shrinks at most to [`MIN_DURATION_RATIO`] of itself in one step, then by the equations' own
//!   limit ([`Equations::step_limit`]).
//! - Fallback: when the line search stalls, a Levenberg-Marquardt step
//!   (J~^T J~ + lambda I) y = -J~^T F~ in the equilibrated variables, lambda raised
//!   [`LM_DAMPING_GROWTH`]-fold until the merit decreases by [`LM_MIN_DECREASE`] ([`Damping`]).
//! - Jacobian ([`JacobianUpdate`]): exact at every point; or exact at every point the iteration
//!   steps from (the same iterates), the trial points evaluated without it and the converged one
//!   never given it; or exact at the start and updated by Broyden's rank-one formula between exact
//!   ones, the line search's trial points then being evaluated without their Jacobian
//!   ([`Equations::residuals`]).
//! - Restarts: the law's starts in its order ([`solve`]), each run until it converges or fails.
//!   With Broyden's update the first start may bring a Jacobian near it (a neighbouring solve's,
//!   [`solve_near`]): the start is then evaluated without its own, and the iteration steps on
//!   that one as on an update (its exact Jacobian where a step on it fails).
//!
//! Every loop has a constant bound ([`Method::max_evaluations`]); no allocation, no recursion.

mod linalg;

use crate::error::{GncError, GuidanceError};

pub(crate) use linalg::{M3, Mat, max_abs, solve_linear};

use linalg::all_finite;

/// Index of the duration among the unknowns of a three-unknown law (the duration is always the
/// last unknown: index `N - 1` of N).
pub(crate) const DURATION: usize = 2;
/// Halvings of the line search before the Levenberg-Marquardt fallback.
pub(crate) const MAX_BACKTRACKS: u32 = 10;
/// Armijo constant of the line search's sufficient decrease.
pub(crate) const ARMIJO: f64 = 1e-4;
/// Least ratio of the duration after a step to the duration before it (a step shrinks the
/// duration at most 4x).
pub(crate) const MIN_DURATION_RATIO: f64 = 0.25;
/// Share of the duration a Newton step that would shrink it too much removes (the step then
/// ends at [`MIN_DURATION_RATIO`] of it).
const DURATION_STEP_SHARE: f64 = 1.0 - MIN_DURATION_RATIO;
/// Relative merit decrease a Levenberg-Marquardt point must achieve to be accepted.
pub(crate) const LM_MIN_DECREASE: f64 = 1e-9;
/// Factor of the damping after a failed Levenberg-Marquardt point.
pub(crate) const LM_DAMPING_GROWTH: f64 = 10.0;
/// Factor of the damping after an accepted Levenberg-Marquardt step.
pub(crate) const LM_DAMPING_SHRINK: f64 = 0.1;
/// Smallest position scale S_x of the merit, m: |x0 - x_f| plus this.
pub(crate) const POSITION_SCALE_FLOOR: f64 = 100.0;
/// Smallest speed scale S_v of the merit, m/s.
pub(crate) const SPEED_SCALE_FLOOR: f64 = 1.0;

/// The three equations a law solves, and what it knows of them.
pub(crate) trait Equations<const N: usize> {
    /// Row scales D of the merit ([`target_scales`]).
    fn row_scales(&self) -> [f64; N];

    /// Called before each start is evaluated: the equations may fix choices that must not
    /// change under the iterations of a start (the optimal law's grid).
    fn begin_start(&mut self, _start: &[f64; N]) {}

    /// Residuals F(u) and their exact Jacobian (columns: the unknowns); `None` where they
    /// cannot be evaluated. Called only at finite u with a duration > 0.
    fn residuals_and_jacobian(&self, u: &[f64; N]) -> Option<([f64; N], Mat<N>)>;

    /// Residuals without the Jacobian (the trial points of [`JacobianUpdate::Broyden`] and
    /// [`JacobianUpdate::ExactWhereNeeded`]), the same as those of
    /// [`Equations::residuals_and_jacobian`].
    fn residuals(&self, u: &[f64; N]) -> Option<[f64; N]> {
        self.residuals_and_jacobian(u).map(|(f, _)| f)
    }

    /// The exact Jacobian at `u`, the point of the last [`Equations::residuals`] (whose work it
    /// may reuse); `None` where it cannot be evaluated.
    fn jacobian(&self, u: &[f64; N]) -> Option<Mat<N>> {
        self.residuals_and_jacobian(u).map(|(_, j)| j)
    }

    /// The largest fraction in (0, 1] of the step `d` (in the unknowns) the equations admit,
    /// besides the duration's limit the solver applies itself (1: no limit of their own).
    fn step_limit(&self, _d: &[f64; N]) -> f64 {
        1.0
    }

    /// Whether `f`, the residuals at `u`, is converged.
    fn converged(&self, u: &[f64; N], f: &[f64; N]) -> bool;

    /// Whether `f` at `u`, where no step lowers the merit any more, is accepted as converged
    /// (a rounding floor; never by default).
    fn converged_when_stalled(&self, _u: &[f64; N], _f: &[f64; N]) -> bool {
        false
    }
}

/// Reports the settings of a law's Newton solves out of their bound, naming the field:
/// `tolerance` (the convergence tolerance on the max-abs residual) finite and > 0,
/// `max_iterations` (per start) >= 1.
pub(crate) fn check_settings(report: &mut dyn FnMut(GncError), tolerance: f64, max_iterations: u32) {
    GncError::check_positive(report, "tolerance", tolerance);
    GncError::check_count(report, "max_iterations", max_iterations, 1..=u32::MAX, ">= 1");
}

/// Row scales (1/S_x, 1/S_v, 1/S_v) of the merit for a problem that starts `position_offset`
/// from its target position and `radial_speed`, `transverse_offset` from its target velocity:
/// S_x = |position_offset| + [`POSITION_SCALE_FLOOR`], S_v = max(|radial_speed| +
/// |transverse_offset|, [`SPEED_SCALE_FLOOR`]).
pub(crate) fn target_scales(position_offset: f64, radial_speed: f64, transverse_offset: f64) -> [f64; 3] {
    let sv = (radial_speed.abs() + transverse_offset.abs()).max(SPEED_SCALE_FLOOR);
    let sx = position_offset.abs() + POSITION_SCALE_FLOOR;
    [1.0 / sx, 1.0 / sv, 1.0 / sv]
}

/// The Levenberg-Marquardt damping of a law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Damping {
    /// lambda at the beginning of each start.
    pub start: f64,
    /// Smallest lambda: an accepted step shrinks the damping [`LM_DAMPING_SHRINK`]-fold, not
    /// below this.
    pub min: f64,
    /// Largest lambda tried (infinite: no ceiling, only `max_tries`).
    pub max: f64,
    /// Most dampings one step tries.
    pub max_tries: u32,
}

/// Dampings a step starting from `lambda` tries before exceeding `max` when every one fails,
/// counted in the arithmetic of the step's loop (multiplication by [`LM_DAMPING_GROWTH`] is
/// monotone, so no larger starting damping tries more). `max` must be finite.
pub(crate) const fn damping_tries(lambda: f64, max: f64) -> u32 {
    let mut l = lambda;
    let mut n = 0;
    while l <= max {
        n += 1;
        l *= LM_DAMPING_GROWTH;
    }
    n
}

/// Where the Jacobian of a point comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum JacobianUpdate {
    /// Exact at every point (every trial point evaluated with its Jacobian).
    Exact,
    /// Exact at every point the iteration steps from, the same iterates as [`JacobianUpdate::Exact`]:
    /// a trial point is evaluated without its Jacobian ([`Equations::residuals`]), and an accepted
    /// one gets it ([`Equations::jacobian`], counted with the point's evaluation) unless it is
    /// converged, where the iteration ends; a trial point whose Jacobian cannot be evaluated is
    /// rejected, as there.
    ExactWhereNeeded,
    /// Broyden's rank-one update of the last one between exact Jacobians: trial points are
    /// evaluated without their Jacobian, an accepted point keeps the update while the merit
    /// falls to at most `progress` of the last one, and gets its exact Jacobian otherwise; where a
    /// step on an updated Jacobian fails, the exact Jacobian at the same point is evaluated and
    /// the step tried again.
    Broyden {
        /// Largest ratio of the merits of an accepted step that keeps the update.
        progress: f64,
    },
}

/// One law's use of the method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Method {
    /// Starts one solve may try.
    pub max_starts: u32,
    /// Levenberg-Marquardt damping.
    pub damping: Damping,
    /// Jacobians.
    pub jacobian: JacobianUpdate,
}

impl Method {
    /// Most evaluations (with or without the Jacobian) of one iteration: the line search's
    /// `MAX_BACKTRACKS + 1` points and the Levenberg-Marquardt dampings; with Broyden updates
    /// also the exact Jacobian where the step on the update failed, a second line search, and
    /// the exact Jacobian at the accepted point.
    pub const fn evaluations_per_iteration(&self) -> u32 {
        match self.jacobian {
            JacobianUpdate::Exact | JacobianUpdate::ExactWhereNeeded => {
                MAX_BACKTRACKS + 1 + self.damping.max_tries
            }
            JacobianUpdate::Broyden { .. } => 2 * (MAX_BACKTRACKS + 1) + 1 + self.damping.max_tries + 1,
        }
    }

    /// Most evaluations of one solve of at most `max_iterations` iterations per start:
    /// `max_starts * (1 + max_iterations * evaluations_per_iteration)` (each start is evaluated
    /// once, then iterated).
    pub const fn max_evaluations(&self, max_iterations: u32) -> u64 {
        self.max_starts as u64 * (1 + max_iterations as u64 * self.evaluations_per_iteration() as u64)
    }
}

/// A converged solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Converged<const N: usize> {
    /// The unknowns.
    pub u: [f64; N],
    /// Max-abs residual there.
    pub residual: f64,
    /// Newton/LM steps taken, failed starts included.
    pub iterations: u32,
    /// Evaluations spent, failed starts included.
    pub evaluations: u32,
    /// The Jacobian the last step was taken on (exact or updated): a start's Jacobian for a
    /// solve near this one ([`solve_near`]).
    pub jacobian: Mat<N>,
}

/// A failed solve.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Failure {
    /// No start at all.
    NoStart,
    /// No start converged.
    NoConvergence {
        /// Newton/LM steps taken.
        iterations: u32,
        /// Evaluations spent.
        evaluations: u32,
        /// Best max-abs residual of a failed start (infinite if none could be evaluated).
        residual: f64,
    },
}

impl Failure {
    /// The guidance error of this failure; `no_start` says why a law had no start.
    pub fn into_error(self, no_start: &'static str) -> GuidanceError {
        match self {
            Failure::NoStart => GuidanceError::Diverged { reason: no_start },
            Failure::NoConvergence { iterations, evaluations, residual } => {
                GuidanceError::NoConvergence { iterations, evaluations, residual }
            }
        }
    }
}

/// Solves `eq` from the starts `start(0)`, `start(1)`, ... (at most `method.max_starts`; `None`:
/// skipped), each iterated at most `max_iterations` times, and returns the first that converges.
pub(crate) fn solve<E: Equations<N>, const N: usize>(
    eq: &mut E,
    method: &Method,
    max_iterations: u32,
    start: impl FnMut(u32) -> Option<[f64; N]>,
) -> Result<Converged<N>, Failure> {
    solve_near(eq, method, max_iterations, None, start)
}

/// [`solve`], the first start with `jacobian` where given and the method updates by Broyden's
/// formula (otherwise ignored): a Jacobian near the first start, that of a neighbouring solve
/// ([`Converged::jacobian`]), which the first step is taken on in place of the exact one.
pub(crate) fn solve_near<E: Equations<N>, const N: usize>(
    eq: &mut E,
    method: &Method,
    max_iterations: u32,
    jacobian: Option<Mat<N>>,
    mut start: impl FnMut(u32) -> Option<[f64; N]>,
) -> Result<Converged<N>, Failure> {
    let mut solver = Solver::new(eq, method, max_iterations);
    let mut total = 0u32;
    let mut best = f64::INFINITY;
    let mut any_start = false;
    let broyden = matches!(method.jacobian, JacobianUpdate::Broyden { .. });
    for idx in 0..method.max_starts {
        let Some(u) = start(idx) else { continue };
        any_start = true;
        let near = if idx == 0 && broyden { jacobian.filter(all_finite) } else { None };
        match solver.run(u, near) {
            Ok((pt, it)) => {
                return Ok(Converged {
                    u: pt.u,
                    residual: max_abs(&pt.f),
                    iterations: total + it,
                    evaluations: solver.evaluations,
                    jacobian: pt.j,
                });
            }
            Err((it, res)) => {
                total = total.saturating_add(it);
                if res < best {
                    best = res;
                }
            }
        }
    }
    if !any_start {
        return Err(Failure::NoStart);
    }
    Err(Failure::NoConvergence { iterations: total, evaluations: solver.evaluations, residual: best })
}

/// A point of the iteration.
#[derive(Debug, Clone, Copy)]
struct Point<const N: usize> {
    u: [f64; N],
    f: [f64; N],
    /// The exact Jacobian at `u`, or its Broyden update from the last exact one.
    j: Mat<N>,
    /// Whether `j` is exact.
    exact: bool,
    /// Merit |D F|^2 / 2.
    m: f64,
}

/// What a trial point of a step gave.
enum Trial<const N: usize> {
    /// Not evaluable, or not enough decrease: try the next one.
    Rejected,
    /// Accepted: the step ends here (with `None` where the accepted point's exact Jacobian could
    /// not be evaluated).
    Taken(Option<Point<N>>),
}

/// The iteration over the starts of one solve.
pub(crate) struct Solver<'a, E, const N: usize> {
    eq: &'a mut E,
    method: &'a Method,
    /// Row scales D.
    dr: [f64; N],
    max_iterations: u32,
    /// Evaluations so far, every start included.
    pub evaluations: u32,
}

impl<'a, E: Equations<N>, const N: usize> Solver<'a, E, N> {
    /// A solver of `eq` with no evaluation yet.
    pub fn new(eq: &'a mut E, method: &'a Method, max_iterations: u32) -> Self {
        let dr = eq.row_scales();
        Solver { eq, method, dr, max_iterations, evaluations: 0 }
    }

    fn merit(&self, f: &[f64; N]) -> f64 {
        0.5 * f.iter().zip(&self.dr).map(|(fi, di)| (fi * di) * (fi * di)).sum::<f64>()
    }

    /// Whether the equations may be evaluated at `u` (finite, duration > 0); an evaluation is
    /// counted from here.
    fn admissible(&mut self, u: &[f64; N]) -> bool {
        let ok = u.iter().all(|v| v.is_finite()) && u[N - 1] > 0.0;
        if ok {
            self.evaluations = self.evaluations.saturating_add(1);
        }
        ok
    }

    /// The residuals with their exact Jacobian at `u`.
    fn eval(&mut self, u: [f64; N]) -> Option<Point<N>> {
        if !self.admissible(&u) {
            return None;
        }
        let (f, j) = self.eq.residuals_and_jacobian(&u)?;
        let m = self.merit(&f);
        (m.is_finite() && all_finite(&j)).then_some(Point { u, f, j, exact: true, m })
    }

    /// The residuals without the Jacobian at `u` (a trial point), and the merit.
    fn eval_value(&mut self, u: &[f64; N]) -> Option<([f64; N], f64)> {
        if !self.admissible(u) {
            return None;
        }
        let f = self.eq.residuals(u)?;
        let m = self.merit(&f);
        m.is_finite().then_some((f, m))
    }

    /// The trial point `u` of a step from `pt`, accepted where its merit passes `decreases`.
    fn trial(
        &mut self,
        pt: &Point<N>,
        u: [f64; N],
        cs: &[f64; N],
        decreases: impl Fn(f64) -> bool,
    ) -> Trial<N> {
        match self.method.jacobian {
            JacobianUpdate::Exact => match self.eval(u) {
                Some(q) if decreases(q.m) => Trial::Taken(Some(q)),
                _ => Trial::Rejected,
            },
            JacobianUpdate::ExactWhereNeeded => match self.eval_value(&u) {
                Some((f, m)) if decreases(m) => {
                    if self.eq.converged(&u, &f) {
                        // The iteration ends here: no Jacobian is needed.
                        return Trial::Taken(Some(Point { u, f, j: pt.j, exact: false, m }));
                    }
                    match self.eq.jacobian(&u) {
                        Some(j) if all_finite(&j) => Trial::Taken(Some(Point { u, f, j, exact: true, m })),
                        _ => Trial::Rejected,
                    }
                }
                _ => Trial::Rejected,
            },
            JacobianUpdate::Broyden { progress } => match self.eval_value(&u) {
                Some((f, m)) if decreases(m) => Trial::Taken(self.broyden(pt, u, f, m, cs, progress)),
                _ => Trial::Rejected,
            },
        }
    }

    /// The trial point `u` accepted from `pt`: Broyden's update of `pt`'s Jacobian with the step
    /// and the change of the residuals, measured in the scaled unknowns (`cs`), and the exact
    /// Jacobian instead where the step made too little progress.
    #[allow(clippy::needless_range_loop)] // the indices are the formula's
    fn broyden(
        &mut self,
        pt: &Point<N>,
        u: [f64; N],
        f: [f64; N],
        m: f64,
        cs: &[f64; N],
        progress: f64,
    ) -> Option<Point<N>> {
        if self.eq.converged(&u, &f) {
            return Some(Point { u, f, j: pt.j, exact: false, m });
        }
        if m > progress * pt.m {
            return self.eval(u);
        }
        let du: [f64; N] = core::array::from_fn(|k| u[k] - pt.u[k]);
        // Scaled step dy = du / cs; J += (df - J du) (du / cs^2)^T / |dy|^2.
        let dy2: f64 = (0..N).map(|k| (du[k] / cs[k]) * (du[k] / cs[k])).sum();
        if !(dy2.is_finite() && dy2 > 0.0) {
            return self.eval(u);
        }
        let mut j = pt.j;
        for i in 0..N {
            let r = (f[i] - pt.f[i]) - (1..N).fold(j[i][0] * du[0], |acc, k| acc + j[i][k] * du[k]);
            for k in 0..N {
                j[i][k] += r * du[k] / (cs[k] * cs[k] * dy2);
            }
        }
        if all_finite(&j) { Some(Point { u, f, j, exact: false, m }) } else { self.eval(u) }
    }

    /// Row- and column-equilibrated Jacobian and residual: J~ = D J C, F~ = D F, and diag(C).
    fn scaled(&self, pt: &Point<N>) -> Option<(Mat<N>, [f64; N], [f64; N])> {
        let mut a = [[0.0; N]; N];
        for ((row, jrow), di) in a.iter_mut().zip(&pt.j).zip(&self.dr) {
            for (aik, jik) in row.iter_mut().zip(jrow) {
                *aik = jik * di;
            }
        }
        let mut cs = [0.0; N];
        for k in 0..N {
            let mx = (1..N).fold(a[0][k].abs(), |acc, i| acc.max(a[i][k].abs()));
            if mx.is_nan() || mx <= 0.0 || mx.is_infinite() {
                return None;
            }
            cs[k] = 1.0 / mx;
            for row in a.iter_mut() {
                row[k] *= cs[k];
            }
        }
        let r: [f64; N] = core::array::from_fn(|i| pt.f[i] * self.dr[i]);
        Some((a, r, cs))
    }

    /// `pt` moved by `alpha` times the scaled step `y` (unknowns `y C`).
    fn step_to(pt: &Point<N>, y: &[f64; N], cs: &[f64; N], alpha: f64) -> [f64; N] {
        core::array::from_fn(|k| pt.u[k] + alpha * y[k] * cs[k])
    }

    /// Damped Newton step on `pt`'s Jacobian; `None` when the direction is unusable or the line
    /// search stalls.
    fn newton_step(&mut self, pt: &Point<N>) -> Option<Point<N>> {
        let (a, r, cs) = self.scaled(pt)?;
        let y = solve_linear(a, r.map(|ri| -ri))?;
        let t = pt.u[N - 1];
        let dt = y[N - 1] * cs[N - 1];
        let mut alpha: f64 = 1.0;
        if dt < 0.0 && t + dt < MIN_DURATION_RATIO * t {
            alpha = alpha.min(DURATION_STEP_SHARE * t / -dt);
        }
        alpha = alpha.min(self.eq.step_limit(&core::array::from_fn(|k| y[k] * cs[k])));
        for _ in 0..=MAX_BACKTRACKS {
            let u = Self::step_to(pt, &y, &cs, alpha);
            if let Trial::Taken(q) = self.trial(pt, u, &cs, |m| m <= (1.0 - 2.0 * ARMIJO * alpha) * pt.m) {
                return q;
            }
            alpha *= 0.5;
        }
        None
    }

    /// Levenberg-Marquardt step from `pt` with damping `lambda` (updated in place).
    fn lm_step(&mut self, pt: &Point<N>, lambda: &mut f64) -> Option<Point<N>> {
        let (a, r, cs) = self.scaled(pt)?;
        // Normal equations (J~^T J~ + lambda I) y = -J~^T F~.
        let mut ata = [[0.0; N]; N];
        let mut g = [0.0; N];
        for i in 0..N {
            for k in 0..N {
                ata[i][k] = (1..N).fold(a[0][i] * a[0][k], |acc, r| acc + a[r][i] * a[r][k]);
            }
            g[i] = -(1..N).fold(a[0][i] * r[0], |acc, k| acc + a[k][i] * r[k]);
        }
        let damping = self.method.damping;
        for _ in 0..damping.max_tries {
            if *lambda > damping.max {
                break;
            }
            let mut m = ata;
            for (i, row) in m.iter_mut().enumerate() {
                row[i] += *lambda;
            }
            if let Some(y) = solve_linear(m, g) {
                let u = Self::step_to(pt, &y, &cs, 1.0);
                if u[N - 1] >= MIN_DURATION_RATIO * pt.u[N - 1]
                    && let Trial::Taken(q) = self.trial(pt, u, &cs, |m| m < pt.m * (1.0 - LM_MIN_DECREASE))
                {
                    *lambda = (*lambda * LM_DAMPING_SHRINK).max(damping.min);
                    return q;
                }
            }
            *lambda *= LM_DAMPING_GROWTH;
        }
        None
    }

    /// One start, on `near` for its first Jacobian where given (then not exact) and on its
    /// exact one otherwise. Ok((point, iterations)) or Err((iterations, best max-abs residual)).
    fn run(&mut self, start: [f64; N], near: Option<Mat<N>>) -> Result<(Point<N>, u32), (u32, f64)> {
        self.eq.begin_start(&start);
        let first = match near {
            Some(j) => self.eval_value(&start).map(|(f, m)| Point { u: start, f, j, exact: false, m }),
            None => self.eval(start),
        };
        let Some(mut pt) = first else {
            return Err((0, f64::INFINITY));
        };
        let mut lambda = self.method.damping.start;
        for it in 0..self.max_iterations {
            if self.eq.converged(&pt.u, &pt.f) {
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
                None if self.eq.converged_when_stalled(&pt.u, &pt.f) => return Ok((pt, it)),
                None => return Err((it + 1, max_abs(&pt.f))),
            }
        }
        if self.eq.converged(&pt.u, &pt.f) {
            Ok((pt, self.max_iterations))
        } else {
            Err((self.max_iterations, max_abs(&pt.f)))
        }
    }

    /// One start run alone (the bound of one start's work is tested on it).
    #[cfg(test)]
    pub fn run_start(&mut self, start: [f64; N]) -> Result<u32, (u32, f64)> {
        self.run(start, None).map(|(_, it)| it)
    }
}

#[cfg(test)]
mod tests;
