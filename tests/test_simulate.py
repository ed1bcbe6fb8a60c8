"""pylander.simulate and Run: campaign runs re-flown alone, explicit starts, histories."""

from __future__ import annotations

import math
import threading
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import pylander

from common import CLI_SEED, same

TOUCHDOWN_KEYS = {
    "v_r", "v_t_rel", "tilt_deg", "rate_deg_s", "time_of_flight_s", "propellant_kg",
    "touched_down", "success", "failure", "failure_detail", "pads",
}


def test_run_i_equals_row_i_of_the_campaign(campaign: pylander.Campaign) -> None:
    runs = campaign.runs
    for i in (0, 7, 19):
        run = pylander.simulate(seed=CLI_SEED, run_index=i, record=False)
        assert run.index == i and run.seed == CLI_SEED
        td = run.touchdown
        for key in ("v_r", "v_t_rel", "tilt_deg", "rate_deg_s", "time_of_flight_s"):
            assert same(td[key], float(runs[key][i])), key
        assert run.success == bool(runs["success"][i])
        for key, col in [("r", "r0"), ("xi", "xi0"), ("v_r", "v_r0"), ("v_t", "v_t0"), ("psi", "psi0"), ("psi_dot", "rate0")]:
            assert run.initial[key] == runs[col][i]
        assert same(run.record, campaign.record(i))
        assert same(td, campaign.touchdown(i))
        assert run.initial == campaign.initial(i)
        assert run.initial == pylander.dispersed_initial(seed=CLI_SEED, run_index=i)


def test_initial_reproduces_the_run(reruns: list[pylander.Run]) -> None:
    for run in reruns:
        again = pylander.simulate(initial=run.initial, run_index=run.index)
        assert again.seed is None
        assert same(again.record, run.record)
        assert same(again.touchdown, run.touchdown)
        h1, h2 = run.history, again.history
        assert h1 is not None and h2 is not None
        for col in pylander.HISTORY_COLUMNS:
            np.testing.assert_array_equal(h1[col], h2[col])


def test_touchdown_initial_and_record(reruns: list[pylander.Run]) -> None:
    run = reruns[0]
    td = run.touchdown
    assert set(td) == TOUCHDOWN_KEYS
    assert len(td["pads"]) == 4 and all(set(p) == {"v_r", "v_t_rel"} for p in td["pads"])
    assert td["touched_down"] is True
    assert td["success"] == run.success
    assert (td["failure"] is None) == run.success == (run.failure is None)
    assert set(run.initial) == {"r", "xi", "v_r", "v_t", "psi", "psi_dot"}
    rec = run.record
    assert rec["index"] == run.index and rec["touchdown"]["time_of_flight_s"] == td["time_of_flight_s"]
    assert rec["initial"] == run.initial
    pc = run.phase_change
    assert pc is not None and set(pc) >= {"time", "altitude", "v_r", "v_t_rel", "tilt_deg"}
    assert 40 < pc["altitude"] < 60
    assert "Run(index=0" in repr(run)
    assert run.config == pylander.Config()


def test_history_columns_and_frame(reruns: list[pylander.Run]) -> None:
    run = reruns[1]
    h = run.history
    assert h is not None
    assert list(h) == pylander.HISTORY_COLUMNS
    assert pylander.HISTORY_COLUMNS == [
        "t", "phase", "altitude", "v_r", "v_t_rel", "psi", "psi_c", "rate", "torque", "main_engine",
        "jet_mode", "mass", "xi", "measured_altitude", "measured_v_r", "site_downrange", "site_given_up",
    ]
    assert np.isnan(h["site_downrange"]).all(), "no site: the column is NaN"
    assert (h["site_given_up"] == 0).all() and h["site_given_up"].dtype == np.int64
    n = len(h["t"])
    assert n > 1000 and all(v.shape == (n,) for v in h.values())
    assert h["t"].dtype == np.float64 and h["phase"].dtype == np.int64
    assert h["main_engine"].dtype == np.bool_ and h["jet_mode"].dtype == np.int64
    assert np.all(np.diff(h["t"]) >= 0)
    assert set(np.unique(h["phase"])) == {0, 1}
    assert h["altitude"][-1] == pytest.approx(run.config.vehicle.cm_height, abs=1e-3)
    assert h["t"][-1] == pytest.approx(run.touchdown["time_of_flight_s"])
    df = run.history_frame()
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == pylander.HISTORY_COLUMNS and len(df) == n


