"""Textures (photonmap/scene/texture.py): sRGB decoding, the bilinear look-up that wraps
around, texture coordinates on triangles, image files that cannot be read, and the MTL
maps that name them (photonmap/scene/mtl.py).

The expected values are worked out by hand from the texels written, with the look-up's
convention: the centre of texel (column i, row j) of a W x H image, row 0 at its top, is
at u = (i + 1/2) / W, v = 1 - (j + 1/2) / H.
"""

import re
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from scipy import stats

from photonmap import RenderSettings, render
from photonmap.emit import emit_photons
from photonmap.measure import closed_form
from photonmap.measure.pixel_samples import REPLICATES
from photonmap.measure.reference import path_trace

from photonmap.scene import SceneError, load_scene, scene_from_dict, shapes
from photonmap.scene.mtl import find_texture, material_maps, mtl_material, read_map
from photonmap.scene.texture import (Texture, TextureError, apply_textures,
                                     diffuse_reflectance, read_texture, srgb_to_linear,
                                     texture_coordinates)
from photonmap.scatter import trace_photons
from photonmap.support.image import linear_to_srgb, relative_mse
from photonmap.support.sampling import sample_uniform_sphere
from photonmap.support.trace import RayTracer

import scene_files
from mitsuba_checks import check_settings, reference_blocks

DATA = Path(__file__).parent / "data"


def texture(texels):
    return Texture(None, np.asarray(texels, dtype=np.float32))


# sRGB decoding

def test_srgb_decoding_at_known_values():
    # The curve's two pieces: c / 12.92 up to 0.04045, ((c + 0.055) / 1.055)^2.4 above;
    # they meet at 0.04045 -> 0.0031308 (to 1e-7, as the standard's constants give)
    assert srgb_to_linear(0.0) == 0.0 and srgb_to_linear(1.0) == pytest.approx(1.0, abs=1e-15)
    assert srgb_to_linear(0.02) == pytest.approx(0.02 / 12.92, rel=1e-15)
    assert srgb_to_linear(0.5) == pytest.approx(((0.5 + 0.055) / 1.055) ** 2.4, rel=1e-15)
    assert srgb_to_linear(0.5) == pytest.approx(0.214041, abs=1e-6)
    assert srgb_to_linear(0.04045) == pytest.approx(0.0031308, abs=1e-7)
    assert srgb_to_linear(np.nextafter(0.04045, 1.0)) == pytest.approx(0.0031308, abs=1e-7)


def test_srgb_decoding_inverts_the_images_encoding():
    linear = np.linspace(0.0, 1.0, 1001)
    np.testing.assert_allclose(srgb_to_linear(linear_to_srgb(linear)), linear, atol=1e-12)


# Reading image files

def test_an_8_bit_png_is_decoded_from_srgb(tmp_path):
    rng = np.random.default_rng(3)
    pixels = rng.integers(0, 256, size=(5, 7, 3), dtype=np.uint8)        # H 5, W 7
    Image.fromarray(pixels).save(tmp_path / "t.png")
    read = read_texture(tmp_path / "t.png")
    assert (read.width, read.height) == (7, 5) and read.texels.dtype == np.float32
    np.testing.assert_allclose(read.texels, srgb_to_linear(pixels / 255.0), rtol=1e-6)
    assert read.describe() == "7x5 texels, sRGB"
    raw = read_texture(tmp_path / "t.png", srgb=False)
    np.testing.assert_allclose(raw.texels, pixels / 255.0, rtol=1e-6)


@pytest.mark.parametrize("mode", ["L", "P", "RGBA", "LA"])
def test_grey_palette_and_alpha_images_give_their_colours(tmp_path, mode):
    # Grey fills the three channels; a palette gives its colours; alpha is left out
    rng = np.random.default_rng(4)
    rgb = rng.integers(0, 256, size=(4, 6, 3), dtype=np.uint8)
    image = Image.fromarray(rgb)
    if mode in ("L", "LA"):
        image = image.convert("L")
        rgb = np.repeat(np.asarray(image)[:, :, None], 3, axis=2)
    if mode == "P":
        image = image.quantize(8)
        rgb = np.asarray(image.convert("RGB"))
    image.convert(mode).save(tmp_path / "t.png")
    np.testing.assert_allclose(read_texture(tmp_path / "t.png").texels,
                               srgb_to_linear(rgb / 255.0), rtol=1e-6)


