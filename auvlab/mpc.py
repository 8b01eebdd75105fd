"""Constrained MPC by successive linearization: the controller of Ghenaati & Aghaei (2016).

At every sample k, :meth:`MPCController.step` linearizes the nonlinear vehicle at the measured
state x_k and the last applied input u_{k−1} (keeping the drift f(x_k, u_{k−1})), discretizes it
exactly (ZOH, Δt), predicts the states over Np steps in deviation coordinates (eq. 14 corrected,
:func:`auvlab.state_prediction`), builds the condensed QP of eq. (15) with the Table 2 limits
(:class:`auvlab.qp.CondensedQPBuilder`) and solves it with a persistent, warm-started ProxSuite
solver (:class:`auvlab.qp.QPSolver`). The first move is applied: u_k = u_{k−1} + Δu_0.

:class:`LinearMPC` is the same controller for a fixed discrete model ``x⁺ = F x + G u + h``
(no vehicle), for teaching and for tests against Wang (2009) and python-control.

When the QP fails (or its move breaks a hard limit by more than 1e-9), the controller applies the
next move of the previous plan if that move satisfies the input and rate limits from u_{k−1}
("shifted_plan"), else holds u_{k−1} ("hold"; moved toward the input bounds at the maximum rate if
u_{k−1} lies outside them). :attr:`StepInfo.fallback` says which; never a silent wrong input.
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg

from ._validation import as_vector, check_int, check_positive, check_radians
from .conventions import INPUT_UNITS, INPUTS, N_INPUTS, N_STATES, STATE_UNITS, STATES
from .discretize import discretize
from .dynamics import check_vehicle
from .exceptions import ConfigurationError
from .linearize import linearize
from .prediction import state_prediction
from .qp import CondensedQPBuilder, QPResult, QPSolver
from .vehicles.npsauv import NPSAUV

__all__ = ["LinearMPC", "MPCConfig", "MPCController", "StepInfo"]

_MOVE_TOL = 1e-9
"""A solver move outside a hard limit by more than this fraction of the input's per-step rate
limit (the QP variable scale) is a failure; smaller excursions are clipped away."""


@dataclass(frozen=True)
class StepInfo:
    """What happened in one controller step.

    Attributes
    ----------
    status : str
        The QP status (:class:`auvlab.qp.QPResult`), or "move_violates_limits" when a "solved"
        move broke a hard input/rate limit by more than 1e-9 of the input's per-step rate limit.
    success : bool
        True when the QP's own move was applied.
    fallback : str or None
        None, "shifted_plan" or "hold" (see the module docstring).
    cost : float
        QP objective: the cost (15) of the plan plus the slack penalty (NaN on failure).
    iterations : int or None
        Solver iterations.
    max_violation : float
        Largest violation of the QP constraints by the returned solution (physical units).
    slack : float
        Slack of the soft state bounds (0 when they hold or are hard).
    timings : dict of str to float
        Seconds spent in "linearize", "discretize", "predict", "build" (QP assembly, terminal
        weight), "qp" (solver) and "total" (time.perf_counter).
    predicted_states : (nx, Np) ndarray
        Predicted absolute states x_{k+1} … x_{k+Np} of the applied plan (linear model).
    planned_inputs : (nu, Nc) ndarray
        Planned absolute controlled inputs u_k … u_{k+Nc−1}.
    terminal : str
        Terminal weight used: "Q", "dare", "matrix", or "Q (dare failed)".
    """

    status: str
    success: bool
    fallback: str | None
    cost: float
    iterations: int | None
    max_violation: float
    slack: float
    timings: dict[str, float]
    predicted_states: np.ndarray
    planned_inputs: np.ndarray
    terminal: str = "Q"


@dataclass(frozen=True)
class MPCConfig:
    """The resolved settings of a controller (SI units, radians, per-step rate limits).

    Attributes
    ----------
    inputs : tuple of str
        Controlled inputs (the others are held at u_{k−1}).
    Np, Nc : int
        Prediction and control horizons.
    dt : float
        Sample time [s].
    Q : (nx, nx) ndarray
        State weight.
    R : (nu, nu) ndarray
        Move weight (per step).
    P : str or ndarray
        "Q", "dare" or an (nx, nx) terminal weight.
    x_ref : (nx,) ndarray
        Reference X_M.
    u_min, u_max : (nu,) ndarray
        Absolute input bounds (±inf: none).
    du_min, du_max : (nu,) ndarray
        Move bounds per step (the per-second limits × dt).
    state_index : tuple of int
        Bounded states.
    x_min, x_max : ndarray
        Their bounds.
    soft : bool
        Whether the state bounds are soft.
    penalty : float
        Exact-penalty weight of the slack.
    solver : str
        QP backend.
    """

    inputs: tuple[str, ...]
    Np: int
    Nc: int
    dt: float
    Q: np.ndarray
    R: np.ndarray
    P: str | np.ndarray
    x_ref: np.ndarray
    u_min: np.ndarray
    u_max: np.ndarray
    du_min: np.ndarray
    du_max: np.ndarray
    state_index: tuple[int, ...] = ()
    x_min: np.ndarray = field(default_factory=lambda: np.zeros(0))
    x_max: np.ndarray = field(default_factory=lambda: np.zeros(0))
    soft: bool = True
    penalty: float = 1e4
    solver: str = "proxsuite"


# ---------------------------------------------------------------------------------------------
# Argument resolution
# ---------------------------------------------------------------------------------------------


def _named_weights(value: object, names: Sequence[str], what: str) -> object:
    """A weight given as {name: w} becomes the diagonal vector; arrays pass through."""
    if isinstance(value, Mapping):
        vec = np.zeros(len(names))
        for key, w in value.items():
            if key not in names:
                raise ConfigurationError(
                    f"{what}: unknown name {key!r}; expected one of {list(names)}"
                )
            vec[list(names).index(key)] = float(w)
        return vec
    return value


def _pair(value: object, what: str) -> tuple[float, float]:
    """(lo, hi) from a pair (None = unbounded) or a scalar (symmetric ±)."""
    if np.ndim(value) == 0:
        v = float(value)  # type: ignore[arg-type]
        if v < 0:
            raise ConfigurationError(
                f"{what}: expected a magnitude >= 0 or a (lo, hi) pair, got {v}"
            )
        return -v, v
    try:
        lo, hi = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ConfigurationError(f"{what}: expected a (lo, hi) pair, got {value!r}") from None
    lo = -np.inf if lo is None else float(lo)
    hi = np.inf if hi is None else float(hi)
    if np.isnan(lo) or np.isnan(hi):
        raise ConfigurationError(f"{what}: expected numbers or None, got {value!r}")
    return lo, hi


def _bounds_by_name(
    spec: Mapping[str, object] | None,
    names: Sequence[str],
    what: str,
    units: Mapping[str, str],
    *,
    symmetric_scalar: bool,
) -> tuple[np.ndarray, np.ndarray]:
    lo = np.full(len(names), -np.inf)
    hi = np.full(len(names), np.inf)
    if spec is None:
        return lo, hi
    if not isinstance(spec, Mapping):
        raise ConfigurationError(f"{what}: expected a dict {{name: (lo, hi)}}, got {spec!r}")
    for key, val in spec.items():
        if key not in names:
            raise ConfigurationError(f"{what}: unknown name {key!r}; expected one of {list(names)}")
        if not symmetric_scalar and np.ndim(val) == 0:
            raise ConfigurationError(f"{what}[{key!r}]: expected a (lo, hi) pair, got {val!r}")
        a, b = _pair(val, f"{what}[{key!r}]")
        if units.get(key, "").startswith("rad"):
            for v in (a, b):
                if np.isfinite(v):
                    check_radians(v, f"{what}[{key!r}]")
        i = list(names).index(key)
        lo[i], hi[i] = a, b
    return lo, hi


def _cost_relevant_states(F: np.ndarray, Q: np.ndarray) -> np.ndarray:
    """Indices of the weighted states and of every state that influences them through F.

    States outside this set (for the AUV: the positions x, y, z and the heading ψ, which no
    force depends on) cannot change the cost, so the DARE is solved on the rest: on the full
    state the integrators x, y, ψ are unweighted and not stabilizable from (n, δ_s), and scipy's
    solver has no solution.
    """
    tol = 1e-12 * max(1.0, float(np.abs(F).max()))
    inside = np.any(Q != 0, axis=0) | np.any(Q != 0, axis=1)
    pattern = np.abs(F) > tol
    while True:
        grown = inside | np.any(pattern[inside], axis=0)
        if np.array_equal(grown, inside):
            return np.flatnonzero(inside)
        inside = grown


# ---------------------------------------------------------------------------------------------
# The shared receding-horizon core
# ---------------------------------------------------------------------------------------------


class _RecedingHorizon:
    """QP assembly, solve, move check and fallback, shared by both controllers."""

    def _setup(
        self,
        *,
        nx: int,
        nu: int,
        Np: int,
        Nc: int | None,
        Q: object,
        R: object,
        P: object,
        x_ref: object,
        u_min: np.ndarray,
        u_max: np.ndarray,
        du_min: np.ndarray,
        du_max: np.ndarray,
        state_index: Sequence[int],
        x_min: np.ndarray,
        x_max: np.ndarray,
        soft: bool,
        penalty: float,
        slack_scale: object | None,
        solver: str | QPSolver,
    ) -> None:
        self.Np = check_int(Np, "Np", minimum=1)
        self.Nc = self.Np if Nc is None else check_int(Nc, "Nc", minimum=1)
        if self.Nc > self.Np:
            raise ConfigurationError(f"Nc: expected 1 <= Nc <= Np = {self.Np}, got {self.Nc}")
        self.nx, self.nu = nx, nu
        self.x_ref = as_vector(x_ref, "x_ref", nx)
        if isinstance(P, str):
            if P not in ("Q", "dare"):
                raise ConfigurationError(f"P: expected 'Q', 'dare' or an array, got {P!r}")
            self._P_mode = P
            P_fixed = None
        else:
            self._P_mode = "matrix"
            P_fixed = P
        self.builder = CondensedQPBuilder(
            self.Np,
            self.Nc,
            Q,
            R,
            P_fixed,
            u_min=u_min,
            u_max=u_max,
            du_min=du_min,
            du_max=du_max,
            state_index=state_index,
            x_min=x_min,
            x_max=x_max,
            soft=soft,
            penalty=penalty,
            slack_scale=slack_scale,
        )
        if self.builder.nx != nx or self.builder.nu != nu:
            raise ConfigurationError(
                f"Q, R: expected weights for {nx} states and {nu} inputs, got "
                f"{self.builder.nx} and {self.builder.nu}"
            )
        self.solver = solver if isinstance(solver, QPSolver) else QPSolver(solver)
        self._plan: np.ndarray | None = None  # remaining moves (m, nu) after the applied one

    def reset(self) -> None:
        """Forget the previous plan and the solver's warm start."""
        self._plan = None
        self.solver.reset()

    def _terminal(self, F: np.ndarray, G: np.ndarray) -> tuple[np.ndarray | None, str]:
        """Terminal weight for this step: None (the builder's P) or the DARE solution."""
        if self._P_mode != "dare":
            return None, self._P_mode
        b = self.builder
        sub = _cost_relevant_states(F, b.Q)
        Fs, Gs, Qs = F[np.ix_(sub, sub)], G[sub], b.Q[np.ix_(sub, sub)]
        try:
            Ps = scipy.linalg.solve_discrete_are(Fs, Gs, Qs, b.R)
        except (np.linalg.LinAlgError, ValueError):
            return None, "Q (dare failed)"
        Ps = 0.5 * (Ps + Ps.T)
        if not np.all(np.isfinite(Ps)) or np.linalg.eigvalsh(Ps).min() < -1e-8 * max(
            1.0, float(np.abs(Ps).max())
        ):
            return None, "Q (dare failed)"
        Pd = np.zeros_like(b.Q)
        Pd[np.ix_(sub, sub)] = Ps
        return Pd, "dare"

    def _solve(
        self,
        X_free: np.ndarray,
        S: np.ndarray,
        u_prev: np.ndarray,
        F: np.ndarray,
        G: np.ndarray,
        timings: dict[str, float],
    ) -> tuple[np.ndarray, StepInfo]:
        """Return the new controlled input (nu,) and the StepInfo (timings filled in later)."""
        nu, Nc, Np = self.nu, self.Nc, self.Np
        t0 = time.perf_counter()
        Pk, terminal = self._terminal(F, G)
        qp = self.builder.build(X_free, S, self.x_ref, u_prev, P=Pk)
        lo, hi = self.builder.first_move_bounds(u_prev)
        tol = _MOVE_TOL * self.builder.scale_u
        t1 = time.perf_counter()
        res: QPResult = self.solver.solve(qp)
        t2 = time.perf_counter()
        timings["build"] = t1 - t0
        timings["qp"] = t2 - t1

        status = res.status
        fallback: str | None = None
        du_plan: np.ndarray
        if res.success:
            du_plan = res.du.reshape(Nc, nu)
            move = du_plan[0]
            if np.any(move < lo - tol) or np.any(move > hi + tol):
                status = "move_violates_limits"
            else:
                du_plan = du_plan.copy()
                du_plan[0] = np.clip(move, lo, hi)
        success = res.success and status == res.status
        if success:
            self._plan = du_plan[1:].copy()
        else:
            shifted = self._shifted_plan(lo, hi, tol)
            if shifted is not None:
                fallback = "shifted_plan"
                du_plan = np.zeros((Nc, nu))
                du_plan[: shifted.shape[0]] = shifted
                self._plan = shifted[1:].copy()
            else:
                fallback = "hold"
                du_plan = np.zeros((Nc, nu))
                du_plan[0] = np.clip(0.0, lo, hi)  # toward the bounds if u_prev is outside
                self._plan = None
        u_new = u_prev + du_plan[0]
        dU = du_plan.reshape(-1)
        X = (X_free + S @ dU).reshape(Np, -1).T
        U = (u_prev[:, None] + np.cumsum(du_plan, axis=0).T).reshape(nu, Nc)
        info = StepInfo(
            status=status,
            success=success,
            fallback=fallback,
            cost=res.objective if success else float("nan"),
            iterations=res.iterations,
            max_violation=res.max_violation,
            slack=res.slack if success else float("nan"),
            timings=timings,
            predicted_states=X,
            planned_inputs=U,
            terminal=terminal,
        )
        return u_new, info

    def _shifted_plan(self, lo: np.ndarray, hi: np.ndarray, tol: np.ndarray) -> np.ndarray | None:
        """The rest of the previous plan, if it exists and its next move is within the limits."""
        prev = self._plan
        if prev is None or prev.shape[0] == 0:
            return None
        move = prev[0]
        if np.any(move < lo - tol) or np.any(move > hi + tol):
            return None
        out = prev.copy()
        out[0] = np.clip(move, lo, hi)
        return out


