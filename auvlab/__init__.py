"""auvlab — constrained MPC speed control of a 6-DOF AUV, as a course and a library.

The package rebuilds Ghenaati & Aghaei (2016), *Speed Control of Autonomous Underwater Vehicle with
Constraints Using Model Predictive Control*, on the Healey–Lienard vehicle (Fossen's MSS
``npsauv``). Import it as ``import auvlab as auv``.
"""

from __future__ import annotations

from . import exceptions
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
from .discretize import DiscreteAffineModel, discretize, euler_discretize
from .exceptions import (
    AuvlabError,
    ConfigurationError,
    DimensionError,
    InfeasibleError,
    NonFiniteError,
    SingularityError,
    SolverError,
    UnitError,
)
from .kinematics import euler_rate_matrix, kinematics_jacobian, rotation_zyx, skew, wrap_to_pi
from .prediction import (
    StatePrediction,
    augment_delta_u,
    prediction_matrices,
    receding_horizon_gains,
    state_prediction,
    unconstrained_delta_u,
)

__version__ = "0.1.0"

__all__ = [
    "INPUTS",
    "INPUT_UNITS",
    "N_INPUTS",
    "N_STATES",
    "PAPER_STATE_ORDER",
    "STATES",
    "STATE_UNITS",
    "AuvlabError",
    "ConfigurationError",
    "DimensionError",
    "DiscreteAffineModel",
    "InfeasibleError",
    "InputIdx",
    "NonFiniteError",
    "SingularityError",
    "SolverError",
    "StateIdx",
    "StatePrediction",
    "UnitError",
    "__version__",
    "as_dict",
    "augment_delta_u",
    "discretize",
    "euler_discretize",
    "euler_rate_matrix",
    "exceptions",
    "from_paper_order",
    "input_index",
    "input_vector",
    "kinematics_jacobian",
    "prediction_matrices",
    "receding_horizon_gains",
    "rotation_zyx",
    "skew",
    "state_index",
    "state_prediction",
    "state_vector",
    "to_paper_order",
    "unconstrained_delta_u",
    "wrap_to_pi",
]
