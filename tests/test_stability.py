"""Stiff and extreme cases: each one with the answer it must give.

A photon mapper meets these all the time: light that bounces a thousand times, glass at
grazing angles, scenes far smaller or larger than the default, photons piled on one point,
and scene files with mistakes in them. Each test states its expected answer, its seed and
where its tolerance comes from. NumPy's divide/invalid/overflow errors raise during every
test (tests/conftest.py), so "finite" here also means "no NaN or Inf was made on the way";
the tests of odd photon counts also turn every warning into an error.

The groups, in the order of the table "Stiff and extreme cases" in docs/validation.md:

1. high albedo (the furnace, rho = 0.9, 0.99, 0.999);
2. zero albedo, black scenes, a light facing away;
3. index of refraction, total internal reflection, grazing incidence;
4. scale (1e-4 and 1e4);
5. tiny and huge lights;
6. photon counts (one photon, none, k beyond the map, all at one point);
7. geometry (degenerate, duplicate, open, overlapping faces);
8. corners and thin walls (the normal test; the edge bias);
9. bad input (each refused before any photon is traced, exit status 2);
10. reliability (same seed, same image, whatever the batch size or number of workers;
    bytes per photon).
"""

import importlib
import subprocess
import sys
import tomllib
import warnings
from pathlib import Path

import numpy as np
import pytest

import photonmap.__main__ as cli
import photonmap.commands as commands
from photonmap.measure.closed_form import furnace_bounds, furnace_radiance
from photonmap.support.memory import tree_node_bytes
from photonmap.support.image import relative_mse
from photonmap.render import RenderSettings, eye_rays, render
from photonmap.scene import SCENE_DIR, load_scene, scene_from_dict
from photonmap.support.trace import RayTracer

render_module = importlib.import_module("photonmap.render")   # the module, not the function

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture
def scatter(impl):
    return impl("scatter")


@pytest.fixture
def gather(impl):
    return impl("gather")


@pytest.fixture
def store(impl):
    return impl("store")


@pytest.fixture
def specular(impl):
    return impl("specular")


def scene_data(name):
    """A scene file of ``scenes/`` as the dict ``scene_from_dict`` takes."""
    with open(SCENE_DIR / f"{name}.toml", "rb") as file:
        return tomllib.load(file)


def furnace(rho, subdivisions=4, extra_shapes=(), extra_materials=None):
    """The furnace scene (a point light of I = 1 W/sr at the centre of a sphere of R = 1 m)
    with wall reflectance ``rho``."""
    data = scene_data("furnace")
    data["materials"]["grey"]["diffuse"] = rho
    data["shapes"][0]["subdivisions"] = subdivisions
    data["shapes"] += list(extra_shapes)
    data["materials"].update(extra_materials or {})
    return scene_from_dict(data, path=f"furnace-{rho}")


def all_finite(*arrays):
    return all(np.all(np.isfinite(a)) for a in arrays)


def shoot(scatter, scene, n, seed, max_bounces):
    """The notebooks' chain: emit n photons, then scatter them with ``scatter``."""
    from photonmap.emit import emit_photons

    rng = np.random.default_rng(seed)
    photons = emit_photons(scene, n, rng=rng)
    return scatter.trace_photons(scene, RayTracer(scene, workers=1), photons, rng=rng,
                                 max_bounces=max_bounces)


def hits_distribution(rho, cap):
    """Mean and variance of the number of hits K of a photon in a closed grey furnace:
    K = min(geometric, cap), P(K = k) = rho^(k-1) (1 - rho) for k < cap."""
    mean = (1 - rho**cap) / (1 - rho)
    k = np.arange(1, cap + 1, dtype=np.float64)
    p = np.append(rho ** (k[:-1] - 1) * (1 - rho), rho ** (cap - 1))
    return mean, float(np.sum(k**2 * p) - mean**2)


# 1. High albedo: the furnace

@pytest.mark.parametrize("rho, n, cap", [(0.9, 20_000, 1000), (0.99, 5000, 5000),
                                         (0.999, 2000, 256)])
def test_furnace_stored_power_and_bounce_cap(scatter, rho, n, cap):
    """Russian roulette keeps the stored power unbiased: E[sum] = Phi (1 - rho^B)/(1 - rho),
    and the bounce cap reports the rest, E[cut] = Phi rho^B. The closed sphere lets no
    photon out. Tolerance: 4 standard errors of K (hits per photon), from its
    distribution. At rho = 0.999 the default cap (256) cuts ~77% of the power, and says so.
    """
    scene = furnace(rho)
    power = 4 * np.pi                                # Phi = 4 pi I, I = 1 W/sr
    records, stats = shoot(scatter, scene, n, seed=21, max_bounces=cap)
    assert all_finite(records.position, records.power, records.direction)
    assert stats.escaped == 0
    mean_k, var_k = hits_distribution(rho, cap)
    stored = records.power.sum(axis=0)
    sigma = power * np.sqrt(var_k / n)
    assert np.all(np.abs(stored - power * mean_k) < 4 * sigma), (stored, power * mean_k)
    alive = rho**cap
    assert abs(stats.cut / n - alive) < 4 * np.sqrt(alive * (1 - alive) / n) + 1e-12
    assert np.allclose(stats.cut_power, stats.cut * power / n)
    # Every photon is absorbed, cut, or escapes: nothing is lost without a count
    assert stats.absorbed + stats.cut + stats.escaped == n


@pytest.mark.parametrize("rho, n", [(0.9, 20_000), (0.99, 4000)])
def test_furnace_radiance_estimate_matches_closed_form(scatter, gather, store, rho, n):
    """The photon map's radiance estimate on the wall is rho I / (pi R^2 (1 - rho)).

    All stored photons (direct ones too) at 300 points on the wall, k = 100, box filter,
    whose estimate k / (pi r^2) has mean lambda k / (k - 1) for Poisson photons: that
    factor is taken out. Tolerance: 4 standard errors of the total stored power (the
    photons' hit counts), plus the tessellation's interval (closed_form.furnace_bounds).
    """
    scene = furnace(rho)
    records, stats = shoot(scatter, scene, n, seed=22, max_bounces=10_000)
    assert stats.cut == 0
    photon_map = store.PhotonMap.from_records(records)
    rng = np.random.default_rng(23)
    triangle = rng.integers(0, len(scene.triangles), 300)
    u = rng.dirichlet(np.ones(3), 300)
    position = np.einsum("nk,nkj->nj", u, scene.triangles[triangle])
    normal = -position / np.linalg.norm(position, axis=1, keepdims=True)   # inwards
    k = 100
    radiance = gather.radiance_estimate(photon_map, position, normal,
                                        np.full((300, 3), rho), k=k, max_radius=0.3)
    estimate = radiance.mean(axis=0) * (k - 1) / k
    low, high = furnace_bounds(scene)
    mean_k, var_k = hits_distribution(rho, 10**6)
    sigma = np.sqrt(var_k / n) / mean_k * high
    assert np.all(estimate > low - 4 * sigma) and np.all(estimate < high + 4 * sigma), (
        estimate, furnace_radiance(rho, 1.0, 1.0))


