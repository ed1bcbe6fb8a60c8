//! Phase (a) locally-flat guidance (model §3.1, 10; paper Eqs. 15-20).

use gnc_core::GuidanceError;
use gnc_core::{
    FlatGuess, FlatGuidance, FlatProblem, FlatSolution, FlatSolverSettings, mean_thrust_acceleration,
};
use proptest::prelude::*;
use serde::Deserialize;

const MU: f64 = 4.902800066e12;
const R_M: f64 = 1_737_400.0;
const OMEGA_M: f64 = 2.6617e-6;
const X_F: f64 = R_M + 50.0;
const VY_F: f64 = OMEGA_M * R_M;

#[derive(Debug, Deserialize)]
struct Vectors {
    cases: Vec<Case>,
}

#[derive(Debug, Deserialize)]
struct Case {
    name: String,
    x0: f64,
    vx0: f64,
    vy0: f64,
    g: f64,
    a: f64,
    x_f: f64,
    vy_f: f64,
    lambda1: f64,
    lambda3: f64,
    t_go: f64,
    max_abs_residual: f64,
}

impl Case {
    fn problem(&self) -> FlatProblem {
        FlatProblem::new(self.x0, self.vx0, self.vy0, self.g, self.a, self.x_f, self.vy_f).unwrap()
    }
    fn solution(&self) -> FlatGuess {
        FlatGuess { lambda1: self.lambda1, lambda3: self.lambda3, t_go: self.t_go }
    }
}

fn vectors() -> Vec<Case> {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data/flat_guidance.json");
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {path}: {e}"));
    let v: Vectors = serde_json::from_str(&text).unwrap();
    assert!(v.cases.len() >= 5);
    v.cases
}

/// Every number of `key` in the JSON text, in order, read by `str::parse` (correctly rounded;
/// serde_json's default parser can be one ulp off, e.g. for `max_abs_residual` of the first case).
fn json_numbers(text: &str, key: &str) -> Vec<f64> {
    let tag = format!("\"{key}\": ");
    text.match_indices(&tag)
        .map(|(i, _)| {
            let rest = &text[i + tag.len()..];
            let token = &rest[..rest.find([',', '\n', '}']).unwrap_or(rest.len())];
            token.trim().parse().unwrap_or_else(|e| panic!("{key}: `{token}`: {e}"))
        })
        .collect()
}

/// `tests/data/flat_guidance.csv`, the copy of the vectors the C program reads
/// (`examples/c/replay.c`), holds the JSON's cases bit for bit, in order.
#[test]
fn the_csv_copy_is_the_json_bit_for_bit() {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../tests/data");
    let read = |name: &str| {
        let path = format!("{dir}/{name}");
        std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("reading {path}: {e}"))
    };
    let (csv, json) = (read("flat_guidance.csv"), read("flat_guidance.json"));
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(header.join(","), "name,x0,vx0,vy0,g,a,x_f,vy_f,lambda1,lambda3,t_go,max_abs_residual");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    let names: Vec<String> = vectors().into_iter().map(|c| c.name).collect();
    assert_eq!(rows.iter().map(|r| r[0]).collect::<Vec<_>>(), names, "one row per case, in order");
    for (col, key) in header.iter().enumerate().skip(1) {
        let want = json_numbers(&json, key);
        let got: Vec<f64> = rows.iter().map(|r| r[col].parse().unwrap()).collect();
        assert_eq!(
            got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            want.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            "{key}"
        );
    }
}

/// Targets recomputed independently of the solver's residual, through `state()`.
fn target_error(p: &FlatProblem, s: &FlatSolution) -> f64 {
    let st = p.state(s.lambda1, s.lambda3, s.t_go);
    (st.x - p.x_f).abs().max(st.vx.abs()).max((st.vy - p.vy_f).abs())
}

/// The vectors' (L1, L3) pinned by our solution: L1 moves x(t_go) by ~a t_go^3 / 6 per unit
/// (~1e8 m at periselenium), so agreement of the residuals to ~1e-9 m pins L1 to ~1e-17
/// absolute; the vectors themselves were solved to ~1e-12 in their own evaluation, and our
/// closed form evaluates their point to <= 1e-7 m. 1e-8 relative (with a tiny absolute floor for
/// L3 near 0) is therefore a loose bound; what is observed is <= 5e-11 relative.
fn assert_matches(case: &Case, s: &FlatSolution, what: &str) {
    let n = &case.name;
    assert!((s.t_go / case.t_go - 1.0).abs() <= 1e-9, "{n} ({what}): t_go {} vs {}", s.t_go, case.t_go);
    assert!(
        (s.lambda1 - case.lambda1).abs() <= 1e-8 * case.lambda1.abs() + 1e-15,
        "{n} ({what}): L1 {} vs {}",
        s.lambda1,
        case.lambda1
    );
    assert!(
        (s.lambda3 - case.lambda3).abs() <= 1e-8 * case.lambda3.abs() + 1e-12,
        "{n} ({what}): L3 {} vs {}",
        s.lambda3,
        case.lambda3
    );
    let p = case.problem();
    assert!(s.residual <= 1e-9, "{n} ({what}): residual {}", s.residual);
    assert!(target_error(&p, s) <= 1e-8, "{n} ({what}): targets {}", target_error(&p, s));
}

