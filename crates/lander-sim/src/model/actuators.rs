//! The truth side of the actuators (model §2): what the main engine and the side jets do with
//! the flight computer's commands. [`CycleSegments`] turns one control cycle's commands (the
//! engine state, the PWM pulse, the phase (b) jet allocation) into segments of constant actuator
//! state whose ends are exact switch events of the integrator; [`ActuatorModel::loads`] gives
//! the forces, torque and mass flow of an actuator state.

use gnc_core::{JetAllocation, PwmPulse};

use crate::config::Config;
use crate::model::error_model::ErrorDraws;

/// The main engine's delays of a run (model §11), s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EngineDelays {
    /// From an on command to thrust.
    pub ignition: f64,
    /// From an off command to no thrust.
    pub shutdown: f64,
}

impl EngineDelays {
    /// The configured delays times `error_scale`.
    pub fn of(cfg: &Config, error_scale: f64) -> Self {
        EngineDelays {
            ignition: cfg.actuators.ignition_delay * error_scale,
            shutdown: cfg.actuators.shutdown_delay * error_scale,
        }
    }
}

/// What the side jets do over a segment (model §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Jets {
    /// No jet fires.
    Off,
    /// A pair fires as a couple: torque `sign` * D F_SJ, no net force.
    Torque(i8),
    /// The pair on one side fires: force 2 F_SJ along `sign` * y_b, no torque.
    Translation(i8),
}

impl Jets {
    /// Integer code used in history files: 0 off, +/-1 torque pair, +/-2 translation along +/-y_b.
    pub fn code(self) -> i8 {
        match self {
            Jets::Off => 0,
            Jets::Torque(s) => s.signum(),
            Jets::Translation(s) => 2 * s.signum(),
        }
    }
}

/// Actuator state held constant over an integration segment.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Actuators {
    /// Main engine burning.
    pub main_engine: bool,
    /// Side jets.
    pub jets: Jets,
}

impl Actuators {
    /// Everything off (a coasting arc).
    pub const COAST: Actuators = Actuators { main_engine: false, jets: Jets::Off };

    /// Whether the state's forces depend on the attitude: the main engine burns or the side
    /// jets translate (a torque couple and a coast apply no force).
    #[inline]
    pub fn has_force(self) -> bool {
        self.main_engine || matches!(self.jets, Jets::Translation(_))
    }
}

/// Forces in the (r_hat, t_hat) frame, torque about the centre of mass and mass flow of an
/// actuator state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Loads {
    /// Radial force, N.
    pub f_r: f64,
    /// Transverse force, N.
    pub f_t: f64,
    /// Torque about z_b, N m.
    pub torque: f64,
    /// Mass flow out of the vehicle, kg/s (positive).
    pub mass_flow: f64,
}

/// The true main engine and side jets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorModel {
    /// Main-engine thrust T, N.
    pub thrust: f64,
    /// Main-engine exhaust velocity c_M, m/s.
    pub c_main: f64,
    /// Side-jet thrust at t = 0, N.
    pub jet_thrust0: f64,
    /// Side-jet blow-down time constant, s.
    pub jet_tau: f64,
    /// Side-jet exhaust velocity c_SJ, m/s.
    pub c_jet: f64,
    /// Lever of the side-jet couple, the diameter D, m.
    pub diameter: f64,
    /// The thrust misalignment delta, rad (model §11): the main engine thrusts along
    /// cos(delta) x_b + sin(delta) y_b.
    pub misalignment: f64,
    /// T cos(delta): the thrust along x_b, N.
    pub axial_thrust: f64,
    /// T sin(delta): the thrust along y_b, N.
    pub lateral_thrust: f64,
    /// Torque of the burning main engine about the centre of mass, N m (model §11):
    /// T (e cos delta - L sin delta) for a lateral centre-of-mass offset e and a thrust point L
    /// behind the centre of mass; 0 for the nominal engine.
    pub engine_torque: f64,
}

impl ActuatorModel {
    /// The nominal actuators of a configuration's vehicle.
    pub fn new(cfg: &Config) -> Self {
        Self::with_errors(cfg, &ErrorDraws::default())
    }

