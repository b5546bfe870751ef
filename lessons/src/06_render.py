# %% [markdown]
# # Lesson 6 — 2A and 2B, render: the image as Jensen's sum
#
# The slides, steps 2A and 2B of the rendering pass:
#
# > *"Ray trace the scene from the point of view of the camera."*
#
# > *"For each first contact point P use the ray tracer for specular but compute diffuse
# > from the photon map and do away with ambient completely."*
#
# Beyond the slides, the renderer (`photonmap/render.py`) computes the direct part of the
# diffuse light with shadow rays to the lights, the caustics from a map of their own (step
# 2D) and the rest of the diffuse light from the global map, looked up directly or through
# final gathering. A shadow ray blocked by glass stays blocked, the slides' *"Problem:
# shadow ray strikes transparent, refractive object"*: the light that comes through glass
# is a caustic, and the caustic map has it. For every pixel sample:
#
# $$L = \underbrace{L_e}_{\text{emitted}}
#     + \underbrace{\textstyle\sum_l L_{\mathrm{direct}}}_{\text{shadow rays}}
#     + \underbrace{w_r L_{\mathrm{reflected}} + w_t L_{\mathrm{refracted}}}_{\text{specular: the ray tracer}}
#     + \underbrace{\tfrac{\rho_d}{\pi} \textstyle\sum_p w_p \Delta\Phi_p / (\pi r^2)}_{\text{caustics: the caustic map}}
#     + \underbrace{L_{\mathrm{indirect}}}_{\text{the global map}} .$$
#
# The caustic map is looked up with the cone filter: $w_p$ is a photon's cone weight
# (lesson 4, section 3), and $r$ the distance to the $k$-th nearest caustic photon (the
# plan printed in section 1 gives $k$).
#
# In this notebook you will learn
#
# 1. what each **term** of the sum looks like on its own, and how much light it brings;
# 2. that they **add up** to the image, with nothing left over and no ambient term;
# 3. the difference between looking the global map up **directly** at the first diffuse
#    point and **final gathering**, against a reference image of the Cornell box.

# %%
# %matplotlib inline
import importlib.resources

import matplotlib.pyplot as plt
import numpy as np

from photonmap import RenderSettings, load_scene, render

from photonmap.teach import plots
from photonmap.support.image import relative_mse

rng = np.random.default_rng(7)         # the one seed of this notebook


def settings_for(scene, **overrides):
    """Small settings for the lesson (128 x 128), seeded from the notebook's generator."""
    defaults = dict(width=128, height=128, workers=2, seed=int(rng.integers(1 << 16)))
    return RenderSettings.for_scene(scene, **{**defaults, **overrides})


# %% [markdown]
# ## 1. Each term on its own
#
# `render` keeps each term in its own image (`result.components`): **emitted** where the camera sees the light, **direct** light by
# shadow rays at the first diffuse point, **specular**: whatever is seen in the mirror and
# through the glass (the eye ray is followed, and the same terms are added where it lands),
# **caustics** from the caustic map, and **indirect** diffuse light from the global map.
# The scene is the Cornell box with a mirror sphere and a glass sphere.

# %%
spheres = load_scene("cornell-spheres")
result = render(spheres, settings_for(spheres, photons=50_000,
                                      caustic_photons=100_000, spp=4, gather_rays=0))
for line in result.plan:
    print(line)

names = ["emitted", "direct", "specular", "caustics", "indirect"]
exposure = {"caustics": 4, "indirect": 2}                # the faint terms, brightened
fig, axes = plt.subplots(2, 3, figsize=(12, 8.4))
for ax, name in zip(axes.flat, names):
    times = exposure.get(name, 1)
    plots.show_image(ax, result.components[name], f"{name}" + (f" (x{times})" if times > 1 else ""),
                     exposure=times)
plots.show_image(axes.flat[-1], result.image, "their sum: the image")
plt.tight_layout()
plt.show()

# %% [markdown]
# ## 2. They add up
#
# The terms are disjoint: every contribution goes to exactly one of them, so their sum is
# the image, pixel by pixel. Below, each term's share of the image's mean radiance. There
# is no ambient term: every bit of light in the image is one of these five.

# %%
total = sum(result.components[name] for name in names)
print(f"largest |sum of terms - image|: {np.abs(total - result.image).max():.2e} W/(m² sr)")
share = np.array([result.components[name].mean() for name in names]) / result.image.mean()

fig, ax = plt.subplots(figsize=(9, 3.2))
left, above = 0.0, 0
for name, part, colour in zip(names, share, plt.cm.Set2(np.arange(5))):
    ax.barh(0, part, left=left, color=colour, edgecolor="w")
    if part < 0.1:                      # a thin slice: its label above, staggered
        height = 0.5 + 0.25 * above
        ax.annotate(f"{name} {part:.0%}", (left + part / 2, 0.4), (left + part / 2, height),
                    ha="center", fontsize=9, arrowprops=dict(arrowstyle="-", lw=0.6))
        above += 1
    else:
        ax.text(left + part / 2, 0, f"{name}\n{part:.0%}", ha="center", va="center",
                fontsize=9)
    left += part
ax.set(xlim=(0, 1), ylim=(-0.5, 1.1), yticks=[], xlabel="share of the image's mean radiance",
       title="where the light in the image comes from (cornell-spheres)")
plt.tight_layout()
plt.show()

