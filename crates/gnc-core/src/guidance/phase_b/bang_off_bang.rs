//! Phase (b): predictive bang-off-bang guidance (paper Sect. 3.2, model §3.2 steps 1-6).
//!
//! At each sample t_k (every dt_b = 0.2 s) [`BangOffBang::command`] predicts the vertical motion
//! (steps 1-2), measures the alignment (steps 3-4), allocates the side jets (step 5) and decides
//! the main engine with a hysteresis (step 6) for the whole interval [t_k, t_k+1].
//!
//! Geometry: `r_hat = (cos xi, sin xi)`, `t_hat = (-sin xi, cos xi)`; the body axes in the
//! inertial plane are `x_b = (cos psi, sin psi)`, `y_b = (-sin psi, cos psi)`, so that
//! `x_b . r_hat = cos(psi - xi)`, `x_b . t_hat = sin(psi - xi)`, `y_b . t_hat = cos(psi - xi)`.
//!
//! Predictions (model §9): constant mass, g = mu / r_k^2 constant, flat ground, vertical motion and
//! vertical thrust; altitude h = r - R_M, touchdown when h reaches `cm_height`.

use crate::constants::{moon, vehicle};
use crate::error::GncError;
use crate::measurement::DescentMeasurement;

/// Thresholds and options of the bang-off-bang scheme (model §3.2, 9): the `[phase_b]` section
/// of a configuration. `Default` is this project's scheme; [`BangOffBangParams::paper_rules`]
/// the paper's literal rules.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct BangOffBangParams {
    /// Sampling interval dt_b, s (0.2).
    pub dt: f64,
    /// v_r,th, m/s (-1).
    pub v_r_threshold: f64,
    /// R11 below which attitude has priority (0.9).
    pub r11_attitude: f64,
    /// R11 above which the body counts as vertical (0.999).
    pub r11_vertical: f64,
    /// |v_t,R| tolerance, m/s (0.1).
    pub v_t_rel_tolerance: f64,
    /// Rate gate of step 5(a), deg/s (2): attitude has priority while |psi'| exceeds it (this
    /// project's reading of the paper, model §3.2 step 5); a negative value switches it off.
    pub rate_gate_deg_s: f64,
    /// eta_M with the surface-relative velocity (true) or the inertial one (false).
    pub surface_relative_eta: bool,
    /// Lever of the outermost in-plane pad from the body axis, m (this project's addition; 0 is
    /// the paper's rule). Step 6 then uses the lower threshold v_r,th + pad_lever |psi'|, so that
    /// the pads, which land at v_r -/+ psi' * lever, stay above v_r,th and not only the centre of
    /// mass.
    pub pad_lever: f64,
    /// Guard band of step 6, m/s (this project's addition; 0 is the paper's rule): the lower
    /// threshold is raised by it to absorb the errors of the flight software's prediction model
    /// (constant g without J2, flat ground, vertical thrust, constant mass). Seen in the paper's
    /// campaign: those errors reach a few 1e-5 m/s over the last interval.
    pub v_r_guard: f64,
    /// Terminal horizon of the side jets, s (this project's addition; 0 is the paper's rule):
    /// when touchdown is predicted within this time of t_k, no torque pulse is fired in
    /// [t_k, t_k+1] (attitude becomes off, a 5(c) split becomes translation). The pad margin of
    /// step 6 uses the rate measured at t_k; a pulse after the last decision can change the rate,
    /// and so the pads' velocities by `pad_lever` times that change, when no decision is left to
    /// correct them. Covering two intervals (0.4 s) also keeps the rate the final decision
    /// sees from changing in the interval before it.
    pub terminal_jet_horizon: f64,
    /// The main engine's ignition delay the flight software knows, s (0: the paper's
    /// instantaneous engine): thrust starts this long after an on command. Steps 1-2 then
    /// predict the braking burn from t_k+1 + ignition_delay (model §11).
    pub ignition_delay: f64,
    /// The main engine's shutdown delay the flight software knows, s (0: the paper's): thrust
    /// stops this long after an off command, so the coast of step 1 starts with a burn of
    /// this length when the engine was on.
    pub shutdown_delay: f64,
    /// The knowledge margin of step 6 (model §11; off by default, the paper's rule).
    pub knowledge: KnowledgeMargin,
}

