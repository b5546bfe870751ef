"""The program's defaults: candidate settings, error and seconds, over scenes users bring.

A scene file without a ``[render]`` table (a user's TOML, a bare OBJ) renders at the
program's defaults, ``photonmap.settings.DEFAULTS``. This benchmark is where they come
from: the candidate of the lowest geometric mean of error x seconds among those that
reach the bound on every diffuse box (docs/error-vs-time.md). It renders
every scene of ``SCENES`` with its ``[render]`` table taken away, at every candidate of
``CANDIDATES``, in this process (``workers=1``, so CPU seconds count all of the work and
the candidates share the machine's load over the same stretch of time), and prints

1. for each scene, each candidate's relative MSE ``mean((x - ref)^2 / (ref^2 + 0.01))``
   against an independent reference, its CPU seconds, their product (at equal seconds a
   method's error is proportional to it), and the three over the first candidate's;
2. the table of scenes against candidates, relative MSE / CPU seconds in each cell;
3. each candidate's geometric means over the scenes of those three ratios, and its worst
   error on the diffuse boxes against the bound 0.0015;
4. with ``--shipped``: each shipped scene at its own ``[render]`` table, over the first
   candidate and over the program's defaults (the keys a table leaves out come from
   them), so that a scene relying on the defaults is seen not to get worse.

The scenes: the shipped ones (``scenes/*.toml``); the public OBJ files of
``tests/data/obj`` with their TOML cameras, and McGuire's CornellBox-Original as a bare
OBJ (framed by ``obj_scene``); and two of many small triangles, written into the cache
(``fine-cornell``: cornell.toml's triangles each cut into a grid of 2 cm triangles by
``tests/data/obj/write_fine_cornell.py``, 270,016 in all; ``cornell-dense``: cornell's
room with a diffuse icosphere of 81,920 triangles in place of the boxes).

The references, each independent of photonmap's photon maps:

- closed forms (``photonmap.measure.closed_form``): furnace, plane-point, plane-square;
- Mitsuba 3 images in ``tests/data`` (cornell, cornell-spheres, the OBJ files'; their
  READMEs give their spp and noise); fine-cornell is cornell's triangles, so cornell's
  image is its reference too;
- Mitsuba 3 images this script renders with ``--references`` into the cache (outside the
  repository; ``--cache``, default ``~/.cache/photonmap/defaults``): ball-lens,
  caustic-ring, pepper-shaker, the bare OBJ and cornell-dense, each the mean of runs of
  different seeds, its own relative MSE estimated from the even and the odd runs.

A reference's own noise is in every figure measured against it (it adds its relative MSE
to each, about; the column "ref." gives it), the same for every candidate of a scene.

    pip install mitsuba
    python benchmarks/defaults.py --references          # once: the cached references
    python benchmarks/defaults.py                       # every scene and candidate, 2 seeds
    python benchmarks/defaults.py --scenes cornell fine-cornell --candidates 0 3 --seeds 1
    python benchmarks/defaults.py --shipped             # and the shipped scenes' own tables
"""

import argparse
import importlib.util
import json
import math
import os
import sys
import time
import tomllib
from dataclasses import fields, replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from pipeline import machine  # noqa: E402

from photonmap import RenderSettings, load_scene, render  # noqa: E402
from photonmap.measure.closed_form import exact_image  # noqa: E402
from photonmap.measure.converge import block_average  # noqa: E402
from photonmap.scene import SCENE_DIR, list_scenes  # noqa: E402
from photonmap.scene.read import scene_from_dict  # noqa: E402
from photonmap.support.image import RELATIVE_OFFSET, relative_mse  # noqa: E402
from scipy.ndimage import maximum_filter  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
OBJ = DATA / "obj"
DEFAULT_CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "photonmap" / "defaults"
BOUND = 0.0015                  # relative MSE the diffuse boxes must reach (issue 21)

# The candidates: every setting that differs between them written out, so that a row
# does not depend on RenderSettings' defaults; the last is those defaults themselves.
DIRECT = dict(photons=200_000, k=100, spp=16, gather_spp=4, gather_rays=0,
              caustic_photons=200_000, caustic_k=40)
