//! The C interface called as C calls it: status codes instead of panics, the field at fault
//! named, NULL pointers refused before any work, and the same bits as gnc-core.

use std::ffi::CStr;
use std::ptr::{null, null_mut};

use gnc_core::PhaseASample;
use gnc_core::{DescentMeasurement, FlatGuidance, FlatProblem, FlightComputer, FlightComputerParams};
use gnc_core_c::*;

const R_M: f64 = 1_737_400.0;

fn last_field() -> String {
    // SAFETY: a valid C string, by the function's contract.
    unsafe { CStr::from_ptr(gnc_last_error_field()) }.to_string_lossy().into_owned()
}

fn defaults() -> GncParams {
    let mut p = std::mem::MaybeUninit::<GncParams>::uninit();
    // SAFETY: a writable GncParams.
    assert_eq!(unsafe { gnc_params_default(p.as_mut_ptr()) }, GncStatus::Ok);
    // SAFETY: written by gnc_params_default.
    unsafe { p.assume_init() }
}

fn create(p: &GncParams) -> Result<*mut GncFlightComputer, (GncStatus, String)> {
    let mut fc = null_mut();
    // SAFETY: valid pointers.
    match unsafe { gnc_fc_create(p, &mut fc) } {
        GncStatus::Ok => Ok(fc),
        status => {
            assert!(fc.is_null(), "no handle on failure");
            Err((status, last_field()))
        }
    }
}

fn periselenium() -> GncMeasurement {
    GncMeasurement {
        r: R_M + 15_000.0,
        xi: 0.0,
        v_r: 0.0,
        v_t: 1692.338352097378,
        psi: -std::f64::consts::FRAC_PI_2,
        psi_dot: 0.0,
        mass: 1283.0,
    }
}

fn rust(m: &GncMeasurement) -> DescentMeasurement {
    DescentMeasurement {
        r: m.r,
        xi: m.xi,
        v_r: m.v_r,
        v_t: m.v_t,
        psi: m.psi,
        psi_dot: m.psi_dot,
        mass: m.mass,
    }
}

#[test]
fn the_flight_computer_gives_gnc_cores_bits() {
    let fc = create(&defaults()).unwrap();
    let mut reference = FlightComputer::new(&FlightComputerParams::default()).unwrap();
    let m0 = periselenium();
    let mut a = std::mem::MaybeUninit::<GncPhaseAOutput>::uninit();
    // SAFETY: a live handle and valid pointers.
    assert_eq!(unsafe { gnc_fc_phase_a_sample(fc, 0.0, &m0, a.as_mut_ptr()) }, GncStatus::Ok);
    // SAFETY: written on OK.
    let a = unsafe { a.assume_init() };
    let PhaseASample::Solved(want) = reference.phase_a_sample(0.0, &rust(&m0)).unwrap() else { panic!() };
    let flat = want.solution.as_flat().unwrap();
    assert_eq!(a.solved, 1);
    assert_eq!(
        [a.t_go, a.lambda1, a.lambda3, a.residual].map(f64::to_bits),
        [flat.t_go, flat.lambda1, flat.lambda3, flat.residual].map(f64::to_bits)
    );
    assert_eq!((a.iterations, a.evaluations), (flat.iterations, flat.evaluations));
    // A few control cycles and a phase (b) sample, bit for bit.
    for k in 0..20 {
        let t = 0.1 * f64::from(k);
        let m = GncMeasurement { psi: m0.psi + 0.01 * f64::from(k), psi_dot: 0.02, ..m0 };
        let mut c = std::mem::MaybeUninit::<GncControlOutput>::uninit();
        // SAFETY: a live handle and valid pointers.
        assert_eq!(unsafe { gnc_fc_control_cycle(fc, t, &m, 0, c.as_mut_ptr()) }, GncStatus::Ok);
        // SAFETY: written on OK.
        let c = unsafe { c.assume_init() };
        let w = reference.control_cycle(t, &rust(&m), false);
        assert_eq!(c.torque.to_bits(), w.torque.to_bits());
        assert_eq!(c.psi_c.to_bits(), w.command.psi.to_bits());
        assert_eq!((c.pulse_on_time.to_bits(), c.pulse_sign), (w.pulse.on_time.to_bits(), w.pulse.sign));
    }
    let low =
        GncMeasurement { r: R_M + 30.0, xi: 0.2, v_r: -3.0, v_t: 4.7, psi: 0.2, psi_dot: 0.0, mass: 700.0 };
    let mut b = std::mem::MaybeUninit::<GncPhaseBOutput>::uninit();
    // SAFETY: a live handle and valid pointers.
    assert_eq!(unsafe { gnc_fc_phase_b_sample(fc, &low, b.as_mut_ptr()) }, GncStatus::Ok);
    // SAFETY: written on OK.
    let b = unsafe { b.assume_init() };
    let w = reference.phase_b_sample(&rust(&low)).unwrap();
    assert_eq!(b.main_engine_on, u8::from(w.main_engine_on));
    assert_eq!(
        [b.v_e1, b.v_ef, b.r11, b.eta_m].map(f64::to_bits),
        [w.v_e1, w.v_ef, w.r11, w.eta_m].map(f64::to_bits)
    );
    assert_eq!((b.attitude_fraction, b.direction), (w.jets.attitude_fraction(), w.jets.direction()));
    let mut bound = 0;
    // SAFETY: a live handle and a valid pointer.
    assert_eq!(unsafe { gnc_fc_max_phase_a_evaluations(fc, &mut bound) }, GncStatus::Ok);
    assert_eq!(bound, 6604);
    // SAFETY: a live handle, destroyed once; NULL is a no-op.
    unsafe {
        gnc_fc_destroy(fc);
        gnc_fc_destroy(null_mut());
    }
}

