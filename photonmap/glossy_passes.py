"""Glossy lobes in the passes, beyond the lecture: photons, eye rays, gather rays.

:mod:`photonmap.glossy` holds the lobe (GGX, its sampler and pdf); this module holds what
each pass does with it, so that the step modules gain a few lines each:

- photons (1B, :mod:`photonmap.scatter`): Russian roulette gets a glossy outcome after
  Jensen's P_d, P_s and P_t, ``P_g = max(rho_g Phi) / max(Phi)``
  (:func:`roulette_with_glossy`), and a glossy survivor leaves along a sample of the lobe
  with ``Phi rho_g G1(w_i) / P_g``. A glossy bounce counts as specular in the path type
  (L S+ D): the caustic map, aimed at glossy shapes as at mirrors and glass, holds the
  light a lobe throws onto diffuse surfaces, and the global map's look-up leaves it out,
  so that it is counted once. (Counted as indirect instead, that light would reach a
  diffuse point rendered by final gathering only through the gather rays that happen to
  bounce off the lobe into a light: a caustic found by gathering, the noisiest way.)
- eye rays (2B, :func:`photonmap.render.follow_eye_rays`) and gather rays
  (:mod:`photonmap.finalgather`) go on along *one* sample of the lobe
  (:func:`glossy_rays`), never several, so that a glossy surface does not multiply the
  rays of a pixel; what that ray meets is shaded fully, as a mirror's reflection is;
- direct light at a glossy point comes from the shadow rays (:mod:`photonmap.direct`,
  :meth:`GlossyLobe.light_sample_brdf`) and from the lobe samples that meet a light
  (:func:`lobe_sample_mis_weight`), each weighted by the power heuristic against the
  other (Veach 1997), so that a small light seen in a sharp lobe has no fireflies and a
  broad lobe under a big light no noise.
"""

from dataclasses import dataclass

import numpy as np

from .glossy import glossy_bounce, glossy_reflectance, mis_weight
from .scene.texture import glossy_lobe, roughness_range
from .support.sampling import channel_max, dot, take
from .support.trace import offset_origin


def light_area_of_triangles(scene):
    """(m,) float64: for each triangle, the area A of the area light it is part of; 0
    for triangles that do not emit. A lobe sample that meets a light at y had, by light
    sampling, the density ``|x - y|^2 / (A cos(theta_y))`` per solid angle."""
    area = np.zeros(len(scene.triangles))
    emitting = [shape for shape in scene.shapes if scene.materials[shape.material].is_emissive]
    for shape, light in zip(emitting, scene.area_lights):
        area[shape.start:shape.stop] = light.area
    return area


def lobe_sample_mis_weight(light_area, hits, distance, direction, pdf):
    """The weight of the light a lobe sample finds at an emitter: the power heuristic of
    its pdf against that of a light sample of the same point.

    Parameters
    ----------
    light_area : (m,) float64, :func:`light_area_of_triangles`
    hits : support.trace.Hits, where the lobe samples landed (n)
    distance : (n,) float64, from the glossy point [m]
    direction : (n, 3) float64, the lobe samples' directions
    pdf : (n,) float64, their pdf; 0 for rays that are not lobe samples (weight 1)

    Returns
    -------
    (n,) float64 in [0, 1]
    """
    area = np.take(light_area, np.maximum(hits.triangle, 0))
    cos_light = np.abs(dot(direction, hits.geometric_normal))
    light_pdf = np.where((area > 0.0) & (cos_light > 0.0),
                         distance * distance / np.where(cos_light > 0.0, cos_light, 1.0)
                         / np.where(area > 0.0, area, 1.0), 0.0)
    return np.where(pdf > 0.0, mis_weight(pdf, light_pdf), 1.0)


# The glossy part of points that eye rays (or paths) reach

