# %% [markdown]
# # Lesson 5 — 2D, caustics: light focused by glass and mirrors
#
# The slides, step 2D of the rendering pass:
#
# > *"Caustics can be calculated directly here from the photon map. For speed, the
# > caustic map is usually distinct from the radiance map."*
#
# where a caustic is what their first slide calls *"artifacts where the envelope of a
# collection of rays falling on the surface is bright enough to be visible."* The code of
# this step is `photonmap/caustics.py`, here on the Cornell box with a mirror sphere and a
# glass sphere (`cornell-spheres`). Beyond the slides: the caustic map holds only the
# photons whose path was light → specular+ → diffuse (L S+ D), it is built from photons
# aimed at the specular objects, and it is looked up with a small radius. In this
# notebook you will learn
#
# 1. which photon paths make a **caustic** (L S+ D, in Heckbert's notation) and how few of
#    the global map's photons are such photons;
# 2. how the caustic pass **aims** its photons at the specular objects, and what the
#    caustic map then holds: the bright focus of the glass sphere on the floor;
# 3. why the caustic map is kept **apart** from the global map and looked up with a
#    **smaller radius**;
# 4. how the caustic, rendered from the caustic map, looks **beside a path tracer's**
#    image of the same scene at about the same time.

# %%
# %matplotlib inline
import time

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.colors import LogNorm

from photonmap import RenderSettings, emit, gather, load_scene, passes, render, scatter, store

from photonmap.teach import plots, widgets
from photonmap import caustics         # the module under study (exercise 1: your own)
from photonmap.measure.reference import path_trace
from photonmap.support.trace import RayTracer

rng = np.random.default_rng(6)         # the one seed of this notebook
scene = load_scene("cornell-spheres")
tracer = RayTracer(scene, workers=2)
lamp = scene.area_lights[0]
glass = next(shape for shape in scene.shapes if shape.name == "glass sphere")
print([shape.name for shape in scene.shapes])

# %% [markdown]
# ## 1. Which photons are caustics
#
# A photon's path is written with L for the light, S for a specular bounce (mirror or
# glass) and D for a diffuse one. The photon pass (lesson 2) tags each stored photon:
#
# - **direct**, L D: straight from the light;
# - **caustic**, L S+ D: through one or more mirrors or glass, and nothing else, to its
#   first diffuse surface;
# - **indirect**, L …D D: after at least one diffuse bounce.
#
# Caustics are light *focused* by curved mirrors and lenses. Let us count, in an ordinary
# global photon map of this scene, how many photons are caustic.

# %%
records, stats = scatter.trace_photons(scene, tracer,
                                       emit.emit_photons(scene, 100_000, rng=rng), rng=rng)
for path, name in scatter.PATH_NAMES.items():
    print(f"{name:>20}: {np.sum(records.path == path):7,} photons")
print(f"caustic photons: {np.mean(records.path == scatter.CAUSTIC):.1%} of those stored")
global_caustic = store.PhotonMap.from_records(records, records.path == scatter.CAUSTIC)

# %% [markdown]
# A few percent. The spheres cover a small part of the sky the light sees, so few of the
# light's photons ever reach them.
#
# ## 2. Aiming photons at the specular objects
#
# The caustic pass sends its photons only where caustics start. Jensen uses projection
# maps; `caustics.aim_photons` aims at each specular shape's **bounding sphere**
# (centre $c_j$, radius $R_j$): from a point $y$ on the light the sphere fills a cone of
# half-angle $\theta_j$, $\sin\theta_j = R_j / |c_j - y|$, of solid angle
# $\Omega_j = 2\pi(1 - \cos\theta_j)$. Directions are drawn uniformly in the cone, and a
# photon's power is the light's flux in its direction over the density it was drawn with,
#
# $$\Phi_p = \frac{L_e \cos\theta_y \, A}{\sum_j n_j \, \mathbf{1}[\omega \in \mathrm{cone}_j] / \Omega_j},$$
#
# so the expected power sent into any direction is what uniform emission sends there, and
# the estimate is the same: aiming only spends the photons where caustics can start. Not
# every aimed photon starts one: a photon can pass through a bounding sphere and miss the
# object inside it (the cell below counts those that hit). Only photons that go on to a
# diffuse surface after specular bounces are stored (a diffuse bounce ends them).
#
# Below: sixty photons aimed at the glass sphere, then the caustic map in 3-D. Beyond the
# slides: where the notebook runs in Jupyter with the `lessons` extra installed
# (`pip install -e '.[lessons]'`), the map turns with the mouse (`photonmap.teach.widgets`);
# elsewhere it is the still figure of the view it starts from.

