//! The true minimum time to a site (model §13): the problem of model §12 with the hover point's
//! central angle fixed, xi(t_f) = xi_f + xi_rate t_f (the site turning with the Moon).
//!
//! xi is cyclic, so its costate lambda_xi is a constant unknown; H gains lambda_xi v_t / r, so
//! lambda_r' gains + lambda_xi v_t / r^2 and lambda_vt' gains - lambda_xi / r
//! (`shooting::derivative_xi`; the propagation is the free-range one, `shooting::propagate`, with
//! lambda_xi given). Four unknowns (the angle of lambda_v(0), lambda_r(0), lambda_xi,
//! t_f), four targets (r, v_r, v_t at the hover point, and xi, its residual measured along the
//! hover radius in m), solved by the globalised Newton method of both laws with the free-range
//! law's Jacobian updates (dual arithmetic with four tangents, Broyden between exact ones).
//!
//! Starts, each one Newton solve: the warm start; the free-range optimum of the same start with
//! lambda_xi = 0 ([`OptimalGuidance::solve`]); then the Newton homotopy
//! F(u) - (1 - k / K) F(u_0) from it, k = 1 .. [`HOMOTOPY_STEPS`], each step warm from the last.
//! The solution is an [`OptimalSolution`] with its `lambda_xi`, so the flight computer flies it
//! as it flies the free-range one.

use super::dual::{Dual, Num};
use super::shooting::{initial_state, propagate, usable_end};
use super::solver::METHOD;
use super::{OptimalGuidance, OptimalProblem, OptimalSolution};
use crate::error::{GncError, GuidanceError};
use crate::numerics::newton::{self, Equations, Mat, Method};
use core::cell::Cell;

/// Steps of the homotopy from the free-range optimum, the last start.
pub const HOMOTOPY_STEPS: u32 = 4;
/// Largest change of the direction angle of lambda_v(0) in one step, rad.
const MAX_ANGLE_STEP: f64 = 0.5;
/// One Newton solve from one start.
const ONE_START: Method = Method { max_starts: 1, ..METHOD };

/// The site as the optimal law targets it: the hover point's central angle at arrival,
/// xi(t_f) - xi(0) = `xi_f + xi_rate t_f`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalSite {
    /// Central angle of the site's hover point from the start's xi, at t = 0 of the problem, rad.
    pub xi_f: f64,
    /// Rate at which the site turns, rad/s (omega_M for a site on the rotating Moon; 0: fixed).
    pub xi_rate: f64,
}

/// A minimum-time problem to a site.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalSiteProblem {
    /// The free-range problem (initial state, vehicle, Moon, hover target, tilt limit).
    pub problem: OptimalProblem,
    /// The site.
    pub site: OptimalSite,
}

/// The unknowns of the site problem.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalSiteGuess {
    /// Direction angle of lambda_v(0) from r_hat towards t_hat, rad.
    pub angle: f64,
    /// lambda_r(0), 1/s.
    pub lambda_r0: f64,
    /// lambda_xi (constant), 1 (for |lambda_v(0)| = 1).
    pub lambda_xi: f64,
    /// Time to go t_f, s.
    pub t_f: f64,
}

impl OptimalSiteGuess {
    /// Checks the guess; errors name `guess.angle`, `guess.lambda_r0`, `guess.lambda_xi`
    /// (finite) and `guess.t_f` (finite and > 0).
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::finite("guess.angle", self.angle)?;
        GncError::finite("guess.lambda_r0", self.lambda_r0)?;
        GncError::finite("guess.lambda_xi", self.lambda_xi)?;
        GncError::positive("guess.t_f", self.t_f)?;
        Ok(())
    }
}

impl OptimalSiteProblem {
    /// Checks the fields: those of [`OptimalProblem::validate`], `site.xi_f` and `site.xi_rate`
    /// finite.
    pub fn validate(&self) -> Result<(), GncError> {
        self.problem.validate()?;
        GncError::finite("site.xi_f", self.site.xi_f)?;
        GncError::finite("site.xi_rate", self.site.xi_rate)?;
        Ok(())
    }

    /// Residuals `(r - r_f, v_r, v_t - v_t,f, r_f (xi - xi_f - xi_rate t_f))` (m, m/s, m/s, m) of
    /// the shooting from `g` with `steps` RK4 steps, and their exact Jacobian (columns: angle,
    /// lambda_r0, lambda_xi, t_f). `None` where the integration is not finite or the mass runs
    /// out.
    pub fn residuals_and_jacobian(
        &self,
        g: &OptimalSiteGuess,
        steps: u32,
    ) -> Option<([f64; 4], [[f64; 4]; 4])> {
        self.shoot_dual(g, self.problem.grid(g.t_f, steps))
    }

