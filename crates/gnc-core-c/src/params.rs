//! `#[repr(C)]` mirrors of the flight computer's parameters, field for field with the names of
//! the configuration sections (`phase_a.flat.tolerance` is `params.phase_a.flat.tolerance`).
//! Flags are `uint8_t` 0 or 1 and the law an integer, checked on the way in: nothing a C caller
//! writes into these structs can be an invalid Rust value.

use gnc_core::{
    BangOffBangParams, ControlParams, DelayEstimationParams, FlatSolverSettings, FlightComputer,
    FlightComputerParams, GncError, GuidanceLaw, KnowledgeMargin, MoonModel, PhaseAParams, PwmParams,
    ThrustEstimationParams, VehicleModel,
};

use crate::status::{Failure, GncStatus, check_pointer, guarded, write};

/// `GncPhaseAParams::guidance` of the paper's locally-flat law (the only law of the C interface).
pub const GNC_GUIDANCE_LAW_FLAT: u32 = 0;

/// Settings of the flat solver (`[phase_a.flat]`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncFlatSettings {
    /// theta_0 of the first guess (Eq. 19), deg (180).
    pub theta0_guess_deg: f64,
    /// theta_f of the first guess (Eq. 19), deg (120).
    pub thetaf_guess_deg: f64,
    /// Convergence tolerance on the max-abs residual, m and m/s (1e-9).
    pub tolerance: f64,
    /// Maximum Newton iterations per start (50).
    pub max_iterations: u32,
}

/// Phase (a) (`[phase_a]`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncPhaseAParams {
    /// Altitude of the hover point that ends phase (a), m (50).
    pub hover_altitude: f64,
    /// Guidance interval dt_a, s (5).
    pub dt: f64,
    /// The law: `GNC_GUIDANCE_LAW_FLAT`.
    pub guidance: u32,
    /// Settings of the flat law.
    pub flat: GncFlatSettings,
}

/// Phase (b), the bang-off-bang scheme (`[phase_b]`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncPhaseBParams {
    /// Sampling interval dt_b, s (0.2).
    pub dt: f64,
    /// v_r,th, m/s (-1).
    pub v_r_threshold: f64,
    /// R11 below which attitude has priority (0.9).
    pub r11_attitude: f64,
    /// R11 above which the body counts as vertical (0.999).
    pub r11_vertical: f64,
    /// |v_t,R| tolerance, m/s (0.1).
    pub v_t_rel_tolerance: f64,
    /// Rate gate of step 5(a), deg/s (2; negative: off).
    pub rate_gate_deg_s: f64,
    /// Pad lever of step 6, m (1; 0 is the paper's rule).
    pub pad_lever: f64,
    /// Guard band of step 6, m/s (0.005; 0 is the paper's rule).
    pub v_r_guard: f64,
    /// Terminal horizon of the side jets, s (0.4; 0 is the paper's rule).
    pub terminal_jet_horizon: f64,
    /// eta_M with the surface-relative velocity (1) or the inertial one (0).
    pub surface_relative_eta: u8,
    /// The main engine's ignition delay the flight software knows, s (0).
    pub ignition_delay: f64,
    /// The main engine's shutdown delay the flight software knows, s (0).
    pub shutdown_delay: f64,
    /// The knowledge margin of step 6 (off: `sigmas` = 0).
    pub knowledge: GncKnowledgeMargin,
}

/// The knowledge margin of step 6 (`[phase_b.knowledge]`, model §11).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncKnowledgeMargin {
    /// Margin in sigmas, k (0: off).
    pub sigmas: f64,
    /// Altitude knowledge sigma, m.
    pub altitude: f64,
    /// Altitude knowledge sigma, fraction of the altitude.
    pub altitude_rel: f64,
    /// Radial-velocity knowledge sigma, m/s.
    pub velocity: f64,
    /// Radial-velocity knowledge sigma, fraction of |v_r|.
    pub velocity_rel: f64,
    /// Knowledge sigma of the engine's delays, s.
    pub delay: f64,
    /// Fraction of the window v_th^2 the altitude margin always leaves open, in (0, 1] (0.25).
    pub min_window: f64,
    /// 1: the final coast rule (off when a free fall from now lands soft with the margin); 0: off.
    pub final_coast: u8,
}