/// The knowledge margin of step 6 (`[phase_b.knowledge]`, model §11): what the flight software
/// assumes about its navigation errors (1-sigma), and how many sigmas of margin it keeps.
///
/// Steps 1-2 predict the squared touchdown speed of the next braking burn,
/// s = v_E1^2 - 2 a (h_1 - h_td) (negative when the burn stops the vehicle above h_td). An
/// altitude error dh and a velocity error dv change it by 2 a dh and 2 v_E1 dv, so its sigma is
/// sigma_s = 2 sqrt((a sigma_h)^2 + (v_E1 sigma_v)^2): centimetres of altitude are ~1 (m/s)^2 near
/// the ground, where the touchdown speed itself is at most 1 m/s. With `sigmas` = k > 0, step 6
/// moves its window [0, v_th^2] of s by the margins M_h = 2 k a sigma_h and M_v = 2 k |v_E1|
/// sigma_v: the engine goes on when s exceeds v_th^2 - min(M_h, (1 - min_window) v_th^2) - M_v
/// and off when s falls below -M_v. High and fast, M_v is large and every burn stops the vehicle
/// above the ground; low and slow it shrinks, and the last burn starts from a low speed, with
/// the altitude margin taken from the window.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct KnowledgeMargin {
    /// Margin in sigmas, k (0: off).
    pub sigmas: f64,
    /// Altitude knowledge sigma, m.
    pub altitude: f64,
    /// Altitude knowledge sigma, fraction of the altitude.
    pub altitude_rel: f64,
    /// Radial-velocity knowledge sigma, m/s.
    pub velocity: f64,
    /// Radial-velocity knowledge sigma, fraction of |v_r|.
    pub velocity_rel: f64,
    /// Knowledge sigma of the engine's delays, s: a burn that starts dt later than predicted
    /// lands as if the velocity were off by (a + g) dt.
    pub delay: f64,
    /// Fraction of the window v_th^2 the altitude margin always leaves open, in (0, 1] (0.25):
    /// low and slow the altitude term would otherwise close the window, and every burn would
    /// stop the vehicle above the ground (a hover limit cycle of the 0.2 s decisions).
    pub min_window: f64,
    /// Final coast (this project's addition; false: off): the engine goes off, or stays off,
    /// when a free fall from now (after the shutdown delay's burn if the engine was on) reaches
    /// the touchdown altitude at a speed inside the threshold with the margin, i.e.
    /// c + 2 k (g sigma_h + |v| sigma_v) <= v_th^2 with c = v^2 + 2 g (h - h_td). Near the ground
    /// the burn's prediction s stays above the shifted window for a vehicle a few decimetres
    /// up and slow, and it hovers in 0.2 s burns (up to minutes); the coast from there is soft.
    pub final_coast: bool,
}

impl Default for KnowledgeMargin {
    /// Off (`sigmas` = 0), with `min_window` = 0.25.
    fn default() -> Self {
        KnowledgeMargin::OFF
    }
}

impl KnowledgeMargin {
    /// No margin (the paper's rule).
    pub const OFF: KnowledgeMargin = KnowledgeMargin {
        sigmas: 0.0,
        altitude: 0.0,
        altitude_rel: 0.0,
        velocity: 0.0,
        velocity_rel: 0.0,
        delay: 0.0,
        min_window: 0.25,
        final_coast: false,
    };

    /// Reports every parameter out of its bound, naming the field (`knowledge.` prefixed by
    /// the caller): every value finite and >= 0.
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_non_negative(report, "knowledge.sigmas", self.sigmas);
        GncError::check_non_negative(report, "knowledge.altitude", self.altitude);
        GncError::check_non_negative(report, "knowledge.altitude_rel", self.altitude_rel);
        GncError::check_non_negative(report, "knowledge.velocity", self.velocity);
        GncError::check_non_negative(report, "knowledge.velocity_rel", self.velocity_rel);
        GncError::check_non_negative(report, "knowledge.delay", self.delay);
        GncError::check_finite(report, "knowledge.min_window", self.min_window);
        GncError::check_that(
            report,
            self.min_window > 0.0 && self.min_window <= 1.0 || self.min_window.is_nan(),
            "knowledge.min_window",
            self.min_window,
            "in (0, 1]",
        );
    }

    /// The margins (M_h, M_v) = (2 k a sigma_h, 2 k |v| (sigma_v + (a + g) sigma_delay)) on
    /// the squared touchdown speed, (m/s)^2, of the altitude and of the velocity and delay
    /// knowledge, for the net braking acceleration `a_net`, gravity `g`, the altitude `h` and
    /// the radial velocity `v` at the start of the burn.
    pub fn margins(&self, a_net: f64, g: f64, h: f64, v: f64) -> (f64, f64) {
        let sigma_h = self.altitude + self.altitude_rel * libm::fabs(h);
        let sigma_v = self.velocity + self.velocity_rel * libm::fabs(v) + libm::fabs(a_net + g) * self.delay;
        (2.0 * self.sigmas * libm::fabs(a_net) * sigma_h, 2.0 * self.sigmas * libm::fabs(v) * sigma_v)
    }
}

/// The scheme's parameters with the vehicle and body constants the predictions use, validated
/// when built ([`BangOffBang::new`], [`BangOffBang::with_params`]) and when changed
/// ([`BangOffBang::set_thrust`], [`BangOffBang::set_engine_delays`]), so that
/// [`BangOffBang::command`] checks only its measurement.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BangOffBang {
    /// Scheme parameters.
    params: BangOffBangParams,
    /// Main-engine thrust, N.
    thrust: f64,
    /// mu, m^3/s^2.
    mu: f64,
    /// Surface radius R_M, m.
    surface_radius: f64,
    /// Height of the centre of mass above the pads, m (0.95): its altitude at touchdown.
    cm_height: f64,
    /// Lunar rotation rate, rad/s.
    omega_moon: f64,
}

/// Which rule of step 5 allocated the side jets.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JetRule {
    /// 5(a) by R11 < r11_attitude or |v_t,R| < tol.
    Rule5a,
    /// 5(a) by the rate gate.
    Rule5aRateGate,
    /// 5(b).
    Rule5b,
    /// 5(c).
    Rule5c,
    /// 5(d).
    Rule5d,
    /// None of 5(a)-(d) holds (only at exact threshold equalities): attitude.
    Fallback,
    /// Touchdown predicted within the terminal horizon: the torque pulses of the rule that
    /// held are inhibited ([`BangOffBangParams::terminal_jet_horizon`]).
    TerminalInhibit,
}

