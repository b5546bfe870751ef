# %% [markdown]
# # Lesson 1 — 1A, emit: photons leave the lights
#
# The slides, step 1A of the photon pass:
#
# > *"Photons are fired from each light source, scattered in randomly-chosen directions.
# > The number of photons per light is a function of its surface area and brightness."*
#
# and, on the slide "Photon mapping is probabilistic (2)", *"Initial photon direction is
# random. Constrained by light shape, but random."* The code of this step is
# `photonmap/emit.py`. In this notebook you will learn
#
# 1. what a light's **power** is, for a diffuse area light and for a point light;
# 2. where an area light's photons **start** (uniform over its area) and which way they
#    **leave** (cosine-weighted about its normal), and why that is a Lambertian emitter;
# 3. that a point light sends its photons **uniformly over the sphere**;
# 4. how a **photon budget** is split between two lights by their power, so that every
#    photon carries about the same flux and the emitted powers add up exactly.
#
# Every random number comes from one generator, seeded once below: run the notebook
# twice and you get the same photons.
#
# Beyond the slides: a light's "surface area and brightness" enter as one number, its
# power $\Phi$ (section 1), and photons carry RGB power, so the budget follows the mean
# of the three channels (section 4).

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

from photonmap import load_scene

from photonmap.teach import plots
from photonmap import emit            # the module under study (exercise 1: your own)
from photonmap.scene import scene_from_dict

rng = np.random.default_rng(2)        # the one seed of this notebook

# %% [markdown]
# ## 1. A light's power
#
# A diffuse area light of area $A$ and radiance $L_e$ sends
# $d\Phi = L_e \cos\theta \, dA \, d\omega$ from each patch $dA$ into each solid angle
# $d\omega$. Integrated over the hemisphere, $\int \cos\theta \, d\omega = \pi$, so its
# power is
#
# $$\Phi = \pi A L_e .$$
#
# A point light of intensity $I$ [W/sr] sends $I$ into every steradian of the sphere:
# $\Phi = 4\pi I$. The Cornell box has one area light, the small square in the ceiling;
# `load_scene` finds the scene by name.

# %%
cornell = load_scene("cornell")
lamp = cornell.area_lights[0]
print(f"area A          = {lamp.area:.4f} m^2")
print(f"radiance L_e    = {lamp.radiance} W/(m^2 sr)")
print(f"pi A L_e        = {np.pi * lamp.area * lamp.radiance} W")
print(f"light.power     = {lamp.power} W")

# %% [markdown]
# For the point light and for the budget of section 4 we build a second scene as plain
# data, with `scene_from_dict` (a scene file is this same table, in TOML): a grey floor, a
# small glowing panel over its left half, and a warm point bulb over its right half.

# %%
two_lights = scene_from_dict({
    "camera": {"position": [0, 1.5, 4], "look_at": [0, 0.5, 0], "fov": 40,
               "width": 64, "height": 64},
    "materials": {
        "grey": {"diffuse": 0.5},                              # rho_d
        "glow": {"diffuse": 0.5, "emission": [4.0, 4.0, 4.0]},  # L_e [W/(m^2 sr)]
    },
    "shapes": [
        {"name": "floor", "type": "rectangle", "material": "grey", "scale": 2,
         "rotate": {"axis": "x", "degrees": -90}},             # faces up
        {"name": "panel", "type": "rectangle", "material": "glow", "scale": 0.25,
         "translate": [-1.0, 1.5, 0], "rotate": {"axis": "x", "degrees": 90}},  # faces down
    ],
    "lights": [{"name": "bulb", "type": "point", "position": [1.0, 1.0, 0],
                "intensity": [1.0, 0.85, 0.6]}],               # I [W/sr]
}, path="two_lights")
for light in two_lights.lights:
    print(f"{light.name:>6}: power {np.round(light.power, 3)} W")

# %% [markdown]
# ## 2. Where photons start, and which way they go
#
# An area light's photons start at points **uniform over its area**, density
# $p(x) = 1/A$ (`emit.sample_points_on_light`), and leave in directions drawn with density
# $p(\omega) = \cos\theta / \pi$ about the light's normal. Each of $n$ photons carries
# $\Phi / n$. Why cosine-weighted? The flux leaving $dA$ into $d\omega$ is proportional to
# $\cos\theta$: drawing directions in proportion to the flux they carry gives every
# photon the same power.
#
# A point light's photons all start at the light and leave **uniformly over the sphere**,
# $p(\omega) = 1/(4\pi)$.
#
# Below, 1500 photons from each kind of light: starting points as dots, a few of the
# directions as arrows.

