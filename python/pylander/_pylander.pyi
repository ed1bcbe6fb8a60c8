"""Type stubs of the native extension ``pylander._pylander`` (checked by ``mypy.stubtest``)."""

import os
from collections.abc import Mapping
from typing import Any, Final, Literal, final, overload

import numpy as np
import numpy.typing as npt
import pandas as pd
from typing_extensions import Self, disjoint_base

__all__ = [
    "Campaign",
    "Config",
    "CampaignDirLock",
    "FlatSolution",
    "GuidanceError",
    "FSW_LOG_COLUMNS",
    "HISTORY_COLUMNS",
    "INITIAL_COLUMNS",
    "MAX_IN_MEMORY_RUNS",
    "MAX_RUNS",
    "MAX_THREADS",
    "RUN_COLUMNS",
    "RUN_COLUMN_KINDS",
    "Run",
    "Section",
    "__version__",
    "dispersed_initial",
    "fly_batch",
    "finish_campaign_dir",
    "lock_campaign_dir",
    "mean_thrust_acceleration",
    "merge_accumulators",
    "monte_carlo",
    "prepare_campaign_dir",
    "resolve_config",
    "optimal_phase_a",
    "run_chunk",
    "run_chunk_to_dir",
    "simulate",
    "solve_flat_guidance",
    "summarize",
    "touchdown_outcome",
    "verify_campaign",
]

__version__: Final[str]
HISTORY_COLUMNS: Final[list[str]]
RUN_COLUMNS: Final[list[str]]
RUN_COLUMN_KINDS: Final[dict[str, Literal["float", "int", "bool", "text"]]]
"""The kind of each runs.csv column (what to parse it as: a float column of whole numbers is
still float; an empty text cell is null)."""
FSW_LOG_COLUMNS: Final[list[str]]
"""The columns of :attr:`Run.fsw_log` and of the CLI's ``fsw_log_<I>.csv`` (docs/outputs-fsw-log.md)."""
MAX_RUNS: Final[int]
"""lander_sim::MAX_RUNS (1,000,000,000): the most runs one campaign may have (``run_chunk``'s ``end``)."""
MAX_IN_MEMORY_RUNS: Final[int]
"""lander_sim::MAX_IN_MEMORY_RUNS (10,000,000): the most run records one in-memory call may hold
(``monte_carlo``'s ``runs``, a chunk's ``end - start``)."""
MAX_THREADS: Final[int]
"""lander_sim::montecarlo::MAX_THREADS (1024): the most worker threads a campaign or chunk may ask for."""

_ArrayLike = npt.ArrayLike
_FloatArray = npt.NDArray[np.float64]
_ConfigLike = Config | dict[str, dict[str, Any]] | str | os.PathLike[str] | None

class GuidanceError(RuntimeError):
    """Phase (a) flat guidance found no solution (no convergence, or the iteration diverged)."""

# ---------------------------------------------------------------------------------------------
# Configuration

@final
class Config:
    """The whole configuration of a simulation or campaign (this project's defaults by default)."""

    def __init__(self) -> None: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __ne__(self, value: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]
    @staticmethod
    def default() -> Config: ...
    @staticmethod
    def paper_rules() -> Config: ...
    @staticmethod
    def from_toml(path: str | os.PathLike[str]) -> Config: ...
    @staticmethod
    def from_toml_string(text: str) -> Config: ...
    @staticmethod
    def from_dict(d: dict[str, dict[str, Any]]) -> Config: ...
    @staticmethod
    def from_json(text: str) -> Config: ...
    def to_dict(self) -> dict[str, dict[str, Any]]: ...
    def to_toml(self) -> str: ...
    def to_json(self) -> str: ...
    def update(self, d: dict[str, dict[str, Any]]) -> None: ...
    def copy(self) -> Config: ...
    def __copy__(self) -> Config: ...
    def __deepcopy__(self, _memo: Any) -> Config: ...
    def __reduce__(self) -> tuple[Any, tuple[str]]: ...
    def periselenium_speed(self) -> float: ...
    # BEGIN GENERATED SECTION PROPERTIES: written by scripts/gen_stubs.py from the Rust sources, do not edit
    @property
    def moon(self) -> MoonSection:
        """Moon constants."""
    @property
    def vehicle(self) -> VehicleSection:
        """Vehicle."""
    @property
    def orbit(self) -> OrbitSection:
        """Initial orbit and attitude."""
    @property
    def phase_a(self) -> PhaseASection:
        """Phase (a) guidance: the flight software's own section (gnc-core)."""
    @property
    def phase_b(self) -> PhaseBSection:
        """Phase (b) guidance: the flight software's own section (gnc-core)."""
    @property
    def control(self) -> ControlSection:
        """Attitude control: the flight software's own section (gnc-core)."""
    @property
    def pwm(self) -> PwmSection:
        """PWM: the flight software's own section (gnc-core)."""
    @property
    def thrust_estimation(self) -> ThrustEstimationSection:
        """Thrust estimation from the accelerometer: the flight software's own section (gnc-core;
        off by default)."""
    @property
    def delay_estimation(self) -> DelayEstimationSection:
        """Identification of the engine delays from the accelerometer: the flight software's own
        section (gnc-core; off by default)."""
    @property
    def dispersions(self) -> DispersionsSection:
        """Monte Carlo dispersions."""
    @property
    def envelope(self) -> EnvelopeSection:
        """Soft-touchdown envelope."""
    @property
    def integrator(self) -> IntegratorSection:
        """Integrator."""
    @property
    def navigation(self) -> NavigationSection:
        """Navigation errors (model §11; all 0: perfect knowledge)."""
    @property
    def actuators(self) -> ActuatorsSection:
        """Actuator errors (model §11; all 0: the nominal engine and jets)."""
    @property
    def mass_properties(self) -> MassPropertiesSection:
        """Mass-property errors (model §11; 0: the nominal inertia)."""
    @property
    def target(self) -> TargetSection:
        """The landing site and its ignition rule (model §13; no site: the paper's free range)."""
    # END GENERATED SECTION PROPERTIES

