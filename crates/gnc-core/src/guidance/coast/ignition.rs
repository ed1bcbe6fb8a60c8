//! Ignition timing for a landing site (model §13): the vehicle coasts on its orbit and the flight
//! computer decides when to ignite.
//!
//! - Reach ([`predict_reach`]): the end of the braking arc that would start now, predicted from
//!   the measured state and mass with the free-range minimum-time solver of the optimal law
//!   ([`crate::guidance::phase_a::optimal`], model §12), with the arc's lowest altitude. The flat law's own
//!   prediction is unusable for this (507 s and 423 km against 366 s and 325 km, model §13).
//! - Schedule ([`IgnitionScheduler`]): predicted at the guidance samples only (a prediction at
//!   every control cycle costs about 1,000 solves per run); between samples the site's distance
//!   beyond the reach falls at the coast rate (the reach advances about 1.672 km per second of
//!   coast, model §13; measured from the last two samples once there are two), so the ignition is
//!   scheduled between samples at the instant it reaches the margin (0.1 s of timing is 167 m).
//! - Rules, the earliest that fires: the site within reach plus `margin_m`
//!   ([`IgnitionReason::SiteInReach`]); the predicted arc's lowest altitude at
//!   `floor_altitude_m`, extrapolated between samples from the last two
//!   ([`IgnitionReason::LatestIgnition`]: a start that sinks coasts lower, and neither law has an
//!   altitude constraint); the coast limit `max_coast_s` ([`IgnitionReason::CoastLimit`]). A site
//!   farther beyond the reach at the coast limit than `max_beyond_m`, or short of it by more than
//!   `max_short_m`, cannot be reached: [`IgnitionDecision::Unreachable`].
//!
//! All that the rules assume is the flight software's own configuration ([`IgnitionParams`]);
//! no allocation.

use crate::error::{GncError, GuidanceError};
use crate::guidance::coast::raise::{RaiseParams, raised};
use crate::guidance::phase_a::optimal::{
    NearJacobian, OptimalGuess, OptimalGuidance, OptimalProblem, OptimalSolution,
};
use crate::numerics::math::AttitudeCommand;

/// The ignition rules' parameters (`[target]` in a configuration).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct IgnitionParams {
    /// Ignite when the site lies no more than this beyond the predicted reach, m (finite; 0: the
    /// site at the reach of the ideal world; negative: the site short of the reach, which the
    /// targeting then shortens; model §13: about 11 km keeps it beyond the arc at
    /// 3 sigma of the reference thrust, mass and exhaust-velocity errors).
    pub margin_m: f64,
    /// Latest ignition: the predicted arc's lowest altitude falls to this, m (finite, < the
    /// hover altitude; 25).
    pub floor_altitude_m: f64,
    /// Longest coast, s (> 0; 300).
    pub max_coast_s: f64,
    /// Reach gained per second of coast before two samples measure it, m/s (> 0; 1672, the
    /// nominal start's, model §13).
    pub coast_rate_m_s: f64,
    /// Farthest the site may lie beyond the reach at ignition, m (>= 0; 50,000: the targeting
    /// stretches the arc, +50 km costs about 19 s, model §13).
    pub max_beyond_m: f64,
    /// Farthest the site may lie short of the reach at the first sample, m (>= 0; 5,000: -5 km
    /// costs about 24 s, model §13).
    pub max_short_m: f64,
    /// The mid-course coast (`[target.recoast]`, model §13.4).
    pub recoast: RecoastParams,
    /// The raise of a sinking start (`[target.raise_burn]`, model §13.4; its start is the raise
    /// ahead of [`CoastGuidance::sample`], or a latest ignition).
    pub raise_burn: RaiseParams,
}

