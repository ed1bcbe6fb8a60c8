//! The error model (model §11): what is wrong with the sensors and the hardware, on the truth
//! side. Three configuration sections give the 1-sigma values (every one 0 by default: the
//! paper's ideal scenario); [`ErrorDraws`] holds the per-run draws of one run.
//!
//! - `[navigation]`: what the sensors get wrong. A `*_bias` is drawn once per run, a `*_noise`
//!   at every measurement instant ([`crate::model::sensors`]). Each quantity has an absolute term and,
//!   for altitude and velocity, a relative one (a fraction of the true magnitude).
//! - `[actuators]`: what the main engine and the side jets do differently from their nominal
//!   values ([`crate::model::actuators`]).
//! - `[mass_properties]`: the true inertia.
//!
//! The flight software never sees these values: it flies with its own nominal models
//! (`crate::flight::computer`), and whatever it assumes about its errors is its own configuration.

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::model::sampling::standard_normal_pair;

/// Navigation errors (model §11), 1-sigma. Biases are drawn once per run, noises at every
/// measurement instant. An absolute and a relative term are drawn independently (an offset and
/// a scale-factor error of the sensor).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct Navigation {
    /// Altitude offset bias, m.
    pub altitude_bias: f64,
    /// Altitude scale-factor bias, fraction of the altitude.
    pub altitude_bias_rel: f64,
    /// Altitude white noise, m.
    pub altitude_noise: f64,
    /// Altitude white noise, fraction of the altitude.
    pub altitude_noise_rel: f64,
    /// Velocity offset bias, m/s, drawn independently on v_r and v_t.
    pub velocity_bias: f64,
    /// Velocity scale-factor bias, fraction of the surface-relative speed, on v_r and v_t.
    pub velocity_bias_rel: f64,
    /// Velocity white noise, m/s, on v_r and v_t.
    pub velocity_noise: f64,
    /// Velocity white noise, fraction of the surface-relative speed, on v_r and v_t.
    pub velocity_noise_rel: f64,
    /// Attitude bias, deg.
    pub attitude_bias_deg: f64,
    /// Attitude white noise, deg.
    pub attitude_noise_deg: f64,
    /// Rate bias, deg/s.
    pub rate_bias_deg_s: f64,
    /// Rate white noise, deg/s.
    pub rate_noise_deg_s: f64,
    /// Mass-knowledge bias: the flight software's mass is m (1 + b).
    pub mass_bias_rel: f64,
    /// Accelerometer bias on the specific force along x_b, m/s^2. The accelerometer delivers
    /// the mean specific force over each control cycle (an IMU's delta-velocity divided by the
    /// cycle), read only by a flight computer whose `[thrust_estimation]` or
    /// `[delay_estimation]` is on.
    pub accelerometer_bias: f64,
    /// Accelerometer scale-factor bias (fraction of the specific force).
    pub accelerometer_bias_rel: f64,
    /// Accelerometer white noise per sample (per control cycle), m/s^2.
    pub accelerometer_noise: f64,
    /// Along-track position bias, m (model §13: the knowledge of a terrain-relative navigation
    /// fix against its map): the measured right ascension is xi + b / R_M. Applied only with a
    /// landing site (`[target] site_downrange_km`): a free-range descent does not use its
    /// position along track.
    pub downrange_bias: f64,
    /// Along-track position white noise per navigation instant, m (applied only with a site, as
    /// `downrange_bias`; drawn from a stream of its own).
    pub downrange_noise: f64,
}

/// Actuator errors (model §11), 1-sigma per run; the delays are deterministic.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct ActuatorErrors {
    /// True main thrust T (1 + b).
    pub thrust_bias_rel: f64,
    /// True main exhaust velocity c_M (1 + b).
    pub exhaust_velocity_bias_rel: f64,
    /// Time from an engine-on command to thrust, s (deterministic).
    pub ignition_delay: f64,
    /// Time from an engine-off command to no thrust, s (deterministic).
    pub shutdown_delay: f64,
    /// Thrust direction off x_b in the plane of motion, deg.
    pub misalignment_deg: f64,
    /// Lateral offset of the centre of mass from the thrust axis, along y_b, m.
    pub cm_offset: f64,
    /// True side-jet thrust F_SJ(t) (1 + b).
    pub jet_thrust_bias_rel: f64,
}

