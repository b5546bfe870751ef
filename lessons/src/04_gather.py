# %% [markdown]
# # Lesson 4 — 2C, gather: the radiance estimate
#
# The slides, step 2C of the rendering pass:
#
# > *"Compute radiant illumination by summing the contribution along the eye ray of all
# > photons within a sphere of radius r of P."*
#
# Each photon's contribution is its power, weighted by the BRDF; the sum is divided by the
# area of the disc the sphere cuts from the surface, $\pi r^2$ (Jensen's radiance
# estimate):
#
# $$L_r(x, \omega) \approx \frac{1}{\pi r^2} \sum_{p=1}^{k} f_r(x, \omega_p, \omega)\,
#   \Delta\Phi_p, \qquad\text{and for a diffuse surface}\qquad
#   L_r = \frac{\rho_d}{\pi} E, \quad E(x) \approx \frac{1}{\pi r^2}\sum_{p=1}^{k} \Delta\Phi_p .$$
#
# The step that turns a photon map into light (`photonmap/gather.py`). Beyond the slides:
# the sphere is the one of the $k$ nearest photons (sections 1 and 2), the filters
# (section 3), the normal test (section 4), and the sliders of section 5. In this notebook
# you will learn
#
# 1. what the **sphere of radius $r$** around a point holds, when it is the sphere of the
#    $k$ nearest photons;
# 2. how the choice of $k$ trades **noise** (few photons) for **blur** (a large sphere),
#    measured as variance and bias against the exact answer;
# 3. what the **box** and **cone** filters do at a shadow's edge;
# 4. why a photon must **face the same way** as the surface: the leak at a corner, with and
#    without the normal test;
# 5. how the four settings act together, with a slider for each.
#
# To know the exact answer we use only the *direct* photons (0 bounces): the irradiance
# they estimate is the direct irradiance, which shadow rays to the light compute without
# photons at all.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

from photonmap import RenderSettings, emit, load_scene, scatter, store
from photonmap import gather           # the module under study (exercise 1: your own)
from photonmap.direct import direct_light
from photonmap.support.trace import RayTracer
from photonmap.teach import widgets

rng = np.random.default_rng(5)         # the one seed of this notebook
cornell = load_scene("cornell")
tracer = RayTracer(cornell, workers=2)


def direct_photon_map(count):
    """A map of the photons straight from the light (one bounce: their first hit)."""
    photons = emit.emit_photons(cornell, count, rng=rng)
    records, _ = scatter.trace_photons(cornell, tracer, photons, rng=rng, max_bounces=1)
    return store.PhotonMap.from_records(records)


def first_hits(origin, direction):
    """Where rays from ``origin`` (n, 3) along ``direction`` (3,) first hit the box."""
    return tracer.intersect(origin, np.tile(direction, (len(origin), 1)))


def floor_points(x, z):
    """Points on the floor (y = -1) below (x, z), as hits of the ray tracer."""
    return first_hits(np.stack([x, np.full_like(x, -0.9), z], axis=1), [0.0, -1.0, 0.0])


def exact_direct_irradiance(hits, normal, samples=1024):
    """E(x) [W/m^2] on the surface of unit ``normal`` (3,) by shadow rays to the light:
    the mean of ``samples`` light samples per point.

    ``direct_light`` returns (rho_d / pi) * E for one sample; rho_d = pi gives E.
    """
    many = hits.select(np.repeat(np.arange(len(hits)), samples))
    normals = np.tile(normal, (len(many), 1))
    E = direct_light(cornell, tracer, many.position, normals, normals,
                     np.full((len(many), 3), np.pi), rng=rng)
    return E.reshape(len(hits), samples, 3).mean(axis=1)


photon_map = direct_photon_map(100_000)
up = np.array([0.0, 1.0, 0.0])
print(f"{len(photon_map):,} direct photons in the map")

# %% [markdown]
# ## 1. The sphere around a point
#
# `gather.irradiance_estimate` asks the kd-tree for the $k$ nearest photons of each query
# point; $r$ is the distance to the $k$-th (no more than `max_radius`), and the photons'
# power over the disc's area $\pi r^2$ is the irradiance. Here is one point on the floor,
# seen from above, with the spheres of $k = 20$ and $k = 200$ photons.

# %%
point = floor_points(np.array([0.3]), np.array([-0.45]))
exact = exact_direct_irradiance(point, up, samples=8192)[0]
near = photon_map.tree.query_ball_point(point.position[0], 0.4)
near_xz = photon_map.position[near][:, [0, 2]]

