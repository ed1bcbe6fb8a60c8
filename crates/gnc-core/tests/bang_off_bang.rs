//! Predictive bang-off-bang guidance, paper Sect. 3.2 (model §3.2 steps 1-6).

use gnc_core::{BangOffBang, BangOffBangParams, DescentMeasurement, JetAllocation, JetRule, MainEngineRule};

const R_M: f64 = 1_737_400.0;
const MU: f64 = 4.902800066e12;
const OMEGA: f64 = 2.6617e-6;
const H_TD: f64 = 0.95;
const T: f64 = 4730.0;
const MASS: f64 = 700.0;
const XI: f64 = 0.3;

fn bob() -> BangOffBang {
    BangOffBang::paper_rules()
}

/// State at altitude `h` with radial velocity `v_r`, surface-relative transverse velocity
/// `v_t_rel`, body tilted by `tilt` from the local vertical (psi = xi + tilt), rate `psi_dot`.
fn state(h: f64, v_r: f64, v_t_rel: f64, tilt: f64, psi_dot: f64) -> DescentMeasurement {
    let r = R_M + h;
    DescentMeasurement { r, xi: XI, v_r, v_t: v_t_rel + OMEGA * r, psi: XI + tilt, psi_dot, mass: MASS }
}

/// Tilt with cos(tilt) = r11.
fn tilt_for(r11: f64) -> f64 {
    r11.acos()
}

fn g_at(h: f64) -> f64 {
    MU / ((R_M + h) * (R_M + h))
}

// ---------------------------------------------------------------- steps 1-2: predictions

#[test]
fn coast_reaches_ground_within_interval() {
    // h = 1.0 m descending at 2 m/s: the coast crosses 0.95 m after ~0.025 s.
    let (h, v_r) = (1.0, -2.0);
    let c = bob().command(&state(h, v_r, 0.0, 0.0, 0.0), true).unwrap();
    let g = g_at(h);
    assert!((c.v_e1 - (v_r - g * 0.2)).abs() < 1e-12);
    let expected = -(v_r * v_r + 2.0 * g * (h - H_TD)).sqrt();
    assert!((c.v_ef - expected).abs() < 1e-8, "{} vs {expected}", c.v_ef);
    // Hand value: g = 1.62422..., v_Ef = -sqrt(4 + 0.16242) = -2.04020.
    assert!((c.v_ef + 2.040_20).abs() < 1e-5, "{}", c.v_ef);
}

#[test]
fn coast_climbing_then_falling_to_ground() {
    // At h = 0.96 m climbing at 0.05 m/s: over 0.2 s the coast rises 5 mm and falls back below
    // 0.95 m (h1 = 0.96 + 0.01 - 0.0325 = 0.9375): the descending crossing speed comes from energy.
    let (h, v_r) = (0.96, 0.05);
    let c = bob().command(&state(h, v_r, 0.0, 0.0, 0.0), false).unwrap();
    let g = g_at(h);
    let expected = -(v_r * v_r + 2.0 * g * (h - H_TD)).sqrt();
    // (h = r - R_M loses ~1e-10 m to rounding at lunar radius.)
    assert!((c.v_ef - expected).abs() < 1e-8, "{} vs {expected}", c.v_ef);
    assert!(c.v_ef < 0.0 && c.v_ef > -0.2);
    // In the window, engine was off: 6(a) keeps it off.
    assert_eq!(c.main_rule, MainEngineRule::Rule6a);
    assert!(!c.main_engine_on);
}

#[test]
fn climb_gives_infinity() {
    // Climbing at 1 m/s at 20 m: still climbing at t_k+1 (v_E1 = 1 - 0.325 > 0).
    let c = bob().command(&state(20.0, 1.0, 0.0, 0.0, 0.0), true).unwrap();
    assert!(c.v_e1 > 0.0);
    assert_eq!(c.v_ef, f64::INFINITY);
    // v_Ef > 0, vertical: 6(d) off (whatever the previous command).
    assert_eq!(c.main_rule, MainEngineRule::Rule6d);
    assert!(!c.main_engine_on);
    let c = bob().command(&state(20.0, 1.0, 0.0, 0.0, 0.0), false).unwrap();
    assert_eq!(c.main_rule, MainEngineRule::Rule6d);
}

#[test]
fn stop_above_ground_gives_infinity() {
    // Descending slowly at 50 m: the engine (a_net ~ 5.1 m/s^2) stops it long before touchdown.
    let (h, v_r) = (50.0, -1.0);
    let c = bob().command(&state(h, v_r, 0.0, 0.0, 0.0), true).unwrap();
    let g = g_at(h);
    let v_e1 = v_r - g * 0.2;
    let h1 = h + v_r * 0.2 - 0.5 * g * 0.04;
    let a_net = T / MASS - g;
    assert!(v_e1 < 0.0 && v_e1 * v_e1 < 2.0 * a_net * (h1 - H_TD));
    assert_eq!(c.v_ef, f64::INFINITY);
    assert_eq!(c.main_rule, MainEngineRule::Rule6d);
}

