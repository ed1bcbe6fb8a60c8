//! Pulse-width modulation of the side jets (paper Eq. 25, SPEC 5). API CONTRACT.

use crate::error::GncError;

/// The modulator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pwm {
    /// Duty cycle DC, s (0.1).
    pub duty_cycle: f64,
    /// t_on,min, s (0.01).
    pub min_on_time: f64,
    /// Lever of the couple: M_max = arm * F_SJ (D = 2 m).
    pub arm: f64,
}

/// One cycle's pulse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PwmPulse {
    /// On-time from the start of the cycle, s, in [0, DC].
    pub on_time: f64,
    /// +1: the pair giving +arm*F_SJ, -1: the other, 0: none.
    pub sign: i8,
}

impl Pwm {
    /// Validated constructor.
    pub fn new(duty_cycle: f64, min_on_time: f64, arm: f64) -> Result<Self, GncError> {
        let _ = (duty_cycle, min_on_time, arm);
        unimplemented!()
    }
    /// Eq. 25 for commanded torque and current jet thrust.
    pub fn modulate(&self, torque: f64, jet_thrust: f64) -> PwmPulse {
        let _ = (torque, jet_thrust);
        unimplemented!()
    }
}
