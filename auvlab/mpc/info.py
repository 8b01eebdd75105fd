"""What a controller reports: its resolved settings, each step's outcome, the plan it applies.

:class:`MPCConfig` is a controller's problem in the user's terms (inputs by name, x_ref),
:class:`StepInfo` the record of one step, :func:`receding_horizon_move` and
:func:`planned_inputs` the plan ΔU turned into absolute inputs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_vector
from ..exceptions import DimensionError
from .problem import PENALTY, SOFT_VEHICLE, MPCProblem

__all__ = ["MPCConfig", "StepInfo", "planned_inputs", "receding_horizon_move"]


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
    soft: bool = SOFT_VEHICLE
    penalty: float = PENALTY
    solver: str = "proxsuite"

    @classmethod
    def of(
        cls, problem: MPCProblem, inputs: tuple[str, ...], x_ref: np.ndarray, solver: str
    ) -> MPCConfig:
        """The settings of a controller of ``problem`` (a matrix terminal weight is given as P)."""
        p = problem
        return cls(
            inputs, p.Np, p.Nc, 0.0 if p.dt is None else p.dt, p.Q, p.R,
            p.P if p.terminal == "matrix" else p.terminal, x_ref, p.u_min, p.u_max, p.du_min,
            p.du_max, tuple(int(i) for i in p.state_index), p.x_min, p.x_max, p.soft, p.penalty,
            solver,
        )  # fmt: skip


@dataclass(frozen=True)
class StepInfo:
    """What happened in one controller step.

    Attributes
    ----------
    status : str
        The QP status (:class:`~auvlab.mpc.solvers.QPResult`), or "move_violates_limits" when a
        "solved" move broke a hard input/rate limit by more than 1e-6 of the input's per-step
        rate limit, "invalid_answer" when a "solved" answer was not finite or had the wrong
        length, "error" when the solver raised (see ``error``).
    success : bool
        True when the QP's own move was applied.
    fallback : str or None
        None, "shifted_plan" or "hold" (:mod:`auvlab.mpc.horizon`).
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
        Terminal weight used: "Q", "dare", "lqr", "matrix", or the fallback to Q with its
        reason: "Q (dare failed)", "Q (lqr failed)" (the Δu-augmented model has no
        stabilizing DARE solution), "Q (no target)".
    qp_solver : str
        Backend whose answer was used: "proxsuite", the exact solver of the cold-start route
        ("daqp", or "newton": its active-set Newton iterations on a large QP, certified by
        :func:`~auvlab.mpc.solvers.polish`, :func:`~auvlab.mpc.solvers.exact.solve_cold`), or
        the exact fallback ("daqp") when ProxQP failed or its answer could not be certified
        (:class:`~auvlab.mpc.solvers.QPResult`).
    qp_route : str
        Which route of the solver answered (:attr:`~auvlab.mpc.solvers.QPResult.route`):
        "proxsuite", "cold_start" (the exact solver on a QP without a warm ProxQP workspace:
        the first of a run, after ``reset()`` or after a failure), "fallback" or "qpsolvers".
    target : str or None
        Status of the steady-state target (``"optimal"``, ``"unreachable"``, ``"failed"``,
        :mod:`auvlab.mpc.target`) when the controller computes one (``P="lqr"``), else None.
    estimate : (nx,) ndarray or None
        The state estimate the controller used, when it comes from an estimator
        (:class:`auvlab.mpc.offset_free.OffsetFreeController`), else None.
    slacks : tuple of float
        The slack of each soft output (in the order of the bounded states), a fraction of its
        bound scale (empty without soft bounds or on failure); ``slack`` is their maximum.
    penalty_margin : float or None
        The exact-penalty margin 1 − σ_j Σλ_j / ρ, the smallest over the soft outputs whose slack
        is zero (:mod:`auvlab.mpc.penalty`); None without soft bounds.
    penalty_exact : bool or None
        False when a slack is positive although the hard QP is feasible (ρ too small).
    input_bounds_relaxed : bool
        True when ``u_prev`` was outside a hard input limit, so that this step's input bounds
        were relaxed to "toward the limit at the full rate" (the applied input may then still
        be outside the limit; ``max_violation`` is measured against the relaxed bounds).
    error : str or None
        ``"TypeName: message"`` of an exception caught in this step (a QP backend, the solver
        object itself, or the DARE of a ``P="dare"`` terminal weight); the step then went on
        through the fallback chain. None when nothing raised.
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
    qp_solver: str = "proxsuite"
    target: str | None = None
    estimate: np.ndarray | None = None
    slacks: tuple[float, ...] = ()
    penalty_margin: float | None = None
    penalty_exact: bool | None = None
    error: str | None = None
    qp_route: str = "proxsuite"
    input_bounds_relaxed: bool = False


