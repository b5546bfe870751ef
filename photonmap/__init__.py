"""photonmap: Jensen's photon mapping in NumPy, one module per lecture step.

scene -> emit -> scatter -> store -> (gather, caustics) -> render -> image
"""

from .scene import SceneError, list_scenes, load_scene
from .render import RenderSettings, render

__all__ = ["SceneError", "list_scenes", "load_scene", "RenderSettings", "render"]
__version__ = "0.1.0"
