# %% [markdown]
# # Lesson 3 — 1C, store: the photon map
#
# The slides, step 1C of the photon pass:
#
# > *"Wherever energy is absorbed, cache the location, direction and energy of the photon
# > in the photon map. The photon map data structure must support fast insertion and fast
# > nearest-neighbor lookup; a kd-tree is often used."*
#
# They add that *"you're going to be firing millions of photons. Your data structure is
# going to have to be very space-efficient."* The code of this step is
# `photonmap/store.py`. In this notebook you will learn
#
# 1. that a photon map is a **structure of arrays** (one row per photon) plus a
#    **kd-tree** over the positions, and what it holds for the Cornell box;
# 2. what a photon **costs in bytes**, field by field, and what Jensen's 20-byte photon
#    saves;
# 3. why the kd-tree: the time to find the $k$ nearest photons, against brute force, as the
#    map grows.
#
# Beyond the slides: a photon is cached at every diffuse hit, whether it is absorbed there
# or goes on (Jensen's rule, lesson 2's exercise 3), and the kd-tree is SciPy's
# `cKDTree`, built once over the whole map after the photon pass: no insertion at all,
# fast or slow.

# %%
# %matplotlib inline
import time

import matplotlib.pyplot as plt
import numpy as np

from photonmap import emit, load_scene, scatter

from photonmap.teach import plots, widgets
from photonmap import store            # the module under study (exercise 1: your own)
from photonmap.support.memory import tree_node_bytes
from photonmap.support.trace import RayTracer

rng = np.random.default_rng(4)         # the one seed of this notebook
cornell = load_scene("cornell")
tracer = RayTracer(cornell, workers=2)

# %% [markdown]
# ## 1. The photon map as arrays
#
# Lesson 2 scattered photons and kept a record at every diffuse hit. `PhotonMap.from_records`
# packs those records into compact arrays and builds a `scipy.spatial.cKDTree` over their
# positions. Shading computes in float64; the map stores as little as it can.

# %%
records, stats = scatter.trace_photons(cornell, tracer,
                                       emit.emit_photons(cornell, 150_000, rng=rng), rng=rng)
photon_map = store.PhotonMap.from_records(records)
print(f"{stats.emitted:,} photons emitted, {len(photon_map):,} stored")
for name in ("position", "power", "direction_code", "normal_code", "bounces", "path"):
    array = getattr(photon_map, name)
    print(f"  {name:<15} {str(array.shape):<14} {str(array.dtype):<8} "
          f"{array.nbytes / len(photon_map):4.0f} bytes a photon")
print(f"total flux in the map: {np.round(photon_map.total_power, 3)} W, emitted: "
      f"{np.round(stats.emitted_power, 3)} W (a photon counts once at every diffuse hit)")

# %% [markdown]
# ## 2. Positions coloured by power
#
# Every stored photon carries about the same power in its brightest channel (lesson 2), so
# the *density* of photons says how bright a surface is, and each photon's *colour* says
# what the surfaces on its way did to the light. Below, each dot is a photon coloured by
# its RGB power divided by the lamp's colour (so a photon straight from the lamp is white)
# and scaled to its brightest channel. Photons that bounced off the red wall are red, off
# the green wall green; on the floor, the boxes' footprints hold no photon at all.
#
# Beyond the slides: where the notebook runs in Jupyter with the `lessons` extra installed
# (`pip install -e '.[lessons]'`), the 3-D view turns with the mouse
# (`photonmap.teach.widgets`); elsewhere it is the still figure below, the view it starts
# from.

# %%
lamp_colour = cornell.area_lights[0].power                      # (3,) [W]
shown = rng.choice(len(photon_map), size=40_000, replace=False)
widgets.photon_cloud(cornell, photon_map.position[shown],
                     plots.power_colours(photon_map.power[shown] / lamp_colour),
                     "40,000 photons of the map, coloured by their power")

# %%
fig, ax = plt.subplots(figsize=(6.5, 6))
floor = np.flatnonzero(photon_map.position[:, 1] < -0.999)       # photons on the floor
ax.set_facecolor("black")
ax.scatter(photon_map.position[floor, 0], photon_map.position[floor, 2], s=0.6,
           c=plots.power_colours(photon_map.power[floor] / lamp_colour), linewidths=0)
ax.set(xlabel="x [m] (red wall at -1, green at +1)", ylabel="z [m] (towards the camera)",
       aspect="equal", title=f"the floor seen from above: {len(floor):,} photons")
plt.show()

