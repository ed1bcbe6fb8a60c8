//! The flight computer behind an opaque handle (`gnc_core::FlightComputer`, model §6).

use std::ffi::c_char;

use gnc_core::{
    BangOffBangCommand, DescentMeasurement, FlightComputer, GuidanceError, JetAllocation, JetRule,
    MainEngineRule,
};
use gnc_core::{ControlOutput, PhaseAProblem, PhaseASample};

use crate::params::{GncParams, flight_computer};
use crate::status::{Failure, GncStatus, check_pointer, guarded, read, write};

/// The flight computer and its state (opaque: created by `gnc_fc_create`, freed by
/// `gnc_fc_destroy`). One handle must not be used by two threads at once.
#[derive(Debug)]
pub struct GncFlightComputer {
    fc: FlightComputer,
}

/// What the flight software measures at a sample instant (`gnc_core::DescentMeasurement`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncMeasurement {
    /// Radius r, m.
    pub r: f64,
    /// Right ascension xi, rad.
    pub xi: f64,
    /// Radial velocity v_r, m/s.
    pub v_r: f64,
    /// Transverse (inertial) velocity v_t, m/s.
    pub v_t: f64,
    /// Attitude psi, rad.
    pub psi: f64,
    /// Attitude rate psi', rad/s.
    pub psi_dot: f64,
    /// Mass, kg.
    pub mass: f64,
}

/// A phase (a) sample's result: the solution in force. On `GNC_STATUS_NO_CONVERGENCE` only
/// `iterations`, `evaluations` and `residual` are set, the rest is 0.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncPhaseAOutput {
    /// Sample time the solution was solved at, s.
    pub t_k: f64,
    /// Right ascension of its locally flat frame, rad.
    pub xi_k: f64,
    /// Time to go from t_k, s.
    pub t_go: f64,
    /// L1.
    pub lambda1: f64,
    /// L3.
    pub lambda3: f64,
    /// Final max-abs residual of the solve, m and m/s.
    pub residual: f64,
    /// Iterations of the solve.
    pub iterations: u32,
    /// Residual/Jacobian evaluations of the solve.
    pub evaluations: u32,
    /// 1: solved at this sample; 0: less than dt_a to go, the solution in force is kept; 2: a
    /// mid-course coast (model §13.4): the engine is cut, no solution (the other fields 0); coast
    /// (`gnc_fc_coast_sample`, `gnc_fc_coast_control_cycle`) until the flight computer ignites
    /// again, and phase (a) starts again there.
    pub solved: u8,
    /// 1: the flat law's solution (`lambda1`, `lambda3` and `residual` are its); 0: another
    /// law's (the fixed-downrange law to a site), whose unknowns these fields do not carry (0).
    pub flat: u8,
    /// 1: the solution's end, t_k + t_go, is a phase (a) sample of its own, not phase (b)'s
    /// start (a raise, model §13.4: call `gnc_fc_phase_a_sample` there, which cuts the engine
    /// or plans the raise on); 0 otherwise.
    pub ends_in_sample: u8,
    /// The problem the solution solves (`PhaseASolution::problem`): 0 the free-range descent, 1
    /// the landing site's (model §13), 2 a raise's vertical burn (model §13.4); 0 when `solved`
    /// is 2 or the sample failed.
    pub problem: u8,
}

/// Which rule of step 6 decided the main engine.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GncMainRule {
    /// 6(a): off.
    Rule6a = 0,
    /// 6(b): on.
    Rule6b = 1,
    /// 6(c): on.
    Rule6c = 2,
    /// 6(d): off.
    Rule6d = 3,
}

/// Which rule of step 5 allocated the side jets.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GncJetRule {
    /// 5(a) by R11 or |v_t,R|.
    Rule5a = 0,
    /// 5(a) by the rate gate.
    Rule5aRateGate = 1,
    /// 5(b).
    Rule5b = 2,
    /// 5(c).
    Rule5c = 3,
    /// 5(d).
    Rule5d = 4,
    /// None of 5(a)-(d) held: attitude.
    Fallback = 5,
    /// Touchdown predicted within the terminal horizon: torque pulses inhibited.
    TerminalInhibit = 6,
}

/// The side-jet allocation over the interval.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GncJets {
    /// The jets follow the attitude controller (PWM).
    Attitude = 0,
    /// A pair fires continuously along `direction` * y_b.
    Translation = 1,
    /// Attitude for `attitude_fraction` of the interval, then translation.
    Split = 2,
    /// Jets off.
    Off = 3,
}

