//! Landing at a site at the ends of the accepted window (model §13.4, docs/site.md "Safe at
//! every accepted site"): a start that cannot reach its site fails as `site_unreachable` or
//! gives the site up, recorded with its reason and time, and lands where it can; a site never
//! makes a run crash or diverge that lands soft without it.
//!
//! The default tier flies 200 dispersed runs at the window's lower end (where about half the
//! starts reach the coast's first sample already beyond the site), its middle and its upper end,
//! in the ideal world; the slow tier 1,000 at each, in the ideal world and under the reference
//! error budget.

use lander_sim::model::site::{self, SHORT_OF_REACH};
use lander_sim::montecarlo::{CampaignOptions, run_campaign};
use lander_sim::{Config, FailureReason, InitialState, RunRecord, fly_run};

/// The miss beyond which a run must have given its site up, m: the hover's release radius and
/// the navigation's bias are metres, phase (a)'s errors under the budget tens of metres
/// (docs/site.md, "Under errors": |miss| p99.7 32 m); a site given up is missed by kilometres.
const NEAR_M: f64 = 50.0;

fn pinpoint() -> Config {
    Config::from_toml_str(include_str!("../../../configs/pinpoint.toml")).unwrap()
}

fn budget_site() -> Config {
    let text = [
        include_str!("../../../configs/error-budget.toml"),
        include_str!("../../../configs/pinpoint-errors.toml"),
    ]
    .join("\n");
    Config::from_toml_str(&text).unwrap()
}

/// The accepted window's ends, km, as the validation computes them (rounded inward to the
/// metre), and its middle.
fn edges(cfg: &Config) -> [f64; 3] {
    let (lo, hi) = site::window(cfg, &InitialState::nominal(cfg)).unwrap();
    let (lo, hi) = site::inward_km((lo - SHORT_OF_REACH) / 1e3, hi / 1e3);
    [lo, 0.5 * (lo + hi), hi]
}

fn at(cfg: &Config, km: Option<f64>) -> Config {
    let mut cfg = cfg.clone();
    cfg.target.site_downrange_km = km;
    cfg.validate().unwrap();
    cfg
}

/// A run that failed for another reason than an unreachable site.
fn failed(r: &RunRecord) -> bool {
    !r.success && !matches!(r.failure, Some(FailureReason::SiteUnreachable(..)))
}

/// Flies `runs` of seed 1 with the site at each of the window's ends and its middle, and the
/// same runs without a site; checks every run against the requirement and returns, per site,
/// (soft, site_unreachable, given up, beyond 50 m).
fn check_edges(cfg: &Config, runs: u64) -> Vec<(u64, u64, u64, u64)> {
    check_sites(cfg, runs, &edges(cfg))
}

/// [`check_edges`] at the sites `sites_km`.
fn check_sites(cfg: &Config, runs: u64, sites_km: &[f64]) -> Vec<(u64, u64, u64, u64)> {
    let opts = CampaignOptions::default();
    let free = run_campaign(&at(cfg, None), 1, runs, &opts).unwrap().records;
    let mut counts = Vec::new();
    for &km in sites_km {
        let c = run_campaign(&at(cfg, Some(km)), 1, runs, &opts).unwrap().records;
        let mut n = (0, 0, 0, 0);
        for (r, f) in c.iter().zip(&free) {
            let what =
                format!("site {km} km, run {}: {:?} (without the site: {:?})", r.index, r.failure, f.failure);
            assert!(
                !failed(r) || failed(f),
                "a crash or divergence the run does not have without a site: {what}"
            );
            let unreachable = matches!(r.failure, Some(FailureReason::SiteUnreachable(..)));
            if unreachable {
                n.1 += 1;
                continue;
            }
            let near = r.miss_m.is_some_and(|m| m.abs() <= NEAR_M);
            if !near {
                n.3 += 1;
                assert!(
                    r.site_given_up.is_some() && r.site_given_up_s.is_some() && r.site_given_up_m.is_some(),
                    "landed {:?} m from the site without giving it up: {what}",
                    r.miss_m
                );
            }
            n.0 += u64::from(r.success);
            n.2 += u64::from(r.site_given_up.is_some());
        }
        counts.push(n);
    }
    counts
}