fig, axes = plt.subplots(1, 2, figsize=(11, 5))
for ax, k in zip(axes, (20, 200)):
    E, radius = gather.irradiance_estimate(photon_map, point.position, up[None, :], k=k,
                                           max_radius=1.0)
    _, inside = photon_map.tree.query(point.position, k=k)
    ax.scatter(near_xz[:, 0], near_xz[:, 1], s=3, color="0.7", label="photons")
    ax.scatter(*photon_map.position[inside[0]][:, [0, 2]].T, s=6, color="tab:orange",
               label=f"the k = {k} nearest")
    ax.add_patch(plt.Circle(point.position[0, [0, 2]], radius[0], fill=False, lw=1.5))
    ax.plot(*point.position[0, [0, 2]], "k+", markersize=12)
    ax.set(xlim=point.position[0, 0] + np.array([-0.3, 0.3]),
           ylim=point.position[0, 2] + np.array([-0.3, 0.3]), aspect="equal",
           xlabel="x [m]", ylabel="z [m]",
           title=f"k = {k}: r = {radius[0] * 100:.1f} cm, E = {E[0, 0]:.2f} W/m² (red)\n"
                 f"exact (shadow rays): {exact[0]:.2f} W/m²")
    ax.legend(loc="upper right", fontsize="small")
plt.tight_layout()
plt.show()

# %% [markdown]
# ## 2. Noise giving way to blur
#
# Along a line across the floor, in front of the small box, the direct light falls into the
# box's shadow and comes back out. A small $k$ gives a small sphere: sharp, but noisy. The
# sphere always ends at the $k$-th photon; what is random is the radius $r$ it takes to
# reach it, so the estimate $(k-1)\,\Delta\Phi / (\pi r^2)$ (the $k - 1$ photons within
# the sphere: the $k$-th lies on it) varies from point to point and from one map to the
# next (its relative standard deviation is about $1/\sqrt{k}$). A large $k$ gives a
# large sphere: smooth, but it averages the light over a disc that reaches into the shadow
# and out of it: blur, a **bias**. Averaging more maps of the same size does not remove
# it; only a smaller sphere does.

# %%
x = np.linspace(-0.95, 0.95, 300)
line = floor_points(x, np.full_like(x, 0.8))
exact_line = exact_direct_irradiance(line, up)[:, 0]       # red channel [W/m^2]
normals = np.tile(up, (len(x), 1))

fig, ax = plt.subplots(figsize=(11, 4.5))
for k, colour in zip((10, 50, 300, 2000), ("tab:blue", "tab:green", "tab:orange", "tab:red")):
    E, _ = gather.irradiance_estimate(photon_map, line.position, normals, k=k, max_radius=1.0)
    ax.plot(x, E[:, 0], color=colour, lw=1, label=f"k = {k}")
ax.plot(x, exact_line, "k", lw=2, label="exact (shadow rays)")
ax.set(xlabel="x [m] along the floor at z = 0.8 m", ylabel="irradiance E, red [W/m²]",
       title=f"the photon estimate along a line through the small box's shadow "
             f"({len(photon_map):,} direct photons)")
ax.legend(ncol=5)
plt.show()

# %% [markdown]
# The trade, measured. Over six independent photon maps, at every point of the line, the
# estimate's **variance** (across the maps) and its **bias** (the maps' mean minus the
# exact value) add up to the mean squared error:
#
# $$\mathrm{MSE} = \mathrm{bias}^2 + \mathrm{variance}.$$
#
# The mean of six maps still holds a sixth of their variance, which is taken off, as lesson
# 7 does: $\mathrm{bias}^2 \approx \overline{(\bar E - E)^2} - \mathrm{variance}/6$.
#
# Variance falls like $1/k$. Bias² grows with $k$ where the sphere grows into the shadow.
# Why the $k$-th photon is left out of the sum: for photons spread at random (a Poisson
# process of density $\lambda$) the mean of $(k-1) / (\pi r^2)$ is $\lambda$, where
# $k / (\pi r^2)$, Jensen's estimate with the $k$-th photon counted, reads
# $\lambda\,k/(k-1)$: 11% too high at $k = 10$. The best $k$ is the one of the least mean
# squared error; it need not be where the two curves cross (both are printed below the
# plot).

