# %% [markdown]
# # Lesson 6b — 2B, specular: mirrors, glass and the branches of an eye ray
#
# The slides, step 2B of the rendering pass:
#
# > *"For each first contact point P use the ray tracer for specular but compute diffuse
# > from the photon map and do away with ambient completely."*
#
# Lesson 6a sent the eye rays to their first hits. Where one meets a mirror or glass, the
# ray tracer goes on: along the mirror direction, and through the glass by Snell's law,
# the light shared between the two by Fresnel's equations. The code of the step is
# `photonmap/specular.py`; the photon pass bends its photons with the same functions
# (step 1B). In this notebook you will learn
#
# 1. the **mirror direction** and **Snell's law**, and where total internal reflection
#    begins;
# 2. how much glass reflects: the **Fresnel** reflectance, with its closed forms at normal
#    incidence and at Brewster's angle;
# 3. the **weights** an eye ray's two branches carry, and why the refracted one takes
#    $1/\eta^2$ (eye rays carry radiance, photons carry flux);
# 4. the **branches** of one eye ray through the glass ball, drawn, and where its weight
#    goes;
# 5. how following **one branch** at random, chosen by its share of the flux, gives the
#    same answer on average as following both;
# 6. what the mirror ball and the glass ball **show**, through the branches.
#
# Beyond the slides: the slides say "use the ray tracer for specular"; the Fresnel split,
# the radiance weights, the choice of one branch past the first bounces and the Russian
# roulette of faint branches are this code's (and Jensen's), said so where they appear.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

from photonmap import load_scene

from photonmap.render import eye_rays
from photonmap import specular as step       # the module under study (exercise 1: your own)
from photonmap.support.trace import RayTracer

rng = np.random.default_rng(62)        # the one seed of this notebook
scene = load_scene("cornell-spheres")
tracer = RayTracer(scene, workers=2)

# %% [markdown]
# ## 1. The mirror direction and Snell's law
#
# A ray travelling along $d$ meets a surface whose unit normal $n$ faces it
# ($d \cdot n < 0$). The mirror keeps the part of $d$ along the surface and turns the part
# along the normal (`reflect`):
#
# $$r = d - 2 (d \cdot n)\, n .$$
#
# Through the surface into a medium of index $n_2$ from one of $n_1$, with
# $\eta = n_2 / n_1$, the ray bends by Snell's law $n_1 \sin\theta_1 = n_2 \sin\theta_2$ and
# stays in the plane of $d$ and $n$ (`refract`):
#
# $$t = \frac{d}{\eta} + \Bigl(\frac{\cos\theta_1}{\eta} - \cos\theta_2\Bigr) n, \qquad
#   \cos\theta_2 = \sqrt{1 - \sin^2\theta_1 / \eta^2} .$$
#
# Leaving glass ($\eta = 1/1.5$), $\sin\theta_2$ would pass 1 beyond the critical angle
# $\theta_c = \arcsin(1/1.5) = 41.8°$: there is no refracted ray, and all the light is
# reflected (total internal reflection). Below, a fan of rays meets the plane $z = 0$ from
# above (air into glass) and from below (glass into air).

