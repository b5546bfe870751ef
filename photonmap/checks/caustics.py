"""The checks of step 2D, caustics: the cones that hold the specular objects, the mixture
density of overlapping cones, aimed photons that carry the light over that density, and
caustics that land where geometric optics puts them.

- A ball lens (n = 1.5, R = 1) under parallel light: the paraxial focus is
  n R / (2 (n - 1)) = 1.5 R from the centre and the marginal rays cross the axis nearer
  (spherical aberration), so the caustic is brightest on the axis between 1.39 R and
  1.5 R. Measured with the caustic map on screens at several distances.
- A mirror ring of radius R under parallel light in its plane: the nephroid, whose cusp is
  R/2 from the centre (the paraxial focus of a concave mirror of radius R).
"""

import tempfile
from pathlib import Path

import numpy as np

from photonmap import gather, scatter
from photonmap.emit import Photons
from photonmap.scene import scene_from_dict
from photonmap.store import PhotonMap, PhotonRecords
from photonmap.support.sampling import sample_uniform_cone, to_world
from photonmap.support.trace import RayTracer

from .grading import expect, expect_close, expect_shape, grades
from .scenes import (ball_and_screen, cap_intersection, parallel_photons_onto_the_ball,
                     point_light_at_the_origin, two_spheres_under_a_point_light, write_ring)


def overlapping_targets(step):
    """Two spheres seen from the origin as cones of half-angles 0.3 and 0.2 rad whose
    axes are 0.35 rad apart: the cones overlap, neither axis lies in the other cone."""
    alpha = 0.3
    beta = 0.2
    gamma = 0.35
    first = step.SpecularTarget("a", np.array([0.0, 0.0, 2.0]), 2.0 * np.sin(alpha))
    second = step.SpecularTarget(
        "b", 3.0 * np.array([np.sin(gamma), 0.0, np.cos(gamma)]), 3.0 * np.sin(beta))
    return [first, second], (alpha, beta, gamma)


def caustic_records(scene, photons, rng):
    """The L S+ D records of ``photons``, traced by the photon pass (the caustic map's)."""
    records, _ = scatter.trace_photons(scene, RayTracer(scene, workers=2), photons, rng=rng)
    return records.select(records.path == scatter.CAUSTIC)


# 2D.1 cone_towards: the cone of directions that holds a sphere

@grades("2D.1")
def check_the_cone_has_its_closed_form(step):
    # A sphere of radius 0.5 about (1, 2, 2), seen from points 3 m, 1 m and 0.6 m away:
    # sin(theta) = R / d, Omega = 2 pi (1 - cos(theta)); from inside it (0.2 m from its
    # centre) every direction holds it: cos = -1, Omega = 4 pi.
    target = step.SpecularTarget("ball", np.array([1.0, 2.0, 2.0]), 0.5)
    offset = np.array([[3.0, 0.0, 0.0], [0.0, -0.6, 0.8], [0.0, 0.0, -0.6],
                       [0.0, 0.2, 0.0]])
    origin = target.center - offset
    axis, cos_max, solid_angle = step.cone_towards(origin, target)
    expect_shape(axis, (4, 3), "the cones' axes from 4 points")
    expect_shape(cos_max, (4,), "the cones' cos(theta_max) from 4 points")
    distance = np.linalg.norm(offset, axis=1)[:3]
    cos_expected = np.sqrt(1.0 - (0.5 / distance) ** 2)
    expect_close(axis[:3], offset[:3] / distance[:, None],
                 "axes from points 3 m, 1 m and 0.6 m from the sphere's centre",
                 rtol=1e-12, atol=1e-15)
    expect_close(np.linalg.norm(axis, axis=1), 1.0, "length of the axes", atol=1e-12)
    expect_close(cos_max[:3], cos_expected, "cos(theta_max) = sqrt(1 - (R/d)^2) for "
                 "d = 3, 1, 0.6 m and R = 0.5 m", rtol=1e-12)
    expect_close(solid_angle[:3], 2 * np.pi * (1 - cos_expected),
                 "solid angle of the cones, 2 pi (1 - cos(theta_max)) [sr]", rtol=1e-12)
    expect_close(cos_max[3], -1.0, "cos(theta_max) from inside the sphere (every "
                 "direction)", atol=0.0)
    expect_close(solid_angle[3], 4 * np.pi, "solid angle from inside the sphere [sr]",
                 rtol=1e-12)


