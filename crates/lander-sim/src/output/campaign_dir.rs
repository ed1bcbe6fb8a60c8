//! A campaign written into a directory as it streams, crash-safe and resumable (what
//! `montecarlo --out DIR [--resume] [--format csv|parquet]` runs).
//!
//! The directory holds:
//! - `manifest.json` ([`Manifest`]): what determines the campaign (configuration, seed, run
//!   count, dispersion scale, runs format, block size, columns, version), written first.
//! - the runs file: `runs.csv`, or `runs.parquet/`, a Parquet data set of one file per block
//!   (`part-<first run, 10 digits>.parquet`, read as one table by pyarrow, pandas or Dask).
//! - `checkpoint.json` ([`Checkpoint`]): after every block, the next run index, the committed
//!   length of the runs file (bytes of runs.csv, files of runs.parquet) and the summary
//!   accumulator (every f64 as its bit pattern), replaced atomically (write, fsync, rename,
//!   fsync of the directory) only after the runs file is synced.
//! - `summary.json`: at the end, or on an interruption with `"complete": false`.
//!
//! A campaign is a pure function of the manifest: resuming ([`Resume::Yes`]) truncates the runs
//! file to its checkpointed length and flies from the checkpoint's next run, so a campaign
//! killed at any moment (`kill -9` included) and resumed has the same runs file, byte for byte,
//! and the same summary (but for `wall_time_s` and `runs_per_s`) as an uninterrupted one. At most
//! the block in flight is lost.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::campaign::montecarlo::{BLOCK, CampaignError, CampaignOptions, MAX_RUNS, stream_runs};
use crate::campaign::stats::{Summary, SummaryAccumulator};
use crate::config::Config;
use crate::output::fs::{path_error, write_atomically};
use crate::output::report::write_summary;
pub use crate::output::runs_file::RunsFormat;
use crate::output::runs_file::{CsvRuns, RunsWriter};
use crate::output::table::RUN_COLUMNS;

/// The version of the directory layout (`manifest_version`).
pub const MANIFEST_VERSION: u32 = 1;

fn unit_scale() -> f64 {
    1.0
}

/// `manifest.json`: everything a campaign directory's runs are a function of.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// [`MANIFEST_VERSION`].
    pub manifest_version: u32,
    /// The lander-sim version that wrote the directory.
    pub lander_sim_version: String,
    /// Campaign seed.
    pub seed: u64,
    /// Number of runs.
    pub runs: u64,
    /// Dispersion scale factor.
    pub dispersion_scale: f64,
    /// Error-model scale factor (model §11; 1: the configured errors).
    #[serde(default = "unit_scale")]
    pub error_scale: f64,
    /// Runs file format.
    pub format: RunsFormat,
    /// Runs per block (per checkpoint, and per file of runs.parquet).
    pub block_runs: u64,
    /// The runs file's columns (`RUN_COLUMNS`).
    pub columns: Vec<String>,
    /// The configuration (its serde form, as `Config::to_json`).
    pub config: serde_json::Value,
}

impl Manifest {
    /// The manifest of a new campaign, in blocks of [`BLOCK`] runs.
    pub fn new(cfg: &Config, seed: u64, runs: u64, dispersion_scale: f64, format: RunsFormat) -> Self {
        Self::with_blocks(cfg, seed, runs, dispersion_scale, format, BLOCK)
    }

    /// The manifest of a new campaign in blocks of `block_runs` runs (a distributed campaign's
    /// chunks).
    pub fn with_blocks(
        cfg: &Config,
        seed: u64,
        runs: u64,
        dispersion_scale: f64,
        format: RunsFormat,
        block_runs: u64,
    ) -> Self {
        Manifest {
            manifest_version: MANIFEST_VERSION,
            lander_sim_version: env!("CARGO_PKG_VERSION").to_string(),
            seed,
            runs,
            dispersion_scale,
            error_scale: 1.0,
            format,
            block_runs,
            columns: RUN_COLUMNS.iter().map(|c| c.name.to_string()).collect(),
            config: config_value(cfg),
        }
    }

