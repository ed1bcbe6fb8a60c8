//! Truth dynamics (model §2, paper Eqs. 1-2) and the fixed-step RK4 that integrates them.
//!
//! The model knows nothing of the flight software: it takes the actuator state (main engine on or
//! off, side jets off, in torque mode or in translation mode), asks the actuators
//! ([`crate::model::actuators`]) for the forces, torque and mass flow they produce, and returns
//! derivatives.

use std::ops::{Add, Mul};

use crate::config::Config;
use crate::model::actuators::{ActuatorModel, Actuators, Jets};
use crate::model::error_model::ErrorDraws;

/// Truth state: position (r, xi), velocity (v_r, v_t), attitude (psi, psi'), mass.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Radius, m.
    pub r: f64,
    /// Right ascension, rad.
    pub xi: f64,
    /// Radial velocity, m/s.
    pub v_r: f64,
    /// Transverse (inertial) velocity, m/s.
    pub v_t: f64,
    /// Attitude of x_b, rad, counter-clockwise from c1.
    pub psi: f64,
    /// Attitude rate psi', rad/s.
    pub psi_dot: f64,
    /// Mass, kg.
    pub m: f64,
}

impl Add for State {
    type Output = State;
    fn add(self, o: State) -> State {
        State {
            r: self.r + o.r,
            xi: self.xi + o.xi,
            v_r: self.v_r + o.v_r,
            v_t: self.v_t + o.v_t,
            psi: self.psi + o.psi,
            psi_dot: self.psi_dot + o.psi_dot,
            m: self.m + o.m,
        }
    }
}

impl Mul<f64> for State {
    type Output = State;
    fn mul(self, k: f64) -> State {
        State {
            r: self.r * k,
            xi: self.xi * k,
            v_r: self.v_r * k,
            v_t: self.v_t * k,
            psi: self.psi * k,
            psi_dot: self.psi_dot * k,
            m: self.m * k,
        }
    }
}

impl State {
    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        [self.r, self.xi, self.v_r, self.v_t, self.psi, self.psi_dot, self.m].iter().all(|x| x.is_finite())
    }
}

/// The truth model's constants, taken from a [`Config`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Model {
    /// mu, m^3/s^2.
    pub mu: f64,
    /// R_M, m.
    pub radius: f64,
    /// J2.
    pub j2: f64,
    /// m0, kg.
    pub m0: f64,
    /// I_zz,0, kg m^2.
    pub izz0: f64,
    /// The main engine and the side jets.
    pub actuators: ActuatorModel,
}

impl Model {
    /// The nominal truth model of a configuration.
    pub fn new(cfg: &Config) -> Self {
        Self::with_errors(cfg, &ErrorDraws::default())
    }

    /// The truth model of one run (model §11): the true actuators of its draws and the true
    /// inertia I_zz,0 (1 + b_I).
    pub fn with_errors(cfg: &Config, e: &ErrorDraws) -> Self {
        Self {
            mu: cfg.moon.mu,
            radius: cfg.moon.radius,
            j2: cfg.moon.j2,
            m0: cfg.vehicle.mass,
            izz0: cfg.vehicle.inertia_zz * (1.0 + e.inertia_bias),
            actuators: ActuatorModel::with_errors(cfg, e),
        }
    }

    /// Time derivative of the state (paper Eq. 1 with J2, Eq. 2 with J_z = I_zz,0 m / m0).
    #[inline]
    pub fn derivative(&self, t: f64, s: &State, act: Actuators) -> State {
        let blowdown = self.actuators.blowdown_if_firing(t, act);
        if act.has_force() {
            self.derivative_with::<true>(s, act, blowdown)
        } else {
            self.derivative_with::<false>(s, act, blowdown)
        }
    }