def test_a_16_bit_grey_png_keeps_its_16_bits(tmp_path):
    grey = np.array([[0, 1000, 65535], [30000, 40000, 50000]], dtype=np.uint16)
    Image.fromarray(grey).save(tmp_path / "t.png")
    read = read_texture(tmp_path / "t.png")
    np.testing.assert_allclose(read.texels[:, :, 1], srgb_to_linear(grey / 65535.0),
                               rtol=1e-6, atol=1e-9)


def test_a_jpeg_is_read_as_pillow_decodes_it(tmp_path):
    pixels = np.zeros((8, 8, 3), dtype=np.uint8)
    pixels[:, :4] = (200, 120, 40)
    Image.fromarray(pixels).save(tmp_path / "t.jpg", quality=95)
    decoded = np.asarray(Image.open(tmp_path / "t.jpg").convert("RGB"))
    np.testing.assert_allclose(read_texture(tmp_path / "t.jpg").texels,
                               srgb_to_linear(decoded / 255.0), rtol=1e-6)


def test_files_that_cannot_be_read_say_why(tmp_path):
    with pytest.raises(TextureError, match="texture file not found: .*missing.png"):
        read_texture(tmp_path / "missing.png")
    (tmp_path / "notes.png").write_text("not an image")
    with pytest.raises(TextureError, match="notes.png: not an image Pillow reads"):
        read_texture(tmp_path / "notes.png")
    Image.fromarray(np.ones((2, 2), dtype=np.float32)).save(tmp_path / "float.tif")
    with pytest.raises(TextureError, match="float.tif: pixels of mode F are not read"):
        read_texture(tmp_path / "float.tif")
    (tmp_path / "folder.png").mkdir()
    with pytest.raises(TextureError, match="texture file not found"):
        read_texture(tmp_path / "folder.png")


# The bilinear look-up

# A 2 x 2 image (W = H = 2): row 0 (the top) a, b; row 1 c, d. Centres: a at (1/4, 3/4),
# b at (3/4, 3/4), c at (1/4, 1/4), d at (3/4, 1/4)
A, B, C, D = (0.1, 0.2, 0.3), (0.5, 0.6, 0.7), (0.9, 0.0, 0.4), (0.2, 0.8, 0.0)
SQUARE = texture([[A, B], [C, D]])


def test_texel_centres_give_their_texels():
    found = SQUARE.lookup(np.array([[0.25, 0.75], [0.75, 0.75], [0.25, 0.25], [0.75, 0.25]]))
    np.testing.assert_allclose(found, np.array([A, B, C, D], dtype=np.float32), rtol=1e-15)


def test_between_centres_the_look_up_is_bilinear():
    a, b, c, d = (np.array(colour, dtype=np.float32).astype(np.float64)
                  for colour in (A, B, C, D))
    # Halfway from a to b; a quarter of the way down from a to c; the middle of all four;
    # and the point (3/8, 5/8): 1/4 of the way from the a column to b, 1/4 from a's row
    # down to c's
    found = SQUARE.lookup(np.array([[0.5, 0.75], [0.25, 0.625], [0.5, 0.5], [0.375, 0.625]]))
    expected = [(a + b) / 2, 0.75 * a + 0.25 * c, (a + b + c + d) / 4,
                0.75 * (0.75 * a + 0.25 * b) + 0.25 * (0.75 * c + 0.25 * d)]
    np.testing.assert_allclose(found, expected, rtol=1e-14)


