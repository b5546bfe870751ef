"""Wavefront OBJ scenes: MTL materials read from trimesh's ``material.kwargs``, smooth or
flat normals, a bare ``.obj`` framed by a default camera, and bad files refused with the
file, the entry and the reason.
"""

from pathlib import Path

import numpy as np
import pytest

from photonmap.__main__ import main
from photonmap.render import RenderSettings, camera_frame, render
from photonmap.scene import SceneError, face_normals, load_scene, scene_from_dict
from photonmap.scene.mtl import mtl_material, read_mtl
from photonmap.scene.obj import read_obj
from photonmap.support.image import relative_mse
from photonmap.support.trace import RayTracer

from mitsuba_checks import check_settings, reference_blocks

MTL = """\
newmtl white
Kd 0.8 0.7 0.6
Ks 0.5 0.5 0.5
illum 2
newmtl chrome
Kd 0.1 0.1 0.1
Ks 0.85 0.85 0.85
illum 3
newmtl glass
Kd 0 0 0
Ks 1 1 1
Ni 1.33
illum 7
newmtl smoky
Kd 0.4 0.4 0.4
d 0.25
Ni 1.5
newmtl lamp
Kd 0 0 0
Ke 5 4 3
"""


def write_obj(path, mtl=MTL, normals=True):
    """Five quads (one per material) in the plane z = 0, side by side along x."""
    (path.parent / "things.mtl").write_text(mtl)
    lines = ["mtllib things.mtl"]
    if normals:
        lines.append("vn 0 0 1")
    for number, name in enumerate(["white", "chrome", "glass", "smoky", "lamp"]):
        x = 2.0 * number
        lines += [f"v {x} 0 0", f"v {x + 1} 0 0", f"v {x + 1} 1 0", f"v {x} 1 0"]
        first = 4 * number + 1
        corners = [first, first + 1, first + 2, first + 3]
        if normals:
            face = " ".join(f"{c}//1" for c in corners)
        else:
            face = " ".join(str(c) for c in corners)
        lines += [f"usemtl {name}", f"f {face}"]
    path.write_text("\n".join(lines) + "\n")
    return path


def toml_with(obj_path):
    return {
        "camera": {"position": [4, 0.5, 10], "look_at": [4, 0.5, 0], "fov": 60,
                   "width": 8, "height": 8},
        "shapes": [{"name": "things", "type": "mesh", "file": obj_path.name}],
    }


def test_mtl_keys_become_materials(tmp_path):
    obj = write_obj(tmp_path / "things.obj")
    scene = scene_from_dict(toml_with(obj), path=tmp_path / "scene.toml")
    materials = {m.name: m for m in scene.materials}
    assert set(materials) == {"things/white", "things/chrome", "things/glass",
                              "things/smoky", "things/lamp"}
    white, chrome, glass = (materials["things/white"], materials["things/chrome"],
                            materials["things/glass"])
    # Kd exactly (not the uint8 of material.diffuse); Ks of illum 2 is a highlight: left out
    assert np.array_equal(white.diffuse, [0.8, 0.7, 0.6]) and not white.specular.any()
    # illum 3: a mirror of reflectance Ks beside its diffuse part
    assert np.array_equal(chrome.specular, [0.85] * 3)
    assert np.array_equal(chrome.diffuse, [0.1] * 3)
    # illum 7: clear glass of index Ni
    assert np.array_equal(glass.transmission, [1.0] * 3) and glass.ior == 1.33
    assert not glass.diffuse.any() and not glass.specular.any()
    # d = 0.25: 75% transmission, the diffuse part scaled by what is left
    smoky = materials["things/smoky"]
    assert np.allclose(smoky.transmission, 0.75) and np.allclose(smoky.diffuse, 0.1)
    # Ke: an emitter, and its quad an area light
    assert np.array_equal(materials["things/lamp"].emission, [5, 4, 3])
    assert [light.name for light in scene.area_lights] == ["things/lamp"]
    assert scene.area_lights[0].area == pytest.approx(1.0)
    assert scene.has_specular


