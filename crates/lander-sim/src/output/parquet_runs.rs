//! `runs.parquet`: the per-run table as Apache Parquet (feature `parquet`), with the columns of
//! [`RUN_COLUMNS`] (one definition with runs.csv: a column added there appears here), typed:
//! floats as nullable float64 (null where runs.csv has an empty cell), integers int64, flags
//! boolean, text as nullable utf8 (null where runs.csv has an empty cell: a run with no
//! failure). zstd-compressed; floats byte-stream-split encoded (which lets zstd compress their
//! exponent bytes).
//!
//! A campaign directory's `runs.parquet` is a data set directory of one file per block,
//! `part-<first run index, 10 digits>.parquet`, each written whole (temporary file, fsync,
//! rename) before the block is checkpointed: a Parquet file is readable only once its footer is
//! written, so one file per committed block is what keeps the table readable and resumable after
//! a `kill -9`. pyarrow, pandas (`pd.read_parquet(dir)`) and Dask read the directory as one table;
//! the parts' names sort in run order.

use std::fs;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use arrow_array::builder::{BooleanBuilder, Float64Builder, Int64Builder, StringBuilder};
use arrow_array::{ArrayRef, RecordBatch};
use arrow_schema::{DataType, Field, Schema, SchemaRef};
use parquet::arrow::ArrowWriter;
use parquet::basic::{Compression, Encoding, ZstdLevel};
use parquet::file::properties::WriterProperties;
use parquet::schema::types::ColumnPath;

use crate::flight::record::RunRecord;
use crate::output::fs::{path_error, write_atomically};
use crate::output::integrity::{Committed, PartEntry, crc32c_append};
use crate::output::table::{Cell, Column, Kind, RUN_COLUMNS};

/// The Arrow schema of a table's columns.
pub fn schema<R>(columns: &[Column<R>]) -> SchemaRef {
    let fields: Vec<Field> = columns
        .iter()
        .map(|c| {
            let (t, nullable) = match c.kind {
                Kind::Float => (DataType::Float64, true),
                Kind::Int => (DataType::Int64, false),
                Kind::Bool => (DataType::Boolean, false),
                Kind::Text => (DataType::Utf8, true),
            };
            Field::new(c.name, t, nullable)
        })
        .collect();
    Arc::new(Schema::new(fields))
}

/// The rows as one Arrow record batch of `columns`.
pub fn record_batch<R>(columns: &[Column<R>], rows: &[R]) -> io::Result<RecordBatch> {
    let arrays: Vec<ArrayRef> = columns
        .iter()
        .map(|c| -> ArrayRef {
            match c.kind {
                Kind::Float => {
                    let mut b = Float64Builder::with_capacity(rows.len());
                    rows.iter().for_each(|r| match (c.get)(r) {
                        Cell::Float(x) => b.append_option(x),
                        other => unreachable!("a float column gave {other:?}"),
                    });
                    Arc::new(b.finish())
                }
                Kind::Int => {
                    let mut b = Int64Builder::with_capacity(rows.len());
                    rows.iter().for_each(|r| match (c.get)(r) {
                        Cell::Int(x) => b.append_value(x),
                        other => unreachable!("an int column gave {other:?}"),
                    });
                    Arc::new(b.finish())
                }
                Kind::Bool => {
                    let mut b = BooleanBuilder::with_capacity(rows.len());
                    rows.iter().for_each(|r| match (c.get)(r) {
                        Cell::Bool(x) => b.append_value(x),
                        other => unreachable!("a flag column gave {other:?}"),
                    });
                    Arc::new(b.finish())
                }
                Kind::Text => {
                    let mut b = StringBuilder::new();
                    rows.iter().for_each(|r| match (c.get)(r) {
                        Cell::Text(x) if x.is_empty() => b.append_null(),
                        Cell::Text(x) => b.append_value(x),
                        other => unreachable!("a text column gave {other:?}"),
                    });
                    Arc::new(b.finish())
                }
            }
        })
        .collect();
    RecordBatch::try_new(schema(columns), arrays).map_err(io::Error::other)
}

