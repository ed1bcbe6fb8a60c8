//! Adaptive attitude tracking (paper Eqs. 21-24, model §4).
//!
//! The plant is `J_z psi'' + J_z' psi' = M_z` (paper Eq. 2) with J_z and J_z' unknown. With
//! `e = psi - psi_c` (wrapped to (-pi, pi]) the controller commands (Eq. 21)
//!
//! ```text
//! z   = psi_c'' - beta1 e' - beta0 e
//! M_c = Jh z + Jdh psi'
//! ```
//!
//! and adapts the estimates by (Eq. 22)
//!
//! ```text
//! d/dt [Jh, Jdh]^T = -gamma [[0, z], [0, psi']] P [e, e']^T
//!                  = -gamma [z, psi']^T (P21 e + P22 e')
//! ```
//!
//! where P is the symmetric positive definite solution of the Lyapunov equation
//! `P A + A^T P = -I` with `A = [[0, 1], [-beta0, -beta1]]` (Eq. 23), computed here by
//! [`lyapunov_p`]. With exact estimates and `M_z = M_c` the error obeys
//! `e'' + beta1 e' + beta0 e = 0` (Eq. 24).

use nalgebra::{Matrix3, Vector3};

use crate::error::GncError;
use crate::numerics::math::{AttitudeCommand, wrap_pi};

/// The attitude controller as configured: the `[control]` section of a configuration. The
/// flight computer turns it into [`AdaptiveGains`] and the initial estimates.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct ControlParams {
    /// Damping ratio zeta of the error dynamics (0.7): beta1 = 2 zeta omega_n.
    pub damping: f64,
    /// Natural frequency omega_n of the error dynamics, 1/s (4): beta0 = omega_n^2.
    pub natural_frequency: f64,
    /// Adaptation gain gamma (100).
    pub gamma: f64,
    /// Initial estimate of J_z as a fraction of the vehicle's nominal I_zz,0 (1).
    pub inertia_estimate_factor: f64,
    /// Initial estimate of J_z', kg m^2/s (0).
    pub inertia_rate_estimate: f64,
    /// Anti-windup (this project's addition): skip the adaptation update in a control cycle whose
    /// torque command saturates the side jets (|M_c| >= M_max), where the law's premise
    /// M_z = M_c fails. `false` gives the paper's law.
    pub freeze_adaptation_when_saturated: bool,
    /// Projection of the J_z estimate (this project's addition; 0 is the paper's unbounded law):
    /// before each cycle the estimate is kept at or above this fraction of the flight software's
    /// mass-scaled nominal inertia I_zz,0 m / m_0 (its mass estimate m, the vehicle's initial
    /// mass m_0). 0: no lower bound.
    pub inertia_estimate_min: f64,
    /// Upper bound of the projection, the same fraction (0: no upper bound). Eq. 22 moves the
    /// estimate little over a descent (no persistent excitation) while J_z falls with the mass,
    /// so at touchdown the estimate stays near I_zz,0, about twice J_z; a vehicle whose inertia
    /// is also well below nominal then sees a loop gain of 3-4 and a limit cycle of the jets.
    pub inertia_estimate_max: f64,
}

impl ControlParams {
    /// The paper's law: zeta = 0.7, omega_n = 4 1/s, gamma = 100, estimates starting at the
    /// nominal I_zz,0 and 0, no anti-windup.
    pub const fn paper_rules() -> Self {
        ControlParams {
            damping: 0.7,
            natural_frequency: 4.0,
            gamma: 100.0,
            inertia_estimate_factor: 1.0,
            inertia_rate_estimate: 0.0,
            freeze_adaptation_when_saturated: false,
            inertia_estimate_min: 0.0,
            inertia_estimate_max: 0.0,
        }
    }

