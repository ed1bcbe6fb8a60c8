//! A lower bound of the fixed-downrange arc's radius over its whole flight (model §13.3): the
//! dive check's first test, which clears an arc without evaluating its closed form.
//!
//! On the arc of the range model (the thrust acceleration w_j constant on each flown segment,
//! [`FlatSiteProblem::segment_weights`]; gravity g_eff(t) = g - (v_y0 + k t)^2 / x0 with
//! `curvature`, else g) the radial acceleration is
//!
//! ```text
//! x''(t) = f(t) = -w(t) p_x(t) / |p(t)| - g_eff(t),   p(t) = (sin phi - l1 t, cos phi - l2 t)
//! ```
//!
//! (the thrust along -p / |p|). On each of the equal intervals (aligned with the flown segments)
//! f is bounded below by L_i, exactly: the direction of a line's point seen from the origin
//! turns one way, so p_x / |p| is monotone between the times where p_y = 0 (where it is +-1),
//! and (v_y0 + k t)^2 between its zero and the ends. Integrated back from the end (x_f,
//! v_x = 0, which the solution meets within its tolerance), v_x(t) <= v(t_1) - L_i tau and
//! x(t) >= x(t_1) - v(t_1) tau + L_i tau^2 / 2, tau = t_1 - t: the least of that over each interval
//! bounds x there, and an interval whose bound falls below the floor is taken again on
//! [`CLEARANCE_SUBINTERVALS`] (the slack goes as the square of the interval's length). Arcs that come up
//! to the hover point from below (f < 0 at the end) or dip before it are not cleared; the
//! bound drifts below the arc as it goes back, so a long arc's first intervals may not be
//! either (the node check then decides, model §13.3).

use super::{FlatSiteGuess, FlatSiteProblem};

/// Least intervals of the bound (rounded up to a multiple of the flown segments, so that the
/// thrust acceleration is one constant on each): the bound's slack grows as the square of an
/// interval's length.
pub const CLEARANCE_INTERVALS: u32 = 8;

impl FlatSiteProblem {
    /// Whether the arc of `u` stays at or above `floor` (m of x) over all of [0, t_go], by the
    /// bound of this module: `true` proves it on the range model's arc, `false` says only that
    /// the bound could not (an arc that dips, or one too close to the floor for the bound's
    /// slack). `false` where the closed form is not defined.
    ///
    /// Worst case: max([`CLEARANCE_INTERVALS`], 2 [`super::MAX_SEGMENTS`]) intervals, one of
    /// them on [`CLEARANCE_SUBINTERVALS`] (the bound stops at the first below the floor): at most that
    /// many plus [`CLEARANCE_SUBINTERVALS`] + 2 evaluations of the primer (one square root each), no
    /// closed form.
    pub fn clears(&self, u: &FlatSiteGuess, floor: f64) -> bool {
        self.radius_bound(u, floor).is_some_and(|x| x >= floor)
    }

    /// The lower bound of x over the arc of `u`, m, from the end back to the first interval
    /// where it falls below `floor` (then that interval's); `None` where the closed form is not
    /// defined (the primer through the origin, the engine burnt out).
    pub fn radius_bound(&self, u: &FlatSiteGuess, floor: f64) -> Option<f64> {
        let t_go = u.t_go;
        let flown = self.flown_segments();
        let per_segment = CLEARANCE_INTERVALS.div_ceil(flown);
        let n = flown * per_segment;
        if t_go.is_nan() || t_go <= 0.0 {
            return None;
        }
        let arc = RadialAcceleration::new(self, u);
        let delta = t_go / f64::from(n);
        let mut pair = u32::MAX;
        let mut weights = [(0.0, 0.0); 2];
        // (x, v): a lower bound of x and an upper bound of v_x at t1, from the end (the hover
        // point, v_x = 0) back.
        let mut end = (self.problem.x_f, 0.0);
        let mut lowest = f64::INFINITY;
        let mut at1 = arc.at(t_go)?;
        for i in (0..n).rev() {
            let (t0, t1) = (delta * f64::from(i), delta * f64::from(i + 1));
            let j = i / per_segment;
            if j & !1 != pair {
                pair = j & !1;
                weights = self.segment_weights(pair, flown, t_go)?;
            }
            let w = weights[(j % 2) as usize].0;
            let at0 = arc.at(t0)?;
            let (mut low, mut start) = back(end, arc.lower(t0, t1, at0, at1, w)?, delta);
            if low < floor {
                // The bound's slack goes as the square of the interval: again on a finer grid.
                (low, start) = (f64::INFINITY, end);
                let h = delta / f64::from(CLEARANCE_SUBINTERVALS);
                let mut b1 = at1;
                for q in (0..CLEARANCE_SUBINTERVALS).rev() {
                    let (s0, s1) = (t0 + h * f64::from(q), t0 + h * f64::from(q + 1));
                    let b0 = if q == 0 { at0 } else { arc.at(s0)? };
                    let (l, next) = back(start, arc.lower(s0, s1, b0, b1, w)?, h);
                    (low, start, b1) = (low.min(l), next, b0);
                }
            }
            lowest = lowest.min(low);
            if lowest < floor {
                return Some(lowest);
            }
            (end, at1) = (start, at0);
        }
        Some(lowest)
    }
}

