//! The along-track position estimate of a landing site (model §13.5): a one-state Kalman filter
//! on the downrange position less the site's, propagated by dead reckoning on the measured
//! velocity (process noise the velocimeter's, sigma_v dt per step) and updated by each position
//! fix (noise sigma_z). A raw fix with 5 m of white noise per instant would chatter the jets; the
//! blend keeps the velocimeter's smoothness and the fixes' absolute reference. A bias of the
//! fixes (the reference budget's 10 m) passes through as it is: no filter can tell it from the
//! truth. Phase (b)'s site hold ([`crate::guidance::phase_b::site_hold`]) steers on it.
//!
//! A small value type: no allocation, constant work.

use crate::error::GncError;

/// Parameters of the along-track estimate: what the flight software assumes of its sensors.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct AlongTrackParams {
    /// 1-sigma noise of one position fix, m (> 0; 5, a TRN-class system, model §13).
    pub fix_noise_m: f64,
    /// 1-sigma noise of the measured velocity, m/s (> 0; 0.01, the velocimeter).
    pub velocity_noise_m_s: f64,
    /// 1-sigma uncertainty of the first estimate, m (> 0; 100).
    pub initial_error_m: f64,
}

impl Default for AlongTrackParams {
    /// Fixes of 5 m, velocity of 0.01 m/s, a first estimate of 100 m.
    fn default() -> Self {
        AlongTrackParams { fix_noise_m: 5.0, velocity_noise_m_s: 0.01, initial_error_m: 100.0 }
    }
}

impl AlongTrackParams {
    /// Reports every parameter out of its bound, naming the field (all finite and > 0).
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_positive(report, "fix_noise_m", self.fix_noise_m);
        GncError::check_positive(report, "velocity_noise_m_s", self.velocity_noise_m_s);
        GncError::check_positive(report, "initial_error_m", self.initial_error_m);
    }

    /// The first violation [`AlongTrackParams::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }
}

/// The along-track position estimate (module documentation): a one-state Kalman filter.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AlongTrackEstimator {
    params: AlongTrackParams,
    /// The estimate, m.
    position: f64,
    /// Its variance, m^2.
    variance: f64,
}

impl AlongTrackEstimator {
    /// An estimate starting at `position_m` with the parameters' initial uncertainty. Errors
    /// name the field.
    pub fn new(position_m: f64, params: AlongTrackParams) -> Result<Self, GncError> {
        params.validate()?;
        GncError::finite("position_m", position_m)?;
        Ok(AlongTrackEstimator {
            params,
            position: position_m,
            variance: params.initial_error_m * params.initial_error_m,
        })
    }

    /// Dead reckoning over `dt` s on the measured along-track velocity: x += v dt,
    /// P += (sigma_v dt)^2. Errors name `velocity_m_s` (finite) and `dt` (finite, >= 0); the
    /// estimate is unchanged on error.
    pub fn propagate(&mut self, velocity_m_s: f64, dt: f64) -> Result<(), GncError> {
        GncError::finite("velocity_m_s", velocity_m_s)?;
        GncError::non_negative("dt", dt)?;
        let q = self.params.velocity_noise_m_s * dt;
        self.position += velocity_m_s * dt;
        self.variance += q * q;
        Ok(())
    }

    /// A position fix `fix_m`: K = P / (P + sigma_z^2), x += K (z - x), P = (1 - K) P. Errors name
    /// `fix_m` (finite); the estimate is unchanged on error.
    pub fn fix(&mut self, fix_m: f64) -> Result<(), GncError> {
        GncError::finite("fix_m", fix_m)?;
        let r = self.params.fix_noise_m * self.params.fix_noise_m;
        let k = self.variance / (self.variance + r);
        self.position += k * (fix_m - self.position);
        self.variance *= 1.0 - k;
        Ok(())
    }

    /// The estimate, m.
    pub fn position(&self) -> f64 {
        self.position
    }

    /// Its 1-sigma uncertainty as the filter models it, m.
    pub fn sigma(&self) -> f64 {
        libm::sqrt(self.variance)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A deterministic normal sampler (xorshift64* and Box-Muller) for the tests.
    struct Normal(u64);

    impl Normal {
        fn uniform(&mut self) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }
        fn next(&mut self) -> f64 {
            let (u, v) = (self.uniform(), self.uniform());
            libm::sqrt(-2.0 * libm::log(u)) * libm::cos(core::f64::consts::TAU * v)
        }
    }

    /// Fixes with 5 m of white noise at 1 Hz and dead reckoning on a velocity with 0.01 m/s of
    /// noise at 10 Hz, over 600 s of a vehicle moving at 3 m/s: over the last 500 fixes (RMS
    /// sampling error about 3%) the raw fixes' error has an RMS of 5 m +/- 0.5, the estimate's
    /// under 1.5 m, within 30% of the filter's own sigma; the variance settles at the Riccati
    /// value.
    #[test]
    fn along_track_estimate_blends_fixes_with_dead_reckoning() {
        let params = AlongTrackParams::default();
        let mut rng = Normal(0x9E37_79B9_7F4A_7C15);
        let mut est = AlongTrackEstimator::new(30.0, params).unwrap();
        let (mut truth, v) = (0.0, 3.0);
        let (mut se, mut sf, mut n) = (0.0, 0.0, 0);
        for k in 1..=6000 {
            let dt = 0.1;
            truth += v * dt;
            est.propagate(v + 0.01 * rng.next(), dt).unwrap();
            if k % 10 == 0 {
                let z = truth + 5.0 * rng.next();
                est.fix(z).unwrap();
                if k > 1000 {
                    se += (est.position() - truth).powi(2);
                    sf += (z - truth).powi(2);
                    n += 1;
                }
            }
        }
        let rms = libm::sqrt(se / f64::from(n));
        let raw = libm::sqrt(sf / f64::from(n));
        assert!(rms < 1.5 && (raw - 5.0).abs() < 0.5, "estimate {rms} m, fixes {raw} m");
        assert!(rms < 1.3 * est.sigma() && rms > 0.7 * est.sigma(), "{rms} vs {}", est.sigma());
        // Steady state: P = (P + Q) R / (P + Q + R) with Q = 10 (sigma_v dt)^2 per fix, i.e.
        // P = (-Q + sqrt(Q^2 + 4 Q R)) / 2 (about 1,600 fixes to settle from here).
        for _ in 0..20_000 {
            for _ in 0..10 {
                est.propagate(0.0, 0.1).unwrap();
            }
            est.fix(est.position()).unwrap();
        }
        let (q, r) = (10.0 * (0.01f64 * 0.1).powi(2), 25.0);
        let p = (-q + libm::sqrt(q * q + 4.0 * q * r)) / 2.0;
        assert!((est.sigma() - libm::sqrt(p)).abs() < 1e-6, "{} vs {}", est.sigma(), libm::sqrt(p));
        assert_eq!(est.fix(f64::INFINITY).unwrap_err().name, "fix_m");
        assert_eq!(est.propagate(1.0, -1.0).unwrap_err().name, "dt");
        let bad = AlongTrackParams { fix_noise_m: 0.0, ..params };
        assert_eq!(AlongTrackEstimator::new(0.0, bad).unwrap_err().name, "fix_noise_m");
    }
}
