"""Every horizon, cold and warm: auvlab's step against the lean floor and CVXPY + Clarabel.

Two tables, each at Np = 10, 20, 40, 80, 160 with Nc = Np and with Nc = 10:

* **closed loop** — the paper's loop is run once with auvlab's controller; its states and inputs
  (x_k, u_{k−1}) are then replayed, step by step in rotating order, through three candidates:
  a fresh ``PaperScenario().controller(Np, Nc)`` (warm from its own previous step, the first
  step cold, as in the loop), the **lean floor** and **CVXPY + Clarabel**. Medians, the largest
  step (the first one included), the ratios, the share of QPs each solver route of auvlab
  answered, and the largest difference of the first move from auvlab's in units of the rate
  limit.
* **cold start** — the first step of a fresh controller, a step right after ``reset()`` and
  steps at independent states of the loop taken in random order, each after a ``reset()`` (no
  warm start at all): auvlab, the lean floor (its QP solved by DAQP, cold) and CVXPY + Clarabel.

The lean floor is what a minimal hand-written step costs on the same data: the same vehicle
Jacobian, one ``scipy.linalg.expm`` of the augmented matrix, a prediction by the powers F^i and
one gather of the step-response blocks, the Hessian by one matrix product over the weighted rows,
the constraint rows by the builder's precomputed index arrays, and the best QP solver called
directly: two lean candidates, one with ProxQP warm at the controller's settings (the same
tolerances, duality-gap tolerance and dense backend as auvlab's workspaces; the warm start
shifted one sample where auvlab's is, ``proxqp.shifts``; DAQP answers the first QP and seeds the
workspace, and answers a failure; an answer polished where auvlab's ``polish="auto"`` polishes
it), one with DAQP; the floor takes the faster median. (Until this version the lean ProxQP
stopped at ProxSuite's default duality gap, 1e-4: a third fewer iterations than auvlab's
workspaces at Np = 10 and 20, and first moves up to 1.5e-6 of the rate limit off.) CVXPY +
Clarabel gets the same condensed QP (the lean data), as a DPP problem compiled once per horizon
(the Hessian through its Cholesky factor as a parameter), Clarabel at tight tolerances; its step
is the lean data, the Cholesky factor and ``problem.solve``.

Every candidate's whole step is timed as one call, wall clock and CPU time of the thread
(:class:`Clock`); medians and ratios are of the CPU time. (An earlier version timed the lean
floor as a sum of medians of its separately timed pieces: at a load of 13 on two cores a 2 ms
step was preempted in most calls and a 0.5 ms piece in few, so auvlab's median carried ~10 ms of
waiting that the floor's did not.)
CVXPY is not one of auvlab's dependencies: without it, its columns are skipped with a message.

Run alone: ``python benchmarks/bench_horizons.py [--quick]``.
"""

from __future__ import annotations

import time
from typing import Any

import _common as C
import numpy as np

CASES = [
    (10, 10),
    (20, 20),
    (40, 40),
    (80, 80),
    (160, 160),
    (20, 10),
    (40, 10),
    (80, 10),
    (160, 10),
]
TARGET_MAX_STEP = 0.050
TARGET_FLOOR_RATIO = 1.2
TARGET_CVXPY_SPEEDUP = 5.0
TARGET_PROXSUITE_SHARE = 0.95


def _cvxpy() -> Any:
    try:
        import cvxpy
    except ImportError:
        return None
    return cvxpy


