"""pylander.distributed on a local Dask cluster of two worker processes equals the local campaign."""

from __future__ import annotations

import hashlib
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import pylander
from common import require

distributed = require("distributed", "dask")
import pylander.distributed as pld  # noqa: E402

RUNS = 40
SEED = 11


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


def test_the_error_budget_and_its_scale_equal_the_local_campaign(client: "distributed.Client") -> None:
    """The error model's draws and noise streams, and the flight software's estimators, are a
    function of (config, seed, index, scales): the same runs on the workers as locally."""
    budget = pylander.Config.from_toml(Path(__file__).parent.parent / "configs" / "error-budget.toml")
    local = pylander.monte_carlo(budget, runs=8, seed=3, error_scale=2.0)
    remote = pld.monte_carlo(client, budget, runs=8, seed=3, chunk_size=3, error_scale=2.0)
    assert_same_campaign(remote, local)
    assert remote.summary["error_scale"] == 2.0
    assert (remote.to_pandas()["ignition_delay_estimate"] > 0.05).all()


def recording_map(client: "distributed.Client", monkeypatch: pytest.MonkeyPatch) -> list[list[str]]:
    """Wraps ``client.map``: each call appends the keys of the futures Dask created."""
    calls: list[list[str]] = []
    original = client.map

    def map_and_record(*args, **kwargs):  # type: ignore[no-untyped-def]
        futures = original(*args, **kwargs)
        calls.append([f.key for f in futures])
        return futures

    monkeypatch.setattr(client, "map", map_and_record)
    return calls


def documented_keys(
    config: pylander.Config, seed: int, scale: float, bounds: list[tuple[int, int]]
) -> list[str]:
    """The keys as the module documentation states them, computed here independently."""
    token = hashlib.sha256(f"{config.to_json()}|{seed}|{scale!r}".encode()).hexdigest()[:20]
    return [f"pylander-chunk-{token}-{s}-{e}" for s, e in bounds]


def test_keys_are_deterministic(client: "distributed.Client", monkeypatch: pytest.MonkeyPatch) -> None:
    """The same chunk has the same key: a repeated campaign reuses (or recomputes) the same tasks;
    anything that changes a chunk's records (config, seed, scale, bounds) changes its key."""
    default = pylander.Config()
    bounds = pld.chunk_bounds(5, 2)
    assert bounds == [(0, 2), (2, 4), (4, 5)]
    expected = documented_keys(default, 4, 1.0, bounds)
    assert len(set(expected)) == 3
    assert pld.chunk_keys(default.to_json(), 4, 1.0, bounds) == expected

    calls = recording_map(client, monkeypatch)
    a = pld.monte_carlo(client, runs=5, seed=4, chunk_size=2)
    b = pld.monte_carlo(client, pylander.Config(), runs=5, seed=4, chunk_size=2, dispersion_scale=1,
                        threads_per_task=1)  # an equal config, an int scale, other threads: same tasks
    assert_same_campaign(a, b)
    assert calls == [expected, expected]

    thrust = pylander.Config.from_dict({"vehicle": {"thrust": 5000.0}})
    variants = {
        "seed": (dict(seed=5), documented_keys(default, 5, 1.0, bounds)),
        "config": (dict(config=thrust, seed=4), documented_keys(thrust, 4, 1.0, bounds)),
        "scale": (dict(seed=4, dispersion_scale=0.5), documented_keys(default, 4, 0.5, bounds)),
        "chunk": (dict(seed=4, chunk_size=3), documented_keys(default, 4, 1.0, [(0, 3), (3, 5)])),
    }
    for what, (kwargs, keys) in variants.items():
        calls.clear()
        pld.monte_carlo(client, runs=5, **{"chunk_size": 2, **kwargs})
        assert calls == [keys], what
        if what == "chunk":
            assert set(keys).isdisjoint(expected), what
        else:
            assert [k.rsplit("-", 2)[1:] for k in keys] == [k.rsplit("-", 2)[1:] for k in expected]
            assert set(keys).isdisjoint(expected), f"a different {what} must give different keys"


@pytest.mark.parametrize("bad", [2**64 - 1, 10**12, 2**64, -1])
@pytest.mark.parametrize("name", ["runs", "chunk_size"])
def test_counts_beyond_their_bound_are_value_errors(client: "distributed.Client", name: str, bad: int) -> None:
    bound = str(pylander._pylander.MAX_IN_MEMORY_RUNS)
    with pytest.raises(ValueError, match=rf"`{name}`.*\b{bound}\b"):
        pld.monte_carlo(client, **{"runs": 3, name: bad})
    with pytest.raises(ValueError, match=rf"`{name}`.*\b{bound}\b"):
        pld.chunk_bounds(**{"runs": 3, "chunk_size": 2, name: bad})


def test_threads_and_seed_beyond_their_bound_are_value_errors(client: "distributed.Client") -> None:
    for bad in (2**64, -1, pylander._pylander.MAX_THREADS + 1):
        with pytest.raises(ValueError, match=rf"`threads_per_task`.*\b{pylander._pylander.MAX_THREADS}\b"):
            pld.monte_carlo(client, runs=3, threads_per_task=bad)
    with pytest.raises(ValueError, match=r"`seed`.*18446744073709551615"):
        pld.monte_carlo(client, runs=3, seed=2**64)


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


def test_a_lost_worker_is_recomputed_without_losing_or_duplicating_runs(client: "distributed.Client") -> None:
    """Kill one of two worker processes mid-campaign: Dask recomputes its chunks (pure tasks with
    deterministic keys) and the result is still exactly the local campaign. The session's
    cluster restarts the killed process (its nanny) for the tests that follow.

    The campaign is 40 chunks of 50 runs, about a second per worker; the worker dies after
    0.2 s, while chunks are in flight (asserted)."""
    runs, seed = 2000, 5
    local = pylander.monte_carlo(runs=runs, seed=seed)
    client.wait_for_workers(2)
    victim, pid = sorted(client.run(os.getpid).items())[0]
    killed_at: list[float] = []

    def kill() -> None:
        time.sleep(0.2)
        os.kill(pid, signal.SIGKILL)
        killed_at.append(time.perf_counter())

    killer = threading.Thread(target=kill)
    try:
        killer.start()
        remote = pld.monte_carlo(client, runs=runs, seed=seed, chunk_size=50, threads_per_task=1)
        finished_at = time.perf_counter()
        killer.join()
        assert killed_at and killed_at[0] < finished_at, "the worker must die while the campaign runs"
        assert victim not in client.scheduler_info()["workers"], "the killed worker process is gone"
    finally:
        killer.join()
        client.wait_for_workers(2, timeout=120)
    assert_same_campaign(remote, local)
    np.testing.assert_array_equal(remote.runs["index"], np.arange(runs))
