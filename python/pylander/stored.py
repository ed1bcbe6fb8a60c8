"""Campaigns stored in a directory: what ``montecarlo --out DIR`` (``--format csv|parquet``) and
``pylander.distributed.monte_carlo(..., out=DIR)`` write, opened by :func:`read_campaign`.

A campaign directory holds ``manifest.json`` (configuration, seed, run count, dispersion scale,
format), ``summary.json`` (the statistics; ``"complete": false`` for an interrupted campaign)
and the per-run table: ``runs.csv``, or ``runs.parquet/``, a Parquet data set of one file per
block or chunk (``part-<first run>.parquet``), read as one table by pandas, pyarrow or Dask.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from ._pylander import RUN_COLUMNS, Config, Run, simulate, verify_campaign

__all__ = ["StoredCampaign", "read_campaign"]


class StoredCampaign:
    """A campaign opened from its directory: the interface of :class:`pylander.Campaign`
    (``summary``, ``runs``, ``to_pandas()``, ``seed``, ``dispersion_scale``, ``config``,
    ``rerun(i)``, ``len()``), with the per-run table read from disk only when first asked for.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        summary_path = self.path / "summary.json"
        if not summary_path.exists():
            raise FileNotFoundError(f"{summary_path}: not a campaign directory (no summary.json)")
        if (self.path / "manifest.json").exists():
            # Damage (a truncated or changed runs file, a missing or altered part, a manifest or
            # checkpoint that does not parse) is a ValueError naming the file.
            self.verified: dict[str, int] | None = verify_campaign(str(self.path))
        else:
            self.verified = None
        self._summary: dict[str, Any] = json.loads(summary_path.read_text())
        manifest_path = self.path / "manifest.json"
        self.manifest: dict[str, Any] | None = (
            json.loads(manifest_path.read_text()) if manifest_path.exists() else None
        )
        fmt = self._summary.get("format") or (self.manifest or {}).get("format")
        if fmt is None:
            fmt = "parquet" if (self.path / "runs.parquet").exists() else "csv"
        self.format: str = fmt
        self._frame: Any = None

    @property
    def summary(self) -> dict[str, Any]:
        """Statistics: the content of ``summary.json``."""
        return self._summary

    def summary_json(self) -> str:
        """``summary.json`` as written."""
        return (self.path / "summary.json").read_text()

    @property
    def complete(self) -> bool:
        """Whether every run of the campaign is in the directory (``False``: interrupted)."""
        return bool(self._summary.get("complete", True))

    @property
    def seed(self) -> int:
        """Campaign seed."""
        return int(self._summary["seed"])

    @property
    def dispersion_scale(self) -> float:
        """Dispersion scale factor."""
        return float(self._summary["dispersion_scale"])

    @property
    def error_scale(self) -> float:
        """Error-model scale factor the campaign was flown with (``summary.json``, or the
        manifest; 1 for a directory that records none)."""
        recorded = self._summary.get("error_scale", (self.manifest or {}).get("error_scale", 1.0))
        return float(recorded)

    @property
    def config(self) -> Config:
        """The configuration of the campaign (from ``manifest.json``; the defaults without one)."""
        if self.manifest is None:
            return Config()
        return Config.from_json(json.dumps(self.manifest["config"]))

    def to_pandas(self) -> Any:
        """The per-run table as a pandas DataFrame (columns ``RUN_COLUMNS``, in run order)."""
        if self._frame is None:
            import pandas as pd

            if self.format == "parquet":
                frame = pd.read_parquet(self.path / "runs.parquet")
            else:
                # Floats are written in Rust's shortest round-trip form: parse them exactly
                # (pandas 3 does by default and deprecates the argument).
                exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
                frame = pd.read_csv(
                    self.path / "runs.csv",
                    keep_default_na=False,
                    na_values=[""],
                    dtype={c: str for c in ("failure", "failure_detail")},
                    **exact,
                )
                for name in ("failure", "failure_detail"):
                    frame[name] = frame[name].fillna("")
            frame = frame.sort_values("index", kind="stable").reset_index(drop=True)
            self._frame = frame
        return self._frame

    @property
    def runs(self) -> dict[str, np.ndarray]:
        """Per-run table as a dict of 1-D numpy columns (as :attr:`pylander.Campaign.runs`)."""
        frame = self.to_pandas()
        out: dict[str, np.ndarray] = {}
        for name in RUN_COLUMNS:
            col = frame[name]
            out[name] = col.to_numpy(dtype=float) if col.dtype.kind == "f" else col.to_numpy()
        return out

    def rerun(self, index: int, *, record: bool = True) -> Run:
        """Re-flies run ``index`` alone (with its history when ``record``), with every parameter
        the directory records: configuration, seed, dispersion and error scales."""
        runs = int(self._summary["runs"])
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < runs:
            raise ValueError(f"invalid argument `index` = {index!r}: must be an integer in [0, {runs - 1}]")
        return simulate(
            self.config,
            seed=self.seed,
            run_index=index,
            record=record,
            dispersion_scale=self.dispersion_scale,
            error_scale=self.error_scale,
        )

    def __len__(self) -> int:
        return int(self._summary["runs"])

    def __repr__(self) -> str:
        s = self._summary
        return (
            f"StoredCampaign({str(self.path)!r}, runs={s['runs']}, seed={s['seed']}, "
            f"soft_touchdowns={s['soft_touchdowns']}, format={self.format!r}, complete={self.complete})"
        )


def read_campaign(path: str | os.PathLike[str]) -> StoredCampaign:
    """Opens the campaign directory ``path`` (``runs.csv`` or ``runs.parquet``, ``summary.json``):
    the summary now, the per-run table when first used. The directory is verified first (what
    its checkpoint or chunk files commit, by length and CRC-32C): a damaged one is a
    ``ValueError`` naming the file. Parquet needs pyarrow (``pip install "pylander[parquet]"``)."""
    return StoredCampaign(path)
