//! When a descent to a site ignites (model §13), as the flight computer decides it from what it
//! measures: the vehicle coasts from t = 0, and at every guidance sample of the coast (every
//! dt_a) the flight software predicts the reach of the braking arc with the minimum-time solver
//! of model §12 ([`gnc_core::optimal`]: the arc from the measured state to the hover point, its
//! models of the engine and of gravity), now and one sample later (its own dead reckoning of the
//! coast, point mass with the radial J2 term), and schedules the ignition between the two
//! samples where the reach plus the margin meets the site (linear in time: the reach advances
//! about 1.67 km per second of coast, and 0.1 s of timing is 167 m).
//!
//! Latest ignition: the flight software ignites at once when the arc from the next sample
//! would pass below the floor `target.ignition_floor_m` (a sinking start coasts lower, and the
//! minimum-time arc has no altitude constraint), and then gives the site up: phase (a) flies
//! the free-range problem and the vehicle lands short of the site.

use gnc_core::optimal::{
    OptimalGuess, OptimalGuidance, OptimalProblem, OptimalSettings, OptimalSolution, TiltLimit,
};
use gnc_core::{AttitudeCommand, FlightComputerParams};

use crate::config::Config;
use crate::flight::computer::{Measurement, flight_computer_params};

/// RK4 steps of the reach prediction's solves (a cold solve from the flat guess is good to
/// about a metre of reach with 64, model §12).
const PREDICTION_STEPS: u32 = 64;
/// Points of the predicted arc at which its altitude is checked against the floor.
const FLOOR_POINTS: u32 = 8;
/// RK4 steps of the dead-reckoned coast over one sample interval.
const COAST_STEPS: u32 = 50;

/// What a coast sample decided.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IgnitionDecision {
    /// Keep coasting to the next sample.
    Coast,
    /// Ignite at this time, s (at or after the sample, before the next one): the site within
    /// reach.
    Ignite(f64),
    /// Ignite now, s, by the latest-ignition rule: the site is not within reach, and the
    /// flight computer gives it up for the free-range descent (an arc stretched to the site from
    /// a sinking start has no altitude constraint and dives into the ground).
    Latest(f64),
}

/// A coast sample's prediction: the reach now and one sample later, m of surface downrange.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachPrediction {
    /// Surface reach of the arc from the sample's state, m.
    pub now: f64,
    /// Surface reach of the arc from the dead-reckoned state one sample later, m.
    pub next: f64,
    /// Lowest altitude of the arc from the next sample's state, m.
    pub next_lowest_altitude: f64,
}

/// The flight computer's ignition rule for a site (model §13).
#[derive(Debug, Clone)]
pub struct Ignition {
    solver: OptimalGuidance,
    params: FlightComputerParams,
    /// Site downrange of the start's ground point at t = 0, m.
    site: f64,
    /// Ignition margin, m.
    margin: f64,
    /// Latest-ignition floor on the predicted arc's lowest altitude, m.
    floor: f64,
    /// The warm start of the next prediction (the last arc, shifted by a sample).
    warm: Option<OptimalGuess>,
    /// The last predicted arc's first thrust direction (the ignition attitude held during the
    /// coast): psi at the sample, the sample's time and the local frame's rate v_t / r.
    ignition_attitude: Option<(f64, f64, f64)>,
}

impl Ignition {
    /// The ignition rule of `cfg`, `None` without a site.
    pub fn of(cfg: &Config) -> Option<Self> {
        let km = cfg.target.site_downrange_km?;
        Some(Ignition {
            solver: OptimalGuidance::new(OptimalSettings {
                steps: PREDICTION_STEPS,
                ..OptimalSettings::default()
            }),
            params: flight_computer_params(cfg),
            site: km * 1e3,
            margin: cfg.target.ignition_margin_km * 1e3,
            floor: cfg.target.ignition_floor_m,
            warm: None,
            ignition_attitude: None,
        })
    }

    fn problem(&self, r: f64, v_r: f64, v_t: f64, mass: f64) -> OptimalProblem {
        let p = &self.params;
        OptimalProblem {
            r0: r,
            v_r0: v_r,
            v_t0: v_t,
            m0: mass,
            mu: p.moon.mu,
            radius: p.moon.radius,
            j2: p.moon.j2,
            thrust: p.vehicle.thrust,
            exhaust_velocity: p.vehicle.main_exhaust_velocity,
            r_f: p.moon.radius + p.phase_a.hover_altitude,
            v_t_f: p.moon.rotation_rate * p.moon.radius,
            tilt_limit: TiltLimit::NONE,
        }
    }