# %%
angles = np.radians(np.arange(5, 90, 10))
fig, axes = plt.subplots(1, 2, figsize=(12, 5))
for ax, (eta, title) in zip(axes, ((1.5, "air into glass (eta = 1.5)"),
                                   (1 / 1.5, "glass into air (eta = 1/1.5)"))):
    side = 1.0 if eta > 1 else -1.0                 # the side the rays come from
    direction = np.stack([np.sin(angles), np.zeros_like(angles), -side * np.cos(angles)],
                         axis=1)
    normal = np.tile([0.0, 0.0, side], (len(angles), 1))
    reflected = step.reflect(direction, normal)
    refracted, total = step.refract(direction, normal, np.full(len(angles), eta))
    colours = plt.cm.viridis(np.linspace(0, 1, len(angles)))
    for d, r, t, gone, colour in zip(direction, reflected, refracted, total, colours):
        ax.plot([-d[0], 0], [-d[2], 0], color=colour)                    # incoming
        ax.plot([0, r[0]], [0, r[2]], color=colour, ls=":")              # reflected
        if not gone:
            ax.plot([0, t[0]], [0, t[2]], color=colour, lw=2)            # refracted
    ax.axhline(0, color="k", lw=0.8)
    ax.fill_between([-1.1, 1.1], 0, -1.1 if eta > 1 else 1.1, color="tab:blue", alpha=0.08)
    ax.text(0.8, -1.0 if eta > 1 else 1.0, "glass", color="tab:blue")
    ax.set(xlim=(-1.1, 1.1), ylim=(-1.1, 1.1), aspect="equal",
           title=f"{title}: {np.sum(total)} of {len(angles)} totally reflected")
axes[0].plot([], [], "k", label="incoming (5, 15, ..., 85 degrees)")
axes[0].plot([], [], "k:", label="reflected")
axes[0].plot([], [], "k", lw=2, label="refracted")
axes[0].legend(loc="lower left", fontsize=8)
plt.tight_layout()
plt.show()
print(f"the critical angle of glass, asin(1 / 1.5) = {np.degrees(np.arcsin(1 / 1.5)):.2f} "
      "degrees")

# %% [markdown]
# ## 2. How much glass reflects: Fresnel
#
# Of unpolarised light meeting glass, the fraction $F$ is reflected and $1 - F$ goes
# through (`fresnel_dielectric`):
#
# $$F = \tfrac12 (r_s^2 + r_p^2), \qquad
#   r_s = \frac{\cos\theta_1 - \eta\cos\theta_2}{\cos\theta_1 + \eta\cos\theta_2}, \qquad
#   r_p = \frac{\eta\cos\theta_1 - \cos\theta_2}{\eta\cos\theta_1 + \cos\theta_2},$$
#
# and $F = 1$ past the critical angle. Two closed forms check it: head on, $F =
# ((\eta - 1)/(\eta + 1))^2$, 4% for glass; at Brewster's angle $\tan\theta_B = \eta$ the
# p-polarised part is not reflected at all ($r_p = 0$), so $F = r_s^2 / 2$.

# %%
theta = np.linspace(0.0, np.pi / 2, 901)
fig, ax = plt.subplots(figsize=(8, 4))
for eta, colour, name, offset in ((1.5, "tab:blue", "into glass, eta = 1.5", (8, -14)),
                                  (1 / 1.5, "tab:red", "out of glass, eta = 1/1.5", (-60, 14))):
    ax.plot(np.degrees(theta), step.fresnel_dielectric(np.cos(theta), np.full_like(theta, eta)),
            color=colour, label=name)
    brewster = np.arctan(eta)
    at_brewster = step.fresnel_dielectric(np.cos([brewster]), np.array([eta]))[0]
    ax.plot(np.degrees(brewster), at_brewster, "o", color=colour)
    ax.annotate(f"Brewster {np.degrees(brewster):.1f}°: F = {at_brewster:.4f}",
                (np.degrees(brewster), at_brewster), offset, textcoords="offset points",
                color=colour, fontsize=8)
critical = np.degrees(np.arcsin(1 / 1.5))
ax.axvline(critical, color="tab:red", ls=":", lw=0.8)
ax.text(critical + 1, 0.6, f"critical angle {critical:.1f}°", color="tab:red", fontsize=8)
ax.set(xlabel="angle of incidence [degrees]", ylabel="Fresnel reflectance F", ylim=(0, 1.02),
       title="glass, n = 1.5")
ax.legend(loc="upper left")
plt.tight_layout()
plt.show()
head_on = step.fresnel_dielectric(np.array([1.0]), np.array([1.5]))[0]
print(f"head on: F = {head_on:.6f}, ((1.5 - 1)/(1.5 + 1))^2 = {(0.5 / 2.5) ** 2:.6f}")
r_s = (1 - 1.5**2) / (1 + 1.5**2)
print(f"at Brewster's angle into glass: r_s^2 / 2 = {r_s**2 / 2:.6f}")

