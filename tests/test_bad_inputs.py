"""The bad-input catalogue: every wrong argument of the public API gets a clear auvlab error.

Each case is ``(id, call, auvlab exception, built-in base, [substrings])``: the call must raise that
:class:`~auvlab.exceptions.AuvlabError` subclass (which also derives from the matching built-in,
so ``except ValueError`` keeps working), and the message must contain the argument's name, what
was expected and what was received. The ``auvlab paper`` command line is checked in a separate
process: a non-zero exit status and a one-line message on stderr, no traceback.
"""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import auvlab as auv
from auvlab.exceptions import (
    AuvlabError,
    ConfigurationError,
    DimensionError,
    InfeasibleError,
    NonFiniteError,
    SingularityError,
    UnitError,
)
from auvlab.paper import PaperScenario

X0, U0 = auv.trim(speed=1.0, depth=10.0)
NAN, INF = float("nan"), float("inf")


def with_entry(vec, name, names, value):
    out = np.array(vec, dtype=float)
    out[names.index(name)] = value
    return out


def mpc(**kw):
    """A small valid MPCController, with ``kw`` overriding its arguments."""
    args = dict(
        Np=5,
        Q={"u": 400.0, "theta": 400.0},
        R={"n": 0.01, "delta_s": 300.0},
        x_ref=X0,
        input_bounds={"n": (0.0, 1800.0), "delta_s": (-0.5, 0.5)},
        rate_bounds_per_s={"n": 40.0, "delta_s": math.radians(4.0)},
    )
    args.update(kw)
    return auv.MPCController(**args)


F2, G2 = np.eye(2), np.ones((2, 1))
LIN = auv.linearize(auv.NPSAUV(), X0, U0, inputs=["n", "delta_s"])
S, I = auv.STATES, auv.INPUTS

