# %% [markdown]
# # Lesson 2 — 1B, scatter: photons fly through the scene
#
# The slides, step 1B of the photon pass:
#
# > *"Photons fire through the scene (re-use that raytracer, folks.) Where they strike a
# > surface they are either absorbed, reflected or refracted."*
#
# and how the choice is made:
#
# > *"Based on the diffuse reflectance, specular reflectance and transparency of the
# > surface, compute probabilities p_d, p_s and p_t where (p_d + p_s + p_t) ≤ 1. ...
# > Choose a random value p ∈ [0,1]. Where p falls in the probability map of the surface
# > determines whether the photon is reflected, refracted or absorbed."*
#
# (The scan of that slide is garbled after "Choose a random value p ∈ [0,1].": the words
# "Where p falls in the probability map" are the transcriber's reconstruction, as the list
# of corrections at the end of `lessons/LECTURE.md` says.) The code of this step is `photonmap/scatter.py`; it re-uses the renderer's ray tracer,
# `photonmap/support/trace.py`. In this notebook you will learn
#
# 1. what a photon's **path** through the Cornell box looks like, hit by hit;
# 2. how **Russian roulette** turns a material's reflectances into the probabilities
#    $p_d, p_s, p_t$ of its outcomes, and that the outcomes really happen that often;
# 3. why a surviving photon's power is **scaled by $\rho / p$**, and why that keeps the
#    power of a photon's brightest channel constant while the *number* of photons goes
#    down.
#
# Beyond the slides: "reflected" is two outcomes here, diffusely (probability $p_d$) and
# specularly ($p_s$); with RGB power the probabilities are Jensen's, from the brightest
# channel (section 2); and the survivor's power is scaled so that the estimate stays
# unbiased (section 3).

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

from photonmap import emit, load_scene

from photonmap.teach import plots
from photonmap import scatter          # the module under study (exercise 1: your own)
from photonmap.scene import scene_from_dict
from photonmap.support.trace import RayTracer

rng = np.random.default_rng(3)         # the one seed of this notebook
cornell = load_scene("cornell")
tracer = RayTracer(cornell, workers=2)  # Embree over the box's 36 triangles
lamp = cornell.area_lights[0]

# %% [markdown]
# ## 1. A handful of photon paths
#
# We emit 200 photons from the ceiling light (lesson 1), keep those whose first ray hits
# the box (the others fly out of its open front at once), and scatter them with
# `scatter.trace_photons`. It returns one **record** per diffuse hit: where the photon
# hit, the power it arrived with and how many bounces came before. The records come sorted
# by photon, then by bounce, and every surface of this box is diffuse, so each photon's
# path starts at a record with 0 bounces.

# %%
candidates = emit.emit_from_light(lamp, 200, lamp.power / 1e6, rng=rng,
                                  offset=tracer.epsilon)
first_hit = tracer.intersect(candidates.position, candidates.direction).hit
photons = emit.Photons(candidates.position[first_hit], candidates.direction[first_hit],
                       candidates.power[first_hit])
records, stats = scatter.trace_photons(cornell, tracer, photons, rng=rng)
path_of = np.cumsum(records.bounces == 0) - 1            # (records,) which photon
hits = np.bincount(path_of, minlength=len(photons))      # (photons,) hits per photon
print(f"{len(photons)} photons; hits per photon: "
      + ", ".join(f"{h}: {c}" for h, c in enumerate(np.bincount(hits)) if c))
print(f"outcomes: {stats.diffuse} diffuse bounces, {stats.absorbed} absorbed, "
      f"{stats.escaped} escaped through the open front")

# %% [markdown]
# Most paths are short: each hit keeps a photon with probability about $\rho$. We draw
# eight of those with at least three hits.

# %%
shown = np.flatnonzero(hits >= 3)[:8]
fig = plt.figure(figsize=(8, 7))
ax = plots.scene_axes(fig, title="eight photon paths through the Cornell box", azimuth=-75)
plots.draw_scene(ax, cornell)
colours = plt.cm.tab10(np.arange(len(shown)))
for colour, k in zip(colours, shown):   # a plotting loop over 8 lines; the physics is vectorised
    points = np.vstack([photons.position[k], records.position[path_of == k]])
    x, y, z = plots.plot_coordinates(points)
    ax.plot(x, y, z, color=colour, linewidth=1.2)
    ax.scatter(x[1:], y[1:], z[1:], color=colour, s=12, depthshade=False)
plt.show()

