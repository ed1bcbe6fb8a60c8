//! The flat solver alone (paper Eqs. 15-20): one locally-flat problem, solved.

use gnc_core::{FlatGuess, FlatGuidance, FlatProblem, FlatSolverSettings, GuidanceError};

use crate::params::GncFlatSettings;
use crate::status::{Failure, GncStatus, check_pointer, guarded, read, write};

/// One problem in the locally-flat frame (`gnc_core::FlatProblem`), SI units.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncFlatProblem {
    /// x at t_k (= r_k), m.
    pub x0: f64,
    /// v_x at t_k (= v_r,k), m/s.
    pub vx0: f64,
    /// v_y at t_k (= v_t,k), m/s.
    pub vy0: f64,
    /// Gravity g = mu / r_k^2, m/s^2 (>= 0).
    pub g: f64,
    /// Mean thrust acceleration (Eq. 20), m/s^2 (> 0).
    pub a: f64,
    /// Target x_f = R_M + H_int, m.
    pub x_f: f64,
    /// Target v_y,f = omega_M R_M, m/s.
    pub vy_f: f64,
}

/// The unknowns (L1, L3, t_go): a warm start.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncFlatGuess {
    /// L1.
    pub lambda1: f64,
    /// L3.
    pub lambda3: f64,
    /// Time to go, s (> 0).
    pub t_go: f64,
}

/// A solve's result. On `GNC_STATUS_NO_CONVERGENCE` only `iterations`, `evaluations` and
/// `residual` (the best reached) are set, the rest is 0.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncFlatSolution {
    /// L1.
    pub lambda1: f64,
    /// L3.
    pub lambda3: f64,
    /// Time to go, s.
    pub t_go: f64,
    /// Final max-abs residual, m and m/s.
    pub residual: f64,
    /// Newton/LM iterations, failed starts included.
    pub iterations: u32,
    /// Residual/Jacobian evaluations, failed starts included (at most
    /// `gnc_flat_max_evaluations`).
    pub evaluations: u32,
}

impl GncFlatProblem {
    fn to_rust(self) -> FlatProblem {
        let GncFlatProblem { x0, vx0, vy0, g, a, x_f, vy_f } = self;
        FlatProblem { x0, vx0, vy0, g, a, x_f, vy_f }
    }
}

/// The settings at `settings`, or the paper's when it is NULL.
///
/// # Safety
/// A non-NULL `settings` must point to a readable `GncFlatSettings`.
unsafe fn settings_or_default(settings: *const GncFlatSettings) -> Result<FlatSolverSettings, Failure> {
    if settings.is_null() {
        return Ok(FlatSolverSettings::default());
    }
    // SAFETY: the caller's contract.
    Ok((&unsafe { read(settings, "settings") }?).into())
}

/// Fills `*out` with the paper's solver settings (180 deg, 120 deg, 1e-9, 50 iterations).
///
/// # Safety
/// `out` must be NULL (an error) or point to writable memory for a `GncFlatSettings`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_flat_settings_default(out: *mut GncFlatSettings) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, (&FlatSolverSettings::default()).into()) };
        Ok(())
    })
}

/// The most residual/Jacobian evaluations one `gnc_flat_solve` with `settings` (NULL: the
/// paper's) can spend, success or failure: 4 * (1 + 33 * max_iterations), 6604 for the paper's
/// 50 iterations (`FlatSolverSettings::max_evaluations`).
///
/// # Safety
/// `settings` must be NULL or point to a readable `GncFlatSettings`; `out` must point to
/// writable memory for a `uint64_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_flat_max_evaluations(
    settings: *const GncFlatSettings,
    out: *mut u64,
) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY: the caller's contract.
        let s = unsafe { settings_or_default(settings) }?;
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, s.max_evaluations()) };
        Ok(())
    })
}