#[test]
fn braking_prediction_matches_hand_value_and_simulation() {
    // 10 m up at -12 m/s: coast 0.2 s, then full thrust does not stop it before touchdown.
    let (h, v_r) = (10.0, -12.0);
    let c = bob().command(&state(h, v_r, 0.0, 0.0, 0.0), false).unwrap();
    let g = g_at(h);
    let v_e1 = v_r - g * 0.2;
    let h1 = h + v_r * 0.2 - 0.5 * g * 0.04;
    let a_net = T / MASS - g;
    let expected = -(v_e1 * v_e1 - 2.0 * a_net * (h1 - H_TD)).sqrt();
    assert!((c.v_e1 - v_e1).abs() < 1e-12);
    assert!((c.v_ef - expected).abs() < 1e-10, "{} vs {expected}", c.v_ef);
    // Hand values: g = 1.624222, v_E1 = -12.324844, h1 = 7.567516, a_net = 5.132921,
    // v_Ef = -sqrt(151.9018 - 67.9360) = -9.16328.
    assert!((c.v_e1 + 12.324_844).abs() < 1e-5);
    assert!((c.v_ef + 9.163_28).abs() < 1e-4, "{}", c.v_ef);

    // Independent check: integrate the vertical motion (coast dt, then engine on) to 0.95 m.
    let (mut hh, mut vv, mut t) = (h, v_r, 0.0);
    let step = 1e-5;
    while hh > H_TD {
        let a = if t < 0.2 { -g } else { a_net };
        // Semi-implicit midpoint: exact for piecewise-constant acceleration within a step.
        let (a0, a1) = (a, if t + step < 0.2 { -g } else { a_net });
        let am = 0.5 * (a0 + a1);
        hh += vv * step + 0.5 * am * step * step;
        vv += am * step;
        t += step;
    }
    assert!((vv - c.v_ef).abs() < 1e-3, "simulated {vv} vs predicted {}", c.v_ef);

    // Fast and vertical: 6(c) fires the engine although it was off.
    assert_eq!(c.main_rule, MainEngineRule::Rule6c);
    assert!(c.main_engine_on);
}

