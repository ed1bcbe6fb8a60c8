//! Small shared helpers: angle wrapping and the attitude command triple.

use core::f64::consts::{PI, TAU};

/// A commanded attitude with its first two time derivatives: what guidance hands to the
/// attitude controller (paper Eq. 21 uses psi_c, psi_c' and psi_c'').
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AttitudeCommand {
    /// Commanded attitude psi_c (rad), counter-clockwise from c1.
    pub psi: f64,
    /// psi_c' (rad/s).
    pub psi_dot: f64,
    /// psi_c'' (rad/s^2).
    pub psi_ddot: f64,
}

/// Wraps an angle to (-pi, pi].
pub fn wrap_pi(angle: f64) -> f64 {
    let mut a = libm::fmod(angle, TAU);
    if a <= -PI {
        a += TAU;
    } else if a > PI {
        a -= TAU;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrap_pi_maps_into_half_open_interval() {
        assert_eq!(wrap_pi(PI), PI);
        assert_eq!(wrap_pi(-PI), PI);
        assert!((wrap_pi(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((wrap_pi(-7.0 * PI / 2.0) - PI / 2.0).abs() < 1e-12);
        assert!((wrap_pi(0.25) - 0.25).abs() < 1e-15);
        assert!((wrap_pi(100.0 * TAU + 0.5) - 0.5).abs() < 1e-10);
    }
}