    /// The true actuators of one run (model §11): thrust T (1 + b_T), exhaust velocity
    /// c_M (1 + b_c), side-jet thrust F_SJ (1 + b_j), the thrust misalignment delta and the
    /// centre-of-mass offset e of the run's draws.
    pub fn with_errors(cfg: &Config, e: &ErrorDraws) -> Self {
        let v = &cfg.vehicle;
        let thrust = v.thrust * (1.0 + e.thrust_bias);
        let (sin_m, cos_m) = libm::sincos(e.misalignment);
        Self {
            thrust,
            c_main: v.main_exhaust_velocity * (1.0 + e.exhaust_velocity_bias),
            jet_thrust0: v.jet_thrust * (1.0 + e.jet_thrust_bias),
            jet_tau: v.jet_blowdown_time,
            c_jet: v.jet_exhaust_velocity,
            diameter: v.diameter,
            misalignment: e.misalignment,
            axial_thrust: thrust * cos_m,
            lateral_thrust: thrust * sin_m,
            engine_torque: thrust * (e.cm_offset * cos_m - v.engine_arm * sin_m),
        }
    }

    /// The true specific force along x_b, m/s^2, of the main engine (`on`) on a vehicle of mass
    /// `mass`: what an accelerometer on the thrust axis reads (the side jets push along y_b or
    /// make a couple, nothing along x_b).
    pub fn specific_force(&self, on: bool, mass: f64) -> f64 {
        if on { self.axial_thrust / mass } else { 0.0 }
    }

    /// The blow-down factor exp(-t / tau) of the side jets at time t: F_SJ(t) = F_SJ(0) times it.
    #[inline]
    pub fn blowdown(&self, t: f64) -> f64 {
        libm::exp(-t / self.jet_tau)
    }

    /// The blow-down factor at time t when `act` fires a jet, 0 otherwise (the exponential is
    /// only evaluated when it is used).
    #[inline]
    pub fn blowdown_if_firing(&self, t: f64, act: Actuators) -> f64 {
        if act.jets == Jets::Off { 0.0 } else { self.blowdown(t) }
    }

    /// Thrust of one side jet at time t (pressurant blow-down), N.
    #[inline]
    pub fn jet_thrust(&self, t: f64) -> f64 {
        self.jet_thrust0 * self.blowdown(t)
    }

    /// Mass flow out of the vehicle, kg/s (positive): main engine plus every firing jet.
    #[inline]
    pub fn mass_flow(&self, t: f64, act: Actuators) -> f64 {
        self.mass_flow_with(act, self.blowdown_if_firing(t, act))
    }

    /// [`ActuatorModel::mass_flow`] with the blow-down factor of the instant given.
    #[inline]
    fn mass_flow_with(&self, act: Actuators, blowdown: f64) -> f64 {
        let main = if act.main_engine { self.thrust / self.c_main } else { 0.0 };
        let jets = match act.jets {
            Jets::Off => 0.0,
            Jets::Torque(_) | Jets::Translation(_) => 2.0 * (self.jet_thrust0 * blowdown) / self.c_jet,
        };
        main + jets
    }

    /// Loads of `act` at time t on a body whose x_b makes the angle d with r_hat
    /// (`sin_d`, `cos_d`): x_b = (cos d, sin d), y_b = (-sin d, cos d) in (r_hat, t_hat). The
    /// main engine thrusts along cos(delta) x_b + sin(delta) y_b with the torque
    /// T (e cos delta - L sin delta); a torque pair gives sign * D F_SJ; a translation pair
    /// 2 F_SJ along sign * y_b.
    #[inline]
    pub fn loads(&self, t: f64, act: Actuators, sin_d: f64, cos_d: f64) -> Loads {
        self.loads_with(act, sin_d, cos_d, self.blowdown_if_firing(t, act))
    }

