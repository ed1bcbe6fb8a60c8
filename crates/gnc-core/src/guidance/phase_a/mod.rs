//! Phase (a), from periselenium (or the ignition) to the hover point (model §3.1), behind one
//! type: the law that flies is chosen by configuration (`[phase_a] guidance`), and the flight
//! computer sees only [`PhaseAGuidance`] and [`PhaseASolution`].
//!
//! - [`flat`]: the paper's locally-flat minimum-time law with closed-form costates (paper
//!   Eqs. 3-20), the first variant and the default;
//! - [`flat_site`]: the flat law to a fixed final downrange, a landing site (model §13);
//! - [`optimal`]: the true minimum-time law of a point mass by indirect shooting (model §12),
//!   free range or to a site: the second variant, and the reference of the optimality gap.
//!
//! A new law is a new variant here and a module beside `flat`.

pub mod flat;
pub mod flat_site;
pub mod optimal;

use crate::constants::scenario;
use crate::error::{GncError, GuidanceError};
use crate::guidance::coast::raise::RaiseSolution;
use crate::guidance::phase_a::flat::{
    FlatGuess, FlatGuidance, FlatProblem, FlatSolution, FlatSolverSettings, mean_thrust_acceleration,
};
use crate::guidance::phase_a::flat_site::{
    FlatSiteGuess, FlatSiteGuidance, FlatSiteProblem, FlatSiteSolution,
};
use crate::guidance::phase_a::optimal::{
    OptimalGuess, OptimalGuidance, OptimalProblem, OptimalSettings, OptimalSite, OptimalSiteProblem,
    OptimalSolution, TiltLimit,
};
use crate::measurement::DescentMeasurement;
use crate::numerics::math::AttitudeCommand;

/// Equal intervals of the fixed-downrange flat arc at whose `DIVE_NODES - 1` inner ends the dive
/// check evaluates an arc its bound does not clear ([`PhaseAGuidance::site_arc_dip`]): the
/// arcs that dive pass hundreds of metres below the hover point, over tens of seconds of a
/// phase (a) of minutes.
pub const DIVE_NODES: u32 = 8;

/// What [`PhaseAGuidance::flat_site_handover`] predicts at a flat site arc's handover to its
/// free-range finish.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatHandover {
    /// The site arc's thrust direction there, (sin theta, cos theta) in the flat frame.
    pub arc: (f64, f64),
    /// The finish's first thrust direction, in the same frame; `None` where the free-range
    /// problem has no solution from the handover state (a finish that cannot start: its
    /// horizontal speed there already spent, for instance).
    pub finish: Option<(f64, f64)>,
    /// The finish's unknowns: the next sample's warm start.
    pub guess: Option<FlatGuess>,
}

/// Which law guides phase (a).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum GuidanceLaw {
    /// The paper's locally-flat near-optimal guidance (Eqs. 3-20).
    #[default]
    Flat,
    /// The true minimum-time law (model §12): the point-mass problem with J2 and mass depletion
    /// re-solved by shooting at every sample, the flat law its fallback.
    Optimal,
}

/// Phase (a) as configured: the `[phase_a]` section of a configuration. The fields every law
/// shares, the law, and each law's own settings in a sub-section (`[phase_a.flat]`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PhaseAParams {
    /// Altitude of the hover point that ends phase (a), H_int, m (50).
    pub hover_altitude: f64,
    /// Guidance sampling interval dt_a, s (5).
    pub dt: f64,
    /// The law that flies phase (a) (`"flat"`).
    pub guidance: GuidanceLaw,
    /// Settings of the flat law.
    pub flat: FlatSolverSettings,
    /// Settings of the optimal law (`[phase_a.optimal]`).
    pub optimal: OptimalSettings,
}

impl Default for PhaseAParams {
    /// The paper's phase (a): hover at 50 m, a solve every 5 s, the flat law.
    fn default() -> Self {
        PhaseAParams {
            hover_altitude: scenario::HOVER_ALTITUDE,
            dt: 5.0,
            guidance: GuidanceLaw::Flat,
            flat: FlatSolverSettings::default(),
            optimal: OptimalSettings::default(),
        }
    }
}

