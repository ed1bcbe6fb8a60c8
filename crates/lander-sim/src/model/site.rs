//! The landing site on the rotating Moon, the miss (model §13), and the sites a start can reach
//! (model §13), on the truth side.
//!
//! The site is a point of the surface: `s_site` downrange of the start's ground point at t = 0,
//! so its inertial central angle is xi_site(t) = s_site / R_M + omega_M t. The miss of a point
//! at right ascension xi at time t is the signed surface distance R_M (xi - xi_site(t)),
//! positive beyond the site.
//!
//! The reach of a start after a coast of t_c seconds is where the true minimum-time braking arc
//! (model §12, [`gnc_core::guidance::phase_a::optimal`]) from the coasted state ends, in surface coordinates: the
//! site a vehicle igniting at t_c reaches at no extra cost. The window of a start is the reach
//! between no coast and the coast limit.

use gnc_core::{OptimalGuidance, OptimalProblem, OptimalSettings, TiltLimit};

use crate::config::Config;
use crate::model::actuators::{Actuators, Jets};
use crate::model::dynamics::{Model, State};
use crate::model::initial::InitialState;

/// The site of a configuration, fixed on the rotating Moon (model §13).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Site {
    /// Surface distance downrange of the start's ground point at t = 0, m.
    pub downrange: f64,
    /// R_M, m.
    pub radius: f64,
    /// omega_M, rad/s.
    pub rotation_rate: f64,
}

impl Site {
    /// The site of `cfg`, `None` without one (the free-range descent).
    pub fn of(cfg: &Config) -> Option<Site> {
        cfg.target.site_downrange_km.map(|km| Site {
            downrange: km * 1e3,
            radius: cfg.moon.radius,
            rotation_rate: cfg.moon.rotation_rate,
        })
    }

    /// Inertial central angle of the site at time t: xi_site(t) = s_site / R_M + omega_M t, rad.
    pub fn xi(&self, t: f64) -> f64 {
        self.downrange / self.radius + self.rotation_rate * t
    }

    /// The signed miss of a point at right ascension `xi` at time `t`: R_M (xi - xi_site(t)), m,
    /// positive beyond the site.
    pub fn miss(&self, xi: f64, t: f64) -> f64 {
        self.radius * (xi - self.xi(t))
    }
}

/// RK4 steps of the reach's minimum-time solves (those of the optimality reference, model §12).
const REACH_STEPS: u32 = 64;

/// The state of `initial` after coasting `coast` seconds (engine and jets off) under the truth
/// model without errors, in RK4 steps of at most `integrator.max_step`.
pub fn coasted(cfg: &Config, initial: &InitialState, coast: f64) -> State {
    let model = Model::new(cfg);
    let mut s = State {
        r: initial.r,
        xi: initial.xi,
        v_r: initial.v_r,
        v_t: initial.v_t,
        psi: initial.psi,
        psi_dot: initial.psi_dot,
        m: cfg.vehicle.mass,
    };
    let off = Actuators { main_engine: false, jets: Jets::Off };
    if coast > 0.0 {
        let n = (coast / cfg.integrator.max_step - 1e-9).ceil().max(1.0) as u64;
        let h = coast / n as f64;
        for i in 0..n {
            s = model.rk4_step(i as f64 * h, &s, off, h);
        }
    }
    s
}

