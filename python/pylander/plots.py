"""The paper's figures with matplotlib; every function returns a :class:`matplotlib.figure.Figure`.

The figures are built without ``pyplot`` (no global state, any backend): save them with
``fig.savefig("fig.png")``; in Jupyter they display as they are.

- :func:`phase_a` -- paper Fig. 2: phase (a) altitude, velocity components and commanded vs
  actual attitude across a set of runs.
- :func:`phase_b` -- paper Fig. 3: phase (b) altitude, velocities and attitude rate.
- :func:`torque` -- paper Fig. 4: commanded and modulated (PWM) torque of one run in phase (b).
- :func:`last_seconds` -- paper Fig. 5: the last seconds before touchdown.
- :func:`touchdown_dispersion` -- touchdown v_r against v_t,R of a campaign with the soft
  envelope.
- :func:`landing_dispersion` -- a campaign to a landing site (``[target]``): the histogram of
  the miss at touchdown, and the miss against each initial-state offset.
- :func:`tornado` -- the rank correlations of :func:`pylander.analysis.sensitivity`, one panel
  per output, inputs sorted by magnitude, with their 95% intervals.
- :func:`robustness` -- P(soft) against the scale of each source
  (:func:`pylander.analysis.robustness`), with Wilson intervals.
- :func:`capture_region` -- the outcome map of :func:`pylander.analysis.capture_region` with the
  dispersions' 1-sigma and 3-sigma ellipses and the braking boundary.
- :func:`optimal_vs_flown` -- one run's flown phase (a) beside the true minimum-time one (model
  §12): altitude, v_r and thrust angle.
- :func:`gap_vs_attitude_error` -- the optimality gap of a campaign's runs against their initial
  attitude error (the campaign flown with ``optimality=True``).
- :func:`timeline` -- one run as its flight software saw it: engine command against the engine's
  state, jet mode and pulses, measured against true altitude and v_r, step 6's window against
  the predicted v_Ef, and the failure marked (a run flown with ``fsw_log=True``).

The time-history functions take :class:`pylander.Run` objects flown with ``record=True``
(``pylander.simulate`` or ``Campaign.rerun``).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from matplotlib.ticker import MaxNLocator

from ._pylander import Campaign, Run, optimal_phase_a

__all__ = [
    "phase_a",
    "phase_b",
    "torque",
    "last_seconds",
    "touchdown_dispersion",
    "landing_dispersion",
    "tornado",
    "robustness",
    "capture_region",
    "optimal_vs_flown",
    "gap_vs_attitude_error",
    "timeline",
    "worst_runs",
]

_History = dict[str, np.ndarray[Any, Any]]


def _as_runs(runs: Run | Iterable[Run]) -> list[Run]:
    out = [runs] if isinstance(runs, Run) else list(runs)
    if not out:
        raise ValueError("invalid argument `runs`: at least one run is needed")
    return out


def _history(run: Run) -> _History:
    h = run.history
    if h is None:
        raise ValueError(f"run {run.index} was flown with record=False: no history to plot")
    return h


def _phase_b_start(h: _History) -> float:
    """Time of the phase change: the last row of phase (a) (each row closes a step, so the
    first phase (b) row is already one step into it)."""
    a = h["t"][h["phase"] == 0]
    return float(a[-1]) if len(a) else float(h["t"][0])


def _wrap_deg(x: np.ndarray[Any, Any]) -> np.ndarray[Any, Any]:
    """Angle in degrees wrapped to (-180, 180]."""
    return -((180.0 - x) % 360.0 - 180.0)


def _colors(n: int) -> list[Any]:
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(0.9 * i / max(n - 1, 1)) for i in range(n)]


def _finish(fig: Figure, title: str, n: int) -> Figure:
    fig.suptitle(f"{title} ({n} run{'s' if n != 1 else ''})")
    for ax in fig.axes:
        ax.grid(True, alpha=0.3)
    return fig


def phase_a(runs: Run | Sequence[Run], *, figsize: tuple[float, float] = (11.0, 7.5)) -> Figure:
    """Paper Fig. 2: phase (a) altitude (km), radial velocity v_r and surface-relative
    transverse velocity v_t,R (m/s), and commanded (dashed) vs actual (solid) attitude psi (deg)
    against time, one line per run."""
    rs = _as_runs(runs)
    fig = Figure(figsize=figsize, layout="constrained")
    axs = fig.subplots(2, 2, sharex=True)
    for run, color in zip(rs, _colors(len(rs))):
        h = _history(run)
        m = h["phase"] == 0
        t = h["t"][m]
        axs[0, 0].plot(t, h["altitude"][m] / 1000.0, color=color, lw=0.9)
        axs[0, 1].plot(t, h["v_r"][m], color=color, lw=0.9)
        axs[1, 0].plot(t, h["v_t_rel"][m], color=color, lw=0.9)
        axs[1, 1].plot(t, np.degrees(h["psi_c"][m]), color=color, lw=0.9, ls="--")
        axs[1, 1].plot(t, np.degrees(h["psi"][m]), color=color, lw=0.9)
    axs[0, 0].set_ylabel("altitude (km)")
    axs[0, 1].set_ylabel("$v_r$ (m/s)")
    axs[1, 0].set_ylabel("$v_{t,R}$ (m/s)")
    axs[1, 1].set_ylabel(r"$\psi$ (solid), $\psi_c$ (dashed) (deg)")
    for ax in axs[1]:
        ax.set_xlabel("time (s)")
    return _finish(fig, "Phase (a): locally-flat near-optimal guidance", len(rs))


def phase_b(runs: Run | Sequence[Run], *, figsize: tuple[float, float] = (11.0, 7.5)) -> Figure:
    """Paper Fig. 3: phase (b) altitude (m), v_r and v_t,R (m/s) and attitude rate psi' (deg/s)
    against the time since the start of phase (b), one line per run."""
    rs = _as_runs(runs)
    fig = Figure(figsize=figsize, layout="constrained")
    axs = fig.subplots(2, 2, sharex=True)
    for run, color in zip(rs, _colors(len(rs))):
        h = _history(run)
        m = h["phase"] == 1
        if not m.any():
            continue
        t = h["t"][m] - _phase_b_start(h)
        axs[0, 0].plot(t, h["altitude"][m], color=color, lw=0.9)
        axs[0, 1].plot(t, h["v_r"][m], color=color, lw=0.9)
        axs[1, 0].plot(t, h["v_t_rel"][m], color=color, lw=0.9)
        axs[1, 1].plot(t, np.degrees(h["rate"][m]), color=color, lw=0.9)
    axs[0, 0].set_ylabel("altitude (m)")
    axs[0, 1].set_ylabel("$v_r$ (m/s)")
    axs[1, 0].set_ylabel("$v_{t,R}$ (m/s)")
    axs[1, 1].set_ylabel(r"$\dot\psi$ (deg/s)")
    for ax in axs[1]:
        ax.set_xlabel("time since the start of phase (b) (s)")
    return _finish(fig, "Phase (b): predictive bang-off-bang guidance", len(rs))


def torque(run: Run, *, figsize: tuple[float, float] = (10.0, 6.0)) -> Figure:
    """Paper Fig. 4: the commanded torque M_c of the adaptive controller and the modulated
    torque the side jets actually apply (PWM: +/- D F_SJ(t) while a torque pair fires), N m, in
    phase (b) of one run; below, the side-jet mode (0 off, +/-1 torque, +/-2 translation)."""
    h = _history(run)
    m = h["phase"] == 1
    if not m.any():
        m = np.ones_like(h["phase"], dtype=bool)
    cfg = run.config
    t_abs = h["t"][m]
    t = t_abs - (_phase_b_start(h) if (h["phase"] == 1).any() else t_abs[0])
    mode = h["jet_mode"][m]
    jet = cfg.vehicle.jet_thrust * np.exp(-t_abs / cfg.vehicle.jet_blowdown_time)
    applied = np.where(np.abs(mode) == 1, np.sign(mode) * cfg.vehicle.diameter * jet, 0.0)
    fig = Figure(figsize=figsize, layout="constrained")
    ax, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=[3, 1])
    ax.plot(t, applied, drawstyle="steps-pre", lw=0.8, color="tab:orange", label="modulated (PWM)")
    ax.plot(t, h["torque"][m], lw=1.2, color="tab:blue", label="commanded $M_c$")
    ax.set_ylabel("torque (N m)")
    ax.legend(loc="upper right")
    ax2.plot(t, mode, drawstyle="steps-pre", lw=0.8, color="tab:gray")
    ax2.set_yticks([-2, -1, 0, 1, 2])
    ax2.set_ylabel("jet mode")
    ax2.set_xlabel("time since the start of phase (b) (s)")
    fig.suptitle(f"Phase (b) torque, run {run.index}")
    for a in fig.axes:
        a.grid(True, alpha=0.3)
    return fig


def last_seconds(
    runs: Run | Sequence[Run], seconds: float = 3.0, *, figsize: tuple[float, float] = (11.0, 7.5)
) -> Figure:
    """Paper Fig. 5: the last ``seconds`` before touchdown: altitude of the centre of mass (m),
    v_r and v_t,R (m/s) and tilt from vertical psi - xi (deg) against the time to touchdown."""
    if not seconds > 0:
        raise ValueError(f"invalid argument `seconds` = {seconds}: must be > 0")
    rs = _as_runs(runs)
    fig = Figure(figsize=figsize, layout="constrained")
    axs = fig.subplots(2, 2, sharex=True)
    for run, color in zip(rs, _colors(len(rs))):
        h = _history(run)
        t_end = h["t"][-1]
        m = h["t"] >= t_end - seconds
        t = h["t"][m] - t_end
        axs[0, 0].plot(t, h["altitude"][m], color=color, lw=0.9)
        axs[0, 1].plot(t, h["v_r"][m], color=color, lw=0.9)
        axs[1, 0].plot(t, h["v_t_rel"][m], color=color, lw=0.9)
        axs[1, 1].plot(t, _wrap_deg(np.degrees(h["psi"][m] - h["xi"][m])), color=color, lw=0.9)
    axs[0, 0].set_ylabel("altitude of the centre of mass (m)")
    axs[0, 1].set_ylabel("$v_r$ (m/s)")
    axs[1, 0].set_ylabel("$v_{t,R}$ (m/s)")
    axs[1, 1].set_ylabel(r"tilt $\psi - \xi$ (deg)")
    for ax in axs[1]:
        ax.set_xlabel("time to touchdown (s)")
    return _finish(fig, f"Last {seconds:g} s before touchdown", len(rs))


def touchdown_dispersion(campaign: Campaign, *, figsize: tuple[float, float] = (7.5, 6.0)) -> Figure:
    """Touchdown radial velocity v_r against the surface-relative transverse velocity v_t,R of
    every run of a campaign, with the soft-touchdown envelope of its configuration drawn as a
    rectangle; runs that touched down outside the soft envelope (any pad, tilt or rate bound)
    are marked with red crosses."""
    from matplotlib.patches import Rectangle

    runs = campaign.runs
    env = campaign.config.envelope
    v_r, v_t = runs["v_r"], runs["v_t_rel"]
    landed = np.isfinite(v_r)
    soft = runs["success"] & landed
    crash = landed & ~soft
    fig = Figure(figsize=figsize, layout="constrained")
    ax = fig.subplots()
    ax.add_patch(
        Rectangle(
            (-env.v_t_rel_max, env.v_r_min),
            2 * env.v_t_rel_max,
            env.v_r_max - env.v_r_min,
            fill=True,
            facecolor=(0.17, 0.63, 0.17, 0.08),
            edgecolor=(0.17, 0.63, 0.17, 1.0),
            lw=1.5,
            label="soft envelope",
        )
    )
    ax.scatter(v_t[soft], v_r[soft], s=14, color="tab:blue", alpha=0.8, label=f"soft ({int(soft.sum())})")
    if crash.any():
        ax.scatter(v_t[crash], v_r[crash], s=40, marker="x", color="tab:red", label=f"not soft ({int(crash.sum())})")
    ax.axhline(0.0, color="k", lw=0.5)
    ax.axvline(0.0, color="k", lw=0.5)
    if landed.any():
        xs = np.concatenate([v_t[landed], [-env.v_t_rel_max, env.v_t_rel_max]])
        ys = np.concatenate([v_r[landed], [env.v_r_min, env.v_r_max]])
        xpad = 0.1 * (xs.max() - xs.min()) + 1e-3
        ypad = 0.1 * (ys.max() - ys.min()) + 1e-3
        ax.set_xlim(xs.min() - xpad, xs.max() + xpad)
        ax.set_ylim(ys.min() - ypad, ys.max() + ypad)
    ax.set_xlabel("$v_{t,R}$ at touchdown (m/s)")
    ax.set_ylabel("$v_r$ at touchdown (m/s)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="lower right")
    s = campaign.summary
    missing = s["runs"] - s["touchdowns"]
    extra = f", {missing} without touchdown" if missing else ""
    ax.set_title(
        f"Touchdown dispersion: {s['soft_touchdowns']}/{s['runs']} soft{extra} "
        f"(seed {s['seed']}, dispersion x{s['dispersion_scale']:g})"
    )
    return fig


def landing_dispersion(campaign: Campaign, *, figsize: tuple[float, float] = (11.0, 7.0)) -> Figure:
    """The miss of a campaign to a landing site (model §13: the signed surface distance of the
    touchdown point from the site, positive beyond it): its histogram, with the miss the flight
    software believed and the hover point's (over the touchdowns' misses to 4 interquartile
    ranges beyond their quartiles; each curve counts the runs beyond the axis), and the miss
    against the initial altitude, radial and transverse velocity, attitude and the coast before
    ignition.

    Raises ``ValueError`` for a campaign without a site (``target.site_downrange_km`` None) or
    without a touchdown."""
    site = campaign.config.target.site_downrange_km
    if site is None:
        raise ValueError("invalid argument `campaign`: its configuration has no landing site (target.site_downrange_km)")
    runs = campaign.runs
    miss = runs["miss_m"]
    landed = np.isfinite(miss)
    if not landed.any():
        raise ValueError("invalid argument `campaign`: no run touched down")
    soft = runs["success"] & landed
    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(2, 3)
    ax = axes[0, 0]
    bins = min(60, max(10, int(np.sqrt(landed.sum()))))
    # The histogram spans the touchdowns' misses up to 4 interquartile ranges beyond the
    # quartiles (6 sigma of a Gaussian): a few runs kilometres off would crush a metre-wide
    # distribution into one bar. Each curve counts what lies beyond the axis.
    x = miss[landed]
    q1, q3 = np.quantile(x, [0.25, 0.75])
    lo, hi = max(float(x.min()), q1 - 4.0 * (q3 - q1)), min(float(x.max()), q3 + 4.0 * (q3 - q1))
    pad = max(0.05 * (hi - lo), 0.05)
    span = (lo - pad, hi + pad)
    for key, label, color in [
        ("miss_m", "touchdown (truth)", "tab:blue"),
        ("fsw_miss_m", "flight software's belief", "tab:orange"),
        ("hover_miss_m", "hover point", "tab:green"),
    ]:
        x = runs[key][np.isfinite(runs[key])]
        outside = int(((x < span[0]) | (x > span[1])).sum())
        if outside:
            label += f" ({outside} beyond the axis)"
        ax.hist(x, bins=bins, range=span, histtype="step", lw=1.5, color=color, label=label)
    ax.set_xlim(*span)
    ax.axvline(0.0, color="k", lw=0.5)
    ax.set_xlabel("miss (m, + beyond the site)")
    ax.set_ylabel("runs")
    ax.legend(loc="upper left", fontsize="small")
    ax.grid(True, alpha=0.3)
    panels = [
        (axes[0, 1], "r0", "initial altitude $r_0 - R_M$", "km", 1e-3),
        (axes[0, 2], "v_r0", "initial radial velocity $v_{r,0}$", "m/s", 1.0),
        (axes[1, 0], "v_t0", "initial transverse velocity $v_{t,0}$", "m/s", 1.0),
        (axes[1, 1], "coast_s", "coast before ignition", "s", 1.0),
        (axes[1, 2], "psi0", "initial attitude $\\psi_0$", "deg", 180.0 / np.pi),
    ]
    radius = float(campaign.config.moon.radius)
    for ax, key, label, unit, k in panels:
        x = (runs[key] - radius if key == "r0" else runs[key]) * k
        ax.scatter(x[soft], miss[soft], s=8, color="tab:blue", alpha=0.7, label="soft")
        bad = landed & ~soft
        if bad.any():
            ax.scatter(x[bad], miss[bad], s=30, marker="x", color="tab:red", label="not soft")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_xlabel(f"{label} ({unit})")
        ax.set_ylabel("miss (m)")
        ax.xaxis.set_major_locator(MaxNLocator(nbins=4))  # labels that do not overlap
        ax.grid(True, alpha=0.3)
    p = campaign.summary.get("site", {}).get("abs_miss_m") or {}
    worst = f", |miss| p99.7 {p['p99_7']:.3g} m, max {p['max']:.3g} m" if p else ""
    s = campaign.summary
    fig.suptitle(
        f"Landing dispersion: site {site:g} km, {s['soft_touchdowns']}/{s['runs']} soft{worst} (seed {s['seed']})"
    )
    return fig


# ---------------------------------------------------------------------------------------------
# Analysis figures (pylander.analysis)

# How an initial-state column is shown: (label, unit, factor from SI/radians).
_AXES: dict[str, tuple[str, str, float]] = {
    "r0": ("initial altitude offset $\\Delta r_0$", "km", 1e-3),
    "xi0": ("initial right ascension offset $\\Delta\\xi_0$", "deg", 180.0 / np.pi),
    "v_r0": ("initial radial velocity offset $\\Delta v_{r,0}$", "m/s", 1.0),
    "v_t0": ("initial transverse velocity offset $\\Delta v_{t,0}$", "m/s", 1.0),
    "psi0": ("initial attitude offset $\\Delta\\psi_0$", "deg", 180.0 / np.pi),
    "rate0": ("initial rate offset $\\Delta\\dot\\psi_0$", "deg/s", 180.0 / np.pi),
}

_OUTCOME_COLORS: dict[str, Any] = {
    "soft": (0.30, 0.69, 0.29),
    "crash": (0.89, 0.10, 0.11),
    "invalid_initial": (0.60, 0.60, 0.60),
    "time_limit": (1.00, 0.50, 0.00),
    "guidance": (0.60, 0.31, 0.64),
    "non_finite": (0.65, 0.34, 0.16),
    "mass_depleted": (0.97, 0.51, 0.75),
    "site_unreachable": (0.12, 0.47, 0.71),
    "stalled": (0.40, 0.40, 0.00),
    "panic": (0.0, 0.0, 0.0),
}


def tornado(
    sensitivity: Any,
    *,
    outputs: Sequence[str] | None = None,
    metric: str = "prcc",
    figsize: tuple[float, float] | None = None,
) -> Figure:
    """Tornado chart of :func:`pylander.analysis.sensitivity`: one panel per output, a bar per
    input (``metric`` ``"prcc"`` or ``"spearman"``), sorted by magnitude, with the 95% interval
    as an error bar. Outputs whose coefficients are all NaN (e.g. ``success`` when every run
    landed) are left out."""
    if metric not in ("prcc", "spearman"):
        raise ValueError(f"invalid argument `metric` = {metric!r}: 'prcc' or 'spearman'")
    from .analysis import OUTPUTS

    df = sensitivity
    names = list(outputs) if outputs is not None else list(dict.fromkeys(df["output"]))
    names = [o for o in names if df.loc[df["output"] == o, metric].notna().any()]
    if not names:
        raise ValueError("invalid argument `sensitivity`: no output with finite coefficients")
    cols = min(len(names), 4)
    rows = (len(names) + cols - 1) // cols
    fig = Figure(figsize=figsize or (3.6 * cols, 0.4 + 2.9 * rows), layout="constrained")
    axs = np.atleast_1d(fig.subplots(rows, cols, squeeze=False)).ravel()
    for ax, name in zip(axs, names):
        d = df[df["output"] == name].copy()
        d = d.assign(mag=d[metric].abs()).sort_values("mag")
        vals = d[metric].to_numpy(dtype=float)
        lo, hi = d[f"{metric}_lo"].to_numpy(dtype=float), d[f"{metric}_hi"].to_numpy(dtype=float)
        err = np.vstack([vals - lo, hi - vals])
        colors = ["tab:red" if v < 0 else "tab:blue" for v in vals]
        ax.barh(d["input"], vals, xerr=err, color=colors, alpha=0.85, capsize=2)
        ax.axvline(0.0, color="k", lw=0.6)
        ax.set_xlim(-1.05, 1.05)
        ax.set_title(OUTPUTS.get(name, name), fontsize=10)
        ax.set_xlabel(f"{'PRCC' if metric == 'prcc' else 'Spearman rho'} (dimensionless)")
        ax.grid(True, axis="x", alpha=0.3)
    for ax in axs[len(names):]:
        ax.set_visible(False)
    n = int(df["n"].max()) if "n" in df else 0
    fig.suptitle(
        f"What drives the touchdown: {'partial rank' if metric == 'prcc' else 'Spearman rank'} correlation "
        f"of each drawn input with each output ({n} runs; bars: 95% interval; red negative, blue positive)"
    )
    return fig


def robustness(table: Any, *, figsize: tuple[float, float] = (7.5, 5.0)) -> Figure:
    """P(soft touchdown) against the scale of each source of :func:`pylander.analysis.robustness`,
    one line per source, with the Wilson 95% intervals as a band and error bars."""
    fig = Figure(figsize=figsize, layout="constrained")
    ax = fig.subplots()
    for source, d in table.groupby("source", sort=False):
        d = d.sort_values("scale")
        x, p = d["scale"].to_numpy(float), d["p_soft"].to_numpy(float)
        lo, hi = d["p_lo"].to_numpy(float), d["p_hi"].to_numpy(float)
        yerr = np.clip(np.vstack([p - lo, hi - p]), 0.0, None)  # rounding can put p a hair outside
        line = ax.errorbar(x, p, yerr=yerr, marker="o", capsize=3, label=str(source))
        ax.fill_between(x, lo, hi, alpha=0.15, color=line[0].get_color())
    ax.set_xlabel("scale on the source's sigmas (x the configured value)")
    ax.set_ylabel("P(soft touchdown)")
    ax.set_ylim(min(0.0, float(table["p_lo"].min())) if float(table["p_lo"].min()) < 0.5 else
                max(0.0, float(table["p_lo"].min()) - 0.05), 1.01)
    ax.grid(True, alpha=0.3)
    ax.legend(title="source", loc="lower left")
    runs = sorted(set(int(r) for r in table["runs"]))
    ax.set_title(f"Robustness: P(soft) with Wilson 95% intervals ({'/'.join(map(str, runs))} runs per point)")
    return fig


def capture_region(region: Any, *, figsize: tuple[float, float] = (8.5, 6.5)) -> Figure:
    """The outcome map of :func:`pylander.analysis.capture_region`: each start of the grid
    coloured by its outcome (soft, crash, invalid start below the hover altitude, ...), the
    1-sigma and 3-sigma ellipses of the dispersions on the two axes, the nominal start, and (for
    altitude by radial velocity) the braking boundary v_r0 = -sqrt(2 (T/m0 - g0) h0)."""
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.lines import Line2D
    from matplotlib.patches import Ellipse, Patch

    xl, xu, xf = _AXES[region.x]
    yl, yu, yf = _AXES[region.y]
    classes = [c for c in _OUTCOME_COLORS if (region.outcome == c).any()]
    classes += sorted(set(np.unique(region.outcome)) - set(classes))
    colors = [_OUTCOME_COLORS.get(c, (0.2, 0.2, 0.8)) for c in classes]
    codes = np.vectorize(classes.index)(region.outcome)
    fig = Figure(figsize=figsize, layout="constrained")
    ax = fig.subplots()
    ax.pcolormesh(
        region.x_offsets * xf, region.y_offsets * yf, codes, shading="nearest",
        cmap=ListedColormap(colors), norm=BoundaryNorm(np.arange(len(classes) + 1) - 0.5, len(classes)),
    )
    handles: list[Any] = []
    total = region.outcome.size
    for c, col in zip(classes, colors):
        handles.append(Patch(facecolor=col, label=f"{c} ({int((region.outcome == c).sum())}/{total})"))
    sx, sy = region.sigma[region.x] * xf, region.sigma[region.y] * yf
    for k, ls in ((1, "-"), (3, "--")):
        if sx > 0 and sy > 0:
            ax.add_patch(Ellipse((0.0, 0.0), 2 * k * sx, 2 * k * sy, fill=False, color="k", lw=1.5, ls=ls))
            handles.append(Line2D([], [], color="k", ls=ls, label=f"{k}-sigma dispersion"))
    if np.isfinite(region.braking_boundary).any():
        ax.plot(region.x_offsets * xf, region.braking_boundary * yf, color="navy", lw=1.5, ls=":")
        handles.append(Line2D([], [], color="navy", ls=":", label=r"braking boundary $v_{r,0}^2 = 2(T/m_0-g)h_0$"))
    ax.plot([0.0], [0.0], marker="+", color="k", ms=12, mew=2, ls="")
    handles.append(Line2D([], [], marker="+", color="k", ms=10, mew=2, ls="", label="nominal start"))
    ax.set_xlim(region.x_offsets.min() * xf, region.x_offsets.max() * xf)
    ax.set_ylim(region.y_offsets.min() * yf, region.y_offsets.max() * yf)
    ax.set_xlabel(f"{xl} ({xu})")
    ax.set_ylabel(f"{yl} ({yu})")
    ax.legend(handles=handles, loc="best", fontsize=8, framealpha=0.9)
    ax.set_title(f"Capture region: outcome of {total} starts ({len(region.x_offsets)} x {len(region.y_offsets)} grid)")
    return fig


def optimal_vs_flown(run: Run, *, figsize: tuple[float, float] = (12.0, 4.0)) -> Figure:
    """The flown phase (a) of ``run`` (solid) beside the true minimum-time one from the same start
    and mass (model §12, dashed): altitude (km), v_r (m/s) and the thrust angle theta (deg; thrust
    = sin(theta) r_hat + cos(theta) t_hat, so the flown theta is 90 deg - (psi - xi))."""
    h = _history(run)
    opt = optimal_phase_a(run.config, initial=run.initial, samples=400)
    m = h["phase"] == 0
    t = h["t"][m]
    fig = Figure(figsize=figsize, layout="constrained")
    axs = fig.subplots(1, 3, sharex=True)
    theta_flown = 90.0 - np.degrees(h["psi"][m] - h["xi"][m])
    theta_flown = np.mod(theta_flown, 360.0)
    flown = [h["altitude"][m] / 1000.0, h["v_r"][m], theta_flown]
    t_opt = np.asarray(opt["t"])
    best = [np.asarray(opt["altitude"]) / 1000.0, np.asarray(opt["v_r"]), np.asarray(opt["theta_deg"])]
    labels = ["altitude (km)", "$v_r$ (m/s)", r"thrust angle $\theta$ (deg)"]
    for ax, y, yo, label in zip(axs, flown, best, labels):
        ax.plot(t, y, lw=1.0, label=f"flown ({t[-1]:.2f} s)")
        ax.plot(t_opt, yo, lw=1.0, ls="--", label=f"minimum time ({opt['t_f']:.2f} s)")
        ax.set_ylabel(label)
        ax.set_xlabel("time (s)")
    axs[0].legend(fontsize="small")
    fig.suptitle(f"Phase (a) of run {run.index}: flown vs the true minimum-time transfer")
    return fig


def gap_vs_attitude_error(campaign: Campaign, *, figsize: tuple[float, float] = (7.5, 5.0)) -> Figure:
    """The optimality gap (%) of each run against its initial attitude error: psi0 minus the
    attitude of the minimum-time start (model §12, for the nominal start; deg). Needs a campaign
    flown with ``optimality=True``."""
    df = campaign.to_pandas()
    if df["optimality_gap"].isna().all():
        raise ValueError("invalid argument `campaign`: flown without optimality=True (no optimality_gap)")
    opt = optimal_phase_a(campaign.config, samples=2)
    psi_opt0 = float(opt["psi_deg"][0])
    err = np.degrees(df["psi0"].to_numpy() - df["xi0"].to_numpy()) - psi_opt0
    fig = Figure(figsize=figsize, layout="constrained")
    ax = fig.subplots()
    ax.scatter(err, 100.0 * df["optimality_gap"].to_numpy(), s=4, alpha=0.5)
    ax.set_xlabel(r"initial attitude error $\psi_0 - \psi^*_0$ (deg)")
    ax.set_ylabel("optimality gap of phase (a) (%)")
    ax.set_title(f"Optimality gap against the initial attitude error ({len(df)} runs)")
    return fig


def worst_runs(campaign: Any, n: int = 3) -> list[int]:
    """The ``n`` runs of a campaign (in memory or stored) furthest from their goal: the failed
    runs first (in index order), then the soft ones by their worst pad's v_r (the lowest
    first). In a campaign to a landing site, the failed runs but ``site_unreachable`` first (by
    the miss, those without a touchdown first), then the others by the miss (the largest
    |miss_m| first; a start that could not reach the site, which never ignites, last)."""
    df = campaign.to_pandas()
    failed = ~df["success"].astype(bool)
    if "miss_m" in df.columns and df["miss_m"].notna().any():
        first = failed & (df["failure"] != "site_unreachable")
        size = df["miss_m"].abs()
        key = (-size.fillna(np.inf)).where(first, -size.fillna(-np.inf))
    else:
        first = failed
        key = df[[f"pad{i}_v_r" for i in range(1, 5)]].min(axis=1).fillna(-np.inf)
    order = df.assign(_later=~first, _key=key).sort_values(["_later", "_key", "index"], kind="stable")
    return [int(i) for i in order["index"].head(max(n, 0))]


def timeline(run: Run, *, start: float | None = None, figsize: tuple[float, float] = (11.0, 12.0)) -> Figure:
    """One run as its flight software saw it, against time (``start`` to the end of the run;
    default: 2 s before the phase change). ``run`` is flown with ``record=True`` and
    ``fsw_log=True`` (``pylander.simulate(campaign, run_index=i, fsw_log=True)``):

    1. the main engine: the command of each guidance sample (phase (a) burns but where a sample
       cuts the engine for a mid-course coast, the coast's samples are off until an ignition)
       and the engine's actual state (the delays show between them);
    2. the side jets: the mode of the history (0 off, +/-1 torque pair, +/-2 translation) and the
       PWM pulse of each control cycle (on-time, signed);
    3. altitude, true and measured;
    4. v_r, true and measured;
    5. step 6 of phase (b) (model §3.2): the predicted touchdown velocity v_Ef of each sample
       (+inf drawn at the top edge) and v_E1, against the window [phase_b.v_r_threshold, 0] of
       rules 6(a)/6(b) (without the margins of ``phase_b.knowledge``), each sample's rule named;

    6. with a landing site: the distance to the site along track (history ``site_downrange``);

    with the end of the run marked in every panel and its failure in the title (with a site, its
    miss and, when the flight software gave the site up, when, why and by how much).
    """
    h = _history(run)
    log = run.fsw_log
    if log is None:
        raise ValueError(
            f"run {run.index} was flown without fsw_log=True: the timeline needs the flight software's log"
        )
    t = h["t"]
    t0 = _phase_b_start(h) - 2.0 if start is None else float(start)
    t_end = float(t[-1])
    if not t0 < t_end:
        raise ValueError(f"invalid argument `start` = {start}: must be before the end of the run ({t_end:.3f} s)")
    keep = t >= t0
    site = run.record.get("site_downrange_km")
    fig = Figure(figsize=figsize, layout="constrained")
    axes = fig.subplots(6 if site is not None else 5, 1, sharex=True)
    lt = log["t"].to_numpy(float)
    b = log[(log["kind"] == "phase_b") & (lt >= t0)]
    c = log[(log["kind"] == "control") & (lt >= t0)]

    ax = axes[0]
    ax.step(t[keep], h["main_engine"][keep].astype(float), where="post", color="k", label="engine state (truth)")
    cmd_t, cmd = _engine_commands(log, t0)
    if len(cmd_t):
        ax.step(cmd_t, cmd, where="post", color="tab:orange", ls="--", label="engine command (guidance)")
    ax.set_yticks([0, 1], ["off", "on"])
    ax.set_ylabel("main engine")
    ax.legend(loc="center left", fontsize="small")

    ax = axes[1]
    ax.step(t[keep], h["jet_mode"][keep], where="post", color="k", label="jet mode")
    pulse = (c["c_on_time"].astype(float) * c["c_sign"].astype(float)).to_numpy()
    ax2 = ax.twinx()
    ax2.vlines(c["t"].to_numpy(float), 0.0, pulse, color="tab:blue", alpha=0.6, label="PWM pulse")
    ax2.set_ylabel("pulse on-time x sign (s)")
    ax.set_ylabel("jet mode")
    ax.legend(loc="upper left", fontsize="small")
    ax2.legend(loc="upper right", fontsize="small")

    for ax, true, meas, label in (
        (axes[2], "altitude", "measured_altitude", "altitude (m)"),
        (axes[3], "v_r", "measured_v_r", "v_r (m/s)"),
    ):
        ax.plot(t[keep], h[true][keep], color="k", label="true")
        ax.plot(t[keep], h[meas][keep], color="tab:red", ls="--", label="measured")
        ax.set_ylabel(label)
        ax.legend(loc="best", fontsize="small")

    ax = axes[4]
    v_th = float(run.config.phase_b.v_r_threshold)
    ax.axhspan(v_th, 0.0, color="tab:green", alpha=0.15, label=f"window [{v_th:g}, 0] m/s (6a/6b)")
    bt = b["t"].to_numpy(float)
    v_ef = b["b_v_ef"].to_numpy(float)
    v_e1 = b["b_v_e1"].to_numpy(float)
    finite = np.isfinite(v_ef)
    ax.plot(bt[finite], v_ef[finite], "o", ms=3, color="tab:purple", label="predicted v_Ef")
    ax.plot(bt, v_e1, ".", ms=2, color="tab:gray", label="v_E1")
    if len(bt):
        lo = float(np.nanmin(np.concatenate([v_ef[finite], v_e1, [v_th]])))
        hi = max(1.0, float(np.nanmax(np.concatenate([v_ef[finite], [0.0]]))))
        top = hi + 0.1 * (hi - lo)
        ax.plot(bt[~finite], np.full((~finite).sum(), top), "^", ms=4, color="tab:purple", label="v_Ef = +inf")
        ax.set_ylim(lo - 0.1 * (hi - lo), top + 0.1 * (hi - lo))
        rules = b["b_main_rule"].to_numpy(object)
        for i in np.flatnonzero(np.r_[True, rules[1:] != rules[:-1]]):
            ax.annotate(str(rules[i]), (bt[i], top), fontsize="x-small", xytext=(0, -10), textcoords="offset points")
    ax.set_ylabel("step 6 (m/s)")
    ax.legend(loc="lower left", fontsize="small")

    if site is not None:
        ax = axes[5]
        ax.plot(t[keep], h["site_downrange"][keep], color="k", label="true (+ beyond the site)")
        ax.axhline(0.0, color="tab:green", lw=0.8, label=f"site ({site:g} km)")
        ax.set_ylabel("distance to the site (m)")
        ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel("time from periselenium (s)")

    failure = run.touchdown.get("failure_detail") or None
    for ax in axes:
        ax.axvline(t_end, color="tab:red" if failure else "tab:green", lw=1.0)
        ax.grid(True, alpha=0.3)
    outcome = f"FAILED: {failure}" if failure else "soft touchdown"
    if len(outcome) > 110:  # the figure's width
        outcome = outcome[:107] + "..."
    title = f"Run {run.index}: {outcome} (end at {t_end:.2f} s, red/green line)"
    if site is not None:
        title += "\n" + _site_outcome(run.record, site)
    fig.suptitle(title, fontsize="medium")
    return fig


def _site_outcome(record: dict[str, Any], site: float) -> str:
    """The miss of a run to a landing site, and when and why it gave the site up."""
    miss = record.get("miss_m")
    text = f"miss {miss:+.2f} m from the {site:g} km site" if miss is not None else f"no touchdown ({site:g} km site)"
    reason = record.get("site_given_up")
    if reason:
        at, by = record.get("site_given_up_s"), record.get("site_given_up_m")
        text += f"; site given up ({reason}" + (f" at t = {at:.1f} s" if at is not None else "")
        unit = "deg" if reason == "finish_turns" else "m"
        text += (f", {by:+.0f} {unit}" if by is not None else "") + ")"
    return text


def _engine_commands(log: Any, t0: float) -> tuple[np.ndarray[Any, Any], np.ndarray[Any, Any]]:
    """The main engine's command from the flight software's log, from ``t0``: on at each phase (a)
    sample but one that cuts the engine (``a_sample`` = ``coast``: a mid-course coast or a
    raise's end), off at each coast sample but at an ignition (on from ``i_time``), and step 6's
    command at each phase (b) sample."""
    kinds = log["kind"]
    times: list[np.ndarray[Any, Any]] = []
    values: list[np.ndarray[Any, Any]] = []
    a = log[kinds == "phase_a"]
    times.append(a["t"].to_numpy(float))
    values.append((a["a_sample"] != "coast").to_numpy(float))
    c = log[kinds == "coast"]
    off = c[c["i_decision"] != "ignite"]
    on = c[c["i_decision"] == "ignite"]
    times += [off["t"].to_numpy(float), on["t"].to_numpy(float), on["i_time"].to_numpy(float)]
    values += [np.zeros(len(off)), np.zeros(len(on)), np.ones(len(on))]
    b = log[kinds == "phase_b"]
    times.append(b["t"].to_numpy(float))
    values.append(b["b_engine_on"].astype(float).to_numpy())
    t = np.concatenate(times)
    v = np.concatenate(values)
    order = np.argsort(t, kind="stable")
    t, v = t[order], v[order]
    keep = t >= t0
    return t[keep], v[keep]
