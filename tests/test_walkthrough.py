"""A student's walk through each step, as lessons/README.md tells it, in a folder of their
own: ``python -m photonmap assignment STEP --out my_STEP.py``, one function copied in from
the reference, ``python -m photonmap check STEP my_STEP.py``: that function passes and
the others are not written yet; with all of them written, all pass; with one made wrong
(the survivor's power without its division by P, the radiance estimate without its 1/pi,
a pixel sample outside its pixel, Snell's law inverted, ...), the check names that
function and the property that failed, and the instructor's ``pytest tests/test_STEP.py
--impl STEP=my_STEP.py`` fails that function's checks and no other's.

The default run walks through step 2C; ``-m slow`` walks through every step.
tests/test_install.py checks the same commands from a plain install, with the repository
deleted.
"""

import ast
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

from photonmap.checks.grading import checks_of
from photonmap.teach import assignment

ROOT = Path(__file__).resolve().parent.parent

# For each step: the function made wrong, the text changed in the reference, and the
# property the check must name
WRONG = {
    "emit": ("1A.4", "light.power / counts[number]", "light.power / in_part[number]",
             "flux of the area light's photons"),
    "scatter": ("1B.3", "return power * reflectance / np.where(probability > 0.0, "
                "probability, 1.0)[:, None]", "return power * reflectance",
                "survivor power Phi rho / P"),
    "store": ("1C.2", "distance_upper_bound=max_radius", "distance_upper_bound=np.inf",
              "within max_radius"),
    "render": ("2A.3", "return np.stack([column + jitter[:, 0], row + jitter[:, 1]], axis=1)",
               "return np.stack([column + jitter[:, 0] - 0.5, row + jitter[:, 1] - 0.5], "
               "axis=1)", "samples lie outside their pixel"),
    "specular": ("2B.2", "eta = np.broadcast_to(np.asarray(eta, dtype=np.float64), "
                 "(len(direction),))", "eta = 1.0 / np.broadcast_to(np.asarray(eta, "
                 "dtype=np.float64), (len(direction),))", "Snell's law"),
    "gather": ("2C.3", "return reflectance / np.pi * irradiance",
               "return reflectance * irradiance", "(rho / pi) E"),
    "caustics": ("2D.2", "inside = (dot(direction, axis) >= cos_max) | (number == target)",
                 "inside = number == target", "photons per steradian between the axes"),
    "direct": ("L6.1", "cos_x = np.maximum(dot(normal, w), 0.0)",
               "cos_x = np.ones(len(w))", "I cos(theta) / d^2"),
}
STEPS = [pytest.param(step, marks=() if step == "gather" else pytest.mark.slow)
         for step in WRONG]


def photonmap(*arguments, cwd):
    """``python -m photonmap ARGUMENTS`` in ``cwd``: (exit status, lines printed)."""
    environment = {key: value for key, value in os.environ.items()
                   if not key.startswith("PHOTONMAP_IMPL_")}
    done = subprocess.run([sys.executable, "-m", "photonmap", *arguments], cwd=cwd,
                          env=environment, capture_output=True, text=True, timeout=600)
    return done.returncode, (done.stdout + done.stderr).splitlines()


def function_source(source, qualified):
    """The lines of the function ``name`` or ``Class.method`` in ``source``."""
    nodes = dict(assignment.functions_of(ast.parse(source)))
    node = nodes[qualified]
    lines = source.splitlines(keepends=True)
    return node.lineno, node.end_lineno, "".join(lines[node.lineno - 1:node.end_lineno])


def copy_in(path, reference, qualified):
    """Write the reference's function ``qualified`` into the student's file, as a student
    copying it would: its whole ``def``, in place of the skeleton's."""
    text = path.read_text(encoding="utf-8")
    first, last, _ = function_source(text, qualified)
    lines = text.splitlines(keepends=True)
    lines[first - 1:last] = [function_source(reference, qualified)[2]]
    path.write_text("".join(lines), encoding="utf-8")


