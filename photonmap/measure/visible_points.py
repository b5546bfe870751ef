"""Progressive photon mapping's visible points: where a pass's eye rays meet a diffuse
surface, how much of the disc about each lies on that surface, and the photons in it;
:func:`pixel_task` does all three for a chunk of pixels, one task of a pass.

- **Visible points** (:func:`trace_visible_points`): one jittered eye ray per pixel
  (placed in it by :func:`pass_jitter`), through mirrors and glass, to its first diffuse
  point x; the eye path's weight times f_r = rho_d / pi is kept with it.
- **The disc's coverage** (:func:`disc_coverage`): the estimate divides the photons' flux
  within R of x by the disc's area pi R^2, as if the surface filled the disc. Within R of
  a corner, an edge or an object standing on the surface it does not: the photons on the
  other wall fail the normal test, beyond an edge or under a box there are none, and the
  estimate is dark there by up to half (at a straight edge) whatever R is. Only the
  width of that strip shrinks with R, so the image's squared bias falls no faster than R
  itself, R ~ passes^(-1/6) at alpha = 2/3. Here probe rays measure the area of the
  surface a photon could be counted on, the region the gather accepts, as a share f of
  pi R^2: for probe points p uniform on the disc in the tangent plane at x, a ray from
  SLAB R above p goes down through the slab the gather keeps (below) and must first hit
  a surface within R of x whose normal agrees with n (the photons' own test,
  ``n_p . n >= normal_cos``), and the way from SLAB R above x to SLAB R above p must be
  open. Beyond a wall or an edge there is no such surface. Under a box standing on the
  floor, or where a box's face goes on below the floor (``cornell``'s tall box stands
  1 cm deep in it), the surface is there but no photon reaches it, and the box's face or
  the floor stands in the way from x. (A surface behind a thin wall that does receive
  photons is left out too, while the gather counts its photons: next to such a wall the
  estimate is bright, in a strip as wide as R.) A landed probe counts 1 / |n_y . n|, the
  surface's area over the disc's, and f is the mean over COVERAGE_PROBES probes, one in
  each sector. Where the surface is flat and fills the disc f = 1 exactly, and on a
  sphere's cap f = 1 on average (its area is pi R^2); as R shrinks f -> 1 everywhere but
  on the edge itself, so dividing by f pi R^2 instead of pi R^2 keeps the estimate
  consistent and takes away the darkening along the edges. (Beyond Hachisuka and
  Jensen, who divide by pi R^2.) What it cannot take away is the blur of the light
  itself where it changes within R: a visible point in a shadow, within R of its edge,
  takes in photons from the lit side.
- **The photons within R** (:func:`gather_photons`): within the sphere of radius R, with
  a normal that agrees, and within a slab of +-R/4 about the tangent plane at x. The
  slab keeps out the photons of a parallel surface close by, which the normal test lets
  through: on ``cornell`` the light hangs 1 cm under the ceiling, and without the slab
  the ceiling around it, dark in the light's shadow, would take in the photons of the
  light's underside wherever R > 1 cm. A cap of a sphere of radius rho keeps its area
  pi R^2 (Archimedes) as long as its sagitta R^2 / (2 rho) is within the slab,
  R < rho / 2, so curved surfaces lose nothing. One kd-tree over the pass's photons, the
  points searched in groups of similar radius, pairs added up with ``np.bincount``.
"""

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial import cKDTree

from ..gather import DEFAULT_NORMAL_COS
from ..render import eye_rays
from ..scene.texture import diffuse_reflectance
from ..support.sampling import dot, orthonormal_basis, take
from ..support.trace import offset_origin
from .eye_paths import add_direct_light, bounce_directions, choose_bounces
from .pixel_samples import pixel_shifts, rotated, sobol_point_2d

COVERAGE_PROBES = 4          # probe rays per visible point per pass, one per sector
SLAB = 0.25                  # photons count within +-SLAB R of the visible point's tangent plane
RADIUS_GROUP = 1.25          # visible points searched together have radii within this factor
GATHER_BATCH = 1 << 15       # visible points per kd-tree search