#[test]
fn vectors_from_paper_guess() {
    let gd = FlatGuidance::default();
    for case in vectors() {
        let p = case.problem();
        // Their solution is a solution of our closed form too.
        let r = p.residuals(&case.solution());
        let rmax = r.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(
            rmax <= 1e-6,
            "{}: vectors' point has residual {rmax} here (theirs {})",
            case.name,
            case.max_abs_residual
        );
        let s = gd.solve(&p, None).unwrap_or_else(|e| panic!("{}: {e}", case.name));
        assert!(s.iterations <= 10, "{}: {} iterations", case.name, s.iterations);
        assert_matches(&case, &s, "paper guess");
    }
}

#[test]
fn vectors_from_perturbed_warm_starts() {
    let gd = FlatGuidance::default();
    for case in vectors() {
        let p = case.problem();
        let sol = case.solution();
        for (f1, f3, d3, ft) in [
            (1.04, 0.97, 0.01, 1.03),
            (0.96, 1.03, -0.01, 0.97),
            (1.0, 1.0, 0.02, 1.05),
            (1.1, 0.9, 0.0, 1.0),
        ] {
            let guess =
                FlatGuess { lambda1: sol.lambda1 * f1, lambda3: sol.lambda3 * f3 + d3, t_go: sol.t_go * ft };
            let s = gd.solve(&p, Some(guess)).unwrap_or_else(|e| panic!("{}: {e}", case.name));
            assert_matches(&case, &s, "perturbed warm start");
        }
    }
}

/// Warm start as in flight: the solution of the problem 5 s earlier (state back-propagated along
/// the solution, g and a as they were then), shifted by 5 s.
#[test]
fn vectors_from_shifted_previous_solution() {
    let gd = FlatGuidance::default();
    for case in vectors() {
        let p = case.problem();
        let back = p.state(case.lambda1, case.lambda3, -5.0);
        let prev =
            FlatProblem::new(back.x, back.vx, back.vy, MU / (back.x * back.x), case.a * 0.996, p.x_f, p.vy_f)
                .unwrap();
        let prev_sol = gd.solve(&prev, None).unwrap();
        let s = gd.solve(&p, Some(prev_sol.shifted(5.0))).unwrap();
        assert_matches(&case, &s, "shifted");
        assert!(s.iterations <= 5, "{}: {} iterations from the shifted guess", case.name, s.iterations);
    }
}

#[test]
fn converged_guess_takes_no_iteration() {
    let gd = FlatGuidance::default();
    for case in vectors() {
        let p = case.problem();
        let s = gd.solve(&p, None).unwrap();
        let again = gd.solve(&p, Some(s.guess())).unwrap();
        assert_eq!(again.iterations, 0);
        assert_eq!(again.t_go, s.t_go);
    }
}

#[test]
fn shift_follows_the_same_trajectory() {
    // The costate shift (L1, L3 - L1 dt, t_go - dt) re-bases the same thrust history at t_k + dt.
    let gd = FlatGuidance::default();
    for case in vectors() {
        let p = case.problem();
        let s = gd.solve(&p, None).unwrap();
        let dt = 5.0_f64.min(0.3 * s.t_go);
        let here = p.state(s.lambda1, s.lambda3, dt);
        let later = FlatProblem::new(here.x, here.vx, here.vy, p.g, p.a, p.x_f, p.vy_f).unwrap();
        let g = s.shifted(dt);
        assert_eq!(g.lambda1, s.lambda1);
        for tau in [0.0, 1.0, 0.5 * g.t_go, g.t_go] {
            let a = p.state(s.lambda1, s.lambda3, dt + tau);
            let b = later.state(g.lambda1, g.lambda3, tau);
            let scale = p.a * (dt + tau) * (dt + tau) + 1.0;
            assert!((a.x - b.x).abs() <= 1e-9 * scale, "{}: x {} vs {}", case.name, a.x, b.x);
            assert!((a.vx - b.vx).abs() <= 1e-11 * scale && (a.vy - b.vy).abs() <= 1e-11 * scale);
            let sl = FlatSolution {
                lambda1: g.lambda1,
                lambda3: g.lambda3,
                t_go: g.t_go,
                iterations: 0,
                evaluations: 0,
                residual: 0.0,
            };
            assert!((s.theta(dt + tau) - sl.theta(tau)).abs() <= 1e-12);
        }
        let s2 = gd.solve(&later, Some(g)).unwrap();
        assert!(s2.iterations <= 1, "{}", s2.iterations);
        assert!((s2.t_go - g.t_go).abs() <= 1e-9 * g.t_go);
    }
}

