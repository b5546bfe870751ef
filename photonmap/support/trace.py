"""The ray tracer both passes share: nearest hits and shadow tests for arrays of rays.

A thin wrapper over Embree (``embreex``). Rays cross to Embree as float32 and come back
as triangle indices, barycentric coordinates and distances; everything else is computed
here in float64 from the scene's own triangles, so a hit point lies on its triangle to
float64 precision: ``x = v0 + u (v1 - v0) + v (v2 - v0)``.

Rays that leave a surface start a little off it, along the geometric normal, on the side
they leave to: ``origin = x + sign(w . n_g) * epsilon * n_g`` with ``epsilon`` relative to
the scene's size (:func:`ray_epsilon`), so the same scene at 1e-3 or 1e3 units renders
the same, and a ray never hits the surface it left.

Every pass calls this for millions of rays, so it is written for speed: rows are picked
with ``np.take`` (several times faster than fancy indexing), per-triangle data is gathered
once per hit, and the shading normal is interpolated only on smooth triangles. On a scene
of flat triangles ``shading_normal`` *is* ``geometric_normal`` (one read-only array).
"""

from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from embreex import mesh_construction, rtcore_scene

from .geometry import face_normals
from .sampling import dot, normalize, take

RELATIVE_EPSILON = 1e-5   # ray offsets, as a fraction of the scene's size
CHUNK = 1 << 16           # rays per Embree call (and per thread)


@dataclass(frozen=True)
class Hits:
    """Where an array of rays first hit the scene; rows of misses hold zeros.

    Attributes
    ----------
    hit : (n,) bool, the ray hit something
    distance : (n,) float64, along the ray [m]; inf for a miss
    position : (n, 3) float64, the hit point, on its triangle
    triangle : (n,) int64, index into ``scene.triangles``; -1 for a miss
    material : (n,) int64, index into ``scene.materials``; -1 for a miss
    geometric_normal : (n, 3) float64, unit normal of the triangle, as it is wound
    shading_normal : (n, 3) float64, unit normal interpolated from the vertex normals;
        the same (read-only) array as ``geometric_normal`` where no hit is smooth
    u, v : (n,) float64, the barycentrics of the hit on its triangle (0 for a miss),
        ``position = v0 + u (v1 - v0) + v (v2 - v0)``, which a texture look-up needs;
        None where the scene has no texture (nothing reads them, so no hit keeps them)
    """

    hit: np.ndarray
    distance: np.ndarray
    position: np.ndarray
    triangle: np.ndarray
    material: np.ndarray
    geometric_normal: np.ndarray
    shading_normal: np.ndarray
    u: np.ndarray
    v: np.ndarray

    def __len__(self):
        return len(self.hit)

    def facing(self, arriving):
        """The shading and geometric normals, (n, 3) each, turned by the facet's normal to
        the side rays arriving along ``arriving`` (n, 3) came from; one (read-only) array
        where no hit is smooth."""
        behind = np.flatnonzero(dot(arriving, self.geometric_normal) > 0.0)
        geometric = self.geometric_normal.copy()
        geometric[behind] *= -1.0              # in place: few rows, no (n, 3) product
        if self.shading_normal is self.geometric_normal:
            geometric.flags.writeable = False
            return geometric, geometric
        shading = self.shading_normal.copy()
        shading[behind] *= -1.0
        return shading, geometric

    def select(self, mask):
        """The hits of the rows ``mask`` picks (a boolean mask or an index array)."""
        index = np.flatnonzero(mask) if np.asarray(mask).dtype == bool else mask
        geometric = take(self.geometric_normal, index)
        if self.shading_normal is self.geometric_normal:
            geometric.flags.writeable = False
            shading = geometric
        else:
            shading = take(self.shading_normal, index)
        if self.u is None:
            u = None
            v = None
        else:
            u = np.take(self.u, index)
            v = np.take(self.v, index)
        return Hits(np.take(self.hit, index), np.take(self.distance, index),
                    take(self.position, index), np.take(self.triangle, index),
                    np.take(self.material, index), geometric, shading, u, v)


