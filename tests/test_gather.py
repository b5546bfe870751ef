"""The radiance estimate: against a brute-force neighbour sum, on a uniformly lit plane,
with its filters, its normal test and its empty cases."""

import numpy as np
import pytest

from photonmap.scatter import PhotonRecords


@pytest.fixture
def gather(impl):
    return impl("gather")


@pytest.fixture
def store(impl):
    return impl("store")


def plane_map(store, n, total_power, seed, size=1.0, normal=(0.0, 0.0, 1.0)):
    """Photons uniform on the square [0, size]^2 at z = 0, carrying ``total_power`` W."""
    rng = np.random.default_rng(seed)
    position = np.zeros((n, 3))
    position[:, :2] = rng.random((n, 2)) * size
    normal = np.broadcast_to(np.asarray(normal, dtype=np.float64), (n, 3)).copy()
    records = PhotonRecords(position, -normal, np.full((n, 3), total_power / max(n, 1)), normal,
                            np.ones(n, np.uint8), np.full(n, 2, np.uint8))
    return store.PhotonMap.from_records(records)


def brute_force_irradiance(photon_map, position, normal, k, max_radius, normal_cos):
    """The estimate written the slow way: sort all distances for each query point."""
    photon_position = photon_map.position.astype(np.float64)
    result = np.zeros((len(position), 3))
    for i in range(len(position)):                     # a test's brute force: few points
        distance = np.linalg.norm(photon_position - position[i], axis=1)
        order = np.argsort(distance)[:k]
        inside = order[distance[order] <= max_radius]
        r = distance[order[-1]] if len(inside) == k else max_radius
        agree = photon_map.normal[inside].astype(np.float64) @ normal[i] >= normal_cos
        result[i] = photon_map.power[inside][agree].astype(np.float64).sum(axis=0) / (np.pi * r * r)
    return result


def test_estimate_equals_a_brute_force_neighbour_sum(gather, store):
    rng = np.random.default_rng(3)
    n = 4000
    position = rng.random((n, 3))
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    records = PhotonRecords(position, -normal, rng.random((n, 3)), normal,
                            np.ones(n, np.uint8), np.full(n, 2, np.uint8))
    photon_map = store.PhotonMap.from_records(records)
    query = rng.random((60, 3))
    query_normal = rng.normal(size=(60, 3))
    query_normal /= np.linalg.norm(query_normal, axis=1, keepdims=True)
    for k, max_radius in [(30, 1.0), (30, 0.08), (4000, 0.5)]:
        estimate, _ = gather.irradiance_estimate(photon_map, query, query_normal, k=k,
                                                 max_radius=max_radius, normal_cos=0.2)
        brute = brute_force_irradiance(photon_map, query, query_normal, k, max_radius, 0.2)
        assert np.allclose(estimate, brute, rtol=1e-5, atol=1e-9)


def test_uniformly_lit_plane_gives_rho_e_over_pi(gather, store):
    # Photons of a Poisson process of density lambda: E[k / (pi r_k^2)] = lambda k/(k-1).
    # 400 query points on a grid spaced wider than two radii: nearly independent
    # estimates, whose mean is tested within 4 standard errors.
    n, power, k = 200_000, 3.0, 100
    photon_map = plane_map(store, n, power, seed=4)
    irradiance = power / 1.0                                      # E = Phi / A, W/m^2
    grid = (np.arange(20) + 0.5) / 20 * 0.6 + 0.2
    x, y = np.meshgrid(grid, grid)
    query = np.stack([x.ravel(), y.ravel(), np.zeros(400)], axis=1)
    normal = np.broadcast_to([0.0, 0.0, 1.0], query.shape)
    rho = np.array([0.8, 0.5, 0.2])
    radiance = gather.radiance_estimate(photon_map, query, normal,
                                        np.broadcast_to(rho, query.shape), k=k,
                                        max_radius=0.2)
    expected = rho * irradiance / np.pi * k / (k - 1)
    mean = radiance.mean(axis=0)
    error = radiance.std(axis=0, ddof=1) / np.sqrt(len(radiance))
    assert np.all(np.abs(mean - expected) < 4 * error)
    # each estimate's own noise is about 1/sqrt(k)
    assert radiance[:, 0].std() / expected[0] == pytest.approx(1 / np.sqrt(k), rel=0.25)


@pytest.mark.parametrize("kind", ["box", "cone", "gaussian"])
def test_filters_are_normalised(gather, kind):
    # integral over the disc of w(d) dA / (pi r^2) = 1, by the midpoint rule in d
    d = (np.arange(20000) + 0.5) / 20000
    w = gather.filter_weights(d[None, :], np.ones((1, 1)), kind)[0]
    assert np.sum(w * 2 * np.pi * d) / 20000 / np.pi == pytest.approx(1.0, rel=2e-3)


@pytest.mark.parametrize("kind", ["cone", "gaussian"])
def test_filters_agree_with_the_box_on_uniform_light(gather, store, kind):
    photon_map = plane_map(store, 100_000, 1.0, seed=5)
    rng = np.random.default_rng(6)
    query = np.zeros((300, 3))
    query[:, :2] = rng.random((300, 2)) * 0.6 + 0.2
    normal = np.broadcast_to([0.0, 0.0, 1.0], query.shape)
    box, _ = gather.irradiance_estimate(photon_map, query, normal, k=100, max_radius=0.2)
    other, _ = gather.irradiance_estimate(photon_map, query, normal, k=100, max_radius=0.2,
                                          filter=kind)
    # both are unbiased up to the k/(k-1) of the box; the filtered one is noisier
    assert other[:, 0].mean() == pytest.approx(box[:, 0].mean(), rel=0.03)


def test_normal_test_keeps_photons_on_their_own_side(gather, store):
    # A thin wall: photons lit from above lie on z = 0 with normal +z. The surface's
    # underside (normal -z) at the same points must see none of them.
    photon_map = plane_map(store, 50_000, 1.0, seed=7)
    query = np.array([[0.5, 0.5, 0.0], [0.3, 0.6, 0.0]])
    up = np.array([[0.0, 0.0, 1.0]] * 2)
    lit, _ = gather.irradiance_estimate(photon_map, query, up, k=50, max_radius=0.2)
    dark, _ = gather.irradiance_estimate(photon_map, query, -up, k=50, max_radius=0.2)
    assert np.all(lit > 0.5)
    assert np.all(dark == 0.0)


def test_nothing_found_gives_zero_not_nan(gather, store):
    photon_map = plane_map(store, 1000, 1.0, seed=8)
    far = np.array([[10.0, 10.0, 10.0]])
    estimate, radius = gather.irradiance_estimate(photon_map, far, np.array([[0, 0, 1.0]]),
                                                  k=10, max_radius=0.5)
    assert np.all(estimate == 0.0) and np.all(np.isfinite(radius))
    empty = plane_map(store, 0, 1.0, seed=9)
    estimate, _ = gather.irradiance_estimate(empty, far, np.array([[0, 0, 1.0]]), k=10,
                                             max_radius=0.5)
    assert np.all(estimate == 0.0)


def test_k_larger_than_the_map_uses_every_photon(gather, store):
    photon_map = plane_map(store, 10, 1.0, seed=10)
    query = np.array([[0.5, 0.5, 0.0]])
    estimate, radius = gather.irradiance_estimate(photon_map, query, np.array([[0, 0, 1.0]]),
                                                  k=1000, max_radius=5.0)
    # fewer than k photons within max_radius: the disc is the whole max_radius
    assert radius[0] == 5.0
    assert estimate[0, 0] == pytest.approx(1.0 / (np.pi * 25.0), rel=1e-6)
