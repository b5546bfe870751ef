"""Progressive photon mapping: the bias goes away as the passes add up.

Hachisuka and Jensen, "Stochastic progressive photon mapping" (SIGGRAPH Asia 2009), after
Hachisuka, Ogaki and Jensen, "Progressive photon mapping" (2008). Photon mapping with a
fixed radius r converges to the wrong answer, the light blurred over discs of radius r;
with a fixed k its noise never falls below that of k photons. Progressive photon mapping
shrinks each pixel's radius as photons arrive, slowly enough that the photon count in the
disc still grows, so both the bias and the noise go to zero:

1. **Visible points.** Each pass traces one jittered eye ray per pixel through mirrors
   and glass to its first diffuse point x (a new point each pass: that is what makes it
   *stochastic* PPM, which estimates the pixel's mean, not one point's light).
2. **A photon pass.** M photons are shot and stored (``passes.photon_pass``); for
   pixel i the M_i photons within R_i of its visible point bring the flux
   ``Phi_i = sum_p f_r(x) dPhi_p`` (times the eye path's weight).
3. **Shrink the radius** (alpha in (0, 1), default 2/3), keeping only a fraction alpha of
   the new photons' "count":

       N_{i+1} = N_i + alpha M_i
       R_{i+1} = R_i sqrt((N_i + alpha M_i) / (N_i + M_i))
       tau_{i+1} = (tau_i + Phi_i) (R_{i+1} / R_i)^2

4. **The estimate** after P passes: ``L_i = tau_i / (C_i pi R_i^2)``, C_i the sum over
   the passes of the share f of each pass's disc that lies on the surface
   (``visible_points.disc_coverage``; 1 where the disc is all on it, so C_i = P on open
   surfaces, as in the paper: each pass's photons carry the lights' whole power between
   them, so the passes are averaged).

alpha = 1 keeps the radius: fixed-radius photon mapping with photons accumulated over
the passes, which converges to its bias (converge shows both).

Where this departs from the paper: direct light at the visible points comes from shadow
rays, as in the Jensen renderer (and pbrt's SPPM), and the photons that reached their
surface straight from a light are left out of the estimate; ``shadow_rays=False`` takes
all light from the photons, as the 2008 paper does. Emitted light seen by the camera (or
through mirrors and glass) is added along the eye path. Photons count for a pixel only if
their surface normal agrees with the visible point's (``gather.DEFAULT_NORMAL_COS``), as
in the renderer's gather, and only within R/4 of the visible point's tangent plane
(``visible_points.SLAB``), so that a parallel surface close by does not lend its photons
(on ``cornell`` the light hangs 1 cm under the ceiling); and the disc's area is
f pi R^2, not pi R^2, f the share of the disc that lies on surface open to the visible
point (``visible_points.disc_coverage``): within R of an edge, a corner or an object
standing on the surface, where the disc leaves the surface or runs under the object,
the paper's estimate is dark by up to half, and its squared bias falls only as fast as
R, the width of that strip (passes^(-1/6)). (Beyond Hachisuka and Jensen.) What is left
is the blur of light that changes within R, at a shadow's edge above all: that bias too
goes with R, so it falls, slowly. Each pass's eye rays are placed in their pixels by a
shifted Sobol point (``visible_points.pass_jitter``), so that a pixel's passes spread
evenly over it; that matters most where a pixel straddles an edge, the light's above all,
which some of its eye rays see and others do not. (Beyond Hachisuka and Jensen, who
jitter each pass independently.) The first radius R_0 is the median distance from the
visible points of a sample of the pixels to their ``initial_photons``-th nearest photon
of the first pass, direct ones included (:func:`initial_radius`).

Work and randomness: ``SeedSequence(settings.seed)`` has two children. Pass p draws from
child p of the first, its photons from one child of that (``passes.photon_pass``, chunks
of its own), its eye rays from another, spawned for chunks of EYE_CHUNK pixels; where in
its pixel pass p's eye ray goes is point p of the Sobol sequence shifted by the pixel's
own random shift, drawn once for the run from the second child
(``visible_points.pass_jitter``, as the path tracer's ``pixel_samples``). The eye chunks
are tasks (``visible_points.pixel_task``: visible points, direct light, coverage and
gather) on the same workers as the photon chunks (``support.parallel``), opened once for the whole run; so
the same seed gives the same image whatever the workers, and a run of P passes is the
first P passes of any longer run.
"""

import os
import time
from dataclasses import dataclass, field, replace

