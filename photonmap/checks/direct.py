"""The checks of lesson 6's exercise, direct light by shadow rays (beyond the slides):
the irradiance one sampled light point sends, by the solid-angle conversion
dw = cos(theta_y) dA / |x - y|^2, and the shadow rays' sum.

- A point light of intensity I at distance d: E = I cos(theta_x) / d^2, exactly.
- A square area light of side a and radiance L_e, facing a point a height h below its
  centre: E = pi L_e F, F the form factor from the point to the square, four times that
  to a rectangle a/2 x a/2 seen from below its corner (X = Y = a / (2h)):
  F_corner = (X / sqrt(1 + X^2) atan(Y / sqrt(1 + X^2))
              + Y / sqrt(1 + Y^2) atan(X / sqrt(1 + Y^2))) / (2 pi).
- pbrt's closed sphere: radius 1, reflectance 0.5, a point light of intensity pi at the
  centre: the direct light is rho I / (pi R^2) = 0.5 everywhere inside.
"""

import numpy as np

from photonmap.emit import sample_points_on_light
from photonmap.scene import scene_from_dict
from photonmap.support.trace import RayTracer

from .grading import expect_close, expect_shape, expect_within_sigma, grades


def square_light_corner_form_factor(x, y):
    """The form factor from a point to an x by y rectangle above its corner (in heights)."""
    return (x / np.sqrt(1 + x * x) * np.arctan(y / np.sqrt(1 + x * x))
            + y / np.sqrt(1 + y * y) * np.arctan(x / np.sqrt(1 + y * y))) / (2 * np.pi)


def irradiance_of_a_light_sample(step, light, position, normal, geometric, seed):
    """The student's light_sample_irradiance at ``position``, for points drawn on ``light``
    by the reference's sampler: (the sampled points (n, 3), the irradiance (n, 3))."""
    rng = np.random.default_rng(seed)
    target, light_normal, pdf_area = sample_points_on_light(light, len(position), rng=rng)
    irradiance = step.light_sample_irradiance(light, target, light_normal, pdf_area,
                                              position, normal, geometric)
    return target, irradiance


def points_on_the_floor(n, spread, seed):
    rng = np.random.default_rng(seed)
    position = np.zeros((n, 3))
    position[:, :2] = rng.uniform(-spread, spread, (n, 2))
    up = np.tile([0.0, 0.0, 1.0], (n, 1))
    return position, up


# L6.1 light_sample_irradiance: one point on the light, and what it sends to x

@grades("L6.1")
def check_a_point_light_gives_i_cos_over_d_squared(step):
    scene = scene_from_dict({
        "camera": {"position": [0, -3, 2], "look_at": [0, 0, 0], "fov": 40, "width": 4,
                   "height": 4},
        "materials": {"floor": {"diffuse": 0.5}},
        "shapes": [{"type": "rectangle", "material": "floor", "scale": 4}],
        "lights": [{"type": "point", "position": [0.0, 0.0, 2.0], "intensity": [1, 2, 3]}],
    })
    light = scene.point_lights[0]
    position, up = points_on_the_floor(50, 1.5, seed=1)
    target, irradiance = irradiance_of_a_light_sample(step, light, position, up, up, seed=2)
    expect_shape(irradiance, (50, 3), "irradiance at 50 points")
    distance2 = np.sum((light.position - position) ** 2, axis=1)
    cos_x = 2.0 / np.sqrt(distance2)
    expect_close(irradiance, light.intensity * (cos_x / distance2)[:, None],
                 "irradiance from a point light of (1, 2, 3) W/sr 2 m above the floor, "
                 "I cos(theta) / d^2 [W/m^2]", rtol=1e-12)


@grades("L6.1")
def check_a_light_below_the_surface_sends_nothing(step):
    # The light 2 m above: points facing down get nothing; nor do points whose shading
    # normal faces the light while their facet does not (n_g . w < 0 < n_s . w), nor
    # points whose facet faces it while their shading normal does not
    scene = scene_from_dict({
        "camera": {"position": [0, -3, 2], "look_at": [0, 0, 0], "fov": 40, "width": 4,
                   "height": 4},
        "materials": {"floor": {"diffuse": 0.5}},
        "shapes": [{"type": "rectangle", "material": "floor", "scale": 4}],
        "lights": [{"type": "point", "position": [0.0, 0.0, 2.0], "intensity": [1, 1, 1]}],
    })
    light = scene.point_lights[0]
    position = np.array([[0.5, 0.0, 0.0]] * 3)
    down = np.tile([0.0, 0.0, -1.0], (3, 1))
    shading = np.array([[0.0, 0.0, -1.0], [0.0, 0.0, 1.0], [1.0, 0.0, -0.05]])
    shading /= np.linalg.norm(shading, axis=1, keepdims=True)
    geometric = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, -0.2], [0.0, 0.0, 1.0]])
    geometric /= np.linalg.norm(geometric, axis=1, keepdims=True)
    for name, normal, facet in [("facing away", down, down),
                                ("facet facing away, shading normal towards", shading[1:2],
                                 geometric[1:2]),
                                ("shading normal facing away, facet towards", shading[2:3],
                                 geometric[2:3])]:
        _, irradiance = irradiance_of_a_light_sample(step, light, position[:len(normal)],
                                                     normal, facet, seed=3)
        expect_close(irradiance, 0.0, f"irradiance at a point {name} from the light")