/// Which rule of step 6 decided the main engine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MainEngineRule {
    /// 6(a): off.
    Rule6a,
    /// 6(b): on.
    Rule6b,
    /// 6(c): on.
    Rule6c,
    /// 6(d): off.
    Rule6d,
}

/// Side-jet allocation over [t_k, t_k+1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum JetAllocation {
    /// Jets follow the attitude controller through PWM for the whole interval.
    Attitude,
    /// Translation: a pair fires continuously, force 2 F_SJ along `direction` * y_b (+1 or -1).
    Translation {
        /// +1: force along +y_b, -1: along -y_b.
        direction: f64,
    },
    /// 5(c): attitude for the first `attitude_fraction` of the interval, then translation.
    Split {
        /// Fraction of dt for attitude, in [0, 1].
        attitude_fraction: f64,
        /// Translation direction as in `Translation`.
        direction: f64,
    },
    /// Jets off.
    Off,
}

impl JetRule {
    /// The rule's name: `5a`, `5a_rate_gate`, `5b`, `5c`, `5d`, `fallback`, `terminal_inhibit`.
    pub const fn name(self) -> &'static str {
        match self {
            JetRule::Rule5a => "5a",
            JetRule::Rule5aRateGate => "5a_rate_gate",
            JetRule::Rule5b => "5b",
            JetRule::Rule5c => "5c",
            JetRule::Rule5d => "5d",
            JetRule::Fallback => "fallback",
            JetRule::TerminalInhibit => "terminal_inhibit",
        }
    }
}

impl MainEngineRule {
    /// The rule's name: `6a`, `6b`, `6c`, `6d`.
    pub const fn name(self) -> &'static str {
        match self {
            MainEngineRule::Rule6a => "6a",
            MainEngineRule::Rule6b => "6b",
            MainEngineRule::Rule6c => "6c",
            MainEngineRule::Rule6d => "6d",
        }
    }
}

impl JetAllocation {
    /// The allocation's name: `attitude`, `translation`, `split`, `off`.
    pub const fn name(&self) -> &'static str {
        match self {
            JetAllocation::Attitude => "attitude",
            JetAllocation::Translation { .. } => "translation",
            JetAllocation::Split { .. } => "split",
            JetAllocation::Off => "off",
        }
    }

    /// Fraction of the interval the jets follow the attitude controller: 1 for attitude, the
    /// split's fraction, 0 for translation and off.
    pub const fn attitude_fraction(&self) -> f64 {
        match self {
            JetAllocation::Attitude => 1.0,
            JetAllocation::Split { attitude_fraction, .. } => *attitude_fraction,
            JetAllocation::Translation { .. } | JetAllocation::Off => 0.0,
        }
    }

    /// Direction of the translation force along y_b (+1 or -1), 0 when there is none
    /// (attitude, off).
    pub const fn direction(&self) -> f64 {
        match self {
            JetAllocation::Translation { direction } | JetAllocation::Split { direction, .. } => *direction,
            JetAllocation::Attitude | JetAllocation::Off => 0.0,
        }
    }
}

/// Output of one bang-off-bang step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BangOffBangCommand {
    /// Main engine on over [t_k, t_k+1].
    pub main_engine_on: bool,
    /// Rule of step 6 that fired.
    pub main_rule: MainEngineRule,
    /// Side-jet allocation.
    pub jets: JetAllocation,
    /// Rule of step 5 that fired.
    pub jet_rule: JetRule,
    /// Step 1: expected v_r at t_k+1.
    pub v_e1: f64,
    /// Step 2: expected v_r at touchdown (may be +infinity).
    pub v_ef: f64,
    /// Step 3: R11.
    pub r11: f64,
    /// Step 4: eta_M.
    pub eta_m: f64,
}

impl BangOffBangParams {
    /// The paper's literal rules (model §3.2): dt = 0.2 s, v_r,th = -1 m/s, R11 thresholds 0.9
    /// and 0.999, |v_t,R| tolerance 0.1 m/s, surface-relative eta_M, the rate gate of 2 deg/s
    /// (model §3.2 step 5: without it the paper's rules do not land), and none of this project's
    /// three margins (pad lever, guard band, terminal jet horizon).
    pub const fn paper_rules() -> Self {
        BangOffBangParams {
            dt: 0.2,
            v_r_threshold: -1.0,
            r11_attitude: 0.9,
            r11_vertical: 0.999,
            v_t_rel_tolerance: 0.1,
            rate_gate_deg_s: 2.0,
            surface_relative_eta: true,
            pad_lever: 0.0,
            v_r_guard: 0.0,
            terminal_jet_horizon: 0.0,
            ignition_delay: 0.0,
            shutdown_delay: 0.0,
            knowledge: KnowledgeMargin::OFF,
        }
    }

    /// The rate gate in rad/s, `None` when switched off.
    pub fn rate_gate(&self) -> Option<f64> {
        (self.rate_gate_deg_s >= 0.0).then(|| self.rate_gate_deg_s.to_radians())
    }

