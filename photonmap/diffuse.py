"""The diffuse estimate at the points eye rays reach: direct light, caustics, indirect light.

The lecture (2B): *"For each first contact point P use the ray tracer for specular but
compute diffuse from the photon map and do away with ambient completely."* And (2C, 2D):
*"Compute radiant illumination by summing the contribution along the eye ray of all
photons within a sphere of radius r of P."* *"Caustics can be calculated directly here
from the photon map. For speed, the caustic map is usually distinct from the radiance
map."*

At a diffuse point P the reflected radiance is the sum of Jensen's terms, each times the
eye ray's weight:

    L_r(P) = L_direct(P)                                 shadow rays (photonmap.direct)
           + (rho_d / pi) sum_p dPhi_p / (pi r^2)        the caustic map (L S+ D photons)
           + L_indirect(P)                               the global map, looked up directly,
                                                         or final gathering

and there is no ambient term at all.

Beyond the lecture: direct light comes from shadow rays rather than from the map (sharp
and noise-free); the caustic map holds photons aimed at the specular objects (2D); the
indirect light may come from final gathering (:mod:`photonmap.finalgather`) rather than
from the global map itself. Only some of a pixel's samples look the maps up (indirect
light varies slowly across a pixel): their terms are weighted by spp / gather_spp, so the
pixel mean stays unbiased. A point with a glossy lobe (beyond the lecture:
:mod:`photonmap.glossy_passes`) adds the lobe's direct light, from the same shadow rays;
the maps are looked up for the diffuse part alone.
"""

from dataclasses import dataclass

import numpy as np

from .caustics import caustic_radiance
from .direct import direct_light
from .finalgather import final_gather
from .gather import irradiance_estimate
from .support.sampling import channel_max

COMPONENTS = ("emitted", "direct", "specular", "caustics", "indirect")


@dataclass(frozen=True)
class ShadingPoints:
    """Diffuse points that eye rays reached, and what each eye ray carries there.

    Attributes
    ----------
    hits : support.trace.Hits, the points (n)
    normal : (n, 3) float64, unit shading normals on the side the eye ray came from
    geometric : (n, 3) float64, unit geometric normals on the same side
    rho_d : (n, 3) float64, diffuse reflectance
    weight : (n, 3) float64, the eye ray's throughput from the camera to here
    sample : (n,) int64, the pixel sample each point belongs to
    lookup : (n,) bool, whether this sample looks the photon maps up
    through_specular : bool, reached through mirrors, glass or a glossy lobe (the
        ``specular`` term)
    lobe : glossy_passes.GlossyLobe or None, the points' glossy part (beyond the lecture)
    """

    hits: object
    normal: np.ndarray
    geometric: np.ndarray
    rho_d: np.ndarray
    weight: np.ndarray
    sample: np.ndarray
    lookup: np.ndarray
    through_specular: bool
    lobe: object = None

    @property
    def position(self):
        return self.hits.position

    def select(self, index):
        """The points ``index`` (an index array)."""
        return ShadingPoints(self.hits.select(index), self.normal[index],
                             self.geometric[index], self.rho_d[index], self.weight[index],
                             self.sample[index], self.lookup[index], self.through_specular,
                             None if self.lobe is None else self.lobe.select(index))


class Components:
    """The image's terms as sums over pixel samples: (samples, 3) float64 each.

    Every contribution goes to its own term where the eye ray meets its first surface and
    to ``specular`` where it was reached through mirrors, glass or a glossy lobe; the terms
    add up to the image.
    """

    def __init__(self, count):
        self.sums = {name: np.zeros((count, 3)) for name in COMPONENTS}

    def add(self, name, through_specular, sample, values):
        """sums[term][sample] += values, repeated samples added up: (n,), (n, 3)."""
        if len(sample) == 0:
            return
        target = self.sums["specular" if through_specular else name]
        for channel in range(3):
            target[:, channel] += np.bincount(sample, values[:, channel],
                                              minlength=len(target))


def shade_diffuse(context, points, components, timer, *, rng):
    """Jensen's terms at diffuse points, times the eye ray's weight, into ``components``.

    Parameters
    ----------
    context : support.parallel.PassContext with ``plan``, ``settings``, ``maps``
        (passes.PhotonMaps) and ``query_threads`` (the kd-tree's threads: 1 where each worker
        is a process of its own, -1 (all cores) with one worker) in its shared data
    points : ShadingPoints
    components : Components
    timer : render.Timer
    rng : numpy.random.Generator
    """
    scene = context.scene
    tracer = context.tracer
    settings = context.settings
    if context.plan.direct_light:
        with timer("direct light (shadow rays)"):
            direct = direct_light(scene, tracer, points.position, points.normal,
                                  points.geometric, points.rho_d, rng=rng,
                                  glossy=points.lobe)
        components.add("direct", points.through_specular, points.sample,
                       points.weight * direct)
    looked_up = points.select(np.flatnonzero(points.lookup & (channel_max(points.rho_d) > 0)))
    weight = looked_up.weight * (settings.spp / settings.gather_spp)
    for name, estimate in map_estimates(context, looked_up, timer, rng=rng):
        components.add(name, looked_up.through_specular, looked_up.sample, weight * estimate)


def map_estimates(context, points, timer, *, rng):
    """The photon maps' terms at ``points``: [(component name, (n, 3) radiance)]."""
    maps = context.maps
    settings = context.settings
    estimates = []
    if maps.caustic_map is not None:
        with timer("caustics (caustic map)"):
            estimates.append(("caustics", caustic_radiance(
                maps.caustic_map, points.position, points.normal, points.rho_d,
                k=settings.caustic_k, max_radius=settings.caustic_radius,
                workers=context.query_threads)))
    if maps.irradiance is not None:
        with timer("final gathering"):
            estimates.append(("indirect", final_gather(
                context.scene, context.tracer, maps.irradiance, points.hits, points.normal,
                points.rho_d, rays=settings.gather_rays, max_depth=settings.max_depth,
                rng=rng)))
    elif maps.global_map is not None and len(maps.global_map) > 0:
        with timer("gather (photon map)"):
            irradiance, _ = irradiance_estimate(maps.global_map, points.position,
                                                points.normal, k=settings.k,
                                                max_radius=settings.max_radius,
                                                filter=settings.filter,
                                                workers=context.query_threads)
            estimates.append(("indirect", points.rho_d / np.pi * irradiance))
    return estimates
