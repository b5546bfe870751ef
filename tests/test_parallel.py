"""Running chunked passes: in this process, on local processes and on Dask workers, each
chunk's result is the same, bit for bit, and comes back in chunk order.

What is checked (support/parallel.py):
- results in chunk order, whatever order the chunks finish in; ``progress`` once a chunk,
  as it finishes;
- the pass's shared data reaches each worker once per pass (one object per worker during
  a pass), and each worker builds one ray tracer for all the passes of one set of workers;
- a task's error reaches the caller as itself (a SceneError too);
- a real pass (the photon pass: emit + scatter per batch of seed chunks) gives the same
  photons, bit for bit, on 1 worker, 2 processes and a Dask cluster, and a render the
  same image; the default suite runs Dask on ``LocalCluster(processes=False)`` (threads,
  quick), the slow tests with processes;
- ``render --workers 1``, ``--workers 2`` and ``--workers 2 --cluster local`` write the
  same ``.npy`` (the last one slow), and so does ``reference``;
- a script that renders on processes without ``if __name__ == "__main__":`` is told so.

The task functions are at module level, as the worker processes import them by name.
"""

import os
import subprocess
import sys
import time
from dataclasses import replace

import numpy as np
import pytest

from photonmap import RenderSettings, finalgather, passes, render
from photonmap.__main__ import main
from photonmap.measure.progressive import ProgressiveSettings, render_progressive
from photonmap.scene import SceneError, load_scene
from photonmap.store import SAVED
from photonmap.support import parallel
from photonmap.support.cluster import DaskWorkers
from photonmap.support.parallel import (InThisProcess, PassContext, open_workers,
                                        worker_count)
from photonmap.support.processes import PRELOAD, LocalProcesses, start_method
from photonmap.support.trace import RayTracer

distributed = pytest.importorskip("distributed")     # the [cluster] extra (in [test])


# Toy tasks

def square_later(context, chunk):
    """chunk**2 + offset, the early chunks finishing last."""
    time.sleep(0.02 * (4 - chunk % 4))
    return chunk * chunk + context.offset


def last_chunk_slow(context, chunk):
    """Chunk 0 at once, chunk 1 after two seconds."""
    time.sleep(2.0 * chunk)
    return chunk


def who_runs(context, chunk):
    """The process, the shared object and the tracer this chunk ran with."""
    hits = context.tracer.intersect(np.zeros((1, 3)), np.array([[0.0, 0.0, -1.0]]))
    time.sleep(0.01)
    return os.getpid(), id(context.shared["table"]), id(context.tracer), bool(hits.hit[0])


def fail_on_three(context, chunk):
    if chunk == 3:
        raise ValueError(f"chunk {chunk} failed")
    return chunk


def refuse_the_scene(context, chunk):
    raise SceneError(context.scene.name, "lights", "a light of zero area")


@pytest.fixture(scope="module")
def cornell():
    return load_scene("cornell")


@pytest.fixture(scope="module")
def dask_threads():
    """Dask workers on two threads of this process (NOTES.md: quick enough to start)."""
    cluster = distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                       dashboard_address=":0")
    with DaskWorkers(distributed.Client(cluster), cluster) as workers:
        yield workers


@pytest.fixture(scope="module")
def processes():
    with LocalProcesses(2) as workers:
        yield workers


@pytest.fixture(params=["here", "processes", "dask"])
def workers(request, processes, dask_threads):
    return {"here": InThisProcess(), "processes": processes,
            "dask": dask_threads}[request.param]


def test_results_in_chunk_order_with_progress(cornell, workers):
    chunks = list(range(10))
    finished = []
    results = workers.run(square_later, PassContext(cornell, offset=7), chunks,
                          progress=finished.append)
    assert results == [c * c + 7 for c in chunks]
    assert sorted(finished) == chunks


@pytest.mark.parametrize("kind", ["processes", "dask"])
def test_progress_is_told_as_each_chunk_finishes(cornell, processes, dask_threads, kind):
    # Chunk 0 finishes two seconds before chunk 1: progress must hear of it then, not
    # when the pass ends (the command line's progress bar would stand still)
    workers = {"processes": processes, "dask": dask_threads}[kind]
    told = {}
    workers.run(last_chunk_slow, PassContext(cornell), [0, 1],
                progress=lambda chunk: told.setdefault(chunk, time.perf_counter()))
    end = time.perf_counter()
    assert sorted(told) == [0, 1]
    assert end - told[0] > 1.0, f"chunk 0 told {end - told[0]:.2f} s before the end"


def test_shared_data_once_per_worker_per_pass_and_one_tracer_per_worker(cornell,
                                                                        processes):
    # 1000 floats of shared data, 8 chunks on 2 processes, three passes
    context = PassContext(cornell, table=np.arange(1000.0))
    passes = [processes.run(who_runs, context, list(range(8))) for _ in range(3)]
    tracers = {}
    for results in passes:
        pids = {pid for pid, _, _, _ in results}
        for pid in pids:
            # within a pass, one shared object in each process: read once, then kept
            assert len({table for p, table, _, _ in results if p == pid}) == 1
            tracers.setdefault(pid, set()).update(
                tracer for p, _, tracer, _ in results if p == pid)
        assert all(hit for _, _, _, hit in results)        # the tracer works
    assert len(tracers) <= 2
    assert all(len(ids) == 1 for ids in tracers.values()), tracers


