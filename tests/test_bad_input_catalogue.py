"""The bad-input catalogue: every wrong argument of the public API gets a clear auvlab error.

No case may return a result silently or hang (each runs under a per-case timeout).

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
import tempfile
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
VEH = auv.NPSAUV()
U_HOLD = np.tile(U0[:, None], (1, 3))
CJ = 1j  # a complex number where a real one is expected


def state(**kw):
    """X0 with the named entries replaced."""
    x = X0.copy()
    for name, value in kw.items():
        x[auv.state_index(name)] = value
    return x


def inputs(**kw):
    """U0 with the named entries replaced."""
    u = U0.copy()
    for name, value in kw.items():
        u[auv.input_index(name)] = value
    return u


class Ctrl:
    """A controller answering ``answer(x, u_prev)``; dt and vehicle overridable."""

    def __init__(self, answer=lambda x, u: u, dt=0.25, vehicle=VEH):
        self.answer, self.dt, self.vehicle = answer, dt, vehicle

    def step(self, x, u_prev):
        return self.answer(x, u_prev), None


def closed(controller=None, x0=X0, u0=U0, t_final=1.0, **kw):
    return auv.simulate_closed_loop(controller or Ctrl(), x0, u0, t_final, **kw)


def open_loop(vehicle=VEH, x0=X0, u=U_HOLD, dt=0.25, **kw):
    return auv.simulate_open_loop(vehicle, x0, u, dt, **kw)


def scenario(**kw):
    return PaperScenario(**kw)


_SCRATCH: list[Path] = []


def scratch() -> Path:
    """A fresh temporary folder (removed by the OS's temporary-file clean-up)."""
    _SCRATCH.append(Path(tempfile.mkdtemp(prefix="auvlab-catalogue-")))
    return _SCRATCH[-1]


def a_file() -> Path:
    path = scratch() / "a_file.txt"
    path.write_text("not a folder")
    return path


def tiny_run():
    return auv.paper.run(horizons=(5,), t_final=0.25)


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
     InfeasibleError, ValueError, ["input_bounds['n']", "lo <= hi", "(1800.0, 0.0)"]),
    ("mpc-state-bounds-reversed", lambda: mpc(state_bounds={"z": (12.0, 11.0)}),
     InfeasibleError, ValueError, ["state_bounds['z']", "lo <= hi", "(12.0, 11.0)"]),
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
     NonFiniteError, ValueError, ["R['n']:", "finite", "nan"]),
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
    # --- complex numbers are never silently made real ----------------------------------------
    ("skew-complex", lambda: auv.skew([CJ, 0.0, 0.0]),
     DimensionError, ValueError, ["a:", "real numbers", "complex"]),
    ("skew-complex-array", lambda: auv.skew(np.array([1.0, 2.0, 3.0]) * (1 + 1j)),
     DimensionError, ValueError, ["a:", "complex"]),
    ("rotation-complex-phi", lambda: auv.rotation_zyx(CJ, 0.0, 0.0),
     DimensionError, ValueError, ["phi:", "complex"]),
    ("rotation-complex-psi", lambda: auv.rotation_zyx(0.0, 0.0, np.complex128(1.0)),
     DimensionError, ValueError, ["psi:", "complex"]),
    ("euler-complex-theta", lambda: auv.euler_rate_matrix(0.0, 0.1 + 0j),
     DimensionError, ValueError, ["theta:", "complex"]),
    ("jacobian-complex-eta", lambda: auv.kinematics_jacobian(np.zeros(6) + 0j),
     DimensionError, ValueError, ["eta:", "complex"]),
    ("state-derivative-complex-x", lambda: auv.state_derivative(X0 + 0j, U0),
     DimensionError, ValueError, ["x:", "complex"]),
    ("state-derivative-complex-u", lambda: auv.state_derivative(X0, U0.astype(complex)),
     DimensionError, ValueError, ["u:", "complex"]),
    ("state-derivative-complex-list", lambda: auv.state_derivative([*X0[:11], CJ], U0),
     DimensionError, ValueError, ["x:", "complex"]),
    ("discretize-complex-A", lambda: auv.discretize(F2 * (1 + 0j), G2, 0.25),
     DimensionError, ValueError, ["A:", "complex"]),
    ("discretize-complex-B", lambda: auv.discretize(F2, G2 * 1j, 0.25),
     DimensionError, ValueError, ["B:", "complex"]),
    ("discretize-complex-drift", lambda: auv.discretize(F2, G2, 0.25, drift=[0.0, CJ]),
     DimensionError, ValueError, ["drift:", "complex"]),
    ("discretize-complex-dt", lambda: auv.discretize(F2, G2, 0.25 + 0j),
     ConfigurationError, ValueError, ["dt:", "real number"]),
    ("prediction-complex-F", lambda: auv.state_prediction(F2 + 0j, G2, 3),
     DimensionError, ValueError, ["F:", "complex"]),
    ("prediction-complex-h", lambda: auv.state_prediction(F2, G2, 3, h=[CJ, 0.0]),
     DimensionError, ValueError, ["h:", "complex"]),
    ("trim-complex-speed", lambda: auv.trim(speed=1 + 0j),
     ConfigurationError, ValueError, ["speed:", "real number"]),
    ("trim-complex-depth", lambda: auv.trim(depth=10 + 1j),
     DimensionError, ValueError, ["depth:", "complex"]),
    ("linearize-complex-x0", lambda: auv.linearize(VEH, X0 + 0j, U0),
     DimensionError, ValueError, ["x0:", "complex"]),
    ("open-loop-complex-u", lambda: open_loop(u=U_HOLD + 0j),
     DimensionError, ValueError, ["u:", "complex"]),
    ("closed-loop-complex-u0", lambda: closed(u0=U0 + 0j),
     DimensionError, ValueError, ["u0:", "complex"]),
    ("current-complex", lambda: auv.current_plant([0.1j, 0.0, 0.0]),
     DimensionError, ValueError, ["current:", "complex"]),
    ("state-vector-complex", lambda: auv.state_vector(u=CJ),
     DimensionError, ValueError, ["state_vector(u=...)", "complex"]),
    ("wrap-complex", lambda: auv.wrap_to_pi(CJ),
     DimensionError, ValueError, ["angle:", "complex"]),
    ("vehicle-complex-length", lambda: auv.NPSAUV(L=5.3 + 0j),
     ConfigurationError, ValueError, ["L:", "real number"]),
    # --- NaN / inf / text -----------------------------------------------------------------------
    ("wrap-nan", lambda: auv.wrap_to_pi(NAN),
     NonFiniteError, ValueError, ["angle:", "finite", "nan"]),
    ("wrap-inf", lambda: auv.wrap_to_pi(INF),
     NonFiniteError, ValueError, ["angle:", "finite", "inf"]),
    ("wrap-array-nan", lambda: auv.wrap_to_pi(np.array([0.0, NAN])),
     NonFiniteError, ValueError, ["angle:", "finite", "nan"]),
    ("wrap-text", lambda: auv.wrap_to_pi("pi"),
     DimensionError, ValueError, ["angle:", "numeric array", "str"]),
    ("rotation-nan-theta", lambda: auv.rotation_zyx(0.0, NAN, 0.0),
     NonFiniteError, ValueError, ["theta:", "finite", "nan"]),
    ("rotation-text-psi", lambda: auv.rotation_zyx(0.0, 0.0, "north"),
     DimensionError, ValueError, ["psi:", "numeric array"]),
    ("rotation-vector-phi", lambda: auv.rotation_zyx(np.zeros(2), 0.0, 0.0),
     DimensionError, ValueError, ["phi:", "(1,)", "(2,)"]),
    ("euler-nan-phi", lambda: auv.euler_rate_matrix(NAN, 0.0),
     NonFiniteError, ValueError, ["phi:", "finite"]),
    ("euler-singular-negative", lambda: auv.euler_rate_matrix(0.0, -math.pi / 2),
     SingularityError, ValueError, ["theta:", "away from pi/2", "-90"]),
    ("jacobian-nan", lambda: auv.kinematics_jacobian([0, 0, 0, 0, NAN, 0]),
     NonFiniteError, ValueError, ["eta:", "finite"]),
    ("jacobian-singular", lambda: auv.kinematics_jacobian([0, 0, 0, 0, math.pi / 2, 0]),
     SingularityError, ValueError, ["theta:", "pi/2"]),
    ("skew-shape", lambda: auv.skew(np.zeros(4)),
     DimensionError, ValueError, ["a:", "(3,)", "(4,)"]),
    ("skew-nan", lambda: auv.skew([NAN, 0.0, 0.0]),
     NonFiniteError, ValueError, ["a:", "finite", "nan"]),
    ("skew-text", lambda: auv.skew("xyz"),
     DimensionError, ValueError, ["a:", "numeric array", "str"]),
    ("state-derivative-none", lambda: auv.state_derivative(None, U0),
     DimensionError, ValueError, ["x:"]),
    ("state-derivative-ragged", lambda: auv.state_derivative([[1.0], [1.0, 2.0]], U0),
     DimensionError, ValueError, ["x:", "numeric array"]),
    ("state-derivative-u-text", lambda: auv.state_derivative(X0, ["a"] * 5),
     DimensionError, ValueError, ["u:", "numeric array"]),
    ("state-vector-name", lambda: auv.state_vector(speed=1.0),
     ConfigurationError, ValueError, ["state_vector", "'speed'", "'theta'"]),
    ("input-vector-nan", lambda: auv.input_vector(n=NAN),
     NonFiniteError, ValueError, ["input_vector(n=...)", "finite"]),
    ("input-index-none", lambda: auv.input_index(None),
     ConfigurationError, ValueError, ["input name", "'delta_s'", "None"]),
    ("as-dict-length", lambda: auv.as_dict([1.0, 2.0, 3.0]),
     DimensionError, ValueError, ["vec:", "(12,)", "(5,)", "(3,)"]),
    ("paper-order-length", lambda: auv.to_paper_order(np.zeros(3)),
     DimensionError, ValueError, ["x:", "(12,)", "(3,)"]),
    ("vehicle-rho-inf", lambda: auv.NPSAUV(rho=INF),
     NonFiniteError, ValueError, ["rho:", "finite", "inf"]),
    ("vehicle-weight-negative", lambda: auv.NPSAUV(W=-1.0),
     ConfigurationError, ValueError, ["W:", "> 0", "-1.0"]),
    ("vehicle-variant-number", lambda: auv.NPSAUV(variant=3),
     ConfigurationError, ValueError, ["variant:", "'corrected'", "3"]),
    # --- degrees where radians are expected (states, inputs) ----------------------------------
    ("state-derivative-pitch-degrees", lambda: auv.state_derivative(state(theta=90.0), U0),
     UnitError, ValueError, ["x['theta']", "radians", "got 90", "np.deg2rad"]),
    ("state-derivative-pitch-10-degrees", lambda: auv.state_derivative(state(theta=10.0), U0),
     UnitError, ValueError, ["x['theta']", "did you pass degrees"]),
    ("state-derivative-plane-degrees", lambda: auv.state_derivative(X0, inputs(delta_s=30.0)),
     UnitError, ValueError, ["u['delta_s']", "radians", "got 30"]),
    ("state-derivative-rudder-degrees", lambda: auv.state_derivative(X0, inputs(delta_r=-45.0)),
     UnitError, ValueError, ["u['delta_r']", "got -45"]),
    ("state-derivative-bow-plane-degrees",
     lambda: auv.state_derivative(X0, inputs(delta_bp=90.0)),
     UnitError, ValueError, ["u['delta_bp']", "got 90"]),
    ("linearize-pitch-degrees", lambda: auv.linearize(VEH, state(theta=90.0), U0),
     UnitError, ValueError, ["x0['theta']", "did you pass degrees"]),
    ("linearize-plane-degrees", lambda: auv.linearize(VEH, X0, inputs(delta_s=20.0)),
     UnitError, ValueError, ["u0['delta_s']", "got 20"]),
    ("current-pitch-degrees",
     lambda: auv.state_derivative_in_current(state(theta=30.0), U0, [0.0, 0.0, 0.0]),
     UnitError, ValueError, ["x['theta']", "did you pass degrees"]),
    ("current-plane-degrees",
     lambda: auv.state_derivative_in_current(X0, inputs(delta_s=-30.0), [0.0, 0.0, 0.0]),
     UnitError, ValueError, ["u['delta_s']", "got -30"]),
    ("open-loop-pitch-degrees", lambda: open_loop(x0=state(theta=90.0)),
     UnitError, ValueError, ["x0['theta']", "did you pass degrees"]),
    ("open-loop-plane-degrees",
     lambda: open_loop(u=np.column_stack([U0, inputs(delta_s=30.0)])),
     UnitError, ValueError, ["u[:, 1]['delta_s']", "got 30"]),
    ("closed-loop-pitch-degrees", lambda: closed(x0=state(theta=-20.0)),
     UnitError, ValueError, ["x0['theta']", "got -20"]),
    ("closed-loop-u0-degrees", lambda: closed(u0=inputs(delta_s=10.0)),
     UnitError, ValueError, ["u0['delta_s']", "got 10"]),
    ("controller-answers-degrees",
     lambda: closed(Ctrl(answer=lambda x, u: inputs(delta_s=30.0))),
     UnitError, ValueError, ["controller.step", "'delta_s'", "got 30"]),
    # --- overflow: a huge input is named, never a NaN result ----------------------------------
    ("state-derivative-huge-n", lambda: auv.state_derivative(X0, inputs(n=1e300)),
     NonFiniteError, ValueError, ["state_derivative", "not finite", "u['n'] = 1e+300"]),
    ("state-derivative-huge-speed", lambda: auv.state_derivative(state(u=1e300), U0),
     NonFiniteError, ValueError, ["state_derivative", "x['u'] = 1e+300"]),
    ("current-derivative-huge-n",
     lambda: auv.state_derivative_in_current(X0, inputs(n=1e300), [0.0, 0.0, 0.0]),
     NonFiniteError, ValueError, ["state_derivative_in_current", "u['n'] = 1e+300"]),
    ("trim-huge-speed", lambda: auv.trim(speed=1e160),
     ConfigurationError, ValueError, ["speed:", "<= 50 m/s", "1e+160"]),
    ("trim-nan-speed", lambda: auv.trim(speed=NAN),
     NonFiniteError, ValueError, ["speed:", "finite", "nan"]),
    ("trim-text-speed", lambda: auv.trim(speed="1.0"),
     ConfigurationError, ValueError, ["speed:", "real number", "'1.0'"]),
    ("trim-nan-depth", lambda: auv.trim(depth=NAN),
     NonFiniteError, ValueError, ["depth:", "finite"]),
    ("trim-vehicle-string", lambda: auv.trim("npsauv"),
     ConfigurationError, ValueError, ["vehicle:", "NPSAUV()", "str"]),
    ("nlsys-vehicle-string", lambda: auv.auv_nlsys("mss"),
     ConfigurationError, ValueError, ["vehicle:", "NPSAUV()", "str"]),
    ("discretize-huge-dt", lambda: auv.discretize(F2, G2, 1e300),
     NonFiniteError, ValueError, ["discretize", "dt = 1e+300"]),
    ("discretize-huge-A", lambda: auv.discretize(F2 * 1e300, G2, 0.25),
     NonFiniteError, ValueError, ["discretize", "largest |A| entry 1e+300"]),
    ("discretize-huge-A-list", lambda: auv.discretize([[1e300, 0.0], [0.0, 1.0]], G2, 0.25),
     NonFiniteError, ValueError, ["discretize", "|A|"]),
    ("discretize-dt-nan", lambda: auv.discretize(F2, G2, NAN),
     NonFiniteError, ValueError, ["dt:", "finite", "nan"]),
    ("discretize-dt-text", lambda: auv.discretize(F2, G2, "0.25"),
     ConfigurationError, ValueError, ["dt:", "real number", "'0.25'"]),
    ("discretize-dt-none", lambda: auv.discretize(F2, G2),
     ConfigurationError, ValueError, ["dt:", "> 0", "None"]),
    ("discretize-B-rows", lambda: auv.discretize(F2, np.ones((3, 1)), 0.25),
     DimensionError, ValueError, ["B:", "(2, ?)", "(3, 1)"]),
    ("discretize-drift-length", lambda: auv.discretize(F2, G2, 0.25, drift=np.zeros(3)),
     DimensionError, ValueError, ["drift:", "(2,)"]),
    ("euler-discretize-dt", lambda: auv.euler_discretize(F2, G2, -1.0),
     ConfigurationError, ValueError, ["dt:", "> 0", "-1.0"]),
    ("prediction-huge-F", lambda: auv.state_prediction(F2 * 1e300, G2, 5),
     NonFiniteError, ValueError, ["state_prediction", "largest |F| entry 1e+300"]),
    ("prediction-F-powers-overflow", lambda: auv.state_prediction(F2 * 1e30, G2, 20),
     NonFiniteError, ValueError, ["state_prediction", "Np = 20"]),
    ("prediction-huge-Np", lambda: auv.state_prediction(F2, G2, 10**8),
     ConfigurationError, ValueError, ["Np:", "refusing 100000000", "of memory"]),
    ("prediction-Np-text", lambda: auv.state_prediction(F2, G2, "10"),
     ConfigurationError, ValueError, ["Np:", "an integer", "'10'"]),
    ("prediction-Nc-zero", lambda: auv.state_prediction(F2, G2, 5, 0),
     ConfigurationError, ValueError, ["Nc:", ">= 1", "0"]),
    ("prediction-F-not-square", lambda: auv.state_prediction(np.ones((2, 3)), G2, 5),
     DimensionError, ValueError, ["F:", "square", "(2, 3)"]),
    ("prediction-h-length", lambda: auv.state_prediction(F2, G2, 5, h=np.zeros(3)),
     DimensionError, ValueError, ["h:", "(2,)", "(3,)"]),
    ("prediction-matrices-huge-Np",
     lambda: auv.prediction_matrices(*auv.augment_delta_u(F2, G2, np.eye(2)), Np=10**8),
     ConfigurationError, ValueError, ["Np:", "refusing", "of memory"]),
    ("prediction-matrices-overflow",
     lambda: auv.prediction_matrices(*auv.augment_delta_u(F2 * 1e200, G2, np.eye(2)), Np=4),
     NonFiniteError, ValueError, ["prediction_matrices", "A_e"]),
    ("augment-shapes", lambda: auv.augment_delta_u(F2, np.ones((3, 1)), np.eye(2)),
     DimensionError, ValueError, ["B:", "(2, ?)", "(3, 1)"]),
    ("unconstrained-weight-negative",
     lambda: auv.unconstrained_delta_u(F2, np.ones((2, 2)), np.zeros(2), np.zeros(2), r_w=-1.0),
     ConfigurationError, ValueError, ["r_w:", "non-negative", "-1.0"]),
    ("linearize-method", lambda: auv.linearize(VEH, X0, U0, method="secant"),
     ConfigurationError, ValueError, ["method:", "'central'", "'secant'"]),
    ("linearize-output-name", lambda: auv.linearize(VEH, X0, U0, outputs=["depth"]),
     ConfigurationError, ValueError, ["outputs:", "'depth'", "'z'"]),
    ("linearize-vehicle-string", lambda: auv.linearize("mss", X0, U0),
     ConfigurationError, ValueError, ["vehicle_or_sys:", "str"]),
    # --- simulation -----------------------------------------------------------------------------
    ("rk4-substeps-negative", lambda: auv.rk4_step(X0, U0, 0.25, VEH, substeps=-1),
     ConfigurationError, ValueError, ["substeps:", ">= 1", "-1"]),
    ("rk4-substeps-zero", lambda: auv.rk4_step(X0, U0, 0.25, VEH, substeps=0),
     ConfigurationError, ValueError, ["substeps:", ">= 1", "0"]),
    ("rk4-substeps-float", lambda: auv.rk4_step(X0, U0, 0.25, VEH, substeps=2.5),
     ConfigurationError, ValueError, ["substeps:", "an integer", "2.5"]),
    ("rk4-substeps-huge", lambda: auv.rk4_step(X0, U0, 0.25, VEH, substeps=10**9),
     ConfigurationError, ValueError, ["substeps:", "<= 10000", "1000000000"]),
    ("rk4-dt-nan", lambda: auv.rk4_step(X0, U0, NAN, VEH),
     NonFiniteError, ValueError, ["dt:", "finite", "nan"]),
    ("rk4-dt-huge", lambda: auv.rk4_step(X0, U0, 1e300, VEH),
     ConfigurationError, ValueError, ["dt:", "<= 60 s", "1e+300"]),
    ("rk4-x-shape", lambda: auv.rk4_step(X0[:6], U0, 0.25, VEH),
     DimensionError, ValueError, ["x:", "(12,)", "(6,)"]),
    ("rk4-vehicle-string", lambda: auv.rk4_step(X0, U0, 0.25, "mss"),
     ConfigurationError, ValueError, ["vehicle:", "NPSAUV()", "str"]),
    ("open-loop-vehicle-string", lambda: open_loop(vehicle="mss"),
     ConfigurationError, ValueError, ["vehicle:", "NPSAUV()", "str"]),
    ("open-loop-vehicle-none", lambda: open_loop(vehicle=None, plant=None, current=None, x0=X0[:3]),
     DimensionError, ValueError, ["x0:", "(12,)", "(3,)"]),
    ("open-loop-substeps-negative", lambda: open_loop(substeps=-1),
     ConfigurationError, ValueError, ["substeps:", ">= 1", "-1"]),
    ("open-loop-dt-huge", lambda: open_loop(dt=1e300),
     ConfigurationError, ValueError, ["dt:", "<= 60 s", "1e+300"]),
    ("open-loop-dt-nan", lambda: open_loop(dt=NAN),
     NonFiniteError, ValueError, ["dt:", "finite"]),
    ("open-loop-singular-start", lambda: open_loop(x0=state(theta=math.pi / 2)),
     SingularityError, ValueError, ["x0['theta']", "pi/2", "90 deg"]),
    ("open-loop-into-singularity", lambda: open_loop(x0=state(theta=math.radians(85.0), q=1.0)),
     SingularityError, ValueError, ["simulate:", "pitch reached ±90°", "theta ="]),
    ("open-loop-plant-and-current",
     lambda: open_loop(plant=auv.current_plant([0.1, 0, 0]), current=[0.1, 0, 0]),
     ConfigurationError, ValueError, ["plant, current:", "at most one"]),
    ("open-loop-plant-not-callable", lambda: open_loop(plant="npsauv"),
     ConfigurationError, ValueError, ["plant:", "callable", "str"]),
    ("open-loop-plant-shape", lambda: open_loop(plant=lambda t, x, u: np.zeros(3)),
     DimensionError, ValueError, ["plant:", "(12,)", "(3,)"]),
    ("closed-loop-singular-start", lambda: closed(x0=state(theta=-math.pi / 2)),
     SingularityError, ValueError, ["x0['theta']", "pi/2"]),
    ("hold-into-singularity",
     lambda: closed(x0=state(theta=math.radians(85.0), q=1.0), t_final=5.0),
     SingularityError, ValueError, ["simulate:", "pitch reached ±90°"]),
    ("closed-loop-t_final-huge", lambda: closed(t_final=1e9),
     ConfigurationError, ValueError, ["t_final:", "refusing", "of memory", "of computing"]),
    ("closed-loop-t_final-nan", lambda: closed(t_final=NAN),
     NonFiniteError, ValueError, ["t_final:", "finite", "nan"]),
    ("closed-loop-t_final-text", lambda: closed(t_final="10"),
     ConfigurationError, ValueError, ["t_final:", "real number", "'10'"]),
    ("closed-loop-substeps-huge", lambda: closed(substeps=10**6),
     ConfigurationError, ValueError, ["substeps:", "<= 10000"]),
    ("closed-loop-stop-flag", lambda: closed(stop_on_nonfinite="no"),
     ConfigurationError, ValueError, ["stop_on_nonfinite:", "True or False", "'no'"]),
    ("controller-dt-zero", lambda: closed(Ctrl(dt=0.0)),
     ConfigurationError, ValueError, ["controller.dt:", "> 0", "0.0"]),
    ("controller-dt-huge", lambda: closed(Ctrl(dt=1e6)),
     ConfigurationError, ValueError, ["controller.dt:", "<= 60 s"]),
    ("controller-vehicle-string", lambda: closed(Ctrl(vehicle="mss")),
     ConfigurationError, ValueError, ["controller.vehicle:", "NPSAUV()", "str"]),
    ("controller-answers-short", lambda: closed(Ctrl(answer=lambda x, u: u[:4])),
     DimensionError, ValueError, ["controller.step", "(5,)", "(4,)", "'delta_r'"]),
    ("controller-answers-2d", lambda: closed(Ctrl(answer=lambda x, u: u[:, None])),
     DimensionError, ValueError, ["controller.step", "(5,)", "(5, 1)"]),
    ("controller-answers-nan", lambda: closed(Ctrl(answer=lambda x, u: inputs(n=NAN))),
     NonFiniteError, ValueError, ["controller.step", "at t = 0 s", "'n'"]),
    ("controller-answers-none", lambda: closed(Ctrl(answer=lambda x, u: None)),
     DimensionError, ValueError, ["controller.step", "(5,)"]),
    ("controller-answers-complex", lambda: closed(Ctrl(answer=lambda x, u: u + 0j)),
     DimensionError, ValueError, ["controller.step", "complex"]),
    ("controller-answers-text", lambda: closed(Ctrl(answer=lambda x, u: "full ahead")),
     DimensionError, ValueError, ["controller.step", "numeric array", "str"]),
    ("closed-loop-plant-overflow",
     lambda: closed(Ctrl(answer=lambda x, u: inputs(n=1e200))),
     NonFiniteError, ValueError, ["simulate:", "non-finite at t = 0.25 s"]),
    # --- ocean current --------------------------------------------------------------------------
    ("current-huge", lambda: auv.current_plant([1e300, 0.0, 0.0]),
     ConfigurationError, ValueError, ["current:", "at most 10 m/s", "1e+300", "north"]),
    ("current-in-cm-per-s", lambda: auv.current_plant([0.0, 25.0, 0.0]),
     ConfigurationError, ValueError, ["current:", "at most 10 m/s", "east"]),
    ("current-shape", lambda: auv.current_plant([0.1, 0.2]),
     DimensionError, ValueError, ["current:", "(3,)", "(2,)"]),
    ("current-nan", lambda: auv.current_plant([0.0, NAN, 0.0]),
     NonFiniteError, ValueError, ["current:", "finite", "'east'"]),
    ("current-function-shape", lambda: auv.current_plant(lambda t: [0.1, 0.2]),
     DimensionError, ValueError, ["current(0):", "(3,)", "(2,)"]),
    ("current-function-huge", lambda: auv.current_plant(lambda t: [0.0, 0.0, 50.0]),
     ConfigurationError, ValueError, ["current(0):", "at most 10 m/s", "down"]),
    ("current-vehicle-string", lambda: auv.current_plant([0.1, 0.0, 0.0], "mss"),
     ConfigurationError, ValueError, ["vehicle:", "str"]),
    ("current-rate-nan",
     lambda: auv.state_derivative_in_current(X0, U0, [0.0, 0.0, 0.0], current_rate=[NAN, 0, 0]),
     NonFiniteError, ValueError, ["current_rate:", "finite", "'north'"]),
    ("open-loop-current-huge", lambda: open_loop(current=[0.0, 0.0, 1e3]),
     ConfigurationError, ValueError, ["current:", "at most 10 m/s"]),
    ("closed-loop-current-shape", lambda: closed(current=[0.1]),
     DimensionError, ValueError, ["current:", "(3,)", "(1,)"]),
    # --- PaperScenario: every field at construction, named as written -------------------------
    ("scenario-horizons-int", lambda: scenario(horizons=5),
     ConfigurationError, ValueError, ["horizons:", "a tuple", "got int 5", "horizons=(5,)"]),
    ("scenario-horizons-text", lambda: scenario(horizons="5 10"),
     ConfigurationError, ValueError, ["horizons:", "a tuple", "str"]),
    ("scenario-horizons-empty", lambda: scenario(horizons=()),
     ConfigurationError, ValueError, ["horizons:", "at least one", "none"]),
    ("scenario-horizons-float", lambda: scenario(horizons=(5.5,)),
     ConfigurationError, ValueError, ["horizons:", "an integer", "5.5"]),
    ("scenario-horizons-repeated", lambda: scenario(horizons=(10, 10)),
     ConfigurationError, ValueError, ["horizons:", "distinct", "(10, 10)"]),
    ("scenario-horizons-huge", lambda: scenario(horizons=(100000,)),
     ConfigurationError, ValueError, ["horizons:", "refusing 100000", "TB of memory", "days"]),
    ("scenario-dt-nan", lambda: scenario(dt=NAN),
     NonFiniteError, ValueError, ["dt:", "finite", "nan"]),
    ("scenario-dt-zero", lambda: scenario(dt=0.0),
     ConfigurationError, ValueError, ["dt:", "> 0", "0.0"]),
    ("scenario-dt-huge", lambda: scenario(dt=1e3),
     ConfigurationError, ValueError, ["dt:", "<= 60 s", "1000"]),
    ("scenario-t_final-nan", lambda: scenario(t_final=NAN),
     NonFiniteError, ValueError, ["t_final:", "finite"]),
    ("scenario-t_final-huge", lambda: scenario(t_final=1e9),
     ConfigurationError, ValueError, ["t_final:", "refusing", "TB of memory"]),
    ("scenario-t_final-below-sample", lambda: scenario(t_final=0.1),
     ConfigurationError, ValueError, ["t_final:", "at least one sample period", "0.1"]),
    ("scenario-plane-limit-400", lambda: scenario(plane_limit_deg=400.0),
     ConfigurationError, ValueError, ["plane_limit_deg:", "<= 90 deg", "400 deg"]),
    ("scenario-plane-limit-negative", lambda: scenario(plane_limit_deg=-30.0),
     ConfigurationError, ValueError, ["plane_limit_deg:", "> 0", "-30"]),
    ("scenario-pitch-limit-nan", lambda: scenario(pitch_limit_deg=NAN),
     NonFiniteError, ValueError, ["pitch_limit_deg:", "finite"]),
    ("scenario-plane-rate-zero", lambda: scenario(plane_rate_deg_per_s=0.0),
     ConfigurationError, ValueError, ["plane_rate_deg_per_s:", "> 0"]),
    ("scenario-theta-initial-90", lambda: scenario(theta_initial_deg=90.0),
     ConfigurationError, ValueError, ["theta_initial_deg:", "[-89, 89] deg", "90"]),
    ("scenario-n-max-inf", lambda: scenario(n_max_rpm=INF),
     NonFiniteError, ValueError, ["n_max_rpm:", "finite", "inf"]),
    ("scenario-n-min-above-max", lambda: scenario(n_min_rpm=2000.0),
     ConfigurationError, ValueError, ["n_min_rpm, n_max_rpm:", "n_min_rpm < n_max_rpm", "2000"]),
    ("scenario-n-rate-text", lambda: scenario(n_rate_rpm_per_s="40"),
     ConfigurationError, ValueError, ["n_rate_rpm_per_s:", "real number", "'40'"]),
    ("scenario-q-weights-five", lambda: scenario(q_weights=(1.0,) * 5),
     ConfigurationError, ValueError, ["q_weights:", "6 weights", "got 5"]),
    ("scenario-q-weights-nan", lambda: scenario(q_weights=(400.0, NAN, 10.0, 1.0, 400.0, 500.0)),
     NonFiniteError, ValueError, ["q_weights[1]:", "finite", "nan"]),
    ("scenario-q-weights-text", lambda: scenario(q_weights="abc"),
     ConfigurationError, ValueError, ["q_weights:", "a tuple", "str"]),
    ("scenario-q-weights-negative", lambda: scenario(q_weights=(-1.0,) * 6),
     ConfigurationError, ValueError, ["q_weights[0]:", ">= 0", "-1.0"]),
    ("scenario-theta-weight-negative", lambda: scenario(theta_weight=-400.0),
     ConfigurationError, ValueError, ["theta_weight:", ">= 0", "-400"]),
    ("scenario-r-plane-zero", lambda: scenario(r_plane_per_deg2=0.0),
     ConfigurationError, ValueError, ["r_plane_per_deg2:", "> 0"]),
    ("scenario-r-n-none", lambda: scenario(r_n_per_rpm2=None),
     ConfigurationError, ValueError, ["r_n_per_rpm2:", "real number", "None"]),
    ("scenario-speed-ref-huge", lambda: scenario(speed_ref=1e160),
     ConfigurationError, ValueError, ["speed_ref:", "<= 50 m/s"]),
    ("scenario-u-initial-zero", lambda: scenario(u_initial=0.0),
     ConfigurationError, ValueError, ["u_initial:", "> 0"]),
    ("scenario-depth-ref-nan", lambda: scenario(depth_ref=NAN),
     NonFiniteError, ValueError, ["depth_ref:", "finite"]),
    ("scenario-depth-max-complex", lambda: scenario(depth_max=11 + 0j),
     ConfigurationError, ValueError, ["depth_max:", "real number"]),
    ("scenario-soft-text", lambda: scenario(soft_state_bounds="no"),
     ConfigurationError, ValueError, ["soft_state_bounds:", "True or False", "'no'"]),
    ("scenario-penalty-zero", lambda: scenario(penalty=0.0),
     ConfigurationError, ValueError, ["penalty:", "> 0"]),
    ("scenario-terminal", lambda: scenario(terminal="P"),
     ConfigurationError, ValueError, ["terminal:", "'dare'", "'P'"]),
    ("scenario-substeps-zero", lambda: scenario(substeps=0),
     ConfigurationError, ValueError, ["substeps:", ">= 1", "0"]),
    ("scenario-solver-number", lambda: scenario(solver=3),
     ConfigurationError, ValueError, ["solver:", "'proxsuite'", "3"]),
    ("scenario-settle-band-zero", lambda: scenario(settle_band=0.0),
     ConfigurationError, ValueError, ["settle_band:", "(0, 1]"]),
    ("scenario-settle-band-two", lambda: scenario(settle_band=2.0),
     ConfigurationError, ValueError, ["settle_band:", "[0, 1]", "2"]),
    ("scenario-inputs-text", lambda: scenario(inputs="n"),
     ConfigurationError, ValueError, ["inputs:", "a tuple", "str"]),
    ("scenario-inputs-repeated", lambda: scenario(inputs=("n", "n")),
     ConfigurationError, ValueError, ["inputs:", "distinct"]),
    ("scenario-inputs-name", lambda: scenario(inputs=("thrust",)),
     ConfigurationError, ValueError, ["inputs:", "'thrust'", "'delta_s'"]),
    ("scenario-inputs-empty", lambda: scenario(inputs=()),
     ConfigurationError, ValueError, ["inputs:", "at least one"]),
    ("scenario-variant", lambda: scenario(vehicle_variant="matlab"),
     ConfigurationError, ValueError, ["vehicle_variant:", "'corrected'", "'matlab'"]),
    ("scenario-q-reading", lambda: scenario(q_reading="all"),
     ConfigurationError, ValueError, ["q_reading:", "'rates+pitch'", "'all'"]),
    ("scenario-extra-list", lambda: scenario(extra=[]),
     ConfigurationError, ValueError, ["extra:", "a dict", "list"]),
    ("paper-run-jobs-text", lambda: auv.paper.run(horizons=(5,), t_final=0.5, jobs="2"),
     ConfigurationError, ValueError, ["jobs:", "an integer", "'2'"]),
    ("paper-run-t_final-override", lambda: auv.paper.run(t_final=-1.0),
     ConfigurationError, ValueError, ["t_final:", "> 0", "-1.0"]),
    ("paper-run-horizons-override", lambda: auv.paper.run(horizons=(0,)),
     ConfigurationError, ValueError, ["horizons:", ">= 1", "0"]),
    # --- where the results go -------------------------------------------------------------------
    ("write-out-empty", lambda: auv.paper.write_outputs(None, ""),
     ConfigurationError, ValueError, ["out_dir:", "expected a folder path", "''"]),
    ("write-out-none", lambda: auv.paper.write_outputs(None, None),
     ConfigurationError, ValueError, ["out_dir:", "expected a folder path", "None"]),
    ("write-out-file", lambda: auv.paper.write_outputs(None, a_file()),
     ConfigurationError, ValueError, ["out_dir:", "a_file.txt", "is a file"]),
    ("write-out-under-file", lambda: auv.paper.write_outputs(None, a_file() / "res"),
     ConfigurationError, ValueError, ["out_dir:", "lies under the file"]),
    ("write-out-unwritable", lambda: auv.paper.write_outputs(None, "/proc/1/auvlab"),
     ConfigurationError, ValueError, ["out_dir:", "cannot write the results"]),
    ("write-out-foreign-folder", lambda: auv.paper.write_outputs(None, a_file().parent),
     ConfigurationError, ValueError, ["out_dir:", "holding other files", "'a_file.txt'"]),

    # --- MPC arguments, named as the user wrote them -------------------------------------------
    ("mpc-rate-bounds-degrees", lambda: mpc(rate_bounds_per_s={"delta_s": 4.0}),
     UnitError, ValueError, ["rate_bounds_per_s['delta_s']", "radians per second", "got 4",
                             "np.deg2rad(4)"]),
    ("mpc-rate-bounds-degrees-pair", lambda: mpc(rate_bounds_per_s={"delta_s": (-4.0, 4.0)}),
     UnitError, ValueError, ["rate_bounds_per_s['delta_s']", "did you pass degrees"]),
    ("mpc-rate-pair-reversed", lambda: mpc(rate_bounds_per_s={"delta_s": (0.01, -0.01)}),
     InfeasibleError, ValueError, ["rate_bounds_per_s['delta_s']", "per second",
                                   "lo <= 0 <= hi"]),
    ("mpc-rate-pair-positive-lo", lambda: mpc(rate_bounds_per_s={"n": (5.0, 40.0)}),
     InfeasibleError, ValueError, ["rate_bounds_per_s['n']", "per second", "(5.0, 40.0)"]),
    ("mpc-rate-none", lambda: mpc(rate_bounds_per_s={"n": None}),
     ConfigurationError, ValueError, ["rate_bounds_per_s['n']", "magnitude", "None"]),
    ("mpc-rate-text", lambda: mpc(rate_bounds_per_s={"n": "40"}),
     ConfigurationError, ValueError, ["rate_bounds_per_s['n']", "'40'"]),
    ("mpc-input-bounds-reversed-plane", lambda: mpc(input_bounds={"delta_s": (0.5, -0.5)}),
     InfeasibleError, ValueError, ["input_bounds['delta_s']", "lo <= hi", "(0.5, -0.5)"]),
    ("mpc-input-bounds-text", lambda: mpc(input_bounds={"n": "0-1800"}),
     ConfigurationError, ValueError, ["input_bounds['n']", "pair", "'0-1800'"]),
    ("mpc-input-bounds-list", lambda: mpc(input_bounds=[(0.0, 1800.0)]),
     ConfigurationError, ValueError, ["input_bounds:", "a dict", "[(0.0, 1800.0)]"]),
    ("mpc-input-bound-complex", lambda: mpc(input_bounds={"n": (0.0, 1800j)}),
     ConfigurationError, ValueError, ["input_bounds['n']", "numbers or None"]),
    ("mpc-plane-bound-2rad", lambda: mpc(input_bounds={"delta_s": (-2.0, 2.0)}),
     UnitError, ValueError, ["input_bounds['delta_s']", "<= 1.571", "got -2"]),
    ("mpc-pitch-bound-2rad", lambda: mpc(state_bounds={"theta": (None, 2.0)}),
     UnitError, ValueError, ["state_bounds['theta']", "<= 1.571", "got 2"]),
    ("mpc-state-bounds-scalar", lambda: mpc(state_bounds={"z": 11.0}),
     ConfigurationError, ValueError, ["state_bounds['z']", "(lo, hi) pair", "11.0"]),
    ("mpc-R-length-3", lambda: mpc(R=[1.0, 2.0, 3.0]),
     DimensionError, ValueError, ["R:", "2 weights", "['n', 'delta_s']", "(3,)"]),
    ("mpc-R-matrix-3x3", lambda: mpc(R=np.eye(3)),
     DimensionError, ValueError, ["R:", "(2, 2) matrix", "(3, 3)"]),
    ("mpc-Q-text", lambda: mpc(Q="abc"),
     DimensionError, ValueError, ["Q:", "numeric array", "str"]),
    ("mpc-Q-none", lambda: mpc(Q=None),
     ConfigurationError, ValueError, ["Q:", "expected weights", "None"]),
    ("mpc-R-none", lambda: mpc(R=None),
     ConfigurationError, ValueError, ["R:", "expected weights", "None"]),
    ("mpc-R-weight-text", lambda: mpc(R={"n": "abc"}),
     ConfigurationError, ValueError, ["R['n']", "real weight", "'abc'"]),
    ("mpc-R-weight-complex", lambda: mpc(R={"n": 1j}),
     ConfigurationError, ValueError, ["R['n']", "real weight", "1j"]),
    ("mpc-R-complex-vector", lambda: mpc(R=[1j, 1.0]),
     DimensionError, ValueError, ["R:", "complex"]),
    ("mpc-Q-weight-none", lambda: mpc(Q={"u": None}),
     ConfigurationError, ValueError, ["Q['u']", "real weight", "None"]),
    ("mpc-Q-weight-inf", lambda: mpc(Q={"u": INF}),
     NonFiniteError, ValueError, ["Q['u']", "finite", "inf"]),
    ("mpc-inputs-none", lambda: mpc(inputs=None),
     ConfigurationError, ValueError, ["inputs:", "sequence of input names", "None"]),
    ("mpc-inputs-int", lambda: mpc(inputs=3),
     ConfigurationError, ValueError, ["inputs:", "sequence of input names", "3"]),
    ("mpc-inputs-repeated", lambda: mpc(inputs=("n", "n"), R=[1.0, 1.0]),
     ConfigurationError, ValueError, ["inputs:", "distinct"]),
    ("mpc-soft-text", lambda: mpc(soft="no"),
     ConfigurationError, ValueError, ["soft:", "True or False", "'no'"]),
    ("mpc-Np-huge", lambda: mpc(Np=5000),
     ConfigurationError, ValueError, ["Np:", "refusing 5000", "of memory"]),
    ("mpc-dt-huge", lambda: mpc(dt=1e300),
     ConfigurationError, ValueError, ["dt:", "<= 60 s", "1e+300"]),
    ("mpc-dt-nan", lambda: mpc(dt=NAN),
     NonFiniteError, ValueError, ["dt:", "finite"]),
    ("mpc-penalty-nan", lambda: mpc(penalty=NAN),
     NonFiniteError, ValueError, ["penalty:", "finite"]),
    ("mpc-P-shape", lambda: mpc(P=np.eye(3)),
     DimensionError, ValueError, ["P:", "(12, 12)", "(3, 3)"]),
    ("mpc-vehicle-string", lambda: mpc(vehicle="mss"),
     ConfigurationError, ValueError, ["vehicle:", "NPSAUV()", "str"]),
    ("mpc-slack-scale-text", lambda: mpc(slack_scale={"theta": "a"}),
     ConfigurationError, ValueError, ["slack_scale['theta']", "real weight", "'a'"]),
    ("mpc-x_ref-pitch-degrees", lambda: mpc(x_ref=state(theta=10.0)),
     UnitError, ValueError, ["x_ref['theta']", "did you pass degrees"]),
    ("mpc-set-reference-degrees", lambda: mpc().set_reference(state(theta=-30.0)),
     UnitError, ValueError, ["x_ref['theta']", "got -30"]),
    ("mpc-set-reference-nan", lambda: mpc().set_reference(state(u=NAN)),
     NonFiniteError, ValueError, ["x_ref:", "'u'"]),
    ("mpc-step-pitch-degrees", lambda: mpc().step(state(theta=90.0), U0),
     UnitError, ValueError, ["x['theta']", "did you pass degrees"]),
    ("mpc-step-plane-degrees", lambda: mpc().step(X0, inputs(delta_s=30.0)),
     UnitError, ValueError, ["u_prev['delta_s']", "got 30"]),
    ("mpc-step-complex", lambda: mpc().step(X0 + 0j, U0),
     DimensionError, ValueError, ["x:", "complex"]),
    ("mpc-step-singular", lambda: mpc().step(state(theta=math.pi / 2), U0),
     SingularityError, ValueError, ["theta:", "pi/2"]),
    ("linear-Q-dict", lambda: auv.LinearMPC([[0.9]], [[0.1]], Np=5, Q={"u": 1.0}, R=[0.01],
                                            x_ref=[1.0]),
     ConfigurationError, ValueError, ["Q:", "a dict", "MPCController"]),
    ("linear-state-index-name",
     lambda: auv.LinearMPC([[0.9]], [[0.1]], Np=5, Q=[1.0], R=[0.01], x_ref=[1.0],
                           state_index=["z"], x_max=[1.0]),
     ConfigurationError, ValueError, ["state_index:", "integer indices", "'z'"]),
    ("linear-state-index-float",
     lambda: auv.LinearMPC([[0.9]], [[0.1]], Np=5, Q=[1.0], R=[0.01], x_ref=[1.0],
                           state_index=[0.5], x_max=[1.0]),
     ConfigurationError, ValueError, ["state_index:", "integer indices", "0.5"]),
    ("linear-state-index-text",
     lambda: auv.LinearMPC([[0.9]], [[0.1]], Np=5, Q=[1.0], R=[0.01], x_ref=[1.0],
                           state_index="z", x_max=[1.0]),
     ConfigurationError, ValueError, ["state_index:", "sequence", "'z'"]),
    ("linear-state-index-range",
     lambda: auv.LinearMPC([[0.9]], [[0.1]], Np=5, Q=[1.0], R=[0.01], x_ref=[1.0],
                           state_index=[3], x_max=[1.0]),
     ConfigurationError, ValueError, ["state_index:", "[0, 1)", "[3]"]),
    ("linear-tracked-range",
     lambda: auv.LinearMPC([[0.9]], [[0.1]], Np=5, Q=[1.0], R=[0.01], x_ref=[1.0], P="lqr",
                           tracked=[7]),
     ConfigurationError, ValueError, ["tracked:", "[0, 1)", "[7]"]),
    ("linear-tracked-float",
     lambda: auv.LinearMPC([[0.9]], [[0.1]], Np=5, Q=[1.0], R=[0.01], x_ref=[1.0], P="lqr",
                           tracked=[0.5]),
     ConfigurationError, ValueError, ["tracked:", "integer indices", "0.5"]),
    ("linear-tracked-bool",
     lambda: auv.LinearMPC([[0.9]], [[0.1]], Np=5, Q=[1.0], R=[0.01], x_ref=[1.0], P="lqr",
                           tracked=[True]),
     ConfigurationError, ValueError, ["tracked:", "integer indices", "True"]),
    ("linear-tracked-repeated",
     lambda: auv.LinearMPC(np.eye(2), np.ones((2, 1)), Np=5, Q=[1.0, 1.0], R=[0.01],
                           x_ref=[1.0, 0.0], P="lqr", tracked=[0, 0]),
     ConfigurationError, ValueError, ["tracked:", "distinct", "[0, 0]"]),
    ("qp-solver-shift-text", lambda: auv.QPSolver(shift_warm_start="on"),
     ConfigurationError, ValueError, ["shift_warm_start:", '"auto"', "'on'"]),
    ("linear-soft-text",
     lambda: auv.LinearMPC([[0.9]], [[0.1]], Np=5, Q=[1.0], R=[0.01], x_ref=[1.0], soft="yes"),
     ConfigurationError, ValueError, ["soft:", "True or False", "'yes'"]),
    ("linear-du-max-negative",
     lambda: auv.LinearMPC([[0.9]], [[0.1]], Np=5, Q=[1.0], R=[0.01], x_ref=[1.0],
                           du_max=[-0.1]),
     InfeasibleError, ValueError, ["du_max:", "per-step", "du_max[0] = -0.1"]),
    ("linear-u-reversed",
     lambda: auv.LinearMPC([[0.9]], [[0.1]], Np=5, Q=[1.0], R=[0.01], x_ref=[1.0],
                           u_min=[1.0], u_max=[0.0]),
     InfeasibleError, ValueError, ["u_min/u_max", "u_min[0] = 1 > u_max[0] = 0"]),
    ("linear-Np-huge",
     lambda: auv.LinearMPC([[0.9]], [[0.1]], Np=10**6, Q=[1.0], R=[0.01], x_ref=[1.0]),
     ConfigurationError, ValueError, ["Np:", "refusing 1000000", "of memory"]),
    ("linear-R-text",
     lambda: auv.LinearMPC([[0.9]], [[0.1]], Np=5, Q=[1.0], R="abc", x_ref=[1.0]),
     DimensionError, ValueError, ["R:", "numeric array", "str"]),
    ("qp-solver-unknown-option", lambda: auv.QPSolver(unknown_option=1),
     ConfigurationError, ValueError, ["unknown_option:", "not an option of QPSolver('proxsuite')"]),
    ("qp-solver-warm-start-text", lambda: auv.QPSolver(warm_start="no"),
     ConfigurationError, ValueError, ["warm_start:", "True or False", "'no'"]),
    ("qp-solver-gap-text", lambda: auv.QPSolver(check_duality_gap="off"),
     ConfigurationError, ValueError, ["check_duality_gap:", "True or False"]),
    ("qp-solver-polish", lambda: auv.QPSolver(polish="yes"),
     ConfigurationError, ValueError, ["polish:", "'yes'"]),
    ("qp-solver-fallback", lambda: auv.QPSolver(fallback="osqp"),
     ConfigurationError, ValueError, ["fallback:", "'daqp'", "'osqp'"]),
    ("qp-solver-eps-nan", lambda: auv.QPSolver(eps_abs=NAN),
     NonFiniteError, ValueError, ["eps_abs:", "finite"]),
    ("qp-solver-number", lambda: auv.QPSolver(3),
     ConfigurationError, ValueError, ["solver:", "a solver name", "3"]),
    ("qp-build-R-text",
     lambda: auv.build_condensed_qp([0.0], [[1.0]], [0.0], Q=[1.0], R="abc"),
     DimensionError, ValueError, ["R:", "numeric array"]),
    ("qp-build-Q-none",
     lambda: auv.build_condensed_qp([0.0], [[1.0]], [0.0], Q=None, R=[1.0]),
     ConfigurationError, ValueError, ["Q:", "None"]),
]  # fmt: skip