# %%
targets = caustics.specular_targets(scene)
for target in targets:
    print(f"{target.name:>14}: centre {target.center.round(3)} m, radius {target.radius:.3f} m")
# the caustic pass as the renderer runs it: aim_photons, then scatter.trace_photons, the
# CAUSTIC records kept, over seeded chunks (photonmap/passes.py)
caustic_map, caustic_stats = passes.caustic_pass(
    scene, 200_000, seed=int(rng.integers(1 << 32)), tracer=tracer)
print(f"{caustic_stats.aimed:,} photons aimed, {caustic_stats.hit:,} reflected or "
      f"refracted at their first hit ({caustic_stats.aimed - caustic_stats.hit:,} missed), "
      f"{caustic_stats.stored:,} stored (L S+ D)")

counts = emit.split_count(caustics.aiming_weights(lamp, targets), 60)
aimed = caustics.aim_photons(lamp, targets, counts, targets.index(
    next(t for t in targets if t.name == "glass sphere")), 60, rng=rng)

fig = plt.figure(figsize=(8, 7))
ax = plots.scene_axes(fig, 111, "photons aimed at the glass sphere's bounding sphere")
plots.draw_scene(ax, scene)
plots.draw_arrows(ax, aimed.position, aimed.direction, length=1.9, colour="tab:orange")
plt.show()

# %%
shown = rng.choice(len(caustic_map), size=min(30_000, len(caustic_map)), replace=False)
widgets.photon_cloud(scene, caustic_map.position[shown],
                     plots.power_colours(caustic_map.power[shown] / lamp.power),
                     f"the caustic map: {len(caustic_map):,} L S+ D photons "
                     f"({len(shown):,} shown)", size=0.5)

# %% [markdown]
# ## 3. The caustic on the floor, and why it has a map of its own
#
# Binned on the floor, the caustic photons show the glass sphere's focus: a small patch
# next to where the sphere touches the floor, many times brighter than the floor's direct
# light (below the figure: how many times, and how many photons each map has there). (The
# mirror sphere throws a faint, wide reflection of the light everywhere, and a dark disc
# where it hides the light.) The global map's caustic photons, binned the same way, are
# far fewer: the focus shows, the rest is a few stray photons.

# %%
def floor_irradiance(photon_map, bin_size=0.02):
    """Irradiance [W/m^2, red] of the floor photons, binned in squares of ``bin_size``."""
    on_floor = photon_map.position[:, 1] < -0.999
    bins = int(round(2.0 / bin_size))
    flux, _, _ = np.histogram2d(photon_map.position[on_floor, 0],
                                photon_map.position[on_floor, 2], bins=bins,
                                range=[[-1, 1], [-1, 1]],
                                weights=photon_map.power[on_floor, 0])
    return flux.T / bin_size**2                       # rows: z, columns: x


fig, axes = plt.subplots(1, 2, figsize=(12, 5))
for ax, (title, photon_map) in zip(axes, [
        (f"caustic map ({len(caustic_map):,} photons)", caustic_map),
        (f"global map, its caustic photons ({len(global_caustic):,})", global_caustic)]):
    image = ax.imshow(floor_irradiance(photon_map) + 1e-3, origin="lower",
                      extent=(-1, 1, -1, 1), cmap="inferno", norm=LogNorm(1e-2, 20))
    ax.set(xlabel="x [m]", ylabel="z [m] (towards the camera)",
           title=f"{title}\nfloor irradiance in 2 cm bins")
