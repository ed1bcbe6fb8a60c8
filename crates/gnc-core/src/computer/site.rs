//! The landing site as the flight computer targets it (model §13), and why it gives it up.

use crate::estimation::along_track::AlongTrackParams;
use crate::guidance::coast::ignition::IgnitionParams;
use crate::guidance::phase_a::PhaseASite;
use crate::guidance::phase_b::site_hold::SiteHoldParams;

use super::FlightComputer;

/// A landing site as the flight computer targets it (model §13): phase (a) to it, phase (b)
/// holding it on its own along-track estimate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SiteTarget {
    /// The site and the site laws of phase (a).
    pub site: PhaseASite,
    /// Phase (a) targets the site while the solution in force has more than this to go, s; the
    /// last samples fly the free-range problem to the hover point.
    pub horizon: f64,
    /// Phase (b)'s reference velocity (model §13.5).
    pub hold: SiteHoldParams,
    /// Phase (b)'s along-track estimate (model §13.5).
    pub along_track: AlongTrackParams,
    /// The ignition rules of the coast (model §13.4).
    pub ignition: IgnitionParams,
}

/// Why the flight computer gave its landing site up (model §13.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SiteAbandon {
    /// The latest-ignition rule fired during a coast: the start sinks.
    LatestIgnition,
    /// The optimal law's arc to the site passed more than 5 m below the hover point before its
    /// end (a stretched minimum-time arc has no altitude constraint).
    ArcDives,
    /// At the mid-course coast's check, the site lay short of the reach by more than
    /// `recoast.max_short_m`; without the check, so it did at ignition (a start whose first
    /// coast sample finds itself already beyond the site).
    ShortOfReach,
    /// The free-range finish the site arc hands over to (`horizon` before its end) would turn
    /// the thrust by more than 45 deg, or has no solution there: the arc reaches it diving,
    /// high and slow, where the minimum-time finish thrusts down first or cannot start
    /// (model §13.3).
    FinishTurns,
    /// At phase (b)'s first sample the site lay farther than phase (b) pursues
    /// (`hold.hover_range_m`; `hold.capture_radius_m` without the hover): the vehicle lands
    /// where phase (a) left it. Recorded only: the flight is the same.
    OutOfRange,
}

impl SiteAbandon {
    /// Its name in the records: `latest_ignition`, `arc_dives`, `short_of_reach`,
    /// `finish_turns`, `out_of_range`.
    pub const fn name(self) -> &'static str {
        match self {
            SiteAbandon::LatestIgnition => "latest_ignition",
            SiteAbandon::ArcDives => "arc_dives",
            SiteAbandon::ShortOfReach => "short_of_reach",
            SiteAbandon::FinishTurns => "finish_turns",
            SiteAbandon::OutOfRange => "out_of_range",
        }
    }
}

/// When, why and by how much the flight computer gave its landing site up (model §13.4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SiteGivenUp {
    /// Why.
    pub reason: SiteAbandon,
    /// The time of the sample that gave it up, s (a coast sample's or a phase (a) sample's).
    pub t: f64,
    /// The reason's measure, m: with [`SiteAbandon::LatestIgnition`] and
    /// [`SiteAbandon::ShortOfReach`] the site's distance beyond the braking arc's predicted
    /// reach at that sample (negative: short of it); with [`SiteAbandon::ArcDives`] the arc's
    /// predicted lowest altitude relative to the hover point (negative: below it); with
    /// [`SiteAbandon::FinishTurns`] the predicted turn, deg (not m; 180 for a finish with no
    /// solution); with
    /// [`SiteAbandon::OutOfRange`] the site fix at phase (b)'s first sample, the position less
    /// the site's (positive beyond it).
    pub measure_m: f64,
}

impl FlightComputer {
    /// Gives the site up (`given_up` says when, why and by how much): phase (a) flies the
    /// free-range problem from now on and phase (b) does not hold (model §13: a start ignited
    /// by the latest-ignition rule, or whose site arc dives, lands short of the site rather
    /// than fly an arc without an altitude constraint).
    pub fn abandon_site(&mut self, given_up: SiteGivenUp) {
        if self.site.take().is_some() {
            self.abandoned = Some(given_up);
        }
    }

    /// Records the site as given up where the flight goes on unchanged (phase (b) that does not
    /// pursue it, [`SiteAbandon::OutOfRange`]); the first give-up is the one kept.
    pub(super) fn record_site_given_up(&mut self, given_up: SiteGivenUp) {
        self.abandoned.get_or_insert(given_up);
    }

    /// Why the flight computer gave its landing site up, if it did.
    pub fn site_abandoned(&self) -> Option<SiteAbandon> {
        self.abandoned.map(|g| g.reason)
    }

    /// When, why and by how much the flight computer gave its landing site up, if it did.
    pub fn site_given_up(&self) -> Option<SiteGivenUp> {
        self.abandoned
    }
}
