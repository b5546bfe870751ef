"""Step 2A, the rendering pass: ray trace the scene from the point of view of the camera.

The lecture (2A): *"Ray trace the scene from the point of view of the camera."* The
camera is a pinhole: a frame (:func:`camera_frame`: forward to ``look_at``, right, up), a
film at distance 1 whose half size is tan(fov / 2) on the smaller image axis
(:func:`film_half_size`), a sample at a place ``u`` inside each pixel
(:func:`pixel_samples`) and the ray from the eye through it (:func:`eye_rays`):

    x = column + u1,  y = row + u2           (row 0 at the top, u uniform on [0, 1)^2)
    x_ndc = 2 x / width - 1,  y_ndc = 1 - 2 y / height
    d = normalize(forward + x_ndc tan(fov_x / 2) right + y_ndc tan(fov_y / 2) up)

Where an eye ray first meets an emitter, on the side it emits to, it sees its radiance
L_e (:func:`emitted_radiance`).

This module runs the two passes of the slides, pass 1 (:func:`passes.build_maps`: the
global photon map, 1A-1C, and the caustic map, 2D) and pass 2, the eye rays. Each eye
ray is followed from the camera through mirrors and glass (:mod:`photonmap.specular`, 2B)
to the diffuse surfaces it meets, and each diffuse point P is shaded by Jensen's sum
(:mod:`photonmap.diffuse`): direct light by shadow rays (:mod:`photonmap.direct`),
caustics from the caustic map (2D), indirect light from the global map (2C) or by final
gathering (:mod:`photonmap.finalgather`). For each pixel sample:

    L(x -> eye) = L_e(x)                                   emitters show their radiance
                + sum_lights L_direct(x)                   shadow rays
                + w_r L(reflected) + w_t L(refracted)      the ray tracer, recursively
                + (rho_d / pi) * sum_p dPhi_p / (pi r^2)   the caustic map (L S+ D photons)
                + L_indirect(x)                            the global map, or final gathering

:mod:`photonmap.plan` decides first what the scene needs (which maps, which passes).
``mode="photons"`` shows the global map alone, direct photons included, through the same
specular recursion: ``L = L_e + (rho_d / pi) * sum_p dPhi_p / (pi r^2)``.

Work and randomness: the rendering pass is cut into tiles of ``TILE`` pixels, each with
all its samples and its own generator (the tile is the unit of seeding), run through
:func:`support.parallel.run_tasks`; the same seed gives the same image whatever the
number of workers.

Beyond the lecture: the slides trace the scene "from the point of view of the camera"
once; this code sends ``spp`` samples through each pixel, each at a random place inside
it, and averages them; an eye ray that meets an emitter shows its radiance; the direct
part of the diffuse light comes from shadow rays (:mod:`photonmap.direct`), not from the
map; and each contribution is kept in one of the components (emitted, direct, specular,
caustics, indirect) that add up to the image. A glossy surface (MTL ``Ks`` with ``Ns``)
sends each eye ray on along one sample of its lobe, and its direct light comes from the
shadow rays and the lobe samples together (:mod:`photonmap.glossy_passes`).
"""

from dataclasses import dataclass

import numpy as np

from .diffuse import COMPONENTS, Components, ShadingPoints, shade_diffuse
from .glossy_passes import GlossyEyeRays
from .passes import build_maps, stored_lines
from .plan import make_plan
from .scene.texture import diffuse_reflectance
from .settings import RenderSettings
from .specular import SPLIT_DEPTH, one_branch_rays, split_rays
from .support.image import check_finite
from .support.parallel import PassContext, open_workers, run_tasks
from .support.progress import Timer, progress_bar
from .support.sampling import dot, normalize, take
from .support.trace import RayTracer

# Pixels per chunk of the rendering pass (all their samples): small enough that the
# workers end within a small tile of each other, large enough to keep NumPy's arrays long
TILE = 1 << 11