/// The mid-course coast (`[target.recoast]` in a configuration, model §13.4): what the flight
/// computer does once it has measured its thrust. At ignition it predicts the reach with the
/// thrust it assumes; thrust, mass and exhaust-velocity errors move the arc's end by kilometres
/// (3.7 km, 1 sigma, with the reference budget), which no steering of a constant-thrust arc
/// corrects safely (a stretched minimum-time arc dives, a shortened one costs tens of seconds).
/// With an ignition margin that keeps the site beyond the reach, `check_s` after ignition it
/// predicts the reach again and, the site still beyond it by more than `threshold_m`, cuts the
/// engine and coasts until the site is `margin_m` beyond the reach.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RecoastParams {
    /// When the reach is predicted again, s after ignition (finite, >= 0; 0: never, the
    /// default). Phase (a) flies the free-range problem until then.
    pub check_s: f64,
    /// The site's distance beyond the reach at the check that starts a mid-course coast, m
    /// (finite, >= 0; 300).
    pub threshold_m: f64,
    /// The mid-course coast ends (the engine ignites again) when the site lies no more than this
    /// beyond the reach, m (finite; 0).
    pub margin_m: f64,
    /// At the check, a site short of the reach by more than this is given up and phase (a)
    /// flies the free-range problem, m (finite, >= 0; 2,000: 2 km short costs about 1 s, 5 km
    /// 24 s, model §13.3, and the site problem's solve grows unreliable).
    pub max_short_m: f64,
}

impl Default for RecoastParams {
    /// No mid-course coast (threshold 300 m, margin 0, the site given up 2 km short, once
    /// enabled).
    fn default() -> Self {
        RecoastParams { check_s: 0.0, threshold_m: 300.0, margin_m: 0.0, max_short_m: 2_000.0 }
    }
}

impl RecoastParams {
    /// Reports every parameter out of its bound, naming the field (`check_s`, `threshold_m`,
    /// `max_short_m` finite and >= 0; `margin_m` finite).
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_non_negative(report, "check_s", self.check_s);
        GncError::check_non_negative(report, "threshold_m", self.threshold_m);
        GncError::check_finite(report, "margin_m", self.margin_m);
        GncError::check_non_negative(report, "max_short_m", self.max_short_m);
    }

    /// The first violation [`RecoastParams::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }

    /// Whether a mid-course coast can happen (`check_s > 0`).
    pub fn enabled(&self) -> bool {
        self.check_s > 0.0
    }
}

impl Default for IgnitionParams {
    /// Margin 0 (the ideal world's scenario), floor 25 m, coast at most 300 s, coast rate
    /// 1672 m/s, the site up to 50 km beyond or 5 km short of the reach; no mid-course coast.
    fn default() -> Self {
        IgnitionParams {
            margin_m: 0.0,
            floor_altitude_m: 25.0,
            max_coast_s: 300.0,
            coast_rate_m_s: 1672.0,
            max_beyond_m: 50_000.0,
            max_short_m: 5_000.0,
            recoast: RecoastParams::default(),
            raise_burn: RaiseParams::default(),
        }
    }
}

impl IgnitionParams {
    /// Reports every parameter out of its bound, naming the field: `margin_m` finite;
    /// `max_beyond_m`, `max_short_m` finite and >= 0; `floor_altitude_m` finite and below `hover_altitude`;
    /// `max_coast_s`, `coast_rate_m_s` finite and > 0 (`recoast` has its own,
    /// [`RecoastParams::check`]).
    pub fn check(&self, hover_altitude: f64, report: &mut dyn FnMut(GncError)) {
        GncError::check_finite(report, "margin_m", self.margin_m);
        GncError::check_non_negative(report, "max_beyond_m", self.max_beyond_m);
        GncError::check_non_negative(report, "max_short_m", self.max_short_m);
        GncError::check_finite(report, "floor_altitude_m", self.floor_altitude_m);
        GncError::check_that(
            report,
            !self.floor_altitude_m.is_finite() || self.floor_altitude_m < hover_altitude,
            "floor_altitude_m",
            self.floor_altitude_m,
            "< the hover altitude",
        );
        GncError::check_positive(report, "max_coast_s", self.max_coast_s);
        GncError::check_positive(report, "coast_rate_m_s", self.coast_rate_m_s);
    }

    /// The first violation [`IgnitionParams::check`] reports.
    pub fn validate(&self, hover_altitude: f64) -> Result<(), GncError> {
        GncError::first(|report| self.check(hover_altitude, report))
    }

