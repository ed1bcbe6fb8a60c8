//! The one configuration of a simulation or campaign: every parameter of docs/model.md §1-9.
//!
//! [`Config::default`] is this project's configuration of the paper's scenario and
//! [`Config::paper_rules`] the paper's literal rules. A TOML file that gives only
//! some fields takes the rest from it; unknown keys are rejected. Angles are in degrees at this
//! interface (field names end in `_deg` or `_deg_s`) and in radians everywhere inside.

use serde::{Deserialize, Serialize};

use gnc_core::constants::{moon, vehicle};
use gnc_core::{
    AlongTrackParams, BangOffBangParams, ControlParams, DelayEstimationParams, PhaseAParams, PwmParams,
    RaiseParams, RecoastParams, SiteHoldParams, ThrustEstimationParams,
};

mod checks;
pub(crate) mod messages;

use crate::error::ConfigError;
use crate::model::error_model::{ActuatorErrors, MassProperties, Navigation};

/// Moon constants (model §1).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Moon {
    /// Gravitational parameter mu, m^3/s^2.
    pub mu: f64,
    /// Equatorial radius R_M, m.
    pub radius: f64,
    /// Oblateness J2 (0 switches the J2 term off).
    pub j2: f64,
    /// Rotation rate omega_M, rad/s.
    pub rotation_rate: f64,
}

/// Vehicle, main engine and side jets (model §2).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Vehicle {
    /// Initial mass m0, kg.
    pub mass: f64,
    /// Dry mass, kg: a run whose mass falls to it has exhausted its propellant and fails.
    pub dry_mass: f64,
    /// Initial moment of inertia about z_b, I_zz,0, kg m^2 (J_z scales with the mass).
    pub inertia_zz: f64,
    /// Cylinder diameter D, m: the lever of the side-jet couple (M = D F_SJ).
    pub diameter: f64,
    /// Height of the centre of mass above the pads, m (touchdown altitude of the CM).
    pub cm_height: f64,
    /// Half-distance of the in-plane pads 3 and 4 from the axis, m.
    pub pad_offset: f64,
    /// Main-engine thrust T, N (constant).
    pub thrust: f64,
    /// Main-engine effective exhaust velocity c_M, m/s.
    pub main_exhaust_velocity: f64,
    /// Thrust of one side jet at t = 0, N.
    pub jet_thrust: f64,
    /// Blow-down time constant of the side jets, s: F_SJ(t) = F_SJ,0 exp(-t / tau).
    pub jet_blowdown_time: f64,
    /// Side-jet effective exhaust velocity c_SJ, m/s.
    pub jet_exhaust_velocity: f64,
    /// Distance of the main engine's thrust point behind the centre of mass along -x_b, m: the
    /// lever of a thrust misalignment (model §11; no effect without one).
    pub engine_arm: f64,
}

/// The initial orbit and nominal attitude at periselenium (paper Sect. 6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Orbit {
    /// Periselenium altitude, m.
    pub periselenium_altitude: f64,
    /// Aposelenium altitude, m.
    pub aposelenium_altitude: f64,
    /// Nominal initial attitude psi_0, deg (-90: against the velocity).
    pub psi0_deg: f64,
    /// Nominal initial rate, deg/s.
    pub rate0_deg_s: f64,
}

/// Monte Carlo dispersions, 1-sigma, zero mean (model §7).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Dispersions {
    /// Initial radius, m.
    pub r0_sigma: f64,
    /// Magnitude of the initial velocity error, m/s (direction uniform in the plane).
    pub v0_sigma: f64,
    /// Initial attitude, deg.
    pub psi0_sigma_deg: f64,
    /// Initial rate, deg/s.
    pub rate0_sigma_deg_s: f64,
}

/// The soft-touchdown envelope used to count successes (model §9). Every pad must meet the
/// velocity bounds too.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Envelope {
    /// Lowest radial velocity, m/s.
    pub v_r_min: f64,
    /// Highest radial velocity, m/s.
    pub v_r_max: f64,
    /// Largest |v_t,R|, m/s.
    pub v_t_rel_max: f64,
    /// Largest tilt from vertical, deg.
    pub tilt_max_deg: f64,
    /// Largest |psi'|, deg/s.
    pub rate_max_deg_s: f64,
}

