"""Closed-loop and open-loop simulation of the nonlinear vehicle.

The plant is the full 12-state nonlinear model (:func:`auvlab.dynamics.state_derivative`),
integrated between samples with the input held constant (zero-order hold) by the classical
fourth-order Runge–Kutta method with ``substeps`` equal steps per sample. Forward Euler is never
used: at Δt = 0.25 s it would add an error the controller would have to fight.

The controller is any object with a ``dt`` attribute and a ``step(x, u_prev) -> (u, info)`` method,
such as :class:`auvlab.mpc.MPCController`.

The plant is the controller's (or the given) vehicle in still water unless a keyword changes it:
``current=`` puts the vehicle in an ocean current (relative-velocity model of
:mod:`auvlab.disturbances`), ``plant=`` replaces the state derivative by any function
``plant(t, x, u) -> (12,)`` (a different vehicle, a disturbance, an actuator model). Without
either, the integration takes the single-point fast path of :mod:`auvlab.dynamics`.
"""

from __future__ import annotations

import contextlib
import csv
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike
from threadpoolctl import threadpool_limits

from ._fast import FastModel
from ._validation import (
    as_matrix,
    as_vector,
    check_int,
    check_pitch,
    check_plane_angles,
    check_positive,
    check_work_size,
)
from .conventions import INPUTS, N_INPUTS, N_STATES, STATES, StateIdx, input_index, state_index
from .disturbances import Current, current_plant
from .dynamics import check_vehicle
from .exceptions import (
    ConfigurationError,
    DimensionError,
    MissingDependencyError,
    NonFiniteError,
    SingularityError,
)
from .kinematics import THETA_SINGULARITY_MARGIN
from .mpc.threads import BlasThreads
from .vehicles.npsauv import NPSAUV

__all__ = [
    "ClosedLoopResult",
    "Controller",
    "Plant",
    "one_blas_thread",
    "rk4_step",
    "simulate_closed_loop",
    "simulate_open_loop",
]


class Controller(Protocol):
    """What :func:`simulate_closed_loop` needs from a controller."""

    dt: float
    vehicle: NPSAUV

    def step(self, x: np.ndarray, u_prev: np.ndarray) -> tuple[np.ndarray, Any]:
        """Return the input to apply on [t, t + dt) and an info record."""
        ...


Plant = Callable[[float, np.ndarray, np.ndarray], np.ndarray]
"""A plant model: ``plant(t, x, u) -> ẋ`` with t [s], x (12,), u (5,) and ẋ (12,)."""


@contextlib.contextmanager
def one_blas_thread() -> Iterator[None]:
    """Run the enclosed code with one BLAS (and OpenMP) thread, as :func:`simulate_closed_loop`.

    The MPC's matrices are small (12 states, tens of moves): there, OpenBLAS's worker threads
    only add synchronisation, and a multi-threaded 15 × 15 ``expm`` was measured up to 15× slower
    than a single-threaded one on a 2-core machine. Use it around your own loops of many small
    linear-algebra calls (linearizations, Jacobian scans, replayed QPs).

    Examples
    --------
    >>> import numpy as np
    >>> with one_blas_thread():
    ...     float(np.linalg.det(np.eye(3)))
    1.0
    """
    with threadpool_limits(1):
        yield