class Lean:
    """The lean floor for one controller: its own data path, then ProxQP and DAQP directly."""

    def __init__(self, ctrl: Any) -> None:
        import proxsuite

        self.ctrl = ctrl
        self.b = ctrl.builder
        self.pq = proxsuite.proxqp
        self.ws: Any = None
        self.seeded = False
        b = self.b
        self.nx, self.nu, self.Np, self.Nc = b.nx, b.nu, b.Np, b.Nc
        i = np.arange(self.Np)[:, None, None, None]
        a = np.arange(self.nx)[None, :, None, None]
        j = np.arange(self.Nc)[None, None, :, None]
        c = np.arange(self.nu)[None, None, None, :]
        idx = ((i - j) * self.nx + a) * self.nu + c
        self.gather = np.where(i >= j, idx, self.Np * self.nx * self.nu).reshape(
            self.Np * self.nx, self.Nc * self.nu
        )
        self.W = b._W if b._W is not None else None
        self.ref = ctrl.horizon._ref_stacked

    def data(self, x: np.ndarray, up: np.ndarray) -> Any:
        """The condensed QP of this step, by the lean path."""
        import scipy.linalg

        from auvlab.mpc import CondensedQP

        ctrl, b = self.ctrl, self.b
        nx, nu, Np = self.nx, self.nu, self.Np
        A, B, d = ctrl.model.linearize(x, up, ctrl._input_idx)
        M = np.zeros((nx + nu + 1, nx + nu + 1))
        M[:nx, :nx], M[:nx, nx : nx + nu], M[:nx, -1] = A, B, d
        E = scipy.linalg.expm(M * ctrl.dt)
        F, G, h = E[:nx, :nx], E[:nx, nx : nx + nu], E[:nx, -1]
        P = np.empty((Np, nx, nx))
        P[0] = np.eye(nx)
        for k in range(1, Np):
            np.matmul(F, P[k - 1], out=P[k])
        Sh = np.cumsum(P, axis=0).reshape(Np * nx, nx)
        Su = Sh @ G
        S = np.append(Su.ravel(), 0.0)[self.gather]
        X_free = (Sh @ h).reshape(Np, nx) + x
        X_free = X_free.reshape(-1)
        u_sel = up[ctrl.input_indices]
        Sf = S[b._w_rows] * b.scale
        E_ = (X_free - self.ref)[b._w_rows]
        WS = Sf * self.W[:, None]
        H = Sf.T @ WS  # the one matrix product
        H.reshape(-1)[:: b.n_du + 1] += b._R_diag
        n, ndu = b.n, b.n_du
        Hqp = np.zeros((n, n))
        np.add(H, H.T, out=Hqp[:ndu, :ndu])
        Hqp.reshape(-1)[ndu * (n + 1) :: n + 1] = b.slack_quadratic
        g = np.empty(n)
        g[:ndu] = 2.0 * (Sf.T @ (E_ * self.W))
        g[ndu:] = b.penalty
        Gm = b._G0.copy()
        b._x_rows.lhs(S, b._x_coef, out=Gm[b._m_u :, :ndu])
        hv = b._rows.rhs(np.concatenate([u_sel, X_free]))
        return CondensedQP(
            P=Hqp, q=g, G=Gm, h=hv, A=None, b=None, lb=b._lb, ub=b._ub, n_du=ndu,
            n_slack=b.n_slack, scale=b.scale, shift=b.shift,
        )  # fmt: skip

    def proxqp(self, qp: Any, seed: Any) -> tuple[np.ndarray, bool]:
        """ProxQP warm at the controller's settings, called directly, as auvlab's solver uses it.

        A new workspace is seeded by DAQP's answer (which is the step's answer); later QPs
        shift the warm start where the controllers do (``proxqp.shifts``), and an answer is
        polished where auvlab's ``polish="auto"`` polishes it (the first after a seed, a duality
        gap above ``polish_gap``), so that both give the same first moves."""
        from auvlab.mpc.solvers.polish import polish
        from auvlab.mpc.solvers.proxqp import PRIMAL_DUAL_MIN_VARIABLES, _shift_results, shifts

        pq, opt = self.pq, self.ctrl.solver
        lo = np.full(qp.G.shape[0], -np.inf)
        if self.ws is None:
            z, _, duals = seed
            if duals is None:
                return np.full(qp.n, np.nan), False
            backend = (
                pq.dense.DenseBackend.PrimalDualLDLT
                if qp.n >= PRIMAL_DUAL_MIN_VARIABLES
                else pq.dense.DenseBackend.Automatic
            )
            ws = pq.dense.QP(qp.n, 0, qp.G.shape[0], True, pq.dense.HessianType.Dense, backend)
            st = ws.settings  # the controller's QPSolver settings, as auvlab's ProxQP sets them
            st.eps_abs, st.eps_rel = opt.eps_abs, 0.0
            st.max_iter, st.max_iter_in = opt.max_iter, opt.max_iter_in
            st.check_duality_gap, st.verbose = opt.check_duality_gap, False
            st.eps_duality_gap_abs = max(0.1 * opt.polish_gap, opt.eps_abs)
            st.eps_primal_inf = st.eps_dual_inf = opt.eps_infeasible
            st.initial_guess = pq.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
            ws.init(qp.P, qp.q, None, None, qp.G, lo, qp.h, qp.lb, qp.ub, False)
            ws.results.x = z.copy()
            ws.results.z = np.concatenate(duals)
            self.ws, self.seeded = ws, True
            return np.asarray(z), True
        if shifts(qp.shift, opt.shift_warm_start):  # shifted where the controllers shift it
            _shift_results(self.ws, None, qp.shift, qp.n)
        self.ws.update(qp.P, qp.q, None, None, qp.G, lo, qp.h, qp.lb, qp.ub, False)
        self.ws.solve()
        info = self.ws.results.info
        ok = info.status.name == "PROXQP_SOLVED"
        z = np.array(self.ws.results.x, dtype=float)
        if ok and (self.seeded or abs(info.duality_gap) > opt.polish_gap):
            lam = np.asarray(self.ws.results.z, dtype=float)
            m = qp.G.shape[0]
            zp = polish(qp, lam[:m], lam[m:])
            ok, z = zp is not None, z if zp is None else zp
        self.seeded = False
        if not ok:
            self.ws = None
        return z, ok


