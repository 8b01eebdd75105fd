"""The static check of a submission: what ``student.py`` may import and use.

Run by the grader on every submission (not on the reference or the mutants) before any of its
code runs. A finding is a *grading problem*: it is listed in the report, and every test of an
affected function scores 0 with the finding as its message. A finding at module level affects
every function; one inside a function affects that function and every function that calls it.

A submission may import (see exercises/README.md):

- the modules of :data:`ALLOWED_MODULES` (numpy, scipy, control, math and a few of the standard
  library's pure helpers), in any form;
- from ``auvlab``, exactly the names the exercise's own ``student.py`` imports as given (e.g.
  ``from auvlab.kinematics import rotation_zyx`` in ex01) — nothing else of the library, which is
  the answer key.

It may not use ``__import__``, ``eval``, ``exec``, ``compile``, ``globals``, ``locals``,
``vars``, ``open``, ``breakpoint``, ``input``; ``getattr``/``setattr``/``delattr``/``hasattr``
and ``operator.attrgetter``/``methodcaller`` with a name that is not a plain string literal (or
is a dunder, or a system module's name), or as a value (``functools.reduce(getattr, ...)``);
double-underscore attributes (``f.__globals__``, ``x.__class__``, ...) other than ``__init__``,
``__name__``, ``__doc__`` and ``__post_init__``, nor such names as text (``'__globals__'``);
what is not a module's public API (an allow-list by omission): names with a leading underscore
on a module (``collections._sys``), the modules an allowed module happens to import
(:data:`NOT_MODULE_API`: ``dataclasses.sys``, ``typing.types``; the names of
:data:`SYSTEM_NAMES` are refused on anything), the same names imported with ``from``, private
submodules (``numpy._core``), and a module used as a value other than ``module.name`` (which
would hide it from these rules).

The check is one layer: the worker also keeps the answers out of reach at run time
(:mod:`.sandbox`).

Examples
--------
>>> stub = "from auvlab.kinematics import rotation_zyx\\n"
>>> answer = "from auvlab.kinematics import skew\\ndef skew2(a):\\n    return skew(a)\\n"
>>> found = check_submission(answer, stub)
>>> sorted(found)
['*']
>>> check_submission("import numpy as np\\ndef f(a):\\n    return np.asarray(a)\\n", stub)
{}
"""

from __future__ import annotations

import ast
import re

__all__ = [
    "ALLOWED_MODULES",
    "FORBIDDEN_CALLS",
    "NOT_MODULE_API",
    "STDLIB_ALLOWED",
    "SYSTEM_NAMES",
    "check_submission",
    "given_imports",
]

ALLOWED_MODULES = frozenset(
    {
        "__future__",
        "numpy",
        "scipy",
        "control",
        "math",
        "cmath",
        "functools",
        "itertools",
        "collections",
        "dataclasses",
        "typing",
        "numbers",
        "warnings",
        "abc",
        "enum",
        "fractions",
        "decimal",
        "operator",
        "copy",
        "statistics",
        "time",
        "random",
    }
)
"""Top-level modules a submission may import (with their submodules)."""

STDLIB_ALLOWED = ALLOWED_MODULES - {"numpy", "scipy", "control"}
"""The allowed modules of the standard library (light: imported before any worker starts)."""

FORBIDDEN_CALLS = frozenset(
    {
        "__import__",
        "eval",
        "exec",
        "compile",
        "globals",
        "locals",
        "vars",
        "open",
        "breakpoint",
        "input",
        "memoryview",
    }
)
"""Built-in names a submission may not use."""

_DYNAMIC_ATTR = frozenset({"getattr", "setattr", "delattr", "hasattr"})
_DYNAMIC_GETTERS = frozenset({"attrgetter", "methodcaller"})
_DUNDER_OK = frozenset({"__init__", "__name__", "__doc__", "__post_init__"})
_DUNDER_TEXT_OK = _DUNDER_OK | {"__main__"}
_DUNDER_RE = re.compile(r"__[A-Za-z0-9_]*[A-Za-z0-9]__")

