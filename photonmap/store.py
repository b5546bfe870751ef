"""Step 3 of the photon pass: the photon map.

The lecture: *"At every diffuse hit the photon's position, incoming direction and power are
stored in the photon map, a kd-tree, so that the photons near a point can be found
quickly."*

Here the map is a structure of arrays, one row per photon, plus a
``scipy.spatial.cKDTree`` over the positions. The arrays are float32, as photon maps are
meant to be compact (shading still computes in float64): per photon 12 bytes of position,
12 of incoming direction, 12 of power, 12 of surface normal, 1 of bounce count and 1 of
path type, 50 bytes in all. cKDTree keeps its own float64 copy of the points and an index
(8 bytes) per point: 32 bytes more. Jensen's photon is 20 bytes: float32 position, power as
4 bytes of shared-exponent RGBE, the direction as two bytes (theta, phi) and a 2-byte flag
for the kd-tree's splitting plane, which his tree keeps inside the photons themselves.
:meth:`PhotonMap.bytes_per_photon` reports what this map costs.
"""

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from .scatter import PhotonRecords

FIELDS = ("position", "direction", "power", "normal", "bounces", "path")


@dataclass(frozen=True)
class PhotonMap:
    """Photons as arrays, and a kd-tree over their positions.

    Attributes
    ----------
    position : (n, 3) float32, where the photon hit [m]
    direction : (n, 3) float32, its direction of flight as it arrived (unit)
    power : (n, 3) float32, the flux it brought, per RGB channel [W]
    normal : (n, 3) float32, unit surface normal on the side it came from
    bounces : (n,) uint8, surface hits before this one (0: straight from the light)
    path : (n,) uint8, scatter.DIRECT, CAUSTIC or INDIRECT
    tree : scipy.spatial.cKDTree over ``position``
    """

    position: np.ndarray
    direction: np.ndarray
    power: np.ndarray
    normal: np.ndarray
    bounces: np.ndarray
    path: np.ndarray
    tree: cKDTree = field(repr=False, compare=False, default=None)

    def __post_init__(self):
        if self.tree is None:
            object.__setattr__(self, "tree", build_tree(self.position))

    def __len__(self):
        return len(self.position)

    @staticmethod
    def from_records(records, mask=None):
        """Pack scattered photons (scatter.PhotonRecords) into a map; ``mask`` picks rows."""
        if mask is not None:
            records = records.select(mask)
        return PhotonMap(
            position=np.asarray(records.position, dtype=np.float32),
            direction=np.asarray(records.direction, dtype=np.float32),
            power=np.asarray(records.power, dtype=np.float32),
            normal=np.asarray(records.normal, dtype=np.float32),
            bounces=np.asarray(records.bounces, dtype=np.uint8),
            path=np.asarray(records.path, dtype=np.uint8))

    def records(self):
        """The photons back as float64 scatter.PhotonRecords."""
        return PhotonRecords(*(np.asarray(getattr(self, f), dtype=np.float64)
                               if f not in ("bounces", "path") else getattr(self, f)
                               for f in FIELDS))

    # What a photon costs

    def array_bytes(self):
        """Bytes of the photon arrays."""
        return sum(getattr(self, f).nbytes for f in FIELDS)

    def tree_bytes(self):
        """Bytes cKDTree keeps: its float64 copy of the points and its index array."""
        if self.tree is None or len(self) == 0:
            return 0
        return self.tree.data.nbytes + self.tree.indices.nbytes

    def bytes_per_photon(self):
        """(arrays, tree, total) bytes per photon."""
        n = max(len(self), 1)
        arrays, tree = self.array_bytes() / n, self.tree_bytes() / n
        return arrays, tree, arrays + tree

    @property
    def total_power(self):
        """(3,) float64, the summed flux of the map's photons [W]."""
        return self.power.astype(np.float64).sum(axis=0)

    # Saving and loading

    def save(self, path):
        """Write the photon arrays to an ``.npz`` file (the tree is rebuilt on load)."""
        np.savez_compressed(Path(path), **{f: getattr(self, f) for f in FIELDS})

    @staticmethod
    def load(path):
        """Read a map written by :meth:`save`."""
        with np.load(Path(path)) as data:
            missing = [f for f in FIELDS if f not in data.files]
            if missing:
                raise ValueError(f"{path}: not a photon map: missing {', '.join(missing)}")
            return PhotonMap(**{f: data[f] for f in FIELDS})


def build_tree(position):
    """A cKDTree over (n, 3) positions; None for an empty map."""
    if len(position) == 0:
        return None
    return cKDTree(np.asarray(position, dtype=np.float64), leafsize=16,
                   balanced_tree=False, compact_nodes=False)