/// Attitude control (`[control]`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncControlParams {
    /// Damping ratio zeta of the error dynamics (0.7).
    pub damping: f64,
    /// Natural frequency omega_n, 1/s (4).
    pub natural_frequency: f64,
    /// Adaptation gain gamma (100).
    pub gamma: f64,
    /// Initial J_z estimate as a fraction of the nominal I_zz,0 (1).
    pub inertia_estimate_factor: f64,
    /// Initial J_z' estimate, kg m^2/s (0).
    pub inertia_rate_estimate: f64,
    /// Anti-windup: no adaptation while the command saturates the jets (1; 0 is the paper's law).
    pub freeze_adaptation_when_saturated: u8,
    /// Lower bound of the J_z estimate's projection, fraction of I_zz,0 m / m_0 (0: none).
    pub inertia_estimate_min: f64,
    /// Upper bound of the projection, the same fraction (0: none).
    pub inertia_estimate_max: f64,
}

/// The thrust estimator (`[thrust_estimation]`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncThrustEstimationParams {
    /// Time constant of the filter on the measured thrust, s (0: the nominal thrust).
    pub time_constant: f64,
}

/// The identification of the engine delays (`[delay_estimation]`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncDelayEstimationParams {
    /// 1: identify the delays from the accelerometer; 0: the configured ones (0).
    pub enabled: u8,
    /// How many observations the configured delay is worth in the mean (1).
    pub prior_weight: f64,
}

/// The modulator (`[pwm]`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncPwmParams {
    /// Duty cycle DC, s (0.1): the period of the control cycle.
    pub duty_cycle: f64,
    /// Minimum on-time, s (0.01).
    pub min_on_time: f64,
}

/// The vehicle as the flight software knows it.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncVehicleModel {
    /// Main-engine thrust T, N (4730).
    pub thrust: f64,
    /// Initial mass m_0, kg (1283).
    pub mass: f64,
    /// Main-engine exhaust velocity c_M, m/s (3000).
    pub main_exhaust_velocity: f64,
    /// Nominal I_zz,0, kg m^2 (819).
    pub inertia_zz: f64,
    /// Diameter D, the lever of the side-jet couple, m (2).
    pub diameter: f64,
    /// Height of the centre of mass above the pads, m (0.95).
    pub cm_height: f64,
    /// Side-jet thrust at t = 0, N (200).
    pub jet_thrust: f64,
    /// Side-jet blow-down time constant, s (7027).
    pub jet_blowdown_time: f64,
}

/// The Moon as the flight software knows it.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncMoonModel {
    /// mu, m^3/s^2.
    pub mu: f64,
    /// Equatorial radius R_M, m.
    pub radius: f64,
    /// Rotation rate omega_M, rad/s.
    pub rotation_rate: f64,
}

/// Everything the flight computer is configured with (`gnc_core::FlightComputerParams`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncParams {
    /// Phase (a).
    pub phase_a: GncPhaseAParams,
    /// Phase (b).
    pub phase_b: GncPhaseBParams,
    /// Attitude control.
    pub control: GncControlParams,
    /// The modulator.
    pub pwm: GncPwmParams,
    /// The thrust estimator.
    pub thrust_estimation: GncThrustEstimationParams,
    /// The identification of the engine delays.
    pub delay_estimation: GncDelayEstimationParams,
    /// The vehicle.
    pub vehicle: GncVehicleModel,
    /// The Moon.
    pub moon: GncMoonModel,
}

impl From<&FlatSolverSettings> for GncFlatSettings {
    fn from(s: &FlatSolverSettings) -> Self {
        GncFlatSettings {
            theta0_guess_deg: s.theta0_guess_deg,
            thetaf_guess_deg: s.thetaf_guess_deg,
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
        }
    }
}

impl From<&GncFlatSettings> for FlatSolverSettings {
    // The update from the default keeps this compiling when gnc-core gains a field that has no C
    // mirror yet: C callers then get its default (see `GncParams::to_rust`).
    #[allow(clippy::needless_update)]
    fn from(s: &GncFlatSettings) -> Self {
        FlatSolverSettings {
            theta0_guess_deg: s.theta0_guess_deg,
            thetaf_guess_deg: s.thetaf_guess_deg,
            tolerance: s.tolerance,
            max_iterations: s.max_iterations,
            ..FlatSolverSettings::default()
        }
    }
}

