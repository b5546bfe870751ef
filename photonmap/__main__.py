"""The command line: ``python -m photonmap render cornell``.

Sub-commands:

- ``render SCENE``: render a scene to a PNG, with the linear image beside it (.exr,
  .npy, .hdr), a progress bar, and a table of the plan and the seconds each pass took;
- ``render SCENE --seconds S``: the same, its work (photons, samples per pixel) scaled to
  end after S seconds by a short calibration (``photonmap/measure/budget.py``);
- ``render SCENE --progressive --passes N --seconds S``: stochastic progressive photon
  mapping (``photonmap/measure/progressive.py``) instead of Jensen's two passes;
- ``reference SCENE --spp N``: the unbiased reference path tracer
  (``photonmap/measure/reference.py``), the ground truth where a scene has no closed form;
- ``converge SCENE``: every method at growing effort against the exact answer or a
  reference, as a CSV table and a log-log plot of error against seconds
  (``photonmap/measure/converge.py``);
- ``scenes``: list the scenes that ``render`` finds by name;
- ``assignment STEP --out my_STEP.py``: write a lecture step's module with the bodies of
  its physics taken out, for a student to fill in (see ``photonmap/teach/assignment.py``);
- ``check STEP my_STEP.py``: grade a student's module function by function, each with the
  reference standing in for the others (see ``photonmap/checks/``).

A scene that cannot be rendered stops the command before any photon is traced, with one
line naming the file, the entry and the reason, and exit status 2.

This module is the argument table; what each sub-command then does is in
``photonmap/commands.py``.
"""

import argparse
import os
import sys

from .commands import (command_assignment, command_check, command_converge,
                       command_reference, command_render, command_scenes)
from .gather import FILTERS
from .plan import MODES
from .scene import SceneError
from .settings import program_default
from .support.memory import keep_freed_memory
from .support.parallel import WorkersError

def image_size(text):
    """``256x256`` -> (256, 256), for --size."""
    try:
        width, height = (int(part) for part in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--size {text!r}: expected WIDTHxHEIGHT, "
                                         "like 256x256") from None
    if width < 1 or height < 1:
        raise argparse.ArgumentTypeError(f"--size {text!r}: width and height must be at "
                                         "least 1 pixel")
    return width, height


def whole_number(text):
    """A whole number of at least 0 (``200_000`` reads too), for counts where 0 means
    none: --photons, --caustic-photons, --gather-rays, --seed."""
    try:
        value = int(text.replace("_", ""))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must not be negative")
    return value


