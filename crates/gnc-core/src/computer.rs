//! The flight computer (model §6): the algorithms of this crate wired together at their rates,
//! holding the flight software's own state (the phase (a) solution in force, the adaptive
//! estimates, the last engine command). It takes measurements and returns commands; the caller
//! (a simulator, or flight hardware) decides when to call it:
//!
//! - [`FlightComputer::phase_a_sample`] every dt_a in phase (a) (paper Eqs. 3-20);
//! - [`FlightComputer::phase_b_sample`] every dt_b in phase (b) (paper Sect. 3.2);
//! - [`FlightComputer::control_cycle`] every duty cycle in both phases (paper Eqs. 21-25).

use crate::adaptive::{AdaptiveAttitude, ControlParams};
use crate::bang_off_bang::{BangOffBang, BangOffBangCommand, BangOffBangParams};
use crate::constants::{moon, vehicle};
use crate::delay_estimation::{DelayEstimationParams, DelayEstimator, EngineCycle};
use crate::error::{GncError, GuidanceError};
use crate::ignition::{
    CoastGuidance, IgnitionDecision, IgnitionParams, IgnitionReason, PREDICTION_TOLERANCE, predict_reach,
    reach_solver,
};
use crate::math::AttitudeCommand;
use crate::measurement::DescentMeasurement;
use crate::optimal::{
    NearJacobian, OptimalGuess, OptimalGuidance, OptimalSettings, OptimalSolution, TiltLimit,
};
use crate::phase_a::{PhaseAGuidance, PhaseAParams, PhaseASite, PhaseASolution, PhaseATarget};
use crate::pwm::{Pwm, PwmParams, PwmPulse};
use crate::raise::{RaiseParams, RaiseSolution, raised};
use crate::site_hold::{
    AlongTrackEstimator, AlongTrackParams, SiteHoldParams, hover_velocity, reference_velocity,
};
use crate::thrust_estimation::{ThrustEstimationParams, ThrustEstimator};

/// What the flight software knows of its vehicle (the nominal values of its design).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VehicleModel {
    /// Main-engine thrust T, N.
    pub thrust: f64,
    /// Initial mass m_0, kg (the reference of the mass-scaled nominal inertia I_zz,0 m / m_0).
    pub mass: f64,
    /// Main-engine exhaust velocity c_M, m/s.
    pub main_exhaust_velocity: f64,
    /// Nominal I_zz,0, kg m^2 (the controller's initial estimate is a fraction of it).
    pub inertia_zz: f64,
    /// Diameter D, m: the lever of the side-jet couple.
    pub diameter: f64,
    /// Height of the centre of mass above the pads, m.
    pub cm_height: f64,
    /// Side-jet thrust at t = 0, N.
    pub jet_thrust: f64,
    /// Side-jet blow-down time constant, s.
    pub jet_blowdown_time: f64,
}

impl Default for VehicleModel {
    /// The paper's vehicle (`crate::constants::vehicle`).
    fn default() -> Self {
        VehicleModel {
            thrust: vehicle::THRUST,
            mass: vehicle::MASS,
            main_exhaust_velocity: vehicle::MAIN_EXHAUST_VELOCITY,
            inertia_zz: vehicle::INERTIA_ZZ,
            diameter: vehicle::DIAMETER,
            cm_height: vehicle::CM_HEIGHT,
            jet_thrust: vehicle::JET_THRUST,
            jet_blowdown_time: vehicle::JET_BLOWDOWN_TIME,
        }
    }
}

/// What the flight software knows of the Moon.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MoonModel {
    /// mu, m^3/s^2.
    pub mu: f64,
    /// Equatorial radius R_M, m.
    pub radius: f64,
    /// Rotation rate omega_M, rad/s.
    pub rotation_rate: f64,
    /// J2 (the optimal law's gravity, model §12).
    pub j2: f64,
}

impl Default for MoonModel {
    /// `crate::constants::moon`.
    fn default() -> Self {
        MoonModel { mu: moon::MU, radius: moon::RADIUS, rotation_rate: moon::ROTATION_RATE, j2: moon::J2 }
    }
}

/// Everything the flight computer is configured with: the configuration sections of its
/// algorithms, and its models of the vehicle and the Moon.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlightComputerParams {
    /// Phase (a) (`[phase_a]`).
    pub phase_a: PhaseAParams,
    /// Phase (b) (`[phase_b]`).
    pub phase_b: BangOffBangParams,
    /// Attitude control (`[control]`).
    pub control: ControlParams,
    /// The modulator (`[pwm]`).
    pub pwm: PwmParams,
    /// The thrust estimator (`[thrust_estimation]`; off by default).
    pub thrust_estimation: ThrustEstimationParams,
    /// The identification of the engine delays (`[delay_estimation]`; off by default).
    pub delay_estimation: DelayEstimationParams,
    /// The vehicle as the flight software knows it.
    pub vehicle: VehicleModel,
    /// The Moon as the flight software knows it.
    pub moon: MoonModel,
}