# %%
maps = [direct_photon_map(100_000) for _ in range(6)]      # six independent maps
ks = np.unique(np.geomspace(5, 3000, 12).astype(int))
bias2, variance = [], []
for k in ks:                                               # a loop over 12 values of k
    E = np.stack([gather.irradiance_estimate(m, line.position, normals, k=int(k),
                                             max_radius=1.0)[0][:, 0] for m in maps])
    variance.append(np.mean(E.var(axis=0, ddof=1)))
    bias2.append(np.mean((E.mean(axis=0) - exact_line) ** 2) - variance[-1] / len(maps))
bias2, variance = np.array(bias2), np.array(variance)

fig, ax = plt.subplots(figsize=(8, 4.5))
ax.loglog(ks, variance, "o-", label="variance (noise)")
ax.loglog(ks, bias2, "s-", label="bias² (blur)")
ax.loglog(ks, variance + bias2, "k^-", label="mean squared error")
ax.set(xlabel="photons per estimate k", ylabel="squared error [(W/m²)²]",
       title="noise against blur along the line (6 maps of 100,000 photons)")
ax.grid(True, which="both", alpha=0.3)
ax.legend()
plt.show()
crossed = np.flatnonzero((bias2[1:] > variance[1:]) & (bias2[:-1] <= variance[:-1]))
print(f"least mean squared error at k = {ks[np.argmin(variance + bias2)]}; bias² passes "
      f"the variance between k = {ks[crossed[0]]} and k = {ks[crossed[0] + 1]}")

# %% [markdown]
# ## 3. Box and cone filters
#
# The box filter counts every photon in the sphere the same. A **cone** filter weights a
# photon at distance $d_p$ by $w_p = 1 - d_p / (k_c r)$ (Jensen's cone filter, $k_c = 1$)
# and normalises by $1 - 2/(3 k_c)$, so that a uniform density gives the same estimate:
#
# $$E(x) \approx \frac{\sum_p w_p \, \Delta\Phi_p}{(1 - \frac{2}{3k_c})\, \pi r^2}.$$
#
# Photons near $x$ count more, which sharpens edges a little at the same $k$. A Gaussian
# filter
# (Jensen's, with his $\beta = 1.953$ and, in place of his $\alpha = 0.918$, the
# $\alpha = 1.7283$ that makes its weights integrate to $\pi r^2$ too) does the same with
# a smoother weight. Left: the weights against
# $d/r$; right: the estimates at the shadow's edge, with a large $k$ where blur is the
# problem, and below the plots each filter's root mean squared error over that stretch.

# %%
d = np.linspace(0, 1, 200)[None, :]
fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.2), width_ratios=(1, 2))
k = 1000
edge = (x > -0.2) & (x < 0.95)
edge_error = {}
for kind, colour in zip(gather.FILTERS, ("tab:blue", "tab:orange", "tab:green")):
    left.plot(d[0], gather.filter_weights(d, np.ones((1, 1)), kind)[0], color=colour,
              label=kind)
    E, _ = gather.irradiance_estimate(photon_map, line.position, normals, k=k,
                                      max_radius=1.0, filter=kind)
    right.plot(x[edge], E[edge, 0], color=colour, label=f"{kind}, k = {k}")
    edge_error[kind] = np.sqrt(np.mean((E[edge, 0] - exact_line[edge]) ** 2))
right.plot(x[edge], exact_line[edge], "k", lw=2, label="exact")
left.set(xlabel="d / r, the photon's distance over the radius", ylabel="weight w",
         title="filter weights (each integrates to πr²)")
left.legend()
right.set(xlabel="x [m] along the floor at z = 0.8 m", ylabel="irradiance E, red [W/m²]",
          title="at the shadow's edge the cone and Gaussian blur a little less")
right.legend()
plt.tight_layout()
plt.show()
print("root mean squared error over the stretch shown: "
      + ", ".join(f"{kind} {error:.4f}" for kind, error in edge_error.items()) + " W/m²")

# %% [markdown]
# ## 4. The leak at a corner, and the normal test
#
# Take points on the red wall, going down to where it meets the floor. Near the corner the
# sphere around a wall point also holds photons on the floor, which faces the light and
# holds many more of them. They lit the floor, not the wall; counting them makes the wall
# too bright near the corner: light **leaks** around the corner (and through thin walls,
# in the same way). The normal test counts a photon only if its surface normal agrees with
# the query point's, $n_p \cdot n \ge$ `normal_cos` (0.9 by default); `normal_cos=-1`
# turns it off.
#
# With the test, the estimate right at the corner is about half the exact value instead
# (the ratio is printed below the plots): half of the disc $\pi r^2$ lies below the floor,
# where no wall photon can be. This is the edge bias of any straight edge (lesson 8
# measures it), which the slides do not mention.

