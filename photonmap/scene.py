"""The scene: geometry, materials, lights and camera, read from a TOML file.

A scene file (``scenes/NAME.toml``) is plain data a student can read at a glance::

    [camera]
    position = [0, 0, 3.9]        # the eye [m]
    look_at = [0, 0, 0]
    up = [0, 1, 0]
    fov = 39.3077                 # degrees, on the smaller image axis
    width = 256                   # pixels
    height = 256

    [materials.white]
    diffuse = [0.8, 0.8, 0.8]     # reflectance rho_d, per RGB channel

    [materials.lamp]
    diffuse = [0.8, 0.8, 0.8]
    emission = [10, 10, 10]       # radiance L_e [W / (m^2 sr)]

    [[shapes]]
    name = "floor"
    type = "rectangle"            # rectangle | cube | sphere | mesh
    material = "white"
    translate = [0, -1, 0]
    rotate = { axis = "x", degrees = -90 }
    scale = 1                     # a number or [sx, sy, sz]; placed as T R S

    [[lights]]
    type = "point"
    position = [0, 1, 0]
    intensity = [1, 1, 1]         # W / sr

Shapes: a ``rectangle`` is the square [-1, 1]^2 at z = 0 with normal +z; a ``cube`` is
[-1, 1]^3 with outward normals; a ``sphere`` has ``center`` and ``radius`` and is a
tessellated sphere with smooth normals; a ``mesh`` is a ``file`` of any format trimesh
loads. Each is placed by ``translate``, ``rotate`` and ``scale`` (applied as T·R·S) or by a
4x4 ``matrix``. A shape whose material has an emission is an area light: one-sided, it
emits on the side its normal points to.

Wavefront OBJ with MTL: a ``mesh`` whose ``file`` is an ``.obj`` and that names no
``material`` takes its materials from the file's MTL (one shape per material, named
``shape/material``), read from the keys trimesh keeps in ``material.kwargs``:

- ``Kd`` diffuse reflectance; ``Ke`` emission (the part is an area light);
- ``Ks`` with ``illum 3`` or ``5``: a mirror of reflectance Ks (other illum: Ks is a
  highlight, which photon mapping leaves out);
- glass where ``illum`` is 4, 6 or 7, or ``d < 1``, or ``Tr > 0``: a dielectric of index
  ``Ni`` (default 1.5) whose transmission is ``Tf`` (default 1) times the transparency
  (``1 - d``, else ``Tr``, else 1), the diffuse part Kd times what is left;
- vertex normals (``vn``) give smooth shading; an OBJ without them is flat-shaded.

``render model.obj`` renders a bare OBJ: a camera frames its bounding sphere from the
front (+z, a little above), and if nothing in it emits, a point light sits at the camera.

An optional ``[render]`` table gives the scene's default settings (photons, k, spp, ...),
which the command line's options override.

A scene that cannot be rendered is refused here, before any photon is traced, with a
:class:`SceneError` that names the file, the entry and the reason.
"""

import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .camera import Camera

SCENE_DIR = Path(__file__).resolve().parent.parent / "scenes"

MATERIAL_KEYS = {"diffuse", "specular", "transmission", "ior", "emission"}
SHAPE_KEYS = {"name", "type", "material", "translate", "rotate", "scale", "matrix",
              "center", "radius", "file", "subdivisions"}
LIGHT_KEYS = {"name", "type", "position", "intensity"}
CAMERA_KEYS = {"position", "look_at", "up", "fov", "width", "height"}
RENDER_KEYS = {"photons", "k", "spp", "gather_spp", "max_radius", "max_bounces", "caustic_photons",
               "caustic_radius",
               "caustic_k", "gather_rays", "max_depth", "seed", "filter"}
TOP_KEYS = {"camera", "materials", "shapes", "lights", "render", "description"}


class SceneError(ValueError):
    """A scene that cannot be loaded; the message is ``file: entry: reason``."""

    def __init__(self, file, entry, reason):
        self.file, self.entry, self.reason = str(file), entry, reason
        super().__init__(f"{file}: {entry}: {reason}")