def test_vertex_normals_are_used_and_missing_ones_mean_flat(tmp_path):
    # With vn the file's normals are kept; without them the face normals (flat shading),
    # not trimesh's averages over the quads' shared corners.
    smooth = write_obj(tmp_path / "smooth.obj")
    text = smooth.read_text().replace("vn 0 0 1", "vn 0.6 0 0.8")
    smooth.write_text(text)
    scene = scene_from_dict(toml_with(smooth), path=tmp_path / "a.toml")
    assert np.allclose(scene.vertex_normals, [0.6, 0, 0.8])
    flat = write_obj(tmp_path / "flat.obj", normals=False)
    scene = scene_from_dict(toml_with(flat), path=tmp_path / "b.toml")
    assert np.allclose(scene.vertex_normals, [0, 0, 1])


def test_a_bare_obj_is_framed_and_lit(tmp_path):
    obj = write_obj(tmp_path / "things.obj", mtl=MTL.split("newmtl lamp")[0])
    scene = load_scene(obj)
    # the camera looks at the centre of the bounding box and sees it
    assert np.allclose(scene.camera.look_at, [4.5, 0.5, 0.0])
    tracer = RayTracer(scene, workers=1)
    origin = scene.camera.position[None, :]
    direction = (scene.camera.look_at - scene.camera.position)[None, :]
    direction = direction / np.linalg.norm(direction)
    assert tracer.intersect(origin, direction).hit[0]
    # every corner of the bounding box is inside the field of view
    corners = np.array([[x, y, 0.0] for x in (0, 9) for y in (0, 1)])
    forward, _, _ = camera_frame(scene.camera)
    to_corner = corners - scene.camera.position
    cosine = to_corner @ forward / np.linalg.norm(to_corner, axis=1)
    assert np.all(cosine > np.cos(np.radians(scene.camera.fov / 2)))
    # no emitter in the file: a point light at the camera
    assert len(scene.point_lights) == 1
    assert np.allclose(scene.point_lights[0].position, scene.camera.position)
    # with the lamp, its own light and no extra one
    with_lamp = load_scene(write_obj(tmp_path / "lit.obj"))
    assert with_lamp.area_lights and not with_lamp.point_lights


def test_render_takes_a_bare_obj(tmp_path, capsys):
    obj = write_obj(tmp_path / "things.obj")
    status = main(["render", str(obj), "--photons", "2000", "--caustic-photons", "2000",
                   "--spp", "1", "--size", "16x16", "--no-progress",
                   "--out", str(tmp_path / "things.png")])
    assert status == 0
    image = np.load(tmp_path / "things.npy")
    assert np.all(np.isfinite(image)) and image.max() > 0


@pytest.mark.parametrize("mtl, reason", [
    (MTL.replace("Ks 0.85 0.85 0.85", "Ks 0.95 0.95 0.95"), "exceeds 1"),
    (MTL.replace("Ni 1.33", "Ni glassy"), "not a number"),
    (MTL.replace("illum 2", "illum 2\nNs -5"), "Ns must lie between 0 and 1999998"),
    (MTL.replace("illum 2", "illum 2\nNs shiny"), "Ns is not a number"),
])
def test_bad_materials_are_refused_naming_the_file_and_material(tmp_path, mtl, reason):
    obj = write_obj(tmp_path / "things.obj", mtl=mtl)
    with pytest.raises(SceneError) as error:
        scene_from_dict(toml_with(obj), path=tmp_path / "scene.toml")
    message = str(error.value)
    assert "scene.toml" in message and "things" in message and reason in message


def test_a_missing_obj_file_is_refused(tmp_path):
    data = toml_with(tmp_path / "nowhere.obj")
    with pytest.raises(SceneError, match="mesh file not found"):
        scene_from_dict(data, path=tmp_path / "scene.toml")


# The OBJ specification, a feature at a time: tests/data/obj/*.obj, each triangle written
# out here by hand from the file as written (a polygon is the fan from its first corner)

OBJ_DATA = Path(__file__).parent / "data" / "obj"


def fan(*corners):
    """The triangles (v1, vi, vi+1) of a polygon given by its corners."""
    return [[corners[0], corners[i], corners[i + 1]] for i in range(1, len(corners) - 1)]


