"""What drives a landing: sensitivity, robustness curves and the capture region.

- :func:`sensitivity` -- Spearman rank correlation and partial rank correlation (PRCC) of every
  drawn input of a campaign with each touchdown output, with 95% intervals (numpy and pandas
  only).
- :func:`sobol` -- first- and total-order Sobol indices of the descent by SALib (Saltelli's
  sampling scheme), the design flown by :func:`pylander.fly_batch`; :func:`sobol_model` for any
  vectorised function (needs the ``analysis`` extra: ``pip install "pylander[analysis]"``).
- :func:`robustness` -- P(soft) with Wilson 95% intervals as each source of dispersion or error
  is scaled.
- :func:`capture_region` -- a grid of starts (e.g. initial altitude offset by initial v_r) flown
  in parallel and classified by outcome, with the dispersions' 1-sigma and 3-sigma ellipses.

The figures are :func:`pylander.plots.tornado`, :func:`pylander.plots.robustness` and
:func:`pylander.plots.capture_region`.

Inputs and outputs carry their ``runs.csv`` names. The inputs of a campaign are the dispersed
start (``r0``, ``v_r0``, ``v_t0``, ``psi0``, ``rate0``) and every per-run draw of the error model
(the ``err_*`` columns, when the build has them). The outputs (:data:`OUTPUTS`) are the
touchdown ``v_r``, the worst pad's ``v_r`` (``worst_pad_v_r``: the lowest of the four),
``v_t_rel``, ``tilt_deg``, ``rate_deg_s``, ``propellant_kg``, ``phase_a_duration_s`` and
``success``.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from statistics import NormalDist
from typing import Any, TypeAlias

import numpy as np
import pandas as pd

from ._pylander import INITIAL_COLUMNS, Campaign, Config, fly_batch, monte_carlo
from .stored import StoredCampaign

#: What the analyses take as a campaign: one in memory, one opened from its directory
#: (:func:`pylander.read_campaign`, a Dask ``out=`` campaign), or a runs table.
CampaignLike: TypeAlias = Campaign | StoredCampaign | pd.DataFrame | Mapping[str, Any]
#: What the analyses take as a configuration: a :class:`Config`, ``None`` (the defaults), or a
#: campaign (its configuration).
ConfigLike: TypeAlias = Config | Campaign | StoredCampaign | None

__all__ = [
    "INPUTS",
    "OUTPUTS",
    "CaptureRegion",
    "capture_region",
    "outputs_of",
    "robustness",
    "sensitivity",
    "sobol",
    "sobol_model",
    "wilson_interval",
]

INPUTS: list[str] = ["r0", "v_r0", "v_t0", "psi0", "rate0"]
"""The dispersed initial state of a campaign, as runs.csv names it (SI units, radians)."""

OUTPUTS: dict[str, str] = {
    "v_r": "touchdown v_r (m/s)",
    "worst_pad_v_r": "worst pad v_r (m/s)",
    "v_t_rel": "touchdown v_t,R (m/s)",
    "tilt_deg": "touchdown tilt (deg)",
    "rate_deg_s": "touchdown rate (deg/s)",
    "propellant_kg": "propellant (kg)",
    "phase_a_duration_s": "phase (a) duration (s)",
    "success": "soft touchdown (0/1)",
}
"""The outputs of :func:`sensitivity` and :func:`sobol`, with their labels and units."""

UNITS: dict[str, str] = {
    "r0": "m", "xi0": "rad", "v_r0": "m/s", "v_t0": "m/s", "psi0": "rad", "rate0": "rad/s",
}

ANALYSIS_EXTRA = "analysis"


def _salib() -> Any:
    """SALib, or an ImportError naming the extra that installs it."""
    try:
        import SALib.analyze.sobol
        import SALib.sample.sobol
    except ImportError as e:
        raise ImportError(
            "pylander.analysis.sobol needs SALib: install it with "
            f'`pip install "pylander[{ANALYSIS_EXTRA}]"` (from a checkout: `pip install ".[{ANALYSIS_EXTRA}]"`)'
        ) from e
    return SALib


def _z(confidence: float) -> float:
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"invalid argument `confidence` = {confidence}: must be in (0, 1)")
    return NormalDist().inv_cdf(0.5 + confidence / 2.0)


def wilson_interval(successes: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion (as the campaign's ``success_ci95``)."""
    if n <= 0:
        return (math.nan, math.nan)
    z = _z(confidence)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / denom
    # At 0 (n) successes the lower (upper) end is 0 (1) exactly, not its rounding.
    lo = 0.0 if successes <= 0 else max(0.0, centre - half)
    hi = 1.0 if successes >= n else min(1.0, centre + half)
    return (lo, hi)