# 2D.2 mixture_density: photons per steradian of overlapping cones

@grades("2D.2")
def check_overlapping_cones_mixture_density_has_its_known_values(step):
    # Deterministic: n_1 = 300 photons into cone 1, n_2 = 100 into cone 2. The density
    # (photons per steradian) is n_1 / Omega_1 on the axis of cone 1 (outside cone 2),
    # n_2 / Omega_2 on the axis of cone 2, and n_1 / Omega_1 + n_2 / Omega_2 on the
    # bisector of the axes (inside both), Omega = 2 pi (1 - cos theta_max).
    targets, (alpha, beta, gamma) = overlapping_targets(step)
    counts = np.array([300, 100])
    omega = 2 * np.pi * (1 - np.cos([alpha, beta]))
    origin = np.zeros((1, 3))
    axis1 = np.array([[0.0, 0.0, 1.0]])
    axis2 = targets[1].center[None, :] / 3.0
    bisector = (axis1 + axis2) / np.linalg.norm(axis1 + axis2)
    for direction, target, expected, where in [
            (axis1, 0, 300 / omega[0], "on the axis of cone 1"),
            (axis2, 1, 100 / omega[1], "on the axis of cone 2"),
            (bisector, 0, 300 / omega[0] + 100 / omega[1], "between the axes, drawn in 1"),
            (bisector, 1, 300 / omega[0] + 100 / omega[1], "between the axes, drawn in 2")]:
        density = step.mixture_density(origin, direction, targets, counts, target)
        expect_close(density[0], expected, f"photons per steradian {where} (300 photons in "
                     "a cone of 0.3 rad, 100 in one of 0.2 rad)", rtol=1e-12)


@grades("2D.2")
def check_overlapping_cones_carry_the_intensity_times_their_union(step):
    # The aimed photons' power Phi = I / (n p(w)) over a deterministic stratified lattice
    # of each cone's uniform numbers (M x M midpoints, M = 1000): sum_j n_j mean_j(Phi)
    # is the integral of I over the union of the cones, I (Omega_1 + Omega_2 - Omega_12),
    # to the lattice's error at the other cone's edge (measured 3e-5 to 5e-5 relative at
    # M = 250, 500 and 1000; bound 3e-4). Counting the overlap once is what the mixture
    # density is for: dividing by each photon's own cone alone would give
    # I (Omega_1 + Omega_2), 9.7% more here.
    targets, (alpha, beta, gamma) = overlapping_targets(step)
    counts = np.array([300, 100])
    intensity = 2.0
    m = 1000
    grid = (np.arange(m) + 0.5) / m
    u = np.stack(np.meshgrid(grid, grid, indexing="ij"), axis=-1).reshape(-1, 2)
    origin = np.zeros((len(u), 3))
    total = 0.0
    for number, target in enumerate(targets):
        axis, cos_max, _ = step.cone_towards(origin, target)
        direction = to_world(sample_uniform_cone(u, cos_max), axis)
        density = step.mixture_density(origin, direction, targets, counts, number)
        total += counts[number] * np.mean(intensity / density)
    omega = 2 * np.pi * (1 - np.cos([alpha, beta]))
    union = omega.sum() - cap_intersection(alpha, beta, gamma)
    expect_close(total, intensity * union, "power of photons aimed into two overlapping "
                 "cones, against I times the solid angle of their union [W]", rtol=3e-4)


# 2D.3 aim_photons: photons aimed into a cone, their power over n p(w)

