"""The photon passes: the lecture's steps 1A, 1B and 1C run over seeded chunks.

A pass of ``count`` photons is cut into chunks of ``PHOTON_CHUNK`` consecutive photons
(numbered light by light, as :func:`emit.emit_photons` numbers them). A chunk is the unit
of both seeding and work: it gets a generator of its own, spawned from the pass's one
``SeedSequence``, and a task runs on it exactly the chain a notebook runs,

    photons = emit.emit_photons(scene, count, rng=rng, part=chunk)        # 1A
    records, stats = scatter.trace_photons(scene, tracer, photons, rng=rng)   # 1B
    packed = store.pack_records(records)                                   # 1C

packing the chunk's records at once (44 bytes a photon instead of 98), so a pass never
holds millions of float64 records. The chunks run through :func:`support.parallel.run_tasks`
(threads, processes or a cluster: the steps never see which) and their results are joined
in chunk order, so the same seed gives the same photons, bit for bit, however many
workers run them. :meth:`store.PhotonMap.from_packed` makes the map; its kd-tree is built
here, once, where the rendering pass will look photons up (texels need none).

:func:`build_maps` runs a render's pass 1 as its plan says: the global map (and its
irradiance texels, for final gathering) and the caustic map.

The caustic pass (2D) is the same loop with the caustic step's emission: photons aimed at
the specular objects (:func:`caustics.aim_photons`), traced by the same
``trace_photons``, and only their L S+ D records (path CAUSTIC) kept.

What limits one photon map: it lives in one process, 55 bytes a photon with its kd-tree
(:meth:`store.PhotonMap.bytes_per_photon`), so memory bounds it. Ten million photons take
about 0.55 GB; the pass joins its chunks one field at a time, so besides the packed
photons (44 bytes each) it holds one field of them twice. Every worker of the rendering
pass reads the whole map. Progressive photon mapping never needs a whole map: each of its
passes gathers one pass's photons.
"""

from dataclasses import dataclass

import numpy as np

from .caustics import CausticStats, aim_photons, caustic_counts, specular_targets
from .diffuse import PhotonMaps
from .emit import emit_photons
from .finalgather import precompute_irradiance, texel_report
from .scatter import CAUSTIC, DEFAULT_MAX_BOUNCES, ScatterStats, trace_photons
from .store import PackedPhotons, PhotonMap, pack_records
from .support.parallel import PassContext, run_tasks
from .support.progress import progress_bar

PHOTON_CHUNK = 1 << 16        # photons per chunk: the unit of seeding and of work

# New local processes from a forkserver take 1-2 s to start (it imports NumPy, SciPy,
# Embree and photonmap; forked ones, as the command line's, are ready at once). A pass 1
# of up to this many photons (global and caustic) ends sooner run here while they start
# than run on them once started: 200,000 photons take 1.2-1.5 s here to trace, store and
# drop onto texels, and 2 workers do at most 1.8 times what one does. The photons are
# the same wherever their chunks run.
PHOTONS_WHILE_STARTING = 300_000


@dataclass(frozen=True)
class PhotonChunk:
    """Photons ``start`` to ``stop`` of a pass of ``count``, with their own seed."""

    count: int
    start: int
    stop: int
    seed: np.random.SeedSequence
    max_bounces: int


@dataclass(frozen=True)
class CausticChunk:
    """``n`` photons from light number ``light`` aimed at target number ``target``.

    ``counts`` are that light's photons for each target over the whole pass (the n_j of
    the mixture density).
    """

    light: int
    counts: tuple
    target: int
    n: int
    seed: np.random.SeedSequence
    max_bounces: int


def as_seed_sequence(seed):
    """An int or a SeedSequence as a SeedSequence."""
    return seed if isinstance(seed, np.random.SeedSequence) else np.random.SeedSequence(seed)


# The global pass: 1A emit, 1B scatter, 1C pack

def photon_chunks(count, *, seed, max_bounces=DEFAULT_MAX_BOUNCES):
    """The chunks of a pass of ``count`` photons, each with a seed spawned from ``seed``."""
    starts = range(0, max(int(count), 0), PHOTON_CHUNK)
    seeds = as_seed_sequence(seed).spawn(len(starts))
    return [PhotonChunk(int(count), start, min(start + PHOTON_CHUNK, int(count)), chunk_seed,
                        max_bounces) for start, chunk_seed in zip(starts, seeds)]


