"""2C, the radiance estimate: what the photons near a point P say about its light.

The lecture, step 2C: *"Compute radiant illumination by summing the contribution along the
eye ray of all photons within a sphere of radius r of P."* Each photon's contribution is
its power dPhi_p, weighted by the BRDF, and the sum is divided by the area of the disc the
sphere cuts from the surface, pi r^2 (Jensen's radiance estimate):

    L_r(x, w) ~ 1/(pi r^2) * sum_p f_r(x, w_p, w) * dPhi_p

For a diffuse surface f_r = rho_d / pi is constant, so the sum is the irradiance estimate
``E(x) ~ sum_p dPhi_p / (pi r^2)`` [W/m^2] times ``rho_d / pi``.

- Where no photon is found the estimate is 0, not NaN.
- The disc has area pi r^2 wherever it lies, so within r of an edge or a corner, where
  part of the disc is off the surface and holds no photon, the estimate is biased low
  (``tests/test_stability.py`` measures it: half the light at a straight edge).

The filters. Each weights a photon by its distance d_p from x; each is normalised so that
its weights integrate to pi r^2 over the disc, so that a uniform density gives the same
estimate under every filter:

- ``box``: w = 1;
- ``cone`` (Jensen's): ``w = (1 - d_p / (k_c r)) / (1 - 2 / (3 k_c))``, k_c = 1;
- ``gaussian``: Jensen's Gaussian filter (after Pavicic, 1990),
  ``w = alpha * [1 - (1 - exp(-beta d_p^2 / (2 r^2))) / (1 - exp(-beta))]``, with his
  beta = 1.953 but not his alpha = 0.918. Here alpha = 1 / GAUSS_NORM = 1.7283, where
  GAUSS_NORM = 0.57860 is the bracket's mean over the disc, in closed form (u = (d/r)^2):
  ``int_0^1 [1 - (1 - exp(-beta u / 2)) / (1 - exp(-beta))] du
  = 1 - (1 - (2 / beta) (1 - exp(-beta / 2))) / (1 - exp(-beta))``.
  With alpha = 0.918 the weights integrate to 0.918 * 0.57860 = 0.531 of pi r^2, so an
  estimate divided by pi r^2, as this one is, would read a uniform density 47% low.

Beyond the lecture: the slides sum "all photons within a sphere of radius r of P", a
sphere of a given radius. This code takes the sphere of the k nearest photons (r is the
distance to the k-th, as Jensen does) but no larger than ``max_radius``; where fewer than k
photons lie within ``max_radius``, r is ``max_radius`` itself, since that is the disc that
was searched. The sum takes the photons *within* the sphere, as the slide says: the k-th
photon, which sets r, lies on it and is left out. Jensen's estimate counts it, and then
reads a uniform density lambda as lambda k / (k - 1) (the area out to the k-th of photons
spread at random has E[1 / A] = lambda / (k - 1)): 1% high at k = 100, 11% at k = 10.
With the k-th left out, k - 1 photons lie uniformly inside the disc, and every filter
reads lambda. A photon counts only if its surface normal agrees with the query's
(``n_p . n >= normal_cos``), so that photons on the other side of a thin wall, or on the
other wall of a corner, do not leak into this surface: a test the slides do not have.
Nor do they have the cone and Gaussian filters, or final gathering
(:mod:`photonmap.finalgather`), which looks the map up one bounce away from P instead of
at P.
"""

import numpy as np

QUERY_BATCH = 1 << 15          # query points per kd-tree call: bounds the memory of k results
FILTERS = ("box", "cone", "gaussian")
CONE_K = 1.0                   # Jensen's cone filter constant k_c
GAUSS_BETA = 1.953             # Jensen's (Pavicic's) beta
# The Gaussian bracket's mean over the unit disc (u = (d / r)^2), in closed form:
# int_0^1 [1 - (1 - exp(-beta u / 2)) / (1 - exp(-beta))] du = 0.57860
GAUSS_NORM = 1.0 - (1.0 - 2.0 / GAUSS_BETA * (1.0 - np.exp(-GAUSS_BETA / 2.0))) / (
    1.0 - np.exp(-GAUSS_BETA))
GAUSS_ALPHA = 1.0 / GAUSS_NORM  # 1.7283, where Jensen has 0.918 (see the module docstring)
DEFAULT_NORMAL_COS = 0.9       # photons whose normal is within ~26 degrees of the query's