@dataclass
class RenderResult:
    """A rendered image and what it took.

    Attributes
    ----------
    image : (height, width, 3) float32, linear radiance [W / (m^2 sr)]
    settings : RenderSettings
    plan : list of str, what was built and what was left out, and why
    timings : dict, wall seconds per pass run here, and (``worker_seconds``) the parts
        of the rendering pass
    photon_stats : scatter.ScatterStats or None
    photon_map : store.PhotonMap or None, the global map the image was rendered with
    caustic_map : store.PhotonMap or None
    caustic_stats : caustics.CausticStats or None
    components : dict of str to (height, width, 3) float32, the image's terms
        (:data:`COMPONENTS`), which add up to ``image``
    worker_seconds : dict, the rendering pass's parts (eye rays, direct light, final
        gathering, ...), seconds added up over the tiles and so over the workers that ran
        them: with 2 workers they add up to about twice the pass's wall time
    """

    image: np.ndarray
    settings: RenderSettings
    plan: list
    timings: dict
    photon_stats: object = None
    photon_map: object = None
    caustic_map: object = None
    caustic_stats: object = None
    components: dict = None
    worker_seconds: dict = None


def render(scene, settings=None, *, progress=False, workers=None):
    """Render ``scene`` with photon mapping: pass 1 builds the maps, pass 2 traces the
    eye rays.

    Parameters
    ----------
    scene : Scene
    settings : RenderSettings, or None for the scene's defaults
    progress : bool, show progress bars on the long passes
    workers : workers already open (:func:`support.parallel.open_workers`: local
        processes, a Dask cluster) to run every pass on, or None: ``settings.workers``
        local processes, started for this render

    Returns
    -------
    RenderResult
    """
    if settings is None:
        settings = RenderSettings.for_scene(scene)
    settings = settings.resolved(scene)
    plan = make_plan(scene, settings)
    timer = Timer()
    seeds = np.random.SeedSequence(settings.seed).spawn(3)      # photons, pixels, caustics
    with timer("ray tracer (Embree build)"):
        tracer = RayTracer(scene, workers=1)
    with open_workers(settings.workers if workers is None else workers) as workers:
        with timer("starting the workers"):
            workers.start()
        # Pass 1: photon scattering (1A-1C) and the caustic map (2D)
        maps = build_maps(scene, tracer, settings, plan, seeds=seeds, timer=timer,
                          progress=progress, workers=workers)
        # Pass 2: rendering, the eye rays (2A-2D)
        camera = scene.camera.resized(settings.width, settings.height)
        query_threads = 1 if workers.workers > 1 else -1     # the workers share the cores
        context = PassContext(scene, camera=camera, settings=settings, plan=plan,
                              maps=maps.for_eye_rays(), query_threads=query_threads)
        context = context.with_tracer(tracer)
        with timer("rendering pass"):
            components, worker_seconds = rendering_pass(context, seeds[1], progress, workers)
    timer.add(worker_seconds)
    image = sum(components[name] for name in COMPONENTS)
    check_finite(image, f"render of {scene.name}")
    components = {name: value.astype(np.float32) for name, value in components.items()}
    return RenderResult(image.astype(np.float32), settings,
                        list(plan.lines) + stored_lines(maps, plan), timer.seconds,
                        photon_stats=maps.photon_stats, photon_map=maps.global_map,
                        caustic_map=maps.caustic_map, caustic_stats=maps.caustic_stats,
                        components=components, worker_seconds=worker_seconds)


# The camera's eye rays (2A): its frame, its film, the pixel samples, the rays through them

# Assignment 2A.1
def camera_frame(camera):
    """The camera frame (forward, right, up), unit vectors, each (3,).

    ``forward = normalize(look_at - position)``, ``right = normalize(forward x up)``,
    ``up' = right x forward``: forward points into the scene, right to the image's right,
    and up' is the camera's up made square to forward.
    """
    forward = camera.look_at - camera.position
    forward = forward / np.linalg.norm(forward)
    right = np.cross(forward, camera.up)
    right = right / np.linalg.norm(right)
    true_up = np.cross(right, forward)
    return forward, right, true_up


