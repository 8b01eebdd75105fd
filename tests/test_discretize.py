"""Tests of auvlab.discretize: agreement with control.sample_system and with ODE integration."""

from __future__ import annotations

import control as ct
import numpy as np
import pytest
from scipy.integrate import solve_ivp

import auvlab as auv
from auvlab.exceptions import ConfigurationError, DimensionError, NonFiniteError


def _random_system(
    rng: np.random.Generator, nx: int, nu: int, kind: str
) -> tuple[np.ndarray, np.ndarray]:
    A = rng.normal(size=(nx, nx))
    eig = np.linalg.eigvals(A)
    if kind == "stable":
        A -= (max(eig.real) + 0.5) * np.eye(nx)
    elif kind == "unstable":
        A -= (max(eig.real) - 0.7) * np.eye(nx)
    elif kind == "singular":  # an integrator chain, like the AUV's position states
        A[:, 0] = 0.0
    return A, rng.normal(size=(nx, nu))


@pytest.mark.parametrize("kind", ["stable", "unstable", "singular"])
@pytest.mark.parametrize(
    ("nx", "nu", "dt"), [(1, 1, 0.1), (4, 2, 0.25), (12, 2, 0.25), (6, 3, 1.5)]
)
def test_matches_control_sample_system(
    rng: np.random.Generator, kind: str, nx: int, nu: int, dt: float
) -> None:
    A, B = _random_system(rng, nx, nu, kind)
    dm = auv.discretize(A, B, dt)
    sd = ct.sample_system(ct.ss(A, B, np.eye(nx), 0), dt, method="zoh")
    np.testing.assert_allclose(dm.F, sd.A, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(dm.G, sd.B, rtol=1e-10, atol=1e-10)
    np.testing.assert_array_equal(dm.h, np.zeros(nx))
    assert dm.dt == dt


@pytest.mark.parametrize("kind", ["stable", "unstable", "singular"])
def test_affine_term_matches_ode_integration(rng: np.random.Generator, kind: str) -> None:
    nx, nu, dt = 5, 2, 0.25
    A, B = _random_system(rng, nx, nu, kind)
    d, x0, u = rng.normal(size=nx), rng.normal(size=nx), rng.normal(size=nu)
    dm = auv.discretize(A, B, dt, drift=d)
    sol = solve_ivp(
        lambda t, x: A @ x + B @ u + d, (0.0, dt), x0, method="DOP853", rtol=1e-13, atol=1e-13
    )
    np.testing.assert_allclose(dm.step(x0, u), sol.y[:, -1], rtol=1e-10, atol=1e-10)
    # and h alone is the response to the drift from rest
    sol_h = solve_ivp(
        lambda t, x: A @ x + d, (0.0, dt), np.zeros(nx), method="DOP853", rtol=1e-13, atol=1e-14
    )
    np.testing.assert_allclose(dm.h, sol_h.y[:, -1], rtol=1e-10, atol=1e-11)


def test_affine_term_closed_form_for_invertible_A(rng: np.random.Generator) -> None:
    A, B = _random_system(rng, 4, 1, "stable")
    d = rng.normal(size=4)
    dm = auv.discretize(A, B, 0.3, drift=d)
    np.testing.assert_allclose(dm.h, np.linalg.solve(A, (dm.F - np.eye(4)) @ d), rtol=1e-10)
    np.testing.assert_allclose(dm.G, np.linalg.solve(A, (dm.F - np.eye(4)) @ B), rtol=1e-10)


def test_accepts_continuous_statespace(rng: np.random.Generator) -> None:
    A, B = _random_system(rng, 3, 2, "stable")
    C = rng.normal(size=(2, 3))
    sys = ct.ss(A, B, C, 0, states=["a", "b", "c"], inputs=["i1", "i2"], outputs=["o1", "o2"])
    dm = auv.discretize(sys, dt=0.2, drift=[1.0, 0.0, 0.0])
    ref = auv.discretize(A, B, 0.2, [1.0, 0.0, 0.0])
    np.testing.assert_allclose(dm.F, ref.F, rtol=1e-14)
    np.testing.assert_allclose(dm.h, ref.h, rtol=1e-14)
    np.testing.assert_array_equal(dm.C, C)
    assert dm.state_names == ("a", "b", "c") and dm.input_names == ("i1", "i2")
    sd = dm.to_statespace()
    assert sd.dt == 0.2 and sd.input_labels == ["i1", "i2"] and sd.output_labels == ["o1", "o2"]
    ref_sd = ct.sample_system(sys, 0.2, method="zoh")
    np.testing.assert_allclose(sd.B, ref_sd.B, rtol=1e-10, atol=1e-12)


def test_euler_is_first_order(rng: np.random.Generator) -> None:
    A, B = _random_system(rng, 4, 2, "stable")
    d = rng.normal(size=4)
    errors = []
    for dt in (0.1, 0.05):
        exact, euler = auv.discretize(A, B, dt, d), auv.euler_discretize(A, B, dt, d)
        np.testing.assert_allclose(euler.F, np.eye(4) + A * dt, rtol=1e-15)
        np.testing.assert_allclose(euler.G, B * dt, rtol=1e-15)
        errors.append(np.abs(exact.h - euler.h).max())
    assert 3.5 < errors[0] / errors[1] < 4.5  # local error O(Δt²)


@pytest.mark.parametrize("dt", [0.0, -0.25, float("nan"), None])
def test_bad_sample_time(dt: float | None) -> None:
    error = NonFiniteError if dt is not None and np.isnan(dt) else ConfigurationError
    with pytest.raises(error, match="dt"):
        auv.discretize(np.eye(2), np.ones((2, 1)), dt)


def test_bad_shapes_and_values() -> None:
    with pytest.raises(DimensionError, match="A"):
        auv.discretize(np.ones((2, 3)), np.ones((2, 1)), 0.1)
    with pytest.raises(DimensionError, match="B"):
        auv.discretize(np.eye(2), np.ones((3, 1)), 0.1)
    with pytest.raises(DimensionError, match="drift"):
        auv.discretize(np.eye(2), np.ones((2, 1)), 0.1, drift=[1.0, 2.0, 3.0])
    with pytest.raises(NonFiniteError, match="A"):
        auv.discretize([[np.nan, 0.0], [0.0, 1.0]], np.ones((2, 1)), 0.1)
    with pytest.raises(NonFiniteError, match="drift"):
        auv.discretize(np.eye(2), np.ones((2, 1)), 0.1, drift=[np.inf, 0.0])
    with pytest.raises(ConfigurationError, match="B"):
        auv.discretize(np.eye(2), dt=0.1)
    sysd = ct.ss(np.eye(2), np.ones((2, 1)), np.eye(2), 0, 0.1)
    with pytest.raises(ConfigurationError, match="continuous"):
        auv.discretize(sysd, dt=0.1)
    with pytest.raises(ConfigurationError, match="B"):
        auv.discretize(ct.ss(np.eye(2), np.ones((2, 1)), np.eye(2), 0), np.ones((2, 1)), 0.1)
