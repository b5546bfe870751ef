"""Every line of the plan that claims something, checked on a scene where it matters.

The plan (photonmap/plan.py) says which maps and passes a render builds and which it
leaves out; each test renders a small scene where the claim makes a difference and checks
the render did what the line says: the map is there or not, the term it feeds is there
or exactly zero, the counts it prints are the counts.
"""

import re

import numpy as np
import pytest

from photonmap import RenderSettings, load_scene, render
from photonmap.scatter import CAUSTIC
from photonmap.scene import scene_from_dict

from conftest import DATA

SMALL = dict(width=24, height=24, spp=2, gather_spp=1, workers=1, seed=5)


def line(result, start):
    """The one plan line that starts with ``start``."""
    found = [text for text in result.plan if text.startswith(start)]
    assert len(found) == 1, (start, result.plan)
    return found[0]


@pytest.fixture(scope="module")
def spheres():
    return load_scene("cornell-spheres")


def test_no_specular_surface_means_no_caustic_map_and_no_specular_rays():
    scene = load_scene("cornell")
    result = render(scene, RenderSettings(photons=5000, **SMALL))
    assert line(result, "caustic map:") == ("caustic map: left out (no specular or "
                                            "refractive surface)")
    assert line(result, "specular recursion:").startswith("specular recursion: left out")
    assert result.caustic_map is None and result.caustic_stats is None
    assert not result.components["caustics"].any() and not result.components["specular"].any()


def test_the_caustic_map_is_built_as_said(spheres):
    result = render(spheres, RenderSettings(photons=5000, caustic_photons=20_000,
                                            gather_rays=0, **SMALL))
    assert line(result, "caustic map:") == (
        "caustic map: 20,000 photons aimed at the bounding spheres of mirror sphere, glass "
        "sphere; k 40, cone filter")
    assert result.caustic_stats.aimed == 20_000 and len(result.caustic_map) > 0
    assert np.all(result.caustic_map.path == CAUSTIC)
    assert result.components["caustics"].sum() > 0
    # the global map, looked up directly, leaves the L S+ D photons to the caustic map
    assert not np.any(result.photon_map.path == CAUSTIC)


def test_without_a_caustic_map_final_gathering_takes_the_global_maps_caustic_photons(spheres):
    result = render(spheres, RenderSettings(photons=20_000, caustic_photons=0, gather_rays=4,
                                            **SMALL))
    assert line(result, "caustic map:") == (
        "caustic map: left out (caustic_photons is 0); the caustics at the first diffuse "
        "point are the global map's L S+ D photons, looked up there (k 40, cone filter)")
    # exactly the global map's L S+ D photons, as the report line counts them
    expected = int(np.sum(result.photon_map.path == CAUSTIC))
    assert expected > 0 and len(result.caustic_map) == expected
    assert np.all(result.caustic_map.path == CAUSTIC)
    assert line(result, "caustics:") == (f"caustics: {expected:,} L S+ D photons of the "
                                         "global map, looked up at the first diffuse point")
    assert result.components["caustics"].sum() > 0   # where: tests/test_caustics.py


def test_without_a_caustic_map_the_direct_look_up_holds_the_caustic_photons(spheres):
    result = render(spheres, RenderSettings(photons=20_000, caustic_photons=0, gather_rays=0,
                                            **SMALL))
    assert line(result, "caustic map:") == (
        "caustic map: left out (caustic_photons is 0); the global map, looked up directly, "
        "holds the L S+ D photons that show the caustics")
    assert result.caustic_map is None and not result.components["caustics"].any()
    assert np.any(result.photon_map.path == CAUSTIC)


def test_final_gathering_precomputes_what_it_says(spheres):
    result = render(spheres, RenderSettings(photons=8000, caustic_photons=0, gather_rays=4,
                                            **SMALL))
    assert line(result, "global photon map:") == (
        "global photon map: 8,000 photons emitted, all of them dropped onto texels of "
        "about 100 photons for final gathering (4 gather rays per point)")
    # every photon of the map is in a texel, or counted as lost
    said = line(result, "final gathering:")
    landed = int(re.search(r"\(([\d,]+) photons\)", said)[1].replace(",", ""))
    lost = re.search(r"; ([\d,]+) photons carrying", said)
    lost = int(lost[1].replace(",", "")) if lost else 0
    assert landed + lost == len(result.photon_map) and lost < 0.001 * len(result.photon_map)
    assert "final gathering" in result.timings and "gather (photon map)" not in result.timings
    direct = render(spheres, RenderSettings(photons=8000, caustic_photons=0, gather_rays=0,
                                            **SMALL))
    assert line(direct, "global photon map:").endswith("looked up directly (no final "
                                                       "gathering)")
    assert "gather (photon map)" in direct.timings and "final gathering" not in direct.timings


def test_specular_recursion_follows_mirrors_and_glass(spheres):
    result = render(spheres, RenderSettings(photons=5000, caustic_photons=0, gather_rays=0,
                                            max_depth=3, **SMALL))
    assert line(result, "specular recursion:") == ("specular recursion: eye rays follow "
                                                   "mirrors and glass up to 3 bounces")
    assert result.components["specular"].sum() > 0 and "specular rays" in result.timings


def test_mode_photons_leaves_out_the_direct_light(spheres):
    result = render(spheres, RenderSettings(photons=5000, mode="photons", **SMALL))
    assert line(result, "direct light:") == ("direct light: left out (mode photons shows "
                                             "the map alone)")
    assert not result.components["direct"].any() and result.caustic_map is None


