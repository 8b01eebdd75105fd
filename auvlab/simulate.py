"""Closed-loop and open-loop simulation of the nonlinear vehicle.

The plant is the full 12-state nonlinear model (:func:`auvlab.dynamics.state_derivative`),
integrated between samples with the input held constant (zero-order hold) by the classical
fourth-order Runge–Kutta method with ``substeps`` equal steps per sample. Forward Euler is never
used: at Δt = 0.25 s it would add an error the controller would have to fight.

The controller is any object with a ``dt`` attribute and a ``step(x, u_prev) -> (u, info)`` method,
such as :class:`auvlab.mpc.MPCController`.
"""

from __future__ import annotations

import csv
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
from threadpoolctl import threadpool_limits

from ._validation import as_matrix, as_vector, check_int, check_positive
from .conventions import INPUTS, N_INPUTS, N_STATES, STATES
from .dynamics import _state_derivative_one
from .exceptions import ConfigurationError, NonFiniteError
from .vehicles.npsauv import NPSAUV

__all__ = [
    "ClosedLoopResult",
    "Controller",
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


def _f(x: np.ndarray, u: np.ndarray, vehicle: NPSAUV) -> np.ndarray:
    # The single-point path of auvlab.dynamics (equal to state_derivative_batch on one column to
    # round-off).
    return _state_derivative_one(x, u, vehicle)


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
    tolerances. Each stage evaluates the model through the single-point path of
    :mod:`auvlab.dynamics` (equal to ``state_derivative_batch`` on one column to round-off, a
    quarter of its numpy calls).

    Examples
    --------
    >>> import auvlab as auv
    >>> x0, u0 = auv.trim(auv.NPSAUV(), 1.0, 10.0)
    >>> x1 = rk4_step(x0, u0, 0.25, auv.NPSAUV())
    >>> round(float(x1[auv.StateIdx.X]), 6)   # 1 m/s for 0.25 s
    0.25
    """
    if not dt > 0:
        raise ConfigurationError(f"dt: expected a number > 0, got {dt!r}")
    h = dt / substeps
    for _ in range(substeps):
        k1 = _f(x, u, vehicle)
        k2 = _f(x + 0.5 * h * k1, u, vehicle)
        k3 = _f(x + 0.5 * h * k2, u, vehicle)
        k4 = _f(x + h * k3, u, vehicle)
        x = x + (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


@dataclass(frozen=True)
class ClosedLoopResult:
    """A simulated trajectory.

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
        from .conventions import state_index

        return self.x[state_index(name)]

    def input(self, name: str) -> np.ndarray:
        """The time series (N,) of the input called ``name``."""
        from .conventions import input_index

        return self.u[input_index(name)]

    def to_csv(self, path: str | Path) -> Path:
        """Write ``t``, the 12 states and the 5 inputs applied on [t, t + dt), one row per sample.

        The last row holds the final state; its inputs are empty (nothing is applied after it).
        """
        path = Path(path)
        with path.open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(["t", *STATES, *INPUTS])
            n = self.u.shape[1]
            for k in range(self.t.size):
                inputs = [repr(float(v)) for v in self.u[:, k]] if k < n else [""] * N_INPUTS
                writer.writerow(
                    [repr(float(self.t[k])), *(repr(float(v)) for v in self.x[:, k]), *inputs]
                )
        return path

    def to_dataframe(self) -> Any:
        """The trajectory as a pandas DataFrame (needs pandas, which auvlab does not require)."""
        try:
            import pandas as pd
        except ImportError:  # pragma: no cover - depends on the environment
            raise ImportError("to_dataframe() needs pandas: pip install pandas") from None
        data = {"t": self.t}
        data.update({name: self.x[i] for i, name in enumerate(STATES)})
        pad = np.full((N_INPUTS, 1), np.nan)
        u = np.hstack([self.u, pad])
        data.update({name: u[i] for i, name in enumerate(INPUTS)})
        return pd.DataFrame(data)


def simulate_open_loop(
    vehicle: NPSAUV,
    x0: object,
    u: object,
    dt: float,
    *,
    substeps: int = 5,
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

    Returns
    -------
    ClosedLoopResult

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> x0, u0 = auv.trim(auv.NPSAUV(), 1.0, 10.0)
    >>> res = simulate_open_loop(auv.NPSAUV(), x0, np.tile(u0[:, None], (1, 8)), 0.25)
    >>> res.x.shape, round(float(res.state("u")[-1]), 6)
    ((12, 9), 1.0)
    """
    x0 = as_vector(x0, "x0", N_STATES, labels=STATES)
    u = as_matrix(u, "u", (N_INPUTS, None))
    dt = check_positive(dt, "dt")
    substeps = check_int(substeps, "substeps", minimum=1)
    n = u.shape[1]
    x = np.empty((N_STATES, n + 1))
    x[:, 0] = x0
    for k in range(n):
        x[:, k + 1] = rk4_step(x[:, k], u[:, k], dt, vehicle, substeps)
    return ClosedLoopResult(t=dt * np.arange(n + 1), x=x, u=u, dt=dt)


def simulate_closed_loop(
    controller: Controller,
    x0: object,
    u0: object,
    t_final: float,
    *,
    substeps: int = 5,
    progress: bool = False,
    label: str = "",
    stop_on_nonfinite: bool = True,
) -> ClosedLoopResult:
    """Run ``controller`` against the nonlinear plant from ``(x0, u0)`` for ``t_final`` seconds.

    At each sample k the controller sees the measured state x_k and the input applied on the
    previous interval, u_{k−1} (``u0`` for k = 0), returns u_k, and the plant is integrated over
    [t_k, t_k + dt) with u_k held (RK4, ``substeps`` steps).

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
        Raise :class:`~auvlab.exceptions.NonFiniteError` as soon as the state becomes non-finite
        (default), instead of filling the rest of the arrays with NaN.

    Returns
    -------
    ClosedLoopResult
    """
    x0 = as_vector(x0, "x0", N_STATES, labels=STATES)
    u0 = as_vector(u0, "u0", N_INPUTS, labels=INPUTS)
    t_final = check_positive(t_final, "t_final")
    substeps = check_int(substeps, "substeps", minimum=1)
    missing = [a for a in ("dt", "vehicle", "step") if not hasattr(controller, a)]
    if missing:
        raise ConfigurationError(
            f"controller: expected an object with dt, vehicle and step(x, u_prev) (such as "
            f"auvlab.MPCController), got {type(controller).__name__} without {', '.join(missing)}"
        )
    dt = check_positive(controller.dt, "controller.dt")
    n_steps = round(t_final / dt)
    if n_steps < 1:
        raise ConfigurationError(
            f"t_final: expected at least one sample period (dt = {dt:g} s), got {t_final:g} s"
        )
    x = np.full((N_STATES, n_steps + 1), np.nan)
    u = np.full((N_INPUTS, n_steps), np.nan)
    infos: list[Any] = []
    x[:, 0] = x0
    u_prev = u0
    steps: Sequence[int] | Any = range(n_steps)
    if progress:
        from tqdm.auto import tqdm

        steps = tqdm(steps, desc=label or "closed loop", unit="step", leave=False)
    # One BLAS thread while the loop runs: its matrices are small, and OpenBLAS's threads only
    # add synchronisation (a multi-threaded expm was measured up to 15x slower in this loop).
    with threadpool_limits(1):
        for k in steps:
            u_k, info = controller.step(x[:, k], u_prev)
            infos.append(info)
            u[:, k] = u_k
            x[:, k + 1] = rk4_step(x[:, k], u_k, dt, controller.vehicle, substeps)
            if not np.all(np.isfinite(x[:, k + 1])):
                if stop_on_nonfinite:
                    raise NonFiniteError(
                        "simulate_closed_loop: the state became non-finite at "
                        f"t = {(k + 1) * dt:g} s (step {k + 1}); last finite state {x[:, k]}"
                    )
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
    )
