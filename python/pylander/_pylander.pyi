"""Type stubs of the native extension ``pylander._pylander`` (checked by ``mypy.stubtest``)."""

import os
from typing import Any, Final, final, overload

import numpy as np
import numpy.typing as npt

__all__ = [
    "Campaign",
    "Config",
    "ControlSection",
    "DispersionsSection",
    "EnvelopeSection",
    "FlatSolution",
    "GuidanceError",
    "HISTORY_COLUMNS",
    "IntegratorSection",
    "MAX_IN_MEMORY_RUNS",
    "MAX_RUNS",
    "MAX_THREADS",
    "MoonSection",
    "OrbitSection",
    "PhaseASection",
    "PhaseBSection",
    "PwmSection",
    "RUN_COLUMNS",
    "Run",
    "VehicleSection",
    "__version__",
    "dispersed_initial",
    "mean_thrust_acceleration",
    "monte_carlo",
    "run_chunk",
    "simulate",
    "solve_flat_guidance",
    "summarize",
]

__version__: Final[str]
HISTORY_COLUMNS: Final[list[str]]
RUN_COLUMNS: Final[list[str]]
MAX_RUNS: Final[int]
"""lander_sim::MAX_RUNS (1,000,000,000): the most runs one campaign may have (``run_chunk``'s ``end``)."""
MAX_IN_MEMORY_RUNS: Final[int]
"""lander_sim::MAX_IN_MEMORY_RUNS (10,000,000): the most run records one in-memory call may hold
(``monte_carlo``'s ``runs``, a chunk's ``end - start``)."""
MAX_THREADS: Final[int]
"""The most worker threads a campaign or chunk may ask for (1024)."""

_ArrayLike = npt.ArrayLike
_FloatArray = npt.NDArray[np.float64]
_ConfigLike = Config | dict[str, dict[str, Any]] | str | os.PathLike[str] | None

class GuidanceError(RuntimeError):
    """Phase (a) flat guidance found no solution (no convergence, or the iteration diverged)."""

# ---------------------------------------------------------------------------------------------
# Configuration

@final
class Config:
    """The whole configuration of a simulation or campaign (the paper's scenario by default)."""

    def __init__(self) -> None: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __ne__(self, value: object, /) -> bool: ...
    __hash__: None  # type: ignore[assignment]
    @staticmethod
    def paper() -> Config: ...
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
    @property
    def moon(self) -> MoonSection: ...
    @property
    def vehicle(self) -> VehicleSection: ...
    @property
    def orbit(self) -> OrbitSection: ...
    @property
    def phase_a(self) -> PhaseASection: ...
    @property
    def phase_b(self) -> PhaseBSection: ...
    @property
    def control(self) -> ControlSection: ...
    @property
    def pwm(self) -> PwmSection: ...
    @property
    def dispersions(self) -> DispersionsSection: ...
    @property
    def envelope(self) -> EnvelopeSection: ...
    @property
    def integrator(self) -> IntegratorSection: ...

@final
class MoonSection:
    """Moon constants (model §1)."""

    mu: float
    radius: float
    j2: float
    rotation_rate: float
    def to_dict(self) -> dict[str, Any]: ...

@final
class VehicleSection:
    """Vehicle, main engine and side jets (model §2)."""

    mass: float
    dry_mass: float
    inertia_zz: float
    diameter: float
    cm_height: float
    pad_offset: float
    thrust: float
    main_exhaust_velocity: float
    jet_thrust: float
    jet_blowdown_time: float
    jet_exhaust_velocity: float
    def to_dict(self) -> dict[str, Any]: ...

@final
class OrbitSection:
    """Initial orbit and nominal attitude at periselenium."""

    periselenium_altitude: float
    aposelenium_altitude: float
    psi0_deg: float
    rate0_deg_s: float
    def to_dict(self) -> dict[str, Any]: ...

@final
class PhaseASection:
    """Phase (a) flat guidance (model §3.1)."""

    hover_altitude: float
    dt: float
    theta0_guess_deg: float
    thetaf_guess_deg: float
    tolerance: float
    max_iterations: int
    def to_dict(self) -> dict[str, Any]: ...

@final
class PhaseBSection:
    """Phase (b) bang-off-bang guidance (model §3.2)."""

    dt: float
    v_r_threshold: float
    r11_attitude: float
    r11_vertical: float
    v_t_rel_tolerance: float
    rate_gate_deg_s: float
    surface_relative_eta: bool
    pad_lever: float
    v_r_guard: float
    terminal_jet_horizon: float
    def to_dict(self) -> dict[str, Any]: ...

@final
class ControlSection:
    """Adaptive attitude control (model §4)."""

    damping: float
    natural_frequency: float
    gamma: float
    inertia_estimate_factor: float
    inertia_rate_estimate: float
    freeze_adaptation_when_saturated: bool
    def to_dict(self) -> dict[str, Any]: ...

@final
class PwmSection:
    """Pulse-width modulation (model §5)."""

    duty_cycle: float
    min_on_time: float
    def to_dict(self) -> dict[str, Any]: ...

@final
class DispersionsSection:
    """Monte Carlo dispersions, 1-sigma, zero mean (model §7)."""

    r0_sigma: float
    v0_sigma: float
    psi0_sigma_deg: float
    rate0_sigma_deg_s: float
    def to_dict(self) -> dict[str, Any]: ...

@final
class EnvelopeSection:
    """Soft-touchdown envelope (every pad included)."""

    v_r_min: float
    v_r_max: float
    v_t_rel_max: float
    tilt_max_deg: float
    rate_max_deg_s: float
    def to_dict(self) -> dict[str, Any]: ...

@final
class IntegratorSection:
    """Integrator and run limits (model §6)."""

    max_step: float
    time_limit: float
    touchdown_tolerance: float
    def to_dict(self) -> dict[str, Any]: ...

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
    def history_frame(self) -> Any: ...  # pandas.DataFrame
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
) -> Run:
    """Flies one descent (run ``run_index`` of campaign ``seed``, or from ``initial``)."""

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
    def config(self) -> Config: ...
    def to_pandas(self) -> Any: ...  # pandas.DataFrame
    def to_parquet(self, path: str | os.PathLike[str]) -> None: ...
    def to_csv(self, path: str | os.PathLike[str]) -> None: ...
    # ``index`` is in ``0..len(self)``: ``ValueError`` naming ``index`` otherwise (negative too).
    def record(self, index: int) -> dict[str, Any]: ...
    def touchdown(self, index: int) -> dict[str, Any]: ...
    def initial(self, index: int) -> dict[str, float]: ...
    def rerun(self, index: int, *, record: bool = True) -> Run: ...
    def __len__(self) -> int: ...

def monte_carlo(
    config: _ConfigLike = None,
    *,
    runs: int = 100,
    seed: int = 1,
    threads: int | None = None,
    dispersion_scale: float = 1.0,
    progress: bool = False,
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
) -> bytes:
    """Flies runs ``start..end`` of campaign ``seed``; returns their records as JSON bytes.

    ``0 <= start <= end <= MAX_RUNS`` and ``end - start <= MAX_IN_MEMORY_RUNS``; ``threads`` is
    ``None`` or in ``[1, MAX_THREADS]``: ``ValueError`` naming the argument and the bound otherwise.
    """

def summarize(
    config: _ConfigLike,
    seed: int,
    dispersion_scale: float,
    chunks: list[bytes],
    wall_time_s: float = 0.0,
) -> Campaign:
    """Builds a :class:`Campaign` from the chunks of :func:`run_chunk` (indices 0..runs once each)."""
