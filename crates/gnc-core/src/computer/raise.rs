//! The raise mode (model §13.4, [`crate::guidance::coast::raise`]): a start that sinks burns
//! along the local vertical until its sink is arrested, then coasts again under the ignition
//! rules. Its samples are phase (a) samples: each plans the burn to the predicted arrest, and
//! the raise's end is a sample of its own.

use crate::error::GuidanceError;
use crate::guidance::coast::ignition::{CoastGuidance, predict_reach, reach_solver};
use crate::guidance::coast::raise::{RaiseParams, RaiseSolution, raised};
use crate::guidance::phase_a::PhaseASolution;
use crate::guidance::phase_a::optimal::TiltLimit;
use crate::measurement::DescentMeasurement;

use super::{ActiveSolution, FlightComputer, PhaseASample, SiteAbandon, SiteGivenUp};

impl FlightComputer {
    /// A phase (a) sample of a raise ([`crate::guidance::coast::raise`]), while one is in progress: the raise
    /// again from this measurement, planned to the sink's arrest ([`raised`]), or, where the
    /// site's excess over the reach would fall first below the ignition margin plus one
    /// sample's advance at the coast rate (the coast after the raise, for the slew to the
    /// ignition attitude), to the instant it does (interpolated linearly between the excess
    /// predicted now and at the arrest); the raise's end is a sample of its own. With the sink
    /// arrested, at the planned end, or with the site within one control cycle's advance of
    /// that, the coast that follows under the ignition rules of the first, without the raise
    /// ahead ([`PhaseASample::Coast`]). A raise still in progress after `max_s` gives the site
    /// up, and this sample flies the free-range problem (`None`).
    ///
    /// Worst case: two [`predict_reach`] (the excess now and at the arrest) and one [`raised`].
    pub(super) fn raise_sample(
        &mut self,
        t: f64,
        m: &DescentMeasurement,
    ) -> Result<Option<PhaseASample>, GuidanceError> {
        let (Some(t0), Some(target)) = (self.raise_started, self.site) else {
            self.raise_started = None;
            return Ok(None);
        };
        let p = target.ignition.raise_burn;
        // The raise leaves one sample's coast before the ignition, for the slew to its attitude.
        let margin = target.ignition.margin_m + target.ignition.coast_rate_m_s * self.target.dt;
        m.validate()?;
        let problem = self.target.optimal_problem(m, TiltLimit::NONE);
        let solver = reach_solver();
        let excess_now = match predict_reach(&solver, &problem, None, self.target.radius) {
            Ok(pred) => pred.site_excess(m.xi, target.site.xi_at(t), target.site.rate, self.target.radius),
            Err(GuidanceError::InvalidInput(e)) => return Err(e.into()),
            Err(_) => f64::INFINITY,
        };
        let cycle = self.pwm.duty_cycle;
        let planned_end = match self.active {
            Some(a) if t > t0 && a.solution.ends_in_sample() => Some(a.end_time()),
            _ => None,
        };
        let left = p.max_s - (t - t0);
        let at_margin = excess_now - margin <= target.ignition.coast_rate_m_s * cycle;
        let ended = m.v_r >= p.end_v_r_m_s
            || (t > t0 && at_margin)
            || (left > 1e-9 && planned_end.is_some_and(|end| t >= end - 1e-9));
        if ended {
            self.end_raise(t, t0);
            let hover = self.target.x_f - self.target.radius;
            let params = target.ignition.without_raise_ahead();
            self.coast = Some(CoastGuidance::new(params, hover, self.target.dt)?);
            self.active = None;
            return Ok(Some(PhaseASample::Coast));
        }
        if left <= 1e-9 {
            // The raise's solution ends now: this sample solves the free-range problem afresh.
            self.end_raise(t, t0);
            let reason = SiteAbandon::LatestIgnition;
            self.abandon_site(SiteGivenUp { reason, t, measure_m: excess_now });
            self.active = None;
            return Ok(None);
        }
        let plan = raised(&problem, &RaiseParams { max_s: left, ..p }).map(|end| {
            let excess_end = predict_reach(&solver, &end.problem, None, self.target.radius).map(|pred| {
                let site_xi = target.site.xi_at(t + end.duration);
                pred.site_excess(m.xi + end.dxi, site_xi, target.site.rate, self.target.radius)
            });
            match excess_end {
                Ok(e) if e < margin && excess_now.is_finite() && excess_now > e => {
                    end.duration * (excess_now - margin) / (excess_now - e)
                }
                _ => end.duration,
            }
        });
        let t_go = plan.unwrap_or(left).clamp(cycle, left.max(cycle));
        let raise = RaiseSolution::new(m, t_go)?;
        let active = ActiveSolution { solution: PhaseASolution::Raise(raise), t_k: t, xi_k: m.xi };
        self.activate(active);
        Ok(Some(PhaseASample::Solved(active)))
    }

    /// Ends the raise started at `t0` at time t, adding its burn to `raised_s`.
    pub(super) fn end_raise(&mut self, t: f64, t0: f64) {
        self.raise_started = None;
        *self.raised_s.get_or_insert(0.0) += t - t0;
    }

    /// How long the raises of a latest ignition burned, s ([`crate::guidance::coast::raise`]): the time so far
    /// while one burns, `None` without a raise.
    pub fn raise_duration(&self, t: f64) -> Option<f64> {
        match (self.raised_s, self.raise_started) {
            (done, Some(t0)) => Some(done.unwrap_or(0.0) + (t - t0)),
            (done, None) => done,
        }
    }
}
