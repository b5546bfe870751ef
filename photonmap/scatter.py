"""1B, scatter: photons fly through the scene and are absorbed, reflected or refracted.

The lecture, step 1B: *"Photons fire through the scene (re-use that raytracer, folks.)
Where they strike a surface they are either absorbed, reflected or refracted."* And how:
*"Based on the diffuse reflectance, specular reflectance and transparency of the surface,
compute probabilities p_d, p_s and p_t where (p_d + p_s + p_t) ≤ 1."* Then: *"Choose a
random value p ∈ [0,1]. Where p falls in the probability map of the surface determines
whether the photon is reflected, refracted or absorbed."* (The scan is garbled there:
"Where p falls in the probability map" is the transcription's reconstruction, as
lessons/LECTURE.md says.) The lecture's p is a uniform random number, xi here. The
photons are traced by the renderer's own ray tracer. At each hit, with Jensen's
probabilities for RGB power (Realistic Image Synthesis Using Photon Mapping, eq.
5.9-5.11; the maximum is over the three channels) and a uniform xi in [0, 1),

    P_x = max(rho_x * Phi) / max(Phi) for x = d, s, t;  diffuse if xi < P_d, specular
    if xi < P_d + P_s, refracted if xi < P_d + P_s + P_t, absorbed otherwise,

and a survivor carries ``Phi * rho_x / P_x``, so that the expected power leaving the
surface is exactly ``rho * Phi``: Russian roulette keeps the estimate unbiased while the
number of photons, not their power, goes down.

At every hit on a surface with a diffuse part, before the roulette, the photon is cached
with the power that arrived (:func:`store.cache_photons`, 1C), the bounces before it (0:
from the light) and its path type: ``DIRECT`` (L D), ``CAUSTIC`` (L S+ D, every bounce
specular) or ``INDIRECT``. :class:`scatter_log.PassLog` keeps the records in photon order
and counts the outcomes: bookkeeping, handed out written.

Smooth normals: a diffuse bounce is cosine-weighted about the *shading* normal, turned
back above the facet where it would go through it (:func:`support.sampling.diffuse_bounce`),
and carries ``Phi rho_d / P_d`` without the adjoint factor ``|w_o.n_s| |w_i.n_g| /
(|w_o.n_g| |w_i.n_s|)`` of Veach's thesis (1997, section 5.3): power is conserved exactly
(a closed smooth-normal room stores ``Phi / (1 - rho)``, ``photonmap/checks/scatter.py``),
and the density differs from the exact adjoint's by terms of the order of the angle
between n_s and n_g. A bounce cap ends the paths still alive after
``max_bounces`` hits and reports the power they carried (:attr:`ScatterStats.cut_power`).
Random numbers, per bounce: one per photon (roulette), two per diffuse survivor, one per
refracted one, two per glossy one, from the generator passed in (a chunk's, :mod:`passes`).

Beyond the lecture: the slides' three outcomes are four here, "reflected" being diffuse
(P_d) or specular (P_s), and five on a glossy lobe (MTL ``Ks`` with ``Ns``: P_g after
P_d, P_s and P_t, :mod:`photonmap.glossy_passes`); the probabilities are Jensen's, for RGB
power; a survivor's power is scaled by rho / P, which the slides leave out; and the
bounce cap is this code's.
"""

from dataclasses import dataclass

import numpy as np

from .glossy_passes import photon_glossy_bounce, roulette_with_glossy
from .scatter_log import (ABSORBED, DIFFUSE, ESCAPED, GLOSSY, REFRACTED, SPECULAR, PassLog,
                          ScatterStats, Survivors, group_survivors)
from .scene.texture import diffuse_reflectance
from .specular import dielectric_interface, mirror_direction
from .store import PhotonRecords, cache_photons
from .support.sampling import channel_max, diffuse_bounce, take
from .support.trace import offset_origin

DIRECT, CAUSTIC, INDIRECT = range(3)        # path types of a stored photon
PATH_NAMES = {DIRECT: "direct (L D)", CAUSTIC: "caustic (L S+ D)",
              INDIRECT: "indirect (L ..D D)"}
DEFAULT_MAX_BOUNCES = 256
# What happens at a hit, where the power went, and the pass's records in photon order:
# bookkeeping in photonmap/scatter_log.py, named here too
__all__ = ["DIFFUSE", "SPECULAR", "REFRACTED", "GLOSSY", "ABSORBED", "ESCAPED", "DIRECT",
           "CAUSTIC", "INDIRECT", "PassLog", "PhotonRecords", "ScatterStats", "Survivors",
           "group_survivors", "roulette_probabilities", "roulette", "survivor_power",
           "Flight", "trace_photons", "scatter_survivors", "dielectric_bounce"]


# Russian roulette: diffuse, specular, refracted or absorbed