def rk4_step(
    x: np.ndarray, u: np.ndarray, dt: float, vehicle: NPSAUV, substeps: int = 5
) -> np.ndarray:
    """Advance the nonlinear model by ``dt`` seconds with the input held (RK4, ``substeps`` steps).

    Parameters
    ----------
    x : (12,) ndarray
        State at the start of the interval (SI, rad).
    u : (5,) ndarray
        Input held over the interval (planes in rad, n in RPM).
    dt : float
        Interval length [s].
    vehicle : NPSAUV
        The vehicle (its fast model is built on first use and kept while it lives).
    substeps : int
        Number of equal RK4 steps.

    Returns
    -------
    x_next : (12,) ndarray

    Notes
    -----
    Classical RK4 (e.g. Hairer, Nørsett & Wanner, *Solving ODEs I*, sec. II.1). With 5 substeps of
    0.05 s the local error on the paper's loop is far below the model's own accuracy; see
    ``tests/test_simulate.py`` for the comparison with ``scipy.integrate.solve_ivp`` at tight
    tolerances. Each stage evaluates the model through its compiled single-point form (equal to
    :func:`auvlab.state_derivative` to round-off, a tenth of its cost).

    Raises
    ------
    ConfigurationError
        ``dt`` not > 0, ``substeps`` not an integer >= 1, ``vehicle`` not a vehicle.
    DimensionError
        ``x`` or ``u`` of the wrong shape or complex. A NaN in ``x`` or ``u`` is not refused: it
        gives a NaN ``x_next``, which a closed loop reports as a non-finite state.

    Examples
    --------
    >>> import auvlab as auv
    >>> x0, u0 = auv.trim(auv.NPSAUV(), 1.0, 10.0)
    >>> x1 = rk4_step(x0, u0, 0.25, auv.NPSAUV())
    >>> round(float(x1[auv.StateIdx.X]), 6)   # 1 m/s for 0.25 s
    0.25
    """
    dt = check_positive(dt, "dt", maximum=MAX_SAMPLE_PERIOD, unit=" s")
    substeps = _check_substeps(substeps)
    vehicle = check_vehicle(vehicle)
    # NaN in x or u propagates to a NaN result (the closed loops check every state they keep)
    x = as_vector(x, "x", N_STATES, labels=STATES, finite=False)
    u = as_vector(u, "u", N_INPUTS, labels=INPUTS, finite=False)
    with np.errstate(over="ignore", invalid="ignore"):
        return _rk4_step(x, u, dt, FastModel.of(vehicle), substeps)


def _rk4_step(
    x: np.ndarray, u: np.ndarray, dt: float, model: FastModel, substeps: int
) -> np.ndarray:
    """:func:`rk4_step` on checked arguments (the simulation loops' path)."""
    return _rk4_plant(lambda _, x, u: model.f(x, u), 0.0, x, u, dt, substeps)


def _rk4_plant(
    plant: Plant, t: float, x: np.ndarray, u: np.ndarray, dt: float, substeps: int
) -> np.ndarray:
    """:func:`rk4_step` for a plant ``(t, x, u) -> ẋ`` starting at time ``t`` [s]."""
    h = dt / substeps
    for j in range(substeps):
        tj = t + j * h
        k1 = plant(tj, x, u)
        k2 = plant(tj + 0.5 * h, x + 0.5 * h * k1, u)
        k3 = plant(tj + 0.5 * h, x + 0.5 * h * k2, u)
        k4 = plant(tj + h, x + h * k3, u)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def _checked_plant(plant: Callable[[float, np.ndarray, np.ndarray], ArrayLike]) -> Plant:
    """Wrap a user's plant: copies of x and u in, a (12,) float array out (else DimensionError)."""
    if not callable(plant):
        raise ConfigurationError(
            "plant: expected a callable plant(t, x, u) -> (12,) state derivative (such as "
            f"auvlab.current_plant(...)), got {type(plant).__name__}"
        )

    def checked(t: float, x: np.ndarray, u: np.ndarray) -> np.ndarray:
        out = plant(t, x.copy(), u.copy())
        try:
            arr = np.asarray(out, dtype=float)
        except (TypeError, ValueError):
            raise DimensionError(
                f"plant: expected plant(t, x, u) to return a numeric (12,) array, got "
                f"{type(out).__name__} at t = {t:g} s"
            ) from None
        if arr.shape != (N_STATES,):
            raise DimensionError(
                f"plant: expected plant(t, x, u) to return shape ({N_STATES},), got {arr.shape} "
                f"at t = {t:g} s"
            )
        return arr

    return checked


MAX_SAMPLE_PERIOD = 60.0
"""Largest sample period [s] a simulation accepts: RK4 with a few substeps of more than ten
seconds does not follow this vehicle (its fastest modes are of order a second)."""

MAX_SUBSTEPS = 10_000
"""Largest number of RK4 substeps per sample (more is a typo, and hours of computing)."""


def _check_substeps(substeps: int) -> int:
    substeps = check_int(substeps, "substeps", minimum=1)
    if substeps > MAX_SUBSTEPS:
        raise ConfigurationError(f"substeps: expected an integer <= {MAX_SUBSTEPS}, got {substeps}")
    return substeps


