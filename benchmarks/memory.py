"""How much memory a photon costs in the global map, and the peak of a whole photon pass.

    python benchmarks/memory.py                       # 10 million photons of the Cornell box
    python benchmarks/memory.py --photons 1000000 --queries 262144

1. Runs the renderer's photon pass (``passes.photon_pass``) in the Cornell box until it
   stores ``--photons`` photons, and keeps that many. Each chunk's records are packed as
   the chunk finishes (44 bytes a photon instead of 98 as float64 records), so the
   pass never holds the whole pass as float64.
2. Builds the ``store.PhotonMap`` over them and reports its bytes per photon, as the map
   counts them (arrays, kd-tree points and index) and as the process's resident
   memory grew while it was built (which also sees cKDTree's node buffer and the
   allocator's slack). The aim is at most 64 bytes a photon, the tree included.
3. Times ``--queries`` radiance-estimate look-ups at k = ``--k`` on points of the map's
   own surfaces (the renderer's work per sample pass).
4. Prints the peak resident memory of the whole run (the aim: under 1.5 GiB for ten
   million photons).

Figures depend on the machine and on what else runs on it; the script prints the machine.
"""

import argparse
import os
import platform
import resource
import sys
import time
from pathlib import Path

import numpy as np
import scipy

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from photonmap.gather import irradiance_estimate  # noqa: E402
from photonmap.passes import photon_pass  # noqa: E402
from photonmap.scene import load_scene  # noqa: E402
from photonmap.store import SAVED, PhotonMap  # noqa: E402
from photonmap.support.memory import keep_freed_memory  # noqa: E402
from photonmap.support.trace import RayTracer  # noqa: E402

MB = 1 << 20


def resident_bytes():
    """The process's resident memory now [bytes] (Linux /proc; 0 elsewhere)."""
    try:
        with open("/proc/self/status") as status:
            for line in status:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def release_freed_memory():
    """Give freed heap memory back to the system (glibc's malloc_trim), so that resident
    memory shows what is still in use; a no-op where there is no glibc."""
    try:
        import ctypes

        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):
        pass


def peak_resident_bytes():
    """The process's peak resident memory so far [bytes] (ru_maxrss is in KiB on Linux)."""
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    return peak if sys.platform == "darwin" else peak * 1024


def machine():
    return (f"{platform.platform()}, {platform.processor() or platform.machine()}, "
            f"{os.cpu_count()} CPUs, Python {platform.python_version()}, numpy "
            f"{np.__version__}, scipy {scipy.__version__}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scene", default="cornell")
    parser.add_argument("--photons", type=int, default=10_000_000,
                        help="stored photons in the map (default 10 million)")
    parser.add_argument("--queries", type=int, default=1 << 20,
                        help="radiance-estimate look-ups to time (default 1M; 0: none)")
    parser.add_argument("--k", type=int, default=100)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--seed", type=int, default=1)
    arguments = parser.parse_args(argv)
    keep_freed_memory()          # as the command line does (photonmap/support/memory.py)

    print(f"machine: {machine()}")
    scene = load_scene(arguments.scene)
    tracer = RayTracer(scene, workers=arguments.workers)

    # 1. The photon pass, sized from a pilot run's photons stored per photon emitted
    pilot, _ = photon_pass(scene, 20_000, seed=arguments.seed, tracer=tracer)
    per_emitted = len(pilot) / 20_000
    emitted = int(np.ceil(1.03 * arguments.photons / per_emitted))
    start = time.perf_counter()
    records, stats = photon_pass(scene, emitted, seed=arguments.seed,
                                 workers=arguments.workers, tracer=tracer)
    seconds = time.perf_counter() - start
    if len(records) < arguments.photons:
        raise SystemExit(f"only {len(records):,} photons stored; raise the margin")
    if len(records) > arguments.photons:        # views of the first ones, not a copy
        records = PhotonMap(*(getattr(records, f)[:arguments.photons] for f in SAVED))
    print(f"photon pass: {emitted:,} photons emitted, {stats.stored:,} stored, "
          f"{seconds:.1f} s; the first {len(records):,} kept, packed "
          f"({sum(getattr(records, f).nbytes for f in SAVED) / len(records):.0f} bytes "
          f"each); peak resident memory so far {peak_resident_bytes() / MB:.0f} MiB")

    # 2. The map: counted bytes and measured growth of resident memory
    release_freed_memory()
    before = resident_bytes()
    start = time.perf_counter()
    photon_map = records.build_tree()
    build = time.perf_counter() - start
    release_freed_memory()                   # the packing's temporaries are not the map's
    grown = resident_bytes() - before
    arrays, tree = photon_map.bytes_per_photon()
    total = arrays + tree
    n = len(photon_map)
    print(f"photon map: {n:,} photons, built in {build:.1f} s")
    print(f"  counted : {arrays:.1f} B arrays + {tree:.1f} B kd-tree points and index = "
          f"{total:.1f} bytes per photon, {total * n / MB:.0f} MiB (the tree's nodes are "
          "not counted: SciPy does not show them)")
    packed = sum(getattr(photon_map, f).nbytes for f in SAVED)
    measured = (packed + grown) / n
    print(f"  measured: the packed photons {packed / MB:.0f} MiB (the map takes them as "
          f"they are) + resident memory grew {grown / MB:.0f} MiB while the tree was built "
          f"= {measured:.1f} bytes per photon")
    print(f"  aim     : <= 64 bytes per photon with the tree: "
          f"{'met' if measured <= 64 else 'NOT met'}")

    # 3. Look-ups: k nearest photons at points of the map's own surfaces
    if arguments.queries:
        rng = np.random.default_rng(arguments.seed)
        pick = rng.integers(0, len(records), arguments.queries)
        position, normal = photon_map.position[pick], photon_map.normal_of(pick)
        del records
        start = time.perf_counter()
        irradiance, _ = irradiance_estimate(photon_map, position, normal, k=arguments.k,
                                            max_radius=0.1 * scene.extent,
                                            workers=arguments.workers)
        seconds = time.perf_counter() - start
        print(f"gather: {arguments.queries:,} queries at k = {arguments.k}: {seconds:.1f} s "
              f"({arguments.queries / seconds / 1e3:.0f} k queries/s); mean E "
              f"{np.round(irradiance.mean(axis=0), 4).tolist()} W/m^2")

    peak = peak_resident_bytes()
    print(f"peak resident memory of the run: {peak / MB:.0f} MiB "
          f"({peak / arguments.photons:.0f} bytes per stored photon); aim < 1536 MiB: "
          f"{'met' if peak < 1.5 * 1024 * MB else 'NOT met'}")


if __name__ == "__main__":
    main()
