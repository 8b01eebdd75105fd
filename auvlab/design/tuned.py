"""A tuned MPC for the paper's speed step: horizon rule, Bryson's weights, LQR terminal cost.

See :func:`tuned_controller` for the design and the measurements behind each choice.

Examples
--------
>>> from auvlab.paper import PaperScenario
>>> mpc = tuned_controller(PaperScenario())
>>> mpc.Np, mpc.Nc, mpc.horizon.problem.terminal
(80, 20, 'lqr')
"""

from __future__ import annotations

import math
from typing import Any

from .._validation import check_int, check_positive
from ..exceptions import ConfigurationError
from ..mpc import MPCController
from ..paper import PaperScenario

__all__ = ["bryson_overrides", "horizon_for_excursion", "tuned_controller"]

TUNED_NP = 80
"""Prediction horizon of the tuned design [samples] (20 s at Δt = 0.25 s)."""

TUNED_NC = 20
"""Control horizon of the tuned design [samples] (5 s)."""

MAX_DEVIATION = {
    "u": 0.005,
    "v": 0.1,
    "w": 0.1,
    "p": 0.05,
    "q": 0.05,
    "r": 0.05,
    "theta": 0.05,
}
"""Bryson's largest acceptable deviations (m/s, rad/s, rad): the speed's is the settling band,
1 % of the paper's 0.5 m/s step; pitch and the angular rates about 3° and 3°/s; sway and heave
0.1 m/s."""


def horizon_for_excursion(excursion_rpm: float, scenario: PaperScenario) -> int:
    """The shortest Np whose Np·Δt covers undoing a propeller excursion at its rate limit.

    Parameters
    ----------
    excursion_rpm : float
        How far above (or below) its final value the propeller may go [RPM].
    scenario : PaperScenario
        For Δt and the rate limit (``n_rate_rpm_per_s``).

    Returns
    -------
    int
        ceil(excursion / rate / Δt).

    Examples
    --------
    The paper's Np = 40 loop drives the propeller to 1506 RPM; the trim at 1 m/s is 796 RPM:

    >>> horizon_for_excursion(1506.5 - 795.8, PaperScenario())
    72
    """
    ex = check_positive(excursion_rpm, "excursion_rpm", unit=" RPM")
    return math.ceil(ex / scenario.n_rate_rpm_per_s / scenario.dt - 1e-9)


def bryson_overrides(max_deviation: dict[str, float] | None = None) -> dict[str, Any]:
    """Scenario fields for Bryson's weights: 1/(largest acceptable value)² on each signal.

    Parameters
    ----------
    max_deviation : dict, optional
        Largest acceptable deviation per state (default :data:`MAX_DEVIATION`): keys "u", "v",
        "w", "p", "q", "r", "theta" (m/s, rad/s, rad).

    Returns
    -------
    dict
        ``q_weights`` (on u, v, w, p, q, r), ``theta_weight``, and the move weights
        ``r_n_per_rpm2`` = 1/(10 RPM)² and ``r_plane_per_deg2`` = 1/(1°)²: the largest move of
        one sample that Table 2's rate limits allow (40 RPM/s and 4°/s at Δt = 0.25 s).

    Notes
    -----
    Bryson & Ho, *Applied Optimal Control* (1975), sec. 5.4; Franklin, Powell & Emami-Naeini,
    *Feedback Control of Dynamic Systems*, sec. 7.6: Q_ii = 1/x_i,max², R_jj = 1/u_j,max².

    Examples
    --------
    >>> o = bryson_overrides()
    >>> o["q_weights"][0], o["theta_weight"], o["r_plane_per_deg2"]
    (40000.0, 400.0, 1.0)
    """
    dev = dict(MAX_DEVIATION if max_deviation is None else max_deviation)
    for name in MAX_DEVIATION:
        if name not in dev:
            raise ConfigurationError(
                f"max_deviation: expected a value for each of {list(MAX_DEVIATION)}, "
                f"missing {name!r}"
            )
        dev[name] = check_positive(dev[name], f"max_deviation[{name!r}]")
    q = tuple(round(1.0 / dev[n] ** 2, 9) for n in ("u", "v", "w", "p", "q", "r"))
    return {
        "q_weights": q,
        "theta_weight": round(1.0 / dev["theta"] ** 2, 9),
        "r_n_per_rpm2": 1.0 / 10.0**2,
        "r_plane_per_deg2": 1.0 / 1.0**2,
    }


def tuned_controller(
    scenario: PaperScenario | None = None, *, Np: int = TUNED_NP, Nc: int = TUNED_NC
) -> MPCController:
    """The tuned MPC: Np = 80, Nc = 20, Bryson's weights, the LQR terminal cost.

    Parameters
    ----------
    scenario : PaperScenario, optional
        Vehicle, Δt, Table 2 limits, reference (default ``PaperScenario()``); its weights and
        terminal cost are replaced by the tuned ones.
    Np, Nc : int
        Horizons (default 80 and 20 samples).

    Returns
    -------
    MPCController

    Notes
    -----
    **Horizon (Np = 80, 20 s).** The paper's loops overshoot because the propeller runs high
    (1506 RPM at Np = 40) and needs (1506 − 796)/40 ≈ 18 s at its 40 RPM/s limit to come back
    to the 796 RPM trim — longer than any of the paper's horizons (Np·Δt ≤ 10 s): the controller
    does not see the overshoot it is causing. Rule: Np·Δt ≳ the time to undo the largest input
    excursion at its rate limit (:func:`horizon_for_excursion`: 72 samples), so Np = 80.

    **Control horizon (Nc = 20, 5 s).** The moves beyond Nc are blocked (the input is held),
    which keeps the QP at 40 variables. Measured on the paper's step (200 s, Np = 80, the weights
    below, P = "lqr"; settling = 1 % of the step, and stays): Nc = 5, 10, 15, 20, 40 settle in
    59.8, 51.3, 46.8, 44.0, 38.9 s with 0.00, 0.08, 0.17, 0.31, 0.98 % overshoot; 20 keeps a
    margin below the 1 % overshoot bound. With Nc = 20, Np = 60, 80, 100 settle in 41.8, 44.0,
    45.4 s (0.33, 0.31, 0.29 %): beyond the rule, a longer horizon only costs time per step.

    **Weights (Bryson's rule,** :func:`bryson_overrides` **).** Q_ii = 1/x_i,max² with the speed's
    x_max the settling band itself (0.005 m/s → 4·10⁴), pitch and the rates 0.05 (→ 400), sway
    and heave 0.1 m/s (→ 100); R_jj = 1/(largest move per sample)²: 1/(10 RPM)² and 1/(1°)².
    Q_u = 400, 10⁴, 4·10⁴ (Nc = 10) gave 74.3, 53.3, 51.3 s.

    **Terminal cost (P = "lqr").** The DARE of the Δu-augmented model around the steady-state
    target (:mod:`auvlab.mpc.terminal`): it completes the cost (15), so that the finite horizon
    approximates the infinite-horizon cost consistently. It costs a target computation and a
    DARE per step.

    Examples
    --------
    >>> mpc = tuned_controller()
    >>> mpc.Np, mpc.Nc
    (80, 20)
    """
    sc = PaperScenario() if scenario is None else scenario
    Np = check_int(Np, "Np", minimum=1)
    Nc = check_int(Nc, "Nc", minimum=1)
    return sc.controller(Np, Nc, terminal="lqr", **bryson_overrides())
