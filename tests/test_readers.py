"""What the project writes, opened by the readers its users have: a campaign's runs.parquet by
DuckDB and by polars, equal to the runs.csv of the same campaign column by column, and the
report page in a real browser (headless Chromium).

CSV and Parquet differ in what a cell can say, and the comparison states it:

- a float column is float64 in Parquet, null where the run has no value (a failed run has no
  touchdown); in CSV that null is an empty cell, and the column's type is not in the file (a
  column with no value at all, or with whole numbers only, reads as text or as an integer when
  a reader guesses), so the CSV is read with the Parquet file's types;
- an integer column (index, counts) is int64 and a flag (success) boolean in both, never null;
- a text column (failure, failure_detail, missed_bounds) is null where a run has no text (a
  soft touchdown's failure), in Parquet as in CSV (an empty cell, which DuckDB and polars read
  as null): a query for nulls finds the same runs in both.

Floats must be equal bit for bit (the CSV's decimals are shortest round-trip).
"""

from __future__ import annotations

import math
import struct
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

import pylander
from browser import Chromium
from common import require

ROOT = Path(__file__).resolve().parents[1]
# The error budget (the err_* columns vary), with a time limit near the median time of flight
# and a narrow tilt envelope: 13 of the 40 runs land soft, 20 stop at the time limit (no
# touchdown: nulls) and 7 crash (a touchdown outside the envelope, text in `failure`).
FAILING = """
[integrator]
time_limit = 377.0

[envelope]
tilt_max_deg = 0.1
"""
RUNS, SEED, DISPERSION = 40, 5, 3.0


def failing_config(directory: Path) -> Path:
    path = directory / "failing.toml"
    path.write_text((ROOT / "configs" / "error-budget.toml").read_text(encoding="utf-8") + FAILING, encoding="utf-8")
    return path


# The one type of each kind of column, in DuckDB's and polars' names (from the numpy dtypes of
# the in-memory campaign's table: float64, int64, bool, str).
DUCKDB_TYPE = {"f": "DOUBLE", "i": "BIGINT", "b": "BOOLEAN", "U": "VARCHAR", "O": "VARCHAR"}


@pytest.fixture(scope="module")
def kinds() -> dict[str, str]:
    """Each run column's kind (numpy dtype kind: f, i, b, or U/O for text), from the in-memory table."""
    runs = pylander.monte_carlo(runs=1, seed=1).runs
    assert list(runs) == pylander.RUN_COLUMNS
    return {name: ("U" if runs[name].dtype.kind in "UO" else runs[name].dtype.kind) for name in runs}


