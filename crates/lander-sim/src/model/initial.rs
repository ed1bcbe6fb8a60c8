//! Where a run starts: the state at periselenium (model §7), nominal or dispersed.

use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::error::ConfigError;

/// Where a run starts: the (dispersed) state at periselenium, SI units and radians. The mass is
/// always the configured initial mass.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct InitialState {
    /// Radius, m.
    pub r: f64,
    /// Right ascension, rad.
    pub xi: f64,
    /// Radial velocity, m/s.
    pub v_r: f64,
    /// Transverse velocity, m/s.
    pub v_t: f64,
    /// Attitude, rad.
    pub psi: f64,
    /// Attitude rate psi', rad/s.
    pub psi_dot: f64,
}

impl InitialState {
    /// The undispersed start of a configuration: periselenium, against the velocity.
    pub fn nominal(cfg: &Config) -> Self {
        Self {
            r: cfg.moon.radius + cfg.orbit.periselenium_altitude,
            xi: 0.0,
            v_r: 0.0,
            v_t: cfg.periselenium_speed(),
            psi: cfg.orbit.psi0_deg.to_radians(),
            psi_dot: cfg.orbit.rate0_deg_s.to_radians(),
        }
    }

    /// Rejects non-finite values and starts below the touchdown altitude, naming the field.
    pub fn validate(&self, cfg: &Config) -> Result<(), ConfigError> {
        for (name, v) in [
            ("initial.r", self.r),
            ("initial.xi", self.xi),
            ("initial.v_r", self.v_r),
            ("initial.v_t", self.v_t),
            ("initial.psi", self.psi),
            ("initial.psi_dot", self.psi_dot),
        ] {
            if !v.is_finite() {
                return Err(ConfigError::Argument {
                    name,
                    value: v.to_string(),
                    bound: "must be finite".into(),
                });
            }
        }
        let floor = cfg.moon.radius + cfg.phase_a.hover_altitude;
        if self.r <= floor {
            return Err(ConfigError::Argument {
                name: "initial.r",
                value: self.r.to_string(),
                bound: "must be above R_M + phase_a.hover_altitude".into(),
            });
        }
        Ok(())
    }
}