# %% [markdown]
# ## 3. The global map looked at directly, against final gathering
#
# Indirect light is the hard part: it is dim, it comes from everywhere, and the global map
# has few photons for it. Three ways to get it, on the plain Cornell box (diffuse only) with
# a deliberately small map of 20,000 photons:
#
# - **the global map alone** (`mode="photons"`, steps 2B and 2C as the slides have them): every term from the
#   map, direct light included: blotchy, and blurred at the shadows;
# - **shadow rays + the global map looked up directly** for the indirect light only (the
#   map without its 0-bounce photons): the direct light is sharp, the indirect blotches
#   are dimmer but still there;
# - **shadow rays + final gathering** (beyond the slides): at the first diffuse point, 16
#   cosine-distributed gather rays; where each lands, the irradiance precomputed from the
#   map gives its radiance. Every photon is dropped onto a texel of the triangle it lies
#   on, and a texel's irradiance is the flux that landed on it over its area,
#   $E = \sum \Delta\Phi_p / A$; a gather ray reads the texel of the triangle it hits.
#   The map's blotches are averaged over the hemisphere:
#
# $$L_{\mathrm{indirect}}(x) \approx \rho_d(x)\, \frac{1}{N} \sum_{j=1}^{N}
#   L(x_j), \qquad \omega_j \sim \frac{\cos\theta}{\pi}.$$
#
# The reference is Mitsuba 3's path tracer at 8192 samples per pixel (`tests/data/`),
# averaged 2 x 2 to our 128 x 128 pixels; the error is the relative MSE
# $\mathrm{mean}\,((x - \mathrm{ref})^2 / (\mathrm{ref}^2 + 0.01))$.

# %%
cornell = load_scene("cornell")
reference_file = importlib.resources.files("photonmap.data") / "cornell-256.npy"  # tests/data
mitsuba = np.load(reference_file).astype(np.float64)
mitsuba = mitsuba.reshape(128, 2, 128, 2, 3).mean(axis=(1, 3))   # box filter to 128 x 128

variants = [("the global map alone", dict(mode="photons", gather_rays=0)),
            ("shadow rays + the global map", dict(gather_rays=0)),
            ("shadow rays + final gathering (16 rays)", dict(gather_rays=16))]
renders = {}
for title, options in variants:                           # a loop over three renders
    renders[title] = render(cornell, settings_for(cornell, photons=20_000, spp=8, **options))

# %% tags=["measured"]
for title, result in renders.items():
    print(f"{title}: {sum(result.timings.values()):.1f} s")

# %%
fig, axes = plt.subplots(1, 4, figsize=(16, 4.6))
plots.show_image(axes[0], mitsuba, "Mitsuba 3, 8192 spp (reference)")
for ax, (title, result) in zip(axes[1:], renders.items()):
    plots.show_image(ax, result.image,
                     f"{title}\nrelative MSE {relative_mse(result.image, mitsuba):.4f}")
plt.tight_layout()
plt.show()

# %% [markdown]
# The indirect term alone, brightened, shows the difference: looked up directly, the map's
# low-frequency noise is seen as blotches, an error that more samples per pixel never
# remove. Final gathering averages 16 look-ups spread over the room for every point: the
# blotches turn into fine-grained noise, which more gather rays or more samples per pixel
# reduce, at the price of 16 rays and look-ups per point. What they do not reduce is the
# error of the texels themselves: each texel's irradiance is an estimate from the photons
# that landed on it, and every gather ray reads the same texels; only more photons make
# them better.

# %%
fig, axes = plt.subplots(1, 2, figsize=(10, 5))
for ax, title in zip(axes, list(renders)[1:]):
    plots.show_image(ax, renders[title].components["indirect"], f"indirect term (x4):\n{title}",
                     exposure=4)
plt.tight_layout()
plt.show()

# %% [markdown]
# ## Exercises
#
# 1. **Direct light.** `direct.direct_light` is the shadow-ray term, beyond the slides.
#    Write it yourself: in a folder of your own,
#
#        python -m photonmap assignment direct --out my_direct.py
#
#    writes `photonmap/direct.py` with the bodies of its two functions taken out, marked
#    `# Assignment L6.N` (L6: this lesson). Write them in this order:
#
#    - L6.1 `light_sample_irradiance`: the irradiance a point $y$ sampled on the light
#      sends to $x$, by the solid-angle conversion
#      $d\omega = \cos\theta_y \, dA / |x - y|^2$;
#    - L6.2 `direct_light`: a point sampled on each light for every $x$, one shadow ray
#      each, and the sum
#      $\sum_l (\rho_d / \pi) E_l V$.
#
#        python -m photonmap check direct my_direct.py
#
#    checks each alone (a point light's $I \cos\theta / d^2$, a square light's form
#    factor, the closed sphere's direct light of 1/2, a blocker's shadow). Your
#    instructor runs the same checks with
#    `pytest tests/test_direct.py --impl direct=my_direct.py`; the renderer as a whole is
#    checked by `pytest tests/test_render.py` (the closed sphere, radiance 1, and the
#    Cornell box against Mitsuba's image).
# 2. Render the Cornell box with 200,000 photons and no final gathering. Is it closer to
#    the reference than final gathering with 20,000? Which costs more time?
# 3. Set `gather_rays=4` and `gather_rays=64`. How does the error change, and the time?
# 4. Remove the caustic map from `cornell-spheres` (`caustic_photons=0`): where does the
#    light under the glass sphere go, and which term would have to carry it?
#
# **See also:** `photonmap/render.py`, `photonmap/finalgather.py`,
# `python -m photonmap render cornell-spheres --components`; next lessons: steps 2A and 2B
# on their own, `06a_eye_rays.ipynb` and `06b_specular.ipynb`, then `07_error_vs_time.ipynb`.