/// Fixed-step RK4 of x' = vx, vx' = a sin(theta(t)) - g, vy' = a cos(theta(t)) (Eq. 4, 15), in
/// displacements from the initial state to keep rounding out of the comparison.
fn rk4(p: &FlatProblem, l1: f64, l3: f64, t_end: f64, steps: usize) -> (f64, f64, f64) {
    let acc = |t: f64| {
        let s = l3 - l1 * t;
        let r = (1.0 + s * s).sqrt();
        (p.a * (-s / r) - p.g, p.a * (-1.0 / r))
    };
    let h = t_end / steps as f64;
    let (mut dx, mut dvx, mut dvy) = (0.0, 0.0, 0.0);
    for i in 0..steps {
        let t = i as f64 * h;
        let (ax1, ay1) = acc(t);
        let (ax2, ay2) = acc(t + 0.5 * h);
        let (ax4, ay4) = acc(t + h);
        let vx = p.vx0 + dvx;
        // x'' depends on t only, so the RK4 stages of x use the velocity stages.
        let k1x = vx;
        let k2x = vx + 0.5 * h * ax1;
        let k3x = vx + 0.5 * h * ax2;
        let k4x = vx + h * ax2;
        dx += h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x);
        dvx += h / 6.0 * (ax1 + 4.0 * ax2 + ax4);
        dvy += h / 6.0 * (ay1 + 4.0 * ay2 + ay4);
    }
    (dx, dvx, dvy)
}

#[test]
fn closed_form_matches_rk4() {
    let cases = vectors();
    let base = cases[0].problem();
    let mut runs: Vec<(FlatProblem, f64, f64, f64, &str)> =
        cases.iter().map(|c| (c.problem(), c.lambda1, c.lambda3, c.t_go, "vector")).collect();
    runs.push((base, 1e-7, -0.35, 500.0, "L1 = 1e-7 (series)"));
    runs.push((base, -1.3e-7, 0.2, 500.0, "L1 = -1.3e-7 (series)"));
    runs.push((base, 0.0, -0.35, 500.0, "L1 = 0"));
    runs.push((base, 1e-13, 0.0, 500.0, "L1 = 1e-13, L3 = 0"));
    runs.push((base, -2e-3, -0.6, 500.0, "negative L1"));
    runs.push((base, -0.05, -20.0, 400.0, "negative L1, large |L3|"));
    runs.push((base, 7.8, 409.8, 170.0, "very large L1, L3 (switch down-up)"));
    runs.push((base, 0.0028856604275582735, 0.0, 600.2, "paper guess"));
    for (p, l1, l3, t, name) in runs {
        let (dx, dvx, dvy) = rk4(&p, l1, l3, t, 100_000);
        let st = p.state(l1, l3, t);
        let scale_x = (p.a + p.g) * t * t + p.vx0.abs() * t;
        let scale_v = (p.a + p.g) * t;
        let ex = ((st.x - p.x0) - dx).abs() / scale_x;
        let evx = ((st.vx - p.vx0) - dvx).abs() / scale_v;
        let evy = ((st.vy - p.vy0) - dvy).abs() / scale_v;
        assert!(ex <= 1e-9 && evx <= 1e-9 && evy <= 1e-9, "{name}: relative errors {ex:e} {evx:e} {evy:e}");
    }
}

#[test]
fn closed_form_is_smooth_through_l1_zero_and_series_switch() {
    // Sweep L1 through 0 and through the point where the half-angle series hands over to the
    // closed forms (|asinh(L3) - asinh(L3 - L1 t)| = 4): second differences must stay at the
    // size of the true curvature (no jump between branches).
    let p = vectors()[0].problem();
    let t = 300.0;
    let l3 = 0.3;
    let l1_switch = (l3 - (libm::asinh(l3) - 4.0).sinh()) / t;
    for centre in [0.0, l1_switch, -l1_switch * 0.2] {
        let h = 1e-9 + 1e-9 * centre.abs();
        let xs: Vec<f64> = (-20..=20).map(|i| p.state(centre + i as f64 * h, l3, t).x - p.x0).collect();
        let d2: Vec<f64> = xs.windows(3).map(|w| w[0] - 2.0 * w[1] + w[2]).collect();
        let d2max = d2.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        let d1 = (xs[40] - xs[0]).abs() / 40.0;
        // Smooth: second differences ~ x'' h^2, far below first differences.
        assert!(d2max <= 1e-4 * d1 + 1e-8, "L1 around {centre}: d2 {d2max:e} vs d1 {d1:e}");
    }
}

