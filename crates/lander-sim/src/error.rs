//! Errors of the simulator: a bad configuration or argument (caller's fault, reported before any
//! run starts) and the reasons a single run can fail (recorded per run, never aborting a campaign).

use std::borrow::Cow;
use std::fmt;

/// A configuration that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ConfigError {
    /// The TOML text does not parse or has unknown keys.
    #[error("invalid configuration: {0}")]
    Parse(String),
    /// The file cannot be read.
    #[error("cannot read configuration {0}")]
    Io(String),
    /// One or more values are out of their physical bounds (each message names the field).
    #[error("invalid configuration: {}", .0.join("; "))]
    Invalid(Vec<String>),
    /// A campaign or run argument is out of its bound.
    #[error("invalid argument `{name}` = {value}: {bound}")]
    Argument {
        /// Argument name.
        name: &'static str,
        /// The given value, as text.
        value: String,
        /// The bound it violates (formatted from the constant that sets it, where there is one).
        bound: Cow<'static, str>,
    },
}

impl From<gnc_core::GncError> for ConfigError {
    /// A flight-software parameter rejected by gnc-core (it names the parameter).
    fn from(e: gnc_core::GncError) -> Self {
        ConfigError::Invalid(vec![e.to_string()])
    }
}

/// Why a run did not end in a soft touchdown.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(tag = "code", content = "detail", rename_all = "snake_case")]
pub enum FailureReason {
    /// Touched down outside the soft envelope; lists the violated bounds.
    Crash(String),
    /// Still flying at the time limit.
    TimeLimit(f64),
    /// The guidance failed at the given time: phase (a)'s solve, or phase (b)'s sample (its
    /// error names what it rejected).
    Guidance {
        /// Simulation time of the failed sample, s.
        t: f64,
        /// The solver's message.
        message: String,
    },
    /// The state or a command became non-finite.
    NonFinite(f64),
    /// Propellant exhausted (mass fell to the dry mass).
    MassDepleted(f64),
    /// The dispersed start is not a valid initial state (e.g. below the hover altitude).
    InvalidInitial(String),
    /// With a landing site: the flight computer finds the site out of the braking arc's reach
    /// (short of it by more than the targeting shortens at the first sample, or beyond what it
    /// stretches at `target.coast_limit_s`); the time of the sample that gave up, s, and the
    /// site's distance beyond the reach, m (negative: short of it).
    SiteUnreachable(f64, f64),
    /// The event loop took more control cycles than the time limit allows (a loop that stopped
    /// advancing in time, a defect of this software): the time, s, and the budget of cycles.
    Stalled {
        /// Simulation time of the cycle past the budget, s.
        t: f64,
        /// The budget: `integrator.time_limit / pwm.duty_cycle` plus the restarts allowed.
        cycles: u64,
    },
    /// The run panicked (a defect of this software, caught at the run boundary so that the rest
    /// of the campaign is unaffected); the panic's message.
    Panic(String),
}

impl FailureReason {
    /// A short machine-readable code: crash, time_limit, guidance, non_finite, mass_depleted,
    /// invalid_initial, site_unreachable, stalled, panic.
    pub fn code(&self) -> &'static str {
        match self {
            FailureReason::Crash(_) => "crash",
            FailureReason::TimeLimit(_) => "time_limit",
            FailureReason::Guidance { .. } => "guidance",
            FailureReason::NonFinite(_) => "non_finite",
            FailureReason::MassDepleted(_) => "mass_depleted",
            FailureReason::InvalidInitial(_) => "invalid_initial",
            FailureReason::SiteUnreachable(..) => "site_unreachable",
            FailureReason::Stalled { .. } => "stalled",
            FailureReason::Panic(_) => "panic",
        }
    }
}

impl fmt::Display for FailureReason {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FailureReason::Crash(why) => write!(f, "crash: {why}"),
            FailureReason::TimeLimit(t) => write!(f, "time_limit: still flying at t = {t} s"),
            FailureReason::Guidance { t, message } => write!(f, "guidance: at t = {t:.3} s: {message}"),
            FailureReason::NonFinite(t) => write!(f, "non_finite: state became non-finite at t = {t:.3} s"),
            FailureReason::MassDepleted(t) => write!(f, "mass_depleted: at t = {t:.3} s"),
            FailureReason::InvalidInitial(why) => write!(f, "invalid_initial: {why}"),
            FailureReason::SiteUnreachable(t, excess) => write!(
                f,
                "site_unreachable: at t = {t:.3} s the site lies {:.1} km {} the braking arc's reach",
                excess.abs() / 1e3,
                if *excess < 0.0 { "short of" } else { "beyond" }
            ),
            FailureReason::Stalled { t, cycles } => write!(
                f,
                "stalled: at t = {t:.3} s the event loop had taken its {cycles} control cycles \
                 (integrator.time_limit / pwm.duty_cycle and the phases' restarts)"
            ),
            FailureReason::Panic(message) => write!(f, "panic: {message}"),
        }
    }
}
