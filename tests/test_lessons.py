"""The lesson notebooks (lessons/*.ipynb) run top to bottom, as a student runs them, and
show what the current code draws.

Each notebook is built from its source (``lessons/src/``) and committed with its
outputs (``python lessons/build.py``), so that the repository's web page and the course
site (``python lessons/build.py --site OUT``) show its figures without running anything.
Checked for each:

- its cells are its source's (``build.py --check``), and it is committed as run: every
  code cell executed, in order, at least two figures, and the file small;
- run again here in a fresh kernel (nbclient, from lessons/, at its default photon
  counts, as ``build.py`` runs it), no cell raises, it shows at least two figures, and it
  shows what is committed: each cell's printed text exactly, each figure the same image
  (``same_image`` says how close), so a figure that the current code no longer draws
  fails. A cell tagged ``measured`` prints and draws what it measures of the machine
  (times, memory), which no two runs share: its outputs are compared in kind only (the
  same outputs, the same number of figures);
- it runs in well under a minute (here: under 60 s of wall time, on a shared 2-core
  machine), and all of them together in under 4 minutes;
- its last cell, the exercises, names the test a student should make pass.

And the course site, built for one lesson: every figure is in its page, every equation
is MathML (no ``$$`` left for a script to typeset), and the page loads nothing from
anywhere.
"""

import base64
import copy
import importlib.util
import io
import re
import time
from pathlib import Path

import nbformat
import numpy as np
import pytest
from PIL import Image

LESSONS = Path(__file__).resolve().parent.parent / "lessons"
NOTEBOOKS = sorted(LESSONS.glob("[0-9][0-9]*_*.ipynb"))      # 06a_eye_rays too
SECONDS_EACH = 60.0          # "well under a minute" at the default photon counts
SECONDS_ALL = 240.0          # all notebooks together, 2 cores
MEGABYTES_EACH = 1.5         # a committed notebook, its figures included
# Two figures are the same image when they have the same size and at most a ten-thousandth
# of their pixels differ by more than 32 levels (of 255) in a channel. Two runs of a lesson
# with the same packages give the same figures bit for bit (measured: every pixel of every
# figure outside the measured cells); one changed character of a title is about 1.2e-4 of
# a figure, and other random numbers change far more. Another matplotlib draws the same
# figure otherwise (3.9.4 against 3.11.2: bounding boxes 1-2 pixels apart, and 3-8% of the
# pixels more than 32 levels apart at the best alignment), more than some real changes do,
# so no tolerance could tell the two apart: the test extra pins the matplotlib that drew
# the committed figures, and a notebook records the versions it was built with
# (build.BUILT_WITH), which a failure names where they are not the ones installed.
LEVELS = 32
DIFFERENT_PIXELS = 1e-4
seconds_taken = {}


