//! Phase (b): predictive bang-off-bang guidance (paper Sect. 3.2, SPEC 3.2 steps 1-6).
//!
//! API CONTRACT (bodies to be implemented).

use crate::error::GncError;

/// Thresholds and options of the bang-off-bang scheme (SPEC 3.2, 9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BangOffBangParams {
    /// Sampling interval dt_b, s (0.2).
    pub dt: f64,
    /// v_r,th, m/s (-1).
    pub v_r_threshold: f64,
    /// R11 below which attitude has priority (0.9).
    pub r11_attitude: f64,
    /// R11 above which the body counts as vertical (0.999).
    pub r11_vertical: f64,
    /// |v_t,R| tolerance, m/s (0.1).
    pub v_t_rel_tolerance: f64,
    /// Rate gate of step 5(a), rad/s (2 deg/s); `None` disables it.
    pub rate_gate: Option<f64>,
    /// eta_M with the surface-relative velocity (true) or the inertial one (false).
    pub surface_relative_eta: bool,
}

/// Vehicle and body constants the predictions use.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BangOffBang {
    /// Scheme parameters.
    pub params: BangOffBangParams,
    /// Main-engine thrust, N.
    pub thrust: f64,
    /// mu, m^3/s^2.
    pub mu: f64,
    /// Surface radius R_M, m.
    pub surface_radius: f64,
    /// Altitude of the centre of mass at touchdown, m (0.95).
    pub touchdown_altitude: f64,
    /// Lunar rotation rate, rad/s.
    pub omega_moon: f64,
}

/// What the flight software measures at t_k.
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

/// Which rule of step 5 allocated the side jets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JetRule {
    /// 5(a) by R11 < r11_attitude or |v_t,R| < tol.
    Rule5a,
    /// 5(a) by the rate gate.
    Rule5aRateGate,
    /// 5(b).
    Rule5b,
    /// 5(c).
    Rule5c,
    /// 5(d).
    Rule5d,
    /// None of 5(a)-(d) holds (only at exact threshold equalities): attitude.
    Fallback,
}

/// Which rule of step 6 decided the main engine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MainEngineRule {
    /// 6(a): off.
    Rule6a,
    /// 6(b): on.
    Rule6b,
    /// 6(c): on.
    Rule6c,
    /// 6(d): off.
    Rule6d,
}

/// Side-jet allocation over [t_k, t_k+1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JetAllocation {
    /// Jets follow the attitude controller through PWM for the whole interval.
    Attitude,
    /// Translation: a pair fires continuously, force 2 F_SJ along `direction` * y_b (+1 or -1).
    Translation {
        /// +1: force along +y_b, -1: along -y_b.
        direction: f64,
    },
    /// 5(c): attitude for the first `attitude_fraction` of the interval, then translation.
    Split {
        /// Fraction of dt for attitude, in [0, 1].
        attitude_fraction: f64,
        /// Translation direction as in `Translation`.
        direction: f64,
    },
    /// Jets off.
    Off,
}

/// Output of one bang-off-bang step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BangOffBangCommand {
    /// Main engine on over [t_k, t_k+1].
    pub main_engine_on: bool,
    /// Rule of step 6 that fired.
    pub main_rule: MainEngineRule,
    /// Side-jet allocation.
    pub jets: JetAllocation,
    /// Rule of step 5 that fired.
    pub jet_rule: JetRule,
    /// Step 1: expected v_r at t_k+1.
    pub v_e1: f64,
    /// Step 2: expected v_r at touchdown (may be +infinity).
    pub v_ef: f64,
    /// Step 3: R11.
    pub r11: f64,
    /// Step 4: eta_M.
    pub eta_m: f64,
}

impl BangOffBang {
    /// Steps 1-6 for the measured state and the previous engine command.
    pub fn command(&self, m: &DescentMeasurement, engine_was_on: bool) -> Result<BangOffBangCommand, GncError> {
        let _ = (m, engine_was_on);
        unimplemented!()
    }
}
