//! Landing at a site through the C interface (model §13): the site target of a flight computer
//! (`gnc_core::SiteTarget`), the coast before ignition and phase (b)'s sample at its time.

use std::ffi::c_char;

use gnc_core::PhaseASite;
use gnc_core::{
    AlongTrackParams, IgnitionDecision, IgnitionParams, IgnitionReason, RaiseParams, RecoastParams,
    SiteHoldParams, SiteTarget,
};
use gnc_core::{FlatSiteGuidance, FlatSiteSettings};

use crate::computer::{
    GncControlOutput, GncFlightComputer, GncMeasurement, GncPhaseBOutput, check_time, handle,
};
use crate::status::{Failure, GncStatus, check_pointer, guarded, read, write};

/// A flight computer's landing site (`gnc_core::SiteTarget`), field for field; the site laws'
/// own settings are their defaults. `gnc_site_target_default` fills every field but the site.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncSiteTarget {
    /// Inertial central angle of the site at t = 0 of the flight computer's clock, rad
    /// (s_site / R_M for a site s_site downrange of the start's ground point).
    pub site_xi_0: f64,
    /// Rate at which the site turns, rad/s (omega_M).
    pub site_rate: f64,
    /// Phase (a) targets the site while its solution has more than this to go, s.
    pub horizon: f64,
    /// `hold.time_constant_s`, s.
    pub hold_time_constant_s: f64,
    /// `hold.max_speed_m_s`, m/s.
    pub hold_max_speed_m_s: f64,
    /// `hold.taper_altitude_m`, m.
    pub hold_taper_altitude_m: f64,
    /// `hold.touchdown_altitude_m`, m.
    pub hold_touchdown_altitude_m: f64,
    /// `hold.capture_radius_m`, m.
    pub hold_capture_radius_m: f64,
    /// `hold.hover_altitude_m`, m.
    pub hold_hover_altitude_m: f64,
    /// `hold.hover_speed_m_s`, m/s.
    pub hold_hover_speed_m_s: f64,
    /// `hold.hover_braking_m_s2`, m/s^2.
    pub hold_hover_braking_m_s2: f64,
    /// `hold.hover_range_m`, m.
    pub hold_hover_range_m: f64,
    /// `hold.hover_release_m`, m.
    pub hold_hover_release_m: f64,
    /// `hold.hover_limit_s`, s.
    pub hold_hover_limit_s: f64,
    /// `along_track.fix_noise_m`, m.
    pub along_track_fix_noise_m: f64,
    /// `along_track.velocity_noise_m_s`, m/s.
    pub along_track_velocity_noise_m_s: f64,
    /// `along_track.initial_error_m`, m.
    pub along_track_initial_error_m: f64,
    /// `ignition.margin_m`, m.
    pub ignition_margin_m: f64,
    /// `ignition.floor_altitude_m`, m.
    pub ignition_floor_altitude_m: f64,
    /// `ignition.max_coast_s`, s.
    pub ignition_max_coast_s: f64,
    /// `ignition.coast_rate_m_s`, m/s.
    pub ignition_coast_rate_m_s: f64,
    /// `ignition.max_beyond_m`, m.
    pub ignition_max_beyond_m: f64,
    /// `ignition.max_short_m`, m.
    pub ignition_max_short_m: f64,
    /// `ignition.recoast.check_s`, s (0: no mid-course coast).
    pub recoast_check_s: f64,
    /// `ignition.recoast.threshold_m`, m.
    pub recoast_threshold_m: f64,
    /// `ignition.recoast.margin_m`, m.
    pub recoast_margin_m: f64,
    /// `ignition.recoast.max_short_m`, m.
    pub recoast_max_short_m: f64,
    /// `ignition.raise_burn.max_s`, s (0: no raise).
    pub raise_burn_max_s: f64,
    /// `ignition.raise_burn.end_v_r_m_s`, m/s.
    pub raise_burn_end_v_r_m_s: f64,
}

