"""Finding exercises on disk, and the metadata their test files declare.

An exercise is a folder ``exNN_topic/`` inside an ``exercises/`` folder (the repository's, which
students clone)::

    exercises/
      README.md
      conftest.py                  lets ``pytest exercises/exNN_topic`` show plain tracebacks
      ex01_kinematics/
        README.md                  the task
        student.py                 stubs the student fills in (the only file they edit)
        test_ex01_kinematics.py    the graded tests, with ``REFERENCE`` (see below)
        mutants/*.py               plausible wrong answers the tests must catch (for CI)
        data/                      optional files the tests read (copied with the test file)

**Where the exercises are looked up**, first match wins: the ``exercises_dir`` argument (CLI
``--exercises-dir``); the environment variable ``AUVLAB_EXERCISES_DIR``; the current directory
and each of its parents — a directory that *is* an exercises folder (holds ``exNN_*/`` folders),
an exercise folder itself, or one that *contains* ``exercises/``; finally the ``exercises/``
folder beside the installed package (an editable install of the repository).

**The REFERENCE table.** Each graded test file declares, as a literal dict, which library function
is the answer to each stub::

    REFERENCE = {
        "euler_rate_matrix": "auvlab.kinematics:euler_rate_matrix",
        "kinematics_jacobian": "auvlab.kinematics:kinematics_jacobian",
    }

It is read without importing the test file (:func:`reference_table`). The honesty checks build a
"reference student" from it (:func:`reference_student_source`), require the stub signatures to
match, and forbid ``student.py`` to import those functions.

**Mutants** are complete stand-ins for ``student.py`` in ``mutants/<name>.py``, each with a
plausible mistake, and two optional literal module-level constants: ``CAUGHT_BY`` (names of test
functions that must fail) and ``MESSAGE_CONTAINS`` (strings every failure message must contain:
a list for all failing tests, default ``["largest error"]``, or a dict from test function name to
such a list, whose keys then also serve as ``CAUGHT_BY``).

Examples
--------
>>> parse_exercise_name("ex1")
1
>>> parse_exercise_name("ex01_kinematics")
1
"""

from __future__ import annotations

import ast
import os
import re
from dataclasses import dataclass
from pathlib import Path

from ..exceptions import ConfigurationError

__all__ = [
    "ENV_EXERCISES_DIR",
    "Exercise",
    "ExerciseNotFoundError",
    "Mutant",
    "find_exercise",
    "find_exercises_dir",
    "list_exercises",
    "parse_exercise_name",
    "reference_student_source",
    "reference_table",
]

ENV_EXERCISES_DIR = "AUVLAB_EXERCISES_DIR"
"""Environment variable naming the exercises folder (overrides the search from the cwd)."""

_DIR_RE = re.compile(r"^ex(\d{2,})_[A-Za-z0-9_]+$")
_NAME_RE = re.compile(r"^(?:ex)?0*(\d+)(?:_[A-Za-z0-9_]*)?$", re.IGNORECASE)
DEFAULT_MESSAGE_CONTAINS = ("largest error",)


class ExerciseNotFoundError(ConfigurationError):
    """No exercise (or no exercises folder) matches what was asked for."""


@dataclass(frozen=True)
class Mutant:
    """A plausible wrong answer that the graded tests must catch.

    Attributes
    ----------
    name : str
        File stem, e.g. ``"paper_j2_typo"``.
    path : Path
        The stand-in ``student.py``.
    description : str
        First line of the module docstring.
    caught_by : tuple of str
        Test function names (without parameters) that must fail; empty means "any".
    message_contains : dict of str to tuple of str
        Per test function name, the strings each of its failure messages must contain; the key
        ``"*"`` applies to every other failing test.
    """

    name: str
    path: Path
    description: str
    caught_by: tuple[str, ...]
    message_contains: dict[str, tuple[str, ...]]

    def required_text(self, test_function: str) -> tuple[str, ...]:
        """The strings a failure message of ``test_function`` must contain."""
        return self.message_contains.get(test_function, self.message_contains.get("*", ()))


