"""Final gathering, beyond 2C: indirect diffuse light from one bounce of gather rays.

The slides compute diffuse light at P "from the photon map" (2B) by the radiance
estimate (2C). Final gathering is not in them: it is Jensen's way of hiding the map's
low-frequency noise. Instead of looking the map up at P, cosine-distributed gather rays
leave P, and each reads the light leaving the diffuse surface it meets from the map.
With gather directions w_j of pdf ``cos(theta) / pi`` about the normal at x, the
reflected indirect radiance of a diffuse surface is

    L_ind(x) = int (rho_d / pi) L_i(x, w) cos(theta) dw  ~  rho_d(x) * (1/N) sum_j L(x_j)

where x_j is where gather ray j first meets a diffuse surface and ``L(x_j) = (rho_d(x_j)
/ pi) E(x_j)`` comes from the precomputed irradiance E.

The precomputed irradiance lives in texels on the triangles (Christensen, 1999, "Faster
photon map global illumination", precomputes it at photon positions instead, and pays a
kd-tree query for every gather ray):

- Each diffuse triangle is cut into s^2 equal texels, s cuts along each edge (the
  triangle's barycentric grid, :mod:`photonmap.support.texels`). s is chosen from the photons that
  landed on the triangle, so that a texel holds about k of them: ``s = max(1,
  round(sqrt(n_t / k)))``. Each texel has two sides: side 0 faces the way the triangle's
  geometric normal points, side 1 the other way.
- Every photon of the *whole* global map (direct, caustic and indirect ones: all the light
  that arrives at x_j) is dropped onto its triangle by a short ray straight down its
  normal (the map keeps no triangle index), and ``E = sum_p dPhi_p / A_texel``: the
  definition of irradiance, flux per area, over the texel. It is an unbiased estimate of
  the texel's mean irradiance, and unlike the radiance estimate's disc a texel never
  reaches past its triangle, so there is no darkening at edges and corners. Photons whose
  short ray misses (within the ray offset of an open edge) are lost, and counted.
- A gather ray reads its texel from the triangle and the barycentrics Embree returns:
  one array look-up, no kd-tree. What remains of a bias is the texel's blur: the
  irradiance at x_j is replaced by its mean over the texel.
- The N gather directions of a point are stratified: the unit square of the cosine
  sampler is cut into a grid of N cells and one direction drawn in each (still unbiased,
  with less noise where the incoming light is smooth).
- Gather rays that meet a mirror or glass follow it (one branch, chosen with probability
  in proportion to its weight, the weight divided by that probability) up to
  ``max_depth`` bounces: the indirect light seen through specular surfaces (L..D S D).
- Gather rays that meet a light add nothing: direct light is the shadow rays' and light
  focused by mirrors and glass is the caustic map's.

Like Christensen's points, the texels store radiance ``(rho_d / pi) E`` for the side a
gather ray arrives from, so a gather ray costs Embree's answer and one look-up. On a
textured surface (beyond the lecture: :mod:`photonmap.scene.texture`) the texel holds
``(Kd / pi) E`` and the gather ray multiplies it by the texture T(u, v) where it lands.
"""

from dataclasses import dataclass

import numpy as np

from .glossy_passes import concatenated, gather_glossy_rays, ray_count
from .scene.texture import apply_textures
from .specular import choose_one_branch
from .store import decode_unit
from .support.geometry import facing
from .support.parallel import PassContext, run_tasks
from .support.sampling import diffuse_bounce, dot, take
from .support.texels import TexelGrid
from .support.trace import offset_origin

DROP_CHUNK = 1 << 17      # at most this many photons per task of the precompute's drop


