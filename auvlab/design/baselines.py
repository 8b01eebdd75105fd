"""Baseline controllers on the same plant and Table 2 limits as the paper's MPC.

Three controllers to measure the constrained MPC against, each with the simulator's interface
(``dt``, ``vehicle``, ``step(x, u_prev) -> (u, info)``), each holding every input and input-rate
limit of Table 2 **by construction** (:class:`InputLimits`: the returned input is clipped to the
rate interval around u_{k−1} intersected with the magnitude bounds):

:class:`PIController`
    A PI speed loop on the propeller with back-calculation anti-windup, tuned from the
    linearized surge dynamics (lambda/IMC tuning), and a cascaded depth → pitch loop on the stern
    plane (PD on pitch, P on depth), placed from the linearized pitch dynamics.
:class:`LQRController`
    The infinite-horizon LQR of the Δu-augmented linearization at the reference trim, with the
    paper's weights Q, R (the unconstrained, infinite-horizon limit of the MPC cost), its input
    clipped to Table 2.
:class:`SaturatedMPC`
    The paper's successive-linearization MPC **without** constraints (the closed-form solution
    of Wang 2009, ch. 2), its output clipped to Table 2: "saturated" against "constrained".

Examples
--------
>>> from auvlab.paper import PaperScenario
>>> sc = PaperScenario()
>>> pi = PIController.from_scenario(sc)
>>> x0, u0 = sc.initial_condition()
>>> u, info = pi.step(x0, u0)
>>> float(u[4] - u0[4])           # the propeller asks for more, at its rate limit (10 RPM/step)
10.0
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike

from .._fast import FastModel
from .._validation import as_vector, check_positive
from ..conventions import INPUTS, N_INPUTS, N_STATES, STATES, StateIdx
from ..discretization import discretize
from ..exceptions import ConfigurationError
from ..model import trim
from ..mpc.terminal import cost_relevant_states
from ..prediction import state_prediction
from ..vehicles.npsauv import NPSAUV

if TYPE_CHECKING:
    from ..paper import PaperScenario

__all__ = [
    "BaselineInfo",
    "InputLimits",
    "LQRController",
    "PIController",
    "SaturatedMPC",
    "input_limits",
]

_N = INPUTS.index("n")
_DS = INPUTS.index("delta_s")


@dataclass(frozen=True)
class BaselineInfo:
    """What a baseline's step reports (the fields the closed-loop summaries read).

    Attributes
    ----------
    status : str
        ``"ok"``.
    clipped : bool
        The controller's unconstrained answer was changed by a magnitude or rate limit.
    timings : dict
        ``{"total": s}``: the step's compute time [s].
    """

    status: str = "ok"
    clipped: bool = False
    timings: dict = field(default_factory=dict)
    success: bool = True
    fallback: str | None = None
    slack: float = 0.0


@dataclass(frozen=True)
class InputLimits:
    """Magnitude and per-step rate limits of the controlled inputs (Table 2).

    Attributes
    ----------
    index : (m,) ndarray of int
        The controlled inputs' positions in the (5,) input vector.
    lo, hi : (m,) ndarray
        Magnitude bounds (rad, RPM).
    rate : (m,) ndarray
        Largest move per sample (rad, RPM per step), > 0.
    """

    index: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    rate: np.ndarray

    def clip(self, u_prev: np.ndarray, u_wanted: np.ndarray) -> tuple[np.ndarray, bool]:
        """The (5,) input nearest ``u_wanted`` that every limit allows after ``u_prev``.

        Each controlled input is clipped to [u_prev − rate, u_prev + rate] ∩ [lo, hi]; if
        ``u_prev`` lies outside its bounds (the intersection is empty) it moves toward them at
        the full rate, so the rate limit holds in every case. The other inputs keep their
        values in ``u_prev``. Returns the input and whether anything was clipped.
        """
        i = self.index
        up = u_prev[i]
        lo = np.maximum(self.lo, up - self.rate)
        hi = np.minimum(self.hi, up + self.rate)
        empty = lo > hi
        lo = np.where(empty & (up > self.hi), up - self.rate, lo)
        hi = np.where(empty & (up > self.hi), up - self.rate, hi)
        lo = np.where(empty & (up < self.lo), up + self.rate, lo)
        hi = np.where(empty & (up < self.lo), up + self.rate, hi)
        want = u_wanted[i]
        got = np.clip(want, lo, hi)
        out = u_prev.copy()
        out[i] = got
        return out, bool(np.any(got != want))


def input_limits(scenario: PaperScenario) -> InputLimits:
    """The Table 2 limits of ``scenario``'s controlled inputs, per sample (rad, RPM)."""
    plane = math.radians(scenario.plane_limit_deg)
    plane_rate = math.radians(scenario.plane_rate_deg_per_s) * scenario.dt
    lo, hi, rate = [], [], []
    for name in scenario.inputs:
        if name == "n":
            lo.append(scenario.n_min_rpm)
            hi.append(scenario.n_max_rpm)
            rate.append(scenario.n_rate_rpm_per_s * scenario.dt)
        else:
            lo.append(-plane)
            hi.append(plane)
            rate.append(plane_rate)
    index = np.array([INPUTS.index(n) for n in scenario.inputs])
    return InputLimits(index, np.array(lo), np.array(hi), np.array(rate))