# %% [markdown]
# Each path ends where the roulette absorbed the photon (its last dot) or where it left
# the box through the open front (a last segment we cannot draw: it hits nothing).
# The colour a photon carries changes as it goes: here is the power, per RGB channel, of
# the longest path at each of its hits. Every bounce multiplies channel $c$ by
# $\rho_{d,c} / p_d$, so the wall it bounces off tints it: a white wall, which reflects red
# best, and the red wall make it redder, the green wall greener. Whichever channel is the
# brightest keeps the value the photon left the light with (section 3 says why).

# %%
longest = records.power[path_of == np.argmax(hits)]
print("bounce    R [uW]    G [uW]    B [uW]   brightest")
for bounce, (r, g, b) in enumerate(longest * 1e6):
    print(f"{bounce:6d}  {r:8.3f}  {g:8.3f}  {b:8.3f}   {'RGB'[np.argmax([r, g, b])]}")

# %% [markdown]
# ## 2. Russian roulette: the probability map of each material
#
# At a hit, a uniform $\xi \in [0, 1)$ picks the outcome:
#
# | $\xi \in$ | outcome |
# |---|---|
# | $[0, p_d)$ | diffuse reflection |
# | $[p_d, p_d + p_s)$ | specular (mirror) reflection |
# | $[p_d + p_s, p_d + p_s + p_t)$ | transmission through a dielectric (Fresnel then picks reflection or refraction) |
# | $[p_d + p_s + p_t, 1)$ | absorbed |
#
# With RGB power, Jensen (*Realistic Image Synthesis Using Photon Mapping*, eq. 5.9–5.11)
# takes the probabilities from the channel that carries the most:
#
# $$p_d = \frac{\max_c(\rho_{d,c}\,\Phi_c)}{\max_c \Phi_c}, \quad
#   p_s = \frac{\max_c(\rho_{s,c}\,\Phi_c)}{\max_c \Phi_c}, \quad
#   p_t = \frac{\max_c(\rho_{t,c}\,\Phi_c)}{\max_c \Phi_c}.$$
#
# So $p$ depends on the photon's colour too: a green wall keeps few photons of a yellowish
# light. We build five materials (the box's three, a mirror and a glass) and fire 20,000
# photons of the Cornell light's colour straight down on a plate of each, with one bounce
# allowed (`max_bounces=1`), and count the outcomes (`ScatterStats`).

# %%
materials = {
    "white": {"diffuse": [0.885809, 0.698859, 0.666422]},
    "red": {"diffuse": [0.570068, 0.0430135, 0.0443706]},
    "green": {"diffuse": [0.105421, 0.37798, 0.076425]},
    "mirror": {"specular": [0.9, 0.9, 0.9]},
    "glass": {"transmission": [0.95, 0.95, 0.95], "ior": 1.5},
}


def plate_scene(name, material):
    """A 2 m square plate of one material at y = 0, facing up (and a light far off)."""
    return scene_from_dict({
        "camera": {"position": [0, 3, 3], "look_at": [0, 0, 0], "fov": 40,
                   "width": 16, "height": 16},
        "materials": {name: material},
        "shapes": [{"name": "plate", "type": "rectangle", "material": name,
                    "rotate": {"axis": "x", "degrees": -90}}],
        "lights": [{"type": "point", "position": [0, 50, 0], "intensity": 1}],
    }, path=name)


n = 20_000
colour = lamp.power / lamp.power.max()                   # (3,) the light's colour
down = emit.Photons(np.tile([0.0, 1.0, 0.0], (n, 1)), np.tile([0.0, -1.0, 0.0], (n, 1)),
                    np.tile(colour, (n, 1)))
predicted, measured = {}, {}
for name, material in materials.items():                # a loop over five materials
    plate = plate_scene(name, material)
    _, outcome = scatter.trace_photons(plate, RayTracer(plate, workers=2), down, rng=rng,
                                       max_bounces=1)
    rho = [getattr(plate.materials[0], key)[None, :]       # (1, 3) rho_d, rho_s, rho_t
           for key in ("diffuse", "specular", "transmission")]
    p_d, p_s, p_t = scatter.roulette_probabilities(colour[None, :], *rho)
    predicted[name] = np.array([p_d[0], p_s[0], p_t[0], 1 - p_d[0] - p_s[0] - p_t[0]])
    measured[name] = np.array([outcome.diffuse, outcome.specular, outcome.refracted,
                               outcome.absorbed]) / n