# %%
y_corner = np.linspace(-0.999, -0.5, 120)
wall = first_hits(np.stack([np.full_like(y_corner, -0.9), y_corner,
                            np.full_like(y_corner, 0.8)], axis=1), [-1.0, 0.0, 0.0])
into_room = np.array([1.0, 0.0, 0.0])                      # the red wall's normal
exact_wall = exact_direct_irradiance(wall, into_room)[:, 0]
wall_normals = np.tile(into_room, (len(y_corner), 1))
k = 200
with_test, radius = gather.irradiance_estimate(photon_map, wall.position, wall_normals,
                                               k=k, max_radius=1.0)
without_test, _ = gather.irradiance_estimate(photon_map, wall.position, wall_normals,
                                             k=k, max_radius=1.0, normal_cos=-1.0)

fig, (left, right) = plt.subplots(1, 2, figsize=(12, 4.6), width_ratios=(1, 1.4))
side = np.flatnonzero((np.abs(photon_map.position[:, 2] - 0.8) < 0.03)
                      & (photon_map.position[:, 0] < -0.6) & (photon_map.position[:, 1] < -0.6))
on_wall = photon_map.normal[side, 0] > 0.5
left.scatter(photon_map.position[side[~on_wall], 0], photon_map.position[side[~on_wall], 1],
             s=5, color="tab:gray", label="floor photons")
left.scatter(photon_map.position[side[on_wall], 0], photon_map.position[side[on_wall], 1],
             s=5, color="tab:red", label="red-wall photons")
shown = 20                                                 # a wall point near the corner
left.add_patch(plt.Circle(wall.position[shown, [0, 1]], radius[shown], fill=False, lw=1.5))
left.plot(*wall.position[shown, [0, 1]], "k+", markersize=12)
left.set(xlim=(-1.02, -0.72), ylim=(-1.02, -0.72), aspect="equal", xlabel="x [m]",
         ylabel="y [m]", title=f"the corner from the front (a 6 cm slice):\n"
                               f"the sphere of k = {k} around a wall point")
left.legend(loc="upper right", fontsize="small")
right.plot(y_corner, without_test[:, 0], color="tab:red", label="no normal test: the floor leaks in")
right.plot(y_corner, with_test[:, 0], color="tab:blue", label="normal test (n_p · n ≥ 0.9)")
right.plot(y_corner, exact_wall, "k", lw=2, label="exact (shadow rays)")
right.axvline(-1, color="0.5", lw=4, alpha=0.4)
right.set(xlabel="y [m] up the red wall (the floor is at y = -1)",
          ylabel="irradiance E, red [W/m²]", title=f"irradiance on the wall near the floor, k = {k}")
right.legend()
plt.tight_layout()
plt.show()
print(f"at the corner (y = {y_corner[0]:.3f} m) with the normal test: {with_test[0, 0]:.3f} "
      f"W/m², exact {exact_wall[0]:.3f} W/m², a ratio of {with_test[0, 0] / exact_wall[0]:.2f}")

# %% [markdown]
# ## 5. All four at once
#
# Beyond the slides: the line through the shadow (section 2) and the wall near the corner
# (section 4) once more, for the values of four controls: $k$; `max_radius`, where the
# sphere stops even if it holds fewer than $k$ photons; the filter; and `normal_cos`, the
# least $n_p \cdot n$ of a photon that counts ($-1$: no test). Where the notebook runs in
# Jupyter with the `lessons` extra installed (`pip install -e '.[lessons]'`), each is a
# slider or a row of buttons and the plots follow them (`photonmap.teach.widgets`);
# elsewhere the figure below is the one they start with: the settings the renderer looks
# the global map up with (`RenderSettings`, printed below).

# %%
renderer = RenderSettings.for_scene(cornell).resolved(cornell)
print(f"the renderer's global map: k = {renderer.k}, max_radius = {renderer.max_radius:g} m, "
      f"filter {renderer.filter}, normal_cos = {gather.DEFAULT_NORMAL_COS}")