impl GncSiteTarget {
    fn to_rust(self) -> SiteTarget {
        SiteTarget {
            site: PhaseASite {
                xi_0: self.site_xi_0,
                rate: self.site_rate,
                flat_site: FlatSiteGuidance::new(FlatSiteSettings::default()),
            },
            horizon: self.horizon,
            hold: SiteHoldParams {
                time_constant_s: self.hold_time_constant_s,
                max_speed_m_s: self.hold_max_speed_m_s,
                taper_altitude_m: self.hold_taper_altitude_m,
                touchdown_altitude_m: self.hold_touchdown_altitude_m,
                capture_radius_m: self.hold_capture_radius_m,
                hover_altitude_m: self.hold_hover_altitude_m,
                hover_speed_m_s: self.hold_hover_speed_m_s,
                hover_braking_m_s2: self.hold_hover_braking_m_s2,
                hover_range_m: self.hold_hover_range_m,
                hover_release_m: self.hold_hover_release_m,
                hover_limit_s: self.hold_hover_limit_s,
            },
            along_track: AlongTrackParams {
                fix_noise_m: self.along_track_fix_noise_m,
                velocity_noise_m_s: self.along_track_velocity_noise_m_s,
                initial_error_m: self.along_track_initial_error_m,
            },
            ignition: IgnitionParams {
                margin_m: self.ignition_margin_m,
                floor_altitude_m: self.ignition_floor_altitude_m,
                max_coast_s: self.ignition_max_coast_s,
                coast_rate_m_s: self.ignition_coast_rate_m_s,
                max_beyond_m: self.ignition_max_beyond_m,
                max_short_m: self.ignition_max_short_m,
                recoast: RecoastParams {
                    check_s: self.recoast_check_s,
                    threshold_m: self.recoast_threshold_m,
                    margin_m: self.recoast_margin_m,
                    max_short_m: self.recoast_max_short_m,
                },
                raise_burn: RaiseParams {
                    max_s: self.raise_burn_max_s,
                    end_v_r_m_s: self.raise_burn_end_v_r_m_s,
                },
            },
        }
    }
}

/// What a coast sample decided (`gnc_core::IgnitionDecision`).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GncIgnitionDecision {
    /// Keep coasting to the next sample.
    Coast = 0,
    /// Ignite at `time`.
    Ignite = 1,
    /// The site cannot be reached.
    Unreachable = 2,
}

/// The rule of an ignition (`gnc_core::IgnitionReason`).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GncIgnitionReason {
    /// No ignition.
    None = 0,
    /// The site came within reach plus the margin.
    SiteInReach = 1,
    /// The predicted arc's lowest altitude reached the floor: the site is given up.
    LatestIgnition = 2,
    /// The coast limit.
    CoastLimit = 3,
    /// The raise ahead: a raise starts now (`gnc_core::IgnitionReason::Raise`).
    Raise = 4,
}

/// A coast sample's result.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncCoastOutput {
    /// Ignition time, s (`Ignite`; 0 otherwise).
    pub time: f64,
    /// The site's predicted distance beyond the reach, m (`Ignite`, `Unreachable`; 0 for
    /// `Coast`).
    pub excess_m: f64,
    /// The decision.
    pub decision: GncIgnitionDecision,
    /// The ignition's rule (`None` unless `Ignite`).
    pub reason: GncIgnitionReason,
}

impl From<IgnitionDecision> for GncCoastOutput {
    fn from(d: IgnitionDecision) -> Self {
        match d {
            IgnitionDecision::Coast => GncCoastOutput {
                time: 0.0,
                excess_m: 0.0,
                decision: GncIgnitionDecision::Coast,
                reason: GncIgnitionReason::None,
            },
            IgnitionDecision::IgniteAt { time, reason, excess_m } => GncCoastOutput {
                time,
                excess_m,
                decision: GncIgnitionDecision::Ignite,
                reason: match reason {
                    IgnitionReason::SiteInReach => GncIgnitionReason::SiteInReach,
                    IgnitionReason::LatestIgnition => GncIgnitionReason::LatestIgnition,
                    IgnitionReason::CoastLimit => GncIgnitionReason::CoastLimit,
                    IgnitionReason::Raise => GncIgnitionReason::Raise,
                },
            },
            IgnitionDecision::Unreachable { excess_m } => GncCoastOutput {
                time: 0.0,
                excess_m,
                decision: GncIgnitionDecision::Unreachable,
                reason: GncIgnitionReason::None,
            },
        }
    }
}

