"""A photonmap scene as a Mitsuba 3 scene: the same triangles, materials, lights and camera.

Mitsuba 3 (``pip install mitsuba``) is an independent renderer; its path tracer, given the
scene photonmap renders, is the check on photonmap's answers (``tests/data/`` holds such
images, ``benchmarks/compare_mitsuba.py`` times both). Mitsuba is not a dependency of
photonmap: only the functions that build Mitsuba objects import it, and they use the
``scalar_rgb`` variant (the LLVM variants do not start on every machine).

The conversion, term by term:

- **Geometry**: the scene's own triangles (``scene.triangles``, after every transform),
  one Mitsuba mesh per material, each triangle with its three vertex normals
  (``scene.vertex_normals``): flat triangles shade flat, tessellated spheres smoothly,
  as in photonmap's ray tracer; a textured material's mesh carries its corners' texture
  coordinates, ``(u, 1 - v)`` (Mitsuba's v runs down the image, as its own OBJ reader
  makes it of a ``vt``).
- **Textures**: a textured diffuse material of ``Kd`` 1 (the texture is the reflectance)
  takes a ``bitmap`` texture of its image file, which Mitsuba decodes from sRGB and looks
  up bilinearly with ``wrap_mode = repeat`` at its defaults, as photonmap does. Mitsuba
  has no texture that multiplies by a constant, so a textured material with another
  ``Kd``, with a mirror, glass or glossy part, or with triangles that lack texture
  coordinates raises ValueError.
- **Materials**: ``rho_d`` a Lambertian ``diffuse`` made two-sided (``twosided``), as
  photonmap's diffuse surfaces are; ``rho_s`` a perfect mirror (``conductor`` with
  ``material = "none"``: Fresnel reflectance 1) scaled by ``rho_s``; ``rho_t`` a smooth
  ``dielectric`` of index ``ior`` against 1 whose reflection and refraction are both scaled
  by ``rho_t`` (photonmap's glass: Fresnel splits them, ``rho_t`` weighs both; Mitsuba,
  like photonmap, gives refracted radiance its 1/eta^2); ``rho_g`` a GGX
  ``roughconductor`` of ``alpha`` = the material's roughness with ``material = "none"``
  (Fresnel reflectance 1, :mod:`photonmap.glossy`) scaled by ``rho_g``, made two-sided as
  photonmap's glossy lobe is. A material with several of these
  is their sum, a ``blendbsdf`` of the parts, each part's weight the share w_x of its
  largest channel and its reflectance rho_x / w_x, so that sum_x w_x f_x = f. Only parts
  of one colour (rho_x proportional to each other) are converted: in a white furnace
  (emitting walls of rho_d = (0.5, 0.4, 0.3) and rho_s = (0.3, 0.3, 0.5), one bounce:
  L = 1 + rho_d + rho_s) Mitsuba 3.9.1's blend of a diffuse and a mirror part of different
  colours gave (1.842, 1.721, 1.759) for (1.8, 1.7, 1.8), while parts of one colour gave
  the exact answer; such a material raises ValueError.
- **Lights**: an emissive material adds an ``area`` emitter of radiance ``L_e`` to its
  mesh (one-sided: it emits to the side the triangles' winding faces, as photonmap's area
  lights do); a point light is a ``point`` emitter of the same intensity [W/sr].
- **Camera**: a ``perspective`` sensor at the camera's position looking at ``look_at``,
  ``fov`` on the smaller axis; an ``hdrfilm`` with a **box** pixel filter (a pixel is the
  plain mean of its samples, as photonmap's jittered pixels are), linear RGB.
- **Integrator**: ``path`` with unbounded depth (``max_depth = -1``) and Mitsuba's Russian
  roulette, independent sampler.

For the Cornell box, Mitsuba's own ``mi.cornell_box()`` is the scene of
``scenes/cornell.toml`` number for number (:func:`cornell_box_dict` gives it the box filter
and unbounded depth); the converted scene renders the same image within the noise.
"""

import time

import numpy as np

MITSUBA_VARIANT = "scalar_rgb"


def import_mitsuba():
    """Mitsuba 3 in the ``scalar_rgb`` variant; ImportError with a hint if absent."""
    try:
        import mitsuba as mi
    except ImportError as error:
        raise ImportError("Mitsuba 3 is not installed: pip install mitsuba") from error
    if mi.variant() != MITSUBA_VARIANT:
        mi.set_variant(MITSUBA_VARIANT)
    return mi


# Plain data: what every Mitsuba object is made from (no Mitsuba needed)

def rgb(value):
    """A Mitsuba RGB spectrum of (3,) ``value``."""
    return {"type": "rgb", "value": [float(c) for c in value]}


