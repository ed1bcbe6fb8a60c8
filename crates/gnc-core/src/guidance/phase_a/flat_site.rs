//! Phase (a) to a fixed final downrange in the paper's locally-flat frame (model §13): the
//! minimum-time problem of [`crate::guidance::phase_a::flat`] with y(t_go) = y_f added.
//!
//! Fixing the final downrange adds the constant costate lambda_y, so the primer
//! (lambda_vx, lambda_vy) is linear in time. Scaled to unit length at t = 0 it is
//!
//! ```text
//! p(t) = (sin phi - l1 t, cos phi - l2 t),   thrust along -p / |p|
//! ```
//!
//! and the four unknowns (phi, l1, l2, t_go) meet the four targets x(t_go) = x_f,
//! y(t_go) = y_f(t_go), v_x(t_go) = 0, v_y(t_go) = v_y,f. With l2 = 0 it is the paper's law
//! (L1 = l1 / cos phi, L3 = tan phi); unlike the paper's scaling by lambda_vy(0), the primer form
//! keeps the thrust direction for sites far beyond the free-range end, where lambda_vy(0) < 0.
//!
//! - Closed form: the primer moves along a straight line, so in axes turned to that line the law
//!   is linear tangent again and the kernel of [`crate::guidance::phase_a::flat`] applies on both turned axes
//!   (module `closed_form`), with the position across the line that the paper never writes.
//!   The Jacobian is analytic.
//! - The site turns with the Moon: y_f(t_go) = y_f + y_f_rate t_go ([`FlatSiteProblem`]), so the
//!   downrange residual's t_go column gains -y_f_rate.
//! - Range model ([`ThrustModel`], [`FlatSiteProblem::curvature`]): the paper's constant a
//!   (Eq. 20) and constant g, or the mass depletion of a constant-thrust engine,
//!   a(t) = a_k c / (c - a_k t), flown on equal segments each at the exact mean of a(t) over it
//!   (Richardson-extrapolated over n and 2n segments, evaluated as the 2n segments with weights:
//!   [`FlatSiteProblem::segment_weights`]), with gravity relieved by the curvature of
//!   the flight (g - v_y^2 / x0, v_y linear over the arc). Why: Eq. 20's a is the thrust
//!   acceleration of the next 5 s and a burn that halves the mass ends at nearly twice it, and
//!   at orbital speed the centrifugal relief is about g itself; from the nominal periselenium the
//!   paper's model predicts t_go = 507 s where the minimum time is 360 s (model §13), and a law
//!   that re-solves from such a prediction first brakes for a site it believes short of its
//!   reach, then stretches back. Measured for a site 2 km beyond the free-range end (test
//!   `range_models_measured_open_loop`): the fixed-range problem predicts t_go = 829.7 s
//!   (Eq. 20: the site 94 km short of the model's reach), 438.1 s (mass depletion), 359.5 s
//!   (mass depletion and curvature), and the predicted arc flown open loop in central gravity
//!   misses the site by 210 km, 17.2 km and 3.1 km. In closed loop (test `site_closed_loop`: a
//!   point mass with J2, the law re-solved every 5 s) the flat law takes 365.0 s and 575.4 kg
//!   with this model against 389.0 s and 613.3 kg with Eq. 20's (the optimal law: 360.9 s,
//!   569.0 kg), both at the site within 1 m.
//! - Solver: the globalised Newton method of both phase (a) laws (model §10) on four equations;
//!   starts: the warm start, then the free-range flat solution of the same state (l2 = 0),
//!   then a continuation in the site from that solution ([`FlatSiteSettings::continuation_steps`]
//!   steps, halved where one fails), so a site far from the free-range end is reached through
//!   solved neighbours.
//!   Every loop has a constant bound ([`FlatSiteSettings::max_evaluations`]); no allocation.
//! - Fallback: [`FlatSiteGuidance::solve_or_free_range`] returns the free-range law's solution
//!   (in primer form, flagged) when the fixed-range problem has none.

mod clearance;
mod closed_form;
mod solution;
mod solver;

pub use clearance::{CLEARANCE_INTERVALS, CLEARANCE_SUBINTERVALS};
pub use solution::FlatSiteSolution;

use crate::error::{GncError, GuidanceError};
use crate::guidance::phase_a::flat::{FlatGuidance, FlatProblem, FlatSolution, mean_thrust_acceleration};
use crate::numerics::newton;

use closed_form::{Arc, Line, Segment, line, segment_of, segment_on, segment_values};