    /// The same rules without the raise ahead ([`CoastGuidance::sample`]): the coast after a
    /// raise (the site then within two samples) and after a braking arc.
    pub fn without_raise_ahead(self) -> Self {
        IgnitionParams { raise_burn: RaiseParams { max_s: 0.0, ..self.raise_burn }, ..self }
    }
}

/// The braking arc that would start now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReachPrediction {
    /// The minimum-time extremal from the measured state (its warm start for the next sample:
    /// [`OptimalSolution::shifted`] is not valid across a coast, use [`ReachPrediction::guess`]).
    pub solution: OptimalSolution,
    /// Central angle of the arc's end (the hover point) from the present xi, rad.
    pub dxi: f64,
    /// Duration of the arc, s.
    pub t_f: f64,
    /// Lowest altitude along the arc, m (radius less `radius`).
    pub lowest_altitude: f64,
    /// The Jacobian the solve last stepped on: the first of the next prediction's
    /// ([`predict_reach_near`]).
    pub jacobian: NearJacobian,
}

impl ReachPrediction {
    /// The unknowns of this prediction, a warm start for the prediction of the next sample (the
    /// coast changes the state little in 5 s).
    pub fn guess(&self) -> OptimalGuess {
        self.solution.guess()
    }

    /// The site's distance beyond the arc's end, m along the surface (R_M `radius`): the site at
    /// inertial central angle `site_xi_now` now, turning at `site_rate` (rad/s), against the arc
    /// that starts at `xi_now` and arrives t_f later (model §13: xi_site(t) = s_site / R_M +
    /// omega_M t). Positive: the site lies beyond the reach.
    pub fn site_excess(&self, xi_now: f64, site_xi_now: f64, site_rate: f64, radius: f64) -> f64 {
        radius * (site_xi_now + site_rate * self.t_f - (xi_now + self.dxi))
    }
}

/// Predicts the reach of a braking arc that would start now from `problem` (the measured state
/// and mass): the free-range minimum-time solve ([`OptimalGuidance::solve`]), the end's central
/// angle and the lowest altitude ([`OptimalSolution::lowest_radius`]) above `radius`.
///
/// Worst case: one [`OptimalGuidance::solve`] and one propagation of the extremal
/// ([`OptimalSolution::lowest_radius_and_end`]).
pub fn predict_reach(
    guidance: &OptimalGuidance,
    problem: &OptimalProblem,
    guess: Option<OptimalGuess>,
    radius: f64,
) -> Result<ReachPrediction, GuidanceError> {
    predict_reach_near(guidance, problem, guess, None, radius)
}

/// [`predict_reach`] near a prediction before it: warm from `guess` and, where given, with its
/// Jacobian `near` ([`OptimalGuidance::solve_near`]: the first Newton step without a shooting in
/// dual numbers).
///
/// Worst case: that of [`predict_reach`].
pub fn predict_reach_near(
    guidance: &OptimalGuidance,
    problem: &OptimalProblem,
    guess: Option<OptimalGuess>,
    near: Option<NearJacobian>,
    radius: f64,
) -> Result<ReachPrediction, GuidanceError> {
    GncError::positive("radius", radius)?;
    let (solution, jacobian) = guidance.solve_near(problem, guess, near)?;
    let ((r_min, _), end) = solution.lowest_radius_and_end();
    let dxi = end.dxi;
    Ok(ReachPrediction { solution, dxi, t_f: solution.t_f, lowest_altitude: r_min - radius, jacobian })
}

