"""The checks of step 1C, store: what a photon caches where it strikes a diffuse surface
(the slide's "location, direction and energy"), and the map's nearest-neighbour look-up
against a brute-force distance matrix.

The closed white box (as in step 1B's checks): a point light inside a closed box of
reflectance rho. Every photon hits a wall at each bounce and is cached there with the
power it brought, so the map holds Phi / (1 - rho), within 4 standard errors
Phi sqrt(rho / N) / (1 - rho).
"""

import numpy as np

from photonmap.emit import emit_photons
from photonmap.scene import scene_from_dict
from photonmap.support.trace import RayTracer

from .grading import (expect, expect_close, expect_equal, expect_shape, expect_within_sigma,
                      grades, reference_module)
from .scenes import closed_box


def random_records(step, n, seed=0):
    """``n`` photon records at random points of the unit cube (``step``'s PhotonRecords)."""
    rng = np.random.default_rng(seed)
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return step.PhotonRecords(position=rng.random((n, 3)), direction=-normal,
                              power=rng.random((n, 3)) * 1e-3, normal=normal,
                              bounces=rng.integers(0, 5, n).astype(np.uint8),
                              path=rng.integers(0, 3, n).astype(np.uint8))


def ball_over_a_mirror():
    """A diffuse ball of 80 smooth faces (shading normals up to 20 degrees off the
    facets') over a mirror floor, in an open scene: photons hit the ball, the mirror or
    nothing."""
    return scene_from_dict({
        "camera": {"position": [0, 0, 4], "look_at": [0, 0, 0], "fov": 40, "width": 4,
                   "height": 4},
        "materials": {"grey": {"diffuse": 0.5}, "mirror": {"specular": 0.9}},
        "shapes": [{"type": "sphere", "material": "grey", "radius": 1.0, "subdivisions": 1},
                   {"type": "rectangle", "material": "mirror", "translate": [0, -1.5, 0],
                    "rotate": {"axis": "x", "degrees": -90}, "scale": 4}],
        "lights": [{"type": "point", "position": [0, 2, 0], "intensity": 1}],
    })


def one_bounce_on_the_ball(n, seed):
    """Rays from (0.3, 2.5, 0.2) in every direction below it, traced once: the scene, its
    hits, their facing normals, and the rays' direction, power and path."""
    scene = ball_over_a_mirror()
    rng = np.random.default_rng(seed)
    direction = rng.normal(size=(n, 3))
    direction[:, 1] = -np.abs(direction[:, 1])
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    origin = np.broadcast_to([0.3, 2.5, 0.2], (n, 3)).copy()
    hits = RayTracer(scene, workers=1).intersect(origin, direction)
    facing = hits.facing(direction)
    power = rng.random((n, 3))
    path = rng.integers(0, 3, n).astype(np.uint8)
    return scene, hits, facing, direction, power, path


# 1C.1 cache_photons: the location, direction and energy of the photon

@grades("1C.1")
def check_the_map_caches_where_a_photon_struck_its_direction_and_its_power(step):
    # 20,000 rays from above a smooth diffuse ball over a mirror (1,455 hit the ball,
    # 5,113 the mirror, the rest nothing): the photons cached are
    # those that hit the ball (not the mirror, not the sky), each with the hit point, its
    # direction and power as it arrived, the shading normal turned to its side, the
    # bounce count and its path
    scene, hits, facing, direction, power, path = one_bounce_on_the_ball(20_000, seed=1)
    cached, records = step.cache_photons(hits, facing, direction, power, path, 2,
                                         scene.is_diffuse)
    on_ball = np.flatnonzero(hits.hit & scene.is_diffuse[np.where(hits.hit, hits.material, 0)])
    on_mirror = np.sum(hits.hit) - len(on_ball)
    expect(len(on_ball) > 1000 and on_mirror > 1000, "the check's scene: too few hits")
    expect_equal(np.asarray(cached), on_ball, f"the photons cached: those that hit the "
                 f"diffuse ball ({len(on_ball)}), not the mirror ({on_mirror}) nor nothing "
                 f"({np.sum(~hits.hit)})")
    expect_equal(len(records.position), len(on_ball), "records of the photons cached")
    expect_close(records.position, hits.position[on_ball], "where the cached photons "
                 "struck [m]", atol=0.0)
    expect_close(records.direction, direction[on_ball], "the cached photons' direction "
                 "(of flight, as they arrived)", atol=0.0)
    expect_close(records.power, power[on_ball], "the cached photons' power (as it "
                 "arrived, before the roulette) [W]", atol=0.0)
    expect_close(records.normal, facing[0][on_ball], "the cached photons' normal (the "
                 "shading normal, on the side they came from)", atol=1e-12)
    expect_equal(np.asarray(records.bounces), np.full(len(on_ball), 2, np.uint8),
                 "bounce counts of photons cached at their third hit (2 before)")
    expect_equal(np.asarray(records.path), path[on_ball], "path types of the cached photons")


@grades("1C.1")
def check_bounce_counts_saturate_at_255(step):
    # The count is a byte: after 255 bounces it stays 255 (the bounce cap may be higher)
    scene, hits, facing, direction, power, path = one_bounce_on_the_ball(2000, seed=2)
    _, records = step.cache_photons(hits, facing, direction, power, path, 300,
                                    scene.is_diffuse)
    bounces = np.asarray(records.bounces)
    expect(bounces.dtype == np.uint8, f"bounce counts as {bounces.dtype}, where uint8 (one "
           "byte) was expected")
    expect_equal(bounces, np.full(len(bounces), 255, np.uint8), "bounce counts of photons "
                 "cached after 300 bounces")


