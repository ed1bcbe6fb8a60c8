//! The per-run and per-step tables (`runs.csv`, `history_<I>.csv`): one definition of their
//! columns, used by the CSV writers here and by the Python bindings.

use std::fmt::Write as _;
use std::io::{self, Write};

use crate::flight::record::{HistoryRow, RunRecord};

/// A value in a table cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// A float; `None` (empty in CSV, NaN in numpy) when the run has no such value.
    Float(Option<f64>),
    /// An integer.
    Int(i64),
    /// A flag.
    Bool(bool),
    /// Text.
    Text(String),
}

/// The kind of a column (what numpy dtype it maps to).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// f64.
    Float,
    /// i64.
    Int,
    /// bool.
    Bool,
    /// str.
    Text,
}

/// A column: name, kind, and how to read it from a row.
pub struct Column<R> {
    /// Column name (CSV header, numpy key).
    pub name: &'static str,
    /// Value kind.
    pub kind: Kind,
    /// Reader.
    pub get: fn(&R) -> Cell,
}

macro_rules! col {
    ($name:literal, Float, |$r:ident| $e:expr) => {
        Column { name: $name, kind: Kind::Float, get: |$r| Cell::Float($e) }
    };
    ($name:literal, Int, |$r:ident| $e:expr) => {
        Column { name: $name, kind: Kind::Int, get: |$r| Cell::Int($e as i64) }
    };
    ($name:literal, Bool, |$r:ident| $e:expr) => {
        Column { name: $name, kind: Kind::Bool, get: |$r| Cell::Bool($e) }
    };
    ($name:literal, Text, |$r:ident| $e:expr) => {
        Column { name: $name, kind: Kind::Text, get: |$r| Cell::Text($e) }
    };
}

