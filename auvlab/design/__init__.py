"""Controller design beyond the paper: baselines, LTV MPC, a tuned MPC, robustness.

Modules: :mod:`~auvlab.design.metrics` (settling time, overshoot and Table 2 violations, one
definition for every comparison), :mod:`~auvlab.design.baselines` (PI, LQR-clipped,
unconstrained-MPC-clipped), :mod:`~auvlab.design.ltv` (the MPC linearized along its previous
plan), :mod:`~auvlab.design.tuned` (a defended design: horizon rule, Bryson's weights, LQR
terminal cost), :mod:`~auvlab.design.montecarlo` (robustness to a mismatched plant, on joblib or
dask) and :mod:`~auvlab.design.compare` (``auvlab compare``). The measurements are in
``docs/design/controller_design.md``.
"""

from __future__ import annotations

from .baselines import BaselineInfo, InputLimits, LQRController, PIController, SaturatedMPC
from .ltv import LTVMPCController, PredictionErrors, ltv_prediction, prediction_errors
from .metrics import LIMIT_NAMES, StepMetrics, limit_violations, step_metrics
from .tuned import bryson_overrides, horizon_for_excursion, tuned_controller

__all__ = [
    "LIMIT_NAMES",
    "BaselineInfo",
    "InputLimits",
    "LQRController",
    "LTVMPCController",
    "PIController",
    "PredictionErrors",
    "SaturatedMPC",
    "StepMetrics",
    "bryson_overrides",
    "horizon_for_excursion",
    "limit_violations",
    "ltv_prediction",
    "prediction_errors",
    "step_metrics",
    "tuned_controller",
]