@disjoint_base
class Section:
    """A view of one section of a :class:`Config`, the base of the ``...Section`` classes.

    Setting a field changes the configuration it came from, validated at once (``ValueError``
    naming the field, the configuration unchanged); a value of the wrong type is a ``TypeError``.
    ``XSection(cfg)`` is the same view as the attribute of ``cfg``.
    """

    def __new__(cls, config: Config) -> Self: ...
    def to_dict(self) -> dict[str, Any]: ...

# The section classes: one per section of lander_sim::Config and per nested struct, each field
# with its Rust type and doc comment.
# BEGIN GENERATED SECTIONS: written by scripts/gen_stubs.py from the Rust sources, do not edit
@final
class MoonSection(Section):
    """Moon constants (model §1)."""

    mu: float
    """Gravitational parameter mu, m^3/s^2."""
    radius: float
    """Equatorial radius R_M, m."""
    j2: float
    """Oblateness J2 (0 switches the J2 term off)."""
    rotation_rate: float
    """Rotation rate omega_M, rad/s."""


@final
class VehicleSection(Section):
    """Vehicle, main engine and side jets (model §2)."""

    mass: float
    """Initial mass m0, kg."""
    dry_mass: float
    """Dry mass, kg: a run whose mass falls to it has exhausted its propellant and fails."""
    inertia_zz: float
    """Initial moment of inertia about z_b, I_zz,0, kg m^2 (J_z scales with the mass)."""
    diameter: float
    """Cylinder diameter D, m: the lever of the side-jet couple (M = D F_SJ)."""
    cm_height: float
    """Height of the centre of mass above the pads, m (touchdown altitude of the CM)."""
    pad_offset: float
    """Half-distance of the in-plane pads 3 and 4 from the axis, m."""
    thrust: float
    """Main-engine thrust T, N (constant)."""
    main_exhaust_velocity: float
    """Main-engine effective exhaust velocity c_M, m/s."""
    jet_thrust: float
    """Thrust of one side jet at t = 0, N."""
    jet_blowdown_time: float
    """Blow-down time constant of the side jets, s: F_SJ(t) = F_SJ,0 exp(-t / tau)."""
    jet_exhaust_velocity: float
    """Side-jet effective exhaust velocity c_SJ, m/s."""
    engine_arm: float
    """Distance of the main engine's thrust point behind the centre of mass along -x_b, m: the
    lever of a thrust misalignment (model §11; no effect without one)."""


@final
class OrbitSection(Section):
    """The initial orbit and nominal attitude at periselenium (paper Sect. 6)."""

    periselenium_altitude: float
    """Periselenium altitude, m."""
    aposelenium_altitude: float
    """Aposelenium altitude, m."""
    psi0_deg: float
    """Nominal initial attitude psi_0, deg (-90: against the velocity)."""
    rate0_deg_s: float
    """Nominal initial rate, deg/s."""


@final
class PhaseASection(Section):
    """Phase (a) as configured: the ``[phase_a]`` section of a configuration. The fields every law
    shares, the law, and each law's own settings in a sub-section (``[phase_a.flat]``)."""

    hover_altitude: float
    """Altitude of the hover point that ends phase (a), H_int, m (50)."""
    dt: float
    """Guidance sampling interval dt_a, s (5)."""
    guidance: Literal["flat", "optimal"]
    """The law that flies phase (a) (``"flat"``)."""
    @property
    def flat(self) -> PhaseAFlatSection:
        """Settings of the flat law."""
    @property
    def optimal(self) -> PhaseAOptimalSection:
        """Settings of the optimal law (``[phase_a.optimal]``)."""


@final
class PhaseAFlatSection(Section):
    """Solver settings of the flat law: the ``[phase_a.flat]`` section of a configuration."""

    theta0_guess_deg: float
    """theta_0^(G) of the first guess (Eq. 19), deg (180)."""
    thetaf_guess_deg: float
    """theta_f^(G) of the first guess (Eq. 19), deg (120)."""
    tolerance: float
    """Convergence tolerance on the max-abs residual (m and m/s)."""
    max_iterations: int
    """Maximum Newton iterations."""


@final
class PhaseAOptimalSection(Section):
    """Solver settings of the optimal law: the ``[phase_a.optimal]`` section of a configuration."""

    steps: int
    """RK4 steps over [0, t_f] of a solve without a warm start (32)."""
    warm_steps: int
    """RK4 steps over [0, t_f] of a solve from a warm start (16): the flight computer's
    re-solve at every sample after the first (model §12: against 64 steps, t_f within 1e-5 s
    and the attitude command over the next sample within 1e-5 rad; with the terminal tilt
    limit within 1e-4 s and 1e-3 rad)."""
    tolerance: float
    """Convergence tolerance on the max-abs residual (m and m/s) (1e-6)."""
    max_iterations: int
    """Maximum Newton iterations per start (30)."""
    terminal_tilt_deg: float
    """The flight problem's terminal tilt limit (model §12, "Terminal tilt"): the thrust within
    this angle of the local vertical at the hover point, deg (35; 180 or more: no limit)."""
    terminal_tilt_rate_deg_s: float
    """Rate at which the tilt limit closes towards ``terminal_tilt_deg``, deg/s (10)."""
    terminal_tilt_accel_deg_s2: float
    """Angular deceleration with which the limit comes to rest at the hover point, deg/s^2 (5)."""