@dataclass(frozen=True)
class VisiblePoints:
    """The first diffuse points of one pass's eye rays, one at most per pixel.

    Attributes
    ----------
    pixel : (v,) int64, the pixel each point belongs to
    position : (v, 3) float64 [m]
    normal : (v, 3) float64, unit shading normal on the side the eye ray came from
    weight : (v, 3) float64, the eye path's weight times f_r = rho_d / pi [1/sr]
    """

    pixel: np.ndarray
    position: np.ndarray
    normal: np.ndarray
    weight: np.ndarray

    @staticmethod
    def concatenate(parts):
        if not parts:
            empty = np.zeros((0, 3))
            return VisiblePoints(np.zeros(0, dtype=np.int64), empty, empty, empty)
        return VisiblePoints(*(np.concatenate([getattr(p, name) for p in parts])
                               for name in ("pixel", "position", "normal", "weight")))


def trace_visible_points(scene, tracer, camera, pixel, materials, *, rng, shadow_rays=True,
                         max_depth=64, jitter=None):
    """Trace one jittered eye ray per pixel to its first diffuse point.

    ``jitter`` (n, 2) in [0, 1) places each eye ray in its pixel; None draws it from
    ``rng``.

    At every hit the ray picks diffuse, mirror or glass in proportion to Jensen's P_d,
    P_s, P_t on its throughput (``eye_paths.choose_bounces``, never absorbed: a pixel
    without a visible point would only add noise): diffuse makes the visible point
    (weight beta rho_d / (pi P_d)), a mirror or glass bounce goes on. A purely diffuse
    surface always makes its visible point. Emitted light is added at every hit on the
    way, and with ``shadow_rays`` direct light (``direct.direct_light``) at every point
    with a diffuse part. A ray still between mirrors after ``max_depth`` bounces makes no
    visible point.

    Returns
    -------
    points : VisiblePoints
    direct : (n, 3) float64, the emitted and direct radiance of each pixel's sample
    """
    n = len(pixel)
    direct = np.zeros((n, 3))
    if jitter is None:
        jitter = rng.random((n, 2))
    origin, direction = eye_rays(camera, pixel, jitter)
    path = np.arange(n)
    throughput = np.ones((n, 3))
    found = []                                 # VisiblePoints of each depth
    for _ in range(max_depth):
        if len(path) == 0:
            break
        hits = tracer.intersect(origin, direction)
        keep = np.flatnonzero(hits.hit)
        hits = hits.select(keep)
        direction = take(direction, keep)
        path = np.take(path, keep)
        throughput = take(throughput, keep)
        material = hits.material

        # Emitted light, seen by the camera or through mirrors and glass
        entering = dot(direction, hits.geometric_normal) < 0.0
        seen = np.flatnonzero(entering)
        direct[np.take(path, seen)] += (take(throughput, seen) * take(
            materials.emission, np.take(material, seen)))
        side = np.where(entering, 1.0, -1.0)[:, None]
        normal = side * hits.shading_normal
        geometric = side * hits.geometric_normal
        rho_d = diffuse_reflectance(scene, hits, material)
        if shadow_rays:
            add_direct_light(scene, tracer, direct, path, throughput, hits.position, normal,
                             geometric, rho_d, rng=rng)

        # A visible point, or a mirror or glass bounce
        diffuse, mirror, dielectric, _, weight = choose_bounces(
            throughput, rho_d, take(materials.specular, material),
            take(materials.transmission, material), absorb=False, rng=rng)
        found.append(VisiblePoints(np.take(path, diffuse), take(hits.position, diffuse),
                                   take(normal, diffuse),
                                   take(throughput, diffuse) * weight[:len(diffuse)] / np.pi))
        on = np.concatenate([mirror, dielectric])
        weight = weight[len(diffuse):]
        direction = bounce_directions(direction, normal, geometric, entering,
                                      np.take(materials.ior, material),
                                      (diffuse[:0], mirror, dielectric), weight,
                                      np.zeros((0, 2)), rng=rng)
        throughput = take(throughput, on) * weight
        path = np.take(path, on)
        origin = offset_origin(take(hits.position, on), take(geometric, on), direction,
                               tracer.epsilon)
    points = VisiblePoints.concatenate(found)
    return replace(points, pixel=np.take(pixel, points.pixel)), direct


