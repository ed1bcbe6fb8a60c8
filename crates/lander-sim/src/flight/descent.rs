//! One descent: the truth model integrated by fixed-step RK4 between events (model §6), with the
//! flight software sampled at its rates.
//!
//! Events: every control/PWM cycle start (the guidance samples fall on them), every PWM switch-off
//! instant and the end of an attitude window of step 5(c) (exact, never rounded to a step), the
//! phase change, and touchdown (found by root finding inside the last step).
//!
//! With a landing site (`[target]`, model §13) the vehicle first coasts, engine off, its
//! attitude held at the ignition attitude, until the flight computer's ignition rules
//! ([`gnc_core::FlightComputer::coast_sample`]) decide; the engine, the phase (a) sample grid,
//! its navigation instants and the accelerometer's estimators start at ignition. Without a site
//! none of this runs: ignition is at t = 0.

use gnc_core::wrap_pi;
use gnc_core::{FlightComputer, GuidanceError, IgnitionDecision, JetAllocation};

use crate::model::site::Site;

use crate::config::Config;
use crate::error::{ConfigError, FailureReason};
use crate::flight::computer::{Measurement, PhaseASample, flight_computer};
use crate::flight::envelope::{EnvelopeMisses, check_envelope};
use crate::flight::fsw_log::{FswCall, FswLog};
use crate::flight::record::{Flight, GuidanceWork, HistoryRow, PhaseChange, RunRecord};
use crate::flight::touchdown::{PadVelocity, Touchdown};
use crate::model::actuators::{Actuators, CycleSegments, Jets, MainEngine};
use crate::model::draws::RunDraws;
use crate::model::dynamics::{Model, State};
use crate::model::initial::InitialState;
use crate::model::sensors::Sensors;

/// The phase of the descent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    /// The coast before ignition (with a landing site only).
    Coast,
    /// Phase (a): from periselenium to the hover point.
    A,
    /// Phase (b): from the hover point to touchdown.
    B,
}

impl Phase {
    /// The history's `phase` column: 0 = (a), 1 = (b), 2 = the coast before ignition.
    fn code(self) -> u8 {
        match self {
            Phase::Coast => 2,
            Phase::A => 0,
            Phase::B => 1,
        }
    }
}

enum Stop {
    Touchdown,
    Failed(FailureReason),
    /// The flight computer cut the engine for a mid-course coast at this time.
    Recoast(f64),
}

struct Sim<'a> {
    cfg: &'a Config,
    model: Model,
    sensors: Sensors,
    fsw: FlightComputer,
    /// The measurement of the current control cycle.
    measured: Measurement,
    /// The time of that measurement, s.
    measured_at: f64,
    t: f64,
    s: State,
    r_touchdown: f64,
    history: Option<Vec<HistoryRow>>,
    phase: Phase,
    psi_c: f64,
    torque: f64,
    main_burn_time: f64,
    jet_propellant: f64,
    /// Every call of the flight computer, when asked for.
    fsw_log: Option<&'a mut FswLog>,
    /// The landing site, if any.
    site: Option<Site>,
    /// The control cycles this run may still take.
    cycles: CycleBudget,
}

/// The bound of a run's work, enforced: the control cycles of its event loops (the coast's and
/// the descent's), at most `time_limit / duty_cycle` of them plus [`CycleBudget::RESTARTS`]
/// (the cycles of no length where a phase's grid restarts: a phase change, a raise's end, a
/// mid-course coast). A cycle past the budget is the run's failure
/// ([`FailureReason::Stalled`]): a loop that stops advancing in time (a defect) ends the run
/// instead of spinning.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct CycleBudget {
    left: u64,
    max: u64,
}

impl CycleBudget {
    /// Cycles of no length a run may take beside its time limit's.
    pub(crate) const RESTARTS: u64 = 1000;

    /// The budget of a run of `cfg`.
    pub(crate) fn of(cfg: &Config) -> Self {
        let max = (cfg.integrator.time_limit / cfg.pwm.duty_cycle).ceil() as u64 + Self::RESTARTS;
        CycleBudget { left: max, max }
    }

