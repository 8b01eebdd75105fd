"""Kinematics: R ∈ SO(3), J2 against the time derivative of Euler angles of a rotating body."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

import auvlab as auv
from auvlab.exceptions import DimensionError, NonFiniteError, SingularityError


def _elementary(axis: int, angle: float) -> np.ndarray:
    """Right-handed rotation by ``angle`` about body axis 0 (x), 1 (y) or 2 (z)."""
    c, s = np.cos(angle), np.sin(angle)
    if axis == 0:
        return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])
    if axis == 1:
        return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def _omega(t: float) -> np.ndarray:
    """A body angular velocity [rad/s] that changes with time."""
    return np.array([0.3 * np.sin(0.7 * t), 0.2 + 0.1 * np.cos(1.3 * t), -0.25 * np.sin(0.4 * t)])


def _euler_from_R(R: np.ndarray) -> np.ndarray:
    return np.array(
        [np.arctan2(R[2, 1], R[2, 2]), -np.arcsin(R[2, 0]), np.arctan2(R[1, 0], R[0, 0])]
    )


def _paper_J2(phi: float, theta: float) -> np.ndarray:
    """The paper's printed eq. (2), with its typo in row 3, column 2."""
    T = auv.euler_rate_matrix(phi, theta).copy()
    T[2, 1] = np.cos(phi) / np.cos(theta)
    return T


@pytest.fixture(scope="module")
def rotating_body() -> tuple[np.ndarray, np.ndarray]:
    """R(t) from Ṙ = R S(ω) integrated independently of the Euler-angle code."""
    R0 = auv.rotation_zyx(0.3, -0.2, 0.5)

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        R = y.reshape(3, 3)
        return (R @ auv.skew(_omega(t))).ravel()

    t = np.linspace(0.0, 4.0, 401)
    sol = solve_ivp(rhs, (0, 4), R0.ravel(), t_eval=t, rtol=1e-12, atol=1e-13, method="DOP853")
    return t, sol.y.T.reshape(-1, 3, 3)


@pytest.mark.parametrize("angles", [(0.1, 0.2, 0.3), (-1.2, 1.4, -3.0), (3.0, -0.7, 2.0)])
def test_rotation_in_so3_and_equals_product_of_elementary_rotations(angles):
    R = auv.rotation_zyx(*angles)
    np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-14)
    phi, theta, psi = angles
    expected = _elementary(2, psi) @ _elementary(1, theta) @ _elementary(0, phi)
    np.testing.assert_allclose(R, expected, atol=1e-14)


def test_rotating_body_stays_in_so3(rotating_body):
    _, Rs = rotating_body
    for R in Rs[::50]:
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-9)


def test_euler_rate_matrix_matches_numerical_derivative(rotating_body):
    t, Rs = rotating_body
    angles = np.unwrap(np.array([_euler_from_R(R) for R in Rs]), axis=0)
    np.testing.assert_allclose(auv.rotation_zyx(*angles[123]), Rs[123], atol=1e-12)
    dt = t[1] - t[0]
    rates = (angles[2:] - angles[:-2]) / (2 * dt)  # central differences, O(dt²) ≈ 1e-5
    predicted = np.array(
        [
            auv.euler_rate_matrix(a[0], a[1]) @ _omega(tk)
            for a, tk in zip(angles[1:-1], t[1:-1], strict=True)
        ]
    )
    np.testing.assert_allclose(rates, predicted, atol=2e-5)
    paper = np.array(
        [_paper_J2(a[0], a[1]) @ _omega(tk) for a, tk in zip(angles[1:-1], t[1:-1], strict=True)]
    )
    assert np.max(np.abs(paper - rates)) > 1e-2, "the paper's printed J2 should not match"


def test_kinematics_jacobian_blocks():
    eta = np.array([1.0, 2.0, 3.0, 0.1, -0.2, 0.3])
    J = auv.kinematics_jacobian(eta)
    np.testing.assert_allclose(J[:3, :3], auv.rotation_zyx(0.1, -0.2, 0.3))
    np.testing.assert_allclose(J[3:, 3:], auv.euler_rate_matrix(0.1, -0.2))
    assert np.all(J[:3, 3:] == 0) and np.all(J[3:, :3] == 0)


@pytest.mark.parametrize("theta", [np.pi / 2, -np.pi / 2, np.pi / 2 - 1e-8, 3 * np.pi / 2])
def test_singularity_error_at_plus_minus_90_degrees(theta):
    with pytest.raises(SingularityError, match="theta"):
        auv.euler_rate_matrix(0.1, theta)


def test_near_but_not_at_singularity_is_finite():
    T = auv.euler_rate_matrix(0.0, np.pi / 2 - 1e-3)
    assert np.all(np.isfinite(T)) and T[2, 2] == pytest.approx(1 / np.sin(1e-3))


def test_wrap_to_pi():
    x = np.array([0.0, np.pi, -np.pi, 3 * np.pi / 2, -3 * np.pi / 2, 7.0, -100.0])
    w = auv.wrap_to_pi(x)
    assert np.all(w >= -np.pi) and np.all(w < np.pi)
    np.testing.assert_allclose(np.cos(w), np.cos(x), atol=1e-12)
    np.testing.assert_allclose(np.sin(w), np.sin(x), atol=1e-12)
    assert auv.wrap_to_pi(np.pi) == pytest.approx(-np.pi)
    assert isinstance(auv.wrap_to_pi(0.5), float)


def test_skew_is_cross_product_and_antisymmetric():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=3), rng.normal(size=3)
    S = auv.skew(a)
    np.testing.assert_allclose(S @ b, np.cross(a, b), atol=1e-15)
    np.testing.assert_allclose(S, -S.T)


def test_bad_arguments():
    with pytest.raises(DimensionError, match="eta"):
        auv.kinematics_jacobian(np.zeros(5))
    with pytest.raises(NonFiniteError, match="phi"):
        auv.rotation_zyx(np.nan, 0.0, 0.0)
    with pytest.raises(DimensionError):
        auv.skew([1.0, 2.0])
