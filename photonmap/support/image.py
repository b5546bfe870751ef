"""Images: tone mapping, PNG, OpenEXR, Radiance HDR and NumPy files, and error metrics.

A rendered image is linear RGB radiance, float32, shape (height, width, 3), row 0 at the
top. The PNG is that image clipped to [0, 1] and encoded with the sRGB curve
(``12.92 c`` below 0.0031308, ``1.055 c^(1/2.4) - 0.055`` above); the ``.exr`` file is
OpenEXR (32-bit float RGB, lossless ZIP compression, through the OpenEXR project's own
``openexr`` bindings), which pbrt, Mitsuba and every compositor read; the ``.hdr`` file
is Radiance's RGBE format (8-bit mantissas); the ``.npy`` file is the array itself.
"""

from pathlib import Path

import numpy as np
import OpenEXR


def check_finite(image, where="image"):
    """Refuse an image that holds NaN or Inf; no stage may let one through."""
    bad = ~np.isfinite(image)
    if np.any(bad):
        raise FloatingPointError(f"{where}: {int(bad.sum())} values are NaN or Inf")
    return image


def linear_to_srgb(linear):
    """The sRGB transfer curve of linear values clipped to [0, 1]."""
    c = np.clip(np.asarray(linear, dtype=np.float64), 0.0, 1.0)
    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1.0 / 2.4) - 0.055)


def to_png_bytes(linear, exposure=1.0):
    """(h, w, 3) linear radiance -> (h, w, 3) uint8 sRGB, scaled by ``exposure`` first."""
    return np.round(255.0 * linear_to_srgb(linear * exposure)).astype(np.uint8)


def write_png(path, linear, exposure=1.0):
    """Write a linear image as an sRGB PNG, through Pillow (which matplotlib writes its
    PNGs with; a render need not import matplotlib)."""
    from PIL import Image

    pixels = to_png_bytes(check_finite(linear, str(path)), exposure)
    Image.fromarray(pixels).save(Path(path))


def write_hdr(path, linear):
    """Write a linear image in Radiance's RGBE format (flat scanlines, no run-length)."""
    image = np.maximum(check_finite(np.asarray(linear, dtype=np.float64), str(path)), 0.0)
    height, width, _ = image.shape
    brightest = image.max(axis=2)
    mantissa, exponent = np.frexp(brightest)         # brightest = mantissa * 2^exponent
    scale = np.where(brightest > 1e-32, mantissa * 256.0 / np.where(brightest > 0,
                                                                    brightest, 1.0), 0.0)
    rgbe = np.zeros((height, width, 4), dtype=np.uint8)
    rgbe[..., :3] = np.clip(np.floor(image * scale[..., None]), 0, 255).astype(np.uint8)
    rgbe[..., 3] = np.where(brightest > 1e-32, exponent + 128, 0).astype(np.uint8)
    header = (f"#?RADIANCE\nFORMAT=32-bit_rle_rgbe\n\n-Y {height} +X {width}\n").encode()
    Path(path).write_bytes(header + rgbe.tobytes())


def read_hdr(path):
    """Read a flat (not run-length encoded) RGBE file as written by :func:`write_hdr`."""
    data = Path(path).read_bytes()
    header_end = data.index(b"\n\n") + 2
    size_end = data.index(b"\n", header_end)
    _, height, _, width = data[header_end:size_end].split()
    height = int(height)
    width = int(width)
    rgbe = np.frombuffer(data[size_end + 1:], dtype=np.uint8).reshape(height, width, 4)
    exponent = rgbe[..., 3].astype(np.int32)
    scale = np.where(exponent > 0, np.ldexp(1.0, exponent - 136), 0.0)
    return ((rgbe[..., :3] + 0.5) * scale[..., None]).astype(np.float32)


def write_exr(path, linear):
    """Write a linear image as OpenEXR: one ``RGB`` layer of 32-bit floats, ZIP-compressed
    (lossless: it reads back bit for bit)."""
    image = np.ascontiguousarray(check_finite(np.asarray(linear, dtype=np.float32), str(path)))
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    with OpenEXR.File(header, {"RGB": image}) as file:
        file.write(str(path))


def read_exr(path):
    """(height, width, 3) float32: the R, G and B channels of an OpenEXR file (any pixel
    type: half floats are widened). ValueError if it has no R, G and B."""
    with OpenEXR.File(str(path), separate_channels=True) as file:
        channels = file.channels()
        names = {name.rsplit(".", 1)[-1]: name for name in channels}   # layer.R -> R
        if not {"R", "G", "B"} <= set(names):
            raise ValueError(f"no R, G and B channels (it has {', '.join(channels)})")
        return np.stack([channels[names[c]].pixels.astype(np.float32)
                         for c in ("R", "G", "B")], axis=2)


def read_image(path):
    """A linear (height, width, 3) float64 image from a ``.npy``, ``.exr`` or ``.hdr`` file.

    Raises ValueError (or OSError) for a file that is not such an image.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix == ".exr":
        image = read_exr(path)
    elif suffix == ".hdr":
        image = read_hdr(path)
    elif suffix == ".npy":
        image = np.load(path, allow_pickle=False)
    else:
        raise ValueError(f"{suffix or 'no suffix'}: not .npy, .exr or .hdr")
    image = np.asarray(image, dtype=np.float64)
    if image.ndim != 3 or image.shape[2] != 3:
        raise ValueError(f"shape {image.shape} is not (height, width, 3)")
    return image


def save_image(path, linear):
    """Write ``path`` (.png) with the linear image beside it as ``.exr``, ``.npy`` and
    ``.hdr``.

    Returns the list of paths written.
    """
    path = Path(path)
    if path.suffix.lower() != ".png":
        path = path.with_suffix(".png")
    path.parent.mkdir(parents=True, exist_ok=True)
    linear = np.asarray(linear, dtype=np.float32)
    write_png(path, linear)
    write_exr(path.with_suffix(".exr"), linear)
    np.save(path.with_suffix(".npy"), linear)
    write_hdr(path.with_suffix(".hdr"), linear)
    return [path, path.with_suffix(".exr"), path.with_suffix(".npy"), path.with_suffix(".hdr")]


# Error metrics

def rmse(image, reference):
    """Root mean squared error over all pixels and channels."""
    return float(np.sqrt(np.mean((np.asarray(image, np.float64) - reference) ** 2)))


RELATIVE_OFFSET = 0.01      # relative_mse's offset: keeps dark pixels from dominating


def relative_mse(image, reference, offset=RELATIVE_OFFSET):
    """mean((x - ref)^2 / (ref^2 + offset)) over all pixels and channels."""
    reference = np.asarray(reference, dtype=np.float64)
    return float(np.mean((np.asarray(image, np.float64) - reference) ** 2
                         / (reference**2 + offset)))