    /// One control cycle at time t: its failure past the budget.
    pub(crate) fn spend(&mut self, t: f64) -> Result<(), FailureReason> {
        if self.left == 0 {
            return Err(FailureReason::Stalled { t, cycles: self.max });
        }
        self.left -= 1;
        Ok(())
    }
}

/// What the event loop counts besides the state.
#[derive(Debug, Default)]
struct Counters {
    guidance_solves: u32,
    engine_switches: u32,
    guidance_work: GuidanceWork,
    guidance_fallbacks: u32,
}

impl Sim<'_> {
    /// Appends a call of the flight computer to the log, when there is one (the call is only
    /// built then: a run without a log pays one test of the `Option`).
    fn log(&mut self, call: impl FnOnce() -> FswCall) {
        if let Some(log) = self.fsw_log.as_deref_mut() {
            log.push(call());
        }
    }

    fn record(&mut self, act: Actuators) {
        if let Some(h) = self.history.as_mut() {
            let s = &self.s;
            h.push(HistoryRow {
                t: self.t,
                phase: self.phase.code(),
                altitude: s.r - self.model.radius,
                v_r: s.v_r,
                v_t_rel: s.v_t - self.cfg.moon.rotation_rate * s.r,
                psi: s.psi,
                psi_c: self.psi_c,
                rate: s.psi_dot,
                torque: self.torque,
                main_engine: act.main_engine,
                jet_mode: act.jets.code(),
                mass: s.m,
                xi: s.xi,
                measured_altitude: self.measured.r - self.model.radius,
                measured_v_r: self.measured.v_r,
                site_downrange: self.site.map(|site| site.miss(s.xi, self.t)),
                site_given_up: i8::from(self.fsw.site_given_up().is_some()),
            });
        }
    }

    /// Closed-form bookkeeping of what the actuators spent over [t0, t0 + h], and the
    /// accelerometer's integral over the step ending in state `end` (trapezoidal in 1 / m: the
    /// thrust is constant over the step and the mass linear to within the jets' blow-down, a
    /// relative error below 1e-8 over a 0.05 s step). `blowdown` holds the side jets'
    /// blow-down factors exp(-t / tau) at t0 and t0 + h ([`Model::rk4`]).
    fn account(&mut self, h: f64, act: Actuators, end: &State, blowdown: [f64; 2]) {
        if act.main_engine {
            self.main_burn_time += h;
            if self.sensors.integrates_specific_force() {
                let act = &self.model.actuators;
                let (f0, f1) = (act.specific_force(true, self.s.m), act.specific_force(true, end.m));
                self.sensors.integrate_specific_force(h, f0, f1);
            }
        }
        if act.jets != Jets::Off {
            let jets = &self.model.actuators;
            let impulse = jets.jet_thrust0 * jets.jet_tau * (blowdown[0] - blowdown[1]);
            self.jet_propellant += 2.0 * impulse / jets.c_jet;
        }
    }

    /// Integrates to `t_end` with the actuators held, in equal RK4 steps no longer than the
    /// configured maximum; stops early at touchdown or on a failure.
    fn advance(&mut self, t_end: f64, act: Actuators) -> Result<(), Stop> {
        let span = t_end - self.t;
        if span <= 0.0 {
            return Ok(());
        }
        let h_max = self.cfg.integrator.max_step;
        let n = ((span / h_max) - 1e-9).ceil().max(1.0) as u64;
        let h = span / n as f64;
        for i in 0..n {
            let t0 = self.t;
            let t1 = if i + 1 == n { t_end } else { t0 + h };
            let step = t1 - t0;
            let (next, blowdown) = self.model.rk4(t0, &self.s, act, step);
            if !next.is_finite() {
                return Err(Stop::Failed(FailureReason::NonFinite(t0)));
            }
            if next.r <= self.r_touchdown {
                let tau = self.touchdown_step(t0, act, step, next.r);
                let (end, blowdown) = self.model.rk4(t0, &self.s, act, tau);
                self.account(tau, act, &end, blowdown);
                self.s = end;
                self.t = t0 + tau;
                self.record(act);
                return Err(Stop::Touchdown);
            }
            self.account(step, act, &next, blowdown);
            self.s = next;
            self.t = t1;
            self.record(act);
            if self.s.m <= self.cfg.vehicle.dry_mass {
                return Err(Stop::Failed(FailureReason::MassDepleted(self.t)));
            }
        }
        if self.t >= self.cfg.integrator.time_limit {
            return Err(Stop::Failed(FailureReason::TimeLimit(self.t)));
        }
        Ok(())
    }

    /// Length tau in (0, h] of the RK4 step from the current state that ends at the touchdown
    /// altitude, by the Illinois variant of regula falsi on the altitude error.
    fn touchdown_step(&self, t0: f64, act: Actuators, h: f64, r_end: f64) -> f64 {
        let f = |tau: f64| self.model.rk4_step(t0, &self.s, act, tau).r - self.r_touchdown;
        let tol = self.cfg.integrator.touchdown_tolerance;
        let (mut a, mut fa) = (0.0, self.s.r - self.r_touchdown);
        let (mut b, mut fb) = (h, r_end - self.r_touchdown);
        if fa <= 0.0 {
            return 0.0;
        }
        let mut side = 0;
        for _ in 0..100 {
            let c = (a * fb - b * fa) / (fb - fa);
            let fc = f(c);
            if fc.abs() <= tol || (b - a).abs() < 1e-12 {
                return c;
            }
            if (fc > 0.0) == (fa > 0.0) {
                a = c;
                fa = fc;
                if side == -1 {
                    fb *= 0.5;
                }
                side = -1;
            } else {
                b = c;
                fb = fc;
                if side == 1 {
                    fa *= 0.5;
                }
                side = 1;
            }
        }
        b
    }

    /// The coast before ignition (model §13): control cycles of length DC from t = 0, engine off,
    /// the attitude loop holding the flight computer's ignition attitude; at every dt_a a
    /// navigation instant and a coast sample of the flight computer. Returns the ignition time
    /// (the last cycle cut there), or the run's end: `site_unreachable` when the flight computer
    /// finds the site out of reach (short of the reach at the first sample, or beyond what the
    /// targeting stretches at the coast limit).
    fn coast_to_ignition(&mut self, t0: f64, engine: &mut MainEngine) -> Result<f64, Stop> {
        let cfg = self.cfg;
        let dc = cfg.pwm.duty_cycle;
        let dt_a = cfg.phase_a.dt;
        let n_a = (dt_a / dc).round() as u64;
        let mut t_ignition: Option<f64> = None;
        self.record(Actuators { main_engine: engine.on(), jets: Jets::Off });
        let mut j: u64 = 0;
        loop {
            let t_c = t0 + j as f64 * dc;
            self.cycles.spend(t_c).map_err(Stop::Failed)?;
            self.t = t_c;
            let navigation = j.is_multiple_of(n_a);
            let m = self.sensors.measure(&self.s, navigation);
            self.measured = m;
            self.measured_at = t_c;
            // The engine is off: the accelerometer's coast samples are no observation of its
            // thrust or delays (its estimators start at ignition).
            let _ = self.sensors.accelerometer_sample(t_c);
            if navigation && t_ignition.is_none() {
                let decision = self.fsw.coast_sample(t_c, &m);
                self.log(|| FswCall::Coast { t: t_c, m, result: decision });
                match decision {
                    Ok(IgnitionDecision::Coast) => {}
                    Ok(IgnitionDecision::IgniteAt { time, .. }) if time <= t_c => return Ok(t_c),
                    Ok(IgnitionDecision::IgniteAt { time, .. }) => t_ignition = Some(time),
                    Ok(IgnitionDecision::Unreachable { excess_m }) => {
                        return Err(Stop::Failed(FailureReason::SiteUnreachable(t_c, excess_m)));
                    }
                    Err(e) => {
                        let message = e.to_string();
                        return Err(Stop::Failed(FailureReason::Guidance { t: t_c, message }));
                    }
                }
            }
            let ctl = self.fsw.coast_control_cycle(t_c, &m);
            self.log(|| FswCall::CoastControl { t: t_c, m, output: ctl });
            if !(ctl.torque.is_finite() && ctl.command.psi.is_finite()) {
                return Err(Stop::Failed(FailureReason::NonFinite(t_c)));
            }
            self.psi_c = ctl.command.psi;
            self.torque = ctl.torque;
            let cycle_end = t_ignition.map_or(t_c + dc, |t| t.min(t_c + dc));
            let segments =
                CycleSegments::new(t_c, cycle_end, ctl.pulse, JetAllocation::Attitude, 0.0, cfg.phase_b.dt);
            for (end, jets) in segments.iter() {
                // A mid-course coast starts with the engine's shutdown delay.
                loop {
                    engine.settle(self.t);
                    let switch = engine.next_switch(self.t, end);
                    self.advance(switch.unwrap_or(end), Actuators { main_engine: engine.on(), jets })?;
                    if switch.is_none() {
                        break;
                    }
                }
            }
            if t_ignition == Some(cycle_end) {
                let _ = self.sensors.accelerometer_sample(cycle_end);
                return Ok(cycle_end);
            }
            j += 1;
        }
    }

    fn phase_change(&self) -> PhaseChange {
        let s = &self.s;
        PhaseChange {
            time: self.t,
            altitude: s.r - self.model.radius,
            v_r: s.v_r,
            v_t_rel: s.v_t - self.cfg.moon.rotation_rate * s.r,
            tilt_deg: wrap_pi(s.psi - s.xi).to_degrees(),
            xi: s.xi,
        }
    }

    fn touchdown(&self) -> Touchdown {
        let s = &self.s;
        let omega_m = self.cfg.moon.rotation_rate;
        let h_cm = self.cfg.vehicle.cm_height;
        let d = self.cfg.vehicle.pad_offset;
        let (sin_d, cos_d) = libm::sincos(s.psi - s.xi);
        let v_t_rel = s.v_t - omega_m * s.r;
        let rel_rate = s.psi_dot - omega_m;
        // Pad at -h_cm x_b + y y_b; its velocity relative to the rotating surface, in (r_hat, t_hat).
        let pad = |y: f64| PadVelocity {
            v_r: s.v_r + rel_rate * (h_cm * sin_d - y * cos_d),
            v_t_rel: v_t_rel + rel_rate * (-h_cm * cos_d - y * sin_d),
        };
        Touchdown {
            time_of_flight_s: self.t,
            v_r: s.v_r,
            v_t_rel,
            tilt_deg: wrap_pi(s.psi - s.xi).to_degrees(),
            rate_deg_s: s.psi_dot.to_degrees(),
            propellant_kg: self.cfg.vehicle.mass - s.m,
            pads: [pad(0.0), pad(0.0), pad(d), pad(-d)],
        }
    }
}

