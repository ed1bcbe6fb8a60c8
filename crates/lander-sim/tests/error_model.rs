//! The error model (model §11) end to end: what it leaves unchanged, where its draws come from,
//! that its engine delays are exact events, that bad values are refused by name, and that the
//! flight software's answer to the reference budget lands.

use std::path::Path;

use lander_sim::montecarlo::{CampaignOptions, run_range};
use lander_sim::{Config, Scales, fly_run};

fn budget() -> Config {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../configs/error-budget.toml");
    Config::from_toml_file(Path::new(path)).unwrap()
}

/// The truth side of the budget alone: every error on, the flight software as by default.
fn errors_only() -> Config {
    let b = budget();
    Config {
        navigation: b.navigation,
        actuators: b.actuators,
        mass_properties: b.mass_properties,
        ..Config::default()
    }
}

#[test]
fn zero_sigmas_fly_the_ideal_runs_bit_for_bit() {
    // The sections present with every value zero, or the errors scaled by zero (delays too),
    // are the ideal runs, record for record (err_* columns all zero).
    let ideal = run_range(&Config::default(), 1, 0, 6, &CampaignOptions::default()).unwrap();
    let scaled = CampaignOptions { error_scale: 0.0, ..CampaignOptions::default() };
    let zero = run_range(&errors_only(), 1, 0, 6, &scaled).unwrap();
    assert_eq!(ideal, zero);
    let text = "[navigation]\naltitude_bias = 0.0\n[actuators]\nignition_delay = 0.0\n[mass_properties]\n";
    let explicit = Config::from_toml_str(text).unwrap();
    assert_eq!(explicit, Config::default());
}

#[test]
fn errors_keep_the_initial_states_and_scale_linearly() {
    let opts = |error_scale| CampaignOptions { error_scale, threads: Some(1), ..CampaignOptions::default() };
    let ideal = run_range(&Config::default(), 7, 0, 4, &opts(1.0)).unwrap();
    let one = run_range(&errors_only(), 7, 0, 4, &opts(1.0)).unwrap();
    let two = run_range(&errors_only(), 7, 0, 4, &opts(2.0)).unwrap();
    for i in 0..4 {
        assert_eq!(one[i].initial, ideal[i].initial, "run {i}: errors must not move the start");
        assert_eq!(two[i].initial, ideal[i].initial);
        assert_ne!(one[i].errors, ideal[i].errors);
        assert_eq!(two[i].errors.thrust_bias, 2.0 * one[i].errors.thrust_bias);
        assert_eq!(two[i].errors.altitude_bias, 2.0 * one[i].errors.altitude_bias);
        assert_ne!(one[i].touchdown, ideal[i].touchdown, "run {i}: the errors change the flight");
    }
    // The true inertia of the record carries the inertia draw.
    let r = &one[0];
    let expected = 819.0 * (1.0 + r.errors.inertia_bias) * (1283.0 - r.propellant_kg) / 1283.0;
    assert!((r.inertia - expected).abs() < 1e-9 * expected, "{} vs {expected}", r.inertia);
}

#[test]
fn a_campaign_with_errors_is_the_same_on_one_and_two_threads_and_re_flies_alone() {
    let cfg = budget();
    let one = run_range(&cfg, 3, 0, 8, &CampaignOptions { threads: Some(1), ..Default::default() }).unwrap();
    let two = run_range(&cfg, 3, 0, 8, &CampaignOptions { threads: Some(2), ..Default::default() }).unwrap();
    assert_eq!(one, two);
    let alone = fly_run(&cfg, 3, 5, Scales::default(), false).unwrap().record;
    assert_eq!(alone, one[5], "run 5 re-flown alone, with its noise stream");
}

