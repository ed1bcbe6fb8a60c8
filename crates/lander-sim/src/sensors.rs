//! The sensors (model §6): what the flight software measures of the truth state at a sample
//! instant. The paper's navigation is perfect, so today the measurement is the truth state
//! itself; a navigation error model belongs here, on the truth side, and nowhere else.

use crate::config::Config;
use crate::dynamics::State;
use crate::flight::Measurement;

/// The sensors of one run.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sensors;

impl Sensors {
    /// The sensors of a configuration (perfect navigation).
    pub fn new(_cfg: &Config) -> Self {
        Sensors
    }

    /// The measurement of the truth state `s` at time `t`.
    pub fn measure(&mut self, _t: f64, s: &State) -> Measurement {
        Measurement { r: s.r, xi: s.xi, v_r: s.v_r, v_t: s.v_t, psi: s.psi, psi_dot: s.psi_dot, mass: s.m }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_navigation_measures_the_truth() {
        let s = State { r: 1.75e6, xi: 0.1, v_r: -3.0, v_t: 1600.0, psi: -1.2, psi_dot: 0.01, m: 1200.0 };
        let m = Sensors::new(&Config::default()).measure(12.0, &s);
        assert_eq!(
            (m.r, m.xi, m.v_r, m.v_t, m.psi, m.psi_dot, m.mass),
            (s.r, s.xi, s.v_r, s.v_t, s.psi, s.psi_dot, s.m)
        );
    }
}
