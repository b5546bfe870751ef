"""1A, emit: photons are fired from each light source.

The lecture, step 1A: *"Photons are fired from each light source, scattered in
randomly-chosen directions. The number of photons per light is a function of its surface
area and brightness."* And, on the slide "Photon mapping is probabilistic (2)":
*"Initial photon direction is random. Constrained by light shape, but random."*

- A diffuse area light of area A and radiance L_e has power Phi = pi A L_e. Its photons
  start at points uniform on its area (pdf 1/A) and leave in cosine-weighted directions
  about its normal (pdf cos(theta)/pi), which is exactly how a Lambertian emitter sends
  its power: dPhi = L_e cos(theta) dA dw.
- A point light of intensity I has power Phi = 4 pi I; its photons leave uniformly over
  the sphere (pdf 1/(4 pi)).

Each light gets ``n_l`` photons in proportion to its power, each carrying ``Phi_l / n_l``, so
the emitted power adds up exactly to the lights' power:
``sum_p Phi_p = sum_l n_l (Phi_l / n_l) = sum_l Phi_l``.

The photons of a pass are numbered light by light, and :func:`emit_photons` can emit any
stretch of them (``part``): the renderer cuts a pass into chunks that way, and a photon
carries ``Phi_l / n_l`` whichever chunk it is in.

This module is also the one place that knows how to sample a light: points on it with
their normal and density (:func:`sample_points_on_light`) and the intensity a sampled
point sends in a direction (:func:`intensity_towards`). Shadow rays and the caustic
pass's aimed photons use the same two functions.

Beyond the lecture: a light's "surface area and brightness" are one number here, its
power Phi (pi A L_e for an area light; 4 pi I for a point light, which has no area at
all), and a photon carries RGB power. The budget follows each light's power averaged over
the three channels, so that every photon carries about the same flux whatever its
light's colour: a light's colour is in its photons' power, not in their number.
"""

from dataclasses import dataclass

import numpy as np

from .scene import AreaLight
from .support.sampling import (cosine_directions, dot, sample_triangle_barycentric,
                               sample_uniform_sphere, take)
from .support.trace import ray_epsilon


@dataclass(frozen=True)
class Photons:
    """Photons in flight.

    Attributes
    ----------
    position : (n, 3) float64, where each photon is [m]
    direction : (n, 3) float64, unit direction of flight
    power : (n, 3) float64, flux Phi_p carried, per RGB channel [W]
    """

    position: np.ndarray
    direction: np.ndarray
    power: np.ndarray

    def __len__(self):
        return len(self.position)

    @staticmethod
    def concatenate(parts):
        """The photons of ``parts`` one after the other (one part as it is; none: empty)."""
        if len(parts) == 1:
            return parts[0]
        if not parts:
            empty = np.zeros((0, 3))
            return Photons(empty, empty, empty)
        return Photons(np.concatenate([p.position for p in parts]).reshape(-1, 3),
                       np.concatenate([p.direction for p in parts]).reshape(-1, 3),
                       np.concatenate([p.power for p in parts]).reshape(-1, 3))


# The photon budget: photons per light in proportion to its power

def split_count(weights, count):
    """``count`` split in proportion to ``weights`` (any shape), rounded by largest
    remainder so that the parts add up to ``count`` exactly; zero weights get nothing.

    Returns
    -------
    int64 array of the shape of ``weights``
    """
    weights = np.asarray(weights, dtype=np.float64)
    if count <= 0 or weights.sum() <= 0:
        return np.zeros(weights.shape, dtype=np.int64)
    share = count * weights / weights.sum()
    counts = np.floor(share).astype(np.int64)
    remainder = int(count - counts.sum())
    order = np.argsort(-(share - counts).ravel(), kind="stable")[:remainder]
    counts.ravel()[order] += 1
    return counts


def light_weight(light):
    """The scalar a light's share of photons follows: the mean of its RGB power [W]."""
    return float(np.mean(light.power))


# Assignment 1A.1
def photon_counts(lights, count):
    """How many of ``count`` photons each light emits: n_l proportional to Phi_l.

    Returns
    -------
    (len(lights),) int64, adding up to ``count`` exactly; a light of zero power emits none
    """
    return split_count([light_weight(light) for light in lights], count)


# Sampling a light: points by area, and what they send