def draw_estimates(fig, k, max_radius, filter, normal_cos):
    """The floor line through the shadow and the red wall near the corner, estimated
    with these settings, beside the exact irradiance."""
    floor_axes, wall_axes = fig.subplots(1, 2)
    on_floor, _ = gather.irradiance_estimate(photon_map, line.position, normals, k=k,
                                             max_radius=max_radius, filter=filter,
                                             normal_cos=normal_cos)
    on_wall, _ = gather.irradiance_estimate(photon_map, wall.position, wall_normals, k=k,
                                            max_radius=max_radius, filter=filter,
                                            normal_cos=normal_cos)
    floor_axes.plot(x, on_floor[:, 0], color="tab:blue", lw=1, label="photon estimate")
    floor_axes.plot(x, exact_line, "k", lw=2, label="exact (shadow rays)")
    floor_axes.set(xlabel="x [m] along the floor at z = 0.8 m",
                   ylabel="irradiance E, red [W/m²]", ylim=(0, 1.0),
                   title="through the small box's shadow (section 2)")
    floor_axes.legend(loc="upper right")
    wall_axes.plot(y_corner, on_wall[:, 0], color="tab:blue", lw=1, label="photon estimate")
    wall_axes.plot(y_corner, exact_wall, "k", lw=2, label="exact (shadow rays)")
    wall_axes.set(xlabel="y [m] up the red wall (the floor is at y = -1)",
                  ylim=(0, 0.45), title="the red wall near the floor (section 4)")
    wall_axes.legend(loc="lower right")
    fig.suptitle(f"k = {k}, max_radius = {max_radius:g} m, {filter} filter, "
                 f"normal_cos = {normal_cos:g}")
    fig.tight_layout()


radii = sorted({0.02, 0.05, 0.1, 0.5, 1.0, renderer.max_radius})
widgets.sliders(draw_estimates, {
    "k": widgets.Control("k", (5, 10, 20, 50, 100, 200, 500, 1000, 2000), renderer.k),
    "max_radius": widgets.Control("max_radius [m]", tuple(radii), renderer.max_radius),
    "filter": widgets.Control("filter", gather.FILTERS, renderer.filter),
    "normal_cos": widgets.Control("normal_cos", (-1.0, 0.0, 0.5, 0.9, 0.99),
                                  gather.DEFAULT_NORMAL_COS),
})

# %% [markdown]
# ## Exercises
#
# 1. **Write the step.** In a folder of your own,
#
#        python -m photonmap assignment gather --out my_gather.py
#
#    writes `photonmap/gather.py` with the bodies of its physics taken out, each marked
#    `# Assignment 2C.N` in the code. Write them in this order, and check each as
#    soon as it is written:
#
#    - 2C.1 `filter_weights`: the box, cone and Gaussian weights, each integrating to
#      $\pi r^2$ over the disc (section 3);
#    - 2C.2 `irradiance_estimate`: the disc of the $k$ nearest photons (lesson 3's
#      look-up), the normal test and the sum $E \approx \sum_p w_p \Delta\Phi_p / (\pi r^2)$
#      (sections 1, 2 and 4);
#    - 2C.3 `radiance_estimate`: $L_r = (\rho_d / \pi) E$.
#
#        python -m photonmap check gather my_gather.py
#
#    checks each function alone, with the reference standing in for the others,
#    and prints a line for each: passed, FAILED with the first property that failed,
#    or not written yet (`lessons/README.md` tells the whole walk). When all pass,
#    load your module in the first code cell
#    (`gather = photonmap.teach.assignment.load_module_file("my_gather.py")`, after
#    `import photonmap.teach.assignment`) and run this notebook again: the plots must
#    not change in character. Your instructor runs the same checks with
#    `pytest tests/test_gather.py --impl gather=my_gather.py`.
# 2. Double the number of photons. Where does the best $k$ of section 2 move, and why does
#    the best error fall more slowly than $1/N$?
# 3. Instead of the $k$ nearest photons, use all photons within a fixed radius $r$. Which of
#    bias and variance now depends on the number of photons, and which does not?
# 4. The edge bias of section 4: divide by the area of the part of the disc that lies on
#    the wall instead of by $\pi r^2$. Does the estimate near the corner become right?
#    (Hint: use the convex hull of the photons found, as Jensen suggests.)
#
# **See also:** `photonmap/gather.py`, `tests/test_gather.py`; next lesson:
# `05_caustics.ipynb`.
