//! Globalised Newton solver of the three target equations (paper Eqs. 5, 16-18).
//!
//! Unknowns u = (L1, L3, t_go), residual F(u) = (x - x_f, v_x, v_y - v_y,f) at t_go.
//!
//! - Merit: m(u) = |D F(u)|^2 / 2 with D = diag(1/S_x, 1/S_v, 1/S_v), S_v a speed of the problem
//!   (|v_x0| + |v_y0 - v_y,f|) and S_x a length (|x0 - x_f| plus 100 m), so that the three
//!   equations weigh alike whatever the altitude and speed.
//! - Direction: the Newton step from the analytic Jacobian, solved by Gaussian elimination with
//!   partial pivoting (unrolled 3x3, rows kept in registers) after equilibrating rows (D) and
//!   columns (the columns differ by ~1e8: t_go^3 vs 1).
//! - Line search: backtracking (halving) with the Armijo test m(u + alpha d) <= (1 - 2e-4 alpha) m(u);
//!   alpha is first limited so that t_go shrinks at most 4x in one step (t_go stays > 0).
//! - Fallback: when the line search stalls (alpha < 2^-10), a Levenberg-Marquardt step
//!   (J~^T J~ + lambda I) y = -J~^T F~ in the equilibrated variables, lambda raised 10x until
//!   the merit decreases.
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

use core::cell::Cell;

use super::{FlatGuess, FlatGuidance, FlatProblem, FlatSolution};
use crate::error::GuidanceError;

/// Starts a solve may try: the warm start, the paper's guess (Eq. 19), two bang-bang guesses.
pub(super) const MAX_STARTS: u32 = 4;
/// Halvings of the line search before the Levenberg-Marquardt fallback.
const MAX_BACKTRACKS: u32 = 10;
/// Armijo constant.
const ARMIJO: f64 = 1e-4;
/// LM damping at the start of each start.
const LM_LAMBDA_START: f64 = 1e-3;
/// Smallest LM damping: a successful LM step divides the damping by 10, not below this.
const LM_LAMBDA_MIN: f64 = 1e-9;
/// Largest LM damping tried before a start is given up.
const LM_LAMBDA_MAX: f64 = 1e12;
/// Most dampings one Levenberg-Marquardt step tries (22): from the smallest damping the solver
/// can hold, `LM_LAMBDA_MIN`, up to `LM_LAMBDA_MAX` by factors of 10, counted in the same
/// floating-point arithmetic as the step's loop (multiplication by 10 is monotone, so no
/// larger starting damping tries more).
const LM_MAX_TRIES: u32 = lm_tries_from(LM_LAMBDA_MIN);
/// Most residual/Jacobian evaluations of one iteration: the line search, then the LM fallback.
pub(super) const EVALUATIONS_PER_ITERATION: u32 = MAX_BACKTRACKS + 1 + LM_MAX_TRIES;
/// Bisection steps of one bang-bang guess.
const BANG_BANG_BISECTIONS: u32 = 60;

/// Dampings the loop of [`Ctx::lm_step`] tries from `lambda` when every one fails.
const fn lm_tries_from(lambda: f64) -> u32 {
    let mut l = lambda;
    let mut n = 0;
    while l <= LM_LAMBDA_MAX {
        n += 1;
        l *= 10.0;
    }
    n
}

#[derive(Debug, Clone, Copy)]
struct Point {
    u: FlatGuess,
    f: [f64; 3],
    j: [[f64; 3]; 3],
    /// Merit |D F|^2 / 2.
    m: f64,
}

struct Ctx<'a> {
    p: &'a FlatProblem,
    /// Row scales (1/S_x, 1/S_v, 1/S_v).
    dr: [f64; 3],
    tol: f64,
    max_iterations: u32,
    /// Residual/Jacobian evaluations so far, every start included.
    evaluations: Cell<u32>,
}

