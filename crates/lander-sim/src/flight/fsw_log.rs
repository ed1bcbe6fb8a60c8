//! Software-in-the-loop log of the flight computer: every call of one run, in order, with its
//! inputs and outputs, and a replay that feeds the recorded inputs to a fresh flight computer
//! and checks every output bit for bit.
//!
//! The text format (`fsw_log_<I>.csv`, [`write_fsw_log`]):
//!
//! - `#` lines first: a title, the run it records, then one `#param,<name>,<value>` line per
//!   parameter of the flight computer ([`PARAMS`], names as the configuration sections spell
//!   them: `phase_a.flat.tolerance`, `vehicle.thrust`, ...);
//! - the header line of [`COLUMNS`], then one line per call. `kind` is `phase_a`, `phase_b` or
//!   `control`; `t`, the measurement (`r` ... `mass`) and `phase_b` (0 or 1) are the inputs;
//!   `status` is `ok` or the error (`invalid_argument`, `no_convergence`, `diverged`); the
//!   columns of the other kinds of call are empty.
//!
//! Every f64 is written in Rust's shortest round-trip decimal form (`{}`: no exponent, `inf`,
//! `-inf`, `NaN`), which C's `strtod` and Rust's `str::parse` read back to the same bits.
//! Names are gnc-core's ([`gnc_core::GuidanceError::code`], [`gnc_core::MainEngineRule::name`],
//! [`gnc_core::JetRule::name`], [`gnc_core::JetAllocation::name`]), and a jet allocation is
//! flattened as in the C interface ([`gnc_core::JetAllocation::attitude_fraction`],
//! [`gnc_core::JetAllocation::direction`]).

use std::fmt::Write as _;
use std::io::{self, Write};

use gnc_core::{
    BangOffBangCommand, FlightComputer, FlightComputerParams, GncError, GuidanceError, GuidanceLaw,
    IgnitionDecision, IgnitionReason, SiteTarget,
};
use gnc_core::{ControlOutput, PhaseASample};

use crate::flight::computer::Measurement;

/// First line of a log of format 1: no accelerometer samples, the 36 columns before
/// `specific_force` (every log of a flight computer without thrust estimation; the C program
/// `examples/c/replay.c` reads this format).
pub const TITLE: &str = "# gnc-core flight-software log, format 1";

/// First line of a log of format 2: format 1 with the `accelerometer` calls of a flight
/// computer that estimates its thrust ([`FlightComputer::accelerometer_sample`]), their input
/// in the last column, `specific_force`.
pub const TITLE_2: &str = "# gnc-core flight-software log, format 2";

/// First line of a log of format 3: format 2 with a landing site (model §13): `#site` lines
/// after the `#param` lines, and the `coast` and `coast_control` calls of the coast before
/// ignition ([`FlightComputer::coast_sample`], [`FlightComputer::coast_control_cycle`]), their
/// outputs in the last four columns.
pub const TITLE_3: &str = "# gnc-core flight-software log, format 3";

/// First line of a log of format 4, what a flight with a landing site writes: format 3 with the
/// problem each phase (a) sample's solution solves in the last column, `a_problem`
/// ([`gnc_core::PhaseAProblem::name`]: `site`, `free_range`, `raise`). A log of format 3 still
/// replays (its 41 columns are checked).
pub const TITLE_4: &str = "# gnc-core flight-software log, format 4";

/// Columns of format 1: the first 36.
pub const FORMAT_1_COLUMNS: usize = 36;

/// Columns of format 2: the first 37.
pub const FORMAT_2_COLUMNS: usize = 37;

/// Columns of format 3: the first 41.
pub const FORMAT_3_COLUMNS: usize = 41;

/// Prefix of a landing-site parameter line (format 3).
const SITE_PREFIX: &str = "#site,";

/// The leading columns that are the inputs of a call (`kind` ... `phase_b`).
const INPUT_COLUMNS: usize = 10;

/// Prefix of a parameter line.
const PARAM_PREFIX: &str = "#param,";

