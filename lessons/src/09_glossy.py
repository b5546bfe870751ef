# %% [markdown]
# # Lesson 9 — Glossy surfaces: what the photon map gives and what the ray tracer must do
#
# Beyond the lecture. The slides' probability map has three parts:
#
# > *"Based on the diffuse reflectance, specular reflectance and transparency of the
# > surface, compute probabilities p_d, p_s and p_t where (p_d + p_s + p_t) ≤ 1."*
#
# Most materials people bring (plastic, paint, varnish: every MTL file with `Ks`, `Ns`
# and `illum 2`) have a fourth part, between the diffuse and the mirror: a **glossy**
# lobe, a blurred mirror whose highlight moves with the eye. photonmap gives it as a
# microfacet lobe beside the Lambertian one (`photonmap/glossy.py`),
#
# $$f_r(\omega_i, \omega_o) = \frac{\rho_d}{\pi} + \rho_g\, f_\mathrm{GGX}(\omega_i, \omega_o),
# \qquad f_\mathrm{GGX} = \frac{D(h)\, G_1(\omega_i)\, G_1(\omega_o)}{4\, |n\cdot\omega_i|\, |n\cdot\omega_o|},$$
#
# with the GGX (Trowbridge-Reitz) distribution of microfacet normals $D$ of width
# $\alpha$ and Smith's masking $G_1$, as Mitsuba 3's `roughconductor` computes it. In this
# notebook you will learn
#
# 1. what the **lobe** looks like for a sharp and a rough surface, and why its albedo is
#    below one;
# 2. how a glossy direction is **sampled**, and why its weight $f \cos / p$ is at most 1;
# 3. what the **photon map** gives a glossy surface, and what it cannot: the highlight;
# 4. what the **ray tracer** must do instead: sample the lobe, and the light, and weigh
#    the two by **multiple importance sampling**.
#
# Every count is small: the notebook runs in a few seconds.

# %%
# %matplotlib inline
import matplotlib.pyplot as plt
import numpy as np

from photonmap import glossy, load_scene
from photonmap.render import RenderSettings, render

rng = np.random.default_rng(9)         # the one seed of this notebook
up = np.array([0.0, 0.0, 1.0])         # the surface normal, +z


def outgoing_at(degrees):
    """The direction to the viewer, ``degrees`` from the normal, in the x-z plane."""
    theta = np.radians(degrees)
    return np.array([np.sin(theta), 0.0, np.cos(theta)])

# %% [markdown]
# ## 1. The lobe
#
# $D(m) = \alpha^2 / (\pi ((n\cdot m)^2(\alpha^2 - 1) + 1)^2)$ says how the microfacet
# normals $m$ are spread about $n$; light leaving along $\omega_i$ sees the viewer along
# $\omega_o$ through the microfacets whose normal is the half vector
# $h = (\omega_i + \omega_o)/|\omega_i + \omega_o|$. Below: $f_\mathrm{GGX} \cos\theta_i$ in the
# plane of incidence, for a viewer 40° from the normal. A small $\alpha$ is a sharp lobe
# about the mirror direction (-40°), a large one a broad glow. (An MTL file's Phong
# exponent $N_s$ becomes $\alpha = \sqrt{2 / (N_s + 2)}$: $N_s$ = 200 is α ≈ 0.1.)

# %%
theta_i = np.radians(np.linspace(-89.5, 89.5, 721))
incident = np.stack([np.sin(theta_i), np.zeros_like(theta_i), np.cos(theta_i)], axis=1)
w_o = np.tile(outgoing_at(40.0), (len(incident), 1))
normal = np.tile(up, (len(incident), 1))
fig, axes = plt.subplots(1, 2, figsize=(11, 4))
for alpha in (0.05, 0.15, 0.4, 1.0):
    f, _ = glossy.glossy_reflectance(w_o, incident, normal, alpha)
    axes[0].semilogy(np.degrees(theta_i), f * incident[:, 2], label=f"α = {alpha}")
axes[0].set(xlabel="θ_i [degrees] (the mirror direction is at -40)",
            ylabel="f_GGX cos θ_i [1/sr]", ylim=(1e-3, 300),
            title="The lobe in the plane of incidence")
axes[0].legend()

# The directional albedo: the share of the light a lobe reflects, by quadrature
theta = (np.arange(300) + 0.5) * (np.pi / 2) / 300
phi = (np.arange(120) + 0.5) * 2 * np.pi / 120
t, p = np.meshgrid(theta, phi, indexing="ij")
directions = np.stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)],
                      axis=-1).reshape(-1, 3)