def bsdf_dict(material):
    """The Mitsuba BSDF of a photonmap :class:`~photonmap.scene.Material` (plain dict).

    The parts (diffuse, mirror, dielectric, glossy) that are not black are blended with weights
    w_x = max(rho_x) / sum_y max(rho_y), each part's reflectance divided by its weight.
    A material that reflects nothing is a black diffuse surface. ValueError if the parts
    differ in colour (see the module's docstring).
    """
    if material.texture is not None:
        return textured_diffuse(material)
    parts = []                                   # (weight, reflectance, dict maker)
    for reflectance, make in ((material.diffuse, diffuse_part),
                              (material.specular, mirror_part),
                              (material.transmission, dielectric_part),
                              (material.glossy, glossy_part)):
        if np.max(reflectance) > 0.0:
            parts.append((float(np.max(reflectance)), reflectance, make))
    if not parts:
        return diffuse_part(np.zeros(3), material)
    total = sum(weight for weight, _, _ in parts)
    weights = [weight / total for weight, _, _ in parts]
    colours = [np.asarray(reflectance) / weight for weight, reflectance, _ in parts]
    if any(not np.allclose(colour, colours[0], rtol=1e-9, atol=1e-12) for colour in colours):
        raise ValueError(f"material {material.name!r}: its diffuse, mirror, glass and "
                         "glossy parts differ in colour, which Mitsuba's blendbsdf renders "
                         "wrongly (photonmap/measure/mitsuba.py)")
    # A blend of the first parts is blended with the next, its weight the next's share
    bsdf = None
    weight_so_far = 0.0
    for (_, reflectance, make), weight in zip(parts, weights):
        part = make(np.asarray(reflectance) / weight, material)
        if bsdf is None:
            bsdf = part
        else:
            bsdf = {"type": "blendbsdf", "weight": weight / (weight_so_far + weight),
                    "bsdf_0": bsdf, "bsdf_1": part}
        weight_so_far += weight
    return bsdf


def textured_diffuse(material):
    """The two-sided diffuse BSDF whose reflectance is the material's texture (plain
    dict); ValueError unless the texture is all of the reflectance (see the module's
    docstring)."""
    others = (material.specular, material.transmission, material.glossy)
    if (any(np.any(part > 0) for part in others) or not np.all(material.diffuse == 1.0)
            or not material.texture.srgb):
        raise ValueError(f"material {material.name!r}: a texture converts to Mitsuba only "
                         "on a diffuse material of Kd 1 (photonmap/measure/mitsuba.py)")
    return {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": {
        "type": "bitmap", "filename": str(material.texture.file)}}}


