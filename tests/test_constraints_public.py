"""The public Table 2 constraint builders of auvlab.qp_builder (rate_bounds_per_step,
input_constraints, state_constraints): hand-worked values, the bounds evaluated on plans, and
agreement with the rows CondensedQPBuilder assembles."""

from __future__ import annotations

import numpy as np
import pytest

import auvlab as auv
from auvlab.exceptions import ConfigurationError, DimensionError, InfeasibleError, NonFiniteError

DEG = np.pi / 180.0


def test_rate_bounds_per_step_table2():
    lb, ub = auv.rate_bounds_per_step([40.0, 4.0 * DEG], 0.25, 3)
    np.testing.assert_allclose(ub, [10.0, DEG, 10.0, DEG, 10.0, DEG], rtol=1e-15)
    np.testing.assert_array_equal(lb, -ub)


def test_rate_bounds_per_step_unlimited_rate_and_scalar():
    lb, ub = auv.rate_bounds_per_step([np.inf, 2.0], 0.5, 2)
    assert ub.tolist() == [np.inf, 1.0, np.inf, 1.0]
    assert lb.tolist() == [-np.inf, -1.0, -np.inf, -1.0]
    _, ub1 = auv.rate_bounds_per_step(3.0, 0.1, 2)  # one input given as a scalar
    np.testing.assert_allclose(ub1, [0.3, 0.3], rtol=1e-15)


@pytest.mark.parametrize(
    ("args", "error", "needle"),
    [
        (([1.0, -1.0], 0.25, 2), ConfigurationError, "rate_per_s"),
        (([1.0, np.nan], 0.25, 2), ConfigurationError, "rate_per_s"),
        (([1.0], 0.0, 2), ConfigurationError, "dt"),
        (([1.0], 0.25, 0), ConfigurationError, "Nc"),
    ],
)
def test_rate_bounds_per_step_rejects(args, error, needle):
    with pytest.raises(error, match=needle):
        auv.rate_bounds_per_step(*args)


def test_input_constraints_by_hand():
    # u_(-1) = 1, 0 <= u <= 2, two moves: u_0 = 1 + d0, u_1 = 1 + d0 + d1
    G, h = auv.input_constraints([1.0], [0.0], [2.0], 2)
    np.testing.assert_array_equal(G, [[1, 0], [1, 1], [-1, 0], [-1, -1]])
    np.testing.assert_array_equal(h, [1, 1, 1, 1])


def test_input_constraints_one_sided_bounds_have_no_rows():
    G, h = auv.input_constraints([0.2, -0.1], [0.0, -np.inf], [np.inf, 0.5], 3)
    # rows: input 1 upper at steps 0, 1, 2; then input 0 lower at steps 0, 1, 2
    assert G.shape == (6, 6) and h.shape == (6,)
    np.testing.assert_allclose(h, [0.6, 0.6, 0.6, 0.2, 0.2, 0.2], rtol=1e-15)
    np.testing.assert_array_equal(G[2], [0, 1, 0, 1, 0, 1])
    np.testing.assert_array_equal(G[5], [-1, 0, -1, 0, -1, 0])


def test_input_constraints_evaluate_plans_like_the_bounds():
    rng = np.random.default_rng(3)
    u_prev, lo, hi, Nc = np.array([0.5, -0.2, 1.0]), -np.ones(3), np.ones(3) * 1.5, 4
    G, h = auv.input_constraints(u_prev, lo, hi, Nc)
    for _ in range(50):
        dU = rng.uniform(-0.6, 0.6, Nc * 3)
        plan = u_prev + np.cumsum(dU.reshape(Nc, 3), axis=0)
        inside = bool(np.all((plan >= lo) & (plan <= hi)))
        assert bool(np.all(G @ dU <= h + 1e-12)) == inside


@pytest.mark.parametrize(
    ("args", "error", "needle"),
    [
        (([0.0, 0.0], [0.0], [1.0, 1.0], 2), DimensionError, "u_min"),
        (([0.0], [1.0], [0.0], 2), InfeasibleError, "u_min"),
        (([np.nan], [0.0], [1.0], 2), NonFiniteError, "u_prev"),
        (([0.0], [np.nan], [1.0], 2), ConfigurationError, "u_min"),
        (([0.0], [0.0], [1.0], 0), ConfigurationError, "Nc"),
    ],
)
def test_input_constraints_rejects(args, error, needle):
    with pytest.raises(error, match=needle):
        auv.input_constraints(*args)


