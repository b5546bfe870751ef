"""The radiance estimate, step 2C: the checks of photonmap/checks/gather.py, each on the one
function it grades (against a brute-force neighbour sum, on a uniformly lit plane, with
its filters, its normal test and its empty cases), and the Gaussian filter's constants."""

import numpy as np
import pytest

from photonmap import gather
from photonmap.checks.grading import check_id, checks_of

pytestmark = pytest.mark.step_2C     # the lecture's step 2C (pytest -m step_2C)


@pytest.mark.parametrize("check", checks_of("gather"), ids=check_id)
def test_each_function_alone(check, submission):
    """``python -m photonmap check gather FILE`` runs the same checks on the same hybrids."""
    submission("gather").run(check)


def test_gaussian_constant_against_its_closed_form_and_jensens():
    """GAUSS_NORM, the Gaussian bracket's mean over the disc, is its closed form (checked
    by adaptive quadrature to 1e-12); the constant is its inverse, 1.7283, where Jensen
    has alpha = 0.918 (beta = 1.953 in both), with which the weights would integrate to
    0.531 of pi r^2."""
    from scipy.integrate import quad

    beta = gather.GAUSS_BETA
    assert beta == 1.953                                            # Jensen's beta

    def bracket(u):                                                 # u = (d / r)^2
        return 1 - (1 - np.exp(-beta * u / 2)) / (1 - np.exp(-beta))

    mean, error = quad(bracket, 0, 1, epsabs=1e-14, epsrel=1e-14)
    assert error < 1e-12
    assert gather.GAUSS_NORM == pytest.approx(mean, abs=1e-12)
    assert gather.GAUSS_ALPHA == pytest.approx(1 / mean, abs=1e-12)
    assert gather.GAUSS_ALPHA == pytest.approx(1.7283, abs=5e-5)    # as the docstring says
    assert 0.918 * mean == pytest.approx(0.531, abs=5e-4)           # Jensen's alpha
    # the filter is alpha times the bracket: 1.7283 at the centre, 0.4729 at the rim
    at = gather.filter_weights(np.array([[0.0, 1.0]]), np.ones((1, 1)), "gaussian")[0]
    assert at == pytest.approx([gather.GAUSS_ALPHA, gather.GAUSS_ALPHA * bracket(1.0)],
                               rel=1e-12)