/// The columns of a log line, in order.
pub const COLUMNS: [&str; 42] = [
    "kind",
    "t",
    "r",
    "xi",
    "v_r",
    "v_t",
    "psi",
    "psi_dot",
    "mass",
    "phase_b",
    "status",
    "a_sample",
    "a_t_k",
    "a_xi_k",
    "a_t_go",
    "a_lambda1",
    "a_lambda3",
    "a_iterations",
    "a_evaluations",
    "a_residual",
    "b_engine_on",
    "b_main_rule",
    "b_jets",
    "b_attitude_fraction",
    "b_direction",
    "b_jet_rule",
    "b_v_e1",
    "b_v_ef",
    "b_r11",
    "b_eta_m",
    "c_psi_c",
    "c_psi_c_dot",
    "c_psi_c_ddot",
    "c_torque",
    "c_on_time",
    "c_sign",
    "specific_force",
    "i_decision",
    "i_reason",
    "i_time",
    "i_excess",
    "a_problem",
];

/// The type of a log column's values (an empty cell is a value of none).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ColumnType {
    /// f64.
    Float,
    /// An integer (counts, flags 0/1, a pulse's sign).
    Int,
    /// A name (`kind`, `status`, the rules and the jet allocation).
    Text,
}

/// The type of each column of [`COLUMNS`], in order.
pub const COLUMN_TYPES: [ColumnType; 42] = {
    use ColumnType::{Float as F, Int as I, Text as T};
    [
        T, F, F, F, F, F, F, F, F, I, T, T, F, F, F, F, F, I, I, F, I, T, T, F, F, T, F, F, F, F, F, F, F, F,
        F, I, F, T, T, F, F, T,
    ]
};

/// One cell of a log line: a value of its column's [`ColumnType`], or nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LogCell {
    /// A float.
    F64(f64),
    /// An integer.
    Int(i64),
    /// A name.
    Text(&'static str),
    /// No value (a column of another kind of call).
    Empty,
}

/// The log as a table: one row of [`COLUMNS`] per call, in order (the lines of
/// [`write_fsw_log`], every column of format 4, as values).
pub fn log_rows(log: &FswLog) -> impl Iterator<Item = [LogCell; COLUMNS.len()]> + '_ {
    log.calls.iter().map(|c| c.cells().map(LogCell::from))
}

impl From<Cell> for LogCell {
    fn from(c: Cell) -> Self {
        match c {
            Cell::F64(x) => LogCell::F64(x),
            Cell::Int(i) => LogCell::Int(i),
            Cell::Text(s) => LogCell::Text(s),
            Cell::Empty => LogCell::Empty,
        }
    }
}

/// One call of the flight computer, with what it was given and what it returned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum FswCall {
    /// [`FlightComputer::phase_a_sample`] at time `t`.
    PhaseA {
        /// Time, s.
        t: f64,
        /// The measurement.
        m: Measurement,
        /// What it returned.
        result: Result<PhaseASample, GuidanceError>,
    },
    /// [`FlightComputer::phase_b_sample_at`] at time `t`.
    PhaseB {
        /// Time, s (an input of the call with a landing site, model §13.5).
        t: f64,
        /// The measurement.
        m: Measurement,
        /// What it returned.
        result: Result<BangOffBangCommand, GncError>,
    },
    /// [`FlightComputer::control_cycle`] at time `t`.
    Control {
        /// Time, s.
        t: f64,
        /// The measurement.
        m: Measurement,
        /// The phase flag of the call.
        phase_b: bool,
        /// What it returned.
        output: ControlOutput,
    },
    /// [`FlightComputer::accelerometer_sample`] at time `t` (no output: it updates the thrust
    /// estimate, which the later calls' outputs show).
    Accelerometer {
        /// Time, s (not an input of the call; recorded for the reader).
        t: f64,
        /// The measurement.
        m: Measurement,
        /// The specific force along x_b, m/s^2.
        specific_force: f64,
    },
    /// [`FlightComputer::coast_sample`] at time `t` (with a landing site).
    Coast {
        /// Time, s.
        t: f64,
        /// The measurement.
        m: Measurement,
        /// What it returned.
        result: Result<IgnitionDecision, GncError>,
    },
    /// [`FlightComputer::coast_control_cycle`] at time `t` (with a landing site).
    CoastControl {
        /// Time, s.
        t: f64,
        /// The measurement.
        m: Measurement,
        /// What it returned.
        output: ControlOutput,
    },
}

/// The calls of one run and the parameters of the flight computer that made them.
#[derive(Debug, Clone, PartialEq)]
pub struct FswLog {
    /// What was flown, one line of text (written as a `#` line).
    pub source: String,
    /// The flight computer's parameters.
    pub params: FlightComputerParams,
    /// Its landing site, if any ([`FlightComputer::with_site`]).
    pub site: Option<SiteTarget>,
    /// Every call, in order.
    pub calls: Vec<FswCall>,
}

