"""The reference path tracer against exact answers and against Mitsuba.

Standard errors come from the per-sample variance: every path is independent, so the
mean of an image (or of a block of pixels) has the variance sum_pixels var(pixel mean) /
n_pixels^2, with var(pixel mean) = s^2 / spp from each pixel's own samples
(ReferenceResult.variance). Tolerances are three of those standard errors, plus, for the
tessellated furnace, the width of closed_form.furnace_bounds (below 1.5e-4 of the value).
"""

import tomllib
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from photonmap import load_scene

from photonmap.measure import closed_form
from photonmap.support.image import relative_mse
from photonmap.measure.pixel_samples import REPLICATES
from photonmap.measure.reference import path_trace
from photonmap.scene import scene_from_dict

DATA = Path(__file__).parent / "data"


def furnace(rho):
    """scenes/furnace.toml with the wall's reflectance set to rho."""
    scene = load_scene("furnace")
    with open(scene.path, "rb") as file:
        data = tomllib.load(file)
    data["materials"]["grey"]["diffuse"] = rho
    return scene_from_dict(data, path=scene.path)


def image_mean_and_error(result, rows=slice(None), columns=slice(None)):
    """The mean of a block of the image per channel, and its standard error (3,)."""
    block = result.image[rows, columns].astype(np.float64)
    variance = result.variance[rows, columns]
    n = block.shape[0] * block.shape[1]
    return block.mean(axis=(0, 1)), np.sqrt(variance.sum(axis=(0, 1))) / n


@pytest.mark.parametrize("rho", [0.0, 0.3, 0.6, 0.8, 0.95])
def test_furnace_radiance_within_three_standard_errors(rho):
    # rho I / (pi R^2 (1 - rho)): 16x16 pixels, 64 paths each, seed 7. At rho = 0.95 a
    # path's relative standard deviation is about sqrt(rho) ~ 1, so 3 SE ~ 2.3%; a wrong
    # roulette weight or a double-counted light is off by far more, amplified 1/(1-rho).
    scene = furnace(rho)
    result = path_trace(scene, 64, seed=7, width=16, height=16, workers=2)
    assert result.cut == 0
    mean, error = image_mean_and_error(result)
    exact = closed_form.furnace_radiance(rho, 1.0, 1.0)
    if rho == 0:
        assert np.all(result.image == 0.0)        # no reflection: no light reaches the eye
        return
    low, high = closed_form.furnace_bounds(scene)
    margin = np.maximum(high - exact, exact - low)   # the polyhedron, not the sphere
    assert np.all(np.abs(mean - exact) <= 3.0 * error + margin), (mean, exact, error)


@pytest.mark.parametrize("name", ["plane-point", "plane-square"])
def test_plane_irradiance_within_three_standard_errors(name):
    # (rho / pi) E averaged over each pixel (closed_form.exact_image); 32x32, 64 spp,
    # seed 4. Checked over the whole image and over the 8x8 pixels at its centre, the
    # point under the light. Four 3-sigma checks fail together by chance about once in
    # 100 seeds; seed 3, used before, is one of those since the samples have 4 replicates
    # (plane-point's centre at z = -3.3; over seeds 100-199 its z has mean -0.03, sd
    # 0.98 and never passes 2.8: the standard errors are right).
    scene = load_scene(name)
    result = path_trace(scene, 64, seed=4, width=32, height=32, workers=2)
    exact = closed_form.exact_image(scene, 32, 32)
    for rows in (slice(None), slice(12, 20)):
        mean, error = image_mean_and_error(result, rows, rows)
        assert np.all(np.abs(mean - exact[rows, rows].mean(axis=(0, 1))) <= 3.0 * error)
    # and no pixel systematically wrong: z = (x - exact) / SE_pixel, the SE from the
    # REPLICATES (4) replicates' means, follows Student's t with 3 degrees of freedom, and
    # P(|z| > t_0.9%) = 0.9%, about 9 of 1024 pixels (sd 3), t_0.9% = 5.84. (The skew of
    # a shadow ray's samples fattens the tails: 0.3-1.8% over seeds 3-5 and both scenes,
    # as it did with 16 replicates: 0.7-1.6% at 64 spp, 1.2-2.3% at 16.)
    z = (result.image - exact) / result.standard_error
    threshold = stats.t.isf(0.009 / 2, REPLICATES - 1)
    assert np.mean(np.abs(z[..., 0]) > threshold) < 0.02