impl From<&FlightComputerParams> for GncParams {
    fn from(p: &FlightComputerParams) -> Self {
        let (a, b, c, v, m) = (&p.phase_a, &p.phase_b, &p.control, &p.vehicle, &p.moon);
        GncParams {
            phase_a: GncPhaseAParams {
                hover_altitude: a.hover_altitude,
                dt: a.dt,
                guidance: match a.guidance {
                    GuidanceLaw::Flat => GNC_GUIDANCE_LAW_FLAT,
                    // Not in the C interface (yet): reported as the unknown law 1, which
                    // `to_rust` rejects naming `phase_a.guidance`.
                    GuidanceLaw::Optimal => 1,
                },
                flat: (&a.flat).into(),
            },
            phase_b: GncPhaseBParams {
                dt: b.dt,
                v_r_threshold: b.v_r_threshold,
                r11_attitude: b.r11_attitude,
                r11_vertical: b.r11_vertical,
                v_t_rel_tolerance: b.v_t_rel_tolerance,
                rate_gate_deg_s: b.rate_gate_deg_s,
                pad_lever: b.pad_lever,
                v_r_guard: b.v_r_guard,
                terminal_jet_horizon: b.terminal_jet_horizon,
                surface_relative_eta: u8::from(b.surface_relative_eta),
                ignition_delay: b.ignition_delay,
                shutdown_delay: b.shutdown_delay,
                knowledge: GncKnowledgeMargin {
                    sigmas: b.knowledge.sigmas,
                    altitude: b.knowledge.altitude,
                    altitude_rel: b.knowledge.altitude_rel,
                    velocity: b.knowledge.velocity,
                    velocity_rel: b.knowledge.velocity_rel,
                    delay: b.knowledge.delay,
                    min_window: b.knowledge.min_window,
                    final_coast: u8::from(b.knowledge.final_coast),
                },
            },
            control: GncControlParams {
                damping: c.damping,
                natural_frequency: c.natural_frequency,
                gamma: c.gamma,
                inertia_estimate_factor: c.inertia_estimate_factor,
                inertia_rate_estimate: c.inertia_rate_estimate,
                freeze_adaptation_when_saturated: u8::from(c.freeze_adaptation_when_saturated),
                inertia_estimate_min: c.inertia_estimate_min,
                inertia_estimate_max: c.inertia_estimate_max,
            },
            pwm: GncPwmParams { duty_cycle: p.pwm.duty_cycle, min_on_time: p.pwm.min_on_time },
            thrust_estimation: GncThrustEstimationParams { time_constant: p.thrust_estimation.time_constant },
            delay_estimation: GncDelayEstimationParams {
                enabled: u8::from(p.delay_estimation.enabled),
                prior_weight: p.delay_estimation.prior_weight,
            },
            vehicle: GncVehicleModel {
                thrust: v.thrust,
                mass: v.mass,
                main_exhaust_velocity: v.main_exhaust_velocity,
                inertia_zz: v.inertia_zz,
                diameter: v.diameter,
                cm_height: v.cm_height,
                jet_thrust: v.jet_thrust,
                jet_blowdown_time: v.jet_blowdown_time,
            },
            moon: GncMoonModel { mu: m.mu, radius: m.radius, rotation_rate: m.rotation_rate },
        }
    }
}

/// A C flag: 0 or 1, else an invalid `field`.
fn flag(field: &str, v: u8) -> Result<bool, Failure> {
    match v {
        0 => Ok(false),
        1 => Ok(true),
        other => {
            Err(Failure::invalid(field, format!("invalid argument `{field}` = {other}: must be 0 or 1")))
        }
    }
}