# %% [markdown]
# ## 3. Bytes per photon
#
# What each photon costs here (`PhotonMap.bytes_per_photon` adds up what NumPy counts;
# the kd-tree's nodes, which SciPy does not show, are measured below by the memory this
# process gains while a tree is built):
#
# - position: the kd-tree's own float64 copy of the points *is* the map's position array,
#   24 bytes (cKDTree copies to float64 whatever it is given);
# - the tree's index array, 8 bytes, and its nodes, a few bytes;
# - power: float32 RGB, 12 bytes;
# - incoming direction and surface normal: 3 signed bytes each, $\mathrm{round}(127\,v)$,
#   good to half a degree (below: the largest error over this map's directions);
# - bounce count and path type, 1 byte each.
#
# Jensen's photon (*Realistic Image Synthesis Using Photon Mapping*, the chapter on the
# photon map's data structure) is 20 bytes: float32 position (12), power as
# shared-exponent RGBE (4), direction as two bytes $(\theta, \phi)$ (2) and a 2-byte flag
# for the kd-tree's splitting plane, because his tree is the photon array itself, sorted.
# A naive map of float64 records beside a cKDTree costs far more.

# %% tags=["measured"]
n = len(photon_map)
tree = photon_map.tree
node_bytes = tree_node_bytes(photon_map.position)     # measured in a fresh process
# (what it stores, bytes a photon) for three ways of keeping a photon
ours = [("position", tree.data.nbytes / n),            # the tree's float64 points
        ("tree", tree.indices.nbytes / n + node_bytes),  # its index and its nodes
        ("power", photon_map.power.nbytes / n),          # float32 RGB
        ("direction", photon_map.direction_code.nbytes / n),
        ("normal", photon_map.normal_code.nbytes / n),
        ("flags", (photon_map.bounces.nbytes + photon_map.path.nbytes) / n)]
jensen = [("position", 12), ("power", 4), ("direction", 2), ("flags", 2)]
naive = [("position", 24), ("power", 24), ("direction", 24), ("normal", 24), ("flags", 2),
         ("tree", 32)]                                   # float64 records + cKDTree's copy
arrays, tree_arrays = photon_map.bytes_per_photon()
print(f"bytes_per_photon() = (arrays, tree points and index) = ({arrays:.1f}, "
      f"{tree_arrays:.1f}); the tree's nodes, measured: {node_bytes:.1f}")

kinds = {"position": "tab:blue", "power": "tab:orange", "direction": "tab:green",
         "normal": "tab:purple", "tree": "tab:gray", "flags": "tab:brown"}
layouts = [("float64 records\n+ cKDTree", naive), ("this map", ours),
           ("Jensen's photon", jensen)]
fig, ax = plt.subplots(figsize=(11, 3.4))
for row, (label, layout) in enumerate(layouts):
    left = 0.0
    for kind, size in layout:
        ax.barh(row, size, left=left, color=kinds[kind], edgecolor="w")
        left += size
    ax.text(left + 1.5, row, f"{left:.0f} B a photon: {left * 1e7 / 2**20:,.0f} MiB "
                             "for 10 M photons", va="center")
for kind, bar_colour in kinds.items():
    ax.barh(0, 0, color=bar_colour, label=kind)          # legend entries only
ax.set(yticks=range(len(layouts)), yticklabels=[label for label, _ in layouts],
       xlabel="bytes per photon", xlim=(0, 230), title="what a photon costs, by what it stores")
ax.legend(ncol=6, loc="upper center", bbox_to_anchor=(0.5, -0.25), frameon=False)
plt.tight_layout()
plt.show()

# %%
decoded = store.decode_unit(store.encode_unit(records.direction)).astype(np.float64)
cosine = np.clip(np.einsum("ij,ij->i", decoded, records.direction), -1.0, 1.0)
print(f"largest angle between a photon's direction and its 3-byte code: "
      f"{np.degrees(np.arccos(cosine)).max():.2f} degrees")

# %% [markdown]
# ## 4. Why a kd-tree: look-up time against brute force
#
# The radiance estimate (lesson 4) needs the $k$ nearest photons of every shading point.
# Brute force computes the distance to all $N$ photons: time $\propto N$ per query. A
# kd-tree is built once, in $O(N \log N)$, and then answers a query in about
# $O(k + \log N)$. We time both for growing $N$ (subsets of the map above), $k = 50$,
# 128 query points near the surfaces, and check that they find the same photons.

# %% tags=["measured"]
k, queries = 50, 128
query = (photon_map.position[rng.choice(n, queries)]
         + rng.normal(scale=0.01, size=(queries, 3)))      # (queries, 3) near surfaces [m]


def brute_force_nearest(query, points, k):
    """The k nearest points of each query, from every distance (16 queries at a time)."""
    nearest = []
    for start in range(0, len(query), 16):
        q = query[start:start + 16]
        # |q - p|^2 = |q|^2 + |p|^2 - 2 q.p for every pair, then the k smallest per row
        distance2 = (q**2).sum(1)[:, None] + (points**2).sum(1)[None, :] - 2.0 * q @ points.T
        nearest.append(np.argpartition(distance2, k, axis=1)[:, :k])
    return np.concatenate(nearest)