def test_furnace_render_rho_09(tmp_path):
    """The full renderer inside the furnace: direct light by shadow rays plus the map's
    indirect photons gives the closed form in every pixel; the image mean within 4
    standard errors of the stored power plus the tessellation interval and the k/(k-1)
    bias of the k-nearest estimate (1%)."""
    rho, n = 0.9, 20_000
    scene = furnace(rho)
    result = render(scene, RenderSettings(photons=n, k=100, spp=2, width=12, height=12,
                                          seed=24, max_bounces=2000, workers=2))
    assert np.all(np.isfinite(result.image))
    low, high = furnace_bounds(scene)
    mean_k, var_k = hits_distribution(rho, 10**6)
    sigma = np.sqrt(var_k / n) / mean_k * high
    mean = result.image.astype(np.float64).mean(axis=(0, 1))
    assert np.all(mean > low - 4 * sigma) and np.all(mean < high * 1.011 + 4 * sigma), (
        mean, low, high)


@pytest.mark.slow
def test_furnace_rho_0999_without_a_cap(scatter, gather, store):
    """rho = 0.999: about 1000 hits a photon; with the cap out of the way the stored power
    is Phi / (1 - rho) within 4 standard errors (about 11 s on 2 cores)."""
    rho, n = 0.999, 2000
    scene = furnace(rho)
    records, stats = shoot(scatter, scene, n, seed=25, max_bounces=40_000)
    assert stats.cut == 0 and stats.escaped == 0
    assert records.bounces.max() == 255          # saturated: "255 or more"
    mean_k, var_k = hits_distribution(rho, 10**6)
    stored = records.power.sum(axis=0)
    assert np.all(np.abs(stored - 4 * np.pi * mean_k) < 4 * 4 * np.pi * np.sqrt(var_k / n))


# 2. Zero albedo, black scenes, a light facing away

def closed_box(reflectance, light=None):
    return scene_from_dict({
        "camera": {"position": [0, 0, 0.9], "look_at": [0, 0, 0], "fov": 60,
                   "width": 8, "height": 8},
        "materials": {"wall": {"diffuse": reflectance}},
        "shapes": [{"type": "cube", "material": "wall"}],
        "lights": [light or {"type": "point", "position": [0.1, 0.2, -0.3],
                             "intensity": [1, 1, 1]}]})


def test_zero_albedo_gives_a_black_image_not_nan():
    """A closed box of reflectance 0: no diffuse surface, so no map; the image is 0."""
    scene = closed_box(0.0)
    result = render(scene, RenderSettings(photons=5000, spp=1, workers=1))
    assert np.array_equal(result.image, np.zeros_like(result.image))
    assert any("left out" in line for line in result.plan)


def test_zero_albedo_photon_pass_absorbs_everything(scatter):
    """Photons that reach a black wall are absorbed at once: none stored, all absorbed."""
    records, stats = shoot(scatter, closed_box(0.0), 3000, seed=26, max_bounces=10)
    assert len(records) == 0 and stats.absorbed == 3000 and stats.cut == 0


def test_light_facing_away_from_everything():
    """An area light over a floor, emitting upwards into the void: every photon escapes,
    the map is empty, the floor gets no direct light (cos_y = 0 behind the light) and
    the light is seen from behind, where it does not emit. The image is exactly 0."""
    scene = scene_from_dict({
        "camera": {"position": [0, 0.6, 3], "look_at": [0, 0.4, 0], "fov": 50,
                   "width": 12, "height": 12},                 # the lamp seen from below
        "materials": {"floor": {"diffuse": 0.8},
                      "lamp": {"diffuse": 0.0, "emission": 5.0}},
        "shapes": [{"type": "rectangle", "material": "floor",
                    "rotate": {"axis": "x", "degrees": -90}, "scale": 2},
                   {"type": "rectangle", "material": "lamp", "translate": [0, 1, 0],
                    "rotate": {"axis": "x", "degrees": -90}, "scale": 0.3}]})
    result = render(scene, RenderSettings(photons=4000, spp=2, workers=1))
    assert result.photon_stats.stored == 0
    assert result.photon_stats.escaped == result.photon_stats.emitted == 4000
    assert np.array_equal(result.image, np.zeros_like(result.image))


# 3. Index of refraction, total internal reflection, grazing incidence

IORS = [1.0, 1.0001, 1.33, 2.5, 4.0]


@pytest.mark.parametrize("ior", IORS)
def test_glass_ball_in_the_furnace_loses_no_power(scatter, ior):
    """A lossless glass ball (transmission 1) inside the grey furnace only redirects
    photons, whatever its index: E[stored] = Phi / (1 - rho), as without it. Tolerance:
    4 standard errors of the hit count K (the glass hits store nothing and cost nothing).
    At a high index a photon can be caught by total internal reflection in the faceted
    ball until the bounce cap cuts it (0 to 2 of 20,000 photons at index 4, over seeds
    0-7, before and after the photon pass was rewritten): at most 1 in 2,000 may be cut.
    """
    rho, n = 0.5, 20_000
    ball = {"type": "sphere", "material": "glass", "center": [0.4, 0.1, -0.2],
            "radius": 0.3, "subdivisions": 3}
    scene = furnace(rho, extra_shapes=[ball],
                    extra_materials={"glass": {"transmission": 1.0, "ior": ior}})
    records, stats = shoot(scatter, scene, n, seed=27, max_bounces=1000)
    assert all_finite(records.position, records.power, records.direction)
    assert np.allclose(np.linalg.norm(records.direction, axis=1), 1.0, atol=1e-9)
    assert stats.cut <= n // 2000 and stats.escaped == 0 and stats.refracted > 0
    mean_k, var_k = hits_distribution(rho, 10**6)
    stored = records.power.sum(axis=0)
    assert np.all(np.abs(stored - 4 * np.pi * mean_k) < 4 * 4 * np.pi * np.sqrt(var_k / n))


def test_index_one_glass_vanishes_from_the_photon_map(scatter):
    """Glass of index 1.0 bends nothing and reflects nothing (F = 0): the photons' first
    hits on the floor are those of the scene without the glass, to the ray offset
    (1e-5 of the scene size at each of its two crossings)."""
    def scene(with_glass):
        shapes = [{"type": "rectangle", "material": "floor",
                   "rotate": {"axis": "x", "degrees": -90}, "scale": 3}]
        if with_glass:
            shapes.append({"type": "sphere", "material": "glass", "center": [0, 0.6, 0],
                           "radius": 0.4, "subdivisions": 3})
        return scene_from_dict({
            "camera": {"position": [0, 2, 4], "look_at": [0, 0, 0], "fov": 40,
                       "width": 8, "height": 8},
            "materials": {"floor": {"diffuse": 0.5},
                          "glass": {"transmission": 1.0, "ior": 1.0}},
            "shapes": shapes,
            "lights": [{"type": "point", "position": [0.05, 1.5, 0.02], "intensity": 1}]})

    n = 5000
    plain, _ = shoot(scatter, scene(False), n, seed=28, max_bounces=1)
    glass, stats = shoot(scatter, scene(True), n, seed=28, max_bounces=3)
    first = glass.bounces == np.where(glass.path == scatter.CAUSTIC, 2, 0)
    first &= glass.path != scatter.INDIRECT
    assert stats.refracted > 0
    # The same photons leave the light in both scenes (the same seed), and each meets the
    # floor where it would without the glass. (A photon grazing the ball's rim, where the
    # smooth normal leans past the ray, once took cos(theta_i) = 0 for total reflection:
    # specular.dielectric_interface turns to the facet's normal there.)
    # Matched one to one by nearest position:
    from scipy.spatial import cKDTree

    distance, index = cKDTree(plain.position).query(glass.position[first])
    assert np.all(distance < 1e-3)
    assert len(np.unique(index)) == int(first.sum()) == len(plain)
    assert np.allclose(plain.power[index].sum(axis=0), glass.power[first].sum(axis=0))