/// The error budget's flight software (thrust estimation, delay identification, knowledge
/// margin, inertia projection) through the C interface: the accelerometer samples of an
/// ignition, a burn and a shutdown move the estimates exactly as in gnc-core, and the phase (b)
/// sample that follows predicts with them.
#[test]
fn the_accelerometer_path_gives_gnc_cores_bits() {
    let mut rust_params = FlightComputerParams::default();
    rust_params.phase_b.ignition_delay = 0.03;
    rust_params.phase_b.shutdown_delay = 0.02;
    rust_params.phase_b.knowledge.sigmas = 4.0;
    rust_params.phase_b.knowledge.altitude = 0.028;
    rust_params.phase_b.knowledge.velocity = 0.022;
    rust_params.control.inertia_estimate_max = 1.3;
    rust_params.thrust_estimation.time_constant = 2.0;
    rust_params.delay_estimation.enabled = true;
    rust_params.delay_estimation.prior_weight = 0.01;
    let mut p = defaults();
    p.phase_b.ignition_delay = 0.03;
    p.phase_b.shutdown_delay = 0.02;
    p.phase_b.knowledge.sigmas = 4.0;
    p.phase_b.knowledge.altitude = 0.028;
    p.phase_b.knowledge.velocity = 0.022;
    p.control.inertia_estimate_max = 1.3;
    p.thrust_estimation.time_constant = 2.0;
    p.delay_estimation.enabled = 1;
    p.delay_estimation.prior_weight = 0.01;
    let fc = create(&p).unwrap();
    let mut reference = FlightComputer::new(&rust_params).unwrap();
    let mut uses = 0;
    // SAFETY: a live handle and a valid pointer.
    assert_eq!(unsafe { gnc_fc_uses_accelerometer(fc, &mut uses) }, GncStatus::Ok);
    assert_eq!(uses, 1);
    let low =
        GncMeasurement { r: R_M + 30.0, xi: 0.2, v_r: -3.0, v_t: 4.7, psi: 0.2, psi_dot: 0.0, mass: 700.0 };
    // Ignition (40% of the cycle lost), a full cycle at 1% below nominal, then a phase (b)
    // sample that commands the engine off, and the shutdown cycle.
    let f_on = 4730.0 * 0.99 / 700.0;
    for f in [0.6 * f_on, f_on] {
        // SAFETY: a live handle and a valid pointer.
        assert_eq!(unsafe { gnc_fc_accelerometer_sample(fc, f, &low) }, GncStatus::Ok);
        reference.accelerometer_sample(f, &rust(&low));
    }
    let high = GncMeasurement { r: R_M + 45.0, v_r: -1.0, ..low };
    let mut b = std::mem::MaybeUninit::<GncPhaseBOutput>::uninit();
    // SAFETY: a live handle and valid pointers.
    assert_eq!(unsafe { gnc_fc_phase_b_sample(fc, &high, b.as_mut_ptr()) }, GncStatus::Ok);
    // SAFETY: written on OK.
    let b = unsafe { b.assume_init() };
    let w = reference.phase_b_sample(&rust(&high)).unwrap();
    assert_eq!(b.main_engine_on, u8::from(w.main_engine_on));
    assert_eq!([b.v_e1, b.v_ef].map(f64::to_bits), [w.v_e1, w.v_ef].map(f64::to_bits));
    // SAFETY: a live handle and a valid pointer.
    assert_eq!(unsafe { gnc_fc_accelerometer_sample(fc, 0.3 * f_on, &high) }, GncStatus::Ok);
    reference.accelerometer_sample(0.3 * f_on, &rust(&high));
    let (ignition, shutdown) = reference.engine_delays();
    // The ignition cycle's thrust (60% of 0.99 T over the cycle), read against the latest
    // thrust estimate.
    let observed = 0.1 * (1.0 - 0.6 * 0.99 * 4730.0 / reference.thrust_estimate());
    assert!((ignition - (0.03 * 0.01 + observed) / 1.01).abs() < 1e-12, "{ignition}");
    if !w.main_engine_on {
        assert!(shutdown > 0.02, "{shutdown}");
    }
    // SAFETY: a NULL measurement is refused, a live handle destroyed once.
    unsafe {
        assert_eq!(gnc_fc_accelerometer_sample(fc, 1.0, null()), GncStatus::NullPointer);
        gnc_fc_destroy(fc);
    }
}

