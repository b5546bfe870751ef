"""Build the lesson notebooks (lessons/NN_name.ipynb) from their sources (lessons/src/*.py),
run them, and write the course site.

A source is a Python file in the "percent" format that Jupytext and VS Code read:

    # %% [markdown]
    # ## 1. The light's power
    # A diffuse area light of area $A$ and radiance $L_e$ sends $\\Phi = \\pi A L_e$.

    # %%
    phi = np.pi * light.area * light.radiance

A ``# %% [markdown]`` line starts a prose cell (its lines lose their leading ``# ``); a
``# %%`` line starts a code cell, in which a magic is written commented out, as Jupytext
does (``# %matplotlib inline``). ``# %% tags=["measured"]`` starts a code cell whose
outputs measure the machine that runs it (times, memory, and figures drawn from them).

Each notebook is run top to bottom in a fresh kernel from the lessons/ folder, as a student
runs it, and written with its outputs, so that the repository's web page shows its
figures. ``tests/test_lessons.py`` runs every notebook again and compares what it shows
with what is committed: a figure that the current code no longer draws fails. Two things
differ from a student's run, both for the committed files: figures are PNG at 72 dpi (small
files), and ``PHOTONMAP_STATIC_FIGURES=1`` tells :mod:`photonmap.teach.widgets` that no
one will move a slider, so each interactive figure is shown as its static figure.

Usage:

    python lessons/build.py                 # write and run every notebook (a few minutes)
    python lessons/build.py 04_gather       # only those named
    python lessons/build.py --check         # exit 1 if a notebook's cells differ from its
                                            # source (the tests compare the outputs)
    python lessons/build.py --site OUT      # the course site from the committed notebooks:
                                            # OUT/index.html and a page a lesson (lessons/course_site.py)
"""

import argparse
import ast
import importlib.metadata
import os
import sys
from pathlib import Path

import nbformat

LESSONS = Path(__file__).resolve().parent
SOURCES = LESSONS / "src"
KERNEL = {"display_name": "Python 3", "language": "python", "name": "python3"}
LANGUAGE = {"name": "python"}
MEASURED = "measured"              # the tag of a cell whose outputs measure the machine
DPI = 72                           # the committed figures' resolution
CELL_TIMEOUT = 300                 # seconds a cell may take before the run gives up
STATIC = "PHOTONMAP_STATIC_FIGURES"
# What draws the figures and computes the numbers: recorded in each notebook, so that a
# test that finds other outputs can say which of them is not the one that made them
BUILT_WITH = ("matplotlib", "numpy", "scipy", "embreex")


def read_cells(text):
    """[(kind, source, tags)] of a percent-format file; kind is "markdown" or "code"."""
    cells = []
    kind = None
    tags = []
    lines = []

    def close():
        if kind is not None:
            source = "\n".join(lines).strip("\n")
            if source:
                cells.append((kind, source, tags))

    for line in text.splitlines():
        if line.startswith("# %% [markdown]"):
            close()
            kind = "markdown"
            tags = []
            lines = []
        elif line.startswith("# %%"):
            close()
            kind = "code"
            tags = read_tags(line)
            lines = []
        elif kind == "markdown":
            if line.startswith("# "):
                lines.append(line[2:])
            elif line.strip() in ("#", ""):
                lines.append("")
            else:
                raise ValueError(f"markdown line does not start with '# ': {line!r}")
        elif kind == "code":
            # Jupytext writes IPython magics commented out: "# %matplotlib inline"
            lines.append(line[2:] if line.startswith("# %") else line)
    close()
    return cells


def read_tags(line):
    """The tags of a ``# %% tags=["measured"]`` line ([] for a plain ``# %%``)."""
    rest = line[len("# %%"):].strip()
    if not rest:
        return []
    if not rest.startswith("tags="):
        raise ValueError(f"a code cell's line takes only tags=[...]: {line!r}")
    return list(ast.literal_eval(rest[len("tags="):]))