@dataclass(frozen=True)
class IrradianceTexels:
    """Irradiance precomputed on the texels of a :class:`TexelGrid`, on both sides.

    Attributes
    ----------
    grid : TexelGrid, with T texels
    photons : (T, 2) int64, how many photons landed on each side of each texel
    irradiance : (T + 1, 2, 3) float64 [W / m^2], ``sum_p dPhi_p / A_texel``; [:, 0] on
        the side the triangle's geometric normal points to, [:, 1] on the other; the last
        row, the blank texel, is 0
    radiance : (T + 1, 2, 3) float64 [W / (m^2 sr)], ``(rho_d / pi) E``: what a gather
        ray arriving at that side reads (``(Kd / pi) E`` on a textured triangle, which
        the ray multiplies by the texture where it lands)
    lost_photons : int, photons whose short ray found no diffuse triangle
    lost_power : (3,) float64 [W], what they carried
    """

    grid: TexelGrid
    photons: np.ndarray
    irradiance: np.ndarray
    radiance: np.ndarray
    lost_photons: int
    lost_power: np.ndarray

    def __len__(self):
        return len(self.grid)

    def radiance_at(self, triangle, u, v, side):
        """What rays that met ``triangle`` (n,) int (-1: a miss) at barycentrics (u, v),
        arriving at ``side`` (n,) (0 or 1), read: (n, 3) float64 [W / (m^2 sr)]; 0 for
        misses and for triangles without texels."""
        texel = self.grid.texel(triangle, u, v)                          # (n,) int64
        return take(self.radiance.reshape(-1, 3), 2 * texel + side)    # rows (texel, side)


def drop_photons(tracer, position, normal):
    """The triangle each photon lies on: a short ray from just above it, down its normal.

    A task of the precompute: a function of its photons' rows alone.

    Parameters
    ----------
    tracer : trace.RayTracer
    position : (n, 3) float64, photon positions [m]
    normal : (n, 3) float, unit normals on the side the photons came from

    Returns
    -------
    (in the types Embree gives, which keeps a task's answer small)
    triangle : (n,) int32, -1 where the ray found no diffuse triangle
    u, v : (n,) float32, barycentrics on it
    side : (n,) uint8, 0 if the photon arrived on the side the geometric normal points to
    """
    scene = tracer.scene
    down = -np.asarray(normal, dtype=np.float64)
    triangle, u, v, _ = tracer.nearest_triangles(position - tracer.epsilon * down, down)
    hit = triangle >= 0
    safe = np.where(hit, triangle, 0)
    diffuse = np.take(scene.is_diffuse, np.take(scene.triangle_material, safe))
    triangle = np.where(hit & diffuse, triangle, -1).astype(np.int32)
    side = (dot(down, take(tracer.geometric_normal, safe)) > 0.0).astype(np.uint8)
    u = u.astype(np.float32, copy=False)
    v = v.astype(np.float32, copy=False)
    return triangle, u, v, side


def drop_task(context, rows):
    """Task: :func:`drop_photons` on a chunk of the map's photons, ``rows = (position,
    normal_code)``: (c, 3) float64 and (c, 3) int8, the chunk's rows of the map's arrays.
    Each chunk carries its own rows, so the map is sent once in all, not to every
    worker."""
    position, normal_code = rows
    return drop_photons(context.tracer, position, decode_unit(normal_code))


@dataclass(frozen=True)
class DroppedPhotons:
    """Where each photon of a map landed: (n,) arrays of :func:`drop_photons`, as int64
    indices and float barycentrics; ``triangle`` is -1 for the photons that found no
    diffuse triangle under them."""

    triangle: np.ndarray
    u: np.ndarray
    v: np.ndarray
    side: np.ndarray