@final
class PhaseBSection(Section):
    """Thresholds and options of the bang-off-bang scheme (model §3.2, 9): the ``[phase_b]`` section
    of a configuration. ``Default`` is this project's scheme; ``BangOffBangParams::paper_rules``
    the paper's literal rules."""

    dt: float
    """Sampling interval dt_b, s (0.2)."""
    v_r_threshold: float
    """v_r,th, m/s (-1)."""
    r11_attitude: float
    """R11 below which attitude has priority (0.9)."""
    r11_vertical: float
    """R11 above which the body counts as vertical (0.999)."""
    v_t_rel_tolerance: float
    """|v_t,R| tolerance, m/s (0.1)."""
    rate_gate_deg_s: float
    """Rate gate of step 5(a), deg/s (2): attitude has priority while |psi'| exceeds it (this
    project's reading of the paper, model §3.2 step 5); a negative value switches it off."""
    surface_relative_eta: bool
    """eta_M with the surface-relative velocity (true) or the inertial one (false)."""
    pad_lever: float
    """Lever of the outermost in-plane pad from the body axis, m (this project's addition; 0 is
    the paper's rule). Step 6 then uses the lower threshold v_r,th + pad_lever |psi'|, so that
    the pads, which land at v_r -/+ psi' * lever, stay above v_r,th and not only the centre of
    mass."""
    v_r_guard: float
    """Guard band of step 6, m/s (this project's addition; 0 is the paper's rule): the lower
    threshold is raised by it to absorb the errors of the flight software's prediction model
    (constant g without J2, flat ground, vertical thrust, constant mass). Seen in the paper's
    campaign: those errors reach a few 1e-5 m/s over the last interval."""
    terminal_jet_horizon: float
    """Terminal horizon of the side jets, s (this project's addition; 0 is the paper's rule):
    when touchdown is predicted within this time of t_k, no torque pulse is fired in
    [t_k, t_k+1] (attitude becomes off, a 5(c) split becomes translation). The pad margin of
    step 6 uses the rate measured at t_k; a pulse after the last decision can change the rate,
    and so the pads' velocities by ``pad_lever`` times that change, when no decision is left to
    correct them. Covering two intervals (0.4 s) also keeps the rate the final decision
    sees from changing in the interval before it."""
    ignition_delay: float
    """The main engine's ignition delay the flight software knows, s (0: the paper's
    instantaneous engine): thrust starts this long after an on command. Steps 1-2 then
    predict the braking burn from t_k+1 + ignition_delay (model §11)."""
    shutdown_delay: float
    """The main engine's shutdown delay the flight software knows, s (0: the paper's): thrust
    stops this long after an off command, so the coast of step 1 starts with a burn of
    this length when the engine was on."""
    @property
    def knowledge(self) -> PhaseBKnowledgeSection:
        """The knowledge margin of step 6 (model §11; off by default, the paper's rule)."""


@final
class PhaseBKnowledgeSection(Section):
    """The knowledge margin of step 6 (``[phase_b.knowledge]``, model §11): what the flight software
    assumes about its navigation errors (1-sigma), and how many sigmas of margin it keeps.

    Steps 1-2 predict the squared touchdown speed of the next braking burn,
    s = v_E1^2 - 2 a (h_1 - h_td) (negative when the burn stops the vehicle above h_td). An
    altitude error dh and a velocity error dv change it by 2 a dh and 2 v_E1 dv, so its sigma is
    sigma_s = 2 sqrt((a sigma_h)^2 + (v_E1 sigma_v)^2): centimetres of altitude are ~1 (m/s)^2 near
    the ground, where the touchdown speed itself is at most 1 m/s. With ``sigmas`` = k > 0, step 6
    moves its window [0, v_th^2] of s by the margins M_h = 2 k a sigma_h and M_v = 2 k |v_E1|
    sigma_v: the engine goes on when s exceeds v_th^2 - min(M_h, (1 - min_window) v_th^2) - M_v
    and off when s falls below -M_v. High and fast, M_v is large and every burn stops the vehicle
    above the ground; low and slow it shrinks, and the last burn starts from a low speed, with
    the altitude margin taken from the window."""

    sigmas: float
    """Margin in sigmas, k (0: off)."""
    altitude: float
    """Altitude knowledge sigma, m."""
    altitude_rel: float
    """Altitude knowledge sigma, fraction of the altitude."""
    velocity: float
    """Radial-velocity knowledge sigma, m/s."""
    velocity_rel: float
    """Radial-velocity knowledge sigma, fraction of |v_r|."""
    delay: float
    """Knowledge sigma of the engine's delays, s: a burn that starts dt later than predicted
    lands as if the velocity were off by (a + g) dt."""
    min_window: float
    """Fraction of the window v_th^2 the altitude margin always leaves open, in (0, 1] (0.25):
    low and slow the altitude term would otherwise close the window, and every burn would
    stop the vehicle above the ground (a hover limit cycle of the 0.2 s decisions)."""
    final_coast: bool
    """Final coast (this project's addition; false: off): the engine goes off, or stays off,
    when a free fall from now (after the shutdown delay's burn if the engine was on) reaches
    the touchdown altitude at a speed inside the threshold with the margin, i.e.
    c + 2 k (g sigma_h + |v| sigma_v) <= v_th^2 with c = v^2 + 2 g (h - h_td). Near the ground
    the burn's prediction s stays above the shifted window for a vehicle a few decimetres
    up and slow, and it hovers in 0.2 s burns (up to minutes); the coast from there is soft."""