def test_interleaved_blocks_and_negative_indices_name_the_vertices_just_written():
    mesh = read_obj(OBJ_DATA / "interleaved.obj")
    expected = (fan((0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0))
                + fan((0, 0, 1), (2, 0, 1), (2, 2, 1), (0, 2, 1))
                + fan((0, 0, 2), (3, 0, 2), (0, 3, 2))
                + fan((0, 0, 0), (5, 0, 3), (5, 5, 3)))          # f 1 -2 -1
    assert np.array_equal(mesh.triangles, expected)
    assert mesh.line.tolist() == [8, 8, 14, 14, 19, 23]
    assert np.array_equal(mesh.normals, np.repeat(face_normals(mesh.triangles)[:, None], 3, 1))
    assert mesh.normal_sources == {"flat": 18} and mesh.mtllibs == ()


def test_polygons_of_every_corner_form_are_fans_with_their_normals():
    mesh = read_obj(OBJ_DATA / "polygons.obj")
    v = {1: (0, 0, 0), 2: (1, 0, 0), 3: (2, 1, 0), 4: (1, 2, 0), 5: (0, 2, 0), 6: (-1, 1, 0)}
    expected = [triangle for face in ([1, 2, 3], [1, 2, 3, 4], [1, 2, 3, 4, 5],
                                      [1, 2, 3, 4, 5, 6])
                for triangle in fan(*(v[i] for i in face))]
    assert np.array_equal(mesh.triangles, expected)
    up, tilted = [0, 0, 1], [0, 0.6, 0.8]
    # 1 2 3 and 1/1 2/2 3/3 4/3: no vn, flat; 1//1 2//2 3//1 4//2 5//1; 1/1/2 ... 6/2/1
    expected_normals = ([[up] * 3] * 3 + [[up, tilted, up], [up, up, tilted], [up, tilted, up]]
                        + [[tilted] * 3, [tilted, tilted, up], [tilted, up, up],
                           [tilted, up, up]])
    assert np.allclose(mesh.normals, expected_normals, atol=1e-15)
    assert mesh.normal_sources == {"flat": 9, "vn": 21}
    assert mesh.left_out == {}
    # vt 1: (0, 0), 2: (1, 0), 3: (1, 1); the fans of 1/1 2/2 3/3 4/3 and of
    # 1/1/2 2/2/2 3/3/2 4/3/1 5/1/1 6/2/1 have them, the faces without vt do not
    vt = {1: (0, 0), 2: (1, 0), 3: (1, 1)}
    expected_uv = [[vt[a], vt[b], vt[c]] for a, b, c in
                   ((1, 2, 3), (1, 3, 3), (1, 2, 3), (1, 3, 3), (1, 3, 1), (1, 1, 2))]
    assert mesh.has_uv.tolist() == [False, True, True, False, False, False, True, True,
                                    True, True]
    assert np.array_equal(mesh.uv[mesh.has_uv], expected_uv)
    assert np.array_equal(mesh.uv[~mesh.has_uv], np.zeros((4, 3, 2)))


def test_groups_and_usemtl_name_the_faces_after_them():
    mesh = read_obj(OBJ_DATA / "groups.obj")
    v = {1: (0, 0, 0), 2: (1, 0, 0), 3: (1, 1, 0), 4: (0, 1, 0), 5: (2, 0, 0), 6: (2, 1, 0)}
    faces = [[1, 2, 3], [1, 3, 4], [2, 5, 6], [2, 6, 3], [5, 6, 3], [4, 3, 5]]
    assert np.array_equal(mesh.triangles, [[v[i] for i in face] for face in faces])
    assert mesh.line.tolist() == [12, 16, 19, 20, 24, 26]       # line 20 goes on in 21
    assert [mesh.group_names[g] for g in mesh.group] == [
        "default", "lamp_post", "left right", "left right", "default", "default"]
    assert [mesh.material_names[m] for m in mesh.material] == [
        "default", "white", "red", "red", "white", "no_such_material"]
    assert mesh.mtllibs == ("groups.mtl",)


