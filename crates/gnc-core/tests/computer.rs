//! The flight computer: sample scheduling rules of phase (a), the hysteresis memory of phase (b),
//! and the control cycle (adaptive torque, PWM with the modelled blow-down).

use gnc_core::PhaseASample;
use gnc_core::{
    BangOffBangParams, ControlParams, DescentMeasurement, FlightComputer, FlightComputerParams,
    MainEngineRule, PhaseAParams, Pwm, PwmParams, VehicleModel,
};

const R_M: f64 = 1_737_400.0;

fn periselenium() -> DescentMeasurement {
    DescentMeasurement {
        r: R_M + 15_000.0,
        xi: 0.0,
        v_r: 0.0,
        v_t: 1692.338352097378,
        psi: -std::f64::consts::FRAC_PI_2,
        psi_dot: 0.0,
        mass: 1283.0,
    }
}

#[test]
fn phase_a_solves_from_the_papers_guess_then_warm_and_keeps_the_last_solution() {
    let mut fc = FlightComputer::new(&FlightComputerParams::default()).unwrap();
    let m0 = periselenium();
    let first = match fc.phase_a_sample(0.0, &m0).unwrap() {
        PhaseASample::Solved(a) => a,
        other => panic!("{other:?}"),
    };
    assert_eq!((first.t_k, first.xi_k), (0.0, 0.0));
    assert!((first.solution.t_go() - 507.099_471_251_831).abs() < 1e-6 * 507.0, "{first:?}");
    // Five seconds later on the predicted (flat) trajectory: a warm re-solve, few iterations,
    // the same end time.
    let p = gnc_core::FlatProblem::new(
        m0.r,
        m0.v_r,
        m0.v_t,
        1.596532244610463,
        first_a(),
        R_M + 50.0,
        2.6617e-6 * R_M,
    )
    .unwrap();
    let s5 = first.solution.as_flat().unwrap().state(&p, 5.0);
    let m5 =
        DescentMeasurement { r: s5.x, v_r: s5.vx, v_t: s5.vy, mass: 1283.0 - 5.0 * 4730.0 / 3000.0, ..m0 };
    let second = match fc.phase_a_sample(5.0, &m5).unwrap() {
        PhaseASample::Solved(a) => a,
        other => panic!("{other:?}"),
    };
    assert!(second.solution.iterations() <= 4, "{second:?}");
    assert!((second.end_time() - first.end_time()).abs() < 5.0, "{second:?} vs {first:?}");
    // The attitude command follows the closed form in its frozen frame.
    let cmd = fc.attitude_command(7.5, &m5, false);
    let expected = second.solution.attitude_command(second.xi_k, 2.5);
    assert_eq!(cmd, expected);
    // A sample with less than dt_a to go keeps the solution in force (model §3.1).
    let late = second.end_time() - 4.0;
    match fc.phase_a_sample(late, &m5).unwrap() {
        PhaseASample::Kept(a) => assert_eq!(a, second),
        other => panic!("{other:?}"),
    }
}

fn first_a() -> f64 {
    gnc_core::mean_thrust_acceleration(4730.0, 1283.0, 3000.0, 5.0).unwrap()
}

#[test]
fn phase_b_remembers_the_engine_command_for_its_hysteresis() {
    let mut fc = FlightComputer::new(&FlightComputerParams::default()).unwrap();
    // Vertical, 5 m up, falling at 10 m/s: even braking from the next sample it lands at about
    // -9.3 m/s, below v_r,th: on by 6(c). Then 1 m up at -0.5 m/s (the coast lands at -0.64 m/s,
    // inside the window): the engine stays as it was, on by 6(b) after on, off by 6(a) after an
    // off decision (6(d): climbing).
    let vertical = |h: f64, v_r: f64| DescentMeasurement {
        r: R_M + h,
        xi: 0.2,
        v_r,
        v_t: 2.6617e-6 * (R_M + h),
        psi: 0.2,
        psi_dot: 0.0,
        mass: 700.0,
    };
    let c = fc.phase_b_sample(&vertical(5.0, -10.0)).unwrap();
    assert_eq!((c.main_engine_on, c.main_rule), (true, MainEngineRule::Rule6c));
    let c = fc.phase_b_sample(&vertical(1.0, -0.5)).unwrap();
    assert_eq!(c.main_rule, MainEngineRule::Rule6b);
    assert!(c.main_engine_on);
    let c = fc.phase_b_sample(&vertical(20.0, 1.0)).unwrap();
    assert_eq!((c.main_engine_on, c.main_rule), (false, MainEngineRule::Rule6d));
    let c = fc.phase_b_sample(&vertical(1.0, -0.5)).unwrap();
    assert_eq!((c.main_engine_on, c.main_rule), (false, MainEngineRule::Rule6a));
    // Phase (b) commands the local vertical.
    let cmd = fc.attitude_command(100.0, &vertical(10.0, -1.0), true);
    assert_eq!(cmd.psi, 0.2);
    assert_eq!(cmd.psi_ddot, 0.0);
}