outcomes = ["diffuse $p_d$", "specular $p_s$", "transmitted $p_t$", "absorbed"]
fig, ax = plt.subplots(figsize=(11, 4))
width = 0.2
for j, (label, bar_colour) in enumerate(zip(outcomes, ["tab:orange", "tab:purple",
                                                       "tab:cyan", "k"])):
    x = np.arange(len(materials)) + (j - 1.5) * width
    p = np.array([predicted[m][j] for m in materials])
    f = np.array([measured[m][j] for m in materials])
    ax.bar(x, p, width, color=bar_colour, alpha=0.45, label=f"{label}, predicted")
    ax.errorbar(x, f, yerr=2 * np.sqrt(p * (1 - p) / n), fmt="o", color=bar_colour,
                markeredgecolor="w", markersize=6, capsize=3,
                label="measured (±2 s.e.)" if j == 3 else None)
ax.set(xticks=np.arange(len(materials)), xticklabels=list(materials), ylabel="probability",
       ylim=(0, 1.3), title=f"Russian roulette: Jensen's p for a photon of the lamp's colour "
                             f"(bars)\nand the fractions of {n:,} photons (dots)")
ax.legend(ncol=3, loc="upper center", fontsize="small")
plt.show()

# %% [markdown]
# ## 3. Why the power stays constant
#
# A photon that survives as diffuse carries $\Phi' = \Phi \, \rho_d / p_d$. Its
# **expected** outgoing power is then exactly what the surface reflects:
#
# $$E[\Phi'] = p_d \cdot \frac{\rho_d \, \Phi}{p_d} + (1 - p_d) \cdot 0 = \rho_d \, \Phi .$$
#
# Russian roulette is unbiased: it does not scale every photon down by $\rho$, it kills
# some and leaves the others as strong as before. With Jensen's $p$ the brightest channel
# keeps *exactly* the same power: $\max_c(\Phi_c \rho_c) / p = \max_c \Phi_c$. So the
# number of photons falls from bounce to bounce and their power does not; the photon map
# ends up holding photons of nearly equal power, which is what a density estimate wants.
#
# First the expectation, on the plates above: with `max_bounces=1`, the photons still
# alive after their one bounce are reported as cut, with their power.

# %%
print("material   outgoing / incident power (R, G, B)   expected: rho_d + rho_s + rho_t")
for name, material in materials.items():
    plate = plate_scene(name, material)
    _, outcome = scatter.trace_photons(plate, RayTracer(plate, workers=2), down, rng=rng,
                                       max_bounces=1)
    ratio = outcome.cut_power / (n * colour)
    m = plate.materials[0]
    rho = np.stack([m.diffuse, m.specular, m.transmission])        # (3 outcomes, 3 RGB)
    p = predicted[name][:3, None]
    # Per photon the ratio is rho_x / p_x with probability p_x, else 0
    variance = np.sum(np.where(p > 0, rho**2 / np.where(p > 0, p, 1), 0), axis=0) \
        - rho.sum(axis=0) ** 2
    error = np.sqrt(variance / n)
    print(f"{name:>8}   {np.array2string(ratio, precision=3):>24}   "
          f"{np.array2string(rho.sum(axis=0), precision=3)} "
          f"± {np.array2string(error, precision=3)} (1 s.e.)")

# %% [markdown]
# Now the whole box: 50,000 photons from the lamp (`emit.emit_photons`), scattered until
# each is absorbed or escapes (`scatter.trace_photons`): the chain the renderer runs on
# each chunk of its photon pass (`photonmap/passes.py`). Left: how many photons are
# stored at each bounce; the dotted line is how many there would be without roulette,
# when only the box's open front takes photons away (at the rate this run measures,
# printed below the plots). Right: the mean power per channel of the photons stored at
# each bounce (coloured), which drifts towards red as the white walls tint the light, and
# the power of each photon's brightest channel (black: its least and its largest value at
# each bounce, one line), the same at every bounce.

# %%
records, stats = scatter.trace_photons(cornell, tracer,
                                       emit.emit_photons(cornell, 50_000, rng=rng), rng=rng)
per_bounce = np.bincount(records.bounces)
peak = records.power.max(axis=1)                         # (records,) brightest channel [W]
bounce = np.arange(len(per_bounce))
# Without roulette a photon leaves the box only through its open front. Each photon whose
# first ray hits the box is stored at bounce 0; the others escaped at once, and the rest
# of the escapes are of photons that left a wall
escaped_from_a_wall = stats.escaped - (stats.emitted - per_bounce[0])
escape_rate = escaped_from_a_wall / stats.diffuse        # of the photons leaving a wall

fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4))
left.semilogy(bounce, per_bounce, "o-", color="tab:purple", label="stored photons")
left.semilogy(bounce, per_bounce[0] * (1 - escape_rate) ** bounce, "k:",
              label=f"without roulette: {escape_rate:.0%} escape a bounce")