    /// [`Model::derivative`] with the side jets' blow-down factor of the instant given
    /// ([`ActuatorModel::blowdown_if_firing`](crate::model::actuators::ActuatorModel::blowdown_if_firing)).
    #[inline]
    fn derivative_with<const FORCE: bool>(&self, s: &State, act: Actuators, blowdown: f64) -> State {
        let inv_r = 1.0 / s.r;
        let inv_r2 = inv_r * inv_r;
        // The attitude relative to the local vertical only turns forces: without `FORCE` (a
        // coast or a torque couple, [`Actuators::has_force`] false) the loads add no term of it.
        let (sin_d, cos_d) = if FORCE { libm::sincos(s.psi - s.xi) } else { (0.0, 0.0) };
        let loads = self.actuators.loads_with(act, sin_d, cos_d, blowdown);
        let (f_r, f_t, torque) = (loads.f_r, loads.f_t, loads.torque);
        let inv_m = 1.0 / s.m;
        let m_dot = -loads.mass_flow;
        let j = self.izz0 * s.m / self.m0;
        let j_dot = self.izz0 * m_dot / self.m0;
        State {
            r: s.v_r,
            xi: s.v_t * inv_r,
            v_r: -self.mu * inv_r2 + s.v_t * s.v_t * inv_r + f_r * inv_m
                - 1.5 * self.mu * inv_r2 * inv_r2 * self.radius * self.radius * self.j2,
            v_t: -s.v_r * s.v_t * inv_r + f_t * inv_m,
            psi: s.psi_dot,
            psi_dot: (torque - j_dot * s.psi_dot) / j,
            m: m_dot,
        }
    }

    /// One classical RK4 step of length h from (t, s) with the actuators held.
    #[inline]
    pub fn rk4_step(&self, t: f64, s: &State, act: Actuators, h: f64) -> State {
        self.rk4(t, s, act, h).0
    }

    /// [`Model::rk4_step`], with the side jets' blow-down factors at the step's two ends
    /// (both 0 when no jet fires): the blow-down exponential is evaluated once per distinct
    /// time of the step (t, t + h/2, t + h) and only while a jet fires.
    #[inline]
    pub fn rk4(&self, t: f64, s: &State, act: Actuators, h: f64) -> (State, [f64; 2]) {
        let a = &self.actuators;
        let (b0, b_mid, b1) = if act.jets == Jets::Off {
            (0.0, 0.0, 0.0)
        } else {
            (a.blowdown(t), a.blowdown(t + 0.5 * h), a.blowdown(t + h))
        };
        let next = if act.has_force() {
            self.rk4_stages::<true>(s, act, h, [b0, b_mid, b1])
        } else {
            self.rk4_stages::<false>(s, act, h, [b0, b_mid, b1])
        };
        (next, [b0, b1])
    }