impl PhaseAParams {
    /// Reports every parameter out of its bound, naming the field (`flat.` for the flat law's):
    /// `hover_altitude > 0`, `dt > 0`, [`FlatSolverSettings::check`] and
    /// [`OptimalSettings::check`] (`optimal.` for the optimal law's).
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_positive(report, "hover_altitude", self.hover_altitude);
        GncError::check_positive(report, "dt", self.dt);
        self.flat.check(&mut |e| report(GncError { name: flat_field(e.name), ..e }));
        self.optimal.check(&mut |e| report(GncError { name: optimal_field(e.name), ..e }));
    }

    /// The first violation [`PhaseAParams::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }
}

/// `flat.<name>` for the fields of [`FlatSolverSettings`] (static names, no allocation).
fn flat_field(name: &'static str) -> &'static str {
    match name {
        "theta0_guess_deg" => "flat.theta0_guess_deg",
        "thetaf_guess_deg" => "flat.thetaf_guess_deg",
        "tolerance" => "flat.tolerance",
        "max_iterations" => "flat.max_iterations",
        other => other,
    }
}

/// `optimal.<name>` for the fields of [`OptimalSettings`].
fn optimal_field(name: &'static str) -> &'static str {
    match name {
        "steps" => "optimal.steps",
        "warm_steps" => "optimal.warm_steps",
        "tolerance" => "optimal.tolerance",
        "max_iterations" => "optimal.max_iterations",
        "terminal_tilt_deg" => "optimal.terminal_tilt_deg",
        "terminal_tilt_rate_deg_s" => "optimal.terminal_tilt_rate_deg_s",
        "terminal_tilt_accel_deg_s2" => "optimal.terminal_tilt_accel_deg_s2",
        other => other,
    }
}

/// What every phase (a) law needs besides the measurement: the flight software's model of the
/// engine and of gravity, its sampling interval, and the hover target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseATarget {
    /// Main-engine thrust T, N.
    pub thrust: f64,
    /// Main-engine exhaust velocity c_M, m/s (Eq. 20).
    pub main_exhaust_velocity: f64,
    /// mu, m^3/s^2 (g = mu / r_k^2).
    pub mu: f64,
    /// Guidance interval dt_a, s.
    pub dt: f64,
    /// Target radius x_f = R_M + H_int, m.
    pub x_f: f64,
    /// Target transverse velocity v_y,f = omega_M R_M, m/s.
    pub vy_f: f64,
    /// R_M, m (the J2 term of the optimal law).
    pub radius: f64,
    /// J2 (the optimal law; the flat law's gravity is mu / r_k^2).
    pub j2: f64,
}

impl PhaseATarget {
    /// The minimum-time problem (model §12) from the measured state and mass `m` to this
    /// target's hover point, with the flight software's models and the terminal `tilt_limit`.
    pub fn optimal_problem(&self, m: &DescentMeasurement, tilt_limit: TiltLimit) -> OptimalProblem {
        OptimalProblem {
            r0: m.r,
            v_r0: m.v_r,
            v_t0: m.v_t,
            m0: m.mass,
            mu: self.mu,
            radius: self.radius,
            j2: self.j2,
            thrust: self.thrust,
            exhaust_velocity: self.main_exhaust_velocity,
            r_f: self.x_f,
            v_t_f: self.vy_f,
            tilt_limit,
        }
    }
}

/// The phase (a) law in flight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PhaseAGuidance {
    /// Locally-flat guidance (model §3.1).
    Flat(FlatGuidance),
    /// The true minimum-time law (model §12), with the flat law as its fallback.
    Optimal {
        /// The optimal law.
        optimal: OptimalGuidance,
        /// The flat law, flown for a sample whose optimal solve fails.
        flat: FlatGuidance,
    },
}

