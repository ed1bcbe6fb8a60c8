"""Why did a run fail: the stored run re-flown with every parameter its campaign records, the
failures by envelope bound, the flight software's call log in Python, the timeline figure, and
the readers, analyses, report and command line consistent about all of it."""

from __future__ import annotations

import csv
import json
import math
import struct
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import pylander
from common import require

ROOT = Path(__file__).resolve().parents[1]
BUDGET = ROOT / "configs" / "error-budget.toml"
# The error budget with a narrow envelope: crashes that miss different bounds (tilt, rate, pad
# and centre-of-mass v_r) among soft runs.
NARROW = """
[envelope]
tilt_max_deg = 0.1
rate_max_deg_s = 0.3
v_r_min = -0.75
"""
RUNS, SEED = 40, 5


def bits(x: float) -> bytes:
    return struct.pack("<d", x)


def texts(column: pd.Series) -> list[str | None]:
    """A text column's values, None for null (NaN or None, as the pandas version has it)."""
    return [None if pd.isna(x) else str(x) for x in column]


def narrow_config(directory: Path) -> Path:
    path = directory / "narrow.toml"
    path.write_text(BUDGET.read_text(encoding="utf-8") + NARROW, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def error_scale_dir(montecarlo_exe: Path, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """``montecarlo --config error-budget.toml --error-scale 3 --runs 40 --seed 1 --out DIR``."""
    out = tmp_path_factory.mktemp("scale3")
    subprocess.run(
        [str(montecarlo_exe), "--config", str(BUDGET), "--error-scale", "3", "--runs", "40", "--seed", "1",
         "--quiet", "--out", str(out)],
        check=True, timeout=1200,
    )
    return out


@pytest.fixture(scope="module")
def narrow_dirs(montecarlo_exe: Path, tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """The narrow-envelope campaign written by the CLI as runs.csv and as runs.parquet."""
    out = tmp_path_factory.mktemp("narrow")
    config = narrow_config(out)
    dirs = {"csv": out / "csv", "parquet": out / "pq"}
    for fmt, d in dirs.items():
        subprocess.run(
            [str(montecarlo_exe), "--config", str(config), "--runs", str(RUNS), "--seed", str(SEED), "--quiet",
             "--format", fmt, "--out", str(d)],
            check=True, timeout=1200,
        )
    return dirs


# --- re-flying a stored run ------------------------------------------------------------------

def test_simulate_given_a_stored_campaign_re_flies_its_failed_run_bit_for_bit(
    error_scale_dir: Path, montecarlo_exe: Path, tmp_path: Path
) -> None:
    stored = pylander.read_campaign(error_scale_dir)
    table = stored.to_pandas()
    failed = table.index[~table["success"].astype(bool)]
    assert len(failed) > 0, "40 runs at 3x the error budget should hold a failure"
    i = int(failed[0])
    row = table.iloc[i]
    run = pylander.simulate(stored, run_index=i)
    assert run.seed == 1 and not run.success and run.failure == row["failure"]
    assert run.touchdown["failure_detail"] == row["failure_detail"]
    assert bits(run.record["end_time"]) == bits(float(row["end_time_s"]))
    assert bits(run.record["propellant_kg"]) == bits(float(row["propellant_kg"]))
    assert bits(run.record["main_burn_time"]) == bits(float(row["main_burn_time_s"]))
    # The campaign's own seed and scales are taken; another one is refused, not silently used.
    assert pylander.simulate(stored, run_index=i, error_scale=3.0).record == run.record
    with pytest.raises(ValueError, match="error_scale"):
        pylander.simulate(stored, run_index=i, error_scale=1.0)
    with pytest.raises(ValueError, match="seed"):
        pylander.simulate(stored, run_index=i, seed=2)
    # The CLI's --from re-flies the same run: its history ends where the Python one does.
    subprocess.run(
        [str(montecarlo_exe), "--from", str(error_scale_dir), "--run-index", str(i), "--quiet", "--out",
         str(tmp_path)],
        check=True, timeout=600,
    )
    with (tmp_path / f"history_{i}.csv").open() as f:
        last = list(csv.DictReader(f))[-1]
    assert run.history is not None
    assert bits(float(last["t"])) == bits(float(run.history["t"][-1])) == bits(float(row["end_time_s"]))
    assert bits(float(last["v_r"])) == bits(float(run.history["v_r"][-1]))


# --- failures by bound -----------------------------------------------------------------------

def expected_misses(row: pd.Series, cfg: pylander.Config) -> list[str]:
    """The envelope bounds a touchdown row misses, recomputed from its values (model §5)."""
    e = cfg.envelope
    out = []
    for who in ["", "pad1_", "pad2_", "pad3_", "pad4_"]:
        v_r, v_t = float(row[f"{who}v_r"]), float(row[f"{who}v_t_rel"])
        if not e.v_r_min <= v_r <= e.v_r_max:
            out.append(f"{who}v_r")
        if abs(v_t) > e.v_t_rel_max:
            out.append(f"{who}v_t_rel")
    if abs(float(row["tilt_deg"])) > e.tilt_max_deg:
        out.append("tilt_deg")
    if abs(float(row["rate_deg_s"])) > e.rate_max_deg_s:
        out.append("rate_deg_s")
    return out


@pytest.mark.parametrize("fmt", ["csv", "parquet"])
def test_a_crash_names_every_bound_it_missed(narrow_dirs: dict[str, Path], fmt: str) -> None:
    if fmt == "parquet":
        require("pyarrow", "parquet")
    stored = pylander.read_campaign(narrow_dirs[fmt])
    df = stored.to_pandas()
    crashes = df[df["failure"] == "crash"]
    assert 3 <= len(crashes) < RUNS, f"{len(crashes)} crashes: the campaign should mix them with soft runs"
    named = set()
    for _, row in crashes.iterrows():
        bounds = row["missed_bounds"].split(";")
        assert bounds == expected_misses(row, stored.config), row["failure_detail"]
        named.update(bounds)
    assert len(named) >= 2, f"the crashes should miss different bounds: {named}"
    assert df.loc[df["failure"] != "crash", "missed_bounds"].isna().all()
    # summary.json: `crash` as before, and each bound's count.
    by_reason = stored.summary["failures_by_reason"]
    assert by_reason["crash"] == len(crashes)
    counts: dict[str, int] = {}
    for cell in crashes["missed_bounds"]:
        for b in cell.split(";"):
            counts[f"crash:{b}"] = counts.get(f"crash:{b}", 0) + 1
    assert {k: v for k, v in by_reason.items() if ":" in k} == counts
    codes = {k: v for k, v in by_reason.items() if ":" not in k}
    assert sum(codes.values()) == stored.summary["failed_runs_total"]
    # The in-memory campaign has the same table and summary.
    mem = pylander.monte_carlo(stored.config, runs=RUNS, seed=SEED)
    assert mem.summary["failures_by_reason"] == by_reason
    assert texts(mem.to_pandas()["missed_bounds"]) == texts(df["missed_bounds"])
    assert mem.record(int(crashes.iloc[0]["index"]))["envelope_misses"] == crashes.iloc[0]["missed_bounds"].split(";")


# --- the flight software's call log ----------------------------------------------------------

def test_fsw_log_frame_is_the_clis_fsw_log(montecarlo_exe: Path, tmp_path: Path) -> None:
    subprocess.run(
        [str(montecarlo_exe), "--config", str(BUDGET), "--run-index", "7", "--seed", "2", "--fsw-log", "--quiet",
         "--out", str(tmp_path)],
        check=True, timeout=600,
    )
    text = (tmp_path / "fsw_log_7.csv").read_text().splitlines()
    params = dict(line[len("#param,"):].split(",", 1) for line in text if line.startswith("#param,"))
    body = [line for line in text if not line.startswith("#")]
    header, rows = body[0].split(","), [line.split(",") for line in body[1:]]
    run = pylander.simulate(BUDGET, seed=2, run_index=7, fsw_log=True)
    log = run.fsw_log
    assert isinstance(log, pd.DataFrame)
    assert list(log.columns) == pylander.FSW_LOG_COLUMNS and header == pylander.FSW_LOG_COLUMNS[: len(header)]
    assert len(log) == len(rows) > 1000
    assert {k: v for k, v in log.attrs["params"].items() if k in params} == params
    for j, name in enumerate(header):
        col = log[name]
        cells = [r[j] for r in rows]
        if col.dtype == np.float64:
            assert [bits(x) for x in col] == [bits(float(c) if c else math.nan) for c in cells], name
        elif str(col.dtype) == "Int64":
            assert [None if pd.isna(x) else int(x) for x in col] == [int(c) if c else None for c in cells], name
        else:
            assert texts(col) == [c if c else None for c in cells], name
    kinds = set(log["kind"])
    assert {"phase_a", "phase_b", "control"} <= kinds
    b = log[log["kind"] == "phase_b"]
    assert set(b["b_main_rule"]) <= {"6a", "6b", "6c", "6d"} and b["b_v_ef"].notna().all()
    # Logging does not change the run, and a run flown without it has none.
    assert run.record == pylander.simulate(BUDGET, seed=2, run_index=7).record
    assert pylander.simulate(BUDGET, seed=2, run_index=7).fsw_log is None
    with pytest.raises(ValueError, match="fsw_log"):
        pylander.simulate(initial=run.initial, fsw_log=True)


# --- the timeline --------------------------------------------------------------------------

def test_timeline_draws_the_flight_softwares_view_and_the_failure(error_scale_dir: Path) -> None:
    from pylander import plots

    stored = pylander.read_campaign(error_scale_dir)
    worst = plots.worst_runs(stored, 2)
    df = stored.to_pandas()
    assert not df.loc[worst[0], "success"], "the worst run is a failed one"
    run = pylander.simulate(stored, run_index=worst[0], fsw_log=True)
    fig = plots.timeline(run)
    main_axes = fig.axes[:5]
    assert "FAILED" in fig._suptitle.get_text()
    end = float(run.history["t"][-1])
    for ax in main_axes:
        assert any(list(line.get_xdata()) == [end, end] for line in ax.get_lines()), "the end marked"
    # The v_Ef points are the log's finite predictions of phase (b).
    log = run.fsw_log
    b = log[(log["kind"] == "phase_b")]
    v_ef = b["b_v_ef"].to_numpy(float)
    (line,) = [ln for ln in main_axes[4].get_lines() if ln.get_label() == "predicted v_Ef"]
    plotted = np.asarray(line.get_ydata(), float)
    assert plotted.tolist() == v_ef[np.isfinite(v_ef) & (b["t"].to_numpy(float) >= line.get_xdata()[0])].tolist()
    # A stored run re-flown carries its log: one call from the directory to the picture, the same
    # log as simulate(..., fsw_log=True); without the log the timeline says what it needs.
    rerun = stored.rerun(worst[0])
    assert rerun.fsw_log is not None and rerun.fsw_log.equals(log)
    assert plots.timeline(rerun)._suptitle.get_text() == fig._suptitle.get_text()
    assert stored.rerun(worst[0], fsw_log=False).fsw_log is None
    with pytest.raises(ValueError, match="fsw_log"):
        plots.timeline(stored.rerun(worst[0], fsw_log=False))


def test_report_draws_the_timelines_of_the_worst_runs_and_takes_error_scale(tmp_path: Path) -> None:
    from pylander.__main__ import main

    out = tmp_path / "report"
    assert main(["report", "--runs", "12", "--seed", "1", "--config", str(BUDGET), "--error-scale", "3", "--out",
                 str(out), "--histories", "1", "--timelines", "2", "--no-robustness", "--no-capture-region",
                 "--quiet"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert summary["error_scale"] == 3.0
    campaign = pylander.monte_carlo(BUDGET, runs=12, seed=1, error_scale=3.0)
    from pylander import plots

    names = [f"timeline_{i}.png" for i in plots.worst_runs(campaign, 2)]
    html = (out / "report.html").read_text()
    for name in names:
        assert (out / name).stat().st_size > 10_000 and f'src="{name}"' in html


# --- the rough edges -----------------------------------------------------------------------

def test_every_analysis_takes_a_stored_campaign(narrow_dirs: dict[str, Path]) -> None:
    from pylander import analysis

    stored = pylander.read_campaign(narrow_dirs["csv"])
    mem = pylander.monte_carlo(stored.config, runs=RUNS, seed=SEED)
    pd.testing.assert_frame_equal(analysis.sensitivity(stored), analysis.sensitivity(mem))
    assert analysis.dispersion_inputs(stored) == analysis.dispersion_inputs(stored.config)
    r = analysis.robustness(stored, scales=[1.0], runs=5)
    assert r["runs"].tolist() == [5] and r["error"].isna().all()


def test_import_pylander_makes_its_submodules_attributes() -> None:
    code = "import pylander; pylander.analysis.sensitivity; pylander.plots.timeline; print('ok')"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr


def test_the_tables_are_typed_as_dataframes() -> None:
    import ast

    tree = ast.parse((ROOT / "python" / "pylander" / "_pylander.pyi").read_text(encoding="utf-8"))
    returns = {}
    for cls in (n for n in tree.body if isinstance(n, ast.ClassDef)):
        for f in (n for n in cls.body if isinstance(n, ast.FunctionDef)):
            returns[f"{cls.name}.{f.name}"] = ast.unparse(f.returns) if f.returns else None
    for fn in (n for n in tree.body if isinstance(n, ast.FunctionDef)):
        returns[fn.name] = ast.unparse(fn.returns) if fn.returns else None
    assert returns["Campaign.to_pandas"] == "pd.DataFrame"
    assert returns["Run.history_frame"] == "pd.DataFrame"
    assert returns["fly_batch"] == "pd.DataFrame"
    assert returns["Run.fsw_log"] == "pd.DataFrame | None"
    from pylander import stored

    assert stored.StoredCampaign.to_pandas.__annotations__["return"] == "pd.DataFrame"


def test_csv_parquet_and_memory_agree_on_dtypes_and_nulls(narrow_dirs: dict[str, Path], tmp_path: Path,
                                                          montecarlo_exe: Path) -> None:
    require("pyarrow", "parquet")
    # Undispersed: xi0 is 0 in every row, written "0" in runs.csv (an integer to a guessing reader).
    undispersed = tmp_path / "zero"
    subprocess.run(
        [str(montecarlo_exe), "--runs", "3", "--seed", "1", "--dispersion-scale", "0", "--quiet", "--out",
         str(undispersed)],
        check=True, timeout=600,
    )
    assert pd.read_csv(undispersed / "runs.csv")["xi0"].dtype == np.int64  # what a guessing reader sees
    zero = pylander.read_campaign(undispersed).to_pandas()
    assert zero["xi0"].dtype == np.float64 and zero["index"].dtype == np.int64
    frames = {fmt: pylander.read_campaign(d).to_pandas() for fmt, d in narrow_dirs.items()}
    frames["memory"] = pylander.monte_carlo(pylander.read_campaign(narrow_dirs["csv"]).config, runs=RUNS,
                                            seed=SEED).to_pandas()
    csv_frame = frames["csv"]
    for name, frame in frames.items():
        assert dict(frame.dtypes) == dict(csv_frame.dtypes), name
        assert list(frame.columns) == pylander.RUN_COLUMNS
        soft = frame["success"].astype(bool)
        assert (frame["failure"].isna() == soft).all(), name
        assert not (frame["failure"] == "").any(), name
        for col in ("failure", "failure_detail", "missed_bounds"):
            assert texts(frame[col]) == texts(csv_frame[col]), (name, col)
        assert {c: pylander.RUN_COLUMN_KINDS[c] for c in frame.columns} == pylander.RUN_COLUMN_KINDS
    # The numpy columns keep "" (numpy text has no null), the same from every reader.
    assert pylander.read_campaign(narrow_dirs["parquet"]).runs["failure"].tolist() == \
        pylander.read_campaign(narrow_dirs["csv"]).runs["failure"].tolist()


def test_a_finished_resume_keeps_summary_json(montecarlo_exe: Path, tmp_path: Path) -> None:
    args = [str(montecarlo_exe), "--runs", "5", "--seed", "1", "--quiet", "--out", str(tmp_path)]
    subprocess.run(args, check=True, timeout=600)
    before = (tmp_path / "summary.json").read_bytes()
    subprocess.run([*args, "--resume"], check=True, timeout=600)
    assert (tmp_path / "summary.json").read_bytes() == before


def test_the_cli_prints_a_count_of_failed_runs_and_labels_the_papers_table(montecarlo_exe: Path,
                                                                          tmp_path: Path) -> None:
    config = tmp_path / "strict.toml"
    config.write_text("[envelope]\ntilt_max_deg = 0.01\nrate_max_deg_s = 0.01\n")
    out = subprocess.run(
        [str(montecarlo_exe), "--config", str(config), "--runs", "30", "--seed", "1", "--out", str(tmp_path / "o")],
        check=True, capture_output=True, text=True, timeout=1200,
    ).stdout
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    failed = summary["failed_runs"]
    assert len(failed) > 10
    line = next(ln for ln in out.splitlines() if ln.startswith("failed runs:"))
    assert line.startswith(f"failed runs: {len(failed)} (runs {', '.join(map(str, failed[:10]))}, ...;"), line
    assert "the paper's vehicle" in out


def test_an_engine_that_cannot_brake_the_start_is_refused_before_any_run(montecarlo_exe: Path,
                                                                        tmp_path: Path) -> None:
    config = tmp_path / "weak.toml"
    config.write_text("[vehicle]\nthrust = 2200.0\n[integrator]\ntime_limit = 700.0\n")
    proc = subprocess.run(
        [str(montecarlo_exe), "--config", str(config), "--runs", "10", "--out", str(tmp_path / "o")],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 2, proc.stdout + proc.stderr
    assert "vehicle.thrust = 2200" in proc.stderr and "cannot brake the nominal start" in proc.stderr
    assert "must be >" in proc.stderr and not (tmp_path / "o" / "runs.csv").exists()
    cfg = pylander.Config()
    cfg.integrator.time_limit = 700.0
    with pytest.raises(ValueError, match=r"vehicle\.thrust = 2200.*cannot brake"):
        cfg.vehicle.thrust = 2200.0
    assert cfg.vehicle.thrust == 4730.0


def test_robustness_keeps_the_finished_scales_and_reports_the_invalid_one() -> None:
    from pylander import analysis

    cfg = pylander.Config.from_toml(BUDGET)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = analysis.robustness(cfg, scales=[0, 3, 10], sources=["errors"], runs=6)
    assert r["scale"].tolist() == [0.0, 3.0, 10.0]
    assert r["runs"].tolist() == [6, 6, 0]
    assert r["error"].iloc[:2].isna().all() and "phase_b.dt" in r["error"].iloc[2]
    assert math.isnan(r["p_soft"].iloc[2])
    assert any("errors at scale 10" in str(w.message) for w in caught)
    ok = pylander.monte_carlo(cfg, runs=6, seed=1, error_scale=3.0).summary
    assert r["soft"].iloc[1] == ok["soft_touchdowns"]