/// Subintervals of an interval whose bound falls below the floor.
pub const CLEARANCE_SUBINTERVALS: u32 = 8;

/// The radial acceleration's parts of one arc: the thrust's direction cosine -p_x / |p| and
/// g_eff, and the times where each turns.
struct RadialAcceleration {
    primer: (f64, f64),
    rate: (f64, f64),
    g: f64,
    curvature: bool,
    vy0: f64,
    k: f64,
    x0: f64,
    turn_p: f64,
    turn_g: f64,
}

impl RadialAcceleration {
    fn new(problem: &FlatSiteProblem, u: &FlatSiteGuess) -> Self {
        let p = &problem.problem;
        let primer = libm::sincos(u.phi);
        let k = (p.vy_f - p.vy0) / u.t_go;
        RadialAcceleration {
            primer,
            rate: (u.l1, u.l2),
            g: p.g,
            curvature: problem.curvature,
            vy0: p.vy0,
            k,
            x0: p.x0,
            // p_y = 0 (there -p_x / |p| = +-1), and v_y0 + k t = 0 (there g_eff = g).
            turn_p: if u.l2 != 0.0 { primer.1 / u.l2 } else { f64::NAN },
            turn_g: if problem.curvature && k != 0.0 { -p.vy0 / k } else { f64::NAN },
        }
    }

    /// (-p_x / |p|, g_eff) at t; `None` where p = 0.
    #[inline]
    fn at(&self, t: f64) -> Option<(f64, f64)> {
        let (px, py) = (self.primer.0 - self.rate.0 * t, self.primer.1 - self.rate.1 * t);
        let norm = libm::sqrt(px * px + py * py);
        if norm.is_nan() || norm <= 0.0 {
            return None;
        }
        let g = if self.curvature {
            let v = self.vy0 + self.k * t;
            self.g - v * v / self.x0
        } else {
            self.g
        };
        Some((-px / norm, g))
    }

    /// A lower bound of the radial acceleration over [t0, t1] under the thrust acceleration
    /// w, from its parts at the ends.
    #[inline]
    fn lower(&self, t0: f64, t1: f64, at0: (f64, f64), at1: (f64, f64), w: f64) -> Option<f64> {
        let mut rho = at0.0.min(at1.0);
        if self.turn_p > t0 && self.turn_p < t1 {
            rho = rho.min(self.at(self.turn_p)?.0);
        }
        let g = if self.turn_g > t0 && self.turn_g < t1 { self.g } else { at0.1.max(at1.1) };
        Some(w * rho - g)
    }
}

/// One interval of `delta` back from `end` = (a lower bound of x, an upper bound of v_x) under
/// the acceleration's lower bound `l`: the interval's lowest x and the bounds at its start.
#[inline]
fn back(end: (f64, f64), l: f64, delta: f64) -> (f64, (f64, f64)) {
    let (x, v) = end;
    (lowest_on(x, -v, l, delta), (x - v * delta + 0.5 * l * delta * delta, v - l * delta))
}

