"""Lines of code in a package: per module and in total, without docstrings, comments or blanks.

Run ``python scripts/count_loc.py [PACKAGE_DIR] [--base REV]`` (``make loc`` does). A line counts
if a token of code starts or continues on it (a multi-line expression or string counts every line
it spans) and it is not part of a docstring: a statement that is only a string, as :mod:`ast`
finds it (module, class and function docstrings, and attribute docstrings).

With ``--base REV`` the same count is made on the package as it was at the git revision ``REV``
(extracted with ``git archive`` into a temporary directory) and the table shows both columns and
the difference, module by module.

With ``--base 4781bc6 --scope`` (``make loc-scope``) the table compares the code that existed at
4781bc6 (the revision before the restructure into ``auvlab.mpc`` and ``auvlab._fast``) with the
modules that hold it now: :data:`SUCCESSORS` maps each group of old modules to its successors
(whole modules, with everything added to them since, features included), :data:`OUTSIDE` lists
the modules that are new features and says which. The check is strict: a module that is in
neither list, or an old module without a group, is an error, so a new module has to be placed
before the number can be read.
"""

from __future__ import annotations

import argparse
import ast
import io
import subprocess
import sys
import tarfile
import tempfile
import tokenize
from pathlib import Path

_NOT_CODE = {
    tokenize.COMMENT,
    tokenize.NL,
    tokenize.NEWLINE,
    tokenize.INDENT,
    tokenize.DEDENT,
    tokenize.ENDMARKER,
}


def docstring_lines(tree: ast.AST) -> set[int]:
    """The line numbers of every docstring in a parsed module.

    A docstring is a statement that is only a string: the one opening a module, class or function,
    and the attribute docstrings that follow an assignment (as Sphinx reads them).
    """
    lines: set[int] = set()
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Expr)
            and isinstance(node.value, ast.Constant)
            and isinstance(node.value.value, str)
        ):
            lines.update(range(node.lineno, (node.end_lineno or node.lineno) + 1))
    return lines


def code_lines(source: str) -> int:
    """The number of code lines of one module's source."""
    skip = docstring_lines(ast.parse(source))
    lines: set[int] = set()
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type not in _NOT_CODE:
            lines.update(range(tok.start[0], tok.end[0] + 1))
    return len(lines - skip)


def count(package: Path) -> dict[str, int]:
    """Module path (relative to the package's parent) -> code lines, for every ``.py`` file."""
    return {
        path.relative_to(package.parent).as_posix(): code_lines(path.read_text())
        for path in sorted(package.rglob("*.py"))
    }


def count_at(rev: str, package: Path) -> dict[str, int]:
    """The same count for the package as it was at the git revision ``rev``."""
    top = subprocess.run(
        ["git", "rev-parse", "--show-toplevel"],
        cwd=package, capture_output=True, text=True, check=True,
    ).stdout.strip()  # fmt: skip
    rel = package.resolve().relative_to(Path(top).resolve()).as_posix()
    archive = subprocess.run(
        ["git", "archive", "--format=tar", rev, rel], cwd=top, capture_output=True, check=True
    ).stdout
    with tempfile.TemporaryDirectory() as tmp:
        with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
            tar.extractall(tmp, filter="data")
        return count(Path(tmp) / rel)


_GRADING = (
    "grading/__init__.py grading/_common.py grading/assertions.py grading/exercises.py"
    " grading/honesty.py grading/mutation.py grading/plugin.py grading/report.py grading/runner.py"
)

# Old modules (at 4781bc6) -> the modules holding their code now, each a space-separated list. A
# successor counts whole: code added to it later for a feature (an option of the controller, a
# check of the CLI) is in.
SUCCESSORS: dict[str, tuple[str, str]] = {
    "package root": ("__init__.py", "__init__.py _version.py"),
    "validation": ("_validation.py", "_validation.py"),
    "conventions": ("conventions.py", "conventions.py"),
    "exceptions": ("exceptions.py", "exceptions.py"),
    "kinematics": ("kinematics.py", "kinematics.py"),
    "rigid body": ("rigid_body.py", "rigid_body.py"),
    "vehicles": (
        "vehicles/__init__.py vehicles/_npsauv_data.py vehicles/npsauv.py",
        "vehicles/__init__.py vehicles/_npsauv_data.py vehicles/npsauv.py",
    ),
    "dynamics (readable f and its fast evaluator)": (
        "dynamics.py",
        "dynamics.py _fast/__init__.py _fast/model.py _fast/compiled.py",
    ),
    "ocean current": ("disturbances.py", "disturbances.py _fast/current.py"),
    "Jacobian and linearization": (
        "jacobian.py linearize.py",
        "linearization.py _fast/jacobian.py",
    ),
    "model": ("model.py", "model.py"),
    "discretization": ("discretize.py", "discretization.py"),
    "prediction": ("prediction.py", "prediction.py"),
    "QP and MPC": (
        "mpc.py mpc_arguments.py qp.py qp_builder.py qp_polish.py qp_solver.py receding_horizon.py",
        "mpc/__init__.py mpc/problem.py mpc/qp.py mpc/horizon.py mpc/controller.py mpc/info.py"
        " mpc/solvers/__init__.py mpc/solvers/solver.py mpc/solvers/proxqp.py"
        " mpc/solvers/exact.py mpc/solvers/polish.py mpc/solvers/crosscheck.py",
    ),
    "simulation": ("simulate.py", "simulate.py"),
    "paper scenario": ("paper.py", "paper.py"),
    "plotting": ("plotting.py", "plotting.py"),
    "command line": ("cli.py", "cli.py"),
    "grading": (_GRADING, _GRADING),
}

