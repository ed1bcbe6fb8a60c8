//! The sensors (model §6, §11): what the flight software measures of the truth state.
//!
//! Every control cycle is a measurement instant of the attitude, the rate, the mass and the
//! accelerometer. The altimeter and the velocimeter (r, v_r, v_t, with xi) are read at the
//! navigation instants, the cycles where the flight software uses them: the guidance samples of
//! phase (a) and every cycle of phase (b) (its attitude command is the local vertical). In
//! between, the flight computer holds their last reading; its phase (a) control cycles read only
//! the attitude, the rate and the mass (and the accelerometer).
//!
//! The navigation errors of `[navigation]` are applied here, on the truth side, and nowhere
//! else: the run's biases ([`ErrorDraws`]) and a white noise drawn at each measurement instant
//! from the run's own noise stream (`NOISE_STREAM | index`). With every error zero (the paper's
//! perfect navigation) the measurement is the truth state itself, and nothing is drawn.

use rand::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;

use crate::config::Config;
use crate::model::draws::RunDraws;
use crate::model::dynamics::State;
use crate::model::error_model::{DOWNRANGE_NOISE_STREAM, ErrorDraws, NOISE_STREAM, stream};
use crate::model::sampling::Ziggurat;
use gnc_core::DescentMeasurement as Measurement;

/// Measurement-noise sigmas of a run (scaled), SI units and radians.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Noise {
    altitude: f64,
    altitude_rel: f64,
    velocity: f64,
    velocity_rel: f64,
    attitude: f64,
    rate: f64,
    accelerometer: f64,
}

/// The measurement noise of a run: its sigmas and its generator, a xoshiro256++ seeded from
/// the run's noise stream (`NOISE_STREAM | index` of ChaCha8): the ziggurat takes one of its
/// `u64` per draw, a few operations where ChaCha8 costs a buffered block.
#[derive(Debug, Clone)]
struct NoiseSource {
    sigma: Noise,
    rng: Xoshiro256PlusPlus,
    ziggurat: &'static Ziggurat,
}

impl NoiseSource {
    /// A standard normal draw scaled by `sigma`, or 0 without a draw when `sigma` is 0 (a
    /// channel without noise draws nothing).
    #[inline]
    fn draw(&mut self, sigma: f64) -> f64 {
        if sigma == 0.0 { 0.0 } else { sigma * self.ziggurat.sample(&mut self.rng) }
    }
}

/// The altimeter's and the velocimeter's reading: (r, xi, v_r, v_t).
type Position = (f64, f64, f64, f64);

/// The sensors of one run.
#[derive(Debug, Clone)]
pub struct Sensors {
    /// Perfect navigation: the measurement is the truth.
    ideal: bool,
    biases: ErrorDraws,
    noise: Option<NoiseSource>,
    radius: f64,
    rotation_rate: f64,
    /// The accelerometer's noise draw of the current measurement instant.
    accelerometer_noise: f64,
    /// The altimeter's and the velocimeter's last reading.
    held: Option<Position>,
    /// The accelerometer's integral since its last sample, for a flight computer that reads it.
    delta_v: Option<DeltaV>,
    /// The along-track position error, with a landing site only.
    downrange: Option<Downrange>,
}

/// The along-track position error of a run with a landing site (model §13): the run's bias and
/// a white noise per navigation instant from the run's own stream (`DOWNRANGE_NOISE_STREAM |
/// index`), both in metres of surface along track.
#[derive(Debug, Clone)]
struct Downrange {
    bias: f64,
    sigma: f64,
    rng: Xoshiro256PlusPlus,
    ziggurat: &'static Ziggurat,
}

impl Downrange {
    /// The error of this navigation instant, m.
    fn error(&mut self) -> f64 {
        if self.sigma == 0.0 {
            self.bias
        } else {
            self.bias + self.sigma * self.ziggurat.sample(&mut self.rng)
        }
    }
}

/// The true specific force along x_b integrated over one accelerometer interval (the
/// delta-velocity of an IMU).
#[derive(Debug, Clone, Copy, Default)]
struct DeltaV {
    /// Start of the interval, s.
    since: f64,
    /// Integral of the specific force over it, m/s.
    dv: f64,
}