/// Mass-property errors (model §11), 1-sigma per run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
#[serde(default, deny_unknown_fields)]
pub struct MassProperties {
    /// True I_zz,0 (1 + b); the flight software keeps its configured estimate.
    pub inertia_bias_rel: f64,
}

impl Navigation {
    /// `(field, value)` of every sigma, for validation and scaling.
    pub fn fields(&self) -> [(&'static str, f64); 18] {
        [
            ("navigation.altitude_bias", self.altitude_bias),
            ("navigation.altitude_bias_rel", self.altitude_bias_rel),
            ("navigation.altitude_noise", self.altitude_noise),
            ("navigation.altitude_noise_rel", self.altitude_noise_rel),
            ("navigation.velocity_bias", self.velocity_bias),
            ("navigation.velocity_bias_rel", self.velocity_bias_rel),
            ("navigation.velocity_noise", self.velocity_noise),
            ("navigation.velocity_noise_rel", self.velocity_noise_rel),
            ("navigation.attitude_bias_deg", self.attitude_bias_deg),
            ("navigation.attitude_noise_deg", self.attitude_noise_deg),
            ("navigation.rate_bias_deg_s", self.rate_bias_deg_s),
            ("navigation.rate_noise_deg_s", self.rate_noise_deg_s),
            ("navigation.mass_bias_rel", self.mass_bias_rel),
            ("navigation.accelerometer_bias", self.accelerometer_bias),
            ("navigation.accelerometer_bias_rel", self.accelerometer_bias_rel),
            ("navigation.accelerometer_noise", self.accelerometer_noise),
            ("navigation.downrange_bias", self.downrange_bias),
            ("navigation.downrange_noise", self.downrange_noise),
        ]
    }

    /// Whether any measurement noise is configured (the noise stream is only drawn then).
    pub fn has_noise(&self) -> bool {
        [
            self.altitude_noise,
            self.altitude_noise_rel,
            self.velocity_noise,
            self.velocity_noise_rel,
            self.attitude_noise_deg,
            self.rate_noise_deg_s,
            self.accelerometer_noise,
        ]
        .iter()
        .any(|s| *s != 0.0)
    }
}

impl ActuatorErrors {
    /// `(field, value)` of every value, for validation.
    pub fn fields(&self) -> [(&'static str, f64); 7] {
        [
            ("actuators.thrust_bias_rel", self.thrust_bias_rel),
            ("actuators.exhaust_velocity_bias_rel", self.exhaust_velocity_bias_rel),
            ("actuators.ignition_delay", self.ignition_delay),
            ("actuators.shutdown_delay", self.shutdown_delay),
            ("actuators.misalignment_deg", self.misalignment_deg),
            ("actuators.cm_offset", self.cm_offset),
            ("actuators.jet_thrust_bias_rel", self.jet_thrust_bias_rel),
        ]
    }
}

/// The per-run error draws of one run (model §11): the biases, in SI units and radians. Zero
/// everywhere is the ideal run.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ErrorDraws {
    /// Altitude offset bias, m.
    pub altitude_bias: f64,
    /// Altitude scale-factor bias (fraction of the altitude).
    pub altitude_bias_rel: f64,
    /// Offset bias on v_r, m/s.
    pub velocity_bias_r: f64,
    /// Offset bias on v_t, m/s.
    pub velocity_bias_t: f64,
    /// Scale-factor bias on v_r (fraction of the surface-relative speed).
    pub velocity_bias_rel_r: f64,
    /// Scale-factor bias on v_t (fraction of the surface-relative speed).
    pub velocity_bias_rel_t: f64,
    /// Attitude bias, rad.
    pub attitude_bias: f64,
    /// Rate bias, rad/s.
    pub rate_bias: f64,
    /// Mass-knowledge bias (the flight software's mass is m (1 + b)).
    pub mass_bias: f64,
    /// Main-thrust bias (true T (1 + b)).
    pub thrust_bias: f64,
    /// Main exhaust-velocity bias (true c_M (1 + b)).
    pub exhaust_velocity_bias: f64,
    /// Thrust misalignment, rad (thrust along x_b rotated by it towards y_b).
    pub misalignment: f64,
    /// Lateral centre-of-mass offset along y_b, m.
    pub cm_offset: f64,
    /// Side-jet thrust bias (true F_SJ (1 + b)).
    pub jet_thrust_bias: f64,
    /// Inertia bias (true I_zz,0 (1 + b)).
    pub inertia_bias: f64,
    /// Accelerometer bias, m/s^2.
    pub accelerometer_bias: f64,
    /// Accelerometer scale-factor bias.
    pub accelerometer_bias_rel: f64,
    /// Along-track position bias, m (used only with a landing site).
    #[serde(default)]
    pub downrange_bias: f64,
}

/// The stream of run `index`'s error draws: bit 63 set, so it never meets a dispersion stream
/// (runs are numbered below 2^63).
pub const ERROR_STREAM: u64 = 1 << 63;
/// The stream of run `index`'s measurement noise: bit 62 set.
pub const NOISE_STREAM: u64 = 1 << 62;
/// The stream of run `index`'s along-track position noise: bit 61 set (a stream of its own, so
/// that the other noises keep their draws when it is on).
pub const DOWNRANGE_NOISE_STREAM: u64 = 1 << 61;

/// A generator of run `index` of campaign `seed` on the stream family `family`.
pub fn stream(seed: u64, index: u64, family: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(family | index);
    rng
}

impl ErrorDraws {
    /// The draws of run `index` of campaign `seed`, every sigma multiplied by `scale`.
    ///
    /// Always nine Box–Muller pairs from stream `ERROR_STREAM | index`, in this order (so that
    /// a draw keeps its value when another sigma changes): (altitude_bias, altitude_bias_rel),
    /// (velocity_bias_r, velocity_bias_t), (velocity_bias_rel_r, velocity_bias_rel_t),
    /// (attitude_bias, rate_bias), (mass_bias, thrust_bias), (exhaust_velocity_bias,
    /// misalignment), (cm_offset, jet_thrust_bias), (inertia_bias, accelerometer_bias),
    /// (accelerometer_bias_rel, downrange_bias): the last draw of the last pair, so that every
    /// other draw keeps the value it had before the along-track bias existed.
    pub fn draw(
        nav: &Navigation,
        act: &ActuatorErrors,
        mp: &MassProperties,
        seed: u64,
        index: u64,
        scale: f64,
    ) -> Self {
        let mut rng = stream(seed, index, ERROR_STREAM);
        let mut pair = || standard_normal_pair(&mut rng);
        let (z_h, z_hr) = pair();
        let (z_vr, z_vt) = pair();
        let (z_vrr, z_vtr) = pair();
        let (z_psi, z_rate) = pair();
        let (z_m, z_t) = pair();
        let (z_c, z_mis) = pair();
        let (z_cm, z_j) = pair();
        let (z_i, z_ab) = pair();
        let (z_ar, z_dr) = pair();
        let k = scale;
        ErrorDraws {
            altitude_bias: z_h * nav.altitude_bias * k,
            altitude_bias_rel: z_hr * nav.altitude_bias_rel * k,
            velocity_bias_r: z_vr * nav.velocity_bias * k,
            velocity_bias_t: z_vt * nav.velocity_bias * k,
            velocity_bias_rel_r: z_vrr * nav.velocity_bias_rel * k,
            velocity_bias_rel_t: z_vtr * nav.velocity_bias_rel * k,
            attitude_bias: z_psi * nav.attitude_bias_deg.to_radians() * k,
            rate_bias: z_rate * nav.rate_bias_deg_s.to_radians() * k,
            mass_bias: z_m * nav.mass_bias_rel * k,
            thrust_bias: z_t * act.thrust_bias_rel * k,
            exhaust_velocity_bias: z_c * act.exhaust_velocity_bias_rel * k,
            misalignment: z_mis * act.misalignment_deg.to_radians() * k,
            cm_offset: z_cm * act.cm_offset * k,
            jet_thrust_bias: z_j * act.jet_thrust_bias_rel * k,
            inertia_bias: z_i * mp.inertia_bias_rel * k,
            accelerometer_bias: z_ab * nav.accelerometer_bias * k,
            accelerometer_bias_rel: z_ar * nav.accelerometer_bias_rel * k,
            downrange_bias: z_dr * nav.downrange_bias * k,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn budget() -> (Navigation, ActuatorErrors, MassProperties) {
        let nav = Navigation {
            altitude_bias: 0.02,
            altitude_bias_rel: 1e-3,
            velocity_bias: 0.02,
            velocity_bias_rel: 1e-4,
            attitude_bias_deg: 0.01,
            rate_bias_deg_s: 0.001,
            mass_bias_rel: 5e-3,
            ..Navigation::default()
        };
        let act = ActuatorErrors {
            thrust_bias_rel: 0.01,
            exhaust_velocity_bias_rel: 5e-3,
            misalignment_deg: 0.1,
            cm_offset: 0.005,
            jet_thrust_bias_rel: 0.02,
            ..ActuatorErrors::default()
        };
        (nav, act, MassProperties { inertia_bias_rel: 0.1 })
    }

    #[test]
    fn draws_scale_linearly_and_zero_sigmas_draw_zero() {
        let (nav, act, mp) = budget();
        let one = ErrorDraws::draw(&nav, &act, &mp, 3, 11, 1.0);
        let two = ErrorDraws::draw(&nav, &act, &mp, 3, 11, 2.0);
        assert_eq!(two.thrust_bias, 2.0 * one.thrust_bias);
        assert_eq!(two.altitude_bias, 2.0 * one.altitude_bias);
        assert_ne!(one, ErrorDraws::draw(&nav, &act, &mp, 3, 12, 1.0));
        let zero = ErrorDraws::draw(&Navigation::default(), &act, &mp, 3, 11, 1.0);
        assert_eq!(zero.altitude_bias, 0.0);
        assert_eq!(zero.thrust_bias, one.thrust_bias, "a draw keeps its value when another sigma changes");
        assert_eq!(ErrorDraws::draw(&nav, &act, &mp, 3, 11, 0.0), ErrorDraws::default());
    }

    #[test]
    fn draws_have_the_configured_sigmas_and_are_independent() {
        let (nav, act, mp) = budget();
        let n = 20_000u64;
        let (mut s_t, mut s_tt, mut s_i2, mut s_ti) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            let d = ErrorDraws::draw(&nav, &act, &mp, 1, i, 1.0);
            s_t += d.thrust_bias;
            s_tt += d.thrust_bias * d.thrust_bias;
            s_i2 += d.inertia_bias * d.inertia_bias;
            s_ti += d.thrust_bias / 0.01 * d.inertia_bias / 0.1;
        }
        let nf = n as f64;
        // 4-sigma sampling bounds: mean sigma/sqrt(n), rms sigma/sqrt(2n), correlation 1/sqrt(n).
        assert!((s_t / nf).abs() < 4.0 * 0.01 / nf.sqrt());
        assert!(((s_tt / nf).sqrt() - 0.01).abs() < 4.0 * 0.01 / (2.0 * nf).sqrt());
        assert!(((s_i2 / nf).sqrt() - 0.1).abs() < 4.0 * 0.1 / (2.0 * nf).sqrt());
        assert!((s_ti / nf).abs() < 4.0 / nf.sqrt());
    }
}
