"""The package's layout: imports run one way, and every piece is short enough to read.

The layers, from the top: the command line, then measuring and teaching, then the
render that runs a scene through the steps, then the lecture's steps, then reading
scenes, then support. A module may import its own layer and the layers below it, never
one above (the data flows one way: scene, emit, scatter, store, gather, caustics,
render). A function holds at most 60 lines of code (the argument table excepted), a
lecture step's module at most 200 lines of code and any module at most 400 lines in all:
lines of code are counted without docstrings, comments and blank lines, so that prose
costs nothing. One statement per line: no `a, b = x, y` packing and no semicolons.
"""

import ast
import io
import tokenize
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parent.parent / "photonmap"

# Top first; a module is in the first layer whose pattern matches its dotted name
LAYERS = [
    ("command line", ["photonmap.__main__", "photonmap.commands"]),
    ("measuring and teaching", ["photonmap.measure*", "photonmap.teach*",
                                "photonmap.checks*"]),
    ("render", ["photonmap", "photonmap.render", "photonmap.plan", "photonmap.settings",
                "photonmap.passes", "photonmap.diffuse"]),
    ("the steps", ["photonmap.emit", "photonmap.scatter", "photonmap.scatter_log",
                   "photonmap.store", "photonmap.gather", "photonmap.caustics", "photonmap.specular",
                   "photonmap.direct", "photonmap.finalgather", "photonmap.glossy",
                   "photonmap.glossy_passes"]),
    ("reading scenes", ["photonmap.scene*"]),
    ("support", ["photonmap.support*"]),
]
STEP_MODULES = {"emit", "scatter", "store", "gather", "caustics", "render", "specular"}
EXEMPT_FUNCTIONS = {("photonmap.__main__", "build_parser")}     # the argparse table


def module_name(path):
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {module_name(path): path for path in sorted(PACKAGE.rglob("*.py"))}


def layer_of(name):
    for index, (_, patterns) in enumerate(LAYERS):
        for pattern in patterns:
            if name == pattern or (pattern.endswith("*") and
                                   (name + ".").startswith(pattern[:-1] + ".")):
                return index
    return None


def imported(name, node):
    """The photonmap modules an import statement in module ``name`` brings in."""
    path = MODULES[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names if alias.name.startswith("photonmap")]
    if node.level:
        base = package.split(".")[:len(package.split(".")) - node.level + 1]
        target = ".".join(base + ([node.module] if node.module else []))
    else:
        target = node.module or ""
    if not target.startswith("photonmap"):
        return []
    # `from . import passes` imports the module photonmap.passes
    submodules = [f"{target}.{alias.name}" for alias in node.names
                  if f"{target}.{alias.name}" in MODULES]
    return submodules or [target]


def imports(name, top_level_only=False):
    tree = ast.parse(MODULES[name].read_text())
    nodes = tree.body if top_level_only else ast.walk(tree)
    found = set()
    for node in nodes:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            found.update(imported(name, node))
    return found


def docstring_lines(tree):
    """The line numbers of every docstring in a module's tree (module, classes, functions)."""
    lines = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
                    and isinstance(body[0].value.value, str)):
                lines.update(range(body[0].lineno, body[0].end_lineno + 1))
    return lines


def module_code_lines(source):
    """Lines of a module that hold code: its tokens, less docstrings and comments."""
    skip = docstring_lines(ast.parse(source))
    not_code = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT,
                tokenize.DEDENT, tokenize.ENDMARKER, tokenize.ENCODING}
    code = set()
    for token in tokenize.generate_tokens(io.StringIO(source).readline):
        if token.type in not_code:
            continue
        code.update(line for line in range(token.start[0], token.end[0] + 1)
                    if line not in skip)
    return len(code)


def code_lines(lines, node):
    """Lines of ``node`` that hold code: no blank lines, comments or docstring."""
    skip = set()
    body = node.body
    if (body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant)
            and isinstance(body[0].value.value, str)):
        skip = set(range(body[0].lineno, body[0].end_lineno + 1))
    return sum(1 for number in range(node.lineno, node.end_lineno + 1)
               if number not in skip and lines[number - 1].strip()
               and not lines[number - 1].strip().startswith("#"))