    /// [`ActuatorModel::loads`] with the blow-down factor of the instant given
    /// ([`ActuatorModel::blowdown_if_firing`]): an RK4 step evaluates it once per distinct time.
    #[inline]
    pub fn loads_with(&self, act: Actuators, sin_d: f64, cos_d: f64, blowdown: f64) -> Loads {
        let mut f_r = 0.0;
        let mut f_t = 0.0;
        let mut torque = 0.0;
        if act.main_engine {
            if self.engine_torque == 0.0 && self.misalignment == 0.0 {
                f_r += self.thrust * cos_d;
                f_t += self.thrust * sin_d;
            } else {
                // T cos(delta) x_b + T sin(delta) y_b.
                let (t_x, t_y) = (self.axial_thrust, self.lateral_thrust);
                f_r += t_x * cos_d - t_y * sin_d;
                f_t += t_x * sin_d + t_y * cos_d;
                torque += self.engine_torque;
            }
        }
        let f_jet = self.jet_thrust0 * blowdown;
        match act.jets {
            Jets::Off => {}
            Jets::Torque(sign) => torque += f64::from(sign) * self.diameter * f_jet,
            Jets::Translation(sign) => {
                let f = 2.0 * f_jet * f64::from(sign);
                f_r -= f * sin_d;
                f_t += f * cos_d;
            }
        }
        Loads { f_r, f_t, torque, mass_flow: self.mass_flow_with(act, blowdown) }
    }
}

/// One control cycle [t_c, cycle_end] as at most three segments of constant side-jet state,
/// each given by its end time (exact switch events: a PWM switch-off, the end of a 5(c)
/// attitude window).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleSegments {
    segments: [(f64, Jets); 3],
    count: usize,
}

impl CycleSegments {
    /// The segments of the cycle starting at `t_c` and ending at `cycle_end`: the PWM `pulse`
    /// of the cycle, fired from its start, under the jet `allocation` of the phase (b)
    /// interval that started at `interval_start` and lasts `dt_b` (phase (a): attitude).
    pub fn new(
        t_c: f64,
        cycle_end: f64,
        pulse: PwmPulse,
        allocation: JetAllocation,
        interval_start: f64,
        dt_b: f64,
    ) -> Self {
        let mut s = CycleSegments { segments: [(0.0, Jets::Off); 3], count: 0 };
        let pulse_end = t_c + pulse.on_time;
        let pulse_jets =
            if pulse.on_time > 0.0 && pulse.sign != 0 { Jets::Torque(pulse.sign) } else { Jets::Off };
        match allocation {
            JetAllocation::Attitude => {
                s.push(pulse_end, cycle_end, pulse_jets);
                s.push(cycle_end, cycle_end, Jets::Off);
            }
            JetAllocation::Translation { direction } => {
                s.push(cycle_end, cycle_end, Jets::Translation(sign(direction)))
            }
            JetAllocation::Off => s.push(cycle_end, cycle_end, Jets::Off),
            JetAllocation::Split { attitude_fraction, direction } => {
                let window_end = interval_start + attitude_fraction * dt_b;
                if window_end >= cycle_end {
                    s.push(pulse_end, cycle_end, pulse_jets);
                    s.push(cycle_end, cycle_end, Jets::Off);
                } else if window_end <= t_c {
                    s.push(cycle_end, cycle_end, Jets::Translation(sign(direction)));
                } else {
                    s.push(pulse_end.min(window_end), cycle_end, pulse_jets);
                    s.push(window_end, cycle_end, Jets::Off);
                    s.push(cycle_end, cycle_end, Jets::Translation(sign(direction)));
                }
            }
        }
        s
    }

    fn push(&mut self, end: f64, cycle_end: f64, jets: Jets) {
        self.segments[self.count] = (end.min(cycle_end), jets);
        self.count += 1;
    }

    /// (end time, jets) of each segment, in order.
    pub fn iter(&self) -> impl Iterator<Item = (f64, Jets)> + '_ {
        self.segments[..self.count].iter().copied()
    }
}

/// The main engine's true state under its commands (model §11): thrust starts
/// `ignition` seconds after an on command and stops `shutdown` seconds after an off command.
/// The transition is an exact event of the integrator ([`MainEngine::next_switch`]). Delays
/// shorter than phase_b.dt (validated) leave at most one transition pending.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MainEngine {
    on: bool,
    pending: Option<(f64, bool)>,
    delays: EngineDelays,
}

