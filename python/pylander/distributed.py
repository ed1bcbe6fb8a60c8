"""Monte Carlo campaigns on a Dask ``distributed`` cluster.

The run indices ``0..runs`` are split into chunks of ``chunk_size``; each chunk is flown on a
worker by the native ``run_chunk`` (lander_sim::run_range, multi-threaded, GIL released) and
returned as bytes; the chunks are gathered in run order and summarised by lander_sim's own
statistics. Run ``i`` always draws its start from stream ``i`` of the seed, so the result is the
same as :func:`pylander.monte_carlo` with the same seed, run for run, whatever the chunking or the
number of workers (only ``wall_time_s`` and ``runs_per_s`` of the summary differ).

Every chunk is a pure task with a deterministic key (:func:`chunk_keys`): the key of chunk
``start..end`` is ``pylander-chunk-<token>-<start>-<end>``, where ``<token>`` is the first 20 hex
digits of the SHA-256 of ``"<config JSON>|<seed>|<repr(float(dispersion_scale))>"`` (the JSON of
:meth:`Config.to_json`). The key depends only on what determines the chunk's records (not on
``threads_per_task``): if a worker is lost, Dask recomputes exactly its chunks, so no run is lost
or flown twice. The gathered indices are checked to be exactly ``0..runs``.

Bounds: ``runs`` and ``chunk_size`` are at most ``MAX_IN_MEMORY_RUNS`` (10,000,000: the whole
campaign is gathered in memory), ``threads_per_task`` at most ``MAX_THREADS``; beyond them, or
for negative values, ``ValueError`` naming the argument and the bound.

Campaigns of any size: ``out=DIR``
---------------------------------
With ``out=DIR``, each chunk's task writes its runs on the worker as
``DIR/runs.parquet/part-<start>.parquet`` (one Parquet file per chunk, written atomically) and
returns only its summary accumulator (a few kB, also kept as ``DIR/chunks/<start>-<end>.json``);
no record goes through the client, whose memory does not grow with ``runs``. The summary is
reduced from the accumulators in run order (counts, extremes and failures exact; means and
standard deviations equal the local campaign's within rounding) and written as
``DIR/summary.json``; the result is a :class:`pylander.stored.StoredCampaign` opened lazily from
DIR (:func:`pylander.read_campaign`). DIR is resumable: ``DIR/manifest.json`` records the
campaign, and calling again with the same arguments flies only the chunks without an
accumulator (a different campaign in DIR is a ``ValueError`` naming what differs). The workers
must share DIR's file system with each other and with the client. ``runs`` may then be up to
``MAX_RUNS``; a chunk is still held in a worker's memory (``chunk_size <= MAX_IN_MEMORY_RUNS``).

Needs ``pip install "pylander[dask]"`` (``dask[distributed]``), and pylander installed on every
worker.

Starting a cluster
------------------
On the head node::

    dask scheduler                      # listens on tcp://HEAD:8786, dashboard on :8787

On each compute node (one worker process per node, one task at a time; the chunk itself uses
all the node's cores through ``threads_per_task``)::

    dask worker tcp://HEAD:8786 --nworkers 1 --nthreads 1

Then, from Python::

    from distributed import Client
    import pylander, pylander.distributed

    client = Client("tcp://HEAD:8786")
    campaign = pylander.distributed.monte_carlo(client, runs=100_000, seed=1, chunk_size=1000)
    campaign.to_parquet("runs.parquet")

On one machine, ``distributed.LocalCluster(n_workers=2, processes=True, threads_per_worker=1)``
gives the same without any command.
"""

from __future__ import annotations

import hashlib
import os
import time
from typing import TYPE_CHECKING, Any

import numpy as np

from . import _pylander
from ._pylander import MAX_IN_MEMORY_RUNS, MAX_RUNS, MAX_THREADS, Campaign, Config
from .stored import StoredCampaign, read_campaign

if TYPE_CHECKING:  # pragma: no cover
    from distributed import Client

__all__ = ["monte_carlo", "chunk_bounds", "chunk_keys"]

_MAX_SEED = 2**64 - 1


def chunk_bounds(runs: int, chunk_size: int) -> list[tuple[int, int]]:
    """The ``(start, end)`` bounds of the chunks covering ``0..runs``.

    ``runs`` and ``chunk_size`` are in ``[1, MAX_IN_MEMORY_RUNS]`` (``ValueError`` otherwise).
    """
    runs = _check_int("runs", runs, 1, MAX_IN_MEMORY_RUNS, "MAX_IN_MEMORY_RUNS")
    chunk_size = _check_int("chunk_size", chunk_size, 1, MAX_IN_MEMORY_RUNS, "MAX_IN_MEMORY_RUNS")
    return [(s, min(s + chunk_size, runs)) for s in range(0, runs, chunk_size)]


