//! Invariants of a flown descent: mass bookkeeping, the phase change, the nominal descent against
//! the point-mass reference, and convergence under step halving.

mod pinned;

use lander_sim::reference::point_mass_phase_a;
use lander_sim::{Config, InitialState, RunRecord, dispersed_initial, fly};
use pinned::Pinned;

fn flown(cfg: &Config, initial: InitialState) -> RunRecord {
    fly(cfg, 0, initial, false).unwrap().record
}

#[test]
fn propellant_used_equals_the_integral_of_the_flows() {
    let cfg = Config::default();
    let initials =
        [InitialState::nominal(&cfg), dispersed_initial(&cfg, 1, 0, 1.0), dispersed_initial(&cfg, 1, 1, 2.0)];
    for initial in initials {
        let r = flown(&cfg, initial);
        let main = r.main_burn_time * cfg.vehicle.thrust / cfg.vehicle.main_exhaust_velocity;
        let integral = main + r.jet_propellant_kg;
        let rel = (r.propellant_kg - integral).abs() / r.propellant_kg;
        assert!(rel < 1e-9, "propellant {} vs integral of flows {integral} (rel {rel:e})", r.propellant_kg);
        assert!(r.jet_propellant_kg > 0.5 && r.jet_propellant_kg < 20.0, "{}", r.jet_propellant_kg);
        // The main engine burns throughout phase (a) and only part of phase (b).
        let pc = r.phase_change.expect("phase (a) ends");
        assert!(r.main_burn_time >= pc.time - 1e-9 && r.main_burn_time <= r.end_time + 1e-9);
    }
}

/// The nominal descent, deterministic: the point-mass reference of phase (a) (guidance alone,
/// perfect attitude) meets its end conditions, and its values and those of the full model
/// (attitude dynamics, PWM, J2) are pinned in `tests/data/pinned/nominal_descent.json`
/// (`LANDER_BLESS=1 cargo test -p lander-sim --test invariants` rewrites it).
#[test]
fn nominal_descent_against_the_point_mass_reference() {
    let mut pinned = Pinned::open("nominal_descent");
    let mut no_j2 = Config::default();
    no_j2.moon.j2 = 0.0;
    let cfg = Config::default();
    for (name, c) in [("no J2", &no_j2), ("J2", &cfg)] {
        let reference = point_mass_phase_a(c, InitialState::nominal(c)).unwrap().unwrap();
        if name == "no J2" {
            // Flat guidance (model §3.1) targets the hover point 50 m up at rest: without J2,
            // which its gravity model leaves out, the point mass ends there to its accuracy.
            assert!(
                (reference.altitude - 50.0).abs() < 0.1,
                "the point mass ends at {} m",
                reference.altitude
            );
            assert!(reference.v_r.abs() < 0.1 && reference.v_t_rel.abs() < 0.1, "{reference:?}");
        }
        pinned.check(&format!("point mass ({name}) duration"), reference.duration);
        pinned.check(&format!("point mass ({name}) altitude"), reference.altitude);
        pinned.check(&format!("point mass ({name}) v_r"), reference.v_r);
        pinned.check(&format!("point mass ({name}) v_t_rel"), reference.v_t_rel);
        pinned.check(&format!("point mass ({name}) mass"), reference.mass);
    }

    // The full model lands softly; phase (b) follows phase (a).
    let r = flown(&cfg, InitialState::nominal(&cfg));
    assert!(r.success, "{:?}", r.failure);
    let pc = r.phase_change.unwrap();
    let td = r.touchdown.unwrap();
    assert!(
        td.time_of_flight_s > pc.time,
        "touchdown at {} s, phase change at {} s",
        td.time_of_flight_s,
        pc.time
    );
    pinned.check("phase (a) duration", pc.time);
    pinned.check("phase (a) end altitude", pc.altitude);
    pinned.check("phase (a) end v_r", pc.v_r);
    pinned.check("phase (a) end v_t_rel", pc.v_t_rel);
    pinned.check("time of flight", td.time_of_flight_s);
    pinned.check("touchdown v_r", td.v_r);
    pinned.check("touchdown v_t_rel", td.v_t_rel);
    pinned.check("propellant", r.propellant_kg);
    pinned.finish();
}

/// The default step was chosen by this study (docs/results.md, "Integration step"): halving it leaves the
/// touchdown velocities of the paper's campaign within 1 mm/s, except where a discrete decision
/// of the flight software flips. The attitude loop limit-cycles with torque commands near the PWM
/// threshold M_min, so a difference of 1e-8 rad can add or drop a 10 ms pulse; after that the two
/// runs are different (equally valid) descents. With the defaults no run of seed 1 does, as
/// docs/results.md states: the test asserts exactly that, so a change that makes any run
/// step-sensitive fails here.
#[test]
fn halving_the_step_changes_touchdown_velocities_by_less_than_a_millimetre_per_second() {
    let cfg = Config::default();
    let mut half = cfg.clone();
    half.integrator.max_step = cfg.integrator.max_step / 2.0;
    let mut diffs = Vec::new();
    let mut flips = Vec::new();
    for i in 0..100 {
        let initial = dispersed_initial(&cfg, 1, i, 1.0);
        let a = flown(&cfg, initial).touchdown.unwrap();
        let b = flown(&half, initial).touchdown.unwrap();
        let mut d = (a.v_r - b.v_r).abs().max((a.v_t_rel - b.v_t_rel).abs());
        for (pa, pb) in a.pads.iter().zip(&b.pads) {
            d = d.max((pa.v_r - pb.v_r).abs()).max((pa.v_t_rel - pb.v_t_rel).abs());
        }
        if d >= 1e-3 {
            flips.push(i);
        }
        diffs.push(d);
    }
    diffs.sort_by(f64::total_cmp);
    assert!(flips.is_empty(), "runs beyond 1 mm/s: {flips:?}");
    assert!(diffs[50] < 2e-5, "median change {:e} m/s", diffs[50]);
    assert!(diffs[90] < 1e-4, "90th percentile change {:e} m/s", diffs[90]);
}

