"""Benchmark of the parallel machinery: start-up, per-chunk overhead, shipping, speed-up.

Prints, with the machine and its load:

1. start-up: local processes forked from this one (as the command line's are), a first
   set from the forkserver (which starts and imports photonmap), a later one, spawned
   processes for comparison, a Dask LocalCluster;
2. the per-chunk overhead of a task that does nothing (serialization, scheduling, the
   round trip), for local processes and for Dask, and the cost of a result's bytes;
3. the shipping of a pass's shared data (128 MB, a map of 2M photons) to the workers;
4. the speed-up of 2 processes over 1 on the photon pass (1M photons) and on a full
   ``render cornell`` (the command line, as a user runs it), interleaved 1, 2, 1, 2, ...,
   with the check that the images are the same, bit for bit, with ``--cluster local``
   too; after each pair, two ``--workers 1`` at once: the most 2 workers could give;
5. from those figures, an estimate of the speed-up at 8, 64 and 512 workers, for a
   render of cornell at its defaults and for a 16,384-spp reference by the path tracer.

    python benchmarks/parallel.py                  # all of it (about 5 minutes on 2 cores)
    python benchmarks/parallel.py --skip-render    # without the full renders

The machine is shared: the load (1-minute average) is printed before each part, with a
warning where processes of other sessions used more than half a core in the half second
before (the load counts this benchmark's own processes too). Linux shares the CPU between
sessions (``/proc/sys/kernel/sched_autogroup_enabled``: each session is one group), so
while other sessions keep the cores busy, 2 processes of this session get no more CPU
than 1 did: measured here under load 4.5, 8 photon chunks took 1.23 s of CPU in 3.1 s on
1 worker and 1.26 s of CPU in 3.6-3.8 s on 2 processes. Run it when no warning shows.
"""

import argparse
import os
import pickle
import platform
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import numpy as np
import scipy