def _daqp(qp: Any) -> np.ndarray:
    return _daqp_dual(qp)[0]


def _daqp_dual(qp: Any) -> Any:
    from auvlab.mpc.solvers.exact import solve_exact_dual

    # DAQP as its API is called, on every row (auvlab's cold route screens rows from
    # exact.SCREEN_MIN_SIZE: bench_screening.py compares the two)
    z, status, duals, _ = solve_exact_dual(qp, "daqp", screen=False)
    return (np.full(qp.n, np.nan) if z is None else z), status, duals


class Cvx:
    """The same condensed QP as a DPP problem, compiled once, solved by Clarabel."""

    def __init__(self, cp: Any, qp: Any) -> None:
        n, m = qp.n, qp.G.shape[0]
        self.cp = cp
        self.z = cp.Variable(n)
        self.L = cp.Parameter((n, n))
        self.q = cp.Parameter(n)
        self.G = cp.Parameter((m, qp.n_du))
        self.h = cp.Parameter(m)
        slack_cols = qp.G[:, qp.n_du :]  # constant: the slack column of the soft rows
        z = self.z
        cons = [self.G @ z[: qp.n_du] + slack_cols @ z[qp.n_du :] <= self.h]
        cons += [z >= qp.lb, z[: qp.n_du] <= qp.ub[: qp.n_du]]
        obj = 0.5 * cp.sum_squares(self.L @ z) + self.q @ z
        self.prob = cp.Problem(cp.Minimize(obj), cons)
        assert self.prob.is_dpp()
        t0 = time.perf_counter()
        self.solve(qp)
        self.compile_s = time.perf_counter() - t0

    def solve(self, qp: Any) -> np.ndarray:
        self.L.value = np.linalg.cholesky(qp.P).T
        self.q.value = qp.q
        self.G.value = qp.G[:, : qp.n_du]
        self.h.value = qp.h
        try:
            self.prob.solve(solver="CLARABEL", tol_gap_abs=1e-10, tol_gap_rel=1e-10, tol_feas=1e-10)
        except Exception:
            return np.full(qp.n, np.nan)
        z = self.z.value
        return np.full(qp.n, np.nan) if z is None else np.asarray(z, dtype=float)


