//! The optimality gap (`--optimality`, model §12) and the optimal guidance law
//! (`phase_a.guidance = "optimal"`).

use gnc_core::GuidanceLaw;
use lander_sim::optimality::{annotate, minimum_time};
use lander_sim::sim::InitialState;
use lander_sim::{CampaignOptions, Config, fly, fly_run, run_campaign};

/// The nominal start's minimum time is the check value of model §12, 360.11 s (the independent
/// solver: 360.11219 s; the reference solve is good to ~1e-7 s).
#[test]
fn nominal_minimum_time_is_the_check_value() {
    let cfg = Config::default();
    let t = minimum_time(&cfg, &InitialState::nominal(&cfg)).unwrap();
    assert!((t - 360.11).abs() < 0.05, "{t}");
    assert!((t - 360.112_189_478_838).abs() < 1e-4, "{t}");
}

/// The paper's guidance from the nominal start flies phase (a) in 365.65 s: a gap of 1.54%
/// (model §12), in the record with its minimum time.
#[test]
fn flat_gap_of_the_nominal_start() {
    let cfg = Config::default();
    let mut r = fly(&cfg, 0, InitialState::nominal(&cfg), false).unwrap().record;
    assert_eq!((r.phase_a_optimal_s, r.optimality_gap), (None, None), "off: nothing computed");
    annotate(&cfg, &mut r);
    let gap = r.optimality_gap.unwrap();
    assert!((gap - 0.0154).abs() < 0.0005, "{gap}");
    assert_eq!(r.guidance_fallbacks, 0);
}

/// `optimality` on changes no flown number, only adds the two fields; off leaves them empty.
#[test]
fn optimality_option_only_adds_fields() {
    let cfg = Config::default();
    let off = run_campaign(&cfg, 1, 8, &CampaignOptions::default()).unwrap();
    let on = run_campaign(&cfg, 1, 8, &CampaignOptions { optimality: true, ..CampaignOptions::default() })
        .unwrap();
    assert!(off.summary.optimality_gap.is_none());
    let stats = on.summary.optimality_gap.unwrap();
    assert_eq!(stats.count, 8);
    // Model §12: eight dispersed runs measured 1.3% to 1.7%.
    assert!(stats.min > 0.010 && stats.max < 0.020, "{stats:?}");
    for (a, b) in off.records.iter().zip(&on.records) {
        let mut b = b.clone();
        b.phase_a_optimal_s = None;
        b.optimality_gap = None;
        assert_eq!(*a, b);
    }
}

/// The optimal law flies the nominal start and a dispersed run softly with a phase (a) within
/// 0.2% of the minimum time and no fallback. (The gap can be slightly negative: phase (a) ends
/// when the last solution's time runs out, near but not exactly at the hover target.)
#[test]
fn optimal_law_flies_near_the_minimum_time() {
    let mut cfg = Config::default();
    cfg.phase_a.guidance = GuidanceLaw::Optimal;
    for index in [0, 7] {
        let mut r = fly_run(&cfg, 1, index, 1.0, false).unwrap().record;
        annotate(&cfg, &mut r);
        assert!(r.success, "run {index}: {:?}", r.failure);
        assert_eq!(r.guidance_fallbacks, 0, "run {index}");
        let gap = r.optimality_gap.unwrap();
        assert!(gap.abs() < 0.002, "run {index}: gap {gap}");
    }
}

/// The terminal tilt limit of the optimal law (model §12, "Terminal tilt"): the nominal start
/// and two dispersed runs enter phase (b) within a degree of the limit's final tilt (the
/// unconstrained extremal arrives about 63 deg from vertical), near the hover target, and land
/// softly. Without the limit the nominal start still arrives more than 55 deg from vertical.
#[test]
fn optimal_law_enters_phase_b_near_upright() {
    let mut cfg = Config::default();
    cfg.phase_a.guidance = GuidanceLaw::Optimal;
    let limit = cfg.phase_a.optimal.terminal_tilt_deg;
    assert!(limit < 45.0, "{limit}");
    let nominal = fly(&cfg, 0, InitialState::nominal(&cfg), false).unwrap().record;
    let runs = [
        nominal,
        fly_run(&cfg, 1, 3, 1.0, false).unwrap().record,
        fly_run(&cfg, 1, 7, 1.0, false).unwrap().record,
    ];
    for r in &runs {
        let pc = r.phase_change.unwrap();
        assert!(pc.tilt_deg.abs() <= limit + 1.0, "run {}: tilt {} deg", r.index, pc.tilt_deg);
        assert!((pc.altitude - 50.0).abs() < 1.5 && pc.v_r.abs() < 0.5 && pc.v_t_rel.abs() < 0.5, "{pc:?}");
        assert!(r.success, "run {}: {:?}", r.index, r.failure);
        assert_eq!(r.guidance_fallbacks, 0);
    }
    cfg.phase_a.optimal.terminal_tilt_deg = 180.0;
    let free = fly(&cfg, 0, InitialState::nominal(&cfg), false).unwrap().record;
    let tilt = free.phase_change.unwrap().tilt_deg;
    assert!(tilt.abs() > 55.0, "{tilt}");
}

