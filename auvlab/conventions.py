"""Signal names, units and orderings: the one source of truth for every auvlab module.

State vector (12 entries), η first as in the paper's eq. (3), then ν (SNAME notation, Fossen 2011,
ch. 2)::

    x  y  z  phi  theta  psi  u  v  w  p  q  r
    └ NED position ┘ └ zyx Euler ┘ └ body velocity ┘ └ body rates ┘

NED axes with z positive down, so ``z`` is the depth. Angles are in radians everywhere in the API;
degrees appear only in plot labels and prose.

Input vector (5 entries), in the order of Fossen's MSS ``npsauv.m``::

    delta_r  delta_s  delta_bp  delta_bs  n
    rudder   stern    bow port  bow stbd  propeller [RPM]

The paper (Ghenaati & Aghaei 2016) writes its state in another order,
``[x, y, z, u, v, w, phi, theta, psi, p, q, r]`` (its X_M); :data:`PAPER_STATE_ORDER` and
:func:`to_paper_order` / :func:`from_paper_order` translate.

Examples
--------
>>> import auvlab as auv
>>> x = auv.state_vector(u=1.0, z=10.0)
>>> x[auv.StateIdx.U], x[auv.StateIdx.Z]
(np.float64(1.0), np.float64(10.0))
>>> auv.as_dict(auv.input_vector(n=800.0))["n"]
800.0
"""

from __future__ import annotations

from collections.abc import Sequence
from enum import IntEnum

import numpy as np
from numpy.typing import ArrayLike

from ._validation import as_vector
from .exceptions import ConfigurationError, DimensionError

__all__ = [
    "INPUTS",
    "INPUT_UNITS",
    "N_INPUTS",
    "N_STATES",
    "PAPER_STATE_ORDER",
    "STATES",
    "STATE_UNITS",
    "InputIdx",
    "StateIdx",
    "as_dict",
    "from_paper_order",
    "input_index",
    "input_vector",
    "name_index",
    "name_indices",
    "state_index",
    "state_vector",
    "to_paper_order",
]

STATES: tuple[str, ...] = ("x", "y", "z", "phi", "theta", "psi", "u", "v", "w", "p", "q", "r")
"""State names, η = (x, y, z, φ, θ, ψ) then ν = (u, v, w, p, q, r)."""

INPUTS: tuple[str, ...] = ("delta_r", "delta_s", "delta_bp", "delta_bs", "n")
"""Input names in MSS ``npsauv`` order: rudder, stern plane, bow planes (port, starboard), RPM."""

STATE_UNITS: dict[str, str] = {
    "x": "m",
    "y": "m",
    "z": "m",
    "phi": "rad",
    "theta": "rad",
    "psi": "rad",
    "u": "m/s",
    "v": "m/s",
    "w": "m/s",
    "p": "rad/s",
    "q": "rad/s",
    "r": "rad/s",
}
INPUT_UNITS: dict[str, str] = {
    "delta_r": "rad",
    "delta_s": "rad",
    "delta_bp": "rad",
    "delta_bs": "rad",
    "n": "RPM",
}

N_STATES = len(STATES)
N_INPUTS = len(INPUTS)

PAPER_STATE_ORDER: tuple[str, ...] = (
    "x",
    "y",
    "z",
    "u",
    "v",
    "w",
    "phi",
    "theta",
    "psi",
    "p",
    "q",
    "r",
)
"""The paper's order (its X_M): positions, linear velocities, angles, rates."""


class StateIdx(IntEnum):
    """Index of each state in the auvlab state vector (``StateIdx.THETA == 4``)."""

    X, Y, Z, PHI, THETA, PSI, U, V, W, P, Q, R = range(12)


class InputIdx(IntEnum):
    """Index of each input in the auvlab input vector (``InputIdx.N == 4``)."""

    DELTA_R, DELTA_S, DELTA_BP, DELTA_BS, N = range(5)


_PAPER_PERM = np.array([STATES.index(s) for s in PAPER_STATE_ORDER])


def name_index(name: object, names: Sequence[str], what: str) -> int:
    """Index of ``name`` in ``names``; a ConfigurationError naming ``what`` if it is not there.

    Examples
    --------
    >>> name_index("theta", STATES, "state name")
    4
    """
    if isinstance(name, str) and name in names:
        return list(names).index(name)
    raise ConfigurationError(f"{what}: unknown name {name!r}; expected one of {list(names)}")


