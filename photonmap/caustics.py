"""2D, caustics: a photon map of their own, for light focused by mirrors and glass.

The lecture, step 2D: *"Caustics can be calculated directly here from the photon map. For
speed, the caustic map is usually distinct from the radiance map."* A caustic is what the
slides' first page calls *"artifacts where the envelope of a collection of rays falling
on the surface is bright enough to be visible."* At a diffuse point P the caustic map's
photons give

    L_caustic(P) ~ (rho_d / pi) * sum_p w_p dPhi_p / ((1 - 2 / (3 k_c)) pi r^2)

with Jensen's cone filter w_p = 1 - d_p / (k_c r) (:func:`caustic_radiance`).

Why a map of its own: a caustic is light concentrated into a small, bright, sharply bounded
patch. The global map spreads its photons over the whole scene and its estimate blurs a
caustic over a radius of many centimetres; the caustic map puts many photons exactly
where the caustics are, and a small k (with the cone filter, Jensen eq. 7.6) keeps their
edges sharp.

Emission towards the specular objects
-------------------------------------
Jensen aims caustic photons with projection maps. This code aims them at each specular
shape's bounding sphere (centre c_j, radius R_j): seen from a point y of a light, the
sphere fills the cone of half-angle theta_j with ``sin(theta_j) = R_j / |c_j - y|``,
solid angle ``Omega_j = 2 pi (1 - cos(theta_j))`` (the whole sphere of directions, 4 pi,
if y is inside it). Of a light's ``n`` caustic photons, ``n_j`` go uniformly into cone j.
A direction w inside several cones could have come from each of them, so its density is
the mixture

    p(w | y) = sum_j (n_j / n) 1[w in cone_j(y)] / Omega_j(y)

and the photon's power is the light's flux in that direction divided by ``n p(w | y)``:

    point light (intensity I):           Phi_p = I / sum_j n_j 1[w in cone_j] / Omega_j
    area light (radiance L_e, area A):   Phi_p = L_e cos(theta_y) A
                                                 / sum_j n_j 1[w in cone_j(y)] / Omega_j(y)

(y uniform on the light, p_A = 1/A). Every direction that reaches a specular surface lies
in that surface's cone, so the map's expected power is exactly that of uniform emission:
aiming only stops photons from being wasted, it does not change the estimate.

The photons are then scattered by the photon pass itself (:func:`scatter.trace_photons`,
the same call as the global map's, run over seeded chunks by
:func:`passes.caustic_pass`), and only their L S+ D records (path ``CAUSTIC``: one or
more specular bounces, then a diffuse surface) go into the caustic map. A photon that
bounces diffusely is traced on like any other, though nothing it stores afterwards is
kept: the caustic pass traces more rays than it would need, so that there is one trace,
without a caustic mode.

Beyond the lecture: the slides keep the caustic map apart "for speed"; here it is also
kept apart for sharpness, looked up with a small k, and it holds only L S+ D photons,
aimed at the specular objects (Jensen aims his with projection maps; the slides aim none),
with their power divided by the density of their aim. The global map keeps its own
L S+ D photons (path CAUSTIC); when the caustic map is built the renderer leaves those
out of its direct look-up of the global map, so that caustics are counted once.
"""

from dataclasses import dataclass

import numpy as np

from .emit import (Photons, intensity_towards, light_centre, sample_points_on_light,
                   split_count)
from .gather import radiance_estimate
from .support.sampling import channel_max, dot, sample_uniform_cone, to_world

CAUSTIC_FILTER = "cone"        # Jensen's choice for caustics: sharp edges


@dataclass(frozen=True)
class SpecularTarget:
    """The bounding sphere of one specular or refractive shape, to aim photons at.

    Attributes
    ----------
    name : str, the shape's name
    center : (3,) float64 [m]
    radius : float [m]
    """

    name: str
    center: np.ndarray
    radius: float


@dataclass(frozen=True)
class CausticStats:
    """What the caustic pass did.

    Attributes
    ----------
    targets : int, specular shapes aimed at
    aimed : int, photons sent into the cones of their bounding spheres
    hit : int, of those, photons reflected or refracted at their first hit (the start of
        an L S+ D path)
    stored : int, L S+ D photons stored
    stored_power : (3,) float64 [W], their summed flux
    """

    targets: int
    aimed: int
    hit: int
    stored: int
    stored_power: np.ndarray


# The specular objects and the cones that hold them

def specular_targets(scene):
    """A bounding sphere for every shape whose material reflects or refracts specularly,
    or has a glossy lobe (beyond the lecture: a glossy bounce counts as specular in the
    path type, glossy_passes.py).

    The centre is the middle of the shape's bounding box and the radius reaches its
    farthest vertex, slightly enlarged so that rounding never leaves a vertex outside.
    """
    specular = scene.is_specular | scene.is_glossy
    targets = []
    for shape in scene.shapes:
        if not specular[shape.material] or shape.stop <= shape.start:
            continue
        vertices = scene.triangles[shape.start:shape.stop].reshape(-1, 3)
        center = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
        radius = np.sqrt(np.max(np.sum((vertices - center) ** 2, axis=1)))
        radius = radius * (1.0 + 1e-6) + 1e-9 * scene.extent
        targets.append(SpecularTarget(shape.name, center, float(radius)))
    return targets