def test_the_image_wraps_around():
    a, b, c, d = (np.array(colour, dtype=np.float32).astype(np.float64)
                  for colour in (A, B, C, D))
    # u = 0 is halfway between the last column's centre (3/4 - 1) and the first's (1/4);
    # v = 1 (the top edge) halfway between row 0 and, wrapping, row 1
    found = SQUARE.lookup(np.array([[0.0, 0.75], [0.25, 1.0], [0.0, 0.0]]))
    np.testing.assert_allclose(found, [(a + b) / 2, (a + c) / 2, (a + b + c + d) / 4],
                               rtol=1e-14)
    # Whole periods change nothing, however far out, and negative coordinates wrap too
    rng = np.random.default_rng(5)
    uv = rng.random((200, 2))
    shift = rng.integers(-1000, 1000, size=(200, 2)).astype(np.float64)
    np.testing.assert_allclose(SQUARE.lookup(uv + shift), SQUARE.lookup(uv), atol=1e-9)
    far = SQUARE.lookup(np.array([[1e300, -1e300], [-3.0, 7.0]]))
    np.testing.assert_allclose(far, SQUARE.lookup(np.array([[0.0, 0.0], [0.0, 0.0]])))


def test_v_runs_up_the_image_and_u_across_it():
    # A 3 x 2 image (W 3, H 2) of distinct texels: a point in the top row's first texel
    # (u small, v large) reads row 0, column 0, as a point in the bottom-right reads the last
    rows = np.arange(18, dtype=np.float32).reshape(2, 3, 3) / 20.0
    image = texture(rows)
    found = image.lookup(np.array([[1 / 6, 3 / 4], [5 / 6, 1 / 4], [1 / 2, 3 / 4]]))
    np.testing.assert_allclose(found, [rows[0, 0], rows[1, 2], rows[0, 1]], rtol=1e-6)


def test_a_one_texel_image_is_its_colour_everywhere():
    single = texture([[[0.3, 0.6, 0.9]]])
    found = single.lookup(np.random.default_rng(6).uniform(-5, 5, (50, 2)))
    np.testing.assert_allclose(found, np.broadcast_to(np.float32([0.3, 0.6, 0.9]),
                                                      (50, 3)), rtol=1e-15)


# Texture coordinates on triangles

def test_texture_coordinates_interpolate_the_corners():
    corner_uv = np.array([[[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]],
                          [[0.2, 0.4], [0.6, 0.4], [0.2, 1.2]]])        # (2, 3, 2)
    triangle = np.array([0, 1, 1, 1])
    b1 = np.array([0.25, 0.0, 1.0, 0.5])
    b2 = np.array([0.5, 0.0, 0.0, 0.25])
    found = texture_coordinates(corner_uv, triangle, b1, b2)
    np.testing.assert_allclose(found, [[0.25, 0.5], [0.2, 0.4], [0.6, 0.4],
                                       [0.2 + 0.5 * 0.4, 0.4 + 0.25 * 0.8]], rtol=1e-15)


# MTL texture maps (photonmap/scene/mtl.py)

@pytest.mark.parametrize("written, expected", [
    ("wood.png", ("wood.png", [])),
    ("-s 2 2 1 -clamp on wood grain.png", ("wood grain.png", ["-s", "-clamp"])),
    ("-o 0.5 -bm 1 -imfchan l maps/x.png", ("maps/x.png", ["-o", "-bm", "-imfchan"])),
    ("-mm 0 1 -t 0.1 0.2 -texres 512 -blendu off -blendv on -boost 2 -cc off c.jpg",
     ("c.jpg", ["-mm", "-t", "-texres", "-blendu", "-blendv", "-boost", "-cc"])),
    ("-clamp on", ("", ["-clamp"])),
])
def test_map_statements_give_their_file_after_the_options(written, expected):
    assert read_map(written.split()) == expected


def test_maps_are_found_beside_the_mtl_as_written_or_by_their_bare_name(tmp_path):
    (tmp_path / "maps").mkdir()
    Image.fromarray(np.zeros((2, 2, 3), np.uint8)).save(tmp_path / "maps" / "a.png")
    Image.fromarray(np.zeros((2, 2, 3), np.uint8)).save(tmp_path / "b.png")
    mtl_file = tmp_path / "scene.mtl"
    assert find_texture(mtl_file, "maps/a.png") == tmp_path / "maps" / "a.png"
    assert find_texture(mtl_file, "maps\\a.png") == tmp_path / "maps" / "a.png"
    assert find_texture(mtl_file, "C:\\Users\\someone\\b.png") == tmp_path / "b.png"
    assert find_texture(mtl_file, "/elsewhere/b.png") == tmp_path / "b.png"
    assert find_texture(mtl_file, "maps/c.png") == tmp_path / "maps" / "c.png"   # missing


