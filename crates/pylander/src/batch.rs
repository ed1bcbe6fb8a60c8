//! A batch of descents from given starts: `fly_batch` (GIL released, interruptible).

use std::sync::atomic::AtomicBool;

use numpy::{PyArray2, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use lander_sim::table::RUN_COLUMNS;
use lander_sim::{InitialState, MAX_IN_MEMORY_RUNS};

use crate::args::opt_threads;
use crate::config::Config;
use crate::convert::columns_to_frame;
use crate::errors::{Error, PyLResult};
use crate::interrupt::interruptible;

/// The runs.csv names of the initial state, in the column order of an (N, 6) array.
pub const INITIAL_COLUMNS: [&str; 6] = ["r0", "xi0", "v_r0", "v_t0", "psi0", "rate0"];

fn set(s: &mut InitialState, column: usize, v: f64) {
    match column {
        0 => s.r = v,
        1 => s.xi = v,
        2 => s.v_r = v,
        3 => s.v_t = v,
        4 => s.psi = v,
        _ => s.psi_dot = v,
    }
}

/// A column of floats as a Vec (`numpy.asarray(obj, float64)`, 1-D).
fn float_column(py: Python<'_>, obj: &Bound<'_, PyAny>, name: &str) -> PyLResult<Vec<f64>> {
    let arr = py
        .import("numpy")?
        .call_method1("asarray", (obj, "float64"))
        .map_err(|e| Error::Type(format!("column `{name}` of initial_states must hold floats: {e}")))?;
    let arr = arr.call_method1("reshape", (-1,))?;
    Ok(arr.extract::<Vec<f64>>()?)
}

/// 1 to MAX_IN_MEMORY_RUNS rows, checked before any copy.
fn check_rows(n: usize) -> PyLResult<()> {
    if n == 0 || n as u64 > MAX_IN_MEMORY_RUNS {
        return Err(Error::argument(
            "initial_states",
            format!(
                "has {n} rows: must hold between 1 and {MAX_IN_MEMORY_RUNS} starts (MAX_IN_MEMORY_RUNS: \
                 the most run records one in-memory call may hold)"
            ),
        ));
    }
    Ok(())
}

/// The starts of `obj`: an (N, 6) float array (columns r0, xi0, v_r0, v_t0, psi0, rate0) or a
/// mapping / DataFrame with some of those columns (the others take the nominal start). Any
/// non-finite value is a `ValueError` naming its row and column.
fn extract_starts(
    py: Python<'_>,
    cfg: &lander_sim::Config,
    obj: &Bound<'_, PyAny>,
) -> PyLResult<Vec<InitialState>> {
    let nominal = InitialState::nominal(cfg);
    let run_columns: Vec<&str> = RUN_COLUMNS.iter().map(|c| c.name).collect();
    let mut columns: Vec<(usize, Vec<f64>)> = Vec::new();
    let is_table = obj.is_instance_of::<PyDict>() || obj.hasattr("columns")?;
    if is_table {
        let keys = if obj.is_instance_of::<PyDict>() {
            obj.cast::<PyDict>().map_err(PyErr::from)?.keys().into_any()
        } else {
            obj.getattr("columns")?.call_method0("tolist")?
        };
        let keys: Vec<String> = keys
            .extract()
            .map_err(|e| Error::Type(format!("the column names of initial_states must be str: {e}")))?;
        for k in &keys {
            if !run_columns.contains(&k.as_str()) {
                return Err(Error::argument(
                    "initial_states",
                    format!(
                        "unknown column `{k}`: the start is given by the runs.csv columns {} \
                         (other runs.csv columns are ignored)",
                        INITIAL_COLUMNS.join(", ")
                    ),
                ));
            }
        }
        for (j, name) in INITIAL_COLUMNS.iter().enumerate() {
            if keys.iter().any(|k| k == name) {
                let column = obj.get_item(*name)?;
                let rows = column.len().map_err(|_| {
                    Error::Type(format!(
                        "column `{name}` of initial_states must be a sequence of floats, not {}",
                        column.get_type().name().map(|n| n.to_string()).unwrap_or_default()
                    ))
                })?;
                check_rows(rows)?;
                columns.push((j, float_column(py, &column, name)?));
            }
        }
        if columns.is_empty() {
            return Err(Error::argument(
                "initial_states",
                format!("no initial-state column: expected some of {}", INITIAL_COLUMNS.join(", ")),
            ));
        }
        let n = columns[0].1.len();
        if let Some((j, c)) = columns.iter().find(|(_, c)| c.len() != n) {
            return Err(Error::argument(
                "initial_states",
                format!(
                    "column `{}` has {} rows, `{}` has {n}",
                    INITIAL_COLUMNS[*j],
                    c.len(),
                    INITIAL_COLUMNS[columns[0].0]
                ),
            ));
        }
    } else {
        let arr = py.import("numpy")?.call_method1("asarray", (obj, "float64")).map_err(|e| {
            Error::Type(format!("initial_states must be an (N, 6) float array or a DataFrame: {e}"))
        })?;
        let arr = arr.cast::<PyArray2<f64>>().map_err(|_| {
            Error::argument(
                "initial_states",
                "must be a 2-D (N, 6) array (columns r0, xi0, v_r0, v_t0, psi0, rate0)",
            )
        })?;
        let view = arr.readonly();
        let a = view.as_array();
        check_rows(a.nrows())?;
        if a.ncols() != 6 {
            return Err(Error::argument(
                "initial_states",
                format!("has {} columns: must be (N, 6), columns {}", a.ncols(), INITIAL_COLUMNS.join(", ")),
            ));
        }
        for j in 0..6 {
            columns.push((j, a.column(j).to_vec()));
        }
    }
    let n = columns[0].1.len();
    check_rows(n)?;
    let mut starts = vec![nominal; n];
    for (j, values) in &columns {
        for (i, (s, &v)) in starts.iter_mut().zip(values).enumerate() {
            if !v.is_finite() {
                return Err(Error::argument(
                    format!("initial_states[{i}, {}]", INITIAL_COLUMNS[*j]),
                    format!("{v} must be finite"),
                ));
            }
            set(s, *j, v);
        }
    }
    Ok(starts)
}

/// Flies one descent from each start of ``initial_states`` in parallel (GIL released, Ctrl-C
/// stops it with ``KeyboardInterrupt``) and returns their records as a pandas DataFrame with the
/// columns of ``RUN_COLUMNS``, row ``i`` (``index`` ``i``) flown from start ``i``: the same bits
/// on any number of threads.
///
/// ``initial_states`` is an (N, 6) float array with the columns r0, xi0, v_r0, v_t0, psi0, rate0
/// (SI units, radians: the runs.csv names), or a DataFrame / dict of columns with some of those
/// names (absent ones take the undispersed start; other runs.csv columns are ignored, so
/// ``campaign.to_pandas()`` re-flies a campaign), with 1 to ``MAX_IN_MEMORY_RUNS`` rows. A
/// non-finite value, an unknown column or a size out of bounds is a ``ValueError`` naming the
/// argument; a start at or below the hover altitude is flown as a recorded ``invalid_initial``
/// failure. ``threads`` is ``None`` (all cores) or in ``[1, MAX_THREADS]``.
#[pyfunction]
#[pyo3(signature = (config, initial_states, *, threads = None))]
pub fn fly_batch<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    initial_states: &Bound<'py, PyAny>,
    threads: Option<&Bound<'py, PyAny>>,
) -> PyLResult<Bound<'py, PyAny>> {
    let cfg = Config::resolve(config)?;
    let starts = extract_starts(py, &cfg, initial_states)?;
    let threads = opt_threads(threads, "threads")?;
    let cancel = AtomicBool::new(false);
    let records = interruptible(
        py,
        &cancel,
        || lander_sim::fly_batch(&cfg, &starts, threads, None, Some(&cancel)),
        || {},
    )??;
    Ok(columns_to_frame(py, RUN_COLUMNS, &records)?)
}

/// Registers the functions of this file.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("INITIAL_COLUMNS", INITIAL_COLUMNS.to_vec())?;
    m.add_function(wrap_pyfunction!(fly_batch, m)?)?;
    Ok(())
}