def test_a_task_error_reaches_the_caller(cornell, workers):
    with pytest.raises(ValueError, match="chunk 3 failed"):
        workers.run(fail_on_three, PassContext(cornell), list(range(6)))


def test_a_scene_error_in_a_worker_reaches_the_caller_whole(cornell, workers):
    with pytest.raises(SceneError, match="cornell: lights: a light of zero area"):
        workers.run(refuse_the_scene, PassContext(cornell), [0, 1])


def test_open_workers_gives_what_was_asked(cornell):
    with open_workers(1) as here:
        assert isinstance(here, InThisProcess) and parallel.worker_count(here) == 1
    with open_workers(2) as local:
        assert isinstance(local, LocalProcesses) and parallel.worker_count(local) == 2
        with open_workers(local) as same:            # open workers pass through, open
            assert same is local
        assert local.run(square_later, PassContext(cornell, offset=0), [3]) == [9]
    assert parallel.worker_count(3) == 3


def test_the_forkserver_preloads_modules_that_exist():
    import importlib

    for name in PRELOAD:
        importlib.import_module(name)


# A real pass: the photon pass (photonmap/passes.py), a chunk of photons a task

COUNT = passes.PHOTON_CHUNK + 4000          # two chunks, the second one short


def photon_pass(scene, count, seed, workers):
    return passes.photon_pass(scene, count, seed=seed, workers=workers)[0]


def same_records(a, b):
    return len(a) > 0 and all(np.array_equal(getattr(a, name), getattr(b, name))
                              for name in SAVED)


def test_photon_pass_bit_for_bit_on_every_kind_of_workers(cornell, processes,
                                                          dask_threads):
    here = photon_pass(cornell, COUNT, 3, 1)
    assert same_records(photon_pass(cornell, COUNT, 3, processes), here)
    assert same_records(photon_pass(cornell, COUNT, 3, dask_threads), here)


@pytest.mark.slow
def test_photon_pass_bit_for_bit_on_dask_processes(cornell):
    here = photon_pass(cornell, COUNT, 3, 1)
    with open_workers(2, cluster="local") as dask_processes:
        assert parallel.worker_count(dask_processes) == 2
        assert same_records(photon_pass(cornell, COUNT, 3, dask_processes), here)


def test_irradiance_precompute_bit_for_bit_on_every_kind_of_workers(cornell, processes,
                                                                     dask_threads,
                                                                     monkeypatch):
    # Final gathering's texels: the photons dropped onto their triangles chunk by chunk
    monkeypatch.setattr(finalgather, "DROP_CHUNK", 4096)          # several chunks
    photon_map = photon_pass(cornell, 10_000, 7, 1)
    tracer = RayTracer(cornell, workers=1)
    here = finalgather.precompute_irradiance(cornell, tracer, photon_map, k=50, workers=1)
    assert len(photon_map) > 3 * 4096 and here.photons.sum() > 0
    for workers in (processes, dask_threads):
        there = finalgather.precompute_irradiance(cornell, tracer, photon_map, k=50,
                                                  workers=workers)
        assert np.array_equal(there.irradiance, here.irradiance)
        assert np.array_equal(there.photons, here.photons)
        assert there.lost_photons == here.lost_photons


# Whole renders: the rendering pass by tiles, through the same workers

def small_render(scene, workers):
    settings = RenderSettings.for_scene(scene, photons=20_000, spp=4, gather_rays=8,
                                        width=48, height=40, seed=4)
    return render(scene, settings, workers=workers).image


def test_render_bit_for_bit_on_processes_and_dask(cornell, processes, dask_threads):
    # final gathering, 48x40 pixels (1920: one tile of 2048), seed 4
    here = small_render(cornell, 1)
    assert np.array_equal(small_render(cornell, processes), here)
    assert np.array_equal(small_render(cornell, dask_threads), here)
    assert here.mean() > 0


def test_a_render_on_workers_opened_once_gives_the_same_image(cornell):
    # Workers opened once (as a script that renders several times opens them) serve
    # several renders; each render is the image one worker gives, bit for bit.
    settings = RenderSettings.for_scene(cornell, photons=20_000, spp=4, gather_rays=8,
                                        width=48, height=40, seed=4)
    one = render(cornell, settings, workers=1)
    with LocalProcesses(2) as workers:
        first = render(cornell, settings, workers=workers)
        second = render(cornell, settings, workers=workers)
    assert "starting the workers" in first.timings
    assert np.array_equal(first.image, one.image)
    assert np.array_equal(second.image, one.image)