/// Flies one descent from `initial` with the configuration `cfg` (validated here). An error
/// model in `cfg` draws the errors of run `index` of seed 0.
///
/// Never panics on a bad run: guidance errors, non-finite states, time-outs and crashes are
/// recorded in the returned [`RunRecord`]. Only an invalid configuration or initial state is an
/// error.
pub fn fly(
    cfg: &Config,
    index: u64,
    initial: InitialState,
    record_history: bool,
) -> Result<Flight, ConfigError> {
    cfg.validate()?;
    initial.validate(cfg)?;
    let fsw = flight_computer(cfg)?;
    let draws = RunDraws::with_initial(cfg, 0, index, 1.0, initial);
    Ok(fly_validated(cfg, index, &draws, record_history, fsw, None))
}

/// [`fly`] without re-validating (for campaigns, which validate once); every call of the flight
/// computer is appended to `fsw_log` when given.
pub(crate) fn fly_validated(
    cfg: &Config,
    index: u64,
    draws: &RunDraws,
    record_history: bool,
    fsw: FlightComputer,
    fsw_log: Option<&mut FswLog>,
) -> Flight {
    let initial = draws.initial;
    if let Err(e) = initial.validate(cfg) {
        let record =
            RunRecord::not_flown(cfg, index, draws, FailureReason::InvalidInitial(e.to_string()), &fsw);
        return Flight { record, history: record_history.then(Vec::new) };
    }
    let model = Model::with_errors(cfg, &draws.errors);
    let s = State {
        r: initial.r,
        xi: initial.xi,
        v_r: initial.v_r,
        v_t: initial.v_t,
        psi: initial.psi,
        psi_dot: initial.psi_dot,
        m: cfg.vehicle.mass,
    };
    let sensors = Sensors::new(cfg, draws);
    let sensors = if fsw.uses_accelerometer() { sensors.with_accelerometer() } else { sensors };
    let mut sim = Sim {
        cfg,
        model,
        sensors,
        fsw,
        measured: Sensors::truth(&s),
        measured_at: 0.0,
        t: 0.0,
        s,
        r_touchdown: cfg.moon.radius + cfg.vehicle.cm_height,
        history: record_history.then(|| Vec::with_capacity(16_384)),
        phase: Phase::A,
        psi_c: initial.psi,
        torque: 0.0,
        main_burn_time: 0.0,
        jet_propellant: 0.0,
        fsw_log,
        site: Site::of(cfg),
        cycles: CycleBudget::of(cfg),
    };
    let mut counters = Counters::default();
    let mut phase_change = None;
    let mut coast_s = None;
    let mut recoast_s: Option<f64> = None;
    let outcome = match cfg.target.site_downrange_km {
        None => descend(&mut sim, &mut MainEngine::new(draws.delays), 0.0, &mut counters, &mut phase_change),
        Some(_) => {
            let mut engine = MainEngine::off(draws.delays);
            let mut t_coast = 0.0;
            loop {
                sim.phase = Phase::Coast;
                match sim.coast_to_ignition(t_coast, &mut engine) {
                    Ok(t_ignition) => {
                        if coast_s.is_none() {
                            coast_s = Some(t_ignition);
                        } else {
                            *recoast_s.get_or_insert(0.0) += t_ignition - t_coast;
                        }
                        sim.phase = Phase::A;
                        engine.command(t_ignition, true);
                        match descend(&mut sim, &mut engine, t_ignition, &mut counters, &mut phase_change) {
                            Stop::Recoast(t) => {
                                engine.command(t, false);
                                t_coast = t;
                            }
                            stop => break stop,
                        }
                    }
                    Err(stop) => break stop,
                }
            }
        }
    };
    let (success, failure, touchdown, envelope_misses) = match outcome {
        Stop::Touchdown => {
            let td = sim.touchdown();
            match check_envelope(cfg, &td) {
                Ok(()) => (true, None, Some(td), EnvelopeMisses::NONE),
                Err((why, misses)) => (false, Some(FailureReason::Crash(why)), Some(td), misses),
            }
        }
        Stop::Failed(reason) => (false, Some(reason), None, EnvelopeMisses::NONE),
        // Only a flight computer with a site cuts the engine mid-course (the loop above).
        Stop::Recoast(t) => {
            let message = "a mid-course coast without a landing site".to_string();
            (false, Some(FailureReason::Guidance { t, message }), None, EnvelopeMisses::NONE)
        }
    };
    let site = sim.site;
    let miss = |xi: f64, t: f64| site.map(|site| site.miss(xi, t));
    let record = RunRecord {
        index,
        initial,
        success,
        failure,
        touchdown,
        phase_change,
        end_time: sim.t,
        propellant_kg: cfg.vehicle.mass - sim.s.m,
        jet_propellant_kg: sim.jet_propellant,
        main_burn_time: sim.main_burn_time,
        guidance_solves: counters.guidance_solves,
        engine_switches: counters.engine_switches,
        inertia_estimate: sim.fsw.inertia_estimates().0,
        inertia_rate_estimate: sim.fsw.inertia_estimates().1,
        inertia: sim.model.izz0 * sim.s.m / cfg.vehicle.mass,
        guidance_work: counters.guidance_work,
        errors: draws.errors,
        phase_a_optimal_s: None,
        optimality_gap: None,
        guidance_fallbacks: counters.guidance_fallbacks,
        ignition_delay_estimate: sim.fsw.engine_delays().0,
        shutdown_delay_estimate: sim.fsw.engine_delays().1,
        envelope_misses,
        site_downrange_km: cfg.target.site_downrange_km,
        coast_s,
        recoast_s,
        site_given_up: sim.fsw.site_given_up().map(|g| g.reason.name().to_string()),
        site_given_up_s: sim.fsw.site_given_up().map(|g| g.t),
        site_given_up_m: sim.fsw.site_given_up().map(|g| g.measure_m),
        hover_s: sim.fsw.hover_duration(sim.t),
        raise_s: sim.fsw.raise_duration(sim.t),
        miss_m: touchdown.and_then(|td| miss(sim.s.xi, td.time_of_flight_s)),
        hover_miss_m: phase_change.and_then(|pc| miss(pc.xi, pc.time)),
        // What the flight software believes at touchdown: phase (b)'s along-track estimate at
        // its last sample, or its last fix when phase (b) has none.
        fsw_miss_m: touchdown
            .and_then(|_| sim.fsw.site_error_estimate().or_else(|| miss(sim.measured.xi, sim.measured_at))),
    };
    Flight { record, history: sim.history }
}