fig.colorbar(image, ax=axes, label="irradiance E, red [W/m²]")
plt.show()

# The focus: the 2 cm bins of the caustic map's floor above half its brightest
caustic_floor = floor_irradiance(caustic_map)
focus = caustic_floor > 0.5 * caustic_floor.max()
direct_floor = floor_irradiance(
    store.PhotonMap.from_records(records, records.path == scatter.DIRECT)).mean()
print(f"the focus, {focus.sum()} bins: caustic irradiance {caustic_floor[focus].mean():.1f} "
      f"W/m², {caustic_floor[focus].mean() / direct_floor:.0f} times the floor's mean direct "
      f"irradiance ({direct_floor:.2f} W/m², red)")


def photons_in(photon_map, bins):
    """How many of the map's floor photons fall in the given 2 cm bins (rows z, columns x)."""
    on_floor = photon_map.position[:, 1] < -0.999
    count, _, _ = np.histogram2d(photon_map.position[on_floor, 0],
                                 photon_map.position[on_floor, 2], bins=bins.shape[0],
                                 range=[[-1, 1], [-1, 1]])
    return int(count.T[bins].sum())


in_caustic_map = photons_in(caustic_map, focus)
in_global_map = photons_in(global_caustic, focus)
print(f"photons in the focus: {in_caustic_map:,} in the caustic map, {in_global_map:,} in the "
      f"global map, {in_caustic_map / in_global_map:.0f} times fewer")

# %% [markdown]
# Now the radiance estimate of lesson 4 along a line through the focus. The renderer looks
# the global map up with $k = 100$ photons (the scene's settings are printed below), which
# is right for the slowly varying indirect
# light; from the global map's caustic photons that sphere is centimetres wide at the
# focus and tens of centimetres beside it, so the focus's edges are smeared far out. With
# a small $k$ the sphere shrinks, but a handful of photons gives a noisy estimate. The
# caustic map holds many times more photons right there (counted above), so $k = 40$
# photons fit in a sphere of a few millimetres: sharp, and the noise of 40 photons (Jensen
# also uses the
# cone filter for caustics). Density is what allows a small radius, and one map cannot
# serve both lookups: hence two maps.

# %%
renderer = RenderSettings.for_scene(scene)               # the scene's k and caustic_k
print(f"the renderer's k: {renderer.k} for the global map, {renderer.caustic_k} for the "
      "caustic map")
x = np.linspace(0.15, 0.85, 300)
line = np.stack([x, np.full_like(x, -1.0), np.full_like(x, 0.34)], axis=1)  # on the floor
up = np.tile([0.0, 1.0, 0.0], (len(x), 1))
estimates = [
    (f"global map's caustic photons, k = {renderer.k}", global_caustic, renderer.k, "box",
     "tab:blue"),
    ("global map's caustic photons, k = 5", global_caustic, 5, "box", "tab:cyan"),
    (f"caustic map, k = {renderer.caustic_k} (the renderer's)", caustic_map,
     renderer.caustic_k, "cone", "tab:red"),
]
fig, ax = plt.subplots(figsize=(11, 4.5))
binned = floor_irradiance(caustic_map, bin_size=0.01)
ax.step(np.linspace(-1, 1, 201)[:-1] + 0.005, binned[int((0.34 + 1) / 0.01)], "0.6",
        where="mid", label="caustic map binned (1 cm)")
for label, photon_map, k, kind, colour in estimates:
    E, radius = gather.irradiance_estimate(photon_map, line, up, k=k, max_radius=0.3,
                                           filter=kind)
    at_peak = radius[np.argmax(E[:, 0])]
    ax.plot(x, E[:, 0], color=colour, lw=1.2,
            label=f"{label}: r = {at_peak * 100:.1f} cm at the peak, "
                  f"{radius.max() * 100:.0f} cm at most")
ax.set(xlim=(x[0], x[-1]), xlabel="x [m] along the floor at z = 0.34 m",
       ylabel="caustic irradiance E, red [W/m²]",
       title="the glass sphere's focus: a dense map and a small radius keep it sharp")
