//! The control cycle of every mode (paper Eqs. 21-25): the attitude command of the mode in force
//! (the phase (a) solution's, vertical in phase (b), the coast's ignition attitude), the adaptive
//! torque command and its PWM pulse, every duty cycle.

use crate::control::pwm::PwmPulse;
use crate::guidance::phase_a::PhaseASolution;
use crate::measurement::DescentMeasurement;
use crate::numerics::math::AttitudeCommand;

use super::{ActiveSolution, FlightComputer};

/// One control cycle's output.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlOutput {
    /// Commanded attitude used.
    pub command: AttitudeCommand,
    /// Commanded torque M_c, N m.
    pub torque: f64,
    /// The PWM pulse for this cycle.
    pub pulse: PwmPulse,
}

impl FlightComputer {
    /// Commanded attitude at time t: the phase (a) closed form in its frozen frame, or vertical in
    /// phase (b) (psi_c = xi, psi_c' = v_t / r, psi_c'' = 0).
    ///
    /// Worst case: constant work, one `atan` (Eq. 15) and no loop.
    #[inline]
    pub fn attitude_command(&self, t: f64, m: &DescentMeasurement, phase_b: bool) -> AttitudeCommand {
        match (phase_b, self.active) {
            (false, Some(ActiveSolution { solution: PhaseASolution::FlatSite(s), t_k, xi_k })) => {
                s.attitude_command_from(self.primer0, xi_k, t - t_k)
            }
            (false, Some(active)) => active.solution.attitude_command(active.xi_k, t - active.t_k),
            _ => AttitudeCommand { psi: m.xi, psi_dot: m.v_t / m.r, psi_ddot: 0.0 },
        }
    }

    /// One control cycle at time t (paper Eqs. 21-25): adaptive torque command, adaptation over
    /// the cycle (skipped while the command saturates the jets, when configured), and its PWM
    /// pulse with the jet thrust the flight software expects at t.
    ///
    /// Worst case: constant work, no loop: [`FlightComputer::attitude_command`], one `exp`
    /// (blow-down), [`AdaptiveAttitude::step_with_limit`] (two `fmod`) and [`Pwm::modulate`].
    #[inline]
    pub fn control_cycle(&mut self, t: f64, m: &DescentMeasurement, phase_b: bool) -> ControlOutput {
        let command = self.attitude_command(t, m, phase_b);
        self.control_cycle_to(t, m, command)
    }

    /// One control cycle at time t towards a given attitude command (the hold of a coast before
    /// ignition, model §13): [`FlightComputer::control_cycle`] with `command` in place of the
    /// phase's own. Constant work, as there.
    pub fn control_cycle_to(
        &mut self,
        t: f64,
        m: &DescentMeasurement,
        command: AttitudeCommand,
    ) -> ControlOutput {
        // The clock follows the cycles (the C interface checks their time first, `check_time`).
        if t > self.clock && t <= super::MAX_TIME {
            self.clock = t;
        }
        let jet_thrust = self.jet_thrust0 * libm::exp(-t / self.jet_tau);
        if self.control.projects_inertia() {
            let (lo, hi) = self.control.inertia_bounds(self.inertia_zz * m.mass / self.initial_mass);
            self.attitude.project_inertia(lo, hi);
        }
        let limit = if self.control.freeze_adaptation_when_saturated {
            self.pwm.max_torque(jet_thrust)
        } else {
            f64::INFINITY
        };
        let torque = self.attitude.step_with_limit(m.psi, m.psi_dot, &command, self.pwm.duty_cycle, limit);
        let pulse = self.pwm.modulate(torque, jet_thrust);
        ControlOutput { command, torque, pulse }
    }

    /// Estimates (J_z hat, J_z' hat) of the adaptive controller.
    pub fn inertia_estimates(&self) -> (f64, f64) {
        self.attitude.estimates()
    }
}