# Assignment 2A.2
def film_half_size(camera):
    """tan(fov_x / 2), tan(fov_y / 2): the film's half width and height at distance 1.

    The field of view ``fov`` (degrees) spans the smaller image axis; the other follows
    the image's aspect ratio (square pixels).
    """
    half_small = np.tan(np.radians(camera.fov) / 2.0)
    aspect = camera.width / camera.height
    if aspect >= 1.0:
        return half_small * aspect, half_small
    return half_small, half_small / aspect


# Assignment 2A.3
def pixel_samples(camera, pixel, jitter):
    """Points on the film inside their pixels: ``(column + u1, row + u2)`` [pixels].

    Parameters
    ----------
    camera : support.camera.Camera
    pixel : (n,) int64, flat pixel index ``row * width + column`` (row 0 is the top)
    jitter : (n, 2) float64 in [0, 1), the sample's place inside its pixel

    Returns
    -------
    (n, 2) float64, film coordinates x (to the right) and y (down) in pixels
    """
    column = pixel % camera.width
    row = pixel // camera.width
    return np.stack([column + jitter[:, 0], row + jitter[:, 1]], axis=1)


# Assignment 2A.4
def eye_rays(camera, pixel, jitter):
    """Rays from the eye through the film points of pixel samples (the pinhole camera).

    The film point (x, y) of :func:`pixel_samples` maps to
    ``x_ndc = 2 x / width - 1``, ``y_ndc = 1 - 2 y / height`` and to the direction
    ``normalize(forward + x_ndc tan(fov_x / 2) right + y_ndc tan(fov_y / 2) up)``.

    Parameters
    ----------
    camera : support.camera.Camera
    pixel : (n,) int64, flat pixel index ``row * width + column``
    jitter : (n, 2) float64 in [0, 1), the sample's place inside its pixel

    Returns
    -------
    origin : (n, 3) float64, the eye
    direction : (n, 3) float64, unit vectors
    """
    forward, right, up = camera_frame(camera)
    half_x, half_y = film_half_size(camera)
    film = pixel_samples(camera, pixel, jitter)
    x_ndc = 2.0 * film[:, 0] / camera.width - 1.0
    y_ndc = 1.0 - 2.0 * film[:, 1] / camera.height
    direction = (forward[None, :] + (x_ndc * half_x)[:, None] * right[None, :]
                 + (y_ndc * half_y)[:, None] * up[None, :])
    origin = np.broadcast_to(camera.position, direction.shape).copy()
    return origin, normalize(direction)


# Assignment 2A.5
def emitted_radiance(scene, hits, direction):
    """The radiance L_e (n, 3) each ray sees of an emitter it hits, on the side it emits to.

    Emitters emit on the side their geometric normal faces: a ray arriving against it
    (``dot(direction, n_g) < 0``) sees the material's ``emission``, any other nothing.
    """
    entering = dot(direction, hits.geometric_normal) < 0.0
    return np.where(entering[:, None], take(scene.emission, hits.material), 0.0)


# Pass 2: eye rays, a tile of pixels (with all their samples) at a time

@dataclass(frozen=True)
class Tile:
    """Pixels ``start:stop`` (flat, ``row * width + column``) and the tile's seed."""

    start: int
    stop: int
    seed: np.random.SeedSequence


