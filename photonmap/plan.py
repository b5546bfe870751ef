"""The plan: what the renderer builds for a scene, and what it leaves out, and why.

Beyond the lecture. The slides' two passes build a photon map and a caustic map and
render with both; a scene without mirrors or glass has no caustics to map, a scene
without diffuse surfaces has nowhere to store photons, and a scene lit only by point
lights has no area to sample. The plan reads what the scene holds and the settings ask
for, decides once which maps and passes to build (every other module reads the
:class:`Plan`, never the ``mode`` setting), and says it in lines a user reads, each line
said from what the plan decided.
"""

from dataclasses import dataclass, replace

from .caustics import specular_targets
from .glossy_passes import plan_line
from .scatter import CAUSTIC, DIRECT, INDIRECT
from .settings import RenderSettings

MODES = ("full", "photons")
ALL_PATHS = (DIRECT, CAUSTIC, INDIRECT)


@dataclass(frozen=True)
class Plan:
    """The maps and passes of one render.

    Attributes
    ----------
    global_map : bool, emit and scatter photons into the global map
    map_paths : tuple of int, the path types (scatter.DIRECT, CAUSTIC, INDIRECT) of the
        stored photons the global map keeps
    map_min_bounces : int, the fewest bounces a kept photon has made (1: the photons
        straight from a light are left to the shadow rays)
    final_gathering : bool, indirect light by gather rays into precomputed irradiance
    caustic_map : bool, a separate map of L S+ D photons aimed at the specular shapes
        (and the glossy ones: beyond the lecture, glossy_passes.py)
    caustics_from_global_map : bool, no caustic map, but final gathering (whose gather
        rays leave the light focused on P to the caustics): the global map's own L S+ D
        photons are looked up at the first diffuse point as the caustic map would be
    specular : bool, eye rays follow mirrors and glass (slide 2B)
    direct_light : bool, shadow rays to the lights
    lines : tuple of str, the plan as text
    glossy : bool, eye rays and gather rays follow glossy lobes (beyond the lecture)
    """

    global_map: bool
    map_paths: tuple
    map_min_bounces: int
    final_gathering: bool
    caustic_map: bool
    caustics_from_global_map: bool
    specular: bool
    direct_light: bool
    lines: tuple
    glossy: bool = False


def make_plan(scene, settings):
    """Decide, from what ``scene`` holds and what ``settings`` ask, what to build.

    Parameters
    ----------
    scene : Scene
    settings : render.RenderSettings, with its defaults resolved

    Returns
    -------
    Plan
    """
    if settings.mode not in MODES:
        raise ValueError(f"unknown mode {settings.mode!r}: choose one of {', '.join(MODES)}")
    photons_only = settings.mode == "photons"
    global_map = scene.has_diffuse and settings.photons > 0
    final_gathering = global_map and settings.gather_rays > 0 and not photons_only
    focusing = scene.has_specular or scene.has_glossy      # the caustic map's targets
    caustic_map = (focusing and scene.has_diffuse and settings.caustic_photons > 0
                   and not photons_only)
    caustics_from_global_map = focusing and final_gathering and not caustic_map
    if photons_only or final_gathering:
        map_paths = ALL_PATHS                  # the whole map
        min_bounces = 0
    elif caustic_map:
        map_paths = (INDIRECT,)                # the caustic map has the L S+ D photons
        min_bounces = 0
    else:
        map_paths = ALL_PATHS                  # the shadow rays have the direct ones
        min_bounces = 1
    plan = Plan(global_map, map_paths, min_bounces, final_gathering, caustic_map,
                caustics_from_global_map, scene.has_specular, not photons_only, (),
                glossy=scene.has_glossy)
    lines = ([settings_line(scene, settings)]
             + [f"read: {note}" for note in scene.notes]
             + global_map_lines(scene, settings, plan)
             + specular_lines(scene, settings, plan)
             + direct_light_lines(scene, plan))
    return replace(plan, lines=tuple(lines))


# The plan's lines, each said from what the plan decided

