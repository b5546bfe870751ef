"""Triangle geometry: unit normals from the winding, areas, and a normal turned to a ray."""

import numpy as np

from .sampling import dot


def face_normals(triangles):
    """Unit geometric normals (t, 3) from the winding: (v1 - v0) x (v2 - v0)."""
    cross = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    length = np.linalg.norm(cross, axis=1, keepdims=True)
    return cross / np.where(length > 0, length, 1.0)


def triangle_areas(triangles):
    cross = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    return 0.5 * np.linalg.norm(cross, axis=1)


def facing(normal, direction):
    """The normal flipped to the side ``direction`` comes from: dot(direction, n) <= 0."""
    return np.where((dot(direction, normal) > 0.0)[:, None], -normal, normal)
