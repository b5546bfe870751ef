"""The shipped scene cornell-materials (a glossy floor, a textured back wall) against
Mitsuba 3, at its own defaults, beside the diffuse Cornell box at the same settings.

The issue's measure: a glossy and a textured scene match Mitsuba 3 "within the error of
a diffuse scene at the same settings". Each render is held to its own Mitsuba reference
(tests/data/README.md): tests/data/cornell-materials-128.npy for this scene, and
tests/data/cornell-256.npy, in 2x2 blocks, for the diffuse box. A relative MSE against a
reference is the render's own error plus the reference's: about 5.1e-5 for
cornell-materials-128 (6144 spp, from its even and odd runs), and 4e-5 / 4 = 1e-5 for
cornell-256 in 2x2 blocks (tests/data/README.md gives both).
"""

from dataclasses import replace

import numpy as np

from photonmap import RenderSettings, load_scene, render
from photonmap.support.image import relative_mse

from conftest import DATA

SIZE = 128                         # the reference's size
MATERIALS_REFERENCE_NOISE = 5.1e-5     # relative MSE of the references against the truth
DIFFUSE_REFERENCE_NOISE = 1.0e-5


def reference_of(name):
    if name == "cornell-materials":
        return np.load(DATA / "cornell-materials-128.npy").astype(np.float64)
    reference = np.load(DATA / "cornell-256.npy").astype(np.float64)
    return reference.reshape(SIZE, 2, SIZE, 2, 3).mean(axis=(1, 3))


def render_at_the_defaults_of_cornell_materials(name, seed):
    """``name`` rendered at SIZE x SIZE with cornell-materials' [render] table."""
    settings = RenderSettings.for_scene(load_scene("cornell-materials"), width=SIZE,
                                        height=SIZE, seed=seed, workers=2)
    return render(load_scene(name), settings)


def test_at_its_defaults_it_matches_mitsuba_within_the_diffuse_box_error():
    # 128x128 at the scene's [render] table (200k photons, k 100, 64 spp, 64 gather rays
    # on 4 of them, 500k caustic photons). Measured, relative MSE against each scene's own
    # reference: cornell-materials over seeds 1-6 0.000769-0.000809 (seed 6: 0.000796);
    # the diffuse box at the same settings over seeds 1-8 0.000719-0.000768. Less each
    # reference's own noise, 0.000718-0.000758 against 0.000709-0.000758: the same
    # spread. Bound: the diffuse box's largest, as the glossy scene's error against the
    # truth (the references' noise is known to about 1e-5, as close as the margin). At
    # cornell's own defaults (32 gather rays, 200k caustic photons) the scene gives
    # 0.00113 against the diffuse box's 0.00103 (docs/performance.md): the glossy floor's
    # light on the walls is the caustic map's. Channel means away from the light's pixels:
    # 0.997-1.004 of Mitsuba's over seeds 1-6; bound 1%.
    result = render_at_the_defaults_of_cornell_materials("cornell-materials", seed=6)
    image = result.image.astype(np.float64)
    reference = reference_of("cornell-materials")
    error = relative_mse(image, reference) - MATERIALS_REFERENCE_NOISE
    assert error < 0.000768 - DIFFUSE_REFERENCE_NOISE, error
    light = reference.max(axis=2) > 2.0
    ratio = image[~light].mean(axis=0) / reference[~light].mean(axis=0)
    assert np.all(np.abs(ratio - 1) < 0.01), ratio
    plan = "\n".join(result.plan)
    assert ("read: materials.glossy_floor: glossy lobe, GGX alpha 0.08 (roughness), "
            "reflectance 0.442904 0.34943 0.333211 (glossy)") in plan
    assert ("read: back: material tiles, texture textures/tiles.png (128x128 texels, sRGB) "
            "on 2 of its 2 triangles") in plan
    assert ("caustic map: 500,000 photons aimed at the bounding spheres of floor; k 40, "
            "cone filter") in plan
    assert "glossy lobes: glossy_floor (alpha 0.08); eye rays and gather rays go on" in plan


def test_the_floor_without_its_lobe_is_far_outside_that_error():
    # The check can fail: the floor's GGX lobe dropped (its diffuse part alone) gives
    # 0.00485 at seed 1, the lobe's reflectance made diffuse 0.0104, six and thirteen
    # times the bound above. At 64x64 (a quarter of the cost), against the reference in
    # 2x2 blocks, over seeds 1-3: the lobe dropped 0.0049-0.0054, the scene as shipped
    # 0.0009-0.0014. Bound: 4 times the diffuse box's largest error above, 0.0031.
    scene = load_scene("cornell-materials")
    (floor,) = [index for index, material in enumerate(scene.materials)
                if material.name == "glossy_floor"]
    materials = list(scene.materials)
    materials[floor] = replace(materials[floor], glossy=np.zeros(3))
    matte = replace(scene, materials=tuple(materials))
    settings = RenderSettings.for_scene(scene, width=64, height=64, seed=1, workers=2)
    image = render(matte, settings).image.astype(np.float64)
    reference = reference_of("cornell-materials").reshape(64, 2, 64, 2, 3).mean(axis=(1, 3))
    assert relative_mse(image, reference) > 4 * 0.000768