@dataclass(frozen=True)
class Material:
    """How a surface scatters and emits light; all colours are per RGB channel.

    Attributes
    ----------
    name : str
    diffuse : (3,) float64, Lambertian reflectance rho_d (p_d in Russian roulette)
    specular : (3,) float64, mirror reflectance rho_s (p_s)
    transmission : (3,) float64, dielectric transmission colour (p_t); reflection and
        refraction between them are chosen by the Fresnel equations
    ior : float, index of refraction of a dielectric (the outside is 1)
    emission : (3,) float64, emitted radiance L_e [W / (m^2 sr)]
    """

    name: str
    diffuse: np.ndarray
    specular: np.ndarray
    transmission: np.ndarray
    ior: float
    emission: np.ndarray

    @property
    def is_emissive(self):
        return bool(np.any(self.emission > 0))


@dataclass(frozen=True)
class AreaLight:
    """An emissive shape, sampled by area.

    Attributes
    ----------
    name : str
    triangles : (t, 3, 3) float64, its triangles
    normal : (t, 3) float64, unit normal of each triangle (the side it emits to)
    triangle_area : (t,) float64 [m^2]
    area : float, total area A [m^2]
    radiance : (3,) float64, L_e [W / (m^2 sr)]
    power : (3,) float64, Phi = pi A L_e [W]
    """

    name: str
    triangles: np.ndarray
    normal: np.ndarray
    triangle_area: np.ndarray
    area: float
    radiance: np.ndarray
    power: np.ndarray


@dataclass(frozen=True)
class PointLight:
    """A point light: ``intensity`` I (3,) [W/sr] at ``position`` (3,); power 4 pi I."""

    name: str
    position: np.ndarray
    intensity: np.ndarray

    @property
    def power(self):
        return 4.0 * np.pi * self.intensity


@dataclass(frozen=True)
class Shape:
    """A named shape and the rows ``start:stop`` of the scene's triangles it owns."""

    name: str
    kind: str
    material: int
    start: int
    stop: int


@dataclass(frozen=True)
class Scene:
    """Everything the two passes need, as arrays.

    Attributes
    ----------
    name : str
    path : Path or None, the file it was read from
    camera : Camera
    materials : tuple of Material
    shapes : tuple of Shape
    triangles : (m, 3, 3) float64, every triangle's vertices
    vertex_normals : (m, 3, 3) float64, shading normals at each vertex
    triangle_material : (m,) int64, index into ``materials``
    area_lights : tuple of AreaLight
    point_lights : tuple of PointLight
    render : dict, the scene's default render settings
    diffuse, specular, transmission, emission : (M, 3) float64, the materials as tables
    ior : (M,) float64
    """

    name: str
    path: Path
    camera: Camera
    materials: tuple
    shapes: tuple
    triangles: np.ndarray
    vertex_normals: np.ndarray
    triangle_material: np.ndarray
    area_lights: tuple
    point_lights: tuple
    render: dict = field(default_factory=dict)

    @property
    def diffuse(self):
        return np.array([m.diffuse for m in self.materials]).reshape(-1, 3)

    @property
    def specular(self):
        return np.array([m.specular for m in self.materials]).reshape(-1, 3)

    @property
    def transmission(self):
        return np.array([m.transmission for m in self.materials]).reshape(-1, 3)

    @property
    def emission(self):
        return np.array([m.emission for m in self.materials]).reshape(-1, 3)

    @property
    def ior(self):
        return np.array([m.ior for m in self.materials], dtype=np.float64)

    @property
    def lights(self):
        return self.area_lights + self.point_lights

    @property
    def bounds(self):
        """(2, 3): the lowest and highest corner of the geometry, lights and camera."""
        points = [self.triangles.reshape(-1, 3)]
        points += [light.position[None, :] for light in self.point_lights]
        points = np.concatenate(points)
        return np.stack([points.min(axis=0), points.max(axis=0)])

    @property
    def extent(self):
        """The scene's size: the largest absolute coordinate or box side [m].

        Ray offsets are scaled by it, so the same scene at 1e-3 or 1e3 units renders the
        same.
        """
        low, high = self.bounds
        return float(max(np.max(high - low), np.max(np.abs(low)), np.max(np.abs(high)),
                         np.finfo(np.float64).tiny))

    @property
    def has_diffuse(self):
        return bool(np.any(self.diffuse[np.unique(self.triangle_material)] > 0))

    @property
    def has_specular(self):
        used = np.unique(self.triangle_material)
        return bool(np.any(self.specular[used] > 0) or np.any(self.transmission[used] > 0))

    def scaled(self, factor):
        """The same scene with every length multiplied by ``factor``.

        Radiance does not depend on scale, so area lights keep their radiance (their power
        grows as factor^2) and point lights get intensity * factor^2: the image must not
        change. Used by the stability tests.
        """
        camera = Camera(self.camera.position * factor, self.camera.look_at * factor,
                        self.camera.up, self.camera.fov, self.camera.width,
                        self.camera.height)
        area_lights = tuple(
            AreaLight(a.name, a.triangles * factor, a.normal, a.triangle_area * factor**2,
                      a.area * factor**2, a.radiance, a.power * factor**2)
            for a in self.area_lights)
        point_lights = tuple(PointLight(p.name, p.position * factor, p.intensity * factor**2)
                             for p in self.point_lights)
        render = dict(self.render)
        for length in ("max_radius", "caustic_radius"):      # settings in scene units
            if length in render:
                render[length] = render[length] * factor
        return Scene(self.name, self.path, camera, self.materials, self.shapes,
                     self.triangles * factor, self.vertex_normals, self.triangle_material,
                     area_lights, point_lights, render)