/// A phase (b) sample's command for the interval [t_k, t_k+1].
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncPhaseBOutput {
    /// Step 1: expected v_r at t_k+1, m/s.
    pub v_e1: f64,
    /// Step 2: expected v_r at touchdown, m/s (may be +infinity).
    pub v_ef: f64,
    /// Step 3: R11.
    pub r11: f64,
    /// Step 4: eta_M, m/s.
    pub eta_m: f64,
    /// Fraction of the interval for attitude: 1 (attitude), the split's, 0 (translation, off).
    pub attitude_fraction: f64,
    /// Translation direction along y_b, +1 or -1; 0 without translation.
    pub direction: f64,
    /// The allocation.
    pub jets: GncJets,
    /// The rule of step 5.
    pub jet_rule: GncJetRule,
    /// The rule of step 6.
    pub main_rule: GncMainRule,
    /// 1: main engine on over the interval.
    pub main_engine_on: u8,
}

/// A control cycle's output.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GncControlOutput {
    /// Commanded attitude psi_c, rad.
    pub psi_c: f64,
    /// psi_c', rad/s.
    pub psi_c_dot: f64,
    /// psi_c'', rad/s^2.
    pub psi_c_ddot: f64,
    /// Commanded torque M_c, N m.
    pub torque: f64,
    /// PWM on-time from the start of the cycle, s.
    pub pulse_on_time: f64,
    /// +1 / -1: the pair that fires; 0: none.
    pub pulse_sign: i8,
}

impl GncMeasurement {
    pub(crate) fn to_rust(self) -> DescentMeasurement {
        let GncMeasurement { r, xi, v_r, v_t, psi, psi_dot, mass } = self;
        DescentMeasurement { r, xi, v_r, v_t, psi, psi_dot, mass }
    }
}

impl From<BangOffBangCommand> for GncPhaseBOutput {
    fn from(cmd: BangOffBangCommand) -> Self {
        GncPhaseBOutput {
            v_e1: cmd.v_e1,
            v_ef: cmd.v_ef,
            r11: cmd.r11,
            eta_m: cmd.eta_m,
            attitude_fraction: cmd.jets.attitude_fraction(),
            direction: cmd.jets.direction(),
            jets: cmd.jets.into(),
            jet_rule: cmd.jet_rule.into(),
            main_rule: cmd.main_rule.into(),
            main_engine_on: u8::from(cmd.main_engine_on),
        }
    }
}

impl From<ControlOutput> for GncControlOutput {
    fn from(c: ControlOutput) -> Self {
        GncControlOutput {
            psi_c: c.command.psi,
            psi_c_dot: c.command.psi_dot,
            psi_c_ddot: c.command.psi_ddot,
            torque: c.torque,
            pulse_on_time: c.pulse.on_time,
            pulse_sign: c.pulse.sign,
        }
    }
}

impl From<MainEngineRule> for GncMainRule {
    fn from(r: MainEngineRule) -> Self {
        match r {
            MainEngineRule::Rule6a => GncMainRule::Rule6a,
            MainEngineRule::Rule6b => GncMainRule::Rule6b,
            MainEngineRule::Rule6c => GncMainRule::Rule6c,
            MainEngineRule::Rule6d => GncMainRule::Rule6d,
        }
    }
}

impl From<JetRule> for GncJetRule {
    fn from(r: JetRule) -> Self {
        match r {
            JetRule::Rule5a => GncJetRule::Rule5a,
            JetRule::Rule5aRateGate => GncJetRule::Rule5aRateGate,
            JetRule::Rule5b => GncJetRule::Rule5b,
            JetRule::Rule5c => GncJetRule::Rule5c,
            JetRule::Rule5d => GncJetRule::Rule5d,
            JetRule::Fallback => GncJetRule::Fallback,
            JetRule::TerminalInhibit => GncJetRule::TerminalInhibit,
        }
    }
}

impl From<JetAllocation> for GncJets {
    fn from(j: JetAllocation) -> Self {
        match j {
            JetAllocation::Attitude => GncJets::Attitude,
            JetAllocation::Translation { .. } => GncJets::Translation,
            JetAllocation::Split { .. } => GncJets::Split,
            JetAllocation::Off => GncJets::Off,
        }
    }
}