/// One cell of a log line.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Cell {
    F64(f64),
    Int(i64),
    Text(&'static str),
    Empty,
}

/// Which entry point of the flight computer a call is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FswKind {
    /// [`FlightComputer::phase_a_sample`].
    PhaseA,
    /// [`FlightComputer::phase_b_sample_at`].
    PhaseB,
    /// [`FlightComputer::control_cycle`].
    Control,
    /// [`FlightComputer::accelerometer_sample`].
    Accelerometer,
    /// [`FlightComputer::coast_sample`].
    Coast,
    /// [`FlightComputer::coast_control_cycle`].
    CoastControl,
}

/// Every entry point, in the order of [`ReplaySummary::calls`].
const KINDS: [FswKind; 6] = [
    FswKind::PhaseA,
    FswKind::PhaseB,
    FswKind::Control,
    FswKind::Accelerometer,
    FswKind::Coast,
    FswKind::CoastControl,
];

/// What one call was given: its kind, time, measurement and phase flag.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FswInput {
    /// The entry point.
    pub kind: FswKind,
    /// Time, s.
    pub t: f64,
    /// The measurement.
    pub m: Measurement,
    /// The phase flag (false for phase (a) samples, true for phase (b) samples).
    pub phase_b: bool,
    /// The accelerometer's specific force, m/s^2 (accelerometer samples; 0 for the others).
    pub specific_force: f64,
}

impl FswInput {
    /// Makes this call on `fc` and returns it with the outputs of `fc`.
    pub fn call(&self, fc: &mut FlightComputer) -> FswCall {
        let FswInput { kind, t, m, phase_b, specific_force } = *self;
        match kind {
            FswKind::PhaseA => FswCall::PhaseA { t, m, result: fc.phase_a_sample(t, &m) },
            FswKind::PhaseB => FswCall::PhaseB { t, m, result: fc.phase_b_sample_at(t, &m) },
            FswKind::Control => FswCall::Control { t, m, phase_b, output: fc.control_cycle(t, &m, phase_b) },
            FswKind::Accelerometer => {
                fc.accelerometer_sample(specific_force, &m);
                FswCall::Accelerometer { t, m, specific_force }
            }
            FswKind::Coast => FswCall::Coast { t, m, result: fc.coast_sample(t, &m) },
            FswKind::CoastControl => FswCall::CoastControl { t, m, output: fc.coast_control_cycle(t, &m) },
        }
    }
}

impl FswCall {
    /// The inputs of this call.
    pub fn input(&self) -> FswInput {
        match *self {
            FswCall::PhaseA { t, m, .. } => {
                FswInput { kind: FswKind::PhaseA, t, m, phase_b: false, specific_force: 0.0 }
            }
            FswCall::PhaseB { t, m, .. } => {
                FswInput { kind: FswKind::PhaseB, t, m, phase_b: true, specific_force: 0.0 }
            }
            FswCall::Control { t, m, phase_b, .. } => {
                FswInput { kind: FswKind::Control, t, m, phase_b, specific_force: 0.0 }
            }
            FswCall::Accelerometer { t, m, specific_force } => {
                FswInput { kind: FswKind::Accelerometer, t, m, phase_b: false, specific_force }
            }
            FswCall::Coast { t, m, .. } => {
                FswInput { kind: FswKind::Coast, t, m, phase_b: false, specific_force: 0.0 }
            }
            FswCall::CoastControl { t, m, .. } => {
                FswInput { kind: FswKind::CoastControl, t, m, phase_b: false, specific_force: 0.0 }
            }
        }
    }

    fn cells(&self) -> [Cell; COLUMNS.len()] {
        let mut c = [Cell::Empty; COLUMNS.len()];
        let FswInput { kind, t, m, phase_b, .. } = self.input();
        c[0] = Cell::Text(kind_name(kind));
        c[1] = Cell::F64(t);
        for (cell, v) in c[2..9].iter_mut().zip([m.r, m.xi, m.v_r, m.v_t, m.psi, m.psi_dot, m.mass]) {
            *cell = Cell::F64(v);
        }
        c[9] = Cell::Int(i64::from(phase_b));
        c[10] = Cell::Text("ok");
        match self {
            FswCall::PhaseA { result, .. } => phase_a_cells(&mut c, result),
            FswCall::PhaseB { result: Ok(cmd), .. } => phase_b_cells(&mut c, cmd),
            FswCall::PhaseB { result: Err(_), .. } => c[10] = Cell::Text("invalid_argument"),
            FswCall::Control { output, .. } => control_cells(&mut c, output),
            FswCall::Accelerometer { specific_force, .. } => c[36] = Cell::F64(*specific_force),
            FswCall::Coast { result: Ok(d), .. } => coast_cells(&mut c, d),
            FswCall::Coast { result: Err(_), .. } => c[10] = Cell::Text("invalid_argument"),
            FswCall::CoastControl { output, .. } => control_cells(&mut c, output),
        }
        c
    }
}

