//! Adaptive attitude tracking (paper Eqs. 21-24, SPEC 4). API CONTRACT (bodies to be implemented).

use crate::error::GncError;
use crate::math::AttitudeCommand;

/// Gains beta0, beta1 of the error dynamics and gamma of the adaptation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveGains {
    /// beta0 = omega_n^2.
    pub beta0: f64,
    /// beta1 = 2 zeta omega_n.
    pub beta1: f64,
    /// gamma.
    pub gamma: f64,
}

/// The controller with its own state: the estimates of J_z and J_z'.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveAttitude {
    gains: AdaptiveGains,
    p: [[f64; 2]; 2],
    j_hat: f64,
    jdot_hat: f64,
}

impl AdaptiveAttitude {
    /// New controller with initial estimates.
    pub fn new(gains: AdaptiveGains, j_hat0: f64, jdot_hat0: f64) -> Result<Self, GncError> {
        let _ = (gains, j_hat0, jdot_hat0);
        unimplemented!()
    }
    /// One controller sample: torque with the current estimates, then an Euler update over dt.
    pub fn step(&mut self, psi: f64, psi_dot: f64, cmd: &AttitudeCommand, dt: f64) -> f64 {
        let _ = (psi, psi_dot, cmd, dt, self.gains, self.p, self.j_hat, self.jdot_hat);
        unimplemented!()
    }
    /// (Jh, Jdh).
    pub fn estimates(&self) -> (f64, f64) {
        (self.j_hat, self.jdot_hat)
    }
}
