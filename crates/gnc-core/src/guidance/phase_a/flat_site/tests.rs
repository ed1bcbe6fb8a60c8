use super::*;
use crate::guidance::phase_a::flat::{FlatGuidance, FlatProblem};

fn vectors() -> serde_json::Value {
    serde_json::from_str(include_str!("../../../../../../tests/data/pinpoint_flat.json")).unwrap()
}

fn problem_of(c: &serde_json::Value) -> FlatSiteProblem {
    let i = &c["inputs"];
    let f = |k: &str| i[k].as_f64().unwrap();
    FlatSiteProblem {
        problem: FlatProblem {
            x0: f("x0"),
            vx0: f("vx0"),
            vy0: f("vy0"),
            g: f("g"),
            a: f("a"),
            x_f: f("x_f"),
            vy_f: f("vy_f"),
        },
        y_f: f("y_f"),
        y_f_rate: 0.0,
        thrust: ThrustModel::Constant,
        curvature: false,
    }
}

/// The solver's tolerance where a test compares solutions with the vectors' or an
/// integration's digits (the flight software's default, [`FlatSiteSettings::tolerance`], is a
/// millimetre).
const TIGHT: f64 = 1e-9;

/// A start of the sweeps: h above R_M, v_x, v_y, 1,200 kg, the hover target of the shipped
/// scenario, the site turning at 4.62 m/s; with the downrange of its free-range end and that
/// arc's t_go (a site `beyond` it: y_f = y_end + beyond - y_f_rate t_go). `None` where the
/// free-range law has no solution.
pub(super) fn sweep_start(
    settings: &FlatSiteSettings,
    h: f64,
    vx: f64,
    vy: f64,
) -> Option<(FlatSiteProblem, f64, f64)> {
    let x0 = 1_737_400.0 + h;
    let (a, thrust) = settings.thrust_model(4730.0, 1200.0, 3000.0, 5.0).unwrap();
    let base = FlatSiteProblem {
        problem: FlatProblem {
            x0,
            vx0: vx,
            vy0: vy,
            g: 4.902800066e12 / (x0 * x0),
            a,
            x_f: 1_737_450.0,
            vy_f: 4.6244375799999995,
        },
        y_f: 0.0,
        y_f_rate: 4.62,
        thrust,
        curvature: settings.curvature,
    };
    let free = FlatGuidance::default().solve(&base.free_range(), None).ok()?;
    let end = base.state(&FlatSiteGuess::from_free_range(&free), free.t_go)?;
    Some((base, end.y, free.t_go))
}

/// The fixed-downrange law with Eq. 20's range model, solving to [`TIGHT`].
fn eq20_tight() -> FlatSiteGuidance {
    FlatSiteGuidance::new(FlatSiteSettings {
        range_model: RangeModel::Eq20,
        tolerance: TIGHT,
        ..Default::default()
    })
}

fn nominal() -> FlatSiteProblem {
    problem_of(&vectors()["cases"][2])
}

/// Every case of the shared vectors (model §13), cold: the primer unknowns, t_go and the paper's
/// scaling where it is valid. The vectors were solved by integration (DOP853, rtol 1e-13) and
/// least squares to a scaled residual of 1e-12, so their unknowns carry relative errors of about
/// 1e-10 (the conditioning of the +15 km case is the worst); t_go agrees to 1e-7 s and the
/// primer to 1e-7 (relative to the largest of |l| t_go and 1).
#[test]
fn shared_vectors_primer_and_paper_scaling() {
    let v = vectors();
    let gd = eq20_tight();
    for c in v["cases"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        let p = problem_of(c);
        let s = gd.solve(&p, None).unwrap_or_else(|e| panic!("{name}: {e}"));
        let fr = &c["fixed_range"];
        let pr = &fr["primer"];
        let t_go = fr["t_go"].as_f64().unwrap();
        assert!((s.t_go - t_go).abs() < 1e-7, "{name}: t_go {} vs {t_go}", s.t_go);
        let lt = (pr["l1"].as_f64().unwrap().abs() + pr["l2"].as_f64().unwrap().abs()) * t_go;
        let tol = 1e-7 * lt.max(1.0);
        assert!((s.phi - pr["phi"].as_f64().unwrap()).abs() < tol, "{name}: phi {}", s.phi);
        assert!((s.l1 - pr["l1"].as_f64().unwrap()).abs() * t_go < tol, "{name}: l1 {}", s.l1);
        assert!((s.l2 - pr["l2"].as_f64().unwrap()).abs() * t_go < tol, "{name}: l2 {}", s.l2);
        assert!(s.residual <= 1e-8, "{name}: residual {}", s.residual);
        let positive = fr["lambda_vy0_positive"].as_bool().unwrap();
        match s.guess().paper_scaling() {
            Some((l1, l2, l3)) => {
                assert!(positive, "{name}");
                for (got, key) in [(l1, "L1"), (l2, "L2"), (l3, "L3")] {
                    let want = fr[key].as_f64().unwrap();
                    assert!(
                        (got - want).abs() < 1e-7 * want.abs().max(1.0 / t_go),
                        "{name}: {key} {got} vs {want}"
                    );
                }
            }
            None => assert!(!positive, "{name}"),
        }
        // The penalty against the free-range law of the same state.
        let free = FlatGuidance::default().solve(&p.free_range(), None).unwrap();
        let penalty = c["t_go_penalty_s"].as_f64().unwrap();
        assert!((s.t_go - free.t_go - penalty).abs() < 2e-7, "{name}: penalty {}", s.t_go - free.t_go);
    }
}

