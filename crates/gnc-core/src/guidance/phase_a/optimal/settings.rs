//! The optimal law's settings: the `[phase_a.optimal]` section of a configuration (model §12).

use super::solver::METHOD;
use super::tilt::TiltLimit;
use crate::error::GncError;
use crate::numerics::newton;

/// Solver settings of the optimal law: the `[phase_a.optimal]` section of a configuration.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct OptimalSettings {
    /// RK4 steps over [0, t_f] of a solve without a warm start (32).
    pub steps: u32,
    /// RK4 steps over [0, t_f] of a solve from a warm start (16): the flight computer's
    /// re-solve at every sample after the first (model §12: against 64 steps, t_f within 1e-5 s
    /// and the attitude command over the next sample within 1e-5 rad; with the terminal tilt
    /// limit within 1e-4 s and 1e-3 rad).
    pub warm_steps: u32,
    /// Convergence tolerance on the max-abs residual (m and m/s) (1e-6).
    pub tolerance: f64,
    /// Maximum Newton iterations per start (30).
    pub max_iterations: u32,
    /// The flight problem's terminal tilt limit (model §12, "Terminal tilt"): the thrust within
    /// this angle of the local vertical at the hover point, deg (35; 180 or more: no limit).
    pub terminal_tilt_deg: f64,
    /// Rate at which the tilt limit closes towards `terminal_tilt_deg`, deg/s (10).
    pub terminal_tilt_rate_deg_s: f64,
    /// Angular deceleration with which the limit comes to rest at the hover point, deg/s^2 (5).
    pub terminal_tilt_accel_deg_s2: f64,
}

impl Default for OptimalSettings {
    /// 32 RK4 steps, residuals within 1e-6 m and m/s (t_f then within ~1e-7 s), at most 30
    /// Newton iterations per start; the terminal tilt limit 35 deg, closing at 10 deg/s and
    /// coming to rest at 5 deg/s^2 (model §12, "Terminal tilt", gives the reasons).
    fn default() -> Self {
        OptimalSettings {
            steps: 32,
            warm_steps: 16,
            tolerance: 1e-6,
            max_iterations: 30,
            terminal_tilt_deg: 35.0,
            terminal_tilt_rate_deg_s: 10.0,
            terminal_tilt_accel_deg_s2: 5.0,
        }
    }
}

impl OptimalSettings {
    /// Reports every setting out of its bound, naming the field: `steps` and `warm_steps` in
    /// [4, 4096], then the Newton solve's `tolerance > 0` and `max_iterations >= 1` (as every
    /// phase (a) law), `terminal_tilt_deg > 0`, `terminal_tilt_rate_deg_s` and
    /// `terminal_tilt_accel_deg_s2` finite and > 0.
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_count(report, "steps", self.steps, 4..=4096, "in [4, 4096]");
        GncError::check_count(report, "warm_steps", self.warm_steps, 4..=4096, "in [4, 4096]");
        newton::check_settings(report, self.tolerance, self.max_iterations);
        GncError::check_that(
            report,
            self.terminal_tilt_deg > 0.0,
            "terminal_tilt_deg",
            self.terminal_tilt_deg,
            "> 0",
        );
        GncError::check_positive(report, "terminal_tilt_rate_deg_s", self.terminal_tilt_rate_deg_s);
        GncError::check_positive(report, "terminal_tilt_accel_deg_s2", self.terminal_tilt_accel_deg_s2);
    }

    /// The terminal tilt limit of these settings ([`TiltLimit::NONE`] for
    /// `terminal_tilt_deg >= 180`).
    pub fn tilt_limit(&self) -> TiltLimit {
        if self.terminal_tilt_deg >= 180.0 {
            return TiltLimit::NONE;
        }
        TiltLimit {
            final_tilt: self.terminal_tilt_deg.to_radians(),
            rate: self.terminal_tilt_rate_deg_s.to_radians(),
            accel: self.terminal_tilt_accel_deg_s2.to_radians(),
        }
    }

    /// The first violation [`OptimalSettings::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }

    /// The most shootings (integrations of the state and costate equations, with or without the
    /// variational ones, over `steps` RK4 steps) one [`super::OptimalGuidance::solve`] can spend:
    /// `4 * (1 + 40 * max_iterations)` (4 starts; per iteration two line searches of 11 points,
    /// the exact Jacobian between them, 16 Levenberg-Marquardt dampings and the exact Jacobian at
    /// the accepted point).
    pub const fn max_evaluations(&self) -> u64 {
        METHOD.max_evaluations(self.max_iterations)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::GuidanceError;
    use crate::guidance::phase_a::optimal::fixtures::nominal;
    use crate::guidance::phase_a::optimal::{OptimalGuidance, OptimalProblem};

    #[test]
    fn tilt_limit_of_the_settings() {
        let s = OptimalSettings { terminal_tilt_deg: 180.0, ..OptimalSettings::default() };
        assert_eq!(s.tilt_limit(), TiltLimit::NONE);
        assert!(!TiltLimit::NONE.is_active());
        let tl = OptimalSettings::default().tilt_limit();
        // Parabolic for t_go <= rate / accel, then linear at `rate`, continuous in value and slope.
        let tb = tl.rate / tl.accel;
        let (a, da, _) = tl.bound(tb - 1e-9);
        let (b, db, _) = tl.bound(tb + 1e-9);
        assert!((a - b).abs() < 1e-9 && (da - db).abs() < 1e-8, "{a} {b} {da} {db}");
        assert_eq!(tl.bound(0.0).0, tl.final_tilt);
        assert_eq!(tl.bound(-1.0), tl.bound(0.0));
        let s = OptimalSettings { terminal_tilt_rate_deg_s: 0.0, ..OptimalSettings::default() };
        assert_eq!(s.validate().unwrap_err().name, "terminal_tilt_rate_deg_s");
        let s = OptimalSettings { terminal_tilt_deg: f64::NAN, ..OptimalSettings::default() };
        assert_eq!(s.validate().unwrap_err().name, "terminal_tilt_deg");
        let s = OptimalSettings { terminal_tilt_accel_deg_s2: -1.0, ..OptimalSettings::default() };
        assert_eq!(s.validate().unwrap_err().name, "terminal_tilt_accel_deg_s2");
        let p = OptimalProblem { tilt_limit: TiltLimit { accel: f64::NAN, ..tl }, ..nominal() };
        let e = OptimalGuidance::default().solve(&p, None).unwrap_err();
        assert!(matches!(e, GuidanceError::InvalidInput(GncError { name: "tilt_limit.accel", .. })));
    }

    #[test]
    fn settings_errors_name_the_field() {
        let s = OptimalSettings { steps: 2, ..OptimalSettings::default() };
        assert_eq!(s.validate().unwrap_err().name, "steps");
        let s = OptimalSettings { tolerance: f64::NAN, ..OptimalSettings::default() };
        assert_eq!(s.validate().unwrap_err().name, "tolerance");
        let s = OptimalSettings { max_iterations: 0, ..OptimalSettings::default() };
        assert_eq!(s.validate().unwrap_err().name, "max_iterations");
        let p = OptimalProblem { m0: f64::NAN, ..nominal() };
        let e = OptimalGuidance::default().solve(&p, None).unwrap_err();
        assert!(matches!(e, GuidanceError::InvalidInput(GncError { name: "m0", .. })));
    }
}
