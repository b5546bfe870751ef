"""What to render and how much work to spend: a scene's defaults, the command line's options."""

import os
from dataclasses import dataclass, field, replace

from .scatter import DEFAULT_MAX_BOUNCES

# The program's defaults: what a scene renders at where its [render] table (if it has
# one) and the options given say nothing. benchmarks/defaults.py chose them by error
# against independent references and CPU seconds, over the shipped scenes, the public
# OBJ files of tests/data/obj and scenes of many small triangles; its table is on
# docs/error-vs-time.md ("The program's defaults").
DEFAULTS = {"photons": 500_000, "k": 100, "spp": 64, "gather_spp": 4, "gather_rays": 32,
            "caustic_photons": 200_000, "caustic_k": 40}


@dataclass(frozen=True)
class RenderSettings:
    """What to render and how much work to spend.

    A scene's settings come from :meth:`for_scene`: the program's defaults
    (:data:`DEFAULTS`), its ``[render]`` table over them, the options given over both.
    The field defaults below are the plain method (the global map looked up directly at
    16 samples per pixel), which code that builds its own settings starts from, as the
    tests and lessons do to show one step at a time.

    Attributes
    ----------
    photons : int, photons emitted for the global map
    k : int, photons per radiance estimate; with final gathering, about that many
        photons in each texel of the precomputed irradiance
    spp : int, jittered samples per pixel (eye rays and shadow rays)
    gather_spp : int or None, how many of those samples also look up the photon map;
        None: min(spp, 4). Indirect light varies slowly across a pixel, so a few
        jittered look-ups per pixel estimate its pixel mean without bias, at a fraction
        of the kd-tree's time.
    max_radius : float or None, the largest gather radius of the global map's radiance
        estimate [m] (final gathering's texels have none); None: 0.1 x scene size
    max_bounces : int, the photon bounce cap
    caustic_photons : int, photons aimed at the specular objects for the caustic map
        (only in scenes that have specular surfaces)
    caustic_k : int, photons per caustic estimate (cone filter)
    caustic_radius : float or None, the largest caustic gather radius [m]; None:
        0.02 x scene size
    gather_rays : int, final-gathering rays per gather point; 0: the global map is
        looked up directly at the first diffuse point
    max_depth : int, mirror and glass bounces an eye ray (or a gather ray) follows
    seed : int, the one seed every random number comes from
    mode : "full" (Jensen's render) or "photons" (the global map alone, direct photons
        included); every render keeps its terms in ``RenderResult.components``
    filter : "box", "cone" or "gaussian", the gather filter
    width, height : int or None, the image size; None: the scene camera's
    workers : int, local processes the passes run on (1: this process); the image does
        not depend on it
    """

    photons: int = 200_000
    k: int = 100
    spp: int = 16
    gather_spp: int = None
    max_radius: float = None
    max_bounces: int = DEFAULT_MAX_BOUNCES
    caustic_photons: int = 200_000
    caustic_k: int = 40
    caustic_radius: float = None
    gather_rays: int = 0
    max_depth: int = 8
    seed: int = 1
    mode: str = "full"
    filter: str = "box"
    width: int = None
    height: int = None
    workers: int = field(default_factory=lambda: os.cpu_count() or 1)

    @staticmethod
    def for_scene(scene, **overrides):
        """The program's defaults, the scene's own ``[render]`` table over them, and
        ``overrides`` (those not None) over both."""
        known = set(RenderSettings.__dataclass_fields__)
        values = dict(DEFAULTS)
        values.update({key: value for key, value in scene.render.items() if key in known})
        values.update({key: value for key, value in overrides.items() if value is not None})
        return RenderSettings(**values)

    def resolved(self, scene):
        """These settings with every None filled in for ``scene``."""
        camera = scene.camera.resized(self.width or scene.camera.width,
                                      self.height or scene.camera.height)
        return replace(self, width=camera.width, height=camera.height,
                       max_radius=self.max_radius or 0.1 * scene.extent,
                       caustic_radius=self.caustic_radius or 0.02 * scene.extent,
                       gather_spp=min(self.gather_spp or min(self.spp, 4), self.spp))


def program_default(name):
    """The program's default of the setting ``name``: :data:`DEFAULTS`' value, else the
    field's own default (what a scene without a ``[render]`` table renders at)."""
    if name in DEFAULTS:
        return DEFAULTS[name]
    return RenderSettings.__dataclass_fields__[name].default