/// The reach of `initial` after a coast of `coast` seconds, m of surface downrange of the
/// start's ground point at t = 0: the end of the true minimum-time arc to the hover point from
/// the coasted state (the configured mass, the truth model's gravity and thrust), less the
/// surface's motion. `None` when the solve fails.
pub fn reach(cfg: &Config, initial: &InitialState, coast: f64) -> Option<f64> {
    let s = coasted(cfg, initial, coast);
    let problem = OptimalProblem {
        r0: s.r,
        v_r0: s.v_r,
        v_t0: s.v_t,
        m0: s.m,
        mu: cfg.moon.mu,
        radius: cfg.moon.radius,
        j2: cfg.moon.j2,
        thrust: cfg.vehicle.thrust,
        exhaust_velocity: cfg.vehicle.main_exhaust_velocity,
        r_f: cfg.moon.radius + cfg.phase_a.hover_altitude,
        v_t_f: cfg.moon.rotation_rate * cfg.moon.radius,
        tilt_limit: TiltLimit::NONE,
    };
    let settings = OptimalSettings { steps: REACH_STEPS, ..OptimalSettings::default() };
    let sol = OptimalGuidance::new(settings).solve(&problem, None).ok()?;
    let end = sol.state(sol.t_f);
    let xi_end = s.xi + end.dxi;
    let r = cfg.moon.radius * (xi_end - cfg.moon.rotation_rate * (coast + sol.t_f));
    r.is_finite().then_some(r)
}

/// The sites `initial` reaches, m: from its reach without a coast to its reach after the coast
/// limit `target.coast_limit_s`. `None` when a solve fails.
pub fn window(cfg: &Config, initial: &InitialState) -> Option<(f64, f64)> {
    Some((reach(cfg, initial, 0.0)?, reach(cfg, initial, cfg.target.coast_limit_s)?))
}

/// How far short of the no-coast reach a site may lie, m: 5 km, where the minimum time grows by
/// about 24 s (model §13); nearer sites are not reached at a bounded cost.
pub const SHORT_OF_REACH: f64 = 5e3;

/// The error for a site the nominal start cannot reach (`None` without a site or when it can):
/// one short of the nominal no-coast reach by more than [`SHORT_OF_REACH`], or beyond the
/// nominal reach after the coast limit.
pub fn unreachable_site(cfg: &Config) -> Option<String> {
    let site = cfg.target.site_downrange_km?;
    let nominal = InitialState::nominal(cfg);
    let Some((lo, hi)) = window(cfg, &nominal) else {
        return Some(format!(
            "target.site_downrange_km = {site}: the reach of the nominal start could not be solved"
        ));
    };
    let (lo, hi) = ((lo - SHORT_OF_REACH) / 1e3, hi / 1e3);
    (!(lo..=hi).contains(&site)).then(|| {
        let (a, b) = inward_km(lo, hi);
        format!(
            "target.site_downrange_km = {site}: must be in [{a:.3}, {b:.3}] km, the sites the nominal \
             start reaches (from {short} km short of its no-coast reach to its reach after \
             target.coast_limit_s = {} s; rounded inward to the metre)",
            cfg.target.coast_limit_s,
            short = SHORT_OF_REACH / 1e3,
        )
    })
}

/// The interval `[lo, hi]` km rounded inward to the metre: every value printed within it (with
/// 3 decimals) lies in `[lo, hi]`.
pub fn inward_km(lo: f64, hi: f64) -> (f64, f64) {
    let (mut a, mut b) = (libm::ceil(lo * 1e3) / 1e3, libm::floor(hi * 1e3) / 1e3);
    if a < lo {
        a += 1e-3;
    }
    if b > hi {
        b -= 1e-3;
    }
    (a, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_site_turns_with_the_moon() {
        let cfg = Config {
            target: crate::config::Target { site_downrange_km: Some(300.0), ..Default::default() },
            ..Config::default()
        };
        let site = Site::of(&cfg).unwrap();
        let t = 400.0;
        // A point that stays above the start's ground point of t = 0 on the surface (xi = omega t)
        // misses by exactly -s_site; without omega_M the miss would be off by R_M omega_M t.
        let w = cfg.moon.rotation_rate;
        assert!((site.miss(w * t, t) + 300e3).abs() < 1e-6);
        let surface_motion = cfg.moon.radius * w * t;
        assert!(surface_motion > 1000.0, "{surface_motion}");
        assert!((site.miss(300e3 / cfg.moon.radius, t) + surface_motion).abs() < 1e-6);
    }
}
