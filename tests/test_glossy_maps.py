"""A glossy lobe that varies over a surface: MTL's map_Ks and map_Ns, a TOML glossy_texture
(photonmap/scene/texture.py's glossy_lobe, read by every pass).

- What is read: Ks times map_Ks's texel (decoded from sRGB), alpha = sqrt(2 / (Ns Y + 2))
  with Y the luminance of map_Ns's texel (raw), worked out by hand at texel centres; the
  faces without texture coordinates take Ks and alpha alone; the plan says it all.
- Scenes without such maps read the tables alone (and render as before:
  tests/test_glossy.py, tests/test_mitsuba.py).
- The renderer and the path tracer against the closed form of a glossy plane with a
  checker map under a point light (tests/data/plane-glossy.toml), pixel by pixel.
- tests/test_glossy.py holds the photons off a mapped floor and the mapped lobe's direct
  light under an area light to their quadratures.
"""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy import stats

from photonmap import RenderSettings, load_scene, render
from photonmap.measure import closed_form
from photonmap.measure.pixel_samples import REPLICATES
from photonmap.measure.reference import path_trace
from photonmap.plan import make_plan
from photonmap.scene import SceneError, scene_from_dict
from photonmap.scene.texture import glossy_lobe, srgb_to_linear
from photonmap.support.image import relative_mse
from photonmap.support.trace import RayTracer

from mitsuba_checks import check_settings, reference_blocks
from scene_files import write_quads

DATA = Path(__file__).parent / "data"
KS_BYTES = np.array([[[255, 0, 0], [0, 255, 0]], [[0, 0, 255], [128, 128, 128]]], np.uint8)
NS_BYTES = np.array([[[255, 255, 255], [255, 0, 0]], [[0, 255, 0], [0, 0, 0]]], np.uint8)


def write_glossy_quads(tmp_path, maps="map_Ks ks.png\nmap_Ns ns.png\n"):
    """Two unit quads of MTL material "wood" (Kd 0.3, Ks 0.6, illum 2, Ns 100: alpha
    sqrt(2 / 102)) with ``maps``; the first (x, y in [0, 1] at z = 0) has vt (u, v) =
    (x, y), the second (x in [2, 3]) none."""
    Image.fromarray(KS_BYTES).save(tmp_path / "ks.png")
    Image.fromarray(NS_BYTES).save(tmp_path / "ns.png")
    return write_quads(tmp_path, "Kd 0.3 0.3 0.3\nKs 0.6 0.6 0.6\nNs 100\nillum 2\n" + maps)


def hits_straight_down(scene, points):
    """The hits of rays straight onto the quads (z = 0) at ``points`` (k, 2) of x, y."""
    start = np.column_stack([points, np.ones(len(points))])
    hits = RayTracer(scene, workers=1).intersect(start, np.tile([0.0, 0.0, -1.0],
                                                                (len(points), 1)))
    assert np.all(hits.hit)
    return hits


def test_the_lobe_at_a_hit_is_ks_times_its_texel_and_alpha_from_ns_times_its_luminance(
        tmp_path):
    # At the texel centres of the 2 x 2 maps, (u, v) = (0.25 or 0.75, 0.75 or 0.25), the
    # bilinear look-up is the texel itself: rho_g = 0.6 srgb(Ks byte), alpha =
    # sqrt(2 / (100 Y + 2)), Y = 0.2126 R + 0.7152 G + 0.0722 B of the raw map_Ns bytes
    scene = load_scene(write_glossy_quads(tmp_path))
    centres = np.array([[0.25, 0.75], [0.75, 0.75], [0.25, 0.25], [0.75, 0.25]])
    hits = hits_straight_down(scene, np.concatenate([centres, [[2.5, 0.5]]]))
    reflectance, roughness = glossy_lobe(scene, hits, hits.material)
    ks_texels = KS_BYTES.reshape(-1, 3) / 255.0                  # rows: (0, 0), (0, 1), ...
    luminance = np.array([1.0, 0.2126, 0.7152, 0.0])            # of NS_BYTES, row by row
    # (Embree's float32 barycentrics put the hits 1e-7 off the centres: 1e-6 on rho_g,
    # and on alpha 1e-5, since d alpha / dY = -25 where Y = 0)
    np.testing.assert_allclose(reflectance[:4], 0.6 * srgb_to_linear(ks_texels), atol=1e-6)
    np.testing.assert_allclose(roughness[:4], np.sqrt(2.0 / (100.0 * luminance + 2.0)),
                               atol=1e-5)
    # The face without vt takes Ks and alpha alone, bit for bit
    np.testing.assert_array_equal(reflectance[4], [0.6, 0.6, 0.6])
    assert roughness[4] == np.sqrt(2.0 / 102.0)
    # Rows of the hits, as the photons' survivors take them, give the same
    rows = np.array([3, 0, 4])
    again = glossy_lobe(scene, hits, hits.material[rows], rows)
    np.testing.assert_array_equal(again[0], reflectance[rows])
    np.testing.assert_array_equal(again[1], roughness[rows])


