//! Phase (a) to a landing site (model §13, 13.3): solve times of the two site laws as the flight
//! computer makes them.
//!
//! - `flat_site/cold`: the fixed-downrange flat problem (default settings: mass depletion on 1+2
//!   segments, the curvature term) at the nominal periselenium, the site 2 km beyond the
//!   free-range end, turning with the Moon, no previous solution (the free-range start).
//! - `flat_site/warm`: the sample 5 s later, from the state the arc reaches there with a small
//!   measured deviation (+0.5 m in x, -0.05 m/s in v_x, +0.05 m/s in v_y), warm-started from
//!   the previous solution shifted by 5 s. `flat_site_eq20/*`: the same with the paper's range
//!   model (Eq. 20's constant a and constant g: one closed form per evaluation).
//! - `optimal_site/cold`, `optimal_site/warm`: the minimum-time problem to the same site with the
//!   flight law's terminal tilt limit, the same way (`warm`: the state of the extremal 5 s on
//!   with the same deviation, from [`gnc_core::OptimalSolution::shifted_site`]).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use gnc_core::FlatProblem;
use gnc_core::{FlatSiteGuidance, FlatSiteProblem, FlatSiteSettings, RangeModel};
use gnc_core::{OptimalGuidance, OptimalProblem, OptimalSettings, OptimalSite, OptimalSiteProblem};

const MU: f64 = 4.902800066e12;
const R_M: f64 = 1_737_400.0;
const OMEGA_M: f64 = 2.6617e-6;
const THRUST: f64 = 4730.0;
const M0: f64 = 1283.0;
const C_M: f64 = 3000.0;
const DT: f64 = 5.0;
/// The site: 2 km beyond the free-range optimum's end (R_M xi = 327.442 km, model §13).
const SITE_XI: f64 = (327_442.0 + 2000.0) / R_M;

fn flat_site(c: &mut Criterion) {
    flat_site_with(c, "flat_site", FlatSiteGuidance::default());
    let eq20 =
        FlatSiteSettings { range_model: RangeModel::Eq20, curvature: false, ..FlatSiteSettings::default() };
    flat_site_with(c, "flat_site_eq20", FlatSiteGuidance::new(eq20));
}

fn flat_site_with(c: &mut Criterion, id: &str, gd: FlatSiteGuidance) {
    let x_f = R_M + 50.0;
    let problem = |x: f64, vx: f64, vy: f64, mass: f64, t: f64, y_travelled: f64| {
        let (a, thrust) = gd.settings.thrust_model(THRUST, mass, C_M, DT).unwrap();
        FlatSiteProblem {
            problem: FlatProblem { x0: x, vx0: vx, vy0: vy, g: MU / (x * x), a, x_f, vy_f: OMEGA_M * R_M },
            y_f: x_f * (SITE_XI + OMEGA_M * t) - y_travelled,
            y_f_rate: x_f * OMEGA_M,
            thrust,
            curvature: gd.settings.curvature,
        }
    };
    let p0 = problem(R_M + 15_000.0, 0.0, 1692.338352097378, M0, 0.0, 0.0);
    let first = gd.solve(&p0, None).unwrap();
    let s = first.state(&p0, DT).unwrap();
    let p1 = problem(s.x + 0.5, s.vx - 0.05, s.vy + 0.05, M0 - THRUST / C_M * DT, DT, s.y);
    let warm = first.shifted(DT);
    let second = gd.solve(&p1, Some(warm)).unwrap();
    eprintln!(
        "{id}: t_go {:.3} s, cold {} iterations / {} evaluations, warm {} / {}",
        first.t_go, first.iterations, first.evaluations, second.iterations, second.evaluations
    );
    let mut group = c.benchmark_group(id);
    group.bench_function("cold", |b| b.iter(|| gd.solve(black_box(&p0), None).unwrap()));
    group.bench_function("warm", |b| b.iter(|| gd.solve(black_box(&p1), black_box(Some(warm))).unwrap()));
    let g = second.guess();
    group.bench_function("residuals_and_jacobian", |b| {
        b.iter(|| black_box(&p1).residuals_and_jacobian(black_box(&g)))
    });
    group.finish();
}

fn optimal_site(c: &mut Criterion) {
    let gd = OptimalGuidance::default();
    let free = OptimalProblem {
        r0: R_M + 15_000.0,
        v_r0: 0.0,
        v_t0: 1692.338352097378,
        m0: M0,
        mu: MU,
        radius: R_M,
        j2: 2.033e-4,
        thrust: THRUST,
        exhaust_velocity: C_M,
        r_f: R_M + 50.0,
        v_t_f: OMEGA_M * R_M,
        tilt_limit: OptimalSettings::default().tilt_limit(),
    };
    let p0 = OptimalSiteProblem {
        problem: free,
        site: OptimalSite { xi_f: SITE_XI * R_M / (R_M + 50.0), xi_rate: OMEGA_M },
    };
    let first = gd.solve_site(&p0, None).unwrap();
    let s = first.state(DT);
    let p1 = OptimalSiteProblem {
        problem: OptimalProblem { r0: s.r + 0.5, v_r0: s.v_r - 0.05, v_t0: s.v_t + 0.05, m0: s.m, ..free },
        site: OptimalSite { xi_f: p0.site.xi_f + OMEGA_M * DT - s.dxi, xi_rate: OMEGA_M },
    };
    let warm = first.shifted_site(DT);
    let second = gd.solve_site(&p1, Some(warm)).unwrap();
    eprintln!(
        "optimal_site: t_f {:.3} s, cold {} iterations / {} shootings, warm {} / {}",
        first.t_f, first.iterations, first.evaluations, second.iterations, second.evaluations
    );
    let mut group = c.benchmark_group("optimal_site");
    group.bench_function("cold", |b| b.iter(|| gd.solve_site(black_box(&p0), None).unwrap()));
    group
        .bench_function("warm", |b| b.iter(|| gd.solve_site(black_box(&p1), black_box(Some(warm))).unwrap()));
    group.finish();
}

criterion_group!(benches, flat_site, optimal_site);
criterion_main!(benches);