#[test]
fn stopping_exactly_at_touchdown_is_a_zero_speed_touchdown() {
    // Construct v_r so that v_E1^2 = 2 a_net (h1 - h_td) with a tiny margin on either side.
    let b = BangOffBang::new(*bob().params(), T, MU, R_M, H_TD, 0.0).unwrap();
    let h = 30.0;
    let g = g_at(h);
    let a_net = T / MASS - g;
    // Solve for v_r: (v_r - g dt)^2 = 2 a_net (h + v_r dt - g dt^2/2 - h_td).
    let dt = 0.2;
    let f = |v: f64| (v - g * dt).powi(2) - 2.0 * a_net * (h + v * dt - 0.5 * g * dt * dt - H_TD);
    let (mut lo, mut hi) = (-40.0, -1.0);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if f(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    let above = b
        .command(
            &DescentMeasurement {
                r: R_M + h,
                xi: 0.0,
                v_r: hi + 1e-6,
                v_t: 0.0,
                psi: 0.0,
                psi_dot: 0.0,
                mass: MASS,
            },
            true,
        )
        .unwrap();
    assert_eq!(above.v_ef, f64::INFINITY);
    let below = b
        .command(
            &DescentMeasurement {
                r: R_M + h,
                xi: 0.0,
                v_r: lo - 1e-6,
                v_t: 0.0,
                psi: 0.0,
                psi_dot: 0.0,
                mass: MASS,
            },
            true,
        )
        .unwrap();
    assert!(below.v_ef < 0.0 && below.v_ef > -0.1, "{}", below.v_ef);
}

#[test]
fn weak_engine_never_stops() {
    // a_T < g: the engine cannot stop the fall; v_Ef is finite and faster than v_E1.
    let b = BangOffBang::new(*bob().params(), 1000.0, MU, R_M, H_TD, OMEGA).unwrap();
    let m = DescentMeasurement { mass: 1000.0, ..state(30.0, -0.5, 0.0, 0.0, 0.0) };
    let c = b.command(&m, true).unwrap();
    let g = g_at(30.0);
    let a_net = 1.0 - g;
    let h1 = 30.0 - 0.5 * 0.2 - 0.5 * g * 0.04;
    let expected = -(c.v_e1 * c.v_e1 - 2.0 * a_net * (h1 - H_TD)).sqrt();
    assert!((c.v_ef - expected).abs() < 1e-8);
    assert!(c.v_ef < c.v_e1);
}

// ---------------------------------------------------------------- steps 3-4

#[test]
fn direction_cosine_and_eta() {
    let tilt = 0.4;
    let m = state(40.0, -2.0, 3.0, tilt, 0.0);
    let c = bob().command(&m, true).unwrap();
    assert!((c.r11 - tilt.cos()).abs() < 1e-15);
    // Surface-relative: eta = v_r cos + v_t,R sin.
    assert!((c.eta_m - (-2.0 * tilt.cos() + 3.0 * tilt.sin())).abs() < 1e-9);
    // Inertial option: eta = v_r cos + v_t sin.
    let b = BangOffBang::with_params(BangOffBangParams {
        surface_relative_eta: false,
        ..BangOffBangParams::paper_rules()
    })
    .unwrap();
    let c = b.command(&m, true).unwrap();
    assert!((c.eta_m - (-2.0 * tilt.cos() + m.v_t * tilt.sin())).abs() < 1e-9);
    // Angle independent of the 2 pi winding.
    let m2 = DescentMeasurement { psi: m.psi + 4.0 * std::f64::consts::PI, ..m };
    let c2 = bob().command(&m2, true).unwrap();
    assert!((c2.r11 - tilt.cos()).abs() < 1e-12);
}

// ---------------------------------------------------------------- step 5

#[test]
fn rule_5a_by_tilt() {
    let c = bob().command(&state(40.0, -1.0, 2.0, tilt_for(0.85), 0.0), true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5a);
    assert_eq!(c.jets, JetAllocation::Attitude);
    // Tilted the other way too.
    let c = bob().command(&state(40.0, -1.0, 2.0, -tilt_for(0.85), 0.0), true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5a);
}

#[test]
fn rule_5a_by_small_horizontal_velocity() {
    // Vertical, |v_t,R| = 0.05 < 0.1: attitude (before 5(d) could switch the jets off).
    let c = bob().command(&state(40.0, -1.0, 0.05, 0.0, 0.0), true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5a);
    assert_eq!(c.jets, JetAllocation::Attitude);
    let c = bob().command(&state(40.0, -1.0, -0.05, 0.0, 0.0), true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5a);
}

#[test]
fn rule_5a_rate_gate() {
    let fast = 3.0_f64.to_radians();
    let c = bob().command(&state(40.0, -1.0, 0.5, 0.0, fast), true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5aRateGate);
    assert_eq!(c.jets, JetAllocation::Attitude);
    let c = bob().command(&state(40.0, -1.0, 0.5, 0.0, -fast), true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5aRateGate);
    // Also gates the split of 5(c).
    let c = bob().command(&state(40.0, -1.0, 0.5, tilt_for(0.95), fast), true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5aRateGate);
    // Below the gate, or with the gate disabled, 5(b) translates.
    let c = bob().command(&state(40.0, -1.0, 0.5, 0.0, 1.9_f64.to_radians()), true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5b);
    let b = BangOffBang::with_params(BangOffBangParams {
        rate_gate_deg_s: -1.0,
        ..BangOffBangParams::paper_rules()
    })
    .unwrap();
    let c = b.command(&state(40.0, -1.0, 0.5, 0.0, fast), true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5b);
    // The paper's 5(a) conditions come first.
    let c = bob().command(&state(40.0, -1.0, 0.05, 0.0, fast), true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5a);
}

#[test]
fn rule_5b_translation_against_horizontal_velocity() {
    let c = bob().command(&state(40.0, -1.0, 0.5, 0.0, 0.0), true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5b);
    assert_eq!(c.jets, JetAllocation::Translation { direction: -1.0 });
    let c = bob().command(&state(40.0, -1.0, -0.5, 0.01, 0.0), true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5b);
    assert_eq!(c.jets, JetAllocation::Translation { direction: 1.0 });
    // The force direction * y_b opposes v_t,R: y_b . t_hat = cos(psi - xi) > 0.
    let m = state(40.0, -1.0, 0.5, 0.03, 0.0);
    let c = bob().command(&m, true).unwrap();
    let JetAllocation::Translation { direction } = c.jets else { panic!("{:?}", c.jets) };
    let y_b = (-m.psi.sin(), m.psi.cos());
    let t_hat = (-m.xi.sin(), m.xi.cos());
    let force_t = direction * (y_b.0 * t_hat.0 + y_b.1 * t_hat.1);
    assert!(force_t < 0.0, "force along t_hat {force_t} must oppose v_t,R = 0.5");
}

#[test]
fn rule_5c_split() {
    let r11 = 0.95;
    let c = bob().command(&state(40.0, -1.0, 0.5, tilt_for(r11), 0.0), true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5c);
    let JetAllocation::Split { attitude_fraction, direction } = c.jets else { panic!("{:?}", c.jets) };
    assert!((attitude_fraction - (0.999 - 0.95) / (0.999 - 0.9)).abs() < 1e-12);
    assert!((attitude_fraction - 0.494_949_494_9).abs() < 1e-9);
    assert_eq!(direction, -1.0);
    // Near the vertical end: almost all translation; negative v_t,R flips the direction.
    let c = bob().command(&state(40.0, -1.0, -0.5, -tilt_for(0.998), 0.0), true).unwrap();
    let JetAllocation::Split { attitude_fraction, direction } = c.jets else { panic!("{:?}", c.jets) };
    assert!((attitude_fraction - 1.0 / 99.0).abs() < 1e-9);
    assert_eq!(direction, 1.0);
    // At R11 = 0.9 exactly (up to rounding) the fraction is ~1.
    let c = bob().command(&state(40.0, -1.0, 0.5, tilt_for(0.900_000_001), 0.0), true).unwrap();
    let JetAllocation::Split { attitude_fraction, .. } = c.jets else { panic!("{:?}", c.jets) };
    assert!((attitude_fraction - 1.0).abs() < 1e-6);
}

/// Instance with omega_M = 0 so that v_t,R equals v_t exactly (threshold equalities).
fn no_rotation() -> BangOffBang {
    BangOffBang::new(*bob().params(), T, MU, R_M, H_TD, 0.0).unwrap()
}

#[test]
fn rule_5d_jets_off() {
    // |v_t,R| = tol exactly, vertical: (a) needs |v_t,R| < tol, so 5(d) switches the jets off.
    let m =
        DescentMeasurement { r: R_M + 40.0, xi: XI, v_r: -1.0, v_t: 0.1, psi: XI, psi_dot: 0.0, mass: MASS };
    let c = no_rotation().command(&m, true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5d);
    assert_eq!(c.jets, JetAllocation::Off);
    // With zero tolerance, an exact hover in horizontal velocity.
    let b = BangOffBang::new(
        BangOffBangParams { v_t_rel_tolerance: 0.0, ..BangOffBangParams::paper_rules() },
        T,
        MU,
        R_M,
        H_TD,
        0.0,
    )
    .unwrap();
    let c = b.command(&DescentMeasurement { v_t: 0.0, ..m }, true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Rule5d);
}

#[test]
fn fallback_at_threshold_equality() {
    // |v_t,R| = tol exactly with 0.9 <= R11 <= 0.999: none of 5(a)-(d) holds.
    let tilt = tilt_for(0.95);
    let m = DescentMeasurement {
        r: R_M + 40.0,
        xi: XI,
        v_r: -1.0,
        v_t: -0.1,
        psi: XI + tilt,
        psi_dot: 0.0,
        mass: MASS,
    };
    let c = no_rotation().command(&m, true).unwrap();
    assert_eq!(c.jet_rule, JetRule::Fallback);
    assert_eq!(c.jets, JetAllocation::Attitude);
}

// ---------------------------------------------------------------- step 6

/// Vertical state whose v_Ef lies in [-1, 0]: slow descent at 2 m with the engine nearly able to
/// stop it... built by choosing v_r such that the prediction lands at about -0.5 m/s.
fn in_window_state() -> DescentMeasurement {
    // Search v_r at h = 5 m so that v_Ef = -0.5.
    let b = bob();
    let at = |v_r: f64| b.command(&state(5.0, v_r, 0.0, 0.0, 0.0), true).unwrap().v_ef;
    let (mut lo, mut hi) = (-20.0, -3.0);
    assert!(at(lo) < -0.5 && at(hi).is_infinite());
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if at(mid) < -0.5 { lo = mid } else { hi = mid }
    }
    state(5.0, lo, 0.0, 0.0, 0.0)
}