    /// [`OptimalSiteProblem::residuals_and_jacobian`] without the Jacobian.
    pub fn residuals(&self, g: &OptimalSiteGuess, steps: u32) -> Option<[f64; 4]> {
        self.shoot_value(g, self.problem.grid(g.t_f, steps))
    }

    fn shoot_dual(&self, g: &OptimalSiteGuess, grid: (u32, u32, f64)) -> Option<([f64; 4], Mat<4>)> {
        let p = &self.problem;
        if !p.shootable(&[g.angle, g.lambda_r0, g.lambda_xi, g.t_f], grid) {
            return None;
        }
        type D = Dual<4>;
        let (s, c) = libm::sincos(g.angle);
        let lambda_v = (Dual { v: c, d: [-s, 0.0, 0.0, 0.0] }, Dual { v: s, d: [c, 0.0, 0.0, 0.0] });
        let y0 = initial_state(p, D::var(g.lambda_r0, 1), lambda_v);
        let tf = D::var(g.t_f, 3);
        let y = propagate(p, y0, tf, grid, Some(D::var(g.lambda_xi, 2)));
        let target = tf.scale(self.site.xi_rate) + D::cst(self.site.xi_f);
        let dxi = (y[7] - target).scale(p.r_f);
        let f = [y[0].v - p.r_f, y[1].v, y[2].v - p.v_t_f, dxi.v];
        let j = [y[0].d, y[1].d, y[2].d, dxi.d];
        usable_end(&f, Some(&j), y[3].v).then_some((f, j))
    }

    fn shoot_value(&self, g: &OptimalSiteGuess, grid: (u32, u32, f64)) -> Option<[f64; 4]> {
        let p = &self.problem;
        if !p.shootable(&[g.angle, g.lambda_r0, g.lambda_xi, g.t_f], grid) {
            return None;
        }
        let (s, c) = libm::sincos(g.angle);
        let y0 = initial_state(p, g.lambda_r0, (c, s));
        let y = propagate(p, y0, g.t_f, grid, Some(g.lambda_xi));
        let dxi = (y[7] - (self.site.xi_f + self.site.xi_rate * g.t_f)) * p.r_f;
        let f = [y[0] - p.r_f, y[1], y[2] - p.v_t_f, dxi];
        usable_end(&f, None, y[3]).then_some(f)
    }
}

/// The four target residuals, less the homotopy's `offset`.
struct SiteShooting<'a> {
    p: &'a OptimalSiteProblem,
    steps: u32,
    grid: (u32, u32, f64),
    tol: f64,
    offset: [f64; 4],
    /// The evaluated point of least max-abs residual without an offset (a solve that stalls
    /// there is still usable, [`USABLE_RESIDUAL`]).
    best: Cell<Option<([f64; 4], f64)>>,
}

/// Largest max-abs residual (m and m/s at the hover point) of a site solve that stalls short of
/// the tolerance and is still flown. The fixed-downrange problem grows ill-conditioned as the
/// time to go shrinks (a primer that barely turns leaves the site constraint nearly singular):
/// Newton's method then stalls at centimetres to decimetres. Such an arc is re-solved 5 s later
/// and its last `horizon` seconds are never flown (the free-range finish replaces them).
pub const USABLE_RESIDUAL: f64 = 1.0;

impl SiteShooting<'_> {
    fn note(&self, u: &[f64; 4], f: &[f64; 4]) {
        if self.offset != [0.0; 4] {
            return;
        }
        let r = newton::max_abs(f);
        if r.is_finite() && self.best.get().is_none_or(|(_, b)| r < b) {
            self.best.set(Some((*u, r)));
        }
    }
}

fn guess(u: &[f64; 4]) -> OptimalSiteGuess {
    OptimalSiteGuess { angle: u[0], lambda_r0: u[1], lambda_xi: u[2], t_f: u[3] }
}

