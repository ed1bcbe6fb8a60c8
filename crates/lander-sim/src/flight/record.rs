//! What a flown run reports: its record (one row of `runs.csv`), the touchdown and phase-change
//! states, the work of its guidance solves, and its time history.

use serde::{Deserialize, Serialize};

use gnc_core::FlightComputer;

use crate::config::Config;
use crate::error::FailureReason;
use crate::flight::envelope::EnvelopeMisses;
use crate::flight::touchdown::Touchdown;
use crate::model::draws::RunDraws;
use crate::model::error_model::ErrorDraws;
use crate::model::initial::InitialState;

/// The state at the switch from phase (a) to phase (b).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PhaseChange {
    /// Time, s (the duration of phase (a)).
    pub time: f64,
    /// Altitude of the centre of mass, m.
    pub altitude: f64,
    /// Radial velocity, m/s.
    pub v_r: f64,
    /// Transverse velocity relative to the surface, m/s.
    pub v_t_rel: f64,
    /// Tilt from vertical, deg.
    pub tilt_deg: f64,
    /// Right ascension, rad (the hover point's miss, with a site).
    #[serde(default)]
    pub xi: f64,
}

/// Everything a run reports (one row of `runs.csv`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunRecord {
    /// Run index in its campaign.
    pub index: u64,
    /// The (dispersed) start.
    pub initial: InitialState,
    /// Soft touchdown inside the envelope.
    pub success: bool,
    /// Why it failed, if it did.
    pub failure: Option<FailureReason>,
    /// The touchdown state, when the vehicle reached the ground.
    pub touchdown: Option<Touchdown>,
    /// The phase change, when phase (a) ended.
    pub phase_change: Option<PhaseChange>,
    /// Time at which the run ended, s.
    pub end_time: f64,
    /// Propellant used until the end of the run, kg.
    pub propellant_kg: f64,
    /// Propellant of the side jets, kg (integrated in closed form, for bookkeeping).
    pub jet_propellant_kg: f64,
    /// Main-engine burn time, s.
    pub main_burn_time: f64,
    /// Phase (a) guidance solves.
    pub guidance_solves: u32,
    /// Main-engine switches (on-off or off-on) in phase (b).
    pub engine_switches: u32,
    /// The controller's estimate of J_z at the end of the run, kg m^2.
    pub inertia_estimate: f64,
    /// The controller's estimate of J_z' at the end of the run, kg m^2/s.
    pub inertia_rate_estimate: f64,
    /// True J_z at the end of the run, kg m^2.
    pub inertia: f64,
    /// The work of the run's phase (a) guidance solves (a failed solve's included): the last
    /// four columns of `runs.csv`, `guidance_iterations_max` ... `guidance_evaluations_total`.
    pub guidance_work: GuidanceWork,
    /// The run's error draws (model §11; all zero without an error model): the `err_*`
    /// columns of `runs.csv`.
    pub errors: ErrorDraws,
    /// Minimum time of phase (a) from this run's start (model §12), s: only with
    /// `--optimality` ([`crate::flight::optimality`]), `None` otherwise or when its solve fails.
    #[serde(default)]
    pub phase_a_optimal_s: Option<f64>,
    /// `phase_a_duration_s / phase_a_optimal_s - 1`: only with `--optimality`.
    #[serde(default)]
    pub optimality_gap: Option<f64>,
    /// Phase (a) samples where the optimal law's solve failed and the flat law flew instead
    /// (0 for the flat law).
    #[serde(default)]
    pub guidance_fallbacks: u32,
    /// The ignition delay phase (b) predicted with at the end of the run, s: the configured
    /// `phase_b.ignition_delay`, or the identified one with `[delay_estimation]` on.
    #[serde(default)]
    pub ignition_delay_estimate: f64,
    /// The shutdown delay phase (b) predicted with at the end of the run, s.
    #[serde(default)]
    pub shutdown_delay_estimate: f64,
    /// The envelope bounds a crash missed (model §5; empty for any other run): the
    /// `missed_bounds` column of `runs.csv`.
    #[serde(default)]
    pub envelope_misses: EnvelopeMisses,
    /// The landing site, km downrange of the start's ground point (model §13): `None` for the
    /// free-range descent (and then so are the four fields below).
    #[serde(default)]
    pub site_downrange_km: Option<f64>,
    /// The coast before ignition: the ignition time, s (model §13).
    #[serde(default)]
    pub coast_s: Option<f64>,
    /// The engine-off time between burns, s (model §13.4): a mid-course coast's, or the coast
    /// after a raise; `None` when there is none.
    #[serde(default)]
    pub recoast_s: Option<f64>,
    /// Why the flight computer gave the site up (model §13.4): `latest_ignition`, `arc_dives`,
    /// `short_of_reach`, `finish_turns` (the free-range finish the site arc hands over to would
    /// turn the thrust by more than 45 deg, or has no solution there, model §13.3) or `out_of_range` (phase (b) began
    /// farther from the site than it pursues); `None` when it did not (and without a site).
    #[serde(default)]
    pub site_given_up: Option<String>,
    /// When the flight computer gave the site up: the time of the sample that did, s; `None`
    /// when it did not.
    #[serde(default)]
    pub site_given_up_s: Option<f64>,
    /// By how much it gave the site up, m: with `latest_ignition` and `short_of_reach` the site's
    /// distance beyond the braking arc's predicted reach at that sample (negative: short of
    /// it); with `arc_dives` the arc's predicted lowest altitude relative to the hover point
    /// (negative: below it); with `finish_turns` the predicted turn of the thrust, in deg (not
    /// m; 180 for a finish with no solution from the handover); with `out_of_range` the site fix at phase (b)'s first sample (positive beyond it);
    /// `None` when it did not.
    #[serde(default)]
    pub site_given_up_m: Option<f64>,
    /// Phase (b)'s hover to the site (model §13.5): how long it hovered, s, up to touchdown or
    /// the end of the run; 0 without a hover, `None` without a site or phase (b).
    #[serde(default)]
    pub hover_s: Option<f64>,
    /// The raise (model §13.4: a vertical burn that arrests the sink of a start that would reach
    /// the latest-ignition floor first): how long it burned, s; `None` without one.
    #[serde(default)]
    pub raise_s: Option<f64>,
    /// The miss at touchdown, m: R_M (xi_td - xi_site(t_td)), signed, positive beyond the site
    /// (model §13).
    #[serde(default)]
    pub miss_m: Option<f64>,
    /// The miss of the hover point (the end of phase (a)), m.
    #[serde(default)]
    pub hover_miss_m: Option<f64>,
    /// The miss the flight software believes at touchdown, m: phase (b)'s along-track estimate
    /// at its last sample (its last measured right ascension against the site, when phase (b)
    /// has no estimate).
    #[serde(default)]
    pub fsw_miss_m: Option<f64>,
}