/// The measured state `dt` seconds of coast ahead (the engine off): model §12's point mass with
/// J2, RK4 in steps of at most [`COAST_STEP`]; the problem with that state (mass unchanged) and
/// the central angle travelled, rad. The look-ahead of the latest-ignition rule
/// ([`IgnitionScheduler::update`]).
///
/// Worst case: ceil(dt / COAST_STEP) RK4 steps (dt is clamped to [0, 600] s).
pub fn coast(problem: &OptimalProblem, dt: f64) -> (OptimalProblem, f64) {
    let p = problem;
    let dt = if dt.is_nan() { 0.0 } else { dt.clamp(0.0, 600.0) };
    let f = |y: [f64; 4]| {
        let [r, vr, vt, _] = y;
        let ir = 1.0 / r;
        let j2 = 1.5 * p.mu * p.radius * p.radius * p.j2 * ir * ir * ir * ir;
        [vr, vt * vt * ir - p.mu * ir * ir - j2, -vr * vt * ir, vt * ir]
    };
    let n = libm::ceil(dt / COAST_STEP).max(1.0) as u32;
    let h = dt / f64::from(n);
    let mut y = [p.r0, p.v_r0, p.v_t0, 0.0];
    for _ in 0..n {
        let k1 = f(y);
        let k2 = f(core::array::from_fn(|i| y[i] + 0.5 * h * k1[i]));
        let k3 = f(core::array::from_fn(|i| y[i] + 0.5 * h * k2[i]));
        let k4 = f(core::array::from_fn(|i| y[i] + h * k3[i]));
        y = core::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    (OptimalProblem { r0: y[0], v_r0: y[1], v_t0: y[2], ..*p }, y[3])
}

/// Longest RK4 step of [`coast`], s (the coast's orbital period is ~7,000 s: 0.5 s steps are
/// exact to far below a millimetre over a guidance interval).
pub const COAST_STEP: f64 = 0.5;

/// Why the engine ignites.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IgnitionReason {
    /// The site came within reach plus the margin.
    SiteInReach,
    /// The predicted arc's lowest altitude reached the floor.
    LatestIgnition,
    /// The coast limit.
    CoastLimit,
    /// The raise ahead ([`CoastGuidance::sample`]): the coast would reach the floor before the
    /// site comes within reach, and a raise started now leaves it there at its end.
    Raise,
}

/// What the scheduler decides at a sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum IgnitionDecision {
    /// Keep coasting to the next sample.
    Coast,
    /// Ignite at this time (s, on the clock of the samples; not before the sample itself and
    /// before the next one).
    IgniteAt {
        /// Ignition time, s.
        time: f64,
        /// The rule that fired.
        reason: IgnitionReason,
        /// The site's predicted distance beyond the reach at ignition, m.
        excess_m: f64,
    },
    /// The site cannot be reached: farther beyond the reach than `max_beyond_m` at the coast
    /// limit, or short of it by more than `max_short_m` at the first sample.
    Unreachable {
        /// The site's distance beyond the reach, m (negative: short of it).
        excess_m: f64,
    },
}

/// The ignition rules between guidance samples ([`IgnitionParams`]): fed the prediction of each
/// sample, it decides to coast on or when to ignite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IgnitionScheduler {
    /// The rules' parameters.
    pub params: IgnitionParams,
    /// Guidance interval, s.
    dt: f64,
    /// Time of the coast's start, s.
    t0: f64,
    /// The last sample: (time, site excess, lowest altitude).
    last: Option<(f64, f64, f64)>,
}

impl IgnitionScheduler {
    /// A scheduler for a coast that starts at `t0` with samples every `dt` s. Errors name the
    /// field ([`IgnitionParams::check`], `dt` > 0, `t0` finite).
    pub fn new(params: IgnitionParams, hover_altitude: f64, t0: f64, dt: f64) -> Result<Self, GncError> {
        params.validate(hover_altitude)?;
        GncError::positive("dt", dt)?;
        GncError::finite("t0", t0)?;
        Ok(IgnitionScheduler { params, dt, t0, last: None })
    }

    /// The coast rate in use: the site's excess lost per second between the last two samples
    /// when they measure a positive one, else `coast_rate_m_s`.
    fn rate(&self, t: f64, excess: f64) -> f64 {
        match self.last {
            Some((tl, el, _)) if t > tl => {
                let r = (el - excess) / (t - tl);
                if r.is_finite() && r > 0.0 { r } else { self.params.coast_rate_m_s }
            }
            _ => self.params.coast_rate_m_s,
        }
    }

