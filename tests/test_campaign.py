"""pylander.monte_carlo and Campaign: equal to the Rust CLI, columns, files, errors, Ctrl-C."""

from __future__ import annotations

import json
import math
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import pylander
from common import CLI_RUNS, CLI_SEED, require, same

TIMING_KEYS = {"wall_time_s", "runs_per_s"}


def without_timing(summary: dict) -> dict:
    return {k: v for k, v in summary.items() if k not in TIMING_KEYS}


def test_summary_equals_the_cli_summary_json(campaign: pylander.Campaign, cli_campaign_dir: Path) -> None:
    cli = json.loads((cli_campaign_dir / "summary.json").read_text())
    # A campaign directory's summary.json also carries its checksum and its manifest's.
    assert isinstance(cli.pop("crc32c"), int) and isinstance(cli.pop("manifest_crc32c"), int)
    ours = campaign.summary
    assert set(ours) == set(cli)
    # The CLI's campaign is a directory with runs.csv; the in-memory campaign has no runs file.
    assert (cli["format"], ours["format"], cli["complete"], ours["complete"]) == ("csv", None, True, True)
    for key in set(cli) - TIMING_KEYS - {"format"}:
        assert same(ours[key], cli[key]), key
    assert ours["runs"] == CLI_RUNS and ours["seed"] == CLI_SEED
    assert ours["wall_time_s"] > 0 and ours["runs_per_s"] > 0
    mine = {**without_timing(json.loads(campaign.summary_json())), "format": "csv"}
    assert mine == without_timing(cli)


def test_runs_equal_the_cli_runs_csv(campaign: pylander.Campaign, cli_campaign_dir: Path) -> None:
    # Floats are written in Rust's shortest round-trip form: parse them exactly.
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    csv = pd.read_csv(cli_campaign_dir / "runs.csv", keep_default_na=False, na_values=[""], **exact)
    df = campaign.to_pandas()
    assert list(df.columns) == list(csv.columns) == pylander.RUN_COLUMNS
    assert len(df) == len(csv) == CLI_RUNS
    kinds = {}
    for col in pylander.RUN_COLUMNS:
        ours, theirs = df[col], csv[col]
        if ours.dtype == np.float64:
            kinds[col] = "float"
            np.testing.assert_array_equal(ours.to_numpy(), theirs.to_numpy(dtype=np.float64), err_msg=col)
        elif ours.dtype == np.int64:
            kinds[col] = "int"
            np.testing.assert_array_equal(ours.to_numpy(), theirs.to_numpy(dtype=np.int64), err_msg=col)
        elif ours.dtype == np.bool_:
            kinds[col] = "bool"
            expected = theirs.astype(str).str.lower().map({"true": True, "false": False}).to_numpy(dtype=bool)
            np.testing.assert_array_equal(ours.to_numpy(), expected, err_msg=col)
        else:
            kinds[col] = "text"
            # A run with no text (a soft touchdown's failure) is null in both: an empty CSV cell.
            expected = [None if pd.isna(x) else str(x) for x in theirs]
            assert [None if pd.isna(x) else str(x) for x in ours] == expected, col
    assert kinds["index"] == "int" and kinds["success"] == "bool" and kinds["failure"] == "text"
    assert kinds["v_r"] == "float"


def test_to_csv_is_byte_for_byte_the_cli_file(campaign: pylander.Campaign, cli_campaign_dir: Path,
                                              tmp_path: Path) -> None:
    campaign.to_csv(tmp_path / "runs.csv")
    assert (tmp_path / "runs.csv").read_bytes() == (cli_campaign_dir / "runs.csv").read_bytes()


def test_run_columns(campaign: pylander.Campaign) -> None:
    runs = campaign.runs
    assert list(runs) == pylander.RUN_COLUMNS
    assert all(v.shape == (CLI_RUNS,) for v in runs.values())
    np.testing.assert_array_equal(runs["index"], np.arange(CLI_RUNS))
    assert runs["index"].dtype == np.int64
    assert runs["v_r"].dtype == np.float64
    assert runs["success"].dtype == np.bool_
    assert runs["failure"].dtype.kind == "U"
    assert runs["engine_switches"].dtype == np.int64
    assert len(campaign) == CLI_RUNS
    assert campaign.seed == CLI_SEED and campaign.dispersion_scale == 1.0
    assert campaign.config == pylander.Config()
    assert "Campaign(runs=20" in repr(campaign)


def test_parquet_round_trip(campaign: pylander.Campaign, tmp_path: Path) -> None:
    require("pyarrow", "parquet")
    path = tmp_path / "runs.parquet"
    campaign.to_parquet(path)
    back = pd.read_parquet(path)
    df = campaign.to_pandas()
    assert list(back.columns) == list(df.columns)
    for col in df.columns:
        if df[col].dtype == np.float64:
            np.testing.assert_array_equal(back[col].to_numpy(), df[col].to_numpy())
        else:
            assert back[col].astype(str).tolist() == df[col].astype(str).tolist(), col


