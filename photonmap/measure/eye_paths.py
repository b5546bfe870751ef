"""What an eye path does at a hit: shared by the path tracer and progressive photon mapping.

Both trace paths from the camera through the scene's materials; at each hit they add the
emitted and the direct light, then pick how the path goes on. This module holds those
steps once:

- the scene's material tables (:class:`Materials`), looked up by the hit's material (the
  diffuse reflectance at a hit is ``scene.texture.diffuse_reflectance``'s, which every
  pass takes: Kd, times the texture where there is one);
- next-event estimation at the diffuse hits (:func:`add_direct_light`, through the
  renderer's own :func:`photonmap.direct.direct_light`);
- the choice of the bounce (:func:`choose_bounces`): diffuse, mirror, dielectric or
  absorbed, with Jensen's probabilities ``P_x = max(rho_x * beta) / max(beta)``
  (``scatter.roulette_probabilities``, on the path throughput beta instead of a photon's
  power), the survivors weighted rho_x / P_x; or, where no path may be absorbed, the
  same P_x scaled to add up to 1;
- the new directions (:func:`bounce_directions`): cosine-weighted about the shading
  normal (``sampling.diffuse_bounce``), mirrored (``specular.mirror_direction``), or
  reflected with the Fresnel probability F and refracted otherwise
  (``scatter.dielectric_bounce``, the photons' own), a refracted eye ray's radiance taking
  1/eta^2 (``specular.radiance_scale``): eye rays carry radiance;
- glossy lobes (beyond the lecture, :mod:`photonmap.glossy_passes`): a fourth bounce,
  P_g after P_d, P_s and P_t, along a sample of the lobe (:func:`glossy_directions`);
  the light a lobe sample meets is weighted against next-event estimation's sample of
  the same light (:func:`add_lobe_emission`), which weighs its own the other way.
"""

from dataclasses import dataclass

import numpy as np

from ..direct import direct_light
from ..glossy import glossy_bounce
from ..glossy_passes import lobe_sample_mis_weight, roulette_with_glossy
from ..scatter import dielectric_bounce, roulette_probabilities
from ..specular import mirror_direction, radiance_scale
from ..support.sampling import channel_max, diffuse_bounce, dot, take


# The material tables, read once

@dataclass(frozen=True)
class Materials:
    """The scene's material tables (M, 3) float64 and ior (M,), looked up by hit.material."""

    specular: np.ndarray
    transmission: np.ndarray
    emission: np.ndarray
    ior: np.ndarray

    @staticmethod
    def of(scene):
        return Materials(scene.specular, scene.transmission, scene.emission, scene.ior)


# Next-event estimation: shadow rays to the lights (photonmap.direct, the renderer's own)

def add_direct_light(scene, tracer, radiance, path, throughput, position, normal, geometric,
                     rho_d, *, rng, glossy=None):
    """Next-event estimation at the diffuse ones of n path vertices, added in place.

    ``radiance`` (pixels, 3) gains ``throughput * L_direct`` at the rows ``path`` (n,) of the
    vertices whose rho_d (n, 3) is not black (or that have a ``glossy`` lobe,
    glossy_passes.GlossyLobe); the other arrays are the vertices' (n, 3).
    """
    lit = channel_max(rho_d) > 0.0
    if glossy is not None:
        lit |= channel_max(glossy.reflectance) > 0.0
    diffuse = np.flatnonzero(lit)
    if len(diffuse) == 0:
        return
    if len(diffuse) < len(rho_d):
        position, normal, geometric, rho_d, path, throughput = (
            take(a, diffuse) for a in (position, normal, geometric, rho_d, path, throughput))
        glossy = None if glossy is None else glossy.select(diffuse)
    direct = direct_light(scene, tracer, position, normal, geometric, rho_d, rng=rng,
                          glossy=glossy)
    direct *= throughput
    radiance[path] += direct


# Russian roulette: diffuse, mirror, dielectric or absorbed, with the photon pass's
# probabilities (scatter.roulette_probabilities) on the path throughput instead of power

def choose_bounces(throughput, rho_d, rho_s, rho_t, *, absorb, rng, rho_g=None):
    """Which paths go on, and how: Jensen's P_d, P_s, P_t on the throughput beta.

    Parameters
    ----------
    throughput : (n, 3) float64, beta
    rho_d, rho_s, rho_t : (n, 3) float64, the hit's reflectances
    rho_g : (n, 3) float64 or None, the glossy lobes' (beyond the lecture: P_g after P_d,
        P_s and P_t, ``glossy_passes.roulette_with_glossy``)
    absorb : bool, False where no path may end (the path tracer's first hits): the three
        are scaled to add up to 1, so that no path is absorbed there (unless its surface
        reflects nothing)
    rng : numpy.random.Generator

    Returns
    -------
    diffuse, mirror, dielectric, glossy : (d,), (m,), (t,), (g,) int64, the rows that
        bounce each way (no glossy ones without rho_g)
    weight : (d + m + t + g, 3) float64, rho_x / P_x for those rows, in that order
    """
    p_d, p_s, p_t = roulette_probabilities(throughput, rho_d, rho_s, rho_t)
    p_g = np.zeros(len(throughput))
    if rho_g is not None:
        p_d, p_s, p_t, p_g = roulette_with_glossy(p_d, p_s, p_t, throughput, rho_g)
    if not absorb:
        total = p_d + p_s + p_t + p_g
        total = np.where(total > 0.0, total, 1.0)
        p_d = p_d / total
        p_s = p_s / total
        p_t = p_t / total
        p_g = p_g / total
    xi = rng.random(len(throughput))
    diffuse = np.flatnonzero(xi < p_d)
    mirror = np.flatnonzero((xi >= p_d) & (xi < p_d + p_s))
    dielectric = np.flatnonzero((xi >= p_d + p_s) & (xi < p_d + p_s + p_t))
    glossy = np.flatnonzero((xi >= p_d + p_s + p_t) & (xi < p_d + p_s + p_t + p_g))
    weight = [take(rho, rows) / np.take(p, rows)[:, None]
              for rho, p, rows in ((rho_d, p_d, diffuse), (rho_s, p_s, mirror),
                                   (rho_t, p_t, dielectric), (rho_g, p_g, glossy)) if len(rows)]
    weight = np.concatenate(weight) if len(weight) > 1 else (
        weight[0] if weight else np.zeros((0, 3)))
    return diffuse, mirror, dielectric, glossy, weight


