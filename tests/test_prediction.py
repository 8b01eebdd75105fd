"""Tests of auvlab.prediction: Wang's worked example, brute-force simulation, two forms agree."""

from __future__ import annotations

import numpy as np
import pytest

import auvlab as auv
from auvlab.exceptions import (
    ConfigurationError,
    DimensionError,
    NonFiniteError,
    SingularityError,
)

# --- Wang (2009), Example 1.2 / 1.3: x_m(k+1) = 0.8 x_m + 0.1 u, y = x_m, Np = 10, Nc = 4 ---------


@pytest.fixture
def wang() -> tuple[np.ndarray, np.ndarray]:
    Ae, Be, Ce = auv.augment_delta_u([[0.8]], [[0.1]], [[1.0]])
    return auv.prediction_matrices(Ae, Be, Ce, Np=10, Nc=4)


def test_wang_augmented_model() -> None:
    Ae, Be, Ce = auv.augment_delta_u([[0.8]], [[0.1]], [[1.0]])
    np.testing.assert_array_equal(Ae, [[0.8, 0.0], [0.8, 1.0]])
    np.testing.assert_array_equal(Be, [[0.1], [0.1]])
    np.testing.assert_array_equal(Ce, [[0.0, 1.0]])


def test_wang_example_phi_products(wang: tuple[np.ndarray, np.ndarray]) -> None:
    F, Phi = wang
    assert F.shape == (10, 2) and Phi.shape == (10, 4)
    # Wang (2009), Example 1.2: the first rows of ΦᵀΦ and ΦᵀF (4 digits)
    np.testing.assert_allclose((Phi.T @ Phi)[0], [1.1541, 1.0407, 0.9116, 0.7726], atol=5e-5)
    np.testing.assert_allclose((Phi.T @ F)[0], [9.2325, 3.2147], atol=5e-5)
    # F's y-column is all ones (C_e A_e^i [0; 1] = 1), so Φᵀ R_s starts with the same 3.2147
    np.testing.assert_allclose(F[:, 1], 1.0)
    np.testing.assert_allclose((Phi.T @ np.ones(10))[0], 3.2147, atol=5e-5)


@pytest.mark.parametrize(
    ("r_w", "expected"),
    [(0.0, [7.2, -6.4, 0.0, 0.0]), (10.0, [0.1269, 0.1034, 0.0829, 0.0650])],
)
def test_wang_example_delta_u(
    wang: tuple[np.ndarray, np.ndarray], r_w: float, expected: list[float]
) -> None:
    F, Phi = wang
    du = auv.unconstrained_delta_u(F, Phi, [0.1, 0.2], 1.0, r_w)
    np.testing.assert_allclose(du, expected, atol=5e-5)


def test_wang_example_gains(wang: tuple[np.ndarray, np.ndarray]) -> None:
    F, Phi = wang
    Ky, Kmpc = auv.receding_horizon_gains(F, Phi, 0.0, 1, 1)
    # r_w = 0: Δu(k) = 10 r − [8, 10] x_e, which gives 7.2 at x_e = [0.1, 0.2], r = 1
    np.testing.assert_allclose(Ky, [[10.0]], atol=1e-9)
    np.testing.assert_allclose(Kmpc, [[8.0, 10.0]], atol=1e-9)


# --- random MIMO models ---------------------------------------------------------------------------


def _random_model(
    rng: np.random.Generator, nx: int = 4, nu: int = 2, ny: int = 3
) -> tuple[np.ndarray, ...]:
    A = rng.normal(size=(nx, nx))
    A *= 1.05 / max(abs(np.linalg.eigvals(A)))  # slightly unstable: errors would grow
    return A, rng.normal(size=(nx, nu)), rng.normal(size=(ny, nx))


def _simulate(
    A: np.ndarray,
    B: np.ndarray,
    x0: np.ndarray,
    u_prev: np.ndarray,
    du: np.ndarray,
    Np: int,
    h: np.ndarray | None = None,
) -> np.ndarray:
    """Brute force x_{i+1} = A x_i + B u_i (+ h), u_i = u_{i-1} + Δu_i (Δu_i = 0 after Nc)."""
    nu = B.shape[1]
    moves = du.reshape(-1, nu)
    x, u, out = x0.copy(), u_prev.copy(), []
    for i in range(Np):
        if i < moves.shape[0]:
            u = u + moves[i]
        x = A @ x + B @ u + (0.0 if h is None else h)
        out.append(x)
    return np.array(out)  # (Np, nx)