@final
class ControlSection(Section):
    """The attitude controller as configured: the ``[control]`` section of a configuration. The
    flight computer turns it into ``AdaptiveGains`` and the initial estimates."""

    damping: float
    """Damping ratio zeta of the error dynamics (0.7): beta1 = 2 zeta omega_n."""
    natural_frequency: float
    """Natural frequency omega_n of the error dynamics, 1/s (4): beta0 = omega_n^2."""
    gamma: float
    """Adaptation gain gamma (100)."""
    inertia_estimate_factor: float
    """Initial estimate of J_z as a fraction of the vehicle's nominal I_zz,0 (1)."""
    inertia_rate_estimate: float
    """Initial estimate of J_z', kg m^2/s (0)."""
    freeze_adaptation_when_saturated: bool
    """Anti-windup (this project's addition): skip the adaptation update in a control cycle whose
    torque command saturates the side jets (|M_c| >= M_max), where the law's premise
    M_z = M_c fails. ``false`` gives the paper's law."""
    inertia_estimate_min: float
    """Projection of the J_z estimate (this project's addition; 0 is the paper's unbounded law):
    before each cycle the estimate is kept at or above this fraction of the flight software's
    mass-scaled nominal inertia I_zz,0 m / m_0 (its mass estimate m, the vehicle's initial
    mass m_0). 0: no lower bound."""
    inertia_estimate_max: float
    """Upper bound of the projection, the same fraction (0: no upper bound). Eq. 22 moves the
    estimate little over a descent (no persistent excitation) while J_z falls with the mass,
    so at touchdown the estimate stays near I_zz,0, about twice J_z; a vehicle whose inertia
    is also well below nominal then sees a loop gain of 3-4 and a limit cycle of the jets."""


@final
class PwmSection(Section):
    """The modulator as configured: the ``[pwm]`` section of a configuration."""

    duty_cycle: float
    """Duty cycle DC, s (0.1): also the period of the controller and of its adaptation."""
    min_on_time: float
    """Minimum on-time t_on,min, s (0.01)."""


@final
class ThrustEstimationSection(Section):
    """The ``[thrust_estimation]`` section: the flight software's thrust estimator."""

    time_constant: float
    """Time constant of the first-order filter on the measured thrust, s (0: no estimation,
    the nominal thrust; the paper)."""


@final
class DelayEstimationSection(Section):
    """The ``[delay_estimation]`` section: the flight software's identification of the engine delays."""

    enabled: bool
    """Identify the delays in flight (false: the configured ``phase_b`` delays; the paper)."""
    prior_weight: float
    """How many observations the configured delay is worth in the mean (1)."""


@final
class DispersionsSection(Section):
    """Monte Carlo dispersions, 1-sigma, zero mean (model §7)."""

    r0_sigma: float
    """Initial radius, m."""
    v0_sigma: float
    """Magnitude of the initial velocity error, m/s (direction uniform in the plane)."""
    psi0_sigma_deg: float
    """Initial attitude, deg."""
    rate0_sigma_deg_s: float
    """Initial rate, deg/s."""


@final
class EnvelopeSection(Section):
    """The soft-touchdown envelope used to count successes (model §9). Every pad must meet the
    velocity bounds too."""

    v_r_min: float
    """Lowest radial velocity, m/s."""
    v_r_max: float
    """Highest radial velocity, m/s."""
    v_t_rel_max: float
    """Largest |v_t,R|, m/s."""
    tilt_max_deg: float
    """Largest tilt from vertical, deg."""
    rate_max_deg_s: float
    """Largest |psi'|, deg/s."""


@final
class IntegratorSection(Section):
    """Integration and run limits (model §6)."""

    max_step: float
    """Largest RK4 step between events, s."""
    time_limit: float
    """A run that has not touched down by then fails, s. The work of one run is bounded through
    it: ``time_limit / max_step + 3 time_limit / pwm.duty_cycle`` (RK4 steps and event
    segments, each a row of a history) must not exceed ``MAX_STEPS_PER_RUN``."""
    touchdown_tolerance: float
    """Touchdown root-finding tolerance on the altitude, m."""


