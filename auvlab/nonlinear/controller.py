"""Nonlinear MPC of the AUV: the paper's cost and limits on the full 12-state model, by IPOPT.

:class:`NonlinearMPC` solves, at every sample, the optimal-control problem that the linear
:class:`~auvlab.mpc.MPCController` approximates by a QP — the same cost (15), weights, horizons,
Δt and Table 2 limits — on the nonlinear model itself instead of its linearization at x_k::

    minimize   Σ_{i=1}^{Np−1} ‖x_i − X_M‖²_Q + ‖x_Np − X_M‖²_P + Σ_{j=0}^{Nc−1} ‖Δu_j‖²_R
               + ρ Σ_b s_b + ½ c Σ_b s_b²
    subject to x_0 = x_k,  x_{i+1} = Φ(x_i, u_i)            (RK4 over the ZOH interval Δt)
               u_j = u_{j−1} + Δu_j (u_{−1} = u_{k−1}),  u_i = u_{Nc−1} for i ≥ Nc
               u_min ≤ u_j ≤ u_max,  Δu_min ≤ Δu_j ≤ Δu_max                (hard)
               lo_b − σ_b s_b ≤ x_{i,b} ≤ hi_b + σ_b s_b,  s_b ≥ 0         (soft pitch, depth)

with the slack scale σ_b (the bound's magnitude), the penalty ρ and c = ``slack_quadratic`` of
the linear MPC's problem (:class:`~auvlab.mpc.problem.MPCProblem`): the objective value is the
one the linear MPC's QP reports for its plan (:attr:`~auvlab.mpc.StepInfo.cost`). The problem
is transcribed by direct multiple shooting (states x_1 … x_Np and inputs are the variables, the
dynamics equality constraints) into one CasADi NLP, built once in the constructor with the
parameters (x_k, u_{k−1}, X_M), and solved by IPOPT (``casadi.nlpsol``) with exact Hessians,
warm-started from the previous solution shifted by one sample.

Each step checks IPOPT's return status: "solved" (``Solve_Succeeded``) applies the first move;
"acceptable" (``Solved_To_Acceptable_Level``) too, recorded as such; anything else — and a first
move outside a hard limit by more than :data:`~auvlab.mpc.horizon.MOVE_TOL` of its rate limit —
**holds the previous input** (moved toward the input bounds at the maximum rate if it lies
outside them), with ``fallback="hold"`` and the status in :class:`NMPCStepInfo`; the next step
then starts again from a rollout instead of the failed solution.

Examples
--------
>>> from auvlab.nonlinear import NonlinearMPC
>>> from auvlab.paper import PaperScenario
>>> sc = PaperScenario()
>>> nmpc = NonlinearMPC.from_scenario(sc, Np=10)
>>> x0, u0 = sc.initial_condition()
>>> u, info = nmpc.step(x0, u0)
>>> info.status, bool(abs(u[4] - u0[4]) <= 10.0 + 1e-9)
('solved', True)
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike

from .._validation import as_vector, check_int, check_pitch, check_plane_angles
from ..conventions import INPUTS, N_INPUTS, N_STATES, STATES, StateIdx
from ..exceptions import ConfigurationError
from ..kinematics import THETA_SINGULARITY_MARGIN, euler_rate_matrix
from ..mpc import MPCController
from ..mpc.horizon import MOVE_TOL
from ..mpc.problem import PENALTY, SOFT_VEHICLE, MPCProblem
from ..vehicles.npsauv import NPSAUV
from .backend import casadi_module
from .model import casadi_dynamics, casadi_rk4, casadi_rk4_lifted

if TYPE_CHECKING:
    from ..paper import PaperScenario

__all__ = ["IPOPT_OPTIONS", "NMPCStepInfo", "NonlinearMPC", "closed_loop_cost"]

IPOPT_OPTIONS: dict[str, Any] = {
    "print_level": 0,
    "sb": "yes",
    "tol": 1e-8,
    "acceptable_tol": 1e-6,
    "acceptable_iter": 5,
    "constr_viol_tol": 1e-8,
    "max_iter": 200,
    "mu_strategy": "adaptive",
    "warm_start_init_point": "yes",
    "mu_init": 1e-4,
    "warm_start_bound_push": 1e-6,
    "warm_start_mult_bound_push": 1e-6,
}
"""IPOPT settings of :class:`NonlinearMPC` (``ipopt_options`` overrides entries).