    /// The projection interval [lo, hi] of the J_z estimate for a mass-scaled nominal inertia
    /// `j_nominal` (kg m^2): the configured fractions of it, 0 and infinity where unbounded.
    pub fn inertia_bounds(&self, j_nominal: f64) -> (f64, f64) {
        let lo = if self.inertia_estimate_min > 0.0 { self.inertia_estimate_min * j_nominal } else { 0.0 };
        let hi = if self.inertia_estimate_max > 0.0 {
            self.inertia_estimate_max * j_nominal
        } else {
            f64::INFINITY
        };
        (lo, hi)
    }

    /// Whether the J_z estimate is projected (either bound set).
    pub fn projects_inertia(&self) -> bool {
        self.inertia_estimate_min > 0.0 || self.inertia_estimate_max > 0.0
    }

    /// The gains of Eq. 24 ([`AdaptiveGains::from_damping`]).
    pub fn gains(&self) -> Result<AdaptiveGains, GncError> {
        AdaptiveGains::from_damping(self.damping, self.natural_frequency, self.gamma)
    }

    /// Reports every parameter out of its bound, naming the field: `damping` in [1e-6, 1e6],
    /// `natural_frequency > 0`, `gamma >= 0`, `inertia_estimate_factor > 0`,
    /// `inertia_rate_estimate` finite, `inertia_estimate_min` and `inertia_estimate_max >= 0`,
    /// and `inertia_estimate_min <= inertia_estimate_max` when both are set.
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_finite(report, "damping", self.damping);
        GncError::check_that(
            report,
            !self.damping.is_finite() || (1e-6..=1e6).contains(&self.damping),
            "damping",
            self.damping,
            "in [1e-6, 1e6]",
        );
        GncError::check_positive(report, "natural_frequency", self.natural_frequency);
        GncError::check_non_negative(report, "gamma", self.gamma);
        GncError::check_positive(report, "inertia_estimate_factor", self.inertia_estimate_factor);
        GncError::check_finite(report, "inertia_rate_estimate", self.inertia_rate_estimate);
        GncError::check_non_negative(report, "inertia_estimate_min", self.inertia_estimate_min);
        GncError::check_non_negative(report, "inertia_estimate_max", self.inertia_estimate_max);
        GncError::check_that(
            report,
            self.inertia_estimate_max == 0.0 || self.inertia_estimate_min <= self.inertia_estimate_max,
            "inertia_estimate_min",
            self.inertia_estimate_min,
            "<= inertia_estimate_max",
        );
    }

    /// The first violation [`ControlParams::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }
}

impl Default for ControlParams {
    /// This project's controller: the paper's law with anti-windup (docs/results.md,
    /// "Departures from the paper").
    fn default() -> Self {
        Self { freeze_adaptation_when_saturated: true, ..Self::paper_rules() }
    }
}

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

impl Default for AdaptiveGains {
    fn default() -> Self {
        Self::paper()
    }
}

impl AdaptiveGains {
    /// The paper's gains (Sect. 4): zeta = 0.7, omega_n = 4 1/s, so beta0 = 16, beta1 = 5.6;
    /// gamma = 100.
    pub const fn paper() -> Self {
        AdaptiveGains { beta0: 16.0, beta1: 5.6, gamma: 100.0 }
    }

    /// Gains from the damping ratio and natural frequency of Eq. 24: beta1 = 2 zeta omega_n,
    /// beta0 = omega_n^2. Errors name `zeta`, `omega_n` or `gamma`.
    pub fn from_damping(zeta: f64, omega_n: f64, gamma: f64) -> Result<Self, GncError> {
        GncError::positive("zeta", zeta)?;
        GncError::positive("omega_n", omega_n)?;
        let gains = AdaptiveGains { beta0: omega_n * omega_n, beta1: 2.0 * zeta * omega_n, gamma };
        gains.validate()?;
        Ok(gains)
    }

    /// beta0 > 0 and beta1 > 0 (the paper's requirement), gamma >= 0, all finite; the error names
    /// the field.
    ///
    /// The paper asks gamma > 0; gamma = 0 is accepted here as the non-adaptive limit (the
    /// estimates stay at their initial values), which is what the tests use as a baseline.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::positive("beta0", self.beta0)?;
        GncError::positive("beta1", self.beta1)?;
        GncError::non_negative("gamma", self.gamma)?;
        Ok(())
    }
}

