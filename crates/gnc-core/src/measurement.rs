//! What the flight software measures at a sample instant: the input of every phase.

use crate::error::GncError;

/// The measured state at a sample instant (model §6): polar position, velocity in the rotating
/// frame (r_hat, t_hat), attitude and rate, and the mass the flight software believes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DescentMeasurement {
    /// r, m.
    pub r: f64,
    /// xi, rad.
    pub xi: f64,
    /// v_r, m/s.
    pub v_r: f64,
    /// v_t (inertial), m/s.
    pub v_t: f64,
    /// psi, rad.
    pub psi: f64,
    /// psi', rad/s.
    pub psi_dot: f64,
    /// mass, kg.
    pub mass: f64,
}

impl DescentMeasurement {
    /// Every field finite, `r` and `mass` > 0; the error names the field.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::positive("r", self.r)?;
        GncError::finite("xi", self.xi)?;
        GncError::finite("v_r", self.v_r)?;
        GncError::finite("v_t", self.v_t)?;
        GncError::finite("psi", self.psi)?;
        GncError::finite("psi_dot", self.psi_dot)?;
        GncError::positive("mass", self.mass)?;
        Ok(())
    }
}
