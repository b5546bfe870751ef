"""What each sub-command of ``python -m photonmap`` does, once its arguments are parsed.

``__main__.py`` holds the argument table and hands each sub-command's parsed arguments
to its ``command_*`` function here, which loads the scene, checks what the options
alone cannot, runs the pass and prints what it did. Each returns the exit status; a
scene or option that cannot be used raises SceneError, which ``main`` prints as one line.
"""

import os
import sys
import time
from dataclasses import replace
from pathlib import Path

from .measure.budget import render_in_seconds
from .render import RenderSettings, render
from .support.image import save_image
from .support.parallel import open_workers, worker_count
from .scene import SCENE_DIR, SceneError, list_scenes, load_scene


def workers_from(arguments):
    """The workers --workers and --cluster ask for, open while the command uses them.

    The program forks its local processes (``arguments.fork_workers``): it opens them
    before anything here runs Embree (support/processes.py)."""
    return open_workers(arguments.workers or os.cpu_count() or 1, cluster=arguments.cluster,
                        fork=arguments.fork_workers)


def settings_from(arguments, scene):
    width, height = arguments.size or (None, None)
    if arguments.max_radius is not None and not 0.0 < arguments.max_radius < float("inf"):
        raise SceneError("--max-radius", "max_radius",
                         f"must be a positive length, not {arguments.max_radius}")
    return RenderSettings.for_scene(
        scene, photons=arguments.photons, k=arguments.k, spp=arguments.spp,
        gather_spp=arguments.gather_spp, max_radius=arguments.max_radius,
        caustic_photons=getattr(arguments, "caustic_photons", None),
        gather_rays=getattr(arguments, "gather_rays", None),
        filter=arguments.filter, width=width, height=height, seed=arguments.seed,
        workers=arguments.workers or None, mode=getattr(arguments, "mode", None))


def report(result, written, seconds):
    """The plan and the seconds per pass, as a table."""
    lines = ["", "plan:"] + [f"  {line}" for line in result.plan]
    parts = getattr(result, "worker_seconds", None) or {}     # progressive has none
    lines += ["", f"  {'pass':<32}{'seconds':>9}"]
    lines += [f"  {name:<32}{value:9.2f}" for name, value in result.timings.items()
              if name not in parts]
    if parts:
        lines += ["  its parts, added up over the tiles (and so over the workers):"]
        lines += [f"    {name:<30}{value:9.2f}" for name, value in parts.items()]
    lines += [f"  {'total (wall)':<32}{seconds:9.2f}", ""]
    lines += [f"wrote {path}" for path in written]
    return "\n".join(lines)


def command_render(arguments):
    if arguments.progressive:
        return command_progressive(arguments)
    scene = load_scene(arguments.scene)
    settings = settings_from(arguments, scene)
    start = time.perf_counter()
    if arguments.seconds is not None and not arguments.seconds > 0:
        raise SceneError("--seconds", "seconds", "the time budget must be positive")
    with workers_from(arguments) as workers:
        settings = replace(settings, workers=worker_count(workers))
        if arguments.seconds is None:
            result = render(scene, settings, progress=not arguments.no_progress,
                            workers=workers)
        else:
            result = render_in_seconds(scene, settings, arguments.seconds, workers=workers,
                                       progress=not arguments.no_progress)
        out = Path(arguments.out) if arguments.out else Path(f"{scene.name}.png")
        written = save_image(out, result.image)
        if arguments.components:
            # Each of Jensen's terms as its own image: OUT-direct.png, OUT-caustics.png, ...
            for name, image in result.components.items():
                written += save_image(out.with_name(f"{out.stem}-{name}.png"), image)
        print(f"{scene.name}: {result.settings.width}x{result.settings.height}, "
              f"mode {result.settings.mode}, "
              f"{result.settings.photons:,} photons, k {result.settings.k}, "
              f"{result.settings.spp} spp, seed {result.settings.seed}, {workers}")
    print(report(result, written, time.perf_counter() - start))
    return 0


def command_assignment(arguments):
    from .teach.assignment import AssignmentError, step_name, write_assignment

    try:
        step = step_name(arguments.step)
    except AssignmentError as error:
        print(f"photonmap: error: assignment: {error}", file=sys.stderr)
        return 2
    out = Path(arguments.out or f"my_{step}.py")
    if out.exists() and not arguments.force:
        print(f"photonmap: error: assignment {step}: {out} exists; give --force "
              "to overwrite it", file=sys.stderr)
        return 2
    try:
        blanked = write_assignment(step, out)
    except AssignmentError as error:
        print(f"photonmap: error: {error}", file=sys.stderr)
        return 2
    to_write = ", ".join(f"{mark} {name}" for mark, name in blanked)
    print(f"wrote {out.resolve()}: {len(blanked)} functions to write: {to_write}")
    print(f"check them, each as soon as it is written: python -m photonmap check {step} {out}")
    return 0