def ray_epsilon(scene):
    """The ray offset for ``scene``: RELATIVE_EPSILON times its size [m]."""
    return RELATIVE_EPSILON * scene.extent


def offset_origin(position, geometric_normal, direction, epsilon):
    """Start points for rays leaving a surface: moved by epsilon to the side they leave to.

    ``origin = x + sign(w . n_g) * epsilon * n_g`` for (n, 3) arrays.
    """
    step = np.where(dot(direction, geometric_normal) >= 0.0, epsilon, -epsilon)
    return position + step[:, None] * geometric_normal


class RayTracer:
    """Embree over one scene's triangles.

    Parameters
    ----------
    scene : Scene
    workers : int, threads over ray chunks (Embree releases the GIL); results do not
        depend on it.
    """

    def __init__(self, scene, workers=2):
        self.scene = scene
        self.workers = max(1, int(workers))
        self.epsilon = ray_epsilon(scene)
        self.triangles = scene.triangles                          # (m, 3, 3) float64
        self.geometric_normal = face_normals(scene.triangles)    # (m, 3)
        self.vertex_normals = scene.vertex_normals               # (m, 3, 3)
        # The hit point's frame: v0 and the edges v1 - v0, v2 - v0 of each triangle
        self.corner = np.ascontiguousarray(scene.triangles[:, 0])              # (m, 3)
        self.edge1 = scene.triangles[:, 1] - scene.triangles[:, 0]             # (m, 3)
        self.edge2 = scene.triangles[:, 2] - scene.triangles[:, 0]             # (m, 3)
        self.material = np.asarray(scene.triangle_material, dtype=np.int64)   # (m,)
        # Flat triangles (every vertex normal is the face normal) need no interpolation
        self.smooth = ~np.all(np.isclose(
            np.einsum("mvj,mj->mv", scene.vertex_normals, self.geometric_normal), 1.0,
            rtol=0.0, atol=1e-9), axis=1)                         # (m,) bool
        self.any_smooth = bool(self.smooth.any())
        # Hits keep their barycentrics where a texture is looked up with them
        self.textured = scene.textured is not None
        self.embree = rtcore_scene.EmbreeScene()
        mesh_construction.TriangleMesh(self.embree, scene.triangles.astype(np.float32))

    # Embree calls, a chunk of rays at a time, spread over threads

    def _run(self, origin, direction, distance, query):
        """Embree's answers for each chunk of CHUNK rays, in order (a list)."""
        def one_chunk(start):
            stop = start + CHUNK
            o = np.ascontiguousarray(origin[start:stop], dtype=np.float32)
            d = np.ascontiguousarray(direction[start:stop], dtype=np.float32)
            t = None if distance is None else np.ascontiguousarray(distance[start:stop],
                                                                   dtype=np.float32)
            if query == "OCCLUDED":
                return self.embree.run(o, d, dists=t, query="OCCLUDED")
            return self.embree.run(o, d, dists=t, output=1)

        starts = range(0, len(origin), CHUNK)
        if self.workers > 1 and len(origin) > CHUNK:
            with ThreadPoolExecutor(self.workers) as pool:
                return list(pool.map(one_chunk, starts))
        return [one_chunk(start) for start in starts]

    def intersect(self, origin, direction):
        """The nearest hit of each ray (origin, direction: (n, 3) float64) as :class:`Hits`."""
        return self._hits(*self.nearest_triangles(origin, direction))

    def nearest_triangles(self, origin, direction):
        """Embree's answer alone: the triangle each ray meets first, and where on it.

        For passes that need no more than that (final gathering reads irradiance off the
        hit triangle); :meth:`hits_on_triangles` makes :class:`Hits` of any rows of it.

        Parameters
        ----------
        origin, direction : (n, 3) float64

        Returns
        -------
        triangle : (n,) int32, index into ``scene.triangles``; -1 for a miss
        u, v : (n,) float32, barycentrics: ``x = v0 + u (v1 - v0) + v (v2 - v0)``
        distance : (n,) float32, along the ray [m]; inf for a miss
        """
        if len(origin) == 0:
            return (np.zeros(0, np.int32), np.zeros(0, np.float32), np.zeros(0, np.float32),
                    np.zeros(0, np.float32))
        parts = self._run(origin, direction, None, "INTERSECT")

        def joined(name):
            return parts[0][name] if len(parts) == 1 else np.concatenate(
                [p[name] for p in parts])
        return joined("primID"), joined("u"), joined("v"), joined("tfar")

    def hits_on_triangles(self, triangle, u, v, distance):
        """:class:`Hits` from :meth:`nearest_triangles`' four (n,) arrays (or rows of them)."""
        return self._hits(triangle, u, v, distance)

    def _hits(self, triangle, u, v, distance):
        """:class:`Hits` from Embree's triangle (-1 for a miss), barycentrics u, v and
        distance (n,) arrays, of any numeric dtype."""
        hit = triangle >= 0
        miss = np.flatnonzero(~hit)
        # (n,) -1 for a miss: its rows read the last triangle and are zeroed below
        index = triangle.astype(np.int64)
        u = u.astype(np.float64)
        v = v.astype(np.float64)
        if len(miss):
            u[miss] = 0.0                  # Embree's own for a miss, from any caller
            v[miss] = 0.0
        # The hit point from its barycentrics: x = v0 + u e1 + v e2
        position = take(self.corner, index)             # (n, 3)
        edge = take(self.edge1, index)
        edge *= u[:, None]
        position += edge
        edge = take(self.edge2, index)
        edge *= v[:, None]
        position += edge
        geometric = take(self.geometric_normal, index)
        shading = self._shading_normal(index, u, v, geometric, hit)
        material = np.take(self.material, index)
        if len(miss):
            position[miss] = 0.0
            geometric[miss] = 0.0
            if shading is not geometric:
                shading[miss] = 0.0
            material[miss] = -1
        distance = distance.astype(np.float64)
        distance[miss] = np.inf
        if shading is geometric:
            geometric.flags.writeable = False
        if not self.textured:
            u = None                       # nothing reads them: no hit keeps them
            v = None
        return Hits(hit, distance, position, index, material, geometric, shading, u, v)

    def _shading_normal(self, index, u, v, geometric, hit):
        """The interpolated vertex normals of the smooth hits; ``geometric`` itself if none.

        A shading normal on the other side of the surface (or zero) falls back to n_g.
        """
        if not self.any_smooth:
            return geometric
        smooth = np.flatnonzero(np.take(self.smooth, index) & hit)
        if len(smooth) == 0:
            return geometric
        shading = geometric.copy()
        normals = take(self.vertex_normals, np.take(index, smooth))      # (s, 3, 3)
        us = np.take(u, smooth)[:, None]
        vs = np.take(v, smooth)[:, None]
        interpolated = normalize((1.0 - us - vs) * normals[:, 0] + us * normals[:, 1]
                                 + vs * normals[:, 2])
        keep = dot(interpolated, take(geometric, smooth)) > 0.0
        shading[smooth[keep]] = interpolated[keep]
        return shading

    def occluded(self, origin, target):
        """True where the segment origin -> target (both (n, 3)) is blocked.

        The segment stops short of the target by the ray epsilon, so a light sampled on
        a surface does not block its own shadow ray.
        """
        if len(origin) == 0:
            return np.zeros(0, dtype=bool)
        to_target = target - origin
        length = np.sqrt(dot(to_target, to_target))
        direction = to_target / np.where(length > 0, length, 1.0)[:, None]
        distance = np.maximum(length - self.epsilon, 0.0)
        parts = self._run(origin, direction, distance, "OCCLUDED")
        blocked = (parts[0] if len(parts) == 1 else np.concatenate(parts)) != -1
        return blocked & (length > self.epsilon)

    def leave(self, hits, direction):
        """Ray origins for rays leaving the hit points ``hits`` towards ``direction``."""
        return offset_origin(hits.position, hits.geometric_normal, direction, self.epsilon)