impl FlightComputerParams {
    /// The paper's literal rules on its vehicle: [`BangOffBangParams::paper_rules`] and
    /// [`ControlParams::paper_rules`] (`Default` is this project's configuration).
    pub fn paper_rules() -> Self {
        FlightComputerParams {
            phase_b: BangOffBangParams::paper_rules(),
            control: ControlParams::paper_rules(),
            ..Self::default()
        }
    }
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
    /// A mid-course coast (model §13.4, [`crate::ignition::RecoastParams`]): the engine is cut
    /// now; the caller coasts ([`FlightComputer::coast_sample`] at the guidance samples from
    /// this one, [`FlightComputer::coast_control_cycle`]) until it ignites again, and phase (a)
    /// starts again from that ignition.
    Coast,
}

/// One control cycle's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Commanded attitude used.
    pub command: AttitudeCommand,
    /// Commanded torque M_c, N m.
    pub torque: f64,
    /// The PWM pulse for this cycle.
    pub pulse: PwmPulse,
}

/// The flight computer: the algorithms of this crate and the state they keep between samples.
#[derive(Debug, Clone)]
pub struct FlightComputer {
    phase_a: PhaseAGuidance,
    target: PhaseATarget,
    bang_off_bang: BangOffBang,
    attitude: AdaptiveAttitude,
    pwm: Pwm,
    jet_thrust0: f64,
    jet_tau: f64,
    active: Option<ActiveSolution>,
    /// (sin phi, cos phi) of the active solution where it is the flat law's site solution, for
    /// its attitude commands ([`crate::flat_site::FlatSiteSolution::attitude_command_from`]).
    primer0: (f64, f64),
    thrust: ThrustEstimator,
    delays: DelayEstimator,
    engine_on: bool,
    control: ControlParams,
    inertia_zz: f64,
    initial_mass: f64,
    /// The landing site (model §13), if any.
    site: Option<SiteTarget>,
    /// The landing site phase (b) holds: that of `site`, kept when phase (a) gives it up
    /// (phase (b) then pursues it within its capture radius or hover range only).
    hold_site: Option<SiteTarget>,
    /// Phase (b)'s along-track estimate, from its first sample with a site.
    site_estimate: Option<SiteEstimate>,
    /// The coast before ignition, with a site.
    coast: Option<CoastGuidance>,
    /// Where phase (a) aims, m of surface downrange of the site (model §13.3): the free-range
    /// finish's predicted miss, fed back.
    aim_m: f64,
    /// The unknowns and the Jacobian of the last prediction of the free-range finish
    /// ([`FlightComputer::finish_miss`]), the warm start of the next.
    finish_warm: Option<(OptimalGuess, NearJacobian)>,
    /// Phase (a) flies the free-range finish from now on (the site problem failed late).
    site_finish: bool,
    /// The last ignition time, s (from the coast's decision).
    ignited_at: Option<f64>,
    /// The mid-course coast's check is still to come.
    recoast_pending: bool,
    /// The raise in progress: when it started, s ([`crate::raise`]).
    raise_started: Option<f64>,
    /// The raises' burn time so far, s (those that ended), `None` before the first.
    raised_s: Option<f64>,
    /// Whether phase (a) has flown a braking arc (a law's solution): a latest ignition after
    /// one (the coast that follows a mid-course coast's cut) does not raise.
    braked: bool,
    /// Why the site was given up, if it was.
    abandoned: Option<SiteAbandon>,
}

/// A landing site as the flight computer targets it (model §13): phase (a) to it, phase (b)
/// holding it on its own along-track estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SiteTarget {
    /// The site and the site laws of phase (a).
    pub site: PhaseASite,
    /// Phase (a) targets the site while the solution in force has more than this to go, s; the
    /// last samples fly the free-range problem to the hover point.
    pub horizon: f64,
    /// Phase (b)'s reference velocity (model §13.5).
    pub hold: SiteHoldParams,
    /// Phase (b)'s along-track estimate (model §13.5).
    pub along_track: AlongTrackParams,
    /// The ignition rules of the coast (model §13.4).
    pub ignition: IgnitionParams,
}

/// How far below the hover point a site arc may pass before its end, m: lower, it dives
/// (model §13.3).
const DIP_TOLERANCE: f64 = 5.0;

/// The largest turn of the thrust direction between a site solution and the previous one
/// shifted to its sample, rad (20 deg; re-solves 5 s apart differ by a fraction of a degree,
/// under the reference error budget by a few): more, and the solve has jumped to another
/// extremal, which the attitude loop cannot follow.
const MAX_TURN: f64 = 20.0 * core::f64::consts::PI / 180.0;

/// Why the flight computer gave its landing site up (model §13.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SiteAbandon {
    /// The latest-ignition rule fired during a coast: the start sinks.
    LatestIgnition,
    /// The optimal law's arc to the site passed more than 5 m below the hover point before its
    /// end (a stretched minimum-time arc has no altitude constraint).
    ArcDives,
    /// At the mid-course coast's check, the site lay short of the reach by more than
    /// `recoast.max_short_m`.
    ShortOfReach,
}

