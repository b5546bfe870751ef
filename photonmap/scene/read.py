"""Finding and reading scene files: a TOML scene by name or path, or a bare OBJ."""

import importlib.resources
import os
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np

from ..support.camera import Camera
from .checks import (RENDER_KEYS, TOP_KEYS, check_keys, check_render_settings, read_camera,
                     read_materials, read_point_light)
from .model import PointLight, Scene, SceneError, Shape
from .shapes import make_area_light, obj_shape_parts, read_shape

# The scenes that ship with the package (the repository's scenes/, installed as the
# package photonmap.scenes): a folder on disk in an editable install, a wheel or pip
# install . alike, so a scene's meshes are found beside it
SCENE_DIR = Path(str(importlib.resources.files("photonmap.scenes")))


def scene_path(name_or_path):
    """The file for a scene name (``cornell``) or a path; :class:`SceneError` if none."""
    candidate = Path(name_or_path)
    if candidate.suffix and candidate.exists():
        return candidate
    directories = [Path(d) for d in os.environ.get("PHOTONMAP_SCENES", "").split(os.pathsep)
                   if d] + [SCENE_DIR]
    for directory in directories:
        path = directory / f"{name_or_path}.toml"
        if path.exists():
            return path
    known = ", ".join(name for name, _ in list_scenes()) or f"none in {SCENE_DIR}"
    raise SceneError(name_or_path, "scene", f"no such scene file or name (known: {known})")


def list_scenes():
    """(name, description) of every scene in ``scenes/``, sorted by name."""
    result = []
    for path in sorted(SCENE_DIR.glob("*.toml")):
        description = ""
        with open(path, encoding="utf-8") as file:
            for line in file:
                if line.startswith("#"):
                    description = line.lstrip("# ").strip()
                    break
        result.append((path.stem, description))
    return result


def load_scene(name_or_path):
    """Read a scene by name (``"cornell"``) or by the path of a ``.toml`` file.

    Raises
    ------
    SceneError
        naming the file, the entry and the reason, for anything that cannot be rendered.
    """
    path = scene_path(name_or_path)
    if path.suffix.lower() == ".obj":
        return obj_scene(path)
    try:
        with open(path, "rb") as file:
            data = tomllib.load(file)
    except tomllib.TOMLDecodeError as error:
        raise SceneError(path, "toml", f"not valid TOML ({error})") from None
    return scene_from_dict(data, path=path)


def scene_from_dict(data, path="<dict>"):
    """Build a :class:`Scene` from the parsed contents of a scene file."""
    path = Path(path)
    check_keys(path, "scene", data, TOP_KEYS)
    if "camera" not in data:
        raise SceneError(path, "camera", "missing: a scene needs a [camera] table")
    camera = read_camera(path, data["camera"])
    shape_list = data.get("shapes", [])
    brings_materials = isinstance(shape_list, list) and any(map(is_obj_with_mtl, shape_list))
    materials, material_index = read_materials(path, data.get("materials", {}),
                                               allow_empty=brings_materials)

    triangles = []
    normals = []
    uv = []
    has_uv = []
    material_of = []
    shapes = []
    area_lights = []
    notes = [glossy_note(material) for material in materials if np.any(material.glossy > 0)]
    start = 0
    if not isinstance(shape_list, list):
        raise SceneError(path, "shapes", "must be an array of tables ([[shapes]])")
    for number, entry in enumerate(shape_list):
        entry_name = f"shapes[{number}]"
        if isinstance(entry, dict) and "name" in entry:
            entry_name += f" ({entry['name']})"
        shape_name = str(entry.get("name", f"shape{number}")) if isinstance(entry, dict) else ""
        parts, shape_notes = shape_parts(path, entry_name, entry, shape_name, materials,
                                         material_index)
        notes += [f"{entry_name}: {note}" for note in shape_notes]
        for part_name, part_triangles, part_normals, part_uv, part_has_uv, material in parts:
            count = len(part_triangles)
            shapes.append(Shape(part_name, entry["type"], material, start, start + count))
            triangles.append(part_triangles)
            normals.append(part_normals)
            uv.append(part_uv)
            has_uv.append(part_has_uv)
            material_of.append(np.full(count, material, dtype=np.int64))
            start += count
            if materials[material].is_emissive:
                area_lights.append(make_area_light(path, entry_name, part_name,
                                                   part_triangles,
                                                   materials[material].emission))

    point_lights = [read_point_light(path, f"lights[{number}]", entry)
                    for number, entry in enumerate(data.get("lights", []))]
    if not shapes:
        raise SceneError(path, "shapes", "the scene has no shape")
    if not area_lights and not point_lights:
        raise SceneError(path, "lights", "the scene has no light (no emissive shape and "
                                         "no point light)")
    render = data.get("render", {})
    check_keys(path, "render", render, RENDER_KEYS)
    check_render_settings(path, render)
    texture_uv, textured, texture_notes = texture_arrays(
        path, materials, len(data.get("materials", {})), shapes, uv, has_uv)
    return Scene(
        name=path.stem, path=path, camera=camera, materials=tuple(materials),
        shapes=tuple(shapes), triangles=np.concatenate(triangles),
        vertex_normals=np.concatenate(normals), triangle_material=np.concatenate(material_of),
        area_lights=tuple(area_lights), point_lights=tuple(point_lights), render=dict(render),
        notes=tuple(notes + texture_notes), texture_uv=texture_uv, textured=textured)


