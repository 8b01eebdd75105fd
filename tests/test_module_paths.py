"""The module paths that notebooks, exercises and users import keep their public names.

The QP/MPC code lives in the :mod:`auvlab.mpc` subpackage; the old flat modules re-export the
names they had, so ``from auvlab.qp_builder import state_constraints`` (the ex07 answer key) and
``from auvlab.qp import QPSolver`` still work and give the very same objects.
"""

import importlib
import sys
import warnings

import pytest

import auvlab
import auvlab.mpc as mpc

# Every public name of the flat modules before they became auvlab.mpc (their old __all__).
OLD_PUBLIC_NAMES = {
    "auvlab.qp": [
        "PROXSUITE_STATUS", "CondensedQP", "CondensedQPBuilder", "QPResult", "QPSolver",
        "build_condensed_qp",
    ],
    "auvlab.qp_builder": [
        "CondensedQPBuilder", "input_constraints", "rate_bounds_per_step", "state_constraints",
    ],
    "auvlab.qp_solver": ["PROXSUITE_STATUS", "QPResult", "QPSolver", "polish"],
    "auvlab.qp_polish": ["polish"],
    "auvlab.receding_horizon": [
        "RecedingHorizon", "StepInfo", "default_solver", "planned_inputs",
        "receding_horizon_move",
    ],
    "auvlab.mpc_arguments": [
        "bound_pair", "bound_vector", "bounds_by_name", "check_order", "named_weights",
        "weight_matrix",
    ],
    "auvlab.mpc": ["LinearMPC", "MPCConfig", "MPCController", "StepInfo"],
}  # fmt: skip


def new_home(name: str) -> object:
    """Where a name lives now: auvlab.mpc, or auvlab.mpc.problem for the argument helpers."""
    if hasattr(mpc, name):
        return getattr(mpc, name)
    return getattr(importlib.import_module("auvlab.mpc.problem"), name)


# Old paths that no course material imports any more: importing them warns.
DEPRECATED = {"auvlab.qp_solver", "auvlab.qp_polish", "auvlab.mpc_arguments"}


def fresh_import(path: str):
    """Import ``path`` as a first import would (the module is not yet in sys.modules)."""
    sys.modules.pop(path, None)
    return importlib.import_module(path)


@pytest.mark.parametrize("path", sorted(OLD_PUBLIC_NAMES))
def test_old_module_paths_export_the_same_objects(path):
    if path in DEPRECATED:
        with pytest.warns(DeprecationWarning, match=f"{path} is deprecated: import from"):
            module = fresh_import(path)
    else:  # the paths exercises and notebooks import stay silent
        with warnings.catch_warnings():
            warnings.simplefilter("error")
            module = fresh_import(path) if path != "auvlab.mpc" else importlib.import_module(path)
    for name in OLD_PUBLIC_NAMES[path]:
        assert name in module.__all__, f"{path}.__all__ lost {name}"
        assert getattr(module, name) is new_home(name), f"{path}.{name} is another object"


def test_from_the_package_import_an_old_module_and_an_unknown_one():
    from auvlab import qp_builder

    assert qp_builder.state_constraints is mpc.state_constraints
    assert auvlab.qp_builder is sys.modules["auvlab.qp_builder"]
    with pytest.raises(ImportError):
        from auvlab import qp_nothing  # noqa: F401


def test_the_package_exports_are_the_subpackage_objects():
    for name in ("CondensedQP", "CondensedQPBuilder", "QPSolver", "QPResult", "MPCController",
                 "LinearMPC", "StepInfo", "MPCConfig", "build_condensed_qp", "planned_inputs",
                 "receding_horizon_move", "input_constraints", "state_constraints",
                 "rate_bounds_per_step"):  # fmt: skip
        assert getattr(auvlab, name) is getattr(mpc, name)


@pytest.mark.parametrize(
    ("old", "new", "names"),
    [
        ("auvlab.linearize", "auvlab.linearization", ["linearize", "AffineModel"]),
        ("auvlab.discretize", "auvlab.discretization", ["discretize", "euler_discretize"]),
        ("auvlab.jacobian", "auvlab.jacobians", ["jacobian"]),
    ],
)
def test_renamed_modules_keep_their_old_paths_and_the_functions_their_names(old, new, names):
    """auvlab.linearize is the function; `from auvlab.linearize import ...` still works."""
    assert importlib.import_module(old) is importlib.import_module(new)
    for name in names:
        assert getattr(importlib.import_module(old), name) is getattr(auvlab, name)
    assert callable(getattr(auvlab, old.split(".")[1]))  # the package attribute stays the function
