"""Sampling: directions and points, each with its pdf.

Every sampler here is a pure function of uniform numbers ``u`` in [0, 1), so it can be
checked on known points and by a chi-square test; each comes with its pdf and, where one
exists, its inverse (pbrt's triple: ``SampleCosineHemisphere``, ``CosineHemispherePDF``,
``InvertCosineHemisphereSample``). The functions that draw random numbers take a
``numpy.random.Generator`` and only pass its draws to a sampler.

Directions about a normal are built in a local frame where the normal is +z; the
function :func:`to_world` turns them into world space.
"""

import numpy as np


# Cosine-weighted hemisphere: p(w) = cos(theta) / pi

def sample_cosine_hemisphere(u):
    """Directions on the +z hemisphere with density cos(theta)/pi (Malley's method).

    A uniform point on the unit disc, lifted to the hemisphere:
    ``r = sqrt(u1)``, ``phi = 2 pi u2``, ``w = (r cos phi, r sin phi, sqrt(1 - r^2))``.
    The sine is ``sqrt(1 - cos^2 phi)``, negative where u2 > 1/2: a square root costs a
    tenth of a sine, and it is good to 1e-8 where the sine is nearest zero.

    Parameters
    ----------
    u : (n, 2) float64 in [0, 1)

    Returns
    -------
    direction : (n, 3) float64, unit vectors with z >= 0
    """
    r = np.sqrt(u[:, 0])
    cos_phi = np.cos((2.0 * np.pi) * u[:, 1])
    sin_phi = np.copysign(np.sqrt(np.maximum(0.0, 1.0 - cos_phi * cos_phi)), 0.5 - u[:, 1])
    direction = np.empty((len(u), 3))
    np.multiply(r, cos_phi, out=direction[:, 0])
    np.multiply(r, sin_phi, out=direction[:, 1])
    np.sqrt(np.maximum(0.0, 1.0 - u[:, 0]), out=direction[:, 2])
    return direction


def cosine_hemisphere_pdf(cos_theta):
    """Solid-angle density of :func:`sample_cosine_hemisphere`: cos(theta)/pi, 0 below."""
    return np.maximum(cos_theta, 0.0) / np.pi


def invert_cosine_hemisphere_sample(direction):
    """The ``u`` that :func:`sample_cosine_hemisphere` maps to ``direction`` (n, 3)."""
    u1 = direction[:, 0] ** 2 + direction[:, 1] ** 2
    u2 = np.mod(np.arctan2(direction[:, 1], direction[:, 0]), 2.0 * np.pi) / (2.0 * np.pi)
    return np.stack([u1, u2], axis=1)


# Uniform sphere: p(w) = 1 / (4 pi)

def sample_uniform_sphere(u):
    """Directions uniform on the unit sphere: ``z = 1 - 2 u1``, ``phi = 2 pi u2``.

    Parameters
    ----------
    u : (n, 2) float64 in [0, 1)

    Returns
    -------
    direction : (n, 3) float64, unit vectors
    """
    z = 1.0 - 2.0 * u[:, 0]
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = 2.0 * np.pi * u[:, 1]
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def uniform_sphere_pdf(n):
    """Solid-angle density of :func:`sample_uniform_sphere`: 1/(4 pi), for n directions."""
    return np.full(n, 1.0 / (4.0 * np.pi))


def invert_uniform_sphere_sample(direction):
    """The ``u`` that :func:`sample_uniform_sphere` maps to ``direction`` (n, 3)."""
    u1 = (1.0 - direction[:, 2]) / 2.0
    u2 = np.mod(np.arctan2(direction[:, 1], direction[:, 0]), 2.0 * np.pi) / (2.0 * np.pi)
    return np.stack([u1, u2], axis=1)


# Uniform cone about +z: p(w) = 1 / (2 pi (1 - cos theta_max))

def sample_uniform_cone(u, cos_theta_max):
    """Directions uniform in the cone of half-angle theta_max about +z.

    ``cos theta = 1 - u1 (1 - cos theta_max)``, ``phi = 2 pi u2``.

    Parameters
    ----------
    u : (n, 2) float64 in [0, 1)
    cos_theta_max : float or (n,) float64

    Returns
    -------
    direction : (n, 3) float64, unit vectors
    """
    cos_theta = 1.0 - u[:, 0] * (1.0 - cos_theta_max)
    sin_theta = np.sqrt(np.maximum(0.0, 1.0 - cos_theta * cos_theta))
    phi = 2.0 * np.pi * u[:, 1]
    return np.stack([sin_theta * np.cos(phi), sin_theta * np.sin(phi), cos_theta], axis=1)


def uniform_cone_pdf(cos_theta_max):
    """Solid-angle density of :func:`sample_uniform_cone`: 1 / (2 pi (1 - cos theta_max))."""
    return 1.0 / (2.0 * np.pi * (1.0 - np.asarray(cos_theta_max, dtype=np.float64)))


# Uniform points on a triangle and on the square [-1, 1]^2

