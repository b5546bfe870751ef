# %% [markdown]
# # Lesson 7 — Error against run time: bias and variance (beyond the slides)
#
# The slides call photon mapping
#
# > *"a great example of Monte Carlo integration, in which a difficult integral (the
# > lighting equation) is simulated by randomly sampling values from within the
# > integral's domain until enough samples average out to about the right answer."*
#
# How close is "about", and after how many seconds? Photon mapping trades noise for bias:
# every method of this course gives a wrong image, and the question is how wrong, for how
# many seconds. `photonmap.measure.converge` measures it: each method runs at doubling effort
# (more photons, more passes, more samples) and every image is compared with a reference,
# here Mitsuba 3's path-traced Cornell box at 8192 samples per pixel (`tests/data/`). In
# this notebook you will learn
#
# 1. how the error of each method falls with **run time**, on a log-log plot, and why an
#    unbiased method falls as $1/t$;
# 2. how the error splits into **bias** (what no number of seeds removes) and **variance**
#    (what averaging seeds removes), and which methods have which;
# 3. why progressive photon mapping is **consistent** (its bias goes to zero) where a
#    photon map of fixed $k$ is not.
#
# The settings are small (64 x 64 pixels, a few seconds per method), so that the notebook
# runs in well under a minute: `python -m photonmap converge cornell` runs the full
# comparison, with the CSV and the plot written to `converge/`.

# %%
# %matplotlib inline
from dataclasses import replace

import matplotlib.pyplot as plt
import numpy as np

from photonmap import load_scene
from photonmap.measure import converge as comparison
from photonmap.measure import report

# converge seeds its runs itself (seeds 1, 2, ...: the same for every method), so this
# notebook draws no random number of its own.
cornell = load_scene("cornell")
# The photon methods render with the scene's [render] defaults; for the lesson, fewer
# samples per pixel (16, of which 2 look up the map) and no final gathering
lesson_cornell = replace(cornell, render={**cornell.render, "spp": 16, "gather_spp": 2,
                                          "gather_rays": 0})
print(f"scene defaults: {cornell.render}\nfor the lesson: {lesson_cornell.render}")

# %% [markdown]
# ## 1. The error, and how it splits
#
# The error of an image $x$ against the reference is the relative MSE, each pixel and
# channel weighted by $w = 1 / (\mathrm{ref}^2 + 0.01)$ so that dark and bright parts
# count alike:
#
# $$\mathrm{relMSE} = \overline{w\,(x - \mathrm{ref})^2}
#   = \underbrace{\overline{w\,(E[x] - \mathrm{ref})^2}}_{\text{bias}^2}
#   + \underbrace{\overline{w\,\mathrm{Var}[x]}}_{\text{variance}} .$$
#
# With $S$ runs of different seeds, the variance is estimated from their spread and the
# bias from their mean (less the part of the variance left in the mean):
# $\mathrm{bias}^2 \approx \overline{w(\bar x - \mathrm{ref})^2} - \mathrm{variance}/S$.
#
# Four methods, two seeds, each method for a few seconds a seed (five for the photon-count
# methods, whose steps are whole renders, three for the others):
#
# - **photons**: the global map looked at directly (lesson 6, `mode="photons"`), at
#   $31{,}250 \times 4^i$ photons;
# - **jensen**: Jensen's render (shadow rays for direct light, the global map for the
#   indirect light; final gathering is left out here to keep the lesson fast), at
#   $31{,}250 \times 4^i$ photons;
# - **ppm**: stochastic progressive photon mapping (`photonmap.measure.progressive`): pass after
#   pass of 20,000 photons, each pixel's radius shrinking as
#   $r_{i+1}^2 = r_i^2 \, (n_i + \alpha m_i)/(n_i + m_i)$ with $\alpha = 2/3$;
# - **path**: the reference path tracer (`photonmap.measure.reference`), at $2^i$ samples per pixel.

# %% tags=["measured"]
settings = comparison.ConvergeSettings(methods=("photons", "jensen", "ppm", "path"),
                                       seconds=3.0, seeds=2, width=64, height=64,
                                       workers=2, ppm_photons=20_000)
# The photon-count methods take bigger steps (each a whole render, with 4x the photons):
# 5 s for them
photon_methods = replace(settings, methods=("photons", "jensen"), seconds=5.0)
progressive_methods = replace(settings, methods=("ppm", "path"))
measurements = []
for part in (photon_methods, progressive_methods):       # two runs of the comparison
    measurements += comparison.converge(lesson_cornell, part, say=print)[0]

# %% [markdown]
# ## 2. The converge plot
#
# The relative MSE against the seconds of one run, both on log scales. An unbiased method
# whose effort grows linearly with time has a variance that falls as $1/t$: a straight line
# of slope $-1$ (dotted). A method with a part of its error that more time does not reduce
# (a bias, or, with a fixed $k$, the noise of $k$ photons) has a line that bends and
# flattens when that part is all that is left.

# %% tags=["measured"]
rows = {method: [row for row in measurements if row.method == method]
        for method in settings.methods}
colours = dict(zip(settings.methods, ("tab:orange", "tab:red", "tab:green", "tab:blue")))

