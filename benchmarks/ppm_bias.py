"""Where progressive photon mapping's bias lies on the Cornell box, and how it falls.

    python benchmarks/ppm_bias.py                       # 6 seeds, up to 128 passes
    python benchmarks/ppm_bias.py --seeds 2 --passes 32 --markdown

``converge cornell`` measures a method's bias squared against ``tests/data/cornell-256.npy``,
Mitsuba 3's own ``cornell_box()``. That image holds two things besides the truth of
photonmap's scene: its own noise (a relative MSE of about 4e-5), and one difference of
scene: Mitsuba's diffuse surfaces are black from behind, photonmap's reflect on both
sides (``tests/data/README.md``). ``tests/data/cornell-twosided-256.npy`` is photonmap's
reading of the scene, rendered by Mitsuba 3, so against it only its noise is left.

This script renders ``cornell`` at 256x256 by stochastic progressive photon mapping
(``photonmap.measure.progressive``, 100,000 photons a pass, alpha = 2/3), with several
seeds, and prints after 1, 2, 4, ... passes each pixel's median radius and the relative
bias squared, ``mean((mean over seeds - reference)^2 / (reference^2 + 0.01))`` less the
seeds' variance of that mean and less the reference's own noise, against each reference;
and against the two-sided one, its share at the image's edges: the pixels whose 3 x 3
neighbourhood in the reference spans more than a factor EDGE_CONTRAST (the light's rim,
the walls' and the boxes' edges), where the disc of radius R takes in light from across
the edge (the reference's noise is taken off each part in proportion to its pixels).
The bias squared of a few seeds is itself noisy, by a few 1e-6.
"""

import argparse
from pathlib import Path

import numpy as np
from scipy.ndimage import maximum_filter, minimum_filter

from photonmap import load_scene
from photonmap.measure.converge import REFERENCE_NOISE
from photonmap.measure.progressive import ProgressiveSettings, progressive_passes
from photonmap.support.image import RELATIVE_OFFSET

DATA = Path(__file__).resolve().parent.parent / "tests" / "data"
# reference: (file, its own relative MSE, tests/data/README.md)
REFERENCES = {
    "Mitsuba's cornell_box (one-sided)": (DATA / "cornell-256.npy", REFERENCE_NOISE["cornell"]),
    "photonmap's reading (two-sided)": (DATA / "cornell-twosided-256.npy", 4.4e-5),
}
EDGE_CONTRAST = 1.5


def readings(scene, seed, passes, photons):
    """(passes, image, radius) after 1, 2, 4, ... passes of one run."""
    settings = ProgressiveSettings(passes=passes, photons=photons, seed=seed,
                                   width=256, height=256)
    for statistics in progressive_passes(scene, settings):
        done = statistics.passes
        if done & (done - 1) == 0:
            image = statistics.radiance().reshape(256, 256, 3)
            yield done, image, statistics.radius.copy()


def edge_pixels(reference):
    """(256, 256) bool: the pixels whose 3 x 3 neighbourhood spans more than
    EDGE_CONTRAST in the reference's mean of R, G and B."""
    grey = reference.mean(axis=2) + 0.01
    return maximum_filter(grey, size=3) > EDGE_CONTRAST * minimum_filter(grey, size=3)


def bias_squared(images, reference, noise, where=None):
    """Relative bias squared of the mean of ``images`` (seeds, h, w, 3) against
    ``reference``, less the variance of that mean and the reference's noise, over the
    pixels ``where`` (all if None), as a share of the whole image's mean."""
    mean = images.mean(axis=0)
    variance = images.var(axis=0, ddof=1) / len(images)
    weight = 1.0 / (reference**2 + RELATIVE_OFFSET)
    excess = ((mean - reference) ** 2 - variance) * weight
    if where is None:
        return float(excess.mean()) - noise
    return float(excess[where].sum() / excess.size) - noise * where.mean()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=6, help="runs, seeds 1, 2, ...")
    parser.add_argument("--passes", type=int, default=128, help="passes of each run")
    parser.add_argument("--photons", type=int, default=100_000, help="photons a pass")
    parser.add_argument("--markdown", action="store_true", help="print a Markdown table")
    arguments = parser.parse_args()
    scene = load_scene("cornell")
    references = {label: (np.load(path).astype(np.float64), noise)
                  for label, (path, noise) in REFERENCES.items()}
    two_sided, two_sided_noise = references["photonmap's reading (two-sided)"]
    edges = edge_pixels(two_sided)
    by_passes = {}
    radius = {}
    for seed in range(1, arguments.seeds + 1):
        for done, image, pixel_radius in readings(scene, seed, arguments.passes,
                                                  arguments.photons):
            by_passes.setdefault(done, []).append(image)
            radius.setdefault(done, []).append(np.median(pixel_radius))
    print(f"cornell, 256x256: {arguments.seeds} seeds of {arguments.passes} passes of "
          f"{arguments.photons:,} photons")
    print(f"edge pixels: {edges.mean():.1%} of the image (3 x 3 contrast above "
          f"{EDGE_CONTRAST})")
    print()
    labels = list(references)
    header = (["passes", "median R [m]"] + [f"bias^2 vs {label}" for label in labels]
              + ["of which at the edges", "elsewhere"])
    rows = []
    for done in sorted(by_passes):
        images = np.array(by_passes[done])
        row = [f"{done}", f"{np.mean(radius[done]):.4f}"]
        for label in labels:
            image, noise = references[label]
            row.append(f"{bias_squared(images, image, noise):.2e}")
        at_edges = bias_squared(images, two_sided, two_sided_noise, edges)
        elsewhere = bias_squared(images, two_sided, two_sided_noise, ~edges)
        row += [f"{at_edges:.2e}", f"{elsewhere:.2e}"]
        rows.append(row)
    if arguments.markdown:
        print("| " + " | ".join(header) + " |")
        print("| " + " | ".join("---" for _ in header) + " |")
        for row in rows:
            print("| " + " | ".join(row) + " |")
    else:
        widths = [max(len(header[i]), max(len(row[i]) for row in rows))
                  for i in range(len(header))]
        print("  ".join(h.rjust(w) for h, w in zip(header, widths)))
        for row in rows:
            print("  ".join(cell.rjust(w) for cell, w in zip(row, widths)))


if __name__ == "__main__":
    main()
