//! The phase (b) mode (paper Sect. 3.2): every dt_b the bang-off-bang command of the main
//! engine and the side jets for the next interval; with a landing site the hold of model §13.5
//! on the along-track estimate ([`crate::estimation::along_track`]), and first the hover where
//! phase (a) left more than a descent corrects ([`super::hover`]).

use crate::error::GncError;
use crate::estimation::along_track::AlongTrackEstimator;
use crate::guidance::phase_b::bang_off_bang::BangOffBangCommand;
use crate::guidance::phase_b::site_hold::{hover_velocity, reference_velocity};
use crate::measurement::DescentMeasurement;

use super::hover::Hover;
use super::site::{SiteAbandon, SiteGivenUp};
use super::{FlightComputer, Mode};

/// Phase (b)'s along-track estimate of the downrange error and the time it was last updated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct SiteEstimate {
    /// The estimate of the downrange error.
    pub(super) estimator: AlongTrackEstimator,
    /// The time of its last update, s.
    pub(super) t: f64,
    /// The hover to the site.
    pub(super) hover: Hover,
}

impl FlightComputer {
    /// Phase (b) guidance sample (paper Sect. 3.2): engine and side-jet allocation for the next
    /// interval; the flight software remembers the engine command for its hysteresis. With
    /// thrust estimation the thrust it predicts with, and with delay identification the delays
    /// ([`FlightComputer::engine_delays`]), are set first (only here, where they are used; the
    /// error names a value out of its bound).
    ///
    /// Worst case: constant work, that of [`BangOffBang::command`] (no loop).
    pub fn phase_b_sample(&mut self, m: &DescentMeasurement) -> Result<BangOffBangCommand, GncError> {
        self.phase_b_command(m, 0.0, None)
    }

    /// Phase (b) guidance sample at time t: [`FlightComputer::phase_b_sample`], and with a
    /// landing site the hold of model §13.5: the along-track estimate of the downrange error
    /// e (position less the site's, surface metres, positive beyond it) is propagated from the
    /// previous sample on the measured velocity, de/dt = R_M (v_t / r - omega_M), and updated by
    /// this sample's fix R_M (xi - xi_site(t)) ([`AlongTrackEstimator`]); step 5 then tracks
    /// v_ref = [`reference_velocity`] of the estimate at the measured altitude. Without a site
    /// its command is [`FlightComputer::phase_b_sample`]'s, bit for bit.
    ///
    /// Errors: those of [`FlightComputer::phase_b_sample`], and `t` refused by
    /// [`FlightComputer::check_time`] (named; the flight computer unchanged).
    ///
    /// Worst case: constant work, [`FlightComputer::phase_b_sample`]'s and a scalar filter step.
    pub fn phase_b_sample_at(
        &mut self,
        t: f64,
        m: &DescentMeasurement,
    ) -> Result<BangOffBangCommand, GncError> {
        m.validate()?;
        self.check_time(t)?;
        self.clock = t;
        let v_ref = match self.hold_site {
            None => 0.0,
            Some(target) => {
                let radius = self.target.radius;
                let fix = radius * (m.xi - target.site.xi_at(t));
                let rate = radius * (m.v_t / m.r - target.site.rate);
                let mut estimate = match self.site_estimate {
                    None => {
                        let estimator = AlongTrackEstimator::new(fix, target.along_track)?;
                        if !target.hold.pursues(fix) {
                            // Phase (b) lands where phase (a) left it: the site is given up here.
                            let reason = SiteAbandon::OutOfRange;
                            self.record_site_given_up(SiteGivenUp { reason, t, measure_m: fix });
                        }
                        SiteEstimate { estimator, t, hover: Hover::at_first_sample(t, fix, &target.hold) }
                    }
                    Some(mut e) => {
                        e.estimator.propagate(rate, t - e.t)?;
                        e.t = t;
                        e
                    }
                };
                estimate.estimator.fix(fix)?;
                let e = estimate.estimator.position();
                let hold = &target.hold;
                if estimate.hover.holding() {
                    let sigma = estimate.estimator.sigma();
                    estimate.hover = estimate.hover.after(t, e, sigma, rate, self.body_vertical(m), hold);
                }
                self.site_estimate = Some(estimate);
                if estimate.hover.holding() {
                    let v_ref = hover_velocity(e, hold);
                    return self.phase_b_command(m, v_ref, Some(hold.hover_altitude_m));
                }
                reference_velocity(e, m.r - radius, hold)?
            }
        };
        self.phase_b_command(m, v_ref, None)
    }

    /// The downrange error the flight software believes, m (its position less the site's,
    /// surface metres, positive beyond it): phase (b)'s along-track estimate once it runs, `None`
    /// before and without a site.
    pub fn site_error_estimate(&self) -> Option<f64> {
        self.site_estimate.map(|e| e.estimator.position())
    }

    /// Phase (b)'s command with step 5 tracking `v_ref` ([`BangOffBang::command_with_reference`]).
    /// With `hover` = Some(h), the hover at h m ([`BangOffBang::hover_command`]).
    fn phase_b_command(
        &mut self,
        m: &DescentMeasurement,
        v_ref: f64,
        hover: Option<f64>,
    ) -> Result<BangOffBangCommand, GncError> {
        if self.thrust.enabled() {
            self.bang_off_bang.set_thrust(self.thrust.thrust())?;
        }
        if self.delays.enabled() {
            let (ignition, shutdown) = self.engine_delays();
            self.bang_off_bang.set_engine_delays(ignition, shutdown)?;
        }
        let cmd = match hover {
            None => self.bang_off_bang.command_with_reference(m, self.engine_on, v_ref)?,
            Some(h) => self.bang_off_bang.hover_command(m, self.engine_on, v_ref, h)?,
        };
        self.engine_on = cmd.main_engine_on;
        self.mode = if hover.is_some() { Mode::Hover } else { Mode::PhaseB };
        Ok(cmd)
    }
}