# Finding and reading scene files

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
    known = ", ".join(name for name, _ in list_scenes())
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

    triangles, normals, material_of = [], [], []
    shapes, area_lights = [], []
    start = 0
    if not isinstance(shape_list, list):
        raise SceneError(path, "shapes", "must be an array of tables ([[shapes]])")
    for number, entry in enumerate(shape_list):
        entry_name = f"shapes[{number}]"
        if isinstance(entry, dict) and "name" in entry:
            entry_name += f" ({entry['name']})"
        if is_obj_with_mtl(entry):
            # One shape per MTL material; the materials join the scene's table
            parts = []
            for mtl_name, material, part_triangles, part_normals in read_obj_shape(
                    path, entry_name, entry):
                part_name = f"{entry.get('name', f'shape{number}')}/{mtl_name}"
                material_index[part_name] = len(materials)
                materials.append(Material(part_name, material.diffuse, material.specular,
                                          material.transmission, material.ior,
                                          material.emission))
                parts.append((part_name, part_triangles, part_normals,
                              material_index[part_name]))
        else:
            shape_triangles, shape_normals, material = read_shape(path, entry_name, entry,
                                                                  material_index)
            parts = [(str(entry.get("name", f"shape{number}")), shape_triangles,
                      shape_normals, material)]
        for shape_name, shape_triangles, shape_normals, material in parts:
            count = len(shape_triangles)
            shapes.append(Shape(shape_name, entry["type"], material, start, start + count))
            triangles.append(shape_triangles)
            normals.append(shape_normals)
            material_of.append(np.full(count, material, dtype=np.int64))
            start += count
            if materials[material].is_emissive:
                area_lights.append(make_area_light(path, entry_name, shape_name,
                                                   shape_triangles,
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
    return Scene(
        name=path.stem, path=path, camera=camera, materials=tuple(materials),
        shapes=tuple(shapes), triangles=np.concatenate(triangles),
        vertex_normals=np.concatenate(normals), triangle_material=np.concatenate(material_of),
        area_lights=tuple(area_lights), point_lights=tuple(point_lights), render=dict(render))


# Checking entries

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
    materials, index = [], {}
    for name, entry in table.items():
        materials.append(read_material(path, f"materials.{name}", name, entry))
        index[name] = len(materials) - 1
    return materials, index


def read_material(path, entry, name, table):
    """One material; reflectances in [0, 1] and p_d + p_s + p_t <= 1 per channel."""
    check_keys(path, entry, table, MATERIAL_KEYS)
    colours = {}
    for key in ("diffuse", "specular", "transmission"):
        colour = read_vector(path, f"{entry}.{key}", table.get(key, 0.0), broadcast=True)
        if np.any(colour < 0) or np.any(colour > 1):
            raise SceneError(path, f"{entry}.{key}",
                             f"reflectance must lie in [0, 1], not {table[key]!r}")
        colours[key] = colour
    total = colours["diffuse"] + colours["specular"] + colours["transmission"]
    if np.any(total > 1 + 1e-9):
        raise SceneError(path, entry, "diffuse + specular + transmission exceeds 1 "
                                      f"({np.round(total, 6).tolist()}): it would create energy")
    ior = read_number(path, f"{entry}.ior", table.get("ior", 1.5), 1e-3, 100.0)
    emission = read_vector(path, f"{entry}.emission", table.get("emission", 0.0),
                           broadcast=True)
    if np.any(emission < 0):
        raise SceneError(path, f"{entry}.emission", "radiance must not be negative")
    return Material(name, colours["diffuse"], colours["specular"], colours["transmission"],
                    float(ior), emission)


def read_transform(path, entry, table):
    """The 4x4 matrix T·R·S of ``translate``, ``rotate`` and ``scale``, or ``matrix``."""
    if "matrix" in table:
        if any(key in table for key in ("translate", "rotate", "scale")):
            raise SceneError(path, f"{entry}.matrix",
                             "give either matrix or translate/rotate/scale, not both")
        rows = table["matrix"]
        if not isinstance(rows, list) or len(rows) != 4:
            raise SceneError(path, f"{entry}.matrix", "must be 4 rows of 4 numbers")
        matrix = np.stack([read_vector(path, f"{entry}.matrix", row, 4) for row in rows])
        if abs(np.linalg.det(matrix[:3, :3])) < 1e-300:
            raise SceneError(path, f"{entry}.matrix", "is singular: it flattens the shape")
        return matrix
    translate = read_vector(path, f"{entry}.translate", table.get("translate", [0, 0, 0]))
    scale = read_vector(path, f"{entry}.scale", table.get("scale", 1.0), broadcast=True)
    if np.any(scale == 0):
        raise SceneError(path, f"{entry}.scale", "a zero scale flattens the shape")
    rotation = np.eye(3)
    if "rotate" in table:
        rotate = table["rotate"]
        if not isinstance(rotate, dict) or set(rotate) != {"axis", "degrees"}:
            raise SceneError(path, f"{entry}.rotate",
                             'must be { axis = "x" | "y" | "z" | [x, y, z], degrees = number }')
        axis = rotate["axis"]
        if isinstance(axis, str):            # a list (unhashable) is taken as it is
            axis = {"x": [1, 0, 0], "y": [0, 1, 0], "z": [0, 0, 1]}.get(axis, axis)
        axis = read_vector(path, f"{entry}.rotate.axis", axis)
        if np.linalg.norm(axis) == 0:
            raise SceneError(path, f"{entry}.rotate.axis", "must not be zero")
        degrees = read_number(path, f"{entry}.rotate.degrees", rotate["degrees"])
        rotation = rotation_matrix(axis, degrees)
    matrix = np.eye(4)
    matrix[:3, :3] = rotation @ np.diag(scale)
    matrix[:3, 3] = translate
    return matrix


def rotation_matrix(axis, degrees):
    """Rodrigues' formula: R = I + sin(a) K + (1 - cos(a)) K^2 about the unit ``axis``."""
    x, y, z = axis / np.linalg.norm(axis)
    angle = np.radians(degrees)
    cross = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + np.sin(angle) * cross + (1 - np.cos(angle)) * cross @ cross


# Shapes: each gives triangles (t, 3, 3) and vertex normals (t, 3, 3) before placing

def rectangle_geometry():
    """The square [-1, 1]^2 at z = 0, normal +z, as two counter-clockwise triangles."""
    corners = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=np.float64)
    triangles = corners[[[0, 1, 2], [0, 2, 3]]]
    normals = np.broadcast_to([0.0, 0.0, 1.0], triangles.shape).copy()
    return triangles, normals


def cube_geometry():
    """The cube [-1, 1]^3 with outward normals: six rectangles, flat-shaded."""
    square, _ = rectangle_geometry()
    square = square + [0.0, 0.0, 1.0]  # the face z = +1
    faces = [("x", 0), ("x", 90), ("x", 180), ("x", -90), ("y", 90), ("y", -90)]
    triangles = []
    for axis, degrees in faces:
        rotation = rotation_matrix({"x": np.array([1.0, 0, 0]),
                                    "y": np.array([0, 1.0, 0])}[axis], degrees)
        triangles.append(square @ rotation.T)
    triangles = np.concatenate(triangles)
    normals = np.repeat(face_normals(triangles)[:, None, :], 3, axis=1)
    return triangles, normals


def sphere_geometry(subdivisions):
    """An icosphere of radius 1 whose vertex normals are its vertex positions (smooth)."""
    import trimesh

    mesh = trimesh.creation.icosphere(subdivisions=subdivisions)
    triangles = np.asarray(mesh.vertices, dtype=np.float64)[mesh.faces]
    normals = triangles / np.linalg.norm(triangles, axis=2, keepdims=True)
    return triangles, normals


def mesh_geometry(path, entry, file):
    """Any mesh trimesh loads, with its vertex normals."""
    import trimesh

    mesh_file = (Path(path).parent / file).resolve()
    if not mesh_file.exists():
        raise SceneError(path, f"{entry}.file", f"mesh file not found: {mesh_file}")
    try:
        mesh = trimesh.load(mesh_file, force="mesh", process=False)
    except Exception as error:  # trimesh raises many kinds; report them in one line
        raise SceneError(path, f"{entry}.file", f"trimesh cannot load {mesh_file}: "
                                                f"{error}") from None
    return mesh_triangles(path, entry, mesh_file, mesh)


def mesh_triangles(path, entry, mesh_file, mesh):
    """Triangles (t, 3, 3) and vertex normals (t, 3, 3) of a trimesh mesh, checked.

    An OBJ file without ``vn`` lines is flat-shaded (its faces' own normals), as OBJ
    means; other meshes take trimesh's vertex normals.
    """
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces)
    if len(faces) == 0:
        raise SceneError(path, f"{entry}.file", f"{mesh_file} holds no triangle")
    if not np.all(np.isfinite(vertices)):
        raise SceneError(path, f"{entry}.file", f"{mesh_file} has a NaN or Inf vertex")
    triangles = vertices[faces]
    # Zero-area triangles (collinear or repeated corners) cannot be hit and have no
    # normal: they are dropped; a mesh of nothing else is refused
    edge = np.max(np.linalg.norm(triangles - np.roll(triangles, 1, axis=1), axis=2), axis=1)
    keep = triangle_areas(triangles) > 1e-12 * edge * edge
    if not np.any(keep):
        raise SceneError(path, f"{entry}.file", f"{mesh_file}: every triangle has zero area")
    faces, triangles = faces[keep], triangles[keep]
    if mesh_file.suffix.lower() == ".obj" and not obj_has_normals(mesh_file):
        normals = np.repeat(face_normals(triangles)[:, None, :], 3, axis=1)
    else:
        normals = np.asarray(mesh.vertex_normals, dtype=np.float64)[faces]
    return triangles, normals