``tol`` 1e-8 (IPOPT's scaled overall optimality error, default 1e-8) and ``constr_viol_tol``
1e-8 (the dynamics residual; default 1e-4 would let the predicted states drift from the model):
the first move is then accurate far below the rate limits' 1e-6 check. ``acceptable_tol`` 1e-6
over 5 iterations stops a solve that stalls just above ``tol`` (reported as "acceptable").
``mu_strategy="adaptive"`` (Nocedal, Wächter & Waltz 2009) needs fewer iterations from a
warm start than the monotone default on this problem. ``max_iter`` 200 bounds a step's time.
Warm start: the primal *and* dual solution of the previous step, shifted by one sample, with a
small initial barrier parameter (``mu_init`` 1e-4) and small pushes away from the bounds (1e-6)
so that IPOPT does not move the shifted point back into the interior: measured on the paper's
start at Np = 40, 5–6 iterations per step instead of 11–13 from the primal point alone.
"""

_STATUS = {"Solve_Succeeded": "solved", "Solved_To_Acceptable_Level": "acceptable"}


@dataclass(frozen=True)
class NMPCStepInfo:
    """What happened in one :meth:`NonlinearMPC.step`.

    Attributes
    ----------
    status : str
        "solved" (IPOPT ``Solve_Succeeded``), "acceptable" (``Solved_To_Acceptable_Level``),
        "move_violates_limits" (a first move outside a hard limit by more than 1e-6 of its rate
        limit), "invalid_answer" (non-finite solution), "error" (the solver raised, see
        ``error``), or IPOPT's own return status in lower case (e.g.
        "maximum_iterations_exceeded", "infeasible_problem_detected").
    success : bool
        True when the solver's first move was applied.
    fallback : str or None
        None, or "hold" (the previous input is held; toward the bounds if it lies outside).
    cost : float
        The NLP objective (the cost (15) plus the slack penalty); NaN on failure.
    iterations : int or None
        IPOPT iterations.
    max_violation : float
        Largest violation of the NLP's constraints by the returned point (dynamics residual in
        state units, limits in their units).
    slack : float
        Largest slack of the soft state bounds (fraction of the bound), NaN on failure.
    timings : dict of str to float
        Seconds in "solve" (the IPOPT call) and "total" (the whole step).
    predicted_states : (12, Np) ndarray
        x_1 … x_Np of the solution (NaN on failure).
    planned_inputs : (nu, Nc) ndarray
        The planned controlled inputs u_0 … u_{Nc−1} (NaN on failure).
    solver_status : str
        IPOPT's return status as it reported it (e.g. "Solve_Succeeded").
    slacks : tuple of float
        Slack of each soft output (empty without soft bounds).
    error : str or None
        ``"TypeName: message"`` when the solver raised.
    """

    status: str
    success: bool
    fallback: str | None
    cost: float
    iterations: int | None
    max_violation: float
    slack: float
    timings: dict[str, float]
    predicted_states: np.ndarray
    planned_inputs: np.ndarray
    solver_status: str
    slacks: tuple[float, ...] = ()
    error: str | None = None


class NonlinearMPC:
    """Nonlinear MPC with the cost and limits of :class:`~auvlab.mpc.MPCController`.

    Parameters
    ----------
    vehicle : NPSAUV, optional
        The prediction model (default ``NPSAUV()``); also the plant of
        :func:`auvlab.simulate_closed_loop`.
    inputs, Np, Nc, dt, Q, R, P, x_ref, input_bounds, rate_bounds_per_s, state_bounds, soft, \