/// Run 23 of seed 1 with the site at 322 km: its first coast sample finds the site 3.8 km short
/// of the reach. Flown there, the arc shortened by kilometres dives at 96 m/s and the flat law's
/// free-range finish, 40 s before the end, turns the thrust by 86 deg and crashes it 1.9 km past
/// the site. The flight computer gives the site up at that sample instead (`short_of_reach`,
/// by the site's distance beyond the reach) and the run lands soft, where it lands without a
/// site.
#[test]
fn a_start_beyond_its_site_gives_it_up_and_lands_soft() {
    let cfg = at(&pinpoint(), Some(322.0));
    let r = fly_run(&cfg, 1, 23, 1.0, false).unwrap().record;
    assert!(r.success, "{:?}", r.failure);
    assert_eq!(r.site_given_up.as_deref(), Some("short_of_reach"));
    assert_eq!(r.site_given_up_s, Some(0.0));
    let measure = r.site_given_up_m.unwrap();
    assert!((-5e3..-cfg.target.recoast.max_short_m).contains(&measure), "{measure}");
    assert_eq!(r.coast_s, Some(0.0));
    let free = fly_run(&at(&cfg, None), 1, 23, 1.0, false).unwrap().record;
    assert!(free.success);
    assert!(r.miss_m.unwrap() > 2e3, "lands beyond the site: {:?}", r.miss_m);
    // It flies the free-range descent from the same ignition (t = 0), as without a site.
    assert_eq!(
        (r.end_time, r.propellant_kg, r.touchdown),
        (free.end_time, free.propellant_kg, free.touchdown)
    );
}

/// 200 runs at each end and in the middle of the accepted window, ideal world (flat law).
#[test]
fn sites_at_the_window_edges_are_safe() {
    let counts = check_edges(&pinpoint(), 200);
    // The lower end is reached by about half the starts; the others are unreachable or give
    // the site up.
    assert!(counts[0].1 > 20 && counts[0].2 > 5, "{counts:?}");
    assert_eq!(counts[1].1, 0, "{counts:?}");
}

/// 1,000 runs at each end and in the middle of the accepted window, ideal world (flat law).
#[test]
#[ignore = "slow: 6,000 runs"]
fn sites_at_the_window_edges_are_safe_1000_runs() {
    let counts = check_edges(&pinpoint(), 1000);
    eprintln!("(soft, site_unreachable, given up, beyond 50 m) per site: {counts:?}");
}

/// 1,000 runs at each end and in the middle of the accepted window under the reference error
/// budget (configs/error-budget.toml with configs/pinpoint-errors.toml).
#[test]
#[ignore = "slow: 6,000 runs under the error budget"]
fn sites_at_the_window_edges_are_safe_under_errors_1000_runs() {
    let counts = check_edges(&budget_site(), 1000);
    eprintln!("(soft, site_unreachable, given up, beyond 50 m) per site: {counts:?}");
}

/// 1,000 runs at each end and in the middle of the accepted window, ideal world, the optimal law
/// (its free-range campaign the reference).
#[test]
#[ignore = "slow: 6,000 runs of the optimal law"]
fn sites_at_the_window_edges_are_safe_with_the_optimal_law_1000_runs() {
    let mut cfg = pinpoint();
    cfg.phase_a.guidance = gnc_core::GuidanceLaw::Optimal;
    let counts = check_edges(&cfg, 1000);
    eprintln!("(soft, site_unreachable, given up, beyond 50 m) per site: {counts:?}");
}

/// 10,000 runs at the window's lower end, ideal world, each law: the campaign where the arcs that
/// hand a dive to their finish appear (1 flat and 4 optimal runs in 10,000 crashed or diverged
/// without the finish check).
#[test]
#[ignore = "slow: 40,000 runs, a quarter of them of the optimal law"]
fn the_window_lower_end_is_safe_10000_runs() {
    let flat = pinpoint();
    let mut optimal = flat.clone();
    optimal.phase_a.guidance = gnc_core::GuidanceLaw::Optimal;
    for cfg in [flat, optimal] {
        let counts = check_sites(&cfg, 10_000, &edges(&cfg)[..1]);
        eprintln!("{:?}: (soft, site_unreachable, given up, beyond 50 m): {counts:?}", cfg.phase_a.guidance);
    }
}