impl Equations<4> for SiteShooting<'_> {
    fn row_scales(&self) -> [f64; 4] {
        let p = &self.p.problem;
        let [sx, sv, _] = newton::target_scales(p.r0 - p.r_f, p.v_r0, p.v_t0 - p.v_t_f);
        [sx, sv, sv, sx]
    }

    fn begin_start(&mut self, start: &[f64; 4]) {
        self.grid = self.p.problem.grid(start[3], self.steps);
    }

    fn residuals_and_jacobian(&self, u: &[f64; 4]) -> Option<([f64; 4], Mat<4>)> {
        let (mut f, j) = self.p.shoot_dual(&guess(u), self.grid)?;
        self.note(u, &f);
        for (fi, oi) in f.iter_mut().zip(&self.offset) {
            *fi -= oi;
        }
        Some((f, j))
    }

    fn residuals(&self, u: &[f64; 4]) -> Option<[f64; 4]> {
        let mut f = self.p.shoot_value(&guess(u), self.grid)?;
        self.note(u, &f);
        for (fi, oi) in f.iter_mut().zip(&self.offset) {
            *fi -= oi;
        }
        Some(f)
    }

    fn step_limit(&self, d: &[f64; 4]) -> f64 {
        let da = d[0].abs();
        if da > MAX_ANGLE_STEP { MAX_ANGLE_STEP / da } else { 1.0 }
    }

    fn converged(&self, _u: &[f64; 4], f: &[f64; 4]) -> bool {
        newton::max_abs(f) <= self.tol
    }
}

impl OptimalGuidance {
    /// Solves the minimum-time problem to a site (model §13) from `guess` (warm start, with
    /// `warm_steps`) or, when `None` or when it fails, from the free-range optimum of the same
    /// start, then by homotopy from it. The solution carries its `lambda_xi`.
    ///
    /// Worst case: `(2 + HOMOTOPY_STEPS)` Newton solves of at most
    /// `1 + 40 max_iterations` shootings each ([`OptimalGuidance::site_max_evaluations`]), plus
    /// one free-range solve ([`super::OptimalSettings::max_evaluations`]).
    ///
    /// Errors as [`OptimalGuidance::solve`], naming `site.*` and `guess.lambda_xi` too.
    pub fn solve_site(
        &self,
        p: &OptimalSiteProblem,
        guess_in: Option<OptimalSiteGuess>,
    ) -> Result<OptimalSolution, GuidanceError> {
        p.validate()?;
        self.settings.validate()?;
        if let Some(g) = &guess_in {
            g.validate()?;
        }
        let steps = if guess_in.is_some() { self.settings.warm_steps } else { self.settings.steps };
        let mut eq = SiteShooting {
            p,
            steps,
            grid: (steps, 0, 0.0),
            tol: self.settings.tolerance,
            offset: [0.0; 4],
            best: Cell::new(None),
        };
        let (mut iterations, mut evaluations, mut best) = (0u32, 0u32, f64::INFINITY);
        let mut run = |eq: &mut SiteShooting<'_>, g: OptimalSiteGuess| {
            let u0 = [g.angle, g.lambda_r0, g.lambda_xi, g.t_f];
            match newton::solve(eq, &ONE_START, self.settings.max_iterations, |i| (i == 0).then_some(u0)) {
                Ok(c) => {
                    iterations = iterations.saturating_add(c.iterations);
                    evaluations = evaluations.saturating_add(c.evaluations);
                    Some((c.u, c.residual))
                }
                Err(newton::Failure::NoConvergence { iterations: i, evaluations: e, residual }) => {
                    iterations = iterations.saturating_add(i);
                    evaluations = evaluations.saturating_add(e);
                    best = best.min(residual);
                    None
                }
                Err(newton::Failure::NoStart) => None,
            }
        };
        let mut found = guess_in.and_then(|g| run(&mut eq, g));
        // A warm solve that stalls within the usable residual is flown (a cold start from the
        // free-range optimum would meet the same ill-conditioning, at ten times the work).
        if found.is_none()
            && guess_in.is_some()
            && let Some((u, r)) = eq.best.get()
            && r <= USABLE_RESIDUAL
        {
            found = Some((u, r));
        }
        if found.is_none() {
            let free = self.solve(&p.problem, None).map_err(|e| match e {
                GuidanceError::InvalidInput(e) => GuidanceError::InvalidInput(e),
                _ => GuidanceError::Diverged {
                    reason: "no usable first guess: the free-range optimum of the same start",
                },
            })?;
            let start = OptimalSiteGuess {
                angle: free.angle,
                lambda_r0: free.lambda_r0,
                lambda_xi: 0.0,
                t_f: free.t_f,
            };
            found = run(&mut eq, start);
            if found.is_none()
                && let Some(f0) = p.residuals(&start, steps)
            {
                let mut u = start;
                for k in 1..=HOMOTOPY_STEPS {
                    let share = 1.0 - f64::from(k) / f64::from(HOMOTOPY_STEPS);
                    eq.offset = f0.map(|fi| fi * share);
                    match run(&mut eq, u) {
                        Some((next, res)) => {
                            u = guess(&next);
                            if k == HOMOTOPY_STEPS {
                                found = Some((next, res));
                            }
                        }
                        None => break,
                    }
                }
            }
        }
        match found {
            Some((u, residual)) => Ok(OptimalSolution {
                problem: p.problem,
                angle: libm::remainder(u[0], core::f64::consts::TAU),
                lambda_r0: u[1],
                t_f: u[3],
                lambda_xi: u[2],
                steps,
                window_steps: eq.grid.1,
                iterations,
                evaluations,
                residual,
            }),
            None => Err(GuidanceError::NoConvergence { iterations, evaluations, residual: best }),
        }
    }

    /// The most shootings of the Newton solves of one [`OptimalGuidance::solve_site`]:
    /// `(2 + HOMOTOPY_STEPS) (1 + 40 max_iterations)`.
    pub const fn site_max_evaluations(&self) -> u64 {
        (2 + HOMOTOPY_STEPS as u64) * ONE_START.max_evaluations(self.settings.max_iterations)
    }
}

