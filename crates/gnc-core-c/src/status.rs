//! Status codes, the last error of a thread, and the guard every entry point runs under.

use std::cell::RefCell;
use std::ffi::{CString, c_char};
use std::panic::{AssertUnwindSafe, catch_unwind};

use gnc_core::{GncError, GuidanceError};

/// What a call did.
#[repr(i32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GncStatus {
    /// Done; the outputs are written.
    Ok = 0,
    /// An argument or parameter is not finite or out of its bound;
    /// `gnc_last_error_field()` names it.
    InvalidArgument = 1,
    /// The flat solver reached no solution within its iterations (the output holds the
    /// iterations, evaluations and best residual).
    NoConvergence = 2,
    /// The flat solver had no usable start (v_y0 <= v_y,f without a warm start).
    Diverged = 3,
    /// A required pointer is NULL (or misaligned); `gnc_last_error_field()` names it.
    NullPointer = 4,
    /// A defect of this library panicked; it was caught and nothing was written.
    Panic = 5,
}

/// A failed call: its status, the field or argument at fault, and the message.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Failure {
    pub status: GncStatus,
    pub field: String,
    pub message: String,
}

impl Failure {
    /// An invalid argument `field`.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        Failure { status: GncStatus::InvalidArgument, field: field.into(), message: message.into() }
    }

    /// A gnc-core error, its name prefixed with `prefix` (`"m."`, `"phase_b."`).
    pub fn gnc(prefix: &str, e: &GncError) -> Self {
        let field = format!("{prefix}{}", e.name);
        let message = format!("invalid argument `{field}` = {}: must be {}", e.value, e.bound);
        Self::invalid(field, message)
    }

    /// A guidance error; an invalid input's name is prefixed with `prefix`.
    pub fn guidance(prefix: &str, e: &GuidanceError) -> Self {
        match e {
            GuidanceError::InvalidInput(g) => Self::gnc(prefix, g),
            GuidanceError::NoConvergence { .. } => {
                Failure { status: GncStatus::NoConvergence, field: String::new(), message: e.to_string() }
            }
            GuidanceError::Diverged { .. } => {
                Failure { status: GncStatus::Diverged, field: String::new(), message: e.to_string() }
            }
        }
    }
}

/// The last failure of this thread, as C strings.
struct LastError {
    field: CString,
    message: CString,
}

thread_local! {
    static LAST_ERROR: RefCell<LastError> =
        RefCell::new(LastError { field: CString::default(), message: CString::default() });
}

/// A C string of `text` (an interior NUL, which no message has, is cut there).
fn c_string(text: String) -> CString {
    CString::new(text).unwrap_or_else(|e| {
        let end = e.nul_position();
        let mut bytes = e.into_vec();
        bytes.truncate(end);
        CString::new(bytes).unwrap_or_default()
    })
}

fn set_last_error(f: &Failure) {
    LAST_ERROR.with(|last| {
        *last.borrow_mut() =
            LastError { field: c_string(f.field.clone()), message: c_string(f.message.clone()) };
    });
}

/// The text of a panic's payload.
fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| (*s).to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic with a non-text payload".to_string())
}

/// Runs the body of an entry point: a failure becomes its status (and the thread's last error),
/// a panic becomes [`GncStatus::Panic`]; nothing unwinds past this.
pub(crate) fn guarded(body: impl FnOnce() -> Result<(), Failure>) -> GncStatus {
    let failure = match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => return GncStatus::Ok,
        Ok(Err(f)) => f,
        Err(payload) => Failure {
            status: GncStatus::Panic,
            field: String::new(),
            message: format!("panic in gnc-core-c: {}", panic_message(payload.as_ref())),
        },
    };
    // Recording the error allocates; should even that fail, the status still goes back.
    let _ = catch_unwind(AssertUnwindSafe(|| set_last_error(&failure)));
    failure.status
}

/// Reads `*p`, or names `name` when it is NULL or misaligned.
///
/// # Safety
/// A non-NULL `p` must point to a readable, initialised `T`.
pub(crate) unsafe fn read<T: Copy>(p: *const T, name: &str) -> Result<T, Failure> {
    check_pointer(p, name)?;
    // SAFETY: not NULL and aligned; readable and initialised by the caller's contract.
    Ok(unsafe { p.read() })
}