solid_angle = (np.sin(t) * (np.pi / 2 / 300) * (2 * np.pi / 120)).ravel()
views = np.arange(0, 90, 10)
for alpha in (0.15, 0.4, 1.0):
    albedo = []
    for degrees in views:
        f, _ = glossy.glossy_reflectance(np.tile(outgoing_at(degrees), (len(directions), 1)),
                                         directions, np.tile(up, (len(directions), 1)), alpha)
        albedo.append(np.sum(f * directions[:, 2] * solid_angle))
    axes[1].plot(views, albedo, "o-", label=f"α = {alpha}")
axes[1].set(xlabel="θ_o [degrees]", ylabel="∫ f_GGX cos θ_i dω_i", ylim=(0, 1.05),
            title="Directional albedo: below 1")
axes[1].legend()
plt.tight_layout()
plt.show()

# %% [markdown]
# The albedo is below 1, and more so for rough lobes: the model counts one bounce off the
# microfacets, and the light that would bounce twice among them is lost (Mitsuba's
# `roughconductor` loses the same). The surface never reflects more than $\rho_g$ of the
# light: it can only lose.
#
# ## 2. Sampling the lobe
#
# A glossy bounce (of a photon, an eye ray or a path) draws a microfacet normal $m$
# among those *visible* from $\omega_o$ and reflects $\omega_o$ about it. The density of the
# direction is $p(\omega_i) = G_1(\omega_o) D(h) / (4\, n\cdot\omega_o)$ (`glossy.ggx_pdf`),
# and the weight the bounce carries is
#
# $$\frac{f_\mathrm{GGX} \cos\theta_i}{p(\omega_i)} = G_1(\omega_i) \le 1 ,$$
#
# so a photon's power or a path's weight never grows at a glossy bounce. Some directions
# land below the surface: they weigh nothing, and that is the lobe's loss again.
# `tests/test_glossy.py` holds the sampler to its pdf by a chi-square test; here, a
# histogram of $\theta_i$ against the pdf, integrated over the azimuth.

# %%
n = 100_000
arriving = -np.tile(outgoing_at(40.0), (n, 1))
normals = np.tile(up, (n, 1))
fig, axes = plt.subplots(1, 2, figsize=(11, 4))
for alpha in (0.15, 0.4):
    leaving, weight, pdf = glossy.glossy_bounce(arriving, normals, normals, np.full(n, alpha),
                                                rng.random((n, 2)))
    below = leaving[:, 2] <= 0
    angle = np.degrees(np.arccos(np.clip(leaving[:, 2], -1, 1)))
    axes[0].hist(angle, bins=90, range=(0, 180), density=True, histtype="step",
                 label=f"α = {alpha}: samples")
    # the pdf over the polar angle, from ggx_pdf on a ring of azimuths
    polar = np.radians(np.arange(1, 180, 2.0))
    ring = np.radians(np.arange(0, 360, 1.0))
    pp, rr = np.meshgrid(polar, ring, indexing="ij")
    w_i = np.stack([np.sin(pp) * np.cos(rr), np.sin(pp) * np.sin(rr), np.cos(pp)],
                   axis=-1).reshape(-1, 3)
    w_0 = np.tile(outgoing_at(40.0), (len(w_i), 1))
    density = glossy.ggx_pdf(w_0[:, 2], glossy.half_vector_cosine(w_0, w_i,
                                                                  np.tile(up, (len(w_i), 1))),
                             alpha).reshape(pp.shape)
    per_degree = density.mean(axis=1) * 2 * np.pi * np.sin(polar) * np.pi / 180
    axes[0].plot(np.degrees(polar), per_degree, "k:", lw=1)
    axes[1].hist(weight, bins=50, range=(0, 1), histtype="step",
                 label=f"α = {alpha}: mean {weight.mean():.3f}, {below.mean():.1%} below")
axes[0].axvline(90, color="grey", lw=0.5)
axes[0].set(xlabel="θ_i [degrees] (beyond 90: below the surface)", ylabel="density",
            title="Sampled directions and the pdf (dotted)")
axes[0].legend()
axes[1].set(xlabel="weight G1(ω_i)", ylabel="samples", yscale="log",
            title="What a glossy bounce carries")
axes[1].legend()
plt.tight_layout()
plt.show()

