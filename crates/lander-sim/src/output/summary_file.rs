//! `summary.json` of a campaign directory: written atomically, sealed with its checksum and the
//! checksum of its manifest, and accepted only as this campaign's summary of the runs the
//! directory commits.

use std::io;
use std::path::Path;

use crate::campaign::stats::Summary;
use crate::output::fs::{path_error, write_atomically};
use crate::output::integrity::{CheckError, Damage};
use crate::output::manifest::Manifest;
use crate::output::sealed::{Sealed, Unsealed};

/// The summary's file name.
pub const SUMMARY_FILE: &str = "summary.json";

/// The member of a directory's summary.json that names its manifest (by checksum).
pub const MANIFEST_KEY: &str = "manifest_crc32c";

/// Writes `dir/summary.json` of the campaign whose manifest has the checksum `manifest_crc32c`,
/// atomically (it holds the old summary or the new one, whatever the moment of a crash).
pub fn write(dir: &Path, summary: &Summary, manifest_crc32c: u32) -> io::Result<()> {
    let path = dir.join(SUMMARY_FILE);
    let sealed = Sealed::of(summary).map_err(path_error(&path))?.with(MANIFEST_KEY, manifest_crc32c);
    write_atomically(&path, &sealed.to_bytes(true))
}

/// Reads `dir/summary.json`, `None` when there is none: [`Damage`] naming it when its checksum
/// does not match, when it is another campaign's (another manifest, seed or scales), or when it
/// is not the summary of the `committed_runs` runs the directory commits.
pub fn read(
    dir: &Path,
    manifest: &Manifest,
    manifest_crc32c: u32,
    committed_runs: u64,
) -> Result<Option<Summary>, CheckError> {
    let path = dir.join(SUMMARY_FILE);
    let Some(sealed) = Unsealed::read(&path, "a summary")? else {
        return Ok(None);
    };
    let named = sealed.u64(MANIFEST_KEY);
    if named != Some(u64::from(manifest_crc32c)) {
        let named = named.map_or_else(|| "none".to_string(), |c| format!("{c:08x}"));
        return Err(Damage::new(
            &path,
            format!(
                "the summary of another campaign: its {MANIFEST_KEY} is {named}, manifest.json's \
                 checksum {manifest_crc32c:08x}"
            ),
        )
        .into());
    }
    let summary: Summary = sealed.parse(&path, "a summary")?;
    let checks = [
        ("seed", summary.seed.to_string(), manifest.seed.to_string()),
        (
            "dispersion_scale",
            format!("{:?}", summary.dispersion_scale),
            format!("{:?}", manifest.dispersion_scale),
        ),
        ("error_scale", format!("{:?}", summary.error_scale), format!("{:?}", manifest.error_scale)),
        ("runs", summary.runs.to_string(), committed_runs.to_string()),
        ("complete", summary.complete.to_string(), (committed_runs == manifest.runs).to_string()),
    ];
    let differences: Vec<String> = checks
        .iter()
        .filter(|(_, found, expected)| found != expected)
        .map(|(what, found, expected)| format!("{what} {found}, the directory's {expected}"))
        .collect();
    if !differences.is_empty() {
        return Err(Damage::new(
            &path,
            format!("not the summary of the committed runs: {}", differences.join(", ")),
        )
        .into());
    }
    Ok(Some(summary))
}
