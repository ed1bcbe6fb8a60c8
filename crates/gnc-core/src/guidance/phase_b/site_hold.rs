//! Phase (b) holding a landing site (model §13): the reference horizontal velocity that drives
//! the downrange error to zero, and the hover's translation towards the site.
//!
//! - [`reference_velocity`]: v_ref = -sat(e / tau, v_max) w(h), e the downrange position less the
//!   site's (positive beyond it), tau the time constant of the approach, v_max its bound, and w a
//!   taper from 1 at `taper_altitude_m` down to 0 at the touchdown altitude, so v_ref is bounded
//!   and 0 by touchdown (phase (b)'s step 5 tests |v_t,R - v_ref|), and 0 beyond a capture
//!   radius (an error phase (b) cannot correct). Phase (b)'s translation mode
//!   has about 0.54 m/s^2 within 2.56 deg of vertical: metres of authority, not tens (model §13),
//!   so v_max is of the order of a few times the touchdown bound (0.3 m/s), and the taper
//!   brings it to that bound over the last metres.
//! - [`hover_velocity`]: the hover's translation towards the site, bounded by the braking the
//!   side jets give.
//!
//! The error e is the flight software's along-track estimate ([`crate::estimation::along_track`]).
//!
//! Pure functions: no allocation.

use crate::error::GncError;

/// Parameters of the site hold ([`reference_velocity`]).
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct SiteHoldParams {
    /// Time constant of the approach to the site, s (> 0; 4).
    pub time_constant_s: f64,
    /// Largest |v_ref|, m/s (> 0; 1).
    pub max_speed_m_s: f64,
    /// Altitude above which v_ref is not tapered, m (> `touchdown_altitude_m`; 10).
    pub taper_altitude_m: f64,
    /// Altitude of the centre of mass at touchdown, where v_ref is 0, m (finite; 0.95).
    pub touchdown_altitude_m: f64,
    /// Largest |error| phase (b) pursues, m (> 0; 15): beyond it v_ref is 0 and the vehicle
    /// lands where phase (a) left it. Phase (b)'s authority is metres (13.5 m rest to rest in
    /// 10 s, model §13.5); pursuing a site beyond it translates through the whole of phase (b),
    /// which starves the attitude loop (translation intervals apply no torque) and lands at the
    /// rate bound.
    pub capture_radius_m: f64,
    /// Hover altitude, m (40; 0: off; else > `taper_altitude_m` and at most phase (a)'s hover
    /// point): where phase (a) leaves more than a descent can correct, phase (b) first holds
    /// its centre of mass at this altitude ([`crate::BangOffBang::hover_command`]) and
    /// translates towards the site at up to `hover_speed_m_s`; it descends once the error it
    /// believes and the estimate's own sigma are within `hover_release_m`, the body vertical
    /// (R11 >= `phase_b.r11_vertical`) and the along-track speed within `max_speed_m_s` (or
    /// after `hover_limit_s`). About 0.4 kg/s of main-engine propellant while it hovers
    /// (m g / c_M).
    pub hover_altitude_m: f64,
    /// Largest |v_ref| while hovering, m/s (> 0; 5).
    pub hover_speed_m_s: f64,
    /// Deceleration the hover's v_ref asks for as it nears the site, m/s^2 (> 0; 0.25, half the
    /// side jets' 0.54 m/s^2): |v_ref| <= sqrt(2 a |e|) ([`hover_velocity`]).
    pub hover_braking_m_s2: f64,
    /// Largest |error| phase (b) hovers to, m (> 0; 1,000): beyond it the descent starts at once
    /// (a site given up by kilometres is not worth minutes of hover).
    pub hover_range_m: f64,
    /// |error| (and sigma of the along-track estimate) within which the hover ends and the
    /// descent starts, m (> 0 and at most `capture_radius_m`; 2).
    pub hover_release_m: f64,
    /// Longest hover, s (> 0; 240): then the descent starts wherever the vehicle is.
    pub hover_limit_s: f64,
}

impl Default for SiteHoldParams {
    /// tau = 4 s, |v_ref| <= 1 m/s, tapered from 10 m to the 0.95 m of the centre of mass at
    /// touchdown, and no pursuit beyond 15 m (measured on the pinpoint scenario with the
    /// optimal law and a 40 s site horizon, 1,000 runs of seed 1: |miss| p99 5.3 m, against
    /// 8.2 m with 0.5 m/s tapered from 20 m; 1.5 m/s with tau = 3 s crashes 16 of 300).
    fn default() -> Self {
        SiteHoldParams {
            time_constant_s: 4.0,
            max_speed_m_s: 1.0,
            taper_altitude_m: 10.0,
            touchdown_altitude_m: crate::constants::vehicle::CM_HEIGHT,
            capture_radius_m: 15.0,
            hover_altitude_m: 40.0,
            hover_speed_m_s: 5.0,
            hover_braking_m_s2: 0.25,
            hover_range_m: 1000.0,
            hover_limit_s: 240.0,
            hover_release_m: 2.0,
        }
    }
}