CANDIDATES = [
    ("direct look-up, 16 spp", DIRECT),
    ("direct look-up, 64 spp", dict(DIRECT, spp=64)),
    ("cornell's table: 32 rays, 64 spp, 4 gathering", dict(DIRECT, spp=64, gather_rays=32)),
    ("cornell-spheres' table: 64 rays, 500k caustic", dict(DIRECT, spp=64, gather_rays=64,
                                                          caustic_photons=500_000)),
    ("32 rays, 32 spp", dict(DIRECT, spp=32, gather_rays=32)),
    ("16 rays, 64 spp", dict(DIRECT, spp=64, gather_rays=16)),
    ("32 rays, 64 spp, 500k caustic", dict(DIRECT, spp=64, gather_rays=32,
                                           caustic_photons=500_000)),
    ("32 rays, 64 spp, 500k photons", dict(DIRECT, spp=64, gather_rays=32,
                                           photons=500_000)),
    ("32 rays, 64 spp, 1M photons", dict(DIRECT, spp=64, gather_rays=32,
                                         photons=1_000_000)),
    ("32 rays, 32 spp, 500k photons", dict(DIRECT, spp=32, gather_rays=32,
                                           photons=500_000)),
    ("32 rays, 64 spp, 500k photons, 500k caustic", dict(DIRECT, spp=64, gather_rays=32,
                                                        photons=500_000,
                                                        caustic_photons=500_000)),
    ("64 rays, 64 spp, 2 gathering, 500k photons", dict(DIRECT, spp=64, gather_spp=2,
                                                       gather_rays=64, photons=500_000)),
]
DEFAULTS_LABEL = "the program's defaults (photonmap.settings.DEFAULTS)"

# The scenes: label -> (how to load it, its reference, is it a diffuse box?)
# A reference is "closed form", a path in tests/data with its own noise, or "mitsuba"
# (rendered into the cache by --references with the spp given).
SCENES = {
    "cornell": ("cornell", (DATA / "cornell-256.npy", 4e-5), True),
    "cornell-spheres": ("cornell-spheres", (DATA / "cornell-spheres-256.npy", 2.7e-4), False),
    "furnace": ("furnace", "closed form", False),
    "plane-point": ("plane-point", "closed form", False),
    "plane-square": ("plane-square", "closed form", False),
    "ball-lens": ("ball-lens", ("mitsuba", 16384), False),
    "caustic-ring": ("caustic-ring", ("mitsuba", 1024, "caustics left out"), False),
    "pepper-shaker": ("pepper-shaker", ("mitsuba", 1024, "caustics left out"), False),
    "CornellBox-Original": (OBJ / "CornellBox-Original.toml",
                            (OBJ / "CornellBox-Original-mitsuba.npy", 3e-5), True),
    "cornell_box": (OBJ / "cornell_box.toml", (OBJ / "cornell_box-mitsuba.npy", 5.2e-4), False),
    "CornellBox-Original.obj": (OBJ / "CornellBox-Original.obj", ("mitsuba", 4096), True),
    "fine-cornell": ("fine-cornell", (DATA / "cornell-256.npy", 4e-5), True),
    "cornell-dense": ("cornell-dense", ("mitsuba", 4096), True),
}
# cornell_box is a box, but every white surface emits and reflects all (Kd 1, Ke 1):
# not a diffuse box of the shipped kind, so the bound is not asked of it.
# cornell-archive.toml is left out: it renders cornell.toml's image bit for bit.
MITSUBA_RUNS = 8
NOISY_PIXEL = 1e-3              # a reference pixel's own relative MSE above which it is
MARGIN = 4                      # left out, with the pixels within MARGIN of it
CAUSTIC_SHARE = 0.02            # so is a pixel whose caustic term is this share of it
OFFSET_RADIANCE = 0.1           # (of its radiance + this, sqrt of relative_mse's offset)