def make_notebook(source_path):
    """The notebook of a source, without outputs."""
    cells = []
    for kind, source, tags in read_cells(source_path.read_text(encoding="utf-8")):
        if kind == "markdown":
            cells.append(nbformat.v4.new_markdown_cell(source))
        else:
            cell = nbformat.v4.new_code_cell(source)
            if tags:
                cell.metadata["tags"] = tags
            cells.append(cell)
    notebook = nbformat.v4.new_notebook(cells=cells)
    notebook.metadata["kernelspec"] = KERNEL
    notebook.metadata["language_info"] = LANGUAGE
    # Stable cell ids, so that rebuilding an unchanged source changes nothing
    for number, cell in enumerate(notebook.cells):
        cell["id"] = f"{source_path.stem[:2]}-{number:02d}"
    return notebook


def notebook_path(source_path):
    return LESSONS / f"{source_path.stem}.ipynb"


# Running a notebook

def execute(notebook):
    """Run ``notebook`` top to bottom in a fresh kernel in lessons/, in place, as the
    committed notebooks are run: figures at DPI, widgets as their static figures. Raises
    nbclient's CellExecutionError, naming the cell, if a cell raises."""
    from nbclient import NotebookClient

    client = NotebookClient(
        notebook, timeout=CELL_TIMEOUT, kernel_name=KERNEL["name"], record_timing=False,
        resources={"metadata": {"path": str(LESSONS)}},
        extra_arguments=["--InlineBackend.print_figure_kwargs="
                         f"{{'bbox_inches': 'tight', 'dpi': {DPI}}}"])
    client.execute(env={**os.environ, STATIC: "1"})
    notebook.metadata["language_info"] = LANGUAGE        # not the kernel's Python version
    notebook.metadata["photonmap"] = {"built_with": versions()}
    for cell in notebook.cells:
        if cell.cell_type == "code":
            cell.outputs = merge_streams(cell.outputs)
    return notebook


def versions():
    """{package: version} of the packages of BUILT_WITH, as installed here."""
    return {name: importlib.metadata.version(name) for name in BUILT_WITH}


def merge_streams(outputs):
    """Outputs with each run of stdout (or stderr) text joined into one: a kernel sends
    printed text in as many pieces as it happened to flush."""
    merged = []
    for output in outputs:
        if (output.output_type == "stream" and merged
                and merged[-1].output_type == "stream" and merged[-1].name == output.name):
            merged[-1].text += output.text
        else:
            merged.append(output)
    return merged


def cells(notebook):
    """What a notebook's source fixes: each cell's kind, id, tags and text."""
    return [(cell.cell_type, cell.get("id"), cell.metadata.get("tags", []), cell.source)
            for cell in notebook.cells]


def built_notebook(source_path):
    """The notebook of a source, run."""
    return execute(make_notebook(source_path))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("lessons", nargs="*", metavar="LESSON",
                        help="lessons to build, as 04_gather (default: all)")
    parser.add_argument("--check", action="store_true",
                        help="do not write; exit 1 if a notebook's cells differ from its source")
    parser.add_argument("--site", metavar="OUT", type=Path,
                        help="write the course site from the committed notebooks to OUT")
    arguments = parser.parse_args(argv)
    sources = sorted(SOURCES.glob("[0-9][0-9]*_*.py"))        # 06a_eye_rays too
    if arguments.lessons:
        known = {path.stem: path for path in sources}
        unknown = [name for name in arguments.lessons if name not in known]
        if unknown:
            parser.error(f"no lesson {', '.join(unknown)} in lessons/src/ "
                         f"(known: {', '.join(known)})")
        sources = [known[name] for name in arguments.lessons]
    if arguments.site is not None:
        import course_site            # lessons/course_site.py, beside this file

        written = course_site.write_site([notebook_path(path) for path in sources],
                                        arguments.site)
        print(f"wrote {len(written)} pages to {arguments.site}")
        return 0
    stale = []
    for source_path in sources:
        target = notebook_path(source_path)
        if arguments.check:
            if (not target.exists() or cells(nbformat.read(target, as_version=4))
                    != cells(make_notebook(source_path))):
                stale.append(target.name)
            continue
        notebook = built_notebook(source_path)
        target.write_text(nbformat.writes(notebook) + "\n", encoding="utf-8")
        print(f"wrote {target.relative_to(LESSONS.parent)} "
              f"({target.stat().st_size / 1e6:.2f} MB)", flush=True)
    if stale:
        print(f"out of date with lessons/src/: {', '.join(stale)} "
              "(run python lessons/build.py)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
