"""Scenes, photons and closed forms that the checks of several steps share.

Fresnel's equations for unpolarised light at a dielectric (eta = n_1 / n_2, Snell's law
sin(theta_t) = eta sin(theta_i)):
r_s = (eta cos(theta_i) - cos(theta_t)) / (eta cos(theta_i) + cos(theta_t)),
r_p = (cos(theta_i) - eta cos(theta_t)) / (cos(theta_i) + eta cos(theta_t)),
F = (r_s^2 + r_p^2) / 2, and F = 1 beyond the critical angle.
"""

import numpy as np

from photonmap.emit import Photons, emit_photons
from photonmap.scene import scene_from_dict
from photonmap.support.trace import RayTracer

from .grading import expect, expect_shape

MIXED = {"diffuse": 0.3, "specular": 0.2, "transmission": 0.4, "ior": 1.5}



def closed_box(reflectance):
    return scene_from_dict({
        "camera": {"position": [0, 0, 0.5], "look_at": [0, 0, 0], "fov": 60,
                   "width": 8, "height": 8},
        "materials": {"wall": {"diffuse": reflectance}},
        "shapes": [{"type": "cube", "material": "wall"}],
        "lights": [{"type": "point", "position": [0.1, 0.2, -0.3], "intensity": [1, 1, 1]}],
    })



def floor_of(material):
    """A 200 m floor of ``material`` (a table of the scene format) under a point light."""
    return scene_from_dict({
        "camera": {"position": [0, 3, 0], "look_at": [0, 0, 0], "up": [0, 0, 1], "fov": 30,
                   "width": 4, "height": 4},
        "materials": {"floor": material},
        "shapes": [{"type": "rectangle", "material": "floor", "scale": 100,
                    "rotate": {"axis": "x", "degrees": -90}}],
        "lights": [{"type": "point", "position": [0, 1, 0], "intensity": 1}],
    })



def photons_down(n, seed=20):
    """``n`` photons from (0, 1, 0) down onto the floor, within 6 degrees of -y."""
    rng = np.random.default_rng(seed)
    direction = np.zeros((n, 3))
    direction[:, 1] = -1.0
    direction[:, 0] = rng.uniform(-0.1, 0.1, n)
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    position = np.broadcast_to([0.0, 1.0, 0.0], (n, 3)).copy()
    return Photons(position, direction, np.full((n, 3), 1.0 / n))



def smooth_low_poly_furnace(rho):
    """A point light at the centre of an icosphere of 80 faces with smooth normals:
    the shading normals are the sphere's (radial), up to 20 degrees off the facets'."""
    return scene_from_dict({
        "camera": {"position": [0, 0, 0], "look_at": [0, 0, -1], "fov": 60,
                   "width": 4, "height": 4},
        "materials": {"grey": {"diffuse": rho}},
        "shapes": [{"type": "sphere", "material": "grey", "radius": 1.0,
                    "subdivisions": 1}],
        "lights": [{"type": "point", "position": [0.05, -0.1, 0.15], "intensity": 1.0}],
    })



def fresnel(cos_i, eta):
    """Unpolarised Fresnel reflectance for rays at cos(theta_i) (a number or an array) on
    a side of index ratio eta = n_1 / n_2 (the module docstring's equations), and
    cos(theta_t) (0 beyond the critical angle, where F = 1)."""
    cos_i = np.asarray(cos_i, dtype=np.float64)
    sin_t2 = eta * eta * (1.0 - cos_i * cos_i)
    cos_t = np.sqrt(np.maximum(1.0 - sin_t2, 0.0))
    r_s = (eta * cos_i - cos_t) / (eta * cos_i + cos_t)
    r_p = (cos_i - eta * cos_t) / (cos_i + eta * cos_t)
    return np.where(sin_t2 >= 1.0, 1.0, (r_s * r_s + r_p * r_p) / 2.0), cos_t



def two_spheres_under_a_point_light():
    # The two spheres overlap as seen from the light, so a direction can lie in both
    # cones: the mixture density matters.
    return scene_from_dict({
        "camera": {"position": [0, 1, 3], "look_at": [0, 0, 0], "fov": 40, "width": 8,
                   "height": 8},
        "materials": {"floor": {"diffuse": 0.7}, "mirror": {"specular": 0.9},
                      "glass": {"transmission": 1.0, "ior": 1.5}},
        "shapes": [{"type": "rectangle", "material": "floor", "scale": 3,
                    "rotate": {"axis": "x", "degrees": -90}},
                   {"type": "sphere", "material": "mirror", "center": [-0.15, 0.4, 0],
                    "radius": 0.2, "subdivisions": 4},
                   {"type": "sphere", "material": "glass", "center": [0.2, 0.45, 0.05],
                    "radius": 0.2, "subdivisions": 4}],
        "lights": [{"type": "point", "position": [0, 1.3, 0], "intensity": 2.0}],
    })



