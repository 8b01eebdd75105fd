"""The import contract of auvlab: layers, no cycles, no private names across modules.

Run ``python scripts/check_layers.py [PACKAGE_DIR]`` (``make lint`` does); it prints one line per
violation and exits 1 if there is any. Every import statement counts, at module level or inside
a function (a lazy import is still a dependency), except those under ``if TYPE_CHECKING:``.

Rules
-----
1. **Layers.** A module may import modules of its own layer's package subtree and of lower layers
   only (:data:`LAYERS`, lowest first; modules on one line are independent siblings). Modules not
   listed (``exceptions``, the private helpers ``_validation``) are the foundation: anyone may
   import them and they import nothing of the package. The package root (``__init__``) is above
   every layer.
2. **Sub-layers.** Inside a subpackage listed in :data:`SUBLAYERS` the same rule holds between its
   modules.
3. **No cycles** in the import graph of the package's modules.
4. **No private names across modules**: ``from .x import _name`` is an error unless ``_name`` is a
   module (a private module or subpackage may be imported; its private names may not).
"""

from __future__ import annotations

import ast
import sys
from collections.abc import Iterator
from pathlib import Path

PACKAGE = "auvlab"

LAYERS: list[list[str]] = [
    ["conventions"],
    ["kinematics"],
    ["rigid_body"],
    ["vehicles"],
    ["dynamics"],
    ["_fast"],
    ["disturbances", "model", "linearization"],
    ["discretization"],
    ["prediction", "estimation"],
    ["mpc"],
    ["simulate"],
    ["plotting"],
    ["paper"],
    ["nonlinear"],
    ["design"],
    ["grading"],
    ["cli"],
]
"""The layers of ``auvlab``, lowest first (the old module paths ``auvlab.qp``, ... are aliases the
package root installs, not modules); ``grading`` stands apart (:data:`APART`)."""

APART = {"grading"}
"""Modules that may import only the foundation (the grader does not depend on the course)..."""

APART_EXCEPT = ("grading.keys",)
"""... except the answer keys of the exercises' understanding parts, which build on the course
(as their layer, above ``paper``, allows)."""

ANSWER_KEYS = f"{PACKAGE}.grading.keys"
"""The answer keys of the exercises' understanding parts: like the exercises, they sit above the
whole library (they compute answers with it), so the layer rules do not apply to what they import;
nothing below ``grading`` may import them (the ordinary layer rule)."""

FOUNDATION = {"exceptions", "_validation", "_version", "_output"}
"""Modules anyone may import; they import nothing of the package but each other."""

SUBLAYERS: dict[str, list[list[str]]] = {
    "mpc": [
        ["problem", "target", "terminal", "threads"],
        ["qp"],
        ["solvers", "penalty"],
        ["info"],
        ["horizon"],
        ["controller"],
        ["offset_free"],
    ],
    "mpc.solvers": [["polish"], ["proxqp", "exact", "crosscheck"], ["solver"]],
    "nonlinear": [["backend"], ["model"], ["controller"], ["time_optimal"]],
    "design": [["metrics"], ["baselines", "ltv", "tuned"], ["montecarlo"], ["compare"]],
}
"""Layers inside subpackages (names relative to the subpackage)."""


