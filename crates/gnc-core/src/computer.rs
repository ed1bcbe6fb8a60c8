//! The flight computer (model §6): the algorithms of this crate wired together at their rates,
//! holding the flight software's own state (the phase (a) solution in force, the adaptive
//! estimates, the last engine command). It takes measurements and returns commands; the caller
//! (a simulator, or flight hardware) decides when to call it:
//!
//! - [`FlightComputer::phase_a_sample`] every dt_a in phase (a) (paper Eqs. 3-20);
//! - [`FlightComputer::phase_b_sample`] every dt_b in phase (b) (paper Sect. 3.2);
//! - [`FlightComputer::control_cycle`] every duty cycle in both phases (paper Eqs. 21-25).

use crate::adaptive::{AdaptiveAttitude, AdaptiveGains};
use crate::bang_off_bang::{BangOffBang, BangOffBangCommand, DescentMeasurement};
use crate::error::{GncError, GuidanceError};
use crate::flat::{FlatGuidance, FlatProblem, FlatSolution, FlatSolverSettings, mean_thrust_acceleration};
use crate::math::AttitudeCommand;
use crate::pwm::{Pwm, PwmPulse};

/// Everything the flight computer is configured with.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlightComputerParams {
    /// Phase (a) solver settings.
    pub flat: FlatSolverSettings,
    /// Phase (b) guidance, with its vehicle constants.
    pub bang_off_bang: BangOffBang,
    /// Attitude-control gains.
    pub gains: AdaptiveGains,
    /// Initial estimate of J_z, kg m^2.
    pub inertia_estimate: f64,
    /// Initial estimate of J_z', kg m^2/s.
    pub inertia_rate_estimate: f64,
    /// The modulator.
    pub pwm: Pwm,
    /// Main-engine thrust T, N.
    pub thrust: f64,
    /// Main-engine exhaust velocity c_M, m/s (Eq. 20).
    pub main_exhaust_velocity: f64,
    /// mu, m^3/s^2 (g = mu / r_k^2).
    pub mu: f64,
    /// Phase (a) guidance interval dt_a, s.
    pub dt_a: f64,
    /// Target x_f = R_M + H_int, m.
    pub x_f: f64,
    /// Target v_y,f = omega_M R_M, m/s.
    pub vy_f: f64,
    /// Side-jet thrust at t = 0, N (the flight software's model of the blow-down).
    pub jet_thrust: f64,
    /// Blow-down time constant, s.
    pub jet_blowdown_time: f64,
    /// Anti-windup of the adaptation (see [`AdaptiveAttitude::step_with_limit`]).
    pub anti_windup: bool,
}

impl FlightComputerParams {
    /// The paper's vehicle and scenario (model §1-5): T = 4730 N, c_M = 3000 m/s, 200 N side jets
    /// blowing down with 7027 s, I_zz,0 = 819 kg m^2, hover at 50 m, the Moon's mu and rotation,
    /// and each algorithm's `paper()` parameters. Anti-windup is on (this project's default).
    pub fn paper() -> Self {
        const MU: f64 = 4.902800066e12;
        const R_M: f64 = 1_737_400.0;
        const OMEGA_M: f64 = 2.6617e-6;
        FlightComputerParams {
            flat: FlatSolverSettings::paper(),
            bang_off_bang: BangOffBang::paper(),
            gains: AdaptiveGains::paper(),
            inertia_estimate: 819.0,
            inertia_rate_estimate: 0.0,
            pwm: Pwm::paper(),
            thrust: 4730.0,
            main_exhaust_velocity: 3000.0,
            mu: MU,
            dt_a: 5.0,
            x_f: R_M + 50.0,
            vy_f: OMEGA_M * R_M,
            jet_thrust: 200.0,
            jet_blowdown_time: 7027.0,
            anti_windup: true,
        }
    }
}

/// The phase (a) solution in force, with the frame it was solved in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActiveSolution {
    /// The solution.
    pub solution: FlatSolution,
    /// Sample time t_k it was solved at, s.
    pub t_k: f64,
    /// Right ascension xi_k of the locally flat frame, rad.
    pub xi_k: f64,
}

impl ActiveSolution {
    /// Absolute time at which this solution reaches the hover point, s.
    pub fn end_time(&self) -> f64 {
        self.t_k + self.solution.t_go
    }
}

/// What a phase (a) guidance sample did.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PhaseASample {
    /// A new solution was computed.
    Solved(ActiveSolution),
    /// Less than dt_a to go: the current solution is flown to its end (model §3.1).
    Kept(ActiveSolution),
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
    flat: FlatGuidance,
    bang_off_bang: BangOffBang,
    attitude: AdaptiveAttitude,
    pwm: Pwm,
    thrust: f64,
    c_main: f64,
    mu: f64,
    dt_a: f64,
    x_f: f64,
    vy_f: f64,
    jet_thrust0: f64,
    jet_tau: f64,
    active: Option<ActiveSolution>,
    engine_on: bool,
    anti_windup: bool,
}