@final
class NavigationSection(Section):
    """Navigation errors (model §11), 1-sigma. Biases are drawn once per run, noises at every
    measurement instant. An absolute and a relative term are drawn independently (an offset and
    a scale-factor error of the sensor)."""

    altitude_bias: float
    """Altitude offset bias, m."""
    altitude_bias_rel: float
    """Altitude scale-factor bias, fraction of the altitude."""
    altitude_noise: float
    """Altitude white noise, m."""
    altitude_noise_rel: float
    """Altitude white noise, fraction of the altitude."""
    velocity_bias: float
    """Velocity offset bias, m/s, drawn independently on v_r and v_t."""
    velocity_bias_rel: float
    """Velocity scale-factor bias, fraction of the surface-relative speed, on v_r and v_t."""
    velocity_noise: float
    """Velocity white noise, m/s, on v_r and v_t."""
    velocity_noise_rel: float
    """Velocity white noise, fraction of the surface-relative speed, on v_r and v_t."""
    attitude_bias_deg: float
    """Attitude bias, deg."""
    attitude_noise_deg: float
    """Attitude white noise, deg."""
    rate_bias_deg_s: float
    """Rate bias, deg/s."""
    rate_noise_deg_s: float
    """Rate white noise, deg/s."""
    mass_bias_rel: float
    """Mass-knowledge bias: the flight software's mass is m (1 + b)."""
    accelerometer_bias: float
    """Accelerometer bias on the specific force along x_b, m/s^2. The accelerometer delivers
    the mean specific force over each control cycle (an IMU's delta-velocity divided by the
    cycle), read only by a flight computer whose ``[thrust_estimation]`` or
    ``[delay_estimation]`` is on."""
    accelerometer_bias_rel: float
    """Accelerometer scale-factor bias (fraction of the specific force)."""
    accelerometer_noise: float
    """Accelerometer white noise per sample (per control cycle), m/s^2."""
    downrange_bias: float
    """Along-track position bias, m (model §13: the knowledge of a terrain-relative navigation
    fix against its map): the measured right ascension is xi + b / R_M. Applied only with a
    landing site (``[target] site_downrange_km``): a free-range descent does not use its
    position along track."""
    downrange_noise: float
    """Along-track position white noise per navigation instant, m (applied only with a site, as
    ``downrange_bias``; drawn from a stream of its own)."""


@final
class ActuatorsSection(Section):
    """Actuator errors (model §11), 1-sigma per run; the delays are deterministic."""

    thrust_bias_rel: float
    """True main thrust T (1 + b)."""
    exhaust_velocity_bias_rel: float
    """True main exhaust velocity c_M (1 + b)."""
    ignition_delay: float
    """Time from an engine-on command to thrust, s (deterministic)."""
    shutdown_delay: float
    """Time from an engine-off command to no thrust, s (deterministic)."""
    misalignment_deg: float
    """Thrust direction off x_b in the plane of motion, deg."""
    cm_offset: float
    """Lateral offset of the centre of mass from the thrust axis, along y_b, m."""
    jet_thrust_bias_rel: float
    """True side-jet thrust F_SJ(t) (1 + b)."""


@final
class MassPropertiesSection(Section):
    """Mass-property errors (model §11), 1-sigma per run."""

    inertia_bias_rel: float
    """True I_zz,0 (1 + b); the flight software keeps its configured estimate."""


@final
class TargetSection(Section):
    """The landing site and the ignition rule of a descent to it (model §13). Without a site
    (``site_downrange_km`` absent, the default) the descent is the paper's: ignition at t = 0 and a
    free final downrange, and nothing else of this section is read.

    The other fields are the flight software's ignition settings (model §13); their defaults serve
    the shipped scenario (``configs/pinpoint.toml``, the ideal world): setting the site alone is
    enough."""

    site_downrange_km: float | None
    """Surface distance of the site downrange of the start's ground point at t = 0, km
    (model §13: the site is fixed on the rotating Moon, xi_site(t) = s_site / R_M +
    omega_M t). Absent: the paper's free-range descent."""
    coast_limit_s: float
    """The longest coast before ignition, s: the flight computer ignites by then, and phase (a)
    stretches its arc to a site still beyond the reach; a site more than 50 km beyond the
    reach there (or more than 5 km short of it at the first sample) is that run's failure
    ``site_unreachable``."""
    ignition_margin_km: float | None
    """Ignition margin, km: the flight computer ignites when the site is within the predicted
    reach of the braking arc (the minimum-time arc) plus this margin (model §13; negative:
    the site short of the reach, which the targeting shortens). Absent: the law's own for
    the ideal world, where thrust and mass are known, ``Target::margin_km`` (1.5 km for the
    flat law, 0 for the optimal law)."""
    ignition_floor_m: float
    """Latest-ignition floor, m: the flight computer ignites no later than when the predicted
    arc's lowest altitude falls to it (model §13), whatever the reach."""
    site_horizon_s: float | None
    """Phase (a) targets the site while its solution has more than this to go, s; the last
    samples fly the free-range problem to the hover point (0: the site to the end). Absent:
    the law's own, ``Target::horizon`` (40 s for the flat law, 60 s for the optimal law)."""
    @property
    def hold(self) -> TargetHoldSection:
        """Phase (b)'s hold of the site (``[target.hold]``, gnc-core's section, model §13.5): the
        bounded reference horizontal velocity step 5 tracks."""
    @property
    def along_track(self) -> TargetAlongTrackSection:
        """Phase (b)'s along-track estimate (``[target.along_track]``, gnc-core's section, model
        §13.5): what the flight software assumes of its position fixes and velocimeter."""
    @property
    def recoast(self) -> TargetRecoastSection:
        """The mid-course coast (``[target.recoast]``, gnc-core's ``RecoastParams`` with the margin
        the law's own when absent, model §13.4): off unless ``check_s`` > 0."""
    @property
    def raise_burn(self) -> TargetRaiseBurnSection:
        """The raise of a sinking start (``[target.raise_burn]``, gnc-core's section, model §13.4): on
        unless ``max_s`` = 0."""