# Assignment 1B.1
def roulette_probabilities(power, diffuse, specular, transmission):
    """Jensen's P_d, P_s, P_t for RGB power: P_x = max(rho_x * Phi) / max(Phi).

    Parameters
    ----------
    power : (n, 3) float64, the arriving flux Phi
    diffuse, specular, transmission : (n, 3) float64, rho_d, rho_s, rho_t at each hit; or
        None for a part no surface of the scene has (its P is 0, with nothing to compute)

    Returns
    -------
    p_d, p_s, p_t : (n,) float64 with p_d + p_s + p_t <= 1: where the maxima fall in
        different channels (rho_d = (1, 0, 0), rho_s = (0, 1, 0) under white power give
        1 + 1) the three are scaled down together; Phi * rho / P stays unbiased
    """
    peak = channel_max(power)
    safe_peak = np.where(peak > 0.0, peak, 1.0)

    def share(reflectance):
        if reflectance is None:
            return np.zeros(len(power))
        return channel_max(reflectance * power) / safe_peak

    p_d = share(diffuse)
    p_s = share(specular)
    p_t = share(transmission)
    total = np.maximum(p_d + p_s + p_t, 1.0)
    return p_d / total, p_s / total, p_t / total


# Assignment 1B.2
def roulette(p_d, p_s, p_t, xi, p_g=0.0):
    """The outcome of each hit (n,) uint8 for uniform xi (n,): DIFFUSE where xi < p_d,
    SPECULAR where xi < p_d + p_s, REFRACTED where xi < p_d + p_s + p_t, GLOSSY where
    xi < p_d + p_s + p_t + p_g (beyond the lecture: photonmap/glossy_passes.py), else
    ABSORBED."""
    p_ds = p_d + p_s
    outcome = (xi >= p_d).astype(np.uint8)
    outcome += xi >= p_ds
    outcome += xi >= p_ds + p_t
    outcome += xi >= p_ds + p_t + p_g
    return outcome


# Assignment 1B.3
def survivor_power(power, reflectance, probability):
    """Phi * rho / P for the photons that survived an outcome of probability P > 0."""
    return power * reflectance / np.where(probability > 0.0, probability, 1.0)[:, None]


# The photon pass: bounce by bounce, every photon in flight at once

@dataclass(frozen=True)
class Flight:
    """The photons still in flight, about to be traced."""

    origin: np.ndarray           # (n, 3) float64, the rays to trace
    direction: np.ndarray        # (n, 3) float64, unit
    power: np.ndarray            # (n, 3) float64 [W]
    path: np.ndarray             # (n,) uint8, DIRECT, CAUSTIC or INDIRECT so far
    photon: np.ndarray           # (n,) int64, its row in the emitted ``photons``

    def __len__(self):
        return len(self.photon)

    def select(self, keep):
        """The photons where ``keep`` (n,) bool is true."""
        rows = np.flatnonzero(keep)
        return Flight(take(self.origin, rows), take(self.direction, rows),
                      take(self.power, rows), np.take(self.path, rows),
                      np.take(self.photon, rows))


# Assignment 1B.6
def trace_photons(scene, tracer, photons, *, rng, max_bounces=DEFAULT_MAX_BOUNCES):
    """Scatter photons through the scene until each is absorbed or escapes.

    Parameters
    ----------
    scene : Scene
    tracer : trace.RayTracer over the same scene
    photons : emit.Photons, as they leave the lights
    rng : numpy.random.Generator
    max_bounces : int, the bounce cap; the power it cuts is reported

    Returns
    -------
    records : PhotonRecords, one row per diffuse hit, sorted by photon, then by bounce
    stats : ScatterStats
    """
    # rho_d, rho_s, rho_t of each material; a part no material has is left out (P = 0)
    parts = [table if np.any(table > 0.0) else None
             for table in (scene.diffuse, scene.specular, scene.transmission)]
    glossy = scene.glossy if scene.has_glossy else None     # rho_g (beyond the lecture)
    flight = Flight(photons.position, photons.direction, photons.power,
                    np.full(len(photons), DIRECT, dtype=np.uint8),
                    np.arange(len(photons), dtype=np.int64))
    log = PassLog()
    for bounce in range(max_bounces):
        if len(flight) == 0:
            break
        hits = tracer.intersect(flight.origin, flight.direction)
        material = np.where(hits.hit, hits.material, 0)
        facing = hits.facing(flight.direction)           # (shading, geometric) normals

        # A record at every hit on a surface with a diffuse part, before the roulette (1C)
        cached, records = cache_photons(hits, facing, flight.direction, flight.power,
                                        flight.path, bounce, scene.is_diffuse)
        log.add(records, np.take(flight.photon, cached))

        # Russian roulette: absorbed, reflected or refracted (or escaped: no hit); rho_d
        # is the texture's where the photon landed on one
        rho_d = None if parts[0] is None else diffuse_reflectance(scene, hits, material)
        rho_s = None if parts[1] is None else take(parts[1], material)
        rho_t = None if parts[2] is None else take(parts[2], material)
        probabilities = roulette_probabilities(flight.power, rho_d, rho_s, rho_t)
        if glossy is None:
            probabilities += (np.zeros(len(flight)),)
        else:                                   # P_g after P_d, P_s and P_t
            probabilities = roulette_with_glossy(*probabilities, flight.power,
                                                 take(glossy, material))
        outcome = roulette(*probabilities[:3], rng.random(len(flight)), probabilities[3])
        outcome[~hits.hit] = ESCAPED
        log.count(outcome, flight.power, bounce)
        flight = scatter_survivors(scene, tracer, hits, facing, material, flight, outcome,
                                   probabilities, rng=rng)
    return log.records(), log.stats(photons, flight, max_bounces)