    /// What differs between this manifest (the directory's) and `other` (the campaign asked
    /// for), one "what: DIR's value vs asked value" line each; empty when they agree. The block
    /// size is the directory's and not compared.
    pub fn differences(&self, other: &Manifest) -> Vec<String> {
        let mut out = Vec::new();
        let mut cmp = |what: &str, a: String, b: String| {
            if a != b {
                out.push(format!("{what}: {a} in the directory, {b} asked"));
            }
        };
        cmp("manifest_version", self.manifest_version.to_string(), other.manifest_version.to_string());
        cmp("lander_sim_version", self.lander_sim_version.clone(), other.lander_sim_version.clone());
        cmp("seed", self.seed.to_string(), other.seed.to_string());
        cmp("runs", self.runs.to_string(), other.runs.to_string());
        cmp(
            "dispersion_scale",
            format!("{:?}", self.dispersion_scale),
            format!("{:?}", other.dispersion_scale),
        );
        cmp("error_scale", format!("{:?}", self.error_scale), format!("{:?}", other.error_scale));
        cmp("format", self.format.name().into(), other.format.name().into());
        cmp("columns", self.columns.join(","), other.columns.join(","));
        let mut paths = Vec::new();
        json_differences("config", &self.config, &other.config, &mut paths);
        out.extend(paths.into_iter().map(|(p, a, b)| format!("{p}: {a} in the directory, {b} asked")));
        out
    }

    /// Writes `dir/manifest.json` atomically (and `dir`).
    pub fn write(&self, dir: &Path) -> io::Result<()> {
        fs::create_dir_all(dir).map_err(path_error(dir))?;
        let json = serde_json::to_string_pretty(self).map_err(io::Error::other)? + "\n";
        write_atomically(&dir.join("manifest.json"), json.as_bytes())
    }

    /// Reads `dir/manifest.json`.
    pub fn read(dir: &Path) -> io::Result<Manifest> {
        let path = dir.join("manifest.json");
        let text = fs::read_to_string(&path).map_err(path_error(&path))?;
        serde_json::from_str(&text)
            .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, format!("{}: {e}", path.display())))
    }
}

/// The configuration's serde form, as parsed back from its JSON text (so that it compares equal
/// to a manifest read from disk).
fn config_value(cfg: &Config) -> serde_json::Value {
    let text = serde_json::to_string(cfg).expect("a Config always serialises");
    serde_json::from_str(&text).expect("JSON text parses")
}

fn json_differences(
    path: &str,
    a: &serde_json::Value,
    b: &serde_json::Value,
    out: &mut Vec<(String, String, String)>,
) {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let p = format!("{path}.{k}");
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => json_differences(&p, u, v, out),
                    (u, v) => out.push((p, show(u), show(v))),
                }
            }
        }
        _ if a != b => out.push((path.to_string(), a.to_string(), b.to_string())),
        _ => {}
    }
}

fn show(v: Option<&serde_json::Value>) -> String {
    v.map_or_else(|| "absent".to_string(), ToString::to_string)
}

/// `checkpoint.json`: how far the campaign has committed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The first run not yet in the runs file.
    pub next_run: u64,
    /// The committed length of the runs file: bytes of runs.csv, files of runs.parquet.
    pub runs_file_len: u64,
    /// Wall time spent on the campaign so far (over every session), s.
    pub wall_time_s: f64,
    /// The summary accumulator over runs `0..next_run`.
    pub accumulator: SummaryAccumulator,
}

impl Checkpoint {
    /// Reads `dir/checkpoint.json`, `None` when there is none.
    pub fn read(dir: &Path) -> io::Result<Option<Checkpoint>> {
        let path = dir.join("checkpoint.json");
        match fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text)
                .map(Some)
                .map_err(|e| io::Error::new(io::ErrorKind::InvalidData, format!("{}: {e}", path.display()))),
            Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(path_error(&path)(e)),
        }
    }

    fn write(&self, dir: &Path) -> io::Result<()> {
        let json = serde_json::to_vec(self).map_err(io::Error::other)?;
        write_atomically(&dir.join("checkpoint.json"), &json)
    }
}

