"""Step 2B, specular by the ray tracer: eye rays follow mirrors and glass.

The lecture (2B): *"For each first contact point P use the ray tracer for specular but
compute diffuse from the photon map and do away with ambient completely."*

At a mirror or a glass surface an eye ray splits into its reflected and its refracted ray
(:func:`support.optics.specular_branches`), each carrying the eye ray's weight times

    w_r = rho_s + rho_t F,        w_t = rho_t (1 - F) / eta^2

with F the Fresnel reflectance and eta the ratio of the indices; the 1/eta^2 is radiance's
(eye rays carry radiance; photons carry flux and take no such factor). A surface with a
diffuse part is shaded there *and* followed for its specular part.

Beyond the lecture, two ways to keep the number of rays bounded, both unbiased:

- an eye ray splits into both branches only at its first ``SPLIT_DEPTH`` specular
  bounces (:func:`split_rays`); deeper, one branch goes on (:func:`one_branch_rays`),
  the reflected one with probability ``P_r = max(w_r) / (max(w_r) + max(eta^2 w_t))``,
  its weight divided by that probability: the branches' shares of the flux,
  ``rho_s + rho_t F`` and ``rho_t (1 - F)`` (:func:`support.optics.choose_branch`), not
  of the radiance weights, whose 1/eta^2 (16 for a ray leaving glass of n = 4) has
  nothing to do with where the light goes and would make rare rays very heavy
  (``tests/test_stability.py`` holds a white furnace with such glass to its closed form).
  So an eye ray makes at most 2^SPLIT_DEPTH = 8 rays at any depth, and at most
  ``1 + 2 + 4 + 8 (max_depth - 2)`` in all (71 at max_depth 10), where splitting at
  every bounce could make 2^max_depth at the last. The first three bounces, where nearly
  all of the light through glass is, are followed exactly;
- a branch whose weight falls below ``ROULETTE_WEIGHT`` goes on only with probability
  weight / ROULETTE_WEIGHT, its weight divided by that probability (Russian roulette).
"""

import numpy as np

from .support.optics import choose_branch, specular_branches

ROULETTE_WEIGHT = 0.01      # eye-ray branches lighter than this play Russian roulette
SPLIT_DEPTH = 3             # specular bounces at which an eye ray follows both branches


def split_rays(scene, tracer, hits, direction, weight, *, rng):
    """The reflected and the refracted ray of each hit on a mirror or glass.

    Parameters
    ----------
    scene : Scene
    tracer : support.trace.RayTracer
    hits : support.trace.Hits, where the eye rays hit (n)
    direction : (n, 3) float64, the eye rays' directions
    weight : (n, 3) float64, their throughput
    rng : numpy.random.Generator

    Returns
    -------
    origin, direction : (m, 3) float64, the new rays
    weight : (m, 3) float64, their throughput
    parent : (m,) int64, the eye ray (index into ``hits``) each new ray leaves from
    """
    shiny, hits, reflected, w_r, refracted, w_t, _ = branches(scene, hits, direction)
    weight = weight[shiny]
    new_direction = np.concatenate([reflected, refracted])
    new_weight = np.concatenate([weight * w_r, weight * w_t])
    branch = np.concatenate([np.arange(len(hits))] * 2)     # the hit each branch leaves
    keep = roulette_survivors(new_weight, rng=rng)
    branch = branch[keep]
    new_direction = new_direction[keep]
    return (tracer.leave(hits.select(branch), new_direction), new_direction,
            new_weight[keep], shiny[branch])


def one_branch_rays(scene, tracer, hits, direction, weight, *, rng):
    """One ray for each hit on a mirror or glass: the reflected or the refracted one.

    :func:`choose_one_branch`, then Russian roulette on the faint rays. Parameters and
    returns are those of :func:`split_rays`.
    """
    shiny, hits, new_direction, new_weight = choose_one_branch(scene, hits, direction,
                                                               weight, rng=rng)
    keep = roulette_survivors(new_weight, rng=rng)
    hits = hits.select(keep)
    new_direction = new_direction[keep]
    return (tracer.leave(hits, new_direction), new_direction, new_weight[keep],
            shiny[keep])


def choose_one_branch(scene, hits, direction, weight, *, rng):
    """The branch each hit on a mirror or glass goes on along, and its weight.

    The reflected branch is taken with probability
    P_r = max(w_r) / (max(w_r) + max(eta^2 w_t)), by the branches' shares of the flux
    (:func:`support.optics.choose_branch`), the refracted one otherwise, and the weight
    of the one taken is divided by its probability. The eye rays' deeper bounces and the
    gather rays of final gathering both go on this way.

    Parameters
    ----------
    scene : Scene
    hits : support.trace.Hits, where the rays hit (n)
    direction : (n, 3) float64, the rays' directions
    weight : (n, 3) float64, their throughput
    rng : numpy.random.Generator

    Returns
    -------
    shiny : (m,) int64, the rays (indices into ``hits``) that go on
    hits : support.trace.Hits, their hits (m)
    new_direction : (m, 3) float64
    new_weight : (m, 3) float64
    """
    shiny, hits, reflected, w_r, refracted, w_t, eta = branches(scene, hits, direction)
    alive = np.flatnonzero(np.maximum(w_r, w_t).max(axis=1) > 0.0)
    shiny = shiny[alive]
    hits = hits.select(alive)
    take_reflected, probability = choose_branch(w_r[alive], w_t[alive], eta[alive],
                                                rng.random(len(alive)))
    take_reflected = take_reflected[:, None]
    new_direction = np.where(take_reflected, reflected[alive], refracted[alive])
    new_weight = (weight[shiny] * np.where(take_reflected, w_r[alive], w_t[alive])
                  / probability[:, None])
    return shiny, hits, new_direction, new_weight


def branches(scene, hits, direction):
    """The hits on mirrors and glass (their indices ``shiny`` and :class:`Hits`) and their
    two branches: reflected (m, 3), w_r (m, 3), refracted (m, 3), w_t (m, 3), and the
    refraction's eta (m,)."""
    shiny = np.flatnonzero(np.take(scene.is_specular, hits.material))
    hits = hits.select(shiny)
    material = hits.material
    return (shiny, hits) + specular_branches(
        direction[shiny], hits.shading_normal, hits.geometric_normal,
        scene.specular[material], scene.transmission[material], scene.ior[material])


def roulette_survivors(weight, *, rng):
    """Russian roulette on faint branches; the survivors' ``weight`` (m, 3) is divided, in
    place, by their survival probability. Returns the indices of the survivors."""
    strength = weight.max(axis=1)
    faint = strength < ROULETTE_WEIGHT
    survive = strength > 0
    if np.any(faint):
        p = strength[faint] / ROULETTE_WEIGHT
        survive[faint] &= rng.random(int(faint.sum())) < p
        weight[faint] /= np.where(p > 0, p, 1.0)[:, None]
    return np.flatnonzero(survive)