/// The landing site and the ignition rule of a descent to it (model §13). Without a site
/// (`site_downrange_km` absent, the default) the descent is the paper's: ignition at t = 0 and a
/// free final downrange, and nothing else of this section is read.
///
/// The other fields are the flight software's ignition settings (model §13); their defaults serve
/// the shipped scenario (`configs/pinpoint.toml`, the ideal world): setting the site alone is
/// enough.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Target {
    /// Surface distance of the site downrange of the start's ground point at t = 0, km
    /// (model §13: the site is fixed on the rotating Moon, xi_site(t) = s_site / R_M +
    /// omega_M t). Absent: the paper's free-range descent.
    pub site_downrange_km: Option<f64>,
    /// The longest coast before ignition, s: the flight computer ignites by then, and phase (a)
    /// stretches its arc to a site still beyond the reach; a site more than 50 km beyond the
    /// reach there (or more than 5 km short of it at the first sample) is that run's failure
    /// `site_unreachable`.
    pub coast_limit_s: f64,
    /// Ignition margin, km: the flight computer ignites when the site is within the predicted
    /// reach of the braking arc (the minimum-time arc) plus this margin (model §13; negative:
    /// the site short of the reach, which the targeting shortens). Absent: the law's own for
    /// the ideal world, where thrust and mass are known, [`Target::margin_km`] (1.5 km for the
    /// flat law, 0 for the optimal law).
    pub ignition_margin_km: Option<f64>,
    /// Latest-ignition floor, m: the flight computer ignites no later than when the predicted
    /// arc's lowest altitude falls to it (model §13), whatever the reach.
    pub ignition_floor_m: f64,
    /// Phase (a) targets the site while its solution has more than this to go, s; the last
    /// samples fly the free-range problem to the hover point (0: the site to the end). Absent:
    /// the law's own, [`Target::horizon`] (40 s for the flat law, 60 s for the optimal law).
    pub site_horizon_s: Option<f64>,
    /// Phase (b)'s hold of the site (`[target.hold]`, gnc-core's section, model §13.5): the
    /// bounded reference horizontal velocity step 5 tracks.
    pub hold: SiteHoldParams,
    /// Phase (b)'s along-track estimate (`[target.along_track]`, gnc-core's section, model
    /// §13.5): what the flight software assumes of its position fixes and velocimeter.
    pub along_track: AlongTrackParams,
    /// The mid-course coast (`[target.recoast]`, gnc-core's [`RecoastParams`] with the margin
    /// the law's own when absent, model §13.4): off unless `check_s` > 0.
    pub recoast: Recoast,
    /// The raise of a sinking start (`[target.raise_burn]`, gnc-core's section, model §13.4): on
    /// unless `max_s` = 0.
    pub raise_burn: RaiseParams,
}

impl Target {
    /// The ignition margin, km: `ignition_margin_km`, or the law's own. The flat law's arc is
    /// not the minimum-time one: from the ignition state it ends 1.0-1.7 km beyond the predicted
    /// reach, and a site at the reach would be met by a fixed-downrange arc shortened by that
    /// much, which from a start that sinks dives (measured on the pinpoint scenario, 10,000 runs
    /// of seed 1: 0 km, 14 arcs given up as diving, 1.5 km none; docs/site.md). The optimal
    /// law's arc is the predicted one.
    pub fn margin_km(&self, law: gnc_core::GuidanceLaw) -> f64 {
        self.ignition_margin_km.unwrap_or(match law {
            gnc_core::GuidanceLaw::Flat => 1.5,
            gnc_core::GuidanceLaw::Optimal => 0.0,
        })
    }

    /// The mid-course coast's parameters for `law` (gnc-core's [`RecoastParams`]): those of
    /// `[target.recoast]`, its margin the law's own where absent ([`Recoast::margin_m_for`]).
    pub fn recoast_params(&self, law: gnc_core::GuidanceLaw) -> RecoastParams {
        let r = &self.recoast;
        RecoastParams {
            check_s: r.check_s,
            threshold_m: r.threshold_m,
            margin_m: r.margin_m_for(law),
            max_short_m: r.max_short_m,
        }
    }

    /// The time to go below which phase (a) flies the free-range problem, s:
    /// `site_horizon_s`, or the law's own. The flat law's fixed-downrange problem steers hard in
    /// its last samples, and 40 s keeps its hover state soft; with the optimal law 40 s leaves
    /// |miss| p99 9 m (starts that sink) and 60 s 2 m, while longer horizons crash more often
    /// (docs/site.md).
    pub fn horizon(&self, law: gnc_core::GuidanceLaw) -> f64 {
        self.site_horizon_s.unwrap_or(match law {
            gnc_core::GuidanceLaw::Flat => 40.0,
            gnc_core::GuidanceLaw::Optimal => 60.0,
        })
    }
}