def verdict_lines(lines, step):
    """{mark: the rest of its line} of the check's output."""
    return {match.group(1): match.group(2) for match in
            (re.match(r"^(\S+) \S+: (.*)$", line) for line in lines) if match
            and match.group(1) in {mark for mark, _ in marks_of(step)}}


def marks_of(step):
    source = (ROOT / "photonmap" / f"{step}.py").read_text(encoding="utf-8")
    return [(mark, name) for mark, name, _ in assignment.marked_functions(source, step)]


def failing_checks(step, path, junit):
    """The checks that fail under ``pytest tests/test_STEP.py --impl STEP=path``: {mark:
    {check name}}."""
    environment = {key: value for key, value in os.environ.items()
                   if not key.startswith("PHOTONMAP_IMPL_")}
    subprocess.run([sys.executable, "-m", "pytest", f"tests/test_{step}.py", "-p",
                    "no:cacheprovider", "-k", "test_each_function_alone",
                    f"--impl={step}={path}", f"--junitxml={junit}"], cwd=ROOT,
                   env=environment, capture_output=True, text=True, timeout=600)
    failing = {}
    for case in ElementTree.parse(junit).getroot().iter("testcase"):
        if any(child.tag in ("failure", "error") for child in case):
            mark, name = re.fullmatch(r"test_each_function_alone\[(\S+?)-(check_\w+)\]",
                                      case.get("name")).groups()
            failing.setdefault(mark, set()).add(name)
    return failing


@pytest.mark.parametrize("step", STEPS)
def test_a_student_writes_the_step_function_by_function(step, tmp_path):
    reference = (ROOT / "photonmap" / f"{step}.py").read_text(encoding="utf-8")
    marks = marks_of(step)
    tag = assignment.TAGS[step]
    folder = tmp_path / "student"
    folder.mkdir()
    mine = folder / f"my_{step}.py"

    # The assignment, from a folder of the student's own
    status, lines = photonmap("assignment", step, "--out", mine.name, cwd=folder)
    assert status == 0, lines
    assert f"python -m photonmap check {step} {mine.name}" in "\n".join(lines)

    # One function written (the one to be made wrong below): it passes, alone
    wrong_mark, old, new, named = WRONG[step]
    names = dict(marks)
    copy_in(mine, reference, names[wrong_mark])
    status, lines = photonmap("check", tag, mine.name, cwd=folder)
    verdicts = verdict_lines(lines, step)
    assert status == 1, lines
    assert verdicts.pop(wrong_mark).startswith("passed ("), lines
    assert set(verdicts.values()) == {"not written yet"}, lines
    assert lines[-1] == (f"{tag}: 1 of {len(marks)} functions pass, 0 failed, "
                         f"{len(marks) - 1} not written yet."), lines

    # All of them written: all pass, and the step is done
    for _, name in marks:
        copy_in(mine, reference, name)
    status, lines = photonmap("check", step, mine.name, cwd=folder)
    assert status == 0, lines
    assert all(verdict.startswith("passed (") for verdict in verdict_lines(lines, step).values())
    assert lines[-1] == f"{tag}: all {len(marks)} functions pass: the step is done.", lines

    # One made wrong: the check names it and the property; the others pass
    text = mine.read_text(encoding="utf-8")
    assert text.count(old) == 1, f"{step}: the text to make wrong is not in the file once"
    mine.write_text(text.replace(old, new), encoding="utf-8")
    status, lines = photonmap("check", step, mine.name, cwd=folder)
    verdicts = verdict_lines(lines, step)
    assert status == 1, lines
    failed = verdicts.pop(wrong_mark)
    assert failed.startswith("FAILED: ") and named in failed, lines
    assert all(verdict.startswith("passed (") for verdict in verdicts.values()), lines

    # The instructor's pytest agrees: that function's checks fail, no other's, and the
    # first check the command names is among them
    failing = failing_checks(step, mine, tmp_path / "marks.xml")
    assert set(failing) == {wrong_mark}, failing
    first = re.search(r"\[(check_\w+)\]$", failed).group(1)
    assert first in failing[wrong_mark]
    assert failing[wrong_mark] <= {check.name for check in checks_of(step)
                                   if check.mark == wrong_mark}
