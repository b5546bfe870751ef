"""The reference: an unbiased path tracer on the same ray tracer and scene.

Photon mapping is biased; to measure its error the package needs answers that are not.
Where a scene has no closed form (:mod:`photonmap.measure.closed_form`), this path tracer
is the ground truth. It solves the rendering equation

    L(x -> w_o) = L_e(x -> w_o) + integral f_r(x, w_i, w_o) L(x <- w_i) cos(theta_i) dw_i

by Monte Carlo, one path per pixel sample, and averages the samples of each pixel (a box
pixel filter, as the Mitsuba reference in ``tests/data/`` uses):

- **Emitted light** ``L_e`` is counted where the camera sees an emitter, or where a chain
  of mirror and glass bounces does (the light's one side only).
- **Next-event estimation** at diffuse points: one shadow ray to a point sampled by area on
  each area light, and one to each point light,

      L_direct = f_r L_e cos(theta_x) cos(theta_y) / |x - y|^2 / p_A(y),   p_A = 1 / A
      L_direct = f_r I cos(theta_x) / |x - y|^2                           (point light)

  times the shadow ray's visibility. An emitter reached by a diffuse bounce is not counted
  again: next-event estimation has already counted that light.
- **Specular chains are followed**: a mirror reflects and a dielectric reflects with the
  Fresnel probability F and refracts otherwise, as the photons do
  (``specular.mirror_direction``, ``scatter.dielectric_bounce``), and a refracted eye ray's
  radiance takes the factor 1/eta^2 (``specular.radiance_scale``): eye rays carry
  radiance, not flux.
- **Russian roulette** picks the next bounce at every hit from the third on
  (:data:`ROULETTE_FROM`), with Jensen's probabilities P_x = max(rho_x * beta) / max(beta)
  for the path throughput beta (scaled down if they add up to more than 1): diffuse,
  mirror, dielectric or absorbed, and a surviving path's throughput is multiplied by
  rho_x / P_x. The expected value is unchanged, so the estimate stays unbiased; the
  largest channel of beta stays where it was (unless the probabilities had to be scaled
  down, or a refraction scaled the radiance), so paths do not grow brighter as they go.
  At the first two hits the same P_x are scaled to add up to 1, so that no path is
  absorbed there (roulette at a path's first hit throws away the whole of a pixel's
  indirect light with probability 1 - P: 0.43 on the red wall). Where roulette starts
  trades rays per path against noise; ``docs/performance.md`` gives the measurement
  behind the third hit. A path ends when it is absorbed or leaves the scene; a depth cap
  (:data:`MAX_DEPTH`) is only a safety net, and the paths it cuts are counted.
- **Samples**: the pixel jitter and the first two diffuse bounces of every path are
  randomised quasi-Monte Carlo (:mod:`photonmap.measure.pixel_samples`: Sobol points,
  shifted at random per pixel): each path is still an unbiased sample, but a pixel's
  samples spread evenly instead of clumping (``docs/validation.md`` gives what it
  gains). Each pixel's standard error comes from 4 independent replicates.

Where this departs from a textbook path tracer: diffuse surfaces are two-sided (as in
the photon mapper), and multiple importance sampling is used at glossy lobes alone (the
power heuristic between next-event estimation and the lobe's sample that meets a light,
:mod:`photonmap.glossy_passes`, so that a sharp lobe reflects a small light without
fireflies): elsewhere emitters are found by shadow rays from diffuse points and by
specular chains only, so a point light seen through glass (a caustic of a point light)
is beyond this path tracer; use a small area light. Glossy lobes are two-sided too, and
a glossy bounce is a fourth choice of the roulette, P_g after P_d, P_s and P_t.

Direct light is the renderer's own (:func:`photonmap.direct.direct_light`): one rule for
which points a light reaches, so that the two differ only in what the renderer estimates
from photons. The rest (path sampling, Russian roulette, specular chains) is its own, so
that a mistake in the renderer's shows up as a difference here.

Work and randomness: each sample pass (one path for every pixel) is a task
(:func:`sample_pass`, run by :func:`support.parallel.open_workers` on ``workers``
processes) with its own generator, child ``s`` of the passes' ``SeedSequence``, and the
random shifts of its replicate; the passes are added up in order, so the same seed gives
the same image whatever the number of workers, and the first ``s`` samples of a long run
are exactly a run of ``s`` samples.
"""

import time
from dataclasses import dataclass

import numpy as np

from ..glossy_passes import GlossyLobe, light_area_of_triangles
from ..render import eye_rays
from ..support.image import check_finite
from ..support.sampling import dot, take
from ..support.parallel import PassContext, open_workers, worker_count
from ..support.trace import offset_origin
from ..scene.texture import diffuse_reflectance
from .eye_paths import (Materials, add_direct_light, add_lobe_emission, bounce_directions,
                        choose_bounces, glossy_directions)