import numpy as np
from scipy.spatial import cKDTree

from ..gather import DEFAULT_NORMAL_COS
from ..passes import photon_pass
from ..scatter import DEFAULT_MAX_BOUNCES
from ..support.image import check_finite
from ..support.parallel import PassContext, open_workers, run_tasks, worker_count
from ..support.progress import Timer, progress_bar
from ..support.trace import RayTracer
from .eye_paths import Materials
from .visible_points import (COVERAGE_PROBES, PixelPass, pixel_shifts_of_run, pixel_task,
                             trace_visible_points)

DEFAULT_ALPHA = 2.0 / 3.0
EYE_CHUNK = 1 << 14          # pixels per eye task: the unit of seeding of the eye rays
RADIUS_SAMPLE = 16           # R_0 is measured at the visible points of every 16th pixel


@dataclass(frozen=True)
class ProgressiveSettings:
    """What a progressive render does and how long it may take.

    Attributes
    ----------
    passes : int, the most photon passes
    seconds : float or None, a time budget: no pass starts that would end after it
    photons : int, photons emitted per pass
    alpha : float in (0, 1], the fraction of new photons kept in the count N
    initial_radius : float or None, R_0 [m]; None: from the first pass (``initial_photons``)
    initial_photons : float, photons (of all, direct ones included) R_0 holds at the
        median visible point of the first pass, when initial_radius is None
    shadow_rays : bool, direct light from shadow rays (True) or from the photons (False)
    normal_cos : float, least n_p . n for a photon to count at a visible point
    seed : int, the one seed every random number comes from
    width, height : int or None, the image size; None: the scene camera's
    workers : int, processes for the photon and eye chunks (or workers already open)
    max_bounces : int, the photon bounce cap
    max_depth : int, the most mirror and glass bounces of an eye ray
    """

    passes: int = 64
    seconds: float = None
    photons: int = 100_000
    alpha: float = DEFAULT_ALPHA
    initial_radius: float = None
    initial_photons: float = 50.0
    shadow_rays: bool = True
    normal_cos: float = DEFAULT_NORMAL_COS
    seed: int = 1
    width: int = None
    height: int = None
    workers: int = field(default_factory=lambda: os.cpu_count() or 1)
    max_bounces: int = DEFAULT_MAX_BOUNCES
    max_depth: int = 64


@dataclass
class PixelStatistics:
    """Each pixel's running estimate (mutable: one pass after another updates it).

    Attributes
    ----------
    radius : (n,) float64, R_i [m]
    count : (n,) float64, N_i, the photons the estimate counts (alpha-weighted)
    flux : (n, 3) float64, tau_i, the flux gathered within R_i, times f_r and the eye
        path's weight [W / sr]
    coverage : (n,) float64, C_i, the sum over the passes of the share of each pass's disc
        on the surface (1 a pass without a visible point)
    direct : (n, 3) float64, emitted and (with shadow rays) direct radiance, summed
        over the passes [W / (m^2 sr)]
    passes : int, the passes done
    photons : int, the photons emitted so far
    initial_radius : float, R_0 [m]
    """

    radius: np.ndarray
    count: np.ndarray
    flux: np.ndarray
    coverage: np.ndarray
    direct: np.ndarray
    passes: int = 0
    photons: int = 0
    initial_radius: float = 0.0

    @staticmethod
    def start(n, initial_radius):
        return PixelStatistics(np.full(n, float(initial_radius)), np.zeros(n),
                               np.zeros((n, 3)), np.zeros(n), np.zeros((n, 3)),
                               initial_radius=float(initial_radius))

    def radiance(self):
        """(n, 3) float64: ``direct / P + tau / (C pi R^2)`` [W / (m^2 sr)]."""
        if self.passes == 0:
            return np.zeros_like(self.direct)
        area = np.pi * self.radius**2 * np.maximum(self.coverage, 1.0 / COVERAGE_PROBES)
        return self.direct / self.passes + self.flux / area[:, None]


@dataclass
class ProgressiveResult:
    """A progressive render and what it took.

    Attributes
    ----------
    image : (height, width, 3) float32, linear radiance [W / (m^2 sr)]
    settings : ProgressiveSettings, with the size and R_0 filled in
    plan : list of str
    timings : dict, seconds per part, added up over the passes
    passes : int, the passes done
    photons : int, the photons emitted in all
    radius : (height, width) float64, each pixel's last radius [m]
    """

    image: np.ndarray
    settings: ProgressiveSettings
    plan: list
    timings: dict
    passes: int
    photons: int
    radius: np.ndarray = field(repr=False, default=None)


