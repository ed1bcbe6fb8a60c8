//! The one place where Rust errors become Python exceptions.
//!
//! | Rust | Python |
//! |---|---|
//! | `ConfigError::{Parse, Invalid, Argument}` | `ValueError` (the message names the field or argument) |
//! | `ConfigError::Io` | `OSError` |
//! | `GncError`, `GuidanceError::InvalidInput` | `ValueError` naming the argument |
//! | `GuidanceError::{NoConvergence, Diverged}` | `pylander.GuidanceError` (a `RuntimeError`) |
//! | `CampaignError::Cancelled` | `KeyboardInterrupt` |
//! | `CampaignError::ThreadPool` | `RuntimeError` |
//! | `CampaignError::Output` (a streaming campaign's sink), an I/O error of a campaign directory | `OSError` (the subclass of the I/O error) |
//! | `DirError` of a campaign directory: damaged, locked by another campaign, not a campaign | `ValueError` naming the file and what is wrong |
//! | an argument of the bindings out of its bound (an int too large, negative or beyond a limit such as `MAX_IN_MEMORY_RUNS`) | `ValueError` naming the argument and the bound |

use pyo3::PyErr;
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyTypeError, PyValueError};

use gnc_core::{GncError, GuidanceError as RustGuidanceError};
use lander_sim::campaign_dir::DirError;
use lander_sim::{CampaignError, ConfigError};

create_exception!(
    pylander,
    GuidanceError,
    PyRuntimeError,
    "Phase (a) flat guidance found no solution (no convergence, or the iteration diverged)."
);

/// Every error the bindings raise; `?` converts the Rust errors, and pyo3 converts this to the
/// Python exception of the table above.
#[derive(Debug)]
pub enum Error {
    /// Bad configuration or simulator argument.
    Config(ConfigError),
    /// Bad input to a flight algorithm.
    Gnc(GncError),
    /// Flat-guidance failure.
    Guidance(RustGuidanceError),
    /// Campaign failure.
    Campaign(CampaignError),
    /// An argument of the bindings themselves is out of its bound.
    Argument {
        /// Argument name.
        name: String,
        /// What is wrong with it.
        message: String,
    },
    /// A campaign directory that cannot be used as asked: damaged (a file does not hold what the
    /// directory commits), written by another campaign, or not a campaign.
    Directory(String),
    /// An argument of the wrong Python type.
    Type(String),
    /// A Python exception raised along the way, passed through unchanged.
    Python(PyErr),
}

/// A `Result` whose error becomes a Python exception.
pub type PyLResult<T> = Result<T, Error>;

impl Error {
    /// `ValueError` naming the argument: ``invalid argument `name`: message``.
    pub fn argument(name: impl Into<String>, message: impl Into<String>) -> Self {
        Error::Argument { name: name.into(), message: message.into() }
    }
}

impl From<ConfigError> for Error {
    fn from(e: ConfigError) -> Self {
        Error::Config(e)
    }
}

impl From<GncError> for Error {
    fn from(e: GncError) -> Self {
        Error::Gnc(e)
    }
}

impl From<RustGuidanceError> for Error {
    fn from(e: RustGuidanceError) -> Self {
        Error::Guidance(e)
    }
}

impl From<CampaignError> for Error {
    fn from(e: CampaignError) -> Self {
        Error::Campaign(e)
    }
}

impl From<std::io::Error> for Error {
    /// A file of a campaign directory (the message names it).
    fn from(e: std::io::Error) -> Self {
        Error::Campaign(CampaignError::Output(e))
    }
}

impl From<DirError> for Error {
    fn from(e: DirError) -> Self {
        match e {
            DirError::Campaign(c) => Error::Campaign(c),
            DirError::Io(io) => Error::Campaign(CampaignError::Output(io)),
            other => Error::Directory(other.to_string()),
        }
    }
}

impl From<PyErr> for Error {
    fn from(e: PyErr) -> Self {
        Error::Python(e)
    }
}

fn config_to_py(e: ConfigError) -> PyErr {
    match e {
        ConfigError::Io(msg) => PyOSError::new_err(format!("cannot read configuration {msg}")),
        other => PyValueError::new_err(other.to_string()),
    }
}

impl From<Error> for PyErr {
    fn from(e: Error) -> PyErr {
        match e {
            Error::Config(c) => config_to_py(c),
            Error::Gnc(g) => PyValueError::new_err(g.to_string()),
            Error::Guidance(RustGuidanceError::InvalidInput(g)) => PyValueError::new_err(g.to_string()),
            Error::Guidance(g) => GuidanceError::new_err(g.to_string()),
            Error::Campaign(CampaignError::Config(c)) => config_to_py(c),
            Error::Campaign(c @ CampaignError::Cancelled { .. }) => {
                PyKeyboardInterrupt::new_err(c.to_string())
            }
            Error::Campaign(c @ CampaignError::ThreadPool { .. }) => PyRuntimeError::new_err(c.to_string()),
            Error::Campaign(CampaignError::Output(io)) => PyErr::from(io),
            Error::Argument { name, message } => {
                PyValueError::new_err(format!("invalid argument `{name}`: {message}"))
            }
            Error::Directory(msg) => PyValueError::new_err(msg),
            Error::Type(msg) => PyTypeError::new_err(msg),
            Error::Python(p) => p,
        }
    }
}