from .pixel_samples import (REPLICATES, ReplicateSums, pixel_shifts, replicate_of,
                            rotated, sobol_point)

MAX_DEPTH = 1024        # a safety net: Russian roulette ends paths long before
ROULETTE_FROM = 2       # the first two hits choose a bounce but never absorb
PASSES_AT_ONCE = 1      # sample passes handed to each worker at a time


@dataclass(frozen=True)
class ReferenceResult:
    """A path-traced image and how sure it is.

    Attributes
    ----------
    image : (height, width, 3) float32, each pixel's mean radiance [W / (m^2 sr)]
    variance : (height, width, 3) float64, the variance of each pixel's mean, estimated
        from its replicates (pixel_samples.ReplicateSums; s^2 / spp up to 4 spp, zero at
        1 spp) [(W / (m^2 sr))^2]
    spp : int, samples (paths) per pixel
    seed : int
    seconds : float, wall time of the sample passes
    cut : int, paths still alive at the depth cap (should be 0)
    """

    image: np.ndarray
    variance: np.ndarray
    spp: int
    seed: int
    seconds: float
    cut: int = 0

    @property
    def standard_error(self):
        """(height, width, 3) float64, the standard error of each pixel's mean."""
        return np.sqrt(self.variance)


@dataclass(frozen=True)
class SamplePass:
    """One path per pixel: what :func:`sample_passes` yields.

    Attributes
    ----------
    number : int, the pass (0, 1, ...), which is also the index of its seed
    radiance : (height * width, 3) float64, each pixel's sample [W / (m^2 sr)]
    cut : int, paths the depth cap ended
    """

    number: int
    radiance: np.ndarray
    cut: int


# The path tracer, one path per pixel

def trace_paths(scene, tracer, camera, pixel, materials, samples, *, rng,
                max_depth=MAX_DEPTH):
    """One path from the camera through each pixel in ``pixel``.

    Parameters
    ----------
    scene : Scene
    tracer : RayTracer
    camera : Camera, at the image size wanted
    pixel : (n,) int64, flat pixel indices ``row * width + column``
    materials : Materials, the scene's tables
    samples : (n, 6) float64 in [0, 1), each path's first uniform numbers: the pixel
        jitter, then the first and the second diffuse bounce (pixel_samples)
    rng : numpy.random.Generator, every other random number
    max_depth : int, the safety cap on bounces

    Returns
    -------
    radiance : (n, 3) float64, each path's estimate of its pixel [W / (m^2 sr)]
    cut : int, paths still alive at ``max_depth``
    """
    n = len(pixel)
    radiance = np.zeros((n, 3))
    origin, direction = eye_rays(camera, pixel, samples[:, 0:2])
    path = np.arange(n)                        # the sample each live path belongs to
    throughput = np.ones((n, 3))               # beta, the path's weight
    after_specular = np.ones(n, dtype=bool)    # the camera counts as specular
    lobe_pdf = np.zeros(n)                     # after a glossy bounce, its pdf (else 0)
    light_area = light_area_of_triangles(scene) if scene.has_glossy else None

    for depth in range(max_depth):
        if len(path) == 0:
            break
        hits = tracer.intersect(origin, direction)
        # A ray that leaves the scene sees nothing
        if not np.all(hits.hit):
            keep = np.flatnonzero(hits.hit)
            hits = hits.select(keep)
            direction = take(direction, keep)
            path = np.take(path, keep)
            lobe_pdf = np.take(lobe_pdf, keep)
            throughput = take(throughput, keep)
            after_specular = np.take(after_specular, keep)
        material = hits.material

        # Emitted light: seen by the camera, or through mirrors and glass
        entering = dot(direction, hits.geometric_normal) < 0.0   # arriving on the front
        seen = np.flatnonzero(entering & after_specular)
        if len(seen):
            radiance[np.take(path, seen)] += (take(throughput, seen) * take(
                materials.emission, np.take(material, seen)))
        if light_area is not None:  # or through a glossy lobe, weighted against NEE (MIS)
            add_lobe_emission(radiance, path, throughput, hits, direction, entering,
                              lobe_pdf, light_area, materials)

        # Next-event estimation at diffuse points
        side = np.where(entering, 1.0, -1.0)[:, None]
        normal = side * hits.shading_normal    # both normals on the side the ray came from
        geometric = side * hits.geometric_normal
        rho_d = diffuse_reflectance(scene, hits, material)
        lobe = None if light_area is None else GlossyLobe.at(scene, material, direction)
        add_direct_light(scene, tracer, radiance, path, throughput, hits.position, normal,
                         geometric, rho_d, rng=rng, glossy=lobe)

        # Russian roulette (not at the first two hits): diffuse, mirror, glass or absorbed
        rows = choose_bounces(throughput, rho_d, take(materials.specular, material),
                              take(materials.transmission, material),
                              absorb=depth >= ROULETTE_FROM, rng=rng,
                              rho_g=None if lobe is None else lobe.reflectance)
        weight = rows[4]
        diffuse_path = np.take(path, rows[0])
        u = (take(samples[:, 2 + 2 * depth:4 + 2 * depth], diffuse_path) if depth < 2
             else rng.random((len(diffuse_path), 2)))
        smooth = len(weight) - len(rows[3])         # the rows that are not glossy
        direction, lobe_pdf = glossy_directions(
            bounce_directions(direction, normal, geometric, entering,
                              np.take(materials.ior, material), rows[:3], weight[:smooth], u,
                              rng=rng), direction, normal, geometric, lobe, rows[3],
            weight[smooth:], rng=rng)
        alive = np.concatenate(rows[:4])
        throughput = take(throughput, alive) * weight
        after_specular = ((np.arange(len(alive)) >= len(rows[0]))
                          & (np.arange(len(alive)) < smooth))
        path = np.take(path, alive)
        origin = offset_origin(take(hits.position, alive), take(geometric, alive), direction,
                               tracer.epsilon)
    return radiance, len(path)