def shape_parts(path, entry_name, entry, shape_name, materials, material_index):
    """The parts of one [[shapes]] entry: [(name, triangles, normals, texture coordinates,
    has_uv, material index)] and the notes its reading made. An OBJ that brings its own
    materials gives one part per MTL material, and its materials join the scene's
    (``materials`` and ``material_index`` grow)."""
    if not is_obj_with_mtl(entry):
        *geometry, notes = read_shape(path, entry_name, entry, material_index)
        return [(shape_name, *geometry)], notes
    obj_parts, notes = obj_shape_parts(path, entry_name, entry, shape_name)
    parts = []
    for part_name, material, *geometry in obj_parts:
        material_index[part_name] = len(materials)
        materials.append(replace(material, name=part_name))
        parts.append((part_name, *geometry, material_index[part_name]))
    return parts, notes


def glossy_note(material):
    """What a scene file's glossy material was read as (a line of the plan)."""
    reflectance = " ".join(f"{value:g}" for value in material.glossy)
    return (f"materials.{material.name}: glossy lobe, GGX alpha {material.roughness:g} "
            f"(roughness), reflectance {reflectance} (glossy)")


def texture_arrays(path, materials, scene_materials, shapes, uv, has_uv):
    """The scene's texture coordinates (m, 3, 2) and which triangles take their material's
    texture (m,) bool, both None if none does; and a note on each shape whose material is
    one of the scene file's first ``scene_materials`` (an MTL's say their own) and has a
    texture: where it was read from and on how many triangles (those without texture
    coordinates take the diffuse reflectance alone)."""
    has_uv = np.concatenate(has_uv)
    textured = has_uv.copy()
    notes = []
    for shape in shapes:
        if materials[shape.material].texture is None:
            textured[shape.start:shape.stop] = False
        elif shape.material < scene_materials:
            placed = int(np.sum(has_uv[shape.start:shape.stop]))
            texture = materials[shape.material].texture
            written = (texture.file.relative_to(path.parent)
                       if texture.file.is_relative_to(path.parent) else texture.file)
            notes.append(f"{shape.name}: material {materials[shape.material].name}, texture "
                         f"{written} ({texture.describe()}) on {placed:,} of its "
                         f"{shape.stop - shape.start:,} triangles" + (
                             " (the others have no texture coordinates: diffuse alone)"
                             if placed < shape.stop - shape.start else ""))
    if not np.any(textured):
        return None, None, notes
    return np.concatenate(uv), textured, notes


def is_obj_with_mtl(entry):
    """A mesh shape whose .obj file brings its own materials (it names none)."""
    return (isinstance(entry, dict) and entry.get("type") == "mesh" and "material" not in entry
            and str(entry.get("file", "")).lower().endswith(".obj"))


def obj_scene(path):
    """A bare ``.obj`` as a scene: its MTL materials, a framing camera, a light if needed.

    The camera looks at the centre of the bounding sphere (radius r) from the front
    (+z, 15 degrees up) at the distance where r fills the 40 degree field of view. If
    no material emits, a point light at the camera gives irradiance pi at the centre
    (I = pi d^2), so a white surface facing it has radiance about rho_d. If no material
    is diffuse (only mirrors and glass), a grey ground (rho_d 0.5, 20 r wide) is put just
    under it: without one, the light would have nowhere to end and the mirrors and glass
    nothing to show, and the image would be black. ``Scene.notes`` says what was added.
    """
    path = Path(path)
    placeholder = {"position": [0.0, 0.0, 1.0], "look_at": [0.0, 0.0, 0.0], "fov": 40.0,
                   "width": 256, "height": 256}
    data = {"camera": placeholder,
            "shapes": [{"name": path.stem, "type": "mesh", "file": str(path.resolve())}],
            "lights": [{"name": "headlight", "position": [0.0, 0.0, 1.0],
                        "intensity": 1.0}]}
    scene = scene_from_dict(data, path=path)
    vertices = scene.triangles.reshape(-1, 3)
    low = vertices.min(axis=0)
    high = vertices.max(axis=0)
    center = 0.5 * (low + high)
    radius = max(float(np.max(np.linalg.norm(vertices - center, axis=1))), 1e-9)
    notes = list(scene.notes)
    if not scene.has_diffuse:
        data["materials"] = {"ground": {"diffuse": 0.5}}
        data["shapes"].append({"name": "ground", "type": "rectangle", "material": "ground",
                               "translate": [float(center[0]), float(low[1]) - 1e-3 * radius,
                                             float(center[2])],
                               "rotate": {"axis": "x", "degrees": -90}, "scale": 10 * radius})
        scene = scene_from_dict(data, path=path)
        notes.append(f"{path.name} has no diffuse surface (only mirrors and glass): a grey "
                     f"ground (rho_d 0.5, {20 * radius:.3g} wide) put under it, for its "
                     "mirrors and glass to show")
    fov = 40.0
    distance = 1.1 * radius / np.sin(np.radians(fov) / 2.0)
    view = np.array([0.0, np.sin(np.radians(15.0)), np.cos(np.radians(15.0))])
    position = center + distance * view
    camera = Camera(position, center, np.array([0.0, 1.0, 0.0]), fov, 256, 256)
    lights = ()
    if not scene.area_lights:
        intensity = np.full(3, np.pi * distance**2)
        lights = (PointLight("headlight (no emitter in the file)", position, intensity),)
        notes.append(f"{path.name} emits nothing (no Ke): a point light at the camera, "
                     f"intensity {intensity[0]:.3g} W/sr")
    return replace(scene, camera=camera, point_lights=lights, notes=tuple(notes))
