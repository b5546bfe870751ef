"""The program's defaults: where a scene's settings come from, and how well they render.

A scene without a ``[render]`` table, a user's TOML or a bare OBJ, renders at the
program's defaults (``photonmap.settings.DEFAULTS``, chosen by ``benchmarks/defaults.py``
over the shipped scenes, the public OBJ files and scenes of many small triangles; its
table is on docs/error-vs-time.md); a scene's own table wins over them key by key, and
the options given win over both. The plan's first line says which. The error checks
render McGuire's box from a TOML without a table, and cornell's box cut into many small
triangles, at the program's defaults against independent references (Mitsuba 3) and
hold them to the bound the shipped scenes reach, relative MSE 0.0015 on diffuse boxes.
(McGuire's box as a bare OBJ is framed by another camera, for which no reference is
committed: benchmarks/defaults.py measures it against a cached Mitsuba 3 image.)
"""

import importlib.util
from pathlib import Path

import numpy as np

from photonmap import RenderSettings, load_scene, render
from photonmap.__main__ import build_parser, main
from photonmap.commands import settings_from
from photonmap.plan import make_plan
from photonmap.measure.converge import block_average
from photonmap.settings import DEFAULTS, program_default
from photonmap.support.image import relative_mse

DATA = Path(__file__).parent / "data"
OBJ_DATA = DATA / "obj"
BOUND = 0.0015
MCGUIRE_CAMERA = {"position": [0, 0.995, 3.9], "look_at": [0, 0.995, 0], "up": [0, 1, 0],
                  "fov": 39.3077, "width": 128, "height": 128}   # CornellBox-Original.toml's


def user_toml(folder, obj_file, camera, render_table=""):
    """A user's own scene file: a camera and one mesh line, and ``render_table`` (TOML
    lines of a [render] table, or none)."""
    path = Path(folder) / "mine.toml"
    lines = ["[camera]"]
    lines += [f"{key} = {value!r}" for key, value in camera.items()]
    lines += ["", "[[shapes]]", 'name = "model"', 'type = "mesh"']
    lines += [f"file = '{obj_file}'", ""]                      # a TOML literal string
    if render_table:
        lines += ["[render]", render_table, ""]
    path.write_text("\n".join(lines))
    return path


def mcguire_toml(folder, render_table=""):
    return user_toml(folder, OBJ_DATA / "CornellBox-Original.obj", MCGUIRE_CAMERA,
                     render_table)


def plan_line(scene, **overrides):
    settings = RenderSettings.for_scene(scene, **overrides).resolved(scene)
    return make_plan(scene, settings).lines[0]


# Where the settings come from: the program's defaults < the scene's table < the options

def test_the_defaults_are_settings_and_not_the_plain_methods():
    # DEFAULTS names settings that exist, and differs from the dataclass's field defaults
    # (the plain method that code building its own settings starts from) where it says
    plain = RenderSettings()
    assert set(DEFAULTS) <= set(RenderSettings.__dataclass_fields__)
    assert "workers" not in DEFAULTS
    assert any(getattr(plain, name) != value for name, value in DEFAULTS.items())
    for name in RenderSettings.__dataclass_fields__:
        if name != "workers":
            assert program_default(name) == DEFAULTS.get(name, getattr(plain, name))


def test_defaults_then_the_table_then_the_options_key_by_key(tmp_path):
    bare = load_scene(mcguire_toml(tmp_path))
    assert bare.render == {}
    settings = RenderSettings.for_scene(bare)
    assert {name: getattr(settings, name) for name in DEFAULTS} == DEFAULTS
    assert "max_depth" not in DEFAULTS
    assert settings.max_depth == RenderSettings().max_depth   # not in DEFAULTS: the field's
    # A table of two keys: those from it, every other from the program's defaults
    table_spp = DEFAULTS["spp"] + 7
    scene = load_scene(mcguire_toml(tmp_path, f"spp = {table_spp}\nk = 37"))
    settings = RenderSettings.for_scene(scene)
    assert settings.spp == table_spp and settings.k == 37
    for name, value in DEFAULTS.items():
        if name not in ("spp", "k"):
            assert getattr(settings, name) == value, name
    # The options over both; an option not given (None) leaves the table's value
    settings = RenderSettings.for_scene(scene, spp=3, gather_rays=5, k=None)
    assert settings.spp == 3 and settings.gather_rays == 5 and settings.k == 37
    assert settings.photons == DEFAULTS["photons"]


