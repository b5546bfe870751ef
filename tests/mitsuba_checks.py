"""What the small Mitsuba 3 checks share (tests/test_obj.py, test_texture.py, test_glossy.py,
test_glossy_maps.py): a 128x128 Mitsuba reference cut to the test's size, and the
settings photonmap renders it at.

Each check renders its scene at SIZE x SIZE with 50,000 photons, 8 spp and final gathering
of 16 rays at 2 of them, and compares it with the block means of the reference, away
from the pixels that see the light (their few jittered samples on the light's edge are
noise of the jitter, not of the photon map).
"""

import numpy as np

from photonmap import RenderSettings

SIZE = 32
LIGHT = 2.0          # a block whose brightest pixel is above this sees the light


def reference_blocks(path, size=SIZE):
    """The Mitsuba image of ``path`` at size x size (block means of its pixels), and the
    (size, size) bool pixels that see the light."""
    reference = np.load(path).astype(np.float64)
    factor = reference.shape[0] // size
    blocks = reference.reshape(size, factor, size, factor, 3)
    return blocks.mean(axis=(1, 3)), blocks.max(axis=(1, 3, 4)) > LIGHT


def check_settings(scene, seed, size=SIZE):
    """The settings every small Mitsuba check renders at."""
    return RenderSettings.for_scene(scene, photons=50_000, spp=8, gather_spp=2,
                                    gather_rays=16, width=size, height=size, seed=seed,
                                    workers=1)