# Step 3: shrink the radii

def update_statistics(statistics, found, alpha):
    """One pass's photons into each pixel's (N, R, tau, C), Hachisuka and Jensen's update.

    ``N' = N + alpha M``, ``R' = R sqrt((N + alpha M) / (N + M))``,
    ``tau' = (tau + Phi) (R' / R)^2`` with ``Phi`` = the visible point's weight times the
    photons' flux (``found``: a :class:`PixelPass`), and ``C' = C + f``. Pixels without a
    visible point (or without photons) keep their radius; those without a visible point
    add 1 to C (their pass found no light, over the whole disc).
    """
    pixel = found.pixel
    count = found.count
    n_old = statistics.count[pixel]
    total = n_old + count
    ratio = np.where(total > 0, (n_old + alpha * count) / np.where(total > 0, total, 1.0),
                     1.0)
    statistics.count[pixel] = n_old + alpha * count
    statistics.radius[pixel] *= np.sqrt(ratio)
    statistics.flux[pixel] = (statistics.flux[pixel] + found.flux) * ratio[:, None]
    statistics.coverage += 1.0
    statistics.coverage[pixel] += found.coverage - 1.0


# The whole method, pass after pass

def initial_radius(scene, tracer, camera, materials, photon_position, settings, seed):
    """R_0: the median, over the visible points of every RADIUS_SAMPLE-th pixel (traced
    from ``seed``), of the distance to their ``initial_photons``-th nearest photon of the
    first pass (all its photons, direct ones included), at most 0.1 x the scene's size;
    0.01 x the scene's size if there are no photons or no visible points.

    One radius for every pixel, as in the paper, but measured where the camera looks:
    the density of the light on the surfaces the pixels see, not over the whole scene.
    (Indirect photons alone would be too few where indirect light is faint, and a
    caustic would start blurred over metres.)
    """
    if settings.initial_radius:
        return float(settings.initial_radius)
    pixel = np.arange(0, camera.width * camera.height, RADIUS_SAMPLE)
    points, _ = trace_visible_points(scene, tracer, camera, pixel, materials,
                                     rng=np.random.default_rng(seed), shadow_rays=False,
                                     max_depth=settings.max_depth)
    largest = 0.1 * scene.extent
    if len(photon_position) == 0 or len(points.position) == 0:
        return 0.01 * scene.extent
    k = int(min(max(settings.initial_photons, 1), len(photon_position)))
    distance, _ = cKDTree(photon_position).query(points.position, k=[k],
                                                 distance_upper_bound=largest)
    distance = np.minimum(distance[:, 0], largest)
    return float(max(np.median(distance), 1e-6 * scene.extent))


def one_pass(scene, settings, context, workers, seed, statistics, timer):
    """Photons, then every eye chunk, then the update: one pass, ``seed`` its
    SeedSequence (three children: photons, eye rays, R_0). Returns the statistics
    (started at R_0 on the first pass)."""
    number = 0 if statistics is None else statistics.passes
    photon_seed, eye_seed, radius_seed = seed.spawn(3)
    camera = context.camera
    pixels = camera.width * camera.height
    with timer("emit + scatter"):
        photons, _ = photon_pass(scene, settings.photons, seed=photon_seed,
                                 max_bounces=settings.max_bounces, workers=workers,
                                 tracer=context.tracer)
        if statistics is None:
            statistics = PixelStatistics.start(pixels, initial_radius(
                scene, context.tracer, camera, context.materials, photons.position,
                settings, radius_seed))
        if settings.shadow_rays:
            photons = photons.select(photons.bounces >= 1)
    with timer("eye rays, discs and gather"):
        firsts = range(0, pixels, EYE_CHUNK)
        chunks = [(first, min(first + EYE_CHUNK, pixels), chunk_seed, number)
                  for first, chunk_seed in zip(firsts, eye_seed.spawn(len(firsts)))]
        context.shared.update(radius=statistics.radius, photon_tree=cKDTree(photons.position),
                              photon_normal=photons.normal, photon_power=photons.power)
        found = PixelPass.concatenate(run_tasks(pixel_task, context, chunks,
                                                workers=workers))
    update_statistics(statistics, found, settings.alpha)
    statistics.direct += found.direct
    statistics.passes += 1
    statistics.photons += settings.photons
    return statistics


