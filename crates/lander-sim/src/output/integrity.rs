//! The integrity of a campaign directory: what a checkpoint commits of the runs file (its length
//! and CRC-32C, or each Parquet part's), the check of it before a resume or on its own
//! (`montecarlo --verify DIR`), and the lock that lets one campaign at a time write a directory.
//!
//! The promise is that of a database's committed data: every run a checkpoint commits is either
//! intact in the directory or reported damaged (naming the file and what is wrong), never resumed
//! into a corrupt table; bytes past the committed prefix are the block that was in flight when
//! the campaign stopped, and a resume drops them.

use std::fs::{self, File, TryLockError};
use std::io::{self, Read};
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::output::fs::path_error;

/// The name of the lock file of a campaign directory.
pub const LOCK_FILE: &str = ".lock";

/// Bytes read at a time when checksumming a runs file.
const READ_CHUNK: usize = 1 << 20;

/// CRC-32C (Castagnoli) of `bytes` appended to a run of bytes whose CRC is `crc` (0 for none).
pub fn crc32c_append(crc: u32, bytes: &[u8]) -> u32 {
    crc32c::crc32c_append(crc, bytes)
}

/// One file of `runs.parquet/` as its checkpoint commits it.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct PartEntry {
    /// File name inside `runs.parquet/` (`part-<first run>.parquet`).
    pub name: String,
    /// Length, bytes.
    pub len: u64,
    /// CRC-32C of the whole file.
    pub crc32c: u32,
}

/// What a checkpoint commits of the runs file.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct Committed {
    /// Bytes of runs.csv, files of runs.parquet.
    pub len: u64,
    /// CRC-32C of runs.csv's first `len` bytes (`None` for Parquet).
    pub crc32c: Option<u32>,
    /// The parts of runs.parquet, in order (empty for CSV).
    pub parts: Vec<PartEntry>,
}

/// A file of a campaign directory that does not hold what the directory commits.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{}: {what}", .path.display())]
pub struct Damage {
    /// The file.
    pub path: PathBuf,
    /// What is wrong with it.
    pub what: String,
}

impl Damage {
    /// The damage `what` of `path`.
    pub fn new(path: &Path, what: impl Into<String>) -> Self {
        Damage { path: path.to_path_buf(), what: what.into() }
    }
}

/// The error of a check: the directory is damaged, or a file could not be read.
#[derive(Debug, thiserror::Error)]
pub enum CheckError {
    /// A file does not hold what the directory commits.
    #[error(transparent)]
    Damaged(#[from] Damage),
    /// A file could not be read (it names the file).
    #[error("{0}")]
    Io(#[from] io::Error),
}

/// CRC-32C of the first `len` bytes of the file at `path`.
fn crc32c_of_prefix(path: &Path, len: u64) -> io::Result<u32> {
    let mut file = File::open(path).map_err(path_error(path))?.take(len);
    let mut buf = vec![0u8; READ_CHUNK];
    let mut crc = 0;
    loop {
        let n = file.read(&mut buf).map_err(path_error(path))?;
        if n == 0 {
            return Ok(crc);
        }
        crc = crc32c_append(crc, &buf[..n]);
    }
}

/// The length of the file at `path`, `None` when it does not exist.
fn file_len(path: &Path) -> io::Result<Option<u64>> {
    match fs::metadata(path) {
        Ok(m) => Ok(Some(m.len())),
        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(path_error(path)(e)),
    }
}

/// What [`check_csv`] found of a runs.csv that holds its committed prefix.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CsvCheck {
    /// CRC-32C of the committed prefix (what the checkpoint records, or computed where an older
    /// checkpoint recorded none).
    pub crc32c: u32,
    /// Bytes past the committed prefix: the block in flight when the campaign stopped.
    pub beyond: u64,
}

/// Checks that `runs.csv` at `path` holds the committed prefix (its length and, where recorded,
/// its CRC-32C).
pub fn check_csv(path: &Path, committed: &Committed) -> Result<CsvCheck, CheckError> {
    let Some(held) = file_len(path)? else {
        return Err(
            Damage::new(path, format!("missing, its checkpoint commits {} bytes", committed.len)).into()
        );
    };
    if held < committed.len {
        return Err(Damage::new(
            path,
            format!("holds {held} bytes, its checkpoint commits {}", committed.len),
        )
        .into());
    }
    let found = crc32c_of_prefix(path, committed.len)?;
    if let Some(crc) = committed.crc32c
        && found != crc
    {
        return Err(Damage::new(
            path,
            format!(
                "its first {} bytes (the committed runs) have CRC-32C {found:08x}, its checkpoint \
                 recorded {crc:08x}: changed after they were committed",
                committed.len
            ),
        )
        .into());
    }
    Ok(CsvCheck { crc32c: found, beyond: held - committed.len })
}

/// Checks that the directory `runs_dir` (`runs.parquet/`) holds every committed part with its
/// length and CRC-32C.
pub fn check_parts(runs_dir: &Path, committed: &Committed) -> Result<(), CheckError> {
    if committed.parts.len() as u64 != committed.len {
        return Err(Damage::new(
            runs_dir,
            format!("its checkpoint counts {} parts but lists {}", committed.len, committed.parts.len()),
        )
        .into());
    }
    for part in &committed.parts {
        let path = runs_dir.join(&part.name);
        let Some(held) = file_len(&path)? else {
            return Err(Damage::new(&path, "missing, its checkpoint commits it").into());
        };
        if held != part.len {
            return Err(Damage::new(
                &path,
                format!("holds {held} bytes, its checkpoint commits {}", part.len),
            )
            .into());
        }
        let found = crc32c_of_prefix(&path, part.len)?;
        if found != part.crc32c {
            return Err(Damage::new(
                &path,
                format!(
                    "has CRC-32C {found:08x}, its checkpoint recorded {:08x}: changed after it was committed",
                    part.crc32c
                ),
            )
            .into());
        }
    }
    Ok(())
}

/// The exclusive lock of a campaign directory, held while a campaign writes it; the operating
/// system releases it when the process ends, however it ends (`kill -9` included), so no stale
/// lock is ever left behind.
#[derive(Debug)]
pub struct DirLock {
    _file: File,
}

/// Another process holds the lock of the directory.
#[derive(Debug, thiserror::Error)]
pub enum LockError {
    /// The lock is held by another campaign.
    #[error(
        "{} is being written by another campaign (its lock {} is held): wait for it to end, or \
         choose another --out",
        .dir.display(),
        .lock.display()
    )]
    Held {
        /// The campaign directory.
        dir: PathBuf,
        /// Its lock file.
        lock: PathBuf,
    },
    /// The lock file could not be created or locked (it names the file).
    #[error("{0}")]
    Io(#[from] io::Error),
}

