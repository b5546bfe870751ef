"""Assignments: a lecture step's module with the bodies of its physics taken out.

``python -m photonmap assignment gather --out my_gather.py`` writes ``photonmap/gather.py``
as a student starts it. A function that holds the step's physics carries a mark, a comment
on the line above its ``def`` (or above its decorators):

    # Assignment 2C.2
    def irradiance_estimate(photon_map, position, normal, *, k, max_radius, ...):

``2C.2`` is the slide's step and the function's number in it (a module beyond the
slides' steps, ``direct``, takes its lesson's number instead: ``L6.1``). The same mark is in the
step's lesson (its exercises cell), on the function's line of ``lessons/ASSIGNMENTS.md``
and on the checks that grade it (``@grades("2C.2")`` in ``photonmap/checks/gather.py``),
so ``grep -r 2C.2`` finds all four. The skeleton keeps everything but the bodies of the
marked functions:
the module docstring (the lecture's words and equations), the imports, the constants, the
classes, and the plumbing (dataclass helpers, concatenation, byte counting, saving and
loading, batching) whole, so that a student writes the physics and nothing else. Each
marked body, after its docstring, becomes

    raise NotImplementedError("gather.irradiance_estimate (2C.2): Photon flux density ...")

naming the function, its mark and what to write (the first line of its docstring). The
step's checks then grade the student's file function by function,

    python -m photonmap check gather my_gather.py

each function alone, with the reference standing in for the others
(:mod:`photonmap.checks`); the reference module itself passes them all.

- A step has 2 to 8 marked functions, numbered 1, 2, ... in the order they are to be
  written; a special method (``__len__``) cannot be marked, so the classes still build.
- Relative imports ``from .support.sampling import dot`` become
  ``from photonmap.support.sampling import dot``, so the file works from any directory.
- A step is named by its module (``gather``) or by its tag (``2C``): :func:`step_name`.

The source is cut with the ``ast`` module's line numbers, so what is kept keeps its
comments and layout exactly.
"""

import ast
import importlib.util
import re
import textwrap
from pathlib import Path

PACKAGE = "photonmap"
STEPS = ("emit", "scatter", "store", "render", "specular", "gather", "caustics", "direct")
TAGS = {"emit": "1A", "scatter": "1B", "store": "1C", "render": "2A", "specular": "2B",
        "gather": "2C", "caustics": "2D", "direct": "L6"}
MARK = re.compile(r"^\s*# Assignment ((?:\d[A-D]|L\d+)\.\d+)\s*$")
LEAST_MARKS = 2
MOST_MARKS = 8


class AssignmentError(ValueError):
    """A step that has no module to hand out, or whose marks are wrong."""


def step_name(step):
    """The module name of a step given by its module (``gather``) or its tag (``2C``)."""
    by_tag = {tag: name for name, tag in TAGS.items()}
    name = by_tag.get(step.upper(), step)
    if name not in STEPS:
        choices = ", ".join(f"{TAGS[name]} ({name})" for name in STEPS)
        raise AssignmentError(f"{step!r} is not a step with an assignment: choose one of "
                              f"{choices}")
    return name


def step_source(step):
    """The path of a step's reference module, ``photonmap/STEP.py`` (STEP a module name)."""
    if step not in STEPS:
        raise AssignmentError(f"assignment {step!r}: not a lecture step (choose one of "
                              f"{', '.join(STEPS)})")
    path = Path(__file__).resolve().parent.parent / f"{step}.py"
    if not path.exists():
        raise AssignmentError(f"assignment {step!r}: {path} does not exist yet")
    return path


# Which functions are blanked: the marked ones

def is_special(name):
    return name.startswith("__") and name.endswith("__")


def mark_of(node, lines):
    """The mark on the line above ``node``'s first decorator or ``def``, or None."""
    first = min([node.lineno] + [decorator.lineno for decorator in node.decorator_list])
    if first < 2:
        return None
    match = MARK.match(lines[first - 2])
    return match.group(1) if match else None


def functions_of(tree):
    """(qualified name, node) of the module's functions and its classes' methods."""
    functions = []
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            functions.append((node.name, node))
        elif isinstance(node, ast.ClassDef):
            functions += [(f"{node.name}.{item.name}", item) for item in node.body
                          if isinstance(item, (ast.FunctionDef, ast.AsyncFunctionDef))]
    return functions