def test_record_false_has_no_history() -> None:
    run = pylander.simulate(seed=2, run_index=1, record=False)
    assert run.history is None
    with pytest.raises(ValueError, match="record"):
        run.history_frame()
    assert same(run.record, pylander.simulate(seed=2, run_index=1).record)


def test_dispersion_scale_and_config_forms(tmp_path: Path) -> None:
    nominal = pylander.simulate(dispersion_scale=0.0, record=False)
    cfg = pylander.Config()
    assert nominal.initial["r"] == cfg.moon.radius + cfg.orbit.periselenium_altitude
    assert nominal.initial["psi"] == pytest.approx(-math.pi / 2)
    assert nominal.initial["v_t"] == pytest.approx(cfg.periselenium_speed())
    assert nominal.success
    # a partial initial state takes the rest from the nominal start
    tilted = pylander.simulate(initial={"psi": -1.4}, record=False)
    assert tilted.initial == dict(nominal.initial, psi=-1.4)
    # config as Config, dict, or TOML path
    path = tmp_path / "c.toml"
    path.write_text("[vehicle]\nthrust = 5000.0\n")
    runs = [
        pylander.simulate(pylander.Config.from_dict({"vehicle": {"thrust": 5000.0}}), record=False),
        pylander.simulate({"vehicle": {"thrust": 5000.0}}, record=False),
        pylander.simulate(path, record=False),
        pylander.simulate(str(path), record=False),
    ]
    assert all(same(r.record, runs[0].record) for r in runs)
    assert runs[0].config.vehicle.thrust == 5000.0
    assert not same(runs[0].record, pylander.simulate(record=False).record)


def test_errors_name_the_argument() -> None:
    with pytest.raises(ValueError, match="`seed`"):
        pylander.simulate(seed=-1)
    with pytest.raises(ValueError, match="`run_index`"):
        pylander.simulate(run_index=2**64)
    with pytest.raises(TypeError, match="`run_index`"):
        pylander.simulate(run_index="3")  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="`seed`"):
        pylander.simulate(seed=1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="dispersion_scale"):
        pylander.simulate(dispersion_scale=-1.0)
    with pytest.raises(ValueError, match="dispersion_scale"):
        pylander.dispersed_initial(dispersion_scale=math.nan)
    with pytest.raises(ValueError, match=r"initial\.foo"):
        pylander.simulate(initial={"foo": 1.0})
    with pytest.raises(ValueError, match=r"initial\.r"):
        pylander.simulate(initial={"r": 1.0})
    with pytest.raises(ValueError, match=r"initial\.v_r"):
        pylander.simulate(initial={"v_r": math.nan})
    with pytest.raises(TypeError, match=r"initial\.psi"):
        pylander.simulate(initial={"psi": "up"})
    with pytest.raises(TypeError):
        pylander.simulate(initial=[1.0, 2.0])  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"vehicle\.mass"):
        pylander.simulate({"vehicle": {"mass": -1.0}})
    with pytest.raises(TypeError, match="config"):
        pylander.simulate(42)  # type: ignore[arg-type]
    with pytest.raises(OSError):
        pylander.simulate("/nonexistent/config.toml")


def test_the_gil_is_released_while_flying() -> None:
    """Another Python thread keeps running while a campaign flies."""
    ticks = 0
    stop = threading.Event()

    def spin() -> None:
        nonlocal ticks
        while not stop.is_set():
            ticks += 1
            time.sleep(0.001)

    t = threading.Thread(target=spin)
    t.start()
    try:
        started = time.perf_counter()
        pylander.monte_carlo(runs=300, seed=5, threads=1)
        elapsed = time.perf_counter() - started
    finally:
        stop.set()
        t.join()
    assert elapsed > 0.1
    assert ticks > 20, (ticks, elapsed)