fn open_lock_file(lock: &Path) -> io::Result<File> {
    fs::OpenOptions::new().create(true).truncate(false).write(true).open(lock).map_err(path_error(lock))
}

impl DirLock {
    /// Waits for the exclusive lock of the file `lock` (created if needed): what serialises the
    /// writers of one part of a campaign written by several processes.
    pub fn wait(lock: &Path) -> io::Result<DirLock> {
        let file = open_lock_file(lock)?;
        file.lock().map_err(path_error(lock))?;
        Ok(DirLock { _file: file })
    }

    /// Whether a campaign holds the lock of `dir` now (without creating or taking it).
    pub fn is_held(dir: &Path) -> io::Result<bool> {
        let lock = dir.join(LOCK_FILE);
        let file = match File::open(&lock) {
            Ok(f) => f,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(false),
            Err(e) => return Err(path_error(&lock)(e)),
        };
        match file.try_lock_shared() {
            Ok(()) => Ok(false),
            Err(TryLockError::WouldBlock) => Ok(true),
            Err(TryLockError::Error(e)) => Err(path_error(&lock)(e)),
        }
    }

    /// Takes the exclusive lock of `dir` (created if needed) without waiting.
    pub fn acquire(dir: &Path) -> Result<DirLock, LockError> {
        fs::create_dir_all(dir).map_err(path_error(dir))?;
        let lock = dir.join(LOCK_FILE);
        let file = open_lock_file(&lock)?;
        match file.try_lock() {
            Ok(()) => Ok(DirLock { _file: file }),
            Err(TryLockError::WouldBlock) => Err(LockError::Held { dir: dir.to_path_buf(), lock }),
            Err(TryLockError::Error(e)) => Err(path_error(&lock)(e).into()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("lander-sim-integrity-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn crc32c_is_the_castagnoli_check_value() {
        // The check value of CRC-32C (RFC 3720, B.4): "123456789" -> e3069283.
        assert_eq!(crc32c_append(0, b"123456789"), 0xe306_9283);
        assert_eq!(crc32c_append(crc32c_append(0, b"1234"), b"56789"), 0xe306_9283);
    }

    #[test]
    fn a_short_or_changed_csv_is_damage_naming_the_file() {
        let d = tmp("csv");
        let path = d.join("runs.csv");
        fs::write(&path, b"header\nrow 1\nrow 2\n").unwrap();
        let committed =
            Committed { len: 13, crc32c: Some(crc32c_append(0, b"header\nrow 1\n")), parts: vec![] };
        assert_eq!(check_csv(&path, &committed).unwrap().beyond, 6);
        fs::write(&path, b"header\nrow").unwrap();
        let e = check_csv(&path, &committed).unwrap_err().to_string();
        assert!(e.contains("runs.csv: holds 10 bytes, its checkpoint commits 13"), "{e}");
        fs::write(&path, b"header\nrow X\n").unwrap();
        let e = check_csv(&path, &committed).unwrap_err().to_string();
        assert!(e.contains("changed after they were committed"), "{e}");
        fs::remove_file(&path).unwrap();
        assert!(check_csv(&path, &committed).unwrap_err().to_string().contains("missing"));
        fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn a_missing_or_altered_part_is_damage_naming_it() {
        let d = tmp("parts");
        fs::write(d.join("part-0000000000.parquet"), b"PAR1 one").unwrap();
        let entry = PartEntry {
            name: "part-0000000000.parquet".into(),
            len: 8,
            crc32c: crc32c_append(0, b"PAR1 one"),
        };
        let committed = Committed { len: 1, crc32c: None, parts: vec![entry] };
        check_parts(&d, &committed).unwrap();
        fs::write(d.join("part-0000000000.parquet"), b"PAR1 two").unwrap();
        let e = check_parts(&d, &committed).unwrap_err().to_string();
        assert!(e.contains("part-0000000000.parquet: has CRC-32C"), "{e}");
        fs::remove_file(d.join("part-0000000000.parquet")).unwrap();
        let e = check_parts(&d, &committed).unwrap_err().to_string();
        assert!(e.contains("part-0000000000.parquet: missing"), "{e}");
        fs::remove_dir_all(&d).ok();
    }

    #[test]
    fn the_lock_is_exclusive_and_released_on_drop() {
        let d = tmp("lock");
        assert!(!DirLock::is_held(&d).unwrap());
        let held = DirLock::acquire(&d).unwrap();
        assert!(DirLock::is_held(&d).unwrap());
        let e = DirLock::acquire(&d).unwrap_err().to_string();
        assert!(e.contains("is being written by another campaign"), "{e}");
        drop(held);
        assert!(!DirLock::is_held(&d).unwrap());
        DirLock::acquire(&d).unwrap();
        fs::remove_dir_all(&d).ok();
    }
}
