"""Constrained MPC by successive linearization: the controllers of Ghenaati & Aghaei (2016).

At every sample k, :meth:`MPCController.step` linearizes the nonlinear vehicle at the measured
state x_k and the last applied input u_{k−1} (keeping the drift f(x_k, u_{k−1})), discretizes it
exactly (ZOH, Δt), predicts the states over Np steps in deviation coordinates (eq. 14 corrected,
:func:`auvlab.state_prediction`) and hands the prediction to its
:class:`~auvlab.mpc.horizon.RecedingHorizon`: the condensed QP of eq. (15) with the Table 2
limits, solved by a persistent, warm-started ProxQP with exact fallbacks; the first move is
applied, u_k = u_{k−1} + Δu_0.

:class:`LinearMPC` is the same controller for a fixed discrete model ``x⁺ = F x + G u + h``
(no vehicle), for teaching and for tests against Wang (2009) and python-control.

Both are compositions: a validated :class:`~auvlab.mpc.problem.MPCProblem`, a prediction, and
the receding-horizon step that holds the QP builder, the solver and the previous plan.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike

from .._fast import FastModel
from .._validation import (
    PLANE_LIMIT_RAD,
    as_vector,
    check_pitch,
    check_plane_angles,
    check_positive,
)
from ..conventions import (
    INPUT_UNITS,
    INPUTS,
    N_INPUTS,
    N_STATES,
    STATE_UNITS,
    STATES,
    StateIdx,
    name_indices,
)
from ..discretization import discretize, zoh
from ..dynamics import check_vehicle
from ..exceptions import ConfigurationError
from ..kinematics import THETA_SINGULARITY_MARGIN, euler_rate_matrix
from ..prediction import move_prediction, prepare_move_prediction, state_prediction
from ..vehicles.npsauv import NPSAUV
from .horizon import RecedingHorizon
from .info import MPCConfig, StepInfo
from .problem import (
    PENALTY,
    SOFT_VEHICLE,
    MPCProblem,
    ProblemOptions,
    bounds_by_name,
    named_weights,
    state_indices,
)
from .qp import CondensedQPBuilder
from .solvers import QPSolver
from .target import SteadyStateTarget, SteadyStateTracker, steady_state_target
from .terminal import cost_relevant_states
from .threads import BlasThreads

if TYPE_CHECKING:
    from typing_extensions import Unpack

__all__ = ["LinearMPC", "MPCController"]


MAX_DT = 60.0
"""Largest sample time [s] a controller accepts (as the simulation: :mod:`auvlab.simulate`)."""


def _check_weight_size(value: ArrayLike, name: str, names: Sequence[str]) -> None:
    """A weight given as an array must have one entry (or row) per name, named in the message."""
    if value is None or isinstance(value, (str, bytes)):
        return  # MPCProblem.create names these
    shape = np.shape(value)
    n = len(names)
    if shape not in ((n,), (n, n)) and not (n == 1 and shape == ()):
        from ..exceptions import DimensionError

        raise DimensionError(
            f"{name}: expected {n} weights (one per input {list(names)}) or a ({n}, {n}) matrix, "
            f"got shape {shape}"
        )


class _Controller:
    """What both controllers expose of the receding-horizon step they hold (``horizon``)."""

    blas_threads: int | None = 1
    """BLAS/OpenMP threads during :meth:`step` (set on the instance; None: leave them as they
    are). The limit is entered and left around every step, for a few microseconds
    (:class:`~auvlab.mpc.threads.BlasThreads`): the caller's own thread count is unchanged
    between steps, and a loop outside :func:`~auvlab.simulate.simulate_closed_loop` is as fast
    as one inside it."""

    def __init__(self, horizon: RecedingHorizon) -> None:
        self.horizon = horizon
        self._threads: BlasThreads | None = None
        p = horizon.problem
        self.Np, self.Nc, self.nx, self.nu = p.Np, p.Nc, p.nx, p.nu
        if self.blas_threads is not None:
            self._blas()  # made here: the first step costs what the others do

    def step(self, x: ArrayLike, u_prev: ArrayLike) -> tuple[np.ndarray, StepInfo]:
        """One receding-horizon step: the input to apply on [t_k, t_k + dt).

        Parameters
        ----------
        x : (nx,) array_like
            Measured state x_k ((12,) for :class:`MPCController`).
        u_prev : (nu,) array_like
            The input applied on the previous interval, u_{k−1} (all five inputs for
            :class:`MPCController`).

        Returns
        -------
        u : ndarray
            The input to apply: ``u_prev`` with the controlled inputs moved by Δu_0, always
            within the hard rate limits, and within the hard input limits unless ``u_prev`` is
            already outside them: that input then moves toward its limit at the full rate
            (:class:`~auvlab.mpc.CondensedQPBuilder`'s relaxed bounds), and
            :attr:`StepInfo.input_bounds_relaxed` is True.
        info : StepInfo

        Notes
        -----
        The step runs with ``blas_threads`` BLAS threads (default 1) and restores the caller's
        count when it returns (:class:`~auvlab.mpc.threads.BlasThreads`).
        """
        if self.blas_threads is None:
            return self._step(x, u_prev)
        with self._blas():
            return self._step(x, u_prev)

    def _step(self, x: ArrayLike, u_prev: ArrayLike) -> tuple[np.ndarray, StepInfo]:
        """:meth:`step` without the thread limit (each controller's own)."""
        raise NotImplementedError

    def _blas(self) -> BlasThreads:
        """The thread limit of this controller (made once, rebuilt if ``blas_threads`` changed)."""
        n = int(self.blas_threads or 1)
        if self._threads is None or self._threads.n != n:
            self._threads = BlasThreads(n)
        return self._threads

    @property
    def builder(self) -> CondensedQPBuilder:
        """The QP builder of the controller's problem."""
        return self.horizon.builder

    @property
    def solver(self) -> QPSolver:
        """The QP solver (assignable: a configured :class:`~auvlab.mpc.solvers.QPSolver`)."""
        return self.horizon.solver

    @solver.setter
    def solver(self, solver: QPSolver) -> None:
        self.horizon.solver = solver

    @property
    def x_ref(self) -> np.ndarray:
        """The state reference X_M (nx,)."""
        return self.horizon.x_ref

    def set_reference(self, x_ref: ArrayLike) -> None:
        """Replace the reference X_M without rebuilding the controller.

        Parameters
        ----------
        x_ref : (nx,) array_like
            The new state reference (same units as the state).

        Raises
        ------
        DimensionError
            ``x_ref`` is not an (nx,) vector.
        NonFiniteError
            ``x_ref`` contains NaN or inf.

        Notes
        -----
        Only the stacked reference of the cost changes (the weights, limits and the QP workspace
        stay): the next :meth:`step` gives the move a controller built with ``x_ref`` would give
        in the same state, up to the solver tolerance. The previous plan stays as the warm start
        and as the fallback of the next step (it satisfies the same limits).

        Examples
        --------
        >>> from auvlab.mpc import LinearMPC
        >>> mpc = LinearMPC([[0.9]], [[0.1]], Np=10, Q=[1.0], R=[0.01], x_ref=[1.0],
        ...                 du_min=[-0.5], du_max=[0.5])
        >>> mpc.set_reference([-1.0])
        >>> u, info = mpc.step([0.0], [0.0])
        >>> float(mpc.x_ref[0]), float(u[0])
        (-1.0, -0.5)
        """
        self.horizon.set_reference(x_ref)

    def reset(self) -> None:
        """Forget the previous plan and the solver's warm start."""
        self.horizon.reset()


class LinearMPC(_Controller):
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
    P : "Q", "dare", "lqr" or (nx, nx) array_like
        Terminal weight (default "Q"); "dare": the DARE of (F, G, Q, R) restricted to the
        cost-relevant states (:func:`~auvlab.mpc.terminal.cost_relevant_states`), zero
        elsewhere, Q when it has no stabilizing solution ("Q (dare failed)" in
        :attr:`StepInfo.terminal`); "lqr": the stage cost is taken around the steady-state
        target (x_s, u_s) closest to ``x_ref`` in the Q-norm within the input limits
        (:func:`~auvlab.mpc.target.steady_state_target`, with ``tracked`` states exactly at
        their references) and the terminal weight is the DARE of the Δu-augmented model
        (:mod:`auvlab.mpc.terminal`): with Nc = Np and no constraint active, the first move is
        then the infinite-horizon LQR move.
    x_ref : (nx,) array_like
        State reference.
    tracked : sequence of int, optional
        With ``P="lqr"``: states the target puts exactly at their reference (default none).
    u_min, u_max, du_min, du_max : (nu,) array_like, optional
        Absolute input bounds and per-step move bounds.
    state_index : sequence of int
        Bounded states; x_min, x_max their bounds.
    soft, penalty, slack_scale, slack_quadratic, scale
        Soft state bounds and QP scaling (:class:`~auvlab.mpc.qp.CondensedQPBuilder`); default
        hard, penalty :data:`~auvlab.mpc.problem.PENALTY`.
    solver : str or QPSolver
        "proxsuite" (default: ProxQP with the exact DAQP fallback) or a qpsolvers backend name.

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
        F: ArrayLike,
        G: ArrayLike,
        *,
        h: ArrayLike | None = None,
        Np: int,
        Nc: int | None = None,
        Q: ArrayLike,
        R: ArrayLike,
        P: ArrayLike = "Q",
        x_ref: ArrayLike,
        solver: str | QPSolver = "proxsuite",
        tracked: Sequence[int] = (),
        **options: Unpack[ProblemOptions],
    ) -> None:
        problem = MPCProblem.create(Np, Nc, Q, R, P, **options)
        self.prediction = state_prediction(F, G, problem.Np, problem.Nc, h)
        self.F = np.asarray(F, dtype=float)
        self.G = np.asarray(G, dtype=float)
        nx, nu = self.prediction.nx, self.prediction.nu
        self.h = np.zeros(nx) if h is None else as_vector(h, "h", nx)
        super().__init__(RecedingHorizon(problem, x_ref, solver, nx=nx, nu=nu))
        self.tracked = tuple(int(i) for i in state_indices(tracked, nx, "tracked"))
        self.target: SteadyStateTarget | None = None
        self._target_ref: np.ndarray | None = None

    def _target(self) -> SteadyStateTarget:
        """The steady-state target of the fixed model for the current reference (cached)."""
        ref = self.x_ref
        if (
            self.target is None
            or self._target_ref is None
            or not np.array_equal(ref, self._target_ref)
        ):
            p = self.horizon.problem
            self.target = steady_state_target(
                self.F, self.G, self.h, np.zeros(self.nx), np.zeros(self.nu),
                tracked=self.tracked, reference=ref[list(self.tracked)], u_min=p.u_min,
                u_max=p.u_max, x_ref=ref, W=p.Q,
            )  # fmt: skip
            self._target_ref = ref.copy()
        return self.target

    def _step(self, x: ArrayLike, u_prev: ArrayLike) -> tuple[np.ndarray, StepInfo]:
        """:meth:`step` without the thread limit."""
        t0 = time.perf_counter()
        xv = as_vector(x, "x", self.nx)
        up = as_vector(u_prev, "u_prev", self.nu)
        p = self.prediction
        X_free = p.Sx @ xv + p.Su @ up + p.c
        timings = {"linearize": 0.0, "discretize": 0.0, "predict": time.perf_counter() - t0}
        if self.horizon.problem.terminal != "lqr":
            u_new, info = self.horizon.solve(
                X_free, p.Sdu, up, self.F, self.G, timings, toeplitz=True
            )
        else:
            t = self._target()
            u_new, info = self.horizon.solve(
                X_free, p.Sdu, up, self.F, self.G, timings, target=(t.x_s, t.u_s), toeplitz=True
            )
            info = dataclasses.replace(info, target=t.status)
        timings["total"] = time.perf_counter() - t0
        return u_new, info


class MPCController(_Controller):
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
        Terminal weight: Q; or ``"dare"``, the DARE solution
        ``scipy.linalg.solve_discrete_are(F_s, G_s, Q_s, R)`` of the current (F, G) at each
        step, restricted to the cost-relevant states s (the weighted states and those that
        drive them through F, :func:`~auvlab.mpc.terminal.cost_relevant_states`; zero
        elsewhere: the unweighted integrators x, y, z, ψ of the vehicle have no stabilizing
        DARE solution), an approximation (R then weighs the input deviation, not the move),
        with a fallback to Q when it has no stabilizing solution (reported in
        :attr:`StepInfo.terminal`); or a fixed matrix; or ``"lqr"``: the stage cost is taken
        around the steady-state target (x_s, u_s) of the vehicle for the disturbance estimate
        (:class:`~auvlab.mpc.target.SteadyStateTracker`: level flight, ``tracked`` states at
        their references, within the input limits) and the terminal weight is the DARE of the
        Δu-augmented model [x − x_s; u_{k−1} − u_s] of this step's (F, G)
        (:mod:`auvlab.mpc.terminal`), which completes the cost (15).
    x_ref : (12,) array_like
        Reference X_M (SI, rad).
    tracked : sequence of str, default ("u",)
        With ``P="lqr"``: the states the target puts exactly at their reference.
    input_bounds : dict {input name: (lo, hi)}, optional
        Absolute bounds (planes in rad, n in RPM; None = unbounded side).
    rate_bounds_per_s : dict {input name: max or (lo, hi)}, optional
        Rate limits PER SECOND (rad/s, RPM/s), converted to per-step move bounds with dt.
    state_bounds : dict {state name: (lo, hi)}, optional
        Bounds on the predicted states over the horizon (e.g. ``{"theta": (-0.52, 0.52),
        "z": (None, 11.0)}``).
    soft : bool, default True
        Soften the state bounds with one slack per bounded state (input and rate limits are
        always hard;
        :data:`~auvlab.mpc.problem.SOFT_VEHICLE`).
    penalty : float, default 1e5
        Exact-penalty weight of the slack.
    slack_scale : dict {state name: σ}, optional
        How much one unit of slack relaxes each bounded state (default: its bound, so each slack
        is a fraction of its own bound; 1 in its unit for a zero bound).
    solver : str or QPSolver, default "proxsuite"
        A backend name or a configured :class:`~auvlab.mpc.solvers.QPSolver`; "proxsuite" means
        ProxQP (``polish="auto"``) with the exact DAQP fallback
        (:func:`auvlab.mpc.horizon.default_solver`).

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
    Per step: (A, B, d) = linearize(x_k, u_{k−1}) with the exact Jacobian
    (``method="analytic"``, :mod:`auvlab.jacobian`; central differences for a vehicle whose
    forces have no compiled form); (F, G, h) = ZOH(Δt); the deviation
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
        Q: ArrayLike | Mapping[str, float],
        R: ArrayLike | Mapping[str, float],
        P: ArrayLike = "Q",
        x_ref: ArrayLike,
        input_bounds: Mapping[str, object] | None = None,
        rate_bounds_per_s: Mapping[str, object] | None = None,
        state_bounds: Mapping[str, object] | None = None,
        soft: bool = SOFT_VEHICLE,
        penalty: float = PENALTY,
        slack_scale: Mapping[str, float] | None = None,
        solver: str | QPSolver = "proxsuite",
        tracked: Sequence[str] = ("u",),
    ) -> None:
        self.vehicle = check_vehicle(vehicle)
        self.model = FastModel.of(self.vehicle)  # the fast evaluators, built once per vehicle
        if not isinstance(inputs, (str, Sequence, np.ndarray)):
            raise ConfigurationError(
                f"inputs: expected a sequence of input names such as ('n', 'delta_s'), got "
                f"{inputs!r}"
            )
        self._input_idx = name_indices(inputs, INPUTS, "inputs")
        self.inputs = inputs = tuple(INPUTS[i] for i in self._input_idx)
        self.input_indices = np.array(self._input_idx)
        self.dt = check_positive(dt, "dt", maximum=MAX_DT, unit=" s")
        # a plane angle or plane rate beyond π/2 (rad, rad/s) and a pitch bound beyond π/2 are
        # degrees typed where radians are expected (Table 2's 30° and 4°/s): refused as such
        planes = {name: PLANE_LIMIT_RAD for name in inputs if name != "n"}
        u_min, u_max = bounds_by_name(
            input_bounds, inputs, "input_bounds", INPUT_UNITS, symmetric_scalar=False,
            limits=planes,
        )  # fmt: skip
        r_lo, r_hi = bounds_by_name(
            rate_bounds_per_s, inputs, "rate_bounds_per_s", INPUT_UNITS, symmetric_scalar=True,
            limits=planes,
        )  # fmt: skip
        x_lo, x_hi = bounds_by_name(
            state_bounds, STATES, "state_bounds", STATE_UNITS, symmetric_scalar=False,
            limits={"theta": np.pi / 2},
        )  # fmt: skip
        bounded = [i for i in range(N_STATES) if np.isfinite(x_lo[i]) or np.isfinite(x_hi[i])]
        sigma = None
        if slack_scale is not None:
            sig_all = named_weights(dict(slack_scale), STATES, "slack_scale")
            sig_all = np.where(np.asarray(sig_all) > 0, np.asarray(sig_all), 1.0)
            sigma = sig_all[bounded]
        Qv = named_weights(Q, STATES, "Q")
        Rv = named_weights(R, inputs, "R")
        _check_weight_size(Rv, "R", inputs)
        problem = MPCProblem.create(
            Np, Nc, Qv, Rv, P, u_min=u_min, u_max=u_max, du_min=r_lo * self.dt,
            du_max=r_hi * self.dt, state_index=bounded, x_min=x_lo[bounded], x_max=x_hi[bounded],
            soft=soft, penalty=penalty, slack_scale=sigma, dt=self.dt,
        )  # fmt: skip
        super().__init__(
            RecedingHorizon(problem, x_ref, solver, nx=N_STATES, nu=len(inputs), labels=STATES)
        )
        check_pitch(self.horizon.x_ref[StateIdx.THETA], "x_ref['theta']")
        prepare_move_prediction(self.Np, self.Nc, N_STATES, len(inputs))
        if isinstance(tracked, str):
            tracked = (tracked,)
        for name in tracked:
            if name not in STATES:
                raise ConfigurationError(
                    f"tracked: unknown state {name!r}; expected names from {list(STATES)}"
                )
        self.tracked = tuple(tracked)
        self.disturbance = np.zeros(N_STATES)
        """E d̂ (12,): acceleration biases added to the prediction's drift."""
        self.tracker: SteadyStateTracker | None = None
        self.target: SteadyStateTarget | None = None
        if problem.terminal == "lqr":
            # the rows that must be stationary: the cost-relevant states and the depth rate
            u_probe = np.zeros(N_INPUTS)
            u_probe[INPUTS.index("n")] = 800.0  # a running propeller: the generic pattern of F
            A, B, _ = self._linearize(np.asarray(self.x_ref), u_probe)
            sub = cost_relevant_states(discretize(A, B, self.dt).F, problem.Q)
            self.tracker = SteadyStateTracker(
                self.vehicle, inputs, steady=np.union1d(sub, [StateIdx.Z]),
                tracked=[STATES.index(n) for n in self.tracked], u_min=problem.u_min,
                u_max=problem.u_max, W=problem.Q,
            )  # fmt: skip

    def _linearize(self, xv: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, ...]:
        """(A, B, drift) at (x, u): the exact Jacobian, or central differences."""
        return self.model.linearize(xv, up, self._input_idx)

    def set_disturbance(self, disturbance: ArrayLike) -> None:
        """Set the disturbance estimate E d̂ (12,) added to the drift of every prediction.

        Parameters
        ----------
        disturbance : (12,) array_like
            Acceleration biases in the rows of ẋ (m/s², rad/s² on the velocity rows), e.g.
            ``estimator.model.E @ estimator.d_hat`` (:mod:`auvlab.estimation`). With
            ``P="lqr"`` the target is recomputed for it at the next step.
        """
        self.disturbance = as_vector(disturbance, "disturbance", N_STATES, labels=STATES)

    def reset(self) -> None:
        """Forget the previous plan, the solver's warm start and the target."""
        super().reset()
        if self.tracker is not None:
            self.tracker.reset()

    @property
    def config(self) -> MPCConfig:
        """The resolved settings (SI, radians, per-step rate limits) and the current x_ref."""
        return MPCConfig.of(self.horizon.problem, self.inputs, self.x_ref, self.solver.solver)

    def set_reference(self, x_ref: ArrayLike) -> None:
        """Replace the reference X_M (12,) without rebuilding the controller.

        Parameters
        ----------
        x_ref : (12,) array_like
            The new reference (SI, rad), e.g. ``auv.state_vector(u=1.2, z=10.0)``.

        Raises
        ------
        DimensionError
            ``x_ref`` is not a (12,) vector.
        NonFiniteError
            ``x_ref`` contains NaN or inf (the message names the state).

        Notes
        -----
        The next :meth:`step` gives the move of a controller built with this ``x_ref`` (up to
        the solver tolerance); :attr:`config` is updated. The weights, limits, the QP workspace
        and the warm start are kept, so an outer loop (a reference that changes every few
        samples, integral action on the speed) costs no rebuild.

        Examples
        --------
        >>> import numpy as np, auvlab as auv
        >>> x0, u0 = auv.trim(speed=1.0, depth=10.0)
        >>> mpc = auv.MPCController(Np=5, Q={"u": 400.0, "theta": 400.0, "q": 400.0},
        ...                         R={"n": 0.01, "delta_s": 300.0}, x_ref=x0,
        ...                         rate_bounds_per_s={"n": 40.0, "delta_s": np.deg2rad(4.0)})
        >>> faster = x0.copy()
        >>> faster[auv.StateIdx.U] = 1.2
        >>> mpc.set_reference(faster)
        >>> u, info = mpc.step(x0, u0)
        >>> float(mpc.config.x_ref[auv.StateIdx.U]), bool(u[4] > u0[4])  # speeds the propeller up
        (1.2, True)
        """
        ref = as_vector(x_ref, "x_ref", N_STATES, labels=STATES)
        check_pitch(ref[StateIdx.THETA], "x_ref['theta']")
        self.horizon.set_reference(ref)

    def _step(self, x: ArrayLike, u_prev: ArrayLike) -> tuple[np.ndarray, StepInfo]:
        """:meth:`step` without the thread limit."""
        t0 = time.perf_counter()
        xv = as_vector(x, "x", N_STATES, labels=STATES)
        up = as_vector(u_prev, "u_prev", N_INPUTS, labels=INPUTS)
        if abs(math.cos(xv[StateIdx.THETA])) < THETA_SINGULARITY_MARGIN:
            euler_rate_matrix(xv[StateIdx.PHI], xv[StateIdx.THETA])  # raises, naming theta
        check_pitch(xv[StateIdx.THETA], "x['theta']")
        check_plane_angles(up, "u_prev", INPUTS)
        # linearize(self.vehicle, xv, up, inputs=self.inputs, method="analytic"), without
        # re-validating its arguments; central differences for a vehicle without compiled form
        A, B, drift = self.model.linearize(xv, up, self._input_idx)
        if self.disturbance.any():
            drift = drift + self.disturbance
        t1 = time.perf_counter()
        F, G, h = zoh(A, B, self.dt, drift)  # discretize without re-validating
        t2 = time.perf_counter()
        Sdu, c = move_prediction(F, G, h, self.Np, self.Nc)
        X_free = (c.reshape(self.Np, N_STATES) + xv).reshape(-1)  # x_k + X̃, no tiling
        target = None
        if self.tracker is not None:
            self.target = self.tracker.update(self.x_ref, self.disturbance, up)
            target = (self.target.x_s, self.target.u_s)
        t3 = time.perf_counter()
        timings = {"linearize": t1 - t0, "discretize": t2 - t1, "predict": t3 - t2}
        # a time-invariant (F, G) over the horizon: S is block-Toeplitz
        u_sel, info = self.horizon.solve(
            X_free,
            Sdu,
            up[self.input_indices],
            F,
            G,
            timings,
            target=target,
            toeplitz=True,
        )
        if self.target is not None:
            info = dataclasses.replace(info, target=self.target.status)
        u_new = up.copy()
        u_new[self.input_indices] = u_sel
        timings["total"] = time.perf_counter() - t0
        return u_new, info