STEP_SECONDS_ESTIMATE = 1e-3
"""A rough cost of one closed-loop sample [s] (MPC step and plant), for the size estimate."""


def step_record_bytes(Np: int | None) -> int:
    """Memory kept per simulated sample: the logged state and input plus the step's info record.

    An MPC step record holds its plan and predictions (about 150 bytes per horizon step ``Np``,
    plus a fixed part); a controller without a horizon (``Np`` not a positive int) is counted as
    a short one.
    """
    horizon = Np if isinstance(Np, int) and Np > 0 else 10
    return 8 * (N_STATES + N_INPUTS) + 1024 + 160 * horizon


def _initial_state(x0: ArrayLike) -> np.ndarray:
    """x0 checked: shape, finite, pitch in radians and away from ±90°."""
    x0 = as_vector(x0, "x0", N_STATES, labels=STATES)
    theta = x0[StateIdx.THETA]
    if abs(np.cos(theta)) < THETA_SINGULARITY_MARGIN:
        raise SingularityError(
            f"x0['theta']: expected a pitch away from ±pi/2 (zyx Euler angles are singular "
            f"there), got {theta!r} rad ({np.rad2deg(theta):.6g} deg)"
        )
    check_pitch(theta, "x0['theta']")
    return x0


SINGULAR_PITCH = np.pi / 2 - 1e-3
"""|θ| beyond which a simulated trajectory is stopped: the Euler-angle rates blow up at ±90°
(1/cos θ > 1000), and integrating on gives meaningless angles (ψ grows without bound)."""


def _state_problem(x: np.ndarray) -> str:
    """'' for a valid state, else what is wrong with it (non-finite, or at the singularity)."""
    if not np.all(np.isfinite(x)):
        return "the state became non-finite"
    if abs(x[StateIdx.THETA]) > SINGULAR_PITCH:
        return f"the pitch reached ±90° (theta = {x[StateIdx.THETA]:.6g} rad)"
    return ""


def _raise_state_problem(
    problem: str, t: float, k: int, description: str, last: np.ndarray
) -> None:
    cls = NonFiniteError if "non-finite" in problem else SingularityError
    raise cls(
        f"simulate: {problem} at t = {t:g} s (step {k}); plant: {description}; last valid state "
        f"{np.array2string(last, precision=4)}"
    )


def _controller_input(u_k: ArrayLike, t: float, finite: bool = True) -> np.ndarray:
    """Check the controller's answer: a (5,) input vector, planes in radians.

    Finite unless ``finite=False`` (``stop_on_nonfinite=False``: the NaN then reaches the state,
    and the run stops there keeping the NaNs, as documented).
    """
    name = f"controller.step(...) at t = {t:g} s: the returned input u"
    try:
        arr = as_vector(u_k, name, N_INPUTS, labels=INPUTS, finite=finite)
    except DimensionError as exc:
        raise DimensionError(
            f"{exc} (expected all {N_INPUTS} inputs {list(INPUTS)} in auvlab order)"
        ) from None
    return check_plane_angles(arr, name, INPUTS)


def _resolve_plant(
    plant: Plant | None, current: Current | None, vehicle: NPSAUV
) -> tuple[Plant, str]:
    """The plant to integrate and its description for ``meta`` ("nominal": the fast model)."""
    if plant is not None and current is not None:
        raise ConfigurationError(
            "plant, current: expected at most one of them (build a plant in a current with "
            "auvlab.current_plant(current, vehicle)), got both"
        )
    if current is not None:
        p = current_plant(current, vehicle)
        return p, repr(p)
    if plant is not None:
        return _checked_plant(plant), repr(plant)
    f = FastModel.of(vehicle).f
    return (lambda _, x, u: f(x, u)), "nominal"