def test_material_maps_read_kd_ks_and_ns(tmp_path):
    pixels = np.array([[[255, 128, 0], [10, 20, 30]]], dtype=np.uint8)
    Image.fromarray(pixels).save(tmp_path / "colour.png")
    keys = {"Kd": ["1", "1", "1"], "map_Kd": ["-s", "2", "2", "colour.png"],
            "map_Ks": ["colour.png"], "map_Ns": ["colour.png"], "map_d": ["colour.png"]}
    maps = material_maps("scene.toml", "shapes[0].file", tmp_path / "m.mtl", "wood", keys)
    assert set(maps) == {"Kd", "Ks", "Ns"}                  # map_d is left out
    kd, written, options = maps["Kd"]
    assert written == "colour.png" and options == ["-s"] and kd.describe() == "2x1 texels, sRGB"
    np.testing.assert_allclose(kd.texels, srgb_to_linear(pixels / 255.0), rtol=1e-6)
    np.testing.assert_allclose(maps["Ns"][0].texels, pixels / 255.0, rtol=1e-6)  # a number
    assert maps["Ks"][0].srgb and not maps["Ns"][0].srgb


@pytest.mark.parametrize("words, reason", [
    (["missing.png"], "texture file not found: .*missing.png"),
    (["notes.png"], "notes.png: not an image Pillow reads"),
    (["-clamp", "on"], "names no image file"),
])
def test_material_maps_that_cannot_be_read_are_refused_in_a_line(tmp_path, words, reason):
    (tmp_path / "notes.png").write_text("not an image")
    with pytest.raises(SceneError) as error:
        material_maps("scene.toml", "shapes[0].file", tmp_path / "m.mtl", "wood",
                      {"Kd": ["0.5"], "map_Kd": words})
    message = str(error.value)
    assert message.startswith(f"scene.toml: shapes[0].file: {tmp_path / 'm.mtl'}: material "
                              f"wood: map_Kd {' '.join(words)}: ")
    assert re.search(reason, message) and "\n" not in message


def test_a_map_without_kd_is_the_reflectance_itself():
    # The map multiplies Kd; with no Kd written the map is rho_d (Kd 1), where a material
    # with neither gets the grey 0.8 of materials the files do not define
    textured, _, _ = mtl_material("scene.toml", "shapes[0]", "wood", {"map_Kd": ["w.png"]})
    plain, _, left_out = mtl_material("scene.toml", "shapes[0]", "grey", {"map_d": ["d.png"]})
    assert np.array_equal(textured.diffuse, [1.0, 1.0, 1.0])
    assert np.array_equal(plain.diffuse, [0.8, 0.8, 0.8]) and left_out == ["map_d"]


# Texture coordinates of the scene file's shapes (photonmap/scene/shapes.py)

def test_the_rectangle_and_the_cube_take_the_square_upright():
    triangles, _ = shapes.rectangle_geometry()
    uv = shapes.rectangle_uv()
    np.testing.assert_array_equal(uv, (triangles[:, :, :2] + 1.0) / 2.0)
    assert uv.min() == 0.0 and uv.max() == 1.0
    # Each face of the cube is the square turned: its corners take the square's uv
    cube, _ = shapes.cube_geometry()
    cube_uv = shapes.cube_uv()
    assert cube_uv.shape == (12, 3, 2) and len(cube) == 12
    for face in range(6):
        np.testing.assert_array_equal(cube_uv[2 * face:2 * face + 2], uv)


