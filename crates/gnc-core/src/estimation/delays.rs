//! In-flight identification of the main engine's ignition and shutdown delays from the
//! accelerometer (model §11).
//!
//! Phase (b) predicts each braking burn from the delays it knows (steps 1-2 with
//! `phase_b.ignition_delay` / `shutdown_delay`). A delay the flight software has wrong by dt
//! moves the predicted squared touchdown speed by about 2 |v| (a + g) dt: at 5 m/s a 30 ms error
//! is ~1.2 (m/s)^2, the whole window of step 6. The engine's real delays are observable: the
//! accelerometer delivers the mean specific force along x_b over each control cycle (an IMU's
//! delta-velocity output divided by the cycle), and over the cycle that follows an on command
//! (engine off before it) the thrust acts for DC - d_on of the DC seconds, over the cycle that
//! follows an off command for d_off:
//!
//! ```text
//! f_mean = f_on (DC - d_on) / DC     =>  d_on  = DC (1 - f_mean / f_on)
//! f_mean = f_on d_off / DC           =>  d_off = DC f_mean / f_on
//! ```
//!
//! with f_on = T / m the flight software's thrust acceleration (its thrust estimate and its mass).
//! Each delay is the mean of its observations and of its configured value, which counts as
//! `prior_weight` observations, and phase (b) predicts with that mean where it is positive (0
//! otherwise: an engine without delay gives observations scattered around 0 by the
//! accelerometer's noise, and rejecting the negative ones would bias the mean). An observation
//! outside (-DC, DC) (a delay of a cycle or more, which these two relations cannot see, or a
//! gross accelerometer fault) is not used.
//!
//! Off (`enabled = false`, the default) the flight software keeps its configured delays.

use crate::error::GncError;

/// The `[delay_estimation]` section: the flight software's identification of the engine delays.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct DelayEstimationParams {
    /// Identify the delays in flight (false: the configured `phase_b` delays; the paper).
    pub enabled: bool,
    /// How many observations the configured delay is worth in the mean (1).
    pub prior_weight: f64,
}

impl Default for DelayEstimationParams {
    /// Off, with a prior weight of one observation.
    fn default() -> Self {
        DelayEstimationParams { enabled: false, prior_weight: 1.0 }
    }
}

impl DelayEstimationParams {
    /// Reports every parameter out of its bound, naming the field: `prior_weight > 0`.
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_positive(report, "prior_weight", self.prior_weight);
    }

    /// The first violation [`DelayEstimationParams::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }
}

/// One delay's estimate: the weighted mean of the prior and the observations. An observation is
/// kept as the thrust that acted over its cycle, T_c = m f_mean (N), and read against the
/// current thrust estimate: an estimate that improves after the observation (the first
/// ignition is seen at 0.1 s, before the thrust estimator has converged) improves the delay.
#[derive(Debug, Clone, Copy, PartialEq)]
struct MeanEstimate {
    /// Which relation of the module documentation turns T_c / T into a delay.
    kind: EngineCycle,
    prior: f64,
    prior_weight: f64,
    /// Sum of the observations' T_c, N.
    thrust_sum: f64,
    observations: u32,
}

impl MeanEstimate {
    fn new(kind: EngineCycle, prior: f64, prior_weight: f64) -> Self {
        MeanEstimate { kind, prior, prior_weight, thrust_sum: 0.0, observations: 0 }
    }

    /// The delay of one cycle whose thrust was `cycle_thrust` for a full thrust `thrust`.
    fn delay(&self, cycle_thrust: f64, thrust: f64, duty_cycle: f64) -> f64 {
        let fraction = cycle_thrust / thrust;
        if self.kind == EngineCycle::Ignition { duty_cycle * (1.0 - fraction) } else { duty_cycle * fraction }
    }

    /// The weighted mean of the prior and the observations read against `thrust`, where
    /// positive (a delay is not negative); the prior alone without observations.
    fn value(&self, thrust: f64, duty_cycle: f64) -> f64 {
        if self.observations == 0 {
            return self.prior;
        }
        let n = f64::from(self.observations);
        let observed = self.delay(self.thrust_sum / n, thrust, duty_cycle);
        let mean = (self.prior_weight * self.prior + n * observed) / (self.prior_weight + n);
        if mean > 0.0 { mean } else { 0.0 }
    }

    fn observe(&mut self, cycle_thrust: f64) {
        self.thrust_sum += cycle_thrust;
        self.observations = self.observations.saturating_add(1);
    }
}

/// The delay estimates of the flight software, and the engine commands of the last two
/// control cycles they are read against.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DelayEstimator {
    enabled: bool,
    duty_cycle: f64,
    ignition: MeanEstimate,
    shutdown: MeanEstimate,
    /// The engine command in force over the cycle before the last (the engine is off before
    /// the start).
    on_before: bool,
}

