"""The ``auvlab`` command line: ``auvlab grade ...`` (and ``auvlab paper ...``).

Subcommands are registered by one ``_add_<name>_parser(subparsers)`` function each, which adds
its parser and sets ``func`` (a callable ``(args) -> int`` exit status) as a default. ``main``
parses, dispatches, and turns an :class:`~auvlab.exceptions.AuvlabError` into a one-line message
and exit status 2, never a traceback.

Exit status of ``auvlab grade``: 0 graded (any score) with no grading problem; 1 graded with a
grading problem (a missing or misnamed submission, code the static check rejected, a process
left behind) or ``--verify`` found some; 2 wrong usage (unknown exercise, a ``--timeout`` that
is not a finite number > 0, a bad option): nothing graded, no ``results.json``.
Of ``auvlab paper``: 0 done; 2 wrong usage (bad option, an unusable ``--out`` or another run
writing into it); 130 / 143 stopped by SIGINT / SIGTERM (the workers are ended and ``--out`` is
left as it was).

Examples
--------
>>> main(["grade", "ex01", "--reference", "--quiet"])  # doctest: +ELLIPSIS
ex01_kinematics: ... / ... points
0
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Sequence
from typing import Any

from ._version import __version__
from .exceptions import AuvlabError, ConfigurationError

__all__ = ["build_parser", "main"]


def _require(ok: bool, flag: str, expected: str, got: object) -> None:
    """Refuse a flag's value: ConfigurationError "FLAG: expected ..., got ..." unless ``ok``."""
    if not ok:
        raise ConfigurationError(f"{flag}: expected {expected}, got {got}")


def _check_seconds(t_final: float) -> None:
    _require(math.isfinite(t_final) and t_final > 0, "--t-final", "seconds > 0", f"{t_final:g}")


def _check_jobs(jobs: int | None) -> None:
    _require(jobs is None or jobs >= 1, "--jobs", "an integer >= 1", jobs)


# ---------------------------------------------------------------------------------------------
# auvlab grade


def _add_grade_parser(subparsers: Any) -> None:
    from .grading import DEFAULT_TIMEOUT

    p = subparsers.add_parser(
        "grade",
        help="grade an exercise: score table with feedback",
        description=(
            "Grade exercises/exNN_topic/student.py (or --student PATH) against the exercise's "
            "graded tests, in a separate Python process with a per-test time limit, and print "
            "the score table. The exercise is looked up in --exercises-dir, else "
            "$AUVLAB_EXERCISES_DIR, else the current directory and its parents, else beside "
            "the installed package."
        ),
    )
    p.add_argument(
        "exercise",
        nargs="?",
        help="exercise name: ex01, 1 or ex01_kinematics ('all' with --verify or --list)",
    )
    p.add_argument("--student", metavar="PATH", help="the student.py (or its folder) to grade")
    p.add_argument("--json", metavar="FILE", help="also write Gradescope's results.json to FILE")
    p.add_argument("--exercises-dir", metavar="DIR", help="folder holding the exNN_* folders")
    p.add_argument(
        "--timeout",
        type=float,
        default=DEFAULT_TIMEOUT,
        metavar="S",
        help=f"per-test time limit in seconds (default {DEFAULT_TIMEOUT:g})",
    )
    mode = p.add_mutually_exclusive_group()
    mode.add_argument(
        "--reference",
        action="store_true",
        help="grade the library's answers instead of a student.py (must be full marks)",
    )
    mode.add_argument(
        "--verify",
        action="store_true",
        help="run the honesty checks of the exercise (reference, stub, mutants, signatures)",
    )
    mode.add_argument("--list", action="store_true", help="list the exercises and exit")
    mode.add_argument(
        "--gradescope-zip",
        action="store_true",
        help="write the exercise's Gradescope autograder zip (setup.sh, run_autograder) to -o",
    )
    p.add_argument("-o", "--output", metavar="ZIP", help="where --gradescope-zip writes the zip")
    p.add_argument("-q", "--quiet", action="store_true", help="print only the total")
    p.set_defaults(func=_cmd_grade)


