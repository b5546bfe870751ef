"""The assignments: a step's skeleton blanks its physics, the checks grade each function
alone, and one mark ties a function to its lesson, its row of ASSIGNMENTS.md and its checks.

``python -m photonmap assignment STEP`` writes photonmap/STEP.py with the bodies of its
marked functions (``# Assignment 2C.1`` on the line above the ``def``) taken out
(photonmap/teach/assignment.py); ``python -m photonmap check STEP FILE`` grades them one
at a time (photonmap/checks/). Checked here, for every step with an assignment:

- 2 to 8 functions are marked, with the step's tag: 2C.1, 2C.2, ...; the skeleton
  imports and keeps every name, signature, docstring, dataclass field and constant of the
  reference, and every function that is not marked (the plumbing) word for word; each
  marked function raises NotImplementedError naming ``STEP.function (mark):``;
- one mark ties each marked function to the rest: it is on the function's line of the
  step's lesson (the exercises cell), on the function's row of lessons/ASSIGNMENTS.md,
  whose last cell names the checks that grade it, and on exactly those checks
  (``@grades("2C.1")`` in photonmap/checks/STEP.py); every marked function has checks;
- the skeleton is "not written yet", function by function, to the check command and to
  ``pytest tests/test_STEP.py --impl STEP=my_STEP.py`` (run as an instructor would, in a
  subprocess), where every check fails naming its own function and every other test
  passes; the reference module, given by path like a student's file, passes every check;
- each function's checks catch a mistake a student makes in it (one per function:
  the survivor's power without its division by P, a cone filter left unnormalised, ...),
  and the function made wrong fails alone;
- (slow) one function at a time: written alone, it passes and the others are not
  written yet; blanked alone, it is the only one not written.
"""

import ast
import dataclasses
import inspect
import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

from photonmap.checks import runner
from photonmap.checks.grading import checks_of
from photonmap.teach import assignment
from photonmap.__main__ import main

ROOT = Path(__file__).resolve().parent.parent
LESSONS = {"emit": "01_emit", "scatter": "02_scatter", "store": "03_store",
           "render": "06a_eye_rays", "specular": "06b_specular", "gather": "04_gather",
           "caustics": "05_caustics", "direct": "06_render"}


def reference_source(step):
    path = ROOT / "photonmap" / f"{step}.py"
    assert path.exists(), f"photonmap/{step}.py is missing"
    return path.read_text(encoding="utf-8")


def marks_of(step):
    """[(mark, qualified name)] of the step's marked functions, in the marks' order."""
    return [(mark, name) for mark, name, _ in
            assignment.marked_functions(reference_source(step), step)]


def skeleton(step, directory, only=None):
    """Write the step's skeleton (only the marks ``only`` blanked, if given)."""
    text, blanked = assignment.make_skeleton(reference_source(step), step, only=only)
    out = Path(directory) / f"my_{step}.py"
    out.write_text(text, encoding="utf-8")
    return out, blanked


def registered(step):
    """{mark: sorted names of the checks registered for it} from photonmap/checks/STEP.py."""
    found = {}
    for check in checks_of(step):
        found.setdefault(check.mark, []).append(check.name)
    return {mark: sorted(names) for mark, names in found.items()}


def none_arguments(function):
    """None for every parameter without a default: a blanked body raises before use."""
    positional, keywords = [], {}
    for parameter in inspect.signature(function).parameters.values():
        if parameter.default is not inspect.Parameter.empty:
            continue
        if parameter.kind == parameter.KEYWORD_ONLY:
            keywords[parameter.name] = None
        elif parameter.kind in (parameter.POSITIONAL_ONLY, parameter.POSITIONAL_OR_KEYWORD):
            positional.append(None)
    return positional, keywords


def resolve(module, qualified):
    """The function object for ``name`` or ``Class.method`` (a property's getter)."""
    owner, _, name = qualified.rpartition(".")
    if not owner:
        return getattr(module, name)
    attribute = inspect.getattr_static(getattr(module, owner), name)
    if isinstance(attribute, property):
        return attribute.fget
    if isinstance(attribute, (staticmethod, classmethod)):
        return attribute.__func__
    return attribute


# The marks

@pytest.mark.parametrize("step", assignment.STEPS)
def test_each_step_marks_two_to_eight_functions_with_its_tag(step):
    marks = marks_of(step)
    tag = assignment.TAGS[step]
    assert 2 <= len(marks) <= 8, marks
    assert [mark for mark, _ in marks] == [f"{tag}.{n}" for n in range(1, len(marks) + 1)]


