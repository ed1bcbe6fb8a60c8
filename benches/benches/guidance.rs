//! Phase (a) guidance solve times (model §3.1): cold (paper's guess, Eq. 19) and warm (the
//! previous sample's solution shifted by dt_a = 5 s), at periselenium and mid-descent.
//!
//! The warm cases are built as in flight: solve the problem at sample k-1, propagate the state
//! 5 s along that solution with the closed form, update g = mu / r^2 and the mean thrust
//! acceleration for the lighter vehicle, and solve sample k from the shifted solution.
//! The cold case of the same id solves the same sample-k problem from the paper's guess.
//! `flat/worst_case` is the hardest solve of the 10,000-run campaign. `optimal/cold` and
//! `optimal/warm` are the optimal law's solves (model §12) as the flight computer makes them.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use gnc_core::{DescentMeasurement, GuidanceLaw, PhaseAGuidance, PhaseAParams, PhaseATarget};
use gnc_core::{FlatGuess, FlatGuidance, FlatProblem, mean_thrust_acceleration};

const MU: f64 = 4.902800066e12;
const R_M: f64 = 1_737_400.0;
const OMEGA_M: f64 = 2.6617e-6;
const THRUST: f64 = 4730.0;
const M0: f64 = 1283.0;
const C_M: f64 = 3000.0;
const DT: f64 = 5.0;

/// Flat problem at state (r, v_r, v_t) for the vehicle mass after `t` s of burn.
fn problem(r: f64, vr: f64, vt: f64, t: f64) -> FlatProblem {
    let mass = M0 - THRUST / C_M * t;
    let a = mean_thrust_acceleration(THRUST, mass, C_M, DT).unwrap();
    FlatProblem::new(r, vr, vt, MU / (r * r), a, R_M + 50.0, OMEGA_M * R_M).unwrap()
}

/// Sample k at time `t_k` along a descent from the nominal periselenium, and the warm start
/// from sample k-1 (re-solved every 5 s up to there).
fn sample(gd: &FlatGuidance, t_k: f64) -> (FlatProblem, FlatGuess) {
    let rp = R_M + 15_000.0;
    let v_p = (MU * (2.0 / rp - 1.0 / (R_M + 57_500.0))).sqrt();
    let mut p = problem(rp, 0.0, v_p, 0.0);
    let mut sol = gd.solve(&p, None).unwrap();
    let mut t = 0.0;
    loop {
        let s = p.state(sol.lambda1, sol.lambda3, DT);
        t += DT;
        let next = problem(s.x, s.vx, s.vy, t);
        let guess = sol.shifted(DT);
        if t >= t_k {
            return (next, guess);
        }
        sol = gd.solve(&next, Some(guess)).unwrap();
        p = next;
    }
}

fn flat_guidance(c: &mut Criterion) {
    let gd = FlatGuidance::default();
    let mut group = c.benchmark_group("flat_guidance");
    for (name, t_k) in [("periselenium", DT), ("mid_descent", 200.0)] {
        let (p, guess) = sample(&gd, t_k);
        let warm = gd.solve(&p, Some(guess)).unwrap();
        let cold = gd.solve(&p, None).unwrap();
        assert!((warm.t_go - cold.t_go).abs() < 1e-9 * cold.t_go);
        eprintln!(
            "{name}: t_go {:.3} s, iterations cold {} / warm {}",
            cold.t_go, cold.iterations, warm.iterations
        );
        group.bench_function(format!("{name}/cold"), |b| {
            b.iter(|| gd.solve(black_box(&p), black_box(None)).unwrap())
        });
        group.bench_function(format!("{name}/warm"), |b| {
            b.iter(|| gd.solve(black_box(&p), black_box(Some(guess))).unwrap())
        });
    }
    // One closed-form evaluation with the Jacobian (the unit of work of an iteration).
    let (p, guess) = sample(&gd, DT);
    group.bench_function("residuals_and_jacobian", |b| {
        b.iter(|| black_box(&p).residuals_and_jacobian(black_box(&guess)))
    });
    group.finish();
}

