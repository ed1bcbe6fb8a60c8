//! The phase (a) mode (model §3.1): every dt_a the configured law solved from the measurement,
//! the solution in force flown between samples; with a landing site the site problem to an aim
//! point while more than the horizon is to go (model §13.3), with the checks that give the site
//! up or start the free-range finish early.

use core::f64::consts::PI;

use crate::error::GuidanceError;
use crate::guidance::coast::ignition::PREDICTION_TOLERANCE;
use crate::guidance::phase_a::optimal::{OptimalGuidance, OptimalSettings, OptimalSolution};
use crate::guidance::phase_a::{PhaseAGuidance, PhaseASite, PhaseASolution};
use crate::measurement::DescentMeasurement;

use super::{FlightComputer, Mode, SiteAbandon, SiteGivenUp, SiteTarget};

/// How far below the hover point a site arc may pass before its end, m: lower, it dives
/// (model §13.3).
const DIP_TOLERANCE: f64 = 5.0;

/// The largest turn of the thrust direction between a site solution and the previous one
/// shifted to its sample, rad (20 deg; re-solves 5 s apart differ by a fraction of a degree,
/// under the reference error budget by a few): more, and the solve has jumped to another
/// extremal, which the attitude loop cannot follow.
const MAX_TURN: f64 = 20.0 * PI / 180.0;

/// The largest turn of the thrust direction from a site arc to the free-range finish it hands
/// over to, rad (45 deg; at the pinpoint scenario's site no run of 10,000 crosses it, and the
/// arcs that cross it at the accepted window's lower end turn it by 46 to 121 deg): more, and
/// the arc reaches the finish diving, high and slow, where the
/// minimum-time finish first thrusts down (model §13.3); the attitude loop cannot follow a
/// turn of a right angle with the engine on and the vehicle crashes.
const MAX_FINISH_TURN: f64 = 45.0 * PI / 180.0;

/// How long before the handover to the free-range finish the finish check applies, s: the
/// flat law's prediction of the handover state is its locally flat closed form, which is close
/// only over the last minutes of the arc (the arcs that dive are caught 88 to 106 s before it).
/// It applies from one guidance interval before the handover: nearer, the next sample starts
/// the finish whatever the check says, and a flat site arc's direction within a second of the
/// handover is that of its terminal turn, not the one the finish starts from.
const FINISH_CHECK_WINDOW: f64 = 120.0;

/// The angle from thrust direction `a` to `b`, each (u_r, u_t) (or (sin theta, cos theta)),
/// rad in (-pi, pi].
fn turn(a: (f64, f64), b: (f64, f64)) -> f64 {
    libm::atan2(a.0 * b.1 - a.1 * b.0, a.0 * b.0 + a.1 * b.1)
}

/// What a site sample predicts of the free-range finish its arc hands over to.
#[derive(Debug, Clone, Copy)]
struct Finish {
    /// The turn of the thrust direction at the handover, rad ([`turn`]).
    turn: f64,
    /// Its miss at the hover point, surface m (the optimal law's aim-point feedback).
    miss_m: Option<f64>,
}

/// The phase (a) solution in force, with the frame it was solved in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveSolution {
    /// The solution.
    pub solution: PhaseASolution,
    /// Sample time t_k it was solved at, s.
    pub t_k: f64,
    /// Right ascension xi_k of the locally flat frame, rad.
    pub xi_k: f64,
}

impl ActiveSolution {
    /// Absolute time at which this solution reaches the hover point, s.
    pub fn end_time(&self) -> f64 {
        self.t_k + self.solution.t_go()
    }
}

/// What a phase (a) guidance sample did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PhaseASample {
    /// A new solution was computed.
    Solved(ActiveSolution),
    /// Less than dt_a to go: the current solution is flown to its end (model §3.1).
    Kept(ActiveSolution),
    /// A mid-course coast (model §13.4, [`crate::guidance::coast::ignition::RecoastParams`]): the engine is cut
    /// now; the caller coasts ([`FlightComputer::coast_sample`] at the guidance samples from
    /// this one, [`FlightComputer::coast_control_cycle`]) until it ignites again, and phase (a)
    /// starts again from that ignition.
    Coast,
}