def _loop_states(Np: int, Nc: int, t_final: float) -> tuple[np.ndarray, np.ndarray]:
    from auvlab.paper import PaperScenario
    from auvlab.simulate import simulate_closed_loop

    sc = PaperScenario()
    x0, u0 = sc.initial_condition()
    res = simulate_closed_loop(sc.controller(Np, Nc), x0, u0, t_final, substeps=sc.substeps)
    return res.x[:, : res.u.shape[1]], np.hstack([u0[:, None], res.u[:, :-1]])


def _first(qp: Any, z: np.ndarray) -> np.ndarray:
    return np.asarray(z[: qp.n_du][:2])  # the first move (2 inputs), scaled by the rate limit


class Clock:
    """Wall-clock and this thread's CPU time of each timed call, per candidate.

    Every candidate is timed over one contiguous call (its whole step), never as a sum of
    separately timed pieces: on a loaded machine a preemption lands in a 2 ms interval far more
    often than in a 0.5 ms one, so medians of pieces hide the waits that the median of a whole
    step includes. The CPU time (``time.thread_time``) excludes the waits altogether: the ratios
    are taken from it, the largest steps from the wall clock.
    """

    def __init__(self, *names: str) -> None:
        self.wall: dict[str, list[float]] = {k: [] for k in names}
        self.cpu: dict[str, list[float]] = {k: [] for k in names}

    def __call__(self, name: str, f: Any, *args: Any) -> Any:
        t0, c0 = time.perf_counter(), time.thread_time()
        out = f(*args)
        self.cpu[name].append(time.thread_time() - c0)
        self.wall[name].append(time.perf_counter() - t0)
        return out


def _lean_proxqp(lean: Lean, x: np.ndarray, up: np.ndarray) -> np.ndarray:
    """The lean step with ProxQP warm (DAQP seeds a new workspace, and answers a failure)."""
    qp = lean.data(x, up)
    seed = _daqp_dual(qp) if lean.ws is None else (None, None, None)
    z, ok = lean.proxqp(qp, seed)
    return z if ok else _daqp(qp)


def _lean_daqp(lean: Lean, x: np.ndarray, up: np.ndarray) -> np.ndarray:
    """The lean step with DAQP (cold by nature): DAQP's answer."""
    return _daqp(lean.data(x, up))


def replay(Np: int, Nc: int, X: np.ndarray, U: np.ndarray, cp: Any) -> dict[str, Any]:
    """The loop's states through auvlab, the lean floor (ProxQP, DAQP) and CVXPY, interleaved."""
    from auvlab.paper import PaperScenario

    sc = PaperScenario()
    ctrl = sc.controller(Np, Nc)
    lean_p, lean_d = Lean(sc.controller(Np, Nc)), Lean(sc.controller(Np, Nc))
    cvx = None
    clock = Clock("auvlab", "lean_proxqp", "lean_daqp", "cvx")
    err = {"lean": 0.0, "cvx": 0.0}
    routes: dict[str, int] = {}
    captured: list[Any] = []
    real = ctrl.solver.solve

    def capture(qp: Any) -> Any:
        res = real(qp)
        captured.append((qp, res))
        return res

    def cvx_step(x: np.ndarray, up: np.ndarray) -> np.ndarray:
        return cvx.solve(lean_d.data(x, up))

    ctrl.solver.solve = capture
    order = ["auvlab", "lean_proxqp", "lean_daqp", "cvx"]
    for k in range(X.shape[1]):
        x, up = X[:, k], U[:, k]
        r = k % len(order)
        for who in order[r:] + order[:r]:
            if who == "auvlab":
                _, info = clock("auvlab", ctrl.step, x, up)
                routes[info.qp_route] = routes.get(info.qp_route, 0) + 1
            elif who == "lean_proxqp":
                z_p = clock(who, _lean_proxqp, lean_p, x, up)
            elif who == "lean_daqp":
                z_lean = clock(who, _lean_daqp, lean_d, x, up)
            elif cp is not None:
                if cvx is None:
                    cvx = Cvx(cp, lean_d.data(x, up))  # compiled once, not timed
                z_c = clock("cvx", cvx_step, x, up)
        qp_a, res_a = captured[-1]
        za = _first(qp_a, res_a.z)
        for z in (z_lean, z_p):  # both lean candidates
            err["lean"] = max(err["lean"], float(np.max(np.abs(_first(qp_a, z) - za))))
        if cp is not None:
            err["cvx"] = max(err["cvx"], float(np.max(np.abs(_first(qp_a, z_c) - za))))
    return {
        "clock": clock,
        "err": err,
        "routes": routes,
        "cvx_compile_s": None if cvx is None else cvx.compile_s,
    }