def glass_over_floor(ior=None):
    """A floor and a back wall lit by a point light, with a glass ball (if ``ior``)."""
    shapes = [{"type": "rectangle", "material": "floor",
               "rotate": {"axis": "x", "degrees": -90}, "scale": 2},
              {"type": "rectangle", "material": "floor", "translate": [0, 1, -1], "scale": 2}]
    if ior is not None:
        shapes.append({"type": "sphere", "material": "glass", "center": [0, 0.4, 0],
                       "radius": 0.4, "subdivisions": 4})
    return scene_from_dict({
        "camera": {"position": [0, 1.2, 3], "look_at": [0, 0.3, 0], "fov": 40,
                   "width": 32, "height": 32},
        "materials": {"floor": {"diffuse": 0.6},
                      "glass": {"transmission": 1.0, "ior": ior or 1.5}},
        "shapes": shapes,
        "lights": [{"type": "point", "position": [0.3, 2.0, 0.5], "intensity": 3}]},
        path=f"glass-{ior}")


def test_index_one_glass_vanishes_from_the_image():
    """Through the renderer: a glass ball of index 1.0 bends nothing (F = 0, w_t = 1), and
    the light its shadow rays miss comes back through the caustic map. Without bias the
    relative MSE between the image with the ball and the one without is the mean of each
    one's noise (half the relative MSE between two of its seeds); it must stay below the
    sum of the two (measured, seeds 1-3: 1.4e-3 against noise of 1.1e-3 to 1.8e-3 each).
    A ball of index 1.5 is plainly seen (its difference is many times the noise)."""
    settings = dict(photons=20_000, k=50, spp=4, caustic_photons=50_000, workers=2)

    def image(ior, seed):
        return render(glass_over_floor(ior), RenderSettings(seed=seed, **settings)).image

    plain, vanished = image(None, 1), image(1.0, 1)
    noise_plain = relative_mse(image(None, 2), plain)
    noise_vanished = relative_mse(image(1.0, 2), vanished)
    difference = relative_mse(vanished, plain)
    assert difference < noise_plain + noise_vanished, (difference, noise_plain,
                                                       noise_vanished)
    assert relative_mse(image(1.5, 1), plain) > 5 * noise_plain


def white_furnace(tmp_path, ior):
    """A closed sphere (R = 2 m) whose wall both emits L_e = 1 inwards and reflects
    rho = 0.5, so the radiance is L_e / (1 - rho) = 2 everywhere inside; with a lossless
    glass ball of index ``ior`` (None: no ball)."""
    import trimesh

    sphere = trimesh.creation.icosphere(subdivisions=3)
    faces = sphere.faces[:, ::-1]                       # wound inwards: it emits inwards
    write_obj(tmp_path / "inward.obj", sphere.vertices, faces)
    shapes = [{"type": "mesh", "file": "inward.obj", "material": "wall", "scale": 2.0}]
    if ior is not None:
        shapes.append({"type": "sphere", "material": "glass", "center": [0.2, -0.3, -0.6],
                       "radius": 0.5, "subdivisions": 4})
    return scene_from_dict({
        "camera": {"position": [0, 0, 1.2], "look_at": [0, 0, 0], "fov": 60,
                   "width": 24, "height": 24},
        "materials": {"wall": {"diffuse": 0.5, "emission": 1.0},
                      "glass": {"transmission": 1.0, "ior": ior or 1.5}},
        "shapes": shapes}, path=tmp_path / "white-furnace.toml")


@pytest.mark.parametrize("ior", IORS[1:])
def test_lossless_glass_is_invisible_in_a_white_furnace(tmp_path, ior):
    """Where the radiance is the same in every place and direction, a lossless dielectric
    changes nothing: radiance / n^2 is kept through every refraction, and reflection and
    refraction share the same L. Through the whole renderer (mirror and glass recursion
    with 1/eta^2, the caustic map where shadow rays meet glass, final gathering from the
    global map) the image is L = 2: its mean within 1.5%, the pixels that see the ball
    within 3%. Measured over seeds 1-8 at each index: the image mean is off by at most
    0.1%, with a spread (sd) of at most 0.34%; the ball's by at most 0.2%, spread 0.65%:
    each bound is more than 4 sd away. Final gathering makes the test this sharp: looked up
    directly, the mean of the ~100 pixels on the ball spreads by 2% (sd 0.040) at
    n = 1.33 and by 1.2% at n = 1.0001, for the pixels share photon neighbourhoods and
    their noise does not average away."""
    scene = white_furnace(tmp_path, ior)
    result = render(scene, RenderSettings(photons=20_000, k=50, spp=4, gather_rays=32,
                                          caustic_photons=20_000, seed=1, workers=2))
    image = result.image[..., 0].astype(np.float64)
    assert np.all(np.isfinite(result.image))
    assert abs(image.mean() - 2.0) < 0.03, image.mean()
    camera = scene.camera
    pixel = np.arange(camera.width * camera.height)
    origin, direction = eye_rays(camera, pixel, np.full((len(pixel), 2), 0.5))
    hits = RayTracer(scene, workers=1).intersect(origin, direction)
    on_ball = hits.material == list(m.name for m in scene.materials).index("glass")
    assert on_ball.sum() > 30
    assert abs(image.ravel()[on_ball].mean() - 2.0) < 0.06, image.ravel()[on_ball].mean()


@pytest.mark.parametrize("ior", IORS)
def test_fresnel_at_normal_incidence_and_reciprocity(specular, ior):
    """F(0) = ((eta - 1) / (eta + 1))^2; F is the same seen from either side of the
    interface (F(theta_i, eta) = F(theta_t, 1/eta)), to 1e-8: near grazing
    cos_t = sqrt(1 - sin^2) carries a rounding of ~1e-16 / cos^2 (1e-4 relative at
    cos = 1e-6, where F itself is 1e-11 at eta = 1); Snell's law holds to 1e-12."""
    eta = np.full(200, ior)
    assert np.allclose(specular.fresnel_dielectric(np.ones(1), ior),
                       ((ior - 1) / (ior + 1)) ** 2, rtol=1e-12, atol=1e-300)
    cos_i = np.linspace(1e-6, 1.0, 200)
    sin_i = np.sqrt(1 - cos_i**2)
    direction = np.stack([sin_i, np.zeros(200), -cos_i], axis=1)
    normal = np.tile([0.0, 0.0, 1.0], (200, 1))
    refracted, total = specular.refract(direction, normal, eta)
    assert not np.any(total)                     # entering a denser (or equal) medium
    assert np.allclose(np.linalg.norm(refracted, axis=1), 1.0, atol=1e-12)
    assert np.allclose(np.hypot(refracted[:, 0], refracted[:, 1]) * ior, sin_i, atol=1e-12)
    cos_t = -refracted[:, 2]
    assert np.allclose(specular.fresnel_dielectric(cos_i, eta),
                       specular.fresnel_dielectric(cos_t, 1.0 / eta), atol=1e-8)


