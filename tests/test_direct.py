"""Direct light by shadow rays, lesson 6's exercise (beyond the slides): the checks of
photonmap/checks/direct.py, each on the one function it grades (a point light's
I cos(theta) / d^2, a square light's form factor, the closed sphere's direct light of 1/2,
a blocker's shadow). tests/test_render.py checks the renderer's direct light as a whole."""

import pytest

from photonmap.checks.grading import check_id, checks_of


@pytest.mark.parametrize("check", checks_of("direct"), ids=check_id)
def test_each_function_alone(check, submission):
    """``python -m photonmap check direct FILE`` runs the same checks on the same hybrids."""
    submission("direct").run(check)
