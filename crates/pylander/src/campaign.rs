//! Monte Carlo campaigns: `monte_carlo` (interruptible, GIL released), `Campaign`, and the
//! building blocks of distributed campaigns, `run_chunk` and `summarize`.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use pyo3::IntoPyObjectExt;
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use lander_sim::montecarlo::MAX_THREADS;
use lander_sim::table::{Kind, RUN_COLUMNS, write_csv};
use lander_sim::{CampaignError, CampaignOptions, MAX_IN_MEMORY_RUNS, MAX_RUNS, RunRecord, Summary};

use crate::args::{IN_MEMORY_RUNS, in_memory_run_range, opt_threads};
use crate::config::Config;
use crate::convert::{IntRange, arg_u64, columns_to_dict, columns_to_frame, opt_u64, to_py};
use crate::errors::{Error, PyLResult};
use crate::interrupt::interruptible;
use crate::sim::{initial_dict, simulate, touchdown_dict};

/// A finished Monte Carlo campaign: one record per run in index order and its statistics.
#[pyclass(frozen, module = "pylander._pylander", name = "Campaign")]
pub struct Campaign {
    records: Vec<RunRecord>,
    summary: Summary,
    config: lander_sim::Config,
}

#[pymethods]
impl Campaign {
    /// Statistics: the same dict as the CLI's ``summary.json`` (lander_sim::Summary).
    #[getter]
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py(py, &self.summary)
    }
    /// ``summary.json`` exactly as the CLI writes it (pretty JSON with a final newline).
    fn summary_json(&self) -> String {
        serde_json::to_string_pretty(&self.summary).expect("a Summary always serialises") + "\n"
    }
    /// Per-run table as a dict of 1-D numpy columns (``RUN_COLUMNS``, in run order): floats are
    /// float64 with NaN where the run has no value, ints int64, flags bool, text str.
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        columns_to_dict(py, RUN_COLUMNS, &self.records)
    }
    /// Campaign seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.summary.seed
    }
    /// Dispersion scale factor.
    #[getter]
    fn dispersion_scale(&self) -> f64 {
        self.summary.dispersion_scale
    }
    /// Error-model scale factor (every error sigma and both engine delays).
    #[getter]
    fn error_scale(&self) -> f64 {
        self.summary.error_scale
    }
    /// The configuration the campaign was flown with.
    #[getter]
    fn config(&self) -> Config {
        Config { inner: self.config.clone() }
    }
    /// The per-run table as a pandas DataFrame (the columns of :attr:`runs`).
    fn to_pandas<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        columns_to_frame(py, RUN_COLUMNS, &self.records)
    }
    /// Writes the per-run table as Parquet (needs pyarrow: ``pip install pylander[parquet]``).
    fn to_parquet(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let df = self.to_pandas(py)?;
        // Text columns as pandas' string dtype, so that one whose every cell is null is still
        // utf8 in the file (as the CLI writes it), not pyarrow's null type.
        for c in RUN_COLUMNS.iter().filter(|c| c.kind == Kind::Text) {
            let column = df.get_item(c.name)?.call_method1("astype", ("string",))?;
            df.set_item(c.name, column)?;
        }
        let kwargs = PyDict::new(py);
        kwargs.set_item("index", false)?;
        df.call_method("to_parquet", (path,), Some(&kwargs))?;
        Ok(())
    }
    /// Writes the per-run table as CSV, byte for byte as the CLI's ``runs.csv``.
    fn to_csv(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let mut buf = Vec::new();
        py.detach(|| write_csv(&mut buf, RUN_COLUMNS, &self.records))?;
        std::fs::write(&path, buf)?;
        Ok(())
    }
    /// Run ``index``'s full record as a dict (lander_sim::RunRecord through serde_json).
    fn record<'py>(&self, py: Python<'py>, index: &Bound<'py, PyAny>) -> PyLResult<Bound<'py, PyAny>> {
        let r = self.get(index)?;
        Ok(to_py(py, r)?)
    }
    /// Run ``index``'s touchdown dict (as :attr:`Run.touchdown`).
    fn touchdown<'py>(&self, py: Python<'py>, index: &Bound<'py, PyAny>) -> PyLResult<Bound<'py, PyDict>> {
        Ok(touchdown_dict(py, self.get(index)?)?)
    }
    /// Run ``index``'s dispersed start (as :attr:`Run.initial`).
    fn initial<'py>(&self, py: Python<'py>, index: &Bound<'py, PyAny>) -> PyLResult<Bound<'py, PyDict>> {
        Ok(initial_dict(py, &self.get(index)?.initial)?)
    }
    /// Re-flies run ``index`` alone: the same descent as in the campaign, with its history when
    /// ``record`` and its flight software's log when ``fsw_log`` (both by default, what
    /// ``plots.timeline`` draws).
    #[pyo3(signature = (index, *, record = true, fsw_log = true))]
    fn rerun(
        &self,
        py: Python<'_>,
        index: &Bound<'_, PyAny>,
        record: bool,
        fsw_log: bool,
    ) -> PyLResult<crate::sim::Run> {
        let idx = self.get(index)?.index.into_bound_py_any(py)?;
        let cfg = Config { inner: self.config.clone() }.into_bound_py_any(py)?;
        let seed = self.summary.seed.into_bound_py_any(py)?;
        let s = &self.summary;
        let (dispersion, errors, optimality) =
            (s.dispersion_scale, s.error_scale, s.optimality_gap.is_some());
        simulate(
            py,
            Some(&cfg),
            Some(&seed),
            Some(&idx),
            None,
            record,
            dispersion,
            errors,
            optimality,
            fsw_log,
        )
    }
    fn __len__(&self) -> usize {
        self.records.len()
    }
    fn __repr__(&self) -> String {
        format!(
            "Campaign(runs={}, seed={}, soft_touchdowns={}, dispersion_scale={})",
            self.summary.runs, self.summary.seed, self.summary.soft_touchdowns, self.summary.dispersion_scale
        )
    }
}

