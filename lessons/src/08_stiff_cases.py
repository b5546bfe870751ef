# %% [markdown]
# # Lesson 8 — Stiff and extreme cases: 1B, 2B and 2C at their limits
#
# The slides, step 1B's probability map:
#
# > *"Based on the diffuse reflectance, specular reflectance and transparency of the
# > surface, compute probabilities p_d, p_s and p_t where (p_d + p_s + p_t) ≤ 1."*
#
# At $p_d = 0.999$ a photon bounces a thousand times on average. A surface whose
# reflectances add up to more than 1 in some channel, $\rho_d + \rho_s + \rho_t > 1$,
# would create energy: such a scene is refused before any photon is traced (section 5).
# From reflectances that pass, Jensen's probabilities for RGB power can still add up to
# more than 1 where their maxima fall in different channels; the code then scales the
# three down together, so that $p_d + p_s + p_t \le 1$ always holds. Russian roulette
# (beyond the slides: the survivor's power is scaled by $\rho / p$) keeps the estimate
# unbiased while the number of photons, not their power, goes down.
#
# A photon mapper meets extreme cases all the time: light that bounces a thousand times
# in a white room, glass at grazing angles, scenes a thousand times smaller or larger than
# the default, photons piled on one point, scene files with mistakes in them. Each case
# here has an answer known in advance, and `tests/test_stability.py` holds the code to it.
# In this notebook you will learn
#
# 1. why a **high albedo** (ρ = 0.9 … 0.999) makes photon paths long, and how the
#    **bounce cap** reports the power it cuts instead of hiding it;
# 2. what the **Fresnel equations** do at an index of 1, near 1, and at 4, and where
#    **total internal reflection** begins;
# 3. why the same scene at **1e-4 and 1e4 times its size** renders the same image;
# 4. how the density estimate behaves at an **edge** and behind a **thin wall**;
# 5. how the program refuses a **broken scene** before tracing a single photon.
#
# Every count is small, so that the whole notebook runs quickly.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

from photonmap import emit, load_scene, scatter, store

from photonmap import specular
from photonmap import gather           # the module under study in section 4
from photonmap.measure.closed_form import furnace_radiance
from photonmap.support.image import relative_mse
from photonmap.render import RenderSettings, render
from photonmap.scene import SceneError, scene_from_dict
from photonmap.support.trace import RayTracer

rng = np.random.default_rng(8)         # the one seed of this notebook


def furnace(rho):
    """A point light (I = 1 W/sr) at the centre of a grey sphere (R = 1 m), reflectance rho."""
    return scene_from_dict({
        "camera": {"position": [0, 0, 0], "look_at": [0, 0, -1], "fov": 90,
                   "width": 16, "height": 16},
        "materials": {"grey": {"diffuse": rho}},
        "shapes": [{"type": "sphere", "material": "grey", "radius": 1.0,
                    "subdivisions": 3}],
        "lights": [{"type": "point", "position": [0, 0, 0], "intensity": 1.0}]},
        path=f"furnace-{rho}")

# %% [markdown]
# ## 1. High albedo: the furnace
#
# Inside a closed grey sphere of reflectance $\rho$ with a point light of intensity $I$ at
# its centre, the wall's radiance is the same everywhere:
#
# $$L = \frac{\rho\, I}{\pi R^2 (1 - \rho)} .$$
#
# Each photon hits the wall, is stored, and survives Russian roulette with probability
# $\rho$, keeping its power. The number of hits $K$ of one photon is geometric,
# $P(K = k) = \rho^{k-1}(1 - \rho)$, with mean $1 / (1 - \rho)$: ten hits at ρ = 0.9, a
# thousand at 0.999. A **bounce cap** $B$ ends the paths still alive after $B$ hits; the
# power they carried, $\Phi \rho^B$ on average, is reported as `cut_power`.

# %%
photons = 2000
for rho, cap in [(0.9, 1000), (0.99, 5000), (0.999, 256)]:
    scene = furnace(rho)
    tracer = RayTracer(scene, workers=2)
    records, stats = scatter.trace_photons(scene, tracer,
                                           emit.emit_photons(scene, photons, rng=rng),
                                           rng=rng, max_bounces=cap)
    phi = 4 * np.pi                                     # the light's power [W]
    stored = records.power[:, 0].sum()
    expected = phi * (1 - rho**cap) / (1 - rho)
    print(f"rho = {rho}: {len(records) / photons:7.1f} hits a photon, stored power "
          f"{stored / expected:.3f} x Phi (1 - rho^B)/(1 - rho); cap B = {cap} cut "
          f"{stats.cut} photons = {stats.cut_power[0] / phi:.3f} Phi "
          f"(expected {rho**cap:.3f})")