    /// The decision at the sample at time `t` (s), from the reach predicted there, the site's
    /// distance beyond it, `excess_m` ([`ReachPrediction::site_excess`]), the arc's
    /// `lowest_altitude`, and, when the caller predicted it, the lowest altitude of the arc that
    /// would start at the next sample (`lowest_next`: the state [`coast`]ed `dt` ahead): the
    /// latest ignition is then interpolated between the two (the lowest altitude stays at the
    /// hover point's until the arc starts to dip, then falls by metres per second of coast, so
    /// an extrapolation from past samples comes late); without it, extrapolated from the last
    /// two samples. Errors name `t`, `excess_m`, `lowest_altitude` and `lowest_next` (finite).
    pub fn update(
        &mut self,
        t: f64,
        excess_m: f64,
        lowest_altitude: f64,
        lowest_next: Option<f64>,
    ) -> Result<IgnitionDecision, GncError> {
        GncError::finite("t", t)?;
        GncError::finite("excess_m", excess_m)?;
        GncError::finite("lowest_altitude", lowest_altitude)?;
        if let Some(l) = lowest_next {
            GncError::finite("lowest_next", l)?;
        }
        let p = self.params;
        let first = self.last.is_none();
        let rate = self.rate(t, excess_m);
        let floor_slope = match (lowest_next, self.last) {
            (Some(l1), _) => (l1 - lowest_altitude) / self.dt,
            (None, Some((tl, _, ll))) if t > tl => (lowest_altitude - ll) / (t - tl),
            _ => 0.0,
        };
        self.last = Some((t, excess_m, lowest_altitude));
        if first && excess_m < -p.max_short_m {
            return Ok(IgnitionDecision::Unreachable { excess_m });
        }
        let t_limit = self.t0 + p.max_coast_s;
        // Each rule's instant (infinite: not before the next sample).
        let in_reach = if excess_m <= p.margin_m { 0.0 } else { (excess_m - p.margin_m) / rate };
        let latest = if lowest_altitude <= p.floor_altitude_m {
            0.0
        } else if floor_slope < 0.0 {
            (lowest_altitude - p.floor_altitude_m) / -floor_slope
        } else {
            f64::INFINITY
        };
        let limit = (t_limit - t).max(0.0);
        let (tau, reason) = [
            (in_reach, IgnitionReason::SiteInReach),
            (latest, IgnitionReason::LatestIgnition),
            (limit, IgnitionReason::CoastLimit),
        ]
        .into_iter()
        .fold((f64::INFINITY, IgnitionReason::CoastLimit), |a, b| if b.0 < a.0 { b } else { a });
        if tau >= self.dt {
            return Ok(IgnitionDecision::Coast);
        }
        let excess = excess_m - rate * tau;
        // A latest ignition gives the site up: how far it lies beyond does not matter then.
        if reason != IgnitionReason::LatestIgnition && excess > p.max_beyond_m {
            return Ok(IgnitionDecision::Unreachable { excess_m: excess });
        }
        Ok(IgnitionDecision::IgniteAt { time: t + tau, reason, excess_m: excess })
    }
}