/// The flat law (the default) does not read `[phase_a.optimal]`: its records are bit for bit the
/// same whatever the optimal law's settings (the committed flight-software log of run 7,
/// `fsw_log.rs`, pins the flat law's numbers themselves).
#[test]
fn flat_law_ignores_the_optimal_settings() {
    let cfg = Config::default();
    let mut other = Config::default();
    other.phase_a.optimal.terminal_tilt_deg = 180.0;
    other.phase_a.optimal.steps = 16;
    let a = run_campaign(&cfg, 1, 6, &CampaignOptions::default()).unwrap();
    let b = run_campaign(&other, 1, 6, &CampaignOptions::default()).unwrap();
    assert_eq!(a.records, b.records);
}

/// Bad `[phase_a.optimal]` settings are errors naming the field.
#[test]
fn optimal_settings_are_validated() {
    let mut cfg = Config::default();
    cfg.phase_a.optimal.max_iterations = 0;
    let e = cfg.validate().unwrap_err().to_string();
    assert!(e.contains("optimal.max_iterations"), "{e}");
    let toml = "[phase_a]\nguidance = \"optimal\"\n[phase_a.optimal]\nsteps = 48\n";
    let cfg = Config::from_toml_str(toml).unwrap();
    assert_eq!(cfg.phase_a.guidance, GuidanceLaw::Optimal);
    assert_eq!(cfg.phase_a.optimal.steps, 48);
    let mut cfg = Config::default();
    cfg.phase_a.optimal.terminal_tilt_rate_deg_s = -1.0;
    let e = cfg.validate().unwrap_err().to_string();
    assert!(e.contains("optimal.terminal_tilt_rate_deg_s"), "{e}");
}

/// With a landing site the reference is the minimum time to the site from the state at
/// ignition (model §13): the optimal law's site solve from the start coasted to the run's
/// ignition, the site's hover point reached (its miss at t_f within a millimetre), longer than
/// the free-range minimum time from the same state (the site lies beyond that arc's end, and
/// the free-range reference, which this replaced, ignored it). The optimal law flown to the
/// site is within 0.5% of it: against the free-range reference its gap would include the site's
/// cost.
#[test]
fn with_a_site_the_reference_is_the_minimum_time_to_the_site() {
    use lander_sim::model::site::{Site, coasted};
    use lander_sim::optimality::solve_to_site;
    let mut cfg = Config::from_toml_str(include_str!("../../../configs/pinpoint.toml")).unwrap();
    cfg.phase_a.guidance = GuidanceLaw::Optimal;
    let site = Site::of(&cfg).unwrap();
    for index in [3, 5] {
        let mut r = fly_run(&cfg, 1, index, 1.0, false).unwrap().record;
        assert!(r.success && r.site_given_up.is_none(), "{r:?}");
        annotate(&cfg, &mut r);
        let ignition = r.coast_s.unwrap();
        let s = coasted(&cfg, &r.initial, ignition);
        let start = InitialState { r: s.r, xi: s.xi, v_r: s.v_r, v_t: s.v_t, ..r.initial };
        let sol = solve_to_site(&cfg, &start, &site, ignition).unwrap();
        assert_eq!(r.phase_a_optimal_s, Some(sol.t_f));
        let arrival = start.xi + sol.state(sol.t_f).dxi;
        assert!(site.miss(arrival, ignition + sol.t_f).abs() < 1e-3, "run {index}: the site reached");
        let free = minimum_time(&cfg, &start).unwrap();
        assert!(sol.t_f > free, "run {index}: {} against the free range's {free}", sol.t_f);
        let gap = r.optimality_gap.unwrap();
        assert!((0.0..0.005).contains(&gap), "run {index}: gap {gap}");
    }
}
