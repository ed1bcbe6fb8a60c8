"""Constants and helpers shared by the tests (importable: pytest puts tests/ on sys.path)."""

from __future__ import annotations

import importlib
import math
import os
from types import ModuleType

import pytest

CLI_RUNS = 20
CLI_SEED = 3


def same(a: object, b: object) -> bool:
    """Equality with NaN == NaN, recursively through dicts and lists."""
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return a == b


def in_ci() -> bool:
    """True when running in CI (``CI`` set to anything but empty, ``0``, ``false`` or ``no``)."""
    return os.environ.get("CI", "").strip().lower() not in ("", "0", "false", "no")


def require(module: str, extra: str = "test") -> ModuleType:
    """Imports an optional package a test needs.

    On a developer's machine a missing package skips the test (``pytest.importorskip``); in CI
    (:func:`in_ci`) every test must run, so a missing package fails the test (or the collection
    of its module, when called at module level) with a message naming the package and the extra
    of pyproject.toml that installs it.
    """
    if not in_ci():
        return pytest.importorskip(module)
    try:
        return importlib.import_module(module)
    except ImportError as e:
        pytest.fail(
            f"optional package `{module}` is required in CI (CI={os.environ.get('CI')!r}) but cannot be "
            f"imported ({e}): install it with `pip install \".[{extra}]\"` (or \".[test]\")",
            pytrace=False,
        )


def skip_or_fail(reason: str) -> None:
    """Skips on a developer's machine; fails in CI, where nothing may be skipped for lack of a tool."""
    if in_ci():
        pytest.fail(f"{reason} (a failure, not a skip, in CI)", pytrace=False)
    pytest.skip(reason)
