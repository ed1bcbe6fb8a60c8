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
use crate::output::fs::path_error;
pub use crate::output::fs::write_atomically;
use crate::output::integrity::{
    CheckError, Committed, Damage, DirLock, LockError, PartEntry, check_csv, check_parts,
};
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

    /// Reads `dir/manifest.json`; one that does not parse is [`DirError::Damaged`].
    pub fn read(dir: &Path) -> Result<Manifest, DirError> {
        let path = dir.join("manifest.json");
        let text = fs::read_to_string(&path).map_err(path_error(&path))?;
        serde_json::from_str(&text).map_err(|e| Damage::new(&path, format!("not a manifest: {e}")).into())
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
    /// CRC-32C of runs.csv's committed bytes.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub runs_file_crc32c: Option<u32>,
    /// The committed parts of runs.parquet, with their lengths and CRC-32C.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parts: Vec<PartEntry>,
    /// Wall time spent on the campaign so far (the first invocation and every resume), s.
    pub wall_time_s: f64,
    /// The summary accumulator over runs `0..next_run`.
    pub accumulator: SummaryAccumulator,
}

impl Checkpoint {
    /// Reads `dir/checkpoint.json`, `None` when there is none; one that does not parse is
    /// [`DirError::Damaged`].
    pub fn read(dir: &Path) -> Result<Option<Checkpoint>, DirError> {
        let path = dir.join("checkpoint.json");
        match fs::read_to_string(&path) {
            Ok(text) => serde_json::from_str(&text)
                .map(Some)
                .map_err(|e| Damage::new(&path, format!("not a checkpoint: {e}")).into()),
            Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(path_error(&path)(e).into()),
        }
    }

    /// What the checkpoint commits of the runs file.
    pub fn committed(&self) -> Committed {
        Committed { len: self.runs_file_len, crc32c: self.runs_file_crc32c, parts: self.parts.clone() }
    }