    /// Reports every parameter out of its bound, naming the field:
    /// `dt > 0`; `v_r_threshold < 0`; `-1 <= r11_attitude < r11_vertical <= 1`;
    /// `v_t_rel_tolerance >= 0`; `rate_gate_deg_s` finite; `pad_lever`, `v_r_guard`,
    /// `terminal_jet_horizon >= 0`; all finite.
    pub fn check(&self, report: &mut dyn FnMut(GncError)) {
        GncError::check_positive(report, "dt", self.dt);
        GncError::check_finite(report, "v_r_threshold", self.v_r_threshold);
        GncError::check_that(
            report,
            self.v_r_threshold < 0.0 || self.v_r_threshold.is_nan(),
            "v_r_threshold",
            self.v_r_threshold,
            "< 0",
        );
        GncError::check_finite(report, "r11_attitude", self.r11_attitude);
        GncError::check_finite(report, "r11_vertical", self.r11_vertical);
        GncError::check_that(
            report,
            self.r11_vertical <= 1.0 || self.r11_vertical.is_nan(),
            "r11_vertical",
            self.r11_vertical,
            "<= 1",
        );
        GncError::check_that(
            report,
            self.r11_attitude >= -1.0 || self.r11_attitude.is_nan(),
            "r11_attitude",
            self.r11_attitude,
            ">= -1",
        );
        GncError::check_that(
            report,
            self.r11_attitude < self.r11_vertical || self.r11_attitude.is_nan() || self.r11_vertical.is_nan(),
            "r11_attitude",
            self.r11_attitude,
            "< r11_vertical",
        );
        GncError::check_non_negative(report, "v_t_rel_tolerance", self.v_t_rel_tolerance);
        GncError::check_finite(report, "rate_gate_deg_s", self.rate_gate_deg_s);
        GncError::check_non_negative(report, "pad_lever", self.pad_lever);
        GncError::check_non_negative(report, "v_r_guard", self.v_r_guard);
        GncError::check_non_negative(report, "terminal_jet_horizon", self.terminal_jet_horizon);
        self.check_delays(report);
        self.knowledge.check(report);
    }

    /// Reports the engine delays out of their bound: `ignition_delay`, `shutdown_delay` >= 0
    /// and < dt.
    fn check_delays(&self, report: &mut dyn FnMut(GncError)) {
        for (name, delay) in
            [("ignition_delay", self.ignition_delay), ("shutdown_delay", self.shutdown_delay)]
        {
            GncError::check_non_negative(report, name, delay);
            GncError::check_that(report, delay < self.dt || delay.is_nan(), name, delay, "< dt");
        }
    }

    /// The first violation [`BangOffBangParams::check`] reports.
    pub fn validate(&self) -> Result<(), GncError> {
        GncError::first(|report| self.check(report))
    }
}

impl Default for BangOffBangParams {
    /// This project's scheme: the paper's rules with a pad lever of 1 m, a guard band of 5 mm/s
    /// and a terminal jet horizon of 0.4 s (docs/results.md, "Departures from the paper").
    fn default() -> Self {
        Self { pad_lever: 1.0, v_r_guard: 0.005, terminal_jet_horizon: 0.4, ..Self::paper_rules() }
    }
}

impl Default for BangOffBang {
    /// [`BangOffBangParams::default`] with the paper's vehicle and Moon (`crate::constants`).
    fn default() -> Self {
        Self::with_valid_params(BangOffBangParams::default())
    }
}

impl BangOffBang {
    /// `params` with the paper's vehicle and Moon (`crate::constants`), unchecked: only for
    /// parameters valid by construction (the paper's rules and this project's defaults, tested).
    const fn with_valid_params(params: BangOffBangParams) -> Self {
        BangOffBang {
            params,
            thrust: vehicle::THRUST,
            mu: moon::MU,
            surface_radius: moon::RADIUS,
            cm_height: vehicle::CM_HEIGHT,
            omega_moon: moon::ROTATION_RATE,
        }
    }

    /// The scheme `params` with the paper's vehicle and Moon (`crate::constants`); the error
    /// names the parameter out of its bound ([`BangOffBangParams::validate`]).
    pub fn with_params(params: BangOffBangParams) -> Result<Self, GncError> {
        params.validate()?;
        Ok(Self::with_valid_params(params))
    }

    /// The paper's literal rules ([`BangOffBangParams::paper_rules`]) with its vehicle.
    pub const fn paper_rules() -> Self {
        Self::with_valid_params(BangOffBangParams::paper_rules())
    }

    /// Validated constructor: the parameters within their bounds ([`BangOffBangParams::validate`]),
    /// `thrust > 0`, `mu > 0`, `surface_radius > 0`, `cm_height >= 0`, `omega_moon` finite; the
    /// error names the field.
    pub fn new(
        params: BangOffBangParams,
        thrust: f64,
        mu: f64,
        surface_radius: f64,
        cm_height: f64,
        omega_moon: f64,
    ) -> Result<Self, GncError> {
        let s = BangOffBang { params, thrust, mu, surface_radius, cm_height, omega_moon };
        s.validate()?;
        Ok(s)
    }

    /// The checks of [`BangOffBang::new`].
    fn validate(&self) -> Result<(), GncError> {
        self.params.validate()?;
        GncError::positive("thrust", self.thrust)?;
        GncError::positive("mu", self.mu)?;
        GncError::positive("surface_radius", self.surface_radius)?;
        GncError::non_negative("cm_height", self.cm_height)?;
        GncError::finite("omega_moon", self.omega_moon)?;
        Ok(())
    }

    /// Scheme parameters.
    pub fn params(&self) -> &BangOffBangParams {
        &self.params
    }

