"""The caustic map, step 2D: the checks of photonmap/checks/caustics.py, each on the one
function it grades (the cones, the mixture density, aimed photons' power, the focus of a
glass ball and the cusp of a mirror ring), and the caustic pass as a whole:

- Aiming: photons sent only into the cones of the specular objects' bounding spheres,
  with the power corrected by the mixture density, must carry what uniform emission
  sends along L S+ D paths: the caustic map's total power is compared with that of the
  global map's own L S+ D photons (shot uniformly), within their standard errors.
- Only L S+ D paths are kept, the same seed gives the same map whatever the workers,
  and a scene without specular surfaces builds none.
- Smooth normals make the ball's caustic round and smooth, not a pattern of facets.
"""

import numpy as np
import pytest
from scipy import stats

from photonmap import passes
from photonmap.checks.scenes import (ball_and_screen, cap_intersection,
                                     parallel_photons_onto_the_ball,
                                     two_spheres_under_a_point_light)
from photonmap.checks.grading import check_id, checks_of
from photonmap.render import RenderSettings, render
from photonmap.scene import load_scene
from photonmap.support.trace import RayTracer

pytestmark = pytest.mark.step_2D     # the lecture's step 2D (pytest -m step_2D)


@pytest.fixture
def caustics(impl):
    return impl("caustics")


@pytest.fixture
def scatter(impl):
    return impl("scatter")


@pytest.mark.parametrize("check", checks_of("caustics"), ids=check_id)
def test_each_function_alone(check, submission):
    """``python -m photonmap check caustics FILE`` runs the same checks on the same
    hybrids."""
    submission("caustics").run(check)


def test_the_overlapping_cones_of_the_checks_share_a_tenth_of_their_union():
    # The checks' two cones (half-angles 0.3 and 0.2 rad, axes 0.35 rad apart) overlap
    # in over 9% of their union, so counting the overlap twice is caught; the closed form
    # of their intersection agrees with the ring integral int_0^a 2 phi_0(t) sin t dt,
    # phi_0(t) the half-width of the arc at angle t from cone 1's axis inside cone 2.
    from scipy.integrate import quad

    alpha, beta, gamma = 0.3, 0.2, 0.35

    def arc(t):
        cos_phi = (np.cos(beta) - np.cos(t) * np.cos(gamma)) / (np.sin(t) * np.sin(gamma))
        return 2 * np.arccos(np.clip(cos_phi, -1.0, 1.0)) * np.sin(t)

    ring, error = quad(arc, gamma - beta, alpha, epsabs=1e-14, epsrel=1e-14, limit=200)
    assert error < 1e-12
    assert cap_intersection(alpha, beta, gamma) == pytest.approx(ring, abs=1e-12)
    union = 2 * np.pi * (2 - np.cos(alpha) - np.cos(beta)) - ring
    assert ring > 0.09 * union


# No specular surface, no caustic map

def test_a_scene_without_specular_surfaces_builds_no_caustic_map(caustics):
    scene = load_scene("cornell")
    caustic_map, stats = passes.caustic_pass(scene, 10_000, seed=1)
    assert caustic_map is None and stats.targets == 0 and stats.aimed == 0
    result = render(scene, RenderSettings.for_scene(scene, photons=2_000, spp=1, width=8,
                                                   height=8))
    assert result.caustic_map is None
    assert "caustic map: left out (no specular or refractive surface)" in result.plan


# Aiming keeps the power

def power_and_error(power):
    """Summed power of photons (n, 3) and its standard error (photons independent)."""
    total = power.sum(axis=1)
    return total.sum(), np.sqrt(np.sum(total**2))


@pytest.mark.parametrize("scene_name", ["two spheres, point light", "cornell-spheres"])
def test_aimed_photons_carry_the_power_of_uniform_emission(caustics, scatter, scene_name):
    # Both estimates are sums of independent photons; their difference must lie within
    # 4 standard errors (a false alarm about once in 16,000 runs).
    if scene_name == "cornell-spheres":
        scene = load_scene("cornell-spheres")
    else:
        scene = two_spheres_under_a_point_light()
    caustic_map, stats = passes.caustic_pass(scene, 60_000, seed=3, workers=2)
    photons, _ = passes.photon_pass(scene, 300_000, seed=4, workers=2)
    uniform = photons.path == scatter.CAUSTIC
    aimed_power, aimed_error = power_and_error(caustic_map.power.astype(np.float64))
    uniform_power, uniform_error = power_and_error(photons.power[uniform].astype(np.float64))
    assert abs(aimed_power - uniform_power) < 4 * np.hypot(aimed_error, uniform_error)
    # aiming is what makes the caustic map cheap: nearly every aimed photon hits
    assert stats.aimed == 60_000 and stats.hit > 0.5 * stats.aimed
    assert stats.stored == len(caustic_map)
    # only L S+ D photons: after one or more specular bounces, on a diffuse surface
    assert np.all(caustic_map.path == scatter.CAUSTIC) and np.all(caustic_map.bounces >= 1)


def test_same_seed_same_caustic_map_whatever_the_workers():
    scene = two_spheres_under_a_point_light()
    one, _ = passes.caustic_pass(scene, 40_000, seed=9, workers=1)
    two, _ = passes.caustic_pass(scene, 40_000, seed=9, workers=2)
    assert np.array_equal(one.position, two.position)
    assert np.array_equal(one.power, two.power)


def caustic_records(scatter, scene, photons, rng):
    """The L S+ D records of ``photons``, traced by the photon pass (the caustic map's)."""
    records, _ = scatter.trace_photons(scene, RayTracer(scene, workers=2), photons, rng=rng)
    return records.select(records.path == scatter.CAUSTIC)


# Where the caustics land

def test_a_glass_ball_gives_a_round_smooth_caustic(scatter):
    # Smooth (interpolated) normals: on a screen 1.2 R behind the ball the caustic photons
    # are spread evenly around the axis (a chi-square over 12 sectors of each ring) and,
    # within each thin ring of cells, as a Poisson process: cell-count variance / mean
    # near 1 (its standard error here about 0.2; bound 2). Flat facets break the beam into
    # beamlets (measured: variance / mean 22 in the innermost ring).
    scene = ball_and_screen(1.2)
    rng = np.random.default_rng(13)
    records = caustic_records(scatter, scene, parallel_photons_onto_the_ball(100_000, rng),
                              rng)
    x, y = records.position[:, 0], records.position[:, 1]
    radius = np.hypot(x, y)
    for low, high in ((0.0, 0.05), (0.05, 0.15), (0.15, 0.3)):
        ring = (radius >= low) & (radius < high)
        sectors, _ = np.histogram(np.arctan2(y[ring], x[ring]), bins=12,
                                  range=(-np.pi, np.pi))
        assert stats.chisquare(sectors).pvalue > 1e-4, (low, high, sectors)
    counts, _, _ = np.histogram2d(x, y, bins=60, range=[[-0.3, 0.3], [-0.3, 0.3]])
    centre = (np.arange(60) + 0.5) / 60 * 0.6 - 0.3
    cell_radius = np.hypot(*np.meshgrid(centre, centre, indexing="ij"))
    for low in np.arange(0.08, 0.2, 0.02):
        cells = counts[(cell_radius >= low) & (cell_radius < low + 0.02)]
        assert cells.var() / cells.mean() < 2.0, (low, cells.var() / cells.mean())