/// The least of x + v tau + l tau^2 / 2 over tau in [0, delta].
#[inline]
fn lowest_on(x: f64, v: f64, l: f64, delta: f64) -> f64 {
    let end = x + v * delta + 0.5 * l * delta * delta;
    let mut lowest = x.min(end);
    if l > 0.0 {
        let tau = -v / l;
        if tau > 0.0 && tau < delta {
            lowest = lowest.min(x + 0.5 * v * tau);
        }
    }
    lowest
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::guidance::phase_a::flat_site::tests::sweep_start;
    use crate::guidance::phase_a::flat_site::{FlatSiteGuidance, FlatSiteSettings, FlatSiteSolution};

    /// Solved site arcs of the shipped range model (mass depletion on 2 weighted segments,
    /// curvature) from starts at 2 to 15 km, sinking to rising, in orbit and slowed, to sites
    /// from 5 km short of the free-range end to 30 km beyond it.
    fn arcs() -> std::vec::Vec<(FlatSiteProblem, FlatSiteSolution)> {
        let settings = FlatSiteSettings::default();
        let gd = FlatSiteGuidance::new(settings);
        let mut out = std::vec::Vec::new();
        for h in [15_000.0, 8_000.0, 2_000.0] {
            for vx in [-60.0, -20.0, 0.0, 20.0] {
                for vy in [1700.0, 1200.0, 400.0] {
                    let Some((base, end_y, t_go)) = sweep_start(&settings, h, vx, vy) else { continue };
                    for beyond in [-5000.0, 0.0, 2000.0, 10_000.0, 30_000.0] {
                        let p = FlatSiteProblem { y_f: end_y + beyond - base.y_f_rate * t_go, ..base };
                        if let Ok(s) = gd.solve(&p, None) {
                            out.push((p, s));
                        }
                    }
                }
            }
        }
        out
    }

    /// x of the range model's arc (x'' = w_j (-p_x / |p|) - g_eff, w_j the weight of the flown
    /// segment) by RK4 on `n` steps per flown segment: its lowest value over the arc.
    fn lowest_by_integration(p: &FlatSiteProblem, s: &FlatSiteSolution, n: u32) -> f64 {
        let u = s.guess();
        let flown = p.flown_segments();
        let seg = u.t_go / f64::from(flown);
        let k = (p.problem.vy_f - p.problem.vy0) / u.t_go;
        let (mut x, mut v) = (p.problem.x0, p.problem.vx0);
        let mut lowest = x;
        for j in 0..flown {
            let w = p.segment_weights(j & !1, flown, u.t_go).unwrap()[(j % 2) as usize].0;
            let f = |t: f64| {
                let (px, py) = (libm::sin(u.phi) - u.l1 * t, libm::cos(u.phi) - u.l2 * t);
                let vy = p.problem.vy0 + k * t;
                -w * px / libm::hypot(px, py) - (p.problem.g - vy * vy / p.problem.x0)
            };
            let h = seg / f64::from(n);
            for i in 0..n {
                let t = seg * f64::from(j) + h * f64::from(i);
                // x'' = f(t): RK4 on (x, v).
                let (k1x, k1v) = (v, f(t));
                let (k2x, k2v) = (v + 0.5 * h * k1v, f(t + 0.5 * h));
                let (k3x, k3v) = (v + 0.5 * h * k2v, f(t + 0.5 * h));
                let (k4x, k4v) = (v + h * k3v, f(t + h));
                x += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
                v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
                lowest = lowest.min(x);
            }
        }
        // The integration meets the closed form's end: the arc is the solution's.
        assert!(
            (x - p.problem.x_f).abs() < 1e-2 && v.abs() < 1e-4,
            "end {} {v} {:?}",
            x - p.problem.x_f,
            s.guess()
        );
        lowest
    }

    /// The bound lies below the range model's arc, integrated on 2,000 steps, over the whole
    /// sweep of arcs (those that pass above the hover point and those that dip below it); it
    /// is within a few hundred metres of it at the worst, and within 10 m where it comes from the
    /// end.
    #[test]
    fn the_bound_lies_below_the_arc() {
        let arcs = arcs();
        assert!(arcs.len() > 150, "{} arcs", arcs.len());
        let mut dipping = 0;
        for (p, s) in &arcs {
            let lowest = lowest_by_integration(p, s, 20_000);
            let bound = p.radius_bound(&s.guess(), f64::NEG_INFINITY).unwrap();
            assert!(
                bound <= lowest + 1e-3,
                "bound {} above the arc's {}",
                bound - p.problem.x_f,
                lowest - p.problem.x_f
            );
            if lowest < p.problem.x_f - 1.0 {
                dipping += 1;
            }
        }
        assert!(dipping > 10, "{dipping} arcs dip");
    }

    /// What the bound clears the node check passes ([`crate::guidance::phase_a::DIVE_NODES`]), on every
    /// arc of the sweep, and it clears most of what the nodes pass (measured: 72 of 97 arcs of
    /// this sweep's harder starts; 97% of the pinpoint campaign's site samples): what it leaves
    /// is left to the node check.
    #[test]
    fn what_the_bound_clears_the_nodes_pass() {
        let (mut cleared, mut passed) = (0, 0);
        for (p, s) in arcs() {
            let floor = p.problem.x_f - 5.0;
            let u = s.guess();
            let (x, _) = p.lowest_radius(&u, crate::guidance::phase_a::DIVE_NODES).unwrap();
            if x >= floor {
                passed += 1;
            }
            if p.clears(&u, floor) {
                cleared += 1;
                assert!(x >= floor, "cleared an arc whose nodes pass {} m below", floor - x);
                assert!(lowest_by_integration(&p, &s, 20_000) >= floor);
            }
        }
        std::println!("{cleared} of the {passed} arcs the nodes pass cleared");
        assert!(cleared * 10 >= passed * 6, "{cleared} of {passed}");
    }
}