#[test]
fn rule_6_hysteresis_in_window() {
    let m = in_window_state();
    let off = bob().command(&m, false).unwrap();
    assert!(off.v_ef >= -1.0 && off.v_ef <= 0.0, "{}", off.v_ef);
    assert_eq!(off.main_rule, MainEngineRule::Rule6a);
    assert!(!off.main_engine_on);
    let on = bob().command(&m, true).unwrap();
    assert_eq!(on.main_rule, MainEngineRule::Rule6b);
    assert!(on.main_engine_on);
}

#[test]
fn rule_6a_tilted_and_engine_would_not_brake() {
    // Tilted 40 deg towards +t_hat while moving towards +t_hat: x_b . v > 0, firing would speed
    // it up. Off, although the engine was on.
    // Fast enough that v_Ef < v_r,th: the tilt rule precedes 6(c).
    let m = state(10.0, -15.0, 30.0, 40_f64.to_radians(), 0.0);
    let c = bob().command(&m, true).unwrap();
    assert!(c.r11 < 0.9 && c.v_ef < -1.0);
    assert!(c.eta_m > 0.0, "{}", c.eta_m);
    assert_eq!(c.main_rule, MainEngineRule::Rule6a);
    assert!(!c.main_engine_on);
    // eta_M = 0 exactly counts as not braking (>= 0): v = 0 at xi, tilted.
    let b = no_rotation();
    let m =
        DescentMeasurement { r: R_M + 40.0, xi: 0.0, v_r: 0.0, v_t: 0.0, psi: 1.0, psi_dot: 0.0, mass: MASS };
    let c = b.command(&m, true).unwrap();
    assert_eq!(c.eta_m, 0.0);
    assert_eq!(c.main_rule, MainEngineRule::Rule6a);
}

#[test]
fn rule_6b_tilted_and_engine_brakes() {
    // Tilted 40 deg towards -t_hat while moving towards +t_hat and down: x_b . v < 0.
    let m = state(40.0, -0.5, 5.0, -40_f64.to_radians(), 0.0);
    let c = bob().command(&m, false).unwrap();
    assert!(c.r11 < 0.9 && c.eta_m < 0.0);
    assert_eq!(c.main_rule, MainEngineRule::Rule6b);
    assert!(c.main_engine_on);
    // Tilted, braking, and climbing (v_Ef = +inf): still on, 6(b) precedes 6(d).
    let m = state(40.0, 2.0, 5.0, -40_f64.to_radians(), 0.0);
    let c = bob().command(&m, false).unwrap();
    assert_eq!(c.v_ef, f64::INFINITY);
    assert!(c.eta_m < 0.0);
    assert_eq!(c.main_rule, MainEngineRule::Rule6b);
}

#[test]
fn rule_6c_too_fast_and_aligned() {
    // R11 = 0.95 (>= 0.9) and v_Ef < -1: on regardless of the previous command.
    for was_on in [false, true] {
        let c = bob().command(&state(10.0, -12.0, 0.5, tilt_for(0.95), 0.0), was_on).unwrap();
        assert!(c.v_ef < -1.0);
        assert_eq!(c.main_rule, MainEngineRule::Rule6c);
        assert!(c.main_engine_on);
    }
}

#[test]
fn rule_6d_would_stop_and_aligned() {
    for was_on in [false, true] {
        let c = bob().command(&state(40.0, -1.0, 0.0, tilt_for(0.95), 0.0), was_on).unwrap();
        assert!(c.v_ef > 0.0);
        assert_eq!(c.main_rule, MainEngineRule::Rule6d);
        assert!(!c.main_engine_on);
    }
}

