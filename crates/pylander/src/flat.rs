//! Phase (a) flat guidance (gnc_core::guidance::phase_a::flat): `solve_flat_guidance`, `FlatSolution`,
//! `mean_thrust_acceleration`.

use pyo3::prelude::*;

use gnc_core::{FlatGuess, FlatGuidance, FlatProblem, FlatSolverSettings};

use crate::convert::{IntRange, arg_u64, map_float};
use crate::errors::{Error, PyLResult};

/// A converged solution of the flat minimum-time problem (paper Eqs. 3-20), with the problem it
/// solves. Times ``t`` are measured from the sample instant t_k; the methods taking ``t`` accept
/// a float (returning a float) or an array (returning a float64 array of the same shape).
#[pyclass(frozen, module = "pylander._pylander", name = "FlatSolution")]
pub struct FlatSolution {
    solution: gnc_core::FlatSolution,
    problem: FlatProblem,
}

#[pymethods]
impl FlatSolution {
    /// L1 = lambda_1,0 / lambda_4,0.
    #[getter]
    fn lambda1(&self) -> f64 {
        self.solution.lambda1
    }
    /// L3 = lambda_3,0 / lambda_4,0.
    #[getter]
    fn lambda3(&self) -> f64 {
        self.solution.lambda3
    }
    /// Time to go from t_k, s.
    #[getter]
    fn t_go(&self) -> f64 {
        self.solution.t_go
    }
    /// Newton iterations used.
    #[getter]
    fn iterations(&self) -> u32 {
        self.solution.iterations
    }
    /// Final max-abs residual of the target equations (m and m/s).
    #[getter]
    fn residual(&self) -> f64 {
        self.solution.residual
    }
    /// The problem as a dict (x0, vx0, vy0, g, a, x_f, vy_f).
    #[getter]
    fn problem(&self) -> std::collections::BTreeMap<&'static str, f64> {
        let p = &self.problem;
        [
            ("x0", p.x0),
            ("vx0", p.vx0),
            ("vy0", p.vy0),
            ("g", p.g),
            ("a", p.a),
            ("x_f", p.x_f),
            ("vy_f", p.vy_f),
        ]
        .into_iter()
        .collect()
    }

    /// Thrust angle theta(t), rad (tan theta = L3 - L1 t, cos theta < 0).
    fn theta<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyLResult<Bound<'py, PyAny>> {
        let s = self.solution;
        let [out] = map_float(py, t, |x| [s.theta(x)])?;
        Ok(out)
    }

    /// Rate theta'(t) = -L1 / (1 + (L3 - L1 t)^2), rad/s.
    fn theta_dot<'py>(&self, py: Python<'py>, t: &Bound<'py, PyAny>) -> PyLResult<Bound<'py, PyAny>> {
        let s = self.solution;
        // psi_c = xi_k + pi/2 - theta, so theta' = -psi_c'.
        let [out] = map_float(py, t, |x| [-s.attitude_command(0.0, x).psi_dot])?;
        Ok(out)
    }

    /// Commanded attitude (psi_c, psi_c', psi_c'') at t, with psi_c = xi_k + pi/2 - theta(t),
    /// in rad, rad/s, rad/s^2.
    #[pyo3(signature = (t, xi_k = 0.0))]
    fn attitude_command<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
        xi_k: f64,
    ) -> PyLResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let s = self.solution;
        let [a, b, c] = map_float(py, t, |x| {
            let cmd = s.attitude_command(xi_k, x);
            [cmd.psi, cmd.psi_dot, cmd.psi_ddot]
        })?;
        Ok((a, b, c))
    }

    /// Flat state (x, v_x, v_y) at t along this solution (closed form, Eqs. 16-18).
    fn state<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
    ) -> PyLResult<(Bound<'py, PyAny>, Bound<'py, PyAny>, Bound<'py, PyAny>)> {
        let (s, p) = (self.solution, self.problem);
        let [a, b, c] = map_float(py, t, |x| {
            let st = p.state(s.lambda1, s.lambda3, x);
            [st.x, st.vx, st.vy]
        })?;
        Ok((a, b, c))
    }

    /// Warm start ``(lambda1, lambda3, t_go)`` for a sample ``elapsed`` seconds later.
    fn shifted(&self, elapsed: f64) -> (f64, f64, f64) {
        let g = self.solution.shifted(elapsed);
        (g.lambda1, g.lambda3, g.t_go)
    }

    /// ``(lambda1, lambda3, t_go)``.
    fn as_tuple(&self) -> (f64, f64, f64) {
        (self.solution.lambda1, self.solution.lambda3, self.solution.t_go)
    }

    fn __repr__(&self) -> String {
        let s = &self.solution;
        format!(
            "FlatSolution(lambda1={:?}, lambda3={:?}, t_go={:?}, iterations={}, residual={:e})",
            s.lambda1, s.lambda3, s.t_go, s.iterations, s.residual
        )
    }
}

