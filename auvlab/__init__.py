"""auvlab — constrained MPC speed control of a 6-DOF AUV, as a course and a library.

The package rebuilds Ghenaati & Aghaei (2016), *Speed Control of Autonomous Underwater Vehicle with
Constraints Using Model Predictive Control*, on the Healey–Lienard vehicle (Fossen's MSS
``npsauv``). Import it as ``import auvlab as auv``.
"""

from __future__ import annotations

import importlib.abc as _abc
import sys as _sys
import warnings as _warnings
from importlib import import_module as _import_module
from importlib.util import spec_from_loader as _spec_from_loader
from typing import TYPE_CHECKING, Any

from . import discretization, exceptions, linearization, paper
from ._version import __version__
from .conventions import (
    INPUT_UNITS,
    INPUTS,
    N_INPUTS,
    N_STATES,
    PAPER_STATE_ORDER,
    STATE_UNITS,
    STATES,
    InputIdx,
    StateIdx,
    as_dict,
    from_paper_order,
    input_index,
    input_vector,
    state_index,
    state_vector,
    to_paper_order,
)
from .discretization import DiscreteAffineModel, discretize, euler_discretize
from .disturbances import CurrentPlant, current_plant, state_derivative_in_current
from .dynamics import state_derivative, state_derivative_batch
from .exceptions import (
    AuvlabError,
    ConfigurationError,
    DimensionError,
    InfeasibleError,
    MissingDependencyError,
    NonFiniteError,
    SingularityError,
    SolverError,
    UnitError,
)
from .kinematics import euler_rate_matrix, kinematics_jacobian, rotation_zyx, skew, wrap_to_pi
from .linearization import AffineModel, jacobian, linearize
from .model import auv_nlsys, trim
from .mpc import (
    CondensedQP,
    CondensedQPBuilder,
    LinearMPC,
    MPCConfig,
    MPCController,
    QPResult,
    QPSolver,
    StepInfo,
    build_condensed_qp,
    input_constraints,
    planned_inputs,
    rate_bounds_per_step,
    receding_horizon_move,
    state_constraints,
)
from .prediction import (
    StatePrediction,
    augment_delta_u,
    prediction_matrices,
    receding_horizon_gains,
    state_prediction,
    unconstrained_delta_u,
)
from .rigid_body import inertia_tensor, rigid_body_coriolis, rigid_body_mass_matrix
from .simulate import (
    ClosedLoopResult,
    one_blas_thread,
    rk4_step,
    simulate_closed_loop,
    simulate_open_loop,
)
from .vehicles import (
    NPSAUV,
    crossflow_forces,
    forces,
    hydrodynamic_coriolis_forces,
    mass_matrix,
    propulsion_control_forces,
    restoring_forces,
)

if TYPE_CHECKING:
    from collections.abc import Sequence
    from importlib.machinery import ModuleSpec
    from types import ModuleType

    from . import design, estimation, grading, nonlinear, plotting

# Old module paths. The renamed modules (``auvlab.linearize`` is now the function) are the same
# module objects under their old names; the flat QP/MPC modules that became auvlab.mpc are loaded
# on first import as modules re-exporting their new home's names (a DeprecationWarning where no
# course material imports them any more).
for _old, _new in (("linearize", linearization), ("discretize", discretization),
                   ("jacobian", linearization), ("jacobians", linearization)):  # fmt: skip
    _sys.modules.setdefault(f"{__name__}.{_old}", _new)
    globals().setdefault(_old, _new)  # auvlab.jacobians, a module attribute (the rest: functions)
_MOVED = {
    "qp": "mpc",
    "qp_solver": "mpc.solvers",
    "qp_polish": "mpc.solvers.polish",
    "mpc_arguments": "mpc.problem",
    "qp_builder": "mpc.qp",
    "receding_horizon": "mpc",
}
_DEPRECATED = {"qp_solver", "qp_polish", "mpc_arguments"}


class _MovedModules(_abc.MetaPathFinder, _abc.Loader):
    """Finds and loads ``auvlab.<old name>`` for the modules of :data:`_MOVED`."""

    def find_spec(
        self, fullname: str, path: Sequence[str] | None = None, target: ModuleType | None = None
    ) -> ModuleSpec | None:
        pkg, _, old = fullname.rpartition(".")
        if pkg != __name__ or old not in _MOVED:
            return None
        return _spec_from_loader(fullname, self)

    def exec_module(self, module: ModuleType) -> None:
        old = module.__name__.rpartition(".")[2]
        new = _import_module(f"{__name__}.{_MOVED[old]}")
        if old in _DEPRECATED:
            message = f"{module.__name__} is deprecated: import from {new.__name__}"
            _warnings.warn(message, DeprecationWarning, stacklevel=2)
        names = vars(module)["__all__"] = list(vars(new)["__all__"])
        vars(module).update((name, getattr(new, name)) for name in names)


_sys.meta_path.append(_MovedModules())


def __getattr__(name: str) -> Any:
    """``auvlab.plotting``, ``.grading``, ``.estimation``, ``.design``, ``.nonlinear``: on use."""
    if name in ("plotting", "grading", "estimation", "design", "nonlinear"):
        return _import_module(f".{name}", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "INPUTS",
    "INPUT_UNITS",
    "NPSAUV",
    "N_INPUTS",
    "N_STATES",
    "PAPER_STATE_ORDER",
    "STATES",
    "STATE_UNITS",
    "AffineModel",
    "AuvlabError",
    "ClosedLoopResult",
    "CondensedQP",
    "CondensedQPBuilder",
    "ConfigurationError",
    "CurrentPlant",
    "DimensionError",
    "DiscreteAffineModel",
    "InfeasibleError",
    "InputIdx",
    "LinearMPC",
    "MPCConfig",
    "MPCController",
    "MissingDependencyError",
    "NonFiniteError",
    "QPResult",
    "QPSolver",
    "SingularityError",
    "SolverError",
    "StateIdx",
    "StatePrediction",
    "StepInfo",
    "UnitError",
    "__version__",
    "as_dict",
    "augment_delta_u",
    "auv_nlsys",
    "build_condensed_qp",
    "crossflow_forces",
    "current_plant",
    "design",
    "discretize",
    "estimation",
    "euler_discretize",
    "euler_rate_matrix",
    "exceptions",
    "forces",
    "from_paper_order",
    "grading",
    "hydrodynamic_coriolis_forces",
    "inertia_tensor",
    "input_constraints",
    "input_index",
    "input_vector",
    "jacobian",
    "kinematics_jacobian",
    "linearize",
    "mass_matrix",
    "nonlinear",
    "one_blas_thread",
    "paper",
    "planned_inputs",
    "plotting",
    "prediction_matrices",
    "propulsion_control_forces",
    "rate_bounds_per_step",
    "receding_horizon_gains",
    "receding_horizon_move",
    "restoring_forces",
    "rigid_body_coriolis",
    "rigid_body_mass_matrix",
    "rk4_step",
    "rotation_zyx",
    "simulate_closed_loop",
    "simulate_open_loop",
    "skew",
    "state_constraints",
    "state_derivative",
    "state_derivative_batch",
    "state_derivative_in_current",
    "state_index",
    "state_prediction",
    "state_vector",
    "to_paper_order",
    "trim",
    "unconstrained_delta_u",
    "wrap_to_pi",
]