/// How the thrust acceleration evolves over the arc (the flat law's range model).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ThrustModel {
    /// a constant over the arc (paper Eq. 20: the problem's `a` is the mean over the next
    /// guidance interval).
    Constant,
    /// Mass depletion at constant thrust: a(t) = a c / (c - a t), the problem's `a` the thrust
    /// acceleration T / m at t_k; the arc is flown as `segments` equal segments, each at the
    /// exact mean of a(t) over it (`-(c / h) ln(1 - a_j h / c)` with a_j = a(t_j), Eq. 20's
    /// formula on each segment), and again on twice as many, and the two are combined by
    /// Richardson's extrapolation ((4 D_2n - D_n) / 3: the piecewise-constant model's leading
    /// error goes as 1/n^2), which is evaluated as the 2n segments alone with weighted
    /// accelerations ([`FlatSiteProblem::segment_weights`]).
    MassDepletion {
        /// Effective exhaust velocity c, m/s (> 0).
        exhaust_velocity: f64,
        /// Equal segments of the arc (1 to [`MAX_SEGMENTS`]).
        segments: u32,
    },
}

/// Most segments of [`ThrustModel::MassDepletion`].
pub const MAX_SEGMENTS: u32 = 64;

/// Most steps of the continuation ([`FlatSiteSettings::continuation_steps`]).
pub const MAX_CONTINUATION_STEPS: u32 = 64;

/// The range model a configuration chooses (`[phase_a.flat_site] range_model`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "snake_case"))]
pub enum RangeModel {
    /// The paper's constant a of Eq. 20 ([`ThrustModel::Constant`]).
    Eq20,
    /// Mass depletion ([`ThrustModel::MassDepletion`]).
    #[default]
    MassDepletion,
}

/// One fixed-downrange problem in the locally-flat frame of sample k (model §13): the
/// free-range problem of [`crate::guidance::phase_a::flat`] (the state at t_k, g, the thrust acceleration and the
/// hover target) and the site.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatSiteProblem {
    /// The free-range problem of the same state (paper Eqs. 3-5): x0, v_x0, v_y0, g, the hover
    /// target x_f, v_y,f, and the thrust acceleration `a` (> 0): the constant one, or the one at
    /// t_k ([`ThrustModel`]).
    pub problem: FlatProblem,
    /// Downrange of the site's hover point at t_k in the flat frame, m (y(0) = 0): with the site
    /// at inertial angle xi_site(t) (model §13), y_f = (R_M + H_int) (xi_site(t_k) - xi_k).
    pub y_f: f64,
    /// Rate at which the site's downrange grows with the arrival time, m/s: the Moon turns the
    /// site, y_f(t_go) = y_f + y_f_rate t_go, y_f_rate = (R_M + H_int) omega_M (0: a site fixed in
    /// the frame).
    pub y_f_rate: f64,
    /// The range model.
    pub thrust: ThrustModel,
    /// Whether gravity is relieved by the curvature of the flight ([`FlatSiteProblem`]'s
    /// `gravity`: g - v_y^2 / x0 with v_y linear over the arc) rather than the paper's constant g.
    pub curvature: bool,
}

/// Gravity's share of the state (see `FlatSiteProblem::gravity`).
#[derive(Debug, Clone, Copy)]
struct Gravity {
    pos: f64,
    vel: f64,
    dpos: f64,
    dvel: f64,
}

/// Unknowns of the four equations in primer form: p(t) = (sin phi - l1 t, cos phi - l2 t).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatSiteGuess {
    /// Direction angle of the primer at t_k, from y towards x, rad (p(0) = (sin phi, cos phi)).
    pub phi: f64,
    /// Rate of the primer's x component, 1/s.
    pub l1: f64,
    /// Rate of the primer's y component, 1/s.
    pub l2: f64,
    /// Time to go, s.
    pub t_go: f64,
}

/// Solver settings of the fixed-downrange flat law (`[phase_a.flat_site]`).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct FlatSiteSettings {
    /// Convergence tolerance on the max-abs residual (m and m/s) (1e-3: the flat model's end
    /// state to a millimetre, far below the range model's own error, the arc re-solved at the
    /// next sample; test `site_closed_loop` flies the same phase (a), miss and propellant to the
    /// figures above as at the free-range law's 1e-9, and the polishing Newton step is spared).
    pub tolerance: f64,
    /// Maximum Newton iterations per start (50).
    pub max_iterations: u32,
    /// The range model (`"mass_depletion"`; `"eq20"`: the paper's constant a).
    pub range_model: RangeModel,
    /// Segments of the mass-depletion model, n (1: Richardson's extrapolation over 1 and 2
    /// segments, two closed forms per evaluation). Measured in closed loop (test
    /// `site_closed_loop`, a site 2 km beyond the free-range end): n = 1 flies phase (a) in
    /// 364.97 s and 575.4 kg, n = 2 and 4 in 364.75 s and 575.1 kg, all within 3 cm of the site.
    pub segments: u32,
    /// Whether the flat frame's gravity is relieved by the curvature of the flight
    /// ([`FlatSiteProblem::curvature`]; true).
    pub curvature: bool,
    /// Steps of the continuation in the site from the free-range solution, the last start (8).
    pub continuation_steps: u32,
}

