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


def test_float_array_arguments_are_checked_like_any_other() -> None:
    """Float ndarrays take a short path; its checks must still reject what the general one does."""
    A, B, d = np.eye(2), np.ones((2, 1)), np.zeros(2)
    with pytest.raises(NonFiniteError, match="A"):
        auv.discretize(np.array([[np.nan, 0.0], [0.0, 1.0]]), B, 0.1, d)
    with pytest.raises(NonFiniteError, match="B"):
        auv.discretize(A, np.array([[np.inf], [0.0]]), 0.1, d)
    with pytest.raises(NonFiniteError, match="drift"):
        auv.discretize(A, B, 0.1, np.array([0.0, np.nan]))
    with pytest.raises(DimensionError, match="drift"):
        auv.discretize(A, B, 0.1, np.zeros(3))
    with pytest.raises(ConfigurationError, match="dt"):
        auv.discretize(A, B, np.float64(-0.1), d)
    with pytest.raises(NonFiniteError, match="dt"):
        auv.discretize(A, B, np.inf, d)
    ref = ct.sample_system(ct.ss(-A, B, np.eye(2), 0), np.float64(0.3), method="zoh")
    dm = auv.discretize(-A, B, np.float64(0.3), d)
    assert isinstance(dm.dt, float) and dm.dt == 0.3
    np.testing.assert_allclose(dm.F, ref.A, rtol=1e-13)
    np.testing.assert_allclose(dm.G, ref.B, rtol=1e-13)
    np.testing.assert_array_equal(dm.h, 0.0)


# --- the linearized AUV ---------------------------------------------------------------------------

_GENERIC = (
    auv.state_vector(
        x=3.0, y=-2.0, z=10.5, phi=0.05, theta=0.15, psi=0.4,
        u=0.6, v=0.05, w=0.08, p=0.01, q=0.03, r=-0.02,
    ),
    auv.input_vector(delta_r=-0.05, delta_s=0.1, delta_bp=0.02, delta_bs=-0.03, n=900.0),
)  # fmt: skip


def _paper_start() -> tuple[np.ndarray, np.ndarray]:
    """Slow and pitched (u = 0.5 m/s, θ = 10°), propeller at the 1 m/s trim: accelerating."""
    return auv.state_vector(z=10.0, theta=np.deg2rad(10.0), u=0.5), auv.trim(speed=1.0)[1]


@pytest.mark.parametrize("where", ["trim", "paper_start", "generic"])
def test_linearized_auv_matches_sample_system(where: str) -> None:
    x0, u0 = {"trim": auv.trim(), "paper_start": _paper_start(), "generic": _GENERIC}[where]
    lin = auv.linearize(None, x0, u0, inputs=["n", "delta_s"], outputs=["u", "theta", "z"])
    dm = auv.discretize(lin, dt=0.25)
    sd = ct.sample_system(lin.to_statespace(), 0.25, method="zoh")
    np.testing.assert_allclose(dm.F, sd.A, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(dm.G, sd.B, rtol=1e-10, atol=1e-12)
    # the AffineModel's drift, operating point, C and labels are carried over
    np.testing.assert_array_equal(dm.x0, x0)
    np.testing.assert_array_equal(dm.C, lin.C)
    assert dm.input_names == ("n", "delta_s") and dm.output_names == ("u", "theta", "z")
    np.testing.assert_allclose(dm.h, auv.discretize(lin.A, lin.B, 0.25, lin.drift).h, rtol=1e-15)
    assert dm.to_statespace().output_labels == ["u", "theta", "z"]
    positional = auv.discretize(lin, 0.25)  # the sample time may be given positionally
    np.testing.assert_array_equal(positional.F, dm.F)


@pytest.mark.parametrize("where", ["paper_start", "generic"])
@pytest.mark.parametrize("move", [False, True])
def test_one_step_prediction_with_h_matches_nonlinear_model(where: str, move: bool) -> None:
    """x_k + G ũ + h against solve_ivp of the nonlinear model over Δt = 0.25 s from x_k.

    Without h the linear model predicts that a non-equilibrium state does not move at all.
    Measured (max over the 12 states | over ν only):
      paper_start, ũ = 0: with h 3.8e-7, without 1.2e-1 (ratio 3e-6) | 3.8e-7 vs 2.8e-3 (1.4e-4)
      paper_start, ũ = (+10 RPM, +1°): 1.9e-6 vs 1.2e-1 (1.5e-5) | 1.9e-6 vs 2.8e-3 (6.9e-4)
      generic, ũ = 0: 1.5e-5 vs 1.4e-1 (1.1e-4) | 1.5e-5 vs 1.5e-2 (9.9e-4)
      generic, ũ = (+10 RPM, +1°): 1.5e-5 vs 1.4e-1 (1.1e-4) | 1.5e-5 vs 1.5e-2 (1.0e-3)
    """
    x0, u0 = _paper_start() if where == "paper_start" else _GENERIC
    dt = 0.25
    lin = auv.linearize(None, x0, u0, inputs=["n", "delta_s"])
    dm = auv.discretize(lin, dt=dt)
    du = np.array([10.0, np.deg2rad(1.0)]) if move else np.zeros(2)  # [n, delta_s]
    u_applied = u0.copy()
    u_applied[list(lin.input_indices)] += du
    sol = solve_ivp(
        lambda t, x: auv.state_derivative(x, u_applied),
        (0.0, dt),
        x0,
        method="DOP853",
        rtol=1e-12,
        atol=1e-12,
    )
    x_true = sol.y[:, -1]
    err_with = np.abs(x0 + dm.step(np.zeros(12), du) - x_true)
    err_without = np.abs(x0 + dm.G @ du - x_true)
    nu = slice(6, 12)
    assert err_with.max() < 3e-5
    assert err_without.max() > 0.1  # x moves ~0.12 m in 0.25 s
    assert err_with.max() < 1e-2 * err_without.max()
    assert err_with[nu].max() < 2e-2 * err_without[nu].max()


def test_zoh_core_matches_control_and_names_an_overflow(rng: np.random.Generator) -> None:
    """The unchecked core the controllers call each step: python-control's ZOH, and an
    overflowing exponential is refused with dt named (not NaN blocks handed on)."""
    from auvlab.discretization import zoh

    A, B = rng.standard_normal((4, 4)), rng.standard_normal((4, 2))
    F, G, h = zoh(A, B, 0.1, np.zeros(4))
    ref = ct.sample_system(ct.ss(A, B, np.eye(4), 0), 0.1, method="zoh")
    np.testing.assert_allclose(F, ref.A, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(G, ref.B, rtol=1e-12, atol=1e-13)
    assert not h.any()
    with pytest.raises(NonFiniteError, match="dt = 1000 s"):
        zoh(1e3 * np.eye(4), B, 1e3, np.zeros(4))
