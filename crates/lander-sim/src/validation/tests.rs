//! Tests of the configuration: its TOML round trip and overlays, unknown keys, the bounds of
//! its fields and the braking bound.

use super::*;
use crate::config::Moon;

#[test]
fn huge_and_non_finite_values_have_one_readable_message_each() {
    let mut cfg = Config::default();
    cfg.target.along_track.initial_error_m = 1e300;
    cfg.target.along_track.velocity_noise_m_s = 1e300;
    let e = cfg.validate().unwrap_err().to_string();
    assert!(e.contains("target.along_track.initial_error_m = 1e300: must be <= 10000000"), "{e}");
    assert!(e.contains("target.along_track.velocity_noise_m_s = 1e300: must be <= 1000"), "{e}");
    let mut cfg = Config::default();
    cfg.vehicle.dry_mass = f64::INFINITY;
    cfg.vehicle.cm_height = 1e300;
    let e = cfg.validate().unwrap_err().to_string();
    assert_eq!(e.matches("vehicle.dry_mass").count(), 1, "{e}");
    assert!(e.contains("vehicle.dry_mass = inf: must be finite"), "{e}");
    assert!(e.contains("vehicle.cm_height = 1e300") && !e.contains("0000000000"), "{e}");
}

#[test]
fn paper_config_is_valid_and_round_trips_through_toml() {
    let cfg = Config::default();
    cfg.validate().unwrap();
    let text = cfg.to_toml_string();
    assert_eq!(Config::from_toml_str(&text).unwrap(), cfg);
}

#[test]
fn a_toml_over_the_paper_rules_keeps_them_where_it_is_silent() {
    let base = Config::paper_rules();
    let cfg = Config::from_toml_str_over(&base, "[phase_b]\npad_lever = 0.5\n[vehicle]\nthrust = 5000.0\n")
        .unwrap();
    assert_eq!(cfg.phase_b.pad_lever, 0.5);
    assert_eq!(cfg.vehicle.thrust, 5000.0);
    assert_eq!(cfg.phase_b.v_r_guard, 0.0);
    assert!(!cfg.control.freeze_adaptation_when_saturated);
    assert_eq!(Config::from_toml_str_over(&base, "").unwrap(), base);
    let e = Config::from_toml_str_over(&base, "[phase_b]\nbogus = 1.0\n").unwrap_err().to_string();
    assert!(e.contains("bogus"), "{e}");
    let e = Config::from_toml_str_over(&base, "[phase_a]\ntolerance = 1e-9\n").unwrap_err().to_string();
    assert!(e.contains("phase_a.flat.tolerance"), "{e}");
    let e = Config::from_toml_str("[phase_a]\ntheta0_guess_deg = 170.0\n").unwrap_err().to_string();
    assert!(e.contains("phase_a.theta0_guess_deg was renamed: use phase_a.flat.theta0_guess_deg"), "{e}");
    // The paper's rules differ from the default in exactly this project's four departures.
    let d = Config::default();
    assert_eq!(
        (base.phase_b.pad_lever, base.phase_b.v_r_guard, base.phase_b.terminal_jet_horizon),
        (0.0, 0.0, 0.0)
    );
    assert_eq!((d.phase_b.pad_lever, d.phase_b.v_r_guard, d.phase_b.terminal_jet_horizon), (1.0, 0.005, 0.4));
    assert!(d.control.freeze_adaptation_when_saturated);
    let mut undo = d.clone();
    undo.phase_b = base.phase_b;
    undo.control = base.control;
    assert_eq!(undo, base);
}

#[test]
fn partial_toml_takes_the_rest_from_the_paper() {
    let cfg = Config::from_toml_str("[vehicle]\nthrust = 5000.0\n[integrator]\nmax_step = 0.02\n").unwrap();
    assert_eq!(cfg.vehicle.thrust, 5000.0);
    assert_eq!(cfg.integrator.max_step, 0.02);
    assert_eq!(cfg.vehicle.mass, 1283.0);
    assert_eq!(cfg.moon, Moon::default());
}

#[test]
fn unknown_keys_are_rejected_with_their_name() {
    let err = Config::from_toml_str("[vehicle]\nthrust_n = 5000.0\n").unwrap_err().to_string();
    assert!(err.contains("thrust_n"), "{err}");
    let err = Config::from_toml_str("[vehicel]\n").unwrap_err().to_string();
    assert!(err.contains("vehicel"), "{err}");
}

type Edit = Box<dyn FnOnce(&mut Config)>;