# Wavefront OBJ with its MTL materials

def is_obj_with_mtl(entry):
    """A mesh shape whose .obj file brings its own materials (it names none)."""
    return (isinstance(entry, dict) and entry.get("type") == "mesh" and "material" not in entry
            and str(entry.get("file", "")).lower().endswith(".obj"))


def obj_has_normals(obj_file):
    """Whether an OBJ file gives vertex normals (``vn`` lines)."""
    with open(obj_file, "rb") as file:
        return any(line.startswith(b"vn ") for line in file)


def mtl_values(kwargs, key, default):
    """An MTL key as a list of floats (trimesh keeps numbers or strings), or ``default``."""
    value = kwargs.get(key)
    if value is None:
        return list(default)
    values = [float(x) for x in np.ravel(np.asarray(value, dtype=object))]
    return values * 3 if len(values) == 1 and len(default) == 3 else values[:len(default)]


def mtl_material(path, entry, name, kwargs):
    """A :class:`Material` from one MTL material's keys (see the module docstring)."""
    try:
        kd = mtl_values(kwargs, "kd", [0.8, 0.8, 0.8])
        ks = mtl_values(kwargs, "ks", [0.0, 0.0, 0.0])
        ke = mtl_values(kwargs, "ke", [0.0, 0.0, 0.0])
        tf = mtl_values(kwargs, "tf", [1.0, 1.0, 1.0])
        ni = mtl_values(kwargs, "ni", [1.5])[0]
        d = mtl_values(kwargs, "d", [1.0])[0]
        tr = mtl_values(kwargs, "tr", [0.0])[0]
        illum = int(mtl_values(kwargs, "illum", [2.0])[0])
    except (TypeError, ValueError) as error:
        raise SceneError(path, entry, f"material {name}: a key is not a number "
                                      f"({error})") from None
    glass = illum in (4, 6, 7) or d < 1.0 or tr > 0.0
    table = {"diffuse": kd, "emission": ke, "ior": ni}
    if glass:
        transparency = 1.0 - d if d < 1.0 else (tr if tr > 0.0 else 1.0)
        table["transmission"] = [transparency * t for t in tf]
        table["diffuse"] = [(1.0 - transparency) * k for k in kd]
    elif illum in (3, 5):
        table["specular"] = ks
    return read_material(path, f"{entry} (MTL material {name})", name, table)


