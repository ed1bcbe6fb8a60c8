"""Lunar descent GNC simulator (Pontani, Celani & Carletta 2022) from Python.

The simulator is the Rust workspace's ``lander-sim`` crate; this package binds it:

- :func:`solve_flat_guidance`, :class:`FlatSolution`, :func:`mean_thrust_acceleration`:
  phase (a) locally-flat minimum-time guidance (paper Eqs. 3-20).
- :class:`Config`: every parameter of the simulation, with validated section attributes
  (``cfg.vehicle.thrust = 5000.0``, ``cfg.phase_a.flat.tolerance = 1e-9``); ``Config()`` is this
  project's configuration, ``Config.paper_rules()`` the paper's literal rules. The section
  classes (:class:`Section` and its subclasses) follow the Rust parameter structs.
- :func:`simulate` / :class:`Run`: one descent with its time history (and, with
  ``fsw_log=True``, the flight software's call log, :attr:`Run.fsw_log`); given a campaign
  (``simulate(campaign, run_index=i)``), run ``i`` of it with every parameter it records.
- :func:`monte_carlo` / :class:`Campaign`: a Monte Carlo campaign (multi-threaded, GIL
  released, Ctrl-C stops it with ``KeyboardInterrupt``).
- :func:`fly_batch`: descents from given starts (an (N, 6) array or a DataFrame), in parallel.
- :mod:`pylander.analysis`: sensitivity (Spearman, PRCC, Sobol by SALib), robustness curves,
  capture regions.
- :func:`read_campaign` / :class:`StoredCampaign`: a campaign directory written by the
  ``montecarlo`` CLI (runs.csv or runs.parquet) or by ``distributed.monte_carlo(..., out=DIR)``.
- :mod:`pylander.distributed`: the same campaign on a Dask cluster.
- :mod:`pylander.plots`: the paper's figures with matplotlib.
- ``python -m pylander report``: a campaign report (figures and ``summary.json``).

Example::

    import pylander
    campaign = pylander.monte_carlo(runs=100, seed=1)
    print(campaign.summary["soft_touchdowns"])
    run = pylander.simulate(seed=1, run_index=3)       # run 3 of that campaign, with history
    df = run.history_frame()
"""

from ._pylander import (
    FSW_LOG_COLUMNS,
    HISTORY_COLUMNS,
    INITIAL_COLUMNS,
    RUN_COLUMN_KINDS,
    RUN_COLUMNS,
    ActuatorsSection,
    Campaign,
    Config,
    ControlSection,
    DelayEstimationSection,
    DispersionsSection,
    EnvelopeSection,
    FlatSolution,
    GuidanceError,
    IntegratorSection,
    MassPropertiesSection,
    TargetAlongTrackSection,
    TargetHoldSection,
    TargetRaiseBurnSection,
    TargetRecoastSection,
    TargetSection,
    MoonSection,
    NavigationSection,
    OrbitSection,
    PhaseAFlatSection,
    PhaseAOptimalSection,
    PhaseASection,
    PhaseBKnowledgeSection,
    PhaseBSection,
    PwmSection,
    Run,
    Section,
    ThrustEstimationSection,
    VehicleSection,
    __version__,
    dispersed_initial,
    fly_batch,
    mean_thrust_acceleration,
    monte_carlo,
    optimal_phase_a,
    solve_flat_guidance,
    touchdown_outcome,
)
from .stored import StoredCampaign, read_campaign, simulate

#: The submodules reached as attributes (``pylander.analysis``) are imported when first used:
#: ``import pylander`` stays light (matplotlib, Dask and SALib load only with their module).
_SUBMODULES = ("analysis", "distributed", "plots")


def __getattr__(name: str) -> object:
    if name in _SUBMODULES:
        import importlib

        return importlib.import_module(f"{__name__}.{name}")
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "FSW_LOG_COLUMNS",
    "HISTORY_COLUMNS",
    "INITIAL_COLUMNS",
    "RUN_COLUMN_KINDS",
    "RUN_COLUMNS",
    "ActuatorsSection",
    "Campaign",
    "Config",
    "ControlSection",
    "DelayEstimationSection",
    "DispersionsSection",
    "EnvelopeSection",
    "FlatSolution",
    "GuidanceError",
    "IntegratorSection",
    "MassPropertiesSection",
    "TargetAlongTrackSection",
    "TargetHoldSection",
    "TargetRaiseBurnSection",
    "TargetRecoastSection",
    "TargetSection",
    "MoonSection",
    "NavigationSection",
    "OrbitSection",
    "PhaseAFlatSection",
    "PhaseAOptimalSection",
    "PhaseASection",
    "PhaseBKnowledgeSection",
    "PhaseBSection",
    "PwmSection",
    "Run",
    "Section",
    "ThrustEstimationSection",
    "StoredCampaign",
    "VehicleSection",
    "__version__",
    "dispersed_initial",
    "fly_batch",
    "mean_thrust_acceleration",
    "monte_carlo",
    "read_campaign",
    "optimal_phase_a",
    "simulate",
    "solve_flat_guidance",
    "touchdown_outcome",
]