impl Ctx<'_> {
    fn eval(&self, u: FlatGuess) -> Option<Point> {
        let finite = u.lambda1.is_finite() && u.lambda3.is_finite() && u.t_go.is_finite();
        if !finite || u.t_go <= 0.0 {
            return None;
        }
        self.evaluations.set(self.evaluations.get().saturating_add(1));
        let (f, j) = self.p.residuals_and_jacobian(&u);
        let m = 0.5 * f.iter().zip(&self.dr).map(|(fi, di)| (fi * di) * (fi * di)).sum::<f64>();
        let ok = m.is_finite() && j.iter().all(|row| row.iter().all(|v| v.is_finite()));
        ok.then_some(Point { u, f, j, m })
    }

    /// Convergence test: every residual within `tolerance`, or within `ulps` rounding floors
    /// ([`FlatProblem::rounding_floor`]) when rounding alone exceeds the tolerance.
    fn within(&self, pt: &Point, ulps: f64) -> bool {
        let (floor_x, floor_v) = self.p.rounding_floor(pt.u.t_go);
        let tol_x = self.tol.max(ulps * floor_x);
        let tol_v = self.tol.max(ulps * floor_v);
        pt.f[0].abs() <= tol_x && pt.f[1].abs() <= tol_v && pt.f[2].abs() <= tol_v
    }

    /// Converged: within the tolerance, or within 4 ulps of the residual's terms.
    fn converged(&self, pt: &Point) -> bool {
        self.within(pt, 4.0)
    }

    /// Stalled at the rounding floor: no step can improve the merit any more, and the residual
    /// is within 64 ulps of its terms (accepted as converged).
    fn at_rounding_floor(&self, pt: &Point) -> bool {
        self.within(pt, 64.0)
    }

    /// Row- and column-equilibrated Jacobian and residual: J~ = D J C, F~ = D F, and diag(C).
    fn scaled(&self, pt: &Point) -> Option<(M3, [f64; 3], [f64; 3])> {
        let mut a = [[0.0; 3]; 3];
        for ((row, jrow), di) in a.iter_mut().zip(&pt.j).zip(&self.dr) {
            for (aik, jik) in row.iter_mut().zip(jrow) {
                *aik = jik * di;
            }
        }
        let mut cs = [0.0; 3];
        for k in 0..3 {
            let mx = a[0][k].abs().max(a[1][k].abs()).max(a[2][k].abs());
            if mx.is_nan() || mx <= 0.0 || mx.is_infinite() {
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

    fn step_to(pt: &Point, y: &[f64; 3], cs: &[f64; 3], alpha: f64) -> FlatGuess {
        FlatGuess {
            lambda1: pt.u.lambda1 + alpha * y[0] * cs[0],
            lambda3: pt.u.lambda3 + alpha * y[1] * cs[1],
            t_go: pt.u.t_go + alpha * y[2] * cs[2],
        }
    }

    /// Damped Newton step; `None` when the direction is unusable or the line search stalls.
    fn newton_step(&self, pt: &Point) -> Option<Point> {
        let (a, r, cs) = self.scaled(pt)?;
        let y = solve3(a, [-r[0], -r[1], -r[2]])?;
        let dt = y[2] * cs[2];
        let mut alpha: f64 = 1.0;
        if dt < 0.0 && pt.u.t_go + dt < 0.25 * pt.u.t_go {
            alpha = 0.75 * pt.u.t_go / -dt;
        }
        for _ in 0..=MAX_BACKTRACKS {
            if let Some(q) = self.eval(Self::step_to(pt, &y, &cs, alpha))
                && q.m <= (1.0 - 2.0 * ARMIJO * alpha) * pt.m
            {
                return Some(q);
            }
            alpha *= 0.5;
        }
        None
    }

    /// Levenberg-Marquardt step with damping `lambda` (updated in place).
    fn lm_step(&self, pt: &Point, lambda: &mut f64) -> Option<Point> {
        let (a, r, cs) = self.scaled(pt)?;
        // Normal equations (J~^T J~ + lambda I) y = -J~^T F~.
        let mut ata = [[0.0; 3]; 3];
        let mut g = [0.0; 3];
        for i in 0..3 {
            for k in 0..3 {
                ata[i][k] = a[0][i] * a[0][k] + a[1][i] * a[1][k] + a[2][i] * a[2][k];
            }
            g[i] = -(a[0][i] * r[0] + a[1][i] * r[1] + a[2][i] * r[2]);
        }
        while *lambda <= LM_LAMBDA_MAX {
            let mut m = ata;
            for (i, row) in m.iter_mut().enumerate() {
                row[i] += *lambda;
            }
            if let Some(y) = solve3(m, g) {
                let u = Self::step_to(pt, &y, &cs, 1.0);
                if u.t_go >= 0.25 * pt.u.t_go
                    && let Some(q) = self.eval(u)
                    && q.m < pt.m * (1.0 - 1e-9)
                {
                    *lambda = (*lambda * 0.1).max(LM_LAMBDA_MIN);
                    return Some(q);
                }
            }
            *lambda *= 10.0;
        }
        None
    }

    /// One start. Ok((point, iterations)) or Err((iterations, best max-abs residual)).
    fn run(&self, start: FlatGuess) -> Result<(Point, u32), (u32, f64)> {
        let Some(mut pt) = self.eval(start) else {
            return Err((0, f64::INFINITY));
        };
        let mut lambda = LM_LAMBDA_START;
        for it in 0..self.max_iterations {
            if self.converged(&pt) {
                return Ok((pt, it));
            }
            let next = self.newton_step(&pt).or_else(|| self.lm_step(&pt, &mut lambda));
            match next {
                Some(q) => pt = q,
                None if self.at_rounding_floor(&pt) => return Ok((pt, it)),
                None => return Err((it + 1, max_abs(&pt.f))),
            }
        }
        if self.converged(&pt) {
            Ok((pt, self.max_iterations))
        } else {
            Err((self.max_iterations, max_abs(&pt.f)))
        }
    }
}

type M3 = [[f64; 3]; 3];

/// Solves the 3x3 system `a y = b` by Gaussian elimination with partial pivoting; `None` when
/// singular or not finite.
fn solve3(a: M3, b: [f64; 3]) -> Option<[f64; 3]> {
    use core::mem::swap;
    // Unrolled, rows held in locals (no indexed row swaps through memory).
    let [mut r0, mut r1, mut r2] = a;
    let [mut b0, mut b1, mut b2] = b;
    if r1[0].abs() > r0[0].abs() {
        swap(&mut r0, &mut r1);
        swap(&mut b0, &mut b1);
    }
    if r2[0].abs() > r0[0].abs() {
        swap(&mut r0, &mut r2);
        swap(&mut b0, &mut b2);
    }
    let i0 = 1.0 / r0[0];
    let f1 = r1[0] * i0;
    let f2 = r2[0] * i0;
    r1[1] -= f1 * r0[1];
    r1[2] -= f1 * r0[2];
    b1 -= f1 * b0;
    r2[1] -= f2 * r0[1];
    r2[2] -= f2 * r0[2];
    b2 -= f2 * b0;
    if r2[1].abs() > r1[1].abs() {
        swap(&mut r1, &mut r2);
        swap(&mut b1, &mut b2);
    }
    let i1 = 1.0 / r1[1];
    let f = r2[1] * i1;
    r2[2] -= f * r1[2];
    b2 -= f * b1;
    let y2 = b2 / r2[2];
    let y1 = (b1 - r1[2] * y2) * i1;
    let y0 = (b0 - r0[1] * y1 - r0[2] * y2) * i0;
    let y = [y0, y1, y2];
    // A zero pivot (singular matrix) or non-finite input shows up as a non-finite result.
    y.iter().all(|v| v.is_finite()).then_some(y)
}

fn max_abs(f: &[f64; 3]) -> f64 {
    f[0].abs().max(f[1].abs()).max(f[2].abs())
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
    guess: Option<FlatGuess>,
) -> Result<FlatSolution, GuidanceError> {
    let sv = (p.vx0.abs() + (p.vy0 - p.vy_f).abs()).max(1.0);
    let sx = (p.x0 - p.x_f).abs() + 100.0;
    let ctx = Ctx {
        p,
        dr: [1.0 / sx, 1.0 / sv, 1.0 / sv],
        tol: g.settings.tolerance,
        max_iterations: g.settings.max_iterations,
        evaluations: Cell::new(0),
    };
    let mut total = 0u32;
    let mut best = f64::INFINITY;
    let mut any_start = false;
    // Starts, computed lazily: warm start, paper's guess (Eq. 19), then the fallbacks.
    for idx in 0..MAX_STARTS {
        let start = match idx {
            0 => guess,
            1 => g.paper_guess(p),
            2 => bang_bang_guess(p, 1.0),
            _ => bang_bang_guess(p, 1.6),
        };
        let Some(start) = start else { continue };
        any_start = true;
        match ctx.run(start) {
            Ok((pt, it)) => {
                return Ok(FlatSolution {
                    lambda1: pt.u.lambda1,
                    lambda3: pt.u.lambda3,
                    t_go: pt.u.t_go,
                    iterations: total + it,
                    evaluations: ctx.evaluations.get(),
                    residual: max_abs(&pt.f),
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
        return Err(GuidanceError::Diverged {
            reason: "no usable first guess: v_y0 <= v_y,f cannot be reached (the thrust of Eq. 15 always opposes v_y)",
        });
    }
    Err(GuidanceError::NoConvergence {
        iterations: total,
        evaluations: ctx.evaluations.get(),
        residual: best,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lm_tries_count_the_dampings_of_the_loop() {
        // 1e-9, 1e-8, ..., 1e12: 22 dampings, in the arithmetic of the loop.
        assert_eq!(LM_MAX_TRIES, 22);
        assert_eq!(lm_tries_from(LM_LAMBDA_START), 16);
        assert_eq!(EVALUATIONS_PER_ITERATION, 33);
        // A damping just above the smallest one tries no more.
        assert!(lm_tries_from(LM_LAMBDA_MIN * (1.0 + f64::EPSILON)) <= LM_MAX_TRIES);
    }

    /// A start at a point where no step lowers the merit (the unreachable v_y0 < v_y,f has no
    /// solution; its merit has a floor) spends at most the bound of one start.
    #[test]
    fn one_failing_start_stays_within_its_bound() {
        let p = FlatProblem::new(1_752_400.0, 0.0, 1.0, 1.6, 3.7, 1_737_450.0, 4.6).unwrap();
        let g = FlatGuidance::default();
        let ctx = Ctx {
            p: &p,
            dr: [1.0 / 15_050.0, 1.0, 1.0],
            tol: g.settings.tolerance,
            max_iterations: g.settings.max_iterations,
            evaluations: Cell::new(0),
        };
        let start = FlatGuess { lambda1: 1e-3, lambda3: 0.0, t_go: 100.0 };
        assert!(ctx.run(start).is_err());
        let per_start = 1 + g.settings.max_iterations * EVALUATIONS_PER_ITERATION;
        assert!(ctx.evaluations.get() >= 1 && ctx.evaluations.get() <= per_start);
    }
}
