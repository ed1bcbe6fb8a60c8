//! Landing at a chosen site (model §13): the coast and the flight computer's ignition, the miss on
//! the rotating Moon, sites across the window, the failures and the validation of `[target]`.

mod pinned;

use lander_sim::model::site::{self, Site};
use lander_sim::montecarlo::{CampaignOptions, run_campaign};
use lander_sim::{Config, FailureReason, InitialState, fly};

fn with_site(km: f64) -> Config {
    let mut cfg = Config::default();
    cfg.target.site_downrange_km = Some(km);
    cfg
}

fn optimal(mut cfg: Config) -> Config {
    cfg.phase_a.guidance = gnc_core::GuidanceLaw::Optimal;
    cfg
}

/// The ignition time against a start whose reach is known: the nominal start with the site at
/// its reach after a coast of 30 s (the truth model's coast and minimum-time arc, which are the
/// flight software's models in the ideal world). The flight computer schedules the ignition by
/// interpolating the reach linearly between its 5 s samples: the reach's curvature over 5 s
/// (its rate changes by well under 1% per sample) keeps that within 0.05 s, 84 m of reach,
/// while a sample missed or a reach off by a sample would move it by seconds.
#[test]
fn the_flight_computer_ignites_when_the_site_comes_within_reach() {
    let base = Config::default();
    let nominal = InitialState::nominal(&base);
    for coast in [30.0, 62.5] {
        let reach = site::reach(&base, &nominal, coast).unwrap();
        let mut cfg = with_site(reach / 1e3);
        // The ignition at the predicted reach itself (the flat law's default margin is 1.5 km).
        cfg.target.ignition_margin_km = Some(0.0);
        let flight = fly(&cfg, 0, nominal, true).unwrap();
        let r = flight.record;
        let t_ignition = r.coast_s.expect("a site run records its coast");
        assert!((t_ignition - coast).abs() < 0.05, "coast {t_ignition} s for a site reached after {coast} s");
        // The coast is a phase of its own in the history: engine off, phase code 2, up to the
        // ignition; the engine burns from there (no ignition delay in the ideal world).
        let h = flight.history.unwrap();
        let coast_rows: Vec<_> = h.iter().filter(|row| row.phase == 2).collect();
        assert!(coast_rows.iter().all(|row| !row.main_engine && row.t <= t_ignition));
        assert_eq!(coast_rows.last().unwrap().t, t_ignition);
        assert!(h.iter().filter(|row| row.phase == 0 && row.t > t_ignition).all(|row| row.main_engine));
        // The attitude was brought to the ignition attitude during the coast: within a few
        // degrees of the first command of phase (a) at ignition (the start is 90 deg off it).
        let at_ignition = coast_rows.last().unwrap();
        assert!((at_ignition.psi - at_ignition.psi_c).abs().to_degrees() < 2.0, "{at_ignition:?}");
        // The history's position along track relative to the site is the miss at each row.
        let s = Site::of(&cfg).unwrap();
        let last = h.last().unwrap();
        assert_eq!(last.site_downrange, Some(s.miss(last.xi, last.t)));
        assert_eq!(r.miss_m, Some(s.miss(last.xi, last.t)));
        assert!(r.success, "{:?}", r.failure);
    }
}

