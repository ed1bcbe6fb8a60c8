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
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use crate::config::Config;
use crate::montecarlo::{BLOCK, CampaignError, CampaignOptions, MAX_RUNS, stream_runs};
use crate::report::{path_error, write_summary};
use crate::sim::RunRecord;
use crate::stats::{Summary, SummaryAccumulator};
use crate::table::{RUN_COLUMNS, write_csv_header, write_csv_rows};

/// The version of the directory layout (`manifest_version`).
pub const MANIFEST_VERSION: u32 = 1;

/// The environment variable that sets the block size of a new campaign directory (runs per
/// checkpoint, and per file of runs.parquet), for tests that interrupt small campaigns. The
/// runs and the summary do not depend on it; it is recorded in the manifest, so a resumed
/// campaign keeps its blocks.
pub const BLOCK_ENV: &str = "LANDER_SIM_BLOCK_RUNS";

/// The format of the runs file.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RunsFormat {
    /// `runs.csv`.
    Csv,
    /// `runs.parquet/` (needs the `parquet` feature).
    Parquet,
}

impl RunsFormat {
    /// `"csv"` or `"parquet"`.
    pub fn name(self) -> &'static str {
        match self {
            RunsFormat::Csv => "csv",
            RunsFormat::Parquet => "parquet",
        }
    }

    /// The runs file's name in the directory.
    pub fn file_name(self) -> &'static str {
        match self {
            RunsFormat::Csv => "runs.csv",
            RunsFormat::Parquet => "runs.parquet",
        }
    }

    /// Whether this build can write the format.
    pub fn available(self) -> bool {
        match self {
            RunsFormat::Csv => true,
            RunsFormat::Parquet => cfg!(feature = "parquet"),
        }
    }
}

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
    /// The manifest of a new campaign, in blocks of [`BLOCK`] runs (or `$LANDER_SIM_BLOCK_RUNS`).
    pub fn new(cfg: &Config, seed: u64, runs: u64, dispersion_scale: f64, format: RunsFormat) -> Self {
        let block_runs = std::env::var(BLOCK_ENV)
            .ok()
            .and_then(|v| v.parse::<u64>().ok())
            .filter(|b| *b >= 1)
            .unwrap_or(BLOCK);
        Self::with_blocks(cfg, seed, runs, dispersion_scale, format, block_runs)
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

/// Writes `path` so that it holds either its old content or `bytes`, whatever the moment of a
/// crash: a temporary file beside it (`.NAME.tmp`: hidden, so that readers of a Parquet data
/// set directory skip it), fsync, rename over it, fsync of the directory.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    {
        let mut f = fs::File::create(&tmp).map_err(path_error(&tmp))?;
        f.write_all(bytes).map_err(path_error(&tmp))?;
        f.sync_all().map_err(path_error(&tmp))?;
    }
    fs::rename(&tmp, path).map_err(path_error(path))?;
    sync_dir(path.parent().unwrap_or(Path::new(".")))
}

fn sync_dir(dir: &Path) -> io::Result<()> {
    match fs::File::open(dir) {
        Ok(d) => d.sync_all().or(Ok(())),
        Err(e) => Err(path_error(dir)(e)),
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

/// The runs file of a campaign directory as it grows.
pub(crate) trait RunsWriter: Send {
    /// Appends a block of records (runs `first..first + records.len()`).
    fn write(&mut self, first: u64, records: &[RunRecord]) -> io::Result<()>;
    /// Makes every record written durable; the runs file's committed length.
    fn commit(&mut self) -> io::Result<u64>;
}

struct CsvRuns {
    path: PathBuf,
    out: BufWriter<fs::File>,
}

impl CsvRuns {
    fn open(dir: &Path, resume_at: Option<u64>) -> io::Result<Self> {
        let path = dir.join(RunsFormat::Csv.file_name());
        let e = path_error(&path);
        match resume_at {
            Some(len) => {
                let mut file = fs::OpenOptions::new().write(true).open(&path).map_err(e)?;
                file.set_len(len).map_err(path_error(&path))?;
                file.seek(SeekFrom::Start(len)).map_err(path_error(&path))?;
                Ok(CsvRuns { out: BufWriter::new(file), path })
            }
            None => {
                let file = fs::File::create(&path).map_err(e)?;
                let mut csv = CsvRuns { out: BufWriter::new(file), path };
                write_csv_header(&mut csv.out, RUN_COLUMNS).map_err(path_error(&csv.path))?;
                Ok(csv)
            }
        }
    }
}

impl RunsWriter for CsvRuns {
    fn write(&mut self, _first: u64, records: &[RunRecord]) -> io::Result<()> {
        write_csv_rows(&mut self.out, RUN_COLUMNS, records).map_err(path_error(&self.path))
    }

    fn commit(&mut self) -> io::Result<u64> {
        self.out.flush().map_err(path_error(&self.path))?;
        let file = self.out.get_mut();
        file.sync_data().or_else(crate::report::ignore_unsupported_sync).map_err(path_error(&self.path))?;
        file.stream_position().map_err(path_error(&self.path))
    }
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
        RunsFormat::Parquet => Ok(Box::new(crate::parquet_runs::ParquetRuns::open(dir, resume_at)?)),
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
    format: RunsFormat,
    resume: Resume,
) -> Result<Summary, DirError> {
    if !format.available() && resume == Resume::No {
        return Err(DirError::FormatUnavailable);
    }
    if !(1..=MAX_RUNS).contains(&runs) {
        return Err(CampaignError::Config(crate::ConfigError::Argument {
            name: "runs",
            value: runs.to_string(),
            bound: "must be in [1, 1000000000]",
        })
        .into());
    }
    cfg.validate_scaled(opts.error_scale).map_err(CampaignError::Config)?;
    let asked = Manifest {
        error_scale: opts.error_scale,
        ..Manifest::new(cfg, seed, runs, opts.dispersion_scale, format)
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