def load_lessons_module(name):
    """lessons/NAME.py (build or course_site), which are scripts, not package modules."""
    spec = importlib.util.spec_from_file_location(f"lessons_{name}", LESSONS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


build = load_lessons_module("build")


def images(outputs):
    """The PNG figures among a cell's outputs, as (h, w, 3) uint8 arrays."""
    return [np.asarray(Image.open(io.BytesIO(base64.b64decode(output.data["image/png"])))
                       .convert("RGB"))
            for output in outputs if "image/png" in output.get("data", {})]


def figures(notebook):
    return sum(len(images(cell.outputs)) for cell in notebook.cells if cell.cell_type == "code")


def texts(outputs):
    """What a cell printed and returned, as text: (kind, text) of each output but the
    figures (a figure's text/plain, "<Figure size ...>", comes with its PNG)."""
    shown = []
    for output in outputs:
        if output.output_type == "stream":
            shown.append((output.name, output.text))
        elif output.output_type == "error":
            shown.append(("error", f"{output.ename}: {output.evalue}"))
        elif "image/png" not in output.get("data", {}):
            shown.append((output.output_type, output.get("data", {}).get("text/plain", "")))
    return shown


def kinds(outputs):
    return [(output.output_type, output.get("name"), "image/png" in output.get("data", {}))
            for output in outputs]


def same_image(committed, fresh):
    """'' if the two figures are the same image (see LEVELS), else what differs."""
    if committed.shape != fresh.shape:
        return f"{committed.shape[1]}x{committed.shape[0]} pixels, now {fresh.shape[1]}x{fresh.shape[0]}"
    difference = np.abs(committed.astype(np.int16) - fresh.astype(np.int16)).max(axis=2)
    share = np.mean(difference > LEVELS)
    return "" if share <= DIFFERENT_PIXELS else f"{share:.2%} of the pixels differ"


def differences(committed, fresh):
    """Where the committed notebook shows other outputs than a fresh run of it."""
    found = []
    code = [(a, b) for a, b in zip(committed.cells, fresh.cells) if a.cell_type == "code"]
    for number, (old, new) in enumerate(code, start=1):
        where = f"code cell {number} ({old.get('id')})"
        if build.MEASURED in old.metadata.get("tags", []):
            if kinds(old.outputs) != kinds(new.outputs):
                found.append(f"{where}: other outputs ({kinds(old.outputs)} committed, "
                             f"{kinds(new.outputs)} now)")
            continue
        if texts(old.outputs) != texts(new.outputs):
            found.append(f"{where}: committed text {texts(old.outputs)!r}, "
                         f"now {texts(new.outputs)!r}")
        old_images = images(old.outputs)
        new_images = images(new.outputs)
        if len(old_images) != len(new_images):
            found.append(f"{where}: {len(old_images)} figures committed, {len(new_images)} now")
        for figure, (a, b) in enumerate(zip(old_images, new_images), start=1):
            difference = same_image(a, b)
            if difference:
                found.append(f"{where}, figure {figure}: {difference}")
    return found


def test_there_are_lessons():
    names = [path.stem for path in NOTEBOOKS]
    for expected in ("01_emit", "02_scatter", "03_store", "04_gather", "05_caustics",
                     "06_render", "06a_eye_rays", "06b_specular", "07_error_vs_time"):
        assert expected in names


def test_notebooks_are_built_from_their_sources():
    """lessons/build.py --check: every notebook's cells are its lessons/src/ source's."""
    assert build.main(["--check"]) == 0


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_is_committed_as_run(path):
    notebook = nbformat.read(path, as_version=4)
    counts = [cell.execution_count for cell in notebook.cells if cell.cell_type == "code"]
    assert counts == list(range(1, len(counts) + 1)), (
        f"{path.name}: not run top to bottom (run python lessons/build.py {path.stem})")
    assert figures(notebook) >= 2, f"{path.name} is committed with {figures(notebook)} figures"
    assert set(notebook.metadata.get("photonmap", {}).get("built_with", {})) == set(
        build.BUILT_WITH), f"{path.name} does not record what it was built with"
    assert path.stat().st_size < MEGABYTES_EACH * 1e6, (
        f"{path.name}: {path.stat().st_size / 1e6:.1f} MB")
    errors = [output for cell in notebook.cells if cell.cell_type == "code"
              for output in cell.outputs if output.output_type == "error"]
    assert not errors, f"{path.name} is committed with an error"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_ends_with_exercises_naming_a_test(path):
    notebook = nbformat.read(path, as_version=4)
    last = [cell for cell in notebook.cells if cell.cell_type == "markdown"][-1]
    assert "Exercises" in last.source and "pytest tests/" in last.source


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_and_shows_what_is_committed(path):
    committed = nbformat.read(path, as_version=4)
    fresh = copy.deepcopy(committed)
    for cell in fresh.cells:
        if cell.cell_type == "code":
            cell.outputs = []
            cell.execution_count = None
    start = time.perf_counter()
    build.execute(fresh)                   # raises CellExecutionError naming the cell
    seconds = time.perf_counter() - start
    seconds_taken[path.stem] = seconds
    assert figures(fresh) >= 2, f"{path.name} shows {figures(fresh)} figures"
    stale = differences(committed, fresh)
    built_with = committed.metadata.get("photonmap", {}).get("built_with", {})
    installed = build.versions()
    other = [f"built with {name} {version}, this is {installed.get(name)}"
             for name, version in built_with.items() if installed.get(name) != version]
    assert not stale, (f"{path.name} shows what the code no longer does (run python "
                       f"lessons/build.py {path.stem}):\n" + "\n".join(stale + other))
    assert seconds < SECONDS_EACH, f"{path.name} took {seconds:.0f} s"


def test_all_notebooks_together_run_in_four_minutes():
    """The sum over the notebooks run above (skipped if none ran, e.g. under -k)."""
    if not seconds_taken:
        pytest.skip("no notebook was executed in this run")
    total = sum(seconds_taken.values())
    report = ", ".join(f"{name} {seconds:.0f} s" for name, seconds in seconds_taken.items())
    assert total < SECONDS_ALL, f"{total:.0f} s in all: {report}"


# The comparison itself, on planted differences

def test_a_changed_figure_or_text_is_stale():
    committed = nbformat.read(LESSONS / "01_emit.ipynb", as_version=4)
    assert differences(committed, copy.deepcopy(committed)) == []
    changed = copy.deepcopy(committed)
    cell = next(cell for cell in changed.cells
                if cell.cell_type == "code" and images(cell.outputs))
    output = next(output for output in cell.outputs if "image/png" in output.get("data", {}))
    figure = images([output])[0].copy()
    figure[10:20, 10:20] = 255 - figure[10:20, 10:20]    # a 10 x 10 patch, inverted
    buffer = io.BytesIO()
    Image.fromarray(figure).save(buffer, format="PNG")
    output.data["image/png"] = base64.b64encode(buffer.getvalue()).decode()
    printed = copy.deepcopy(committed)
    stream = next(output for cell in printed.cells if cell.cell_type == "code"
                  for output in cell.outputs if output.output_type == "stream")
    stream.text = stream.text.replace("0", "1", 1)
    assert any("figure" in found for found in differences(committed, changed))
    assert any("text" in found for found in differences(committed, printed))


def test_merged_streams_are_one_output_per_run_of_text():
    pieces = [nbformat.v4.new_output("stream", name="stdout", text="a"),
              nbformat.v4.new_output("stream", name="stdout", text="b\n"),
              nbformat.v4.new_output("display_data", data={"text/plain": "x"}),
              nbformat.v4.new_output("stream", name="stdout", text="c")]
    merged = build.merge_streams(pieces)
    assert [output.get("text") for output in merged] == ["ab\n", None, "c"]


def test_a_measured_cell_is_tagged_in_its_source():
    text = "# %%\nx = 1\n\n# %% tags=[\"measured\"]\nprint(x)\n"
    assert build.read_cells(text) == [("code", "x = 1", []),
                                      ("code", "print(x)", ["measured"])]


# The course site

MATH = re.compile(r"\$\$.+?\$\$|\$[^$\n]+?\$", re.S)


def test_the_site_shows_a_lessons_figures_and_equations_and_loads_nothing(tmp_path):
    course_site = load_lessons_module("course_site")
    path = LESSONS / "04_gather.ipynb"
    notebook = nbformat.read(path, as_version=4)
    written = course_site.write_site([path], tmp_path)
    assert sorted(p.name for p in written) == ["04_gather.html", "index.html"]
    page = (tmp_path / "04_gather.html").read_text(encoding="utf-8")
    index = (tmp_path / "index.html").read_text(encoding="utf-8")
    assert 'href="04_gather.html"' in index
    # every figure, inside the page
    assert page.count('<img src="data:image/png;base64,') == figures(notebook) >= 2
    # every equation of the prose is MathML, and no TeX is left outside the code
    equations = sum(len(MATH.findall(cell.source)) for cell in notebook.cells
                    if cell.cell_type == "markdown")
    assert equations >= 10
    assert page.count("<math ") == equations
    prose = re.sub(r'<div class="code">.*?</pre></div>\s*</div>|<math .*?</math>', "", page,
                   flags=re.S)
    assert "$" not in prose
    assert "\\frac" not in prose and "\\pi" not in prose
    # nothing fetched: no script, no style sheet or font from elsewhere, no remote image
    for text in (page, index):
        assert "<script" not in text and "<link" not in text and "@import" not in text
        assert not re.search(r'(src|href)="(https?:)?//', text)
