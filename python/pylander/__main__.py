"""Command line: ``python -m pylander report --runs N --seed S --out DIR``, or
``python -m pylander report --from CAMPAIGN_DIR --out DIR``.

``report`` flies a Monte Carlo campaign and writes ``summary.json`` and ``runs.csv`` (the same
files as the Rust ``montecarlo`` CLI), or, with ``--from``, reads a stored campaign directory
(``montecarlo --out``, ``pylander.distributed.monte_carlo(..., out=)``: verified, with the
configuration, seed and scales its manifest records) and links to its files. It re-flies the
first few runs with their time histories and writes the paper's figures as PNG (Agg backend):

- ``fig2_phase_a.png``, ``fig3_phase_b.png``, ``fig4_torque.png`` (first re-flown run),
  ``fig5_last_seconds.png``, ``touchdown_dispersion.png``;
- ``sensitivity.csv`` and ``tornado.png`` (:func:`pylander.analysis.sensitivity` of the campaign);
- ``robustness.csv`` and ``robustness.png`` (P(soft) at 0x-3x the dispersions, ``--robustness-runs``
  runs each; ``--no-robustness`` skips it);
- ``capture_region.png`` (a ``--capture-grid`` x ``--capture-grid`` grid of initial altitude by
  initial v_r; ``--no-capture-region`` skips it);
- ``timeline_<I>.png`` (:func:`pylander.plots.timeline`) of the ``--timelines`` worst runs
  (:func:`pylander.plots.worst_runs`: the failed ones first, then by the worst pad's v_r, or by
  the miss with a landing site), re-flown with the flight software's log;
- with a landing site, ``landing_dispersion.png`` and a section of the page for the site: the
  miss and its percentiles, the touchdowns within 50 m, the runs that gave the site up (when,
  why, by how much) and those that landed beyond 50 m, and the propellant against the same
  campaign flown without the site (``--no-site-baseline`` skips that campaign);
- ``report.html``: one page with the tables and every figure, referencing only the files beside it
  (readable offline).

Exit codes (as the Rust CLI): 0 done, 1 an output file or directory cannot be written (the
message names the path and the OS error), 2 bad arguments or configuration, 130 interrupted.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np


class OutputError(Exception):
    """An output file or directory of the report cannot be written (exit code 1)."""

    def __init__(self, path: Path, error: OSError) -> None:
        super().__init__(f"cannot write {path}: {error.strerror or error}")
        self.path = path
        self.error = error


def _write(path: Path, write: Callable[[], object]) -> None:
    """Runs ``write`` (which writes ``path``); an ``OSError`` becomes an :class:`OutputError`."""
    try:
        write()
    except OSError as e:
        raise OutputError(path, e) from e


def _report(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")

    from . import Config, monte_carlo, plots, read_campaign

    out = Path(args.out)
    if args.from_dir is not None:
        campaign: Any = read_campaign(args.from_dir)
        if not campaign.complete:
            raise ValueError(f"--from {args.from_dir}: the campaign did not finish (`montecarlo --resume` completes it)")
        cfg = campaign.config
        _write(out, lambda: out.mkdir(parents=True, exist_ok=True))
        stored = Path(os.path.relpath(campaign.path, out))
        files = {"summary.json": stored / "summary.json", "runs": stored / ("runs.parquet" if campaign.format == "parquet" else "runs.csv")}
    else:
        cfg = Config.from_toml(args.config) if args.config else Config()
        campaign = monte_carlo(
            cfg,
            runs=args.runs,
            seed=args.seed,
            threads=args.threads,
            dispersion_scale=args.dispersion_scale,
            error_scale=args.error_scale,
            progress=not args.quiet,
        )
        _write(out, lambda: out.mkdir(parents=True, exist_ok=True))
        _write(out / "summary.json", lambda: (out / "summary.json").write_text(campaign.summary_json()))
        _write(out / "runs.csv", lambda: campaign.to_csv(out / "runs.csv"))
        files = {"summary.json": Path("summary.json"), "runs": Path("runs.csv")}

    n = min(args.histories, len(campaign))
    # Each re-flight releases the GIL: fly them on a few threads.
    with ThreadPoolExecutor(max_workers=max(1, min(n, os.cpu_count() or 1))) as pool:
        reruns = list(pool.map(lambda i: campaign.rerun(i, fsw_log=False), range(n)))

    site = None
    figures = {"touchdown_dispersion.png": plots.touchdown_dispersion(campaign)}
    if cfg.target.site_downrange_km is not None:
        site = _site_section(campaign, cfg, args)
        if np.isfinite(campaign.runs["miss_m"]).any():
            figures["landing_dispersion.png"] = plots.landing_dispersion(campaign)
    if reruns:
        figures["fig2_phase_a.png"] = plots.phase_a(reruns)
        figures["fig3_phase_b.png"] = plots.phase_b(reruns)
        figures["fig4_torque.png"] = plots.torque(reruns[0])
        figures["fig5_last_seconds.png"] = plots.last_seconds(reruns, seconds=args.last_seconds)
    for i in plots.worst_runs(campaign, args.timelines):
        figures[f"timeline_{i}.png"] = plots.timeline(campaign.rerun(i))
    from . import analysis

    try:
        sens = analysis.sensitivity(campaign)
    except ValueError:  # no input varies (one run, or --dispersion-scale 0): nothing to correlate
        sens = None
    if sens is not None:
        _write(out / "sensitivity.csv", lambda: sens.to_csv(out / "sensitivity.csv", index=False))
        if sens["prcc"].notna().any():
            figures["tornado.png"] = plots.tornado(sens)
    robust = None
    if not args.no_robustness:
        # The dispersions, and each section of the error model the configuration switches on.
        sections = cfg.to_dict()
        sources = ["dispersions"] + [
            name for name in analysis.ERROR_SECTIONS
            if any(v for v in sections[name].values() if isinstance(v, (int, float)))
        ]
        robust = analysis.robustness(
            cfg, scales=(0.0, 1.0, 2.0, 3.0), sources=sources, runs=args.robustness_runs, seed=campaign.seed,
            threads=args.threads,
        )
        robust = robust[robust["runs"] > 0]  # a scale the configuration cannot take (warned)
        _write(out / "robustness.csv", lambda: robust.to_csv(out / "robustness.csv", index=False))
        figures["robustness.png"] = plots.robustness(robust)
    region = None
    if not args.no_capture_region:
        g = args.capture_grid
        s0 = cfg.dispersions.r0_sigma or 2000.0
        region = analysis.capture_region(
            cfg, x="r0", y="v_r0", x_offsets=np.linspace(-6 * s0, 4 * s0, g),
            y_offsets=np.linspace(-400.0, 200.0, g), threads=args.threads,
        )
        figures["capture_region.png"] = plots.capture_region(region)
    for name, fig in figures.items():
        _write(out / name, lambda: fig.savefig(out / name, dpi=args.dpi))
    html = _html(campaign, sens, robust, region, list(figures), files, site)
    _write(out / "report.html", lambda: (out / "report.html").write_text(html, encoding="utf-8"))

    if not args.quiet:
        s = campaign.summary
        td = s["touchdown"]
        print(f"{s['runs']} runs, seed {s['seed']}: {s['soft_touchdowns']} soft touchdowns")
        for key, unit in [("v_r", "m/s"), ("v_t_rel", "m/s"), ("tilt_deg", "deg"), ("rate_deg_s", "deg/s"),
                          ("time_of_flight_s", "s")]:
            st = td.get(key)
            if st:
                print(f"  {key:<17} mean {st['mean']:+.4g} {unit}, std {st['std']:.4g}")
        if site is not None:
            print("  " + site.headline)
        wrote = "report.html" if args.from_dir is not None else "summary.json, runs.csv, report.html"
        print(f"wrote {out}/{wrote} and {len(figures)} figures")
    return 0


_CAPTIONS = {
    "touchdown_dispersion.png": "Touchdown v_r against v_t,R of every run, with the soft envelope.",
    "landing_dispersion.png": "The miss at touchdown (+ beyond the site): its histogram over the touchdowns' misses "
                              "(to 4 interquartile ranges beyond the quartiles), with the flight software's belief and the hover point's miss (each curve "
                              "counts the runs beyond the axis), and the miss against the initial state and the coast "
                              "before ignition.",
    "fig2_phase_a.png": "Paper Fig. 2: phase (a) of the re-flown runs.",
    "fig3_phase_b.png": "Paper Fig. 3: phase (b) of the re-flown runs.",
    "fig4_torque.png": "Paper Fig. 4: commanded and modulated torque of the first run.",
    "fig5_last_seconds.png": "Paper Fig. 5: the last seconds before touchdown.",
    "tornado.png": "Partial rank correlation (PRCC) of each drawn input with each output, 95% intervals.",
    "robustness.png": "P(soft) as the dispersions are scaled, Wilson 95% intervals.",
    "capture_region.png": "Outcome of a grid of starts, with the 1- and 3-sigma dispersions and the braking "
                          "boundary.",
}


def _caption(name: str) -> str:
    if name.startswith("timeline_"):
        i = name[len("timeline_"):-len(".png")]
        return (f"Run {i} (one of the worst runs): engine command and state, jets, measured and true altitude "
                "and v_r, step 6's window against the predicted v_Ef.")
    return _CAPTIONS.get(name, name)


#: The miss a site campaign's report counts its touchdowns within, m (as summary.json's
#: ``site.within_50_m``).
MISS_BOUND_M = 50.0


@dataclass
class _Site:
    """The landing site's part of the report: a line for standard output and the page's section."""

    headline: str
    beyond: int
    html: list[str]


def _site_section(campaign: Any, cfg: Any, args: argparse.Namespace) -> _Site:
    """The miss and its percentiles, the given-up runs and those beyond :data:`MISS_BOUND_M`, and
    the propellant against the same runs flown without the site (unless ``--no-site-baseline``)."""
    import html

    import pandas as pd

    from . import Config, monte_carlo

    km = cfg.target.site_downrange_km
    s = campaign.summary
    site = s.get("site") or {}
    df = campaign.to_pandas()
    miss = df["miss_m"]
    landed = miss.notna()
    beyond = landed & (miss.abs() > MISS_BOUND_M)
    given = df["site_given_up"].notna()
    within = int((landed & ~beyond).sum())
    reasons = df.loc[given, "site_given_up"].value_counts().sort_index()
    by_reason = ", ".join(f"{k} {v}" for k, v in reasons.items())
    parts = [
        "<h2>Landing site</h2>",
        f"<p>Site {km:g} km downrange of the start's ground point. <b>{within} of {int(landed.sum())} touchdowns "
        f"within {MISS_BOUND_M:g} m</b> of the site; {int(beyond.sum())} beyond it "
        f"({int((beyond & given).sum())} of them after giving the site up); {int(given.sum())} runs gave the site "
        f"up{' (' + html.escape(by_reason) + ')' if by_reason else ''}. The miss is the signed surface distance of "
        "the touchdown point from the site, positive beyond it.</p>",
    ]
    rows = {}
    for key, label in (("abs_miss_m", "|miss| at touchdown"), ("abs_fsw_miss_m", "|miss| the flight software believes")):
        p = site.get(key)
        if p:
            rows[label] = {"p50": p["p50"], "p95": p["p95"], "p99": p["p99"], "p99.7": p["p99_7"], "max": p["max"]}
    headline = f"site {km:g} km: {within}/{int(landed.sum())} touchdowns within {MISS_BOUND_M:g} m"
    if rows:
        parts += [
            "<h3>Miss percentiles (m)</h3>",
            pd.DataFrame(rows).T.to_html(float_format=lambda v: f"{v:.4g}"),
            "<p>Percentiles of summary.json (a quantile sketch: each within 1% of the exact value, the largest "
            "exact).</p>",
        ]
        p = site["abs_miss_m"]
        headline += f", |miss| p50 {p['p50']:.3g} m, p99 {p['p99']:.3g} m, max {p['max']:.3g} m"
    headline += f"; {int(given.sum())} runs gave the site up"
    stats = {label: site[key] for key, label in (
        ("miss_m", "miss at touchdown (m)"), ("fsw_miss_m", "miss the flight software believes (m)"),
        ("hover_miss_m", "miss of the hover point (m)"), ("coast_s", "coast before ignition (s)"),
        ("powered_descent_s", "powered descent (s)"),
    ) if site.get(key)}
    if stats:
        parts += [
            "<h3>Statistics</h3>",
            pd.DataFrame(stats).T[["mean", "std", "min", "max", "count"]].to_html(float_format=lambda v: f"{v:.4g}"),
        ]
    listed = df[given | beyond].assign(_abs=miss.abs()).sort_values("_abs", ascending=False, na_position="first")
    cols = ["index", "success", "failure", "miss_m", "site_given_up", "site_given_up_s", "site_given_up_m",
            "coast_s", "recoast_s"]
    shown = 30
    parts.append("<h3>Runs that gave the site up or landed beyond 50 m</h3>")
    if len(listed):
        table = listed[cols].head(shown).astype(object)
        table = table.where(table.notna(), "-")  # text columns hold None, the float ones NaN
        parts.append(table.to_html(index=False, float_format=lambda v: f"{v:.4g}", classes="given-up"))
        if len(listed) > shown:
            parts.append(f"<p>... and {len(listed) - shown} more (runs.csv: site_given_up, miss_m).</p>")
    else:
        parts.append("<p>None.</p>")
    if not args.no_site_baseline:
        d = cfg.to_dict()
        d["target"]["site_downrange_km"] = None
        free = monte_carlo(
            Config.from_dict(d), runs=len(campaign), seed=campaign.seed, threads=args.threads,
            dispersion_scale=campaign.dispersion_scale, error_scale=campaign.error_scale, progress=False,
        )
        table = {}
        for label, c in (("with the site", campaign), ("without a site", free)):
            cs = c.summary
            prop = cs["touchdown"].get("propellant_kg") or {}
            table[label] = {
                "soft": cs["soft_touchdowns"],
                "runs": cs["runs"],
                "propellant mean (kg)": prop.get("mean"),
                "propellant std (kg)": prop.get("std"),
                "propellant max (kg)": prop.get("max"),
            }
        parts += [
            "<h3>Propellant against the same campaign without a site</h3>",
            "<p>The same runs (seed, dispersions, errors) flown free range: what landing at the site costs.</p>",
            pd.DataFrame(table).T.to_html(float_format=lambda v: f"{v:.4g}", na_rep="-"),
        ]
    return _Site(headline=headline, beyond=int(beyond.sum()), html=parts)


def _html(
    campaign: Any,
    sens: Any,
    robust: Any,
    region: Any,
    figures: list[str],
    files: dict[str, Path] | None = None,
    site: _Site | None = None,
) -> str:
    """report.html: the summary, sensitivity, robustness and capture-region tables, the landing
    site's section, and every figure (relative links to the PNGs beside it and to the campaign's
    files; no script, no remote resource)."""
    import html

    import pandas as pd

    files = files or {"summary.json": Path("summary.json"), "runs": Path("runs.csv")}
    s = campaign.summary
    lo, hi = s["success_ci95"]
    td = pd.DataFrame(
        {k: {m: v.get(m) for m in ("mean", "std", "min", "max", "count")} for k, v in s["touchdown"].items() if v}
    ).T
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8"><title>pylander campaign report</title>',
        "<style>body{font-family:sans-serif;max-width:1200px;margin:2em auto;padding:0 1em}"
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:2px 8px;"
        "text-align:right}img{max-width:100%;border:1px solid #ddd}figure{margin:2em 0}</style></head><body>",
        "<h1>Campaign report</h1>",
        f"<p>{s['runs']} runs, seed {s['seed']}, dispersion scale {s['dispersion_scale']:g}, "
        f"error scale {s['error_scale']:g}: "
        f"<b>{s['soft_touchdowns']} soft touchdowns</b> (95% Wilson interval on P(soft): [{lo:.4f}, {hi:.4f}]); "
        f"failures by reason: {html.escape(str(s['failures_by_reason'] or 'none'))}"
        + (f"; {site.beyond} touchdowns beyond {MISS_BOUND_M:g} m of the site (Landing site, below)" if site else "")
        + ". "
        + f'Files: <a href="{html.escape(files["summary.json"].as_posix())}">summary.json</a>, '
        + f'<a href="{html.escape(files["runs"].as_posix())}">{html.escape(files["runs"].name)}</a>'
        + (', <a href="sensitivity.csv">sensitivity.csv</a>' if sens is not None else "")
        + (', <a href="robustness.csv">robustness.csv</a>' if robust is not None else "") + ".</p>",
        "<h2>Touchdown statistics</h2>",
        td.to_html(float_format=lambda v: f"{v:.4g}"),
    ]
    if site is not None:
        parts += site.html
    if sens is not None:
        pivot = sens.pivot(index="input", columns="output", values="prcc").reindex(
            index=list(dict.fromkeys(sens["input"])), columns=list(dict.fromkeys(sens["output"]))
        )
        parts += [
            "<h2>Sensitivity (PRCC)</h2>",
            "<p>Partial rank correlation of each drawn input (rows) with each output (columns); intervals in "
            "sensitivity.csv.</p>",
            pivot.to_html(float_format=lambda v: f"{v:+.3f}", na_rep="-"),
        ]
    if robust is not None:
        r = robust.drop(columns=["failures"]).assign(failures=robust["failures"].map(lambda d: str(d) or "{}"))
        parts += ["<h2>Robustness</h2>", r.to_html(index=False, float_format=lambda v: f"{v:.4g}")]
    if region is not None:
        frac = pd.Series(region.fractions(), name="share of the grid").to_frame()
        parts += ["<h2>Capture region</h2>", frac.to_html(float_format=lambda v: f"{v:.3f}")]
    parts.append("<h2>Figures</h2>")
    for name in figures:
        cap = html.escape(_caption(name))
        parts.append(f'<figure><img src="{html.escape(name)}" alt="{cap}"><figcaption>{cap}</figcaption></figure>')
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m pylander", description="Lunar descent GNC simulator.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("report", help="campaign report: summary.json, runs.csv and the paper's figures")
    r.add_argument("--from", dest="from_dir", metavar="DIR",
                   help="report on the stored campaign directory DIR (montecarlo --out) instead of flying one: "
                        "its configuration, seed and scales (not with --runs, --seed, --config and the scales)")
    r.add_argument("--runs", type=int, default=None, help="number of dispersed descents (default 100)")
    r.add_argument("--seed", type=int, default=None, help="campaign seed (default 1)")
    r.add_argument("--out", default="pylander-report", help="output directory (default pylander-report)")
    r.add_argument("--config", help="TOML configuration; absent fields take the default values")
    r.add_argument("--threads", type=int, default=None, help="worker threads (default: all cores)")
    r.add_argument("--dispersion-scale", type=float, default=None, help="scale on every dispersion (default 1)")
    r.add_argument("--error-scale", type=float, default=None,
                   help="scale on every error sigma and both engine delays of the error model (default 1)")
    r.add_argument("--timelines", type=int, default=3,
                   help="worst runs drawn by plots.timeline, failed ones first (default 3; 0: none)")
    r.add_argument("--histories", type=int, default=10, help="runs re-flown for the time histories (default 10)")
    r.add_argument("--last-seconds", type=float, default=3.0, help="window of Fig. 5 (default 3 s)")
    r.add_argument("--dpi", type=int, default=120, help="resolution of the PNGs (default 120)")
    r.add_argument("--no-robustness", action="store_true", help="skip the robustness curves (costly)")
    r.add_argument("--robustness-runs", type=int, default=200,
                   help="runs per (source, scale) of the robustness curves (default 200)")
    r.add_argument("--no-capture-region", action="store_true", help="skip the capture-region map (costly)")
    r.add_argument("--capture-grid", type=int, default=31,
                   help="points per axis of the capture-region grid (default 31)")
    r.add_argument("--no-site-baseline", action="store_true",
                   help="with a landing site: do not fly the same campaign without the site (its propellant)")
    r.add_argument("--quiet", action="store_true", help="no progress bar and no summary on stdout")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m pylander`` (and the ``pylander`` script)."""
    args = _parser().parse_args(argv)
    if args.command == "report":
        own = {"--runs": args.runs, "--seed": args.seed, "--config": args.config,
               "--dispersion-scale": args.dispersion_scale, "--error-scale": args.error_scale}
        if args.from_dir is not None:
            given = [name for name, value in own.items() if value is not None]
            if given:
                print(f"pylander: --from {args.from_dir} reports the campaign its manifest records: "
                      f"{', '.join(given)} cannot be given with it", file=sys.stderr)
                return 2
        defaults = {"runs": 100, "seed": 1, "dispersion_scale": 1.0, "error_scale": 1.0}
        for name, value in defaults.items():
            if getattr(args, name) is None:
                setattr(args, name, value)
        if args.runs < 1:
            print("pylander: --runs must be >= 1", file=sys.stderr)
            return 2
        if args.robustness_runs < 1 or args.capture_grid < 2:
            print("pylander: --robustness-runs must be >= 1 and --capture-grid >= 2", file=sys.stderr)
            return 2
        if args.histories < 0 or args.timelines < 0:
            print("pylander: --histories and --timelines must be >= 0", file=sys.stderr)
            return 2
        try:
            return _report(args)
        except OutputError as e:
            print(f"pylander: {e}", file=sys.stderr)
            return 1
        except (ValueError, OSError) as e:  # bad arguments or configuration (e.g. --config unreadable)
            print(f"pylander: {e}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("pylander: interrupted", file=sys.stderr)
            return 130
    return 2  # pragma: no cover


if __name__ == "__main__":
    sys.exit(main())