def sample_triangle_barycentric(u):
    """Barycentric coordinates (b0, b1, b2) uniform over a triangle's area.

    The square-root map: ``b0 = 1 - sqrt(u1)``, ``b1 = u2 sqrt(u1)``, ``b2 = 1 - b0 - b1``.

    Parameters
    ----------
    u : (n, 2) float64 in [0, 1)

    Returns
    -------
    barycentric : (n, 3) float64, rows sum to 1
    """
    s = np.sqrt(u[:, 0])
    barycentric = np.empty((len(u), 3))
    np.subtract(1.0, s, out=barycentric[:, 0])
    np.multiply(u[:, 1], s, out=barycentric[:, 1])
    np.subtract(s, barycentric[:, 1], out=barycentric[:, 2])      # 1 - b0 - b1 = s - b1
    return barycentric


def sample_square(u):
    """Points uniform on the square [-1, 1]^2 (the rectangle shape before placing), pdf 1/4."""
    return 2.0 * u - 1.0


# Frames: local (normal = +z) to world

def orthonormal_basis(normal):
    """Two unit tangents (t, b) with (t, b, normal) right-handed, for unit normals (n, 3).

    Duff et al. 2017, "Building an orthonormal basis, revisited": no branch and no
    division by zero; ``sign = copysign(1, normal_z)``, so the frame flips where the
    normal crosses the plane z = 0 (-0.0 counting as below it).
    """
    x = normal[:, 0]
    y = normal[:, 1]
    z = normal[:, 2]
    sign = np.copysign(1.0, z)
    a = -1.0 / (sign + z)
    b = x * y * a
    tangent = np.stack([1.0 + sign * x * x * a, sign * b, -sign * x], axis=1)
    bitangent = np.stack([b, sign + y * y * a, -y], axis=1)
    return tangent, bitangent


def to_world(local, normal):
    """Turn local directions (n, 3), +z being the normal, into world space about ``normal``.

    ``w = l_x t + l_y b + l_z n`` in the frame of :func:`orthonormal_basis`, written out
    component by component (the same numbers, without building the (n, 3) tangents).
    """
    x = normal[:, 0]
    y = normal[:, 1]
    z = normal[:, 2]
    lx = local[:, 0]
    ly = local[:, 1]
    lz = local[:, 2]
    sign = np.copysign(1.0, z)
    a = -1.0 / (sign + z)
    b = x * y * a
    sx = sign * x
    world = np.empty((len(normal), 3))
    world[:, 0] = lx * (1.0 + sx * x * a) + ly * b + lz * x
    world[:, 1] = lx * (sign * b) + ly * (sign + y * y * a) + lz * y
    world[:, 2] = lz * z - lx * sx - ly * y
    return world


def cosine_directions(normal, *, rng):
    """Cosine-weighted directions about unit normals (n, 3), drawn from ``rng``."""
    return to_world(sample_cosine_hemisphere(rng.random((len(normal), 2))), normal)


def diffuse_bounce(normal, geometric, u):
    """The diffuse bounce: cosine-weighted directions about the shading normal, kept
    above the surface.

    ``w = to_world(sample_cosine_hemisphere(u), n_s)``. With smooth (interpolated)
    normals a few such directions fall below the geometric surface; they are mirrored
    back across its tangent plane, ``w - 2 (w . n_g) n_g``. The photon pass, final
    gathering and the path tracer all bounce diffusely through this one function.

    Parameters
    ----------
    normal : (n, 3) float64, unit shading normals on the side the bounce leaves to
    geometric : (n, 3) float64, unit geometric normals on the same side
    u : (n, 2) float64 in [0, 1), the cosine sampler's uniform numbers

    Returns
    -------
    (n, 3) float64, unit directions with ``w . n_g >= 0``
    """
    direction = to_world(sample_cosine_hemisphere(u), normal)
    below = np.flatnonzero(dot(direction, geometric) < 0.0)
    if len(below):
        g = take(geometric, below)
        direction[below] -= (2.0 * dot(take(direction, below), g))[:, None] * g
    return direction


def normalize(v):
    """Unit vectors along the rows of ``v`` (n, 3); zero rows stay zero."""
    length = np.sqrt(np.einsum("ij,ij->i", v, v))
    return v / np.where(length > 0.0, length, 1.0)[:, None]


def dot(a, b):
    """Row-wise dot product of two (n, 3) arrays."""
    return np.einsum("ij,ij->i", a, b)


def channel_max(colour):
    """The largest of the three channels of each row of ``colour`` (n, 3).

    Written out as two ``np.maximum`` calls: NumPy's ``max(axis=1)`` over a short inner
    axis is several times slower on the hot paths.
    """
    return np.maximum(np.maximum(colour[:, 0], colour[:, 1]), colour[:, 2])


def take(array, index):
    """The rows ``index`` of ``array``: ``array[index]``, several times faster (the
    array's own ``take``, which skips the few microseconds of np.take's Python wrapper)."""
    return array.take(index, axis=0)
