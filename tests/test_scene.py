"""Scene files: the Cornell box number for number, shapes and their placing, and bad
files refused with the file, the entry and the reason."""

import numpy as np
import pytest

from photonmap.render import camera_frame
from photonmap.scene import (SceneError, face_normals, list_scenes, load_scene,
                             scene_from_dict, triangle_areas)
from photonmap.scene.shapes import rotation_matrix

CAMERA = {"position": [0, 0, 5], "look_at": [0, 0, 0], "fov": 40, "width": 8, "height": 8}


def one_shape(shape, material=None):
    return {"camera": CAMERA,
            "materials": {"m": material or {"diffuse": 0.5}},
            "shapes": [dict({"material": "m"}, **shape)],
            "lights": [{"type": "point", "position": [0, 3, 0], "intensity": 1}]}


def shape_named(scene, name):
    shape = next(s for s in scene.shapes if s.name == name)
    return scene.triangles[shape.start:shape.stop]


def test_cornell_box_is_mitsubas_number_for_number():
    scene = load_scene("cornell")
    materials = {m.name: m for m in scene.materials}
    assert np.allclose(materials["white"].diffuse, [0.885809, 0.698859, 0.666422])
    assert np.allclose(materials["red"].diffuse, [0.570068, 0.0430135, 0.0443706])
    assert np.allclose(materials["green"].diffuse, [0.105421, 0.37798, 0.076425])
    assert np.allclose(materials["light"].emission, [18.387, 13.9873, 6.75357])
    (light,) = scene.area_lights
    assert light.area == pytest.approx(0.46 * 0.38)
    assert np.allclose(light.normal, [0, -1, 0])                  # it shines down
    floor = shape_named(scene, "floor")
    assert np.allclose(face_normals(floor), [0, 1, 0])
    assert np.allclose(floor[:, :, 1], -1)
    assert np.allclose(face_normals(shape_named(scene, "red wall")), [1, 0, 0])
    assert np.allclose(shape_named(scene, "red wall")[:, :, 0], -1)
    camera = scene.camera
    assert (camera.width, camera.height, camera.fov) == (256, 256, 39.3077)
    forward, right, up = camera_frame(camera)
    assert np.allclose(right, [1, 0, 0])                          # red wall (x = -1) on the left
    assert len(scene.triangles) == 6 * 2 + 2 * 12


def test_transforms_apply_as_t_r_s():
    scene = scene_from_dict(one_shape({"type": "rectangle", "translate": [1, 2, 3],
                                       "rotate": {"axis": "y", "degrees": 90},
                                       "scale": [2, 3, 1]}))
    corners = np.unique(scene.triangles.reshape(-1, 3).round(12), axis=0)
    # S: x in [-2, 2], y in [-3, 3]; R about y by 90 degrees sends x to -z; then T
    expected = np.array([[1, 2 + sy, 3 - sx] for sx in (-2, 2) for sy in (-3, 3)], float)
    assert np.allclose(np.sort(corners, axis=0), np.sort(expected, axis=0))
    assert np.allclose(face_normals(scene.triangles), [1, 0, 0])  # +z rotated to +x


def test_a_matrix_places_a_shape_like_its_transform():
    matrix = np.eye(4)
    matrix[:3, :3] = rotation_matrix(np.array([0, 0, 1.0]), 30) * 2
    matrix[:3, 3] = [0.5, 0, -1]
    by_matrix = scene_from_dict(one_shape({"type": "cube", "matrix": matrix.tolist()}))
    by_parts = scene_from_dict(one_shape({"type": "cube", "translate": [0.5, 0, -1],
                                          "rotate": {"axis": "z", "degrees": 30},
                                          "scale": 2}))
    assert np.allclose(by_matrix.triangles, by_parts.triangles)


def test_cube_normals_point_outwards_even_when_mirrored():
    for scale in (1, [-1, 1, 1]):
        scene = scene_from_dict(one_shape({"type": "cube", "scale": scale}))
        centre = scene.triangles.mean(axis=1)
        assert np.all(np.einsum("ij,ij->i", face_normals(scene.triangles), centre) > 0)
        assert triangle_areas(scene.triangles).sum() == pytest.approx(24.0)


def test_sphere_is_round_with_smooth_normals():
    scene = scene_from_dict(one_shape({"type": "sphere", "center": [1, 0, 0],
                                       "radius": 0.5}))
    vertices = scene.triangles.reshape(-1, 3)
    assert np.allclose(np.linalg.norm(vertices - [1, 0, 0], axis=1), 0.5)
    normals = scene.vertex_normals.reshape(-1, 3)
    assert np.allclose(normals, (vertices - [1, 0, 0]) / 0.5)
    # the tessellation's area approaches 4 pi r^2 from below
    area = triangle_areas(scene.triangles).sum()
    assert 0.99 * np.pi < area < np.pi