# %% [markdown]
# ## 3. The two branches and their weights
#
# A surface with a mirror part $\rho_s$ and a glass part $\rho_t$ turns an eye ray into
# two (`specular_branches`): the reflected ray, which carries the mirror's and the glass's
# reflection, and the refracted ray:
#
# $$w_r = \rho_s + \rho_t F, \qquad w_t = \rho_t\, \frac{1 - F}{\eta^2} .$$
#
# The $1/\eta^2$ is radiance's. An eye ray carries radiance backwards from the camera,
# and radiance is flux per projected area and per solid angle: light that crosses into a
# denser medium is squeezed into a narrower cone, $n_1^2 \cos\theta_1\, d\omega_1 =
# n_2^2 \cos\theta_2\, d\omega_2$ (Snell's law, differentiated), so the radiance of what
# goes through grows by $\eta^2$, and an eye ray that looks into glass sees $1/\eta^2$ of
# the radiance inside. A photon carries flux, which crossing does not
# change: the photon pass (step 1B) takes no such factor. Times $\eta^2$, the refracted
# weight is the refracted share of the flux, so nothing is made or lost:
#
# $$w_r + \eta^2 w_t = \rho_s + \rho_t .$$
#
# An emitter inside glass, seen head on from outside, shows $L_e (1 - F)/n^2$; through a
# slab, in and out again, the $1/\eta^2$ and the $\eta^2$ cancel and it shows $(1 - F)^2$
# of $L_e$ (and a little more, from the light reflected to and fro inside).

# %%
down = np.array([[0.0, 0.0, -1.0]])
outward = np.array([[0.0, 0.0, 1.0]])
glass = (np.zeros((1, 3)), np.ones((1, 3)), np.array([1.5]))       # rho_s, rho_t, n
for name, normal in (("entering glass", outward), ("leaving glass", -outward)):
    _, w_r, _, w_t, eta = step.specular_branches(down, normal, normal, *glass)
    print(f"{name:>15} head on: eta = {eta[0]:.4f}, w_r = {w_r[0, 0]:.4f}, "
          f"w_t = {w_t[0, 0]:.4f}, w_r + eta^2 w_t = {w_r[0, 0] + eta[0]**2 * w_t[0, 0]:.4f}")
_, _, _, w_in, _ = step.specular_branches(down, outward, outward, *glass)
_, _, _, w_out, _ = step.specular_branches(down, -outward, -outward, *glass)
print(f"through a slab: w_t(in) w_t(out) = {w_in[0, 0] * w_out[0, 0]:.4f} = (1 - F)^2 = "
      f"{(1 - head_on) ** 2:.4f}")

# %% [markdown]
# ## 4. The branches of one eye ray through the glass ball
#
# One eye ray through a pixel of the glass ball, followed by `split_rays` bounce after
# bounce: at every hit on the ball it becomes a reflected and a refracted ray, each with
# its weight times the eye ray's. A sphere keeps every branch in the plane of the eye ray
# and the ball's centre, so the tree can be drawn flat: below, in that plane, each branch
# as a line whose width and darkness grow with its weight, and the weight of each branch
# that leaves the ball written beside it. Branches lighter than
# `ROULETTE_WEIGHT` = 0.01 play Russian roulette (beyond the slides): they go on with
# probability $w / 0.01$, their weight divided by it, so on average nothing is lost. So
# that the drawing shows every branch, the eye ray starts here with weight 1000 (none of
# its branches to the sixth bounce is then light enough for the roulette), and the
# weights are shown divided by 1000.