def photon_task(context, chunk):
    """Emit, scatter and pack one chunk's photons: (PackedPhotons, ScatterStats)."""
    rng = np.random.default_rng(chunk.seed)
    photons = emit_photons(context.scene, chunk.count, rng=rng,
                           part=slice(chunk.start, chunk.stop))
    records, stats = trace_photons(context.scene, context.tracer, photons, rng=rng,
                                   max_bounces=chunk.max_bounces)
    return pack_records(records), stats


def photon_pass(scene, count, *, seed, max_bounces=DEFAULT_MAX_BOUNCES, workers=1,
                progress=None, tracer=None):
    """Emit ``count`` photons from the scene's lights, scatter them and pack what is stored.

    Parameters
    ----------
    scene : Scene
    count : int, photons emitted in all
    seed : int or numpy.random.SeedSequence
    max_bounces : int, the bounce cap
    workers : int, chunks run at once
    progress : callable(n) or None, told of each finished chunk's photons
    tracer : support.trace.RayTracer or None, one already built for ``scene``

    Returns
    -------
    photons : store.PackedPhotons, every stored photon, chunk by chunk
    stats : scatter.ScatterStats, of the whole pass
    """
    chunks = photon_chunks(count, seed=seed, max_bounces=max_bounces)
    results = run_chunks(photon_task, PassContext(scene), chunks, workers, progress,
                         tracer, lambda chunk: chunk.stop - chunk.start)
    stats = ScatterStats.total([stats for _, stats in results], max_bounces)
    parts = [packed for packed, _ in results]
    del results                                  # the parts are joined and freed field by field
    return PackedPhotons.join(parts), stats


def run_chunks(task, context, chunks, workers, progress, tracer, photons_in):
    """run_tasks over ``chunks``, telling ``progress`` of each chunk's photons."""
    if tracer is not None:
        context = context.with_tracer(tracer)
    report = None if progress is None else (lambda chunk: progress(photons_in(chunk)))
    return run_tasks(task, context, chunks, workers=workers, progress=report)


# The caustic pass: photons aimed at the specular objects, their L S+ D records kept

def caustic_chunks(scene, targets, count, *, seed, max_bounces=DEFAULT_MAX_BOUNCES):
    """The chunks of a caustic pass of ``count`` aimed photons, each with its own seed."""
    counts = caustic_counts(scene, targets, count)                 # (lights, targets)
    work = [(light, target, start, int(n))
            for light, light_counts in enumerate(counts)
            for target, n in enumerate(light_counts)
            for start in range(0, int(n), PHOTON_CHUNK)]
    seeds = as_seed_sequence(seed).spawn(len(work))
    return [CausticChunk(light, tuple(int(c) for c in counts[light]), target,
                         min(PHOTON_CHUNK, n - start), chunk_seed, max_bounces)
            for (light, target, start, n), chunk_seed in zip(work, seeds)]


def caustic_task(context, chunk):
    """Aim, scatter and pack one chunk's caustic photons: (PackedPhotons, ScatterStats)."""
    rng = np.random.default_rng(chunk.seed)
    photons = aim_photons(context.scene.lights[chunk.light], context.targets,
                          np.array(chunk.counts), chunk.target, chunk.n, rng=rng,
                          offset=context.tracer.epsilon)
    records, stats = trace_photons(context.scene, context.tracer, photons, rng=rng,
                                   max_bounces=chunk.max_bounces)
    return pack_records(records, records.path == CAUSTIC), stats


def caustic_pass(scene, count, *, seed, max_bounces=DEFAULT_MAX_BOUNCES, workers=1,
                 progress=None, tracer=None):
    """Aim ``count`` photons at the specular objects and keep the L S+ D ones in a map.

    Parameters are those of :func:`photon_pass`.

    Returns
    -------
    caustic_map : store.PhotonMap or None (no specular shape, count 0, or nothing stored)
    stats : caustics.CausticStats
    """
    targets = specular_targets(scene)
    if not targets or count <= 0:
        return None, CausticStats(len(targets), 0, 0, 0, np.zeros(3))
    chunks = caustic_chunks(scene, targets, count, seed=seed, max_bounces=max_bounces)
    results = run_chunks(caustic_task, PassContext(scene, targets=targets), chunks, workers,
                         progress, tracer, lambda chunk: chunk.n)
    scattered = ScatterStats.total([stats for _, stats in results], max_bounces)
    parts = [packed for packed, _ in results]
    del results
    photons = PackedPhotons.join(parts)
    stats = CausticStats(len(targets), sum(chunk.n for chunk in chunks),
                         scattered.first_specular, len(photons),
                         photons.power.astype(np.float64).sum(axis=0))
    if len(photons) == 0:
        return None, stats
    caustic_map = PhotonMap.from_packed(photons)
    caustic_map.tree                # built here, once, not by every worker that reads it
    return caustic_map, stats


