//! The true minimum-time phase (a) (model §12) against the independent solutions of
//! `tests/data/optimal_phase_a.json` (indirect shooting with an adaptive 8th-order integrator at
//! rtol 1e-11, the nominal case also checked by a direct transcription: 360.1128 s).

use gnc_core::{OptimalGuess, OptimalGuidance, OptimalProblem, OptimalSettings, TiltLimit};
use serde::Deserialize;

#[derive(Debug, Deserialize)]
struct Vectors {
    constants: Constants,
    targets: Targets,
    cases: Vec<Case>,
}

#[derive(Debug, Deserialize)]
#[allow(non_snake_case)]
struct Constants {
    mu: f64,
    R_M: f64,
    J2: f64,
    thrust: f64,
    exhaust_velocity: f64,
}

#[derive(Debug, Deserialize)]
struct Targets {
    r: f64,
    v_t: f64,
}

#[derive(Debug, Deserialize)]
struct Initial {
    r: f64,
    v_r: f64,
    v_t: f64,
    mass: f64,
}

#[derive(Debug, Deserialize)]
struct Final {
    mass: f64,
}

#[derive(Debug, Deserialize)]
struct Case {
    initial: Initial,
    t_f: f64,
    lambda_v0_angle_rad: f64,
    lambda_r0: f64,
    #[serde(rename = "final")]
    end: Final,
}

fn vectors() -> Vectors {
    let text = include_str!("../../../tests/data/optimal_phase_a.json");
    serde_json::from_str(text).unwrap()
}

fn problem(v: &Vectors, c: &Case) -> OptimalProblem {
    OptimalProblem {
        r0: c.initial.r,
        v_r0: c.initial.v_r,
        v_t0: c.initial.v_t,
        m0: c.initial.mass,
        mu: v.constants.mu,
        radius: v.constants.R_M,
        j2: v.constants.J2,
        thrust: v.constants.thrust,
        exhaust_velocity: v.constants.exhaust_velocity,
        r_f: v.targets.r,
        v_t_f: v.targets.v_t,
        tilt_limit: TiltLimit::NONE,
    }
}

fn with_steps(steps: u32) -> OptimalGuidance {
    OptimalGuidance::new(OptimalSettings { steps, ..OptimalSettings::default() })
}

/// The nominal start: 360.11 s (model §12), within 0.05 s, and within 1 ms of
/// the independent solution (the accuracy the optimality gap needs).
#[test]
fn nominal_minimum_time_is_360_11_s() {
    let v = vectors();
    let sol = OptimalGuidance::default().solve(&problem(&v, &v.cases[0]), None).unwrap();
    assert!((sol.t_f - 360.11).abs() < 0.05, "{}", sol.t_f);
    assert!((sol.t_f - v.cases[0].t_f).abs() < 1e-3, "{} vs {}", sol.t_f, v.cases[0].t_f);
}

/// Every case from the flat first guess: t_f within 10 us of the independent solver (1 ms is
/// what the gap needs; 32 steps reach 5e-7 s), the costate
/// unknowns and the final mass agree, and the residuals are met.
#[test]
fn every_case_agrees_with_the_independent_solver() {
    let v = vectors();
    for (i, c) in v.cases.iter().enumerate() {
        let p = problem(&v, c);
        let sol = OptimalGuidance::default().solve(&p, None).unwrap();
        assert!((sol.t_f - c.t_f).abs() < 1e-5, "case {i}: {} vs {}", sol.t_f, c.t_f);
        assert!((sol.angle - c.lambda_v0_angle_rad).abs() < 1e-5, "case {i}: angle {}", sol.angle);
        assert!((sol.lambda_r0 - c.lambda_r0).abs() < 1e-7, "case {i}: lambda_r0 {}", sol.lambda_r0);
        assert!(sol.residual <= 1e-6);
        let end = sol.state(sol.t_f);
        assert!((end.m - c.end.mass).abs() < 1e-3, "case {i}: final mass {}", end.m);
        assert!((end.r - v.targets.r).abs() < 1e-6 && end.v_r.abs() < 1e-6);
    }
}

/// Step halving: 16 -> 32 -> 64 -> 128 steps (RK4's h^4: each halving divides the change of
/// t_f by about 16); the default 32 steps sit within 1e-5 s of the 128-step value (measured:
/// 5e-7 s), and 128 steps within 1e-5 s of the independent solver (measured: 2e-9 s), so the
/// minimum time is good to 1e-5 s, a hundred times inside the 1 ms the gap needs.
#[test]
fn step_halving_moves_t_f_by_less_than_10_us() {
    let v = vectors();
    for (i, c) in v.cases.iter().enumerate() {
        let p = problem(&v, c);
        let t: Vec<f64> =
            [16, 32, 64, 128].iter().map(|&n| with_steps(n).solve(&p, None).unwrap().t_f).collect();
        let d1 = (t[1] - t[0]).abs();
        let d2 = (t[2] - t[1]).abs();
        let d3 = (t[3] - t[2]).abs();
        eprintln!("case {i}: t_f {t:?}, changes {d1:e} {d2:e} {d3:e}");
        assert!((t[1] - t[3]).abs() < 1e-5, "case {i}: {t:?}");
        // Fourth order: a halving divides the change by ~16 (at least 8 allowing for rounding).
        assert!(d2 < d1 / 8.0 || d2 < 1e-8, "case {i}: {t:?}");
        assert!((t[3] - c.t_f).abs() < 1e-5, "case {i}: {} vs {}", t[3], c.t_f);
    }
}