# Modules (or folders, ending in "/") that are new features, not successors of old code.
OUTSIDE: dict[str, str] = {
    "design/": "controller design: baselines, LTV and tuned MPC, compare, Monte Carlo (#17)",
    "nonlinear/": "CasADi model, nonlinear MPC and the time-optimal floor (#17)",
    "estimation/": "sensor model, EKF and disturbance model of offset-free tracking (#16)",
    "mpc/target.py": "steady-state target calculation of offset-free tracking (#16)",
    "mpc/terminal.py": 'DARE terminal cost of the Δu-augmented model, P="lqr" (#16)',
    "mpc/offset_free.py": "OffsetFreeController = sensors + EKF + MPC (#16)",
    "mpc/penalty.py": "run-time check of the exact-penalty condition of the per-output slacks",
    "mpc/threads.py": "one BLAS thread per controller step (#19)",
    "_output.py": "checked --out folder, its lock and atomic swap, strict JSON of auvlab paper",
    "grading/gradescope.py": "Gradescope package builder and runner",
    "grading/keys/": "answer keys of the exercise parts added after 4781bc6 (ex01-ex11)",
    "grading/proxy.py": "isolated grading: the objects that cross into the worker",
    "grading/sandbox.py": "isolated grading: the disposable worker per test",
    "grading/wire.py": "isolated grading: results crossing as data",
    "grading/static_check.py": "isolated grading: static check of a submission",
}


def _outside(module: str) -> bool:
    return any(module == k or (k.endswith("/") and module.startswith(k)) for k in OUTSIDE)


def scope_table(base: dict[str, int], now: dict[str, int], package: str) -> list[str]:
    """Lines of the scope table: per group of :data:`SUCCESSORS` the old and the current count.

    Raises
    ------
    SystemExit
        A current module in neither :data:`SUCCESSORS` nor :data:`OUTSIDE`, an old module in no
        group, or a listed module that does not exist.
    """
    pre = f"{package}/"
    olds = {pre + m for g in SUCCESSORS.values() for m in g[0].split()}
    news = {pre + m for g in SUCCESSORS.values() for m in g[1].split()}
    problems = [f"old module in no group: {m}" for m in sorted(base.keys() - olds)]
    problems += [f"listed old module missing at the base: {m}" for m in sorted(olds - base.keys())]
    problems += [f"listed successor missing now: {m}" for m in sorted(news - now.keys())]
    problems += [
        f"module neither a successor nor outside the scope: {m}"
        for m in sorted(now.keys() - news)
        if not _outside(m.removeprefix(pre))
    ]
    if problems:
        raise SystemExit("count_loc --scope:\n  " + "\n  ".join(problems))
    rows = [f"{'base':>7}  {'now':>7}  {'diff':>6}  group (old modules -> successors)"]
    tb = tn = 0
    for group, (old, new) in SUCCESSORS.items():
        b = sum(base[pre + m] for m in old.split())
        n = sum(now[pre + m] for m in new.split())
        tb, tn = tb + b, tn + n
        rows.append(f"{b:7d}  {n:7d}  {n - b:+6d}  {group}")
    rows.append(f"{tb:7d}  {tn:7d}  {tn - tb:+6d}  the code that existed at the base, now")
    out = sum(v for m, v in now.items() if _outside(m.removeprefix(pre)))
    rows.append(f"{'':7}  {out:7d}  {'':6}  outside the scope (new features, OUTSIDE)")
    return rows


def main(argv: list[str] | None = None) -> int:
    """Print the table; the exit status is 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("package", nargs="?", default="auvlab", type=Path)
    parser.add_argument("--base", metavar="REV", help="compare against this git revision")
    parser.add_argument(
        "--scope", action="store_true", help="with --base: old modules -> successors (SUCCESSORS)"
    )
    args = parser.parse_args(argv)
    now = count(args.package)
    if args.base is None:
        for name, n in now.items():
            print(f"{n:7d}  {name}")
        print(f"{sum(now.values()):7d}  total ({len(now)} modules)")
        return 0
    if args.scope and args.base is None:
        parser.error("--scope needs --base REV")
    base = count_at(args.base, args.package)
    if args.scope:
        print("\n".join(scope_table(base, now, args.package.resolve().name)))
        return 0
    print(f"{args.base[:10]:>7}  {'now':>7}  {'diff':>6}  module")
    for name in sorted(base.keys() | now.keys()):
        b, n = base.get(name), now.get(name)
        cells = (str(b) if b is not None else "-", str(n) if n is not None else "-")
        print(f"{cells[0]:>7}  {cells[1]:>7}  {(n or 0) - (b or 0):+6d}  {name}")
    tb, tn = sum(base.values()), sum(now.values())
    print(f"{tb:7d}  {tn:7d}  {tn - tb:+6d}  total ({len(base)} -> {len(now)} modules)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