    /// The four stages of [`Model::rk4`] with the blow-down factors at t, t + h/2 and t + h.
    #[inline(always)]
    fn rk4_stages<const FORCE: bool>(&self, s: &State, act: Actuators, h: f64, b: [f64; 3]) -> State {
        let k1 = self.derivative_with::<FORCE>(s, act, b[0]);
        let k2 = self.derivative_with::<FORCE>(&(*s + k1 * (0.5 * h)), act, b[1]);
        let k3 = self.derivative_with::<FORCE>(&(*s + k2 * (0.5 * h)), act, b[1]);
        let k4 = self.derivative_with::<FORCE>(&(*s + k3 * h), act, b[2]);
        *s + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0)
    }

    /// Specific mechanical energy with the J2 potential (equatorial plane), J/kg: conserved on
    /// coasting arcs.
    pub fn specific_energy(&self, s: &State) -> f64 {
        0.5 * (s.v_r * s.v_r + s.v_t * s.v_t)
            - self.mu / s.r
            - 0.5 * self.mu * self.radius * self.radius * self.j2 / (s.r * s.r * s.r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> Model {
        Model::new(&Config::default())
    }

    fn start() -> State {
        let cfg = Config::default();
        State {
            r: cfg.moon.radius + 15_000.0,
            xi: 0.0,
            v_r: 0.0,
            v_t: cfg.periselenium_speed(),
            psi: -0.5 * std::f64::consts::PI,
            psi_dot: 0.01,
            m: cfg.vehicle.mass,
        }
    }

    #[test]
    fn energy_and_angular_momentum_are_conserved_on_a_coasting_arc() {
        let m = model();
        let mut s = start();
        let e0 = m.specific_energy(&s);
        let h0 = s.r * s.v_t;
        let mut t = 0.0;
        for _ in 0..6000 {
            s = m.rk4_step(t, &s, Actuators::COAST, 0.5);
            t += 0.5;
        }
        let de = (m.specific_energy(&s) - e0).abs() / e0.abs();
        let dh = (s.r * s.v_t - h0).abs() / h0;
        assert!(de < 1e-11, "relative energy drift {de:e}");
        assert!(dh < 1e-11, "relative angular momentum drift {dh:e}");
        // Coasting: no mass flow, and the body spins at constant rate (J_z' = 0, no torque).
        assert_eq!(s.m, start().m);
        assert!((s.psi_dot - 0.01).abs() < 1e-15);
    }

    #[test]
    fn torque_mode_gives_no_force_and_translation_mode_no_torque() {
        let m = model();
        let s = start();
        let coast = m.derivative(0.0, &s, Actuators::COAST);
        let torque = m.derivative(0.0, &s, Actuators { main_engine: false, jets: Jets::Torque(1) });
        assert_eq!((torque.v_r, torque.v_t), (coast.v_r, coast.v_t));
        let j = m.izz0;
        let jdot = -m.izz0 * 2.0 * 200.0 / m.actuators.c_jet / m.m0;
        assert!((torque.psi_dot - (2.0 * 200.0 - jdot * s.psi_dot) / j).abs() < 1e-12);
        let tr = m.derivative(0.0, &s, Actuators { main_engine: false, jets: Jets::Translation(1) });
        // psi = -90 deg at xi = 0: y_b = +c1 = +r_hat, so +y_b force is radial outward.
        assert!((tr.v_r - coast.v_r - 400.0 / s.m).abs() < 1e-12);
        assert!((tr.v_t - coast.v_t).abs() < 1e-12);
        assert!((tr.psi_dot + jdot * s.psi_dot / j).abs() < 1e-12);
    }

    /// Without a force (a coast, a torque couple) the derivative skips the attitude's sine and
    /// cosine and is the one with them to the bit; the main engine and translating jets have a
    /// force.
    #[test]
    fn a_state_without_force_skips_the_attitude_to_the_bit() {
        let m = model();
        let s = State { psi: 0.3, ..start() };
        for act in [Actuators::COAST, Actuators { main_engine: false, jets: Jets::Torque(-1) }] {
            assert!(!act.has_force());
            let (with, without) =
                (m.derivative_with::<true>(&s, act, 0.8), m.derivative_with::<false>(&s, act, 0.8));
            assert_eq!(format!("{with:?}"), format!("{without:?}"));
            assert_eq!(
                m.derivative(0.0, &s, act),
                m.derivative_with::<true>(&s, act, m.actuators.blowdown_if_firing(0.0, act))
            );
        }
        for act in [
            Actuators { main_engine: true, jets: Jets::Off },
            Actuators { main_engine: false, jets: Jets::Translation(1) },
        ] {
            assert!(act.has_force());
        }
    }

    #[test]
    fn main_engine_thrusts_along_the_body_axis() {
        let m = model();
        let s = start();
        let coast = m.derivative(0.0, &s, Actuators::COAST);
        let burn = m.derivative(0.0, &s, Actuators { main_engine: true, jets: Jets::Off });
        // psi = -90 deg at xi = 0: x_b = -c2 = -t_hat, against the velocity.
        assert!((burn.v_t - coast.v_t + 4730.0 / s.m).abs() < 1e-12);
        assert!((burn.v_r - coast.v_r).abs() < 1e-9);
        assert!((burn.m + 4730.0 / 3000.0).abs() < 1e-15);
    }

    #[test]
    fn blow_down_follows_the_exponential() {
        let m = model();
        assert_eq!(m.actuators.jet_thrust(0.0), 200.0);
        assert!((m.actuators.jet_thrust(7027.0) - 200.0 / std::f64::consts::E).abs() < 1e-12);
    }
}