    /// Main-engine thrust the predictions use, N.
    pub fn thrust(&self) -> f64 {
        self.thrust
    }

    /// mu, m^3/s^2.
    pub fn mu(&self) -> f64 {
        self.mu
    }

    /// Surface radius R_M, m.
    pub fn surface_radius(&self) -> f64 {
        self.surface_radius
    }

    /// Height of the centre of mass above the pads, m: its altitude at touchdown.
    pub fn cm_height(&self) -> f64 {
        self.cm_height
    }

    /// Lunar rotation rate, rad/s.
    pub fn omega_moon(&self) -> f64 {
        self.omega_moon
    }

    /// Sets the thrust the predictions use (the flight computer's estimate, model §11); the
    /// error names `thrust` unless it is finite and > 0 (the scheme is then unchanged).
    pub fn set_thrust(&mut self, thrust: f64) -> Result<(), GncError> {
        GncError::positive("thrust", thrust)?;
        self.thrust = thrust;
        Ok(())
    }

    /// Sets the engine delays the predictions use, s (the flight computer's identified ones,
    /// model §11); the error names `ignition_delay` or `shutdown_delay` unless both are >= 0
    /// and < dt (the scheme is then unchanged).
    pub fn set_engine_delays(&mut self, ignition_delay: f64, shutdown_delay: f64) -> Result<(), GncError> {
        let p = BangOffBangParams { ignition_delay, shutdown_delay, ..self.params };
        GncError::first(|report| p.check_delays(report))?;
        self.params = p;
        Ok(())
    }

    /// Steps 1-6 of paper Sect. 3.2 (model §3.2) for the measured state and the previous engine
    /// command (`engine_was_on`: the main engine was on over [t_k-1, t_k]).
    ///
    /// Errors: a measurement field that is not finite (`r`, `xi`, `v_r`, `v_t`, `psi`,
    /// `psi_dot`, `mass`) or not > 0 (`r`, `mass`), named (the parameters were checked when the
    /// scheme was built or changed). Never a NaN in the result.
    ///
    /// Worst case: constant work, no loop: the measurement's validation (a fixed list of
    /// comparisons), at most one `sqrt` (step 2), one `sin` and one `cos` (steps 3-4), and the
    /// terminal-horizon test (one parabola at two or three instants).
    pub fn command(
        &self,
        m: &DescentMeasurement,
        engine_was_on: bool,
    ) -> Result<BangOffBangCommand, GncError> {
        self.command_with_reference(m, engine_was_on, 0.0)
    }

    /// [`BangOffBang::command`] with step 5 tracking a reference relative horizontal velocity
    /// `v_ref`, m/s (the site hold of model §13.5, [`crate::guidance::phase_b::site_hold::reference_velocity`]):
    /// the side jets translate against v_t,R - v_ref instead of v_t,R, so step 5 tests
    /// |v_t,R - v_ref| against the tolerance. `v_ref = 0` is [`BangOffBang::command`], bit for
    /// bit. Errors: those of [`BangOffBang::command`], and `v_ref` not finite.
    pub fn command_with_reference(
        &self,
        m: &DescentMeasurement,
        engine_was_on: bool,
        v_ref: f64,
    ) -> Result<BangOffBangCommand, GncError> {
        m.validate()?;
        GncError::finite("v_ref", v_ref)?;
        let p = &self.params;

        let g = self.mu / (m.r * m.r);
        let h = m.r - self.surface_radius;
        let h_td = self.cm_height;

        // Step 1: coast (no propulsion, vertical) over [t_k, t_k+1].
        let (h1, v_e1) = self.step_1(m, engine_was_on, g, h);

        // Step 2: expected radial velocity at touchdown.
        let v_ef = if h1 <= h_td {
            // The coast reaches the touchdown altitude by t_k+1. The ballistic arc is a concave
            // parabola: starting above h_td and ending at or below it, it crosses h_td exactly
            // once, descending (also when it climbs first, v_r > 0), with the speed given by
            // energy conservation. If h <= h_td already, the same formula gives the arc's
            // descending crossing (0 when its apex stays below h_td).
            let s = m.v_r * m.v_r + 2.0 * g * (h - h_td);
            -libm::sqrt(if s > 0.0 { s } else { 0.0 })
        } else {
            // From (h1, v_E1) with the engine on and vertical: constant net deceleration.
            let a_net = self.thrust / m.mass - g;
            let dh = h1 - h_td; // > 0
            if a_net > 0.0 {
                // Climbing at t_k+1, or braking to a stop strictly above h_td: the altitude then
                // increases and touchdown never occurs. Stopping exactly at h_td (equality) is a
                // touchdown at zero speed, v_Ef = -0.
                if v_e1 >= 0.0 || v_e1 * v_e1 < 2.0 * a_net * dh {
                    f64::INFINITY
                } else {
                    -libm::sqrt(v_e1 * v_e1 - 2.0 * a_net * dh)
                }
            } else if v_e1 > 0.0 || (v_e1 == 0.0 && a_net == 0.0) {
                // Engine weaker than gravity (not the paper's vehicle): the altitude increases
                // at t_k+1 (paper: "the altitude starts increasing" -> infinity), or it hovers.
                f64::INFINITY
            } else {
                // Falling with non-positive net deceleration: never stops; the argument is
                // >= v_E1^2 >= 0.
                -libm::sqrt(v_e1 * v_e1 - 2.0 * a_net * dh)
            }
        };

        let (r11, eta_m, v_t_rel) = self.steps_3_4(m);
        if !(v_e1.is_finite() && !v_ef.is_nan() && eta_m.is_finite() && v_t_rel.is_finite()) {
            return Err(GncError { name: "v_r", value: m.v_r, bound: "small enough for finite predictions" });
        }

        let (jets, jet_rule) = self.allocate_jets(r11, v_t_rel - v_ref, m.psi_dot);
        let threshold = p.v_r_threshold + p.v_r_guard + p.pad_lever * libm::fabs(m.psi_dot);
        let a_brake = self.thrust / m.mass - g;
        let margins = p.knowledge.margins(a_brake, g, h1, v_e1);
        let (main_engine_on, main_rule) = if p.knowledge.sigmas > 0.0 {
            // The squared touchdown speed of the predicted burn (negative: it stops the vehicle
            // -s / (2 a) above h_td; -infinity: it climbs).
            let s = if v_ef.is_finite() {
                v_ef * v_ef
            } else if a_brake > 0.0 && v_e1 < 0.0 {
                v_e1 * v_e1 - 2.0 * a_brake * (h1 - h_td)
            } else {
                f64::NEG_INFINITY
            };
            // The final coast (model §11), for a vertical body only (step 6's tilt rules first).
            let coast = p.knowledge.final_coast
                && r11 >= p.r11_attitude
                && self.final_coast_is_soft(m, engine_was_on, g, h - h_td, threshold);
            if coast {
                (false, MainEngineRule::Rule6a)
            } else {
                self.main_engine_with_margin(engine_was_on, s, threshold, margins, r11, eta_m)
            }
        } else {
            self.main_engine(engine_was_on, v_ef, threshold, r11, eta_m)
        };
        let a_net = if main_engine_on { self.thrust / m.mass } else { 0.0 } - g;
        let (jets, jet_rule) = if touches_down_within(h - h_td, m.v_r, a_net, p.terminal_jet_horizon) {
            (without_torque(jets), JetRule::TerminalInhibit)
        } else {
            (jets, jet_rule)
        };

        Ok(BangOffBangCommand { main_engine_on, main_rule, jets, jet_rule, v_e1, v_ef, r11, eta_m })
    }