#[test]
fn a_control_cycle_modulates_the_adaptive_torque_with_the_modelled_blow_down() {
    let params = FlightComputerParams::default();
    let mut fc = FlightComputer::new(&params).unwrap();
    let mut m = periselenium();
    m.psi += 0.01; // 0.01 rad off a vertical command in phase (b)
    m.xi = 0.0;
    let t = 1000.0;
    let out = fc.control_cycle(t, &DescentMeasurement { psi: 0.01, ..m }, true);
    // z = -beta0 e - beta1 e' with e = 0.01, e' = -v_t / r: M_c = 819 z.
    let e_dot = -m.v_t / m.r;
    let z = -16.0 * 0.01 - 5.6 * e_dot;
    assert!((out.torque - 819.0 * z).abs() < 1e-9 * 819.0, "{out:?}");
    let f_sj = 200.0 * (-t / 7027.0f64).exp();
    assert_eq!(out.pulse, Pwm::default().modulate(out.torque, f_sj));
    // With anti-windup a saturated command leaves the estimates alone; without, it adapts.
    let big = DescentMeasurement { psi: 1.0, ..m };
    let before = fc.inertia_estimates();
    assert_ne!(before, (819.0, 0.0), "the unsaturated cycle adapted");
    fc.control_cycle(t, &big, true);
    assert_eq!(fc.inertia_estimates(), before);
    let mut plain = FlightComputer::new(&FlightComputerParams {
        control: ControlParams { freeze_adaptation_when_saturated: false, ..params.control },
        ..params
    })
    .unwrap();
    plain.control_cycle(t, &big, true);
    assert_ne!(plain.inertia_estimates(), (819.0, 0.0));
}

#[test]
fn the_inertia_estimate_is_projected_onto_its_mass_scaled_bounds() {
    // A vehicle at 700 kg: the mass-scaled nominal inertia is 819 * 700 / 1283 = 446.8 kg m^2,
    // and the estimate, starting at 819, is put on the upper bound 1.3 * 446.8 before the
    // cycle's torque is computed; then a lower bound above the estimate lifts it.
    let mut params = FlightComputerParams::default();
    params.control.inertia_estimate_max = 1.3;
    let mut fc = FlightComputer::new(&params).unwrap();
    let m = DescentMeasurement {
        r: R_M + 40.0,
        v_r: -2.0,
        v_t: 4.6,
        psi: 0.0,
        psi_dot: 0.0,
        mass: 700.0,
        xi: 0.0,
    };
    let nominal = 819.0 * 700.0 / 1283.0;
    let out = fc.control_cycle(300.0, &m, true);
    let (j, _) = fc.inertia_estimates();
    assert!(j <= 1.3 * nominal * (1.0 + 1e-12), "{j} vs {}", 1.3 * nominal);
    // The torque used the projected estimate (Eq. 21 with Jh = 1.3 * nominal, psi' = 0).
    let mut unbounded = FlightComputer::new(&FlightComputerParams::default()).unwrap();
    let free = unbounded.control_cycle(300.0, &m, true);
    assert!(
        (out.torque / free.torque - 1.3 * nominal / 819.0).abs() < 1e-12,
        "{} {}",
        out.torque,
        free.torque
    );
    params.control.inertia_estimate_min = 2.0;
    params.control.inertia_estimate_max = 0.0;
    let mut lifted = FlightComputer::new(&params).unwrap();
    let m_full = DescentMeasurement { mass: 1283.0, ..m };
    lifted.control_cycle(0.0, &m_full, true);
    assert!(lifted.inertia_estimates().0 >= 2.0 * 819.0 * (1.0 - 1e-12));
    // Off (both 0, the default): the paper's unbounded law, bit for bit.
    let mut off = FlightComputer::new(&FlightComputerParams::default()).unwrap();
    assert_eq!(off.control_cycle(300.0, &m, true), free);
}

