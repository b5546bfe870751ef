"""The checks of step 2C, the radiance estimate: against a brute-force neighbour sum, on a
uniformly lit plane, with its filters, its normal test and its empty cases."""

import numpy as np

from photonmap.store import PhotonMap, PhotonRecords

from .grading import (expect, expect_close, expect_equal, expect_shape, expect_within_sigma,
                      grades)

FILTER_KINDS = ("box", "cone", "gaussian")


def plane_map(n, total_power, seed, size=1.0, normal=(0.0, 0.0, 1.0)):
    """Photons uniform on the square [0, size]^2 at z = 0, carrying ``total_power`` W."""
    rng = np.random.default_rng(seed)
    position = np.zeros((n, 3))
    position[:, :2] = rng.random((n, 2)) * size
    normal = np.broadcast_to(np.asarray(normal, dtype=np.float64), (n, 3)).copy()
    records = PhotonRecords(position, -normal, np.full((n, 3), total_power / max(n, 1)),
                            normal, np.ones(n, np.uint8), np.full(n, 2, np.uint8))
    return PhotonMap.from_records(records)


def random_map(n, seed):
    """Photons at random points with random normals and powers, and random queries."""
    rng = np.random.default_rng(seed)
    position = rng.random((n, 3))
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    records = PhotonRecords(position, -normal, rng.random((n, 3)), normal,
                            np.ones(n, np.uint8), np.full(n, 2, np.uint8))
    query = rng.random((60, 3))
    query_normal = rng.normal(size=(60, 3))
    query_normal /= np.linalg.norm(query_normal, axis=1, keepdims=True)
    return PhotonMap.from_records(records), query, query_normal


def polar_uniform_map(centre, radius, irradiance, rings=200, spokes=16):
    """A uniform irradiance E over the disc of ``radius`` about ``centre`` (z = 0), as
    photons: ring i of ``rings`` at its mid-radius, carrying E times the ring's area,
    split over ``spokes`` photons at equal angles."""
    edges = np.linspace(0.0, radius, rings + 1)
    middle = (edges[:-1] + edges[1:]) / 2                           # (rings,)
    power = irradiance * np.pi * (edges[1:] ** 2 - edges[:-1] ** 2) / spokes
    angle = (np.arange(spokes) + 0.5) * 2 * np.pi / spokes
    d, a = np.meshgrid(middle, angle, indexing="ij")                # (rings, spokes)
    n = rings * spokes
    position = np.zeros((n, 3))
    position[:, 0] = centre[0] + (d * np.cos(a)).ravel()
    position[:, 1] = centre[1] + (d * np.sin(a)).ravel()
    normal = np.tile([0.0, 0.0, 1.0], (n, 1))
    records = PhotonRecords(position, -normal, np.repeat(power, spokes)[:, None] * np.ones(3),
                            normal, np.ones(n, np.uint8), np.full(n, 2, np.uint8))
    return PhotonMap.from_records(records)


def brute_force_irradiance(photon_map, position, normal, k, max_radius, normal_cos):
    """The estimate written the slow way: sort all distances for each query point. The
    photons summed lie within the sphere: the k - 1 nearest, the k-th setting r (or all
    of those within max_radius, where fewer than k are)."""
    photon_position = photon_map.position.astype(np.float64)
    result = np.zeros((len(position), 3))
    for i in range(len(position)):                     # a check's brute force: few points
        distance = np.linalg.norm(photon_position - position[i], axis=1)
        order = np.argsort(distance)[:k]
        found = order[distance[order] <= max_radius]
        r = distance[order[-1]] if len(found) == k else max_radius
        inside = found[:-1] if len(found) == k else found      # the k-th sets r: left out
        agree = photon_map.normal[inside].astype(np.float64) @ normal[i] >= normal_cos
        result[i] = (photon_map.power[inside][agree].astype(np.float64).sum(axis=0)
                     / (np.pi * r * r))
    return result


def grid_on_the_plane():
    """400 query points on a grid spaced wider than two radii (0.2 m), normals up."""
    grid = (np.arange(20) + 0.5) / 20 * 0.6 + 0.2
    x, y = np.meshgrid(grid, grid)
    query = np.stack([x.ravel(), y.ravel(), np.zeros(400)], axis=1)
    return query, np.broadcast_to([0.0, 0.0, 1.0], query.shape)


