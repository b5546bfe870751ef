"""The pinhole camera as a scene describes it: where it is, where it looks, its image.

Its eye rays, the frame, the film and the pixel samples, are step 2A's physics, in
:mod:`photonmap.render` (:func:`~photonmap.render.eye_rays`). The field of view ``fov`` is
measured on the smaller image axis; row 0 is the top of the image.
"""

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class Camera:
    """A pinhole camera.

    Attributes
    ----------
    position : (3,) float64, the eye [scene units]
    look_at : (3,) float64, the point at the centre of the image
    up : (3,) float64, the direction that is up in the image
    fov : float, field of view in degrees on the smaller image axis
    width, height : int, the image size in pixels
    """

    position: np.ndarray
    look_at: np.ndarray
    up: np.ndarray
    fov: float
    width: int
    height: int

    def resized(self, width, height):
        """The same camera with another image size (the fov stays on the smaller axis)."""
        return Camera(self.position, self.look_at, self.up, self.fov, int(width), int(height))