impl SiteHoldParams {
    /// Reports every parameter out of its bound, naming the field: `time_constant_s`,
    /// `max_speed_m_s` finite and > 0, `touchdown_altitude_m` finite, `taper_altitude_m` finite
    /// and above it.
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_positive(report, "time_constant_s", self.time_constant_s);
        GncError::check_positive(report, "max_speed_m_s", self.max_speed_m_s);
        GncError::check_positive(report, "capture_radius_m", self.capture_radius_m);
        GncError::check_finite(report, "touchdown_altitude_m", self.touchdown_altitude_m);
        GncError::check_finite(report, "taper_altitude_m", self.taper_altitude_m);
        GncError::check_that(
            report,
            !self.taper_altitude_m.is_finite() || self.taper_altitude_m > self.touchdown_altitude_m,
            "taper_altitude_m",
            self.taper_altitude_m,
            "> touchdown_altitude_m",
        );
        GncError::check_non_negative(report, "hover_altitude_m", self.hover_altitude_m);
        GncError::check_that(
            report,
            self.hover_altitude_m.is_nan()
                || self.hover_altitude_m <= 0.0
                || self.hover_altitude_m > self.taper_altitude_m,
            "hover_altitude_m",
            self.hover_altitude_m,
            "0 (off) or > taper_altitude_m",
        );
        GncError::check_positive(report, "hover_speed_m_s", self.hover_speed_m_s);
        GncError::check_positive(report, "hover_braking_m_s2", self.hover_braking_m_s2);
        GncError::check_positive(report, "hover_range_m", self.hover_range_m);
        GncError::check_positive(report, "hover_release_m", self.hover_release_m);
        GncError::check_that(
            report,
            self.hover_release_m.is_nan()
                || self.capture_radius_m.is_nan()
                || self.hover_release_m <= self.capture_radius_m,
            "hover_release_m",
            self.hover_release_m,
            "<= capture_radius_m",
        );
        GncError::check_positive(report, "hover_limit_s", self.hover_limit_s);
    }

    /// Whether phase (b) hovers to the site ([`SiteHoldParams::hover_altitude_m`] > 0).
    pub fn hovers(&self) -> bool {
        self.hover_altitude_m > 0.0
    }

    /// Whether phase (b), starting `fix_m` from the site, goes after it: within `hover_range_m`
    /// with the hover, within `capture_radius_m` without (beyond, v_ref is 0 and the vehicle
    /// lands where phase (a) left it).
    pub fn pursues(&self, fix_m: f64) -> bool {
        let range = if self.hovers() { self.hover_range_m } else { self.capture_radius_m };
        libm::fabs(fix_m) <= range
    }

    /// The first violation [`SiteHoldParams::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }
}

/// The reference relative horizontal velocity (m/s, positive downrange) for a downrange error
/// `error_m` (the position less the site's, positive beyond it) at `altitude_m`:
/// `-sat(error / tau, v_max) w(h)`, w = clamp((h - h_td) / (h_taper - h_td), 0, 1), and 0 for
/// |error| beyond `capture_radius_m`. Bounded by `max_speed_m_s`, 0 at and below the touchdown
/// altitude. Errors name `error_m` and
/// `altitude_m` (finite) and the parameters ([`SiteHoldParams::check`]).
pub fn reference_velocity(error_m: f64, altitude_m: f64, params: &SiteHoldParams) -> Result<f64, GncError> {
    params.validate()?;
    GncError::finite("error_m", error_m)?;
    GncError::finite("altitude_m", altitude_m)?;
    if libm::fabs(error_m) > params.capture_radius_m {
        return Ok(0.0);
    }
    let v = (-error_m / params.time_constant_s).clamp(-params.max_speed_m_s, params.max_speed_m_s);
    let w = ((altitude_m - params.touchdown_altitude_m)
        / (params.taper_altitude_m - params.touchdown_altitude_m))
        .clamp(0.0, 1.0);
    Ok(v * w)
}