# Assignment 2D.1
def cone_towards(origin, target):
    """The cone of directions from points ``origin`` (n, 3) that holds ``target``'s sphere.

    Returns
    -------
    axis : (n, 3) float64, unit directions to the centre
    cos_max : (n,) float64, cos(theta_max); -1 (every direction) for an origin inside
    solid_angle : (n,) float64, Omega = 2 pi (1 - cos_max) [sr]
    """
    to_center = target.center - origin
    distance = np.sqrt(dot(to_center, to_center))
    inside = distance <= target.radius
    axis = to_center / np.where(inside, 1.0, distance)[:, None]
    axis[inside] = [0.0, 0.0, 1.0]
    sin_max = np.where(inside, 0.0, target.radius / np.where(inside, 1.0, distance))
    cos_max = np.where(inside, -1.0, np.sqrt(np.maximum(0.0, 1.0 - sin_max * sin_max)))
    return axis, cos_max, 2.0 * np.pi * (1.0 - cos_max)


# How many photons go into each cone

def aiming_weights(light, targets):
    """A rough share of ``light``'s power that goes into each target's cone (t,) [W].

    The intensity the light's centre sends towards the target times the cone's solid
    angle, at most the light's power, and never quite zero (a target behind the
    centre's horizon may still be seen from the light's rim). Only the split of photons
    between targets uses it (so that photons carry similar power); the photons' own
    power is exact whatever it is.
    """
    centre, normal, pdf_area = light_centre(light)
    power = float(np.mean(light.power))
    weights = []
    for target in targets:
        axis, _, solid_angle = cone_towards(centre, target)
        intensity = float(np.mean(intensity_towards(light, normal, axis, pdf_area)))
        weights.append(min(max(intensity, 1e-3 * power / np.pi) * solid_angle[0], power))
    return np.array(weights)


def caustic_counts(scene, targets, count):
    """How many of ``count`` aimed photons each light sends into each target's cone.

    Returns
    -------
    (lights, targets) int64, adding up to ``count`` (largest remainder over all pairs)
    """
    weights = np.array([aiming_weights(light, targets) for light in scene.lights])
    return split_count(weights.reshape(len(scene.lights), len(targets)), count)


# Aimed photons: the mixture density and the power it gives

# Assignment 2D.2
def mixture_density(origin, direction, targets, counts, target):
    """Photons per steradian at ``direction`` from ``origin``: sum_j n_j 1[w in cone_j] / Omega_j.

    Parameters
    ----------
    origin, direction : (n, 3) float64, points on the light and unit directions
    targets : list of SpecularTarget
    counts : (t,) int, the light's photons for each target (n_j)
    target : int, the cone the directions were drawn in: always counted as holding them
        (its own boundary never excludes a direction drawn on it)

    Returns
    -------
    (n,) float64 [1/sr], ``n p(w | y)``
    """
    density = np.zeros(len(direction))
    for number, other in enumerate(targets):
        if counts[number] == 0:
            continue
        axis, cos_max, solid_angle = cone_towards(origin, other)
        inside = (dot(direction, axis) >= cos_max) | (number == target)
        density += np.where(inside, counts[number] / solid_angle, 0.0)
    return density


# Assignment 2D.3
def aim_photons(light, targets, counts, target, n, *, rng, offset=0.0):
    """``n`` photons from ``light`` aimed uniformly into the cone of ``targets[target]``.

    Parameters
    ----------
    light : AreaLight or PointLight
    targets : list of SpecularTarget
    counts : (t,) int, this light's photons per target over the whole pass (the n_j of
        the mixture density)
    target : int, the cone to sample
    n : int, photons in this batch
    rng : numpy.random.Generator
    offset : float, start area-light photons this far off the light [m]

    Returns
    -------
    Photons, with ``Phi_p = I(y, w) / (p_A(y) n p(w | y))``; the directions that leave an
    area light backwards (zero power) are left out
    """
    origin, light_normal, pdf_area = sample_points_on_light(light, n, rng=rng)
    axis, cos_max, _ = cone_towards(origin, targets[target])
    direction = to_world(sample_uniform_cone(rng.random((n, 2)), cos_max), axis)
    density = mixture_density(origin, direction, targets, counts, target)
    power = intensity_towards(light, light_normal, direction, pdf_area) / density[:, None]
    keep = np.flatnonzero(channel_max(power) > 0.0)
    origin = origin + offset * light_normal
    return Photons(origin[keep], direction[keep], power[keep])


# Looking up the caustic map

# Assignment 2D.4
def caustic_radiance(caustic_map, position, normal, reflectance, *, k, max_radius,
                     workers=-1):
    """Radiance of caustics on a diffuse surface, with the cone filter and a small k.

    ``L_c(x) ~ (rho_d / pi) * sum_p w_p dPhi_p / (pi r^2)``, ``w_p`` the cone filter.

    Parameters
    ----------
    caustic_map : store.PhotonMap or None
    position : (n, 3) float64 [m]
    normal : (n, 3) float64, unit normals towards the viewer
    reflectance : (n, 3) float64, rho_d
    k : int, photons per estimate
    max_radius : float [m]
    workers : int, threads for the kd-tree (-1: all cores)

    Returns
    -------
    (n, 3) float64 [W / (m^2 sr)]; zero without a map
    """
    if caustic_map is None or len(caustic_map) == 0:
        return np.zeros((len(position), 3))
    return radiance_estimate(caustic_map, position, normal, reflectance, k=k,
                             max_radius=max_radius, filter=CAUSTIC_FILTER, workers=workers)
