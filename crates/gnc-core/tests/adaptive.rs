//! Adaptive attitude tracking, paper Eqs. 21-24 (model §4).

use gnc_core::control::adaptive::lyapunov_p;
use gnc_core::{AdaptiveAttitude, AdaptiveGains, AttitudeCommand};
use std::f64::consts::PI;

const J0: f64 = 819.0;

fn residual(p: [[f64; 2]; 2], b0: f64, b1: f64) -> f64 {
    let a = [[0.0, 1.0], [-b0, -b1]];
    let mut worst: f64 = 0.0;
    for i in 0..2 {
        for j in 0..2 {
            let mut s = 0.0;
            for k in 0..2 {
                s += p[i][k] * a[k][j] + a[k][i] * p[k][j];
            }
            let target = if i == j { -1.0 } else { 0.0 };
            worst = worst.max((s - target).abs());
        }
    }
    worst
}

#[test]
fn lyapunov_solution_is_exact_and_positive_definite() {
    let gains = [(16.0, 5.6), (1.0, 1.0), (100.0, 0.5), (0.25, 3.0), (4.0, 0.01), (1e-2, 1e-1), (1e3, 50.0)];
    for (b0, b1) in gains {
        let p = lyapunov_p(b0, b1).unwrap();
        assert_eq!(p[0][1], p[1][0], "symmetric");
        let res = residual(p, b0, b1);
        assert!(res < 1e-12, "beta0 {b0} beta1 {b1}: residual {res:e}");
        assert!(p[0][0] > 0.0 && p[0][0] * p[1][1] - p[0][1] * p[1][0] > 0.0, "PD for {b0}, {b1}: {p:?}");
    }
    // The controller computes the same P from its gains.
    let c = AdaptiveAttitude::new(AdaptiveGains::paper(), J0, 0.0).unwrap();
    assert_eq!(c.p(), lyapunov_p(16.0, 5.6).unwrap());
    assert_eq!(c.gains(), AdaptiveGains::paper());
    // Closed form for the paper's gains: p12 = 1/32, p22 = (1 + 1/16)/11.2, p11 = 5.6 p12 + 16 p22.
    let p = c.p();
    assert!((p[0][1] - 0.031_25).abs() < 1e-15);
    assert!((p[1][1] - 0.094_866_071_428_571_43).abs() < 1e-15);
    assert!((p[0][0] - 1.692_857_142_857_143).abs() < 1e-14);
    // Bad gains.
    assert_eq!(lyapunov_p(0.0, 1.0).unwrap_err().name, "beta0");
    assert_eq!(lyapunov_p(1.0, -1.0).unwrap_err().name, "beta1");
    assert_eq!(lyapunov_p(f64::NAN, 1.0).unwrap_err().name, "beta0");
}

#[test]
fn gains_constructors_and_validation() {
    let g = AdaptiveGains::paper();
    assert_eq!((g.beta0, g.beta1, g.gamma), (16.0, 5.6, 100.0));
    assert_eq!(AdaptiveGains::default(), g);
    let d = AdaptiveGains::from_damping(0.7, 4.0, 100.0).unwrap();
    assert!((d.beta0 - 16.0).abs() < 1e-14 && (d.beta1 - 5.6).abs() < 1e-14 && d.gamma == 100.0);
    assert_eq!(AdaptiveGains::from_damping(0.0, 4.0, 1.0).unwrap_err().name, "zeta");
    assert_eq!(AdaptiveGains::from_damping(0.7, -4.0, 1.0).unwrap_err().name, "omega_n");
    assert_eq!(AdaptiveGains::from_damping(0.7, f64::NAN, 1.0).unwrap_err().name, "omega_n");
    assert_eq!(AdaptiveGains::from_damping(0.7, 4.0, -1.0).unwrap_err().name, "gamma");
    assert_eq!(AdaptiveGains::from_damping(0.7, 4.0, f64::INFINITY).unwrap_err().name, "gamma");
    // gamma = 0 is the non-adaptive limit.
    assert!(AdaptiveGains::from_damping(0.7, 4.0, 0.0).is_ok());

    let err = |g: AdaptiveGains| AdaptiveAttitude::new(g, J0, 0.0).unwrap_err().name;
    assert_eq!(err(AdaptiveGains { beta0: 0.0, ..g }), "beta0");
    assert_eq!(err(AdaptiveGains { beta1: -5.6, ..g }), "beta1");
    assert_eq!(err(AdaptiveGains { gamma: f64::NAN, ..g }), "gamma");
    assert_eq!(AdaptiveAttitude::new(g, 0.0, 0.0).unwrap_err().name, "j_hat0");
    assert_eq!(AdaptiveAttitude::new(g, -819.0, 0.0).unwrap_err().name, "j_hat0");
    assert_eq!(AdaptiveAttitude::new(g, f64::INFINITY, 0.0).unwrap_err().name, "j_hat0");
    assert_eq!(AdaptiveAttitude::new(g, J0, f64::NAN).unwrap_err().name, "jdot_hat0");
    assert_eq!(AdaptiveAttitude::new(g, J0, -1.0).unwrap().estimates(), (J0, -1.0));
}