@pytest.mark.parametrize("ior", [1.0001, 1.33, 2.5, 4.0])
def test_total_internal_reflection_at_and_past_the_critical_angle(specular, ior):
    """Leaving glass (eta = 1/ior) at sin(theta) = 1/ior: exactly at the critical angle,
    and 1e-9 and 1e-3 rad past it, F = 1 and the direction is the mirror one, unit
    length; 1e-6 rad before it, F < 1 and the refracted ray is nearly tangent."""
    critical = np.arcsin(1.0 / ior)
    angles = np.array([critical, critical + 1e-9, critical + 1e-3, critical - 1e-6])
    direction = np.stack([np.sin(angles), np.zeros(4), -np.cos(angles)], axis=1)
    normal = np.tile([0.0, 0.0, 1.0], (4, 1))
    eta = np.full(4, 1.0 / ior)
    fresnel = specular.fresnel_dielectric(np.cos(angles), eta)
    refracted, total = specular.refract(direction, normal, eta)
    assert np.all(np.isfinite(fresnel)) and np.all(np.isfinite(refracted))
    assert np.allclose(np.linalg.norm(refracted, axis=1), 1.0, atol=1e-12)
    mirror = direction * [1, 1, -1]
    # At the critical angle itself sin^2(theta_t) = 1 up to one rounding: F is 1 either way
    assert fresnel[0] == pytest.approx(1.0, abs=1e-6)
    assert np.all(total[1:3]) and np.all(fresnel[1:3] == 1.0)
    assert np.allclose(refracted[1:3], mirror[1:3], atol=1e-12)
    assert not total[3] and fresnel[3] < 1.0
    assert abs(refracted[3, 2]) < 0.01           # just under the surface


@pytest.mark.parametrize("ior", IORS)
def test_grazing_incidence(specular, ior):
    """cos(theta) = 0 exactly, 1e-300, 1e-12 and 1e-6, from either side. Every F is
    finite and in [0, 1], every direction finite and unit length. F(0) = 1. Entering
    (eta > 1) F tends to 1 as F ~ 1 - 2 cos (1 + eta^2) / sqrt(eta^2 - 1) (the first
    order of the Fresnel equations at grazing; checked with a factor 1.5 of slack);
    leaving (eta < 1) it is total internal reflection, F = 1; at eta = 1 there is no
    interface and F < 1e-9 at cos = 1e-6, while below 1e-8 cos^2 vanishes beside 1 and
    the ray counts as grazing (F = 1: reflected and refracted are then the same
    direction, along the surface)."""
    cos_i = np.array([0.0, 1e-300, 1e-12, 1e-6])
    for eta in (ior, 1.0 / ior):
        fresnel = specular.fresnel_dielectric(cos_i, np.full(4, eta))
        assert np.all(np.isfinite(fresnel)) and np.all((fresnel >= 0) & (fresnel <= 1))
        assert fresnel[0] == 1.0
        if eta > 1.0:
            slope = 2.0 * (1 + eta**2) / np.sqrt(eta**2 - 1)
            assert np.all(fresnel[1:] >= 1.0 - 1.5 * slope * cos_i[1:])
        elif eta < 1.0:
            assert np.all(fresnel == 1.0)
        else:
            assert fresnel[3] < 1e-9 and np.all(fresnel[1:3] == 1.0)
        sin_i = np.sqrt(1 - cos_i**2)
        direction = np.stack([sin_i, np.zeros(4), -cos_i], axis=1)
        refracted, _ = specular.refract(direction, np.tile([0.0, 0, 1], (4, 1)),
                                      np.full(4, eta))
        assert np.all(np.isfinite(refracted))
        assert np.allclose(np.linalg.norm(refracted, axis=1), 1.0, atol=1e-12)


def test_grazing_photons_and_shadow_rays_on_a_plane():
    """A point light exactly in the plane of the floor (cos = 0 at every floor point) and
    one just above it: the first gives a black floor, not NaN; the second a finite image."""
    def scene(height):
        return scene_from_dict({
            "camera": {"position": [0, 3, 3], "look_at": [0, 0, 0], "fov": 50,
                       "width": 10, "height": 10},
            "materials": {"floor": {"diffuse": 0.7}},
            "shapes": [{"type": "rectangle", "material": "floor",
                        "rotate": {"axis": "x", "degrees": -90}}],
            "lights": [{"type": "point", "position": [1.5, height, 0], "intensity": 1}]})
    flat = render(scene(0.0), RenderSettings(photons=3000, spp=2, workers=1))
    assert np.array_equal(flat.image, np.zeros_like(flat.image))
    low = render(scene(1e-6), RenderSettings(photons=3000, spp=2, workers=1))
    assert np.all(np.isfinite(low.image)) and low.image.max() > 0


# 4. Scale

@pytest.mark.parametrize("factor", [1e-4, 1e4])
def test_cornell_scaled_renders_the_same_image(factor):
    """Ray offsets are relative to the scene's size, so the Cornell box at 1e-4 or 1e4
    times its size renders the image it renders at scale 1 (same seed, so the same
    random numbers: what differs is float32 rounding at Embree). Measured: relative MSE
    ~1e-9; bound 1e-6, far below the noise between two seeds (relative MSE > 1e-2; the
    light's edge pixels dominate it). An absolute offset of 1e-5 m instead fails it by
    orders of magnitude (measured: relative MSE 1e-2 at 1e-4, 1.7 at 1e4)."""
    scene = load_scene("cornell")
    settings = RenderSettings(photons=20_000, k=50, spp=2, width=24, height=24, seed=3,
                              workers=2)
    base = render(scene, settings).image
    other_seed = render(scene, RenderSettings(**{**settings.__dict__, "seed": 4})).image
    scaled = render(scene.scaled(factor), settings).image
    noise = relative_mse(other_seed, base)
    assert noise > 1e-2
    assert relative_mse(scaled, base) < 1e-6, (relative_mse(scaled, base), noise)


# 5. Tiny and huge lights