@pytest.mark.parametrize(("Np", "Nc"), [(1, 1), (6, 6), (8, 3), (12, 1)])
def test_state_prediction_matches_simulation(rng: np.random.Generator, Np: int, Nc: int) -> None:
    A, B, _ = _random_model(rng)
    h = rng.normal(size=4)
    x0, u_prev, du = rng.normal(size=4), rng.normal(size=2), rng.normal(size=Nc * 2)
    pred = auv.state_prediction(A, B, Np, Nc, h=h)
    X = pred.Sx @ x0 + pred.Su @ u_prev + pred.Sdu @ du + pred.c
    expected = _simulate(A, B, x0, u_prev, du, Np, h)
    np.testing.assert_allclose(X.reshape(Np, 4), expected, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(pred.predict(x0, u_prev, du), expected.T, rtol=1e-11, atol=1e-11)
    np.testing.assert_allclose(pred.c, pred.Sh @ h, rtol=1e-12, atol=1e-12)
    assert (pred.Np, pred.Nc, pred.nx, pred.nu) == (Np, Nc, 4, 2)


def test_state_prediction_without_h_has_zero_affine_term(rng: np.random.Generator) -> None:
    A, B, _ = _random_model(rng)
    pred = auv.state_prediction(A, B, 5, 2)
    np.testing.assert_array_equal(pred.c, np.zeros(20))


def test_input_held_after_control_horizon(rng: np.random.Generator) -> None:
    A, B, _ = _random_model(rng)
    Np, Nc = 9, 3
    pred = auv.state_prediction(A, B, Np, Nc)
    # the first Nc moves give exactly the same prediction as Nc = Np with zero moves appended
    full = auv.state_prediction(A, B, Np, Np)
    np.testing.assert_allclose(pred.Sdu, full.Sdu[:, : Nc * 2], rtol=1e-12, atol=1e-12)
    # and the input really is constant after step Nc: the state increment obeys the held input
    du = rng.normal(size=Nc * 2)
    X = pred.predict(np.zeros(4), np.zeros(2), du)
    u_held = du.reshape(Nc, 2).sum(axis=0)
    for i in range(Nc, Np):
        np.testing.assert_allclose(X[:, i], A @ X[:, i - 1] + B @ u_held, rtol=1e-11, atol=1e-11)


def test_paper_eq14_blocks_are_F_power_times_G(rng: np.random.Generator) -> None:
    A, B, _ = _random_model(rng)
    pred = auv.state_prediction(A, B, 4, 4)
    # ∂X_{i+1}/∂u_i (the block just below the diagonal in u-coordinates) is F^(i-j) G
    S = pred.Sdu - np.hstack([pred.Sdu[:, 2:], np.zeros((16, 2))])  # Δu-to-u differencing
    np.testing.assert_allclose(S[12:16, 0:2], np.linalg.matrix_power(A, 3) @ B, atol=1e-12)
    np.testing.assert_allclose(S[4:8, 0:2], A @ B, atol=1e-12)
    np.testing.assert_allclose(pred.Sx[8:12], np.linalg.matrix_power(A, 3), atol=1e-12)


@pytest.mark.parametrize(("Np", "Nc"), [(1, 1), (7, 7), (10, 4)])
def test_prediction_matrices_match_simulation(rng: np.random.Generator, Np: int, Nc: int) -> None:
    A, B, C = _random_model(rng)
    Ae, Be, Ce = auv.augment_delta_u(A, B, C)
    F, Phi = auv.prediction_matrices(Ae, Be, Ce, Np, Nc)
    assert F.shape == (Np * 3, 7) and Phi.shape == (Np * 3, Nc * 2)
    xe, du = rng.normal(size=7), rng.normal(size=Nc * 2)
    # brute force through the augmented model, whose input is Δu (zero after Nc)
    x, ys = xe.copy(), []
    for i in range(Np):
        x = Ae @ x + Be @ (du[i * 2 : i * 2 + 2] if i < Nc else np.zeros(2))
        ys.append(Ce @ x)
    np.testing.assert_allclose(F @ xe + Phi @ du, np.concatenate(ys), rtol=1e-10, atol=1e-10)


def test_wang_and_paper_forms_predict_the_same_outputs(rng: np.random.Generator) -> None:
    A, B, C = _random_model(rng)
    Np, Nc = 10, 4
    # consistent data: x(k) = A x(k-1) + B u(k-1)
    x_prev, u_prev = rng.normal(size=4), rng.normal(size=2)
    x_k = A @ x_prev + B @ u_prev
    du = rng.normal(size=Nc * 2)
    Ae, Be, Ce = auv.augment_delta_u(A, B, C)
    F, Phi = auv.prediction_matrices(Ae, Be, Ce, Np, Nc)
    y_wang = F @ np.concatenate([x_k - x_prev, C @ x_k]) + Phi @ du
    pred = auv.state_prediction(A, B, Np, Nc)
    X = pred.predict(x_k, u_prev, du)  # (nx, Np)
    y_paper = (C @ X).T.ravel()  # time-major
    np.testing.assert_allclose(y_wang, y_paper, rtol=1e-10, atol=1e-10)


def test_receding_horizon_gains_reproduce_first_move(rng: np.random.Generator) -> None:
    A, B, C = _random_model(rng)
    Ae, Be, Ce = auv.augment_delta_u(A, B, C)
    F, Phi = auv.prediction_matrices(Ae, Be, Ce, 12, 5)
    xe, r = rng.normal(size=7), rng.normal(size=3)
    r_w = np.array([0.5, 2.0])  # per-input weights, repeated over the horizon
    du = auv.unconstrained_delta_u(F, Phi, xe, r, r_w, n_inputs=2)
    Ky, Kmpc = auv.receding_horizon_gains(F, Phi, r_w, 2, 3)
    assert Ky.shape == (2, 3) and Kmpc.shape == (2, 7)
    np.testing.assert_allclose(Ky @ r - Kmpc @ xe, du[:2], rtol=1e-10, atol=1e-10)
    # the optimum is a stationary point of the cost J = |R_s r − Y|² + ΔUᵀ R̄ ΔU
    Rbar = np.diag(np.tile(r_w, 5))
    grad = -Phi.T @ (np.tile(r, 12) - F @ xe - Phi @ du) + Rbar @ du
    np.testing.assert_allclose(grad, 0.0, atol=1e-9)


def test_unconstrained_delta_u_accepts_stacked_reference(
    wang: tuple[np.ndarray, np.ndarray],
) -> None:
    F, Phi = wang
    a = auv.unconstrained_delta_u(F, Phi, [0.1, 0.2], np.ones(10), 10.0)
    b = auv.unconstrained_delta_u(F, Phi, [0.1, 0.2], 1.0, np.full((4, 4), 0.0) + 10 * np.eye(4))
    np.testing.assert_allclose(a, b, rtol=1e-12)


# --- validation -----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"Np": 0}, ConfigurationError, "Np"),
        ({"Np": 3, "Nc": 4}, ConfigurationError, "Nc"),
        ({"Np": 3, "Nc": 0}, ConfigurationError, "Nc"),
        ({"Np": 2.5}, ConfigurationError, "Np"),
        ({"Np": True}, ConfigurationError, "Np"),
    ],
)
def test_horizon_validation(kwargs: dict[str, object], error: type, match: str) -> None:
    with pytest.raises(error, match=match):
        auv.state_prediction(np.eye(2), np.ones((2, 1)), **kwargs)
    Ae, Be, Ce = auv.augment_delta_u(np.eye(2), np.ones((2, 1)), np.ones((1, 2)))
    with pytest.raises(error, match=match):
        auv.prediction_matrices(Ae, Be, Ce, **kwargs)