# %%
n = 1500
from_lamp = emit.emit_from_light(lamp, n, lamp.power / n, rng=rng)
bulb = two_lights.point_lights[0]
from_bulb = emit.emit_from_light(bulb, n, bulb.power / n, rng=rng)

fig = plt.figure(figsize=(12, 5.5))
ax = plots.scene_axes(fig, 121, "area light: start uniform on it, leave downwards\n",
                      elevation=-30)                 # from below, to see the light's face
plots.draw_scene(ax, cornell, shapes=["light"])
plots.scatter_points(ax, from_lamp.position, "tab:orange", size=2)
plots.draw_arrows(ax, from_lamp.position[:50], from_lamp.direction[:50], length=0.3,
                  colour="k")
centre = lamp.triangles.reshape(-1, 3).mean(axis=0)
plots.set_equal_box(ax, centre - [0.5, 0.7, 0.5], centre + [0.5, 0.1, 0.5])

ax = plots.scene_axes(fig, 122, "point light: directions, uniform on the sphere",
                      elevation=20)
plots.draw_scene(ax, two_lights)
tips = from_bulb.position + 0.5 * from_bulb.direction        # 0.5 m along each direction
plots.scatter_points(ax, tips, from_bulb.direction[:, 1], size=2, cmap="coolwarm")
plots.draw_arrows(ax, from_bulb.position[:40], from_bulb.direction[:40], length=0.5,
                  colour="k")
plt.tight_layout()
plt.show()

# %% [markdown]
# ## 3. The cosine law, measured
#
# If $p(\omega) = \cos\theta/\pi$, then $\cos\theta$ itself has density $2\cos\theta$ on
# $[0, 1]$: the photons crowd towards the normal and none leaves along the surface. Its mean
# is $2/3$. For the point light, $\cos\theta$ against any fixed axis (here: straight down)
# is uniform on $[-1, 1]$, density $1/2$, mean $0$. We histogram $\cos\theta$ of many more
# photons and draw the laws on top.

# %%
n = 100_000
many_from_lamp = emit.emit_from_light(lamp, n, lamp.power / n, rng=rng)
cos_lamp = many_from_lamp.direction @ lamp.normal[0]          # (n,) the light's normal
many_from_bulb = emit.emit_from_light(bulb, n, bulb.power / n, rng=rng)
cos_bulb = many_from_bulb.direction @ np.array([0.0, -1.0, 0.0])

fig, (left, right) = plt.subplots(1, 2, figsize=(11, 4))
c = np.linspace(0, 1, 100)
left.hist(cos_lamp, bins=40, range=(0, 1), density=True, color="tab:orange", alpha=0.6,
          label=f"{n:,} photons")
left.plot(c, 2 * c, "k", label=r"cosine law: $p(\cos\theta) = 2\cos\theta$")
left.set(xlabel=r"$\cos\theta$ (direction $\cdot$ light normal)", ylabel="density",
         title="area light: cosine-weighted directions")
left.legend()
c = np.linspace(-1, 1, 100)
right.hist(cos_bulb, bins=40, range=(-1, 1), density=True, color="tab:blue", alpha=0.6,
           label=f"{n:,} photons")
right.plot(c, np.full_like(c, 0.5), "k", label=r"uniform sphere: $p(\cos\theta) = 1/2$")
right.set(xlabel=r"$\cos\theta$ (direction $\cdot$ down)", ylabel="density",
          title="point light: uniform directions", ylim=(0, 0.8))
right.legend()
plt.tight_layout()
plt.show()

standard_error = np.sqrt(1 / 18 / n)           # var(cos theta) = 1/2 - (2/3)^2 = 1/18
print(f"mean cos(theta), area light: {cos_lamp.mean():.4f} "
      f"(law: {2 / 3:.4f} +- {standard_error:.4f})")
print(f"mean cos(theta), point light: {cos_bulb.mean():+.4f} "
      f"(law: 0 +- {np.sqrt(1 / 3 / n):.4f})")

# %% [markdown]
# ## 4. The photon budget: $n_l \propto \Phi_l$
#
# With several lights, light $l$ gets $n_l = N \, \Phi_l / \sum_k \Phi_k$ of the $N$
# photons (`emit.photon_counts`, rounded so that they add up to $N$), and each of its
# photons carries $\Phi_l / n_l$. Then
#
# $$\sum_p \Phi_p = \sum_l n_l \frac{\Phi_l}{n_l} = \sum_l \Phi_l$$
#
# exactly, and every photon carries about the same flux $\sum_k \Phi_k / N$: no light's
# photons are "heavier" than another's, which keeps the noise of the estimate low. The
# scalar the budget follows is the mean of the RGB power.

