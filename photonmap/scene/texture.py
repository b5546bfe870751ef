"""Textures, beyond the lecture: a surface's diffuse reflectance read from an image.

The slides give each surface one diffuse reflectance rho_d. A textured surface takes it
from an image instead, at the point's texture coordinates (u, v):

    rho_d(x) = K_d * T(u(x), v(x))

with ``K_d`` the material's own reflectance (MTL's ``Kd``, a TOML material's ``diffuse``)
and ``T`` the image (MTL's ``map_Kd``, a TOML material's ``texture``), as the MTL
specification has it: "the map_Kd value is multiplied by the Kd value".

- **Decoding.** PNG and JPEG files hold sRGB-encoded values c (the byte over 255); a
  reflectance is linear, so every texel is decoded once, when the file is read, by the
  sRGB curve (IEC 61966-2-1): ``c / 12.92`` for c <= 0.04045, ``((c + 0.055) / 1.055)^2.4``
  above. Mitsuba 3 reads an 8-bit bitmap the same way.
- **Where a point falls.** On a triangle hit at barycentrics (b1, b2) (Embree's u and v:
  ``x = v0 + b1 (v1 - v0) + b2 (v2 - v0)``), the texture coordinates are interpolated
  from the corners' own: ``uv = (1 - b1 - b2) uv0 + b1 uv1 + b2 uv2``.
- **The look-up.** An image W texels wide and H high, row 0 at its top, has the centre
  of texel (column i, row j) at ``u = (i + 1/2) / W``, ``v = 1 - (j + 1/2) / H``: v runs
  up the image, as OBJ's ``vt`` do. T is bilinear between the four texel centres around
  (u, v), and the image repeats (wraps around) beyond [0, 1]: u and u + 1 read the same.
  This is Mitsuba 3's ``bitmap`` texture at its defaults (``filter_type = bilinear``,
  ``wrap_mode = repeat``; its OBJ reader turns v into 1 - v, its rows run down) and
  pbrt's image texture at its defaults.

Every pass reads rho_d at a hit from :func:`diffuse_reflectance` (photons' roulette and
survivor power, direct light, the radiance estimates, final gathering, the path
tracer), so an untextured material costs what it did: a table look-up by material.
"""

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..support.sampling import take

SRGB_MODES = ("1", "L", "LA", "P", "PA", "RGB", "RGBA", "RGBX", "CMYK", "YCbCr")
WIDE_MODES = ("I;16", "I;16L", "I;16B", "I")     # 16-bit grey (PNG)


class TextureError(ValueError):
    """A texture file that cannot be read; the message is the reason, in a line."""


@dataclass(frozen=True, eq=False)
class Texture:
    """An image as a table of linear values.

    Attributes
    ----------
    file : Path, the image file it was read from
    texels : (H, W, 3) float32, linear values in [0, 1], row 0 at the image's top
    srgb : bool, the file's values were decoded from sRGB (colour maps); False: read as
        they are (maps of numbers, such as MTL's ``map_Ns``)
    """

    file: Path
    texels: np.ndarray
    srgb: bool = True

    @property
    def width(self):
        return self.texels.shape[1]

    @property
    def height(self):
        return self.texels.shape[0]

    def describe(self):
        """``64x32 texels, sRGB``: its size and how its values were read."""
        return f"{self.width}x{self.height} texels, {'sRGB' if self.srgb else 'raw'}"

    def lookup(self, uv):
        """T at texture coordinates ``uv`` (n, 2) float64: (n, 3) float64, bilinear
        between the four nearest texel centres, the image repeating beyond [0, 1]."""
        height, width = self.texels.shape[:2]
        # Wrap first (u - floor(u) in [0, 1)), so any finite coordinate gives a texel
        u = uv[:, 0] - np.floor(uv[:, 0])
        v = uv[:, 1] - np.floor(uv[:, 1])
        # Texel units: the centre of column i is at x = i, of row j at y = j
        x = u * width - 0.5
        y = (1.0 - v) * height - 0.5
        column = np.floor(x)
        row = np.floor(y)
        across = (x - column)[:, None]                     # (n, 1) weight of column + 1
        down = (y - row)[:, None]                          # (n, 1) weight of row + 1
        left = np.mod(column.astype(np.int64), width)
        right = np.mod(left + 1, width)
        top = np.mod(row.astype(np.int64), height)
        bottom = np.mod(top + 1, height)
        flat = self.texels.reshape(-1, 3)
        upper = (1.0 - across) * take(flat, top * width + left) + across * take(
            flat, top * width + right)
        lower = (1.0 - across) * take(flat, bottom * width + left) + across * take(
            flat, bottom * width + right)
        return (1.0 - down) * upper + down * lower