impl MainEngine {
    /// The engine commanded on at t = 0: burning from `delays.ignition`.
    pub fn new(delays: EngineDelays) -> Self {
        let mut engine = MainEngine { on: false, pending: None, delays };
        engine.command(0.0, true);
        engine
    }

    /// The engine off, not commanded (a coast before ignition, model §13).
    pub fn off(delays: EngineDelays) -> Self {
        MainEngine { on: false, pending: None, delays }
    }

    /// Whether the engine thrusts now.
    pub fn on(&self) -> bool {
        self.on
    }

    /// A command at time `t`: the engine follows after its delay (at once without one). A
    /// command equal to the state in force cancels a pending transition.
    pub fn command(&mut self, t: f64, on: bool) {
        if on == self.on {
            self.pending = None;
            return;
        }
        let delay = if on { self.delays.ignition } else { self.delays.shutdown };
        if delay > 0.0 {
            self.pending = Some((t + delay, on));
        } else {
            self.on = on;
            self.pending = None;
        }
    }

    /// The time of the pending transition if it falls strictly inside (`t`, `end`).
    pub fn next_switch(&self, t: f64, end: f64) -> Option<f64> {
        self.pending.map(|(at, _)| at).filter(|at| *at > t && *at < end)
    }

    /// Applies the pending transition if it is due at time `t`.
    pub fn settle(&mut self, t: f64) {
        if let Some((at, on)) = self.pending
            && at <= t
        {
            self.on = on;
            self.pending = None;
        }
    }
}

fn sign(direction: f64) -> i8 {
    if direction < 0.0 { -1 } else { 1 }
}

#[cfg(test)]
mod tests {
    use super::*;

    const NO_PULSE: PwmPulse = PwmPulse::NONE;

    #[test]
    fn attitude_fires_the_pulse_from_the_start_of_the_cycle() {
        let pulse = PwmPulse { on_time: 0.03, sign: -1 };
        let s: Vec<_> =
            CycleSegments::new(1.0, 1.1, pulse, JetAllocation::Attitude, 0.0, 0.2).iter().collect();
        assert_eq!(s, [(1.03, Jets::Torque(-1)), (1.1, Jets::Off)]);
        let none: Vec<_> =
            CycleSegments::new(1.0, 1.1, NO_PULSE, JetAllocation::Attitude, 0.0, 0.2).iter().collect();
        assert_eq!(none, [(1.0, Jets::Off), (1.1, Jets::Off)]);
    }

    #[test]
    fn a_split_interval_fires_attitude_then_translation() {
        let pulse = PwmPulse { on_time: 0.1, sign: 1 };
        let split = JetAllocation::Split { attitude_fraction: 0.75, direction: -1.0 };
        // Interval [0, 0.2]: attitude until 0.15. First cycle [0, 0.1]: attitude only.
        let first: Vec<_> = CycleSegments::new(0.0, 0.1, pulse, split, 0.0, 0.2).iter().collect();
        assert_eq!(first, [(0.1, Jets::Torque(1)), (0.1, Jets::Off)]);
        // Second cycle [0.1, 0.2]: the pulse cut at the window's end, then translation.
        let second: Vec<_> = CycleSegments::new(0.1, 0.2, pulse, split, 0.0, 0.2).iter().collect();
        assert_eq!(
            second,
            [
                (0.15000000000000002, Jets::Torque(1)),
                (0.15000000000000002, Jets::Off),
                (0.2, Jets::Translation(-1))
            ]
        );
        // A window that ended before the cycle: translation for the whole cycle.
        let early = JetAllocation::Split { attitude_fraction: 0.25, direction: 1.0 };
        let late: Vec<_> = CycleSegments::new(0.1, 0.2, pulse, early, 0.0, 0.2).iter().collect();
        assert_eq!(late, [(0.2, Jets::Translation(1))]);
    }

    #[test]
    fn translation_and_off_hold_for_the_cycle() {
        let t = JetAllocation::Translation { direction: 1.0 };
        assert_eq!(
            CycleSegments::new(0.0, 0.1, NO_PULSE, t, 0.0, 0.2).iter().collect::<Vec<_>>(),
            [(0.1, Jets::Translation(1))]
        );
        assert_eq!(
            CycleSegments::new(0.0, 0.1, NO_PULSE, JetAllocation::Off, 0.0, 0.2).iter().collect::<Vec<_>>(),
            [(0.1, Jets::Off)]
        );
    }