SYSTEM_NAMES = frozenset(
    {
        "bltns",
        "builtins",
        "code",
        "codeop",
        "ctypes",
        "ctypeslib",
        "distutils",
        "doctest",
        "f2py",
        "gc",
        "importlib",
        "inspect",
        "marshal",
        "os",
        "pathlib",
        "pdb",
        "pickle",
        "posix",
        "pydoc",
        "runpy",
        "shutil",
        "socket",
        "subprocess",
        "sys",
        "timeit",
    }
)
"""Attribute names a submission may not read on anything: the standard library's system
modules (and those that run strings as code), which the allowed modules happen to import
(``dataclasses.sys``, ``enum.bltns``, ``control.statesp.sys``, ...)."""

NOT_MODULE_API = SYSTEM_NAMES | frozenset(
    {
        "angle_helper",
        "argparse",
        "bisect",
        "charset_normalizer",
        "codecs",
        "contextlib",
        "copyreg",
        "fileinput",
        "io",
        "keyword",
        "logging",
        "matplotlib",
        "mpl",
        "platform",
        "plt",
        "pprint",
        "re",
        "stdlib_re",
        "string",
        "struct",
        "sysconfig",
        "tempfile",
        "textwrap",
        "threading",
        "types",
        "weakref",
    }
)
"""Attribute names a submission may not read on a module: :data:`SYSTEM_NAMES` and every other
module outside the allowed ones that an allowed module exposes as an attribute
(``dataclasses.re``, ``typing.types``, ...). Attributes with a leading underscore are refused on
modules too (``collections._sys``, ``random._os``)."""

_SUBMODULES_OK = frozenset({"scipy.io"})
"""Allowed modules whose dotted name ends in a name of :data:`NOT_MODULE_API`."""