/// The symmetric positive definite P of `P A + A^T P = -I`, `A = [[0, 1], [-beta0, -beta1]]`
/// (paper Eq. 23), as `[[p11, p12], [p12, p22]]`.
///
/// The three unknowns (p11, p12, p22) satisfy the linear system
///
/// ```text
/// (1,1):          -2 beta0 p12            = -1
/// (1,2): p11 -   beta1 p12 - beta0 p22    =  0
/// (2,2):           2 p12   - 2 beta1 p22  = -1
/// ```
///
/// solved by LU decomposition. For beta0, beta1 > 0 A is Hurwitz and P is positive definite;
/// the result is checked anyway. Errors name `beta0` or `beta1`.
pub fn lyapunov_p(beta0: f64, beta1: f64) -> Result<[[f64; 2]; 2], GncError> {
    GncError::positive("beta0", beta0)?;
    GncError::positive("beta1", beta1)?;
    #[rustfmt::skip]
    let m = Matrix3::new(
        0.0, -2.0 * beta0, 0.0,
        1.0, -beta1, -beta0,
        0.0, 2.0, -2.0 * beta1,
    );
    let rhs = Vector3::new(-1.0, 0.0, -1.0);
    let sol = m.lu().solve(&rhs).ok_or(GncError {
        name: "beta0",
        value: beta0,
        bound: "such that the Lyapunov system is regular",
    })?;
    let (p11, p12, p22) = (sol[0], sol[1], sol[2]);
    let det = p11 * p22 - p12 * p12;
    if !(p11.is_finite() && p12.is_finite() && p22.is_finite() && p11 > 0.0 && det > 0.0) {
        return Err(GncError { name: "beta1", value: beta1, bound: "such that P is positive definite" });
    }
    Ok([[p11, p12], [p12, p22]])
}

/// The controller with its own state: the estimates of J_z and J_z'.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveAttitude {
    gains: AdaptiveGains,
    p: [[f64; 2]; 2],
    j_hat: f64,
    jdot_hat: f64,
}

/// Tracking errors and the auxiliary signal of Eq. 21.
#[derive(Debug, Clone, Copy)]
struct Errors {
    e: f64,
    e_dot: f64,
    z: f64,
}

impl AdaptiveAttitude {
    /// New controller with initial estimates `j_hat0` (> 0, finite, kg m^2) and `jdot_hat0`
    /// (finite, kg m^2/s); validates the gains and computes P from them ([`lyapunov_p`]).
    /// Model §9 starts from Jh = I_zz,0, Jdh = 0.
    pub fn new(gains: AdaptiveGains, j_hat0: f64, jdot_hat0: f64) -> Result<Self, GncError> {
        gains.validate()?;
        GncError::positive("j_hat0", j_hat0)?;
        GncError::finite("jdot_hat0", jdot_hat0)?;
        let p = lyapunov_p(gains.beta0, gains.beta1)?;
        Ok(AdaptiveAttitude { gains, p, j_hat: j_hat0, jdot_hat: jdot_hat0 })
    }

    /// One controller sample (model §9: at the PWM rate, 0.1 s): the torque M_c of Eq. 21 with the
    /// current estimates, then a forward-Euler step of the adaptation law Eq. 22 over `dt`.
    ///
    /// The caller is expected to pass finite measurements and `dt >= 0`; otherwise this returns
    /// 0 torque and leaves the estimates unchanged (never a NaN, never a panic). Use
    /// [`AdaptiveAttitude::try_step`] to see such input as an error.
    ///
    /// Worst case: constant work, no loop (one `fmod` to wrap the error).
    pub fn step(&mut self, psi: f64, psi_dot: f64, cmd: &AttitudeCommand, dt: f64) -> f64 {
        self.try_step(psi, psi_dot, cmd, dt).unwrap_or(0.0)
    }

