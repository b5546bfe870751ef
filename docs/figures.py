"""The images under docs/images, drawn from the code as it is, and the figures beside them.

    python docs/figures.py hero       # cornell-vs-mitsuba.png: the README's image
    python docs/figures.py gallery    # cornell-spheres.png, -components.png, caustic-ring.png,
                                      # pepper-shaker.png
    python docs/figures.py obj        # the archive OBJ scenes against their Mitsuba images
    python docs/figures.py hero --markdown    # the figures as a Markdown table (docs/update.py)

Each part renders the scenes at their defaults (``python -m photonmap render NAME``, seed
1, on every core) and prints what it measured:

- ``hero``: ``cornell`` beside Mitsuba 3's 8192-spp image of the same scene
  (``tests/data/cornell-256.npy``), and the render's relative MSE
  ``mean((x - ref)^2 / (ref^2 + 0.01))`` and channel means against it;
- ``gallery``: the scenes with mirrors and glass, and the terms of ``cornell-spheres``
  (direct light, light seen in the mirror and through the glass, caustics, indirect
  light) side by side; the seconds each render took, on the machine it ran on;
- ``obj``: the public OBJ scenes of ``tests/data/obj/`` at their ``.toml`` defaults
  against Mitsuba 3's images of the same triangles and materials
  (``tests/data/make_mitsuba_references.py``): relative MSE and channel means.

The error-against-time plot, ``cornell-converge.png``, is drawn by the command line
itself: ``python -m photonmap converge cornell --out docs/images``.
"""

import argparse
import os
import time
from pathlib import Path

import numpy as np
from matplotlib import font_manager
from PIL import Image, ImageDraw, ImageFont

from photonmap import RenderSettings, load_scene, render
from photonmap.support.image import linear_to_srgb, relative_mse

ROOT = Path(__file__).resolve().parent.parent
IMAGES = ROOT / "docs" / "images"
DATA = ROOT / "tests" / "data"
GALLERY = ("cornell-spheres", "caustic-ring", "pepper-shaker")
# The components montage: each term of cornell-spheres and its label
TERMS = {"direct": "direct", "specular": "mirror and glass", "caustics": "caustics",
         "indirect": "indirect"}
OBJ_SCENES = (("CornellBox-Original", "CornellBox-Original-mitsuba.npy"),
              ("cornell_box", "cornell_box-mitsuba.npy"))


def render_defaults(scene):
    """The scene at its defaults, seed 1, on every core: (result, wall seconds)."""
    settings = RenderSettings.for_scene(scene, seed=1, workers=os.cpu_count() or 1)
    start = time.perf_counter()
    result = render(scene, settings)
    return result, time.perf_counter() - start


def srgb_image(linear):
    """A PIL image of a linear (height, width, 3) image, as the PNGs photonmap writes."""
    return Image.fromarray((255 * linear_to_srgb(np.asarray(linear)) + 0.5).astype(np.uint8))


def side_by_side(images, labels, path, gap=8, label_height=20):
    """``images`` (PIL, the same height) in a row on white, each with its label above."""
    width = sum(image.width for image in images) + gap * (len(images) + 1)
    height = max(image.height for image in images) + label_height + gap
    canvas = Image.new("RGB", (width, height), "white")
    draw = ImageDraw.Draw(canvas)
    font = ImageFont.truetype(font_manager.findfont("DejaVu Sans"), 12)
    left = gap
    for image, label in zip(images, labels):
        canvas.paste(image, (left, label_height))
        text_width = draw.textlength(label, font=font)
        draw.text((left + (image.width - text_width) / 2, 3), label, fill="black", font=font)
        left += image.width + gap
    canvas.save(path, optimize=True)
    return path


def channel_ratios(image, reference):
    mine = np.asarray(image, dtype=np.float64).reshape(-1, 3).mean(axis=0)
    theirs = np.asarray(reference, dtype=np.float64).reshape(-1, 3).mean(axis=0)
    return ", ".join(f"{value:.4f}" for value in mine / theirs)


def hero():
    """cornell beside Mitsuba's reference: the README's image."""
    scene = load_scene("cornell")
    result, _ = render_defaults(scene)
    reference = np.load(DATA / "cornell-256.npy")
    side_by_side([srgb_image(result.image), srgb_image(reference)],
                 ["photonmap: render cornell (its defaults)", "Mitsuba 3: path tracer, 8192 spp"],
                 IMAGES / "cornell-vs-mitsuba.png")
    settings = result.settings
    return (["| scene | photonmap's settings | relative MSE against Mitsuba 3 | channel "
             "means / Mitsuba's (R, G, B) |", "| --- | --- | --- | --- |",
             f"| `cornell` | {settings.width}x{settings.height}, {settings.photons:,} photons, "
             f"k {settings.k}, {settings.spp} spp, {settings.gather_rays} gather rays on "
             f"{settings.gather_spp} of them | {relative_mse(result.image, reference):.5f} | "
             f"{channel_ratios(result.image, reference)} |"],
            ["wrote docs/images/cornell-vs-mitsuba.png"])


def gallery():
    """The scenes with mirrors and glass, and cornell-spheres' terms."""
    rows = ["| scene | size, samples per pixel | photons: global / caustic | wall seconds |",
            "| --- | --- | --- | --- |"]
    written = []
    for name in GALLERY:
        scene = load_scene(name)
        result, seconds = render_defaults(scene)
        srgb_image(result.image).save(IMAGES / f"{name}.png", optimize=True)
        written.append(f"docs/images/{name}.png")
        settings = result.settings
        rows.append(f"| `{name}` | {settings.width}x{settings.height}, {settings.spp} spp | "
                    f"{settings.photons:,} / {settings.caustic_photons:,} | {seconds:.1f} |")
        if name == "cornell-spheres":
            terms = [srgb_image(result.components[term]).resize((128, 128), Image.LANCZOS)
                     for term in TERMS]
            side_by_side(terms, list(TERMS.values()), IMAGES / "cornell-spheres-components.png")
            written.append("docs/images/cornell-spheres-components.png")
    return rows, ["wrote " + ", ".join(written)]


def obj():
    """The archive OBJ scenes against Mitsuba 3's images of them."""
    rows = ["| scene | photonmap's settings | relative MSE against Mitsuba 3 | channel "
            "means / Mitsuba's (R, G, B) |", "| --- | --- | --- | --- |"]
    for name, reference_file in OBJ_SCENES:
        scene = load_scene(DATA / "obj" / f"{name}.toml")
        result, _ = render_defaults(scene)
        reference = np.load(DATA / "obj" / reference_file)
        settings = result.settings
        rows.append(f"| `tests/data/obj/{name}.toml` | {settings.width}x{settings.height}, "
                    f"{settings.photons:,} photons, {settings.spp} spp, "
                    f"{settings.gather_rays} gather rays | "
                    f"{relative_mse(result.image, reference):.4f} | "
                    f"{channel_ratios(result.image, reference)} |")
    return rows, []


PARTS = {"hero": hero, "gallery": gallery, "obj": obj}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("part", choices=sorted(PARTS))
    parser.add_argument("--markdown", action="store_true",
                        help="print the figures as a Markdown table only (for docs/update.py)")
    arguments = parser.parse_args(argv)
    rows, notes = PARTS[arguments.part]()
    print("\n".join(rows if arguments.markdown else rows + [""] + notes))


if __name__ == "__main__":
    main()
