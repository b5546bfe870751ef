"""The scene as data: materials, lights, shapes and the arrays both passes read."""

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from ..support.camera import Camera


class SceneError(ValueError):
    """A scene that cannot be loaded; the message is ``file: entry: reason``."""

    def __init__(self, file, entry, reason):
        self.file = str(file)
        self.entry = entry
        self.reason = reason
        super().__init__(f"{file}: {entry}: {reason}")


@dataclass(frozen=True)
class Material:
    """How a surface scatters and emits light; all colours are per RGB channel.

    Attributes
    ----------
    name : str
    diffuse : (3,) float64, Lambertian reflectance rho_d (p_d in Russian roulette)
    specular : (3,) float64, mirror reflectance rho_s (p_s)
    transmission : (3,) float64, dielectric transmission colour (p_t); reflection and
        refraction between them are chosen by the Fresnel equations
    ior : float, index of refraction of a dielectric (the outside is 1)
    emission : (3,) float64, emitted radiance L_e [W / (m^2 sr)]
    glossy : (3,) float64, a glossy lobe's reflectance rho_g (p_g; beyond the lecture:
        photonmap/glossy.py)
    roughness : float, that lobe's width, GGX's alpha
    texture : scene.texture.Texture or None, T: where a triangle has texture coordinates
        the diffuse reflectance is ``diffuse * T(u, v)`` (MTL's map_Kd, a TOML texture)
    glossy_texture, exponent_texture : Texture or None, MTL's map_Ks and map_Ns, read
        and kept (they multiply Ks and Ns; no pass applies them)
    """

    name: str
    diffuse: np.ndarray
    specular: np.ndarray
    transmission: np.ndarray
    ior: float
    emission: np.ndarray
    glossy: np.ndarray = field(default_factory=lambda: np.zeros(3))
    roughness: float = 1.0
    texture: object = None
    glossy_texture: object = None
    exponent_texture: object = None

    @property
    def is_emissive(self):
        return bool(np.any(self.emission > 0))


@dataclass(frozen=True)
class AreaLight:
    """An emissive shape, sampled by area.

    Attributes
    ----------
    name : str
    triangles : (t, 3, 3) float64, its triangles
    normal : (t, 3) float64, unit normal of each triangle (the side it emits to)
    triangle_area : (t,) float64 [m^2]
    area : float, total area A [m^2]
    radiance : (3,) float64, L_e [W / (m^2 sr)]
    power : (3,) float64, Phi = pi A L_e [W]
    """

    name: str
    triangles: np.ndarray
    normal: np.ndarray
    triangle_area: np.ndarray
    area: float
    radiance: np.ndarray
    power: np.ndarray


@dataclass(frozen=True)
class PointLight:
    """A point light: ``intensity`` I (3,) [W/sr] at ``position`` (3,); power 4 pi I."""

    name: str
    position: np.ndarray
    intensity: np.ndarray

    @property
    def power(self):
        return 4.0 * np.pi * self.intensity


@dataclass(frozen=True)
class Shape:
    """A named shape and the rows ``start:stop`` of the scene's triangles it owns."""

    name: str
    kind: str
    material: int
    start: int
    stop: int