# Assignment 1A.2
def sample_points_on_light(light, n, *, rng):
    """Points y on a light, with the light's normal there and their density.

    An area light's triangle is chosen with probability area_t / A and the point is
    uniform on it, so the density is 1/A over the whole light. A point light is one
    point: every sample is its position (no random numbers are drawn).

    Returns
    -------
    position : (n, 3) float64 [m]
    normal : (n, 3) float64, the unit normal on the side the light emits to; zero for a
        point light
    pdf_area : (n,) float64, 1/A [1/m^2]; 1 for a point light (a delta)
    """
    if not isinstance(light, AreaLight):
        return (np.broadcast_to(light.position, (n, 3)).copy(), np.zeros((n, 3)),
                np.ones(n))
    cumulative = np.cumsum(light.triangle_area)
    pick = rng.random(n) * cumulative[-1]
    triangle = np.minimum(np.searchsorted(cumulative, pick, side="right"),
                          len(cumulative) - 1)
    barycentric = sample_triangle_barycentric(rng.random((n, 2)))     # (n, 3)
    # x = v0 + b1 (v1 - v0) + b2 (v2 - v0), the same point as b0 v0 + b1 v1 + b2 v2
    corner = light.triangles[:, 0]
    position = take(corner, triangle)
    position += barycentric[:, 1:2] * take(light.triangles[:, 1] - corner, triangle)
    position += barycentric[:, 2:3] * take(light.triangles[:, 2] - corner, triangle)
    return position, take(light.normal, triangle), np.full(n, 1.0 / light.area)


def intensity_towards(light, normal, direction, pdf_area):
    """The intensity sampled points of a light send along ``direction``, over their pdf.

    ``I(y, w) / p_A(y)`` with ``I(y, w) = L_e max(0, n_y . w)`` per unit area of an area
    light (so ``L_e cos(theta_y) A`` for a uniform point), and ``I`` for a point light.
    Divided by a direction's pdf it is the flux a photon sent that way carries; times
    ``cos(theta_x) / r^2`` it is the irradiance a shadow ray finds.

    Parameters
    ----------
    light : AreaLight or PointLight
    normal, pdf_area : as :func:`sample_points_on_light` returns them, (n, 3) and (n,)
    direction : (n, 3) float64, unit directions leaving the light

    Returns
    -------
    (n, 3) float64 [W / sr]
    """
    if not isinstance(light, AreaLight):
        return np.broadcast_to(light.intensity, (len(direction), 3)).copy()
    cos_light = np.maximum(dot(direction, normal), 0.0)
    return light.radiance[None, :] * (cos_light / pdf_area)[:, None]


def light_centre(light):
    """One point standing for the whole light: its centre, normal and pdf, as (1, 3),
    (1, 3) and (1,) arrays (an area light's area-weighted centroid and mean normal)."""
    if not isinstance(light, AreaLight):
        return light.position[None, :].copy(), np.zeros((1, 3)), np.ones(1)
    weights = light.triangle_area
    centre = np.average(light.triangles.mean(axis=1), axis=0, weights=weights)
    normal = np.average(light.normal, axis=0, weights=weights)
    normal = normal / max(np.linalg.norm(normal), 1e-300)
    return centre[None, :], normal[None, :], np.full(1, 1.0 / light.area)


# Assignment 1A.3
def emit_from_light(light, n, photon_power, *, rng, offset=0.0):
    """``n`` photons leaving one light, each with flux ``photon_power`` (3,) [W].

    Directions follow the light's intensity: cosine-weighted about an area light's
    normal, uniform on the sphere for a point light. Photons from an area light start
    ``offset`` [m] off its surface, along its normal, so that the ray tracer does not find
    the light itself at distance 0.
    """
    position, normal, _ = sample_points_on_light(light, n, rng=rng)
    if isinstance(light, AreaLight):
        direction = cosine_directions(normal, rng=rng)
    else:
        direction = sample_uniform_sphere(rng.random((n, 2)))
    power = np.broadcast_to(photon_power, (n, 3)).copy()
    return Photons(position + offset * normal, direction, power)


# Assignment 1A.4
def emit_photons(scene, count, *, rng, part=None):
    """Emit ``count`` photons from all the scene's lights, in proportion to their power.

    Parameters
    ----------
    scene : Scene
    count : int, photons in the whole pass
    rng : numpy.random.Generator
    part : slice or None, which of the pass's photons to emit (numbered light by light);
        None for all of them. Each photon carries ``Phi_l / n_l`` of the whole pass.

    Returns
    -------
    Photons, the lights' photons one light after the other. They start a ray epsilon off
    the lights' surfaces, ready for the ray tracer. Over the whole pass their power adds
    up to the lights' power.
    """
    counts = photon_counts(scene.lights, count)
    in_part = counts_in_part(counts, part)
    offset = ray_epsilon(scene)
    parts = []
    for number, light in enumerate(scene.lights):
        if in_part[number] > 0:
            parts.append(emit_from_light(light, int(in_part[number]),
                                         light.power / counts[number], rng=rng, offset=offset))
    return Photons.concatenate(parts)


def counts_in_part(counts, part):
    """How many of each light's photons a stretch of the pass holds: bookkeeping, handed
    out written.

    ``counts`` (L,) are the photons of each light over the whole pass, numbered light by
    light; ``part`` a slice of them, or None for all. Returns (L,) int64.
    """
    first = np.concatenate([[0], np.cumsum(counts)])          # each light's first photon
    start, stop, _ = (part or slice(None)).indices(int(first[-1]))
    return np.maximum(np.minimum(stop, first[1:]) - np.maximum(start, first[:-1]), 0)
