"""Lines of code in a package: per module and in total, without docstrings, comments or blanks.

Run ``python scripts/count_loc.py [PACKAGE_DIR] [--base REV]`` (``make loc`` does). A line counts
if a token of code starts or continues on it (a multi-line expression or string counts every line
it spans) and it is not part of a docstring: a statement that is only a string, as :mod:`ast`
finds it (module, class and function docstrings, and attribute docstrings).

With ``--base REV`` the same count is made on the package as it was at the git revision ``REV``
(extracted with ``git archive`` into a temporary directory) and the table shows both columns and
the difference, module by module.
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


def main(argv: list[str] | None = None) -> int:
    """Print the table; the exit status is 0."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("package", nargs="?", default="auvlab", type=Path)
    parser.add_argument("--base", metavar="REV", help="compare against this git revision")
    args = parser.parse_args(argv)
    now = count(args.package)
    if args.base is None:
        for name, n in now.items():
            print(f"{n:7d}  {name}")
        print(f"{sum(now.values()):7d}  total ({len(now)} modules)")
        return 0
    base = count_at(args.base, args.package)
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
