"""Wavefront OBJ and MTL files, read exactly as written: triangles, normals and materials.

OBJ, after its specification (Wavefront's Advanced Visualizer manual, appendix B1):

- ``v x y z``, ``vt u [v [w]]`` and ``vn i j k`` fill three lists, each numbered from 1 in
  the order written (a ``v`` line's further numbers, a weight or the colours some
  exporters add, are not positions and are not read);
- ``f v1/vt1/vn1 v2/vt2/vn2 ...`` (or ``v1``, ``v1/vt1``, ``v1//vn1``) is a polygon of 3 or
  more corners. Each index names an element written before the line: a positive one
  counts from the start of its list, a negative one back from the last written (-1 the
  latest), so where vertex and face blocks interleave, ``f -4 -3 -2 -1`` means the four
  vertices just written, new ones each time;
- ``o name`` and ``g name ...`` name the faces that follow (the latest of the two; ``g``
  alone is the group ``default``), ``usemtl name`` gives their material (it may change
  within a group), ``s n`` puts them in smoothing group n (``s 0``, ``s off``: none);
- ``mtllib a.mtl ...`` names the material files; ``#`` starts a comment; a line ending in
  ``\\`` goes on in the next; line ends may be LF or CRLF.

A polygon is cut into a fan of triangles from its first corner, (v1, vi, vi+1): exact for
the convex, planar polygons OBJ writers give. A corner's shading normal is its ``vn``; a
corner without one takes, in a smoothing group, the area-weighted mean of the normals of
that group's triangles sharing its vertex, and is flat (the triangle's own normal) outside
one. Points, lines and free-form geometry (``p``, ``l``, ``curv``, ``surf``, ...) are not
triangles: they are counted and left out. A corner's texture coordinates are its ``vt``
(u, and v, 0 if not written; a third number, w, is not read); a triangle has them where
all three of its corners do (:mod:`photonmap.scene.texture` looks its texture up with them).

The materials the faces name are read from the MTL files by :mod:`photonmap.scene.mtl`.

trimesh is not used here: trimesh 5.2 reads negative indices as counted from the end of
the file, which gives every face of an interleaved file the same last vertices.
"""

from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..support.geometry import face_normals, triangle_areas
from .model import SceneError

NO_MATERIAL = "default"        # the material of faces before any usemtl


@dataclass(frozen=True)
class ObjMesh:
    """An OBJ file as written, its polygons cut into triangles.

    Attributes
    ----------
    triangles : (t, 3, 3) float64, the corners of each triangle, in the file's units
    normals : (t, 3, 3) float64, the unit shading normal at each corner
    uv : (t, 3, 2) float64, each corner's texture coordinates (0 where it has none)
    has_uv : (t,) bool, every corner of the triangle has a ``vt``
    material : (t,) int64, index into ``material_names``
    group : (t,) int64, index into ``group_names``
    line : (t,) int64, the line of the ``f`` statement each triangle comes from (from 1)
    material_names : tuple of str, in the order of first use
    group_names : tuple of str, in the order of first use
    mtllibs : tuple of str, the MTL files the OBJ names, as written
    normal_sources : dict, corners whose normal came from ``vn``, ``smoothing``, ``flat``
    left_out : dict, {statement or what: count} of what was read but not kept
    """

    triangles: np.ndarray
    normals: np.ndarray
    uv: np.ndarray
    has_uv: np.ndarray
    material: np.ndarray
    group: np.ndarray
    line: np.ndarray
    material_names: tuple
    group_names: tuple
    mtllibs: tuple
    normal_sources: dict = field(default_factory=dict)
    left_out: dict = field(default_factory=dict)


def read_statements(path):
    """[(line number, keyword, arguments)] of a file: comments cut, continued lines joined."""
    text = Path(path).read_text(encoding="utf-8-sig", errors="replace")  # CRLF read as LF
    statements = []
    pending = ""
    first = 0
    for number, line in enumerate(text.split("\n"), start=1):
        line = line.split("#", 1)[0].rstrip()
        if not pending:
            first = number
        if line.endswith("\\"):
            pending += line[:-1] + " "
            continue
        words = (pending + line).split()
        pending = ""
        if words:
            statements.append((first, words[0], words[1:]))
    if pending.split():
        statements.append((first, pending.split()[0], pending.split()[1:]))
    return statements


def resolve_index(path, number, text, count, what):
    """A 1-based or negative (relative) OBJ index as a 0-based one into ``count`` items."""
    try:
        index = int(text)
    except ValueError:
        raise SceneError(path, f"line {number}", f"{what} index {text!r} is not a whole "
                                                 "number") from None
    resolved = index - 1 if index > 0 else count + index
    if index == 0 or not 0 <= resolved < count:
        raise SceneError(path, f"line {number}", f"{what} index {index} refers to no "
                                                 f"{what} ({count} written before it)")
    return resolved


