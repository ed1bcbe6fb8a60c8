"""The typed stubs match the extension module, and every public name has a docstring."""

from __future__ import annotations

import inspect
import subprocess
import sys

import pytest

import pylander
import pylander.distributed
import pylander.plots
from common import require


def test_stubtest() -> None:
    require("mypy")
    proc = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "pylander._pylander"], capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_py_typed_marker_is_shipped() -> None:
    from importlib.resources import files

    assert files("pylander").joinpath("py.typed").is_file()
    assert files("pylander").joinpath("_pylander.pyi").is_file()


def public(obj: object) -> list[tuple[str, object]]:
    names = getattr(obj, "__all__", None) or [n for n in dir(obj) if not n.startswith("_")]
    return [(n, getattr(obj, n)) for n in names if not n.startswith("__")]


@pytest.mark.parametrize("module", [pylander, pylander.distributed, pylander.plots])
def test_every_public_name_has_a_docstring(module: object) -> None:
    assert (module.__doc__ or "").strip()
    missing = []
    for name, obj in public(module):
        if not (inspect.isclass(obj) or callable(obj)):
            continue
        if not (obj.__doc__ or "").strip():
            missing.append(name)
        if inspect.isclass(obj):
            for attr, member in vars(obj).items():
                if attr.startswith("_"):
                    continue
                if not (getattr(member, "__doc__", None) or "").strip():
                    missing.append(f"{name}.{attr}")
    assert not missing, missing


def test_package_type_checks() -> None:
    """mypy over python/pylander (settings in pyproject.toml) finds no errors."""
    require("mypy")
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    proc = subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(root / "pyproject.toml"), str(root / "python" / "pylander")],
        capture_output=True, text=True, timeout=300, cwd=root,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
