"""A campaign on a Dask cluster: the same numbers, run for run, as the local campaign.

    python examples/python/dask_campaign.py --runs 2000
    python examples/python/dask_campaign.py --scheduler tcp://HEAD:8786 --runs 100000 --out /mnt/nfs/campaign

Without --scheduler it starts a local cluster of two single-threaded workers. With --out DIR the
workers write one Parquet file per chunk into DIR (a directory every worker sees) and the
campaign comes back read lazily from it; a second call with the same arguments resumes it.
Needs `pip install ".[dask,parquet]"`.
"""

from __future__ import annotations

import argparse

import numpy as np
from distributed import Client, LocalCluster

import pylander
import pylander.distributed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=2000)
    parser.add_argument("--chunk-size", type=int, default=500)
    parser.add_argument("--scheduler", help="address of a running scheduler (default: a local cluster)")
    parser.add_argument("--out", help="campaign directory the workers write (default: results through the client)")
    args = parser.parse_args()

    cluster = None if args.scheduler else LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                                       dashboard_address=":0", silence_logs=50)
    with Client(args.scheduler or cluster) as client:
        campaign = pylander.distributed.monte_carlo(client, runs=args.runs, seed=1, chunk_size=args.chunk_size,
                                                    out=args.out)
        s = campaign.summary
        print(f"{s['soft_touchdowns']}/{s['runs']} soft on the cluster, {s['runs_per_s']:.0f} runs/s")
    if cluster is not None:
        cluster.close()

    # The local campaign of the same seed gives the same records, run for run.
    local = pylander.monte_carlo(runs=args.runs, seed=1).to_pandas()
    remote = campaign.to_pandas()
    same = np.array_equal(local["v_r"].to_numpy(), remote["v_r"].to_numpy(), equal_nan=True)
    print("touchdown v_r equal to the local campaign's, run for run:", same)
    if not same:
        raise SystemExit(1)


if __name__ == "__main__":
    main()