def lamp_scene(intensity=1.0, lamp_faces_up=False):
    shapes = [{"type": "rectangle", "material": "floor", "scale": 2,
               "rotate": {"axis": "x", "degrees": -90}}]
    data = {"camera": {"position": [0, 0.6, 3], "look_at": [0, 0.4, 0], "fov": 50,
                       "width": 12, "height": 12},
            "materials": {"floor": {"diffuse": 0.8}}, "shapes": shapes}
    if lamp_faces_up:
        data["materials"]["lamp"] = {"diffuse": 0.0, "emission": 5.0}
        shapes.append({"type": "rectangle", "material": "lamp", "translate": [0, 1, 0],
                       "rotate": {"axis": "x", "degrees": -90}, "scale": 0.3})
    else:
        data["lights"] = [{"position": [0, 1, 0], "intensity": intensity}]
    return scene_from_dict(data)


def test_point_lights_alone_leave_out_area_sampling():
    result = render(lamp_scene(), RenderSettings(photons=2000, **SMALL))
    assert line(result, "direct light:") == "direct light: shadow rays to 1 point light(s)"
    assert "area sampling: left out (only point lights)" in result.plan
    assert result.components["direct"].sum() > 0


def test_a_scene_that_emits_nothing_is_said():
    result = render(lamp_scene(intensity=0.0), RenderSettings(photons=2000, **SMALL))
    assert line(result, "lights:") == ("lights: every light has zero power: the scene emits "
                                       "nothing, and only emitters' own radiance can show")
    assert not result.image.any()


def test_a_light_facing_away_from_everything_is_said():
    result = render(lamp_scene(lamp_faces_up=True), RenderSettings(photons=3000, **SMALL))
    assert line(result, "photons:") == ("photons: none of the 3,000 emitted met a surface: "
                                        "the lights face away from everything")
    assert not result.image.any()
    lit = render(load_scene("cornell"), RenderSettings(photons=3000, **SMALL))
    assert not any(text.startswith("photons:") for text in lit.plan)


def test_photons_0_leaves_the_global_map_out_and_the_caustic_map_in(spheres):
    # The caustic map is its own pass: with no global photons it is still built, and the
    # plan says so (and says what is left out)
    result = render(spheres, RenderSettings(photons=0, caustic_photons=3000, **SMALL))
    assert line(result, "global photon map:") == "global photon map: left out (photons is 0)"
    assert line(result, "caustic map:").startswith("caustic map: 3,000 photons aimed at")
    assert result.photon_map is None and len(result.caustic_map) > 0
    assert result.components["caustics"].any() and not result.components["indirect"].any()
    nothing = render(spheres, RenderSettings(photons=0, caustic_photons=0, **SMALL))
    assert line(nothing, "caustic map:") == ("caustic map: left out (caustic_photons is 0, "
                                             "and photons too): no caustics")
    assert nothing.caustic_map is None and not nothing.components["caustics"].any()


def test_no_diffuse_surface_means_no_global_map():
    scene = scene_from_dict({
        "camera": {"position": [0, 0, 0.5], "look_at": [0, 0, 0], "fov": 60,
                   "width": 8, "height": 8},
        "materials": {"chrome": {"specular": 0.9}},
        "shapes": [{"type": "cube", "material": "chrome"}],
        "lights": [{"position": [0.2, 0.1, 0.3], "intensity": 1.0}]})
    result = render(scene, RenderSettings(photons=2000, **SMALL))
    assert line(result, "global photon map:") == ("global photon map: left out (no diffuse "
                                                  "surface to store photons on)")
    assert result.photon_map is None and result.photon_stats is None


@pytest.mark.slow
def test_caustic_photons_0_still_puts_the_caustic_under_the_glass_sphere(spheres):
    # `render cornell-spheres --caustic-photons 0` at the scene's defaults (final
    # gathering, 64 rays) at 128x128, against Mitsuba 3 (tests/data/cornell-spheres-128.npy,
    # 4096 spp). The caustic: the pixels of the lower right quarter where the caustic term
    # of the default render (500k aimed caustic photons) is over a quarter of the image
    # (40 pixels, on the floor in front of the glass sphere). Measured with seed 1: the
    # image there 1.022, 1.027, 1.023 of Mitsuba's (the aimed caustic map: 1.035, 1.041,
    # 1.038); before the global map's L S+ D photons were looked up, 82% darker. Bound: 25%.
    # About 4 minutes on 2 cores.
    reference = np.load(DATA / "cornell-spheres-128.npy").astype(np.float64)
    settings = RenderSettings.for_scene(spheres, width=128, height=128, seed=1)
    aimed = render(spheres, settings)
    caustic = (aimed.components["caustics"].sum(axis=2)
               > 0.25 * aimed.image.sum(axis=2))
    caustic[:64] = False
    caustic[:, :64] = False
    assert caustic.sum() >= 20
    without = render(spheres, RenderSettings.for_scene(spheres, width=128, height=128, seed=1,
                                                       caustic_photons=0))
    assert line(without, "caustics:").startswith("caustics: ")
    ratio = without.image[caustic].mean(axis=0) / reference[caustic].mean(axis=0)
    assert np.all(np.abs(ratio - 1) < 0.25), ratio