@dataclass(frozen=True)
class GlossyLobe:
    """The glossy part of n shading points, for their direct light.

    Attributes
    ----------
    outgoing : (n, 3) float64, unit w_o, towards the viewer (the eye ray's way back)
    reflectance : (n, 3) float64, rho_g (0 where a point has no glossy part)
    roughness : (n,) float64, alpha
    """

    outgoing: np.ndarray
    reflectance: np.ndarray
    roughness: np.ndarray

    @staticmethod
    def at(scene, hits, direction):
        """The lobes at ``hits`` (n) reached along ``direction`` (n, 3): rho_g and alpha
        of their materials, with the lobes' maps where they have them
        (:func:`scene.texture.glossy_lobe`)."""
        return GlossyLobe(-direction, *glossy_lobe(scene, hits, hits.material))

    def select(self, index):
        return GlossyLobe(take(self.outgoing, index), take(self.reflectance, index),
                          np.take(self.roughness, index))

    def light_sample_brdf(self, rows, incident, normal, light_pdf):
        """rho_g f_GGX(w_i, w_o) times the light sample's MIS weight, (k, 3), for the
        points ``rows`` (k,) lit from unit ``incident`` (k, 3) about their shading normals
        ``normal`` (k, 3); ``light_pdf`` (n,) is the light samples' pdf per solid angle,
        or None for a point light (weight 1: no lobe sample can meet it)."""
        alpha = np.take(self.roughness, rows)
        f, lobe_pdf = glossy_reflectance(take(self.outgoing, rows), incident, normal, alpha)
        if light_pdf is not None:
            f = f * mis_weight(np.take(light_pdf, rows), lobe_pdf)
        return take(self.reflectance, rows) * f[:, None]


# The passes' glossy bounces

def glossy_rays(scene, tracer, hits, direction, weight, *, rng):
    """One ray for each hit on a glossy surface: a sample of its lobe.

    Eye rays (and gather rays) at a glossy surface go on along one direction of the lobe,
    never several, so a glossy surface does not multiply the rays of a pixel.

    Parameters
    ----------
    scene : Scene
    tracer : support.trace.RayTracer
    hits : support.trace.Hits, where the rays hit (n)
    direction : (n, 3) float64, their directions
    weight : (n, 3) float64, their throughput
    rng : numpy.random.Generator

    Returns
    -------
    origin, direction : (m, 3) float64, the new rays
    weight : (m, 3) float64, their throughput, times rho_g G1(w_i)
    parent : (m,) int64, the hit (index into ``hits``) each leaves from
    pdf : (m,) float64, the lobe's pdf of each direction [1/sr]
    """
    shiny = np.flatnonzero(np.take(scene.is_glossy, hits.material))
    found = hits.select(shiny)
    arriving = take(direction, shiny)
    shading, geometric = found.facing(arriving)
    reflectance, roughness = glossy_lobe(scene, found, found.material)
    leaving, lobe_weight, pdf = glossy_bounce(arriving, shading, geometric, roughness,
                                              rng.random((len(shiny), 2)))
    # (a map can make rho_g black at a point: no ray goes on from there)
    keep = np.flatnonzero((lobe_weight > 0.0) & (channel_max(reflectance) > 0.0))
    new_weight = take(weight, shiny[keep]) * take(reflectance, keep)
    new_weight *= lobe_weight[keep, None]
    leaving = take(leaving, keep)
    return (tracer.leave(found.select(keep), leaving), leaving, new_weight, shiny[keep],
            np.take(pdf, keep))