#[test]
fn one_step_by_hand() {
    let g = AdaptiveGains::paper();
    let mut c = AdaptiveAttitude::new(g, 800.0, -1.0).unwrap();
    let cmd = AttitudeCommand { psi: 0.1, psi_dot: 0.02, psi_ddot: 0.3 };
    let (psi, psi_dot) = (0.25, -0.05);
    let e: f64 = 0.15;
    let e_dot: f64 = -0.07;
    let z = 0.3 - 5.6 * e_dot - 16.0 * e;
    let m_c = 800.0 * z - psi_dot; // Jdh = -1
    let p = c.p();
    let s = p[1][0] * e + p[1][1] * e_dot;
    assert!((c.torque(psi, psi_dot, &cmd) - m_c).abs() < 1e-10);
    let (dj, djd) = c.estimate_rates(psi, psi_dot, &cmd);
    assert!((dj - (-100.0 * z * s)).abs() < 1e-12);
    assert!((djd - (-100.0 * psi_dot * s)).abs() < 1e-12);
    let m = c.step(psi, psi_dot, &cmd, 0.1);
    assert!((m - m_c).abs() < 1e-10, "torque uses the estimates before the update");
    let (jh, jdh) = c.estimates();
    assert!((jh - (800.0 - 100.0 * z * s * 0.1)).abs() < 1e-10);
    assert!((jdh - (-1.0 - 100.0 * psi_dot * s * 0.1)).abs() < 1e-12);
    // adapt() alone does the same update.
    let mut c2 = AdaptiveAttitude::new(g, 800.0, -1.0).unwrap();
    c2.adapt(psi, psi_dot, &cmd, 0.1);
    assert_eq!(c2.estimates(), c.estimates());
}

#[test]
fn error_is_wrapped() {
    let g = AdaptiveGains { gamma: 0.0, ..AdaptiveGains::paper() };
    let c = AdaptiveAttitude::new(g, J0, 0.0).unwrap();
    let cmd = AttitudeCommand { psi: -PI + 0.01, psi_dot: 0.0, psi_ddot: 0.0 };
    // psi - psi_c = 2 pi - 0.02 -> e = -0.02.
    let m = c.torque(PI - 0.01, 0.0, &cmd);
    assert!((m - J0 * 16.0 * 0.02).abs() < 1e-9, "{m}");
}

