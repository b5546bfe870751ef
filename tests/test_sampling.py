"""Samplers: chi-square tests of their distributions, their pdfs and their inverses.

Each chi-square test bins the samples into cells of equal probability under the
sampler's claimed density and rejects at significance 1e-4 (a correct sampler fails one
seed in 10,000); a negative control shows that the same test rejects a wrong sampler.
"""

import numpy as np
import pytest
from scipy import stats

N = 200_000
ALPHA = 1e-4


def chi_square_p(cells, bins):
    """p-value of equal-probability cells (integer labels in [0, bins))."""
    observed = np.bincount(cells, minlength=bins)
    return stats.chisquare(observed).pvalue


def cells_2d(a, b, bins_a, bins_b):
    """Cell labels of values a, b in [0, 1) on a bins_a x bins_b grid."""
    ia = np.minimum((a * bins_a).astype(int), bins_a - 1)
    ib = np.minimum((b * bins_b).astype(int), bins_b - 1)
    return ia * bins_b + ib


def azimuth_fraction(direction):
    return np.mod(np.arctan2(direction[:, 1], direction[:, 0]), 2 * np.pi) / (2 * np.pi)


@pytest.fixture
def sampling(impl):
    return impl("sampling")


def test_cosine_hemisphere_is_cosine_distributed(sampling):
    # Under p = cos(theta)/pi, cos^2(theta) is uniform on [0, 1] and phi uniform.
    rng = np.random.default_rng(1)
    direction = sampling.sample_cosine_hemisphere(rng.random((N, 2)))
    assert np.allclose(np.linalg.norm(direction, axis=1), 1.0, atol=1e-12)
    assert np.all(direction[:, 2] >= 0.0)
    cells = cells_2d(direction[:, 2] ** 2, azimuth_fraction(direction), 10, 8)
    assert chi_square_p(cells, 80) > ALPHA


def test_chi_square_rejects_a_uniform_hemisphere_as_cosine(sampling):
    # Negative control: uniform hemisphere directions are not cosine-weighted.
    rng = np.random.default_rng(2)
    direction = sampling.sample_uniform_sphere(rng.random((N, 2)))
    direction[:, 2] = np.abs(direction[:, 2])
    cells = cells_2d(direction[:, 2] ** 2, azimuth_fraction(direction), 10, 8)
    assert chi_square_p(cells, 80) < ALPHA


def test_uniform_sphere_is_uniform(sampling):
    # Archimedes: z is uniform on [-1, 1] for directions uniform on the sphere.
    rng = np.random.default_rng(3)
    direction = sampling.sample_uniform_sphere(rng.random((N, 2)))
    assert np.allclose(np.linalg.norm(direction, axis=1), 1.0, atol=1e-12)
    cells = cells_2d((direction[:, 2] + 1) / 2, azimuth_fraction(direction), 10, 8)
    assert chi_square_p(cells, 80) > ALPHA


def test_uniform_cone_is_uniform_in_solid_angle(sampling):
    rng = np.random.default_rng(4)
    cos_max = np.cos(np.radians(25.0))
    direction = sampling.sample_uniform_cone(rng.random((N, 2)), cos_max)
    assert np.all(direction[:, 2] >= cos_max - 1e-12)
    cells = cells_2d((1 - direction[:, 2]) / (1 - cos_max), azimuth_fraction(direction), 10, 8)
    assert chi_square_p(cells, 80) > ALPHA


def test_triangle_points_are_uniform_by_area(sampling):
    # On the triangle (0,0), (1,0), (0,1) with point (x, y) = (b1, b2), uniform by area
    # means: s = x + y has P(s < t) = t^2, and x / s is uniform given s.
    rng = np.random.default_rng(5)
    b = sampling.sample_triangle_barycentric(rng.random((N, 2)))
    assert np.allclose(b.sum(axis=1), 1.0) and np.all(b >= -1e-12)
    s = b[:, 1] + b[:, 2]
    cells = cells_2d(s**2, b[:, 1] / np.where(s > 0, s, 1.0), 9, 9)
    assert chi_square_p(cells, 81) > ALPHA


def test_points_on_the_rectangle_are_uniform(sampling):
    rng = np.random.default_rng(6)
    point = sampling.sample_square(rng.random((N, 2)))
    assert np.all(np.abs(point) <= 1.0)
    cells = cells_2d((point[:, 0] + 1) / 2, (point[:, 1] + 1) / 2, 9, 9)
    assert chi_square_p(cells, 81) > ALPHA


@pytest.mark.parametrize("kind", ["cosine", "sphere"])
def test_inverse_recovers_the_uniform_numbers(sampling, kind):
    rng = np.random.default_rng(7)
    u = rng.random((1000, 2)) * 0.98 + 0.01
    if kind == "cosine":
        back = sampling.invert_cosine_hemisphere_sample(sampling.sample_cosine_hemisphere(u))
    else:
        back = sampling.invert_uniform_sphere_sample(sampling.sample_uniform_sphere(u))
    assert np.allclose(back, u, atol=1e-9)


def test_pdfs_integrate_to_one(sampling):
    # Midpoint rule over (cos theta, phi): the integral of p dw over the (hemi)sphere.
    cos_theta = (np.arange(2000) + 0.5) / 2000
    hemisphere = np.sum(sampling.cosine_hemisphere_pdf(cos_theta)) / 2000 * 2 * np.pi
    assert hemisphere == pytest.approx(1.0, rel=1e-6)
    assert np.sum(sampling.uniform_sphere_pdf(10)) * 4 * np.pi / 10 == pytest.approx(1.0)
    cos_max = 0.3
    assert sampling.uniform_cone_pdf(cos_max) * 2 * np.pi * (1 - cos_max) == pytest.approx(1.0)


def test_to_world_puts_local_z_on_the_normal(sampling):
    rng = np.random.default_rng(8)
    normal = sampling.normalize(rng.normal(size=(1000, 3)))
    normal[0] = [0, 0, -1]                      # the frame's one delicate case
    normal[1] = [0, 0, 1]
    local = sampling.sample_cosine_hemisphere(rng.random((1000, 2)))
    world = sampling.to_world(local, normal)
    assert np.allclose(sampling.dot(world, normal), local[:, 2], atol=1e-12)
    assert np.allclose(np.linalg.norm(world, axis=1), 1.0, atol=1e-12)
