"""Final gathering (beyond 2C): the texels, their irradiance, and the gather rays.

- The texel grid against geometry: every point falls in the small triangle its texel
  number names, the s^2 texels have equal areas (a chi-square test), and centroids map
  back to their own texel.
- The texels' irradiance against brute force: each photon found on its triangle and its
  texel by point-in-triangle tests, ``E = sum dPhi / A`` summed by hand; and against a
  closed form, a plane under a point light, where a texel's photon count is Poisson with
  the mean of ``I cos(theta) / d^2`` over the texel.
- The gather rays against Lambert's formula: in a convex room, the final-gathering
  estimate at a point is ``rho / pi`` times the irradiance that the texels' piecewise
  constant radiance sends it, a sum of polygon irradiances; and in the furnace, whose
  radiance is known in closed form, the whole render with final gathering.
"""

import tomllib

import numpy as np
import pytest
from scipy import stats

from photonmap import RenderSettings, load_scene, render
from photonmap.finalgather import (drop_photons, final_gather, precompute_irradiance,
                                   stratified_square)
from photonmap.gather import irradiance_estimate
from photonmap.measure import closed_form
from photonmap.passes import photon_pass
from photonmap.scene import scene_from_dict
from photonmap.support.geometry import face_normals, triangle_areas
from photonmap.support.sampling import dot
from photonmap.support.texels import TexelGrid, texel_centroids, texel_index
from photonmap.support.trace import RayTracer

pytestmark = pytest.mark.step_2C     # final gathering goes beyond 2C's radiance estimate


def edited(name, change):
    """The scene ``name`` with ``change(data)`` applied to its parsed file first."""
    scene = load_scene(name)
    with open(scene.path, "rb") as file:
        data = tomllib.load(file)
    change(data)
    return scene_from_dict(data, path=scene.path)


def texel_corners(grid, scene):
    """The three corners (T, 3, 3) of each texel, from its centroid: a lower texel has
    its centroid 1/3 of a cell from the grid lines below it, an upper one 2/3."""
    s = grid.subdivisions[grid.owner]
    u, v = texel_centroids(s, np.arange(len(grid)) - grid.first[grid.owner])
    third = 1.0 / (3.0 * s)
    upper = np.isclose((u * s) % 1.0, 2.0 / 3.0)
    sign = np.where(upper, -1.0, 1.0)[:, None]
    offsets = np.array([[-1.0, -1.0], [2.0, -1.0], [-1.0, 2.0]])        # lower texel
    bary = np.stack([u, v], axis=1)[:, None, :] + sign[:, None] * offsets[None] * third[:, None, None]
    tri = scene.triangles[grid.owner]                                      # (T, 3, 3)
    return (tri[:, None, 0] + bary[:, :, 0:1] * (tri[:, None, 1] - tri[:, None, 0])
            + bary[:, :, 1:2] * (tri[:, None, 2] - tri[:, None, 0]))


def inside(point, corners, tolerance=1e-9):
    """Whether 2D or 3D points (n, d) lie in triangles (n, 3, d), by barycentrics."""
    e1, e2, p = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0], point - corners[:, 0]
    d11, d12, d22 = dot(e1, e1), dot(e1, e2), dot(e2, e2)
    p1, p2 = dot(p, e1), dot(p, e2)
    det = d11 * d22 - d12 * d12
    b1, b2 = (d22 * p1 - d12 * p2) / det, (d11 * p2 - d12 * p1) / det
    return (b1 >= -tolerance) & (b2 >= -tolerance) & (b1 + b2 <= 1 + tolerance)


# The texel grid

@pytest.mark.parametrize("s", [1, 2, 3, 7, 40])
def test_each_point_falls_in_the_small_triangle_its_texel_names(s):
    # Seed 0, 20,000 points uniform on the triangle (u, v >= 0, u + v <= 1): the texel
    # number's corners (from its centroid) hold the point, up to 1e-9 in barycentrics.
    rng = np.random.default_rng(0)
    u, v = rng.random((2, 20_000))
    flip = u + v > 1
    u[flip], v[flip] = 1 - u[flip], 1 - v[flip]
    cuts = np.full(len(u), s)
    index = texel_index(cuts, u, v)
    assert index.min() >= 0 and index.max() < s * s
    cu, cv = texel_centroids(cuts, index)
    third = 1.0 / (3.0 * s)
    upper = np.isclose((cu * s) % 1.0, 2.0 / 3.0)
    sign = np.where(upper, -1.0, 1.0)[:, None, None]
    corners = (np.stack([cu, cv], axis=1)[:, None, :]
               + sign * np.array([[-1.0, -1.0], [2.0, -1.0], [-1.0, 2.0]])[None] * third)
    assert np.all(inside(np.stack([u, v], axis=1), corners))
    # Equal areas: each of the s^2 texels holds 1/s^2 of the points (chi-square, 1e-3)
    if s > 1:
        counts = np.bincount(index, minlength=s * s)
        assert stats.chisquare(counts).pvalue > 1e-3
    # The centroids map back to their own texel, and the corners of the grid too
    every = np.arange(s * s)
    assert np.array_equal(texel_index(np.full(s * s, s), *texel_centroids(
        np.full(s * s, s), every)), every)
    corner_index = texel_index(np.full(3, s), np.array([0.0, 1.0, 0.0]),
                               np.array([0.0, 0.0, 1.0]))
    assert corner_index.min() >= 0 and corner_index.max() < s * s


