"""The conversion of photonmap scenes to Mitsuba 3 (photonmap/measure/mitsuba.py).

These tests check the plain data the Mitsuba objects are built from, so they run
without Mitsuba: the meshes hold exactly the scene's triangles and normals, and the BSDF of
every kind of material reflects what the material reflects. (That Mitsuba renders the
converted Cornell box as it renders its own ``mi.cornell_box()`` is checked by
``python benchmarks/compare_mitsuba.py --check-conversion``, where Mitsuba is installed.)
"""

from pathlib import Path

import numpy as np
import pytest

from photonmap import load_scene
from photonmap.measure import mitsuba
from photonmap.scene import Material

DATA = Path(__file__).parent / "data"


def material(diffuse=0.0, specular=0.0, transmission=0.0, emission=0.0, ior=1.5,
             glossy=0.0, roughness=1.0):
    def colour(value):
        return np.broadcast_to(np.asarray(value, dtype=np.float64), (3,)).copy()
    return Material("test", colour(diffuse), colour(specular), colour(transmission),
                    float(ior), colour(emission), colour(glossy), float(roughness))


def reflectance_by_kind(bsdf, weight=1.0):
    """{"diffuse": (3,), "mirror": (3,), "dielectric": (3,)}: what the BSDF tree reflects,
    each leaf's reflectance times the product of the blend weights above it."""
    kind = bsdf["type"]
    if kind == "blendbsdf":
        first = reflectance_by_kind(bsdf["bsdf_0"], weight * (1.0 - bsdf["weight"]))
        second = reflectance_by_kind(bsdf["bsdf_1"], weight * bsdf["weight"])
        both = {key: first.get(key, 0.0) + second.get(key, 0.0)
                for key in set(first) | set(second)}
        both.update({"alpha": part["alpha"] for part in (first, second) if "alpha" in part})
        return both
    if kind == "twosided":
        leaf = bsdf["bsdf"]
        if leaf["type"] == "roughconductor":       # GGX, Fresnel reflectance 1
            assert (leaf["distribution"], leaf["material"]) == ("ggx", "none")
            return {"glossy": weight * np.array(leaf["specular_reflectance"]["value"]),
                    "alpha": leaf["alpha"]}
        assert leaf["type"] == "diffuse"
        return {"diffuse": weight * np.array(leaf["reflectance"]["value"])}
    if kind == "conductor":
        assert bsdf["material"] == "none"          # Fresnel reflectance 1: a perfect mirror
        return {"mirror": weight * np.array(bsdf["specular_reflectance"]["value"])}
    if kind == "dielectric":
        reflected = np.array(bsdf["specular_reflectance"]["value"])
        transmitted = np.array(bsdf["specular_transmittance"]["value"])
        np.testing.assert_array_equal(reflected, transmitted)   # rho_t weighs both
        return {"dielectric": weight * reflected}
    raise AssertionError(f"unexpected BSDF {kind}")


@pytest.mark.parametrize("name", ["cornell", "cornell-spheres"])
def test_meshes_hold_the_scenes_triangles_and_normals(name):
    # Every triangle once, in its material's mesh, its vertices and normals as float32
    scene = load_scene(name)
    groups = mitsuba.mesh_arrays(scene)
    assert sum(len(faces) for *_, faces in groups) == len(scene.triangles)
    for chosen, positions, normals, texcoords, faces in groups:
        rows = [i for i, m in enumerate(scene.materials) if m is chosen]
        mine = np.isin(scene.triangle_material, rows)
        np.testing.assert_array_equal(positions[faces],
                                      scene.triangles[mine].astype(np.float32))
        np.testing.assert_array_equal(normals[faces],
                                      scene.vertex_normals[mine].astype(np.float32))
        assert faces.dtype == np.uint32 and positions.dtype == np.float32
        assert texcoords is None                   # no material of these is textured


