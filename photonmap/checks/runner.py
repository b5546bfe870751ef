"""Grading a student's file function by function, each on a hybrid with the reference.

To grade the function marked X of a student's ``my_scatter.py``, the runner builds a
hybrid from two fresh modules, both executed anew for every check:

- a copy of the reference step (``photonmap/scatter.py``) whose function X is the
  student's, so that the reference's callers of X (``trace_photons`` calling
  ``survivor_power``) call the student's;
- a copy of the student's file whose other marked functions are the reference's, so that
  the student's X, when it calls them, runs with the reference standing in for them.

The check is handed the first: the reference step with the student's X in it. A method
is marked ``Class.method`` and swapped on the class. A marked function whose body (after
its docstring) is only ``raise NotImplementedError(...)`` is "not written yet" and its
checks are not run. Every check runs with NumPy's floating-point errors raising, as the
test suite does (division by zero, invalid operations and overflow).
"""

import ast
import importlib.util
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..teach import assignment
from .grading import PACKAGE_DIR, checks_of

PASSED = "passed"
FAILED = "FAILED"
NOT_WRITTEN = "not written yet"
MISSING = "missing"
WRITTEN = "written"              # before its checks have run


class NotWritten(AssertionError):
    """A check of a function that is not written yet (pytest shows it as a failure)."""


@dataclass(frozen=True)
class Verdict:
    """What the checks say of one marked function."""

    mark: str
    name: str
    state: str            # PASSED, FAILED, NOT_WRITTEN or MISSING
    checks: int           # the function's checks (all of them pass, for PASSED)
    message: str = ""     # for FAILED: the first failing check's message, and its name

    def line(self):
        if self.state == PASSED:
            return f"{self.mark} {self.name}: passed ({self.checks} "\
                   f"check{'s' if self.checks != 1 else ''})"
        if self.state == FAILED:
            return f"{self.mark} {self.name}: FAILED: {self.message}"
        return f"{self.mark} {self.name}: {self.message or self.state}"


class FileProblem(Exception):
    """The student's file cannot be read, parsed or imported: one line says why."""


def load_file(path, name):
    """A fresh module executed from ``path``, named inside the package (``photonmap.NAME``)
    so that a file with the package's relative imports loads as well as one without."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def get_function(module, qualified):
    """The function ``name`` or the raw class attribute ``Class.method`` of ``module``."""
    owner, _, name = qualified.rpartition(".")
    if not owner:
        return getattr(module, name)
    return vars(getattr(module, owner))[name]


def put_function(module, qualified, value):
    owner, _, name = qualified.rpartition(".")
    setattr(getattr(module, owner) if owner else module, name, value)


def is_not_written(node):
    """The function's body, after its docstring, is only ``raise NotImplementedError``."""
    body = node.body[1:] if assignment.docstring_end(node) else node.body
    if len(body) != 1 or not isinstance(body[0], ast.Raise) or body[0].exc is None:
        return False
    raised = body[0].exc.func if isinstance(body[0].exc, ast.Call) else body[0].exc
    return isinstance(raised, ast.Name) and raised.id == "NotImplementedError"


def where_in(error, path):
    """`` (my_scatter.py, line 87, in survivor_power)``: the innermost frame of the
    exception's traceback in the student's file, or "" if none is there."""
    frames = [frame for frame in traceback.extract_tb(error.__traceback__)
              if Path(frame.filename).resolve() == path]
    if not frames:
        return ""
    frame = frames[-1]
    return f" ({path.name}, line {frame.lineno}, in {frame.name})"


