# %% [markdown]
# # Lesson 6a — 2A, eye rays: the camera, its pixels and what the rays meet first
#
# The slides, step 2A of the rendering pass:
#
# > *"Ray trace the scene from the point of view of the camera."*
#
# Lesson 6 showed the whole rendering pass at work; this lesson opens its first step. The
# code of the step is in `photonmap/render.py`: the camera's frame, its film, the samples
# in each pixel, the rays through them and what those rays see where they first meet the
# scene. In this notebook you will learn
#
# 1. how a **pinhole camera** turns its position, the point it looks at and its up
#    direction into a frame of three unit vectors;
# 2. where its **film** lies and how big it is: the field of view;
# 3. how each **pixel** is sampled at random points inside it, and why a pixel's value is
#    the mean of its samples;
# 4. which way each **eye ray** goes, and what it meets first: a light, which it sees at
#    once, a diffuse wall, which the photon maps will light, or a mirror or glass, which
#    the ray tracer follows (step 2B, lesson 6b).
#
# Beyond the slides: the slides trace the scene from the camera once; here each pixel
# sends `spp` rays, each through a random point of the pixel, and the pixel is their mean.

# %%
# %matplotlib inline
import importlib

import matplotlib.pyplot as plt
import numpy as np
from mpl_toolkits.mplot3d.art3d import Line3DCollection

from photonmap import load_scene

from photonmap.teach import plots
from photonmap.support.trace import RayTracer

# The module under study (exercise 1: your own). It is loaded by its full name because
# `photonmap.render` is also the name of the function that renders a scene.
step = importlib.import_module("photonmap.render")

rng = np.random.default_rng(6)         # the one seed of this notebook
scene = load_scene("cornell-spheres")
tracer = RayTracer(scene, workers=2)

# %% [markdown]
# ## 1. The camera's frame
#
# A scene's camera is a point, the eye $e$ (`position`), the point it looks at
# (`look_at`), a direction that is up in the image (`up`) and a field of view. Its frame
# (`camera_frame`) is three unit vectors:
#
# $$f = \frac{\mathrm{look\_at} - e}{|\mathrm{look\_at} - e|}, \qquad
#   r = \frac{f \times \mathrm{up}}{|f \times \mathrm{up}|}, \qquad u = r \times f .$$
#
# $f$ points into the scene, $r$ to the image's right and $u$ to its top; $u$ is the
# scene's up made square to $f$. The Cornell box's camera stands at $z = 3.9$ in front of
# the box's open side and looks at its centre:

# %%
camera = scene.camera
forward, right, up = step.camera_frame(camera)
print(f"eye e   = {camera.position}")                 # (below, + 0.0 prints -0.0 as 0.0)
print(f"forward = {forward + 0.0}")
print(f"right   = {right + 0.0}")
print(f"up      = {up + 0.0}")
print(f"f . r = {forward @ right:.1e}, f . u = {forward @ up:.1e}, r . u = {right @ up:.1e}")

# %% [markdown]
# ## 2. The film and the field of view
#
# The film is a rectangle at distance 1 in front of the eye, square to $f$. The field of
# view `fov` is the angle it spans along the image's smaller axis, so its half size on that
# axis is $\tan(\mathrm{fov}/2)$, and the other axis follows the image's aspect ratio
# (`film_half_size`). A point $(x, y)$ on the film, in pixels from the top left corner,
# is at
#
# $$x_{ndc} = \frac{2x}{W} - 1, \qquad y_{ndc} = 1 - \frac{2y}{H}, \qquad
#   d = \frac{f + x_{ndc} \tan(\mathrm{fov}_x/2)\, r + y_{ndc} \tan(\mathrm{fov}_y/2)\, u}
#            {|\ldots|} ,$$
#
# and the eye ray through it leaves $e$ along $d$ (`eye_rays`). Row 0 is the top of the
# image, so $y$ grows downwards while $u$ points up. Below, the camera, its frame and its
# film (drawn at distance 1, as big as it is) in front of the box.

# %%
half_x, half_y = step.film_half_size(camera)
print(f"fov = {camera.fov} degrees on a {camera.width} x {camera.height} image: "
      f"film {2 * half_x:.4f} x {2 * half_y:.4f} at distance 1")
corners = np.array([camera.position + forward + sx * half_x * right + sy * half_y * up
                    for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1), (-1, -1))])

fig = plt.figure(figsize=(8, 6.5))
ax = plots.scene_axes(fig, 111, "the camera, its frame and its film", elevation=25,
                      azimuth=-40)
