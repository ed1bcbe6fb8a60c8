//! The raise (model §13.4): a start that sinks reaches the latest-ignition floor before the
//! site comes within the reach of its braking arc, and an arc stretched to the site from there
//! has no altitude constraint and dives. Instead of braking, the flight computer burns with the
//! thrust along the local vertical until the sink is arrested, then coasts again under the
//! ignition rules: the vertical burn leaves the horizontal velocity nearly as it was, and the
//! braking arc from the level state that follows does not dip.
//!
//! - When: the raise ahead ([`crate::guidance::coast::ignition::CoastGuidance`]) starts it during the coast, at
//!   the sample where a raise started then ([`raised`]) would leave the site within two
//!   samples' advance of the ignition margin, once the coast is found to reach the floor before
//!   the site comes within reach; a latest ignition that comes first starts it too.
//! - How long: predicted at each phase (a) sample and flown between samples, until the sink's
//!   arrest (v_r at `end_v_r_m_s`, [`raised`]), or earlier where the site would otherwise come
//!   nearer than one sample's advance beyond the ignition margin (the excess interpolated
//!   between now and the arrest; the coast after the raise is the slew's time). The raise's
//!   end is a phase (a) sample of its own, where the flight computer cuts the engine and
//!   coasts ([`RaiseSolution`]). A raise still in progress after `max_s` gives the site up.
//!
//! No allocation; constant work.

use crate::error::GncError;
use crate::guidance::phase_a::optimal::OptimalProblem;
use crate::measurement::DescentMeasurement;
use crate::numerics::math::AttitudeCommand;

/// The raise's parameters (`[target.raise_burn]` in a configuration, model §13.4).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct RaiseParams {
    /// The longest raise, s (finite, >= 0; 0: no raise, a latest ignition gives the site up;
    /// 60: a sink of 200 m/s is arrested in about 55 s at the paper's thrust, 3.6 m/s^2 up).
    pub max_s: f64,
    /// The raise ends once the radial velocity is at least this, m/s (finite, >= 0; 0).
    pub end_v_r_m_s: f64,
}

impl Default for RaiseParams {
    /// A raise of at most 60 s, ended once the vehicle no longer sinks.
    fn default() -> Self {
        RaiseParams { max_s: 60.0, end_v_r_m_s: 0.0 }
    }
}

impl RaiseParams {
    /// Reports every parameter out of its bound, naming the field (each finite and >= 0).
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_non_negative(report, "max_s", self.max_s);
        GncError::check_non_negative(report, "end_v_r_m_s", self.end_v_r_m_s);
    }

    /// The first violation [`RaiseParams::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }

    /// Whether a latest ignition can raise (`max_s > 0`).
    pub fn enabled(&self) -> bool {
        self.max_s > 0.0
    }
}

/// The raise in force from a phase (a) sample: the thrust along the local vertical.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RaiseSolution {
    /// The local frame's rate at the sample, v_t / r, rad/s.
    pub xi_rate: f64,
    /// The burn's end as planned at the sample, s after it (a phase (a) sample there).
    pub t_go: f64,
}

impl RaiseSolution {
    /// The raise from measurement `m` for `t_go` s. Errors name a value out of its bound
    /// (`t_go` finite and > 0).
    pub fn new(m: &DescentMeasurement, t_go: f64) -> Result<Self, GncError> {
        GncError::positive("t_go", t_go)?;
        Ok(RaiseSolution { xi_rate: m.v_t / m.r, t_go })
    }

    /// Commanded attitude `tau` seconds after the sample at right ascension `xi_k`: x_b on the
    /// local vertical, psi = xi_k + (v_t / r) tau.
    pub fn attitude_command(&self, xi_k: f64, tau: f64) -> AttitudeCommand {
        AttitudeCommand { psi: xi_k + self.xi_rate * tau, psi_dot: self.xi_rate, psi_ddot: 0.0 }
    }
}

/// The state at the end of a raise started from `problem`'s ([`raised`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Raised {
    /// The problem from the state and mass at the sink's arrest.
    pub problem: OptimalProblem,
    /// The central angle travelled, rad.
    pub dxi: f64,
    /// The raise's duration, s.
    pub duration: f64,
}

/// Longest RK4 step of [`raised`], s.
pub const RAISE_STEP: f64 = 1.0;
/// Regula falsi iterations of [`raised`]'s last step (v_r is nearly linear in time: the first
/// interpolation is within 1e-3 m/s, each iteration gains about three orders).
pub const CROSSING_ITERATIONS: u32 = 3;