def marked_functions(source, module):
    """[(mark, qualified name, node)] of the functions to blank, in the marks' order.

    Raises AssignmentError if a mark is not the step's, is repeated, skips a number,
    sits on a special method or a one-line function, or if the step has fewer than
    2 or more than 8.
    """
    tree = ast.parse(source)
    lines = source.splitlines()
    marked = []
    for name, node in functions_of(tree):
        mark = mark_of(node, lines)
        if mark is None:
            continue
        where = f"{module}.{name} (# Assignment {mark})"
        if is_special(node.name):
            raise AssignmentError(f"{where}: a special method stays, so classes build")
        if node.body[0].lineno == node.lineno:
            raise AssignmentError(f"{where}: a one-line function cannot be cut on line "
                                  "boundaries; give it a body of its own")
        if module in TAGS and not mark.startswith(TAGS[module] + "."):
            raise AssignmentError(f"{where}: the marks of {module} are {TAGS[module]}.N")
        marked.append((mark, name, node))
    marked.sort(key=lambda item: int(item[0].split(".")[1]))
    numbers = [int(mark.split(".")[1]) for mark, _, _ in marked]
    if numbers != list(range(1, len(numbers) + 1)):
        raise AssignmentError(f"{module}: the marks are numbered {numbers}, not 1 to "
                              f"{len(numbers)}")
    if not LEAST_MARKS <= len(marked) <= MOST_MARKS:
        raise AssignmentError(f"{module}: {len(marked)} functions marked; a step's "
                              f"assignment has {LEAST_MARKS} to {MOST_MARKS}")
    return marked


def what_to_write(node):
    """The first line of a function's docstring, or a pointer to the module's."""
    docstring = ast.get_docstring(node)
    if docstring:
        return docstring.strip().splitlines()[0].strip()
    return "write this function (no docstring: see its signature and the module docstring)"


def docstring_end(node):
    """The last line of the function's docstring, or None if it has none."""
    first = node.body[0]
    if (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
            and isinstance(first.value.value, str)):
        return first.end_lineno
    return None


# Cutting the source

def make_skeleton(source, module, only=None):
    """The assignment text for the module ``source`` of the step named ``module``.

    ``only``: the marks to blank (default: all of them); the tests use one mark at a
    time to find which tests grade which function.

    Returns
    -------
    text : str, the skeleton module
    blanked : list of (mark, qualified name), the functions to write, in the marks' order
    """
    tree = ast.parse(source)
    lines = source.splitlines(keepends=True)
    edits = []          # (first line, last line, replacement lines), 1-based, inclusive

    # Marked bodies: keep the signature and the docstring, raise in place of the rest
    blanked = []
    for mark, name, node in marked_functions(source, module):
        if only is not None and mark not in only:
            continue
        keep_until = docstring_end(node)
        start = (keep_until + 1) if keep_until else node.body[0].lineno
        indent = " " * node.body[0].col_offset
        message = f"{module}.{name} ({mark}): {what_to_write(node)}"
        edits.append((start, node.end_lineno,
                      [f"{indent}raise NotImplementedError({message!r})\n"]))
        blanked.append((mark, name))

    # Relative imports of the package become absolute ones
    for node in tree.body:
        if isinstance(node, ast.ImportFrom) and node.level:
            if node.level != 1:
                raise AssignmentError(f"{module}: cannot rewrite the import on line "
                                      f"{node.lineno} (level {node.level})")
            target = f"{PACKAGE}.{node.module}" if node.module else PACKAGE
            rewritten = ast.unparse(ast.ImportFrom(module=target, names=node.names, level=0))
            edits.append((node.lineno, node.end_lineno, [rewritten + "\n"]))

    for first, last, replacement in sorted(edits, reverse=True):
        lines[first - 1:last] = replacement
    to_write = ", ".join(f"{mark} {name}" for mark, name in blanked)
    header = (f"# The assignment of step {TAGS[module]} ({module}): {PACKAGE}/{module}.py "
              "with the bodies of its physics taken out.\n"
              "# Write the functions that raise NotImplementedError, in the order of their\n"
              "# marks, and check each as soon as it is written (one line per function):\n"
              f"#     python -m photonmap check {module} THIS_FILE\n"
              + textwrap.fill(f"To write: {to_write}.", width=88,
                              initial_indent="# ", subsequent_indent="#     ") + "\n")
    text = header + "".join(lines)
    compile(text, f"<assignment {module}>", "exec")      # the skeleton must parse
    return text, blanked


def write_assignment(step, out):
    """Write the skeleton of ``step`` to the file ``out``.

    Returns
    -------
    blanked : list of (mark, qualified name), the functions the student is to write
    """
    text, blanked = make_skeleton(step_source(step).read_text(encoding="utf-8"), step)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(text, encoding="utf-8")
    return blanked


def find_file(path):
    """The file ``path`` names: an absolute path as it is; a relative one in the working
    directory or, failing that, in the nearest folder above it that holds it.

    A notebook runs in its own folder (``lessons/``), while a student runs ``assignment``
    where they work, often a folder above the notebooks (the clone, or the folder that
    holds it): ``load_module_file("my_gather.py")`` finds the file there.
    """
    path = Path(path)
    if path.is_absolute():
        return path
    here = Path.cwd()
    for folder in [here, *here.parents]:
        if (folder / path).is_file():
            return folder / path
    raise FileNotFoundError(f"{path}: not in {here} nor in any folder above it; give its "
                            "full path, as the assignment command printed it")


def load_module_file(path, name=None):
    """Import a module from a file path (a skeleton, or a student's module).

    A relative ``path`` is looked for in the working directory, then in the folders above
    it (:func:`find_file`); the module's ``__file__`` says which file was loaded.
    """
    path = find_file(path).resolve()
    spec = importlib.util.spec_from_file_location(name or path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