impl SiteAbandon {
    /// Its name in the records: `latest_ignition`, `arc_dives`, `short_of_reach`.
    pub const fn name(self) -> &'static str {
        match self {
            SiteAbandon::LatestIgnition => "latest_ignition",
            SiteAbandon::ArcDives => "arc_dives",
            SiteAbandon::ShortOfReach => "short_of_reach",
        }
    }
}

/// Phase (b)'s along-track estimate of the downrange error and the time it was last updated.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SiteEstimate {
    estimator: AlongTrackEstimator,
    t: f64,
    hover: Hover,
}

/// Phase (b)'s hover to the site ([`SiteHoldParams::hover_altitude_m`]).
#[derive(Debug, Clone, Copy, PartialEq)]
enum Hover {
    /// Hovering since `since`, s.
    Holding { since: f64 },
    /// Descending, after a hover of `duration` s (0: none).
    Done { duration: f64 },
}

impl FlightComputer {
    /// The flight computer with its parameters (validated here, the error names the field) and
    /// its initial state: no phase (a) solution yet, engine on, the initial inertia estimates.
    /// Constant work (the validation and the 3x3 Lyapunov solve of Eq. 23).
    pub fn new(p: &FlightComputerParams) -> Result<Self, GncError> {
        p.phase_a.validate()?;
        p.control.validate()?;
        p.thrust_estimation.validate()?;
        p.delay_estimation.validate()?;
        if p.delay_estimation.enabled && p.pwm.duty_cycle > p.phase_b.dt {
            // An identified delay is below one duty cycle; phase (b) needs it below its dt.
            return Err(GncError {
                name: "duty_cycle",
                value: p.pwm.duty_cycle,
                bound: "<= phase_b.dt with delay_estimation on",
            });
        }
        let v = &p.vehicle;
        let moon = &p.moon;
        GncError::positive("thrust", v.thrust)?;
        GncError::positive("mass", v.mass)?;
        GncError::positive("main_exhaust_velocity", v.main_exhaust_velocity)?;
        GncError::positive("inertia_zz", v.inertia_zz)?;
        GncError::positive("jet_thrust", v.jet_thrust)?;
        GncError::positive("jet_blowdown_time", v.jet_blowdown_time)?;
        GncError::positive("mu", moon.mu)?;
        GncError::positive("radius", moon.radius)?;
        GncError::finite("rotation_rate", moon.rotation_rate)?;
        GncError::finite("j2", moon.j2)?;
        let bang_off_bang =
            BangOffBang::new(p.phase_b, v.thrust, moon.mu, moon.radius, v.cm_height, moon.rotation_rate)?;
        let pwm = Pwm::from_params(&p.pwm, v.diameter)?;
        let k = &p.control;
        let attitude = AdaptiveAttitude::new(
            k.gains()?,
            k.inertia_estimate_factor * v.inertia_zz,
            k.inertia_rate_estimate,
        )?;
        let target = PhaseATarget {
            thrust: v.thrust,
            main_exhaust_velocity: v.main_exhaust_velocity,
            mu: moon.mu,
            dt: p.phase_a.dt,
            x_f: moon.radius + p.phase_a.hover_altitude,
            vy_f: moon.rotation_rate * moon.radius,
            radius: moon.radius,
            j2: moon.j2,
        };
        Ok(Self {
            phase_a: PhaseAGuidance::new(&p.phase_a),
            target,
            bang_off_bang,
            attitude,
            pwm,
            jet_thrust0: v.jet_thrust,
            jet_tau: v.jet_blowdown_time,
            active: None,
            primer0: (0.0, 1.0),
            thrust: ThrustEstimator::new(&p.thrust_estimation, v.thrust, p.pwm.duty_cycle),
            delays: DelayEstimator::new(
                &p.delay_estimation,
                p.phase_b.ignition_delay,
                p.phase_b.shutdown_delay,
                p.pwm.duty_cycle,
            ),
            engine_on: true,
            control: *k,
            inertia_zz: v.inertia_zz,
            initial_mass: v.mass,
            site: None,
            hold_site: None,
            site_estimate: None,
            coast: None,
            aim_m: 0.0,
            finish_warm: None,
            site_finish: false,
            ignited_at: None,
            recoast_pending: false,
            raise_started: None,
            braked: false,
            raised_s: None,
            abandoned: None,
        })
    }

