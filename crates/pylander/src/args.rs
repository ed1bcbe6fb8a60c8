//! The checks of the arguments shared by the campaign functions (`campaign`, `stored`, `batch`):
//! run counts, run ranges and thread counts, each a `ValueError` naming the argument and the
//! bound (or a `TypeError` for a non-int), in one place.

use pyo3::prelude::*;

use lander_sim::montecarlo::MAX_THREADS;
use lander_sim::{MAX_IN_MEMORY_RUNS, MAX_RUNS};

use crate::convert::{IntRange, arg_u64};
use crate::errors::{Error, PyLResult};

/// `runs` of an in-memory call, and the size of one chunk: every record is held in memory.
pub const IN_MEMORY_RUNS: IntRange = IntRange {
    min: 1,
    max: MAX_IN_MEMORY_RUNS,
    note: "MAX_IN_MEMORY_RUNS: the most run records one in-memory call may hold",
};
/// `runs` of a campaign written to a directory (nothing held in memory).
pub const RUNS: IntRange =
    IntRange { min: 1, max: MAX_RUNS, note: "MAX_RUNS: the most runs one campaign may have" };
/// A run index bounding a range of runs (`start`, `end` of a chunk).
pub const RUN_BOUND: IntRange =
    IntRange { min: 0, max: MAX_RUNS, note: "MAX_RUNS: the most runs one campaign may have" };
/// `threads`.
pub const THREADS: IntRange =
    IntRange { min: 1, max: MAX_THREADS, note: "MAX_THREADS: more than any machine has cores" };

/// An optional `threads` argument (`None`: all cores), in [1, MAX_THREADS].
pub fn opt_threads(threads: Option<&Bound<'_, PyAny>>, name: &str) -> PyLResult<Option<usize>> {
    threads.filter(|t| !t.is_none()).map(|t| arg_u64(t, name, THREADS).map(|t| t as usize)).transpose()
}

/// The run range `start..end` of a chunk: both in [0, MAX_RUNS], `end >= start`.
pub fn run_range(start: &Bound<'_, PyAny>, end: &Bound<'_, PyAny>) -> PyLResult<(u64, u64)> {
    let start = arg_u64(start, "start", RUN_BOUND)?;
    let end = arg_u64(end, "end", RUN_BOUND)?;
    if end < start {
        return Err(Error::argument("end", format!("{end} must be >= start ({start})")));
    }
    Ok((start, end))
}

/// The run range of a chunk whose records are held in memory: also `end - start` at most
/// MAX_IN_MEMORY_RUNS.
pub fn in_memory_run_range(start: &Bound<'_, PyAny>, end: &Bound<'_, PyAny>) -> PyLResult<(u64, u64)> {
    let (start, end) = run_range(start, end)?;
    if end - start > IN_MEMORY_RUNS.max {
        return Err(Error::argument(
            "end",
            format!(
                "the chunk {start}..{end} has {} runs: end - start must be at most {} ({})",
                end - start,
                IN_MEMORY_RUNS.max,
                IN_MEMORY_RUNS.note
            ),
        ));
    }
    Ok((start, end))
}