@pytest.fixture(scope="module", params=["cli", "python"])
def written(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """(runs.csv, a glob of the runs.parquet files) of one campaign, written by the CLI
    (``--format csv`` and ``--format parquet``, the Parquet a directory of parts) or by the
    Python package (``Campaign.to_csv`` / ``to_parquet``, one file)."""
    out = tmp_path_factory.mktemp(f"readers-{request.param}")
    config = failing_config(out)
    if request.param == "cli":
        exe = request.getfixturevalue("montecarlo_exe")
        args = [str(exe), "--config", str(config), "--runs", str(RUNS), "--seed", str(SEED), "--dispersion-scale",
                str(DISPERSION), "--quiet"]
        subprocess.run([*args, "--out", str(out / "csv")], check=True, timeout=600)
        subprocess.run([*args, "--format", "parquet", "--out", str(out / "pq")], check=True, timeout=600)
        parts = sorted((out / "pq" / "runs.parquet").glob("part-*.parquet"))
        assert parts, "the CLI wrote no part of runs.parquet"
        return out / "csv" / "runs.csv", str(out / "pq" / "runs.parquet" / "*.parquet")
    require("pyarrow", "parquet")
    campaign = pylander.monte_carlo(pylander.Config.from_toml(config), runs=RUNS, seed=SEED,
                                    dispersion_scale=DISPERSION)
    campaign.to_csv(out / "runs.csv")
    campaign.to_parquet(out / "runs.parquet")
    return out / "runs.csv", str(out / "runs.parquet")


def bits(x: Any) -> Any:
    """A float as its 64 bits (so -0.0 != 0.0 and NaN == NaN of the same payload); other values as they are."""
    return struct.pack("<d", x) if isinstance(x, float) else x


def assert_same_columns(parquet: dict[str, list[Any]], csv: dict[str, list[Any]], kinds: dict[str, str]) -> None:
    """Column by column: floats bit for bit with nulls in the same rows, integers and flags equal,
    text equal with nulls in the same rows (never an empty string)."""
    assert list(parquet) == list(csv) == pylander.RUN_COLUMNS
    for name, kind in kinds.items():
        p, c = parquet[name], csv[name]
        assert len(p) == len(c), name
        if kind == "U":
            assert "" not in p and "" not in c, f"{name}: an empty string, not null"
            assert p == c, name
        elif kind == "f":
            assert [bits(x) for x in p] == [bits(x) for x in c], name
            assert not any(isinstance(x, float) and math.isnan(x) for x in p), f"{name}: NaN, not null"
        else:
            assert None not in p and p == c, name


def assert_has_nulls_and_failures(parquet: dict[str, list[Any]]) -> None:
    """The campaign exercises what differs: soft runs (empty `failure`), crashes (a touchdown)
    and runs stopped at the time limit (null touchdown columns)."""
    assert parquet["index"] == list(range(RUNS))
    failure = parquet["failure"]
    assert {f: failure.count(f) for f in set(failure)} == {None: 13, "crash": 7, "time_limit": 20}
    assert [b is not None for b in parquet["missed_bounds"]] == [f == "crash" for f in failure]
    assert [v is None for v in parquet["v_r"]] == [f == "time_limit" for f in failure]
    assert all(x is None for x in parquet["optimality_gap"])  # no --optimality: a column of nulls


def test_duckdb_reads_runs_parquet_as_runs_csv(written: tuple[Path, str], kinds: dict[str, str]) -> None:
    duckdb = require("duckdb")
    csv_path, parquet_glob = written
    con = duckdb.connect()
    schema = con.execute(f"DESCRIBE SELECT * FROM read_parquet('{parquet_glob}')").fetchall()
    assert [(row[0], row[1]) for row in schema] == [(n, DUCKDB_TYPE[k]) for n, k in kinds.items()]
    columns = ", ".join(f"'{n}': '{DUCKDB_TYPE[k]}'" for n, k in kinds.items())

    def table(sql: str) -> dict[str, list[Any]]:
        rel = con.execute(sql)
        names = [d[0] for d in rel.description]
        rows = rel.fetchall()
        return {n: [r[i] for r in rows] for i, n in enumerate(names)}

    parquet = table(f"SELECT * FROM read_parquet('{parquet_glob}') ORDER BY index")
    csv = table(f"SELECT * FROM read_csv('{csv_path}', header = true, columns = {{{columns}}}) ORDER BY index")
    assert_has_nulls_and_failures(parquet)
    assert_same_columns(parquet, csv, kinds)


def test_polars_reads_runs_parquet_as_runs_csv(written: tuple[Path, str], kinds: dict[str, str]) -> None:
    pl = require("polars")
    csv_path, parquet_glob = written
    dtype = {"f": pl.Float64, "i": pl.Int64, "b": pl.Boolean, "U": pl.String}
    pq = pl.read_parquet(parquet_glob).sort("index")
    assert pq.schema == pl.Schema({n: dtype[k] for n, k in kinds.items()})
    csv = pl.read_csv(csv_path, schema=pq.schema).sort("index")
    parquet = {n: pq[n].to_list() for n in pq.columns}
    assert_has_nulls_and_failures(parquet)
    assert_same_columns(parquet, {n: csv[n].to_list() for n in csv.columns}, kinds)
    assert pq["v_r"].null_count() == 20 and csv["v_r"].null_count() == 20


# ---------------------------------------------------------------------------------------------
# The report page in a browser


@pytest.fixture(scope="module")
def report(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("report")
    proc = subprocess.run(
        [sys.executable, "-m", "pylander", "report", "--runs", "12", "--seed", "2", "--out", str(out),
         "--histories", "1", "--dpi", "40", "--robustness-runs", "20", "--capture-grid", "5", "--quiet"],
        capture_output=True, text=True, timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    return out / "report.html"


def test_the_report_loads_in_chromium_with_every_image_and_table(report: Path, browser: Chromium) -> None:
    browser.load(report.as_uri())
    images = browser.evaluate(
        "Array.from(document.images).map(i => ({src: i.getAttribute('src'), complete: i.complete,"
        " width: i.naturalWidth, height: i.naturalHeight, alt: i.alt}))"
    )
    pngs = sorted(p.name for p in report.parent.glob("*.png"))
    assert sorted(i["src"] for i in images) == pngs
    for i in images:
        assert i["complete"] and i["width"] > 0 and i["height"] > 0 and i["alt"], i
    tables = browser.evaluate(
        "Array.from(document.querySelectorAll('table')).map(t => ({rows: t.rows.length,"
        " cells: Array.from(t.querySelectorAll('td')).map(c => c.textContent.trim())}))"
    )
    assert len(tables) >= 4, tables  # touchdown statistics, sensitivity, robustness, capture region
    for t in tables:
        assert t["rows"] >= 2 and t["cells"] and all(t["cells"]), t
    assert browser.evaluate("document.title")
    assert browser.errors() == []


def test_the_browser_check_sees_a_broken_image_and_a_console_error(report: Path, browser: Chromium) -> None:
    """The checks above can fail: a copy of the page with one image missing and a script error
    shows both."""
    page = report.parent / "broken.html"
    html = report.read_text(encoding="utf-8")
    first = next(p.name for p in sorted(report.parent.glob("*.png")))
    page.write_text(html.replace(f'src="{first}"', 'src="missing.png"', 1).replace(
        "</body>", "<script>console.error('broken on purpose')</script></body>"), encoding="utf-8")
    browser.load(page.as_uri())
    widths = browser.evaluate("Array.from(document.images).map(i => i.naturalWidth)")
    assert 0 in widths and any(w > 0 for w in widths)
    errors = browser.errors()
    assert any("broken on purpose" in e for e in errors), errors
    assert any("missing.png" in e or "ERR_FILE_NOT_FOUND" in e for e in errors), errors
    assert len(widths) == len(list(report.parent.glob("*.png")))