#[test]
fn the_engine_delays_phase_b_uses_follow_the_accelerometer() {
    let mut params = FlightComputerParams::default();
    params.phase_b.ignition_delay = 0.03;
    params.phase_b.shutdown_delay = 0.02;
    let m = DescentMeasurement { mass: 1283.0, ..periselenium() };
    let f_on = 4730.0 / 1283.0;
    // Off: samples change nothing, and without the thrust estimator the accelerometer is unused.
    let mut fc = FlightComputer::new(&params).unwrap();
    assert!(!fc.uses_accelerometer());
    fc.accelerometer_sample(0.5 * f_on, &m);
    assert_eq!(fc.engine_delays(), (0.03, 0.02));
    // On: the ignition at t = 0 (half the first cycle without thrust) gives 50 ms.
    params.delay_estimation.enabled = true;
    params.delay_estimation.prior_weight = 1e-9;
    let mut fc = FlightComputer::new(&params).unwrap();
    assert!(fc.uses_accelerometer());
    fc.accelerometer_sample(0.5 * f_on, &m);
    let (ignition, shutdown) = fc.engine_delays();
    assert!((ignition - 0.05).abs() < 1e-9, "{ignition}");
    assert_eq!(shutdown, 0.02);
    // Phase (b) needs the identified delays below its dt: a duty cycle longer than dt_b is named.
    params.pwm.duty_cycle = 0.4;
    params.pwm.min_on_time = 0.01;
    assert_eq!(FlightComputer::new(&params).unwrap_err().name, "duty_cycle");
}

#[test]
fn bad_parameters_are_named() {
    let p = FlightComputerParams::default();
    let err = |q: FlightComputerParams| FlightComputer::new(&q).unwrap_err().name;
    assert_eq!(
        err(FlightComputerParams { vehicle: VehicleModel { thrust: 0.0, ..p.vehicle }, ..p }),
        "thrust"
    );
    assert_eq!(err(FlightComputerParams { phase_a: PhaseAParams { dt: f64::NAN, ..p.phase_a }, ..p }), "dt");
    let flat = gnc_core::FlatSolverSettings { thetaf_guess_deg: 80.0, ..p.phase_a.flat };
    assert_eq!(
        err(FlightComputerParams { phase_a: PhaseAParams { flat, ..p.phase_a }, ..p }),
        "flat.thetaf_guess_deg"
    );
    let control = ControlParams { inertia_estimate_factor: -1.0, ..p.control };
    assert_eq!(err(FlightComputerParams { control, ..p }), "inertia_estimate_factor");
    let control = ControlParams { inertia_estimate_min: 1.2, inertia_estimate_max: 1.1, ..p.control };
    assert_eq!(err(FlightComputerParams { control, ..p }), "inertia_estimate_min");
    let control = ControlParams { inertia_estimate_max: -1.0, ..p.control };
    assert_eq!(err(FlightComputerParams { control, ..p }), "inertia_estimate_max");
    let delay_estimation = gnc_core::DelayEstimationParams { enabled: true, prior_weight: 0.0 };
    assert_eq!(err(FlightComputerParams { delay_estimation, ..p }), "prior_weight");
    assert_eq!(err(FlightComputerParams { vehicle: VehicleModel { mass: -1.0, ..p.vehicle }, ..p }), "mass");
    assert_eq!(
        err(FlightComputerParams { phase_b: BangOffBangParams { v_r_guard: -1.0, ..p.phase_b }, ..p }),
        "v_r_guard"
    );
    assert_eq!(
        err(FlightComputerParams { pwm: PwmParams { min_on_time: 1.0, ..p.pwm }, ..p }),
        "min_on_time"
    );
    // The paper's literal rules differ from the default in exactly this project's departures.
    let paper = FlightComputerParams::paper_rules();
    assert_eq!(paper.phase_b, BangOffBangParams::paper_rules());
    assert!(!paper.control.freeze_adaptation_when_saturated && p.control.freeze_adaptation_when_saturated);
    assert_eq!(FlightComputerParams { phase_b: p.phase_b, control: p.control, ..paper }, p);
}