    /// Step 5, checked in order, on `v_t_rel`: v_t,R, or v_t,R - v_ref with a site hold.
    ///
    /// Translation direction: the pair fires a force `direction * 2 F_SJ * y_b`. In 5(b) and 5(c)
    /// R11 = y_b . t_hat = cos(psi - xi) >= r11_attitude > 0 (0.9: y_b within 26 deg of t_hat),
    /// so the force opposes `v_t_rel` when `direction = -signum(v_t_rel)`.
    fn allocate_jets(&self, r11: f64, v_t_rel: f64, psi_dot: f64) -> (JetAllocation, JetRule) {
        let p = &self.params;
        let vt_abs = libm::fabs(v_t_rel);
        let tol = p.v_t_rel_tolerance;
        let direction = if v_t_rel > 0.0 { -1.0 } else { 1.0 };
        // 5(a), the paper's two conditions.
        if r11 < p.r11_attitude || vt_abs < tol {
            return (JetAllocation::Attitude, JetRule::Rule5a);
        }
        // 5(a), the rate gate (model §3.2 step 5): |psi'| as measured (inertial rate), not the rate
        // relative to the local vertical (they differ by v_t / r, ~1e-3 deg/s in phase (b)).
        if let Some(gate) = p.rate_gate()
            && libm::fabs(psi_dot) > gate
        {
            return (JetAllocation::Attitude, JetRule::Rule5aRateGate);
        }
        // 5(b).
        if r11 > p.r11_vertical && vt_abs > tol {
            return (JetAllocation::Translation { direction }, JetRule::Rule5b);
        }
        // 5(c): attitude first for (r11_vertical - R11) / (r11_vertical - r11_attitude) of dt.
        if r11 >= p.r11_attitude && r11 <= p.r11_vertical && vt_abs > tol {
            let f = (p.r11_vertical - r11) / (p.r11_vertical - p.r11_attitude);
            let attitude_fraction = f.clamp(0.0, 1.0);
            return (JetAllocation::Split { attitude_fraction, direction }, JetRule::Rule5c);
        }
        // 5(d).
        if r11 > p.r11_vertical && vt_abs <= tol {
            return (JetAllocation::Off, JetRule::Rule5d);
        }
        // Here R11 >= r11_attitude and |v_t,R| >= tol failed (b)-(d): only |v_t,R| == tol with
        // r11_attitude <= R11 <= r11_vertical. Attitude is the safe choice.
        (JetAllocation::Attitude, JetRule::Fallback)
    }

