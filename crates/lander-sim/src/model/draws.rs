//! The per-run draws of a campaign (model §7), produced in one place: run i of seed S draws
//! from ChaCha8 stream i of the generator seeded with S, so every run has its own stream, can be
//! re-flown alone, and a campaign gives the same numbers on any number of threads and in any
//! chunking. The Gaussian draws are Box–Muller with `libm` ([`crate::model::sampling`]): the same bits
//! on every machine.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::config::Config;
pub use crate::model::actuators::EngineDelays;
use crate::model::error_model::ErrorDraws;
use crate::model::initial::InitialState;
use crate::model::sampling::standard_normal_pair;

/// The scale factors of a campaign: on every dispersion sigma, and on every error sigma and
/// delay (model §11). A bare `f64` is a dispersion scale with the errors as configured.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Scales {
    /// Multiplies every dispersion sigma (1 = the paper's).
    pub dispersion: f64,
    /// Multiplies every error sigma and both engine delays (1 = as configured).
    pub error: f64,
}

impl Default for Scales {
    fn default() -> Self {
        Scales { dispersion: 1.0, error: 1.0 }
    }
}

impl From<f64> for Scales {
    /// The dispersion scale `dispersion`, the errors as configured.
    fn from(dispersion: f64) -> Self {
        Scales { dispersion, error: 1.0 }
    }
}

/// Everything drawn for one run: the dispersed initial state and the error model's per-run
/// draws, each from a stream of its own, so that the initial state of run i stays the same
/// when the errors are switched on or scaled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunDraws {
    /// The dispersed start (stream `index`).
    pub initial: InitialState,
    /// The per-run error draws (stream `ERROR_STREAM | index`, [`ErrorDraws::draw`]).
    pub errors: ErrorDraws,
    /// The engine delays in force, s (the configured ones times the error scale).
    pub delays: EngineDelays,
    /// Campaign seed and run index, for the noise stream of the sensors.
    pub stream: (u64, u64),
    /// The error scale (multiplies the noise sigmas of the sensors).
    pub error_scale: f64,
}

impl RunDraws {
    /// The draws of run `index` of campaign `seed`, dispersions and errors scaled by `scales`.
    pub fn draw(cfg: &Config, seed: u64, index: u64, scales: impl Into<Scales>) -> Self {
        let scales = scales.into();
        let errors = ErrorDraws::draw(
            &cfg.navigation,
            &cfg.actuators,
            &cfg.mass_properties,
            seed,
            index,
            scales.error,
        );
        RunDraws {
            initial: dispersed_initial(cfg, seed, index, scales.dispersion),
            errors,
            delays: EngineDelays::of(cfg, scales.error),
            stream: (seed, index),
            error_scale: scales.error,
        }
    }

    /// The draws of run `index` of campaign `seed` flown from a given start: the run's error
    /// draws and noise stream, no dispersion.
    pub fn with_initial(
        cfg: &Config,
        seed: u64,
        index: u64,
        scales: impl Into<Scales>,
        initial: InitialState,
    ) -> Self {
        RunDraws { initial, ..Self::draw(cfg, seed, index, scales) }
    }
}

/// The dispersed start of run `index` of the campaign `seed`, dispersions scaled by `scale`.
///
/// Draws, in this order, from the run's own stream: a Gaussian pair (r0, the velocity-error
/// magnitude), a Gaussian pair (psi0, psi0'), then the velocity-error direction (uniform in
/// [0, 2 pi), from r_hat towards t_hat). The Gaussian pairs are Box–Muller draws
/// ([`standard_normal_pair`]), the same bits on every machine.
pub fn dispersed_initial(cfg: &Config, seed: u64, index: u64, scale: f64) -> InitialState {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    let d = &cfg.dispersions;
    let (zr, zv) = standard_normal_pair(&mut rng);
    let (zpsi, zrate) = standard_normal_pair(&mut rng);
    let dr = zr * d.r0_sigma * scale;
    let dv = zv * d.v0_sigma * scale;
    let dpsi = zpsi * d.psi0_sigma_deg.to_radians() * scale;
    let drate = zrate * d.rate0_sigma_deg_s.to_radians() * scale;
    let direction = rng.random::<f64>() * std::f64::consts::TAU;
    let nominal = InitialState::nominal(cfg);
    InitialState {
        r: nominal.r + dr,
        xi: nominal.xi,
        v_r: nominal.v_r + dv * libm::cos(direction),
        v_t: nominal.v_t + dv * libm::sin(direction),
        psi: nominal.psi + dpsi,
        psi_dot: nominal.psi_dot + drate,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_run_has_its_own_reproducible_stream() {
        let cfg = Config::default();
        let a = dispersed_initial(&cfg, 7, 3, 1.0);
        assert_eq!(a, dispersed_initial(&cfg, 7, 3, 1.0));
        assert_ne!(a, dispersed_initial(&cfg, 7, 4, 1.0));
        assert_ne!(a, dispersed_initial(&cfg, 8, 3, 1.0));
        let nominal = InitialState::nominal(&cfg);
        assert_eq!(dispersed_initial(&cfg, 7, 3, 0.0), nominal);
    }

    #[test]
    fn dispersions_have_the_configured_statistics() {
        let cfg = Config::default();
        let nominal = InitialState::nominal(&cfg);
        let n = 20_000;
        let (mut sr, mut srr, mut sv2, mut spsi2) = (0.0, 0.0, 0.0, 0.0);
        for i in 0..n {
            let s = dispersed_initial(&cfg, 1, i, 1.0);
            let dr = s.r - nominal.r;
            sr += dr;
            srr += dr * dr;
            sv2 += (s.v_r - nominal.v_r).powi(2) + (s.v_t - nominal.v_t).powi(2);
            spsi2 += (s.psi - nominal.psi).powi(2);
        }
        let n = n as f64;
        let mean = sr / n;
        let std = (srr / n - mean * mean).sqrt();
        // Sampling error: the mean within 4 sigma/sqrt(n), the std within 4 sigma/sqrt(2n).
        assert!(mean.abs() < 4.0 * 2000.0 / n.sqrt(), "{mean}");
        assert!((std - 2000.0).abs() < 4.0 * 2000.0 / (2.0 * n).sqrt(), "{std}");
        let v_rms = (sv2 / n).sqrt();
        assert!((v_rms - 50.0).abs() < 4.0 * 50.0 / (2.0 * n).sqrt(), "{v_rms}");
        let psi_rms = (spsi2 / n).sqrt().to_degrees();
        assert!((psi_rms - 30.0).abs() < 4.0 * 30.0 / (2.0 * n).sqrt(), "{psi_rms}");
    }
}
