"""Step 2B, specular by the ray tracer: mirrors and glass, for eye rays and for photons.

The lecture (2B): *"For each first contact point P use the ray tracer for specular but
compute diffuse from the photon map and do away with ambient completely."* Where an eye
ray meets a mirror or glass, the ray tracer follows it on; the photon pass (1B) bends its
photons with the same optics (:func:`mirror_direction`, :func:`dielectric_interface`).

Conventions: ``direction`` is the direction of travel (towards the surface), ``normal``
is a unit normal on the side the ray comes from (``dot(direction, normal) < 0``), and
``eta = n_t / n_i`` is the ratio of indices across the surface, seen from the side the
ray comes from.

- Mirror reflection: ``r = d - 2 (d . n) n``.
- Snell's law, ``n_i sin(theta_i) = n_t sin(theta_t)``: ``sin(theta_t) = sin(theta_i) /
  eta``, and the refracted direction is ``t = d / eta + (cos_i / eta - cos_t) n``, with
  ``cos_t = sqrt(1 - sin^2(theta_t))``.
- Fresnel for unpolarised light: ``F = (r_s^2 + r_p^2) / 2`` with
  ``r_s = (cos_i - eta cos_t) / (cos_i + eta cos_t)`` and
  ``r_p = (eta cos_i - cos_t) / (eta cos_i + cos_t)``; ``F = 1`` past the critical angle
  (total internal reflection, ``sin(theta_t) >= 1``).

At a mirror or a glass surface an eye ray splits into its reflected and its refracted ray
(:func:`specular_branches`), each carrying the eye ray's weight times

    w_r = rho_s + rho_t F,        w_t = rho_t (1 - F) / eta^2

A surface with a diffuse part is shaded there *and* followed for its specular part.

Flux and radiance (the asymmetry of refraction): a photon carries flux, which crossing a
surface does not change, so the photon pass refracts photons with their power as it is
and applies no factor. Radiance is flux per projected area per solid angle, and the
projected solid angle narrows by ``1/eta^2`` on entering a denser medium
(``n_i^2 cos_i dw_i = n_t^2 cos_t dw_t``), so radiance does change:
``L_t = (eta_t / eta_i)^2 (1 - F) L_i``. An eye ray carries radiance backwards, from the
side ``t`` to the side ``i``, so the renderer multiplies what it gathers through a refraction
by ``(1 - F) / eta^2`` with ``eta = n_t / n_i`` of the eye ray's own crossing (see
:func:`radiance_scale`). The photon side of the factor is 1; only the radiance side has it.

Beyond the lecture: the slides say to "use the ray tracer for specular"; how the light
divides at glass (Fresnel), the radiance weights, smooth (interpolated) normals, and two
ways to keep the number of rays bounded, both unbiased, are this code's:

- an eye ray splits into both branches only at its first ``SPLIT_DEPTH`` specular
  bounces (:func:`split_rays`); deeper, one branch goes on (:func:`one_branch_rays`),
  the reflected one with probability ``P_r = max(w_r) / (max(w_r) + max(eta^2 w_t))``,
  its weight divided by that probability: the branches' shares of the flux,
  ``rho_s + rho_t F`` and ``rho_t (1 - F)`` (:func:`choose_branch`), not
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

from .support.geometry import facing
from .support.sampling import dot

ROULETTE_WEIGHT = 0.01      # eye-ray branches lighter than this play Russian roulette
SPLIT_DEPTH = 3             # specular bounces at which an eye ray follows both branches


# Optics of smooth surfaces: pure functions of (n, 3) arrays, no randomness


# Assignment 2B.1
def reflect(direction, normal):
    """Mirror reflection of (n, 3) directions about (n, 3) unit normals."""
    return direction - 2.0 * dot(direction, normal)[:, None] * normal


# Assignment 2B.3
def fresnel_dielectric(cos_incident, eta):
    """Unpolarised Fresnel reflectance F of a smooth dielectric.

    Parameters
    ----------
    cos_incident : (n,) float64, cos(theta_i) >= 0 on the side the light comes from
    eta : (n,) or float, n_t / n_i

    Returns
    -------
    (n,) float64 in [0, 1]; 1 under total internal reflection
    """
    cos_i = np.clip(cos_incident, 0.0, 1.0)
    eta = np.broadcast_to(np.asarray(eta, dtype=np.float64), cos_i.shape)
    sin2_t = (1.0 - cos_i * cos_i) / (eta * eta)
    total = sin2_t >= 1.0
    cos_t = np.sqrt(np.maximum(0.0, 1.0 - sin2_t))
    denominator_s = cos_i + eta * cos_t
    denominator_p = eta * cos_i + cos_t
    r_s = np.divide(cos_i - eta * cos_t, denominator_s,
                    out=np.ones_like(cos_i), where=denominator_s > 0)
    r_p = np.divide(eta * cos_i - cos_t, denominator_p,
                    out=np.ones_like(cos_i), where=denominator_p > 0)
    return np.where(total, 1.0, 0.5 * (r_s * r_s + r_p * r_p))


# Assignment 2B.2
def refract(direction, normal, eta):
    """Snell refraction of (n, 3) directions through a surface with unit normals (n, 3).

    ``normal`` faces the incoming ray and ``eta = n_t / n_i``.

    Returns
    -------
    refracted : (n, 3) float64, unit directions (the mirror direction where total
        internal reflection happens)
    total_internal : (n,) bool
    """
    eta = np.broadcast_to(np.asarray(eta, dtype=np.float64), (len(direction),))
    cos_i = np.clip(-dot(direction, normal), 0.0, 1.0)
    sin2_t = (1.0 - cos_i * cos_i) / (eta * eta)
    total = sin2_t >= 1.0
    cos_t = np.sqrt(np.maximum(0.0, 1.0 - sin2_t))
    refracted = (direction / eta[:, None]
                 + (cos_i / eta - cos_t)[:, None] * normal)
    refracted = np.where(total[:, None], reflect(direction, normal), refracted)
    length = np.sqrt(dot(refracted, refracted))
    return refracted / length[:, None], total


def radiance_scale(eta):
    """The factor 1/eta^2 an eye ray's radiance takes through one refraction (eta = n_t/n_i).

    Photons carry flux and take no such factor.
    """
    return 1.0 / (np.asarray(eta, dtype=np.float64) ** 2)


# Smooth surfaces with interpolated normals: both passes use these two

def mirror_direction(direction, shading_normal, geometric_normal):
    """Mirror reflection about the shading normal, kept on the side the ray came from.

    With interpolated (smooth) normals a grazing ray can reflect about the shading normal
    into the surface; there the geometric normal is used instead.

    Parameters
    ----------
    direction : (n, 3) float64, unit directions of travel
    shading_normal, geometric_normal : (n, 3) float64, unit normals, either side

    Returns
    -------
    (n, 3) float64, unit reflected directions
    """
    geometric = facing(geometric_normal, direction)
    shading = np.where((dot(shading_normal, geometric) < 0.0)[:, None], -shading_normal,
                       shading_normal)
    reflected = reflect(direction, shading)
    below = dot(reflected, geometric) < 0.0
    reflected[below] = reflect(direction[below], geometric[below])
    return reflected


def dielectric_interface(direction, shading_normal, geometric_normal, ior):
    """What a ray meets at the smooth surface of a dielectric of index ``ior``.

    Whether the ray enters or leaves the material is decided by the geometric normal,
    which points out of the material (triangles are wound outward): a ray against it
    enters, ``eta = ior / 1``; a ray along it leaves, ``eta = 1 / ior``. The directions
    are computed about the shading normal turned to the ray's side; where a grazing ray
    meets the shading normal from behind (the smooth normal leans past the ray), about
    the geometric one, as :func:`mirror_direction` does: the surface it meets is the
    facet, and a cosine clipped to 0 there would be taken for total reflection even
    where nothing reflects (index 1).

    Parameters
    ----------
    direction : (n, 3) float64, unit directions of travel
    shading_normal, geometric_normal : (n, 3) float64, outward unit normals
    ior : (n,) float64, the material's index of refraction (the outside is 1)

    Returns
    -------
    reflected : (n, 3) float64, the mirror directions
    refracted : (n, 3) float64, Snell's directions (the mirror ones under total internal
        reflection)
    fresnel : (n,) float64, the reflectance F (1 under total internal reflection)
    eta : (n,) float64, n_t / n_i of this crossing; an eye ray's radiance takes
        ``(1 - F) / eta^2`` (:func:`radiance_scale`), a photon's flux ``1 - F`` (its
        probability)
    """
    entering = dot(direction, geometric_normal) < 0.0
    eta = np.where(entering, ior, 1.0 / ior)
    side = np.where(entering, 1.0, -1.0)[:, None]
    normal = side * shading_normal                       # towards the incoming ray
    behind = dot(direction, normal) >= 0.0               # the smooth normal leans past it
    normal = np.where(behind[:, None], side * geometric_normal, normal)
    fresnel = fresnel_dielectric(-dot(direction, normal), eta)
    refracted, _ = refract(direction, normal, eta)
    reflected = mirror_direction(direction, shading_normal, geometric_normal)
    return reflected, refracted, fresnel, eta


# The eye ray's side: radiance weights of the two branches

# Assignment 2B.4
def specular_branches(direction, shading_normal, geometric_normal, specular, transmission,
                      ior):
    """The two rays an eye ray becomes at a smooth surface, with their radiance weights.

    A mirror part rho_s and a dielectric part rho_t (Fresnel between reflection and
    refraction) share the reflected direction:

        reflected:  w_r = rho_s + rho_t F
        refracted:  w_t = rho_t (1 - F) / eta^2      (eta = n_t / n_i of the eye ray)

    The 1/eta^2 is radiance's (see the module docstring): the photon pass, which carries
    flux, never applies it.

    Parameters
    ----------
    direction : (n, 3) float64, unit directions of the eye rays
    shading_normal, geometric_normal : (n, 3) float64, outward unit normals
    specular, transmission : (n, 3) float64, rho_s and rho_t
    ior : (n,) float64, the material's index

    Returns
    -------
    reflected : (n, 3) float64, unit directions
    reflected_weight : (n, 3) float64
    refracted : (n, 3) float64, unit directions
    refracted_weight : (n, 3) float64, zero under total internal reflection
    eta : (n,) float64, n_t / n_i of the refracted ray
    """
    reflected, refracted, fresnel, eta = dielectric_interface(direction, shading_normal,
                                                              geometric_normal, ior)
    reflected_weight = specular + transmission * fresnel[:, None]
    refracted_weight = transmission * ((1.0 - fresnel) * radiance_scale(eta))[:, None]
    return reflected, reflected_weight, refracted, refracted_weight, eta


# Assignment 2B.5
def choose_branch(reflected_weight, refracted_weight, eta, u):
    """Which branch of :func:`specular_branches` a ray goes on along, where it follows one.

    The reflected one where ``u * (max(w_r) + max(eta^2 w_t)) < max(w_r)``: each with its
    share of the *flux*, rho_s + rho_t F against rho_t (1 - F), not of the radiance
    weights, whose 1/eta^2 (16 for a ray leaving glass of n = 4) has nothing to do with
    where the light goes and would make the internal reflection up to 16 times rarer and
    heavier at each bounce.

    Parameters
    ----------
    reflected_weight, refracted_weight : (n, 3) float64, w_r and w_t
    eta : (n,) float64, n_t / n_i of the refraction
    u : (n,) float64, uniform in [0, 1)

    Returns
    -------
    reflected : (n,) bool, the reflected branch is taken
    probability : (n,) float64, of the branch taken; 0 where neither carries anything
    """
    p_reflected = reflected_weight.max(axis=1)
    total = p_reflected + refracted_weight.max(axis=1) * eta ** 2
    reflected = u * total < p_reflected
    probability = (np.where(reflected, p_reflected, total - p_reflected)
                   / np.where(total > 0.0, total, 1.0))
    return reflected, probability


# Following the branches of eye rays


# Assignment 2B.6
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


# Assignment 2B.7
def choose_one_branch(scene, hits, direction, weight, *, rng):
    """The branch each hit on a mirror or glass goes on along, and its weight.

    The reflected branch is taken with probability
    P_r = max(w_r) / (max(w_r) + max(eta^2 w_t)), by the branches' shares of the flux
    (:func:`choose_branch`), the refracted one otherwise, and the weight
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