/// With the site at the free-range end the fixed-range solution is the free-range one
/// (l2 -> 0, the paper's law): t_go, L1 and L3 of [`crate::guidance::phase_a::flat`] to the solvers' precision.
#[test]
fn free_range_limit() {
    for c in vectors()["cases"].as_array().unwrap() {
        let mut p = problem_of(c);
        let free = FlatGuidance::default().solve(&p.free_range(), None).unwrap();
        let g = FlatSiteGuess::from_free_range(&free);
        p.y_f = p.state(&g, free.t_go).unwrap().y;
        let s = eq20_tight().solve(&p, None).unwrap();
        assert!((s.t_go - free.t_go).abs() < 1e-9, "{} vs {}", s.t_go, free.t_go);
        assert!(s.l2.abs() * s.t_go < 1e-9, "l2 {}", s.l2);
        let (l1, l2, l3) = s.guess().paper_scaling().unwrap();
        assert!(
            (l1 - free.lambda1).abs() * s.t_go < 1e-9 && (l3 - free.lambda3).abs() < 1e-9,
            "{l1} {l2} {l3}"
        );
        // The closed form's x, v_x, v_y at l2 = 0 are the free-range law's.
        let fs = free.state(&p.free_range(), 0.6 * free.t_go);
        let ss = s.state(&p, 0.6 * free.t_go).unwrap();
        assert!((fs.x - ss.x).abs() < 1e-6 && (fs.vx - ss.vx).abs() < 1e-9 && (fs.vy - ss.vy).abs() < 1e-9);
    }
}

/// RK4 integration of the flat dynamics (x'' = a(t) u_x - g, y'' = a(t) u_y) under a solution's
/// primer, with `n` steps over [0, t]; a(t) by the problem's model (the exact mass depletion for
/// [`ThrustModel::MassDepletion`]).
fn integrate(p: &FlatSiteProblem, s: &FlatSiteSolution, t: f64, n: u32, exact_depletion: bool) -> [f64; 4] {
    let acc = |tau: f64| match p.thrust {
        ThrustModel::Constant => p.problem.a,
        ThrustModel::MassDepletion { exhaust_velocity: c, .. } => {
            assert!(exact_depletion);
            p.problem.a * c / (c - p.problem.a * tau)
        }
    };
    let f = |tau: f64, y: [f64; 4]| {
        let (ux, uy) = s.thrust_direction(tau);
        let a = acc(tau);
        [y[2], y[3], a * ux - p.problem.g, a * uy]
    };
    let h = t / f64::from(n);
    let mut y = [p.problem.x0, 0.0, p.problem.vx0, p.problem.vy0];
    for i in 0..n {
        let t0 = f64::from(i) * h;
        let k1 = f(t0, y);
        let k2 = f(t0 + h / 2.0, core::array::from_fn(|j| y[j] + h / 2.0 * k1[j]));
        let k3 = f(t0 + h / 2.0, core::array::from_fn(|j| y[j] + h / 2.0 * k2[j]));
        let k4 = f(t0 + h, core::array::from_fn(|j| y[j] + h * k3[j]));
        y = core::array::from_fn(|j| y[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]));
    }
    y
}