impl Default for FlatSiteSettings {
    /// Tolerance 1e-3 m and m/s, 50 iterations, the mass-depletion range model on 1 segment
    /// (extrapolated with 2) with the curvature term, a continuation of 8 steps.
    fn default() -> Self {
        FlatSiteSettings {
            tolerance: 1e-3,
            max_iterations: 50,
            range_model: RangeModel::MassDepletion,
            segments: 1,
            curvature: true,
            continuation_steps: 8,
        }
    }
}

/// The fixed-downrange flat law: settings plus `solve`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct FlatSiteGuidance {
    /// Settings.
    pub settings: FlatSiteSettings,
}

/// Flat state (x, y, v_x, v_y) some time after t_k.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlatSiteState {
    /// x, m.
    pub x: f64,
    /// y, m (0 at t_k).
    pub y: f64,
    /// v_x, m/s.
    pub vx: f64,
    /// v_y, m/s.
    pub vy: f64,
}

/// Segments a [`Stage`] keeps: the default range model's (1 segment extrapolated with 2, flown
/// as 2 weighted segments).
const STAGED_SEGMENTS: usize = 2;

/// One segment of an evaluation without the Jacobian, kept for it: the closed form's values,
/// the primer at the segment's start, the mean thrust acceleration and its t-derivative.
#[derive(Debug, Clone, Copy)]
struct StagedSegment {
    arc: Arc,
    start: [f64; 2],
    aj: f64,
    daj: f64,
}

/// What [`FlatSiteProblem::residuals_kept`] keeps of an evaluation for its Jacobian
/// ([`FlatSiteProblem::jacobian_kept`]).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stage {
    /// The point, and (sin phi, cos phi) of its primer.
    u: FlatSiteGuess,
    primer: (f64, f64),
    /// Gravity's share at t_go (with its t_go derivatives).
    gravity: Gravity,
    /// The primer's line in its turned axes, where the segments are kept.
    line: Option<Line>,
    /// Whether every segment fitted (otherwise the Jacobian is evaluated afresh).
    complete: bool,
    /// Segment j of the flown grid ([`FlatSiteProblem::flown_segments`]) at j.
    segments: [Option<StagedSegment>; STAGED_SEGMENTS],
}

impl Stage {
    /// A stage that holds no evaluation yet.
    pub(crate) const EMPTY: Stage = Stage {
        u: FlatSiteGuess { phi: f64::NAN, l1: f64::NAN, l2: f64::NAN, t_go: f64::NAN },
        primer: (f64::NAN, f64::NAN),
        gravity: Gravity { pos: f64::NAN, vel: f64::NAN, dpos: f64::NAN, dvel: f64::NAN },
        line: None,
        complete: false,
        segments: [None; STAGED_SEGMENTS],
    };

    /// `stage`, where it keeps the segments.
    fn kept(stage: Option<&mut Stage>) -> Option<&mut Stage> {
        stage.filter(|st| st.complete)
    }
}

impl ThrustModel {
    /// Checks the model; errors name `thrust.exhaust_velocity` (finite, > 0) and
    /// `thrust.segments` (1 to [`MAX_SEGMENTS`]).
    pub fn validate(&self) -> Result<(), GncError> {
        if let ThrustModel::MassDepletion { exhaust_velocity, segments } = *self {
            GncError::positive("thrust.exhaust_velocity", exhaust_velocity)?;
            GncError::count("thrust.segments", segments, 1..=MAX_SEGMENTS, "in [1, 64]")?;
        }
        Ok(())
    }

    /// Segments of the arc (1 for a constant a).
    pub fn segments(&self) -> u32 {
        match self {
            ThrustModel::Constant => 1,
            ThrustModel::MassDepletion { segments, .. } => *segments,
        }
    }
}

impl FlatSiteProblem {
    /// The free-range problem of the same state ([`crate::guidance::phase_a::flat`]), with the same `a`
    /// ([`FlatSiteProblem::problem`]).
    pub fn free_range(&self) -> FlatProblem {
        self.problem
    }

    /// Checks the fields, naming the first bad one: those of [`FlatProblem::validate`], `y_f`
    /// and `y_f_rate` finite, and [`ThrustModel::validate`].
    pub fn validate(&self) -> Result<(), GncError> {
        self.problem.validate()?;
        GncError::finite("y_f", self.y_f)?;
        GncError::finite("y_f_rate", self.y_f_rate)?;
        self.thrust.validate()
    }