def test_smoothing_groups_average_the_faces_sharing_a_vertex():
    mesh = read_obj(OBJ_DATA / "smoothing.obj")
    up = np.array([0.0, 0, 1])
    slope = np.array([-1.0, 0, 1]) / np.sqrt(2)
    # at vertices 2 and 3 the unit quad (vector area (0, 0, 2)) meets the sloped one
    # (vector area (-2, 0, 2)): (-1, 0, 2) / sqrt(5)
    edge = np.array([-1.0, 0, 2]) / np.sqrt(5)
    expected = [[up, edge, edge], [up, edge, up],               # s 1: f 1 2 3 4
                [edge, slope, slope], [edge, slope, edge],      # s 1: f 2 5 6 3
                [slope, slope, slope],                          # s off: f 2 5 6
                [slope, [1, 0, 0], slope]]                      # s 2: f 2 5//1 6
    assert np.allclose(mesh.normals, expected, atol=1e-15)
    assert mesh.normal_sources == {"smoothing": 14, "flat": 3, "vn": 1}


def test_mtl_keys_as_written():
    keys = read_mtl(OBJ_DATA / "materials.mtl")
    read = {name: mtl_material("scene.toml", "shapes[0]", name, table)
            for name, table in keys.items()}
    expected = {   # name: (diffuse, specular, transmission, ior, emission, kind)
        "matte": ([0.5, 0.4, 0.3], 0, 0, 1.5, 0,
                  "diffuse + glossy (GGX alpha 0.1961 from Ns 50)"),
        "mirror": (0.1, [0.8, 0.7, 0.6], 0, 1.5, 0, "diffuse + mirror"),
        "fresnel_mirror": (0, 0.9, 0, 1.5, 0, "mirror"),
        "clear_glass": (0, 0, [0.9, 1, 0.8], 1.33, 0,
                        "glass, index 1.33, transmission (0.9, 1, 0.8) (Tf)"),
        "dissolve": (0.6 * 0.25, 0, 0.75, 1.6, 0,                       # d 0.25
                     "diffuse + glass, index 1.6, transmission 0.75 (1 - d)"),
        "tr_glass": (0.5 * 0.6, 0, 0.4, 1.5, 0,                         # Tr 0.4
                     "diffuse + glass, index 1.5 (no Ni), transmission 0.4 (Tr)"),
        "lamp": (0.2, 0, 0, 1.5, [10, 8, 6], "diffuse + emitter"),
    }
    assert list(read) == list(expected)
    for name, (diffuse, specular, transmission, ior, emission, kind) in expected.items():
        material, read_kind, _ = read[name]
        for got, want in ((material.diffuse, diffuse), (material.specular, specular),
                          (material.transmission, transmission),
                          (material.emission, emission)):
            assert np.allclose(got, np.broadcast_to(want, 3), rtol=0, atol=1e-15), name
        assert material.ior == ior and read_kind == kind
    # Ks with illum 2 and Ns: a GGX lobe of reflectance Ks, alpha = sqrt(2 / (Ns + 2))
    matte = read["matte"][0]
    assert np.array_equal(matte.glossy, [0.2] * 3)
    assert matte.roughness == pytest.approx(np.sqrt(2 / 52), rel=1e-15)
    assert not any(read[name][0].glossy.any() for name in expected if name != "matte")
    # map_Kd is read, not left out here: obj_materials places it or says why it cannot
    assert read["matte"][2] == ["Ka"]
    assert read["tr_glass"][2] == ["bump"]
    assert not any(read[name][2] for name in ("mirror", "clear_glass", "lamp"))


def test_an_index_or_a_filter_on_a_material_that_is_not_glass_is_said_left_out():
    # Ni and Tf act on glass alone; on a diffuse, mirror or glossy material (McGuire's
    # boxes carry Ni 1.44) they are read over, and the plan says so
    grey = ["0.5", "0.5", "0.5"]
    mirror = {"Kd": ["0.1", "0.1", "0.1"], "Ks": ["0.8", "0.8", "0.8"], "illum": ["3"]}
    for keys, left_out in (({"Kd": grey, "Ni": ["1.44"]}, ["Ni (not glass)"]),
                           (dict(mirror, Tf=grey, Ni=["2"]), ["Tf (not glass)", "Ni (not glass)"]),
                           ({"Kd": grey, "Ni": ["1.44"], "illum": ["7"]}, [])):
        material, kind, said = mtl_material("scene.toml", "shapes[0]", "m", keys)
        assert said == left_out, keys
        assert ("glass" in kind) == (not left_out)