def read_face(path, number, arguments, counts):
    """The corners of an ``f`` statement as 0-based indices: ([vertex], [texture
    coordinate or -1], [normal or -1]).

    Each index must name an element written before the line, as the specification asks;
    a negative one counts back from there (``counts``: the v, vt and vn lines so far).
    """
    if len(arguments) < 3:
        raise SceneError(path, f"line {number}", f"a face needs 3 or more corners, not "
                                                 f"{len(arguments)}")
    vertices = []
    texcoords = []
    normals = []
    for corner in arguments:
        parts = corner.split("/")
        if len(parts) > 3 or not parts[0]:
            raise SceneError(path, f"line {number}", f"face corner {corner!r} is not "
                                                     "v, v/vt, v//vn or v/vt/vn")
        vertices.append(resolve_index(path, number, parts[0], counts["v"], "vertex"))
        texcoords.append(resolve_index(path, number, parts[1], counts["vt"],
                                       "texture coordinate")
                         if len(parts) > 1 and parts[1] else -1)
        normals.append(resolve_index(path, number, parts[2], counts["vn"], "normal")
                       if len(parts) == 3 and parts[2] else -1)
    return vertices, texcoords, normals


def read_numbers(path, rows, lines, what, count=3, least=3):
    """(n, count) float64 of the first ``count`` numbers of each row (of ``least`` or
    more; the missing ones 0), refused with its line."""
    for row, number in zip(rows, lines):
        if len(row) < least:
            raise SceneError(path, f"line {number}", f"{what} needs {least} "
                                                     f"number{'s' * (least != 1)}, not {row}")
    padded = [row[:count] + ["0"] * (count - len(row[:count])) for row in rows]
    try:
        values = np.array(padded, dtype=np.float64).reshape(-1, count)
    except ValueError:
        bad = next(number for row, number in zip(padded, lines)
                   if not all(is_number(x) for x in row))
        raise SceneError(path, f"line {bad}", f"{what} has a value that is not a "
                                              "number") from None
    finite = np.all(np.isfinite(values), axis=1)
    if not np.all(finite):
        raise SceneError(path, f"line {lines[int(np.argmin(finite))]}",
                         f"{what} is NaN or Inf")
    return values


def is_number(text):
    try:
        float(text)
    except ValueError:
        return False
    return True


def read_obj(path):
    """Read an OBJ file into an :class:`ObjMesh` (see the module docstring).

    Raises
    ------
    SceneError
        naming the file, the line and the reason, for an index that refers to nothing,
        a face of fewer than 3 corners, a number that is not one, or no triangle at all.
    """
    path = Path(path)
    rows = {"v": [], "vt": [], "vn": []}
    lines = {"v": [], "vt": [], "vn": []}
    counts = {"v": 0, "vt": 0, "vn": 0}
    faces = []  # (line, [vertex], [normal], material, group, smoothing, [texture coordinate])
    materials = {}
    groups = {}
    mtllibs = []
    left_out = Counter()
    material = None
    group = None
    smoothing = 0
    for number, keyword, arguments in read_statements(path):
        if keyword in ("v", "vt", "vn"):
            rows[keyword].append(arguments)
            lines[keyword].append(number)
            counts[keyword] += 1
        elif keyword == "f":
            vertices, texcoords, normals = read_face(path, number, arguments, counts)
            material = NO_MATERIAL if material is None else material
            faces.append((number, vertices, normals,
                          materials.setdefault(material, len(materials)),
                          groups.setdefault(group or "default", len(groups)), smoothing,
                          texcoords))
        elif keyword == "usemtl":
            material = " ".join(arguments) or NO_MATERIAL
        elif keyword in ("g", "o"):
            group = " ".join(arguments) or "default"
        elif keyword == "s":
            smoothing = read_smoothing(path, number, arguments)
        elif keyword == "mtllib":
            mtllibs += arguments
        else:
            left_out[keyword] += 1
    positions = read_numbers(path, rows["v"], lines["v"], "vertex")
    normals_read = read_numbers(path, rows["vn"], lines["vn"], "normal")
    uv_read = read_numbers(path, rows["vt"], lines["vt"], "texture coordinate", 2, 1)
    return build_mesh(path, positions, normals_read, uv_read, faces, materials, groups,
                      mtllibs, left_out)


def read_smoothing(path, number, arguments):
    if len(arguments) == 1 and arguments[0].lower() == "off":
        return 0
    try:
        return int(arguments[0]) if len(arguments) == 1 else int("")
    except ValueError:
        raise SceneError(path, f"line {number}", "s takes a smoothing group number or "
                                                 f"off, not {' '.join(arguments)!r}") from None


