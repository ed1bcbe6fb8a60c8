//! The chunk files of a campaign directory written by a distributed campaign
//! (`pylander.distributed.monte_carlo(..., out=DIR)`): `chunks/<start>-<end>.json`, one per
//! finished chunk, its summary accumulator and what it committed of runs.parquet, sealed with
//! its checksum. They stand for the checkpoint of a directory that `montecarlo` writes.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::campaign::stats::SummaryAccumulator;
use crate::output::fs::path_error;
use crate::output::integrity::{CheckError, PartEntry};
use crate::output::sealed::{Sealed, Unsealed};

/// The directory of the chunk files in a campaign directory.
pub const CHUNKS_DIR: &str = "chunks";

/// A finished chunk's file: its summary accumulator (the fields at the top level, so that it
/// reads as one) and what it committed of runs.parquet.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct ChunkFile {
    /// The accumulator of the chunk's runs.
    #[serde(flatten)]
    pub accumulator: SummaryAccumulator,
    /// The chunk's part of runs.parquet.
    pub part: PartEntry,
}

impl ChunkFile {
    /// The file of the chunk of runs `start..end` in the campaign directory `dir`.
    pub fn path(dir: &Path, start: u64, end: u64) -> PathBuf {
        dir.join(CHUNKS_DIR).join(format!("{start:010}-{end:010}.json"))
    }

    /// The file's bytes (sealed, compact): what a chunk's task returns.
    pub fn to_bytes(&self) -> io::Result<Vec<u8>> {
        Ok(Sealed::of(self)?.to_bytes(false))
    }

    /// Reads the chunk file at `path` (`None` when there is none; damage naming it when its
    /// checksum does not match or it does not parse).
    pub fn read(path: &Path) -> Result<Option<(ChunkFile, Vec<u8>)>, CheckError> {
        let Some(sealed) = Unsealed::read(path, "a chunk file")? else {
            return Ok(None);
        };
        let chunk: ChunkFile = sealed.parse(path, "a chunk file")?;
        let bytes = fs::read(path).map_err(path_error(path))?;
        Ok(Some((chunk, bytes)))
    }
}

/// Every chunk file of the campaign directory `dir`, in file-name (run) order; `None` when the
/// directory has no `chunks/`.
pub fn read_chunks(dir: &Path) -> Result<Option<Vec<ChunkFile>>, CheckError> {
    let chunks = dir.join(CHUNKS_DIR);
    if !chunks.is_dir() {
        return Ok(None);
    }
    let mut files = Vec::new();
    for entry in fs::read_dir(&chunks).map_err(path_error(&chunks))? {
        let file = entry.map_err(path_error(&chunks))?.path();
        let name = file.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if name.ends_with(".json") && !name.starts_with('.') {
            files.push(file);
        }
    }
    files.sort();
    let mut out = Vec::new();
    for file in files {
        if let Some((chunk, _)) = ChunkFile::read(&file)? {
            out.push(chunk);
        }
    }
    Ok(Some(out))
}