fn fd_jacobian(p: &FlatProblem, u: &FlatGuess) -> [[f64; 3]; 3] {
    // Absolute steps: L3 = 0 exactly at the paper's guess, L1 near 0 in descending starts.
    let h = [1e-9, 1e-6, 1e-4];
    let mut j = [[0.0; 3]; 3];
    for k in 0..3 {
        let mut up = *u;
        let mut dn = *u;
        match k {
            0 => {
                up.lambda1 += h[0];
                dn.lambda1 -= h[0];
            }
            1 => {
                up.lambda3 += h[1];
                dn.lambda3 -= h[1];
            }
            _ => {
                up.t_go += h[2];
                dn.t_go -= h[2];
            }
        }
        let fu = p.residuals(&up);
        let fd = p.residuals(&dn);
        for i in 0..3 {
            j[i][k] = (fu[i] - fd[i]) / (2.0 * h[k]);
        }
    }
    j
}

#[test]
fn analytic_jacobian_matches_finite_differences() {
    let cases = vectors();
    let base = cases[0].problem();
    let gd = FlatGuidance::default();
    let mut points: Vec<(FlatProblem, FlatGuess)> =
        cases.iter().map(|c| (c.problem(), c.solution())).collect();
    points.push((base, gd.paper_guess(&base).unwrap())); // L3 = tan(pi) ~ 0
    for (l1, l3, t) in [
        (0.0, -0.3, 500.0),
        (1e-8, 0.0, 400.0),
        (-3e-6, 0.4, 500.0),
        (-2e-3, -0.6, 300.0),
        (0.05, 2.0, 100.0),
        (0.2, 1.0, 60.0),
    ] {
        points.push((base, FlatGuess { lambda1: l1, lambda3: l3, t_go: t }));
    }
    for (p, u) in points {
        let ja = p.jacobian(&u);
        let jf = fd_jacobian(&p, &u);
        for k in 0..3 {
            let scale = (0..3).fold(0.0f64, |m, i| m.max(ja[i][k].abs()));
            for i in 0..3 {
                assert!(
                    (ja[i][k] - jf[i][k]).abs() <= 1e-6 * scale,
                    "u={u:?} d F{i}/d u{k}: analytic {} vs fd {}",
                    ja[i][k],
                    jf[i][k]
                );
            }
        }
    }
}

#[test]
fn attitude_command_follows_theta() {
    let s = FlatSolution {
        lambda1: 0.002,
        lambda3: 0.0,
        t_go: 500.0,
        iterations: 0,
        evaluations: 0,
        residual: 0.0,
    };
    // Periselenium: thrust against v_y (theta = 180 deg) is psi = -90 deg at xi = 0 (model §1).
    let c = s.attitude_command(0.0, 0.0);
    assert!((c.psi + std::f64::consts::FRAC_PI_2).abs() < 1e-15);
    assert!((c.psi_dot - 0.002).abs() < 1e-15);
    assert_eq!(c.psi_ddot, 0.0);
    for t in [0.0, 100.0, 250.0, 499.0] {
        let xi = 0.1;
        let c = s.attitude_command(xi, t);
        assert!((c.psi - (xi + std::f64::consts::FRAC_PI_2 - s.theta(t))).abs() < 1e-15);
        assert_eq!(c.psi_dot, -s.theta_dot(t));
        assert_eq!(c.psi_ddot, -s.theta_ddot(t));
        let th = s.theta(t);
        assert!(th > std::f64::consts::FRAC_PI_2 && th < 1.5 * std::f64::consts::PI);
        assert!((th.tan() - s.tan_theta(t)).abs() <= 1e-12 * (1.0 + s.tan_theta(t).abs()));
        // psi' and psi'' are the derivatives of psi.
        let h = 1e-3;
        let fd = (s.attitude_command(xi, t + h).psi - s.attitude_command(xi, t - h).psi) / (2.0 * h);
        assert!((fd - c.psi_dot).abs() < 1e-9);
        let fd2 = (s.attitude_command(xi, t + h).psi_dot - s.attitude_command(xi, t - h).psi_dot) / (2.0 * h);
        assert!((fd2 - c.psi_ddot).abs() < 1e-11);
    }
}

#[test]
fn mean_thrust_acceleration_is_the_interval_mean() {
    let (thrust, mass, c, dt) = (4730.0, 1283.0, 3000.0, 5.0);
    let a = mean_thrust_acceleration(thrust, mass, c, dt).unwrap();
    let n = thrust / mass;
    // Simpson on n c / (c - n t).
    let m = 1000;
    let f = |t: f64| n * c / (c - n * t);
    let h = dt / m as f64;
    let mut sum = f(0.0) + f(dt);
    for i in 1..m {
        sum += if i % 2 == 1 { 4.0 } else { 2.0 } * f(i as f64 * h);
    }
    let mean = sum * h / 3.0 / dt;
    assert!((a - mean).abs() < 1e-12, "{a} vs {mean}");
    assert!((a - 3.69804476478286).abs() < 1e-13);
    assert!(a > n);
    assert_eq!(mean_thrust_acceleration(thrust, 1.0, c, dt).unwrap_err().name, "dt");
    assert_eq!(mean_thrust_acceleration(-1.0, mass, c, dt).unwrap_err().name, "thrust");
    assert_eq!(mean_thrust_acceleration(thrust, 0.0, c, dt).unwrap_err().name, "mass");
    assert_eq!(
        mean_thrust_acceleration(thrust, mass, f64::INFINITY, dt).unwrap_err().name,
        "exhaust_velocity"
    );
    assert_eq!(mean_thrust_acceleration(thrust, mass, c, f64::NAN).unwrap_err().name, "dt");
}