    /// The surface reach of the arc from (r, xi, v_r, v_t) at time t with mass `mass`, m, and the
    /// arc.
    fn reach_from(&mut self, t: f64, s: [f64; 4], mass: f64) -> Option<(f64, OptimalSolution)> {
        let [r, xi, v_r, v_t] = s;
        let problem = self.problem(r, v_r, v_t, mass);
        let sol = self.solver.solve(&problem, self.warm).ok()?;
        let end = sol.state(sol.t_f);
        let moon = &self.params.moon;
        let reach = moon.radius * (xi + end.dxi - moon.rotation_rate * (t + sol.t_f));
        reach.is_finite().then_some((reach, sol))
    }

    /// The flight software's dead reckoning of a coast of `h` seconds from (r, xi, v_r, v_t):
    /// point mass, radial gravity mu / r^2 with the J2 term, RK4.
    fn coast(&self, s: [f64; 4], h: f64) -> [f64; 4] {
        let moon = &self.params.moon;
        let f = |y: [f64; 4]| {
            let [r, _, v_r, v_t] = y;
            let inv_r2 = 1.0 / (r * r);
            let g = moon.mu * inv_r2 + 1.5 * moon.mu * moon.radius * moon.radius * moon.j2 * inv_r2 * inv_r2;
            [v_r, v_t / r, v_t * v_t / r - g, -v_r * v_t / r]
        };
        let add = |y: [f64; 4], k: [f64; 4], c: f64| {
            [y[0] + c * k[0], y[1] + c * k[1], y[2] + c * k[2], y[3] + c * k[3]]
        };
        let dt = h / f64::from(COAST_STEPS);
        let mut y = s;
        for _ in 0..COAST_STEPS {
            let k1 = f(y);
            let k2 = f(add(y, k1, 0.5 * dt));
            let k3 = f(add(y, k2, 0.5 * dt));
            let k4 = f(add(y, k3, dt));
            y = [0, 1, 2, 3].map(|i| y[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        }
        y
    }

    /// The reach now and one sample (`dt`) later, and the lowest altitude of the later arc;
    /// `None` when a solve fails.
    pub fn predict(&mut self, t: f64, m: &Measurement, dt: f64) -> Option<ReachPrediction> {
        let s = [m.r, m.xi, m.v_r, m.v_t];
        let (now, arc) = self.reach_from(t, s, m.mass)?;
        let rate = m.v_t / m.r;
        self.ignition_attitude = Some((arc.attitude_command(m.xi, 0.0).psi, t, rate));
        self.warm = Some(arc.shifted(dt));
        let later = self.coast(s, dt);
        let (next, next_arc) = self.reach_from(t + dt, later, m.mass)?;
        self.warm = Some(next_arc.guess());
        let radius = self.params.moon.radius;
        let lowest = (1..=FLOOR_POINTS)
            .map(|i| next_arc.state(next_arc.t_f * f64::from(i) / f64::from(FLOOR_POINTS)).r - radius)
            .fold(later[0] - radius, f64::min);
        Some(ReachPrediction { now, next, next_lowest_altitude: lowest })
    }

    /// The coast sample at time t from the measurement `m`, the next sample `dt` later: ignite
    /// now when the site is within the reach plus the margin, or when the next sample's arc
    /// would pass below the floor; ignite between the samples where the reach (linear between
    /// them) meets the site less the margin; otherwise coast. A failed prediction coasts (the
    /// next sample tries again; the coast limit bounds the wait).
    pub fn sample(&mut self, t: f64, m: &Measurement, dt: f64) -> IgnitionDecision {
        let Some(p) = self.predict(t, m, dt) else {
            return IgnitionDecision::Coast;
        };
        let goal = self.site - self.margin;
        if p.now >= goal {
            return IgnitionDecision::Ignite(t);
        }
        if p.next_lowest_altitude < self.floor {
            return IgnitionDecision::Latest(t);
        }
        if p.next >= goal {
            let fraction = ((goal - p.now) / (p.next - p.now)).clamp(0.0, 1.0);
            return IgnitionDecision::Ignite(t + fraction * dt);
        }
        IgnitionDecision::Coast
    }

    /// The attitude command at time t of the coast: the first thrust direction of the last
    /// predicted arc (the ignition attitude), turning with the local frame; vertical before the
    /// first prediction.
    pub fn coast_attitude(&self, t: f64, m: &Measurement) -> AttitudeCommand {
        match self.ignition_attitude {
            Some((psi, t_k, rate)) => {
                AttitudeCommand { psi: psi + rate * (t - t_k), psi_dot: rate, psi_ddot: 0.0 }
            }
            None => AttitudeCommand { psi: m.xi, psi_dot: m.v_t / m.r, psi_ddot: 0.0 },
        }
    }
}
