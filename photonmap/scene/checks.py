"""Checking a scene file's entries: every value read is of its kind and in its range.

Each reader names the file and the entry it reads, so that a bad value is refused with a
:class:`SceneError` ``file: entry: reason`` before any photon is traced.
"""

import math
from pathlib import Path

import numpy as np

from ..support.camera import Camera
from .model import Material, PointLight, SceneError
from .texture import TextureError, read_texture


MIN_ROUGHNESS = 1e-3    # a glossy lobe's alpha (photonmap/glossy.py): below, a mirror
MAX_ROUGHNESS = 1.0


MATERIAL_KEYS = {"diffuse", "specular", "transmission", "ior", "emission", "glossy",
                 "roughness", "texture"}


SHAPE_KEYS = {"name", "type", "material", "translate", "rotate", "scale", "matrix",
              "center", "radius", "file", "subdivisions"}


LIGHT_KEYS = {"name", "type", "position", "intensity"}


CAMERA_KEYS = {"position", "look_at", "up", "fov", "width", "height"}


RENDER_KEYS = {"photons", "k", "spp", "gather_spp", "max_radius", "max_bounces", "caustic_photons",
               "caustic_radius",
               "caustic_k", "gather_rays", "max_depth", "seed", "filter"}


TOP_KEYS = {"camera", "materials", "shapes", "lights", "render", "description"}


# The [render] settings that have a range: (least value, whole number?); a scene file
# with k = 0 or photons = "many" is refused at load, not deep inside a pass
RENDER_RANGES = {"photons": (0, True), "caustic_photons": (0, True), "k": (1, True),
                 "caustic_k": (1, True), "spp": (1, True), "gather_spp": (1, True),
                 "max_bounces": (1, True), "max_depth": (1, True), "gather_rays": (0, True),
                 "seed": (0, True), "max_radius": (0, False), "caustic_radius": (0, False)}


RENDER_FILTERS = ("box", "cone", "gaussian")      # gather.FILTERS


def check_render_settings(path, render):
    """Each [render] setting of a known kind is a number in its range (or a filter name)."""
    for key, value in render.items():
        entry = f"render.{key}"
        if key == "filter":
            if value not in RENDER_FILTERS:
                raise SceneError(path, entry, f"must be one of {', '.join(RENDER_FILTERS)}, "
                                              f"not {value!r}")
        elif key in RENDER_RANGES:
            least, integer = RENDER_RANGES[key]
            read_number(path, entry, value, integer=integer)
            if not integer and value <= least:
                raise SceneError(path, entry, f"must be positive, not {value!r}")
            if integer and value < least:
                raise SceneError(path, entry, f"must be at least {least}, not {value!r}")


def check_keys(path, entry, table, allowed):
    if not isinstance(table, dict):
        raise SceneError(path, entry, "must be a table")
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise SceneError(path, f"{entry}.{unknown[0]}",
                         f"unknown key (allowed: {', '.join(sorted(allowed))})")


def read_vector(path, entry, value, length=3, broadcast=False):
    """A list of ``length`` finite numbers (or one number, if ``broadcast``) as float64."""
    if broadcast and isinstance(value, (int, float)) and not isinstance(value, bool):
        value = [value] * length
    if (not isinstance(value, list) or len(value) != length
            or not all(isinstance(x, (int, float)) and not isinstance(x, bool)
                       for x in value)):
        raise SceneError(path, entry, f"must be a list of {length} numbers, not {value!r}")
    vector = np.array(value, dtype=np.float64)
    if not np.all(np.isfinite(vector)):
        raise SceneError(path, entry, f"must be finite, not {value!r}")
    return vector


def read_number(path, entry, value, low=-math.inf, high=math.inf, integer=False):
    kind = int if integer else (int, float)
    if not isinstance(value, kind) or isinstance(value, bool) or not math.isfinite(value):
        raise SceneError(path, entry, f"must be a {'whole ' if integer else ''}number, "
                                      f"not {value!r}")
    if not low <= value <= high:
        raise SceneError(path, entry, f"must be between {low} and {high}, not {value!r}")
    return value


def read_camera(path, table):
    check_keys(path, "camera", table, CAMERA_KEYS)
    for key in ("position", "look_at", "fov", "width", "height"):
        if key not in table:
            raise SceneError(path, f"camera.{key}", "missing")
    position = read_vector(path, "camera.position", table["position"])
    look_at = read_vector(path, "camera.look_at", table["look_at"])
    up = read_vector(path, "camera.up", table.get("up", [0, 1, 0]))
    if np.linalg.norm(look_at - position) == 0:
        raise SceneError(path, "camera.look_at", "is the camera's own position")
    if np.linalg.norm(np.cross(look_at - position, up)) == 0:
        raise SceneError(path, "camera.up", "is parallel to the viewing direction")
    fov = read_number(path, "camera.fov", table["fov"], 1e-6, 179.0)
    width = read_number(path, "camera.width", table["width"], 1, 16384, integer=True)
    height = read_number(path, "camera.height", table["height"], 1, 16384, integer=True)
    return Camera(position, look_at, up, float(fov), width, height)


