"""pylander.analysis: fly_batch, rank sensitivity (PRCC), Sobol indices by SALib, robustness
curves, the capture region, and the report page that shows them."""

from __future__ import annotations

import math
import subprocess
import sys
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import pylander
from common import require
from pylander import analysis, plots

# ---------------------------------------------------------------------------------------------
# fly_batch


def test_fly_batch_is_the_campaign_of_the_same_starts(campaign: pylander.Campaign) -> None:
    df = campaign.to_pandas()
    from_frame = pylander.fly_batch(campaign.config, df, threads=2)  # other runs.csv columns ignored
    pd.testing.assert_frame_equal(from_frame, df)
    arr = df[pylander.INITIAL_COLUMNS].to_numpy()
    pd.testing.assert_frame_equal(pylander.fly_batch(campaign.config, arr[:5], threads=1), df.iloc[:5])


def test_fly_batch_partial_columns_take_the_nominal_start() -> None:
    cfg = pylander.Config()
    nominal = pylander.simulate(cfg, seed=1, run_index=0, dispersion_scale=0.0, record=False)
    runs = pylander.fly_batch(cfg, {"r0": [nominal.initial["r"], cfg.moon.radius]})
    assert list(runs["index"]) == [0, 1]
    assert runs["success"][0] and runs["v_r"][0] == nominal.touchdown["v_r"]
    assert runs["failure"][1] == "invalid_initial"  # below the hover altitude: recorded, not raised