def chunk_keys(
    config_json: str,
    seed: int,
    dispersion_scale: float,
    bounds: list[tuple[int, int]],
    error_scale: float = 1.0,
) -> list[str]:
    """The Dask task keys of the chunks ``bounds`` of a campaign (see the module documentation):
    equal for equal (configuration JSON, seed, scales, bounds), different when any differs. An
    error scale other than 1 is appended to the hashed text as ``|<repr(float(error_scale))>``."""
    text = f"{config_json}|{seed}|{float(dispersion_scale)!r}"
    if float(error_scale) != 1.0:
        text += f"|{float(error_scale)!r}"
    token = hashlib.sha256(text.encode()).hexdigest()[:20]
    return [f"pylander-chunk-{token}-{s}-{e}" for s, e in bounds]


def _run_chunk(
    config_json: str,
    seed: int,
    start: int,
    end: int,
    dispersion_scale: float,
    threads: int | None,
    error_scale: float = 1.0,
) -> bytes:
    """Task body: flies runs ``start..end`` on a worker (see :func:`pylander._pylander.run_chunk`)."""
    return _pylander.run_chunk(config_json, seed, start, end, dispersion_scale, threads, error_scale)


def _run_chunk_to_dir(
    config_json: str,
    seed: int,
    start: int,
    end: int,
    dispersion_scale: float,
    threads: int | None,
    out: str,
    error_scale: float = 1.0,
) -> bytes:
    """Task body with ``out=``: flies runs ``start..end`` on a worker into ``out`` and returns
    their summary accumulator (see :func:`pylander._pylander.run_chunk_to_dir`)."""
    return _pylander.run_chunk_to_dir(config_json, seed, start, end, dispersion_scale, threads, out, error_scale)


def _map_chunks(
    client: Client,
    task: Any,
    bounds: list[tuple[int, int]],
    keys: list[str],
    before: tuple[Any, ...],
    after: tuple[Any, ...],
) -> list[bytes]:
    """Runs ``task(*before, start, end, *after)`` for each chunk ``(start, end)`` of ``bounds`` on
    the cluster (pure tasks named ``keys``: a lost worker's chunks are recomputed, not
    duplicated) and gathers the results in the order of ``bounds``."""
    n = len(bounds)
    futures = client.map(
        task,
        *([value] * n for value in before),
        [s for s, _ in bounds],
        [e for _, e in bounds],
        *([value] * n for value in after),
        key=keys,
        pure=True,
    )
    try:
        return list(client.gather(futures))
    finally:
        del futures