def test_the_grid_covers_each_diffuse_triangle_once():
    # cornell: each diffuse triangle's texels add up to its area; the blank texel T is
    # where misses (-1) go. 200 photons per triangle at k = 10: s = round(sqrt(20)) = 4.
    scene = load_scene("cornell")
    grid = TexelGrid.for_photons(scene, np.full(len(scene.triangles), 200), 10)
    assert np.all(grid.subdivisions[:-1] == 4)
    areas = np.bincount(grid.owner, grid.area, minlength=len(scene.triangles))
    np.testing.assert_allclose(areas, triangle_areas(scene.triangles), rtol=1e-12)
    assert grid.texel(np.array([-1]), np.zeros(1), np.zeros(1))[0] == len(grid)


# The texels' irradiance

@pytest.fixture(scope="module")
def cornell_photons():
    scene = load_scene("cornell")
    tracer = RayTracer(scene, workers=2)
    packed, _ = photon_pass(scene, 20_000, seed=4, tracer=tracer)
    return scene, tracer, packed


def test_texel_irradiance_is_flux_over_area_by_brute_force(cornell_photons):
    # cornell, 20k photons (seed 4), k = 20. Each photon's triangle by a point-in-triangle
    # test against all 36 (within 1e-9 m of its plane), its side by the sign of its
    # normal along the triangle's, its texel by a point-in-triangle test against that
    # triangle's texels; the sums of its power over texel area must equal the texels'
    # to 1e-9, and no photon may be lost.
    scene, tracer, photon_map = cornell_photons
    texels = precompute_irradiance(scene, tracer, photon_map, k=20)
    grid = texels.grid
    assert texels.lost_photons == 0
    corners = texel_corners(grid, scene)
    position, normal = photon_map.position, photon_map.normal.astype(np.float64)
    power = photon_map.power.astype(np.float64)
    expected = np.zeros((len(grid) + 1, 2, 3))
    face = face_normals(scene.triangles)
    for t in range(len(scene.triangles)):
        on_plane = np.abs(dot(position - scene.triangles[t, 0], np.broadcast_to(
            face[t], position.shape))) < 1e-9
        rows = np.flatnonzero(on_plane & inside(position, np.broadcast_to(
            scene.triangles[t], (len(position), 3, 3))))
        mine = np.flatnonzero(grid.owner == t)
        if len(rows) == 0:
            continue
        holds = inside(np.repeat(position[rows], len(mine), axis=0),  # every photon
                       np.tile(corners[mine], (len(rows), 1, 1))).reshape(len(rows), -1)
        assert np.all(holds.any(axis=1))
        holder = mine[np.argmax(holds, axis=1)]
        side = (normal[rows] @ face[t] < 0).astype(int)
        np.add.at(expected, (holder, side), power[rows] / grid.area[holder][:, None])
    np.testing.assert_allclose(texels.irradiance, expected, rtol=1e-9, atol=1e-12)
    assert texels.photons.sum() == len(photon_map)
    # Flux is conserved: sum E A over the texels is the map's power
    flux = np.einsum("tsc,t->c", texels.irradiance[:-1], grid.area)
    np.testing.assert_allclose(flux, photon_map.total_power, rtol=1e-9)


