"""Shared fixtures: a small campaign, the Rust CLI's output for the same seed, re-flown runs, the
session's Dask cluster, and a headless Chromium for the report pages."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import matplotlib
import pytest

matplotlib.use("Agg")

import pylander  # noqa: E402
from browser import Chromium, find_chromium  # noqa: E402
from common import CLI_RUNS, CLI_SEED, require, skip_or_fail  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def _montecarlo_binary() -> Path:
    """$PYLANDER_MONTECARLO, a ``montecarlo`` binary with the ``parquet`` feature (scripts/test.sh
    points it at the one its Rust tests built); without it (pytest run alone),
    target/release/montecarlo built here by cargo when cargo is there (with the ``parquet``
    feature, for ``--format parquet``)."""
    env = os.environ.get("PYLANDER_MONTECARLO")
    if env:
        exe = Path(env)
        if not exe.is_file():
            skip_or_fail(f"PYLANDER_MONTECARLO={env} is not a file")
        return exe
    target = Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    exe = target / "release" / ("montecarlo.exe" if sys.platform == "win32" else "montecarlo")
    if shutil.which("cargo") is not None:
        # Always (re)build: a stale binary would compare an old simulator with the new extension.
        subprocess.run(
            ["cargo", "build", "--release", "-p", "lander-sim", "--features", "parquet", "--bin", "montecarlo"],
            cwd=ROOT,
            check=True,
            timeout=1800,
        )
    elif not exe.exists():
        skip_or_fail("target/release/montecarlo is missing and cargo is not available to build it")
    return exe


@pytest.fixture(scope="session")
def cli_campaign_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Output directory of ``montecarlo --runs 20 --seed 3 --quiet`` (summary.json, runs.csv)."""
    exe = _montecarlo_binary()
    out = tmp_path_factory.mktemp("cli")
    subprocess.run(
        [str(exe), "--runs", str(CLI_RUNS), "--seed", str(CLI_SEED), "--out", str(out), "--quiet"],
        check=True,
        timeout=600,
    )
    return out


@pytest.fixture(scope="session")
def montecarlo_exe() -> Path:
    """The ``montecarlo`` binary (built with the ``parquet`` feature)."""
    return _montecarlo_binary()


@pytest.fixture(scope="session")
def campaign() -> pylander.Campaign:
    """The Python campaign with the CLI's seed and size."""
    return pylander.monte_carlo(runs=CLI_RUNS, seed=CLI_SEED)


@pytest.fixture(scope="session")
def reruns(campaign: pylander.Campaign) -> list[pylander.Run]:
    """The first three runs of the campaign, re-flown with their histories."""
    return [campaign.rerun(i) for i in range(3)]


@pytest.fixture(scope="session")
def client() -> Iterator[Any]:
    """The session's Dask cluster, two worker processes of one thread each (nannies restart a
    killed worker), and its client: started once, for every test that needs a cluster."""
    distributed = require("distributed", "dask")
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=":0", silence_logs=50
    ) as cluster, distributed.Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def browser() -> Iterator[Chromium]:
    """Headless Chromium with one page open (Debian's ``chromium``; skipped without it, a failure
    in CI)."""
    exe = find_chromium()
    if exe is None:
        skip_or_fail("headless Chromium is not installed (apt-get install chromium)")
    with Chromium(exe) as b:
        b.open_page()
        yield b