def test_dark_glass_says_its_numbers(tmp_path):
    # McGuire's CornellBox-Sphere.mtl, rightSphere as written: illum 7 with Tf 0.1 reads
    # as glass that passes a tenth of the light, and the reading says so and why
    mtl = tmp_path / "sphere.mtl"
    mtl.write_text("newmtl rightSphere\n    Ka 0.01 0.01 0.01\n    Kd 0.01 0.01 0.01\n"
                   "    Ks 0.30 0.30 0.30\n    Tf 0.10 0.10 0.10\n    Ns 1024\n"
                   "    Ni 2.5\n    illum 7\n")
    keys = read_mtl(mtl)["rightSphere"]
    material, kind, _ = mtl_material("scene.toml", "shapes[0]", "rightSphere", keys)
    assert np.allclose(material.transmission, 0.1) and material.ior == 2.5
    assert kind == "glass, index 2.5, transmission 0.1 (Tf)"


def test_glossy_kd_and_ks_over_one_are_scaled_to_one_and_said(tmp_path):
    # Kd + Ks = (1.3, 1.2, 1.1), (0.9 in blue once Kd is 0.4 there): each channel over 1
    # is scaled to sum to 1, the others are kept; the plan's line says where
    mtl = MTL.replace("Ks 0.5 0.5 0.5\nillum 2", "Ks 0.5 0.5 0.5\nNs 98\nillum 2")
    obj = write_obj(tmp_path / "things.obj", mtl=mtl.replace("Kd 0.8 0.7 0.6",
                                                             "Kd 0.8 0.7 0.4"))
    scene = scene_from_dict(toml_with(obj), path=tmp_path / "scene.toml")
    white = {m.name: m for m in scene.materials}["things/white"]
    np.testing.assert_allclose(white.diffuse, [0.8 / 1.3, 0.7 / 1.2, 0.4], rtol=1e-15)
    np.testing.assert_allclose(white.glossy, [0.5 / 1.3, 0.5 / 1.2, 0.5], rtol=1e-15)
    assert np.all(white.diffuse + white.glossy <= 1 + 1e-15)
    assert white.roughness == pytest.approx(np.sqrt(2 / 100))
    assert ("things/white: 2 triangles, diffuse + glossy (GGX alpha 0.1414 from Ns 98 in "
            "things.mtl; Kd + Ks = 1.3 1.2 0.9 exceeds 1 in red, green: both scaled down to "
            "sum to 1 there)") in "\n".join(scene.notes)
    # without Ns, or with another illum, Ks stays a highlight left out
    for change, said in (("Ns 98\n", "Ks (a highlight with illum 2 but no Ns)"),
                         ("illum 2", "Ks (a highlight with illum 1)")):
        obj = write_obj(tmp_path / "things.obj", mtl=mtl.replace(
            change, "" if change.startswith("Ns") else "illum 1"))
        scene = scene_from_dict(toml_with(obj), path=tmp_path / "scene.toml")
        white = {m.name: m for m in scene.materials}["things/white"]
        assert not white.glossy.any() and np.array_equal(white.diffuse, [0.8, 0.7, 0.6])
        assert f"things/white: 2 triangles, diffuse (left out: {said}" in "\n".join(
            scene.notes)


def test_crlf_line_ends_read_as_lf(tmp_path):
    for name in ("interleaved", "polygons", "groups", "smoothing"):
        lf = read_obj(OBJ_DATA / f"{name}.obj")
        crlf_file = tmp_path / f"{name}.obj"
        crlf_file.write_bytes((OBJ_DATA / f"{name}.obj").read_bytes().replace(b"\n", b"\r\n"))
        crlf = read_obj(crlf_file)
        assert np.array_equal(crlf.triangles, lf.triangles)
        assert np.array_equal(crlf.normals, lf.normals) and np.array_equal(crlf.line, lf.line)
        assert crlf.group_names == lf.group_names and crlf.material_names == lf.material_names