@dataclass(frozen=True)
class Exercise:
    """One ``exNN_topic`` folder.

    Attributes
    ----------
    name : str
        Folder name, e.g. ``"ex01_kinematics"``.
    number : int
        ``NN``.
    path : Path
        The folder.
    """

    name: str
    number: int
    path: Path

    @property
    def short_name(self) -> str:
        """``"ex01"``, what ``auvlab grade`` accepts."""
        return f"ex{self.number:02d}"

    @property
    def test_file(self) -> Path:
        """The graded tests, ``test_<name>.py``."""
        return self.path / f"test_{self.name}.py"

    @property
    def student_file(self) -> Path:
        """The stubs, ``student.py`` (the student's copy by default)."""
        return self.path / "student.py"

    @property
    def readme(self) -> Path:
        """The task description."""
        return self.path / "README.md"

    @property
    def data_dir(self) -> Path:
        """Optional support files copied with the test file."""
        return self.path / "data"

    def mutants(self) -> list[Mutant]:
        """The mutants in ``mutants/*.py``, sorted by name."""
        folder = self.path / "mutants"
        if not folder.is_dir():
            return []
        out = []
        for path in sorted(folder.glob("*.py")):
            if path.name.startswith("_"):
                continue
            tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
            doc = (ast.get_docstring(tree) or "").strip().splitlines()
            consts = _literal_assignments(tree, {"CAUGHT_BY", "MESSAGE_CONTAINS"})
            raw = consts.get("MESSAGE_CONTAINS", DEFAULT_MESSAGE_CONTAINS)
            if isinstance(raw, dict):
                contains = {str(k): tuple(v) for k, v in raw.items()}
            else:
                contains = {"*": tuple(raw)}  # type: ignore[arg-type]
            caught = consts.get("CAUGHT_BY", [k for k in contains if k != "*"])
            out.append(
                Mutant(
                    name=path.stem,
                    path=path,
                    description=doc[0] if doc else "",
                    caught_by=tuple(caught),  # type: ignore[arg-type]
                    message_contains=contains,
                )
            )
        return out


def parse_exercise_name(name: str) -> int:
    """Return the exercise number of ``"ex01"``, ``"ex1"``, ``"01"``, ``"1"`` or ``"ex01_topic"``.

    Raises
    ------
    ExerciseNotFoundError
        If ``name`` is none of these forms.
    """
    match = _NAME_RE.match(str(name).strip())
    if match is None:
        raise ExerciseNotFoundError(
            f"exercise: expected a name like 'ex01' or 'ex01_kinematics', got {name!r}"
        )
    return int(match.group(1))


def _is_exercises_dir(path: Path) -> bool:
    return path.is_dir() and any(
        _DIR_RE.match(p.name) and p.is_dir() for p in path.iterdir() if not p.name.startswith(".")
    )


def find_exercises_dir(exercises_dir: str | os.PathLike[str] | None = None) -> Path:
    """Locate the exercises folder (see the module docstring for the search order).

    Parameters
    ----------
    exercises_dir : path, optional
        Use this folder and nothing else.

    Returns
    -------
    path : Path
        An absolute path.

    Raises
    ------
    ExerciseNotFoundError
        If nothing is found, with the places that were searched.
    """
    if exercises_dir is not None:
        path = Path(exercises_dir).expanduser().resolve()
        if not _is_exercises_dir(path):
            raise ExerciseNotFoundError(
                f"exercises_dir: expected a folder containing exNN_topic/ folders, got {path}"
            )
        return path
    env = os.environ.get(ENV_EXERCISES_DIR)
    if env:
        return find_exercises_dir(env)
    cwd = Path.cwd().resolve()
    searched = []
    for folder in (cwd, *cwd.parents):
        if _is_exercises_dir(folder):
            return folder
        if _DIR_RE.match(folder.name) and _is_exercises_dir(folder.parent):
            return folder.parent
        candidate = folder / "exercises"
        searched.append(str(candidate))
        if _is_exercises_dir(candidate):
            return candidate
    package_side = Path(__file__).resolve().parents[2] / "exercises"
    if _is_exercises_dir(package_side):
        return package_side
    raise ExerciseNotFoundError(
        "exercises folder: expected an 'exercises/' folder in the current directory or one of "
        f"its parents (searched {searched[0]} and upwards), or beside the package "
        f"({package_side}); run from inside the cloned repository, pass --exercises-dir, or set "
        f"{ENV_EXERCISES_DIR}"
    )