/// Checks that `p` is not NULL and is aligned for `T`.
pub(crate) fn check_pointer<T>(p: *const T, name: &str) -> Result<(), Failure> {
    if p.is_null() {
        return Err(Failure {
            status: GncStatus::NullPointer,
            field: name.into(),
            message: format!("`{name}` is NULL"),
        });
    }
    if !p.is_aligned() {
        return Err(Failure {
            status: GncStatus::NullPointer,
            field: name.into(),
            message: format!("`{name}` is not aligned for its type"),
        });
    }
    Ok(())
}

/// Writes `value` to `*p` (checked with [`check_pointer`] beforehand).
///
/// # Safety
/// `p` must be non-NULL, aligned and point to writable memory for a `T`.
pub(crate) unsafe fn write<T>(p: *mut T, value: T) {
    // SAFETY: the caller's contract; `write` does not read or drop the old contents.
    unsafe { p.write(value) }
}

/// The message of the last call on this thread that did not return `GNC_STATUS_OK` (empty when
/// none has failed). The pointer stays valid until the next failing call on this thread.
#[unsafe(no_mangle)]
pub extern "C" fn gnc_last_error_message() -> *const c_char {
    catch_unwind(|| LAST_ERROR.with(|last| last.borrow().message.as_ptr())).unwrap_or(c"".as_ptr())
}

/// The field or argument named by the last failing call on this thread (`"phase_b.pad_lever"`,
/// `"m.mass"`, `"out"`), empty when it named none. Valid as
/// `gnc_last_error_message()`.
#[unsafe(no_mangle)]
pub extern "C" fn gnc_last_error_field() -> *const c_char {
    catch_unwind(|| LAST_ERROR.with(|last| last.borrow().field.as_ptr())).unwrap_or(c"".as_ptr())
}

/// The name of a status code: `"ok"`, `"invalid_argument"`, `"no_convergence"`, `"diverged"`,
/// `"null_pointer"`, `"panic"` (the names of the flight-software log), `"unknown"` for any
/// other value. A static string.
#[unsafe(no_mangle)]
pub extern "C" fn gnc_status_name(status: i32) -> *const c_char {
    let name = match status {
        0 => c"ok",
        1 => c"invalid_argument",
        2 => c"no_convergence",
        3 => c"diverged",
        4 => c"null_pointer",
        5 => c"panic",
        _ => c"unknown",
    };
    name.as_ptr()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CStr;

    fn last() -> (String, String) {
        // SAFETY: the functions return valid C strings.
        unsafe {
            (
                CStr::from_ptr(gnc_last_error_field()).to_string_lossy().into_owned(),
                CStr::from_ptr(gnc_last_error_message()).to_string_lossy().into_owned(),
            )
        }
    }

    #[test]
    fn a_panic_is_caught_and_reported() {
        let status = guarded(|| panic!("injected"));
        assert_eq!(status, GncStatus::Panic);
        assert_eq!(last(), (String::new(), "panic in gnc-core-c: injected".to_string()));
        assert_eq!(guarded(|| Ok(())), GncStatus::Ok);
        assert_eq!(last().1, "panic in gnc-core-c: injected", "a success leaves the last error");
    }

    #[test]
    fn failures_name_their_field() {
        let status = guarded(|| Err(Failure::invalid("phase_b.dt", "phase_b.dt is bad")));
        assert_eq!(status, GncStatus::InvalidArgument);
        assert_eq!(last(), ("phase_b.dt".to_string(), "phase_b.dt is bad".to_string()));
        let null: *const f64 = std::ptr::null();
        // SAFETY: NULL is checked before any read.
        let e = unsafe { read(null, "guess") }.unwrap_err();
        assert_eq!((e.status, e.field.as_str()), (GncStatus::NullPointer, "guess"));
    }

    #[test]
    fn status_names_are_the_logs() {
        let names: Vec<String> = (-1..7)
            // SAFETY: a static C string for every value.
            .map(|s| unsafe { CStr::from_ptr(gnc_status_name(s)) }.to_string_lossy().into_owned())
            .collect();
        assert_eq!(
            names,
            [
                "unknown",
                "ok",
                "invalid_argument",
                "no_convergence",
                "diverged",
                "null_pointer",
                "panic",
                "unknown"
            ]
        );
        for e in [
            GuidanceError::NoConvergence { iterations: 1, evaluations: 2, residual: 3.0 },
            GuidanceError::Diverged { reason: "x" },
            GuidanceError::InvalidInput(GncError { name: "x0", value: 0.0, bound: "" }),
        ] {
            let status = Failure::guidance("", &e).status as i32;
            // SAFETY: a static C string.
            assert_eq!(unsafe { CStr::from_ptr(gnc_status_name(status)) }.to_str().unwrap(), e.code());
        }
    }
}