/// The event loop from ignition at `t_ignition` (0 without a site): control cycles of length DC
/// from the start of each phase; guidance samples
/// every n_a (phase a) or n_b (phase b) cycles. Each cycle reads truth -> sensors -> flight
/// computer -> actuators -> dynamics.
/// The main engine follows its commands through `engine` (its delays are exact events).
fn descend(
    sim: &mut Sim<'_>,
    engine: &mut MainEngine,
    t_ignition: f64,
    counters: &mut Counters,
    phase_change: &mut Option<PhaseChange>,
) -> Stop {
    let cfg = sim.cfg;
    let dc = cfg.pwm.duty_cycle;
    let n_a = (cfg.phase_a.dt / dc).round() as u64;
    let n_b = (cfg.phase_b.dt / dc).round() as u64;
    let dt_b = cfg.phase_b.dt;
    let mut phase_start = t_ignition;
    let mut phase_end = f64::INFINITY;
    // The active solution's end is a phase (a) sample (a raise's), not phase (b)'s start.
    let mut sample_at_end = false;
    let mut j: u64 = 0;
    let mut main_on = true;
    let mut jets = JetAllocation::Attitude;
    let mut interval_start = t_ignition;
    sim.record(Actuators { main_engine: engine.on(), jets: Jets::Off });
    loop {
        let phase_b = sim.phase == Phase::B;
        let t_c = phase_start + j as f64 * dc;
        if let Err(stalled) = sim.cycles.spend(t_c) {
            return Stop::Failed(stalled);
        }
        sim.t = t_c;
        // Truth -> sensors (the altimeter and the velocimeter at the navigation instants: the
        // guidance samples of phase (a), every cycle of phase (b)).
        let m = sim.sensors.measure(&sim.s, phase_b || j.is_multiple_of(n_a));
        sim.measured = m;
        sim.measured_at = t_c;
        // The accelerometer's mean over the cycle just ended (none before the first).
        if let Some(f) = sim.sensors.accelerometer_sample(t_c) {
            sim.fsw.accelerometer_sample(f, &m);
            sim.log(|| FswCall::Accelerometer { t: t_c, m, specific_force: f });
        }
        // Sensors -> flight computer: the guidance samples, then the control cycle.
        if !phase_b && j.is_multiple_of(n_a) {
            let result = sim.fsw.phase_a_sample(t_c, &m);
            sim.log(|| FswCall::PhaseA { t: t_c, m, result });
            match result {
                Ok(PhaseASample::Solved(a)) => {
                    counters.guidance_solves += 1;
                    counters.guidance_work.push(a.solution.iterations(), a.solution.evaluations());
                    if sim.fsw.is_phase_a_fallback(&a.solution) {
                        counters.guidance_fallbacks += 1;
                    }
                    phase_end = a.end_time();
                    sample_at_end = a.solution.ends_in_sample();
                }
                Ok(PhaseASample::Kept(a)) => {
                    phase_end = a.end_time();
                    sample_at_end = a.solution.ends_in_sample();
                }
                Ok(PhaseASample::Coast) => return Stop::Recoast(t_c),
                Err(e) => {
                    if let GuidanceError::NoConvergence { iterations, evaluations, .. } = e {
                        counters.guidance_work.push(iterations, evaluations);
                    }
                    return Stop::Failed(FailureReason::Guidance { t: t_c, message: e.to_string() });
                }
            }
        }
        if phase_b && j.is_multiple_of(n_b) {
            let result = sim.fsw.phase_b_sample_at(t_c, &m);
            sim.log(|| FswCall::PhaseB { t: t_c, m, result });
            match result {
                Ok(cmd) => {
                    if cmd.main_engine_on != main_on {
                        counters.engine_switches += 1;
                    }
                    main_on = cmd.main_engine_on;
                    engine.command(t_c, main_on);
                    jets = cmd.jets;
                    interval_start = t_c;
                }
                Err(e) => return Stop::Failed(FailureReason::Guidance { t: t_c, message: e.to_string() }),
            }
        }
        let ctl = sim.fsw.control_cycle(t_c, &m, phase_b);
        sim.log(|| FswCall::Control { t: t_c, m, phase_b, output: ctl });
        if !(ctl.torque.is_finite() && ctl.command.psi.is_finite()) {
            return Stop::Failed(FailureReason::NonFinite(t_c));
        }
        sim.psi_c = ctl.command.psi;
        sim.torque = ctl.torque;
        // Flight computer -> actuators: the cycle's segments of constant actuator state.
        let cycle_end = if phase_b { t_c + dc } else { (t_c + dc).min(phase_end) };
        let allocation = if phase_b { jets } else { JetAllocation::Attitude };
        let segments = CycleSegments::new(t_c, cycle_end, ctl.pulse, allocation, interval_start, dt_b);
        // Actuators -> dynamics, the engine's delayed transitions splitting the segments.
        for (end, jets) in segments.iter() {
            loop {
                engine.settle(sim.t);
                let switch = engine.next_switch(sim.t, end);
                let act = Actuators { main_engine: engine.on(), jets };
                if let Err(stop) = sim.advance(switch.unwrap_or(end), act) {
                    return stop;
                }
                if switch.is_none() {
                    break;
                }
            }
        }
        if !phase_b && cycle_end >= phase_end && sample_at_end {
            // The phase (a) grid restarts at the raise's end, with a sample there.
            phase_start = phase_end;
            phase_end = f64::INFINITY;
            sample_at_end = false;
            j = 0;
            continue;
        }
        if !phase_b && cycle_end >= phase_end {
            *phase_change = Some(sim.phase_change());
            sim.phase = Phase::B;
            phase_start = phase_end;
            j = 0;
            continue;
        }
        j += 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The budget is time_limit / duty_cycle cycles and the restarts; the cycle past it is the
    /// run's `stalled` failure, at that cycle's time.
    #[test]
    fn a_run_past_its_cycle_budget_stalls() {
        let mut cfg = Config::default();
        cfg.integrator.time_limit = 1.0;
        let mut budget = CycleBudget::of(&cfg);
        let max = 10 + CycleBudget::RESTARTS;
        assert_eq!(budget, CycleBudget { left: max, max });
        for k in 0..max {
            budget.spend(k as f64 * 0.1).unwrap();
        }
        assert_eq!(budget.spend(7.5), Err(FailureReason::Stalled { t: 7.5, cycles: max }));
        assert_eq!(FailureReason::Stalled { t: 7.5, cycles: max }.code(), "stalled");
    }
}