/// What one accelerometer sample told the delay estimator.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EngineCycle {
    /// The engine was commanded on over the whole cycle and the one before: the thrust acted
    /// for the whole cycle (the thrust estimator may use it).
    Burning,
    /// The engine was commanded on at the start of the cycle, off before it.
    Ignition,
    /// The engine was commanded off at the start of the cycle, on before it.
    Shutdown,
    /// Off over both cycles.
    Coasting,
}

impl DelayEstimator {
    /// The estimator of `params`, starting from the configured delays `ignition` and `shutdown`
    /// (s), read against control cycles of `duty_cycle` seconds.
    pub fn new(params: &DelayEstimationParams, ignition: f64, shutdown: f64, duty_cycle: f64) -> Self {
        DelayEstimator {
            enabled: params.enabled,
            duty_cycle,
            ignition: MeanEstimate::new(EngineCycle::Ignition, ignition, params.prior_weight),
            shutdown: MeanEstimate::new(EngineCycle::Shutdown, shutdown, params.prior_weight),
            on_before: false,
        }
    }

    /// Whether the estimator runs.
    pub fn enabled(&self) -> bool {
        self.enabled
    }

    /// The ignition delay the guidance uses with the thrust estimate `thrust` (N), s.
    pub fn ignition_delay(&self, thrust: f64) -> f64 {
        self.ignition.value(thrust, self.duty_cycle)
    }

    /// The shutdown delay the guidance uses with the thrust estimate `thrust` (N), s.
    pub fn shutdown_delay(&self, thrust: f64) -> f64 {
        self.shutdown.value(thrust, self.duty_cycle)
    }

    /// How many ignitions and shutdowns have been observed.
    pub fn observations(&self) -> (u32, u32) {
        (self.ignition.observations, self.shutdown.observations)
    }

    /// The cycle just ended, from the command in force over it (`on_last`) and the one before.
    pub fn classify(&self, on_last: bool) -> EngineCycle {
        match (self.on_before, on_last) {
            (true, true) => EngineCycle::Burning,
            (false, true) => EngineCycle::Ignition,
            (true, false) => EngineCycle::Shutdown,
            (false, false) => EngineCycle::Coasting,
        }
    }