impl OptimalSolution {
    /// The unknowns of this solution as a guess for the site problem.
    pub fn site_guess(&self) -> OptimalSiteGuess {
        OptimalSiteGuess {
            angle: self.angle,
            lambda_r0: self.lambda_r0,
            lambda_xi: self.lambda_xi,
            t_f: self.t_f,
        }
    }

    /// The warm start of the site problem `elapsed` seconds later (principle of optimality): the
    /// extremal propagated to `elapsed`, costates (lambda_xi included) rescaled to |lambda_v| = 1,
    /// t_f - elapsed.
    pub fn shifted_site(&self, elapsed: f64) -> OptimalSiteGuess {
        let s = self.state(elapsed);
        let n = libm::hypot(s.lambda_vr, s.lambda_vt);
        OptimalSiteGuess {
            angle: libm::atan2(s.lambda_vt, s.lambda_vr),
            lambda_r0: s.lambda_r / n,
            lambda_xi: self.lambda_xi / n,
            t_f: self.t_f - elapsed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guidance::phase_a::optimal::fixtures::nominal;
    use crate::guidance::phase_a::optimal::{OptimalSettings, TiltLimit};

    fn vectors() -> serde_json::Value {
        serde_json::from_str(include_str!("../../../../../../tests/data/optimal_site.json")).unwrap()
    }

    fn case(c: &serde_json::Value) -> OptimalSiteProblem {
        let i = &c["initial"];
        let f = |k: &str| i[k].as_f64().unwrap();
        OptimalSiteProblem {
            problem: OptimalProblem {
                r0: f("r"),
                v_r0: f("v_r"),
                v_t0: f("v_t"),
                m0: f("mass"),
                ..nominal()
            },
            site: OptimalSite { xi_f: c["site_xi_f"].as_f64().unwrap(), xi_rate: 0.0 },
        }
    }

    /// The shared vectors (model §13; indirect shooting with DOP853 at rtol 1e-11): t_f of the
    /// site problem within 1 us with 64 RK4 steps (measured 4.6e-8 s and 1.0e-7 s; RK4's error on
    /// t_f at 64 steps is below 1e-7 s, model §12), and the free-range t_f and xi_f of the same
    /// starts. The free-range xi_f differs from the vectors' by the same 6.35 cm (3.65e-8 rad) in
    /// both cases and at 64 to 256 steps, a constant of the vectors' integration; the sites are
    /// placed relative to it (2 km and 5 km beyond), and the site's t_f is unaffected.
    #[test]
    fn shared_vectors() {
        let gd = OptimalGuidance::new(OptimalSettings {
            steps: 64,
            tolerance: 1e-7,
            ..OptimalSettings::default()
        });
        for c in vectors()["cases"].as_array().unwrap() {
            let p = case(c);
            assert_eq!(p.problem.tilt_limit, TiltLimit::NONE);
            let free = gd.solve(&p.problem, None).unwrap();
            let want = c["free_t_f"].as_f64().unwrap();
            assert!((free.t_f - want).abs() < 1e-5, "free {} vs {want}", free.t_f);
            let xi_end = free.state(free.t_f).dxi;
            let xi_want = c["free_xi_f"].as_f64().unwrap();
            std::println!("free xi_f {xi_end} vs {xi_want}: {:.4} m", (xi_end - xi_want) * p.problem.r_f);
            assert!((xi_end - xi_want).abs() * p.problem.r_f < 0.1, "{xi_end}");
            let s = gd.solve_site(&p, None).unwrap();
            let want = c["site_t_f"].as_f64().unwrap();
            std::println!("site t_f {} vs {want}: {:.2e} s", s.t_f, s.t_f - want);
            assert!((s.t_f - want).abs() < 1e-6, "site {} vs {want}", s.t_f);
            assert!(s.lambda_xi != 0.0);
            let end = s.state(s.t_f);
            assert!((end.dxi - p.site.xi_f).abs() * p.problem.r_f < 1e-6, "{}", end.dxi);
            assert!((end.r - p.problem.r_f).abs() < 1e-6 && end.v_r.abs() < 1e-6);
        }
    }

    /// The site turning with the Moon: the arrival's xi is xi_f + omega_M t_f, and the warm
    /// solve 5 s later along the extremal converges to the rest of it.
    #[test]
    fn turning_site_and_warm_start() {
        let gd = OptimalGuidance::default();
        let base = nominal();
        let p = OptimalSiteProblem {
            problem: base,
            site: OptimalSite { xi_f: 0.18846652 + 2000.0 / 1_737_450.0, xi_rate: 2.6617e-6 },
        };
        let s = gd.solve_site(&p, None).unwrap();
        let end = s.state(s.t_f);
        assert!((end.dxi - (p.site.xi_f + p.site.xi_rate * s.t_f)).abs() * base.r_f < 1e-5);
        let st = s.state(5.0);
        let later = OptimalSiteProblem {
            problem: OptimalProblem { r0: st.r, v_r0: st.v_r, v_t0: st.v_t, m0: st.m, ..base },
            site: OptimalSite { xi_f: p.site.xi_f - st.dxi + p.site.xi_rate * 5.0, xi_rate: p.site.xi_rate },
        };
        let w = gd.solve_site(&later, Some(s.shifted_site(5.0))).unwrap();
        assert!((w.t_f - (s.t_f - 5.0)).abs() < 1e-3, "{} vs {}", w.t_f, s.t_f - 5.0);
        assert!(w.iterations <= 3, "{}", w.iterations);
        assert!(u64::from(w.evaluations) <= gd.site_max_evaluations());
    }

    #[test]
    fn jacobian_matches_central_differences() {
        let p =
            OptimalSiteProblem { problem: nominal(), site: OptimalSite { xi_f: 0.19, xi_rate: 2.6617e-6 } };
        let g = OptimalSiteGuess { angle: 1.5, lambda_r0: 0.0021, lambda_xi: 0.3, t_f: 358.0 };
        let (_, j) = p.residuals_and_jacobian(&g, 32).unwrap();
        let hs = [1e-6, 1e-8, 1e-3, 1e-4];
        for k in 0..4 {
            let mut up = [g.angle, g.lambda_r0, g.lambda_xi, g.t_f];
            let mut um = up;
            up[k] += hs[k];
            um[k] -= hs[k];
            let fp = p.residuals(&guess(&up), 32).unwrap();
            let fm = p.residuals(&guess(&um), 32).unwrap();
            for i in 0..4 {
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
    fn errors_name_the_field() {
        let gd = OptimalGuidance::default();
        let p = OptimalSiteProblem { problem: nominal(), site: OptimalSite { xi_f: f64::NAN, xi_rate: 0.0 } };
        assert!(matches!(
            gd.solve_site(&p, None),
            Err(GuidanceError::InvalidInput(GncError { name: "site.xi_f", .. }))
        ));
        let p = OptimalSiteProblem { site: OptimalSite { xi_f: 0.19, xi_rate: 0.0 }, ..p };
        let g = OptimalSiteGuess { angle: 1.0, lambda_r0: 0.0, lambda_xi: f64::INFINITY, t_f: 300.0 };
        assert!(matches!(
            gd.solve_site(&p, Some(g)),
            Err(GuidanceError::InvalidInput(GncError { name: "guess.lambda_xi", .. }))
        ));
    }
}