impl FlightComputer {
    /// Phase (a) guidance sample at time t: the configured law ([`PhaseAGuidance`]; the flat
    /// law of paper Eqs. 3-20 by default) solved from this measurement, warm-started from the
    /// previous solution shifted by the elapsed time (the law's own first guess at the first
    /// sample). With less than dt_a to go the current solution is kept, and so it is where the
    /// law's terminal manoeuvre binds before the next sample (the optimal law's terminal tilt
    /// limit, model §12: a re-solve on the cone's edge is ill-posed; never for the flat law).
    ///
    /// With a landing site ([`FlightComputer::with_site`]) the samples solve the site problem
    /// while more than `horizon` is to go (model §13.3: with the optimal law, to an aim point fed
    /// back from the free-range finish's predicted miss, and with the checks that start that
    /// finish early or give the site up). With the mid-course
    /// coast ([`crate::guidance::coast::ignition::RecoastParams`]) the samples before its check fly the
    /// free-range problem, and the check's sample may return [`PhaseASample::Coast`].
    ///
    /// Errors: a measurement field out of its bound, or `t` refused by
    /// [`FlightComputer::check_time`] (named; the flight computer unchanged); the law's errors.
    ///
    /// Worst case: one solve of the law, at most [`FlightComputer::max_phase_a_evaluations`]
    /// residual/Jacobian evaluations ([`crate::FlatGuidance::solve`] lists the rest of its
    /// bounded work); a kept sample does constant work (the optimal law with a terminal tilt
    /// limit: at most one propagation of the extremal, [`crate::guidance::phase_a::optimal::OptimalSolution::state`]).
    /// A site sample of the optimal law adds a free-range solve and three propagations (the
    /// finish's prediction and the dive check); the mid-course coast's check, one reach
    /// prediction ([`predict_reach`]); a sample of a raise ([`crate::guidance::coast::raise`]: phase (a) flies
    /// [`PhaseASolution::Raise`] until the sink is arrested, then returns
    /// [`PhaseASample::Coast`]), two reach predictions, one [`crate::guidance::coast::raise::raised`] and no
    /// solve.
    pub fn phase_a_sample(&mut self, t: f64, m: &DescentMeasurement) -> Result<PhaseASample, GuidanceError> {
        m.validate()?;
        self.check_time(t)?;
        self.clock = t;
        if let Some(sample) = self.raise_sample(t, m)? {
            self.mode = if sample == PhaseASample::Coast { Mode::Coast } else { Mode::Raise };
            return Ok(sample);
        }
        self.mode = Mode::PhaseA;
        if let Some(active) = self.active
            && (active.end_time() - t < self.target.dt
                || active.solution.terminal_limit_binds(t + self.target.dt - active.t_k))
        {
            return Ok(PhaseASample::Kept(active));
        }
        let warm = self.active.map(|s| s.solution.shifted(t - s.t_k));
        let to_go = self.active.map_or(f64::INFINITY, |a| a.end_time() - t);
        if let Some(target) = self.site
            && self.recoast_pending
            && self.ignited_at.is_none_or(|t0| t - t0 >= target.ignition.recoast.check_s - 1e-9)
        {
            self.recoast_pending = false;
            if let Some(coast) = self.recoast_probe(&target, t, m)? {
                self.coast = Some(coast);
                self.active = None;
                self.mode = Mode::Coast;
                return Ok(PhaseASample::Coast);
            }
        }
        let solution = match self.site {
            Some(_) if self.recoast_pending => self.phase_a.solve(&self.target, m, warm)?,
            Some(target) if to_go > target.horizon && !self.site_finish => {
                self.solve_site(&target, t, m, warm)?
            }
            _ => self.phase_a.solve(&self.target, m, warm)?,
        };
        let active = ActiveSolution { solution, t_k: t, xi_k: m.xi };
        self.activate(active);
        self.braked = true;
        Ok(PhaseASample::Solved(active))
    }