@dataclass(frozen=True)
class ClosedLoopResult:
    """A simulated trajectory.

    **Time bases.** A run of N samples has N + 1 states and N inputs: ``x[:, k]`` is the state at
    ``t[k]`` (k = 0 … N), and ``u[:, k]`` is the input *held* on [t_k, t_k + dt) (k = 0 … N − 1;
    nothing is applied after the last state). So:

    - ``res.state(name)`` has N + 1 values, on ``res.t``;
    - ``res.input(name)`` has N values, on ``res.t_input`` (= ``res.t[:-1]``, the start of each
      interval);
    - ``res.input(name, hold=True)`` has N + 1 values on ``res.t``, the last input held to the
      end, as python-control returns inputs on the same time base as the states: use it for
      ``plt.plot(res.t, ...)`` and ``plt.step(res.t, ..., where="post")``, which draws the
      zero-order hold exactly (as :func:`auvlab.plotting.plot_signal` does);
    - the files (:meth:`to_csv`) and :meth:`to_dataframe` have one row per state sample, and the
      inputs of the last row are NaN (written ``nan``): every row is the state at t and the input
      applied from t on.

    Attributes
    ----------
    t : (N+1,) ndarray
        Sample times [s].
    x : (12, N+1) ndarray
        States at the sample times (rows in :data:`auvlab.STATES` order).
    u : (5, N) ndarray
        Input applied on [t_k, t_k + dt) (rows in :data:`auvlab.INPUTS` order).
    dt : float
        Sample period [s].
    info : tuple
        One controller info record per step (empty for open-loop runs).
    x_ref : (12,) ndarray or None
        The controller's reference, if it has one.
    label : str
        A name for legends (e.g. ``"Np = 10"``).
    meta : dict
        ``{"plant": ...}``: ``"nominal"``, or the ``repr`` of the plant or current simulated.
    """

    t: np.ndarray
    x: np.ndarray
    u: np.ndarray
    dt: float
    info: tuple = ()
    x_ref: np.ndarray | None = None
    label: str = ""
    meta: dict = field(default_factory=dict)

    @property
    def qp_failures(self) -> int:
        """Number of steps whose controller info reports ``success`` False (0 for open loop)."""
        return sum(not getattr(i, "success", True) for i in self.info)

    @property
    def fallback_counts(self) -> dict[str, int]:
        """How often each documented fallback was applied: ``{"shifted_plan": n, "hold": n}``."""
        kinds = [getattr(i, "fallback", None) for i in self.info]
        return {kind: kinds.count(kind) for kind in ("shifted_plan", "hold")}

    def state(self, name: str) -> np.ndarray:
        """The time series (N+1,) of the state called ``name``."""
        return self.x[state_index(name)]

    @property
    def t_input(self) -> np.ndarray:
        """Start times (N,) [s] of the intervals on which the inputs ``u[:, k]`` are held."""
        return self.t[: self.u.shape[1]]

    def input(self, name: str, *, hold: bool = False) -> np.ndarray:
        """The time series of the input called ``name``.

        Parameters
        ----------
        name : str
            A name from :data:`auvlab.INPUTS`.
        hold : bool, default False
            False: the N inputs, on :attr:`t_input`. True: N + 1 values on :attr:`t`, the last
            input held to the end (the class docstring, "Time bases").

        Returns
        -------
        (N,) or (N+1,) ndarray

        Examples
        --------
        >>> import numpy as np, auvlab as auv
        >>> x0, u0 = auv.trim(auv.NPSAUV(), 1.0, 10.0)
        >>> res = auv.simulate_open_loop(auv.NPSAUV(), x0, np.tile(u0[:, None], (1, 4)), 0.25)
        >>> res.t.shape, res.input("n").shape, res.input("n", hold=True).shape
        ((5,), (4,), (5,))
        """
        series = self.u[input_index(name)]
        if not hold:
            return series
        if not series.size:
            return np.full(self.t.size, np.nan)
        return np.append(series, series[-1])[: self.t.size]

    def _rows(self) -> np.ndarray:
        """(N+1, 18): t, the states and the inputs (NaN on the last row), one row per sample."""
        u = np.full((N_INPUTS, self.t.size), np.nan)
        n = min(self.u.shape[1], self.t.size)
        u[:, :n] = self.u[:, :n]
        return np.vstack([self.t[None, :], self.x, u]).T

    def to_csv(self, path: str | Path) -> Path:
        """Write ``t``, the 12 states and the 5 inputs applied on [t, t + dt), one row per sample.

        The last row holds the final state; its inputs are ``nan`` (nothing is applied after it),
        so the file loads as one float array with ``np.loadtxt(path, delimiter=",",
        skiprows=1)``, ``np.genfromtxt``, ``pandas.read_csv`` or ``csv`` and ``float``. Values are
        written with ``repr`` (round-trip exact).
        """
        path = Path(path)
        with path.open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["t", *STATES, *INPUTS])
            for row in self._rows():
                writer.writerow([repr(float(v)) for v in row])
        return path

    def to_dataframe(self) -> Any:
        """The trajectory as a pandas DataFrame, one row per sample (the layout of :meth:`to_csv`).

        Needs pandas, an optional dependency: ``pip install "auvlab[pandas]"``.

        Raises
        ------
        MissingDependencyError
            pandas is not installed (the message names the extra to install).
        """
        try:
            import pandas as pd
        except ImportError:
            raise MissingDependencyError(
                "to_dataframe: expected pandas to be installed (an optional dependency), got "
                'ImportError; install it with pip install "auvlab[pandas]" (or pip install pandas)'
            ) from None
        return pd.DataFrame(self._rows(), columns=["t", *STATES, *INPUTS])