def read_materials(path, table, allow_empty=False):
    if not isinstance(table, dict) or not (table or allow_empty):
        raise SceneError(path, "materials", "the scene needs at least one material")
    materials = []
    index = {}
    for name, entry in table.items():
        materials.append(read_material(path, f"materials.{name}", name, entry))
        index[name] = len(materials) - 1
    return materials, index


def read_material(path, entry, name, table):
    """One material; reflectances in [0, 1] and p_d + p_s + p_t + p_g <= 1 per channel.

    ``glossy`` (rho_g, a GGX lobe: :mod:`photonmap.glossy`) needs ``roughness``, GGX's
    alpha in [0.001, 1], and goes with a diffuse part only (not with specular or
    transmission: a surface has its diffuse part and at most one other lobe). A
    ``texture`` (an image file, relative to the scene file) makes the diffuse reflectance
    ``diffuse * T(u, v)`` (:mod:`photonmap.scene.texture`), ``diffuse`` 1 if not given.
    """
    check_keys(path, entry, table, MATERIAL_KEYS)
    texture = read_material_texture(path, f"{entry}.texture", table.get("texture"))
    colours = {}
    for key in ("diffuse", "specular", "transmission", "glossy"):
        default = 1.0 if key == "diffuse" and texture is not None else 0.0
        colour = read_vector(path, f"{entry}.{key}", table.get(key, default), broadcast=True)
        if np.any(colour < 0) or np.any(colour > 1):
            raise SceneError(path, f"{entry}.{key}",
                             f"reflectance must lie in [0, 1], not {table[key]!r}")
        colours[key] = colour
    total = colours["diffuse"] + colours["specular"] + colours["transmission"]
    roughness = read_glossy(path, entry, table, colours)
    total = total + colours["glossy"]
    if np.any(total > 1 + 1e-9):
        parts = " + glossy" if np.any(colours["glossy"] > 0) else ""
        raise SceneError(path, entry, f"diffuse + specular + transmission{parts} exceeds 1 "
                                      f"({np.round(total, 6).tolist()}): it would create energy")
    ior = read_number(path, f"{entry}.ior", table.get("ior", 1.5), 1e-3, 100.0)
    emission = read_vector(path, f"{entry}.emission", table.get("emission", 0.0),
                           broadcast=True)
    if np.any(emission < 0):
        raise SceneError(path, f"{entry}.emission", "radiance must not be negative")
    return Material(name, colours["diffuse"], colours["specular"], colours["transmission"],
                    float(ior), emission, colours["glossy"], roughness, texture)


def read_glossy(path, entry, table, colours):
    """The glossy lobe's roughness (GGX's alpha), checked with its reflectance: the
    ``roughness`` given, or 1.0 (unused) where a material has no glossy lobe."""
    roughness = float(read_number(path, f"{entry}.roughness", table.get("roughness", 1.0),
                                  MIN_ROUGHNESS, MAX_ROUGHNESS))
    if not np.any(colours["glossy"] > 0):
        return roughness
    if np.any(colours["specular"] > 0) or np.any(colours["transmission"] > 0):
        raise SceneError(path, f"{entry}.glossy", "a glossy lobe goes with a diffuse part "
                                                  "only, not with specular or transmission")
    if "roughness" not in table:
        raise SceneError(path, f"{entry}.roughness", "missing: a glossy material needs its "
                                                     "roughness (GGX's alpha)")
    return roughness


def read_material_texture(path, entry, value):
    """The Texture a material's ``texture`` names (None if it names none)."""
    if value is None:
        return None
    if not isinstance(value, str) or not value:
        raise SceneError(path, entry, f"must be the name of an image file, not {value!r}")
    try:
        return read_texture(Path(path).parent / value)
    except TextureError as error:
        raise SceneError(path, entry, str(error)) from None


def read_point_light(path, entry, table):
    check_keys(path, entry, table, LIGHT_KEYS)
    if table.get("type", "point") != "point":
        raise SceneError(path, f"{entry}.type", "only point lights are listed under "
                                                "[[lights]]; an area light is an emissive shape")
    if "position" not in table or "intensity" not in table:
        raise SceneError(path, entry, "a point light needs position and intensity")
    intensity = read_vector(path, f"{entry}.intensity", table["intensity"], broadcast=True)
    if np.any(intensity < 0):
        raise SceneError(path, f"{entry}.intensity", "must not be negative")
    return PointLight(str(table.get("name", entry)),
                      read_vector(path, f"{entry}.position", table["position"]), intensity)
