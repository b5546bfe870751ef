"""Textures (photonmap/scene/texture.py): sRGB decoding, the bilinear look-up that wraps
around, texture coordinates on triangles, image files that cannot be read, and the MTL
maps that name them (photonmap/scene/mtl.py).

The expected values are worked out by hand from the texels written, with the look-up's
convention: the centre of texel (column i, row j) of a W x H image, row 0 at its top, is
at u = (i + 1/2) / W, v = 1 - (j + 1/2) / H.
"""

import re

import numpy as np
import pytest
from PIL import Image

from photonmap.scene import SceneError, shapes
from photonmap.scene.mtl import find_texture, material_maps, mtl_material, read_map
from photonmap.scene.texture import (Texture, TextureError, read_texture, srgb_to_linear,
                                     texture_coordinates)
from photonmap.support.image import linear_to_srgb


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
    assert read.describe() == "t.png (7x5, sRGB)"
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
    kd, options = maps["Kd"]
    assert options == ["-s"] and kd.describe() == "colour.png (2x1, sRGB)"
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