/// The handle at `fc`, or the failure naming `fc`.
///
/// # Safety
/// A non-NULL `fc` must come from `gnc_fc_create` and not be destroyed or used elsewhere now.
pub(crate) unsafe fn handle<'a>(fc: *mut GncFlightComputer) -> Result<&'a mut FlightComputer, Failure> {
    check_pointer(fc.cast_const(), "fc")?;
    // SAFETY: the caller's contract: a live handle used by this call alone.
    Ok(unsafe { &mut (*fc).fc })
}

/// The time `t` of a call checked by the flight computer (`FlightComputer::check_time`: finite,
/// within [0, 1e7] s, not before the last call's), refused as `INVALID_ARGUMENT` naming `t`
/// before the call changes anything.
pub(crate) fn check_time(fc: &FlightComputer, t: f64) -> Result<(), Failure> {
    fc.check_time(t).map_err(|e| Failure::gnc("", &e))
}

/// Creates a flight computer from `*params` (validated: `GNC_STATUS_INVALID_ARGUMENT` names the
/// field, `phase_b.pad_lever`, `vehicle.thrust`, ...) in its initial state, and writes its
/// handle to `*out` (NULL on failure). Free it with `gnc_fc_destroy`.
///
/// # Safety
/// `params` must point to a readable `GncParams`, `out` to a writable `GncFlightComputer *`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_fc_create(
    params: *const GncParams,
    out: *mut *mut GncFlightComputer,
) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, std::ptr::null_mut()) };
        // SAFETY: the caller's contract; NULL and alignment are checked.
        let p = unsafe { read(params, "params") }?.to_rust()?;
        let fc = flight_computer(&p)?;
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, Box::into_raw(Box::new(GncFlightComputer { fc }))) };
        Ok(())
    })
}

/// Frees a flight computer made by `gnc_fc_create`; NULL is a no-op.
///
/// # Safety
/// `fc` must be NULL or a handle from `gnc_fc_create` not yet destroyed, used by no other call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_fc_destroy(fc: *mut GncFlightComputer) {
    guarded(|| {
        if !fc.is_null() {
            // SAFETY: the caller's contract: a live handle from Box::into_raw.
            drop(unsafe { Box::from_raw(fc) });
        }
        Ok(())
    });
}

/// The most residual/Jacobian evaluations one `gnc_fc_phase_a_sample` of `fc` can spend (6604
/// with the default settings).
///
/// # Safety
/// `fc` must be a live handle, `out` must point to a writable `uint64_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_fc_max_phase_a_evaluations(
    fc: *mut GncFlightComputer,
    out: *mut u64,
) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY: the caller's contract.
        let fc = unsafe { handle(fc) }?;
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, fc.max_phase_a_evaluations()) };
        Ok(())
    })
}

/// Whether `fc` reads the accelerometer (`gnc_fc_accelerometer_sample`): its thrust estimator
/// or its delay identification is on. `*out` is 1 or 0.
///
/// # Safety
/// `fc` must be a live handle, `out` must point to a writable `uint8_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_fc_uses_accelerometer(fc: *mut GncFlightComputer, out: *mut u8) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY: the caller's contract.
        let fc = unsafe { handle(fc) }?;
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, u8::from(fc.uses_accelerometer())) };
        Ok(())
    })
}

/// One accelerometer sample at the end of each control cycle from the end of the first, before
/// that instant's guidance samples (`FlightComputer::accelerometer_sample`): the mean specific
/// force along x_b over the cycle just ended, m/s^2 (the IMU's delta-velocity over the cycle
/// divided by its length), with the measurement `*m` of that instant. Updates the thrust and
/// delay estimates. Constant work; a non-finite sample is ignored.
///
/// Status: `OK`; `NULL_POINTER`.
///
/// # Safety
/// `fc` must be a live handle and `m` must point to a readable `GncMeasurement`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_fc_accelerometer_sample(
    fc: *mut GncFlightComputer,
    mean_specific_force: f64,
    m: *const GncMeasurement,
) -> GncStatus {
    guarded(|| {
        // SAFETY (handle, read): the caller's contract; NULL and alignment are checked.
        let m = unsafe { read(m, "m") }?.to_rust();
        let fc = unsafe { handle(fc) }?;
        fc.accelerometer_sample(mean_specific_force, &m);
        Ok(())
    })
}

