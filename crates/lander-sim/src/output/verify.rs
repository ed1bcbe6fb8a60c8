//! The check of a whole campaign directory (`montecarlo --verify DIR`, before every `--resume`,
//! and `pylander.read_campaign`): each of its files holds what the directory commits, and
//! nothing else is there.
//!
//! - `manifest.json`, `checkpoint.json` and `summary.json` carry their checksums
//!   ([`crate::output::sealed`]); the checkpoint and the summary name the manifest's, and the
//!   summary must be that of the committed runs (seed, scales, run count, completeness).
//! - The runs file holds every committed run as committed (length and CRC-32C of runs.csv's
//!   committed prefix, or each committed part of runs.parquet). Past the commit only the block in
//!   flight of an unfinished campaign may lie: bytes past a finished campaign's runs.csv, a part
//!   no checkpoint or chunk file lists (but the next block's), and the other format's runs file
//!   are damage.
//! - Without a checkpoint (and without the chunk files of a distributed campaign) the runs file
//!   must hold no run: runs nothing commits are damage, not "0 committed".

use std::fs;
use std::io;
use std::path::Path;

use crate::campaign::stats::Summary;
use crate::output::checkpoint::{CHECKPOINT_FILE, Checkpoint};
use crate::output::chunks::read_chunks;
use crate::output::dir_error::DirError;
use crate::output::fs::path_error;
use crate::output::integrity::{Committed, Damage, DirLock, PartEntry, check_csv, check_parts};
use crate::output::manifest::{MANIFEST_FILE, Manifest};
use crate::output::runs_file::{RunsFormat, csv_header, part_name};
use crate::output::summary_file;

/// What [`verify`] found in a campaign directory that holds everything it commits.
#[derive(Debug, Clone, PartialEq)]
pub struct Verified {
    /// The directory's manifest.
    pub manifest: Manifest,
    /// The manifest's checksum.
    pub manifest_crc32c: u32,
    /// Runs committed by the checkpoint (or the chunk files of a distributed campaign; 0
    /// without either).
    pub committed_runs: u64,
    /// Bytes of runs.csv past the committed prefix (the block in flight when the campaign
    /// stopped; a resume drops them); 0 for Parquet.
    pub uncommitted_bytes: u64,
    /// Parts of runs.parquet written but not yet committed (the block in flight; a resume drops
    /// them).
    pub uncommitted_parts: Vec<String>,
    /// The committed parts of runs.parquet, in run order (empty for CSV).
    pub parts: Vec<PartEntry>,
    /// The directory's summary.json, checked (`None` when there is none, or when `busy`: a
    /// campaign writing the directory replaces it).
    pub summary: Option<Summary>,
    /// A campaign holds the directory's lock: it is being written now, and what it commits so
    /// far is what was checked.
    pub busy: bool,
    /// CRC-32C of runs.csv's committed prefix (`None` for Parquet or without a checkpoint).
    pub(crate) csv_crc32c: Option<u32>,
    pub(crate) checkpoint: Option<Checkpoint>,
}

impl Verified {
    /// Whether every run of the campaign is committed.
    pub fn complete(&self) -> bool {
        self.committed_runs == self.manifest.runs
    }
}

/// Checks the campaign directory `dir` without writing anything (see the module
/// documentation); a directory that a campaign is writing now is checked as far as it has
/// committed, and said to be busy.
pub fn verify(dir: &Path) -> Result<Verified, DirError> {
    check(dir, if DirLock::is_held(dir)? { Scope::Busy } else { Scope::Idle })
}

/// What [`check`] checks.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Scope {
    /// Every file, of a directory no campaign writes.
    Idle,
    /// Every file but the summary, of a directory a campaign writes now (parts past the commit
    /// may then be several).
    Busy,
    /// The manifest, the checkpoint or chunk files and the summary, not the runs files' bytes:
    /// what the directory commits (whether its campaign is finished), without reading its runs.
    Commits,
}

/// [`verify`] within `scope`.
pub(crate) fn check(dir: &Path, scope: Scope) -> Result<Verified, DirError> {
    let busy = scope == Scope::Busy;
    if !dir.join(MANIFEST_FILE).exists() {
        return Err(DirError::NothingToResume(dir.to_path_buf()));
    }
    let (manifest, manifest_crc32c) = Manifest::read_checked(dir)?;
    let format = manifest.format;
    let other = match format {
        RunsFormat::Csv => RunsFormat::Parquet,
        RunsFormat::Parquet => RunsFormat::Csv,
    };
    if dir.join(other.file_name()).exists() {
        return Err(Damage::new(
            &dir.join(other.file_name()),
            format!(
                "beside the campaign's {}: another campaign's runs (a directory holds one campaign)",
                format.file_name()
            ),
        )
        .into());
    }
    let runs_path = dir.join(format.file_name());
    let mut v = Verified {
        manifest,
        manifest_crc32c,
        committed_runs: 0,
        uncommitted_bytes: 0,
        uncommitted_parts: Vec::new(),
        parts: Vec::new(),
        summary: None,
        busy,
        csv_crc32c: None,
        checkpoint: Checkpoint::read(dir)?,
    };
    let runs_files = scope != Scope::Commits;
    if let Some(c) = v.checkpoint.clone() {
        check_checkpoint(dir, &mut v, &c, runs_files)?;
    } else if let Some(chunks) = read_chunks(dir)? {
        for chunk in chunks {
            if runs_files {
                let committed = Committed { len: 1, crc32c: None, parts: vec![chunk.part.clone()] };
                check_parts(&runs_path, &committed)?;
            }
            v.committed_runs += chunk.accumulator.runs() as u64;
            v.parts.push(chunk.part);
        }
        let finished = v.complete();
        if runs_files {
            v.uncommitted_parts = unlisted_parts(&runs_path, &v.parts, "its chunk files", |_| !finished)?;
        }
    } else {
        check_nothing_committed(dir, format)?;
    }
    if !busy {
        v.summary = summary_file::read(dir, &v.manifest, manifest_crc32c, v.committed_runs)?;
    }
    Ok(v)
}