/// The flight computer's coast before ignition (model §13), at the guidance samples: the reach
/// predicted from the measured state ([`predict_reach`], warm-started from the last sample's
/// arc), the look-ahead of the latest-ignition rule, the decision of the [`IgnitionScheduler`],
/// and the ignition attitude held between samples.
///
/// The look-ahead (the arc from the state [`coast`]ed one sample ahead, a second solve) is
/// predicted only while the vehicle sinks (measured v_r < 0) or the arc already dips below the
/// hover altitude (by more than 1 cm): from a state that does not sink the arc descends to the
/// hover point without a lower point, so the floor cannot come within one sample, and the
/// scheduler extrapolates from the last two samples. Nor is it predicted for a sinking vehicle
/// once the raise ahead has found the arc one sample after the reach's ignition not to dip at
/// all: the arcs before it dip no deeper.
///
/// For the same reason, while the floor cannot come (the vehicle does not sink, or that arc does
/// not dip) and the arc does not dip, a sample whose
/// site excess, extrapolated from the last two predictions at their coast rate, leaves the
/// ignition more than two samples away (and the coast limit too) is not predicted: it coasts
/// on (the reach advances at a nearly constant rate over a coast, about 1.672 km per second,
/// model §13.4). The prediction resumes two samples before the ignition, and the scheduler
/// measures the rate across the gap.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoastGuidance {
    guidance: OptimalGuidance,
    scheduler: IgnitionScheduler,
    hover_altitude: f64,
    dt: f64,
    /// The last two predictions' unknowns with their times, the latest first: the warm starts
    /// of the next predictions ([`CoastGuidance::warm_at`]).
    warm: [Option<(f64, OptimalGuess)>; 2],
    /// The Jacobian of the last prediction: the first of the next ones' (warm) Newton steps.
    jacobian: Option<NearJacobian>,
    /// The last arc's first thrust direction: psi at its sample, the sample's time and the
    /// local frame's rate v_t / r.
    attitude: Option<(f64, f64, f64)>,
    /// The last two predictions: (time, excess), the latest first.
    predicted: [Option<(f64, f64)>; 2],
    /// Whether the last prediction's arc dips below the hover altitude.
    dipped: bool,
    /// Whether the raise ahead found the arc at the reach's ignition not to dip at all (no more
    /// checks).
    coast_clears: bool,
}

/// RK4 steps of a cold reach prediction, as the warm ones (the solver's `warm_steps`): against
/// 256 steps the reach within 1.3 cm and t_f within 1e-5 s, from the nominal periselenium and
/// from starts that sink (test `the_reach_solver_against_a_fine_grid`); the cold solve takes
/// as many Newton steps on 16 as on 64.
pub const PREDICTION_STEPS: u32 = 16;

/// Convergence tolerance of the reach predictions, m and m/s: a residual of 1 mm at the hover
/// point moves the reach by about as much, six orders below the ignition margins, and spares
/// the last Newton step of most warm predictions.
pub const PREDICTION_TOLERANCE: f64 = 1e-3;

/// The minimum-time solver of the reach predictions ([`predict_reach`]): the optimal law's
/// defaults with [`PREDICTION_STEPS`] for a cold solve and [`PREDICTION_TOLERANCE`].
pub fn reach_solver() -> OptimalGuidance {
    OptimalGuidance::new(crate::guidance::phase_a::optimal::OptimalSettings {
        steps: PREDICTION_STEPS,
        tolerance: PREDICTION_TOLERANCE,
        ..Default::default()
    })
}

impl CoastGuidance {
    /// The coast of a flight computer whose samples come every `dt` s from t = 0, with phase
    /// (a)'s hover altitude `hover_altitude`. Errors name the field ([`IgnitionScheduler::new`]).
    pub fn new(params: IgnitionParams, hover_altitude: f64, dt: f64) -> Result<Self, GncError> {
        let scheduler = IgnitionScheduler::new(params, hover_altitude, 0.0, dt)?;
        Ok(CoastGuidance {
            guidance: reach_solver(),
            scheduler,
            hover_altitude,
            dt,
            warm: [None, None],
            jacobian: None,
            attitude: None,
            predicted: [None, None],
            dipped: false,
            coast_clears: false,
        })
    }

    /// The site excess at `t` extrapolated from the last two predictions at their rate, when it
    /// leaves the ignition (at the excess `margin`) more than two samples away.
    fn extrapolated(&self, t: f64) -> Option<f64> {
        let [Some((t1, e1)), Some((t0, e0))] = self.predicted else { return None };
        let rate = (e0 - e1) / (t1 - t0);
        if !(rate.is_finite() && rate > 0.0) {
            return None;
        }
        let excess = e1 - rate * (t - t1);
        (excess - self.scheduler.params.margin_m > 2.0 * self.dt * rate).then_some(excess)
    }