# %% [markdown]
# ## 3. What the photon map gives
#
# The photon pass treats a glossy lobe as a fourth outcome of Russian roulette, after
# Jensen's $P_d$, $P_s$ and $P_t$: $P_g = \max(\rho_g \Phi) / \max(\Phi)$, and a glossy
# survivor leaves along a sampled direction with $\Phi\, \rho_g G_1 / P_g$. Photons are
# stored where the surface has a diffuse part, with the power that arrived: the map
# holds the light *arriving* at the glossy floor, and its radiance estimate reads it
# through the diffuse BRDF alone. A highlight, though, is light leaving towards *this*
# viewer: the photons near a point came from every direction, and the few inside a sharp
# lobe are far too few to show it.
#
# So the photon map serves a glossy surface in two ways only: the diffuse part of the
# floor, as on any wall; and the light the lobe *sends on* (a glossy bounce counts as
# specular in the path type, L S+ D: the caustic map, aimed at glossy shapes too, holds
# the blurred caustics a glossy floor throws onto the ceiling). `mode="photons"` renders
# the global map alone; the full render adds the ray tracer's part.

# %%
scene = load_scene("../tests/data/cornell-glossy.toml")    # a glossy floor and small box
small = dict(width=48, height=48, photons=30_000, caustic_photons=30_000, spp=4,
             gather_spp=1, gather_rays=0, workers=1, seed=9)
only_map = render(scene, RenderSettings.for_scene(scene, mode="photons", **small))
full = render(scene, RenderSettings.for_scene(scene, **small))
fig, axes = plt.subplots(1, 3, figsize=(12, 4))
for axis, image, title in ((axes[0], only_map.image, "the global map alone"),
                           (axes[1], full.image, "the full render"),
                           (axes[2], full.components["specular"],
                            "through lobes and mirrors")):
    axis.imshow(np.clip(image / (1 + image), 0, 1) ** (1 / 2.2))
    axis.set_title(title)
    axis.axis("off")
plt.tight_layout()
plt.show()
print("\n".join(line for line in full.plan if "glossy" in line or "caustic" in line))

# %% [markdown]
# In the map alone the floor and the small box are matte: the box, with no diffuse part,
# is black. The full render adds what eye rays find by sampling the lobes (the third
# panel): the blurred reflections of the walls and the boxes in the floor, and the back
# wall, sharp, in the small box's top. The box's front faces the open side of the room,
# where there is nothing to reflect: it stays dark but for the floor near its foot, in
# Mitsuba's image of the scene too (`tests/data/cornell-glossy-128.npy`).
#
# ## 4. What the ray tracer must do: sample the lobe, and the light
#
# At a glossy point the eye ray goes on along *one* sampled direction (never several, so
# that a glossy surface does not multiply the rays of a pixel), and what it meets is shaded
# fully, as a mirror's reflection is. For the light the lobe reflects straight from a
# light there are two estimators: a **light sample** (a point y on the light, density
# $p_\ell = p_A |x - y|^2 / \cos\theta_y$ per solid angle) and a **lobe sample** that
# happens to meet the light (density $p_g$). A sharp lobe makes the first noisy, a small
# light the second. Veach's power heuristic weighs each by
# $w = p^2 / (p_\ell^2 + p_g^2)$, and the two weights of one direction add up to 1, so the
# sum stays unbiased and takes the better of the two where each is good.
#
# Below, a small square light (0.3 m, radiance 1) 2 m from a glossy point, in the mirror
# direction of a viewer 40° from the normal; the answer by quadrature, and 2000 samples
# of each estimator.

# %%
w_o = outgoing_at(40.0)
mirror = np.array([-w_o[0], 0.0, w_o[2]])
centre = 2.0 * mirror                                  # the light's centre [m]
light_normal = -mirror                                 # it faces the glossy point
side_a = np.array([0.0, 1.0, 0.0])
side_b = np.cross(light_normal, side_a)
half = 0.15                                            # half its side [m]


def light_points(u):
    """Uniform points on the square light, and their pdf per area."""
    return centre + half * ((2 * u[:, :1] - 1) * side_a + (2 * u[:, 1:] - 1) * side_b), \
        np.full(len(u), 1 / (2 * half) ** 2)


def brdf_and_pdf(direction, alpha):
    count = len(direction)
    return glossy.glossy_reflectance(np.tile(w_o, (count, 1)), direction,
                                     np.tile(up, (count, 1)), alpha)


