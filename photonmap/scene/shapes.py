"""Shapes: rectangles, cubes, spheres and meshes as triangles, placed by T R S or a matrix.

Each shape gives triangles (t, 3, 3), vertex normals (t, 3, 3) and each corner's texture
coordinates (t, 3, 2) before it is placed, the coordinates where the shape has a natural
parameterisation (:func:`rectangle_uv`, :func:`sphere_uv`; an OBJ's ``vt``) and a
(t,) bool saying which triangles have them.
"""

from pathlib import Path

import numpy as np

from ..support.geometry import face_normals, triangle_areas
from .checks import SHAPE_KEYS, check_keys, read_number, read_vector
from .model import AreaLight, SceneError
from .mtl import obj_materials
from .obj import nondegenerate, read_obj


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


def rectangle_geometry():
    """The square [-1, 1]^2 at z = 0, normal +z, as two counter-clockwise triangles."""
    corners = np.array([[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], dtype=np.float64)
    triangles = corners[[[0, 1, 2], [0, 2, 3]]]
    normals = np.broadcast_to([0.0, 0.0, 1.0], triangles.shape).copy()
    return triangles, normals


def rectangle_uv():
    """(2, 3, 2): the square's texture coordinates, ``(u, v) = ((x + 1) / 2, (y + 1) / 2)``:
    the image upright on the square seen from its front (+z), (0, 0) at (-1, -1)."""
    triangles, _ = rectangle_geometry()
    return 0.5 * (triangles[:, :, :2] + 1.0)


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


def cube_uv():
    """(12, 3, 2): each face of the cube takes the square's coordinates (:func:`rectangle_uv`),
    turned with it."""
    return np.tile(rectangle_uv(), (6, 1, 1))


def sphere_geometry(subdivisions):
    """An icosphere of radius 1 whose vertex normals are its vertex positions (smooth)."""
    import trimesh

    mesh = trimesh.creation.icosphere(subdivisions=subdivisions)
    triangles = np.asarray(mesh.vertices, dtype=np.float64)[mesh.faces]
    normals = triangles / np.linalg.norm(triangles, axis=2, keepdims=True)
    return triangles, normals


def sphere_uv(triangles):
    """(t, 3, 2): latitude and longitude on the unit sphere, its poles on the y axis.

    ``u = 1/2 + atan2(x, z) / (2 pi)`` around (the image's middle faces +z, its edges meet
    at -z), ``v = 1/2 + asin(y) / pi`` up (the image's top at the north pole). A triangle
    across the seam takes u + 1 at its corners on the u < 1/2 side (the texture wraps
    around, so it reads the same there); a corner at a pole, which has no longitude,
    takes the mean u of its triangle's other corners. Within a triangle the coordinates
    are interpolated linearly, as on any mesh.
    """
    y = triangles[:, :, 1]
    u = 0.5 + np.arctan2(triangles[:, :, 0], triangles[:, :, 2]) / (2.0 * np.pi)   # (t, 3)
    v = 0.5 + np.arcsin(np.clip(y, -1.0, 1.0)) / np.pi
    pole = np.abs(y) > 1.0 - 1e-12
    spread = np.where(pole, -1.0, u).max(axis=1) - np.where(pole, 2.0, u).min(axis=1)
    u = np.where((spread > 0.5)[:, None] & (u < 0.5), u + 1.0, u)
    others = np.where(pole, 0.0, u).sum(axis=1) / np.maximum(np.sum(~pole, axis=1), 1)
    u = np.where(pole, others[:, None], u)
    return np.stack([u, v], axis=2)


def mesh_geometry(path, entry, file):
    """A mesh file's triangles, vertex normals, texture coordinates (and which triangles
    have them), and a note on what was read.

    An OBJ is read by :func:`photonmap.scene.obj.read_obj` (exactly as written); any
    other format trimesh loads takes trimesh's vertex normals, and no texture
    coordinates.
    """
    import trimesh

    mesh_file = mesh_path(path, entry, file)
    if mesh_file.suffix.lower() == ".obj":
        mesh = scene_obj(path, entry, mesh_file)
        return (mesh.triangles, mesh.normals, mesh.uv, mesh.has_uv,
                [f"{mesh_file.name}: " + obj_summary(mesh)])
    try:
        mesh = trimesh.load(mesh_file, force="mesh", process=False)
    except Exception as error:  # trimesh raises many kinds; report them in one line
        raise SceneError(path, f"{entry}.file", f"trimesh cannot load {mesh_file}: "
                                                f"{error}") from None
    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces)
    if len(faces) == 0:
        raise SceneError(path, f"{entry}.file", f"{mesh_file} holds no triangle")
    if not np.all(np.isfinite(vertices)):
        raise SceneError(path, f"{entry}.file", f"{mesh_file} has a NaN or Inf vertex")
    keep = nondegenerate(vertices[faces])
    if not np.any(keep):
        raise SceneError(path, f"{entry}.file", f"{mesh_file}: every triangle has zero area")
    normals = np.asarray(mesh.vertex_normals, dtype=np.float64)[faces[keep]]
    count = int(keep.sum())
    return (vertices[faces[keep]], normals, np.zeros((count, 3, 2)), np.zeros(count, bool),
            [f"{mesh_file.name}: {count:,} triangles (trimesh)"])


def scene_obj(path, entry, obj_file):
    """:func:`read_obj`, its errors naming the scene file and entry, then the OBJ's line."""
    try:
        return read_obj(obj_file)
    except SceneError as error:
        raise SceneError(path, f"{entry}.file", f"{error.file}: {error.entry}: "
                                                f"{error.reason}") from None