/// The mid-course coast (`[target.recoast]` in a configuration, model §13.4): what the flight
/// computer does once it has measured its thrust. At ignition it predicts the reach with the
/// thrust it assumes; thrust, mass and exhaust-velocity errors move the arc's end by kilometres
/// (3.7 km, 1 sigma, with the reference budget), which no steering of a constant-thrust arc
/// corrects safely (a stretched minimum-time arc dives, a shortened one costs tens of seconds).
/// With an ignition margin that keeps the site beyond the reach, `check_s` after ignition it
/// predicts the reach again and, the site still beyond it by more than `threshold_m`, cuts the
/// engine and coasts until the site is `margin_m` beyond the reach.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Recoast {
    /// When the reach is predicted again, s after ignition (finite, >= 0; 0: never, the
    /// default). Phase (a) flies the free-range problem until then.
    pub check_s: f64,
    /// The site's distance beyond the reach at the check that starts a mid-course coast, m
    /// (finite, >= 0; 300).
    pub threshold_m: f64,
    /// The mid-course coast ends (the engine ignites again) when the site lies no more than this
    /// beyond the reach, m (finite). Absent: the law's own, [`Recoast::margin_m_for`] (1,500 m for
    /// the flat law, 0 for the optimal law: the ignition margins of the ideal world, the
    /// thrust then measured; docs/site.md, "The margins of another vehicle").
    pub margin_m: Option<f64>,
    /// At the check, a site short of the reach by more than this is given up and phase (a)
    /// flies the free-range problem, m (finite, >= 0; 2,000: 2 km short costs about 1 s, 5 km
    /// 24 s, model §13.3, and the site problem's solve grows unreliable).
    pub max_short_m: f64,
}

impl Default for Recoast {
    /// gnc-core's [`RecoastParams::default`], the margin the law's own.
    fn default() -> Self {
        let p = RecoastParams::default();
        Recoast { check_s: p.check_s, threshold_m: p.threshold_m, margin_m: None, max_short_m: p.max_short_m }
    }
}

impl Recoast {
    /// The margin of the mid-course coast, m: `margin_m`, or the law's own. After the check the
    /// flight software knows its thrust to what the estimator leaves (the reach it predicts then
    /// within 0.40 km, 1 sigma, under the reference budget), and the ignition that ends the
    /// coast is that of the ideal world: the flat law's arc ends 1.0-1.7 km beyond the predicted
    /// reach, so its site lies 1.5 km beyond it (with 0, 3 of 2,000 runs of seed 1 at a 410 km
    /// site under the budget land 1.0 to 1.9 km long); the optimal law's arc is the predicted
    /// one, and a margin only stretches it (with 1,500 m, 11 of the same 2,000 runs beyond 50 m,
    /// its stretched arcs given up as diving, against 3 with 0; docs/site.md).
    pub fn margin_m_for(&self, law: gnc_core::GuidanceLaw) -> f64 {
        self.margin_m.unwrap_or(match law {
            gnc_core::GuidanceLaw::Flat => 1_500.0,
            gnc_core::GuidanceLaw::Optimal => 0.0,
        })
    }
}

impl Default for Target {
    fn default() -> Self {
        Target {
            site_downrange_km: None,
            coast_limit_s: 200.0,
            ignition_margin_km: None,
            ignition_floor_m: 10.0,
            site_horizon_s: None,
            hold: SiteHoldParams::default(),
            along_track: AlongTrackParams::default(),
            recoast: Recoast::default(),
            raise_burn: RaiseParams::default(),
        }
    }
}

/// The most integration steps and event segments one run may take (about 1 GB of history
/// rows): see [`Integrator::time_limit`]. The paper's scenario allows 5e4.
pub const MAX_STEPS_PER_RUN: f64 = 1e7;

/// Integration and run limits (model §6).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Integrator {
    /// Largest RK4 step between events, s.
    pub max_step: f64,
    /// A run that has not touched down by then fails, s. The work of one run is bounded through
    /// it: `time_limit / max_step + 3 time_limit / pwm.duty_cycle` (RK4 steps and event
    /// segments, each a row of a history) must not exceed [`MAX_STEPS_PER_RUN`].
    pub time_limit: f64,
    /// Touchdown root-finding tolerance on the altitude, m.
    pub touchdown_tolerance: f64,
}