def bounce_directions(direction, normal, geometric, entering, ior, rows, weight, u, *,
                      rng):
    """The new directions of the rows ``rows = (diffuse, mirror, dielectric)`` (as
    :func:`choose_bounces` gives them), in that order; ``weight`` (k, 3), theirs, gains
    the refractions' 1/eta^2 in place; the diffuse bounces take their uniform numbers
    from ``u`` (d, 2). ``normal`` and ``geometric`` (n, 3) are turned to the side the
    rays came from, ``entering`` (n,) says whether that is the front, and ``ior`` is (n,).

    Mirrors and glass bounce as photons and eye rays do (``specular.mirror_direction``,
    ``scatter.dielectric_bounce``); a ray that crossed the surface was refracted, and its
    radiance takes 1/eta^2 (eye rays carry radiance).
    """
    diffuse, mirror, dielectric = rows
    parts = []
    if len(diffuse):
        parts.append(diffuse_bounce(take(normal, diffuse), take(geometric, diffuse), u))
    if len(mirror):
        parts.append(mirror_direction(take(direction, mirror), take(normal, mirror),
                                      take(geometric, mirror)))
    if len(dielectric):
        arriving = take(direction, dielectric)
        front = np.take(entering, dielectric)
        side = np.where(front, 1.0, -1.0)[:, None]
        outward = side * take(geometric, dielectric)         # the normals as they are wound
        shading = side * take(normal, dielectric)
        index = np.take(ior, dielectric)
        through = dielectric_bounce(arriving, shading, outward, index,
                                    rng.random(len(dielectric)))
        crossed = dot(through, outward) * dot(arriving, outward) > 0.0
        eta = np.where(front, index, 1.0 / index)                  # n_t / n_i
        scale = np.where(crossed, radiance_scale(eta), 1.0)
        parts.append(through)
        weight[len(weight) - len(dielectric):] *= scale[:, None]
    if not parts:
        return np.zeros((0, 3))
    if len(parts) == 1:
        return parts[0]
    return np.concatenate(parts)


# Glossy lobes (beyond the lecture: photonmap/glossy_passes.py)

def glossy_directions(direction, arriving, normal, geometric, lobe, rows, weight, *, rng):
    """The new directions of the paths ``rows`` (g,) that bounce off a glossy lobe, after
    the others' ``direction`` (k, 3); their ``weight`` (g, 3) takes f cos / pdf = G1 in
    place. ``arriving``, ``normal``, ``geometric`` (n, 3) and the ``lobe`` are the hits'.

    Returns
    -------
    direction : (k + g, 3) float64
    lobe_pdf : (k + g,) float64, the glossy rows' pdf, 0 for the others
    """
    lobe_pdf = np.zeros(len(direction))
    if len(rows) == 0:
        return direction, lobe_pdf
    leaving, lobe_weight, pdf = glossy_bounce(take(arriving, rows), take(normal, rows),
                                              take(geometric, rows),
                                              np.take(lobe.roughness, rows),
                                              rng.random((len(rows), 2)))
    weight *= lobe_weight[:, None]
    return np.concatenate([direction, leaving]), np.concatenate([lobe_pdf, pdf])


def add_lobe_emission(radiance, path, throughput, hits, direction, entering, lobe_pdf,
                      light_area, materials):
    """The light that paths leaving a glossy lobe (``lobe_pdf`` > 0) meet at an emitter's
    front, weighted by the power heuristic against next-event estimation's light sample
    of the same point (glossy_passes.lobe_sample_mis_weight); added to ``radiance`` in
    place at the rows ``path``."""
    seen = np.flatnonzero(entering & (lobe_pdf > 0.0))
    if len(seen) == 0:
        return
    mis = lobe_sample_mis_weight(light_area, hits.select(seen), np.take(hits.distance, seen),
                                 take(direction, seen), np.take(lobe_pdf, seen))
    emitted = take(materials.emission, np.take(hits.material, seen))
    radiance[np.take(path, seen)] += take(throughput, seen) * emitted * mis[:, None]