fn properties<R>(columns: &[Column<R>]) -> WriterProperties {
    let mut b = WriterProperties::builder()
        .set_compression(Compression::ZSTD(ZstdLevel::try_new(3).expect("zstd level 3 exists")))
        .set_created_by(format!("lander-sim {}", env!("CARGO_PKG_VERSION")));
    for c in columns.iter().filter(|c| c.kind == Kind::Float) {
        b = b
            .set_column_dictionary_enabled(ColumnPath::from(c.name), false)
            .set_column_encoding(ColumnPath::from(c.name), Encoding::BYTE_STREAM_SPLIT);
    }
    b.build()
}

/// The run records as the bytes of one Parquet file (one row group) of [`RUN_COLUMNS`].
pub fn runs_parquet_bytes(records: &[RunRecord]) -> io::Result<Vec<u8>> {
    let batch = record_batch(RUN_COLUMNS, records)?;
    let mut buf = Vec::new();
    let mut w = ArrowWriter::try_new(&mut buf, batch.schema(), Some(properties(RUN_COLUMNS)))
        .map_err(io::Error::other)?;
    w.write(&batch).map_err(io::Error::other)?;
    w.close().map_err(io::Error::other)?;
    Ok(buf)
}

pub use crate::output::runs_file::part_name;

/// Writes `records` (runs `first..`) as the part `dir/part-<first>.parquet`, atomically.
pub fn write_part(dir: &Path, first: u64, records: &[RunRecord]) -> io::Result<PathBuf> {
    write_part_entry(dir, first, records).map(|entry| dir.join(entry.name))
}

/// [`write_part`], returning what a checkpoint commits of the part (name, length, CRC-32C).
pub fn write_part_entry(dir: &Path, first: u64, records: &[RunRecord]) -> io::Result<PartEntry> {
    fs::create_dir_all(dir).map_err(path_error(dir))?;
    let name = part_name(first);
    let path = dir.join(&name);
    let bytes = runs_parquet_bytes(records).map_err(path_error(&path))?;
    write_atomically(&path, &bytes)?;
    Ok(PartEntry { name, len: bytes.len() as u64, crc32c: crc32c_append(0, &bytes) })
}

/// The part files of a runs.parquet directory, sorted (in run order).
pub fn parts(dir: &Path) -> io::Result<Vec<PathBuf>> {
    let mut out = Vec::new();
    for entry in fs::read_dir(dir).map_err(path_error(dir))? {
        let path = entry.map_err(path_error(dir))?.path();
        let name = path.file_name().and_then(|n| n.to_str()).unwrap_or_default();
        if name.starts_with("part-") && name.ends_with(".parquet") {
            out.push(path);
        }
    }
    out.sort();
    Ok(out)
}

/// The runs.parquet directory of a campaign directory as it grows: one part per block.
pub(crate) struct ParquetRuns {
    dir: PathBuf,
    parts: Vec<PartEntry>,
}

impl ParquetRuns {
    /// Opens `dir/runs.parquet`: afresh (an old one removed), or keeping the verified committed
    /// parts `keep` (every other file, and temporary files, removed).
    pub(crate) fn open(dir: &Path, resume_at: Option<&[PartEntry]>) -> io::Result<Self> {
        let dir = dir.join("runs.parquet");
        match resume_at {
            None => {
                if dir.exists() {
                    fs::remove_dir_all(&dir).map_err(path_error(&dir))?;
                }
                fs::create_dir_all(&dir).map_err(path_error(&dir))?;
                Ok(ParquetRuns { dir, parts: Vec::new() })
            }
            Some(keep) => {
                fs::create_dir_all(&dir).map_err(path_error(&dir))?;
                for entry in fs::read_dir(&dir).map_err(path_error(&dir))? {
                    let path = entry.map_err(path_error(&dir))?.path();
                    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
                    if !keep.iter().any(|p| p.name == name) {
                        fs::remove_file(&path).map_err(path_error(&path))?;
                    }
                }
                Ok(ParquetRuns { dir, parts: keep.to_vec() })
            }
        }
    }
}

impl crate::output::runs_file::RunsWriter for ParquetRuns {
    fn write(&mut self, first: u64, records: &[RunRecord]) -> io::Result<()> {
        self.parts.push(write_part_entry(&self.dir, first, records)?);
        Ok(())
    }

    fn commit(&mut self) -> io::Result<Committed> {
        Ok(Committed { len: self.parts.len() as u64, crc32c: None, parts: self.parts.clone() })
    }
}