def mesh_path(path, entry, file):
    """The mesh file a shape names, relative to the scene file; refused if missing."""
    mesh_file = (Path(path).parent / file).resolve()
    if not mesh_file.exists():
        raise SceneError(path, f"{entry}.file", f"mesh file not found: {mesh_file}")
    return mesh_file


def obj_summary(mesh):
    """What an OBJ held, in a line: triangles, faces, groups, normals, texture
    coordinates, what was left out."""
    faces = len(np.unique(mesh.line))
    sources = ", ".join(f"{count:,} {source}" for source, count in mesh.normal_sources.items())
    text = (f"{len(mesh.triangles):,} triangles from {faces:,} faces in "
            f"{len(mesh.group_names)} group(s) ({', '.join(mesh.group_names)}); corner "
            f"normals: {sources}")
    if np.any(mesh.has_uv):
        text += (f"; texture coordinates (vt) on {int(mesh.has_uv.sum()):,} of "
                 f"{len(mesh.has_uv):,} triangles")
    if mesh.left_out:
        text += "; left out: " + ", ".join(f"{count:,} {what}"
                                           for what, count in mesh.left_out.items())
    return text


def obj_shape_parts(path, entry, table, shape_name):
    """An OBJ with its MTL materials: one part per material, placed, and notes.

    Returns
    -------
    (parts, notes): parts is [(part name ``shape_name/material``, Material, triangles
    (t, 3, 3), normals (t, 3, 3), texture coordinates (t, 3, 2), has_uv (t,))] in the
    order the file first uses each material; notes are lines saying what was read:
    :func:`obj_summary`, the MTL files, and a line per part (its triangles, how its
    material was read, what was left out).
    """
    check_keys(path, entry, table, SHAPE_KEYS)
    obj_file = mesh_path(path, entry, table["file"])
    mesh = scene_obj(path, entry, obj_file)
    materials, descriptions, notes = obj_materials(path, f"{entry}.file", obj_file, mesh)
    matrix = read_transform(path, entry, table)
    parts = []
    notes = [f"{obj_file.name}: " + obj_summary(mesh)] + notes
    for number, (name, material) in enumerate(zip(mesh.material_names, materials)):
        mine = mesh.material == number
        if np.any(mine):
            part_name = f"{shape_name}/{name}"
            parts.append((part_name, material) + place(mesh.triangles[mine],
                                                       mesh.normals[mine], matrix,
                                                       mesh.uv[mine]) + (mesh.has_uv[mine],))
            count = int(mine.sum())
            notes.append(f"{part_name}: {count:,} triangle{'s' * (count != 1)}, "
                         f"{descriptions[number]}")
    return parts, notes


def read_shape(path, entry, table, material_index):
    """A shape of the scene file, placed: (triangles, normals, texture coordinates, has_uv,
    material index, notes)."""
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
    notes = []
    if kind == "rectangle":
        triangles, normals = rectangle_geometry()
        uv = rectangle_uv()
    elif kind == "cube":
        triangles, normals = cube_geometry()
        uv = cube_uv()
    elif kind == "sphere":
        subdivisions = read_number(path, f"{entry}.subdivisions",
                                   table.get("subdivisions", 4), 0, 7, integer=True)
        triangles, normals = sphere_geometry(subdivisions)
        uv = sphere_uv(triangles)
        radius = read_number(path, f"{entry}.radius", table.get("radius", 1.0), 0.0)
        if radius <= 0:
            raise SceneError(path, f"{entry}.radius", "must be positive")
        center = read_vector(path, f"{entry}.center", table.get("center", [0, 0, 0]))
        triangles = triangles * radius + center
    else:
        if "file" not in table:
            raise SceneError(path, f"{entry}.file", "missing: a mesh shape needs a file")
        triangles, normals, uv, has_uv, notes = mesh_geometry(path, entry, table["file"])
        notes = [f"{note}; material {table['material']} from the scene file"
                 for note in notes]
    if kind != "mesh":
        has_uv = np.ones(len(triangles), dtype=bool)
    return place(triangles, normals, matrix, uv) + (has_uv, material, notes)


def place(triangles, normals, matrix, uv):
    """Apply a 4x4 matrix to triangles and (by its inverse transpose) to their normals;
    the corners' texture coordinates ``uv`` (t, 3, 2) go with their corners.

    A mirroring matrix (negative determinant) would turn the triangles inside out, so
    their winding is flipped back: the geometric normal keeps pointing outward.
    """
    linear = matrix[:3, :3]
    offset = matrix[:3, 3]
    placed = triangles @ linear.T + offset
    normal_matrix = np.linalg.inv(linear).T
    placed_normals = normals @ normal_matrix.T
    placed_normals /= np.maximum(np.linalg.norm(placed_normals, axis=2, keepdims=True),
                                 1e-300)
    if np.linalg.det(linear) < 0:
        placed = placed[:, [0, 2, 1]]
        placed_normals = placed_normals[:, [0, 2, 1]]
        uv = uv[:, [0, 2, 1]]
    return placed, placed_normals, uv


def make_area_light(path, entry, name, triangles, radiance):
    """An emissive shape as a light: Phi = pi A L_e; degenerate triangles never emit."""
    area = triangle_areas(triangles)
    keep = area > 0
    if not np.any(keep):
        raise SceneError(path, entry, "an emissive shape of zero area cannot emit")
    triangles = triangles[keep]
    area = area[keep]
    total = float(area.sum())
    return AreaLight(name, triangles, face_normals(triangles), area, total,
                     radiance, np.pi * total * radiance)