    #[test]
    fn torque_mode_gives_no_force_and_translation_mode_no_torque() {
        let m = ActuatorModel::new(&Config::default());
        let (sin_d, cos_d) = (0.3f64.sin(), 0.3f64.cos());
        let torque = m.loads(0.0, Actuators { main_engine: false, jets: Jets::Torque(1) }, sin_d, cos_d);
        assert_eq!((torque.f_r, torque.f_t), (0.0, 0.0));
        assert_eq!(torque.torque, 2.0 * 200.0);
        let tr = m.loads(0.0, Actuators { main_engine: false, jets: Jets::Translation(1) }, sin_d, cos_d);
        assert_eq!(tr.torque, 0.0);
        assert!(((tr.f_r * tr.f_r + tr.f_t * tr.f_t).sqrt() - 400.0).abs() < 1e-9);
        assert!((tr.mass_flow - 400.0 / 2158.0).abs() < 1e-15);
    }

    #[test]
    fn the_engine_follows_its_commands_after_the_delays() {
        let delays = EngineDelays { ignition: 0.03, shutdown: 0.02 };
        let mut e = MainEngine::new(delays);
        assert!(!e.on());
        assert_eq!(e.next_switch(0.0, 0.1), Some(0.03));
        assert_eq!(e.next_switch(0.0, 0.03), None, "a switch at the end of a segment is not inside it");
        e.settle(0.03);
        assert!(e.on());
        e.command(1.0, false);
        assert!(e.on(), "still burning during the shutdown delay");
        assert_eq!(e.next_switch(1.0, 1.1), Some(1.02));
        e.settle(1.02);
        assert!(!e.on());
        // A command back to the state in force cancels the pending transition.
        e.command(2.0, true);
        e.command(2.01, false);
        assert_eq!(e.next_switch(2.01, 3.0), None);
        assert!(!e.on());
        // Without delays the engine follows at once.
        let mut ideal = MainEngine::new(EngineDelays::default());
        assert!(ideal.on());
        ideal.command(5.0, false);
        assert!(!ideal.on());
        assert_eq!(ideal.next_switch(0.0, 10.0), None);
    }

    #[test]
    fn misalignment_and_offset_turn_the_thrust_and_make_a_torque() {
        let mut cfg = Config::default();
        cfg.vehicle.engine_arm = 0.9;
        let e =
            ErrorDraws { misalignment: 0.01, cm_offset: 0.004, thrust_bias: 0.02, ..ErrorDraws::default() };
        let m = ActuatorModel::with_errors(&cfg, &e);
        let d: f64 = 0.3;
        let burn = Actuators { main_engine: true, jets: Jets::Off };
        let l = m.loads(0.0, burn, d.sin(), d.cos());
        let t = 4730.0 * 1.02;
        assert!((l.f_r - t * (d + 0.01).cos()).abs() < 1e-9);
        assert!((l.f_t - t * (d + 0.01).sin()).abs() < 1e-9);
        assert!((l.torque - t * (0.004 * 0.01f64.cos() - 0.9 * 0.01f64.sin())).abs() < 1e-9);
        assert!((l.mass_flow - t / 3000.0).abs() < 1e-15);
        let coast = m.loads(0.0, Actuators::COAST, d.sin(), d.cos());
        assert_eq!(coast.torque, 0.0, "no disturbance torque without the engine");
        // A translation pair pushes along the body's y_b, not along the misaligned thrust.
        let both =
            m.loads(0.0, Actuators { main_engine: true, jets: Jets::Translation(1) }, d.sin(), d.cos());
        let f_jets = 2.0 * m.jet_thrust(0.0);
        assert!((both.f_r - (t * (d + 0.01).cos() - f_jets * d.sin())).abs() < 1e-9);
        assert!((both.f_t - (t * (d + 0.01).sin() + f_jets * d.cos())).abs() < 1e-9);
    }
}