def test_the_plan_says_what_each_map_multiplies_and_the_alphas_it_gives(tmp_path):
    scene = load_scene(write_glossy_quads(tmp_path))
    assert scene.glossy_textured.tolist() == [True, True, False, False]
    assert scene.textured is None                          # no map_Kd
    assert ("shapes[0] (quads): quads/wood: 4 triangles, diffuse + glossy (GGX alpha 0.14 "
            "from Ns 100 in quads.mtl), textured: map_Ks ks.png (2x2 texels, sRGB): Ks "
            "times it; map_Ns ns.png (2x2 texels, raw): Ns times its luminance, GGX alpha "
            "0.14 to 1 over its texels; on 2 of its 4 triangles (the others have no vt and "
            "take Ks and Ns alone)" in scene.notes), scene.notes
    plan = make_plan(scene, RenderSettings.for_scene(scene)).lines
    assert any(line.startswith("glossy lobes: quads/wood (alpha 0.14 to 1 by map_Ns; rho_g "
                               "by map_Ks); eye rays") for line in plan), plan


def test_maps_of_a_lobe_that_is_not_there_are_left_out_and_said(tmp_path):
    # Ks with illum 1 is no glossy lobe: its maps have nothing to multiply
    scene_file = write_glossy_quads(tmp_path)
    mtl = tmp_path / "quads.mtl"
    mtl.write_text(mtl.read_text().replace("illum 2", "illum 1"))
    scene = load_scene(scene_file)
    assert scene.glossy_textured is None and scene.texture_uv is None
    (material,) = scene.materials
    assert material.glossy_texture is None and material.exponent_texture is None
    assert any("textured: map_Ks ks.png left out (no glossy lobe: Ks and Ns with illum 2); "
               "map_Ns ns.png left out (no glossy lobe: Ks and Ns with illum 2)" in note
               for note in scene.notes), scene.notes


def test_a_bare_obj_with_every_kind_of_map_says_each_one_read_and_left_out(tmp_path):
    # A bare OBJ as users download it: a glossy floor with map_Kd (with an option),
    # map_Ks, map_Ns, map_Bump and map_d, and a matte wall with map_Kd, a map_Ks it has no
    # lobe for, bump, map_Ka and disp. Alphas by hand: sqrt(2 / 102) = 0.14; map_Ns's raw
    # luminances 0.9283 and 0.2858 of ks-checker.png's bytes give Ns 92.83 and 28.58,
    # alpha 0.1452 and 0.2557.
    for name in ("checker.png", "ks-checker.png"):
        (tmp_path / name).write_bytes((DATA / "textures" / name).read_bytes())
    (tmp_path / "bare.mtl").write_text(
        "newmtl floor\nKd 0.5 0.5 0.5\nKs 0.4 0.4 0.4\nNs 100\nillum 2\n"
        "map_Kd -s 2 2 1 checker.png\nmap_Ks ks-checker.png\nmap_Ns ks-checker.png\n"
        "map_Bump -bm 0.5 checker.png\nmap_d checker.png\n"
        "newmtl wall\nKd 1 1 1\nKa 0.1 0.1 0.1\nmap_Kd checker.png\nmap_Ks ks-checker.png\n"
        "bump checker.png\nmap_Ka checker.png\ndisp checker.png\n")
    (tmp_path / "bare.obj").write_text(
        "mtllib bare.mtl\nv -1 0 -1\nv 1 0 -1\nv 1 0 1\nv -1 0 1\nv -1 0 -1.5\n"
        "v 1 0 -1.5\nv 1 2 -1.5\nv -1 2 -1.5\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\n"
        "usemtl floor\nf 1/1 2/2 3/3 4/4\nusemtl wall\nf 5/1 6/2 7/3 8/4\n")
    scene = load_scene(tmp_path / "bare.obj")
    assert ("shapes[0] (bare): bare/floor: 2 triangles, diffuse + glossy (GGX alpha 0.14 "
            "from Ns 100 in bare.mtl), textured: map_Kd checker.png (16x8 texels, sRGB) "
            "(options left out: -s); map_Ks ks-checker.png (8x8 texels, sRGB): Ks times "
            "it; map_Ns ks-checker.png (8x8 texels, raw): Ns times its luminance, GGX alpha "
            "0.1452 to 0.2557 over its texels (left out: map_Bump, map_d)" in scene.notes), \
        scene.notes
    assert ("shapes[0] (bare): bare/wall: 2 triangles, diffuse, textured: map_Kd checker.png "
            "(16x8 texels, sRGB); map_Ks ks-checker.png left out (no glossy lobe: Ks and Ns "
            "with illum 2) (left out: Ka, bump, map_Ka, disp)" in scene.notes), scene.notes
    plan = make_plan(scene, RenderSettings.for_scene(scene)).lines
    assert any(line.startswith("glossy lobes: bare/floor (alpha 0.1452 to 0.2557 by map_Ns; "
                               "rho_g by map_Ks); eye rays") for line in plan), plan