@pytest.mark.parametrize(
    ("states", "match"),
    [
        (np.array([[1.7e6, 0, math.nan, 1.7e3, 0, 0]]), r"initial_states\[0, v_r0\].*finite"),
        (np.zeros((2, 5)), r"initial_states.*5 columns"),
        (np.zeros(6), r"initial_states.*2-D"),
        (np.zeros((0, 6)), r"initial_states.*0 rows.*MAX_IN_MEMORY_RUNS"),
        (np.broadcast_to(np.zeros(6), (pylander._pylander.MAX_IN_MEMORY_RUNS + 1, 6)), r"10000001 rows.*MAX_IN_MEMORY_RUNS"),
        ({"v_r_0": [0.0]}, r"unknown column `v_r_0`"),
        ({"v_r": [0.0]}, r"no initial-state column"),  # touchdown v_r: a runs.csv column, ignored
        ({"success": [True]}, r"no initial-state column"),
        ({"r0": [1.75e6, 1.75e6], "v_r0": [0.0]}, r"`v_r0` has 1 rows"),
    ],
)
def test_fly_batch_rejects_bad_input_naming_it(states: object, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        pylander.fly_batch(None, states)


# ---------------------------------------------------------------------------------------------
# Rank sensitivity


def test_prcc_recovers_a_planted_dependency() -> None:
    rng = np.random.default_rng(7)
    n = 2000
    x = rng.normal(size=(n, 3))
    # y depends on x1 (weakly), x2 (strongly) and not at all on x3: the Spearman correlation of x1
    # is diluted by x2's share of the variance, the PRCC (x2 and x3 held fixed) is not.
    y = 0.3 * x[:, 0] + 3.0 * x[:, 1] + 0.1 * rng.normal(size=n)
    df = pd.DataFrame({"a": x[:, 0], "b": x[:, 1], "c": x[:, 2]})
    s = analysis.sensitivity(df, inputs=["a", "b", "c"], outputs={"y": y}).set_index("input")
    # The linear partial correlation of x1 is 0.3 / sqrt(0.3^2 + 0.1^2) = 0.949; on ranks it is
    # attenuated (the rank of y is not linear in the rank of x2, and the regression on ranks
    # leaves that curvature in the residual): 0.87 with this seed, so 0.8 is a bound with margin
    # that a broken regression-out (PRCC = Spearman = 0.1) cannot pass.
    assert s.loc["a", "prcc"] > 0.8 and s.loc["b", "prcc"] > 0.99
    assert s.loc["a", "spearman"] < 0.2  # diluted: 0.3 / sqrt(0.3^2 + 3^2) = 0.1
    assert s.loc["c", "prcc_lo"] < 0.0 < s.loc["c", "prcc_hi"]  # no dependency: 0 is inside
    for name in "abc":
        assert s.loc[name, "prcc_lo"] < s.loc[name, "prcc"] < s.loc[name, "prcc_hi"]
        assert s.loc[name, "spearman_lo"] < s.loc[name, "spearman"] < s.loc[name, "spearman_hi"]
    # Fisher z near 0: half-width 1.96 / sqrt(n - 2 - k).
    half = (s.loc["c", "prcc_hi"] - s.loc["c", "prcc_lo"]) / 2
    assert half == pytest.approx(1.959964 / math.sqrt(n - 5), rel=0.01)
    # A negative dependency is negative.
    s2 = analysis.sensitivity(df, inputs=["a", "b", "c"], outputs={"y": -np.exp(x[:, 2])}).set_index("input")
    assert s2.loc["c", "prcc"] < -0.99 and abs(s2.loc["a", "prcc"]) < 0.1


def test_sensitivity_takes_every_err_column_and_drops_constant_inputs(campaign: pylander.Campaign) -> None:
    df = campaign.to_pandas()
    rng = np.random.default_rng(1)
    df["err_altitude_bias"] = rng.normal(size=len(df))
    df["err_zero_sigma"] = 0.0
    s = analysis.sensitivity(df)
    assert set(s["input"]) == {"r0", "v_r0", "v_t0", "psi0", "rate0", "err_altitude_bias"}
    assert set(s["output"]) == set(analysis.OUTPUTS)
    assert list(s.columns[:2]) == ["input", "output"]
    for c in ("spearman", "spearman_lo", "spearman_hi", "prcc", "prcc_lo", "prcc_hi"):
        assert c in s.columns
    # Every run landed soft: success does not vary and has no coefficient.
    assert s[s["output"] == "success"]["prcc"].isna().all()


@pytest.fixture(scope="module")
def paper_campaign() -> pylander.Campaign:
    return pylander.monte_carlo(runs=300, seed=1)


def test_r0_and_the_velocity_error_drive_phase_a_duration(paper_campaign: pylander.Campaign) -> None:
    s = analysis.sensitivity(paper_campaign)
    d = s[s["output"] == "phase_a_duration_s"].set_index("input")
    order = d["prcc"].abs().sort_values(ascending=False).index.tolist()
    # The transverse velocity error first (0.98 over these 300 runs), then r0 (0.65) and the
    # radial component (0.45); the attitude and rate at the start do not matter (|PRCC| < 0.06).
    assert order[0] == "v_t0" and set(order[:3]) == {"r0", "v_r0", "v_t0"}, d
    assert (d.loc[["r0", "v_r0", "v_t0"], "prcc_lo"] > 0).all(), d  # all three significant
    # Separated at 95%: the weakest of the three is above the strongest attitude input.
    hi_weak = max(max(abs(d.loc[i, "prcc_lo"]), abs(d.loc[i, "prcc_hi"])) for i in ("psi0", "rate0"))
    assert d.loc[["r0", "v_r0", "v_t0"], "prcc_lo"].min() > hi_weak, d
    # Without regressing out v_t0, r0's Spearman correlation hides in the noise: the PRCC matters.
    assert d.loc["r0", "spearman_lo"] < 0 < d.loc["r0", "spearman_hi"], d


def test_tornado_figure(paper_campaign: pylander.Campaign, tmp_path: Path) -> None:
    s = analysis.sensitivity(paper_campaign)
    fig = plots.tornado(s)
    visible = [ax for ax in fig.axes if ax.get_visible()]
    assert len(visible) == 7  # success has no coefficients at 300/300 soft
    for ax in visible:
        assert ax.get_xlabel() and ax.get_title()
        assert len(ax.patches) == 5
    fig.savefig(tmp_path / "t.png", dpi=40)
    with pytest.raises(ValueError, match="metric"):
        plots.tornado(s, metric="pearson")


# ---------------------------------------------------------------------------------------------
# Sobol indices


def ishigami(x: np.ndarray, a: float = 7.0, b: float = 0.1) -> np.ndarray:
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


def ishigami_indices(a: float = 7.0, b: float = 0.1) -> dict[str, tuple[float, float]]:
    pi = math.pi
    v1 = 0.5 * (1 + b * pi**4 / 5) ** 2
    v2 = a**2 / 8
    v13 = b**2 * pi**8 * (1 / 18 - 1 / 50)
    v = v1 + v2 + v13
    return {"x1": (v1 / v, (v1 + v13) / v), "x2": (v2 / v, v2 / v), "x3": (0.0, v13 / v)}


def test_sobol_reproduces_the_ishigami_indices() -> None:
    require("SALib", "analysis")
    box = (-math.pi, math.pi)
    # 99% intervals: six simultaneous checks, so at least 94% joint coverage (Bonferroni); the
    # design and the bootstrap are seeded, so the outcome is fixed.
    res = analysis.sobol_model(ishigami, {"x1": box, "x2": box, "x3": box}, n=4096, seed=3, confidence=0.99)
    assert set(res["evaluations"]) == {4096 * 5} and set(res["failed"]) == {0}
    exact = ishigami_indices()
    for _, row in res.iterrows():
        s1, st = exact[row["input"]]
        assert row["S1_lo"] <= s1 <= row["S1_hi"], row
        assert row["ST_lo"] <= st <= row["ST_hi"], row
        # Narrow enough to mean something: the test fails if the estimator degenerates.
        assert row["S1_hi"] - row["S1_lo"] < 0.15 and row["ST_hi"] - row["ST_lo"] < 0.15, row


def test_sobol_argument_errors() -> None:
    require("SALib", "analysis")
    with pytest.raises(ValueError, match="power of 2"):
        analysis.sobol_model(ishigami, {"x1": (0, 1)}, n=100)
    with pytest.raises(ValueError, match=r"inputs\['x1'\]"):
        analysis.sobol_model(ishigami, {"x1": (1, 0)}, n=8)
    with pytest.raises(ValueError, match="initial-state columns"):
        analysis.sobol(inputs={"thrust": (1, 2)}, n=8)


def test_sobol_of_the_descent() -> None:
    require("SALib", "analysis")
    res = analysis.sobol(n=32, outputs=["phase_a_duration_s", "propellant_kg"], seed=2)
    assert set(res["evaluations"]) == {32 * 7}  # 5 inputs: n (k + 2) descents
    assert set(res["input"]) == set(analysis.INPUTS) and set(res["failed"]) == {0}
    assert np.isfinite(res[["S1", "ST", "S1_lo", "ST_hi"]].to_numpy()).all()
    d = res[res["output"] == "phase_a_duration_s"].set_index("input")
    # The transverse velocity error dominates (as its PRCC), the attitude does not matter.
    assert d["ST"].idxmax() == "v_t0" and d.loc["v_t0", "ST_lo"] > d.loc[["psi0", "rate0"], "ST_hi"].max(), d


def test_missing_salib_names_the_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    for name in [m for m in sys.modules if m == "SALib" or m.startswith("SALib.")]:
        monkeypatch.delitem(sys.modules, name)
    monkeypatch.setitem(sys.modules, "SALib", None)
    with pytest.raises(ImportError, match=r"pylander\[analysis\]"):
        analysis.sobol_model(ishigami, {"x1": (0, 1)}, n=8)


# ---------------------------------------------------------------------------------------------
# Robustness


def test_robustness_of_the_dispersions(tmp_path: Path) -> None:
    r = analysis.robustness(scales=[0, 1, 3], runs=200, seed=1)
    assert list(r["scale"]) == [0.0, 1.0, 3.0] and set(r["source"]) == {"dispersions"}
    assert list(r["soft"][:2]) == [200, 200]
    assert r["soft"][2] < 200  # 3x: phase (a) starts too low or too fast to brake (2.85% at 10,000 runs)
    c = pylander.monte_carlo(runs=200, seed=1, dispersion_scale=3.0)
    assert r["soft"][2] == c.summary["soft_touchdowns"]
    assert (r["p_lo"][2], r["p_hi"][2]) == pytest.approx(tuple(c.summary["success_ci95"]), abs=1e-12)
    assert r["failures"][2] == c.summary["failures_by_reason"]
    fig = plots.robustness(r)
    assert fig.axes[0].get_xlabel() and fig.axes[0].get_ylabel() == "P(soft touchdown)"
    fig.savefig(tmp_path / "r.png", dpi=40)


@pytest.mark.slow
def test_robustness_reproduces_the_larger_campaigns_of_the_results() -> None:
    """docs/results.md, "Larger campaigns": 10,000 runs of seed 1 at 1x, 2x and 3x the
    dispersions land 10000, 9974 and 9715 soft."""
    r = analysis.robustness(scales=[1, 2, 3], runs=10_000, seed=1)
    assert list(r["soft"]) == [10_000, 9_974, 9_715]
    failures = r["failures"][1]
    assert {k: v for k, v in failures.items() if ":" not in k} == {"crash": 26}
    assert failures and all(0 < v <= 26 for k, v in failures.items() if k.startswith("crash:"))


def test_a_section_source_scales_its_sigma_fields() -> None:
    cfg = pylander.Config()
    scaled = analysis.scaled_config(cfg, "dispersions", 3.0)
    d = cfg.dispersions
    assert scaled.dispersions.r0_sigma == 3 * d.r0_sigma and scaled.dispersions.v0_sigma == 3 * d.v0_sigma
    assert scaled.orbit.to_dict() == cfg.orbit.to_dict()
    # The same draws scaled through the section: the same outcomes as dispersion_scale.
    a = analysis.robustness(cfg, scales=[3.0], sources=["dispersions"], runs=100)
    b = pylander.monte_carlo(scaled, runs=100, seed=1)
    assert a["soft"][0] == b.summary["soft_touchdowns"]


BUDGET = Path(__file__).resolve().parents[1] / "configs" / "error-budget.toml"


#: The sections with sigma fields that are neither the dispersions nor the error model's, and
#: their sigma fields at 0: phase (b)'s knowledge margin, in sigmas of the navigation errors.
NO_MARGIN = {"phase_b": {"knowledge": {"sigmas": 0.0}}}


def _sigma_sections() -> list[str]:
    """The configuration sections with sigma fields: the dispersions, the error model's sections
    (navigation, actuators, mass_properties) and those of :data:`NO_MARGIN`."""
    return [name for name, section in pylander.Config().to_dict().items()
            if analysis._scale_sigmas(section, 1.0, name in analysis.ERROR_SECTIONS)[1] > 0]


def _same_runs(a: pylander.Campaign, b: pylander.Campaign) -> bool:
    """The same per-run tables (NaN where both have none)."""
    return bool(a.to_pandas().equals(b.to_pandas()))


@pytest.mark.parametrize("section", _sigma_sections())
def test_every_sigma_section_is_a_robustness_source(section: str) -> None:
    """On the error budget (every sigma section nonzero): scaling the section scales its fields,
    changes the campaign's draws and outcomes, and at 0 gives the ideal section's campaign (no
    dispersion, or that part of the error model off); robustness reports those campaigns."""
    runs = 12
    cfg = pylander.Config.from_toml(BUDGET)
    section_dict = cfg.to_dict()[section]
    doubled = analysis.scaled_config(cfg, section, 2.0)
    fields, count = analysis._scale_sigmas(section_dict, 2.0, section in analysis.ERROR_SECTIONS)
    assert doubled.to_dict()[section] == fields and count > 0
    assert fields != section_dict, f"the error budget's {section} has no nonzero sigma"

    base = pylander.monte_carlo(cfg, runs=runs, seed=1)
    twice = pylander.monte_carlo(doubled, runs=runs, seed=1)
    assert not _same_runs(base, twice), f"doubling {section} changes nothing"

    off = pylander.monte_carlo(analysis.scaled_config(cfg, section, 0.0), runs=runs, seed=1)
    if section == "dispersions":
        # No dispersion: every run starts at the nominal state, as with dispersion_scale = 0.
        assert _same_runs(off, pylander.monte_carlo(cfg, runs=runs, seed=1, dispersion_scale=0.0))
        for column in pylander.INITIAL_COLUMNS:
            assert np.all(off.runs[column] == off.runs[column][0]), column
    elif section in analysis.ERROR_SECTIONS:
        # That part of the error model off: the ideal section of the default configuration.
        ideal = cfg.to_dict()
        ideal[section] = pylander.Config().to_dict()[section]
        assert _same_runs(off, pylander.monte_carlo(pylander.Config.from_dict(ideal), runs=runs, seed=1))
    else:
        no_margin = cfg.copy()
        no_margin.update({section: NO_MARGIN[section]})
        assert _same_runs(off, pylander.monte_carlo(no_margin, runs=runs, seed=1))

    r = analysis.robustness(cfg, sources=[section], scales=[0.0, 2.0], runs=runs)
    assert list(r["soft"]) == [off.summary["soft_touchdowns"], twice.summary["soft_touchdowns"]]
    assert list(r["failures"]) == [off.summary["failures_by_reason"], twice.summary["failures_by_reason"]]


@pytest.mark.parametrize(
    ("source", "match"),
    [("nonsense", "unknown source 'nonsense'"), ("orbit", "'orbit' has no sigma field")],
)
def test_unknown_sources_are_errors_naming_them(source: str, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        analysis.robustness(sources=[source], runs=10)


def test_the_errors_source_scales_the_whole_error_model() -> None:
    """Source 'errors' is monte_carlo's error_scale: at 0 the error budget's campaign is the one
    without any error section, at 2 the campaign with every error sigma doubled."""
    runs = 12
    cfg = pylander.Config.from_toml(BUDGET)
    r = analysis.robustness(cfg, sources=["errors"], scales=[0.0, 2.0], runs=runs)
    ideal = cfg.to_dict()
    for section in analysis.ERROR_SECTIONS:
        ideal[section] = pylander.Config().to_dict()[section]
    off = pylander.monte_carlo(pylander.Config.from_dict(ideal), runs=runs, seed=1)
    assert _same_runs(off, pylander.monte_carlo(cfg, runs=runs, seed=1, error_scale=0.0))
    twice = pylander.monte_carlo(cfg, runs=runs, seed=1, error_scale=2.0)
    assert list(r["soft"]) == [off.summary["soft_touchdowns"], twice.summary["soft_touchdowns"]]
    assert list(r["failures"]) == [off.summary["failures_by_reason"], twice.summary["failures_by_reason"]]


def test_wilson_interval() -> None:
    assert analysis.wilson_interval(100, 100) == pytest.approx((0.963, 1.0), abs=5e-4)  # the README's validation
    lo, hi = analysis.wilson_interval(9715, 10000)
    assert (lo, hi) == pytest.approx((0.9681, 0.9746), abs=5e-5)  # docs/results.md, 3x
    # All (none) successful: the end is 1 (0) exactly, as summary.json's success_ci95.
    for n in range(1, 1001):
        assert analysis.wilson_interval(n, n)[1] == 1.0 and analysis.wilson_interval(0, n)[0] == 0.0, n


# ---------------------------------------------------------------------------------------------
# Capture region


def test_capture_region_shows_the_braking_boundary(tmp_path: Path) -> None:
    xs = np.linspace(-12000.0, 4000.0, 9)  # 2 km steps
    ys = np.linspace(-400.0, 200.0, 7)  # 100 m/s steps
    region = analysis.capture_region(x_offsets=xs, y_offsets=ys)
    assert region.outcome.shape == (7, 9)
    ix0, iy0 = list(xs).index(0.0), list(ys).index(0.0)
    assert region.outcome[iy0, ix0] == "soft"  # the nominal start
    # Low and descending fast: no altitude to brake (docs/results.md: v_r0^2 / (2 (T/m0 - g)) > h0).
    assert region.outcome[0, 0] == "crash" and region.outcome[0, ix0] == "crash"
    # The boundary separates the outcomes: well above it (30% less speed than the brake needs)
    # every start lands soft, well below it (30% more) none does.
    b = region.braking_boundary
    for j, y in enumerate(ys):
        for i in range(len(xs)):
            if y > 0.7 * b[i] and y <= 0.0:
                assert region.outcome[j, i] == "soft", (xs[i], y)
            if y < 1.3 * b[i]:
                assert region.outcome[j, i] != "soft", (xs[i], y)
    assert region.sigma == {"r0": 2000.0, "v_r0": 50.0}
    fr = region.fractions()
    assert sum(fr.values()) == pytest.approx(1.0) and fr["soft"] > 0.3
    fig = plots.capture_region(region)
    ax = fig.axes[0]
    assert "km" in ax.get_xlabel() and "m/s" in ax.get_ylabel() and ax.get_title()
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith("soft") for t in labels) and any(t.startswith("crash") for t in labels)
    assert "1-sigma dispersion" in labels and "3-sigma dispersion" in labels
    fig.savefig(tmp_path / "c.png", dpi=40)
    with pytest.raises(ValueError, match="`x`"):
        analysis.capture_region(x="altitude")


# ---------------------------------------------------------------------------------------------
# The report page


class _Refs(HTMLParser):
    def __init__(self) -> None:
        super().__init__()
        self.refs: list[str] = []
        self.images: list[str] = []
        self.tables = 0

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        for key in ("src", "href"):
            if a.get(key):
                self.refs.append(str(a[key]))
        if tag == "img":
            self.images.append(str(a.get("src")))
            assert a.get("alt")
        self.tables += tag == "table"


def test_report_html_references_only_files_beside_it(tmp_path: Path) -> None:
    out = tmp_path / "report"
    proc = subprocess.run(
        [sys.executable, "-m", "pylander", "report", "--runs", "12", "--seed", "2", "--out", str(out),
         "--histories", "1", "--dpi", "40", "--robustness-runs", "20", "--capture-grid", "5", "--quiet"],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    page = _Refs()
    page.feed((out / "report.html").read_text(encoding="utf-8"))
    assert page.refs and all("://" not in r and "/" not in r for r in page.refs), page.refs
    for r in page.refs:
        assert (out / r).is_file(), r
    pngs = {p.name for p in out.glob("*.png")}
    assert set(page.images) == pngs
    assert {"tornado.png", "robustness.png", "capture_region.png", "touchdown_dispersion.png"} <= pngs
    for name in pngs:
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert page.tables >= 4  # touchdown statistics, sensitivity, robustness, capture region
    # The costly parts can be skipped; one run has nothing to correlate (no tornado, still a page).
    quick = tmp_path / "quick"
    proc = subprocess.run(
        [sys.executable, "-m", "pylander", "report", "--runs", "1", "--out", str(quick), "--histories", "0",
         "--dpi", "40", "--no-robustness", "--no-capture-region", "--quiet"],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    assert not any((quick / f).exists() for f in ("robustness.png", "capture_region.png", "tornado.png"))
    page = _Refs()
    page.feed((quick / "report.html").read_text(encoding="utf-8"))
    assert all((quick / r).is_file() for r in page.refs)


def test_the_error_sections_are_robustness_sources_and_their_draws_sensitivity_inputs() -> None:
    assert {"navigation", "actuators", "mass_properties"} <= set(_sigma_sections())
    budget = pylander.Config.from_toml(Path(__file__).resolve().parent.parent / "configs" / "error-budget.toml")
    doubled = analysis.scaled_config(budget, "actuators", 2.0)
    assert doubled.actuators.thrust_bias_rel == 0.02 and doubled.actuators.ignition_delay == 0.06
    assert doubled.navigation.to_dict() == budget.navigation.to_dict()
    campaign = pylander.monte_carlo(budget, runs=60, seed=1)
    s = analysis.sensitivity(campaign)
    assert "err_thrust_bias" in set(s["input"]) and "err_altitude_bias" in set(s["input"])
    r = analysis.robustness(budget, sources=["navigation"], scales=[0.0, 1.0], runs=20)
    assert list(r["soft"]) == [20, 20]
    # The budget at 1x through `error_scale` (at 0x the flight software would still compensate
    # engine delays that are then gone: not the budget's design point).
    assert list(analysis.robustness(budget, sources=["errors"], scales=[1.0], runs=20)["soft"]) == [20]