CASES = [
    # --- shapes, NaN/inf ---------------------------------------------------------------------
    ("x-shape", lambda: auv.state_derivative(np.zeros(3), U0),
     DimensionError, ValueError, ["x:", "(12,)", "(3,)"]),
    ("u-2d", lambda: auv.state_derivative(X0, np.zeros((5, 2))),
     DimensionError, ValueError, ["u:", "(5,)", "(5, 2)"]),
    ("x-text", lambda: auv.state_derivative("abc", U0),
     DimensionError, ValueError, ["x:", "numeric array", "str"]),
    ("x-nan", lambda: auv.state_derivative(with_entry(X0, "theta", S, NAN), U0),
     NonFiniteError, ValueError, ["x:", "finite", "nan", "'theta'"]),
    ("u-inf", lambda: auv.state_derivative(X0, with_entry(U0, "n", I, INF)),
     NonFiniteError, ValueError, ["u:", "finite", "inf", "'n'"]),
    ("eta-shape", lambda: auv.kinematics_jacobian(np.zeros(5)),
     DimensionError, ValueError, ["eta:", "(6,)", "(5,)"]),
    ("linearize-x0-shape", lambda: auv.linearize(auv.NPSAUV(), X0[:6], U0),
     DimensionError, ValueError, ["x0:", "(12,)", "(6,)"]),
    ("discretize-A-not-square", lambda: auv.discretize(np.zeros((3, 2)), np.zeros((3, 1)), 0.1),
     DimensionError, ValueError, ["A:", "square", "(3, 2)"]),
    ("discretize-A-nan", lambda: auv.discretize(np.full((2, 2), NAN), G2, 0.1),
     NonFiniteError, ValueError, ["A:", "finite", "nan"]),
    ("mpc-x_ref-shape", lambda: mpc(x_ref=X0[:6]),
     DimensionError, ValueError, ["x_ref:", "(12,)", "(6,)"]),
    ("mpc-step-x-shape", lambda: mpc().step(X0[:11], U0),
     DimensionError, ValueError, ["x:", "(12,)", "(11,)"]),
    ("mpc-step-u_prev-nan", lambda: mpc().step(X0, with_entry(U0, "n", I, NAN)),
     NonFiniteError, ValueError, ["u_prev:", "finite", "nan", "'n'"]),
    ("simulate-x0-nan", lambda: auv.simulate_closed_loop(mpc(), np.full(12, NAN), U0, 1.0),
     NonFiniteError, ValueError, ["x0:", "finite", "nan"]),
    ("open-loop-u-shape",
     lambda: auv.simulate_open_loop(auv.NPSAUV(), X0, np.zeros((4, 3)), 0.25),
     DimensionError, ValueError, ["u:", "(5, ?)", "(4, 3)"]),
    # --- sample time, horizons ---------------------------------------------------------------
    ("discretize-dt-zero", lambda: auv.discretize(LIN, 0.0),
     ConfigurationError, ValueError, ["dt:", "> 0", "0.0"]),
    ("discretize-dt-negative", lambda: auv.discretize(LIN.A, LIN.B, -0.25),
     ConfigurationError, ValueError, ["dt:", "> 0", "-0.25"]),
    ("mpc-dt-negative", lambda: mpc(dt=-0.25),
     ConfigurationError, ValueError, ["dt:", "> 0", "-0.25"]),
    ("prediction-Np-zero", lambda: auv.state_prediction(F2, G2, 0, 1),
     ConfigurationError, ValueError, ["Np:", ">= 1", "0"]),
    ("prediction-Nc-above-Np", lambda: auv.state_prediction(F2, G2, 3, 5),
     ConfigurationError, ValueError, ["Nc:", "Nc <= Np = 3", "got 5"]),
    ("mpc-Np-zero", lambda: mpc(Np=0),
     ConfigurationError, ValueError, ["Np:", ">= 1", "got 0"]),
    ("mpc-Np-float", lambda: mpc(Np=2.5),
     ConfigurationError, ValueError, ["Np:", "an integer", "2.5"]),
    ("mpc-Nc-above-Np", lambda: mpc(Np=5, Nc=6),
     ConfigurationError, ValueError, ["Nc:", "Nc <= Np = 5", "got 6"]),
    ("simulate-t_final-negative", lambda: auv.simulate_closed_loop(mpc(), X0, U0, -1.0),
     ConfigurationError, ValueError, ["t_final:", "> 0", "-1.0"]),
    ("simulate-substeps-zero", lambda: auv.simulate_closed_loop(mpc(), X0, U0, 1.0, substeps=0),
     ConfigurationError, ValueError, ["substeps:", ">= 1", "0"]),
    ("paper-horizon-zero", lambda: PaperScenario(horizons=(0,)),
     ConfigurationError, ValueError, ["horizons:", ">= 1", "0"]),
    # --- names ---------------------------------------------------------------------------------
    ("state-name", lambda: auv.state_index("speed"),
     ConfigurationError, ValueError, ["state name", "'theta'", "'speed'"]),
    ("linearize-input-name", lambda: auv.linearize(auv.NPSAUV(), X0, U0, inputs=["thrust"]),
     ConfigurationError, ValueError, ["inputs:", "'delta_s'", "'thrust'"]),
    ("mpc-input-name", lambda: mpc(inputs=("thrust",), R=[1.0]),
     ConfigurationError, ValueError, ["inputs:", "'delta_s'", "'thrust'"]),
    ("mpc-Q-state-name", lambda: mpc(Q={"speed": 1.0}),
     ConfigurationError, ValueError, ["Q:", "'theta'", "'speed'"]),
    ("mpc-R-input-name", lambda: mpc(R={"rpm": 1.0}),
     ConfigurationError, ValueError, ["R:", "['n', 'delta_s']", "'rpm'"]),
    ("mpc-state-bound-name", lambda: mpc(state_bounds={"depth": (None, 11.0)}),
     ConfigurationError, ValueError, ["state_bounds:", "'z'", "'depth'"]),
    ("mpc-terminal-name", lambda: mpc(P="terminal"),
     ConfigurationError, ValueError, ["P:", "'dare'", "'terminal'"]),
    ("qp-solver-name", lambda: auv.QPSolver("nope"),
     ConfigurationError, ValueError, ["solver:", "'proxsuite'", "'nope'"]),
    ("vehicle-variant", lambda: auv.NPSAUV("matlab"),
     ConfigurationError, ValueError, ["variant:", "['corrected', 'mss']", "'matlab'"]),
    ("vehicle-object", lambda: auv.state_derivative(X0, U0, vehicle="npsauv"),
     ConfigurationError, ValueError, ["vehicle:", "NPSAUV()", "str"]),
    ("simulate-controller", lambda: auv.simulate_closed_loop(object(), X0, U0, 1.0),
     ConfigurationError, ValueError, ["controller:", "step(x, u_prev)", "object without"]),
    # --- bounds --------------------------------------------------------------------------------
    ("mpc-input-bounds-reversed", lambda: mpc(input_bounds={"n": (1800.0, 0.0)}),
     InfeasibleError, ValueError, ["u_min", "u_min <= u_max", "u_min[0] = 1800 > u_max[0] = 0"]),
    ("mpc-state-bounds-reversed", lambda: mpc(state_bounds={"z": (12.0, 11.0)}),
     InfeasibleError, ValueError, ["x_min", "x_min <= x_max", "x_min[0] = 12 > x_max[0] = 11"]),
    ("qp-rate-bounds-reversed",
     lambda: auv.build_condensed_qp([0.0], [[1.0]], [0.0], Q=[1.0], R=[1.0], du_min=[1.0],
                                    du_max=[-1.0]),
     InfeasibleError, ValueError, ["du_min", "du_min <= du_max", "du_min[0] = 1 > du_max[0] = -1"]),
    ("mpc-rate-negative", lambda: mpc(rate_bounds_per_s={"n": -40.0}),
     ConfigurationError, ValueError, ["rate_bounds_per_s['n']", "magnitude >= 0", "-40.0"]),
    ("mpc-bound-nan", lambda: mpc(input_bounds={"n": (NAN, 1800.0)}),
     ConfigurationError, ValueError, ["input_bounds['n']", "numbers or None", "nan"]),
    # --- weights -------------------------------------------------------------------------------
    ("mpc-Q-negative", lambda: mpc(Q={"u": -1.0}),
     ConfigurationError, ValueError, ["Q:", "non-negative", "-1 at index 6"]),
    ("mpc-Q-not-psd", lambda: mpc(Q=np.diag([1.0] * 11 + [-1.0])),
     ConfigurationError, ValueError, ["Q:", "positive semidefinite", "smallest eigenvalue -1"]),
    ("mpc-R-nan", lambda: mpc(R={"n": NAN}),
     NonFiniteError, ValueError, ["R:", "finite", "nan"]),
    ("mpc-Q-size", lambda: mpc(Q=np.ones(5)),
     ConfigurationError, ValueError, ["Q, R:", "12 states", "got 5"]),
    ("mpc-penalty-zero", lambda: mpc(penalty=0.0),
     ConfigurationError, ValueError, ["penalty:", "> 0", "0.0"]),
    # --- degrees where radians are expected ------------------------------------------------
    ("mpc-pitch-bound-degrees", lambda: mpc(state_bounds={"theta": (-30.0, 30.0)}),
     UnitError, ValueError, ["state_bounds['theta']", "radians", "got -30", "np.deg2rad"]),
    ("mpc-plane-bound-degrees", lambda: mpc(input_bounds={"delta_s": (-30.0, 30.0)}),
     UnitError, ValueError, ["input_bounds['delta_s']", "radians", "got -30"]),
    # --- physics and other ranges ----------------------------------------------------------
    ("vehicle-length-zero", lambda: auv.NPSAUV(L=0.0),
     ConfigurationError, ValueError, ["L:", "> 0", "0.0"]),
    ("vehicle-coefficient-nan", lambda: auv.NPSAUV(Cd0=NAN),
     NonFiniteError, ValueError, ["Cd0:", "finite", "nan"]),
    ("vehicle-strips", lambda: auv.NPSAUV(n_strips=1),
     ConfigurationError, ValueError, ["n_strips:", ">= 2", "1"]),
    ("vehicle-inertia", lambda: auv.NPSAUV(Ix=-1.0),
     ConfigurationError, ValueError, ["Ix, Iy, Iz", "positive definite inertia", "-1.027"]),
    ("trim-speed-negative", lambda: auv.trim(speed=-1.0),
     ConfigurationError, ValueError, ["speed:", "> 0", "-1.0"]),
    ("euler-singular", lambda: auv.euler_rate_matrix(0.0, math.pi / 2),
     SingularityError, ValueError, ["theta:", "away from pi/2", "(90 deg)"]),
    ("qp-max_iter-zero", lambda: auv.QPSolver(max_iter=0),
     ConfigurationError, ValueError, ["max_iter:", ">= 1", "0"]),
]  # fmt: skip