# The sample passes, a task each (support.parallel)

def sample_pass(context, chunk):
    """Task: the pass ``chunk = (number, seed)``, one path through every pixel.

    ``context`` holds the scene, its tracer, ``camera``, ``materials``, ``max_depth`` and
    ``shift_seeds`` (the SeedSequence of each replicate's per-pixel shifts).
    """
    number, seed = chunk
    camera = context.camera
    pixels = camera.width * camera.height
    replicate, index = replicate_of(number)
    samples = rotated(sobol_point(index), pixel_shifts(context.shift_seeds[replicate],
                                                       pixels))
    radiance, cut = trace_paths(context.scene, context.tracer, camera, np.arange(pixels),
                                context.materials, samples, rng=np.random.default_rng(seed),
                                max_depth=context.max_depth)
    return SamplePass(number, radiance, cut)


def sample_passes(scene, spp, *, seed=1, width=None, height=None, workers=2,
                  max_depth=MAX_DEPTH):
    """Yield :class:`SamplePass` es, one path per pixel each, in order, ``spp`` of them.

    ``SeedSequence(seed)`` has two children: the first's child ``s`` is pass ``s``'s
    generator, the second's REPLICATES (4) children the replicates' shifts. The passes are
    tasks (:func:`sample_pass`) run on ``workers`` (a number of processes, or workers already
    open: :func:`support.parallel.open_workers`), one per worker at a time, so that each
    pass is yielded about when it is done.
    """
    camera = scene.camera.resized(width or scene.camera.width, height or scene.camera.height)
    root, shifts = np.random.SeedSequence(seed).spawn(2)
    context = PassContext(scene, camera=camera, materials=Materials.of(scene),
                          max_depth=max_depth, shift_seeds=shifts.spawn(REPLICATES))
    with open_workers(workers) as opened:
        group = PASSES_AT_ONCE * worker_count(opened)
        for start in range(0, spp, group):
            numbers = range(start, min(start + group, spp))
            # Children are spawned in order, a group at a time: child s is pass s's seed
            chunks = list(zip(numbers, root.spawn(len(numbers))))
            yield from opened.run(sample_pass, context, chunks)


def path_trace(scene, spp, *, seed=1, width=None, height=None, workers=2, progress=None,
               max_depth=MAX_DEPTH):
    """Render ``scene`` with the reference path tracer.

    Parameters
    ----------
    scene : Scene
    spp : int, paths per pixel (>= 1)
    seed : int, the seed every random number comes from
    width, height : int or None, the image size (None: the scene camera's)
    workers : int, processes, or workers already open (the image does not depend on it)
    progress : callable or None, called with 1 after each sample pass
    max_depth : int, the safety cap on bounces

    Returns
    -------
    ReferenceResult
    """
    if spp < 1:
        raise ValueError("spp must be at least 1")
    width = width or scene.camera.width
    height = height or scene.camera.height
    start = time.perf_counter()
    sums = ReplicateSums(width * height)
    cut = 0
    for sample in sample_passes(scene, spp, seed=seed, width=width, height=height,
                                workers=workers, max_depth=max_depth):
        sums.add(sample.number, sample.radiance)
        cut += sample.cut
        if progress is not None:
            progress(1)
    mean = sums.mean()
    variance = sums.variance()
    image = check_finite(mean.reshape(height, width, 3), f"path trace of {scene.name}")
    return ReferenceResult(image.astype(np.float32), variance.reshape(height, width, 3),
                           spp, seed, time.perf_counter() - start, cut)
