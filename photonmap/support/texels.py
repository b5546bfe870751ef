"""Texels: a barycentric grid of s^2 small triangles on each triangle of a scene.

Final gathering (:mod:`photonmap.finalgather`) keeps its precomputed irradiance in them.
A point ``x = v0 + u (v1 - v0) + v (v2 - v0)`` on a triangle, given by the barycentrics
(u, v) that Embree returns with every hit, falls in exactly one texel, found by
arithmetic alone (:func:`texel_index`), and the s^2 texels of a triangle have the same
area, 1/s^2 of the triangle's.
"""

from dataclasses import dataclass

import numpy as np

from .geometry import triangle_areas
from .sampling import take


def texel_index(subdivisions, u, v):
    """Which of its triangle's s^2 texels the barycentrics (u, v) fall in.

    The grid cuts each edge into s parts: ``x = s u``, ``y = s v``; cell (i, j) holds a
    "lower" texel (below the line x + y = i + j + 1) and, except on the last diagonal,
    an "upper" one. Row j holds 2 (s - j) - 1 texels, so texel (i, j, upper) is number
    ``j (2 s - j) + 2 i + upper``, from 0 to s^2 - 1.

    Parameters
    ----------
    subdivisions : (n,) int64, s >= 1 for each point's triangle
    u, v : (n,) float, barycentrics (``x = v0 + u (v1 - v0) + v (v2 - v0)``)

    Returns
    -------
    (n,) int64, the texel within its triangle
    """
    x = u * subdivisions                                 # (n,) float64
    y = v * subdivisions
    j = np.clip(np.floor(y), 0, subdivisions - 1)
    i = np.clip(np.floor(x), 0, subdivisions - 1 - j)
    upper = ((x - i) + (y - j) > 1.0) & (i + j < subdivisions - 1)
    return (j * (2 * subdivisions - j) + 2 * i + upper).astype(np.int64)


def texel_centroids(subdivisions, local):
    """The barycentrics (u, v) of the centroids of texels ``local`` (the inverse of
    :func:`texel_index`): (n,) int64 subdivisions and texel numbers -> two (n,) float64."""
    s = subdivisions.astype(np.float64)
    # Row j is the largest with j (2 s - j) <= local: j = floor(s - sqrt(s^2 - local))
    j = np.floor(s - np.sqrt(s * s - local)).astype(np.int64)
    j = np.where(j * (2 * subdivisions - j) > local, j - 1, j)              # rounding
    j = np.where((j + 1) * (2 * subdivisions - j - 1) <= local, j + 1, j)
    rest = local - j * (2 * subdivisions - j)
    third = np.where(rest % 2 == 1, 2.0 / 3.0, 1.0 / 3.0)
    return (rest // 2 + third) / s, (j + third) / s


@dataclass(frozen=True)
class TexelGrid:
    """Where the texels are: s^2 on each diffuse triangle, and one blank texel.

    Attributes
    ----------
    subdivisions : (m + 1,) int64, s: triangle t is cut into s^2 texels; 1 on triangles
        without texels (not diffuse) and at entry m, which stands for rays that miss
    first : (m + 1,) int64, the number of triangle t's first texel; the blank texel T for
        the triangles without texels and for entry m
    owner : (T,) int64, the triangle of each texel
    area : (T,) float64, each texel's area [m^2]
    """

    subdivisions: np.ndarray
    first: np.ndarray
    owner: np.ndarray
    area: np.ndarray

    def __len__(self):
        return len(self.owner)

    @staticmethod
    def for_photons(scene, photons_on_triangle, k):
        """s so that a texel holds about ``k`` photons: ``max(1, round(sqrt(n_t / k)))``
        on each diffuse triangle, from the photons n_t (m,) that landed on it."""
        diffuse = scene.is_diffuse[scene.triangle_material]                   # (m,)
        cuts = np.maximum(1, np.round(np.sqrt(photons_on_triangle / max(k, 1))))
        cuts = np.where(diffuse, cuts, 1).astype(np.int64)
        count = np.where(diffuse, cuts**2, 0)                                 # texels
        first = np.concatenate([[0], np.cumsum(count)]).astype(np.int64)      # (m + 1,)
        first[:-1][~diffuse] = first[-1]                                      # the blank
        owner = np.repeat(np.arange(len(count)), count)
        area = triangle_areas(scene.triangles)[owner] / cuts[owner]**2
        return TexelGrid(np.append(cuts, 1), first, owner, area)

    def texel(self, triangle, u, v):
        """The texel each of n points falls in: triangle (n,) int, -1 for none, and its
        barycentrics u, v. Returns (n,) int64; T (the blank) for misses and for triangles
        without texels."""
        row = np.where(triangle >= 0, triangle, len(self.subdivisions) - 1)
        return take(self.first, row) + texel_index(take(self.subdivisions, row), u, v)

    def centroids(self, scene):
        """The centre of each texel (T, 3) [m], on its triangle."""
        u, v = texel_centroids(self.subdivisions[self.owner],
                               np.arange(len(self)) - self.first[self.owner])
        corner = scene.triangles[self.owner]                                  # (T, 3, 3)
        return (corner[:, 0] + u[:, None] * (corner[:, 1] - corner[:, 0])
                + v[:, None] * (corner[:, 2] - corner[:, 0]))
