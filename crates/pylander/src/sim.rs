//! One descent: `simulate` and `Run`.

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use lander_sim::fsw_log::{COLUMN_TYPES, COLUMNS, ColumnType, FswLog, LogCell, PARAMS, log_rows};
use lander_sim::table::HISTORY_COLUMNS;
use lander_sim::{Flight, InitialState, RunRecord};

use crate::config::Config;
use crate::convert::{IntRange, columns_to_dict, extract_field, opt_u64, to_py};
use crate::errors::{Error, PyLResult};

const INITIAL_KEYS: [&str; 6] = ["r", "xi", "v_r", "v_t", "psi", "psi_dot"];

/// The initial state as a dict (SI units, radians).
pub fn initial_dict<'py>(py: Python<'py>, s: &InitialState) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (k, v) in INITIAL_KEYS.iter().zip([s.r, s.xi, s.v_r, s.v_t, s.psi, s.psi_dot]) {
        d.set_item(k, v)?;
    }
    Ok(d)
}

pub(crate) fn extract_initial(cfg: &lander_sim::Config, obj: &Bound<'_, PyAny>) -> PyLResult<InitialState> {
    let d = obj
        .cast::<PyDict>()
        .map_err(|_| Error::Type("initial must be a dict with keys r, xi, v_r, v_t, psi, psi_dot".into()))?;
    let mut s = InitialState::nominal(cfg);
    for (key, value) in d.iter() {
        let key: String = key.extract().map_err(|_| Error::Type("keys of initial must be str".into()))?;
        let name = format!("initial.{key}");
        let v: f64 = extract_field(&value, &name)?;
        match key.as_str() {
            "r" => s.r = v,
            "xi" => s.xi = v,
            "v_r" => s.v_r = v,
            "v_t" => s.v_t = v,
            "psi" => s.psi = v,
            "psi_dot" => s.psi_dot = v,
            _ => {
                return Err(Error::argument(
                    name,
                    format!("unknown key; expected {}", INITIAL_KEYS.join(", ")),
                ));
            }
        }
    }
    Ok(s)
}

/// The touchdown dict of a record (NaN values when the vehicle never reached the ground).
pub fn touchdown_dict<'py>(py: Python<'py>, r: &RunRecord) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let nan = f64::NAN;
    let td = r.touchdown;
    let get = |f: fn(&lander_sim::Touchdown) -> f64| td.as_ref().map(f).unwrap_or(nan);
    d.set_item("v_r", get(|t| t.v_r))?;
    d.set_item("v_t_rel", get(|t| t.v_t_rel))?;
    d.set_item("tilt_deg", get(|t| t.tilt_deg))?;
    d.set_item("rate_deg_s", get(|t| t.rate_deg_s))?;
    d.set_item("time_of_flight_s", get(|t| t.time_of_flight_s))?;
    d.set_item("propellant_kg", td.map(|t| t.propellant_kg).unwrap_or(r.propellant_kg))?;
    d.set_item("touched_down", td.is_some())?;
    d.set_item("success", r.success)?;
    d.set_item("failure", r.failure.as_ref().map(|f| f.code()))?;
    d.set_item("failure_detail", r.failure.as_ref().map(ToString::to_string))?;
    let pads = PyList::empty(py);
    for i in 0..4 {
        let p = PyDict::new(py);
        p.set_item("v_r", td.map(|t| t.pads[i].v_r).unwrap_or(nan))?;
        p.set_item("v_t_rel", td.map(|t| t.pads[i].v_t_rel).unwrap_or(nan))?;
        pads.append(p)?;
    }
    d.set_item("pads", pads)?;
    Ok(d)
}

/// One flown descent: its record and, when recorded, its time history.
#[pyclass(frozen, module = "pylander._pylander", name = "Run")]
pub struct Run {
    flight: Flight,
    config: lander_sim::Config,
    seed: Option<u64>,
    fsw_log: Option<FswLog>,
}

impl Run {
    /// The run's record.
    pub fn record_ref(&self) -> &RunRecord {
        &self.flight.record
    }
}

