"""What ``import auvlab`` pulls in: the heavy optional stacks stay out until they are used."""

import subprocess
import sys


def modules_after(code: str) -> set[str]:
    out = subprocess.run(
        [sys.executable, "-c", code + "\nimport sys\nprint(' '.join(sorted(sys.modules)))"],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return set(out.split())


def test_import_auvlab_does_not_import_python_control_or_qpsolvers():
    mods = modules_after("import auvlab, auvlab.cli, auvlab.paper")
    for heavy in ("control", "scipy.signal", "scipy.optimize", "qpsolvers"):
        assert heavy not in mods, f"import auvlab imported {heavy}"


def test_a_paper_controller_step_needs_neither():
    code = (
        "import auvlab as auv\n"
        "sc = auv.paper.PaperScenario()\n"
        "x0, u0 = sc.initial_condition()\n"
        "u, info = sc.controller(10).step(x0, u0)\n"
        "assert info.success\n"
    )
    mods = modules_after(code)
    assert "proxsuite" in mods  # the controller did solve a QP
    assert "control" not in mods and "qpsolvers" not in mods


def test_python_control_objects_are_still_recognised():
    code = (
        "import numpy as np, control as ct, auvlab as auv\n"
        "x0, u0 = auv.trim()\n"
        "lin = auv.linearize(auv.auv_nlsys(), x0, u0)\n"
        "d = auv.discretize(ct.ss(lin.A, lin.B, np.eye(12), 0), dt=0.25)\n"
        "assert d.F.shape == (12, 12)\n"
    )
    assert "control" in modules_after(code)


def test_import_auvlab_loads_neither_matplotlib_nor_the_grader():
    mods = modules_after("import auvlab")
    for heavy in ("matplotlib", "matplotlib.pyplot", "auvlab.grading", "auvlab.plotting", "pytest"):
        assert heavy not in mods, f"import auvlab imported {heavy}"


def test_plotting_and_grading_load_on_first_use():
    mods = modules_after("import auvlab\nauvlab.plotting, auvlab.grading")
    assert {"auvlab.plotting", "auvlab.grading"} <= mods
    # pyplot itself comes with the first figure, not with the module
    assert "matplotlib.pyplot" not in mods


def test_design_and_nonlinear_load_on_first_use_and_casadi_joblib_later():
    assert not {"auvlab.design", "auvlab.nonlinear", "casadi", "joblib"} & modules_after(
        "import auvlab"
    )
    mods = modules_after("import auvlab\nauvlab.design.step_metrics, auvlab.nonlinear.NonlinearMPC")
    assert {"auvlab.design", "auvlab.nonlinear"} <= mods
    assert "casadi" not in mods and "joblib" not in mods  # until a model or a study is built
    code = "import auvlab\nauvlab.nonlinear.casadi_dynamics()"
    assert "casadi" in modules_after(code)