# %%
N = 20_000
counts = emit.photon_counts(two_lights.lights, N)
photons = emit.emit_photons(two_lights, N, rng=rng)
names = [light.name for light in two_lights.lights]
power = np.array([np.mean(light.power) for light in two_lights.lights])   # [W]
starts = np.cumsum(np.concatenate([[0], counts]))
per_photon = [photons.power[a:b].mean() for a, b in zip(starts[:-1], starts[1:])]

for name, p, count, each in zip(names, power, counts, per_photon):
    print(f"{name:>6}: power {p:6.3f} W  share {p / power.sum():6.1%}  "
          f"photons {count:6,}  flux per photon {each * 1e3:.4f} mW")
print(f"emitted flux {photons.power.sum(axis=0)} W")
print(f"lights' flux {sum(light.power for light in two_lights.lights)} W")

fig, (left, right) = plt.subplots(1, 2, figsize=(11, 3.8))
x = np.arange(len(names))
left.bar(x - 0.2, power / power.sum(), 0.4, label="share of the power")
left.bar(x + 0.2, counts / N, 0.4, label="share of the photons")
left.set(xticks=x, xticklabels=names, ylabel="fraction", title=f"{N:,} photons, split by power")
left.legend()
rgb = np.array([photons.power[a:b].mean(axis=0) for a, b in zip(starts[:-1], starts[1:])])
for channel, colour in enumerate(("tab:red", "tab:green", "tab:blue")):
    right.bar(x + (channel - 1) * 0.25, rgb[:, channel] * 1e3, 0.25, color=colour,
              label="RGB"[channel])
right.axhline(power.sum() / N * 1e3, color="k", ls="--",
              label=r"mean over RGB: $\sum_l \Phi_l / N$")
right.set(xticks=x, xticklabels=names, ylabel="flux per photon [mW]", ylim=(0, 1.1),
          title="a photon's flux per channel: colours differ, the mean does not")
right.legend(ncol=2, fontsize="small")
plt.tight_layout()
plt.show()

# %% [markdown]
# ## Exercises
#
# 1. **Write the step.** In a folder of your own,
#
#        python -m photonmap assignment emit --out my_emit.py
#
#    writes `photonmap/emit.py` with the bodies of its physics taken out, each marked
#    `# Assignment 1A.N` in the code. Write them in this order, and check each as
#    soon as it is written:
#
#    - 1A.1 `photon_counts`: the budget, $n_l$ in proportion to $\Phi_l$ (section 4);
#    - 1A.2 `sample_points_on_light`: points uniform on a light's area (section 2);
#    - 1A.3 `emit_from_light`: cosine-weighted or uniform directions, and each photon's
#      flux (sections 2 and 3);
#    - 1A.4 `emit_photons`: every light's photons, each carrying $\Phi_l / n_l$ of the
#      whole pass (which photons of each light a stretch of the pass holds comes
#      written, `counts_in_part`).
#
#        python -m photonmap check emit my_emit.py
#
#    checks each function alone, with the reference standing in for the others,
#    and prints a line for each: passed, FAILED with the first property that failed,
#    or not written yet (`lessons/README.md` tells the whole walk). When all pass,
#    load your module in the first code cell
#    (`emit = photonmap.teach.assignment.load_module_file("my_emit.py")`, after
#    `import photonmap.teach.assignment`) and run this notebook again: the plots must
#    not change in character. Your instructor runs the same checks with
#    `pytest tests/test_emit.py --impl emit=my_emit.py`.
# 2. Double the bulb's intensity in `two_lights`. How do the counts change, and the flux
#    per photon?
# 3. Give the bulb the intensity $[3, 0, 0]$ (pure red). Its mean power is the same as
#    that of $[1, 1, 1]$; why does the budget use the mean and not, say, the red channel?
# 4. Emit with $p(\omega) = 1/(2\pi)$ (uniform hemisphere) instead of the cosine law. What
#    would each photon's power have to be for the estimate to stay right? Which check of
#    `photonmap/checks/emit.py` would catch the plain mistake of keeping $\Phi/n$?
#
# **See also:** `photonmap/emit.py`, `photonmap/support/sampling.py` (each sampler with its pdf),
# `tests/test_emit.py`; next lesson: `02_scatter.ipynb`.
