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
import pandas as pd

from ._pylander import RUN_COLUMN_KINDS, RUN_COLUMNS, Campaign, Config, Run, verify_campaign
from ._pylander import simulate as _simulate

#: numpy dtype of each kind of runs.csv column (RUN_COLUMN_KINDS), as Parquet and in-memory
#: campaigns have them.
_CSV_DTYPES = {"float": "float64", "int": "int64", "bool": "bool", "text": "object"}
"""(Text is read as ``object``, then made pandas' own text column, null where empty.)"""

__all__ = ["StoredCampaign", "read_campaign", "simulate"]


class StoredCampaign:
    """A campaign opened from its directory: the interface of :class:`pylander.Campaign`
    (``summary``, ``runs``, ``to_pandas()``, ``seed``, ``dispersion_scale``, ``config``,
    ``rerun(i)``, ``len()``), with the per-run table read from disk only when first asked for.
    """

    def __init__(self, path: str | os.PathLike[str]) -> None:
        self.path = Path(path)
        summary_path = self.path / "summary.json"
        manifest_path = self.path / "manifest.json"
        self.verified: dict[str, Any] | None = None
        if manifest_path.exists():
            # Damage (a file whose checksum does not match, a summary of another campaign, a
            # truncated or changed runs file, a missing, altered or stray part, runs that nothing
            # commits) is a ValueError naming the file.
            self.verified = verify_campaign(str(self.path))
            if self.verified["busy"]:
                raise ValueError(
                    f"{self.path}: being written by a campaign now (its lock {self.path / '.lock'} is "
                    "held): open it once the campaign has ended"
                )
        if not summary_path.exists():
            why = " (the campaign did not finish: `montecarlo --resume` completes it)" if self.verified else ""
            raise FileNotFoundError(f"{summary_path}: not a campaign directory (no summary.json){why}")
        self._summary: dict[str, Any] = json.loads(summary_path.read_text())
        self.manifest: dict[str, Any] | None = (
            json.loads(manifest_path.read_text()) if self.verified is not None else None
        )
        fmt = (self.manifest or {}).get("format") or self._summary.get("format")
        if fmt is None:
            fmt = "parquet" if (self.path / "runs.parquet").exists() else "csv"
        self.format: str = fmt
        self._frame: Any = None

    def _recorded(self, name: str, default: Any = None) -> Any:
        """What the checked manifest records (``seed``, a scale), else ``summary.json``'s."""
        if self.verified is not None:
            return self.verified[name]
        return self._summary.get(name, default)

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
        """Campaign seed (the checked manifest's; ``summary.json``'s in a directory without one)."""
        return int(self._recorded("seed"))

    @property
    def dispersion_scale(self) -> float:
        """Dispersion scale factor (the checked manifest's, as :attr:`seed`)."""
        return float(self._recorded("dispersion_scale"))

    @property
    def error_scale(self) -> float:
        """Error-model scale factor the campaign was flown with (the checked manifest's, as
        :attr:`seed`; 1 for a directory that records none)."""
        return float(self._recorded("error_scale", 1.0))

    @property
    def config(self) -> Config:
        """The configuration of the campaign (from ``manifest.json``; the defaults without one)."""
        if self.manifest is None:
            return Config()
        return Config.from_json(json.dumps(self.manifest["config"]))

    def to_pandas(self) -> pd.DataFrame:
        """The per-run table as a pandas DataFrame (columns ``RUN_COLUMNS``, in run order), with
        the same dtypes from runs.csv as from runs.parquet and :meth:`pylander.Campaign.to_pandas`:
        each column's kind (``RUN_COLUMN_KINDS``: float64 even where every value is a whole
        number, int64, bool, and pandas' text column, null where a run has no text, e.g. the
        ``failure`` of a soft touchdown)."""
        if self._frame is None:
            if self.format == "parquet":
                frame = pd.read_parquet(self.path / "runs.parquet")
            else:
                # Floats are written in Rust's shortest round-trip form: parse them exactly
                # (pandas 3 does by default and deprecates the argument).
                exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
                header = (self.path / "runs.csv").open(encoding="utf-8").readline().rstrip("\n").split(",")
                frame = pd.read_csv(
                    self.path / "runs.csv",
                    keep_default_na=False,
                    na_values=[""],
                    dtype={c: _CSV_DTYPES[RUN_COLUMN_KINDS[c]] for c in header if RUN_COLUMN_KINDS.get(c) in ("float", "text")},
                    **exact,
                )
            for name, kind in RUN_COLUMN_KINDS.items():
                if name in frame.columns and kind == "text":
                    # Null where empty, in pandas' own text column (object with None in pandas 2,
                    # `str` with NaN in pandas 3), as the in-memory table and runs.parquet have it.
                    values = [None if v is None or v != v or v == "" else v for v in frame[name].astype(object)]
                    frame[name] = pd.Series(values, index=frame.index)
                elif name in frame.columns:
                    frame[name] = frame[name].astype(_CSV_DTYPES[kind])
            frame = frame.sort_values("index", kind="stable").reset_index(drop=True)
            self._check_rows(frame)
            self._frame = frame
        return self._frame

    def _check_rows(self, frame: pd.DataFrame) -> None:
        """``ValueError`` naming the runs file when its rows are not runs 0..n-1 of the summary,
        each once (a row or a part that the directory does not commit)."""
        runs_file = self.path / ("runs.parquet" if self.format == "parquet" else "runs.csv")
        repeated = frame["index"][frame["index"].duplicated()]
        if len(repeated):
            raise ValueError(f"{runs_file}: run {int(repeated.iloc[0])} appears more than once")
        if len(frame) != int(self._summary["runs"]):
            raise ValueError(f"{runs_file}: holds {len(frame)} runs, its summary.json {self._summary['runs']}")

    @property
    def runs(self) -> dict[str, np.ndarray]:
        """Per-run table as a dict of 1-D numpy columns (as :attr:`pylander.Campaign.runs`)."""
        frame = self.to_pandas()
        out: dict[str, np.ndarray] = {}
        for name in (c for c in RUN_COLUMNS if c in frame.columns):  # a directory of an older build has fewer
            col = frame[name]
            if RUN_COLUMN_KINDS[name] == "text":
                out[name] = np.array(["" if v is None or v != v else str(v) for v in col], dtype=str)
            else:
                out[name] = col.to_numpy(dtype=float) if col.dtype.kind == "f" else col.to_numpy()
        return out

    def rerun(self, index: int, *, record: bool = True, fsw_log: bool = True) -> Run:
        """Re-flies run ``index`` alone, with every parameter the directory records
        (configuration, seed, dispersion and error scales, and ``--optimality``): the same
        descent as in the campaign, with its history when ``record`` and its flight software's
        log when ``fsw_log`` (both by default: ``plots.timeline(stored.rerun(i))`` draws)."""
        runs = int(self._summary["runs"])
        if isinstance(index, bool) or not isinstance(index, int) or not 0 <= index < runs:
            raise ValueError(f"invalid argument `index` = {index!r}: must be an integer in [0, {runs - 1}]")
        return _simulate(
            self.config,
            seed=self.seed,
            run_index=index,
            record=record,
            dispersion_scale=self.dispersion_scale,
            error_scale=self.error_scale,
            optimality=self._summary.get("optimality_gap") is not None,
            fsw_log=fsw_log,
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


def simulate(
    config: Config | Campaign | StoredCampaign | dict[str, Any] | str | os.PathLike[str] | None = None,
    *,
    seed: int | None = None,
    run_index: int | None = None,
    initial: dict[str, float] | None = None,
    record: bool = True,
    dispersion_scale: float | None = None,
    error_scale: float | None = None,
    optimality: bool = False,
    fsw_log: bool = False,
) -> Run:
    """Flies one descent (:func:`pylander._pylander.simulate`).

    ``simulate(seed=s, run_index=i)`` is run ``i`` of the campaign of seed ``s`` (defaults: seed
    1, run 0, scales 1); ``simulate(initial=d)`` flies from the start ``d``. ``config`` is a
    :class:`Config`, a partial dict, its JSON text, a TOML path or ``None`` (the defaults), or a
    campaign (:class:`pylander.Campaign`, :class:`StoredCampaign`): run ``run_index`` of that
    campaign, with every parameter it records (configuration, seed, dispersion and error
    scales); a ``seed`` or scale given with a campaign must be its own (``ValueError``
    otherwise). ``fsw_log=True`` also logs every call of the flight computer
    (:attr:`Run.fsw_log`, the CLI's ``--fsw-log``).
    """
    if isinstance(config, (Campaign, StoredCampaign)):
        recorded = {"seed": config.seed, "dispersion_scale": config.dispersion_scale, "error_scale": config.error_scale}
        for name, given in (("seed", seed), ("dispersion_scale", dispersion_scale), ("error_scale", error_scale)):
            if given is not None and given != recorded[name]:
                raise ValueError(
                    f"invalid argument `{name}` = {given!r}: the campaign was flown with {name} = {recorded[name]!r}"
                )
        seed, dispersion_scale, error_scale = config.seed, config.dispersion_scale, config.error_scale
        config = config.config
    return _simulate(
        config,
        seed=seed if seed is not None else 1,
        run_index=run_index if run_index is not None else 0,
        initial=initial,
        record=record,
        dispersion_scale=dispersion_scale if dispersion_scale is not None else 1.0,
        error_scale=error_scale if error_scale is not None else 1.0,
        optimality=optimality,
        fsw_log=fsw_log,
    )