/// A phase (a) solution of whichever law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PhaseASolution {
    /// A solution of the flat law.
    Flat(FlatSolution),
    /// A solution of the optimal law.
    Optimal(OptimalSolution),
    /// A solution of the fixed-downrange flat law (model §13), or, flagged `free_range`, the
    /// free-range flat law's in primer form (its fallback).
    FlatSite(FlatSiteSolution),
    /// The raise of a sinking start (model §13.4, [`crate::guidance::coast::raise`]): the thrust along the
    /// local vertical, no law solved.
    Raise(RaiseSolution),
}

/// The problem a phase (a) solution solves ([`PhaseASolution::problem`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PhaseAProblem {
    /// The minimum-time descent to the hover point with the final downrange free (paper Eqs.
    /// 3-20, model §12).
    FreeRange,
    /// The descent to the hover point above the landing site (model §13).
    Site,
    /// A raise: the thrust along the local vertical, no law solved (model §13.4).
    Raise,
}

impl PhaseAProblem {
    /// Its name in the flight software's log: `free_range`, `site`, `raise`.
    pub fn name(self) -> &'static str {
        match self {
            PhaseAProblem::FreeRange => "free_range",
            PhaseAProblem::Site => "site",
            PhaseAProblem::Raise => "raise",
        }
    }
}

/// The landing site as phase (a) targets it (model §13) and the fixed-downrange flat law
/// (`[phase_a.flat_site]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PhaseASite {
    /// Inertial central angle of the site at t = 0 of the flight computer's clock, rad:
    /// xi_site(t) = `xi_0` + `rate` t (s_site / R_M for a site s_site downrange of the start's
    /// ground point at t = 0).
    pub xi_0: f64,
    /// Rate at which the site turns, rad/s (omega_M).
    pub rate: f64,
    /// The fixed-downrange flat law (the flat law's site problem, and the optimal law's fallback).
    pub flat_site: FlatSiteGuidance,
}

impl PhaseASite {
    /// Inertial central angle of the site at time `t`, rad.
    pub fn xi_at(&self, t: f64) -> f64 {
        self.xi_0 + self.rate * t
    }
}

impl PhaseAGuidance {
    /// The law `params.guidance` with its settings.
    pub fn new(params: &PhaseAParams) -> Self {
        match params.guidance {
            GuidanceLaw::Flat => PhaseAGuidance::Flat(FlatGuidance::new(params.flat)),
            GuidanceLaw::Optimal => PhaseAGuidance::Optimal {
                optimal: OptimalGuidance::new(params.optimal),
                flat: FlatGuidance::new(params.flat),
            },
        }
    }

    /// The most residual/Jacobian evaluations one [`PhaseAGuidance::solve`] can spend
    /// ([`FlatSolverSettings::max_evaluations`] for the flat law; for the optimal law
    /// [`OptimalSettings::max_evaluations`] shootings, then the flat fallback's evaluations).
    pub const fn max_evaluations(&self) -> u64 {
        match self {
            PhaseAGuidance::Flat(flat) => flat.settings.max_evaluations(),
            PhaseAGuidance::Optimal { optimal, flat } => {
                optimal.settings.max_evaluations() + flat.settings.max_evaluations()
            }
        }
    }

    /// Whether `solution` is this law's fallback (a flat solution flown by the optimal law).
    pub fn is_fallback(&self, solution: &PhaseASolution) -> bool {
        matches!((self, solution), (PhaseAGuidance::Optimal { .. }, PhaseASolution::Flat(_)))
    }

