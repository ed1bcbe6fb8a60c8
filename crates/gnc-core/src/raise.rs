//! The raise of a latest ignition (model §13.4): a start that sinks reaches the latest-ignition
//! floor before the site comes within the reach of its braking arc, and an arc stretched to the
//! site from there has no altitude constraint and dives. Instead of braking, the flight computer
//! burns with the thrust along the local vertical until the sink is arrested, then coasts again
//! under the ignition rules: the vertical burn leaves the horizontal velocity, and so the reach's
//! advance over the coast, as it was.
//!
//! The burn is phase (a) with a [`RaiseSolution`] in force: the attitude command holds x_b on
//! r_hat (psi = xi, turning with the local frame at v_t / r), the main engine on. It ends at the
//! first phase (a) sample whose measured radial velocity is at least `end_v_r_m_s`; one that has
//! not arrested the sink after `max_s` gives the site up.
//!
//! No allocation; constant work.

use crate::error::GncError;
use crate::math::AttitudeCommand;
use crate::measurement::DescentMeasurement;

/// The raise's parameters (`[target.raise_burn]` in a configuration, model §13.4).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RaiseParams {
    /// The longest raise, s (finite, >= 0; 0: no raise, a latest ignition gives the site up;
    /// 60: a sink of 200 m/s is arrested in about 55 s at the paper's thrust, 3.6 m/s^2 up).
    pub max_s: f64,
    /// The raise ends at the first phase (a) sample whose measured radial velocity is at least
    /// this, m/s (finite, >= 0; 0).
    pub end_v_r_m_s: f64,
}

impl Default for RaiseParams {
    /// A raise of at most 60 s, ended once the vehicle no longer sinks.
    fn default() -> Self {
        RaiseParams { max_s: 60.0, end_v_r_m_s: 0.0 }
    }
}

impl RaiseParams {
    /// Reports every parameter out of its bound, naming the field (each finite and >= 0).
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_non_negative(report, "max_s", self.max_s);
        GncError::check_non_negative(report, "end_v_r_m_s", self.end_v_r_m_s);
    }

    /// The first violation [`RaiseParams::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }

    /// Whether a latest ignition can raise (`max_s > 0`).
    pub fn enabled(&self) -> bool {
        self.max_s > 0.0
    }
}

/// The raise in force from a phase (a) sample: the thrust along the local vertical.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RaiseSolution {
    /// The local frame's rate at the sample, v_t / r, rad/s.
    pub xi_rate: f64,
    /// The burn's end as predicted at the sample, s after it: the time to raise v_r to
    /// `end_v_r_m_s` at the net vertical acceleration T/m - g + v_t^2 / r (bounded by what is
    /// left of `max_s`), plus one sample period, since the raise ends at a sample.
    pub t_go: f64,
}

impl RaiseSolution {
    /// The raise from measurement `m` with the thrust acceleration `a_thrust` = T/m and gravity
    /// `g` the flight software assumes, `left_s` of its `max_s` left and samples every `dt` s.
    /// Errors name a value that is not finite or not positive (`a_thrust`, `g`, `dt`).
    pub fn new(
        m: &DescentMeasurement,
        params: &RaiseParams,
        a_thrust: f64,
        g: f64,
        left_s: f64,
        dt: f64,
    ) -> Result<Self, GncError> {
        GncError::positive("a_thrust", a_thrust)?;
        GncError::positive("g", g)?;
        GncError::positive("dt", dt)?;
        let xi_rate = m.v_t / m.r;
        let a_up = a_thrust - g + m.v_t * xi_rate;
        let dv = (params.end_v_r_m_s - m.v_r).max(0.0);
        let burn = if a_up > 0.0 { (dv / a_up).min(left_s) } else { left_s };
        Ok(RaiseSolution { xi_rate, t_go: burn.max(0.0) + dt })
    }

    /// Commanded attitude `tau` seconds after the sample at right ascension `xi_k`: x_b on the
    /// local vertical, psi = xi_k + (v_t / r) tau.
    pub fn attitude_command(&self, xi_k: f64, tau: f64) -> AttitudeCommand {
        AttitudeCommand { psi: xi_k + self.xi_rate * tau, psi_dot: self.xi_rate, psi_ddot: 0.0 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn measurement(v_r: f64) -> DescentMeasurement {
        DescentMeasurement {
            r: 1_737_400.0 + 8_000.0,
            v_r,
            v_t: 1_690.0,
            xi: 0.1,
            psi: 0.1,
            psi_dot: 0.0,
            mass: 1_283.0,
        }
    }

    #[test]
    fn the_raise_points_the_thrust_up_and_predicts_the_arrest() {
        let p = RaiseParams::default();
        let m = measurement(-120.0);
        let (a, g) = (4_000.0 / 1_283.0, 1.6);
        let s = RaiseSolution::new(&m, &p, a, g, p.max_s, 5.0).unwrap();
        let a_up = a - g + 1_690.0 * 1_690.0 / m.r;
        assert!((s.t_go - (120.0 / a_up + 5.0)).abs() < 1e-12, "{s:?}");
        let c = s.attitude_command(m.xi, 2.0);
        assert!((c.psi - (m.xi + 2.0 * 1_690.0 / m.r)).abs() < 1e-15, "{c:?}");
        assert_eq!((c.psi_dot, c.psi_ddot), (1_690.0 / m.r, 0.0));
        // Rising already: only the sample period is left; a burn that cannot arrest the sink is
        // bounded by what is left of max_s.
        assert_eq!(RaiseSolution::new(&measurement(3.0), &p, a, g, p.max_s, 5.0).unwrap().t_go, 5.0);
        let weak = RaiseSolution::new(&m, &p, 0.1, 3.5, 12.0, 5.0).unwrap();
        assert_eq!(weak.t_go, 17.0);
    }

    #[test]
    fn bad_parameters_are_named() {
        for (p, name) in [
            (RaiseParams { max_s: -1.0, ..RaiseParams::default() }, "max_s"),
            (RaiseParams { end_v_r_m_s: f64::INFINITY, ..RaiseParams::default() }, "end_v_r_m_s"),
        ] {
            assert_eq!(p.validate().unwrap_err().name, name);
        }
        assert!(!RaiseParams { max_s: 0.0, ..RaiseParams::default() }.enabled());
        let m = measurement(-10.0);
        let p = RaiseParams::default();
        assert_eq!(RaiseSolution::new(&m, &p, 0.0, 1.6, 60.0, 5.0).unwrap_err().name, "a_thrust");
    }
}