def test_progressive_passes_bit_for_bit_on_processes_and_dask(cornell, processes,
                                                               dask_threads):
    # Each pass's photon chunks and eye chunks on the workers, reduced in chunk order
    settings = ProgressiveSettings(passes=2, photons=3000, width=24, height=16, seed=3)
    here = render_progressive(cornell, replace(settings, workers=1))
    for workers in (processes, dask_threads):
        there = render_progressive(cornell, replace(settings, workers=workers))
        assert np.array_equal(there.image, here.image)
        assert there.settings.workers == worker_count(workers)
    assert here.image.mean() > 0


def render_command(tmp_path, *workers):
    out = tmp_path / f"cornell{'-'.join(workers)}.png"
    status = main(["render", "cornell", "--photons", "20000", "--spp", "2", "--size",
                   "80x64", "--seed", "5", "--out", str(out), "--no-progress", *workers])
    assert status == 0
    return np.load(out.with_suffix(".npy"))


def test_render_command_same_npy_on_1_and_2_workers(tmp_path, capsys):
    # 80x64 = 5120 pixels: three tiles, shared by the two processes
    one = render_command(tmp_path, "--workers", "1")
    assert "1 worker (this process)" in capsys.readouterr().out
    two = render_command(tmp_path, "--workers", "2")
    assert "2 local processes" in capsys.readouterr().out
    assert np.array_equal(one, two) and one.mean() > 0


def test_the_start_method_follows_its_one_rule():
    # fork only when asked for, and only on Linux; else a forkserver where there is one
    assert start_method(fork=True) == ("fork" if sys.platform.startswith("linux") else
                                       start_method(fork=False))
    assert start_method(fork=False) in ("forkserver", "spawn")
    assert start_method() == start_method(fork=False)


def test_main_called_from_python_starts_its_workers_from_a_forkserver(tmp_path, capsys):
    # This process has run Embree: main() called from Python must not fork it
    render_command(tmp_path, "--workers", "2")
    assert f"2 local processes ({start_method(fork=False)})" in capsys.readouterr().out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork is used on Linux only")
def test_the_program_forks_its_workers_and_they_render_what_one_worker_does(tmp_path):
    # What python -m photonmap does: its workers are forked at once, before any ray
    # tracer is built, and render what one worker does, bit for bit
    out = tmp_path / "forked.png"
    command = subprocess.run([sys.executable, "-m", "photonmap", "render", "cornell",
                              "--photons", "20000", "--spp", "2", "--size", "80x64",
                              "--seed", "5", "--out", str(out), "--no-progress",
                              "--workers", "2"],
                             capture_output=True, text=True, timeout=300)
    assert command.returncode == 0, command.stderr
    assert "2 local processes (fork)" in command.stdout
    assert np.array_equal(np.load(out.with_suffix(".npy")),
                          render_command(tmp_path, "--workers", "1"))


def reference_command(tmp_path, *workers):
    out = tmp_path / f"reference{'-'.join(workers)}.png"
    assert main(["reference", "cornell", "--spp", "3", "--size", "24x16", "--seed", "6",
                 "--out", str(out), "--no-progress", *workers]) == 0
    return np.load(out.with_suffix(".npy"))


def test_reference_command_same_npy_on_1_and_2_workers(tmp_path):
    # 3 sample passes (one is alone in its group of 2), 24x16 pixels, seed 6
    one = reference_command(tmp_path, "--workers", "1")
    assert np.array_equal(reference_command(tmp_path, "--workers", "2"), one)
    assert one.mean() > 0


@pytest.mark.slow
def test_render_and_reference_commands_same_npy_on_a_local_dask_cluster(tmp_path, capsys):
    one = render_command(tmp_path, "--workers", "1")
    dask = render_command(tmp_path, "--workers", "2", "--cluster", "local")
    assert "2 Dask workers at tcp://" in capsys.readouterr().out
    assert np.array_equal(one, dask)
    assert np.array_equal(reference_command(tmp_path, "--workers", "2", "--cluster", "local"),
                          reference_command(tmp_path, "--workers", "1"))
    progressive = ["--progressive", "--passes", "2", "--pass-photons", "3000"]
    assert np.array_equal(render_command(tmp_path, *progressive, "--workers", "1"),
                          render_command(tmp_path, *progressive, "--workers", "2",
                                         "--cluster", "local"))


def test_an_unguarded_script_is_told_what_to_do(tmp_path):
    # Each worker process imports the main script: one that renders at its top level
    # starts the render again in every worker, which multiprocessing stops
    script = tmp_path / "unguarded.py"
    script.write_text("from photonmap import RenderSettings, load_scene, render\n"
                      "scene = load_scene('cornell')\n"
                      "render(scene, RenderSettings.for_scene(scene, photons=2000, spp=1, "
                      "width=8, height=8, workers=2))\n")
    completed = subprocess.run([sys.executable, str(script)], capture_output=True,
                               text=True, timeout=120, cwd=tmp_path)
    assert completed.returncode != 0
    assert 'if __name__ == "__main__":' in completed.stderr.strip().splitlines()[-1]