def by_light(alpha, count, mis):
    y, pdf_area = light_points(rng.random((count, 2)))
    distance2 = np.sum(y * y, axis=1)
    w_i = y / np.sqrt(distance2)[:, None]
    light_pdf = glossy.light_sample_pdf(pdf_area, distance2, w_i,
                                        np.tile(light_normal, (count, 1)))
    f, lobe_pdf = brdf_and_pdf(w_i, alpha)
    weight = glossy.mis_weight(light_pdf, lobe_pdf) if mis else 1.0
    return f * w_i[:, 2] / light_pdf * weight          # L_e = 1


def by_lobe(alpha, count, mis):
    n_rows = np.tile(up, (count, 1))
    w_i, lobe_weight, lobe_pdf = glossy.glossy_bounce(-np.tile(w_o, (count, 1)), n_rows,
                                                      n_rows, np.full(count, alpha),
                                                      rng.random((count, 2)))
    # where the ray meets the light's plane, and whether inside the square
    along = np.einsum("ij,j->i", w_i, mirror)
    t = np.where(along > 0, 2.0 / np.where(along > 0, along, 1.0), np.inf)
    hit = w_i * np.where(np.isfinite(t), t, 0.0)[:, None] - centre
    inside = (np.isfinite(t) & (np.abs(hit @ side_a) < half) & (np.abs(hit @ side_b) < half))
    cos_light = np.maximum(-(w_i @ light_normal), 1e-12)
    light_pdf = t**2 / cos_light / (2 * half) ** 2
    weight = glossy.mis_weight(lobe_pdf, np.where(inside, light_pdf, 0.0)) if mis else 1.0
    return np.where(inside, lobe_weight * weight, 0.0)


print(f"{'alpha':>6} {'quadrature':>11} {'light only':>16} {'lobe only':>16} {'MIS':>16}")
count = 2000
for alpha in (0.02, 0.1, 0.4):
    grid = (np.arange(400) + 0.5) / 400
    u = np.stack(np.meshgrid(grid, grid, indexing="ij"), axis=-1).reshape(-1, 2)
    y, pdf_area = light_points(u)
    distance2 = np.sum(y * y, axis=1)
    w_i = y / np.sqrt(distance2)[:, None]
    f, _ = brdf_and_pdf(w_i, alpha)
    exact = np.mean(f * w_i[:, 2] * (-(w_i @ light_normal)) / distance2) / pdf_area[0]
    estimates = [by_light(alpha, count, False), by_lobe(alpha, count, False),
                 by_light(alpha, count, True) + by_lobe(alpha, count, True)]
    cells = [f"{e.mean():.4f} ± {e.std() / np.sqrt(count):.1e}" for e in estimates]
    print(f"{alpha:>6} {exact:>11.4f} " + " ".join(f"{c:>16}" for c in cells))

# %% [markdown]
# Each estimator is unbiased; their errors differ. Light samples are good for the rough
# lobe and poor for the sharp one (a few samples land where $f$ is huge); lobe samples
# the other way round; the weighted sum is near the better of the two everywhere. The
# renderer does exactly this: `photonmap.direct.direct_light` weighs its shadow rays, and
# an eye ray's lobe sample that meets a light is weighed by
# `glossy.lobe_sample_mis_weight`. The path tracer (`photonmap/measure/reference.py`), the
# ground truth of lesson 7, does the same at every glossy vertex.
#
# ## Exercises
#
# 1. **The lobe.** Write `ggx_distribution` and `smith_g1` yourself from the formulas in
#    `photonmap/glossy.py`'s docstring, and make
#    `pytest tests/test_glossy.py -k "furnace or projects"` pass: the microfacets'
#    area and their visible area are the closed forms a correct lobe keeps.
# 2. **The sampler.** Replace the visible-normal sampler by one that draws $m$ from
#    $D(m)\,(n\cdot m)$ and reflects about it (keeping the pdf), and see
#    `pytest tests/test_glossy.py -k chi_square` fail; which weight would make that sampler
#    correct again?
# 3. **MIS.** In section 4, use the balance heuristic $p / (p_\ell + p_g)$ instead of the
#    power heuristic. Is the answer still right? Is it better or worse at α = 0.1?
# 4. **Path types.** Make a glossy bounce count as INDIRECT instead of CAUSTIC in
#    `photonmap/scatter.py`. Which light would the image then miss with final gathering,
#    and how would you get it back?
#
# **See also:** `photonmap/glossy.py` (the equations and their sources), `tests/test_glossy.py`,
# `tests/data/README.md` (the Mitsuba 3 reference of the glossy Cornell box).