    /// The mean thrust acceleration of segment j of `n` over an arc of `t` seconds and its
    /// derivative with respect to t; `None` where the engine would burn out first.
    fn segment_acceleration(&self, j: u32, n: u32, t: f64) -> Option<(f64, f64)> {
        match self.thrust {
            ThrustModel::Constant => Some((self.problem.a, 0.0)),
            ThrustModel::MassDepletion { exhaust_velocity: c, .. } => {
                let h = t / f64::from(n);
                let q0 = c - self.problem.a * h * f64::from(j);
                let q1 = q0 - self.problem.a * h;
                if q1.is_nan() || q1 <= 0.0 {
                    return None;
                }
                let aj = -(c / h) * libm::log1p(-self.problem.a * h / q0);
                // d a_j / d h = -a_j / h + c^2 a / (h q0 q1), h = t / n.
                let daj = (-aj / h + c * c * self.problem.a / (h * q0 * q1)) / f64::from(n);
                Some((aj, daj))
            }
        }
    }

    /// The thrust's contribution to the state at `t` (position and velocity changes, no gravity
    /// or initial velocity) under the primer of `u`, and with `JAC` its Jacobian (rows x, y,
    /// v_x, v_y; columns phi, l1, l2, t; zero without `JAC`): the same changes to the bit either
    /// way. Without `JAC`, the segments are kept in `stage` where given and where they fit
    /// ([`STAGED_SEGMENTS`]; `stage.complete` says whether they did). `None` where the closed
    /// form is not defined.
    fn thrust_arc<const JAC: bool>(
        &self,
        u: &FlatSiteGuess,
        t: f64,
        mut stage: Option<&mut Stage>,
    ) -> Option<([f64; 4], [[f64; 4]; 4])> {
        let primer = libm::sincos(u.phi);
        let flown = self.flown_segments();
        if let Some(st) = stage.as_deref_mut() {
            st.primer = primer;
            st.complete = flown as usize <= STAGED_SEGMENTS;
        }
        self.thrust_arc_on::<JAC>(u, primer, t, flown, Stage::kept(stage))
    }

    /// Segments the closed form is evaluated on: n for a constant a, 2n for the mass depletion
    /// (its extrapolation weighs the 2n segments, [`FlatSiteProblem::segment_weights`]).
    fn flown_segments(&self) -> u32 {
        match self.thrust {
            ThrustModel::Constant => 1,
            ThrustModel::MassDepletion { segments, .. } => 2 * segments,
        }
    }

    /// The weights (and their t-derivatives) of segments `j` and `j + 1` (`j` even) of the
    /// `flown` equal segments of an arc of `t` seconds; `None` where the engine would burn out
    /// first.
    ///
    /// A constant a weighs every segment by a. The mass depletion's Richardson extrapolation
    /// (4 D_2n - D_n) / 3 is linear in the segments' accelerations, and segment i of the n-grid
    /// is segments 2i and 2i + 1 of the 2n-grid flown at the mean of their two accelerations
    /// (the exact mean of a(t) over segment i), so the extrapolation is the 2n-grid flown at
    /// w_k = (4 a_k - b_k) / 3, b_k that mean: 2n closed forms per evaluation, not 3n.
    #[inline(always)]
    fn segment_weights(&self, j: u32, flown: u32, t: f64) -> Option<[(f64, f64); 2]> {
        if self.thrust == ThrustModel::Constant {
            return Some([(self.problem.a, 0.0); 2]);
        }
        let (a0, da0) = self.segment_acceleration(j, flown, t)?;
        let (a1, da1) = self.segment_acceleration(j + 1, flown, t)?;
        let (b, db) = (0.5 * (a0 + a1), 0.5 * (da0 + da1));
        Some([(richardson(b, a0), richardson(db, da0)), (richardson(b, a1), richardson(db, da1))])
    }

    /// [`FlatSiteProblem::thrust_arc`] on `n` equal segments ([`FlatSiteProblem::flown_segments`]),
    /// `(sin phi, cos phi)` = `primer`; without `JAC`, the line and segment j kept in `kept` where
    /// given.
    fn thrust_arc_on<const JAC: bool>(
        &self,
        u: &FlatSiteGuess,
        primer: (f64, f64),
        t: f64,
        n: u32,
        mut kept: Option<&mut Stage>,
    ) -> Option<([f64; 4], [[f64; 4]; 4])> {
        let (sp, cp) = primer;
        let a0 = [sp, cp];
        let b = [u.l1, u.l2];
        let nf = f64::from(n);
        let h = t / nf;
        let mut out = [0.0; 4];
        let mut jac = [[0.0; 4]; 4];
        let mut weights = [(0.0, 0.0); 2];
        // Every segment is on the same line; each starts where the last ended (its L3 and
        // sqrt(1 + L3^2) are the last one's end values).
        let line = line(a0, b)?;
        if let Some(st) = kept.as_deref_mut() {
            st.line = Some(line);
        }
        let (mut l3, mut rho0) = (line.l3, None);
        for j in 0..n {
            let jf = f64::from(j);
            let tj = h * jf;
            let start = [a0[0] - b[0] * tj, a0[1] - b[1] * tj];
            let lever = h * (nf - jf - 1.0);
            // The weights first: their log1p do not wait on the closed form's chain.
            if j % 2 == 0 {
                weights = self.segment_weights(j, n, t)?;
            }
            let (aj, daj) = weights[(j % 2) as usize];
            let arc = if JAC {
                let (arc, s) = segment_on(&line, l3, rho0, start, h)?;
                add_segment_jacobian(&mut jac, &s, primer, b, (aj, daj), j, n, h);
                arc
            } else {
                let arc = segment_values(&line, l3, rho0, h)?;
                if let Some(st) = kept.as_deref_mut() {
                    st.segments[j as usize] = Some(StagedSegment { arc, start, aj, daj });
                }
                arc
            };
            (l3, rho0) = arc.end();
            let (dp, dv) = (arc.dp, arc.dv);
            for i in 0..2 {
                out[i] += aj * (dp[i] + dv[i] * lever);
                out[2 + i] += aj * dv[i];
            }
        }
        Some((out, jac))
    }