/// The latest-ignition rule on a sinking start: 200 m/s down at 15 km, 80 m/s slow, and a site
/// the reach rule alone would only ignite for after a coast longer than the fall to the ground.
/// The flight computer must ignite while the vehicle is still kilometres up: before the reach
/// rule would, and where the predicted arc still clears the floor. Without the raise
/// (`[target.raise_burn] max_s = 0`) it then gives the site up (an arc stretched tens of km to it has
/// no altitude constraint) and lands short of it, softly.
#[test]
fn a_sinking_start_ignites_no_later_than_the_floor_allows() {
    let mut cfg = with_site(450.0);
    cfg.target.raise_burn.max_s = 0.0;
    let nominal = InitialState::nominal(&cfg);
    let sinking = InitialState { v_r: -200.0, v_t: nominal.v_t - 80.0, ..nominal };
    // The reach rule would wait for about 75 s; the coast hits the ground before that.
    let coasted = site::coasted(&cfg, &sinking, 75.0);
    assert!(coasted.r < cfg.moon.radius, "the start must fall to the ground within the reach rule's wait");
    let flight = fly(&cfg, 0, sinking, true).unwrap();
    let t_ignition = flight.record.coast_s.unwrap();
    assert!(t_ignition < 75.0, "{t_ignition}");
    let h = flight.history.unwrap();
    let at_ignition = h.iter().rfind(|row| row.phase == 2).unwrap();
    assert_eq!(at_ignition.t, t_ignition);
    assert!(at_ignition.altitude > 2000.0, "ignited {} m up", at_ignition.altitude);
    // Ignited at the first sample whose look-ahead arc passes below the floor: one sample
    // (5 s) earlier the look-ahead still cleared it, so the ignition is a sample instant.
    assert_eq!(t_ignition % cfg.phase_a.dt, 0.0, "{t_ignition}");
    let r = flight.record;
    assert!(r.success, "{:?}", r.failure);
    let miss = r.miss_m.unwrap();
    assert!(miss < -10e3, "the free-range descent from an early ignition lands short: {miss}");
    assert_eq!(r.site_given_up.as_deref(), Some("latest_ignition"));
    // Given up at the ignition's coast sample, the site then far beyond the reach.
    assert_eq!(r.site_given_up_s, Some(t_ignition));
    assert!(r.site_given_up_m.is_some_and(|m| m > 10e3), "{:?}", r.site_given_up_m);
    assert_eq!(r.raise_s, None);
}

/// The raise (model §13.4, on by default): the sinking start above would reach the floor long
/// before the site comes within reach, so the raise ahead starts the raise at the first sample
/// (coast 0 s). The vehicle burns with the thrust along the local vertical (the body within a
/// few degrees of it once slewed) until the sink is arrested (as the flight software predicts
/// it: v_r within 0.5 m/s of 0 in truth, the slew's first seconds off the vertical), coasts
/// again (phase 2) for at least one sample while the reach advances, ignites for the site and
/// lands within 5 m of it. The burn time is at least the sink over the net vertical
/// acceleration T/m - g + v_t^2 / r at the start and at most 15 s (the slew) more.
#[test]
fn a_sinking_start_raises_and_reaches_the_site() {
    let cfg = with_site(450.0);
    let nominal = InitialState::nominal(&cfg);
    let sinking = InitialState { v_r: -200.0, v_t: nominal.v_t - 80.0, ..nominal };
    let flight = fly(&cfg, 0, sinking, true).unwrap();
    let r = flight.record;
    assert!(r.success, "{:?}", r.failure);
    assert_eq!(r.site_given_up, None);
    let raise = r.raise_s.expect("the sinking start raises");
    let t_ignition = r.coast_s.unwrap();
    assert_eq!(t_ignition, 0.0, "the raise ahead fires at the first sample");
    let h = flight.history.unwrap();
    let burn: Vec<_> = h.iter().filter(|row| row.t > t_ignition && row.t < t_ignition + raise).collect();
    assert!(burn.iter().all(|row| row.main_engine && row.phase == 0));
    let end = burn.last().unwrap();
    assert!(end.v_r > -0.5, "the raise ends once the vehicle no longer sinks: {end:?}");
    // Slewed from the ignition attitude to the vertical within 15 s, held within 3 deg after.
    let vertical = burn.iter().filter(|row| row.t > t_ignition + 15.0);
    assert!(
        vertical.clone().count() > 10
            && vertical.clone().all(|row| (row.psi - row.xi).abs().to_degrees() < 3.0)
    );
    let start = burn.first().unwrap();
    let a_thrust = cfg.vehicle.thrust / start.mass;
    let r0 = cfg.moon.radius + start.altitude;
    let a_up =
        a_thrust - cfg.moon.mu / (r0 * r0) + (start.v_t_rel + cfg.moon.rotation_rate * r0).powi(2) / r0;
    assert!(raise >= -start.v_r / a_up && raise <= -start.v_r / a_up + 15.0, "{raise} s");
    // A coast of at least one sample after the raise, then the braking arc to the site.
    assert!(h.iter().any(|row| row.phase == 2 && row.t > t_ignition + raise - 1e-9));
    assert!(r.recoast_s.unwrap() > cfg.phase_a.dt, "{:?}", r.recoast_s);
    assert!(r.miss_m.unwrap().abs() < 5.0, "{:?}", r.miss_m);
}