def test_the_sphere_takes_latitude_and_longitude_without_a_seam():
    triangles, _ = shapes.sphere_geometry(3)
    uv = shapes.sphere_uv(triangles)
    centre = triangles.mean(axis=1)
    centre = centre / np.linalg.norm(centre, axis=1, keepdims=True)
    # At each triangle's centre the interpolated v is the latitude's, and the u is the
    # longitude's up to whole turns (the texture wraps): a few thousandths at 3
    # subdivisions, the chord's error; no triangle straddles the seam or a pole wrongly
    mean_uv = uv.mean(axis=1)
    latitude = 0.5 + np.arcsin(centre[:, 1]) / np.pi
    longitude = 0.5 + np.arctan2(centre[:, 0], centre[:, 2]) / (2 * np.pi)
    turns = mean_uv[:, 0] - longitude
    polar = np.abs(centre[:, 1]) > 0.99
    assert np.max(np.abs(mean_uv[:, 1] - latitude)) < 0.01
    assert np.max(np.abs(turns[~polar] - np.round(turns[~polar]))) < 0.01
    assert np.max(uv[:, :, 0].max(axis=1) - uv[:, :, 0].min(axis=1)) < 0.2
    assert np.all(uv[:, :, 1] >= 0.0) and np.all(uv[:, :, 1] <= 1.0)


def test_a_mirroring_transform_keeps_each_corner_its_coordinates():
    triangles, normals = shapes.rectangle_geometry()
    uv = shapes.rectangle_uv()
    mirror = np.diag([-1.0, 1.0, 1.0, 1.0])
    placed, _, placed_uv = shapes.place(triangles, normals, mirror, uv)
    # The winding is flipped back (corners 1 and 2 swap): each corner keeps its uv
    np.testing.assert_array_equal(placed[:, 1, 0], -triangles[:, 2, 0])
    np.testing.assert_array_equal(placed_uv, uv[:, [0, 2, 1]])


# Textured scenes: what is read, and the reflectance every pass takes at a hit

def test_a_toml_material_names_its_texture_beside_the_scene_file():
    scene = load_scene(DATA / "plane-texture.toml")
    (material,) = scene.materials
    assert material.texture.file == DATA / "textures" / "checker.png"
    np.testing.assert_array_equal(material.diffuse, [0.9, 0.9, 0.9])
    assert scene.textured.tolist() == [True, True] and scene.texture_uv.shape == (2, 3, 2)
    assert scene.notes == ("floor: material checker, texture textures/checker.png (16x8 "
                           "texels, sRGB) on 2 of its 2 triangles",)


@pytest.mark.parametrize("value, reason", [
    ('"textures/missing.png"', "texture file not found: .*missing.png"),
    ('"notes.txt"', "notes.txt: not an image Pillow reads"),
    ("3", "must be the name of an image file, not 3"),
])
def test_a_toml_texture_that_cannot_be_read_is_refused_in_a_line(tmp_path, value, reason):
    (tmp_path / "notes.txt").write_text("not an image")
    text = (DATA / "plane-texture.toml").read_text().replace(
        'texture = "textures/checker.png"', f"texture = {value}")
    (tmp_path / "scene.toml").write_text(text)
    with pytest.raises(SceneError) as error:
        load_scene(tmp_path / "scene.toml")
    message = str(error.value)
    assert message.startswith(f"{tmp_path / 'scene.toml'}: materials.checker.texture: ")
    assert re.search(reason, message) and "\n" not in message


def test_a_texture_without_diffuse_is_the_reflectance_itself(tmp_path):
    text = (DATA / "plane-texture.toml").read_text().replace("diffuse = 0.9\n", "")
    text = text.replace('"textures/checker.png"', f'"{DATA / "textures" / "checker.png"}"')
    (tmp_path / "scene.toml").write_text(text)
    np.testing.assert_array_equal(load_scene(tmp_path / "scene.toml").materials[0].diffuse,
                                  [1.0, 1.0, 1.0])


def test_untextured_scenes_carry_no_texture_arrays_and_take_kd():
    # No texture: the scene holds no texture arrays, hits keep no barycentrics (nothing
    # reads them), and rho_d is the material's Kd
    scene = load_scene("cornell")
    assert scene.textured is None and scene.texture_uv is None
    rng = np.random.default_rng(8)
    hits = RayTracer(scene, workers=1).intersect(np.zeros((200, 3)),
                                                 sample_uniform_sphere(rng.random((200, 2))))
    hits = hits.select(hits.hit)                   # the box is open at the front
    assert len(hits) > 100 and hits.u is None and hits.select(np.arange(5)).v is None
    rho = diffuse_reflectance(scene, hits, hits.material)
    np.testing.assert_array_equal(rho, scene.diffuse[hits.material])