/// The raise flown from `problem`'s state and mass in the flight software's point mass (model
/// §12 with J2, the thrust along r_hat: dv_r/dt = v_t^2 / r - mu / r^2 - J2 term + T / m,
/// dv_t/dt = -v_r v_t / r, dm/dt = -T / c), RK4 in steps of [`RAISE_STEP`], the last one cut
/// where v_r reaches `end_v_r_m_s` (regula falsi on its length). `None` when the sink is not
/// arrested within `max_s`, or either parameter is not finite.
///
/// Worst case: ceil(max_s / RAISE_STEP) + 1 + [`CROSSING_ITERATIONS`] RK4 steps.
pub fn raised(problem: &OptimalProblem, params: &RaiseParams) -> Option<Raised> {
    if !(params.max_s.is_finite() && params.end_v_r_m_s.is_finite()) {
        return None;
    }
    let p = problem;
    let end = params.end_v_r_m_s;
    let f = |y: &[f64; 5]| {
        let [r, vr, vt, _, m] = *y;
        let ir = 1.0 / r;
        let j2 = 1.5 * p.mu * p.radius * p.radius * p.j2 * ir * ir * ir * ir;
        [
            vr,
            vt * vt * ir - p.mu * ir * ir - j2 + p.thrust / m,
            -vr * vt * ir,
            vt * ir,
            -p.thrust / p.exhaust_velocity,
        ]
    };
    let step = |y: &[f64; 5], h: f64| -> [f64; 5] {
        let k1 = f(y);
        let k2 = f(&core::array::from_fn(|i| y[i] + 0.5 * h * k1[i]));
        let k3 = f(&core::array::from_fn(|i| y[i] + 0.5 * h * k2[i]));
        let k4 = f(&core::array::from_fn(|i| y[i] + h * k3[i]));
        core::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
    };
    let mut y = [p.r0, p.v_r0, p.v_t0, 0.0, p.m0];
    let mut t = 0.0;
    if y[1] < end {
        loop {
            let h = RAISE_STEP.min(params.max_s - t);
            if h <= 0.0 {
                return None;
            }
            let next = step(&y, h);
            if !next.iter().all(|v| v.is_finite()) || next[4] <= 0.0 {
                return None;
            }
            if next[1] >= end {
                // The crossing within the step, by regula falsi on the step's length.
                let (mut lo, mut hi, mut v_lo, mut v_hi) = (0.0, h, y[1], next[1]);
                let mut hc = h * (end - v_lo) / (v_hi - v_lo);
                let mut yc = step(&y, hc);
                for _ in 0..CROSSING_ITERATIONS {
                    if yc[1] < end {
                        (lo, v_lo) = (hc, yc[1]);
                    } else {
                        (hi, v_hi) = (hc, yc[1]);
                    }
                    if !(v_hi - v_lo).is_finite() || v_hi <= v_lo {
                        break;
                    }
                    hc = lo + (hi - lo) * (end - v_lo) / (v_hi - v_lo);
                    yc = step(&y, hc);
                }
                y = yc;
                t += hc;
                break;
            }
            y = next;
            t += h;
        }
    }
    let problem = OptimalProblem { r0: y[0], v_r0: y[1], v_t0: y[2], m0: y[4], ..*p };
    Some(Raised { problem, dxi: y[3], duration: t })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guidance::phase_a::optimal::TiltLimit;

    const MU: f64 = 4.902800066e12;
    const R_M: f64 = 1_737_400.0;

    fn problem(v_r: f64, thrust: f64) -> OptimalProblem {
        OptimalProblem {
            r0: R_M + 8_000.0,
            v_r0: v_r,
            v_t0: 1_690.0,
            m0: 1_283.0,
            mu: MU,
            radius: R_M,
            j2: 2.033e-4,
            thrust,
            exhaust_velocity: 3_000.0,
            r_f: R_M + 50.0,
            v_t_f: 4.6,
            tilt_limit: TiltLimit::NONE,
        }
    }

    /// The same raise integrated in 1 ms steps (explicit midpoint), to the arrest (the last
    /// step interpolated linearly).
    fn fine(p: &OptimalProblem) -> (f64, f64, f64, f64, f64) {
        let f = |y: [f64; 5]| {
            let [r, vr, vt, _, m] = y;
            let j2 = 1.5 * MU * R_M * R_M * 2.033e-4 / (r * r * r * r);
            [vr, vt * vt / r - MU / (r * r) - j2 + p.thrust / m, -vr * vt / r, vt / r, -p.thrust / 3_000.0]
        };
        let h = 1e-3;
        let (mut y, mut t) = ([p.r0, p.v_r0, p.v_t0, 0.0, p.m0], 0.0);
        while y[1] < 0.0 {
            let k1 = f(y);
            let k2 = f(core::array::from_fn(|i| y[i] + 0.5 * h * k1[i]));
            let next: [f64; 5] = core::array::from_fn(|i| y[i] + h * k2[i]);
            if next[1] >= 0.0 {
                let share = (0.0 - y[1]) / (next[1] - y[1]);
                t += h * share;
                y = core::array::from_fn(|i| y[i] + share * (next[i] - y[i]));
                break;
            }
            y = next;
            t += h;
        }
        (t, y[0], y[2], y[3], y[4])
    }

    #[test]
    fn the_raise_arrests_the_sink_as_integrated_finely() {
        let p = problem(-120.0, 4_000.0);
        let r = raised(&p, &RaiseParams::default()).unwrap();
        let (t, radius, v_t, dxi, _) = fine(&p);
        // RK4 in 1 s steps against a second-order method in 1 ms steps (its error ~1e-7 m).
        assert!((r.duration - t).abs() < 1e-6, "{} against {t}", r.duration);
        assert!(r.problem.v_r0.abs() < 1e-9, "{r:?}");
        assert!((r.problem.r0 - radius).abs() < 1e-3, "{} against {radius}", r.problem.r0);
        assert!((r.problem.v_t0 - v_t).abs() < 1e-6, "{} against {v_t}", r.problem.v_t0);
        assert!((r.dxi - dxi).abs() < 1e-10, "{} against {dxi}", r.dxi);
        // The mass falls linearly: RK4 is exact for it.
        assert!((r.problem.m0 - (1_283.0 - 4_000.0 / 3_000.0 * r.duration)).abs() < 1e-9);
        // Between the bounds of the net vertical acceleration at the start and at the end.
        let up = |m: f64| 4_000.0 / m - MU / (p.r0 * p.r0) + 1_690.0 * 1_690.0 / p.r0;
        assert!(r.duration > 120.0 / up(r.problem.m0) * 0.98 && r.duration < 120.0 / up(1_283.0) * 1.02);
        // Everything else is the problem's.
        assert_eq!((r.problem.thrust, r.problem.r_f, r.problem.mu), (p.thrust, p.r_f, p.mu));
    }

    #[test]
    fn a_raise_that_cannot_arrest_the_sink_in_max_s_has_no_end() {
        let p = problem(-120.0, 4_000.0);
        let short = RaiseParams { max_s: 20.0, ..RaiseParams::default() };
        assert_eq!(raised(&p, &short), None);
        let nan = RaiseParams { max_s: f64::NAN, ..RaiseParams::default() };
        assert_eq!(raised(&p, &nan), None);
        // Too weak to rise at all.
        assert_eq!(raised(&problem(-120.0, 100.0), &RaiseParams::default()), None);
        // Rising already: no raise, the state as it is.
        let up = raised(&problem(3.0, 4_000.0), &RaiseParams::default()).unwrap();
        assert_eq!((up.duration, up.dxi, up.problem), (0.0, 0.0, problem(3.0, 4_000.0)));
    }

    #[test]
    fn the_raise_points_the_thrust_up() {
        let m = DescentMeasurement {
            r: R_M + 8_000.0,
            v_r: -120.0,
            v_t: 1_690.0,
            xi: 0.1,
            psi: 0.1,
            psi_dot: 0.0,
            mass: 1_283.0,
        };
        let s = RaiseSolution::new(&m, 12.5).unwrap();
        assert_eq!(s.t_go, 12.5);
        let c = s.attitude_command(m.xi, 2.0);
        assert!((c.psi - (m.xi + 2.0 * 1_690.0 / m.r)).abs() < 1e-15, "{c:?}");
        assert_eq!((c.psi_dot, c.psi_ddot), (1_690.0 / m.r, 0.0));
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert_eq!(RaiseSolution::new(&m, bad).unwrap_err().name, "t_go");
        }
    }

    #[test]
    fn bad_parameters_are_named() {
        for (p, name) in [
            (RaiseParams { max_s: -1.0, ..RaiseParams::default() }, "max_s"),
            (RaiseParams { end_v_r_m_s: f64::INFINITY, ..RaiseParams::default() }, "end_v_r_m_s"),
        ] {
            assert_eq!(p.validate().unwrap_err().name, name);
        }
        assert!(!RaiseParams { max_s: 0.0, ..RaiseParams::default() }.enabled());
    }
}