from photonmap import load_scene
from photonmap.support.memory import keep_freed_memory
from photonmap.support.parallel import InThisProcess, PassContext, WorkerScene
from photonmap.support.processes import LocalProcesses, start_method
from photonmap.support.trace import RayTracer


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as file:
            cpu = next(line.split(":", 1)[1].strip() for line in file
                       if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (f"{platform.node()}: {cpu}, {os.cpu_count()} cores, Python "
            f"{platform.python_version()}, numpy {np.__version__}, scipy {scipy.__version__}")


def load():
    """The load average, and a warning where other sessions are using the CPU. The load
    average counts this benchmark's own processes too, so the warning goes by what the
    processes outside this session used over half a second instead."""
    others = cores_used_by_other_sessions()
    warning = (f"; busy: other sessions used {others:.1f} cores"
               if others is not None and others > 0.5 else "")
    return f"load {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores{warning}"


def cores_used_by_other_sessions(seconds=0.5):
    """Cores' worth of CPU that processes outside this session used over ``seconds``,
    from /proc (None where there is no /proc)."""
    session = os.getsid(0)

    def ticks():
        total = 0
        for name in filter(str.isdigit, os.listdir("/proc")):
            try:
                with open(f"/proc/{name}/stat") as file:
                    fields = file.read().rsplit(")", 1)[1].split()   # after the name
            except OSError:                      # gone meanwhile
                continue
            if int(fields[3]) != session:        # session, then utime and stime below
                total += int(fields[11]) + int(fields[12])
        return total

    if not os.path.isdir("/proc"):
        return None
    start = ticks()
    time.sleep(seconds)
    return (ticks() - start) / os.sysconf("SC_CLK_TCK") / seconds


# Tasks (module level: the workers import them by name)

def nothing(context, chunk):
    return chunk


def result_of(context, size):
    return np.zeros(size // 8)


def touch_shared(context, chunk):
    return len(context.photon_map)


def import_photonmap(_):
    import photonmap.render  # noqa: F401  (what a worker needs before its first chunk)
    return os.getpid()


# 1. Start-up

def first_chunk_seconds(open_workers, scene):
    """Seconds from nothing to a chunk's result on every worker (closed after)."""
    start = time.perf_counter()
    with open_workers() as workers:
        workers.run(nothing, PassContext(scene), list(range(workers.workers)))
        return time.perf_counter() - start


def start_up(scene):
    print(f"\n1. start-up, 2 workers ({load()})")
    seconds = first_chunk_seconds(lambda: LocalProcesses(2, fork=True), scene)
    print(f"  local processes, {start_method(fork=True)} (as the program starts them): "
          f"{seconds:6.2f} s")
    RayTracer(scene)             # from now on this process has run Embree: no more fork
    seconds = first_chunk_seconds(lambda: LocalProcesses(2), scene)
    print(f"  local processes, first {start_method()} (it starts):  {seconds:6.2f} s")
    seconds = first_chunk_seconds(lambda: LocalProcesses(2), scene)
    print(f"  local processes, later:                      {seconds:6.2f} s")
    start = time.perf_counter()
    with ProcessPoolExecutor(2, mp_context=get_context("spawn")) as pool:
        list(pool.map(import_photonmap, range(2)))
    print(f"  spawned processes (photonmap imported):      "
          f"{time.perf_counter() - start:6.2f} s")
    from photonmap.support.cluster import DaskWorkers

    seconds = first_chunk_seconds(lambda: DaskWorkers.connect("local", 2), scene)
    print(f"  Dask LocalCluster, 2 processes:              {seconds:6.2f} s")


# 2. Per-chunk overhead

def per_chunk(workers, scene, chunks=400, rounds=5, megabytes=8):
    """Seconds per chunk of a task that does nothing, and per MB of result: medians of
    ``rounds``, after one that warms the memory results land in (it cost up to 3x more)."""
    context = PassContext(scene)
    empty, per_megabyte = [], []
    for _ in range(rounds + 1):
        start = time.perf_counter()
        workers.run(nothing, context, list(range(chunks)))
        empty.append((time.perf_counter() - start) / chunks)
        start = time.perf_counter()
        workers.run(result_of, context, [megabytes << 20] * 16)
        per_megabyte.append((time.perf_counter() - start) / (16 * megabytes))
    return np.median(empty[1:]), np.median(per_megabyte[1:])


def overheads(scene):
    from photonmap.support.cluster import DaskWorkers

    print(f"\n2. per-chunk overhead, 2 workers, medians of 5 rounds ({load()})")
    figures = {}
    for name, make in (("local", lambda: LocalProcesses(2)),
                       ("dask", lambda: DaskWorkers.connect("local", 2))):
        with make() as workers:
            empty, per_megabyte = per_chunk(workers, scene)
        figures[name] = empty, per_megabyte
        print(f"  {name:<6} an empty chunk {1e3 * empty:6.2f} ms (wall, at the parent); "
              f"results {1e3 * per_megabyte:5.2f} ms per MB")
    return figures


# 3. Shipping shared data

def shipping(scene, megabytes=128):
    """Seconds per MB of a pass's shared data (as big as a map of 2M photons) to reach
    2 workers."""
    from photonmap.support.cluster import DaskWorkers

    print(f"\n3. shipping shared data to the workers ({load()})")
    photon_map = np.random.default_rng(1).random((megabytes << 17, 1))       # float64
    size = photon_map.nbytes
    per_megabyte = {}
    for name, make in (("local", lambda: LocalProcesses(2)),
                       ("dask", lambda: DaskWorkers.connect("local", 2))):
        with make() as workers:
            workers.run(nothing, PassContext(scene), [0, 1])                  # warm
            start = time.perf_counter()
            workers.run(nothing, PassContext(scene), [0, 1])
            empty = time.perf_counter() - start
            start = time.perf_counter()
            workers.run(touch_shared, PassContext(scene, photon_map=photon_map), [0, 1])
            seconds = time.perf_counter() - start - empty
        per_megabyte[name] = seconds / (size / 2**20)
        print(f"  {name:<6} {size / 2**20:.0f} MB of shared data to 2 workers: "
              f"{seconds:.2f} s ({1e3 * per_megabyte[name]:.1f} ms per MB)")
    return per_megabyte


# 4. Speed-up: the photon pass, then a full render from the command line, interleaved

def photon_speed_up(scene, photons, repeats):
    """Wall seconds of passes.photon_pass on 1 worker and on 2 processes already open."""
    from photonmap.passes import PHOTON_CHUNK, photon_pass

    print(f"\n4a. the photon pass, {photons:,} photons ({-(-photons // PHOTON_CHUNK)} chunks "
          f"of {PHOTON_CHUNK:,}), 1 worker and 2 processes interleaved ({load()})")
    walls = {1: [], 2: []}
    with InThisProcess() as here, LocalProcesses(2) as processes:
        photon_pass(scene, PHOTON_CHUNK, seed=0, workers=processes)          # warm
        for repeat in range(repeats):
            for count, workers in ((1, here), (2, processes)):
                start = time.perf_counter()
                photon_pass(scene, photons, seed=repeat, workers=workers)
                walls[count].append(time.perf_counter() - start)
            print(f"  1 worker {walls[1][-1]:6.2f} s, 2 processes {walls[2][-1]:6.2f} s "
                  f"({load()})")
    ratios = [one / two for one, two in zip(walls[1], walls[2])]
    print(f"  speed-up per pair {np.round(ratios, 2).tolist()}, median "
          f"{np.median(ratios):.2f}x")


def render_commands(*runs):
    """Wall and CPU seconds (with their workers') of ``render cornell`` with each of
    ``runs`` ((workers, out, extra)), all started at once, until the last one ends."""
    before, start = os.times(), time.perf_counter()
    children = [subprocess.Popen(
        [sys.executable, "-m", "photonmap", "render", "cornell", "--no-progress",
         "--workers", str(workers), "--out", str(out), *extra],
        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE) for workers, out, extra in runs]
    for child in children:
        _, errors = child.communicate()
        if child.returncode:
            raise SystemExit(f"render cornell failed:\n{errors.decode()}")
    wall, after = time.perf_counter() - start, os.times()
    return wall, sum(after[2:4]) - sum(before[2:4])       # the children's user + system


def render_speed_up(repeats):
    print(f"\n4b. render cornell (the scene's defaults), --workers 1 and 2 interleaved, "
          f"{repeats} times each, with two --workers 1 at once after each pair ({load()})")
    folder = Path(tempfile.mkdtemp(prefix="photonmap-bench-"))
    walls = {1: [], 2: [], "1+1": []}
    for repeat in range(repeats):
        for workers in (1, 2):
            wall, cpu = render_commands((workers, folder / f"w{workers}.png", ()))
            walls[workers].append(wall)
            print(f"  --workers {workers}: {wall:6.2f} s wall, {cpu:6.2f} s CPU ({load()})")
        wall, cpu = render_commands((1, folder / "a.png", ()), (1, folder / "b.png", ()))
        walls["1+1"].append(wall)
        print(f"  two --workers 1 at once: {wall:6.2f} s wall, {cpu:6.2f} s CPU "
              f"(2 cores gave {2 * walls[1][-1] / wall:.2f}x)")
    ratios = [one / two for one, two in zip(walls[1], walls[2])]
    ceilings = [2 * one / both for one, both in zip(walls[1], walls["1+1"])]
    print(f"  median: 1 worker {np.median(walls[1]):.2f} s, 2 workers "
          f"{np.median(walls[2]):.2f} s; speed-up per pair {np.round(ratios, 2).tolist()}, "
          f"median {np.median(ratios):.2f}x; two renders at once gave "
          f"{np.median(ceilings):.2f}x (the most 2 workers could give)")
    render_commands((2, folder / "dask.png", ("--cluster", "local")))
    images = [np.load(folder / f"{name}.npy") for name in ("w1", "w2", "dask")]
    same = all(np.array_equal(images[0], image) for image in images[1:])
    print(f"  --workers 1, --workers 2 and --workers 2 --cluster local: the same .npy, bit "
          f"for bit: {same}")
    return np.median(walls[1]), np.median(walls[2])


# 5. The estimate at 8, 64 and 512 workers

class Recording(InThisProcess):
    """Workers that run here, one chunk after another, and keep each pass's figures:
    the task, the seconds of each chunk, the bytes of its shared data and results."""

    def __init__(self):
        super().__init__()
        self.passes = []

    def run(self, task, context, chunks, *, progress=None):
        chunks = list(chunks)
        times = [time.perf_counter()]
        results = super().run(task, context, chunks,
                              progress=lambda chunk: times.append(time.perf_counter()))
        self.passes.append(dict(
            task=task.__name__, seconds=np.diff(times),
            shared=len(pickle.dumps(context.shared, protocol=5)),
            results=sum(len(pickle.dumps(r, protocol=5)) for r in results)))
        return results


def makespan(seconds, workers):
    """The wall time of chunks taking ``seconds``, given in order to the first free of
    ``workers`` (as an executor hands them out)."""
    free = np.zeros(workers)
    for duration in seconds:
        free[np.argmin(free)] += duration
    return free.max()


WORKERS = (2, 8, 64, 512)


def modelled_seconds(passes, serial, workers, kind, figures, ship_seconds_per_mb):
    """The wall time of ``passes`` (chunk seconds, shared and result bytes) and ``serial``
    seconds on ``workers``: the serial part, each pass's makespan, and what is serial at
    the parent or the client: dispatching each chunk, receiving its result, shipping the
    shared data (Dask copies it along a tree, branching 2, so the holders triple a round;
    local processes each read it from a file at once)."""
    empty, per_megabyte = figures[kind]
    copies = 1 if kind == "local" else 1 + int(np.ceil(np.log(workers) / np.log(3)))
    total = serial
    for p in passes:
        total += (makespan(p["seconds"], workers) + len(p["seconds"]) * empty
                  + p["results"] / 2**20 * per_megabyte
                  + copies * p["shared"] / 2**20 * ship_seconds_per_mb[kind])
    return total


def print_speed_ups(passes, serial, wall, figures, ship_seconds_per_mb):
    print(f"  {'workers':>8}" + "".join(f"{n:>9}" for n in WORKERS))
    for kind in figures:
        row = [wall / modelled_seconds(passes, serial, n, kind, figures, ship_seconds_per_mb)
               for n in WORKERS]
        print(f"  {kind:>8}" + "".join(f"{x:8.1f}x" for x in row))


def recorded(run):
    """``run(workers)`` on Recording workers: its passes, serial seconds and wall."""
    recording = Recording()
    start = time.perf_counter()
    run(recording)
    wall = time.perf_counter() - start
    for p in recording.passes:
        print(f"  {p['task']:<24} {len(p['seconds']):5d} chunks, {p['seconds'].sum():6.2f} s "
              f"(longest chunk {p['seconds'].max():.2f} s), shared "
              f"{p['shared'] / 2**20:6.1f} MB, results {p['results'] / 2**20:6.1f} MB")
    serial = wall - sum(p["seconds"].sum() for p in recording.passes)
    print(f"  outside the tasks (serial: Embree build, kd-trees, joining chunks, planning): "
          f"{serial:.2f} s of {wall:.2f} s")
    return recording.passes, serial, wall


def estimate(figures, ship_seconds_per_mb, reference_spp):
    from photonmap import RenderSettings, render
    from photonmap.measure.reference import path_trace

    scene = load_scene("cornell")
    scene_bytes = len(pickle.dumps(WorkerScene(scene), protocol=5))
    print(f"\n5. estimates (an idle machine or cluster, a core per worker), from runs on 1 "
          f"worker timed chunk by chunk; the scene is {scene_bytes / 2**10:.0f} KB "
          f"pickled, sent once per worker ({load()})")
    print("  render cornell at its defaults:")
    passes, serial, wall = recorded(lambda workers: render(
        scene, RenderSettings.for_scene(scene, workers=1), workers=workers))
    print_speed_ups(passes, serial, wall, figures, ship_seconds_per_mb)

    print(f"  the reference path tracer on cornell at {reference_spp:,} samples per pixel "
          f"(8 traced, the rest extrapolated):")
    passes, serial, wall = recorded(lambda workers: path_trace(scene, 8, seed=1,
                                                               workers=workers))
    if not passes:
        print("  (path_trace does not run through the workers it is given)")
        return
    scale = reference_spp / sum(len(p["seconds"]) for p in passes)
    passes = [dict(p, seconds=np.tile(p["seconds"], int(scale)), results=p["results"] * scale)
              for p in passes]
    wall = serial + sum(p["seconds"].sum() for p in passes)
    print_speed_ups(passes, serial, wall, figures, ship_seconds_per_mb)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--skip-render", action="store_true")
    parser.add_argument("--repeats", type=int, default=3,
                        help="pairs of runs for each speed-up (default: 3)")
    parser.add_argument("--photons", type=int, default=1_000_000,
                        help="photons of the photon pass's speed-up (default: 1000000)")
    parser.add_argument("--reference-spp", type=int, default=16384,
                        help="samples per pixel of the path tracer's estimate "
                             "(default: 16384)")
    arguments = parser.parse_args()
    keep_freed_memory()          # as the command line does (photonmap/support/memory.py)
    scene = load_scene("cornell")
    print(f"machine: {machine()}")
    start_up(scene)
    figures = overheads(scene)
    ship = shipping(scene)
    photon_speed_up(scene, arguments.photons, arguments.repeats)
    if not arguments.skip_render:
        render_speed_up(arguments.repeats)
    estimate(figures, ship, arguments.reference_spp)


if __name__ == "__main__":
    main()