def test_the_reflectance_at_a_hit_is_kd_times_the_texture_there():
    # Rays straight down onto plane-texture's floor (the square [-1, 1]^2 turned to face
    # up, scaled by 3.5: local x = x / 3.5, local y = -z / 3.5), so the rectangle's
    # (u, v) = ((x' + 1) / 2, (y' + 1) / 2) are known at each hit without barycentrics
    scene = load_scene(DATA / "plane-texture.toml")
    rng = np.random.default_rng(7)
    start = np.column_stack([rng.uniform(-3.4, 3.4, 500), np.full(500, 2.0),
                             rng.uniform(-3.4, 3.4, 500)])
    hits = RayTracer(scene, workers=1).intersect(start, np.tile([0.0, -1.0, 0.0], (500, 1)))
    assert np.all(hits.hit)
    uv = np.column_stack([(hits.position[:, 0] / 3.5 + 1) / 2,
                          (-hits.position[:, 2] / 3.5 + 1) / 2])
    texture = scene.materials[0].texture
    expected = 0.9 * texture.lookup(uv)
    found = diffuse_reflectance(scene, hits, hits.material)
    np.testing.assert_allclose(found, expected, rtol=1e-6)
    # (the image's top row at the far side, -z: v runs up the image, away from the camera)
    far = hits.position[:, 2] < -3.0
    np.testing.assert_allclose(found[far], 0.9 * texture.lookup(uv[far]), rtol=1e-6)
    # Rows of the hits, as the photons' survivors take them
    rows = np.arange(0, 500, 7)
    np.testing.assert_array_equal(diffuse_reflectance(scene, hits, hits.material[rows], rows),
                                  found[rows])
    # Misses (triangle -1) are left as they are by the texture step
    values = np.ones((2, 3))
    apply_textures(scene, values, np.array([-1, 0]), np.array([0.0, 0.25]),
                   np.array([0.0, 0.25]))
    np.testing.assert_array_equal(values[0], [1.0, 1.0, 1.0])
    assert not np.array_equal(values[1], [1.0, 1.0, 1.0])


def write_quads(tmp_path, texture_lines):
    """Two unit quads of material "wood" (Kd 0.5 and ``texture_lines``, wood.png a grey
    2 x 2 image), the first with vt, the second without."""
    Image.fromarray(np.full((2, 2, 3), 128, np.uint8)).save(tmp_path / "wood.png")
    return scene_files.write_quads(tmp_path, "Kd 0.5 0.5 0.5\n" + texture_lines)


def test_an_mtl_texture_goes_on_the_faces_with_vt_and_the_plan_says_so(tmp_path):
    scene = load_scene(write_quads(tmp_path, "map_Kd -s 1 1 wood.png\nmap_Ks wood.png\n"))
    (material,) = scene.materials
    assert material.texture.describe() == "2x2 texels, sRGB"
    assert material.glossy_texture is None              # Kd alone: no lobe for map_Ks
    assert scene.textured.tolist() == [True, True, False, False]
    assert scene.glossy_textured is None
    assert ("shapes[0] (quads): quads/wood: 4 triangles, diffuse, textured: map_Kd wood.png "
            "(2x2 texels, sRGB) (options left out: -s); map_Ks wood.png left out (no glossy "
            "lobe: Ks and Ns with illum 2); on 2 of its 4 triangles (the others have no vt "
            "and take Kd alone)" in scene.notes), scene.notes
    # The faces without vt take Kd alone; the others Kd times the texture
    hits = RayTracer(scene, workers=1).intersect(
        np.array([[0.7, 0.2, 1.0], [0.2, 0.7, 1.0], [2.7, 0.2, 1.0], [2.2, 0.7, 1.0]]),
        np.tile([0.0, 0.0, -1.0], (4, 1)))
    assert hits.triangle.tolist() == [0, 1, 2, 3]
    rho = diffuse_reflectance(scene, hits, hits.material)
    np.testing.assert_allclose(rho[:2], 0.5 * srgb_to_linear(128 / 255), rtol=1e-6)
    np.testing.assert_array_equal(rho[2:], 0.5)