#[test]
fn invalid_parameters_and_measurements_are_named() {
    let mut p = defaults();
    p.phase_b.pad_lever = -1.0;
    assert_eq!(create(&p).unwrap_err(), (GncStatus::InvalidArgument, "phase_b.pad_lever".to_string()));
    let mut p = defaults();
    p.vehicle.jet_blowdown_time = f64::NAN;
    assert_eq!(
        create(&p).unwrap_err(),
        (GncStatus::InvalidArgument, "vehicle.jet_blowdown_time".to_string())
    );
    let mut p = defaults();
    p.control.freeze_adaptation_when_saturated = 9;
    assert_eq!(
        create(&p).unwrap_err(),
        (GncStatus::InvalidArgument, "control.freeze_adaptation_when_saturated".to_string())
    );

    let fc = create(&defaults()).unwrap();
    let mut a = std::mem::MaybeUninit::<GncPhaseAOutput>::uninit();
    let bad = GncMeasurement { mass: -1.0, ..periselenium() };
    // SAFETY: a live handle and valid pointers.
    assert_eq!(unsafe { gnc_fc_phase_a_sample(fc, 0.0, &bad, a.as_mut_ptr()) }, GncStatus::InvalidArgument);
    assert_eq!(last_field(), "m.mass");
    let bad = GncMeasurement { v_t: f64::INFINITY, ..periselenium() };
    // SAFETY: a live handle and valid pointers.
    assert_eq!(unsafe { gnc_fc_phase_a_sample(fc, 0.0, &bad, a.as_mut_ptr()) }, GncStatus::InvalidArgument);
    assert_eq!(last_field(), "m.v_t");
    let mut b = std::mem::MaybeUninit::<GncPhaseBOutput>::uninit();
    let bad = GncMeasurement { r: f64::NAN, ..periselenium() };
    // SAFETY: a live handle and valid pointers.
    assert_eq!(unsafe { gnc_fc_phase_b_sample(fc, &bad, b.as_mut_ptr()) }, GncStatus::InvalidArgument);
    assert_eq!(last_field(), "m.r");
    let mut c = std::mem::MaybeUninit::<GncControlOutput>::uninit();
    // SAFETY: a live handle and valid pointers.
    assert_eq!(
        unsafe { gnc_fc_control_cycle(fc, 0.0, &periselenium(), 2, c.as_mut_ptr()) },
        GncStatus::InvalidArgument
    );
    assert_eq!(last_field(), "phase_b");
    // SAFETY: a live handle, destroyed once.
    unsafe { gnc_fc_destroy(fc) };
}

