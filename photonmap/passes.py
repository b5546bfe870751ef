"""Pass 1, photon scattering: the lecture's steps 1A, 1B and 1C run over seeded chunks.

A pass of ``count`` photons is cut into chunks of ``PHOTON_CHUNK`` consecutive photons
(numbered light by light, as :func:`emit.emit_photons` numbers them). A chunk is the unit
of both seeding and work: it gets a generator of its own, spawned from the pass's one
``SeedSequence``, and a task runs on it exactly the chain a notebook runs,

    photons = emit.emit_photons(scene, count, rng=rng, part=chunk)            # 1A
    records, stats = scatter.trace_photons(scene, tracer, photons, rng=rng)   # 1B
    packed = store.pack_records(records)                                       # 1C

packing the chunk's records at once (float64 records take about twice the bytes), so a
pass never holds millions of float64 records. The chunks run through
:func:`support.parallel.run_tasks` (in this process, on local processes or on a cluster:
the steps never see which) and their results are joined in chunk order, so the same seed
gives the same photons, bit for bit, however many workers run them.

:func:`build_maps` runs a render's pass 1 as its plan says, stage by stage: the global
photons, the global map they make, its irradiance texels for final gathering, and the
caustic map. Each map's kd-tree is built here, once, where the rendering pass looks its
photons up; every worker of the rendering pass reads the whole map.

The caustic pass (2D) is the same loop with the caustic step's emission: photons aimed at
the specular objects (:func:`caustics.aim_photons`), traced by the same
``trace_photons``, and only their L S+ D records (path CAUSTIC) kept.
"""

from dataclasses import dataclass

import numpy as np

from .caustics import CausticStats, aim_photons, caustic_counts, specular_targets
from .emit import emit_photons
from .finalgather import precompute_irradiance, texel_report
from .scatter import CAUSTIC, DEFAULT_MAX_BOUNCES, ScatterStats, trace_photons
from .store import PhotonMap, pack_records
from .support.parallel import PassContext, run_tasks
from .support.progress import progress_bar

PHOTON_CHUNK = 1 << 16        # photons per chunk: the unit of seeding and of work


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
    if isinstance(seed, np.random.SeedSequence):
        return seed
    return np.random.SeedSequence(seed)


# The global pass: 1A emit, 1B scatter, 1C pack

def photon_chunks(count, *, seed, max_bounces=DEFAULT_MAX_BOUNCES):
    """The chunks of a pass of ``count`` photons, each with a seed spawned from ``seed``."""
    count = max(int(count), 0)
    starts = range(0, count, PHOTON_CHUNK)
    seeds = as_seed_sequence(seed).spawn(len(starts))
    return [PhotonChunk(count, start, min(start + PHOTON_CHUNK, count), chunk_seed,
                        max_bounces)
            for start, chunk_seed in zip(starts, seeds)]


def photon_task(context, chunk):
    """Emit, scatter and pack one chunk's photons: (store.PhotonMap, ScatterStats)."""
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
    workers : int or open workers (support.parallel.open_workers) to run the chunks on
    progress : callable(n) or None, told of each finished chunk's photons
    tracer : support.trace.RayTracer or None, one already built for ``scene``

    Returns
    -------
    photons : store.PhotonMap, every stored photon, chunk by chunk (no kd-tree yet)
    stats : scatter.ScatterStats, of the whole pass
    """
    chunks = photon_chunks(count, seed=seed, max_bounces=max_bounces)
    results = run_chunks(photon_task, PassContext(scene), chunks, workers, progress,
                         tracer, lambda chunk: chunk.stop - chunk.start)
    stats = ScatterStats.total([stats for _, stats in results], max_bounces)
    parts = [packed for packed, _ in results]
    del results                                  # the parts are joined and freed field by field
    return PhotonMap.join(parts), stats


def run_chunks(task, context, chunks, workers, progress, tracer, photons_in):
    """run_tasks over ``chunks``, telling ``progress`` of each chunk's photons."""
    if tracer is not None:
        context = context.with_tracer(tracer)
    if progress is None:
        return run_tasks(task, context, chunks, workers=workers)

    def report(chunk):
        progress(photons_in(chunk))
    return run_tasks(task, context, chunks, workers=workers, progress=report)


# The caustic pass: photons aimed at the specular objects, their L S+ D records kept

def caustic_chunks(scene, targets, count, *, seed, max_bounces=DEFAULT_MAX_BOUNCES):
    """The chunks of a caustic pass of ``count`` aimed photons, each with its own seed."""
    counts = caustic_counts(scene, targets, count)                 # (lights, targets)
    work = []                                                      # (light, target, start, n)
    for light, light_counts in enumerate(counts):
        for target, n in enumerate(light_counts):
            for start in range(0, int(n), PHOTON_CHUNK):
                work.append((light, target, start, int(n)))
    seeds = as_seed_sequence(seed).spawn(len(work))
    chunks = []
    for (light, target, start, n), chunk_seed in zip(work, seeds):
        light_counts = tuple(int(c) for c in counts[light])
        chunks.append(CausticChunk(light, light_counts, target, min(PHOTON_CHUNK, n - start),
                                   chunk_seed, max_bounces))
    return chunks