    /// Residuals `(x - x_f, y - y_f(t_go), v_x, v_y - v_y,f)` at t_go (m, m, m/s, m/s) and their
    /// analytic Jacobian (columns phi, l1, l2, t_go). `None` where the closed form is not
    /// defined (the primer's line through the origin, or the engine burnt out).
    ///
    /// Worst case: one kernel of [`crate::guidance::phase_a::flat`] per flown segment of the range model
    /// ([`FlatSiteProblem::flown_segments`]: 2 by default).
    pub fn residuals_and_jacobian(&self, u: &FlatSiteGuess) -> Option<([f64; 4], [[f64; 4]; 4])> {
        let t = u.t_go;
        let (d, mut j) = self.thrust_arc::<true>(u, t, None)?;
        let gr = self.gravity(t, t);
        j[0][3] += self.problem.vx0 + gr.dpos;
        j[1][3] += self.problem.vy0 - self.y_f_rate;
        j[2][3] += gr.dvel;
        Some((self.targets(t, &d, &gr), j))
    }

    /// The residuals at t_go = `t` from the thrust's share `d` and gravity's `gr`.
    fn targets(&self, t: f64, d: &[f64; 4], gr: &Gravity) -> [f64; 4] {
        [
            (self.problem.x0 - self.problem.x_f) + (self.problem.vx0 * t + gr.pos + d[0]),
            (self.problem.vy0 * t - self.y_f_rate * t + d[1]) - self.y_f,
            self.problem.vx0 + gr.vel + d[2],
            (self.problem.vy0 - self.problem.vy_f) + d[3],
        ]
    }

    /// Gravity's share of x and v_x at `t` on an arc of `t_go` seconds, and their derivatives
    /// along t = t_go (the residuals' t_go column).
    ///
    /// Flat (`curvature` false): g constant, (-g t^2 / 2, -g t). With `curvature`, the effective
    /// radial gravity of the curved flight, g - v_y(t)^2 / x0 (the centrifugal relief, about g
    /// itself at orbital speed), with v_y taken linear from v_y0 to v_y,f over t_go:
    /// g_eff(tau) = g - (v_y0 + k tau)^2 / x0, k = (v_y,f - v_y0) / t_go, integrated exactly.
    fn gravity(&self, t: f64, t_go: f64) -> Gravity {
        let g = self.problem.g;
        if !self.curvature {
            return Gravity { pos: -0.5 * g * t * t, vel: -g * t, dpos: -g * t, dvel: -g };
        }
        const THIRD: f64 = 1.0 / 3.0;
        let v0 = self.problem.vy0;
        let it_go = 1.0 / t_go;
        let k = (self.problem.vy_f - v0) * it_go;
        let ir = 1.0 / self.problem.x0;
        let (t2, t3) = (t * t, t * t * t);
        let vel = -g * t + (v0 * v0 * t + v0 * k * t2 + k * k * t3 * THIRD) * ir;
        let pos =
            -0.5 * g * t2 + (0.5 * v0 * v0 * t2 + v0 * k * t3 * THIRD + 0.25 * THIRD * k * k * t2 * t2) * ir;
        let g_eff = g - (v0 + k * t) * (v0 + k * t) * ir;
        // d/dt_go at t = t_go: the partial in t, plus the partial in k times dk/dt_go = -k / t_go.
        let dk = -k * it_go;
        let dvel = -g_eff + (v0 * t2 + 2.0 * THIRD * k * t3) * ir * dk;
        let dpos = vel + (v0 * t3 * THIRD + 0.5 * THIRD * k * t2 * t2) * ir * dk;
        Gravity { pos, vel, dpos, dvel }
    }