def white_furnace(ball_material=None):
    """A closed box of emissive diffuse walls (L_e = 1, rho = 0.5, facing inwards) with
    an optional ball at its centre: the radiance is L_e / (1 - rho) = 2 everywhere, and
    a lossless mirror or glass ball is invisible in it."""
    walls = [("floor", [0, -1, 0], {"axis": "x", "degrees": -90}),
             ("ceiling", [0, 1, 0], {"axis": "x", "degrees": 90}),
             ("back", [0, 0, -1], None),
             ("front", [0, 0, 1], {"axis": "y", "degrees": 180}),
             ("left", [-1, 0, 0], {"axis": "y", "degrees": 90}),
             ("right", [1, 0, 0], {"axis": "y", "degrees": -90})]
    shapes = []
    for name, translate, rotate in walls:
        shape = {"name": name, "type": "rectangle", "material": "wall",
                 "translate": translate}
        if rotate:
            shape["rotate"] = rotate
        shapes.append(shape)
    materials = {"wall": {"diffuse": 0.5, "emission": 1.0}}
    if ball_material is not None:
        materials["ball"] = ball_material
        shapes.append({"name": "ball", "type": "sphere", "material": "ball",
                       "center": [0, 0, 0], "radius": 0.45, "subdivisions": 5})
    data = {"camera": {"position": [0, 0, 0.95], "look_at": [0, 0, 0], "fov": 60,
                       "width": 16, "height": 16},
            "materials": materials, "shapes": shapes}
    return scene_from_dict(data, path="white-furnace.toml")


@pytest.mark.parametrize("ball", [None, {"transmission": 1.0, "ior": 1.5},
                                  {"specular": 1.0}],
                         ids=["empty", "glass", "mirror"])
def test_white_furnace_hides_lossless_balls(ball):
    # Radiance 2 in every pixel, whether the eye ray meets the wall directly or through
    # glass (entering takes 1/eta^2, leaving gives it back) or a mirror: the specular
    # chains, the emitters seen through them and the 1/eta^2 factor checked at once.
    # 16x16 pixels, 32 spp, seed 5; three standard errors.
    scene = white_furnace(ball)
    result = path_trace(scene, 32, seed=5, workers=2)
    mean, error = image_mean_and_error(result)
    assert np.all(np.abs(mean - 2.0) <= 3.0 * error), (mean, error)
    centre_mean, centre_error = image_mean_and_error(result, slice(5, 11), slice(5, 11))
    assert np.all(np.abs(centre_mean - 2.0) <= 3.0 * centre_error)


def test_an_emitter_inside_glass_shows_one_over_n_squared():
    # The renderer's test (tests/test_specular.py) for the path tracer: the camera outside
    # a glass block of n = 1.5, an emitter (L_e = 2) inside it. An eye ray enters with
    # probability 1 - F (F = 0.04 at normal incidence) and its radiance takes 1/n^2, or
    # reflects off and sees nothing: L = L_e (1 - F) / n^2 = 0.853, where a path tracer
    # without the 1/n^2 shows 1.92. Against the replicates' standard error, 4 of them.
    scene = scene_from_dict({
        "camera": {"position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 2,
                   "width": 4, "height": 4},
        "materials": {"lamp": {"emission": 2.0}, "glass": {"transmission": 1.0, "ior": 1.5}},
        "shapes": [{"type": "rectangle", "material": "lamp", "scale": 10},
                   {"type": "cube", "material": "glass", "scale": 2}]},
        path="emitter-in-glass.toml")
    result = path_trace(scene, 256, seed=3, workers=1)
    mean, error = image_mean_and_error(result)
    expected = 2.0 * (1 - ((1.5 - 1) / (1.5 + 1)) ** 2) / 1.5 ** 2
    assert np.all(np.abs(mean - expected) <= 4.0 * error + 1e-9), (mean, error, expected)
    assert np.all(error < 0.01 * expected)        # the bound is tight enough to tell