def _cmd_grade(args: argparse.Namespace) -> int:
    from . import grading

    if args.list:
        for ex in grading.list_exercises(args.exercises_dir):
            print(f"{ex.short_name}  {ex.name}  ({ex.path})")
        return 0
    if not args.exercise:
        raise grading.ExerciseNotFoundError(
            "exercise: expected a name such as ex01 (see `auvlab grade --list`), got nothing"
        )
    if args.gradescope_zip:
        from .grading.gradescope import build_zip

        out = build_zip(
            args.exercise,
            args.output or f"{args.exercise}_autograder.zip",
            exercises_dir=args.exercises_dir,
        )
        print(f"wrote {out}")
        return 0
    grading.runner.validate_timeout(args.timeout)
    if args.verify:
        from .grading.honesty import verify

        if args.exercise == "all":
            exercises = grading.list_exercises(args.exercises_dir)
        else:
            exercises = [grading.find_exercise(args.exercise, args.exercises_dir)]
        problems = verify(exercises, timeout=args.timeout)
        for name, found in problems.items():
            print(f"{name}: {'ok' if not found else f'{len(found)} problem(s)'}")
            for problem in found:
                print(f"  - {problem}")
        return 1 if any(problems.values()) else 0
    if args.reference and args.student:
        raise AuvlabError("--reference and --student: expected one of them, got both")
    report = grading.grade(
        args.exercise,
        grading.REFERENCE if args.reference else args.student,
        exercises_dir=args.exercises_dir,
        timeout=args.timeout,
        json_path=args.json,
    )
    if args.quiet:
        print(f"{report.exercise}: {report.score:g} / {report.max_score:g} points")
    else:
        print(report.table())
    if args.json:
        print(f"wrote {args.json}", file=sys.stderr)
    return 1 if report.problems else 0


# ---------------------------------------------------------------------------------------------
# auvlab paper


def _add_paper_parser(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "paper",
        help="reproduce the paper's closed loop: Figs. 3-7, trajectories and a summary",
        description=(
            "Simulate the paper's constrained MPC speed controller on the nonlinear vehicle for "
            "each horizon (defaults: auvlab.paper.PaperScenario) and write DIR/fig3_speed.png ... "
            "fig7_depth.png, DIR/trajectory_Np{N}.csv and DIR/summary.json, then print a summary "
            "table."
        ),
    )
    p.add_argument("--out", metavar="DIR", default="results", help="output folder (results)")
    p.add_argument(
        "--horizons", metavar="N", type=int, nargs="+", help="prediction horizons (5 10 20 40)"
    )
    p.add_argument("--t-final", metavar="S", type=float, help="simulated time in s (240)")
    p.add_argument(
        "--nc",
        metavar="N",
        type=int,
        help="control horizon: Nc = min(N, Np) for every horizon (default Nc = Np)",
    )
    p.add_argument(
        "--q-reading",
        choices=("rates+pitch", "literal", "motions_rotations"),
        help="how the paper's six weights map onto the states (rates+pitch)",
    )
    p.add_argument(
        "--vehicle-variant", choices=("corrected", "mss"), help="vehicle model (corrected)"
    )
    p.add_argument(
        "--current",
        metavar=("VX", "VY", "VZ"),
        type=float,
        nargs=3,
        help="constant ocean current over ground in NED (north, east, down) [m/s] (0 0 0)",
    )
    p.add_argument(
        "--sensors",
        choices=("ideal", "noisy"),
        help="state from exact measurements (ideal) or from a DVL, depth sensor and AHRS "
        "through an EKF (noisy)",
    )
    p.add_argument("--seed", metavar="N", type=int, help="seed of the sensor noise (0)")
    p.add_argument(
        "--offset-free",
        action="store_true",
        help="disturbance estimate + steady-state target + the Δu-model terminal cost",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--jobs",
        metavar="J",
        type=int,
        help="horizons simulated in parallel processes (default: one per CPU core; 1 = in turn)",
    )
    p.set_defaults(func=_cmd_paper)


_FLAG_OF_FIELD = {
    "horizons": "--horizons",
    "t_final": "--t-final",
    "q_reading": "--q-reading",
    "vehicle_variant": "--vehicle-variant",
    "current": "--current",
    "sensors": "--sensors",
    "seed": "--seed",
    "control_horizon": "--nc",
}


