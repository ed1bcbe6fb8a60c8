//! Phase (a): locally-flat near-optimal (minimum-time) guidance, paper Eqs. 3-20.
//!
//! API CONTRACT (bodies to be implemented): see SPEC 3.1.

use crate::error::{GncError, GuidanceError};
use crate::math::AttitudeCommand;

/// One guidance problem in the locally-flat frame of sample k (paper Eqs. 3-5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatProblem {
    /// x at t_k (= r_k), m.
    pub x0: f64,
    /// v_x at t_k (= v_r,k), m/s.
    pub vx0: f64,
    /// v_y at t_k (= v_t,k), m/s.
    pub vy0: f64,
    /// Constant gravity g = mu / r_k^2, m/s^2 (>= 0).
    pub g: f64,
    /// Constant thrust acceleration (Eq. 20), m/s^2 (> 0).
    pub a: f64,
    /// Target x_f = R_M + H_int, m.
    pub x_f: f64,
    /// Target v_y,f = omega_M R_M, m/s (v_x,f = 0).
    pub vy_f: f64,
}

/// Flat state (x, v_x, v_y) at some time after t_k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatState {
    /// x, m.
    pub x: f64,
    /// v_x, m/s.
    pub vx: f64,
    /// v_y, m/s.
    pub vy: f64,
}

/// Unknowns of the three equations: (L1, L3, t_go).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatGuess {
    /// L1 = lambda_1,0 / lambda_4,0.
    pub lambda1: f64,
    /// L3 = lambda_3,0 / lambda_4,0.
    pub lambda3: f64,
    /// Time to go, s.
    pub t_go: f64,
}

/// Solver settings.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatSolverSettings {
    /// theta_0^(G) of Eq. 19, rad (default pi).
    pub theta0_guess: f64,
    /// theta_f^(G) of Eq. 19, rad (default 120 deg).
    pub thetaf_guess: f64,
    /// Convergence tolerance on the max-abs residual (m and m/s).
    pub tolerance: f64,
    /// Maximum Newton iterations.
    pub max_iterations: u32,
}

/// A converged solution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatSolution {
    /// L1.
    pub lambda1: f64,
    /// L3.
    pub lambda3: f64,
    /// Time to go from t_k, s.
    pub t_go: f64,
    /// Newton iterations used.
    pub iterations: u32,
    /// Final max-abs residual (m and m/s).
    pub residual: f64,
}

/// The phase (a) guidance: solver settings plus `solve`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatGuidance {
    /// Settings.
    pub settings: FlatSolverSettings,
}

/// Mean thrust acceleration over one guidance interval (paper Eq. 20).
pub fn mean_thrust_acceleration(thrust: f64, mass: f64, exhaust_velocity: f64, dt: f64) -> Result<f64, GncError> {
    let _ = (thrust, mass, exhaust_velocity, dt);
    unimplemented!()
}

impl FlatProblem {
    /// Validated constructor.
    pub fn new(x0: f64, vx0: f64, vy0: f64, g: f64, a: f64, x_f: f64, vy_f: f64) -> Result<Self, GncError> {
        let _ = (x0, vx0, vy0, g, a, x_f, vy_f);
        unimplemented!()
    }
    /// Closed-form state at time t (Eqs. 16-18).
    pub fn state(&self, lambda1: f64, lambda3: f64, t: f64) -> FlatState {
        let _ = (lambda1, lambda3, t);
        unimplemented!()
    }
}

impl FlatGuidance {
    /// Solves from `guess` (warm start) or the paper's guess (Eq. 19) when `None`.
    pub fn solve(&self, problem: &FlatProblem, guess: Option<FlatGuess>) -> Result<FlatSolution, GuidanceError> {
        let _ = (problem, guess);
        unimplemented!()
    }
}

impl FlatSolution {
    /// Warm start for a sample `elapsed` seconds later.
    pub fn shifted(&self, elapsed: f64) -> FlatGuess {
        let _ = elapsed;
        unimplemented!()
    }
    /// theta(t) at time t after t_k.
    pub fn theta(&self, t: f64) -> f64 {
        let _ = t;
        unimplemented!()
    }
    /// Commanded attitude psi_c = xi_k + pi/2 - theta(t) and derivatives.
    pub fn attitude_command(&self, xi_k: f64, t: f64) -> AttitudeCommand {
        let _ = (xi_k, t);
        unimplemented!()
    }
}