def test_texels_agree_with_the_kd_tree_estimate_away_from_edges(cornell_photons):
    # The radiance estimate (k = 100 nearest, box filter) at the centroids of texels of
    # about 100 photons (60 or more), on the side the photons came from, away from edges
    # (all k nearest photons pass the normal test, so the disc lies on the texel's wall).
    # Both estimate the same irradiance with ~10% noise each: their ratio over those
    # texels has mean 1 within 3% and an rms deviation below 0.25 (seed 4).
    scene, tracer, photon_map = cornell_photons
    texels = precompute_irradiance(scene, tracer, photon_map, k=100)
    grid = texels.grid
    side = np.argmax(texels.photons, axis=1)                               # (T,)
    busy = np.flatnonzero(texels.photons[np.arange(len(grid)), side] >= 60)
    centre = grid.centroids(scene)[busy]
    face = tracer.geometric_normal[grid.owner[busy]] * np.where(side[busy] == 0, 1.0,
                                                                 -1.0)[:, None]
    estimate, radius = irradiance_estimate(photon_map, centre, face, k=100,
                                           max_radius=0.5)
    # only where every one of the k nearest photons passed the normal test: no edge
    _, index = photon_map.tree.query(centre, k=100)
    agree = np.einsum("nkj,nj->nk", photon_map.normal_of(index), face) >= 0.9
    interior = np.all(agree, axis=1)
    assert interior.sum() >= 50
    ratio = (texels.irradiance[busy, side[busy]] / estimate)[interior].sum(axis=1) / 3.0
    assert abs(ratio.mean() - 1.0) < 0.03, ratio.mean()
    assert np.sqrt(np.mean((ratio - 1.0) ** 2)) < 0.25


def test_texel_counts_under_a_point_light_are_poisson_about_the_closed_form():
    # plane-point: a plane 1 m under a point light of I = 1 W/sr, rho = 0 (every photon
    # is direct and stored once), 200k photons (seed 3), k = 400. All photons carry the
    # same power phi, so a texel's count is Poisson with mean lambda = E_mean A / phi,
    # E_mean the mean of I cos(theta) / d^2 over the texel (the centroid rule on a 48 x 48
    # sub-grid). Chi-square over the texels with lambda >= 20: p > 1e-3.
    scene = edited("plane-point", lambda data: data["materials"]["white"].update(
        diffuse=1e-6))                                   # stores photons, reflects none
    tracer = RayTracer(scene, workers=2)
    packed, _ = photon_pass(scene, 200_000, seed=3, tracer=tracer)
    photon_map = packed.select(packed.bounces == 0)
    phi = photon_map.power[0, 0].astype(np.float64)
    assert np.allclose(photon_map.power[:, 0], phi, rtol=1e-6)
    texels = precompute_irradiance(scene, tracer, photon_map, k=400)
    grid = texels.grid
    corners = texel_corners(grid, scene)                                    # (T, 3, 3)
    light = scene.point_lights[0]
    # The centroid rule on each texel's 48 x 48 sub-grid of equal small triangles
    m = 48
    su, sv = texel_centroids(np.full(m * m, m), np.arange(m * m))
    points = (corners[:, None, 0] + su[None, :, None] * (corners[:, None, 1] - corners[:, None, 0])
              + sv[None, :, None] * (corners[:, None, 2] - corners[:, None, 0])).reshape(-1, 3)
    up = np.broadcast_to([0.0, 1.0, 0.0], points.shape)
    exact = closed_form.point_light_irradiance(points, up, light.position, light.intensity)
    mean_e = exact[:, 0].reshape(len(grid), -1).mean(axis=1)                # (T,)
    side = 0 if np.dot(tracer.geometric_normal[0], [0.0, 1.0, 0.0]) > 0 else 1
    lam = mean_e * grid.area / phi
    count = texels.photons[:, side]
    busy = lam >= 20
    assert busy.sum() >= 50
    chi2 = np.sum((count[busy] - lam[busy]) ** 2 / lam[busy])
    assert stats.chi2.sf(chi2, busy.sum()) > 1e-3, (chi2, busy.sum())


# The gather rays

def open_room():
    """cornell's five walls (no boxes, no area light) lit by a point light at the centre:
    a convex room, so a point on the floor sees every texel of the other walls."""
    def change(data):
        data["shapes"] = [shape for shape in data["shapes"]
                          if shape["name"] in ("floor", "ceiling", "back", "green wall",
                                               "red wall")]
        data["lights"] = [{"type": "point", "position": [0.0, 0.0, 0.0], "intensity": 1.0}]
        del data["materials"]["light"]
    return edited("cornell", change)


