"""Memory: freed memory kept for reuse, and the bytes a kd-tree's nodes take.

Keeping freed memory. Every NumPy temporary is a ``malloc``. The passes make many of the
same few sizes at every bounce (arrays of tens of thousands of rows, a megabyte or two
each), and glibc, by default, gives memory freed at the top of its heap back to the
system as soon as 128 KiB of it are free; the next temporary then faults its pages in
once more, 4 KiB at a time, and on a virtual machine a page fault is dear. Asking glibc
to keep up to ``KEEP_FREED`` bytes (``mallopt(M_TRIM_THRESHOLD)``), and to serve requests
of up to 32 MiB from the heap (``M_MMAP_THRESHOLD``, glibc's largest), lets each
temporary reuse memory the process already has. It is a setting of the whole process, so
only the program asks for it, in its own process and in its worker processes
(``__main__.main``, ``support/processes.py``); a notebook or script may call
:func:`keep_freed_memory` itself. What it saves is measured in ``docs/performance.md``.
Only glibc (Linux) has ``mallopt``; elsewhere nothing changes.

A kd-tree's nodes. ``scipy.spatial.cKDTree`` shows its points and its index as arrays,
but not its nodes; :func:`tree_node_bytes` measures them as the memory a fresh process
gains while it builds the tree.
"""

import ctypes
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

M_TRIM_THRESHOLD = -1          # glibc's malloc.h
M_MMAP_THRESHOLD = -3
KEEP_FREED = 1 << 30           # bytes of freed memory the process may keep
MMAP_THRESHOLD = 1 << 25       # 32 MiB: larger requests are still mapped and unmapped


def keep_freed_memory():
    """Ask glibc to keep freed memory for reuse; returns whether it could."""
    try:
        mallopt = ctypes.CDLL("libc.so.6").mallopt
    except (OSError, AttributeError):        # not glibc
        return False
    mallopt.argtypes = (ctypes.c_int, ctypes.c_int)
    if not mallopt(M_MMAP_THRESHOLD, MMAP_THRESHOLD):
        return False
    return bool(mallopt(M_TRIM_THRESHOLD, KEEP_FREED))


# The tree's nodes, measured in a fresh process: resident memory before and after the
# build, from /proc/self/statm (Linux), less the index array SciPy shows
MEASURE_TREE = """
import os, sys
import numpy as np
import scipy.spatial                              # imported before the count
from photonmap.store import build_tree

def resident():
    with open("/proc/self/statm") as statm:
        return int(statm.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")

position = np.load(sys.argv[1])
position += 0.0                                   # every page touched before the count
before = resident()
tree = build_tree(position)
grown = resident() - before
print((grown - tree.indices.nbytes) / len(position))
"""


def tree_node_bytes(position):
    """Bytes per point that the kd-tree's nodes take over ``position`` (n, 3), built as
    :func:`store.build_tree` builds it: measured in a fresh Python process. NaN where the
    process's resident memory cannot be read (no /proc/self/statm)."""
    if not Path("/proc/self/statm").exists() or len(position) == 0:
        return float("nan")
    with tempfile.TemporaryDirectory(prefix="photonmap-tree-") as folder:
        path = Path(folder) / "position.npy"
        np.save(path, np.ascontiguousarray(position, dtype=np.float64))
        done = subprocess.run([sys.executable, "-c", MEASURE_TREE, str(path)],
                              capture_output=True, text=True, check=True, timeout=300)
    return float(done.stdout.strip())
