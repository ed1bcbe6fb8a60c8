//! Pulse-width modulation of the side jets (paper Eq. 25, model §5).
//!
//! Every duty cycle the commanded torque `M_c` becomes an on-time of one pair of side jets fired
//! as a couple:
//!
//! ```text
//! t_on = DC                    if |M_c| >= M_max
//! t_on = DC |M_c| / M_max      if M_min < |M_c| < M_max
//! t_on = 0                     if |M_c| <= M_min
//! ```
//!
//! with `M_max = D F_SJ` (here `diameter * jet_thrust`) and `M_min = M_max t_on,min / DC`. The sign of
//! `M_c` picks the pair.

use crate::error::GncError;

/// The modulator as configured: the `[pwm]` section of a configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct PwmParams {
    /// Duty cycle DC, s (0.1): also the period of the controller and of its adaptation.
    pub duty_cycle: f64,
    /// Minimum on-time t_on,min, s (0.01).
    pub min_on_time: f64,
}

impl Default for PwmParams {
    /// The paper's modulator (Sect. 5-6): DC = 0.1 s, t_on,min = 0.01 s.
    fn default() -> Self {
        PwmParams { duty_cycle: 0.1, min_on_time: 0.01 }
    }
}

impl PwmParams {
    /// Reports every parameter out of its bound, naming the field: `duty_cycle > 0`,
    /// `0 <= min_on_time < duty_cycle`, all finite.
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_positive(report, "duty_cycle", self.duty_cycle);
        GncError::check_non_negative(report, "min_on_time", self.min_on_time);
        GncError::check_that(
            report,
            self.min_on_time < self.duty_cycle || self.min_on_time.is_nan() || self.duty_cycle.is_nan(),
            "min_on_time",
            self.min_on_time,
            "< duty_cycle",
        );
    }
}

/// The modulator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pwm {
    /// Duty cycle DC, s (0.1).
    pub duty_cycle: f64,
    /// t_on,min, s (0.01).
    pub min_on_time: f64,
    /// The vehicle's diameter D, the lever of the couple: M_max = D F_SJ (2 m).
    pub diameter: f64,
}

/// One cycle's pulse.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PwmPulse {
    /// On-time from the start of the cycle, s, in [0, DC].
    pub on_time: f64,
    /// +1: the pair giving +D F_SJ, -1: the other, 0: none.
    pub sign: i8,
}

impl PwmPulse {
    /// No pulse in this cycle.
    pub const NONE: PwmPulse = PwmPulse { on_time: 0.0, sign: 0 };

    /// Whether a pair fires in this cycle.
    pub fn fires(&self) -> bool {
        self.sign != 0 && self.on_time > 0.0
    }
}

impl Default for Pwm {
    /// The paper's modulator ([`PwmParams::default`]) on its 2 m vehicle.
    fn default() -> Self {
        let p = PwmParams::default();
        Pwm {
            duty_cycle: p.duty_cycle,
            min_on_time: p.min_on_time,
            diameter: crate::constants::vehicle::DIAMETER,
        }
    }
}

impl Pwm {
    /// Validated constructor: [`PwmParams::check`] and `diameter > 0`, all finite. The error
    /// names the offending field.
    pub fn new(duty_cycle: f64, min_on_time: f64, diameter: f64) -> Result<Self, GncError> {
        let pwm = Pwm { duty_cycle, min_on_time, diameter };
        pwm.validate()?;
        Ok(pwm)
    }

    /// The modulator of `params` for a vehicle of diameter `diameter`, validated.
    pub fn from_params(params: &PwmParams, diameter: f64) -> Result<Self, GncError> {
        Self::new(params.duty_cycle, params.min_on_time, diameter)
    }

    /// Checks the fields as [`Pwm::new`] does (useful after building the struct by hand).
    pub fn validate(&self) -> Result<(), GncError> {
        let params = PwmParams { duty_cycle: self.duty_cycle, min_on_time: self.min_on_time };
        GncError::first(|report| {
            params.check(report);
            GncError::check_positive(report, "diameter", self.diameter);
        })
    }

    /// M_max = D F_SJ (Eq. 25): the torque of a pair firing for the whole cycle, N m.
    pub fn max_torque(&self, jet_thrust: f64) -> f64 {
        self.diameter * jet_thrust
    }

    /// M_min = M_max t_on,min / DC (Eq. 25): commanded torques up to this give no pulse, N m.
    pub fn min_torque(&self, jet_thrust: f64) -> f64 {
        self.max_torque(jet_thrust) * self.min_on_time / self.duty_cycle
    }

    /// Eq. 25 for commanded torque `torque` (N m) and current jet thrust `jet_thrust` (N, each
    /// jet; model §9: F_SJ at the cycle's start).
    ///
    /// Never panics and never returns a NaN: a non-finite torque, a jet thrust that is not finite
    /// and > 0, or invalid modulator fields give no pulse ([`PwmPulse::NONE`]). Use
    /// [`Pwm::try_modulate`] to get those cases as errors instead.
    ///
    /// Worst case: constant work, no loop (the validation, two comparisons, one division).
    pub fn modulate(&self, torque: f64, jet_thrust: f64) -> PwmPulse {
        self.try_modulate(torque, jet_thrust).unwrap_or(PwmPulse::NONE)
    }

    /// Eq. 25 as [`Pwm::modulate`], but bad input is an error naming `torque`, `jet_thrust` or
    /// the modulator field.
    ///
    /// Worst case: constant work, no loop, as [`Pwm::modulate`].
    pub fn try_modulate(&self, torque: f64, jet_thrust: f64) -> Result<PwmPulse, GncError> {
        self.validate()?;
        GncError::finite("torque", torque)?;
        GncError::positive("jet_thrust", jet_thrust)?;
        let m_max = self.max_torque(jet_thrust);
        let m_min = self.min_torque(jet_thrust);
        let magnitude = libm::fabs(torque);
        let on_time = if magnitude >= m_max {
            self.duty_cycle
        } else if magnitude > m_min {
            // magnitude < m_max here, so the on-time stays below DC.
            self.duty_cycle * magnitude / m_max
        } else {
            0.0
        };
        if on_time > 0.0 {
            Ok(PwmPulse { on_time, sign: if torque > 0.0 { 1 } else { -1 } })
        } else {
            Ok(PwmPulse::NONE)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_is_the_papers_and_valid() {
        assert!(Pwm::default().validate().is_ok());
        assert_eq!(Pwm::default(), Pwm::new(0.1, 0.01, 2.0).unwrap());
    }
}