# 2C.1 filter_weights: box, cone and Gaussian, each integrating to pi r^2

@grades("2C.1")
def check_filters_are_normalised(step):
    # int_0^r w(d) 2 pi d dd = pi r^2, by 64-point Gauss-Legendre quadrature: exact for
    # the box and the cone (polynomials in d), good to ~1e-15 for the smooth Gaussian
    node, weight = np.polynomial.legendre.leggauss(64)
    for kind in FILTER_KINDS:
        for radius in (1.0, 0.037):
            d = radius * (node + 1) / 2                          # the nodes on [0, r]
            w = np.asarray(step.filter_weights(d[None, :], np.full((1, 1), radius), kind))
            expect_shape(w, (1, 64), f"{kind} weights of (1, 64) distances")
            integral = np.sum(weight * w[0] * 2 * np.pi * d) * radius / 2
            expect_close(integral / (np.pi * radius**2), 1.0,
                         f"the {kind} filter's weights integrated over a disc of radius "
                         f"{radius} m, over pi r^2", atol=1e-12)


@grades("2C.1")
def check_filters_have_their_closed_forms(step):
    # At d = 0, r/2 and r: the box 1; Jensen's cone (1 - d/r) / (1 - 2/3) = 3, 1.5, 0;
    # the Gaussian alpha (1 - (1 - exp(-beta d^2 / 2r^2)) / (1 - exp(-beta))), alpha
    # = 1.7283 (the bracket's mean over the disc, 0.57860, inverted), beta = 1.953.
    beta = 1.953
    alpha = 1.0 / (1.0 - (1.0 - 2.0 / beta * (1.0 - np.exp(-beta / 2.0)))
                   / (1.0 - np.exp(-beta)))
    radius = 0.25
    distance = np.array([[0.0, radius / 2, radius]] * 2)
    u = (distance / radius) ** 2
    expected = {"box": np.ones_like(distance), "cone": 3.0 * (1.0 - distance / radius),
                "gaussian": alpha * (1.0 - (1.0 - np.exp(-beta * u / 2))
                                     / (1.0 - np.exp(-beta)))}
    for kind in FILTER_KINDS:
        w = step.filter_weights(distance, np.full((2, 1), radius), kind)
        expect_close(w, expected[kind], f"{kind} weights at d = 0, r/2, r (r = 0.25 m)",
                     rtol=1e-12, atol=1e-15)
    try:
        step.filter_weights(distance, np.full((2, 1), radius), "triangle")
    except ValueError:
        return
    raise AssertionError("filter_weights(..., 'triangle'): returned weights; an unknown "
                         "filter must raise ValueError naming the filters there are")


@grades("2C.1")
def check_filtered_estimates_agree_with_the_box_on_uniform_light(step):
    photon_map = plane_map(100_000, 1.0, seed=5)
    rng = np.random.default_rng(6)
    query = np.zeros((300, 3))
    query[:, :2] = rng.random((300, 2)) * 0.6 + 0.2
    normal = np.broadcast_to([0.0, 0.0, 1.0], query.shape)
    box, _ = step.irradiance_estimate(photon_map, query, normal, k=100, max_radius=0.2)
    for kind in ("cone", "gaussian"):
        other, _ = step.irradiance_estimate(photon_map, query, normal, k=100,
                                            max_radius=0.2, filter=kind)
        # all three are unbiased on uniform light; the filtered ones are noisier
        expect_close(other[:, 0].mean(), box[:, 0].mean(),
                     f"mean irradiance of a uniformly lit plane with the {kind} filter "
                     "[W/m^2], against the box filter's", rtol=0.03)


# 2C.2 irradiance_estimate: the k nearest, the disc, the normal test, the sum