#[test]
fn engine_delays_are_exact_events() {
    let mut cfg = Config::default();
    cfg.actuators.ignition_delay = 0.03;
    cfg.actuators.shutdown_delay = 0.02;
    let flight = fly_run(&cfg, 1, 0, 1.0, true).unwrap();
    let history = flight.history.unwrap();
    // The engine, commanded on at t = 0, thrusts from exactly t = 0.03: a segment ends there.
    let ignition = history.iter().position(|h| h.main_engine).unwrap();
    assert_eq!(history[ignition - 1].t, 0.03, "the step before ignition ends at the delay");
    assert!(history[..ignition].iter().all(|h| !h.main_engine));
    // In phase (b) every transition of the engine is an off/on command plus its delay: the
    // rows of a switch fall on t_k + delay with t_k on the phase (b) sample grid.
    let pc = flight.record.phase_change.unwrap().time;
    let mut switches = 0;
    for w in history.windows(2) {
        if w[0].phase == 1 && w[1].main_engine != w[0].main_engine {
            let delay = if w[1].main_engine { 0.03 } else { 0.02 };
            let k = (w[0].t - delay - pc) / 0.2;
            assert!((k - k.round()).abs() < 1e-6, "switch at {} is not t_k + {delay}", w[0].t);
            switches += 1;
        }
    }
    assert!(switches >= 2, "{switches} engine transitions in phase (b)");
}

#[test]
fn the_engine_delays_are_identified_in_flight() {
    // The budget's truth with delays unlike the flight software's configured 30 and 20 ms.
    let mut cfg = budget();
    cfg.actuators.ignition_delay = 0.05;
    cfg.actuators.shutdown_delay = 0.035;
    for index in 0..4 {
        let r = fly_run(&cfg, 1, index, Scales::default(), false).unwrap().record;
        assert!(r.success, "run {index}: {:?}", r.failure);
        assert!(r.engine_switches >= 1, "run {index}: no shutdown seen");
        // One observation's noise is DC sigma_a / f_on = 0.1 * 1.6e-3 / 3.7 = 4e-5 s; the
        // accelerometer's bias moves it by 1e-5 s per sigma, its scale factor and the mass
        // knowledge cancel (the thrust estimate reads the same accelerometer with the same mass).
        // 5e-4 s is ten times the 1-sigma sum.
        assert!(
            (r.ignition_delay_estimate - 0.05).abs() < 5e-4,
            "run {index}: {}",
            r.ignition_delay_estimate
        );
        assert!(
            (r.shutdown_delay_estimate - 0.035).abs() < 5e-4,
            "run {index}: {}",
            r.shutdown_delay_estimate
        );
    }
    // Without the identification the flight software keeps its configured delays.
    cfg.delay_estimation.enabled = false;
    let r = fly_run(&cfg, 1, 0, Scales::default(), false).unwrap().record;
    assert_eq!((r.ignition_delay_estimate, r.shutdown_delay_estimate), (0.03, 0.02));
}

#[test]
fn the_accelerometer_reads_the_mean_specific_force_of_each_cycle() {
    // Ideal sensors, a 40 ms ignition delay and the thrust estimator on: the first sample
    // (t = 0.1 s) is the thrust acceleration over 60% of the cycle, the next ones T / m of a
    // full cycle (the mass falls by 1.58 kg/s).
    let mut cfg = Config::default();
    cfg.actuators.ignition_delay = 0.04;
    cfg.thrust_estimation.time_constant = 2.0;
    let (_, log) = lander_sim::fly_run_logged(&cfg, 1, 0, Scales::default()).unwrap();
    let samples: Vec<(f64, f64, f64)> = log
        .calls
        .iter()
        .filter_map(|c| match c {
            lander_sim::fsw_log::FswCall::Accelerometer { t, m, specific_force } => {
                Some((*t, m.mass, *specific_force))
            }
            _ => None,
        })
        .collect();
    let (t, _, f) = samples[0];
    assert_eq!(t, 0.1, "no sample at t = 0: no cycle has ended");
    let thrust = cfg.vehicle.thrust;
    let m0 = cfg.vehicle.mass;
    assert!((f - thrust / m0 * 0.6).abs() < 1e-3 * f, "{f}");
    let mass_flow = thrust / cfg.vehicle.main_exhaust_velocity;
    for &(t, mass, f) in &samples[1..20] {
        // The mean of T / m over the cycle ending at t (the measurement's mass is m(t)): between
        // T / m at the cycle's start and at its end, T / m at mid-cycle to within the jets'
        // mass flow and the curvature of 1 / m, (dm / m)^2 ~ 1e-8.
        assert!(f < thrust / mass && f > thrust / (mass + 0.1 * mass_flow * 1.1), "t = {t}: {f}");
        let mid = thrust / (mass + 0.05 * mass_flow);
        assert!((f - mid).abs() < 1e-5 * mid, "t = {t}: {f} vs {mid}");
    }
}