    /// Residuals of [`FlatSiteProblem::residuals_and_jacobian`], to the same bits, without the
    /// Jacobian (about half the work).
    pub fn residuals(&self, u: &FlatSiteGuess) -> Option<[f64; 4]> {
        let t = u.t_go;
        let (d, _) = self.thrust_arc::<false>(u, t, None)?;
        Some(self.targets(t, &d, &self.gravity(t, t)))
    }

    /// [`FlatSiteProblem::residuals`], keeping in `stage` what their Jacobian needs.
    pub(crate) fn residuals_kept(&self, u: &FlatSiteGuess, stage: &mut Stage) -> Option<[f64; 4]> {
        let t = u.t_go;
        stage.u = *u;
        stage.gravity = self.gravity(t, t);
        let (d, _) = self.thrust_arc::<false>(u, t, Some(stage))?;
        Some(self.targets(t, &d, &stage.gravity))
    }

    /// The Jacobian of [`FlatSiteProblem::residuals_and_jacobian`] at `u`, to the same bits, from
    /// `stage` where it holds `u`'s evaluation ([`FlatSiteProblem::residuals_kept`]; the closed
    /// form's derivatives only), else evaluated afresh.
    pub(crate) fn jacobian_kept(&self, u: &FlatSiteGuess, stage: &Stage) -> Option<[[f64; 4]; 4]> {
        let same = |a: &FlatSiteGuess, b: &FlatSiteGuess| {
            [a.phi, a.l1, a.l2, a.t_go].map(f64::to_bits) == [b.phi, b.l1, b.l2, b.t_go].map(f64::to_bits)
        };
        if !(stage.complete && same(u, &stage.u)) {
            return self.residuals_and_jacobian(u).map(|(_, j)| j);
        }
        let t = u.t_go;
        let primer = stage.primer;
        let b = [u.l1, u.l2];
        let n = self.flown_segments();
        let h = t / f64::from(n);
        let line = stage.line?;
        let mut j = [[0.0; 4]; 4];
        for (i, kept) in (0..n).zip(&stage.segments) {
            let k = kept.as_ref()?;
            let s = segment_of(&line, &k.arc, k.start, h)?;
            add_segment_jacobian(&mut j, &s, primer, b, (k.aj, k.daj), i, n, h);
        }
        let gr = stage.gravity;
        j[0][3] += self.problem.vx0 + gr.dpos;
        j[1][3] += self.problem.vy0 - self.y_f_rate;
        j[2][3] += gr.dvel;
        Some(j)
    }

    /// State `t` seconds after t_k under the primer of `u` (the range model's segments spread
    /// over [0, t]). `None` where the closed form is not defined.
    pub fn state(&self, u: &FlatSiteGuess, t: f64) -> Option<FlatSiteState> {
        let (d, _) = self.thrust_arc::<false>(u, t, None)?;
        let gr = self.gravity(t, u.t_go);
        Some(FlatSiteState {
            x: self.problem.x0 + (self.problem.vx0 * t + gr.pos + d[0]),
            y: self.problem.vy0 * t + d[1],
            vx: self.problem.vx0 + gr.vel + d[2],
            vy: self.problem.vy0 + d[3],
        })
    }

    /// The lowest x (radius, m) of the arc of `u` before its end and when, `(x_min, t)`, over the
    /// `nodes - 1` times t_go i / nodes inside (0, t_go) and x0 at t_k: the dive check of model
    /// §13.3 (an arc stretched to a far site from a start that sinks has no altitude constraint
    /// and may dive below the hover point before its end; the end of a solution is the hover
    /// point, within the solver's tolerance, and is not evaluated). `None` where the closed form
    /// is not defined.
    ///
    /// Worst case: `nodes - 1` evaluations of [`FlatSiteProblem::state`].
    pub fn lowest_radius(&self, u: &FlatSiteGuess, nodes: u32) -> Option<(f64, f64)> {
        let mut best = (self.problem.x0, 0.0);
        for i in 1..nodes {
            let t = u.t_go * f64::from(i) / f64::from(nodes);
            let x = self.state(u, t)?.x;
            if x < best.0 {
                best = (x, t);
            }
        }
        Some(best)
    }

    /// Rounding floor of the residuals at `t_go`: `(x, y, velocity)` (see
    /// [`FlatProblem::rounding_floor`]; the downrange one sums |y_f|, |v_y0| t_go and
    /// (g + a_max) t_go^2 / 2).
    pub fn rounding_floor(&self, t_go: f64) -> (f64, f64, f64) {
        let (fx, fv) = self.problem.rounding_floor(t_go);
        let acc = self.problem.g + self.problem.a;
        let fy = f64::EPSILON
            * (self.y_f.abs()
                + (self.problem.vy0.abs() + self.y_f_rate.abs()) * t_go
                + 0.5 * acc * t_go * t_go);
        // The mass-depletion model's acceleration grows over the arc: bound it by twice a.
        let k = if matches!(self.thrust, ThrustModel::MassDepletion { .. }) { 2.0 } else { 1.0 };
        (k * fx, k * fy, k * fv)
    }
}