    /// Step 6, the first rule that holds decides. They cover every case (v_Ef is never NaN and
    /// eta_M is finite): if R11 < r11_attitude, eta_M >= 0 gives 6(a) and eta_M < 0 gives 6(b);
    /// if R11 >= r11_attitude, either v_r,th <= v_Ef <= 0 (6(a) if the engine was off, 6(b) if
    /// it was on), or v_Ef < v_r,th (6(c)), or v_Ef > 0, including +infinity (6(d)).
    /// The paper's 0.9 of step 6 is the same threshold as step 5(a), `r11_attitude`.
    /// `threshold` is v_r,th raised by the guard band and the pad margin (see
    /// [`BangOffBangParams::v_r_guard`] and [`BangOffBangParams::pad_lever`]).
    fn main_engine(
        &self,
        engine_was_on: bool,
        v_ef: f64,
        threshold: f64,
        r11: f64,
        eta_m: f64,
    ) -> (bool, MainEngineRule) {
        let p = &self.params;
        let in_window = threshold <= v_ef && v_ef <= 0.0;
        let tilted = r11 < p.r11_attitude;
        if (!engine_was_on && in_window) || (tilted && eta_m >= 0.0) {
            (false, MainEngineRule::Rule6a)
        } else if (engine_was_on && in_window) || (tilted && eta_m < 0.0) {
            (true, MainEngineRule::Rule6b)
        } else if v_ef < threshold && !tilted {
            (true, MainEngineRule::Rule6c)
        } else {
            debug_assert!(v_ef > 0.0 && !tilted);
            (false, MainEngineRule::Rule6d)
        }
    }
}

impl BangOffBang {
    /// Step 1: the coast (no propulsion, vertical) over [t_k, t_k+1], (h1, v_E1). With known
    /// engine delays (model §11): the engine, commanded off over [t_k, t_k+1], still burns for
    /// shutdown_delay if it was on, and a burn commanded at t_k+1 starts ignition_delay later;
    /// (h1, v_E1) is then the state at the start of that burn. With no delays it is the paper's
    /// coast, bit for bit.
    /// Steps 3 and 4: (R11, eta_M, v_t,R). R11 = x_b . r_hat_k = cos(psi - xi); eta_M = x_b . v_k
    /// with v_k in (r_hat, t_hat), surface-relative by default (`surface_relative_eta`); v_t,R =
    /// v_t - omega_M r, the horizontal velocity relative to the surface.
    fn steps_3_4(&self, m: &DescentMeasurement) -> (f64, f64, f64) {
        let dpsi = m.psi - m.xi;
        let (sin_d, cos_d) = (libm::sin(dpsi), libm::cos(dpsi));
        let v_t_rel = m.v_t - self.omega_moon * m.r;
        let v_t_eta = if self.params.surface_relative_eta { v_t_rel } else { m.v_t };
        (cos_d, m.v_r * cos_d + v_t_eta * sin_d, v_t_rel)
    }

    fn step_1(&self, m: &DescentMeasurement, engine_was_on: bool, g: f64, h: f64) -> (f64, f64) {
        let p = &self.params;
        let dt = p.dt;
        let v_e1 = m.v_r - g * dt;
        let h1 = h + m.v_r * dt - 0.5 * g * dt * dt;
        if p.ignition_delay == 0.0 && p.shutdown_delay == 0.0 {
            (h1, v_e1)
        } else {
            let t_burn = if engine_was_on { p.shutdown_delay } else { 0.0 };
            let a_burn = self.thrust / m.mass - g;
            let h_b = h + m.v_r * t_burn + 0.5 * a_burn * t_burn * t_burn;
            let v_b = m.v_r + a_burn * t_burn;
            let t_coast = dt + p.ignition_delay - t_burn;
            (h_b + v_b * t_coast - 0.5 * g * t_coast * t_coast, v_b - g * t_coast)
        }
    }

    /// The hover of the site hold (model §13.5, [`crate::guidance::phase_b::site_hold::SiteHoldParams`]): step 5
    /// as in [`BangOffBang::command_with_reference`], and step 6 holding the centre of mass at
    /// `hold_altitude` m instead of braking to touchdown. With (h1, v_E1) of step 1:
    /// - the engine goes on when a burn from (h1, v_E1) would stop the descent below the hold
    ///   altitude, h1 - v_E1^2 / (2 (T/m - g)) < h_hold with v_E1 < 0 (rule 6c);
    /// - it goes off when a coast from there stays at or above it, h1 + max(v_E1, 0)^2 / (2 g)
    ///   >= h_hold (rule 6a);
    /// - else it keeps its state (6b on, 6d off);
    ///
    /// and, tilted (R11 < r11_attitude), the tilt rules of step 6 first (off while eta_M >= 0,
    /// on while eta_M < 0). The 0.2 s decisions make a limit cycle of decimetres and a few
    /// tenths of m/s about h_hold, the engine on for about g m / T of the time.
    ///
    /// Errors: those of [`BangOffBang::command_with_reference`], and `hold_altitude` not finite
    /// and above the touchdown altitude. Worst case: constant work, no loop.
    pub fn hover_command(
        &self,
        m: &DescentMeasurement,
        engine_was_on: bool,
        v_ref: f64,
        hold_altitude: f64,
    ) -> Result<BangOffBangCommand, GncError> {
        m.validate()?;
        GncError::finite("v_ref", v_ref)?;
        GncError::finite("hold_altitude", hold_altitude)?;
        if hold_altitude <= self.cm_height {
            return Err(GncError {
                name: "hold_altitude",
                value: hold_altitude,
                bound: "> the touchdown altitude",
            });
        }
        let p = &self.params;
        let g = self.mu / (m.r * m.r);
        let h = m.r - self.surface_radius;
        let (h1, v_e1) = self.step_1(m, engine_was_on, g, h);
        let (r11, eta_m, v_t_rel) = self.steps_3_4(m);
        if !(v_e1.is_finite() && eta_m.is_finite() && v_t_rel.is_finite()) {
            return Err(GncError { name: "v_r", value: m.v_r, bound: "small enough for finite predictions" });
        }
        let (jets, jet_rule) = self.allocate_jets(r11, v_t_rel - v_ref, m.psi_dot);
        let a_net = self.thrust / m.mass - g;
        let tilted = r11 < p.r11_attitude;
        let stops_below = v_e1 < 0.0 && (a_net <= 0.0 || h1 - v_e1 * v_e1 / (2.0 * a_net) < hold_altitude);
        let coast_stays_above = h1 + v_e1.max(0.0) * v_e1.max(0.0) / (2.0 * g) >= hold_altitude;
        let (main_engine_on, main_rule) = if tilted {
            if eta_m >= 0.0 { (false, MainEngineRule::Rule6a) } else { (true, MainEngineRule::Rule6b) }
        } else if stops_below {
            (true, MainEngineRule::Rule6c)
        } else if coast_stays_above {
            (false, MainEngineRule::Rule6a)
        } else if engine_was_on {
            (true, MainEngineRule::Rule6b)
        } else {
            (false, MainEngineRule::Rule6d)
        };
        let v_ef = if main_engine_on { 0.0 } else { f64::INFINITY };
        Ok(BangOffBangCommand { main_engine_on, main_rule, jets, jet_rule, v_e1, v_ef, r11, eta_m })
    }
}