fig, ax = plt.subplots(figsize=(8.5, 5))
for method, method_rows in rows.items():
    seconds = [row.seconds for row in method_rows]
    ax.loglog(seconds, [row.relative_mse for row in method_rows], "o-",
              color=colours[method], label=report.LABELS[method])
first = rows["path"][0]
t = np.array([first.seconds, max(row.seconds for row in measurements)])
ax.loglog(t, first.relative_mse * first.seconds / t, "k:", lw=1, label="1/t")
ax.set(xlabel="seconds (wall time of one run, 2 shared cores)", ylabel="relative MSE",
       title="Cornell box, 64 x 64: error against run time")
ax.grid(True, which="both", alpha=0.3)
ax.legend(fontsize="small")
plt.show()

# %% [markdown]
# ## 3. Bias against variance
#
# The same runs, each method on its own: the variance (solid) and the bias squared
# (dashed) against time.
#
# - The **path tracer**'s error is variance, falling as $1/t$; its measured bias is only
#   the noise of two seeds and of the reference. Its seconds include its set-up (starting
#   its worker processes, each of which imports SciPy's Sobol sampler), which at these tiny
#   settings is most of its first reading: on a busy machine it gets only a point or two
#   here (`converge cornell` draws the whole line).
# - A photon map read with a fixed $k$ (**photons**, and the indirect part of **jensen**)
#   has the noise of $k$ photons whatever their number: its variance stays flat as the
#   photons quadruple, while its bias falls as the sphere shrinks ($r^2 \propto k/N$,
#   lesson 4). Jensen's render takes the direct light from shadow rays and only the
#   indirect light from the map, so both are smaller. (On a busy machine the lesson's
#   budget leaves these methods one step or two; `converge cornell` shows more.)
# - **Progressive photon mapping** shrinks its radius pass by pass and adds up every
#   pass's photons: its variance falls as the passes add up and its bias as the radius
#   shrinks, so the method is consistent. The bias falls slowly, though: with
#   $\alpha = 2/3$ the radius shrinks as $P^{-1/6}$ after $P$ passes, and the bias left is
#   the light blurred over that radius where it changes abruptly: at the image's edges,
#   the light's rim and where surfaces meet or end.
#   What a measured bias² keeps besides, whatever the method, is the reference's own
#   noise and any difference between the scene the reference was rendered from and ours.
#   `benchmarks/ppm_bias.py` separates the three at full size (its table is in
#   `docs/error-vs-time.md`): away from the edges the bias is gone after a few passes;
#   at the edges it falls more slowly than the radius, for a reason not yet known.

# %% tags=["measured"]
fig, axes = plt.subplots(1, len(rows), figsize=(15, 3.8), sharex=True, sharey=True)
longest = max(row.seconds for row in measurements)
for ax, (method, method_rows) in zip(axes, rows.items()):
    seconds = np.array([row.seconds for row in method_rows])
    variance = np.array([row.variance for row in method_rows])
    bias2 = np.array([row.bias2 for row in method_rows])
    ax.loglog(seconds, variance, "o-", color=colours[method], label="variance")
    shown = bias2 > 0                                   # log axes: a zero bias is off the plot
    ax.loglog(seconds[shown], bias2[shown], "s--", color=colours[method], alpha=0.7,
              label="bias²")
    ax.set(xlabel="seconds", title=method, xlim=(0.03, 2 * longest))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize="small")
axes[0].set_ylabel("relative MSE units")
plt.suptitle("where the error comes from: variance (averaging removes it) and bias² "
             "(it does not)", y=1.02)
plt.tight_layout()
plt.show()

best = min(measurements, key=lambda row: row.relative_mse)
print(f"the least error here: {best.method} at {best.setting}, relative MSE "
      f"{best.relative_mse:.4f} in {best.seconds:.1f} s")

# %% [markdown]
# (These are times of the machine that last ran this notebook, shared with other work, at
# tiny settings; the slopes and the shape of each curve matter more than where the curves
# cross. A photon's cost does not depend on the number of pixels, which favours the photon
# methods at full size; but with a longer budget the methods of fixed $k$ level off at the
# noise of their $k$ photons, while the path tracer's error keeps falling as $1/t$: given
# time enough, it catches up with them. Exercise 1 asks when.)
#
# ## Exercises
#
# 1. Run the full comparison, `python -m photonmap converge cornell --seconds 60`, and read
#    its plot. At what time does Jensen's render stop being better than the path tracer?
#    The renderer is checked against the same Mitsuba image by
#
#        pytest tests/test_render.py -k mitsuba
#
#    which must still pass after any change you make to the renderer.
# 2. Set $\alpha = 1$ (`fixed-radius` in `converge`): the radius no longer shrinks. Does
#    its bias still fall? Why is $\alpha < 1$ needed for consistency?
# 3. The photon methods take 4 times the photons at every step. Why does the directly
#    viewed map's error fall more slowly than $1/t$, even when its variance dominates?
# 4. With three seeds instead of two, which of the two estimates (bias² or variance)
#    becomes more trustworthy, and why does the bias estimate subtract variance/S?
#
# **See also:** `photonmap/measure/converge.py`, `photonmap/measure/progressive.py`,
# `photonmap/measure/reference.py`; the lessons before: `04_gather.ipynb` (bias and variance of one
# estimate), `06_render.ipynb`.
