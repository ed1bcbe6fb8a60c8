//! The optimality gap of a run (model §12): the minimum time of phase (a) from the run's initial
//! state and initial mass to the hover target, a point mass with the truth model's gravity (J2
//! radial term), thrust and mass depletion, solved by [`gnc_core::guidance::phase_a::optimal`], and
//! `optimality_gap = phase_a_duration_s / phase_a_optimal_s - 1`.
//!
//! Asked for with `--optimality` (CLI), `CampaignOptions::optimality`, `optimality=True`
//! (Python); without it the fields stay `None` (empty in runs.csv, NaN in pandas) and nothing
//! is computed.

use gnc_core::{
    GuidanceError, OptimalGuidance, OptimalProblem, OptimalSettings, OptimalSite, OptimalSiteProblem,
    OptimalSolution, TiltLimit,
};

use crate::config::Config;
use crate::flight::record::RunRecord;
use crate::model::initial::InitialState;
use crate::model::site::Site;

/// RK4 steps of the reference solve: 64 (t_f within ~3e-8 s of the converged value, shown by
/// step halving in `gnc-core/tests/optimal_phase_a.rs`), independent of the flight law's
/// `[phase_a.optimal]` settings.
pub const REFERENCE_STEPS: u32 = 64;

/// The minimum-time problem of `initial` with the configuration's truth model (mass: the
/// configured initial mass).
pub fn reference_problem(cfg: &Config, initial: &InitialState) -> OptimalProblem {
    OptimalProblem {
        r0: initial.r,
        v_r0: initial.v_r,
        v_t0: initial.v_t,
        m0: cfg.vehicle.mass,
        mu: cfg.moon.mu,
        radius: cfg.moon.radius,
        j2: cfg.moon.j2,
        thrust: cfg.vehicle.thrust,
        exhaust_velocity: cfg.vehicle.main_exhaust_velocity,
        r_f: cfg.moon.radius + cfg.phase_a.hover_altitude,
        v_t_f: cfg.moon.rotation_rate * cfg.moon.radius,
        // The reference is the minimum-time problem itself: no terminal tilt limit.
        tilt_limit: TiltLimit::NONE,
    }
}

/// The minimum time of phase (a) from `initial` (s), `None` when the solve fails.
pub fn minimum_time(cfg: &Config, initial: &InitialState) -> Option<f64> {
    let settings = OptimalSettings { steps: REFERENCE_STEPS, ..OptimalSettings::default() };
    let sol = OptimalGuidance::new(settings).solve(&reference_problem(cfg, initial), None).ok()?;
    sol.t_f.is_finite().then_some(sol.t_f)
}

/// The minimum-time problem of `initial`, igniting at time `t` of the run's clock, to the hover
/// point above `site` (model §13): [`reference_problem`] with the hover point's central angle at
/// arrival fixed, the site `site.xi(t) - initial.xi` beyond the start at ignition and turning
/// with the Moon.
pub fn reference_site_problem(
    cfg: &Config,
    initial: &InitialState,
    site: &Site,
    t: f64,
) -> OptimalSiteProblem {
    OptimalSiteProblem {
        problem: reference_problem(cfg, initial),
        site: OptimalSite { xi_f: site.xi(t) - initial.xi, xi_rate: site.rotation_rate },
    }
}

/// The minimum-time phase (a) of `initial`, igniting at `t`, to `site` (the optimal law's site
/// solve, [`OptimalGuidance::solve_site`], with the reference's steps).
pub fn solve_to_site(
    cfg: &Config,
    initial: &InitialState,
    site: &Site,
    t: f64,
) -> Result<OptimalSolution, GuidanceError> {
    let settings = OptimalSettings { steps: REFERENCE_STEPS, ..OptimalSettings::default() };
    OptimalGuidance::new(settings).solve_site(&reference_site_problem(cfg, initial, site, t), None)
}

/// Fills `phase_a_optimal_s` and `optimality_gap` of a flown record (the gap only when phase
/// (a) ended).
///
/// With a landing site phase (a) starts at ignition: the reference is the minimum time to the
/// site (model §13, [`solve_to_site`]) from the start coasted to the run's ignition time (the
/// truth model without errors, [`crate::model::site::coasted`], the configured mass), and the
/// duration is counted from ignition. A run that gave the site up is measured against the
/// free-range minimum time from the same state, the problem it then flew; a solve that fails
/// leaves the reference empty.
pub fn annotate(cfg: &Config, record: &mut RunRecord) {
    let coast = record.coast_s.unwrap_or(0.0);
    let optimal = match record.coast_s {
        None => minimum_time(cfg, &record.initial),
        Some(t) => {
            let s = crate::model::site::coasted(cfg, &record.initial, t);
            let start = InitialState { r: s.r, xi: s.xi, v_r: s.v_r, v_t: s.v_t, ..record.initial };
            match Site::of(cfg) {
                Some(site) if record.site_given_up.is_none() => {
                    solve_to_site(cfg, &start, &site, t).ok().map(|sol| sol.t_f).filter(|t| t.is_finite())
                }
                _ => minimum_time(cfg, &start),
            }
        }
    };
    record.phase_a_optimal_s = optimal;
    record.optimality_gap = match (record.phase_change, optimal) {
        (Some(pc), Some(t)) if t > 0.0 => Some((pc.time - coast) / t - 1.0),
        _ => None,
    };
}