class _Stopped(BaseException):
    """Raised in the main thread by the SIGINT/SIGTERM handler of ``auvlab paper``."""

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def _paper_scenario(args: argparse.Namespace) -> Any:
    """The scenario of the flags, every value checked (named by its flag) before any run."""
    import dataclasses

    from . import paper

    changes: dict[str, Any] = {}
    if args.horizons is not None:
        bad = [n for n in args.horizons if n < 1]
        _require(not bad, "--horizons", "integers >= 1", bad)
        changes["horizons"] = tuple(args.horizons)
    if args.t_final is not None:
        _check_seconds(args.t_final)
        changes["t_final"] = args.t_final
    if getattr(args, "nc", None) is not None:
        _require(args.nc >= 1, "--nc", "an integer >= 1", args.nc)
        changes["control_horizon"] = args.nc
    if args.q_reading is not None:
        changes["q_reading"] = args.q_reading
    if args.vehicle_variant is not None:
        changes["vehicle_variant"] = args.vehicle_variant
    if getattr(args, "current", None) is not None:
        bad = [c for c in args.current if not math.isfinite(c)]
        _require(not bad, "--current", "finite speeds in m/s", bad)
        changes["current"] = tuple(args.current)
    if getattr(args, "sensors", None) is not None:
        changes["sensors"] = args.sensors
    if getattr(args, "seed", None) is not None:
        _require(args.seed >= 0, "--seed", "an integer >= 0", args.seed)
        changes["seed"] = args.seed
    if getattr(args, "offset_free", False):
        changes["offset_free"] = True
    _check_jobs(args.jobs)
    try:
        return dataclasses.replace(paper.PaperScenario(), **changes)
    except ConfigurationError as exc:
        field, sep, rest = str(exc).partition(":")
        if sep and field in _FLAG_OF_FIELD:
            raise type(exc)(f"{_FLAG_OF_FIELD[field]}:{rest}") from None
        raise


def _cmd_paper(args: argparse.Namespace) -> int:
    import functools
    import importlib
    import signal

    from . import paper
    from ._output import OutputLock, check_output_dir

    # everything that can be checked is checked before the first step is simulated
    scenario = _paper_scenario(args)
    out = check_output_dir(args.out, "--out")
    stop_signals = (signal.SIGINT, signal.SIGTERM)

    def on_signal(signum: int, frame: Any) -> None:
        for s in stop_signals:  # a second signal must not interrupt the clean-up
            signal.signal(s, signal.SIG_IGN)
        raise _Stopped(signum)

    try:
        previous = {s: signal.signal(s, on_signal) for s in stop_signals}
    except ValueError:  # not the main thread: leave the signals alone
        previous = {}
    try:
        with OutputLock(out, "--out"):
            # the figures' imports (pyplot, about half a second) on a core the workers left free
            pyplot = functools.partial(importlib.import_module, "matplotlib.pyplot")
            result = paper.run(
                scenario, progress=not args.no_progress, jobs=args.jobs, while_waiting=pyplot
            )
            written = paper.write_outputs(result, out)
    except (_Stopped, KeyboardInterrupt) as exc:
        signum = exc.signum if isinstance(exc, _Stopped) else signal.SIGINT
        name = signal.Signals(signum).name
        print(
            f"auvlab paper: stopped by {name}; workers ended, {args.out} left as it was",
            file=sys.stderr,
        )
        return 128 + int(signum)
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)
    print(result.table())
    print(f"wrote {len(written)} files to {out}{os.sep}")
    failures = sum(s["qp_failures"] for s in result.summary.values())
    if failures:
        print(f"note: {failures} QP failures (fallback applied; see summary.json)")
    return 0


# ---------------------------------------------------------------------------------------------
# auvlab compare


def _add_compare_parser(subparsers: Any) -> None:
    p = subparsers.add_parser(
        "compare",
        help="every controller on the paper's step against the time-optimal limit",
        description=(
            "Simulate the paper's MPC (Np = 40), the tuned MPC, the LTV MPC, the nonlinear MPC, "
            "the PI, LQR-clipped and unconstrained-MPC-clipped baselines on the paper's step, "
            "in parallel, compute the time-optimal limit, and write DIR/comparison.json, "
            "DIR/comparison.csv, the figures DIR/compare_*.png and the trajectories, then print "
            "a table (auvlab.design.compare)."
        ),
    )
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument("--t-final", metavar="S", type=float, help="simulated time in s (240)")
    p.add_argument(
        "--current",
        metavar=("VX", "VY", "VZ"),
        type=float,
        nargs=3,
        help="constant ocean current over ground in NED (north, east, down) [m/s] (0 0 0)",
    )
    p.add_argument("--jobs", metavar="J", type=int, help="parallel tasks (one per CPU core)")
    p.add_argument("--no-progress", action="store_true", help="no progress lines")
    p.set_defaults(func=_cmd_compare)


