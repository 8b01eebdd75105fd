"""Meta-tests of the committed notebooks (their stored form; nbval re-runs them separately).

Course notebooks ``notebooks/NN_topic.ipynb`` are committed executed, with their figures, so a
student sees the results before running anything; exercise notebooks are committed clean. The
rules checked here are the ones of the design guide's "Notebooks" section.
"""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
import pytest
from nbval.plugin import get_sanitize_patterns

REPO = Path(__file__).resolve().parents[1]
NOTEBOOKS = REPO / "notebooks"
COURSE = sorted(NOTEBOOKS.glob("[0-9][0-9]_*.ipynb"))
EXERCISES = sorted((REPO / "exercises").glob("**/*.ipynb"))
EXERCISES = [p for p in EXERCISES if ".ipynb_checkpoints" not in p.parts]

IMPORTS = [
    "import numpy as np",
    "import matplotlib.pyplot as plt",
    "import control as ct",
    "import auvlab as auv",
]
IMPORT_LINE = re.compile(r"^\s*(import|from)\s+\w", re.MULTILINE)
SYS_PATH = re.compile(r"\bsys\.path\b")
PIP = re.compile(r"^\s*[!%]\s*pip\b|\bpip\s+install\b", re.MULTILINE)
FIGURE_CALL = re.compile(
    r"\bplt\.(subplots|subplot|figure|plot|semilogx|semilogy|loglog|scatter|step|imshow|bar|hist)\("
    r"|\.add_subplot\(|\bauv\.(plotting\.)?plot\w*\(|\bfig\w*\s*=\s*auv\."
)
UNSEEDED = re.compile(
    r"\bnp\.random\.(rand|randn|randint|random|seed|normal|uniform|choice|shuffle|permutation)\("
    r"|\bdefault_rng\(\s*\)"
)
TIMING = re.compile(r"perf_counter|time\.time\(|%%?time|timeit|solve_time|\btimings\b")


def _code_cells(nb: nbformat.NotebookNode) -> list[nbformat.NotebookNode]:
    return [c for c in nb.cells if c.cell_type == "code"]


def _text_outputs(cell: nbformat.NotebookNode) -> bool:
    for out in cell.outputs:
        if out.output_type == "stream":
            return True
        if out.output_type == "execute_result" and "text/plain" in out.get("data", {}):
            return True
    return False


def _has_image(cell: nbformat.NotebookNode) -> bool:
    return any(
        out.output_type in ("display_data", "execute_result")
        and any(key.startswith("image/") for key in out.get("data", {}))
        for out in cell.outputs
    )


def _last_code_line(source: str) -> str:
    lines = [ln.strip() for ln in source.splitlines()]
    lines = [ln for ln in lines if ln and not ln.startswith("#")]
    return lines[-1] if lines else ""


@pytest.fixture(params=COURSE, ids=[p.stem for p in COURSE])
def course_nb(request: pytest.FixtureRequest) -> tuple[str, nbformat.NotebookNode]:
    path: Path = request.param
    nb = nbformat.read(path, as_version=4)
    nbformat.validate(nb)
    return path.name, nb


def test_course_notebooks_exist_with_unique_numbers() -> None:
    assert COURSE, f"no course notebooks NN_topic.ipynb found in {NOTEBOOKS}"
    numbers = [p.name[:2] for p in COURSE]
    duplicates = sorted({n for n in numbers if numbers.count(n) > 1})
    assert not duplicates, f"course notebook numbers used twice: {duplicates}"
    for path in COURSE:
        assert re.fullmatch(r"\d\d_[a-z0-9_]+\.ipynb", path.name), (
            f"{path.name}: expected a name like 01_kinematics.ipynb (lower case, underscores)"
        )


def test_every_code_cell_executed_in_order(course_nb: tuple[str, nbformat.NotebookNode]) -> None:
    name, nb = course_nb
    counts = [c.execution_count for c in _code_cells(nb)]
    assert counts, f"{name}: no code cells"
    expected = list(range(1, len(counts) + 1))
    assert counts == expected, (
        f"{name}: execution counts {counts}, expected {expected} "
        "(re-run it top to bottom with scripts/execute_notebooks.py)"
    )


def test_no_error_or_stderr_outputs(course_nb: tuple[str, nbformat.NotebookNode]) -> None:
    name, nb = course_nb
    for cell in _code_cells(nb):
        for out in cell.outputs:
            assert out.output_type != "error", (
                f"{name}, cell [{cell.execution_count}]: stored error output "
                f"{out.get('ename')}: {out.get('evalue')}"
            )
            if out.output_type == "stream":
                assert out.name == "stdout", (
                    f"{name}, cell [{cell.execution_count}]: stored stderr output "
                    f"(a warning?): {out.text[:200]!r}"
                )


def test_kernel_is_python3(course_nb: tuple[str, nbformat.NotebookNode]) -> None:
    name, nb = course_nb
    kernel = nb.metadata.get("kernelspec", {}).get("name")
    assert kernel == "python3", f"{name}: kernelspec name {kernel!r}, expected 'python3'"


