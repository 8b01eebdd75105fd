"""The QP after a ProxQP failure: a workspace seeded by the fallback's answer, or ProxQP cold.

The controllers' solver (``default_solver("proxsuite")``: ProxQP within 30 × 10 iterations,
DAQP then quadprog as fallbacks, DAQP for cold QPs) is run on the paper's closed loop with the
weight readings where ProxQP fails often (the exact penalty of the soft depth bound active:
'literal' at Np = 10 and 20, 'motions_rotations' at Np = 10; 240 s, 960 steps each), twice, in
the same process:

- *seeded*: auvlab's solver — a fallback's exact answer seeds ProxQP's workspace
  (``ProxQP.seed``), so the next QP is warm again (its first answer always polished);
- *cold after failure*: the same solver with the fallbacks' seeding switched off, so that the
  next QP runs ProxQP from scratch within the budget (the behaviour before the seeding).

Reported per loop: the routes that answered (ProxQP, cold route, fallback), ProxQP's iterations
in all, the QP time in all and its largest single QP, and the worst first move against DAQP
solving every captured QP again (in units of the per-step rate limit; 1e-6 is the controllers'
tolerance). The ratio is the QP time of *cold after failure* over *seeded*.

Run alone: ``python benchmarks/bench_after_failure.py [--quick]`` (about 4 minutes on 2 cores;
quick: 45 s of each loop); writes ``benchmarks/RESULTS_after_failure.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

import numpy as np
from threadpoolctl import threadpool_limits

import auvlab.paper as paper
from auvlab.mpc.solvers import QPSolver
from auvlab.simulate import simulate_closed_loop

HERE = Path(__file__).resolve().parent
LOOPS = (("literal", 10), ("literal", 20), ("motions_rotations", 10))


class Recording(QPSolver):
    """The controllers' solver, timing every QP; ``seed_fallback=False`` is the old route."""

    def __init__(self, seed_fallback: bool) -> None:
        super().__init__(
            max_iter=30, max_iter_in=10, fallback=("daqp", "quadprog"), cold_start="daqp"
        )
        self.seed_fallback = seed_fallback
        self.log: list = []

    def _exact(self, qp, name, *, seed):
        # the cold route is the first exact call of a solve that began without a workspace
        cold = self._cold_pending
        self._cold_pending = False
        return super()._exact(qp, name, seed=seed and (self.seed_fallback or cold))

    def solve(self, qp):
        t0 = time.perf_counter()
        self._cold_pending = self._proxqp is not None and self._proxqp.is_fresh(qp)
        res = super().solve(qp)
        self.log.append((qp, res, time.perf_counter() - t0))
        return res


def run(q_reading: str, Np: int, t_final: float, seed_fallback: bool) -> dict:
    """One loop with the recording solver; its routes, iterations, times and worst move."""
    sc = dataclasses.replace(paper.PaperScenario(), q_reading=q_reading)
    mpc = sc.controller(Np)
    mpc.solver = Recording(seed_fallback)
    x0, u0 = sc.initial_condition()
    res = simulate_closed_loop(mpc, x0, u0, t_final, substeps=sc.substeps)
    daqp, quadprog = QPSolver("daqp"), QPSolver("quadprog")
    worst, routes = 0.0, {"proxsuite": 0, "cold_start": 0, "fallback": 0}
    for qp, r, _ in mpc.solver.log:
        ref = daqp.solve(qp)
        ref = ref if ref.success else quadprog.solve(qp)
        worst = max(worst, float(np.max(np.abs(r.z[:2] - ref.z[:2]))))
        routes[r.route] += 1
    times = np.array([t for *_, t in mpc.solver.log])
    return {
        "routes": routes,
        "prox_iterations": sum(
            r.iterations or 0 for _, r, _ in mpc.solver.log if r.solver == "proxsuite"
        ),
        "qp_ms": 1e3 * float(times.sum()),
        "qp_max_ms": 1e3 * float(times.max()),
        "worst": worst,
        "all_solved": all(i.success for i in res.info),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="45 s of each loop")
    args = ap.parse_args(argv)
    t_final = 45.0 if args.quick else 240.0
    rows = []
    with threadpool_limits(1):
        for q_reading, Np in LOOPS:
            a = run(q_reading, Np, t_final, seed_fallback=True)
            b = run(q_reading, Np, t_final, seed_fallback=False)
            rows.append((q_reading, Np, a, b))
            print(q_reading, Np, a, b, file=sys.stderr, flush=True)
    lines = [
        "# The QP after a ProxQP failure: seeded workspace vs ProxQP cold",
        "",
        f"`python benchmarks/bench_after_failure.py{' --quick' if args.quick else ''}` "
        f"({t_final:.0f} s loops, one BLAS thread, both variants in the same run).",
        "",
        "| loop | variant | ProxQP / cold route / fallback | ProxQP iterations | QP time [ms] "
        "| largest QP [ms] | worst first move vs DAQP | cold/seeded time |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for q_reading, Np, a, b in rows:
        for name, r in (("seeded", a), ("cold after failure", b)):
            ratio = f"{b['qp_ms'] / a['qp_ms']:.2f}" if name == "seeded" else ""
            rt = r["routes"]
            lines.append(
                f"| {q_reading}, Np = {Np} | {name} | {rt['proxsuite']} / {rt['cold_start']} / "
                f"{rt['fallback']} | {r['prox_iterations']} | {r['qp_ms']:.0f} | "
                f"{r['qp_max_ms']:.1f} | {r['worst']:.1e} | {ratio} |"
            )
    out = HERE / ("RESULTS_after_failure-quick.md" if args.quick else "RESULTS_after_failure.md")
    out.write_text("\n".join(lines) + "\n")
    print(out)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
