"""pylander.touchdown_outcome: does the lander stay up after its first pad contact on a slope
(docs/terrain.md, docs/model.md §14)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

import pylander

ROOT = Path(__file__).resolve().parents[1]


def test_the_paper_vehicle_aligned_with_a_slope_tips_above_the_critical_speed() -> None:
    """The contact critical speed of the paper's vehicle aligned with a 10 deg slope is 1.59 m/s
    (docs/terrain.md): at 1.4 m/s it stays up, resting on both pads at the slope; at 1.8 m/s it
    tips. The energy method's margin is (u / 1.57)^2."""
    cfg = pylander.Config()
    slow = pylander.touchdown_outcome(cfg, slope_deg=10.0, v_tangential=1.4, v_normal=0.0, tilt_deg=10.0)
    assert set(slow) == {"tipped", "resting_tilt_deg", "tip_margin"}
    assert slow["tipped"] is False
    assert slow["resting_tilt_deg"] == pytest.approx(10.0, abs=0.1)
    assert slow["tip_margin"] == pytest.approx((1.4 / 1.5717) ** 2, rel=1e-3)
    fast = pylander.touchdown_outcome(cfg, slope_deg=10.0, v_tangential=1.8, v_normal=0.0, tilt_deg=10.0)
    assert fast["tipped"] is True
    assert fast["tip_margin"] > 1.0


def test_upright_at_30_deg_the_paper_vehicle_tips_at_rest() -> None:
    """Upright on a 30 deg slope the uphill pad touches first; the fall onto the downhill pad,
    which catches, is enough to tip it, where the energy method (no speed) gives a margin of 0.
    On 20 deg it stays up, resting at the slope."""
    out = pylander.touchdown_outcome(slope_deg=30.0, v_tangential=0.0, v_normal=0.0, tilt_deg=0.0)
    assert out["tipped"] is True and out["tip_margin"] == 0.0
    rest = pylander.touchdown_outcome(slope_deg=20.0, v_tangential=0.0, v_normal=0.0, tilt_deg=0.0)
    assert rest["tipped"] is False
    assert rest["resting_tilt_deg"] == pytest.approx(20.0, abs=0.1)


def test_a_pad_that_does_not_catch_slides_and_stays_up() -> None:
    """Flat, 3 m/s, friction 0.6 at both pads: no catch, no tip (the energy method, were the pad
    to catch, says it would tip)."""
    out = pylander.touchdown_outcome(slope_deg=0.0, v_tangential=3.0, v_normal=0.0, pad_catches=False)
    assert out["tipped"] is False
    assert out["resting_tilt_deg"] == pytest.approx(0.0, abs=0.1)
    assert out["tip_margin"] > 1.0


def test_the_tall_lander_odysseus_like_tips_from_half_a_metre_per_second() -> None:
    """configs/tall-lander.toml (Nova-C class) upright on a 12 deg slope, 2.85 m/s down, its foot
    caught: tips at 0.5 m/s along the terrain, where the energy method's margin is below 1."""
    cfg = pylander.Config.from_toml(ROOT / "configs" / "tall-lander.toml")
    out = pylander.touchdown_outcome(cfg, slope_deg=12.0, v_tangential=0.5, v_normal=2.85, tilt_deg=0.0)
    assert out["tipped"] is True
    assert out["tip_margin"] < 1.0
    steep = pylander.touchdown_outcome(cfg, slope_deg=45.0, v_tangential=0.0, v_normal=0.0, tilt_deg=45.0)
    assert steep["tipped"] is True and math.isinf(steep["tip_margin"])


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"slope_deg": 60.0}, "slope_deg"),
        ({"slope_deg": math.nan}, "slope_deg"),
        ({"v_tangential": math.inf}, "v_tangential"),
        ({"v_normal": -1.0}, "v_normal"),
        ({"tilt_deg": 75.0}, "tilt_deg"),
        ({"rate_deg_s": 1000.0}, "rate_deg_s"),
    ],
)
def test_an_input_out_of_its_bound_raises_value_error_naming_it(kwargs: dict[str, float], field: str) -> None:
    args = {"slope_deg": 5.0, "v_tangential": 1.0, "v_normal": 0.0, **kwargs}
    with pytest.raises(ValueError, match=f"`{field}`"):
        pylander.touchdown_outcome(**args)
