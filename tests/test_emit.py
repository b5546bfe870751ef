"""Emission, step 1A: the checks of photonmap/checks/emit.py, each on the one function it
grades (the budget follows the lights' power, points and directions follow the lights'
shapes by chi-square tests at significance 1e-4, the emitted power is exact), and the
lights' power as the scene gives it."""

import numpy as np
import pytest

from photonmap.checks.emit import two_light_scene
from photonmap.checks.grading import check_id, checks_of

pytestmark = pytest.mark.step_1A     # the lecture's step 1A (pytest -m step_1A)


@pytest.mark.parametrize("check", checks_of("emit"), ids=check_id)
def test_each_function_alone(check, submission):
    """``python -m photonmap check emit FILE`` runs the same checks on the same hybrids."""
    submission("emit").run(check)


def test_light_powers_follow_the_lecture():
    scene = two_light_scene(area_radiance=2.0, point_intensity=0.5)
    area, point = scene.lights
    assert area.area == pytest.approx(0.5)                       # 1 m x 0.5 m
    assert np.allclose(area.power, np.pi * 0.5 * 2.0)            # pi A L_e
    assert np.allclose(point.power, 4 * np.pi * 0.5)             # 4 pi I
