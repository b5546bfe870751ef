"""The checks' machinery (photonmap/checks/): expectations that say what was found and what
was expected, "not written yet" found by a function's body, hybrids that grade one
function alone, and one line for a file that does not import.

The checks of each step are run by that step's test file (tests/test_emit.py, ...), and
tests/test_assignment.py holds them to the marks; here the machinery is tried on step 1A,
whose checks take a few seconds.
"""

import ast
import re
from pathlib import Path

import numpy as np
import pytest

from photonmap.checks import runner
from photonmap.checks.grading import (checks_of, expect, expect_chi_square, expect_close,
                                      expect_equal, expect_shape, expect_within_sigma, grades)
from photonmap.teach import assignment

ROOT = Path(__file__).resolve().parent.parent
EMIT = (ROOT / "photonmap" / "emit.py").read_text(encoding="utf-8")
EMIT_MARKS = ["1A.1", "1A.2", "1A.3", "1A.4"]


def write(directory, text, name="my_emit.py"):
    path = Path(directory) / name
    path.write_text(text, encoding="utf-8")
    return path


def only_written(directory, marks):
    """The emit skeleton with the functions ``marks`` written (the reference's bodies)."""
    text, _ = assignment.make_skeleton(EMIT, "emit", only=set(EMIT_MARKS) - set(marks))
    return write(directory, text)


def states(path, step="emit"):
    return {v.mark: v.state for v in runner.Submission(step, path).verdicts()}


# Checks and their expectations

def test_a_check_is_a_function_named_check_registered_for_one_mark():
    with pytest.raises(ValueError, match="starts with check_"):
        grades("1A.1")(lambda step: None)
    checks = checks_of("emit")
    assert [c.mark for c in checks] == sorted(c.mark for c in checks)   # written in order
    assert all(c.name.startswith("check_") and c.step == "emit" for c in checks)
    assert re.fullmatch(r"photonmap/checks/emit\.py:\d+", checks[0].where())


def failure(expectation, *arguments, **keywords):
    with pytest.raises(AssertionError) as error:
        expectation(*arguments, **keywords)
    return str(error.value)


def test_expectations_say_what_was_found_what_was_expected_and_the_tolerance():
    expect_close([1.0, 2.0], [1.0, 2.0 + 1e-13], "pair", rtol=1e-12)
    assert failure(expect_close, 0.5, 1.0, "stored power [W]", rtol=0.01) == (
        "stored power [W]: 0.5 where 1 was expected, within 0.01 relative")
    message = failure(expect_close, np.arange(10.0), np.zeros(10), "ramp", atol=3.5)
    assert message == ("ramp: 6 of 10 values are not as expected (within 3.5); the "
                       "farthest, at [9], is 9 where 0 was expected")
    assert "nan where 1 was expected" in failure(expect_close, np.nan, 1.0, "x", atol=1e9)
    # the expected value may broadcast to the value's shape, not the other way round
    expect_close(np.ones((4, 3)), [1.0, 1.0, 1.0], "rows", atol=0.0)
    assert "shape (4,) where (4, 3)" in failure(expect_close, np.ones(4), np.ones((4, 3)),
                                                "rows", atol=1.0)
    assert "shape (2,) where (3,)" in failure(expect_shape, np.ones(2), (3,), "a vector")
    expect_shape(np.ones((5, 3)), (None, 3), "rows of three")
    assert "1 of 3 values differ" in failure(expect_equal, [1, 2, 3], [1, 2, 4], "counts")
    assert "within 4 standard errors" in failure(expect_within_sigma, 10.0, 0.0, 1.0, "mean")
    assert "chi-square" in failure(expect_chi_square, [100, 0, 100, 0], None, "bins")
    expect_chi_square([25, 24, 26, 25], None, "bins")
    assert failure(expect, False, "said so") == "said so"


# What is written and what is not

@pytest.mark.parametrize("body, written", [
    ('    """Doc."""\n    raise NotImplementedError("f (1A.1): do it")\n', False),
    ("    raise NotImplementedError\n", False),
    ('    """Doc."""\n    raise NotImplementedError()\n', False),
    ('    """Doc."""\n    return 1\n', True),
    ("    pass\n", True),
    ('    """Doc."""\n    x = 1\n    raise NotImplementedError(x)\n', True),
    ("    raise ValueError('no')\n", True),
])
def test_a_function_is_not_written_when_its_body_only_raises_not_implemented(body, written):
    node = ast.parse("def f(x):\n" + body).body[0]
    assert runner.is_not_written(node) is (not written)