def lamp_over_floor(side, emission, width=16):
    """A square lamp of side ``side`` [m] facing down, 1 m over a 4 m floor, rho = 0.5."""
    return scene_from_dict({
        "camera": {"position": [0, 4, 0.001], "look_at": [0, 0, 0], "fov": 40,
                   "width": width, "height": width},
        "materials": {"floor": {"diffuse": 0.5}, "lamp": {"emission": emission}},
        "shapes": [{"type": "rectangle", "material": "floor",
                    "rotate": {"axis": "x", "degrees": -90}, "scale": 2},
                   {"type": "rectangle", "material": "lamp", "translate": [0, 1, 0],
                    "rotate": {"axis": "x", "degrees": 90}, "scale": side / 2}]})


def test_tiny_area_light_tends_to_a_point_lambertian_emitter():
    """A lamp of area 1e-6 m^2 (side 1e-3 m) of power Phi = pi A L_e = pi W: seen from the
    floor it is a point with intensity I(theta) = (Phi / pi) cos(theta), so the floor's
    radiance is rho/pi E with E = (Phi / pi) h^2 / d^4 (h = 1 m, d the distance to the
    lamp). Direct light only (no photons). The closed form is averaged over an 8 x 8 grid
    in each pixel, as the image averages its 256 jittered samples. Tolerance 2%: the
    lamp's finite size changes E by (side/d)^2 ~ 1e-6; the jitter's noise is up to
    0.5% (256 samples over a footprint where E varies by up to 30%), 4 of those."""
    side = 1e-3
    scene = lamp_over_floor(side, 1.0 / side**2)
    assert scene.area_lights[0].area == pytest.approx(1e-6)
    result = render(scene, RenderSettings(photons=0, spp=256, seed=5, workers=1))
    camera = scene.camera
    grid = (np.arange(8) + 0.5) / 8
    jitter = np.stack(np.meshgrid(grid, grid), axis=-1).reshape(-1, 2)     # (64, 2)
    pixel = np.repeat(np.arange(camera.width * camera.height), len(jitter))
    origin, direction = eye_rays(camera, pixel, np.tile(jitter, (camera.width
                                                                 * camera.height, 1)))
    floor = origin - (origin[:, 1] / direction[:, 1])[:, None] * direction
    d2 = np.sum((floor - [0, 1, 0]) ** 2, axis=1)
    h = 1.0
    expected = (0.5 / np.pi * h**2 / d2**2).reshape(-1, len(jitter)).mean(axis=1)
    image = result.image[..., 0].ravel().astype(np.float64)
    corner = np.abs(floor[:, [0, 2]]).max(axis=1).reshape(-1, len(jitter)).max(axis=1)
    inside = corner < 1.99                                       # pixels wholly on the floor
    assert np.allclose(image[inside], expected[inside], rtol=0.02)


def test_light_power_scales_the_image_linearly():
    """The same scene with L_e times 1e-6 and 1e6: the same photons (their counts and
    Russian roulette depend on ratios of power), so image / factor is the image at
    factor 1 to float32 rounding (rtol 1e-5)."""
    data = scene_data("cornell")
    images = {}
    for factor in (1e-6, 1.0, 1e6):
        changed = {**data, "materials": {**data["materials"]}}
        light = dict(changed["materials"]["light"])
        light["emission"] = [value * factor for value in light["emission"]]
        changed["materials"]["light"] = light
        scene = scene_from_dict(changed, path="cornell-power")
        images[factor] = render(scene, RenderSettings(photons=10_000, k=50, spp=1,
                                                      width=16, height=16, seed=6,
                                                      workers=2)).image
    base = images[1.0].astype(np.float64)
    assert base.max() > 0
    for factor in (1e-6, 1e6):
        assert np.allclose(images[factor] / factor, base, rtol=1e-5, atol=1e-7 * base.max())


# 6. Photon counts

def point_map(store, position, power=1e-3, normal=(0.0, 1.0, 0.0)):
    from photonmap.scatter import PhotonRecords

    n = len(position)
    normal = np.tile(normal, (n, 1))
    return store.PhotonMap.from_records(PhotonRecords(
        np.asarray(position, dtype=np.float64), -normal, np.full((n, 3), power), normal,
        np.ones(n, np.uint8), np.full(n, 2, np.uint8)))


def test_k_larger_than_the_number_of_photons(gather, store):
    """10 photons and k = 1000: the disc is the whole max_radius, so E = (sum of the
    photons within it) / (pi max_radius^2), exactly; outside every photon's reach, 0."""
    rng = np.random.default_rng(7)
    position = np.zeros((10, 3))
    position[:, [0, 2]] = rng.uniform(-0.05, 0.05, (10, 2))
    photon_map = point_map(store, position)
    query = np.array([[0.0, 0, 0], [5.0, 0, 0]])
    normal = np.tile([0.0, 1, 0], (2, 1))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        irradiance, radius = gather.irradiance_estimate(photon_map, query, normal, k=1000,
                                                        max_radius=0.2)
    assert np.allclose(irradiance[0], 10 * 1e-3 / (np.pi * 0.2**2), rtol=1e-6)
    assert np.array_equal(irradiance[1], np.zeros(3))
    assert np.allclose(radius, 0.2)


def test_all_photons_at_one_point(gather, store):
    """500 photons on one point. At that point the k-th distance is 0: the radius floor
    (1e-4 max_radius) keeps E = 50 dPhi / (pi floor^2) finite; at 0.01 from it, the disc
    reaches the pile and its k-th photon, which sets r, is left out: E = 49 dPhi /
    (pi 0.01^2); beyond max_radius, 0."""
    photon_map = point_map(store, np.tile([0.3, 0.0, 0.2], (500, 1)))
    query = np.array([[0.3, 0, 0.2], [0.31, 0, 0.2], [0.9, 0, 0.2]])
    normal = np.tile([0.0, 1, 0], (3, 1))
    total = 500 * 1e-3
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        irradiance, radius = gather.irradiance_estimate(photon_map, query, normal, k=50,
                                                        max_radius=0.1)
    assert np.all(np.isfinite(irradiance))
    assert irradiance[0, 0] == pytest.approx(50 * 1e-3 / (np.pi * (1e-5) ** 2), rel=1e-6)
    assert irradiance[1, 0] == pytest.approx(49 * 1e-3 / (np.pi * 0.01**2), rel=1e-5)
    assert np.array_equal(irradiance[2], np.zeros(3))
    # 49 of the 500 count (the 50th sets the radius): the estimate holds 49/500 of the
    # pile's power
    assert irradiance[1, 0] * np.pi * radius[1] ** 2 == pytest.approx(total * 49 / 500,
                                                                      rel=1e-5)


def test_one_photon_and_no_photon():
    """One photon, and a photon budget too small for the dimmer lights: finite images,
    no warning; with 0 photons the map is left out and the image is direct light alone."""
    scene = load_scene("cornell")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        one = render(scene, RenderSettings(photons=1, k=10, spp=1, width=8, height=8,
                                           workers=1))
        none = render(scene, RenderSettings(photons=0, k=10, spp=1, width=8, height=8,
                                            workers=1))
    assert np.all(np.isfinite(one.image)) and np.all(np.isfinite(none.image))
    assert one.photon_stats.emitted == 1
    assert none.photon_map is None