    /// One accelerometer sample: `mean_specific_force` along x_b over the cycle just ended
    /// (m/s^2), the command in force over it (`on_last`), the flight software's mass `mass`
    /// (kg) and its thrust estimate `thrust` (N). Records the cycle's thrust for the delay the
    /// cycle shows (relations of the module documentation; not used when that delay is outside
    /// (-DC, DC)) and returns the cycle's kind. Constant work.
    pub fn update(&mut self, mean_specific_force: f64, on_last: bool, mass: f64, thrust: f64) -> EngineCycle {
        let cycle = self.classify(on_last);
        self.on_before = on_last;
        let cycle_thrust = mass * mean_specific_force;
        if !(self.enabled && cycle_thrust.is_finite() && thrust > 0.0 && thrust.is_finite()) {
            return cycle;
        }
        let estimate = match cycle {
            EngineCycle::Ignition => &mut self.ignition,
            EngineCycle::Shutdown => &mut self.shutdown,
            EngineCycle::Burning | EngineCycle::Coasting => return cycle,
        };
        let delay = estimate.delay(cycle_thrust, thrust, self.duty_cycle);
        if delay > -self.duty_cycle && delay < self.duty_cycle {
            estimate.observe(cycle_thrust);
        }
        cycle
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ON: DelayEstimationParams = DelayEstimationParams { enabled: true, prior_weight: 1.0 };
    /// The thrust of the tests, N, with a mass of 1 kg: specific forces are thrusts.
    const F_ON: f64 = 4.0;

    impl DelayEstimator {
        /// A sample of `f` with the thrust acceleration `f_on` (mass 1 kg).
        fn update_af(&mut self, f: f64, on_last: bool, f_on: f64) -> EngineCycle {
            self.update(f, on_last, 1.0, f_on)
        }
    }

    #[test]
    fn ignition_and_shutdown_cycles_give_the_delays() {
        let f_on = 4.0;
        let mut e = DelayEstimator::new(&ON, 0.03, 0.02, 0.1);
        // The engine, off before the start, is commanded on: the thrust acts 0.1 - 0.06 s.
        assert_eq!(e.update_af(f_on * 0.04 / 0.1, true, f_on), EngineCycle::Ignition);
        assert!((e.ignition_delay(F_ON) - (0.03 + 0.06) / 2.0).abs() < 1e-15);
        assert_eq!(e.update_af(f_on, true, f_on), EngineCycle::Burning);
        // Commanded off: thrust for 0.04 s of the cycle.
        assert_eq!(e.update_af(f_on * 0.04 / 0.1, false, f_on), EngineCycle::Shutdown);
        assert!((e.shutdown_delay(F_ON) - (0.02 + 0.04) / 2.0).abs() < 1e-15);
        assert_eq!(e.update_af(0.0, false, f_on), EngineCycle::Coasting);
        // Further observations pull the means to the true delays.
        for _ in 0..98 {
            e.update_af(f_on * 0.04 / 0.1, true, f_on);
            e.update_af(f_on * 0.04 / 0.1, false, f_on);
        }
        assert_eq!(e.observations(), (99, 99));
        assert!((e.ignition_delay(F_ON) - (0.03 + 99.0 * 0.06) / 100.0).abs() < 1e-12);
        assert!((e.shutdown_delay(F_ON) - (0.02 + 99.0 * 0.04) / 100.0).abs() < 1e-12);
    }

    #[test]
    fn an_observation_is_read_against_the_latest_thrust_estimate() {
        // The first ignition is seen with the nominal thrust while the engine gives 1% less:
        // read against the nominal thrust the 40 ms delay looks like 40.6 ms; once the thrust
        // estimate is right, the same observation gives 40 ms.
        let p = DelayEstimationParams { enabled: true, prior_weight: 1e-9 };
        let mut e = DelayEstimator::new(&p, 0.0, 0.0, 0.1);
        let (nominal, actual, mass) = (4730.0, 4730.0 * 0.99, 1283.0);
        e.update(actual / mass * 0.6, true, mass, nominal);
        assert!((e.ignition_delay(nominal) - 0.1 * (1.0 - 0.6 * 0.99)).abs() < 1e-9);
        assert!((e.ignition_delay(actual) - 0.04).abs() < 1e-9, "{}", e.ignition_delay(actual));
    }

    #[test]
    fn an_engine_without_delay_is_seen_through_the_noise() {
        // No delay: the observations scatter around 0 by +-1e-4 s and the estimate goes to 0
        // from the configured 30 ms and 20 ms, never below.
        let p = DelayEstimationParams { enabled: true, prior_weight: 0.01 };
        let mut e = DelayEstimator::new(&p, 0.03, 0.02, 0.1);
        let f_on = 4.0;
        for k in 0..10 {
            let noise = if k % 2 == 0 { 4e-3 } else { -4e-3 };
            e.update_af(f_on + noise, true, f_on);
            e.update_af(f_on, true, f_on);
            e.update_af(noise, false, f_on);
            e.update_af(0.0, false, f_on);
        }
        assert_eq!(e.observations(), (10, 10));
        assert!(e.ignition_delay(F_ON) >= 0.0 && e.ignition_delay(F_ON) < 0.03 * 0.01 / 10.0 + 1e-12);
        assert!(e.shutdown_delay(F_ON) >= 0.0 && e.shutdown_delay(F_ON) < 0.02 * 0.01 / 10.0 + 1e-12);
        // One negative observation alone: the mean is negative, the delay used 0.
        let mut e = DelayEstimator::new(&p, 0.0, 0.0, 0.1);
        e.update_af(f_on * 1.01, true, f_on);
        assert_eq!(e.observations(), (1, 0));
        assert_eq!(e.ignition_delay(F_ON), 0.0);
    }

    #[test]
    fn observations_outside_the_cycle_and_the_off_estimator_change_nothing() {
        let mut e = DelayEstimator::new(&ON, 0.03, 0.02, 0.1);
        // Thrust of 2.25 f_on over an ignition cycle (a delay of -0.125 s), no thrust at all
        // over an ignition cycle (a delay of a cycle or more) and a NaN are not used; no thrust
        // over a shutdown cycle is a zero delay.
        e.update_af(9.0, true, 4.0);
        assert_eq!(e.observations(), (0, 0));
        e.update_af(f64::NAN, false, 4.0);
        e.update_af(0.0, true, 4.0);
        e.update_af(0.0, false, 4.0);
        assert_eq!(e.observations(), (0, 1));
        assert!((e.shutdown_delay(F_ON) - 0.01).abs() < 1e-15);
        assert!((e.ignition_delay(F_ON) - 0.03).abs() < 1e-15);
        let mut off = DelayEstimator::new(&DelayEstimationParams::default(), 0.03, 0.02, 0.1);
        assert!(!off.enabled());
        assert_eq!(off.update_af(0.4, true, 4.0), EngineCycle::Ignition);
        assert_eq!((off.ignition_delay(F_ON), off.shutdown_delay(F_ON)), (0.03, 0.02));
        assert!(DelayEstimationParams { enabled: true, prior_weight: 0.0 }.validate().is_err());
        assert!(DelayEstimationParams { enabled: true, prior_weight: f64::NAN }.validate().is_err());
    }
}