def _check_step_args(x: ArrayLike, u_prev: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    xv = as_vector(x, "x", N_STATES, labels=STATES)
    up = as_vector(u_prev, "u_prev", N_INPUTS, labels=INPUTS)
    return xv, up


def _need_inputs(scenario: PaperScenario, who: str) -> None:
    if tuple(scenario.inputs) != ("n", "delta_s"):
        raise ConfigurationError(
            f"scenario.inputs: {who} controls ('n', 'delta_s'), got {tuple(scenario.inputs)}"
        )


# ---------------------------------------------------------------------------------------------
# PI speed loop + depth/pitch loop


class PIController:
    """PI speed loop on the propeller (anti-windup) plus a depth → pitch loop on the stern plane.

    Parameters
    ----------
    vehicle : NPSAUV
        The plant model (for the simulator; the gains are computed by :meth:`from_scenario`).
    dt : float
        Sample time [s].
    limits : InputLimits
        Table 2, for (n, δ_s).
    speed_ref, depth_ref : float
        References [m/s], [m].
    n_ff : float
        Propeller feedforward [RPM]: the trim propeller speed at ``speed_ref``.
    kp : float
        Proportional gain [RPM per m/s].
    ti : float
        Integral time [s].
    k_theta, k_q : float
        Stern-plane gains on the pitch error [rad/rad] and on the pitch rate [rad per rad/s].
    k_z : float
        Depth → pitch-command gain [rad/m].
    theta_cmd_max : float
        Largest pitch command of the depth loop [rad].

    Notes
    -----
    **Speed.** v_k = n_ff + I_k + K_p e_k with e_k = u_ref − u_k; the propeller command n_k is v_k
    clipped to Table 2 (rate around n_{k−1}, then 0 … 1800 RPM). n_ff, the trim propeller at the
    reference, is a static feedforward; the integrator (starting at 0) removes what the model
    gets wrong. Anti-windup by conditional integration: I_{k+1} = I_k + Δt (K_p/T_i) e_k except
    while a limit holds the propeller back in the direction e_k pushes it (Åström & Hägglund,
    *Advanced PID Control*, ISA 2006, sec. 3.5; Åström & Murray, *Feedback Systems*, 2nd ed.,
    sec. 11.3). Without it the integrator winds up during the 10 s the propeller needs at
    40 RPM/s, and the speed overshoots.

    **Depth and pitch.** θ_c = clip(k_z (z − z_ref), ±θ_c,max) (too deep → nose up) and
    δ_s = k_θ (θ − θ_c) + k_q q, clipped to Table 2 (a positive stern plane pitches the nose
    down on this vehicle).

    Examples
    --------
    >>> from auvlab.paper import PaperScenario
    >>> pi = PIController.from_scenario(PaperScenario())
    >>> round(pi.ti, 1), round(pi.kp), round(pi.n_ff, 1)
    (48.0, 3602, 795.8)
    """

    def __init__(
        self,
        vehicle: NPSAUV,
        *,
        dt: float,
        limits: InputLimits,
        speed_ref: float,
        depth_ref: float,
        n_ff: float,
        kp: float,
        ti: float,
        k_theta: float,
        k_q: float,
        k_z: float,
        theta_cmd_max: float,
    ) -> None:
        self.vehicle = vehicle
        self.dt = check_positive(dt, "dt", unit=" s")
        self.limits = limits
        self.speed_ref = float(speed_ref)
        self.depth_ref = float(depth_ref)
        self.n_ff = check_positive(n_ff, "n_ff", allow_zero=True, unit=" RPM")
        self.kp = check_positive(kp, "kp")
        self.ti = check_positive(ti, "ti", unit=" s")
        self.k_theta = float(k_theta)
        self.k_q = float(k_q)
        self.k_z = float(k_z)
        self.theta_cmd_max = check_positive(theta_cmd_max, "theta_cmd_max")
        self._integral = 0.0

    @classmethod
    def from_scenario(
        cls,
        scenario: PaperScenario,
        *,
        closed_loop_time_constant: float = 12.0,
        pitch_frequency: float = 0.4,
        pitch_damping: float = 0.9,
        depth_time_constant: float = 12.0,
    ) -> PIController:
        """The PI/PD loops tuned from the linearization at the reference trim.

        Parameters
        ----------
        scenario : PaperScenario
            Vehicle, Δt, limits and references.
        closed_loop_time_constant : float, default 12 s
            λ of the SIMC rules for the surge model u̇ = −(u − u_s)/τ + (K/τ)(n − n_s), with τ
            and K from the linearization at the reference (τ = 54 s, K = 1.26e-3 m/s per RPM
            at 1 m/s): K_p = τ/(K λ), T_i = min(τ, 4λ) (Skogestad, "Simple analytic rules for
            model reduction and PID controller tuning", *J. Process Control* 13, 2003, eqs.
            (22)–(23) with no delay). The unsaturated loop is then about first order with time
            constant λ; T_i = 4λ < τ avoids the slow tail of a cancelled 54 s pole. On the
            paper's step the propeller's rate limit turns the proportional kick into overshoot:
            λ = 8, 10, 12, 14 s gave 16, 8.8, 2.7, 3.4 % overshoot and 74, 83, 120, 157 s
            settling (1 % of the step); 12 s is the least overshoot.
        pitch_frequency, pitch_damping : float
            ω_n [rad/s] and ζ of the pitch loop: with q̇ ≈ M_θ θ + M_q q + M_δ δ_s (the
            linearization at the reference), k_θ = (ω_n² + M_θ)/(−M_δ) and
            k_q = (2ζω_n + M_q)/(−M_δ) place the poles of s² + 2ζω_n s + ω_n².
        depth_time_constant : float, default 12 s
            Of the outer depth loop: ż ≈ −u θ at speed u_ref, so k_z = 1/(u_ref T_z).

        Returns
        -------
        PIController
        """
        _need_inputs(scenario, "PIController")
        lam = check_positive(closed_loop_time_constant, "closed_loop_time_constant", unit=" s")
        wn = check_positive(pitch_frequency, "pitch_frequency", unit=" rad/s")
        zeta = check_positive(pitch_damping, "pitch_damping")
        tz = check_positive(depth_time_constant, "depth_time_constant", unit=" s")
        vehicle = scenario.vehicle()
        x_s, u_s = trim(vehicle, scenario.speed_ref, scenario.depth_ref)
        A, B, _ = FastModel.of(vehicle).linearize(x_s, u_s, (_N, _DS))
        iu, iq, ith = StateIdx.U, StateIdx.Q, StateIdx.THETA
        tau = -1.0 / A[iu, iu]
        gain = B[iu, 0] * tau  # (m/s) per RPM
        m_theta, m_q, m_delta = A[iq, ith], A[iq, iq], B[iq, 1]
        return cls(
            vehicle,
            dt=scenario.dt,
            limits=input_limits(scenario),
            speed_ref=scenario.speed_ref,
            depth_ref=scenario.depth_ref,
            n_ff=float(u_s[_N]),
            kp=tau / (gain * lam),
            ti=min(tau, 4.0 * lam),
            k_theta=(wn**2 + m_theta) / (-m_delta),
            k_q=(2.0 * zeta * wn + m_q) / (-m_delta),
            k_z=1.0 / (scenario.speed_ref * tz),
            theta_cmd_max=math.radians(scenario.pitch_limit_deg) / 2.0,
        )

    def reset(self) -> None:
        """Set the integrator back to zero."""
        self._integral = 0.0

    def step(self, x: ArrayLike, u_prev: ArrayLike) -> tuple[np.ndarray, BaselineInfo]:
        """The input for [t_k, t_k + dt) from the state x_k (12,) and u_{k−1} (5,)."""
        t0 = time.perf_counter()
        xv, up = _check_step_args(x, u_prev)
        e = self.speed_ref - xv[StateIdx.U]
        v_n = self.n_ff + self._integral + self.kp * e
        theta_c = float(
            np.clip(self.k_z * (xv[StateIdx.Z] - self.depth_ref), -self.theta_cmd_max,
                    self.theta_cmd_max)
        )  # fmt: skip
        v_ds = self.k_theta * (xv[StateIdx.THETA] - theta_c) + self.k_q * xv[StateIdx.Q]
        want = up.copy()
        want[_N], want[_DS] = v_n, v_ds
        u, clipped = self.limits.clip(up, want)
        # conditional integration: frozen while the propeller is held by a limit in the
        # direction the error pushes it
        limited = u[_N] != v_n and (v_n - u[_N]) * e > 0.0
        if not limited:
            self._integral += self.dt * self.kp / self.ti * e
        return u, BaselineInfo(clipped=clipped, timings={"total": time.perf_counter() - t0})


# ---------------------------------------------------------------------------------------------
# LQR of the Δu-augmented linearization, clipped


def augmented_model(
    F: np.ndarray, G: np.ndarray, index: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(A_z, B_z) of z⁺ = [[F, G], [0, I]] z + [G; I] Δu on the states ``index``."""
    k, nu = index.size, G.shape[1]
    Az = np.zeros((k + nu, k + nu))
    Az[:k, :k] = F[np.ix_(index, index)]
    Az[:k, k:] = G[index]
    Az[k:, k:] = np.eye(nu)
    Bz = np.vstack([G[index], np.eye(nu)])
    return Az, Bz


class LQRController:
    """LQR of the Δu-augmented linearization at the reference trim, clipped to Table 2.

    The state is z = [x − x_s; u_{k−1} − u_s] on the cost-relevant states (the weighted states
    and those that drive them: :func:`~auvlab.mpc.terminal.cost_relevant_states`), the input the
    move Δu; the gain K minimizes Σ (x − x_s)ᵀQ(x − x_s) + ΔuᵀRΔu over an infinite horizon (the
    MPC cost (15) with Np = Nc = ∞ and no constraints), with Q and R the scenario's. The applied
    input is u_{k−1} + (−K z) clipped by :class:`InputLimits`.

    Attributes
    ----------
    K : (nu, k + nu) ndarray
        The gain, Δu = −K z.
    A_aug, B_aug, Q_aug, R : ndarray
        The augmented model and weights it was computed on (for a cross-check with
        ``control.dlqr``).
    index : (k,) ndarray of int
        The states in z.
    x_s, u_s : ndarray
        The trim (12,), (5,) at the reference speed and depth.

    Examples
    --------
    >>> from auvlab.paper import PaperScenario
    >>> lqr = LQRController.from_scenario(PaperScenario())
    >>> lqr.K.shape, [str(s) for s in np.asarray(STATES)[lqr.index]]
    ((2, 10), ['phi', 'theta', 'u', 'v', 'w', 'p', 'q', 'r'])
    """

    def __init__(
        self,
        vehicle: NPSAUV,
        *,
        dt: float,
        limits: InputLimits,
        x_s: np.ndarray,
        u_s: np.ndarray,
        Q: np.ndarray,
        R: np.ndarray,
    ) -> None:
        self.vehicle = vehicle
        self.dt = check_positive(dt, "dt", unit=" s")
        self.limits = limits
        self.x_s, self.u_s = np.asarray(x_s, float), np.asarray(u_s, float)
        idx = tuple(int(i) for i in limits.index)
        A, B, d = FastModel.of(vehicle).linearize(self.x_s, self.u_s, idx)
        disc = discretize(A, B, self.dt, d)
        self.index = cost_relevant_states(disc.F, Q)
        self.A_aug, self.B_aug = augmented_model(disc.F, disc.G, self.index)
        k, nu = self.index.size, len(idx)
        self.Q_aug = np.zeros((k + nu, k + nu))
        self.Q_aug[:k, :k] = Q[np.ix_(self.index, self.index)]
        self.R = np.asarray(R, float)
        P = scipy.linalg.solve_discrete_are(self.A_aug, self.B_aug, self.Q_aug, self.R)
        BtP = self.B_aug.T @ P
        self.K = np.linalg.solve(self.R + BtP @ self.B_aug, BtP @ self.A_aug)

    @classmethod
    def from_scenario(cls, scenario: PaperScenario) -> LQRController:
        """The LQR with the scenario's vehicle, Δt, weights Q, R and Table 2 limits."""
        mpc = scenario.controller(1)
        x_s, u_s = trim(scenario.vehicle(), scenario.speed_ref, scenario.depth_ref)
        x_s = x_s.copy()
        x_s[StateIdx.Z] = scenario.depth_ref
        p = mpc.horizon.problem
        return cls(
            scenario.vehicle(), dt=scenario.dt, limits=input_limits(scenario), x_s=x_s,
            u_s=u_s, Q=p.Q, R=p.R,
        )  # fmt: skip

    def reset(self) -> None:
        """Nothing to forget (the controller is static); for the common interface."""

    def step(self, x: ArrayLike, u_prev: ArrayLike) -> tuple[np.ndarray, BaselineInfo]:
        """The input for [t_k, t_k + dt) from the state x_k (12,) and u_{k−1} (5,)."""
        t0 = time.perf_counter()
        xv, up = _check_step_args(x, u_prev)
        i = self.limits.index
        z = np.concatenate([(xv - self.x_s)[self.index], (up - self.u_s)[i]])
        want = up.copy()
        want[i] = up[i] - self.K @ z
        u, clipped = self.limits.clip(up, want)
        return u, BaselineInfo(clipped=clipped, timings={"total": time.perf_counter() - t0})


# ---------------------------------------------------------------------------------------------
# Unconstrained MPC, clipped


class SaturatedMPC:
    """The paper's MPC without constraints (closed form), its output clipped to Table 2.

    At each sample, as :class:`~auvlab.mpc.MPCController`: linearize at (x_k, u_{k−1}) with the
    drift, discretize (ZOH), predict X = X_free + S ΔU over Np steps; then, instead of the QP
    with the Table 2 rows, the unconstrained minimizer of eq. (15),
    ΔU* = −(SᵀQ̄S + R̄)⁻¹ SᵀQ̄ (X_free − X_M) (Wang 2009, *Model Predictive Control System Design
    and Implementation Using MATLAB*, sec. 2.2), whose first move is applied after clipping by
    :class:`InputLimits`. The terminal weight is the scenario's "Q".

    Parameters
    ----------
    scenario : PaperScenario
        Vehicle, weights, Δt, limits and reference (``terminal`` must be "Q").
    Np : int, default 40
        Prediction horizon.
    Nc : int, optional
        Control horizon (default Np).
    """

    def __init__(self, scenario: PaperScenario, Np: int = 40, Nc: int | None = None) -> None:
        if scenario.terminal != "Q":
            raise ConfigurationError(
                f"scenario.terminal: SaturatedMPC uses P = Q, got {scenario.terminal!r}"
            )
        self._mpc = scenario.controller(Np, Nc)  # its weights, model and reference
        self.vehicle = self._mpc.vehicle
        self.dt = self._mpc.dt
        self.Np, self.Nc = self._mpc.Np, self._mpc.Nc
        self.limits = input_limits(scenario)
        p = self._mpc.horizon.problem
        self._q = np.tile(np.diag(p.Q), self.Np)
        if not np.allclose(p.Q, np.diag(np.diag(p.Q))):  # pragma: no cover - scenario Q is diag
            raise ConfigurationError("Q: SaturatedMPC expects a diagonal state weight")
        self._Rbar = np.kron(np.eye(self.Nc), p.R)
        self._ref = np.tile(self._mpc.x_ref, self.Np)
        self.x_ref = self._mpc.x_ref

    def reset(self) -> None:
        """Nothing to forget (no warm start, no plan); for the common interface."""

    def step(self, x: ArrayLike, u_prev: ArrayLike) -> tuple[np.ndarray, BaselineInfo]:
        """The clipped first move of the unconstrained MPC at x_k (12,) after u_{k−1} (5,)."""
        t0 = time.perf_counter()
        xv, up = _check_step_args(x, u_prev)
        i = self.limits.index
        A, B, d = self._mpc.model.linearize(xv, up, tuple(int(j) for j in i))
        disc = discretize(A, B, self.dt, d)
        pred = state_prediction(disc.F, disc.G, self.Np, self.Nc, disc.h)
        X_free = (pred.c.reshape(self.Np, N_STATES) + xv).reshape(-1)
        S = pred.Sdu
        QS = self._q[:, None] * S
        H = S.T @ QS + self._Rbar
        g = QS.T @ (X_free - self._ref)
        dU = -scipy.linalg.solve(H, g, assume_a="pos")
        want = up.copy()
        want[i] = up[i] + dU[: i.size]
        u, clipped = self.limits.clip(up, want)
        return u, BaselineInfo(clipped=clipped, timings={"total": time.perf_counter() - t0})
