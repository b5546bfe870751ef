"""Final gathering: each way of looking up the precomputed irradiance, error and seconds.

Prints, with the machine it ran on and its load:

1. the Cornell box at 256x256 against the Mitsuba reference (``tests/data/cornell-256.npy``):
   relative MSE, channel means over the reference's, the final-gathering pass's seconds
   and the whole render's CPU and wall seconds, one row per choice:

   - the direct look-up of the global map (no final gathering), for scale;
   - Christensen's precomputed points, a kd-tree query per gather ray (what photonmap did
     before the texels; its code is kept below), with independent gather directions as
     it had them, and with the stratified ones;
   - the texels (the default), at several photons per texel (k), gather rays and gather
     samples per pixel: "fewer gather points" is ``gather_spp``, the samples of a pixel
     that gather (the rest share their pixel's mean).

   Every row renders in this process (``workers=1``), so that the rows differ only in
   what they compute, and CPU seconds count all of it.
2. the seconds of each pass of cornell-spheres, caustic-ring and pepper-shaker at their
   defaults (on all cores);
3. ``--part defaults``: how the scenes' defaults were chosen. Each of cornell's and
   cornell-spheres' defaults and the settings around them, 2 seeds, in this process:
   relative MSE against the scene's Mitsuba reference, CPU seconds, and their product,
   which a method's error at equal seconds is proportional to (for Mitsuba's path tracer
   it is about constant: error ~ 1 / seconds).

    python benchmarks/final_gathering.py              # parts 1 and 2
    python benchmarks/final_gathering.py --part cornell
    python benchmarks/final_gathering.py --part defaults
"""

import argparse
import importlib
import os
import sys
import time
from contextlib import contextmanager
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pipeline import REFERENCE, machine  # noqa: E402

from photonmap import RenderSettings, load_scene, render  # noqa: E402
from photonmap import finalgather  # noqa: E402
from photonmap.gather import DEFAULT_NORMAL_COS, irradiance_estimate  # noqa: E402
from photonmap.support.image import relative_mse  # noqa: E402

passes_module = importlib.import_module("photonmap.passes")      # pass 1 precomputes
diffuse_module = importlib.import_module("photonmap.diffuse")


class CpuClock:
    """``function`` with the CPU seconds of its calls added up in ``seconds``."""

    def __init__(self, function):
        self.function, self.seconds = function, 0.0

    def __call__(self, *args, **kwargs):
        start = time.process_time()
        try:
            return self.function(*args, **kwargs)
        finally:
            self.seconds += time.process_time() - start


# Christensen's precomputed points, as photonmap/finalgather.py had them before the
# texels (commit f10c7e5): E at every 4th photon of the whole map, k photons each; a
# gather ray takes the nearest point whose normal agrees (of the 8 nearest, within the
# search radius).

class ChristensenPoints:
    """Irradiance at every ``every``-th photon, looked up by a kd-tree query per ray."""

    def __init__(self, scene, photon_map, *, k, max_radius, every=4, neighbours=8):
        self.scene, self.max_radius, self.neighbours = scene, max_radius, neighbours
        self.position = np.asarray(photon_map.position[::every], dtype=np.float64)
        self.normal = np.asarray(photon_map.normal[::every], dtype=np.float64)
        self.irradiance, _ = irradiance_estimate(photon_map, self.position, self.normal,
                                                 k=k, max_radius=max_radius)
        self.tree = cKDTree(self.position)
        self.triangles = scene.triangles
        edges = self.triangles[:, 1:] - self.triangles[:, :1]
        normal = np.cross(edges[:, 0], edges[:, 1])
        self.face = normal / np.linalg.norm(normal, axis=1, keepdims=True)

    def __len__(self):
        return len(self.position)

    def radiance_at(self, triangle, u, v, side):
        """The same question the texels answer, by a kd-tree query per ray."""
        radiance = np.zeros((len(triangle), 3))
        material = self.scene.triangle_material[np.where(triangle >= 0, triangle, 0)]
        rows = np.flatnonzero((triangle >= 0) & (self.scene.diffuse[material].max(axis=1) > 0))
        t = triangle[rows]
        rho_d = self.scene.diffuse[material[rows]]
        corner = self.triangles[t]
        position = (corner[:, 0] + u[rows, None] * (corner[:, 1] - corner[:, 0])
                    + v[rows, None] * (corner[:, 2] - corner[:, 0]))
        normal = self.face[t] * np.where(side[rows] == 0, 1.0, -1.0)[:, None]
        _, index = self.tree.query(position, k=self.neighbours,
                                   distance_upper_bound=self.max_radius, workers=-1)
        found = index < len(self)
        safe = np.where(found, index, 0)
        agree = found & (np.einsum("nkj,nj->nk", self.normal[safe], normal)
                         >= DEFAULT_NORMAL_COS)
        first = np.argmax(agree, axis=1)
        chosen = safe[np.arange(len(rows)), first]
        use = agree[np.arange(len(rows)), first]
        radiance[rows[use]] = rho_d[use] / np.pi * self.irradiance[chosen[use]]
        return radiance


def christensen_precompute(scene, tracer, photon_map, *, k, workers=1):
    return ChristensenPoints(scene, photon_map, k=k, max_radius=0.1 * scene.extent)


def independent_square(points, rays, *, rng):
    """Gather directions as they were before stratification: independent uniforms."""
    return rng.random((points, rays, 2))