def read_obj_shape(path, entry, table):
    """An OBJ with its MTL: [(material name, Material, triangles, normals)], placed."""
    import trimesh

    check_keys(path, entry, table, SHAPE_KEYS)
    obj_file = (Path(path).parent / table["file"]).resolve()
    if not obj_file.exists():
        raise SceneError(path, f"{entry}.file", f"mesh file not found: {obj_file}")
    try:
        loaded = trimesh.load(obj_file, group_material=True, process=False, force="scene")
    except Exception as error:  # trimesh raises many kinds; report them in one line
        raise SceneError(path, f"{entry}.file", f"trimesh cannot load {obj_file}: "
                                                f"{error}") from None
    matrix = read_transform(path, entry, table)
    parts = []
    for geometry_name, mesh in loaded.geometry.items():
        visual_material = getattr(getattr(mesh, "visual", None), "material", None)
        name = str(getattr(visual_material, "name", None) or geometry_name)
        kwargs = getattr(visual_material, "kwargs", None) or {}
        material = mtl_material(path, f"{entry}.file", name, kwargs)
        triangles, normals = mesh_triangles(path, entry, obj_file, mesh)
        parts.append((name, material) + place(triangles, normals, matrix))
    if not parts:
        raise SceneError(path, f"{entry}.file", f"{obj_file} holds no triangle")
    return parts


