//! The coast mode (model §13.4): with a landing site the vehicle coasts on its orbit from t = 0,
//! the flight software predicting the reach of the braking arc at every guidance sample and
//! deciding when to ignite ([`crate::guidance::coast::ignition`]), its attitude slewed to the
//! ignition attitude. The mid-course coast's check, a phase (a) sample after ignition, may cut
//! the engine and coast again; a latest ignition may start the raise or give the site up.

use crate::error::{GncError, GuidanceError};
use crate::guidance::coast::ignition::{
    CoastGuidance, IgnitionDecision, IgnitionParams, IgnitionReason, predict_reach, reach_solver,
};
use crate::guidance::phase_a::optimal::TiltLimit;
use crate::measurement::DescentMeasurement;
use crate::numerics::math::AttitudeCommand;

use super::{ControlOutput, FlightComputer, SiteAbandon, SiteGivenUp, SiteTarget};

impl FlightComputer {
    /// A coast sample at time t, every dt_a from t = 0 until ignition (model §13.4): the reach
    /// of the braking arc predicted from this measurement with the flight software's models
    /// ([`CoastGuidance::sample`]), and the ignition rules' decision
    /// ([`crate::guidance::coast::ignition::IgnitionScheduler`]), with the raise ahead ([`CoastGuidance::sample`]:
    /// [`IgnitionReason::Raise`] starts the raise, [`crate::guidance::coast::raise`]). A latest ignition that
    /// comes first, with the site more than one sample's advance of the reach beyond it
    /// (margin included) and before any braking arc, starts the raise too (an arc stretched
    /// to the site from a start that sinks has no altitude constraint and dives into the
    /// ground); one closer keeps the site, its arc guarded by the dive check. Without the
    /// raise (`max_s` = 0), or after a braking arc, a latest ignition gives the site up: phase
    /// (a) then flies the free-range problem. So does an ignition with the site short of the
    /// reach by more than `recoast.max_short_m` (a start that reaches the coast's first sample
    /// already beyond the site: the arc shortened by kilometres dives, and its free-range finish
    /// crashes), unless the mid-course coast's check is still to come, which decides it on the
    /// measured thrust (the mid-course coast's check).
    ///
    /// Errors: no site (`site`), a measurement field out of its bound, or `t` refused by
    /// [`FlightComputer::check_time`], named; a refused call changes nothing.
    ///
    /// Worst case: that of [`CoastGuidance::sample`].
    pub fn coast_sample(&mut self, t: f64, m: &DescentMeasurement) -> Result<IgnitionDecision, GncError> {
        m.validate()?;
        self.check_time(t)?;
        let (Some(site), Some(coast)) = (self.site, self.coast.as_mut()) else {
            return Err(GncError { name: "site", value: f64::NAN, bound: "set (FlightComputer::with_site)" });
        };
        self.clock = t;
        let problem = self.target.optimal_problem(m, TiltLimit::NONE);
        let decision = coast.sample(t, &problem, m.xi, site.site.xi_at(t), site.site.rate)?;
        if let IgnitionDecision::IgniteAt { time, reason, excess_m } = decision {
            self.ignited_at = Some(time);
            let raise = &site.ignition.raise_burn;
            if reason == IgnitionReason::Raise {
                self.raise_started = Some(time);
            } else if reason == IgnitionReason::LatestIgnition {
                if !raise.enabled() || self.braked {
                    let reason = SiteAbandon::LatestIgnition;
                    self.abandon_site(SiteGivenUp { reason, t, measure_m: excess_m });
                } else if excess_m - site.ignition.margin_m > site.ignition.coast_rate_m_s * self.target.dt {
                    self.raise_started = Some(time);
                }
            } else if !self.recoast_pending && excess_m < -site.ignition.recoast.max_short_m {
                // A site this far short of the reach needs an arc shortened by kilometres,
                // which dives and ends in a state neither law's free-range finish recovers.
                let reason = SiteAbandon::ShortOfReach;
                self.abandon_site(SiteGivenUp { reason, t, measure_m: excess_m });
            }
        }
        Ok(decision)
    }

    /// One control cycle of the coast at time t: [`FlightComputer::control_cycle`] towards the
    /// ignition attitude of the last coast sample ([`CoastGuidance::attitude`]; vertical before
    /// the first). Constant work, as there.
    pub fn coast_control_cycle(&mut self, t: f64, m: &DescentMeasurement) -> ControlOutput {
        let command = match &self.coast {
            Some(c) => c.attitude(t, m.xi, m.v_t / m.r),
            None => AttitudeCommand { psi: m.xi, psi_dot: m.v_t / m.r, psi_ddot: 0.0 },
        };
        self.control_cycle_to(t, m, command)
    }

    /// The mid-course coast's check (model §13.4, [`crate::guidance::coast::ignition::RecoastParams`]): the
    /// reach predicted from this measurement with the thrust measured since ignition
    /// ([`predict_reach`]). The site beyond it by more than `threshold_m`: the coast
    /// that follows (its ignition when the site is `margin_m` beyond the reach);
    /// short of it by more than `max_short_m`: the site is given up
    /// ([`FlightComputer::abandon_site`]); else `None` and phase (a) targets the site.
    pub(super) fn recoast_probe(
        &mut self,
        target: &SiteTarget,
        t: f64,
        m: &DescentMeasurement,
    ) -> Result<Option<CoastGuidance>, GuidanceError> {
        let p = &target.ignition.recoast;
        let problem = self.target.optimal_problem(m, TiltLimit::NONE);
        let Ok(pred) = predict_reach(&reach_solver(), &problem, None, self.target.radius) else {
            return Ok(None);
        };
        let excess = pred.site_excess(m.xi, target.site.xi_at(t), target.site.rate, self.target.radius);
        if excess > p.threshold_m {
            // No raise after a braking arc (a latest ignition then gives the site up).
            let params = IgnitionParams { margin_m: p.margin_m, ..target.ignition }.without_raise_ahead();
            let hover = self.target.x_f - self.target.radius;
            return Ok(Some(CoastGuidance::new(params, hover, self.target.dt)?));
        }
        if excess < -p.max_short_m {
            self.abandon_site(SiteGivenUp { reason: SiteAbandon::ShortOfReach, t, measure_m: excess });
        }
        Ok(None)
    }
}