def test_threads_do_not_change_the_result(campaign: pylander.Campaign) -> None:
    one = pylander.monte_carlo(runs=CLI_RUNS, seed=CLI_SEED, threads=1, progress=True)
    assert without_timing(one.summary) == without_timing(campaign.summary)
    for col, values in campaign.runs.items():
        if values.dtype == np.float64:
            np.testing.assert_array_equal(one.runs[col], values)
        else:
            assert (one.runs[col] == values).all(), col


def test_rerun_record_and_index_errors(campaign: pylander.Campaign) -> None:
    run = campaign.rerun(4, record=False)
    assert run.history is None
    assert same(run.record, campaign.record(4))
    assert campaign.rerun(4).history is not None
    for method in (campaign.record, campaign.touchdown, campaign.initial, campaign.rerun):
        with pytest.raises(ValueError, match="index"):
            method(CLI_RUNS)


def test_dispersion_scale_zero_flies_the_nominal_start() -> None:
    c = pylander.monte_carlo(runs=3, seed=9, dispersion_scale=0.0)
    runs = c.runs
    assert c.summary["dispersion_scale"] == 0.0
    assert np.all(runs["r0"] == runs["r0"][0]) and np.all(runs["v_r"] == runs["v_r"][0])


@pytest.mark.parametrize(
    "kwargs, exc, pattern",
    [
        (dict(runs=0), ValueError, "runs"),
        (dict(runs=-5), ValueError, "runs"),
        (dict(runs=2.5), TypeError, "runs"),
        (dict(threads=0), ValueError, "threads"),
        (dict(seed=-1), ValueError, "seed"),
        (dict(dispersion_scale=math.nan), ValueError, "dispersion_scale"),
        (dict(dispersion_scale=-0.5), ValueError, "dispersion_scale"),
        (dict(config={"vehicle": {"mass": 0.0}}), ValueError, r"vehicle\.mass"),
        (dict(config={"vehicle": {"thrustt": 1.0}}), ValueError, r"vehicle\.thrustt"),
    ],
)
def test_errors(kwargs: dict, exc: type, pattern: str) -> None:
    kwargs.setdefault("runs", 2)
    with pytest.raises(exc, match=pattern):
        pylander.monte_carlo(**kwargs)


MAX_IN_MEMORY_RUNS = pylander._pylander.MAX_IN_MEMORY_RUNS
MAX_RUNS = pylander._pylander.MAX_RUNS
MAX_THREADS = pylander._pylander.MAX_THREADS
# Too large for memory or for a u64, and negative: each a ValueError naming the argument and its
# bound (never an OverflowError, a PanicException, or an interpreter killed by the allocator).
HUGE_OR_NEGATIVE = [2**64 - 1, 10**12, 2**64, -1]


def test_the_bounds_are_lander_sims() -> None:
    assert MAX_IN_MEMORY_RUNS == 10_000_000 and MAX_RUNS == 1_000_000_000
    assert 1 <= MAX_THREADS <= 65_536


@pytest.mark.parametrize("runs", HUGE_OR_NEGATIVE + [MAX_IN_MEMORY_RUNS + 1, 10**400])
def test_runs_beyond_its_bound_is_a_value_error(runs: int) -> None:
    with pytest.raises(ValueError, match=rf"`runs`.*\b{MAX_IN_MEMORY_RUNS}\b") as e:
        pylander.monte_carlo(runs=runs)
    assert type(e.value) is ValueError


@pytest.mark.parametrize("threads", HUGE_OR_NEGATIVE + [MAX_THREADS + 1])
def test_threads_beyond_its_bound_is_a_value_error(threads: int) -> None:
    with pytest.raises(ValueError, match=rf"`threads`.*\b{MAX_THREADS}\b"):
        pylander.monte_carlo(runs=2, threads=threads)
    with pytest.raises(ValueError, match=rf"`threads`.*\b{MAX_THREADS}\b"):
        pylander._pylander.run_chunk(None, 1, 0, 2, 1.0, threads)


@pytest.mark.parametrize("seed", [2**64, -1, 10**30])
def test_seed_beyond_u64_is_a_value_error(seed: int) -> None:
    with pytest.raises(ValueError, match=r"`seed`.*18446744073709551615"):
        pylander.monte_carlo(runs=2, seed=seed)
    with pytest.raises(ValueError, match=r"`seed`.*18446744073709551615"):
        pylander._pylander.run_chunk(None, seed, 0, 2)


@pytest.mark.parametrize("end", HUGE_OR_NEGATIVE + [MAX_RUNS + 1])
def test_chunk_end_beyond_max_runs_is_a_value_error(end: int) -> None:
    with pytest.raises(ValueError, match=rf"`end`.*\b{MAX_RUNS}\b") as e:
        pylander._pylander.run_chunk(None, 1, 0, end)
    assert type(e.value) is ValueError


