//! Phase (a) to a site in closed loop (model §13, 13.3): a point mass with J2, constant thrust
//! along the commanded attitude (perfect attitude), the law re-solved every 5 s from the true
//! state with the site turning with the Moon, the last solution flown to its end (model §3.1).
//! From the nominal periselenium, a site 2 km beyond the free-range optimum's end.

use gnc_core::{DescentMeasurement, GuidanceLaw, PhaseAGuidance, PhaseAParams, PhaseASite, PhaseATarget};
use gnc_core::{FlatSiteGuidance, FlatSiteSettings, RangeModel};

const MU: f64 = 4.902800066e12;
const R_M: f64 = 1_737_400.0;
const J2: f64 = 2.033e-4;
const OMEGA: f64 = 2.6617e-6;
const THRUST: f64 = 4730.0;
const C_M: f64 = 3000.0;
const DT: f64 = 5.0;

/// (phase (a) time, the miss at the hover point along R_M (m, + beyond the site), final
/// altitude less 50 m, |v_r| and |v_t - omega R| at the end, propellant kg, samples that fell
/// back to the free-range law).
fn fly(
    law: GuidanceLaw,
    flat_site: FlatSiteSettings,
    site_beyond_m: f64,
) -> (f64, f64, f64, f64, f64, f64, u32) {
    let params = PhaseAParams { guidance: law, ..PhaseAParams::default() };
    let g = PhaseAGuidance::new(&params);
    let target = PhaseATarget {
        thrust: THRUST,
        main_exhaust_velocity: C_M,
        mu: MU,
        dt: DT,
        x_f: R_M + 50.0,
        vy_f: OMEGA * R_M,
        radius: R_M,
        j2: J2,
    };
    // The free-range optimum ends at R_M xi = 327.442 km (model §13).
    let site = PhaseASite {
        xi_0: (327_442.0 + site_beyond_m) / R_M,
        rate: OMEGA,
        flat_site: FlatSiteGuidance::new(flat_site),
    };
    let mut y = [R_M + 15_000.0, 0.0, 0.0, 1692.338352097378, 1283.0]; // r, xi, v_r, v_t, m
    let f = |y: &[f64; 5], psi: f64| {
        let [r, xi, vr, vt, m] = *y;
        let a = THRUST / m;
        let (ur, ut) = ((psi - xi).cos(), (psi - xi).sin());
        let j2 = 1.5 * MU * R_M * R_M * J2 / r.powi(4);
        [vr, vt / r, vt * vt / r - MU / (r * r) - j2 + a * ur, -vr * vt / r + a * ut, -THRUST / C_M]
    };
    let h = 0.05;
    let mut t = 0.0;
    let mut warm = None;
    let mut fallbacks = 0;
    loop {
        let m = DescentMeasurement {
            r: y[0],
            xi: y[1],
            v_r: y[2],
            v_t: y[3],
            psi: 0.0,
            psi_dot: 0.0,
            mass: y[4],
        };
        let sol = g.solve_site(&target, &site, t, &m, warm).expect("a solution");
        if sol.as_flat_site().is_some_and(|s| s.free_range)
            || (law == GuidanceLaw::Optimal && sol.as_optimal().is_none())
        {
            fallbacks += 1;
        }
        let (t_k, xi_k) = (t, y[1]);
        let last = sol.t_go() < DT;
        let span = if last { sol.t_go() } else { DT };
        let n = (span / h).ceil() as u32;
        let hs = span / f64::from(n);
        for i in 0..n {
            let tau = f64::from(i) * hs;
            let psi = |tau: f64| sol.attitude_command(xi_k, tau.min(sol.t_go())).psi;
            let k1 = f(&y, psi(tau));
            let k2 = f(&core::array::from_fn(|j| y[j] + hs / 2.0 * k1[j]), psi(tau + hs / 2.0));
            let k3 = f(&core::array::from_fn(|j| y[j] + hs / 2.0 * k2[j]), psi(tau + hs / 2.0));
            let k4 = f(&core::array::from_fn(|j| y[j] + hs * k3[j]), psi(tau + hs));
            y = core::array::from_fn(|j| y[j] + hs / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]));
        }
        t = t_k + span;
        if last {
            break;
        }
        warm = Some(sol.shifted(DT));
        assert!(t < 700.0, "no end");
    }
    let miss = R_M * (y[1] - site.xi_at(t));
    (t, miss, y[0] - R_M - 50.0, y[2].abs(), (y[3] - OMEGA * y[0]).abs(), 1283.0 - y[4], fallbacks)
}

/// Measured (printed): the optimal law (with the flight problem's terminal tilt limit) 360.89 s,
/// miss 0.00 m, 569.0 kg, no sample falling back to the flat law (model §13 without the tilt
/// limit: 360.41 s, 0.06 m); the flat law with the default range model (mass depletion and the
/// curvature term, 1 segment) 364.97 s, 0.03 m, 575.4 kg; with Eq. 20's constant a and constant
/// g 388.97 s, 0.54 m, 613.3 kg (model §13: 388.4 s). The range model saves the flat law 24 s
/// and 38 kg and brings it within 4.1 s and 6.4 kg of the optimal law.
#[test]
fn both_laws_reach_a_site_two_km_beyond_the_free_range_end() {
    let default = FlatSiteSettings::default();
    let eq20 = FlatSiteSettings { range_model: RangeModel::Eq20, curvature: false, ..default };
    let opt = fly(GuidanceLaw::Optimal, default, 2000.0);
    let flat = fly(GuidanceLaw::Flat, default, 2000.0);
    let paper = fly(GuidanceLaw::Flat, eq20, 2000.0);
    for (name, r) in [("optimal", opt), ("flat, mass depletion + curvature", flat), ("flat, Eq. 20", paper)] {
        println!(
            "{name}: {:.2} s, miss {:.2} m, altitude {:+.2} m, |v_r| {:.3}, |v_t,R| {:.3} m/s, {:.1} kg, {} fallbacks",
            r.0, r.1, r.2, r.3, r.4, r.5, r.6
        );
    }
    assert!(opt.1.abs() < 0.5 && opt.0 > 360.41 && opt.0 < 362.0, "{opt:?}");
    assert!(flat.1.abs() < 0.5 && flat.0 < opt.0 + 5.0 && flat.5 < opt.5 + 8.0, "{flat:?}");
    assert!(paper.0 > flat.0 + 20.0 && paper.5 > flat.5 + 30.0, "{paper:?} vs {flat:?}");
    for r in [opt, flat] {
        assert!(r.2.abs() < 0.1 && r.3 < 0.01 && r.4 < 0.01, "{r:?}");
    }
}
