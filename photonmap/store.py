"""1C, store: the photon map, a cache of where photons struck and what they carried.

The lecture, step 1C: *"Wherever energy is absorbed, cache the location, direction and
energy of the photon in the photon map. The photon map data structure must support fast
insertion and fast nearest-neighbor lookup; a kd-tree is often used."* And: *"Your data
structure is going to have to be very space-efficient."*

Here the map is a structure of arrays, one row per photon, and a ``scipy.spatial.cKDTree``
over the positions. A photon costs 55 to 62 bytes:

    position         24   float64, the kd-tree's own points (cKDTree works in float64
                          whatever it is given, so a float32 copy would only add 12)
    tree index        8   the kd-tree's permutation of the photons
    tree nodes   3.5-10   one node per ~20 photons with ``LEAF_SIZE`` = 64 (3.5 bytes
                          a photon), and the spare room of SciPy's node buffer
    power            12   float32 RGB [W]
    direction         3   incoming direction, 3 signed bytes ``round(127 v)``
    normal            3   surface normal, the same code (good to half a degree)
    bounces, path     2   one byte each

SciPy does not show the tree's nodes as an array; ``tests/test_store.py`` measures them
(:func:`support.memory.tree_node_bytes`: the memory a fresh process gains while it builds
the tree) and holds the whole to this table. Jensen's photon is 20 bytes (float32
position, RGBE power, two bytes of direction, a 2-byte kd-tree flag);
``benchmarks/memory.py`` measures ten million photons of ours.

What a photon caches, and where (:func:`cache_photons`, called by the photon pass at
every bounce): where it struck, its direction of flight as it arrived and the power it
arrived with, with the shading normal on the side it came from (for the radiance
estimate's normal test), its bounce count and its path type. The nearest-neighbour
look-up (:meth:`PhotonMap.nearest`) finds the k nearest photons within a radius, as the
radiance estimate (2C) asks for them.

Beyond the lecture: the slides cache a photon "wherever energy is absorbed"; like Jensen,
this code caches one at *every* hit on a surface with a diffuse part, before the roulette
decides its fate, with the power that arrived: the incident flux the radiance estimate
needs, direct light included. The slides ask for "fast insertion"; this map is never
inserted into: its kd-tree is built once, over all the photons, when the pass is over,
and only look-ups are fast.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .support.sampling import take

FIELDS = ("position", "direction", "power", "normal", "bounces", "path")
SAVED = ("position", "direction_code", "power", "normal_code", "bounces", "path")
UNIT_CODE = 127.0      # a unit vector's components as signed bytes: round(127 v)
LEAF_SIZE = 64         # photons per kd-tree leaf: fewer nodes, and no slower at k ~ 100
MAX_BOUNCE_COUNT = 255                      # bounce counts are stored as uint8, saturated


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
        index = as_index(mask)
        fields = [np.take(getattr(self, name), index, axis=0) for name in FIELDS]
        return PhotonRecords(*fields)

    @staticmethod
    def concatenate(parts, order=None):
        """``parts`` one after the other, then their rows ``order``: a field at a time."""
        if not parts:
            return empty_records()
        fields = []
        for name in FIELDS:
            # one field at a time: each joined field is freed as soon as its rows are taken
            joined = np.concatenate([getattr(part, name) for part in parts])
            if order is not None:
                joined = np.take(joined, order, axis=0)
            fields.append(joined)
        return PhotonRecords(*fields)


def empty_records():
    vectors = np.zeros((0, 3))
    flags = np.zeros(0, np.uint8)
    return PhotonRecords(vectors, vectors, vectors, vectors, flags, flags)


def as_index(mask):
    """A boolean mask or an index array as an index array."""
    mask = np.asarray(mask)
    return np.flatnonzero(mask) if mask.dtype == bool else mask


# What a photon caches: the slide's location, direction and energy

# Assignment 1C.1
def cache_photons(hits, facing, direction, power, path, bounce, is_diffuse):
    """The photons of one bounce that the map caches, and what it caches of each.

    A photon is cached where it struck a surface with a diffuse part, before the
    roulette decides its fate: its location (the hit point), its direction of flight as
    it arrived and its energy (the power it arrived with), with the shading normal on the
    side it came from, its bounce count (saturated at 255) and its path type.

    Parameters
    ----------
    hits : support.trace.Hits, where the photons struck (``hits.hit`` False: nothing)
    facing : (shading, geometric) normals at the hits, (n, 3) each, turned to the side the
        photons came from (:meth:`Hits.facing`)
    direction : (n, 3) float64, each photon's direction of flight as it arrived (unit)
    power : (n, 3) float64, the flux it arrived with [W]
    path : (n,) uint8, its path type so far: DIRECT, CAUSTIC or INDIRECT
    bounce : int, the surface hits before this one (0: straight from the light)
    is_diffuse : (M,) bool, the materials with a diffuse part (``Scene.is_diffuse``)

    Returns
    -------
    cached : (s,) int64, the rows of the photons cached, in order
    records : PhotonRecords of those s photons
    """
    material = np.where(hits.hit, hits.material, 0)
    cached = np.flatnonzero(hits.hit & np.take(is_diffuse, material))
    bounces = np.full(len(cached), min(bounce, MAX_BOUNCE_COUNT), np.uint8)
    records = PhotonRecords(take(hits.position, cached), take(direction, cached),
                            take(power, cached), take(facing[0], cached), bounces,
                            np.take(path, cached))
    return cached, records


# Unit vectors in three bytes

def encode_unit(vector):
    """(n, 3) unit vectors as (n, 3) int8 codes ``round(127 v)``."""
    code = UNIT_CODE * np.asarray(vector, dtype=np.float64).reshape(-1, 3)
    np.rint(code, out=code)
    np.clip(code, -127, 127, out=code)
    return code.astype(np.int8)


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


# The photon map: the photons in the map's layout, and a kd-tree over their positions

class PhotonMap:
    """Photons as arrays, one row each, and a kd-tree over their positions.

    A photon pass packs each chunk of records into a PhotonMap (:func:`pack_records`)
    and joins the chunks (:meth:`join`); the kd-tree is built once, over the whole map
    (:meth:`build_tree`).

    Parameters
    ----------
    position, direction, power, normal, bounces, path : as below (direction and normal as
        float unit vectors or their int8 codes; position is taken, not copied)

    Attributes
    ----------
    position : (n, 3) float64, where the photon hit [m]; read-only, since the kd-tree's
        points are this array
    direction_code, normal_code : (n, 3) int8, unit vectors as ``round(127 v)``
    power : (n, 3) float32, the flux it brought, per RGB channel [W]
    bounces : (n,) uint8, surface hits before this one (0: straight from the light)
    path : (n,) uint8, scatter.DIRECT, CAUSTIC or INDIRECT
    """

    def __init__(self, position, direction, power, normal, bounces, path):
        position = np.ascontiguousarray(position, dtype=np.float64).reshape(-1, 3)
        position.flags.writeable = False          # moving photons would break the tree
        self.position = position
        self.direction_code = as_code(direction)
        self.normal_code = as_code(normal)
        self.power = np.asarray(power, dtype=np.float32).reshape(-1, 3)
        self.bounces = np.asarray(bounces, dtype=np.uint8)
        self.path = np.asarray(path, dtype=np.uint8)
        self.kd_tree = None

    def __len__(self):
        return len(self.position)

    def __repr__(self):
        return f"PhotonMap({len(self):,} photons)"

    @property
    def direction(self):
        """(n, 3) float32 unit vectors, the photons' directions of flight as they arrived."""
        return decode_unit(self.direction_code)

    @property
    def normal(self):
        """(n, 3) float32 unit surface normals, on the side the photons came from."""
        return decode_unit(self.normal_code)

    def normal_of(self, index):
        """The unit normals (..., 3) float32 of the photons ``index`` (any int array)."""
        return decode_unit(self.normal_code[index])

    @property
    def total_power(self):
        """(3,) float64, the summed flux of the map's photons [W]."""
        return self.power.astype(np.float64).sum(axis=0)

    def select(self, mask):
        """The photons ``mask`` picks (a boolean mask or an index array), as a new map."""
        index = as_index(mask)
        fields = [np.take(getattr(self, name), index, axis=0) for name in SAVED]
        return PhotonMap(*fields)

    @staticmethod
    def join(parts):
        """The photons of the list ``parts`` one after the other. The list is emptied as
        they are joined, one field at a time, so no more than one field is held twice."""
        if len(parts) == 0:
            return pack_records(empty_records())
        if len(parts) == 1:
            return parts.pop()
        columns = [{name: getattr(part, name) for name in SAVED} for part in parts]
        parts.clear()
        fields = [np.concatenate([column.pop(name) for column in columns]) for name in SAVED]
        return PhotonMap(*fields)

    # The kd-tree

    def build_tree(self):
        """Build the kd-tree over the positions (once) and return the map."""
        if self.kd_tree is None:
            self.kd_tree = build_tree(self.position)
        return self

    @property
    def tree(self):
        """scipy.spatial.cKDTree over ``position``, built on first use (a render that
        reads irradiance off texels never needs one); None for an empty map."""
        return self.build_tree().kd_tree

    # Assignment 1C.2
    def nearest(self, position, k, max_radius, *, workers=-1):
        """The k nearest photons within ``max_radius`` of each point, nearest first.

        Parameters
        ----------
        position : (n, 3) float64, the query points [m]
        k : int, photons per point
        max_radius : float, the farthest a photon may lie from its point [m]
        workers : int, threads for the kd-tree (-1: all cores)

        Returns
        -------
        distance : (n, k) float64, the photons' distances from the point [m], ascending;
            inf where fewer than k photons lie within ``max_radius``
        index : (n, k) int64, the photons' rows in the map; ``len(self)`` where none was
            found (SciPy's ``cKDTree.query`` says "not found" the same way)
        """
        n = len(position)
        if len(self) == 0 or k <= 0:
            return np.full((n, max(k, 0)), np.inf), np.full((n, max(k, 0)), len(self))
        distance, index = self.tree.query(position, k=k, distance_upper_bound=max_radius,
                                          workers=workers)
        return distance.reshape(n, k), index.reshape(n, k)

    @staticmethod
    def from_records(records, mask=None):
        """Pack scattered photons (scatter.PhotonRecords) into a map; ``mask`` picks rows."""
        return pack_records(records, mask)

    # What a photon costs

    def bytes_per_photon(self):
        """(arrays, tree) bytes per photon, as NumPy counts them: the photons' own arrays
        (power, codes, bounces, path), and the kd-tree's arrays (its float64 points, which
        are ``position``, and its index). The tree's nodes, which SciPy does not show,
        add 3.5 to 10 bytes more (see the module docstring)."""
        n = max(len(self), 1)
        arrays = sum(getattr(self, name).nbytes for name in SAVED if name != "position")
        if len(self) == 0:
            return arrays / n, 0.0
        tree = self.tree.data.nbytes + self.tree.indices.nbytes
        return arrays / n, tree / n

    # Saving and loading

    def save(self, path):
        """Write the photon arrays to an ``.npz`` file (the tree is rebuilt on load)."""
        np.savez_compressed(Path(path), **{name: getattr(self, name) for name in SAVED})

    @staticmethod
    def load(path):
        """Read a map written by :meth:`save` (or one with float direction and normal)."""
        with np.load(Path(path)) as data:
            # direction and normal as int8 codes where the file has them, else as floats
            names = {}
            for name in FIELDS:
                names[name] = f"{name}_code" if f"{name}_code" in data.files else name
            missing = [names[name] for name in FIELDS if names[name] not in data.files]
            if missing:
                raise ValueError(f"{path}: not a photon map: missing {', '.join(missing)}")
            return PhotonMap(*(data[names[name]] for name in FIELDS))


def pack_records(records, mask=None):
    """Records packed as the map keeps them; ``mask`` (boolean or index array) picks rows.

    The positions are copied: the map never shares an array with the records."""
    if mask is not None:
        records = records.select(mask)
        position = records.position
    else:
        position = records.position.copy()
    return PhotonMap(position.reshape(-1, 3), encode_unit(records.direction),
                     np.asarray(records.power, dtype=np.float32).reshape(-1, 3),
                     encode_unit(records.normal), records.bounces.astype(np.uint8),
                     records.path.astype(np.uint8))


def build_tree(position):
    """A ``scipy.spatial.cKDTree`` over (n, 3) float64 positions, sharing their array;
    None if empty. SciPy's spatial module is imported here, where a tree is first needed
    (a render that reads irradiance off texels needs none)."""
    from scipy.spatial import cKDTree

    if len(position) == 0:
        return None
    return cKDTree(position, leafsize=LEAF_SIZE, balanced_tree=False, compact_nodes=False,
                   copy_data=False)
