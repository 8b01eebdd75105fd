"""auvlab's MPC against what a user would pick instead: python-control's ``control.optimal``
and do-mpc, on the same linear MPC problem, in one run.

The problem: the AUV linearized at the paper's initial condition (u₀ = 0.5 m/s, θ₀ = 10°,
z₀ = 10 m, inputs n and δs) and discretized exactly (ZOH, Δt = 0.25 s), a fixed model
``x⁺ = F x + G u + h`` in absolute coordinates. Cost (15) with the paper's Q (``rates+pitch``
reading) on the states 1 … Np−1, P = Q on x_Np, R on the moves Δu_0 … Δu_{Np−1}; input bounds
0 ≤ n ≤ 1800 RPM, |δs| ≤ 30°, and the per-step rate limits 10 RPM and 1°; no state bounds.

Conventions aligned: the two alternatives are written in the Δu form with the augmented state
[x; u_{k−1}] and the input v = Δu / (rate limit) (scaled like auvlab's QP variables, which
helps their general-purpose NLP solvers), so the move bounds are |v| ≤ 1 and the input bounds
are linear constraints on (u_{k−1} + rate·v). python-control sums the stage cost over
k = 0 … N−1 and adds the terminal cost at x_N, as do-mpc does: with N = Np both equal auvlab's
cost up to the constant x_0 term.

The state sequence is shared: auvlab's LinearMPC (DAQP, exact) drives the linear model for K
steps from the initial condition, and at each of those (x_k, u_{k−1}) every method is called
once, interleaved in rotating order, each warm-started from its own previous answer as it would
be in a loop. Agreement is the first move against the exact answer, as a fraction of the rate
limit.

* python-control: ``OptimalControlProblem(...).compute_trajectory(x, initial_guess=shifted
  previous plan)`` (this is what ``create_mpc_iosystem``'s update does, once per step; its I/O
  system calls the solver again for its output, doubling the cost), SLSQP with ftol 1e-12.
* do-mpc: a discrete model, ``MPC.make_step`` (IPOPT via CasADi, tol 1e-10, its own warm start).
* auvlab: ``LinearMPC.step`` (ProxSuite, as shipped); ``MPCController.step`` (the full
  successive-linearization step of the paper on the nonlinear model at the same states) is
  timed alongside for scale.

Run alone: ``python benchmarks/bench_alternatives.py [--quick]``.
"""

from __future__ import annotations

import math
import time
import warnings
from typing import Any

import _common as C
import numpy as np


def problem() -> dict[str, Any]:
    """The fixed linear MPC problem (absolute coordinates) and the paper's settings."""
    from auvlab.conventions import INPUTS, STATES
    from auvlab.discretization import discretize
    from auvlab.linearization import linearize
    from auvlab.paper import PaperScenario

    sc = PaperScenario()
    x0, u0 = sc.initial_condition()
    inputs = sc.inputs
    idx = [INPUTS.index(n) for n in inputs]
    lin = linearize(sc.vehicle(), x0, u0, inputs=inputs)
    d = discretize(lin.A, lin.B, sc.dt, lin.drift)
    ub0 = u0[idx]
    F, G = d.F, d.G
    h_abs = d.h + x0 - F @ x0 - G @ ub0
    Qd = sc.state_weights()
    Q = np.array([Qd.get(name, 0.0) for name in STATES])
    Rd = sc.move_weights()
    R = np.array([Rd[n] for n in inputs])
    plane = math.radians(sc.plane_limit_deg)
    u_min = np.array([sc.n_min_rpm if n == "n" else -plane for n in inputs])
    u_max = np.array([sc.n_max_rpm if n == "n" else plane for n in inputs])
    rate = np.array(
        [
            sc.n_rate_rpm_per_s * sc.dt
            if n == "n"
            else math.radians(sc.plane_rate_deg_per_s) * sc.dt
            for n in inputs
        ]
    )
    return {
        "scenario": sc,
        "F": F,
        "G": G,
        "h": h_abs,
        "Q": Q,
        "R": R,
        "u_min": u_min,
        "u_max": u_max,
        "rate": rate,
        "x0": x0,
        "u0_full": u0,
        "u0": ub0,
        "idx": idx,
        "x_ref": sc.reference(),
        "dt": sc.dt,
    }


