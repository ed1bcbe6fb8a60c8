//! The state at touchdown (model §5): the centre of mass's and each pad's velocity relative to
//! the surface, the attitude, the propellant used; what the envelope is checked on.

use serde::{Deserialize, Serialize};

/// Velocity of one pad relative to the surface at touchdown.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PadVelocity {
    /// Radial component, m/s.
    pub v_r: f64,
    /// Transverse component relative to the surface, m/s.
    pub v_t_rel: f64,
}

/// The state at touchdown (centre of mass at `vehicle.cm_height`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Touchdown {
    /// Time of flight from periselenium, s.
    pub time_of_flight_s: f64,
    /// Radial velocity of the centre of mass, m/s.
    pub v_r: f64,
    /// Transverse velocity relative to the surface, v_t - omega_M r, m/s.
    pub v_t_rel: f64,
    /// Tilt of x_b from the local vertical, psi - xi wrapped to (-180, 180], deg.
    pub tilt_deg: f64,
    /// Attitude rate psi', deg/s.
    pub rate_deg_s: f64,
    /// Propellant used since periselenium, kg.
    pub propellant_kg: f64,
    /// The four pads (model §2): 1 and 2 out of the plane, 3 at +y_b, 4 at -y_b.
    pub pads: [PadVelocity; 4],
}