def cap_intersection(a, b, gamma):
    """Solid angle of the intersection of two spherical caps of angular radii a and b
    whose centres are gamma apart, |a - b| < gamma < a + b (Tovchigrechko and Vakser,
    2001; checked against the ring integral int_0^a 2 phi_0(t) sin t dt to 1e-12 in
    tests/test_caustics.py)."""
    ca = np.cos(a)
    cb = np.cos(b)
    cg = np.cos(gamma)
    sa = np.sin(a)
    sb = np.sin(b)
    sg = np.sin(gamma)
    return 2 * (np.pi - np.arccos((cg - ca * cb) / (sa * sb))
                - ca * np.arccos((cb - cg * ca) / (sg * sa))
                - cb * np.arccos((ca - cg * cb) / (sg * sb)))



def point_light_at_the_origin(intensity=(1.0, 2.0, 3.0)):
    return scene_from_dict({
        "camera": {"position": [0, 0, -1], "look_at": [0, 0, 0], "fov": 40, "width": 4,
                   "height": 4},
        "materials": {"floor": {"diffuse": 0.5}},
        "shapes": [{"type": "rectangle", "material": "floor", "translate": [0, 0, 5]}],
        "lights": [{"type": "point", "position": [0, 0, 0], "intensity": list(intensity)}],
    }).point_lights[0]



def ball_and_screen(distance):
    return scene_from_dict({
        "camera": {"position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 30, "width": 4,
                   "height": 4},
        "materials": {"glass": {"transmission": 1.0, "ior": 1.5},
                      "screen": {"diffuse": 1.0}},
        "shapes": [{"type": "sphere", "radius": 1, "material": "glass", "subdivisions": 5},
                   {"type": "rectangle", "material": "screen", "translate": [0, 0, -distance],
                    "scale": 3}],
        "lights": [{"type": "point", "position": [0, 0, 4], "intensity": 1}],
    })



def parallel_photons_onto_the_ball(n, rng):
    """Photons along -z, uniform over the ball's disc, irradiance 1 W/m^2."""
    radius = np.sqrt(rng.random(n))
    angle = 2 * np.pi * rng.random(n)
    position = np.stack([radius * np.cos(angle), radius * np.sin(angle), np.full(n, 2.0)],
                        axis=1)
    direction = np.tile([0.0, 0.0, -1.0], (n, 1))
    return Photons(position, direction, np.full((n, 3), np.pi / n))



def write_ring(path, radius, height, segments=360):
    """An open cylinder of ``radius`` about the y axis, normals towards the axis."""
    angle = 2 * np.pi * np.arange(segments) / segments
    lines = []
    for y in (0.0, height):
        lines += [f"v {radius * np.cos(a):.9f} {y:.9f} {radius * np.sin(a):.9f}"
                  for a in angle]
    lines += [f"vn {-np.cos(a):.9f} 0 {-np.sin(a):.9f}" for a in angle]
    for i in range(segments):
        j = (i + 1) % segments
        lines.append(f"f {i + 1}//{i + 1} {j + 1}//{j + 1} {segments + j + 1}//{j + 1}")
        lines.append(f"f {i + 1}//{i + 1} {segments + j + 1}//{j + 1} "
                     f"{segments + i + 1}//{i + 1}")
    path.write_text("\n".join(lines) + "\n")



def shoot(step, scene, n, seed, max_bounces=1000):
    """``n`` photons from the scene's lights (the reference emit), traced by ``step``."""
    tracer = RayTracer(scene, workers=1)
    rng = np.random.default_rng(seed)
    photons = emit_photons(scene, n, rng=rng)
    return step.trace_photons(scene, tracer, photons, rng=rng, max_bounces=max_bounces)



def first_hits_on_a_mixed_floor(step, n, seed=21):
    """One bounce of ``n`` photons on a floor of p_d = 0.3, p_s = 0.2, p_t = 0.4."""
    scene = floor_of(MIXED)
    tracer = RayTracer(scene, workers=1)
    return step.trace_photons(scene, tracer, photons_down(n), rng=np.random.default_rng(seed),
                              max_bounces=1)