#[test]
fn null_pointers_are_refused_before_any_work() {
    let p = defaults();
    let mut fc = null_mut();
    // SAFETY: NULL arguments are checked; the others are valid.
    unsafe {
        assert_eq!(gnc_fc_create(null(), &mut fc), GncStatus::NullPointer);
        assert_eq!(last_field(), "params");
        assert_eq!(gnc_fc_create(&p, null_mut()), GncStatus::NullPointer);
        assert_eq!(last_field(), "out");
        assert_eq!(gnc_params_default(null_mut()), GncStatus::NullPointer);
        assert_eq!(gnc_flat_settings_default(null_mut()), GncStatus::NullPointer);
    }
    let fc = create(&p).unwrap();
    let m = periselenium();
    let mut a = std::mem::MaybeUninit::<GncPhaseAOutput>::uninit();
    // SAFETY: NULL arguments are checked; the others are valid.
    unsafe {
        assert_eq!(gnc_fc_phase_a_sample(null_mut(), 0.0, &m, a.as_mut_ptr()), GncStatus::NullPointer);
        assert_eq!(last_field(), "fc");
        assert_eq!(gnc_fc_phase_a_sample(fc, 0.0, null(), a.as_mut_ptr()), GncStatus::NullPointer);
        assert_eq!(last_field(), "m");
        // A NULL output refuses the call before the sample: no solution is put in force.
        assert_eq!(gnc_fc_phase_a_sample(fc, 0.0, &m, null_mut()), GncStatus::NullPointer);
        assert_eq!(last_field(), "out");
        assert_eq!(gnc_fc_phase_b_sample(fc, &m, null_mut()), GncStatus::NullPointer);
        assert_eq!(gnc_fc_control_cycle(fc, 0.0, &m, 0, null_mut()), GncStatus::NullPointer);
        assert_eq!(gnc_fc_max_phase_a_evaluations(fc, null_mut()), GncStatus::NullPointer);
        assert_eq!(gnc_fc_phase_a_sample(fc, 0.0, &m, a.as_mut_ptr()), GncStatus::Ok);
        assert_eq!(a.assume_init().solved, 1, "the first sample that runs solves");
        gnc_fc_destroy(fc);
    }
}

