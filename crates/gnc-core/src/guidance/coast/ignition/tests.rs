//! Tests of the ignition timing: against a known reach, the latest ignition, the raise ahead,
//! the coast limit, the reach solver against a fine grid, the warm start, the skipped samples.

use super::*;
use crate::guidance::phase_a::optimal::{OptimalProblem, TiltLimit};

const MU: f64 = 4.902800066e12;
const R_M: f64 = 1_737_400.0;
const OMEGA: f64 = 2.6617e-6;

fn problem(r: f64, v_r: f64, v_t: f64) -> OptimalProblem {
    OptimalProblem {
        r0: r,
        v_r0: v_r,
        v_t0: v_t,
        m0: 1283.0,
        mu: MU,
        radius: R_M,
        j2: 2.033e-4,
        thrust: 4730.0,
        exhaust_velocity: 3000.0,
        r_f: R_M + 50.0,
        v_t_f: OMEGA * R_M,
        tilt_limit: TiltLimit::NONE,
    }
}

/// Coast in the point-mass model with J2 (model §12's dynamics with the engine off), RK4 in
/// 0.1 s steps: (r, v_r, v_t, dxi) after `t` s.
fn coast(r: f64, v_r: f64, v_t: f64, t: f64) -> (f64, f64, f64, f64) {
    let f = |y: [f64; 4]| {
        let [r, vr, vt, _] = y;
        let j2 = 1.5 * MU * R_M * R_M * 2.033e-4 / (r * r * r * r);
        [vr, vt * vt / r - MU / (r * r) - j2, -vr * vt / r, vt / r]
    };
    let n = libm::ceil(t / 0.1) as u32;
    let h = t / f64::from(n.max(1));
    let mut y = [r, v_r, v_t, 0.0];
    for _ in 0..n {
        let k1 = f(y);
        let k2 = f(core::array::from_fn(|i| y[i] + h / 2.0 * k1[i]));
        let k3 = f(core::array::from_fn(|i| y[i] + h / 2.0 * k2[i]));
        let k4 = f(core::array::from_fn(|i| y[i] + h * k3[i]));
        y = core::array::from_fn(|i| y[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    (y[0], y[1], y[2], y[3])
}

/// Flies the rules from a start (the coast by integration, a prediction every 5 s):
/// the decision and the sample times used.
fn fly(r: f64, v_r: f64, v_t: f64, site_m: f64, params: IgnitionParams) -> IgnitionDecision {
    let gd = OptimalGuidance::default();
    let mut sch = IgnitionScheduler::new(params, 50.0, 0.0, 5.0).unwrap();
    let mut guess = None;
    for k in 0..200 {
        let t = 5.0 * f64::from(k);
        let (rk, vrk, vtk, xik) = coast(r, v_r, v_t, t);
        let pred = predict_reach(&gd, &problem(rk, vrk, vtk), guess, R_M).unwrap();
        guess = Some(pred.guess());
        let site_now = site_m / R_M + OMEGA * t;
        let excess = pred.site_excess(xik, site_now, OMEGA, R_M);
        let (ahead, _) = super::coast(&problem(rk, vrk, vtk), 5.0);
        let next = predict_reach(&gd, &ahead, guess, R_M).map(|p| p.lowest_altitude).ok();
        let d = sch.update(t, excess, pred.lowest_altitude, next).unwrap();
        if d != IgnitionDecision::Coast {
            return d;
        }
    }
    panic!("never decided");
}

/// A start whose reach is known: from the nominal periselenium the no-coast arc ends at
/// R_M xi = 327.442 km (inertial, model §13). A site 30 s of coast beyond that end (at the nominal 1.672 km/s, plus the site's
/// own motion) ignites at about 30 s; the arc flown from the ignition state then ends at the
/// site within 200 m (0.1 s of timing is 167 m).
#[test]
fn ignition_timing_against_a_known_reach() {
    let (r, vt) = (R_M + 15_000.0, 1692.338352097378);
    let gd = OptimalGuidance::default();
    let p0 = predict_reach(&gd, &problem(r, 0.0, vt), None, R_M).unwrap();
    assert!((p0.dxi * R_M - 327_442.0).abs() < 5.0, "{}", p0.dxi * R_M);
    let site = p0.dxi * R_M + 30.0 * 1672.0;
    let d = fly(r, 0.0, vt, site, IgnitionParams::default());
    let IgnitionDecision::IgniteAt { time, reason, excess_m } = d else { panic!("{d:?}") };
    assert_eq!(reason, IgnitionReason::SiteInReach);
    assert!((time - 30.0).abs() < 1.0, "ignition at {time}");
    assert!(excess_m.abs() < 1e-6, "{excess_m}");
    // The arc from the scheduled ignition state reaches the site.
    let (ri, vri, vti, xii) = coast(r, 0.0, vt, time);
    let arc = predict_reach(&gd, &problem(ri, vri, vti), None, R_M).unwrap();
    let miss = arc.site_excess(xii, site / R_M + OMEGA * time, OMEGA, R_M);
    assert!(miss.abs() < 200.0, "ignition at {time}: the site {miss} m beyond the arc");
    // With a margin the ignition comes earlier by margin / rate.
    let m = IgnitionParams { margin_m: 5_000.0, ..IgnitionParams::default() };
    let IgnitionDecision::IgniteAt { time: t2, .. } = fly(r, 0.0, vt, site, m) else { panic!() };
    assert!((time - t2 - 5_000.0 / 1672.0).abs() < 0.5, "{time} {t2}");
}

/// The latest-ignition rule on a sinking start (at 6 km, sinking at 60 m/s: the predicted
/// arc ends at the hover point for the first 50 s of coast, then dips below the surface, by
/// about 46 m per second of coast): the rule ignites before the arc reaches the floor
/// although the site is still far beyond the reach, and the arc from that ignition stays
/// within a few metres of the floor. Without the rule (floor far below) the same start
/// coasts on towards the site and its arc passes below the surface.
#[test]
fn latest_ignition_on_a_sinking_start() {
    let (r, vr, vt) = (R_M + 6_000.0, -60.0, 1692.0);
    let gd = OptimalGuidance::default();
    // The site about 66 s of coast beyond the no-coast reach.
    let site = predict_reach(&gd, &problem(r, vr, vt), None, R_M).unwrap().dxi * R_M + 110_000.0;
    let params = IgnitionParams { floor_altitude_m: 25.0, ..IgnitionParams::default() };
    let d = fly(r, vr, vt, site, params);
    let IgnitionDecision::IgniteAt { time, reason, excess_m } = d else { panic!("{d:?}") };
    assert_eq!(reason, IgnitionReason::LatestIgnition, "{d:?}");
    assert!(excess_m > 10_000.0, "{excess_m}");
    let (ri, vri, vti, _) = coast(r, vr, vt, time);
    let arc = predict_reach(&gd, &problem(ri, vri, vti), None, R_M).unwrap();
    std::println!("latest ignition at {time:.2} s: the arc's lowest altitude {:.2} m", arc.lowest_altitude);
    assert!(arc.lowest_altitude > 15.0, "ignition at {time}: lowest {}", arc.lowest_altitude);
    let late = IgnitionParams { floor_altitude_m: -1e5, ..params };
    let IgnitionDecision::IgniteAt { time: t2, .. } = fly(r, vr, vt, site, late) else { panic!() };
    assert!(t2 > time + 5.0, "{t2} vs {time}");
    let (ri, vri, vti, _) = coast(r, vr, vt, t2);
    let arc = predict_reach(&gd, &problem(ri, vri, vti), None, R_M).unwrap();
    assert!(arc.lowest_altitude < 0.0, "{}", arc.lowest_altitude);
}

/// Flies the coast guidance from a start (the coast by integration, a sample every 5 s,
/// default thrust and mass): its first decision other than coasting.
fn fly_coast(r: f64, v_r: f64, v_t: f64, site_m: f64, params: IgnitionParams) -> IgnitionDecision {
    let mut coast_guidance = CoastGuidance::new(params, 50.0, 5.0).unwrap();
    for k in 0..200 {
        let t = 5.0 * f64::from(k);
        let (rk, vrk, vtk, xik) = coast(r, v_r, v_t, t);
        let site_now = site_m / R_M + OMEGA * t;
        let d = coast_guidance.sample(t, &problem(rk, vrk, vtk), xik, site_now, OMEGA).unwrap();
        if d != IgnitionDecision::Coast {
            return d;
        }
    }
    panic!("never decided");
}

/// The raise ahead on the sinking start of the latest-ignition test: the coast would reach
/// the floor about 50 s in with the site still more than 10 km beyond the reach, so the
/// raise starts earlier, at the first sample where a raise started then leaves the site
/// within two samples' advance beyond the reach at its end (checked against the prediction
/// one sample earlier, which leaves it farther). Without the raise (`max_s` = 0) the same
/// coast ends in the latest ignition; a start that does not sink never raises.
#[test]
fn the_raise_ahead_starts_the_raise_before_the_latest_ignition() {
    let (r, vr, vt) = (R_M + 6_000.0, -60.0, 1692.0);
    let gd = OptimalGuidance::default();
    let site = predict_reach(&gd, &problem(r, vr, vt), None, R_M).unwrap().dxi * R_M + 110_000.0;
    let params = IgnitionParams { floor_altitude_m: 25.0, ..IgnitionParams::default() };
    let off = IgnitionParams { raise_burn: RaiseParams { max_s: 0.0, ..params.raise_burn }, ..params };
    let IgnitionDecision::IgniteAt { time: latest, reason, .. } = fly_coast(r, vr, vt, site, off) else {
        panic!()
    };
    assert_eq!(reason, IgnitionReason::LatestIgnition);
    let d = fly_coast(r, vr, vt, site, params);
    let IgnitionDecision::IgniteAt { time, reason, .. } = d else { panic!("{d:?}") };
    assert_eq!(reason, IgnitionReason::Raise, "{d:?}");
    assert!(
        time > 0.0 && time < latest && time % 5.0 == 0.0,
        "{time} against the latest ignition at {latest}"
    );
    std::println!("raise ahead at {time} s, the latest ignition at {latest:.2} s");
    // The site's excess at the end of a raise started at a sample.
    let left_at = |t: f64| {
        let (rk, vrk, vtk, xik) = coast(r, vr, vt, t);
        let end = raised(&problem(rk, vrk, vtk), &params.raise_burn).unwrap();
        let pred = predict_reach(&gd, &end.problem, None, R_M).unwrap();
        pred.site_excess(xik + end.dxi, site / R_M + OMEGA * (t + end.duration), OMEGA, R_M)
    };
    let threshold = params.margin_m + 2.0 * 5.0 * params.coast_rate_m_s;
    assert!(left_at(time) <= threshold && left_at(time - 5.0) > threshold, "{}", left_at(time));
    let level = fly_coast(R_M + 15_000.0, 0.0, 1692.338352097378, 327_442.0 + 30.0 * 1672.0, params);
    assert!(matches!(level, IgnitionDecision::IgniteAt { reason: IgnitionReason::SiteInReach, .. }));
}

#[test]
fn coast_limit_unreachable_and_errors_name_the_field() {
    let (r, vt) = (R_M + 15_000.0, 1692.338352097378);
    // 600 km: beyond reach even after the 300 s limit plus 50 km of stretch.
    let d = fly(r, 0.0, vt, 1.0e6, IgnitionParams::default());
    assert!(matches!(d, IgnitionDecision::Unreachable { excess_m } if excess_m > 50_000.0), "{d:?}");
    // A site 20 km short of the no-coast reach.
    let d = fly(r, 0.0, vt, 307_000.0, IgnitionParams::default());
    assert!(matches!(d, IgnitionDecision::Unreachable { excess_m } if excess_m < -5_000.0), "{d:?}");
    // A coast limit of 10 s with the site 30 s away: ignition at the limit, 20 s short.
    let p = IgnitionParams { max_coast_s: 10.0, ..IgnitionParams::default() };
    let d = fly(r, 0.0, vt, 327_000.0 + 30.0 * 1672.0, p);
    assert!(
        matches!(d, IgnitionDecision::IgniteAt { time, reason: IgnitionReason::CoastLimit, .. } if (time - 10.0).abs() < 1e-9),
        "{d:?}"
    );
    for (p, name) in [
        (IgnitionParams { margin_m: f64::NAN, ..IgnitionParams::default() }, "margin_m"),
        (IgnitionParams { floor_altitude_m: 60.0, ..IgnitionParams::default() }, "floor_altitude_m"),
        (IgnitionParams { max_coast_s: 0.0, ..IgnitionParams::default() }, "max_coast_s"),
        (IgnitionParams { coast_rate_m_s: f64::NAN, ..IgnitionParams::default() }, "coast_rate_m_s"),
        (IgnitionParams { max_beyond_m: f64::INFINITY, ..IgnitionParams::default() }, "max_beyond_m"),
    ] {
        assert_eq!(p.validate(50.0).unwrap_err().name, name);
    }
    let mut s = IgnitionScheduler::new(IgnitionParams::default(), 50.0, 0.0, 5.0).unwrap();
    assert_eq!(s.update(0.0, f64::NAN, 50.0, None).unwrap_err().name, "excess_m");
    assert_eq!(s.update(0.0, 1.0, 50.0, Some(f64::NAN)).unwrap_err().name, "lowest_next");
}

/// The reach solver (16 RK4 steps, residuals within 1e-3) against a fine grid (256 steps,
/// 1e-8) from the nominal periselenium and from starts that sink: the reach within 2 cm
/// (1.3 cm measured: RK4 on steps of 22 to 25 s), t_f within 1e-5 s, cold, warm, and warm on
/// a neighbouring prediction's Jacobian ([`predict_reach_near`]); the
/// lowest altitude of an arc that does not dip is its end, and that of an arc that dips (the
/// last start, 822 m below the hover point) the lowest of the 16 nodes, within 7 m of the
/// 256 nodes'.
#[test]
fn the_reach_solver_against_a_fine_grid() {
    use crate::guidance::phase_a::optimal::OptimalSettings;
    let fine = OptimalGuidance::new(OptimalSettings { steps: 256, tolerance: 1e-8, ..Default::default() });
    for (r, v_r, v_t, lowest_tol) in [
        (R_M + 15_000.0, 0.0, 1692.338352097378, 2e-3),
        (R_M + 12_000.0, -20.0, 1700.0, 2e-3),
        (R_M + 6_000.0, -60.0, 1692.0, 2e-3),
        (R_M + 3_000.0, -80.0, 1690.0, 7.0),
    ] {
        let p = problem(r, v_r, v_t);
        let f = predict_reach(&fine, &p, None, R_M).unwrap();
        let cold = predict_reach(&reach_solver(), &p, None, R_M).unwrap();
        let warm = predict_reach(&reach_solver(), &p, Some(f.guess()), R_M).unwrap();
        // Warm on the Jacobian of a neighbouring prediction (from 5 s of coast on).
        let neighbour = predict_reach(&reach_solver(), &super::coast(&p, 5.0).0, None, R_M).unwrap();
        let near =
            predict_reach_near(&reach_solver(), &p, Some(f.guess()), Some(neighbour.jacobian), R_M).unwrap();
        for c in [cold, warm, near] {
            let reach = (c.dxi - f.dxi) * R_M;
            assert!(reach.abs() < 0.02, "v_r {v_r}: reach off by {reach} m");
            assert!((c.t_f - f.t_f).abs() < 1e-5, "v_r {v_r}: t_f off by {} s", c.t_f - f.t_f);
            let low = c.lowest_altitude - f.lowest_altitude;
            assert!(low.abs() < lowest_tol, "v_r {v_r}: lowest altitude off by {low} m");
        }
    }
}

/// Without a terminal tilt window the end of [`OptimalSolution::lowest_radius_and_end`] is
/// [`OptimalSolution::state`] at t_f to the bit, and its lowest point that of
/// [`OptimalSolution::lowest_radius`].
#[test]
fn the_lowest_radius_and_the_end_from_one_propagation() {
    for v_r in [0.0, -80.0] {
        let s = reach_solver().solve(&problem(R_M + 3_000.0, v_r, 1690.0), None).unwrap();
        let (low, end) = s.lowest_radius_and_end();
        assert_eq!(end, s.state(s.t_f));
        assert_eq!(low, s.lowest_radius());
    }
}

/// The warm start of a coast prediction extrapolates the last two predictions' unknowns
/// (5 s apart) to the sample: along a coast from the nominal periselenium it is at least
/// 10 times closer to the solution than the last prediction's unknowns, and the warm solve
/// takes no more evaluations.
#[test]
fn the_warm_start_extrapolates_the_last_two_predictions() {
    let (r, vt) = (R_M + 15_000.0, 1692.338352097378);
    let mut cg = CoastGuidance::new(IgnitionParams::default(), 50.0, 5.0).unwrap();
    assert_eq!(cg.warm_at(0.0), None);
    let at = |t: f64| {
        let (rk, vrk, vtk, _) = coast(r, 0.0, vt, t);
        problem(rk, vrk, vtk)
    };
    for t in [0.0, 5.0] {
        let pred = predict_reach(&reach_solver(), &at(t), None, R_M).unwrap();
        cg.warm = [Some((t, pred.guess())), cg.warm[0]];
    }
    let target = predict_reach(&reach_solver(), &at(10.0), None, R_M).unwrap().guess();
    let (extrapolated, last) = (cg.warm_at(10.0).unwrap(), cg.warm[0].unwrap().1);
    let off = |g: OptimalGuess| {
        [(g.angle - target.angle).abs(), (g.lambda_r0 - target.lambda_r0).abs(), (g.t_f - target.t_f).abs()]
    };
    let (e, l) = (off(extrapolated), off(last));
    for i in 0..3 {
        assert!(e[i] * 10.0 < l[i], "unknown {i}: extrapolated {:e} off, the last {:e}", e[i], l[i]);
    }
    let evals = |g| predict_reach(&reach_solver(), &at(10.0), Some(g), R_M).unwrap().solution.evaluations;
    assert!(evals(extrapolated) <= evals(last), "{} {}", evals(extrapolated), evals(last));
}

/// A start that sinks (10 m/s at 15 km) towards a site about 60 s of coast beyond its reach:
/// once the raise ahead has found the arc after the reach's ignition not to dip, the coast
/// skips its samples as one that does not sink (no prediction, no look-ahead) until two
/// samples before the ignition, which comes where the rules flown at every sample with the
/// look-ahead put it (within 30 ms, 50 m of reach).
#[test]
fn a_sinking_coast_whose_arcs_do_not_dip_skips_its_samples() {
    let (r, vr, vt) = (R_M + 15_000.0, -10.0, 1692.0);
    let gd = OptimalGuidance::default();
    let site = predict_reach(&gd, &problem(r, vr, vt), None, R_M).unwrap().dxi * R_M + 100_000.0;
    let mut cg = CoastGuidance::new(IgnitionParams::default(), 50.0, 5.0).unwrap();
    let (mut skipped, mut decision) = (0, IgnitionDecision::Coast);
    for k in 0..200 {
        let t = 5.0 * f64::from(k);
        let (rk, vrk, vtk, xik) = coast(r, vr, vt, t);
        assert!(vrk < 0.0, "the start sinks throughout the coast");
        decision = cg.sample(t, &problem(rk, vrk, vtk), xik, site / R_M + OMEGA * t, OMEGA).unwrap();
        if cg.predicted[0].is_some_and(|(tp, _)| tp != t) {
            skipped += 1;
        }
        if decision != IgnitionDecision::Coast {
            break;
        }
    }
    assert!(cg.coast_clears);
    assert!(skipped >= 5, "{skipped} samples skipped");
    let IgnitionDecision::IgniteAt { time, reason, .. } = decision else { panic!("{decision:?}") };
    assert_eq!(reason, IgnitionReason::SiteInReach);
    let IgnitionDecision::IgniteAt { time: every, .. } = fly(r, vr, vt, site, IgnitionParams::default())
    else {
        panic!()
    };
    assert!((time - every).abs() < 0.03, "ignition at {time} s, {every} s predicting every sample");
}
