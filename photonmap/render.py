"""Step 4, the rendering pass: from the camera, with the photon map for indirect light.

The lecture: *"Trace rays from the camera. At the first diffuse point P, direct light
comes from shadow rays to the lights, and indirect diffuse light from the photon map;
there is no ambient term at all."* For each pixel sample:

    L(P -> eye) = L_e(P)                                     emitters show their radiance
                + sum_lights L_direct(P)                     shadow rays
                + (rho_d / pi) * sum_p dPhi_p / (pi r^2)     the global map, indirect photons

- Direct light from an area light is sampled by area, with the solid-angle conversion
  ``dw = cos(theta_y) dA / |x - y|^2``:
  ``L_direct = f_r L_e cos(theta_x) cos(theta_y) / |x - y|^2 / p_A(y)``, p_A = 1/A;
  from a point light: ``f_r I cos(theta_x) / |x - y|^2``; both times the shadow ray's
  visibility.
- The photons in the map that came straight from a light (0 bounces) are direct light,
  which the shadow rays already count; the indirect estimate uses the map without them.
- ``mode="photons"`` shows the global map alone, direct photons included (the lecture's
  step 2C): ``L = L_e + (rho_d / pi) * sum_p dPhi_p / (pi r^2)``.

The plan: the renderer reads what the scene holds and says what it builds and what it
leaves out (:attr:`RenderResult.plan`), and times each pass (:attr:`RenderResult.timings`).
"""

import os
import time
from contextlib import contextmanager
from dataclasses import dataclass, field, replace

import numpy as np

from .emit import sample_points_on_light
from .gather import irradiance_estimate
from .image import check_finite
from .optics import facing
from .sampling import dot
from .scatter import DEFAULT_MAX_BOUNCES, shoot_photons
from .scene import AreaLight
from .store import PhotonMap
from .trace import RayTracer

MODES = ("full", "photons")


@dataclass(frozen=True)
class RenderSettings:
    """What to render and how much work to spend.

    Attributes
    ----------
    photons : int, photons emitted for the global map
    k : int, photons per radiance estimate
    spp : int, jittered samples per pixel (eye rays and shadow rays)
    gather_spp : int or None, how many of those samples also look up the photon map;
        None: min(spp, 4). Indirect light varies slowly across a pixel, so a few
        jittered look-ups per pixel estimate its pixel mean without bias, at a fraction
        of the kd-tree's time.
    max_radius : float or None, the largest gather radius [m]; None: 0.1 x scene size
    max_bounces : int, the photon bounce cap
    seed : int, the one seed every random number comes from
    mode : "full" or "photons"
    filter : "box", "cone" or "gaussian", the gather filter
    width, height : int or None, the image size; None: the scene camera's
    workers : int, threads over ray and photon batches (results do not depend on it)
    """

    photons: int = 200_000
    k: int = 100
    spp: int = 16
    gather_spp: int = None
    max_radius: float = None
    max_bounces: int = DEFAULT_MAX_BOUNCES
    seed: int = 1
    mode: str = "full"
    filter: str = "box"
    width: int = None
    height: int = None
    workers: int = field(default_factory=lambda: os.cpu_count() or 1)

    @staticmethod
    def for_scene(scene, **overrides):
        """The scene's own defaults (its ``[render]`` table) with ``overrides`` on top."""
        known = set(RenderSettings.__dataclass_fields__)
        values = {key: value for key, value in scene.render.items() if key in known}
        values.update({key: value for key, value in overrides.items() if value is not None})
        return RenderSettings(**values)


@dataclass
class RenderResult:
    """A rendered image and what it took.

    Attributes
    ----------
    image : (height, width, 3) float32, linear radiance [W / (m^2 sr)]
    settings : RenderSettings
    plan : list of str, what was built and what was left out, and why
    timings : dict, seconds per pass
    photon_stats : scatter.ScatterStats or None
    photon_map : store.PhotonMap or None, the map the image was rendered with
    """

    image: np.ndarray
    settings: RenderSettings
    plan: list
    timings: dict
    photon_stats: object = None
    photon_map: object = None