/// The closed form against RK4 of the same dynamics, with step halving: the RK4 error estimate
/// (difference of n and 2n steps, / 15) shrinks 16-fold per halving, and the closed form is
/// within a few estimates of the finest integration (positions in m, velocities in m/s).
#[test]
fn closed_form_matches_integration_with_step_halving() {
    for c in vectors()["cases"].as_array().unwrap() {
        let p = problem_of(c);
        let s = eq20_tight().solve(&p, None).unwrap();
        let cf = s.state(&p, s.t_go).unwrap();
        let cf = [cf.x, cf.y, cf.vx, cf.vy];
        let runs: Vec<[f64; 4]> =
            [50u32, 100, 200].iter().map(|&n| integrate(&p, &s, s.t_go, n, false)).collect();
        let e1: f64 = (0..4).map(|j| (runs[1][j] - runs[0][j]).abs()).fold(0.0, f64::max);
        let e2: f64 = (0..4).map(|j| (runs[2][j] - runs[1][j]).abs()).fold(0.0, f64::max);
        assert!(e2 < e1 / 10.0, "RK4 not converging at 4th order: {e1} {e2}");
        for j in 0..4 {
            let d = (cf[j] - runs[2][j]).abs();
            assert!(
                d < (e2 / 15.0) * 4.0 + 1e-8,
                "{}: component {j}: {d} (RK4 error {})",
                c["name"],
                e2 / 15.0
            );
        }
        // The end state meets the targets.
        let tol = e2 / 15.0 * 4.0 + 1e-6;
        assert!((runs[2][0] - p.problem.x_f).abs() < tol && (runs[2][1] - p.y_f).abs() < tol);
        assert!(runs[2][2].abs() < tol && (runs[2][3] - p.problem.vy_f).abs() < tol);
    }
}

/// The Jacobian against central differences, for both range models and a turning site.
#[test]
fn jacobian_matches_central_differences() {
    let base = FlatSiteProblem { y_f_rate: 4.62, ..nominal() };
    let depl = FlatSiteProblem {
        problem: FlatProblem { a: 4730.0 / 1283.0, ..base.problem },
        thrust: ThrustModel::MassDepletion { exhaust_velocity: 3000.0, segments: 8 },
        ..base
    };
    for p in [base, depl] {
        for u in [
            FlatSiteGuess { phi: -0.17, l1: 0.0087, l2: -0.0143, t_go: 400.0 },
            FlatSiteGuess { phi: 2.0, l1: 0.104, l2: -0.194, t_go: 380.0 },
            FlatSiteGuess { phi: -0.35, l1: 5e-4, l2: 0.0, t_go: 360.0 },
        ] {
            let (_, j) = p.residuals_and_jacobian(&u).unwrap();
            let hs = [1e-7, 1e-9, 1e-9, 1e-5];
            for k in 0..4 {
                let mut up = [u.phi, u.l1, u.l2, u.t_go];
                let mut um = up;
                up[k] += hs[k];
                um[k] -= hs[k];
                let g = |v: [f64; 4]| FlatSiteGuess { phi: v[0], l1: v[1], l2: v[2], t_go: v[3] };
                let fp = p.residuals(&g(up)).unwrap();
                let fm = p.residuals(&g(um)).unwrap();
                for i in 0..4 {
                    let fd = (fp[i] - fm[i]) / (2.0 * hs[k]);
                    assert!(
                        (fd - j[i][k]).abs() <= 1e-5 * j[i][k].abs().max(1.0),
                        "{i} {k}: {fd} vs {}",
                        j[i][k]
                    );
                }
            }
        }
    }
}