impl FlightComputer {
    /// The flight computer with its parameters (validated here, the error names the field) and
    /// its initial state: no phase (a) solution yet, engine on, the initial inertia estimates.
    pub fn new(p: &FlightComputerParams) -> Result<Self, GncError> {
        p.flat.validate()?;
        p.bang_off_bang.validate()?;
        p.gains.validate()?;
        p.pwm.validate()?;
        GncError::positive("thrust", p.thrust)?;
        GncError::positive("main_exhaust_velocity", p.main_exhaust_velocity)?;
        GncError::positive("mu", p.mu)?;
        GncError::positive("dt_a", p.dt_a)?;
        GncError::positive("x_f", p.x_f)?;
        GncError::finite("vy_f", p.vy_f)?;
        GncError::positive("jet_thrust", p.jet_thrust)?;
        GncError::positive("jet_blowdown_time", p.jet_blowdown_time)?;
        let attitude = AdaptiveAttitude::new(p.gains, p.inertia_estimate, p.inertia_rate_estimate)?;
        Ok(Self {
            flat: FlatGuidance::new(p.flat),
            bang_off_bang: p.bang_off_bang,
            attitude,
            pwm: p.pwm,
            thrust: p.thrust,
            c_main: p.main_exhaust_velocity,
            mu: p.mu,
            dt_a: p.dt_a,
            x_f: p.x_f,
            vy_f: p.vy_f,
            jet_thrust0: p.jet_thrust,
            jet_tau: p.jet_blowdown_time,
            active: None,
            engine_on: true,
            anti_windup: p.anti_windup,
        })
    }

    /// The phase (a) solution in force, if any.
    pub fn active_solution(&self) -> Option<ActiveSolution> {
        self.active
    }

    /// Estimates (J_z hat, J_z' hat) of the adaptive controller.
    pub fn inertia_estimates(&self) -> (f64, f64) {
        self.attitude.estimates()
    }

    /// Phase (a) guidance sample at time t (paper Eqs. 3-20): the flat problem in the frame of
    /// this sample, solved from the previous solution shifted by the elapsed time (or from the
    /// paper's guess at the first sample). With less than dt_a to go the current solution is kept.
    pub fn phase_a_sample(&mut self, t: f64, m: &DescentMeasurement) -> Result<PhaseASample, GuidanceError> {
        if let Some(active) = self.active
            && active.end_time() - t < self.dt_a
        {
            return Ok(PhaseASample::Kept(active));
        }
        let a = mean_thrust_acceleration(self.thrust, m.mass, self.c_main, self.dt_a)?;
        let g = self.mu / (m.r * m.r);
        let problem = FlatProblem::new(m.r, m.v_r, m.v_t, g, a, self.x_f, self.vy_f)?;
        let warm = self.active.map(|s| s.solution.shifted(t - s.t_k));
        let solution = self.flat.solve(&problem, warm)?;
        let active = ActiveSolution { solution, t_k: t, xi_k: m.xi };
        self.active = Some(active);
        Ok(PhaseASample::Solved(active))
    }

    /// Phase (b) guidance sample (paper Sect. 3.2): engine and side-jet allocation for the next
    /// interval; the flight software remembers the engine command for its hysteresis.
    pub fn phase_b_sample(&mut self, m: &DescentMeasurement) -> Result<BangOffBangCommand, GncError> {
        let cmd = self.bang_off_bang.command(m, self.engine_on)?;
        self.engine_on = cmd.main_engine_on;
        Ok(cmd)
    }

    /// Commanded attitude at time t: the phase (a) closed form in its frozen frame, or vertical in
    /// phase (b) (psi_c = xi, psi_c' = v_t / r, psi_c'' = 0).
    pub fn attitude_command(&self, t: f64, m: &DescentMeasurement, phase_b: bool) -> AttitudeCommand {
        match (phase_b, self.active) {
            (false, Some(active)) => active.solution.attitude_command(active.xi_k, t - active.t_k),
            _ => AttitudeCommand { psi: m.xi, psi_dot: m.v_t / m.r, psi_ddot: 0.0 },
        }
    }

    /// One control cycle at time t (paper Eqs. 21-25): adaptive torque command, adaptation over
    /// the cycle (skipped while the command saturates the jets, when configured), and its PWM
    /// pulse with the jet thrust the flight software expects at t.
    pub fn control_cycle(&mut self, t: f64, m: &DescentMeasurement, phase_b: bool) -> ControlOutput {
        let command = self.attitude_command(t, m, phase_b);
        let jet_thrust = self.jet_thrust0 * libm::exp(-t / self.jet_tau);
        let limit = if self.anti_windup { self.pwm.max_torque(jet_thrust) } else { f64::INFINITY };
        let torque = self.attitude.step_with_limit(m.psi, m.psi_dot, &command, self.pwm.duty_cycle, limit);
        let pulse = self.pwm.modulate(torque, jet_thrust);
        ControlOutput { command, torque, pulse }
    }
}