fn invalid_name(e: GuidanceError) -> &'static str {
    match e {
        GuidanceError::InvalidInput(g) => g.name,
        other => panic!("expected InvalidInput, got {other:?}"),
    }
}

#[test]
fn invalid_inputs_are_named() {
    let ok = [1752400.0, 0.0, 1692.0, 1.6, 3.7, X_F, VY_F];
    let names = ["x0", "vx0", "vy0", "g", "a", "x_f", "vy_f"];
    let gd = FlatGuidance::default();
    for (i, name) in names.iter().enumerate() {
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let mut v = ok;
            v[i] = bad;
            assert_eq!(FlatProblem::from_slice(&v).unwrap_err().name, *name);
            // solve() validates the public fields too.
            let p = FlatProblem { x0: v[0], vx0: v[1], vy0: v[2], g: v[3], a: v[4], x_f: v[5], vy_f: v[6] };
            assert_eq!(invalid_name(gd.solve(&p, None).unwrap_err()), *name);
        }
    }
    for a in [0.0, -1.0] {
        let mut v = ok;
        v[4] = a;
        assert_eq!(FlatProblem::from_slice(&v).unwrap_err().name, "a");
    }
    let mut v = ok;
    v[3] = -1e-3;
    assert_eq!(FlatProblem::from_slice(&v).unwrap_err().name, "g");
    v[3] = 0.0;
    assert!(FlatProblem::from_slice(&v).is_ok(), "g = 0 is allowed");

    let p = FlatProblem::from_slice(&ok).unwrap();
    let good = FlatGuess { lambda1: 1e-3, lambda3: 0.0, t_go: 500.0 };
    for (guess, name) in [
        (FlatGuess { lambda1: f64::NAN, ..good }, "guess.lambda1"),
        (FlatGuess { lambda3: f64::INFINITY, ..good }, "guess.lambda3"),
        (FlatGuess { t_go: 0.0, ..good }, "guess.t_go"),
        (FlatGuess { t_go: -5.0, ..good }, "guess.t_go"),
        (FlatGuess { t_go: f64::NAN, ..good }, "guess.t_go"),
    ] {
        assert_eq!(invalid_name(gd.solve(&p, Some(guess)).unwrap_err()), name);
    }
    let bad_settings =
        FlatGuidance::new(FlatSolverSettings { tolerance: f64::NAN, ..FlatSolverSettings::default() });
    assert_eq!(invalid_name(bad_settings.solve(&p, None).unwrap_err()), "tolerance");
}

#[test]
fn unsolvable_problems_return_errors() {
    let gd = FlatGuidance::default();
    // The thrust of Eq. 15 always opposes v_y (cos(theta) < 0): v_y cannot grow to v_y,f.
    let p = FlatProblem::new(1752400.0, 0.0, 1.0, 1.6, 3.7, X_F, VY_F).unwrap();
    assert!(gd.solve(&p, None).is_err());
    let e = gd.solve(&p, Some(FlatGuess { lambda1: 1e-3, lambda3: 0.0, t_go: 100.0 })).unwrap_err();
    match e {
        GuidanceError::NoConvergence { residual, .. } => assert!(!residual.is_nan()),
        other => panic!("{other:?}"),
    }
    // An iteration budget too small to converge.
    let tight = FlatGuidance::new(FlatSolverSettings { max_iterations: 1, ..FlatSolverSettings::default() });
    let p = vectors()[0].problem();
    match tight.solve(&p, None).unwrap_err() {
        GuidanceError::NoConvergence { iterations, residual, .. } => {
            assert!(iterations >= 1);
            assert!(residual.is_finite() && residual > 0.0);
        }
        other => panic!("{other:?}"),
    }
    // Thrust weaker than gravity, falling fast: may or may not be solvable, must not panic.
    let p = FlatProblem::new(R_M + 500.0, -100.0, 10.0, 1.62, 0.5, X_F, VY_F).unwrap();
    if let Ok(s) = gd.solve(&p, None) {
        assert!(target_error(&p, &s) <= 1e-6);
    }
}