@pytest.mark.parametrize("parts", [
    dict(diffuse=[0.8, 0.5, 0.2]),
    dict(specular=1.0),
    dict(transmission=[1.0, 0.9, 0.8], ior=1.33),
    dict(diffuse=0.3, specular=0.6),
    dict(diffuse=[0.6, 0.3, 0.15], specular=[0.2, 0.1, 0.05]),
    dict(diffuse=[0.2, 0.1, 0.3], specular=[0.1, 0.05, 0.15], transmission=[0.4, 0.2, 0.6]),
    dict(glossy=[0.725, 0.71, 0.68], roughness=0.0995),
    dict(diffuse=[0.5, 0.4, 0.3], glossy=[0.4, 0.32, 0.24], roughness=0.15),
])
def test_bsdf_reflects_what_the_material_reflects(parts):
    # The blend weights times the parts' reflectances give back rho_d, rho_s, rho_t to
    # float64 rounding; no part is left out and none is added
    chosen = material(**parts)
    found = reflectance_by_kind(mitsuba.bsdf_dict(chosen))
    for kind, expected in (("diffuse", chosen.diffuse), ("mirror", chosen.specular),
                           ("dielectric", chosen.transmission), ("glossy", chosen.glossy)):
        np.testing.assert_allclose(found.get(kind, np.zeros(3)), expected, rtol=1e-12,
                                   atol=1e-15)
    assert found.get("alpha", chosen.roughness) == chosen.roughness
    dielectric = [b for b in walk(mitsuba.bsdf_dict(chosen)) if b["type"] == "dielectric"]
    for bsdf in dielectric:
        assert (bsdf["int_ior"], bsdf["ext_ior"]) == (chosen.ior, 1.0)


def walk(bsdf):
    yield bsdf
    for key in ("bsdf_0", "bsdf_1", "bsdf"):
        if key in bsdf:
            yield from walk(bsdf[key])


def test_black_material_and_emitters():
    # A material that reflects nothing is a black diffuse surface; only emissive
    # materials get an area emitter, of their radiance
    black = reflectance_by_kind(mitsuba.bsdf_dict(material()))
    np.testing.assert_array_equal(black["diffuse"], np.zeros(3))
    assert mitsuba.emitter_dict(material(diffuse=0.5)) is None
    light = mitsuba.emitter_dict(material(diffuse=0.5, emission=[18.387, 13.9873, 6.75357]))
    assert light == {"type": "area", "radiance": {"type": "rgb",
                                                  "value": [18.387, 13.9873, 6.75357]}}


@pytest.mark.parametrize("parts", [
    dict(diffuse=[0.5, 0.4, 0.3], specular=[0.3, 0.3, 0.5]),
    dict(diffuse=[1.0, 0.0, 0.0], transmission=[0.0, 1.0, 0.0]),
    dict(diffuse=[0.5, 0.4, 0.3], glossy=[0.2, 0.2, 0.2], roughness=0.3),
])
def test_parts_of_different_colours_are_refused(parts):
    # Mitsuba's blendbsdf gets such a mixture wrong (the module's docstring): refused, with
    # the material named
    with pytest.raises(ValueError, match="'test'.*differ in colour"):
        mitsuba.bsdf_dict(material(**parts))


def test_a_textured_mesh_carries_mitsubas_texture_coordinates():
    # textured-box.obj's material is its texture (Kd 1): a bitmap of the PNG, and the
    # corners' (u, 1 - v), since Mitsuba's v runs down the image
    scene = load_scene(DATA / "obj" / "textured-box.toml")
    (textured,) = [group for group in mitsuba.mesh_arrays(scene) if group[3] is not None]
    chosen, positions, _, texcoords, faces = textured
    rows = np.flatnonzero(scene.textured)
    np.testing.assert_array_equal(positions[faces], scene.triangles[rows].astype(np.float32))
    np.testing.assert_allclose(texcoords[faces][..., 0], scene.texture_uv[rows][..., 0])
    np.testing.assert_allclose(texcoords[faces][..., 1], 1.0 - scene.texture_uv[rows][..., 1])
    bsdf = mitsuba.bsdf_dict(chosen)
    assert bsdf == {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {
        "type": "bitmap", "filename": str(chosen.texture.file)}}}


def test_a_texture_mitsuba_cannot_scale_is_refused():
    scene = load_scene(DATA / "plane-texture.toml")          # diffuse 0.9 times the image
    with pytest.raises(ValueError, match="'checker'.*only on a diffuse material of Kd 1"):
        mitsuba.bsdf_dict(scene.materials[0])