    /// As [`AdaptiveAttitude::step`], but non-finite input (or negative `dt`) is an error naming
    /// it (`psi`, `psi_dot`, `cmd.psi`, `cmd.psi_dot`, `cmd.psi_ddot`, `dt`), with the estimates
    /// unchanged.
    ///
    /// Worst case: constant work, no loop (one `fmod`).
    pub fn try_step(
        &mut self,
        psi: f64,
        psi_dot: f64,
        cmd: &AttitudeCommand,
        dt: f64,
    ) -> Result<f64, GncError> {
        Self::check_inputs(psi, psi_dot, cmd)?;
        GncError::non_negative("dt", dt)?;
        let err = self.errors(psi, psi_dot, cmd);
        let torque = self.torque_from(&err, psi_dot);
        let (dj, djdot) = self.rates_from(&err, psi_dot);
        let (j_new, jdot_new) = (self.j_hat + dj * dt, self.jdot_hat + djdot * dt);
        // Guard against overflow with absurd (but finite) input: keep the old estimates.
        if torque.is_finite() && j_new.is_finite() && jdot_new.is_finite() {
            self.j_hat = j_new;
            self.jdot_hat = jdot_new;
            Ok(torque)
        } else {
            Err(GncError { name: "psi_dot", value: psi_dot, bound: "small enough for a finite torque" })
        }
    }

    /// As [`AdaptiveAttitude::step`] with anti-windup: the adaptation law (Eq. 22) assumes the
    /// applied torque equals the command, M_z = M_c; when |M_c| >= `torque_limit` (the actuator
    /// saturates, e.g. M_max of the PWM) that premise fails and the update would integrate the
    /// saturation error into the estimates, so it is skipped for this sample. The torque command
    /// is returned either way; `f64::INFINITY` gives the plain law.
    ///
    /// Worst case: constant work, no loop (two `fmod`: the torque, then the adaptation).
    pub fn step_with_limit(
        &mut self,
        psi: f64,
        psi_dot: f64,
        cmd: &AttitudeCommand,
        dt: f64,
        torque_limit: f64,
    ) -> f64 {
        let torque = self.torque(psi, psi_dot, cmd);
        if libm::fabs(torque) < torque_limit {
            self.adapt(psi, psi_dot, cmd, dt);
        }
        torque
    }

    /// Commanded torque M_c = Jh z + Jdh psi' (Eq. 21) with the current estimates, N m. No state
    /// change. Non-finite input gives 0.
    pub fn torque(&self, psi: f64, psi_dot: f64, cmd: &AttitudeCommand) -> f64 {
        if Self::check_inputs(psi, psi_dot, cmd).is_err() {
            return 0.0;
        }
        let m = self.torque_from(&self.errors(psi, psi_dot, cmd), psi_dot);
        if m.is_finite() { m } else { 0.0 }
    }

    /// Time derivatives (Jh', Jdh') of the estimates by Eq. 22 at this state, without changing
    /// them (for a caller that integrates the adaptation itself). Non-finite input gives (0, 0).
    pub fn estimate_rates(&self, psi: f64, psi_dot: f64, cmd: &AttitudeCommand) -> (f64, f64) {
        if Self::check_inputs(psi, psi_dot, cmd).is_err() {
            return (0.0, 0.0);
        }
        let (a, b) = self.rates_from(&self.errors(psi, psi_dot, cmd), psi_dot);
        if a.is_finite() && b.is_finite() { (a, b) } else { (0.0, 0.0) }
    }

    /// Forward-Euler step of the adaptation law Eq. 22 over `dt` only (no torque). Non-finite
    /// input or negative `dt` leaves the estimates unchanged.
    pub fn adapt(&mut self, psi: f64, psi_dot: f64, cmd: &AttitudeCommand, dt: f64) {
        if !(dt.is_finite() && dt >= 0.0) {
            return;
        }
        let (dj, djdot) = self.estimate_rates(psi, psi_dot, cmd);
        let (j_new, jdot_new) = (self.j_hat + dj * dt, self.jdot_hat + djdot * dt);
        if j_new.is_finite() && jdot_new.is_finite() {
            self.j_hat = j_new;
            self.jdot_hat = jdot_new;
        }
    }