def test_cornell_error_is_the_path_tracers_own_noise():
    # Against Mitsuba's 8192-spp reference, block-averaged to 32x32 (a box-filtered pixel
    # is the mean of the pixels inside it, so this is exact), the relative MSE of an
    # unbiased renderer is its own variance term mean(w s^2 / spp), w = 1/(ref^2 + 0.01),
    # plus the reference's noise (about 4e-5 / 64 here). 256 spp, seed 11: the variance
    # term is ~2e-3 and its estimate is good to a few per cent over 3072 values, so the
    # two agree within 15%; a bias of 3% in brightness would add ~20%.
    scene = load_scene("cornell")
    reference = np.load(DATA / "cornell-256.npy").astype(np.float64)
    reference = reference.reshape(32, 8, 32, 8, 3).mean(axis=(1, 3))
    result = path_trace(scene, 256, seed=11, width=32, height=32, workers=2)
    weight = 1.0 / (reference**2 + 0.01)
    own_noise = float(np.mean(weight * result.variance))
    error = relative_mse(result.image, reference)
    assert 0.85 * own_noise < error < 1.15 * own_noise, (error, own_noise)
    # The channel means, to three standard errors
    mean, standard_error = image_mean_and_error(result)
    assert np.all(np.abs(mean - reference.mean(axis=(0, 1))) <= 3.0 * standard_error)


def test_same_seed_same_image_whatever_the_workers():
    scene = load_scene("cornell")
    one = path_trace(scene, 3, seed=2, width=16, height=16, workers=1)
    two = path_trace(scene, 3, seed=2, width=16, height=16, workers=2)
    np.testing.assert_array_equal(one.image, two.image)
    # Another seed, or more samples, give another image
    longer = path_trace(scene, 6, seed=2, width=16, height=16, workers=2)
    other = path_trace(scene, 3, seed=3, width=16, height=16, workers=2)
    assert not np.array_equal(one.image, other.image)
    assert not np.array_equal(one.image, longer.image)


def test_prefix_of_a_longer_run():
    # The first samples of a longer run are exactly the samples of a shorter one
    from photonmap.measure.reference import sample_passes

    scene = load_scene("plane-square")
    short = [p.radiance for p in sample_passes(scene, 2, seed=4, width=8, height=8)]
    long = [p.radiance for p in sample_passes(scene, 5, seed=4, width=8, height=8)]
    for a, b in zip(short, long):
        np.testing.assert_array_equal(a, b)


def test_no_nan_and_an_error_for_no_samples():
    scene = load_scene("ball-lens")
    result = path_trace(scene, 2, seed=1, width=12, height=12)
    assert np.all(np.isfinite(result.image)) and np.all(result.image >= 0)
    with pytest.raises(ValueError, match="spp"):
        path_trace(scene, 0)


@pytest.mark.slow
def test_cornell_matches_mitsuba_at_1024_spp():
    # The check: relative MSE under 0.001 at 1024 spp against
    # tests/data/cornell-256.npy. Measured: 2.0e-4 (0.00074 at 256 spp), the reference's
    # own 4e-5 included; 285 s on 2 cores (2026-12-16).
    scene = load_scene("cornell")
    reference = np.load(DATA / "cornell-256.npy")
    result = path_trace(scene, 1024, seed=1, workers=2)
    error = relative_mse(result.image, reference)
    print(f"relative MSE {error:.3g} in {result.seconds:.0f} s")
    assert error < 1e-3