def rendering_pass(context, seed, progress, workers):
    """Every pixel's samples, tile by tile.

    Returns
    -------
    components : dict of name to (height, width, 3) float64, each term's pixel means
    worker_seconds : dict, the seconds of each part, added up over the tiles
    """
    camera = context.camera
    count = camera.width * camera.height
    starts = range(0, count, TILE)
    tiles = [Tile(start, min(start + TILE, count), tile_seed)
             for start, tile_seed in zip(starts, seed.spawn(len(starts)))]
    with progress_bar(progress, count, "pixels") as bar:
        def report(tile):
            bar(tile.stop - tile.start)
        results = run_tasks(render_tile, context, tiles, workers=workers,
                            progress=None if bar is None else report)
    components = {}
    for name in COMPONENTS:
        total = np.concatenate([sums[name] for sums, _ in results]) / context.settings.spp
        components[name] = total.reshape(camera.height, camera.width, 3)
    worker_seconds = Timer()
    for _, seconds in results:
        worker_seconds.add(seconds)
    return components, worker_seconds.seconds


def render_tile(context, tile):
    """A task: every sample of the pixels of ``tile``.

    Returns
    -------
    sums : dict of component name to (pixels, 3) float64, summed over the samples
    seconds : dict, the seconds of each pass in this tile
    """
    rng = np.random.default_rng(tile.seed)
    settings = context.settings
    timer = Timer()
    pixels = tile.stop - tile.start
    pixel = np.repeat(np.arange(pixels), settings.spp)           # (pixels * spp,)
    lookup = np.tile(np.arange(settings.spp) < settings.gather_spp, pixels)
    components = Components(pixels)
    with timer("eye rays"):
        jitter = rng.random((len(pixel), 2))
        origin, direction = eye_rays(context.camera, tile.start + pixel, jitter)
    follow_eye_rays(context, origin, direction, pixel, lookup, components, timer, rng=rng)
    return components.sums, timer.seconds


def follow_eye_rays(context, origin, direction, pixel, lookup, components, timer, *, rng):
    """Eye rays from the camera through mirrors and glass, shaded at every diffuse hit.

    ``pixel`` (n,) is each ray's pixel in ``components``; ``lookup`` (n,) whether its sample
    looks the photon maps up.
    """
    scene = context.scene
    tracer = context.tracer
    max_depth = context.settings.max_depth
    weight = np.ones((len(pixel), 3))          # the eye ray's throughput
    glossy = GlossyEyeRays.of(context, len(pixel))   # beyond the lecture: glossy_passes.py
    for depth in range(max_depth + 1):
        with timer("eye rays" if depth == 0 else "specular rays"):
            hits = tracer.intersect(origin, direction)
        index = np.flatnonzero(hits.hit)
        if len(index) == 0:
            break
        hits = hits.select(index)
        direction = take(direction, index)
        weight = take(weight, index)
        pixel = pixel[index]
        lookup = lookup[index]
        glossy = glossy.select(index)
        through_specular = depth > 0

        # Emitters show their radiance, on the side they emit to
        emitted = emitted_radiance(scene, hits, direction)
        emitted *= glossy.emission_weight(hits, direction)
        components.add("emitted", through_specular, pixel, weight * emitted)

        # The diffuse part: direct light, caustics and indirect light
        diffuse = np.flatnonzero(glossy.shaded(hits.material))
        if len(diffuse):
            shaded = hits.select(diffuse)
            shading, geometric = shaded.facing(take(direction, diffuse))   # to the eye
            rho_d = diffuse_reflectance(scene, shaded, shaded.material)  # Kd, times texture
            points = ShadingPoints(shaded, shading, geometric, rho_d,
                                   take(weight, diffuse), pixel[diffuse], lookup[diffuse],
                                   through_specular, glossy.lobes(shaded, diffuse, direction))
            shade_diffuse(context, points, components, timer, rng=rng)

        # Mirrors and glass: the ray tracer, recursively (2B); and glossy lobes
        if depth == max_depth or not (context.plan.specular or context.plan.glossy):
            break
        follow = split_rays if depth < SPLIT_DEPTH else one_branch_rays
        rays = follow(scene, tracer, hits, direction, weight, rng=rng)
        origin, direction, weight, parent, glossy = glossy.with_lobe_rays(
            tracer, rays, hits, direction, weight, rng=rng)
        pixel = pixel[parent]
        lookup = lookup[parent]
        if len(origin) == 0:
            break