plots.draw_scene(ax, scene)
x, y, z = plots.plot_coordinates(corners)
ax.plot(x, y, z, color="tab:blue", label="the film, at distance 1")
for corner in corners[:4]:                  # the edges of the view, to the box's open front
    reach = (camera.position[2] - 1.0) / (camera.position[2] - corner[2])
    x, y, z = plots.plot_coordinates(np.stack([camera.position,
                                               camera.position + reach * (corner - camera.position)]))
    ax.plot(x, y, z, color="tab:blue", lw=0.6, ls="--")
for vector, colour, name in ((forward, "k", "f"), (right, "tab:red", "r"),
                             (up, "tab:green", "u")):
    plots.draw_arrows(ax, camera.position[None, :], vector[None, :], length=0.6,
                      colour=colour)
    x, y, z = plots.plot_coordinates(camera.position + 0.7 * vector)
    ax.text(x[0], y[0], z[0], name, color=colour)
ax.legend(loc="upper left", fontsize=8)
plots.set_equal_box(ax, np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 4.0]))
plt.show()

# %% [markdown]
# The dashed lines are the rays through the film's corners, drawn as far as the plane of
# the box's open front ($z = 1$): they pass just outside the box, so the pixels at the
# image's border look past it, into the dark.
#
# ## 3. Samples inside each pixel
#
# Pixel $p$ of a $W \times H$ image is column $p \bmod W$ and row $\lfloor p / W \rfloor$;
# it covers the film from $(\mathrm{column}, \mathrm{row})$ to one pixel further each way.
# A pixel sample is a point inside it, $(\mathrm{column} + \xi_1, \mathrm{row} + \xi_2)$
# with $\xi$ uniform on $[0, 1)^2$ (`pixel_samples`). What a pixel shows is the mean
# radiance over its area,
#
# $$I_p = \frac{1}{A_p}\int_{A_p} L(x)\, dx \approx \frac{1}{N} \sum_{j=1}^{N} L(x_j),
#   \qquad x_j \text{ uniform in the pixel},$$
#
# the Monte Carlo estimate the renderer makes with `spp` samples per pixel. Below, 4
# samples in each pixel of an 8 x 6 image (left), and 20,000 samples of one pixel counted
# in a 10 x 10 grid of cells (right): about 200 in each, as uniform samples must give.

# %%
small = camera.resized(8, 6)
pixel = np.repeat(np.arange(8 * 6), 4)
film = step.pixel_samples(small, pixel, rng.random((len(pixel), 2)))

one_pixel = np.full(20_000, 3 * 8 + 5)                  # row 3, column 5
many = step.pixel_samples(small, one_pixel, rng.random((len(one_pixel), 2)))
counts, _, _ = np.histogram2d(many[:, 0] - 5, many[:, 1] - 3, bins=10,
                              range=[[0, 1], [0, 1]])

fig, (left, right_ax) = plt.subplots(1, 2, figsize=(12, 4.4))
for edge in range(9):
    left.axvline(edge, color="0.7", lw=0.8)
for edge in range(7):
    left.axhline(edge, color="0.7", lw=0.8)