#[test]
fn the_flat_solver_reports_every_outcome() {
    let p = GncFlatProblem {
        x0: 1752400.0,
        vx0: 0.0,
        vy0: 1692.338352097378,
        g: 1.596532244610463,
        a: 3.69804476478286,
        x_f: 1737450.0,
        vy_f: 4.6244375799999995,
    };
    let solve = |p: &GncFlatProblem, s: Option<&GncFlatSettings>, g: Option<&GncFlatGuess>| {
        let mut out = std::mem::MaybeUninit::<GncFlatSolution>::uninit();
        let s = s.map_or(null(), |s| s as *const _);
        let g = g.map_or(null(), |g| g as *const _);
        // SAFETY: valid or NULL pointers.
        let status = unsafe { gnc_flat_solve(p, s, g, out.as_mut_ptr()) };
        // SAFETY: written by every call with a valid `out`.
        (status, unsafe { out.assume_init() })
    };
    let (status, s) = solve(&p, None, None);
    assert_eq!(status, GncStatus::Ok);
    let rust_problem = FlatProblem::new(p.x0, p.vx0, p.vy0, p.g, p.a, p.x_f, p.vy_f).unwrap();
    let want = FlatGuidance::default().solve(&rust_problem, None).unwrap();
    assert_eq!(
        [s.lambda1, s.lambda3, s.t_go].map(f64::to_bits),
        [want.lambda1, want.lambda3, want.t_go].map(f64::to_bits)
    );
    let mut r = [0.0; 3];
    let at = GncFlatGuess { lambda1: s.lambda1, lambda3: s.lambda3, t_go: s.t_go };
    // SAFETY: valid pointers, 3 doubles.
    assert_eq!(unsafe { gnc_flat_residuals(&p, &at, r.as_mut_ptr()) }, GncStatus::Ok);
    assert!(r.iter().all(|v| v.abs() <= 1e-9), "{r:?}");

    assert_eq!(solve(&GncFlatProblem { a: 0.0, ..p }, None, None).0, GncStatus::InvalidArgument);
    assert_eq!(last_field(), "problem.a");
    let mut settings = std::mem::MaybeUninit::<GncFlatSettings>::uninit();
    // SAFETY: a writable GncFlatSettings.
    assert_eq!(unsafe { gnc_flat_settings_default(settings.as_mut_ptr()) }, GncStatus::Ok);
    // SAFETY: written on OK.
    let settings = unsafe { settings.assume_init() };
    let bad = GncFlatSettings { tolerance: f64::NAN, ..settings };
    assert_eq!(solve(&p, Some(&bad), None).0, GncStatus::InvalidArgument);
    assert_eq!(last_field(), "settings.tolerance");
    let guess = GncFlatGuess { lambda1: 1e-3, lambda3: 0.0, t_go: -1.0 };
    assert_eq!(solve(&p, None, Some(&guess)).0, GncStatus::InvalidArgument);
    assert_eq!(last_field(), "guess.t_go");
    // v_y0 below v_y,f: no start without a guess (diverged), none converges with one.
    let unreachable = GncFlatProblem { vy0: 1.0, ..p };
    assert_eq!(solve(&unreachable, None, None).0, GncStatus::Diverged);
    let (status, s) = solve(&unreachable, None, Some(&GncFlatGuess { t_go: 100.0, ..guess }));
    assert_eq!(status, GncStatus::NoConvergence);
    let mut bound = 0;
    // SAFETY: NULL settings (the paper's) and a valid pointer.
    assert_eq!(unsafe { gnc_flat_max_evaluations(null(), &mut bound) }, GncStatus::Ok);
    assert!(s.evaluations >= 1 && u64::from(s.evaluations) <= bound && s.residual.is_finite(), "{s:?}");
    // An iteration budget of 1: every start runs out, within its own bound.
    let tight = GncFlatSettings { max_iterations: 1, ..settings };
    let (status, s) = solve(&p, Some(&tight), None);
    assert_eq!(status, GncStatus::NoConvergence);
    // SAFETY: valid pointers.
    assert_eq!(unsafe { gnc_flat_max_evaluations(&tight, &mut bound) }, GncStatus::Ok);
    assert_eq!(bound, 4 * 34);
    assert!(s.iterations == 3 && u64::from(s.evaluations) <= bound, "{s:?}");
}