fn extract_guess(guess: &Bound<'_, PyAny>) -> PyLResult<FlatGuess> {
    if let Ok(sol) = guess.cast::<FlatSolution>() {
        let s = sol.get().solution;
        return Ok(FlatGuess { lambda1: s.lambda1, lambda3: s.lambda3, t_go: s.t_go });
    }
    let (lambda1, lambda3, t_go): (f64, f64, f64) = guess.extract().map_err(|_| {
        Error::Type("guess must be a (lambda1, lambda3, t_go) tuple of floats or a FlatSolution".into())
    })?;
    Ok(FlatGuess { lambda1, lambda3, t_go })
}

/// Solves the flat minimum-time problem of one phase (a) sample (paper Eqs. 3-20).
///
/// Arguments are the flat state at t_k (``x0`` = r_k in m, ``vx0`` = v_r,k and ``vy0`` = v_t,k
/// in m/s), constant gravity ``g`` and thrust acceleration ``a`` (m/s^2) and the targets ``x_f``
/// (m) and ``vy_f`` (m/s; v_x,f = 0). ``guess`` is a warm start: a ``(lambda1, lambda3, t_go)``
/// tuple or a :class:`FlatSolution`; ``None`` uses the paper's guess (Eq. 19).
///
/// Raises ``ValueError`` naming the argument for bad input and :class:`GuidanceError` when the
/// solver does not converge.
#[pyfunction]
#[pyo3(signature = (x0, vx0, vy0, g, a, x_f, vy_f, guess = None, *, tolerance = None, max_iterations = None))]
#[allow(clippy::too_many_arguments)]
pub fn solve_flat_guidance(
    py: Python<'_>,
    x0: f64,
    vx0: f64,
    vy0: f64,
    g: f64,
    a: f64,
    x_f: f64,
    vy_f: f64,
    guess: Option<&Bound<'_, PyAny>>,
    tolerance: Option<f64>,
    max_iterations: Option<&Bound<'_, PyAny>>,
) -> PyLResult<FlatSolution> {
    let problem = FlatProblem::new(x0, vx0, vy0, g, a, x_f, vy_f)?;
    let guess = match guess {
        Some(g) if !g.is_none() => Some(extract_guess(g)?),
        _ => None,
    };
    let mut settings = FlatSolverSettings::default();
    if let Some(tol) = tolerance {
        settings.tolerance = tol;
    }
    if let Some(n) = max_iterations.filter(|n| !n.is_none()) {
        let range = IntRange { min: 1, max: u64::from(u32::MAX), note: "an unsigned 32-bit int" };
        settings.max_iterations = arg_u64(n, "max_iterations", range)? as u32;
    }
    let guidance = FlatGuidance { settings };
    let solution = py.detach(|| guidance.solve(&problem, guess))?;
    Ok(FlatSolution { solution, problem })
}

/// Mean thrust acceleration over one guidance interval (paper Eq. 20),
/// ``a = -(c/dt) ln(1 - (T/m) dt / c)`` in m/s^2. ``ValueError`` names a bad argument.
#[pyfunction]
pub fn mean_thrust_acceleration(thrust: f64, mass: f64, exhaust_velocity: f64, dt: f64) -> PyLResult<f64> {
    Ok(gnc_core::mean_thrust_acceleration(thrust, mass, exhaust_velocity, dt)?)
}

/// Registers the functions and classes of this file.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<FlatSolution>()?;
    m.add_function(wrap_pyfunction!(solve_flat_guidance, m)?)?;
    m.add_function(wrap_pyfunction!(mean_thrust_acceleration, m)?)?;
    Ok(())
}