left.set(xlabel="bounces before the hit", ylabel="photons stored",
         title="roulette: the number of photons falls geometrically")
left.grid(True, which="both", alpha=0.3)
left.legend()
mean_power = np.array([records.power[records.bounces == b].mean(axis=0)
                       for b in bounce]) * 1e6                  # (bounces, 3) [uW]
for channel, line_colour in enumerate(("tab:red", "tab:green", "tab:blue")):
    right.plot(bounce, mean_power[:, channel], "o-", color=line_colour, markersize=3,
               label=f"{'RGB'[channel]}, mean per stored photon")
white = materials["white"]["diffuse"][0]
right.plot(bounce, mean_power[0, 0] * white ** bounce, "k:",
           label=r"R if every photon were scaled by $\rho_d$ (white: %.3f)" % white)
peak_least = np.array([peak[records.bounces == b].min() for b in bounce]) * 1e6
peak_largest = np.array([peak[records.bounces == b].max() for b in bounce]) * 1e6
right.plot(bounce, peak_largest, "-", color="0.6", lw=4, label="brightest channel: largest")
right.plot(bounce, peak_least, "k--", lw=1.2, label="brightest channel: least")
right.set(xlabel="bounces before the hit", ylabel="power per photon [µW]",
          ylim=(0, 1.15 * mean_power.max()),
          title="the brightest channel of a photon keeps its power")
right.legend(fontsize="small")
plt.tight_layout()
plt.show()
print(f"brightest channel of every stored photon: {peak.min() * 1e6:.4f} to "
      f"{peak.max() * 1e6:.4f} µW")
print(f"emitted {stats.emitted:,} photons, stored {stats.stored:,}; outcomes: "
      f"{stats.diffuse:,} diffuse, {stats.absorbed:,} absorbed, {stats.escaped:,} escaped")
print(f"of the {stats.diffuse:,} photons that left a wall, {escaped_from_a_wall:,} escaped "
      f"through the open front: {escape_rate:.1%}")

# %% [markdown]
# ## Exercises
#
# 1. **Write the step.** In a folder of your own,
#
#        python -m photonmap assignment scatter --out my_scatter.py
#
#    writes `photonmap/scatter.py` with the bodies of its physics taken out, each marked
#    `# Assignment 1B.N` in the code. Write them in this order, and check each as
#    soon as it is written:
#
#    - 1B.1 `roulette_probabilities`: Jensen's $p_d, p_s, p_t$ for RGB power (section 2);
#    - 1B.2 `roulette`: where $\xi$ falls in the probability map;
#    - 1B.3 `survivor_power`: $\Phi \rho / p$ (section 3);
#    - 1B.4 `dielectric_bounce`: glass, reflected with probability $F$, else refracted;
#    - 1B.5 `scatter_survivors`: the survivors' new directions, power and path type (they
#      come grouped by outcome, `group_survivors`, written);
#    - 1B.6 `trace_photons`: the bounce loop: trace, cache (1C's `cache_photons`),
#      roulette, scatter, until no photon is left in flight (section 1); the records'
#      order and the outcomes' counts are kept by `PassLog`, written.
#
#        python -m photonmap check scatter my_scatter.py
#
#    checks each function alone, with the reference standing in for the others,
#    and prints a line for each: passed, FAILED with the first property that failed,
#    or not written yet (`lessons/README.md` tells the whole walk). When all pass,
#    load your module in the first code cell
#    (`scatter = photonmap.teach.assignment.load_module_file("my_scatter.py")`, after
#    `import photonmap.teach.assignment`) and run this notebook again: the plots must
#    not change in character. Your instructor runs the same checks with
#    `pytest tests/test_scatter.py --impl scatter=my_scatter.py`.
# 2. Replace Jensen's $p_d$ by the mean of $\rho_d$ over the channels. Is the estimate
#    still unbiased? What happens to the right-hand plot of section 3?
# 3. The slides store a photon "wherever energy is absorbed"; this code stores one at
#    every diffuse hit, before the roulette. Count how many photons each rule stores for
#    the same 50,000 emitted. Which map is larger, and which carries the direct light?
# 4. Give the red wall $\rho_d = 1$ in every channel. How long is a photon's path now,
#    on average? Why must a bounce cap exist, and what does `stats.cut_power` tell you?
#
# **See also:** `photonmap/scatter.py`, `photonmap/specular.py` (mirror, Snell, Fresnel),
# `tests/test_scatter.py`; next lesson: `03_store.ipynb`.
