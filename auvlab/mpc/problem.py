"""The MPC problem: horizons, weights and limits, validated once, with the defaults in one place.

:class:`MPCProblem` is what every later stage of the pipeline reads: the QP builder
(:class:`~auvlab.mpc.qp.CondensedQPBuilder`), the controllers (:mod:`auvlab.mpc.controller`) and
their resolved settings (:class:`~auvlab.mpc.info.MPCConfig`). :meth:`MPCProblem.create` turns
the forms a user writes (a diagonal vector, a full matrix, ``None`` for "no bound") into
validated float arrays and raises an auvlab exception naming the argument otherwise; the helpers
below turn named weights and bounds (``{"theta": (-0.52, 0.52)}``) into those forms.

Defaults (one place, used by every entry point):

- ``soft``: False for the QP layer and :class:`~auvlab.mpc.LinearMPC` (the QP is what the user
  wrote); True for :class:`~auvlab.mpc.MPCController` (:data:`SOFT_VEHICLE`): on the AUV hard
  pitch/depth bounds make the QP infeasible at short horizons, while input and rate limits stay
  hard.
- ``penalty``: :data:`PENALTY` = 1e5 everywhere, the exact-penalty weight of the paper scenario
  (:mod:`auvlab.paper`) and the value the solver settings were measured at.

Examples
--------
>>> weight_matrix([1.0, 2.0], "Q", 2)
array([[1., 0.],
       [0., 2.]])
>>> bounds_by_name({"z": (None, 11.0)}, ("x", "z"), "state_bounds", {}, symmetric_scalar=False)
(array([-inf, -inf]), array([inf, 11.]))
>>> MPCProblem.create(4, None, Q=[1.0], R=[0.1]).Nc
4
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TypedDict

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .._validation import (
    as_vector,
    bound_vector,
    check_choice,
    check_horizons,
    check_indices,
    check_order,
    check_positive,
    check_radians,
    check_work_size,
    weight_array,
    weight_matrix,
    weight_size,
)
from ..conventions import name_index
from ..exceptions import ConfigurationError, InfeasibleError, NonFiniteError

__all__ = [
    "PENALTY",
    "SOFT_VEHICLE",
    "MPCProblem",
    "ProblemOptions",
    "bound_pair",
    "bound_vector",
    "bounds_by_name",
    "check_order",
    "named_weights",
    "weight_array",
    "weight_matrix",
]

PENALTY = 1e5
"""Default exact-penalty weight ρ of the slack of soft state bounds (every entry point)."""

SOFT_VEHICLE = True
"""Default ``soft`` of :class:`~auvlab.mpc.MPCController` (the QP layer defaults to hard)."""

Array = NDArray[np.float64]


class ProblemOptions(TypedDict, total=False):
    """The limits and slack settings of :meth:`MPCProblem.create`, as keyword arguments.

    The QP builder, :func:`~auvlab.mpc.qp.build_condensed_qp` and
    :class:`~auvlab.mpc.LinearMPC` forward these (``**options: Unpack[ProblemOptions]``), so
    they are named, typed and defaulted once, in :meth:`MPCProblem.create`.
    """

    u_min: ArrayLike | None
    u_max: ArrayLike | None
    du_min: ArrayLike | None
    du_max: ArrayLike | None
    state_index: Sequence[int]
    x_min: ArrayLike | None
    x_max: ArrayLike | None
    soft: bool
    penalty: float
    slack_quadratic: float
    slack_scale: ArrayLike | None
    scale: str | ArrayLike


@dataclass(frozen=True)
class MPCProblem:
    """One MPC problem of fixed structure: horizons, weights, limits (validated, SI, per step).

    Build it with :meth:`create`; the fields are then consistent (shapes, ``Nc <= Np``, bounds
    ordered, rate bounds around 0).

    Attributes
    ----------
    Np, Nc : int
        Prediction and control horizons, ``1 <= Nc <= Np``.
    Q : (nx, nx) ndarray
        State weight on the predicted states 1 … Np−1.
    R : (nu, nu) ndarray
        Weight on each move Δu_j, j = 0 … Nc−1.
    P : (nx, nx) ndarray
        Terminal weight on the state at step Np (``Q`` unless a matrix was given).
    terminal : {"Q", "dare", "lqr", "matrix"}
        How the terminal weight is chosen ("dare": the DARE of (F, G) on the cost-relevant
        states, :func:`~auvlab.mpc.terminal.cost_relevant_states`, solved per step; "lqr":
        the DARE of the Δu-augmented model around the steady-state target, per step,
        :mod:`auvlab.mpc.terminal`).
    u_min, u_max, du_min, du_max : (nu,) ndarray
        Absolute input bounds and per-step move bounds (±inf: none).
    state_index : (nb,) int ndarray
        Bounded states; ``x_min``, ``x_max`` (nb,) their bounds.
    soft : bool
        The state bounds are softened by one slack (only when some state bound is finite).
    penalty, slack_quadratic : float
        Exact-penalty (linear) and small quadratic weight of the slack.
    slack_scale : (nb,) ndarray
        σ: how much one unit of slack relaxes each bounded state.
    scale_u : (nu,) ndarray
        QP variable scaling of each input's move, ``z = Δu / scale_u``.
    dt : float or None
        Sample time [s] when the limits came from per-second rates (None otherwise).
    """

    Np: int
    Nc: int
    Q: Array
    R: Array
    P: Array
    terminal: str
    u_min: Array
    u_max: Array
    du_min: Array
    du_max: Array
    state_index: NDArray[np.intp]
    x_min: Array
    x_max: Array
    soft: bool
    penalty: float
    slack_quadratic: float
    slack_scale: Array
    scale_u: Array
    dt: float | None = None

    @property
    def nx(self) -> int:
        """Number of states (from ``Q``)."""
        return int(self.Q.shape[0])

    @property
    def nu(self) -> int:
        """Number of controlled inputs (from ``R``)."""
        return int(self.R.shape[0])

    @classmethod
    def create(
        cls,
        Np: int,
        Nc: int | None,
        Q: ArrayLike,
        R: ArrayLike,
        P: str | ArrayLike | None = None,
        *,
        u_min: ArrayLike | None = None,
        u_max: ArrayLike | None = None,
        du_min: ArrayLike | None = None,
        du_max: ArrayLike | None = None,
        state_index: Sequence[int] = (),
        x_min: ArrayLike | None = None,
        x_max: ArrayLike | None = None,
        soft: bool = False,
        penalty: float = PENALTY,
        slack_quadratic: float = 1.0,
        slack_scale: ArrayLike | None = None,
        scale: str | ArrayLike = "rate",
        dt: float | None = None,
    ) -> MPCProblem:
        """Validate the arguments of a problem (:class:`~auvlab.mpc.CondensedQPBuilder`'s).

        ``Nc=None`` means ``Nc = Np``; ``P`` is None or "Q" (terminal weight Q), "dare", "lqr", or
        a matrix. See :class:`~auvlab.mpc.CondensedQPBuilder` for the other arguments.

        Raises
        ------
        ConfigurationError
            A bad horizon, a weight that is not PSD, a NaN bound, a bad scale or slack scale.
        DimensionError
            Wrong shapes.
        InfeasibleError
            A lower bound above its upper bound, ``du_max < 0`` or ``du_min > 0``.
        """
        Np, Nc = check_horizons(Np, Nc)
        terminal = "Q" if P is None else P if isinstance(P, str) else "matrix"
        if terminal not in ("Q", "dare", "lqr", "matrix"):
            raise ConfigurationError(f"P: expected 'Q', 'dare', 'lqr' or an array, got {P!r}")
        if not isinstance(soft, (bool, np.bool_)):
            raise ConfigurationError(f"soft: expected True or False, got {soft!r}")
        nx, nu = weight_size(Q, "Q"), weight_size(R, "R")
        Qm = weight_matrix(Q, "Q", nx)
        Rm = weight_matrix(R, "R", nu)
        n_var = Nc * nu
        check_work_size("Np", Np, 8.0 * (Np * nx * (n_var + 2 * nx) + 3 * n_var * n_var))
        Pm = Qm if P is None or isinstance(P, str) else weight_matrix(P, "P", nx)

        lo_u = bound_vector(u_min, "u_min", nu, -np.inf)
        hi_u = bound_vector(u_max, "u_max", nu, np.inf)
        lo_du = bound_vector(du_min, "du_min", nu, -np.inf)
        hi_du = bound_vector(du_max, "du_max", nu, np.inf)
        check_order(lo_u, hi_u, "u_min", "u_max")
        check_order(lo_du, hi_du, "du_min", "du_max")
        for name, vals, bad in (("du_max", hi_du, hi_du < 0), ("du_min", lo_du, lo_du > 0)):
            if np.any(bad):
                i = int(np.flatnonzero(bad)[0])
                rel = ">= 0" if name == "du_max" else "<= 0"
                raise InfeasibleError(
                    f"{name}: expected a per-step rate bound {rel} (holding the input must be "
                    f"allowed), got {name}[{i}] = {vals[i]:g}"
                )

        idx = state_indices(state_index, nx)
        nb = idx.size
        lo_x = bound_vector(x_min, "x_min", nb, -np.inf)
        hi_x = bound_vector(x_max, "x_max", nb, np.inf)
        check_order(lo_x, hi_x, "x_min", "x_max")
        soft = bool(soft) and nb > 0 and bool(np.any(np.isfinite(lo_x) | np.isfinite(hi_x)))
        penalty = check_positive(penalty, "penalty")
        slack_quadratic = check_positive(slack_quadratic, "slack_quadratic")
        # each slack in fractions of its own bound, each move in fractions of its rate limit
        if slack_scale is None:
            sigma = _bound_scale(lo_x, hi_x)
        else:
            sigma = _positive_vector(slack_scale, "slack_scale", nb)
        if isinstance(scale, str):
            check_choice(scale, "scale", ("rate", "none"))
            s_u = _bound_scale(lo_du, hi_du) if scale == "rate" else np.ones(nu)
        else:
            s_u = _positive_vector(scale, "scale", nu)
        return cls(
            Np, Nc, Qm, Rm, Pm, terminal, lo_u, hi_u, lo_du, hi_du, idx, lo_x, hi_x, soft,
            penalty, slack_quadratic, sigma, s_u, dt,
        )  # fmt: skip


def _bound_scale(lo: Array, hi: Array) -> Array:
    """Per entry the largest finite |bound| (1 where there is none, or it is 0)."""
    mag = np.maximum(
        np.where(np.isfinite(lo), np.abs(lo), 0.0), np.where(np.isfinite(hi), np.abs(hi), 0.0)
    )
    return np.where(mag > 0, mag, 1.0)


def _positive_vector(value: ArrayLike, name: str, size: int) -> Array:
    vec = as_vector(value, name, size)
    if np.any(vec <= 0):
        raise ConfigurationError(f"{name}: expected positive values, got {vec}")
    return vec


def state_indices(
    state_index: Sequence[int], nx: int, name: str = "state_index"
) -> NDArray[np.intp]:
    """The states ``state_index`` (named ``name`` in errors) as distinct indices in [0, nx).

    Raises
    ------
    ConfigurationError
        Not a sequence of integers (a float, a bool), an index outside [0, nx) or a repeated
        one.
    """
    if isinstance(state_index, (str, bytes)) or not isinstance(state_index, (Sequence, np.ndarray)):
        raise ConfigurationError(
            f"{name}: expected a sequence of integer state indices, got {state_index!r}"
        )
    for i in np.asarray(state_index, dtype=object).reshape(-1):
        if isinstance(i, (bool, np.bool_)) or not isinstance(i, numbers.Integral):
            raise ConfigurationError(
                f"{name}: expected integer indices in [0, {nx}), got {i!r} (LinearMPC "
                "numbers its states; MPCController names them)"
            )
    return check_indices(state_index, nx, name)


def named_weights(
    value: ArrayLike | Mapping[str, float], names: Sequence[str], what: str
) -> ArrayLike:
    """A weight given as ``{name: w}`` becomes the diagonal vector over ``names``.

    Arrays pass through unchanged (they are validated by :func:`weight_matrix`).

    Examples
    --------
    >>> named_weights({"b": 2.0}, ("a", "b"), "Q")
    array([0., 2.])
    """
    if isinstance(value, Mapping):
        vec = np.zeros(len(names))
        for key, w in value.items():
            i = name_index(key, names, what)
            label = f"{what}[{key!r}]"
            if isinstance(w, (bool, np.bool_)) or not isinstance(w, numbers.Real):
                raise ConfigurationError(f"{label}: expected a real weight, got {w!r}")
            if not np.isfinite(w):
                raise NonFiniteError(f"{label}: expected a finite weight, got {w}")
            vec[i] = float(w)
        return vec
    return value


def bound_pair(value: object, what: str) -> tuple[float, float]:
    """(lo, hi) from a pair (None = unbounded side) or a magnitude (symmetric ±).

    Examples
    --------
    >>> bound_pair(2.0, "rate"), bound_pair((None, 1.0), "z")
    ((-2.0, 2.0), (-inf, 1.0))
    """

    def number(v: object) -> float:
        if isinstance(v, (bool, np.bool_)) or not isinstance(v, numbers.Real) or math.isnan(v):
            raise ConfigurationError(f"{what}: expected numbers or None, got {value!r}")
        return float(v)

    if value is None or isinstance(value, (str, bytes)):
        raise ConfigurationError(f"{what}: expected a (lo, hi) pair or a magnitude, got {value!r}")
    if np.ndim(value) == 0:  # type: ignore[arg-type]
        v = number(value)
        if v < 0:
            raise ConfigurationError(
                f"{what}: expected a magnitude >= 0 or a (lo, hi) pair, got {v}"
            )
        return -v, v
    lo: float | None
    hi: float | None
    try:
        lo, hi = value  # type: ignore[misc]
    except (TypeError, ValueError):
        raise ConfigurationError(f"{what}: expected a (lo, hi) pair, got {value!r}") from None
    return (-np.inf if lo is None else number(lo)), (np.inf if hi is None else number(hi))


def bounds_by_name(
    spec: Mapping[str, object] | None,
    names: Sequence[str],
    what: str,
    units: Mapping[str, str],
    *,
    symmetric_scalar: bool,
    limits: Mapping[str, float] | None = None,
) -> tuple[Array, Array]:
    """Lower and upper bound vectors over ``names`` from ``{name: (lo, hi)}``.

    Parameters
    ----------
    spec : dict {name: (lo, hi) or magnitude}, or None
        The bounds given; names not listed are unbounded.
    names : sequence of str
        The signal names, in vector order.
    what : str
        Argument name for error messages.
    units : dict {name: unit}
        Units of the signals; a bound on a signal whose unit starts with "rad" must look like
        radians (at most 2π in magnitude).
    symmetric_scalar : bool
        Accept a bare magnitude ``m`` as ``(-m, m)`` (rate limits, per second: then a pair must
        satisfy lo <= 0 <= hi); else a pair is required, with lo <= hi.
    limits : dict {name: float}, optional
        The largest magnitude in radians (per second for rates) that a bound on that signal
        may have before it is taken for degrees (default 2π for every "rad" signal): π/2 for a
        control plane and for the pitch, whose physical range ends there.

    Returns
    -------
    lo, hi : (len(names),) ndarray
        ±inf where unbounded.
    """
    lo = np.full(len(names), -np.inf)
    hi = np.full(len(names), np.inf)
    if spec is None:
        return lo, hi
    if not isinstance(spec, Mapping):
        raise ConfigurationError(f"{what}: expected a dict {{name: (lo, hi)}}, got {spec!r}")
    for key, val in spec.items():
        i = name_index(key, names, what)
        if not symmetric_scalar and np.ndim(val) == 0:  # type: ignore[arg-type]
            raise ConfigurationError(f"{what}[{key!r}]: expected a (lo, hi) pair, got {val!r}")
        label = f"{what}[{key!r}]"
        a, b = bound_pair(val, label)
        if units.get(key, "").startswith("rad"):
            limit = (limits or {}).get(key, 2 * np.pi)
            # a magnitude m is reported as m
            order = (b, a) if np.ndim(val) == 0 else (a, b)  # type: ignore[arg-type]
            for v in order:
                if np.isfinite(v):
                    check_radians(v, label, limit=limit, per_second=symmetric_scalar)
        if symmetric_scalar and not a <= 0.0 <= b:
            raise InfeasibleError(
                f"{label}: expected a rate limit per second, a magnitude >= 0 or a pair (lo, hi) "
                f"with lo <= 0 <= hi (holding the input must be allowed), got {val!r}"
            )
        if not symmetric_scalar and not a <= b:
            raise InfeasibleError(f"{label}: expected a pair (lo, hi) with lo <= hi, got {val!r}")
        lo[i], hi[i] = a, b
    return lo, hi
