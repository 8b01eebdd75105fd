"""The block-Toeplitz Hessian of the condensed QP equals the one matrix product it replaces."""

from __future__ import annotations

import numpy as np
import pytest

from auvlab.mpc import CondensedQPBuilder
from auvlab.mpc.qp import TOEPLITZ_MIN_MOVES, toeplitz_hessian
from auvlab.prediction import state_prediction


def stable_system(rng, nx=5, nu=2):
    F = rng.standard_normal((nx, nx))
    F *= 0.95 / max(abs(np.linalg.eigvals(F)))
    return F, rng.standard_normal((nx, nu))


@pytest.mark.parametrize(("Np", "Nc"), [(1, 1), (6, 6), (9, 4), (30, 30), (40, 7)])
def test_toeplitz_hessian_equals_the_explicit_product(rng, Np, Nc):
    F, G = stable_system(rng)
    S = state_prediction(F, G, Np, Nc).Sdu  # an independent construction of S
    k_idx = np.array([0, 2, 3])  # weighted states
    rows = (np.arange(Np)[:, None] * 5 + k_idx).reshape(-1)
    wQ, wP = rng.uniform(0.5, 2.0, 3), rng.uniform(0.5, 5.0, 3)
    W = np.concatenate([np.tile(wQ, Np - 1), wP])
    ref = S[rows].T @ (W[:, None] * S[rows])
    M = S[rows, :2].reshape(Np, 3, 2)
    H = toeplitz_hessian(M, wQ, wP, Nc)
    np.testing.assert_allclose(H, ref, rtol=0, atol=1e-12 * np.abs(ref).max())
    np.testing.assert_allclose(H, H.T, rtol=0, atol=1e-13 * np.abs(ref).max())


def test_builder_gives_the_same_qp_with_and_without_the_toeplitz_path(rng):
    Np, Nc, nx, nu = 80, 70, 5, 2
    assert Nc * nu >= TOEPLITZ_MIN_MOVES
    F, G = stable_system(rng, nx, nu)
    pred = state_prediction(F, G, Np, Nc, rng.standard_normal(nx))
    x0 = rng.standard_normal(nx)
    X_free = pred.Sx @ x0 + pred.c
    opts = dict(
        du_min=[-0.3, -0.1], du_max=[0.3, 0.1], u_min=[-2.0, -1.0], u_max=[2.0, 1.0],
        state_index=[1], x_min=[-1.0], x_max=[1.0], soft=True,
    )  # fmt: skip
    Q, R = [1.0, 0.0, 2.0, 0.5, 0.0], [0.1, 0.3]
    plain = CondensedQPBuilder(Np, Nc, Q, R, P=[3.0, 0.0, 1.0, 0.5, 0.0], **opts)
    ref = np.zeros(Np * nx)
    up = np.array([0.5, -0.2])
    a = plain.assemble(X_free, pred.Sdu, ref, up)
    b = plain.assemble(X_free, pred.Sdu, ref, up, toeplitz=True)
    np.testing.assert_allclose(b.P, a.P, rtol=0, atol=1e-11 * np.abs(a.P).max())
    np.testing.assert_allclose(b.q, a.q, rtol=0, atol=1e-11 * np.abs(a.q).max())
    assert b.constant == pytest.approx(a.constant, rel=1e-12)
    np.testing.assert_array_equal(b.G, a.G)
    np.testing.assert_array_equal(b.h, a.h)


def test_a_time_varying_s_keeps_the_explicit_product(rng):
    """Without toeplitz=True (e.g. the LTV MPC's time-varying S) the builder uses the product."""
    Np, Nc, nx, nu = 70, 65, 5, 2
    S = rng.standard_normal((Np * nx, Nc * nu))  # not block-Toeplitz
    b = CondensedQPBuilder(Np, Nc, [1.0, 0.0, 2.0, 0.5, 0.0], [0.1, 0.3])
    qp = b.assemble(np.zeros(Np * nx), S, np.zeros(Np * nx), np.zeros(nu))
    rows = (np.arange(Np)[:, None] * nx + np.array([0, 2, 3])).reshape(-1)
    W = np.tile([1.0, 2.0, 0.5], Np)
    ref = 2.0 * (S[rows].T @ (W[:, None] * S[rows]) + np.diag(np.tile([0.1, 0.3], Nc)))
    np.testing.assert_allclose(qp.P, ref, rtol=0, atol=1e-10 * np.abs(ref).max())