#[test]
fn rule_6_covers_a_grid_of_states() {
    // Every state gets a decision without panicking (the debug assertion of 6(d) included).
    let b = bob();
    for &h in &[0.5, 0.96, 1.0, 3.0, 10.0, 50.0] {
        for &v_r in &[-15.0, -3.0, -1.0, -0.3, 0.0, 0.4, 2.0] {
            for &vt in &[-2.0, -0.1, 0.0, 0.07, 0.3] {
                for &tilt in &[-1.2, -0.45, -0.2, 0.0, 0.02, 0.3, 2.5] {
                    for was_on in [false, true] {
                        let c = b.command(&state(h, v_r, vt, tilt, 0.01), was_on).unwrap();
                        assert!(!c.v_ef.is_nan() && c.eta_m.is_finite() && c.r11.is_finite());
                    }
                }
            }
        }
    }
}

// ---------------------------------------------------------------- validation

#[test]
fn bad_measurement_names_field() {
    let good = state(40.0, -1.0, 0.0, 0.0, 0.0);
    let b = bob();
    let err = |m: DescentMeasurement| b.command(&m, true).unwrap_err().name;
    assert_eq!(err(DescentMeasurement { r: f64::NAN, ..good }), "r");
    assert_eq!(err(DescentMeasurement { r: -1.0, ..good }), "r");
    assert_eq!(err(DescentMeasurement { r: 0.0, ..good }), "r");
    assert_eq!(err(DescentMeasurement { xi: f64::INFINITY, ..good }), "xi");
    assert_eq!(err(DescentMeasurement { v_r: f64::NAN, ..good }), "v_r");
    assert_eq!(err(DescentMeasurement { v_t: f64::NEG_INFINITY, ..good }), "v_t");
    assert_eq!(err(DescentMeasurement { psi: f64::NAN, ..good }), "psi");
    assert_eq!(err(DescentMeasurement { psi_dot: f64::NAN, ..good }), "psi_dot");
    assert_eq!(err(DescentMeasurement { mass: 0.0, ..good }), "mass");
    assert_eq!(err(DescentMeasurement { mass: -3.0, ..good }), "mass");
    assert_eq!(err(DescentMeasurement { mass: f64::NAN, ..good }), "mass");
}

#[test]
fn bad_parameters_name_field() {
    let p = BangOffBangParams::paper_rules();
    // The default is the paper's rules with this project's three margins.
    let ours = BangOffBangParams { pad_lever: 1.0, v_r_guard: 0.005, terminal_jet_horizon: 0.4, ..p };
    assert_eq!(BangOffBangParams::default(), ours);
    assert!(p.validate().is_ok() && ours.validate().is_ok());
    assert_eq!(BangOffBang::with_params(p), Ok(bob()));
    assert_eq!(BangOffBang::with_params(ours), Ok(BangOffBang::default()));
    let perr = |q: BangOffBangParams| q.validate().unwrap_err().name;
    assert_eq!(perr(BangOffBangParams { dt: 0.0, ..p }), "dt");
    assert_eq!(perr(BangOffBangParams { dt: f64::NAN, ..p }), "dt");
    assert_eq!(perr(BangOffBangParams { v_r_threshold: 0.0, ..p }), "v_r_threshold");
    assert_eq!(perr(BangOffBangParams { v_r_threshold: f64::NAN, ..p }), "v_r_threshold");
    assert_eq!(perr(BangOffBangParams { r11_vertical: 1.01, ..p }), "r11_vertical");
    assert_eq!(perr(BangOffBangParams { r11_attitude: 0.999, ..p }), "r11_attitude");
    assert_eq!(perr(BangOffBangParams { r11_attitude: f64::NAN, ..p }), "r11_attitude");
    assert_eq!(perr(BangOffBangParams { v_t_rel_tolerance: -0.1, ..p }), "v_t_rel_tolerance");
    assert_eq!(perr(BangOffBangParams { rate_gate_deg_s: f64::NAN, ..p }), "rate_gate_deg_s");
    // A negative gate switches it off: valid.
    assert_eq!(BangOffBangParams { rate_gate_deg_s: -1.0, ..p }.validate(), Ok(()));
    assert_eq!(BangOffBangParams { rate_gate_deg_s: -1.0, ..p }.rate_gate(), None);
    assert!(BangOffBangParams { rate_gate_deg_s: -1.0, ..p }.validate().is_ok());
    assert_eq!(perr(BangOffBangParams { pad_lever: -1.0, ..p }), "pad_lever");
    assert_eq!(perr(BangOffBangParams { v_r_guard: f64::NAN, ..p }), "v_r_guard");
    assert_eq!(perr(BangOffBangParams { terminal_jet_horizon: -0.4, ..p }), "terminal_jet_horizon");
    assert_eq!(perr(BangOffBangParams { terminal_jet_horizon: f64::INFINITY, ..p }), "terminal_jet_horizon");

    let ok = BangOffBang::new(p, T, MU, R_M, H_TD, OMEGA).unwrap();
    assert_eq!(ok, bob());
    assert_eq!(BangOffBang::new(p, 0.0, MU, R_M, H_TD, OMEGA).unwrap_err().name, "thrust");
    assert_eq!(BangOffBang::new(p, T, -MU, R_M, H_TD, OMEGA).unwrap_err().name, "mu");
    assert_eq!(BangOffBang::new(p, T, MU, 0.0, H_TD, OMEGA).unwrap_err().name, "surface_radius");
    assert_eq!(BangOffBang::new(p, T, MU, R_M, -1.0, OMEGA).unwrap_err().name, "cm_height");
    assert_eq!(BangOffBang::new(p, T, MU, R_M, H_TD, f64::NAN).unwrap_err().name, "omega_moon");
    let bad_dt = BangOffBangParams { dt: -0.2, ..p };
    assert_eq!(BangOffBang::new(bad_dt, T, MU, R_M, H_TD, OMEGA).unwrap_err().name, "dt");
    assert_eq!(BangOffBang::with_params(bad_dt).unwrap_err().name, "dt");
}