#[test]
fn bad_input_gives_zero_torque_and_keeps_estimates() {
    let mut c = AdaptiveAttitude::new(AdaptiveGains::paper(), J0, 0.0).unwrap();
    let ok = AttitudeCommand { psi: 0.0, psi_dot: 0.0, psi_ddot: 0.0 };
    assert_eq!(c.step(f64::NAN, 0.0, &ok, 0.1), 0.0);
    assert_eq!(c.step(0.3, f64::INFINITY, &ok, 0.1), 0.0);
    assert_eq!(c.step(0.3, 0.0, &ok, f64::NAN), 0.0);
    assert_eq!(c.step(0.3, 0.0, &ok, -0.1), 0.0);
    assert_eq!(c.estimates(), (J0, 0.0));
    let bad = AttitudeCommand { psi_ddot: f64::NAN, ..ok };
    assert_eq!(c.try_step(0.3, 0.0, &bad, 0.1).unwrap_err().name, "cmd.psi_ddot");
    assert_eq!(c.try_step(f64::NAN, 0.0, &ok, 0.1).unwrap_err().name, "psi");
    assert_eq!(c.try_step(0.0, f64::NAN, &ok, 0.1).unwrap_err().name, "psi_dot");
    assert_eq!(
        c.try_step(0.0, 0.0, &AttitudeCommand { psi: f64::NAN, ..ok }, 0.1).unwrap_err().name,
        "cmd.psi"
    );
    assert_eq!(
        c.try_step(0.0, 0.0, &AttitudeCommand { psi_dot: f64::NAN, ..ok }, 0.1).unwrap_err().name,
        "cmd.psi_dot"
    );
    assert_eq!(c.try_step(0.0, 0.0, &ok, -1.0).unwrap_err().name, "dt");
    assert_eq!(c.torque(f64::NAN, 0.0, &ok), 0.0);
    assert_eq!(c.estimate_rates(f64::NAN, 0.0, &ok), (0.0, 0.0));
    c.adapt(f64::NAN, 0.0, &ok, 0.1);
    assert_eq!(c.estimates(), (J0, 0.0));
    assert_eq!(c.set_estimates(f64::NAN, 0.0).unwrap_err().name, "j_hat");
    assert_eq!(c.set_estimates(1.0, f64::INFINITY).unwrap_err().name, "jdot_hat");
    assert_eq!(c.estimates(), (J0, 0.0));
    // dt = 0: torque, no update.
    let m = c.step(0.3, 0.0, &ok, 0.0);
    assert!(m < 0.0);
    assert_eq!(c.estimates(), (J0, 0.0));
}

// ------------------------------------------------------------------ closed-loop tests

/// A smooth commanded attitude and its two derivatives.
fn sinusoid(t: f64) -> AttitudeCommand {
    let (a, w) = (0.4, 0.7);
    AttitudeCommand {
        psi: -PI / 2.0 + a * (w * t).sin(),
        psi_dot: a * w * (w * t).cos(),
        psi_ddot: -a * w * w * (w * t).sin(),
    }
}

/// True plant J psi'' + J' psi' = M with J = j0 + jd t.
fn psi_ddot(t: f64, psi_dot: f64, m: f64, j0: f64, jd: f64) -> f64 {
    (m - jd * psi_dot) / (j0 + jd * t)
}

