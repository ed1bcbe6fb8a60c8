//! What the optimal law solves (model §12): the problem, its unknowns, and the first guess
//! from the flat law.

use super::tilt::TiltLimit;
use crate::error::GncError;
use crate::guidance::phase_a::flat::{FlatGuess, FlatGuidance, FlatProblem, mean_thrust_acceleration};

/// One minimum-time problem (model §12): the initial state, the vehicle and the Moon as the
/// solver models them, and the hover target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalProblem {
    /// r(0), m.
    pub r0: f64,
    /// v_r(0), m/s.
    pub v_r0: f64,
    /// v_t(0) (inertial), m/s.
    pub v_t0: f64,
    /// m(0), kg.
    pub m0: f64,
    /// mu, m^3/s^2.
    pub mu: f64,
    /// R_M, m (the J2 term).
    pub radius: f64,
    /// J2.
    pub j2: f64,
    /// Thrust T, N.
    pub thrust: f64,
    /// Exhaust velocity c_M, m/s (m' = -T / c_M).
    pub exhaust_velocity: f64,
    /// Target radius R_M + H_int, m.
    pub r_f: f64,
    /// Target transverse velocity omega_M R_M, m/s (v_r,f = 0).
    pub v_t_f: f64,
    /// The terminal tilt limit ([`TiltLimit::NONE`]: the minimum-time problem of model §12).
    pub tilt_limit: TiltLimit,
}

/// The unknowns of the shooting: lambda_v(0) = (cos angle, sin angle) in (r_hat, t_hat),
/// lambda_r(0) (for |lambda_v(0)| = 1), and t_f.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OptimalGuess {
    /// Direction angle of lambda_v(0) from r_hat towards t_hat, rad.
    pub angle: f64,
    /// lambda_r(0), 1/s.
    pub lambda_r0: f64,
    /// Time to go t_f, s.
    pub t_f: f64,
}

impl OptimalProblem {
    /// Checks the fields, naming the first bad one: `r0`, `m0`, `mu`, `radius`, `thrust`,
    /// `exhaust_velocity`, `r_f` finite and > 0; `v_r0`, `v_t0`, `j2`, `v_t_f` finite.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::positive("r0", self.r0)?;
        GncError::finite("v_r0", self.v_r0)?;
        GncError::finite("v_t0", self.v_t0)?;
        GncError::positive("m0", self.m0)?;
        GncError::positive("mu", self.mu)?;
        GncError::positive("radius", self.radius)?;
        GncError::finite("j2", self.j2)?;
        GncError::positive("thrust", self.thrust)?;
        GncError::positive("exhaust_velocity", self.exhaust_velocity)?;
        GncError::positive("r_f", self.r_f)?;
        GncError::finite("v_t_f", self.v_t_f)?;
        self.tilt_limit.validate()?;
        Ok(())
    }

    /// The time at which the mass would reach zero, m0 c_M / T, s: no extremal can be longer.
    pub fn burnout_time(&self) -> f64 {
        self.m0 * self.exhaust_velocity / self.thrust
    }

    /// The flat problem (model §3.1) of the same start: g = mu / r0^2 and the mean thrust
    /// acceleration (Eq. 20) over a burn of `burn` seconds.
    fn flat_problem(&self, burn: f64) -> Option<FlatProblem> {
        let a = mean_thrust_acceleration(self.thrust, self.m0, self.exhaust_velocity, burn).ok()?;
        FlatProblem::new(
            self.r0,
            self.v_r0,
            self.v_t0,
            self.mu / (self.r0 * self.r0),
            a,
            self.r_f,
            self.v_t_f,
        )
        .ok()
    }

    /// First guess from the flat solution of the same start ([`OptimalGuess::from_flat`]): the
    /// flat law solved twice, with the thrust acceleration of Eq. 20 averaged first over a
    /// 5 s interval, then over that solution's t_go (the mass burnt over the whole transfer).
    pub fn flat_guess(&self) -> Option<OptimalGuess> {
        let flat = FlatGuidance::default();
        let first = flat.solve(&self.flat_problem(5.0)?, None).ok()?;
        // Averaging over the whole t_go overshoots (the flat t_go with the initial acceleration
        // is the longest); 0.7 t_go is near the optimum's t_f for the paper's vehicle.
        let burn = (0.7 * first.t_go).min(0.9 * self.burnout_time());
        let second = self
            .flat_problem(burn)
            .and_then(|p| flat.solve(&p, Some(first.guess())).ok())
            .map(|s| s.guess())
            .unwrap_or(first.guess());
        let g = OptimalGuess::from_flat(&second);
        g.validate().ok().map(|_| g)
    }
}

impl OptimalGuess {
    /// The flat solution as a guess (model §12): lambda_v(0) along (L3, 1), lambda_r(0) =
    /// L1 / |(L3, 1)|, t_f = t_go.
    pub fn from_flat(g: &FlatGuess) -> Self {
        let n = libm::hypot(g.lambda3, 1.0);
        OptimalGuess { angle: libm::atan2(1.0, g.lambda3), lambda_r0: g.lambda1 / n, t_f: g.t_go }
    }

    /// Checks the guess; errors name `guess.angle`, `guess.lambda_r0` (finite) and
    /// `guess.t_f` (finite and > 0).
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::finite("guess.angle", self.angle)?;
        GncError::finite("guess.lambda_r0", self.lambda_r0)?;
        GncError::positive("guess.t_f", self.t_f)?;
        Ok(())
    }
}