impl Sensors {
    /// The sensors of run `draws` under the configuration `cfg` (its `[navigation]` noises,
    /// times the run's error scale).
    pub fn new(cfg: &Config, draws: &RunDraws) -> Self {
        let n = &cfg.navigation;
        let k = draws.error_scale;
        let noise = n.has_noise().then(|| {
            let sigmas = Noise {
                altitude: n.altitude_noise * k,
                altitude_rel: n.altitude_noise_rel * k,
                velocity: n.velocity_noise * k,
                velocity_rel: n.velocity_noise_rel * k,
                attitude: n.attitude_noise_deg.to_radians() * k,
                rate: n.rate_noise_deg_s.to_radians() * k,
                accelerometer: n.accelerometer_noise * k,
            };
            NoiseSource {
                sigma: sigmas,
                rng: Xoshiro256PlusPlus::from_rng(&mut stream(draws.stream.0, draws.stream.1, NOISE_STREAM)),
                ziggurat: Ziggurat::get(),
            }
        });
        let b = draws.errors;
        let nav_bias = [
            b.altitude_bias,
            b.altitude_bias_rel,
            b.velocity_bias_r,
            b.velocity_bias_t,
            b.velocity_bias_rel_r,
            b.velocity_bias_rel_t,
            b.attitude_bias,
            b.rate_bias,
            b.mass_bias,
        ];
        let sigma = n.downrange_noise * k;
        let downrange = (cfg.target.site_downrange_km.is_some() && (b.downrange_bias != 0.0 || sigma != 0.0))
            .then(|| Downrange {
                bias: b.downrange_bias,
                sigma,
                rng: Xoshiro256PlusPlus::from_rng(&mut stream(
                    draws.stream.0,
                    draws.stream.1,
                    DOWNRANGE_NOISE_STREAM,
                )),
                ziggurat: Ziggurat::get(),
            });
        Sensors {
            ideal: noise.is_none() && downrange.is_none() && nav_bias.iter().all(|x| *x == 0.0),
            biases: b,
            noise,
            radius: cfg.moon.radius,
            rotation_rate: cfg.moon.rotation_rate,
            accelerometer_noise: 0.0,
            held: None,
            delta_v: None,
            downrange,
        }
    }

    /// These sensors with the accelerometer's integration on (for a flight computer that reads
    /// the accelerometer), its first interval starting at t = 0.
    pub fn with_accelerometer(mut self) -> Self {
        self.delta_v = Some(DeltaV::default());
        self
    }

    /// Whether the accelerometer integrates the specific force ([`Sensors::with_accelerometer`]).
    pub fn integrates_specific_force(&self) -> bool {
        self.delta_v.is_some()
    }

    /// Adds an RK4 step of length `h` over which the true specific force along x_b goes from `f0`
    /// to `f1` (m/s^2) to the accelerometer's integral: the trapezoid in 1 / m, exact to within
    /// the jets' blow-down (the thrust is constant over the step and the mass linear), a relative
    /// error below 1e-8 over a 0.05 s step. Nothing without the accelerometer.
    pub fn integrate_specific_force(&mut self, h: f64, f0: f64, f1: f64) {
        if let Some(a) = self.delta_v.as_mut() {
            a.dv += 0.5 * h * (f0 + f1);
        }
    }

    /// The accelerometer's sample at the measurement instant `t` (after [`Sensors::measure`]):
    /// the mean specific force since the last sample, with the errors of
    /// [`Sensors::accelerometer`]; the next interval starts at `t`. `None` without the
    /// accelerometer, or at the start of its interval (no time has passed).
    pub fn accelerometer_sample(&mut self, t: f64) -> Option<f64> {
        let a = self.delta_v?;
        if t <= a.since {
            return None;
        }
        self.delta_v = Some(DeltaV { since: t, dv: 0.0 });
        Some(self.accelerometer(a.dv / (t - a.since)))
    }

    /// The truth state `s` as a measurement (what perfect sensors read).
    pub fn truth(s: &State) -> Measurement {
        Measurement { r: s.r, xi: s.xi, v_r: s.v_r, v_t: s.v_t, psi: s.psi, psi_dot: s.psi_dot, mass: s.m }
    }

    /// The accelerometer's sample at the current measurement instant (after
    /// [`Sensors::measure`]) of `specific_force` (m/s^2), the true specific force along x_b
    /// averaged over the control cycle just ended: f (1 + s_a) + b_a + the instant's noise
    /// (model §11).
    pub fn accelerometer(&self, specific_force: f64) -> f64 {
        let b = &self.biases;
        specific_force * (1.0 + b.accelerometer_bias_rel) + b.accelerometer_bias + self.accelerometer_noise
    }