# %%
centre = np.array([0.45, -0.7, 0.32])            # the glass ball (scenes/cornell-spheres.toml)
radius = 0.3
eye = scene.camera.position
towards = (centre - eye) / np.linalg.norm(centre - eye)
across = np.cross(towards, [1.0, 0.0, 0.0])
across /= np.linalg.norm(across)                 # in the plane, square to the ray to the centre
aim = centre + 0.55 * radius * across            # the eye ray passes 0.55 radii off centre
origin = eye[None, :]
direction = ((aim - eye) / np.linalg.norm(aim - eye))[None, :]
start = 1000.0
weight = np.full((1, 3), start)
segments = []              # (start, end, weight, depth, ends on the ball) of every branch
leaving = []                     # (depth, weight, where) of the branches that leave the ball
for depth in range(7):
    hits = tracer.intersect(origin, direction)
    end = np.where(hits.hit[:, None], hits.position, origin + 3.0 * direction)
    on_glass = hits.hit & (scene.transmission[hits.material].max(axis=1) > 0)
    segments += [(o, e, w[0] / start, depth, inside) for o, e, w, inside in
                 zip(origin, end, weight, on_glass)]
    leaving += [(depth, w[0] / start, "the room" if hit else "the open front, and away")
                for w, hit in zip(weight[~on_glass], hits.hit[~on_glass])]
    if not np.any(on_glass):
        break
    keep = np.flatnonzero(on_glass)
    origin, direction, weight, _ = step.split_rays(scene, tracer, hits.select(keep),
                                                   direction[keep], weight[keep], rng=rng)

fig, ax = plt.subplots(figsize=(8, 8))
ax.add_patch(plt.Circle((0, 0), radius, color="tab:blue", alpha=0.12))
for start_point, end, w, depth, inside in segments:
    a = np.array([(start_point - centre) @ towards, (start_point - centre) @ across])
    b = np.array([(end - centre) @ towards, (end - centre) @ across])
    ax.plot([a[0], b[0]], [a[1], b[1]], color=plt.cm.plasma(depth / 7),
            lw=0.6 + 3.0 * np.sqrt(w), alpha=0.35 + 0.65 * np.sqrt(w))
    if depth > 0 and not inside:                 # a branch that leaves the ball: its weight
        tip = a + np.clip(0.45 / np.linalg.norm(b - a), 0, 1) * (b - a)
        ax.annotate(f"{w:.4f}", tip, fontsize=9, color=plt.cm.plasma(depth / 7))
for depth in sorted({segment[3] for segment in segments}):
    ax.plot([], [], color=plt.cm.plasma(depth / 7), label=f"after {depth} hits on the ball")
ax.set(xlim=(-0.9, 0.9), ylim=(-0.9, 0.9), aspect="equal",
       xlabel="along the line from the eye to the ball's centre [m]",
       ylabel="across it, in the plane of the branches [m]",
       title="the branches of one eye ray through the glass ball (n = 1.5)")
ax.legend(loc="lower left", fontsize=8)
plt.show()

reached = np.array([w for _, w, _ in leaving])
print(f"{len(segments)} branches, {len(leaving)} of which leave the ball, carrying "
      f"{reached.sum():.4f} of the eye ray's weight in all:")
for depth, w, where in leaving:
    print(f"  leaving at its hit {depth} on the ball, to {where}: weight {w:.5f}")

# %% [markdown]
# Clear glass absorbs nothing, so the weights of the rays that leave the ball add up to 1
# (up to the little still inside after the sixth bounce): about 4% is reflected at the
# front, most goes straight through, in at the front and out at the back, and the rest
# leaves after internal reflections; one of those goes back out of the box's open front.
#
# ## 5. One branch at random, by its share of the flux
#
# Splitting at every bounce doubles the rays each time. The renderer splits at the first
# `SPLIT_DEPTH` = 3 bounces and, deeper, follows one branch (`choose_one_branch`, beyond
# the slides; `one_branch_rays` then starts it off the surface): the reflected one with
# probability
#
# $$P_r = \frac{\max(w_r)}{\max(w_r) + \max(\eta^2 w_t)},$$
#
# the branches' shares of the flux (`choose_branch`), the refracted one otherwise, and the
# weight of the one taken divided by its probability. Its mean is then the sum of both,
# $P_r \cdot w_r / P_r + (1 - P_r) \cdot w_t / (1 - P_r) = w_r + w_t$: the estimate stays
# unbiased. Below, 20,000 eye rays along the same path, each followed by one branch at
# every bounce, and the weight they bring to the room (not out of the open front), on
# average, against the split tree's.