@final
class TargetHoldSection(Section):
    """Parameters of the site hold (``reference_velocity``)."""

    time_constant_s: float
    """Time constant of the approach to the site, s (> 0; 4)."""
    max_speed_m_s: float
    """Largest |v_ref|, m/s (> 0; 1)."""
    taper_altitude_m: float
    """Altitude above which v_ref is not tapered, m (> ``touchdown_altitude_m``; 10)."""
    touchdown_altitude_m: float
    """Altitude of the centre of mass at touchdown, where v_ref is 0, m (finite; 0.95)."""
    capture_radius_m: float
    """Largest |error| phase (b) pursues, m (> 0; 15): beyond it v_ref is 0 and the vehicle
    lands where phase (a) left it. Phase (b)'s authority is metres (13.5 m rest to rest in
    10 s, model §13.5); pursuing a site beyond it translates through the whole of phase (b),
    which starves the attitude loop (translation intervals apply no torque) and lands at the
    rate bound."""
    hover_altitude_m: float
    """Hover altitude, m (40; 0: off; else > ``taper_altitude_m`` and at most phase (a)'s hover
    point): where phase (a) leaves more than a descent can correct, phase (b) first holds
    its centre of mass at this altitude (``crate::BangOffBang::hover_command``) and
    translates towards the site at up to ``hover_speed_m_s``; it descends once the error it
    believes and the estimate's own sigma are within ``hover_release_m``, the body vertical
    (R11 >= ``phase_b.r11_vertical``) and the along-track speed within ``max_speed_m_s`` (or
    after ``hover_limit_s``). About 0.4 kg/s of main-engine propellant while it hovers
    (m g / c_M)."""
    hover_speed_m_s: float
    """Largest |v_ref| while hovering, m/s (> 0; 5)."""
    hover_braking_m_s2: float
    """Deceleration the hover's v_ref asks for as it nears the site, m/s^2 (> 0; 0.25, half the
    side jets' 0.54 m/s^2): |v_ref| <= sqrt(2 a |e|) (``hover_velocity``)."""
    hover_range_m: float
    """Largest |error| phase (b) hovers to, m (> 0; 1,000): beyond it the descent starts at once
    (a site given up by kilometres is not worth minutes of hover)."""
    hover_release_m: float
    """|error| (and sigma of the along-track estimate) within which the hover ends and the
    descent starts, m (> 0 and at most ``capture_radius_m``; 2)."""
    hover_limit_s: float
    """Longest hover, s (> 0; 240): then the descent starts wherever the vehicle is."""


@final
class TargetAlongTrackSection(Section):
    """Parameters of the along-track estimate: what the flight software assumes of its sensors."""

    fix_noise_m: float
    """1-sigma noise of one position fix, m (> 0; 5, a TRN-class system, model §13)."""
    velocity_noise_m_s: float
    """1-sigma noise of the measured velocity, m/s (> 0; 0.01, the velocimeter)."""
    initial_error_m: float
    """1-sigma uncertainty of the first estimate, m (> 0; 100)."""


@final
class TargetRecoastSection(Section):
    """The mid-course coast (``[target.recoast]`` in a configuration, model §13.4): what the flight
    computer does once it has measured its thrust. At ignition it predicts the reach with the
    thrust it assumes; thrust, mass and exhaust-velocity errors move the arc's end by kilometres
    (3.7 km, 1 sigma, with the reference budget), which no steering of a constant-thrust arc
    corrects safely (a stretched minimum-time arc dives, a shortened one costs tens of seconds).
    With an ignition margin that keeps the site beyond the reach, ``check_s`` after ignition it
    predicts the reach again and, the site still beyond it by more than ``threshold_m``, cuts the
    engine and coasts until the site is ``margin_m`` beyond the reach."""

    check_s: float
    """When the reach is predicted again, s after ignition (finite, >= 0; 0: never, the
    default). Phase (a) flies the free-range problem until then."""
    threshold_m: float
    """The site's distance beyond the reach at the check that starts a mid-course coast, m
    (finite, >= 0; 300)."""
    margin_m: float | None
    """The mid-course coast ends (the engine ignites again) when the site lies no more than this
    beyond the reach, m (finite). Absent: the law's own, ``Recoast::margin_m_for`` (1,500 m for
    the flat law, 0 for the optimal law: the ignition margins of the ideal world, the
    thrust then measured; docs/site.md, "The margins of another vehicle")."""
    max_short_m: float
    """At the check, a site short of the reach by more than this is given up and phase (a)
    flies the free-range problem, m (finite, >= 0; 2,000: 2 km short costs about 1 s, 5 km
    24 s, model §13.3, and the site problem's solve grows unreliable)."""


@final
class TargetRaiseBurnSection(Section):
    """The raise's parameters (``[target.raise_burn]`` in a configuration, model §13.4)."""

    max_s: float
    """The longest raise, s (finite, >= 0; 0: no raise, a latest ignition gives the site up;
    60: a sink of 200 m/s is arrested in about 55 s at the paper's thrust, 3.6 m/s^2 up)."""
    end_v_r_m_s: float
    """The raise ends once the radial velocity is at least this, m/s (finite, >= 0; 0)."""


__all__ += [
    "MoonSection",
    "VehicleSection",
    "OrbitSection",
    "PhaseASection",
    "PhaseAFlatSection",
    "PhaseAOptimalSection",
    "PhaseBSection",
    "PhaseBKnowledgeSection",
    "ControlSection",
    "PwmSection",
    "ThrustEstimationSection",
    "DelayEstimationSection",
    "DispersionsSection",
    "EnvelopeSection",
    "IntegratorSection",
    "NavigationSection",
    "ActuatorsSection",
    "MassPropertiesSection",
    "TargetSection",
    "TargetHoldSection",
    "TargetAlongTrackSection",
    "TargetRecoastSection",
    "TargetRaiseBurnSection",
]
# END GENERATED SECTIONS

