//! A campaign written into a directory as it streams, crash-safe and resumable (what
//! `montecarlo --out DIR [--resume] [--force] [--format csv|parquet]` runs).
//!
//! The directory holds one campaign:
//! - `manifest.json` ([`Manifest`]): what determines the campaign (configuration, seed, run
//!   count, dispersion scale, runs format, block size, columns, version), written first.
//! - the runs file: `runs.csv`, or `runs.parquet/`, a Parquet data set of one file per block
//!   (`part-<first run, 10 digits>.parquet`, read as one table by pyarrow, pandas or Dask).
//! - `checkpoint.json` ([`Checkpoint`]): after every block, the next run index, the committed
//!   length of the runs file (bytes of runs.csv, files of runs.parquet) and the summary
//!   accumulator (every f64 as its bit pattern), replaced atomically (write, fsync, rename,
//!   fsync of the directory) only after the runs file is synced.
//! - `summary.json`: at the end, or on an interruption with `"complete": false`; removed while
//!   a campaign flies, so that it is always the summary of the committed runs.
//!
//! The manifest, the checkpoint and the summary carry their checksums, the checkpoint and the
//! summary that of the manifest ([`crate::output::sealed`]); [`verify`] checks every file.
//!
//! A campaign is a pure function of the manifest: resuming ([`Resume::Yes`]) truncates the runs
//! file to its checkpointed length and flies from the checkpoint's next run, so a campaign
//! killed at any moment (`kill -9` included) and resumed has the same runs file, byte for byte,
//! and the same summary (but for `wall_time_s` and `runs_per_s`) as an uninterrupted one. At most
//! the block in flight is lost. A new campaign ([`Resume::No`]) removes every file of the
//! directory's campaign first; it replaces an unfinished or damaged one only when asked to
//! ([`DirOptions::replace`], `--force`).

use std::fs;
use std::io;
use std::path::Path;
use std::time::Instant;

use crate::campaign::montecarlo::{BLOCK, CampaignError, CampaignOptions, MAX_RUNS, stream_runs};
use crate::campaign::stats::{Summary, SummaryAccumulator};
use crate::config::Config;
use crate::output::checkpoint::CHECKPOINT_FILE;
pub use crate::output::checkpoint::Checkpoint;
use crate::output::chunks::CHUNKS_DIR;
pub use crate::output::dir_error::DirError;
use crate::output::fs::path_error;
pub use crate::output::fs::write_atomically;
use crate::output::integrity::DirLock;
use crate::output::manifest::MANIFEST_FILE;
pub use crate::output::manifest::{MANIFEST_VERSION, Manifest};
pub use crate::output::runs_file::RunsFormat;
use crate::output::runs_file::{CsvRuns, RunsWriter};
use crate::output::summary_file::{self, SUMMARY_FILE};
use crate::output::verify::{Scope, check};
pub use crate::output::verify::{Verified, verify};

/// Whether to continue the campaign already in the directory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resume {
    /// Start afresh: every file of the directory's earlier campaign is removed (a finished one;
    /// an unfinished or damaged one only with [`DirOptions::replace`]).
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
    /// A new campaign replaces an unfinished or damaged one in the directory (`--force`);
    /// without it that is [`DirError::Occupied`].
    pub replace: bool,
}

