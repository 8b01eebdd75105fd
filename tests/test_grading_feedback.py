"""Wrong answers a student writes get the score they deserve and a message that says what is wrong.

Each case is one answer in an unusual form or with a classic mistake: a number returned as text
(numpy would read ``"0.8"`` as 0.8), None inside a tuple (numpy would read it as nan), an
eigenvalue instead of its modulus (complex), a float32 result, degrees where radians are
expected, the ceiling of the number of samples, Euler's step in place of the exact zero-order
hold, a terminal weight given as a matrix, answers that are 0 (or always raise) where a property
test would score them, and a folder of the student's named like an exercise. The graded test
functions are plain functions of ``student``; most cases call them directly with a stand-in
module, two go through the grader.
"""

from __future__ import annotations

import textwrap
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
from test_grading_hints import _tests  # an exercise's graded tests, as a module

import auvlab as auv
from auvlab import cli
from auvlab.exceptions import ConfigurationError
from auvlab.grading import assert_close, assert_shape
from auvlab.grading.keys import ex08 as key08
from auvlab.grading.keys import ex09 as key09
from auvlab.grading.keys import ex10 as key10
from auvlab.grading.keys import ex11 as key11

REPO = Path(__file__).resolve().parents[1]


def _message(func, *args, **kwargs) -> str:
    with pytest.raises(AssertionError) as info:
        func(*args, **kwargs)
    return str(info.value)


# ---------------------------------------------------------------------------------------------
# the assertion helpers


@pytest.mark.parametrize(
    ("actual", "expected", "needle"),
    [
        pytest.param("0.8", 0.8, "returned str '0.8'", id="a number as text"),
        pytest.param(["0.8", 1.0], [0.8, 1.0], "entry [0] is the text '0.8'", id="text in a list"),
        pytest.param((0.8, None), [0.8, np.nan], "entry [1] is None", id="None in a tuple"),
    ],
)
def test_text_and_none_are_not_numbers(actual, expected, needle):
    """numpy turns "0.8" into 0.8 and None into nan: neither may pass, both are named."""
    msg = _message(assert_close, actual, expected, name="f")
    assert needle in msg and "not a number" in msg
    assert "nan" not in msg.split(":")[1]  # the value shown is what was returned


def test_complex_with_zero_imaginary_part_says_how_to_fix_it():
    msg = _message(assert_close, np.array([0.5 + 0j, 2.0]), [0.5, 2.0], name="roll_mode")
    assert "complex" in msg and "np.real" in msg
    assert "np.real" not in _message(assert_close, np.array([0.5 + 1j, 2.0]), [0.5, 2.0])


def test_a_single_number_is_named_as_such():
    assert "expected () (a single number)" in _message(assert_shape, np.array([3.0]), ())
    assert "expected a single number (did you forget" in _message(assert_shape, None, ())


def test_a_wrong_single_number_is_not_a_pattern_of_entries():
    """Any wrong number is a multiple of the right one: say its ratio, claim no pattern."""
    msg = _message(assert_close, 87.45, 100.3, name="surge_time_to_speed")
    assert "every entry" not in msg and "times the expected one" in msg
    assert "your value has the wrong sign" in _message(assert_close, -0.8, 0.8)
    assert "same factor 2" in _message(assert_close, [2.0, 4.0], [1.0, 2.0])  # arrays: as before


def test_a_swapped_vector_names_entries_by_their_index():
    msg = _message(assert_close, [0.6, 0.88], [0.88, 0.6], name="roll_mode")
    assert "your entry [0] is entry [1]" in msg and "row" not in msg


# ---------------------------------------------------------------------------------------------
# answers that are 0 (or always raise) do not score on the property tests