/// The flight computer's changes of the thrust and the delays are checked where they are made,
/// and a rejected change leaves the scheme as it was.
#[test]
fn changed_thrust_and_delays_are_validated() {
    let mut b = bob();
    assert_eq!(b.set_thrust(f64::NAN).unwrap_err().name, "thrust");
    assert_eq!(b.set_thrust(0.0).unwrap_err().name, "thrust");
    assert_eq!(b.set_engine_delays(0.2, 0.0).unwrap_err().name, "ignition_delay");
    assert_eq!(b.set_engine_delays(0.05, -0.01).unwrap_err().name, "shutdown_delay");
    assert_eq!(b.set_engine_delays(f64::NAN, 0.0).unwrap_err().name, "ignition_delay");
    assert_eq!(b, bob());
    b.set_thrust(4000.0).unwrap();
    b.set_engine_delays(0.05, 0.03).unwrap();
    assert_eq!((b.thrust(), b.params().ignition_delay, b.params().shutdown_delay), (4000.0, 0.05, 0.03));
    let delayed = BangOffBangParams { ignition_delay: 0.05, shutdown_delay: 0.03, ..*bob().params() };
    assert_eq!(b, BangOffBang::new(delayed, 4000.0, MU, R_M, H_TD, OMEGA).unwrap());
}

#[test]
fn paper_constants() {
    let b = bob();
    assert_eq!(b.params().dt, 0.2);
    assert_eq!(b.params().v_r_threshold, -1.0);
    assert_eq!(b.params().r11_attitude, 0.9);
    assert_eq!(b.params().r11_vertical, 0.999);
    assert_eq!(b.params().v_t_rel_tolerance, 0.1);
    assert!((b.params().rate_gate().unwrap() - 2.0_f64.to_radians()).abs() < 1e-15);
    assert!(b.params().surface_relative_eta);
    assert_eq!(
        (b.thrust(), b.mu(), b.surface_radius(), b.cm_height(), b.omega_moon()),
        (T, MU, R_M, H_TD, OMEGA)
    );
}

// ---------------------------------------------------------------- pad margin of step 6

#[test]
fn pad_lever_raises_the_lower_threshold_by_the_pad_speed() {
    // Coast to the ground within the interval at v_Ef = -sqrt(0.99^2 + 2 g 0.001) = -0.99164:
    // inside [-1, 0] for the centre of mass, but a pad 1 m off the axis of a body turning at
    // 0.02 rad/s lands at -1.0116 m/s.
    let m = state(H_TD + 0.001, -0.99, 0.0, 0.0, 0.02);
    let paper = bob().command(&m, false).unwrap();
    assert!((paper.v_ef + 0.991_64).abs() < 1e-5, "{}", paper.v_ef);
    assert_eq!((paper.main_engine_on, paper.main_rule), (false, MainEngineRule::Rule6a));
    let pads =
        BangOffBang::with_params(BangOffBangParams { pad_lever: 1.0, ..BangOffBangParams::paper_rules() })
            .unwrap();
    // Threshold -1 + 0.02 = -0.98 > v_Ef: the engine goes on (6c).
    let c = pads.command(&m, false).unwrap();
    assert_eq!((c.main_engine_on, c.main_rule), (true, MainEngineRule::Rule6c));
    // Without rotation the margin vanishes and the paper's decision stands.
    let still = state(H_TD + 0.001, -0.99, 0.0, 0.0, 0.0);
    assert_eq!(pads.command(&still, false).unwrap().main_rule, MainEngineRule::Rule6a);
    // Negative levers are rejected by name.
    let bad =
        BangOffBang::with_params(BangOffBangParams { pad_lever: -1.0, ..BangOffBangParams::paper_rules() });
    assert_eq!(bad.unwrap_err().name, "pad_lever");
}