def auvlab_linear(pb: dict[str, Any], Np: int, solver: str = "proxsuite") -> Any:
    from auvlab.mpc import LinearMPC

    return LinearMPC(
        pb["F"],
        pb["G"],
        h=pb["h"],
        Np=Np,
        Q=pb["Q"],
        R=pb["R"],
        x_ref=pb["x_ref"],
        u_min=pb["u_min"],
        u_max=pb["u_max"],
        du_min=-pb["rate"],
        du_max=pb["rate"],
        solver=solver,
    )


class ControlOptimal:
    """python-control's optimal-control MPC of the augmented Δu model."""

    def __init__(self, pb: dict[str, Any], Np: int) -> None:
        import control as ct
        import scipy.optimize as so

        F, G, h, rate = pb["F"], pb["G"], pb["h"], pb["rate"]
        nx, nu = G.shape
        D = np.diag(rate)
        A_aug = np.block([[F, G], [np.zeros((nu, nx)), np.eye(nu)]])
        B_aug = np.vstack([G @ D, D])
        c_aug = np.concatenate([h, np.zeros(nu)])

        def upd(t: float, z: np.ndarray, v: np.ndarray, params: dict) -> np.ndarray:
            return A_aug @ z + B_aug @ v + c_aug

        sys = ct.nlsys(upd, None, states=nx + nu, inputs=nu, outputs=nx + nu, dt=pb["dt"])
        Q, Rs, r = pb["Q"], pb["R"] * rate**2, pb["x_ref"]

        def stage(z: np.ndarray, v: np.ndarray) -> float:
            e = z[:nx] - r
            return float(e @ (Q * e) + v @ (Rs * v))

        def terminal(z: np.ndarray, v: np.ndarray) -> float:
            e = z[:nx] - r
            return float(e @ (Q * e))

        # u = u_prev + rate·v within [u_min, u_max]: linear in [z; v].
        Lc = np.hstack([np.zeros((nu, nx)), np.eye(nu), D])
        cons = [
            ct.optimal.input_range_constraint(sys, -np.ones(nu), np.ones(nu)),
            (so.LinearConstraint, Lc, pb["u_min"], pb["u_max"]),
        ]
        self.timepts = np.arange(Np + 1) * pb["dt"]
        self.ocp = ct.optimal.OptimalControlProblem(
            sys,
            self.timepts,
            stage,
            trajectory_constraints=cons,
            terminal_cost=terminal,
            minimize_method="SLSQP",
            minimize_options={"ftol": 1e-12, "maxiter": 1000},
        )
        self.nu, self.rate = nu, rate
        self.guess = np.zeros((nu, Np + 1))
        self.last_success = True

    def step(self, x: np.ndarray, u_prev: np.ndarray) -> np.ndarray:
        res = self.ocp.compute_trajectory(
            np.concatenate([x, u_prev]), initial_guess=self.guess, print_summary=False
        )
        v = np.asarray(res.inputs).reshape(self.nu, -1)
        self.guess = np.hstack([v[:, 1:], v[:, -1:]])
        self.last_success = bool(res.success)
        return u_prev + self.rate * v[:, 0]


class DoMPC:
    """do-mpc's MPC (IPOPT through CasADi) of the augmented Δu model."""

    def __init__(self, pb: dict[str, Any], Np: int) -> None:
        import casadi as ca
        import do_mpc

        F, G, h, rate = pb["F"], pb["G"], pb["h"], pb["rate"]
        nx, nu = G.shape
        model = do_mpc.model.Model("discrete")
        x = model.set_variable("_x", "x", shape=(nx, 1))
        up = model.set_variable("_x", "up", shape=(nu, 1))
        v = model.set_variable("_u", "v", shape=(nu, 1))
        D = ca.DM(np.diag(rate))
        u = up + D @ v
        model.set_rhs("x", ca.DM(F) @ x + ca.DM(G) @ u + ca.DM(h))
        model.set_rhs("up", u)
        model.setup()
        mpc = do_mpc.controller.MPC(model)
        mpc.settings.n_horizon = Np
        mpc.settings.t_step = pb["dt"]
        mpc.settings.n_robust = 0
        mpc.settings.store_full_solution = False
        mpc.settings.nlpsol_opts = {
            "ipopt.print_level": 0,
            "ipopt.sb": "yes",
            "print_time": 0,
            "ipopt.tol": 1e-10,
        }
        # Expressions for the MPC must use the variables of the set-up model.
        x, up, v = model.x["x"], model.x["up"], model.u["v"]
        u = up + D @ v
        e = x - ca.DM(pb["x_ref"])
        Qm = ca.DM(np.diag(pb["Q"]))
        Rs = ca.DM(np.diag(pb["R"] * rate**2))
        mpc.set_objective(mterm=e.T @ Qm @ e, lterm=e.T @ Qm @ e + v.T @ Rs @ v)
        mpc.bounds["lower", "_u", "v"] = -np.ones(nu)
        mpc.bounds["upper", "_u", "v"] = np.ones(nu)
        mpc.set_nl_cons("u_max", u, ub=pb["u_max"])
        mpc.set_nl_cons("u_min", -u, ub=-pb["u_min"])
        mpc.setup()
        self.mpc, self.nu, self.rate = mpc, nu, rate
        self.started = False
        self.last_success = True

    def step(self, x: np.ndarray, u_prev: np.ndarray) -> np.ndarray:
        z = np.concatenate([x, u_prev])[:, None]
        if not self.started:
            self.mpc.x0 = z
            self.mpc.set_initial_guess()
            self.started = True
        v = np.asarray(self.mpc.make_step(z)).reshape(-1)
        stats = self.mpc.solver_stats
        self.last_success = bool(stats.get("success", True))
        return u_prev + self.rate * v


