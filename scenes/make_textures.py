"""Write the texture images of the shipped scenes (run from anywhere).

    python scenes/make_textures.py

- ``textures/tiles.png``: the tiled back wall of ``cornell-materials.toml``, 128 x 128
  texels, 8-bit sRGB RGB (no gamma or colour-profile chunk, so that photonmap and
  Mitsuba 3 both read it as sRGB). Four by four square tiles of 32 texels, cream and
  slate blue in a checker, each framed by grey grout two texels wide (one on each side
  of a tile's edge, so that the image repeats without a seam). The sRGB bytes:

  =========  ===============  ==========================
  part       sRGB bytes       linear reflectance (about)
  =========  ===============  ==========================
  cream      (232, 220, 196)  (0.807, 0.716, 0.552)
  slate      (84, 110, 150)   (0.089, 0.156, 0.305)
  grout      (150, 146, 140)  (0.305, 0.287, 0.262)
  =========  ===============  ==========================

  Every linear value is below 1, so the wall's material is the texture itself
  (``diffuse`` 1 times T, which Mitsuba's ``bitmap`` reflectance is too).
"""

from pathlib import Path

import numpy as np
from PIL import Image

TEXTURES = Path(__file__).resolve().parent / "textures"
SIZE = 128               # texels on a side
TILES = 4                # tiles on a side
GROUT = 1                # grout texels on each side of a tile's edge
CREAM = (232, 220, 196)
SLATE = (84, 110, 150)
GROUT_COLOUR = (150, 146, 140)


def tile_bytes():
    """(SIZE, SIZE, 3) uint8: the sRGB bytes of textures/tiles.png, row 0 at the top."""
    tile = SIZE // TILES
    index = np.arange(SIZE)
    column = index[None, :] // tile
    row = index[:, None] // tile
    cream = (column + row) % 2 == 0                        # (SIZE, SIZE) checker
    image = np.where(cream[:, :, None], CREAM, SLATE)      # (SIZE, SIZE, 3)
    offset = index % tile                                  # a texel's place in its tile
    edge = (offset < GROUT) | (offset >= tile - GROUT)     # (SIZE,) in the grout
    grout = edge[:, None] | edge[None, :]
    image = np.where(grout[:, :, None], GROUT_COLOUR, image)
    return image.astype(np.uint8)


def main():
    TEXTURES.mkdir(exist_ok=True)
    Image.fromarray(tile_bytes()).save(TEXTURES / "tiles.png", optimize=True)


if __name__ == "__main__":
    main()