def test_shape_and_finiteness_validation() -> None:
    with pytest.raises(DimensionError, match="^F:"):
        auv.state_prediction(np.ones((2, 3)), np.ones((2, 1)), 3)
    with pytest.raises(DimensionError, match="^G:"):
        auv.state_prediction(np.eye(2), np.ones((3, 1)), 3)
    with pytest.raises(DimensionError, match="h"):
        auv.state_prediction(np.eye(2), np.ones((2, 1)), 3, h=[1.0, 2.0, 3.0])
    with pytest.raises(NonFiniteError, match="^F:"):
        auv.state_prediction([[np.nan, 0], [0, 1]], np.ones((2, 1)), 3)
    h = np.zeros(2)  # float ndarrays take a short path that must check just as much
    with pytest.raises(NonFiniteError, match="^F:"):
        auv.state_prediction(np.array([[np.nan, 0], [0, 1]]), np.ones((2, 1)), 3, h=h)
    with pytest.raises(NonFiniteError, match="^G:"):
        auv.state_prediction(np.eye(2), np.array([[np.inf], [0]]), 3, h=h)
    with pytest.raises(NonFiniteError, match="h"):
        auv.state_prediction(np.eye(2), np.ones((2, 1)), 3, h=np.array([0.0, np.nan]))
    with pytest.raises(DimensionError, match="h"):
        auv.state_prediction(np.eye(2), np.ones((2, 1)), 3, h=np.zeros(3))
    with pytest.raises(DimensionError, match="C"):
        auv.augment_delta_u(np.eye(2), np.ones((2, 1)), np.ones((1, 3)))
    with pytest.raises(NonFiniteError, match="B"):
        auv.augment_delta_u(np.eye(2), [[np.inf], [0.0]], np.ones((1, 2)))