def test_empty_map_and_empty_queries(gather, store):
    """A map of no photon gives 0 everywhere; no query point gives an empty answer."""
    empty = point_map(store, np.zeros((0, 3)))
    assert len(empty) == 0
    irradiance, _ = gather.irradiance_estimate(empty, np.zeros((4, 3)),
                                               np.tile([0.0, 1, 0], (4, 1)), k=10,
                                               max_radius=0.1)
    assert np.array_equal(irradiance, np.zeros((4, 3)))
    some = point_map(store, np.zeros((3, 3)))
    irradiance, radius = gather.irradiance_estimate(some, np.zeros((0, 3)),
                                                    np.zeros((0, 3)), k=10, max_radius=0.1)
    assert irradiance.shape == (0, 3) and radius.shape == (0,)


# 7. Geometry

def write_obj(path, vertices, faces):
    lines = [f"v {x} {y} {z}" for x, y, z in vertices]
    lines += ["f " + " ".join(str(i + 1) for i in face) for face in faces]
    path.write_text("\n".join(lines) + "\n")
    return path


def mesh_scene(tmp_path, vertices, faces, material="white", light_height=0.8):
    write_obj(tmp_path / "mesh.obj", vertices, faces)
    return scene_from_dict({
        "camera": {"position": [0, 0.5, 3], "look_at": [0, 0, 0], "fov": 50,
                   "width": 12, "height": 12},
        "materials": {"white": {"diffuse": 0.7}, "red": {"diffuse": [0.7, 0.1, 0.1]},
                      "glass": {"transmission": 1.0, "ior": 1.5}},
        "shapes": [{"type": "rectangle", "material": "white", "translate": [0, -1, 0],
                    "rotate": {"axis": "x", "degrees": -90}, "scale": 2},
                   {"type": "mesh", "material": material, "file": "mesh.obj"}],
        "lights": [{"type": "point", "position": [0.2, light_height, 0.3],
                    "intensity": 1}]}, path=tmp_path / "scene.toml")


SQUARE = [(-0.5, -0.5, 0), (0.5, -0.5, 0), (0.5, 0.5, 0), (-0.5, 0.5, 0)]


def render_finite(scene):
    result = render(scene, RenderSettings(photons=5000, k=20, spp=2, workers=1))
    assert np.all(np.isfinite(result.image))
    records_power = result.photon_map.power if result.photon_map is not None else []
    assert np.all(np.isfinite(records_power))
    return result


def test_degenerate_triangles_are_dropped(tmp_path):
    """A mesh with a zero-area triangle (three collinear points) and one with a repeated
    vertex: they cannot be hit and have no normal. The scene keeps only the good
    triangles and renders without NaN."""
    vertices = SQUARE + [(1.5, -0.5, 0), (2.5, -0.5, 0)]    # collinear with corner 0
    scene = mesh_scene(tmp_path, vertices, [(0, 1, 2), (0, 2, 3), (0, 4, 5), (1, 1, 2)])
    assert len(scene.triangles) == 2 + 2          # the floor's two, the square's two
    render_finite(scene)


def test_a_mesh_of_only_degenerate_triangles_is_refused(tmp_path):
    with pytest.raises(Exception, match=r"mesh.obj.*zero area"):
        mesh_scene(tmp_path, [(0, 0, 0), (1, 0, 0), (2, 0, 0)], [(0, 1, 2)])


def test_duplicate_and_coplanar_overlapping_faces(tmp_path):
    """The square twice (duplicate faces), and a red square over a white one in the same
    plane (z-fighting): either face is a right answer, the image is finite, and every
    pixel of the overlap is one of the two colours' answers (never a mix made of NaN)."""
    render_finite(mesh_scene(tmp_path, SQUARE, [(0, 1, 2), (0, 2, 3)] * 2))
    write_obj(tmp_path / "red.obj", SQUARE, [(0, 1, 2), (0, 2, 3)])
    data = {"camera": {"position": [0, 0, 3], "look_at": [0, 0, 0], "fov": 30,
                       "width": 10, "height": 10},
            "materials": {"white": {"diffuse": 0.7}, "red": {"diffuse": [0.7, 0.1, 0.1]}},
            "shapes": [{"type": "mesh", "material": "white", "file": "red.obj"},
                       {"type": "mesh", "material": "red", "file": "red.obj"}],
            "lights": [{"type": "point", "position": [0, 0, 2], "intensity": 1}]}
    result = render_finite(scene_from_dict(data, path=tmp_path / "overlap.toml"))
    green_over_red = result.image[..., 1] / np.maximum(result.image[..., 0], 1e-30)
    lit = result.image[..., 0] > 0
    assert np.all(np.isclose(green_over_red[lit], 1.0, rtol=1e-4)
                  | np.isclose(green_over_red[lit], 0.1 / 0.7, rtol=1e-4))


def test_open_glass_mesh(tmp_path, scatter):
    """A glass mesh that is not closed (a single square of glass, and an open box):
    photons enter and never leave by the same surface; the photon pass stays finite and
    loses no power besides what escapes or is absorbed at the floor."""
    box = [(-0.5, -0.5, -0.5), (0.5, -0.5, -0.5), (0.5, 0.5, -0.5), (-0.5, 0.5, -0.5),
           (-0.5, -0.5, 0.5), (0.5, -0.5, 0.5), (0.5, 0.5, 0.5), (-0.5, 0.5, 0.5)]
    open_box = [(0, 2, 1), (0, 3, 2), (0, 1, 5), (0, 5, 4), (1, 2, 6), (1, 6, 5),
                (2, 3, 7), (2, 7, 6)]                    # no top, no bottom
    for vertices, faces in [(SQUARE, [(0, 1, 2), (0, 2, 3)]), (box, open_box)]:
        scene = mesh_scene(tmp_path, vertices, faces, material="glass", light_height=0.9)
        records, stats = shoot(scatter, scene, 5000, seed=8, max_bounces=200)
        assert all_finite(records.position, records.power, records.direction)
        assert stats.refracted > 0
        render_finite(scene)


# 8. Corners and thin walls

def two_chambers(thickness):
    """A closed box split in two by a wall of the given thickness at x = 0 (a cube that
    pokes out of the box on every side, so there is no seam); the light is on the left."""
    return scene_from_dict({
        "camera": {"position": [0.5, 0, 0.9], "look_at": [0, 0, 0], "fov": 60,
                   "width": 8, "height": 8},
        "materials": {"white": {"diffuse": 0.8}},
        "shapes": [{"type": "cube", "material": "white"},
                   {"type": "cube", "material": "white",
                    "scale": [thickness / 2, 1.01, 1.01]}],
        "lights": [{"type": "point", "position": [-0.5, 0.1, 0.2], "intensity": 1}]})


