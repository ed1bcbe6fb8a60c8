"""Phase (a) flat guidance: solve_flat_guidance, FlatSolution, mean_thrust_acceleration."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import pylander

# Solved instances from an independent solver (tests/data/README.md says where they come from).
VECTORS = json.loads((Path(__file__).resolve().parent / "data" / "flat_guidance.json").read_text())["cases"]
PROBLEM_KEYS = ("x0", "vx0", "vy0", "g", "a", "x_f", "vy_f")


def problem(case: dict) -> dict:
    return {k: case[k] for k in PROBLEM_KEYS}


NOMINAL = problem(VECTORS[0])


@pytest.mark.parametrize("case", VECTORS, ids=[c["name"] for c in VECTORS])
def test_solves_the_reference_vectors(case: dict) -> None:
    sol = pylander.solve_flat_guidance(**problem(case))
    assert sol.lambda1 == pytest.approx(case["lambda1"], rel=1e-6)
    assert sol.lambda3 == pytest.approx(case["lambda3"], rel=1e-6, abs=1e-9)
    assert sol.t_go == pytest.approx(case["t_go"], rel=1e-8)
    assert isinstance(sol.iterations, int) and sol.iterations >= 0
    assert 0 <= sol.residual < 1e-6
    # The closed form reaches the targets at t_go.
    x, vx, vy = sol.state(sol.t_go)
    assert x == pytest.approx(case["x_f"], abs=1e-5)
    assert vx == pytest.approx(0.0, abs=1e-6)
    assert vy == pytest.approx(case["vy_f"], abs=1e-6)
    assert sol.problem == problem(case)


def test_theta_is_vectorised() -> None:
    sol = pylander.solve_flat_guidance(**NOMINAL)
    scalar = sol.theta(10.0)
    assert type(scalar) is float
    assert math.tan(scalar) == pytest.approx(sol.lambda3 - sol.lambda1 * 10.0, rel=1e-12)
    assert math.cos(scalar) < 0
    t = np.linspace(0.0, sol.t_go, 7)
    arr = sol.theta(t)
    assert isinstance(arr, np.ndarray) and arr.dtype == np.float64 and arr.shape == (7,)
    np.testing.assert_array_equal(arr, [sol.theta(float(x)) for x in t])
    np.testing.assert_array_equal(sol.theta(list(t)), arr)
    grid = sol.theta(t.reshape(7, 1) * np.ones((1, 3)))
    assert grid.shape == (7, 3)
    assert isinstance(sol.theta(np.float64(3.0)), float)
    assert isinstance(sol.theta(np.array(3.0)), np.ndarray)
    assert isinstance(sol.theta(3), float)


def test_theta_dot_is_the_derivative_of_theta() -> None:
    sol = pylander.solve_flat_guidance(**NOMINAL)
    t = np.array([0.0, 50.0, 250.0, 500.0])
    h = 1e-3
    numeric = (sol.theta(t + h) - sol.theta(t - h)) / (2 * h)
    np.testing.assert_allclose(sol.theta_dot(t), numeric, rtol=1e-6)
    s = sol.lambda3 - sol.lambda1 * 5.0
    assert sol.theta_dot(5.0) == pytest.approx(-sol.lambda1 / (1 + s * s), rel=1e-12)


def test_attitude_command_and_shift() -> None:
    sol = pylander.solve_flat_guidance(**NOMINAL)
    psi, psi_dot, psi_ddot = sol.attitude_command(20.0, xi_k=0.1)
    assert psi == pytest.approx(0.1 + math.pi / 2 - sol.theta(20.0), abs=1e-12)
    assert psi_dot == pytest.approx(-sol.theta_dot(20.0), rel=1e-12)
    assert math.isfinite(psi_ddot)
    arrays = sol.attitude_command(np.array([0.0, 1.0]))
    assert all(isinstance(a, np.ndarray) and a.shape == (2,) for a in arrays)
    assert sol.as_tuple() == (sol.lambda1, sol.lambda3, sol.t_go)
    l1, l3, t_go = sol.shifted(5.0)
    assert t_go == pytest.approx(sol.t_go - 5.0)
    assert "FlatSolution(" in repr(sol)


def test_warm_start_from_a_tuple_or_a_solution() -> None:
    cold = pylander.solve_flat_guidance(**NOMINAL)
    for guess in (cold, cold.as_tuple()):
        warm = pylander.solve_flat_guidance(**NOMINAL, guess=guess)
        assert warm.t_go == pytest.approx(cold.t_go, rel=1e-10)
        assert warm.iterations <= cold.iterations
    nxt = dict(NOMINAL, vx0=1.0)
    assert pylander.solve_flat_guidance(**nxt, guess=cold.shifted(0.0)).t_go > 0


@pytest.mark.parametrize(
    "change, name",
    [
        ({"x0": float("nan")}, "x0"),
        ({"vx0": float("inf")}, "vx0"),
        ({"vy0": float("nan")}, "vy0"),
        ({"g": -1.0}, "g"),
        ({"a": 0.0}, "a"),
        ({"x_f": float("nan")}, "x_f"),
        ({"vy_f": float("inf")}, "vy_f"),
    ],
)
def test_bad_input_names_the_argument(change: dict, name: str) -> None:
    with pytest.raises(ValueError, match=f"`{name}`"):
        pylander.solve_flat_guidance(**dict(NOMINAL, **change))


def test_bad_guess() -> None:
    with pytest.raises(ValueError, match="guess.t_go"):
        pylander.solve_flat_guidance(**NOMINAL, guess=(1e-3, 0.0, -5.0))
    with pytest.raises(ValueError, match="guess.lambda1"):
        pylander.solve_flat_guidance(**NOMINAL, guess=(float("nan"), 0.0, 100.0))
    with pytest.raises(TypeError, match="guess"):
        pylander.solve_flat_guidance(**NOMINAL, guess="warm")
    with pytest.raises(TypeError):
        pylander.solve_flat_guidance(**NOMINAL, guess=(1.0, 2.0))
    for bad in (0, -1, 2**32, 2**64):  # a ValueError naming the bound, not an OverflowError
        with pytest.raises(ValueError, match=r"`max_iterations`.*\[1, 4294967295\]"):
            pylander.solve_flat_guidance(**NOMINAL, max_iterations=bad)
    with pytest.raises(TypeError, match="max_iterations"):
        pylander.solve_flat_guidance(**NOMINAL, max_iterations=10.0)
    assert pylander.solve_flat_guidance(**NOMINAL, max_iterations=None).iterations >= 1


def test_no_convergence_raises_guidance_error() -> None:
    assert issubclass(pylander.GuidanceError, RuntimeError)
    assert pylander.GuidanceError is pylander._pylander.GuidanceError
    # Thrust weaker than gravity: no way to reach the hover point at rest.
    with pytest.raises(pylander.GuidanceError, match="converge|diverged"):
        pylander.solve_flat_guidance(**dict(NOMINAL, a=0.5))
    with pytest.raises(RuntimeError):
        pylander.solve_flat_guidance(**NOMINAL, max_iterations=1)


def test_mean_thrust_acceleration() -> None:
    a = pylander.mean_thrust_acceleration(4730.0, 1283.0, 3000.0, 5.0)
    n = 4730.0 / 1283.0
    assert a == pytest.approx(-(3000.0 / 5.0) * math.log(1 - n * 5.0 / 3000.0), rel=1e-13)
    assert a > n
    for kwargs, name in [
        (dict(thrust=0.0), "thrust"),
        (dict(mass=-1.0), "mass"),
        (dict(exhaust_velocity=float("nan")), "exhaust_velocity"),
        (dict(dt=0.0), "dt"),
        (dict(dt=1e4), "dt"),
    ]:
        args = dict(thrust=4730.0, mass=1283.0, exhaust_velocity=3000.0, dt=5.0, **{})
        args.update(kwargs)
        with pytest.raises(ValueError, match=f"`{name}`"):
            pylander.mean_thrust_acceleration(**args)