/// Phase (a) guidance sample at time `t` (`FlightComputer::phase_a_sample`): solves the flat
/// problem of `*m` warm-started from the solution in force, or keeps it with less than dt_a to
/// go. Worst case: `gnc_fc_max_phase_a_evaluations` evaluations of the closed form.
///
/// Status: `OK`; `INVALID_ARGUMENT` naming the measurement field (`m.mass`, ...) or `t` (not
/// finite, outside [0, 1e7] s or before the last call's; the flight computer unchanged);
/// `NO_CONVERGENCE`, `DIVERGED` (the solution in force is unchanged); `NULL_POINTER`.
///
/// # Safety
/// `fc` must be a live handle, `m` must point to a readable `GncMeasurement` and `out` to
/// writable memory for a `GncPhaseAOutput`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_fc_phase_a_sample(
    fc: *mut GncFlightComputer,
    t: f64,
    m: *const GncMeasurement,
    out: *mut GncPhaseAOutput,
) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY (handle, read): the caller's contract; NULL and alignment are checked.
        let m = unsafe { read(m, "m") }?.to_rust();
        let fc = unsafe { handle(fc) }?;
        check_time(fc, t)?;
        let zero = GncPhaseAOutput {
            t_k: 0.0,
            xi_k: 0.0,
            t_go: 0.0,
            lambda1: 0.0,
            lambda3: 0.0,
            residual: 0.0,
            iterations: 0,
            evaluations: 0,
            solved: 0,
            flat: 0,
            ends_in_sample: 0,
            problem: 0,
        };
        let (output, result) = match fc.phase_a_sample(t, &m) {
            Ok(PhaseASample::Coast) => (GncPhaseAOutput { solved: 2, ..zero }, Ok(())),
            Ok(sample @ (PhaseASample::Solved(a) | PhaseASample::Kept(a))) => {
                let solved = u8::from(matches!(sample, PhaseASample::Solved(_)));
                let s = &a.solution;
                let flat = s.as_flat();
                let output = GncPhaseAOutput {
                    t_k: a.t_k,
                    xi_k: a.xi_k,
                    t_go: s.t_go(),
                    lambda1: flat.map_or(0.0, |f| f.lambda1),
                    lambda3: flat.map_or(0.0, |f| f.lambda3),
                    residual: flat.map_or(0.0, |f| f.residual),
                    iterations: s.iterations(),
                    evaluations: s.evaluations(),
                    solved,
                    flat: u8::from(flat.is_some()),
                    ends_in_sample: u8::from(s.ends_in_sample()),
                    problem: match s.problem() {
                        PhaseAProblem::FreeRange => 0,
                        PhaseAProblem::Site => 1,
                        PhaseAProblem::Raise => 2,
                    },
                };
                (output, Ok(()))
            }
            Err(e) => {
                let output = match e {
                    GuidanceError::NoConvergence { iterations, evaluations, residual } => {
                        GncPhaseAOutput { iterations, evaluations, residual, ..zero }
                    }
                    _ => zero,
                };
                (output, Err(Failure::guidance("m.", &measurement_name(e))))
            }
        };
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, output) };
        result
    })
}

/// A phase (a) error with gnc-core's problem names (`x0` = r, `vx0` = v_r, `vy0` = v_t) as the
/// measurement's.
fn measurement_name(e: GuidanceError) -> GuidanceError {
    match e {
        GuidanceError::InvalidInput(g) => {
            let name = match g.name {
                "x0" => "r",
                "vx0" => "v_r",
                "vy0" => "v_t",
                other => other,
            };
            GuidanceError::InvalidInput(gnc_core::GncError { name, ..g })
        }
        other => other,
    }
}

/// Phase (b) guidance sample (`FlightComputer::phase_b_sample`, paper Sect. 3.2): the engine
/// and side-jet command for the next interval. Constant work.
///
/// Status: `OK`; `INVALID_ARGUMENT` naming the measurement field; `NULL_POINTER`.
///
/// # Safety
/// `fc` must be a live handle, `m` must point to a readable `GncMeasurement` and `out` to
/// writable memory for a `GncPhaseBOutput`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_fc_phase_b_sample(
    fc: *mut GncFlightComputer,
    m: *const GncMeasurement,
    out: *mut GncPhaseBOutput,
) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY (handle, read): the caller's contract; NULL and alignment are checked.
        let m = unsafe { read(m, "m") }?.to_rust();
        let fc = unsafe { handle(fc) }?;
        let cmd = fc.phase_b_sample(&m).map_err(|e| Failure::gnc("m.", &e))?;
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, GncPhaseBOutput::from(cmd)) };
        Ok(())
    })
}