impl Campaign {
    /// The record of the Python int `index`: `ValueError` naming `index` unless it is in
    /// `0..len` (a negative or huge int included).
    fn get(&self, index: &Bound<'_, PyAny>) -> PyLResult<&RunRecord> {
        let n = self.records.len();
        let range =
            IntRange { min: 0, max: (n as u64).saturating_sub(1), note: "the campaign's run indices" };
        let i = arg_u64(index, "index", range)?;
        self.records
            .get(i as usize)
            .ok_or_else(|| Error::argument("index", format!("{i} out of range for {n} runs")))
    }
}

/// Runs a Monte Carlo campaign of ``runs`` dispersed descents; run ``i`` draws its start from
/// stream ``i`` of ``seed``, so the result does not depend on ``threads``.
///
/// The GIL is released while the runs fly; Ctrl-C (SIGINT) stops the campaign promptly with
/// ``KeyboardInterrupt``. ``threads=None`` uses all cores; ``progress=True`` shows a progress
/// bar on stderr (when it is a terminal). ``config`` is a :class:`Config`, a partial dict, a
/// TOML path or ``None`` (the defaults). ``runs`` is in ``[1, MAX_IN_MEMORY_RUNS]`` (every record
/// is held in memory) and ``threads`` in ``[1, MAX_THREADS]``: ``ValueError`` naming the argument
/// and the bound otherwise. ``optimality=True`` also solves each run's minimum-time phase (a)
/// (model §12): ``phase_a_optimal_s`` and ``optimality_gap`` in the records, the summary's
/// ``optimality_gap`` statistics.
#[pyfunction]
#[pyo3(
    signature = (config = None, *, runs = None, seed = None, threads = None, dispersion_scale = 1.0, error_scale = 1.0, progress = false, optimality = false),
    text_signature = "(config=None, *, runs=100, seed=1, threads=None, dispersion_scale=1.0, error_scale=1.0, progress=False, optimality=False)"
)]
#[allow(clippy::too_many_arguments)] // the Python signature
pub fn monte_carlo(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    runs: Option<&Bound<'_, PyAny>>,
    seed: Option<&Bound<'_, PyAny>>,
    threads: Option<&Bound<'_, PyAny>>,
    dispersion_scale: f64,
    error_scale: f64,
    progress: bool,
    optimality: bool,
) -> PyLResult<Campaign> {
    let cfg = Config::resolve(config)?;
    let runs = opt_u64(runs, "runs", 100, IN_MEMORY_RUNS)?;
    let seed = opt_u64(seed, "seed", 1, IntRange::U64)?;
    let threads = opt_threads(threads, "threads")?;

    let cancel = AtomicBool::new(false);
    let done = AtomicUsize::new(0);
    let report = |n: usize| {
        done.fetch_max(n, Ordering::Relaxed);
    };
    let bar = if progress && std::io::stderr().is_terminal() {
        let bar = ProgressBar::with_draw_target(Some(runs), ProgressDrawTarget::stderr());
        bar.set_style(
            ProgressStyle::with_template("{bar:40} {pos}/{len} runs, {per_sec}, eta {eta}")
                .expect("a valid progress template"),
        );
        bar
    } else {
        ProgressBar::hidden()
    };
    let opts = CampaignOptions {
        dispersion_scale,
        error_scale,
        threads,
        progress: Some(&report),
        cancel: Some(&cancel),
        optimality,
    };
    let result = interruptible(
        py,
        &cancel,
        || lander_sim::run_campaign(&cfg, seed, runs, &opts),
        || bar.set_position(done.load(Ordering::Relaxed) as u64),
    );
    bar.finish_and_clear();
    let result = result??;
    Ok(Campaign { records: result.records, summary: result.summary, config: cfg })
}