left.scatter(film[:, 0], film[:, 1], s=10, c=(pixel % 8 + 3 * (pixel // 8)) % 10,
             cmap="tab10", vmin=0, vmax=9)              # one colour per pixel
for p in (0, 1, 8, 47):
    left.text(p % 8 + 0.05, p // 8 + 0.25, f"pixel {p}", fontsize=8)
left.set(xlim=(0, 8), ylim=(6, 0), aspect="equal", xlabel="x [pixels]",
         ylabel="y [pixels] (row 0 at the top)", title="4 samples in each pixel of an 8 x 6 image")
image = right_ax.imshow(counts.T, extent=(0, 1, 1, 0), vmin=0, vmax=300, cmap="viridis")
fig.colorbar(image, ax=right_ax, label="samples per cell")
right_ax.set(xlabel=r"$\xi_1$ (x - column)", ylabel=r"$\xi_2$ (y - row)",
             title=f"20,000 samples of pixel {one_pixel[0]}: {counts.min():.0f} to "
                   f"{counts.max():.0f} per cell")
plt.tight_layout()
plt.show()

# %% [markdown]
# ## 4. Eye rays and their first hits
#
# The rays through the centres of a 16 x 16 image, drawn from the eye to where each first
# meets the scene (`tracer.intersect`). Each ends in one of three kinds of surface, which
# the rest of the rendering pass treats differently: the **light**, whose radiance the ray
# sees at once (section 5); a **diffuse** wall, where the direct light, the caustics and
# the indirect light of the photon maps are added up (steps 2C and 2D); and the **mirror**
# or the **glass** ball, from which the ray tracer follows the reflected and refracted
# rays (step 2B, lesson 6b).

# %%
coarse = camera.resized(16, 16)
pixel = np.arange(16 * 16)
origin, direction = step.eye_rays(coarse, pixel, np.full((len(pixel), 2), 0.5))
hits = tracer.intersect(origin, direction)
kind = np.full(len(pixel), "missed (the open front)", dtype=object)
material = hits.material[hits.hit]
kind[hits.hit] = np.where(scene.emission[material].max(axis=1) > 0, "light",
                 np.where(scene.diffuse[material].max(axis=1) > 0, "diffuse",
                          "mirror or glass"))
colours = {"light": "gold", "diffuse": "tab:blue", "mirror or glass": "tab:red",
           "missed (the open front)": "0.6"}

fig = plt.figure(figsize=(8, 6.5))
ax = plots.scene_axes(fig, 111, "eye rays through the 256 pixel centres, to their first hits",
                      elevation=20, azimuth=-55)
plots.draw_scene(ax, scene)
end = np.where(hits.hit[:, None], hits.position, origin + 4.5 * direction)
for name, colour in colours.items():
    chosen = kind == name
    if not np.any(chosen):
        continue
    x, y, z = plots.plot_coordinates(np.stack([origin[chosen], end[chosen]], axis=1))
    segments = np.stack([x, y, z], axis=1).reshape(-1, 2, 3)              # (m, 2, 3)
    ax.add_collection3d(Line3DCollection(segments, colors=colour, linewidths=0.5,
                                         alpha=0.6))
    plots.scatter_points(ax, end[chosen], colour, size=8, label=f"{name}: {chosen.sum()}")
ax.legend(loc="upper left", fontsize=8)
plots.set_equal_box(ax, np.array([-1.0, -1.0, -1.0]), np.array([1.0, 1.0, 4.0]))
plt.show()
for name in colours:
    print(f"{name:>24}: {np.sum(kind == name):3d} of {len(pixel)} rays")

# %% [markdown]
# ## 5. What the camera sees first
#
# Where an eye ray meets a light it sees its radiance $L_e$, if it meets the light on the
# side it emits to (`emitted_radiance`); the back of a light, and every surface that does
# not emit, shows nothing by itself. Below, at 96 x 96 pixels with 16 samples per pixel:
# what each first hit is made of (its reflectance $\rho_d + \rho_s + \rho_t$, the light in
# yellow, black where the rays leave by the open front), how far away it is, and the
# emitted radiance the camera sees. Underneath, the
# glass ball's edge and the light, enlarged, with one ray through each pixel's centre and
# with the mean of 16 samples: with one ray a pixel is all ball or all wall, and the
# edge is a staircase; with 16, an edge pixel takes the share of its area each covers.

# %%
def first_hits(camera, spp):
    """Reflectance, distance and emitted radiance of the first hits, (h, w, 3), (h, w),
    (h, w, 3): the means of ``spp`` samples per pixel (the centre if spp is 1)."""
    count = camera.width * camera.height
    pixel = np.repeat(np.arange(count), spp)
    jitter = np.full((len(pixel), 2), 0.5) if spp == 1 else rng.random((len(pixel), 2))
    origin, direction = step.eye_rays(camera, pixel, jitter)
    hits = tracer.intersect(origin, direction)
    seen = hits.select(hits.hit)
    m = seen.material
    lamp = scene.emission[m].max(axis=1, keepdims=True) > 0
    reflectance = np.zeros((len(pixel), 3))
    reflectance[hits.hit] = np.where(lamp, [1.0, 0.85, 0.0], scene.diffuse[m]
                                     + scene.specular[m] + scene.transmission[m])
    emitted = np.zeros((len(pixel), 3))
    emitted[hits.hit] = step.emitted_radiance(scene, seen, direction[hits.hit])
    distance = np.zeros((len(pixel), 1))
    distance[hits.hit, 0] = seen.distance

    def mean(values):                              # over each pixel's samples
        return values.reshape(camera.height, camera.width, spp, -1).mean(axis=2)
    return mean(reflectance), mean(distance)[..., 0], mean(emitted)


view = camera.resized(96, 96)
reflectance, _, emitted = first_hits(view, 16)
reflectance_one, distance, emitted_one = first_hits(view, 1)

fig, axes = plt.subplots(2, 3, figsize=(13, 8.8))
axes[0, 0].imshow(np.clip(reflectance, 0, 1), interpolation="nearest")
axes[0, 0].set_title("what the first hit is made of")
shown = axes[0, 1].imshow(np.where(distance > 0, distance, np.nan), cmap="magma_r",
                          interpolation="nearest")
fig.colorbar(shown, ax=axes[0, 1], fraction=0.046, label="distance [m]")
axes[0, 1].set_title("how far it is (the pixel's centre)")
plots.show_image(axes[0, 2], emitted, "emitted radiance: the light alone", exposure=0.05)
ball = (slice(60, 89), slice(51, 79))                  # rows, columns of the glass ball
light = (slice(9, 18), slice(36, 60))
axes[1, 0].imshow(np.clip(reflectance_one[ball], 0, 1), interpolation="nearest")
axes[1, 0].set_title("the glass ball's edge: 1 ray per pixel")
axes[1, 1].imshow(np.clip(reflectance[ball], 0, 1), interpolation="nearest")
axes[1, 1].set_title("the same, mean of 16 samples")
pair = np.concatenate([emitted_one[light], np.zeros((1, 24, 3)), emitted[light]])
plots.show_image(axes[1, 2], pair, "the light: 1 ray per pixel (top), 16 samples",
                 exposure=0.05)
for ax in axes.flat:
    ax.set_xticks([])
    ax.set_yticks([])
plt.tight_layout()
plt.show()
lit = emitted.max(axis=2) > 0
partly = lit & (emitted.max(axis=2) < 0.999 * emitted.max())
print(f"pixels that see the light: {lit.sum()}, of which {partly.sum()} only in part "
      f"(with one ray per pixel: {np.sum(emitted_one.max(axis=2) > 0)}, none in part)")

# %% [markdown]
# The emitted image is all the camera sees by itself: everything else in the picture is
# light that the light sent to a surface, and that the rest of the rendering pass finds
# (lesson 6 adds it up). With one ray per pixel a pixel is all light or none; with 16,
# a pixel on the light's edge takes the share of the light it covers.
#
# ## Exercises
#
# 1. **Write the step.** In a folder of your own,
#
#        python -m photonmap assignment render --out my_render.py
#
#    writes `photonmap/render.py` with the bodies of its physics taken out, each marked
#    `# Assignment 2A.N` in the code (the rest of the rendering pass, the tiles and the
#    eye ray's loop, is handed out written). Write them in this order, and check each as
#    soon as it is written:
#
#    - 2A.1 `camera_frame`: the unit vectors forward, right and up (section 1);
#    - 2A.2 `film_half_size`: $\tan(\mathrm{fov}/2)$ on the smaller axis, the other by the
#      aspect ratio (section 2);
#    - 2A.3 `pixel_samples`: the film point inside the pixel for each jitter $\xi$
#      (section 3);
#    - 2A.4 `eye_rays`: from the eye through the film point, a unit direction (section 2);
#    - 2A.5 `emitted_radiance`: $L_e$ where a ray meets a light on the side it emits to,
#      nothing elsewhere (section 5).
#
#        python -m photonmap check render my_render.py
#
#    checks each function alone, with the reference standing in for the others, and
#    prints a line for each: passed, FAILED with the first property that failed, or not
#    written yet (`lessons/README.md` tells the whole walk). When all pass, load your
#    module in the first code cell
#    (`step = photonmap.teach.assignment.load_module_file("my_render.py")`, after
#    `import photonmap.teach.assignment`) and run this notebook again: the figures must
#    not change. Your instructor runs the same checks with
#    `pytest tests/test_render.py --impl render=my_render.py`.
# 2. Set the camera's `up` to `[1, 1, 0]`. What happens to the image, and to $u$?
# 3. Widen the image to 192 x 96 pixels. Which of the two fields of view stays at
#    `fov`, and what does the camera see more of?
# 4. Put the 16 samples of a pixel on a 4 x 4 grid, one at random in each cell
#    (stratified sampling). Is the emitted image's edge less noisy? Why does the estimate
#    stay unbiased?
#
# **See also:** `photonmap/render.py`, `photonmap/support/camera.py`; next lesson:
# `06b_specular.ipynb`.