def test_marks_that_break_the_rules_are_refused():
    good = "# Assignment 2C.1\ndef a(x):\n    return x\n\n\n# Assignment 2C.2\ndef b(x):\n" \
           "    return x\n"
    assert [mark for mark, _, _ in assignment.marked_functions(good, "gather")] == [
        "2C.1", "2C.2"]
    cases = {
        "the marks of gather are 2C.N": good.replace("2C.2", "1A.2"),
        "numbered": good.replace("2C.2", "2C.3"),
        "1 functions marked": good.replace("# Assignment 2C.2\n", ""),
        "special method": "class P:\n    # Assignment 2C.1\n    def __len__(self):\n"
                          "        return 0\n\n    # Assignment 2C.2\n    def b(self):\n"
                          "        return 1\n",
        "one-line function": good.replace("def b(x):\n    return x", "def b(x): return x"),
    }
    for reason, source in cases.items():
        with pytest.raises(assignment.AssignmentError, match=reason):
            assignment.marked_functions(source, "gather")


def test_not_a_step_is_refused():
    with pytest.raises(assignment.AssignmentError, match="not a lecture step"):
        assignment.step_source("optics")


# The skeleton as a module

@pytest.mark.parametrize("step", assignment.STEPS)
def test_skeleton_blanks_the_physics_and_keeps_the_rest(step, tmp_path):
    reference = __import__(f"photonmap.{step}", fromlist=["_"])
    path, blanked = skeleton(step, tmp_path)
    assert blanked == marks_of(step)
    student = assignment.load_module_file(path, f"skeleton_{step}")
    assert inspect.getdoc(student) == inspect.getdoc(reference)

    # Every public name of the reference is there, with the same signature and docstring
    for name, value in vars(reference).items():
        if name.startswith("_") or inspect.ismodule(value):
            continue
        if getattr(value, "__module__", reference.__name__) != reference.__name__:
            continue                     # imported from elsewhere (np, cKDTree, ...)
        assert hasattr(student, name), f"{step}.{name} is missing from the skeleton"
        if inspect.isfunction(value):
            assert inspect.signature(getattr(student, name)) == inspect.signature(value)
            assert inspect.getdoc(getattr(student, name)) == inspect.getdoc(value)
        elif dataclasses.is_dataclass(value):
            assert ([f.name for f in dataclasses.fields(getattr(student, name))]
                    == [f.name for f in dataclasses.fields(value)])
        elif not inspect.isclass(value):
            assert getattr(student, name) == value, f"{step}.{name}: constant changed"

    # Every marked function raises, naming itself and its mark
    for mark, qualified in blanked:
        function = resolve(student, qualified)
        assert inspect.signature(function) == inspect.signature(resolve(reference, qualified))
        positional, keywords = none_arguments(function)
        with pytest.raises(NotImplementedError,
                           match=f"^{step}\\.{qualified} \\({re.escape(mark)}\\): \\S"):
            function(*positional, **keywords)

    # Every other function, the plumbing, is kept word for word
    source, text = reference_source(step), path.read_text(encoding="utf-8")
    skeleton_nodes = dict(assignment.functions_of(ast.parse(text)))
    names = {name for _, name in blanked}
    kept = 0
    for name, node in assignment.functions_of(ast.parse(source)):
        if name not in names:
            assert (ast.get_source_segment(text, skeleton_nodes[name])
                    == ast.get_source_segment(source, node)), f"{step}.{name} changed"
            kept += 1
    assert kept or step in ("gather", "direct"), f"{step}: no plumbing kept"

    # No relative import is left: the file works from anywhere
    assert "from ." not in text


def test_gather_blanks_its_three_functions(tmp_path):
    """A module small enough to list: its three functions are all physics."""
    path, blanked = skeleton("gather", tmp_path)
    assert blanked == [("2C.1", "filter_weights"), ("2C.2", "irradiance_estimate"),
                       ("2C.3", "radiance_estimate")]
    student = assignment.load_module_file(path, "skeleton_gather_rule")
    from photonmap import gather
    assert student.FILTERS == gather.FILTERS and student.GAUSS_ALPHA == gather.GAUSS_ALPHA


