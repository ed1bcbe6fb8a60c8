"""pylander.distributed on a local Dask cluster of two worker processes equals the local campaign."""

from __future__ import annotations

import os
import signal
import threading
import time
from collections.abc import Iterator

import numpy as np
import pytest

import pylander

distributed = pytest.importorskip("distributed")
import pylander.distributed as pld  # noqa: E402

RUNS = 40
SEED = 11


@pytest.fixture(scope="module")
def client() -> Iterator["distributed.Client"]:
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=":0", silence_logs=40
    ) as cluster, distributed.Client(cluster) as c:
        yield c


@pytest.fixture(scope="module")
def local() -> pylander.Campaign:
    return pylander.monte_carlo(runs=RUNS, seed=SEED)


def assert_same_campaign(a: pylander.Campaign, b: pylander.Campaign) -> None:
    timing = {"wall_time_s", "runs_per_s"}
    assert {k: v for k, v in a.summary.items() if k not in timing} == {
        k: v for k, v in b.summary.items() if k not in timing
    }
    ra, rb = a.runs, b.runs
    assert list(ra) == list(rb)
    for col in ra:
        np.testing.assert_array_equal(ra[col], rb[col], err_msg=col)


@pytest.mark.parametrize("chunk_size", [7, 40, 1000])
def test_distributed_equals_local(client: "distributed.Client", local: pylander.Campaign, chunk_size: int) -> None:
    remote = pld.monte_carlo(client, runs=RUNS, seed=SEED, chunk_size=chunk_size, threads_per_task=1)
    assert_same_campaign(remote, local)
    np.testing.assert_array_equal(remote.runs["index"], np.arange(RUNS))
    assert remote.summary["wall_time_s"] > 0


def test_config_and_scale_reach_the_workers(client: "distributed.Client") -> None:
    cfg = pylander.Config.from_dict({"vehicle": {"thrust": 5000.0}})
    remote = pld.monte_carlo(client, cfg, runs=6, seed=2, chunk_size=4, dispersion_scale=0.5)
    local = pylander.monte_carlo(cfg, runs=6, seed=2, dispersion_scale=0.5)
    assert_same_campaign(remote, local)
    assert remote.config == cfg
    as_dict = pld.monte_carlo(client, {"vehicle": {"thrust": 5000.0}}, runs=6, seed=2, chunk_size=3,
                              dispersion_scale=0.5)
    assert_same_campaign(as_dict, local)


def test_keys_are_deterministic(client: "distributed.Client") -> None:
    """The same chunk has the same key: a repeated campaign reuses (or recomputes) the same tasks."""
    a = pld.monte_carlo(client, runs=5, seed=4, chunk_size=2)
    b = pld.monte_carlo(client, runs=5, seed=4, chunk_size=2)
    assert_same_campaign(a, b)
    assert pld.chunk_bounds(5, 2) == [(0, 2), (2, 4), (4, 5)]


@pytest.mark.parametrize(
    "kwargs, exc, pattern",
    [
        (dict(runs=0), ValueError, "runs"),
        (dict(chunk_size=0), ValueError, "chunk_size"),
        (dict(seed=-2), ValueError, "seed"),
        (dict(threads_per_task=0), ValueError, "threads_per_task"),
        (dict(runs=2.0), TypeError, "runs"),
        (dict(dispersion_scale=float("nan")), ValueError, "dispersion_scale"),
        (dict(config=3), TypeError, "config"),
        (dict(config={"vehicle": {"mass": -1.0}}), ValueError, r"vehicle\.mass"),
    ],
)
def test_errors(client: "distributed.Client", kwargs: dict, exc: type, pattern: str) -> None:
    kwargs.setdefault("runs", 3)
    with pytest.raises(exc, match=pattern):
        pld.monte_carlo(client, **kwargs)


def test_module_documents_starting_a_cluster() -> None:
    doc = pld.__doc__ or ""
    assert "dask scheduler" in doc and "dask worker" in doc


def test_a_lost_worker_is_recomputed_without_losing_or_duplicating_runs() -> None:
    """Kill one of two worker processes mid-campaign: Dask recomputes its chunks (pure tasks with
    deterministic keys) and the result is still exactly the local campaign."""
    runs, seed = 6000, 5
    local = pylander.monte_carlo(runs=runs, seed=seed)
    with distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=":0", silence_logs=50
    ) as cluster, distributed.Client(cluster) as c:
        c.wait_for_workers(2)
        victim, pid = sorted(c.run(os.getpid).items())[0]
        killed_at: list[float] = []

        def kill() -> None:
            time.sleep(0.5)
            os.kill(pid, signal.SIGKILL)
            killed_at.append(time.perf_counter())

        killer = threading.Thread(target=kill)
        killer.start()
        remote = pld.monte_carlo(c, runs=runs, seed=seed, chunk_size=150, threads_per_task=1)
        finished_at = time.perf_counter()
        killer.join()
        assert killed_at and killed_at[0] < finished_at, "the worker must die while the campaign runs"
        assert victim not in c.scheduler_info()["workers"], "the killed worker process is gone"
    assert_same_campaign(remote, local)
    np.testing.assert_array_equal(remote.runs["index"], np.arange(runs))
