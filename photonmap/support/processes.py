"""Local processes: the chunks of a pass on N processes of this machine.

The workers that ``--workers N`` opens (:func:`parallel.open_workers`), through the
standard library's ``concurrent.futures.ProcessPoolExecutor``.

How they start, in one rule: the program (``python -m photonmap``) forks its workers
(on Linux) first thing, before anything runs Embree; every other caller's workers start
from a forkserver (spawn where there is none). Forked workers have photonmap imported
already and are ready at once; forking a process whose Embree threads run is unsafe,
which is why only the program, which knows it has run none, asks for it. A forkserver imports photonmap
once (``PRELOAD``) and starts each worker from there, which takes a second or so; a
script or notebook that renders several times can open its workers once
(:func:`parallel.open_workers`) and pass them to every render.

The scene and a pass's shared data go to the workers by file, in a temporary folder:
each worker reads the scene once (and builds its Embree scene from it on first use) and
the shared data once per pass; a chunk goes out and its result comes back per task,
through the pool's pipes.
"""

import functools
import itertools
import multiprocessing
import os
import pickle
import shutil
import sys
import tempfile
import threading
import weakref
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool

from .memory import keep_freed_memory
from .parallel import WorkerScene, Workers, WorkersError, in_chunk_order, run_chunk

# What the forkserver imports once, so that a new worker process starts in milliseconds
PRELOAD = ("photonmap.render", "photonmap.measure.reference",
           "photonmap.measure.progressive")


def run_chunk_from_files(task, scene_file, shared_file, chunk):
    """:func:`parallel.run_chunk`, the scene and shared data read from their files (once
    per worker process: they are kept in its memory)."""
    return run_chunk(task, scene_file.load(), shared_file.load(), chunk)


class SceneFile:
    """A pickled WorkerScene in a file; a worker process reads it once and keeps it."""

    def __init__(self, path):
        self.path = path

    def load(self):
        return read_scene_file(self.path)


class SharedFile:
    """A pass's pickled shared data in a file; a worker reads it once per pass."""

    def __init__(self, path):
        self.path = path

    def load(self):
        return read_shared_file(self.path)


# The memory of a worker process: the scenes it holds (with their Embree scenes) and the
# shared data of the pass it works on; each file is written once and never changes.
@functools.lru_cache(maxsize=2)
def read_scene_file(path):
    with open(path, "rb") as file:
        return pickle.load(file)


@functools.lru_cache(maxsize=1)
def read_shared_file(path):
    with open(path, "rb") as file:
        return pickle.load(file)


def start_method(fork=False):
    """The rule of the module docstring: "fork" if asked for and on Linux; else
    "forkserver" where the platform has it (Linux, macOS); else "spawn" (Windows)."""
    if fork and sys.platform.startswith("linux"):
        return "fork"
    if "forkserver" in multiprocessing.get_all_start_methods():
        return "forkserver"
    return "spawn"


class LocalProcesses(Workers):
    """``workers`` processes of this machine; the scene and shared data go by file.

    Parameters
    ----------
    workers : int, processes (each runs one chunk at a time)
    fork : bool, fork them from this process now (on Linux): only for a process that has
        run no Embree scene and started no thread, as the program has not when it opens
        its workers
    """

    def __init__(self, workers, *, fork=False):
        if multiprocessing.current_process().name != "MainProcess":
            # A worker opens no workers of its own. This one is most likely importing an
            # unguarded main script that renders at its top level: stop here, before any
            # process or semaphore exists, with the one line that says what to do
            raise stopped_worker()
        self.workers = int(workers)
        self.scenes = {}                  # id(scene) -> (scene, SceneFile)
        self.method = start_method(fork)
        method = multiprocessing.get_context(self.method)
        if method.get_start_method() == "forkserver":
            method.set_forkserver_preload(list(PRELOAD))
        self.executor = ProcessPoolExecutor(self.workers, mp_context=method,
                                            initializer=keep_freed_memory)
        self.folder = tempfile.mkdtemp(prefix="photonmap-workers-")
        self.remove_folder = weakref.finalize(self, shutil.rmtree, self.folder, True)
        self.numbers = itertools.count()
        self.started = False
        self.warm_up = None
        if method.get_start_method() == "fork":
            # Forked now, from this thread, before anything here runs Embree
            self.warm_up = Future()
            self.start_all()
            self.start()

    def write(self, kind, value):
        path = os.path.join(self.folder, f"{kind}-{next(self.numbers)}.pickle")
        with open(path, "wb") as file:
            pickle.dump(value, file, protocol=pickle.HIGHEST_PROTOCOL)
        return path

    def run(self, task, context, chunks, *, progress=None):
        """The chunks on the processes, in chunk order; see :func:`run_tasks`."""
        chunks = list(chunks)
        if id(context.scene) not in self.scenes:
            # Kept with the scene, so that id(scene) stays this scene's while it is open
            self.scenes[id(context.scene)] = (context.scene, SceneFile(
                self.write("scene", WorkerScene(context.scene))))
        scene_file = self.scenes[id(context.scene)][1]
        shared_file = SharedFile(self.write("shared", context.shared))
        try:
            futures = [self.executor.submit(run_chunk_from_files, task, scene_file,
                                            shared_file, chunk) for chunk in chunks]
            return in_chunk_order(futures, chunks, progress)
        except BrokenProcessPool as error:
            raise stopped_worker() from error
        finally:
            os.remove(shared_file.path)

    def start(self, wait=True):
        if self.warm_up is None:
            # Submitting a task spawns a process, and waits while the forkserver imports
            # photonmap (about a second): a thread does it, so this process can go on
            self.warm_up = Future()
            threading.Thread(target=self.start_all, daemon=True).start()
        if not wait or self.started:
            return
        try:
            self.warm_up.result()
        except BrokenProcessPool as error:
            raise stopped_worker() from error
        self.started = True

    def start_all(self):
        """One empty task per process, which starts them all; ``warm_up`` says when."""
        try:
            for future in [self.executor.submit(int) for _ in range(self.workers)]:
                future.result()
            self.warm_up.set_result(None)
        except BaseException as error:          # told to whoever waits for the workers
            self.warm_up.set_exception(error)

    def close(self):
        self.executor.shutdown(wait=True, cancel_futures=True)
        self.remove_folder()
        self.scenes.clear()

    def __repr__(self):
        return f"LocalProcesses({self.workers})"

    def __str__(self):
        return f"{self.workers} local processes ({self.method})"


def stopped_worker():
    """The one-line error for a worker process that stopped."""
    return WorkersError(
        "a worker process stopped: if a script renders on more than one worker, its work "
        "must be under `if __name__ == \"__main__\":` (each worker imports the script), "
        "or the machine ran out of memory")
