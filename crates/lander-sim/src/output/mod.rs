//! What a campaign writes: the column tables of `runs.csv` and of a history, the report files,
//! resumable campaign directories (and their Parquet parts), and the filesystem helpers.

pub mod campaign_dir;
pub mod checkpoint;
pub mod chunks;
pub mod dir_error;
pub mod fs;
pub mod integrity;
pub mod manifest;
#[cfg(feature = "parquet")]
pub mod parquet_runs;
pub mod report;
pub mod runs_file;
pub mod sealed;
pub mod summary_file;
pub mod table;
pub mod verify;