penalty, slack_scale
        Exactly as :class:`~auvlab.mpc.MPCController` (validated by it); ``P`` must be "Q" or a
        matrix ("dare" and "lqr" are terminal weights of the linearization).
    substeps : int, default 1
        RK4 steps per sample Δt in the prediction (the simulated plant uses 5). One step of
        0.25 s differs from 50 by less than 1e-8 in any state over one sample on the paper's
        loop (propeller at 1500 RPM, stern plane 0.2 rad).
    current : (3,) array_like, optional
        A constant ocean current the prediction model knows (NED, m/s); default still water.
    ipopt_options : dict, optional
        Entries replacing those of :data:`IPOPT_OPTIONS`.

    Attributes
    ----------
    vehicle, dt, inputs, input_indices, Np, Nc, x_ref
        As in :class:`~auvlab.mpc.MPCController`.
    problem : MPCProblem
        The validated problem (weights, limits, per-step rate bounds, slack settings).

    Raises
    ------
    MissingDependencyError
        CasADi is not installed (``pip install "auvlab[design]"``).
    ConfigurationError, DimensionError, InfeasibleError, UnitError
        As :class:`~auvlab.mpc.MPCController`; ``P`` "dare" or "lqr"; ``substeps`` not an integer
        >= 1; ``ipopt_options`` not a dict.

    Notes
    -----
    The NLP is in the module docstring. Variables: x_1 … x_Np (12 each), the controlled inputs
    u_0 … u_{Nc−1}, one slack per soft output; constraints: Np·12 dynamics rows, Nc·nu move rows,
    two rows per soft output and step. Absolute input bounds are variable bounds (relaxed as in
    :class:`~auvlab.mpc.CondensedQPBuilder` when u_{k−1} lies outside them: toward the bound at
    the maximum rate); IPOPT keeps variable bounds exactly (``honor_original_bounds``), and the
    first move is clipped to the rate limits after a check at 1e-6 of the rate limit. The
    inputs that are not controlled are held at their value in u_{k−1}.

    Examples
    --------
    >>> import numpy as np, auvlab as auv
    >>> x0, u0 = auv.trim(speed=1.0, depth=10.0)
    >>> nmpc = NonlinearMPC(Np=5, Q={"u": 400.0, "theta": 400.0}, R={"n": 0.01, "delta_s": 300.0},
    ...                     x_ref=auv.state_vector(u=1.2, z=10.0),
    ...                     rate_bounds_per_s={"n": 40.0, "delta_s": np.deg2rad(4.0)})
    >>> u, info = nmpc.step(x0, u0)
    >>> info.status, bool(0.0 < u[4] - u0[4] <= 10.0)   # faster, within 40 RPM/s
    ('solved', True)
    """

    def __init__(
        self,
        vehicle: NPSAUV | None = None,
        *,
        inputs: Sequence[str] = ("n", "delta_s"),
        Np: int,
        Nc: int | None = None,
        dt: float = 0.25,
        Q: ArrayLike | Mapping[str, float],
        R: ArrayLike | Mapping[str, float],
        P: ArrayLike = "Q",
        x_ref: ArrayLike,
        input_bounds: Mapping[str, object] | None = None,
        rate_bounds_per_s: Mapping[str, object] | None = None,
        state_bounds: Mapping[str, object] | None = None,
        soft: bool = SOFT_VEHICLE,
        penalty: float = PENALTY,
        slack_scale: Mapping[str, float] | None = None,
        substeps: int = 1,
        current: ArrayLike | None = None,
        ipopt_options: Mapping[str, Any] | None = None,
    ) -> None:
        linear = MPCController(
            vehicle, inputs=inputs, Np=Np, Nc=Nc, dt=dt, Q=Q, R=R, P=P, x_ref=x_ref,
            input_bounds=input_bounds, rate_bounds_per_s=rate_bounds_per_s,
            state_bounds=state_bounds, soft=soft, penalty=penalty, slack_scale=slack_scale,
        )  # fmt: skip
        self._setup(linear, substeps, current, ipopt_options)

    @classmethod
    def from_controller(
        cls,
        controller: MPCController,
        *,
        substeps: int = 1,
        current: ArrayLike | None = None,
        ipopt_options: Mapping[str, Any] | None = None,
    ) -> NonlinearMPC:
        """The nonlinear MPC of the same problem as a linear :class:`~auvlab.mpc.MPCController`.

        Parameters
        ----------
        controller : MPCController
            Its vehicle, inputs, Δt, reference and problem (weights, horizons, limits, slack
            settings) are taken over; its terminal weight must be "Q" or a matrix.
        substeps, current, ipopt_options
            As in :class:`NonlinearMPC`.

        Returns
        -------
        NonlinearMPC

        Raises
        ------
        ConfigurationError
            ``controller`` is not an MPCController, or its terminal weight is "dare"/"lqr".
        """
        if not isinstance(controller, MPCController):
            raise ConfigurationError(
                f"controller: expected an auvlab MPCController, got {type(controller).__name__}"
            )
        self = cls.__new__(cls)
        self._setup(controller, substeps, current, ipopt_options)
        return self

    @classmethod
    def from_scenario(
        cls,
        scenario: PaperScenario,
        Np: int = 40,
        Nc: int | None = None,
        *,
        substeps: int = 1,
        ipopt_options: Mapping[str, Any] | None = None,
        **overrides: Any,
    ) -> NonlinearMPC:
        """The nonlinear MPC of the paper's scenario: ``scenario.controller(Np, Nc)``'s problem.

        Parameters
        ----------
        scenario : PaperScenario
            Vehicle variant, inputs, Δt, weights (``q_reading``), Table 2 limits, soft bounds
            and penalty; its ``terminal`` must be "Q" (the default).
        Np : int, default 40
            Prediction horizon.
        Nc : int, optional
            Control horizon (default Np).
        substeps, ipopt_options
            As in :class:`NonlinearMPC`.
        **overrides
            Scenario fields for this controller only (as :meth:`PaperScenario.controller`).

        Returns
        -------
        NonlinearMPC

        Notes
        -----
        The scenario's ``current`` is a disturbance of the plant, unknown to the controllers:
        the prediction model is in still water, as the linear MPC's.
        """
        controller = getattr(scenario, "controller", None)
        if not callable(controller):
            raise ConfigurationError(
                f"scenario: expected an auvlab PaperScenario, got {type(scenario).__name__}"
            )
        return cls.from_controller(
            controller(Np, Nc, **overrides), substeps=substeps, ipopt_options=ipopt_options
        )

    # -- construction -------------------------------------------------------------------------

    def _setup(
        self,
        linear: MPCController,
        substeps: int,
        current: ArrayLike | None,
        ipopt_options: Mapping[str, Any] | None,
    ) -> None:
        ca = casadi_module("NonlinearMPC")
        p: MPCProblem = linear.horizon.problem
        if p.terminal not in ("Q", "matrix"):
            raise ConfigurationError(
                f"P: expected 'Q' or a matrix for the nonlinear MPC, got {p.terminal!r} (a "
                "terminal weight of the linearization)"
            )
        self.substeps = check_int(substeps, "substeps", minimum=1)
        if ipopt_options is not None and not isinstance(ipopt_options, Mapping):
            raise ConfigurationError(
                f"ipopt_options: expected a dict of IPOPT options, got {ipopt_options!r}"
            )
        self.problem = p
        self.vehicle = linear.vehicle
        self.dt = linear.dt
        self.inputs = linear.inputs
        self.input_indices = np.array(linear.input_indices)
        self.Np, self.Nc, self.nx, self.nu = p.Np, p.Nc, N_STATES, p.nu
        self.x_ref = np.array(linear.x_ref)
        self.current = current
        self._ca = ca
        self._expand = True
        self._warm_duals = True
        self._build(ca, current, dict(IPOPT_OPTIONS, **dict(ipopt_options or {})))
        self._warm: dict[str, np.ndarray] | None = None

    def _kept_states(self, current: ArrayLike | None) -> np.ndarray:
        """The states the NLP carries: all but x, y (and ψ in still water) when nothing uses them.

        No force depends on the position, nor (without a current) on the heading: x, y, ψ are
        integrals of the others. Unweighted and unbounded, they cannot change the optimum, so
        the NLP leaves them out (a quarter fewer variables); the reported prediction fills them
        in by integrating the plan.
        """
        p = self.problem
        used = np.any(p.Q != 0, axis=0) | np.any(p.Q != 0, axis=1)
        used |= np.any(p.P != 0, axis=0) | np.any(p.P != 0, axis=1)
        used[p.state_index] = True
        free = [StateIdx.X, StateIdx.Y] + ([StateIdx.PSI] if current is None else [])
        drop = [int(i) for i in free if not used[int(i)]]
        return np.array([i for i in range(N_STATES) if i not in drop])

    def _build(self, ca: Any, current: ArrayLike | None, ipopt: dict[str, Any]) -> None:
        """The NLP in CasADi symbols and its IPOPT solver, once."""
        p, Np, Nc, nu = self.problem, self.Np, self.Nc, self.nu
        f_full = casadi_dynamics(self.vehicle, current)
        keep = self._kept_states(current)
        self._keep = keep
        nx = self._nz = keep.size
        if nx < N_STATES:
            z = ca.SX.sym("z", nx)
            uu = ca.SX.sym("u", N_INPUTS)
            full = [ca.SX(0.0)] * N_STATES
            for j, i in enumerate(keep):
                full[int(i)] = z[j]
            f = ca.Function("f_kept", [z, uu], [f_full(ca.vertcat(*full), uu)[list(keep)]])
        else:
            f = f_full
        self._F_full = casadi_rk4(f_full, self.dt, self.substeps)
        self._plan_rollout = self._F_full.mapaccum(Np)
        self._F = casadi_rk4(f, self.dt, self.substeps)
        self._stages, residual = casadi_rk4_lifted(f, self.dt, self.substeps)
        n_k = 4 * self.substeps
        X = ca.MX.sym("X", nx, Np)
        K = ca.MX.sym("K", nx, n_k * Np)
        U = ca.MX.sym("U", nu, Nc)
        soft = p.soft
        bounded = p.state_index
        n_s = bounded.size if soft else 0
        S = ca.MX.sym("s", n_s)
        x0 = ca.MX.sym("x0", nx)
        up = ca.MX.sym("u_prev", N_INPUTS)
        xr = ca.MX.sym("x_ref", N_STATES)
        # the full input of every interval: controlled rows from U (held after Nc), others u_{k−1}
        U_held = ca.horzcat(U, ca.repmat(U[:, Nc - 1], 1, Np - Nc)) if Np > Nc else U
        rows = []
        for k in range(N_INPUTS):
            hit = np.flatnonzero(self.input_indices == k)
            rows.append(U_held[int(hit[0]), :] if hit.size else ca.repmat(up[k], 1, Np))
        U_full = ca.vertcat(*rows)
        X_start = ca.horzcat(x0, X[:, : Np - 1])
        r_stage, x_next = residual.map(Np)(X_start, K, U_full)
        g_dyn = ca.vertcat(ca.vec(r_stage), ca.vec(X - x_next))
        n_dyn = (n_k + 1) * nx * Np
        weighted = np.any(p.Q != 0, axis=0) | np.any(p.P != 0, axis=0)
        w_full = [int(i) for i in np.flatnonzero(weighted)]  # indices into the 12 states
        w_idx = [int(np.flatnonzero(keep == i)[0]) for i in w_full]  # the same in the NLP's
        E = X[w_idx, :] - ca.repmat(xr[w_full], 1, Np)
        Qw = p.Q[np.ix_(w_full, w_full)]
        Pw = p.P[np.ix_(w_full, w_full)]
        cost = ca.sum2(ca.sum1(E[:, : Np - 1] * ca.mtimes(ca.DM(Qw), E[:, : Np - 1])))
        cost += ca.bilin(ca.DM(Pw), E[:, Np - 1], E[:, Np - 1])
        dU = U - ca.horzcat(up[[int(i) for i in self.input_indices]], U[:, : Nc - 1])
        cost += ca.sum2(ca.sum1(dU * ca.mtimes(ca.DM(p.R), dU)))
        g_rate = [ca.vec(dU)]
        g_state, lbg_state, ubg_state = [], [], []
        if soft:
            for b, (i_state, lo, hi) in enumerate(zip(bounded, p.x_min, p.x_max, strict=True)):
                sig = float(p.slack_scale[b])
                row = X[int(np.flatnonzero(keep == i_state)[0]), :].T
                if np.isfinite(hi):
                    g_state.append(row - sig * S[b])
                    lbg_state += [-np.inf] * Np
                    ubg_state += [float(hi)] * Np
                if np.isfinite(lo):
                    g_state.append(row + sig * S[b])
                    lbg_state += [float(lo)] * Np
                    ubg_state += [np.inf] * Np
        if n_s:
            cost += p.penalty * ca.sum1(S) + 0.5 * p.slack_quadratic * ca.sumsqr(S)
        w = ca.vertcat(ca.vec(X), ca.vec(K), ca.vec(U), S)
        g = ca.vertcat(g_dyn, *g_rate, *g_state)
        nlp = {"x": w, "f": cost, "g": g, "p": ca.vertcat(x0, up, xr)}
        opts = {
            "ipopt": ipopt,
            "print_time": False,
            "error_on_fail": False,
            "expand": self._expand,
            "calc_lam_p": False,
        }
        self._solver = ca.nlpsol("nmpc", "ipopt", nlp, opts)
        self._n_x, self._n_k, self._n_u, self._n_s = nx * Np, nx * n_k * Np, nu * Nc, n_s
        # constant bounds: dynamics = 0, moves in the per-step rate box, soft rows one-sided
        self._lbg = np.concatenate(
            [np.zeros(n_dyn), np.tile(p.du_min, Nc), np.asarray(lbg_state, dtype=float)]
        )
        self._ubg = np.concatenate(
            [np.zeros(n_dyn), np.tile(p.du_max, Nc), np.asarray(ubg_state, dtype=float)]
        )
        lbx_x = np.full((nx, Np), -np.inf)
        ubx_x = np.full((nx, Np), np.inf)
        if not soft:  # hard state bounds: variable bounds on the predicted states
            for i_state, lo, hi in zip(bounded, p.x_min, p.x_max, strict=True):
                row = int(np.flatnonzero(keep == i_state)[0])
                lbx_x[row], ubx_x[row] = lo, hi
        self._lbx_x = np.concatenate([lbx_x.T.reshape(-1), np.full(self._n_k, -np.inf)])
        self._ubx_x = np.concatenate([ubx_x.T.reshape(-1), np.full(self._n_k, np.inf)])
        self._stages_map = self._stages.map(Np)
        self._rollout = self._F.mapaccum(Np)
        self._shift_w, self._shift_g = self._shift_maps(n_k, n_dyn, len(lbg_state) // max(Np, 1))

    def _shift_maps(self, n_k: int, n_dyn: int, n_state_blocks: int) -> tuple[np.ndarray, ...]:
        """Index maps that shift the variables and constraints by one sample (last repeated)."""
        Np, Nc, nx, nu = self.Np, self.Nc, self._nz, self.nu
        nxt = np.minimum(np.arange(Np) + 1, Np - 1)
        nxt_u = np.minimum(np.arange(Nc) + 1, Nc - 1)

        def blocks(next_of: np.ndarray, width: int, offset: int) -> np.ndarray:
            return (offset + next_of[:, None] * width + np.arange(width)[None, :]).reshape(-1)

        n_x, n_kk = nx * Np, nx * n_k * Np
        w = [blocks(nxt, nx, 0), blocks(nxt, nx * n_k, n_x), blocks(nxt_u, nu, n_x + n_kk)]
        w.append(n_x + n_kk + nu * Nc + np.arange(self._n_s))
        g = [blocks(nxt, nx * n_k, 0), blocks(nxt, nx, nx * n_k * Np), blocks(nxt_u, nu, n_dyn)]
        g += [blocks(nxt, 1, n_dyn + nu * Nc + b * Np) for b in range(n_state_blocks)]
        return np.concatenate(w), np.concatenate(g)

    # -- the step ----------------------------------------------------------------------------

    def reset(self) -> None:
        """Forget the warm start (the next step starts from a rollout of u_{k−1})."""
        self._warm = None

    def set_reference(self, x_ref: ArrayLike) -> None:
        """Replace the reference X_M (12,) (a parameter of the NLP: nothing is rebuilt)."""
        ref = as_vector(x_ref, "x_ref", N_STATES, labels=STATES)
        check_pitch(ref[StateIdx.THETA], "x_ref['theta']")
        self.x_ref = ref

    def _input_bounds(self, up_sel: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(lo, hi) (nu, Nc) on the planned inputs: Table 2, relaxed when u_{k−1} is outside."""
        p, Nc = self.problem, self.Nc
        j1 = np.arange(1, Nc + 1)[None, :]
        lo = np.tile(p.u_min[:, None], (1, Nc))
        hi = np.tile(p.u_max[:, None], (1, Nc))
        above, below = up_sel > p.u_max, up_sel < p.u_min
        reach_down = up_sel[:, None] + j1 * p.du_min[:, None]
        reach_up = up_sel[:, None] + j1 * p.du_max[:, None]
        hi = np.where(above[:, None], np.maximum(hi, reach_down), hi)
        lo = np.where(below[:, None], np.minimum(lo, reach_up), lo)
        return lo, hi

    def _initial_guess(self, x: np.ndarray, up: np.ndarray, up_sel: np.ndarray) -> np.ndarray:
        """The shifted previous solution, or a rollout with u_{k−1} held (stages included)."""
        Np, Nc, nx, nu = self.Np, self.Nc, self._nz, self.nu
        n_x, n_k, n_u = self._n_x, self._n_k, self._n_u
        x = x[self._keep]
        if self._warm is not None:
            w = self._warm["x"][self._shift_w]
            Xl = w[(Np - 1) * nx : n_x]  # the repeated last state: extend it by one sample
            Ul = w[n_x + n_k + (Nc - 1) * nu : n_x + n_k + n_u]
            u_last = up.copy()
            u_last[self.input_indices] = Ul
            w[(Np - 1) * nx : n_x] = np.asarray(self._F(Xl, u_last)).ravel()
            k_end = np.asarray(self._stages(Xl, u_last))
            w[n_x + n_k - k_end.size : n_x + n_k] = k_end.T.reshape(-1)
            return w
        U_roll = np.tile(up[:, None], (1, Np))
        Xr = np.asarray(self._rollout(x, U_roll))
        starts = np.hstack([x[:, None], Xr[:, :-1]])
        Kr = np.asarray(self._stages_map(starts, U_roll))  # (nx, n_stages·Np), column-major
        return np.concatenate(
            [Xr.T.reshape(-1), Kr.T.reshape(-1), np.tile(up_sel, Nc), np.zeros(self._n_s)]
        )

    def step(self, x: ArrayLike, u_prev: ArrayLike) -> tuple[np.ndarray, NMPCStepInfo]:
        """One nonlinear MPC sample: the input to apply on [t_k, t_k + dt).

        Parameters
        ----------
        x : (12,) array_like
            Measured state x_k.
        u_prev : (5,) array_like
            The input applied on the previous interval, u_{k−1}.

        Returns
        -------
        u : (5,) ndarray
            u_{k−1} with the controlled inputs moved by the first planned move (or held on a
            failure); always within the hard input and rate limits.
        info : NMPCStepInfo
        """
        t0 = time.perf_counter()
        xv = as_vector(x, "x", N_STATES, labels=STATES)
        up = as_vector(u_prev, "u_prev", N_INPUTS, labels=INPUTS)
        if abs(math.cos(xv[StateIdx.THETA])) < THETA_SINGULARITY_MARGIN:
            euler_rate_matrix(xv[StateIdx.PHI], xv[StateIdx.THETA])  # raises, naming theta
        check_pitch(xv[StateIdx.THETA], "x['theta']")
        check_plane_angles(up, "u_prev", INPUTS)
        p, Np, Nc, nu = self.problem, self.Np, self.Nc, self.nu
        up_sel = up[self.input_indices]
        lo_u, hi_u = self._input_bounds(up_sel)
        lbx = np.concatenate([self._lbx_x, lo_u.T.reshape(-1), np.zeros(self._n_s)])
        ubx = np.concatenate([self._ubx_x, hi_u.T.reshape(-1), np.full(self._n_s, np.inf)])
        w0 = np.clip(self._initial_guess(xv, up, up_sel), lbx, ubx)
        params = np.concatenate([xv[self._keep], up, self.x_ref])
        args = {"x0": w0, "p": params, "lbx": lbx, "ubx": ubx, "lbg": self._lbg, "ubg": self._ubg}
        if self._warm is not None and self._warm_duals:
            args["lam_x0"] = self._warm["lam_x"][self._shift_w]
            args["lam_g0"] = self._warm["lam_g"][self._shift_g]
        error = None
        t1 = time.perf_counter()
        try:
            sol = self._solver(**args)
            stats = self._solver.stats()
            raw = str(stats.get("return_status", "unknown"))
            iterations = stats.get("iter_count")
        except Exception as exc:  # a CasADi/IPOPT error: hold, and say why
            sol, raw, iterations = None, "error", None
            error = f"{type(exc).__name__}: {exc}"
        t2 = time.perf_counter()
        status = _STATUS.get(raw, raw.lower())
        success = status in ("solved", "acceptable")
        wopt = np.full(w0.size, np.nan)
        cost, violation = math.nan, math.inf
        if sol is not None:
            wopt = np.asarray(sol["x"]).ravel()
            if not np.all(np.isfinite(wopt)):
                status, success = "invalid_answer", False
            else:
                gval = np.asarray(sol["g"]).ravel()
                violation = float(
                    max(
                        0.0,
                        np.max(self._lbg - gval),
                        np.max(gval - self._ubg),
                        np.max(lbx - wopt),
                        np.max(wopt - ubx),
                    )
                )
                cost = float(sol["f"])
        n_xk = self._n_x + self._n_k
        Us = wopt[n_xk : n_xk + self._n_u].reshape(Nc, nu).T
        Xs = np.full((N_STATES, Np), np.nan)
        if success and np.all(np.isfinite(Us)):  # the dropped states: the plan integrated
            U_plan = np.tile(up[:, None], (1, Np))
            U_plan[self.input_indices] = Us[:, np.minimum(np.arange(Np), Nc - 1)]
            Xs = np.asarray(self._plan_rollout(xv, U_plan))
        Xs[self._keep] = wopt[: self._n_x].reshape(Np, self._nz).T
        slacks = tuple(float(max(s, 0.0)) for s in wopt[n_xk + self._n_u :])
        # the first move against the hard limits (rate box and input bounds)
        lo = np.maximum(p.du_min, lo_u[:, 0] - up_sel)
        hi = np.minimum(p.du_max, hi_u[:, 0] - up_sel)
        fallback = None
        if success:
            move = Us[:, 0] - up_sel
            tol = MOVE_TOL * p.scale_u
            if np.any(move < lo - tol) or np.any(move > hi + tol):
                status, success = "move_violates_limits", False
            else:
                move = np.clip(move, lo, hi)
        if success:
            self._warm = {
                "x": wopt,
                "lam_x": np.asarray(sol["lam_x"]).ravel(),
                "lam_g": np.asarray(sol["lam_g"]).ravel(),
            }
        else:
            fallback = "hold"
            move = np.clip(0.0, lo, hi)  # toward the bounds if u_prev lies outside them
            self._warm = None
            cost = math.nan
        u_new = up.copy()
        u_new[self.input_indices] = up_sel + move
        info = NMPCStepInfo(
            status=status,
            success=success,
            fallback=fallback,
            cost=cost,
            iterations=None if iterations is None else int(iterations),
            max_violation=violation,
            slack=max(slacks, default=0.0) if success else math.nan,
            timings={"solve": t2 - t1, "total": time.perf_counter() - t0},
            predicted_states=Xs if success else np.full_like(Xs, np.nan),
            planned_inputs=Us if success else np.full_like(Us, np.nan),
            solver_status=raw,
            slacks=slacks if success else (),
            error=error,
        )
        return u_new, info

    def __repr__(self) -> str:
        return (
            f"NonlinearMPC(Np={self.Np}, Nc={self.Nc}, dt={self.dt}, inputs={self.inputs}, "
            f"substeps={self.substeps}, variant={self.vehicle.variant!r})"
        )


