"""Vehicle models: one module per vehicle, each a frozen parameter dataclass plus its forces.

Examples
--------
>>> from auvlab.vehicles import NPSAUV
>>> NPSAUV(variant="mss").variant
'mss'
"""

from __future__ import annotations

from .npsauv import (
    NPSAUV,
    PROPELLER_FORMS,
    VARIANTS,
    crossflow_forces,
    forces,
    hydrodynamic_coriolis_forces,
    mass_matrix,
    propeller_terms,
    propulsion_control_forces,
    restoring_forces,
)

__all__ = [
    "NPSAUV",
    "PROPELLER_FORMS",
    "VARIANTS",
    "crossflow_forces",
    "forces",
    "hydrodynamic_coriolis_forces",
    "mass_matrix",
    "propeller_terms",
    "propulsion_control_forces",
    "restoring_forces",
]