def test_ex02_a_zero_coriolis_matrix_does_not_score_on_its_properties():
    t = _tests("ex02")
    zero = SimpleNamespace(rigid_body_coriolis=lambda mass, r_g, inertia, nu: np.zeros((6, 6)))
    case = t.CASES[1].values
    assert "zero matrix" in _message(t.test_rigid_body_coriolis_does_no_work, zero, *case)
    assert "zero matrix" in _message(t.test_rigid_body_coriolis_depends_only_on_rates, zero, *case)
    right = SimpleNamespace(rigid_body_coriolis=auv.rigid_body_coriolis)
    t.test_rigid_body_coriolis_does_no_work(right, *case)
    t.test_rigid_body_coriolis_depends_only_on_rates(right, *case)


def test_ex03_propeller_terms_that_are_zero_everywhere_do_not_score():
    t = _tests("ex03")

    def zeros(vehicle, u, n_rpm):
        z = np.zeros_like(np.asarray(u, dtype=float))
        return z, z.copy(), z.copy()

    msg = _message(
        t.test_propeller_terms_vanish_at_the_steady_speed,
        SimpleNamespace(propeller_terms=zeros),
        400.0,
    )
    assert "thrust is 0, expected > 0" in msg
    right = SimpleNamespace(propeller_terms=auv.vehicles.npsauv.propeller_terms)
    t.test_propeller_terms_vanish_at_the_steady_speed(right, 400.0)


def test_ex10_a_target_that_always_raises_does_not_score():
    t = _tests("ex10")

    def never(*args, **kwargs):
        raise auv.exceptions.InfeasibleError("no target")

    msg = _message(
        t.test_unreachable_target_is_reported,
        SimpleNamespace(target_calculation=never),
        "scalar, out of reach",
    )
    assert "this reference can be held" in msg
    right = SimpleNamespace(target_calculation=key10.target_calculation)
    t.test_unreachable_target_is_reported(right, "scalar, out of reach")


# ---------------------------------------------------------------------------------------------
# ex08: the closed loop and the perturbation growth


def _growth(rho_of, gain_of):
    def perturbation_growth(J):
        verdict, rho, gain = key08.perturbation_growth(J)
        return verdict, rho_of(J, rho), gain_of(J, gain)

    return SimpleNamespace(perturbation_growth=perturbation_growth)


def _same(J, value):
    return value


def test_ex08_numbers_as_text_do_not_score():
    t = _tests("ex08")
    student = _growth(lambda J, rho: f"{rho:.12f}", _same)
    msg = _message(t.test_perturbation_growth_numbers, student, "diagonal 0.5, -0.8")
    assert "spectral_radius of perturbation_growth" in msg and "text" in msg


def test_ex08_complex_eigenvalue_and_missing_gain_are_named():
    t = _tests("ex08")

    def eigenvalue(J, rho):  # the eigenvalue of largest modulus, not the modulus
        ev = np.linalg.eigvals(J)
        return ev[np.argmax(np.abs(ev))]

    msg = _message(
        t.test_perturbation_growth_numbers, _growth(eigenvalue, _same), "rotation by 0.4 rad"
    )
    assert "spectral_radius of perturbation_growth" in msg and "complex" in msg
    msg = _message(
        t.test_perturbation_growth_numbers, _growth(_same, lambda J, g: None), "non-normal 2x2"
    )
    assert "one_step_gain of perturbation_growth" in msg and "returned None" in msg


def _loop(*, n_steps=round, info_none=False):
    """simulate_closed_loop, right except for how N is rounded and whether infos are kept."""

    def simulate_closed_loop(controller, x0, u0, t_final, *, substeps=5, label="", **_):
        dt = controller.dt
        N = int(n_steps(t_final / dt))
        x = np.full((12, N + 1), np.nan)
        u = np.full((5, N), np.nan)
        x[:, 0] = x0
        u_prev = np.asarray(u0, dtype=float)
        infos = []
        for k in range(N):
            u_prev, info = controller.step(x[:, k], u_prev)
            infos.append(info)
            u[:, k] = u_prev
            x[:, k + 1] = auv.simulate.rk4_step(x[:, k], u_prev, dt, controller.vehicle, substeps)
        return auv.ClosedLoopResult(
            t=dt * np.arange(N + 1),
            x=x,
            u=u,
            dt=dt,
            info=None if info_none else tuple(infos),
            x_ref=getattr(controller, "x_ref", None),
            label=label,
        )

    return SimpleNamespace(simulate_closed_loop=simulate_closed_loop)