def test_catalogue_is_large_and_distinct():
    ids = [c[0] for c in CASES]
    assert len(ids) >= 150 and len(set(ids)) == len(ids)


@pytest.mark.timeout(30)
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


DEGREE_FIELDS = [
    ("plane_limit_deg", 400.0),
    ("pitch_limit_deg", 120.0),
    ("theta_initial_deg", -95.0),
    ("plane_rate_deg_per_s", NAN),
]


@pytest.mark.parametrize(("field", "value"), DEGREE_FIELDS, ids=[f for f, _ in DEGREE_FIELDS])
def test_fields_in_degrees_never_ask_whether_degrees_were_passed(field, value):
    """A ``_deg`` field out of range is named with its unit, not suspected of being in degrees."""
    with pytest.raises(AuvlabError) as info:
        PaperScenario(**{field: value})
    message = str(info.value)
    assert message.startswith(f"{field}:") and "did you pass degrees" not in message
    assert not isinstance(info.value, UnitError)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"rate_bounds_per_s": {"delta_s": 4.0}}, "rate_bounds_per_s['delta_s']"),
     ({"input_bounds": {"delta_s": (-30.0, 30.0)}}, "input_bounds['delta_s']"),
     ({"state_bounds": {"theta": (-30.0, 30.0)}}, "state_bounds['theta']")],
)  # fmt: skip
def test_the_paper_table_typed_in_degrees_is_caught_and_converted_in_the_message(kwargs, name):
    """Table 2 in degrees (30°, 4°/s) typed into radian arguments: the message gives the fix."""
    with pytest.raises(UnitError) as info:
        mpc(**kwargs)
    message = str(info.value)
    value = 4.0 if "rate" in name else 30.0
    assert message.startswith(name) and f"{math.radians(value):.4g}" in message
    assert "did you pass degrees? use np.deg2rad(" in message