/// Writes gnc-core's defaults of every site setting to `*out`, the site itself at 0 (set
/// `site_xi_0`, `site_rate` and `horizon`).
///
/// Status: `OK`; `NULL_POINTER`.
///
/// # Safety
/// `out` must point to writable memory for a `GncSiteTarget`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_site_target_default(out: *mut GncSiteTarget) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        let (h, a, i) = (SiteHoldParams::default(), AlongTrackParams::default(), IgnitionParams::default());
        let target = GncSiteTarget {
            site_xi_0: 0.0,
            site_rate: 0.0,
            horizon: 0.0,
            hold_time_constant_s: h.time_constant_s,
            hold_max_speed_m_s: h.max_speed_m_s,
            hold_taper_altitude_m: h.taper_altitude_m,
            hold_touchdown_altitude_m: h.touchdown_altitude_m,
            hold_capture_radius_m: h.capture_radius_m,
            hold_hover_altitude_m: h.hover_altitude_m,
            hold_hover_speed_m_s: h.hover_speed_m_s,
            hold_hover_braking_m_s2: h.hover_braking_m_s2,
            hold_hover_range_m: h.hover_range_m,
            hold_hover_release_m: h.hover_release_m,
            hold_hover_limit_s: h.hover_limit_s,
            along_track_fix_noise_m: a.fix_noise_m,
            along_track_velocity_noise_m_s: a.velocity_noise_m_s,
            along_track_initial_error_m: a.initial_error_m,
            ignition_margin_m: i.margin_m,
            ignition_floor_altitude_m: i.floor_altitude_m,
            ignition_max_coast_s: i.max_coast_s,
            ignition_coast_rate_m_s: i.coast_rate_m_s,
            ignition_max_beyond_m: i.max_beyond_m,
            ignition_max_short_m: i.max_short_m,
            recoast_check_s: i.recoast.check_s,
            recoast_threshold_m: i.recoast.threshold_m,
            recoast_margin_m: i.recoast.margin_m,
            recoast_max_short_m: i.recoast.max_short_m,
            raise_burn_max_s: i.raise_burn.max_s,
            raise_burn_end_v_r_m_s: i.raise_burn.end_v_r_m_s,
        };
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, target) };
        Ok(())
    })
}

/// Gives `fc` the landing site `*site` (`FlightComputer::with_site`): from then on it coasts
/// until its coast samples decide to ignite, phase (a) targets the site and phase (b) holds it.
/// Call it before the first sample.
///
/// Status: `OK`; `INVALID_ARGUMENT` naming the field (`site.site_xi_0` and `site.site_rate`
/// not finite, `site.horizon`, `site.max_speed_m_s`, ...; the flight computer is unchanged);
/// `NULL_POINTER`.
///
/// # Safety
/// `fc` must be a live handle and `site` must point to a readable `GncSiteTarget`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_fc_set_site(
    fc: *mut GncFlightComputer,
    site: *const GncSiteTarget,
) -> GncStatus {
    guarded(|| {
        // SAFETY (handle, read): the caller's contract; NULL and alignment are checked.
        let site = unsafe { read(site, "site") }?.to_rust();
        let fc = unsafe { handle(fc) }?;
        *fc = fc.clone().with_site(site).map_err(|e| Failure::gnc("site.", &e))?;
        Ok(())
    })
}

