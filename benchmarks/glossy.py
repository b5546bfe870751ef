"""Glossy scenes against Mitsuba 3: photonmap's error and seconds, beside a diffuse box's.

    python benchmarks/glossy.py                 # every row, 128x128, seed 1, 2 workers
    python benchmarks/glossy.py --size 64 --workers 1
    python benchmarks/glossy.py --defaults      # how cornell-materials' defaults were chosen

Each row renders one scene at its own [render] defaults (``RenderSettings.for_scene``)
and measures the relative MSE ``mean((x - ref)^2 / (ref^2 + 0.01))`` against its Mitsuba 3
reference (tests/data/README.md and tests/data/obj/README.md say how each was made and
how noisy it is), over the whole image and away from the pixels that see the light. The
diffuse Cornell box (scenes/cornell.toml against tests/data/cornell-256.npy) is rendered
with each glossy scene's settings too, so that each glossy row has the error of a diffuse
scene at the same settings beside it. Wall seconds are the render's, with the machine's
load printed: compare ratios, not seconds, across machines.

``--defaults``: the shipped scene ``cornell-materials`` at the defaults of ``cornell``
and at the settings around them, 128x128 (its reference's size), seeds 1 and 2, in this
process: relative MSE against tests/data/cornell-materials-128.npy, CPU seconds, and
their product, which a method's error at equal seconds is proportional to (as
``benchmarks/final_gathering.py --part defaults`` chose cornell's); beside it the
diffuse box's relative MSE at the same settings and size, the issue's measure of a
glossy scene ("within the error of a diffuse scene at the same settings"). The
references' own noise is in both: about 5.1e-5 for cornell-materials-128.npy, 1e-5 for
cornell-256.npy in 2x2 blocks (tests/data/README.md).
"""

import argparse
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pipeline import machine  # noqa: E402

from photonmap import RenderSettings, load_scene, render  # noqa: E402
from photonmap.support.image import relative_mse  # noqa: E402

DATA = Path(__file__).resolve().parent.parent / "tests" / "data"
ROWS = {   # label: (glossy scene, its Mitsuba reference)
    "cornell-glossy": (DATA / "cornell-glossy.toml", DATA / "cornell-glossy-128.npy"),
    "CornellBox-Original": (DATA / "obj" / "CornellBox-Original.toml",
                            DATA / "obj" / "CornellBox-Original-mitsuba.npy"),
    "glossy-floor (map_Ks)": (DATA / "obj" / "glossy-floor.toml",
                              DATA / "obj" / "glossy-floor-mitsuba.npy"),
    "cornell-materials": ("cornell-materials", DATA / "cornell-materials-128.npy"),
}
DIFFUSE = ("cornell", DATA / "cornell-256.npy")


def reference_at(path, size):
    """The reference at size x size (block means), and the pixels that see the light."""
    reference = np.load(path).astype(np.float64)
    factor = reference.shape[0] // size
    blocks = reference.reshape(size, factor, size, factor, 3)
    return blocks.mean(axis=(1, 3)), blocks.max(axis=(1, 3, 4)) > 2.0


def measure(scene_name, reference_path, settings, size):
    """(relative MSE, without the light's pixels, seconds) of one render."""
    scene = load_scene(scene_name)
    settings = replace(settings, width=size, height=size)
    start = time.perf_counter()
    image = render(scene, settings).image.astype(np.float64)
    seconds = time.perf_counter() - start
    reference, light = reference_at(reference_path, size)
    return (relative_mse(image, reference), relative_mse(image[~light], reference[~light]),
            seconds)


CORNELL_DEFAULTS = dict(photons=200_000, k=100, spp=64, gather_spp=4, gather_rays=32,
                        caustic_photons=200_000)
DEFAULTS_RUNS = [{}, dict(spp=32), dict(spp=128, gather_spp=8), dict(gather_rays=64),
                 dict(gather_spp=8), dict(photons=100_000), dict(caustic_photons=100_000),
                 dict(caustic_photons=500_000), dict(caustic_photons=800_000),
                 dict(caustic_k=100), dict(gather_rays=64, photons=100_000),
                 dict(gather_rays=128), dict(gather_rays=64, gather_spp=8),
                 dict(gather_rays=64, spp=32), dict(gather_rays=64, caustic_photons=500_000),
                 dict(gather_rays=64, caustic_photons=800_000),
                 dict(gather_rays=64, caustic_photons=1_600_000)]


def error_and_seconds(scene, reference, settings):
    """(relative MSE, CPU seconds) of one render in this process."""
    cpu = time.process_time()
    image = render(scene, settings).image
    return relative_mse(image, reference), time.process_time() - cpu


def defaults():
    scene = load_scene("cornell-materials")
    reference = np.load(ROWS["cornell-materials"][1]).astype(np.float64)
    size = reference.shape[0]
    diffuse = load_scene(DIFFUSE[0])
    diffuse_reference, _ = reference_at(DIFFUSE[1], size)
    print(f"cornell-materials {size}x{size}: cornell's defaults "
          f"({', '.join(f'{k} {v:,}' for k, v in CORNELL_DEFAULTS.items())}) and the "
          "settings around them (seeds 1 and 2, in this process): relative MSE against "
          "its Mitsuba reference, CPU seconds, their product; and the diffuse box "
          f"(cornell, against cornell-256 in 2x2 blocks) at the same settings")
    print(f"  {'settings':<44}{'rel. MSE':>9} {'CPU s':>7} {'product':>9}  {'diffuse box':>11}")
    for overrides in DEFAULTS_RUNS:
        measured = []
        for seed in (1, 2):
            settings = RenderSettings(seed=seed, workers=1, width=size, height=size,
                                      **{**CORNELL_DEFAULTS, **overrides})
            measured.append(error_and_seconds(scene, reference, settings)
                            + error_and_seconds(diffuse, diffuse_reference, settings)[:1])
        error, seconds, diffuse_error = np.mean(measured, axis=0)
        label = ", ".join(f"{k} {v:,}" for k, v in overrides.items()) or "cornell's defaults"
        print(f"  {label:<44}{error:9.2e} {seconds:6.1f} s {error * seconds:9.2e}  "
              f"{diffuse_error:11.2e}", flush=True)


def rows(arguments):
    print("| scene | settings | relative MSE | without the light's pixels | seconds |")
    print("| --- | --- | --- | --- | --- |")
    for label, (path, reference) in ROWS.items():
        settings = RenderSettings.for_scene(load_scene(path), seed=arguments.seed,
                                            workers=arguments.workers)
        described = (f"{settings.photons:,} photons, {settings.spp} spp, "
                     f"{settings.gather_spp} x {settings.gather_rays} gather rays")
        for name, scene_reference in ((label, (path, reference)),
                                      (f"{DIFFUSE[0]} (diffuse), same settings", DIFFUSE)):
            error, away, seconds = measure(scene_reference[0], scene_reference[1], settings,
                                           arguments.size)
            print(f"| {name} | {described} | {error:.5f} | {away:.5f} | {seconds:.1f} |",
                  flush=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--defaults", action="store_true",
                        help="how cornell-materials' defaults were chosen")
    arguments = parser.parse_args()
    print(f"machine: {machine()}")
    print(f"load average before: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if arguments.defaults:
        defaults()
    else:
        rows(arguments)
    print(f"load average after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
