//! The flight computer of a configuration: [`gnc_core::FlightComputer`] with the flight
//! software's own sections of a [`Config`] (`phase_a`, `phase_b`, `control`, `pwm`, embedded as
//! gnc-core defines them) and its models of the vehicle and the Moon, field for field.

use gnc_core::PhaseASite;
use gnc_core::{FlatSiteGuidance, FlatSiteSettings};
use gnc_core::{
    FlightComputer, FlightComputerParams, GncError, IgnitionParams, MoonModel, SiteTarget, VehicleModel,
};

use crate::config::Config;

pub use gnc_core::DescentMeasurement as Measurement;
pub use gnc_core::{ActiveSolution, ControlOutput, PhaseASample};

/// The parameters of the flight computer of `cfg`.
pub fn flight_computer_params(cfg: &Config) -> FlightComputerParams {
    let v = &cfg.vehicle;
    let m = &cfg.moon;
    FlightComputerParams {
        phase_a: cfg.phase_a,
        phase_b: cfg.phase_b,
        control: cfg.control,
        pwm: cfg.pwm,
        thrust_estimation: cfg.thrust_estimation,
        delay_estimation: cfg.delay_estimation,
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
        moon: MoonModel { mu: m.mu, radius: m.radius, rotation_rate: m.rotation_rate, j2: m.j2 },
    }
}

/// The flight computer of `cfg`, in its initial state; with a landing site (`[target]`), its
/// phase (a) targets the site (xi_site(t) = s_site / R_M + omega_M t, model §13) with the
/// configured law's site problem, it decides the ignition, and its phase (b) holds the site.
pub fn flight_computer(cfg: &Config) -> Result<FlightComputer, GncError> {
    let fsw = FlightComputer::new(&flight_computer_params(cfg))?;
    match site_target(cfg) {
        None => Ok(fsw),
        Some(target) => fsw.with_site(target),
    }
}

/// The landing site of `cfg` as its flight computer targets it, `None` without a site: the
/// site's angle s_site / R_M and rate omega_M, the site horizon of the configured law, the
/// hold, the along-track estimate and the ignition rules of `[target]` (the ignition's coast
/// rate and stretch limits are gnc-core's defaults).
pub fn site_target(cfg: &Config) -> Option<SiteTarget> {
    let km = cfg.target.site_downrange_km?;
    let t = &cfg.target;
    Some(SiteTarget {
        site: PhaseASite {
            xi_0: km * 1e3 / cfg.moon.radius,
            rate: cfg.moon.rotation_rate,
            ..site_template().site
        },
        horizon: t.horizon(cfg.phase_a.guidance),
        hold: t.hold,
        along_track: t.along_track,
        ignition: IgnitionParams {
            margin_m: t.margin_km(cfg.phase_a.guidance) * 1e3,
            floor_altitude_m: t.ignition_floor_m,
            max_coast_s: t.coast_limit_s,
            recoast: t.recoast_params(cfg.phase_a.guidance),
            raise_burn: t.raise_burn,
            ..IgnitionParams::default()
        },
    })
}

/// A site target with every setting at its default and the site at xi = 0, fixed (what a
/// flight-software log's `#site` lines are read into).
pub fn site_template() -> SiteTarget {
    SiteTarget {
        site: PhaseASite {
            xi_0: 0.0,
            rate: 0.0,
            flat_site: FlatSiteGuidance::new(FlatSiteSettings::default()),
        },
        horizon: 0.0,
        hold: Default::default(),
        along_track: Default::default(),
        ignition: IgnitionParams::default(),
    }
}