    /// A phase (a) sample to the site (model §13.3): the law's site problem to the aim point,
    /// the site shifted by the free-range finish's predicted miss ([`FlightComputer::predict_finish`],
    /// fed back at every sample, with the optimal law). With either law, an arc that passes more
    /// than [`DIP_TOLERANCE`] below the hover point before its end (a stretched arc has no
    /// altitude constraint and may dive into the ground: the optimal law's extremal, the flat
    /// law's arc by its bound or else its closed form at the inner ends of
    /// [`crate::guidance::phase_a::DIVE_NODES`] intervals, [`PhaseAGuidance::site_arc_dip`]) gives the site up
    /// ([`FlightComputer::abandon_site`]) and this sample flies the free-range problem. With the
    /// optimal law:
    /// - a solution whose thrust turns by more than [`MAX_TURN`] from the previous one has jumped
    ///   to another extremal: the free-range finish starts;
    /// - a site solve that fails after one has converged (the fixed-downrange problem grows
    ///   ill-conditioned as the time to go shrinks: a primer that barely turns leaves the site
    ///   constraint nearly singular) starts the free-range finish early, its end then within
    ///   metres of the site (the aim point has put it there).
    fn solve_site(
        &mut self,
        target: &SiteTarget,
        t: f64,
        m: &DescentMeasurement,
        warm: Option<PhaseASolution>,
    ) -> Result<PhaseASolution, GuidanceError> {
        let aim = PhaseASite { xi_0: target.site.xi_0 + self.aim_m / self.target.radius, ..target.site };
        let solution = self.phase_a.solve_site(&self.target, &aim, t, m, warm)?;
        let optimal_law = matches!(self.phase_a, PhaseAGuidance::Optimal { .. });
        if optimal_law && let Some(PhaseASolution::Optimal(w)) = warm {
            let PhaseASolution::Optimal(s) = solution else {
                self.site_finish = true;
                return self.phase_a.solve(&self.target, m, warm);
            };
            // A solve that lands on another extremal turns the thrust at once: where the
            // problem grows singular its Newton iteration can end on one.
            if turn(s.thrust_direction(0.0), w.thrust_direction(0.0)).abs() > MAX_TURN {
                self.site_finish = true;
                return self.phase_a.solve(&self.target, m, warm);
            }
        }
        let floor = self.target.x_f - DIP_TOLERANCE;
        if let Some(lowest) = self.phase_a.site_arc_dip(&solution, &self.target, &aim, t, m, floor) {
            let measure_m = lowest - self.target.x_f;
            self.abandon_site(SiteGivenUp { reason: SiteAbandon::ArcDives, t, measure_m });
            return self.phase_a.solve(&self.target, m, warm);
        }
        let dt = self.target.dt;
        let in_window = |to_handover: f64| (dt..=FINISH_CHECK_WINDOW).contains(&to_handover);
        let finish = match solution {
            PhaseASolution::Optimal(s) => self.predict_finish(&s, t, m, target),
            PhaseASolution::FlatSite(s) if in_window(s.t_go - target.horizon) => {
                let warm = self.flat_finish_warm;
                let handover =
                    self.phase_a.flat_site_handover(&s, &self.target, &aim, t, m, target.horizon, warm);
                self.flat_finish_warm = handover.and_then(|h| h.guess);
                // A finish that has no solution from the handover cannot start: a full turn.
                handover.map(|h| Finish { turn: h.finish.map_or(PI, |b| turn(h.arc, b)), miss_m: None })
            }
            PhaseASolution::FlatSite(_) | PhaseASolution::Flat(_) | PhaseASolution::Raise(_) => None,
        };
        if let Some(f) = finish
            && f.turn.abs() > MAX_FINISH_TURN
            && in_window(solution.t_go() - target.horizon)
        {
            let measure_m = f.turn.to_degrees();
            self.abandon_site(SiteGivenUp { reason: SiteAbandon::FinishTurns, t, measure_m });
            return self.phase_a.solve(&self.target, m, warm);
        }
        if let Some(d) = finish.and_then(|f| f.miss_m) {
            self.aim_m -= d;
        }
        Ok(solution)
    }

