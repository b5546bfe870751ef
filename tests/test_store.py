"""The photon map, step 1C: the checks of photonmap/checks/store.py, each on the one
function it grades (what a photon caches, and the nearest-neighbour look-up against a
brute-force distance matrix), and the map's plumbing, handed out written: the arrays read
back, a mask, the bytes per photon, the .npz round trip."""

import numpy as np
import pytest

from photonmap.checks.grading import check_id, checks_of
from photonmap.scatter import PhotonRecords
from photonmap.store import SAVED

pytestmark = pytest.mark.step_1C     # the lecture's step 1C (pytest -m step_1C)


def random_records(n, seed=0):
    rng = np.random.default_rng(seed)
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    return PhotonRecords(position=rng.random((n, 3)), direction=-normal,
                         power=rng.random((n, 3)) * 1e-3, normal=normal,
                         bounces=rng.integers(0, 5, n).astype(np.uint8),
                         path=rng.integers(0, 3, n).astype(np.uint8))


@pytest.fixture
def store(impl):
    return impl("store")


@pytest.mark.parametrize("check", checks_of("store"), ids=check_id)
def test_each_function_alone(check, submission):
    """``python -m photonmap check store FILE`` runs the same checks on the same hybrids."""
    submission("store").run(check)


def test_map_holds_what_was_recorded(store):
    # Packed as the map likes (positions in the tree, unit vectors in a few bytes), but
    # read back as (n, 3) arrays: positions to float32 precision or better, directions
    # and normals to within a degree, power to float32 precision.
    records = random_records(1000)
    photon_map = store.PhotonMap.from_records(records)
    assert len(photon_map) == 1000
    assert photon_map.position.shape == (1000, 3)
    assert np.allclose(photon_map.position, records.position, atol=1e-6)
    for name in ("direction", "normal"):
        unit = np.asarray(getattr(photon_map, name), dtype=np.float64)
        assert unit.shape == (1000, 3)
        cos = np.einsum("ij,ij->i", unit, getattr(records, name)) / np.linalg.norm(unit, axis=1)
        assert np.all(cos > np.cos(np.radians(1.0)))
    assert np.allclose(photon_map.power, records.power, rtol=1e-6)
    assert np.array_equal(photon_map.bounces, records.bounces)
    assert np.array_equal(photon_map.path, records.path)
    assert np.allclose(photon_map.total_power, records.power.sum(axis=0), rtol=1e-5)


def test_a_mask_selects_photons(store):
    records = random_records(1000)
    indirect = records.bounces >= 1
    photon_map = store.PhotonMap.from_records(records, indirect)
    assert len(photon_map) == int(indirect.sum())
    assert np.all(photon_map.bounces >= 1)


def test_bytes_per_photon_are_what_the_docstring_states(store):
    """store.py's table: 55 to 62 bytes a photon, measured for the Cornell box's photons.
    The arrays are counted by NumPy; the kd-tree's nodes, which SciPy does not show, by
    the memory a fresh process gains while it builds the tree; a float64 copy of the
    points (24 bytes more) or a float64 power (12 more) would break the bound."""
    from photonmap import load_scene
    from photonmap.passes import photon_pass
    from photonmap.support.memory import tree_node_bytes

    photons, _ = photon_pass(load_scene("cornell"), 200_000, seed=1)     # the default
    photon_map = store.PhotonMap(*(getattr(photons, name) for name in SAVED))
    n = len(photon_map)
    arrays, tree = photon_map.bytes_per_photon()
    # what NumPy counts, field by field: power 12, two codes 3 + 3, bounces and path 1 + 1
    assert arrays == pytest.approx(12 + 3 + 3 + 1 + 1)
    assert photon_map.tree.data.nbytes == 24 * n                  # the positions, not copied
    assert np.shares_memory(photon_map.tree.data, photon_map.position)
    assert tree == pytest.approx(24 + 8)                          # the points and the index
    nodes = tree_node_bytes(photon_map.position)
    if np.isnan(nodes):
        pytest.skip("no /proc/self/statm: the tree's nodes cannot be measured here")
    assert 3.0 < nodes < 10.0, nodes
    assert 55.0 <= arrays + tree + nodes <= 62.0, (arrays, tree, nodes)


def test_save_and_load_round_trip(store, tmp_path):
    photon_map = store.PhotonMap.from_records(random_records(777))
    path = tmp_path / "map.npz"
    photon_map.save(path)
    loaded = store.PhotonMap.load(path)
    for name in ("position", "direction", "power", "normal", "bounces", "path"):
        assert np.array_equal(getattr(loaded, name), getattr(photon_map, name))
    distance, index = loaded.tree.query([0.5, 0.5, 0.5], k=3)
    assert np.all(np.diff(distance) >= 0)