class Timer:
    """Seconds per named pass, added up over repeats."""

    def __init__(self):
        self.seconds = {}

    @contextmanager
    def __call__(self, name):
        start = time.perf_counter()
        try:
            yield
        finally:
            self.seconds[name] = self.seconds.get(name, 0.0) + time.perf_counter() - start


# Planning: leave out what the scene does not need

def make_plan(scene, settings):
    """The passes this scene needs, as lines of text, with the reason for each one left out."""
    plan = []
    if not scene.has_diffuse:
        plan.append("global photon map: left out (no diffuse surface to store photons on)")
    elif settings.mode == "photons":
        plan.append(f"global photon map: {settings.photons:,} photons emitted, all "
                    "stored photons shown (direct ones included)")
    else:
        plan.append(f"global photon map: {settings.photons:,} photons emitted; the "
                    "indirect ones (1+ bounces) give indirect light")
    if scene.has_specular:
        plan.append("specular surfaces: present, but this renderer follows diffuse "
                    "surfaces only")
    else:
        plan.append("caustic map: left out (no specular or refractive surface)")
        plan.append("specular recursion: left out (no specular or refractive surface)")
    if settings.mode == "photons":
        plan.append("direct light: left out (mode photons shows the map alone)")
    else:
        kinds = []
        if scene.area_lights:
            kinds.append(f"{len(scene.area_lights)} area light(s) sampled by area")
        if scene.point_lights:
            kinds.append(f"{len(scene.point_lights)} point light(s)")
        plan.append("direct light: shadow rays to " + " and ".join(kinds))
        if not scene.area_lights:
            plan.append("area sampling: left out (only point lights)")
    return plan


# The rendering pass

def render(scene, settings=None, *, progress=False):
    """Render ``scene`` with photon mapping.

    Parameters
    ----------
    scene : Scene
    settings : RenderSettings, or None for the scene's defaults
    progress : bool, show progress bars on the long passes

    Returns
    -------
    RenderResult
    """
    settings = settings or RenderSettings.for_scene(scene)
    if settings.mode not in MODES:
        raise ValueError(f"unknown mode {settings.mode!r}: choose one of {', '.join(MODES)}")
    camera = scene.camera.resized(settings.width or scene.camera.width,
                                  settings.height or scene.camera.height)
    max_radius = settings.max_radius or 0.1 * scene.extent
    gather_spp = min(settings.gather_spp or min(settings.spp, 4), settings.spp)
    settings = replace(settings, width=camera.width, height=camera.height,
                       max_radius=max_radius, gather_spp=gather_spp)
    timer = Timer()
    plan = make_plan(scene, settings)
    seeds = np.random.SeedSequence(settings.seed).spawn(2)      # photons, pixels

    with timer("ray tracer (Embree build)"):
        tracer = RayTracer(scene, workers=settings.workers)

    # Pass 1: emit, scatter and store photons
    photon_map, stats = None, None
    if scene.has_diffuse and settings.photons > 0:
        with timer("emit + scatter"), progress_bar(progress, settings.photons,
                                                   "photons") as bar:
            records, stats = shoot_photons(scene, tracer, settings.photons,
                                           seed=seeds[0], max_bounces=settings.max_bounces,
                                           workers=settings.workers, progress=bar)
        with timer("store (kd-tree)"):
            keep = None if settings.mode == "photons" else records.bounces >= 1
            photon_map = PhotonMap.from_records(records, keep)
        plan.append(f"photons stored: {stats.stored:,} ({len(photon_map):,} in the map "
                    f"used), bounce cap {stats.max_bounces} cut {stats.cut} photons "
                    f"carrying {stats.cut_power.sum():.3g} W")

    # Pass 2: a jittered sample per pixel at a time
    pixel = np.arange(camera.width * camera.height)
    direct = np.zeros((len(pixel), 3))       # emitted + direct light, over spp samples
    indirect = np.zeros((len(pixel), 3))     # the photon map, over gather_spp samples
    sample_seeds = seeds[1].spawn(settings.spp)
    with progress_bar(progress, settings.spp, "samples") as bar:
        for number, sample_seed in enumerate(sample_seeds):
            rng = np.random.default_rng(sample_seed)
            use_map = photon_map if number < settings.gather_spp else None
            sample_direct, sample_indirect = shade_sample(
                scene, tracer, camera, pixel, use_map, settings, timer, rng=rng)
            direct += sample_direct
            indirect += sample_indirect
            if bar is not None:
                bar(1)
    pixel_mean = direct / settings.spp + indirect / settings.gather_spp
    image = pixel_mean.reshape(camera.height, camera.width, 3)
    check_finite(image, f"render of {scene.name}")
    return RenderResult(image.astype(np.float32), settings, plan, timer.seconds, stats,
                        photon_map)