def simulate_open_loop(
    vehicle: NPSAUV,
    x0: ArrayLike,
    u: ArrayLike,
    dt: float,
    *,
    substeps: int = 5,
    current: Current | None = None,
    plant: Plant | None = None,
) -> ClosedLoopResult:
    """Integrate the nonlinear model under a given input sequence held over each sample.

    Parameters
    ----------
    vehicle : NPSAUV
    x0 : (12,) array_like
        Initial state.
    u : (5, N) array_like
        Input applied on [k dt, (k+1) dt).
    dt : float
        Sample period [s].
    substeps : int
        RK4 steps per sample.
    current : (3,) array_like or callable, optional
        Simulate ``vehicle`` in an ocean current: the water's velocity over ground in NED
        [north, east, down] [m/s], constant or a function ``t -> (3,)`` (see
        :func:`auvlab.current_plant`). The state keeps the velocity over ground.
    plant : callable, optional
        ``plant(t, x, u) -> (12,)`` replacing the vehicle's state derivative (``vehicle`` is then
        not used). At most one of ``current`` and ``plant``.

    Returns
    -------
    ClosedLoopResult

    Raises
    ------
    ConfigurationError
        ``plant`` not callable, or both ``plant`` and ``current`` given; ``vehicle`` not a
        vehicle object (e.g. the string ``"mss"``: use ``auvlab.NPSAUV("mss")``).
    DimensionError, NonFiniteError
        A wrong shape or a NaN in ``x0``, ``u``, ``current``; a plant returning a wrong shape; a
        state that becomes non-finite.
    UnitError
        |θ₀| >= π/2 or a plane angle beyond ±π/2 (degrees where radians are expected).
    SingularityError
        θ₀ at ±90°, or the trajectory reaching it (zyx Euler angles are undefined there: the
        integration would go on through the singularity with meaningless angles).

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> x0, u0 = auv.trim(auv.NPSAUV(), 1.0, 10.0)
    >>> res = simulate_open_loop(auv.NPSAUV(), x0, np.tile(u0[:, None], (1, 8)), 0.25)
    >>> res.x.shape, round(float(res.state("u")[-1]), 6)
    ((12, 9), 1.0)

    In a 0.2 m/s current from the east the vehicle is set towards the west:

    >>> drift = simulate_open_loop(auv.NPSAUV(), x0, np.tile(u0[:, None], (1, 8)), 0.25,
    ...                            current=[0.0, -0.2, 0.0])
    >>> bool(drift.state("y")[-1] < -0.01)
    True
    """
    x0 = _initial_state(x0)
    u = as_matrix(u, "u", (N_INPUTS, None))
    for k in range(u.shape[1]):
        check_plane_angles(u[:, k], f"u[:, {k}]", INPUTS)
    dt = check_positive(dt, "dt", maximum=MAX_SAMPLE_PERIOD, unit=" s")
    check_work_size("u", f"{u.shape[1]} samples", u.shape[1] * 8.0 * (N_STATES + N_INPUTS))
    substeps = _check_substeps(substeps)
    if plant is None:
        vehicle = check_vehicle(vehicle)
    f, description = _resolve_plant(plant, current, vehicle)
    n = u.shape[1]
    x = np.empty((N_STATES, n + 1))
    x[:, 0] = x0
    for k in range(n):
        x[:, k + 1] = _rk4_plant(f, k * dt, x[:, k], u[:, k], dt, substeps)
        problem = _state_problem(x[:, k + 1])
        if problem:
            _raise_state_problem(problem, (k + 1) * dt, k + 1, description, x[:, k])
    return ClosedLoopResult(t=dt * np.arange(n + 1), x=x, u=u, dt=dt, meta={"plant": description})


