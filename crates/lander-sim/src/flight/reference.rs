//! Reference solution of phase (a) for a point mass with perfect attitude: the body axis follows
//! the guidance command psi_c(t) exactly, no side jets. It isolates the guidance from the attitude
//! loop and the PWM; the full simulation must stay close to it (model §3.1: about 366 s from the
//! nominal periselenium, ending within 0.1 m of the hover altitude without J2).

use crate::config::Config;
use crate::error::{ConfigError, FailureReason};
use crate::flight::computer::flight_computer;
use crate::model::actuators::{Actuators, Jets};
use crate::model::draws::{RunDraws, Scales};
use crate::model::dynamics::{Model, State};
use crate::model::initial::InitialState;
use crate::model::sensors::Sensors;

/// End of phase (a) for the point mass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointMassEnd {
    /// Duration of phase (a), s.
    pub duration: f64,
    /// Altitude at its end, m.
    pub altitude: f64,
    /// Radial velocity at its end, m/s.
    pub v_r: f64,
    /// Transverse velocity relative to the surface at its end, m/s.
    pub v_t_rel: f64,
    /// Mass at its end, kg.
    pub mass: f64,
    /// Guidance solves.
    pub solves: u32,
}

/// Flies phase (a) from `initial` as a point mass whose thrust points along psi_c(t).
pub fn point_mass_phase_a(
    cfg: &Config,
    initial: InitialState,
) -> Result<Result<PointMassEnd, FailureReason>, ConfigError> {
    cfg.validate()?;
    initial.validate(cfg)?;
    let mut fsw = flight_computer(cfg)?;
    let model = Model::new(cfg);
    let burn = Actuators { main_engine: true, jets: Jets::Off };
    let mut s = State {
        r: initial.r,
        xi: initial.xi,
        v_r: initial.v_r,
        v_t: initial.v_t,
        psi: initial.psi,
        psi_dot: 0.0,
        m: cfg.vehicle.mass,
    };
    // Perfect navigation: the error model is scaled to zero.
    let mut sensors = Sensors::new(
        cfg,
        &RunDraws::with_initial(cfg, 0, 0, Scales { dispersion: 0.0, error: 0.0 }, initial),
    );
    let mut solves = 0;
    let mut k: u64 = 0;
    loop {
        let t_k = k as f64 * cfg.phase_a.dt;
        // The body follows psi_c exactly: no rate is measured (the state's psi_dot stays 0).
        let m = sensors.measure(&s, true);
        let sample = match fsw.phase_a_sample(t_k, &m) {
            Ok(sample) => sample,
            Err(e) => return Ok(Err(FailureReason::Guidance { t: t_k, message: e.to_string() })),
        };
        let active = match sample {
            crate::flight::computer::PhaseASample::Solved(a) => {
                solves += 1;
                a
            }
            crate::flight::computer::PhaseASample::Kept(a) => a,
            // The point mass flies no coast (its flight computer has no landing site).
            crate::flight::computer::PhaseASample::Coast => {
                let message = "a mid-course coast: the point-mass reference flies phase (a) only".to_string();
                return Ok(Err(FailureReason::Guidance { t: t_k, message }));
            }
        };
        let t_end = (t_k + cfg.phase_a.dt).min(active.end_time());
        let span = t_end - t_k;
        let n = ((span / cfg.integrator.max_step) - 1e-9).ceil().max(1.0) as u64;
        let h = span / n as f64;
        let deriv = |t: f64, s: &State| {
            let mut steered = *s;
            steered.psi = fsw.attitude_command(t, &m, false).psi;
            let mut d = model.derivative(t, &steered, burn);
            d.psi = 0.0;
            d.psi_dot = 0.0;
            d
        };
        for i in 0..n {
            let t = t_k + i as f64 * h;
            let k1 = deriv(t, &s);
            let k2 = deriv(t + 0.5 * h, &(s + k1 * (0.5 * h)));
            let k3 = deriv(t + 0.5 * h, &(s + k2 * (0.5 * h)));
            let k4 = deriv(t + h, &(s + k3 * h));
            s = s + (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
            if !s.is_finite() {
                return Ok(Err(FailureReason::NonFinite(t)));
            }
        }
        if t_end >= active.end_time() {
            return Ok(Ok(PointMassEnd {
                duration: t_end,
                altitude: s.r - cfg.moon.radius,
                v_r: s.v_r,
                v_t_rel: s.v_t - cfg.moon.rotation_rate * s.r,
                mass: s.m,
                solves,
            }));
        }
        if t_end >= cfg.integrator.time_limit {
            return Ok(Err(FailureReason::TimeLimit(t_end)));
        }
        k += 1;
    }
}
