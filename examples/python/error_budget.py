"""The error model (docs/model.md §11): the reference budget of configs/error-budget.toml, flown
at 1x and 2x, with the failures counted by the envelope bound they miss.

    python examples/python/error_budget.py --runs 1000
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pylander

ROOT = Path(__file__).resolve().parents[2]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--config", type=Path, default=ROOT / "configs" / "error-budget.toml")
    args = parser.parse_args()

    # The file's truth sections ([navigation], [actuators], [mass_properties]) say what is wrong
    # with the sensors and the hardware; its other sections are what the flight software knows
    # of them (known delays, thrust estimation, knowledge margin, ...).
    budget = pylander.Config.from_toml(args.config)
    for scale in (1.0, 2.0):  # every error sigma and both engine delays times `scale`
        campaign = pylander.monte_carlo(budget, runs=args.runs, seed=1, error_scale=scale)
        s = campaign.summary
        lo, hi = s["success_ci95"]
        print(f"budget x{scale:g}: {s['soft_touchdowns']}/{s['runs']} soft, P(soft) in [{lo:.4f}, {hi:.4f}]"
              f", failures {s['failures_by_reason'] or 'none'}")
    # Each run's drawn errors are columns of the runs table (0 without an error model).
    df = campaign.to_pandas()
    print(df.filter(like="err_").describe().loc[["mean", "std"]].T.head(6).to_string())


if __name__ == "__main__":
    main()
