"""Which dispersion drives each touchdown output: rank correlations (Spearman, PRCC) and a tornado
chart, then P(soft) as the dispersions grow.

    python examples/python/sensitivity.py --runs 300 --out sensitivity-out
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import pylander
from pylander import analysis, plots


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", type=int, default=300)
    parser.add_argument("--out", type=Path, default=Path("sensitivity-out"))
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)

    campaign = pylander.monte_carlo(runs=args.runs, seed=1)
    # One row per (input, output): the drawn inputs (r0, v_r0, v_t0, psi0, rate0) against the
    # touchdown outputs, with 95% intervals by Fisher's z.
    sens = analysis.sensitivity(campaign)
    top = sens[sens.output == "phase_a_duration_s"].sort_values("prcc", key=abs, ascending=False)
    print("phase (a) duration, partial rank correlation with each input:")
    print(top[["input", "prcc", "prcc_lo", "prcc_hi"]].to_string(index=False))
    plots.tornado(sens).savefig(args.out / "tornado.png", dpi=80)

    # P(soft) with the dispersions at 0x, 1x and 2x the paper's (the same draws, scaled).
    rob = analysis.robustness(scales=[0, 1, 2], sources=["dispersions"], runs=args.runs)
    print(rob[["source", "scale", "soft", "runs", "p_soft", "p_lo", "p_hi"]].to_string(index=False))
    plots.robustness(rob).savefig(args.out / "robustness.png", dpi=80)
    print(f"wrote {args.out}/tornado.png, robustness.png")


if __name__ == "__main__":
    main()
