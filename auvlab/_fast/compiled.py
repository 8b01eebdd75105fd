"""The compiled form of a vehicle's forces: 44 monomials, fitted once, evaluated fast.

Apart from the cross-flow strips, every force of :mod:`auvlab.vehicles.npsauv` is a fixed linear
combination of 44 monomials (products of up to three of ν, the planes, the propeller factors of
:func:`~auvlab.vehicles.npsauv.propeller_terms`, u², sin θ, cos θ·sin φ, cos θ·cos φ). The
coefficients, premultiplied by M⁻¹, are recovered once per vehicle by a least-squares fit to the
explicit force functions at random states, and accepted only if they reproduce those functions
to round-off (≤ 1e-10 relative per force); otherwise the vehicle has no compiled form (None) and
the explicit functions are used. With ~40-element arrays the cost of f is numpy's per-call
overhead, not arithmetic, so ν̇ becomes three gathers, two products and two small matrix
products; :func:`f_one` is the single-point form with Python floats (the RK4 plant).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from ..dynamics import kinematics_rates, state_derivative_batch
from ..vehicles.npsauv import NPSAUV, crossflow_forces, forces, propeller_terms, strips

__all__ = [
    "MONOMIALS",
    "MONO_I",
    "MONO_J",
    "MONO_K",
    "SIGNALS",
    "Compiled",
    "SinglePoint",
    "f_batch",
    "f_one",
    "fit",
    "single_point",
]


class Compiled(NamedTuple):
    """The compiled forces of one vehicle: ν̇ = coef · m(S) + Minv · τ_cf(ν)."""

    coef: np.ndarray
    """(6, 44) M⁻¹·C, the monomial coefficients premultiplied by M⁻¹."""
    Minv: np.ndarray
    """(6, 6) M⁻¹."""


def f_batch(vehicle: NPSAUV, fast: Compiled | None, X: np.ndarray, U: np.ndarray) -> np.ndarray:
    """ẋ = f(x, u) for (12, N) states and (5, N) inputs (broadcast), compiled where possible.

    Equal to :func:`auvlab.dynamics.state_derivative_batch` to round-off. The one large product
    is an ``einsum``: a few µs slower than ``@`` but it sums each column in the same order for
    every batch width, so a column agrees with :func:`f_one` more closely than through BLAS.
    """
    if fast is None:
        return state_derivative_batch(X, U, vehicle)
    X = np.asarray(X, dtype=float)
    U = np.asarray(U, dtype=float)
    if X.shape[1:] != U.shape[1:]:
        shape = np.broadcast_shapes(X.shape[1:], U.shape[1:])
        X, U = np.broadcast_to(X, (X.shape[0], *shape)), np.broadcast_to(U, (U.shape[0], *shape))
    ct, st = np.cos(X[4]), np.sin(X[4])
    S = signals(vehicle, X, U, st, ct * np.sin(X[3]), ct * np.cos(X[3]))
    nu_dot = np.einsum("ij,j...->i...", fast.coef, S[MONO_I] * S[MONO_J] * S[MONO_K])
    nu_dot += fast.Minv @ crossflow_forces(vehicle, X[6:])
    return np.concatenate((kinematics_rates(X[:6], X[6:]), nu_dot))


# Signals S (rows) and the monomials built from them; "one" pads products of fewer than three
# factors.
SIGNALS = (
    "u", "v", "w", "p", "q", "r", "delta_r", "delta_s", "delta_b", "u_eps", "u2_eps", "thrust",
    "u2", "one", "sin_theta", "cos_theta_sin_phi", "cos_theta_cos_phi",
)  # fmt: skip
_NU = SIGNALS[:6]
MONOMIALS = (
    *((a, b, "one") for i, a in enumerate(_NU) for b in _NU[i:]),  # hydrodynamic + Coriolis
    ("u", "r", "delta_r"), ("u", "q", "delta_s"), ("u", "q", "delta_b"), ("u", "v", "delta_r"),
    ("u", "w", "delta_s"), ("u", "w", "delta_b"), ("u2", "delta_s", "delta_s"),
    ("u2", "delta_r", "delta_r"), ("q", "delta_s", "u_eps"), ("w", "delta_s", "u_eps"),
    ("delta_s", "delta_s", "u2_eps"), ("thrust", "one", "one"), ("u2", "delta_r", "one"),
    ("u2", "delta_s", "one"), ("u2", "delta_b", "one"), ("q", "u_eps", "one"),
    ("w", "u_eps", "one"), ("p", "u_eps", "one"), ("delta_s", "u2_eps", "one"),
    ("u2", "u", "one"),  # propulsion and control surfaces
    ("sin_theta", "one", "one"), ("cos_theta_sin_phi", "one", "one"),
    ("cos_theta_cos_phi", "one", "one"),  # restoring
)  # fmt: skip
MONO_I, MONO_J, MONO_K = (np.array([SIGNALS.index(m[k]) for m in MONOMIALS]) for k in range(3))
_FIT_TOLERANCE = 1e-10
_ZERO_TOLERANCE = 1e-11


def signals(
    vehicle: NPSAUV,
    X: np.ndarray,
    U: np.ndarray,
    st: np.ndarray | float,
    ctsf: np.ndarray | float,
    ctcf: np.ndarray | float,
) -> np.ndarray:
    u = X[6]
    thrust, u_eps, u2_eps = propeller_terms(vehicle, u, U[4])
    rows = (*X[6:], U[0], U[1], U[2] + U[3], u_eps, u2_eps, thrust, u * u, np.ones_like(u))
    return np.array((*rows, st, ctsf, ctcf))  # rows of equal shape: np.stack in one C call


def fit(vehicle: NPSAUV) -> Compiled | None:
    """(M⁻¹·C, M⁻¹) with forces − crossflow = C·monomials, or None if that is not exact."""
    rng = np.random.default_rng(20160101)
    n = 4 * len(MONOMIALS)
    X = np.zeros((12, n))
    X[3:5] = rng.uniform(-1.2, 1.2, (2, n))
    X[6] = rng.uniform(0.2, 2.0, n)  # forward speed and propeller: every variant is real there
    X[7:] = rng.uniform(-1.0, 1.0, (5, n))
    U = np.vstack([rng.uniform(-0.5, 0.5, (4, n)), rng.uniform(100.0, 1500.0, n)])
    with np.errstate(all="ignore"):
        target = forces(vehicle, X, U) - crossflow_forces(vehicle, X[6:])
        S = signals(
            vehicle, X, U, np.sin(X[4]), np.cos(X[4]) * np.sin(X[3]), np.cos(X[4]) * np.cos(X[3])
        )
        Phi = S[MONO_I] * S[MONO_J] * S[MONO_K]
    if not (np.all(np.isfinite(target)) and np.all(np.isfinite(Phi))):
        return None
    scale = np.abs(Phi).max(axis=1)
    coef = np.linalg.lstsq((Phi / scale[:, None]).T, target.T, rcond=None)[0].T
    size = np.abs(target).max(axis=1)
    # structural zeros exactly zero (every real term contributes > 1e-4 of its force here)
    coef[np.abs(coef) < _ZERO_TOLERANCE * size[:, None]] = 0.0
    coef /= scale
    error = np.abs(coef @ Phi - target).max(axis=1)
    if np.any(error > _FIT_TOLERANCE * size + 1e-300):
        return None
    Minv = np.asarray(vehicle.inverse_mass_matrix)
    return Compiled(Minv @ coef, Minv)


# Single-point path (the RK4 plant): the same compiled form with Python floats for the
# kinematics and the propeller, one gather-product for the monomials and one (6, 48) product for
# the monomials and the four cross-flow forces together. Only for the "continuous" propeller and
# the cross-flow moment of "corrected" (every other vehicle uses the batch path).
class SinglePoint(NamedTuple):
    """The constants of :func:`f_one` for one vehicle."""

    CK: np.ndarray  # (6, 44 + 4): the monomials' and the four cross-flow sums' coefficients
    B: np.ndarray  # strip velocities [v_l; w_l] = B @ (v, w, r, q)
    cd: np.ndarray  # [C_dy H_x, C_dz B_x]
    moments_t: np.ndarray  # [1, x_L] per station, transposed
    eps: float  # the cross-flow speed floor
    a_per_rpm: float  # propeller advance factor per RPM
    k: float  # C_t L² / 2
    c1: float  # √(k + 1) − 1
    cd0: float
    idx: np.ndarray  # the three factor signals of every monomial, concatenated
    n_mono: int
    ns: int  # number of strips


def single_point(vehicle: NPSAUV, fast: Compiled | None) -> SinglePoint | None:
    """The constants of :func:`f_one`, or None where it does not apply (use :func:`f_batch`)."""
    v = vehicle
    form = v.propeller_form
    if fast is None or v.variant == "mss" or form == "mss":
        return None
    if form not in ("auto", "continuous"):
        return None
    dx, stations, moments = strips(v.L, v.n_strips)
    coef, Minv = fast
    k = v.Ct_coeff * v.L**2 / 2.0
    # Strip velocities [v_l; w_l] (2·n_strips,) = B @ (v, w, r, q): v_l = v + x_L r, w_l = w − x_L q
    ns = stations.size
    B = np.zeros((2 * ns, 4))
    B[:ns, 0], B[ns:, 1], B[:ns, 2], B[ns:, 3] = 1.0, 1.0, stations, -stations
    # (vw·drag) @ moments.T = [[ΣY, Σx_L·Y], [ΣZ, Σx_L·Z]] (unscaled) -> the cross-flow forces
    # (Y, Z, M = −Σx_L·Z, N = Σx_L·Y)·(−ρ/2·dx), mapped through M⁻¹ in one (6, 4) matrix
    T = np.zeros((4, 4))  # rows Y, Z, M, N from the flattened [[Y, N], [Z, Zm]]
    T[0, 0], T[1, 2], T[2, 3], T[3, 1] = 1.0, 1.0, -1.0, 1.0
    K = (-0.5 * v.rho * dx) * (Minv[:, [1, 2, 4, 5]] @ T)
    return SinglePoint(
        np.ascontiguousarray(np.hstack([coef, K])),  # (6, 44 + 4): monomials and cross-flow
        B,
        np.array([v.Cdy * v.Hx, v.Cdz * v.Bx]),
        np.ascontiguousarray(moments.T),
        float(v.crossflow_eps),
        v.prop_ratio * (2.0 * np.pi / 60.0),
        k,
        float(np.sqrt(k + 1.0) - 1.0),
        float(v.Cd0),
        np.concatenate((MONO_I, MONO_J, MONO_K)),
        len(MONOMIALS),
        ns,
    )


def f_one(data: SinglePoint, x: np.ndarray, u: np.ndarray) -> np.ndarray:
    """ẋ = f(x, u) for one (12,) state and (5,) input, without validation (the RK4 plant).

    Equal to a column of :func:`f_batch` to round-off; about a quarter of its numpy calls.
    """
    CK, B, cd, moments_t, eps, a_per_rpm, k, c1, cd0, idx, n_mono, ns = data
    _, _, _, phi, theta, psi, uu, v, w, p, q, r = x.tolist()
    dr, ds, dbp, dbs, n = u.tolist()
    cf, sf = math.cos(phi), math.sin(phi)
    ct, st = math.cos(theta), math.sin(theta)
    cp, sp = math.cos(psi), math.sin(psi)
    v1, w1 = cf * v - sf * w, sf * v + cf * w
    x2, z2 = ct * uu + st * w1, ct * w1 - st * uu
    aa = sf * q + cf * r
    # propeller factors, "continuous" form of npsauv.propeller_terms
    a = a_per_rpm * n
    a_abs_a = a * abs(a)
    thrust = cd0 * (a_abs_a - uu * abs(uu))
    sign_a = (a > 0.0) - (a < 0.0)
    slip = sign_a * (math.sqrt(max(uu * uu + k * a_abs_a, 0.0)) - abs(uu)) / c1
    u_eps = slip - uu
    S = np.array(
        (uu, v, w, p, q, r, dr, ds, dbp + dbs, u_eps, uu * u_eps, thrust, uu * uu, 1.0,
         st, ct * sf, ct * cf)
    )  # fmt: skip
    m = S[idx].reshape(3, -1)
    terms = np.empty(n_mono + 4)  # the monomials, then the four cross-flow sums
    np.multiply(m[0], m[1], out=terms[:n_mono])
    terms[:n_mono] *= m[2]
    # cross-flow strips: v_l = v + x_L r, w_l = w − x_L q, drag ∝ (C_dy H v_l² + C_dz B w_l²)/U_cf
    vw = (B @ np.array((v, w, r, q))).reshape(2, ns)
    sq = vw * vw
    drag = cd @ sq / (np.sqrt(sq[0] + sq[1]) + eps)
    terms[n_mono:] = ((vw * drag) @ moments_t).ravel()
    out = np.empty(12)
    out[:6] = (cp * x2 - sp * v1, sp * x2 + cp * v1, z2, p + st * aa / ct, cf * q - sf * r, aa / ct)
    out[6:] = CK @ terms
    return out