def shade_sample(scene, tracer, camera, pixel, photon_map, settings, timer, *, rng):
    """One jittered sample for each pixel in ``pixel``.

    Returns
    -------
    radiance : (n, 3), emitted plus direct light (or emitted alone in mode photons)
    indirect : (n, 3), the photon map's estimate; zero if ``photon_map`` is None
    """
    with timer("eye rays"):
        origin, direction = camera.generate_rays(pixel, rng.random((len(pixel), 2)))
        hits = tracer.intersect(origin, direction)
    radiance = np.zeros((len(pixel), 3))
    indirect = np.zeros((len(pixel), 3))
    if not np.any(hits.hit):
        return radiance, indirect
    index = np.flatnonzero(hits.hit)
    hits, direction = hits.select(index), direction[index]
    normal = facing(hits.shading_normal, direction)      # towards the eye

    # Emitters show their radiance, on the side they emit to
    front = dot(direction, hits.geometric_normal) < 0.0
    radiance[index] += np.where(front[:, None], scene.emission[hits.material], 0.0)

    rho_d = scene.diffuse[hits.material]                 # (n, 3)
    if settings.mode == "full":
        with timer("direct light (shadow rays)"):
            radiance[index] += direct_light(scene, tracer, hits, normal, rho_d, rng=rng)
    if photon_map is not None and len(photon_map) > 0:
        with timer("gather (photon map)"):
            diffuse = np.flatnonzero(rho_d.max(axis=1) > 0)
            irradiance, _ = irradiance_estimate(
                photon_map, hits.position[diffuse], normal[diffuse], k=settings.k,
                max_radius=settings.max_radius, filter=settings.filter)
            indirect[index[diffuse]] = rho_d[diffuse] / np.pi * irradiance
    return radiance, indirect


def direct_light(scene, tracer, hits, normal, rho_d, *, rng):
    """Direct light at diffuse hit points: one shadow ray per light per point.

    Returns (n, 3) radiance ``sum_l f_r L_l cos(theta_x) G V``.
    """
    radiance = np.zeros((len(hits), 3))
    f_r = rho_d / np.pi
    for light in scene.lights:
        if isinstance(light, AreaLight):
            target, light_normal, pdf_area = sample_points_on_light(light, len(hits), rng=rng)
        else:
            target = np.broadcast_to(light.position, (len(hits), 3))
        to_light = target - hits.position
        distance2 = np.maximum(dot(to_light, to_light), np.finfo(np.float64).tiny)
        w = to_light / np.sqrt(distance2)[:, None]
        cos_x = np.maximum(dot(normal, w), 0.0)
        if isinstance(light, AreaLight):
            cos_y = np.maximum(-dot(light_normal, w), 0.0)
            contribution = light.radiance[None, :] * (cos_x * cos_y / distance2
                                                      / pdf_area)[:, None]
        else:
            contribution = light.intensity[None, :] * (cos_x / distance2)[:, None]
        lit = (cos_x > 0) & (contribution.max(axis=1) > 0)
        if not np.any(lit):
            continue
        blocked = tracer.occluded(tracer.leave(hits.select(lit), w[lit]), target[lit])
        visible = np.flatnonzero(lit)[~blocked]
        radiance[visible] += f_r[visible] * contribution[visible]
    return radiance


@contextmanager
def progress_bar(show, total, unit):
    """A tqdm bar on stderr if ``show``; yields a function that advances it, or None."""
    if not show:
        yield None
        return
    from tqdm import tqdm

    with tqdm(total=total, unit=f" {unit}", unit_scale=True, leave=False,
              dynamic_ncols=True) as bar:
        yield bar.update
