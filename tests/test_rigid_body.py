"""Rigid-body kinetics: M_RB, C_RB(ν), the scalar eqs. (4)–(9) and the paper's errata."""

from __future__ import annotations

import numpy as np
import pytest

import auvlab as auv
from auvlab.exceptions import ConfigurationError, DimensionError
from auvlab.rigid_body import rigid_body_coriolis_product, rigid_body_equations


def _random_body(rng: np.random.Generator, products: bool = True):
    mass = rng.uniform(10.0, 1000.0)
    r_g = rng.normal(scale=0.3, size=3)
    Ixy, Iyz, Ixz = rng.normal(scale=2.0, size=3) if products else (0.0, 0.0, 0.0)
    inertia = auv.inertia_tensor(*rng.uniform(50.0, 200.0, size=3), Ixy, Iyz, Ixz)
    return mass, r_g, inertia


def _newton_euler(mass, r_g, inertia, nu, nu_dot):
    """Newton–Euler about the body origin, vector form (Fossen 2011, eqs. 3.19 and 3.30)."""
    v, w, vd, wd = nu[:3], nu[3:], nu_dot[:3], nu_dot[3:]
    a_o = vd + np.cross(w, v)
    force = mass * (a_o + np.cross(wd, r_g) + np.cross(w, np.cross(w, r_g)))
    moment = inertia @ wd + np.cross(w, inertia @ w) + mass * np.cross(r_g, a_o)
    return np.concatenate([force, moment])


def _paper_equations(mass, r_g, inertia, nu, nu_dot):
    """The paper's eqs. (4)–(9) exactly as printed (no products of inertia, with the errata)."""
    m, (xg, yg, zg) = mass, r_g
    Ix, Iy, Iz = np.diag(inertia)
    u, v, w, p, q, r = nu
    ud, vd, wd, pd, qd, rd = nu_dot
    return np.array(
        [
            m * (ud - v * r + w * q - xg * (q**2 + r**2) + yg * (p * q - rd) + zg * (p * r + qd)),
            m * (vd - w * q + u * r + xg * (q * p + rd) - yg * (p**2 + r**2) + zg * (q * r - pd)),
            m * (wd - u * q + v * p + xg * (r * p - qd) + yg * (r * q + pd) + zg * (p**2 + q**2)),
            Ix * pd
            + (Iz - Iy) * q * r
            + m * (yg * (wd + v * p - u * q) - zg * (vd + u * r - w * q)),
            Iy * qd
            + (Ix - Iz) * r * p
            + m * (zg * (ud + w * q - v * r) - xg * (wd + v * p - u * q)),
            Iz * rd
            + (Iy - Ix) * p * q
            + m * (xg * (vd + u * r - w * p) - yg * (ud + w * q - v * r)),
        ]
    )


def test_inertia_tensor_layout():
    I = auv.inertia_tensor(1.0, 2.0, 3.0, Ixy=0.1, Iyz=0.2, Ixz=0.3)
    np.testing.assert_array_equal(I, [[1.0, -0.1, -0.3], [-0.1, 2.0, -0.2], [-0.3, -0.2, 3.0]])


@pytest.mark.parametrize("seed", range(5))
def test_mass_matrix_symmetric_positive_definite(seed):
    mass, r_g, I_cg = _random_body(np.random.default_rng(seed))
    Sg = auv.skew(r_g)
    inertia = I_cg + mass * Sg.T @ Sg  # parallel-axis theorem: inertia about the origin
    M = auv.rigid_body_mass_matrix(mass, r_g, inertia)
    np.testing.assert_allclose(M, M.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(M) > 0)


@pytest.mark.parametrize("seed", range(5))
def test_coriolis_skew_symmetric_and_does_no_work(seed):
    rng = np.random.default_rng(seed)
    mass, r_g, inertia = _random_body(rng)
    nu = rng.normal(size=6)
    C = auv.rigid_body_coriolis(mass, r_g, inertia, nu)
    np.testing.assert_allclose(C, -C.T, atol=1e-12)
    assert abs(nu @ C @ nu) < 1e-10 * np.linalg.norm(C) * (nu @ nu)


@pytest.mark.parametrize("seed", range(5))
def test_matrix_form_scalar_form_and_newton_euler_agree(seed):
    rng = np.random.default_rng(100 + seed)
    mass, r_g, inertia = _random_body(rng)
    nu, nu_dot = rng.normal(size=6), rng.normal(size=6)
    matrix = (
        auv.rigid_body_mass_matrix(mass, r_g, inertia) @ nu_dot
        + auv.rigid_body_coriolis(mass, r_g, inertia, nu) @ nu
    )
    scalar = rigid_body_equations(mass, r_g, inertia, nu, nu_dot)
    vector = _newton_euler(mass, r_g, inertia, nu, nu_dot)
    np.testing.assert_allclose(scalar, matrix, rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(vector, matrix, rtol=1e-12, atol=1e-9)


def test_coriolis_product_single_and_batch():
    rng = np.random.default_rng(7)
    mass, r_g, inertia = _random_body(rng)
    nus = rng.normal(size=(6, 4))
    batch = rigid_body_coriolis_product(mass, r_g, inertia, nus)
    for k in range(4):
        C = auv.rigid_body_coriolis(mass, r_g, inertia, nus[:, k])
        np.testing.assert_allclose(batch[:, k], C @ nus[:, k], rtol=1e-12, atol=1e-12)
        single = rigid_body_coriolis_product(mass, r_g, inertia, nus[:, k])
        np.testing.assert_allclose(single, batch[:, k], rtol=1e-14)


def test_paper_printed_equations_fail_exactly_where_the_errata_are():
    rng = np.random.default_rng(3)
    mass, r_g, inertia = _random_body(rng, products=False)
    nu, nu_dot = rng.normal(size=6), rng.normal(size=6)
    correct = rigid_body_equations(mass, r_g, inertia, nu, nu_dot)
    printed = _paper_equations(mass, r_g, inertia, nu, nu_dot)
    wrong = ~np.isclose(printed, correct, rtol=1e-9, atol=1e-9)
    # eqs. (4), (8), (9) as printed are right; (5), (6), (7) carry the errata
    np.testing.assert_array_equal(wrong, [False, True, True, True, False, False])
    # products of inertia (dropped by the paper) change (7)–(9) as well
    _, _, with_products = _random_body(np.random.default_rng(3), products=True)
    lhs = rigid_body_equations(mass, r_g, with_products, nu, nu_dot)
    assert np.all(~np.isclose(lhs[3:], correct[3:], rtol=1e-9))


def test_forward_body_pitching_up_needs_heave_force_minus_m_u_q():
    m = 10.0
    lhs = rigid_body_equations(m, np.zeros(3), np.eye(3), [2.0, 0, 0, 0, 0.5, 0], np.zeros(6))
    assert lhs[2] == pytest.approx(-m * 2.0 * 0.5)


def test_bad_arguments():
    with pytest.raises(DimensionError, match="r_g"):
        auv.rigid_body_mass_matrix(1.0, [0.0, 0.0], np.eye(3))
    with pytest.raises(DimensionError, match="inertia"):
        auv.rigid_body_mass_matrix(1.0, np.zeros(3), np.eye(2))
    with pytest.raises(ConfigurationError, match="mass"):
        auv.rigid_body_mass_matrix(-1.0, np.zeros(3), np.eye(3))
    with pytest.raises(DimensionError, match="nu"):
        auv.rigid_body_coriolis(1.0, np.zeros(3), np.eye(3), np.zeros(5))
