"""The documentation is the code's: the generated references (scripts/gen_docs.py) match the
sources, the README's validation table is the pinned campaign, the README's quick start and every
example under examples/ run, and no document speaks of the history of the work."""

from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from decimal import Decimal
from pathlib import Path

import pytest

from common import require, skip_or_fail

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def test_generated_references_are_up_to_date(montecarlo_exe: Path) -> None:
    """docs/configuration.md and docs/outputs.md are what scripts/gen_docs.py makes of the Rust
    sources and of the binary's defaults and validation (a new key, bound or column fails this
    until `python3 scripts/gen_docs.py` is re-run)."""
    require("tomllib")  # scripts/gen_docs.py reads TOML with the standard library of Python 3.11+
    proc = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "gen_docs.py"), "--check", "--montecarlo", str(montecarlo_exe)],
        capture_output=True, text=True, timeout=300,
    )
    assert proc.returncode == 0, proc.stdout[-4000:] + proc.stderr


def test_the_configuration_reference_names_every_key_of_print_config(montecarlo_exe: Path) -> None:
    """Every key `montecarlo --print-config` writes has a row in docs/configuration.md, under its
    section (an independent check of the generator's walk over the structs)."""
    tomllib = require("tomllib")  # Python 3.11+
    text = subprocess.run([str(montecarlo_exe), "--print-config"], capture_output=True, text=True, check=True).stdout
    doc = (ROOT / "docs" / "configuration.md").read_text(encoding="utf-8")
    sections = {m.group(1): m.start() for m in re.finditer(r"^## \[([\w.]+)\]$", doc, re.M)}

    def walk(table: dict, path: str) -> None:
        for key, value in table.items():
            dotted = f"{path}.{key}" if path else key
            if isinstance(value, dict):
                assert dotted in sections, f"no section [{dotted}] in docs/configuration.md"
                walk(value, dotted)
            else:
                start = sections[path]
                end = min([p for p in sections.values() if p > start], default=len(doc))
                assert f"| `{key}` |" in doc[start:end], f"{dotted} has no row in docs/configuration.md"

    walk(tomllib.loads(text), "")


def _digits_agree(printed: str, value: float) -> bool:
    """`printed` is `value` to the digits it shows (half a unit of its last digit)."""
    d = Decimal(printed)
    return abs(d - Decimal(repr(value))) <= Decimal(5) * Decimal(10) ** (d.as_tuple().exponent - 1)


def test_the_readme_validation_table_is_the_pinned_campaign() -> None:
    """The README's "this project" rows are tests/data/pinned/campaign_100_seed1.json (which
    crates/lander-sim/tests/campaign.rs checks against a fresh campaign) to the digits shown."""
    pinned = json.loads((ROOT / "tests" / "data" / "pinned" / "campaign_100_seed1.json").read_text())
    text = README.read_text(encoding="utf-8")
    names = ["v_r", "v_t_rel", "tilt", "rate", "t_f"]
    for stat in ("mean", "std"):
        m = re.search(rf"^\| this project, {stat} \|(.*)\|\s*$", text, re.M)
        assert m, f"README.md has no `| this project, {stat} |` row"
        cells = [c.strip() for c in m.group(1).split("|")]
        assert len(cells) == len(names), cells
        for name, printed in zip(names, cells):
            value = pinned[f"{name} {stat}"]
            assert _digits_agree(printed, value), f"README {name} {stat}: {printed} against the pinned {value}"


def _readme_block(heading: str, lang: str) -> str:
    text = README.read_text(encoding="utf-8")
    m = re.search(rf"^#+ {re.escape(heading)}$(.*?)(?=^#+ )", text, re.M | re.S)
    assert m, f"README.md has no section `{heading}`"
    blocks = re.findall(rf"```{lang}\n(.*?)```", m.group(1), re.S)
    assert blocks, f"README.md section `{heading}` has no ```{lang} block"
    return "\n".join(blocks)


def test_the_readme_python_quick_start_runs(tmp_path: Path) -> None:
    """The README's Python quick start, as printed, in a fresh interpreter."""
    code = _readme_block("Quick start", "python")
    proc = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=300,
                          env={**os.environ, "MPLBACKEND": "Agg"})
    assert proc.returncode == 0, proc.stdout + proc.stderr


def _run_example(args: list[str], cwd: Path, timeout: float = 300) -> str:
    proc = subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "MPLBACKEND": "Agg"})
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc.stdout


def test_example_campaign(tmp_path: Path) -> None:
    out = _run_example([str(ROOT / "examples" / "python" / "campaign.py"), "--runs", "20", "--out", "o"], tmp_path)
    assert "20/20 soft touchdowns" in out, out
    for name in ("runs.csv", "touchdown.png", "fig2_phase_a.png"):
        assert (tmp_path / "o" / name).stat().st_size > 0


