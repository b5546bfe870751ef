"""The rendering pass against closed forms and against an independent renderer.

- pbrt's closed sphere: radius 1, reflectance 0.5, a point light of intensity pi at the
  centre. Direct: E = I / R^2 = pi, L = rho E / pi = 0.5; each bounce multiplies by rho,
  so L = rho I / (pi R^2 (1 - rho)) = 1 everywhere.
- The Cornell box against Mitsuba 3's path tracer (tests/data/cornell-256.npy, 8192 spp,
  box pixel filter). At 64x64 the reference is the mean of its 4x4 pixel blocks, which is
  exactly what a 64x64 jittered render estimates.

Step 2A's functions, one at a time: the checks of photonmap/checks/render.py (the
camera's frame, its film, the pixel samples, the eye rays and what they see of an
emitter), each on the one function it grades, through the submission fixture
(``--impl render=FILE``), as ``python -m photonmap check render FILE`` runs them.
"""

import sys

import numpy as np
import pytest

from photonmap import RenderSettings, load_scene, render
from photonmap.checks.grading import check_id, checks_of
from photonmap.support.image import relative_mse
from photonmap.scene import scene_from_dict

from conftest import DATA

pytestmark = pytest.mark.step_2A     # the lecture's step 2A (pytest -m step_2A)


@pytest.mark.parametrize("check", checks_of("render"), ids=check_id)
def test_each_function_alone(check, submission):
    """``python -m photonmap check render FILE`` runs the same checks on the same hybrids."""
    submission("render").run(check)


def closed_sphere(reflectance=0.5, intensity=np.pi):
    return scene_from_dict({
        "camera": {"position": [0, 0, 0], "look_at": [0, 0, -1], "fov": 90,
                   "width": 16, "height": 16},
        "materials": {"grey": {"diffuse": reflectance}},
        "shapes": [{"type": "sphere", "radius": 1, "material": "grey", "subdivisions": 5}],
        "lights": [{"type": "point", "position": [0, 0, 0], "intensity": float(intensity)}],
    })


def test_closed_sphere_has_radiance_one():
    # Measured over seeds 1-5 (100k photons, k 100, 4 spp): image means 0.996-1.005,
    # per-pixel standard deviation 0.04, extremes 0.87-1.15. Bounds: the mean within
    # 0.015 (4x the seed-to-seed spread), every pixel within 0.25 (6 sigma).
    result = render(closed_sphere(), RenderSettings(photons=100_000, k=100, spp=4, seed=7))
    assert result.image.mean() == pytest.approx(1.0, abs=0.015)
    assert np.all(np.abs(result.image - 1.0) < 0.25)


def test_direct_light_alone_in_the_sphere_is_half():
    # Without photons, only the shadow rays: L = rho I / (pi R^2) = 0.5, exactly but for
    # the tessellation (faces at most 0.2% inside the unit sphere at subdivision 5).
    result = render(closed_sphere(), RenderSettings(photons=0, spp=1, seed=1))
    assert np.allclose(result.image, 0.5, rtol=5e-3)


@pytest.fixture(scope="module")
def reference_64():
    reference = np.load(DATA / "cornell-256.npy").astype(np.float64)
    return reference.reshape(64, 4, 64, 4, 3).mean(axis=(1, 3))


@pytest.fixture(scope="module")
def sees_the_light_64():
    """(64, 64) bool: the 64x64 pixels with any part of the light in them (36 pixels)."""
    reference = np.load(DATA / "cornell-256.npy").astype(np.float64)
    return (reference.max(axis=2) > 2.0).reshape(64, 4, 64, 4).any(axis=(1, 3))


def test_cornell_matches_mitsuba_at_reduced_settings(reference_64, sees_the_light_64):
    # 64x64, 200k photons, k 100, 16 spp (4 of them looking the global map up directly,
    # no final gathering, which tests/test_specular.py checks). Relative MSE over seeds
    # 1-8: 0.0032-0.0043; bound 0.0055. The channel means leave out the 36 pixels that see
    # the light: there 16 jittered samples find the light's edge with a noise of 2% of its
    # term (measured over 60 seeds), 1.3% of the whole image's blue mean, which would make
    # a 2.5% bound a 2-sigma test of the jitter rather than of the photon map. Without
    # them, seeds 1-8 and 11 give 0.982-0.997 of the reference; bound: within 2.5%.
    scene = load_scene("cornell")
    result = render(scene, RenderSettings.for_scene(scene, photons=200_000, k=100, spp=16,
                                                   gather_spp=4, gather_rays=0, width=64,
                                                   height=64, seed=11))
    assert relative_mse(result.image, reference_64) < 0.0055
    lit = ~sees_the_light_64
    ratio = result.image[lit].mean(axis=0) / reference_64[lit].mean(axis=0)
    assert np.all(np.abs(ratio - 1) < 0.025), ratio


def test_the_light_shows_its_radiance():
    scene = load_scene("cornell")
    result = render(scene, RenderSettings.for_scene(scene, photons=20_000, spp=4,
                                                   width=64, height=64, seed=2))
    # the centre of the light, seen from below: L_e plus the little light its white
    # surface reflects
    light_pixel = result.image[9, 32]
    emission = np.array([18.387, 13.9873, 6.75357])
    assert np.all(light_pixel >= emission) and np.all(light_pixel < emission + 0.5)


