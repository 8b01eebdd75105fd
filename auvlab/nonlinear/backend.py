"""CasADi, imported on first use: the optional dependency of :mod:`auvlab.nonlinear`.

CasADi (and the IPOPT solver it ships) is in the ``design`` extra. ``import auvlab`` and
``import auvlab.nonlinear`` work without it; the first call that needs it raises
:class:`~auvlab.exceptions.MissingDependencyError` naming the extra to install.
"""

from __future__ import annotations

from typing import Any

from ..exceptions import MissingDependencyError

__all__ = ["casadi_module"]


def casadi_module(what: str) -> Any:
    """The ``casadi`` module, or MissingDependencyError naming ``what`` needs it.

    Parameters
    ----------
    what : str
        The function or class that needs CasADi (for the message).

    Raises
    ------
    MissingDependencyError
        CasADi is not installed.

    Examples
    --------
    >>> ca = casadi_module("example")
    >>> ca.SX.sym("x").is_symbolic()
    True
    """
    try:
        import casadi
    except ImportError:
        raise MissingDependencyError(
            f"{what}: expected casadi to be installed (an optional dependency of the nonlinear "
            "MPC and the time-optimal reference), got ImportError; install it with pip install "
            '"auvlab[design]"'
        ) from None
    return casadi