/// One control cycle at time `t` (`FlightComputer::control_cycle`, paper Eqs. 21-25): the
/// attitude command of phase (a) (`phase_b` = 0) or vertical (`phase_b` = 1), the adaptive
/// torque and its PWM pulse. Constant work. As in gnc-core, a non-finite measurement gives no
/// torque and no pulse rather than an error.
///
/// Status: `OK`; `INVALID_ARGUMENT` for `phase_b` other than 0 or 1, or naming `t` (not
/// finite, outside [0, 1e7] s or before the last call's; the flight computer unchanged);
/// `NULL_POINTER`.
///
/// # Safety
/// `fc` must be a live handle, `m` must point to a readable `GncMeasurement` and `out` to
/// writable memory for a `GncControlOutput`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gnc_fc_control_cycle(
    fc: *mut GncFlightComputer,
    t: f64,
    m: *const GncMeasurement,
    phase_b: u8,
    out: *mut GncControlOutput,
) -> GncStatus {
    guarded(|| {
        check_pointer(out.cast_const(), "out")?;
        // SAFETY (handle, read): the caller's contract; NULL and alignment are checked.
        let m = unsafe { read(m, "m") }?.to_rust();
        let fc = unsafe { handle(fc) }?;
        let phase_b = match phase_b {
            0 => false,
            1 => true,
            other => {
                return Err(Failure::invalid(
                    "phase_b",
                    format!("invalid argument `phase_b` = {other}: must be 0 or 1"),
                ));
            }
        };
        check_time(fc, t)?;
        let output = GncControlOutput::from(fc.control_cycle(t, &m, phase_b));
        // SAFETY: checked; the caller's contract.
        unsafe { write(out, output) };
        Ok(())
    })
}

/// The name of a `GncMainRule` value (`"6a"` ... `"6d"`, gnc-core's and the log's), `"unknown"`
/// for any other value. A static string.
#[unsafe(no_mangle)]
pub extern "C" fn gnc_main_rule_name(rule: u32) -> *const c_char {
    let name = match rule {
        0 => c"6a",
        1 => c"6b",
        2 => c"6c",
        3 => c"6d",
        _ => c"unknown",
    };
    name.as_ptr()
}

/// The name of a `GncJetRule` value (`"5a"`, `"5a_rate_gate"`, `"5b"`, `"5c"`, `"5d"`,
/// `"fallback"`, `"terminal_inhibit"`), `"unknown"` for any other value. A static string.
#[unsafe(no_mangle)]
pub extern "C" fn gnc_jet_rule_name(rule: u32) -> *const c_char {
    let name = match rule {
        0 => c"5a",
        1 => c"5a_rate_gate",
        2 => c"5b",
        3 => c"5c",
        4 => c"5d",
        5 => c"fallback",
        6 => c"terminal_inhibit",
        _ => c"unknown",
    };
    name.as_ptr()
}

/// The name of a `GncJets` value (`"attitude"`, `"translation"`, `"split"`, `"off"`), `"unknown"`
/// for any other value. A static string.
#[unsafe(no_mangle)]
pub extern "C" fn gnc_jets_name(jets: u32) -> *const c_char {
    let name = match jets {
        0 => c"attitude",
        1 => c"translation",
        2 => c"split",
        3 => c"off",
        _ => c"unknown",
    };
    name.as_ptr()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::ffi::CStr;

    fn text(p: *const c_char) -> &'static str {
        // SAFETY: the name functions return static C strings.
        unsafe { CStr::from_ptr(p) }.to_str().unwrap()
    }

    #[test]
    fn names_are_gnc_cores() {
        use MainEngineRule::*;
        for r in [Rule6a, Rule6b, Rule6c, Rule6d] {
            assert_eq!(text(gnc_main_rule_name(GncMainRule::from(r) as u32)), r.name());
        }
        use JetRule::*;
        for r in [Rule5a, Rule5aRateGate, Rule5b, Rule5c, Rule5d, Fallback, TerminalInhibit] {
            assert_eq!(text(gnc_jet_rule_name(GncJetRule::from(r) as u32)), r.name());
        }
        for j in [
            JetAllocation::Attitude,
            JetAllocation::Translation { direction: 1.0 },
            JetAllocation::Split { attitude_fraction: 0.5, direction: -1.0 },
            JetAllocation::Off,
        ] {
            assert_eq!(text(gnc_jets_name(GncJets::from(j) as u32)), j.name());
        }
        assert_eq!(
            [text(gnc_main_rule_name(4)), text(gnc_jet_rule_name(7)), text(gnc_jets_name(4))],
            ["unknown"; 3]
        );
    }
}