def cold(Np: int, X: np.ndarray, U: np.ndarray, cp: Any, n_states: int) -> dict[str, Any]:
    """First step, after reset, and independent states (each after a reset)."""
    from auvlab.paper import PaperScenario

    sc = PaperScenario()
    wall = time.perf_counter
    out: dict[str, Any] = {}
    ctrl = sc.controller(Np)
    t0 = wall()
    ctrl.step(X[:, 0], U[:, 0])
    out["first"] = wall() - t0
    mid = X.shape[1] // 2
    ctrl.step(X[:, mid - 1], U[:, mid - 1])
    ctrl.reset()
    t0 = wall()
    ctrl.step(X[:, mid], U[:, mid])
    out["after_reset"] = wall() - t0
    rng = np.random.default_rng(Np)
    ks = rng.choice(X.shape[1], size=min(n_states, X.shape[1]), replace=False)
    lean = Lean(sc.controller(Np))
    cvx = None
    clock = Clock("auvlab", "lean", "cvx")
    err = {"lean": 0.0, "cvx": 0.0}

    def cvx_step(x: np.ndarray, up: np.ndarray) -> np.ndarray:
        return cvx.solve(lean.data(x, up))

    order = ["auvlab", "lean", "cvx"]
    for i, k in enumerate(ks):
        x, up = X[:, k], U[:, k]
        r = i % 3
        for who in order[r:] + order[:r]:
            if who == "auvlab":
                ctrl.reset()
                _, info = clock("auvlab", ctrl.step, x, up)
                du_a = info.planned_inputs[:, 0] - up[ctrl.input_indices]
            elif who == "lean":
                z_l = clock("lean", _lean_daqp, lean, x, up)
            elif cp is not None:
                if cvx is None:
                    cvx = Cvx(cp, lean.data(x, up))  # compiled once, not timed
                z_c = clock("cvx", cvx_step, x, up)
        rate = lean.b.scale_u
        err["lean"] = max(err["lean"], float(np.max(np.abs(z_l[:2] - du_a / rate))))
        if cp is not None:
            err["cvx"] = max(err["cvx"], float(np.max(np.abs(z_c[:2] - du_a / rate))))
    out.update(clock=clock, err=err)
    return out


