"""The miss of a campaign to a landing site wherever a user looks: the CLI's tables and its one-run
summary, ``plots.timeline`` (title, engine command through a mid-course coast, the distance to
the site), ``plots.worst_runs``, ``plots.landing_dispersion`` and ``python -m pylander report
--from DIR`` (its site section read in headless Chromium)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import pandas as pd
import pytest

import pylander
from browser import Chromium
from pylander import plots

matplotlib.use("Agg")

ROOT = Path(__file__).resolve().parents[1]
RUNS = 60


def giving_up_config() -> str:
    """The error budget with the shipped site for the optimal law, with half the ignition margin
    (flown at twice the errors): runs that coast again mid-course, runs that give the site up."""
    text = (ROOT / "configs" / "error-budget.toml").read_text() + "\n" + (ROOT / "configs" / "pinpoint-errors.toml").read_text()
    assert "ignition_margin_km = 22.0" in text
    return text.replace("ignition_margin_km = 22.0", "ignition_margin_km = 11.0") + '\n[phase_a]\nguidance = "optimal"\n'


@pytest.fixture(scope="module")
def site_dir(tmp_path_factory: pytest.TempPathFactory, montecarlo_exe: Path) -> tuple[Path, str]:
    """A stored site campaign (the CLI's directory) and what the CLI printed."""
    tmp = tmp_path_factory.mktemp("site")
    config = tmp / "giving-up.toml"
    config.write_text(giving_up_config())
    out = tmp / "campaign"
    proc = subprocess.run(
        [str(montecarlo_exe), "--config", str(config), "--runs", str(RUNS), "--seed", "1", "--error-scale", "2",
         "--out", str(out)],
        capture_output=True, text=True, timeout=600, check=True,
    )
    return out, proc.stdout


@pytest.fixture(scope="module")
def stored(site_dir: tuple[Path, str]) -> Any:
    return pylander.read_campaign(site_dir[0])


def beyond_or_given_up(df: pd.DataFrame) -> pd.Series:
    return df["site_given_up"].notna() | (df["miss_m"].abs() > 50.0)


def test_the_campaign_exercises_the_site_outputs(stored: Any) -> None:
    df = stored.to_pandas()
    assert df["site_given_up"].notna().any(), "some run gives the site up"
    assert df["recoast_s"].notna().any(), "some run coasts mid-course"
    assert (df["miss_m"].abs() > 50.0).any(), "some touchdown lands beyond 50 m"


def test_the_summary_counts_the_site_outcomes(stored: Any) -> None:
    site = stored.summary["site"]
    df = stored.to_pandas()
    assert site["within_50_m"] == int((df["miss_m"].abs() <= 50.0).sum())
    assert site["given_up"] == df["site_given_up"].dropna().value_counts().to_dict()
    touched = df["time_of_flight_s"].notna()
    powered = (df["time_of_flight_s"] - df["coast_s"])[touched]
    assert site["powered_descent_s"]["count"] == int(touched.sum())
    assert site["powered_descent_s"]["mean"] == pytest.approx(powered.mean(), rel=1e-12)


def test_the_cli_prints_the_miss_and_the_powered_descent(site_dir: tuple[Path, str], stored: Any) -> None:
    text = site_dir[1]
    site = stored.summary["site"]
    m, p = site["miss_m"], site["abs_miss_m"]
    assert "(with the landing site, t_f is the powered descent, from ignition to touchdown)" in text
    assert f"landing site 395 km downrange: miss {m['mean']:+.3f} +/- {m['std']:.3f} m" in text
    assert f"{site['within_50_m']} of {m['count']} touchdowns within 50 m" in text
    assert f"|miss|: p50 {p['p50']:.3f} m, p95 {p['p95']:.3f} m" in text
    given = sum(site["given_up"].values())
    assert f"{given} runs gave the site up (" in text
    t_f = next(line for line in text.splitlines() if line.startswith("t_f "))
    assert f"{site['powered_descent_s']['mean']:.4f}" in t_f, "Table 1's t_f is the powered descent"
    assert f"powered descent {site['powered_descent_s']['mean']:.2f} +/-" in text


def test_the_one_run_summary_says_the_miss_and_why_the_site_was_given_up(
    site_dir: tuple[Path, str], stored: Any, montecarlo_exe: Path, tmp_path: Path
) -> None:
    df = stored.to_pandas()
    row = df[df["site_given_up"].notna()].iloc[0]
    i = int(row["index"])
    proc = subprocess.run(
        [str(montecarlo_exe), "--from", str(site_dir[0]), "--run-index", str(i), "--out", str(tmp_path)],
        capture_output=True, text=True, timeout=600, check=True,
    )
    assert f"site 395 km downrange: miss {row['miss_m']:+.3f} m" in proc.stdout
    assert f"powered descent {row['time_of_flight_s'] - row['coast_s']:.2f} s" in proc.stdout
    assert f"site given up: {row['site_given_up']} at t = {row['site_given_up_s']:.2f} s" in proc.stdout
    assert f"{row['site_given_up_m']:+.1f} m)" in proc.stdout


def test_worst_runs_of_a_site_campaign_are_the_failures_then_the_largest_misses(stored: Any) -> None:
    df = stored.to_pandas().set_index("index")
    worst = plots.worst_runs(stored, 6)
    failed = [i for i in df.index if not df.loc[i, "success"] and df.loc[i, "failure"] != "site_unreachable"]
    assert worst[: len(failed)] == failed[: len(worst)]
    rest = worst[len(failed):]
    size = df.loc[rest, "miss_m"].abs().to_numpy()
    assert (np.diff(size) <= 0).all() and size[0] == df.loc[[i for i in df.index if i not in failed], "miss_m"].abs().max()


def test_the_timeline_of_a_stored_site_run_shows_its_miss_its_coast_and_the_site(stored: Any) -> None:
    df = stored.to_pandas()
    given = df[df["site_given_up"].notna()].iloc[0]
    title = plots.timeline(stored.rerun(int(given["index"])))._suptitle.get_text()
    at = f"at t = {given['site_given_up_s']:.1f} s, {given['site_given_up_m']:+.0f} m)"
    assert f"site given up ({given['site_given_up']} {at}" in title
    row = df.loc[df["recoast_s"].idxmax()]  # the longest mid-course coast
    assert row["recoast_s"] > 2.0
    run = stored.rerun(int(row["index"]))
    fig = plots.timeline(run, start=float(row["coast_s"]) - 1.0)
    title = fig._suptitle.get_text()
    assert f"miss {row['miss_m']:+.2f} m from the 395 km site" in title
    if isinstance(row["site_given_up"], str):
        assert f"site given up ({row['site_given_up']} at t = {row['site_given_up_s']:.1f} s" in title
    # The engine command follows the flight software through the mid-course coast: off from
    # the sample that cuts the engine until the coast's ignition, as the engine itself is.
    (cmd,) = [ln for ln in fig.axes[0].get_lines() if ln.get_label() == "engine command (guidance)"]
    t, on = np.asarray(cmd.get_xdata(), float), np.asarray(cmd.get_ydata(), float)
    log = run.fsw_log
    cut = float(log.loc[(log["kind"] == "phase_a") & (log["a_sample"] == "coast"), "t"].iloc[0])
    ignite = log[(log["kind"] == "coast") & (log["i_decision"] == "ignite") & (log["t"] >= cut)]
    again = float(ignite["i_time"].iloc[0])
    inside = (t >= cut) & (t < again)
    assert inside.any() and (on[inside] == 0.0).all(), "off through the coast"
    assert on[np.searchsorted(t, again)] == 1.0 and (on[t < cut] == 1.0).all()
    h = run.history
    mid = (h["t"] > cut + 0.5) & (h["t"] < again - 0.5)
    assert mid.any() and not h["main_engine"][mid].any(), "the engine is off there too"
    # The last panel: the distance to the site along track.
    dist = fig.axes[5]
    assert dist.get_ylabel() == "distance to the site (m)"
    (line,) = [ln for ln in dist.get_lines() if ln.get_label().startswith("true")]
    assert np.asarray(line.get_ydata(), float)[-1] == pytest.approx(row["miss_m"], abs=1.0)


def test_the_landing_histogram_spans_the_bulk_and_counts_the_rest(stored: Any) -> None:
    fig = plots.landing_dispersion(stored)
    ax = fig.axes[0]
    miss = stored.to_pandas()["miss_m"].dropna().to_numpy()
    q1, q3 = np.quantile(miss, [0.25, 0.75])
    lo, hi = ax.get_xlim()
    assert lo >= q1 - 4.5 * (q3 - q1) and hi <= q3 + 4.5 * (q3 - q1), "a few kilometre misses do not set the axis"
    outside = int(((miss < lo) | (miss > hi)).sum())
    assert outside > 0
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert f"touchdown (truth) ({outside} beyond the axis)" in labels
    # No tick labels overlap, at the report's size and narrower (the initial radius in km,
    # 1752.5, overlapped at 9 inches).
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    for width in (11.0, 9.0):
        fig = plots.landing_dispersion(stored, figsize=(width, 7.0))
        canvas = FigureCanvasAgg(fig)
        canvas.draw()
        renderer = canvas.get_renderer()
        for panel in fig.axes[1:]:
            lo, hi = panel.get_xlim()
            shown = [t for t, v in zip(panel.get_xticklabels(), panel.get_xticks()) if t.get_text() and lo <= v <= hi]
            boxes = [t.get_window_extent(renderer) for t in shown]
            for a, b in zip(boxes, boxes[1:]):
                assert a.x1 <= b.x0, (width, panel.get_xlabel(), [t.get_text() for t in shown])


@pytest.fixture(scope="module")
def site_report(site_dir: tuple[Path, str], tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("site-report")
    proc = subprocess.run(
        [sys.executable, "-m", "pylander", "report", "--from", str(site_dir[0]), "--out", str(out),
         "--histories", "1", "--timelines", "2", "--dpi", "40", "--no-robustness", "--no-capture-region"],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    assert "site 395 km: " in proc.stdout and "touchdowns within 50 m" in proc.stdout
    return out / "report.html"


def test_the_report_of_a_stored_campaign_links_its_files_and_flies_nothing_new(
    site_report: Path, site_dir: tuple[Path, str], stored: Any
) -> None:
    out = site_report.parent
    assert not (out / "summary.json").exists() and not (out / "runs.csv").exists()
    html = site_report.read_text(encoding="utf-8")
    rel = Path(os.path.relpath(site_dir[0], out)).as_posix()
    assert f'href="{rel}/summary.json"' in html and f'href="{rel}/runs.csv"' in html
    timelines = sorted(int(p.stem.split("_")[1]) for p in out.glob("timeline_*.png"))
    assert timelines == sorted(plots.worst_runs(stored, 2))
    assert "landing_dispersion.png" in html and "<figcaption>landing_dispersion.png" not in html


def test_report_from_takes_no_campaign_arguments(site_dir: tuple[Path, str], tmp_path: Path) -> None:
    from pylander.__main__ import main

    assert main(["report", "--from", str(site_dir[0]), "--runs", "5", "--out", str(tmp_path), "--quiet"]) == 2


def _fmt(v: float) -> str:
    return f"{v:.4g}"


def test_the_site_section_shows_the_miss_percentiles_and_the_given_up_runs(
    site_report: Path, stored: Any, browser: Chromium
) -> None:
    browser.load(site_report.as_uri())
    text = browser.evaluate("document.body.innerText")
    assert "Landing site" in text and "miss" in text
    tables = browser.evaluate(
        "Array.from(document.querySelectorAll('table')).map(t => Array.from(t.rows).map("
        "r => Array.from(r.cells).map(c => c.textContent.trim())))"
    )
    site = stored.summary["site"]
    p = site["abs_miss_m"]
    (percentiles,) = [t for t in tables if t[0][1:] == ["p50", "p95", "p99", "p99.7", "max"]][:1]
    row = next(r for r in percentiles if r[0] == "|miss| at touchdown")
    assert row[1:] == [_fmt(p[k]) for k in ("p50", "p95", "p99", "p99_7", "max")]
    (given,) = [t for t in tables if t[0][:4] == ["index", "success", "failure", "miss_m"]]
    df = stored.to_pandas()
    listed = df[beyond_or_given_up(df)]
    assert sorted(int(r[0]) for r in given[1:]) == sorted(int(i) for i in listed["index"])
    header = given[0]
    for r in given[1:]:
        i = int(r[0])
        want = df.loc[df["index"] == i].iloc[0]
        reason = want["site_given_up"]
        assert r[header.index("site_given_up")] == (reason if isinstance(reason, str) else "-")
        if isinstance(reason, str):
            assert r[header.index("site_given_up_s")] == _fmt(want["site_given_up_s"])
    within = f"{site['within_50_m']} of {int(df['miss_m'].notna().sum())} touchdowns within 50 m"
    assert within in text
    assert any(t[0][1:3] == ["soft", "runs"] for t in tables), "the propellant against the campaign without a site"
    assert browser.errors() == []


def test_the_report_summary_names_the_runs_beyond_50_m(site_report: Path, stored: Any) -> None:
    df = stored.to_pandas()
    beyond = int((df["miss_m"].abs() > 50.0).sum())
    assert f"{beyond} touchdowns beyond 50 m of the site" in site_report.read_text(encoding="utf-8")