/// Every parameter of a simulation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    /// Moon constants.
    pub moon: Moon,
    /// Vehicle.
    pub vehicle: Vehicle,
    /// Initial orbit and attitude.
    pub orbit: Orbit,
    /// Phase (a) guidance: the flight software's own section (gnc-core).
    pub phase_a: PhaseAParams,
    /// Phase (b) guidance: the flight software's own section (gnc-core).
    pub phase_b: BangOffBangParams,
    /// Attitude control: the flight software's own section (gnc-core).
    pub control: ControlParams,
    /// PWM: the flight software's own section (gnc-core).
    pub pwm: PwmParams,
    /// Thrust estimation from the accelerometer: the flight software's own section (gnc-core;
    /// off by default).
    pub thrust_estimation: ThrustEstimationParams,
    /// Identification of the engine delays from the accelerometer: the flight software's own
    /// section (gnc-core; off by default).
    pub delay_estimation: DelayEstimationParams,
    /// Monte Carlo dispersions.
    pub dispersions: Dispersions,
    /// Soft-touchdown envelope.
    pub envelope: Envelope,
    /// Integrator.
    pub integrator: Integrator,
    /// Navigation errors (model §11; all 0: perfect knowledge).
    pub navigation: Navigation,
    /// Actuator errors (model §11; all 0: the nominal engine and jets).
    pub actuators: ActuatorErrors,
    /// Mass-property errors (model §11; 0: the nominal inertia).
    pub mass_properties: MassProperties,
    /// The landing site and its ignition rule (model §13; no site: the paper's free range).
    pub target: Target,
}

impl Default for Moon {
    fn default() -> Self {
        Self { mu: moon::MU, radius: moon::RADIUS, j2: moon::J2, rotation_rate: moon::ROTATION_RATE }
    }
}

impl Default for Vehicle {
    fn default() -> Self {
        Self {
            mass: vehicle::MASS,
            dry_mass: 0.0,
            inertia_zz: vehicle::INERTIA_ZZ,
            diameter: vehicle::DIAMETER,
            cm_height: vehicle::CM_HEIGHT,
            pad_offset: vehicle::PAD_OFFSET,
            thrust: vehicle::THRUST,
            main_exhaust_velocity: vehicle::MAIN_EXHAUST_VELOCITY,
            jet_thrust: vehicle::JET_THRUST,
            jet_blowdown_time: vehicle::JET_BLOWDOWN_TIME,
            jet_exhaust_velocity: vehicle::JET_EXHAUST_VELOCITY,
            engine_arm: vehicle::CM_HEIGHT,
        }
    }
}

impl Default for Orbit {
    fn default() -> Self {
        Self {
            periselenium_altitude: 15_000.0,
            aposelenium_altitude: 100_000.0,
            psi0_deg: -90.0,
            rate0_deg_s: 0.0,
        }
    }
}

impl Default for Dispersions {
    fn default() -> Self {
        Self { r0_sigma: 2000.0, v0_sigma: 50.0, psi0_sigma_deg: 30.0, rate0_sigma_deg_s: 10.0 }
    }
}

impl Default for Envelope {
    fn default() -> Self {
        Self { v_r_min: -1.0, v_r_max: 0.0, v_t_rel_max: 0.3, tilt_max_deg: 2.0, rate_max_deg_s: 2.0 }
    }
}

impl Default for Integrator {
    fn default() -> Self {
        // max_step: chosen by the step-halving study of docs/results.md ("Integration step"),
        // checked by tests/invariants.rs.
        Self { max_step: 0.05, time_limit: 1000.0, touchdown_tolerance: 1e-8 }
    }
}

/// Keys of earlier versions that moved, as (old, new) dotted paths: a configuration that uses an
/// old key is rejected with a message naming the new one.
pub const RENAMED_KEYS: &[(&str, &str)] = &[
    ("phase_a.theta0_guess_deg", "phase_a.flat.theta0_guess_deg"),
    ("phase_a.thetaf_guess_deg", "phase_a.flat.thetaf_guess_deg"),
    ("phase_a.tolerance", "phase_a.flat.tolerance"),
    ("phase_a.max_iterations", "phase_a.flat.max_iterations"),
];

/// The error for a configuration that uses a renamed key, if `has(section, key)` finds one.
pub fn check_renamed_keys(has: impl Fn(&str, &str) -> bool) -> Result<(), ConfigError> {
    let found: Vec<String> = RENAMED_KEYS
        .iter()
        .filter(|(old, _)| old.split_once('.').is_some_and(|(section, key)| has(section, key)))
        .map(|(old, new)| format!("{old} was renamed: use {new}"))
        .collect();
    if found.is_empty() { Ok(()) } else { Err(ConfigError::Parse(found.join("; "))) }
}