def progressive_passes(scene, settings, *, tracer=None, timer=None):
    """Run passes of stochastic progressive photon mapping, yielding after each one.

    Yields the same :class:`PixelStatistics` object, updated, after every pass, until
    ``settings.passes`` are done or the next pass would end after ``settings.seconds``.
    The caller reads ``statistics.radiance()`` whenever it likes; ``timer`` (a
    support.progress.Timer) adds up the seconds of each part.
    """
    if not 0.0 < settings.alpha <= 1.0:
        raise ValueError(f"alpha must lie in (0, 1], not {settings.alpha}")
    camera = scene.camera.resized(settings.width or scene.camera.width,
                                  settings.height or scene.camera.height)
    timer = timer or Timer()
    start = time.perf_counter()
    # Child p of the first child is pass p's seed; the second seeds the pixels' shifts
    root, shift_seed = np.random.SeedSequence(settings.seed).spawn(2)
    statistics = None
    last_pass = 0.0
    with open_workers(settings.workers) as workers:
        # The tasks read the settings as numbers: open workers stay here
        context = PassContext(
            scene, camera=camera, materials=Materials.of(scene),
            pixel_shift=pixel_shifts_of_run(shift_seed, camera.width * camera.height),
            settings=replace(settings, workers=worker_count(workers)),
        ).with_tracer(tracer or RayTracer(scene, workers=1))
        for number in range(settings.passes):
            elapsed = time.perf_counter() - start
            if (settings.seconds is not None and number > 0
                    and elapsed + last_pass > settings.seconds):
                break
            pass_start = time.perf_counter()
            statistics = one_pass(scene, settings, context, workers, root.spawn(1)[0],
                                  statistics, timer)
            last_pass = time.perf_counter() - pass_start
            yield statistics


def render_progressive(scene, settings=None, *, progress=False):
    """Render ``scene`` with stochastic progressive photon mapping.

    Parameters
    ----------
    scene : Scene
    settings : ProgressiveSettings, or None for the defaults
    progress : bool, a progress bar over the passes (stderr)

    Returns
    -------
    ProgressiveResult
    """
    settings = settings or ProgressiveSettings()
    width = settings.width or scene.camera.width
    height = settings.height or scene.camera.height
    settings = replace(settings, width=width, height=height)
    timer = Timer()
    with timer("ray tracer (Embree build)"):
        tracer = RayTracer(scene, workers=1)
    with progress_bar(progress, settings.passes, "passes") as advance:
        for statistics in progressive_passes(scene, settings, tracer=tracer, timer=timer):
            if advance is not None:
                advance(1)
    image = check_finite(statistics.radiance().reshape(height, width, 3),
                         f"progressive render of {scene.name}")
    given = settings.initial_radius is not None
    settings = replace(settings, initial_radius=statistics.initial_radius,
                       workers=worker_count(settings.workers))
    plan = progressive_plan(scene, settings, statistics, given)
    return ProgressiveResult(image.astype(np.float32), settings, plan, timer.seconds,
                             statistics.passes, statistics.photons,
                             statistics.radius.reshape(height, width))


def progressive_plan(scene, settings, statistics, given):
    """The plan lines of a progressive render: passes, radii, direct light, mirrors."""
    plan = [f"progressive photon mapping: {statistics.passes} passes of "
            f"{settings.photons:,} photons ({statistics.photons:,} in all), alpha "
            f"{settings.alpha:.3g}" + (" (fixed radius)" if settings.alpha == 1 else ""),
            f"initial radius: {statistics.initial_radius:.4g} m " + (
                "(given)" if given else f"(the median, at the visible points of every "
                                        f"{RADIUS_SAMPLE}th pixel, of the distance to the "
                                        f"{settings.initial_photons:g}th nearest photon "
                                        "of the first pass)"),
            "disc areas: the share on the surface measured by "
            f"{COVERAGE_PROBES} probe rays a visible point a pass",
            f"radius after the last pass: median {np.median(statistics.radius):.4g} m, "
            f"smallest {np.min(statistics.radius):.4g} m",
            "direct light: " + ("shadow rays; photons straight from a light left out"
                                if settings.shadow_rays else "from the photons"),
            "specular surfaces: eye rays follow mirrors and glass to a diffuse point"
            if scene.has_specular else
            "specular recursion: left out (no specular or refractive surface)"]
    if settings.seconds is not None and statistics.passes < settings.passes:
        plan.append(f"time budget {settings.seconds:g} s: stopped after "
                    f"{statistics.passes} of {settings.passes} passes")
    return plan
