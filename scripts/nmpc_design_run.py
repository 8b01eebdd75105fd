"""Write the nonlinear-MPC closed loop that notebook 11 compares with the linear design.

The nonlinear MPC (``auvlab.nonlinear.NonlinearMPC``, IPOPT on the 12-state model) of exercise
11's reference design (Bryson's weights, Np = 80, Nc = 10), run for 120 s from the paper's start,
takes minutes — too long for a notebook that nbval re-runs. This script runs it once and stores
the trajectory; the notebook reads the file and says so::

    .venv/bin/python scripts/nmpc_design_run.py            # writes notebooks/data/nmpc_design.npz

The file holds ``t`` (N+1,), ``x`` (12, N+1), ``u`` (5, N), ``cost`` (N,) (the NLP objective of
each step), ``status`` (N,) (the solver status of each step), ``step_s`` (N,) (the wall time of
each step) and ``design`` (the design as JSON).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

import auvlab as auv
from auvlab.grading.keys import ex11
from auvlab.nonlinear import NonlinearMPC

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "notebooks" / "data" / "nmpc_design.npz"


def main(argv: list[str] | None = None) -> int:
    """Run the loop and write the file; return 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT, help=f"output file (default {OUT})")
    parser.add_argument("--t-final", type=float, default=120.0, help="simulated time [s]")
    args = parser.parse_args(argv)
    design = ex11.design()
    scenario = auv.paper.PaperScenario(t_final=args.t_final)
    nmpc = NonlinearMPC.from_controller(ex11.controller(design, scenario))
    x0, u0 = scenario.initial_condition()
    start = time.perf_counter()
    result = auv.simulate_closed_loop(nmpc, x0, u0, args.t_final, progress=True, label="NMPC")
    print(f"{len(result.info)} steps in {time.perf_counter() - start:.0f} s")
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(
        args.out,
        t=result.t,
        x=result.x,
        u=result.u,
        cost=np.array([i.cost for i in result.info]),
        status=np.array([i.status for i in result.info]),
        step_s=np.array([i.timings["total"] for i in result.info]),
        design=json.dumps(design, sort_keys=True),
    )
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
