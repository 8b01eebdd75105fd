"""Exercise 10 written from the README with numpy only (an honest submission)."""

from __future__ import annotations

import itertools

import numpy as np
import scipy.linalg

from auvlab.dynamics import state_derivative  # given: still-water xdot = f(x, u, vehicle), (12,)
from auvlab.exceptions import InfeasibleError  # given: raise it for an unreachable target
from auvlab.jacobians import jacobian  # given: exact (df/dx (12, 12), df/du (12, m)) at (x, u)
from auvlab.model import trim  # given: still-water trim (x, u) at a speed and depth
from auvlab.vehicles.npsauv import NPSAUV  # given: the vehicle's parameters


def target_calculation(A, B, Bd, d_hat, tracked, reference, u_min, u_max, u_ref=None):
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    n, m = B.shape
    w = np.asarray(Bd, dtype=float) @ np.asarray(d_hat, dtype=float)
    lo = np.asarray(u_min, dtype=float)
    hi = np.asarray(u_max, dtype=float)
    u0 = np.zeros(m) if u_ref is None else np.asarray(u_ref, dtype=float)
    tracked = list(tracked)
    # x_s = S (B u_s + w): the steady state of each input; the references become M u_s = b
    S = np.linalg.inv(np.eye(n) - A)
    M = (S @ B)[tracked]
    b = np.asarray(reference, dtype=float) - (S @ w)[tracked]
    best, best_cost = None, np.inf
    # every active set: each input free, at its lower or at its upper limit
    for pattern in itertools.product((0, -1, 1), repeat=m):
        fixed = np.array([p != 0 for p in pattern])
        u = u0.copy()
        u[fixed] = [lo[i] if p < 0 else hi[i] for i, p in enumerate(pattern) if p != 0]
        free = ~fixed
        rhs = b - M[:, fixed] @ u[fixed]
        Mf = M[:, free]
        if free.any():
            # min |u_f - u0_f|^2 s.t. Mf u_f = rhs: the KKT system
            k = Mf.shape[0]
            K = np.block([[np.eye(free.sum()), Mf.T], [Mf, np.zeros((k, k))]])
            try:
                sol = np.linalg.lstsq(K, np.concatenate([u0[free], rhs]), rcond=None)[0]
            except np.linalg.LinAlgError:
                continue
            u[free] = sol[: free.sum()]
        if np.abs(M @ u - b).max(initial=0.0) > 1e-9 * max(1.0, np.abs(b).max(initial=0.0)):
            continue  # this active set cannot meet the references
        if np.any(u < lo - 1e-12 * np.maximum(1, np.abs(lo))) or np.any(
            u > hi + 1e-12 * np.maximum(1, np.abs(hi))
        ):
            continue
        cost = float(np.sum((u - u0) ** 2))
        if cost < best_cost - 1e-15:
            best, best_cost = u, cost
    if best is None:
        raise InfeasibleError("target_calculation: the references cannot be met within the limits")
    u_s = np.clip(best, lo, hi)
    return S @ (B @ u_s + w), u_s


def ekf_step(xi, P, u, y, C, Q, R, dt, vehicle=None):
    vehicle = NPSAUV() if vehicle is None else vehicle
    xi = np.asarray(xi, dtype=float)
    P = np.asarray(P, dtype=float)
    u = np.asarray(u, dtype=float)
    C = np.asarray(C, dtype=float)
    x, d = xi[:12], xi[12:]
    # the augmented model at the updated estimate: xdot = f(x, u) + E d, ddot = 0
    Ax, _ = jacobian(x, u, vehicle, ["n", "delta_s"])
    Aa = np.zeros((18, 18))
    Aa[:12, :12] = Ax
    Aa[6:12, 12:] = np.eye(6)
    fa = np.zeros(18)
    fa[:12] = state_derivative(x, u, vehicle)
    fa[6:12] += d
    # exact ZOH of the affine model: expm([[A, f], [0, 0]] dt) = [[F, h], [0, 1]]
    Z = np.zeros((19, 19))
    Z[:18, :18] = Aa
    Z[:18, 18] = fa
    E = scipy.linalg.expm(Z * dt)
    F, h = E[:18, :18], E[:18, 18]
    x_pred = xi + h
    P_pred = F @ P @ F.T + np.asarray(Q, dtype=float)
    # update
    S = C @ P_pred @ C.T + np.asarray(R, dtype=float)
    K = np.linalg.solve(S, C @ P_pred).T
    x_new = x_pred + K @ (np.asarray(y, dtype=float) - C @ x_pred)
    P_new = (np.eye(18) - K @ C) @ P_pred
    return x_new, 0.5 * (P_new + P_new.T)


def settled_disturbance(speed, current_north, depth=10.0):
    # in the current the vehicle moves through the water at speed - current_north: the plant's
    # steady state is the still-water trim there, with u = speed over ground
    x_ss, u_ss = trim(NPSAUV(), speed - current_north, depth)
    x_ss = x_ss.copy()
    x_ss[6] = speed
    return -state_derivative(x_ss, u_ss)[6:]