    /// This flight computer with a landing site (model §13). Phase (a) targets it
    /// ([`PhaseAGuidance::solve_site`] at every sample instead of the free-range solve) while
    /// the solution in force has more than `target.horizon` seconds to go; the last samples
    /// solve the free-range problem, whose end is then within metres of the site, for a hover
    /// state the fixed-downrange problem's terminal steering does not disturb. Phase (b) holds
    /// the site ([`FlightComputer::phase_b_sample_at`]). Before them the vehicle coasts and the
    /// flight computer decides when to ignite ([`FlightComputer::coast_sample`]). Errors name
    /// the field out of its bound (`horizon` finite and >= 0, and those of
    /// [`SiteHoldParams::check`], [`AlongTrackParams::check`] and [`IgnitionParams::check`]).
    pub fn with_site(mut self, target: SiteTarget) -> Result<Self, GncError> {
        GncError::non_negative("horizon", target.horizon)?;
        target.hold.validate()?;
        let hover = self.target.x_f - self.target.radius;
        if target.hold.hover_altitude_m > hover {
            return Err(GncError {
                name: "hold.hover_altitude_m",
                value: target.hold.hover_altitude_m,
                bound: "<= phase (a)'s hover altitude",
            });
        }
        target.along_track.validate()?;
        target.ignition.recoast.validate()?;
        target.ignition.raise_burn.validate()?;
        self.coast = Some(CoastGuidance::new(target.ignition, hover, self.target.dt)?);
        self.recoast_pending = target.ignition.recoast.enabled();
        self.site = Some(target);
        self.hold_site = Some(target);
        Ok(self)
    }

    /// A coast sample at time t, every dt_a from t = 0 until ignition (model §13.4): the reach
    /// of the braking arc predicted from this measurement with the flight software's models
    /// ([`CoastGuidance::sample`]), and the ignition rules' decision
    /// ([`crate::ignition::IgnitionScheduler`]), with the raise ahead ([`CoastGuidance::sample`]:
    /// [`IgnitionReason::Raise`] starts the raise, [`crate::raise`]). A latest ignition that
    /// comes first, with the site more than one sample's advance of the reach beyond it
    /// (margin included) and before any braking arc, starts the raise too (an arc stretched
    /// to the site from a start that sinks has no altitude constraint and dives into the
    /// ground); one closer keeps the site, its arc guarded by the dive check. Without the
    /// raise (`max_s` = 0), or after a braking arc, a latest ignition gives the site up: phase
    /// (a) then flies the free-range problem.
    ///
    /// Errors: no site (`site`), a measurement field out of its bound, named.
    ///
    /// Worst case: that of [`CoastGuidance::sample`].
    pub fn coast_sample(&mut self, t: f64, m: &DescentMeasurement) -> Result<IgnitionDecision, GncError> {
        let (Some(site), Some(coast)) = (self.site, self.coast.as_mut()) else {
            return Err(GncError { name: "site", value: f64::NAN, bound: "set (FlightComputer::with_site)" });
        };
        m.validate()?;
        GncError::finite("t", t)?;
        let problem = self.target.optimal_problem(m, TiltLimit::NONE);
        let decision = coast.sample(t, &problem, m.xi, site.site.xi_at(t), site.site.rate)?;
        if let IgnitionDecision::IgniteAt { time, reason, excess_m } = decision {
            self.ignited_at = Some(time);
            let raise = &site.ignition.raise_burn;
            if reason == IgnitionReason::Raise {
                self.raise_started = Some(time);
            } else if reason == IgnitionReason::LatestIgnition {
                if !raise.enabled() || self.braked {
                    self.abandon_site(SiteAbandon::LatestIgnition);
                } else if excess_m - site.ignition.margin_m > site.ignition.coast_rate_m_s * self.target.dt {
                    self.raise_started = Some(time);
                }
            }
        }
        Ok(decision)
    }

    /// One control cycle of the coast at time t: [`FlightComputer::control_cycle`] towards the
    /// ignition attitude of the last coast sample ([`CoastGuidance::attitude`]; vertical before
    /// the first). Constant work, as there.
    pub fn coast_control_cycle(&mut self, t: f64, m: &DescentMeasurement) -> ControlOutput {
        let command = match &self.coast {
            Some(c) => c.attitude(t, m.xi, m.v_t / m.r),
            None => AttitudeCommand { psi: m.xi, psi_dot: m.v_t / m.r, psi_ddot: 0.0 },
        };
        self.control_cycle_to(t, m, command)
    }

    /// Gives the site up: phase (a) flies the free-range problem from now on and phase (b) does
    /// not hold (model §13: a start ignited by the latest-ignition rule, or whose site arc
    /// dives, lands short of the site rather than fly an arc without an altitude constraint).
    pub fn abandon_site(&mut self, why: SiteAbandon) {
        if self.site.take().is_some() {
            self.abandoned = Some(why);
        }
    }

    /// Why the flight computer gave its landing site up, if it did.
    pub fn site_abandoned(&self) -> Option<SiteAbandon> {
        self.abandoned
    }

    /// Whether the flight computer wants accelerometer samples
    /// ([`FlightComputer::accelerometer_sample`]): its thrust estimator or its delay
    /// identification is on.
    pub fn uses_accelerometer(&self) -> bool {
        self.thrust.enabled() || self.delays.enabled()
    }

    /// The engine delays phase (b) predicts with, s: (ignition, shutdown), as configured or as
    /// identified ([`crate::delay_estimation`]: read against the current thrust estimate).
    pub fn engine_delays(&self) -> (f64, f64) {
        if self.delays.enabled() {
            let thrust = self.thrust.thrust();
            (self.delays.ignition_delay(thrust), self.delays.shutdown_delay(thrust))
        } else {
            let p = self.bang_off_bang.params();
            (p.ignition_delay, p.shutdown_delay)
        }
    }

