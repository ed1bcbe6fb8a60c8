"""Measures a distributed campaign written to a directory (docs/performance.md): the client's
peak resident memory and the equality with the local campaign, run for run.

    python scripts/measure_dask_out.py RUNS [CHUNK_SIZE]

Starts a LocalCluster of two worker processes (one thread each), runs
``pylander.distributed.monte_carlo(client, runs=RUNS, seed=1, chunk_size=CHUNK_SIZE, out=DIR)``,
prints the wall time and the client's peak RSS (``ru_maxrss``), then compares every column with
the local campaign (``pylander.monte_carlo``; only for RUNS <= 200,000: it holds every record).
"""

from __future__ import annotations

import resource
import sys
import tempfile
import time

import numpy as np

import pylander
import pylander.distributed as pld


def main() -> None:
    import distributed

    runs = int(sys.argv[1])
    chunk = int(sys.argv[2]) if len(sys.argv) > 2 else 5000
    with tempfile.TemporaryDirectory() as out, distributed.LocalCluster(
        n_workers=2, processes=True, threads_per_worker=1, dashboard_address=":0", silence_logs=40
    ) as cluster, distributed.Client(cluster) as client:
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        t = time.perf_counter()
        stored = pld.monte_carlo(client, runs=runs, seed=1, chunk_size=chunk, threads_per_task=1, out=out)
        wall = time.perf_counter() - t
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        print(f"{runs} runs, chunk {chunk}: {wall:.1f} s, {runs / wall:.0f} runs/s; "
              f"client peak RSS {before / 1024:.1f} MB before, {peak / 1024:.1f} MB after")
        if runs <= 200_000:
            local = pylander.monte_carlo(runs=runs, seed=1, threads=2)
            a, b = local.runs, stored.runs
            for col in pylander.RUN_COLUMNS:
                if a[col].dtype.kind == "f":
                    np.testing.assert_array_equal(a[col], b[col], err_msg=col)
                else:
                    assert [str(x) for x in a[col]] == [str(x) for x in b[col]], col
            print("equal to the local campaign, run for run, in every column")


if __name__ == "__main__":
    main()
