"""The course site: an HTML page for each committed lesson notebook, and an index.

``python lessons/build.py --site OUT`` writes ``OUT/index.html`` and ``OUT/NN_name.html``.
Each page is the notebook as it was last run (``lessons/build.py`` commits the outputs):
its prose, its code and what the code printed and drew. A page needs nothing beyond
itself, so the site works offline and from any folder:

- the equations are MathML, converted from the lessons' ``$...$`` and ``$$...$$`` when the
  page is written (latex2mathml); browsers typeset MathML themselves, so no script loads
  (in the math font the system has: Latin Modern, STIX Two, Cambria or DejaVu Math);
- the figures are the notebook's PNGs, inside the page (``data:`` URIs);
- the code is coloured by Pygments, with its style sheet in the page.

It needs the packages of the ``lessons`` extra (``pip install -e '.[lessons]'``).
"""

import base64
import html
from pathlib import Path

import nbformat
from latex2mathml.converter import convert as latex_to_mathml
from markdown_it import MarkdownIt
from mdit_py_plugins.dollarmath import dollarmath_plugin
from pygments import highlight
from pygments.formatters import HtmlFormatter
from pygments.lexers import PythonLexer

CODE_STYLE = HtmlFormatter(style="default")
PAGE_STYLE = """
body { font-family: system-ui, sans-serif; line-height: 1.5; color: #222; margin: 0; }
main, nav { max-width: 60rem; margin: 0 auto; padding: 0 1.5rem; }
nav { padding-top: 1rem; padding-bottom: 1rem; border-bottom: 1px solid #ddd; }
nav a { margin-right: 1.5rem; }
blockquote { border-left: 4px solid #c8c8c8; margin-left: 0; padding-left: 1rem;
             color: #444; }
table { border-collapse: collapse; }
th, td { border: 1px solid #ccc; padding: 0.2rem 0.6rem; }
code { font-size: 0.92em; }
.code { background: #f6f6f6; border-left: 3px solid #9ab; margin: 1rem 0; }
.code pre { margin: 0; padding: 0.6rem; overflow-x: auto; }
.output pre { margin: 0.4rem 0; padding: 0.4rem 0.6rem; overflow-x: auto;
              border-left: 3px solid #e3e3e3; }
.output img { max-width: 100%; height: auto; display: block; margin: 0.5rem 0; }
math { font-family: "Latin Modern Math", "STIX Two Math", "Cambria Math",
       "DejaVu Math TeX Gyre", math; font-size: 1.05em; }
math[display="block"] { margin: 0.8rem 0; overflow-x: auto; }
"""


def render_math(tex, options):
    """MathML for the TeX of a ``$...$`` (inline) or ``$$...$$`` (display)."""
    display = "block" if options.get("display_mode") else "inline"
    return latex_to_mathml(tex, display=display)


MARKDOWN = MarkdownIt("commonmark").enable("table").use(
    dollarmath_plugin, allow_space=True, allow_digits=True, double_inline=True,
    renderer=render_math)


def markdown_to_html(text):
    return MARKDOWN.render(text)


def code_to_html(source):
    return f'<div class="code">{highlight(source, PythonLexer(), CODE_STYLE)}</div>'


def outputs_to_html(outputs, alt):
    """The outputs of one code cell: printed text as it was printed, figures as images."""
    parts = []
    for output in outputs:
        if output.output_type == "stream":
            parts.append(f"<pre>{html.escape(output.text)}</pre>")
        elif output.output_type in ("display_data", "execute_result"):
            data = output.get("data", {})
            if "image/png" in data:
                png = "".join(data["image/png"].split())
                parts.append(f'<img src="data:image/png;base64,{png}" alt="{html.escape(alt)}">')
            elif "text/plain" in data:
                parts.append(f"<pre>{html.escape(data['text/plain'])}</pre>")
        elif output.output_type == "error":
            parts.append(f"<pre>{html.escape(output.ename)}: {html.escape(output.evalue)}</pre>")
    if not parts:
        return ""
    return '<div class="output">' + "\n".join(parts) + "</div>"


def title_of(notebook):
    """The first heading of the first prose cell: the lesson's title."""
    for cell in notebook.cells:
        if cell.cell_type == "markdown":
            for line in cell.source.splitlines():
                if line.startswith("# "):
                    return line[2:].strip()
    return "lesson"


def page(title, body, navigation):
    return (f'<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
            f'<meta name="viewport" content="width=device-width, initial-scale=1">\n'
            f"<title>{html.escape(title)}</title>\n"
            f"<style>{PAGE_STYLE}{CODE_STYLE.get_style_defs('.highlight')}</style>\n"
            f"</head>\n<body>\n<nav>{navigation}</nav>\n<main>\n{body}\n</main>\n"
            f"</body>\n</html>\n")


def lesson_page(notebook, navigation):
    title = title_of(notebook)
    parts = []
    figure = 0
    for cell in notebook.cells:
        if cell.cell_type == "markdown":
            parts.append(markdown_to_html(cell.source))
        elif cell.cell_type == "code":
            parts.append(code_to_html(cell.source))
            shown = sum(1 for output in cell.outputs if "image/png" in output.get("data", {}))
            parts.append(outputs_to_html(cell.outputs, f"{title}: figure {figure + 1}"))
            figure += shown
    return page(title, "\n".join(parts), navigation)


def write_site(notebook_paths, out):
    """Write OUT/index.html and a page for each notebook; returns the paths written."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    notebooks = [(Path(path).stem, nbformat.read(path, as_version=4))
                 for path in notebook_paths]
    written = []
    entries = []
    for number, (name, notebook) in enumerate(notebooks):
        links = ['<a href="index.html">all lessons</a>']
        if number > 0:
            links.append(f'<a href="{notebooks[number - 1][0]}.html">previous</a>')
        if number + 1 < len(notebooks):
            links.append(f'<a href="{notebooks[number + 1][0]}.html">next</a>')
        target = out / f"{name}.html"
        target.write_text(lesson_page(notebook, " ".join(links)), encoding="utf-8")
        written.append(target)
        entries.append(f'<li><a href="{name}.html">{html.escape(title_of(notebook))}</a></li>')
    body = ("<h1>photonmap: the lessons</h1>\n"
            "<p>Each page is one of the course's notebooks (<code>lessons/NN_name.ipynb</code>"
            " in the repository) as it was last run: its text, its code and the figures the "
            "code draws. To run a lesson yourself, open its notebook in Jupyter.</p>\n"
            "<ol>\n" + "\n".join(entries) + "\n</ol>")
    index = out / "index.html"
    index.write_text(page("photonmap: the lessons", body, "photonmap"), encoding="utf-8")
    written.append(index)
    return written