@grades("2D.3")
def check_one_cone_from_a_point_light_carries_exactly_i_omega(step):
    scene = two_spheres_under_a_point_light()
    targets = step.specular_targets(scene)[:1]
    light = scene.point_lights[0]
    photons = step.aim_photons(light, targets, np.array([5000]), 0, 5000,
                               rng=np.random.default_rng(0))
    distance = np.linalg.norm(targets[0].center - light.position)
    omega = 2 * np.pi * (1 - np.sqrt(1 - (targets[0].radius / distance) ** 2))
    expect_close(np.asarray(photons.power).sum(axis=0), light.intensity * omega,
                 "power of 5000 photons aimed at one sphere from a point light, against "
                 "I Omega [W]", rtol=1e-9, atol=1e-8)
    # and every direction lies inside the cone
    to_center = (targets[0].center - light.position) / distance
    cos_max = np.sqrt(1 - (targets[0].radius / distance) ** 2)
    inside = np.asarray(photons.direction) @ to_center >= cos_max - 1e-12
    expect(inside.all(), f"directions aimed at a sphere: {np.sum(~inside)} of "
           f"{len(inside)} lie outside its cone")


@grades("2D.3")
def check_aimed_photons_carry_the_light_over_the_mixture_density(step):
    # Photon by photon (any seed): aim_photons gives a point light's photons the power
    # I / (n p(w)) of the mixture density, and directions inside their cone.
    targets, _ = overlapping_targets(step)
    counts = np.array([300, 100])
    light = point_light_at_the_origin()
    for target in (0, 1):
        photons = step.aim_photons(light, targets, counts, target, 2000,
                                   rng=np.random.default_rng(target))
        density = step.mixture_density(photons.position, photons.direction, targets,
                                       counts, target)
        expect_close(photons.power, light.intensity / density[:, None],
                     f"power of photons aimed into cone {target + 1} of two overlapping "
                     "ones, I / (n p(w)) [W]", rtol=1e-12, atol=1e-8)
        axis, cos_max, _ = step.cone_towards(photons.position, targets[target])
        inside = np.einsum("ij,ij->i", photons.direction, axis) >= cos_max - 1e-12
        expect(inside.all(), f"directions aimed into cone {target + 1}: "
               f"{np.sum(~inside)} of {len(inside)} lie outside it")


@grades("2D.3")
def check_an_area_lights_aimed_photons_carry_its_cosine(step):
    # A 1 x 1 m light facing down at y = 2 (radiance 3), a glass sphere of radius 0.4
    # beside it, reaching above the light's plane: each photon carries
    # L_e max(0, cos(theta_y)) A / (n p(w)) and starts offset below the light; the
    # directions of the cone that leave the light backwards carry nothing and are left
    # out (about a third of them here).
    scene = scene_from_dict({
        "camera": {"position": [0, 1, 4], "look_at": [0, 1, 0], "fov": 40, "width": 4,
                   "height": 4},
        "materials": {"floor": {"diffuse": 0.5}, "glass": {"transmission": 1.0, "ior": 1.5},
                      "lamp": {"diffuse": 0.0, "emission": [3.0, 3.0, 3.0]}},
        "shapes": [{"type": "rectangle", "material": "floor", "scale": 3,
                    "rotate": {"axis": "x", "degrees": -90}},
                   {"type": "sphere", "material": "glass", "center": [1.2, 1.9, 0.0],
                    "radius": 0.4, "subdivisions": 3},
                   {"type": "rectangle", "material": "lamp", "translate": [0, 2, 0],
                    "rotate": {"axis": "x", "degrees": 90}, "scale": 0.5}],
    })
    light = scene.area_lights[0]
    targets = step.specular_targets(scene)
    counts = np.array([4000])
    photons = step.aim_photons(light, targets, counts, 0, 4000,
                               rng=np.random.default_rng(3), offset=1e-3)
    position = np.asarray(photons.position)
    direction = np.asarray(photons.direction)
    expect(1000 < len(position) < 4000, f"photons aimed from an area light at a sphere "
           f"that reaches above it: {len(position)} of 4000 kept, where those leaving "
           "backwards (zero power) are left out")
    expect_close(position[:, 1], 2.0 - 1e-3, "height of photons started 1 mm below a light "
                 "at y = 2 m", atol=1e-12)
    origin = position + np.array([0.0, 1e-3, 0.0])
    density = step.mixture_density(origin, direction, targets, counts, 0)
    cos_light = np.maximum(-direction[:, 1], 0.0)
    expected = light.radiance * (cos_light * light.area / density)[:, None]
    expect_close(photons.power, expected, "power of photons aimed from a 1 m^2 light of "
                 "radiance 3, L_e cos(theta_y) A / (n p(w)) [W]", rtol=1e-9, atol=1e-12)
    expect(np.all(np.max(photons.power, axis=1) > 0), "aimed photons: some carry no power")


