"""Running a chunked pass: a task mapped over chunks, here, on local processes or on Dask.

Every heavy pass of photonmap (the photon passes, the irradiance precompute, the eye rays
by pixel tiles, the path tracer's sample passes, progressive photon mapping's passes) is
cut into *chunks*: small plain-data descriptions of a piece of work (how many photons from
which light, which pixels, which seed). A chunk is the unit of seeding: what it computes
depends on nothing but the chunk and the pass's shared context, so the same seed gives
the same answer, bit for bit, however many workers run the chunks and wherever they run.

A *task* is a module-level function ``task(context, chunk) -> result``. The *context*
(:class:`PassContext`) holds what every chunk of the pass reads: the scene, its ray
tracer (built once per worker, never sent anywhere) and any shared arrays (a photon map,
an irradiance cache). :func:`run_tasks` returns ``[task(context, chunk) for chunk in
chunks]``, in chunk order; the pass reduces them in that order.

A step module never sees this: it provides the function a task calls.

Where the chunks run is the ``workers`` a pass is given: a number, or workers already
open (one set of workers serves every pass of a render):

- ``1``, :class:`InThisProcess`: one chunk after another, in this process;
- ``N``, :class:`processes.LocalProcesses`: N processes of this machine
  (``concurrent.futures.ProcessPoolExecutor``), forked by the program before it runs
  Embree, or started from a forkserver that has imported photonmap
  (``support/processes.py``);
- :class:`cluster.DaskWorkers`: the workers of a ``dask.distributed`` cluster
  (``pip install photonmap[cluster]``), through the same ``concurrent.futures``
  interface.

What travels. The scene goes to each worker once (its arrays, pickled; the worker builds
its own Embree scene from them on first use: :class:`WorkerScene`); the pass's shared
data goes to each worker once per pass; a chunk goes out and its result comes back per
task. Local processes read the scene and the shared data from files in a temporary
folder (each worker once, then from memory); Dask broadcasts them
(``Client.scatter(..., broadcast=True)``).

Every task runs on one core: the ray tracer it gets is single-threaded, and a task that
queries a kd-tree passes ``workers=1``; the parallelism is the workers.
"""

import numbers
import threading
from concurrent.futures import FIRST_COMPLETED, wait
from contextlib import contextmanager


class WorkersError(RuntimeError):
    """Workers that cannot be opened (no Dask, no scheduler there); one line says why."""


class WorkerScene:
    """The scene as a worker holds it: its arrays and, built on first use, its ray tracer.

    Pickling sends the scene alone; the tracer (an Embree scene in this process's
    memory) is built again, once, wherever it is unpickled.

    Parameters
    ----------
    scene : scene.Scene
    tracer : support.trace.RayTracer or None, one already built over ``scene`` here
    """

    def __init__(self, scene, tracer=None):
        self.scene = scene
        self._tracer = tracer
        self._lock = threading.Lock()

    @property
    def tracer(self):
        """The single-threaded RayTracer over the scene, built once in this worker."""
        with self._lock:                   # threads of one worker build it once
            if self._tracer is None:
                from .trace import RayTracer

                self._tracer = RayTracer(self.scene, workers=1)
        return self._tracer

    def __getstate__(self):
        return {"scene": self.scene}

    def __setstate__(self, state):
        self.__init__(state["scene"])


class PassContext:
    """What every task of a pass reads.

    Parameters
    ----------
    scene : scene.Scene
    **shared : arrays or objects every chunk reads (a photon map, a cache, settings),
        read as attributes: ``context.photon_map``

    Attributes
    ----------
    scene : scene.Scene
    shared : dict
    tracer : support.trace.RayTracer over ``scene``, built on first use in each worker
        (single-threaded: the workers are the parallelism) and never pickled
    """

    def __init__(self, scene, **shared):
        self.scene = scene
        self.shared = shared
        self.worker_scene = WorkerScene(scene)

    @property
    def tracer(self):
        return self.worker_scene.tracer

    def with_tracer(self, tracer):
        """This context using an already built ``tracer`` (in this process only)."""
        self.worker_scene = WorkerScene(self.scene, tracer)
        return self

    def on(self, worker_scene):
        """This context reading the scene and tracer a worker already holds."""
        self.worker_scene = worker_scene
        return self

    def __getstate__(self):
        return {"scene": self.scene, "shared": self.shared}

    def __setstate__(self, state):
        self.__init__(state["scene"], **state["shared"])

    def __getattr__(self, name):
        shared = self.__dict__.get("shared", {})
        if name in shared:
            return shared[name]
        raise AttributeError(name)


