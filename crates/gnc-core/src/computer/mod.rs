//! The flight computer (model §6): the descent's timeline. It owns the flight software's state
//! (the phase (a) solution in force, the site and its estimates, the adaptive estimates, the
//! last engine command) and steps from one mode to the next; each mode's decisions are in a
//! file of their own beside this one. It takes measurements and returns commands; the caller (a
//! simulator, or flight hardware) calls it at the modes' rates:
//!
//! ```text
//!  t = 0                 ignition                         hover point (50 m)           touchdown
//!  |-- coast --|- raise -|-- coast --|------ phase (a) ------|---- hover ----|-- phase (b) --|
//!   coast_sample          phase_a_sample                     phase_b_sample_at
//!   every dt_a            every dt_a (and the raise's end)   every dt_b
//!   coast_control_cycle   control_cycle, every duty cycle, in every mode but the coast
//!   accelerometer_sample  after every control cycle (with thrust or delay estimation)
//! ```
//!
//! | mode | entered | left | decisions |
//! |---|---|---|---|
//! | [`Mode::Coast`] | t = 0, with a site ([`FlightComputer::with_site`]); a raise's end; the mid-course coast's check | the ignition the coast schedules | [`coast`]: when to ignite, the raise or the site given up at a latest ignition |
//! | [`Mode::Raise`] | an ignition for the raise | the sink arrested | [`raise`]: the vertical burn's length |
//! | [`Mode::PhaseA`] | t = 0 without a site; an ignition | the hover point (the caller's phase change) | [`phase_a`]: the law's solve, free range or to the site, and its checks |
//! | [`Mode::Hover`] | phase (b)'s first sample, far from the site | the estimate within the release radius | [`hover`]: hold the altitude, translate to the site |
//! | [`Mode::PhaseB`] | phase (b)'s first sample; the hover's end | touchdown | [`phase_b`]: the bang-off-bang command and the site hold |
//!
//! The control cycle ([`attitude`]) and the engine's estimators ([`estimators`]) run in every
//! mode; [`params`] is the configuration, [`site`] the landing site as the computer targets it.

mod attitude;
mod coast;
mod estimators;
mod hover;
mod params;
mod phase_a;
mod phase_b;
mod raise;
mod site;

pub use attitude::ControlOutput;
pub use params::{FlightComputerParams, MoonModel, VehicleModel};
pub use phase_a::{ActiveSolution, PhaseASample};
pub use site::{SiteAbandon, SiteGivenUp, SiteTarget};

use crate::control::adaptive::{AdaptiveAttitude, ControlParams};
use crate::control::pwm::Pwm;
use crate::error::GncError;
use crate::estimation::delays::DelayEstimator;
use crate::estimation::thrust::ThrustEstimator;
use crate::guidance::coast::ignition::CoastGuidance;
use crate::guidance::phase_a::flat::FlatGuess;
use crate::guidance::phase_a::optimal::{NearJacobian, OptimalGuess};
use crate::guidance::phase_a::{PhaseAGuidance, PhaseATarget};
use crate::guidance::phase_b::bang_off_bang::BangOffBang;

use phase_b::SiteEstimate;

/// The mode the flight computer is in: that of its last guidance sample (see the module's
/// table).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// Coasting before an ignition, with a landing site ([`FlightComputer::coast_sample`]).
    Coast,
    /// The raise of a sinking start ([`crate::guidance::coast::raise`]).
    Raise,
    /// Phase (a) ([`FlightComputer::phase_a_sample`]).
    PhaseA,
    /// Phase (b)'s hover to the site ([`FlightComputer::phase_b_sample_at`]).
    Hover,
    /// Phase (b) ([`FlightComputer::phase_b_sample`], [`FlightComputer::phase_b_sample_at`]).
    PhaseB,
}