@grades("2C.2")
def check_estimate_equals_a_brute_force_neighbour_sum(step):
    photon_map, query, query_normal = random_map(4000, seed=3)
    for k, max_radius in [(30, 1.0), (30, 0.08), (4000, 0.5)]:
        estimate, _ = step.irradiance_estimate(photon_map, query, query_normal, k=k,
                                               max_radius=max_radius, normal_cos=0.2)
        brute = brute_force_irradiance(photon_map, query, query_normal, k, max_radius, 0.2)
        expect_close(estimate, brute, f"irradiance at 60 points (k = {k}, max_radius = "
                     f"{max_radius} m), against a brute-force sum", rtol=1e-5, atol=1e-9)


@grades("2C.2")
def check_a_uniformly_lit_plane_gives_its_irradiance(step):
    # Photons of a Poisson process of density lambda: the k - 1 photons within the sphere
    # of the k-th give E[(k - 1) / (pi r_k^2)] = lambda, where counting the k-th too
    # reads lambda k / (k - 1), 11% high at k = 10 (7 standard errors here). 400 query
    # points on a grid spaced wider than two radii: nearly independent estimates, whose
    # mean is tested within 4 standard errors.
    n = 200_000
    power = 3.0
    photon_map = plane_map(n, power, seed=4)
    query, normal = grid_on_the_plane()
    for k in (10, 100):
        irradiance, _ = step.irradiance_estimate(photon_map, query, normal, k=k,
                                                 max_radius=0.2)
        expect_shape(irradiance, (400, 3), "irradiance at 400 points")
        expected = power / 1.0                                # E = Phi / A, W/m^2
        error = irradiance.std(axis=0, ddof=1) / np.sqrt(len(irradiance))
        expect_within_sigma(irradiance.mean(axis=0), expected, error,
                            f"mean irradiance of a plane lit with 3 W/m^2, k = {k} [W/m^2]")
        # each estimate's own noise: (k - 1) / A with A ~ Gamma(k, lambda) has a relative
        # standard deviation of 1 / sqrt(k - 2)
        expect_close(irradiance[:, 0].std() / expected, 1 / np.sqrt(k - 2),
                     f"relative spread of the estimates at k = {k}", rtol=0.25)


@grades("2C.2")
def check_a_uniform_irradiance_gives_the_same_estimate_under_every_filter(step):
    # Deterministic: the disc's photons carry exactly E per unit area (rings of the
    # disc, at their mid-radius), and with k above the map's size the disc is the whole
    # max_radius. The box sums the ring areas, pi r^2 E: exact up to float32 power
    # (measured 2e-9). The cone and the Gaussian take each ring's weight at its
    # mid-radius, a midpoint rule over 200 rings (measured 1.3e-5 and 5.7e-6); bound 1e-4,
    # where Jensen's alpha would be 47% off and a cone without its 1 - 2/(3k) 3x.
    centre = (0.3, 0.4)
    r = 0.25
    irradiance = 2.0
    photon_map = polar_uniform_map(centre, r, irradiance)
    query = np.array([[centre[0], centre[1], 0.0]])
    for kind in FILTER_KINDS:
        estimate, radius = step.irradiance_estimate(
            photon_map, query, np.array([[0, 0, 1.0]]), k=10 * len(photon_map),
            max_radius=r, filter=kind)
        expect_equal(radius[0], r, f"radius of the disc when k exceeds the map ({kind})")
        expect_close(estimate[0], irradiance, f"irradiance of a uniformly lit disc of "
                     f"2 W/m^2 under the {kind} filter", rtol=1e-4)


@grades("2C.2")
def check_the_normal_test_keeps_photons_on_their_own_side(step):
    # A thin wall: photons lit from above lie on z = 0 with normal +z. The surface's
    # underside (normal -z) at the same points must see none of them.
    photon_map = plane_map(50_000, 1.0, seed=7)
    query = np.array([[0.5, 0.5, 0.0], [0.3, 0.6, 0.0]])
    up = np.array([[0.0, 0.0, 1.0]] * 2)
    lit, _ = step.irradiance_estimate(photon_map, query, up, k=50, max_radius=0.2)
    dark, _ = step.irradiance_estimate(photon_map, query, -up, k=50, max_radius=0.2)
    expect(np.all(lit > 0.5), f"irradiance on the lit side of a plane of 1 W/m^2: "
           f"{np.asarray(lit).min():.3g} W/m^2 at the least, where about 1 was expected")
    expect_close(dark, 0.0, "irradiance on the underside of a plane lit from above "
                 "(photons whose normal disagrees do not count)")


