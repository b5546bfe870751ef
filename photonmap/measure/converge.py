"""Error against run time: every method, at growing effort, against the right answer.

Photon mapping trades noise for bias; this module measures the trade instead of asserting
it. Each method runs at growing effort until its time budget is spent, and each image is
compared with the scene's exact image (:mod:`photonmap.closed_form`) or a reference
(Mitsuba's for ``cornell``, a file given, or one path-traced on the fly):

- ``photons``: the global photon map looked at directly (``render`` mode photons), k
  nearest photons, at 4x more photons each time (a render's eye rays and gathers cost
  the same at any photon count, so doubling would hardly move along the time axis);
- ``jensen``: Jensen's full render (``render.render`` at the scene's other defaults:
  shadow rays for direct light, caustics from the caustic map where there are mirrors or
  glass) with the global map looked up directly for indirect light, at 4x more photons
  each time;
- ``final-gather``: the same with final gathering for indirect light, at 4x more photons
  and 2x more gather rays (from 8) each time;
- ``fixed-radius``: photon mapping with one fixed radius, the photons of more and more
  passes added up (progressive photon mapping with alpha = 1), at 2x more passes;
- ``ppm``: stochastic progressive photon mapping (alpha = 2/3), at 2x more passes;
- ``path``: the reference path tracer, at 2x more samples per pixel.

Measures, per method and setting, over S seeds (w = 1 / (ref^2 + 0.01) per pixel and
channel, the weight of ``image.relative_mse``):

- seconds: the mean wall time of one run (for the progressive methods and the path
  tracer, the time to reach that many passes or samples in one run);
- RMSE and relative MSE: the mean over the seeds of each run's;
- variance: ``mean(w s^2)``, s^2 the pixel's sample variance over the seeds;
- bias squared: ``mean(w (mean image - ref)^2) - variance / S``, the part of the error
  no number of seeds removes (clipped at 0; it includes the reference's own noise).

So relative MSE ~ bias squared + variance. Both need S >= 2; with one seed they are empty.
"""

import importlib.resources
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .closed_form import exact_image
from .report import METHODS, Measurement, plot, table_header, table_row, write_csv
from ..support.image import RELATIVE_OFFSET, read_image, relative_mse, rmse, save_image
from .progressive import ProgressiveSettings, progressive_passes
from .reference import path_trace, sample_passes
from ..render import RenderSettings, render
from ..scene import SceneError

DATA = Path(str(importlib.resources.files("photonmap.data")))    # tests/data, installed
REFERENCE_FILES = {"cornell": DATA / "cornell-256.npy",      # Mitsuba 3, 8192 spp
                   "cornell-spheres": DATA / "cornell-spheres-256.npy"}
REFERENCE_NOISE = {"cornell": 4e-5, "cornell-spheres": 2.7e-4}   # their own relative MSE
                                                                 # (tests/data/README.md)
FIRST_PHOTONS = 31_250          # the photon counts of the render methods: 31,250 x 4^i
PHOTON_STEP = 4
FIRST_GATHER_RAYS = 8           # final gathering's rays per gather point: 8 x 2^i
REFERENCE_SEED = 1_000_003      # a reference made here never shares the methods' seeds


@dataclass(frozen=True)
class ConvergeSettings:
    """What converge runs.

    Attributes
    ----------
    methods : tuple of str, from METHODS
    seconds : float, each method's budget per seed: its effort grows while the next
        step is expected to fit
    seeds : int, independent runs of each setting (2 or more for bias and variance)
    width, height : int or None, the image size (None: the scene camera's)
    workers : int, threads
    ppm_photons : int, photons per pass of the progressive methods
    reference_spp : int, samples per pixel of a reference made on the fly
    """

    methods: tuple = METHODS
    seconds: float = 45.0
    seeds: int = 2
    width: int = None
    height: int = None
    workers: int = 2
    ppm_photons: int = 100_000
    reference_spp: int = 1024


# The error of a setting, from its images over the seeds

def measure(method, setting, effort, images, seconds, reference):
    """A :class:`Measurement` from the images (one per seed) of one setting."""
    images = np.asarray(images, dtype=np.float64)               # (S, h, w, 3)
    weight = 1.0 / (reference**2 + RELATIVE_OFFSET)
    seeds = len(images)
    if seeds >= 2:
        variance = float(np.mean(weight * images.var(axis=0, ddof=1)))
        bias2 = max(float(np.mean(weight * (images.mean(axis=0) - reference) ** 2))
                    - variance / seeds, 0.0)
    else:
        variance = bias2 = math.nan
    return Measurement(method, setting, float(effort), float(np.mean(seconds)),
                       float(np.mean([rmse(image, reference) for image in images])),
                       float(np.mean([relative_mse(image, reference) for image in images])),
                       bias2, variance, seeds)