/// Columns of `runs.csv`, in order. Units: SI and radians for the initial state; deg and deg/s
/// for tilt and rate at touchdown and phase change.
pub static RUN_COLUMNS: &[Column<RunRecord>] = &[
    col!("index", Int, |r| r.index),
    col!("r0", Float, |r| Some(r.initial.r)),
    col!("xi0", Float, |r| Some(r.initial.xi)),
    col!("v_r0", Float, |r| Some(r.initial.v_r)),
    col!("v_t0", Float, |r| Some(r.initial.v_t)),
    col!("psi0", Float, |r| Some(r.initial.psi)),
    col!("rate0", Float, |r| Some(r.initial.psi_dot)),
    col!("success", Bool, |r| r.success),
    col!("failure", Text, |r| r.failure.as_ref().map(|f| f.code().to_string()).unwrap_or_default()),
    col!("failure_detail", Text, |r| r.failure.as_ref().map(ToString::to_string).unwrap_or_default()),
    col!("time_of_flight_s", Float, |r| r.touchdown.map(|t| t.time_of_flight_s)),
    col!("v_r", Float, |r| r.touchdown.map(|t| t.v_r)),
    col!("v_t_rel", Float, |r| r.touchdown.map(|t| t.v_t_rel)),
    col!("tilt_deg", Float, |r| r.touchdown.map(|t| t.tilt_deg)),
    col!("rate_deg_s", Float, |r| r.touchdown.map(|t| t.rate_deg_s)),
    col!("propellant_kg", Float, |r| Some(r.propellant_kg)),
    col!("pad1_v_r", Float, |r| r.touchdown.map(|t| t.pads[0].v_r)),
    col!("pad1_v_t_rel", Float, |r| r.touchdown.map(|t| t.pads[0].v_t_rel)),
    col!("pad2_v_r", Float, |r| r.touchdown.map(|t| t.pads[1].v_r)),
    col!("pad2_v_t_rel", Float, |r| r.touchdown.map(|t| t.pads[1].v_t_rel)),
    col!("pad3_v_r", Float, |r| r.touchdown.map(|t| t.pads[2].v_r)),
    col!("pad3_v_t_rel", Float, |r| r.touchdown.map(|t| t.pads[2].v_t_rel)),
    col!("pad4_v_r", Float, |r| r.touchdown.map(|t| t.pads[3].v_r)),
    col!("pad4_v_t_rel", Float, |r| r.touchdown.map(|t| t.pads[3].v_t_rel)),
    // From thrust onset: the ignition time is 0 without a site.
    col!("phase_a_duration_s", Float, |r| r.phase_change.map(|p| p.time - r.coast_s.unwrap_or(0.0))),
    col!("phase_change_altitude", Float, |r| r.phase_change.map(|p| p.altitude)),
    col!("phase_change_v_r", Float, |r| r.phase_change.map(|p| p.v_r)),
    col!("phase_change_v_t_rel", Float, |r| r.phase_change.map(|p| p.v_t_rel)),
    col!("phase_change_tilt_deg", Float, |r| r.phase_change.map(|p| p.tilt_deg)),
    col!("end_time_s", Float, |r| Some(r.end_time)),
    col!("jet_propellant_kg", Float, |r| Some(r.jet_propellant_kg)),
    col!("main_burn_time_s", Float, |r| Some(r.main_burn_time)),
    col!("guidance_solves", Int, |r| r.guidance_solves),
    col!("engine_switches", Int, |r| r.engine_switches),
    col!("inertia_estimate", Float, |r| Some(r.inertia_estimate)),
    col!("inertia_rate_estimate", Float, |r| Some(r.inertia_rate_estimate)),
    col!("inertia", Float, |r| Some(r.inertia)),
    col!("guidance_iterations_max", Int, |r| r.guidance_work.iterations_max),
    col!("guidance_evaluations_max", Int, |r| r.guidance_work.evaluations_max),
    col!("guidance_iterations_total", Int, |r| r.guidance_work.iterations_total),
    col!("guidance_evaluations_total", Int, |r| r.guidance_work.evaluations_total),
    // The error model's per-run draws (model §11; 0 without one). SI units, deg for angles.
    col!("err_altitude_bias", Float, |r| Some(r.errors.altitude_bias)),
    col!("err_altitude_bias_rel", Float, |r| Some(r.errors.altitude_bias_rel)),
    col!("err_velocity_bias_r", Float, |r| Some(r.errors.velocity_bias_r)),
    col!("err_velocity_bias_t", Float, |r| Some(r.errors.velocity_bias_t)),
    col!("err_velocity_bias_rel_r", Float, |r| Some(r.errors.velocity_bias_rel_r)),
    col!("err_velocity_bias_rel_t", Float, |r| Some(r.errors.velocity_bias_rel_t)),
    col!("err_attitude_bias_deg", Float, |r| Some(r.errors.attitude_bias.to_degrees())),
    col!("err_rate_bias_deg_s", Float, |r| Some(r.errors.rate_bias.to_degrees())),
    col!("err_mass_bias", Float, |r| Some(r.errors.mass_bias)),
    col!("err_thrust_bias", Float, |r| Some(r.errors.thrust_bias)),
    col!("err_exhaust_velocity_bias", Float, |r| Some(r.errors.exhaust_velocity_bias)),
    col!("err_misalignment_deg", Float, |r| Some(r.errors.misalignment.to_degrees())),
    col!("err_cm_offset", Float, |r| Some(r.errors.cm_offset)),
    col!("err_jet_thrust_bias", Float, |r| Some(r.errors.jet_thrust_bias)),
    col!("err_inertia_bias", Float, |r| Some(r.errors.inertia_bias)),
    col!("err_accelerometer_bias", Float, |r| Some(r.errors.accelerometer_bias)),
    col!("err_accelerometer_bias_rel", Float, |r| Some(r.errors.accelerometer_bias_rel)),
    // Model §12: empty unless the campaign ran with --optimality.
    col!("phase_a_optimal_s", Float, |r| r.phase_a_optimal_s),
    col!("optimality_gap", Float, |r| r.optimality_gap),
    col!("guidance_fallbacks", Int, |r| r.guidance_fallbacks),
    // The engine delays phase (b) predicted with at the end (configured, or identified from the
    // accelerometer with [delay_estimation]), s.
    col!("ignition_delay_estimate", Float, |r| Some(r.ignition_delay_estimate)),
    col!("shutdown_delay_estimate", Float, |r| Some(r.shutdown_delay_estimate)),
    // The envelope bounds a crash missed (model §5), `;`-separated, each named by the column of
    // the value it bounds (`v_r`, `pad2_v_r`, `rate_deg_s`, ...); empty for any other run.
    col!("missed_bounds", Text, |r| r.envelope_misses.joined()),
    // The landing site (model §13): empty for the free-range descent. m, s, km.
    col!("site_downrange_km", Float, |r| r.site_downrange_km),
    col!("coast_s", Float, |r| r.coast_s),
    col!("miss_m", Float, |r| r.miss_m),
    col!("hover_miss_m", Float, |r| r.hover_miss_m),
    col!("fsw_miss_m", Float, |r| r.fsw_miss_m),
    col!("err_downrange_bias", Float, |r| Some(r.errors.downrange_bias)),
    // The mid-course coast's engine-off time, s (model §13.4): empty without one.
    col!("recoast_s", Float, |r| r.recoast_s),
    // Why the flight computer gave the site up (model §13.4): empty when it did not.
    col!("site_given_up", Text, |r| r.site_given_up.clone().unwrap_or_default()),
    // Phase (b)'s hover to the site (model §13.5): its duration, s; 0 without one, empty
    // without a site or phase (b).
    col!("hover_s", Float, |r| r.hover_s),
    col!("raise_s", Float, |r| r.raise_s),
    // When and by how much the flight computer gave the site up (model §13.4): empty when it
    // did not.
    col!("site_given_up_s", Float, |r| r.site_given_up_s),
    col!("site_given_up_m", Float, |r| r.site_given_up_m),
];