def test_the_command_line_takes_its_settings_from_the_scene(tmp_path):
    # What render (and render --seconds, whose budget scales these) starts from
    scene = load_scene(mcguire_toml(tmp_path, "k = 37"))
    parser = build_parser()
    arguments = parser.parse_args(["render", "mine.toml"])
    assert settings_from(arguments, scene) == RenderSettings.for_scene(scene)
    arguments = parser.parse_args(["render", "mine.toml", "--spp", "3", "--workers", "1"])
    assert settings_from(arguments, scene) == RenderSettings.for_scene(scene, spp=3,
                                                                         workers=1)


# The plan's line: where they came from, true in each case

def test_the_plan_says_the_programs_defaults_for_a_toml_without_a_table(tmp_path):
    scene = load_scene(mcguire_toml(tmp_path))
    assert plan_line(scene) == "settings: the program's defaults"
    other_spp = DEFAULTS["spp"] // 2
    assert plan_line(scene, spp=other_spp, seed=3) == (
        f"settings: the program's defaults; changed by the options: spp {other_spp}, "
        "seed 3")
    # an option equal to what the scene gives changes nothing, and workers never does
    assert plan_line(scene, spp=DEFAULTS["spp"], workers=1) == (
        "settings: the program's defaults")
    # settings built from RenderSettings() itself, the plain method: the plan names
    # what differs from the program's defaults
    plain = make_plan(scene, RenderSettings(workers=1).resolved(scene)).lines[0]
    differ = [name for name, value in DEFAULTS.items()
              if getattr(RenderSettings().resolved(scene), name) != value]
    assert plain.startswith("settings: the program's defaults; changed by the options: ")
    assert [words.split()[0] for words in plain.split(": ")[-1].split(", ")] == differ


def test_the_plan_says_the_programs_defaults_for_a_bare_obj():
    scene = load_scene(OBJ_DATA / "CornellBox-Original.obj")
    assert scene.render == {}
    assert plan_line(scene) == "settings: the program's defaults"
    assert plan_line(scene, photons=50_000) == (
        "settings: the program's defaults; changed by the options: photons 50,000")


def test_the_plan_says_a_shipped_scenes_table_and_the_options_over_it():
    cornell = load_scene("cornell")
    table = [name for name in cornell.render]
    assert table == ["photons", "k", "spp", "gather_spp", "gather_rays"]
    assert plan_line(cornell) == ("settings: the scene's [render] table (photons, k, spp, "
                                  "gather_spp, gather_rays), the program's defaults for "
                                  "the rest")
    # --spp given: the table no longer gives spp, the options do
    other_spp = cornell.render["spp"] // 4
    assert plan_line(cornell, spp=other_spp) == (
        "settings: the scene's [render] table (photons, k, gather_spp, gather_rays), the "
        f"program's defaults for the rest; changed by the options: spp {other_spp}")


def test_the_command_lines_plan_opens_with_the_settings_line(tmp_path, capsys):
    # A tiny render of the user's TOML through the command line, its options given
    path = mcguire_toml(tmp_path)
    status = main(["render", str(path), "--size", "8x8", "--photons", "2000", "--spp", "1",
                   "--workers", "1", "--no-progress", "--out", str(tmp_path / "mine.png")])
    assert status == 0
    printed = capsys.readouterr().out.splitlines()
    line = printed[printed.index("plan:") + 1].strip()
    assert line == ("settings: the program's defaults; changed by the options: photons "
                    "2,000, spp 1, gather_spp 1, width 8, height 8")