def _cmd_compare(args: argparse.Namespace) -> int:
    from ._output import OutputLock, check_output_dir
    from .design.compare import run_comparison, write_comparison

    if args.t_final is not None:
        _check_seconds(args.t_final)
    finite = args.current is None or all(math.isfinite(c) for c in args.current)
    _require(finite, "--current", "finite speeds in m/s", args.current)
    _check_jobs(args.jobs)
    out = check_output_dir(args.out, "--out")
    with OutputLock(out, "--out"):
        comp = run_comparison(
            t_final=args.t_final, current=args.current, jobs=args.jobs,
            progress=not args.no_progress,
        )  # fmt: skip
        written = write_comparison(comp, out)
    print(comp.table())
    print(f"wall time {comp.wall_s:.1f} s with {comp.jobs} parallel tasks")
    print(f"wrote {len(written)} files to {out}{os.sep}")
    failed = [n for n, e in comp.entries.items() if "error" in e]
    return 1 if failed else 0


# ---------------------------------------------------------------------------------------------
# auvlab montecarlo


def _add_montecarlo_parser(subparsers: Any) -> None:
    from .design.montecarlo import CONTROLLERS, DEFAULT_MONTE_CARLO

    p = subparsers.add_parser(
        "montecarlo",
        help="robustness: every controller on randomly mismatched plants",
        description=(
            "Run the paper's speed step with each controller on N plants drawn at random (the "
            "MSS vehicle variant, ±20 %% on added mass and drag, a random current; "
            "auvlab.design.montecarlo) and write DIR/montecarlo.json (summary per controller "
            "and every run) and DIR/montecarlo_runs.csv, then print the summary."
        ),
    )
    p.add_argument("--out", metavar="DIR", required=True, help="output folder")
    p.add_argument("--runs", metavar="N", type=int, default=200, help="plants drawn (200)")
    p.add_argument(
        "--first-run", metavar="K", type=int, default=0, help="index of the first run (0)"
    )
    p.add_argument("--jobs", metavar="J", type=int, help="worker processes (one per core)")
    p.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="run on dask.distributed: 'local' (a LocalCluster of J workers) or a scheduler "
        "address such as tcp://host:8786",
    )
    p.add_argument("--t-final", metavar="S", type=float, default=120.0, help="run length (120)")
    p.add_argument("--seed", metavar="S", type=int, default=0, help="seed of the draws (0)")
    p.add_argument(
        "--controllers",
        metavar="NAME",
        nargs="+",
        choices=sorted(CONTROLLERS),
        default=list(DEFAULT_MONTE_CARLO),
        help=f"controllers (default: {' '.join(DEFAULT_MONTE_CARLO)})",
    )
    p.add_argument("--no-progress", action="store_true", help="no progress lines")
    p.set_defaults(func=_cmd_montecarlo)


def _cmd_montecarlo(args: argparse.Namespace) -> int:
    from ._output import OutputLock, check_output_dir
    from .design.montecarlo import run_monte_carlo, write_monte_carlo

    _require(args.runs >= 1, "--runs", "an integer >= 1", args.runs)
    _check_jobs(args.jobs)
    _check_seconds(args.t_final)
    _require(args.seed >= 0, "--seed", "an integer >= 0", args.seed)
    _require(args.first_run >= 0, "--first-run", "an integer >= 0", args.first_run)
    out = check_output_dir(args.out, "--out")
    with OutputLock(out, "--out"):
        result = run_monte_carlo(
            runs=args.runs, first_run=args.first_run, controllers=args.controllers,
            t_final=args.t_final, seed=args.seed, jobs=args.jobs, dask=args.dask,
            progress=not args.no_progress,
        )  # fmt: skip
        written = write_monte_carlo(result, out)
    print(result.table())
    print(f"{result.runs} runs in {result.wall_s:.0f} s ({result.backend})")
    print(f"wrote {len(written)} files to {out}{os.sep}")
    return 0


# ---------------------------------------------------------------------------------------------


def build_parser() -> argparse.ArgumentParser:
    """The ``auvlab`` argument parser with every subcommand."""
    parser = argparse.ArgumentParser(
        prog="auvlab",
        description="auvlab: constrained MPC speed control of a 6-DOF AUV, as a course.",
    )
    parser.add_argument("--version", action="version", version=f"auvlab {__version__}")
    subparsers = parser.add_subparsers(dest="command", metavar="COMMAND")
    _add_paper_parser(subparsers)
    _add_grade_parser(subparsers)
    _add_montecarlo_parser(subparsers)
    _add_compare_parser(subparsers)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``auvlab`` command; return its exit status.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    status : int
        0 success, 1 a problem in the run, 2 wrong usage.
    """
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help()
        return 2
    try:
        return int(args.func(args))
    except AuvlabError as exc:
        print(f"auvlab {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