/// Merges `overlay` into `base`, sub-tables key by key.
fn merge_tables(base: &mut toml::Table, overlay: toml::Table) {
    for (key, value) in overlay {
        match (base.get_mut(&key), value) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge_tables(b, o),
            (_, value) => {
                base.insert(key, value);
            }
        }
    }
}

impl Config {
    /// The paper's literal rules on its scenario: this project's four departures from the paper
    /// (pad lever, guard band, terminal jet horizon, anti-windup) switched off.
    /// [`Config::default`] is this project's configuration: the paper's scenario with them on.
    pub fn paper_rules() -> Self {
        Config {
            phase_b: BangOffBangParams::paper_rules(),
            control: ControlParams::paper_rules(),
            ..Self::default()
        }
    }

    /// Parses a TOML document over `base`, unvalidated ([`Config::from_toml_str_over`]
    /// validates): fields the document gives replace the base's; renamed keys are refused.
    pub(crate) fn parse_toml_over(base: &Config, text: &str) -> Result<Self, ConfigError> {
        if *base == Config::default() {
            let table: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
            check_renamed_keys(|section, key| {
                table.get(section).and_then(toml::Value::as_table).is_some_and(|t| t.contains_key(key))
            })?;
            // Parsed again as a Config for messages that point at the line of a bad key or value.
            return toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()));
        }
        let overlay: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        check_renamed_keys(|section, key| {
            overlay.get(section).and_then(toml::Value::as_table).is_some_and(|t| t.contains_key(key))
        })?;
        let mut merged = toml::Table::try_from(base).map_err(|e| ConfigError::Parse(e.to_string()))?;
        merge_tables(&mut merged, overlay);
        merged.try_into().map_err(|e: toml::de::Error| ConfigError::Parse(e.to_string()))
    }

    /// The whole configuration as TOML. An absent site (the free-range descent) is written as
    /// a comment of the `[target]` section, so that the text reads back to the same
    /// configuration.
    pub fn to_toml_string(&self) -> String {
        let mut text = toml::to_string_pretty(self).expect("a Config always serialises to TOML");
        if self.target.ignition_margin_km.is_none() {
            text = text.replacen(
                "[target]\n",
                "[target]\n# ignition_margin_km: absent, the law's own (1.5 km flat, 0 optimal)\n",
                1,
            );
        }
        if self.target.recoast.margin_m.is_none() {
            text = text.replacen(
                "[target.recoast]\n",
                "[target.recoast]\n# margin_m: absent, the law's own (1500 m flat, 0 optimal)\n",
                1,
            );
        }
        if self.target.site_horizon_s.is_none() {
            text = text.replacen(
                "[target]\n",
                "[target]\n# site_horizon_s: absent, the law's own (40 s flat, 60 s optimal)\n",
                1,
            );
        }
        if self.target.site_downrange_km.is_none() {
            text = text.replacen(
                "[target]\n",
                "[target]\n# site_downrange_km: absent, the paper's free-range descent (no site, no coast)\n",
                1,
            );
        }
        text
    }

    /// The surface-relative speed at the nominal periselenium, v_t - omega_M r_p, m/s: what
    /// phase (a) must remove.
    pub fn braking_speed(&self) -> f64 {
        let r_p = self.moon.radius + self.orbit.periselenium_altitude;
        self.periselenium_speed() - self.moon.rotation_rate * r_p
    }

    /// A lower bound on the time the main engine needs to brake the nominal start, s: the burn
    /// at full thrust whose velocity change c ln(m0 / m) (Tsiolkovsky, with the mass flow
    /// T / c) equals the surface-relative speed v0 ([`Config::braking_speed`]),
    /// t = (m0 c / T) (1 - exp(-v0 / c)). Any descent takes at least that: the horizontal
    /// velocity change alone needs it, whatever the thrust's direction, and holding the
    /// vehicle against gravity only adds to it.
    pub fn min_braking_time(&self) -> f64 {
        let v = &self.vehicle;
        let c = v.main_exhaust_velocity;
        v.mass * c / v.thrust * -libm::expm1(-self.braking_speed() / c)
    }

    /// The nominal periselenium speed from vis-viva, m/s.
    pub fn periselenium_speed(&self) -> f64 {
        let r_p = self.moon.radius + self.orbit.periselenium_altitude;
        let r_a = self.moon.radius + self.orbit.aposelenium_altitude;
        let sma = 0.5 * (r_p + r_a);
        libm::sqrt(self.moon.mu * (2.0 / r_p - 1.0 / sma))
    }
}
