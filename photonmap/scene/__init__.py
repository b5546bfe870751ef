"""The scene: geometry, materials, lights and camera, read from a TOML file.

A scene file (``scenes/NAME.toml``) is plain data a student can read at a glance::

    [camera]
    position = [0, 0, 3.9]        # the eye [m]
    look_at = [0, 0, 0]
    up = [0, 1, 0]
    fov = 39.3077                 # degrees, on the smaller image axis
    width = 256                   # pixels
    height = 256

    [materials.white]
    diffuse = [0.8, 0.8, 0.8]     # reflectance rho_d, per RGB channel

    [materials.lamp]
    diffuse = [0.8, 0.8, 0.8]
    emission = [10, 10, 10]       # radiance L_e [W / (m^2 sr)]

    [[shapes]]
    name = "floor"
    type = "rectangle"            # rectangle | cube | sphere | mesh
    material = "white"
    translate = [0, -1, 0]
    rotate = { axis = "x", degrees = -90 }
    scale = 1                     # a number or [sx, sy, sz]; placed as T R S

    [[lights]]
    type = "point"
    position = [0, 1, 0]
    intensity = [1, 1, 1]         # W / sr

Shapes: a ``rectangle`` is the square [-1, 1]^2 at z = 0 with normal +z; a ``cube`` is
[-1, 1]^3 with outward normals; a ``sphere`` has ``center`` and ``radius`` and is a
tessellated sphere with smooth normals; a ``mesh`` is a ``file`` of any format trimesh
loads. Each is placed by ``translate``, ``rotate`` and ``scale`` (applied as T·R·S) or by a
4x4 ``matrix``. A shape whose material has an emission is an area light: one-sided, it
emits on the side its normal points to.

Textures (:mod:`photonmap.scene.texture`): a material's ``texture = "wood.png"`` (an image
file beside the scene file) makes its diffuse reflectance ``diffuse * T(u, v)``, ``diffuse``
1 if not given; the rectangle, the cube's faces and the sphere (latitude and longitude)
have texture coordinates, a mesh has its OBJ's ``vt``, and a shape without them takes
``diffuse`` alone.

Wavefront OBJ with MTL: a ``mesh`` whose ``file`` is an ``.obj`` is read by photonmap's own
reader (:mod:`photonmap.scene.obj`: negative indices, interleaved blocks, n-gons, groups,
smoothing groups, exactly as the specification says). If it names no ``material``, it
takes its materials from the file's MTL (:mod:`photonmap.scene.mtl`; one shape per
material, named ``shape/material``):

- ``Kd`` diffuse reflectance; ``Ke`` emission (the part is an area light);
- ``Ks`` with ``illum 3`` or ``5``: a mirror of reflectance Ks (other illum: Ks is a
  highlight, which photon mapping leaves out);
- glass where ``illum`` is 4, 6 or 7, or ``d < 1``, or ``Tr > 0``: a dielectric of index
  ``Ni`` (default 1.5) whose transmission is ``Tf`` (default 1) times the transparency
  (``1 - d``, else ``Tr``, else 1), the diffuse part Kd times what is left;
- ``vn`` normals shade smoothly, a smoothing group (``s 1``) without them is averaged at
  shared vertices, any other face is flat;
- ``map_Kd`` an image that multiplies Kd on the faces with ``vt`` (Kd 1 if not given);
  ``map_Ks`` and ``map_Ns`` are read and kept, not applied;
- every other key (``Ka``, ``Ns``, the other maps ``map_Ka``, ``map_d``, ``bump``, ...) is
  left out, and ``Scene.notes`` says what was read and what was left out, a line per mesh
  and per material.

``render model.obj`` renders a bare OBJ: a camera frames its bounding sphere from the
front (+z, a little above), and if nothing in it emits, a point light sits at the camera.

An optional ``[render]`` table gives the scene's default settings (photons, k, spp, ...),
which the command line's options override.

A scene that cannot be rendered is refused here, before any photon is traced, with a
:class:`SceneError` that names the file, the entry and the reason.
"""

from .model import AreaLight, Material, PointLight, Scene, SceneError, Shape
from .read import SCENE_DIR, list_scenes, load_scene, scene_from_dict, scene_path
from ..support.geometry import face_normals, triangle_areas

__all__ = ["SCENE_DIR", "AreaLight", "Material", "PointLight", "Scene", "SceneError", "Shape",
           "face_normals", "list_scenes", "load_scene", "scene_from_dict", "scene_path",
           "triangle_areas"]
