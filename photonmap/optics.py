"""Optics of smooth surfaces: mirror reflection, Snell refraction, Fresnel, total internal
reflection. Pure functions of (n, 3) arrays, no randomness.

Conventions: ``direction`` is the direction of travel (towards the surface), ``normal``
is a unit normal on the side the ray comes from (``dot(direction, normal) < 0``), and
``eta = n_inside / n_outside`` is the ratio of indices across the surface, seen from the
side the ray comes from (``eta_t / eta_i``).

- Reflection: ``r = d - 2 (d . n) n``.
- Snell: ``sin(theta_t) = sin(theta_i) / eta``; the refracted direction is
  ``t = d / eta + (cos_i / eta - cos_t) n``, with ``cos_t = sqrt(1 - sin^2(theta_t))``.
- Fresnel for unpolarised light: ``F = (r_s^2 + r_p^2) / 2`` with
  ``r_s = (cos_i - eta cos_t) / (cos_i + eta cos_t)`` and
  ``r_p = (eta cos_i - cos_t) / (eta cos_i + cos_t)``; ``F = 1`` past the critical angle
  (total internal reflection, ``sin(theta_t) >= 1``).

Flux and radiance (the asymmetry of refraction): a photon carries flux, which crossing a
surface does not change, so the photon pass refracts photons with their power as it is
and applies no factor. Radiance is flux per area per solid angle, and the solid angle
narrows by ``1/eta^2`` on entering a denser medium, so radiance does change:
``L_t = (eta_t / eta_i)^2 (1 - F) L_i``. An eye ray carries radiance backwards, from the
side ``t`` to the side ``i``, so the renderer multiplies what it gathers through a refraction
by ``(1 - F) / eta^2`` with ``eta = n_t / n_i`` of the eye ray's own crossing (see
:func:`radiance_scale`). The photon side of the factor is 1; only the radiance side has it.
"""

import numpy as np

from .sampling import dot


def reflect(direction, normal):
    """Mirror reflection of (n, 3) directions about (n, 3) unit normals."""
    return direction - 2.0 * dot(direction, normal)[:, None] * normal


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


def facing(normal, direction):
    """The normal flipped to the side ``direction`` comes from: dot(direction, n) <= 0."""
    return np.where((dot(direction, normal) > 0.0)[:, None], -normal, normal)