fn invalid(edit: impl FnOnce(&mut Config)) -> String {
    let mut cfg = Config::default();
    edit(&mut cfg);
    cfg.validate().unwrap_err().to_string()
}

#[test]
fn non_physical_values_name_the_field_and_the_bound() {
    let cases: Vec<(Edit, &str, &str)> = vec![
        (Box::new(|c| c.vehicle.mass = 0.0), "vehicle.mass", "> 0"),
        (Box::new(|c| c.vehicle.mass = -5.0), "vehicle.mass", "> 0"),
        (Box::new(|c| c.vehicle.thrust = f64::NAN), "vehicle.thrust", "finite"),
        (Box::new(|c| c.vehicle.thrust = 1500.0), "vehicle.thrust", "too weak to hover"),
        (Box::new(|c| c.vehicle.inertia_zz = 0.0), "vehicle.inertia_zz", "> 0"),
        (Box::new(|c| c.vehicle.jet_thrust = f64::INFINITY), "vehicle.jet_thrust", "finite"),
        (Box::new(|c| c.dispersions.r0_sigma = -1.0), "dispersions.r0_sigma", ">= 0"),
        (Box::new(|c| c.phase_a.dt = 0.0), "phase_a.dt", "> 0"),
        (Box::new(|c| c.phase_b.dt = 0.25), "phase_b.dt", "multiple"),
        (Box::new(|c| c.pwm.min_on_time = 0.2), "pwm.min_on_time", "< duty_cycle"),
        (Box::new(|c| c.integrator.max_step = 0.0), "integrator.max_step", "[0.000001, 1]"),
        (Box::new(|c| c.integrator.time_limit = 1e300), "integrator.time_limit", "<= 1e7"),
        (Box::new(|c| c.integrator.max_step = 1e-5), "integrator.time_limit", "must be <= 99.97 s"),
        (Box::new(|c| c.phase_b.r11_attitude = 0.9995), "phase_b.r11_attitude", "< r11_vertical"),
        (Box::new(|c| c.control.natural_frequency = -4.0), "control.natural_frequency", "> 0"),
        (Box::new(|c| c.envelope.v_r_min = 1.0), "envelope.v_r_min", "<= envelope.v_r_max"),
        (
            Box::new(|c| {
                c.vehicle.thrust = 2200.0;
                c.integrator.time_limit = 700.0;
            }),
            "vehicle.thrust",
            "cannot brake the nominal start within integrator.time_limit = 700 s",
        ),
        (Box::new(|c| c.vehicle.dry_mass = 900.0), "vehicle.dry_mass", "cannot brake the nominal start"),
    ];
    for (edit, field, bound) in cases {
        let msg = invalid(edit);
        assert!(msg.contains(field) && msg.contains(bound), "expected {field} / {bound} in: {msg}");
    }
}

#[test]
fn the_braking_bound_is_the_rocket_equation() {
    let mut cfg = Config::default();
    // v0 = 1692.338 m/s - omega_M r_p = 1687.676 m/s; the default engine needs at least
    // (1283 * 3000 / 4730)(1 - exp(-v0 / 3000)) = 350.1 s (it flies phase (a) in ~370 s).
    let v0 = cfg.braking_speed();
    assert!((v0 - (1692.338352097378 - 2.6617e-6 * 1_752_400.0)).abs() < 1e-9, "{v0}");
    let t = cfg.min_braking_time();
    let expected = 1283.0 * 3000.0 / 4730.0 * (1.0 - (-v0 / 3000.0).exp());
    assert!((t - expected).abs() < 1e-9 && (t - 350.11).abs() < 0.01, "{t}");
    // A burn of exactly that time at full thrust gives exactly v0 (Tsiolkovsky).
    let m_end = 1283.0 - 4730.0 / 3000.0 * t;
    assert!((3000.0 * (1283.0 / m_end).ln() - v0).abs() < 1e-9);
    // The bound in the message is the thrust at which t_min equals the time limit.
    cfg.vehicle.thrust = 2200.0;
    cfg.integrator.time_limit = 700.0;
    let msg = cfg.validate().unwrap_err().to_string();
    let thrust_min = 1283.0 * 3000.0 * (1.0 - (-v0 / 3000.0).exp()) / 700.0;
    assert!(msg.contains(&format!("must be > {thrust_min:.1} N")), "{msg}");
    cfg.vehicle.thrust = thrust_min * 1.001;
    cfg.validate().unwrap();
}

#[test]
fn periselenium_speed_matches_vis_viva() {
    let v = Config::default().periselenium_speed();
    assert!((v - 1692.338352097378).abs() < 1e-6, "{v}");
}