# ---------------------------------------------------------------------------------------------
# Phase (a) guidance

@final
class FlatSolution:
    """A converged solution of the flat minimum-time problem, with the problem it solves."""

    @property
    def lambda1(self) -> float: ...
    @property
    def lambda3(self) -> float: ...
    @property
    def t_go(self) -> float: ...
    @property
    def iterations(self) -> int: ...
    @property
    def residual(self) -> float: ...
    @property
    def problem(self) -> dict[str, float]: ...
    @overload
    def theta(self, t: float) -> float: ...
    @overload
    def theta(self, t: _ArrayLike) -> _FloatArray: ...
    @overload
    def theta_dot(self, t: float) -> float: ...
    @overload
    def theta_dot(self, t: _ArrayLike) -> _FloatArray: ...
    @overload
    def attitude_command(self, t: float, xi_k: float = 0.0) -> tuple[float, float, float]: ...
    @overload
    def attitude_command(
        self, t: _ArrayLike, xi_k: float = 0.0
    ) -> tuple[_FloatArray, _FloatArray, _FloatArray]: ...
    @overload
    def state(self, t: float) -> tuple[float, float, float]: ...
    @overload
    def state(self, t: _ArrayLike) -> tuple[_FloatArray, _FloatArray, _FloatArray]: ...
    def shifted(self, elapsed: float) -> tuple[float, float, float]: ...
    def as_tuple(self) -> tuple[float, float, float]: ...

def solve_flat_guidance(
    x0: float,
    vx0: float,
    vy0: float,
    g: float,
    a: float,
    x_f: float,
    vy_f: float,
    guess: tuple[float, float, float] | FlatSolution | None = None,
    *,
    tolerance: float | None = None,
    max_iterations: int | None = None,
) -> FlatSolution:
    """Solves the flat minimum-time problem of one phase (a) sample (paper Eqs. 3-20)."""

def mean_thrust_acceleration(thrust: float, mass: float, exhaust_velocity: float, dt: float) -> float:
    """Mean thrust acceleration over one guidance interval (paper Eq. 20), m/s^2."""

# ---------------------------------------------------------------------------------------------
# One descent

@final
class Run:
    """One flown descent: its record and, when recorded, its time history."""

    @property
    def index(self) -> int: ...
    @property
    def seed(self) -> int | None: ...
    @property
    def success(self) -> bool: ...
    @property
    def failure(self) -> str | None: ...
    @property
    def initial(self) -> dict[str, float]: ...
    @property
    def touchdown(self) -> dict[str, Any]: ...
    @property
    def phase_change(self) -> dict[str, float] | None: ...
    @property
    def record(self) -> dict[str, Any]: ...
    @property
    def history(self) -> dict[str, npt.NDArray[Any]] | None: ...
    def history_frame(self) -> pd.DataFrame: ...
    @property
    def fsw_log(self) -> pd.DataFrame | None: ...
    @property
    def config(self) -> Config: ...

def simulate(
    config: _ConfigLike = None,
    *,
    seed: int = 1,
    run_index: int = 0,
    initial: dict[str, float] | None = None,
    record: bool = True,
    dispersion_scale: float = 1.0,
    error_scale: float = 1.0,
    optimality: bool = False,
    fsw_log: bool = False,
) -> Run:
    """Flies one descent (run ``run_index`` of campaign ``seed``, or from ``initial``).

    ``optimality=True`` also solves the run's minimum-time phase (a) (model §12) into the
    record's ``phase_a_optimal_s`` and ``optimality_gap``. ``fsw_log=True`` logs every call of
    the flight computer (:attr:`Run.fsw_log`; a seeded run only).
    """

def optimal_phase_a(
    config: _ConfigLike = None,
    *,
    initial: dict[str, float] | None = None,
    samples: int = 200,
    site_downrange_km: float | None = None,
) -> dict[str, Any]:
    """The minimum-time phase (a) from ``initial`` (model §12): ``t_f`` and sampled lists; with a
    landing site (``site_downrange_km`` or the configuration's), the minimum time to it from that
    start (model §13), with ``miss_m``."""

def touchdown_outcome(
    config: _ConfigLike = None,
    *,
    slope_deg: float,
    v_tangential: float,
    v_normal: float,
    tilt_deg: float = 0.0,
    rate_deg_s: float = 0.0,
    pad_catches: bool = True,
) -> dict[str, Any]:
    """Does it stay up after the first pad contact on a slope (docs/terrain.md): ``tipped``,
    ``resting_tilt_deg`` and the energy method's ``tip_margin``."""

def dispersed_initial(
    config: _ConfigLike = None,
    *,
    seed: int = 1,
    run_index: int = 0,
    dispersion_scale: float = 1.0,
) -> dict[str, float]:
    """The dispersed start of run ``run_index`` of campaign ``seed``, without flying it."""

# ---------------------------------------------------------------------------------------------
# Campaigns