def obj_scene(path):
    """A bare ``.obj`` as a scene: its MTL materials, a framing camera, a light if needed.

    The camera looks at the centre of the bounding sphere (radius r) from the front
    (+z, 15 degrees up) at the distance where r fills the 40 degree field of view. If
    no material emits, a point light at the camera gives irradiance pi at the centre
    (I = pi d^2), so a white surface facing it has radiance about rho_d.
    """
    from dataclasses import replace

    path = Path(path)
    placeholder = {"position": [0.0, 0.0, 1.0], "look_at": [0.0, 0.0, 0.0], "fov": 40.0,
                   "width": 256, "height": 256}
    data = {"camera": placeholder,
            "shapes": [{"name": path.stem, "type": "mesh", "file": str(path.resolve())}],
            "lights": [{"name": "headlight", "position": [0.0, 0.0, 1.0],
                        "intensity": 1.0}]}
    scene = scene_from_dict(data, path=path)
    vertices = scene.triangles.reshape(-1, 3)
    center = 0.5 * (vertices.min(axis=0) + vertices.max(axis=0))
    radius = max(float(np.max(np.linalg.norm(vertices - center, axis=1))), 1e-9)
    fov = 40.0
    distance = 1.1 * radius / np.sin(np.radians(fov) / 2.0)
    view = np.array([0.0, np.sin(np.radians(15.0)), np.cos(np.radians(15.0))])
    position = center + distance * view
    camera = Camera(position, center, np.array([0.0, 1.0, 0.0]), fov, 256, 256)
    lights = ()
    if not scene.area_lights:
        intensity = np.full(3, np.pi * distance**2)
        lights = (PointLight("headlight (no emitter in the file)", position, intensity),)
    return replace(scene, camera=camera, point_lights=lights)