#[test]
fn v_r_guard_raises_the_lower_threshold_by_the_guard_band() {
    // The coast of the pad-lever test, without rotation: v_Ef = -0.99164 m/s, inside [-1, 0].
    let m = state(H_TD + 0.001, -0.99, 0.0, 0.0, 0.0);
    let guarded = |v_r_guard: f64| {
        BangOffBang::with_params(BangOffBangParams { v_r_guard, ..BangOffBangParams::paper_rules() })
    };
    let with_guard = |v_r_guard: f64| guarded(v_r_guard).unwrap();
    // A band of 5 mm/s puts the threshold at -0.995 < v_Ef: the paper's decision stands (6a).
    let narrow = with_guard(0.005).command(&m, false).unwrap();
    assert!((narrow.v_ef + 0.991_64).abs() < 1e-5, "{}", narrow.v_ef);
    assert_eq!((narrow.main_engine_on, narrow.main_rule), (false, MainEngineRule::Rule6a));
    // A band of 1 cm/s puts it at -0.99 > v_Ef: too fast, the engine goes on (6c).
    let wide = with_guard(0.01).command(&m, false).unwrap();
    assert_eq!((wide.main_engine_on, wide.main_rule), (true, MainEngineRule::Rule6c));
    // The band adds to the pad margin: 5 mm/s + 1 m * 0.003 rad/s = 8 mm/s leaves the threshold
    // at -0.992 < v_Ef; 5 mm/s + 1 m * 0.004 rad/s = 9 mm/s raises it to -0.991 > v_Ef.
    let both = |rate: f64| {
        let b = BangOffBang::with_params(BangOffBangParams {
            v_r_guard: 0.005,
            pad_lever: 1.0,
            ..BangOffBangParams::paper_rules()
        })
        .unwrap();
        b.command(&state(H_TD + 0.001, -0.99, 0.0, 0.0, rate), false).unwrap().main_rule
    };
    assert_eq!(both(0.003), MainEngineRule::Rule6a);
    assert_eq!(both(0.004), MainEngineRule::Rule6c);
    assert_eq!(guarded(-0.01).unwrap_err().name, "v_r_guard");
}

// ---------------------------------------------------------------- terminal horizon (this project)

/// The paper's scheme with torque pulses stopped 0.4 s before the predicted touchdown.
fn with_horizon() -> BangOffBang {
    BangOffBang::with_params(BangOffBangParams {
        terminal_jet_horizon: 0.4,
        ..BangOffBangParams::paper_rules()
    })
    .unwrap()
}

#[test]
fn terminal_jet_horizon_inhibits_torque_pulses_near_touchdown() {
    // 1.2 m descending at 0.8 m/s with the engine off: the coast reaches 0.95 m after ~0.26 s.
    let m = state(1.2, -0.8, 0.0, tilt_for(0.95), 0.01);
    let paper = bob().command(&m, false).unwrap();
    let c = with_horizon().command(&m, false).unwrap();
    assert_eq!((paper.jets, paper.jet_rule), (JetAllocation::Attitude, JetRule::Rule5a));
    assert_eq!((c.jets, c.jet_rule), (JetAllocation::Off, JetRule::TerminalInhibit));
    // Only the jets change: the engine decision and the predictions are the paper's.
    assert_eq!(
        (c.main_engine_on, c.main_rule, c.v_ef, c.r11),
        (paper.main_engine_on, paper.main_rule, paper.v_ef, paper.r11)
    );
    // A 5(c) split keeps its translation, for the whole interval.
    let m = state(1.2, -0.8, 0.5, tilt_for(0.95), 0.0);
    assert_eq!(bob().command(&m, false).unwrap().jet_rule, JetRule::Rule5c);
    let c = with_horizon().command(&m, false).unwrap();
    assert_eq!(
        (c.jets, c.jet_rule),
        (JetAllocation::Translation { direction: -1.0 }, JetRule::TerminalInhibit)
    );
    // Translation has no torque: kept as it is.
    let m = state(1.2, -0.8, 0.5, 0.0, 0.0);
    let c = with_horizon().command(&m, false).unwrap();
    assert_eq!(c.jets, JetAllocation::Translation { direction: -1.0 });
}

#[test]
fn terminal_jet_horizon_leaves_earlier_intervals_alone() {
    // 5 m up at 0.8 m/s: touchdown is >= 2 s away whatever the engine does.
    for (h, v_r, was_on) in [(5.0, -0.8, false), (5.0, -0.8, true), (40.0, -1.0, true), (1.5, 0.5, false)] {
        let m = state(h, v_r, 0.0, tilt_for(0.95), 0.01);
        assert_eq!(
            with_horizon().command(&m, was_on).unwrap(),
            bob().command(&m, was_on).unwrap(),
            "h {h} v_r {v_r}"
        );
    }
    // Horizon 0 is the paper's rule, even on the ground's doorstep.
    let m = state(0.96, -0.8, 0.0, tilt_for(0.95), 0.01);
    assert_eq!(bob().command(&m, false).unwrap().jet_rule, JetRule::Rule5a);
}

#[test]
fn terminal_jet_horizon_sees_a_dip_between_its_ends() {
    // 0.97 m descending at 0.5 m/s with the engine on (held by 6(b)): the braking parabola dips to
    // ~0.946 m after ~0.1 s and climbs back to ~1.18 m by 0.4 s; touchdown is inside the window
    // though both ends are above 0.95 m.
    let m = state(0.97, -0.5, 0.0, 0.0, 0.01);
    let c = with_horizon().command(&m, true).unwrap();
    assert!(c.main_engine_on, "{:?}", c.main_rule);
    let a = T / MASS - g_at(0.97);
    let at = |t: f64| 0.97 - 0.5 * t + 0.5 * a * t * t;
    assert!(at(0.4) > H_TD && at(0.5 / a) < H_TD, "{} {}", at(0.4), at(0.5 / a));
    assert_eq!(c.jet_rule, JetRule::TerminalInhibit);
    // A shorter horizon that ends before the dip does not inhibit.
    let short = BangOffBang::with_params(BangOffBangParams {
        terminal_jet_horizon: 0.02,
        ..BangOffBangParams::paper_rules()
    })
    .unwrap();
    assert!(at(0.02) > H_TD);
    assert_ne!(short.command(&m, true).unwrap().jet_rule, JetRule::TerminalInhibit);
}

