//! The runs file of a campaign directory: its formats, and the writer that appends blocks of
//! records and commits them (the CSV writer here; the Parquet one in
//! `crate::output::parquet_runs`, with the `parquet` feature).

use std::fs;
use std::io::{self, BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::flight::record::RunRecord;
use crate::output::fs::{ignore_unsupported_sync, path_error};
use crate::output::integrity::{Committed, crc32c_append};
use crate::output::table::{RUN_COLUMNS, write_csv_header, write_csv_rows};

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

/// The header line of runs.csv.
pub fn csv_header() -> Vec<u8> {
    let mut header = Vec::new();
    write_csv_header(&mut header, RUN_COLUMNS).expect("writing to memory cannot fail");
    header
}

/// The name of the part of a runs.parquet data set whose first run is `first`.
pub fn part_name(first: u64) -> String {
    format!("part-{first:010}.parquet")
}

/// The runs file of a campaign directory as it grows.
pub(crate) trait RunsWriter: Send {
    /// Appends a block of records (runs `first..first + records.len()`).
    fn write(&mut self, first: u64, records: &[RunRecord]) -> io::Result<()>;
    /// Makes every record written durable; what the runs file now commits (its length and
    /// checksums, [`Committed`]).
    fn commit(&mut self) -> io::Result<Committed>;
}

pub(crate) struct CsvRuns {
    path: PathBuf,
    out: BufWriter<fs::File>,
    /// CRC-32C of every byte written.
    crc32c: u32,
}

impl CsvRuns {
    /// Opens `dir/runs.csv`: afresh (the header written), or at a verified committed prefix of
    /// `len` bytes whose CRC-32C is `crc32c` (what lies past it is dropped).
    pub(crate) fn open(dir: &Path, resume_at: Option<(u64, u32)>) -> io::Result<Self> {
        let path = dir.join(RunsFormat::Csv.file_name());
        let e = path_error(&path);
        match resume_at {
            Some((len, crc32c)) => {
                let mut file = fs::OpenOptions::new().write(true).open(&path).map_err(e)?;
                file.set_len(len).map_err(path_error(&path))?;
                file.seek(SeekFrom::Start(len)).map_err(path_error(&path))?;
                Ok(CsvRuns { out: BufWriter::new(file), path, crc32c })
            }
            None => {
                let file = fs::File::create(&path).map_err(e)?;
                let mut csv = CsvRuns { out: BufWriter::new(file), path, crc32c: 0 };
                csv.append(&csv_header())?;
                Ok(csv)
            }
        }
    }

    /// Writes `bytes` and adds them to the checksum.
    fn append(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.crc32c = crc32c_append(self.crc32c, bytes);
        self.out.write_all(bytes).map_err(path_error(&self.path))
    }
}

impl RunsWriter for CsvRuns {
    fn write(&mut self, _first: u64, records: &[RunRecord]) -> io::Result<()> {
        let mut rows = Vec::new();
        write_csv_rows(&mut rows, RUN_COLUMNS, records)?;
        self.append(&rows)
    }

    fn commit(&mut self) -> io::Result<Committed> {
        self.out.flush().map_err(path_error(&self.path))?;
        let file = self.out.get_mut();
        file.sync_data().or_else(ignore_unsupported_sync).map_err(path_error(&self.path))?;
        let len = file.stream_position().map_err(path_error(&self.path))?;
        Ok(Committed { len, crc32c: Some(self.crc32c), parts: Vec::new() })
    }
}
