//! The true minimum-time phase (a) of one start (model §12), for plots beside the flown one.

use pyo3::prelude::*;
use pyo3::types::PyDict;

use gnc_core::{OptimalGuidance, OptimalSettings};
use lander_sim::InitialState;
use lander_sim::optimality::{REFERENCE_STEPS, reference_problem};

use crate::config::Config;
use crate::errors::{Error, PyLResult};
use crate::sim::extract_initial;

/// The minimum-time phase (a) from ``initial`` (dict r, xi, v_r, v_t, psi, psi_dot as for
/// :func:`simulate`; ``None``: the undispersed periselenium) with the configuration's truth model
/// and initial mass (model §12): a dict with ``t_f`` (s) and, at ``samples`` equally spaced
/// times from 0 to t_f, the lists ``t`` (s), ``altitude`` (m), ``v_r``, ``v_t_rel`` (m/s),
/// ``mass`` (kg), ``theta_deg`` (the thrust angle of model §3.1: thrust = sin(theta) r_hat +
/// cos(theta) t_hat) and ``psi_deg`` (the attitude that points the thrust so).
#[pyfunction]
#[pyo3(
    signature = (config = None, *, initial = None, samples = 200),
    text_signature = "(config=None, *, initial=None, samples=200)"
)]
pub fn optimal_phase_a<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    initial: Option<&Bound<'py, PyAny>>,
    samples: usize,
) -> PyLResult<Bound<'py, PyDict>> {
    let cfg = Config::resolve(config)?;
    if !(2..=1_000_000).contains(&samples) {
        return Err(Error::argument("samples", format!("{samples} must be in [2, 1000000]")));
    }
    let start = match initial.filter(|i| !i.is_none()) {
        Some(i) => extract_initial(&cfg, i)?,
        None => InitialState::nominal(&cfg),
    };
    let problem = reference_problem(&cfg, &start);
    let settings = OptimalSettings { steps: REFERENCE_STEPS, ..OptimalSettings::default() };
    let sol = py.detach(|| OptimalGuidance::new(settings).solve(&problem, None))?;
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
