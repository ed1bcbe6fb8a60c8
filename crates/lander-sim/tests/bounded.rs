//! Every run ends, and within its work bound: the history of a run (one row per RK4 step and
//! event segment) never exceeds `time_limit / max_step + 3 time_limit / duty_cycle` rows
//! ([`lander_sim::config::MAX_STEPS_PER_RUN`] bounds that), whatever the dispersion scale, with
//! and without a landing site, and no run stalls.
//!
//! The cases are drawn from `PROPTEST_RNG_SEED` (pinned by `scripts/test.sh`) and their number
//! is the property's default or `PROPTEST_CASES`.

use std::sync::mpsc;
use std::thread;
use std::time::Duration;

use lander_sim::{Config, Flight, fly_run};
use proptest::prelude::*;

/// Cases per property: `default`, or `PROPTEST_CASES` when set.
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn pinpoint() -> Config {
    Config::from_toml_str(include_str!("../../../configs/pinpoint.toml")).unwrap()
}

/// The step bound of a run of `cfg`: its history's rows.
fn step_bound(cfg: &Config) -> usize {
    let i = &cfg.integrator;
    (i.time_limit / i.max_step + 3.0 * i.time_limit / cfg.pwm.duty_cycle).ceil() as usize
}

/// Flies run `index` of `seed` at dispersion scale `scale` with its history, on a thread of its
/// own: a run still flying after `limit` fails the test instead of hanging it.
fn fly_within(cfg: &Config, seed: u64, index: u64, scale: f64, limit: Duration) -> Flight {
    let (tx, rx) = mpsc::channel();
    let cfg = cfg.clone();
    thread::spawn(move || {
        let _ = tx.send(fly_run(&cfg, seed, index, scale, true).unwrap());
    });
    rx.recv_timeout(limit).unwrap_or_else(|_| {
        panic!("run {index} of seed {seed} at dispersion scale {scale} still flying after {limit:?}")
    })
}

fn assert_bounded(cfg: &Config, flight: &Flight) {
    let rows = flight.history.as_ref().map_or(0, Vec::len);
    let r = &flight.record;
    assert!(rows <= step_bound(cfg), "run {}: {rows} steps against {}", r.index, step_bound(cfg));
    assert!(r.end_time <= cfg.integrator.time_limit + cfg.pwm.duty_cycle, "run {}: {}", r.index, r.end_time);
    let failure = r.failure.as_ref().map(|f| f.code());
    assert_ne!(failure, Some("stalled"), "run {}: {:?}", r.index, r.failure);
}

/// Run 162 of seed 1 at dispersion scale 3, with the shipped site: its raise reached its longest
/// burn, gave the site up, and the event loop then kept the raise's ended solution at one
/// instant for ever. It ends, and lands soft as without a site.
#[test]
fn run_162_of_seed_1_at_dispersion_scale_3_with_the_site_ends() {
    let cfg = pinpoint();
    let flight = fly_within(&cfg, 1, 162, 3.0, Duration::from_secs(120));
    assert_bounded(&cfg, &flight);
    assert_eq!(flight.record.site_given_up.as_deref(), Some("latest_ignition"));
    // At the raise's longest burn (`raise_burn.max_s`).
    let raise = cfg.target.raise_burn.max_s;
    let given_up = flight.record.site_given_up_s.unwrap();
    assert!((given_up - flight.record.coast_s.unwrap() - raise).abs() < 1e-6, "{given_up}");
    let free = fly_within(&Config::default(), 1, 162, 3.0, Duration::from_secs(120));
    assert!(free.record.success, "{:?}", free.record.failure);
    assert!(flight.record.success, "{:?}", flight.record.failure);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(24), ..ProptestConfig::default() })]

    /// Dispersed starts at dispersion scales 1 to 4, with and without the shipped site.
    #[test]
    fn every_run_ends_within_its_step_bound(
        seed in 0u64..1_000,
        index in 0u64..100_000,
        scale in 1.0f64..4.0,
        site in any::<bool>(),
    ) {
        let cfg = if site { pinpoint() } else { Config::default() };
        let flight = fly_within(&cfg, seed, index, scale, Duration::from_secs(120));
        assert_bounded(&cfg, &flight);
    }
}