#[test]
fn touchdown_is_located_to_better_than_a_millimetre() {
    let cfg = Config::default();
    let f = fly(&cfg, 0, InitialState::nominal(&cfg), true).unwrap();
    let last = f.history.unwrap().last().copied().unwrap();
    assert!((last.altitude - cfg.vehicle.cm_height).abs() < 1e-3, "touchdown altitude {}", last.altitude);
    assert!((last.t - f.record.touchdown.unwrap().time_of_flight_s).abs() < 1e-12);
}

#[test]
fn a_history_is_ordered_and_switch_instants_are_exact() {
    let cfg = Config::default();
    let f = fly(&cfg, 0, dispersed_initial(&cfg, 1, 5, 1.0), true).unwrap();
    let h = f.history.unwrap();
    assert!(h.windows(2).all(|w| w[1].t >= w[0].t), "time goes forward");
    // Every torque pulse of phase (a) starts on the 0.1 s control grid.
    let dc = cfg.pwm.duty_cycle;
    let mut pulses = 0;
    for w in h.windows(2) {
        if w[0].phase == 0 && w[1].phase == 0 && w[1].jet_mode.abs() == 1 && w[0].jet_mode == 0 {
            // The step ending at w[1] is the first step of a pulse: it began on the grid.
            let start = w[0].t;
            assert!(((start / dc).round() * dc - start).abs() < 1e-9, "pulse starts at {start}");
            pulses += 1;
        }
    }
    assert!(pulses > 10, "{pulses} pulses");
    assert!(h.iter().all(|r| r.altitude.is_finite() && r.mass.is_finite()));
}

/// Why the anti-windup of the adaptation is on by default: in run 6265 of seed 1 the plain law
/// (paper Eq. 22) integrates the saturated start of phase (b) into the estimate of J_z, which
/// ends 3.5 times the true inertia; the over-gained loop then limit-cycles with full PWM pulses
/// and touches down turning at 2.5 deg/s. Frozen while saturated, the estimate stays at its
/// initial 819 kg m^2 (model §9) and the run lands softly.
#[test]
fn anti_windup_keeps_the_inertia_estimate_and_the_touchdown_rate_in_bounds() {
    let cfg = Config::default();
    let mut plain = cfg.clone();
    plain.control.freeze_adaptation_when_saturated = false;
    let initial = dispersed_initial(&cfg, 1, 6265, 1.0);
    let p = flown(&plain, initial);
    assert!(p.inertia_estimate > 3.0 * p.inertia, "{} vs true {}", p.inertia_estimate, p.inertia);
    assert!(p.touchdown.unwrap().rate_deg_s.abs() > 2.0);
    assert!(!p.success);
    let a = flown(&cfg, initial);
    assert!(a.success, "{:?}", a.failure);
    assert!((a.inertia_estimate - cfg.vehicle.inertia_zz).abs() < 0.01 * cfg.vehicle.inertia_zz);
}

/// Why torque pulses end 0.4 s before the predicted touchdown: in run 245 of seed 1, without
/// the terminal horizon, the PWM dead zone lets the command build up until a pulse fires 1 ms
/// before contact, after the last guidance decision; the rate jumps from -0.07 to +0.43 deg/s
/// and pad 3, 1 m off the axis, lands at -1.0006 m/s. With the horizon the rate the last
/// decisions used is the rate at touchdown, and all four pads land inside [-1, 0].
#[test]
fn terminal_jet_horizon_keeps_the_pads_inside_the_envelope() {
    let cfg = Config::default();
    let mut plain = cfg.clone();
    plain.phase_b.terminal_jet_horizon = 0.0;
    let initial = dispersed_initial(&cfg, 1, 245, 1.0);
    let p = flown(&plain, initial);
    assert!(!p.success);
    let td = p.touchdown.unwrap();
    assert!(td.v_r >= -1.0, "the centre of mass itself lands inside: {}", td.v_r);
    assert!(td.pads.iter().any(|pad| pad.v_r < -1.0), "{:?}", td.pads);
    assert!(td.rate_deg_s.abs() > 0.3, "{}", td.rate_deg_s);
    let a = flown(&cfg, initial);
    assert!(a.success, "{:?}", a.failure);
    let td = a.touchdown.unwrap();
    assert!(td.pads.iter().all(|pad| (-1.0..=0.0).contains(&pad.v_r)), "{:?}", td.pads);
}
