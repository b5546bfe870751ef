"""The checks of step 1A, emit: the photon budget follows the lights' power, points and
directions follow the lights' shapes (chi-square tests at significance 1e-4), and the
emitted power adds up exactly to the lights' power."""

import numpy as np

from photonmap.scene import AreaLight, scene_from_dict
from photonmap.support.trace import ray_epsilon

from .grading import (expect, expect_chi_square, expect_close, expect_equal, expect_shape,
                      expect_within_sigma, grades)

# np.allclose's tolerances, where a bound is ported from a test that used them
ALLCLOSE_RTOL = 1e-5
ALLCLOSE_ATOL = 1e-8


def two_light_scene(area_radiance=2.0, point_intensity=0.5):
    """A floor, a 1 x 0.5 m area light facing down at y = 1 and a point light."""
    return scene_from_dict({
        "camera": {"position": [0, 0.5, 3], "look_at": [0, 0.5, 0], "fov": 40,
                   "width": 8, "height": 8},
        "materials": {"white": {"diffuse": 0.5},
                      "lamp": {"diffuse": 0.0, "emission": [area_radiance] * 3}},
        "shapes": [
            {"type": "rectangle", "material": "white", "scale": 3,
             "rotate": {"axis": "x", "degrees": -90}},
            {"name": "lamp", "type": "rectangle", "material": "lamp",
             "translate": [0.2, 1, 0], "rotate": {"axis": "x", "degrees": 90},
             "scale": [0.5, 0.25, 1]},
        ],
        "lights": [{"type": "point", "position": [0, 0.5, 0],
                    "intensity": [point_intensity] * 3}],
    })


def point_lights(powers):
    """Point lights of the given RGB powers [W], as the scene reader makes them."""
    scene = scene_from_dict({
        "camera": {"position": [0, 0.5, 3], "look_at": [0, 0.5, 0], "fov": 40,
                   "width": 8, "height": 8},
        "materials": {"white": {"diffuse": 0.5}},
        "shapes": [{"type": "rectangle", "material": "white", "scale": 3,
                    "rotate": {"axis": "x", "degrees": -90}}],
        "lights": [{"type": "point", "position": [x, 0.5, 0],
                    "intensity": list(np.asarray(p, dtype=float) / (4 * np.pi))}
                   for x, p in zip(np.linspace(-0.5, 0.5, len(powers)), powers)],
    })
    return scene.lights


def two_triangle_light():
    """An area light of two triangles, of areas 0.5 and 1.5 m^2, facing +z and +x."""
    first = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])        # z = 0
    second = np.array([[2.0, 0.0, 0.0], [2.0, 1.5, 0.0], [2.0, 0.0, 2.0]])       # x = 2
    area = np.array([0.5, 1.5])
    radiance = np.full(3, 1.0)
    return AreaLight(name="two triangles", triangles=np.stack([first, second]),
                     normal=np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]), triangle_area=area,
                     area=2.0, radiance=radiance, power=np.pi * 2.0 * radiance)


# 1A.1 photon_counts: the budget

@grades("1A.1")
def check_photon_budget_is_split_by_power(step):
    # Area light pi * 0.5 * 2 = pi W, point light 4 pi * 0.25 = pi W: an even split;
    # with the point light four times brighter, 4:1.
    for intensity, share in [(0.25, 0.5), (1.0, 0.2)]:
        scene = two_light_scene(area_radiance=2.0, point_intensity=intensity)
        counts = step.photon_counts(scene.lights, 100_000)
        expect_equal(np.sum(counts), 100_000, "photons of both lights together")
        expect_close(counts[0] / 100_000, share, f"the area light's share of the photons "
                     f"(pi W of {np.pi + 4 * np.pi * intensity:.4g} W)", atol=1e-5)


@grades("1A.1")
def check_a_light_of_zero_power_emits_nothing(step):
    scene = two_light_scene(point_intensity=0.0)
    counts = step.photon_counts(scene.lights, 1000)
    expect_equal(list(counts), [1000, 0], "photons of a 3.14 W area light and a 0 W point "
                 "light")


@grades("1A.1")
def check_counts_add_up_exactly_and_follow_the_mean_of_rgb_power(step):
    # Three lights of equal mean power, one of them pure red: 7 photons split 3, 2, 2 in
    # some order (a light's colour is in its photons' power, not in their number).
    lights = point_lights([[3.0, 0.0, 0.0], [1.0, 1.0, 1.0], [0.5, 1.5, 1.0]])
    for count in (7, 1000, 99_999):
        counts = np.asarray(step.photon_counts(lights, count))
        expect_shape(counts, (3,), "photon_counts of three lights")
        expect(counts.dtype.kind in "iu", f"photon_counts: {counts.dtype} counts, where "
               "whole numbers were expected")
        expect_equal(int(counts.sum()), count, f"{count} photons split over three lights "
                     "of equal mean power, added up again")
        expect(counts.max() - counts.min() <= 1, f"{count} photons over three lights of "
               f"equal mean power (one pure red): {counts.tolist()}, where each should get "
               f"{count // 3} or {count // 3 + 1}")