    /// The sample at time `t` of the coast from `problem` (the measured state and mass, the
    /// flight software's models of the vehicle and the Moon, the hover target), the vehicle at
    /// central angle `xi` and the site at `site_xi` now, turning at `site_rate`. A prediction
    /// that does not converge coasts on (the next sample tries again; the coast limit bounds
    /// the wait). Errors: a problem or a value out of its bound, named.
    ///
    /// Worst case: three [`predict_reach`] (a warm start that fails is retried cold) and one
    /// [`coast`] of `dt`; while the vehicle sinks, the raise ahead's four more (two
    /// predictions, each retried cold), one [`coast`] of at most 600 s and one [`raised`].
    pub fn sample(
        &mut self,
        t: f64,
        problem: &OptimalProblem,
        xi: f64,
        site_xi: f64,
        site_rate: f64,
    ) -> Result<IgnitionDecision, GncError> {
        let radius = problem.radius;
        if self.floor_clear(problem)
            && !self.dipped
            && t + 2.0 * self.dt < self.scheduler.params.max_coast_s
            && self.extrapolated(t).is_some()
        {
            return Ok(IgnitionDecision::Coast);
        }
        let pred = match self.predict(problem, self.warm_at(t)) {
            Ok(p) => p,
            Err(GuidanceError::InvalidInput(e)) => return Err(e),
            Err(_) => return Ok(IgnitionDecision::Coast),
        };
        self.warm = [Some((t, pred.guess())), self.warm[0]];
        self.jacobian = Some(pred.jacobian);
        self.attitude = Some((pred.solution.attitude_command(xi, 0.0).psi, t, problem.v_t0 / problem.r0));
        let excess = pred.site_excess(xi, site_xi, site_rate, radius);
        // Below the hover point by more than the solver's terminal tolerance.
        let dips = pred.lowest_altitude < self.hover_altitude - 0.01;
        self.dipped = dips;
        self.predicted = [Some((t, excess)), self.predicted[0]];
        let lowest_next = if !self.floor_clear(problem) || dips {
            let (ahead, _) = coast(problem, self.dt);
            predict_reach_near(&self.guidance, &ahead, self.warm_at(t + self.dt), self.jacobian, radius)
                .ok()
                .map(|p| p.lowest_altitude)
        } else {
            None
        };
        let decision = self.scheduler.update(t, excess, pred.lowest_altitude, lowest_next)?;
        if decision == IgnitionDecision::Coast
            && let Some(raise) = self.raise_ahead(t, problem, xi, site_xi, site_rate, excess)
        {
            return Ok(raise);
        }
        Ok(decision)
    }

    /// Whether no arc of this coast before the ignition can come down to the floor: the vehicle
    /// does not sink (the arc then descends to the hover point without a lower point), or the raise
    /// ahead found the arc one sample after the reach's ignition not to dip at all (the arc of a
    /// sinking coast only dips deeper as the coast goes on: the lowest altitude stays at the hover
    /// point's until the dip starts, then falls, model §13.4).
    fn floor_clear(&self, problem: &OptimalProblem) -> bool {
        problem.v_r0 >= 0.0 || self.coast_clears
    }

    /// The reach predicted from `problem`, warm from `warm` with the last prediction's Jacobian;
    /// a warm start that does not converge (from a prediction several samples old, or across the
    /// onset of a dip) is retried cold.
    fn predict(
        &self,
        problem: &OptimalProblem,
        warm: Option<OptimalGuess>,
    ) -> Result<ReachPrediction, GuidanceError> {
        predict_reach_near(&self.guidance, problem, warm, self.jacobian, problem.radius)
            .or_else(|_| predict_reach(&self.guidance, problem, None, problem.radius))
    }