    /// The measurement of the truth state `s` at a measurement instant, a navigation instant
    /// when `navigation` (the first call always is one) (model §11):
    ///
    /// - at a navigation instant, r + b_h + b_h,rel h + n_h (sigma_h + sigma_h,rel |h|),
    ///   h = r - R_M, and v_r + b_vr + b_vr,rel V + n_vr (sigma_v + sigma_v,rel V), the same on
    ///   v_t, with V the surface-relative speed, and the true xi; otherwise the last reading;
    /// - psi + b_psi + n_psi sigma_psi, psi' + b_rate + n_rate sigma_rate;
    /// - the mass m (1 + b_m);
    ///
    /// where every n is a standard normal drawn at this instant ([`Ziggurat::sample`]), in the
    /// order h, v_r, v_t (at a navigation instant), psi, rate, accelerometer, each only when its
    /// sigma is not zero; the accelerometer's draw is used by [`Sensors::accelerometer`] at the
    /// same instant.
    pub fn measure(&mut self, s: &State, navigation: bool) -> Measurement {
        let position = match self.held {
            Some(held) if !navigation => held,
            _ => {
                let p = self.read_position(s);
                self.held = Some(p);
                p
            }
        };
        let (r, xi, v_r, v_t) = position;
        if self.ideal {
            return Measurement { r, xi, v_r, v_t, ..Self::truth(s) };
        }
        let b = &self.biases;
        let mut e_psi = b.attitude_bias;
        let mut e_rate = b.rate_bias;
        if let Some(noise) = self.noise.as_mut() {
            e_psi += noise.draw(noise.sigma.attitude);
            e_rate += noise.draw(noise.sigma.rate);
            self.accelerometer_noise = noise.draw(noise.sigma.accelerometer);
        }
        Measurement {
            r,
            xi,
            v_r,
            v_t,
            psi: s.psi + e_psi,
            psi_dot: s.psi_dot + e_rate,
            mass: s.m * (1.0 + b.mass_bias),
        }
    }

