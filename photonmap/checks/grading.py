"""What a check is: a function registered for one mark, and the expectations it states.

A check module (``photonmap/checks/scatter.py``) holds functions such as

    @grades("1B.3")
    def check_survivor_power_is_phi_rho_over_p(step):
        power = step.survivor_power(...)
        expect_close(power, expected, "survivor power Phi rho / P", rtol=1e-12)

``step`` is the module under test (a hybrid whose function 1B.3 is the student's). The
expectations raise AssertionError with a message a student can act on: the property, the
value found, the value expected and the tolerance, as in "stored power in a closed white
box: (5.12, 5.12, 5.12) W where (6.28, 6.28, 6.28) W was expected, within 0.0812".
"""

import importlib
import importlib.util
from dataclasses import dataclass
from pathlib import Path

import numpy as np

PACKAGE_DIR = Path(__file__).resolve().parent.parent        # photonmap/
ALPHA = 1e-4              # significance of the checks' statistical tests


@dataclass(frozen=True)
class Check:
    """One check: ``function(step)`` grades the function marked ``mark`` of ``step``."""

    step: str             # the step's module name: "scatter"
    mark: str             # "1B.3"
    function: object

    @property
    def name(self):
        return self.function.__name__

    def where(self):
        """``photonmap/checks/scatter.py:123``, for a reader who wants the check's code."""
        code = self.function.__code__
        return f"photonmap/checks/{Path(code.co_filename).name}:{code.co_firstlineno}"


def grades(mark):
    """Register the decorated ``check_...(step)`` function as a check of ``mark`` alone."""
    def register(function):
        if not function.__name__.startswith("check_"):
            raise ValueError(f"{function.__name__}: a check's name starts with check_")
        function.grades = mark
        return function
    return register


def checks_of(step):
    """The checks of ``step`` (its module name, "scatter"), in the order they are written."""
    module = importlib.import_module(f"photonmap.checks.{step}")
    functions = [value for value in vars(module).values()
                 if callable(value) and hasattr(value, "grades")
                 and getattr(value, "__module__", None) == module.__name__]
    functions.sort(key=lambda function: function.__code__.co_firstlineno)
    return [Check(step, function.grades, function) for function in functions]


def check_id(check):
    """A check's name in pytest's listing: ``1B.3-check_survivor_power_is_phi_rho_over_p``."""
    return f"{check.mark}-{check.name}"


# Other steps' reference modules, around a function under test

