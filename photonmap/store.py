"""1C, store: the photon map, a cache of where photons struck and what they carried.

The lecture, step 1C: *"Wherever energy is absorbed, cache the location, direction and
energy of the photon in the photon map. The photon map data structure must support fast
insertion and fast nearest-neighbor lookup; a kd-tree is often used."* And: *"Your data
structure is going to have to be very space-efficient."* Here the map is a structure of
arrays, one row per photon, and a ``scipy.spatial.cKDTree`` over the positions; a photon
costs ``24 + 8 + 3 + 12 + 3 + 3 + 1 + 1 = 55`` bytes: its position (the tree's own
float64 points, which *are* the map's ``position``: cKDTree copies to float64 whatever
it is given, so a float32 copy would only add 12), the tree's index and nodes (72 bytes
a node, one per ~24 photons with ``LEAF_SIZE`` = 64), float32 RGB power, the incoming
direction and the surface normal in 3 signed bytes each, ``round(127 v)``, good to half
a degree (:func:`encode_unit`, :func:`decode_unit`), and the bounce count and path type.
Jensen's photon is 20 bytes (float32 position, RGBE power, two bytes of direction, a
2-byte kd-tree flag). :meth:`PhotonMap.bytes_per_photon` reports this map's cost;
``benchmarks/memory.py`` measures ten million photons.

Beyond the lecture: the slides cache a photon "wherever energy is absorbed"; like Jensen,
this code caches one at *every* hit on a surface with a diffuse part, before the roulette
decides its fate, with the power that arrived (:func:`scatter.trace_photons`): the
incident flux the radiance estimate needs, direct light included. The slides ask for
"fast insertion"; this map is never inserted into: its kd-tree is built once, over all
the photons, when the pass is over (half a second a million), and only look-ups are fast.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

FIELDS = ("position", "direction", "power", "normal", "bounces", "path")
SAVED = ("position", "direction_code", "power", "normal_code", "bounces", "path")
UNIT_CODE = 127.0      # a unit vector's components as signed bytes: round(127 v)
LEAF_SIZE = 64         # photons per kd-tree leaf: fewer nodes, and no slower at k ~ 100
NODE_BYTES = 72        # scipy's ckdtreenode: 9 fields of 8 bytes


# The photon pass's records

@dataclass(frozen=True)
class PhotonRecords:
    """The photons stored at diffuse hits, as the photon pass makes them (float64).

    Attributes
    ----------
    position : (n, 3) float64, the hit point [m]
    direction : (n, 3) float64, the photon's direction of flight as it arrived (unit)
    power : (n, 3) float64, the flux that arrived, per RGB channel [W]
    normal : (n, 3) float64, unit shading normal on the side the photon came from
    bounces : (n,) uint8, surface hits before this one (0: from the light; 255: or more)
    path : (n,) uint8, DIRECT, CAUSTIC or INDIRECT
    """

    position: np.ndarray
    direction: np.ndarray
    power: np.ndarray
    normal: np.ndarray
    bounces: np.ndarray
    path: np.ndarray

    def __len__(self):
        return len(self.position)

    def select(self, mask):
        """The records ``mask`` picks (a boolean mask or an index array)."""
        index = np.flatnonzero(mask) if np.asarray(mask).dtype == bool else mask
        return PhotonRecords(*(np.take(getattr(self, f), index, axis=0)
                               for f in FIELDS))

    @staticmethod
    def concatenate(parts, order=None):
        """``parts`` one after the other, then their rows ``order``: a field at a time."""
        if not parts:
            return empty_records()
        # one field at a time: each joined field is freed as soon as its rows are taken
        joined = (np.concatenate([getattr(p, f) for p in parts]) for f in FIELDS)
        return PhotonRecords(*(field if order is None else np.take(field, order, axis=0)
                               for field in joined))


def empty_records():
    empty, no_bytes = np.zeros((0, 3)), np.zeros(0, np.uint8)
    return PhotonRecords(empty, empty, empty, empty, no_bytes, no_bytes)


# Unit vectors in three bytes

# Assignment 1C.1
def encode_unit(vector):
    """(n, 3) unit vectors as (n, 3) int8 codes ``round(127 v)``."""
    code = UNIT_CODE * np.asarray(vector, dtype=np.float64).reshape(-1, 3)
    return np.clip(np.rint(code, out=code), -127, 127, out=code).astype(np.int8)


# Assignment 1C.2
def decode_unit(code):
    """(..., 3) int8 codes back to float32 unit vectors ``c / |c|`` (error < 0.5 degree)."""
    vector = code.astype(np.float32)
    length = np.sqrt(np.einsum("...j,...j->...", vector, vector))
    return vector / np.where(length > 0, length, np.float32(1.0))[..., None]


def as_code(vector):
    """int8 codes as they are; float unit vectors encoded."""
    vector = np.asarray(vector)
    return vector.reshape(-1, 3) if vector.dtype == np.int8 else encode_unit(vector)


# Photons packed as the map keeps them

@dataclass(frozen=True)
class PackedPhotons:
    """Stored photons in the map's layout, 44 bytes each (float64 records take 98).

    Each chunk's records are packed as soon as it is traced (:func:`pack_records`); the
    chunks, joined in order, become a :class:`PhotonMap` without another copy.

    Attributes
    ----------
    position : (n, 3) float64 [m], kept exact: it becomes the kd-tree's points
    direction_code, normal_code : (n, 3) int8, unit vectors as ``round(127 v)``
    power : (n, 3) float32 [W]
    bounces, path : (n,) uint8
    """

    position: np.ndarray
    direction_code: np.ndarray
    power: np.ndarray
    normal_code: np.ndarray
    bounces: np.ndarray
    path: np.ndarray

    def __len__(self):
        return len(self.position)

    @property
    def direction(self):
        """(n, 3) float32 unit vectors, decoded from ``direction_code``."""
        return decode_unit(self.direction_code)

    @property
    def normal(self):
        """(n, 3) float32 unit vectors, decoded from ``normal_code``."""
        return decode_unit(self.normal_code)

    def select(self, mask):
        """The photons ``mask`` picks (a boolean mask or an index array)."""
        index = np.flatnonzero(mask) if np.asarray(mask).dtype == bool else mask
        return PackedPhotons(*(np.take(getattr(self, f), index, axis=0) for f in SAVED))

    @staticmethod
    def join(parts):
        """The photons of the list ``parts`` one after the other. The list is emptied as
        they are joined, one field at a time, so no more than one field is held twice."""
        if len(parts) <= 1:
            return parts.pop() if parts else pack_records(empty_records())
        fields = [{f: getattr(p, f) for f in SAVED} for p in parts]
        parts.clear()
        return PackedPhotons(**{f: np.concatenate([d.pop(f) for d in fields]) for f in SAVED})


# Assignment 1C.3
def pack_records(records, mask=None):
    """Records packed as the map keeps them; ``mask`` (boolean or index array) picks rows.

    The positions are copied: the map never shares an array with the records."""
    records = records.select(mask) if mask is not None else records
    position = records.position if mask is not None else records.position.copy()
    return PackedPhotons(position.reshape(-1, 3), encode_unit(records.direction),
                         np.asarray(records.power, dtype=np.float32).reshape(-1, 3),
                         encode_unit(records.normal), records.bounces.astype(np.uint8),
                         records.path.astype(np.uint8))


class PhotonMap:
    """Photons as arrays, and a kd-tree over their positions.

    Parameters
    ----------
    position, direction, power, normal, bounces, path : as below (direction and normal as
        float unit vectors or their int8 codes; position is taken, not copied)
    tree : cKDTree over ``position``, or None to build one when it is first used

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
    tree : scipy.spatial.cKDTree over ``position``, built on first use (a render that
        reads irradiance off texels never needs one); None for an empty map
    """

    def __init__(self, position, direction, power, normal, bounces, path, tree=None):
        position = tree.data if tree is not None else np.ascontiguousarray(
            position, dtype=np.float64).reshape(-1, 3)
        position.flags.writeable = False          # moving photons would break the tree
        self.position, self._tree = position, tree
        self.direction_code = as_code(direction)
        self.normal_code = as_code(normal)
        self.power = np.asarray(power, dtype=np.float32).reshape(-1, 3)
        self.bounces = np.asarray(bounces, dtype=np.uint8)
        self.path = np.asarray(path, dtype=np.uint8)

    def __len__(self):
        return len(self.position)

    @property
    def tree(self):
        self._tree = build_tree(self.position) if self._tree is None else self._tree
        return self._tree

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
        return PhotonMap.from_packed(pack_records(records, mask))

    @staticmethod
    def from_packed(packed, mask=None):
        """The map of packed photons (:class:`PackedPhotons`); ``mask`` picks rows.

        The map takes the packed arrays as its own (the positions become the kd-tree's
        points and read-only); no array is copied unless ``mask`` is given.
        """
        if mask is not None:
            packed = packed.select(mask)
        return PhotonMap(position=packed.position, direction=packed.direction_code,
                         power=packed.power, normal=packed.normal_code,
                         bounces=packed.bounces, path=packed.path)

    # What a photon costs

    def array_bytes(self):
        """Bytes of the photon arrays besides the tree's (codes, power, bounces, path)."""
        return sum(getattr(self, f).nbytes for f in SAVED if f != "position")

    def tree_bytes(self):
        """Bytes cKDTree keeps: its float64 points (the map's positions), its index array
        and its nodes."""
        if len(self) == 0:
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
            # direction and normal as int8 codes where the file has them, else as floats
            names = {f: f"{f}_code" if f"{f}_code" in data.files else f for f in FIELDS}
            missing = [names[f] for f in FIELDS if names[f] not in data.files]
            if missing:
                raise ValueError(f"{path}: not a photon map: missing {', '.join(missing)}")
            return PhotonMap(**{f: data[names[f]] for f in FIELDS})


# Assignment 1C.4
def build_tree(position):
    """A ``scipy.spatial.cKDTree`` over (n, 3) float64 positions, sharing their array;
    None if empty. It is imported here: that takes 0.4-0.9 s, and texels need no tree."""
    from scipy.spatial import cKDTree
    if len(position) == 0:
        return None
    return cKDTree(position, leafsize=LEAF_SIZE, balanced_tree=False, compact_nodes=False,
                   copy_data=False)