def simulate_closed_loop(
    controller: Controller,
    x0: ArrayLike,
    u0: ArrayLike,
    t_final: float,
    *,
    substeps: int = 5,
    progress: bool = False,
    label: str = "",
    stop_on_nonfinite: bool = True,
    current: Current | None = None,
    plant: Plant | None = None,
) -> ClosedLoopResult:
    """Run ``controller`` against the nonlinear plant from ``(x0, u0)`` for ``t_final`` seconds.

    At each sample k the controller sees the measured state x_k and the input applied on the
    previous interval, u_{k−1} (``u0`` for k = 0), returns u_k, and the plant is integrated over
    [t_k, t_k + dt) with u_k held (RK4, ``substeps`` steps). The plant is ``controller.vehicle``
    in still water, unless ``current`` or ``plant`` says otherwise: the controller's model then
    differs from the plant it controls.

    Parameters
    ----------
    controller : Controller
        Has ``dt``, ``vehicle`` and ``step(x, u_prev) -> (u, info)``.
    x0 : (12,) array_like
        Initial state.
    u0 : (5,) array_like
        The input applied before t = 0 (the controller's u_{−1}).
    t_final : float
        Simulated time [s]; the number of steps is ``round(t_final / dt)``.
    substeps : int
        RK4 steps per sample.
    progress : bool
        Show a progress bar (tqdm).
    label : str
        Name of the run (legends, CSV names).
    stop_on_nonfinite : bool
        Raise :class:`~auvlab.exceptions.NonFiniteError` as soon as the state, or the input the
        controller returns, is non-finite (default); with False the run stops there instead,
        the rest of the arrays NaN and ``meta["stopped"]`` saying why (figures computed from
        such a run are "not available", e.g. :func:`auvlab.paper.summarize`'s violations).
    current : (3,) array_like or callable, optional
        Put the plant, ``controller.vehicle``, in an ocean current: the water's velocity over
        ground in NED [north, east, down] [m/s], constant or a function ``t -> (3,)`` of the time
        [s] (relative-velocity model, :func:`auvlab.current_plant`). The state, and so what the
        controller measures, holds the velocity over ground.
    plant : callable, optional
        ``plant(t, x, u) -> (12,)`` replacing the plant's state derivative (e.g.
        ``auvlab.current_plant(current, other_vehicle)``, or a vehicle with different
        coefficients). It receives copies of x and u. At most one of ``current`` and ``plant``.

    Returns
    -------
    ClosedLoopResult

    Raises
    ------
    ConfigurationError
        A controller without ``dt``, ``vehicle`` or ``step``; ``t_final`` shorter than one sample;
        ``plant`` not callable, or both ``plant`` and ``current`` given.
    DimensionError, NonFiniteError
        A wrong shape or NaN in ``x0``, ``u0`` or ``current``; a plant returning a wrong shape;
        a non-finite state (with ``stop_on_nonfinite``).

    Notes
    -----
    Without ``current`` and ``plant`` each RK4 stage evaluates the single-point path of
    :mod:`auvlab.dynamics` (:func:`rk4_step`); with them the stages call the plant at their own
    times t_k + j·h, t_k + (j + ½)·h, t_k + (j + 1)·h.

    Examples
    --------
    A controller that holds its input, in a 0.2 m/s head current (the vehicle heads north):

    >>> import numpy as np, auvlab as auv
    >>> x0, u0 = auv.trim(speed=1.0, depth=10.0)
    >>> class Hold:
    ...     dt, vehicle = 0.25, auv.NPSAUV()
    ...     def step(self, x, u_prev):
    ...         return u_prev, None
    >>> still = auv.simulate_closed_loop(Hold(), x0, u0, 20.0)
    >>> head = auv.simulate_closed_loop(Hold(), x0, u0, 20.0, current=[-0.2, 0.0, 0.0])
    >>> round(float(still.state("u")[-1]), 6), round(float(head.state("u")[-1]), 3)  # [m/s]
    (1.0, 0.934)
    """
    x0 = _initial_state(x0)
    u0 = check_plane_angles(as_vector(u0, "u0", N_INPUTS, labels=INPUTS), "u0", INPUTS)
    t_final = check_positive(t_final, "t_final")
    substeps = _check_substeps(substeps)
    missing = [a for a in ("dt", "vehicle", "step") if not hasattr(controller, a)]
    if missing:
        raise ConfigurationError(
            f"controller: expected an object with dt, vehicle and step(x, u_prev) (such as "
            f"auvlab.MPCController), got {type(controller).__name__} without {', '.join(missing)}"
        )
    dt = check_positive(controller.dt, "controller.dt", maximum=MAX_SAMPLE_PERIOD, unit=" s")
    if not isinstance(stop_on_nonfinite, bool):
        raise ConfigurationError(
            f"stop_on_nonfinite: expected True or False, got {stop_on_nonfinite!r}"
        )
    if plant is None:
        check_vehicle(controller.vehicle, "controller.vehicle")
    f, description = _resolve_plant(plant, current, controller.vehicle)
    n_steps = round(t_final / dt)
    if n_steps < 1:
        raise ConfigurationError(
            f"t_final: expected at least one sample period (dt = {dt:g} s), got {t_final:g} s"
        )
    check_work_size(
        "t_final",
        t_final,
        n_steps * step_record_bytes(getattr(controller, "Np", None)),
        seconds=n_steps * STEP_SECONDS_ESTIMATE,
    )
    x = np.full((N_STATES, n_steps + 1), np.nan)
    u = np.full((N_INPUTS, n_steps), np.nan)
    infos: list[Any] = []
    x[:, 0] = x0
    u_prev = u0
    stopped = ""
    steps: Sequence[int] | Any = range(n_steps)
    if progress:
        from tqdm.auto import tqdm

        steps = tqdm(steps, desc=label or "closed loop", unit="step", leave=False)
    # One BLAS thread while the loop runs: its matrices are small, and OpenBLAS's threads only
    # add synchronisation (a multi-threaded expm was measured up to 15x slower in this loop).
    # overflow in the plant shows as a non-finite state, reported below (not as numpy warnings)
    # one BLAS thread for the loop (the plant too), the caller's count restored after: the
    # controllers' cheap limit (libraries scanned once per process), not threadpoolctl's
    # threadpool_limits, whose scan on every entry cost 1-2 ms per loop
    with BlasThreads(1), np.errstate(over="ignore", invalid="ignore"):
        for k in steps:
            u_k, info = controller.step(x[:, k], u_prev)
            u_k = _controller_input(u_k, k * dt, finite=stop_on_nonfinite)
            infos.append(info)
            u[:, k] = u_k
            if not np.all(np.isfinite(u_k)):  # only with stop_on_nonfinite=False
                x[:, k + 1] = np.nan
                stopped = f"the controller returned a non-finite input at t = {k * dt:g} s"
                break
            x[:, k + 1] = _rk4_plant(f, k * dt, x[:, k], u_k, dt, substeps)
            problem = _state_problem(x[:, k + 1])
            if problem:
                if stop_on_nonfinite:
                    _raise_state_problem(problem, (k + 1) * dt, k + 1, description, x[:, k])
                x[:, k + 1] = np.nan  # nothing after a singular or non-finite state is valid
                stopped = f"{problem} at t = {(k + 1) * dt:g} s (step {k + 1})"
                break
            u_prev = u_k
    return ClosedLoopResult(
        t=dt * np.arange(n_steps + 1),
        x=x,
        u=u,
        dt=dt,
        info=tuple(infos),
        x_ref=getattr(controller, "x_ref", None),
        label=label,
        meta={"plant": description, **({"stopped": stopped} if stopped else {})},
    )