def test_ex08_the_number_of_samples_is_rounded_not_the_ceiling():
    t = _tests("ex08")
    t.test_closed_loop_number_of_steps_and_record(_loop())  # round(): full marks
    msg = _message(t.test_closed_loop_number_of_steps_and_record, _loop(n_steps=np.ceil))
    assert "t_final=1.1" in msg and "round(t_final / dt)" in msg


def test_ex08_infos_not_kept_is_a_message_not_a_crash():
    t = _tests("ex08")
    msg = _message(t.test_closed_loop_number_of_steps_and_record, _loop(info_none=True))
    assert "info is None" in msg


def test_ex08_the_scripted_controller_is_named_in_a_message():
    t = _tests("ex08")
    assert repr(t.ScriptedController(nan_at=2)) == "ScriptedController(nan_at=2)"
    assert repr(t.ScriptedController()) == "ScriptedController()"


# ---------------------------------------------------------------------------------------------
# ex09, ex10, ex11


def test_ex09_a_heading_in_degrees_is_named():
    t = _tests("ex09")

    def crab_heading(speed, current, track):
        heading, ground = key09.crab_heading(speed, current, track)
        return np.array([np.degrees(heading), ground])

    msg = _message(
        t.test_crab_heading,
        SimpleNamespace(crab_heading=crab_heading),
        "north track, current to the east",
    )
    assert "your heading -30 is shown as" in msg and "radians, not degrees" in msg


def test_ex10_euler_instead_of_the_exact_zoh_is_named():
    t = _tests("ex10")

    def ekf_step(xi, P, u, y, C, Q, R, dt, vehicle=None):
        case = {"xi": xi, "P": P, "u": u, "y": y, "C": C, "Q": Q, "R": R}
        assert dt == t.DT
        return t._euler_step(case)

    student = SimpleNamespace(ekf_step=ekf_step)
    for test in (t.test_ekf_step_estimate, t.test_ekf_step_covariance):
        assert "Euler's step" in _message(test, student, "rolled and turning")
    # and not for another mistake
    right = SimpleNamespace(ekf_step=key10.ekf_step)
    t.test_ekf_step_estimate(right, "rolled and turning")


def test_ex11_a_terminal_weight_matrix_is_a_message_not_a_crash():
    design = key11.design() | {"P": np.eye(12)}
    with pytest.raises(ConfigurationError, match=r"design\['P'\].*got ndarray"):
        key11.check_design(design)
    t = _tests("ex11")
    msg = _message(t.test_design_is_a_valid_controller, SimpleNamespace(design=lambda: design))
    assert "which is not a design" in msg


def test_ex11_a_float_number_of_samples_is_shown_as_a_float():
    t = _tests("ex11")
    student = SimpleNamespace(unwind_samples=lambda *a: float(key11.unwind_samples(*a)))
    msg = _message(t.test_unwind_samples, student, "paper Np=40 peak")
    assert "returned float 71.0, expected an int" in msg


def test_ex11_a_design_that_does_not_make_the_step_gets_no_overshoot_limits_or_compute_marks():
    """Np = Nc = 1 with a light weight on u: the speed stays at 0.50 m/s, every limit holds and
    nothing overshoots; it used to score 9 of the 13 points of part 1."""
    t = _tests("ex11")
    idle = {"Np": 1, "Nc": 1, "Q": {"u": 1.0}, "R": {"n": 0.01, "delta_s": 328.0}}
    student = SimpleNamespace(design=lambda: idle)
    assert key11.evaluate(idle).first_in_band_s is None
    for test, criterion in (
        (t.test_overshoot, "overshoot"),
        (t.test_limits_held, "limits"),
        (t.test_compute_budget, "compute"),
    ):
        msg = _message(test, student)
        assert "never reaches the 1 % band" in msg and f"the {criterion} criterion" in msg
        assert "largest error" in msg
    t.test_design_is_a_valid_controller(student)  # it is still a valid design
    # a design that makes the step late (the paper's Np = 40: settles after 87 s) keeps them
    late = key11.design() | {"Np": 40, "Nc": 10}
    assert key11.evaluate(late).first_in_band_s is not None
    t.test_compute_budget(SimpleNamespace(design=lambda: late))