/// A coast sample at time `t`, every dt_a from t = 0 until ignition
/// (`FlightComputer::coast_sample`, model §13.4): the reach of the braking arc predicted from
/// `*m` and the ignition rules' decision. A latest ignition gives the site up.
///
/// Status: `OK`; `INVALID_ARGUMENT` naming the field (`fc.site` without a site, `m.mass`, ...,
/// `t`: not finite, outside [0, 1e7] s or before the last call's; the flight computer
/// unchanged); `NULL_POINTER`.
///
/// # Safety
/// `fc` must be a live handle, `m` must point to a readable `GncMeasurement` and `out` to
/// writable memory for a `GncCoastOutput`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_fc_coast_sample(
    fc: *mut GncFlightComputer,
    t: f64,
    m: *const GncMeasurement,
    out: *mut GncCoastOutput,
) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY (handle, read): the caller's contract; NULL and alignment are checked.
        let m = unsafe { read(m, "m") }?.to_rust();
        let fc = unsafe { handle(fc) }?;
        check_time(fc, t)?;
        let d = fc.coast_sample(t, &m).map_err(|e| {
            let prefix = if e.name == "site" { "fc." } else { "m." };
            Failure::gnc(prefix, &e)
        })?;
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, GncCoastOutput::from(d)) };
        Ok(())
    })
}

/// One control cycle of the coast at time `t` (`FlightComputer::coast_control_cycle`): towards
/// the ignition attitude of the last coast sample. Constant work.
///
/// Status: `OK`; `INVALID_ARGUMENT` naming `t` (not finite, outside [0, 1e7] s or before the
/// last call's; the flight computer unchanged); `NULL_POINTER`.
///
/// # Safety
/// `fc` must be a live handle, `m` must point to a readable `GncMeasurement` and `out` to
/// writable memory for a `GncControlOutput`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_fc_coast_control_cycle(
    fc: *mut GncFlightComputer,
    t: f64,
    m: *const GncMeasurement,
    out: *mut GncControlOutput,
) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY (handle, read): the caller's contract; NULL and alignment are checked.
        let m = unsafe { read(m, "m") }?.to_rust();
        let fc = unsafe { handle(fc) }?;
        check_time(fc, t)?;
        let output = GncControlOutput::from(fc.coast_control_cycle(t, &m));
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, output) };
        Ok(())
    })
}

/// Phase (b) guidance sample at time `t` (`FlightComputer::phase_b_sample_at`): with a site,
/// step 5 tracks the site hold's reference velocity on the along-track estimate; without one it
/// is `gnc_fc_phase_b_sample`, bit for bit. Constant work.
///
/// Status: `OK`; `INVALID_ARGUMENT` naming the field (`m.mass`, ..., `t`: not finite, outside
/// [0, 1e7] s or before the last call's; the flight computer unchanged); `NULL_POINTER`.
///
/// # Safety
/// `fc` must be a live handle, `m` must point to a readable `GncMeasurement` and `out` to
/// writable memory for a `GncPhaseBOutput`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_fc_phase_b_sample_at(
    fc: *mut GncFlightComputer,
    t: f64,
    m: *const GncMeasurement,
    out: *mut GncPhaseBOutput,
) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY (handle, read): the caller's contract; NULL and alignment are checked.
        let m = unsafe { read(m, "m") }?.to_rust();
        let fc = unsafe { handle(fc) }?;
        check_time(fc, t)?;
        let cmd = fc.phase_b_sample_at(t, &m).map_err(|e| Failure::gnc("m.", &e))?;
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, GncPhaseBOutput::from(cmd)) };
        Ok(())
    })
}

/// The name of a `GncIgnitionDecision` value (`"coast"`, `"ignite"`, `"unreachable"`, the
/// log's), `"unknown"` for any other value. A static string.
#[unsafe(no_mangle)]
pub extern "C" fn gnc_ignition_decision_name(decision: u32) -> *const c_char {
    let name = match decision {
        0 => c"coast",
        1 => c"ignite",
        2 => c"unreachable",
        _ => c"unknown",
    };
    name.as_ptr()
}

/// The name of a `GncIgnitionReason` value (`"site_in_reach"`, `"latest_ignition"`,
/// `"coast_limit"`, `"raise"`, the log's; `""` for `None`), `"unknown"` for any other value. A static
/// string.
#[unsafe(no_mangle)]
pub extern "C" fn gnc_ignition_reason_name(reason: u32) -> *const c_char {
    let name = match reason {
        0 => c"",
        1 => c"site_in_reach",
        2 => c"latest_ignition",
        3 => c"coast_limit",
        4 => c"raise",
        _ => c"unknown",
    };
    name.as_ptr()
}
