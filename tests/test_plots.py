"""pylander.plots render from a real campaign (Agg), and ``python -m pylander report`` writes its files."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from matplotlib.figure import Figure

import pylander
from pylander import plots

matplotlib.use("Agg")


def save(fig: Figure, path: Path) -> None:
    assert isinstance(fig, Figure)
    fig.savefig(path, dpi=50)
    assert path.stat().st_size > 5000
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_time_history_figures(reruns: list[pylander.Run], tmp_path: Path) -> None:
    save(plots.phase_a(reruns), tmp_path / "a.png")
    save(plots.phase_b(reruns), tmp_path / "b.png")
    save(plots.torque(reruns[0]), tmp_path / "torque.png")
    save(plots.last_seconds(reruns, seconds=3), tmp_path / "last.png")
    save(plots.phase_a(reruns[0]), tmp_path / "single.png")  # one Run is accepted too
    fig = plots.phase_a(reruns)
    assert len(fig.axes) == 4
    assert len(fig.axes[3].lines) == 2 * len(reruns)  # psi and psi_c per run
    last = plots.last_seconds(reruns, seconds=2)
    x = last.axes[0].lines[0].get_xdata()
    assert np.min(x) >= -2.0 - 1e-9 and np.max(x) == pytest.approx(0.0)


def test_touchdown_dispersion(campaign: pylander.Campaign, tmp_path: Path) -> None:
    fig = plots.touchdown_dispersion(campaign)
    save(fig, tmp_path / "td.png")
    ax = fig.axes[0]
    (rect,) = ax.patches
    env = campaign.config.envelope
    assert rect.get_x() == -env.v_t_rel_max and rect.get_width() == 2 * env.v_t_rel_max
    assert rect.get_y() == env.v_r_min and rect.get_height() == env.v_r_max - env.v_r_min


def test_failures_are_marked(tmp_path: Path) -> None:
    # A tight envelope makes most touchdowns "not soft".
    cfg = pylander.Config.from_dict({"envelope": {"v_r_min": -0.6}})
    c = pylander.monte_carlo(cfg, runs=10, seed=1)
    assert c.summary["soft_touchdowns"] < 10
    fig = plots.touchdown_dispersion(c)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert any(lbl.startswith("not soft") for lbl in labels)
    save(fig, tmp_path / "fail.png")


def test_plot_errors(reruns: list[pylander.Run]) -> None:
    no_history = pylander.simulate(record=False)
    with pytest.raises(ValueError, match="record=False"):
        plots.phase_a([no_history])
    with pytest.raises(ValueError, match="runs"):
        plots.phase_b([])
    with pytest.raises(ValueError, match="seconds"):
        plots.last_seconds(reruns, seconds=0)


def test_report_cli(tmp_path: Path) -> None:
    out = tmp_path / "report"
    proc = subprocess.run(
        [sys.executable, "-m", "pylander", "report", "--runs", "8", "--seed", "2", "--out", str(out),
         "--histories", "2", "--dpi", "40"],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stderr
    assert "8 runs, seed 2" in proc.stdout
    names = {p.name for p in out.iterdir()}
    assert {"summary.json", "runs.csv", "fig2_phase_a.png", "fig3_phase_b.png", "fig4_torque.png",
            "fig5_last_seconds.png", "touchdown_dispersion.png"} <= names
    summary = json.loads((out / "summary.json").read_text())
    expected = pylander.monte_carlo(runs=8, seed=2).summary
    timing = {"wall_time_s", "runs_per_s"}
    assert {k: v for k, v in summary.items() if k not in timing} == {
        k: v for k, v in expected.items() if k not in timing
    }
    bad = subprocess.run([sys.executable, "-m", "pylander", "report", "--runs", "0", "--out", str(out)],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "--runs" in bad.stderr
    bad = subprocess.run([sys.executable, "-m", "pylander", "report", "--config", str(tmp_path / "no.toml"),
                          "--out", str(out)], capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "no.toml" in bad.stderr


def report(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "pylander", "report", "--runs", "2", "--histories", "1",
                           "--dpi", "20", "--quiet", *args], capture_output=True, text=True, timeout=300)


def test_report_output_errors_exit_1_naming_the_path(tmp_path: Path) -> None:
    """As the Rust CLI: an output that cannot be written is exit code 1 (not 2, bad arguments),
    with one message naming the path and the OS error."""
    regular = tmp_path / "file"
    regular.write_text("")
    out = regular / "sub"  # a directory under a regular file cannot be created
    proc = report("--out", str(out))
    assert proc.returncode == 1, proc.stderr
    assert f"cannot write {out}" in proc.stderr and "Not a directory" in proc.stderr, proc.stderr
    assert "Traceback" not in proc.stderr

    # Each file the report writes: a directory in its place makes the write fail.
    for name in ["summary.json", "runs.csv", "touchdown_dispersion.png"]:
        out = tmp_path / f"blocked-{name}"
        (out / name).mkdir(parents=True)
        proc = report("--out", str(out))
        assert proc.returncode == 1, (name, proc.stderr)
        assert f"cannot write {out / name}" in proc.stderr, proc.stderr
        assert "directory" in proc.stderr.lower() and "Traceback" not in proc.stderr, proc.stderr


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full on this system")
def test_report_to_a_full_device_exits_1(tmp_path: Path) -> None:
    out = tmp_path / "full"
    out.mkdir()
    (out / "summary.json").symlink_to("/dev/full")
    proc = report("--out", str(out))
    assert proc.returncode == 1, proc.stderr
    assert f"cannot write {out / 'summary.json'}" in proc.stderr and "No space left" in proc.stderr, proc.stderr


def test_report_bad_arguments_still_exit_2(tmp_path: Path) -> None:
    out = tmp_path / "out"
    for args, named in [(["--runs", "0"], "--runs"), (["--runs", str(10**12)], "runs"),
                        (["--threads", "-1"], "threads"), (["--config", str(tmp_path / "no.toml")], "no.toml")]:
        proc = subprocess.run([sys.executable, "-m", "pylander", "report", "--quiet", "--out", str(out), *args],
                              capture_output=True, text=True, timeout=60)
        assert proc.returncode == 2 and named in proc.stderr, (args, proc.stderr)
    assert not out.exists()