def test_final_gather_is_lamberts_formula_over_the_texels():
    # The open room, 50k photons (seed 2), k = 50. At a floor point x, the gather estimate
    # is rho(x) / pi * sum over texels of the irradiance their uniform radiance sends x
    # (Lambert's formula for polygons; the room is convex, so no texel hides another).
    # 64 independent gathers of 1024 stratified rays each (seed 9): their mean within 4
    # standard errors of it, and the standard error below 0.5% of it.
    scene = open_room()
    tracer = RayTracer(scene, workers=2)
    packed, _ = photon_pass(scene, 50_000, seed=2, tracer=tracer)
    texels = precompute_irradiance(scene, tracer, packed, k=50)
    grid = texels.grid
    x = np.array([0.3, -1.0, -0.2])
    floor = np.array([0.0, 1.0, 0.0])
    corners = texel_corners(grid, scene)
    incoming = np.zeros(3)
    for t in range(len(grid)):
        if np.all(np.abs((corners[t] - x) @ floor) < 1e-12):
            continue                                   # the floor's own texels
        front = np.dot(x - corners[t, 0], tracer.geometric_normal[grid.owner[t]]) > 0
        incoming += closed_form.polygon_irradiance(
            x[None], floor[None], corners[t], texels.radiance[t, 0 if front else 1])[0]
    rho = scene.diffuse[scene.triangle_material[0]]
    expected = rho / np.pi * incoming
    hits = tracer.intersect(np.tile(x + [0.0, 0.5, 0.0], (64, 1)),
                            np.tile(-floor, (64, 1)))
    normal = np.tile(floor, (64, 1))
    gathered = final_gather(scene, tracer, texels, hits, normal,
                            np.tile(rho, (64, 1)), rays=1024, max_depth=0,
                            rng=np.random.default_rng(9))
    mean, error = gathered.mean(axis=0), gathered.std(axis=0, ddof=1) / np.sqrt(64)
    assert np.all(error < 0.005 * expected), (error, expected)
    assert np.all(np.abs(mean - expected) < 4.0 * error), (mean, expected, error)


def test_stratified_square_puts_one_sample_in_each_cell():
    # 24 rays: a 4 x 6 grid; each cell holds one sample of each point, uniform within it
    # (the offsets' chi-square over 10 bins, 2000 points, seed 1, p > 1e-3).
    u = stratified_square(2000, 24, rng=np.random.default_rng(1))
    cell = (np.floor(u[:, :, 0] * 4) + 4 * np.floor(u[:, :, 1] * 6)).astype(int)
    assert np.all(np.sort(cell, axis=1) == np.arange(24))
    offset = (u[:, :, 0] * 4) % 1.0
    assert stats.chisquare(np.histogram(offset, bins=10, range=(0, 1))[0]).pvalue > 1e-3


@pytest.mark.parametrize("rho, spread", [(0.3, 0.0052), (0.8, 0.0034)])
def test_furnace_with_final_gathering_is_unbiased(rho, spread):
    # The furnace: 81,920 triangles, so one texel each with about one photon: every
    # texel is noisy, but E = sum dPhi / A is unbiased, and so is the gather. The
    # indirect term is rho^2 I / (pi R^2 (1 - rho)) (the whole answer less the direct
    # rho I / (pi R^2)), up to the tessellation's margin (furnace_bounds). 50k photons,
    # 16x16 pixels, 4 spp, 64 gather rays. Measured over seeds 1-30: the indirect mean
    # over the exact 0.9997 (rho 0.3) and 0.9994 (rho 0.8), standard deviation a seed
    # ``spread``. Seeds 1-6: their mean within 4 standard errors.
    scene = edited("furnace", lambda data: data["materials"]["grey"].update(diffuse=rho))
    seeds = range(1, 7)
    means = [render(scene, RenderSettings(
        photons=50_000, k=20, spp=4, gather_rays=64, width=16, height=16, seed=seed,
    )).components["indirect"][..., 0].mean() for seed in seeds]
    exact = closed_form.furnace_radiance(rho, 1.0, 1.0)
    low, high = closed_form.furnace_bounds(scene)
    margin = max(high[0] - exact, exact - low[0]) / exact            # relative
    indirect = rho * exact                                            # rho^2 I / ...
    error = abs(np.mean(means) / indirect - 1.0)
    assert error <= 4.0 * spread / np.sqrt(len(seeds)) + margin, (np.mean(means), indirect)


def test_drop_photons_finds_the_side_they_came_from():
    # Two photons on the floor of cornell at (0, -1, 0): one from above (normal +y), one
    # from below (normal -y); the floor's geometric normal points up.
    scene = load_scene("cornell")
    tracer = RayTracer(scene, workers=1)
    position = np.array([[0.0, -1.0, 0.0], [0.0, -1.0, 0.0]])
    normal = np.array([[0.0, 1.0, 0.0], [0.0, -1.0, 0.0]])
    triangle, u, v, side = drop_photons(tracer, position, normal)
    assert np.all(triangle >= 0) and triangle[0] == triangle[1]
    up = tracer.geometric_normal[triangle[0]][1] > 0
    assert list(side) == ([0, 1] if up else [1, 0])