def best_time(function, repeats=3):
    """(least seconds over ``repeats`` runs, the last result): the least is the least noisy."""
    seconds = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = function()
        seconds.append(time.perf_counter() - start)
    return min(seconds), result


def built(subset):
    """The map with its kd-tree built (a map builds it on first use, so this times it)."""
    subset.tree
    return subset


sizes = np.array([1_000, 3_000, 10_000, 30_000, 100_000, 200_000])
brute, build, lookup = [], [], []
for size in sizes:                              # a loop over six map sizes
    points = np.asarray(photon_map.position[:size])
    seconds, nearest = best_time(lambda: brute_force_nearest(query, points, k))
    brute.append(seconds)
    seconds, subset = best_time(lambda: built(store.PhotonMap(
        points, photon_map.direction_code[:size], photon_map.power[:size],
        photon_map.normal_code[:size], photon_map.bounces[:size], photon_map.path[:size])))
    build.append(seconds)
    seconds, (_, found) = best_time(lambda: subset.tree.query(query, k=k, workers=1))
    lookup.append(seconds)
    assert np.array_equal(np.sort(found, axis=1), np.sort(nearest, axis=1))

brute, build, lookup = map(np.array, (brute, build, lookup))
fig, ax = plt.subplots(figsize=(8, 5))
ax.loglog(sizes, brute / queries * 1e6, "o-", label="brute force, per query")
ax.loglog(sizes, lookup / queries * 1e6, "s-", label="kd-tree, per query")
ax.loglog(sizes, build * 1e6, "^--", color="gray", label="kd-tree build, once")
ax.loglog(sizes, brute[-1] / queries * 1e6 * sizes / sizes[-1], "k:", lw=1,
          label=r"slope 1: $\propto N$")
ax.set(xlabel="photons in the map N", ylabel="time [µs]",
       title=f"finding the k = {k} nearest photons (one thread)")
ax.grid(True, which="both", alpha=0.3)
ax.legend()
plt.show()
speedup = brute[-1] / lookup[-1]
print(f"at N = {sizes[-1]:,}: brute force {brute[-1] / queries * 1e6:,.0f} µs a query, "
      f"kd-tree {lookup[-1] / queries * 1e6:,.1f} µs ({speedup:,.0f}x); the build pays for "
      f"itself after {build[-1] / ((brute[-1] - lookup[-1]) / queries):,.0f} queries "
      "(a 256x256 image needs 65,536 per sample)")

# %% [markdown]
# (The times are those of the machine that last ran this notebook, shared with whatever
# else ran there; the slopes matter more than the numbers.)
#
# ## Exercises
#
# 1. **Write the step.** In a folder of your own,
#
#        python -m photonmap assignment store --out my_store.py
#
#    writes `photonmap/store.py` with the bodies of its physics taken out, each marked
#    `# Assignment 1C.N` in the code. Write them in this order, and check each as
#    soon as it is written:
#
#    - 1C.1 `cache_photons`: what the map keeps of a photon where it strikes a diffuse
#      surface, the slide's "location, direction and energy" (section 1);
#    - 1C.2 `PhotonMap.nearest`: the $k$ nearest photons within a radius, the map's
#      nearest-neighbour look-up (section 4).
#
#    The byte packing (section 3) and the kd-tree's construction come written.
#
#        python -m photonmap check store my_store.py
#
#    checks each function alone, with the reference standing in for the others,
#    and prints a line for each: passed, FAILED with the first property that failed,
#    or not written yet (`lessons/README.md` tells the whole walk). When all pass,
#    load your module in the first code cell
#    (`store = photonmap.teach.assignment.load_module_file("my_store.py")`, after
#    `import photonmap.teach.assignment`) and run this notebook again: the plots must
#    not change in character. Your instructor runs the same checks with
#    `pytest tests/test_store.py --impl store=my_store.py`.
# 2. Store the direction as two bytes, $(\theta, \phi)$, as Jensen does. What is the
#    largest angular error, and is it small enough for the radiance estimate of a
#    diffuse surface? For a glossy one?
# 3. Jensen's RGBE power takes 4 bytes. Encode the map's power that way and measure the
#    relative error of the total flux. Does it matter, given that every stored photon has
#    the same power in its brightest channel (lesson 2, section 3)?
# 4. Make the brute force faster by keeping the $|p|^2$ of the photons. Where does the
#    curve now cross the kd-tree's, counting the build?
#
# **See also:** `photonmap/store.py`, `tests/test_store.py`, `benchmarks/`; next lesson:
# `04_gather.ipynb`.