# %% [markdown]
# The histogram of hits per photon shows the geometric law, and why high albedo is
# *stiff*: the mean is $1/(1-\rho)$ and the standard deviation $\sqrt{\rho}/(1-\rho)$,
# nearly as large (the legend gives both, measured and from the law), so a few photons
# make very long paths. The bounce cap is a cut through this tail.

# %%
fig, ax = plt.subplots(figsize=(7, 3.5))
for rho, colour in [(0.9, "tab:blue"), (0.99, "tab:orange")]:
    scene = furnace(rho)
    records, _ = scatter.trace_photons(scene, RayTracer(scene, workers=2),
                                       emit.emit_photons(scene, 1000, rng=rng), rng=rng,
                                       max_bounces=5000)
    # each photon's hits: the records come sorted by photon, a new photon at bounces == 0
    hits = np.diff(np.append(np.flatnonzero(records.bounces == 0), len(records)))
    bins = np.unique(np.round(np.geomspace(1, 3000, 40))) - 0.5    # whole numbers of hits
    ax.hist(hits, bins=bins, histtype="step", color=colour, density=True,
            label=f"rho = {rho}: mean {hits.mean():.1f} ({1 / (1 - rho):.1f}), "
                  f"s.d. {hits.std():.1f} ({np.sqrt(rho) / (1 - rho):.1f})")
    k = np.geomspace(1, 2000, 200)
    ax.plot(k, rho ** (k - 1) * (1 - rho), color=colour, ls=":", alpha=0.8)
ax.set_ylim(1e-6, 1)
ax.set(xscale="log", yscale="log", xlabel="hits per photon K", ylabel="density",
       title="hits per photon in the furnace (dotted: the geometric law)")
ax.legend(title="measured (the law's)", fontsize="small")
plt.show()

# %% [markdown]
# The renderer, inside the furnace at ρ = 0.9: shadow rays give the direct part
# $\rho I / (\pi R^2)$, exactly (a point light needs one shadow ray), and the map's
# photons with one bounce or more the rest, with the noise of $k = 100$ photons: about
# $1/\sqrt{k}$ of it (lesson 4). So every pixel is an estimate of the closed form, and the
# image's mean lies much closer to it than single pixels do (below: both, and how far the
# pixels' part from the map scatters).

# %%
scene = furnace(0.9)
result = render(scene, RenderSettings(photons=10_000, k=100, spp=2, seed=2, workers=2,
                                      max_bounces=2000))
exact = furnace_radiance(0.9, 1.0, 1.0)
print(f"image mean {result.image[..., 0].mean():.4f} against the closed form {exact:.4f} "
      f"W/(m^2 sr); pixels from {result.image[..., 0].min():.4f} to "
      f"{result.image[..., 0].max():.4f}")
direct_part = 0.9 * 1.0 / (np.pi * 1.0**2)              # rho I / (pi R^2)
from_map = result.image[..., 0] - direct_part
print(f"the part from the map: its pixels scatter by {from_map.std() / (exact - direct_part):.1%} "
      f"of it (1/sqrt(k) = {1 / np.sqrt(100):.0%})")

# %% [markdown]
# ## 2. Index of refraction and total internal reflection
#
# `specular.fresnel_dielectric(cos_i, eta)` gives the reflected fraction $F$ of unpolarised
# light, with $\eta = n_t / n_i$ seen from the side the light comes from. At normal
# incidence $F = ((\eta - 1)/(\eta + 1))^2$: nothing at $\eta = 1$ (the glass vanishes),
# little for water, much more at $\eta = 4$ (printed below the plots). Leaving the denser
# medium ($\eta < 1$), $F = 1$ past the
# critical angle $\sin\theta_c = \eta$: **total internal reflection**. At grazing
# incidence ($\cos\theta = 0$) $F = 1$ from either side.