/// RK4 of the closed loop with the continuous controller; `f` maps (t, x) to dx/dt.
fn rk4<const N: usize>(x: &mut [f64; N], t: f64, h: f64, f: &impl Fn(f64, &[f64; N]) -> [f64; N]) {
    let add = |a: &[f64; N], b: &[f64; N], s: f64| {
        let mut o = *a;
        for i in 0..N {
            o[i] += s * b[i];
        }
        o
    };
    let k1 = f(t, x);
    let k2 = f(t + h / 2.0, &add(x, &k1, h / 2.0));
    let k3 = f(t + h / 2.0, &add(x, &k2, h / 2.0));
    let k4 = f(t + h, &add(x, &k3, h));
    for i in 0..N {
        x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
}

#[test]
fn exact_estimates_give_the_design_error_dynamics() {
    // Eq. 24: with Jh = J(t), Jdh = J' and M_z = M_c, e'' + beta1 e' + beta0 e = 0.
    let g0 = AdaptiveGains { gamma: 0.0, ..AdaptiveGains::paper() };
    let jd = -1.2; // kg m^2/s, J falls as propellant burns
    let f = |t: f64, x: &[f64; 2]| {
        let cmd = sinusoid(t);
        let c = AdaptiveAttitude::new(g0, J0 + jd * t, jd).unwrap();
        let m = c.torque(x[0], x[1], &cmd);
        [x[1], psi_ddot(t, x[1], m, J0, jd)]
    };
    let (e0, edot0) = (0.3, -0.2);
    let c0 = sinusoid(0.0);
    let mut x = [c0.psi + e0, c0.psi_dot + edot0];
    let (zeta, wn) = (0.7, 4.0);
    let wd = wn * (1.0_f64 - zeta * zeta).sqrt();
    let analytic = |t: f64| {
        (-zeta * wn * t).exp() * (e0 * (wd * t).cos() + (edot0 + zeta * wn * e0) / wd * (wd * t).sin())
    };
    let h = 1e-3;
    let mut worst: f64 = 0.0;
    for k in 0..6000 {
        let t = k as f64 * h;
        rk4(&mut x, t, h, &f);
        let t1 = t + h;
        let e = x[0] - sinusoid(t1).psi;
        worst = worst.max((e - analytic(t1)).abs());
    }
    assert!(worst < 1e-9, "max |e - e_analytic| = {worst:e}");
}

/// A persistently exciting command (two sinusoids, psi_c'' up to ~1.2 rad/s^2).
fn two_tone(t: f64) -> AttitudeCommand {
    let (a, w, b, v) = (0.5, 1.5, 0.3, 0.6);
    AttitudeCommand {
        psi: a * (w * t).sin() + b * (v * t).cos(),
        psi_dot: a * w * (w * t).cos() - b * v * (v * t).sin(),
        psi_ddot: -a * w * w * (w * t).sin() - b * v * v * (v * t).cos(),
    }
}

/// Lyapunov-like function of the adaptive loop with constant J:
/// V = x^T P x + ((Jh - J)^2 + (Jdh - J')^2) / (gamma J), x = (e, e'), with V' = -|x|^2.
fn lyapunov_v(p: [[f64; 2]; 2], x: [f64; 2], est: (f64, f64), j: f64, gamma: f64) -> f64 {
    let (e, e_dot) = (x[0], x[1]);
    p[0][0] * e * e
        + 2.0 * p[0][1] * e * e_dot
        + p[1][1] * e_dot * e_dot
        + ((est.0 - j).powi(2) + est.1.powi(2)) / (gamma * j)
}

struct ContinuousRun {
    /// max |e| over consecutive 10 s windows.
    window_max_e: Vec<f64>,
    /// V(0), V(T), int_0^T |x|^2 dt.
    v0: f64,
    v_end: f64,
    integral: f64,
    /// Largest increase of V over one step (<= 0 up to rounding if V is non-increasing).
    worst_increase: f64,
    estimates: (f64, f64),
}

/// Continuous-time adaptive loop (torque and Eq. 22 evaluated at every RK4 stage) on the plant
/// J psi'' = M_z with constant J; augmented state [psi, psi', Jh, Jdh], step 1 ms.
fn continuous_run(
    gains: AdaptiveGains,
    j: f64,
    jh0: f64,
    cmd_of: fn(f64) -> AttitudeCommand,
    t_end: f64,
) -> ContinuousRun {
    let base = AdaptiveAttitude::new(gains, jh0, 0.0).unwrap();
    let f = |t: f64, x: &[f64; 4]| {
        let cmd = cmd_of(t);
        let mut c = base;
        c.set_estimates(x[2], x[3]).unwrap();
        let m = c.torque(x[0], x[1], &cmd);
        let (dj, djd) = c.estimate_rates(x[0], x[1], &cmd);
        [x[1], psi_ddot(t, x[1], m, j, 0.0), dj, djd]
    };
    let p = base.p();
    let err = |t: f64, x: &[f64; 4]| {
        let cmd = cmd_of(t);
        [x[0] - cmd.psi, x[1] - cmd.psi_dot]
    };
    let v_of = |t: f64, x: &[f64; 4]| {
        if gains.gamma > 0.0 { lyapunov_v(p, err(t, x), (x[2], x[3]), j, gains.gamma) } else { f64::NAN }
    };
    let c0 = cmd_of(0.0);
    let mut x = [c0.psi + 0.3, c0.psi_dot - 0.1, jh0, 0.0];
    let h = 1e-3;
    let n = (t_end / h).round() as usize;
    let per_window = (10.0 / h).round() as usize;
    let v0 = v_of(0.0, &x);
    let (mut v_prev, mut integral, mut worst_increase) = (v0, 0.0, f64::NEG_INFINITY);
    let sq = |t: f64, x: &[f64; 4]| {
        let e = err(t, x);
        e[0] * e[0] + e[1] * e[1]
    };
    let mut q_prev = sq(0.0, &x);
    let mut window_max_e = Vec::new();
    let mut wmax: f64 = 0.0;
    for k in 0..n {
        let t = k as f64 * h;
        rk4(&mut x, t, h, &f);
        let t1 = t + h;
        let v = v_of(t1, &x);
        worst_increase = worst_increase.max(v - v_prev);
        v_prev = v;
        let q = sq(t1, &x);
        integral += 0.5 * h * (q + q_prev);
        q_prev = q;
        wmax = wmax.max(err(t1, &x)[0].abs());
        if (k + 1) % per_window == 0 {
            window_max_e.push(wmax);
            wmax = 0.0;
        }
    }
    ContinuousRun { window_max_e, v0, v_end: v_prev, integral, worst_increase, estimates: (x[2], x[3]) }
}

#[test]
fn continuous_adaptation_decreases_lyapunov_function_paper_scale() {
    // The paper's gains and vehicle inertia (J constant so that V' = -|x|^2 holds exactly),
    // estimate 50% off either way.
    for jh0 in [0.5 * J0, 1.5 * J0] {
        let run = continuous_run(AdaptiveGains::paper(), J0, jh0, sinusoid, 20.0);
        assert!(run.worst_increase <= 1e-12 * run.v0, "Jh0 = {jh0}: V increased by {:e}", run.worst_increase);
        assert!(run.v_end < run.v0);
        // V(0) - V(T) = int |x|^2 dt (trapezoid error only).
        let drop = run.v0 - run.v_end;
        assert!((drop - run.integral).abs() < 1e-6 * run.v0, "{drop} vs {}", run.integral);
        // The error falls from 0.3 rad to about 1e-2 rad after 10 s (the adaptation at this
        // inertia scale is slow: gamma / J = 0.12, so this is mostly the feedback's work).
        assert!(run.window_max_e[1] < 1.5e-2, "Jh0 = {jh0}: {:?}", run.window_max_e);
    }
}

#[test]
fn continuous_adaptation_converges_with_wrong_inertia() {
    // The rate of adaptation scales with gamma / J, so the law's asymptotic tracking shows up in
    // a minute with gamma / J = 100: unit inertia with the paper's gamma = 100 (the same dynamics
    // as J = 819 kg m^2 with gamma = 81 900). A persistently exciting two-tone command.
    let gains = AdaptiveGains::paper();
    let frozen = AdaptiveGains { gamma: 0.0, ..gains };
    for jh0 in [0.5, 1.5] {
        let run = continuous_run(gains, 1.0, jh0, two_tone, 60.0);
        let e = &run.window_max_e;
        assert!(run.worst_increase <= 1e-12 * run.v0, "V increased by {:e}", run.worst_increase);
        assert!(((run.v0 - run.v_end) - run.integral).abs() < 1e-6 * run.v0);
        // |e| shrinks window after window to ~1e-5 rad.
        for w in e.windows(2).skip(1) {
            assert!(w[1] < w[0], "Jh0 = {jh0}: {e:?}");
        }
        assert!(e[5] < 1e-4, "Jh0 = {jh0}: {e:?}");
        // With this excitation the estimates converge too.
        assert!((run.estimates.0 - 1.0).abs() < 1e-2 && run.estimates.1.abs() < 1e-2, "{:?}", run.estimates);

        // Without adaptation the error also decays from 0.3 rad, but only to a residual set by
        // the inertia error (2-9e-2 rad here), which the adaptive law removes.
        let fixed = continuous_run(frozen, 1.0, jh0, two_tone, 60.0);
        assert_eq!(fixed.estimates, (jh0, 0.0));
        assert!(fixed.window_max_e[5] < 0.1);
        assert!(fixed.window_max_e[5] > 100.0 * e[5], "{:?} vs {e:?}", fixed.window_max_e);
    }
}

/// The flight-software loop: controller sampled every 0.1 s (zero-order hold on the torque,
/// forward-Euler adaptation inside `step`), true J decreasing linearly, plant integrated by RK4
/// at 1 ms. Returns (max |e| over [t_late, t_end], max |e| overall, estimates at the end).
#[allow(clippy::too_many_arguments)]
fn sampled_run(
    gains: AdaptiveGains,
    j0: f64,
    jh0: f64,
    jd: f64,
    e0: f64,
    cmd_of: impl Fn(f64) -> AttitudeCommand,
    t_late: f64,
    t_end: f64,
) -> (f64, f64, (f64, f64)) {
    let mut c = AdaptiveAttitude::new(gains, jh0, 0.0).unwrap();
    let c0 = cmd_of(0.0);
    let mut x = [c0.psi + e0, c0.psi_dot];
    let (dt_c, h) = (0.1, 1e-3);
    let sub = (dt_c / h) as usize;
    let cycles = (t_end / dt_c).round() as usize;
    let mut max_late: f64 = 0.0;
    let mut max_all: f64 = 0.0;
    for k in 0..cycles {
        let t0 = k as f64 * dt_c;
        let m = c.step(x[0], x[1], &cmd_of(t0), dt_c);
        assert!(m.is_finite());
        for i in 0..sub {
            let t = t0 + i as f64 * h;
            rk4(&mut x, t, h, &|t, x: &[f64; 2]| [x[1], psi_ddot(t, x[1], m, j0, jd)]);
            let e = x[0] - cmd_of(t + h).psi;
            max_all = max_all.max(e.abs());
            if t + h >= t_late {
                max_late = max_late.max(e.abs());
            }
        }
    }
    (max_late, max_all, c.estimates())
}

#[test]
fn sampled_adaptive_tracking_converges_with_wrong_inertia() {
    // As flown (model §9): controller and forward-Euler adaptation every 0.1 s, torque held, true
    // J falling at 1 kg m^2/s; paper gains, estimate 50% off. The error falls from 0.3 rad to
    // about 1e-2 rad within 10 s and stays there.
    let gains = AdaptiveGains::paper();
    for jh0 in [0.5 * J0, 1.5 * J0] {
        let (late, all, (jh, jdh)) = sampled_run(gains, J0, jh0, -1.0, 0.3, sinusoid, 10.0, 30.0);
        assert!(all < 0.31, "Jh0 = {jh0}: no overshoot beyond the initial error, {all}");
        assert!(late < 1.5e-2, "Jh0 = {jh0}: late |e| = {late}");
        assert!(jh.is_finite() && jdh.is_finite() && jh > 0.0, "estimates {jh}, {jdh}");
    }
}

#[test]
fn sampled_regulation_without_adaptation_still_decays() {
    // gamma = 0, inertia 50% off: the loop stays stable and a constant attitude is reached.
    let g0 = AdaptiveGains { gamma: 0.0, ..AdaptiveGains::paper() };
    let hold = |_t: f64| AttitudeCommand { psi: 0.2, psi_dot: 0.0, psi_ddot: 0.0 };
    for jh0 in [0.5 * J0, 1.5 * J0] {
        let (late, _, est) = sampled_run(g0, J0, jh0, -1.0, 0.4, hold, 8.0, 12.0);
        assert_eq!(est, (jh0, 0.0));
        assert!(late < 1e-3, "Jh0 = {jh0}: late |e| = {late}");
    }
}

#[test]
fn step_with_limit_freezes_the_adaptation_only_while_the_command_saturates() {
    let cmd = AttitudeCommand { psi: 0.0, psi_dot: 0.0, psi_ddot: 0.0 };
    let fresh = || AdaptiveAttitude::new(AdaptiveGains::paper(), 819.0, 0.0).unwrap();
    // A 0.3 rad error commands |M_c| = 819 * 16 * 0.3 ~ 3900 N m.
    let mut plain = fresh();
    let mut limited = fresh();
    let m_plain = plain.step(0.3, 0.0, &cmd, 0.1);
    let m_limited = limited.step_with_limit(0.3, 0.0, &cmd, 0.1, 400.0);
    assert_eq!(m_plain, m_limited, "the torque command is the same");
    assert!(m_plain.abs() > 400.0);
    assert_ne!(plain.estimates(), (819.0, 0.0), "the plain law adapts");
    assert_eq!(limited.estimates(), (819.0, 0.0), "saturated: no update");
    // Below the limit the update is the plain law's.
    let mut a = fresh();
    let mut b = fresh();
    a.step(0.01, 0.02, &cmd, 0.1);
    b.step_with_limit(0.01, 0.02, &cmd, 0.1, 400.0);
    assert_eq!(a.estimates(), b.estimates());
    assert_ne!(a.estimates(), (819.0, 0.0));
    // An infinite limit is the plain law.
    let mut c = fresh();
    c.step_with_limit(0.3, 0.0, &cmd, 0.1, f64::INFINITY);
    assert_eq!(c.estimates(), plain.estimates());
}