    /// Projection of the J_z estimate onto [`lo`, `hi`] (robust adaptive control's parameter
    /// projection, discrete form: the estimate leaves the interval only through Eq. 22 and is
    /// put back on its boundary). Bounds that are not ordered leave the estimate unchanged.
    pub fn project_inertia(&mut self, lo: f64, hi: f64) {
        if lo <= hi {
            self.j_hat = self.j_hat.clamp(lo, hi);
        }
    }

    /// (Jh, Jdh).
    pub fn estimates(&self) -> (f64, f64) {
        (self.j_hat, self.jdot_hat)
    }

    /// Overwrites the estimates (e.g. to restore a saved state, or for a caller that integrates
    /// Eq. 22 in continuous time with [`AdaptiveAttitude::estimate_rates`]). Both must be
    /// finite; unlike [`AdaptiveAttitude::new`], `j_hat <= 0` is accepted, since the adaptation
    /// law itself does not keep Jh positive. Errors name `j_hat` or `jdot_hat`.
    pub fn set_estimates(&mut self, j_hat: f64, jdot_hat: f64) -> Result<(), GncError> {
        GncError::finite("j_hat", j_hat)?;
        GncError::finite("jdot_hat", jdot_hat)?;
        self.j_hat = j_hat;
        self.jdot_hat = jdot_hat;
        Ok(())
    }

    /// The Lyapunov matrix P of Eq. 23, `[[p11, p12], [p12, p22]]`.
    pub fn p(&self) -> [[f64; 2]; 2] {
        self.p
    }

    /// The gains.
    pub fn gains(&self) -> AdaptiveGains {
        self.gains
    }

    fn check_inputs(psi: f64, psi_dot: f64, cmd: &AttitudeCommand) -> Result<(), GncError> {
        GncError::finite("psi", psi)?;
        GncError::finite("psi_dot", psi_dot)?;
        GncError::finite("cmd.psi", cmd.psi)?;
        GncError::finite("cmd.psi_dot", cmd.psi_dot)?;
        GncError::finite("cmd.psi_ddot", cmd.psi_ddot)?;
        Ok(())
    }

    fn errors(&self, psi: f64, psi_dot: f64, cmd: &AttitudeCommand) -> Errors {
        let e = wrap_pi(psi - cmd.psi);
        let e_dot = psi_dot - cmd.psi_dot;
        let z = cmd.psi_ddot - self.gains.beta1 * e_dot - self.gains.beta0 * e;
        Errors { e, e_dot, z }
    }

    fn torque_from(&self, err: &Errors, psi_dot: f64) -> f64 {
        self.j_hat * err.z + self.jdot_hat * psi_dot
    }

    fn rates_from(&self, err: &Errors, psi_dot: f64) -> (f64, f64) {
        // Second row of P times [e, e']: B^T P x with B = [0, 1]^T.
        let s = self.p[1][0] * err.e + self.p[1][1] * err.e_dot;
        let g = self.gains.gamma;
        (-g * err.z * s, -g * psi_dot * s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_p_matches_closed_form() {
        let p = lyapunov_p(16.0, 5.6).unwrap();
        let p12 = 1.0 / 32.0;
        let p22 = (1.0 / 16.0 + 1.0) / (2.0 * 5.6);
        let p11 = 5.6 * p12 + 16.0 * p22;
        assert!(libm::fabs(p[0][1] - p12) < 1e-14);
        assert!(libm::fabs(p[1][0] - p12) < 1e-14);
        assert!(libm::fabs(p[1][1] - p22) < 1e-14);
        assert!(libm::fabs(p[0][0] - p11) < 1e-13);
    }
}