    /// Solves the law's problem from the measured state `m`, warm-started from `warm` (the
    /// previous solution shifted to this sample) when given.
    ///
    /// Flat law: the locally flat problem in the frame of this sample (x = r, v_x = v_r,
    /// v_y = v_t), g = mu / r^2 and the mean thrust acceleration of Eq. 20 over the next dt_a.
    ///
    /// Worst case: one `log1p` (Eq. 20) and the law's solve, at most
    /// [`PhaseAGuidance::max_evaluations`] residual/Jacobian evaluations
    /// ([`FlatGuidance::solve`]).
    pub fn solve(
        &self,
        target: &PhaseATarget,
        m: &DescentMeasurement,
        warm: Option<PhaseASolution>,
    ) -> Result<PhaseASolution, GuidanceError> {
        match self {
            PhaseAGuidance::Flat(flat) => Self::solve_flat(flat, target, m, warm),
            PhaseAGuidance::Optimal { optimal, flat } => {
                let problem = target.optimal_problem(m, optimal.settings.tilt_limit());
                let guess = warm.and_then(|w| match w {
                    PhaseASolution::Optimal(s) => Some(s.guess()),
                    PhaseASolution::Flat(s) => Some(OptimalGuess::from_flat(&s.guess())),
                    PhaseASolution::FlatSite(s) => s.guess().paper_scaling().map(|(l1, _, l3)| {
                        OptimalGuess::from_flat(&crate::guidance::phase_a::flat::FlatGuess {
                            lambda1: l1,
                            lambda3: l3,
                            t_go: s.t_go,
                        })
                    }),
                    PhaseASolution::Raise(_) => None,
                });
                match optimal.solve(&problem, guess) {
                    Ok(s) => Ok(PhaseASolution::Optimal(s)),
                    // The fallback: the flat law for this sample (warm from a flat solution).
                    Err(_) => Self::solve_flat(flat, target, m, warm.filter(|w| w.as_flat().is_some())),
                }
            }
        }
    }

    /// The flat law's solve (model §3.1).
    fn solve_flat(
        flat: &FlatGuidance,
        target: &PhaseATarget,
        m: &DescentMeasurement,
        warm: Option<PhaseASolution>,
    ) -> Result<PhaseASolution, GuidanceError> {
        let a = mean_thrust_acceleration(target.thrust, m.mass, target.main_exhaust_velocity, target.dt)?;
        let g = target.mu / (m.r * m.r);
        let problem = FlatProblem::new(m.r, m.v_r, m.v_t, g, a, target.x_f, target.vy_f)?;
        let guess = warm.and_then(|w| w.as_flat().map(|s| s.guess()));
        flat.solve(&problem, guess).map(PhaseASolution::Flat)
    }
}

impl PhaseAGuidance {
    /// The law's problem to the site (model §13, 13.3) from the measured state `m` at time `t`
    /// of the flight computer's clock, warm-started from `warm` when given.
    ///
    /// - Flat law: the fixed-downrange flat problem ([`crate::guidance::phase_a::flat_site`]) in the frame of this
    ///   sample, y_f = x_f (xi_site(t) - xi_k), y_f_rate = x_f omega; its range model from
    ///   `site.flat_site`'s settings; the free-range flat law when it has no solution (the
    ///   solution then flagged `free_range`).
    /// - Optimal law: [`OptimalGuidance::solve_site`] with xi_f = xi_site(t) - xi_k and the
    ///   flight problem's terminal tilt limit; the flat law's site problem when it fails.
    ///
    /// Errors as [`PhaseAGuidance::solve`], naming `site.*` too.
    pub fn solve_site(
        &self,
        target: &PhaseATarget,
        site: &PhaseASite,
        t: f64,
        m: &DescentMeasurement,
        warm: Option<PhaseASolution>,
    ) -> Result<PhaseASolution, GuidanceError> {
        GncError::finite("site.xi_0", site.xi_0)?;
        GncError::finite("site.rate", site.rate)?;
        GncError::finite("t", t)?;
        let dxi = site.xi_at(t) - m.xi;
        match self {
            PhaseAGuidance::Flat(flat) => Self::solve_flat_site(flat, target, site, dxi, m, warm),
            PhaseAGuidance::Optimal { optimal, flat } => {
                let problem = OptimalSiteProblem {
                    problem: target.optimal_problem(m, TiltLimit::NONE),
                    site: OptimalSite { xi_f: dxi, xi_rate: site.rate },
                };
                let guess = match warm {
                    Some(PhaseASolution::Optimal(s)) => Some(s.site_guess()),
                    _ => None,
                };
                match optimal.solve_site(&problem, guess) {
                    Ok(s) => Ok(PhaseASolution::Optimal(s)),
                    Err(GuidanceError::InvalidInput(e)) => Err(GuidanceError::InvalidInput(e)),
                    Err(_) => Self::solve_flat_site(flat, target, site, dxi, m, warm),
                }
            }
        }
    }