    /// The thrust the guidance of both phases uses, N: the nominal one, or the estimate.
    pub fn thrust_estimate(&self) -> f64 {
        self.thrust.thrust()
    }

    /// One accelerometer sample at the end of each control cycle (from the end of the first),
    /// before the next cycle's guidance samples: the mean specific force along x_b over the
    /// cycle just ended, m/s^2 (an IMU's delta-velocity over the cycle divided by its length),
    /// with the measurement `m` (its mass). A cycle the engine burned through updates the thrust
    /// estimate ([`crate::thrust_estimation`]) that phase (a) and phase (b) predict with; a
    /// cycle that started with an ignition or a shutdown command updates the delay estimates
    /// ([`crate::delay_estimation`]) phase (b) predicts with. Constant work.
    pub fn accelerometer_sample(&mut self, specific_force: f64, m: &DescentMeasurement) {
        let cycle = self.delays.update(specific_force, self.engine_on, m.mass, self.thrust.thrust());
        if cycle == EngineCycle::Burning {
            self.thrust.update(specific_force, m.mass);
        }
        self.target.thrust = self.thrust.thrust();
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

    /// Estimates (J_z hat, J_z' hat) of the adaptive controller.
    pub fn inertia_estimates(&self) -> (f64, f64) {
        self.attitude.estimates()
    }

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
    /// coast ([`crate::ignition::RecoastParams`]) the samples before its check fly the
    /// free-range problem, and the check's sample may return [`PhaseASample::Coast`].
    ///
    /// Worst case: one solve of the law, at most [`FlightComputer::max_phase_a_evaluations`]
    /// residual/Jacobian evaluations ([`crate::FlatGuidance::solve`] lists the rest of its
    /// bounded work); a kept sample does constant work (the optimal law with a terminal tilt
    /// limit: at most one propagation of the extremal, [`crate::optimal::OptimalSolution::state`]).
    /// A site sample of the optimal law adds a free-range solve and three propagations (the
    /// finish's prediction and the dive check); the mid-course coast's check, one reach
    /// prediction ([`predict_reach`]); a sample of a raise ([`crate::raise`]: phase (a) flies
    /// [`PhaseASolution::Raise`] until the sink is arrested, then returns
    /// [`PhaseASample::Coast`]), two reach predictions, one [`crate::raise::raised`] and no
    /// solve.
    pub fn phase_a_sample(&mut self, t: f64, m: &DescentMeasurement) -> Result<PhaseASample, GuidanceError> {
        if let Some(sample) = self.raise_sample(t, m)? {
            return Ok(sample);
        }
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

    /// A phase (a) sample of a raise ([`crate::raise`]), while one is in progress: the raise
    /// again from this measurement, planned to the sink's arrest ([`raised`]), or, where the
    /// site's excess over the reach would fall first below the ignition margin plus one
    /// sample's advance at the coast rate (the coast after the raise, for the slew to the
    /// ignition attitude), to the instant it does (interpolated linearly between the excess
    /// predicted now and at the arrest); the raise's end is a sample of its own. With the sink
    /// arrested, at the planned end, or with the site within one control cycle's advance of
    /// that, the coast that follows under the ignition rules of the first, without the raise
    /// ahead ([`PhaseASample::Coast`]). A raise still in progress after `max_s` gives the site
    /// up, and this sample flies the free-range problem (`None`).
    ///
    /// Worst case: two [`predict_reach`] (the excess now and at the arrest) and one [`raised`].
    fn raise_sample(
        &mut self,
        t: f64,
        m: &DescentMeasurement,
    ) -> Result<Option<PhaseASample>, GuidanceError> {
        let (Some(t0), Some(target)) = (self.raise_started, self.site) else {
            self.raise_started = None;
            return Ok(None);
        };
        let p = target.ignition.raise_burn;
        // The raise leaves one sample's coast before the ignition, for the slew to its attitude.
        let margin = target.ignition.margin_m + target.ignition.coast_rate_m_s * self.target.dt;
        m.validate()?;
        let problem = self.target.optimal_problem(m, TiltLimit::NONE);
        let solver = reach_solver();
        let excess_now = match predict_reach(&solver, &problem, None, self.target.radius) {
            Ok(pred) => pred.site_excess(m.xi, target.site.xi_at(t), target.site.rate, self.target.radius),
            Err(GuidanceError::InvalidInput(e)) => return Err(e.into()),
            Err(_) => f64::INFINITY,
        };
        let cycle = self.pwm.duty_cycle;
        let planned_end = match self.active {
            Some(a) if t > t0 && a.solution.ends_in_sample() => Some(a.end_time()),
            _ => None,
        };
        let left = p.max_s - (t - t0);
        let at_margin = excess_now - margin <= target.ignition.coast_rate_m_s * cycle;
        let ended = m.v_r >= p.end_v_r_m_s
            || (t > t0 && at_margin)
            || (left > 1e-9 && planned_end.is_some_and(|end| t >= end - 1e-9));
        if ended {
            self.end_raise(t, t0);
            let hover = self.target.x_f - self.target.radius;
            let params = target.ignition.without_raise_ahead();
            self.coast = Some(CoastGuidance::new(params, hover, self.target.dt)?);
            self.active = None;
            return Ok(Some(PhaseASample::Coast));
        }
        if left <= 1e-9 {
            self.end_raise(t, t0);
            self.abandon_site(SiteAbandon::LatestIgnition);
            return Ok(None);
        }
        let plan = raised(&problem, &RaiseParams { max_s: left, ..p }).map(|end| {
            let excess_end = predict_reach(&solver, &end.problem, None, self.target.radius).map(|pred| {
                let site_xi = target.site.xi_at(t + end.duration);
                pred.site_excess(m.xi + end.dxi, site_xi, target.site.rate, self.target.radius)
            });
            match excess_end {
                Ok(e) if e < margin && excess_now.is_finite() && excess_now > e => {
                    end.duration * (excess_now - margin) / (excess_now - e)
                }
                _ => end.duration,
            }
        });
        let t_go = plan.unwrap_or(left).clamp(cycle, left.max(cycle));
        let raise = RaiseSolution::new(m, t_go)?;
        let active = ActiveSolution { solution: PhaseASolution::Raise(raise), t_k: t, xi_k: m.xi };
        self.activate(active);
        Ok(Some(PhaseASample::Solved(active)))
    }

    /// Ends the raise started at `t0` at time t, adding its burn to `raised_s`.
    fn end_raise(&mut self, t: f64, t0: f64) {
        self.raise_started = None;
        *self.raised_s.get_or_insert(0.0) += t - t0;
    }

    /// The mid-course coast's check (model §13.4, [`crate::ignition::RecoastParams`]): the
    /// reach predicted from this measurement with the thrust measured since ignition
    /// ([`predict_reach`]). The site beyond it by more than `threshold_m`: the coast
    /// that follows (its ignition when the site is `margin_m` beyond the reach);
    /// short of it by more than `max_short_m`: the site is given up
    /// ([`FlightComputer::abandon_site`]); else `None` and phase (a) targets the site.
    fn recoast_probe(
        &mut self,
        target: &SiteTarget,
        t: f64,
        m: &DescentMeasurement,
    ) -> Result<Option<CoastGuidance>, GuidanceError> {
        let p = &target.ignition.recoast;
        let problem = self.target.optimal_problem(m, TiltLimit::NONE);
        let Ok(pred) = predict_reach(&reach_solver(), &problem, None, self.target.radius) else {
            return Ok(None);
        };
        let excess = pred.site_excess(m.xi, target.site.xi_at(t), target.site.rate, self.target.radius);
        if excess > p.threshold_m {
            // No raise after a braking arc (a latest ignition then gives the site up).
            let params = IgnitionParams { margin_m: p.margin_m, ..target.ignition }.without_raise_ahead();
            let hover = self.target.x_f - self.target.radius;
            return Ok(Some(CoastGuidance::new(params, hover, self.target.dt)?));
        }
        if excess < -p.max_short_m {
            self.abandon_site(SiteAbandon::ShortOfReach);
        }
        Ok(None)
    }

    /// A phase (a) sample to the site (model §13.3): the law's site problem to the aim point,
    /// the site shifted by the free-range finish's predicted miss ([`FlightComputer::finish_miss`],
    /// fed back at every sample, with the optimal law). With either law, an arc that passes more
    /// than [`DIP_TOLERANCE`] below the hover point before its end (a stretched arc has no
    /// altitude constraint and may dive into the ground: the optimal law's extremal, the flat
    /// law's arc by its bound or else its closed form at the inner ends of
    /// [`crate::phase_a::DIVE_NODES`] intervals, [`PhaseAGuidance::site_arc_dips`]) gives the site up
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
            let (a, b) = (s.thrust_direction(0.0), w.thrust_direction(0.0));
            if libm::atan2(a.0 * b.1 - a.1 * b.0, a.0 * b.0 + a.1 * b.1).abs() > MAX_TURN {
                self.site_finish = true;
                return self.phase_a.solve(&self.target, m, warm);
            }
        }
        let floor = self.target.x_f - DIP_TOLERANCE;
        if self.phase_a.site_arc_dips(&solution, &self.target, &aim, t, m, floor) {
            self.abandon_site(SiteAbandon::ArcDives);
            return self.phase_a.solve(&self.target, m, warm);
        }
        if let PhaseASolution::Optimal(s) = solution
            && let Some(d) = self.finish_miss(&s, t, m, target)
        {
            self.aim_m -= d;
        }
        Ok(solution)
    }

