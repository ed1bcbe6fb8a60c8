//! The one configuration of a simulation or campaign: every parameter of docs/model.md §1-9.
//!
//! [`Config::default`] is this project's configuration of the paper's scenario and
//! [`Config::paper_rules`] the paper's literal rules. A TOML file that gives only
//! some fields takes the rest from it; unknown keys are rejected. Angles are in degrees at this
//! interface (field names end in `_deg` or `_deg_s`) and in radians everywhere inside.

use serde::{Deserialize, Serialize};
use std::path::Path;

use gnc_core::constants::{moon, vehicle};
use gnc_core::{
    AlongTrackParams, BangOffBangParams, ControlParams, DelayEstimationParams, GncError, PhaseAParams,
    PwmParams, RaiseParams, RecoastParams, SiteHoldParams, ThrustEstimationParams,
};

use crate::error::ConfigError;
use crate::model::error_model::{ActuatorErrors, MassProperties, Navigation};

mod messages;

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
    /// The mid-course coast (`[target.recoast]`, gnc-core's section, model §13.4): off unless
    /// `check_s` > 0.
    pub recoast: RecoastParams,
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
            recoast: RecoastParams::default(),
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

struct Check<'a> {
    errors: &'a mut Vec<String>,
}

impl Check<'_> {
    fn finite(&mut self, name: &str, v: f64) -> bool {
        if v.is_finite() {
            true
        } else {
            self.errors.push(format!("{name} = {v}: must be finite"));
            false
        }
    }
    fn positive(&mut self, name: &str, v: f64) {
        if self.finite(name, v) && v <= 0.0 {
            self.errors.push(format!("{name} = {v}: must be > 0"));
        }
    }
    fn non_negative(&mut self, name: &str, v: f64) {
        if self.finite(name, v) && v < 0.0 {
            self.errors.push(format!("{name} = {v}: must be >= 0"));
        }
    }
    /// A finite `v` above `hi` (a non-finite one is another check's).
    fn at_most(&mut self, name: &str, v: f64, hi: f64, why: &str) {
        if v.is_finite() && v > hi {
            self.errors.push(format!("{name} = {v}: must be <= {hi} {why}"));
        }
    }
    fn range(&mut self, name: &str, v: f64, lo: f64, hi: f64) {
        if self.finite(name, v) && !(lo..=hi).contains(&v) {
            self.errors.push(format!("{name} = {v}: must be in [{lo}, {hi}]"));
        }
    }
    /// The violations a gnc-core section reports, as `section.field = value: must be bound`.
    fn section(&mut self, section: &str, check: impl FnOnce(&mut dyn FnMut(GncError))) {
        check(&mut |e: GncError| {
            self.errors.push(format!("{section}.{} = {}: must be {}", e.name, e.value, e.bound));
        });
    }
    fn require(&mut self, ok: bool, msg: impl FnOnce() -> String) {
        if !ok {
            self.errors.push(msg());
        }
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

    /// Parses a TOML document; absent fields take the default values. The result is validated.
    pub fn from_toml_str(text: &str) -> Result<Self, ConfigError> {
        let table: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        check_renamed_keys(|section, key| {
            table.get(section).and_then(toml::Value::as_table).is_some_and(|t| t.contains_key(key))
        })?;
        // Parsed again as a Config for messages that point at the line of a bad key or value.
        let cfg: Config = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Parses a TOML document over `base`: fields the document gives replace the base's, the
    /// others keep the base's values (with `base` = [`Config::default`] this is
    /// [`Config::from_toml_str`]). The result is validated.
    pub fn from_toml_str_over(base: &Config, text: &str) -> Result<Self, ConfigError> {
        if *base == Config::default() {
            return Self::from_toml_str(text);
        }
        let overlay: toml::Table = toml::from_str(text).map_err(|e| ConfigError::Parse(e.to_string()))?;
        check_renamed_keys(|section, key| {
            overlay.get(section).and_then(toml::Value::as_table).is_some_and(|t| t.contains_key(key))
        })?;
        let mut merged = toml::Table::try_from(base).map_err(|e| ConfigError::Parse(e.to_string()))?;
        merge_tables(&mut merged, overlay);
        let cfg: Config =
            merged.try_into().map_err(|e: toml::de::Error| ConfigError::Parse(e.to_string()))?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Loads and validates a TOML file over `base` (see [`Config::from_toml_str_over`]).
    pub fn from_toml_file_over(base: &Config, path: &Path) -> Result<Self, ConfigError> {
        let text =
            std::fs::read_to_string(path).map_err(|e| ConfigError::Io(format!("{}: {e}", path.display())))?;
        Self::from_toml_str_over(base, &text).map_err(|e| match e {
            ConfigError::Parse(m) => ConfigError::Parse(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// Loads and validates a TOML file.
    pub fn from_toml_file(path: &Path) -> Result<Self, ConfigError> {
        Self::from_toml_file_over(&Config::default(), path)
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

    /// Checks every value for physical sense; the error lists each offending field with its bound.
    pub fn validate(&self) -> Result<(), ConfigError> {
        let mut errors = Vec::new();
        let mut c = Check { errors: &mut errors };
        let m = &self.moon;
        c.positive("moon.mu", m.mu);
        c.positive("moon.radius", m.radius);
        c.non_negative("moon.j2", m.j2);
        c.finite("moon.rotation_rate", m.rotation_rate);

        let v = &self.vehicle;
        c.positive("vehicle.mass", v.mass);
        c.non_negative("vehicle.dry_mass", v.dry_mass);
        c.require(v.dry_mass < v.mass || v.dry_mass.is_nan() || v.mass.is_nan(), || {
            format!("vehicle.dry_mass = {}: must be < vehicle.mass = {}", v.dry_mass, v.mass)
        });
        c.positive("vehicle.inertia_zz", v.inertia_zz);
        c.positive("vehicle.diameter", v.diameter);
        c.positive("vehicle.cm_height", v.cm_height);
        c.non_negative("vehicle.pad_offset", v.pad_offset);
        c.positive("vehicle.thrust", v.thrust);
        c.positive("vehicle.main_exhaust_velocity", v.main_exhaust_velocity);
        c.positive("vehicle.jet_thrust", v.jet_thrust);
        c.positive("vehicle.jet_blowdown_time", v.jet_blowdown_time);
        c.positive("vehicle.jet_exhaust_velocity", v.jet_exhaust_velocity);
        c.non_negative("vehicle.engine_arm", v.engine_arm);
        if [v.thrust, v.mass, m.mu, m.radius].iter().all(|x| x.is_finite() && *x > 0.0) {
            let g_surface = m.mu / (m.radius * m.radius);
            let accel = v.thrust / v.mass;
            c.require(accel > g_surface, || {
                format!(
                    "vehicle.thrust = {}: too weak to hover, thrust/mass = {accel:.4} m/s^2 must exceed \
                     surface gravity mu/R_M^2 = {g_surface:.4} m/s^2",
                    v.thrust
                )
            });
        }

        let o = &self.orbit;
        c.positive("orbit.periselenium_altitude", o.periselenium_altitude);
        c.finite("orbit.aposelenium_altitude", o.aposelenium_altitude);
        c.require(
            o.aposelenium_altitude >= o.periselenium_altitude || !o.aposelenium_altitude.is_finite(),
            || {
                format!(
                    "orbit.aposelenium_altitude = {}: must be >= orbit.periselenium_altitude = {}",
                    o.aposelenium_altitude, o.periselenium_altitude
                )
            },
        );
        c.finite("orbit.psi0_deg", o.psi0_deg);
        c.finite("orbit.rate0_deg_s", o.rate0_deg_s);

        let a = &self.phase_a;
        let b = &self.phase_b;
        let p = &self.pwm;
        c.section("phase_a", |r| a.check(r));
        c.section("phase_b", |r| b.check(r));
        c.section("control", |r| self.control.check(r));
        c.section("pwm", |r| p.check(r));
        c.section("thrust_estimation", |r| self.thrust_estimation.check(r));
        c.section("delay_estimation", |r| self.delay_estimation.check(r));
        c.section("target.hold", |r| self.target.hold.check(r));
        c.section("target.along_track", |r| self.target.along_track.check(r));
        // The filter squares these (variances): beyond the Moon's size its estimate overflows.
        let along = &self.target.along_track;
        let moon = "(the Moon's circumference is 1.09e7 m)";
        c.at_most("target.along_track.initial_error_m", along.initial_error_m, 1e7, moon);
        c.at_most("target.along_track.fix_noise_m", along.fix_noise_m, 1e7, moon);
        c.at_most(
            "target.along_track.velocity_noise_m_s",
            along.velocity_noise_m_s,
            1e3,
            "(an orbit is 1.7e3 m/s)",
        );
        c.section("target.recoast", |r| self.target.recoast.check(r));
        c.section("target.raise_burn", |r| self.target.raise_burn.check(r));
        let hold = &self.target.hold;
        c.require(
            hold.hover_altitude_m <= a.hover_altitude || hold.hover_altitude_m.is_nan() || a.hover_altitude.is_nan(),
            || {
            format!(
                "target.hold.hover_altitude_m = {}: must be <= phase_a.hover_altitude = {} (phase (b) hovers below phase (a)'s hover point)",
                hold.hover_altitude_m, a.hover_altitude
            )
            },
        );
        c.require(
            a.hover_altitude > v.cm_height || a.hover_altitude.is_nan() || v.cm_height.is_nan(),
            || {
                format!(
                    "phase_a.hover_altitude = {}: must be > vehicle.cm_height = {}",
                    a.hover_altitude, v.cm_height
                )
            },
        );
        c.require(
            a.hover_altitude < o.periselenium_altitude
                || a.hover_altitude.is_nan()
                || o.periselenium_altitude.is_nan(),
            || {
                format!(
                    "phase_a.hover_altitude = {}: must be < orbit.periselenium_altitude = {}",
                    a.hover_altitude, o.periselenium_altitude
                )
            },
        );
        if [v.thrust, v.mass, v.main_exhaust_velocity, a.dt].iter().all(|x| x.is_finite() && *x > 0.0) {
            c.require(v.thrust / v.mass * a.dt < v.main_exhaust_velocity, || {
                format!(
                    "phase_a.dt = {}: thrust/mass * dt must be < vehicle.main_exhaust_velocity (Eq. 20)",
                    a.dt
                )
            });
        }
        if p.duty_cycle > 0.0 && p.duty_cycle.is_finite() {
            for (name, dt) in [("phase_a.dt", a.dt), ("phase_b.dt", b.dt)] {
                let n = dt / p.duty_cycle;
                c.require(n.is_finite() && n >= 1.0 && (n - n.round()).abs() < 1e-9, || {
                    format!(
                        "{name} = {dt}: must be a whole multiple of pwm.duty_cycle = {} (samples fall on control cycles)",
                        p.duty_cycle
                    )
                });
            }
        }

        let d = &self.dispersions;
        c.non_negative("dispersions.r0_sigma", d.r0_sigma);
        c.non_negative("dispersions.v0_sigma", d.v0_sigma);
        c.non_negative("dispersions.psi0_sigma_deg", d.psi0_sigma_deg);
        c.non_negative("dispersions.rate0_sigma_deg_s", d.rate0_sigma_deg_s);

        let e = &self.envelope;
        c.finite("envelope.v_r_min", e.v_r_min);
        c.finite("envelope.v_r_max", e.v_r_max);
        c.require(e.v_r_min <= e.v_r_max || e.v_r_min.is_nan() || e.v_r_max.is_nan(), || {
            format!("envelope.v_r_min = {}: must be <= envelope.v_r_max = {}", e.v_r_min, e.v_r_max)
        });
        c.non_negative("envelope.v_t_rel_max", e.v_t_rel_max);
        c.non_negative("envelope.tilt_max_deg", e.tilt_max_deg);
        c.non_negative("envelope.rate_max_deg_s", e.rate_max_deg_s);

        for (name, sigma) in self.navigation.fields() {
            c.non_negative(name, sigma);
        }
        for (name, sigma) in self.actuators.fields() {
            c.non_negative(name, sigma);
        }
        c.non_negative("mass_properties.inertia_bias_rel", self.mass_properties.inertia_bias_rel);
        self.check_delays(&mut c, 1.0);

        let t = &self.target;
        if let Some(site) = t.site_downrange_km {
            c.non_negative("target.site_downrange_km", site);
        }
        c.range("target.coast_limit_s", t.coast_limit_s, 1.0, 1000.0);
        // Only with a site: a free-range descent never coasts.
        c.require(
            t.site_downrange_km.is_none()
                || t.coast_limit_s < self.integrator.time_limit
                || t.coast_limit_s.is_nan()
                || self.integrator.time_limit.is_nan(),
            || {
                format!(
                    "target.coast_limit_s = {}: must be < integrator.time_limit = {}",
                    t.coast_limit_s, self.integrator.time_limit
                )
            },
        );
        if let Some(margin) = t.ignition_margin_km {
            c.range("target.ignition_margin_km", margin, -50.0, 50.0);
        }
        c.finite("target.ignition_floor_m", t.ignition_floor_m);
        if let Some(horizon) = t.site_horizon_s {
            c.range("target.site_horizon_s", horizon, 0.0, 300.0);
        }
        c.require(
            (0.0..a.hover_altitude).contains(&t.ignition_floor_m)
                || t.ignition_floor_m.is_nan()
                || a.hover_altitude.is_nan(),
            || {
                format!(
                    "target.ignition_floor_m = {}: must be in [0, phase_a.hover_altitude = {})",
                    t.ignition_floor_m, a.hover_altitude
                )
            },
        );

        let i = &self.integrator;
        c.range("integrator.max_step", i.max_step, 1e-6, 1.0);
        c.positive("integrator.time_limit", i.time_limit);
        let steps = i.time_limit / i.max_step + 3.0 * i.time_limit / p.duty_cycle;
        c.require(steps.is_nan() || steps <= MAX_STEPS_PER_RUN, || {
            let longest = MAX_STEPS_PER_RUN / (1.0 / i.max_step + 3.0 / p.duty_cycle);
            format!(
                "integrator.time_limit = {}: must be <= {longest:.2} s, so that time_limit / integrator.max_step \
                 + 3 time_limit / pwm.duty_cycle <= {MAX_STEPS_PER_RUN:e} steps (the work and history of \
                 one run)",
                i.time_limit
            )
        });
        c.range("integrator.touchdown_tolerance", i.touchdown_tolerance, 1e-9, 1e-3);
        if c.errors.is_empty() {
            self.check_braking(&mut c);
        }

        if errors.is_empty()
            && let Some(why) = crate::model::site::unreachable_site(self)
        {
            errors.push(why);
        }
        if errors.is_empty() { Ok(()) } else { Err(ConfigError::Invalid(messages::tidy(errors))) }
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

    /// The nominal start must be brakeable: within the time limit at full thrust
    /// ([`Config::min_braking_time`]), and with the propellant above the dry mass
    /// (c ln(m0 / m_dry) >= v0). Called on an otherwise valid configuration.
    fn check_braking(&self, c: &mut Check<'_>) {
        let v = &self.vehicle;
        let v0 = self.braking_speed();
        let limit = self.integrator.time_limit;
        let t_min = self.min_braking_time();
        c.require(t_min < limit, || {
            let thrust_min = v.mass * v.main_exhaust_velocity * -libm::expm1(-v0 / v.main_exhaust_velocity) / limit;
            format!(
                "vehicle.thrust = {}: cannot brake the nominal start within integrator.time_limit = {limit} s: \
                 removing the surface-relative speed v0 = {v0:.1} m/s takes at least (m0 c / T)(1 - exp(-v0 / c)) \
                 = {t_min:.1} s at full thrust; must be > {thrust_min:.1} N (or a longer time limit)",
                v.thrust
            )
        });
        if v.dry_mass > 0.0 {
            let dv = v.main_exhaust_velocity * libm::log(v.mass / v.dry_mass);
            c.require(dv > v0, || {
                format!(
                    "vehicle.dry_mass = {}: the propellant cannot brake the nominal start: its velocity change \
                     c ln(m0 / m_dry) = {dv:.1} m/s must exceed the surface-relative speed v0 = {v0:.1} m/s, \
                     so dry_mass must be < {:.1} kg",
                    v.dry_mass,
                    v.mass * libm::exp(-v0 / v.main_exhaust_velocity)
                )
            });
        }
    }

    /// Checks that the engine delays, multiplied by `error_scale`, stay shorter than phase_b.dt:
    /// a command then takes effect before the next one (the simulator holds one pending
    /// engine transition).
    fn check_delays(&self, c: &mut Check<'_>, error_scale: f64) {
        let dt = self.phase_b.dt;
        for (name, delay) in [
            ("actuators.ignition_delay", self.actuators.ignition_delay),
            ("actuators.shutdown_delay", self.actuators.shutdown_delay),
        ] {
            let scaled = delay * error_scale;
            c.require(scaled < dt || scaled.is_nan() || dt.is_nan(), || {
                if error_scale == 1.0 {
                    format!("{name} = {delay}: must be < phase_b.dt = {dt}")
                } else {
                    format!(
                        "{name} = {delay}: times the error scale {error_scale} must be < phase_b.dt = {dt}"
                    )
                }
            });
        }
    }

    /// Validates the configuration with its error sigmas and delays multiplied by
    /// `error_scale` (finite, >= 0): the scaled delays must stay below phase_b.dt.
    pub fn validate_scaled(&self, error_scale: f64) -> Result<(), ConfigError> {
        self.validate()?;
        if !(error_scale.is_finite() && error_scale >= 0.0) {
            return Err(ConfigError::Argument {
                name: "error_scale",
                value: error_scale.to_string(),
                bound: "must be finite and >= 0".into(),
            });
        }
        let mut errors = Vec::new();
        self.check_delays(&mut Check { errors: &mut errors }, error_scale);
        if errors.is_empty() { Ok(()) } else { Err(ConfigError::Invalid(messages::tidy(errors))) }
    }

    /// The nominal periselenium speed from vis-viva, m/s.
    pub fn periselenium_speed(&self) -> f64 {
        let r_p = self.moon.radius + self.orbit.periselenium_altitude;
        let r_a = self.moon.radius + self.orbit.aposelenium_altitude;
        let sma = 0.5 * (r_p + r_a);
        libm::sqrt(self.moon.mu * (2.0 / r_p - 1.0 / sma))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_and_non_finite_values_have_one_readable_message_each() {
        let mut cfg = Config::default();
        cfg.target.along_track.initial_error_m = 1e300;
        cfg.target.along_track.velocity_noise_m_s = 1e300;
        let e = cfg.validate().unwrap_err().to_string();
        assert!(e.contains("target.along_track.initial_error_m = 1e300: must be <= 10000000"), "{e}");
        assert!(e.contains("target.along_track.velocity_noise_m_s = 1e300: must be <= 1000"), "{e}");
        let mut cfg = Config::default();
        cfg.vehicle.dry_mass = f64::INFINITY;
        cfg.vehicle.cm_height = 1e300;
        let e = cfg.validate().unwrap_err().to_string();
        assert_eq!(e.matches("vehicle.dry_mass").count(), 1, "{e}");
        assert!(e.contains("vehicle.dry_mass = inf: must be finite"), "{e}");
        assert!(e.contains("vehicle.cm_height = 1e300") && !e.contains("0000000000"), "{e}");
    }

    #[test]
    fn paper_config_is_valid_and_round_trips_through_toml() {
        let cfg = Config::default();
        cfg.validate().unwrap();
        let text = cfg.to_toml_string();
        assert_eq!(Config::from_toml_str(&text).unwrap(), cfg);
    }

    #[test]
    fn a_toml_over_the_paper_rules_keeps_them_where_it_is_silent() {
        let base = Config::paper_rules();
        let cfg =
            Config::from_toml_str_over(&base, "[phase_b]\npad_lever = 0.5\n[vehicle]\nthrust = 5000.0\n")
                .unwrap();
        assert_eq!(cfg.phase_b.pad_lever, 0.5);
        assert_eq!(cfg.vehicle.thrust, 5000.0);
        assert_eq!(cfg.phase_b.v_r_guard, 0.0);
        assert!(!cfg.control.freeze_adaptation_when_saturated);
        assert_eq!(Config::from_toml_str_over(&base, "").unwrap(), base);
        let e = Config::from_toml_str_over(&base, "[phase_b]\nbogus = 1.0\n").unwrap_err().to_string();
        assert!(e.contains("bogus"), "{e}");
        let e = Config::from_toml_str_over(&base, "[phase_a]\ntolerance = 1e-9\n").unwrap_err().to_string();
        assert!(e.contains("phase_a.flat.tolerance"), "{e}");
        let e = Config::from_toml_str("[phase_a]\ntheta0_guess_deg = 170.0\n").unwrap_err().to_string();
        assert!(e.contains("phase_a.theta0_guess_deg was renamed: use phase_a.flat.theta0_guess_deg"), "{e}");
        // The paper's rules differ from the default in exactly this project's four departures.
        let d = Config::default();
        assert_eq!(
            (base.phase_b.pad_lever, base.phase_b.v_r_guard, base.phase_b.terminal_jet_horizon),
            (0.0, 0.0, 0.0)
        );
        assert_eq!(
            (d.phase_b.pad_lever, d.phase_b.v_r_guard, d.phase_b.terminal_jet_horizon),
            (1.0, 0.005, 0.4)
        );
        assert!(d.control.freeze_adaptation_when_saturated);
        let mut undo = d.clone();
        undo.phase_b = base.phase_b;
        undo.control = base.control;
        assert_eq!(undo, base);
    }

    #[test]
    fn partial_toml_takes_the_rest_from_the_paper() {
        let cfg =
            Config::from_toml_str("[vehicle]\nthrust = 5000.0\n[integrator]\nmax_step = 0.02\n").unwrap();
        assert_eq!(cfg.vehicle.thrust, 5000.0);
        assert_eq!(cfg.integrator.max_step, 0.02);
        assert_eq!(cfg.vehicle.mass, 1283.0);
        assert_eq!(cfg.moon, Moon::default());
    }

    #[test]
    fn unknown_keys_are_rejected_with_their_name() {
        let err = Config::from_toml_str("[vehicle]\nthrust_n = 5000.0\n").unwrap_err().to_string();
        assert!(err.contains("thrust_n"), "{err}");
        let err = Config::from_toml_str("[vehicel]\n").unwrap_err().to_string();
        assert!(err.contains("vehicel"), "{err}");
    }

    type Edit = Box<dyn FnOnce(&mut Config)>;

    fn invalid(edit: impl FnOnce(&mut Config)) -> String {
        let mut cfg = Config::default();
        edit(&mut cfg);
        cfg.validate().unwrap_err().to_string()
    }

    #[test]
    fn non_physical_values_name_the_field_and_the_bound() {
        let cases: Vec<(Edit, &str, &str)> = vec![
            (Box::new(|c| c.vehicle.mass = 0.0), "vehicle.mass", "> 0"),
            (Box::new(|c| c.vehicle.mass = -5.0), "vehicle.mass", "> 0"),
            (Box::new(|c| c.vehicle.thrust = f64::NAN), "vehicle.thrust", "finite"),
            (Box::new(|c| c.vehicle.thrust = 1500.0), "vehicle.thrust", "too weak to hover"),
            (Box::new(|c| c.vehicle.inertia_zz = 0.0), "vehicle.inertia_zz", "> 0"),
            (Box::new(|c| c.vehicle.jet_thrust = f64::INFINITY), "vehicle.jet_thrust", "finite"),
            (Box::new(|c| c.dispersions.r0_sigma = -1.0), "dispersions.r0_sigma", ">= 0"),
            (Box::new(|c| c.phase_a.dt = 0.0), "phase_a.dt", "> 0"),
            (Box::new(|c| c.phase_b.dt = 0.25), "phase_b.dt", "multiple"),
            (Box::new(|c| c.pwm.min_on_time = 0.2), "pwm.min_on_time", "< duty_cycle"),
            (Box::new(|c| c.integrator.max_step = 0.0), "integrator.max_step", "[0.000001, 1]"),
            (Box::new(|c| c.integrator.time_limit = 1e300), "integrator.time_limit", "<= 1e7"),
            (Box::new(|c| c.integrator.max_step = 1e-5), "integrator.time_limit", "must be <= 99.97 s"),
            (Box::new(|c| c.phase_b.r11_attitude = 0.9995), "phase_b.r11_attitude", "< r11_vertical"),
            (Box::new(|c| c.control.natural_frequency = -4.0), "control.natural_frequency", "> 0"),
            (Box::new(|c| c.envelope.v_r_min = 1.0), "envelope.v_r_min", "<= envelope.v_r_max"),
            (
                Box::new(|c| {
                    c.vehicle.thrust = 2200.0;
                    c.integrator.time_limit = 700.0;
                }),
                "vehicle.thrust",
                "cannot brake the nominal start within integrator.time_limit = 700 s",
            ),
            (Box::new(|c| c.vehicle.dry_mass = 900.0), "vehicle.dry_mass", "cannot brake the nominal start"),
        ];
        for (edit, field, bound) in cases {
            let msg = invalid(edit);
            assert!(msg.contains(field) && msg.contains(bound), "expected {field} / {bound} in: {msg}");
        }
    }

    #[test]
    fn the_braking_bound_is_the_rocket_equation() {
        let mut cfg = Config::default();
        // v0 = 1692.338 m/s - omega_M r_p = 1687.676 m/s; the default engine needs at least
        // (1283 * 3000 / 4730)(1 - exp(-v0 / 3000)) = 350.1 s (it flies phase (a) in ~370 s).
        let v0 = cfg.braking_speed();
        assert!((v0 - (1692.338352097378 - 2.6617e-6 * 1_752_400.0)).abs() < 1e-9, "{v0}");
        let t = cfg.min_braking_time();
        let expected = 1283.0 * 3000.0 / 4730.0 * (1.0 - (-v0 / 3000.0).exp());
        assert!((t - expected).abs() < 1e-9 && (t - 350.11).abs() < 0.01, "{t}");
        // A burn of exactly that time at full thrust gives exactly v0 (Tsiolkovsky).
        let m_end = 1283.0 - 4730.0 / 3000.0 * t;
        assert!((3000.0 * (1283.0 / m_end).ln() - v0).abs() < 1e-9);
        // The bound in the message is the thrust at which t_min equals the time limit.
        cfg.vehicle.thrust = 2200.0;
        cfg.integrator.time_limit = 700.0;
        let msg = cfg.validate().unwrap_err().to_string();
        let thrust_min = 1283.0 * 3000.0 * (1.0 - (-v0 / 3000.0).exp()) / 700.0;
        assert!(msg.contains(&format!("must be > {thrust_min:.1} N")), "{msg}");
        cfg.vehicle.thrust = thrust_min * 1.001;
        cfg.validate().unwrap();
    }

    #[test]
    fn periselenium_speed_matches_vis_viva() {
        let v = Config::default().periselenium_speed();
        assert!((v - 1692.338352097378).abs() < 1e-6, "{v}");
    }
}