fn phase_a_cells(c: &mut [Cell; COLUMNS.len()], result: &Result<PhaseASample, GuidanceError>) {
    let (sample, active) = match result {
        Ok(PhaseASample::Solved(a)) => ("solved", a),
        Ok(PhaseASample::Kept(a)) => ("kept", a),
        // A mid-course coast: no solution.
        Ok(PhaseASample::Coast) => {
            c[11] = Cell::Text("coast");
            return;
        }
        Err(e) => {
            c[10] = Cell::Text(e.code());
            if let GuidanceError::NoConvergence { iterations, evaluations, residual } = *e {
                c[17] = Cell::Int(i64::from(iterations));
                c[18] = Cell::Int(i64::from(evaluations));
                c[19] = Cell::F64(residual);
            }
            return;
        }
    };
    let s = &active.solution;
    let flat = s.as_flat();
    c[11] = Cell::Text(sample);
    c[12] = Cell::F64(active.t_k);
    c[13] = Cell::F64(active.xi_k);
    c[14] = Cell::F64(s.t_go());
    c[15] = flat.map_or(Cell::Empty, |f| Cell::F64(f.lambda1));
    c[16] = flat.map_or(Cell::Empty, |f| Cell::F64(f.lambda3));
    c[17] = Cell::Int(i64::from(s.iterations()));
    c[18] = Cell::Int(i64::from(s.evaluations()));
    c[19] = flat.map_or(Cell::Empty, |f| Cell::F64(f.residual));
    c[41] = Cell::Text(s.problem().name());
}

/// The `kind` text of an entry point.
fn kind_name(kind: FswKind) -> &'static str {
    match kind {
        FswKind::PhaseA => "phase_a",
        FswKind::PhaseB => "phase_b",
        FswKind::Control => "control",
        FswKind::Accelerometer => "accelerometer",
        FswKind::Coast => "coast",
        FswKind::CoastControl => "coast_control",
    }
}

/// A coast sample's decision: `coast`, `ignite` (with its rule: `site_in_reach`,
/// `latest_ignition`, `coast_limit`, `raise`), `unreachable`; the ignition time and the site's distance
/// beyond the reach.
fn coast_cells(c: &mut [Cell; COLUMNS.len()], d: &IgnitionDecision) {
    match *d {
        IgnitionDecision::Coast => c[37] = Cell::Text("coast"),
        IgnitionDecision::IgniteAt { time, reason, excess_m } => {
            c[37] = Cell::Text("ignite");
            c[38] = Cell::Text(match reason {
                IgnitionReason::SiteInReach => "site_in_reach",
                IgnitionReason::LatestIgnition => "latest_ignition",
                IgnitionReason::CoastLimit => "coast_limit",
                IgnitionReason::Raise => "raise",
            });
            c[39] = Cell::F64(time);
            c[40] = Cell::F64(excess_m);
        }
        IgnitionDecision::Unreachable { excess_m } => {
            c[37] = Cell::Text("unreachable");
            c[40] = Cell::F64(excess_m);
        }
    }
}

fn phase_b_cells(c: &mut [Cell; COLUMNS.len()], cmd: &BangOffBangCommand) {
    c[20] = Cell::Int(i64::from(cmd.main_engine_on));
    c[21] = Cell::Text(cmd.main_rule.name());
    c[22] = Cell::Text(cmd.jets.name());
    c[23] = Cell::F64(cmd.jets.attitude_fraction());
    c[24] = Cell::F64(cmd.jets.direction());
    c[25] = Cell::Text(cmd.jet_rule.name());
    c[26] = Cell::F64(cmd.v_e1);
    c[27] = Cell::F64(cmd.v_ef);
    c[28] = Cell::F64(cmd.r11);
    c[29] = Cell::F64(cmd.eta_m);
}

