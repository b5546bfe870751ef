"""Build the lesson notebooks (lessons/NN_name.ipynb) from their sources (lessons/src/*.py).

A source is a Python file in the "percent" format that Jupytext and VS Code read:

    # %% [markdown]
    # ## 1. The light's power
    # A diffuse area light of area $A$ and radiance $L_e$ sends $\\Phi = \\pi A L_e$.

    # %%
    phi = np.pi * light.area * light.radiance

A ``# %% [markdown]`` line starts a prose cell (its lines lose their leading ``# ``); a
``# %%`` line starts a code cell, in which a magic is written commented out, as Jupytext
does (``# %matplotlib inline``). The notebooks are written without outputs: run them to
see the figures. Usage:

    python lessons/build.py            # write every notebook from its source
    python lessons/build.py --check    # exit 1 if a notebook differs from its source
"""

import argparse
import sys
from pathlib import Path

import nbformat

LESSONS = Path(__file__).resolve().parent
SOURCES = LESSONS / "src"
KERNEL = {"display_name": "Python 3", "language": "python", "name": "python3"}


def read_cells(text):
    """[(kind, source)] of a percent-format file; kind is "markdown" or "code"."""
    cells, kind, lines = [], None, []

    def close():
        if kind is not None:
            source = "\n".join(lines).strip("\n")
            if source:
                cells.append((kind, source))

    for line in text.splitlines():
        if line.startswith("# %% [markdown]"):
            close()
            kind, lines = "markdown", []
        elif line.startswith("# %%"):
            close()
            kind, lines = "code", []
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


def make_notebook(source_path):
    cells = []
    for kind, source in read_cells(source_path.read_text(encoding="utf-8")):
        if kind == "markdown":
            cells.append(nbformat.v4.new_markdown_cell(source))
        else:
            cells.append(nbformat.v4.new_code_cell(source))
    notebook = nbformat.v4.new_notebook(cells=cells)
    notebook.metadata["kernelspec"] = KERNEL
    notebook.metadata["language_info"] = {"name": "python"}
    # Stable cell ids, so that rebuilding an unchanged source changes nothing
    for number, cell in enumerate(notebook.cells):
        cell["id"] = f"{source_path.stem[:2]}-{number:02d}"
    return notebook


def notebook_path(source_path):
    return LESSONS / f"{source_path.stem}.ipynb"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true",
                        help="do not write; exit 1 if a notebook differs from its source")
    arguments = parser.parse_args(argv)
    stale = []
    for source_path in sorted(SOURCES.glob("[0-9][0-9]*_*.py")):      # 06a_eye_rays too
        text = nbformat.writes(make_notebook(source_path)) + "\n"
        target = notebook_path(source_path)
        if arguments.check:
            if not target.exists() or target.read_text(encoding="utf-8") != text:
                stale.append(target.name)
        else:
            target.write_text(text, encoding="utf-8")
            print(f"wrote {target.relative_to(LESSONS.parent)}")
    if stale:
        print(f"out of date with lessons/src/: {', '.join(stale)} "
              "(run python lessons/build.py)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