# 2D.4 caustic_radiance: the caustic map looked up with the cone filter

@grades("2D.4")
def check_caustic_radiance_is_the_cone_filtered_estimate(step):
    # Point by point: (rho_d / pi) times the irradiance estimate with Jensen's cone filter
    # (photonmap.gather, normal test as its default); zero without a map or with an empty one
    rng = np.random.default_rng(21)
    n = 3000
    position = rng.random((n, 3))
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    records = PhotonRecords(position, -normal, rng.random((n, 3)), normal,
                            np.ones(n, np.uint8), np.full(n, 1, np.uint8))
    caustic_map = PhotonMap.from_records(records)
    query = rng.random((50, 3))
    query_normal = normal[:50]
    rho = rng.random((50, 3))
    radiance = step.caustic_radiance(caustic_map, query, query_normal, rho, k=15,
                                     max_radius=0.2)
    irradiance, _ = gather.irradiance_estimate(caustic_map, query, query_normal, k=15,
                                               max_radius=0.2, filter="cone")
    expect_close(radiance, rho / np.pi * irradiance, "caustic radiance at 50 points, "
                 "against (rho / pi) E with the cone filter", rtol=1e-12, atol=1e-300)
    empty = PhotonMap.from_records(records.select(np.zeros(n, dtype=bool)))
    for name, photon_map in (("no caustic map (None)", None), ("an empty caustic map", empty)):
        radiance = step.caustic_radiance(photon_map, query, query_normal, rho, k=15,
                                         max_radius=0.2)
        expect_close(radiance, np.zeros((50, 3)), f"caustic radiance with {name}")


@grades("2D.4")
def check_a_glass_ball_focuses_between_1_39_and_1_5_radii(step):
    # The irradiance on the axis, estimated in a disc of radius 0.01 R (cone filter), on
    # screens 1.30 to 1.60 R from the centre: measured peak at 1.45 R (1.425 R with a
    # 0.02 R disc, 1.475 R with 0.005 R), with 20,000 photons 5,000+ of them in the disc
    # at the peak, so the noise (1-2%) is far below the 15% step to the neighbours.
    distances = np.array([1.30, 1.35, 1.40, 1.425, 1.45, 1.475, 1.50, 1.55, 1.60])
    on_axis = []
    for distance in distances:
        scene = ball_and_screen(distance)
        rng = np.random.default_rng(12)
        records = caustic_records(scene, parallel_photons_onto_the_ball(20_000, rng), rng)
        caustic_map = PhotonMap.from_records(records)
        radiance = step.caustic_radiance(
            caustic_map, np.array([[0.0, 0.0, -distance]]), np.array([[0.0, 0.0, 1.0]]),
            np.ones((1, 3)), k=len(caustic_map), max_radius=0.01)
        on_axis.append(np.pi * radiance[0, 0])          # E = pi L / rho, rho = 1
    on_axis = np.array(on_axis)
    focus = distances[np.argmax(on_axis)]
    table = ", ".join(f"{d} R: {e:.0f}" for d, e in zip(distances, on_axis))
    expect(1.39 <= focus <= 1.5, f"the glass ball's focus: brightest at {focus} R, where "
           f"1.39 R to 1.5 R was expected (irradiance on the axis, W/m^2: {table})")
    # a real focus: far brighter than the parallel light (1 W/m^2) and than both ends
    expect(on_axis.max() > 1000 and on_axis.max() > 2 * max(on_axis[0], on_axis[-1]),
           f"the glass ball's focus: {on_axis.max():.0f} W/m^2 at its brightest, where "
           f"over 1000 and twice either end was expected ({table})")


