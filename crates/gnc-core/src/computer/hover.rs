//! The hover mode (model §13.5, [`crate::guidance::phase_b::site_hold::hover_velocity`]): where
//! phase (a) leaves the vehicle farther from the site than a descent corrects, phase (b) first
//! holds `hover_altitude_m` and translates towards the site, and descends once its estimate is
//! within `hover_release_m` with the body vertical (or after `hover_limit_s`).

use crate::guidance::phase_b::site_hold::SiteHoldParams;
use crate::measurement::DescentMeasurement;

use super::FlightComputer;

/// Phase (b)'s hover to the site ([`SiteHoldParams::hover_altitude_m`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Hover {
    /// Hovering since `since`, s.
    Holding { since: f64 },
    /// Descending, after a hover of `duration` s (0: none).
    Done { duration: f64 },
}

impl Hover {
    /// At phase (b)'s first sample, time t, with the site `fix_m` off: the hover where it is
    /// configured and the fix within `hover_range_m`, else the descent at once.
    pub(super) fn at_first_sample(t: f64, fix_m: f64, hold: &SiteHoldParams) -> Hover {
        if hold.hovers() && libm::fabs(fix_m) <= hold.hover_range_m {
            Hover::Holding { since: t }
        } else {
            Hover::Done { duration: 0.0 }
        }
    }

    /// This sample's hover at time t, from the estimate `e` m with its `sigma` m, the measured
    /// along-track rate relative to the site `rate` m/s and the body's alignment with the local
    /// vertical `r11` (cos(psi - xi)) against phase (b)'s `r11_vertical`: a hover ends once the
    /// estimate and its sigma are within `hover_release_m`, the rate within `max_speed_m_s`
    /// and the body vertical, or after `hover_limit_s`.
    pub(super) fn after(
        self,
        t: f64,
        e: f64,
        sigma: f64,
        rate: f64,
        vertical: bool,
        hold: &SiteHoldParams,
    ) -> Hover {
        match self {
            Hover::Holding { since }
                if (libm::fabs(e) <= hold.hover_release_m
                    && sigma <= hold.hover_release_m
                    && libm::fabs(rate) <= hold.max_speed_m_s
                    && vertical)
                    || t - since >= hold.hover_limit_s =>
            {
                Hover::Done { duration: t - since }
            }
            h => h,
        }
    }

    /// Whether it hovers.
    pub(super) fn holding(self) -> bool {
        matches!(self, Hover::Holding { .. })
    }
}

impl FlightComputer {
    /// Whether the body is vertical as phase (b) judges it (cos(psi - xi) >= `r11_vertical`).
    pub(super) fn body_vertical(&self, m: &DescentMeasurement) -> bool {
        libm::cos(m.psi - m.xi) >= self.bang_off_bang.params().r11_vertical
    }

    /// How long phase (b) hovered to the site, s ([`SiteHoldParams::hover_altitude_m`]): 0
    /// without a hover, the time so far while it hovers, `None` before phase (b) and without a
    /// site.
    pub fn hover_duration(&self, t: f64) -> Option<f64> {
        self.site_estimate.map(|e| match e.hover {
            Hover::Holding { since } => t - since,
            Hover::Done { duration } => duration,
        })
    }
}
