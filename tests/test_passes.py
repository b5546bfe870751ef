"""The photon passes (photonmap/passes.py): the renderer runs the notebooks' chain.

- One code path: the pass's records are, bit for bit, what ``emit.emit_photons`` then
  ``scatter.trace_photons`` then ``store.pack_records`` give chunk by chunk with each
  chunk's generator, and what ``render`` keeps as its photon map.
- The same seed gives the same photons whatever the number of workers.
- Several lights (issue 9, part 7): in the renderer's own pass every photon of light l
  carries exactly Phi_l / n_l, n_l by the lights' power, and the emitted power adds up to
  sum_l Phi_l to rounding.
- The caustic pass: the same chain with aimed photons, its CAUSTIC records kept.
"""

import numpy as np
import pytest

from photonmap import passes
from photonmap.caustics import aim_photons, specular_targets
from photonmap.emit import emit_photons, photon_counts
from photonmap.render import RenderSettings, render
from photonmap.scatter import CAUSTIC, DIRECT, trace_photons
from photonmap.scene import load_scene, scene_from_dict
from photonmap.store import SAVED, PhotonMap, pack_records
from photonmap.support.trace import RayTracer

pytestmark = [pytest.mark.step_1A, pytest.mark.step_1B, pytest.mark.step_1C]


def assert_same_photons(one, two):
    assert len(one) == len(two)
    for name in SAVED:
        assert np.array_equal(getattr(one, name), getattr(two, name)), name