# 1A.2 sample_points_on_light: uniform by area

@grades("1A.2")
def check_points_fill_the_area_light_uniformly(step):
    light = two_light_scene().area_lights[0]
    position, _, _ = step.sample_points_on_light(light, 100_000, rng=np.random.default_rng(2))
    expect_shape(position, (100_000, 3), "points on the light")
    x, y, z = np.asarray(position).T
    expect_close(y, 1.0, "height of points on the light at y = 1 m",
                 rtol=ALLCLOSE_RTOL, atol=1e-9)
    inside = (x >= -0.3 - 1e-9) & (x <= 0.7 + 1e-9) & (np.abs(z) <= 0.25 + 1e-9)
    expect(inside.all(), f"points on the 1 x 0.5 m light: {np.sum(~inside)} of 100000 lie "
           "outside it")
    cells = (np.minimum(((x + 0.3) * 8).astype(int), 7) * 4
             + np.minimum(((z + 0.25) * 8).astype(int), 3))
    expect_chi_square(np.bincount(cells, minlength=32), None,
                      "points on the light, counted in 8 x 4 cells of equal area")


@grades("1A.2")
def check_points_have_density_one_over_area_and_the_lights_normal(step):
    light = two_light_scene().area_lights[0]
    _, normal, pdf = step.sample_points_on_light(light, 1000, rng=np.random.default_rng(5))
    expect_close(pdf, 1.0 / light.area, "density of points on a 0.5 m^2 light [1/m^2]",
                 rtol=ALLCLOSE_RTOL, atol=ALLCLOSE_ATOL)
    expect_close(normal, [0.0, -1.0, 0.0], "normal of a light facing down",
                 rtol=ALLCLOSE_RTOL, atol=ALLCLOSE_ATOL)


@grades("1A.2")
def check_triangles_are_chosen_by_area(step):
    # Triangles of 0.5 and 1.5 m^2: a quarter of the points on the first (binomial, 4
    # standard errors), each with its own triangle's normal, density 1/A = 1/2 everywhere.
    light = two_triangle_light()
    n = 40_000
    position, normal, pdf = step.sample_points_on_light(light, n, rng=np.random.default_rng(6))
    on_first = np.abs(np.asarray(position)[:, 2]) < 1e-9
    on_second = np.abs(np.asarray(position)[:, 0] - 2.0) < 1e-9
    expect((on_first | on_second).all(), "points on a light of two triangles: "
           f"{np.sum(~(on_first | on_second))} of {n} lie on neither")
    expect_within_sigma(on_first.mean(), 0.25, np.sqrt(0.25 * 0.75 / n),
                        "share of points on the triangle of 0.5 of the light's 2 m^2")
    expect_close(np.asarray(normal)[on_first], [0.0, 0.0, 1.0],
                 "normal of points on the triangle facing +z", atol=1e-12)
    expect_close(np.asarray(normal)[on_second], [1.0, 0.0, 0.0],
                 "normal of points on the triangle facing +x", atol=1e-12)
    expect_close(pdf, 0.5, "density of points on a light of 2 m^2 [1/m^2]", rtol=1e-12)


@grades("1A.2")
def check_a_point_light_is_one_point(step):
    light = two_light_scene().point_lights[0]
    position, normal, pdf = step.sample_points_on_light(light, 50,
                                                        rng=np.random.default_rng(7))
    expect_close(position, light.position,
                 "points sampled on a point light", atol=0.0)
    expect_close(normal, np.zeros((50, 3)), "normal of a point light (none: zero)")
    expect_close(pdf, np.ones(50), "density of a point light's one point (a delta: 1)")


# 1A.3 emit_from_light: directions by the light's shape, and each photon's flux

@grades("1A.3")
def check_area_light_photons_start_on_the_light_and_fill_it_uniformly(step):
    light = two_light_scene().area_lights[0]
    n = 100_000
    photons = step.emit_from_light(light, n, light.power / n, rng=np.random.default_rng(2))
    expect_shape(photons.position, (n, 3), f"positions of {n} photons")
    x, y, z = np.asarray(photons.position).T
    expect_close(y, 1.0, "height of photons leaving the light at y = 1 m (offset 0)",
                 rtol=ALLCLOSE_RTOL, atol=1e-9)
    inside = (x >= -0.3 - 1e-9) & (x <= 0.7 + 1e-9) & (np.abs(z) <= 0.25 + 1e-9)
    expect(inside.all(), f"photons leaving the 1 x 0.5 m light: {np.sum(~inside)} of {n} "
           "start outside it")
    cells = (np.minimum(((x + 0.3) * 8).astype(int), 7) * 4
             + np.minimum(((z + 0.25) * 8).astype(int), 3))
    expect_chi_square(np.bincount(cells, minlength=32), None,
                      "photons' starting points, counted in 8 x 4 cells of equal area")