def test_missing_materials_are_grey_and_said(tmp_path):
    data = toml_with(OBJ_DATA / "missing-mtl.obj")
    data["shapes"][0]["file"] = str(OBJ_DATA / "missing-mtl.obj")
    data["lights"] = [{"position": [0, 0, 5], "intensity": 1}]
    scene = scene_from_dict(data, path=tmp_path / "scene.toml")
    assert [m.name for m in scene.materials] == ["things/shiny"]
    assert np.array_equal(scene.materials[0].diffuse, [0.8] * 3)
    notes = "\n".join(scene.notes)
    assert "MTL file gone.mtl not found" in notes
    assert "things/shiny: 1 triangle, not in any MTL file: grey diffuse Kd 0.8" in notes
    data["shapes"][0]["file"] = str(OBJ_DATA / "groups.obj")
    notes = "\n".join(scene_from_dict(data, path=tmp_path / "scene.toml").notes)
    assert "things/default: 1 triangle, faces before any usemtl" in notes
    assert "things/no_such_material: 1 triangle, not in any MTL file" in notes
    assert "things/red: 2 triangles, diffuse" in notes


@pytest.mark.parametrize("text, reason", [
    ("v 0 0 0\nv 1 0 0\nf 1 2 3\n", "line 3: vertex index 3 refers to no vertex (2 written"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -4 -3 -2\n", "line 4: vertex index -4 refers to no"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line 4: vertex index 0 refers to no"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "line 4: a face needs 3 or more corners"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1//1 2//1 3//1\n", "line 4: normal index 1 refers to no"),
    ("v 0 0 zero\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1: vertex has a value that is not"),
    ("v 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1: vertex needs 3 numbers"),
    ("v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", "line 1: vertex is NaN or Inf"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\ns smooth\nf 1 2 3\n", "line 4: s takes a smoothing"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1/x 2 3\n", "line 4: texture coordinate index 'x'"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nf 1/1 2/2 3/1\n",
     "line 5: texture coordinate index 2 refers to no texture coordinate (1 written"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt\nf 1/1 2/1 3/1\n",
     "line 4: texture coordinate needs 1 number, not []"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 u\nf 1/1 2/1 3/1\n",
     "line 4: texture coordinate has a value that is not a number"),
    ("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 inf\nf 1/1 2/1 3/1\n",
     "line 4: texture coordinate is NaN or Inf"),
    ("v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n", "every triangle has zero area"),
    ("v 0 0 0\n", "holds no face"),
])
def test_bad_obj_lines_are_refused_naming_the_line(tmp_path, text, reason):
    obj = tmp_path / "bad.obj"
    obj.write_text(text)
    with pytest.raises(SceneError) as error:
        read_obj(obj)
    assert str(error.value).startswith(f"{obj}: ") and reason in str(error.value)


def test_the_cornell_archive_holds_cornell_toml_triangle_for_triangle():
    # cornell-archive.obj: cornell.toml's box as quads of interleaved v blocks and
    # "f -4 -3 -2 -1" (write_cornell_archive.py); the same triangles, bit for bit, with
    # the same materials, one shape per material instead of one per wall
    toml = load_scene("cornell")
    archive = load_scene(OBJ_DATA / "cornell-archive.toml")
    def sorted_rows(scene):
        flat = scene.triangles.reshape(len(scene.triangles), 9)
        return np.lexsort(flat.T[::-1])
    a, b = sorted_rows(toml), sorted_rows(archive)
    assert np.array_equal(toml.triangles[a], archive.triangles[b])
    for table in ("diffuse", "emission", "specular", "transmission"):
        assert np.array_equal(getattr(toml, table)[toml.triangle_material[a]],
                              getattr(archive, table)[archive.triangle_material[b]])
    assert np.allclose(toml.vertex_normals[a], archive.vertex_normals[b], rtol=0, atol=1e-15)
    assert [light.area for light in archive.area_lights] == [toml.area_lights[0].area]


def test_the_cornell_archive_renders_cornell_toml_image():
    # Same seed, same image, bit for bit: the direct look-up and final gathering
    toml = load_scene("cornell")
    archive = load_scene(OBJ_DATA / "cornell-archive.toml")
    for gather_rays in (0, 8):
        settings = RenderSettings(photons=20_000, spp=4, width=48, height=48,
                                  gather_rays=gather_rays, seed=3, workers=1)
        assert np.array_equal(render(toml, settings).image, render(archive, settings).image)


def test_an_all_specular_bare_obj_gets_a_ground_and_shows_it(tmp_path):
    # Only chrome and glass: without something diffuse the light ends nowhere and the
    # image is black; a grey ground under it gives the mirrors and glass something to show
    (tmp_path / "shiny.mtl").write_text("newmtl mirror\nKd 0 0 0\nKs 0.9 0.9 0.9\nillum 3\n"
                                        "newmtl glass\nKd 0 0 0\nNi 1.5\nillum 7\n")
    obj = tmp_path / "shiny.obj"      # a mirror facing the camera, a glass pane beside it
    obj.write_text("mtllib shiny.mtl\nv -1 0 0\nv 0 0 0\nv 0 1 0\nv -1 1 0\n"
                   "usemtl mirror\nf -4 -3 -2 -1\nv 0.2 0 0\nv 1.2 0 0\nv 1.2 1 0\n"
                   "v 0.2 1 0\nusemtl glass\nf -4 -3 -2 -1\n")
    scene = load_scene(obj)
    ground = next(shape for shape in scene.shapes if shape.name == "ground")
    assert np.array_equal(scene.materials[ground.material].diffuse, [0.5] * 3)
    assert np.all(scene.triangles[ground.start:ground.stop, :, 1] < 0)   # just under it
    notes = "\n".join(scene.notes)
    assert "shiny.obj has no diffuse surface (only mirrors and glass): a grey ground" in notes
    assert "shiny.obj emits nothing (no Ke): a point light at the camera" in notes
    result = render(scene, RenderSettings(photons=20_000, caustic_photons=20_000, spp=2,
                                          width=32, height=32, workers=1, seed=2))
    assert any(line.startswith("read: ") and "a grey ground" in line for line in result.plan)
    # the ground is lit, and seen in the chrome (the specular term)
    assert result.components["direct"].mean() > 0.05
    assert result.components["specular"].max() > 0.05
    assert result.photon_stats.stored > 0 and result.caustic_stats.stored > 0


def test_the_plan_says_what_was_read(tmp_path, capsys):
    obj = write_obj(tmp_path / "things.obj")
    mtl = tmp_path / "things.mtl"
    mtl.write_text(mtl.read_text().replace("illum 2", "illum 2\nNs 40\nmap_Kd wood.png"))
    assert main(["render", str(obj), "--photons", "2000", "--caustic-photons", "2000",
                 "--spp", "1", "--size", "8x8", "--no-progress",
                 "--out", str(tmp_path / "things.png")]) == 0
    printed = capsys.readouterr().out
    for expected in ("read: shapes[0] (things): things.obj: 10 triangles from 5 faces in 1 "
                     "group(s) (default); corner normals: 30 vn",
                     "read: shapes[0] (things): things/white: 2 triangles, diffuse + "
                     "glossy (GGX alpha 0.2182 from Ns 40 in things.mtl; Kd + Ks = 1.3 1.2 "
                     "1.1 exceeds 1 in red, green, blue: both scaled down to sum to 1 there) "
                     "(left out: map_Kd wood.png (no face of it has texture coordinates, vt))",
                     "things/chrome: 2 triangles, diffuse + mirror",
                     "things/glass: 2 triangles, glass, index 1.33, transmission 1 (no Tf, "
                     "d or Tr: clear) (left out: Ks (glass reflects as "
                     "Fresnel says))",
                     "things/smoky: 2 triangles, diffuse + glass, index 1.5, transmission "
                     "0.75 (1 - d)",
                     "things/lamp: 2 triangles, emitter"):
        assert expected in printed, expected


# Public OBJ scenes as users bring them, against Mitsuba 3 rendering the same triangles
# and materials (tests/data/obj/README.md: sources, licences, the references)

def test_mcguires_cornell_box_against_mitsuba():
    # CornellBox-Original.obj as written: its two boxes are Kd 0, Ks 0.725 0.71 0.68,
    # Ns 200, illum 2: glossy, GGX alpha 0.0995 (photonmap/glossy.py), and Mitsuba's
    # reference renders them with the same lobe (a GGX roughconductor). 32x32, 50k photons,
    # 8 spp, final gathering of 16 rays at 2 of them. Measured over seeds 1-8: relative MSE
    # 0.0046-0.0056 away from the 12 pixels that see the light, channel means 0.985-1.004
    # of Mitsuba's. The diffuse Cornell box (scenes/cornell.toml) at the same settings and
    # seeds: 0.0081-0.0095 (tests/test_glossy.py). Bounds: 0.0070 and 3%.
    scene = load_scene(OBJ_DATA / "CornellBox-Original.toml")
    assert len(scene.triangles) == 36
    assert [light.name for light in scene.area_lights] == ["CornellBox-Original/light"]
    boxes = [m for m in scene.materials if m.name.endswith("Box")]
    assert [m.name for m in boxes] == ["CornellBox-Original/shortBox",
                                       "CornellBox-Original/tallBox"]
    for box in boxes:
        assert np.array_equal(box.glossy, [0.725, 0.71, 0.68]) and not box.diffuse.any()
        assert box.roughness == pytest.approx(np.sqrt(2 / 202), rel=1e-15)
    reference, light = reference_blocks(OBJ_DATA / "CornellBox-Original-mitsuba.npy")
    result = render(scene, check_settings(scene, seed=7))
    image = result.image.astype(np.float64)
    assert relative_mse(image[~light], reference[~light]) < 0.0070
    ratio = image[~light].mean(axis=0) / reference[~light].mean(axis=0)
    assert np.all(np.abs(ratio - 1) < 0.03), ratio


def test_tinyobjloaders_cornell_box_against_mitsuba():
    # cornell_box.obj as written: every white surface emits (Ke 1) and reflects all (Kd 1),
    # and the floor quad runs under the two closed boxes, so photons emitted into them stay
    # there until the bounce cap; the radiance estimate near the boxes' feet and around
    # the light (0.8 mm under the ceiling) finds some of them: photon mapping's leak,
    # which Mitsuba's path tracer does not have. 32x32, 20k photons, 8 spp, 16 gather rays:
    # over seeds 1-3 relative MSE 0.14-0.32 and channel means 0.959-1.015 of Mitsuba's.
    # Bounds 0.45 and 6%. (At the scene's defaults, 128x128: 0.095, 0.026 without the
    # worst 1% of the pixels; channel means 0.971, 0.971, 0.996.)
    scene = load_scene(OBJ_DATA / "cornell_box.toml")
    materials = {m.name: m for m in scene.materials}
    assert set(materials) == {"cornell_box/white", "cornell_box/light", "cornell_box/green",
                              "cornell_box/red"}                  # blue is never used
    assert np.array_equal(materials["cornell_box/white"].emission, [1, 1, 1])
    light = materials["cornell_box/light"]                         # d 0.8, Ni 1.25, no Ke
    assert np.allclose(light.transmission, 0.2) and np.allclose(light.diffuse, 0.8)
    assert light.ior == 1.25 and not light.is_emissive
    reference, _ = reference_blocks(OBJ_DATA / "cornell_box-mitsuba.npy")
    result = render(scene, RenderSettings.for_scene(scene, photons=20_000, spp=8,
                                                    gather_spp=2, gather_rays=16, width=32,
                                                    height=32, seed=4, workers=1))
    image = result.image.astype(np.float64)
    assert relative_mse(image, reference) < 0.45
    ratio = image.mean(axis=(0, 1)) / reference.mean(axis=(0, 1))
    assert np.all(np.abs(ratio - 1) < 0.06), ratio
    assert result.photon_stats.cut > 0          # the photons shut in the boxes, reported