def caustic_task(context, chunk):
    """Aim, scatter and pack one chunk's caustic photons: (store.PhotonMap, ScatterStats)."""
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
    caustic_map : store.PhotonMap with its kd-tree, or None (no specular shape, count 0,
        or nothing stored)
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
    photons = PhotonMap.join(parts)
    stats = CausticStats(len(targets), sum(chunk.n for chunk in chunks),
                         scattered.first_specular, len(photons), photons.total_power)
    if len(photons) == 0:
        return None, stats
    return photons.build_tree(), stats


# A render's pass 1: the maps its plan asks for

@dataclass(frozen=True)
class PhotonMaps:
    """What pass 1 built; any part may be None.

    Attributes
    ----------
    global_map : store.PhotonMap, the global map the plan keeps
    caustic_map : store.PhotonMap, the L S+ D photons
    irradiance : finalgather.IrradianceTexels, for final gathering
    photon_stats : scatter.ScatterStats, of the global pass
    caustic_stats : caustics.CausticStats, of the caustic pass
    """

    global_map: object = None
    caustic_map: object = None
    irradiance: object = None
    photon_stats: object = None
    caustic_stats: object = None

    def for_eye_rays(self):
        """The maps the rendering pass reads (and its workers are sent): with final
        gathering the gather rays read the texels, and the global map stays here."""
        if self.irradiance is not None:
            return PhotonMaps(caustic_map=self.caustic_map, irradiance=self.irradiance)
        return PhotonMaps(global_map=self.global_map, caustic_map=self.caustic_map)


def build_maps(scene, tracer, settings, plan, *, seeds, timer, progress, workers):
    """Pass 1 of a render, as ``plan`` says: the global map, its irradiance for final
    gathering, and the caustic map.

    Parameters
    ----------
    scene : Scene
    tracer : support.trace.RayTracer over ``scene``
    settings : RenderSettings, resolved
    plan : plan.Plan
    seeds : three numpy.random.SeedSequence: the global photons', (the pixels'), the
        caustic photons'
    timer : support.progress.Timer, given each stage's seconds
    progress : bool, progress bars on the photon passes
    workers : open workers (support.parallel.open_workers)

    Returns
    -------
    PhotonMaps
    """
    global_map = None
    photon_stats = None
    caustic_map = None
    caustic_stats = None
    irradiance = None
    if plan.global_map:
        with timer("emit + scatter"), progress_bar(progress, settings.photons,
                                                   "photons") as bar:
            photons, photon_stats = photon_pass(scene, settings.photons, seed=seeds[0],
                                                max_bounces=settings.max_bounces,
                                                workers=workers, progress=bar,
                                                tracer=tracer)
        with timer("store (kd-tree)" if not plan.final_gathering else "store"):
            global_map = kept_photons(photons, plan)
            if not plan.final_gathering:            # texels need no kd-tree over the map
                global_map.build_tree()
            if plan.caustics_from_global_map:
                caustic_map = photons.select(photons.path == CAUSTIC).build_tree()
        del photons
        if plan.final_gathering:
            with timer("precompute irradiance"):
                irradiance = precompute_irradiance(scene, tracer, global_map, k=settings.k,
                                                   workers=workers)
    if plan.caustic_map:
        with timer("caustic map (aim + scatter + store)"), progress_bar(
                progress, settings.caustic_photons, "caustic photons") as bar:
            caustic_map, caustic_stats = caustic_pass(
                scene, settings.caustic_photons, seed=seeds[2],
                max_bounces=settings.max_bounces, workers=workers, progress=bar,
                tracer=tracer)
    return PhotonMaps(global_map, caustic_map, irradiance, photon_stats, caustic_stats)


def kept_photons(photons, plan):
    """The stored photons the global map keeps: its plan's path types and bounces."""
    keep = np.isin(photons.path, plan.map_paths) & (photons.bounces >= plan.map_min_bounces)
    if keep.all():
        return photons
    return photons.select(keep)


def stored_lines(maps, plan):
    """What pass 1 stored, in lines for the plan."""
    lines = []
    stats = maps.photon_stats
    if stats is not None:
        lines.append(f"photons stored: {stats.stored:,} ({len(maps.global_map):,} in the map "
                     f"used), bounce cap {stats.max_bounces} cut {stats.cut} photons "
                     f"carrying {stats.cut_power.sum():.3g} W")
        met_nothing = not (stats.diffuse or stats.specular or stats.refracted
                           or stats.absorbed)
        if stats.emitted and stats.escaped == stats.emitted and met_nothing:
            lines.append(f"photons: none of the {stats.emitted:,} emitted met a surface: "
                         "the lights face away from everything")
    if plan.caustics_from_global_map and maps.caustic_map is not None:
        lines.append(f"caustics: {len(maps.caustic_map):,} L S+ D photons of the global "
                     "map, looked up at the first diffuse point")
    if maps.irradiance is not None:
        lines.append(texel_report(maps.irradiance))
    caustic = maps.caustic_stats
    if caustic is not None:
        share = 100 * caustic.hit / max(caustic.aimed, 1)
        lines.append(f"caustic photons: {caustic.aimed:,} aimed, {caustic.hit:,} reflected "
                     f"or refracted at their first hit ({share:.1f}%), {caustic.stored:,} "
                     "stored (L S+ D)")
    return lines