@grades("1A.3")
def check_area_light_directions_follow_the_cosine_law(step):
    # The light faces -y: cos(theta) = -direction_y, and cos^2 is uniform under cos/pi.
    light = two_light_scene().area_lights[0]
    n = 100_000
    photons = step.emit_from_light(light, n, light.power / n, rng=np.random.default_rng(3))
    cos_theta = -np.asarray(photons.direction)[:, 1]
    expect(np.all(cos_theta >= 0), f"directions from a light facing down: "
           f"{np.sum(cos_theta < 0)} of {n} photons leave upwards, through the light")
    expect_close(np.linalg.norm(photons.direction, axis=1), 1.0, "length of the directions",
                 atol=1e-9)
    cells = np.minimum((cos_theta**2 * 20).astype(int), 19)
    expect_chi_square(np.bincount(cells, minlength=20), None,
                      "cos^2(theta) of the directions (uniform under the cosine law), in 20 "
                      "bins")


@grades("1A.3")
def check_point_light_directions_are_uniform_on_the_sphere(step):
    light = two_light_scene().point_lights[0]
    n = 100_000
    photons = step.emit_from_light(light, n, light.power / n, rng=np.random.default_rng(4))
    expect_close(photons.position, light.position,
                 "photons' starting points at a point light",
                 rtol=ALLCLOSE_RTOL, atol=ALLCLOSE_ATOL)
    direction = np.asarray(photons.direction)
    z = direction[:, 2]
    phi = np.mod(np.arctan2(direction[:, 1], direction[:, 0]), 2 * np.pi)
    cells = (np.minimum(((z + 1) / 2 * 10).astype(int), 9) * 8
             + np.minimum((phi / (2 * np.pi) * 8).astype(int), 7))
    expect_chi_square(np.bincount(cells, minlength=80), None,
                      "directions from a point light, in 10 x 8 cells of equal solid angle")


@grades("1A.3")
def check_each_photon_carries_the_flux_given_and_leaves_off_the_light(step):
    # 300 photons of (0.1, 0.2, 0.3) W from the light facing -y, started 1 mm off it
    light = two_light_scene().area_lights[0]
    photon_power = np.array([0.1, 0.2, 0.3])
    photons = step.emit_from_light(light, 300, photon_power, rng=np.random.default_rng(8),
                                   offset=1e-3)
    expect_close(photons.power, photon_power,
                 "flux of each photon [W]", rtol=1e-15)
    expect_close(np.asarray(photons.position)[:, 1], 1.0 - 1e-3,
                 "height of photons started 1 mm off the light at y = 1 m, facing down",
                 atol=1e-12)


# 1A.4 emit_photons: every light's photons, each carrying Phi_l / n_l

@grades("1A.4")
def check_emitted_power_adds_up_to_the_lights_power(step):
    scene = two_light_scene()
    photons = step.emit_photons(scene, 10_001, rng=np.random.default_rng(1))
    expect_equal(len(photons.position), 10_001, "photons emitted when 10001 are asked for")
    expected = sum(light.power for light in scene.lights)
    expect_close(np.asarray(photons.power).sum(axis=0), expected,
                 "emitted power of all the photons [W], against the lights' power",
                 rtol=1e-12, atol=ALLCLOSE_ATOL)


@grades("1A.4")
def check_any_stretch_of_the_pass_carries_the_whole_pass_flux(step):
    # The pass of 10,001 photons, emitted in three stretches: light by light, each photon
    # carries its light's Phi_l / n_l of the whole pass, whichever stretch it is in, and
    # an area light's photons start a ray epsilon off it (the light faces -y at y = 1).
    scene = two_light_scene(point_intensity=0.25)
    counts = step.photon_counts(scene.lights, 10_001)       # pi W each: 5001 and 5000
    rng = np.random.default_rng(9)
    parts = [step.emit_photons(scene, 10_001, rng=rng, part=part)
             for part in (slice(0, 3000), slice(3000, 7001), slice(7001, 10_001))]
    expect_equal([len(part.position) for part in parts], [3000, 4001, 3000],
                 "photons in the stretches 0:3000, 3000:7001 and 7001:10001")
    power = np.concatenate([part.power for part in parts])
    position = np.concatenate([part.position for part in parts])
    area, point = scene.lights
    expect_close(power[:counts[0]], area.power / counts[0],
                 f"flux of the area light's photons, Phi_l / n_l with n_l = {counts[0]} [W]",
                 rtol=1e-12)
    expect_close(power[counts[0]:], point.power / counts[1],
                 f"flux of the point light's photons, Phi_l / n_l with n_l = {counts[1]} [W]",
                 rtol=1e-12)
    expect_close(position[:counts[0], 1], 1.0 - ray_epsilon(scene),
                 "height of the area light's photons, a ray epsilon below it", atol=1e-12)