@dataclass(frozen=True)
class Scene:
    """Everything the two passes need, as arrays.

    Attributes
    ----------
    name : str
    path : Path or None, the file it was read from
    camera : Camera
    materials : tuple of Material
    shapes : tuple of Shape
    triangles : (m, 3, 3) float64, every triangle's vertices
    vertex_normals : (m, 3, 3) float64, shading normals at each vertex
    triangle_material : (m,) int64, index into ``materials``
    area_lights : tuple of AreaLight
    point_lights : tuple of PointLight
    render : dict, the scene's default render settings
    notes : tuple of str, what reading the files read, assumed and left out (a line each)
    texture_uv : (m, 3, 2) float64 or None, the texture coordinates of each triangle's
        corners; None where no triangle is textured
    textured : (m,) bool or None, the triangle takes its material's texture (it has one,
        and the triangle has texture coordinates); None where none does
    diffuse, specular, transmission, emission, glossy : (M, 3) float64, the materials as
        tables
    ior, roughness : (M,) float64
    """

    name: str
    path: Path
    camera: Camera
    materials: tuple
    shapes: tuple
    triangles: np.ndarray
    vertex_normals: np.ndarray
    triangle_material: np.ndarray
    area_lights: tuple
    point_lights: tuple
    render: dict = field(default_factory=dict)
    notes: tuple = ()
    texture_uv: np.ndarray = None
    textured: np.ndarray = None

    # The materials as tables, one row per material, made once

    @cached_property
    def diffuse(self):
        return read_only(np.array([m.diffuse for m in self.materials]).reshape(-1, 3))

    @cached_property
    def specular(self):
        return read_only(np.array([m.specular for m in self.materials]).reshape(-1, 3))

    @cached_property
    def transmission(self):
        return read_only(np.array([m.transmission for m in self.materials]).reshape(-1, 3))

    @cached_property
    def emission(self):
        return read_only(np.array([m.emission for m in self.materials]).reshape(-1, 3))

    @cached_property
    def ior(self):
        return read_only(np.array([m.ior for m in self.materials], dtype=np.float64))

    @cached_property
    def glossy(self):
        return read_only(np.array([m.glossy for m in self.materials]).reshape(-1, 3))

    @cached_property
    def roughness(self):
        return read_only(np.array([m.roughness for m in self.materials], dtype=np.float64))

    @cached_property
    def is_diffuse(self):
        """(M,) bool: the material has a diffuse part (rho_d > 0): photons are stored on
        it and eye rays shade it."""
        return read_only(self.diffuse.max(axis=1) > 0)

    @cached_property
    def is_specular(self):
        """(M,) bool: the material reflects or refracts specularly (rho_s or rho_t > 0)."""
        return read_only((self.specular.max(axis=1) > 0) | (self.transmission.max(axis=1) > 0))

    @cached_property
    def is_glossy(self):
        """(M,) bool: the material has a glossy lobe (rho_g > 0, photonmap/glossy.py)."""
        return read_only(self.glossy.max(axis=1) > 0)

    @property
    def lights(self):
        return self.area_lights + self.point_lights

    @property
    def bounds(self):
        """(2, 3): the lowest and highest corner of the triangles and point lights."""
        points = [self.triangles.reshape(-1, 3)]
        points += [light.position[None, :] for light in self.point_lights]
        points = np.concatenate(points)
        return np.stack([points.min(axis=0), points.max(axis=0)])

    @property
    def extent(self):
        """The scene's size: the largest absolute coordinate or box side [m].

        Ray offsets are scaled by it, so the same scene at 1e-3 or 1e3 units renders the
        same.
        """
        low, high = self.bounds
        return float(max(np.max(high - low), np.max(np.abs(low)), np.max(np.abs(high)),
                         np.finfo(np.float64).tiny))

    @property
    def has_diffuse(self):
        """Some triangle of the scene has a diffuse part."""
        return bool(np.any(self.is_diffuse[np.unique(self.triangle_material)]))

    @property
    def has_specular(self):
        """Some triangle of the scene reflects or refracts specularly."""
        return bool(np.any(self.is_specular[np.unique(self.triangle_material)]))

    @property
    def has_glossy(self):
        """Some triangle of the scene has a glossy lobe."""
        return bool(np.any(self.is_glossy[np.unique(self.triangle_material)]))

    def scaled(self, factor):
        """The same scene with every length multiplied by ``factor``.

        Radiance does not depend on scale, so area lights keep their radiance (their power
        grows as factor^2) and point lights get intensity * factor^2: the image must not
        change. Used by the stability tests.
        """
        camera = Camera(self.camera.position * factor, self.camera.look_at * factor,
                        self.camera.up, self.camera.fov, self.camera.width,
                        self.camera.height)
        area_lights = tuple(
            AreaLight(a.name, a.triangles * factor, a.normal, a.triangle_area * factor**2,
                      a.area * factor**2, a.radiance, a.power * factor**2)
            for a in self.area_lights)
        point_lights = tuple(PointLight(p.name, p.position * factor, p.intensity * factor**2)
                             for p in self.point_lights)
        render = dict(self.render)
        for length in ("max_radius", "caustic_radius"):      # settings in scene units
            if length in render:
                render[length] = render[length] * factor
        return Scene(self.name, self.path, camera, self.materials, self.shapes,
                     self.triangles * factor, self.vertex_normals, self.triangle_material,
                     area_lights, point_lights, render, self.notes, self.texture_uv,
                     self.textured)


def read_only(array):
    """``array``, made read-only: a table the scene makes once and every pass shares."""
    array.flags.writeable = False
    return array