impl GncParams {
    /// The Rust parameters, or the field whose value no Rust value has (a flag other than 0 or
    /// 1, an unknown law).
    ///
    /// Each section is built as an update of its default, so a field added to a gnc-core
    /// parameter struct (which the TOML and Python see at once) does not break this crate:
    /// until it gets a mirror here and in the header, C callers fly it at its default.
    #[allow(clippy::needless_update)]
    pub(crate) fn to_rust(self) -> Result<FlightComputerParams, Failure> {
        let (a, b, c, v, m) = (&self.phase_a, &self.phase_b, &self.control, &self.vehicle, &self.moon);
        let guidance = match a.guidance {
            GNC_GUIDANCE_LAW_FLAT => GuidanceLaw::Flat,
            other => {
                let message = format!(
                    "invalid argument `phase_a.guidance` = {other}: must be GNC_GUIDANCE_LAW_FLAT (0)"
                );
                return Err(Failure::invalid("phase_a.guidance", message));
            }
        };
        Ok(FlightComputerParams {
            phase_a: PhaseAParams {
                hover_altitude: a.hover_altitude,
                dt: a.dt,
                guidance,
                flat: (&a.flat).into(),
                ..PhaseAParams::default()
            },
            phase_b: BangOffBangParams {
                dt: b.dt,
                v_r_threshold: b.v_r_threshold,
                r11_attitude: b.r11_attitude,
                r11_vertical: b.r11_vertical,
                v_t_rel_tolerance: b.v_t_rel_tolerance,
                rate_gate_deg_s: b.rate_gate_deg_s,
                surface_relative_eta: flag("phase_b.surface_relative_eta", b.surface_relative_eta)?,
                pad_lever: b.pad_lever,
                v_r_guard: b.v_r_guard,
                terminal_jet_horizon: b.terminal_jet_horizon,
                ignition_delay: b.ignition_delay,
                shutdown_delay: b.shutdown_delay,
                knowledge: KnowledgeMargin {
                    sigmas: b.knowledge.sigmas,
                    altitude: b.knowledge.altitude,
                    altitude_rel: b.knowledge.altitude_rel,
                    velocity: b.knowledge.velocity,
                    velocity_rel: b.knowledge.velocity_rel,
                    delay: b.knowledge.delay,
                    min_window: b.knowledge.min_window,
                    final_coast: flag("phase_b.knowledge.final_coast", b.knowledge.final_coast)?,
                    ..KnowledgeMargin::default()
                },
                ..BangOffBangParams::default()
            },
            control: ControlParams {
                damping: c.damping,
                natural_frequency: c.natural_frequency,
                gamma: c.gamma,
                inertia_estimate_factor: c.inertia_estimate_factor,
                inertia_rate_estimate: c.inertia_rate_estimate,
                freeze_adaptation_when_saturated: flag(
                    "control.freeze_adaptation_when_saturated",
                    c.freeze_adaptation_when_saturated,
                )?,
                inertia_estimate_min: c.inertia_estimate_min,
                inertia_estimate_max: c.inertia_estimate_max,
                ..ControlParams::default()
            },
            pwm: PwmParams {
                duty_cycle: self.pwm.duty_cycle,
                min_on_time: self.pwm.min_on_time,
                ..PwmParams::default()
            },
            thrust_estimation: ThrustEstimationParams {
                time_constant: self.thrust_estimation.time_constant,
                ..ThrustEstimationParams::default()
            },
            delay_estimation: DelayEstimationParams {
                enabled: flag("delay_estimation.enabled", self.delay_estimation.enabled)?,
                prior_weight: self.delay_estimation.prior_weight,
                ..DelayEstimationParams::default()
            },
            vehicle: VehicleModel {
                thrust: v.thrust,
                mass: v.mass,
                main_exhaust_velocity: v.main_exhaust_velocity,
                inertia_zz: v.inertia_zz,
                diameter: v.diameter,
                cm_height: v.cm_height,
                jet_thrust: v.jet_thrust,
                jet_blowdown_time: v.jet_blowdown_time,
            },
            moon: MoonModel {
                mu: m.mu,
                radius: m.radius,
                rotation_rate: m.rotation_rate,
                ..MoonModel::default()
            },
            // Every section is mirrored; the update keeps this compiling when one is added.
            ..FlightComputerParams::default()
        })
    }
}