#[test]
fn settings_defaults_are_the_papers() {
    let s = FlatSolverSettings::default();
    assert_eq!((s.theta0_guess_deg, s.thetaf_guess_deg, s.max_iterations), (180.0, 120.0, 50));
    assert_eq!(s.validate(), Ok(()));
    assert!(s.tolerance > 0.0 && s.tolerance <= 1e-6);
    assert_eq!(FlatGuidance::default().settings, s);
    assert_eq!(FlatGuidance::new(s), FlatGuidance::default());
    // Eq. 19 at periselenium.
    let p = vectors()[0].problem();
    let g = FlatGuidance::default().paper_guess(&p).unwrap();
    let tan_f = (120f64.to_radians()).tan();
    let t_go = (p.vy_f - p.vy0) / p.a * (0.0 - tan_f) / (tan_f.asinh() - 0.0);
    assert!((g.t_go - t_go).abs() < 1e-9 * t_go);
    assert!(g.lambda3.abs() < 1e-15);
    assert!((g.lambda1 + tan_f / t_go).abs() < 1e-15);
}

/// A burn of ~2e6 s (far outside flight, found by proptest on CI): x(t_go) sums terms of
/// ~8e13 m, so no f64 evaluation settles it to 1e-6 m. The solver returns it within its
/// documented rounding floor, and the floor is what the periselenium solve sits far below.
#[test]
fn huge_burn_is_accepted_at_the_rounding_floor() {
    let p = FlatProblem::new(
        0.0,
        -9460.381465850232,
        0.0,
        17.31042183746926,
        17.31927330151465,
        -3966084.4520889577,
        -420.3816980631359,
    )
    .unwrap();
    let s = FlatGuidance::default().solve(&p, None).unwrap();
    let (floor_x, floor_v) = p.rounding_floor(s.t_go);
    assert!(floor_x > 1e-6, "this case is meant to sit above the tolerance: {floor_x}");
    let st = p.state(s.lambda1, s.lambda3, s.t_go);
    assert!((st.x - p.x_f).abs() <= 64.0 * floor_x, "{st:?} {s:?}");
    assert!(
        st.vx.abs() <= 1e-6f64.max(64.0 * floor_v) && (st.vy - p.vy_f).abs() <= 1e-6f64.max(64.0 * floor_v)
    );
    assert!(s.residual <= 64.0 * floor_x);
    // At the nominal periselenium the floors are 1.5e-10 m and 1.0e-12 m/s, >= 3 orders of
    // magnitude below the tolerance, so flight solves always meet the tolerance itself.
    let v = &vectors()[0];
    let (fx, fv) = v.problem().rounding_floor(v.t_go);
    assert!(fx < 1e-9 && fv < 1e-11, "{fx} {fv}");
}

#[test]
fn the_evaluation_bound_follows_the_solver_loops() {
    // 4 starts x (1 + max_iterations x (11 line-search points + 22 LM dampings)).
    let s = FlatSolverSettings::default();
    assert_eq!(s.max_evaluations(), 4 * (1 + 50 * 33));
    assert_eq!(s.max_evaluations(), 6604);
    let one = FlatSolverSettings { max_iterations: 1, ..s };
    assert_eq!(one.max_evaluations(), 4 * 34);
    let huge = FlatSolverSettings { max_iterations: u32::MAX, ..s };
    assert_eq!(huge.max_evaluations(), 4 * (1 + u64::from(u32::MAX) * 33));
}

/// The worst path of the solver's structure: every start used (a warm start, the paper's guess
/// and both bang-bang guesses) and every start runs out of iterations. The count stays within
/// the bound, and is at least one evaluation per start and per iteration.
#[test]
fn iteration_limited_solves_exhaust_every_start_within_the_bound() {
    let case = &vectors()[0];
    let p = case.problem();
    let far = FlatGuess { lambda1: case.lambda1 * 3.0, lambda3: 0.5, t_go: case.t_go * 0.5 };
    for max_iterations in [1, 2, 3] {
        let settings = FlatSolverSettings { max_iterations, ..FlatSolverSettings::default() };
        let bound = settings.max_evaluations();
        match FlatGuidance::new(settings).solve(&p, Some(far)) {
            Err(GuidanceError::NoConvergence { iterations, evaluations, residual }) => {
                assert_eq!(iterations, 4 * max_iterations, "every start runs out of iterations");
                assert!(residual.is_finite());
                let n = u64::from(evaluations);
                assert!(n >= 4 * (1 + u64::from(max_iterations)), "{n} evaluations");
                assert!(n <= bound, "{n} evaluations > the bound {bound}");
            }
            other => panic!("max_iterations {max_iterations}: {other:?}"),
        }
    }
}