fn control_cells(c: &mut [Cell; COLUMNS.len()], out: &ControlOutput) {
    c[30] = Cell::F64(out.command.psi);
    c[31] = Cell::F64(out.command.psi_dot);
    c[32] = Cell::F64(out.command.psi_ddot);
    c[33] = Cell::F64(out.torque);
    c[34] = Cell::F64(out.pulse.on_time);
    c[35] = Cell::Int(i64::from(out.pulse.sign));
}

fn push_cell(line: &mut String, cell: Cell) {
    match cell {
        Cell::F64(x) => write!(line, "{x}").expect("writing to a String"),
        Cell::Int(i) => write!(line, "{i}").expect("writing to a String"),
        Cell::Text(s) => line.push_str(s),
        Cell::Empty => {}
    }
}

/// A parameter of the flight computer as the log writes and reads it.
pub struct Param {
    /// Its name: the configuration section and field (`phase_b.pad_lever`).
    pub name: &'static str,
    /// Its value as text.
    pub get: fn(&FlightComputerParams) -> String,
    /// Sets it from text; the error says why the text is not a value.
    pub set: fn(&mut FlightComputerParams, &str) -> Result<(), String>,
    /// Written only when it differs from its default, and its default when a log does not
    /// give it: the parameters added after format 1 (the error model's flight-software side),
    /// so that a log of a flight computer that does not use them stays what it was.
    pub optional: bool,
}

macro_rules! param {
    ($name:literal, $($field:ident).+) => {
        Param {
            name: $name,
            get: |p| p.$($field).+.to_string(),
            set: |p, v| {
                p.$($field).+ = v.parse().map_err(|e| format!("`{v}`: {e}"))?;
                Ok(())
            },
            optional: false,
        }
    };
    (optional $name:literal, $($field:ident).+) => {
        Param { optional: true, ..param!($name, $($field).+) }
    };
}

/// Every parameter of [`FlightComputerParams`], in the order of the log.
pub static PARAMS: &[Param] = &[
    param!("phase_a.hover_altitude", phase_a.hover_altitude),
    param!("phase_a.dt", phase_a.dt),
    Param {
        name: "phase_a.guidance",
        get: |p| match p.phase_a.guidance {
            GuidanceLaw::Flat => "flat".to_string(),
            GuidanceLaw::Optimal => "optimal".to_string(),
        },
        set: |p, v| match v {
            "flat" => {
                p.phase_a.guidance = GuidanceLaw::Flat;
                Ok(())
            }
            "optimal" => {
                p.phase_a.guidance = GuidanceLaw::Optimal;
                Ok(())
            }
            other => Err(format!("`{other}`: not a phase (a) law (flat, optimal)")),
        },
        optional: false,
    },
    param!("phase_a.flat.theta0_guess_deg", phase_a.flat.theta0_guess_deg),
    param!("phase_a.flat.thetaf_guess_deg", phase_a.flat.thetaf_guess_deg),
    param!("phase_a.flat.tolerance", phase_a.flat.tolerance),
    param!("phase_a.flat.max_iterations", phase_a.flat.max_iterations),
    param!("phase_b.dt", phase_b.dt),
    param!("phase_b.v_r_threshold", phase_b.v_r_threshold),
    param!("phase_b.r11_attitude", phase_b.r11_attitude),
    param!("phase_b.r11_vertical", phase_b.r11_vertical),
    param!("phase_b.v_t_rel_tolerance", phase_b.v_t_rel_tolerance),
    param!("phase_b.rate_gate_deg_s", phase_b.rate_gate_deg_s),
    param!("phase_b.surface_relative_eta", phase_b.surface_relative_eta),
    param!("phase_b.pad_lever", phase_b.pad_lever),
    param!("phase_b.v_r_guard", phase_b.v_r_guard),
    param!("phase_b.terminal_jet_horizon", phase_b.terminal_jet_horizon),
    param!("control.damping", control.damping),
    param!("control.natural_frequency", control.natural_frequency),
    param!("control.gamma", control.gamma),
    param!("control.inertia_estimate_factor", control.inertia_estimate_factor),
    param!("control.inertia_rate_estimate", control.inertia_rate_estimate),
    param!("control.freeze_adaptation_when_saturated", control.freeze_adaptation_when_saturated),
    param!("pwm.duty_cycle", pwm.duty_cycle),
    param!("pwm.min_on_time", pwm.min_on_time),
    param!("vehicle.thrust", vehicle.thrust),
    param!("vehicle.main_exhaust_velocity", vehicle.main_exhaust_velocity),
    param!("vehicle.inertia_zz", vehicle.inertia_zz),
    param!("vehicle.diameter", vehicle.diameter),
    param!("vehicle.cm_height", vehicle.cm_height),
    param!("vehicle.jet_thrust", vehicle.jet_thrust),
    param!("vehicle.jet_blowdown_time", vehicle.jet_blowdown_time),
    param!("moon.mu", moon.mu),
    param!("moon.radius", moon.radius),
    param!("moon.rotation_rate", moon.rotation_rate),
    param!(optional "phase_b.ignition_delay", phase_b.ignition_delay),
    param!(optional "phase_b.shutdown_delay", phase_b.shutdown_delay),
    param!(optional "phase_b.knowledge.sigmas", phase_b.knowledge.sigmas),
    param!(optional "phase_b.knowledge.altitude", phase_b.knowledge.altitude),
    param!(optional "phase_b.knowledge.altitude_rel", phase_b.knowledge.altitude_rel),
    param!(optional "phase_b.knowledge.velocity", phase_b.knowledge.velocity),
    param!(optional "phase_b.knowledge.velocity_rel", phase_b.knowledge.velocity_rel),
    param!(optional "phase_b.knowledge.delay", phase_b.knowledge.delay),
    param!(optional "phase_b.knowledge.min_window", phase_b.knowledge.min_window),
    param!(optional "phase_b.knowledge.final_coast", phase_b.knowledge.final_coast),
    param!(optional "thrust_estimation.time_constant", thrust_estimation.time_constant),
    param!(optional "delay_estimation.enabled", delay_estimation.enabled),
    param!(optional "delay_estimation.prior_weight", delay_estimation.prior_weight),
    param!(optional "control.inertia_estimate_min", control.inertia_estimate_min),
    param!(optional "control.inertia_estimate_max", control.inertia_estimate_max),
    param!(optional "vehicle.mass", vehicle.mass),
];