# Each method at growing effort
#
# Each yields (setting, effort, image, seconds) at growing effort (2x or 4x). With a
# ``budget`` [s] it stops once the next step is not expected to fit; with None it goes on
# for as long as the caller asks (the other seeds follow the first seed's steps). The
# seconds count rendering only, not the time the caller spends between steps.

def render_steps(scene, settings, seed, budget, mode, gather_rays=0):
    """render() at 31,250 x 4^i photons (and, with final gathering, 8 x 2^i gather rays),
    a new render each time, the scene's other defaults kept.

    The next step is expected to take ``t_last * max(t_last / t_before, 1)`` (twice the
    first after the first): a render's eye rays, shadow rays and gathers cost the same at
    any photon count, so the time grows slowly at first.
    """
    photons = FIRST_PHOTONS
    rays = gather_rays
    spent = 0.0
    times = []
    while True:
        if budget is not None and times:
            growth = 2.0 if len(times) == 1 else max(times[-1] / times[-2], 1.0)
            if spent + growth * times[-1] > budget:
                return
        render_settings = RenderSettings.for_scene(
            scene, photons=photons, mode=mode, gather_rays=rays, seed=seed,
            width=settings.width, height=settings.height, workers=settings.workers)
        start = time.perf_counter()
        result = render(scene, render_settings)
        times.append(time.perf_counter() - start)
        spent += times[-1]
        setting = f"photons={photons}" + (f",rays={rays}" if rays else "")
        yield setting, photons, result.image, times[-1]
        photons *= PHOTON_STEP
        rays *= 2


def progressive_steps(scene, settings, seed, alpha, budget):
    """One progressive run, read after 1, 2, 4, ... passes."""
    run = ProgressiveSettings(passes=1 << 30, photons=settings.ppm_photons, alpha=alpha,
                              seed=seed, width=settings.width, height=settings.height,
                              workers=settings.workers)
    shape = image_shape(scene, settings)
    rendering = 0.0
    resumed = time.perf_counter()
    for statistics in progressive_passes(scene, run):
        rendering += time.perf_counter() - resumed
        passes = statistics.passes
        if passes & (passes - 1) == 0:                          # a power of two
            yield (f"passes={passes}", passes, statistics.radiance().reshape(shape),
                   rendering)
            # the next reading comes after as many passes again as were done
            if budget is not None and 2.0 * rendering > budget:
                return
        resumed = time.perf_counter()


def path_steps(scene, settings, seed, budget):
    """One path-tracing run, read after 1, 2, 4, ... samples per pixel (from the first
    power of two >= workers: that many samples are traced at once)."""
    height, width, _ = image_shape(scene, settings)
    total = np.zeros((width * height, 3))
    rendering = 0.0
    resumed = time.perf_counter()
    for sample in sample_passes(scene, 1 << 30, seed=seed, width=width, height=height,
                                workers=settings.workers):
        total += sample.radiance
        rendering += time.perf_counter() - resumed
        spp = sample.number + 1
        if spp & (spp - 1) == 0 and spp >= settings.workers:
            yield f"spp={spp}", spp, (total / spp).reshape(height, width, 3), rendering
            if budget is not None and 2.0 * rendering > budget:
                return
        resumed = time.perf_counter()


def method_steps(method, scene, settings, seed, budget):
    """The (setting, effort, image, seconds) steps of one method and seed."""
    if method == "photons":
        return render_steps(scene, settings, seed, budget, "photons")
    if method == "jensen":
        return render_steps(scene, settings, seed, budget, "full")
    if method == "final-gather":
        return render_steps(scene, settings, seed, budget, "full", FIRST_GATHER_RAYS)
    if method == "fixed-radius":
        return progressive_steps(scene, settings, seed, 1.0, budget)
    if method == "ppm":
        return progressive_steps(scene, settings, seed, 2.0 / 3.0, budget)
    if method == "path":
        return path_steps(scene, settings, seed, budget)
    raise ValueError(f"unknown method {method!r}: choose from {', '.join(METHODS)}")


def image_shape(scene, settings):
    return (settings.height or scene.camera.height, settings.width or scene.camera.width, 3)


# The reference: exact, a file, or path-traced now

@dataclass(frozen=True)
class Reference:
    """What the methods are measured against.

    Attributes
    ----------
    image : (height, width, 3) float64
    source : str, where it came from
    noise : float, its own expected relative MSE against the truth (0 if exact)
    """

    image: np.ndarray
    source: str
    noise: float