def test_catalogue_is_large_and_distinct():
    ids = [c[0] for c in CASES]
    assert len(ids) >= 30 and len(set(ids)) == len(ids)


@pytest.mark.parametrize(("call", "exc", "builtin", "parts"), [c[1:] for c in CASES],
                         ids=[c[0] for c in CASES])  # fmt: skip
def test_bad_input_raises_a_clear_auvlab_error(call, exc, builtin, parts):
    assert issubclass(exc, AuvlabError) and issubclass(exc, builtin)
    with pytest.raises(exc) as info:
        call()
    assert isinstance(info.value, builtin)
    message = str(info.value)
    missing = [p for p in parts if p not in message]
    assert not missing, f"message {message!r} lacks {missing}"


# ---------------------------------------------------------------------------------------------
# The command line
# ---------------------------------------------------------------------------------------------

CLI_CASES = [
    (["--horizons", "0"], ["--horizons", ">= 1", "[0]"]),
    (["--horizons", "10", "-3"], ["--horizons", ">= 1", "-3"]),
    (["--t-final", "-1"], ["--t-final", "> 0", "-1"]),
    (["--t-final", "0"], ["--t-final", "> 0", "0"]),
    (["--vehicle-variant", "matlab"], ["--vehicle-variant", "corrected", "'matlab'"]),
]


@pytest.mark.parametrize(("args", "parts"), CLI_CASES, ids=[" ".join(c[0]) for c in CLI_CASES])
def test_cli_rejects_out_of_range_flags_without_a_traceback(args, parts, tmp_path):
    cmd = [sys.executable, "-c", "import sys; from auvlab.cli import main; sys.exit(main())"]
    proc = subprocess.run(
        [*cmd, "paper", "--out", str(tmp_path / "out"), "--no-progress", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=Path(__file__).resolve().parents[1],
    )
    assert proc.returncode != 0
    assert "Traceback" not in proc.stderr + proc.stdout
    missing = [p for p in parts if p not in proc.stderr]
    assert not missing, f"stderr {proc.stderr!r} lacks {missing}"
    assert not (tmp_path / "out").exists()  # nothing was run