def read_shape(path, entry, table, material_index):
    check_keys(path, entry, table, SHAPE_KEYS)
    kind = table.get("type")
    if kind not in ("rectangle", "cube", "sphere", "mesh"):
        raise SceneError(path, f"{entry}.type",
                         f"must be rectangle, cube, sphere or mesh, not {kind!r}")
    if table.get("material") not in material_index:
        raise SceneError(path, f"{entry}.material",
                         f"unknown material {table.get('material')!r} (known: "
                         f"{', '.join(material_index)})")
    material = material_index[table["material"]]
    matrix = read_transform(path, entry, table)

    if kind == "rectangle":
        triangles, normals = rectangle_geometry()
    elif kind == "cube":
        triangles, normals = cube_geometry()
    elif kind == "sphere":
        subdivisions = read_number(path, f"{entry}.subdivisions",
                                   table.get("subdivisions", 4), 0, 7, integer=True)
        triangles, normals = sphere_geometry(subdivisions)
        radius = read_number(path, f"{entry}.radius", table.get("radius", 1.0), 0.0)
        if radius <= 0:
            raise SceneError(path, f"{entry}.radius", "must be positive")
        center = read_vector(path, f"{entry}.center", table.get("center", [0, 0, 0]))
        triangles = triangles * radius + center
    else:
        if "file" not in table:
            raise SceneError(path, f"{entry}.file", "missing: a mesh shape needs a file")
        triangles, normals = mesh_geometry(path, entry, table["file"])
    return place(triangles, normals, matrix) + (material,)


def place(triangles, normals, matrix):
    """Apply a 4x4 matrix to triangles and (by its inverse transpose) to their normals.

    A mirroring matrix (negative determinant) would turn the triangles inside out, so
    their winding is flipped back: the geometric normal keeps pointing outward.
    """
    linear, offset = matrix[:3, :3], matrix[:3, 3]
    placed = triangles @ linear.T + offset
    normal_matrix = np.linalg.inv(linear).T
    placed_normals = normals @ normal_matrix.T
    placed_normals /= np.maximum(np.linalg.norm(placed_normals, axis=2, keepdims=True),
                                 1e-300)
    if np.linalg.det(linear) < 0:
        placed = placed[:, [0, 2, 1]]
        placed_normals = placed_normals[:, [0, 2, 1]]
    return placed, placed_normals


def face_normals(triangles):
    """Unit geometric normals (t, 3) from the winding: (v1 - v0) x (v2 - v0)."""
    cross = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    length = np.linalg.norm(cross, axis=1, keepdims=True)
    return cross / np.where(length > 0, length, 1.0)


def triangle_areas(triangles):
    cross = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    return 0.5 * np.linalg.norm(cross, axis=1)


def make_area_light(path, entry, name, triangles, radiance):
    """An emissive shape as a light: Phi = pi A L_e; degenerate triangles never emit."""
    area = triangle_areas(triangles)
    keep = area > 0
    if not np.any(keep):
        raise SceneError(path, entry, "an emissive shape of zero area cannot emit")
    triangles, area = triangles[keep], area[keep]
    total = float(area.sum())
    return AreaLight(name, triangles, face_normals(triangles), area, total,
                     radiance, np.pi * total * radiance)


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