impl Default for DirOptions {
    /// A new CSV campaign in blocks of [`BLOCK`] runs.
    fn default() -> Self {
        DirOptions { format: RunsFormat::Csv, resume: Resume::No, block_runs: BLOCK, replace: false }
    }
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
    let DirOptions { format, resume, block_runs, replace } = *dir_opts;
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
    if dir.exists() && !dir.is_dir() {
        return Err(DirError::NotADirectory(dir.to_path_buf()));
    }
    let asked = Manifest {
        error_scale: opts.error_scale,
        ..Manifest::with_blocks(cfg, seed, runs, opts.dispersion_scale, format, block_runs)
    };
    // One writer at a time: the lock is taken before anything is written, and held until the
    // campaign returns.
    let _lock = DirLock::acquire(dir)?;
    let (verified, manifest_crc32c) = match resume {
        Resume::Yes => {
            if !dir.join(MANIFEST_FILE).exists() {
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
            let v = check(dir, Scope::Idle)?;
            let crc = v.manifest_crc32c;
            (Some(v), crc)
        }
        Resume::No => {
            if !replace {
                refuse_unfinished(dir)?;
            }
            clear(dir)?;
            (None, asked.write(dir)?)
        }
    };
    let manifest = verified.as_ref().map_or(asked, |v| v.manifest.clone());
    let started = Instant::now();
    let finish = |acc: SummaryAccumulator, wall: f64, complete: bool| {
        let mut s = acc.finish(seed, opts.dispersion_scale, wall);
        s.error_scale = opts.error_scale;
        s.complete = complete;
        s.format = Some(format.name().to_string());
        s
    };
    // A finished campaign resumed: nothing to fly; its summary (with the wall time of the
    // sessions that flew it) stays as written, or is written from the checkpoint when a crash
    // came before it.
    if let Some(v) = &verified
        && let Some(c) = &v.checkpoint
        && c.next_run == runs
    {
        if let Some(done) = &v.summary {
            return Ok(done.clone());
        }
        let summary = finish(c.accumulator.clone(), c.wall_time_s, true);
        summary_file::write(dir, &summary, manifest_crc32c)?;
        return Ok(summary);
    }
    // While runs fly, the directory has no summary: one left there would be of fewer runs.
    remove_if_present(&dir.join(SUMMARY_FILE))?;
    let (mut acc, next_run, previous_wall, mut writer) =
        match verified.as_ref().and_then(|v| v.checkpoint.clone()) {
            Some(c) => {
                let writer = open_runs(dir, format, verified.as_ref())?;
                (c.accumulator, c.next_run, c.wall_time_s, writer)
            }
            None => {
                let mut writer = open_runs(dir, format, None)?;
                let c =
                    Checkpoint::at(manifest_crc32c, 0, writer.commit()?, 0.0, SummaryAccumulator::default());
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
        Checkpoint::at(manifest_crc32c, next, committed, wall, acc.clone()).write(dir)
    });
    let wall = previous_wall + started.elapsed().as_secs_f64();
    match result {
        Ok(()) => {
            let summary = finish(acc, wall, true);
            summary_file::write(dir, &summary, manifest_crc32c)?;
            Ok(summary)
        }
        Err(CampaignError::Cancelled { .. }) => {
            let summary = finish(acc, wall, false);
            summary_file::write(dir, &summary, manifest_crc32c)?;
            Err(DirError::Interrupted { done: next, runs, summary: Box::new(summary) })
        }
        Err(e) => Err(e.into()),
    }
}

/// [`DirError::Occupied`] when `dir` holds a campaign that is not finished (or is damaged): a
/// new campaign would lose runs that `--resume` continues.
fn refuse_unfinished(dir: &Path) -> Result<(), DirError> {
    let occupied = |what: String| Err(DirError::Occupied { dir: dir.to_path_buf(), what });
    match check(dir, Scope::Commits) {
        Ok(v) if v.complete() => Ok(()),
        Ok(v) => occupied(format!(
            "an unfinished campaign ({} of {} runs committed, seed {}): continue it with --resume, \
             or replace it with --force",
            v.committed_runs, v.manifest.runs, v.manifest.seed
        )),
        Err(DirError::NothingToResume(_)) => Ok(()),
        Err(DirError::Damaged(d)) => occupied(format!("a damaged campaign ({d}): replace it with --force")),
        Err(e) => Err(e),
    }
}

/// Removes every file of a campaign from `dir`: its summary first (so that no summary outlives
/// its campaign), then its manifest, checkpoint, runs files of both formats and chunk files.
fn clear(dir: &Path) -> Result<(), DirError> {
    for file in [SUMMARY_FILE, MANIFEST_FILE, CHECKPOINT_FILE, RunsFormat::Csv.file_name()] {
        remove_if_present(&dir.join(file))?;
    }
    for sub in [RunsFormat::Parquet.file_name(), CHUNKS_DIR] {
        let path = dir.join(sub);
        match fs::remove_dir_all(&path) {
            Err(e) if e.kind() != io::ErrorKind::NotFound => return Err(path_error(&path)(e).into()),
            _ => {}
        }
    }
    Ok(())
}

fn remove_if_present(path: &Path) -> io::Result<()> {
    match fs::remove_file(path) {
        Err(e) if e.kind() != io::ErrorKind::NotFound => Err(path_error(path)(e)),
        _ => Ok(()),
    }
}