# Assignment 1B.5
def scatter_survivors(scene, tracer, hits, facing, material, flight, outcome, probabilities,
                      *, rng):
    """The photons that go on (a :class:`Flight`): their new direction, power and path,
    leaving the hit.

    The survivors come grouped by outcome (:func:`group_survivors`), so that the diffuse,
    the specular and the refracted ones are each one slice of the arrays. A diffuse
    bounce leaves about the ``facing`` normals (shading, geometric: turned to the side the
    photon came from); a mirror or a dielectric turns the hit's own normals. Random
    numbers: two per diffuse survivor, then one per refracted one, then two per glossy
    one.
    """
    survivors = group_survivors(scene, hits, material, outcome, probabilities)
    order = survivors.order
    # the hit points become the new rays' origins, moved off the surface lobe by lobe
    origin = take(hits.position, order)
    leaving = np.empty_like(origin)
    # Diffuse: a cosine-weighted direction about the shading normal, on the arriving side,
    # leaving from that side of the facet (the bounce keeps w . n_g >= 0)
    k = survivors.lobes[DIFFUSE]
    shading = take(facing[0], order[k])
    geometric = take(facing[1], order[k])
    leaving[k] = diffuse_bounce(shading, geometric, rng.random((len(geometric), 2)))
    origin[k] += tracer.epsilon * geometric       # the step off the surface, epsilon n_g
    # Specular and refracted: a mirror (about the smooth normal, kept above the surface),
    # or a dielectric that reflects or refracts by the Fresnel equations
    for lobe in (SPECULAR, REFRACTED):
        k = survivors.lobes[lobe]
        if k.stop == k.start:
            continue
        arriving = take(flight.direction, order[k])
        shading = take(hits.shading_normal, order[k])
        geometric = take(hits.geometric_normal, order[k])
        if lobe == SPECULAR:
            leaving[k] = mirror_direction(arriving, shading, geometric)
        else:
            ior = np.take(scene.ior, survivors.material[k])
            leaving[k] = dielectric_bounce(arriving, shading, geometric, ior,
                                           rng.random(len(arriving)))
        origin[k] = offset_origin(origin[k], geometric, leaving[k], tracer.epsilon)
    k = survivors.lobes[GLOSSY]
    if k.stop > k.start:        # beyond the lecture: a sample of the lobe, f cos / pdf
        leaving[k], origin[k], lobe_weight = photon_glossy_bounce(
            scene, tracer, origin[k], take(flight.direction, order[k]),
            take(facing[0], order[k]), take(facing[1], order[k]), survivors.material[k],
            rng=rng)
        survivors.reflectance[k] *= lobe_weight[:, None]
    # The path type of the photons that go on: a diffuse bounce makes it INDIRECT (a
    # glossy one counts as specular: glossy_passes.py says why)
    path = np.take(flight.path, order)
    d = survivors.lobes[DIFFUSE].stop
    path[:d] = INDIRECT
    path[d:] = np.where(path[d:] == INDIRECT, INDIRECT, CAUSTIC)
    power = survivor_power(take(flight.power, order), survivors.reflectance,
                           survivors.probability)
    flight = Flight(origin, leaving, power, path, np.take(flight.photon, order))
    if k.stop == k.start:
        return flight
    return flight.select(channel_max(power) > 0.0)


# Assignment 1B.4
def dielectric_bounce(direction, shading_normal, geometric_normal, ior, u):
    """Reflected with probability F (Fresnel), refracted otherwise (Snell's law).

    ``ior`` (n,) is the index of the material; a ray arriving from the back of the surface
    (along the outward geometric normal) is leaving the material, so eta = 1 / ior for it
    (:func:`specular.dielectric_interface`). ``u`` (n,) uniform in [0, 1) chooses: reflected
    where u < F. The photon's power does not change: choosing with probability F is
    itself the Fresnel weight, and flux takes no 1/eta^2 (that is radiance's).
    """
    reflected, refracted, fresnel, _ = dielectric_interface(direction, shading_normal,
                                                            geometric_normal, ior)
    return np.where((u < fresnel)[:, None], reflected, refracted)