# ---------------------------------------------------------------------------------------------
# Controllers
# ---------------------------------------------------------------------------------------------


class LinearMPC(_RecedingHorizon):
    """Constrained Δu-MPC of a fixed discrete model ``x_{k+1} = F x_k + G u_k + h``.

    Parameters
    ----------
    F : (nx, nx) array_like
    G : (nx, nu) array_like
        Discrete model (absolute coordinates).
    h : (nx,) array_like, optional
        Affine term (default zero).
    Np : int
        Prediction horizon.
    Nc : int, optional
        Control horizon (default Np); the input is held after Nc moves.
    Q : (nx,) or (nx, nx) array_like
        State weight; R : (nu,) or (nu, nu) array_like, move weight.
    P : "Q", "dare" or (nx, nx) array_like
        Terminal weight (default "Q").
    x_ref : (nx,) array_like
        State reference.
    u_min, u_max, du_min, du_max : (nu,) array_like, optional
        Absolute input bounds and per-step move bounds.
    state_index : sequence of int
        Bounded states; x_min, x_max their bounds.
    soft, penalty, slack_scale
        Soft state bounds (see :class:`auvlab.qp.CondensedQPBuilder`).
    solver : str or QPSolver
        "proxsuite" (default) or a qpsolvers backend name.

    Examples
    --------
    >>> import numpy as np
    >>> mpc = LinearMPC([[0.9]], [[0.1]], Np=10, Q=[1.0], R=[0.01], x_ref=[1.0],
    ...                 du_min=[-0.5], du_max=[0.5])
    >>> u, info = mpc.step([0.0], [0.0])
    >>> info.status, float(u[0])
    ('solved', 0.5)
    """

    def __init__(
        self,
        F: object,
        G: object,
        *,
        h: object | None = None,
        Np: int,
        Nc: int | None = None,
        Q: object,
        R: object,
        P: object = "Q",
        x_ref: object,
        u_min: object | None = None,
        u_max: object | None = None,
        du_min: object | None = None,
        du_max: object | None = None,
        state_index: Sequence[int] = (),
        x_min: object | None = None,
        x_max: object | None = None,
        soft: bool = False,
        penalty: float = 1e4,
        slack_scale: object | None = None,
        solver: str | QPSolver = "proxsuite",
    ) -> None:
        Np_i = check_int(Np, "Np", minimum=1)
        Nc_i = Np_i if Nc is None else check_int(Nc, "Nc", minimum=1)
        if Nc_i > Np_i:
            raise ConfigurationError(f"Nc: expected 1 <= Nc <= Np = {Np_i}, got {Nc_i}")
        self.prediction = state_prediction(F, G, Np_i, Nc_i, h)
        self.F = np.asarray(F, dtype=float)
        self.G = np.asarray(G, dtype=float)
        nx, nu = self.prediction.nx, self.prediction.nu
        self._setup(
            nx=nx,
            nu=nu,
            Np=Np_i,
            Nc=Nc_i,
            Q=Q,
            R=R,
            P=P,
            x_ref=x_ref,
            u_min=u_min,
            u_max=u_max,
            du_min=du_min,
            du_max=du_max,
            state_index=state_index,
            x_min=x_min,
            x_max=x_max,
            soft=soft,
            penalty=penalty,
            slack_scale=slack_scale,
            solver=solver,
        )

    def step(self, x: object, u_prev: object) -> tuple[np.ndarray, StepInfo]:
        """One receding-horizon step from state ``x`` (nx,) and last input ``u_prev`` (nu,).

        Returns
        -------
        u : (nu,) ndarray
            Input to apply, ``u_prev + Δu_0``.
        info : StepInfo
        """
        t0 = time.perf_counter()
        xv = as_vector(x, "x", self.nx)
        up = as_vector(u_prev, "u_prev", self.nu)
        p = self.prediction
        X_free = p.Sx @ xv + p.Su @ up + p.c
        timings = {"linearize": 0.0, "discretize": 0.0, "predict": time.perf_counter() - t0}
        u_new, info = self._solve(X_free, p.Sdu, up, self.F, self.G, timings)
        timings["total"] = time.perf_counter() - t0
        return u_new, info