def closed_loop_cost(result: Any, controller: Any, u0: ArrayLike) -> float:
    """The MPC stage cost summed over a closed loop: Σ ‖x_k − X_M‖²_Q + Σ ‖Δu_k‖²_R.

    Parameters
    ----------
    result : ClosedLoopResult
        A run of :func:`auvlab.simulate_closed_loop` (N inputs, N + 1 states).
    controller : MPCController or NonlinearMPC
        Whose weights Q, R, reference X_M and controlled inputs define the cost.
    u0 : (5,) array_like
        The input before the run (u_{−1}), for the first move.

    Returns
    -------
    float
        Σ_{k=1}^{N} (x_k − X_M)ᵀ Q (x_k − X_M) + Σ_{k=0}^{N−1} Δu_kᵀ R Δu_k with
        Δu_k = u_k − u_{k−1} on the controlled inputs: the cost (15) of the loop as it ran
        (no terminal weight, no slack penalty), so that two controllers of the same weights
        are compared on what they did.

    Raises
    ------
    ConfigurationError
        ``controller`` has no MPC problem.
    NonFiniteError
        The run holds non-finite values (a stopped run).

    Examples
    --------
    >>> import auvlab as auv
    >>> from auvlab.paper import PaperScenario
    >>> sc = PaperScenario()
    >>> mpc = sc.controller(5)
    >>> x0, u0 = sc.initial_condition()
    >>> res = auv.simulate_closed_loop(mpc, x0, u0, 1.0)
    >>> bool(closed_loop_cost(res, mpc, u0) > 0)
    True
    """
    from ..exceptions import NonFiniteError

    problem = getattr(controller, "problem", None)
    if problem is None:
        horizon = getattr(controller, "horizon", None)
        problem = getattr(horizon, "problem", None)
    if not isinstance(problem, MPCProblem):
        raise ConfigurationError(
            "controller: expected an MPCController or NonlinearMPC, got "
            f"{type(controller).__name__}"
        )
    idx = np.asarray(controller.input_indices)
    up = as_vector(u0, "u0", N_INPUTS, labels=INPUTS)
    ref = np.asarray(controller.x_ref, dtype=float)
    E = np.asarray(result.x, dtype=float)[:, 1:] - ref[:, None]
    dU = np.diff(np.hstack([up[idx, None], np.asarray(result.u, dtype=float)[idx]]), axis=1)
    if not (np.all(np.isfinite(E)) and np.all(np.isfinite(dU))):
        raise NonFiniteError("result: expected a complete run with finite states and inputs")
    return float(
        np.einsum("it,ij,jt->", E, problem.Q, E) + np.einsum("it,ij,jt->", dU, problem.R, dU)
    )
