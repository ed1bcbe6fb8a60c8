//! In-flight estimation of the main-engine thrust from the accelerometer (model §11).
//!
//! The guidance of both phases predicts with the thrust acceleration T / m. The flight software
//! knows T and m only to their tolerances (1% thrust, 0.5% mass knowledge in the reference
//! budget), and near the ground the touchdown velocity predicted by phase (b) is very sensitive
//! to it: d(v_Ef)/d(a) = (h - h_td) / |v_Ef|, ~10 (m/s)/(m/s^2) for a braking burn that starts
//! at 10 m. The accelerometer measures the specific force along the thrust axis x_b while the
//! engine burns; the estimator low-passes `m f_x`, the thrust that makes the flight software's
//! own mass m give the measured acceleration, and the guidance then uses that thrust. Errors of
//! T, of c_M (through the mass) and of the mass knowledge all leave the prediction.
//!
//! Off (`time_constant = 0`, the default) the flight software keeps its nominal thrust.

use crate::error::GncError;

/// The `[thrust_estimation]` section: the flight software's thrust estimator.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ThrustEstimationParams {
    /// Time constant of the first-order filter on the measured thrust, s (0: no estimation,
    /// the nominal thrust; the paper).
    pub time_constant: f64,
}

impl ThrustEstimationParams {
    /// Reports every parameter out of its bound, naming the field: `time_constant >= 0`.
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_non_negative(report, "time_constant", self.time_constant);
    }

    /// The first violation [`ThrustEstimationParams::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }
}

/// The thrust estimate of the flight software.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThrustEstimator {
    /// The current estimate of T, N.
    thrust: f64,
    /// The nominal T, N (the gate of the update).
    nominal: f64,
    /// Filter gain per accelerometer sample, 1 - exp(-dt / tau); 0 when off.
    gain: f64,
}

impl ThrustEstimator {
    /// The estimator of `params`, starting at the nominal thrust `nominal`, updated every
    /// `sample_interval` seconds.
    pub fn new(params: &ThrustEstimationParams, nominal: f64, sample_interval: f64) -> Self {
        let gain = if params.time_constant > 0.0 {
            1.0 - libm::exp(-sample_interval / params.time_constant)
        } else {
            0.0
        };
        ThrustEstimator { thrust: nominal, nominal, gain }
    }

    /// Whether the estimator runs.
    pub fn enabled(&self) -> bool {
        self.gain > 0.0
    }

    /// The thrust the guidance uses, N.
    pub fn thrust(&self) -> f64 {
        self.thrust
    }

    /// One accelerometer sample: the specific force along x_b, `specific_force` (m/s^2), with
    /// the flight software's mass `mass`. Samples below half the nominal thrust acceleration
    /// (the engine off) or not finite are ignored. Constant work.
    pub fn update(&mut self, specific_force: f64, mass: f64) {
        let measured = mass * specific_force;
        if self.gain > 0.0 && measured.is_finite() && measured > 0.5 * self.nominal {
            self.thrust += self.gain * (measured - self.thrust);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_estimate_converges_to_the_measured_thrust_while_the_engine_burns() {
        let p = ThrustEstimationParams { time_constant: 2.0 };
        let mut e = ThrustEstimator::new(&p, 4730.0, 0.1);
        assert!(e.enabled());
        // True thrust 1% low, the flight software's mass 0.5% high: the estimate is the
        // thrust that gives the measured acceleration with its own mass.
        let (true_thrust, true_mass, fsw_mass) = (4730.0 * 0.99, 1000.0, 1005.0);
        for _ in 0..400 {
            e.update(true_thrust / true_mass, fsw_mass);
        }
        assert!((e.thrust() - true_thrust * fsw_mass / true_mass).abs() < 1e-6, "{}", e.thrust());
        // Engine off: the estimate holds.
        let held = e.thrust();
        e.update(0.0, fsw_mass);
        e.update(f64::NAN, fsw_mass);
        assert_eq!(e.thrust(), held);
        // Off: always the nominal thrust.
        let mut off = ThrustEstimator::new(&ThrustEstimationParams::default(), 4730.0, 0.1);
        off.update(3.0, 1000.0);
        assert_eq!(off.thrust(), 4730.0);
        assert!(ThrustEstimationParams { time_constant: -1.0 }.validate().is_err());
    }
}