// ---------------------------------------------------------------- knowledge margin: final coast

/// The knowledge margin of the error budget's flight software, with or without the final coast.
fn with_margin(final_coast: bool) -> BangOffBang {
    let knowledge = gnc_core::KnowledgeMargin {
        sigmas: 4.0,
        altitude: 0.028,
        altitude_rel: 1.4e-3,
        velocity: 0.022,
        velocity_rel: 1.4e-4,
        final_coast,
        ..gnc_core::KnowledgeMargin::OFF
    };
    BangOffBang::with_params(BangOffBangParams { knowledge, ..BangOffBangParams::default() }).unwrap()
}

#[test]
fn the_final_coast_keeps_the_engine_off_a_few_decimetres_up() {
    // 0.1 m above touchdown, descending at 0.3 m/s, engine off. The burn's prediction puts s
    // above the shifted window and the margin turns the engine on (6c: the vehicle would climb
    // and hover); a free fall from here lands at sqrt(0.09 + 2 g 0.1) = 0.64 m/s, inside
    // 0.995 m/s with the margin 2 k (g sigma_h + |v| sigma_v) = 0.42 (m/s)^2, so the final
    // coast keeps it off.
    let m = state(H_TD + 0.1, -0.3, 0.0, 0.0, 0.0);
    let hover = with_margin(false).command(&m, false).unwrap();
    assert!(hover.main_engine_on && hover.main_rule == MainEngineRule::Rule6c, "{hover:?}");
    let coast = with_margin(true).command(&m, false).unwrap();
    assert!(!coast.main_engine_on);
    assert_eq!(coast.main_rule, MainEngineRule::Rule6a);
    // Higher up the free fall would be hard: the rule does not act (the burn decides).
    let high = state(H_TD + 0.6, -0.3, 0.0, 0.0, 0.0);
    assert_eq!(
        with_margin(true).command(&high, false).unwrap().main_engine_on,
        with_margin(false).command(&high, false).unwrap().main_engine_on
    );
    let c = 0.09 + 2.0 * g_at(0.6) * 0.6;
    assert!(c + 2.0 * 4.0 * (g_at(0.6) * 0.028 + 0.3 * 0.022) > 1.0, "the fall from 0.6 m is outside");
    // Off by default: the same decision as without the rule, bit for bit.
    assert!(!BangOffBangParams::default().knowledge.final_coast);
}

// ---------------------------------------------------------------- the site hold's hover

/// The hover of model §13.5 (`hover_command`) on a vertical body with the engine's 30 ms and
/// 20 ms delays, flown on the exact vertical dynamics (constant g and mass, thrust T while the
/// engine burns, the delays applied to each switch) at the 0.2 s decisions: from 50 m at rest it
/// settles on the 40 m hold and stays within 1 m of it for two minutes, never below 38.5 m, the
/// engine on for g m / T of the time (within 5%); tilted with eta_M >= 0 the engine stays off
/// (step 6's tilt rule first); a hold at or below the touchdown altitude is refused by name.
#[test]
fn the_hover_holds_the_altitude_in_a_limit_cycle() {
    let params = BangOffBangParams { ignition_delay: 0.03, shutdown_delay: 0.02, ..*bob().params() };
    let b = BangOffBang::new(params, T, MU, R_M, H_TD, OMEGA).unwrap();
    let hold = 40.0;
    let (mut h, mut v, mut on) = (50.0, 0.0, false);
    let g = g_at(hold);
    let (dt, n) = (1e-3, 200);
    let (mut burn, mut lowest, mut worst) = (0.0, f64::INFINITY, 0.0f64);
    let mut thrusting = false;
    for k in 0..900 {
        let cmd = b.hover_command(&state(h, v, 0.0, 0.0, 0.0), on, 0.0, hold).unwrap();
        let switch_at = if cmd.main_engine_on == on {
            usize::MAX
        } else if cmd.main_engine_on {
            30
        } else {
            20
        };
        on = cmd.main_engine_on;
        for i in 0..n {
            if i == switch_at {
                thrusting = on;
            }
            let a = if thrusting { T / MASS } else { 0.0 } - g;
            h += v * dt + 0.5 * a * dt * dt;
            v += a * dt;
            if k >= 300 {
                burn += if thrusting { dt } else { 0.0 };
            }
        }
        lowest = lowest.min(h);
        if k >= 300 {
            worst = worst.max((h - hold).abs());
        }
    }
    assert!(lowest > 38.5 && worst < 1.0, "lowest {lowest} m, worst {worst} m from the hold");
    let duty = burn / (600.0 * 0.2);
    let expected = g * MASS / T;
    assert!((duty / expected - 1.0).abs() < 0.05, "duty {duty} vs {expected}");

    let tilted = b.hover_command(&state(40.0, 0.0, 1.0, tilt_for(0.8), 0.0), true, 0.0, hold).unwrap();
    assert!(tilted.eta_m >= 0.0 && !tilted.main_engine_on && tilted.main_rule == MainEngineRule::Rule6a);
    let err = b.hover_command(&state(40.0, 0.0, 0.0, 0.0, 0.0), true, 0.0, H_TD).unwrap_err();
    assert_eq!(err.name, "hold_altitude");
}