def fine_cornell(cache):
    """fine-cornell.toml, written into the cache by tests/data/obj/write_fine_cornell.py."""
    path = cache / "fine-cornell" / "fine-cornell.toml"
    if not path.exists():
        spec = importlib.util.spec_from_file_location("write_fine_cornell",
                                                      OBJ / "write_fine_cornell.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        module.write_fine_cornell(path.parent)
    return load_scene(path)


def cornell_dense(cache):
    """cornell.toml's room, its two boxes replaced by a white icosphere of 81,920
    triangles (radius 0.45 m, on the floor), no [render] table."""
    with open(SCENE_DIR / "cornell.toml", "rb") as file:
        data = tomllib.load(file)
    data.pop("render")
    data["shapes"] = [shape for shape in data["shapes"] if shape["type"] != "cube"]
    data["shapes"].append({"name": "dense sphere", "type": "sphere", "material": "white",
                           "center": [0.1, -0.55, -0.1], "radius": 0.45,
                           "subdivisions": 6})
    return scene_from_dict(data, path=cache / "cornell-dense.toml")


def load(label, cache):
    """The scene of ``label`` with its [render] table taken away."""
    source = SCENES[label][0]
    if source == "fine-cornell":
        return fine_cornell(cache)
    if source == "cornell-dense":
        return cornell_dense(cache)
    return replace(load_scene(source), render={})


def reference(label, scene, cache):
    """What ``label`` is measured against: (image (h, w, 3) float64 at the scene camera's
    size, its own relative MSE, the (h, w) bool pixels measured)."""
    kind = SCENES[label][1]
    height, width = scene.camera.height, scene.camera.width
    everywhere = np.ones((height, width), dtype=bool)
    if kind == "closed form":
        return exact_image(scene, width, height), 0.0, everywhere
    if kind[0] == "mitsuba":
        path = cache / f"{label}-mitsuba.npy"
        if not path.exists():
            raise SystemExit(f"{label}: no reference in {cache}; run with --references")
        image = np.load(path).astype(np.float64)
        if len(kind) == 2:
            noise = json.loads(path.with_suffix(".json").read_text())["noise"]
            return image, noise, everywhere
        # A caustic of a small light is what a path tracer finds last: its pixels (where
        # photonmap's caustic term at the scene's own table, with what is seen in mirrors
        # and glass, is CAUSTIC_SHARE of the reference or more) are left out, with a
        # margin, and so is any pixel the reference's runs disagree on
        variance = np.load(path.with_name(f"{label}-mitsuba-variance.npy"))
        own = (variance / (image**2 + RELATIVE_OFFSET)).max(axis=2)      # (h, w)
        caustics = np.load(cache / f"{label}-caustics.npy").max(axis=2)
        left_out = (own > NOISY_PIXEL) | (caustics > CAUSTIC_SHARE * (image.max(axis=2)
                                                                       + OFFSET_RADIANCE))
        measured = ~maximum_filter(left_out, size=2 * MARGIN + 1)
        return image, float(np.mean(own[measured])), measured
    path, noise = kind
    image = np.load(path).astype(np.float64)
    # A block mean of f x f pixels has about 1/f^2 of their noise
    factor = image.shape[0] / height
    return block_average(image, height, width, path), noise / factor**2, everywhere


def make_references(labels, cache):
    """Render the Mitsuba references the cache lacks (``pip install mitsuba``)."""
    from photonmap.measure import mitsuba
    for label in sorted(labels, key=lambda label: not SCENES[label][2]):   # boxes first
        kind = SCENES[label][1]
        path = cache / f"{label}-mitsuba.npy"
        caustics = cache / f"{label}-caustics.npy"
        if len(kind) == 3 and not caustics.exists():
            # Where the caustics are: photonmap's caustic term at the scene's own table,
            # and all that is seen in its mirrors and glass (caustics among it)
            scene = load_scene(SCENES[label][0])
            result = render(scene, RenderSettings.for_scene(scene, workers=1))
            cache.mkdir(parents=True, exist_ok=True)
            np.save(caustics, result.components["caustics"] + result.components["specular"])
        if not (isinstance(kind, tuple) and kind[0] == "mitsuba") or path.exists():
            continue
        scene = load(label, cache)
        spp = kind[1]
        loaded = mitsuba.load(scene)
        start = time.perf_counter()
        images = [mitsuba.render(loaded, spp // MITSUBA_RUNS, seed=run)[0]
                  for run in range(MITSUBA_RUNS)]
        seconds = time.perf_counter() - start
        mean = np.mean(images, axis=0)
        noise = relative_mse(np.mean(images[0::2], axis=0), np.mean(images[1::2], axis=0)) / 4
        cache.mkdir(parents=True, exist_ok=True)
        np.save(path, mean.astype(np.float32))
        variance = np.var(images, axis=0, ddof=1) / MITSUBA_RUNS     # of the mean, per pixel
        np.save(path.with_name(f"{label}-mitsuba-variance.npy"), variance.astype(np.float32))
        about = dict(spp=spp, runs=MITSUBA_RUNS, seeds=list(range(MITSUBA_RUNS)),
                     seconds=round(seconds, 1), noise=noise,
                     size=[scene.camera.width, scene.camera.height],
                     load_average=os.getloadavg()[0],
                     channel_means=np.round(mean.mean(axis=(0, 1)), 5).tolist())
        path.with_suffix(".json").write_text(json.dumps(about, indent=1))
        print(f"{label}: Mitsuba 3 {scene.camera.width}x{scene.camera.height}, {spp} spp in "
              f"{MITSUBA_RUNS} runs, {seconds:.0f} s, its own relative MSE about {noise:.2g}; "
              f"wrote {path}", flush=True)


def program_defaults():
    """The candidate settings of the program's defaults: what a scene without a [render]
    table gets."""
    defaults = RenderSettings.for_scene(replace(load_scene("cornell"), render={}))
    return {name: getattr(defaults, name) for name in DIRECT}


def measure(scene, image_reference, measured, settings, seeds):
    """Mean relative MSE (over the ``measured`` pixels) and mean CPU seconds of renders at
    ``settings``, one per seed."""
    errors, seconds = [], []
    for seed in seeds:
        chosen = RenderSettings.for_scene(scene, seed=seed, workers=1, **settings)
        cpu = time.process_time()
        image = render(scene, chosen).image
        seconds.append(time.process_time() - cpu)
        if not np.all(np.isfinite(image)):
            raise SystemExit(f"{scene.name}: NaN or Inf in the image at {settings}")
        errors.append(relative_mse(image[measured], image_reference[measured]))
    return float(np.mean(errors)), float(np.mean(seconds))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cache", type=Path, default=DEFAULT_CACHE,
                        help="where the written scenes and the Mitsuba references are kept")
    parser.add_argument("--references", action="store_true",
                        help="render the Mitsuba references the cache lacks, then stop")
    parser.add_argument("--scenes", nargs="*", default=list(SCENES), choices=list(SCENES))
    parser.add_argument("--candidates", nargs="*", type=int,
                        default=list(range(len(CANDIDATES) + 1)),
                        help=f"candidate numbers (0-{len(CANDIDATES)}; "
                             f"{len(CANDIDATES)}: the program's defaults)")
    parser.add_argument("--seeds", nargs="*", type=int, default=[1, 2])
    parser.add_argument("--shipped", action="store_true",
                        help="also the shipped scenes at their own [render] tables")
    arguments = parser.parse_args()
    cache = arguments.cache
    if arguments.references:
        make_references(arguments.scenes, cache)
        return
    candidates = CANDIDATES + [(DEFAULTS_LABEL, program_defaults())]
    print(f"machine: {machine()}")
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"seeds {arguments.seeds}, one process (workers=1); CPU seconds of render() "
          "alone; every scene without its [render] table")
    print("candidates (the settings not given are the program's defaults; gather_spp is "
          "the samples of a pixel that look up the maps):")
    for number, (label, settings) in enumerate(candidates):
        if number in arguments.candidates:
            print(f"  {number:2d} {label}: "
                  + ", ".join(f"{key} {value:,}" if value is not None else f"{key} None"
                              for key, value in settings.items()))
    table = {}                                   # (scene, candidate number) -> (error, s)
    noises = {}
    for label in arguments.scenes:
        scene = load(label, cache)
        image_reference, noises[label], measured = reference(label, scene, cache)
        left_out = "" if measured.all() else (f"; {1 - measured.mean():.0%} of the pixels, "
                                              "the caustics, left out")
        print(f"\n{label} ({len(scene.triangles):,} triangles, "
              f"{scene.camera.width}x{scene.camera.height}; reference's own relative MSE "
              f"{noises[label]:.1e}{left_out}):")
        print(f"  {'':<50}{'rel. MSE':>9} {'CPU s':>6} {'product':>9}   "
              f"over the first: {'error':>6} {'s':>5} {'product':>7}")
        first = None
        for number in arguments.candidates:
            name, settings = candidates[number]
            error, seconds = measure(scene, image_reference, measured, settings,
                                     arguments.seeds)
            table[label, number] = (error, seconds)
            first = first or (error, seconds)
            print(f"  {number:2d} {name:<47}{error:9.2e} {seconds:6.1f} {error * seconds:9.2e}"
                  f"   {'':>15} {error / first[0]:6.2f} {seconds / first[1]:5.2f} "
                  f"{error * seconds / (first[0] * first[1]):7.2f}", flush=True)
    print_matrix(table, arguments.scenes, arguments.candidates, noises)
    print_summary(table, arguments.scenes, arguments.candidates, candidates)
    if arguments.shipped:
        shipped(candidates[0][1], arguments.seeds, cache)
    print(f"\nload average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


def print_matrix(table, labels, numbers, noises):
    print("\nrelative MSE / CPU seconds (mean of the seeds); ref.: the reference's own "
          "relative MSE")
    print(f"{'scene':<24}{'ref.':>8}" + "".join(f"{number:>15d}" for number in numbers))
    for label in labels:
        cells = "".join(f"{table[label, n][0]:9.2e}/{table[label, n][1]:5.1f}"
                        for n in numbers)
        print(f"{label:<24}{noises[label]:8.1e}{cells}")


def print_summary(table, labels, numbers, candidates):
    first = numbers[0]
    boxes = [label for label in labels if SCENES[label][2]]
    print(f"\nover candidate {first}, geometric means over the {len(labels)} scenes; worst "
          f"relative MSE on the diffuse boxes ({', '.join(boxes)}), bound {BOUND}")
    print(f"  {'':<50}{'error':>7} {'s':>6} {'product':>8} {'worst box':>10}")
    for number in numbers:
        ratios = np.array([[table[label, number][0] / table[label, first][0],
                            table[label, number][1] / table[label, first][1]]
                           for label in labels])
        error, seconds = np.exp(np.mean(np.log(ratios), axis=0))
        worst = max((table[label, number][0] for label in boxes), default=math.nan)
        print(f"  {number:2d} {candidates[number][0]:<47}{error:7.3f} {seconds:6.2f} "
              f"{error * seconds:8.3f} {worst:10.5f}")


def shipped(first_settings, seeds, cache):
    """Each shipped scene at its own [render] table over the first candidate, and over
    the program's defaults."""
    print("\nthe shipped scenes at their own [render] tables: over candidate 0, and over "
          "the program's defaults")
    print(f"  {'scene':<18}{'table over 0':>22}{'table over defaults':>24}  settings that differ")
    for name, _ in list_scenes():
        if name not in SCENES:
            continue
        scene = load_scene(name)
        image_reference, _, measured = reference(name, scene, cache)
        over_first = {**first_settings, **scene.render}
        cells = []
        for settings in (over_first, {}):
            error, seconds = measure(scene, image_reference, measured, settings, seeds)
            cells.append(f"{error:11.2e} {seconds:6.1f} s")
        first = RenderSettings.for_scene(scene, **over_first)
        defaults = RenderSettings.for_scene(scene)
        differ = [f"{field.name} {getattr(first, field.name)} -> "
                  f"{getattr(defaults, field.name)}" for field in fields(RenderSettings)
                  if getattr(first, field.name) != getattr(defaults, field.name)]
        print(f"  {name:<18}{cells[0]:>22}{cells[1]:>24}  {'; '.join(differ) or 'none'}",
              flush=True)


if __name__ == "__main__":
    main()