# ---------------------------------------------------------------------------------------------
# through the grader: the text crosses the wire as text


def test_grader_gives_no_marks_for_numbers_as_text(tmp_path):
    student = tmp_path / "student.py"
    student.write_text(
        textwrap.dedent(
            '''
            """ex08 with the numbers of part 2 returned as text."""

            import numpy as np


            def receding_horizon_move(delta_u, u_prev):
                raise NotImplementedError


            def planned_inputs(delta_u, u_prev):
                raise NotImplementedError


            def simulate_closed_loop(controller, x0, u0, t_final, *, substeps=5, progress=False,
                                     label="", stop_on_nonfinite=True):
                raise NotImplementedError


            def perturbation_growth(J):
                J = np.asarray(J, dtype=float)
                rho = float(np.max(np.abs(np.linalg.eigvals(J))))
                gain = float(np.linalg.norm(J, 2))
                if abs(rho - 1.0) <= 1e-9:
                    verdict = "marginal"
                elif rho > 1.0:
                    verdict = "grows"
                elif gain > 1.0 + 1e-9:
                    verdict = "grows then decays"
                else:
                    verdict = "decays"
                return verdict, f"{rho:.15g}", f"{gain:.15g}"
            '''
        ),
        encoding="utf-8",
    )
    report = auv.grading.grade("ex08", student)
    numbers = [t for t in report.tests if t.name.startswith("test_perturbation_growth_numbers")]
    verdicts = [t for t in report.tests if t.name.startswith("test_perturbation_growth_verdict")]
    assert numbers and all(t.status == "failed" and t.score == 0 for t in numbers)
    assert all("text, not a number" in t.message for t in numbers)
    assert verdicts and all(t.status == "passed" for t in verdicts)


def test_a_folder_named_like_an_exercise_is_a_one_line_error(tmp_path, monkeypatch, capsys):
    """A student's own exNN_* folder beside their work was taken for the exercise and the grader
    crashed with a FileNotFoundError traceback on its missing test file."""
    notes = tmp_path / "ex04_my_attempt"
    notes.mkdir()
    (notes / "student.py").write_text("def roll_mode(speed):\n    return [0.0, 0.0]\n")
    monkeypatch.delenv("AUVLAB_EXERCISES_DIR", raising=False)
    monkeypatch.chdir(tmp_path)
    with pytest.raises(auv.grading.ExerciseNotFoundError, match="has no graded tests"):
        auv.grading.grade("ex04", notes / "student.py")
    assert cli.main(["grade", "ex04", "--student", str(notes / "student.py")]) == 2
    err = capsys.readouterr().err
    assert "has no graded tests" in err and "--exercises-dir" in err and "Traceback" not in err


def test_values_that_print_alike_are_shown_with_the_digits_that_differ():
    msg = _message(assert_close, [5516.2407], [5516.2405], name="C", rtol=1e-9)
    assert "got 5516.2407, expected 5516.2405" in msg


def test_a_float32_result_is_named():
    """float32 (7 digits) fails a 1e-9 tolerance: say so instead of only the tiny error."""
    exact = np.array([5516.240523, -13.58])
    msg = _message(assert_close, exact.astype(np.float32), exact, name="C", rtol=1e-9)
    assert "your result is float32" in msg and "float64" in msg
    assert "float32" not in _message(assert_close, exact + 1.0, exact, name="C", rtol=1e-9)
