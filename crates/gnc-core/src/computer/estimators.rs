//! The flight software's estimates of its engine, in every mode: the thrust
//! ([`crate::estimation::thrust`]) and the ignition and shutdown delays
//! ([`crate::estimation::delays`]) from the accelerometer (model §11).

use crate::estimation::delays::EngineCycle;
use crate::measurement::DescentMeasurement;

use super::FlightComputer;

impl FlightComputer {
    /// Whether the flight computer wants accelerometer samples
    /// ([`FlightComputer::accelerometer_sample`]): its thrust estimator or its delay
    /// identification is on.
    pub fn uses_accelerometer(&self) -> bool {
        self.thrust.enabled() || self.delays.enabled()
    }

    /// The engine delays phase (b) predicts with, s: (ignition, shutdown), as configured or as
    /// identified ([`crate::estimation::delays`]: read against the current thrust estimate).
    pub fn engine_delays(&self) -> (f64, f64) {
        if self.delays.enabled() {
            let thrust = self.thrust.thrust();
            (self.delays.ignition_delay(thrust), self.delays.shutdown_delay(thrust))
        } else {
            let p = self.bang_off_bang.params();
            (p.ignition_delay, p.shutdown_delay)
        }
    }

    /// The thrust the guidance of both phases uses, N: the nominal one, or the estimate.
    pub fn thrust_estimate(&self) -> f64 {
        self.thrust.thrust()
    }

    /// One accelerometer sample at the end of each control cycle (from the end of the first),
    /// before the next cycle's guidance samples: the mean specific force along x_b over the
    /// cycle just ended, m/s^2 (an IMU's delta-velocity over the cycle divided by its length),
    /// with the measurement `m` (its mass). A cycle the engine burned through updates the thrust
    /// estimate ([`crate::estimation::thrust`]) that phase (a) and phase (b) predict with; a
    /// cycle that started with an ignition or a shutdown command updates the delay estimates
    /// ([`crate::estimation::delays`]) phase (b) predicts with. Constant work.
    pub fn accelerometer_sample(&mut self, specific_force: f64, m: &DescentMeasurement) {
        let cycle = self.delays.update(specific_force, self.engine_on, m.mass, self.thrust.thrust());
        if cycle == EngineCycle::Burning {
            self.thrust.update(specific_force, m.mass);
        }
        self.target.thrust = self.thrust.thrust();
    }
}