def disc_coverage(tracer, points, radius, *, normal_cos=DEFAULT_NORMAL_COS, rng):
    """The share f of each visible point's disc of ``radius`` that lies on a surface
    whose photons its gather counts and that is open to the point, by area (see the
    module's docstring): two rays a probe, one down through the slab and one from
    above the point to above the probe.

    Parameters
    ----------
    tracer : support.trace.RayTracer
    points : VisiblePoints (v of them)
    radius : (v,) float64, each point's R [m]
    normal_cos : float, the photons' normal test
    rng : numpy.random.Generator

    Returns
    -------
    (v,) float64, the mean over COVERAGE_PROBES probes of 1 / |n_y . n| where the probe
    landed and 0 where it did not: 1 on a flat surface that fills the disc
    """
    v = len(points.position)
    k = COVERAGE_PROBES
    if v == 0:
        return np.zeros(0)
    tangent, bitangent = orthonormal_basis(points.normal)
    # Probe points uniform on each disc, one in each of k sectors: r = R sqrt(u1)
    u = rng.random((v, k, 2))
    r = radius[:, None] * np.sqrt(u[..., 0])                           # (v, k)
    phi = 2.0 * np.pi * (np.arange(k)[None, :] + u[..., 1]) / k
    offset = ((r * np.cos(phi))[..., None] * tangent[:, None, :]
              + (r * np.sin(phi))[..., None] * bitangent[:, None, :])    # (v, k, 3)
    # Down through the slab: from SLAB R above the tangent plane, 2 SLAB R long
    normal = np.repeat(points.normal, k, axis=0)
    reach = np.repeat(radius, k)
    above = np.repeat(points.position, k, axis=0) + (SLAB * reach)[:, None] * normal
    origin = above + offset.reshape(-1, 3)
    hits = tracer.intersect(origin, -normal)
    apart = hits.position - np.repeat(points.position, k, axis=0)
    # The surface's normal on the side the probe comes from, against the point's own
    facing = np.abs(dot(hits.geometric_normal, normal))
    agree = np.where(dot(hits.geometric_normal, normal) > 0.0, 1.0, -1.0) * dot(
        hits.shading_normal, normal)
    landed = np.flatnonzero(hits.hit & (hits.distance <= 2.0 * SLAB * reach)
                            & (agree >= normal_cos) & (dot(apart, apart) <= reach**2))
    # Only surface on the visible point's side of anything standing on it or cutting
    # through it: the probe must start in the same open space as the point
    landed = landed[~tracer.occluded(take(above, landed), take(origin, landed))]
    area = np.zeros(v * k)
    area[landed] = 1.0 / np.maximum(np.take(facing, landed), normal_cos)   # dA = dA_disc / cos
    return area.reshape(v, k).mean(axis=1)


def gather_photons(points, radius, photon_tree, photon_normal, photon_power, *,
                   normal_cos=DEFAULT_NORMAL_COS):
    """Count and add up the photons within ``radius`` of each visible point, no farther
    than SLAB x radius from its tangent plane, whose normal agrees with its own.

    The visible points are searched in groups whose radii are within a factor
    RADIUS_GROUP of each other (cKDTree.sparse_distance_matrix takes one distance), and
    the pairs are added up with ``np.bincount``.

    Parameters
    ----------
    points : VisiblePoints (v of them)
    radius : (v,) float64, each point's R_i [m]
    photon_tree : scipy.spatial.cKDTree over the pass's photon positions (p, 3)
    photon_normal, photon_power : (p, 3), the photons' unit normals and power [W]
    normal_cos : float, least n_p . n for a photon to count

    Returns
    -------
    count : (v,) float64, M_i
    flux : (v, 3) float64, the photons' summed power [W] (not yet weighted)
    """
    v = len(points.position)
    count = np.zeros(v)
    flux = np.zeros((v, 3))
    if v == 0 or photon_tree.n == 0:
        return count, flux
    group = np.floor(np.log(radius / radius.min()) / np.log(RADIUS_GROUP)).astype(np.int64)
    order = np.argsort(group, kind="stable")
    boundaries = np.flatnonzero(np.diff(group[order])) + 1
    for members in np.split(order, boundaries):
        for start in range(0, len(members), GATHER_BATCH):
            batch = members[start:start + GATHER_BATCH]
            pairs = cKDTree(take(points.position, batch)).sparse_distance_matrix(
                photon_tree, float(radius[batch].max()), output_type="ndarray")
            point = batch[pairs["i"]]
            photon = pairs["j"]
            normal = take(points.normal, point)
            reach = np.take(radius, point)
            height = dot(take(photon_tree.data, photon) - take(points.position, point), normal)
            inside = ((pairs["v"] < reach) & (dot(normal, take(photon_normal, photon))
                                              >= normal_cos)
                      & (np.abs(height) <= SLAB * reach))
            point = point[inside]
            photon = photon[inside]
            count += np.bincount(point, minlength=v)
            power = take(photon_power, photon)
            for channel in range(3):
                flux[:, channel] += np.bincount(point, weights=power[:, channel],
                                                minlength=v)
    return count, flux


