"""Glossy scenes against Mitsuba 3: photonmap's error and seconds, beside a diffuse box's.

    python benchmarks/glossy.py                 # every row, 128x128, seed 1, 2 workers
    python benchmarks/glossy.py --size 64 --workers 1

Each row renders one scene at its own [render] defaults (``RenderSettings.for_scene``)
and measures the relative MSE ``mean((x - ref)^2 / (ref^2 + 0.01))`` against its Mitsuba 3
reference (tests/data/README.md and tests/data/obj/README.md say how each was made and
how noisy it is), over the whole image and away from the pixels that see the light. The
diffuse Cornell box (scenes/cornell.toml against tests/data/cornell-256.npy) is rendered
with each glossy scene's settings too, so that each glossy row has the error of a diffuse
scene at the same settings beside it. Wall seconds are the render's, with the machine's
load printed: compare ratios, not seconds, across machines.
"""

import argparse
import os
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from photonmap import RenderSettings, load_scene, render
from photonmap.support.image import relative_mse

DATA = Path(__file__).resolve().parent.parent / "tests" / "data"
ROWS = {   # label: (glossy scene, its Mitsuba reference)
    "cornell-glossy": (DATA / "cornell-glossy.toml", DATA / "cornell-glossy-128.npy"),
    "CornellBox-Original": (DATA / "obj" / "CornellBox-Original.toml",
                            DATA / "obj" / "CornellBox-Original-mitsuba.npy"),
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


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", type=int, default=128)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1)
    arguments = parser.parse_args()
    print(f"load average before: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")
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
    print(f"load average after: {', '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