# The maps a render looks up: the global map, its texels, the caustic map

@dataclass(frozen=True)
class BuiltMaps:
    """What pass 1 built, and the maps the rendering pass looks up (``for_rendering``)."""

    global_map: object = None
    caustic_map: object = None
    irradiance: object = None
    photon_stats: object = None
    caustic_stats: object = None

    @property
    def for_rendering(self):
        global_map = None if self.irradiance is not None else self.global_map
        return PhotonMaps(global_map, self.caustic_map, self.irradiance)


def runs_while_workers_start(settings, plan, workers):
    """Whether pass 1 runs in this process while ``workers`` (not started yet) start."""
    photons = (settings.photons if plan.global_map else 0) + (
        settings.caustic_photons if plan.caustic_map else 0)
    return not workers.started and photons <= PHOTONS_WHILE_STARTING


def build_maps(context, settings, plan, timer, seeds, progress, workers):
    """Pass 1 of a render (``plan`` says what it builds): the global map, its irradiance
    for final gathering, and the caustic map.

    Returns
    -------
    BuiltMaps
    report : list of str, what was stored (for the plan)
    """
    scene, tracer = context.scene, context.tracer
    built, report = {}, []
    if plan.global_map:
        with timer("emit + scatter"), progress_bar(progress, settings.photons,
                                                   "photons") as bar:
            photons, stats = photon_pass(scene, settings.photons, seed=seeds[0],
                                                max_bounces=settings.max_bounces,
                                                workers=workers, progress=bar, tracer=tracer)
        looked_up = not plan.final_gathering      # texels need no kd-tree over the map
        with timer("store (kd-tree)" if looked_up else "store"):
            keep = np.isin(photons.path, plan.map_paths) & (
                photons.bounces >= plan.map_min_bounces)
            global_map = PhotonMap.from_packed(photons, None if keep.all() else keep)
            if looked_up:
                global_map.tree         # built here, once, not by every worker that reads it
            if plan.caustics_from_global_map:
                global_caustics = PhotonMap.from_packed(photons, photons.path == CAUSTIC)
                global_caustics.tree    # the same
            del photons
        built.update(global_map=global_map, photon_stats=stats)
        report.append(f"photons stored: {stats.stored:,} ({len(global_map):,} in the map "
                      f"used), bounce cap {stats.max_bounces} cut {stats.cut} photons "
                      f"carrying {stats.cut_power.sum():.3g} W")
        if stats.emitted and stats.escaped == stats.emitted and not (
                stats.diffuse or stats.specular or stats.refracted or stats.absorbed):
            report.append(f"photons: none of the {stats.emitted:,} emitted met a surface: "
                          "the lights face away from everything")
        if plan.caustics_from_global_map:
            built["caustic_map"] = global_caustics
            report.append(f"caustics: {len(global_caustics):,} L S+ D photons of the global "
                          "map, looked up at the first diffuse point")
        if plan.final_gathering:
            with timer("precompute irradiance"):
                texels = precompute_irradiance(scene, tracer, global_map, k=settings.k,
                                               workers=workers)
            built["irradiance"] = texels
            report.append(texel_report(texels))
    if plan.caustic_map:
        with timer("caustic map (aim + scatter + store)"), progress_bar(
                progress, settings.caustic_photons, "caustic photons") as bar:
            caustic_map, caustic_stats = caustic_pass(
                scene, settings.caustic_photons, seed=seeds[2],
                max_bounces=settings.max_bounces, workers=workers, progress=bar,
                tracer=tracer)
        built.update(caustic_map=caustic_map, caustic_stats=caustic_stats)
        report.append(f"caustic photons: {caustic_stats.aimed:,} aimed, "
                      f"{caustic_stats.hit:,} reflected or refracted at their first hit "
                      f"({100 * caustic_stats.hit / max(caustic_stats.aimed, 1):.1f}%), "
                      f"{caustic_stats.stored:,} stored (L S+ D)")
    return BuiltMaps(**built), report
