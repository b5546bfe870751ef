"""Render photonmap's scenes with Mitsuba 3: the references the tests hold photonmap to.

    pip install mitsuba
    python tests/data/make_mitsuba_references.py [NAME ...] [--spp 8192] [--runs 8]

NAME is a key of ``REFERENCES`` (default: all). Each scene is read by photonmap, so both
renderers see the same triangles, normals and materials (photonmap's reading of the
scene file, and of the OBJ and MTL); ``photonmap.measure.mitsuba`` converts it (two-sided
diffuse, mirror, glass and GGX glossy BSDFs, one-sided area emitters, box pixel filter, Mitsuba's path
tracer of unbounded depth, ``scalar_rgb``). The runs use seeds 0, 1, ...; their mean is
written (linear RGB, float32, (height, width, 3), row 0 at the top), and the relative MSE
between the means of the even and the odd runs, divided by 4, estimates the reference's
own relative MSE against the truth. Both are printed; the README beside each file keeps
them.
"""

import argparse
import time
from pathlib import Path

import numpy as np

from photonmap.measure import mitsuba
from photonmap.scene import load_scene
from photonmap.support.image import relative_mse

DATA = Path(__file__).resolve().parent
REFERENCES = {   # name: (scene, file written, width, height)
    "CornellBox-Original": (DATA / "obj" / "CornellBox-Original.toml",
                            DATA / "obj" / "CornellBox-Original-mitsuba.npy", 128, 128),
    "cornell_box": (DATA / "obj" / "cornell_box.toml",
                    DATA / "obj" / "cornell_box-mitsuba.npy", 128, 128),
    "cornell-spheres": ("cornell-spheres", DATA / "cornell-spheres-128.npy", 128, 128),
    "cornell-glossy": (DATA / "cornell-glossy.toml", DATA / "cornell-glossy-128.npy", 128, 128),
}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spp", type=int, default=8192, help="samples per pixel in all")
    parser.add_argument("--runs", type=int, default=8, help="runs (seeds) they are cut in")
    parser.add_argument("names", nargs="*", default=list(REFERENCES))
    arguments = parser.parse_args()
    for name in arguments.names:
        scene_name, out, width, height = REFERENCES[name]
        loaded = mitsuba.load(load_scene(scene_name), width=width, height=height)
        start = time.perf_counter()
        images = [mitsuba.render(loaded, arguments.spp // arguments.runs, seed=seed)[0]
                  for seed in range(arguments.runs)]
        seconds = time.perf_counter() - start
        mean = np.mean(images, axis=0)
        noise = relative_mse(np.mean(images[0::2], axis=0), np.mean(images[1::2], axis=0)) / 4
        np.save(out, mean.astype(np.float32))
        print(f"{name}: {width}x{height}, {arguments.spp} spp in {arguments.runs} runs, "
              f"{seconds:.0f} s; channel means {np.round(mean.mean(axis=(0, 1)), 5).tolist()};"
              f" its own relative MSE about {noise:.2g}; wrote {out}", flush=True)


if __name__ == "__main__":
    main()