#[test]
fn history_rows_carry_the_measured_altitude_and_v_r() {
    let ideal = fly_run(&Config::default(), 1, 2, 1.0, true).unwrap().history.unwrap();
    assert!(ideal.iter().skip(1).all(|h| h.measured_v_r.is_finite()));
    let mut cfg = Config::default();
    cfg.navigation.altitude_bias = 0.5;
    let biased = fly_run(&cfg, 1, 2, 1.0, true).unwrap();
    let bias = biased.record.errors.altitude_bias;
    assert!(bias.abs() > 1e-3);
    // The first row after the first measurement holds the measurement of t = 0.
    let start = biased.record.initial.r - Config::default().moon.radius;
    let history = biased.history.unwrap();
    let row = &history[1];
    assert!((row.measured_altitude - (start + bias)).abs() < 1e-6, "{row:?}");
    assert!((history[0].altitude - start).abs() < 1e-9);
}

#[test]
fn bad_error_values_are_refused_by_name() {
    let cases = [
        ("[navigation]\naltitude_bias = -0.1\n", "navigation.altitude_bias", ">= 0"),
        ("[navigation]\nrate_noise_deg_s = nan\n", "navigation.rate_noise_deg_s", "finite"),
        ("[actuators]\nthrust_bias_rel = -0.01\n", "actuators.thrust_bias_rel", ">= 0"),
        ("[actuators]\nignition_delay = 0.2\n", "actuators.ignition_delay", "< phase_b.dt"),
        ("[actuators]\nshutdown_delay = 0.3\n", "actuators.shutdown_delay", "< phase_b.dt"),
        ("[mass_properties]\ninertia_bias_rel = inf\n", "mass_properties.inertia_bias_rel", "finite"),
        ("[navigation]\naltitude_sigma = 0.1\n", "altitude_sigma", "unknown field"),
        ("[phase_b]\nignition_delay = 0.25\n", "phase_b.ignition_delay", "< dt"),
        ("[phase_b.knowledge]\nsigmas = -3.0\n", "phase_b.knowledge.sigmas", ">= 0"),
        ("[phase_b.knowledge]\nmin_window = 0.0\n", "phase_b.knowledge.min_window", "(0, 1]"),
        ("[thrust_estimation]\ntime_constant = -2.0\n", "thrust_estimation.time_constant", ">= 0"),
    ];
    for (text, field, bound) in cases {
        let e = Config::from_toml_str(text).unwrap_err().to_string();
        assert!(e.contains(field) && e.contains(bound), "{text}: {e}");
    }
    // A delay that is valid alone but not under the error scale.
    let cfg = Config::from_toml_str("[actuators]\nignition_delay = 0.05\n").unwrap();
    let e = cfg.validate_scaled(4.0).unwrap_err().to_string();
    assert!(e.contains("actuators.ignition_delay") && e.contains("error scale 4"), "{e}");
    let e = fly_run(&cfg, 1, 0, Scales { dispersion: 1.0, error: f64::NAN }, false).unwrap_err().to_string();
    assert!(e.contains("error_scale"), "{e}");
}

/// The reference budget with the flight software's answer to it (configs/error-budget.toml):
/// the first 48 runs of seed 1 land. (The 10,000-run campaign of docs/results.md, "Error
/// budget", is the measurement; 48 runs keep the debug-build test short.) Without the flight software's
/// side the same errors crash runs, which the first 48 already show.
#[test]
fn the_budget_lands_with_the_flight_softwares_answer_and_not_without_it() {
    let opts = CampaignOptions::default();
    let answered = run_range(&budget(), 1, 0, 48, &opts).unwrap();
    let soft = answered.iter().filter(|r| r.success).count();
    assert_eq!(soft, 48, "{:?}", answered.iter().filter(|r| !r.success).map(|r| r.index).collect::<Vec<_>>());
    let bare = run_range(&errors_only(), 1, 0, 48, &opts).unwrap();
    let crashed = bare.iter().filter(|r| !r.success).count();
    assert!(crashed >= 3, "only {crashed} of 48 crashed without the flight software's margins");
}
