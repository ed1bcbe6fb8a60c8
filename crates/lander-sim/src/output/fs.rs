//! The filesystem helpers of the outputs: errors that name the file, and writes that a crash
//! cannot leave half done.

use std::fs;
use std::io::{self, Write};
use std::path::Path;

/// An output error that names the file: "PATH: the OS error".
pub fn path_error(path: &Path) -> impl FnOnce(io::Error) -> io::Error + '_ {
    move |e| io::Error::new(e.kind(), format!("{}: {e}", path.display()))
}

/// Writes `path` so that it holds either its old content or `bytes`, whatever the moment of a
/// crash: a temporary file beside it (`.NAME.tmp`: hidden, so that readers of a Parquet data
/// set directory skip it), fsync, rename over it, fsync of the directory.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> io::Result<()> {
    let name = path.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    {
        let mut f = fs::File::create(&tmp).map_err(path_error(&tmp))?;
        f.write_all(bytes).map_err(path_error(&tmp))?;
        f.sync_all().map_err(path_error(&tmp))?;
    }
    fs::rename(&tmp, path).map_err(path_error(path))?;
    sync_dir(path.parent().unwrap_or(Path::new(".")))
}

fn sync_dir(dir: &Path) -> io::Result<()> {
    match fs::File::open(dir) {
        Ok(d) => d.sync_all().or(Ok(())),
        Err(e) => Err(path_error(dir)(e)),
    }
}

/// `sync_all` on a file that cannot be synced (a pipe, `/dev/full`) says so; that is not a write
/// error.
pub(crate) fn ignore_unsupported_sync(e: io::Error) -> io::Result<()> {
    if e.kind() == io::ErrorKind::InvalidInput || e.raw_os_error() == Some(22) { Ok(()) } else { Err(e) }
}