/// Whether to continue the campaign already in the directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resume {
    /// Start afresh (an earlier campaign's files in the directory are replaced).
    No,
    /// Continue the directory's campaign from its checkpoint (its manifest must match).
    Yes,
}

/// How a campaign directory is written.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct DirOptions {
    /// The runs file's format.
    pub format: RunsFormat,
    /// Start afresh or continue the directory's campaign.
    pub resume: Resume,
    /// Runs per checkpoint (and per file of runs.parquet) of a new campaign, at least 1; the runs
    /// and the summary do not depend on it. It is recorded in the manifest, so a resumed campaign
    /// keeps the blocks it was started with.
    pub block_runs: u64,
}

impl Default for DirOptions {
    /// A new CSV campaign in blocks of [`BLOCK`] runs.
    fn default() -> Self {
        DirOptions { format: RunsFormat::Csv, resume: Resume::No, block_runs: BLOCK }
    }
}

/// A campaign directory that could not be run, resumed or finished.
#[derive(Debug, thiserror::Error)]
pub enum DirError {
    /// The campaign could not run (bad arguments: exit 2), or its output failed (exit 1).
    #[error(transparent)]
    Campaign(#[from] CampaignError),
    /// `--resume` in a directory without a campaign.
    #[error("cannot resume: {0} holds no campaign (no manifest.json)")]
    NothingToResume(PathBuf),
    /// `--resume` asked for another campaign than the directory's.
    #[error("cannot resume the campaign in {}: {}", .dir.display(), .differences.join("; "))]
    Mismatch {
        /// The directory.
        dir: PathBuf,
        /// What differs ([`Manifest::differences`]).
        differences: Vec<String>,
    },
    /// The format is not in this build.
    #[error(
        "--format parquet is not in this build: build montecarlo with the `parquet` feature \
         (cargo run --release --features parquet --bin montecarlo)"
    )]
    FormatUnavailable,
    /// A file of the directory could not be read or written (it names the file).
    #[error("{0}")]
    Io(#[from] io::Error),
    /// Stopped (SIGINT, SIGTERM): the finished runs are written, with `summary.json` marked
    /// `"complete": false`.
    #[error("campaign interrupted after {done} of {runs} runs")]
    Interrupted {
        /// Runs in the runs file.
        done: u64,
        /// Runs of the campaign.
        runs: u64,
        /// The partial summary (also in summary.json).
        summary: Box<Summary>,
    },
}

/// Opens the runs writer of `format` in `dir` (afresh, or at the checkpointed length).
fn open_runs(
    dir: &Path,
    format: RunsFormat,
    resume_at: Option<u64>,
) -> Result<Box<dyn RunsWriter>, DirError> {
    match format {
        RunsFormat::Csv => Ok(Box::new(CsvRuns::open(dir, resume_at)?)),
        #[cfg(feature = "parquet")]
        RunsFormat::Parquet => Ok(Box::new(crate::output::parquet_runs::ParquetRuns::open(dir, resume_at)?)),
        #[cfg(not(feature = "parquet"))]
        RunsFormat::Parquet => Err(DirError::FormatUnavailable),
    }
}

