"""Campaign directories: ``pylander.read_campaign`` opens what the CLI writes (runs.csv or
runs.parquet) into the same table and summary as the in-memory campaign, and
``distributed.monte_carlo(..., out=DIR)`` writes one Parquet file per chunk from the workers,
equal to the local campaign run for run, and resumable."""

from __future__ import annotations

import json
import math
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

import pylander
from common import CLI_RUNS, CLI_SEED, require

TIMING = {"wall_time_s", "runs_per_s"}
# Keys a campaign directory's summary has beyond the in-memory one's values.
DIR_KEYS = TIMING | {"format", "crc32c", "manifest_crc32c"}


def assert_same_runs(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert list(a) == list(b) == pylander.RUN_COLUMNS
    for col in a:
        if a[col].dtype.kind == "f":
            np.testing.assert_array_equal(a[col], b[col].astype(float), err_msg=col)
        else:
            assert [str(x) for x in a[col]] == [str(x) for x in b[col]], col


def test_read_campaign_opens_the_cli_runs_csv(campaign: pylander.Campaign, cli_campaign_dir: Path) -> None:
    stored = pylander.read_campaign(cli_campaign_dir)
    assert stored.format == "csv" and stored.complete and len(stored) == CLI_RUNS
    assert stored.seed == CLI_SEED and stored.config == pylander.Config()
    ours = {k: v for k, v in campaign.summary.items() if k not in DIR_KEYS}
    theirs = {k: v for k, v in stored.summary.items() if k not in DIR_KEYS}
    assert json.dumps(ours, sort_keys=True) == json.dumps(theirs, sort_keys=True)
    assert_same_runs(campaign.runs, stored.runs)
    assert stored.rerun(2, record=False).touchdown == campaign.rerun(2, record=False).touchdown


def test_read_campaign_opens_the_cli_runs_parquet(
    campaign: pylander.Campaign, montecarlo_exe: Path, tmp_path: Path
) -> None:
    require("pyarrow", "parquet")
    out = tmp_path / "pq"
    args = [str(montecarlo_exe), "--runs", str(CLI_RUNS), "--seed", str(CLI_SEED), "--quiet"]
    subprocess.run([*args, "--format", "parquet", "--out", str(out)], check=True, timeout=600)
    stored = pylander.read_campaign(out)
    assert stored.format == "parquet" and stored.summary["format"] == "parquet"
    assert_same_runs(campaign.runs, stored.runs)
    frame = stored.to_pandas()
    assert frame["index"].dtype == np.int64 and frame["success"].dtype == np.bool_
    assert frame["v_r"].dtype == np.float64


def close(a: object, b: object) -> bool:
    """Equal, floats within 1e-12 relative (the merged accumulators' means and deviations)."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or math.isclose(a, b, rel_tol=1e-12, abs_tol=1e-15)
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(close(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(close(x, y) for x, y in zip(a, b))
    return a == b


def test_dask_out_writes_parquet_chunks_equal_to_the_local_campaign(client: object, tmp_path: Path) -> None:
    require("pyarrow", "parquet")
    import pylander.distributed as pld

    runs, seed, chunk = 300, 4, 40
    local = pylander.monte_carlo(runs=runs, seed=seed)
    out = tmp_path / "dask"
    stored = pld.monte_carlo(client, runs=runs, seed=seed, chunk_size=chunk, threads_per_task=1, out=out)
    assert isinstance(stored, pylander.StoredCampaign) and stored.format == "parquet"
    parts = sorted(p.name for p in (out / "runs.parquet").iterdir())
    assert parts == [f"part-{s:010d}.parquet" for s in range(0, runs, chunk)]
    assert_same_runs(local.runs, stored.runs)
    ours = {k: v for k, v in local.summary.items() if k not in DIR_KEYS}
    theirs = {k: v for k, v in stored.summary.items() if k not in DIR_KEYS}
    assert close(ours, theirs), (ours, theirs)
    for key in ("runs", "touchdowns", "soft_touchdowns", "failed_runs", "failures_by_reason", "success_ci95"):
        assert ours[key] == theirs[key], key
    assert ours["touchdown"]["v_r"]["min"] == theirs["touchdown"]["v_r"]["min"]

    # Resumable: a lost chunk (its part and accumulator gone) is flown again, the rest skipped.
    (out / "runs.parquet" / "part-0000000080.parquet").unlink()
    (out / "chunks" / "0000000080-0000000120.json").unlink()
    before = {p.name: p.stat().st_mtime_ns for p in (out / "runs.parquet").iterdir()}
    again = pld.monte_carlo(client, runs=runs, seed=seed, chunk_size=chunk, threads_per_task=1, out=out)
    after = {p.name: p.stat().st_mtime_ns for p in (out / "runs.parquet").iterdir()}
    assert {k for k in after if before.get(k) != after[k]} == {"part-0000000080.parquet"}
    assert_same_runs(local.runs, again.runs)

    # A directory holds one campaign.
    with pytest.raises(ValueError, match="seed: 4 in the directory, 5 asked"):
        pld.monte_carlo(client, runs=runs, seed=5, chunk_size=chunk, out=out)
    with pytest.raises(ValueError, match="chunk_size: 40 in the directory, 50 asked"):
        pld.monte_carlo(client, runs=runs, seed=seed, chunk_size=50, out=out)
    shutil.rmtree(out)


def test_dask_out_takes_more_runs_than_memory_allows_in_its_bound(client: object, tmp_path: Path) -> None:
    require("pyarrow", "parquet")
    import pylander.distributed as pld

    with pytest.raises(ValueError, match="MAX_RUNS"):
        pld.monte_carlo(client, runs=pylander._pylander.MAX_RUNS + 1, out=tmp_path / "x")
