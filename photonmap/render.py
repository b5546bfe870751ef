"""Step 2A, the rendering pass: ray trace the scene from the point of view of the camera.

The lecture (2A): *"Ray trace the scene from the point of view of the camera."* This
module runs the two passes of slides 1 and 2 and follows each eye ray until it meets a
diffuse surface; the other modules of the rendering pass do the rest:

- :mod:`photonmap.plan` decides what the scene needs (which maps, which passes);
- pass 1 (slides 1A-1C, 2D): the global photon map (:mod:`emit`, :mod:`scatter`,
  :mod:`store`) and the caustic map (:mod:`caustics`);
- pass 2: eye rays from the camera (here); mirrors and glass by the ray tracer
  (:mod:`photonmap.specular`, 2B); at each diffuse point P, Jensen's sum
  (:mod:`photonmap.diffuse`): direct light by shadow rays (:mod:`photonmap.direct`),
  caustics from the caustic map (2D), indirect light from the global map (2C) or by
  final gathering (:mod:`photonmap.finalgather`). For each pixel sample:

    L(x -> eye) = L_e(x)                                   emitters show their radiance
                + sum_lights L_direct(x)                   shadow rays
                + w_r L(reflected) + w_t L(refracted)      the ray tracer, recursively
                + (rho_d / pi) * sum_p dPhi_p / (pi r^2)   the caustic map (L S+ D photons)
                + L_indirect(x)                            the global map, or final gathering

- ``mode="photons"`` shows the global map alone, direct photons included, through the
  same specular recursion: ``L = L_e + (rho_d / pi) * sum_p dPhi_p / (pi r^2)``;
  ``mode="components"`` renders as ``full`` (the command line then writes each term of
  :attr:`RenderResult.components` as its own image).

Work and randomness: the rendering pass is cut into tiles of ``TILE`` pixels, each with
all its samples and its own generator (the tile is the unit of seeding), run through
:func:`support.parallel.run_tasks`; the same seed gives the same image whatever the
number of workers.

Beyond the lecture: the slides trace the scene "from the point of view of the camera"
once; this code sends ``spp`` samples through each pixel, each at a random place inside
it, and averages them; an eye ray that meets an emitter shows its radiance; the direct
part of the diffuse light comes from shadow rays (:mod:`photonmap.direct`), not from the
map; and each contribution is kept in one of the components (emitted, direct, specular,
caustics, indirect) that add up to the image.
"""

from dataclasses import dataclass

import numpy as np

from . import passes
from .diffuse import COMPONENTS, Components, ShadingPoints, shade_diffuse
from .plan import make_plan
from .settings import RenderSettings
from .specular import SPLIT_DEPTH, one_branch_rays, split_rays
from .support.image import check_finite
from .support.parallel import PassContext, open_workers, run_tasks, worker_count
from .support.progress import Timer, progress_bar
from .support.sampling import channel_max, dot, take
from .support.trace import RayTracer

