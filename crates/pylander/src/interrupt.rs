//! Long computations with the GIL released that Ctrl-C (SIGINT) stops: the work runs on a
//! scoped thread while the calling thread polls Python's signal handlers.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

use pyo3::prelude::*;

use crate::errors::{Error, PyLResult};

/// How often the signal handlers run while the work goes on: prompt for a person at the keyboard,
/// negligible next to the work.
const POLL: Duration = Duration::from_millis(20);

/// Runs `work` on a scoped thread, the GIL released, calling `on_poll` every [`POLL`]. A
/// pending signal whose handler raises (Ctrl-C: `KeyboardInterrupt`) sets `cancel`, which the
/// work must watch to stop early, waits for the work to end and returns the handler's
/// exception; otherwise the work's result. A panic of the work is resumed on this thread.
pub fn interruptible<T: Send>(
    py: Python<'_>,
    cancel: &AtomicBool,
    work: impl FnOnce() -> T + Send,
    mut on_poll: impl FnMut(),
) -> PyLResult<T> {
    std::thread::scope(|scope| {
        let worker = scope.spawn(work);
        let interrupted = loop {
            if worker.is_finished() {
                break None;
            }
            py.detach(|| std::thread::sleep(POLL));
            on_poll();
            if let Err(e) = py.check_signals() {
                cancel.store(true, Ordering::Relaxed);
                break Some(e);
            }
        };
        let outcome = py.detach(|| worker.join());
        if let Some(e) = interrupted {
            return Err(Error::Python(e));
        }
        match outcome {
            Ok(result) => Ok(result),
            Err(panic) => std::panic::resume_unwind(panic),
        }
    })
}