/// A landing-site parameter of the flight computer as the log writes and reads it (format 3;
/// the site laws' own settings are their defaults, as the configuration builds them).
pub struct SiteParam {
    /// Its name: the field of [`SiteTarget`] (`site.xi_0`, `hold.max_speed_m_s`, ...).
    pub name: &'static str,
    /// Its value as text.
    pub get: fn(&SiteTarget) -> String,
    /// Sets it from text; the error says why the text is not a value.
    pub set: fn(&mut SiteTarget, &str) -> Result<(), String>,
}

macro_rules! site_param {
    ($name:literal, $($field:ident).+) => {
        SiteParam {
            name: $name,
            get: |p| p.$($field).+.to_string(),
            set: |p, v| {
                p.$($field).+ = v.parse().map_err(|e| format!("`{v}`: {e}"))?;
                Ok(())
            },
        }
    };
}

/// Every parameter of a [`SiteTarget`], in the order of the log.
pub static SITE_PARAMS: &[SiteParam] = &[
    site_param!("site.xi_0", site.xi_0),
    site_param!("site.rate", site.rate),
    site_param!("horizon", horizon),
    site_param!("hold.time_constant_s", hold.time_constant_s),
    site_param!("hold.max_speed_m_s", hold.max_speed_m_s),
    site_param!("hold.taper_altitude_m", hold.taper_altitude_m),
    site_param!("hold.touchdown_altitude_m", hold.touchdown_altitude_m),
    site_param!("hold.capture_radius_m", hold.capture_radius_m),
    site_param!("hold.hover_altitude_m", hold.hover_altitude_m),
    site_param!("hold.hover_speed_m_s", hold.hover_speed_m_s),
    site_param!("hold.hover_braking_m_s2", hold.hover_braking_m_s2),
    site_param!("hold.hover_range_m", hold.hover_range_m),
    site_param!("hold.hover_release_m", hold.hover_release_m),
    site_param!("hold.hover_limit_s", hold.hover_limit_s),
    site_param!("along_track.fix_noise_m", along_track.fix_noise_m),
    site_param!("along_track.velocity_noise_m_s", along_track.velocity_noise_m_s),
    site_param!("along_track.initial_error_m", along_track.initial_error_m),
    site_param!("ignition.margin_m", ignition.margin_m),
    site_param!("ignition.floor_altitude_m", ignition.floor_altitude_m),
    site_param!("ignition.max_coast_s", ignition.max_coast_s),
    site_param!("ignition.coast_rate_m_s", ignition.coast_rate_m_s),
    site_param!("ignition.max_beyond_m", ignition.max_beyond_m),
    site_param!("ignition.max_short_m", ignition.max_short_m),
    site_param!("ignition.recoast.check_s", ignition.recoast.check_s),
    site_param!("ignition.recoast.threshold_m", ignition.recoast.threshold_m),
    site_param!("ignition.recoast.margin_m", ignition.recoast.margin_m),
    site_param!("ignition.recoast.max_short_m", ignition.recoast.max_short_m),
    site_param!("ignition.raise_burn.max_s", ignition.raise_burn.max_s),
    site_param!("ignition.raise_burn.end_v_r_m_s", ignition.raise_burn.end_v_r_m_s),
];