class Submission:
    """A student's file for one step (or, with ``path=None``, the reference itself).

    Parameters
    ----------
    step : str, the step's module name ("scatter") or its tag ("1B")
    path : str or Path, the student's file; None grades the reference module

    Raises FileProblem, with one line, if the file cannot be parsed or imported.
    """

    def __init__(self, step, path=None):
        try:
            self.step = assignment.step_name(step)
        except assignment.AssignmentError as error:
            raise FileProblem(str(error)) from None
        self.reference_path = PACKAGE_DIR / f"{self.step}.py"
        reference_source = self.reference_path.read_text(encoding="utf-8")
        self.marks = [(mark, name) for mark, name, _ in
                      assignment.marked_functions(reference_source, self.step)]
        self.path = None if path is None else Path(path).resolve()
        self.states = {mark: WRITTEN for mark, _ in self.marks}
        if self.path is None:
            return
        self.states = self.read_states()
        self.load_student()           # once, so that a file that does not import says so

    def read_states(self):
        """{mark: WRITTEN, NOT_WRITTEN or MISSING}, read from the file by ``ast``."""
        try:
            source = self.path.read_text(encoding="utf-8")
        except OSError as error:
            raise FileProblem(f"{self.path}: cannot be read: {error.strerror}") from None
        try:
            tree = ast.parse(source, filename=str(self.path))
        except SyntaxError as error:
            raise FileProblem(f"{self.path.name}, line {error.lineno}: does not parse: "
                              f"{error.msg}") from None
        functions = dict(assignment.functions_of(tree))
        return {mark: (MISSING if name not in functions else
                       NOT_WRITTEN if is_not_written(functions[name]) else WRITTEN)
                for mark, name in self.marks}

    def load_student(self):
        try:
            return load_file(self.path, f"photonmap.student_{self.step}")
        except Exception as error:
            raise FileProblem(f"{self.path.name}: does not import: "
                              f"{type(error).__name__}: {error}"
                              f"{where_in(error, self.path)}") from None

    def hybrid(self, mark):
        """The reference step, fresh, with the student's function ``mark`` in it, and the
        student's function seeing the reference's versions of the step's other marks."""
        reference = load_file(self.reference_path, f"photonmap.reference_{self.step}")
        if self.path is None:
            return reference
        student = self.load_student()
        for other, name in self.marks:
            if other != mark:
                put_function(student, name, get_function(reference, name))
        name = dict(self.marks)[mark]
        put_function(reference, name, get_function(student, name))
        return reference

    def run(self, check):
        """Run one check on its hybrid; raises NotWritten, or what the check raises."""
        state = self.states[check.mark]
        if state != WRITTEN:
            name = dict(self.marks)[check.mark]
            raise NotWritten(f"{check.mark} {name}: {describe_state(state, self.path)}")
        step = self.hybrid(check.mark)
        with np.errstate(divide="raise", invalid="raise", over="raise", under="ignore"):
            check.function(step)

    def verdict(self, mark, checks):
        """The verdict on the function ``mark``: its checks run until the first failure."""
        name = dict(self.marks)[mark]
        mine = [check for check in checks if check.mark == mark]
        state = self.states[mark]
        if state != WRITTEN:
            return Verdict(mark, name, state, len(mine), describe_state(state, self.path))
        for check in mine:
            try:
                self.run(check)
            except AssertionError as error:
                message = str(error) or f"an assertion failed in {check.where()}"
                return Verdict(mark, name, FAILED, len(mine), f"{message} [{check.name}]")
            except Exception as error:
                return Verdict(mark, name, FAILED, len(mine),
                               f"raised {type(error).__name__}: {error}"
                               f"{where_in(error, self.path) if self.path else ''} "
                               f"[{check.name}]")
        return Verdict(mark, name, PASSED, len(mine))

    def verdicts(self):
        """One verdict for each marked function, in the order of the marks, each as soon
        as its checks have run."""
        checks = checks_of(self.step)
        for mark, _ in self.marks:
            yield self.verdict(mark, checks)


def describe_state(state, path):
    if state == MISSING:
        return f"not written yet (no such function in {path.name})"
    return NOT_WRITTEN


def summary(step, verdicts):
    """The last line: how many functions passed, failed, are still to write."""
    tag = assignment.TAGS[step]
    counts = {state: sum(v.state == state for v in verdicts)
              for state in (PASSED, FAILED, NOT_WRITTEN, MISSING)}
    if counts[PASSED] == len(verdicts):
        return f"{tag}: all {len(verdicts)} functions pass: the step is done."
    to_write = counts[NOT_WRITTEN] + counts[MISSING]
    return (f"{tag}: {counts[PASSED]} of {len(verdicts)} functions pass, "
            f"{counts[FAILED]} failed, {to_write} not written yet.")


def check_file(step, path, out=print):
    """Grade ``path`` against ``step``, printing one line per marked function and a
    summary through ``out``. Returns the exit status: 0 when every function is written
    and passes its checks, 1 otherwise."""
    try:
        submission = Submission(step, path)
    except FileProblem as problem:
        out(str(problem))
        return 1
    verdicts = []
    for verdict in submission.verdicts():
        out(verdict.line())
        verdicts.append(verdict)
    out(summary(submission.step, verdicts))
    return 0 if all(v.state == PASSED for v in verdicts) else 1