@grades("2C.2")
def check_nothing_found_gives_zero_not_nan(step):
    photon_map = plane_map(1000, 1.0, seed=8)
    far = np.array([[10.0, 10.0, 10.0]])
    estimate, radius = step.irradiance_estimate(photon_map, far, np.array([[0, 0, 1.0]]),
                                                k=10, max_radius=0.5)
    expect_close(estimate, 0.0, "irradiance 10 m from every photon")
    expect(np.all(np.isfinite(radius)), f"radius where no photon was found: {radius}")
    empty = plane_map(0, 1.0, seed=9)
    estimate, _ = step.irradiance_estimate(empty, far, np.array([[0, 0, 1.0]]), k=10,
                                           max_radius=0.5)
    expect_close(estimate, 0.0, "irradiance from an empty map")


@grades("2C.2")
def check_k_larger_than_the_map_uses_every_photon(step):
    photon_map = plane_map(10, 1.0, seed=10)
    query = np.array([[0.5, 0.5, 0.0]])
    estimate, radius = step.irradiance_estimate(photon_map, query, np.array([[0, 0, 1.0]]),
                                                k=1000, max_radius=5.0)
    # fewer than k photons within max_radius: the disc is the whole max_radius
    expect_equal(radius[0], 5.0, "radius with 10 photons, k = 1000, max_radius = 5 m")
    expect_close(estimate[0, 0], 1.0 / (np.pi * 25.0), "irradiance of 10 photons carrying "
                 "1 W, over the disc of max_radius 5 m [W/m^2]", rtol=1e-6)


# 2C.3 radiance_estimate: L_r = (rho_d / pi) E

@grades("2C.3")
def check_a_uniformly_lit_plane_gives_rho_e_over_pi(step):
    # As for the irradiance: the mean of 400 nearly independent estimates within 4
    # standard errors of (rho / pi) E k / (k - 1), their spread about 1/sqrt(k)
    n = 200_000
    power = 3.0
    k = 100
    photon_map = plane_map(n, power, seed=4)
    query, normal = grid_on_the_plane()
    rho = np.array([0.8, 0.5, 0.2])
    radiance = step.radiance_estimate(photon_map, query, normal,
                                      np.broadcast_to(rho, query.shape), k=k, max_radius=0.2)
    expect_shape(radiance, (400, 3), "radiance at 400 points")
    expected = rho * power / np.pi * k / (k - 1)
    error = radiance.std(axis=0, ddof=1) / np.sqrt(len(radiance))
    expect_within_sigma(radiance.mean(axis=0), expected, error,
                        "mean radiance of a plane of reflectance (0.8, 0.5, 0.2) lit with "
                        "3 W/m^2, (rho / pi) E k/(k-1) [W/(m^2 sr)]")
    expect_close(radiance[:, 0].std() / expected[0], 1 / np.sqrt(k),
                 "relative spread of the estimates at k = 100", rtol=0.25)


@grades("2C.3")
def check_radiance_is_rho_over_pi_times_the_estimate_it_is_asked_for(step):
    # Point by point: the irradiance estimate with the same k, radius, filter and normal
    # test, times rho_d / pi
    photon_map, query, query_normal = random_map(4000, seed=11)
    rho = np.random.default_rng(12).random((len(query), 3))
    for kind, k, max_radius, normal_cos in [("box", 30, 1.0, 0.2), ("cone", 12, 0.1, -1.0),
                                            ("gaussian", 50, 0.3, 0.5)]:
        radiance = step.radiance_estimate(photon_map, query, query_normal, rho, k=k,
                                          max_radius=max_radius, filter=kind,
                                          normal_cos=normal_cos)
        irradiance, _ = step.irradiance_estimate(photon_map, query, query_normal, k=k,
                                                 max_radius=max_radius, filter=kind,
                                                 normal_cos=normal_cos)
        expect_close(radiance, rho / np.pi * irradiance,
                     f"radiance at 60 points ({kind} filter, k = {k}, max_radius = "
                     f"{max_radius} m, normal_cos = {normal_cos}), against (rho / pi) E",
                     rtol=1e-12, atol=1e-300)