def block_average(image, height, width, source):
    """``image`` at height x width by averaging blocks of pixels: a box-filtered
    reference at a size that divides its own is exactly the box-filtered image there."""
    big_height, big_width, _ = image.shape
    if (big_height, big_width) == (height, width):
        return image
    if big_height % height or big_width % width or big_height // height != big_width // width:
        raise SceneError(source, "--size", f"{width}x{height} does not divide the "
                                           f"reference's {big_width}x{big_height}")
    factor = big_height // height
    return image.reshape(height, factor, width, factor, 3).mean(axis=(1, 3))


def load_reference_file(path, height, width):
    """A reference image from a .npy, .exr or .hdr file, block-averaged to height x width."""
    path = Path(path)
    if not path.exists():
        raise SceneError(path, "--reference", "no such file")
    try:
        image = read_image(path)
    except Exception as error:  # numpy and OpenEXR raise several kinds for a bad file
        raise SceneError(path, "--reference", f"not a .npy, .exr or .hdr image "
                                              f"({error})") from None
    if not np.all(np.isfinite(image)):
        raise SceneError(path, "--reference", "holds NaN or Inf")
    return block_average(image, height, width, path)


def find_reference(scene, settings, reference_file=None, out=None, say=print):
    """The reference image: ``reference_file``, else the closed form, else the scene's
    known reference (``cornell``, ``cornell-spheres``: Mitsuba's), else the path tracer at
    reference_spp (written to ``out``/SCENE-reference.exr, and .npy, so it can be given
    next time)."""
    height, width, _ = image_shape(scene, settings)
    if reference_file is not None:
        return Reference(load_reference_file(reference_file, height, width),
                         f"file {reference_file}", 0.0)
    exact = exact_image(scene, width, height)
    if exact is not None:
        return Reference(exact, "closed form (photonmap.closed_form)", 0.0)
    known = REFERENCE_FILES.get(scene.name)
    if known is not None and known.exists():
        # A block mean of f x f pixels has about 1/f^2 of their noise
        noise = REFERENCE_NOISE.get(scene.name, 0.0) * (height / scene.camera.height) ** 2
        return Reference(load_reference_file(known, height, width), f"file {known}", noise)
    say(f"reference: path tracing {scene.name} at {settings.reference_spp} spp ...")
    result = path_trace(scene, settings.reference_spp, seed=REFERENCE_SEED, width=width,
                        height=height, workers=settings.workers)
    image = result.image.astype(np.float64)
    noise = float(np.mean(result.variance / (image**2 + RELATIVE_OFFSET)))
    source = f"path tracer, {settings.reference_spp} spp, seed {REFERENCE_SEED}"
    if out is not None:
        written = save_image(Path(out) / f"{scene.name}-reference.png", result.image)
        source += f" (saved as {written[1]})"
    say(f"reference: {result.seconds:.1f} s, its own relative MSE about {noise:.2g}")
    return Reference(image, source, noise)


# The whole comparison

def converge(scene, settings=None, *, reference_file=None, out=None, say=print):
    """Run every method at growing effort against the reference; write CSV and plot.

    Parameters
    ----------
    scene : Scene
    settings : ConvergeSettings
    reference_file : path or None, a .npy, .exr or .hdr reference image
    out : path or None, the directory for SCENE-converge.csv and .png (None: write
        nothing)
    say : callable, prints the table as it goes

    Returns
    -------
    measurements : list of Measurement
    written : list of Path
    """
    settings = settings or ConvergeSettings()
    for method in settings.methods:
        if method not in METHODS:
            raise SceneError("converge", "--methods",
                             f"unknown method {method!r} (known: {', '.join(METHODS)})")
    if settings.seeds < 1:
        raise SceneError("converge", "--seeds", "must be at least 1")
    if out is not None:
        Path(out).mkdir(parents=True, exist_ok=True)
    reference = find_reference(scene, settings, reference_file, out, say)
    height, width, _ = reference.image.shape
    say(f"{scene.name}: {width}x{height}, reference: {reference.source}")
    say(f"each method {settings.seconds:g} s per seed, {settings.seeds} seed(s); "
        f"{os.cpu_count()} CPUs")
    say(table_header())
    measurements = []
    for method in settings.methods:
        runs = [method_steps(method, scene, settings, seed,
                             settings.seconds if seed == 1 else None)
                for seed in range(1, settings.seeds + 1)]
        try:
            for first in runs[0]:           # the first seed sets the pace
                steps = [first] + [next(run) for run in runs[1:]]
                row = measure(method, first[0], first[1], [step[2] for step in steps],
                              [step[3] for step in steps], reference.image)
                measurements.append(row)
                say(table_row(row))
        finally:
            for run in runs:
                run.close()
    written = []
    if out is not None:
        written.append(write_csv(Path(out) / f"{scene.name}-converge.csv", scene,
                                 measurements))
        written.append(plot(Path(out) / f"{scene.name}-converge.png", scene, measurements,
                            reference, settings))
    return measurements, written