def given_imports(stub_source: str) -> tuple[set[str], set[tuple[str, str]]]:
    """What the exercise's own ``student.py`` imports from auvlab: (modules, (module, name))."""
    modules: set[str] = set()
    names: set[tuple[str, str]] = set()
    for node in ast.walk(ast.parse(stub_source)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "auvlab":
                    modules.add(alias.name)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            if node.module.split(".")[0] == "auvlab":
                for alias in node.names:
                    names.add((node.module, alias.name))
    return modules, names


def _private_or_system(module: str, name: str) -> bool:
    """Whether ``module.name`` is not part of ``module``'s public API (see NOT_MODULE_API)."""
    if f"{module}.{name}" in _SUBMODULES_OK:
        return False
    return name.startswith("_") or name in NOT_MODULE_API


def _import_findings(
    node: ast.Import | ast.ImportFrom, modules: set[str], names: set[tuple[str, str]]
) -> list[str]:
    out = []
    line = node.lineno
    if isinstance(node, ast.Import):
        for alias in node.names:
            root = alias.name.split(".")[0]
            if root == "auvlab":
                if alias.name not in modules:
                    out.append(
                        f"line {line}: `import {alias.name}`: a submission may import from "
                        "auvlab only what student.py imports as given (the library is the "
                        "answer key)"
                    )
            elif root not in ALLOWED_MODULES:
                out.append(f"line {line}: `import {alias.name}`: {root} is not allowed")
            elif any(part.startswith("_") for part in alias.name.split(".")[1:]):
                out.append(
                    f"line {line}: `import {alias.name}`: a private module (leading underscore) "
                    "is not allowed"
                )
        return out
    if node.level:
        return [f"line {line}: a relative import is not allowed in student.py"]
    module = node.module or ""
    root = module.split(".")[0]
    if root == "auvlab":
        for alias in node.names:
            if (module, alias.name) not in names:
                out.append(
                    f"line {line}: `from {module} import {alias.name}`: a submission may "
                    "import from auvlab only what student.py imports as given (the library "
                    "is the answer key)"
                )
    elif root not in ALLOWED_MODULES:
        out.append(f"line {line}: `from {module} import ...`: {root} is not allowed")
    elif root != "__future__":
        if any(part.startswith("_") for part in module.split(".")[1:]):
            out.append(
                f"line {line}: `from {module} import ...`: a private module (leading "
                "underscore) is not allowed"
            )
        for alias in node.names:
            if alias.name != "*" and _private_or_system(module, alias.name):
                out.append(
                    f"line {line}: `from {module} import {alias.name}`: {alias.name} is not "
                    f"part of {module}'s public API (a private name or a system module)"
                )
    return out


class _Modules:
    """What names of a submission hold modules (or may: ``from numpy import linalg``)."""

    def __init__(self, tree: ast.AST) -> None:
        self.certain: dict[str, str] = {}  # `import x.y as z`: z -> "x.y"; `import x.y`: x -> x
        self.rooted: dict[str, str] = {}  # also `from m import n` (n -> "m.n") and aliases
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    if alias.asname:
                        self.certain[alias.asname] = alias.name
                    else:
                        top = alias.name.split(".")[0]
                        self.certain[top] = top
            elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
                for alias in node.names:
                    self.rooted[alias.asname or alias.name] = f"{node.module}.{alias.name}"
        self.rooted.update(self.certain)
        # names assigned from a module (or an attribute of one) are treated like it
        for _ in range(8):
            before = len(self.rooted)
            for node in ast.walk(tree):
                targets: list[ast.expr] = []
                value: ast.expr | None = None
                if isinstance(node, ast.Assign):
                    targets, value = node.targets, node.value
                elif isinstance(node, ast.AnnAssign | ast.NamedExpr):
                    targets, value = [node.target], node.value
                if value is None:
                    continue
                dotted = self.dotted(value)
                for target in targets:
                    if isinstance(target, ast.Name) and dotted is not None:
                        if target.id not in self.rooted:
                            self.rooted[target.id] = dotted
                        if isinstance(value, ast.Name) and value.id in self.certain:
                            self.certain.setdefault(target.id, dotted)
            if len(self.rooted) == before:
                break

    def dotted(self, node: ast.expr) -> str | None:
        """``np.linalg`` -> ``"numpy.linalg"`` when the chain starts at a module name."""
        parts: list[str] = []
        while isinstance(node, ast.Attribute):
            parts.append(node.attr)
            node = node.value
        if isinstance(node, ast.Name) and node.id in self.rooted:
            return ".".join([self.rooted[node.id], *reversed(parts)])
        return None


def _dunder_in(text: str) -> str | None:
    for match in _DUNDER_RE.finditer(text):
        if match.group(0) not in _DUNDER_TEXT_OK:
            return match.group(0)
    return None


class _Finder(ast.NodeVisitor):
    def __init__(
        self,
        modules: set[str],
        names: set[tuple[str, str]],
        aliases: _Modules | None = None,
        parents: dict[int, ast.AST] | None = None,
    ) -> None:
        self.modules = modules
        self.names = names
        self.aliases = aliases or _Modules(ast.Module(body=[], type_ignores=[]))
        self.parents = parents or {}
        self.called: set[int] = set()
        self.found: list[str] = []

    def visit_Import(self, node: ast.Import) -> None:
        self.found += _import_findings(node, self.modules, self.names)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        self.found += _import_findings(node, self.modules, self.names)

    def visit_Constant(self, node: ast.Constant) -> None:
        if isinstance(node.value, str):
            dunder = _dunder_in(node.value)
            if dunder:
                self.found.append(
                    f"line {node.lineno}: the string {dunder!r}: double-underscore names are "
                    "not allowed in student.py, also as text"
                )

    def visit_Name(self, node: ast.Name) -> None:
        if node.id in FORBIDDEN_CALLS:
            self.found.append(f"line {node.lineno}: `{node.id}` is not allowed in student.py")
        elif node.id.startswith("__") and node.id.endswith("__") and node.id not in _DUNDER_OK:
            self.found.append(f"line {node.lineno}: `{node.id}` is not allowed in student.py")
        elif node.id in _DYNAMIC_ATTR | _DYNAMIC_GETTERS and id(node) not in self.called:
            self.found.append(
                f"line {node.lineno}: `{node.id}` may only be called (with a plain attribute "
                "name) in student.py, not used as a value"
            )
        elif node.id in self.aliases.certain and isinstance(node.ctx, ast.Load):
            parent = self.parents.get(id(node))
            used_as_module = isinstance(parent, ast.Attribute) or (
                isinstance(parent, ast.Assign | ast.AnnAssign) and parent.value is node
            )
            if not used_as_module:
                self.found.append(
                    f"line {node.lineno}: the module `{node.id}` may only be used as "
                    f"`{node.id}.name` in student.py (not passed around as a value)"
                )

    def visit_Attribute(self, node: ast.Attribute) -> None:
        attr = node.attr
        dotted = self.aliases.dotted(node.value)
        if attr.startswith("__") and attr.endswith("__") and attr not in _DUNDER_OK:
            self.found.append(
                f"line {node.lineno}: `.{attr}`: double-underscore attributes are not allowed "
                "in student.py"
            )
        elif (attr in SYSTEM_NAMES or (dotted is not None and attr in NOT_MODULE_API)) and not (
            dotted is not None and f"{dotted}.{attr}" in _SUBMODULES_OK
        ):
            self.found.append(
                f"line {node.lineno}: `.{attr}` is not allowed in student.py (not part of a "
                "module's public API)"
            )
        elif attr.startswith("_") and dotted is not None:
            self.found.append(
                f"line {node.lineno}: `{dotted}.{attr}`: private attributes of a module "
                "(leading underscore) are not allowed in student.py"
            )
        elif attr in _DYNAMIC_GETTERS and id(node) not in self.called:
            self.found.append(
                f"line {node.lineno}: `{attr}` may only be called (with plain attribute names) "
                "in student.py, not used as a value"
            )
        self.generic_visit(node)

    def visit_Call(self, node: ast.Call) -> None:
        func = node.func
        name = (
            func.id
            if isinstance(func, ast.Name)
            else func.attr
            if isinstance(func, ast.Attribute)
            else None
        )
        if name in _DYNAMIC_ATTR and isinstance(func, ast.Name):
            self.called.add(id(func))
            args: list[ast.expr | None] = [node.args[1] if len(node.args) > 1 else None]
            self._check_names(node, name, args)
        elif name in _DYNAMIC_GETTERS:
            self.called.add(id(func))
            given: list[ast.expr | None] = list(
                node.args[:1] if name == "methodcaller" else node.args
            )
            self._check_names(node, name, given or [None])
            if node.keywords and name == "attrgetter":
                self._check_names(node, name, [None])
        self.generic_visit(node)

    def _check_names(self, node: ast.Call, func: str, args: list[ast.expr | None]) -> None:
        for arg in args:
            ok = isinstance(arg, ast.Constant) and isinstance(arg.value, str)
            if ok:
                parts = arg.value.split(".")  # type: ignore[union-attr]
                ok = not any(p.startswith("__") or p in NOT_MODULE_API for p in parts) and (
                    func in _DYNAMIC_GETTERS or len(parts) == 1
                )
            if not ok:
                self.found.append(
                    f"line {node.lineno}: `{func}` with a computed, dunder or system attribute "
                    "name is not allowed in student.py"
                )
                return


def check_submission(source: str, stub_source: str) -> dict[str, list[str]]:
    """Findings of the static check, per affected top-level function (``"*"``: all of them).

    Parameters
    ----------
    source : str
        The submitted ``student.py``.
    stub_source : str
        The exercise's own ``student.py`` (what it imports as given is allowed).

    Returns
    -------
    findings : dict of str to list of str
        Empty when the submission is fine. A syntax error is not a finding (importing the
        module reports it).
    """
    try:
        tree = ast.parse(source)
    except (SyntaxError, ValueError):
        return {}
    modules, names = given_imports(stub_source)
    aliases = _Modules(tree)
    parents = {
        id(child): parent for parent in ast.walk(tree) for child in ast.iter_child_nodes(parent)
    }
    own: dict[str, list[str]] = {}
    calls: dict[str, set[str]] = {}
    top: list[str] = []
    defs = {
        n.name: n
        for n in tree.body
        if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef)
    }
    for node in tree.body:
        finder = _Finder(modules, names, aliases, parents)
        finder.visit(node)
        if node in defs.values():
            name = node.name  # type: ignore[attr-defined]
            own[name] = finder.found
            calls[name] = {
                n.id for n in ast.walk(node) if isinstance(n, ast.Name) and n.id in defs
            } - {name}
        else:
            top += finder.found
    out: dict[str, list[str]] = {}
    if top:
        out["*"] = top
    for name in defs:
        seen, stack, found = {name}, [name], []
        while stack:
            cur = stack.pop()
            found += [f if cur == name else f"{f} (in {cur}, which {name} uses)" for f in own[cur]]
            for nxt in calls.get(cur, ()):
                if nxt not in seen:
                    seen.add(nxt)
                    stack.append(nxt)
        if found:
            out[name] = found
    return out
