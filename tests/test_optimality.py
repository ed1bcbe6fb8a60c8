"""The optimality gap (``optimality=True``, model §12), the optimal guidance law and its figures."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib
import numpy as np
import pytest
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


def _site_cases() -> list[dict]:
    return json.loads((Path(__file__).parent / "data" / "optimal_site.json").read_text())["cases"]


def test_optimal_phase_a_to_a_site_matches_the_shared_vectors() -> None:
    """tests/data/optimal_site.json (model §13; an independent DOP853 shooting): the minimum time
    to a site 2 km and 5 km beyond the free-range end, from the nominal start and a dispersed one.
    The vectors' site is the hover point's inertial angle at t_f; on the turning Moon that is the
    site ``(site_xi_f - omega_M site_t_f) R_M`` downrange at t = 0. With the site ignored the
    free-range minimum time is 0.30 s and 1.23 s shorter: far outside the tolerance."""
    cfg = pylander.Config()
    radius, omega = cfg.moon.radius, cfg.moon.rotation_rate
    for case in _site_cases():
        i = case["initial"]
        start = {"r": i["r"], "v_r": i["v_r"], "v_t": i["v_t"], "xi": 0.0, "psi": -math.pi / 2, "psi_dot": 0.0}
        km = (case["site_xi_f"] - omega * case["site_t_f"]) * radius / 1e3
        opt = pylander.optimal_phase_a(cfg, initial=start, samples=3, site_downrange_km=km)
        # 64 RK4 steps: t_f within 1 us of the vectors' (gnc-core's own test of the same solve).
        assert abs(opt["t_f"] - case["site_t_f"]) < 1e-6, (opt["t_f"], case["site_t_f"])
        assert abs(opt["miss_m"]) < 1e-3 and opt["site_downrange_km"] == km
        free = pylander.optimal_phase_a(cfg, initial=start, samples=3)
        assert abs(free["t_f"] - case["free_t_f"]) < 1e-5 and free["site_downrange_km"] is None
        assert case["site_t_f"] - free["t_f"] > 0.25, "the site costs time: ignoring it is seen"


def test_optimal_phase_a_takes_the_configurations_site_and_checks_the_start() -> None:
    cfg = pylander.Config.from_toml(str(Path(__file__).parents[1] / "configs" / "pinpoint.toml"))
    with_site = pylander.optimal_phase_a(cfg, samples=3)
    assert with_site["site_downrange_km"] == cfg.target.site_downrange_km
    assert abs(with_site["miss_m"]) < 1e-3
    free = pylander.optimal_phase_a(samples=3)
    assert with_site["t_f"] > free["t_f"] + 1.0  # 395 km is ~70 km beyond the free-range end
    # A site the nominal start cannot reach but a higher, faster start can: refused for the
    # nominal start (naming its window), solved for the other.
    with pytest.raises(ValueError, match=r"site_downrange_km.*the sites this start reaches"):
        pylander.optimal_phase_a(samples=3, site_downrange_km=700.0)
    far = pylander.optimal_phase_a(
        samples=3, site_downrange_km=316.0,
        initial={"r": 1752400.0, "xi": 0.0, "v_r": 0.0, "v_t": 1660.0, "psi": -math.pi / 2, "psi_dot": 0.0},
    )
    assert abs(far["miss_m"]) < 1e-3
    with pytest.raises(ValueError, match="site_downrange_km"):
        pylander.optimal_phase_a(samples=3, site_downrange_km=float("nan"))