def notebook_chain(scene, count, seed, max_bounces=passes.DEFAULT_MAX_BOUNCES):
    """The lessons' chain, chunk by chunk, with each chunk's own generator."""
    tracer = RayTracer(scene, workers=1)
    seeds = np.random.SeedSequence(seed).spawn(-(-count // passes.PHOTON_CHUNK))
    parts = []
    for number, chunk_seed in enumerate(seeds):
        rng = np.random.default_rng(chunk_seed)
        start = number * passes.PHOTON_CHUNK
        photons = emit_photons(scene, count, rng=rng,
                               part=slice(start, start + passes.PHOTON_CHUNK))
        records, _ = trace_photons(scene, tracer, photons, rng=rng, max_bounces=max_bounces)
        parts.append(pack_records(records))
    return PhotonMap.join(parts)


def test_the_pass_is_the_notebooks_chain_bit_for_bit():
    scene = load_scene("cornell")
    count = 2 * passes.PHOTON_CHUNK + 1234           # three chunks, the last one short
    photons, stats = passes.photon_pass(scene, count, seed=7, workers=2)
    assert stats.emitted == count and stats.stored == len(photons)
    assert_same_photons(photons, notebook_chain(scene, count, 7))


def test_one_chunk_is_the_plain_chain():
    # Below one chunk, the chain is exactly a notebook's: emit all, trace all.
    scene = load_scene("cornell")
    rng = np.random.default_rng(np.random.SeedSequence(3).spawn(1)[0])
    photons = emit_photons(scene, 5000, rng=rng)
    records, _ = trace_photons(scene, RayTracer(scene, workers=1), photons, rng=rng)
    packed, _ = passes.photon_pass(scene, 5000, seed=3)
    assert_same_photons(packed, pack_records(records))


def test_same_seed_same_photons_whatever_the_workers():
    scene = load_scene("cornell")
    count = passes.PHOTON_CHUNK + 999
    one, _ = passes.photon_pass(scene, count, seed=5, workers=1)
    two, _ = passes.photon_pass(scene, count, seed=5, workers=2,
                                tracer=RayTracer(scene, workers=2))
    assert_same_photons(one, two)


def test_the_renderer_keeps_the_passes_photons():
    scene = load_scene("cornell")
    settings = RenderSettings(photons=20_000, spp=1, width=8, height=8, seed=11,
                              mode="photons", gather_rays=0)
    result = render(scene, settings)
    photons, stats = passes.photon_pass(scene, 20_000,
                                        seed=np.random.SeedSequence(11).spawn(3)[0])
    assert stats.stored == result.photon_stats.stored == len(photons)
    assert_same_photons(result.photon_map, photons)


def three_lights():
    """A closed white box lit by a red area light (1 m^2, facing down), a blue point light
    and a dim white point light, of mean power pi, 5.9 and 0.63 W."""
    return scene_from_dict({
        "camera": {"position": [0, 0, 0.9], "look_at": [0, 0, 0], "fov": 60,
                   "width": 8, "height": 8},
        "materials": {"wall": {"diffuse": 0.5},
                      "lamp": {"diffuse": 0.0, "emission": [2.0, 0.5, 0.5]}},
        "shapes": [{"type": "cube", "material": "wall"},
                   {"name": "lamp", "type": "rectangle", "material": "lamp",
                    "translate": [0, 0.99, 0], "rotate": {"axis": "x", "degrees": 90},
                    "scale": [0.5, 0.5, 1]}],
        "lights": [{"type": "point", "position": [0.3, 0, 0], "intensity": [0.2, 0.2, 1.0]},
                   {"type": "point", "position": [-0.3, -0.5, 0.2],
                    "intensity": [0.05, 0.05, 0.05]}],
    })


def test_several_lights_each_photon_carries_its_lights_power_over_its_count():
    scene = three_lights()
    assert len(scene.area_lights) == 1 and len(scene.point_lights) == 2
    count = passes.PHOTON_CHUNK + 4321                 # the chunk boundary cuts a light
    counts = photon_counts(scene.lights, count)
    assert counts.sum() == count and np.all(counts > 0)
    photons, stats = passes.photon_pass(scene, count, seed=21, workers=2)
    total = sum(light.power for light in scene.lights)
    assert stats.emitted == count
    # to rounding: a float64 sum of n terms errs by less than n * eps relatively
    assert np.allclose(stats.emitted_power, total, rtol=count * np.finfo(float).eps, atol=0)
    # A photon's first record carries what it left its light with (the walls store
    # before the roulette): exactly one of the float32 values of Phi_l / n_l.
    expected = np.array([light.power / n for light, n in zip(scene.lights, counts)],
                        dtype=np.float32)                                  # (3, 3)
    first = photons.power[photons.bounces == 0]
    match = np.all(first[:, None, :] == expected[None, :, :], axis=2)      # (m, 3)
    assert np.all(match.sum(axis=1) == 1)
    # Every photon of the area light first hits a wall, so each has a first record; a
    # point light's photon that first hits the lamp (which stores nothing) has none.
    seen = match.sum(axis=0)
    assert seen[0] == counts[0]
    assert np.all((seen[1:] > 0.8 * counts[1:]) & (seen[1:] < counts[1:]))
    assert np.all(photons.path[photons.bounces == 0] == DIRECT)


def caustic_chain(scene, count, seed):
    """The caustic pass written out: aim, trace, keep CAUSTIC, chunk by chunk."""
    tracer = RayTracer(scene, workers=1)
    targets = specular_targets(scene)
    parts = []
    for chunk in passes.caustic_chunks(scene, targets, count, seed=seed):
        rng = np.random.default_rng(chunk.seed)
        photons = aim_photons(scene.lights[chunk.light], targets, np.array(chunk.counts),
                              chunk.target, chunk.n, rng=rng, offset=tracer.epsilon)
        records, _ = trace_photons(scene, tracer, photons, rng=rng)
        parts.append(pack_records(records, records.path == CAUSTIC))
    return PhotonMap.join(parts)


def test_the_caustic_pass_is_its_chain_and_keeps_only_caustic_paths():
    scene = load_scene("cornell-spheres")
    count = passes.PHOTON_CHUNK + 500
    caustic_map, stats = passes.caustic_pass(scene, count, seed=4, workers=2)
    assert stats.aimed == count and stats.stored == len(caustic_map) > 0
    assert np.all(caustic_map.path == CAUSTIC) and np.all(caustic_map.bounces >= 1)
    assert_same_photons(caustic_map, caustic_chain(scene, count, 4))
    one, _ = passes.caustic_pass(scene, count, seed=4, workers=1)
    assert_same_photons(one, caustic_map)