@grades("L6.1")
def check_a_square_light_gives_its_form_factor(step):
    # A 1 x 1 m light of radiance 2 facing down 0.5 m above a point below its centre:
    # E = pi L_e 4 F_corner(1, 1) = 3.4817 W/m^2; the mean of 200,000 one-sample
    # estimates within 4 standard errors
    scene = scene_from_dict({
        "camera": {"position": [0, -3, 2], "look_at": [0, 0, 0], "fov": 40, "width": 4,
                   "height": 4},
        "materials": {"floor": {"diffuse": 0.5},
                      "lamp": {"diffuse": 0.0, "emission": [2.0, 2.0, 2.0]}},
        "shapes": [{"type": "rectangle", "material": "floor", "scale": 4},
                   {"type": "rectangle", "material": "lamp", "translate": [0, 0, 0.5],
                    "rotate": {"axis": "x", "degrees": 180}, "scale": 0.5}],
    })
    light = scene.area_lights[0]
    expect_close(light.normal, [0.0, 0.0, -1.0], "the light faces down (the check's "
                 "scene)", atol=1e-12)
    n = 200_000
    position = np.zeros((n, 3))
    up = np.tile([0.0, 0.0, 1.0], (n, 1))
    _, irradiance = irradiance_of_a_light_sample(step, light, position, up, up, seed=4)
    expected = np.pi * 2.0 * 4 * square_light_corner_form_factor(1.0, 1.0)
    sigma = np.asarray(irradiance).std(axis=0, ddof=1) / np.sqrt(n)
    expect_within_sigma(np.asarray(irradiance).mean(axis=0), expected, sigma,
                        "mean irradiance below a 1 x 1 m light of radiance 2, 0.5 m up, "
                        "pi L_e F [W/m^2]")


# L6.2 direct_light: shadow rays, and the sum over the lights

def closed_sphere():
    return scene_from_dict({
        "camera": {"position": [0, 0, 0], "look_at": [0, 0, -1], "fov": 90,
                   "width": 16, "height": 16},
        "materials": {"grey": {"diffuse": 0.5}},
        "shapes": [{"type": "sphere", "radius": 1, "material": "grey", "subdivisions": 5}],
        "lights": [{"type": "point", "position": [0, 0, 0], "intensity": float(np.pi)}],
    })


@grades("L6.2")
def check_the_closed_sphere_reflects_one_half(step):
    # Points inside the sphere, seen from its centre: L = rho I / (pi R^2) = 0.5, exactly
    # but for the tessellation (faces at most 0.2% inside the unit sphere); bound 5e-3
    scene = closed_sphere()
    tracer = RayTracer(scene, workers=1)
    rng = np.random.default_rng(5)
    direction = rng.normal(size=(500, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    hits = tracer.intersect(np.zeros((500, 3)), direction)
    shading, geometric = hits.facing(direction)
    radiance = step.direct_light(scene, tracer, hits.position, shading, geometric,
                                 np.full((500, 3), 0.5), rng=rng)
    expect_close(radiance, 0.5, "direct light inside the closed sphere, rho I / (pi R^2) "
                 "[W/(m^2 sr)]", rtol=5e-3)


@grades("L6.2")
def check_a_blocker_casts_a_shadow_and_the_lights_add_up(step):
    # Two point lights 2 m above the floor, a 0.4 m square blocker 1 m up over the
    # origin: under it, the light straight above is hidden and the other is not
    scene = scene_from_dict({
        "camera": {"position": [0, -3, 2], "look_at": [0, 0, 0], "fov": 40, "width": 4,
                   "height": 4},
        "materials": {"floor": {"diffuse": 0.5}},
        "shapes": [{"type": "rectangle", "material": "floor", "scale": 4},
                   {"type": "rectangle", "material": "floor", "translate": [0, 0, 1],
                    "scale": 0.2}],
        "lights": [{"type": "point", "position": [0.0, 0.0, 2.0], "intensity": [1, 1, 1]},
                   {"type": "point", "position": [2.0, 0.0, 2.0], "intensity": [0, 2, 0]}],
    })
    tracer = RayTracer(scene, workers=1)
    position = np.array([[0.0, 0.0, 0.0], [0.05, 0.05, 0.0], [1.5, 1.0, 0.0]])
    up = np.tile([0.0, 0.0, 1.0], (3, 1))
    rho = np.array([[0.5, 0.5, 0.5], [0.2, 0.4, 0.6], [1.0, 1.0, 1.0]])
    radiance = step.direct_light(scene, tracer, position, up, up, rho,
                                 rng=np.random.default_rng(6))
    expected = np.zeros((3, 3))
    for light, hidden in zip(scene.point_lights, ([True, True, False], [False] * 3)):
        to_light = light.position - position
        distance2 = np.sum(to_light**2, axis=1)
        cos_x = to_light[:, 2] / np.sqrt(distance2)
        expected += np.where(np.array(hidden)[:, None], 0.0,
                             rho / np.pi * light.intensity * (cos_x / distance2)[:, None])
    expect_close(radiance, expected, "direct light of two point lights under a blocker, "
                 "(rho / pi) sum_l I_l cos(theta) / d^2 where the light is seen "
                 "[W/(m^2 sr)]", rtol=1e-9)