def command_check(arguments):
    """check STEP FILE: a student's module graded function by function (photonmap/checks/)."""
    from .checks.runner import check_file

    return check_file(arguments.step, arguments.file)


def command_progressive(arguments):
    """render --progressive: stochastic progressive photon mapping."""
    from .measure.progressive import DEFAULT_ALPHA, ProgressiveSettings, render_progressive

    scene = load_scene(arguments.scene)
    width, height = arguments.size or (None, None)
    alpha = DEFAULT_ALPHA if arguments.alpha is None else arguments.alpha
    if not 0.0 < alpha <= 1.0:
        raise SceneError("--alpha", "alpha", f"must lie in (0, 1], not {alpha}")
    if arguments.seconds is not None and arguments.seconds <= 0:
        raise SceneError("--seconds", "seconds", "the time budget must be positive")
    settings = ProgressiveSettings(
        passes=arguments.passes, seconds=arguments.seconds,
        photons=arguments.pass_photons, alpha=alpha,
        seed=1 if arguments.seed is None else arguments.seed, width=width, height=height)
    start = time.perf_counter()
    with workers_from(arguments) as workers:
        result = render_progressive(scene, replace(settings, workers=workers),
                                    progress=not arguments.no_progress)
        described = str(workers)
    out = Path(arguments.out) if arguments.out else Path(f"{scene.name}.png")
    written = save_image(out, result.image)
    print(f"{scene.name}: {result.settings.width}x{result.settings.height}, progressive "
          f"photon mapping, {result.passes} passes, {result.photons:,} photons, seed "
          f"{settings.seed}, {described}")
    print(report(result, written, time.perf_counter() - start))
    return 0


def command_reference(arguments):
    """reference SCENE --spp N: the path tracer's image, the ground truth."""
    from .measure.reference import path_trace
    from .support.progress import progress_bar

    scene = load_scene(arguments.scene)
    width, height = arguments.size or (scene.camera.width, scene.camera.height)
    seed = 1 if arguments.seed is None else arguments.seed
    with workers_from(arguments) as workers, progress_bar(
            not arguments.no_progress, arguments.spp, "samples") as bar:
        result = path_trace(scene, arguments.spp, seed=seed, width=width, height=height,
                            workers=workers, progress=bar)
    out = Path(arguments.out) if arguments.out else Path(f"{scene.name}-reference.png")
    written = save_image(out, result.image)
    image = result.image.astype(float)
    noise = float((result.variance / (image**2 + 0.01)).mean())
    print(f"{scene.name}: {width}x{height}, path tracer, {result.spp} spp, seed {seed}: "
          f"{result.seconds:.1f} s")
    print(f"  its own noise: relative MSE about {noise:.2g} (from each pixel's sample "
          f"variance / spp)" + (f"; {result.cut} paths cut at the depth cap"
                                if result.cut else ""))
    print("\n".join(f"wrote {path}" for path in written))
    return 0


def command_converge(arguments):
    """converge SCENE: error against run time for every method."""
    from .measure.converge import METHODS, ConvergeSettings, converge

    scene = load_scene(arguments.scene)
    width, height = arguments.size or (None, None)
    methods = tuple(m.strip() for m in arguments.methods.split(",")) if arguments.methods \
        else METHODS
    if arguments.seconds is not None and arguments.seconds <= 0:
        raise SceneError("--seconds", "seconds", "the time budget must be positive")
    defaults = ConvergeSettings()
    settings = ConvergeSettings(
        methods=methods, seconds=arguments.seconds or defaults.seconds,
        seeds=defaults.seeds if arguments.seeds is None else arguments.seeds,
        width=width, height=height, workers=arguments.workers or os.cpu_count() or 1,
        ppm_photons=arguments.pass_photons or defaults.ppm_photons,
        reference_spp=arguments.reference_spp or defaults.reference_spp)
    out = Path(arguments.out) if arguments.out else Path("converge")
    start = time.perf_counter()
    _, written = converge(scene, settings, reference_file=arguments.reference, out=out)
    print(f"\ntotal {time.perf_counter() - start:.0f} s")
    print("\n".join(f"wrote {path}" for path in written))
    return 0


def command_scenes(arguments):
    scenes = list_scenes()
    if not scenes:
        raise SceneError(SCENE_DIR, "scenes", "no scene file (*.toml) here: the package's "
                                              "scenes were not installed with it")
    width = max(len(name) for name, _ in scenes)
    for name, description in scenes:
        print(f"{name:<{width}}  {description}")
    return 0