def test_one_mark_at_a_time(tmp_path):
    """``only`` blanks the marks it names and keeps the others' bodies."""
    path, blanked = skeleton("gather", tmp_path, only={"2C.3"})
    assert blanked == [("2C.3", "radiance_estimate")]
    student = assignment.load_module_file(path, "skeleton_gather_one")
    import numpy as np
    assert np.all(student.filter_weights(np.zeros((1, 2)), np.ones((1, 1)), "box") == 1)
    with pytest.raises(NotImplementedError, match=r"^gather\.radiance_estimate \(2C\.3\)"):
        student.radiance_estimate(None, None, None, None, k=1, max_radius=1.0)


# One mark ties the function to its lesson, its line in ASSIGNMENTS.md and its tests

def exercises_cell(step):
    source = (ROOT / "lessons" / "src" / f"{LESSONS[step]}.py").read_text(encoding="utf-8")
    assert "# ## Exercises" in source, f"{LESSONS[step]} has no exercises cell"
    return source.rsplit("# ## Exercises", 1)[1]


def assignments_rows():
    """{mark: [cells]} of lessons/ASSIGNMENTS.md's table of marked functions."""
    rows = {}
    for line in (ROOT / "lessons" / "ASSIGNMENTS.md").read_text(encoding="utf-8").splitlines():
        cells = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if line.startswith("|") and re.fullmatch(r"(\d[A-D]|L\d+)\.\d+", cells[0]):
            rows[cells[0]] = cells
    return rows


@pytest.mark.parametrize("step", assignment.STEPS)
def test_each_mark_is_in_the_lesson_the_assignments_page_and_the_checks(step):
    cell = exercises_cell(step)
    rows = assignments_rows()
    checks = registered(step)
    for mark, name in marks_of(step):
        assert any(mark in line and f"`{name}`" in line for line in cell.splitlines()), (
            f"{LESSONS[step]}'s exercises do not name {mark} `{name}`")
        assert mark in rows, f"ASSIGNMENTS.md has no row for {mark}"
        assert rows[mark][1] == f"`{name}`", rows[mark]
        assert checks.get(mark), f"no check of photonmap/checks/{step}.py grades {mark}"
        assert sorted(re.findall(r"`(check_\w+)`", rows[mark][-1])) == checks[mark], (
            f"ASSIGNMENTS.md's {mark} row does not name the checks registered for {mark}")
    step_marks = {mark for mark, _ in marks_of(step)}
    assert set(checks) <= step_marks, (
        f"photonmap/checks/{step}.py grades marks that are not {step}'s: "
        f"{sorted(set(checks) - step_marks)}")
    tag = assignment.TAGS[step]
    assert {mark for mark in rows if mark.startswith(tag + ".")} == step_marks
    # the lesson's exercises give the commands a student runs
    assert f"python -m photonmap assignment {step} --out my_{step}.py" in cell
    assert f"python -m photonmap check {step} my_{step}.py" in cell


# The command line