/// A site 5 m short of xi = 0 at t = 0, turning with the Moon, with the default site laws.
fn site_target() -> gnc_core::SiteTarget {
    use gnc_core::{AlongTrackParams, FlatSiteGuidance, FlatSiteSettings, PhaseASite, SiteHoldParams};
    let site = PhaseASite {
        xi_0: -5.0 / R_M,
        rate: gnc_core::constants::moon::ROTATION_RATE,
        flat_site: FlatSiteGuidance::new(FlatSiteSettings::default()),
    };
    gnc_core::SiteTarget {
        site,
        horizon: 40.0,
        hold: SiteHoldParams::default(),
        along_track: AlongTrackParams::default(),
        ignition: gnc_core::IgnitionParams::default(),
    }
}

/// A flight computer with a site 5 m short of a vehicle hovering vertical at 30 m (model §13.5).
fn site_hold_case() -> (FlightComputer, DescentMeasurement) {
    let omega = gnc_core::constants::moon::ROTATION_RATE;
    let r = R_M + 30.0;
    let m = DescentMeasurement { r, xi: 0.0, v_r: -1.0, v_t: omega * r, psi: 0.0, psi_dot: 0.0, mass: 700.0 };
    let fc = FlightComputer::new(&FlightComputerParams::default()).unwrap().with_site(site_target()).unwrap();
    (fc, m)
}

/// Phase (b) with a site tracks v_ref = -sat(e / tau, v_max): a vertical vehicle at rest 5 m
/// beyond the site translates back towards it (step 5(b), the force along -t_hat), where the
/// free-range rule (v_t,R = 0 within the tolerance, 5(a)) gives the jets to attitude; the flight software's
/// along-track estimate is the fix, and time running backwards is an error naming `t`.
#[test]
fn phase_b_with_a_site_translates_towards_it() {
    use gnc_core::JetAllocation;
    let (mut fc, m) = site_hold_case();
    let free = FlightComputer::new(&FlightComputerParams::default()).unwrap().phase_b_sample(&m).unwrap();
    assert_eq!(free.jets, JetAllocation::Attitude);
    let held = fc.phase_b_sample_at(0.0, &m).unwrap();
    assert_eq!(held.jets, JetAllocation::Translation { direction: -1.0 });
    let e = fc.site_error_estimate().unwrap();
    assert!((e - 5.0).abs() < 1e-6, "{e}");
    // A vehicle already moving back at the reference speed, -1.25 m/s (5 m / 4 s): nothing to do.
    let omega = gnc_core::constants::moon::ROTATION_RATE;
    let moving = DescentMeasurement { v_t: (omega - 1.25 / R_M) * m.r, ..m };
    let c = fc.phase_b_sample_at(0.2, &moving).unwrap();
    assert_ne!(c.jets, JetAllocation::Translation { direction: -1.0 }, "{c:?}");
    assert_eq!(fc.phase_b_sample_at(0.1, &m).unwrap_err().name, "t");
    assert_eq!(fc.phase_b_sample_at(f64::NAN, &m).unwrap_err().name, "t");
}

/// Without a site, `phase_b_sample_at` commands as `phase_b_sample`, at any time the clock
/// accepts; and a reference of 0 is the paper's step 5 bit for bit.
#[test]
fn phase_b_without_a_site_commands_as_phase_b_sample() {
    let (_, m) = site_hold_case();
    let mut a = FlightComputer::new(&FlightComputerParams::default()).unwrap();
    let mut b = a.clone();
    for (i, v_t) in [0.0, 0.2, -0.3, 1.0].into_iter().enumerate() {
        let m = DescentMeasurement { v_t: m.v_t + v_t, psi: 0.01 * i as f64, ..m };
        assert_eq!(a.phase_b_sample(&m).unwrap(), b.phase_b_sample_at(1e6 + i as f64, &m).unwrap());
    }
    assert_eq!(b.site_error_estimate(), None);
    let bob = gnc_core::BangOffBang::default();
    assert_eq!(bob.command(&m, true).unwrap(), bob.command_with_reference(&m, true, 0.0).unwrap());
    assert_eq!(bob.command_with_reference(&m, true, f64::NAN).unwrap_err().name, "v_ref");
}

