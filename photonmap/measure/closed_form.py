"""Exact answers: the scenes whose light is known in closed form.

Error against run time needs something to measure the error against. These scenes have
an answer on paper, so a method's error on them is its error, not the reference's:

- ``furnace``: a point light of intensity I at the centre of a diffuse sphere of radius R
  and reflectance rho. Every bounce spreads the light uniformly again, so the irradiance
  is ``E = I / R^2 * (1 + rho + rho^2 + ...)`` and the radiance everywhere is

      L = rho I / (pi R^2 (1 - rho))                           (:func:`furnace_radiance`)

  The scene's sphere is a tessellated icosphere; :func:`furnace_bounds` gives the interval
  the exact answer for that polyhedron lies in.
- ``plane-point``: a diffuse plane under a point light, ``E = I cos(theta) / d^2``
  (:func:`point_light_irradiance`). On a textured plane (``tests/data/plane-texture.toml``)
  the reflectance is the texture's at each point: ``L = rho(u, v) E / pi``.
- ``plane-square``: a diffuse plane under a square light of radiance L, irradiance by
  Lambert's formula for polygons, ``E = (L / 2) sum_i Theta_i (n . Gamma_i)``
  (:func:`polygon_irradiance`); under the centre of a square of side 1 at height 1,
  ``E = 0.752275 L``.
- ``ball-lens``: a glass sphere of index n and radius R focuses paraxial parallel light
  at ``f = n R / (2 (n - 1))`` from its centre (:func:`ball_lens_focus`). This is a
  value, not an image.

:func:`exact_image` returns the whole image a scene must render to (each pixel the mean
over its area, as the renderers' jittered samples estimate it), or None for a scene with
no closed-form image.
"""

import numpy as np

from ..render import eye_rays
from ..support.sampling import dot, normalize
from ..scene import AreaLight

PIXEL_QUADRATURE = 16     # midpoints per pixel side for the pixel means of plane images


# The furnace

def furnace_radiance(rho, intensity, radius):
    """Radiance inside a diffuse sphere with a point light at its centre.

    ``L = rho I / (pi R^2 (1 - rho))``: the first bounce gets ``E_0 = I / R^2``, and each
    further bounce a fraction rho of the one before, uniformly.

    Parameters
    ----------
    rho : float or (3,) array, diffuse reflectance in [0, 1)
    intensity : float or (3,) array, I [W/sr]
    radius : float, R [m]

    Returns
    -------
    float or (3,) array [W / (m^2 sr)]
    """
    rho = np.asarray(rho, dtype=np.float64)
    if np.any(rho >= 1.0):
        raise ValueError("the furnace has no finite answer for rho = 1")
    return rho * np.asarray(intensity, dtype=np.float64) / (np.pi * radius**2 * (1.0 - rho))


def furnace_parameters(scene):
    """(rho (3,), I (3,), R, centre (3,)) of a furnace scene: one sphere, one point light."""
    if len(scene.point_lights) != 1 or scene.area_lights or len(scene.shapes) != 1:
        raise ValueError(f"{scene.name}: a furnace has one sphere and one point light")
    light = scene.point_lights[0]
    rho = scene.diffuse[scene.shapes[0].material]
    radius = float(np.max(np.linalg.norm(scene.triangles - light.position, axis=2)))
    return rho, light.intensity, radius, light.position


def furnace_bounds(scene, samples_per_face=6):
    """The interval that the exact radiance of the tessellated furnace lies in.

    The facets of the polyhedron lie between the radii r_in (the nearest face plane) and
    R (its vertices), and the renderer shades with smooth normals n_s, so the direct
    irradiance ``E_0(x) = I (n_s . w) / d^2`` at a wall point lies between
    ``I cos_min / R^2`` and ``I / r_in^2``. A diffuse bounce inside a closed surface sends
    all its light back onto the wall, so every later bounce is a weighted average of the
    one before: ``L = (rho / pi) (E_0 + rho K E_0 + ...)`` lies between
    ``rho E_lo / (pi (1 - rho))`` and ``rho E_hi / (pi (1 - rho))``. ``cos_min`` is the
    least ``n_s . w`` found at ``samples_per_face`` points on every face (a measurement,
    not a proof; at 6 subdivisions it differs from 1 by about 1e-5).

    Returns
    -------
    low, high : (3,) float64 [W / (m^2 sr)]; the sphere's own answer lies between them
    """
    rho, intensity, radius, centre = furnace_parameters(scene)
    triangles = scene.triangles - centre                     # (m, 3, 3)
    face_normal = normalize(np.cross(triangles[:, 1] - triangles[:, 0],
                                     triangles[:, 2] - triangles[:, 0]))
    r_in = float(np.min(np.abs(dot(face_normal, triangles[:, 0]))))
    # Smooth normals against the direction to the light, at points spread over each face
    rng = np.random.default_rng(0)
    barycentric = rng.dirichlet(np.ones(3), size=samples_per_face)       # (s, 3)
    points = np.einsum("sk,mkj->msj", barycentric, triangles).reshape(-1, 3)
    normals = normalize(np.einsum("sk,mkj->msj", barycentric,
                                  scene.vertex_normals).reshape(-1, 3))
    cos_min = float(np.min(np.abs(dot(normals, normalize(points)))))
    scale = rho / (np.pi * (1.0 - rho))
    return (scale * intensity * cos_min / radius**2, scale * intensity / r_in**2)


