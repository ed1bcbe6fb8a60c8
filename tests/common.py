"""Constants and helpers shared by the tests (importable: pytest puts tests/ on sys.path)."""

from __future__ import annotations

import math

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