def test_thin_wall_does_not_leak(scatter, gather, store):
    """A wall 0.002 m thick, ten times thinner than the gather radius: no photon reaches
    the dark chamber through the geometry, and on the wall's dark face the estimate is
    exactly 0 because the normal test rejects the lit face's photons; with the normal
    test off (normal_cos = -1) they leak through, the bias the test prevents."""
    thickness = 0.002
    scene = two_chambers(thickness)
    records, stats = shoot(scatter, scene, 20_000, seed=9, max_bounces=50)
    assert stats.escaped == 0
    assert np.all(records.position[:, 0] < thickness / 2 + 1e-4)
    photon_map = store.PhotonMap.from_records(records)
    rng = np.random.default_rng(10)
    query = np.column_stack([np.full(50, thickness / 2), rng.uniform(-0.8, 0.8, (50, 2))])
    normal = np.tile([1.0, 0, 0], (50, 1))                # the dark face looks to +x
    kept, _ = gather.irradiance_estimate(photon_map, query, normal, k=50, max_radius=0.02)
    leaked, _ = gather.irradiance_estimate(photon_map, query, normal, k=50,
                                           max_radius=0.02, normal_cos=-1.0)
    assert np.array_equal(kept, np.zeros_like(kept))
    assert np.all(leaked.mean(axis=0) > 0)


def circle_fraction_inside(d, r):
    """The fraction of a disc of radius r, centred d from a straight edge, on its side."""
    d = np.minimum(d, r)
    segment = r * r * np.arccos(d / r) - d * np.sqrt(r * r - d * d)
    return 1.0 - segment / (np.pi * r * r)


def test_edge_bias_is_the_missing_part_of_the_disc(gather, store):
    """Photons of density lambda on the half-plane x <= 0. With a fixed disc (k larger
    than any disc holds, so r = max_radius) the estimate at distance d from the edge is
    lambda times the fraction of the disc on the photons' side: 1/2 at the edge, 1 at
    d >= r. The bias is shown, not hidden. Tolerance: 4 Poisson standard errors of the
    count in the disc (about 17,000 photons: 0.8%)."""
    rng = np.random.default_rng(11)
    n = 400_000                                        # photons on [-0.3, 0] x [-0.3, 0.3]
    position = np.column_stack([-0.3 * rng.random(n), np.zeros(n),
                                0.6 * rng.random(n) - 0.3])
    density = n / 0.18
    photon_map = point_map(store, position, power=1.0)
    r = 0.05
    d = np.array([0.0, 0.01, 0.025, 0.04, 0.05, 0.1])
    query = np.column_stack([-d, np.zeros(len(d)), np.zeros(len(d))])
    irradiance, radius = gather.irradiance_estimate(photon_map, query,
                                                    np.tile([0.0, 1, 0], (len(d), 1)),
                                                    k=40_000, max_radius=r)
    assert np.allclose(radius, r)
    expected = density * circle_fraction_inside(d, r)
    sigma = np.sqrt(expected * np.pi * r * r) / (np.pi * r * r)
    assert np.all(np.abs(irradiance[:, 0] - expected) < 4 * sigma), (irradiance[:, 0],
                                                                     expected)
    assert irradiance[0, 0] < 0.55 * density              # half the light at the edge


def test_corner_normal_test_keeps_the_wall_out(gather, store):
    """A corner: a floor (y = 0, x >= 0, normal +y) with lambda_f photons per m^2 meets a
    wall (x = 0, y >= 0, normal +x) with lambda_w = 3 lambda_f. On the floor at distance
    d from the corner the sphere of radius r holds floor photons on the part of its disc
    with x >= 0, pi r^2 f(d, r), and wall photons on a half disc of area
    pi (r^2 - d^2) / 2. With the normal test the estimate is lambda_f f(d, r) (the edge
    bias alone); without it the wall adds lambda_w (r^2 - d^2) / (2 r^2). Fixed disc
    (k beyond any disc's count), tolerance 4 Poisson standard errors."""
    rng = np.random.default_rng(16)
    n_floor, side = 300_000, 0.3                       # floor [0, 0.3] x [-0.3, 0.3]
    n_wall = 3 * n_floor                               # wall  [0, 0.3] x [-0.3, 0.3], 3x
    floor = np.column_stack([side * rng.random(n_floor), np.zeros(n_floor),
                             2 * side * rng.random(n_floor) - side])
    wall = np.column_stack([np.zeros(n_wall), side * rng.random(n_wall),
                            2 * side * rng.random(n_wall) - side])
    density = n_floor / (2 * side * side)
    from photonmap.scatter import PhotonRecords

    up, right = np.tile([0.0, 1, 0], (n_floor, 1)), np.tile([1.0, 0, 0], (n_wall, 1))
    photon_map = store.PhotonMap.from_records(PhotonRecords(
        np.concatenate([floor, wall]), -np.concatenate([up, right]),
        np.ones((n_floor + n_wall, 3)), np.concatenate([up, right]),
        np.ones(n_floor + n_wall, np.uint8), np.full(n_floor + n_wall, 2, np.uint8)))
    r = 0.05
    d = np.array([0.0, 0.02, 0.04, 0.08])
    query = np.column_stack([d, np.zeros(4), np.zeros(4)])
    normal = np.tile([0.0, 1, 0], (4, 1))
    kept, _ = gather.irradiance_estimate(photon_map, query, normal, k=60_000, max_radius=r)
    leaked, _ = gather.irradiance_estimate(photon_map, query, normal, k=60_000,
                                           max_radius=r, normal_cos=-1.0)
    floor_part = density * circle_fraction_inside(d, r)
    wall_part = 3 * density * np.maximum(r * r - d * d, 0) / (2 * r * r)
    for estimate, expected in [(kept[:, 0], floor_part), (leaked[:, 0], floor_part + wall_part)]:
        sigma = np.sqrt(expected * np.pi * r * r) / (np.pi * r * r)
        assert np.all(np.abs(estimate - expected) < 4 * sigma + 1e-9), (estimate, expected)


# 9. Bad input: refused before any photon is traced, one line, exit status 2

GOOD_SCENE = """
[camera]
position = [0, 0, 3]
look_at = [0, 0, 0]
fov = 40
width = 8
height = 8

[materials.white]
diffuse = 0.5

[[shapes]]
name = "floor"
type = "rectangle"
material = "white"

[[lights]]
type = "point"
position = [0, 0, 1]
intensity = 1
"""

BAD_SCENES = {
    # case: (replace this, with this, the entry named, a word of the reason)
    "malformed TOML": ("fov = 40", "fov = = 40", "toml", "not valid TOML"),
    "unknown key": ("diffuse = 0.5", "difuse = 0.5", "materials.white.difuse",
                    "unknown key"),
    "negative reflectance": ("diffuse = 0.5", "diffuse = -0.1",
                             "materials.white.diffuse", "[0, 1]"),
    "reflectance above 1": ("diffuse = 0.5", "diffuse = [0.5, 1.2, 0.5]",
                            "materials.white.diffuse", "[0, 1]"),
    "p_d + p_s + p_t > 1": ("diffuse = 0.5",
                            "diffuse = 0.5\nspecular = 0.4\ntransmission = 0.3",
                            "materials.white", "exceeds 1"),
    "NaN in a vector": ('material = "white"', 'material = "white"\ntranslate = [nan, 0, 0]',
                        "shapes[0] (floor).translate", "finite"),
    "Inf in a vector": ("position = [0, 0, 1]", "position = [0, 0, inf]",
                        "lights[0].position", "finite"),
    "NaN vertex in a mesh": ('type = "rectangle"', 'type = "mesh"\nfile = "nan.obj"',
                             "shapes[0] (floor).file", "NaN or Inf"),
    "missing mesh file": ('type = "rectangle"', 'type = "mesh"\nfile = "nowhere.obj"',
                          "shapes[0] (floor).file", "not found"),
    "size 0": ("width = 8", "width = 0", "camera.width", "between"),
    "negative intensity": ("intensity = 1", "intensity = -1", "lights[0].intensity",
                           "negative"),
    "bad render setting": ("[materials.white]", "[render]\nk = 0\n\n[materials.white]",
                           "render.k", "at least 1"),
    "wrong type of setting": ("[materials.white]",
                              '[render]\nphotons = "many"\n\n[materials.white]',
                              "render.photons", "whole number"),
}