# Pixels per chunk of the rendering pass (all their samples): 32 tiles at 256x256, so
# that two workers end within a small tile of each other (as fast per pixel as 4096)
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
    worker_seconds : dict, the rendering pass's parts (eye rays, direct light, final
        gathering, ...), seconds added up over the tiles and so over the workers that ran
        them: with 2 workers they add up to about twice the pass's wall time
    photon_stats : scatter.ScatterStats or None
    photon_map : store.PhotonMap or None, the global map the image was rendered with
    caustic_map : store.PhotonMap or None
    caustic_stats : caustics.CausticStats or None
    components : dict of str to (height, width, 3) float32, the image's terms
        (:data:`COMPONENTS`), which add up to ``image``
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
    """Render ``scene`` with photon mapping.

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
    settings = (settings or RenderSettings.for_scene(scene)).resolved(scene)
    plan = make_plan(scene, settings)
    timer = Timer()
    seeds = np.random.SeedSequence(settings.seed).spawn(3)      # photons, pixels, caustics
    with timer("ray tracer (Embree build)"):
        context = PassContext(scene).with_tracer(RayTracer(scene, workers=1))
    # One set of workers for every pass: each builds its ray tracer once
    with open_workers(settings.workers if workers is None else workers) as workers:
        here = passes.runs_while_workers_start(settings, plan, workers)
        if here:
            workers.start(wait=False)             # they start while pass 1 runs here
        else:
            with timer("starting the workers"):
                workers.start()
        maps, report = passes.build_maps(context, settings, plan, timer, seeds, progress,
                                         1 if here else workers)
        if here:
            report.append(f"pass 1: in this process while the {workers} start")
            with timer("waiting for the workers"):
                workers.start()
        camera = scene.camera.resized(settings.width, settings.height)
        query_threads = 1 if worker_count(workers) > 1 else -1     # the workers share the cores
        context = PassContext(scene, camera=camera, settings=settings, plan=plan,
                              maps=maps.for_rendering,
                              query_threads=query_threads).with_tracer(context.tracer)
        with timer("rendering pass"):
            components, worker_seconds = rendering_pass(context, seeds[1], progress, workers)
    timer.add(worker_seconds)
    image = sum(components[name] for name in COMPONENTS)
    check_finite(image, f"render of {scene.name}")
    return RenderResult(image.astype(np.float32), settings, list(plan.lines) + report,
                        timer.seconds, maps.photon_stats, maps.global_map, maps.caustic_map,
                        maps.caustic_stats,
                        {name: value.astype(np.float32) for name, value in components.items()},
                        worker_seconds)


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
    camera, settings = context.camera, context.settings
    count = camera.width * camera.height
    starts = range(0, count, TILE)
    tiles = [Tile(start, min(start + TILE, count), tile_seed)
             for start, tile_seed in zip(starts, seed.spawn(len(starts)))]
    with progress_bar(progress, count, "pixels") as bar:
        results = run_tasks(render_tile, context, tiles, workers=workers,
                            progress=None if bar is None else
                            (lambda tile: bar(tile.stop - tile.start)))
    components = {}
    for name in COMPONENTS:
        total = np.concatenate([sums[name] for sums, _ in results]) / settings.spp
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
    settings, timer = context.settings, Timer()
    pixels = tile.stop - tile.start
    pixel = np.repeat(np.arange(pixels), settings.spp)           # (pixels * spp,)
    lookup = np.tile(np.arange(settings.spp) < settings.gather_spp, pixels)
    components = Components(pixels)
    with timer("eye rays"):
        origin, direction = context.camera.generate_rays(tile.start + pixel,
                                                         rng.random((len(pixel), 2)))
    follow_eye_rays(context, origin, direction, pixel, lookup, components, timer, rng=rng)
    return components.sums, timer.seconds


def follow_eye_rays(context, origin, direction, pixel, lookup, components, timer, *, rng):
    """Eye rays from the camera through mirrors and glass, shaded at every diffuse hit.

    ``pixel`` (n,) is each ray's pixel in ``components``; ``lookup`` (n,) whether its sample
    looks the photon maps up.
    """
    scene, tracer, settings = context.scene, context.tracer, context.settings
    weight = np.ones((len(pixel), 3))          # the eye ray's throughput
    for depth in range(settings.max_depth + 1):
        with timer("eye rays" if depth == 0 else "specular rays"):
            hits = tracer.intersect(origin, direction)
        index = np.flatnonzero(hits.hit)
        if len(index) == 0:
            break
        hits, direction = hits.select(index), take(direction, index)
        weight, pixel, lookup = take(weight, index), pixel[index], lookup[index]
        through_specular = depth > 0

        # Emitters show their radiance, on the side they emit to
        entering = dot(direction, hits.geometric_normal) < 0.0
        emitted = np.where(entering[:, None], take(scene.emission, hits.material), 0.0)
        components.add("emitted", through_specular, pixel, weight * emitted)

        # The diffuse part: direct light, caustics and indirect light
        rho_d = take(scene.diffuse, hits.material)
        diffuse = np.flatnonzero(channel_max(rho_d) > 0)
        if len(diffuse):
            shaded = hits.select(diffuse)
            shading, geometric = shaded.facing(take(direction, diffuse))   # to the eye
            points = ShadingPoints(shaded, shading, geometric, take(rho_d, diffuse),
                                   take(weight, diffuse), pixel[diffuse], lookup[diffuse],
                                   through_specular)
            shade_diffuse(context, points, components, timer, rng=rng)

        # Mirrors and glass: the ray tracer, recursively (2B)
        if depth == settings.max_depth or not context.plan.specular:
            break
        follow = split_rays if depth < SPLIT_DEPTH else one_branch_rays
        origin, direction, weight, parent = follow(scene, tracer, hits, direction, weight,
                                                   rng=rng)
        pixel, lookup = pixel[parent], lookup[parent]
        if len(origin) == 0:
            break