@pytest.mark.parametrize("start", HUGE_OR_NEGATIVE)
def test_chunk_start_beyond_max_runs_is_a_value_error(start: int) -> None:
    with pytest.raises(ValueError, match=rf"`start`.*\b{MAX_RUNS}\b"):
        pylander._pylander.run_chunk(None, 1, start, 3)


def test_chunk_size_beyond_max_in_memory_runs_is_a_value_error() -> None:
    for start, end in [(0, MAX_IN_MEMORY_RUNS + 1), (MAX_RUNS - MAX_IN_MEMORY_RUNS - 1, MAX_RUNS)]:
        with pytest.raises(ValueError, match=rf"`end`.*end - start.*\b{MAX_IN_MEMORY_RUNS}\b"):
            pylander._pylander.run_chunk(None, 1, start, end)
    # The last run a campaign may have is a valid chunk of one run (the bounds are inclusive).
    last = json.loads(pylander._pylander.run_chunk(None, 1, MAX_RUNS - 1, MAX_RUNS))
    assert [r["index"] for r in last] == [MAX_RUNS - 1]


@pytest.mark.parametrize("index", [-1, 2**64, 2**64 - 1, CLI_RUNS])
def test_campaign_index_out_of_range_is_a_value_error(campaign: pylander.Campaign, index: int) -> None:
    for method in (campaign.record, campaign.touchdown, campaign.initial, campaign.rerun):
        with pytest.raises(ValueError, match=rf"`index`.*\[0, {CLI_RUNS - 1}\]"):
            method(index)


@pytest.mark.parametrize("run_index", [-1, 2**64])
def test_run_index_beyond_u64_is_a_value_error(run_index: int) -> None:
    with pytest.raises(ValueError, match=r"`run_index`.*18446744073709551615"):
        pylander.simulate(run_index=run_index, record=False)
    with pytest.raises(ValueError, match=r"`run_index`.*18446744073709551615"):
        pylander.dispersed_initial(run_index=run_index)


def test_chunks_summarise_to_the_same_campaign(campaign: pylander.Campaign) -> None:
    cfg = pylander.Config()
    bounds = [(0, 7), (7, 14), (14, 20)]
    chunks = [pylander._pylander.run_chunk(cfg, CLI_SEED, s, e) for s, e in bounds]
    assert all(isinstance(c, bytes) for c in chunks)
    random.Random(0).shuffle(chunks)
    merged = pylander._pylander.summarize(cfg.to_json(), CLI_SEED, 1.0, chunks, 1.5)
    assert without_timing(merged.summary) == without_timing(campaign.summary)
    assert merged.summary["wall_time_s"] == 1.5
    np.testing.assert_array_equal(merged.runs["v_r"], campaign.runs["v_r"])
    first = pylander._pylander.run_chunk(cfg, CLI_SEED, 0, 7)
    with pytest.raises(ValueError, match="exactly 0..14 once each"):
        pylander._pylander.summarize(cfg, CLI_SEED, 1.0, [first, first], 0.0)
    missing = [pylander._pylander.run_chunk(cfg, CLI_SEED, 0, 7), pylander._pylander.run_chunk(cfg, CLI_SEED, 8, 10)]
    with pytest.raises(ValueError, match="exactly"):
        pylander._pylander.summarize(cfg, CLI_SEED, 1.0, missing, 0.0)
    with pytest.raises(ValueError, match="chunks"):
        pylander._pylander.summarize(cfg, CLI_SEED, 1.0, [b"not json"], 0.0)
    with pytest.raises(ValueError, match="end"):
        pylander._pylander.run_chunk(cfg, CLI_SEED, 5, 3)


CTRL_C_SCRIPT = """
import sys, time
import pylander
print("ready", flush=True)
started = time.perf_counter()
try:
    pylander.monte_carlo(runs=200_000, seed=1)
finally:
    print(f"left after {time.perf_counter() - started:.3f} s", flush=True)
print("finished", flush=True)
"""


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT delivery differs on Windows")
def test_ctrl_c_stops_a_campaign_promptly() -> None:
    proc = subprocess.Popen(
        [sys.executable, "-c", CTRL_C_SCRIPT], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
    )
    try:
        assert proc.stdout is not None
        assert proc.stdout.readline().strip() == "ready"
        time.sleep(1.0)
        assert proc.poll() is None, "the campaign should still be running"
        sent = time.perf_counter()
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=20)
        latency = time.perf_counter() - sent
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert "KeyboardInterrupt" in err, err
    assert "finished" not in out
    assert "left after" in out
    assert proc.returncode != 0
    assert latency < 3.0, f"took {latency:.2f} s to stop"
