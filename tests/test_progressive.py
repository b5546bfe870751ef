"""Stochastic progressive photon mapping: the update rule, the gather, and exact answers.

Standard errors here come from independent seeds: a progressive image's pixels share
photons, so they are not independent, but whole runs with different seeds are. Each
check takes the mean of a block of pixels per seed, and compares the mean over S seeds
with the exact answer, within three standard errors std / sqrt(S) (Student's t with
S - 1 degrees of freedom: P(|t_7| > 3) = 2%, P(|t_5| > 3) = 3%).
"""

import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from photonmap import load_scene

from photonmap.measure import closed_form
from photonmap.measure.progressive import (PixelStatistics, ProgressiveSettings,
                                           progressive_passes, render_progressive,
                                           update_statistics)
from photonmap.measure.pixel_samples import sobol_point, sobol_point_2d
from photonmap.measure.visible_points import (SLAB, PixelPass, VisiblePoints, gather_photons,
                                              pass_jitter, pixel_shifts_of_run)
from photonmap.render import camera_frame, eye_rays, film_half_size
from photonmap.scene import scene_from_dict
from photonmap.support.trace import RayTracer

DATA = Path(__file__).parent / "data"


# Where each pass's eye rays go in their pixels

def test_the_two_dimensional_sobol_points_are_scipys():
    # sobol_point_2d writes out the first two dimensions of scipy's sequence (which
    # takes 1.3 s to import in every worker): the same numbers, in the same order
    assert all(np.array_equal(sobol_point_2d(i), sobol_point(i)[:2]) for i in range(257))
    assert np.array_equal(sobol_point_2d(4095), sobol_point(4095)[:2])


def test_a_pixels_passes_fill_it_evenly():
    # The first 2^m points are a (0, m, 2)-net: each of the 16 cells of every
    # partition of the square into 1/2^a x 1/2^(4-a) boxes holds exactly one of 16
    # points; a pixel's shift moves them all alike (mod 1), which keeps one per box
    points = np.array([sobol_point_2d(i) for i in range(16)])
    for a in range(5):
        column, row = np.floor(points[:, 0] * 2**a), np.floor(points[:, 1] * 2**(4 - a))
        cell = column * 2**(4 - a) + row
        assert sorted(cell) == list(range(16))


def test_each_pass_places_its_eye_rays_uniformly():
    # Within one pass the pixels' shifts make the jitter uniform on [0, 1)^2 (whatever
    # the Sobol point): a chi-square test over 8 x 8 cells of 65,536 pixels' rays
    from scipy import stats

    camera = load_scene("cornell").camera.resized(256, 256)
    for number in (0, 5):
        shift = pixel_shifts_of_run(np.random.SeedSequence(4), camera.width * camera.height)
        jitter = pass_jitter(shift, number)
        assert jitter.shape == (65536, 2) and jitter.min() >= 0.0 and jitter.max() < 1.0
        cell = np.floor(jitter * 8).astype(int)
        counts = np.bincount(cell[:, 0] * 8 + cell[:, 1], minlength=64)
        assert stats.chisquare(counts).pvalue > 1e-3


# The update rule and the gather, on numbers

def test_radius_update_follows_hachisuka_and_jensen():
    # N' = N + alpha M, R' = R sqrt((N + alpha M) / (N + M)), tau' = (tau + Phi) R'^2/R^2,
    # C' = C + f (C + 1 for a pixel without a visible point)
    statistics = PixelStatistics.start(3, 0.1)
    statistics.count[:] = [0.0, 30.0, 5.0]
    statistics.flux[:] = [[0, 0, 0], [3.0, 3.0, 3.0], [1.0, 2.0, 3.0]]
    statistics.coverage[:] = [0.0, 2.0, 2.0]
    count = np.array([12.0, 10.0])
    flux = 0.5 * np.array([[2.0, 2.0, 2.0], [1.0, 1.0, 1.0]])    # weight 0.5 times power
    found = PixelPass(np.array([0, 1]), count, flux, np.array([0.75, 1.0]), np.zeros((3, 3)))
    update_statistics(statistics, found, 2.0 / 3.0)
    np.testing.assert_allclose(statistics.count, [8.0, 30 + 20 / 3, 5.0])
    ratio = np.array([8.0 / 12.0, (30 + 20 / 3) / 40.0])
    np.testing.assert_allclose(statistics.radius[:2], 0.1 * np.sqrt(ratio))
    assert statistics.radius[2] == 0.1                 # no visible point: unchanged
    np.testing.assert_allclose(statistics.flux[0], (0 + 0.5 * 2.0) * ratio[0])
    np.testing.assert_allclose(statistics.flux[1], (3.0 + 0.5 * 1.0) * ratio[1])
    np.testing.assert_allclose(statistics.flux[2], [1.0, 2.0, 3.0])
    np.testing.assert_allclose(statistics.coverage, [0.75, 3.0, 3.0])