def photon_glossy_bounce(scene, tracer, hits, rows, arriving, shading, geometric, *, rng):
    """The glossy survivors of the photon pass: a sample of each one's lobe.

    Parameters
    ----------
    scene : Scene
    tracer : support.trace.RayTracer
    hits : support.trace.Hits, the bounce's hits
    rows : (n,) int64, the rows of ``hits`` the glossy survivors are at
    arriving : (n, 3) float64, the photons' directions of travel
    shading, geometric : (n, 3) float64, unit normals on the side the photons came from
    rng : numpy.random.Generator

    Returns
    -------
    leaving : (n, 3) float64, the new directions
    origin : (n, 3) float64, the new rays' origins, off the surface
    weight : (n,) float64, f_GGX cos / pdf = G1(w_i) (0 below the surface): the power
        takes it, besides rho_g / P_g
    """
    roughness = glossy_lobe(scene, hits, np.take(hits.material, rows), rows)[1]
    leaving, weight, _ = glossy_bounce(arriving, shading, geometric, roughness,
                                       rng.random((len(arriving), 2)))
    position = take(hits.position, rows)
    return leaving, offset_origin(position, geometric, leaving, tracer.epsilon), weight


def roulette_with_glossy(p_d, p_s, p_t, power, glossy):
    """Jensen's P_d, P_s, P_t and, after them, the glossy lobe's P_g = max(rho_g Phi) /
    max(Phi), all four scaled down together where they add up to more than 1.

    A glossy lobe goes with a diffuse part only (:func:`scene.checks.read_material`), so
    where rho_g > 0, P_s = P_t = 0 and P_d is Jensen's as it is: the four are exactly the
    photon pass's rule for four reflectances. Elsewhere P_g = 0 and nothing changes.

    Parameters
    ----------
    p_d, p_s, p_t : (n,) float64, from ``scatter.roulette_probabilities``
    power : (n, 3) float64, Phi (or a path's throughput)
    glossy : (n, 3) float64, rho_g at each hit

    Returns
    -------
    p_d, p_s, p_t, p_g : (n,) float64, adding up to at most 1
    """
    peak = channel_max(power)
    p_g = channel_max(glossy * power) / np.where(peak > 0.0, peak, 1.0)
    total = np.maximum(p_d + p_s + p_t + p_g, 1.0)
    return p_d / total, p_s / total, p_t / total, p_g / total


def joined_rays(specular, glossy):
    """The specular branches (origin, direction, weight, parent) and the glossy rays of
    :func:`glossy_rays` as one set of rays, and each ray's lobe pdf (0 for the specular
    ones: a light they meet has no light sample to share with)."""
    rays = concatenated(specular, glossy[:4])
    return rays, np.concatenate([np.zeros(len(specular[3])), glossy[4]])


def concatenated(rays, more):
    """Two sets of rays, tuples of arrays with a row per ray, as one."""
    return tuple(np.concatenate([a, b]) for a, b in zip(rays, more))


def ray_count(rays):
    """The rays in a tuple of arrays with a row per ray (0 for None)."""
    return 0 if rays is None else len(rays[0])


def gather_glossy_rays(scene, tracer, triangle, u, v, distance, direction, weight, point, *,
                       rng):
    """Final gathering's rays that go on from glossy surfaces, one lobe sample each.

    The gather rays met ``triangle`` (n,) (-1: nothing) at barycentrics ``u, v`` and
    ``distance``, along ``direction`` (n, 3) with ``weight`` (n, 3), for the gather
    points ``point`` (n,). Returns (origin, direction, weight, point) of the rays that go
    on from the glossy ones, their weight times rho_g G1(w_i).
    """
    safe = np.maximum(triangle, 0)
    rows = np.flatnonzero((triangle >= 0)
                          & np.take(scene.is_glossy, np.take(scene.triangle_material, safe)))
    found = tracer.hits_on_triangles(np.take(triangle, rows), np.take(u, rows),
                                     np.take(v, rows), np.take(distance, rows))
    origin, leaving, new_weight, parent, _ = glossy_rays(scene, tracer, found,
                                                         take(direction, rows),
                                                         take(weight, rows), rng=rng)
    return origin, leaving, new_weight, np.take(point, np.take(rows, parent))