/// The residuals without the Jacobian are those with it to the bit, and so is the Jacobian
/// completed from what they kept (or evaluated afresh where the range model has more segments
/// than are kept); the state at t_go is their targets. Over both range models (1, 3 and 8
/// segments), with and without the curvature term, across primers that turn little
/// (l ~ 1e-13) and much, and both signs of lambda_vy(0).
#[test]
fn residuals_alone_are_those_with_the_jacobian() {
    let base = FlatSiteProblem { y_f_rate: 4.62, ..nominal() };
    let mut n = 0;
    for thrust in [
        ThrustModel::Constant,
        ThrustModel::MassDepletion { exhaust_velocity: 3000.0, segments: 1 },
        ThrustModel::MassDepletion { exhaust_velocity: 3000.0, segments: 3 },
        ThrustModel::MassDepletion { exhaust_velocity: 3000.0, segments: 8 },
    ] {
        for curvature in [false, true] {
            let p = FlatSiteProblem { thrust, curvature, ..base };
            for phi in [-2.5, -0.35, 0.0, 0.29, 1.4, 3.0] {
                for (l1, l2) in [(0.0087, -0.0143), (5e-4, 0.0), (1e-13, -3e-13), (0.104, -0.194)] {
                    for t_go in [50.0, 360.0, 509.0] {
                        let u = FlatSiteGuess { phi, l1, l2, t_go };
                        let (Some((f, j)), Some(v)) = (p.residuals_and_jacobian(&u), p.residuals(&u)) else {
                            continue;
                        };
                        assert_eq!(f.map(f64::to_bits), v.map(f64::to_bits), "{u:?} {thrust:?} {curvature}");
                        let mut stage = Stage::EMPTY;
                        let kept = p.residuals_kept(&u, &mut stage).unwrap();
                        assert_eq!(kept.map(f64::to_bits), v.map(f64::to_bits));
                        let jk = p.jacobian_kept(&u, &stage).unwrap();
                        assert_eq!(jk.map(|r| r.map(f64::to_bits)), j.map(|r| r.map(f64::to_bits)), "{u:?}");
                        let e = p.state(&u, t_go).unwrap();
                        let targets = [
                            e.x - p.problem.x_f,
                            e.y - p.y_f - p.y_f_rate * t_go,
                            e.vx,
                            e.vy - p.problem.vy_f,
                        ];
                        for i in 0..4 {
                            assert!((targets[i] - f[i]).abs() <= 1e-6 * (1.0 + f[i].abs()), "{i}: {u:?}");
                        }
                        n += 1;
                    }
                }
            }
        }
    }
    assert!(n >= 400, "{n}");
}

/// The site turns with the Moon: with y_f_rate the solution meets y(t_go) = y_f + y_f_rate t_go,
/// and taking the rate out moves the arrival by about y_f_rate t_go (2.3 km at periselenium).
#[test]
fn the_turning_site_is_met_at_arrival() {
    let gd = eq20_tight();
    let rate = 1_737_450.0 * 2.6617e-6;
    let p = FlatSiteProblem { y_f_rate: rate, y_f: nominal().y_f - 2000.0, ..nominal() };
    let s = gd.solve(&p, None).unwrap();
    let end = s.state(&p, s.t_go).unwrap();
    assert!((end.y - (p.y_f + rate * s.t_go)).abs() < 1e-6, "{}", end.y - p.y_f);
    let fixed = gd.solve(&FlatSiteProblem { y_f_rate: 0.0, ..p }, None).unwrap();
    let e2 = fixed.state(&p, fixed.t_go).unwrap();
    assert!((end.y - e2.y - rate * s.t_go).abs() < 50.0, "{} vs {}", end.y - e2.y, rate * s.t_go);
}

/// The segment model against the exact mass depletion in the same flat dynamics (RK4 of
/// a(t) = a c / (c - a t)) over a 400 s arc: Richardson's extrapolation of n and 2n segments is
/// within 10 m and 0.02 m/s with n = 4 (measured 4.9 m, 0.013 m/s; 37.5 m with n = 2), the error
/// falling about 8-fold per doubling of n (third order: the extrapolation removes the 1/n^2
/// term).
#[test]
fn mass_depletion_segments_match_the_exact_depletion() {
    let s = FlatSiteSolution {
        phi: -0.17,
        l1: 0.0087,
        l2: -0.0143,
        t_go: 400.0,
        iterations: 0,
        evaluations: 0,
        residual: 0.0,
        free_range: false,
    };
    let mut errs = [0.0f64; 3];
    for (k, n) in [2u32, 4, 8].iter().enumerate() {
        let p = FlatSiteProblem {
            problem: FlatProblem { a: 4730.0 / 1283.0, ..nominal().problem },
            thrust: ThrustModel::MassDepletion { exhaust_velocity: 3000.0, segments: *n },
            ..nominal()
        };
        let st = s.state(&p, 400.0).unwrap();
        let y = integrate(&p, &s, 400.0, 4000, true);
        let pos = (st.x - y[0]).abs().max((st.y - y[1]).abs());
        let vel = (st.vx - y[2]).abs().max((st.vy - y[3]).abs());
        std::println!("{n} segments: {pos:.3} m, {vel:.5} m/s");
        if *n == 4 {
            assert!(pos < 10.0 && vel < 0.02, "{pos} {vel}");
        }
        errs[k] = pos;
    }
    assert!(errs[1] < errs[0] / 6.0 && errs[2] < errs[1] / 6.0, "{errs:?}");
}