def name_indices(
    names: Sequence[str] | str | None, available: Sequence[str], what: str
) -> tuple[int, ...]:
    """Indices in ``available`` of a name or a list of distinct names (None: all of them).

    Raises
    ------
    ConfigurationError
        An unknown or repeated name, an empty list, or not a list of names; the message names
        the argument ``what``.

    Examples
    --------
    >>> name_indices(["n", "delta_s"], INPUTS, "inputs")
    (4, 1)
    """
    if names is None:
        return tuple(range(len(available)))
    if isinstance(names, str):
        names = [names]
    try:
        chosen = list(names)
    except TypeError:
        raise ConfigurationError(
            f"{what}: expected a list of names from {list(available)}, got {names!r}"
        ) from None
    if not chosen:
        raise ConfigurationError(f"{what}: expected at least one name, got an empty list")
    idx = tuple(name_index(n, available, what) for n in chosen)
    if len(set(idx)) != len(idx):
        raise ConfigurationError(f"{what}: names must be distinct, got {chosen}")
    return idx


def state_index(name: str) -> int:
    """Index of the state called ``name`` (raises a clear error for unknown names).

    Examples
    --------
    >>> state_index("theta")
    4
    """
    return name_index(name, STATES, "state name")


def input_index(name: str) -> int:
    """Index of the input called ``name`` (raises a clear error for unknown names).

    Examples
    --------
    >>> input_index("n")
    4
    """
    return name_index(name, INPUTS, "input name")


def _named_vector(names: tuple[str, ...], what: str, values: dict[str, float]) -> np.ndarray:
    vec = np.zeros(len(names))
    for key, val in values.items():
        vec[name_index(key, names, what)] = as_vector(val, f"{what}({key}=...)", 1)[0]
    return vec


def state_vector(**values: float) -> np.ndarray:
    """Build a (12,) state vector by name; unnamed states are zero.

    Parameters
    ----------
    **values : float
        State values in SI units and radians, e.g. ``u=1.0, z=10.0, theta=np.deg2rad(10)``.

    Returns
    -------
    x : (12,) ndarray

    Examples
    --------
    >>> state_vector(u=1.0, z=10.0)
    array([ 0.,  0., 10.,  0.,  0.,  0.,  1.,  0.,  0.,  0.,  0.,  0.])
    """
    return _named_vector(STATES, "state_vector", values)


def input_vector(**values: float) -> np.ndarray:
    """Build a (5,) input vector by name (planes in rad, ``n`` in RPM); unnamed inputs are zero.

    Examples
    --------
    >>> input_vector(n=800.0, delta_s=0.5).tolist()
    [0.0, 0.5, 0.0, 0.0, 800.0]
    """
    return _named_vector(INPUTS, "input_vector", values)


def as_dict(vec: ArrayLike) -> dict[str, float]:
    """Name the entries of a (12,) state or (5,) input vector.

    Examples
    --------
    >>> as_dict(state_vector(u=1.0))["u"]
    1.0
    """
    arr = np.asarray(vec, dtype=float)
    if arr.shape == (N_STATES,):
        names = STATES
    elif arr.shape == (N_INPUTS,):
        names = INPUTS
    else:
        raise DimensionError(
            f"vec: expected shape ({N_STATES},) (a state) or ({N_INPUTS},) (an input), "
            f"got {arr.shape}"
        )
    return {name: float(v) for name, v in zip(names, arr, strict=True)}


def to_paper_order(x: ArrayLike) -> np.ndarray:
    """Reorder an auvlab state vector into the paper's [x, y, z, u, v, w, φ, θ, ψ, p, q, r].

    Examples
    --------
    >>> to_paper_order(state_vector(x=200.0, z=10.0, u=1.0))[:4]
    array([200.,   0.,  10.,   1.])
    """
    return as_vector(x, "x", N_STATES, finite=False)[_PAPER_PERM]


def from_paper_order(x_paper: ArrayLike) -> np.ndarray:
    """Inverse of :func:`to_paper_order`: the paper's X_M into an auvlab state vector.

    Examples
    --------
    >>> x = from_paper_order([200, 0, 10, 1, 0, 0, 0, 0, 0, 0, 0, 0])
    >>> as_dict(x)["u"], as_dict(x)["z"]
    (1.0, 10.0)
    """
    xp = as_vector(x_paper, "x_paper", N_STATES, finite=False)
    out = np.empty(N_STATES)
    out[_PAPER_PERM] = xp
    return out
