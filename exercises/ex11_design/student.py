"""Exercise 11 — designing the controller: choose horizons, weights and a terminal cost so that
the closed loop from the paper's start meets a specification, and the horizon rule behind it.
The task and the specification are in README.md.

WHAT TO EDIT: only the lines between ``# BEGIN YOUR CODE`` and ``# END YOUR CODE`` inside each
function below (replace the ``raise NotImplementedError(...)`` line with your code). Do not
rename the functions or change their arguments, and do not edit ``test_ex11_design.py``.
``design()`` returns data (a dict); the grader builds the MPC from it with the paper's vehicle,
Δt = 0.25 s and Table 2 limits, and runs it. Use ``math`` and numpy for your arithmetic; try
your design in a notebook first with ``auvlab.MPCController`` and
``auvlab.simulate_closed_loop`` (notebook 11 shows how).

HOW TO CHECK: from the repository (any folder inside it) run::

    auvlab grade ex11

or, in a notebook, ``import auvlab as auv; auv.grading.check("ex11")``. Unfinished functions
read "not attempted"; a design that misses a criterion says which one and by how much. For full
tracebacks run ``pytest exercises/ex11_design``.
"""

from __future__ import annotations

import math  # for your arithmetic (math.radians, math.ceil, ...)


def design():
    """Your MPC for the paper's start (u₀ = 0.5 m/s, θ₀ = 10°, z₀ = 10 m) to 1 m/s.

    Returns
    -------
    design : dict
        ``{"Np": int, "Nc": int, "Q": {state name: weight}, "R": {input name: weight},
        "P": "Q" | "lqr" | "dare"}`` ("P" may be left out: ``"Q"``). Q weighs the deviation of
        the named states from the reference (u = 1 m/s, everything else 0) per unit² (m/s, rad,
        rad/s, m), states not named weigh 0; R weighs each move Δn (per RPM²) and Δδs (per
        rad²), both > 0. See README.md for the specification and the names.
    """
    # BEGIN YOUR CODE
    raise NotImplementedError("design: pick Np, Nc, Q, R (and P) that meet the specification")
    # END YOUR CODE


# --- Part 2 (understanding): the horizon rule; see README.md -----------------------------------


def unwind_samples(n_peak, n_final, rate_per_s, dt):
    """Samples an input needs to come back from ``n_peak`` to ``n_final`` at its rate limit.

    Parameters
    ----------
    n_peak, n_final : float
        The input's peak and its final value (e.g. RPM).
    rate_per_s : float
        Its rate limit per second (e.g. 40 RPM/s); raise ``ValueError`` unless > 0.
    dt : float
        Sample time [s].

    Returns
    -------
    samples : int
        The smallest number of samples that covers |n_peak − n_final|.
    """
    # BEGIN YOUR CODE
    raise NotImplementedError("unwind_samples: how many samples at the rate limit?")
    # END YOUR CODE
