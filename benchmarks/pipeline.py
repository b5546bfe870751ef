"""Benchmark of the two passes on the Cornell box.

Prints, with the machine it ran on and its load: the photon pass's photons per second
(emit + scatter, records packed: ``passes.photon_pass``) beside Embree's own rays per
second on the same number of threads (the pass's first rays, straight into
``embreex``), the two timed in turn three times in the same run and the best of each
kept, their ratio (the aim: at least 0.09 photons per Embree ray),
the share of the pass spent in Embree (the rays the pass traced at Embree's own rate)
and in NumPy glue (the rest; the aim: at most 35%), the kd-tree build time, bytes per
photon, the seconds of each render pass at 256x256, and the relative MSE against the
Mitsuba reference.

    python benchmarks/pipeline.py                 # pass 1 with 1M photons; the render at the defaults
    python benchmarks/pipeline.py --photon-workers 1 --render-photons 0   # pass 1 on one core
    python benchmarks/pipeline.py --render-photons 1000000 --gather-rays 0   # the direct look-up
"""

import argparse
import os
import platform
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import scipy
import scipy.spatial     # imported before the kd-tree build is timed (0.4-0.9 s on its own)

from photonmap import RenderSettings, load_scene, render
from photonmap.support.image import relative_mse
from photonmap.emit import emit_photons
from photonmap.passes import photon_pass
from photonmap.support.parallel import open_workers
from photonmap.support.memory import keep_freed_memory
from photonmap.support.trace import CHUNK, RayTracer

REFERENCE = Path(__file__).resolve().parent.parent / "tests" / "data" / "cornell-256.npy"


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as file:
            cpu = next(line.split(":", 1)[1].strip() for line in file
                       if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (f"{platform.node()}: {cpu}, {os.cpu_count()} cores, Python "
            f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}")


def embree_rays_per_second(scene, count, workers, repeats=3):
    """Embree alone: the first rays of ``count`` photons, float32, straight into embreex in
    chunks of trace.CHUNK on ``workers`` threads, the best of ``repeats``: (rays per wall
    second, rays per CPU second)."""
    tracer = RayTracer(scene, workers=1)
    photons = emit_photons(scene, count, rng=np.random.default_rng(0))
    origin = photons.position.astype(np.float32)
    direction = photons.direction.astype(np.float32)
    starts = range(0, count, CHUNK)

    def one(start):
        return tracer.embree.run(origin[start:start + CHUNK], direction[start:start + CHUNK],
                                 output=1)

    wall, cpu = np.inf, np.inf
    with ThreadPoolExecutor(workers) as pool:
        for _ in range(repeats):
            start, start_cpu = time.perf_counter(), time.process_time()
            list(pool.map(one, starts))
            wall = min(wall, time.perf_counter() - start)
            cpu = min(cpu, time.process_time() - start_cpu)
    return count / wall, count / cpu


def photon_pass_figures(scene, count, workers, repeats=3):
    """The photon pass beside Embree's own ray rate, in the same run: each is measured
    ``repeats`` times, in turn (Embree, then the pass), and the best of each is kept, so
    that a slow moment of the machine counts against neither alone. The workers are
    started (and their ray tracers built) by a warm-up pass before the timed ones; CPU
    seconds are this process's, so they are printed for one worker only."""
    embree = embree_cpu = 0.0
    seconds = cpu = np.inf
    with open_workers(workers) as opened:
        photon_pass(scene, min(count, 200_000), seed=0, workers=opened)     # warm up
        for _ in range(repeats):
            rate, rate_cpu = embree_rays_per_second(scene, count, workers, repeats=1)
            embree, embree_cpu = max(embree, rate), max(embree_cpu, rate_cpu)
            start, start_cpu = time.perf_counter(), time.process_time()
            photons, stats = photon_pass(scene, count, seed=1, workers=opened)
            seconds = min(seconds, time.perf_counter() - start)
            cpu = min(cpu, time.process_time() - start_cpu)
    rays = stats.emitted + stats.diffuse + stats.specular + stats.refracted
    print(f"photon pass ({opened}, the best of {repeats}): {count:,} photons in "
          f"{seconds:.2f} s = {count / seconds:,.0f} photons/s, {stats.stored:,} stored, "
          f"{rays:,} rays traced ({rays / count:.2f} a photon)")
    print(f"  Embree alone, timed in turn with it, {workers} thread{'s' if workers > 1 else ''}: "
          f"{embree:,.0f} rays/s; photons/s over Embree rays/s = "
          f"{count / seconds / embree:.3f} (aim >= 0.09)")
    if workers == 1:
        in_embree = rays / embree_cpu / cpu
        print(f"  in CPU seconds (less disturbed by a busy machine): {count / cpu:,.0f} "
              f"photons / {embree_cpu:,.0f} rays = {count / cpu / embree_cpu:.3f}; CPU time "
              f"in Embree (the pass's rays at Embree's own rate) {100 * in_embree:.0f}%, "
              f"NumPy glue {100 * (1 - in_embree):.0f}% (aim <= 35%)")
    return photons


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--photons", type=int, default=1_000_000)
    parser.add_argument("--spp", type=int, default=None)
    parser.add_argument("--render-photons", type=int, default=None,
                        help="photons for the full render (default: the scene's)")
    parser.add_argument("--gather-rays", type=int, default=None,
                        help="final-gathering rays (default: the scene's; 0: direct look-up)")
    parser.add_argument("--workers", type=int, default=os.cpu_count())
    parser.add_argument("--photon-workers", type=int, default=None,
                        help="workers of the photon pass alone (default: --workers)")
    arguments = parser.parse_args()
    keep_freed_memory()          # as the command line does (photonmap/support/memory.py)
    scene = load_scene("cornell")
    print(f"machine: {machine()}; load average {os.getloadavg()[0]:.2f}")
    print(f"scene: cornell, {len(scene.triangles)} triangles")

    # Pass 1 alone: emit + scatter (packed records) beside Embree's own rate, then the tree
    photons = photon_pass_figures(scene, arguments.photons,
                                  arguments.photon_workers or arguments.workers)
    start = time.perf_counter()
    photon_map = photons.build_tree()
    seconds = time.perf_counter() - start
    arrays, tree = photon_map.bytes_per_photon()
    print(f"store: kd-tree over {len(photon_map):,} photons in {seconds:.2f} s; bytes per "
          f"photon: {arrays:.0f} arrays + {tree:.0f} tree points and index (+ its nodes)")
    if arguments.render_photons == 0:
        return

    # Both passes, as the command line runs them
    settings = RenderSettings.for_scene(scene, photons=arguments.render_photons,
                                        spp=arguments.spp, gather_rays=arguments.gather_rays,
                                        workers=arguments.workers)
    start = time.perf_counter()
    result = render(scene, settings)
    wall = time.perf_counter() - start
    print(f"render 256x256, {result.settings.photons:,} photons, {result.settings.spp} spp "
          f"({result.settings.gather_spp} gathering, {result.settings.gather_rays} gather "
          f"rays), k {result.settings.k}:")
    for name, value in result.timings.items():
        print(f"  {name:<32}{value:8.2f} s")
    print(f"  {'total (wall)':<32}{wall:8.2f} s")
    reference = np.load(REFERENCE)
    ratio = result.image.reshape(-1, 3).mean(axis=0) / reference.reshape(-1, 3).mean(axis=0)
    print(f"relative MSE against Mitsuba: {relative_mse(result.image, reference):.5f}; "
          f"channel means / reference: {np.round(ratio, 4).tolist()}")


if __name__ == "__main__":
    main()