def plan_line(scene, settings):
    """What the renderer does with the scene's glossy lobes, for the plan."""
    used = np.unique(scene.triangle_material)
    names = [lobe_words(scene.materials[m]) for m in used if scene.is_glossy[m]]
    return (f"glossy lobes: {', '.join(names)}; eye rays and gather rays go on along one "
            f"sample of each lobe (up to {settings.max_depth} bounces), the lobes' direct "
            "light from shadow rays and lobe samples weighted by multiple importance "
            "sampling; photons bounce off them as specular (L S+ D: the caustic map's)")


def lobe_words(material):
    """A glossy material's name and alpha for the plan, ``floor (alpha 0.15)``, with the
    range of alpha its map_Ns gives and where map_Ks varies its reflectance."""
    least, largest = roughness_range(material)
    alpha = f"alpha {least:.3g}" if least == largest else (
        f"alpha {least:.4g} to {largest:.4g} by map_Ns")
    maps = "; rho_g by map_Ks" if material.glossy_texture is not None else ""
    return f"{material.name} ({alpha}{maps})"


@dataclass(frozen=True)
class GlossyEyeRays:
    """What the rendering pass's eye rays carry for glossy lobes, and what they do there.

    Each eye ray that leaves a glossy lobe is one sample of it, and carries its pdf: a
    light it meets is weighted against the shadow ray of the same point (multiple
    importance sampling); every other ray has pdf 0, and a light it meets counts whole.
    In a scene without glossy lobes every method leaves the rays as they are.

    Attributes
    ----------
    scene : Scene
    active : bool, the scene has glossy lobes (``plan.glossy``)
    light_area : (m,) float64 or None, :func:`light_area_of_triangles`; None where no
        shadow rays are traced (``mode="photons"``): a light met counts whole
    pdf : (n,) float64 or None, each eye ray's lobe pdf
    """

    scene: object
    active: bool
    light_area: object
    pdf: object

    @staticmethod
    def of(context, count):
        """For ``count`` eye rays from the camera (none a lobe sample)."""
        if not context.plan.glossy:
            return GlossyEyeRays(context.scene, False, None, None)
        area = light_area_of_triangles(context.scene) if context.plan.direct_light else None
        return GlossyEyeRays(context.scene, True, area, np.zeros(count))

    def select(self, index):
        """The rays ``index`` (an index array) that hit something."""
        if not self.active:
            return self
        return GlossyEyeRays(self.scene, True, self.light_area, np.take(self.pdf, index))

    def emission_weight(self, hits, direction):
        """(n, 1) MIS weights of the light the rays meet at ``hits``, or 1."""
        if self.light_area is None:
            return 1.0
        return lobe_sample_mis_weight(self.light_area, hits, hits.distance, direction,
                                      self.pdf)[:, None]

    def shaded(self, material):
        """(n,) bool: the hits on ``material`` are shaded (a diffuse part, or a glossy one)."""
        shaded = np.take(self.scene.is_diffuse, material)
        if self.active:
            shaded = shaded | np.take(self.scene.is_glossy, material)
        return shaded

    def lobes(self, shaded, rows, direction):
        """The :class:`GlossyLobe` of the shaded hits ``shaded``, the rows ``rows`` of the
        rays along ``direction`` (n, 3); None in a scene without glossy lobes."""
        if not self.active:
            return None
        return GlossyLobe.at(self.scene, shaded, take(direction, rows))

    def with_lobe_rays(self, tracer, rays, hits, direction, weight, *, rng):
        """The specular branches ``rays`` (origin, direction, weight, parent) and one
        sample of each glossy lobe the rays met at ``hits`` (:func:`glossy_rays`): the
        rays that go on, and their GlossyEyeRays."""
        if not self.active:
            return rays + (self,)
        joined, pdf = joined_rays(rays, glossy_rays(self.scene, tracer, hits, direction,
                                                    weight, rng=rng))
        return joined + (GlossyEyeRays(self.scene, True, self.light_area, pdf),)