/// What the range model is for (model §13): the arc the problem predicts, flown open loop in the
/// truth's central gravity (RK4 in the inertial plane, the thrust direction of the frozen flat
/// frame, a(t) of a constant-thrust engine), from the nominal periselenium to a site 2 km beyond
/// the free-range end. Returns (predicted t_go, the true flight's miss of the hover radius, of
/// the site (along the hover radius) and of v_r, v_t at t_go).
fn open_loop(settings: FlatSiteSettings, curvature: bool) -> (f64, [f64; 4]) {
    let (mu, c, thrust, m0) = (4.902800066e12, 3000.0, 4730.0, 1283.0);
    let (a, model) = settings.thrust_model(thrust, m0, c, 5.0).unwrap();
    let base = nominal();
    let p = FlatSiteProblem {
        problem: FlatProblem { a, ..base.problem },
        thrust: model,
        curvature,
        y_f: 327_442.0 + 2000.0,
        y_f_rate: 0.0,
    };
    let s = FlatSiteGuidance::new(settings)
        .solve_or_free_range(&p, None, &FlatGuidance::default(), None)
        .unwrap();
    let f = |t: f64, y: [f64; 4]| {
        let (ux, uy) = s.thrust_direction(t);
        let at = thrust / (m0 - thrust / c * t);
        let r = libm::hypot(y[0], y[1]);
        let k = -mu / (r * r * r);
        [y[2], y[3], k * y[0] + at * ux, k * y[1] + at * uy]
    };
    let n = 20_000;
    let h = s.t_go / f64::from(n);
    let mut y = [p.problem.x0, 0.0, p.problem.vx0, p.problem.vy0];
    for i in 0..n {
        let t0 = f64::from(i) * h;
        let k1 = f(t0, y);
        let k2 = f(t0 + h / 2.0, core::array::from_fn(|j| y[j] + h / 2.0 * k1[j]));
        let k3 = f(t0 + h / 2.0, core::array::from_fn(|j| y[j] + h / 2.0 * k2[j]));
        let k4 = f(t0 + h, core::array::from_fn(|j| y[j] + h * k3[j]));
        y = core::array::from_fn(|j| y[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]));
    }
    let r = libm::hypot(y[0], y[1]);
    let xi = libm::atan2(y[1], y[0]);
    let vr = (y[0] * y[2] + y[1] * y[3]) / r;
    let vt = (y[0] * y[3] - y[1] * y[2]) / r;
    (s.t_go, [r - p.problem.x_f, p.problem.x_f * xi - p.y_f, vr, vt - p.problem.vy_f])
}

