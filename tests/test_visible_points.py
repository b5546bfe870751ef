"""Progressive photon mapping's discs (photonmap/measure/visible_points.py).

The share of a disc of radius R that lies on the surface (its area on the surface over
pi R^2) has a closed form where a straight line cuts the disc at a distance d from its
centre:

    f = 1 - (acos(d / R) - (d / R) sqrt(1 - (d / R)^2)) / pi

(the circular segment beyond the line, over pi R^2). Each check puts many visible points
at one place and compares the mean share their probes found with f, within four binomial
standard errors sqrt(f (1 - f) / probes) (the probes are stratified by sector, so their
spread is smaller still).
"""

import numpy as np
import pytest

from photonmap import load_scene
from photonmap.measure.progressive import ProgressiveSettings, progressive_passes
from photonmap.measure.visible_points import (COVERAGE_PROBES, VisiblePoints,
                                              disc_coverage)
from photonmap.support.trace import RayTracer


def segment_share(d, radius):
    """The share of a disc of ``radius`` on the near side of a line at distance ``d``."""
    t = d / radius
    return 1.0 - (np.arccos(t) - t * np.sqrt(1.0 - t * t)) / np.pi


def coverage_at(tracer, position, normal, radius, n=4000, seed=0):
    """Mean coverage of ``n`` visible points at ``position`` (3,), and its binomial SE."""
    points = VisiblePoints(np.zeros(n, dtype=np.int64), np.tile(position, (n, 1)),
                           np.tile(normal, (n, 1)), np.ones((n, 3)))
    share = disc_coverage(tracer, points, np.full(n, radius),
                          rng=np.random.default_rng(seed))
    return share.mean(), share


@pytest.fixture(scope="module")
def cornell_tracer():
    return RayTracer(load_scene("cornell"), workers=1)


@pytest.mark.parametrize("place", ["floor by the red wall", "floor at the open front",
                                   "light's underside by its edge"])
def test_a_disc_cut_by_a_straight_edge_covers_its_segment(cornell_tracer, place):
    # The red wall (x = -1) rises from the floor: beyond it is the wall, whose photons fail
    # the normal test, and no floor. The floor ends at z = 1 (the open side): nothing
    # beyond. The light hangs 1 cm under the ceiling, its far edge at z = 0.2: beyond it
    # is the ceiling, outside the slab (R / 4 = 7.5 mm at R = 3 cm). d = R / 2 from the
    # edge each time: f = 0.8045. Seed 0.
    radius = {"light's underside by its edge": 0.03}.get(place, 0.1)
    d = 0.5 * radius
    position, normal = {
        "floor by the red wall": ([-1.0 + d, -1.0, 0.0], [0.0, 1.0, 0.0]),
        "floor at the open front": ([0.0, -1.0, 1.0 - d], [0.0, 1.0, 0.0]),
        "light's underside by its edge": ([0.0, 0.99, 0.2 - d], [0.0, -1.0, 0.0]),
    }[place]
    mean, share = coverage_at(cornell_tracer, np.array(position), np.array(normal), radius)
    expected = segment_share(d, radius)
    error = np.sqrt(expected * (1 - expected) / (len(share) * COVERAGE_PROBES))
    assert abs(mean - expected) <= 4.0 * error, (mean, expected, error)


@pytest.mark.parametrize("place", ["open floor", "ceiling behind the light"])
def test_a_disc_that_stays_on_its_surface_is_covered_exactly(cornell_tracer, place):
    # In the middle of the floor, 0.2 m from anything; on the ceiling 1.5 cm behind the
    # light, over which the ceiling goes on (1 cm above the light's underside, which is
    # outside the slab): every probe lands on a surface facing straight along n, f = 1
    position, normal = {"open floor": ([0.0, -1.0, 0.9], [0.0, 1.0, 0.0]),
                        "ceiling behind the light": ([0.0, 1.0, 0.215], [0.0, -1.0, 0.0])
                        }[place]
    mean, share = coverage_at(cornell_tracer, np.array(position), np.array(normal), 0.03,
                              n=500)
    np.testing.assert_allclose(share, 1.0, rtol=1e-9)


def front_face(scene, name):
    """The centre (3,) and unit normal (3,) of the face of box ``name`` that looks most
    towards the camera (+z), from the scene's own triangles."""
    shape = next(shape for shape in scene.shapes if shape.name == name)
    triangles = scene.triangles[shape.start:shape.stop]                # (t, 3, 3)
    normal = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normal /= np.linalg.norm(normal, axis=1)[:, None]
    face = np.flatnonzero(normal[:, 2] > normal[:, 2].max() - 1e-9)
    return triangles[face].reshape(-1, 3).mean(axis=0), normal[face[0]]


@pytest.mark.parametrize("box", ["small box", "large box"])
def test_the_floor_under_a_box_is_not_covered(cornell_tracer, box):
    # A visible point on the floor R / 2 in front of a box's face: the floor goes on
    # under the box (the large box's bottom is 1 cm below the floor, the small box's on
    # it), but no photon reaches it there, so only the segment in front of the face
    # counts: f = 0.8045 (R = 3 cm). Seed 0.
    scene = load_scene("cornell")
    centre, normal = front_face(scene, box)
    radius = 0.03
    d = 0.015
    position = np.array([centre[0], -1.0, centre[2]]) + d * normal
    mean, share = coverage_at(cornell_tracer, position, np.array([0.0, 1.0, 0.0]), radius)
    expected = segment_share(d, radius)
    error = np.sqrt(expected * (1 - expected) / (len(share) * COVERAGE_PROBES))
    assert abs(mean - expected) <= 4.0 * error, (mean, expected, error)


def test_a_face_that_goes_on_below_the_floor_is_covered_above_it(cornell_tracer):
    # The large box stands 1 cm deep in the floor (its bottom at y = -1.01): a visible
    # point on its front face R / 2 above the floor sees its face go on below the floor,
    # where no photon reaches; only the part above the floor counts, f = 0.8045
    scene = load_scene("cornell")
    centre, normal = front_face(scene, "large box")
    radius = 0.03
    d = 0.015
    position = np.array([centre[0], -1.0 + d, centre[2]])
    mean, share = coverage_at(cornell_tracer, position, normal, radius)
    expected = segment_share(d, radius)
    error = np.sqrt(expected * (1 - expected) / (len(share) * COVERAGE_PROBES))
    assert abs(mean - expected) <= 4.0 * error, (mean, expected, error)


def test_coverage_counts_once_a_pass_over_several_eye_chunks():
    # 160x160 pixels are two eye chunks: after 2 passes each pixel's C is at most 2 (one
    # share a pass), and 2 where its discs stayed on open surface, most of the image
    scene = load_scene("cornell")
    settings = ProgressiveSettings(passes=2, photons=20_000, width=160, height=160,
                                   workers=1, seed=2)
    for statistics in progressive_passes(scene, settings):
        pass
    assert statistics.coverage.max() <= 2.0 + 1e-12
    assert statistics.coverage.min() > 0.0
    assert np.mean(statistics.coverage == 2.0) > 0.5