def list_exercises(exercises_dir: str | os.PathLike[str] | None = None) -> list[Exercise]:
    """All exercises in the exercises folder, sorted by number.

    Examples
    --------
    >>> [ex.short_name for ex in list_exercises()][:1]
    ['ex01']
    """
    root = find_exercises_dir(exercises_dir)
    out = []
    for path in sorted(root.iterdir()):
        match = _DIR_RE.match(path.name)
        if match and path.is_dir():
            out.append(Exercise(name=path.name, number=int(match.group(1)), path=path))
    return sorted(out, key=lambda ex: (ex.number, ex.name))


def find_exercise(
    name: str | os.PathLike[str], exercises_dir: str | os.PathLike[str] | None = None
) -> Exercise:
    """Return the exercise called ``name`` (``"ex01"``, ``"1"``, ``"ex01_kinematics"``, or a path).

    Raises
    ------
    ExerciseNotFoundError
        If there is no such exercise; the message lists the available ones.

    Examples
    --------
    >>> find_exercise("ex01").name
    'ex01_kinematics'
    """
    as_path = Path(name)
    found = _DIR_RE.match(as_path.resolve().name) if as_path.is_dir() else None
    if found is not None:
        path = as_path.resolve()
        return Exercise(name=path.name, number=int(found.group(1)), path=path)
    number = parse_exercise_name(str(name))
    available = list_exercises(exercises_dir)
    matches = [ex for ex in available if ex.number == number]
    full = str(name).strip()
    if "_" in full:
        matches = [ex for ex in matches if ex.name == full] or matches
    if not matches:
        names = ", ".join(ex.name for ex in available) or "none"
        raise ExerciseNotFoundError(
            f"exercise: expected one of {names}, got {str(name)!r} "
            f"(in {available[0].path.parent if available else find_exercises_dir(exercises_dir)})"
        )
    return matches[0]


def _literal_assignments(tree: ast.Module, names: set[str]) -> dict[str, object]:
    out: dict[str, object] = {}
    for node in tree.body:
        targets: list[ast.expr] = []
        value = None
        if isinstance(node, ast.Assign):
            targets, value = node.targets, node.value
        elif isinstance(node, ast.AnnAssign) and node.value is not None:
            targets, value = [node.target], node.value
        for target in targets:
            if isinstance(target, ast.Name) and target.id in names and value is not None:
                out[target.id] = ast.literal_eval(value)
    return out


def reference_table(exercise: Exercise) -> dict[str, str]:
    """The test file's ``REFERENCE`` dict: stub name -> ``"module:function"`` of the answer.

    Raises
    ------
    ConfigurationError
        If the test file has no literal ``REFERENCE`` dict of strings in that form.

    Examples
    --------
    >>> reference_table(find_exercise("ex01"))["euler_rate_matrix"]
    'auvlab.kinematics:euler_rate_matrix'
    """
    path = exercise.test_file
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    table = _literal_assignments(tree, {"REFERENCE"}).get("REFERENCE")
    if not isinstance(table, dict) or not table:
        raise ConfigurationError(
            f"REFERENCE: expected a non-empty literal dict in {path}, got {table!r}"
        )
    for key, target in table.items():
        if not (isinstance(key, str) and isinstance(target, str) and ":" in target):
            raise ConfigurationError(
                f"REFERENCE[{key!r}]: expected 'package.module:function', got {target!r} in {path}"
            )
    return dict(table)


def reference_student_source(table: dict[str, str]) -> str:
    """Source of a stand-in ``student.py`` that re-exports the library's answers.

    Grading this module must give full marks; it is how the honesty checks (and
    ``auvlab grade exNN --reference``) run the *same* graded tests against the answer key.

    Examples
    --------
    >>> print(reference_student_source({"skew": "auvlab.kinematics:skew"}))
    \"\"\"Reference solution: re-exports the library's answers (generated by auvlab.grading).\"\"\"
    <BLANKLINE>
    from auvlab.kinematics import skew as skew
    <BLANKLINE>
    __all__ = ['skew']
    <BLANKLINE>
    """
    lines = [
        '"""Reference solution: re-exports the library\'s answers '
        '(generated by auvlab.grading)."""',
        "",
    ]
    for stub, target in table.items():
        module, attr = target.split(":", 1)
        lines.append(f"from {module} import {attr} as {stub}")
    lines += ["", f"__all__ = {sorted(table)!r}", ""]
    return "\n".join(lines)