@final
class Campaign:
    """A finished Monte Carlo campaign: one record per run in index order and its statistics."""

    @property
    def summary(self) -> dict[str, Any]: ...
    def summary_json(self) -> str: ...
    @property
    def runs(self) -> dict[str, npt.NDArray[Any]]: ...
    @property
    def seed(self) -> int: ...
    @property
    def dispersion_scale(self) -> float: ...
    @property
    def error_scale(self) -> float: ...
    @property
    def config(self) -> Config: ...
    def to_pandas(self) -> pd.DataFrame: ...
    def to_parquet(self, path: str | os.PathLike[str]) -> None: ...
    def to_csv(self, path: str | os.PathLike[str]) -> None: ...
    # ``index`` is in ``0..len(self)``: ``ValueError`` naming ``index`` otherwise (negative too).
    def record(self, index: int) -> dict[str, Any]: ...
    def touchdown(self, index: int) -> dict[str, Any]: ...
    def initial(self, index: int) -> dict[str, float]: ...
    def rerun(self, index: int, *, record: bool = True, fsw_log: bool = True) -> Run: ...
    def __len__(self) -> int: ...

def monte_carlo(
    config: _ConfigLike = None,
    *,
    runs: int = 100,
    seed: int = 1,
    threads: int | None = None,
    dispersion_scale: float = 1.0,
    error_scale: float = 1.0,
    progress: bool = False,
    optimality: bool = False,
) -> Campaign:
    """Runs a Monte Carlo campaign (GIL released; Ctrl-C raises ``KeyboardInterrupt``).

    ``runs`` is in ``[1, MAX_IN_MEMORY_RUNS]``, ``threads`` in ``[1, MAX_THREADS]`` and ``seed``
    in ``[0, 2**64 - 1]``: ``ValueError`` naming the argument and the bound otherwise.
    """

def run_chunk(
    config: _ConfigLike,
    seed: int,
    start: int,
    end: int,
    dispersion_scale: float = 1.0,
    threads: int | None = None,
    error_scale: float = 1.0,
) -> bytes:
    """Flies runs ``start..end`` of campaign ``seed``; returns their records as JSON bytes.

    ``0 <= start <= end <= MAX_RUNS`` and ``end - start <= MAX_IN_MEMORY_RUNS``; ``threads`` is
    ``None`` or in ``[1, MAX_THREADS]``: ``ValueError`` naming the argument and the bound otherwise.
    """

def resolve_config(config: _ConfigLike) -> Config:
    """The :class:`Config` of a ``config`` argument as every function reads it."""

def summarize(
    config: _ConfigLike,
    seed: int,
    dispersion_scale: float,
    chunks: list[bytes],
    wall_time_s: float = 0.0,
    error_scale: float = 1.0,
) -> Campaign:
    """Builds a :class:`Campaign` from the chunks of :func:`run_chunk` (indices 0..runs once each)."""

# ---------------------------------------------------------------------------------------------
# Batches of descents from given starts

INITIAL_COLUMNS: Final[list[str]]

def fly_batch(
    config: _ConfigLike,
    initial_states: npt.ArrayLike | Mapping[str, Any] | Any,
    *,
    threads: int | None = None,
) -> pd.DataFrame:  # the columns of RUN_COLUMNS
    """Flies one descent from each start in parallel (GIL released; Ctrl-C raises
    ``KeyboardInterrupt``); the records as a DataFrame, row ``i`` flown from start ``i``.

    ``initial_states`` is an (N, 6) float array (columns ``INITIAL_COLUMNS``: r0, xi0, v_r0,
    v_t0, psi0, rate0) or a DataFrame / dict with some of those columns; 1 to
    ``MAX_IN_MEMORY_RUNS`` rows, finite values: ``ValueError`` naming the argument otherwise.
    """
def prepare_campaign_dir(
    config: _ConfigLike,
    seed: int,
    runs: int,
    dispersion_scale: float,
    chunk_size: int,
    out: str | os.PathLike[str],
    error_scale: float = 1.0,
) -> bool:
    """Writes (or checks) the ``manifest.json`` of a distributed campaign's directory ``out``;
    whether a campaign was already there. ``ValueError`` naming what differs from it."""

def run_chunk_to_dir(
    config: _ConfigLike,
    seed: int,
    start: int,
    end: int,
    dispersion_scale: float,
    threads: int | None,
    out: str | os.PathLike[str],
    error_scale: float = 1.0,
) -> bytes:
    """Flies runs ``start..end`` into ``out/runs.parquet/part-<start>.parquet`` and returns their
    summary accumulator (JSON bytes); a chunk already in ``out`` is not flown again."""

def merge_accumulators(chunks: list[bytes]) -> bytes:
    """Merges chunk accumulators of :func:`run_chunk_to_dir` (in run order) into one."""

def finish_campaign_dir(out: str | os.PathLike[str], chunks: list[bytes], wall_time_s: float) -> str:
    """Reduces the chunk accumulators into the summary, writes ``out/summary.json``, returns it."""

def verify_campaign(path: str | os.PathLike[str]) -> dict[str, Any]:
    """Checks the campaign directory ``path`` without writing anything: ``runs``,
    ``committed_runs``, ``uncommitted_bytes``, ``complete`` (0 or 1), ``busy`` (a campaign is
    writing it now), ``parts`` (the committed parts of runs.parquet) and the checked manifest's
    ``seed``, ``dispersion_scale`` and ``error_scale``; ``ValueError`` naming the damaged file (a
    file whose checksum does not match or that does not parse, a summary of another campaign, a
    truncated or changed runs file, a missing, altered or stray part, runs nothing commits)."""

@final
class CampaignDirLock:
    """The exclusive lock of a campaign directory (:func:`lock_campaign_dir`)."""

    def release(self) -> None:
        """Releases the lock (also when the object is garbage-collected)."""

def lock_campaign_dir(out: str | os.PathLike[str]) -> CampaignDirLock:
    """Takes the exclusive lock of the campaign directory ``out`` without waiting:
    ``ValueError`` when another campaign holds it."""
