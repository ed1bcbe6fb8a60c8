"""The error model (model §11) from Python: its sections like every other, ``error_scale`` on
every entry point, the per-run draws as ``err_*`` columns, the measured altitude and v_r in the
history, and bad values refused by name."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import pylander

BUDGET = Path(__file__).resolve().parent.parent / "configs" / "error-budget.toml"
ERR_COLUMNS = [c for c in pylander.RUN_COLUMNS if c.startswith("err_")]


def test_the_three_sections_are_sections_like_the_others() -> None:
    cfg = pylander.Config()
    for name, cls in [
        ("navigation", pylander.NavigationSection),
        ("actuators", pylander.ActuatorsSection),
        ("mass_properties", pylander.MassPropertiesSection),
        ("thrust_estimation", pylander.ThrustEstimationSection),
    ]:
        section = getattr(cfg, name)
        assert isinstance(section, cls)
        assert all(v == 0 for v in section.to_dict().values()), name
    assert isinstance(cfg.delay_estimation, pylander.DelayEstimationSection)
    assert cfg.delay_estimation.to_dict() == {"enabled": False, "prior_weight": 1.0}
    budget = pylander.Config.from_toml(BUDGET)
    assert budget.navigation.altitude_bias == 0.02
    assert budget.actuators.ignition_delay == 0.03
    assert budget.mass_properties.inertia_bias_rel == 0.1
    assert budget.phase_b.knowledge.sigmas == 4.0
    assert budget.delay_estimation.enabled and budget.delay_estimation.prior_weight == 0.01
    assert budget.control.inertia_estimate_max == 1.3
    assert pylander.Config.from_dict(budget.to_dict()) == budget
    cfg.navigation.altitude_noise = 0.05
    assert cfg.to_dict()["navigation"]["altitude_noise"] == 0.05


@pytest.mark.parametrize(
    "section, field, value, bound",
    [
        ("navigation", "altitude_bias", -0.1, ">= 0"),
        ("navigation", "velocity_noise", float("nan"), "finite"),
        ("actuators", "ignition_delay", 0.2, "< phase_b.dt"),
        ("mass_properties", "inertia_bias_rel", -1.0, ">= 0"),
    ],
)
def test_bad_values_name_the_field(section: str, field: str, value: float, bound: str) -> None:
    cfg = pylander.Config()
    with pytest.raises(ValueError, match=rf"{section}\.{field}.*{bound}"):
        setattr(getattr(cfg, section), field, value)
    with pytest.raises(ValueError, match=rf"{section}\.{field}"):
        pylander.Config.from_dict({section: {field: value}})
    with pytest.raises(ValueError, match="no_such_error"):
        pylander.Config.from_dict({section: {"no_such_error": 1.0}})


def test_error_scale_scales_the_draws_and_keeps_the_starts() -> None:
    one = pylander.monte_carlo(BUDGET, runs=6, seed=2)
    two = pylander.monte_carlo(BUDGET, runs=6, seed=2, error_scale=2.0)
    ideal = pylander.monte_carlo(runs=6, seed=2)
    assert one.error_scale == 1.0 and two.error_scale == 2.0
    assert two.summary["error_scale"] == 2.0
    a, b, c = one.to_pandas(), two.to_pandas(), ideal.to_pandas()
    assert ERR_COLUMNS and set(ERR_COLUMNS) <= set(a.columns)
    np.testing.assert_array_equal(b["err_thrust_bias"], 2.0 * a["err_thrust_bias"])
    for col in ["r0", "v_r0", "v_t0", "psi0", "rate0"]:
        np.testing.assert_array_equal(a[col], c[col])
    assert (c[ERR_COLUMNS] == 0.0).all().all()
    assert (a["err_thrust_bias"] != 0.0).all()
    # A run re-flown alone is its campaign row, noise included.
    rerun = one.rerun(4, record=False)
    assert rerun.record == one.record(4)
    alone = pylander.simulate(BUDGET, seed=2, run_index=4, record=False, error_scale=2.0)
    assert alone.record == two.record(4)
    with pytest.raises(ValueError, match="error_scale"):
        pylander.monte_carlo(BUDGET, runs=2, error_scale=-1.0)
    with pytest.raises(ValueError, match="ignition_delay"):
        pylander.simulate(BUDGET, error_scale=10.0)


def test_the_history_has_the_measured_altitude_and_v_r() -> None:
    run = pylander.simulate(BUDGET, seed=1, run_index=0)
    h = run.history_frame()
    assert {"measured_altitude", "measured_v_r"} <= set(h.columns)
    err = (h["measured_altitude"] - h["altitude"]).to_numpy()[1:]
    assert np.all(np.isfinite(err)) and np.std(err) > 0.0
    # Near the ground the error is centimetres (bias 2 cm + 0.1%, noise likewise, well under
    # 0.3 m at 6 sigma), plus the lag of a row behind its measurement: at most a control cycle
    # (0.1 s) of descent, bounded here by 0.2 s at the row's own speed.
    low = (h["altitude"] < 10.0).to_numpy()[1:]
    v_r = h["v_r"].to_numpy()[1:]
    assert np.all(np.abs(err[low]) <= 0.2 * np.abs(v_r[low]) + 0.3)