/// Richardson's extrapolation of a range model's value on n and 2n segments (or of the share of
/// one segment of the 2n-grid, [`FlatSiteProblem::segment_weights`]): the piecewise-constant
/// model's error goes as 1/n^2.
#[inline]
fn richardson(on_n: f64, on_2n: f64) -> f64 {
    (4.0 * on_2n - on_n) / 3.0
}

/// Adds segment `j` of `n` (of `h` seconds, the thrust acceleration's mean and its t-derivative
/// `acc`) to the Jacobian of the thrust's contribution ([`FlatSiteProblem::thrust_arc`]), for the
/// primer p(tau) = (sin phi, cos phi) - b tau, `primer` = (sin phi, cos phi).
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn add_segment_jacobian(
    jac: &mut [[f64; 4]; 4],
    s: &Segment,
    primer: (f64, f64),
    b: [f64; 2],
    acc: (f64, f64),
    j: u32,
    n: u32,
    h: f64,
) {
    let (sp, cp) = primer;
    let (aj, daj) = acc;
    let a_phi = [cp, -sp];
    let nf = f64::from(n);
    let jf = f64::from(j);
    let tj = h * jf;
    let lever = h * (nf - jf - 1.0);
    let mv =
        |m: &[[f64; 2]; 2], v: [f64; 2]| [m[0][0] * v[0] + m[0][1] * v[1], m[1][0] * v[0] + m[1][1] * v[1]];
    let dlever = (nf - jf - 1.0) / nf;
    // d/dt of the segment's start primer (-B j / n) and length (1 / n).
    let db_t = [-b[0] * jf / nf, -b[1] * jf / nf];
    let dv_t = {
        let m = mv(&s.dv_da, db_t);
        [m[0] + s.u_end[0] / nf, m[1] + s.u_end[1] / nf]
    };
    let dp_t = {
        let m = mv(&s.dp_da, db_t);
        [m[0] + s.dv[0] / nf, m[1] + s.dv[1] / nf]
    };
    let dv_phi = mv(&s.dv_da, a_phi);
    let dp_phi = mv(&s.dp_da, a_phi);
    for i in 0..2 {
        // Velocity rows.
        let jv = &mut jac[2 + i];
        jv[0] += aj * dv_phi[i];
        for m in 0..2 {
            jv[1 + m] += aj * (s.dv_db[i][m] - tj * s.dv_da[i][m]);
        }
        jv[3] += daj * s.dv[i] + aj * dv_t[i];
        // Position rows.
        let jp = &mut jac[i];
        jp[0] += aj * (dp_phi[i] + dv_phi[i] * lever);
        for m in 0..2 {
            let dp_b = s.dp_db[i][m] - tj * s.dp_da[i][m];
            let dv_b = s.dv_db[i][m] - tj * s.dv_da[i][m];
            jp[1 + m] += aj * (dp_b + dv_b * lever);
        }
        jp[3] += daj * (s.dp[i] + s.dv[i] * lever) + aj * (dp_t[i] + dv_t[i] * lever + s.dv[i] * dlever);
    }
}

impl FlatSiteGuess {
    /// Checks the guess; errors name `guess.phi`, `guess.l1`, `guess.l2` (finite) and
    /// `guess.t_go` (finite and > 0).
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::finite("guess.phi", self.phi)?;
        GncError::finite("guess.l1", self.l1)?;
        GncError::finite("guess.l2", self.l2)?;
        GncError::positive("guess.t_go", self.t_go)?;
        Ok(())
    }

    /// The free-range solution in primer form: p(0) along (L3, 1), (l1, l2) = (L1, 0) / |(L3, 1)|.
    pub fn from_free_range(s: &FlatSolution) -> Self {
        let n = libm::hypot(s.lambda3, 1.0);
        FlatSiteGuess { phi: libm::atan2(s.lambda3, 1.0), l1: s.lambda1 / n, l2: 0.0, t_go: s.t_go }
    }

    /// The paper's scaling (L1, L2, L3) = (l1, l2, sin phi) / cos phi: thrust along
    /// -(L3 - L1 t, 1 - L2 t) / norm. `None` where lambda_vy(0) = cos phi <= 0, where that scaling
    /// reverses the thrust.
    pub fn paper_scaling(&self) -> Option<(f64, f64, f64)> {
        let (s, c) = libm::sincos(self.phi);
        (c > 0.0).then(|| (self.l1 / c, self.l2 / c, s / c))
    }
}