def test_an_mtl_texture_found_by_its_bare_name_says_so(tmp_path):
    scene = load_scene(write_quads(tmp_path, "map_Kd C:\\Users\\maps\\wood.png\n"))
    assert any("textured: map_Kd C:\\Users\\maps\\wood.png (2x2 texels, sRGB, found as "
               "wood.png beside quads.mtl)" in note for note in scene.notes), scene.notes


def test_an_mtl_texture_that_is_missing_is_refused(tmp_path):
    scene_file = write_quads(tmp_path, "map_Kd maps/oak.png\n")
    with pytest.raises(SceneError, match=r"quads.toml: shapes\[0\] \(quads\).file: .*"
                                         r"quads.mtl: material wood: map_Kd maps/oak.png: "
                                         r"texture file not found: .*maps/oak.png$"):
        load_scene(scene_file)


def test_a_shape_without_texture_coordinates_takes_the_diffuse_alone(tmp_path):
    import trimesh

    trimesh.creation.box().export(tmp_path / "box.stl")
    scene = scene_from_dict({
        "camera": {"position": [0, 0, 4], "look_at": [0, 0, 0], "fov": 60, "width": 8,
                   "height": 8},
        "materials": {"wood": {"texture": str(DATA / "textures" / "checker.png")}},
        "shapes": [{"name": "box", "type": "mesh", "file": "box.stl", "material": "wood"}],
        "lights": [{"position": [0, 0, 3], "intensity": 1}]}, path=tmp_path / "scene.toml")
    assert scene.textured is None
    assert (f"box: material wood, texture {DATA / 'textures' / 'checker.png'} (16x8 texels, "
            "sRGB) on 0 of its 12 triangles (the others have no texture coordinates: diffuse "
            "alone)" in scene.notes)


# The passes on textured scenes

def plane_reflectance(scene, position):
    """rho at points of plane-texture's floor, from the rectangle's (u, v) as above."""
    uv = np.column_stack([(position[:, 0] / 3.5 + 1) / 2, (-position[:, 2] / 3.5 + 1) / 2])
    return scene.materials[0].diffuse * scene.materials[0].texture.lookup(uv)


def test_photons_are_reflected_with_the_texture_where_they_land():
    # plane-texture: every photon that lands is reflected with probability P_d = max_c
    # rho_c(x) (white light) and power Phi rho_c / P_d, and then leaves the scene. So the
    # power that escapes after a bounce is sum_i Phi_i rho(x_i) over the landed photons,
    # within its binomial noise: sd^2 = sum_i (Phi_i rho_c / P_d)^2 P_d (1 - P_d).
    scene = load_scene(DATA / "plane-texture.toml")
    rng = np.random.default_rng(11)
    photons = emit_photons(scene, 40_000, rng=rng)
    records, stats = trace_photons(scene, RayTracer(scene, workers=1), photons, rng=rng)
    landed = records.select(records.bounces == 0)
    rho = plane_reflectance(scene, landed.position)
    p_d = rho.max(axis=1, keepdims=True)
    expected = (landed.power * rho).sum(axis=0)
    reflected = stats.escaped_power - (stats.emitted_power - landed.power.sum(axis=0))
    sd = np.sqrt(((landed.power * rho / p_d) ** 2 * p_d * (1 - p_d)).sum(axis=0))
    assert np.all(np.abs(reflected - expected) < 4 * sd), (reflected, expected, sd)
    assert stats.diffuse == pytest.approx(p_d.sum(), abs=4 * np.sqrt(p_d.sum()))
    # The texture matters here: the plane's Kd alone would reflect 0.9 of what landed
    assert np.all(np.abs(0.9 * landed.power.sum(axis=0) - expected) > 30 * sd)


def plane_pixel_spread(scene, size):
    """The closed-form image of plane-texture and the spread (standard deviation) of
    (rho / pi) E over each pixel, (size, size, 3) each."""
    radiance = closed_form.plane_radiance(scene, size, size)
    return radiance.mean(axis=2), radiance.std(axis=2)


