//! Why a campaign directory could not be run, resumed or finished ([`DirError`]), and its exit
//! code's classes (arguments, damage, output).

use std::io;
use std::path::PathBuf;

use crate::campaign::montecarlo::CampaignError;
use crate::campaign::stats::Summary;
use crate::output::integrity::{CheckError, Damage, LockError};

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
        /// What differs ([`crate::output::manifest::Manifest::differences`]).
        differences: Vec<String>,
    },
    /// A new campaign asked for a directory that holds an unfinished or damaged one (which
    /// `--force` replaces).
    #[error("{} holds {what}", .dir.display())]
    Occupied {
        /// The directory.
        dir: PathBuf,
        /// What it holds, and what to do.
        what: String,
    },
    /// The output path is not a directory.
    #[error("{}: not a directory (a campaign directory is written there)", .0.display())]
    NotADirectory(PathBuf),
    /// A file of the directory does not hold what the directory commits (a truncated or changed
    /// runs file, a missing or altered Parquet part, a manifest or checkpoint that does not
    /// parse, a file's checksum that does not match, runs nothing commits): nothing was written.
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