# A chunk, in whichever worker runs it

def run_chunk(task, worker_scene, shared, chunk):
    """``task(context, chunk)`` with the pass's context put together in this worker from
    the WorkerScene it holds and the pass's shared data."""
    context = PassContext(worker_scene.scene, **shared).on(worker_scene)
    return task(context, chunk)


def in_chunk_order(futures, chunks, progress):
    """The futures' results, in chunk order; ``progress(chunk)`` as each one finishes.

    The first chunk that fails cancels those not started yet and raises its error.
    """
    chunk_of = dict(zip(futures, chunks))
    waiting = set(futures)
    while waiting:
        # woken by each chunk as it finishes (FIRST_EXCEPTION would wait for all of them
        # unless one fails, and the progress bar would stand still until the end)
        done, waiting = wait(waiting, return_when=FIRST_COMPLETED)
        for future in done:
            if future.exception() is not None:
                for other in waiting:
                    other.cancel()
                raise future.exception()
            if progress is not None:
                progress(chunk_of[future])
    return [future.result() for future in futures]


# Where the chunks run

class Workers:
    """What every kind of workers offers: ``workers`` (how many chunks run at once),
    ``run(task, context, chunks, progress=)`` (:func:`run_tasks`) and ``close()``; used
    as a context manager, they close on leaving."""

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    started = True       # running already; local processes are not until start() waits

    def start(self, wait=True):
        """Have every worker running, so that what a pass takes is the pass's own time
        (local processes start when first asked for; the others are running already).
        ``wait=False`` sets them starting and returns at once."""


class InThisProcess(Workers):
    """One chunk after another, in this process (``workers=1``)."""

    workers = 1

    def __init__(self):
        self.scenes = {}                  # id(scene) -> WorkerScene, one tracer per scene

    def run(self, task, context, chunks, *, progress=None):
        """``[task(context, chunk) for chunk in chunks]``; see :func:`run_tasks`."""
        worker_scene = self.scenes.setdefault(id(context.scene), context.worker_scene)
        results = []
        for chunk in chunks:
            results.append(run_chunk(task, worker_scene, context.shared, chunk))
            if progress is not None:
                progress(chunk)
        return results

    def close(self):
        self.scenes.clear()

    def __repr__(self):
        return "InThisProcess()"

    def __str__(self):
        return "1 worker (this process)"


@contextmanager
def open_workers(workers=1, *, cluster=None, fork=False):
    """Workers to run passes on, closed on leaving; workers already open pass through.

    Parameters
    ----------
    workers : int, or InThisProcess, LocalProcesses or DaskWorkers already open (returned
        as they are, and left open)
    cluster : str or None, a Dask scheduler's address, or ``"local"`` for a LocalCluster
        of ``workers`` processes; None: this machine (1: this process, N: N processes)
    fork : bool, local processes are forked from this one (see support/processes.py: the
        program's choice, made before anything runs Embree)

    Yields
    ------
    InThisProcess, LocalProcesses or DaskWorkers
    """
    if not isinstance(workers, numbers.Integral):
        yield workers
        return
    if cluster is not None:
        from .cluster import DaskWorkers

        opened = DaskWorkers.connect(cluster, workers)
    elif workers <= 1:
        opened = InThisProcess()
    else:
        from .processes import LocalProcesses

        opened = LocalProcesses(workers, fork=fork)
    with opened:
        yield opened


def worker_count(workers):
    """How many chunks ``workers`` (a number or open workers) run at once."""
    return int(workers) if isinstance(workers, numbers.Integral) else workers.workers


def run_tasks(task, context, chunks, *, workers=1, progress=None):
    """``[task(context, chunk) for chunk in chunks]``, run on ``workers``, in chunk order.

    Parameters
    ----------
    task : module-level function (context, chunk) -> result
    context : PassContext
    chunks : list of plain data
    workers : int, or open workers (:func:`open_workers`): 1 runs the chunks here, N > 1
        on N local processes started for this call only
    progress : callable(chunk) or None, called here as each chunk finishes

    Returns
    -------
    list, the results in the order of ``chunks``
    """
    with open_workers(workers) as opened:
        return opened.run(task, context, chunks, progress=progress)