impl FswLog {
    /// An empty log of the flight computer built with `params`, and its landing site.
    pub fn new(source: String, params: FlightComputerParams, site: Option<SiteTarget>) -> Self {
        FswLog { source, params, site, calls: Vec::with_capacity(4096) }
    }

    /// Appends a call.
    pub fn push(&mut self, call: FswCall) {
        self.calls.push(call);
    }
}

/// Writes `log` in the format of this module (module documentation).
pub fn write_fsw_log<W: Write>(out: &mut W, log: &FswLog) -> io::Result<()> {
    let format_2 = log.calls.iter().any(|c| matches!(c, FswCall::Accelerometer { .. }));
    let (title, columns) = match (log.site.is_some(), format_2) {
        (true, _) => (TITLE_4, COLUMNS.len()),
        (false, true) => (TITLE_2, FORMAT_2_COLUMNS),
        (false, false) => (TITLE, FORMAT_1_COLUMNS),
    };
    writeln!(out, "{title}")?;
    writeln!(out, "# {}", log.source)?;
    writeln!(out, "# f64 values: shortest round-trip decimal (strtod reads them back exactly)")?;
    let defaults = FlightComputerParams::default();
    for p in PARAMS {
        let value = (p.get)(&log.params);
        if !p.optional || value != (p.get)(&defaults) {
            writeln!(out, "{PARAM_PREFIX}{},{value}", p.name)?;
        }
    }
    if let Some(site) = &log.site {
        for p in SITE_PARAMS {
            writeln!(out, "{SITE_PREFIX}{},{}", p.name, (p.get)(site))?;
        }
    }
    writeln!(out, "{}", COLUMNS[..columns].join(","))?;
    let mut line = String::with_capacity(512);
    for call in &log.calls {
        line.clear();
        for (i, cell) in call.cells().into_iter().take(columns).enumerate() {
            if i > 0 {
                line.push(',');
            }
            push_cell(&mut line, cell);
        }
        line.push('\n');
        out.write_all(line.as_bytes())?;
    }
    Ok(())
}

/// What a replay checked.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct ReplaySummary {
    /// Parameters read.
    pub params: usize,
    /// Calls replayed: phase (a) samples, phase (b) samples, control cycles, accelerometer
    /// samples, coast samples, coast control cycles.
    pub calls: [usize; 6],
    /// Output values compared (every non-empty output cell of every call, bit for bit).
    pub values: usize,
}

/// The recorded inputs of one log line.
fn parse_inputs(cells: &[&str]) -> Result<FswInput, String> {
    let f = |i: usize| {
        cells[i].parse::<f64>().map_err(|e| format!("column `{}`: `{}`: {e}", COLUMNS[i], cells[i]))
    };
    let kind = KINDS.into_iter().find(|k| kind_name(*k) == cells[0]).ok_or(format!(
        "column `kind`: `{}` is not phase_a, phase_b, control, accelerometer, coast or coast_control",
        cells[0]
    ))?;
    let m =
        Measurement { r: f(2)?, xi: f(3)?, v_r: f(4)?, v_t: f(5)?, psi: f(6)?, psi_dot: f(7)?, mass: f(8)? };
    let phase_b = match cells[9] {
        "0" => false,
        "1" => true,
        other => return Err(format!("column `phase_b`: `{other}` is not 0 or 1")),
    };
    let specific_force = if kind == FswKind::Accelerometer {
        if cells.len() <= FORMAT_1_COLUMNS {
            return Err("an accelerometer call in a log of format 1 (no `specific_force` column)".into());
        }
        f(FORMAT_1_COLUMNS)?
    } else {
        0.0
    };
    Ok(FswInput { kind, t: f(1)?, m, phase_b, specific_force })
}

