//! What the flight computer is configured with (model §6): the configuration sections of its
//! algorithms and its own models of the vehicle and the Moon, the nominal values of its design
//! (never the truth's draws).

use crate::constants::{moon, vehicle};
use crate::control::adaptive::ControlParams;
use crate::control::pwm::PwmParams;
use crate::estimation::delays::DelayEstimationParams;
use crate::estimation::thrust::ThrustEstimationParams;
use crate::guidance::phase_a::PhaseAParams;
use crate::guidance::phase_b::bang_off_bang::BangOffBangParams;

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