    fn at(next_run: u64, committed: Committed, wall_time_s: f64, accumulator: SummaryAccumulator) -> Self {
        Checkpoint {
            next_run,
            runs_file_len: committed.len,
            runs_file_crc32c: committed.crc32c,
            parts: committed.parts,
            wall_time_s,
            accumulator,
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
    /// A file of the directory does not hold what the directory commits (a truncated or changed
    /// runs file, a missing or altered Parquet part, a manifest or checkpoint that does not
    /// parse): nothing was written.
    #[error("damaged campaign directory: {0}")]
    Damaged(#[from] Damage),
    /// Another campaign holds the directory's lock.
    #[error("{0}")]
    Locked(LockError),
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

impl From<CheckError> for DirError {
    fn from(e: CheckError) -> Self {
        match e {
            CheckError::Damaged(d) => DirError::Damaged(d),
            CheckError::Io(e) => DirError::Io(e),
        }
    }
}

impl From<LockError> for DirError {
    fn from(e: LockError) -> Self {
        match e {
            LockError::Io(e) => DirError::Io(e),
            held @ LockError::Held { .. } => DirError::Locked(held),
        }
    }
}

/// What [`verify`] found in a campaign directory that holds everything it commits.
#[derive(Debug, Clone, PartialEq)]
pub struct Verified {
    /// The directory's manifest.
    pub manifest: Manifest,
    /// Runs committed by the checkpoint (0 without one).
    pub committed_runs: u64,
    /// Bytes of runs.csv past the committed prefix (the block in flight when the campaign
    /// stopped; a resume drops them); 0 for Parquet.
    pub uncommitted_bytes: u64,
    /// CRC-32C of runs.csv's committed prefix (`None` for Parquet or without a checkpoint).
    csv_crc32c: Option<u32>,
    checkpoint: Option<Checkpoint>,
}

impl Verified {
    /// Whether every run of the campaign is committed.
    pub fn complete(&self) -> bool {
        self.committed_runs == self.manifest.runs
    }
}

/// Checks a campaign directory without writing anything: the manifest and the checkpoint parse,
/// and the runs file holds every committed run as committed (the length and CRC-32C of
/// runs.csv's committed prefix, or each committed part of runs.parquet).
pub fn verify(dir: &Path) -> Result<Verified, DirError> {
    if !dir.join("manifest.json").exists() {
        return Err(DirError::NothingToResume(dir.to_path_buf()));
    }
    let manifest = Manifest::read(dir)?;
    let checkpoint = Checkpoint::read(dir)?;
    let (mut uncommitted_bytes, mut csv_crc32c) = (0, None);
    if let Some(c) = &checkpoint {
        if c.next_run > manifest.runs {
            return Err(Damage::new(
                &dir.join("checkpoint.json"),
                format!("commits {} runs of a campaign of {}", c.next_run, manifest.runs),
            )
            .into());
        }
        match manifest.format {
            RunsFormat::Csv => {
                let found = check_csv(&dir.join(RunsFormat::Csv.file_name()), &c.committed())?;
                uncommitted_bytes = found.beyond;
                csv_crc32c = Some(found.crc32c);
            }
            RunsFormat::Parquet => check_parts(&dir.join(RunsFormat::Parquet.file_name()), &c.committed())?,
        }
    }
    let committed_runs = checkpoint.as_ref().map_or(0, |c| c.next_run);
    Ok(Verified { manifest, committed_runs, uncommitted_bytes, csv_crc32c, checkpoint })
}

/// Opens the runs writer of `format` in `dir`: afresh, or at what the verified checkpoint
/// commits.
fn open_runs(
    dir: &Path,
    format: RunsFormat,
    resume_at: Option<&Verified>,
) -> Result<Box<dyn RunsWriter>, DirError> {
    match format {
        RunsFormat::Csv => {
            let at = resume_at.and_then(|v| Some((v.checkpoint.as_ref()?.runs_file_len, v.csv_crc32c?)));
            Ok(Box::new(CsvRuns::open(dir, at)?))
        }
        #[cfg(feature = "parquet")]
        RunsFormat::Parquet => {
            let keep = resume_at.and_then(|v| v.checkpoint.as_ref()).map(|c| c.parts.as_slice());
            Ok(Box::new(crate::output::parquet_runs::ParquetRuns::open(dir, keep)?))
        }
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
    // One writer at a time: the lock is taken before anything is written, and held until the
    // campaign returns.
    let _lock = DirLock::acquire(dir)?;
    let verified = match resume {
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
            Some(verify(dir)?)
        }
        Resume::No => {
            for stale in ["checkpoint.json", "manifest.json"] {
                remove_if_present(&dir.join(stale))?;
            }
            asked.write(dir)?;
            None
        }
    };
    let manifest = verified.as_ref().map_or(asked, |v| v.manifest.clone());
    // A finished campaign resumed: nothing to fly, and its summary (with the wall time of the
    // sessions that flew it) stays as written.
    if let Some(c) = verified.as_ref().and_then(|v| v.checkpoint.as_ref())
        && c.next_run == runs
        && let Some(done) = finished_summary(dir, runs)
    {
        return Ok(done);
    }
    let started = Instant::now();
    let (mut acc, next_run, previous_wall, mut writer) =
        match verified.as_ref().and_then(|v| v.checkpoint.clone()) {
            Some(c) => {
                let writer = open_runs(dir, format, verified.as_ref())?;
                (c.accumulator, c.next_run, c.wall_time_s, writer)
            }
            None => {
                let mut writer = open_runs(dir, format, None)?;
                let c = Checkpoint::at(0, writer.commit()?, 0.0, SummaryAccumulator::default());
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
        let committed = writer.commit()?;
        records.iter().for_each(|r| acc.push(r));
        next = first + records.len() as u64;
        let wall = previous_wall + started.elapsed().as_secs_f64();
        Checkpoint::at(next, committed, wall, acc.clone()).write(dir)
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

/// The directory's summary.json when it is a finished campaign's of `runs` runs.
fn finished_summary(dir: &Path, runs: u64) -> Option<Summary> {
    let text = fs::read_to_string(dir.join("summary.json")).ok()?;
    let summary: Summary = serde_json::from_str(&text).ok()?;
    (summary.complete && summary.runs as u64 == runs).then_some(summary)
}

fn remove_if_present(path: &Path) -> io::Result<()> {
    match fs::remove_file(path) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => Err(path_error(path)(e)),
        _ => Ok(()),
    }
}