def reference_module(step, **replaced):
    """A fresh copy of the reference module ``photonmap.STEP`` with the names ``replaced``
    bound to the objects given: the reference standing in around a function of another
    step (the photon pass, run with a student's ``store.cache_photons``)."""
    path = PACKAGE_DIR / f"{step}.py"
    spec = importlib.util.spec_from_file_location(f"photonmap.reference_{step}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for name, value in replaced.items():
        if not hasattr(module, name):
            raise AttributeError(f"photonmap.{step} has no {name} to replace")
        setattr(module, name, value)
    return module


# Expectations: each raises AssertionError saying what was found and what was expected

def show(value):
    """A short text for a number or an array: ``0.5``, ``(0.5, 0.25, 0.1)``, ``(n=400)
    mean 0.5``."""
    array = np.asarray(value)
    if array.dtype.kind == "b":
        return str(array.tolist()) if array.size <= 6 else f"{array.sum()} of {array.size} true"
    if array.dtype.kind not in "iuf":
        return repr(value)
    if array.ndim == 0:
        return f"{float(array):.6g}"
    if array.size <= 3:
        return "(" + ", ".join(f"{float(x):.6g}" for x in array.ravel()) + ")"
    with np.errstate(all="ignore"):
        return f"an array {array.shape} from {np.nanmin(array):.6g} to {np.nanmax(array):.6g}"


def tolerance_text(rtol, atol):
    if rtol and atol:
        return f"within {atol:.3g} + {rtol:.3g} relative"
    if rtol:
        return f"within {rtol:.3g} relative"
    if atol:
        return f"within {atol:.3g}"
    return "exactly"


def expect(condition, message):
    """Raise AssertionError(message) unless ``condition`` holds."""
    if not bool(condition):
        raise AssertionError(message)


def expect_shape(value, shape, what):
    """``value`` is an array of ``shape`` (a tuple; None stands for any length)."""
    found = np.shape(value)
    matches = len(found) == len(shape) and all(
        want is None or want == got for want, got in zip(shape, found))
    expect(matches, f"{what}: an array of shape {found} where {shape} was expected")


def expect_close(value, expected, what, *, rtol=0.0, atol=0.0):
    """Every element of ``value`` within ``atol + rtol * |expected|`` of ``expected``
    (NumPy's ``allclose`` rule, with no default tolerance: give the one the check needs)."""
    value = np.asarray(value, dtype=np.float64)
    expected = np.asarray(expected, dtype=np.float64)
    try:
        fits = np.broadcast_shapes(value.shape, expected.shape) == value.shape
    except ValueError:
        fits = False
    if not fits:
        raise AssertionError(f"{what}: an array of shape {value.shape} where "
                             f"{expected.shape} was expected")
    with np.errstate(all="ignore"):
        error = np.abs(value - expected)
        bound = atol + rtol * np.abs(expected)
        bad = ~(error <= bound)              # NaN is never close
        if not bad.any():
            return
        if bad.size <= 3:
            raise AssertionError(f"{what}: {show(value)} where {show(expected)} was "
                                 f"expected, {tolerance_text(rtol, atol)}")
        ratio = np.where(bad, np.nan_to_num(error / np.maximum(bound, 1e-300), nan=np.inf),
                         0.0)
        worst = np.unravel_index(np.argmax(ratio), bad.shape)
        found = value[worst]
        wanted = np.broadcast_to(expected, bad.shape)[worst]
        at = ", ".join(str(int(i)) for i in worst)
        message = (f"{what}: {int(bad.sum())} of {bad.size} values are not as expected "
                   f"({tolerance_text(rtol, atol)}); the farthest, at [{at}], is "
                   f"{found:.6g} where {wanted:.6g} was expected")
    raise AssertionError(message)


def expect_equal(value, expected, what):
    """``value`` equals ``expected`` element for element (and in shape)."""
    value = np.asarray(value)
    expected = np.asarray(expected)
    if value.shape != expected.shape:
        raise AssertionError(f"{what}: an array of shape {value.shape} where "
                             f"{expected.shape} was expected")
    if not np.array_equal(value, expected):
        differ = np.flatnonzero(np.asarray(value != expected).ravel()) if value.ndim else [0]
        raise AssertionError(f"{what}: {show(value)} where {show(expected)} was expected "
                             f"exactly ({len(differ)} of {max(value.size, 1)} values differ)")


def expect_within_sigma(value, mean, sigma, what, *, sigmas=4.0, slack=0.0):
    """``|value - mean| < sigmas * sigma + slack``: a statistic within its standard
    error of its expected value (with fixed seeds, a correct step fails one in ~16,000
    such checks at 4 sigma)."""
    value = np.asarray(value, dtype=np.float64)
    with np.errstate(all="ignore"):
        ok = np.abs(value - mean) < sigmas * np.asarray(sigma) + slack
    if not np.all(ok):
        raise AssertionError(
            f"{what}: {show(value)} where {show(mean)} was expected, within {sigmas:g} "
            f"standard errors, {show(np.asarray(sigma) * sigmas + slack)}")


def expect_chi_square(observed, expected, what, *, alpha=ALPHA):
    """Counts ``observed`` consistent with the expected counts (chi-square test at
    significance ``alpha``); ``expected=None`` for equal counts in every cell."""
    from scipy import stats

    observed = np.asarray(observed, dtype=np.float64)
    if expected is None:
        expected = np.full(observed.shape, observed.sum() / max(observed.size, 1))
    expected = np.asarray(expected, dtype=np.float64)
    expect(np.isclose(observed.sum(), expected.sum(), rtol=1e-9),
           f"{what}: {observed.sum():.0f} counted in all where {expected.sum():.0f} "
           "were expected")
    pvalue = stats.chisquare(observed, expected).pvalue
    if not pvalue > alpha:
        with np.errstate(all="ignore"):
            worst = int(np.argmax(np.abs(observed - expected) / np.sqrt(expected)))
        raise AssertionError(
            f"{what}: the counts fail a chi-square test (p = {pvalue:.2g} < {alpha:g}); "
            f"the farthest cell, {worst}, holds {observed[worst]:.0f} where "
            f"{expected[worst]:.1f} were expected")
