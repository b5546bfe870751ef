"""What keeping freed memory saves: ``render cornell`` with and without it, in pairs.

    python benchmarks/freed_memory.py               # 5 pairs, 2 workers
    python benchmarks/freed_memory.py --pairs 7 --markdown

The program asks glibc to keep freed memory for reuse (``support/memory.py``,
``keep_freed_memory``: ``mallopt``), in its own process and in its worker processes. This
script runs ``python -m photonmap render cornell --workers 2`` as a user does, and the same
command with that call replaced by one that does nothing, in turn, pair after pair, and
prints each run's wall and CPU seconds (the CPU of the command and its workers) and the
median of the pairs' ratios, without over with. Runs in turn share the machine's moments
of load alike, so the ratios compare where the seconds alone would not.
"""

import argparse
import os
import resource
import subprocess
import sys
import tempfile
import time

import numpy as np

# The program with keep_freed_memory a no-op, in its process and in the workers it forks
WITHOUT = ("import photonmap.__main__ as program, photonmap.support.processes as processes; "
           "program.keep_freed_memory = processes.keep_freed_memory = lambda: False; "
           "program.run()")


def timed(argv):
    """(wall seconds, CPU seconds of the command and its workers) of one run."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(argv, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=5)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--scene", default="cornell")
    parser.add_argument("--markdown", action="store_true",
                        help="print the table only, as Markdown (for docs/update.py)")
    arguments = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="photonmap-freed-") as folder:
        options = ["render", arguments.scene, "--workers", str(arguments.workers),
                   "--no-progress", "--out", os.path.join(folder, "image.png")]
        runs = {"with": [sys.executable, "-m", "photonmap"] + options,
                "without": [sys.executable, "-c", WITHOUT] + options}
        timed(runs["with"])                          # warm up: imports and files cached
        seconds = {"with": [], "without": []}
        for _ in range(arguments.pairs):
            for kind in ("with", "without"):
                seconds[kind].append(timed(runs[kind]))
    with_ = np.array(seconds["with"])               # (pairs, 2): wall, CPU
    without = np.array(seconds["without"])
    ratio = without / with_
    rows = [f"| pair | with: wall, CPU [s] | without: wall, CPU [s] | without / with: wall, CPU |",
            "| --- | --- | --- | --- |"]
    for number in range(arguments.pairs):
        rows.append(f"| {number + 1} | {with_[number, 0]:.2f}, {with_[number, 1]:.2f} | "
                    f"{without[number, 0]:.2f}, {without[number, 1]:.2f} | "
                    f"{ratio[number, 0]:.2f}, {ratio[number, 1]:.2f} |")
    rows.append(f"| median | {np.median(with_[:, 0]):.2f}, {np.median(with_[:, 1]):.2f} | "
                f"{np.median(without[:, 0]):.2f}, {np.median(without[:, 1]):.2f} | "
                f"**{np.median(ratio[:, 0]):.2f}, {np.median(ratio[:, 1]):.2f}** |")
    if not arguments.markdown:
        print(f"python -m photonmap {' '.join(options[:4])}, {arguments.pairs} pairs in turn; "
              f"load average {os.getloadavg()[0]:.2f}")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