@pytest.mark.parametrize("source", ["cornell-glossy", "CornellBox-Original"])
def test_scenes_without_maps_read_the_tables_alone(source):
    # No map: no texture arrays, hits keep no barycentrics, and the lobe at a hit is its
    # material's row of the tables, bit for bit
    path = DATA / f"{source}.toml" if source == "cornell-glossy" else (
        DATA / "obj" / f"{source}.toml")
    scene = load_scene(path)
    assert scene.glossy_textured is None and scene.texture_uv is None and scene.has_glossy
    rng = np.random.default_rng(9)
    tracer = RayTracer(scene, workers=1)
    hits = tracer.intersect(np.tile(scene.camera.position, (300, 1)),
                            -scene.camera.position + rng.uniform(-1, 1, (300, 3)))
    hits = hits.select(hits.hit)
    assert hits.u is None
    reflectance, roughness = glossy_lobe(scene, hits, hits.material)
    np.testing.assert_array_equal(reflectance, scene.glossy[hits.material])
    np.testing.assert_array_equal(roughness, scene.roughness[hits.material])


# A TOML material's glossy_texture

def plane_with(tmp_path, **floor):
    Image.fromarray(KS_BYTES).save(tmp_path / "ks.png")
    return scene_from_dict({
        "camera": {"position": [0, 2, 0], "look_at": [0, 0, 0], "up": [0, 0, -1], "fov": 60,
                   "width": 8, "height": 8},
        "materials": {"floor": floor},
        "shapes": [{"name": "floor", "type": "rectangle", "material": "floor",
                    "rotate": {"axis": "x", "degrees": -90}}],
        "lights": [{"position": [0, 1, 0], "intensity": 1}]}, path=tmp_path / "plane.toml")


def test_a_toml_glossy_texture_multiplies_glossy_and_the_plan_says_so(tmp_path):
    scene = plane_with(tmp_path, diffuse=0.2, glossy=0.5, roughness=0.2,
                       glossy_texture="ks.png")
    assert scene.glossy_textured.tolist() == [True, True] and scene.textured is None
    assert ("materials.floor: glossy lobe, GGX alpha 0.2 (roughness), reflectance 0.5 0.5 "
            "0.5 (glossy) times its glossy_texture" in scene.notes)
    assert ("floor: material floor, glossy texture ks.png (2x2 texels, sRGB) on 2 of its 2 "
            "triangles" in scene.notes)
    # glossy 1 where it is not given: the image is the lobe's reflectance
    assert np.array_equal(plane_with(tmp_path, roughness=0.2, glossy_texture="ks.png")
                          .materials[0].glossy, [1.0, 1.0, 1.0])


@pytest.mark.parametrize("floor, entry, reason", [
    (dict(diffuse=0.5, glossy=0.0, roughness=0.2, glossy_texture="ks.png"),
     "materials.floor.glossy_texture", "it multiplies glossy, which is 0"),
    (dict(glossy=0.5, roughness=0.2, glossy_texture="missing.png"),
     "materials.floor.glossy_texture", "texture file not found: .*missing.png"),
    (dict(diffuse=0.5, roughness=0.2, glossy_texture="ks.png"),
     "materials.floor", "diffuse \\+ specular \\+ transmission \\+ glossy exceeds 1"),
])
def test_a_toml_glossy_texture_that_cannot_be_applied_is_refused_in_a_line(tmp_path, floor,
                                                                           entry, reason):
    with pytest.raises(SceneError, match=f"plane.toml: {entry}: {reason}") as error:
        plane_with(tmp_path, **floor)
    assert "\n" not in str(error.value)


