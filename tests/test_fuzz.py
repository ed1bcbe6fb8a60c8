"""Fuzzing of the bindings' inputs (hypothesis): any Python value given to ``Config.from_dict`` and
to ``fly_batch`` (values of every type, NaN, infinities, integers beyond 64 bits, nested dicts,
unknown keys, arrays of any shape and dtype) gives a result or a clear error (``ValueError``,
``TypeError`` or ``KeyError``, with a message), never a Rust panic (pyo3's ``PanicException``, a
``BaseException`` that no ``except Exception`` catches) or a crash.

The examples are pinned (``derandomize``): the suite draws the same ones on every run. With
``PYLANDER_FUZZ_EXAMPLES=N`` (``scripts/soak.sh``) each property draws N fresh examples instead.
"""

from __future__ import annotations

import copy
import math
import os
from typing import Any

import numpy as np
import pandas as pd
import pytest

import pylander
from common import require

hypothesis = require("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

CLEAR_ERRORS = (ValueError, TypeError, KeyError)


def fuzz_settings(examples: int) -> settings:
    soak = os.environ.get("PYLANDER_FUZZ_EXAMPLES")
    return settings(
        max_examples=int(soak) if soak else examples,
        derandomize=not soak,
        database=None,
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


def assert_clear(e: BaseException) -> None:
    """The error is of a clear class and says something."""
    assert isinstance(e, CLEAR_ERRORS), f"{type(e).__name__}: {e}"
    assert str(e).strip(), f"{type(e).__name__} with no message"


# ---------------------------------------------------------------------------------------------
# Values


def _names(d: dict[str, Any]) -> list[str]:
    out: list[str] = []
    for k, v in d.items():
        out.append(k)
        if isinstance(v, dict):
            out += _names(v)
    return out


DEFAULT = pylander.Config().to_dict()
KNOWN = sorted(set(_names(DEFAULT)) | set(pylander.INITIAL_COLUMNS) | set(pylander.RUN_COLUMNS))

BIG_INTS = [2**63 - 1, 2**63, 2**64 - 1, 2**64, -(2**63) - 1, 2**200, -(2**1000)]
floats = st.one_of(
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([math.nan, math.inf, -math.inf, -0.0, 5e-324, 1.7976931348623157e308]),
)
ints = st.one_of(st.integers(min_value=-1000, max_value=1000), st.integers(), st.sampled_from(BIG_INTS))
numpy_scalars = st.one_of(
    floats.map(np.float64),
    st.floats(width=32).map(np.float32),
    st.integers(-(2**63), 2**63 - 1).map(np.int64),
    st.integers(0, 255).map(np.uint8),
    st.booleans().map(np.bool_),
)
leaves = st.one_of(
    st.none(),
    st.booleans(),
    ints,
    floats,
    st.text(max_size=8),
    st.binary(max_size=4),
    st.complex_numbers(allow_nan=True, allow_infinity=True),
    numpy_scalars,
    st.just(np.array([1.0, 2.0])),
    st.just(np.zeros((0,))),
    st.just(object()),
)
keys = st.one_of(
    st.sampled_from(KNOWN), st.text(max_size=10), st.integers(), st.none(), st.tuples(st.integers()), st.booleans()
)
values = st.recursive(
    leaves,
    lambda inner: st.one_of(
        st.lists(inner, max_size=3), st.tuples(inner, inner), st.dictionaries(keys, inner, max_size=4)
    ),
    max_leaves=10,
)


def _paths(d: dict[str, Any], prefix: tuple[str, ...] = ()) -> list[tuple[str, ...]]:
    out = []
    for k, v in d.items():
        out.append((*prefix, k))
        if isinstance(v, dict):
            out += _paths(v, (*prefix, k))
    return out


PATHS = _paths(DEFAULT)


@st.composite
def mutated_dicts(draw: st.DrawFn) -> dict[Any, Any]:
    """The default configuration's dict (or a few of its sections) with fields replaced by values
    of any type, deleted, moved under a new key, and unknown keys added."""
    d = copy.deepcopy(DEFAULT)
    if draw(st.booleans()):
        d = {k: d[k] for k in draw(st.lists(st.sampled_from(sorted(d)), max_size=4, unique=True))}
    for _ in range(draw(st.integers(1, 4))):
        path = draw(st.sampled_from(PATHS))
        parent: Any = d
        for k in path[:-1]:
            parent = parent.get(k) if isinstance(parent, dict) else None
        if not isinstance(parent, dict):
            continue
        op = draw(st.sampled_from(["replace", "delete", "nest", "add", "near"]))
        last = path[-1]
        if op == "replace":
            parent[last] = draw(values)
        elif op == "delete":
            parent.pop(last, None)
        elif op == "nest":
            parent[last] = {draw(keys): parent.get(last)}
        elif op == "add":
            parent[draw(keys)] = draw(values)
        elif isinstance(parent.get(last), float):
            # A value of the right type around the default, often out of its bound.
            parent[last] = parent[last] * draw(st.sampled_from([-1.0, 0.0, 0.5, 2.0, 1e6, 1e-6]))
    return d


# ---------------------------------------------------------------------------------------------
# Config.from_dict


def check_from_dict(d: Any) -> None:
    try:
        cfg = pylander.Config.from_dict(d)
    except CLEAR_ERRORS as e:
        assert_clear(e)
        return
    assert isinstance(cfg, pylander.Config)
    assert pylander.Config.from_dict(cfg.to_dict()) == cfg  # a valid configuration reads back


@fuzz_settings(400)
@given(values)
def test_from_dict_of_any_value_is_a_config_or_a_clear_error(d: Any) -> None:
    check_from_dict(d)


@fuzz_settings(400)
@given(mutated_dicts())
def test_from_dict_of_a_mutated_configuration_is_a_config_or_a_clear_error(d: dict[Any, Any]) -> None:
    check_from_dict(d)


@pytest.mark.parametrize(
    ("d", "error", "names"),
    [
        # Found by the fuzzing above: an int beyond a float's range was "must be a float, not
        # int", and an int field given a numpy array "an integer beyond 64 bits".
        ({"vehicle": {"thrust": 2**1100}}, ValueError, "vehicle.thrust"),
        ({"vehicle": {"thrust": math.nan}}, ValueError, "vehicle.thrust"),
        ({"vehicle": {"thrust": "high"}}, TypeError, "vehicle.thrust"),
        ({"phase_a": {"flat": {"max_iterations": 2**70}}}, ValueError, "phase_a.flat.max_iterations"),
        ({"phase_a": {"flat": {"max_iterations": np.array([1, 2])}}}, TypeError, "phase_a.flat.max_iterations"),
        ({"phase_a": {"flat": {"max_iterations": np.int64(50)}}}, None, ""),  # a numpy int is an int
        ({"vehicle": {"thurst": 1.0}}, ValueError, "thurst"),
        ({"vehicles": {}}, ValueError, "vehicles"),
        ({1: {}}, TypeError, "keys"),
        ({"vehicle": 3.0}, TypeError, "vehicle"),
    ],
)
def test_from_dict_names_what_is_wrong(d: dict[Any, Any], error: type[Exception] | None, names: str) -> None:
    if error is None:
        pylander.Config.from_dict(d)
        return
    with pytest.raises(error, match=names.replace(".", r"\.")):
        pylander.Config.from_dict(d)


# ---------------------------------------------------------------------------------------------
# fly_batch

NOMINAL = pylander.simulate(pylander.Config(), seed=1, run_index=0, dispersion_scale=0.0, record=False).initial
NOMINAL_ROW = [NOMINAL[k] for k in ("r", "xi", "v_r", "v_t", "psi", "psi_dot")]


def near_nominal(scale: st.SearchStrategy[float]) -> st.SearchStrategy[list[float]]:
    """A start around the nominal one: each component times (1 + a draw)."""
    return st.lists(scale, min_size=6, max_size=6).map(lambda f: [x * (1 + e) for x, e in zip(NOMINAL_ROW, f)])


rows = st.one_of(
    near_nominal(st.floats(-1e-3, 1e-3)),
    near_nominal(st.sampled_from([0.0, -2.0, 1e3, -1e3, 1e300])),
    st.lists(floats, min_size=6, max_size=6),
)


@st.composite
def initial_states(draw: st.DrawFn) -> Any:
    """Starts as an (N, 6) array of any dtype, an array of any shape, nested lists, a dict or a
    DataFrame of columns (known, run-table or unknown), or any value."""
    kind = draw(st.sampled_from(["array", "shape", "list", "dict", "frame", "any"]))
    table = draw(st.lists(rows, min_size=0, max_size=3))
    if kind == "array":
        dtype = draw(st.sampled_from([np.float64, np.float32, np.int64, np.bool_, object, np.complex128, str]))
        try:
            with np.errstate(over="ignore", invalid="ignore"):
                return np.array(table, dtype=dtype).reshape(len(table), 6)
        except (ValueError, OverflowError, TypeError):
            return np.zeros((len(table), 6), dtype=dtype)
    if kind == "shape":
        shape = draw(st.lists(st.integers(0, 7), max_size=3))
        return np.full(shape, draw(floats))
    if kind == "list":
        return table if draw(st.booleans()) else [r[: draw(st.integers(0, 7))] for r in table]
    columns: dict[Any, Any] = {}
    names = st.one_of(st.sampled_from(pylander.INITIAL_COLUMNS), st.sampled_from(pylander.RUN_COLUMNS), keys)
    for name in draw(st.lists(names, max_size=4, unique_by=repr)):
        columns[name] = draw(st.one_of(st.lists(st.one_of(floats, leaves), max_size=3), leaves))
    if kind == "dict":
        return columns
    if kind == "frame":
        n = draw(st.integers(0, 3))
        data = {str(k): [NOMINAL[k[:-1]] if k[:-1] in NOMINAL else draw(floats) for _ in range(n)]
                for k in pylander.INITIAL_COLUMNS if draw(st.booleans())}
        return pd.DataFrame(data)
    return draw(values)


configs = st.one_of(
    st.none(), st.just(pylander.Config()), st.just(pylander.Config.paper_rules()), mutated_dicts(), values
)
threads = st.one_of(st.none(), st.sampled_from([1, 2, 0, -1, 1025, 2**64, 1.5, "2", True]))


@fuzz_settings(200)
@given(configs, initial_states(), threads)
def test_fly_batch_of_any_input_is_a_table_or_a_clear_error(config: Any, states: Any, threads: Any) -> None:
    try:
        runs = pylander.fly_batch(config, states, threads=threads)
    except OSError as e:
        # A str is a path to a TOML file: one that cannot be read is an OSError naming it.
        assert isinstance(config, str) and "cannot read configuration" in str(e), e
        return
    except CLEAR_ERRORS as e:
        assert_clear(e)
        return
    assert isinstance(runs, pd.DataFrame)
    assert list(runs.columns) == pylander.RUN_COLUMNS
    assert list(runs["index"]) == list(range(len(runs))) and len(runs) >= 1
    # Every run ends in a record: soft, or failed with its reason.
    assert (runs["success"] == runs["failure"].isna()).all()


@pytest.mark.parametrize(
    ("states", "match"),
    [
        # Found by the fuzzing above: these were pyo3's bare "'int' object is not an instance of
        # 'str'" and Python's "object of type 'float' has no len()".
        ({1: [1.75e6]}, r"column names of initial_states must be str"),
        (pd.DataFrame({1: [1.75e6]}), r"column names of initial_states must be str"),
        ({"r0": 1.75e6}, r"column `r0` of initial_states must be a sequence of floats, not float"),
        ({"r0": np.array(1.75e6)}, r"column `r0` of initial_states must be a sequence of floats, not .*ndarray"),
    ],
)
def test_fly_batch_names_a_bad_column(states: Any, match: str) -> None:
    with pytest.raises(TypeError, match=match):
        pylander.fly_batch(None, states)