def test_state_constraints_by_hand():
    # nx = 2, Np = 2, Nc = 1; bound state 0 in [-1, 1]
    X_free = [0.5, 2.0, 0.7, 2.5]
    S = [[1.0], [0.0], [2.0], [1.0]]
    G, h = auv.state_constraints(X_free, S, 2, [0], [-1.0], [1.0])
    np.testing.assert_array_equal(G.ravel(), [1.0, 2.0, -1.0, -2.0])
    np.testing.assert_allclose(h, [0.5, 0.3, 1.5, 1.7], rtol=1e-15)


def test_state_constraints_evaluate_plans_like_the_bounds():
    rng = np.random.default_rng(5)
    nx, Np, Nc, nu = 4, 5, 2, 2
    X_free, S = rng.normal(size=Np * nx), rng.normal(size=(Np * nx, Nc * nu))
    idx, lo, hi = [3, 1], [-1.0, -np.inf], [np.inf, 1.5]
    G, h = auv.state_constraints(X_free, S, nx, idx, lo, hi)
    assert G.shape == (2 * Np, Nc * nu)
    for _ in range(50):
        dU = rng.normal(size=Nc * nu)
        X = (X_free + S @ dU).reshape(Np, nx)
        inside = bool(np.all(X[:, 3] >= -1.0) and np.all(X[:, 1] <= 1.5))
        assert bool(np.all(G @ dU <= h + 1e-12)) == inside


@pytest.mark.parametrize(
    ("args", "error", "needle"),
    [
        (([0.0] * 5, np.zeros((5, 1)), 2, [0], [0.0], [1.0]), DimensionError, "X_free"),
        (([0.0] * 4, np.zeros((3, 1)), 2, [0], [0.0], [1.0]), DimensionError, "S"),
        (([0.0] * 4, np.zeros((4, 1)), 2, [2], [0.0], [1.0]), ConfigurationError, "state_index"),
        (
            ([0.0] * 4, np.zeros((4, 1)), 2, [0, 0], [0, 0], [1, 1]),
            ConfigurationError,
            "state_index",
        ),
        (([0.0] * 4, np.zeros((4, 1)), 2, [0], [2.0], [1.0]), InfeasibleError, "x_min"),
    ],
)
def test_state_constraints_rejects(args, error, needle):
    with pytest.raises(error, match=needle):
        auv.state_constraints(*args)


@pytest.mark.parametrize("Nc", [3, 6])
def test_the_public_rows_are_the_builders_rows(Nc):
    """With scale="none" and u_(-1) inside its bounds, build_condensed_qp's G, h, lb, ub are the
    input rows, then the state rows, and the per-step rate bounds."""
    rng = np.random.default_rng(Nc)
    Np, nx, nu = 6, 4, 2
    X_free, S = rng.normal(size=Np * nx), rng.normal(size=(Np * nx, Nc * nu))
    u_prev, u_min, u_max = np.array([0.3, -0.2]), np.array([-1.0, -np.inf]), np.array([1.0, 2.0])
    rate, dt = np.array([0.4, 0.8]), 0.25
    idx, x_min, x_max = [2, 0], [-np.inf, -1.0], [1.5, 1.0]
    qp = auv.build_condensed_qp(
        X_free,
        S,
        np.zeros(nx),
        np.ones(nx),
        np.ones(nu),
        u_prev=u_prev,
        u_min=u_min,
        u_max=u_max,
        du_min=-rate * dt,
        du_max=rate * dt,
        state_index=idx,
        x_min=x_min,
        x_max=x_max,
        scale="none",
    )
    Gu, hu = auv.input_constraints(u_prev, u_min, u_max, Nc)
    Gx, hx = auv.state_constraints(X_free, S, nx, idx, x_min, x_max)
    lb, ub = auv.rate_bounds_per_step(rate, dt, Nc)
    np.testing.assert_allclose(qp.G, np.vstack([Gu, Gx]), rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(qp.h, np.concatenate([hu, hx]), rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(qp.lb, lb, rtol=1e-15)
    np.testing.assert_allclose(qp.ub, ub, rtol=1e-15)
