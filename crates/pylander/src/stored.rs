//! Campaign directories written by distributed campaigns (`pylander.distributed.monte_carlo(...,
//! out=DIR)`): the manifest, one Parquet part per chunk written on the worker, the chunk's
//! summary accumulator beside it, and the summary reduced from the accumulators. The layout is
//! lander_sim::campaign_dir's (`manifest.json`, `runs.parquet/part-<start>.parquet`,
//! `summary.json`), plus `chunks/<start>-<end>.json`, the accumulator of each finished chunk.

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use lander_sim::campaign_dir::{DirError, Manifest, RunsFormat, verify, write_atomically};
use lander_sim::output::chunks::ChunkFile;
use lander_sim::output::integrity::DirLock;
use lander_sim::output::summary_file;
use lander_sim::parquet_runs::write_part_entry;
use lander_sim::{CampaignOptions, SummaryAccumulator};

use crate::args::{RUNS, opt_threads, run_range};
use crate::config::Config;
use crate::convert::{IntRange, arg_u64};
use crate::errors::{Error, PyLResult};

/// The exclusive lock of a campaign directory (``DIR/.lock``), held by the client of a
/// distributed campaign from its manifest to its summary: a second campaign on the directory
/// is a ``ValueError`` naming it. The operating system releases it if the process dies.
#[pyclass(module = "pylander._pylander")]
pub struct CampaignDirLock {
    lock: Option<DirLock>,
}

#[pymethods]
impl CampaignDirLock {
    /// Releases the lock (also when the object is garbage-collected).
    fn release(&mut self) {
        self.lock = None;
    }
}

/// Takes the exclusive lock of the campaign directory ``out`` (created if needed), without
/// waiting: ``ValueError`` when another campaign holds it.
#[pyfunction]
pub fn lock_campaign_dir(out: PathBuf) -> PyLResult<CampaignDirLock> {
    let lock = DirLock::acquire(&out).map_err(DirError::from)?;
    Ok(CampaignDirLock { lock: Some(lock) })
}

/// Checks the campaign directory ``path`` without writing anything and returns what it
/// commits: ``runs``, ``committed_runs``, ``uncommitted_bytes``, ``complete``, ``busy`` (a
/// campaign is writing it now), ``parts`` (the committed parts of runs.parquet, in run order)
/// and the checked manifest's ``seed``, ``dispersion_scale`` and ``error_scale``. A ``montecarlo
/// --out`` directory is checked against its checkpoint, a distributed one against its chunk
/// files; the manifest, checkpoint, chunk files and summary against their checksums and one
/// another. ``ValueError`` naming the file and what is wrong when the directory is damaged (a
/// file that does not parse or whose checksum does not match, a runs file shorter than
/// committed, a changed committed byte, a missing, altered or stray part, bytes past a finished
/// campaign's runs, runs that nothing commits, a summary of another campaign).
#[pyfunction]
pub fn verify_campaign(py: Python<'_>, path: PathBuf) -> PyLResult<Bound<'_, PyDict>> {
    let v = py.detach(|| verify(&path))?;
    let d = PyDict::new(py);
    d.set_item("runs", v.manifest.runs)?;
    d.set_item("committed_runs", v.committed_runs)?;
    d.set_item("uncommitted_bytes", v.uncommitted_bytes)?;
    d.set_item("complete", u64::from(v.complete()))?;
    d.set_item("busy", v.busy)?;
    d.set_item("parts", v.parts.iter().map(|p| p.name.clone()).collect::<Vec<_>>())?;
    d.set_item("seed", v.manifest.seed)?;
    d.set_item("dispersion_scale", v.manifest.dispersion_scale)?;
    d.set_item("error_scale", v.manifest.error_scale)?;
    Ok(d)
}

/// Prepares the campaign directory ``out`` of a distributed campaign: writes its
/// ``manifest.json`` (format parquet, blocks of ``chunk_size``), or checks the one there
/// (``ValueError`` naming what differs: a directory holds one campaign). Returns whether a
/// campaign was already there (its finished chunks are then skipped).
#[pyfunction]
#[pyo3(signature = (config, seed, runs, dispersion_scale, chunk_size, out, error_scale = 1.0))]
pub fn prepare_campaign_dir(
    config: Option<&Bound<'_, PyAny>>,
    seed: &Bound<'_, PyAny>,
    runs: &Bound<'_, PyAny>,
    dispersion_scale: f64,
    chunk_size: &Bound<'_, PyAny>,
    out: PathBuf,
    error_scale: f64,
) -> PyLResult<bool> {
    let cfg = Config::resolve(config)?;
    let seed = arg_u64(seed, "seed", IntRange::U64)?;
    let runs = arg_u64(runs, "runs", RUNS)?;
    let chunk = arg_u64(chunk_size, "chunk_size", RUNS)?;
    cfg.validate_scaled(error_scale)?;
    let asked = Manifest {
        error_scale,
        ..Manifest::with_blocks(&cfg, seed, runs, dispersion_scale, RunsFormat::Parquet, chunk)
    };
    if out.join("manifest.json").exists() {
        let there = Manifest::read(&out)?;
        let mut differences = there.differences(&asked);
        if there.block_runs != asked.block_runs {
            differences.push(format!(
                "chunk_size: {} in the directory, {} asked",
                there.block_runs, asked.block_runs
            ));
        }
        if !differences.is_empty() {
            return Err(Error::argument(
                "out",
                format!("{} holds another campaign: {}", out.display(), differences.join("; ")),
            ));
        }
        return Ok(true);
    }
    asked.write(&out)?;
    Ok(false)
}

/// Task body of a distributed campaign written to ``out``: flies runs ``start..end``, writes
/// them as ``out/runs.parquet/part-<start>.parquet`` and their summary accumulator as
/// ``out/chunks/<start>-<end>.json`` (each atomically, the part first), and returns the
/// accumulator (JSON bytes, a few kB: no record goes back to the client). A chunk whose
/// accumulator is already there is not flown again: its accumulator is returned.
#[pyfunction]
#[pyo3(signature = (config, seed, start, end, dispersion_scale, threads, out, error_scale = 1.0))]
#[allow(clippy::too_many_arguments)]
pub fn run_chunk_to_dir<'py>(
    py: Python<'py>,
    config: Option<&Bound<'py, PyAny>>,
    seed: &Bound<'py, PyAny>,
    start: &Bound<'py, PyAny>,
    end: &Bound<'py, PyAny>,
    dispersion_scale: f64,
    threads: Option<&Bound<'py, PyAny>>,
    out: PathBuf,
    error_scale: f64,
) -> PyLResult<Bound<'py, PyBytes>> {
    let cfg = Config::resolve(config)?;
    let seed = arg_u64(seed, "seed", IntRange::U64)?;
    let (start, end) = run_range(start, end)?;
    let threads = opt_threads(threads, "threads")?;
    let acc_path = ChunkFile::path(&out, start, end);
    let bytes = py.detach(|| -> PyLResult<Vec<u8>> {
        let done = || -> PyLResult<Option<Vec<u8>>> {
            Ok(ChunkFile::read(&acc_path).map_err(DirError::from)?.map(|(_, bytes)| bytes))
        };
        if let Some(bytes) = done()? {
            return Ok(bytes);
        }
        // One writer per part: a second task of the same chunk (a retry, another client) waits
        // for the first and then finds its chunk file.
        std::fs::create_dir_all(out.join("chunks"))?;
        let _lock = DirLock::wait(&out.join("chunks").join(format!(".{start:010}-{end:010}.lock")))?;
        if let Some(bytes) = done()? {
            return Ok(bytes);
        }
        let opts = CampaignOptions { dispersion_scale, error_scale, threads, ..CampaignOptions::default() };
        let mut records = Vec::new();
        let mut acc = SummaryAccumulator::default();
        lander_sim::stream_runs(&cfg, seed, start, end, lander_sim::montecarlo::BLOCK, &opts, &mut |b| {
            b.iter().for_each(|r| acc.push(r));
            records.extend_from_slice(b);
            Ok(())
        })
        .map_err(Error::Campaign)?;
        let part = write_part_entry(&out.join("runs.parquet"), start, &records)?;
        let json = ChunkFile { accumulator: acc, part }.to_bytes()?;
        write_atomically(&acc_path, &json)?;
        Ok(json)
    })?;
    Ok(PyBytes::new(py, &bytes))
}

