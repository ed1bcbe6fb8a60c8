//! Error values of the flight algorithms: bad input is named, non-convergence is reported, and
//! nothing here panics or returns a NaN.

/// An input that is not finite or outside its physical bound.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
#[error("invalid argument `{name}` = {value}: must be {bound}")]
pub struct GncError {
    /// Name of the offending argument or parameter.
    pub name: &'static str,
    /// The value that was given.
    pub value: f64,
    /// The bound it violates, in words ("finite", "> 0", ...).
    pub bound: &'static str,
}

impl GncError {
    /// Checks that `value` is finite.
    pub fn finite(name: &'static str, value: f64) -> Result<f64, GncError> {
        if value.is_finite() { Ok(value) } else { Err(GncError { name, value, bound: "finite" }) }
    }

    /// Checks that `value` is finite and strictly positive.
    pub fn positive(name: &'static str, value: f64) -> Result<f64, GncError> {
        if value.is_finite() && value > 0.0 {
            Ok(value)
        } else {
            Err(GncError { name, value, bound: "finite and > 0" })
        }
    }

    /// The first violation reported by a `check` function (see [`crate::BangOffBangParams::check`]).
    pub fn first(check: impl FnOnce(&mut dyn FnMut(GncError))) -> Result<(), GncError> {
        let mut first = None;
        check(&mut |e| {
            first.get_or_insert(e);
        });
        first.map_or(Ok(()), Err)
    }

    /// Reports `value` unless it is finite.
    pub fn check_finite(report: &mut dyn FnMut(GncError), name: &'static str, value: f64) {
        if let Err(e) = Self::finite(name, value) {
            report(e);
        }
    }

    /// Reports `value` unless it is finite and > 0.
    pub fn check_positive(report: &mut dyn FnMut(GncError), name: &'static str, value: f64) {
        if let Err(e) = Self::positive(name, value) {
            report(e);
        }
    }

    /// Reports `value` unless it is finite and >= 0.
    pub fn check_non_negative(report: &mut dyn FnMut(GncError), name: &'static str, value: f64) {
        if let Err(e) = Self::non_negative(name, value) {
            report(e);
        }
    }

    /// Checks that the count `value` is within `range`; `bound` says it in words
    /// (`"in [1, 64]"`).
    pub fn count(
        name: &'static str,
        value: u32,
        range: core::ops::RangeInclusive<u32>,
        bound: &'static str,
    ) -> Result<u32, GncError> {
        if range.contains(&value) {
            Ok(value)
        } else {
            Err(GncError { name, value: f64::from(value), bound })
        }
    }

    /// Reports the count `value` unless it is within `range` ([`GncError::count`]).
    pub fn check_count(
        report: &mut dyn FnMut(GncError),
        name: &'static str,
        value: u32,
        range: core::ops::RangeInclusive<u32>,
        bound: &'static str,
    ) {
        if let Err(e) = Self::count(name, value, range, bound) {
            report(e);
        }
    }

    /// Reports `value` with `bound` unless `ok`.
    pub fn check_that(
        report: &mut dyn FnMut(GncError),
        ok: bool,
        name: &'static str,
        value: f64,
        bound: &'static str,
    ) {
        if !ok {
            report(GncError { name, value, bound });
        }
    }

    /// Checks that `value` is finite and not negative.
    pub fn non_negative(name: &'static str, value: f64) -> Result<f64, GncError> {
        if value.is_finite() && value >= 0.0 {
            Ok(value)
        } else {
            Err(GncError { name, value, bound: "finite and >= 0" })
        }
    }
}

/// Why a flat-guidance solve produced no solution.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum GuidanceError {
    /// An argument is non-finite or out of its bound.
    #[error(transparent)]
    InvalidInput(#[from] GncError),
    /// The globalised Newton iteration did not reach the tolerance.
    #[error(
        "flat guidance did not converge after {iterations} iterations and {evaluations} evaluations (residual {residual:e})"
    )]
    NoConvergence {
        /// Iterations spent.
        iterations: u32,
        /// Residual/Jacobian evaluations spent (at most
        /// [`crate::FlatSolverSettings::max_evaluations`]).
        evaluations: u32,
        /// Final residual (max-abs, m and m/s).
        residual: f64,
    },
    /// The iteration reached a point where the closed form is not defined or t_go <= 0.
    #[error("flat guidance diverged: {reason}")]
    Diverged {
        /// What went wrong.
        reason: &'static str,
    },
}

impl GuidanceError {
    /// A short machine-readable code: `invalid_argument`, `no_convergence`, `diverged`.
    pub const fn code(&self) -> &'static str {
        match self {
            GuidanceError::InvalidInput(_) => "invalid_argument",
            GuidanceError::NoConvergence { .. } => "no_convergence",
            GuidanceError::Diverged { .. } => "diverged",
        }
    }
}