/// The range models measured (model §13 and 13.3: from the nominal periselenium the minimum time
/// is 360.11 s), for a site 2 km beyond the free-range optimum's end. Measured here (printed):
/// with Eq. 20's constant a and constant g the site is 94 km short of the model's reach, and the
/// problem's solution is an 829.7 s arc that, flown open loop, misses the site by 210 km; mass
/// depletion alone predicts 438.1 s and misses by 17.2 km (the flat frame's constant g ignores
/// the centrifugal relief v_t^2 / r, about g itself at orbital speed); mass depletion with the
/// curvature term predicts 359.5 s and misses by 3.1 km. The remaining open-loop errors (the
/// radius by about 23 km, v_r by 200 m/s) are the frozen flat frame's geometry (the local
/// vertical turns by 11 deg over the arc), which the re-solve at every sample removes as t_go
/// shrinks; the range model's bias is what the early samples act on.
#[test]
fn range_models_measured_open_loop() {
    let eq20 = FlatSiteSettings { range_model: RangeModel::Eq20, tolerance: TIGHT, ..Default::default() };
    let depl = FlatSiteSettings::default();
    let cases =
        [("eq20", eq20, false), ("mass depletion", depl, false), ("mass depletion + curvature", depl, true)];
    let mut out = [(0.0, [0.0; 4]); 3];
    for (k, (name, s, curv)) in cases.iter().enumerate() {
        out[k] = open_loop(*s, *curv);
        let (t, m) = out[k];
        std::println!(
            "{name}: t_go {t:.2} s, true flight misses r by {:.0} m, the site by {:.0} m, v_r {:.1} m/s, v_t {:.1} m/s",
            m[0],
            m[1],
            m[2],
            m[3]
        );
    }
    assert!(out[0].0 > 500.0);
    assert!(out[2].1[1].abs() * 10.0 < out[0].1[1].abs(), "{:?} vs {:?}", out[2], out[0]);
    assert!(out[2].1[1].abs() < out[1].1[1].abs(), "{:?} vs {:?}", out[2], out[1]);
    assert!((out[2].0 - 360.11).abs() < 3.0, "{}", out[2].0);
}

#[test]
fn warm_starts_follow_the_arc() {
    let gd = FlatSiteGuidance::default();
    let (a, thrust) = gd.settings.thrust_model(4730.0, 1283.0, 3000.0, 5.0).unwrap();
    let p = FlatSiteProblem {
        problem: FlatProblem { a, ..nominal().problem },
        thrust,
        y_f: 330_000.0,
        ..nominal()
    };
    let s = gd.solve(&p, None).unwrap();
    // The same problem from its own solution: converged at once.
    let w = gd.solve(&p, Some(s.guess())).unwrap();
    assert_eq!(w.iterations, 0);
    // 5 s later along the arc, the rest of the same arc.
    let st = s.state(&p, 5.0).unwrap();
    let n = FlatSiteProblem {
        problem: FlatProblem {
            x0: st.x,
            vx0: st.vx,
            vy0: st.vy,
            a: 4730.0 / (1283.0 - 4730.0 / 3000.0 * 5.0),
            ..p.problem
        },
        y_f: p.y_f - st.y,
        ..p
    };
    let w = gd.solve(&n, Some(s.shifted(5.0))).unwrap();
    assert!(w.iterations <= 4, "{}", w.iterations);
    assert!((w.t_go - (s.t_go - 5.0)).abs() < 0.5, "{} vs {}", w.t_go, s.t_go - 5.0);
}

#[test]
fn attitude_derivatives_match_finite_differences() {
    let s = FlatSiteSolution {
        phi: 2.0,
        l1: 0.104,
        l2: -0.194,
        t_go: 515.0,
        iterations: 0,
        evaluations: 0,
        residual: 0.0,
        free_range: false,
    };
    for t in [0.0, 3.0, 8.0, 100.0, 400.0] {
        let h = 1e-4;
        let c = s.attitude_command(0.3, t);
        let cp = s.attitude_command(0.3, t + h);
        let cm = s.attitude_command(0.3, t - h);
        assert!(((cp.psi - cm.psi) / (2.0 * h) - c.psi_dot).abs() < 1e-7, "{t}");
        assert!(((cp.psi_dot - cm.psi_dot) / (2.0 * h) - c.psi_ddot).abs() < 1e-7, "{t}");
        let (sn, cs) = s.thrust_direction(t);
        assert!((libm::sin(s.theta(t)) - sn).abs() < 1e-15 && (libm::cos(s.theta(t)) - cs).abs() < 1e-15);
    }
    // The free-range law's command for l2 = 0.
    let free = crate::guidance::phase_a::flat::FlatSolution {
        lambda1: 5e-4,
        lambda3: -0.35,
        t_go: 507.0,
        iterations: 0,
        evaluations: 0,
        residual: 0.0,
    };
    let g = FlatSiteGuess::from_free_range(&free);
    let s = FlatSiteSolution { phi: g.phi, l1: g.l1, l2: 0.0, t_go: 507.0, ..s };
    for t in [0.0, 200.0, 500.0] {
        let (a, b) = (s.attitude_command(0.1, t), free.attitude_command(0.1, t));
        assert!((a.psi - b.psi).abs() < 1e-12 && (a.psi_dot - b.psi_dot).abs() < 1e-15, "{t}");
        assert!((a.psi_ddot - b.psi_ddot).abs() < 1e-15, "{t}");
    }
}