    /// The fixed-downrange flat law's solve, the free-range flat law its fallback.
    fn solve_flat_site(
        flat: &FlatGuidance,
        target: &PhaseATarget,
        site: &PhaseASite,
        dxi: f64,
        m: &DescentMeasurement,
        warm: Option<PhaseASolution>,
    ) -> Result<PhaseASolution, GuidanceError> {
        let law = &site.flat_site;
        let problem = Self::flat_site_problem(target, site, dxi, m)?;
        let guess = match warm {
            Some(PhaseASolution::FlatSite(s)) if !s.free_range => Some(s.guess()),
            Some(PhaseASolution::Flat(s)) => Some(FlatSiteGuess::from_free_range(&s)),
            _ => None,
        };
        let free_guess = match warm {
            Some(PhaseASolution::Flat(s)) => Some(s.guess()),
            _ => None,
        };
        law.solve_or_free_range(&problem, guess, flat, free_guess).map(PhaseASolution::FlatSite)
    }

    /// The fixed-downrange flat problem of measurement `m` to the site `dxi` rad ahead
    /// (model §13.2), in the locally-flat frame of the sample.
    fn flat_site_problem(
        target: &PhaseATarget,
        site: &PhaseASite,
        dxi: f64,
        m: &DescentMeasurement,
    ) -> Result<FlatSiteProblem, GncError> {
        let (a, thrust) = site.flat_site.settings.thrust_model(
            target.thrust,
            m.mass,
            target.main_exhaust_velocity,
            target.dt,
        )?;
        Ok(FlatSiteProblem {
            problem: FlatProblem {
                x0: m.r,
                vx0: m.v_r,
                vy0: m.v_t,
                g: target.mu / (m.r * m.r),
                a,
                x_f: target.x_f,
                vy_f: target.vy_f,
            },
            y_f: target.x_f * dxi,
            y_f_rate: target.x_f * site.rate,
            thrust,
            curvature: site.flat_site.settings.curvature,
        })
    }

    /// The free-range finish a flat site solution `s` (solved at time t from `m`) hands over to
    /// (model §13.3): the arc's state `horizon` seconds before its end (the closed form,
    /// [`FlatSiteProblem::state`], with the mass the flight software's thrust model has burned
    /// by then), the free-range flat problem solved from there (cold, from the paper's guess),
    /// warm from `warm` (the last sample's finish: the handover moves little from sample to
    /// sample) or else from the paper's guess, and the two thrust directions at the handover
    /// ([`FlatHandover`], the finish's `None` where it has no solution). `None` where the arc
    /// ends within `horizon` or the closed form is not defined.
    ///
    /// Worst case: one evaluation of the closed form, one `log1p` (Eq. 20) and one free-range
    /// solve ([`FlatGuidance::solve`]).
    #[allow(clippy::too_many_arguments)]
    pub fn flat_site_handover(
        &self,
        s: &FlatSiteSolution,
        target: &PhaseATarget,
        site: &PhaseASite,
        t: f64,
        m: &DescentMeasurement,
        horizon: f64,
        warm: Option<FlatGuess>,
    ) -> Option<FlatHandover> {
        let PhaseAGuidance::Flat(flat) = self else {
            return None;
        };
        let tau = s.t_go - horizon;
        if s.free_range || tau.is_nan() || tau <= 0.0 {
            return None;
        }
        let problem = Self::flat_site_problem(target, site, site.xi_at(t) - m.xi, m).ok()?;
        let st = problem.state(&s.guess(), tau)?;
        let mass = m.mass - tau * target.thrust / target.main_exhaust_velocity;
        let a =
            mean_thrust_acceleration(target.thrust, mass, target.main_exhaust_velocity, target.dt).ok()?;
        let g = target.mu / (st.x * st.x);
        let finish = FlatProblem::new(st.x, st.vx, st.vy, g, a, target.x_f, target.vy_f).ok()?;
        let free = flat.solve(&finish, warm).ok();
        Some(FlatHandover {
            arc: s.thrust_direction(tau),
            finish: free.map(|f| f.thrust_direction(0.0)),
            guess: free.map(|f| f.guess()),
        })
    }