def precompute_irradiance(scene, tracer, photon_map, *, k, workers=1):
    """The texels' irradiance from every photon of ``photon_map``.

    Three stages: each photon onto its triangle (:func:`drop_onto_triangles`), the grid
    cut to hold about ``k`` photons a texel (:meth:`TexelGrid.for_photons`), and the flux
    on each side of each texel over its area (:func:`texel_irradiance`).

    Parameters
    ----------
    scene : Scene
    tracer : trace.RayTracer over ``scene``
    photon_map : store.PhotonMap, the whole global map
    k : int, photons a texel should hold on average
    workers : int or open workers (support.parallel) to drop the photons' chunks on

    Returns
    -------
    IrradianceTexels
    """
    dropped = drop_onto_triangles(scene, tracer, photon_map, workers)
    landed = np.flatnonzero(dropped.triangle >= 0)
    # The grid: about k photons a texel, on the busier side of each triangle
    slot = 2 * dropped.triangle[landed] + dropped.side[landed]
    on_side = np.bincount(slot, minlength=2 * len(scene.triangles)).reshape(-1, 2)
    grid = TexelGrid.for_photons(scene, on_side.max(axis=1), k)
    return texel_irradiance(scene, grid, photon_map.power, dropped)


def drop_onto_triangles(scene, tracer, photon_map, workers):
    """Each photon of the map onto its triangle, in tasks of equal size (so that workers
    end together): :class:`DroppedPhotons`. Which triangle a photon lands on does not
    depend on its task."""
    n = len(photon_map)
    pieces = max(1, -(-n // DROP_CHUNK))
    edges = [n * piece // pieces for piece in range(pieces + 1)]
    chunks = [(photon_map.position[start:stop], photon_map.normal_code[start:stop])
              for start, stop in zip(edges, edges[1:])]
    context = PassContext(scene).with_tracer(tracer)
    results = run_tasks(drop_task, context, chunks, workers=workers)
    triangle = np.concatenate([result[0] for result in results]).astype(np.int64)
    u = np.concatenate([result[1] for result in results])
    v = np.concatenate([result[2] for result in results])
    side = np.concatenate([result[3] for result in results]).astype(np.int64)
    return DroppedPhotons(triangle, u, v, side)


def texel_irradiance(scene, grid, power, dropped):
    """E = sum_p dPhi_p / A_texel on each side of each texel of ``grid`` (and of the blank
    one: 0), and the radiance ``(rho_d / pi) E`` a gather ray reads there.

    Parameters
    ----------
    scene : Scene
    grid : TexelGrid
    power : (n, 3) float32, the photons' power [W]
    dropped : DroppedPhotons, where they landed

    Returns
    -------
    IrradianceTexels
    """
    landed = np.flatnonzero(dropped.triangle >= 0)
    lost = np.flatnonzero(dropped.triangle < 0)
    texel = grid.texel(dropped.triangle[landed], dropped.u[landed], dropped.v[landed])
    slot = 2 * texel + dropped.side[landed]                         # rows (texel, side)
    size = 2 * (len(grid) + 1)
    flux = np.stack([np.bincount(slot, power[landed, channel], minlength=size)
                     for channel in range(3)], axis=1).reshape(-1, 2, 3)
    irradiance = flux / np.append(grid.area, 1.0)[:, None, None]
    rho_d = take(scene.diffuse, np.take(scene.triangle_material, grid.owner))
    rho_d = np.append(rho_d, np.zeros((1, 3)), axis=0)              # (T + 1, 3)
    radiance = rho_d[:, None] / np.pi * irradiance
    photons = np.bincount(slot, minlength=size).reshape(-1, 2)[:-1]
    lost_power = power[lost].astype(np.float64).sum(axis=0)
    return IrradianceTexels(grid, photons, irradiance, radiance, len(lost), lost_power)


# Gather rays

def stratified_square(points, rays, *, rng):
    """``rays`` stratified samples of the unit square for each of ``points`` points.

    The square is cut into a grid of a x b = rays cells (a the largest divisor of rays
    with a <= sqrt(rays)) and one uniform sample is drawn in each.

    Returns (points, rays, 2) float64 in [0, 1).
    """
    across = max(d for d in range(1, int(np.sqrt(rays)) + 1) if rays % d == 0)
    cell = np.arange(rays)
    u = rng.random((points, rays, 2))
    u[:, :, 0] += cell % across
    u[:, :, 0] /= across
    u[:, :, 1] += cell // across
    u[:, :, 1] /= rays // across
    return u


def final_gather(scene, tracer, texels, hits, normal, reflectance, *, rays, max_depth, rng):
    """Indirect diffuse radiance at diffuse hit points by final gathering.

    Parameters
    ----------
    scene : Scene
    tracer : trace.RayTracer
    texels : IrradianceTexels
    hits : trace.Hits, the gather points (n)
    normal : (n, 3) float64, shading normals towards the viewer
    reflectance : (n, 3) float64, rho_d at the gather points
    rays : int, gather rays per point (N)
    max_depth : int, mirror and glass bounces a gather ray may follow
    rng : numpy.random.Generator

    Returns
    -------
    (n, 3) float64 [W / (m^2 sr)], ``rho_d(x) * (1/N) sum_j L(x_j)``
    """
    n = len(hits)
    if n == 0 or rays <= 0 or len(texels) == 0:
        return np.zeros((n, 3))
    # Cosine-distributed gather rays, N per point, from just above the surface
    geometric = facing(hits.geometric_normal, -normal)                  # (n, 3)
    point = np.repeat(np.arange(n), rays)                                # (n N,)
    direction = diffuse_bounce(take(normal, point), take(geometric, point),
                               stratified_square(n, rays, rng=rng).reshape(-1, 2))
    origin = np.repeat(offset_origin(hits.position, geometric, geometric, tracer.epsilon),
                       rays, axis=0)                                     # (n N, 3)
    weight = np.ones((len(point), 3))
    gathered = np.zeros((n, 3))
    specular = scene.is_specular

    for depth in range(max_depth + 1):
        triangle, u, v, distance = tracer.nearest_triangles(origin, direction)
        safe = np.where(triangle >= 0, triangle, 0)
        side = (dot(direction, take(tracer.geometric_normal, safe)) > 0.0).astype(np.int64)

        # The precomputed radiance of the diffuse surfaces the gather rays meet, (Kd / pi) E,
        # times the texture T(u, v) where they land on a textured one
        radiance = weight * apply_textures(scene, texels.radiance_at(triangle, u, v, side),
                                           triangle, u, v)
        for channel in range(3):
            gathered[:, channel] += np.bincount(point, radiance[:, channel], minlength=n)

        # Mirrors and glass: follow one branch, chosen by its share of the flux
        material = np.take(scene.triangle_material, safe)
        goes_on = np.flatnonzero((triangle >= 0) & np.take(specular, material))
        # and glossy lobes, one sample each (beyond the lecture: glossy_passes.py)
        lobe_rays = None
        if scene.has_glossy and depth < max_depth:
            lobe_rays = gather_glossy_rays(scene, tracer, triangle, u, v, distance, direction,
                                           weight, point, rng=rng)
        if depth == max_depth or len(goes_on) + ray_count(lobe_rays) == 0:
            break
        found = tracer.hits_on_triangles(triangle[goes_on], u[goes_on], v[goes_on],
                                         distance[goes_on])
        shiny, found, direction, weight = choose_one_branch(
            scene, found, direction[goes_on], weight[goes_on], rng=rng)
        point = point[goes_on][shiny]
        origin = tracer.leave(found, direction)
        if lobe_rays is not None:
            origin, direction, weight, point = concatenated((origin, direction, weight, point),
                                                            lobe_rays)
    return reflectance * gathered / rays


def texel_report(texels):
    """One line for the plan: how many texels, on how many triangles, and what was lost."""
    triangles = len(np.unique(texels.grid.owner))
    lost = (f"; {texels.lost_photons:,} photons carrying {texels.lost_power.sum():.3g} W "
            "found no diffuse triangle under them" if texels.lost_photons else "")
    return (f"final gathering: irradiance in {len(texels):,} texels on {triangles:,} "
            f"diffuse triangles ({int(texels.photons.sum()):,} photons){lost}")
