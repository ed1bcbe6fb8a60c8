//! The flight computer of a configuration: [`gnc_core::FlightComputer`] with the parameters of a
//! [`Config`] (degrees converted to radians, targets from the Moon and the hover altitude).

use gnc_core::{
    AdaptiveGains, BangOffBang, BangOffBangParams, FlatSolverSettings, FlightComputer, FlightComputerParams,
    GncError, Pwm,
};

use crate::config::Config;

pub use gnc_core::DescentMeasurement as Measurement;
pub use gnc_core::computer::{ActiveSolution, ControlOutput, PhaseASample};

/// The parameters of the flight computer of `cfg`.
pub fn flight_computer_params(cfg: &Config) -> Result<FlightComputerParams, GncError> {
    let a = &cfg.phase_a;
    let b = &cfg.phase_b;
    let k = &cfg.control;
    Ok(FlightComputerParams {
        flat: FlatSolverSettings {
            theta0_guess: a.theta0_guess_deg.to_radians(),
            thetaf_guess: a.thetaf_guess_deg.to_radians(),
            tolerance: a.tolerance,
            max_iterations: a.max_iterations,
        },
        bang_off_bang: BangOffBang {
            params: BangOffBangParams {
                dt: b.dt,
                v_r_threshold: b.v_r_threshold,
                r11_attitude: b.r11_attitude,
                r11_vertical: b.r11_vertical,
                v_t_rel_tolerance: b.v_t_rel_tolerance,
                rate_gate: (b.rate_gate_deg_s >= 0.0).then(|| b.rate_gate_deg_s.to_radians()),
                surface_relative_eta: b.surface_relative_eta,
                pad_lever: b.pad_lever,
                v_r_guard: b.v_r_guard,
                terminal_horizon: b.terminal_jet_horizon,
            },
            thrust: cfg.vehicle.thrust,
            mu: cfg.moon.mu,
            surface_radius: cfg.moon.radius,
            touchdown_altitude: cfg.vehicle.cm_height,
            omega_moon: cfg.moon.rotation_rate,
        },
        gains: AdaptiveGains::from_damping(k.damping, k.natural_frequency, k.gamma)?,
        inertia_estimate: k.inertia_estimate_factor * cfg.vehicle.inertia_zz,
        inertia_rate_estimate: k.inertia_rate_estimate,
        pwm: Pwm::new(cfg.pwm.duty_cycle, cfg.pwm.min_on_time, cfg.vehicle.diameter)?,
        thrust: cfg.vehicle.thrust,
        main_exhaust_velocity: cfg.vehicle.main_exhaust_velocity,
        mu: cfg.moon.mu,
        dt_a: a.dt,
        x_f: cfg.moon.radius + a.hover_altitude,
        vy_f: cfg.moon.rotation_rate * cfg.moon.radius,
        jet_thrust: cfg.vehicle.jet_thrust,
        jet_blowdown_time: cfg.vehicle.jet_blowdown_time,
        anti_windup: k.freeze_adaptation_when_saturated,
    })
}

/// The flight computer of `cfg`, in its initial state.
pub fn flight_computer(cfg: &Config) -> Result<FlightComputer, GncError> {
    FlightComputer::new(&flight_computer_params(cfg)?)
}