def test_delta_u_validation(wang: tuple[np.ndarray, np.ndarray]) -> None:
    F, Phi = wang
    with pytest.raises(DimensionError, match="x_e"):
        auv.unconstrained_delta_u(F, Phi, [0.1, 0.2, 0.3], 1.0, 1.0)
    with pytest.raises(DimensionError, match="r:"):
        auv.unconstrained_delta_u(F, Phi, [0.1, 0.2], np.ones(3), 1.0)
    with pytest.raises(DimensionError, match="r_w"):
        auv.unconstrained_delta_u(F, Phi, [0.1, 0.2], 1.0, np.ones(3))
    with pytest.raises(DimensionError, match="r_w"):
        auv.unconstrained_delta_u(F, Phi, [0.1, 0.2], 1.0, np.ones(3), n_inputs=1)
    with pytest.raises(DimensionError, match="n_inputs"):
        auv.unconstrained_delta_u(F, Phi, [0.1, 0.2], 1.0, 1.0, n_inputs=3)
    with pytest.raises(ConfigurationError, match="r_w"):
        auv.unconstrained_delta_u(F, Phi, [0.1, 0.2], 1.0, -1.0)
    with pytest.raises(DimensionError, match="Phi"):
        auv.unconstrained_delta_u(F, Phi[:5], [0.1, 0.2], 1.0, 1.0)
    with pytest.raises(DimensionError, match="n_inputs"):
        auv.receding_horizon_gains(F, Phi, 1.0, 3, 1)
    with pytest.raises(DimensionError, match="n_outputs"):
        auv.receding_horizon_gains(F, Phi, 1.0, 1, 3)


def test_singular_hessian_is_reported() -> None:
    # B = 0: Φ = 0, and with r_w = 0 the Hessian ΦᵀΦ + R̄ is singular
    Ae, Be, Ce = auv.augment_delta_u([[0.5]], [[0.0]], [[1.0]])
    F, Phi = auv.prediction_matrices(Ae, Be, Ce, 5, 2)
    with pytest.raises(SingularityError, match="r_w"):
        auv.unconstrained_delta_u(F, Phi, [0.0, 1.0], 1.0, 0.0)


@pytest.mark.parametrize(("Np", "Nc"), [(1, 1), (7, 3), (160, 10)])
def test_doubling_equals_the_step_by_step_recursion(Np: int, Nc: int) -> None:
    """The powers F^l [I, G, h] are built by doubling (state_prediction, move_prediction); the
    plain recursion P_{l+1} = F P_l on the AUV's discretized model gives the same Sx, Su, Sdu and
    c to 1e-12 relative, at (160, 10) too."""
    from auvlab.prediction import move_prediction

    x0, u0 = auv.trim(speed=1.0, depth=10.0)
    x0[auv.StateIdx.THETA] += 0.05  # away from trim: a non-zero drift h
    dm = auv.discretize(auv.linearize(None, x0, u0, inputs=["n", "delta_s"]), dt=0.25)
    F, G, h = dm.F, dm.G, dm.h
    nx, nu = G.shape
    P, Sx, Su, c = np.eye(nx), [], [], []
    acc_G, acc_h = np.zeros((nx, nu)), np.zeros(nx)
    for _ in range(Np):
        acc_G, acc_h = acc_G + P @ G, acc_h + P @ h  # Σ_{l<i} F^l G, Σ_{l<i} F^l h
        P = F @ P
        Sx.append(P)
        Su.append(acc_G)
        c.append(acc_h)
    Sdu = np.zeros((Np * nx, Nc * nu))
    for i in range(Np):
        for j in range(min(i + 1, Nc)):
            Sdu[i * nx : (i + 1) * nx, j * nu : (j + 1) * nu] = Su[i - j]
    pred = auv.state_prediction(F, G, Np, Nc, h)
    fast = move_prediction(F, G, h, Np, Nc)
    for got, want in [
        (pred.Sx, np.vstack(Sx)), (pred.Su, np.vstack(Su)), (pred.Sdu, Sdu), (fast[0], Sdu),
        (pred.c, np.concatenate(c)), (fast[1], np.concatenate(c)),
    ]:  # fmt: skip
        assert got.shape == want.shape
        assert np.abs(got - want).max() <= 1e-12 * np.abs(want).max()