def test_a_skeleton_is_not_written_and_a_missing_function_says_so(tmp_path):
    text, _ = assignment.make_skeleton(EMIT, "emit")
    assert set(states(write(tmp_path, text)).values()) == {runner.NOT_WRITTEN}
    # the student deleted a function: it is reported, not a traceback
    tree = ast.parse(text)
    node = next(n for n in tree.body if getattr(n, "name", "") == "photon_counts")
    lines = text.splitlines(keepends=True)
    del lines[node.lineno - 1:node.end_lineno]
    lines = [line for line in lines if line.strip() != "# Assignment 1A.1"]
    verdicts = list(runner.Submission("emit", write(tmp_path, "".join(lines))).verdicts())
    assert verdicts[0].line() == ("1A.1 photon_counts: not written yet (no such function "
                                  "in my_emit.py)")
    assert {v.state for v in verdicts[1:]} == {runner.NOT_WRITTEN}


# One function graded alone

def test_one_function_is_graded_alone_with_the_reference_around_it(tmp_path):
    # Only 1A.3 is written: emit_from_light calls sample_points_on_light (1A.2), still
    # blank in the file, and gets the reference's; the others are not written yet
    path = only_written(tmp_path, ["1A.3"])
    assert states(path) == {"1A.1": runner.NOT_WRITTEN, "1A.2": runner.NOT_WRITTEN,
                            "1A.3": runner.PASSED, "1A.4": runner.NOT_WRITTEN}
    hybrid = runner.Submission("emit", path).hybrid("1A.3")
    student_function = hybrid.emit_from_light
    assert Path(student_function.__code__.co_filename) == path.resolve()
    # its own module's other marked functions are the reference's
    assert (student_function.__globals__["sample_points_on_light"].__code__.co_filename
            == str(ROOT / "photonmap" / "emit.py"))
    assert Path(hybrid.__file__) == ROOT / "photonmap" / "emit.py"


def test_a_wrong_function_fails_by_name_and_the_others_pass(tmp_path):
    # Each photon given 1% more than its flux: 1A.3 fails, saying what it found; 1A.4,
    # whose hybrid runs the reference's emit_from_light, passes
    wrong = EMIT.replace("power = np.broadcast_to(photon_power, (n, 3)).copy()",
                         "power = 1.01 * np.broadcast_to(photon_power, (n, 3))")
    assert wrong != EMIT
    lines = []
    assert runner.check_file("emit", write(tmp_path, wrong), out=lines.append) == 1
    assert lines[0].startswith("1A.1 photon_counts: passed (")
    assert lines[2].startswith("1A.3 emit_from_light: FAILED: flux of each photon [W]: ")
    assert "0.303 where 0.3 was expected" in lines[2]
    assert lines[2].endswith("[check_each_photon_carries_the_flux_given_and_leaves_off_the_light]")
    assert lines[3].startswith("1A.4 emit_photons: passed (")
    assert lines[4] == "1A: 3 of 4 functions pass, 1 failed, 0 not written yet."


def test_an_error_in_the_students_function_names_its_line(tmp_path):
    text = only_written(tmp_path, ["1A.1"]).read_text(encoding="utf-8")
    text = text.replace("    return split_count([light_weight(light) for light in lights], "
                        "count)", "    return np.ones(3) / 0.0")
    line = text.splitlines().index("    return np.ones(3) / 0.0") + 1
    verdict = next(runner.Submission("emit", write(tmp_path, text)).verdicts())
    # NumPy's floating-point errors raise in the checks, as in the test suite
    assert verdict.line() == (
        f"1A.1 photon_counts: FAILED: raised FloatingPointError: divide by zero "
        f"encountered in divide (my_emit.py, line {line}, in photon_counts) "
        "[check_photon_budget_is_split_by_power]")


def test_a_file_that_does_not_import_gets_one_line(tmp_path):
    cases = {"def f(:\n": "my_emit.py, line 1: does not parse: invalid syntax",
             "import numpy\n\nvalue = 1 / 0\n":
                 "my_emit.py: does not import: ZeroDivisionError: division by zero "
                 "(my_emit.py, line 3, in <module>)"}
    for text, line in cases.items():
        lines = []
        assert runner.check_file("emit", write(tmp_path, text), out=lines.append) == 1
        assert lines == [line]
    lines = []
    assert runner.check_file("1A", tmp_path / "nothing.py", out=lines.append) == 1
    assert lines[0].startswith(f"{tmp_path / 'nothing.py'}: cannot be read")


def test_a_step_is_named_by_module_or_by_tag():
    assert assignment.step_name("1A") == assignment.step_name("emit") == "emit"
    assert assignment.step_name("2c") == "gather"
    with pytest.raises(assignment.AssignmentError, match="not a step with an assignment: "
                                                         r"choose one of 1A \(emit\), 1B"):
        assignment.step_name("optics")
    lines = []
    assert runner.check_file("optics", "my_optics.py", out=lines.append) == 1
    assert lines[0].startswith("'optics' is not a step with an assignment")