# %%
theta = np.linspace(0, np.pi / 2, 2001)
cos_i = np.cos(theta)
fig, (enter, leave) = plt.subplots(1, 2, figsize=(11, 3.6), sharey=True)
for ior in [1.0, 1.0001, 1.33, 2.5, 4.0]:
    enter.plot(np.degrees(theta),
               specular.fresnel_dielectric(cos_i, np.full_like(cos_i, ior)),
               label=f"n = {ior}")
    leave.plot(np.degrees(theta),
               specular.fresnel_dielectric(cos_i, np.full_like(cos_i, 1 / ior)),
               label=f"n = {ior}: critical {np.degrees(np.arcsin(1 / ior)):.1f}°")
enter.set(xlabel="angle of incidence [degrees]", ylabel="Fresnel reflectance F",
          title="entering the glass (eta = n)")
leave.set(xlabel="angle of incidence [degrees]", title="leaving the glass (eta = 1/n)")
enter.legend()
leave.legend(fontsize=8)
plt.tight_layout()
plt.show()
normal_incidence = specular.fresnel_dielectric(np.ones(3), np.array([1.0, 1.33, 4.0]))
print("F at normal incidence: " + ", ".join(
    f"n = {n}: {f:.1%}" for n, f in zip((1.0, 1.33, 4.0), normal_incidence)))

# %% [markdown]
# Exactly at the critical angle $\sin^2\theta_t = 1$; just past it there is no refracted
# ray at all, and `specular.refract` returns the mirror direction with `total = True`. The
# values stay finite and the directions unit length at every one of these angles:

# %%
ior = 1.5
critical = np.arcsin(1 / ior)
angles = np.array([critical - 1e-6, critical, critical + 1e-9, np.pi / 2])
direction = np.stack([np.sin(angles), np.zeros(4), -np.cos(angles)], axis=1)
normal = np.tile([0.0, 0.0, 1.0], (4, 1))
refracted, total = specular.refract(direction, normal, np.full(4, 1 / ior))
for angle, t, f, r in zip(angles, total, specular.fresnel_dielectric(np.cos(angles),
                                                                      np.full(4, 1 / ior)),
                          refracted):
    print(f"theta - theta_c = {angle - critical:+.1e} rad: F = {f:.6f}, total = {t}, "
          f"|t| = {np.linalg.norm(r):.12f}")

# %% [markdown]
# Through the renderer, the strictest test of glass is a **white furnace**: a closed
# sphere whose wall both emits $L_e$ inwards and reflects $\rho$, so that the radiance is
# $L_e / (1 - \rho)$ in every place and direction. A lossless glass ball changes nothing
# there (radiance over $n^2$ is kept through every refraction), so it must vanish, at any
# index: the eye rays' $1/\eta^2$, the caustic map behind the ball's shadow and the
# global map all have to agree.

# %%
import tempfile
from pathlib import Path

import trimesh

folder = Path(tempfile.mkdtemp())
sphere = trimesh.creation.icosphere(subdivisions=3)
with open(folder / "inward.obj", "w") as obj:        # faces wound inwards: it emits inwards
    obj.writelines(f"v {x} {y} {z}\n" for x, y, z in sphere.vertices)
    obj.writelines(f"f {a + 1} {c + 1} {b + 1}\n" for a, b, c in sphere.faces)
fig, axes = plt.subplots(1, 3, figsize=(10, 3.4))
for ax, ior in zip(axes, [1.33, 2.5, 4.0]):
    white = scene_from_dict({
        "camera": {"position": [0, 0, 1.2], "look_at": [0, 0, 0], "fov": 60,
                   "width": 24, "height": 24},
        "materials": {"wall": {"diffuse": 0.5, "emission": 1.0},
                      "glass": {"transmission": 1.0, "ior": ior}},
        "shapes": [{"type": "mesh", "file": "inward.obj", "material": "wall", "scale": 2.0},
                   {"type": "sphere", "material": "glass", "center": [0.2, -0.3, -0.6],
                    "radius": 0.5}]}, path=folder / "white.toml")
    image = render(white, RenderSettings(photons=20_000, k=50, spp=4, caustic_photons=20_000,
                                         seed=7, workers=2)).image[..., 0]
    shown = ax.imshow(image, vmin=1.5, vmax=2.5, cmap="coolwarm")
    ax.set_title(f"n = {ior}: mean {image.mean():.3f}", fontsize=10)
    ax.axis("off")