def positive_int(text):
    """A whole number of at least 1, for what cannot be none: --spp, --k, --workers, ..."""
    value = whole_number(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be at least 1")
    return value


def add_render_options(parser):
    """The options every command that renders shares."""
    parser.add_argument("scene", help="a scene name (see `python -m photonmap scenes`) or "
                                      "the path of a .toml scene file")
    parser.add_argument("--photons", type=whole_number, metavar="N",
                        help="photons emitted for the global photon map "
                             f"(default: the scene's [render] table, else "
                             f"{program_default('photons')})")
    parser.add_argument("--k", type=positive_int, metavar="K",
                        help="photons in each radiance estimate, and with final "
                             "gathering about that many in each texel (default: the "
                             f"scene's, else {program_default('k')})")
    parser.add_argument("--spp", type=positive_int, metavar="S",
                        help="jittered samples per pixel (default: the scene's, else "
                             f"{program_default('spp')})")
    parser.add_argument("--gather-spp", type=positive_int, metavar="G",
                        help="how many of the samples per pixel look up the photon map "
                             f"(default: the scene's, else {program_default('gather_spp')})")
    parser.add_argument("--max-radius", type=float, metavar="R",
                        help="the largest gather radius in scene units "
                             "(default: 0.1 x the scene's size)")
    parser.add_argument("--caustic-photons", type=whole_number, metavar="N",
                        help="photons aimed at mirrors and glass for the caustic map "
                             f"(default: the scene's, else {program_default('caustic_photons')}; "
                             "0: no caustic map)")
    parser.add_argument("--gather-rays", type=whole_number, metavar="N",
                        help="final-gathering rays per gather point (default: the "
                             f"scene's, else {program_default('gather_rays')}; 0: the "
                             "global map is looked up directly)")
    parser.add_argument("--filter", choices=FILTERS, help="the gather filter "
                                                          "(default: box)")
    parser.add_argument("--size", type=image_size, metavar="WxH",
                        help="image size in pixels (default: the scene camera's)")
    parser.add_argument("--seed", type=whole_number, metavar="S",
                        help="the seed every random number comes from (default: 1); the "
                             "same seed gives the same image")
    add_worker_options(parser)
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bars (they go to stderr)")


def add_worker_options(parser):
    parser.add_argument("--workers", type=positive_int, metavar="W",
                        help="local processes (default: all cores; 1: this process "
                             "alone); the image does not depend on it")
    parser.add_argument("--cluster", metavar="ADDRESS",
                        help="the passes on the Dask scheduler at ADDRESS, or 'local': a "
                             "cluster of --workers processes here (photonmap[cluster])")


class OneLineParser(argparse.ArgumentParser):
    """argparse, but a bad option is one line on stderr (no usage block), exit status 2."""

    def error(self, message):
        self.exit(2, f"photonmap: error: {message} (see {self.prog} --help)\n")


def build_parser():
    parser = OneLineParser(
        prog="python -m photonmap",
        description="Jensen's photon mapping in NumPy: render the scenes of the course.")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    render_parser = commands.add_parser(
        "render", help="render a scene to a PNG (and .exr, .npy, .hdr beside it)",
        description="Render SCENE with photon mapping: pass 1 shoots and stores photons, "
                    "pass 2 traces from the camera with shadow rays for direct light and "
                    "the photon map for indirect light. Writes OUT (a PNG, sRGB) and the "
                    "linear float32 image beside it as .exr, .npy and .hdr, and prints the plan "
                    "and the seconds each pass took.")
    add_render_options(render_parser)
    render_parser.add_argument("--mode", choices=MODES,
                               help="what is computed: full, Jensen's render; photons, the "
                                    "global photon map alone, direct photons included "
                                    "(default: full)")
    render_parser.add_argument("--components", action="store_true",
                               help="also write each term of the image as its own image: "
                                    "OUT-emitted, -direct, -specular, -caustics, -indirect")
    render_parser.add_argument("--out", metavar="PATH",
                               help="the PNG to write (default: SCENE.png here)")
    render_parser.add_argument("--seconds", type=float, metavar="S",
                               help="a time budget for the whole run: Jensen's render "
                                    "first times two small renders, then scales the "
                                    "photons, caustic photons and samples per pixel of its "
                                    "settings to end after S seconds (the plan says what it "
                                    "chose); with --progressive, no pass starts that would "
                                    "end after S (default: none)")
    progressive = render_parser.add_argument_group(
        "progressive photon mapping",
        "--progressive renders with stochastic progressive photon mapping (Hachisuka and "
        "Jensen 2009): a photon pass after another, each pixel's radius shrinking. It "
        "uses --size, --seed, --workers, --seconds and the options below, not the "
        "others.")
    progressive.add_argument("--progressive", action="store_true",
                             help="progressive photon mapping instead of Jensen's render")
    progressive.add_argument("--passes", type=positive_int, default=64, metavar="N",
                             help="photon passes at most (default: 64)")
    progressive.add_argument("--pass-photons", type=positive_int, default=100_000,
                             metavar="N", help="photons per pass (default: 100000)")
    progressive.add_argument("--alpha", type=float, metavar="A",
                             help="the fraction of new photons kept as the radius shrinks, "
                                  "in (0, 1]; 1 keeps the radius fixed (default: 2/3)")
    render_parser.set_defaults(run=command_render)

    reference_parser = commands.add_parser(
        "reference", help="render a scene with the unbiased reference path tracer",
        description="Render SCENE with the reference path tracer (next-event estimation, "
                    "mirrors and glass followed, Russian roulette): the ground truth for "
                    "scenes without a closed form. Writes OUT (PNG) with .exr, .npy and .hdr "
                    "beside it and prints its own noise.")
    reference_parser.add_argument("scene", help="a scene name or the path of a .toml file")
    reference_parser.add_argument("--spp", type=positive_int, required=True, metavar="N",
                                  help="paths per pixel")
    reference_parser.add_argument("--out", metavar="PATH",
                                  help="the PNG to write (default: SCENE-reference.png)")
    reference_parser.add_argument("--size", type=image_size, metavar="WxH",
                                  help="image size (default: the scene camera's)")
    reference_parser.add_argument("--seed", type=whole_number, metavar="S",
                                  help="the seed (default: 1)")
    add_worker_options(reference_parser)
    reference_parser.add_argument("--no-progress", action="store_true",
                                  help="no progress bar")
    reference_parser.set_defaults(run=command_reference)

    converge_parser = commands.add_parser(
        "converge", help="error against run time for every method, as a table and a plot",
        description="Run each method at growing effort (the global map looked at "
                    "directly, Jensen's render without and with final gathering, "
                    "fixed-radius and progressive photon mapping, the path tracer) "
                    "against the scene's closed form or a reference image, print the "
                    "table as it goes, and write OUT/SCENE-converge.csv and "
                    "OUT/SCENE-converge.png (relative MSE against seconds, log-log).")
    converge_parser.add_argument("scene", help="a scene name or the path of a .toml file")
    converge_parser.add_argument("--reference", metavar="FILE",
                                 help="a .npy, .exr or .hdr reference image (default: the "
                                      "closed form, Mitsuba's tests/data/cornell-256.npy and "
                                      "cornell-spheres-256.npy for those two, else one "
                                      "path-traced now and saved in OUT)")
    converge_parser.add_argument("--out", metavar="DIR",
                                 help="the directory to write to (default: ./converge)")
    converge_parser.add_argument("--seconds", type=float, metavar="S",
                                 help="each method's time per seed: its effort grows "
                                      "while the next step fits (default: 45)")
    converge_parser.add_argument("--seeds", type=positive_int, metavar="N",
                                 help="independent runs per setting; 2 or more give bias "
                                      "and variance (default: 2)")
    converge_parser.add_argument("--methods", metavar="LIST",
                                 help="comma-separated, from photons, jensen, final-gather, "
                                      "fixed-radius, ppm, path (default: all)")
    converge_parser.add_argument("--size", type=image_size, metavar="WxH",
                                 help="image size (default: the scene camera's; a "
                                      "reference file is block-averaged to it)")
    converge_parser.add_argument("--pass-photons", type=positive_int, metavar="N",
                                 help="photons per pass of the progressive methods "
                                      "(default: 100000)")
    converge_parser.add_argument("--reference-spp", type=positive_int, metavar="N",
                                 help="samples per pixel of a reference made now "
                                      "(default: 1024)")
    converge_parser.add_argument("--workers", type=positive_int, metavar="W",
                                 help="local processes (default: all cores)")
    converge_parser.set_defaults(run=command_converge)

    scenes_parser = commands.add_parser("scenes", help="list the scenes found by name")
    scenes_parser.set_defaults(run=command_scenes)

    from .teach.assignment import STEPS as ASSIGNMENT_STEPS, TAGS as ASSIGNMENT_TAGS
    steps = ", ".join(f"{ASSIGNMENT_TAGS[step]} ({step})" for step in ASSIGNMENT_STEPS)
    assignment_parser = commands.add_parser(
        "assignment", help="write a lecture step's module with the bodies taken out",
        description="Write photonmap/STEP.py for a student: all but the bodies of the "
                    "functions marked '# Assignment 2C.1' (the step's physics), which raise "
                    "NotImplementedError. `python -m photonmap check STEP OUT` grades them.")
    assignment_parser.add_argument("step", metavar="STEP",
                                   help=f"the step, by tag or by module: one of {steps}")
    assignment_parser.add_argument("--out", metavar="PATH",
                                   help="the file to write (default: my_STEP.py here)")
    assignment_parser.add_argument("--force", action="store_true",
                                   help="overwrite OUT if it exists")
    assignment_parser.set_defaults(run=command_assignment)

    check_parser = commands.add_parser(
        "check", help="grade a student's step, function by function",
        description="Grade FILE, a student's photonmap/STEP.py (begun with `assignment "
                    "STEP`), one marked function at a time, each with the reference "
                    "standing in for the step's other functions: one line a function "
                    "(passed; FAILED, with the first property that failed; not written "
                    "yet), then a summary. Exit status 0 when every function passes.")
    check_parser.add_argument("step", metavar="STEP",
                              help=f"the step, by tag or by module: one of {steps}")
    check_parser.add_argument("file", metavar="FILE", help="the student's module")
    check_parser.set_defaults(run=command_check)
    return parser


def main(argv=None, *, fork_workers=False):
    """Run the command ``argv`` (default: the program's arguments); returns its exit status.

    ``fork_workers``: local worker processes are forked from this process, which the
    program itself (:func:`run`) asks for before it has run any Embree scene; a caller
    from Python, whose process may have, gets them from a forkserver
    (support/processes.py)."""
    parser = build_parser()
    arguments = parser.parse_args(argv)
    arguments.fork_workers = fork_workers
    keep_freed_memory()               # NumPy's temporaries reuse memory (support/memory.py)
    try:
        status = arguments.run(arguments)
        sys.stdout.flush()            # a reader that stopped (| head) is found here
        return status
    except (SceneError, WorkersError) as error:
        print(f"photonmap: error: {error}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        # What reads our output has stopped (`| head`): stop quietly, as Unix tools do,
        # with what is left to print going nowhere (Python's own advice, signal module)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


def run():
    """The program: ``python -m photonmap`` and the ``photonmap`` command."""
    sys.exit(main(fork_workers=True))


if __name__ == "__main__":
    run()