/// The hardest solve of the 10,000-run campaign (`cargo run --release --bin montecarlo -- --runs
/// 10000`, seed 1, default configuration): the cold solve of run 158 at t = 0, from the paper's
/// guess (Eq. 19), 7 iterations and 11 residual/Jacobian evaluations, the most of any of the
/// campaign's 726,974 solves (the bound is 6,604). Its inputs, from the run's flight-software
/// log (`--run-index 158 --fsw-log`): r, v_r, v_t of the dispersed periselenium, g = mu / r^2,
/// a from Eq. 20 at the initial mass.
fn flat_worst_case(c: &mut Criterion) {
    let gd = FlatGuidance::default();
    let p = FlatProblem::new(
        1751647.9803165589,
        -33.66532908562459,
        1743.9277113607775,
        1.5979033892848638,
        3.6980447647828267,
        1737450.0,
        4.6244375799999995,
    )
    .unwrap();
    let s = gd.solve(&p, None).unwrap();
    assert_eq!((s.iterations, s.evaluations), (7, 11), "still the campaign's hardest solve");
    assert!(u64::from(s.evaluations) <= gd.settings.max_evaluations());
    let mut group = c.benchmark_group("flat");
    group.bench_function("worst_case", |b| b.iter(|| gd.solve(black_box(&p), black_box(None)).unwrap()));
    group.finish();
}

/// The optimal law's solve (model §12) as the flight computer calls it
/// ([`PhaseAGuidance::solve`] with `phase_a.guidance = "optimal"`):
///
/// - `optimal/cold`: the first sample, at the nominal periselenium, no previous solution (the
///   first guess from two flat solves, then the shooting);
/// - `optimal/warm`: the sample 5 s later, from the state the extremal reaches there with a
///   small measured deviation (+0.5 m in r, -0.05 m/s in v_r, +0.05 m/s in v_t: the attitude
///   lag of the closed loop), warm-started from the previous solution propagated to the sample.
fn optimal_guidance(c: &mut Criterion) {
    let params = PhaseAParams { guidance: GuidanceLaw::Optimal, ..PhaseAParams::default() };
    let law = PhaseAGuidance::new(&params);
    let target = PhaseATarget {
        thrust: THRUST,
        main_exhaust_velocity: C_M,
        mu: MU,
        dt: DT,
        x_f: R_M + 50.0,
        vy_f: OMEGA_M * R_M,
        radius: R_M,
        j2: 2.033e-4,
    };
    let rp = R_M + 15_000.0;
    let v_p = (MU * (2.0 / rp - 1.0 / (R_M + 57_500.0))).sqrt();
    let m0 = DescentMeasurement { r: rp, xi: 0.0, v_r: 0.0, v_t: v_p, psi: 0.0, psi_dot: 0.0, mass: M0 };
    let first = law.solve(&target, &m0, None).unwrap();
    let opt = *first.as_optimal().expect("the optimal law converges at periselenium");
    let s = opt.state(DT);
    let m1 = DescentMeasurement {
        r: s.r + 0.5,
        xi: s.dxi,
        v_r: s.v_r - 0.05,
        v_t: s.v_t + 0.05,
        psi: 0.0,
        psi_dot: 0.0,
        mass: s.m,
    };
    let warm = first.shifted(DT);
    let second = law.solve(&target, &m1, Some(warm)).unwrap();
    assert!(second.as_optimal().is_some());
    eprintln!(
        "optimal: t_f {:.3} s cold ({} iterations, {} shootings), warm {} iterations, {} shootings",
        opt.t_f,
        first.iterations(),
        first.evaluations(),
        second.iterations(),
        second.evaluations()
    );
    let mut group = c.benchmark_group("optimal");
    group.bench_function("cold", |b| b.iter(|| law.solve(black_box(&target), black_box(&m0), None).unwrap()));
    group.bench_function("warm", |b| {
        b.iter(|| law.solve(black_box(&target), black_box(&m1), black_box(Some(warm))).unwrap())
    });
    // One shooting with its Jacobian (the unit of work of an iteration).
    let p = opt.problem;
    let g = opt.guess();
    group.bench_function("shooting", |b| {
        b.iter(|| black_box(&p).residuals_and_jacobian(black_box(&g), opt.steps).unwrap())
    });
    // The same shooting without the Jacobian (the line search's trial points).
    group.bench_function("residuals", |b| {
        b.iter(|| black_box(&p).residuals(black_box(&g), opt.steps).unwrap())
    });
    group.finish();
}

criterion_group!(benches, flat_guidance, flat_worst_case, optimal_guidance);
criterion_main!(benches);