def test_example_sensitivity(tmp_path: Path) -> None:
    out = _run_example([str(ROOT / "examples" / "python" / "sensitivity.py"), "--runs", "40", "--out", "o"], tmp_path)
    assert "v_t0" in out and "dispersions" in out, out
    assert (tmp_path / "o" / "tornado.png").stat().st_size > 0
    assert (tmp_path / "o" / "robustness.png").stat().st_size > 0


def test_example_error_budget(tmp_path: Path) -> None:
    out = _run_example([str(ROOT / "examples" / "python" / "error_budget.py"), "--runs", "20"], tmp_path)
    assert "budget x1: " in out and "budget x2: " in out and "err_altitude_bias" in out, out


def test_example_dask_campaign(tmp_path: Path) -> None:
    require("distributed")
    out = _run_example([str(ROOT / "examples" / "python" / "dask_campaign.py"), "--runs", "40", "--chunk-size", "20"],
                       tmp_path)
    assert "equal to the local campaign's, run for run: True" in out, out


def test_example_c_program() -> None:
    """examples/c/replay.c against the C interface (the five vectors, the two recorded runs)."""
    if shutil.which(os.environ.get("CC", "cc")) is None or shutil.which("cargo") is None:
        skip_or_fail("a C compiler and cargo are needed for examples/c")
    proc = subprocess.run(["bash", str(ROOT / "examples" / "c" / "build.sh")], cwd=ROOT, capture_output=True, text=True,
                          timeout=1800)
    assert proc.returncode == 0, proc.stdout + proc.stderr


# The words of the history of the work, which belong in CHANGELOG.md and the commit messages.
PROCESS_WORDS = re.compile(
    "|".join(["issue [0-9]", "this branch", "stop [0-9]", "earlier (build|session)", "another engineer", "main's build"]),
    re.I,
)


def test_no_document_or_source_speaks_of_the_history_of_the_work() -> None:
    paths = [README, *sorted((ROOT / "docs").glob("*.md")), *sorted((ROOT / "configs").glob("*"))]
    for folder, pattern in [("crates", "**/*.rs"), ("python", "**/*.py"), ("python", "**/*.pyi"), ("scripts", "*"),
                            ("examples", "**/*"), ("tests", "*.py"), ("benches", "**/*.rs")]:
        paths += sorted((ROOT / folder).glob(pattern))
    found = []
    for path in paths:
        if not path.is_file() or path == Path(__file__).resolve() or "target" in path.parts:
            continue
        for n, line in enumerate(path.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if PROCESS_WORDS.search(line):
                found.append(f"{path.relative_to(ROOT)}:{n}: {line.strip()}")
    assert not found, "\n".join(found)


@pytest.mark.parametrize(
    "doc",
    ["configuration.md", "outputs.md", "results.md", "performance.md", "model.md", "python.md", "campaigns.md",
     "flight-software.md"],
)
def test_the_readme_links_each_document(doc: str) -> None:
    assert f"docs/{doc}" in README.read_text(encoding="utf-8"), f"README.md does not link docs/{doc}"


def test_no_file_cites_a_document_outside_the_repository() -> None:
    """The repository is read on its own: no tracked file cites the specification it was built
    from (its sections are docs/model.md's, cited as "model §n" or "docs/model.md §n")."""
    name = "SP" + "EC"  # spelled apart, so that this file does not cite it either
    pattern = re.compile(rf"\b{name}\b")
    files = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    citing = []
    for rel in files.split():
        path = ROOT / rel
        if path.suffix in {".png", ".parquet", ".a", ".so"} or not path.is_file():
            continue
        try:
            text = path.read_text(encoding="utf-8")
        except UnicodeDecodeError:
            continue
        citing += [f"{rel}:{i}" for i, line in enumerate(text.splitlines(), 1) if pattern.search(line)]
    assert not citing, citing


def test_the_layout_check_finds_a_circle_and_a_long_file(tmp_path: Path) -> None:
    """scripts/check_layout.py (a stage of scripts/test.sh, over this repository) on a small crate: two files that use each other (one inline, one by a
    `use` tree) and a file of 901 lines fail it; a child using its parent does not."""
    src = tmp_path / "crates" / "demo" / "src"
    (src / "a").mkdir(parents=True)
    (src / "lib.rs").write_text("pub mod a;\npub mod b;\npub mod c;\n")
    (src / "a.rs").write_text("mod child;\n// crate::c is only named in a comment\npub fn f() { crate::b::g() }\n")
    (src / "a" / "child.rs").write_text("use super::f;\n")
    (src / "b.rs").write_text("use crate::{a::{self, f}, c as other};\npub fn g() {}\n")
    (src / "c.rs").write_text("\n" * 901)
    script = ROOT / "scripts" / "check_layout.py"
    proc = subprocess.run([sys.executable, str(script), "--root", str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 1
    assert "import circle between a, b" in proc.stderr, proc.stderr
    assert "crates/demo/src/c.rs: 901 lines" in proc.stderr, proc.stderr
    (src / "b.rs").write_text("pub fn g() {}\n")
    (src / "c.rs").write_text("use crate::a::child;\n")
    proc = subprocess.run([sys.executable, str(script), "--root", str(tmp_path)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
