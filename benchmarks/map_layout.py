"""Does the compact photon map cost gather speed? The map before and after packing.

    python benchmarks/map_layout.py                     # 1M stored photons, 65,536 queries

Before: float32 position, direction and normal beside cKDTree's float64 copy, leaf size
16 (82 bytes a photon). After (``store.PhotonMap``): the tree's float64 points are the
positions, direction and normal in 3 signed bytes each, leaf size 64 (55 bytes). Both go
through the same ``gather.irradiance_estimate`` at k = 100 on one thread, interleaved,
timed in CPU seconds (less disturbed than wall time by other work on the machine).
"""

import argparse
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np
import scipy
from scipy.spatial import cKDTree

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from photonmap.gather import irradiance_estimate  # noqa: E402
from photonmap.emit import emit_photons  # noqa: E402
from photonmap.scatter import trace_photons  # noqa: E402
from photonmap.scene import load_scene  # noqa: E402
from photonmap.store import PhotonMap  # noqa: E402
from photonmap.support.trace import RayTracer  # noqa: E402


class PlainMap:
    """The map as it was: float32 arrays and a leaf-16 cKDTree over a float64 copy."""

    def __init__(self, records):
        self.position = records.position.astype(np.float32)
        self.normal = records.normal.astype(np.float32)
        self.power = records.power.astype(np.float32)
        self.tree = cKDTree(self.position.astype(np.float64), leafsize=16,
                            balanced_tree=False, compact_nodes=False)

    def __len__(self):
        return len(self.position)

    def normal_of(self, index):
        return self.normal[index]

    def nearest(self, position, k, max_radius, *, workers=-1):
        """The look-up of ``store.PhotonMap.nearest``, on this map's tree."""
        distance, index = self.tree.query(position, k=k, distance_upper_bound=max_radius,
                                          workers=workers)
        return distance.reshape(len(position), k), index.reshape(len(position), k)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--emitted", type=int, default=500_000,
                        help="photons emitted in the Cornell box (about 2 stored each)")
    parser.add_argument("--queries", type=int, default=1 << 16)
    parser.add_argument("--k", type=int, default=100)
    parser.add_argument("--repeats", type=int, default=6)
    arguments = parser.parse_args(argv)
    print(f"machine: {platform.platform()}, {os.cpu_count()} CPUs, numpy {np.__version__}, "
          f"scipy {scipy.__version__}")
    scene = load_scene("cornell")
    rng = np.random.default_rng(3)
    records, _ = trace_photons(scene, RayTracer(scene, workers=2),
                               emit_photons(scene, arguments.emitted, rng=rng), rng=rng)
    maps = {"before (float32, leaf 16)": PlainMap(records),
            "after (packed, leaf 64)": PhotonMap.from_records(records)}
    rng = np.random.default_rng(0)
    pick = rng.integers(0, len(records), arguments.queries)
    position, normal = records.position[pick], records.normal[pick]
    seconds = {name: [] for name in maps}
    for _ in range(arguments.repeats):
        for name, photon_map in maps.items():
            start = time.process_time()
            irradiance_estimate(photon_map, position, normal, k=arguments.k, max_radius=0.4,
                                workers=1)
            seconds[name].append(time.process_time() - start)
    scale = (1 << 20) / arguments.queries
    print(f"{len(records):,} photons, {arguments.queries:,} queries at k = {arguments.k}, "
          f"one thread, best and median of {arguments.repeats} (CPU seconds):")
    for name, values in seconds.items():
        print(f"  {name:<26} best {min(values):.2f} s, median {np.median(values):.2f} s"
              f"  -> {min(values) * scale:.1f} s per million queries")


if __name__ == "__main__":
    main()