def test_one_import_cell(course_nb: tuple[str, nbformat.NotebookNode]) -> None:
    name, nb = course_nb
    cells = _code_cells(nb)
    first = [ln.strip() for ln in cells[0].source.splitlines()]
    first = [ln for ln in first if ln and not ln.startswith("#")]
    assert first == IMPORTS, f"{name}: the first code cell is {first}, expected exactly {IMPORTS}"
    for cell in cells[1:]:
        match = IMPORT_LINE.search(cell.source)
        assert match is None, (
            f"{name}, cell [{cell.execution_count}]: import outside the import cell: "
            f"{cell.source.splitlines()[cell.source[: match.start()].count(chr(10))]!r}"
        )


def test_no_sys_path_edits_or_pip(course_nb: tuple[str, nbformat.NotebookNode]) -> None:
    name, nb = course_nb
    for cell in _code_cells(nb):
        assert not SYS_PATH.search(cell.source), (
            f"{name}, cell [{cell.execution_count}]: touches sys.path (install auvlab instead)"
        )
        assert not PIP.search(cell.source), (
            f"{name}, cell [{cell.execution_count}]: runs pip (dependencies belong in pyproject)"
        )


def test_figure_cells_store_their_image(course_nb: tuple[str, nbformat.NotebookNode]) -> None:
    name, nb = course_nb
    for cell in _code_cells(nb):
        if FIGURE_CALL.search(cell.source):
            assert _has_image(cell), (
                f"{name}, cell [{cell.execution_count}]: draws a figure but stores no image "
                "output (executed with a non-inline matplotlib backend?)"
            )
        if _has_image(cell):
            results = [o for o in cell.outputs if o.output_type == "execute_result"]
            assert not results, (
                f"{name}, cell [{cell.execution_count}]: a plot cell also shows "
                f"{results[0].data.get('text/plain', '')[:80]!r}; end it with ';'"
            )
            last = _last_code_line(cell.source)
            assert last.endswith(";"), (
                f"{name}, cell [{cell.execution_count}]: a plot cell should end with ';', "
                f"ends with {last!r}"
            )


def test_randomness_seeded_and_timings_ignored(
    course_nb: tuple[str, nbformat.NotebookNode],
) -> None:
    name, nb = course_nb
    for cell in _code_cells(nb):
        match = UNSEEDED.search(cell.source)
        assert match is None, (
            f"{name}, cell [{cell.execution_count}]: unseeded randomness {match.group(0)!r}; "
            "use rng = np.random.default_rng(seed)"
        )
        if TIMING.search(cell.source) and _text_outputs(cell):
            assert cell.source.lstrip().startswith("# NBVAL_IGNORE_OUTPUT"), (
                f"{name}, cell [{cell.execution_count}]: prints a timing; start the cell with "
                "'# NBVAL_IGNORE_OUTPUT'"
            )


def test_course_structure(course_nb: tuple[str, nbformat.NotebookNode]) -> None:
    name, nb = course_nb
    first = nb.cells[0]
    assert first.cell_type == "markdown" and first.source.startswith("# "), (
        f"{name}: the first cell should be a markdown title '# ...'"
    )
    markdown = [c.source for c in nb.cells if c.cell_type == "markdown"]
    assert any("learning goals" in s.lower() for s in markdown), f"{name}: no 'Learning goals'"
    tail = "\n".join(markdown[-2:])
    assert "exercises/" in tail, f"{name}: the closing summary should point to its exercise"


@pytest.mark.parametrize("path", EXERCISES, ids=[str(p.relative_to(REPO)) for p in EXERCISES])
def test_exercise_notebooks_have_no_outputs(path: Path) -> None:
    nb = nbformat.read(path, as_version=4)
    for index, cell in enumerate(_code_cells(nb)):
        assert cell.outputs == [], f"{path.name}, code cell {index}: committed with outputs"
        assert cell.execution_count is None, (
            f"{path.name}, code cell {index}: execution_count {cell.execution_count}, "
            "expected None (clear outputs before committing)"
        )


def test_sanitize_file_parses() -> None:
    text = (NOTEBOOKS / "nbval_sanitize.cfg").read_text(encoding="utf-8")
    pairs = get_sanitize_patterns(text)
    sections = re.findall(r"^\[[^\]]+\]\s*$", text, re.MULTILINE)
    assert len(pairs) == len(sections) > 0, (
        f"nbval_sanitize.cfg: {len(sections)} sections but {len(pairs)} regex/replace pairs"
    )

    def sanitize(s: str) -> str:
        for regex, replace in pairs:
            s = re.sub(regex, replace, s)
        return s

    assert sanitize("<object at 0x7f3a2c1b9d90>") == sanitize("<object at 0x55d0e8a1c2f0>")
    assert sanitize("Wall time: 1.2 s") == sanitize("Wall time: 3 ms")
    assert sanitize("error -0.0 rad") == "error 0.0 rad"
    assert sanitize("u = 1.0 m/s, t = 87.0 s") == "u = 1.0 m/s, t = 87.0 s"