/// Every timed sample refuses a time that is not finite, negative, past `MAX_TIME` (1e300
/// would turn the site by 1e294 rad) or before the last call's, naming `t`, and a refused call
/// leaves the flight computer as it was: the samples after it are those of a computer that
/// never saw it, to the bit. A site with a non-finite angle or rate is refused naming the field.
#[test]
fn a_refused_time_leaves_the_flight_computer_as_it_was() {
    use gnc_core::{MAX_TIME, PhaseASite, SiteTarget};
    let (site_fc, m) = site_hold_case();
    let mut clean = FlightComputer::new(&FlightComputerParams::default()).unwrap();
    let mut poked = clean.clone();
    let p = periselenium();
    let bad = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 1e300, MAX_TIME * 2.0, -1.0];
    let mut last = None;
    for t in [0.0, 5.0, 10.0] {
        for b in bad.into_iter().chain(last.map(|l: f64| l - 1e-3)) {
            match poked.phase_a_sample(b, &p) {
                Err(gnc_core::GuidanceError::InvalidInput(e)) => assert_eq!(e.name, "t", "{b}"),
                other => panic!("t = {b}: {other:?}"),
            }
        }
        assert_eq!(poked.phase_a_sample(t, &p).unwrap(), clean.phase_a_sample(t, &p).unwrap());
        last = Some(t);
    }
    // The site path: the coast, phase (b) with its estimate.
    let mut clean = site_fc.clone();
    let mut poked = site_fc;
    let mut last = None;
    for t in [0.0, 0.2, 0.4] {
        for b in bad.into_iter().chain(last.map(|l: f64| l - 0.1)) {
            assert_eq!(poked.phase_b_sample_at(b, &m).unwrap_err().name, "t", "{b}");
        }
        assert_eq!(poked.phase_b_sample_at(t, &m).unwrap(), clean.phase_b_sample_at(t, &m).unwrap());
        assert_eq!(poked.site_error_estimate(), clean.site_error_estimate());
        last = Some(t);
    }
    let mut coast = site_hold_case().0;
    for b in bad {
        assert_eq!(coast.coast_sample(b, &p).unwrap_err().name, "t", "{b}");
    }
    coast.coast_sample(5.0, &p).unwrap();
    assert_eq!(coast.coast_sample(4.0, &p).unwrap_err().name, "t");
    let target = |xi_0: f64, rate: f64| SiteTarget {
        site: PhaseASite { xi_0, rate, ..site_target().site },
        ..site_target()
    };
    let fresh = || FlightComputer::new(&FlightComputerParams::default()).unwrap();
    assert_eq!(fresh().with_site(target(f64::NAN, 0.0)).unwrap_err().name, "site_xi_0");
    assert_eq!(fresh().with_site(target(0.0, f64::INFINITY)).unwrap_err().name, "site_rate");
}

/// The modes of the descent's timeline (`gnc_core::computer`): phase (a) from the start without
/// a site, the coast with one; phase (b)'s first sample with a site 5 m off hovers, and the
/// hover ends once the estimate, its sigma and the rate relative to the site are within their
/// bounds with the body vertical; without a site phase (b) never hovers.
#[test]
fn the_modes_follow_the_timeline() {
    use gnc_core::Mode;
    let mut free = FlightComputer::new(&FlightComputerParams::default()).unwrap();
    assert_eq!(free.mode(), Mode::PhaseA);
    assert!(matches!(free.phase_a_sample(0.0, &periselenium()).unwrap(), PhaseASample::Solved(_)));
    assert_eq!(free.mode(), Mode::PhaseA);
    let (mut fc, m) = site_hold_case();
    free.phase_b_sample_at(0.0, &m).unwrap();
    assert_eq!(free.mode(), Mode::PhaseB);
    assert_eq!(fc.mode(), Mode::Coast);
    fc.phase_b_sample_at(0.0, &m).unwrap();
    assert_eq!((fc.mode(), fc.hover_duration(0.0)), (Mode::Hover, Some(0.0)));
    // At rest over the site (the Moon's rotation), vertical: the fixes pull the estimate in.
    let omega = gnc_core::constants::moon::ROTATION_RATE;
    let mut t = 0.0;
    while fc.mode() == Mode::Hover && t < 60.0 {
        t += 0.2;
        let over = DescentMeasurement { xi: -5.0 / R_M + omega * t, ..m };
        fc.phase_b_sample_at(t, &over).unwrap();
    }
    assert_eq!(fc.mode(), Mode::PhaseB, "still hovering after {t} s");
    let hovered = fc.hover_duration(t).unwrap();
    assert!(hovered > 0.0 && hovered < 60.0, "{hovered}");
    assert_eq!(
        [Mode::Coast, Mode::Raise, Mode::PhaseA, Mode::Hover, Mode::PhaseB].map(Mode::name),
        ["coast", "raise", "phase_a", "hover", "phase_b"]
    );
}