impl BangOffBang {
    /// Step 6 with the knowledge margin `margin` = M > 0 ([`KnowledgeMargin`]), on the squared
    /// touchdown speed `s` of the predicted burn: the window of the hysteresis is
    /// [-M, threshold^2 - M]; the rules are those of [`BangOffBang::main_engine`] with
    /// `threshold <= v_Ef <= 0` read as `s` in the window, `v_Ef < threshold` as
    /// `s > threshold^2 - M` and `v_Ef > 0` as `s < -M`.
    fn main_engine_with_margin(
        &self,
        engine_was_on: bool,
        s: f64,
        threshold: f64,
        (m_h, m_v): (f64, f64),
        r11: f64,
        eta_m: f64,
    ) -> (bool, MainEngineRule) {
        let reach = if threshold < 0.0 { threshold * threshold } else { 0.0 };
        let open = self.params.knowledge.min_window;
        let (s_off, s_on) = (-m_v, reach - m_h.min((1.0 - open) * reach) - m_v);
        let in_window = s_off <= s && s <= s_on;
        let tilted = r11 < self.params.r11_attitude;
        if (!engine_was_on && in_window) || (tilted && eta_m >= 0.0) {
            (false, MainEngineRule::Rule6a)
        } else if (engine_was_on && in_window) || (tilted && eta_m < 0.0) {
            (true, MainEngineRule::Rule6b)
        } else if s > s_on && !tilted {
            (true, MainEngineRule::Rule6c)
        } else {
            (false, MainEngineRule::Rule6d)
        }
    }
}

impl BangOffBang {
    /// The final-coast test of [`KnowledgeMargin::final_coast`]: the squared speed of a free fall
    /// from the measured state (after a burn of `shutdown_delay` if the engine was on) down to
    /// the touchdown altitude, `dh` above the centre of mass now, with the knowledge margin,
    /// within the squared threshold.
    fn final_coast_is_soft(
        &self,
        m: &DescentMeasurement,
        engine_was_on: bool,
        g: f64,
        dh: f64,
        threshold: f64,
    ) -> bool {
        let p = &self.params;
        if threshold >= 0.0 || dh <= 0.0 {
            return false;
        }
        let t_burn = if engine_was_on { p.shutdown_delay } else { 0.0 };
        let a_burn = self.thrust / m.mass - g;
        let dh = dh + m.v_r * t_burn + 0.5 * a_burn * t_burn * t_burn;
        let v = m.v_r + a_burn * t_burn;
        let k = &p.knowledge;
        let sigma_h = k.altitude + k.altitude_rel * libm::fabs(dh);
        let sigma_v = k.velocity + k.velocity_rel * libm::fabs(v);
        let coast = v * v + 2.0 * g * dh;
        let margin = 2.0 * k.sigmas * (g * sigma_h + libm::fabs(v) * sigma_v);
        coast + margin <= threshold * threshold
    }
}

/// Whether the vertical motion h(t) = dh + v t + a t^2 / 2 (height above touchdown `dh`, the
/// engine state just decided held, model §9 prediction model) reaches 0 for some t in
/// [0, horizon]. The minimum of the parabola over the window is at an end or at its vertex.
fn touches_down_within(dh: f64, v: f64, a: f64, horizon: f64) -> bool {
    if horizon <= 0.0 {
        return false;
    }
    let at = |t: f64| dh + v * t + 0.5 * a * t * t;
    let mut lowest = dh.min(at(horizon));
    if a > 0.0 {
        let vertex = -v / a;
        if vertex > 0.0 && vertex < horizon {
            lowest = lowest.min(at(vertex));
        }
    }
    lowest <= 0.0
}

/// The allocation with its torque pulses removed: attitude becomes off, a 5(c) split becomes
/// translation for the whole interval.
fn without_torque(jets: JetAllocation) -> JetAllocation {
    match jets {
        JetAllocation::Attitude | JetAllocation::Off => JetAllocation::Off,
        JetAllocation::Split { direction, .. } | JetAllocation::Translation { direction } => {
            JetAllocation::Translation { direction }
        }
    }
}