@pytest.fixture
def nothing_traced(monkeypatch):
    """Fail the test if the command gets as far as building a ray tracer or rendering."""
    def refuse(*args, **kwargs):
        raise AssertionError("a photon was about to be traced")
    monkeypatch.setattr(commands, "render", refuse)
    monkeypatch.setattr(render_module, "RayTracer", refuse)


def write_bad_scene(tmp_path, case):
    old, new, _, _ = BAD_SCENES[case]
    assert old in GOOD_SCENE
    (tmp_path / "nan.obj").write_text("v 0 0 0\nv 1 0 0\nv nan 1 0\nf 1 2 3\n")
    path = tmp_path / "bad.toml"
    path.write_text(GOOD_SCENE.replace(old, new, 1))
    return path


def test_the_good_scene_loads(tmp_path):
    path = tmp_path / "good.toml"
    path.write_text(GOOD_SCENE)
    assert len(load_scene(path).triangles) == 2


@pytest.mark.parametrize("case", sorted(BAD_SCENES))
def test_bad_scene_is_refused_with_one_line_and_status_2(tmp_path, capsys, nothing_traced,
                                                         case):
    """The command line stops before any photon, with `photonmap: error: FILE: ENTRY:
    REASON` on one line of stderr and exit status 2."""
    _, _, entry, reason = BAD_SCENES[case]
    path = write_bad_scene(tmp_path, case)
    status = cli.main(["render", str(path), "--out", str(tmp_path / "x.png"),
                       "--no-progress"])
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert status == 2
    assert len(lines) == 1, captured.err
    assert str(path) in lines[0] and f": {entry}: " in lines[0] and reason in lines[0], (
        lines[0])
    assert not (tmp_path / "x.png").exists()


def test_unknown_scene_name(capsys, nothing_traced):
    status = cli.main(["render", "no-such-scene", "--no-progress"])
    lines = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(lines) == 1
    assert "no-such-scene" in lines[0] and "no such scene" in lines[0]


@pytest.mark.parametrize("option", [["--size", "0x8"], ["--spp", "0"], ["--k", "0"],
                                    ["--max-radius", "-1"], ["--max-radius", "nan"]])
def test_bad_options_are_refused_with_one_line_and_status_2(tmp_path, capsys,
                                                            nothing_traced, option):
    path = tmp_path / "good.toml"
    path.write_text(GOOD_SCENE)
    try:
        status = cli.main(["render", str(path), "--no-progress"] + option)
    except SystemExit as stop:                  # argparse's own errors exit from inside
        status = stop.code
    lines = capsys.readouterr().err.strip().splitlines()
    assert status == 2
    assert len(lines) == 1, lines
    assert option[0] in lines[0]


def test_bad_scene_through_a_real_process(tmp_path):
    """Once as a user runs it: `python -m photonmap render bad.toml` exits with 2 and one
    line, and writes no image."""
    path = write_bad_scene(tmp_path, "reflectance above 1")
    done = subprocess.run([sys.executable, "-m", "photonmap", "render", str(path),
                           "--out", str(tmp_path / "x.png"), "--no-progress"],
                          capture_output=True, text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "materials.white.diffuse" in lines[0], done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "x.png").exists()


# 10. Reliability

def test_same_seed_same_photons_whatever_the_workers():
    """Photons are seeded per chunk of PHOTON_CHUNK: one worker or two, with the pass's
    own tracers or one shared, give the same photons."""
    from photonmap import passes

    scene = load_scene("cornell")
    n = 2 * passes.PHOTON_CHUNK + 123
    runs = [passes.photon_pass(scene, n, seed=12, workers=1)[0],
            passes.photon_pass(scene, n, seed=12, workers=2)[0],
            passes.photon_pass(scene, n, seed=12, workers=2,
                               tracer=RayTracer(scene, workers=2))[0]]
    for other in runs[1:]:
        for name in ("position", "direction_code", "power", "normal_code", "bounces",
                     "path"):
            assert np.array_equal(getattr(other, name), getattr(runs[0], name)), name


def test_same_seed_same_image_whatever_the_workers():
    """The whole render, one thread or two: the same image, bit for bit."""
    from photonmap import passes

    scene = load_scene("cornell")
    settings = dict(photons=passes.PHOTON_CHUNK + 7, k=30, spp=2, width=16, height=16,
                    seed=13)
    two = render(scene, RenderSettings(workers=2, **settings)).image
    one = render(scene, RenderSettings(workers=1, **settings)).image
    assert np.array_equal(one, two)


def test_bytes_per_photon_with_the_tree(store):
    """A million photons cost at most 64 bytes each, kd-tree included (its float64 points,
    its index and its nodes); directions and normals read back as unit vectors within
    half a degree. (benchmarks/memory.py measures ten million and the peak memory.)"""
    rng = np.random.default_rng(14)
    n = 1_000_000
    normal = rng.normal(size=(n, 3))
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    photon_map = point_map(store, rng.random((n, 3)))
    arrays, tree = photon_map.bytes_per_photon()
    nodes = tree_node_bytes(photon_map.position)          # measured (support/memory.py)
    assert arrays + tree + (0.0 if np.isnan(nodes) else nodes) <= 64, (arrays, tree, nodes)
    from photonmap.scatter import PhotonRecords

    small = store.PhotonMap.from_records(PhotonRecords(
        rng.random((1000, 3)), normal[:1000], np.ones((1000, 3)), -normal[:1000],
        np.zeros(1000, np.uint8), np.zeros(1000, np.uint8)))
    cos = np.einsum("ij,ij->i", small.direction.astype(np.float64), normal[:1000])
    assert np.all(cos > np.cos(np.radians(0.5)))
    assert np.allclose(np.linalg.norm(small.normal, axis=1), 1.0, atol=1e-6)


@pytest.mark.slow
def test_ten_million_photons_fit(store):
    """Ten million photons in one map, at most 64 bytes each with the tree."""
    rng = np.random.default_rng(15)
    n = 10_000_000
    photon_map = point_map(store, rng.random((n, 3)))
    assert len(photon_map) == n
    arrays, tree = photon_map.bytes_per_photon()
    nodes = tree_node_bytes(photon_map.position)
    assert arrays + tree + (0.0 if np.isnan(nodes) else nodes) <= 64, (arrays, tree, nodes)