def furnace_image(scene, width, height):
    """The furnace's image: the sphere's radiance in every pixel, (height, width, 3)."""
    rho, intensity, radius, _ = furnace_parameters(scene)
    return np.broadcast_to(furnace_radiance(rho, intensity, radius),
                           (height, width, 3)).astype(np.float64)


# Irradiance from a point light and from a polygonal light

def point_light_irradiance(position, normal, light_position, intensity):
    """``E = I cos(theta) / d^2`` at points facing a point light (no occluders).

    Parameters
    ----------
    position : (n, 3) float64, receiving points [m]
    normal : (n, 3) float64, their unit normals
    light_position : (3,) float64
    intensity : (3,) float64, I [W/sr]

    Returns
    -------
    (n, 3) float64 [W/m^2]; 0 where the light is below the surface
    """
    to_light = light_position[None, :] - position
    distance2 = dot(to_light, to_light)
    cos_theta = np.maximum(dot(normal, to_light) / np.sqrt(distance2), 0.0)
    return np.asarray(intensity)[None, :] * (cos_theta / distance2)[:, None]


def polygon_irradiance(position, normal, vertices, radiance):
    """Irradiance from a uniform diffuse polygon: Lambert's formula.

    ``E(x) = (L / 2) | sum_i Theta_i (n . Gamma_i) |``, edge i from v_i to v_{i+1},
    ``Theta_i`` the angle it subtends at x, ``Gamma_i`` the unit normal of the plane
    through x and the edge. Valid where the whole polygon is above x's tangent plane and
    x sees its emitting side (no occluders); the caller checks that.

    Parameters
    ----------
    position : (n, 3) float64, receiving points [m]
    normal : (n, 3) float64, their unit normals
    vertices : (k, 3) float64, the polygon's corners in order
    radiance : (3,) float64, L [W / (m^2 sr)]

    Returns
    -------
    (n, 3) float64 [W/m^2]
    """
    total = np.zeros(len(position))
    for i in range(len(vertices)):
        a = vertices[i][None, :] - position                       # (n, 3)
        b = vertices[(i + 1) % len(vertices)][None, :] - position
        cross = np.cross(a, b)
        sine = np.sqrt(dot(cross, cross))
        angle = np.arctan2(sine, dot(a, b))                        # Theta_i
        total += angle * dot(cross, normal) / np.where(sine > 0, sine, 1.0)
    return 0.5 * np.abs(total)[:, None] * np.asarray(radiance)[None, :]


def square_under_centre(side, height):
    """``E / L`` under the centre of a square light: 4 A / sqrt(1 + A^2) atan(A / sqrt(1 + A^2)),
    A = side / (2 height). Side 1 at height 1: 0.752275."""
    a = side / (2.0 * height)
    root = np.sqrt(1.0 + a * a)
    return 4.0 * a / root * np.arctan(a / root)


# The ball lens

def ball_lens_focus(ior, radius):
    """Where a glass sphere focuses paraxial parallel light: ``f = n R / (2 (n - 1))``,
    measured from its centre [m] (its effective focal length)."""
    return ior * radius / (2.0 * (ior - 1.0))


# Whole images

def plane_image(scene, width, height, quadrature=PIXEL_QUADRATURE):
    """The exact image of a scene whose one lit surface is the diffuse shape "floor".

    Each pixel is the mean of ``(rho / pi) E(x)`` over the pixel, by a ``quadrature`` x
    ``quadrature`` midpoint rule in the film plane (:func:`plane_radiance`).

    Returns
    -------
    (height, width, 3) float64 [W / (m^2 sr)]
    """
    return plane_radiance(scene, width, height, quadrature).mean(axis=2)