/// An unsolvable problem (v_y0 < v_y,f: the thrust of Eq. 15 cannot raise v_y) from a warm
/// start: the starts that exist fail, within the bound, with the count reported in the error.
#[test]
fn unsolvable_solves_report_their_evaluations_within_the_bound() {
    let bound = FlatSolverSettings::default().max_evaluations();
    let p = FlatProblem::new(1752400.0, 0.0, 1.0, 1.6, 3.7, X_F, VY_F).unwrap();
    for guess in [
        FlatGuess { lambda1: 1e-3, lambda3: 0.0, t_go: 100.0 },
        FlatGuess { lambda1: -0.2, lambda3: 3.0, t_go: 1.0 },
        FlatGuess { lambda1: 50.0, lambda3: -40.0, t_go: 5000.0 },
    ] {
        match FlatGuidance::default().solve(&p, Some(guess)) {
            Err(GuidanceError::NoConvergence { evaluations, .. }) => {
                assert!(evaluations >= 1 && u64::from(evaluations) <= bound, "{evaluations}");
            }
            other => panic!("{guess:?}: {other:?}"),
        }
    }
}

/// The wide envelope of `wide_envelope_convergence_rate`, cold and warm: no solve spends more
/// evaluations than the bound (the largest count seen is printed; with `--nocapture`).
#[test]
fn wide_envelope_evaluations_stay_within_the_bound() {
    let gd = FlatGuidance::default();
    let bound = gd.settings.max_evaluations();
    let mut u = unit_draws(20_261_214);
    let mut worst = (0u32, 0u32);
    for _ in 0..4000 {
        let alt = 500.0 + 29_500.0 * u();
        let vx0 = -100.0 + 150.0 * u();
        let vy0 = 10.0 + 1990.0 * u();
        let a = 2.0 + 6.0 * u();
        let x0 = R_M + alt;
        let p = FlatProblem::new(x0, vx0, vy0, MU / (x0 * x0), a, X_F, VY_F).unwrap();
        let cold = gd.solve(&p, None).unwrap();
        let p2 = FlatProblem { vx0: p.vx0 - 0.5, vy0: p.vy0 * 0.995, ..p };
        let warm = gd.solve(&p2, Some(cold.guess())).unwrap();
        for s in [cold, warm] {
            assert!(s.evaluations >= 1 && u64::from(s.evaluations) <= bound, "{p:?}: {s:?}");
            worst = worst.max((s.evaluations, s.iterations));
        }
    }
    println!("wide envelope: at most {} evaluations ({} iterations); bound {bound}", worst.0, worst.1);
}

/// Uniform draws in [0, 1) from SplitMix64: a fixed, platform-independent sample.
fn unit_draws(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        (z ^ (z >> 31)) as f64 / 2f64.powi(64)
    }
}

/// The wide envelope of `wide_envelope_converges_or_errs` (altitude 0.5-30 km, v_x0 -100 to
/// 50 m/s, v_y0 10-2000 m/s, a 2-8 m/s^2), sampled at 4,000 fixed points from the paper's guess:
/// the solver converges on at least the rate measured when this test was written (see the
/// assertion), and every convergence meets the targets. A solver that gives up more often fails.
#[test]
fn wide_envelope_convergence_rate() {
    let mut u = unit_draws(20_261_214);
    let n = 4000;
    let (mut converged, mut warm) = (0, 0);
    for _ in 0..n {
        let alt = 500.0 + 29_500.0 * u();
        let vx0 = -100.0 + 150.0 * u();
        let vy0 = 10.0 + 1990.0 * u();
        let a = 2.0 + 6.0 * u();
        let x0 = R_M + alt;
        let p = FlatProblem::new(x0, vx0, vy0, MU / (x0 * x0), a, X_F, VY_F).unwrap();
        let gd = FlatGuidance::default();
        let cold = gd.solve(&p, None);
        if check_solution(&p, cold).unwrap() {
            converged += 1;
            let p2 = FlatProblem { vx0: p.vx0 - 0.5, vy0: p.vy0 * 0.995, ..p };
            if check_solution(&p2, gd.solve(&p2, Some(cold.unwrap().guess()))).unwrap() {
                warm += 1;
            }
        }
    }
    assert_eq!((converged, warm), (n, n), "cold and warm convergences out of {n}");
}

/// The evaluations a solve with the default settings reported (success or no convergence).
fn evaluations(r: &Result<FlatSolution, GuidanceError>) -> Option<u32> {
    match r {
        Ok(s) => Some(s.evaluations),
        Err(GuidanceError::NoConvergence { evaluations, .. }) => Some(*evaluations),
        Err(_) => None,
    }
}

fn check_solution(p: &FlatProblem, r: Result<FlatSolution, GuidanceError>) -> Result<bool, TestCaseError> {
    let bound = FlatSolverSettings::default().max_evaluations();
    if let Some(n) = evaluations(&r) {
        prop_assert!(u64::from(n) <= bound, "{n} evaluations > the bound {bound} for {p:?}: {r:?}");
    }
    match r {
        Ok(s) => {
            prop_assert!(s.lambda1.is_finite() && s.lambda3.is_finite() && s.t_go.is_finite());
            prop_assert!(s.t_go > 0.0);
            let e = target_error(p, &s);
            prop_assert!(e <= 1e-6, "targets missed by {e} for {p:?}: {s:?}");
            prop_assert!(s.residual <= 1e-6);
            Ok(true)
        }
        Err(GuidanceError::NoConvergence { residual, .. }) => {
            prop_assert!(!residual.is_nan());
            Ok(false)
        }
        Err(GuidanceError::Diverged { .. }) => Ok(false),
        Err(e @ GuidanceError::InvalidInput(_)) => {
            Err(TestCaseError::fail(format!("valid input rejected: {e}")))
        }
    }
}

