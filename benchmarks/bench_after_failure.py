"""The QP after a ProxQP failure: the cold route, a workspace seeded by the fallback, ProxQP cold.

The controllers' solver (``default_solver("proxsuite")``: ProxQP within 30 × 10 iterations,
DAQP then quadprog as fallbacks, DAQP for the QPs without a ProxQP workspace) is run on the
paper's closed loop with the weight readings where ProxQP fails often (the exact penalty of the
soft depth bound active: 'literal' at Np = 10 and 20, 'motions_rotations' at Np = 10; 240 s,
960 steps each), three times, in the same process, differing only in what follows a failure:

- *cold route* (auvlab): the failure drops the workspace, so the next QP is answered by DAQP,
  which seeds a new workspace (the first ProxQP answer from it always polished);
- *fallback seeds*: the fallback's exact answer to the failed QP seeds the workspace at once,
  so ProxQP itself tries the next QP;
- *ProxQP cold*: the next QP runs ProxQP from scratch within the budget (auvlab before the cold
  route covered failures).

Reported per loop: the routes that answered (ProxQP, cold route, fallback), ProxQP's iterations
in all, the QP time (CPU time of this process, so that other jobs on the machine count
less) in all and its largest single QP, and the worst first move against DAQP
solving every captured QP again (in units of the per-step rate limit; 1e-6 is the controllers'
tolerance), with each variant's QP time over the cold route's.

Run alone: ``python benchmarks/bench_after_failure.py [--quick]`` (about 5 minutes on 2 cores;
quick: 45 s of each loop); writes ``benchmarks/RESULTS_after_failure.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time

import _common as C
import numpy as np
from threadpoolctl import threadpool_limits

import auvlab.paper as paper
from auvlab.mpc.solvers import QPSolver
from auvlab.simulate import simulate_closed_loop

LOOPS = (("literal", 10), ("literal", 20), ("motions_rotations", 10))


VARIANTS = ("cold route", "fallback seeds", "ProxQP cold")


class Recording(QPSolver):
    """The controllers' solver, timing every QP, with what follows a failure set by ``variant``."""

    def __init__(self, variant: str) -> None:
        super().__init__(
            max_iter=30, max_iter_in=10, fallback=("daqp", "quadprog"), cold_start="daqp"
        )
        self.variant = variant
        self.log: list = []
        self._failed: set = set()  # sizes whose last ProxQP solve failed ("ProxQP cold")

    def _exact(self, qp, name, *, seed):
        # the cold route is the first exact call of a solve that began without a workspace
        cold, self._cold_pending = self._cold_pending, False
        return super()._exact(qp, name, seed=seed or (not cold and self.variant == VARIANTS[1]))

    def solve(self, qp):
        t0 = time.process_time()
        key = self._proxqp._key(qp)
        from_scratch = self.variant == VARIANTS[2] and key in self._failed
        self._cold_pending = self._proxqp.is_fresh(qp) and not from_scratch
        saved = self.cold_start
        self.cold_start = None if from_scratch else saved  # no cold route: ProxQP from scratch
        res = super().solve(qp)
        self.cold_start = saved
        failed = res.route == "fallback" or (res.route == "proxsuite" and not res.success)
        (self._failed.add if failed else self._failed.discard)(key)
        self.log.append((qp, res, time.process_time() - t0))
        return res


def run(q_reading: str, Np: int, t_final: float, variant: str) -> dict:
    """One loop with the recording solver; its routes, iterations, times and worst move."""
    sc = dataclasses.replace(paper.PaperScenario(), q_reading=q_reading)
    mpc = sc.controller(Np)
    mpc.solver = Recording(variant)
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
            runs = {v: run(q_reading, Np, t_final, v) for v in VARIANTS}
            rows.append((q_reading, Np, runs))
            print(q_reading, Np, runs, file=sys.stderr, flush=True)
    lines = [
        "# The QP after a ProxQP failure: cold route, fallback seeds, ProxQP cold",
        "",
        f"`python benchmarks/bench_after_failure.py{' --quick' if args.quick else ''}` "
        f"({t_final:.0f} s loops, one BLAS thread, the three variants in the same run; the "
        "first is auvlab's).",
        "",
        "| loop | after a failure | ProxQP / cold route / fallback | ProxQP iterations "
        "| QP CPU time [ms] | largest QP [ms] | worst first move vs DAQP | ratio to cold route |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for q_reading, Np, runs in rows:
        base = runs[VARIANTS[0]]["qp_ms"]
        for name, r in runs.items():
            rt = r["routes"]
            lines.append(
                f"| {q_reading}, Np = {Np} | {name} | {rt['proxsuite']} / {rt['cold_start']} / "
                f"{rt['fallback']} | {r['prox_iterations']} | {r['qp_ms']:.0f} | "
                f"{r['qp_max_ms']:.1f} | {r['worst']:.1e} | {r['qp_ms'] / base:.2f} |"
            )
    return C.write_report("RESULTS_after_failure", lines, args.quick)


if __name__ == "__main__":
    raise SystemExit(main())