/// Flies runs ``start..end`` of campaign ``seed`` (one chunk of a distributed campaign) and
/// returns their records as bytes (serde_json of ``Vec<RunRecord>``) for :func:`summarize`.
/// ``config`` is a :class:`Config`, its :meth:`Config.to_json` text, a dict, a TOML path or
/// ``None``. The GIL is released while the runs fly. ``0 <= start <= end <= MAX_RUNS`` and
/// ``end - start <= MAX_IN_MEMORY_RUNS`` (``ValueError`` naming the argument otherwise);
/// ``threads`` is ``None`` (all cores) or in ``[1, MAX_THREADS]``.
#[pyfunction]
#[pyo3(signature = (config, seed, start, end, dispersion_scale = 1.0, threads = None, error_scale = 1.0))]
#[allow(clippy::too_many_arguments)] // the Python signature's arguments
pub fn run_chunk<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    seed: &Bound<'py, PyAny>,
    start: &Bound<'py, PyAny>,
    end: &Bound<'py, PyAny>,
    dispersion_scale: f64,
    threads: Option<&Bound<'py, PyAny>>,
    error_scale: f64,
) -> PyLResult<Bound<'py, PyBytes>> {
    let cfg = Config::resolve(config)?;
    let seed = arg_u64(seed, "seed", IntRange::U64)?;
    let (start, end) = in_memory_run_range(start, end)?;
    let threads = opt_threads(threads, "threads")?;
    let bytes = py.detach(|| -> Result<Vec<u8>, CampaignError> {
        let opts = CampaignOptions { dispersion_scale, error_scale, threads, ..CampaignOptions::default() };
        let records = lander_sim::run_range(&cfg, seed, start, end, &opts)?;
        Ok(serde_json::to_vec(&records).expect("records always serialise"))
    })?;
    Ok(PyBytes::new(py, &bytes))
}

/// Builds the :class:`Campaign` of a distributed run from the chunks of :func:`run_chunk`
/// (in any order): the records are sorted by index and must be exactly ``0..runs``, each once
/// (``ValueError`` otherwise); the statistics are lander_sim::Summary::from_records with the
/// given wall time.
#[pyfunction]
#[pyo3(signature = (config, seed, dispersion_scale, chunks, wall_time_s = 0.0, error_scale = 1.0))]
pub fn summarize(
    py: Python<'_>,
    config: Option<&Bound<'_, PyAny>>,
    seed: &Bound<'_, PyAny>,
    dispersion_scale: f64,
    chunks: Vec<Vec<u8>>,
    wall_time_s: f64,
    error_scale: f64,
) -> PyLResult<Campaign> {
    let cfg = Config::resolve(config)?;
    let seed = arg_u64(seed, "seed", IntRange::U64)?;
    let (records, summary) = py.detach(|| -> PyLResult<(Vec<RunRecord>, Summary)> {
        let mut records = Vec::new();
        for (i, c) in chunks.iter().enumerate() {
            let part: Vec<RunRecord> = serde_json::from_slice(c).map_err(|e| {
                Error::argument(format!("chunks[{i}]"), format!("not a run_chunk result: {e}"))
            })?;
            records.extend(part);
        }
        records.sort_by_key(|r| r.index);
        for (expected, r) in records.iter().enumerate() {
            if r.index != expected as u64 {
                return Err(Error::argument(
                    "chunks",
                    format!(
                        "run indices must be exactly 0..{} once each: found {} at position {expected}",
                        records.len(),
                        r.index
                    ),
                ));
            }
        }
        let mut summary = Summary::from_records(seed, dispersion_scale, &records, wall_time_s);
        summary.error_scale = error_scale;
        Ok((records, summary))
    })?;
    Ok(Campaign { records, summary, config: cfg })
}

/// Registers the functions and classes of this file.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Campaign>()?;
    m.add("MAX_RUNS", MAX_RUNS)?;
    m.add("MAX_IN_MEMORY_RUNS", MAX_IN_MEMORY_RUNS)?;
    m.add("MAX_THREADS", MAX_THREADS)?;
    m.add_function(wrap_pyfunction!(monte_carlo, m)?)?;
    m.add_function(wrap_pyfunction!(run_chunk, m)?)?;
    m.add_function(wrap_pyfunction!(summarize, m)?)?;
    Ok(())
}