def glass_bounce(step, cos_i, from_inside, n, seed):
    """``n`` photons at cos(theta_i) on glass of index 1.5 whose outward normal is +z,
    arriving from outside (from above) or from inside (from below): (arriving, leaving)."""
    sin_i = np.sqrt(1.0 - cos_i * cos_i)
    arriving = np.tile([sin_i, 0.0, cos_i if from_inside else -cos_i], (n, 1))
    normal = np.tile([0.0, 0.0, 1.0], (n, 1))
    u = np.random.default_rng(seed).random(n)
    leaving = step.dielectric_bounce(arriving, normal, normal, np.full(n, 1.5), u)
    return arriving, np.asarray(leaving)



def survivors_of_a_mixed_floor(step, n, seed):
    """One bounce of ``n`` photons on the mixed floor, their outcomes given in turn
    (diffuse, specular, refracted, absorbed) and their paths in turn (DIRECT, CAUSTIC,
    INDIRECT): (the photons, their hits, the probabilities, the outcomes, the survivors,
    the tracer)."""
    scene = floor_of(MIXED)
    tracer = RayTracer(scene, workers=1)
    photons = photons_down(n)
    rows = np.arange(n)
    path = np.array([step.DIRECT, step.CAUSTIC, step.INDIRECT], np.uint8)[(rows // 4) % 3]
    flight = step.Flight(photons.position, photons.direction, photons.power, path, rows)
    hits = tracer.intersect(flight.origin, flight.direction)
    material = np.where(hits.hit, hits.material, 0)
    facing = hits.facing(flight.direction)
    probabilities = step.roulette_probabilities(
        flight.power, scene.diffuse[material], scene.specular[material],
        scene.transmission[material])
    outcome = (rows % 4).astype(np.uint8)
    survivors = step.scatter_survivors(scene, tracer, hits, facing, material, flight, outcome,
                                       probabilities, rng=np.random.default_rng(seed))
    return flight, hits, probabilities, outcome, survivors, tracer


# Steps 2A and 2B: directions, and scenes with lamps, mirrors and glass

def incoming(theta_degrees):
    """Unit directions arriving at the plane z = 0 from above at angles theta to -z."""
    theta = np.radians(np.atleast_1d(np.asarray(theta_degrees, dtype=np.float64)))
    return np.stack([np.sin(theta), np.zeros_like(theta), -np.cos(theta)], axis=1)


def random_incidence(n, seed):
    """``n`` unit directions and unit normals in random orientations, with d . n < 0."""
    rng = np.random.default_rng(seed)
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    direction = rng.normal(size=(n, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    direction *= np.where(np.einsum("ij,ij->i", direction, normal) > 0.0, -1.0, 1.0)[:, None]
    return direction, normal


def lamp_in_a_glass_block(ior):
    """A glass cube (half size 1, index ``ior``) with an emitter (L_e = 2, half size 0.5)
    in its middle, facing +z, towards a camera outside."""
    return scene_from_dict({
        "camera": {"position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 2, "width": 4,
                   "height": 4},
        "materials": {"lamp": {"emission": 2.0},
                      "glass": {"transmission": 1.0, "ior": float(ior)}},
        "shapes": [{"type": "rectangle", "material": "lamp", "scale": 0.5},
                   {"type": "cube", "material": "glass"}]})


def lamp_and_wall():
    """A lamp (L_e = (1, 2, 3), emitting towards +z, half size 0.5) at z = 0 and a grey
    wall at z = -1."""
    return scene_from_dict({
        "camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 30, "width": 4,
                   "height": 4},
        "materials": {"lamp": {"emission": [1.0, 2.0, 3.0]}, "wall": {"diffuse": 0.5}},
        "shapes": [{"type": "rectangle", "material": "lamp", "scale": 0.5},
                   {"type": "rectangle", "material": "wall", "translate": [0, 0, -1],
                    "scale": 3}]})


def shiny_balls():
    """Four balls of radius 0.4 before a diffuse wall at z = -2: a mirror at (-0.5, 0, 0),
    glass (n = 1.5) at (0.5, 0, 0), half mirror half glass (n = 1.0001) at (0, 1.2, 0) and
    dense glass (n = 4) at (0, -1.2, 0)."""
    def ball(material, center):
        return {"type": "sphere", "material": material, "center": center, "radius": 0.4,
                "subdivisions": 3}
    return scene_from_dict({
        "camera": {"position": [0, 0, 4], "look_at": [0, 0, 0], "fov": 40, "width": 8,
                   "height": 8},
        "materials": {"mirror": {"specular": 1.0}, "glass": {"transmission": 1.0, "ior": 1.5},
                      "half": {"specular": 0.5, "transmission": 0.5, "ior": 1.0001},
                      "dense": {"transmission": 1.0, "ior": 4.0}, "wall": {"diffuse": 0.5}},
        "shapes": [ball("mirror", [-0.5, 0, 0]), ball("glass", [0.5, 0, 0]),
                   ball("half", [0, 1.2, 0]), ball("dense", [0, -1.2, 0]),
                   {"type": "rectangle", "material": "wall", "translate": [0, 0, -2],
                    "scale": 4}],
        "lights": [{"type": "point", "position": [0, 0, 3], "intensity": 1.0}]})


# Step 2B: what a specular step returns, its shapes checked

def refracted(step, direction, normal, eta):
    result = step.refract(direction, normal, np.asarray(eta, dtype=np.float64))
    expect(isinstance(result, tuple) and len(result) == 2,
           "refract returns (refracted, total_internal)")
    expect_shape(result[0], (len(direction), 3), "refracted directions")
    expect_shape(result[1], (len(direction),), "total internal reflection flags")
    return np.asarray(result[0], dtype=np.float64), np.asarray(result[1], dtype=bool)


def reflectance(step, cos_incident, eta):
    cos_incident = np.asarray(cos_incident, dtype=np.float64)
    value = step.fresnel_dielectric(cos_incident, np.asarray(eta, dtype=np.float64))
    expect_shape(value, cos_incident.shape, "Fresnel reflectances")
    return np.asarray(value, dtype=np.float64)


def choice(step, w_r, w_t, eta, u):
    result = step.choose_branch(w_r, w_t, eta, u)
    expect(isinstance(result, tuple) and len(result) == 2, "choose_branch returns "
           "(reflected, probability)")
    expect_shape(result[0], (len(u),), "the reflected flags")
    expect_shape(result[1], (len(u),), "the probabilities")
    return np.asarray(result[0], dtype=bool), np.asarray(result[1], dtype=np.float64)


def branches_of(step, direction, normal, specular, transmission, ior, geometric=None):
    n = len(direction)
    result = step.specular_branches(direction, normal, normal if geometric is None
                                    else geometric, specular, transmission, ior)
    expect(isinstance(result, tuple) and len(result) == 5, "specular_branches returns "
           "(reflected, reflected_weight, refracted, refracted_weight, eta)")
    for value, shape, what in zip(result, [(n, 3)] * 4 + [(n,)], ("reflected",
                                  "reflected_weight", "refracted", "refracted_weight", "eta")):
        expect_shape(value, shape, what)
    return tuple(np.asarray(value, dtype=np.float64) for value in result)


def rays_on(tracer, start, n, spread, seed):
    """``n`` rays per start point (x, y, z) of ``start``, along -z, within ``spread`` of it."""
    origin = np.repeat(np.asarray(start, dtype=np.float64), n, axis=0)
    origin[:, 0:2] += np.random.default_rng(seed).uniform(-spread, spread, (len(origin), 2))
    direction = np.tile([0.0, 0.0, -1.0], (len(origin), 1))
    return direction, tracer.intersect(origin, direction)


def branches_at(step, scene, hits, direction):
    material = hits.material
    return branches_of(step, direction, hits.shading_normal, scene.specular[material],
                       scene.transmission[material], scene.ior[material], hits.geometric_normal)


def split(step, scene, tracer, hits, direction, weight, seed):
    result = step.split_rays(scene, tracer, hits, direction, weight,
                             rng=np.random.default_rng(seed))
    expect(isinstance(result, tuple) and len(result) == 4, "split_rays returns (origin, "
           "direction, weight, parent)")
    for value, what in zip(result, ("origin", "direction", "weight")):
        expect_shape(value, (len(result[3]), 3), f"the new rays' {what}")
    return tuple(np.asarray(value) for value in result)


def one_branch(step, scene, hits, direction, weight, seed):
    result = step.choose_one_branch(scene, hits, direction, weight,
                                    rng=np.random.default_rng(seed))
    expect(isinstance(result, tuple) and len(result) == 4, "choose_one_branch returns "
           "(shiny, hits, new_direction, new_weight)")
    shiny = np.asarray(result[0])
    expect_shape(result[2], (len(shiny), 3), "the new directions")
    expect_shape(result[3], (len(shiny), 3), "the new weights")
    return shiny, np.asarray(result[2]), np.asarray(result[3])