@contextmanager
def replaced(module, **names):
    """``module``'s ``names`` replaced for the block (this process only)."""
    old = {name: getattr(module, name) for name in names}
    for name, value in names.items():
        setattr(module, name, value)
    try:
        yield
    finally:
        for name, value in old.items():
            setattr(module, name, value)


CHRISTENSEN = dict(precompute_irradiance=christensen_precompute,
                   texel_report=lambda cache: f"Christensen: {len(cache):,} points")

# (label, render settings over the scene's defaults, replacements in photonmap.passes,
#  replacements in photonmap.finalgather)
CORNELL_RUNS = [
    ("direct look-up, 1M photons", dict(photons=1_000_000, gather_rays=0), {}, {}),
    ("kd-tree per ray (Christensen), independent rays", {}, CHRISTENSEN,
     dict(stratified_square=independent_square)),
    ("kd-tree per ray (Christensen), stratified rays", {}, CHRISTENSEN, {}),
    ("texels, independent rays", {}, {}, dict(stratified_square=independent_square)),
    ("texels (the defaults)", {}, {}, {}),
    ("texels, k 25", dict(k=25), {}, {}),
    ("texels, k 400", dict(k=400), {}, {}),
    ("texels, 16 rays", dict(gather_rays=16), {}, {}),
    ("texels, 8 rays", dict(gather_rays=8), {}, {}),
    ("texels, 1 gather sample a pixel", dict(gather_spp=1), {}, {}),
    ("texels, 2 gather samples a pixel", dict(gather_spp=2), {}, {}),
    ("texels, 8 gather samples a pixel", dict(gather_spp=8), {}, {}),
    ("texels, 800k photons", dict(photons=800_000), {}, {}),
]


def cornell(seed):
    scene = load_scene("cornell")
    reference = np.load(REFERENCE)
    print(f"\ncornell 256x256 (seed {seed}, in this process), relative MSE against Mitsuba; "
          "CPU seconds of the precompute, of the final-gathering pass and of the whole "
          "render, and its wall seconds")
    print(f"  {'':<50}{'rel. MSE':>9} {'precompute':>10} {'gather':>7} {'CPU':>6} "
          f"{'wall':>6}  channel means / reference")
    for label, overrides, in_passes, in_finalgather in CORNELL_RUNS:
        settings = RenderSettings.for_scene(scene, seed=seed, workers=1, **overrides)
        precompute = CpuClock(in_passes.get("precompute_irradiance",
                                            finalgather.precompute_irradiance))
        gather = CpuClock(finalgather.final_gather)
        with replaced(passes_module, **{**in_passes, "precompute_irradiance": precompute}), \
                replaced(diffuse_module, final_gather=gather), \
                replaced(finalgather, **in_finalgather):
            cpu, wall = time.process_time(), time.perf_counter()
            result = render(scene, settings)
            cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
        ratio = (result.image.reshape(-1, 3).mean(axis=0)
                 / reference.reshape(-1, 3).mean(axis=0))
        print(f"  {label:<50}{relative_mse(result.image, reference):9.5f} "
              f"{precompute.seconds:10.2f} {gather.seconds:7.2f} {cpu:6.1f} {wall:6.1f}  "
              f"{np.round(ratio.astype(float), 3).tolist()}")


DEFAULTS_RUNS = {
    "cornell": [{}, dict(spp=32), dict(gather_rays=64), dict(gather_spp=8),
                dict(spp=128, gather_spp=8), dict(photons=100_000),
                dict(gather_spp=2, gather_rays=64)],
    "cornell-spheres": [{}, dict(gather_rays=32), dict(caustic_photons=250_000),
                        dict(caustic_photons=1_000_000), dict(spp=32),
                        dict(gather_spp=2, gather_rays=128)],
}


def defaults():
    for name, runs in DEFAULTS_RUNS.items():
        scene = load_scene(name)
        reference = np.load(REFERENCE.with_name(f"{name}-256.npy")).astype(np.float64)
        print(f"\n{name} 256x256, its defaults and the settings around them (seeds 1 and 2, "
              "in this process): relative MSE, CPU seconds, their product")
        for overrides in runs:
            errors, seconds = [], []
            for seed in (1, 2):
                settings = RenderSettings.for_scene(scene, seed=seed, workers=1, **overrides)
                cpu = time.process_time()
                image = render(scene, settings).image
                seconds.append(time.process_time() - cpu)
                errors.append(relative_mse(image, reference))
            label = ", ".join(f"{k} {v:,}" for k, v in overrides.items()) or "the defaults"
            print(f"  {label:<40}{np.mean(errors):9.2e} {np.mean(seconds):6.1f} s "
                  f"{np.mean(errors) * np.mean(seconds):9.2e}")


def caustic_scenes():
    for name in ("cornell-spheres", "caustic-ring", "pepper-shaker"):
        scene = load_scene(name)
        start = time.perf_counter()
        result = render(scene)
        seconds = time.perf_counter() - start
        print(f"\n{name} at its defaults: {seconds:.1f} s wall")
        for line in result.plan:
            if line.startswith(("caustic photons", "photons stored", "final gathering")):
                print(f"  {line}")
        for pass_name, value in result.timings.items():
            print(f"  {pass_name:<40}{value:8.2f} s")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=("cornell", "scenes", "both", "defaults"),
                        default="both")
    parser.add_argument("--seed", type=int, default=1)
    arguments = parser.parse_args()
    print(f"machine: {machine()}")
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    if arguments.part in ("cornell", "both"):
        cornell(arguments.seed)
    if arguments.part in ("scenes", "both"):
        caustic_scenes()
    if arguments.part == "defaults":
        defaults()
    print(f"\nload average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