/// Cases per property: `default`, or `PROPTEST_CASES` when set (`scripts/soak.sh` runs many
/// more, from fresh random seeds; `scripts/test.sh` pins `PROPTEST_RNG_SEED`).
fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(2000), ..ProptestConfig::default() })]

    /// Wide envelope: either the targets are met to 1e-6 or an Err comes back; no panic, no NaN.
    #[test]
    fn wide_envelope_converges_or_errs(
        alt in 500.0f64..30_000.0,
        vx0 in -100.0f64..50.0,
        vy0 in 10.0f64..2000.0,
        a in 2.0f64..8.0,
        warm in any::<bool>(),
    ) {
        let x0 = R_M + alt;
        let p = FlatProblem::new(x0, vx0, vy0, MU / (x0 * x0), a, X_F, VY_F).unwrap();
        let gd = FlatGuidance::default();
        let r = gd.solve(&p, None);
        let converged = check_solution(&p, r)?;
        if warm && converged {
            // Warm start from the solution of a slightly different problem.
            let s = r.unwrap();
            let p2 = FlatProblem { vx0: p.vx0 - 0.5, vy0: p.vy0 * 0.995, ..p };
            check_solution(&p2, gd.solve(&p2, Some(s.guess())))?;
        }
    }

    /// Anything finite and valid, far outside the flight envelope: no panic, no NaN, and a
    /// returned solution meets its targets.
    #[test]
    fn arbitrary_valid_inputs_never_panic(
        x0 in -1e7f64..1e7,
        vx0 in -1e4f64..1e4,
        vy0 in -1e4f64..1e4,
        g in 0.0f64..50.0,
        a in 1e-3f64..1e3,
        x_f in -1e7f64..1e7,
        vy_f in -1e3f64..1e3,
        guess in proptest::option::of((-1e3f64..1e3, -1e3f64..1e3, 1e-3f64..1e4)),
    ) {
        let p = FlatProblem::new(x0, vx0, vy0, g, a, x_f, vy_f).unwrap();
        let guess = guess.map(|(l1, l3, t)| FlatGuess { lambda1: l1, lambda3: l3, t_go: t });
        let r = FlatGuidance::default().solve(&p, guess);
        if let Ok(s) = r {
            // The solver's contract: within the tolerance, or within 64 rounding floors where
            // rounding alone exceeds it (burns of ~1e6 s, whose x terms reach ~1e14 m).
            let st = p.state(s.lambda1, s.lambda3, s.t_go);
            let (floor_x, floor_v) = p.rounding_floor(s.t_go);
            let (tol_x, tol_v) = (1e-6f64.max(64.0 * floor_x), 1e-6f64.max(64.0 * floor_v));
            prop_assert!(s.t_go > 0.0 && s.t_go.is_finite() && s.lambda1.is_finite() && s.lambda3.is_finite());
            prop_assert!((st.x - p.x_f).abs() <= tol_x && st.vx.abs() <= tol_v && (st.vy - p.vy_f).abs() <= tol_v,
                "{p:?} {s:?} {st:?} tolerances {tol_x} m, {tol_v} m/s");
            prop_assert!(s.residual <= tol_x.max(tol_v));
        } else {
            check_solution(&p, r)?;
        }
    }

    /// 3x the paper's periselenium dispersions (sigma 6 km, 150 m/s; drawn within +/- 3 sigma,
    /// altitude kept >= 1 km, velocity error direction uniform): 100% convergence from the
    /// paper's guess.
    #[test]
    fn dispersed_periselenium_always_converges(
        dalt in -18_000.0f64..18_000.0,
        dv in 0.0f64..450.0,
        dir in 0.0f64..std::f64::consts::TAU,
    ) {
        let rp = R_M + 15_000.0;
        let a_orb = R_M + 57_500.0;
        let v_p = (MU * (2.0 / rp - 1.0 / a_orb)).sqrt();
        prop_assert!((v_p - 1692.34).abs() < 0.01);
        let x0 = R_M + (15_000.0 + dalt).max(1000.0);
        let a = mean_thrust_acceleration(4730.0, 1283.0, 3000.0, 5.0).unwrap();
        let p = FlatProblem::new(x0, dv * dir.cos(), v_p + dv * dir.sin(), MU / (x0 * x0), a, X_F, VY_F).unwrap();
        let r = FlatGuidance::default().solve(&p, None);
        prop_assert!(r.is_ok(), "no convergence for {p:?}: {r:?}");
        prop_assert!(check_solution(&p, r)?);
    }
}