def settings_line(scene, settings):
    """Where the settings came from: the program's defaults (settings.DEFAULTS), the
    scene's [render] table over them, and what the options given changed (each setting
    that differs from what the scene alone gives)."""
    own = RenderSettings.for_scene(scene).resolved(scene)
    names = [name for name in RenderSettings.__dataclass_fields__ if name != "workers"]
    # (workers is left out: the image does not depend on it)
    changed = [name for name in names if getattr(settings, name) != getattr(own, name)]
    from_table = [name for name in scene.render if name in names and name not in changed]
    if from_table:
        line = (f"settings: the scene's [render] table ({', '.join(from_table)}), the "
                "program's defaults for the rest")
    else:
        line = "settings: the program's defaults"
    if changed:
        given = [setting_words(name, getattr(settings, name)) for name in changed]
        line += "; changed by the options: " + ", ".join(given)
    return line


def setting_words(name, value):
    """``photons 500,000``, ``spp 16``, ``filter cone``."""
    if name.endswith("photons"):
        return f"{name} {value:,}"
    return f"{name} {value}"


def global_map_lines(scene, settings, plan):
    if not scene.has_diffuse:
        return ["global photon map: left out (no diffuse surface to store photons on)"]
    if not plan.global_map:
        return ["global photon map: left out (photons is 0)"]
    if settings.mode == "photons":
        return [f"global photon map: {settings.photons:,} photons emitted, all stored "
                "photons shown (direct ones included)"]
    if plan.final_gathering:
        return [f"global photon map: {settings.photons:,} photons emitted, all of them "
                f"dropped onto texels of about {settings.k} photons for final gathering "
                f"({settings.gather_rays} gather rays per point)"]
    caustic = " and L S+ D" if plan.caustic_map else ""
    return [f"global photon map: {settings.photons:,} photons emitted; the indirect ones "
            f"(1+ bounces, without the direct{caustic} ones) give indirect light, looked "
            "up directly (no final gathering)"]


def specular_lines(scene, settings, plan):
    if not scene.has_specular and not plan.glossy:
        return ["caustic map: left out (no specular or refractive surface)",
                "specular recursion: left out (no specular or refractive surface)"]
    recursion = (f"specular recursion: eye rays follow mirrors and glass up to "
                 f"{settings.max_depth} bounces")
    if not scene.has_specular:
        recursion = "specular recursion: left out (no mirror or glass)"
    glossy = [plan_line(scene, settings)] if plan.glossy else []
    return [caustic_map_line(scene, settings, plan), recursion] + glossy


def caustic_map_line(scene, settings, plan):
    if plan.caustic_map:
        names = ", ".join(target.name for target in specular_targets(scene))
        return (f"caustic map: {settings.caustic_photons:,} photons aimed at the bounding "
                f"spheres of {names}; k {settings.caustic_k}, cone filter")
    if settings.mode == "photons":
        return "caustic map: left out (mode photons shows the global map alone)"
    if not scene.has_diffuse:
        return "caustic map: left out (no diffuse surface to store photons on)"
    if plan.caustics_from_global_map:
        return ("caustic map: left out (caustic_photons is 0); the caustics at the first "
                "diffuse point are the global map's L S+ D photons, looked up there "
                f"(k {settings.caustic_k}, cone filter)")
    if plan.global_map:
        return ("caustic map: left out (caustic_photons is 0); the global map, looked up "
                "directly, holds the L S+ D photons that show the caustics")
    return "caustic map: left out (caustic_photons is 0, and photons too): no caustics"


def direct_light_lines(scene, plan):
    if not plan.direct_light:
        return ["direct light: left out (mode photons shows the map alone)"]
    kinds = []
    if scene.area_lights:
        kinds.append(f"{len(scene.area_lights)} area light(s) sampled by area")
    if scene.point_lights:
        kinds.append(f"{len(scene.point_lights)} point light(s)")
    lines = ["direct light: shadow rays to " + " and ".join(kinds)]
    if not scene.area_lights:
        lines.append("area sampling: left out (only point lights)")
    if not any(light.power.max() > 0 for light in scene.lights):
        lines.append("lights: every light has zero power: the scene emits nothing, and "
                     "only emitters' own radiance can show")
    return lines
