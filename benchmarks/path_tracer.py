"""The reference path tracer's two choices, measured: where Russian roulette starts, and
its samples (Sobol points shifted per pixel, in replicates) against independent ones.

    python benchmarks/path_tracer.py --part roulette     # roulette from the 1st ... 7th hit
    python benchmarks/path_tracer.py --part samples      # independent, and 1, 4, 8, 16 replicates
    python benchmarks/path_tracer.py --part samples --spp 256 --markdown

Each row path-traces ``cornell`` at 256x256 in this process (one worker, so that every
row differs only in the choice it makes; ``photonmap/measure/reference.py`` and
``pixel_samples.py`` are the code) and prints its relative MSE against Mitsuba 3's
reference, less that reference's own noise, and the CPU seconds it took:

- roulette: relative MSE times CPU seconds, which an estimate's error at equal time
  follows, for roulette from the n-th hit of a path (``reference.ROULETTE_FROM``, the
  number of hits that never absorb: 2, roulette from the third hit, is the code's);
- samples: relative MSE times spp, the noise of one sample, for independent samples (every
  sample's numbers drawn on their own) and for the Sobol points shifted per pixel in 1,
  4 (the code's, ``pixel_samples.REPLICATES``), 8 and 16 replicates.
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pipeline import REFERENCE, machine  # noqa: E402

from photonmap import load_scene  # noqa: E402
from photonmap.measure import pixel_samples, reference  # noqa: E402
from photonmap.measure.converge import REFERENCE_NOISE  # noqa: E402
from photonmap.support.image import relative_mse  # noqa: E402

ROULETTE_HITS = (1, 2, 3, 4, 5, 7)        # roulette from this hit on
REPLICATE_COUNTS = (1, 4, 8, 16)


def independent_point(index):
    """Numbers of their own for sample ``index`` of every pixel: with each pixel's own
    random shift added, every sample of a pixel is independent of the others."""
    return np.random.default_rng([20_261, index]).random(pixel_samples.SAMPLE_DIMENSIONS)


def traced(scene, spp, seed, *, roulette_from=None, replicates=None, independent=False):
    """(relative MSE less the reference's noise, CPU seconds) of one path-traced image,
    with the choices given replaced for its run."""
    saved = (reference.ROULETTE_FROM, reference.REPLICATES, pixel_samples.REPLICATES,
             reference.sobol_point)
    try:
        if roulette_from is not None:
            reference.ROULETTE_FROM = roulette_from - 1
        if replicates is not None:
            reference.REPLICATES = pixel_samples.REPLICATES = replicates
        if independent:
            reference.sobol_point = independent_point
        cpu = time.process_time()
        image = reference.path_trace(scene, spp, seed=seed, workers=1).image
        cpu = time.process_time() - cpu
    finally:
        (reference.ROULETTE_FROM, reference.REPLICATES, pixel_samples.REPLICATES,
         reference.sobol_point) = saved
    error = relative_mse(image, np.load(REFERENCE)) - REFERENCE_NOISE["cornell"]
    return error, cpu


def roulette(scene, spp, seed):
    code = reference.ROULETTE_FROM + 1
    rows = [f"| roulette from hit | relative MSE | CPU seconds | relative MSE x CPU seconds |",
            "| --- | --- | --- | --- |"]
    for hit in ROULETTE_HITS:
        error, cpu = traced(scene, spp, seed, roulette_from=hit)
        mark = " (the code's)" if hit == code else ""
        rows.append(f"| {hit}{mark} | {error:.4f} | {cpu:.1f} | {error * cpu:.3f} |")
    return [f"cornell, {spp} spp, seed {seed}, one process:", ""] + rows


def samples(scene, spp, seed):
    rows = ["| samples | relative MSE | relative MSE x spp |", "| --- | --- | --- |"]
    error, _ = traced(scene, spp, seed, independent=True)
    rows.append(f"| independent | {error:.5f} | {error * spp:.3f} |")
    for count in REPLICATE_COUNTS:
        error, _ = traced(scene, spp, seed, replicates=count)
        mark = " (the code's)" if count == pixel_samples.REPLICATES else ""
        rows.append(f"| Sobol, shifted per pixel, {count} replicate{'s' if count > 1 else ''}"
                    f"{mark} | {error:.5f} | {error * spp:.3f} |")
    return [f"cornell, {spp} spp, seed {seed}, one process:", ""] + rows


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=("roulette", "samples"), required=True)
    parser.add_argument("--spp", type=int, default=None,
                        help="samples per pixel (default: 32 for roulette, 64 for samples)")
    parser.add_argument("--seed", type=int, default=3)
    parser.add_argument("--markdown", action="store_true",
                        help="print the table only, as Markdown (for docs/update.py)")
    arguments = parser.parse_args(argv)
    scene = load_scene("cornell")
    if not arguments.markdown:
        print(f"machine: {machine()}")
    if arguments.part == "roulette":
        lines = roulette(scene, arguments.spp or 32, arguments.seed)
    else:
        lines = samples(scene, arguments.spp or 64, arguments.seed)
    print("\n".join(lines))


if __name__ == "__main__":
    main()