@grades("2D.4")
def check_a_mirror_ring_puts_the_cusp_half_a_radius_from_the_centre(step):
    # Light along +x, 18 degrees down: its projection on the floor reflects off the
    # vertical wall as in the plane, so the floor shows the plane's nephroid wherever the
    # reflected rays reach it (tan 18 = 0.32 lies between H / 2R and H / 2.5R: the rays
    # grazing the near rim reach the cusp). The caustic map's irradiance along the axis,
    # in discs of radius r = 0.01 R, peaks at 0.51 R (measured); the bound allows a disc
    # radius before the cusp and three beyond it, where both branches of the cusp still
    # lie inside the disc.
    radius = 1.0
    height = 0.7
    with tempfile.TemporaryDirectory() as folder:
        write_ring(Path(folder) / "ring.obj", radius, height)
        scene = scene_from_dict({
            "camera": {"position": [0, 5, 0.1], "look_at": [0, 0, 0], "fov": 30,
                       "width": 4, "height": 4},
            "materials": {"mirror": {"specular": 1.0}, "floor": {"diffuse": 0.5}},
            "shapes": [{"type": "mesh", "file": "ring.obj", "material": "mirror"},
                       {"type": "rectangle", "material": "floor", "scale": 3,
                        "rotate": {"axis": "x", "degrees": -90}}],
            "lights": [{"type": "point", "position": [0, 4, 0], "intensity": 1}],
        }, path=Path(folder) / "ring.toml")
    elevation = np.radians(18)
    rng = np.random.default_rng(5)
    n = 200_000
    start = np.stack([np.full(n, -2.0),
                      rng.uniform(height, height + 3 * np.tan(elevation), n),
                      rng.uniform(-1.05, 1.05, n)], axis=1)
    direction = np.tile([np.cos(elevation), -np.sin(elevation), 0.0], (n, 1))
    photons = Photons(start, direction, np.full((n, 3), 1.0 / n))
    caustic_map = PhotonMap.from_records(caustic_records(scene, photons, rng))
    x = np.arange(0.30, 0.70, 0.005) * radius
    query = np.stack([x, np.zeros_like(x), np.zeros_like(x)], axis=1)
    up = np.tile([0.0, 1.0, 0.0], (len(x), 1))
    r = 0.01 * radius
    # k above the most photons any disc holds, so that every disc has radius r
    k = 4000
    most = caustic_map.tree.query_ball_point(query, r, return_length=True).max()
    expect(most < k, f"the ring's caustic map: {most} photons in a disc, k = {k} too few")
    irradiance = step.caustic_radiance(caustic_map, query, up, np.ones((len(x), 3)),
                                       k=k, max_radius=r)[:, 0]
    cusp = x[np.argmax(irradiance)]
    expect(radius / 2 - r <= cusp <= radius / 2 + 3 * r, f"the mirror ring's cusp: "
           f"brightest at {cusp:.3f} R from the centre, where {radius / 2 - r:.2f} R to "
           f"{radius / 2 + 3 * r:.2f} R was expected")
    # a cusp, not a gentle swell: the axis at 0.35 R gets a small fraction of it
    low = irradiance[np.searchsorted(x, 0.35 * radius)]
    expect(low < 0.3 * irradiance.max(), f"the mirror ring's cusp: {low:.3g} at 0.35 R "
           f"against {irradiance.max():.3g} at the cusp, where under 0.3 of it was expected")