# A glossy plane with a checker map under a point light: its closed form, pixel by pixel

def plane_glossy(size):
    scene = load_scene(DATA / "plane-glossy.toml")
    radiance = closed_form.plane_radiance(scene, size, size)
    return scene, radiance.mean(axis=2), radiance.std(axis=2)


def test_a_glossy_plane_with_a_checker_map_is_its_closed_form_pixel_by_pixel():
    # L = rho_d E / pi + rho_g(u, v) f_GGX E over each pixel (closed_form.plane_image, 16 x
    # 16 midpoints a pixel). The render's direct light is exact at each of its jittered
    # samples (a point light: shadow rays alone; the lobe samples leave the scene), so
    # pixel by pixel its error is the samples' noise, sd / sqrt(spp), sd the spread of L
    # over the pixel. 32x32, 64 spp: over seeds 1-4, |z| reached 3.3-3.6 and z's sd was
    # 0.975-0.998. Bounds: |z| < 5, sd within 0.9 to 1.1, as for the textured plane
    # (tests/test_texture.py). The map shows: the image's relative MSE against the
    # plane's with the material's own glossy is 620-700 times that against the closed
    # form (bound: 100).
    scene, exact, spread = plane_glossy(32)
    result = render(scene, RenderSettings.for_scene(scene, spp=64, width=32, height=32,
                                                    seed=2, workers=1))
    z = (result.image - exact) / (spread / np.sqrt(64))
    assert np.max(np.abs(z)) < 5.0
    assert 0.9 < np.std(z) < 1.1
    unmapped = replace(scene, materials=(replace(scene.materials[0], glossy_texture=None),),
                       glossy_textured=None)
    flat = closed_form.plane_image(unmapped, 32, 32)
    assert relative_mse(result.image, flat) > 100 * relative_mse(result.image, exact)


def test_the_path_tracer_sees_the_glossy_plane_within_its_standard_errors():
    # The path tracer on plane-glossy, 32x32, 64 spp, seed 4: the image's mean and the
    # 8x8 pixels of the highlight within 3 standard errors of the closed form, and
    # per pixel z = error / SE over t_0.9% in less than 2% of the pixels, as
    # tests/test_texture.py holds the textured plane (seeds 4-6: the means within 0.9
    # standard errors, 1.2-1.4% of the pixels over t_0.9%)
    scene, exact, _ = plane_glossy(32)
    result = path_trace(scene, 64, seed=4, width=32, height=32, workers=1)
    for rows in (slice(None), slice(12, 20)):
        block = result.image[rows, rows].astype(np.float64)
        error = np.sqrt(result.variance[rows, rows].sum(axis=(0, 1))) / block[..., 0].size
        assert np.all(np.abs(block.mean(axis=(0, 1)) - exact[rows, rows].mean(axis=(0, 1)))
                      <= 3.0 * error)
    z = (result.image - exact) / result.standard_error
    assert np.mean(np.abs(z) > stats.t.isf(0.009 / 2, REPLICATES - 1)) < 0.02


# A glossy map_Ks against Mitsuba 3 reading the same files (tests/data/obj/README.md)

def test_a_floor_with_map_ks_against_mitsuba_reading_the_same_files():
    # glossy-floor.obj, its MTL and ks-checker.png as Mitsuba 3 reads them itself (its
    # OBJ reader, a bitmap for the lobe's reflectance), against photonmap at 32x32, 50k
    # photons, 8 spp, final gathering of 16 rays at 2 of them (the settings of the other
    # Mitsuba checks). Over seeds 1-8, away from the pixels that see the light: relative
    # MSE 0.0071-0.0081, channel means 0.990-1.006 of Mitsuba's; the diffuse Cornell box
    # at the same settings and seeds 0.0081-0.0095. The floor with its Ks unmapped
    # (seed 3): 0.0122, and means 1.07 of Mitsuba's. Bounds: the diffuse box's largest,
    # 0.0095, and 2.5% on the means.
    scene = load_scene(DATA / "obj" / "glossy-floor.toml")
    reference, light = reference_blocks(DATA / "obj" / "glossy-floor-mitsuba.npy")
    result = render(scene, check_settings(scene, seed=3))
    image = result.image.astype(np.float64)
    assert relative_mse(image[~light], reference[~light]) < 0.0095
    ratio = image[~light].mean(axis=0) / reference[~light].mean(axis=0)
    assert np.all(np.abs(ratio - 1) < 0.025), ratio