    /// The miss at the hover point, surface m, of the free-range finish that follows `solution`
    /// (solved at time t from `m`): its state `target.horizon` before its end, and the
    /// free-range problem solved from there, warm from the last sample's prediction and on its
    /// Jacobian (its start, `target.horizon` before the end, moves little from sample to
    /// sample: [`OptimalGuidance::solve_near`]), else from the
    /// solution's own costates there, with residuals within [`PREDICTION_TOLERANCE`] (a
    /// millimetre at the hover point moves the predicted miss by about as much). `None` when it
    /// cannot be predicted.
    fn finish_miss(
        &mut self,
        s: &OptimalSolution,
        t: f64,
        m: &DescentMeasurement,
        target: &SiteTarget,
    ) -> Option<f64> {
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
        let (free, jacobian) = match self.finish_warm {
            Some((w, j)) => optimal
                .solve_near(&problem, Some(w), Some(j))
                .or_else(|_| optimal.solve_near(&problem, Some(s.shifted(tau)), None)),
            None => optimal.solve_near(&problem, Some(s.shifted(tau)), None),
        }
        .ok()?;
        self.finish_warm = Some((free.guess(), jacobian));
        let end = free.state(free.t_f);
        let d = self.target.radius * (mh.xi + end.dxi - target.site.xi_at(t + tau + free.t_f));
        d.is_finite().then_some(d)
    }

