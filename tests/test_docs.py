"""The documents say what is: README.md and the pages under docs/.

- every ``python -m photonmap ...`` command they show (in code blocks, in inline code and
  in the markers of measured output) parses with the command line's own argument parser
  (``photonmap.__main__.build_parser``); nothing is run;
- every relative link and image exists, and a link to a heading (``page.md#heading``)
  finds that heading;
- README.md is a front door of at most 200 lines, and its test command is the one
  ``.ci/run`` runs;
- no times of day (hh:mm) and no history ("used to", "until", "today", "since the
  issue", commit hashes): the documents say what is, git keeps what was;
- each block of measured output (``<!-- output of: COMMAND -->`` ... ``<!-- end -->``,
  written by ``docs/update.py``) is closed and opens with the line naming its command,
  the machine and the date;
- a TOML example given as an excerpt of a scene (``<!-- excerpt of: scenes/NAME.toml -->``)
  holds that scene's own values.
"""

import contextlib
import io
import re
import shlex
import tomllib
from pathlib import Path

import pytest

from photonmap.__main__ import build_parser

ROOT = Path(__file__).resolve().parent.parent
DOCUMENTS = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
README_LINES = 200

FENCE = re.compile(r"^```[^\n]*\n(.*?)^```[ \t]*$", re.M | re.S)
INLINE_CODE = re.compile(r"`([^`\n]+)`")
OUTPUT_MARKER = re.compile(r"^<!-- output of: (.+?) -->\n(.*?)^<!-- end -->$", re.M | re.S)
LINK = re.compile(r"!?\[[^\]]*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
HTML_LINK = re.compile(r"\b(?:src|href)=\"([^\"]+)\"")
TIME_OF_DAY = re.compile(r"(?<![\w:.])(?:[01]?\d|2[0-3]):[0-5]\d(?![\w:])")
HISTORY = re.compile(r"\bused to\b|\buntil\b|\btoday\b|\bsince the issue\b|\bno longer\b",
                     re.I)
COMMIT_HASH = re.compile(r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b")
HEADING_LINE = re.compile(r"^`(?P<command>.+)`, on \d+ cores? of .+, \d{4}-\d{2}-\d{2}:$")


def relative(path):
    return path.relative_to(ROOT).as_posix()


def text_of(path):
    return path.read_text(encoding="utf-8")


def without_fences(text):
    """``text`` with its fenced code blocks blanked, line numbers kept."""
    return FENCE.sub(lambda m: "\n" * m.group(0).count("\n"), text)


def without_code(text):
    """``text`` with its fenced blocks and inline code blanked (links in code are not
    links)."""
    return INLINE_CODE.sub("``", without_fences(text))


# The commands shown

def photonmap_commands(text):
    """Each ``python -m photonmap ...`` command in ``text``, as a list of arguments (the
    program named alone, with no argument, is a mention, not a command)."""
    snippets = []
    for block in FENCE.findall(text):
        snippets += block.splitlines()
    snippets += INLINE_CODE.findall(without_fences(text))
    snippets += [command for command, _ in OUTPUT_MARKER.findall(text)]
    commands = []
    for snippet in snippets:
        snippet = re.sub(r"^\s*\$\s+", "", snippet)
        for part in re.split(r"&&|\|\||;|\|", snippet):
            try:
                words = shlex.split(part, comments=True)
            except ValueError:                   # an unclosed quote: not a command line
                continue
            if words[:3] == ["python", "-m", "photonmap"] and len(words) > 3:
                commands.append(words[3:])
    return commands


def all_commands():
    return [(relative(path), " ".join(words)) for path in DOCUMENTS
            for words in photonmap_commands(text_of(path))]


def test_the_documents_show_commands():
    """The check below has something to check: the README's quick start at least."""
    shown = [command for page, command in all_commands() if page == "README.md"]
    assert "render cornell" in shown


@pytest.mark.parametrize("page, command", sorted(set(all_commands())))
def test_each_command_shown_parses(page, command):
    parser = build_parser()
    stdout, stderr = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
        try:
            parser.parse_args(shlex.split(command))
        except SystemExit as leaving:
            # --help prints and leaves with status 0; a bad option leaves with 2
            assert leaving.code == 0, (f"{page}: python -m photonmap {command}: "
                                       f"{stderr.getvalue().strip()}")


def test_a_wrong_command_is_caught():
    """The parse above can fail: an option the parser lacks leaves with status 2. (argparse
    takes an option's unambiguous prefix, ``--photon`` for ``--photons``, as the option.)"""
    planted = "Run `python -m photonmap render cornell --photonz 5`."
    [words] = photonmap_commands(planted)
    with contextlib.redirect_stderr(io.StringIO()), pytest.raises(SystemExit) as leaving:
        build_parser().parse_args(words)
    assert leaving.value.code == 2


# The links

def headings(path):
    """The anchors GitHub gives the headings of a Markdown page."""
    anchors, seen = set(), {}
    for line in without_fences(text_of(path)).splitlines():
        match = re.match(r"^#{1,6}\s+(.*?)\s*#*\s*$", line)
        if not match:
            continue
        anchor = re.sub(r"[^\w\- ]", "", match.group(1).replace("`", "").lower())
        anchor = anchor.replace(" ", "-")
        count = seen.get(anchor, 0)
        seen[anchor] = count + 1
        anchors.add(anchor if count == 0 else f"{anchor}-{count}")
    return anchors


def links(path):
    text = without_code(text_of(path))
    return [target for target in LINK.findall(text) + HTML_LINK.findall(text)
            if not re.match(r"[a-z][a-z0-9+.-]*:", target)]       # http:, mailto:, ...


def all_links():
    return [(relative(path), target) for path in DOCUMENTS for target in links(path)]


def test_the_documents_link_their_pages():
    assert any(target.startswith("docs/") for page, target in all_links()
               if page == "README.md")


@pytest.mark.parametrize("page, target", sorted(set(all_links())))
def test_each_relative_link_exists(page, target):
    path_part, _, anchor = target.partition("#")
    linked = (ROOT / page).parent / path_part if path_part else ROOT / page
    assert linked.exists(), f"{page}: {target}: no such file"
    if anchor and linked.suffix == ".md":
        assert anchor in headings(linked), f"{page}: {target}: no such heading"


# The front door

def test_readme_is_at_most_200_lines():
    lines = text_of(ROOT / "README.md").count("\n")
    assert lines <= README_LINES, f"README.md has {lines} lines"


def test_readme_test_command_is_what_ci_runs():
    ci = [line.strip() for line in text_of(ROOT / ".ci" / "run").splitlines()
          if line.strip() and not line.lstrip().startswith("#")]
    command = ci[-1]
    assert command == "pip install -e '.[test]' && python -m pytest"
    shown = [line.split("#")[0].strip() for block in FENCE.findall(text_of(ROOT / "README.md"))
             for line in block.splitlines()]
    assert command in shown, "README.md does not show the test command .ci/run runs"


# What is, not what was

@pytest.mark.parametrize("path", DOCUMENTS, ids=relative)
def test_no_times_of_day_and_no_history(path):
    found = []
    for number, line in enumerate(text_of(path).splitlines(), 1):
        for pattern in (TIME_OF_DAY, HISTORY, COMMIT_HASH):
            found += [f"{relative(path)}:{number}: {match.group()!r}: {line.strip()[:90]}"
                      for match in pattern.finditer(line)]
    assert not found, "\n".join(found)


def test_the_history_check_can_fail():
    planted = "It took 3.9 s at 05:03, and used to take longer until 5db67f3."
    assert TIME_OF_DAY.findall(planted) == ["05:03"]
    assert [m.lower() for m in HISTORY.findall(planted)] == ["used to", "until"]
    assert COMMIT_HASH.findall(planted) == ["5db67f3"]
    assert not TIME_OF_DAY.findall("tcp://scheduler:8786, 16x16 pixels, 1.5:1")


# Measured output

@pytest.mark.parametrize("path", DOCUMENTS, ids=relative)
def test_measured_output_names_its_command_machine_and_date(path):
    text = text_of(path)
    opened = len(re.findall(r"^<!-- output of:", text, re.M))     # a marker opens a line
    blocks = OUTPUT_MARKER.findall(text)
    assert len(blocks) == opened, f"{relative(path)}: a marker without its <!-- end -->"
    if path.name == "README.md":
        assert not blocks, "README.md holds no measured figures: they live under docs/"
    for command, body in blocks:
        first = body.strip().splitlines()[0] if body.strip() else ""
        heading = HEADING_LINE.match(first)
        assert heading and heading.group("command") == command, (
            f"{relative(path)}: the output of {command!r} does not open with the line "
            f"naming it, the machine and the date: {first!r}")


# TOML examples taken from a scene

EXCERPT = re.compile(r"<!-- excerpt of: (\S+) -->\s*\n```toml\n(.*?)^```", re.M | re.S)


def holds_values(excerpt, whole, where):
    """Every value of ``excerpt`` is ``whole``'s; an array of tables matches item by item
    an item of ``whole`` with the same values."""
    if isinstance(excerpt, dict):
        assert isinstance(whole, dict), where
        for key, value in excerpt.items():
            assert key in whole, f"{where}.{key}: not in the scene"
            holds_values(value, whole[key], f"{where}.{key}")
    elif isinstance(excerpt, list) and excerpt and isinstance(excerpt[0], dict):
        for number, item in enumerate(excerpt):
            assert any(all(key in candidate and candidate[key] == value
                           for key, value in item.items()) for candidate in whole), (
                f"{where}[{number}]: no such entry in the scene: {item}")
    else:
        assert excerpt == whole, f"{where}: {excerpt!r} here, {whole!r} in the scene"


def test_toml_excerpts_hold_their_scenes_values():
    excerpts = [(path, source, body) for path in DOCUMENTS
                for source, body in EXCERPT.findall(text_of(path))]
    assert excerpts, "docs/scenes.md gives no excerpt of a scene file"
    for path, source, body in excerpts:
        scene = tomllib.loads(text_of(ROOT / source))
        holds_values(tomllib.loads(body), scene, f"{relative(path)}: {source}")
