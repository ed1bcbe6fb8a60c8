"""Command line: ``python -m pylander report --runs N --seed S --out DIR``.

``report`` flies a Monte Carlo campaign, writes ``summary.json`` and ``runs.csv`` (the same files
as the Rust ``montecarlo`` CLI), re-flies the first few runs with their time histories and writes
the paper's figures as PNG (Agg backend):

- ``fig2_phase_a.png``, ``fig3_phase_b.png``, ``fig4_torque.png`` (first re-flown run),
  ``fig5_last_seconds.png``, ``touchdown_dispersion.png``.

Exit codes (as the Rust CLI): 0 done, 1 an output file or directory cannot be written (the
message names the path and the OS error), 2 bad arguments or configuration, 130 interrupted.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path


class OutputError(Exception):
    """An output file or directory of the report cannot be written (exit code 1)."""

    def __init__(self, path: Path, error: OSError) -> None:
        super().__init__(f"cannot write {path}: {error.strerror or error}")
        self.path = path
        self.error = error


def _write(path: Path, write: Callable[[], object]) -> None:
    """Runs ``write`` (which writes ``path``); an ``OSError`` becomes an :class:`OutputError`."""
    try:
        write()
    except OSError as e:
        raise OutputError(path, e) from e


def _report(args: argparse.Namespace) -> int:
    import matplotlib

    matplotlib.use("Agg")

    from . import Config, monte_carlo, plots

    cfg = Config.from_toml(args.config) if args.config else Config()
    campaign = monte_carlo(
        cfg,
        runs=args.runs,
        seed=args.seed,
        threads=args.threads,
        dispersion_scale=args.dispersion_scale,
        progress=not args.quiet,
    )
    out = Path(args.out)
    _write(out, lambda: out.mkdir(parents=True, exist_ok=True))
    _write(out / "summary.json", lambda: (out / "summary.json").write_text(campaign.summary_json()))
    _write(out / "runs.csv", lambda: campaign.to_csv(out / "runs.csv"))

    n = min(args.histories, len(campaign))
    # Each re-flight releases the GIL: fly them on a few threads.
    with ThreadPoolExecutor(max_workers=max(1, min(n, os.cpu_count() or 1))) as pool:
        reruns = list(pool.map(lambda i: campaign.rerun(i), range(n)))

    figures = {"touchdown_dispersion.png": plots.touchdown_dispersion(campaign)}
    if reruns:
        figures["fig2_phase_a.png"] = plots.phase_a(reruns)
        figures["fig3_phase_b.png"] = plots.phase_b(reruns)
        figures["fig4_torque.png"] = plots.torque(reruns[0])
        figures["fig5_last_seconds.png"] = plots.last_seconds(reruns, seconds=args.last_seconds)
    for name, fig in figures.items():
        _write(out / name, lambda: fig.savefig(out / name, dpi=args.dpi))

    if not args.quiet:
        s = campaign.summary
        td = s["touchdown"]
        print(f"{s['runs']} runs, seed {s['seed']}: {s['soft_touchdowns']} soft touchdowns")
        for key, unit in [("v_r", "m/s"), ("v_t_rel", "m/s"), ("tilt_deg", "deg"), ("rate_deg_s", "deg/s"),
                          ("time_of_flight_s", "s")]:
            st = td.get(key)
            if st:
                print(f"  {key:<17} mean {st['mean']:+.4g} {unit}, std {st['std']:.4g}")
        print(f"wrote {out}/summary.json, runs.csv and {len(figures)} figures")
    return 0


def _parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m pylander", description="Lunar descent GNC simulator.")
    sub = p.add_subparsers(dest="command", required=True)
    r = sub.add_parser("report", help="campaign report: summary.json, runs.csv and the paper's figures")
    r.add_argument("--runs", type=int, default=100, help="number of dispersed descents (default 100)")
    r.add_argument("--seed", type=int, default=1, help="campaign seed (default 1)")
    r.add_argument("--out", default="pylander-report", help="output directory (default pylander-report)")
    r.add_argument("--config", help="TOML configuration; absent fields take the default values")
    r.add_argument("--threads", type=int, default=None, help="worker threads (default: all cores)")
    r.add_argument("--dispersion-scale", type=float, default=1.0, help="scale on every dispersion")
    r.add_argument("--histories", type=int, default=10, help="runs re-flown for the time histories (default 10)")
    r.add_argument("--last-seconds", type=float, default=3.0, help="window of Fig. 5 (default 3 s)")
    r.add_argument("--dpi", type=int, default=120, help="resolution of the PNGs (default 120)")
    r.add_argument("--quiet", action="store_true", help="no progress bar and no summary on stdout")
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of ``python -m pylander`` (and the ``pylander`` script)."""
    args = _parser().parse_args(argv)
    if args.command == "report":
        if args.runs < 1:
            print("pylander: --runs must be >= 1", file=sys.stderr)
            return 2
        if args.histories < 0:
            print("pylander: --histories must be >= 0", file=sys.stderr)
            return 2
        try:
            return _report(args)
        except OutputError as e:
            print(f"pylander: {e}", file=sys.stderr)
            return 1
        except (ValueError, OSError) as e:  # bad arguments or configuration (e.g. --config unreadable)
            print(f"pylander: {e}", file=sys.stderr)
            return 2
        except KeyboardInterrupt:
            print("pylander: interrupted", file=sys.stderr)
            return 130
    return 2  # pragma: no cover


if __name__ == "__main__":
    sys.exit(main())