    /// The lowest radius, m, of a site solution's arc where it passes below `floor` (a radius,
    /// m) before its end (`None` where it does not), where
    /// the law can predict it (the dive check of model §13.3): the optimal law's extremal
    /// ([`crate::guidance::phase_a::optimal::OptimalSolution::lowest_radius`]); the fixed-downrange flat arc, from
    /// the sample's measurement `m` at time `t`, cleared by its bound
    /// ([`FlatSiteProblem::clears`]) or else evaluated at [`DIVE_NODES`] - 1 times
    /// ([`FlatSiteProblem::lowest_radius`]). `None` for a free-range solution and where the arc
    /// cannot be evaluated.
    pub fn site_arc_dip(
        &self,
        solution: &PhaseASolution,
        target: &PhaseATarget,
        site: &PhaseASite,
        t: f64,
        m: &DescentMeasurement,
        floor: f64,
    ) -> Option<f64> {
        match solution {
            PhaseASolution::Optimal(s) => Some(s.lowest_radius().0).filter(|&x| x < floor),
            PhaseASolution::FlatSite(s) if !s.free_range => {
                let problem = Self::flat_site_problem(target, site, site.xi_at(t) - m.xi, m).ok()?;
                let u = s.guess();
                if problem.clears(&u, floor) {
                    return None;
                }
                problem.lowest_radius(&u, DIVE_NODES).map(|(x, _)| x).filter(|&x| x < floor)
            }
            _ => None,
        }
    }
}

impl PhaseASolution {
    /// Time to go from the sample it was solved at, s.
    pub fn t_go(&self) -> f64 {
        match self {
            PhaseASolution::Flat(s) => s.t_go,
            PhaseASolution::Optimal(s) => s.t_f,
            PhaseASolution::FlatSite(s) => s.t_go,
            PhaseASolution::Raise(s) => s.t_go,
        }
    }

    /// Whether the end of this solution is a phase (a) sample of its own rather than phase (b)'s
    /// start: a raise's ([`crate::guidance::coast::raise`]: the flight computer decides there whether to coast,
    /// ignite for the site or go on).
    pub fn ends_in_sample(&self) -> bool {
        matches!(self, PhaseASolution::Raise(_))
    }

    /// The problem this solution solves: the site's (the fixed-downrange flat law's, or the
    /// optimal law's with the site's costate lambda_xi, model §13), the free-range one (the
    /// flat law's, the optimal law's without a site, or the fixed-downrange law's free-range
    /// fallback), or a raise's vertical burn (model §13.4).
    pub fn problem(&self) -> PhaseAProblem {
        match self {
            PhaseASolution::FlatSite(s) if !s.free_range => PhaseAProblem::Site,
            PhaseASolution::Optimal(s) if s.lambda_xi != 0.0 => PhaseAProblem::Site,
            PhaseASolution::Raise(_) => PhaseAProblem::Raise,
            PhaseASolution::Flat(_) | PhaseASolution::FlatSite(_) | PhaseASolution::Optimal(_) => {
                PhaseAProblem::FreeRange
            }
        }
    }

    /// Iterations the solve took.
    pub fn iterations(&self) -> u32 {
        match self {
            PhaseASolution::Flat(s) => s.iterations,
            PhaseASolution::Optimal(s) => s.iterations,
            PhaseASolution::FlatSite(s) => s.iterations,
            PhaseASolution::Raise(_) => 0,
        }
    }

