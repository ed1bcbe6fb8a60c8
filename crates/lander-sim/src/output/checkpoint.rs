//! `checkpoint.json`: how far a campaign directory's campaign has committed, sealed with its
//! checksum and bound to its manifest's.

use std::io;
use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::campaign::stats::SummaryAccumulator;
use crate::output::dir_error::DirError;
use crate::output::fs::write_atomically;
use crate::output::integrity::{Committed, PartEntry};
use crate::output::sealed::{Sealed, Unsealed};

/// The checkpoint's file name.
pub const CHECKPOINT_FILE: &str = "checkpoint.json";

/// `checkpoint.json`: how far the campaign has committed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Checkpoint {
    /// The checksum of the manifest.json whose campaign this is.
    pub manifest_crc32c: u32,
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
    /// Reads `dir/checkpoint.json`, `None` when there is none; one without its checksum, with
    /// another, or that does not parse is [`DirError::Damaged`] naming it.
    pub fn read(dir: &Path) -> Result<Option<Checkpoint>, DirError> {
        let path = dir.join(CHECKPOINT_FILE);
        match Unsealed::read(&path, "a checkpoint")? {
            Some(sealed) => Ok(Some(sealed.parse(&path, "a checkpoint")?)),
            None => Ok(None),
        }
    }

    /// What the checkpoint commits of the runs file.
    pub fn committed(&self) -> Committed {
        Committed { len: self.runs_file_len, crc32c: self.runs_file_crc32c, parts: self.parts.clone() }
    }

    /// The checkpoint of the manifest `manifest_crc32c` at `next_run`.
    pub(crate) fn at(
        manifest_crc32c: u32,
        next_run: u64,
        committed: Committed,
        wall_time_s: f64,
        accumulator: SummaryAccumulator,
    ) -> Self {
        Checkpoint {
            manifest_crc32c,
            next_run,
            runs_file_len: committed.len,
            runs_file_crc32c: committed.crc32c,
            parts: committed.parts,
            wall_time_s,
            accumulator,
        }
    }

    /// Replaces `dir/checkpoint.json` atomically.
    pub(crate) fn write(&self, dir: &Path) -> io::Result<()> {
        write_atomically(&dir.join(CHECKPOINT_FILE), &Sealed::of(self)?.to_bytes(false))
    }
}