def test_mesh_files_load_through_trimesh(tmp_path):
    (tmp_path / "tri.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    data = one_shape({"type": "mesh", "file": "tri.obj", "scale": 2})
    scene = scene_from_dict(data, path=tmp_path / "scene.toml")
    assert scene.triangles.shape == (1, 3, 3)
    assert triangle_areas(scene.triangles)[0] == pytest.approx(2.0)


def test_an_emissive_shape_is_an_area_light():
    scene = scene_from_dict(one_shape({"type": "rectangle", "scale": 0.5},
                                      {"diffuse": 0.2, "emission": [1, 2, 3]}))
    (light,) = scene.area_lights
    assert light.area == pytest.approx(1.0)
    assert np.allclose(light.power, np.pi * np.array([1, 2, 3]))


def test_scenes_are_found_by_name_from_anywhere(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert load_scene("cornell").name == "cornell"
    names = [name for name, _ in list_scenes()]
    assert "cornell" in names


def write(tmp_path, text):
    path = tmp_path / "bad.toml"
    path.write_text(text)
    return path


GOOD = """
[camera]
position = [0, 0, 5]
look_at = [0, 0, 0]
fov = 40
width = 8
height = 8
[materials.white]
diffuse = 0.5
[[shapes]]
type = "rectangle"
material = "white"
[[lights]]
position = [0, 1, 1]
intensity = 1
"""


@pytest.mark.parametrize("change, entry, reason", [
    (("diffuse = 0.5", "diffuse = 0.5\nshiny = 1"), "materials.white.shiny", "unknown key"),
    (("diffuse = 0.5", "diffuse = [0.5, 1.2, 0.5]"), "materials.white.diffuse", "[0, 1]"),
    (("diffuse = 0.5", "diffuse = -0.1"), "materials.white.diffuse", "[0, 1]"),
    (("diffuse = 0.5", "diffuse = 0.6\nspecular = 0.5"), "materials.white", "exceeds 1"),
    (("diffuse = 0.5", "diffuse = 0.6\nglossy = 0.5\nroughness = 0.2"), "materials.white",
     "diffuse + specular + transmission + glossy exceeds 1"),
    (("diffuse = 0.5", "diffuse = 0.5\nglossy = 0.3"), "materials.white.roughness",
     "missing"),
    (("diffuse = 0.5", "glossy = 0.5\nroughness = 0"), "materials.white.roughness",
     "between 0.001 and 1.0"),
    (("diffuse = 0.5", "glossy = 0.5\nroughness = 1.5"), "materials.white.roughness",
     "between 0.001 and 1.0"),
    (("diffuse = 0.5", "glossy = 0.5\nroughness = 0.1\nspecular = 0.2"),
     "materials.white.glossy", "a diffuse part only"),
    (('type = "rectangle"', 'type = "mesh"\nfile = "missing.obj"'), "shapes[0].file",
     "not found"),
    (('material = "white"', 'material = "black"'), "shapes[0].material", "unknown material"),
    (("width = 8", "width = 0"), "camera.width", "between"),
    (("fov = 40", "fov = nan"), "camera.fov", "number"),
    (("[camera]", "[camera\n"), "toml", "not valid TOML"),
])
def test_bad_scene_files_name_the_file_the_entry_and_the_reason(tmp_path, change, entry,
                                                                reason):
    path = write(tmp_path, GOOD.replace(*change))
    with pytest.raises(SceneError) as caught:
        load_scene(path)
    message = str(caught.value)
    assert str(path) in message
    assert entry in message
    assert reason in message
    assert "\n" not in message


def test_the_good_file_loads(tmp_path):
    assert len(load_scene(write(tmp_path, GOOD)).triangles) == 2


def test_a_glossy_material_is_read_and_said(tmp_path):
    # glossy is rho_g, roughness GGX's alpha itself (photonmap/glossy.py); the plan says it
    scene = load_scene(write(tmp_path, GOOD.replace(
        "diffuse = 0.5", "diffuse = 0.5\nglossy = [0.3, 0.2, 0.1]\nroughness = 0.25")))
    white = scene.materials[0]
    assert np.array_equal(white.glossy, [0.3, 0.2, 0.1]) and white.roughness == 0.25
    assert np.array_equal(scene.glossy, [[0.3, 0.2, 0.1]])
    assert scene.notes == ("materials.white: glossy lobe, GGX alpha 0.25 (roughness), "
                           "reflectance 0.3 0.2 0.1 (glossy)",)
    plain = load_scene(write(tmp_path, GOOD))
    assert not plain.materials[0].glossy.any() and plain.notes == ()


def test_an_unknown_scene_name_lists_the_known_ones():
    with pytest.raises(SceneError, match="cornell"):
        load_scene("no-such-scene")