# The task of one chunk of pixels, for progressive photon mapping's passes

@dataclass(frozen=True)
class PixelPass:
    """One eye chunk's share of a pass (what :func:`pixel_task` returns), or a whole pass's.

    Attributes
    ----------
    pixel : (v,) int64, the pixels that found a visible point
    count : (v,) float64, M_i, the photons within R_i
    flux : (v, 3) float64, Phi_i, their power times the visible point's weight [W / sr]
    coverage : (v,) float64, the share of the disc on the surface
    direct : (c, 3) float64, emitted and direct radiance of every pixel of the chunk
    """

    pixel: np.ndarray
    count: np.ndarray
    flux: np.ndarray
    coverage: np.ndarray
    direct: np.ndarray

    @staticmethod
    def concatenate(parts):
        """The chunks of a pass, in order, as one PixelPass over all its pixels."""
        return PixelPass(*(np.concatenate([getattr(part, name) for part in parts])
                           for name in ("pixel", "count", "flux", "coverage", "direct")))


def pixel_task(context, chunk):
    """Task: the visible points of pixels ``first:stop`` and the pass's photons within
    their radii; ``chunk = (first, stop, seed, number)``, ``number`` the pass's.

    ``context`` holds ``camera``, ``materials``, ``settings``, ``pixel_shift`` (every
    pixel's random shift, (pixels, 2), drawn once for the run), ``radius`` (every pixel's
    R_i) and the pass's photons: ``photon_tree`` (a cKDTree), ``photon_normal``,
    ``photon_power``.
    """
    first, stop, seed, number = chunk
    settings = context.settings
    rng = np.random.default_rng(seed)
    points, direct = trace_visible_points(
        context.scene, context.tracer, context.camera, np.arange(first, stop),
        context.materials, rng=rng, shadow_rays=settings.shadow_rays,
        max_depth=settings.max_depth,
        jitter=pass_jitter(context.pixel_shift[first:stop], number))
    radius = np.take(context.radius, points.pixel)
    coverage = disc_coverage(context.tracer, points, radius,
                             normal_cos=settings.normal_cos, rng=rng)
    count, flux = gather_photons(points, radius, context.photon_tree,
                                 context.photon_normal, context.photon_power,
                                 normal_cos=settings.normal_cos)
    return PixelPass(points.pixel, count, points.weight * flux, coverage, direct)


def pass_jitter(pixel_shift, number):
    """Where pass ``number`` puts each pixel's eye ray: (pixels, 2) in [0, 1).

    Point ``number`` of the 2-dimensional Sobol sequence
    (``pixel_samples.sobol_point_2d``), shifted by each pixel's own random shift
    ``pixel_shift`` (pixels, 2), the same in every pass (:func:`pixel_shifts_of_run`):
    over the passes a pixel's eye rays spread evenly over it instead of clumping, as the
    path tracer's samples do (``pixel_samples``). Each pass's ray is still uniform in its
    pixel, so the estimate is what it was; only the mean over the passes is less noisy,
    most of all where a pixel straddles an edge, the light's above all.
    """
    return rotated(sobol_point_2d(number), pixel_shift)


def pixel_shifts_of_run(shift_seed, pixels):
    """The pixels' shifts of :func:`pass_jitter`, (pixels, 2), drawn from ``shift_seed``
    (a SeedSequence) once for the whole run: the first two dimensions of
    ``pixel_samples.pixel_shifts``."""
    return pixel_shifts(shift_seed, pixels)[:, :2]