/// The work of a run's phase (a) guidance solves: the largest and the total number of
/// iterations and of residual/Jacobian evaluations (`FlatSolution::iterations`,
/// `FlatSolution::evaluations`), over every solve of the run, a solve that did not converge
/// included.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GuidanceWork {
    /// Most iterations of one solve.
    pub iterations_max: u32,
    /// Most residual/Jacobian evaluations of one solve.
    pub evaluations_max: u32,
    /// Iterations of every solve.
    pub iterations_total: u64,
    /// Residual/Jacobian evaluations of every solve.
    pub evaluations_total: u64,
}

impl GuidanceWork {
    /// Counts one solve.
    pub fn push(&mut self, iterations: u32, evaluations: u32) {
        self.iterations_max = self.iterations_max.max(iterations);
        self.evaluations_max = self.evaluations_max.max(evaluations);
        self.iterations_total += u64::from(iterations);
        self.evaluations_total += u64::from(evaluations);
    }
}

impl RunRecord {
    /// The record of a run that did not fly (an invalid start, or a panic caught at the run
    /// boundary): the failure, the start, and the flight computer's initial estimates.
    pub fn not_flown(
        cfg: &Config,
        index: u64,
        draws: &RunDraws,
        failure: FailureReason,
        fsw: &FlightComputer,
    ) -> Self {
        let (inertia_estimate, inertia_rate_estimate) = fsw.inertia_estimates();
        RunRecord {
            index,
            initial: draws.initial,
            success: false,
            failure: Some(failure),
            touchdown: None,
            phase_change: None,
            end_time: 0.0,
            propellant_kg: 0.0,
            jet_propellant_kg: 0.0,
            main_burn_time: 0.0,
            guidance_solves: 0,
            engine_switches: 0,
            inertia_estimate,
            inertia_rate_estimate,
            inertia: cfg.vehicle.inertia_zz * (1.0 + draws.errors.inertia_bias),
            guidance_work: GuidanceWork::default(),
            errors: draws.errors,
            phase_a_optimal_s: None,
            optimality_gap: None,
            guidance_fallbacks: 0,
            ignition_delay_estimate: fsw.engine_delays().0,
            shutdown_delay_estimate: fsw.engine_delays().1,
            envelope_misses: EnvelopeMisses::NONE,
            site_downrange_km: cfg.target.site_downrange_km,
            coast_s: None,
            recoast_s: None,
            site_given_up: None,
            site_given_up_s: None,
            site_given_up_m: None,
            hover_s: None,
            raise_s: None,
            miss_m: None,
            hover_miss_m: None,
            fsw_miss_m: None,
        }
    }
}

/// One row of a run's time history (SI units, radians).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct HistoryRow {
    /// Time, s.
    pub t: f64,
    /// Phase: 0 = (a), 1 = (b), 2 = the coast before ignition (with a site).
    pub phase: u8,
    /// Altitude of the centre of mass, m.
    pub altitude: f64,
    /// Radial velocity, m/s.
    pub v_r: f64,
    /// Transverse velocity relative to the surface, m/s.
    pub v_t_rel: f64,
    /// Attitude, rad.
    pub psi: f64,
    /// Commanded attitude of the current control cycle, rad.
    pub psi_c: f64,
    /// Attitude rate, rad/s.
    pub rate: f64,
    /// Commanded torque of the current control cycle, N m.
    pub torque: f64,
    /// Main engine burning.
    pub main_engine: bool,
    /// Side jets: 0 off, +/-1 torque pair, +/-2 translation along +/-y_b.
    pub jet_mode: i8,
    /// Mass, kg.
    pub mass: f64,
    /// Right ascension, rad.
    pub xi: f64,
    /// Altitude the flight software measured at the start of the current control cycle (the
    /// altimeter's last reading: at the guidance samples of phase (a), every cycle of phase (b)), m.
    pub measured_altitude: f64,
    /// Radial velocity the flight software measured at the start of the current control
    /// cycle (the velocimeter's last reading), m/s.
    pub measured_v_r: f64,
    /// Position along track relative to the site, m (the miss of the current position,
    /// model §13; `None` without a site).
    #[serde(default)]
    pub site_downrange: Option<f64>,
    /// 1 once the flight computer has given the site up (from the guidance sample that did,
    /// the runs.csv column `site_given_up_s`), 0 before and without a site.
    #[serde(default)]
    pub site_given_up: i8,
}

/// A flown run: its record, and its history when asked for.
#[derive(Debug, Clone, PartialEq)]
pub struct Flight {
    /// The run's results.
    pub record: RunRecord,
    /// Every step and event, when recorded.
    pub history: Option<Vec<HistoryRow>>,
}