    /// The altimeter's and the velocimeter's reading of `s` (the first part of
    /// [`Sensors::measure`]).
    fn read_position(&mut self, s: &State) -> Position {
        if self.ideal {
            return (s.r, s.xi, s.v_r, s.v_t);
        }
        let b = &self.biases;
        let h = s.r - self.radius;
        let speed = libm::hypot(s.v_r, s.v_t - self.rotation_rate * s.r);
        let mut e_h = b.altitude_bias + b.altitude_bias_rel * h;
        let mut e_vr = b.velocity_bias_r + b.velocity_bias_rel_r * speed;
        let mut e_vt = b.velocity_bias_t + b.velocity_bias_rel_t * speed;
        if let Some(noise) = self.noise.as_mut() {
            let sigma = noise.sigma;
            let sigma_v = sigma.velocity + sigma.velocity_rel * speed;
            e_h += noise.draw(sigma.altitude + sigma.altitude_rel * libm::fabs(h));
            e_vr += noise.draw(sigma_v);
            e_vt += noise.draw(sigma_v);
        }
        let xi = match self.downrange.as_mut() {
            Some(d) => s.xi + d.error() / self.radius,
            None => s.xi,
        };
        (s.r + e_h, xi, s.v_r + e_vr, s.v_t + e_vt)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::initial::InitialState;

    fn state() -> State {
        State { r: 1.75e6, xi: 0.1, v_r: -3.0, v_t: 1600.0, psi: -1.2, psi_dot: 0.01, m: 1200.0 }
    }

    #[test]
    fn perfect_navigation_measures_the_truth() {
        let cfg = Config::default();
        let s = state();
        let draws = RunDraws::draw(&cfg, 1, 3, 1.0);
        let m = Sensors::new(&cfg, &draws).measure(&s, true);
        assert_eq!(
            (m.r, m.xi, m.v_r, m.v_t, m.psi, m.psi_dot, m.mass),
            (s.r, s.xi, s.v_r, s.v_t, s.psi, s.psi_dot, s.m)
        );
    }

    #[test]
    fn biases_add_as_the_model_states() {
        let mut cfg = Config::default();
        cfg.navigation.altitude_bias = 0.02;
        cfg.navigation.altitude_bias_rel = 1e-3;
        cfg.navigation.mass_bias_rel = 5e-3;
        let draws = RunDraws::with_initial(&cfg, 1, 5, 1.0, InitialState::nominal(&cfg));
        let b = draws.errors;
        assert!(b.altitude_bias != 0.0 && b.altitude_bias_rel != 0.0 && b.mass_bias != 0.0);
        let s = state();
        let mut sensors = Sensors::new(&cfg, &draws);
        let m = sensors.measure(&s, true);
        let h = s.r - cfg.moon.radius;
        assert_eq!(m.r, s.r + (b.altitude_bias + b.altitude_bias_rel * h));
        assert_eq!(m.mass, s.m * (1.0 + b.mass_bias));
        assert_eq!((m.v_r, m.v_t, m.psi, m.psi_dot), (s.v_r, s.v_t, s.psi, s.psi_dot));
        // No noise configured: the same error at every instant.
        assert_eq!(sensors.measure(&s, true), m);
        assert_eq!(sensors.measure(&s, false), m);
    }

    /// Between navigation instants the altimeter's and the velocimeter's reading is held (and
    /// draws nothing), while the attitude, the rate and the accelerometer are read afresh.
    #[test]
    fn the_position_is_read_at_navigation_instants_only() {
        let cfg = Config::from_toml_str(include_str!("../../../../configs/error-budget.toml")).unwrap();
        let draws = RunDraws::draw(&cfg, 1, 4, 1.0);
        let s = state();
        let mut moved = s;
        moved.r += 10.0;
        moved.v_r += 1.0;
        let mut a = Sensors::new(&cfg, &draws);
        let first = a.measure(&s, false);
        let held = a.measure(&moved, false);
        assert_eq!((held.r, held.xi, held.v_r, held.v_t), (first.r, first.xi, first.v_r, first.v_t));
        assert_ne!(held.psi, first.psi);
        let read = a.measure(&moved, true);
        assert!(read.r != first.r && read.v_r != first.v_r && read.v_t != first.v_t);
        // The held instant drew only the attitude, the rate and the accelerometer: a second
        // sensor that skips it draws the same position noise at the next navigation instant.
        let mut b = Sensors::new(&cfg, &draws);
        assert_eq!(b.measure(&s, true), first);
        let mut c = Sensors::new(&cfg, &draws);
        c.measure(&s, true);
        for _ in 0..3 {
            let mut rng = c.noise.as_ref().unwrap().rng.clone();
            c.measure(&moved, false);
            for _ in 0..3 {
                crate::model::sampling::ziggurat_normal(&mut rng);
            }
            assert_eq!(rng, c.noise.as_ref().unwrap().rng);
        }
    }

    #[test]
    fn noise_has_the_configured_sigma_and_is_white() {
        let mut cfg = Config::default();
        cfg.navigation.altitude_noise = 0.02;
        cfg.navigation.altitude_noise_rel = 1e-3;
        cfg.navigation.rate_noise_deg_s = 0.002;
        let draws = RunDraws::draw(&cfg, 1, 2, 1.0);
        let mut sensors = Sensors::new(&cfg, &draws);
        let s = state();
        let h = s.r - cfg.moon.radius;
        let sigma_h = 0.02 + 1e-3 * h;
        let sigma_rate = 0.002f64.to_radians();
        let n = 20_000;
        let (mut sh, mut shh, mut srate2, mut lag1) = (0.0, 0.0, 0.0, 0.0);
        let mut previous = 0.0;
        for _ in 0..n {
            let m = sensors.measure(&s, true);
            let z = (m.r - s.r) / sigma_h;
            sh += z;
            shh += z * z;
            srate2 += ((m.psi_dot - s.psi_dot) / sigma_rate).powi(2);
            lag1 += z * previous;
            previous = z;
            assert_eq!(m.v_r, s.v_r, "no velocity noise configured");
        }
        let nf = n as f64;
        // 4-sigma sampling bounds for a standard normal sample: mean 1/sqrt(n), rms
        // 1/sqrt(2n), lag-1 autocorrelation 1/sqrt(n).
        assert!((sh / nf).abs() < 4.0 / nf.sqrt());
        assert!(((shh / nf).sqrt() - 1.0).abs() < 4.0 / (2.0 * nf).sqrt());
        assert!(((srate2 / nf).sqrt() - 1.0).abs() < 4.0 / (2.0 * nf).sqrt());
        assert!((lag1 / nf).abs() < 4.0 / nf.sqrt());
        // The error scale multiplies the noise.
        let scaled = RunDraws::draw(&cfg, 1, 2, crate::model::draws::Scales { dispersion: 1.0, error: 2.0 });
        let a = Sensors::new(&cfg, &draws).measure(&s, true);
        let b = Sensors::new(&cfg, &scaled).measure(&s, true);
        assert!(((b.r - s.r) - 2.0 * (a.r - s.r)).abs() < 1e-9);
    }
}