#[test]
fn errors_name_the_field_and_fallback_flies_the_free_range_law() {
    let gd = FlatSiteGuidance::default();
    let p = nominal();
    let bad = FlatSiteProblem { y_f: f64::NAN, ..p };
    assert!(matches!(gd.solve(&bad, None), Err(GuidanceError::InvalidInput(GncError { name: "y_f", .. }))));
    let bad =
        FlatSiteProblem { thrust: ThrustModel::MassDepletion { exhaust_velocity: 3000.0, segments: 0 }, ..p };
    assert!(matches!(
        gd.solve(&bad, None),
        Err(GuidanceError::InvalidInput(GncError { name: "thrust.segments", .. }))
    ));
    let s = FlatSiteSettings { segments: 100, ..Default::default() };
    assert_eq!(s.validate().unwrap_err().name, "segments");
    let s = FlatSiteSettings { continuation_steps: 0, ..Default::default() };
    assert_eq!(s.validate().unwrap_err().name, "continuation_steps");
    let g = FlatSiteGuess { phi: 0.0, l1: 0.0, l2: f64::INFINITY, t_go: 1.0 };
    assert!(matches!(
        gd.solve(&p, Some(g)),
        Err(GuidanceError::InvalidInput(GncError { name: "guess.l2", .. }))
    ));
    // A site no arc of this state reaches (1,000 km short: the vehicle cannot stop in time):
    // bounded work, then the free-range law flagged.
    let far = FlatSiteProblem { y_f: 1.0e4, ..p };
    let e = gd.solve(&far, None).unwrap_err();
    if let GuidanceError::NoConvergence { evaluations, .. } = e {
        assert!(u64::from(evaluations) <= gd.settings.max_evaluations());
    }
    let fb = gd.solve_or_free_range(&far, None, &FlatGuidance::default(), None).unwrap();
    assert!(fb.free_range && fb.l2 == 0.0);
}

/// Robustness over a sweep of states (altitude 2-15 km, v_x -60 to +20 m/s, v_y 200-1700 m/s)
/// and sites (5 km short of the free-range end to 30 km beyond), with both range models, cold
/// (1,024 solves): the work never exceeds the bound, every converged solution meets the targets,
/// and the solves that fail (printed; the free-range fallback then flies) are at most 4
/// (measured: 3, all at 5 km of altitude at near-orbital speed, which no descent flies).
#[test]
fn robust_over_a_sweep_of_states_and_sites() {
    let mut fails = [0u32; 2];
    let mut total = 0u32;
    for (m, settings) in [
        FlatSiteSettings { range_model: RangeModel::Eq20, curvature: false, ..Default::default() },
        FlatSiteSettings::default(),
    ]
    .iter()
    .enumerate()
    {
        let gd = FlatSiteGuidance::new(*settings);
        for h in [15_000.0, 10_000.0, 5_000.0, 2_000.0] {
            for vx in [-60.0, -20.0, 0.0, 20.0] {
                for vy in [1700.0, 1200.0, 600.0, 200.0] {
                    let Some((base, end_y, t_go)) = sweep_start(settings, h, vx, vy) else { continue };
                    for frac in [-5000.0, -1000.0, -300.0, 0.0, 300.0, 2000.0, 10_000.0, 30_000.0] {
                        let p = FlatSiteProblem { y_f: end_y + frac - base.y_f_rate * t_go, ..base };
                        total += 1;
                        match gd.solve(&p, None) {
                            Ok(s) => {
                                let e = s.state(&p, s.t_go).unwrap();
                                let tol = settings.tolerance.max(1e-6);
                                assert!(
                                    (e.x - p.problem.x_f).abs() < tol && e.vx.abs() < tol,
                                    "{h} {vx} {vy} {frac}"
                                );
                                assert!(
                                    (e.y - p.y_f - p.y_f_rate * s.t_go).abs() < tol,
                                    "{h} {vx} {vy} {frac}"
                                );
                                assert!(u64::from(s.evaluations) <= gd.settings.max_evaluations());
                            }
                            Err(GuidanceError::NoConvergence { evaluations, .. }) => {
                                assert!(u64::from(evaluations) <= gd.settings.max_evaluations());
                                std::println!(
                                    "model {m}: no convergence at h {h} vx {vx} vy {vy} site {frac}"
                                );
                                fails[m] += 1;
                            }
                            Err(e) => panic!("{e}"),
                        }
                    }
                }
            }
        }
    }
    std::println!("{total} solves, failures {fails:?}");
    assert_eq!(total, 1024);
    assert!(fails[0] + fails[1] <= 4, "{fails:?}");
}