/// Checks the checkpoint `c` (bound to the manifest) and, with `runs_files`, the runs file
/// against it, into `v`.
fn check_checkpoint(dir: &Path, v: &mut Verified, c: &Checkpoint, runs_files: bool) -> Result<(), DirError> {
    let path = dir.join(CHECKPOINT_FILE);
    if c.manifest_crc32c != v.manifest_crc32c {
        return Err(Damage::new(
            &path,
            format!(
                "the checkpoint of another campaign: its manifest_crc32c is {:08x}, manifest.json's \
                 checksum {:08x}",
                c.manifest_crc32c, v.manifest_crc32c
            ),
        )
        .into());
    }
    let runs = v.manifest.runs;
    if c.next_run > runs {
        return Err(Damage::new(&path, format!("commits {} runs of a campaign of {runs}", c.next_run)).into());
    }
    v.committed_runs = c.next_run;
    v.parts = c.parts.clone();
    if !runs_files {
        return Ok(());
    }
    let finished = c.next_run == runs;
    let runs_path = dir.join(v.manifest.format.file_name());
    match v.manifest.format {
        RunsFormat::Csv => {
            if c.runs_file_crc32c.is_none() {
                return Err(Damage::new(&path, "records no runs_file_crc32c for runs.csv").into());
            }
            let found = check_csv(&runs_path, &c.committed())?;
            if finished && found.beyond > 0 {
                return Err(Damage::new(
                    &runs_path,
                    format!(
                        "{} bytes past the {runs} committed runs of a finished campaign, which has no \
                         block in flight: not written by it",
                        found.beyond
                    ),
                )
                .into());
            }
            v.uncommitted_bytes = found.beyond;
            v.csv_crc32c = Some(found.crc32c);
        }
        RunsFormat::Parquet => {
            check_parts(&runs_path, &c.committed())?;
            let next = part_name(c.next_run);
            let busy = v.busy;
            v.uncommitted_parts = unlisted_parts(&runs_path, &c.parts, "its checkpoint", |name| {
                !finished && (name == next || (busy && name > next.as_str()))
            })?;
        }
    }
    Ok(())
}

/// The files of `runs_dir` (runs.parquet) that `listed` does not hold and `in_flight` accepts
/// (a block being written); any other is [`Damage`] naming it. Hidden files (a part being
/// written, `.NAME.tmp`) are skipped, as the readers of a Parquet data set skip them.
fn unlisted_parts(
    runs_dir: &Path,
    listed: &[PartEntry],
    by: &str,
    in_flight: impl Fn(&str) -> bool,
) -> Result<Vec<String>, DirError> {
    let entries = match fs::read_dir(runs_dir) {
        Ok(e) => e,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Vec::new()),
        Err(e) => return Err(path_error(runs_dir)(e).into()),
    };
    let mut out = Vec::new();
    for entry in entries {
        let path = entry.map_err(path_error(runs_dir))?.path();
        let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
        if name.starts_with('.') || listed.iter().any(|p| p.name == name) {
            continue;
        }
        if !in_flight(&name) {
            return Err(Damage::new(
                &path,
                format!("not a part {by} commits: readers of runs.parquet would count its rows"),
            )
            .into());
        }
        out.push(name);
    }
    out.sort();
    Ok(out)
}

/// Without a checkpoint nothing is committed: the runs file may hold the header of runs.csv,
/// no run.
fn check_nothing_committed(dir: &Path, format: RunsFormat) -> Result<(), DirError> {
    let runs_path = dir.join(format.file_name());
    let holds = match format {
        RunsFormat::Csv => match fs::metadata(&runs_path) {
            Ok(m) => (m.len() > csv_header().len() as u64).then(|| format!("{} bytes", m.len())),
            Err(e) if e.kind() == io::ErrorKind::NotFound => None,
            Err(e) => return Err(path_error(&runs_path)(e).into()),
        },
        RunsFormat::Parquet => {
            let parts = unlisted_parts(&runs_path, &[], "", |_| true)?;
            (!parts.is_empty()).then(|| format!("{} parts", parts.len()))
        }
    };
    match holds {
        Some(what) => Err(Damage::new(
            &dir.join(CHECKPOINT_FILE),
            format!(
                "missing, while {} holds {what}: runs that nothing commits (a resume would drop \
                 them); restore the checkpoint, or fly the campaign again with --force",
                format.file_name()
            ),
        )
        .into()),
        None => Ok(()),
    }
}