/// The flight computer of `p`, or the invalid parameter named with its section
/// (`phase_b.pad_lever`, `vehicle.thrust`, `moon.mu`).
pub(crate) fn flight_computer(p: &FlightComputerParams) -> Result<FlightComputer, Failure> {
    let section = |prefix: &str, r: Result<(), GncError>| r.map_err(|e| Failure::gnc(prefix, &e));
    section("phase_a.", p.phase_a.validate())?;
    section("phase_b.", p.phase_b.validate())?;
    section("control.", p.control.validate())?;
    section("pwm.", GncError::first(|report| p.pwm.check(report)))?;
    section("thrust_estimation.", p.thrust_estimation.validate())?;
    section("delay_estimation.", p.delay_estimation.validate())?;
    FlightComputer::new(p).map_err(|e| {
        // What is left are the models; gnc-core's own names for the same fields mapped back.
        let field = match e.name {
            "surface_radius" | "radius" => "moon.radius",
            "omega_moon" | "rotation_rate" => "moon.rotation_rate",
            "mu" => "moon.mu",
            other => return Failure::gnc("vehicle.", &GncError { name: other, ..e }),
        };
        Failure::gnc("", &GncError { name: field, ..e })
    })
}

/// Fills `*out` with this project's default parameters (`FlightComputerParams::default()`: the
/// paper's scheme with this project's four departures: pad lever, guard band, terminal jet
/// horizon, anti-windup).
///
/// # Safety
/// `out` must be NULL (an error) or point to writable memory for a `GncParams`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_params_default(out: *mut GncParams) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, GncParams::from(&FlightComputerParams::default())) };
        Ok(())
    })
}

/// Fills `*out` with the paper's literal rules (`FlightComputerParams::paper_rules()`).
///
/// # Safety
/// As `gnc_params_default`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_params_paper_rules(out: *mut GncParams) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, GncParams::from(&FlightComputerParams::paper_rules())) };
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_mirror_is_the_rust_struct_both_ways() {
        let mut budget = FlightComputerParams::default();
        budget.phase_b.ignition_delay = 0.03;
        budget.phase_b.shutdown_delay = 0.02;
        budget.phase_b.knowledge = KnowledgeMargin {
            sigmas: 4.0,
            altitude: 0.028,
            delay: 0.01,
            final_coast: true,
            ..KnowledgeMargin::OFF
        };
        budget.control.inertia_estimate_max = 1.3;
        budget.thrust_estimation.time_constant = 2.0;
        budget.delay_estimation = DelayEstimationParams { enabled: true, prior_weight: 0.01 };
        for p in [FlightComputerParams::default(), FlightComputerParams::paper_rules(), budget] {
            assert_eq!(GncParams::from(&p).to_rust().unwrap(), p);
        }
    }

    #[test]
    fn invalid_parameters_name_their_section_and_field() {
        let good = GncParams::from(&FlightComputerParams::default());
        type Change = fn(&mut GncParams);
        let cases: [(Change, &str); 15] = [
            (|p| p.phase_a.dt = 0.0, "phase_a.dt"),
            (|p| p.phase_a.flat.tolerance = f64::NAN, "phase_a.flat.tolerance"),
            (|p| p.phase_a.guidance = 7, "phase_a.guidance"),
            (|p| p.phase_b.dt = -1.0, "phase_b.dt"),
            (|p| p.phase_b.surface_relative_eta = 2, "phase_b.surface_relative_eta"),
            (|p| p.control.gamma = -1.0, "control.gamma"),
            (|p| p.pwm.min_on_time = 1.0, "pwm.min_on_time"),
            (|p| p.vehicle.thrust = 0.0, "vehicle.thrust"),
            (|p| p.vehicle.diameter = f64::INFINITY, "vehicle.diameter"),
            (|p| p.moon.radius = -5.0, "moon.radius"),
            (|p| p.phase_b.knowledge.sigmas = -1.0, "phase_b.knowledge.sigmas"),
            (|p| p.control.inertia_estimate_max = f64::NAN, "control.inertia_estimate_max"),
            (|p| p.thrust_estimation.time_constant = -2.0, "thrust_estimation.time_constant"),
            (|p| p.delay_estimation.enabled = 3, "delay_estimation.enabled"),
            (|p| p.vehicle.mass = 0.0, "vehicle.mass"),
        ];
        for (change, field) in cases {
            let mut p = good;
            change(&mut p);
            let e = p.to_rust().and_then(|r| flight_computer(&r).map(|_| ())).unwrap_err();
            assert_eq!((e.status, e.field.as_str()), (GncStatus::InvalidArgument, field), "{}", e.message);
            assert!(e.message.contains(field), "{}", e.message);
        }
    }
}