class MPCController(_RecedingHorizon):
    """Successive-linearization MPC of the AUV (Ghenaati & Aghaei 2016, sec. 3).

    Parameters
    ----------
    vehicle : NPSAUV, optional
        The vehicle model used for prediction (default ``NPSAUV()``).
    inputs : sequence of str, default ("n", "delta_s")
        Controlled inputs, in the order of R and of the QP variables; the other inputs are held
        at their value in u_{k−1}.
    Np : int
        Prediction horizon (samples).
    Nc : int, optional
        Control horizon, ``1 <= Nc <= Np`` (default Np).
    dt : float, default 0.25
        Sample time [s] (the paper's 250 ms).
    Q : (12,) or (12, 12) array_like, or dict {state name: weight}
        State weight (per unit² of each state: m, rad, m/s, rad/s).
    R : (nu,) or (nu, nu) array_like, or dict {input name: weight}
        Weight on each move (per RPM² or rad²).
    P : "Q", "dare" or (12, 12) array_like, default "Q"
        Terminal weight: Q; or the DARE solution ``scipy.linalg.solve_discrete_are(F, G, Q, R)``
        of the current (F, G) at each step (an approximation: R then weighs the input deviation,
        not the move), with a fallback to Q when it has no stabilizing solution (reported in
        :attr:`StepInfo.terminal`); or a fixed matrix.
    x_ref : (12,) array_like
        Reference X_M (SI, rad).
    input_bounds : dict {input name: (lo, hi)}, optional
        Absolute bounds (planes in rad, n in RPM; None = unbounded side).
    rate_bounds_per_s : dict {input name: max or (lo, hi)}, optional
        Rate limits PER SECOND (rad/s, RPM/s), converted to per-step move bounds with dt.
    state_bounds : dict {state name: (lo, hi)}, optional
        Bounds on the predicted states over the horizon (e.g. ``{"theta": (-0.52, 0.52),
        "z": (None, 11.0)}``).
    soft : bool, default True
        Soften the state bounds with one slack (input and rate limits are always hard).
    penalty : float, default 1e5
        Exact-penalty weight of the slack.
    slack_scale : dict {state name: σ}, optional
        How much one unit of slack relaxes each bounded state (default 1 in its unit).
    solver : str or QPSolver, default "proxsuite"

    Raises
    ------
    ConfigurationError
        Bad horizon, unknown name, weight not PSD, dt <= 0, wrong shapes.
    UnitError
        An angle bound larger than 2π (degrees given where radians are expected).
    InfeasibleError
        A lower bound above its upper bound, or a negative rate limit.

    Notes
    -----
    Per step: (A, B, d) = linearize(x_k, u_{k−1}); (F, G, h) = ZOH(Δt); the deviation
    prediction X̃ = S_Δu ΔU + c (x̃_0 = 0, ũ_{−1} = 0) gives the absolute prediction
    X = x_k + X̃; the QP is eq. (15) with Table 2's limits; u_k = u_{k−1} + Δu_0.
    Everything that does not depend on (x_k, u_{k−1}) (stacked weights, index arrays, the QP
    workspace) is built once in the constructor.

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> x0, u0 = auv.trim(speed=1.0, depth=10.0)
    >>> mpc = auv.MPCController(Np=5, Q={"u": 400.0, "theta": 400.0, "q": 400.0},
    ...                         R={"n": 0.01, "delta_s": 300.0}, x_ref=x0,
    ...                         input_bounds={"n": (0.0, 1800.0)},
    ...                         rate_bounds_per_s={"n": 40.0, "delta_s": np.deg2rad(4.0)})
    >>> u, info = mpc.step(x0, u0)
    >>> info.success, info.fallback, bool(abs(u[4] - u0[4]) <= 10.0 + 1e-9)
    (True, None, True)
    """

    def __init__(
        self,
        vehicle: NPSAUV | None = None,
        *,
        inputs: Sequence[str] = ("n", "delta_s"),
        Np: int,
        Nc: int | None = None,
        dt: float = 0.25,
        Q: object,
        R: object,
        P: object = "Q",
        x_ref: object,
        input_bounds: Mapping[str, object] | None = None,
        rate_bounds_per_s: Mapping[str, object] | None = None,
        state_bounds: Mapping[str, object] | None = None,
        soft: bool = True,
        penalty: float = 1e5,
        slack_scale: Mapping[str, float] | None = None,
        solver: str | QPSolver = "proxsuite",
    ) -> None:
        self.vehicle = check_vehicle(vehicle)
        if isinstance(inputs, str):
            inputs = (inputs,)
        inputs = tuple(inputs)
        if not inputs:
            raise ConfigurationError("inputs: expected at least one input name, got none")
        for name in inputs:
            if name not in INPUTS:
                raise ConfigurationError(
                    f"inputs: unknown name {name!r}; expected one of {list(INPUTS)}"
                )
        if len(set(inputs)) != len(inputs):
            raise ConfigurationError(f"inputs: names must be distinct, got {list(inputs)}")
        self.inputs = inputs
        self.input_indices = np.array([INPUTS.index(n) for n in inputs])
        self.dt = check_positive(dt, "dt")
        u_min, u_max = _bounds_by_name(
            input_bounds, inputs, "input_bounds", INPUT_UNITS, symmetric_scalar=False
        )
        r_lo, r_hi = _bounds_by_name(
            rate_bounds_per_s, inputs, "rate_bounds_per_s", INPUT_UNITS, symmetric_scalar=True
        )
        x_lo, x_hi = _bounds_by_name(
            state_bounds, STATES, "state_bounds", STATE_UNITS, symmetric_scalar=False
        )
        bounded = [i for i in range(N_STATES) if np.isfinite(x_lo[i]) or np.isfinite(x_hi[i])]
        sigma = None
        if slack_scale is not None:
            sig_all = _named_weights(dict(slack_scale), STATES, "slack_scale")
            sig_all = np.where(np.asarray(sig_all) > 0, sig_all, 1.0)
            sigma = sig_all[bounded]
        Qv = _named_weights(Q, STATES, "Q")
        Rv = _named_weights(R, inputs, "R")
        self._setup(
            nx=N_STATES,
            nu=len(inputs),
            Np=Np,
            Nc=Nc,
            Q=Qv,
            R=Rv,
            P=P,
            x_ref=x_ref,
            u_min=u_min,
            u_max=u_max,
            du_min=r_lo * self.dt,
            du_max=r_hi * self.dt,
            state_index=bounded,
            x_min=x_lo[bounded],
            x_max=x_hi[bounded],
            soft=soft,
            penalty=penalty,
            slack_scale=sigma,
            solver=solver,
        )
        b = self.builder
        self.config = MPCConfig(
            inputs=inputs,
            Np=self.Np,
            Nc=self.Nc,
            dt=self.dt,
            Q=b.Q,
            R=b.R,
            P=self._P_mode if self._P_mode != "matrix" else b.P,
            x_ref=self.x_ref,
            u_min=b.u_min,
            u_max=b.u_max,
            du_min=b.du_min,
            du_max=b.du_max,
            state_index=tuple(int(i) for i in bounded),
            x_min=b.x_min,
            x_max=b.x_max,
            soft=b.soft,
            penalty=b.penalty,
            solver=self.solver.solver,
        )

    def step(self, x: object, u_prev: object) -> tuple[np.ndarray, StepInfo]:
        """One MPC sample: the input to apply on [t_k, t_k + dt).

        Parameters
        ----------
        x : (12,) array_like
            Measured state x_k.
        u_prev : (5,) array_like
            The input applied on the previous interval, u_{k−1}.

        Returns
        -------
        u : (5,) ndarray
            u_{k−1} with the controlled inputs moved by Δu_0; always within the hard input and
            rate limits.
        info : StepInfo
        """
        t0 = time.perf_counter()
        xv = as_vector(x, "x", N_STATES, labels=STATES)
        up = as_vector(u_prev, "u_prev", N_INPUTS, labels=INPUTS)
        lin = linearize(self.vehicle, xv, up, inputs=self.inputs)
        t1 = time.perf_counter()
        disc = discretize(lin.A, lin.B, self.dt, lin.drift)
        t2 = time.perf_counter()
        pred = state_prediction(disc.F, disc.G, self.Np, self.Nc, disc.h)
        X_free = np.tile(xv, self.Np) + pred.c
        t3 = time.perf_counter()
        timings = {"linearize": t1 - t0, "discretize": t2 - t1, "predict": t3 - t2}
        u_sel, info = self._solve(X_free, pred.Sdu, up[self.input_indices], disc.F, disc.G, timings)
        u_new = up.copy()
        u_new[self.input_indices] = u_sel
        timings["total"] = time.perf_counter() - t0
        return u_new, info
