"""The optimality gap (``optimality=True``, model §12), the optimal guidance law and its figures."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.figure import Figure

import pylander
from pylander import plots

matplotlib.use("Agg")


def test_minimum_time_of_the_nominal_start() -> None:
    opt = pylander.optimal_phase_a(samples=5)
    # Model §12: 360.11 s; the independent solver of tests/data/optimal_phase_a.json 360.11219 s.
    assert abs(opt["t_f"] - 360.112189) < 1e-4
    assert abs(opt["altitude"][-1] - 50.0) < 1e-5 and abs(opt["v_r"][-1]) < 1e-5
    assert opt["t"][0] == 0.0 and opt["t"][-1] == opt["t_f"]


def test_simulate_with_optimality_fills_the_record() -> None:
    off = pylander.simulate(run_index=3, record=False)
    assert off.record["phase_a_optimal_s"] is None and off.record["optimality_gap"] is None
    on = pylander.simulate(run_index=3, record=False, optimality=True)
    r = on.record
    assert r["optimality_gap"] == r["phase_change"]["time"] / r["phase_a_optimal_s"] - 1.0
    assert 0.01 < r["optimality_gap"] < 0.02  # the paper's law: 1.3% to 1.7% (model §12)
    assert r["guidance_fallbacks"] == 0


def test_campaign_gap_columns_and_summary() -> None:
    off = pylander.monte_carlo(runs=4, seed=1)
    df = off.to_pandas()
    assert df["phase_a_optimal_s"].isna().all() and df["optimality_gap"].isna().all()
    assert off.summary["optimality_gap"] is None
    on = pylander.monte_carlo(runs=4, seed=1, optimality=True)
    stats = on.summary["optimality_gap"]
    assert stats["count"] == 4 and 0.01 < stats["min"] <= stats["max"] < 0.02
    d = on.to_pandas()
    np.testing.assert_allclose(d["optimality_gap"], d["phase_a_duration_s"] / d["phase_a_optimal_s"] - 1.0,
                               rtol=0, atol=1e-15)
    at = pylander.RUN_COLUMNS.index("phase_a_optimal_s")
    assert pylander.RUN_COLUMNS[at:at + 3] == ["phase_a_optimal_s", "optimality_gap", "guidance_fallbacks"]
    assert pylander.RUN_COLUMNS[at - 1] == "err_accelerometer_bias_rel"  # right after the err_* columns


def test_optimal_law_from_python(tmp_path: Path) -> None:
    cfg = pylander.Config()
    cfg.phase_a.guidance = "optimal"
    cfg.phase_a.optimal.steps = 32
    run = pylander.simulate(cfg, run_index=7, optimality=True)
    assert run.success and run.record["guidance_fallbacks"] == 0
    assert abs(run.record["optimality_gap"]) < 0.002
    fig = plots.optimal_vs_flown(run)
    assert isinstance(fig, Figure)
    fig.savefig(tmp_path / "opt.png", dpi=50)
    assert (tmp_path / "opt.png").stat().st_size > 5000
    campaign = pylander.monte_carlo(runs=4, seed=1, optimality=True)
    fig = plots.gap_vs_attitude_error(campaign)
    fig.savefig(tmp_path / "gap.png", dpi=50)
    assert (tmp_path / "gap.png").stat().st_size > 5000


def test_bad_optimal_settings_name_the_field() -> None:
    cfg = pylander.Config()
    try:
        cfg.phase_a.optimal.max_iterations = 0
    except ValueError as e:
        assert "optimal.max_iterations" in str(e)
    else:
        raise AssertionError("no error")
    try:
        pylander.optimal_phase_a(samples=1)
    except ValueError as e:
        assert "samples" in str(e)
    else:
        raise AssertionError("no error")
    assert not math.isnan(pylander.optimal_phase_a(samples=2)["t_f"])