fig.colorbar(shown, ax=axes, label="radiance (exact: 2)")
plt.suptitle("a glass ball in the white furnace: it vanishes, the photon estimate's error remains")
plt.show()

# %% [markdown]
# ## 3. Scale
#
# Rays cross to Embree in float32, and a ray that leaves a surface starts a little off it,
# by an epsilon **relative to the scene's size**. So `scene.scaled(f)` (every length times
# f, point lights' intensity times $f^2$, area lights' radiance unchanged) renders the same
# image at any scale. The differences are compared with the noise: the relative MSE
# between two seeds at scale 1 (which the pixels on the light's edge dominate: with 2
# samples a pixel there is either the light or not).

# %%
cornell = load_scene("cornell")
settings = RenderSettings(photons=20_000, k=50, spp=2, width=32, height=32, seed=3,
                          workers=2)
images = {f: render(cornell.scaled(f), settings).image for f in (1e-4, 1.0, 1e4)}
other_seed = render(cornell, RenderSettings(**{**settings.__dict__, "seed": 4})).image
noise = relative_mse(other_seed, images[1.0])
fig, axes = plt.subplots(1, 3, figsize=(9, 3.2))
for ax, (factor, image) in zip(axes, images.items()):
    ax.imshow(np.clip(image, 0, 1) ** (1 / 2.2))
    ax.set_title(f"x {factor:g}: rel. MSE {relative_mse(image, images[1.0]):.1e}")
    ax.axis("off")
plt.suptitle(f"the Cornell box at three scales (noise between two seeds: {noise:.1e})")
plt.tight_layout()
plt.show()

# %% [markdown]
# ## 4. Edges and thin walls
#
# The estimate divides the photons' power by the area of the whole disc, $\pi r^2$. Near
# an edge part of the disc holds no surface, so the estimate is **biased low**: at a
# distance $d$ from a straight edge it is the true irradiance times the fraction of the
# disc on the surface,
#
# $$\frac{\hat E}{E} = 1 - \frac{r^2 \arccos(d/r) - d\sqrt{r^2 - d^2}}{\pi r^2}
#   \quad (d < r),$$
#
# one half at the edge itself. Photons of a uniform density on a half-plane, looked up
# with a fixed disc (k larger than any disc holds, so $r$ is `max_radius`):

# %%
n, r = 400_000, 0.05                   # photons on [-0.3, 0] x [-0.3, 0.3]: 17,000 a disc
position = np.column_stack([-0.3 * rng.random(n), np.zeros(n), 0.6 * rng.random(n) - 0.3])
up = np.tile([0.0, 1.0, 0.0], (n, 1))
half_plane = store.PhotonMap.from_records(scatter.PhotonRecords(
    position, -up, np.ones((n, 3)), up, np.ones(n, np.uint8), np.full(n, 2, np.uint8)))
density = n / 0.18                                 # photons per m^2 (power 1 W each)
d = np.linspace(0, 2 * r, 41)
query = np.column_stack([-d, np.zeros_like(d), np.zeros_like(d)])
estimate, _ = gather.irradiance_estimate(half_plane, query, up[:len(d)], k=40_000,
                                         max_radius=r)
inside = np.minimum(d, r)
fraction = 1 - (r**2 * np.arccos(inside / r) - inside * np.sqrt(r**2 - inside**2)) / (np.pi * r**2)
fig, ax = plt.subplots(figsize=(6, 3.4))
ax.plot(d / r, estimate[:, 0] / density, "o", label="photon map estimate / true E")
ax.plot(d / r, fraction, "k", label="the disc's fraction on the surface")
ax.set(xlabel="distance from the edge d / r", ylabel="E estimate / E",
       title="the edge bias: shown, not hidden")
ax.legend()
plt.show()

# %% [markdown]
# Behind a **thin wall** the nearest photons are those on the other side, a wall's
# thickness away. Each stored photon keeps the normal of the side it arrived on, and the
# estimate counts a photon only if $n_p \cdot n \ge 0.9$: a wall 2 mm thick in a closed
# box, lit from the left, looked at from its dark right face:

# %%
two_rooms = scene_from_dict({
    "camera": {"position": [0.5, 0, 0.9], "look_at": [0, 0, 0], "fov": 60,
               "width": 8, "height": 8},
    "materials": {"white": {"diffuse": 0.8}},
    "shapes": [{"type": "cube", "material": "white"},
               {"type": "cube", "material": "white", "scale": [0.001, 1.01, 1.01]}],
    "lights": [{"type": "point", "position": [-0.5, 0.1, 0.2], "intensity": 1}]})
records, _ = scatter.trace_photons(two_rooms, RayTracer(two_rooms, workers=2),
                                   emit.emit_photons(two_rooms, 20_000, rng=rng), rng=rng,
                                   max_bounces=50)
wall_map = store.PhotonMap.from_records(records)
dark_face = np.column_stack([np.full(20, 0.001), rng.uniform(-0.8, 0.8, (20, 2))])
facing_right = np.tile([1.0, 0.0, 0.0], (20, 1))
with_test, _ = gather.irradiance_estimate(wall_map, dark_face, facing_right, k=50,
                                          max_radius=0.02)
without_test, _ = gather.irradiance_estimate(wall_map, dark_face, facing_right, k=50,
                                             max_radius=0.02, normal_cos=-1.0)
print(f"photons stored in the dark room: {int(np.sum(records.position[:, 0] > 0.0011))}")
print(f"irradiance on the dark face: {with_test[:, 0].mean():.3f} W/m^2 with the normal "
      f"test, {without_test[:, 0].mean():.3f} W/m^2 without it (the leak)")

# %% [markdown]
# ## 5. Broken scenes are refused before any photon
#
# A reflectance above 1 would create energy; a NaN in a vertex would spread NaN through
# every estimate near it; `k = 0` would divide by nothing. `scene_from_dict` (and
# `load_scene`, and `python -m photonmap render`) refuse each with one line that names
# the file, the entry and the reason; the command line exits with status 2.

# %%
good = {"camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 40,
                   "width": 8, "height": 8},
        "materials": {"white": {"diffuse": 0.5}},
        "shapes": [{"type": "rectangle", "material": "white"}],
        "lights": [{"type": "point", "position": [0, 0, 1], "intensity": 1}]}
broken = {
    "reflectance above 1": {"materials": {"white": {"diffuse": [0.5, 1.2, 0.5]}}},
    "rho_d + rho_s > 1": {"materials": {"white": {"diffuse": 0.5, "specular": 0.6}}},
    "NaN in a vertex": {"shapes": [{"type": "rectangle", "material": "white",
                                    "translate": [float("nan"), 0, 0]}]},
    "image of size 0": {"camera": {**good["camera"], "width": 0}},
    "k = 0": {"render": {"k": 0}},
}
for case, change in broken.items():
    try:
        scene_from_dict({**good, **change}, path="broken.toml")
    except SceneError as error:
        print(f"{case:>20}:  {error}")

# %% [markdown]
# ## Exercises
#
# 1. **High albedo.** Render the furnace at ρ = 0.99 with the default bounce cap (256).
#    How much of the answer is missing, and where does the renderer report it? Make
#    `pytest tests/test_stability.py -k furnace` pass with your own scatter step
#    (`--impl scatter=my_scatter.py`).
# 2. **Fresnel.** Write `fresnel_dielectric` yourself and make
#    `pytest tests/test_stability.py -k "fresnel or internal or grazing"` pass with
#    `--impl specular=my_specular.py`. Which case fails first if you forget the test for
#    total internal reflection?
# 3. **Scale.** Set `trace.RELATIVE_EPSILON` to an absolute 1e-5 m instead of a fraction of
#    the scene's size, and run `pytest tests/test_stability.py -k scaled`. Which scale
#    breaks, and what does its image look like?
# 4. **Edges.** Divide by the area of the part of the disc on the surface instead of
#    $\pi r^2$, and see `test_edge_bias_is_the_missing_part_of_the_disc` fail: the
#    bias is gone, so the test that documents it must change with it.
# 5. **Bad input.** Find a scene file that loads but should not (a light inside a wall?
#    a camera inside a box?), and decide whether it should be refused.
#
# **See also:** `tests/test_stability.py` (every case with its expected answer), the README's
# table "Stiff and extreme cases", `benchmarks/memory.py` (bytes per photon for ten million
# photons).
