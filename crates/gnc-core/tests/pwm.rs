//! Pulse-width modulation, paper Eq. 25 (model §5).

use gnc_core::{Pwm, PwmPulse};

const F_SJ: f64 = 200.0;

fn pwm() -> Pwm {
    Pwm::default()
}

#[test]
fn torque_limits() {
    let p = pwm();
    assert_eq!(p.max_torque(F_SJ), 400.0);
    assert!((p.min_torque(F_SJ) - 40.0).abs() < 1e-12);
    // They follow the blow-down of the jet thrust.
    assert!((p.max_torque(150.0) - 300.0).abs() < 1e-12);
    assert!((p.min_torque(150.0) - 30.0).abs() < 1e-12);
}

#[test]
fn at_or_below_min_torque_no_pulse() {
    let p = pwm();
    let m_min = p.min_torque(F_SJ);
    for m in [0.0, -0.0, 1e-9, 10.0, 39.999, m_min, -m_min, -20.0] {
        let pulse = p.modulate(m, F_SJ);
        assert_eq!(pulse, PwmPulse::NONE, "M_c = {m}");
        assert!(!pulse.fires());
    }
}

#[test]
fn at_or_above_max_torque_full_cycle() {
    let p = pwm();
    let m_max = p.max_torque(F_SJ);
    for m in [m_max, 400.0001, 1e6, f64::MAX] {
        assert_eq!(p.modulate(m, F_SJ), PwmPulse { on_time: 0.1, sign: 1 }, "M_c = {m}");
        assert_eq!(p.modulate(-m, F_SJ), PwmPulse { on_time: 0.1, sign: -1 }, "M_c = {}", -m);
    }
}

#[test]
fn linear_between_limits() {
    let p = pwm();
    // Slope DC / M_max = 0.1 / 400 s per N m.
    let slope = 0.1 / 400.0;
    for m in [40.0001, 50.0, 100.0, 200.0, 333.3, 399.999] {
        let pulse = p.modulate(m, F_SJ);
        assert_eq!(pulse.sign, 1);
        assert!((pulse.on_time - slope * m).abs() < 1e-15, "M_c = {m}: {}", pulse.on_time);
        assert!(pulse.on_time > p.min_on_time && pulse.on_time < p.duty_cycle);
    }
    assert!((p.modulate(200.0, F_SJ).on_time - 0.05).abs() < 1e-15);
    assert!((p.modulate(100.0, F_SJ).on_time - 0.025).abs() < 1e-15);
    // Finite-difference slope.
    let d = (p.modulate(300.0, F_SJ).on_time - p.modulate(100.0, F_SJ).on_time) / 200.0;
    assert!((d - slope).abs() < 1e-15);
    // Just above M_min the on-time is just above t_on,min: the law is continuous there...
    assert!((p.modulate(40.0 + 1e-9, F_SJ).on_time - 0.01).abs() < 1e-11);
    // ...and at M_max.
    assert!((p.modulate(400.0 - 1e-9, F_SJ).on_time - 0.1).abs() < 1e-11);
}

#[test]
fn negative_torque_picks_other_pair() {
    let p = pwm();
    let pos = p.modulate(150.0, F_SJ);
    let neg = p.modulate(-150.0, F_SJ);
    assert_eq!(pos.sign, 1);
    assert_eq!(neg.sign, -1);
    assert_eq!(pos.on_time, neg.on_time);
    assert!((neg.on_time - 0.0375).abs() < 1e-15);
}

#[test]
fn constructor_validation_names_field() {
    assert_eq!(Pwm::new(0.1, 0.01, 2.0).unwrap(), Pwm::default());
    assert_eq!(Pwm::default(), Pwm::default());
    assert!(Pwm::new(0.1, 0.0, 2.0).is_ok());
    assert_eq!(Pwm::new(0.0, 0.0, 2.0).unwrap_err().name, "duty_cycle");
    assert_eq!(Pwm::new(-0.1, 0.0, 2.0).unwrap_err().name, "duty_cycle");
    assert_eq!(Pwm::new(f64::NAN, 0.01, 2.0).unwrap_err().name, "duty_cycle");
    assert_eq!(Pwm::new(0.1, -0.01, 2.0).unwrap_err().name, "min_on_time");
    assert_eq!(Pwm::new(0.1, 0.1, 2.0).unwrap_err().name, "min_on_time");
    assert_eq!(Pwm::new(0.1, 0.2, 2.0).unwrap_err().name, "min_on_time");
    assert_eq!(Pwm::new(0.1, 0.01, 0.0).unwrap_err().name, "diameter");
    assert_eq!(Pwm::new(0.1, 0.01, f64::INFINITY).unwrap_err().name, "diameter");
}

#[test]
fn bad_modulate_input_gives_no_pulse() {
    let p = pwm();
    for (m, f) in [(f64::NAN, F_SJ), (f64::INFINITY, F_SJ), (100.0, 0.0), (100.0, -5.0), (100.0, f64::NAN)] {
        assert_eq!(p.modulate(m, f), PwmPulse::NONE, "({m}, {f})");
    }
    assert_eq!(p.try_modulate(f64::NAN, F_SJ).unwrap_err().name, "torque");
    assert_eq!(p.try_modulate(1.0, 0.0).unwrap_err().name, "jet_thrust");
    let bad = Pwm { duty_cycle: 0.1, min_on_time: 0.5, diameter: 2.0 };
    assert_eq!(bad.modulate(1000.0, F_SJ), PwmPulse::NONE);
    assert_eq!(bad.try_modulate(1000.0, F_SJ).unwrap_err().name, "min_on_time");
}