/// A site barely within the flat law's reach from a start that sank (pinpoint scenario, run 18
/// of seed 1, t = 125.75 s): the solution's primer passes close to the origin in the first
/// second, its thrust turning through about 180 deg there, and each sample's solution does the
/// same. The warm start keeps the primer as it is relative to the sample
/// ([`FlatSiteSolution::shifted`]); the primer re-based past its turn (the principle of
/// optimality) lies on the other side of it, and Newton's way back costs many times the
/// evaluations (measured: 10 against 31).
#[test]
fn a_primer_that_turns_within_the_sample_warm_starts_unshifted() {
    let p = FlatSiteProblem {
        problem: FlatProblem {
            x0: 1741074.4323780548,
            vx0: -46.317274837657926,
            vy0: 1403.3756021358931,
            g: 1.6173704620268206,
            a: 4.1574189533514145,
            x_f: 1737450.0,
            vy_f: 4.6244375799999995,
        },
        y_f: 211015.3930506756,
        y_f_rate: 4.624570664999999,
        thrust: ThrustModel::MassDepletion { exhaust_velocity: 3000.0, segments: 1 },
        curvature: true,
    };
    let gd = FlatSiteGuidance::new(FlatSiteSettings { tolerance: TIGHT, ..Default::default() });
    let s = gd.solve(&p, None).unwrap();
    let (p0, p5) = (s.primer(0.0), s.primer(5.0));
    assert!(p0[0] * p5[0] + p0[1] * p5[1] < 0.0, "the primer reverses within the sample: {p0:?} {p5:?}");
    // The sample 5 s later, from the state the arc reaches there.
    let st = s.state(&p, 5.0).unwrap();
    let mass = 4730.0 / p.problem.a - 4730.0 / 3000.0 * 5.0;
    let next = FlatSiteProblem {
        problem: FlatProblem { x0: st.x, vx0: st.vx, vy0: st.vy, a: 4730.0 / mass, ..p.problem },
        y_f: p.y_f - st.y,
        ..p
    };
    let warm = s.shifted(5.0);
    assert_eq!((warm.phi, warm.l1, warm.l2), (s.phi, s.l1, s.l2));
    assert_eq!(warm.t_go, s.t_go - 5.0);
    let unshifted = gd.solve(&next, Some(warm)).unwrap();
    let pr = s.primer(5.0);
    let n = libm::hypot(pr[0], pr[1]);
    let rebased =
        FlatSiteGuess { phi: libm::atan2(pr[0], pr[1]), l1: s.l1 / n, l2: s.l2 / n, t_go: s.t_go - 5.0 };
    let far = gd.solve(&next, Some(rebased)).unwrap();
    std::println!("unshifted: {} evaluations, re-based: {}", unshifted.evaluations, far.evaluations);
    assert!(!unshifted.free_range && unshifted.residual <= 1e-8);
    assert!(unshifted.evaluations * 2 < far.evaluations, "{} vs {}", unshifted.evaluations, far.evaluations);
}

/// The attitude command from p(0) computed once for the solution is the command itself, to the
/// bit, along a primer that reverses (its line passes 0.034 from the origin 0.44 s after the
/// sample, as those of the reversing solutions of docs/site.md).
#[test]
fn the_attitude_command_from_a_kept_primer_is_the_same_command() {
    let s = FlatSiteSolution {
        phi: 2.1,
        l1: 1.9,
        l2: -1.2,
        t_go: 339.0,
        iterations: 0,
        evaluations: 0,
        residual: 0.0,
        free_range: false,
    };
    let primer0 = libm::sincos(s.phi);
    for t in [0.0, 0.1, 0.45, 0.9, 2.5, 100.0, 338.9] {
        assert_eq!(s.attitude_command_from(primer0, 0.3, t), s.attitude_command(0.3, t), "t = {t}");
    }
}
