//! The flight computer: the gnc-core algorithms wired together at their rates (SPEC 6), holding
//! the flight software's own state (current guidance solution, adaptive estimates, last engine
//! command). It sees only measurements and returns commands; the simulator decides when to call it.

use gnc_core::{
    AdaptiveAttitude, AdaptiveGains, AttitudeCommand, BangOffBang, BangOffBangCommand, BangOffBangParams,
    DescentMeasurement, FlatGuidance, FlatProblem, FlatSolution, FlatSolverSettings, GuidanceError, Pwm,
    PwmPulse, mean_thrust_acceleration,
};

use crate::config::Config;

/// The measured state at a sample (perfect navigation: the truth state).
pub type Measurement = DescentMeasurement;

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
    /// Less than dt_a to go: the current solution is flown to its end (SPEC 3.1).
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

/// The flight software.
#[derive(Debug, Clone)]
pub struct FlightSoftware {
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

impl FlightSoftware {
    /// The flight software of a (validated) configuration.
    pub fn new(cfg: &Config) -> Result<Self, gnc_core::GncError> {
        let a = &cfg.phase_a;
        let settings = FlatSolverSettings {
            theta0_guess: a.theta0_guess_deg.to_radians(),
            thetaf_guess: a.thetaf_guess_deg.to_radians(),
            tolerance: a.tolerance,
            max_iterations: a.max_iterations,
        };
        let b = &cfg.phase_b;
        let params = BangOffBangParams {
            dt: b.dt,
            v_r_threshold: b.v_r_threshold,
            r11_attitude: b.r11_attitude,
            r11_vertical: b.r11_vertical,
            v_t_rel_tolerance: b.v_t_rel_tolerance,
            rate_gate: (b.rate_gate_deg_s >= 0.0).then(|| b.rate_gate_deg_s.to_radians()),
            surface_relative_eta: b.surface_relative_eta,
            pad_lever: b.pad_lever,
            v_r_guard: b.v_r_guard,
        };
        let bang_off_bang = BangOffBang {
            params,
            thrust: cfg.vehicle.thrust,
            mu: cfg.moon.mu,
            surface_radius: cfg.moon.radius,
            touchdown_altitude: cfg.vehicle.cm_height,
            omega_moon: cfg.moon.rotation_rate,
        };
        let k = &cfg.control;
        let gains = AdaptiveGains::from_damping(k.damping, k.natural_frequency, k.gamma)?;
        let attitude = AdaptiveAttitude::new(
            gains,
            k.inertia_estimate_factor * cfg.vehicle.inertia_zz,
            k.inertia_rate_estimate,
        )?;
        let pwm = Pwm::new(cfg.pwm.duty_cycle, cfg.pwm.min_on_time, cfg.vehicle.diameter)?;
        Ok(Self {
            flat: FlatGuidance { settings },
            bang_off_bang,
            attitude,
            pwm,
            thrust: cfg.vehicle.thrust,
            c_main: cfg.vehicle.main_exhaust_velocity,
            mu: cfg.moon.mu,
            dt_a: a.dt,
            x_f: cfg.moon.radius + a.hover_altitude,
            vy_f: cfg.moon.rotation_rate * cfg.moon.radius,
            jet_thrust0: cfg.vehicle.jet_thrust,
            jet_tau: cfg.vehicle.jet_blowdown_time,
            active: None,
            engine_on: true,
            anti_windup: k.freeze_adaptation_when_saturated,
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
    pub fn phase_a_sample(&mut self, t: f64, m: &Measurement) -> Result<PhaseASample, GuidanceError> {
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
    pub fn phase_b_sample(&mut self, m: &Measurement) -> Result<BangOffBangCommand, gnc_core::GncError> {
        let cmd = self.bang_off_bang.command(m, self.engine_on)?;
        self.engine_on = cmd.main_engine_on;
        Ok(cmd)
    }

    /// Commanded attitude at time t: the phase (a) closed form in its frozen frame, or vertical in
    /// phase (b) (psi_c = xi, psi_c' = v_t / r, psi_c'' = 0).
    pub fn attitude_command(&self, t: f64, m: &Measurement, phase_b: bool) -> AttitudeCommand {
        match (phase_b, self.active) {
            (false, Some(active)) => active.solution.attitude_command(active.xi_k, t - active.t_k),
            _ => AttitudeCommand { psi: m.xi, psi_dot: m.v_t / m.r, psi_ddot: 0.0 },
        }
    }

    /// One control cycle at time t (paper Eqs. 21-25): adaptive torque command, adaptation over
    /// the cycle (skipped while the command saturates the jets, when configured), and its PWM
    /// pulse with the jet thrust the flight software expects at t.
    pub fn control_cycle(&mut self, t: f64, m: &Measurement, phase_b: bool) -> ControlOutput {
        let command = self.attitude_command(t, m, phase_b);
        let jet_thrust = self.jet_thrust0 * libm::exp(-t / self.jet_tau);
        let limit = if self.anti_windup { self.pwm.max_torque(jet_thrust) } else { f64::INFINITY };
        let torque = self.attitude.step_with_limit(m.psi, m.psi_dot, &command, self.pwm.duty_cycle, limit);
        let pulse = self.pwm.modulate(torque, jet_thrust);
        ControlOutput { command, torque, pulse }
    }
}