    /// Phase (b) guidance sample (paper Sect. 3.2): engine and side-jet allocation for the next
    /// interval; the flight software remembers the engine command for its hysteresis. With
    /// thrust estimation the thrust it predicts with, and with delay identification the delays
    /// ([`FlightComputer::engine_delays`]), are set first (only here, where they are used; the
    /// error names a value out of its bound).
    ///
    /// Worst case: constant work, that of [`BangOffBang::command`] (no loop).
    pub fn phase_b_sample(&mut self, m: &DescentMeasurement) -> Result<BangOffBangCommand, GncError> {
        self.phase_b_command(m, 0.0, None)
    }

    /// Phase (b) guidance sample at time t: [`FlightComputer::phase_b_sample`], and with a
    /// landing site the hold of model §13.5: the along-track estimate of the downrange error
    /// e (position less the site's, surface metres, positive beyond it) is propagated from the
    /// previous sample on the measured velocity, de/dt = R_M (v_t / r - omega_M), and updated by
    /// this sample's fix R_M (xi - xi_site(t)) ([`AlongTrackEstimator`]); step 5 then tracks
    /// v_ref = [`reference_velocity`] of the estimate at the measured altitude. Without a site
    /// it is [`FlightComputer::phase_b_sample`], bit for bit.
    ///
    /// Errors: those of [`FlightComputer::phase_b_sample`], and `t` not finite or before the
    /// previous sample's (named).
    ///
    /// Worst case: constant work, [`FlightComputer::phase_b_sample`]'s and a scalar filter step.
    pub fn phase_b_sample_at(
        &mut self,
        t: f64,
        m: &DescentMeasurement,
    ) -> Result<BangOffBangCommand, GncError> {
        let v_ref = match self.hold_site {
            None => 0.0,
            Some(target) => {
                m.validate()?;
                GncError::finite("t", t)?;
                let radius = self.target.radius;
                let fix = radius * (m.xi - target.site.xi_at(t));
                let rate = radius * (m.v_t / m.r - target.site.rate);
                let mut estimate = match self.site_estimate {
                    None => SiteEstimate {
                        estimator: AlongTrackEstimator::new(fix, target.along_track)?,
                        t,
                        hover: if target.hold.hovers() && libm::fabs(fix) <= target.hold.hover_range_m {
                            Hover::Holding { since: t }
                        } else {
                            Hover::Done { duration: 0.0 }
                        },
                    },
                    Some(mut e) => {
                        if t < e.t {
                            return Err(GncError {
                                name: "t",
                                value: t,
                                bound: ">= the previous phase (b) sample's time",
                            });
                        }
                        e.estimator.propagate(rate, t - e.t)?;
                        e.t = t;
                        e
                    }
                };
                estimate.estimator.fix(fix)?;
                let e = estimate.estimator.position();
                let hold = &target.hold;
                if let Hover::Holding { since } = estimate.hover
                    && ((libm::fabs(e) <= hold.hover_release_m
                        && estimate.estimator.sigma() <= hold.hover_release_m
                        && libm::fabs(rate) <= hold.max_speed_m_s
                        && libm::cos(m.psi - m.xi) >= self.bang_off_bang.params().r11_vertical)
                        || t - since >= hold.hover_limit_s)
                {
                    estimate.hover = Hover::Done { duration: t - since };
                }
                self.site_estimate = Some(estimate);
                if let Hover::Holding { .. } = estimate.hover {
                    let v_ref = hover_velocity(e, hold);
                    return self.phase_b_command(m, v_ref, Some(hold.hover_altitude_m));
                }
                reference_velocity(e, m.r - radius, hold)?
            }
        };
        self.phase_b_command(m, v_ref, None)
    }