impl Mode {
    /// Its name in the records: `coast`, `raise`, `phase_a`, `hover`, `phase_b`.
    pub const fn name(self) -> &'static str {
        match self {
            Mode::Coast => "coast",
            Mode::Raise => "raise",
            Mode::PhaseA => "phase_a",
            Mode::Hover => "hover",
            Mode::PhaseB => "phase_b",
        }
    }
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
    /// its attitude commands ([`crate::guidance::phase_a::flat_site::FlatSiteSolution::attitude_command_from`]).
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
    /// ([`FlightComputer::predict_finish`]), the warm start of the next.
    finish_warm: Option<(OptimalGuess, NearJacobian)>,
    /// The flat law's last prediction of the free-range finish
    /// ([`PhaseAGuidance::flat_site_handover`]), the warm start of the next.
    flat_finish_warm: Option<FlatGuess>,
    /// Phase (a) flies the free-range finish from now on (the site problem failed late).
    site_finish: bool,
    /// The last ignition time, s (from the coast's decision).
    ignited_at: Option<f64>,
    /// The mid-course coast's check is still to come.
    recoast_pending: bool,
    /// The raise in progress: when it started, s ([`crate::guidance::coast::raise`]).
    raise_started: Option<f64>,
    /// The raises' burn time so far, s (those that ended), `None` before the first.
    raised_s: Option<f64>,
    /// Whether phase (a) has flown a braking arc (a law's solution): a latest ignition after
    /// one (the coast that follows a mid-course coast's cut) does not raise.
    braked: bool,
    /// Why the site was given up, if it was.
    abandoned: Option<SiteGivenUp>,
    /// The mode of the last guidance sample.
    mode: Mode,
    /// The time of the last timed call, s (-inf before the first).
    clock: f64,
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
            flat_finish_warm: None,
            site_finish: false,
            ignited_at: None,
            recoast_pending: false,
            raise_started: None,
            braked: false,
            raised_s: None,
            abandoned: None,
            mode: Mode::PhaseA,
            clock: f64::NEG_INFINITY,
        })
    }

    /// This flight computer with a landing site (model §13). Phase (a) targets it
    /// ([`PhaseAGuidance::solve_site`] at every sample instead of the free-range solve) while
    /// the solution in force has more than `target.horizon` seconds to go; the last samples
    /// solve the free-range problem, whose end is then within metres of the site, for a hover
    /// state the fixed-downrange problem's terminal steering does not disturb. Phase (b) holds
    /// the site ([`FlightComputer::phase_b_sample_at`]). Before them the vehicle coasts and the
    /// flight computer decides when to ignite ([`FlightComputer::coast_sample`]). Errors name
    /// the field out of its bound (`site_xi_0` and `site_rate` finite, `horizon` finite and >= 0,
    /// and those of
    /// [`SiteHoldParams::check`], [`AlongTrackParams::check`] and [`IgnitionParams::check`]).
    pub fn with_site(mut self, target: SiteTarget) -> Result<Self, GncError> {
        GncError::finite("site_xi_0", target.site.xi_0)?;
        GncError::finite("site_rate", target.site.rate)?;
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
        self.mode = Mode::Coast;
        Ok(self)
    }

    /// The mode the flight computer is in: that of its last guidance sample ([`Mode`]).
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Checks the time `t` of a call, s from t = 0 (periselenium): finite, within
    /// [0, [`MAX_TIME`]], and not before the last timed call's. The error names `t`; nothing
    /// changes. Every timed sample checks its time so; a refused call leaves the flight computer
    /// as it was.
    #[inline]
    pub fn check_time(&self, t: f64) -> Result<(), GncError> {
        if !(0.0..=MAX_TIME).contains(&t) {
            return Err(GncError { name: "t", value: t, bound: "finite, >= 0 and <= 1e7 s" });
        }
        if t < self.clock {
            return Err(GncError { name: "t", value: t, bound: ">= the last call's time" });
        }
        Ok(())
    }
}

/// The largest time a call of the flight computer may carry, s (about 116 days from t = 0; a
/// descent takes minutes).
pub const MAX_TIME: f64 = 1e7;
