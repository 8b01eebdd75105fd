"""The 12-state vehicle model ẋ = f(x, u) as a CasADi expression, written from the equations.

This is the model of :func:`auvlab.state_derivative` (``docs/vehicle.md``), transcribed term by
term into CasADi symbols — not a fit, not a call of the numpy code — so that IPOPT gets exact
first and second derivatives by automatic differentiation::

    ν̇ = M⁻¹ (τ_control + τ_hydro − C_RB(ν) ν + τ_crossflow + τ_restoring),     η̇ = J(η) ν

with the vehicle's variant (``"corrected"`` or ``"mss"``, :class:`~auvlab.vehicles.NPSAUV`) and
propeller form, and optionally a constant ocean current (the relative-velocity model of
:func:`auvlab.current_plant`). ``tests/test_nonlinear_model.py`` checks it against the numpy
model and its exact Jacobian on random states and inputs.

Examples
--------
>>> import numpy as np, auvlab as auv
>>> from auvlab.nonlinear import casadi_dynamics
>>> f = casadi_dynamics(auv.NPSAUV())
>>> x, u = auv.trim(speed=1.0, depth=10.0)
>>> bool(np.allclose(np.asarray(f(x, u)).ravel(), auv.state_derivative(x, u), atol=1e-12))
True
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_vector, check_int, check_positive
from ..conventions import N_INPUTS, N_STATES
from ..dynamics import check_vehicle
from ..exceptions import ConfigurationError
from ..rigid_body import rigid_body_mass_matrix
from ..vehicles.npsauv import NPSAUV, mass_matrix
from .backend import casadi_module

__all__ = ["casadi_dynamics", "casadi_rk4", "casadi_rk4_lifted", "symbolic_state_derivative"]

_TINY = 1e-30
"""Added under the square root of the cross-flow speed √(v_L² + w_L²): it changes no value by
more than 1e-15 m/s (below double precision wherever v_L² + w_L² > 1e-14) and makes the
derivative at v_L = w_L = 0 a finite 0 instead of 0/0 (a vehicle with v = w = q = r = 0, such
as the paper's start, is exactly there)."""

MAX_CURRENT = 10.0
"""Largest current component [m/s] accepted (as :func:`auvlab.current_plant`)."""


def _propeller(ca: Any, v: NPSAUV, u: Any, n_rpm: Any) -> tuple[Any, Any, Any]:
    """(u²·X_prop, u·ε, u²·ε) in the vehicle's propeller form (``docs/vehicle.md``, item 2, 4)."""
    n_p = n_rpm * (2.0 * math.pi / 60.0)  # rad/s
    a = v.prop_ratio * n_p  # 0.012·n_p [m/s]
    k = v.Ct_coeff * v.L**2 / 2.0
    c1 = math.sqrt(k + 1.0) - 1.0
    form = v.propeller_form
    if form == "mss" or (form == "auto" and v.variant == "mss"):
        eps = v.mss_eps_prop
        eta = a / (u + eps)
        x_prop = v.Cd0 * (ca.fabs(eta) * eta - 1.0)
        root = ca.sqrt(k * ca.fabs(eta) * eta + 1.0)
        epsilon = -1.0 + ca.sign(n_p) / ca.sign(u + eps) * (root - 1.0) / (c1 + eps)
        return u**2 * x_prop, u * epsilon, u**2 * epsilon
    thrust = v.Cd0 * (a * ca.fabs(a) - u * ca.fabs(u))
    slip = ca.sign(a) * (ca.sqrt(ca.fmax(u**2 + k * a * ca.fabs(a), 0.0)) - ca.fabs(u)) / c1
    u_eps = slip - u
    return thrust, u_eps, u * u_eps


def _control_forces(ca: Any, v: NPSAUV, nu: list, inp: list) -> list:
    """Propeller and control surfaces τ_control (``docs/vehicle.md``, item 2)."""
    u, vv, w, p, q, r = nu
    dr, ds, dbp, dbs, n = inp
    db = dbp + dbs
    r2, r3, r4 = v.r(2), v.r(3), v.r(4)
    thrust, ue, u2e = _propeller(ca, v, u, n)
    X = (
        r3 * (v.Xrdr * u * r * dr + (v.Xqds * ds + v.Xqdb2 * db) * u * q)
        + r2 * (v.Xvdr * u * vv * dr + (v.Xwds * ds + v.Xwdb2 * db) * u * w)
        + r2 * (v.Xdsds * ds**2 + v.Xdrdr * dr**2) * u**2
        + r3 * v.Xqdsn * q * ds * ue
        + r2 * (v.Xwdsn * w * ds * ue + v.Xdsdsn * ds**2 * u2e)
        + r2 * thrust
    )
    Y = r2 * v.Ydr * u**2 * dr
    Z = r2 * u**2 * (v.Zds * ds + v.Zdb2 * db) + r3 * v.Zqn * q * ue
    Z += r2 * (v.Zwn * w * ue + v.Zdsn * ds * u2e)
    K = r4 * v.Kpn * p * ue + r3 * v.Kprop * u**3 + r3 * v.Kdb2 * u**2 * db
    M = r4 * v.Mqn * q * ue + r3 * (v.Mwn * w * ue + v.Mdsn * ds * u2e)
    M += r3 * u**2 * (v.Mds * ds + v.Mdb2 * db)
    N = r3 * v.Nprop * u**2 + r3 * v.Ndr * u**2 * dr
    return [X, Y, Z, K, M, N]


def _hydrodynamic_forces(v: NPSAUV, nu: list) -> list:
    """The velocity-coefficient terms of ``docs/vehicle.md``, item 5, without the rigid body."""
    u, vv, w, p, q, r = nu
    r2, r3, r4, r5 = v.r(2), v.r(3), v.r(4), v.r(5)
    X = r2 * (v.Xvv * vv**2 + v.Xww * w**2) + r3 * (v.Xvr * vv * r + v.Xwq * w * q + v.Xvp * vv * p)
    X += r4 * (v.Xqq * q**2 + v.Xrr * r**2 + v.Xpr * p * r + v.Xpp * p**2)
    Y = r2 * (v.Yv * u * vv + v.Yvw * vv * w) + r4 * (v.Ypq * p * q + v.Yqr * q * r)
    Y += r3 * (v.Yp * u * p + v.Yr * u * r + v.Yvq * vv * q + v.Ywp * w * p + v.Ywr * w * r)
    Z = r2 * (v.Zw * w * u + v.Zvv * vv**2) + r3 * (v.Zq * u * q + v.Zvp * vv * p + v.Zvr * vv * r)
    Z += r4 * (v.Zpp * p**2 + v.Zpr * p * r + v.Zrr * r**2)
    K = r3 * (v.Kv * u * vv + v.Kvw * vv * w) + r5 * (v.Kpq * p * q + v.Kqr * q * r)
    K += r4 * (v.Kp * u * p + v.Kr * u * r + v.Kvq * vv * q + v.Kwp * w * p + v.Kwr * w * r)
    M = r3 * (v.Muw * u * w + v.Mvv * vv**2) + r4 * (v.Muq * u * q + v.Mvp * vv * p)
    M += r4 * v.Mvr * vv * r + r5 * (v.Mpp * p**2 + v.Mpr * p * r + v.Mrr * r**2)
    N = r3 * (v.Nv * u * vv + v.Nvw * vv * w) + r5 * (v.Npq * p * q + v.Nqr * q * r)
    N += r4 * (v.Np * u * p + v.Nr * u * r + v.Nvq * vv * q + v.Nwp * w * p + v.Nwr * w * r)
    return [X, Y, Z, K, M, N]


def _cross(a: list, b: list) -> list:
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def _rigid_body_coriolis(v: NPSAUV, nu: list) -> list:
    """C_RB(ν)ν (Fossen 2011, eq. 3.57), with the two MSS sign errors for ``"mss"``.

    Force m(ω×v + ω×(ω×r_G)), moment m r_G×(ω×v) + ω×(I_b ω).
    """
    u, vv, w, p, q, r = nu
    m, rg, Ib = v.mass, [float(c) for c in v.r_g], np.asarray(v.inertia)
    om, lin = [p, q, r], [u, vv, w]
    I_om = [Ib[i, 0] * p + Ib[i, 1] * q + Ib[i, 2] * r for i in range(3)]
    wxv = _cross(om, lin)
    wxwxr = _cross(om, _cross(om, rg))
    rxwxv = _cross(rg, wxv)
    wxIw = _cross(om, I_om)
    c = [m * (wxv[i] + wxwxr[i]) for i in range(3)] + [m * rxwxv[i] + wxIw[i] for i in range(3)]
    if v.variant == "mss":  # MSS: +m(vp − uq + …) in heave, −(I_z − I_x)pr in pitch
        xg, yg, zg = rg
        c[2] -= 2.0 * m * (vv * p - u * q + xg * p * r + yg * q * r - zg * (p**2 + q**2))
        c[4] += 2.0 * (v.Iz - v.Ix) * p * r
    return c


def _crossflow_forces(ca: Any, v: NPSAUV, nu: list) -> list:
    """Strip-theory cross-flow drag (``docs/vehicle.md``, item 3): stations x_L, dx = L/(n−1)."""
    _, vv, w, _, q, r = nu
    dx = v.L / (v.n_strips - 1)
    Y = Z = Mm = N = 0.0
    for j in range(v.n_strips):
        xl = -v.L / 2 + j * dx
        vl, wl = vv + xl * r, w - xl * q
        ucf = ca.sqrt(vl**2 + wl**2 + _TINY) + v.crossflow_eps
        drag = v.Cdy * v.Hx * vl**2 + v.Cdz * v.Bx * wl**2
        dY = -0.5 * v.rho * drag * vl / ucf * dx
        dZ = -0.5 * v.rho * drag * wl / ucf * dx
        Y, Z, N = Y + dY, Z + dZ, N + xl * dY
        if v.variant == "mss":  # MSS integrates (w + x_L q)·x_L for the moment
            Mm = Mm - 0.5 * v.rho * drag * (w + xl * q) / ucf * xl * dx
        else:
            Mm = Mm - xl * dZ
    return [0.0, Y, Z, 0.0, Mm, N]


def _restoring_forces(ca: Any, v: NPSAUV, phi: Any, theta: Any) -> list:
    """τ = −g(η) (Fossen 2011, eq. 4.6)."""
    xg, yg, zg = v.r_g
    xb, yb, zb = v.r_b
    W, B = v.W, v.B
    cf, sf, ct, st = ca.cos(phi), ca.sin(phi), ca.cos(theta), ca.sin(theta)
    g = [
        (W - B) * st,
        -(W - B) * ct * sf,
        -(W - B) * ct * cf,
        -(yg * W - yb * B) * ct * cf + (zg * W - zb * B) * ct * sf,
        (zg * W - zb * B) * st + (xg * W - xb * B) * ct * cf,
        -(xg * W - xb * B) * ct * sf - (yg * W - yb * B) * st,
    ]
    return [-gi for gi in g]


def _rotation(ca: Any, phi: Any, theta: Any, psi: Any) -> list:
    """R_zyx(φ, θ, ψ) as rows (Fossen 2011, eq. 2.18): body to NED."""
    cf, sf = ca.cos(phi), ca.sin(phi)
    ct, st = ca.cos(theta), ca.sin(theta)
    cp, sp = ca.cos(psi), ca.sin(psi)
    return [
        [cp * ct, -sp * cf + cp * st * sf, sp * sf + cp * cf * st],
        [sp * ct, cp * cf + sf * st * sp, -cp * sf + st * sp * cf],
        [-st, ct * sf, ct * cf],
    ]


def _current_vector(current: object) -> np.ndarray | None:
    if current is None:
        return None
    if callable(current):
        raise ConfigurationError(
            "current: expected a constant (north, east, down) current in m/s for the CasADi "
            "model, got a callable (a time-varying current is not supported here)"
        )
    vc = as_vector(current, "current", 3, labels=("north", "east", "down"))
    i = int(np.argmax(np.abs(vc)))
    if abs(vc[i]) > MAX_CURRENT:
        raise ConfigurationError(
            f"current: expected at most {MAX_CURRENT:g} m/s per component, got {vc[i]:g} m/s "
            "(cm/s or knots where m/s are expected?)"
        )
    return vc if np.any(vc) else None


def symbolic_state_derivative(
    x: Any, u: Any, vehicle: NPSAUV | None = None, current: ArrayLike | None = None
) -> Any:
    """ẋ = f(x, u) of the vehicle as a CasADi expression (12, 1).

    Parameters
    ----------
    x : casadi.SX or casadi.MX, (12, 1)
        State [x, y, z, φ, θ, ψ, u, v, w, p, q, r] (SI, rad), ν over ground.
    u : casadi.SX or casadi.MX, (5, 1)
        Inputs [δ_r, δ_s, δ_bp, δ_bs] (rad) and n (RPM).
    vehicle : NPSAUV, optional
        Default ``NPSAUV()``; its variant and propeller form are honoured.
    current : (3,) array_like, optional
        A constant ocean current, the water's NED velocity [m/s] (relative-velocity model of
        :func:`auvlab.current_plant`); None or zeros: still water.

    Returns
    -------
    casadi.SX or casadi.MX, (12, 1)
        [η̇; ν̇] in m/s, rad/s, m/s², rad/s².

    Raises
    ------
    MissingDependencyError
        CasADi is not installed (``pip install "auvlab[design]"``).
    ConfigurationError
        ``vehicle`` is not a vehicle; ``current`` callable or above 10 m/s.
    DimensionError
        ``x`` is not (12, 1) or ``u`` not (5, 1); ``current`` not (3,).

    Notes
    -----
    The forces of ``docs/vehicle.md`` (MSS ``npsauv.m`` with auvlab's corrections, Healey &
    Lienard 1993), M = M_RB + M_A (:func:`~auvlab.vehicles.npsauv.mass_matrix`, a constant
    matrix, inverted once), η̇ = [R_zyx ν₁; T_zyx ν₂] (Fossen 2011, eqs. 2.18, 2.29). With a
    constant current v_c^n: ν_c = [R_zyxᵀ v_c^n; 0], ν_r = ν − ν_c, and
    M ν̇ = τ(η, ν_r, u) − C_RB(ν) ν + M_A ν̇_c with ν̇_c = [−ω × R_zyxᵀ v_c^n; 0] and
    τ(η, ν_r, u) the still-water forces without the rigid-body Coriolis term (Fossen 2011,
    sec. 8.3; :func:`auvlab.current_plant`); p = R_zyx ν₁ is the velocity over ground.
    """
    ca = casadi_module("symbolic_state_derivative")
    v = check_vehicle(vehicle)
    vc = _current_vector(current)
    for name, arg, n in (("x", x, N_STATES), ("u", u, N_INPUTS)):
        if tuple(arg.shape) != (n, 1):
            from ..exceptions import DimensionError

            raise DimensionError(f"{name}: expected a ({n}, 1) CasADi symbol, got {arg.shape}")
    phi, theta, psi = x[3], x[4], x[5]
    nu = [x[6 + i] for i in range(6)]
    inp = [u[i] for i in range(N_INPUTS)]
    R = _rotation(ca, phi, theta, psi)
    nu_r = list(nu)
    nu_c_dot = [0.0] * 6
    if vc is not None:
        vc_b = [R[0][i] * vc[0] + R[1][i] * vc[1] + R[2][i] * vc[2] for i in range(3)]  # Rᵀ v_c
        nu_r[:3] = [nu[i] - vc_b[i] for i in range(3)]
        nu_c_dot[:3] = [-c for c in _cross(nu[3:], vc_b)]
    tau_c = _control_forces(ca, v, nu_r, inp)
    tau_h = _hydrodynamic_forces(v, nu_r)
    tau_rb = _rigid_body_coriolis(v, nu)
    tau_cf = _crossflow_forces(ca, v, nu_r)
    tau_g = _restoring_forces(ca, v, phi, theta)
    tau = [tau_c[i] + tau_h[i] - tau_rb[i] + tau_cf[i] + tau_g[i] for i in range(6)]
    if vc is not None:
        M_A = mass_matrix(v) - rigid_body_mass_matrix(v.mass, v.r_g, v.inertia)
        tau = [tau[i] + sum(M_A[i, j] * nu_c_dot[j] for j in range(3)) for i in range(6)]
    Minv = np.asarray(v.inverse_mass_matrix)
    nu_dot = [sum(Minv[i, j] * tau[j] for j in range(6)) for i in range(6)]
    u_b, v_b, w_b, p, q, r = nu
    pos_dot = [R[i][0] * u_b + R[i][1] * v_b + R[i][2] * w_b for i in range(3)]
    cf, sf = ca.cos(phi), ca.sin(phi)
    ct, tt = ca.cos(theta), ca.tan(theta)
    ang_dot = [p + sf * tt * q + cf * tt * r, cf * q - sf * r, sf / ct * q + cf / ct * r]
    return ca.vertcat(*pos_dot, *ang_dot, *nu_dot)


def casadi_dynamics(vehicle: NPSAUV | None = None, current: ArrayLike | None = None) -> Any:
    """The vehicle model as a CasADi function ``f(x, u) -> ẋ`` (SX, built once).

    Parameters
    ----------
    vehicle : NPSAUV, optional
        Default ``NPSAUV()``.
    current : (3,) array_like, optional
        Constant ocean current (NED, m/s), see :func:`symbolic_state_derivative`.

    Returns
    -------
    casadi.Function
        ``f(x (12,), u (5,)) -> ẋ (12, 1)``, named ``"f"``, inputs ``"x"``, ``"u"``.

    Raises
    ------
    MissingDependencyError
        CasADi is not installed.

    Examples
    --------
    >>> import auvlab as auv
    >>> f = casadi_dynamics()
    >>> f.size_in(0), f.size_out(0)
    ((12, 1), (12, 1))
    """
    ca = casadi_module("casadi_dynamics")
    x = ca.SX.sym("x", N_STATES)
    u = ca.SX.sym("u", N_INPUTS)
    xdot = symbolic_state_derivative(x, u, vehicle, current)
    return ca.Function("f", [x, u], [xdot], ["x", "u"], ["xdot"])


def casadi_rk4(f: Any, dt: float, substeps: int = 1) -> Any:
    """The zero-order-hold step ``F(x, u) -> x(t + dt)`` by classical RK4 (``substeps`` steps).

    Parameters
    ----------
    f : casadi.Function
        ``f(x, u) -> ẋ`` (e.g. :func:`casadi_dynamics`).
    dt : float
        Interval [s]; the input is held over it.
    substeps : int, default 1
        Equal RK4 steps per interval (the closed-loop simulation uses 5 per sample).

    Returns
    -------
    casadi.Function
        ``F(x, u) -> x_next``, an SX function (the stages inlined): the same arithmetic as
        :func:`auvlab.rk4_step` with the same ``substeps``.

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> F = casadi_rk4(casadi_dynamics(), 0.25, 5)
    >>> x0, u0 = auv.trim(speed=1.0, depth=10.0)
    >>> x1 = np.asarray(F(x0, u0)).ravel()
    >>> bool(np.allclose(x1, auv.rk4_step(x0, u0, 0.25, auv.NPSAUV()), atol=1e-12))
    True
    """
    ca = casadi_module("casadi_rk4")
    dt = check_positive(dt, "dt", maximum=60.0, unit=" s")
    substeps = check_int(substeps, "substeps", minimum=1)
    nx, nu = f.size1_in(0), f.size1_in(1)
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", nu)
    h = dt / substeps
    xk = x
    for _ in range(substeps):
        k1 = f(xk, u)
        k2 = f(xk + 0.5 * h * k1, u)
        k3 = f(xk + 0.5 * h * k2, u)
        k4 = f(xk + h * k3, u)
        xk = xk + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    return ca.Function("F", [x, u], [xk], ["x", "u"], ["x_next"])


def casadi_rk4_lifted(f: Any, dt: float, substeps: int = 1) -> tuple[Any, Any]:
    """The RK4 step of :func:`casadi_rk4` with its stages as unknowns ("lifted"), for an NLP.

    Parameters
    ----------
    f : casadi.Function
        ``f(x, u) -> ẋ``.
    dt : float
        Interval [s] (input held).
    substeps : int, default 1
        RK4 steps per interval.

    Returns
    -------
    stages : casadi.Function
        ``stages(x, u) -> K`` (nx, 4·substeps): the stage derivatives k1 … k4 of each substep of
        the explicit RK4 step (a starting guess for the lifted variables).
    residual : casadi.Function
        ``residual(x, K, u) -> (r, x_next)``: r (nx·4·substeps,) is zero exactly when K are the
        RK4 stages from x, and then x_next equals :func:`casadi_rk4`'s step.

    Notes
    -----
    Composing the four stages of RK4 makes the second derivatives of one step grow with the
    nesting (about 3·10⁵ operations for the Hessian of one 0.25 s step of this vehicle, against
    4·10³ for f). With the stages as variables and the equations k_1 = f(x, u),
    k_2 = f(x + h/2·k_1, u), k_3 = f(x + h/2·k_2, u), k_4 = f(x + h·k_3, u) as constraints,
    every constraint holds one f, and x_next = x + h/6·(k_1 + 2k_2 + 2k_3 + k_4) is linear: the
    same discretization, with cheap exact Hessians and a sparse KKT system. (Bock & Plitt 1984;
    Albersmeyer & Diehl 2010 for lifting in Newton-type methods.)

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> stages, residual = casadi_rk4_lifted(casadi_dynamics(), 0.25)
    >>> x0, u0 = auv.trim(speed=1.0, depth=10.0)
    >>> r, x1 = residual(x0, stages(x0, u0), u0)
    >>> float(np.abs(np.asarray(r)).max()), round(float(x1[0]), 6)
    (0.0, 0.25)
    """
    ca = casadi_module("casadi_rk4_lifted")
    dt = check_positive(dt, "dt", maximum=60.0, unit=" s")
    substeps = check_int(substeps, "substeps", minimum=1)
    nx, nu = f.size1_in(0), f.size1_in(1)
    h = dt / substeps
    x = ca.SX.sym("x", nx)
    u = ca.SX.sym("u", nu)
    ks, xk = [], x
    for _ in range(substeps):
        k1 = f(xk, u)
        k2 = f(xk + 0.5 * h * k1, u)
        k3 = f(xk + 0.5 * h * k2, u)
        k4 = f(xk + h * k3, u)
        ks += [k1, k2, k3, k4]
        xk = xk + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    stages = ca.Function("rk4_stages", [x, u], [ca.horzcat(*ks)], ["x", "u"], ["K"])
    K = ca.SX.sym("K", nx, 4 * substeps)
    res, xk = [], x
    for s in range(substeps):
        k1, k2, k3, k4 = (K[:, 4 * s + i] for i in range(4))
        res += [
            k1 - f(xk, u),
            k2 - f(xk + 0.5 * h * k1, u),
            k3 - f(xk + 0.5 * h * k2, u),
            k4 - f(xk + h * k3, u),
        ]
        xk = xk + (h / 6.0) * (k1 + 2 * k2 + 2 * k3 + k4)
    residual = ca.Function(
        "rk4_residual", [x, K, u], [ca.vertcat(*res), xk], ["x", "K", "u"], ["r", "x_next"]
    )
    return stages, residual
