"""The README's code runs as printed, and its commands exist."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
README = (REPO / "README.md").read_text(encoding="utf-8")


def python_blocks(text: str) -> list[str]:
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_the_library_in_ten_lines_runs():
    section = README.split("## The library in ten lines", 1)[1]
    code = python_blocks(section)[0]
    assert len([ln for ln in code.splitlines() if ln.strip()]) <= 10
    ns: dict[str, object] = {}
    exec(compile(code, "README.md", "exec"), ns)
    xdot, res = ns["xdot"], ns["res"]
    assert xdot[0] == 1.0 and np.allclose(xdot[1:], 0.0, atol=1e-9)  # as its comment says
    assert len(res.info) == 240 and all(i.success for i in res.info)
    assert ns["dis"].F.shape == (12, 12) and ns["lin"].B.shape == (12, 2)


def test_make_targets_named_in_the_readme_exist():
    makefile = (REPO / "Makefile").read_text(encoding="utf-8")
    targets = set(re.findall(r"^([a-z-]+):", makefile, flags=re.M))
    named = set(re.findall(r"`make ([a-z-]+)", README)) | set(
        re.findall(r"^make ([a-z-]+)", README, flags=re.M)
    )
    assert named and named <= targets, (
        f"README names make targets {sorted(named - targets)} that do not exist"
    )
