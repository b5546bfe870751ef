"""Shared test set-up: the implementation under test, and NumPy's floating-point traps.

Students' assignments: every test of a lecture step takes the module it tests from a
fixture, never by importing it directly. By default that is the reference module
(``photonmap.gather``); an instructor points the same tests at a student's file with

    pytest tests/test_gather.py --impl gather=path/to/my_gather.py

or through the environment: ``PHOTONMAP_IMPL_GATHER=path/to/my_gather.py pytest ...``.
The file implements the same functions as ``photonmap/gather.py`` and may import the
rest of the package (``from photonmap.support.sampling import dot``).

- ``submission("gather")`` is the file as the checks grade it (``photonmap/checks/``):
  each check runs on a hybrid of the reference and the student's one function it grades,
  exactly as ``python -m photonmap check gather FILE`` runs it;
- ``impl("gather")`` is the file as a whole module, for the tests that are not graded
  function by function (``tests/test_stability.py``).
"""

import importlib
import importlib.util
import os
from pathlib import Path

import numpy as np
import pytest

from photonmap.checks.runner import FileProblem, Submission

STEPS = ("emit", "scatter", "store", "render", "specular", "gather", "caustics", "direct",
         "sampling")
MODULES = {step: f"photonmap.{step}" for step in STEPS}     # where each step's reference is
MODULES.update(sampling="photonmap.support.sampling")
DATA = Path(__file__).parent / "data"


def pytest_addoption(parser):
    parser.addoption("--impl", action="append", default=[], metavar="STEP=PATH",
                     help="run STEP's tests against the module in PATH instead of "
                          f"photonmap.STEP (STEP is one of {', '.join(STEPS)}); may be "
                          "given more than once")


def implementations(config):
    """{step: path} from --impl options and PHOTONMAP_IMPL_<STEP> variables."""
    chosen = {}
    for step in STEPS:
        value = os.environ.get(f"PHOTONMAP_IMPL_{step.upper()}")
        if value:
            chosen[step] = value
    for option in config.getoption("--impl"):
        step, _, path = option.partition("=")
        if step not in STEPS or not path:
            raise pytest.UsageError(f"--impl {option}: expected STEP=PATH with STEP one "
                                    f"of {', '.join(STEPS)}")
        chosen[step] = path
    return chosen


def load_module(step, path):
    path = Path(path).resolve()
    if not path.exists():
        raise pytest.UsageError(f"--impl {step}={path}: no such file")
    # Named inside the package, so that a file with the package's relative imports
    # (photonmap/gather.py itself: ``from .support.sampling import dot``) loads as well as a
    # student's file with absolute ones.
    package = MODULES[step].rpartition(".")[0]          # photonmap, or photonmap.support
    spec = importlib.util.spec_from_file_location(f"{package}.student_{step}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="session")
def impl(request):
    """impl("gather") -> the gather module under test (the reference or a student's)."""
    chosen = implementations(request.config)
    cache = {}

    def get(step):
        if step not in cache:
            if step in chosen:
                cache[step] = load_module(step, chosen[step])
            else:
                cache[step] = importlib.import_module(MODULES[step])
        return cache[step]

    return get


@pytest.fixture(scope="session")
def submission(request):
    """submission("gather") -> the checks.runner.Submission under test: the file --impl
    names, graded function by function, or the reference module itself."""
    chosen = implementations(request.config)
    cache = {}

    def get(step):
        if step not in cache:
            try:
                cache[step] = Submission(step, chosen.get(step))
            except FileProblem as problem:
                pytest.fail(f"--impl {step}={chosen[step]}: {problem}", pytrace=False)
        return cache[step]

    return get


def pytest_report_header(config):
    chosen = implementations(config)
    if chosen:
        return "implementations under test: " + ", ".join(f"{s}={p}" for s, p in chosen.items())
    return None


@pytest.fixture(autouse=True)
def floating_point_traps():
    """No stage may silently make NaN or Inf: division by zero, invalid operations and
    overflow raise during every test (underflow to zero is harmless and allowed)."""
    with np.errstate(divide="raise", invalid="raise", over="raise", under="ignore"):
        yield