def _check_int(name: str, value: object, minimum: int, maximum: int, bound: str) -> int:
    """``value`` if it is an int in ``[minimum, maximum]``; else ``TypeError`` / ``ValueError``
    naming the argument and the bound (``bound``: the bound's name, e.g. ``MAX_IN_MEMORY_RUNS``)."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise TypeError(f"argument `{name}` must be an int, not {type(value).__name__}")
    if not minimum <= value <= maximum:
        shown = str(value) if value.bit_length() <= 128 else f"an integer of {value.bit_length()} bits"
        raise ValueError(
            f"invalid argument `{name}` = {shown}: must be an integer in [{minimum}, {maximum}] ({bound})"
        )
    return value


def monte_carlo(
    client: Client,
    config: Config | dict[str, Any] | str | os.PathLike[str] | None = None,
    *,
    runs: int = 100,
    seed: int = 1,
    chunk_size: int = 1000,
    dispersion_scale: float = 1.0,
    threads_per_task: int | None = None,
    error_scale: float = 1.0,
    out: str | os.PathLike[str] | None = None,
) -> Campaign | StoredCampaign:
    """Runs a Monte Carlo campaign on the Dask cluster of ``client``.

    Equal to ``pylander.monte_carlo(config, runs=runs, seed=seed,
    dispersion_scale=dispersion_scale, error_scale=error_scale)`` run for run (the summary
    differs only in ``wall_time_s`` and ``runs_per_s``, measured here around the whole
    distributed run).

    ``chunk_size`` runs make one task; ``threads_per_task`` threads fly a task's runs on its
    worker (``None``: all the worker machine's cores). ``runs`` and ``chunk_size`` are at most
    ``MAX_IN_MEMORY_RUNS``, ``threads_per_task`` at most ``MAX_THREADS`` (``ValueError`` naming
    the argument and the bound beyond them).

    With ``out=DIR`` the chunks are written to DIR on the workers and the result is the campaign
    opened lazily from DIR (see the module documentation); ``runs`` may then be up to
    ``MAX_RUNS``.
    """
    cfg = _pylander.resolve_config(config)
    if out is not None:
        runs = _check_int("runs", runs, 1, MAX_RUNS, "MAX_RUNS")
    else:
        runs = _check_int("runs", runs, 1, MAX_IN_MEMORY_RUNS, "MAX_IN_MEMORY_RUNS: held in memory")
    seed = _check_int("seed", seed, 0, _MAX_SEED, "2^64 - 1")
    chunk_size = _check_int("chunk_size", chunk_size, 1, MAX_IN_MEMORY_RUNS, "MAX_IN_MEMORY_RUNS")
    if threads_per_task is not None:
        threads_per_task = _check_int("threads_per_task", threads_per_task, 1, MAX_THREADS, "MAX_THREADS")
    scale = float(dispersion_scale)
    if not (scale >= 0.0 and scale != float("inf")):
        raise ValueError(f"invalid argument `dispersion_scale` = {dispersion_scale}: must be finite and >= 0")
    errors = float(error_scale)
    if not (errors >= 0.0 and errors != float("inf")):
        raise ValueError(f"invalid argument `error_scale` = {error_scale}: must be finite and >= 0")
    config_json = cfg.to_json()
    if out is not None:
        return _monte_carlo_to_dir(client, config_json, runs, seed, chunk_size, scale, threads_per_task, out, errors)
    bounds = chunk_bounds(runs, chunk_size)
    keys = chunk_keys(config_json, seed, scale, bounds, errors)

    started = time.perf_counter()
    chunks = _map_chunks(client, _run_chunk, bounds, keys, (config_json, seed), (scale, threads_per_task, errors))
    wall = time.perf_counter() - started

    campaign = _pylander.summarize(config_json, seed, scale, chunks, wall, errors)
    indices = campaign.runs["index"]
    if len(indices) != runs or not np.array_equal(indices, np.arange(runs)):
        raise RuntimeError(f"distributed campaign returned {len(indices)} runs, expected exactly 0..{runs}")
    return campaign


def _monte_carlo_to_dir(
    client: Client,
    config_json: str,
    runs: int,
    seed: int,
    chunk_size: int,
    scale: float,
    threads_per_task: int | None,
    out: str | os.PathLike[str],
    errors: float = 1.0,
) -> StoredCampaign:
    """:func:`monte_carlo` with ``out``: chunks written on the workers, accumulators reduced here.

    The chunks are submitted in windows of a bounded number of tasks, so the client holds at
    most that many futures and accumulators at a time whatever ``runs`` is."""
    out_dir = os.path.abspath(os.fspath(out))
    # One campaign at a time writes a directory: a second client on it is a ValueError; each
    # chunk's part has a lock of its own on the workers (run_chunk_to_dir).
    lock = _pylander.lock_campaign_dir(out_dir)
    try:
        _pylander.prepare_campaign_dir(config_json, seed, runs, scale, chunk_size, out_dir, errors)
        # Keys as chunk_keys's, naming the directory too (the same campaign may go to two places).
        token = chunk_keys(config_json, seed, scale, [(0, 0)], errors)[0].rsplit("-", 2)[0]
        token += "-dir" + hashlib.sha256(out_dir.encode()).hexdigest()[:8]
        window = 256
        started = time.perf_counter()
        accumulators: list[bytes] = []
        merged: list[bytes] = []
        for w in range(0, runs, chunk_size * window):
            part = [(s, min(s + chunk_size, runs)) for s in range(w, min(w + chunk_size * window, runs), chunk_size)]
            accumulators.extend(_map_chunks(
                client, _run_chunk_to_dir, part, [f"{token}-{s}-{e}" for s, e in part], (config_json, seed),
                (scale, threads_per_task, out_dir, errors),
            ))
            # Fold the window's accumulators into one (in run order): constant memory on the client.
            merged = [_pylander.merge_accumulators(merged + accumulators)]
            accumulators = []
        wall = time.perf_counter() - started
        _pylander.finish_campaign_dir(out_dir, merged, wall)
    finally:
        lock.release()
    # Opened once the lock is released: read_campaign refuses a directory being written.
    return read_campaign(out_dir)