/// Runs (or resumes) the campaign (config, seed, runs, `opts.dispersion_scale`) into `dir` in
/// `format` (see the module documentation), and returns its summary (also in summary.json).
/// `opts.cancel` stops it with [`DirError::Interrupted`] after the finished runs are committed.
pub fn run_in_dir(
    cfg: &Config,
    seed: u64,
    runs: u64,
    opts: &CampaignOptions<'_>,
    dir: &Path,
    dir_opts: &DirOptions,
) -> Result<Summary, DirError> {
    let DirOptions { format, resume, block_runs } = *dir_opts;
    if block_runs == 0 {
        return Err(CampaignError::Config(crate::ConfigError::Argument {
            name: "block_runs",
            value: block_runs.to_string(),
            bound: "must be >= 1".into(),
        })
        .into());
    }
    if !format.available() && resume == Resume::No {
        return Err(DirError::FormatUnavailable);
    }
    if !(1..=MAX_RUNS).contains(&runs) {
        return Err(CampaignError::Config(crate::ConfigError::Argument {
            name: "runs",
            value: runs.to_string(),
            bound: format!("must be in [1, {MAX_RUNS}]").into(),
        })
        .into());
    }
    cfg.validate_scaled(opts.error_scale).map_err(CampaignError::Config)?;
    let asked = Manifest {
        error_scale: opts.error_scale,
        ..Manifest::with_blocks(cfg, seed, runs, opts.dispersion_scale, format, block_runs)
    };
    let (manifest, checkpoint) = match resume {
        Resume::Yes => {
            if !dir.join("manifest.json").exists() {
                return Err(DirError::NothingToResume(dir.to_path_buf()));
            }
            let manifest = Manifest::read(dir)?;
            let differences = manifest.differences(&asked);
            if !differences.is_empty() {
                return Err(DirError::Mismatch { dir: dir.to_path_buf(), differences });
            }
            if !format.available() {
                return Err(DirError::FormatUnavailable);
            }
            (manifest, Checkpoint::read(dir)?)
        }
        Resume::No => {
            fs::create_dir_all(dir).map_err(path_error(dir))?;
            for stale in ["checkpoint.json", "manifest.json"] {
                remove_if_present(&dir.join(stale))?;
            }
            asked.write(dir)?;
            (asked, None)
        }
    };
    let started = Instant::now();
    let (mut acc, next_run, previous_wall, mut writer) = match checkpoint {
        Some(c) => {
            let writer = open_runs(dir, format, Some(c.runs_file_len))?;
            (c.accumulator, c.next_run, c.wall_time_s, writer)
        }
        None => {
            let mut writer = open_runs(dir, format, None)?;
            let len = writer.commit()?;
            let c = Checkpoint {
                next_run: 0,
                runs_file_len: len,
                wall_time_s: 0.0,
                accumulator: SummaryAccumulator::default(),
            };
            c.write(dir)?;
            (c.accumulator, 0, 0.0, writer)
        }
    };
    let mut next = next_run;
    let block = manifest.block_runs;
    let result = stream_runs(cfg, seed, next_run, runs, block, opts, &mut |records| {
        let first = next;
        // runs.parquet holds one file per whole block: the finished prefix of an interrupted
        // block is dropped (flown again on resume), so that the parts are the same files.
        if format == RunsFormat::Parquet && (records.len() as u64) < block.min(runs - first) {
            return Ok(());
        }
        writer.write(first, records)?;
        let len = writer.commit()?;
        records.iter().for_each(|r| acc.push(r));
        next = first + records.len() as u64;
        let c = Checkpoint {
            next_run: next,
            runs_file_len: len,
            wall_time_s: previous_wall + started.elapsed().as_secs_f64(),
            accumulator: acc.clone(),
        };
        c.write(dir)
    });
    let wall = previous_wall + started.elapsed().as_secs_f64();
    let finish = |acc: SummaryAccumulator, complete: bool| {
        let mut s = acc.finish(seed, opts.dispersion_scale, wall);
        s.error_scale = opts.error_scale;
        s.complete = complete;
        s.format = Some(format.name().to_string());
        s
    };
    match result {
        Ok(()) => {
            let summary = finish(acc, true);
            write_summary(dir, &summary)?;
            Ok(summary)
        }
        Err(CampaignError::Cancelled { .. }) => {
            let summary = finish(acc, false);
            write_summary(dir, &summary)?;
            Err(DirError::Interrupted { done: next, runs, summary: Box::new(summary) })
        }
        Err(e) => Err(e.into()),
    }
}

fn remove_if_present(path: &Path) -> io::Result<()> {
    match fs::remove_file(path) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => Err(path_error(path)(e)),
        _ => Ok(()),
    }
}