def test_the_checks_see_the_package():
    assert {"photonmap.emit", "photonmap.render", "photonmap.scene.obj",
            "photonmap.support.trace", "photonmap.__main__"} <= set(MODULES)
    assert imports("photonmap.render") >= {"photonmap.passes", "photonmap.plan",
                                           "photonmap.support.trace"}


@pytest.mark.parametrize("name", sorted(MODULES))
def test_each_module_has_a_layer(name):
    assert layer_of(name) is not None, f"{name}: add it to a layer in LAYERS"


@pytest.mark.parametrize("name", sorted(MODULES))
def test_imports_run_down_the_layers(name):
    upward = [(target, LAYERS[layer_of(target)][0]) for target in sorted(imports(name))
              if target in MODULES and layer_of(target) < layer_of(name)]
    assert not upward, f"{name} ({LAYERS[layer_of(name)][0]}) imports from above: {upward}"


def first_cycle(graph):
    """The first import cycle in ``graph`` ({module: imported modules}), or None."""
    state = {}

    def visit(name, path):
        state[name] = "open"
        for target in sorted(graph[name]):
            if state.get(target) == "open":
                return path + [target]
            if target not in state:
                cycle = visit(target, path + [target])
                if cycle:
                    return cycle
        state[name] = "done"
        return None

    for name in sorted(graph):
        if name not in state:
            cycle = visit(name, [name])
            if cycle:
                return cycle
    return None


def test_no_import_cycle_at_the_top_of_modules():
    graph = {name: {target for target in imports(name, top_level_only=True)
                    if target in MODULES and target != name} for name in MODULES}
    cycle = first_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def test_the_cycle_check_finds_a_cycle():
    assert first_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]
    assert first_cycle({"a": {"b", "c"}, "b": {"c"}, "c": set()}) is None


@pytest.mark.parametrize("name", sorted(MODULES))
def test_functions_are_short_enough_to_read(name):
    source = MODULES[name].read_text()
    lines = source.splitlines()
    long = [(node.name, code_lines(lines, node)) for node in ast.walk(ast.parse(source))
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            and (name, node.name) not in EXEMPT_FUNCTIONS and code_lines(lines, node) > 60]
    assert not long, f"{name}: functions over 60 lines of code: {long}"


@pytest.mark.parametrize("name", sorted(MODULES))
def test_modules_are_short_enough_to_read(name):
    source = MODULES[name].read_text()
    length = len(source.splitlines())
    assert length <= 400, f"{name}: {length} lines, more than 400"
    if name.rpartition(".")[2] in STEP_MODULES and name.count(".") == 1:
        code = module_code_lines(source)
        assert code <= 200, f"{name}: {code} lines of code, more than a step's 200"


@pytest.mark.parametrize("name", sorted(MODULES))
def test_one_statement_per_line(name):
    source = MODULES[name].read_text()
    packed = [node.lineno for node in ast.walk(ast.parse(source))
              if isinstance(node, ast.Assign) and isinstance(node.value, ast.Tuple)
              and any(isinstance(target, ast.Tuple) for target in node.targets)]
    assert not packed, f"{name}: `a, b = x, y` packs two statements in one, lines {packed}"
    semicolons = [token.start[0] for token in
                  tokenize.generate_tokens(io.StringIO(source).readline)
                  if token.type == tokenize.OP and token.string == ";"]
    assert not semicolons, f"{name}: statements joined by ';' on lines {semicolons}"


def test_module_code_lines_count_code_alone():
    source = ('"""Module\ndocstring."""\n\nimport os\n\n\nclass A:\n    """Doc."""\n\n'
              '    x = (1,\n         2)   # two lines of one statement\n\n'
              'def f():\n    # a comment\n    return """not a docstring\n    """\n')
    # import, class line, the two lines of x, def line, the two lines of the string
    assert module_code_lines(source) == 7


def test_code_lines_leave_out_docstring_comments_and_blank_lines():
    source = 'def f():\n    """Doc\n    string."""\n\n    # a comment\n    x = 1\n    return x\n'
    node = ast.parse(source).body[0]
    assert code_lines(source.splitlines(), node) == 3


def test_the_steps_import_from_the_package():
    from photonmap import caustics, emit, gather, render, scatter, store

    assert callable(emit.emit_photons) and callable(scatter.trace_photons)
    assert all(module.__doc__ for module in (caustics, emit, gather, render, scatter, store))
