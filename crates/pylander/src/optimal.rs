//! The true minimum-time phase (a) of one start (model §12), for plots beside the flown one.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use gnc_core::{OptimalGuidance, OptimalSettings};
use lander_sim::InitialState;
use lander_sim::model::site::{self, SHORT_OF_REACH, Site};
use lander_sim::optimality::{REFERENCE_STEPS, reference_problem, solve_to_site};

use crate::config::Config;
use crate::errors::{Error, PyLResult};
use crate::sim::extract_initial;

/// The minimum-time phase (a) from ``initial`` (dict r, xi, v_r, v_t, psi, psi_dot as for
/// :func:`simulate`; ``None``: the undispersed periselenium) with the configuration's truth model
/// and initial mass (model §12): a dict with ``t_f`` (s) and, at ``samples`` equally spaced
/// times from 0 to t_f, the lists ``t`` (s), ``altitude`` (m), ``v_r``, ``v_t_rel`` (m/s),
/// ``mass`` (kg), ``theta_deg`` (the thrust angle of model §3.1: thrust = sin(theta) r_hat +
/// cos(theta) t_hat) and ``psi_deg`` (the attitude that points the thrust so).
///
/// With a landing site (``site_downrange_km``, else the configuration's
/// ``target.site_downrange_km``), the minimum time to the hover point above the site from that
/// start igniting at once (model §13: the optimal law's site solve, the site turning with the
/// Moon), and ``miss_m``, the hover point's distance beyond the site at t_f (0 to the solve's
/// tolerance). The site must be within that start's reach (from ``SHORT_OF_REACH`` short of
/// its no-coast reach to its reach after ``target.coast_limit_s``, as the configuration's
/// check asks of the nominal start): ``ValueError`` naming ``site_downrange_km`` and the
/// start's window otherwise. The dict also holds ``site_downrange_km`` (``None`` free range).
#[pyfunction]
#[pyo3(
    signature = (config = None, *, initial = None, samples = 200, site_downrange_km = None),
    text_signature = "(config=None, *, initial=None, samples=200, site_downrange_km=None)"
)]
pub fn optimal_phase_a<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    initial: Option<&Bound<'py, PyAny>>,
    samples: usize,
    site_downrange_km: Option<f64>,
) -> PyLResult<Bound<'py, PyDict>> {
    let mut cfg = Config::resolve(config)?;
    if !(2..=1_000_000).contains(&samples) {
        return Err(Error::argument("samples", format!("{samples} must be in [2, 1000000]")));
    }
    if let Some(km) = site_downrange_km {
        if !(km.is_finite() && km > 0.0) {
            return Err(Error::argument("site_downrange_km", format!("{km} must be finite and > 0")));
        }
        cfg.target.site_downrange_km = Some(km);
    }
    let start = match initial.filter(|i| !i.is_none()) {
        Some(i) => extract_initial(&cfg, i)?,
        None => InitialState::nominal(&cfg),
    };
    let settings = OptimalSettings { steps: REFERENCE_STEPS, ..OptimalSettings::default() };
    let site = Site::of(&cfg);
    let sol = match &site {
        None => py.detach(|| OptimalGuidance::new(settings).solve(&reference_problem(&cfg, &start), None))?,
        Some(site) => {
            let km = site.downrange / 1e3;
            let window = py.detach(|| site::window(&cfg, &start));
            let Some((lo, hi)) = window else {
                return Err(Error::argument("initial", "its reach cannot be solved (no minimum-time arc)"));
            };
            let short = lo - SHORT_OF_REACH;
            if !(short..=hi).contains(&site.downrange) {
                return Err(Error::argument(
                    "site_downrange_km",
                    format!(
                        "{km} km: must be in [{:.3}, {:.3}] km, the sites this start reaches (from {} km \
                         short of its no-coast reach to its reach after target.coast_limit_s = {} s)",
                        short / 1e3,
                        hi / 1e3,
                        SHORT_OF_REACH / 1e3,
                        cfg.target.coast_limit_s
                    ),
                ));
            }
            py.detach(|| solve_to_site(&cfg, &start, site, 0.0))?
        }
    };
    let n = samples;
    let mut cols: [Vec<f64>; 7] = Default::default();
    for i in 0..n {
        let t = sol.t_f * i as f64 / (n - 1) as f64;
        let s = sol.state(t);
        let cmd = sol.attitude_command(start.xi, t);
        let values = [
            t,
            s.r - cfg.moon.radius,
            s.v_r,
            s.v_t - cfg.moon.rotation_rate * s.r,
            s.m,
            sol.theta(t).to_degrees(),
            cmd.psi.to_degrees(),
        ];
        for (c, v) in cols.iter_mut().zip(values) {
            c.push(v);
        }
    }
    let d = PyDict::new(py);
    d.set_item("t_f", sol.t_f)?;
    d.set_item("site_downrange_km", site.map(|s| s.downrange / 1e3))?;
    if let Some(site) = &site {
        // The hover point's distance beyond the site at arrival: R_M (xi(t_f) - xi_site(t_f)).
        let xi = start.xi + sol.state(sol.t_f).dxi;
        d.set_item("miss_m", site.miss(xi, sol.t_f))?;
    }
    for (k, c) in ["t", "altitude", "v_r", "v_t_rel", "mass", "theta_deg", "psi_deg"].iter().zip(cols) {
        d.set_item(k, c)?;
    }
    Ok(d)
}

/// Registers the functions of this file.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(optimal_phase_a, m)?)?;
    Ok(())
}
