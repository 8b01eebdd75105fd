"""The Healey–Lienard vehicle: parameters, mass matrix, force terms and the two variants."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import auvlab as auv
from auvlab.exceptions import ConfigurationError
from auvlab.vehicles.npsauv import propeller_terms

CORRECTED, MSS = auv.NPSAUV(), auv.NPSAUV(variant="mss")
RPM_TO_RAD_S = 2 * np.pi / 60


def _coefficients_zeroed(vehicle: auv.NPSAUV) -> auv.NPSAUV:
    """Same vehicle with every hydrodynamic coefficient set to zero (rigid body only)."""
    names = [
        f.name for f in dataclasses.fields(vehicle) if f.name[0] in "XYZKMN" and f.name[1:2] != ""
    ]
    return dataclasses.replace(vehicle, **{n: 0.0 for n in names})


def _random_nu(rng: np.random.Generator, n: int | None = None) -> np.ndarray:
    scale = np.array([1.0, 0.1, 0.1, 0.05, 0.05, 0.05])
    size = (6,) if n is None else (6, n)
    nu = rng.normal(size=size) * (scale if n is None else scale[:, None])
    nu[0] = np.abs(nu[0]) + 0.3
    return nu


def test_mass_matrix_check_values_symmetric_positive_definite():
    M = auv.mass_matrix(CORRECTED)
    assert M[0, 0] == pytest.approx(6023.300991, rel=1e-9)
    assert M[2, 2] == pytest.approx(23755.29608, rel=1e-9)
    assert M[4, 4] == pytest.approx(50022.28233, rel=1e-9)
    assert M[0, 4] == pytest.approx(332.0489297, rel=1e-9)
    np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-9)
    assert np.all(np.linalg.eigvalsh(M) > 0)
    np.testing.assert_array_equal(M, auv.mass_matrix(MSS))


def test_inverse_mass_matrix_is_cached_and_read_only():
    v = auv.NPSAUV()
    Minv = v.inverse_mass_matrix
    assert v.inverse_mass_matrix is Minv
    np.testing.assert_allclose(Minv @ auv.mass_matrix(v), np.eye(6), atol=1e-12)
    with pytest.raises(ValueError):
        Minv[0, 0] = 1.0


def test_parameters_and_validation():
    v = auv.NPSAUV()
    assert v.mass == pytest.approx(5443.425076, rel=1e-9)
    assert (v.L, v.rho, v.W, v.B, v.r_g) == (5.3, 1025.0, 53400.0, 53400.0, (0.0, 0.0, 0.061))
    assert (v.Ixy, v.Zqn, v.Mdsn, v.Xwdb2) == (-13.58, -2.9e-3, -5.2e-3, 0.5e-2)
    np.testing.assert_array_equal(v.inertia[0], [2038.0, 13.58, 13.58])
    with pytest.raises(ConfigurationError, match="variant"):
        auv.NPSAUV(variant="paper")
    with pytest.raises(ConfigurationError, match="propeller_form"):
        auv.NPSAUV(propeller_form="exact")
    with pytest.raises(dataclasses.FrozenInstanceError):
        v.L = 6.0  # type: ignore[misc]
    assert hash(v) == hash(auv.NPSAUV()) and v == auv.NPSAUV() and v != MSS


def test_thrust_from_rest_corrected():
    n_rpm = 800.0
    x, u_in = auv.state_vector(z=5.0), auv.input_vector(n=n_rpm)
    T = 0.5 * 1025 * 5.3**2 * 0.00385 * (0.012 * n_rpm * RPM_TO_RAD_S) ** 2
    tau = auv.forces(CORRECTED, x, u_in)
    np.testing.assert_allclose(tau, [T, 0, 0, 0, 0, 0], atol=1e-12)
    nu_dot = auv.state_derivative(x, u_in)[6:]
    expected = np.linalg.solve(auv.mass_matrix(CORRECTED), [T, 0, 0, 0, 0, 0])
    np.testing.assert_allclose(nu_dot, expected, rtol=1e-12)
    assert nu_dot[0] > 9e-3


def test_mss_variant_at_rest_never_starts():
    x, u_in = auv.state_vector(), auv.input_vector(n=800.0)
    np.testing.assert_array_equal(auv.state_derivative(x, u_in, MSS), np.zeros(12))


@pytest.mark.parametrize("n_rpm", [800.0, 0.0, -600.0, 1500.0])
def test_corrected_propeller_terms_continuous_across_zero_speed(n_rpm):
    us = np.array([-1e-7, -1e-9, 0.0, 1e-9, 1e-7])
    terms = np.array(propeller_terms(CORRECTED, us, np.full(5, n_rpm)))
    assert np.all(np.isfinite(terms))
    # Lipschitz near u = 0: |f(u) − f(0)| ≤ 50·|u| (u·ε has slope −1 ∓ 1/c₁ ≈ ∓19)
    assert np.all(np.abs(terms - terms[:, [2]]) <= 50 * np.abs(us) + 1e-15)
    # the limits derived in propeller_terms
    a = 0.012 * n_rpm * RPM_TO_RAD_S
    k = 0.008 * 5.3**2 / 2
    assert terms[0, 2] == pytest.approx(0.00385 * a * abs(a), abs=1e-15)
    assert terms[1, 2] == pytest.approx(np.sqrt(k) * max(a, 0.0) / (np.sqrt(k + 1) - 1), abs=1e-12)
    assert terms[2, 2] == 0.0


def test_corrected_propeller_terms_equal_exact_mss_expressions_for_forward_speed():
    rng = np.random.default_rng(5)
    u = rng.uniform(0.05, 3.0, 200)
    n = rng.uniform(-1500.0, 1800.0, 200)
    exact_mss = dataclasses.replace(MSS, mss_eps_prop=0.0)
    with np.errstate(invalid="ignore"):
        ref = np.array(propeller_terms(exact_mss, u, n))
    got = np.array(propeller_terms(CORRECTED, u, n))
    real = np.all(np.isfinite(ref), axis=0)
    assert real.sum() > 100 and (~real).sum() > 0  # both regimes are sampled
    np.testing.assert_allclose(got[:, real], ref[:, real], rtol=1e-12, atol=1e-14)
    # where MSS turns complex (C_t < −1) the continuous form clamps and stays finite
    assert np.all(np.isfinite(got))
    # at the design point η = 1 (u = 0.012 n_p) the propeller factor ε is zero
    _, u_eps, _ = propeller_terms(CORRECTED, 1.3, 1.3 / 0.012 / RPM_TO_RAD_S)
    assert abs(u_eps) < 1e-12


def test_corrected_rigid_body_part_is_minus_C_RB_nu_and_mss_keeps_two_sign_errors():
    rng = np.random.default_rng(11)
    nu = _random_nu(rng)
    v = CORRECTED
    C = auv.rigid_body_coriolis(v.mass, v.r_g, v.inertia, nu)
    rigid = auv.hydrodynamic_coriolis_forces(_coefficients_zeroed(CORRECTED), nu)
    np.testing.assert_allclose(rigid, -C @ nu, rtol=1e-12, atol=1e-12)
    rigid_mss = auv.hydrodynamic_coriolis_forces(_coefficients_zeroed(MSS), nu)
    diff = rigid_mss - rigid
    np.testing.assert_allclose(diff[[0, 1, 3, 5]], 0.0, atol=1e-12)
    np.testing.assert_allclose(diff[2], 2 * (C @ nu)[2], rtol=1e-12)  # MSS: +mass·(vp − uq + …)
    u, vv, w, p, q, r = nu
    assert diff[4] == pytest.approx(-2 * (v.Iz - v.Ix) * p * r, rel=1e-12)
    # the coefficient terms are the same in both variants
    full = auv.hydrodynamic_coriolis_forces(CORRECTED, nu) - rigid
    full_mss = auv.hydrodynamic_coriolis_forces(MSS, nu) - rigid_mss
    np.testing.assert_allclose(full, full_mss, rtol=1e-12)
    assert full[2] == pytest.approx(
        0.5 * 1025 * 5.3**2 * (v.Zw * w * u + v.Zvv * vv**2)
        + 0.5 * 1025 * 5.3**3 * (v.Zq * u * q + v.Zvp * vv * p + v.Zvr * vv * r)
        + 0.5 * 1025 * 5.3**4 * (v.Zpp * p**2 + v.Zpr * p * r + v.Zrr * r**2),
        rel=1e-12,
    )


def _strip_theory(nu, moment_velocity_sign=-1.0):
    """Cross-flow drag with an explicit loop over the 11 stations (dM = −x_L dZ, dN = x_L dY)."""
    v = CORRECTED
    _, sv, sw, _, q, r = nu
    dx = v.L / 10
    Y = Z = M = N = 0.0
    for i in range(11):
        xl = -v.L / 2 + i * dx
        vl, wl = sv + xl * r, sw - xl * q
        ucf = np.hypot(vl, wl) + 1e-6
        drag = v.Cdy * v.Hx * vl**2 + v.Cdz * v.Bx * wl**2
        dY = -v.rho / 2 * drag * vl / ucf * dx
        dZ = -v.rho / 2 * drag * wl / ucf * dx
        Y, Z, N = Y + dY, Z + dZ, N + xl * dY
        wm = sw + moment_velocity_sign * xl * q
        M = M + (-xl * dZ if moment_velocity_sign < 0 else -v.rho / 2 * drag * wm / ucf * xl * dx)
    return np.array([0.0, Y, Z, 0.0, M, N])


def test_crossflow_against_explicit_strip_sum():
    rng = np.random.default_rng(2)
    for _ in range(3):
        nu = _random_nu(rng)
        np.testing.assert_allclose(
            auv.crossflow_forces(CORRECTED, nu), _strip_theory(nu), rtol=1e-12
        )
        np.testing.assert_allclose(
            auv.crossflow_forces(MSS, nu), _strip_theory(nu, +1.0), rtol=1e-12
        )
    # pure heave: drag −(ρ/2)·C_dz·B_x·w|w|·(11 dx), no moment
    tau = auv.crossflow_forces(CORRECTED, np.array([1.0, 0, 0.2, 0, 0, 0]))
    assert tau[2] == pytest.approx(-512.5 * 0.6 * 0.53 * 0.04 * 1.1 * 5.3 * 0.2 / (0.2 + 1e-6))
    assert abs(tau[4]) < 1e-9
    # heave plus pitch: the variants differ (MSS item 3), a nose-down w with q has opposite w part
    nu = np.array([1.0, 0, 0.2, 0, 0.05, 0])
    assert not np.isclose(auv.crossflow_forces(MSS, nu)[4], auv.crossflow_forces(CORRECTED, nu)[4])


def test_restoring_forces():
    W, zg = 53400.0, 0.061
    theta, phi = 0.2, -0.3
    tau = auv.restoring_forces(CORRECTED, np.array([0, 0, 7.0, phi, theta, 1.0]))
    expected = [0, 0, 0, -zg * W * np.cos(theta) * np.sin(phi), -zg * W * np.sin(theta), 0]
    np.testing.assert_allclose(tau, expected, atol=1e-9)
    heavy = dataclasses.replace(CORRECTED, W=W + 100.0)
    assert auv.restoring_forces(heavy, np.zeros(6))[2] == pytest.approx(100.0)  # sinks (z down)


def test_force_functions_are_batch_capable():
    rng = np.random.default_rng(9)
    N = 6
    X = np.zeros((12, N))
    X[3:6] = rng.normal(scale=0.2, size=(3, N))
    X[6:] = _random_nu(rng, N)
    U = np.vstack([rng.normal(scale=0.1, size=(4, N)), rng.uniform(300, 1500, N)])
    for vehicle in (CORRECTED, MSS):
        batch = auv.forces(vehicle, X, U)
        assert batch.shape == (6, N)
        for k in range(N):
            single = auv.forces(vehicle, X[:, k], U[:, k])
            np.testing.assert_allclose(batch[:, k], single, rtol=1e-13, atol=1e-12)
            parts = (
                auv.propulsion_control_forces(vehicle, X[6:, k], U[:, k])
                + auv.hydrodynamic_coriolis_forces(vehicle, X[6:, k])
                + auv.crossflow_forces(vehicle, X[6:, k])
                + auv.restoring_forces(vehicle, X[:6, k])
            )
            np.testing.assert_allclose(single, parts, rtol=1e-13, atol=1e-12)


def test_control_surfaces_act_in_the_expected_directions():
    nu = np.array([1.5, 0, 0, 0, 0, 0])
    stern = auv.propulsion_control_forces(CORRECTED, nu, np.array([0, 0.1, 0, 0, 1193.66]))
    assert stern[4] < 0 and stern[2] < 0  # δ_s > 0: upward tail force (Z < 0), nose-down (M < 0)
    rudder = auv.propulsion_control_forces(CORRECTED, nu, np.array([0.1, 0, 0, 0, 1193.66]))
    assert rudder[1] > 0 and rudder[5] < 0 and rudder[4] == 0
    bow = auv.propulsion_control_forces(CORRECTED, nu, np.array([0, 0, 0.1, 0.1, 1193.66]))
    one = auv.propulsion_control_forces(CORRECTED, nu, np.array([0, 0, 0.1, 0, 1193.66]))
    np.testing.assert_allclose(bow[2:5:2], 2 * one[2:5:2], rtol=1e-12)  # the two bow planes add


def test_corrected_propeller_terms_for_backward_motion():
    # drag opposes the motion: moving backwards with the propeller stopped pushes forward
    thrust, _, _ = propeller_terms(CORRECTED, -0.5, 0.0)
    assert thrust == pytest.approx(0.00385 * 0.25)
    tau = auv.propulsion_control_forces(CORRECTED, np.array([-0.5, 0, 0, 0, 0, 0]), np.zeros(5))
    assert tau[0] > 0
    # the slipstream increment u·ε + u depends on |u| (actuator-disc form), as documented
    _, ue_fwd, _ = propeller_terms(CORRECTED, 0.5, 800.0)
    _, ue_back, _ = propeller_terms(CORRECTED, -0.5, 800.0)
    assert ue_back - 0.5 == pytest.approx(ue_fwd + 0.5, rel=1e-12)