/// The warm start of a later sample: the extremal shifted by 5 s solves the problem from its
/// own state at 5 s in one or two Newton steps with the same t_f - 5 (principle of optimality).
#[test]
fn shifted_solution_is_the_rest_of_the_extremal() {
    let v = vectors();
    let p = problem(&v, &v.cases[0]);
    let gd = OptimalGuidance::default();
    let sol = gd.solve(&p, None).unwrap();
    let s = sol.state(5.0);
    let later = OptimalProblem { r0: s.r, v_r0: s.v_r, v_t0: s.v_t, m0: s.m, ..p };
    let warm = gd.solve(&later, Some(sol.shifted(5.0))).unwrap();
    assert!((warm.t_f - (sol.t_f - 5.0)).abs() < 1e-4, "{} vs {}", warm.t_f, sol.t_f - 5.0);
    assert!(warm.iterations <= 2, "{}", warm.iterations);
}

/// Bad input is an error naming the argument, never a panic or a NaN.
#[test]
fn bad_input_names_the_argument() {
    let v = vectors();
    let p = problem(&v, &v.cases[0]);
    let gd = OptimalGuidance::default();
    let g = OptimalGuess { angle: f64::NAN, lambda_r0: 0.0, t_f: 300.0 };
    let e = gd.solve(&p, Some(g)).unwrap_err();
    assert!(e.to_string().contains("guess.angle"), "{e}");
    let e = gd.solve(&OptimalProblem { thrust: -1.0, ..p }, None).unwrap_err();
    assert!(e.to_string().contains("thrust"), "{e}");
    // No thrust can stop this: the mass burns out before the target (t_f >= burnout) or the
    // Newton iteration finds no extremal; an error either way.
    let weak = OptimalProblem { thrust: 500.0, ..p };
    assert!(gd.solve(&weak, None).is_err());
}

/// The flight computer's warm solves use `warm_steps` (16) RK4 steps. Against the same warm
/// solve at 64 steps, from a measured state off the extremal:
/// - the minimum-time problem at an early sample: t_f within 1e-5 s and the attitude command
///   over the next 5 s sample within 1e-5 rad (measured: 7.5e-6 s, 5e-7 rad);
/// - the flight problem with its terminal tilt limit, at 355, 60, 14 and 10 s to go: within
///   1e-4 s and 1e-3 rad (measured: at most 6.7e-5 s and 3.6e-4 rad = 0.02 deg, at 60 s to go).
///   The tilt's transition into the cone is only continuously differentiable, which limits the
///   accuracy near the end; 0.02 deg is inside the attitude loop's own tracking error, and the
///   campaigns at 16 warm steps land every run (docs/results.md, "Optimality").
#[test]
fn warm_solves_at_16_steps_match_64_steps() {
    let v = vectors();
    let free = problem(&v, &v.cases[0]);
    let limited = OptimalProblem { tilt_limit: OptimalSettings::default().tilt_limit(), ..free };
    let gd = OptimalGuidance::default();
    assert_eq!(gd.settings.warm_steps, 16);
    let fine = OptimalGuidance::new(OptimalSettings { warm_steps: 64, ..OptimalSettings::default() });
    let cases = [
        (free, 355.0, 1e-5, 1e-5),
        (limited, 355.0, 1e-4, 1e-3),
        (limited, 60.0, 1e-4, 1e-3),
        (limited, 14.0, 1e-4, 1e-3),
        (limited, 10.0, 1e-4, 1e-3),
    ];
    for (p, t_go, dt_bound, psi_bound) in cases {
        let sol = gd.solve(&p, None).unwrap();
        let t = sol.t_f - t_go;
        let s = sol.state(t);
        // A measured state off the extremal, as in the benchmark.
        let later = OptimalProblem { r0: s.r + 0.5, v_r0: s.v_r - 0.05, v_t0: s.v_t + 0.05, m0: s.m, ..p };
        let a = gd.solve(&later, Some(sol.shifted(t))).unwrap();
        let b = fine.solve(&later, Some(sol.shifted(t))).unwrap();
        assert_eq!((a.steps, b.steps), (16, 64));
        let mut worst: f64 = 0.0;
        for i in 0..=50 {
            let tau = 0.1 * f64::from(i);
            worst = worst.max((a.attitude_command(0.0, tau).psi - b.attitude_command(0.0, tau).psi).abs());
        }
        eprintln!("t_go {t_go}: t_f {:e} s, attitude {worst:e} rad", (a.t_f - b.t_f).abs());
        assert!((a.t_f - b.t_f).abs() < dt_bound, "t_go {t_go}: {} vs {}", a.t_f, b.t_f);
        assert!(worst < psi_bound, "t_go {t_go}: {worst}");
    }
}
