"""Landing at a chosen site from Python: the ``[target]`` section (None by default), its
validation, the site columns of a campaign and ``plots.landing_dispersion``."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np
import pytest

import pylander
from pylander import plots

matplotlib.use("Agg")

SITE_COLUMNS = [
    "site_downrange_km", "coast_s", "miss_m", "hover_miss_m", "fsw_miss_m", "err_downrange_bias", "recoast_s",
    "site_given_up", "hover_s", "raise_s", "site_given_up_s", "site_given_up_m",
]


def test_the_site_is_none_by_default_and_settable() -> None:
    cfg = pylander.Config()
    assert cfg.target.site_downrange_km is None
    cfg.target.site_downrange_km = 395.0
    assert cfg.target.site_downrange_km == 395.0
    cfg.target.site_downrange_km = None
    assert cfg.target.site_downrange_km is None
    assert cfg == pylander.Config()
    assert cfg.to_dict()["target"]["site_downrange_km"] is None


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("site_downrange_km", -1.0, "> 0"),
        ("site_downrange_km", 5000.0, "nominal start reaches"),
        ("coast_limit_s", 0.0, "[1, 1000]"),
        ("ignition_margin_km", 80.0, "[-50, 50]"),
        ("ignition_floor_m", 60.0, "phase_a.hover_altitude"),
    ],
)
def test_bad_target_values_raise_value_error_naming_the_field(field: str, value: float, message: str) -> None:
    cfg = pylander.Config()
    with pytest.raises(ValueError, match=f"target.{field}") as e:
        setattr(cfg.target, field, value)
    assert message in str(e.value)
    assert cfg == pylander.Config(), "an invalid value leaves the configuration unchanged"


def test_the_site_columns_are_appended_and_empty_without_a_site() -> None:
    c = pylander.monte_carlo(pylander.Config(), runs=4, seed=1)
    df = c.to_pandas()
    assert list(df.columns[-len(SITE_COLUMNS):]) == SITE_COLUMNS
    for key in SITE_COLUMNS:
        if key == "err_downrange_bias":
            assert (df[key] == 0.0).all(), key
        else:
            assert df[key].isna().all(), key
    assert "site" not in c.summary
    with pytest.raises(ValueError, match="no landing site"):
        plots.landing_dispersion(c)


@pytest.fixture(scope="module")
def pinpoint() -> pylander.Campaign:
    root = Path(__file__).resolve().parents[1]
    cfg = pylander.Config.from_toml(root / "configs" / "pinpoint.toml")
    return pylander.monte_carlo(cfg, runs=6, seed=1)


def test_a_site_campaign_records_the_miss(pinpoint: pylander.Campaign) -> None:
    df = pinpoint.to_pandas()
    assert (df["site_downrange_km"] == 395.0).all()
    assert df["success"].all()
    assert (df["coast_s"] > 20.0).all() and (df["coast_s"] < 100.0).all()
    # Phase (a) counts from ignition: the coast plus it is the time of the phase change.
    assert np.all(df["phase_a_duration_s"] > 300.0)
    # Ideal world: the flight software's miss is the truth's, within the last fix's lag.
    assert np.all(np.abs(df["fsw_miss_m"] - df["miss_m"]) < 1.0)
    site = pinpoint.summary["site"]
    assert site["site_downrange_km"] == 395.0
    assert site["abs_miss_m"]["max"] == pytest.approx(np.abs(df["miss_m"]).max())
    assert site["coast_s"]["count"] == 6


def test_landing_dispersion_renders(pinpoint: pylander.Campaign, tmp_path: Path) -> None:
    fig = plots.landing_dispersion(pinpoint)
    assert len(fig.axes) == 6
    fig.savefig(tmp_path / "landing.png", dpi=50)
    assert (tmp_path / "landing.png").stat().st_size > 5000


def test_the_mid_course_coast_under_the_error_budget(tmp_path: Path) -> None:
    """configs/pinpoint-errors.toml after the error budget: every run coasts again once it has
    measured its thrust (``recoast_s``), lands soft, and its history shows the second coast; a
    run that keeps its site has no ``site_given_up``. Phase (b) hovers (``hover_s``) where phase
    (a) leaves the vehicle beyond the capture radius, and every run lands within 10 m of the
    site as the flight software knows it."""
    root = Path(__file__).resolve().parents[1]
    toml = tmp_path / "budget-site.toml"
    toml.write_text((root / "configs" / "error-budget.toml").read_text()
                    + (root / "configs" / "pinpoint-errors.toml").read_text())
    cfg = pylander.Config.from_toml(toml)
    assert cfg.target.recoast.check_s == 10.0
    df = pylander.monte_carlo(cfg, runs=4, seed=1).to_pandas()
    assert df["success"].all()
    assert (df["recoast_s"] > 0.0).all() and (df["recoast_s"] < 25.0).all()
    assert df["site_given_up"].isna().all()
    assert (df["hover_s"] >= 0.0).all()
    far = np.abs(df["hover_miss_m"]) > cfg.target.hold.capture_radius_m
    assert (df.loc[far, "hover_s"] > 0.0).all()
    assert (np.abs(df["fsw_miss_m"]) < 10.0).all()
    run = pylander.simulate(cfg, seed=1, run_index=3)
    phases = run.history_frame()["phase"].to_numpy()
    changes = phases[np.r_[True, phases[1:] != phases[:-1]]]
    assert list(changes) == [2, 0, 2, 0, 1]