def test_photons_mode_shows_the_whole_map():
    # The global map looked at directly estimates direct and indirect light together:
    # its image mean agrees with the full render's (measured over seeds 1-5: ratios
    # 0.9999-1.0031; bound 1.5%), and the plan says direct light was left out.
    scene = load_scene("cornell")
    settings = dict(photons=200_000, k=100, spp=8, gather_rays=0, width=32, height=32, seed=3)
    full = render(scene, RenderSettings.for_scene(scene, **settings))
    photons = render(scene, RenderSettings.for_scene(scene, mode="photons", **settings))
    assert photons.image.mean() == pytest.approx(full.image.mean(), rel=0.015)
    assert any("direct light: left out" in line for line in photons.plan)
    assert any("caustic map: left out" in line for line in full.plan)


def test_same_seed_same_image_whatever_the_workers():
    scene = load_scene("cornell")
    settings = dict(photons=150_000, k=50, spp=2, width=32, height=32, seed=4)
    one = render(scene, RenderSettings.for_scene(scene, workers=1, **settings))
    two = render(scene, RenderSettings.for_scene(scene, workers=2, **settings))
    again = render(scene, RenderSettings.for_scene(scene, workers=2, **settings))
    assert np.array_equal(one.image, two.image)
    assert np.array_equal(two.image, again.image)
    other = render(scene, RenderSettings.for_scene(scene, **dict(settings, seed=5)))
    assert not np.array_equal(other.image, two.image)


def test_timings_and_plan_are_kept_on_the_result():
    scene = load_scene("cornell")
    small = dict(photons=10_000, spp=1, width=16, height=16)
    looked_up = render(scene, RenderSettings.for_scene(scene, gather_rays=0, **small))
    assert {"emit + scatter", "store (kd-tree)", "eye rays",
            "gather (photon map)"} <= set(looked_up.timings)
    assert all(seconds >= 0 for seconds in looked_up.timings.values())
    assert looked_up.photon_stats.emitted == 10_000
    # the scene's defaults gather finally, and the plan and the timings say so
    gathered = render(scene, RenderSettings.for_scene(scene, **small))
    assert {"precompute irradiance", "final gathering"} <= set(gathered.timings)
    # texels need no kd-tree over the global map: none is built, and the timing says so
    assert "store" in gathered.timings and "store (kd-tree)" not in gathered.timings
    assert any(line.startswith("final gathering") for line in gathered.plan)


def test_a_render_from_texels_never_imports_scipy_spatial():
    # Importing scipy.spatial takes 0.4-0.9 s here; render cornell reads the global map's
    # irradiance off texels and has no use for a kd-tree (store.build_tree imports it).
    import subprocess

    code = ("import sys; from photonmap import RenderSettings, load_scene, render; "
            "scene = load_scene('cornell'); render(scene, RenderSettings.for_scene(scene, "
            "photons=5000, spp=1, width=8, height=8, workers=1)); "
            "print('scipy.spatial' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout
    assert out.strip() == "False"


def smooth_icosahedron():
    """A unit icosahedron with smooth (vertex) normals, lit from behind its right side:
    much of what the camera sees lit is where the shading normal turns away from the eye
    while the faces look at it."""
    return scene_from_dict({
        "camera": {"position": [0, 0, 4], "look_at": [0, 0, 0], "fov": 35,
                   "width": 32, "height": 32},
        "materials": {"grey": {"diffuse": 0.8}},
        "shapes": [{"name": "ball", "type": "sphere", "radius": 1, "material": "grey",
                    "subdivisions": 0}],
        "lights": [{"type": "point", "position": [3.0, 0.5, -1.0], "intensity": 10.0}],
    })


@pytest.mark.step_2A
def test_direct_light_on_a_smooth_low_poly_sphere_matches_the_path_tracer():
    # One rule for direct light (photonmap/direct.py): normals turned to the eye's side by
    # the geometric normal, the light above both. A convex shape alone reflects only
    # direct light, so the renderer and the path tracer must agree. The statistic is the
    # image's sum (pixel-jitter noise averages out); its standard error from the path
    # tracer's per-pixel variances, doubled for the render's. Measured over seeds 1-5 at
    # 64 spp: within 0.75 standard errors. The rule the renderer had before (the shading
    # normal turned to the eye by itself) left these points dark: 8% low, -5.6 standard
    # errors at 64 spp. Bound: 4 standard errors at 128 spp.
    from photonmap.measure.reference import path_trace

    scene = smooth_icosahedron()
    image = render(scene, RenderSettings(photons=1000, spp=128, gather_rays=0, seed=3)).image
    reference = path_trace(scene, 128, seed=103)
    difference = image.sum(axis=(0, 1)) - reference.image.sum(axis=(0, 1))
    error = np.sqrt(2.0 * reference.variance.sum(axis=(0, 1)))
    assert np.all(np.abs(difference) <= 4.0 * error), difference / error