    /// How long the raises of a latest ignition burned, s ([`crate::raise`]): the time so far
    /// while one burns, `None` without a raise.
    pub fn raise_duration(&self, t: f64) -> Option<f64> {
        match (self.raised_s, self.raise_started) {
            (done, Some(t0)) => Some(done.unwrap_or(0.0) + (t - t0)),
            (done, None) => done,
        }
    }

    /// How long phase (b) hovered to the site, s ([`SiteHoldParams::hover_altitude_m`]): 0
    /// without a hover, the time so far while it hovers, `None` before phase (b) and without a
    /// site.
    pub fn hover_duration(&self, t: f64) -> Option<f64> {
        self.site_estimate.map(|e| match e.hover {
            Hover::Holding { since } => t - since,
            Hover::Done { duration } => duration,
        })
    }

    /// The downrange error the flight software believes, m (its position less the site's,
    /// surface metres, positive beyond it): phase (b)'s along-track estimate once it runs, `None`
    /// before and without a site.
    pub fn site_error_estimate(&self) -> Option<f64> {
        self.site_estimate.map(|e| e.estimator.position())
    }

    /// Phase (b)'s command with step 5 tracking `v_ref` ([`BangOffBang::command_with_reference`]).
    /// With `hover` = Some(h), the hover at h m ([`BangOffBang::hover_command`]).
    fn phase_b_command(
        &mut self,
        m: &DescentMeasurement,
        v_ref: f64,
        hover: Option<f64>,
    ) -> Result<BangOffBangCommand, GncError> {
        if self.thrust.enabled() {
            self.bang_off_bang.set_thrust(self.thrust.thrust())?;
        }
        if self.delays.enabled() {
            let (ignition, shutdown) = self.engine_delays();
            self.bang_off_bang.set_engine_delays(ignition, shutdown)?;
        }
        let cmd = match hover {
            None => self.bang_off_bang.command_with_reference(m, self.engine_on, v_ref)?,
            Some(h) => self.bang_off_bang.hover_command(m, self.engine_on, v_ref, h)?,
        };
        self.engine_on = cmd.main_engine_on;
        Ok(cmd)
    }

    /// Makes `active` the solution in force (with the flat law's site solution, its primer's
    /// (sin phi, cos phi) for the attitude commands).
    fn activate(&mut self, active: ActiveSolution) {
        if let PhaseASolution::FlatSite(s) = active.solution {
            self.primer0 = libm::sincos(s.phi);
        }
        self.active = Some(active);
    }

    /// Commanded attitude at time t: the phase (a) closed form in its frozen frame, or vertical in
    /// phase (b) (psi_c = xi, psi_c' = v_t / r, psi_c'' = 0).
    ///
    /// Worst case: constant work, one `atan` (Eq. 15) and no loop.
    pub fn attitude_command(&self, t: f64, m: &DescentMeasurement, phase_b: bool) -> AttitudeCommand {
        match (phase_b, self.active) {
            (false, Some(ActiveSolution { solution: PhaseASolution::FlatSite(s), t_k, xi_k })) => {
                s.attitude_command_from(self.primer0, xi_k, t - t_k)
            }
            (false, Some(active)) => active.solution.attitude_command(active.xi_k, t - active.t_k),
            _ => AttitudeCommand { psi: m.xi, psi_dot: m.v_t / m.r, psi_ddot: 0.0 },
        }
    }

    /// One control cycle at time t (paper Eqs. 21-25): adaptive torque command, adaptation over
    /// the cycle (skipped while the command saturates the jets, when configured), and its PWM
    /// pulse with the jet thrust the flight software expects at t.
    ///
    /// Worst case: constant work, no loop: [`FlightComputer::attitude_command`], one `exp`
    /// (blow-down), [`AdaptiveAttitude::step_with_limit`] (two `fmod`) and [`Pwm::modulate`].
    pub fn control_cycle(&mut self, t: f64, m: &DescentMeasurement, phase_b: bool) -> ControlOutput {
        let command = self.attitude_command(t, m, phase_b);
        self.control_cycle_to(t, m, command)
    }

    /// One control cycle at time t towards a given attitude command (the hold of a coast before
    /// ignition, model §13): [`FlightComputer::control_cycle`] with `command` in place of the
    /// phase's own. Constant work, as there.
    pub fn control_cycle_to(
        &mut self,
        t: f64,
        m: &DescentMeasurement,
        command: AttitudeCommand,
    ) -> ControlOutput {
        let jet_thrust = self.jet_thrust0 * libm::exp(-t / self.jet_tau);
        if self.control.projects_inertia() {
            let (lo, hi) = self.control.inertia_bounds(self.inertia_zz * m.mass / self.initial_mass);
            self.attitude.project_inertia(lo, hi);
        }
        let limit = if self.control.freeze_adaptation_when_saturated {
            self.pwm.max_torque(jet_thrust)
        } else {
            f64::INFINITY
        };
        let torque = self.attitude.step_with_limit(m.psi, m.psi_dot, &command, self.pwm.duty_cycle, limit);
        let pulse = self.pwm.modulate(torque, jet_thrust);
        ControlOutput { command, torque, pulse }
    }
}