#[pymethods]
impl Run {
    /// Run index (in its campaign).
    #[getter]
    fn index(&self) -> u64 {
        self.flight.record.index
    }
    /// Campaign seed the start was drawn from (``None`` when flown from an explicit ``initial``).
    #[getter]
    fn seed(&self) -> Option<u64> {
        self.seed
    }
    /// Soft touchdown inside the envelope.
    #[getter]
    fn success(&self) -> bool {
        self.flight.record.success
    }
    /// Failure code (crash, time_limit, guidance, non_finite, mass_depleted, invalid_initial,
    /// site_unreachable, stalled, panic) or ``None``.
    #[getter]
    fn failure(&self) -> Option<&'static str> {
        self.flight.record.failure.as_ref().map(|f| f.code())
    }
    /// The dispersed start: dict r, xi, v_r, v_t, psi, psi_dot (SI units, radians).
    /// ``simulate(initial=run.initial)`` flies the same descent again.
    #[getter]
    fn initial<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        initial_dict(py, &self.flight.record.initial)
    }
    /// Touchdown state: dict v_r, v_t_rel (m/s), tilt_deg, rate_deg_s, time_of_flight_s,
    /// propellant_kg, touched_down, success, failure, failure_detail, and pads (list of four
    /// dicts v_r, v_t_rel). Values are NaN when the vehicle never reached the ground.
    #[getter]
    fn touchdown<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        touchdown_dict(py, &self.flight.record)
    }
    /// The phase change (dict time, altitude, v_r, v_t_rel, tilt_deg) or ``None``.
    #[getter]
    fn phase_change<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.flight.record.phase_change)
    }
    /// The full record (lander_sim::RunRecord as a dict, as serde_json gives it).
    #[getter]
    fn record<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.flight.record)
    }
    /// The time history as a dict of 1-D numpy arrays (columns of ``HISTORY_COLUMNS``:
    /// t, phase, altitude, v_r, v_t_rel, psi, psi_c, rate, torque, main_engine, jet_mode,
    /// mass, xi, measured_altitude, measured_v_r; SI units, radians), or ``None`` when flown
    /// with ``record=False``.
    #[getter]
    fn history<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.flight.history {
            Some(h) => Ok(columns_to_dict(py, HISTORY_COLUMNS, h)?.into_any()),
            None => Ok(py.None().into_bound(py)),
        }
    }
    /// The time history as a pandas DataFrame (``ValueError`` when not recorded).
    fn history_frame<'py>(&self, py: Python<'py>) -> PyLResult<Bound<'py, PyAny>> {
        let h =
            self.flight.history.as_ref().ok_or_else(|| {
                Error::argument("record", "the run was flown with record=False: no history")
            })?;
        let dict = columns_to_dict(py, HISTORY_COLUMNS, h)?;
        Ok(py.import("pandas")?.getattr("DataFrame")?.call1((dict,))?)
    }
    /// The flight software's call log as a pandas DataFrame, or ``None`` unless flown with
    /// ``fsw_log=True``: one row per call of the flight computer, in order, with the columns
    /// of ``FSW_LOG_COLUMNS`` (the CLI's ``--fsw-log`` file, docs/outputs-fsw-log.md); floats
    /// are float64 (NaN where the call has no such value), integers nullable ``Int64``, names
    /// ``object`` (``None`` where empty). ``attrs["params"]`` holds the flight computer's
    /// parameters (name -> value text, the file's ``#param`` lines), ``attrs["source"]`` what
    /// was flown.
    #[getter]
    fn fsw_log<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        match &self.fsw_log {
            Some(log) => fsw_log_frame(py, log),
            None => Ok(py.None().into_bound(py)),
        }
    }
    /// The configuration the run was flown with.
    #[getter]
    fn config(&self) -> Config {
        Config { inner: self.config.clone() }
    }

    fn __repr__(&self) -> String {
        let r = &self.flight.record;
        let outcome = match (&r.failure, r.touchdown) {
            (None, Some(t)) => {
                format!("soft touchdown at t={:.2} s, v_r={:.3} m/s", t.time_of_flight_s, t.v_r)
            }
            (Some(f), _) => format!("failed: {}", f.code()),
            (None, None) => "no touchdown".to_string(),
        };
        format!("Run(index={}, {outcome})", r.index)
    }
}