/// Run 9526 of seed 1 at the window's lower end ignites at once, its attitude 90 deg from the
/// ignition attitude, with the site 1.05 km short of its reach: its arc to the site dives (3.6 km
/// up, sinking at 98 m/s, over the site), and the free-range finish it hands over to (40 s before
/// the end with the flat law, 60 s with the optimal law) first thrusts down (a turn of about 110 deg from the arc's thrust): the flat law's
/// finish crashed it (v_r -111 m/s) and the optimal law's diverged. The finish check sees the
/// turn about 100 s before the handover and gives the site up there (`finish_turns`, by the
/// turn in deg); the free-range descent from that sample lands soft, kilometres past the site.
#[test]
fn an_arc_that_hands_a_dive_to_its_finish_gives_the_site_up() {
    let flat = at(&pinpoint(), Some(edges(&pinpoint())[0]));
    let mut optimal = flat.clone();
    optimal.phase_a.guidance = gnc_core::GuidanceLaw::Optimal;
    for cfg in [flat, optimal] {
        let r = fly_run(&cfg, 1, 9526, 1.0, false).unwrap().record;
        let law = cfg.phase_a.guidance;
        assert!(r.success, "{law:?}: {:?}", r.failure);
        assert_eq!(r.site_given_up.as_deref(), Some("finish_turns"), "{law:?}");
        let (at, turn) = (r.site_given_up_s.unwrap(), r.site_given_up_m.unwrap());
        assert!(turn.abs() > 45.0 && turn.abs() <= 180.0, "{law:?}: {turn} deg");
        let handover = r.phase_change.unwrap().time - cfg.target.horizon(law);
        assert!((5.0..=120.0).contains(&(handover - at)), "{law:?}: given up at {at} s");
        assert!(r.miss_m.unwrap() > 1e3, "{law:?}: lands past the site: {:?}", r.miss_m);
    }
}

/// Run 222 of seed 1 under the reference error budget without the flight software's site
/// settings (configs/error-budget.toml's `[target.*]` sections left out, the site of
/// configs/pinpoint.toml alone): its flat-law arc passes over the site 5.2 km up, sinking at
/// 102 m/s, and reaches the handover with its speed along track spent, where the free-range
/// flat law has no solution ("v_y0 <= v_y,f cannot be reached"): the run diverged there. The
/// finish check counts a finish that cannot start as a full turn (180 deg) and gives the site
/// up before it; the run lands soft, kilometres past the site.
#[test]
fn a_finish_that_cannot_start_gives_the_site_up() {
    let mut cfg = Config::from_toml_str(include_str!("../../../configs/error-budget.toml")).unwrap();
    cfg.target = pinpoint().target;
    cfg.validate().unwrap();
    let r = fly_run(&cfg, 1, 222, 1.0, false).unwrap().record;
    assert!(r.success, "{:?}", r.failure);
    assert_eq!(r.site_given_up.as_deref(), Some("finish_turns"));
    assert_eq!(r.site_given_up_m, Some(180.0), "a finish with no solution");
    assert!(r.miss_m.unwrap() > 1e3, "{:?}", r.miss_m);
}

/// Run 272 of seed 1 at the window's lower end (ideal world, flat law) ends its phase (a) about
/// 300 m beyond the site. With phase (b) hovering to sites within 200 m only
/// (`hold.hover_range_m`), phase (b) lands where phase (a) left it; the flight computer
/// records that as the site given up (`out_of_range`, at phase (b)'s first sample, by the fix
/// there): the run is not one of those that land beyond 50 m without a reason.
#[test]
fn a_phase_b_that_cannot_pursue_its_site_gives_it_up() {
    let mut cfg = at(&pinpoint(), Some(edges(&pinpoint())[0]));
    cfg.target.hold.hover_range_m = 200.0;
    let r = fly_run(&cfg, 1, 272, 1.0, false).unwrap().record;
    assert!(r.success, "{:?}", r.failure);
    assert_eq!(r.site_given_up.as_deref(), Some("out_of_range"));
    let (at, fix, miss) = (r.site_given_up_s.unwrap(), r.site_given_up_m.unwrap(), r.miss_m.unwrap());
    assert_eq!(Some(at), r.phase_change.map(|p| p.time), "at phase (b)'s first sample");
    assert!(fix > cfg.target.hold.hover_range_m, "{fix}");
    assert_eq!(r.hover_s, Some(0.0), "no hover");
    assert!((miss - fix).abs() < 20.0, "lands where phase (a) left it: {miss} against {fix}");
}
