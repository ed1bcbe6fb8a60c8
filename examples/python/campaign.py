"""A Monte Carlo campaign of the paper's scenario from Python, with its figures.

    python examples/python/campaign.py --runs 100 --out campaign-out

Flies the campaign on every core, prints the paper's Table 1 beside it, and writes the touchdown
dispersion and the paper's Fig. 2 (phase (a) of the first runs) as PNG, with runs.csv.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only, no window

import pylander
from pylander import plots

# The paper's Table 1 (mean, std): v_r,f, v_t,R,f, psi_f error, psi'_f, t_f.
PAPER = {"v_r": (-0.603, 0.182), "v_t_rel": (1.14e-2, 5.86e-2), "tilt_deg": (-2.82e-3, 0.195),
         "rate_deg_s": (1.29e-2, 0.385), "time_of_flight_s": (378.3, 5.8)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=100)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--out", type=Path, default=Path("campaign-out"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    cfg = pylander.Config()  # this project's defaults; pylander.Config.paper_rules() for the paper's literal rules
    campaign = pylander.monte_carlo(cfg, runs=args.runs, seed=args.seed)
    s = campaign.summary  # the CLI's summary.json, as a dict
    lo, hi = s["success_ci95"]
    print(f"{s['soft_touchdowns']}/{s['runs']} soft touchdowns (95% Wilson interval [{lo:.3f}, {hi:.3f}])")
    print(f"{'quantity':18} {'mean':>10} {'paper':>10} {'std':>10} {'paper':>10}")
    for key, (mean, std) in PAPER.items():
        ours = s["touchdown"][key]
        print(f"{key:18} {ours['mean']:10.4f} {mean:10.4f} {ours['std']:10.4f} {std:10.4f}")

    campaign.to_pandas().to_csv(args.out / "runs.csv", index=False)  # the CLI's runs.csv columns
    plots.touchdown_dispersion(campaign).savefig(args.out / "touchdown.png", dpi=80)
    # Run i of the campaign re-flown alone, with its time history (the same bits as in the campaign).
    runs = [campaign.rerun(i) for i in range(min(5, args.runs))]
    plots.phase_a(runs).savefig(args.out / "fig2_phase_a.png", dpi=80)
    print(f"wrote {args.out}/runs.csv, touchdown.png, fig2_phase_a.png")


if __name__ == "__main__":
    main()