def modules(root: Path) -> dict[str, Path]:
    """Dotted module name (``auvlab.mpc.qp``; a package is its ``__init__``) -> file."""
    out = {}
    for path in sorted(root.rglob("*.py")):
        parts = list(path.relative_to(root.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        out[".".join(parts)] = path
    return out


def _type_checking_lines(tree: ast.AST) -> set[int]:
    lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            for sub in node.body:
                lines.update(range(sub.lineno, (sub.end_lineno or sub.lineno) + 1))
    return lines


def imports(name: str, path: Path, known: set[str]) -> Iterator[tuple[int, str, str | None]]:
    """(line, imported module, imported name or None) for each package import in a module."""
    tree = ast.parse(path.read_text(), str(path))
    skip = _type_checking_lines(tree)
    is_pkg = path.name == "__init__.py"
    for node in ast.walk(tree):
        if getattr(node, "lineno", 0) in skip:
            continue
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == PACKAGE:
                    yield node.lineno, alias.name, None
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = name.split(".") if is_pkg else name.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if mod.split(".")[0] != PACKAGE:
                continue
            for alias in node.names:
                sub = f"{mod}.{alias.name}"
                if sub in known:  # `from . import x`: the submodule x
                    yield node.lineno, sub, None
                else:
                    yield node.lineno, mod, alias.name


def _rank(name: str, within: str, layers: list[list[str]]) -> tuple[int, str] | None:
    """(layer index, top name) of module ``name`` in the layers of package ``within``."""
    rel = name[len(within) + 1 :].split(".") if name.startswith(within + ".") else None
    if not rel:
        return None
    for i, layer in enumerate(layers):
        if rel[0] in layer:
            return i, rel[0]
    return None


def check(root: Path) -> list[str]:
    """Every violation of the contract in the package at ``root``, as printable lines."""
    mods = modules(root)
    known = set(mods)
    graph: dict[str, set[str]] = {m: set() for m in mods}
    errors: list[str] = []
    contracts = [(PACKAGE, LAYERS)] + [(f"{PACKAGE}.{k}", v) for k, v in SUBLAYERS.items()]
    listed = FOUNDATION | {m for layer in LAYERS for m in layer}
    for name in mods:
        top = [*name.split("."), ""][1]
        if top and top not in listed:
            errors.append(f"{mods[name].relative_to(root.parent)}: {name} is in no layer")
    for name, path in mods.items():
        where = f"{path.relative_to(root.parent)}"
        for line, target, imported in imports(name, path, known):
            target_mod = target if target in known else None
            if target_mod is None:  # `import auvlab.x.y` of a name, resolve upward
                parts = target.split(".")
                while parts and ".".join(parts) not in known:
                    parts.pop()
                target_mod = ".".join(parts)
            if target_mod != name:
                graph[name].add(target_mod)
            if imported and imported.startswith("_") and not imported.startswith("__"):
                if target_mod != name:
                    errors.append(
                        f"{where}:{line}: private name {imported} imported from {target_mod}"
                    )
            errors.extend(_layer_errors(name, target_mod, where, line, contracts))
    errors.extend(f"import cycle: {' -> '.join(c)}" for c in _cycles(graph))
    return list(dict.fromkeys(errors))  # one line per violation, in order


def _layer_errors(
    name: str, target: str, where: str, line: int, contracts: list[tuple[str, list[list[str]]]]
) -> Iterator[str]:
    top = PACKAGE
    if name == top or name == ANSWER_KEYS or name.startswith(ANSWER_KEYS + "."):
        return
    keys = any(name.startswith(f"{top}.{k}") for k in APART_EXCEPT)
    base_src, base_dst = name.split(".")[1], [*target.split("."), ""][1]
    if target == top and not keys:
        yield f"{where}:{line}: imports the package root {top} (it is above every layer)"
        return
    if base_src in FOUNDATION and base_dst not in FOUNDATION:
        yield f"{where}:{line}: foundation module {name} imports {target}"
        return
    if target == top:
        return
    if base_src in APART and not keys and base_dst not in FOUNDATION | {base_src}:
        yield f"{where}:{line}: {name} stands apart but imports {target}"
        return
    for within, layers in contracts:
        src, dst = _rank(name, within, layers), _rank(target, within, layers)
        if src is None or dst is None or src[1] == dst[1]:
            continue
        if dst[0] >= src[0]:
            how = "a higher layer" if dst[0] > src[0] else "a sibling of its layer"
            yield f"{where}:{line}: {name} imports {target}, {how}"


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan), each as a loop."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append([*sorted(comp), sorted(comp)[0]])

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def main(argv: list[str]) -> int:
    """Check the package directory ``argv[0]`` (default: ``auvlab`` next to this script)."""
    root = Path(argv[0]) if argv else Path(__file__).resolve().parent.parent / PACKAGE
    errors = check(root.resolve())
    for line in errors:
        print(line)
    print(f"import contract: {len(errors)} violation(s) in {root}")
    return 1 if errors else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