/// The hover's reference relative horizontal velocity (m/s, positive downrange) for a downrange
/// error `error_m` ([`SiteHoldParams::hover_altitude_m`]): -sign(e) min(|e| / tau, v_hover,
/// sqrt(2 a_hover |e|)), tau `time_constant_s`, v_hover `hover_speed_m_s` and a_hover
/// `hover_braking_m_s2`: the approach at the hover speed, a constant deceleration within the
/// jets' authority towards the site, and the descent's linear law over the last metres.
/// Parameters checked by the caller ([`SiteHoldParams::check`]).
pub fn hover_velocity(error_m: f64, params: &SiteHoldParams) -> f64 {
    let e = libm::fabs(error_m);
    let speed = (e / params.time_constant_s)
        .min(params.hover_speed_m_s)
        .min(libm::sqrt(2.0 * params.hover_braking_m_s2 * e));
    if error_m > 0.0 { -speed } else { speed }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reference_velocity_is_bounded_signed_and_zero_at_touchdown() {
        let p = SiteHoldParams::default();
        for e in [-1e4, -3.0, -0.1, 0.0, 0.1, 3.0, 1e4] {
            for h in [100.0, 20.0, 10.0, 2.0, 0.95, 0.5] {
                let v = reference_velocity(e, h, &p).unwrap();
                assert!(v.abs() <= p.max_speed_m_s, "{e} {h}: {v}");
                assert!(v * e <= 0.0, "towards the site: {e} {v}");
                if h <= p.touchdown_altitude_m {
                    assert_eq!(v, 0.0);
                }
            }
        }
        // Linear near the site above the taper, continuous through the taper.
        assert!((reference_velocity(1.0, 50.0, &p).unwrap() + 0.25).abs() < 1e-15);
        let a = reference_velocity(1.0, 10.0 - 1e-9, &p).unwrap();
        let b = reference_velocity(1.0, 10.0 + 1e-9, &p).unwrap();
        assert!((a - b).abs() < 1e-9);
        assert_eq!(reference_velocity(f64::NAN, 10.0, &p).unwrap_err().name, "error_m");
        let bad = SiteHoldParams { taper_altitude_m: 0.5, ..p };
        assert_eq!(reference_velocity(1.0, 10.0, &bad).unwrap_err().name, "taper_altitude_m");
        let bad = SiteHoldParams { max_speed_m_s: 0.0, ..p };
        assert_eq!(bad.validate().unwrap_err().name, "max_speed_m_s");
        // Beyond the capture radius phase (b) does not pursue the site.
        assert_eq!(reference_velocity(15.0 + 1e-9, 50.0, &p).unwrap(), 0.0);
        assert_eq!(reference_velocity(-15.0, 50.0, &p).unwrap(), 1.0);
        let bad = SiteHoldParams { capture_radius_m: f64::NAN, ..p };
        assert_eq!(bad.validate().unwrap_err().name, "capture_radius_m");
    }

    /// The hover's reference: towards the site, never above the hover speed, within
    /// sqrt(2 a |e|) (a vehicle braking at a stops at the site) and the linear law's |e| / tau
    /// near it; and a vehicle that tracks it with the jets' 0.54 m/s^2 comes from 300 m to rest
    /// within 0.5 m of the site without passing it by more than 0.5 m. The hover's settings
    /// are checked by name.
    #[test]
    fn hover_velocity_approaches_the_site_within_the_jets_authority() {
        let p = SiteHoldParams::default();
        for e in [-1e3, -300.0, -20.0, -1.0, 0.0, 1.0, 20.0, 300.0, 1e3] {
            let v = hover_velocity(e, &p);
            assert!(v * e <= 0.0 && v.abs() <= p.hover_speed_m_s, "{e}: {v}");
            assert!(v.abs() <= libm::sqrt(2.0 * p.hover_braking_m_s2 * e.abs()) + 1e-12);
            assert!(v.abs() <= e.abs() / p.time_constant_s + 1e-12);
        }
        assert_eq!(hover_velocity(1e3, &p), -p.hover_speed_m_s);
        let (mut x, mut v, dt) = (300.0, 0.0, 0.01);
        let mut closest = f64::INFINITY;
        for _ in 0..20_000 {
            let dv = hover_velocity(x, &p) - v;
            v += dv.clamp(-0.54 * dt, 0.54 * dt);
            x += v * dt;
            closest = closest.min(x);
        }
        assert!(x.abs() < 0.5 && v.abs() < 0.05 && closest > -0.5, "{x} {v} {closest}");
        for (bad, name) in [
            (SiteHoldParams { hover_altitude_m: 5.0, ..p }, "hover_altitude_m"),
            (SiteHoldParams { hover_altitude_m: -1.0, ..p }, "hover_altitude_m"),
            (SiteHoldParams { hover_speed_m_s: 0.0, ..p }, "hover_speed_m_s"),
            (SiteHoldParams { hover_braking_m_s2: f64::NAN, ..p }, "hover_braking_m_s2"),
            (SiteHoldParams { hover_range_m: 0.0, ..p }, "hover_range_m"),
            (SiteHoldParams { hover_release_m: 20.0, ..p }, "hover_release_m"),
            (SiteHoldParams { hover_limit_s: -1.0, ..p }, "hover_limit_s"),
        ] {
            assert_eq!(bad.validate().unwrap_err().name, name);
        }
        assert!(p.hovers() && !SiteHoldParams { hover_altitude_m: 0.0, ..p }.hovers());
    }

    /// A vehicle that tracks v_ref with a first-order lag of 0.5 s while it descends from 50 m at
    /// 1 m/s to touchdown: from 4 m beyond the site it ends within 0.3 m of it, never faster than
    /// the bound, and at rest along track (|v| <= 0.05 m/s) at touchdown.
    #[test]
    fn reference_velocity_brings_the_vehicle_to_the_site() {
        let p = SiteHoldParams::default();
        let (mut x, mut v, mut h) = (4.0, 0.0, 50.0);
        let dt = 0.01;
        while h > p.touchdown_altitude_m {
            let vr = reference_velocity(x, h, &p).unwrap();
            v += (vr - v) / 0.5 * dt;
            x += v * dt;
            h -= 1.0 * dt;
            assert!(v.abs() <= p.max_speed_m_s + 1e-12);
        }
        assert!(x.abs() < 0.3, "{x}");
        assert!(v.abs() < 0.05, "{v}");
    }
}