/// Reduces the accumulators of a distributed campaign's chunks (in run order) into its summary,
/// writes it as ``out/summary.json`` (``"complete": true``, ``"format": "parquet"``) and returns
/// its JSON text. Counts, extremes and failures are exact; means and standard deviations equal
/// a single pass within rounding (lander_sim::SummaryAccumulator::merge).
#[pyfunction]
#[pyo3(signature = (out, chunks, wall_time_s))]
pub fn finish_campaign_dir(
    py: Python<'_>,
    out: PathBuf,
    chunks: Vec<Vec<u8>>,
    wall_time_s: f64,
) -> PyLResult<String> {
    let (manifest, manifest_crc32c) = Manifest::read_checked(&out)?;
    py.detach(|| -> PyLResult<String> {
        let acc = merge(&chunks)?;
        if acc.runs() as u64 != manifest.runs {
            return Err(Error::argument(
                "chunks",
                format!("the chunks hold {} runs, the campaign {}", acc.runs(), manifest.runs),
            ));
        }
        let mut summary = acc.finish(manifest.seed, manifest.dispersion_scale, wall_time_s);
        summary.error_scale = manifest.error_scale;
        summary.format = Some(RunsFormat::Parquet.name().to_string());
        summary_file::write(&out, &summary, manifest_crc32c)?;
        Ok(serde_json::to_string_pretty(&summary).expect("a Summary always serialises") + "\n")
    })
}

/// Merges chunk accumulators (in run order) into one (JSON bytes): what the client of a
/// distributed campaign keeps while the chunks stream in.
#[pyfunction]
pub fn merge_accumulators<'py>(py: Python<'py>, chunks: Vec<Vec<u8>>) -> PyLResult<Bound<'py, PyBytes>> {
    let acc = merge(&chunks)?;
    Ok(PyBytes::new(py, &serde_json::to_vec(&acc).expect("an accumulator always serialises")))
}

fn merge(chunks: &[Vec<u8>]) -> PyLResult<SummaryAccumulator> {
    let mut acc = SummaryAccumulator::default();
    for (i, c) in chunks.iter().enumerate() {
        let part: SummaryAccumulator = serde_json::from_slice(c).map_err(|e| {
            Error::argument(format!("chunks[{i}]"), format!("not a run_chunk_to_dir result: {e}"))
        })?;
        acc.merge(&part);
    }
    Ok(acc)
}

/// Registers the functions of this file.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(prepare_campaign_dir, m)?)?;
    m.add_function(wrap_pyfunction!(run_chunk_to_dir, m)?)?;
    m.add_function(wrap_pyfunction!(finish_campaign_dir, m)?)?;
    m.add_function(wrap_pyfunction!(merge_accumulators, m)?)?;
    m.add_function(wrap_pyfunction!(verify_campaign, m)?)?;
    m.add_function(wrap_pyfunction!(lock_campaign_dir, m)?)?;
    m.add_class::<CampaignDirLock>()?;
    Ok(())
}