/// Columns of `history_<I>.csv`, in order (SI units, radians).
pub static HISTORY_COLUMNS: &[Column<HistoryRow>] = &[
    col!("t", Float, |h| Some(h.t)),
    col!("phase", Int, |h| h.phase),
    col!("altitude", Float, |h| Some(h.altitude)),
    col!("v_r", Float, |h| Some(h.v_r)),
    col!("v_t_rel", Float, |h| Some(h.v_t_rel)),
    col!("psi", Float, |h| Some(h.psi)),
    col!("psi_c", Float, |h| Some(h.psi_c)),
    col!("rate", Float, |h| Some(h.rate)),
    col!("torque", Float, |h| Some(h.torque)),
    col!("main_engine", Bool, |h| h.main_engine),
    col!("jet_mode", Int, |h| h.jet_mode),
    col!("mass", Float, |h| Some(h.mass)),
    col!("xi", Float, |h| Some(h.xi)),
    col!("measured_altitude", Float, |h| Some(h.measured_altitude)),
    col!("measured_v_r", Float, |h| Some(h.measured_v_r)),
    col!("site_downrange", Float, |h| h.site_downrange),
    col!("site_given_up", Int, |h| h.site_given_up),
];

fn push_cell(line: &mut String, cell: &Cell) {
    match cell {
        Cell::Float(Some(x)) => write!(line, "{x}").expect("writing to a String"),
        Cell::Float(None) => {}
        Cell::Int(i) => write!(line, "{i}").expect("writing to a String"),
        Cell::Bool(b) => line.push_str(if *b { "true" } else { "false" }),
        Cell::Text(s) if s.contains([',', '"', '\n']) => {
            line.push('"');
            line.push_str(&s.replace('"', "\"\""));
            line.push('"');
        }
        Cell::Text(s) => line.push_str(s),
    }
}

/// Writes rows as CSV with a header line. Floats are written in Rust's shortest round-trip form,
/// so the bytes are a pure function of the values.
pub fn write_csv<R, W: Write>(out: &mut W, columns: &[Column<R>], rows: &[R]) -> io::Result<()> {
    write_csv_header(out, columns)?;
    write_csv_rows(out, columns, rows)
}

/// Writes the CSV header line of `columns`.
pub fn write_csv_header<R, W: Write>(out: &mut W, columns: &[Column<R>]) -> io::Result<()> {
    let header: Vec<&str> = columns.iter().map(|c| c.name).collect();
    writeln!(out, "{}", header.join(","))
}

/// Writes rows as CSV lines without a header (for a table written as it streams).
pub fn write_csv_rows<R, W: Write>(out: &mut W, columns: &[Column<R>], rows: &[R]) -> io::Result<()> {
    let mut line = String::with_capacity(512);
    for row in rows {
        line.clear();
        for (i, c) in columns.iter().enumerate() {
            if i > 0 {
                line.push(',');
            }
            push_cell(&mut line, &(c.get)(row));
        }
        line.push('\n');
        out.write_all(line.as_bytes())?;
    }
    Ok(())
}