# Assignment 2C.1
def filter_weights(distance, radius, kind):
    """Weight w_p of a photon at ``distance`` (n, k) in a disc of ``radius`` (n, 1).

    The weights are normalised so that a uniform photon density gives the same estimate
    under every filter.
    """
    if kind == "box":
        return np.ones_like(distance)
    if kind == "cone":
        return (1.0 - distance / (CONE_K * radius)) / (1.0 - 2.0 / (3.0 * CONE_K))
    if kind == "gaussian":
        falloff = 1.0 - np.exp(-GAUSS_BETA * distance**2 / (2.0 * radius**2))
        return GAUSS_ALPHA * (1.0 - falloff / (1.0 - np.exp(-GAUSS_BETA)))
    raise ValueError(f"unknown filter {kind!r}: choose one of {', '.join(FILTERS)}")


# Assignment 2C.2
def irradiance_estimate(photon_map, position, normal, *, k, max_radius, filter="box",
                        normal_cos=DEFAULT_NORMAL_COS, workers=-1):
    """Photon flux density E(x) ~ sum_p w_p dPhi_p / (pi r^2) at arrays of points.

    The photons are the k nearest within ``max_radius`` (the map's look-up,
    :meth:`store.PhotonMap.nearest`); r is the distance to the k-th, or ``max_radius``
    where fewer were found, and the photons summed are those within r: the k-th, on the
    sphere, is left out.

    Parameters
    ----------
    photon_map : store.PhotonMap
    position : (n, 3) float64, query points x [m]
    normal : (n, 3) float64, unit normals at x, on the side the light is wanted from
    k : int, photons per estimate
    max_radius : float, the largest search radius [m]
    filter : "box", "cone" or "gaussian"
    normal_cos : float, least n_p . n for a photon to count
    workers : int, threads for the kd-tree (-1: all cores)

    Returns
    -------
    irradiance : (n, 3) float64 [W/m^2]; 0 where no photon is found
    radius : (n,) float64, the radius r used [m]
    """
    n = len(position)
    irradiance = np.zeros((n, 3))
    radius = np.full(n, float(max_radius))
    if n == 0 or len(photon_map) == 0 or k <= 0:
        return irradiance, radius
    filter_weights(np.zeros((1, 1)), np.ones((1, 1)), filter)     # an unknown filter fails now
    fewer_than_k = k > len(photon_map)      # then no disc can hold k photons
    k = int(min(k, len(photon_map)))
    photon_power = photon_map.power
    floor = 1e-4 * float(max_radius)      # photons piled at one point: no division by 0

    for start in range(0, n, QUERY_BATCH):
        stop = min(start + QUERY_BATCH, n)
        distance, index = photon_map.nearest(position[start:stop], k, max_radius,
                                             workers=workers)
        found = index < len(photon_map)                           # (b, k)
        safe = np.where(found, index, 0)
        # The disc: out to the k-th photon, or the whole max_radius if fewer were found
        from_kth = found[:, -1] & (not fewer_than_k)
        r = np.where(from_kth, distance[:, -1], max_radius)
        r = np.maximum(r, floor)
        # Within the sphere: the k-th photon, where it sets r, lies on it and is left out
        inside = found.copy()
        inside[:, -1] &= ~(from_kth & (distance[:, -1] >= floor))
        # The normal test keeps photons from leaking through walls and corners
        agree = np.einsum("bkj,bj->bk", photon_map.normal_of(safe), normal[start:stop])
        counts = inside & (agree >= normal_cos)
        weight = np.where(counts, filter_weights(np.where(found, distance, 0.0), r[:, None],
                                                 filter), 0.0)
        flux = np.einsum("bk,bkj->bj", weight, photon_power[safe].astype(np.float64))
        irradiance[start:stop] = flux / (np.pi * r * r)[:, None]
        radius[start:stop] = r
    return irradiance, radius


# Assignment 2C.3
def radiance_estimate(photon_map, position, normal, reflectance, *, k, max_radius,
                      filter="box", normal_cos=DEFAULT_NORMAL_COS, workers=-1):
    """Reflected radiance of a diffuse surface from the photon map.

    ``L_r(x) ~ (rho_d / pi) * sum_p w_p dPhi_p / (pi r^2)``; ``reflectance`` (n, 3) is rho_d.
    The other parameters are those of :func:`irradiance_estimate`.

    Returns
    -------
    (n, 3) float64 [W / (m^2 sr)]
    """
    irradiance, _ = irradiance_estimate(photon_map, position, normal, k=k,
                                        max_radius=max_radius, filter=filter,
                                        normal_cos=normal_cos, workers=workers)
    return reflectance / np.pi * irradiance