    /// The free-range finish that follows the optimal law's site `solution` (solved at time t
    /// from `m`): its state `target.horizon` before its end, and the free-range problem solved
    /// from there, warm from the last sample's prediction and on its Jacobian (its start,
    /// `target.horizon` before the end, moves little from sample to sample:
    /// [`OptimalGuidance::solve_near`]), else from the solution's own costates there, with
    /// residuals within [`PREDICTION_TOLERANCE`] (a millimetre at the hover point moves the
    /// predicted miss by about as much): the turn of the thrust direction at the handover and the
    /// miss at the hover point. `None` where the arc ends within the horizon; a full turn (pi, no
    /// miss) where the free-range problem has no solution from the handover.
    fn predict_finish(
        &mut self,
        s: &OptimalSolution,
        t: f64,
        m: &DescentMeasurement,
        target: &SiteTarget,
    ) -> Option<Finish> {
        let PhaseAGuidance::Optimal { optimal, .. } = &self.phase_a else {
            return None;
        };
        let tau = s.t_f - target.horizon;
        if tau <= 0.0 {
            return None;
        }
        let st = s.state(tau);
        let mh =
            DescentMeasurement { r: st.r, v_r: st.v_r, v_t: st.v_t, mass: st.m, xi: m.xi + st.dxi, ..*m };
        let problem = self.target.optimal_problem(&mh, optimal.settings.tilt_limit());
        let optimal =
            OptimalGuidance::new(OptimalSettings { tolerance: PREDICTION_TOLERANCE, ..optimal.settings });
        let solved = match self.finish_warm {
            Some((w, j)) => optimal
                .solve_near(&problem, Some(w), Some(j))
                .or_else(|_| optimal.solve_near(&problem, Some(s.shifted(tau)), None)),
            None => optimal.solve_near(&problem, Some(s.shifted(tau)), None),
        };
        let Ok((free, jacobian)) = solved else {
            // No finish from the handover: it cannot start (a full turn).
            return Some(Finish { turn: PI, miss_m: None });
        };
        self.finish_warm = Some((free.guess(), jacobian));
        let end = free.state(free.t_f);
        let d = self.target.radius * (mh.xi + end.dxi - target.site.xi_at(t + tau + free.t_f));
        let turn = turn(s.thrust_direction(tau), free.thrust_direction(0.0));
        Some(Finish { turn, miss_m: d.is_finite().then_some(d) })
    }

    /// Makes `active` the solution in force (with the flat law's site solution, its primer's
    /// (sin phi, cos phi) for the attitude commands).
    pub(super) fn activate(&mut self, active: ActiveSolution) {
        if let PhaseASolution::FlatSite(s) = active.solution {
            self.primer0 = libm::sincos(s.phi);
        }
        self.active = Some(active);
    }

    /// Whether `solution` is the fallback of the configured law (a flat solution flown by the
    /// optimal law where its solve failed).
    pub fn is_phase_a_fallback(&self, solution: &PhaseASolution) -> bool {
        self.phase_a.is_fallback(solution)
    }

    /// The phase (a) solution in force, if any.
    pub fn active_solution(&self) -> Option<ActiveSolution> {
        self.active
    }

    /// The most residual/Jacobian evaluations one [`FlightComputer::phase_a_sample`] can spend
    /// (6,604 with the default settings; [`crate::FlatSolverSettings::max_evaluations`]).
    pub const fn max_phase_a_evaluations(&self) -> u64 {
        self.phase_a.max_evaluations()
    }
}