def shared_sequence(pb: dict[str, Any], Np: int, K: int) -> tuple[np.ndarray, np.ndarray]:
    """(x_k, u_{k−1}) for k < K from auvlab's exact LinearMPC driving the linear model."""
    ref = auvlab_linear(pb, Np, "daqp")
    x = np.empty((pb["F"].shape[0], K))
    up = np.empty((pb["G"].shape[1], K))
    xk, uk = pb["x0"].copy(), pb["u0"].copy()
    for k in range(K):
        x[:, k], up[:, k] = xk, uk
        u_new, _ = ref.step(xk, uk)
        xk = pb["F"] @ xk + pb["G"] @ u_new + pb["h"]
        uk = u_new
    return x, up


def bench_horizon(pb: dict[str, Any], Np: int, K: int) -> dict[str, Any]:
    from auvlab.paper import PaperScenario

    x, up = shared_sequence(pb, Np, K)
    exact = auvlab_linear(pb, Np, "daqp")
    lin = auvlab_linear(pb, Np)
    full = PaperScenario().controller(Np)
    u_full = pb["u0_full"].copy()
    methods: dict[str, Any] = {"auvlab LinearMPC.step": lin}
    skipped: dict[str, str] = {}
    try:
        methods["python-control optimal (SLSQP)"] = ControlOptimal(pb, Np)
    except Exception as exc:  # report, do not fail the whole benchmark
        skipped["python-control optimal"] = f"{type(exc).__name__}: {exc}"
    try:
        t0 = time.perf_counter()
        methods["do-mpc (IPOPT)"] = DoMPC(pb, Np)
        setup_dompc = time.perf_counter() - t0
    except ImportError as exc:
        skipped["do-mpc"] = f"not installed ({exc}); `.venv/bin/pip install do-mpc`"
        setup_dompc = float("nan")
    names = [*methods, "auvlab MPCController.step (nonlinear, re-linearized)"]
    times: dict[str, list[float]] = {n: [] for n in names}
    err: dict[str, list[float]] = {n: [] for n in methods}
    fails: dict[str, int] = {n: 0 for n in methods}
    clock = time.perf_counter
    idx = pb["idx"]
    for k in range(K):
        u_ref, _ = exact.step(x[:, k], up[:, k])
        r = k % len(names)
        for name in names[r:] + names[:r]:
            if name.startswith("auvlab MPCController"):
                u_full[idx] = up[:, k]
                t0 = clock()
                full.step(x[:, k], u_full)
                times[name].append(clock() - t0)
                continue
            m = methods[name]
            t0 = clock()
            out_k = m.step(x[:, k], up[:, k])
            times[name].append(clock() - t0)
            if isinstance(out_k, tuple):  # auvlab: (u, StepInfo)
                u_arr, ok = out_k[0], bool(out_k[1].success)
            else:
                u_arr, ok = out_k, m.last_success
            fails[name] += not ok
            err[name].append(float(np.max(np.abs(u_arr - u_ref) / pb["rate"])))
    out: dict[str, Any] = {"K": K, "skipped": skipped, "do_mpc_setup_s": setup_dompc}
    base = C.median(times["auvlab LinearMPC.step"][1:])
    out["methods"] = {}
    for n in names:
        t = times[n][1:]  # the first call of each includes one-off setup
        out["methods"][n] = {
            "median_s": C.median(t),
            "max_s": max(t) if t else float("nan"),
            "ratio_to_auvlab_linear": C.median(t) / base,
            "first_move_err_max": max(err[n]) if err.get(n) else float("nan"),
            "first_move_err_median": C.median(err[n]) if err.get(n) else float("nan"),
            "failures": fails.get(n, 0),
        }
    return out


