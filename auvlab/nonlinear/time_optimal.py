"""The time-optimal limit: the fastest the vehicle can reach the speed band and stay in it.

:func:`time_optimal` computes the floor every speed controller of the paper's scenario is
measured against: the minimum time T* after which the surge speed stays within the settling band
(1 % of 1 m/s) for good, from the paper's initial state, with the pitch and the depth inside
their bounds, under Table 2's input and rate limits. No controller that applies its inputs on the
same Δt grid (zero-order hold) can settle faster; a design's settling time divided by T* is how
far it is from the physics.

Formulation (``docs/design/nonlinear.md``)
------------------------------------------
A fixed grid of N intervals of Δt (the controllers' sample time), the controlled inputs held on
each interval (ZOH), the states x_1 … x_N at the samples, RK4 over each interval
(:func:`~auvlab.nonlinear.model.casadi_rk4_lifted`: direct multiple shooting, the stages as
variables). For an entry index k the problem P(k) is

    find        u_0 … u_{N−1}, x_1 … x_N
    subject to  x_{j+1} = Φ(x_j, u_j),  x_0 = the paper's initial state
                Table 2: u_min ≤ u_j ≤ u_max, |u_j − u_{j−1}| ≤ rate·Δt (u_{−1} its input)
                |θ_j| ≤ θ_max, z_j ≤ z_max                                 (j = 1 … N)
                |u_j − u_ref| ≤ band·u_ref − margin                        (j = k … N)
                ẋ(x_N, u_{N−1}) = 0 in u, w, q, θ, z                        (steady at the end)

The last row makes "stay" well-posed: the vehicle ends the grid in steady level flight at a speed
inside the band, so holding the last input keeps it there for ever; without it an optimizer
would leave the band right after the last sample. P(k) is solved as an elastic NLP (the band
rows relaxed by slacks e_j ≥ 0 with an exact penalty, so that IPOPT always has a feasible
problem; P(k) is feasible when every e_j vanishes), and T* = k*·Δt with k* the smallest feasible
k, found by bisection (feasibility is monotone in k: a solution of P(k) solves P(k + 1)),
warm-started from the last feasible solution. The bisection starts from the entry index of a
tracking solution (least squares on the speed error), which is feasible.

What the floor is and is not: T* is resolved to the grid (Δt), and it is the optimum of a
non-convex problem found by a local solver — every feasible P(k) is certified by its solution
(replayed through the plant), but an "infeasible" verdict is IPOPT's; T* is therefore an upper
bound of the true minimum on this grid, equal to it unless a local minimum of the slack hid a
feasible P(k − 1). The speed band is imposed at the samples with ``margin`` (default 1e-4 m/s,
1 % of the band), which covers the difference between the prediction's RK4 step and the plant's
finer one and the speed between samples; :func:`time_optimal` replays the inputs through
auvlab's plant and checks every limit and the band between samples too.

Examples
--------
>>> from auvlab.paper import PaperScenario
>>> r = time_optimal(PaperScenario(), horizon_s=60.0)  # doctest: +SKIP
>>> r.time_optimal_s, r.replay_ok  # doctest: +SKIP
(..., True)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from .._validation import check_int, check_positive, check_real
from ..conventions import INPUTS, N_INPUTS, N_STATES, StateIdx
from ..exceptions import ConfigurationError, SolverError
from ..simulate import ClosedLoopResult, rk4_step, simulate_closed_loop
from .backend import casadi_module
from .controller import IPOPT_OPTIONS
from .model import casadi_dynamics, casadi_rk4, casadi_rk4_lifted

if TYPE_CHECKING:
    from ..paper import PaperScenario

__all__ = ["TimeOptimalResult", "time_optimal"]

FEASIBLE_SLACK = 1e-7
"""A P(k) whose largest band slack is at most this [m/s] counts as feasible (the replay then
checks the band with the margin, 1e-4 m/s, to spare)."""

_STEADY_ROWS = (StateIdx.Z, StateIdx.THETA, StateIdx.U, StateIdx.W, StateIdx.Q)
"""The rows of ẋ that must vanish at the end of the grid: depth, pitch, surge, heave, pitch rate."""


@dataclass(frozen=True)
class TimeOptimalResult:
    """The time-optimal trajectory and its verification (see :func:`time_optimal`).

    Attributes
    ----------
    time_optimal_s : float
        T* = k*·Δt [s]: the speed is within the band at every time from T* on.
    entry_index : int
        k*, the first sample of the band.
    dt : float
        The grid's sample time [s] (the inputs are held on each interval).
    t : (N+1,) ndarray
        Sample times [s].
    u : (5, N) ndarray
        The input sequence, ``u[:, j]`` held on [t_j, t_j + Δt) (all five inputs, the ones that
        are not controlled at their initial value).
    x : (12, N+1) ndarray
        The states of the plant (auvlab's simulation) under ``u``.
    x_ocp : (12, N+1) ndarray
        The optimal-control problem's own state trajectory (its RK4 step; x, y, ψ integrated).
    replay : ClosedLoopResult
        The plant under ``u`` and then the last input held for ``hold_s`` more seconds.
    violations : dict of str to float
        Largest violation in the replay (0 when the limit holds) of each input's bounds and rate
        limit, of the pitch (rad) and depth (m) bounds, and ``band`` (m/s): of the band from T*
        on, between samples included (RK4 pieces of Δt/``check_pieces``), over the hold.
    replay_ok : bool
        Every violation ≤ 1e-6.
    solves : tuple of (int, bool, float, str)
        The bisection: (k, feasible, largest band slack [m/s], IPOPT status) per NLP.
    solve_time_s : float
        Wall time of the whole computation [s].
    band, margin : float
        The band half-width [m/s] and the margin [m/s] it was imposed with.
    """

    time_optimal_s: float
    entry_index: int
    dt: float
    t: np.ndarray
    u: np.ndarray
    x: np.ndarray
    x_ocp: np.ndarray
    replay: ClosedLoopResult
    violations: dict[str, float]
    replay_ok: bool
    solves: tuple[tuple[int, bool, float, str], ...]
    solve_time_s: float
    band: float
    margin: float
    meta: dict[str, Any] = field(default_factory=dict)


class _OCP:
    """The elastic NLP of P(k) on a fixed grid, built once; k changes only bounds."""

    def __init__(
        self,
        scenario: PaperScenario,
        N: int,
        substeps: int,
        margin: float,
        ipopt: dict,
        expand: bool = True,
    ) -> None:
        ca = casadi_module("time_optimal")
        sc = scenario
        self.vehicle = sc.vehicle()
        self.dt, self.N = sc.dt, N
        x0, u0 = sc.initial_condition()
        self.x0, self.u0 = x0, u0
        self.inputs = tuple(sc.inputs)
        self.idx = np.array([INPUTS.index(n) for n in self.inputs])
        nu = self.idx.size
        plane, plane_rate = math.radians(sc.plane_limit_deg), math.radians(sc.plane_rate_deg_per_s)
        self.u_min = np.array([sc.n_min_rpm if n == "n" else -plane for n in self.inputs])
        self.u_max = np.array([sc.n_max_rpm if n == "n" else plane for n in self.inputs])
        rate = np.array([sc.n_rate_rpm_per_s if n == "n" else plane_rate for n in self.inputs])
        self.du = rate * sc.dt
        self.ref = sc.speed_ref
        self.half_band = sc.settle_band * abs(sc.speed_ref)
        self.margin = margin
        pitch = self.pitch = math.radians(sc.pitch_limit_deg)
        self.depth_max = sc.depth_max
        keep = [i for i in range(N_STATES) if i not in (StateIdx.X, StateIdx.Y, StateIdx.PSI)]
        self.keep = np.array(keep)
        nz = len(keep)
        f_full = casadi_dynamics(self.vehicle)
        z = ca.SX.sym("z", nz)
        uu = ca.SX.sym("u", N_INPUTS)
        full = [ca.SX(0.0)] * N_STATES
        for j, i in enumerate(keep):
            full[i] = z[j]
        xdot = f_full(ca.vertcat(*full), uu)
        f = ca.Function("f_kept", [z, uu], [xdot[keep]])
        self.F_full = casadi_rk4(f_full, sc.dt, substeps)
        self.F = casadi_rk4(f, sc.dt, substeps)
        self.stages, residual = casadi_rk4_lifted(f, sc.dt, substeps)
        n_k = 4 * substeps
        X = ca.MX.sym("X", nz, N)
        K = ca.MX.sym("K", nz, n_k * N)
        U = ca.MX.sym("U", nu, N)
        E = ca.MX.sym("e", N)
        rows = []
        for k in range(N_INPUTS):
            hit = np.flatnonzero(self.idx == k)
            rows.append(U[int(hit[0]), :] if hit.size else ca.DM(np.full((1, N), u0[k])))
        U_full = ca.vertcat(*rows)
        X_start = ca.horzcat(ca.DM(x0[keep]), X[:, : N - 1])
        r_stage, x_next = residual.map(N)(X_start, K, U_full)
        dU = U - ca.horzcat(ca.DM(u0[self.idx]), U[:, : N - 1])
        iu = keep.index(StateIdx.U)
        speed = X[iu, :].T
        x_end = X[:, N - 1]
        steady = f(x_end, U_full[:, N - 1])[[keep.index(i) for i in _STEADY_ROWS]]
        g = ca.vertcat(
            ca.vec(r_stage), ca.vec(X - x_next), ca.vec(dU), speed + E, speed - E, steady
        )
        scale = ca.DM(1.0 / self.du)
        reg = 1e-6 * ca.sumsqr(dU * ca.repmat(scale, 1, N))
        track = ca.sumsqr(speed - self.ref)
        self.P = ca.MX.sym("w", 2)  # (weight of the speed tracking, weight of the band slack)
        cost = self.P[0] * track + self.P[1] * ca.sum1(E) + reg
        nlp = {"x": ca.vertcat(ca.vec(X), ca.vec(K), ca.vec(U), E), "f": cost, "g": g, "p": self.P}
        opts = {
            "ipopt": dict(ipopt),
            "print_time": False,
            "error_on_fail": False,
            "expand": expand,
            "calc_lam_p": False,
        }
        self.solver = ca.nlpsol("time_optimal", "ipopt", nlp, opts)
        self.nz, self.n_k, self.nu = nz, n_k, nu
        self.n_X, self.n_K, self.n_U = nz * N, nz * n_k * N, nu * N
        n_dyn = (n_k + 1) * nz * N
        self.n_dyn = n_dyn
        lbx_X = np.full((nz, N), -np.inf)
        ubx_X = np.full((nz, N), np.inf)
        lbx_X[keep.index(StateIdx.THETA)], ubx_X[keep.index(StateIdx.THETA)] = -pitch, pitch
        ubx_X[keep.index(StateIdx.Z)] = sc.depth_max
        self.lbx_fixed = np.concatenate(
            [lbx_X.T.reshape(-1), np.full(self.n_K, -np.inf), np.tile(self.u_min, N)]
        )
        self.ubx_fixed = np.concatenate(
            [ubx_X.T.reshape(-1), np.full(self.n_K, np.inf), np.tile(self.u_max, N)]
        )

    def bounds(self, k: int | None) -> dict[str, np.ndarray]:
        """lbx, ubx, lbg, ubg of P(k) (k None: no band, the tracking problem)."""
        N = self.N
        inside = np.zeros(N, dtype=bool)  # samples 1 … N are variables 0 … N−1
        if k is not None:
            inside[max(k, 1) - 1 :] = True
        e_hi = np.where(inside, np.inf, 0.0)
        lo_b = self.ref - self.half_band + self.margin
        hi_b = self.ref + self.half_band - self.margin
        lbg = np.concatenate(
            [
                np.zeros(self.n_dyn),
                np.tile(-self.du, N),
                np.where(inside, lo_b, -np.inf),
                np.full(N, -np.inf),
                np.zeros(len(_STEADY_ROWS)),
            ]
        )
        ubg = np.concatenate(
            [
                np.zeros(self.n_dyn),
                np.tile(self.du, N),
                np.full(N, np.inf),
                np.where(inside, hi_b, np.inf),
                np.zeros(len(_STEADY_ROWS)),
            ]
        )
        return {
            "lbx": np.concatenate([self.lbx_fixed, np.zeros(N)]),
            "ubx": np.concatenate([self.ubx_fixed, e_hi]),
            "lbg": lbg,
            "ubg": ubg,
        }

    def rollout_guess(self) -> np.ndarray:
        """States and stages of the initial input held (the first starting point)."""
        N = self.N
        U_roll = np.tile(self.u0[:, None], (1, N))
        z0 = self.x0[self.keep]
        Xr = np.asarray(self.F.mapaccum(N)(z0, U_roll))
        starts = np.hstack([z0[:, None], Xr[:, :-1]])
        Kr = np.asarray(self.stages.map(N)(starts, U_roll))
        return np.concatenate(
            [Xr.T.reshape(-1), Kr.T.reshape(-1), np.tile(self.u0[self.idx], N), np.zeros(N)]
        )

    def solve(
        self, k: int | None, w0: np.ndarray, lam: dict[str, np.ndarray] | None
    ) -> tuple[np.ndarray, float, str, dict[str, np.ndarray]]:
        """(solution, largest band slack, IPOPT status, multipliers) of P(k)."""
        b = self.bounds(k)
        w0 = np.clip(w0, b["lbx"], b["ubx"])
        weights = [1.0, 0.0] if k is None else [0.0, 1e3]
        args: dict[str, Any] = {"x0": w0, "p": weights, **b}
        if lam is not None:
            args.update(lam_x0=lam["lam_x"], lam_g0=lam["lam_g"])
        sol = self.solver(**args)
        status = str(self.solver.stats().get("return_status", "unknown"))
        w = np.asarray(sol["x"]).ravel()
        e = w[-self.N :]
        slack = float(np.max(e)) if k is not None else 0.0
        mult = {"lam_x": np.asarray(sol["lam_x"]).ravel(), "lam_g": np.asarray(sol["lam_g"]).ravel()}
        return w, slack, status, mult

    def inputs_of(self, w: np.ndarray) -> np.ndarray:
        """The full (5, N) input sequence of a solution."""
        U = w[self.n_X + self.n_K : self.n_X + self.n_K + self.n_U].reshape(self.N, self.nu).T
        u = np.tile(self.u0[:, None], (1, self.N))
        u[self.idx] = U
        return u

    def states_of(self, w: np.ndarray) -> np.ndarray:
        """The (12, N+1) state trajectory of a solution (x, y, ψ integrated along it)."""
        u = self.inputs_of(w)
        x = np.empty((N_STATES, self.N + 1))
        x[:, 0] = self.x0
        x[:, 1:] = np.asarray(self.F_full.mapaccum(self.N)(self.x0, u))
        x[self.keep, 1:] = w[: self.n_X].reshape(self.N, self.nz).T
        return x

    def entry_of(self, speed: np.ndarray) -> int | None:
        """The first sample from which the speed (N+1,) stays in the band (with the margin)."""
        half = self.half_band - self.margin
        outside = np.flatnonzero(np.abs(speed - self.ref) > half)
        if outside.size == 0:
            return 0
        last = int(outside[-1])
        return None if last >= speed.size - 1 else last + 1


class _Replay:
    """A 'controller' that applies a fixed input sequence, then holds its last input."""

    def __init__(self, u: np.ndarray, dt: float, vehicle: Any) -> None:
        self.u, self.dt, self.vehicle, self._k = u, dt, vehicle, 0

    def step(self, x: np.ndarray, u_prev: np.ndarray) -> tuple[np.ndarray, None]:
        k = min(self._k, self.u.shape[1] - 1)
        self._k += 1
        return self.u[:, k].copy(), None


def _check_scenario(scenario: object) -> PaperScenario:
    if scenario is None:
        from ..paper import PaperScenario

        return PaperScenario()
    needed = ("initial_condition", "vehicle", "dt", "inputs", "settle_band", "speed_ref")
    if not all(hasattr(scenario, a) for a in needed):
        raise ConfigurationError(
            f"scenario: expected an auvlab PaperScenario, got {type(scenario).__name__}"
        )
    return scenario  # type: ignore[return-value]


def _replay_violations(
    ocp: _OCP, res: ClosedLoopResult, t_star: float, pieces: int
) -> dict[str, float]:
    """Largest violation of each limit in the replay; pitch, depth and band between samples."""
    viol: dict[str, float] = {}
    moves = np.diff(np.hstack([ocp.u0[:, None], res.u]), axis=1)
    for j, i in enumerate(ocp.idx):
        vals = res.u[i]
        over = np.maximum(vals - ocp.u_max[j], ocp.u_min[j] - vals)
        viol[f"{INPUTS[i]}_bounds"] = float(max(0.0, np.max(over)))
        viol[f"{INPUTS[i]}_rate"] = float(max(0.0, np.max(np.abs(moves[i]) - ocp.du[j])))
    # between samples: RK4 pieces of dt/pieces from every logged state, the input held
    fine = []
    for k in range(res.u.shape[1]):
        xk = res.x[:, k]
        for m in range(1, pieces + 1):
            xk = rk4_step(xk, res.u[:, k], ocp.dt / pieces, ocp.vehicle, substeps=1)
            fine.append((res.t[k] + m * ocp.dt / pieces, xk[StateIdx.U], xk[StateIdx.THETA],
                         xk[StateIdx.Z]))  # fmt: skip
    t_f, u_f, th_f, z_f = np.array(fine).T
    theta = np.concatenate([res.x[StateIdx.THETA], th_f])
    depth = np.concatenate([res.x[StateIdx.Z], z_f])
    viol["pitch_bounds_rad"] = float(max(0.0, np.max(np.abs(theta)) - ocp.pitch))
    viol["depth_max_m"] = float(max(0.0, np.max(depth) - ocp.depth_max))
    speed = np.concatenate([res.x[StateIdx.U][res.t >= t_star - 1e-9], u_f[t_f >= t_star - 1e-9]])
    viol["band"] = float(max(0.0, np.max(np.abs(speed - ocp.ref) - ocp.half_band)))
    return viol


def time_optimal(
    scenario: PaperScenario | None = None,
    *,
    horizon_s: float = 80.0,
    hold_s: float = 60.0,
    margin: float = 1e-4,
    substeps: int = 1,
    check_pieces: int = 20,
    ipopt_options: dict[str, Any] | None = None,
) -> TimeOptimalResult:
    """The minimum time to reach the speed band and stay in it, under Table 2's limits.

    Parameters
    ----------
    scenario : PaperScenario, optional
        Initial state (``initial_condition``), vehicle, Δt, inputs, Table 2 limits, pitch and
        depth bounds, ``speed_ref`` and ``settle_band`` (default ``PaperScenario()``).
    horizon_s : float, default 80
        Length of the grid [s] (N = horizon_s / Δt intervals): T* plus the time the vehicle
        needs to come to steady flight inside the band must fit.
    hold_s : float, default 60
        The replay holds the last input this long after the grid, and checks the band there.
    margin : float, default 1e-4
        The band is imposed at the samples tightened by this much [m/s] (module docstring).
    substeps : int, default 1
        RK4 steps per interval in the NLP (the replay uses ``scenario.substeps``).
    check_pieces : int, default 20
        The replay checks the band, pitch and depth between samples at Δt/check_pieces.
    ipopt_options : dict, optional
        Entries replacing the IPOPT settings (:data:`~auvlab.nonlinear.IPOPT_OPTIONS`, without
        the warm start ones for the first solve).

    Returns
    -------
    TimeOptimalResult
        ``time_optimal_s``, the input sequence on the Δt grid, the state trajectory, the replay
        and its violations.

    Raises
    ------
    MissingDependencyError
        CasADi is not installed.
    ConfigurationError
        ``scenario`` is not a scenario; a non-positive horizon, hold or margin (or a margin not
        below the band).
    SolverError
        No entry index is feasible on the grid (the horizon is too short), or the tracking
        solution itself fails.

    Notes
    -----
    The formulation is in the module docstring and ``docs/design/nonlinear.md``.
    """
    t_start = time.perf_counter()
    sc = _check_scenario(scenario)
    horizon_s = check_positive(horizon_s, "horizon_s", unit=" s")
    hold_s = check_positive(hold_s, "hold_s", unit=" s", allow_zero=True)
    margin = check_real(margin, "margin", minimum=0.0, unit=" m/s")
    substeps = check_int(substeps, "substeps", minimum=1)
    check_pieces = check_int(check_pieces, "check_pieces", minimum=1)
    half = sc.settle_band * abs(sc.speed_ref)
    if margin >= half:
        raise ConfigurationError(
            f"margin: expected less than the band half-width {half:g} m/s, got {margin:g}"
        )
    N = round(horizon_s / sc.dt)
    if N < 2:
        raise ConfigurationError(f"horizon_s: expected at least two samples of {sc.dt} s")
    opts = dict(IPOPT_OPTIONS, **dict(ipopt_options or {}))
    opts.update(max_iter=int(opts.get("max_iter", 200)) * 3)
    cold = {k: v for k, v in opts.items() if not k.startswith("warm_start") and k != "mu_init"}
    ocp = _OCP(sc, N, substeps, margin, cold)
    solves: list[tuple[int, bool, float, str]] = []
    # 1. the tracking solution: a starting point, and an entry index that is feasible
    w_track, _, status, lam = ocp.solve(None, ocp.rollout_guess(), None)
    if status not in ("Solve_Succeeded", "Solved_To_Acceptable_Level"):
        raise SolverError(f"time_optimal: the tracking problem failed ({status})")
    k_hi = ocp.entry_of(ocp.states_of(w_track)[StateIdx.U])
    best_w: np.ndarray | None = None
    best_lam = lam
    w_start = w_track
    if k_hi is None:
        k_hi = N
    # make sure k_hi is feasible (the tracking solution may brush the band's edge)
    while True:
        w, slack, status, lam_k = ocp.solve(k_hi, w_start, None)
        ok = slack <= FEASIBLE_SLACK and status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        solves.append((k_hi, ok, slack, status))
        if ok:
            best_w, best_lam = w, lam_k
            break
        if k_hi >= N:
            raise SolverError(
                f"time_optimal: no entry into the band within horizon_s = {horizon_s:g} s "
                f"(largest band slack {slack:.3g} m/s); expected a longer horizon"
            )
        k_hi = min(N, k_hi + max(4, (N - k_hi) // 4))
    # 2. bisection on the entry index, warm-started from the last feasible solution
    k_lo = 0  # the initial state is outside the band
    while k_hi - k_lo > 1:
        k = (k_lo + k_hi) // 2
        w, slack, status, lam_k = ocp.solve(k, best_w, None)
        ok = slack <= FEASIBLE_SLACK and status in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
        solves.append((k, ok, slack, status))
        if ok:
            k_hi, best_w, best_lam = k, w, lam_k
        else:
            k_lo = k
    del best_lam
    assert best_w is not None
    u_grid = ocp.inputs_of(best_w)
    x_ocp = ocp.states_of(best_w)
    t_star = k_hi * sc.dt
    # 3. the replay through the plant, the last input held for hold_s more
    n_hold = round(hold_s / sc.dt)
    u_all = np.hstack([u_grid, np.tile(u_grid[:, -1:], (1, n_hold))])
    replay = simulate_closed_loop(
        _Replay(u_all, sc.dt, ocp.vehicle), sc.initial_condition()[0], ocp.u0,
        u_all.shape[1] * sc.dt, substeps=sc.substeps, label="time-optimal",
    )  # fmt: skip
    replay = replace(replay, info=())
    viol = _replay_violations(ocp, replay, t_star, check_pieces)
    return TimeOptimalResult(
        time_optimal_s=t_star,
        entry_index=k_hi,
        dt=sc.dt,
        t=sc.dt * np.arange(N + 1),
        u=u_grid,
        x=replay.x[:, : N + 1],
        x_ocp=x_ocp,
        replay=replay,
        violations=viol,
        replay_ok=all(v <= 1e-6 for v in viol.values()),
        solves=tuple(solves),
        solve_time_s=time.perf_counter() - t_start,
        band=half,
        margin=margin,
    )
