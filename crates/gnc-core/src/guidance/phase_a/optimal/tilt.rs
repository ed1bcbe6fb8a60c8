//! The terminal tilt limit of the flight problem (model §12, "Terminal tilt"): the closing
//! cone about the local vertical and the smooth minimum that puts the thrust on its edge.

use super::dual::Num;
use crate::error::GncError;

/// A limit on the thrust's angle from the local vertical that closes towards the hover point
/// (model §12, "Terminal tilt"): |tilt| <= theta_max(t_go) with t_go = t_f - t the time to go and
///
/// ```text
/// theta_max = theta_f + accel t_go^2 / 2                 (t_go <= rate / accel)
/// theta_max = theta_f + rate t_go - rate^2 / (2 accel)   (beyond)
/// ```
///
/// so the limit closes at `rate` and comes to rest at `theta_f` at the hover point (no limit
/// where theta_max >= pi). Where the unconstrained direction -lambda_v / |lambda_v| is outside
/// the cone, the thrust is on its edge on the same side (the Hamiltonian's minimum over the
/// cone), reached through a C1 transition [`TILT_BAND`] wide; the costate equations do not
/// change (the thrust term does not depend on r or v).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TiltLimit {
    /// theta_f, the limit at the hover point, rad (pi or more: no limit).
    pub final_tilt: f64,
    /// Closing rate, rad/s (> 0).
    pub rate: f64,
    /// Angular deceleration at the end, rad/s^2 (> 0).
    pub accel: f64,
}

impl TiltLimit {
    /// No limit: the minimum-time problem of model §12.
    pub const NONE: TiltLimit = TiltLimit { final_tilt: core::f64::consts::PI, rate: 1.0, accel: 1.0 };

    /// Whether the limit can bind anywhere.
    #[inline]
    pub fn is_active(&self) -> bool {
        self.final_tilt < core::f64::consts::PI && self.rate > 0.0 && self.accel > 0.0
    }

    /// Checks the fields, naming the first bad one: `tilt_limit.final_tilt` > 0 (not NaN),
    /// `tilt_limit.rate`, `tilt_limit.accel` finite and > 0.
    pub fn validate(&self) -> Result<(), GncError> {
        if self.final_tilt.is_nan() || self.final_tilt <= 0.0 {
            return Err(GncError { name: "tilt_limit.final_tilt", value: self.final_tilt, bound: "> 0" });
        }
        GncError::positive("tilt_limit.rate", self.rate)?;
        GncError::positive("tilt_limit.accel", self.accel)?;
        Ok(())
    }

    /// theta_max(t_go) (t_go clamped to >= 0) and its first and second derivatives with respect
    /// to t_go.
    pub fn bound(&self, t_go: f64) -> (f64, f64, f64) {
        let tg = t_go.max(0.0);
        let tb = self.rate / self.accel;
        if tg <= tb {
            (self.final_tilt + 0.5 * self.accel * tg * tg, self.accel * tg, self.accel)
        } else {
            (self.final_tilt + self.rate * tg - 0.5 * self.rate * tb, self.rate, 0.0)
        }
    }

    /// The time to go at which theta_max reaches 90 deg, s (0 without a limit or for
    /// theta_f >= 90 deg): the shooting's grid gives this window its own RK4 steps
    /// ([`super::OptimalProblem::grid`]), so the turn onto the edge is resolved however long the
    /// horizon.
    pub fn window(&self) -> f64 {
        let half = core::f64::consts::FRAC_PI_2;
        if !self.is_active() || self.final_tilt >= half {
            return 0.0;
        }
        let d = half - self.final_tilt;
        let tb = self.rate / self.accel;
        if d <= 0.5 * self.rate * tb {
            libm::sqrt(2.0 * d / self.accel)
        } else {
            (d + 0.5 * self.rate * tb) / self.rate
        }
    }