/// Flies one descent.
///
/// ``simulate(seed=s, run_index=i)`` is run ``i`` of the campaign with seed ``s`` (the dispersed
/// start of :func:`monte_carlo`, scaled by ``dispersion_scale``); ``simulate(initial=d)`` flies
/// from the start ``d`` (dict r, xi, v_r, v_t, psi, psi_dot in SI units and radians; absent keys
/// take the undispersed periselenium state), ignoring ``seed`` and ``dispersion_scale``.
/// ``simulate(initial=run.initial)`` reproduces ``run`` exactly for an ideal configuration; an
/// error model then draws the errors of run ``run_index`` of seed 0. ``error_scale``
/// multiplies every error sigma and both engine delays (model §11). ``record=True`` keeps the time
/// history. ``config`` is a :class:`Config`, a partial dict, a TOML path or ``None`` (the defaults).
/// ``optimality=True`` also solves the run's minimum-time phase (a) (model §12) into
/// ``phase_a_optimal_s`` and ``optimality_gap`` of its record.
#[pyfunction]
#[pyo3(
    signature = (config = None, *, seed = None, run_index = None, initial = None, record = true, dispersion_scale = 1.0, error_scale = 1.0, optimality = false, fsw_log = false),
    text_signature = "(config=None, *, seed=1, run_index=0, initial=None, record=True, dispersion_scale=1.0, error_scale=1.0, optimality=False, fsw_log=False)"
)]
#[allow(clippy::too_many_arguments)] // the Python signature
pub fn simulate(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    run_index: Option<&Bound<'_, PyAny>>,
    initial: Option<&Bound<'_, PyAny>>,
    record: bool,
    dispersion_scale: f64,
    error_scale: f64,
    optimality: bool,
    fsw_log: bool,
) -> PyLResult<Run> {
    let cfg = Config::resolve(config)?;
    let seed = opt_u64(seed, "seed", 1, IntRange::U64)?;
    let index = opt_u64(run_index, "run_index", 0, IntRange::U64)?;
    let initial = initial.filter(|i| !i.is_none());
    if fsw_log {
        if initial.is_some() {
            return Err(Error::argument(
                "fsw_log",
                "logs a run of a campaign seed: give seed and run_index, not initial",
            ));
        }
        let scales = lander_sim::Scales { dispersion: dispersion_scale, error: error_scale };
        let (mut flight, log) = py.detach(|| lander_sim::fly_run_logged(&cfg, seed, index, scales))?;
        if !record {
            flight.history = None;
        }
        if optimality {
            py.detach(|| lander_sim::optimality::annotate(&cfg, &mut flight.record));
        }
        return Ok(Run { flight, config: cfg, seed: Some(seed), fsw_log: Some(log) });
    }
    let (mut flight, seed) = match initial {
        Some(init) => {
            let start = extract_initial(&cfg, init)?;
            cfg.validate_scaled(error_scale)?;
            let scales = lander_sim::Scales { dispersion: 0.0, error: error_scale };
            let flown = py.detach(|| lander_sim::fly_from(&cfg, 0, index, scales, start, record))?;
            (flown, None)
        }
        None => {
            let scales = lander_sim::Scales { dispersion: dispersion_scale, error: error_scale };
            (py.detach(|| lander_sim::fly_run(&cfg, seed, index, scales, record))?, Some(seed))
        }
    };
    if optimality {
        py.detach(|| lander_sim::optimality::annotate(&cfg, &mut flight.record));
    }
    Ok(Run { flight, config: cfg, seed, fsw_log: None })
}

/// The dispersed start of run ``run_index`` of campaign ``seed`` (dict r, xi, v_r, v_t, psi,
/// psi_dot), without flying it.
#[pyfunction]
#[pyo3(
    signature = (config = None, *, seed = None, run_index = None, dispersion_scale = 1.0),
    text_signature = "(config=None, *, seed=1, run_index=0, dispersion_scale=1.0)"
)]
pub fn dispersed_initial<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    seed: Option<&Bound<'py, PyAny>>,
    run_index: Option<&Bound<'py, PyAny>>,
    dispersion_scale: f64,
) -> PyLResult<Bound<'py, PyDict>> {
    let cfg = Config::resolve(config)?;
    let seed = opt_u64(seed, "seed", 1, IntRange::U64)?;
    let index = opt_u64(run_index, "run_index", 0, IntRange::U64)?;
    if !(dispersion_scale.is_finite() && dispersion_scale >= 0.0) {
        return Err(Error::argument(
            "dispersion_scale",
            format!("{dispersion_scale} must be finite and >= 0"),
        ));
    }
    Ok(initial_dict(py, &lander_sim::dispersed_initial(&cfg, seed, index, dispersion_scale))?)
}

/// The log of [`Run::fsw_log`] as a DataFrame.
fn fsw_log_frame<'py>(py: Python<'py>, log: &FswLog) -> PyResult<Bound<'py, PyAny>> {
    let rows: Vec<_> = log_rows(log).collect();
    let pd = py.import("pandas")?;
    let dict = PyDict::new(py);
    for (j, (name, kind)) in COLUMNS.iter().zip(COLUMN_TYPES).enumerate() {
        let value: Bound<'py, PyAny> = match kind {
            ColumnType::Float => {
                let v: Vec<f64> =
                    rows.iter().map(|r| if let LogCell::F64(x) = r[j] { x } else { f64::NAN }).collect();
                numpy::PyArray1::from_vec(py, v).into_any()
            }
            ColumnType::Int => {
                let v: Vec<Option<i64>> =
                    rows.iter().map(|r| if let LogCell::Int(i) = r[j] { Some(i) } else { None }).collect();
                pd.call_method1("array", (PyList::new(py, v)?, "Int64"))?
            }
            ColumnType::Text => {
                let v: Vec<Option<&str>> =
                    rows.iter().map(|r| if let LogCell::Text(t) = r[j] { Some(t) } else { None }).collect();
                py.import("numpy")?.call_method1("array", (PyList::new(py, v)?, "object"))?
            }
        };
        dict.set_item(*name, value)?;
    }
    let frame = pd.getattr("DataFrame")?.call1((dict,))?;
    let params = PyDict::new(py);
    for p in PARAMS {
        params.set_item(p.name, (p.get)(&log.params))?;
    }
    let attrs = frame.getattr("attrs")?;
    attrs.set_item("params", params)?;
    attrs.set_item("source", &log.source)?;
    Ok(frame)
}

/// Registers the functions and classes of this file.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Run>()?;
    m.add("FSW_LOG_COLUMNS", COLUMNS.to_vec())?;
    m.add_function(wrap_pyfunction!(simulate, m)?)?;
    m.add_function(wrap_pyfunction!(dispersed_initial, m)?)?;
    Ok(())
}