def test_gather_matches_brute_force():
    # Points with radii spread over a factor 30 (several radius groups), photons with
    # random normals; every pair checked by a full distance matrix: within the radius,
    # normals agreeing, within the slab about the point's tangent plane. Seed 0.
    rng = np.random.default_rng(0)
    photons = rng.random((3000, 3))
    photon_normal = rng.normal(size=(3000, 3))
    photon_normal /= np.linalg.norm(photon_normal, axis=1, keepdims=True)
    power = rng.random((3000, 3))
    position = rng.random((400, 3))
    normal = rng.normal(size=(400, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    radius = 0.01 * 30.0 ** rng.random(400)
    points = VisiblePoints(np.arange(400), position, normal, np.ones((400, 3)))
    count, flux = gather_photons(points, radius, cKDTree(photons), photon_normal, power,
                                 normal_cos=0.5)
    offset = photons[None] - position[:, None]                    # (400, 3000, 3)
    distance = np.linalg.norm(offset, axis=2)
    height = np.abs(np.einsum("pqj,pj->pq", offset, normal))
    counts = ((distance < radius[:, None]) & (normal @ photon_normal.T >= 0.5)
              & (height <= SLAB * radius[:, None]))
    np.testing.assert_array_equal(count, counts.sum(axis=1))
    np.testing.assert_allclose(flux, counts.astype(float) @ power, rtol=1e-12)


# Exact answers, all light from the photons (shadow_rays=False)

def furnace(rho):
    scene = load_scene("furnace")
    with open(scene.path, "rb") as file:
        data = tomllib.load(file)
    data["materials"]["grey"]["diffuse"] = rho
    return scene_from_dict(data, path=scene.path)


def seed_means(scene, settings, seeds, rows=slice(None)):
    """The mean of the block ``rows x rows`` of the image, channel 0, for each seed."""
    tracer = RayTracer(scene, workers=2)
    shape = (settings["height"], settings["width"], 3)
    means = []
    for seed in seeds:
        for statistics in progressive_passes(
                scene, ProgressiveSettings(**{**settings, "seed": seed}), tracer=tracer):
            pass
        image = statistics.radiance().reshape(shape)
        means.append(image[rows, rows, 0].mean())
    return np.array(means)


@pytest.mark.parametrize("rho", [0.0, 0.3, 0.6, 0.8, 0.95])
def test_furnace_within_three_standard_errors(rho):
    # Photons on a sphere have a uniform density, and a disc's expected photon flux is
    # then exactly pi R_i^2 times it whatever R_i, so the estimate is unbiased at any
    # pass; the polyhedron's own answer is within furnace_bounds. 6 seeds x 2 passes of
    # 4,000 photons, 8x8 pixels, all light from the photons; SE ~0.5% at rho = 0.95.
    scene = furnace(rho)
    settings = dict(passes=2, photons=4_000, shadow_rays=False, width=8, height=8,
                    workers=2)
    means = seed_means(scene, settings, range(1, 7))
    exact = closed_form.furnace_radiance(rho, 1.0, 1.0)
    if rho == 0:
        assert np.all(means == 0.0)
        return
    low, high = closed_form.furnace_bounds(scene)
    margin = max(high[0] - exact, exact - low[0])
    error = means.std(ddof=1) / np.sqrt(len(means))
    assert abs(means.mean() - exact) <= 3.0 * error + margin, (means.mean(), exact, error)


def blur_margin(scene, rows, radius, size=32):
    """A bound on the bias of disc averages of radius R at the pixels ``rows x rows``:
    a disc average is f + (R^2 / 8) laplacian(f) + O(R^4); the laplacian of the exact
    radiance on the plane is taken by finite differences of closed_form's formulas."""
    camera = scene.camera.resized(size, size)
    pixel = (np.arange(size * size).reshape(size, size)[rows, rows]).ravel()
    origin, direction = eye_rays(camera, pixel, np.full((len(pixel), 2), 0.5))
    position = origin - (origin[:, 1] / direction[:, 1])[:, None] * direction   # on y = 0
    h = 0.01
    up = np.broadcast_to([0.0, 1.0, 0.0], position.shape)

    def radiance(p):
        total = np.zeros(len(p))
        for light in scene.point_lights:
            total += closed_form.point_light_irradiance(p, up, light.position,
                                                        light.intensity)[:, 0]
        for light in scene.area_lights:
            for triangle in light.triangles:
                total += closed_form.polygon_irradiance(p, up, triangle,
                                                        light.radiance)[:, 0]
        return 0.8 / np.pi * total

    centre = radiance(position)
    laplacian = sum(radiance(position + step) + radiance(position - step) - 2 * centre
                    for step in (np.array([h, 0, 0]), np.array([0, 0, h]))) / h**2
    return radius**2 / 8.0 * np.max(np.abs(laplacian))


@pytest.mark.parametrize("name", ["plane-point", "plane-square"])
def test_plane_irradiance_within_three_standard_errors(name):
    # The 8x8 pixels at the centre of a 32x32 image (around the point under the light),
    # 8 seeds x 4 passes of 40,000 photons, R_0 = 0.05 m; the tolerance adds the blur
    # bias bound of radius R_0 (the radii only shrink), ~2e-4 of the value here.
    scene = load_scene(name)
    rows = slice(12, 20)
    settings = dict(passes=4, photons=40_000, shadow_rays=False, initial_radius=0.05,
                    width=32, height=32, workers=2)
    means = seed_means(scene, settings, range(1, 9), rows)
    exact = closed_form.exact_image(scene, 32, 32)[rows, rows, 0].mean()
    error = means.std(ddof=1) / np.sqrt(len(means))
    margin = blur_margin(scene, rows, 0.05)
    assert margin < 0.5 * error                 # the bias allowance: under half an SE
    assert abs(means.mean() - exact) <= 3.0 * error + margin, (means.mean(), exact, error)


# Consistency: fixed radius converges to its bias, progressive photon mapping does not

def disc_average_of_point_light(points, radius, height=1.0, intensity=1.0):
    """The mean of E = I h / (h^2 + rho^2)^(3/2) over discs of ``radius`` about floor
    points (n, 3), by a 48 x 64 polar midpoint rule: what a fixed-radius estimate tends
    to at each point."""
    r = (np.arange(48) + 0.5) / 48 * radius
    phi = (np.arange(64) + 0.5) / 64 * 2 * np.pi
    dx = (r[:, None] * np.cos(phi)[None]).ravel()
    dz = (r[:, None] * np.sin(phi)[None]).ravel()
    weight = np.repeat(r, 64) / np.sum(np.repeat(r, 64))      # area element r dr dphi
    x = points[:, 0:1] + dx[None]
    z = points[:, 2:3] + dz[None]
    irradiance = intensity * height / (height**2 + x**2 + z**2) ** 1.5
    return irradiance @ weight


def test_fixed_radius_converges_to_its_bias_and_ppm_to_the_answer():
    # plane-point, all light from the photons, R_0 = 0.6 m: a disc that wide averages
    # E = I h / d^3 down by 21% at the centre. The 2x2 pixels at the centre of 16x16,
    # 6 seeds x 24 passes of 10,000 photons.
    # - alpha = 1 keeps R = 0.6: its mean is the disc average (within 3 SE), far from
    #   the answer (> 10 SE; P(|t_5| > 10) < 2e-4);
    # - alpha = 2/3 shrinks the radius: its error is less than half the fixed radius's.
    scene = load_scene("plane-point")
    rows = slice(7, 9)
    settings = dict(passes=24, photons=10_000, shadow_rays=False, initial_radius=0.6,
                    width=16, height=16, workers=2)
    fixed = seed_means(scene, {**settings, "alpha": 1.0}, range(1, 7), rows)
    progressive = seed_means(scene, {**settings, "alpha": 2.0 / 3.0}, range(1, 7), rows)
    exact = closed_form.exact_image(scene, 16, 16)[rows, rows, 0].mean()

    # What the fixed radius tends to: the disc average at the block's film points
    camera = scene.camera.resized(16, 16)
    pixel = np.repeat(np.arange(256).reshape(16, 16)[rows, rows].ravel(), 16)
    offsets = (np.arange(4) + 0.5) / 4
    jitter = np.tile(np.stack(np.meshgrid(offsets, offsets), -1).reshape(-1, 2), (4, 1))
    origin, direction = eye_rays(camera, pixel, jitter)
    floor = origin - (origin[:, 1] / direction[:, 1])[:, None] * direction
    blurred = 0.8 / np.pi * disc_average_of_point_light(floor, 0.6).mean()

    fixed_error = fixed.std(ddof=1) / np.sqrt(len(fixed))
    assert abs(fixed.mean() - blurred) <= 3.0 * fixed_error + 1e-3 * blurred
    assert abs(fixed.mean() - exact) > 10.0 * fixed_error
    assert abs(progressive.mean() - exact) < 0.5 * abs(fixed.mean() - exact)


# The time budget, seeds, and the plan

def test_time_budget_stops_the_passes():
    import time

    # In this process: the budget counts the workers' start-up too, and a forkserver
    # that no earlier test started takes 1.5-2 s, the whole budget, so that run alone
    # this test saw one pass
    scene = load_scene("plane-point")
    settings = ProgressiveSettings(passes=100_000, seconds=1.0, photons=10_000, width=16,
                                   height=16, workers=1)
    start = time.perf_counter()
    result = render_progressive(scene, settings)
    elapsed = time.perf_counter() - start
    assert 2 <= result.passes < 100_000
    assert elapsed < 3.0              # the budget, one pass (~0.05 s) and the set-up
    assert any("time budget" in line for line in result.plan)


def test_same_seed_same_image_whatever_the_workers():
    scene = load_scene("cornell")
    settings = ProgressiveSettings(passes=2, photons=20_000, width=16, height=16, seed=3)
    one = render_progressive(scene, ProgressiveSettings(**{**settings.__dict__,
                                                           "workers": 1}))
    two = render_progressive(scene, ProgressiveSettings(**{**settings.__dict__,
                                                           "workers": 2}))
    np.testing.assert_array_equal(one.image, two.image)
    other = render_progressive(scene, ProgressiveSettings(**{**settings.__dict__,
                                                             "seed": 4}))
    assert not np.array_equal(one.image, other.image)


def pixel_of(camera, point):
    """(row, column) of the pixel that sees ``point`` (3,)."""
    forward, right, up = camera_frame(camera)
    half_x, half_y = film_half_size(camera)
    d = point - camera.position
    d = d / (d @ forward)
    return (int((1 - (d @ up) / half_y) / 2 * camera.height),
            int(((d @ right) / half_x + 1) / 2 * camera.width))


def test_ball_lens_caustic_is_at_the_focus():
    # The floor is at the ball's focal distance f = 1.5 R below its centre, so the
    # caustic is centred on the floor under the ball: that pixel is several times
    # brighter than the directly lit floor 1.5 m to the side (0.038 W/(m^2 sr)), in
    # the ball's shadow or not. 4 passes of 50,000 photons, seed 1, 48x48 pixels.
    scene = load_scene("ball-lens")
    result = render_progressive(scene, ProgressiveSettings(passes=4, photons=50_000,
                                                           width=48, height=48))
    assert np.all(np.isfinite(result.image)) and np.all(result.image >= 0)
    assert any("mirrors and glass" in line for line in result.plan)
    camera = scene.camera.resized(48, 48)
    focus = result.image[pixel_of(camera, np.array([0.0, 0.0, 0.0]))]
    lit = result.image[pixel_of(camera, np.array([1.5, 0.0, 0.0]))]
    assert np.all(focus > 5.0 * lit), (focus, lit)


def test_bad_alpha_is_refused():
    with pytest.raises(ValueError, match="alpha"):
        next(progressive_passes(load_scene("plane-point"),
                                ProgressiveSettings(alpha=0.0, width=4, height=4)))