def _moves(delta_u: ArrayLike, u_prev: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
    """ΔU as (Nc, nu) moves and u_prev as (nu,), validated."""
    up = as_vector(u_prev, "u_prev")
    du = as_vector(delta_u, "delta_u")
    if du.size == 0 or du.size % up.size:
        raise DimensionError(
            f"delta_u: expected Nc·nu entries (a positive multiple of nu = len(u_prev) = "
            f"{up.size}), got shape {du.shape}"
        )
    return du.reshape(-1, up.size), up


def receding_horizon_move(delta_u: ArrayLike, u_prev: ArrayLike) -> np.ndarray:
    """The input to apply now: the previous input plus the FIRST move of the plan.

    Parameters
    ----------
    delta_u : (Nc·nu,) array_like
        The planned moves ΔU = [Δu_0; Δu_1; …; Δu_{Nc−1}], time-major (e.g.
        :attr:`auvlab.mpc.QPResult.du`).
    u_prev : (nu,) array_like
        The input applied on the previous sample, u_{k−1}.

    Returns
    -------
    u : (nu,) ndarray
        ``u_k = u_{k−1} + Δu_0``.

    Raises
    ------
    DimensionError
        ``len(delta_u)`` is not a positive multiple of ``len(u_prev)``.
    NonFiniteError
        A NaN or infinite entry.

    Notes
    -----
    The receding-horizon principle (Wang 2009, sec. 1.3; Ghenaati & Aghaei 2016, sec. 3): of the
    optimal plan only the first move is applied; at the next sample the problem is solved again
    from the measured state. The controllers apply this move after checking it against the hard
    limits (:mod:`auvlab.mpc.horizon`).

    Examples
    --------
    >>> receding_horizon_move([1.0, 10.0, 2.0, 20.0], [0.5, 5.0]).tolist()
    [1.5, 15.0]
    """
    moves, up = _moves(delta_u, u_prev)
    return up + moves[0]


def planned_inputs(delta_u: ArrayLike, u_prev: ArrayLike) -> np.ndarray:
    """The plan in absolute inputs: ``u_j = u_{k−1} + Δu_0 + … + Δu_j``, j = 0 … Nc−1.

    Parameters
    ----------
    delta_u : (Nc·nu,) array_like
        Time-major moves, as in :func:`receding_horizon_move`.
    u_prev : (nu,) array_like
        u_{k−1}.

    Returns
    -------
    U : (nu, Nc) ndarray
        One row per input, one column per planned step (after Nc the input is held at the last
        column). :attr:`StepInfo.planned_inputs` holds this for the applied plan.

    Raises
    ------
    DimensionError
        ``len(delta_u)`` is not a positive multiple of ``len(u_prev)``.
    NonFiniteError
        A NaN or infinite entry.

    Notes
    -----
    The cumulative sum of eq. (14) of Ghenaati & Aghaei (2016), U = 1 ⊗ u_{−1} + L ΔU with
    L = tril(1_{Nc×Nc}) ⊗ I_nu.

    Examples
    --------
    >>> planned_inputs([1.0, 10.0, 2.0, 20.0], [0.5, 5.0]).tolist()
    [[1.5, 3.5], [15.0, 35.0]]
    """
    moves, up = _moves(delta_u, u_prev)
    return (up + np.cumsum(moves, axis=0)).T