    /// The warm start of a prediction at time `t` of the coast: the unknowns of the last two
    /// predictions extrapolated linearly to `t` (they move smoothly along a coast; pinpoint
    /// scenario, 200 runs of seed 1, at a tolerance of 1e-6: 4.3 evaluations per warm
    /// prediction from the last one's unknowns, 3.7 extrapolated), the last one's where there
    /// is one prediction or the extrapolation is not a valid guess.
    fn warm_at(&self, t: f64) -> Option<OptimalGuess> {
        let [Some((t1, g1)), last] = self.warm else { return None };
        let Some((t0, g0)) = last.filter(|&(t0, _)| t1 > t0) else { return Some(g1) };
        let s = (t - t1) / (t1 - t0);
        let g = OptimalGuess {
            angle: g1.angle + s * libm::remainder(g1.angle - g0.angle, core::f64::consts::TAU),
            lambda_r0: g1.lambda_r0 + s * (g1.lambda_r0 - g0.lambda_r0),
            t_f: g1.t_f + s * (g1.t_f - g0.t_f),
        };
        Some(if g.validate().is_ok() { g } else { g1 })
    }

    /// The raise ahead ([`crate::guidance::coast::raise`]), at a sample that coasts on while the vehicle sinks
    /// (v_r below the raise's `end_v_r_m_s`, the raise on): the arc from the state coasted to
    /// one sample after the reach's ignition ([`coast`]; the site's `excess` over the reach
    /// falling at the rate of the last two predictions, `coast_rate_m_s` before two) has its
    /// lowest point at or below the floor, so a latest ignition would come first, and a raise
    /// started now ([`raised`]) leaves the site within two samples' advance beyond the reach
    /// plus the margin at its end: ignite now for the raise ([`IgnitionReason::Raise`]; the
    /// coast after it slews to the ignition attitude). Once that arc does not dip at all (at a
    /// measured rate), no more checks.
    ///
    /// Worst case: two [`predict_reach`] (each warm, then cold), one [`coast`], one [`raised`].
    fn raise_ahead(
        &mut self,
        t: f64,
        problem: &OptimalProblem,
        xi: f64,
        site_xi: f64,
        site_rate: f64,
        excess: f64,
    ) -> Option<IgnitionDecision> {
        let p = self.scheduler.params;
        let raise = p.raise_burn;
        if !raise.enabled() || self.coast_clears || problem.v_r0 >= raise.end_v_r_m_s {
            return None;
        }
        let radius = problem.radius;
        let (rate, measured) = match self.predicted {
            [Some((t1, e1)), Some((t0, e0))] if t1 > t0 && e0 > e1 => ((e0 - e1) / (t1 - t0), true),
            _ => (p.coast_rate_m_s, false),
        };
        // The arc one sample after the reach's ignition: the dip starts abruptly, and the
        // reach's time is an estimate.
        let limit = self.scheduler.t0 + p.max_coast_s - t;
        let to_reach = ((excess - p.margin_m) / rate + self.dt).min(limit);
        let (ahead, _) = coast(problem, to_reach);
        let lowest = self.predict(&ahead, self.warm[0].map(|w| w.1)).ok()?.lowest_altitude;
        if lowest > p.floor_altitude_m {
            // An arc that does not dip at all there, at the measured rate: no more checks.
            self.coast_clears = measured && lowest >= self.hover_altitude - 0.01;
            return None;
        }
        let end = raised(problem, &raise)?;
        let pred = self.predict(&end.problem, self.warm[0].map(|w| w.1)).ok()?;
        let left = pred.site_excess(xi + end.dxi, site_xi + site_rate * end.duration, site_rate, radius);
        (left - p.margin_m <= 2.0 * rate * self.dt).then_some(IgnitionDecision::IgniteAt {
            time: t,
            reason: IgnitionReason::Raise,
            excess_m: excess,
        })
    }

    /// The attitude command at time `t` of the coast: the first thrust direction of the last
    /// predicted arc (the ignition attitude), turning with the local frame; before the first
    /// prediction, vertical (psi = `xi`, turning at `v_t / r`).
    pub fn attitude(&self, t: f64, xi: f64, frame_rate: f64) -> AttitudeCommand {
        match self.attitude {
            Some((psi, t_k, rate)) => {
                AttitudeCommand { psi: psi + rate * (t - t_k), psi_dot: rate, psi_ddot: 0.0 }
            }
            None => AttitudeCommand { psi: xi, psi_dot: frame_rate, psi_ddot: 0.0 },
        }
    }
}

#[cfg(test)]
mod tests;
