"""The lesson notebooks (lessons/*.ipynb) run top to bottom, as a student runs them.

Each notebook is executed in a fresh Python kernel (nbclient), from the lessons/ folder,
at its default photon counts. Checked for each:

- no cell raises;
- at least two figures are shown (display_data outputs holding a PNG);
- it runs in well under a minute (here: under 60 s of wall time, on a shared 2-core
  machine), and all of them together in under 4 minutes;
- it is committed without outputs, and (for those built from lessons/src/) it matches
  its source;
- its last cell, the exercises, names the test a student should make pass.
"""

import importlib.util
import time
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

LESSONS = Path(__file__).resolve().parent.parent / "lessons"
NOTEBOOKS = sorted(LESSONS.glob("[0-9][0-9]*_*.ipynb"))      # 06a_eye_rays too
SECONDS_EACH = 60.0          # "well under a minute" at the default photon counts
SECONDS_ALL = 240.0          # all notebooks together, 2 cores
CELL_TIMEOUT = 300           # seconds a cell may take before nbclient gives up
seconds_taken = {}


def load_build():
    spec = importlib.util.spec_from_file_location("lessons_build", LESSONS / "build.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def figures(notebook):
    """The number of PNG images the executed notebook shows."""
    return sum(1 for cell in notebook.cells if cell.cell_type == "code"
               for output in cell.get("outputs", [])
               if output.get("output_type") in ("display_data", "execute_result")
               and "image/png" in output.get("data", {}))


def test_there_are_lessons():
    names = [path.stem for path in NOTEBOOKS]
    for expected in ("01_emit", "02_scatter", "03_store", "04_gather", "05_caustics",
                     "06_render", "06a_eye_rays", "06b_specular", "07_error_vs_time"):
        assert expected in names


def test_notebooks_are_built_from_their_sources():
    """lessons/build.py --check: every notebook with a lessons/src/ source matches it."""
    assert load_build().main(["--check"]) == 0


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_is_committed_without_outputs(path):
    notebook = nbformat.read(path, as_version=4)
    for cell in notebook.cells:
        if cell.cell_type == "code":
            assert cell.get("outputs") == [] and cell.get("execution_count") is None, (
                f"{path.name}: a cell was saved with its outputs")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_ends_with_exercises_naming_a_test(path):
    notebook = nbformat.read(path, as_version=4)
    last = [cell for cell in notebook.cells if cell.cell_type == "markdown"][-1]
    assert "Exercises" in last.source and "pytest tests/" in last.source


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_and_shows_figures(path):
    notebook = nbformat.read(path, as_version=4)
    client = NotebookClient(notebook, timeout=CELL_TIMEOUT, kernel_name="python3",
                            resources={"metadata": {"path": str(LESSONS)}})
    start = time.perf_counter()
    client.execute()                       # raises CellExecutionError naming the cell
    seconds = time.perf_counter() - start
    seconds_taken[path.stem] = seconds
    assert figures(notebook) >= 2, f"{path.name} shows {figures(notebook)} figures"
    assert seconds < SECONDS_EACH, f"{path.name} took {seconds:.0f} s"


def test_all_notebooks_together_run_in_four_minutes():
    """The sum over the notebooks run above (skipped if none ran, e.g. under -k)."""
    if not seconds_taken:
        pytest.skip("no notebook was executed in this run")
    total = sum(seconds_taken.values())
    report = ", ".join(f"{name} {seconds:.0f} s" for name, seconds in seconds_taken.items())
    assert total < SECONDS_ALL, f"{total:.0f} s in all: {report}"