    /// Residual/Jacobian evaluations the solve took (at most
    /// [`PhaseAGuidance::max_evaluations`]).
    pub fn evaluations(&self) -> u32 {
        match self {
            PhaseASolution::Flat(s) => s.evaluations,
            PhaseASolution::Optimal(s) => s.evaluations,
            PhaseASolution::FlatSite(s) => s.evaluations,
            PhaseASolution::Raise(_) => 0,
        }
    }

    /// The same trajectory seen `elapsed` seconds later: the warm start of the next sample.
    pub fn shifted(&self, elapsed: f64) -> PhaseASolution {
        match self {
            PhaseASolution::Flat(s) => {
                let g = s.shifted(elapsed);
                PhaseASolution::Flat(FlatSolution {
                    lambda1: g.lambda1,
                    lambda3: g.lambda3,
                    t_go: g.t_go,
                    ..*s
                })
            }
            // The extremal propagated to the new sample (its state and costates), t_f - elapsed.
            PhaseASolution::Optimal(s) => {
                let state = s.state(elapsed);
                let g = s.shifted(elapsed);
                PhaseASolution::Optimal(OptimalSolution {
                    problem: OptimalProblem {
                        r0: state.r,
                        v_r0: state.v_r,
                        v_t0: state.v_t,
                        m0: state.m,
                        ..s.problem
                    },
                    angle: g.angle,
                    lambda_r0: g.lambda_r0,
                    t_f: g.t_f,
                    lambda_xi: s.lambda_xi / libm::hypot(state.lambda_vr, state.lambda_vt),
                    ..*s
                })
            }
            PhaseASolution::FlatSite(s) => {
                let g = s.shifted(elapsed);
                PhaseASolution::FlatSite(FlatSiteSolution {
                    phi: g.phi,
                    l1: g.l1,
                    l2: g.l2,
                    t_go: g.t_go,
                    ..*s
                })
            }
            // Every sample of a raise re-plans it.
            PhaseASolution::Raise(s) => PhaseASolution::Raise(*s),
        }
    }

    /// Whether a terminal manoeuvre of the law binds `tau` seconds after the sample: the optimal
    /// law's terminal tilt limit ([`OptimalSolution::tilt_limit_binds`]); never for the flat law.
    pub fn terminal_limit_binds(&self, tau: f64) -> bool {
        match self {
            PhaseASolution::Flat(_) | PhaseASolution::FlatSite(_) | PhaseASolution::Raise(_) => false,
            PhaseASolution::Optimal(s) => s.tilt_limit_binds(tau),
        }
    }

    /// Commanded attitude and its derivatives `tau` seconds after the sample, in the frame of
    /// the sample at right ascension `xi_k`.
    #[inline]
    pub fn attitude_command(&self, xi_k: f64, tau: f64) -> AttitudeCommand {
        match self {
            PhaseASolution::Flat(s) => s.attitude_command(xi_k, tau),
            PhaseASolution::Optimal(s) => s.attitude_command(xi_k, tau),
            PhaseASolution::FlatSite(s) => s.attitude_command(xi_k, tau),
            PhaseASolution::Raise(s) => s.attitude_command(xi_k, tau),
        }
    }

    /// The flat law's solution, if this is one.
    pub fn as_flat(&self) -> Option<&FlatSolution> {
        match self {
            PhaseASolution::Flat(s) => Some(s),
            PhaseASolution::Optimal(_) | PhaseASolution::FlatSite(_) | PhaseASolution::Raise(_) => None,
        }
    }

    /// The fixed-downrange flat law's solution, if this is one.
    pub fn as_flat_site(&self) -> Option<&FlatSiteSolution> {
        match self {
            PhaseASolution::FlatSite(s) => Some(s),
            PhaseASolution::Flat(_) | PhaseASolution::Optimal(_) | PhaseASolution::Raise(_) => None,
        }
    }

    /// The optimal law's solution, if this is one.
    pub fn as_optimal(&self) -> Option<&OptimalSolution> {
        match self {
            PhaseASolution::Optimal(s) => Some(s),
            PhaseASolution::Flat(_) | PhaseASolution::FlatSite(_) | PhaseASolution::Raise(_) => None,
        }
    }
}