def build_mesh(path, positions, normals_read, uv_read, faces, materials, groups, mtllibs,
               left_out):
    """The triangles of the faces read: fans, zero-area triangles dropped, normals and
    texture coordinates."""
    if not faces:
        raise SceneError(path, "f", "the file holds no face")
    size = np.array([len(face[1]) for face in faces])                     # (F,) corners
    corner_vertex = np.array([v for face in faces for v in face[1]])     # (C,)
    corner_normal = np.array([n for face in faces for n in face[2]])     # (C,), -1: none
    corner_uv = np.array([n for face in faces for n in face[6]])         # (C,), -1: none
    corner_face = np.repeat(np.arange(len(faces)), size)                 # (C,)
    line, material, group, smoothing = (np.array([face[k] for face in faces])
                                        for k in (0, 3, 4, 5))
    # The fan (v1, vi, vi+1): triangle k of a face joins its corners 0, k + 1 and k + 2
    first = np.cumsum(size) - size                                        # (F,)
    face = np.repeat(np.arange(len(faces)), size - 2)                     # (t,)
    k = np.arange(len(face)) - np.repeat(np.cumsum(size - 2) - (size - 2), size - 2)
    corner = np.stack([first[face], first[face] + k + 1, first[face] + k + 2], axis=1)
    triangles = positions[corner_vertex[corner]]                          # (t, 3, 3)
    # Each face's vector area (twice its area along its normal), for smoothing groups
    cross = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    face_vector = np.zeros((len(faces), 3))
    np.add.at(face_vector, face, cross)
    smoothed, smooth = smoothing_normals(corner_vertex, smoothing[corner_face],
                                         face_vector[corner_face])
    # Zero-area triangles (collinear or repeated corners) cannot be hit and have no
    # normal: they are dropped; a file of nothing else is refused
    keep = nondegenerate(triangles)
    if not np.any(keep):
        raise SceneError(path, "f", "every triangle has zero area")
    if not np.all(keep):
        left_out["zero-area triangles"] = int(np.sum(~keep))
    face = face[keep]
    corner = corner[keep]
    triangles = triangles[keep]
    normals, sources = corner_normals(triangles, corner_normal[corner], smoothed[corner],
                                      smooth[corner], normals_read)
    uv_index = corner_uv[corner]                                          # (t, 3)
    has_uv = np.all(uv_index >= 0, axis=1)
    uv = np.zeros(uv_index.shape + (2,))
    uv[has_uv] = uv_read[uv_index[has_uv]]
    return ObjMesh(triangles, normals, uv, has_uv, material[face], group[face], line[face],
                   tuple(materials), tuple(groups), tuple(mtllibs), sources, dict(left_out))


def nondegenerate(triangles):
    """(t,) bool: the triangle's area is above 1e-12 of its longest edge squared."""
    edge = np.max(np.linalg.norm(triangles - np.roll(triangles, 1, axis=1), axis=2), axis=1)
    return triangle_areas(triangles) > 1e-12 * edge * edge


def smoothing_normals(vertex, smoothing, face_vector):
    """Each corner's normal in its smoothing group: the sum of the vector areas of the
    group's faces that share its vertex, made unit length.

    Parameters
    ----------
    vertex : (C,) int, the vertex of each corner of every face
    smoothing : (C,) int, the smoothing group of the corner's face (0: none)
    face_vector : (C,) float64, the vector area of the corner's face

    Returns
    -------
    (normal (C, 3), usable (C,) bool): usable where the corner is in a group and the sum
    is not zero (faces that cancel leave the corner flat).
    """
    normal = np.zeros((len(vertex), 3))
    usable = np.zeros(len(vertex), dtype=bool)
    grouped = smoothing > 0
    if np.any(grouped):
        key = vertex[grouped].astype(np.int64) * (int(smoothing.max()) + 1) + smoothing[grouped]
        unique, inverse = np.unique(key, return_inverse=True)
        summed = np.zeros((len(unique), 3))
        np.add.at(summed, inverse, face_vector[grouped])
        length = np.linalg.norm(summed, axis=1)
        nonzero = length > 1e-12 * np.max(length)
        normal[grouped] = (summed / np.where(nonzero, length, 1.0)[:, None])[inverse]
        usable[grouped] = nonzero[inverse]
    return normal, usable


def corner_normals(triangles, normal_index, smoothed, smooth, normals_read):
    """(t, 3, 3) unit shading normals, each corner's ``vn``, else its smoothing group's
    normal, else the triangle's own (flat); and how many corners took each.

    ``normal_index`` (t, 3) indexes ``normals_read`` (-1: the corner has no vn; a zero
    vn is no direction either); ``smoothed`` (t, 3, 3) and ``smooth`` (t, 3) are
    :func:`smoothing_normals` at the triangles' corners.
    """
    normals = np.repeat(face_normals(triangles)[:, None, :], 3, axis=1)
    sources = np.full(normal_index.shape, "flat", dtype=object)
    normals[smooth] = smoothed[smooth]
    sources[smooth] = "smoothing"
    given = normal_index >= 0
    vn = normals_read[np.where(given, normal_index, 0)] if len(normals_read) else normals
    length = np.linalg.norm(vn, axis=2)
    given &= length > 0
    normals[given] = vn[given] / length[given][:, None]
    sources[given] = "vn"
    return normals, dict(Counter(sources.ravel().tolist()))