# %%
n = 20_000
origin = np.tile(eye, (n, 1))
direction = np.tile(((aim - eye) / np.linalg.norm(aim - eye)), (n, 1))
weight = np.ones((n, 3))
brought = np.zeros(n)
ray = np.arange(n)                                # the eye ray each branch belongs to
for depth in range(7):
    hits = tracer.intersect(origin, direction)
    on_glass = hits.hit & (scene.transmission[hits.material].max(axis=1) > 0)
    in_room = hits.hit & ~on_glass
    np.add.at(brought, ray[in_room], weight[in_room, 0])
    keep = np.flatnonzero(on_glass)
    origin, direction, weight, parent = step.one_branch_rays(
        scene, tracer, hits.select(keep), direction[keep], weight[keep], rng=rng)
    ray = ray[keep][parent]
split_room = sum(w for _, w, where in leaving if where == "the room")
print(f"the renderer splits at the first SPLIT_DEPTH = {step.SPLIT_DEPTH} bounces")
standard_error = brought.std() / np.sqrt(n)
print(f"split tree:      {split_room:.4f} of the weight reaches the room")
print(f"one branch each: {brought.mean():.4f} +- {standard_error:.4f} (one standard error); "
      f"single rays bring {np.unique(np.round(brought, 6))}")

count = np.arange(1, n + 1)
running = np.cumsum(brought) / count
fig, ax = plt.subplots(figsize=(8, 3.4))
ax.plot(count, running, color="tab:orange", label="mean of the first N one-branch rays")
ax.fill_between(count, running - brought.std() / np.sqrt(count),
                running + brought.std() / np.sqrt(count), color="tab:orange", alpha=0.2,
                label="one standard error")
ax.axhline(split_room, color="k", lw=0.8, label="the split tree")
ax.set(xscale="log", xlabel="eye rays N", ylabel="weight brought to the room",
       ylim=(0.85, 1.02), title="following one branch: unbiased")
ax.legend(loc="lower right")
plt.tight_layout()
plt.show()

# %% [markdown]
# Chosen by its share of the flux, a branch's weight divided by its probability is
# $\rho_t F / F$ or $\rho_t (1 - F) \eta^{-2} / (1 - F)$: through clear glass, in and out,
# every ray brings exactly 1 or nothing, and the estimate's only noise is where each ray
# ends up. Chosen by the radiance weights instead, the $1/\eta^2$ would make the ray that
# leaves glass rarer and heavier at every bounce (exercise 3).

# %% [markdown]
# ## 6. What the mirror and the glass show
#
# Following the branches of every eye ray of a 96 x 96 image, to the diffuse surfaces and
# the light they reach, shows what the mirror ball reflects and what the glass ball
# refracts. Below, each pixel's reflectance of what it reaches (the light in yellow) times
# the weights on the way, averaged over 4 samples per pixel, up to 6 bounces. The mirror
# ball shows the red and the green wall, the light, and, black, the open front of the box
# behind the camera; the glass ball shows the room behind it turned around, the green
# wall on its left. In the renderer, the diffuse estimate of step 2C is added where this
# image shows a diffuse surface (lesson 6).