def plane_radiance(scene, width, height, quadrature=PIXEL_QUADRATURE):
    """``(rho / pi) E(x)`` at ``quadrature`` x ``quadrature`` midpoints of each pixel of a
    scene whose one lit surface is the diffuse shape "floor".

    The midpoints are spread evenly over the pixel in the film plane (the camera's
    samples are uniform there): ``E`` sums :func:`point_light_irradiance` over the point lights and
    :func:`polygon_irradiance` over the area lights' triangles. On a textured floor
    ``rho = Kd T(u, v)`` (:func:`floor_reflectance`). The scene must be built
    for it: no shape between the lights and the floor, no light in the camera's view,
    nothing but the floor for light to bounce off. This function checks only that every
    pixel sees the floor.

    Returns
    -------
    (height, width, quadrature^2, 3) float64 [W / (m^2 sr)]
    """
    floor = [shape for shape in scene.shapes if shape.name == "floor"]
    if len(floor) != 1:
        raise ValueError(f"{scene.name}: a plane scene has one shape named 'floor'")
    floor = floor[0]
    corners = scene.triangles[floor.start:floor.stop]             # (2, 3, 3)
    plane_point = corners[0, 0]
    plane_normal = normalize(np.cross(corners[0, 1] - corners[0, 0],
                                      corners[0, 2] - corners[0, 0])[None, :])[0]
    camera = scene.camera.resized(width, height)
    pixel = np.repeat(np.arange(width * height), quadrature * quadrature)
    offsets = (np.arange(quadrature) + 0.5) / quadrature
    jitter = np.stack(np.meshgrid(offsets, offsets, indexing="ij"), axis=-1).reshape(-1, 2)
    jitter = np.tile(jitter, (width * height, 1))
    origin, direction = eye_rays(camera, pixel, jitter)
    # Where each ray meets the floor's plane
    along = dot(direction, np.broadcast_to(plane_normal, direction.shape))
    if np.any(along >= 0):
        raise ValueError(f"{scene.name}: the camera sees beyond the floor's plane")
    t = dot(plane_point[None, :] - origin, np.broadcast_to(plane_normal, origin.shape)) / along
    position = origin + t[:, None] * direction
    low = corners.reshape(-1, 3).min(axis=0)
    high = corners.reshape(-1, 3).max(axis=0)
    margin = 1e-9 * scene.extent
    if np.any(position < low - margin) or np.any(position > high + margin):
        raise ValueError(f"{scene.name}: the camera sees past the floor's edges")
    normal = np.broadcast_to(plane_normal, position.shape)

    irradiance = np.zeros((len(position), 3))
    for light in scene.lights:
        if isinstance(light, AreaLight):
            for triangle in light.triangles:
                irradiance += polygon_irradiance(position, normal, triangle, light.radiance)
        else:
            irradiance += point_light_irradiance(position, normal, light.position,
                                                 light.intensity)
    radiance = floor_reflectance(scene, floor, position) / np.pi * irradiance
    return radiance.reshape(height, width, quadrature * quadrature, 3)


def floor_reflectance(scene, floor, position):
    """rho (n, 3) at points on the rectangle ``floor`` (a Shape of two triangles):
    its material's Kd, times its texture T(u, v) if it has one.

    The point x = c0 + s (c1 - c0) + t (c3 - c0) on the rectangle of corners c0, c1, c2,
    c3 (its triangles (c0, c1, c2), (c0, c2, c3)) has s and t by projection on its
    perpendicular edges, and the texture coordinates ``uv0 + s (uv1 - uv0) + t (uv3 -
    uv0)`` from its corners' (``scene.texture_uv``).
    """
    material = scene.materials[floor.material]
    rho = np.broadcast_to(material.diffuse, position.shape)
    if material.texture is None or scene.textured is None:
        return rho
    corners = np.concatenate([scene.triangles[floor.start], scene.triangles[floor.start + 1,
                                                                           2:]])  # c0..c3
    corner_uv = np.concatenate([scene.texture_uv[floor.start],
                                scene.texture_uv[floor.start + 1, 2:]])          # (4, 2)
    along_s = corners[1] - corners[0]
    along_t = corners[3] - corners[0]
    s = (position - corners[0]) @ along_s / (along_s @ along_s)
    t = (position - corners[0]) @ along_t / (along_t @ along_t)
    uv = (corner_uv[0] + s[:, None] * (corner_uv[1] - corner_uv[0])
          + t[:, None] * (corner_uv[3] - corner_uv[0]))
    return rho * material.texture.lookup(uv)


EXACT_IMAGES = {"furnace": furnace_image, "plane-point": plane_image,
                "plane-square": plane_image}


def exact_image(scene, width=None, height=None):
    """The closed-form image of ``scene`` (by its name), or None if it has none.

    Returns
    -------
    (height, width, 3) float64 [W / (m^2 sr)], or None
    """
    function = EXACT_IMAGES.get(scene.name)
    if function is None:
        return None
    return function(scene, width or scene.camera.width, height or scene.camera.height)