    /// theta_max at `t_go` in the arithmetic of the integration (the branch on its value).
    #[inline]
    pub(super) fn bound_num<T: Num>(&self, t_go: T) -> T {
        let tg = t_go.value();
        let tb = self.rate / self.accel;
        if tg <= 0.0 {
            T::cst(self.final_tilt)
        } else if tg <= tb {
            T::cst(self.final_tilt) + (t_go * t_go).scale(0.5 * self.accel)
        } else {
            T::cst(self.final_tilt - 0.5 * self.rate * tb) + t_go.scale(self.rate)
        }
    }

    /// The thrust direction where the cone binds: `None` where the unconstrained direction
    /// -lambda_v / |lambda_v| (|lambda_v| = `n`) is inside the cone by more than [`TILT_BAND`]
    /// (or there is no limit), else the thrust at the tilt `smooth_min(tilt*, theta_max)` on
    /// the side of u_t = -lambda_vt / n ([`smooth_min`]: the edge itself once the unconstrained
    /// tilt tilt* is outside the cone by more than the band).
    #[inline]
    pub(super) fn edge<T: Num>(&self, lvr: T, lvt: T, n: T, t_go: T) -> Option<(T, T)> {
        if !self.is_active() {
            return None;
        }
        // Far from the end theta_max >= pi: on the linear piece (t_go accel > rate) that is
        // (theta_f + rate t_go - pi) accel >= rate^2 / 2, tested without a division (this runs
        // at every right-hand side of the shooting).
        let tg = t_go.value();
        if tg * self.accel > self.rate
            && (self.final_tilt + self.rate * tg - core::f64::consts::PI) * self.accel
                >= 0.5 * self.rate * self.rate
        {
            return None;
        }
        let (th, _, _) = self.bound(tg);
        if th >= core::f64::consts::PI {
            return None;
        }
        // Inside by more than the band when u_r = -lambda_vr / n >= cos(theta_max - band).
        let inner = th - TILT_BAND;
        if inner > 0.0 && -lvr.value() >= libm::cos(inner) * n.value() {
            return None;
        }
        let side_negative = lvt.value() > 0.0;
        let ut_abs = if side_negative { lvt } else { -lvt };
        let tilt = smooth_min(ut_abs.atan2(-lvr), self.bound_num(t_go));
        let (sn, cs) = tilt.sin_cos();
        Some((cs, if side_negative { -sn } else { sn }))
    }
}

/// Width of the transition between the free and the limited thrust tilt, rad (2 deg): the
/// tilt is `smooth_min(tilt*, theta_max)`, continuously differentiable, so the shooting map is
/// too (the hard minimum puts a kink in the discrete RK4 map wherever the junction crosses a
/// stage). It departs from the hard minimum by at most a quarter of the band (0.5 deg, where
/// tilt* = theta_max) and never leaves the cone.
pub const TILT_BAND: f64 = 2.0 * core::f64::consts::PI / 180.0;

/// min(a, b) with a C1 transition of width [`TILT_BAND`] = w in d = b - a: a for d >= w, b for
/// d <= -w, a - (w - d)^2 / (4 w) between (<= min(a, b), equal to it and tangent to it at
/// both ends of the band).
#[inline]
fn smooth_min<T: Num>(a: T, b: T) -> T {
    let w = TILT_BAND;
    let d = b - a;
    let dv = d.value();
    if dv >= w {
        a
    } else if dv <= -w {
        b
    } else {
        let e = T::cst(w) - d;
        a - (e * e).scale(0.25 / w)
    }
}

/// smooth_min(a, b) with its first and second time derivatives, from those of a and b.
pub(super) fn smooth_min_derivatives(a: (f64, f64, f64), b: (f64, f64, f64)) -> (f64, f64, f64) {
    let w = TILT_BAND;
    let d = b.0 - a.0;
    if d >= w {
        a
    } else if d <= -w {
        b
    } else {
        let (e, e1, e2) = (w - d, a.1 - b.1, a.2 - b.2);
        (a.0 - e * e / (4.0 * w), a.1 - e * e1 / (2.0 * w), a.2 - (e1 * e1 + e * e2) / (2.0 * w))
    }
}