def test_a_textured_plane_under_a_point_light_is_its_closed_form_pixel_by_pixel():
    # L = rho(u, v) E / pi averaged over each pixel (closed_form.plane_image). The render
    # takes spp uniform samples in each pixel (direct light by shadow rays, exact at each
    # sample; no indirect light), so pixel by pixel its error is the samples' noise,
    # sd / sqrt(spp), sd the spread of L over the pixel: z = error / (sd / sqrt(spp)) is
    # about normal. 32x32, 64 spp: over seeds 1-3 |z| reached 3.45-3.59 and z's sd was
    # 0.98-1.00. Bounds: |z| < 5 everywhere (P about 2e-3 for the 3,072 values), sd
    # within 0.9 to 1.1. (A texture one texel off, or upside down, gives |z| in the tens.)
    scene = load_scene(DATA / "plane-texture.toml")
    exact, spread = plane_pixel_spread(scene, 32)
    result = render(scene, RenderSettings.for_scene(scene, spp=64, width=32, height=32,
                                                    seed=2, workers=1))
    z = (result.image - exact) / (spread / np.sqrt(64))
    assert np.max(np.abs(z)) < 5.0
    assert 0.9 < np.std(z) < 1.1
    # The texture shows: the image is far from the plane's of a flat Kd 0.9 ...
    flat = closed_form.plane_image(replace(scene, materials=(replace(
        scene.materials[0], texture=None),), textured=None, texture_uv=None), 32, 32)
    assert relative_mse(result.image, flat) > 100 * relative_mse(result.image, exact)


def test_the_path_tracer_sees_the_textured_plane_within_its_standard_errors():
    # The path tracer (photonmap.measure.reference) on plane-texture, 32x32, 64 spp,
    # seed 4: its mean over the image and over the 8x8 pixels under the light within 3
    # standard errors of the closed form, and per pixel z = error / SE, the SE from its 4
    # replicates (Student's t, 3 degrees of freedom), over t_0.9% in less than 2% of the
    # pixels (0.9% by chance), as tests/test_reference.py holds plane-point
    scene = load_scene(DATA / "plane-texture.toml")
    result = path_trace(scene, 64, seed=4, width=32, height=32, workers=1)
    exact = closed_form.plane_image(scene, 32, 32)
    for rows in (slice(None), slice(12, 20)):
        block = result.image[rows, rows].astype(np.float64)
        error = np.sqrt(result.variance[rows, rows].sum(axis=(0, 1))) / block[..., 0].size
        assert np.all(np.abs(block.mean(axis=(0, 1)) - exact[rows, rows].mean(axis=(0, 1)))
                      <= 3.0 * error)
    z = (result.image - exact) / result.standard_error
    assert np.mean(np.abs(z) > stats.t.isf(0.009 / 2, REPLICATES - 1)) < 0.02


@pytest.mark.parametrize("name, bound", [("textured-box", 0.0055),
                                         ("textured-box-flat", 0.0040)])
def test_the_textured_box_against_mitsuba_reading_the_same_files(name, bound):
    # textured-box.obj and checker.png as Mitsuba 3 reads them itself (its OBJ reader and
    # bitmap texture: tests/data/obj/README.md), against photonmap at 32x32, 50k photons,
    # 8 spp, final gathering of 16 rays at 2 of them (as McGuire's box in test_obj.py).
    # Measured over seeds 1-4: relative MSE 0.0041-0.0048 textured, 0.0031-0.0033 for
    # its flat twin (the texture's mean colour); channel means within 1.7% of Mitsuba's.
    # The textured error is the twin's times 1.3-1.5 at every budget tried (0.00097-0.00116
    # against 0.00073-0.00094 at the scenes' defaults, 128x128), and both fall to 7e-5
    # and 6e-5 at 1M photons, 512 spp, 64 of them gathering with 64 rays: noise of the
    # texture's spread within pixels and across gather rays, not a bias. Bounds 0.0055
    # and 0.0040, 3%.
    scene = load_scene(DATA / "obj" / f"{name}.toml")
    reference, light = reference_blocks(DATA / "obj" / f"{name}-mitsuba.npy")
    result = render(scene, check_settings(scene, seed=3))
    image = result.image.astype(np.float64)
    assert relative_mse(image[~light], reference[~light]) < bound
    ratio = image[~light].mean(axis=0) / reference[~light].mean(axis=0)
    assert np.all(np.abs(ratio - 1) < 0.03), ratio