def section(results: dict[int, dict[str, Any]]) -> C.Section:
    blocks, goals = [], []
    goal_rows: list[tuple[str, str, bool]] = []
    for Np, r in results.items():
        rows = []
        for n, s in r["methods"].items():
            rows.append(
                [
                    n,
                    C.fmt_time(s["median_s"]),
                    C.fmt_time(s["max_s"]),
                    f"{s['ratio_to_auvlab_linear']:.1f}×",
                    C.fmt_err(s["first_move_err_max"]),
                    C.fmt_err(s["first_move_err_median"]),
                    s["failures"],
                ]
            )
        blocks.append(
            f"**Np = {Np}** — {r['K']} steps (the first call of each method, which includes "
            "its one-off setup, is left out of the medians)"
            + (
                f"; do-mpc's model + MPC setup took {C.fmt_time(r['do_mpc_setup_s'])}"
                if np.isfinite(r["do_mpc_setup_s"])
                else ""
            )
            + ".\n\n"
            + C.table(
                [
                    "method",
                    "median per step",
                    "max",
                    "time / auvlab LinearMPC",
                    "first move max err",
                    "median err",
                    "not converged",
                ],
                rows,
            )
        )
        for what, why in r["skipped"].items():
            blocks.append(f"*{what} skipped*: {why}")
        m = r["methods"]
        lin = m["auvlab LinearMPC.step"]["median_s"]
        agree = {
            n: s["first_move_err_max"] for n, s in m.items() if np.isfinite(s["first_move_err_max"])
        }
        goals.append(
            f"- Np = {Np}: agreement of the first move with the exact answer (max over the "
            "steps, fraction of the rate limit): "
            + ", ".join(f"{n} {C.fmt_err(e)}" for n, e in agree.items())
        )
        if "python-control optimal (SLSQP)" in m:
            ratio = m["python-control optimal (SLSQP)"]["median_s"] / lin
            goals.append(
                f"- Np = {Np}: control.optimal / auvlab = {ratio:.0f}× (goal ≥ 100×: "
                f"{C.goal(ratio >= 100)})"
            )
            goal_rows.append(
                (f"≥ 100× faster than control.optimal, Np = {Np}", f"{ratio:.0f}×", ratio >= 100)
            )
        if "do-mpc (IPOPT)" in m:
            ratio = m["do-mpc (IPOPT)"]["median_s"] / lin
            goals.append(
                f"- Np = {Np}: do-mpc / auvlab = {ratio:.1f}× (goal > 1×: {C.goal(ratio > 1)})"
            )
            goal_rows.append((f"faster than do-mpc, Np = {Np}", f"{ratio:.1f}×", ratio > 1))
    body = (
        "The same linear MPC problem (see `bench_alternatives.py`'s docstring: the AUV "
        "linearized and discretized at the paper's initial condition, the paper's Q, R, input "
        "and rate limits, Nc = Np, no state bounds), solved at the same states by each method "
        "in one run, interleaved. Errors are |u_k − u_k(exact)| / rate limit, the exact answer "
        "being auvlab's LinearMPC with DAQP. *not converged* = the method's own failure flag.\n\n"
        + "\n\n".join(blocks)
        + "\n\nGoals:\n\n"
        + "\n".join(goals)
    )
    sec = C.Section("alternatives", "Against python-control and do-mpc", body, results)
    sec.goals = goal_rows
    return sec


def run(quick: bool = False) -> list[C.Section]:
    # control.optimal's step grows fast with Np (SLSQP on finite-difference gradients of a
    # shooting simulation), so the longer horizons get fewer steps.
    steps = {10: 6} if quick else {10: 30, 20: 12, 40: 5}
    t0 = time.perf_counter()
    pb = problem()
    results = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for Np, K in steps.items():
            results[Np] = bench_horizon(pb, Np, K)
    sec = section(results)
    sec.seconds = time.perf_counter() - t0
    return [sec]


if __name__ == "__main__":
    C.run_alone(__doc__, run)