# The error at the program's defaults

def test_mcguires_box_from_a_toml_without_a_table_reaches_the_bound(tmp_path):
    # CornellBox-Original.obj with its MTL as written (its boxes glossy), from a TOML of
    # the user's own (CornellBox-Original.toml's camera, 128x128, and the mesh; no
    # [render]), at the program's defaults, against Mitsuba 3 (tests/data/obj/README.md)
    scene = load_scene(mcguire_toml(tmp_path))
    reference = np.load(OBJ_DATA / "CornellBox-Original-mitsuba.npy").astype(np.float64)
    result = render(scene, RenderSettings.for_scene(scene, workers=2))
    assert result.plan[0] == "settings: the program's defaults"
    assert reference.shape == result.image.shape
    assert np.all(np.isfinite(result.image))
    assert relative_mse(result.image, reference) <= BOUND


def test_mcguires_box_as_a_bare_obj_reaches_the_bound():
    # CornellBox-Original.obj given alone: no scene file, photonmap's framing of a bare
    # OBJ and the program's defaults, against Mitsuba 3 rendering the same reading of it
    # (tests/data/obj/README.md), block-averaged to 128x128 to keep the test short
    scene = load_scene(OBJ_DATA / "CornellBox-Original.obj")
    reference = np.load(OBJ_DATA / "CornellBox-Original-bare-mitsuba.npy").astype(np.float64)
    assert reference.shape == (scene.camera.height, scene.camera.width, 3)
    settings = RenderSettings.for_scene(scene, width=128, height=128)
    result = render(scene, settings)
    assert result.plan[0] == ("settings: the program's defaults; changed by the options: "
                              "width 128, height 128")
    assert np.all(np.isfinite(result.image))
    assert relative_mse(result.image, block_average(reference, 128, 128, "reference")) <= BOUND


def write_fine_cornell(folder):
    spec = importlib.util.spec_from_file_location("write_fine_cornell",
                                                  OBJ_DATA / "write_fine_cornell.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.write_fine_cornell(folder)


def test_many_small_triangles_without_a_table_reach_the_bound(tmp_path):
    # cornell.toml's box as 270,016 triangles of 2 cm (write_fine_cornell.py), no
    # [render] table: a triangle receives fewer photons than a texel is meant to hold,
    # the scene on which cornell's own table misses the bound (docs/error-vs-time.md).
    # Its surfaces are cornell.toml's, so Mitsuba's cornell-256.npy is its reference.
    scene = load_scene(write_fine_cornell(tmp_path))
    assert len(scene.triangles) == 270_016 and scene.render == {}
    reference = np.load(DATA / "cornell-256.npy").astype(np.float64)
    result = render(scene, RenderSettings.for_scene(scene))
    assert result.plan[0] == "settings: the program's defaults"
    assert np.all(np.isfinite(result.image))
    assert relative_mse(result.image, reference) <= BOUND


def test_a_time_budgets_plan_says_what_it_changed(tmp_path, capsys):
    # render --seconds scales the scene's photons and samples per pixel: the budget's
    # line first, then the settings line naming what the budget changed
    path = mcguire_toml(tmp_path)
    status = main(["render", str(path), "--size", "16x16", "--seconds", "2", "--workers",
                   "1", "--no-progress", "--out", str(tmp_path / "mine.png")])
    assert status == 0
    printed = capsys.readouterr().out.splitlines()
    start = printed.index("plan:")
    assert printed[start + 1].strip().startswith("time budget 2 s: ")
    line = printed[start + 2].strip()
    assert line.startswith("settings: the program's defaults; changed by the options: "
                           "photons ")
    changed = [words.split()[0] for words in line.split(": ")[-1].split(", ")]
    assert "spp" in changed and changed[-2:] == ["width", "height"]