@grades("1C.1")
def check_a_closed_white_box_caches_phi_over_one_minus_rho(step):
    # The photon pass (the reference's) with this cache_photons: every hit cached with
    # the power that arrived, so the map holds Phi / (1 - rho)
    scatter = reference_module("scatter", cache_photons=step.cache_photons)
    n = 40_000
    rho = 0.5
    scene = closed_box(rho)
    tracer = RayTracer(scene, workers=1)
    rng = np.random.default_rng(11)
    records, _ = scatter.trace_photons(scene, tracer, emit_photons(scene, n, rng=rng), rng=rng)
    power = scene.point_lights[0].power[0]                      # 4 pi W per channel
    expect_within_sigma(np.asarray(records.power).sum(axis=0), power / (1 - rho),
                        power * np.sqrt(rho / n) / (1 - rho),
                        "power cached in a closed white box of reflectance 0.5, "
                        "Phi / (1 - rho) [W]")


# 1C.2 PhotonMap.nearest: the nearest-neighbour look-up

def brute_force(photon_map, query):
    """(distance matrix (q, n), its rows sorted) of the query points to every photon."""
    position = np.asarray(photon_map.position, dtype=np.float64)
    matrix = np.linalg.norm(query[:, None, :] - position[None, :, :], axis=2)
    return matrix, np.sort(matrix, axis=1)


@grades("1C.2")
def check_the_nearest_photons_match_brute_force(step):
    photon_map = step.PhotonMap.from_records(random_records(step, 3000, seed=1))
    query = np.random.default_rng(2).random((50, 3))
    k = 20
    distance, index = photon_map.nearest(query, k, np.inf, workers=1)
    expect_shape(distance, (50, k), "distances of the 20 nearest photons to 50 points")
    expect_shape(index, (50, k), "indices of the 20 nearest photons to 50 points")
    matrix, brute = brute_force(photon_map, query)
    expect_close(distance, brute[:, :k], "distances of the 20 nearest photons, against a "
                 "brute-force distance matrix [m]", rtol=1e-12, atol=1e-8)
    expect_close(np.take_along_axis(matrix, np.asarray(index), axis=1), brute[:, :k],
                 "distances of the photons the indices name, against the brute force [m]",
                 rtol=1e-12, atol=1e-8)


@grades("1C.2")
def check_no_photon_beyond_max_radius_is_found(step):
    # Within 0.1 m: as many photons as lie there, up to k, the rest "not found" (distance
    # inf, index len(map))
    photon_map = step.PhotonMap.from_records(random_records(step, 3000, seed=3))
    query = np.random.default_rng(4).random((50, 3))
    k = 30
    distance, index = photon_map.nearest(query, k, 0.1, workers=1)
    distance = np.asarray(distance)
    index = np.asarray(index)
    matrix, brute = brute_force(photon_map, query)
    within = np.minimum(np.sum(matrix <= 0.1, axis=1), k)          # (50,)
    found = index < len(photon_map)
    expect_equal(found.sum(axis=1), within, "photons found within max_radius = 0.1 m of "
                 "each of 50 points (at most k = 30)")
    expect(np.all(found == (np.arange(k)[None, :] < within[:, None])), "the photons found "
           "come first in each row, nearest first, and the rest are not found")
    expect_close(distance[found], brute[:, :k][found], "distances of the photons found "
                 "within max_radius [m]", rtol=1e-12, atol=1e-8)
    expect(np.all(np.isinf(distance[~found])), "distances where no photon was found "
           "within max_radius: not all inf")
    expect_equal(index[~found], np.full(np.sum(~found), len(photon_map)), "indices where "
                 "no photon was found within max_radius (len(map))")


@grades("1C.2")
def check_more_neighbours_than_photons_and_an_empty_map(step):
    photon_map = step.PhotonMap.from_records(random_records(step, 40, seed=5))
    query = np.random.default_rng(6).random((7, 3))
    distance, index = photon_map.nearest(query, 100, np.inf, workers=1)
    expect_shape(distance, (7, 100), "distances of k = 100 neighbours in a map of 40")
    found = np.asarray(index) < 40
    expect(np.all(found[:, :40]) and not np.any(found[:, 40:]), "k = 100 in a map of 40 "
           "photons: all 40 found, and the other 60 of each row not found")
    _, brute = brute_force(photon_map, query)
    expect_close(np.asarray(distance)[:, :40], brute, "distances of all 40 photons [m]",
                 rtol=1e-12, atol=1e-8)
    distance, index = photon_map.nearest(query, 1, np.inf, workers=1)
    expect_shape(index, (7, 1), "the nearest photon (k = 1) to 7 points")
    expect_close(distance[:, 0], brute[:, 0], "distance of the nearest photon [m]",
                 rtol=1e-12, atol=1e-8)
    empty = step.PhotonMap.from_records(random_records(step, 0))
    distance, index = empty.nearest(query, 5, 1.0, workers=1)
    expect_shape(index, (7, 5), "neighbours of 7 points in an empty map")
    expect(np.all(np.isinf(distance)) and np.all(np.asarray(index) == 0), "an empty map: "
           "every neighbour not found (distance inf, index 0 = len(map))")