def run(quick: bool = False) -> list[C.Section]:
    cp = _cvxpy()
    t_final = 10.0 if quick else 30.0
    cases = CASES
    rows, cold_rows = [], []
    data: dict[str, Any] = {}
    worst_ratio, worst_cvx, worst_share = 0.0, np.inf, 1.0
    # where the floor ratio is worst, and there ProxQP's own share: lean + ProxQP / lean + DAQP
    worst_at, worst_solver, worst_same = "", 0.0, 0.0
    # the largest step (seconds, where): on the loop (its first step and the step after
    # reset() included), and at independent states, each after a reset()
    worst_loop: tuple[float, str] = (0.0, "")
    worst_cold: tuple[float, str] = (0.0, "")
    t_start = time.perf_counter()
    for Np, Nc in cases:
        print(f"[bench] horizons: Np = {Np}, Nc = {Nc}", flush=True)
        X, U = _loop_states(Np, Nc, t_final)
        r = replay(Np, Nc, X, U, cp)
        w, t = r["clock"].wall, r["clock"].cpu  # wall clock, CPU time
        m = {k: C.median(v) for k, v in t.items()}
        auv, floor = m["auvlab"], min(m["lean_proxqp"], m["lean_daqp"])
        floor_w = min(C.median(w["lean_proxqp"]), C.median(w["lean_daqp"]))
        cvx = m["cvx"] if t["cvx"] else float("nan")
        share = r["routes"].get("proxsuite", 0) / max(1, sum(r["routes"].values()))
        mx = max(w["auvlab"])
        worst_loop = max(worst_loop, (mx, f"{Np}/{Nc}"))
        if auv / floor > worst_ratio:
            worst_ratio, worst_at = auv / floor, f"{Np}/{Nc}"
            worst_solver = m["lean_proxqp"] / m["lean_daqp"]
        worst_same = max(worst_same, auv / m["lean_proxqp"])
        worst_share = min(worst_share, share)
        if t["cvx"]:
            worst_cvx = min(worst_cvx, cvx / auv)
        rows.append(
            [
                f"{Np}/{Nc}", C.fmt_ms(auv), C.fmt_ms(C.median(w["auvlab"])), C.fmt_ms(mx),
                C.fmt_ms(w["auvlab"][0]), C.fmt_ms(floor), f"{auv / floor:.2f}",
                f"{C.median(w['auvlab']) / floor_w:.2f}", C.fmt_ms(m["lean_proxqp"]),
                f"{auv / m['lean_proxqp']:.2f}", C.fmt_ms(m["lean_daqp"]), C.fmt_ms(cvx),
                f"{cvx / auv:.1f}" if t["cvx"] else "—",
                f"{100 * share:.1f} % ({r['routes']})", C.fmt_err(r["err"]["lean"]),
                C.fmt_err(r["err"]["cvx"]) if t["cvx"] else "—",
            ]
        )  # fmt: skip
        data[f"{Np}/{Nc}"] = {
            "auvlab_median_cpu_s": auv, "auvlab_median_wall_s": C.median(w["auvlab"]),
            "auvlab_max_s": mx, "auvlab_first_s": w["auvlab"][0], "floor_median_cpu_s": floor,
            "floor_median_wall_s": floor_w, "lean_proxqp_median_cpu_s": m["lean_proxqp"],
            "lean_daqp_median_cpu_s": m["lean_daqp"], "cvx_median_cpu_s": cvx,
            "routes": r["routes"],
            "max_first_move_err": r["err"], "cvx_compile_s": r["cvx_compile_s"],
            "steps": len(t["auvlab"]),
        }  # fmt: skip
        if Nc == Np:
            c = cold(Np, X, U, cp, 8 if quick else 20)
            cw, ct = c["clock"].wall, c["clock"].cpu
            ca, cl = C.median(ct["auvlab"]), C.median(ct["lean"])
            cc = C.median(ct["cvx"]) if ct["cvx"] else float("nan")
            worst_loop = max(
                worst_loop,
                (c["first"], f"{Np}/{Np}, first step"),
                (c["after_reset"], f"{Np}/{Np}, after reset()"),
            )
            worst_cold = max(worst_cold, (max(cw["auvlab"]), f"Np = {Np}"))
            cold_rows.append(
                [
                    Np, C.fmt_ms(c["first"]), C.fmt_ms(c["after_reset"]), C.fmt_ms(ca),
                    C.fmt_ms(max(cw["auvlab"])), C.fmt_ms(cl), f"{ca / cl:.2f}", C.fmt_ms(cc),
                    f"{cc / ca:.1f}" if ct["cvx"] else "—", C.fmt_err(c["err"]["lean"]),
                    C.fmt_err(c["err"]["cvx"]) if ct["cvx"] else "—",
                ]
            )  # fmt: skip
            data[f"cold {Np}"] = {
                "first_s": c["first"], "after_reset_s": c["after_reset"],
                "independent_median_cpu_s": ca, "independent_max_s": max(cw["auvlab"]),
                "lean_median_cpu_s": cl, "cvx_median_cpu_s": cc, "max_first_move_err": c["err"],
            }  # fmt: skip
            if ct["cvx"]:
                worst_cvx = min(worst_cvx, cc / ca)
    note = (
        ""
        if cp is not None
        else "\n\n**CVXPY is not installed**: its columns are skipped (`pip install cvxpy`, or "
        'the bench extra: `pip install -e ".[dev,bench]"`, which `make bench` installs).'
    )
    body = (
        f"The paper's loop ({t_final:g} s per horizon), replayed through each candidate, "
        "interleaved in rotating order (see the module docstring of "
        "`benchmarks/bench_horizons.py` for what each candidate does). Each candidate's whole "
        "step is timed as one call (wall clock and CPU time of the thread); medians and "
        "ratios are of the CPU time (a loaded machine's waits are not the step's), *max* and "
        "*first* (the replay's first step, cold: no previous result) are wall-clock. *floor* "
        "= the faster median of the lean step with ProxQP warm and with DAQP; *wall ratio* "
        "is the same ratio of wall-clock medians; *auvlab / lean + ProxQP* compares steps "
        "that use the same solver at the same settings (auvlab's overhead alone; where DAQP "
        "is the floor, the rest is ProxQP against DAQP); errors are the largest difference of the "
        "first move (of either lean candidate, of CVXPY) from auvlab's, in units of the rate "
        "limit. *routes*: which route of auvlab's solver answered the QPs.\n\n"
        + C.table(
            [
                "Np/Nc",
                "auvlab median CPU [ms]",
                "wall",
                "max (wall)",
                "first (wall)",
                "lean floor",
                "auvlab / floor",
                "wall ratio",
                "lean + ProxQP",
                "auvlab / lean + ProxQP",
                "lean + DAQP",
                "CVXPY+Clarabel",
                "CVXPY / auvlab",
                "ProxSuite share (routes)",
                "err lean",
                "err CVXPY",
            ],
            rows,
        )
        + "\n\n### Cold start\n\nNo warm start: *first* step of a fresh controller, the step "
        "right *after reset()* (mid-run) (wall clock), and steps at independent states of the "
        "loop in random order, each after a `reset()` (auvlab; medians of CPU time, the max "
        "wall-clock), against the lean step with DAQP (cold by nature) and CVXPY + "
        "Clarabel.\n\n"
        + C.table(
            [
                "Np",
                "first step [ms]",
                "after reset",
                "independent median CPU",
                "independent max (wall)",
                "lean + DAQP",
                "auvlab / lean",
                "CVXPY+Clarabel",
                "CVXPY / auvlab",
                "err lean",
                "err CVXPY",
            ],
            cold_rows,
        )
        + note
    )
    sec = C.Section(
        "horizons", "Every horizon: cold start, long horizons, lean floor, CVXPY", body, data
    )
    sec.seconds = time.perf_counter() - t_start
    sec.goals += [
        (
            "no step over 50 ms on the paper's loop at Np = 10…160 (first and after reset() "
            "included)",
            f"max {worst_loop[0] * 1e3:.1f} ms ({worst_loop[1]})",
            worst_loop[0] <= TARGET_MAX_STEP,
        ),
        (
            "no cold step over 50 ms at independent states (each after reset())",
            f"max {worst_cold[0] * 1e3:.1f} ms ({worst_cold[1]})",
            worst_cold[0] <= TARGET_MAX_STEP,
        ),
        (
            "auvlab / lean floor <= 1.2 at every horizon",
            f"worst {worst_ratio:.2f} ({worst_at}; there lean + ProxQP / lean + DAQP = "
            f"{worst_solver:.2f}); auvlab / lean + ProxQP at most {worst_same:.2f}",
            worst_ratio <= TARGET_FLOOR_RATIO,
        ),
        (
            "ProxSuite answers >= 95 % of the loop's QPs",
            f"lowest {100 * worst_share:.1f} %",
            worst_share >= TARGET_PROXSUITE_SHARE,
        ),
    ]
    sec.goals.append(
        (
            "auvlab >= 5x faster than CVXPY + Clarabel",
            f"lowest {worst_cvx:.1f}x"
            if cp is not None
            else 'not measured: CVXPY is not installed (`pip install -e ".[dev,bench]"`)',
            cp is not None and worst_cvx >= TARGET_CVXPY_SPEEDUP,
        )
    )
    return [sec]


if __name__ == "__main__":
    C.run_alone(__doc__, run)