def srgb_to_linear(encoded):
    """The inverse of the sRGB transfer curve, for values in [0, 1] (IEC 61966-2-1)."""
    c = np.asarray(encoded, dtype=np.float64)
    return np.where(c <= 0.04045, c / 12.92, np.power((c + 0.055) / 1.055, 2.4))


def read_texture(file, srgb=True):
    """A :class:`Texture` from an image file Pillow reads (PNG, JPEG, ...).

    8-bit images (grey, palette, RGB, with or without alpha) and 16-bit grey PNGs are
    read; grey fills the three channels, alpha is left out. ``srgb``: decode from sRGB
    (colour maps) or take the values as they are.

    Raises
    ------
    TextureError
        the file is missing, is not an image Pillow reads, or holds a kind of pixel
        not read here; the message says which.
    """
    from PIL import Image

    file = Path(file)
    if not file.is_file():
        raise TextureError(f"texture file not found: {file}")
    try:
        with Image.open(file) as image:
            image.load()
            mode = image.mode
            pixels = np.asarray(image.convert("RGB") if mode in SRGB_MODES else image)
    except (OSError, ValueError, Image.DecompressionBombError) as error:
        raise TextureError(f"{file}: not an image Pillow reads ({error})") from None
    if mode in SRGB_MODES:
        values = pixels.astype(np.float64) / 255.0                     # (H, W, 3)
    elif mode in WIDE_MODES:
        grey = np.clip(pixels.astype(np.float64) / 65535.0, 0.0, 1.0)  # (H, W)
        values = np.repeat(grey[:, :, None], 3, axis=2)
    else:
        raise TextureError(f"{file}: pixels of mode {mode} are not read (8-bit images "
                           "and 16-bit grey PNGs are)")
    linear = srgb_to_linear(values) if srgb else values
    return Texture(file, np.ascontiguousarray(linear, dtype=np.float32), srgb)


def texture_coordinates(corner_uv, triangle, u, v):
    """(n, 2) float64 texture coordinates of points on triangles: ``corner_uv`` (m, 3, 2)
    the corners' (u, v), ``triangle`` (n,) int, ``u, v`` (n,) the barycentrics."""
    corners = take(corner_uv, triangle)                            # (n, 3, 2)
    b1 = np.asarray(u, dtype=np.float64)[:, None]
    b2 = np.asarray(v, dtype=np.float64)[:, None]
    return (1.0 - b1 - b2) * corners[:, 0] + b1 * corners[:, 1] + b2 * corners[:, 2]


# The diffuse reflectance at hits: the one place every pass reads it

def diffuse_reflectance(scene, hits, material, rows=None):
    """rho_d at hits: ``Kd`` of their material, times ``T(u, v)`` where the triangle hit
    is textured. (n, 3) float64, a new array.

    Parameters
    ----------
    scene : Scene
    hits : support.trace.Hits, with their triangles and barycentrics (a miss, triangle
        -1, takes its material's Kd)
    material : (n,) int, the material of each (of each of the ``rows``)
    rows : (n,) int or None, the rows of ``hits`` to take (None: all of them)
    """
    reflectance = take(scene.diffuse, material)
    if scene.textured is None:
        return reflectance               # no texture: the table alone, nothing more to do
    if rows is None:
        return apply_textures(scene, reflectance, hits.triangle, hits.u, hits.v)
    return apply_textures(scene, reflectance, np.take(hits.triangle, rows),
                          np.take(hits.u, rows), np.take(hits.v, rows))


def apply_textures(scene, values, triangle, u, v):
    """``values`` (n, 3) times T(u, v) in place, at the rows whose triangle (n,) int is
    textured (-1, a miss, is not); u, v (n,) the barycentrics. Returns ``values``.

    Final gathering stores ``(Kd / pi) E`` on its texels and applies the texture where a
    gather ray lands with this; :func:`diffuse_reflectance` applies it to ``Kd``.
    """
    if scene.textured is None:
        return values
    rows = np.flatnonzero((triangle >= 0) & np.take(scene.textured, np.maximum(triangle, 0)))
    if len(rows) == 0:
        return values
    hit = np.take(triangle, rows)
    uv = texture_coordinates(scene.texture_uv, hit, np.take(u, rows), np.take(v, rows))
    material = np.take(scene.triangle_material, hit)
    for index in np.unique(material):                   # a loop over textured materials
        mine = np.flatnonzero(material == index)
        values[rows[mine]] *= scene.materials[index].texture.lookup(take(uv, mine))
    return values