# %%
camera = scene.camera.resized(96, 96)
spp = 4
pixel = np.repeat(np.arange(96 * 96), spp)
origin, direction = eye_rays(camera, pixel, rng.random((len(pixel), 2)))    # step 2A
weight = np.ones((len(pixel), 3))
seen = np.zeros((len(pixel), 3))
sample = np.arange(len(pixel))
lamp_colour = np.array([1.0, 0.85, 0.0])
for depth in range(7):
    hits = tracer.intersect(origin, direction)
    hit = np.flatnonzero(hits.hit)
    m = hits.material[hit]
    colour = np.where(scene.emission[m].max(axis=1, keepdims=True) > 0, lamp_colour,
                      scene.diffuse[m])
    np.add.at(seen, sample[hit], weight[hit] * colour)
    if depth == 6:
        break
    origin, direction, weight, parent = step.split_rays(scene, tracer, hits.select(hit),
                                                        direction[hit], weight[hit], rng=rng)
    sample = sample[hit][parent]
image = seen.reshape(96, 96, spp, 3).mean(axis=2)

fig, axes = plt.subplots(1, 2, figsize=(11, 5.4))
axes[0].imshow(np.clip(image, 0, 1), interpolation="nearest")
axes[0].set_title("through mirrors and glass: what each pixel reaches")
axes[1].imshow(np.clip(image[58:90, 20:80], 0, 1), interpolation="nearest")
axes[1].set_title("the two balls, enlarged")
for ax in axes:
    ax.set_xticks([])
    ax.set_yticks([])
plt.tight_layout()
plt.show()

# %% [markdown]
# ## Exercises
#
# 1. **Write the step.** In a folder of your own,
#
#        python -m photonmap assignment specular --out my_specular.py
#
#    writes `photonmap/specular.py` with the bodies of its physics taken out, each marked
#    `# Assignment 2B.N` in the code (the smooth-normal handling, `mirror_direction` and
#    `dielectric_interface`, and the Russian roulette are handed out written). Write them
#    in this order, and check each as soon as it is written:
#
#    - 2B.1 `reflect`: the mirror direction $r = d - 2 (d \cdot n) n$ (section 1);
#    - 2B.2 `refract`: Snell's law, and total internal reflection past the critical
#      angle (section 1);
#    - 2B.3 `fresnel_dielectric`: $F = (r_s^2 + r_p^2)/2$, 1 past the critical angle
#      (section 2);
#    - 2B.4 `specular_branches`: the weights $w_r = \rho_s + \rho_t F$ and
#      $w_t = \rho_t (1 - F)/\eta^2$ (section 3);
#    - 2B.5 `choose_branch`: one branch, by its share of the flux (section 5);
#    - 2B.6 `split_rays`: both branches of every hit on a mirror or glass (section 4);
#    - 2B.7 `choose_one_branch`: one branch of every hit, its weight divided by its
#      probability (section 5).
#
#        python -m photonmap check specular my_specular.py
#
#    checks each function alone, with the reference standing in for the others, and
#    prints a line for each: passed, FAILED with the first property that failed, or not
#    written yet (`lessons/README.md` tells the whole walk). When all pass, load your
#    module in the first code cell
#    (`step = photonmap.teach.assignment.load_module_file("my_specular.py")`, after
#    `import photonmap.teach.assignment`) and run this notebook again: the figures must
#    not change in character. Your instructor runs the same checks with
#    `pytest tests/test_specular.py --impl specular=my_specular.py`.
# 2. Give the glass ball an index of 2.4 (diamond) in a copy of the scene. How much more
#    of the eye ray's weight leaves after internal reflections (section 4)?
# 3. Choose the branch by the radiance weights, $P_r = w_r / (w_r + w_t)$, in section 5.
#    Is the mean still right? What happens to the largest weight a single ray brings, for
#    an eye ray leaving glass of $n = 4$ (where $1/\eta^2 = 16$)?
# 4. Why does the photon pass (step 1B) choose between reflection and refraction with
#    probability $F$ and keep the photon's power as it is, while an eye ray's refracted
#    branch takes $1/\eta^2$?
#
# **See also:** `photonmap/specular.py`, `photonmap/scatter.py` (the same optics for
# photons), `tests/test_specular.py`; next lesson: `07_error_vs_time.ipynb`.