/// A site through the C interface: the defaults are gnc-core's, a bad field is named and leaves
/// the flight computer as it was, and the coast samples, the coast's control cycles and phase
/// (b) at its time give gnc-core's bits.
#[test]
fn the_site_gives_gnc_cores_bits() {
    use gnc_core::PhaseASite;
    use gnc_core::{AlongTrackParams, IgnitionDecision, IgnitionParams, SiteHoldParams, SiteTarget};
    use gnc_core::{FlatSiteGuidance, FlatSiteSettings};
    let mut site = std::mem::MaybeUninit::<GncSiteTarget>::uninit();
    // SAFETY: a writable GncSiteTarget.
    assert_eq!(unsafe { gnc_site_target_default(site.as_mut_ptr()) }, GncStatus::Ok);
    // SAFETY: written by gnc_site_target_default.
    let mut site = unsafe { site.assume_init() };
    assert_eq!(site.hold_max_speed_m_s, SiteHoldParams::default().max_speed_m_s);
    assert_eq!(site.ignition_max_short_m, IgnitionParams::default().max_short_m);
    let omega = gnc_core::constants::moon::ROTATION_RATE;
    (site.site_xi_0, site.site_rate, site.horizon) = (395e3 / R_M, omega, 40.0);
    let fc = create(&defaults()).unwrap();
    let m = periselenium();
    let mut coast = std::mem::MaybeUninit::<GncCoastOutput>::uninit();
    // SAFETY: valid pointers; no site yet.
    assert_eq!(unsafe { gnc_fc_coast_sample(fc, 0.0, &m, coast.as_mut_ptr()) }, GncStatus::InvalidArgument);
    assert_eq!(last_field(), "fc.site");
    let bad = GncSiteTarget { hold_max_speed_m_s: -1.0, ..site };
    // SAFETY: valid pointers.
    assert_eq!(unsafe { gnc_fc_set_site(fc, &bad) }, GncStatus::InvalidArgument);
    assert_eq!(last_field(), "site.max_speed_m_s");
    // SAFETY: valid pointers.
    assert_eq!(unsafe { gnc_fc_set_site(fc, &site) }, GncStatus::Ok);
    let target = SiteTarget {
        site: PhaseASite {
            xi_0: site.site_xi_0,
            rate: omega,
            flat_site: FlatSiteGuidance::new(FlatSiteSettings::default()),
        },
        horizon: 40.0,
        hold: SiteHoldParams::default(),
        along_track: AlongTrackParams::default(),
        ignition: IgnitionParams::default(),
    };
    let mut reference =
        FlightComputer::new(&FlightComputerParams::default()).unwrap().with_site(target).unwrap();
    for k in 0..3 {
        let t = 5.0 * f64::from(k);
        let mk = GncMeasurement { xi: m.v_t / m.r * t, ..m };
        // SAFETY: valid pointers.
        assert_eq!(unsafe { gnc_fc_coast_sample(fc, t, &mk, coast.as_mut_ptr()) }, GncStatus::Ok);
        // SAFETY: written on Ok.
        let c = unsafe { coast.assume_init() };
        let want = reference.coast_sample(t, &rust(&mk)).unwrap();
        assert_eq!(want, IgnitionDecision::Coast, "the site is 70 km beyond the reach");
        assert_eq!((c.decision, c.reason), (GncIgnitionDecision::Coast, GncIgnitionReason::None));
        let mut out = std::mem::MaybeUninit::<GncControlOutput>::uninit();
        // SAFETY: valid pointers.
        assert_eq!(unsafe { gnc_fc_coast_control_cycle(fc, t, &mk, out.as_mut_ptr()) }, GncStatus::Ok);
        // SAFETY: written on Ok.
        let out = unsafe { out.assume_init() };
        let w = reference.coast_control_cycle(t, &rust(&mk));
        assert_eq!(
            (out.psi_c.to_bits(), out.torque.to_bits()),
            (w.command.psi.to_bits(), w.torque.to_bits())
        );
    }
    let low = GncMeasurement { r: R_M + 30.0, v_r: -1.0, v_t: omega * (R_M + 30.0) + 0.5, psi: 0.0, ..m };
    let mut b = std::mem::MaybeUninit::<GncPhaseBOutput>::uninit();
    // SAFETY: valid pointers.
    assert_eq!(unsafe { gnc_fc_phase_b_sample_at(fc, 20.0, &low, b.as_mut_ptr()) }, GncStatus::Ok);
    // SAFETY: written on Ok.
    let b = unsafe { b.assume_init() };
    let w = reference.phase_b_sample_at(20.0, &rust(&low)).unwrap();
    assert_eq!((b.direction, b.v_ef.to_bits()), (w.jets.direction(), w.v_ef.to_bits()));
    // SAFETY: a live handle.
    unsafe { gnc_fc_destroy(fc) };
    // SAFETY: static strings.
    let name = |p| unsafe { CStr::from_ptr(p) }.to_str().unwrap();
    assert_eq!(name(gnc_ignition_decision_name(1)), "ignite");
    assert_eq!(name(gnc_ignition_reason_name(2)), "latest_ignition");
}