def _frame(data: CampaignLike) -> pd.DataFrame:
    if isinstance(data, pd.DataFrame):
        return data
    if isinstance(data, (Campaign, StoredCampaign)):
        return data.to_pandas()
    return pd.DataFrame(dict(data))


def _config(config: ConfigLike) -> Config:
    """The configuration of ``config``: itself, the defaults for ``None``, a campaign's."""
    if config is None:
        return Config()
    if isinstance(config, (Campaign, StoredCampaign)):
        return config.config
    return config


def outputs_of(runs: pd.DataFrame) -> pd.DataFrame:
    """The outputs (:data:`OUTPUTS`) of a runs table (``Campaign.to_pandas()`` or
    :func:`pylander.fly_batch`); NaN where a run has no value (no touchdown, no phase change)."""
    out = pd.DataFrame(index=runs.index)
    for name in OUTPUTS:
        if name == "worst_pad_v_r":
            pads = [f"pad{i}_v_r" for i in range(1, 5)]
            out[name] = runs[pads].min(axis=1, skipna=False) if set(pads) <= set(runs.columns) else np.nan
        elif name == "success":
            out[name] = runs["success"].astype(float)
        else:
            out[name] = runs[name].astype(float)
    return out


def _ranks(x: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
    """Average ranks (ties share their mean rank), column by column."""
    return pd.DataFrame(x).rank(method="average").to_numpy(dtype=float)


def _corr(a: np.ndarray[Any, Any], b: np.ndarray[Any, Any]) -> float:
    a = a - a.mean()
    b = b - b.mean()
    den = math.sqrt(float(a @ a) * float(b @ b))
    return float(a @ b) / den if den > 0 else math.nan


def _fisher(r: float, se: float, z: float) -> tuple[float, float]:
    if not math.isfinite(r) or not math.isfinite(se):
        return (math.nan, math.nan)
    r = min(max(r, -1.0 + 1e-15), 1.0 - 1e-15)
    c = math.atanh(r)
    return (math.tanh(c - z * se), math.tanh(c + z * se))


def _prcc(ranks_x: np.ndarray[Any, Any], rank_y: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
    """PRCC of each column: the correlation of the residuals of its rank and of the output's rank,
    each regressed (linear least squares with an intercept) on the ranks of the other inputs."""
    n, k = ranks_x.shape
    out = np.full(k, np.nan)
    for j in range(k):
        others = np.column_stack([np.ones(n), np.delete(ranks_x, j, axis=1)])
        coef_x, *_ = np.linalg.lstsq(others, ranks_x[:, j], rcond=None)
        coef_y, *_ = np.linalg.lstsq(others, rank_y, rcond=None)
        out[j] = _corr(ranks_x[:, j] - others @ coef_x, rank_y - others @ coef_y)
    return out


def _default_inputs(df: pd.DataFrame) -> list[str]:
    return [c for c in INPUTS if c in df.columns] + [c for c in df.columns if str(c).startswith("err_")]


def sensitivity(
    campaign: CampaignLike,
    *,
    inputs: Sequence[str] | None = None,
    outputs: Mapping[str, Any] | pd.DataFrame | None = None,
    confidence: float = 0.95,
) -> pd.DataFrame:
    """Rank correlations of each drawn input with each output of a campaign.

    A long-format DataFrame, one row per (input, output), with the columns ``input``,
    ``output``, ``n`` (runs with a finite output), ``spearman``, ``spearman_lo``,
    ``spearman_hi``, ``prcc``, ``prcc_lo``, ``prcc_hi``.

    ``campaign`` is a :class:`pylander.Campaign`, a :class:`pylander.StoredCampaign` or a runs
    table (``to_pandas()``, ``runs.csv`` read by pandas, or any DataFrame). ``inputs`` defaults to :data:`INPUTS` and every ``err_*``
    column present; inputs that do not vary (a zero sigma) are left out. ``outputs`` defaults to
    :data:`OUTPUTS` computed from the table (:func:`outputs_of`); a DataFrame or mapping of
    columns (as long as the table) gives other outputs (synthetic data, for instance). Runs
    whose output is NaN (no touchdown) are left out of that output's rows; an output that does
    not vary (``success`` when every run landed) has NaN coefficients.

    - Spearman: the Pearson correlation of the ranks, interval by Fisher's z with the standard
      error sqrt(1.06 / (n - 3)) (Fieller, Hartley & Pearson 1957).
    - PRCC: the ranks of the input and of the output are each regressed (least squares, with an
      intercept) on the ranks of the other k - 1 inputs, and the residuals correlated: the
      monotone effect of the input with the others held fixed. Interval by Fisher's z with the
      standard error 1 / sqrt(n - 2 - k) (a partial correlation controlling k - 1 variables has
      n - 2 - (k - 1) - 1 degrees of freedom for z).
    """
    df = _frame(campaign)
    names = list(inputs) if inputs is not None else _default_inputs(df)
    missing = [c for c in names if c not in df.columns]
    if missing:
        raise ValueError(f"invalid argument `inputs`: no column {missing} in the runs table")
    x_all = df[names].to_numpy(dtype=float)
    varying = [i for i, c in enumerate(names) if np.nanstd(x_all[:, i]) > 0]
    names = [names[i] for i in varying]
    x_all = x_all[:, varying]
    if not names:
        raise ValueError("invalid argument `inputs`: no input varies across the runs")
    outs = outputs_of(df) if outputs is None else pd.DataFrame(dict(outputs) if not isinstance(outputs, pd.DataFrame) else outputs)
    if len(outs) != len(df):
        raise ValueError(f"invalid argument `outputs`: {len(outs)} rows for {len(df)} runs")
    z = _z(confidence)
    k = len(names)
    rows = []
    for out_name in outs.columns:
        y_all = np.asarray(outs[out_name], dtype=float)
        keep = np.isfinite(y_all) & np.isfinite(x_all).all(axis=1)
        n = int(keep.sum())
        y = y_all[keep]
        if n > k + 2 and np.std(y) > 0:
            rx = _ranks(x_all[keep])
            ry = _ranks(y[:, None])[:, 0]
            spearman = [_corr(rx[:, j], ry) for j in range(k)]
            prcc = list(_prcc(rx, ry))
        else:
            spearman = [math.nan] * k
            prcc = [math.nan] * k
        se_s = math.sqrt(1.06 / (n - 3)) if n > 3 else math.nan
        se_p = 1.0 / math.sqrt(n - 2 - k) if n > 2 + k else math.nan
        for j, name in enumerate(names):
            s_lo, s_hi = _fisher(spearman[j], se_s, z)
            p_lo, p_hi = _fisher(prcc[j], se_p, z)
            rows.append({
                "input": name, "output": str(out_name), "n": n,
                "spearman": spearman[j], "spearman_lo": s_lo, "spearman_hi": s_hi,
                "prcc": prcc[j], "prcc_lo": p_lo, "prcc_hi": p_hi,
            })
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------------------------
# Sobol indices

def _problem(inputs: Mapping[str, Sequence[Any]]) -> dict[str, Any]:
    """SALib's problem dict from {name: (low, high)} (uniform) or {name: ("norm", mean, sd)} /
    ("unif", low, high) / ("lognorm", ...) / ("triang", ...)."""
    if not inputs:
        raise ValueError("invalid argument `inputs`: at least one input is needed")
    names, bounds, dists = [], [], []
    for name, spec in inputs.items():
        spec = tuple(spec)
        if len(spec) == 2:
            dist, a, b = "unif", spec[0], spec[1]
        elif len(spec) == 3 and isinstance(spec[0], str):
            dist, a, b = spec
        else:
            raise ValueError(
                f"invalid argument `inputs[{name!r}]` = {spec!r}: expected (low, high) or (dist, a, b), "
                "dist one of SALib's ('unif', 'norm', 'lognorm', 'triang', ...)"
            )
        a, b = float(a), float(b)
        if not (math.isfinite(a) and math.isfinite(b)):
            raise ValueError(f"invalid argument `inputs[{name!r}]`: bounds must be finite")
        if dist == "unif" and not a < b:
            raise ValueError(f"invalid argument `inputs[{name!r}]`: low {a} must be < high {b}")
        if dist == "norm" and not b > 0:
            raise ValueError(f"invalid argument `inputs[{name!r}]`: the standard deviation {b} must be > 0")
        names.append(str(name))
        bounds.append([a, b])
        dists.append(dist)
    return {"num_vars": len(names), "names": names, "bounds": bounds, "dists": dists}


def sobol_model(
    model: Callable[[np.ndarray[Any, Any]], Any],
    inputs: Mapping[str, Sequence[Any]],
    *,
    n: int = 1024,
    seed: int = 1,
    confidence: float = 0.95,
    calc_second_order: bool = False,
    bootstrap: int = 200,
) -> pd.DataFrame:
    """First- and total-order Sobol indices of a vectorised ``model`` by SALib.

    ``model`` takes the design, an (N, k) array (columns in the order of ``inputs``), and returns
    one output (an array of N values), an (N, m) array, or a DataFrame / mapping of outputs.
    ``inputs`` maps each name to ``(low, high)`` (uniform) or ``(dist, a, b)`` with a SALib
    distribution (``("norm", mean, sd)``...). The design is Saltelli's scheme on a scrambled
    Sobol sequence (``SALib.sample.sobol.sample``, ``n`` a power of 2, ``n (k + 2)`` evaluations,
    ``n (2 k + 2)`` with ``calc_second_order``), the indices and their bootstrap intervals
    (``bootstrap`` resamples, ``confidence`` level) ``SALib.analyze.sobol.analyze``.

    A long-format DataFrame, one row per (input, output): ``input``, ``output``, ``S1``,
    ``S1_lo``, ``S1_hi``, ``ST``, ``ST_lo``, ``ST_hi``, ``evaluations`` and ``failed`` (the
    evaluations whose output is NaN: the indices of such an output are NaN; use ``success`` or
    narrower inputs). The result is a pure function of the arguments (``seed`` seeds the design
    and the bootstrap).
    """
    salib = _salib()
    if n < 2 or n & (n - 1):
        raise ValueError(f"invalid argument `n` = {n}: must be a power of 2 >= 2 (Sobol sequences)")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"invalid argument `confidence` = {confidence}: must be in (0, 1)")
    problem = _problem(inputs)
    design = salib.sample.sobol.sample(problem, n, calc_second_order=calc_second_order, scramble=True, seed=seed)
    result = model(design)
    if isinstance(result, pd.DataFrame):
        outs = result
    elif isinstance(result, Mapping):
        outs = pd.DataFrame(dict(result))
    else:
        arr = np.asarray(result, dtype=float)
        outs = pd.DataFrame(arr.reshape(len(design), -1))
        if arr.ndim == 1:
            outs.columns = ["y"]
    if len(outs) != len(design):
        raise ValueError(f"the model returned {len(outs)} rows for a design of {len(design)}")
    rows = []
    for out_name in outs.columns:
        y = np.asarray(outs[out_name], dtype=float)
        failed = int((~np.isfinite(y)).sum())
        if failed or np.std(y) == 0:
            res = {key: np.full(problem["num_vars"], np.nan) for key in ("S1", "S1_conf", "ST", "ST_conf")}
        else:
            res = salib.analyze.sobol.analyze(
                problem, y, calc_second_order=calc_second_order, num_resamples=bootstrap,
                conf_level=confidence, print_to_console=False, seed=seed,
            )
        for j, name in enumerate(problem["names"]):
            s1, c1, st, ct = (float(res[key][j]) for key in ("S1", "S1_conf", "ST", "ST_conf"))
            rows.append({
                "input": name, "output": str(out_name), "S1": s1, "S1_lo": s1 - c1, "S1_hi": s1 + c1,
                "ST": st, "ST_lo": st - ct, "ST_hi": st + ct, "evaluations": len(design), "failed": failed,
            })
    return pd.DataFrame(rows)


def dispersion_inputs(config: ConfigLike = None, scale: float = 1.0) -> dict[str, tuple[str, float, float]]:
    """The dispersions of ``config`` as independent normal inputs of :func:`sobol` (SI units,
    radians): ``r0`` with ``r0_sigma``, ``v_r0`` and ``v_t0`` each with ``v0_sigma / sqrt(2)``
    (the per-component standard deviation of the campaign's velocity error of sigma ``v0_sigma``
    in a uniform direction), ``psi0`` and ``rate0`` with their sigmas; means at the nominal start.
    Sobol indices need independent inputs, hence the two velocity components instead of the
    campaign's (magnitude, direction) pair."""
    cfg = _config(config)
    d = cfg.dispersions
    nom = _nominal(cfg)
    sd = {
        "r0": d.r0_sigma, "v_r0": d.v0_sigma / math.sqrt(2.0), "v_t0": d.v0_sigma / math.sqrt(2.0),
        "psi0": math.radians(d.psi0_sigma_deg), "rate0": math.radians(d.rate0_sigma_deg_s),
    }
    return {k: ("norm", nom[k], s * scale) for k, s in sd.items() if s * scale > 0}


def _nominal(cfg: Config) -> dict[str, float]:
    """The undispersed start, by runs.csv column name."""
    o = cfg.orbit
    return {
        "r0": cfg.moon.radius + o.periselenium_altitude, "xi0": 0.0, "v_r0": 0.0,
        "v_t0": cfg.periselenium_speed(), "psi0": math.radians(o.psi0_deg), "rate0": math.radians(o.rate0_deg_s),
    }


def sobol(
    config: ConfigLike = None,
    *,
    inputs: Mapping[str, Sequence[Any]] | None = None,
    n: int = 1024,
    outputs: Sequence[str] | None = None,
    seed: int = 1,
    threads: int | None = None,
    confidence: float = 0.95,
    calc_second_order: bool = False,
) -> pd.DataFrame:
    """Sobol indices of the descent (:func:`sobol_model` over :func:`pylander.fly_batch`).

    ``inputs`` maps initial-state columns (``INITIAL_COLUMNS``: r0, xi0, v_r0, v_t0, psi0,
    rate0; SI units, radians) to their distributions, default :func:`dispersion_inputs` of
    ``config``; the other columns keep the nominal start. ``outputs`` is a subset of
    :data:`OUTPUTS` (default all but ``success``). The whole design (``n (k + 2)`` descents) is
    flown in one parallel batch, GIL released.
    """
    cfg = _config(config)
    spec = dict(inputs) if inputs is not None else dispersion_inputs(cfg)
    unknown = [k for k in spec if k not in INITIAL_COLUMNS]
    if unknown:
        raise ValueError(f"invalid argument `inputs`: {unknown} are not initial-state columns {INITIAL_COLUMNS}")
    names = list(spec)
    wanted = list(outputs) if outputs is not None else [o for o in OUTPUTS if o != "success"]
    bad = [o for o in wanted if o not in OUTPUTS]
    if bad:
        raise ValueError(f"invalid argument `outputs`: {bad} not in {list(OUTPUTS)}")

    def model(design: np.ndarray[Any, Any]) -> pd.DataFrame:
        runs = fly_batch(cfg, {name: design[:, j] for j, name in enumerate(names)}, threads=threads)
        return outputs_of(runs)[wanted]

    return sobol_model(model, spec, n=n, seed=seed, confidence=confidence, calc_second_order=calc_second_order)


# ---------------------------------------------------------------------------------------------
# Robustness

#: The error model's sections (model §11): every field is a 1-sigma value (or an engine delay),
#: scaled as ``error_scale`` scales them.
ERROR_SECTIONS = ("navigation", "actuators", "mass_properties")


def _scale_sigmas(d: Any, scale: float, every: bool = False) -> tuple[Any, int]:
    """A copy of the dict ``d`` with every numeric field whose name contains ``sigma`` (every
    numeric field when ``every``: an error-model section) scaled (recursively through
    sub-dicts), and how many were."""
    if not isinstance(d, dict):
        return d, 0
    out, count = {}, 0
    for k, v in d.items():
        if isinstance(v, dict):
            out[k], c = _scale_sigmas(v, scale, every)
            count += c
        elif (every or "sigma" in k) and isinstance(v, (int, float)) and not isinstance(v, bool):
            out[k] = v * scale
            count += 1
        else:
            out[k] = v
    return out, count


def scaled_config(config: Config, section: str, scale: float) -> Config:
    """``config`` with every ``*sigma*`` field of ``section`` (every field of an error-model
    section, :data:`ERROR_SECTIONS`) multiplied by ``scale`` (through the
    dict round trip ``to_dict`` / ``from_dict``); ``ValueError`` naming the section when it does
    not exist or has no sigma field."""
    d = config.to_dict()
    if section not in d:
        raise ValueError(
            f"invalid argument `sources`: unknown source {section!r}: expected 'dispersions', 'errors' "
            f"or a configuration section with sigma fields ({', '.join(d)})"
        )
    scaled, count = _scale_sigmas(d[section], scale, section in ERROR_SECTIONS)
    if count == 0:
        raise ValueError(f"invalid argument `sources`: the section {section!r} has no sigma field to scale")
    d[section] = scaled
    return Config.from_dict(d)


def _check_sources(cfg: Config, sources: Sequence[str]) -> None:
    for s in sources:
        if s in ("dispersions", "errors"):
            continue
        scaled_config(cfg, s, 1.0)  # raises for an unknown source or one without sigmas


def robustness(
    config: ConfigLike = None,
    *,
    scales: Iterable[float] = (0.0, 1.0, 2.0, 3.0),
    sources: Sequence[str] = ("dispersions",),
    runs: int = 1000,
    seed: int = 1,
    threads: int | None = None,
    confidence: float = 0.95,
) -> pd.DataFrame:
    """P(soft) as each source of dispersion or error is scaled, the others at their configured
    (1x) values.

    Sources: ``"dispersions"`` (the initial-state dispersions, ``monte_carlo``'s
    ``dispersion_scale``), ``"errors"`` (every error sigma at once, ``monte_carlo``'s
    ``error_scale``), or the name of any configuration section with
    sigma fields (e.g. ``"navigation"``): every numeric field of the section whose name contains
    ``sigma`` is multiplied by the scale. An unknown source is a ``ValueError`` naming it.

    Each (source, scale) is a campaign of ``runs`` runs of ``seed`` (the same draws, scaled). A
    long-format DataFrame, one row per (source, scale): ``source``, ``scale``, ``runs``,
    ``soft``, ``p_soft``, ``p_lo``, ``p_hi`` (Wilson interval at ``confidence``) and
    ``failures`` (dict failure code -> count, as ``failures_by_reason``), and ``error``:
    ``None``, or why the case could not be flown (a scale that makes the configuration invalid,
    e.g. engine delays scaled past phase_b.dt). Such a case is a row with 0 runs and NaN
    probabilities, with a warning naming it; the other cases are flown and kept.
    ``config`` is a :class:`Config`, ``None`` (the defaults) or a campaign (its configuration).
    """
    cfg = _config(config)
    scales = [float(s) for s in scales]
    if not scales or any(not (math.isfinite(s) and s >= 0) for s in scales):
        raise ValueError(f"invalid argument `scales` = {scales}: need at least one, each finite and >= 0")
    sources = [sources] if isinstance(sources, str) else list(sources)
    if not sources:
        raise ValueError("invalid argument `sources`: at least one source is needed")
    _check_sources(cfg, sources)
    rows = []
    for source in sources:
        for scale in scales:
            try:
                if source == "dispersions":
                    c = monte_carlo(cfg, runs=runs, seed=seed, threads=threads, dispersion_scale=scale)
                elif source == "errors":
                    c = monte_carlo(cfg, runs=runs, seed=seed, threads=threads, error_scale=scale)
                else:
                    c = monte_carlo(scaled_config(cfg, source, scale), runs=runs, seed=seed, threads=threads)
            except ValueError as e:
                warnings.warn(f"robustness: {source} at scale {scale:g} not flown: {e}", stacklevel=2)
                rows.append({
                    "source": source, "scale": scale, "runs": 0, "soft": 0, "p_soft": math.nan,
                    "p_lo": math.nan, "p_hi": math.nan, "failures": {}, "error": str(e),
                })
                continue
            s = c.summary
            lo, hi = wilson_interval(s["soft_touchdowns"], s["runs"], confidence)
            rows.append({
                "source": source, "scale": scale, "runs": s["runs"], "soft": s["soft_touchdowns"],
                "p_soft": s["soft_touchdowns"] / s["runs"], "p_lo": lo, "p_hi": hi,
                "failures": dict(s["failures_by_reason"]), "error": None,
            })
    return pd.DataFrame(rows)


# ---------------------------------------------------------------------------------------------
# Capture region

def axis_sigma(config: Config, column: str) -> float:
    """The 1-sigma dispersion of ``config`` along an initial-state column (SI units, radians),
    as :func:`capture_region` draws it: ``r0_sigma`` for r0, ``v0_sigma`` for v_r0 and v_t0 (the
    velocity error has sigma ``v0_sigma`` in magnitude and any direction, so its k-sigma set is
    the disk of radius k ``v0_sigma``, whose projection on one component spans k ``v0_sigma``),
    the angle and rate sigmas for psi0 and rate0, 0 for xi0."""
    d = config.dispersions
    return {
        "r0": d.r0_sigma, "xi0": 0.0, "v_r0": d.v0_sigma, "v_t0": d.v0_sigma,
        "psi0": math.radians(d.psi0_sigma_deg), "rate0": math.radians(d.rate0_sigma_deg_s),
    }[column]


@dataclass
class CaptureRegion:
    """A grid of starts flown by :func:`capture_region`.

    ``x`` and ``y`` are the initial-state columns of the axes, ``x_offsets`` and ``y_offsets``
    the grid's offsets from the nominal start (SI units, radians), ``outcome`` the (len(y),
    len(x)) array of outcome classes (``"soft"`` or the failure code: crash, invalid_initial,
    site_unreachable, time_limit, ...), ``runs`` the flown records (:func:`pylander.fly_batch`, with the columns
    ``dx``, ``dy`` and ``outcome`` added), ``sigma`` the 1-sigma dispersion along each axis
    (:func:`axis_sigma`), and ``braking_boundary`` the initial v_r offset at which a vertical
    brake at full thrust from the start's altitude just stops at the ground,
    -sqrt(2 (T/m0 - g0) h0) per x offset (NaN unless x is r0; see docs/results.md).
    """

    x: str
    y: str
    x_offsets: np.ndarray[Any, Any]
    y_offsets: np.ndarray[Any, Any]
    outcome: np.ndarray[Any, Any]
    runs: pd.DataFrame
    sigma: dict[str, float]
    braking_boundary: np.ndarray[Any, Any] = field(default_factory=lambda: np.array([]))

    def fractions(self) -> dict[str, float]:
        """The share of the grid in each outcome class."""
        classes, counts = np.unique(self.outcome, return_counts=True)
        return {str(c): float(k) / self.outcome.size for c, k in zip(classes, counts)}


def capture_region(
    config: ConfigLike = None,
    *,
    x: str = "r0",
    y: str = "v_r0",
    x_offsets: Sequence[float] | np.ndarray[Any, Any] | None = None,
    y_offsets: Sequence[float] | np.ndarray[Any, Any] | None = None,
    threads: int | None = None,
) -> CaptureRegion:
    """Flies a grid of starts offset from the nominal one along two initial-state columns and
    classifies each by outcome.

    ``x`` and ``y`` are columns of ``INITIAL_COLUMNS`` (default: initial altitude offset
    ``r0`` by initial radial velocity ``v_r0``); ``x_offsets`` and ``y_offsets`` the offsets
    (SI units, radians; default 41 values over +/- 5 sigma of the dispersion on each axis, the
    v_r0 default -400 to +200 m/s). The other columns keep the nominal start. The grid is flown in
    one parallel batch (:func:`pylander.fly_batch`).
    """
    cfg = _config(config)
    for name, col in (("x", x), ("y", y)):
        if col not in INITIAL_COLUMNS:
            raise ValueError(f"invalid argument `{name}` = {col!r}: must be one of {INITIAL_COLUMNS}")
    if x == y:
        raise ValueError(f"invalid argument `y` = {y!r}: must differ from x")

    def default(col: str) -> np.ndarray[Any, Any]:
        if col == "v_r0":
            return np.linspace(-400.0, 200.0, 41)
        s = axis_sigma(cfg, col) or 1.0
        return np.linspace(-5 * s, 5 * s, 41)

    xs = np.asarray(x_offsets if x_offsets is not None else default(x), dtype=float)
    ys = np.asarray(y_offsets if y_offsets is not None else default(y), dtype=float)
    for name, arr in (("x_offsets", xs), ("y_offsets", ys)):
        if arr.ndim != 1 or len(arr) < 2 or not np.isfinite(arr).all():
            raise ValueError(f"invalid argument `{name}`: need a 1-D sequence of at least 2 finite values")
    nom = _nominal(cfg)
    gx, gy = np.meshgrid(xs, ys)
    runs = fly_batch(cfg, {x: nom[x] + gx.ravel(), y: nom[y] + gy.ravel()}, threads=threads)
    outcome = np.where(runs["success"].to_numpy(), "soft", runs["failure"].fillna("").to_numpy().astype(str))
    outcome = np.where(outcome == "", "not soft", outcome)
    runs = runs.assign(dx=gx.ravel(), dy=gy.ravel(), outcome=outcome)
    boundary = np.full(len(xs), np.nan)
    if x == "r0" and y == "v_r0":
        v = cfg.vehicle
        g0 = cfg.moon.mu / nom["r0"] ** 2
        h0 = cfg.orbit.periselenium_altitude + xs
        boundary = -np.sqrt(2.0 * max(v.thrust / v.mass - g0, 0.0) * np.clip(h0, 0.0, None))
    return CaptureRegion(
        x=x, y=y, x_offsets=xs, y_offsets=ys, outcome=outcome.reshape(gx.shape), runs=runs,
        sigma={x: axis_sigma(cfg, x), y: axis_sigma(cfg, y)}, braking_boundary=boundary,
    )
