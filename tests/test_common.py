"""The helpers of tests/common.py: in CI a missing optional package fails, elsewhere it skips."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import common
from common import in_ci, require, skip_or_fail

MISSING = "pylander_no_such_module_for_this_test"
TESTS = Path(__file__).resolve().parent


@pytest.mark.parametrize("value, expected", [
    ("true", True), ("1", True), ("yes", True), ("TRUE", True),
    ("", False), ("0", False), ("false", False), ("False", False), ("no", False), (None, False),
])
def test_in_ci(monkeypatch: pytest.MonkeyPatch, value: str | None, expected: bool) -> None:
    if value is None:
        monkeypatch.delenv("CI", raising=False)
    else:
        monkeypatch.setenv("CI", value)
    assert in_ci() is expected


def test_require_fails_in_ci(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CI", "true")
    with pytest.raises(BaseException) as e:
        require(MISSING, "dask")
    assert isinstance(e.value, pytest.fail.Exception), type(e.value)
    assert not isinstance(e.value, pytest.skip.Exception)
    message = str(e.value)
    assert MISSING in message and ".[dask]" in message and "CI" in message


@pytest.mark.parametrize("ci", [None, "", "false", "0"])
def test_require_skips_outside_ci(monkeypatch: pytest.MonkeyPatch, ci: str | None) -> None:
    if ci is None:
        monkeypatch.delenv("CI", raising=False)
    else:
        monkeypatch.setenv("CI", ci)
    with pytest.raises(pytest.skip.Exception, match=MISSING):
        require(MISSING, "dask")


@pytest.mark.parametrize("ci", [None, "true"])
def test_require_returns_an_installed_module(monkeypatch: pytest.MonkeyPatch, ci: str | None) -> None:
    if ci is None:
        monkeypatch.delenv("CI", raising=False)
    else:
        monkeypatch.setenv("CI", ci)
    import json

    assert require("json") is json


def test_skip_or_fail(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CI", "true")
    with pytest.raises(BaseException) as e:
        skip_or_fail("no montecarlo binary")
    assert isinstance(e.value, pytest.fail.Exception) and not isinstance(e.value, pytest.skip.Exception)
    assert "no montecarlo binary" in str(e.value)
    monkeypatch.setenv("CI", "false")
    with pytest.raises(pytest.skip.Exception, match="no montecarlo binary"):
        skip_or_fail("no montecarlo binary")


MODULE_LEVEL = f"""
from common import require
missing = require({MISSING!r}, "dask")

def test_never_reached():
    pass
"""


@pytest.mark.parametrize("ci, returncode, outcome", [("true", 2, "1 error"), ("", 0, "1 passed, 1 skipped")])
def test_a_module_level_require_in_a_real_pytest_run(
    tmp_path: Path, ci: str, returncode: int, outcome: str
) -> None:
    """End to end, as tests/test_distributed.py uses it: in CI the module is a collection error
    (pytest fails), elsewhere it is skipped (pytest passes)."""
    (tmp_path / "test_optional.py").write_text(MODULE_LEVEL)
    (tmp_path / "test_plain.py").write_text("def test_plain():\n    pass\n")
    env = dict(os.environ, CI=ci, PYTHONPATH=os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-rs", "-p", "no:cacheprovider", "."],
        capture_output=True, text=True, timeout=120, cwd=tmp_path, env=env,
    )
    out = proc.stdout + proc.stderr
    assert proc.returncode == returncode, out
    assert outcome in out and MISSING in out, out
    if ci:
        assert ".[dask]" in out and "SKIPPED" not in out, out


def test_common_is_the_one_helper() -> None:
    """No test calls pytest.importorskip directly: every optional package goes through require."""
    needle = "pytest." + "importorskip("  # spelled in two parts so that this file does not match
    offenders = [p.name for p in TESTS.glob("*.py") if p.name != "common.py" and needle in p.read_text()]
    assert offenders == [], offenders
    assert "importorskip" in Path(common.__file__).read_text()