def diffuse_part(reflectance, material):
    return {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": rgb(reflectance)}}


def mirror_part(reflectance, material):
    return {"type": "conductor", "material": "none", "specular_reflectance": rgb(reflectance)}


def dielectric_part(reflectance, material):
    return {"type": "dielectric", "int_ior": float(material.ior), "ext_ior": 1.0,
            "specular_reflectance": rgb(reflectance),
            "specular_transmittance": rgb(reflectance)}


def glossy_part(reflectance, material):
    return {"type": "twosided", "bsdf": {"type": "roughconductor", "distribution": "ggx",
                                         "alpha": float(material.roughness),
                                         "material": "none",
                                         "specular_reflectance": rgb(reflectance)}}


def emitter_dict(material):
    """The ``area`` emitter of an emissive material (plain dict), or None."""
    if not material.is_emissive:
        return None
    return {"type": "area", "radiance": rgb(material.emission)}


def mesh_arrays(scene):
    """The scene's triangles grouped by material, as Mitsuba meshes take them.

    Returns
    -------
    list of (material, positions, normals, texcoords, faces), one per material that has
    triangles:
    positions : (3 t, 3) float32, the vertices of its t triangles in order [m]
    normals : (3 t, 3) float32, their shading normals
    texcoords : (3 t, 2) float32, their texture coordinates in Mitsuba's convention,
        ``(u, 1 - v)``, for a textured material; None for the others
    faces : (t, 3) uint32, ``[[0, 1, 2], [3, 4, 5], ...]``
    """
    groups = []
    for index, material in enumerate(scene.materials):
        rows = np.flatnonzero(scene.triangle_material == index)
        if len(rows) == 0:
            continue
        positions = scene.triangles[rows].reshape(-1, 3).astype(np.float32)
        normals = scene.vertex_normals[rows].reshape(-1, 3).astype(np.float32)
        faces = np.arange(3 * len(rows), dtype=np.uint32).reshape(-1, 3)
        texcoords = None
        if material.texture is not None:
            if scene.textured is None or not np.all(scene.textured[rows]):
                raise ValueError(f"material {material.name!r}: some of its triangles have "
                                 "no texture coordinates (photonmap/measure/mitsuba.py)")
            texcoords = scene.texture_uv[rows].reshape(-1, 2) * [1.0, -1.0] + [0.0, 1.0]
            texcoords = texcoords.astype(np.float32)
        groups.append((material, positions, normals, texcoords, faces))
    return groups


def film_dict(width, height):
    """A linear RGB ``hdrfilm`` with a box pixel filter."""
    return {"type": "hdrfilm", "width": int(width), "height": int(height),
            "rfilter": {"type": "box"}, "pixel_format": "rgb",
            "component_format": "float32"}


# Mitsuba objects

def sensor_dict(camera, spp):
    """The camera as a Mitsuba ``perspective`` sensor with an independent sampler."""
    mi = import_mitsuba()
    to_world = mi.ScalarTransform4f().look_at(origin=[float(c) for c in camera.position],
                                              target=[float(c) for c in camera.look_at],
                                              up=[float(c) for c in camera.up])
    return {"type": "perspective", "fov": float(camera.fov), "fov_axis": "smaller",
            "to_world": to_world, "film": film_dict(camera.width, camera.height),
            "sampler": {"type": "independent", "sample_count": int(spp)}}


def mitsuba_mesh(name, material, positions, normals, texcoords, faces):
    """A Mitsuba mesh with the BSDF (and emitter) of ``material``; ``texcoords`` None for
    an untextured one."""
    mi = import_mitsuba()
    properties = mi.Properties()
    properties["bsdf"] = mi.load_dict(bsdf_dict(material))
    emitter = emitter_dict(material)
    if emitter is not None:
        properties["emitter"] = mi.load_dict(emitter)
    mesh = mi.Mesh(name, len(positions), len(faces), properties, has_vertex_normals=True,
                   has_vertex_texcoords=texcoords is not None)
    parameters = mi.traverse(mesh)
    parameters["vertex_positions"] = positions.ravel()
    parameters["vertex_normals"] = normals.ravel()
    if texcoords is not None:
        parameters["vertex_texcoords"] = texcoords.ravel()
    parameters["faces"] = faces.ravel()
    parameters.update()
    return mesh


def scene_dict(scene, *, spp=64, width=None, height=None):
    """The Mitsuba scene dictionary of a photonmap scene (for ``mi.load_dict``).

    Parameters
    ----------
    scene : photonmap.scene.Scene
    spp : int, the sampler's samples per pixel (``mi.render(..., spp=)`` overrides it)
    width, height : int or None, the image size (None: the scene camera's)
    """
    camera = scene.camera.resized(width or scene.camera.width, height or scene.camera.height)
    result = {"type": "scene", "integrator": {"type": "path", "max_depth": -1},
              "sensor": sensor_dict(camera, spp)}
    for material, positions, normals, texcoords, faces in mesh_arrays(scene):
        name = f"mesh-{material.name}"
        result[name] = mitsuba_mesh(name, material, positions, normals, texcoords, faces)
    for number, light in enumerate(scene.point_lights):
        result[f"point-{number}"] = {"type": "point",
                                     "position": [float(c) for c in light.position],
                                     "intensity": rgb(light.intensity)}
    return result


def cornell_box_dict(spp=64):
    """``mi.cornell_box()`` with a box filter and unbounded depth: ``scenes/cornell.toml``
    as Mitsuba writes it (the scene ``tests/data/cornell-256.npy`` was rendered from)."""
    mi = import_mitsuba()
    scene = mi.cornell_box()
    scene["sensor"]["film"]["rfilter"] = {"type": "box"}
    scene["sensor"]["sampler"] = {"type": "independent", "sample_count": int(spp)}
    scene["integrator"] = {"type": "path", "max_depth": -1}
    return scene


def load(scene_or_dict, *, spp=64, width=None, height=None):
    """A loaded ``mi.Scene`` from a photonmap scene or a Mitsuba scene dictionary."""
    mi = import_mitsuba()
    if isinstance(scene_or_dict, dict):
        return mi.load_dict(scene_or_dict)
    return mi.load_dict(scene_dict(scene_or_dict, spp=spp, width=width, height=height))


def render(mitsuba_scene, spp, *, seed):
    """Render a loaded Mitsuba scene: the image and the wall seconds it took.

    Returns
    -------
    image : (height, width, 3) float64, linear radiance, row 0 at the top
    seconds : float
    """
    mi = import_mitsuba()
    start = time.perf_counter()
    image = np.array(mi.render(mitsuba_scene, spp=int(spp), seed=int(seed)), dtype=np.float64)
    return image[..., :3], time.perf_counter() - start