impl FlatSiteSettings {
    /// Reports every setting out of its bound, naming the field: `tolerance > 0`,
    /// `max_iterations >= 1`, `segments` in [1, 64], `continuation_steps` in [1, 64].
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        newton::check_settings(report, self.tolerance, self.max_iterations);
        GncError::check_count(report, "segments", self.segments, 1..=MAX_SEGMENTS, "in [1, 64]");
        GncError::check_count(
            report,
            "continuation_steps",
            self.continuation_steps,
            1..=MAX_CONTINUATION_STEPS,
            "in [1, 64]",
        );
    }

    /// The first violation [`FlatSiteSettings::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }

    /// The range model of these settings for a vehicle of `thrust` (N), `mass` (kg) and
    /// `exhaust_velocity` (m/s) guided every `dt` s: `(a, model)` to put in a
    /// [`FlatSiteProblem`] (Eq. 20's mean over `dt` and [`ThrustModel::Constant`], or T / m and
    /// [`ThrustModel::MassDepletion`]). Errors name the argument.
    pub fn thrust_model(
        &self,
        thrust: f64,
        mass: f64,
        exhaust_velocity: f64,
        dt: f64,
    ) -> Result<(f64, ThrustModel), GncError> {
        let eq20 = mean_thrust_acceleration(thrust, mass, exhaust_velocity, dt)?;
        Ok(match self.range_model {
            RangeModel::Eq20 => (eq20, ThrustModel::Constant),
            RangeModel::MassDepletion => {
                (thrust / mass, ThrustModel::MassDepletion { exhaust_velocity, segments: self.segments })
            }
        })
    }

    /// The most residual/Jacobian evaluations one [`FlatSiteGuidance::solve`] can spend:
    /// `(2 + 3 continuation_steps) (1 + 33 max_iterations)` (the warm start, the free-range start
    /// and at most 3 K solves of the homotopy, each one Newton solve of at most `max_iterations`
    /// iterations of at most 33 evaluations), plus the two free-range solves of the starts (bounded by
    /// [`crate::FlatSolverSettings::max_evaluations`], counted apart: they evaluate the
    /// free-range closed form).
    pub const fn max_evaluations(&self) -> u64 {
        (2 + solver::HOMOTOPY_SOLVES_PER_STEP as u64 * self.continuation_steps as u64)
            * solver::METHOD_ONE_START.max_evaluations(self.max_iterations)
    }
}

impl FlatSiteGuidance {
    /// Guidance with the given settings.
    pub const fn new(settings: FlatSiteSettings) -> Self {
        FlatSiteGuidance { settings }
    }

    /// Solves the fixed-downrange problem from `guess` (warm start) or, when `None` or when it
    /// fails, from the free-range solution of the same state, then by continuation in the site
    /// from that solution.
    ///
    /// Converged when each residual is within `max(tolerance, 4 ulps of its largest term)`, or,
    /// where no step lowers the merit any more, within 64 ulps.
    ///
    /// Worst case: at most [`FlatSiteSettings::max_evaluations`] evaluations of
    /// [`FlatSiteProblem::residuals_and_jacobian`], plus two free-range solves. No allocation,
    /// no recursion.
    ///
    /// Errors: [`GuidanceError::InvalidInput`] naming the argument;
    /// [`GuidanceError::NoConvergence`] when no start converges; [`GuidanceError::Diverged`]
    /// when there is no usable start (no warm start and no free-range solution). Never panics,
    /// never returns a non-finite solution.
    pub fn solve(
        &self,
        p: &FlatSiteProblem,
        guess: Option<FlatSiteGuess>,
    ) -> Result<FlatSiteSolution, GuidanceError> {
        p.validate()?;
        self.settings.validate()?;
        if let Some(g) = &guess {
            g.validate()?;
        }
        solver::solve(self, p, guess)
    }

    /// [`FlatSiteGuidance::solve`], and where the fixed-downrange problem has no solution the
    /// free-range law's ([`FlatGuidance`] with `flat`, warm from `free_guess`) in primer form with
    /// `free_range = true`. Errors only for invalid input or when both laws fail (the free-range
    /// law's error).
    pub fn solve_or_free_range(
        &self,
        p: &FlatSiteProblem,
        guess: Option<FlatSiteGuess>,
        flat: &FlatGuidance,
        free_guess: Option<crate::guidance::phase_a::flat::FlatGuess>,
    ) -> Result<FlatSiteSolution, GuidanceError> {
        match self.solve(p, guess) {
            Ok(s) => Ok(s),
            Err(GuidanceError::InvalidInput(e)) => Err(GuidanceError::InvalidInput(e)),
            Err(_) => {
                let s = flat.solve(&p.free_range(), free_guess)?;
                let g = FlatSiteGuess::from_free_range(&s);
                Ok(FlatSiteSolution {
                    phi: g.phi,
                    l1: g.l1,
                    l2: 0.0,
                    t_go: s.t_go,
                    iterations: s.iterations,
                    evaluations: s.evaluations,
                    residual: s.residual,
                    free_range: true,
                })
            }
        }
    }
}

#[cfg(test)]
mod tests;