def test_command_writes_the_skeleton_and_will_not_overwrite(tmp_path, capsys):
    out = tmp_path / "my_gather.py"
    assert main(["assignment", "gather", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"python -m photonmap check gather {out}" in printed
    assert "2C.2 irradiance_estimate" in printed
    text = out.read_text(encoding="utf-8")
    assert "raise NotImplementedError('gather.irradiance_estimate (2C.2): " in text

    out.write_text("# a student's work\n", encoding="utf-8")
    assert main(["assignment", "gather", "--out", str(out)]) == 2
    assert "exists" in capsys.readouterr().err
    assert out.read_text(encoding="utf-8") == "# a student's work\n"
    assert main(["assignment", "gather", "--out", str(out), "--force"]) == 0
    assert out.read_text(encoding="utf-8") == text


# Grading the skeleton and the reference

def run_step_tests(step, implementation, junit, extra=()):
    """``pytest tests/test_STEP.py --impl STEP=PATH`` in a subprocess:
    (rc, output, [(test function, [failure messages], skipped)])."""
    environment = {key: value for key, value in os.environ.items()
                   if not key.startswith("PHOTONMAP_IMPL_")}
    command = [sys.executable, "-m", "pytest", f"tests/test_{step}.py",
               "-p", "no:cacheprovider", f"--impl={step}={implementation}",
               f"--junitxml={junit}", *extra]
    result = subprocess.run(command, cwd=ROOT, env=environment, capture_output=True,
                            text=True, timeout=600)
    cases = []
    for case in ElementTree.parse(junit).getroot().iter("testcase"):
        problems = [child.get("message", "") for child in case
                    if child.tag in ("failure", "error")]
        skipped = any(child.tag == "skipped" for child in case)
        cases.append((case.get("name"), problems, skipped))
    return result.returncode, result.stdout + result.stderr, cases


@pytest.mark.parametrize("step", assignment.STEPS)
def test_the_skeleton_is_not_written_yet_function_by_function(step, tmp_path):
    path, _ = skeleton(step, tmp_path)
    marks = marks_of(step)
    lines = []
    assert runner.check_file(step, path, out=lines.append) == 1
    assert lines[:-1] == [f"{mark} {name}: not written yet" for mark, name in marks]
    assert lines[-1] == (f"{assignment.TAGS[step]}: 0 of {len(marks)} functions pass, "
                         f"0 failed, {len(marks)} not written yet.")

    # The instructor's pytest: each check fails, naming its own function; the rest pass
    rc, output, cases = run_step_tests(step, path, tmp_path / "skeleton.xml")
    assert rc == 1, output
    names = dict(marks)
    checks = checks_of(step)
    failed = {}
    for case, problems, skipped in cases:
        assert not skipped, f"{case} was skipped:\n{output}"
        match = re.fullmatch(r"test_each_function_alone\[(\S+?)-(check_\w+)\]", case)
        if not match:
            assert not problems, f"{case} fails against the skeleton but grades no mark"
            continue
        mark, check = match.groups()
        assert problems == [f"photonmap.checks.runner.NotWritten: {mark} {names[mark]}: "
                            "not written yet"], (case, problems)
        failed[(mark, check)] = True
    assert set(failed) == {(check.mark, check.name) for check in checks}, output


@pytest.mark.parametrize("step", assignment.STEPS)
def test_the_reference_given_as_a_students_file_passes_every_check(step):
    reference = ROOT / "photonmap" / f"{step}.py"
    lines = []
    assert runner.check_file(step, reference, out=lines.append) == 0, "\n".join(lines)
    assert lines[-1] == (f"{assignment.TAGS[step]}: all {len(marks_of(step))} functions "
                         "pass: the step is done.")


# Each function's checks catch a mistake in it: the reference's text, made wrong

MISTAKES = {
    "1A.1": ("split_count([light_weight(light) for light in lights], count)",
             "split_count([1.0 for light in lights], count)"),
    "1A.2": ("cumulative = np.cumsum(light.triangle_area)",
             "cumulative = np.arange(1.0, len(light.triangle_area) + 1.0)"),
    "1A.3": ("direction = cosine_directions(normal, rng=rng)",
             "direction = -cosine_directions(normal, rng=rng)"),
    "1A.4": ("light.power / counts[number]", "light.power / in_part[number]"),
    "1B.1": ("return p_d / total, p_s / total, p_t / total", "return p_d, p_s, p_t"),
    "1B.2": ("outcome = (xi >= p_d).astype(np.uint8)", "outcome = (xi > p_d).astype(np.uint8)"),
    "1B.3": ("return power * reflectance / np.where(probability > 0.0, probability, "
             "1.0)[:, None]", "return power * reflectance"),
    "1B.4": ("np.where((u < fresnel)[:, None], reflected, refracted)",
             "np.where((u > fresnel)[:, None], reflected, refracted)"),
    "1B.5": ("path[:d] = INDIRECT", "path[:d] = DIRECT"),
    "1B.6": ("for bounce in range(max_bounces):", "for bounce in range(max_bounces - 1):"),
    "1C.1": ("take(power, cached), take(facing[0], cached)",
             "take(power, cached), take(facing[1], cached)"),
    "1C.2": ("distance_upper_bound=max_radius", "distance_upper_bound=np.inf"),
    "2A.1": ("right = np.cross(forward, camera.up)", "right = np.cross(camera.up, forward)"),
    "2A.2": ("half_small = np.tan(np.radians(camera.fov) / 2.0)",
             "half_small = np.tan(np.radians(camera.fov))"),
    "2A.3": ("return np.stack([column + jitter[:, 0], row + jitter[:, 1]], axis=1)",
             "return np.stack([column + jitter[:, 0] - 0.5, row + jitter[:, 1] - 0.5], axis=1)"),
    "2A.4": ("y_ndc = 1.0 - 2.0 * film[:, 1] / camera.height",
             "y_ndc = 2.0 * film[:, 1] / camera.height - 1.0"),
    "2A.5": ("entering = dot(direction, hits.geometric_normal) < 0.0",
             "entering = dot(direction, hits.geometric_normal) != 0.0"),
    "2B.1": ("return direction - 2.0 * dot(direction, normal)[:, None] * normal",
             "return direction + 2.0 * dot(direction, normal)[:, None] * normal"),
    "2B.2": ("eta = np.broadcast_to(np.asarray(eta, dtype=np.float64), (len(direction),))",
             "eta = 1.0 / np.broadcast_to(np.asarray(eta, dtype=np.float64), (len(direction),))"),
    "2B.3": ("return np.where(total, 1.0, 0.5 * (r_s * r_s + r_p * r_p))",
             "return np.where(total, 1.0, r_s * r_s)"),
    "2B.4": ("refracted_weight = transmission * ((1.0 - fresnel) * radiance_scale(eta))[:, None]",
             "refracted_weight = transmission * (1.0 - fresnel)[:, None]"),
    "2B.5": ("total = p_reflected + refracted_weight.max(axis=1) * eta ** 2",
             "total = p_reflected + refracted_weight.max(axis=1)"),
    "2B.6": ("new_weight = np.concatenate([weight * w_r, weight * w_t])",
             "new_weight = np.concatenate([w_r, w_t])"),
    "2B.7": ("                  / probability[:, None])", "                  )"),
    "2C.1": ("return (1.0 - distance / (CONE_K * radius)) / (1.0 - 2.0 / (3.0 * CONE_K))",
             "return 1.0 - distance / (CONE_K * radius)"),
    "2C.2": ("counts = inside & (agree >= normal_cos)", "counts = inside"),
    "2C.3": ("return reflectance / np.pi * irradiance", "return reflectance * irradiance"),
    "2D.1": ("return axis, cos_max, 2.0 * np.pi * (1.0 - cos_max)",
             "return axis, cos_max, np.pi * (1.0 - cos_max)"),
    "2D.2": ("inside = (dot(direction, axis) >= cos_max) | (number == target)",
             "inside = number == target"),
    "2D.3": ("power = intensity_towards(light, light_normal, direction, pdf_area) / "
             "density[:, None]", "power = intensity_towards(light, light_normal, "
             "direction, pdf_area) / n"),
    "2D.4": ("filter=CAUSTIC_FILTER", 'filter="box"'),
    "L6.1": ("cos_x = np.maximum(dot(normal, w), 0.0)", "cos_x = np.ones(len(w))"),
    "L6.2": ("visible = lit[~tracer.occluded(origin, take(target, lit))]", "visible = lit"),
}


def all_marks():
    return [(step, mark, name) for step in assignment.STEPS for mark, name in marks_of(step)]


def test_every_function_has_a_mistake_its_checks_must_catch():
    assert sorted(MISTAKES) == sorted(mark for _, mark, _ in all_marks())


@pytest.mark.parametrize("step, mark, name", all_marks(), ids=[m for _, m, _ in all_marks()])
def test_each_functions_checks_catch_a_mistake_in_it(step, mark, name, tmp_path):
    reference = reference_source(step)
    old, new = MISTAKES[mark]
    assert reference.count(old) == 1, f"{mark}: the text to make wrong is not in {step}.py once"
    path = tmp_path / f"my_{step}.py"
    path.write_text(reference.replace(old, new), encoding="utf-8")
    submission = runner.Submission(step, path)
    verdict = submission.verdict(mark, checks_of(step))
    assert verdict.state == runner.FAILED, f"{mark} {name} made wrong ({new}): {verdict.line()}"
    assert verdict.line().startswith(f"{mark} {name}: FAILED: ")


# One function at a time

@pytest.mark.slow
@pytest.mark.parametrize("step", assignment.STEPS)
def test_each_function_passes_written_alone_and_is_alone_when_blanked_alone(step, tmp_path):
    """Written alone and blanked alone, function by function."""
    marks = marks_of(step)
    everything = {mark for mark, _ in marks}
    for mark, name in marks:
        path, _ = skeleton(step, tmp_path, only=everything - {mark})
        states = {v.mark: v.state for v in runner.Submission(step, path).verdicts()}
        assert states == {other: runner.PASSED if other == mark else runner.NOT_WRITTEN
                          for other in everything}, f"{mark} {name} written alone: {states}"
        path, _ = skeleton(step, tmp_path, only={mark})
        states = {v.mark: v.state for v in runner.Submission(step, path).verdicts()}
        assert states == {other: runner.NOT_WRITTEN if other == mark else runner.PASSED
                          for other in everything}, f"{mark} {name} blanked alone: {states}"