/// A start whose reach at the coast limit stays short of the site by more than the targeting
/// stretches (50 km) fails as `site_unreachable`, recorded, at the sample of the limit;
/// one within the stretch ignites at the limit and flies to the site.
#[test]
fn a_start_that_cannot_reach_the_site_is_site_unreachable() {
    let mut cfg = Config::default();
    cfg.target.coast_limit_s = 30.0;
    let nominal = InitialState::nominal(&cfg);
    let reach = site::reach(&cfg, &nominal, 30.0).unwrap();
    cfg.target.site_downrange_km = Some(reach / 1e3 - 1.0);
    // 200 m/s slower: about 70 km less reach (347 m per m/s).
    let slow = InitialState { v_t: nominal.v_t - 200.0, ..nominal };
    let r = fly(&cfg, 0, slow, false).unwrap().record;
    assert!(!r.success);
    match r.failure {
        Some(FailureReason::SiteUnreachable(t, excess)) => {
            assert!(t > 25.0 && t <= 30.0 && excess > 50e3, "{t} {excess}")
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(r.coast_s, None);
    assert_eq!(r.miss_m, None);
    // 20 m/s slower: about 7 km short at the limit, stretched.
    let slower = InitialState { v_t: nominal.v_t - 20.0, ..nominal };
    let r = fly(&cfg, 0, slower, false).unwrap().record;
    assert!(r.success, "{:?}", r.failure);
    assert!((r.coast_s.unwrap() - 30.0).abs() < 1e-9, "{:?}", r.coast_s);
    assert!(r.miss_m.unwrap().abs() < 150.0, "{:?}", r.miss_m);
}

/// Sites near both ends and in the middle of the nominal start's window, each law flying its
/// site problem: every descent soft, and the miss within 5 m (optimal law, phase (b) holding
/// the site: the acceptance bound) and 150 m (flat law, whose free-range finish leaves tens of
/// metres at the hover point, beyond phase (b)'s capture radius). The free-range laws flown
/// from the same ignition miss by 300 m and 2 km.
#[test]
fn sites_across_the_window_are_reached() {
    let base = Config::default();
    let nominal = InitialState::nominal(&base);
    let (lo, hi) = site::window(&base, &nominal).unwrap();
    let (lo, hi) = (lo / 1e3, hi / 1e3);
    assert!((325.0..327.0).contains(&lo) && hi > 600.0, "{lo} {hi}");
    for km in [lo + 2.0, 0.5 * (lo + hi), hi - 5.0] {
        for (cfg, bound) in [(with_site(km), 2.0), (optimal(with_site(km)), 2.0)] {
            let r = fly(&cfg, 0, nominal, false).unwrap().record;
            assert!(r.success, "site {km} km, {:?}: {:?}", cfg.phase_a.guidance, r.failure);
            let miss = r.miss_m.unwrap();
            assert!(miss.abs() < bound, "site {km} km, {:?}: miss {miss} m", cfg.phase_a.guidance);
            assert!(r.coast_s.unwrap() <= cfg.target.coast_limit_s);
        }
    }
}

/// A small pinpoint campaign (configs/pinpoint.toml, the optimal law), pinned: every run soft,
/// and its coasts and misses as this build flies them.
#[test]
fn a_small_pinpoint_campaign_is_pinned() {
    let cfg = optimal(Config::from_toml_str(include_str!("../../../configs/pinpoint.toml")).unwrap());
    assert_eq!(cfg.target.site_downrange_km, Some(395.0));
    let c = run_campaign(&cfg, 1, 8, &CampaignOptions::default()).unwrap();
    let mut pins = pinned::Pinned::open("pinpoint_campaign");
    for r in &c.records {
        assert!(r.success, "run {}: {:?}", r.index, r.failure);
        pins.check(&format!("run{}.coast_s", r.index), r.coast_s.unwrap());
        pins.check(&format!("run{}.miss_m", r.index), r.miss_m.unwrap());
        pins.check(&format!("run{}.propellant_kg", r.index), r.propellant_kg);
    }
    pins.finish();
    let s = c.summary.site.expect("a site campaign has site statistics");
    let p = s.abs_miss_m.unwrap();
    assert!(p.p50 <= p.p95 && p.p95 <= p.p99 && p.p99 <= p.p99_7 && p.p99_7 <= p.max);
    let worst = c.records.iter().map(|r| r.miss_m.unwrap().abs()).fold(0.0, f64::max);
    assert_eq!(p.max, worst);
    assert_eq!(s.coast_s.unwrap().count, 8);
}

/// Without a site nothing of it is recorded or drawn: the along-track errors of the budget leave
/// a free-range run as it is.
#[test]
fn without_a_site_the_along_track_errors_change_nothing() {
    let budget = Config::from_toml_str(include_str!("../../../configs/error-budget.toml")).unwrap();
    assert_eq!((budget.navigation.downrange_bias, budget.navigation.downrange_noise), (10.0, 5.0));
    let mut without = budget.clone();
    without.navigation.downrange_bias = 0.0;
    without.navigation.downrange_noise = 0.0;
    let a = lander_sim::fly_run(&budget, 1, 3, 1.0, false).unwrap().record;
    let b = lander_sim::fly_run(&without, 1, 3, 1.0, false).unwrap().record;
    assert_eq!(a.touchdown, b.touchdown);
    assert_eq!(a.phase_change, b.phase_change);
    assert!(a.errors.downrange_bias != 0.0 && b.errors.downrange_bias == 0.0);
    assert_eq!(
        (a.site_downrange_km, a.coast_s, a.miss_m, a.hover_miss_m, a.fsw_miss_m),
        (None, None, None, None, None)
    );
}

/// With a site the flight software's miss differs from the true one by its knowledge error:
/// here the fixes' bias alone, which phase (b)'s along-track estimate passes through.
#[test]
fn the_flight_software_miss_carries_the_along_track_error() {
    let mut cfg = with_site(395.0);
    cfg.navigation.downrange_bias = 10.0;
    let r = lander_sim::fly_run(&cfg, 1, 2, 1.0, false).unwrap().record;
    let b = r.errors.downrange_bias;
    assert!(b.abs() > 0.1, "{b}");
    // The estimate's last update is at most one phase (b) sample before touchdown: the site's
    // own motion and the vehicle's since (under 0.5 m) separate the two otherwise.
    let knowledge = r.fsw_miss_m.unwrap() - r.miss_m.unwrap();
    assert!((knowledge - b).abs() < 0.6, "{knowledge} vs bias {b}");
}

#[test]
fn bad_sites_and_ignition_settings_name_the_field_and_the_bound() {
    type Edit = Box<dyn Fn(&mut Config)>;
    let cases: Vec<(Edit, &str, &str)> = vec![
        (Box::new(|c| c.target.site_downrange_km = Some(-1.0)), "target.site_downrange_km", "> 0"),
        (Box::new(|c| c.target.site_downrange_km = Some(f64::NAN)), "target.site_downrange_km", "finite"),
        (
            Box::new(|c| c.target.site_downrange_km = Some(f64::INFINITY)),
            "target.site_downrange_km",
            "finite",
        ),
        (
            Box::new(|c| c.target.site_downrange_km = Some(5000.0)),
            "target.site_downrange_km",
            "nominal start reaches",
        ),
        (
            Box::new(|c| c.target.site_downrange_km = Some(100.0)),
            "target.site_downrange_km",
            "nominal start reaches",
        ),
        (Box::new(|c| c.target.coast_limit_s = 0.0), "target.coast_limit_s", "[1, 1000]"),
        (Box::new(|c| c.target.coast_limit_s = 2000.0), "target.coast_limit_s", "[1, 1000]"),
        (Box::new(|c| c.target.ignition_margin_km = Some(80.0)), "target.ignition_margin_km", "[-50, 50]"),
        (
            Box::new(|c| c.target.ignition_floor_m = -1.0),
            "target.ignition_floor_m",
            "[0, phase_a.hover_altitude",
        ),
        (
            Box::new(|c| c.target.ignition_floor_m = 60.0),
            "target.ignition_floor_m",
            "[0, phase_a.hover_altitude",
        ),
        (Box::new(|c| c.navigation.downrange_noise = -5.0), "navigation.downrange_noise", ">= 0"),
        (Box::new(|c| c.target.site_horizon_s = Some(-1.0)), "target.site_horizon_s", "[0, 300]"),
        (Box::new(|c| c.target.hold.max_speed_m_s = 0.0), "target.hold.max_speed_m_s", "> 0"),
        (Box::new(|c| c.target.hold.capture_radius_m = f64::NAN), "target.hold.capture_radius_m", "finite"),
        (Box::new(|c| c.target.along_track.fix_noise_m = -1.0), "target.along_track.fix_noise_m", "> 0"),
        (
            Box::new(|c| c.target.hold.hover_altitude_m = 60.0),
            "target.hold.hover_altitude_m",
            "<= phase_a.hover_altitude",
        ),
        (
            Box::new(|c| c.target.hold.hover_release_m = 20.0),
            "target.hold.hover_release_m",
            "<= capture_radius_m",
        ),
        (Box::new(|c| c.target.hold.hover_limit_s = 0.0), "target.hold.hover_limit_s", "> 0"),
    ];
    for (edit, field, bound) in cases {
        let mut cfg = Config::default();
        edit(&mut cfg);
        let msg = cfg.validate().unwrap_err().to_string();
        assert!(msg.contains(field) && msg.contains(bound), "expected {field} / {bound} in: {msg}");
    }
}

#[test]
fn the_site_reads_back_from_the_printed_configuration() {
    let mut horizon = with_site(395.0);
    horizon.target.site_horizon_s = Some(25.0);
    for cfg in [Config::default(), with_site(395.0), horizon] {
        let text = cfg.to_toml_string();
        assert!(text.contains("[target]"), "{text}");
        assert_eq!(Config::from_toml_str(&text).unwrap(), cfg);
    }
    assert!(Config::default().to_toml_string().contains("# site_downrange_km"));
    assert!(with_site(395.0).to_toml_string().contains("site_downrange_km = 395.0"));
}

fn montecarlo(args: &[&str]) -> std::process::Output {
    std::process::Command::new(env!("CARGO_BIN_EXE_montecarlo")).args(args).output().unwrap()
}

#[test]
fn the_cli_rejects_an_unreachable_site_and_prints_the_window() {
    let dir = std::env::temp_dir().join(format!("lander-site-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let far = dir.join("far.toml");
    std::fs::write(&far, "[target]\nsite_downrange_km = 5000.0\n").unwrap();
    let out = montecarlo(&["--config", far.to_str().unwrap(), "--print-config"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("target.site_downrange_km = 5000") && err.contains("nominal start reaches"),
        "{err}"
    );
    // The window is printed rounded inward: both printed ends are sites the configuration takes.
    let window = err.split_once("must be in [").and_then(|(_, w)| w.split_once("] km")).unwrap().0;
    for end in window.split(", ") {
        std::fs::write(&far, format!("[target]\nsite_downrange_km = {end}\n")).unwrap();
        let out = montecarlo(&["--config", far.to_str().unwrap(), "--print-config"]);
        assert_eq!(out.status.code(), Some(0), "{end}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let out = montecarlo(&["--site-window", "--runs", "50", "--seed", "1"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("nominal start: 325.777 .. 659.951"), "{text}");
    assert!(text.contains("99.9% of 50 dispersed starts (seed 1):"), "{text}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The site settings of configs/error-budget.toml at the site of configs/pinpoint-errors.toml on
/// the nominal start, the optimal law, and of the error budget only a thrust error (1%, 1 sigma)
/// with the budget's thrust estimator; phase (b)'s hover off, so that the miss is phase (a)'s.
fn thrust_error_only() -> Config {
    let budget = Config::from_toml_str(include_str!("../../../configs/error-budget.toml")).unwrap();
    assert_eq!(budget.target.site_downrange_km, None, "the budget alone has no site");
    let mut cfg = optimal(with_site(395.0));
    cfg.target = lander_sim::config::Target { site_downrange_km: Some(395.0), ..budget.target };
    cfg.validate().unwrap();
    cfg.actuators.thrust_bias_rel = 0.01;
    cfg.thrust_estimation.time_constant = 2.0;
    cfg.target.hold.hover_altitude_m = 0.0;
    cfg
}

/// The first run index (of seed 0, [`fly`]) whose drawn thrust error satisfies `pick`.
fn run_with_thrust_error(cfg: &Config, pick: impl Fn(f64) -> bool) -> (u64, f64) {
    let nominal = InitialState::nominal(cfg);
    (0..200)
        .map(|i| (i, fly(cfg, i, nominal, false).unwrap().record.errors.thrust_bias))
        .find(|&(_, e)| pick(e))
        .expect("a run with such a thrust error among the first 200")
}

/// The mid-course coast (model §13.4) against a thrust the flight software does not know: it
/// ignites with the site 22 km beyond the reach it predicts with its nominal thrust, measures
/// the thrust in its first 10 s of burn, and coasts again until the site is back in reach. A
/// vehicle 1.5% stronger than it believes (the site then about 27 km beyond what it can fly) and
/// one 1.5% weaker (about 17 km) both land within metres of the site. Without the mid-course
/// coast the stronger one must stretch its arc by the whole excess, 27 km or more: it lands
/// tens of metres to kilometres off the site (the stretched solve turns away and the free-range
/// finish takes over), and burns more propellant.
#[test]
fn the_mid_course_coast_brings_the_site_back_in_reach() {
    let cfg = thrust_error_only();
    assert_eq!(cfg.target.recoast.check_s, 10.0);
    let nominal = InitialState::nominal(&cfg);
    for pick in [|e: f64| e > 0.015, |e: f64| e < -0.015] {
        let (index, error) = run_with_thrust_error(&cfg, pick);
        let flight = fly(&cfg, index, nominal, true).unwrap();
        let r = &flight.record;
        assert!(r.success, "thrust error {error}: {:?}", r.failure);
        let recoast = r.recoast_s.expect("a mid-course coast");
        // About 1.7 km of reach per second of coast.
        let beyond = 22.0 + 330.0 * error;
        assert!((recoast - beyond / 1.67).abs() < 1.5, "thrust error {error}: coasted {recoast} s");
        assert!(r.miss_m.unwrap().abs() < 5.0, "thrust error {error}: miss {:?}", r.miss_m);
        // The history: coast, burn, coast again with the engine off, burn to the hover point.
        let h = flight.history.unwrap();
        let phases: Vec<u8> = h.iter().map(|row| row.phase).fold(Vec::new(), |mut v, p| {
            if v.last() != Some(&p) {
                v.push(p);
            }
            v
        });
        assert_eq!(phases, [2, 0, 2, 0, 1], "thrust error {error}");
        let t_cut = r.coast_s.unwrap() + cfg.target.recoast.check_s;
        assert!(h.iter().filter(|row| row.phase == 2 && row.t > t_cut + 0.1).all(|row| !row.main_engine));
    }
    let (index, error) = run_with_thrust_error(&cfg, |e| e > 0.015);
    let mut off = cfg.clone();
    off.target.recoast.check_s = 0.0;
    let r = fly(&off, index, nominal, false).unwrap().record;
    let with = fly(&cfg, index, nominal, false).unwrap().record;
    assert_eq!(r.recoast_s, None);
    assert!(r.success, "{:?}", r.failure);
    assert!(r.miss_m.unwrap().abs() > 20.0, "thrust error {error}, no mid-course coast: {:?}", r.miss_m);
    assert!(r.propellant_kg > with.propellant_kg, "{} kg against {} kg", r.propellant_kg, with.propellant_kg);
}

/// Without `[target.recoast]` there is no mid-course coast (the pinpoint scenario's defaults),
/// and its settings are checked, naming the field.
#[test]
fn the_mid_course_coast_is_off_by_default_and_checked() {
    let cfg = optimal(Config::from_toml_str(include_str!("../../../configs/pinpoint.toml")).unwrap());
    assert_eq!(cfg.target.recoast.check_s, 0.0);
    let c = run_campaign(&cfg, 1, 4, &CampaignOptions::default()).unwrap();
    assert!(c.records.iter().all(|r| r.recoast_s.is_none()));
    for (field, value, bound) in [
        ("check_s", -1.0, "target.recoast.check_s = -1: must be finite and >= 0"),
        ("threshold_m", f64::NAN, "target.recoast.threshold_m = NaN: must be"),
        ("max_short_m", -5.0, "target.recoast.max_short_m = -5: must be finite and >= 0"),
        ("margin_m", f64::NAN, "target.recoast.margin_m = NaN: must be finite"),
    ] {
        let toml = format!("[target]\nsite_downrange_km = 395.0\n[target.recoast]\n{field} = {value}\n")
            .replace("NaN", "nan");
        let e = Config::from_toml_str(&toml).and_then(|c| c.validate().map(|_| c)).unwrap_err().to_string();
        assert!(e.contains(bound), "{field}: {e}");
    }
}

/// Phase (b)'s hover to the site (model §13.5): the flat law's free-range finish leaves the
/// nominal start tens of metres from the shipped site, beyond what a descent corrects (the
/// capture radius); the hover at 40 m translates it there and it lands within a metre, for the
/// hover's main-engine propellant, m g / c_M per second of hover (within 10%: the slews and the
/// limit cycle's excess add to it; the jets' translation is on top). Without the hover (`hover_altitude_m = 0`) the same run lands where phase (a) left it,
/// to within the few metres a descent moves.
#[test]
fn the_hover_brings_the_vehicle_to_the_site() {
    let mut cfg = with_site(395.0);
    // Ignited at the predicted reach: phase (a) then leaves the flat law's 40 m.
    cfg.target.ignition_margin_km = Some(0.0);
    let nominal = InitialState::nominal(&cfg);
    let with = fly(&cfg, 0, nominal, false).unwrap().record;
    let mut off = cfg.clone();
    off.target.hold.hover_altitude_m = 0.0;
    let without = fly(&off, 0, nominal, false).unwrap().record;
    assert!(with.success && without.success, "{:?} {:?}", with.failure, without.failure);
    let left = with.hover_miss_m.unwrap();
    assert!(left.abs() > cfg.target.hold.capture_radius_m, "phase (a) left {left} m");
    assert!(with.miss_m.unwrap().abs() < 1.0, "miss {:?}", with.miss_m);
    // The descent's own hold and the slew from the hover point's tilt move it a few metres.
    assert!((without.miss_m.unwrap() - left).abs() < 6.0, "{:?} vs {left}", without.miss_m);
    assert_eq!(without.hover_s, Some(0.0));
    let hover = with.hover_s.unwrap();
    let main = |r: &lander_sim::RunRecord| r.propellant_kg - r.jet_propellant_kg;
    let cost = main(&with) - main(&without);
    let mass = cfg.vehicle.mass - with.propellant_kg;
    let rate = mass * 1.62 / cfg.vehicle.main_exhaust_velocity;
    assert!(hover > 5.0 && (cost / (rate * hover) - 1.0).abs() < 0.1, "{hover} s, {cost} kg, {rate} kg/s");
}

/// The flat law's dive check (model §13.3): run 2916 of seed 1 of the pinpoint scenario, a start
/// sinking at 95 m/s, ignited at the predicted reach (margin 0) with the flat law, whose own arc
/// ends 1-2 km beyond it: the fixed-downrange arc shortened to the site passes hundreds of metres
/// below the hover point. The check gives the site up at its second site sample and the
/// free-range descent lands softly, beyond the site; without it the arc flies into the ground
/// (a crash at orbital speed). With the flat law's own margin (1.5 km) the same start reaches the
/// site.
#[test]
fn the_flat_law_gives_up_an_arc_that_dives() {
    let mut cfg = with_site(395.0);
    cfg.target.ignition_margin_km = Some(0.0);
    let r = lander_sim::montecarlo::fly_run(&cfg, 1, 2916, 1.0, false).unwrap().record;
    assert!(r.success, "{:?}", r.failure);
    assert_eq!(r.site_given_up.as_deref(), Some("arc_dives"));
    // At the second site sample, one dt_a after the ignition's: the arc predicted hundreds of
    // metres below the hover point (more than the 5 m it may dip).
    assert_eq!(r.site_given_up_s, r.coast_s.map(|t| t + cfg.phase_a.dt));
    let dip = r.site_given_up_m.unwrap();
    assert!((-2_000.0..-100.0).contains(&dip), "{dip}");
    let miss = r.miss_m.unwrap();
    assert!(miss > 500.0 && miss < 3_000.0, "{miss}");
    cfg.target.ignition_margin_km = None;
    let r = lander_sim::montecarlo::fly_run(&cfg, 1, 2916, 1.0, false).unwrap().record;
    assert!(r.success && r.site_given_up.is_none(), "{:?} {:?}", r.failure, r.site_given_up);
    assert_eq!((r.site_given_up_s, r.site_given_up_m), (None, None));
    assert!(r.miss_m.unwrap().abs() < 5.0, "{:?}", r.miss_m);
}

/// The mid-course coast's margin (`[target.recoast] margin_m`) absent is the law's own, as the
/// ignition margin's is: 1,500 m for the flat law, 0 for the optimal law; set, it is used by both.
/// The reference budget leaves it absent, and its other site settings are read only with a site.
#[test]
fn the_mid_course_coast_margin_is_the_law_s_own_unless_set() {
    use gnc_core::GuidanceLaw::{Flat, Optimal};
    let budget = Config::from_toml_str(include_str!("../../../configs/error-budget.toml")).unwrap();
    let t = &budget.target;
    assert_eq!((t.site_downrange_km, t.recoast.margin_m, t.recoast.check_s), (None, None, 10.0));
    assert_eq!((t.recoast_params(Flat).margin_m, t.recoast_params(Optimal).margin_m), (1_500.0, 0.0));
    let set = Config::from_toml_str("[target.recoast]\nmargin_m = 700.0\n").unwrap();
    assert_eq!(set.target.recoast_params(Flat).margin_m, 700.0);
    assert_eq!(set.target.recoast_params(Optimal).margin_m, 700.0);
    // The flight computer is given the law's margin: its log's parameter line.
    let site = [
        include_str!("../../../configs/error-budget.toml"),
        include_str!("../../../configs/pinpoint-errors.toml"),
    ]
    .concat();
    for (law, margin) in [("flat", "1500"), ("optimal", "0")] {
        let cfg = Config::from_toml_str(&format!("{site}\n[phase_a]\nguidance = \"{law}\"\n")).unwrap();
        assert_eq!(cfg.target.site_downrange_km, Some(395.0));
        let (_, log) = lander_sim::montecarlo::fly_run_logged(&cfg, 1, 0, 1.0).unwrap();
        let mut text = Vec::new();
        lander_sim::fsw_log::write_fsw_log(&mut text, &log).unwrap();
        let line = format!("#site,ignition.recoast.margin_m,{margin}\n");
        assert!(String::from_utf8(text).unwrap().contains(&line), "{law}: {line}");
    }
}

/// The reference budget with the shipped site set alone (configs/error-budget.toml, then
/// configs/pinpoint-errors.toml: `site_downrange_km = 395.0`), flat law, 10,000 runs of seed 1:
/// P(soft) >= 0.999 and at least 99.7% of the runs within 50 m of the site (docs/site.md, "Under
/// errors": measured 10,000 soft, all within 50 m, max 38.6 m).
#[test]
#[ignore = "slow: 10,000 runs under the error budget"]
fn the_budget_with_the_shipped_site_lands_at_it() {
    let text = [
        include_str!("../../../configs/error-budget.toml"),
        include_str!("../../../configs/pinpoint-errors.toml"),
    ]
    .concat();
    let cfg = Config::from_toml_str(&text).unwrap();
    let c = run_campaign(&cfg, 1, 10_000, &CampaignOptions::default()).unwrap();
    let soft = c.records.iter().filter(|r| r.success).count();
    let near = c.records.iter().filter(|r| r.miss_m.is_some_and(|m| m.abs() <= 50.0)).count();
    assert!(soft >= 9_990, "{soft} soft of 10,000");
    assert!(near >= 9_970, "{near} of 10,000 within 50 m");
}
