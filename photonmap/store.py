"""Step 3 of the photon pass: the photon map.

The lecture: *"At every diffuse hit the photon's position, incoming direction and power are
stored in the photon map, a kd-tree, so that the photons near a point can be found
quickly."*

Here the map is a structure of arrays, one row per photon, plus a
``scipy.spatial.cKDTree`` over the positions. Photon maps are meant to be compact (shading
still computes in float64), so each photon costs:

- position: 24 bytes, the kd-tree's own float64 copy of the points, which *is* the map's
  ``position`` array (cKDTree keeps a float64 copy whatever it is given, so a float32
  copy beside it would only add 12 bytes);
- the tree's index array, 8 bytes, and its nodes, about 3 bytes (72 bytes a node, one
  node for every ~24 photons with ``LEAF_SIZE`` = 64);
- power: float32 RGB, 12 bytes;
- incoming direction and surface normal: 3 signed bytes each, ``round(127 v)``, good to
  half a degree (:func:`encode_unit`, :func:`decode_unit`); ``direction`` and ``normal``
  read back as (n, 3) float32 unit vectors;
- bounce count and path type, 1 byte each.

About 55 bytes in all, with the tree. Jensen's photon is 20 bytes: float32 position,
power as 4 bytes of shared-exponent RGBE, the direction as two bytes (theta, phi) and a
2-byte flag for the kd-tree's splitting plane, which his tree keeps inside the photons
themselves. :meth:`PhotonMap.bytes_per_photon` reports what this map costs;
``benchmarks/memory.py`` measures it for ten million photons.
"""

from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree

from .scatter import PhotonRecords

FIELDS = ("position", "direction", "power", "normal", "bounces", "path")
SAVED = ("position", "direction_code", "power", "normal_code", "bounces", "path")
UNIT_CODE = 127.0      # a unit vector's components as signed bytes: round(127 v)
LEAF_SIZE = 64         # photons per kd-tree leaf: fewer nodes, and no slower at k ~ 100
NODE_BYTES = 72        # scipy's ckdtreenode: 9 fields of 8 bytes


# Unit vectors in three bytes

def encode_unit(vector):
    """(n, 3) unit vectors as (n, 3) int8 codes ``round(127 v)``."""
    vector = np.asarray(vector, dtype=np.float64).reshape(-1, 3)
    return np.clip(np.round(UNIT_CODE * vector), -127, 127).astype(np.int8)


def decode_unit(code):
    """(..., 3) int8 codes back to float32 unit vectors ``c / |c|`` (error < 0.5 degree)."""
    vector = code.astype(np.float32)
    length = np.sqrt(np.einsum("...j,...j->...", vector, vector))
    return vector / np.where(length > 0, length, np.float32(1.0))[..., None]


def as_code(vector):
    """int8 codes as they are; float unit vectors encoded."""
    vector = np.asarray(vector)
    if vector.dtype == np.int8:
        return vector.reshape(-1, 3)
    return encode_unit(vector)


class PhotonMap:
    """Photons as arrays, and a kd-tree over their positions.

    Parameters
    ----------
    position : (n, 3), where the photons hit [m]
    direction, normal : (n, 3) unit vectors (float), or their int8 codes
    power : (n, 3) [W]
    bounces, path : (n,)
    tree : cKDTree over ``position``, or None to build one

    Attributes
    ----------
    position : (n, 3) float64, where the photon hit [m]; the kd-tree's own array, read-only
    direction : (n, 3) float32, its direction of flight as it arrived (unit), decoded
        from ``direction_code`` (n, 3) int8 on each access
    power : (n, 3) float32, the flux it brought, per RGB channel [W]
    normal : (n, 3) float32, unit surface normal on the side it came from, decoded from
        ``normal_code`` (n, 3) int8 on each access; :meth:`normal_of` decodes some rows
    bounces : (n,) uint8, surface hits before this one (0: straight from the light)
    path : (n,) uint8, scatter.DIRECT, CAUSTIC or INDIRECT
    tree : scipy.spatial.cKDTree over ``position``; None for an empty map
    """

    def __init__(self, position, direction, power, normal, bounces, path, tree=None):
        if tree is None:
            position = np.array(position, dtype=np.float64, order="C").reshape(-1, 3)
            tree = build_tree(position)
        else:
            position = tree.data
        position.flags.writeable = False          # moving photons would break the tree
        self.position = position
        self.tree = tree
        self.direction_code = as_code(direction)
        self.normal_code = as_code(normal)
        self.power = np.asarray(power, dtype=np.float32).reshape(-1, 3)
        self.bounces = np.asarray(bounces, dtype=np.uint8)
        self.path = np.asarray(path, dtype=np.uint8)

    def __len__(self):
        return len(self.position)

    def __repr__(self):
        return f"PhotonMap({len(self):,} photons, {self.bytes_per_photon()[2]:.1f} B each)"

    @property
    def direction(self):
        return decode_unit(self.direction_code)

    @property
    def normal(self):
        return decode_unit(self.normal_code)

    def normal_of(self, index):
        """The unit normals (..., 3) float32 of the photons ``index`` (any int array)."""
        return decode_unit(self.normal_code[index])

    @staticmethod
    def from_records(records, mask=None):
        """Pack scattered photons (scatter.PhotonRecords) into a map; ``mask`` picks rows."""
        if mask is not None:
            records = records.select(mask)
        return PhotonMap(position=records.position, direction=records.direction,
                         power=records.power, normal=records.normal,
                         bounces=records.bounces, path=records.path)

    def records(self):
        """The photons back as float64 scatter.PhotonRecords."""
        return PhotonRecords(*(np.asarray(getattr(self, f), dtype=np.float64)
                               if f not in ("bounces", "path") else getattr(self, f)
                               for f in FIELDS))

    # What a photon costs

    def array_bytes(self):
        """Bytes of the photon arrays besides the tree's (codes, power, bounces, path)."""
        return sum(getattr(self, f).nbytes for f in SAVED if f != "position")

    def tree_bytes(self):
        """Bytes cKDTree keeps: its float64 points (the map's positions), its index array
        and its nodes."""
        if self.tree is None or len(self) == 0:
            return 0
        return self.tree.data.nbytes + self.tree.indices.nbytes + self.tree.size * NODE_BYTES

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
        np.savez_compressed(Path(path), **{f: getattr(self, f) for f in SAVED})

    @staticmethod
    def load(path):
        """Read a map written by :meth:`save` (or one with float direction and normal)."""
        with np.load(Path(path)) as data:
            names = {f: f for f in FIELDS}
            for name in ("direction", "normal"):
                if f"{name}_code" in data.files:
                    names[name] = f"{name}_code"
            missing = [names[f] for f in FIELDS if names[f] not in data.files]
            if missing:
                raise ValueError(f"{path}: not a photon map: missing {', '.join(missing)}")
            return PhotonMap(**{f: data[names[f]] for f in FIELDS})


def build_tree(position):
    """A cKDTree over (n, 3) float64 positions, sharing their array; None if empty."""
    if len(position) == 0:
        return None
    return cKDTree(position, leafsize=LEAF_SIZE, balanced_tree=False, compact_nodes=False,
                   copy_data=False)