ax.legend(fontsize="small")
plt.show()

# %% [markdown]
# ## 4. The caustic image beside the path tracer's
#
# The renderer adds the caustic map's estimate at every diffuse point the camera sees
# (lesson 6 shows each term). Here is its caustic term alone, the whole photon-mapped
# image, and the reference path tracer's image (`photonmap.measure.reference`, unbiased), each at a
# small setting. The path tracer finds a caustic only when a diffuse bounce happens to
# send a path through the glass to the small light: in a time of the same order (both
# times are printed above the figure) its caustic is a scatter of bright speckles, where
# the caustic map's is already smooth.

# %% tags=["measured"]
settings = RenderSettings.for_scene(scene, photons=50_000,
                                    caustic_photons=100_000, spp=4, gather_rays=0,
                                    width=128, height=128, workers=2,
                                    seed=int(rng.integers(1 << 16)))
start = time.perf_counter()
result = render(scene, settings)
photon_seconds = time.perf_counter() - start
reference = path_trace(scene, 16, width=128, height=128, workers=2,
                       seed=int(rng.integers(1 << 16)))
print(f"photon mapping: {photon_seconds:.1f} s; path tracer, {reference.spp} spp: "
      f"{reference.seconds:.1f} s")

# %%
fig, axes = plt.subplots(2, 3, figsize=(13, 9))
crop = np.s_[80:122, 60:124]                       # rows, columns around the glass sphere
panels = [("caustic term alone (x4)", 4 * result.components["caustics"]),
          ("photon mapping", result.image),
          (f"path tracer, {reference.spp} spp", reference.image)]
for column, (title, image) in enumerate(panels):
    plots.show_image(axes[0, column], image, title)
    plots.show_image(axes[1, column], image[crop], "below the glass sphere")
plt.tight_layout()
plt.show()

# %% [markdown]
# ## Exercises
#
# 1. **Write the step.** In a folder of your own,
#
#        python -m photonmap assignment caustics --out my_caustics.py
#
#    writes `photonmap/caustics.py` with the bodies of its physics taken out, each marked
#    `# Assignment 2D.N` in the code. Write them in this order, and check each as
#    soon as it is written:
#
#    - 2D.1 `cone_towards`: the cone that holds a specular object, seen from the light
#      (section 2);
#    - 2D.2 `mixture_density`: the density of a direction aimed into overlapping cones;
#    - 2D.3 `aim_photons`: photons aimed into the cones, their power over $n\,p(\omega)$;
#    - 2D.4 `caustic_radiance`: the caustic map looked up with the cone filter (section 3).
#
#        python -m photonmap check caustics my_caustics.py
#
#    checks each function alone, with the reference standing in for the others,
#    and prints a line for each: passed, FAILED with the first property that failed,
#    or not written yet (`lessons/README.md` tells the whole walk). When all pass,
#    load your module in the first code cell
#    (`caustics = photonmap.teach.assignment.load_module_file("my_caustics.py")`, after
#    `import photonmap.teach.assignment`) and run this notebook again: the plots must
#    not change in character. Your instructor runs the same checks with
#    `pytest tests/test_caustics.py --impl caustics=my_caustics.py`.
# 2. Aim the caustic photons uniformly over the light's hemisphere instead (emit them as
#    lesson 1 does, and keep the L S+ D ones). How many photons does it take to store as
#    many caustic photons as the aimed pass stores, and is the caustic the same?
# 3. Give the glass an index of 1.33 (water). Where does the focus move, and why?
#    (`tests/test_caustics.py` checks a glass ball's focus against the lens formula.)
# 4. Render with the caustic photons left in the global map and no caustic map. What does
#    the focus look like, and why would counting them in both maps be wrong?
#
# **See also:** `photonmap/caustics.py`, `photonmap/specular.py`, `scenes/cornell-spheres.toml`,
# `scenes/caustic-ring.toml`; next lesson: `06_render.ipynb`.