/// Solves `*problem` from `*guess` (NULL: the paper's guess, Eq. 19) with `*settings` (NULL:
/// the paper's), as `gnc_core::FlatGuidance::solve`: the same bits.
///
/// Status: `OK`; `INVALID_ARGUMENT` naming the field (`problem.x0`, `settings.tolerance`,
/// `guess.t_go`, ...); `NO_CONVERGENCE` (`*out` holds the iterations, the evaluations and the
/// best residual); `DIVERGED` (no usable start: v_y0 <= v_y,f without a guess); `NULL_POINTER`.
/// Worst case: `gnc_flat_max_evaluations` evaluations of the closed form.
///
/// # Safety
/// `problem` and `out` must point to a readable `GncFlatProblem` and writable memory for a
/// `GncFlatSolution`; `settings` and `guess` must be NULL or point to readable structs.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_flat_solve(
    problem: *const GncFlatProblem,
    settings: *const GncFlatSettings,
    guess: *const GncFlatGuess,
    out: *mut GncFlatSolution,
) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY (the reads): the caller's contract; NULL and alignment are checked.
        let problem = unsafe { read(problem, "problem") }?.to_rust();
        let settings = unsafe { settings_or_default(settings) }?;
        let guess = if guess.is_null() {
            None
        } else {
            let GncFlatGuess { lambda1, lambda3, t_go } = unsafe { read(guess, "guess") }?;
            Some(FlatGuess { lambda1, lambda3, t_go })
        };
        let zero = GncFlatSolution {
            lambda1: 0.0,
            lambda3: 0.0,
            t_go: 0.0,
            residual: 0.0,
            iterations: 0,
            evaluations: 0,
        };
        let (solution, result) = match FlatGuidance::new(settings).solve(&problem, guess) {
            Ok(s) => (
                GncFlatSolution {
                    lambda1: s.lambda1,
                    lambda3: s.lambda3,
                    t_go: s.t_go,
                    residual: s.residual,
                    iterations: s.iterations,
                    evaluations: s.evaluations,
                },
                Ok(()),
            ),
            Err(e) => {
                let partial = match e {
                    GuidanceError::NoConvergence { iterations, evaluations, residual } => {
                        GncFlatSolution { iterations, evaluations, residual, ..zero }
                    }
                    _ => zero,
                };
                (partial, Err(flat_failure(&e)))
            }
        };
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, solution) };
        result
    })
}

/// A solver error, its invalid-input names qualified: `problem.x0`, `settings.tolerance`, or
/// `guess.t_go` (gnc-core names a guess's fields `guess.*` already).
fn flat_failure(e: &GuidanceError) -> Failure {
    let prefix = match e {
        GuidanceError::InvalidInput(g) if g.name.starts_with("guess.") => "",
        GuidanceError::InvalidInput(g)
            if ["theta0_guess_deg", "thetaf_guess_deg", "tolerance", "max_iterations"].contains(&g.name) =>
        {
            "settings."
        }
        _ => "problem.",
    };
    Failure::guidance(prefix, e)
}

/// The residuals `(x(t_go) - x_f, v_x(t_go), v_y(t_go) - v_y,f)` of `*problem` at `*guess`
/// (m, m/s, m/s; Eqs. 16-18), written to `out[0..3]`.
///
/// # Safety
/// `problem` and `guess` must point to readable structs, `out` to 3 writable doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_flat_residuals(
    problem: *const GncFlatProblem,
    guess: *const GncFlatGuess,
    out: *mut f64,
) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY (the reads): the caller's contract; NULL and alignment are checked.
        let problem = unsafe { read(problem, "problem") }?.to_rust();
        problem.validate().map_err(|e| Failure::gnc("problem.", &e))?;
        let GncFlatGuess { lambda1, lambda3, t_go } = unsafe { read(guess, "guess") }?;
        let r = problem.residuals(&FlatGuess { lambda1, lambda3, t_go });
        // SAFETY: `out` points to 3 writable doubles (the caller's contract).
        unsafe { write(out.cast::<[f64; 3]>(), r) };
        Ok(())
    })
}