/// Whether the recorded text of a cell is `fresh`, bit for bit for a float.
fn same_cell(recorded: &str, fresh: Cell) -> bool {
    match fresh {
        Cell::F64(x) => recorded.parse::<f64>().is_ok_and(|r| r.to_bits() == x.to_bits()),
        Cell::Int(i) => recorded.parse::<i64>() == Ok(i),
        Cell::Text(s) => recorded == s,
        Cell::Empty => recorded.is_empty(),
    }
}

/// Reads a log written by [`write_fsw_log`], builds a fresh flight computer from its
/// parameters, feeds it every recorded call's inputs in order, and checks that every output is
/// the recorded one, bit for bit (`f64::to_bits`). The error names the line and column of the
/// first difference, or what cannot be read.
pub fn replay(text: &str) -> Result<ReplaySummary, String> {
    let mut lines = text.lines().enumerate();
    let mut params = FlightComputerParams::default();
    let mut seen = vec![false; PARAMS.len()];
    let mut site_seen = vec![false; SITE_PARAMS.len()];
    let mut site: Option<SiteTarget> = None;
    let mut summary = ReplaySummary::default();
    let header = loop {
        let Some((n, line)) = lines.next() else { return Err("no header line".into()) };
        if let Some(rest) = line.strip_prefix(PARAM_PREFIX) {
            let (name, value) = rest.split_once(',').ok_or(format!("line {}: no value", n + 1))?;
            let i = PARAMS.iter().position(|p| p.name == name);
            let i = i.ok_or(format!("line {}: unknown parameter `{name}`", n + 1))?;
            (PARAMS[i].set)(&mut params, value).map_err(|e| format!("line {}: `{name}` = {e}", n + 1))?;
            seen[i] = true;
            summary.params += 1;
        } else if let Some(rest) = line.strip_prefix(SITE_PREFIX) {
            let (name, value) = rest.split_once(',').ok_or(format!("line {}: no value", n + 1))?;
            let i = SITE_PARAMS.iter().position(|p| p.name == name);
            let i = i.ok_or(format!("line {}: unknown site parameter `{name}`", n + 1))?;
            let target = site.get_or_insert_with(crate::flight::computer::site_template);
            (SITE_PARAMS[i].set)(target, value).map_err(|e| format!("line {}: `{name}` = {e}", n + 1))?;
            site_seen[i] = true;
            summary.params += 1;
        } else if !line.starts_with('#') {
            break line;
        }
    };
    if let Some(i) = seen.iter().zip(PARAMS).position(|(s, p)| !s && !p.optional) {
        return Err(format!("parameter `{}` is missing", PARAMS[i].name));
    }
    if site.is_some()
        && let Some(i) = site_seen.iter().position(|s| !s)
    {
        return Err(format!("site parameter `{}` is missing", SITE_PARAMS[i].name));
    }
    let columns = [FORMAT_1_COLUMNS, FORMAT_2_COLUMNS, FORMAT_3_COLUMNS, COLUMNS.len()]
        .into_iter()
        .find(|&n| header == COLUMNS[..n].join(","))
        .ok_or(format!("the header is not the columns of format 1, 2, 3 or 4: `{header}`"))?;
    let mut fc = FlightComputer::new(&params).map_err(|e| format!("the parameters: {e}"))?;
    if let Some(target) = site {
        fc = fc.with_site(target).map_err(|e| format!("the site parameters: {e}"))?;
    }
    for (n, line) in lines {
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != columns {
            return Err(format!("line {}: {} cells, not {columns}", n + 1, cells.len()));
        }
        let input = parse_inputs(&cells).map_err(|e| format!("line {}: {e}", n + 1))?;
        let fresh = input.call(&mut fc);
        for (i, cell) in fresh.cells().into_iter().take(columns).enumerate() {
            if !same_cell(cells[i], cell) {
                let mut replayed = String::new();
                push_cell(&mut replayed, cell);
                return Err(format!(
                    "line {}: column `{}` recorded `{}`, replayed `{replayed}`",
                    n + 1,
                    COLUMNS[i],
                    cells[i]
                ));
            }
        }
        summary.values += fresh.cells()[INPUT_COLUMNS..columns]
            .iter()
            .enumerate()
            .filter(|(j, c)| **c != Cell::Empty && INPUT_COLUMNS + j != FORMAT_2_COLUMNS - 1)
            .count();
        summary.calls[input.kind as usize] += 1;
    }
    Ok(summary)
}
