"""scripts/count_loc.py: what counts as a line of code, and the strict old -> successor scope."""

import importlib.util
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
spec = importlib.util.spec_from_file_location("count_loc", ROOT / "scripts" / "count_loc.py")
count_loc = importlib.util.module_from_spec(spec)
spec.loader.exec_module(count_loc)

SOURCE = '''"""Module docstring,
two lines."""

# a comment line
import math  # a trailing comment does not add a line


def f(x):
    """Function docstring."""
    y = (
        x
        + 1
    )
    return math.sqrt(y)


LIMIT = 3
"""Attribute docstring (Sphinx)."""
TEXT = """a string that is data,
not a docstring"""
'''


def test_code_lines_skip_docstrings_comments_and_blanks():
    # import, def, 4 lines of the multi-line assignment, return, LIMIT, TEXT's two lines
    assert count_loc.code_lines(SOURCE) == 10


def test_a_docstring_turned_into_code_counts():
    assert count_loc.code_lines(SOURCE.replace('"""Function docstring."""', "z = 0")) == 11


def test_count_names_modules_relative_to_the_parent(tmp_path):
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "sub" / "m.py").write_text("a = 1\nb = 2\n")
    assert count_loc.count(pkg) == {"pkg/__init__.py": 0, "pkg/sub/m.py": 2}


def _scope(old, new):
    base = {f"auvlab/{m}": 10 for g in count_loc.SUCCESSORS.values() for m in g[0].split()}
    now = {f"auvlab/{m}": 10 for g in count_loc.SUCCESSORS.values() for m in g[1].split()}
    base.update(old)
    now.update(new)
    return count_loc.scope_table(base, now, "auvlab")


def test_scope_totals_the_groups_and_leaves_out_the_listed_features():
    rows = _scope({"auvlab/qp.py": 30}, {"auvlab/mpc/qp.py": 5, "auvlab/design/compare.py": 99})
    n_old = sum(len(g[0].split()) for g in count_loc.SUCCESSORS.values())
    n_new = sum(len(g[1].split()) for g in count_loc.SUCCESSORS.values())
    total = rows[-2].split()
    assert int(total[0]) == 10 * n_old + 20
    assert int(total[1]) == 10 * n_new - 5
    assert int(total[2]) == int(total[1]) - int(total[0])
    assert rows[-1].split()[0] == "99"


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ({}, {"auvlab/new_feature.py": 1}, "neither a successor nor outside"),
        ({"auvlab/forgotten.py": 1}, {}, "old module in no group"),
    ],
)
def test_scope_refuses_an_unplaced_module(old, new, message):
    with pytest.raises(SystemExit, match=message):
        _scope(old, new)


def test_scope_places_every_module_of_the_package():
    rev = "4781bc6"
    have = subprocess.run(["git", "cat-file", "-e", rev], cwd=ROOT, capture_output=True)
    if have.returncode:
        pytest.skip(f"git revision {rev} not in this checkout")
    base = count_loc.count_at(rev, ROOT / "auvlab")
    rows = count_loc.scope_table(base, count_loc.count(ROOT / "auvlab"), "auvlab")
    assert rows[-2].endswith("the code that existed at the base, now")
    assert int(rows[-2].split()[0]) == 5922  # the package's count at 4781bc6
