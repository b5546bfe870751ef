"""Measure the documentation's figures again: run each command a page names, paste its output.

Every measured figure on a page under docs/ sits between two markers, under one line
that names the command, the machine and the date:

    <!-- output of: python benchmarks/memory.py -->
    `python benchmarks/memory.py`, on 2 cores of an AMD EPYC, 2026-12-21:
    ...what the command printed...
    <!-- end -->

This script runs the command of each marker and writes what it printed back between the
markers, with that line above it: as it is when the command has ``--markdown`` (it prints
Markdown), else in a ``text`` block. Each command runs with this Python (``python`` is
replaced by ``sys.executable``) in a temporary directory in which the repository's
folders appear under their own names, so that ``benchmarks/...`` and ``docs/images``
are found and what a command writes by default (``cornell.png``) lands in the
temporary directory; the paths of this machine in what it prints are made relative to
the repository. A command that fails leaves its block as it was.

    python docs/update.py                        # every marker on every page
    python docs/update.py docs/performance.md    # the markers of one page
    python docs/update.py --match memory         # the markers whose command holds "memory"
    python docs/update.py --list                 # the markers and their commands; runs nothing

The machine is read from ``lscpu`` (its model name) and ``os.cpu_count()``; the date is
today's. Run it on a machine with nothing else running: the figures are wall times.
"""

import argparse
import datetime
import os
import re
import shlex
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
MARKER = re.compile(r"^<!-- output of: (?P<command>.+?) -->\n(?P<body>.*?)^<!-- end -->$",
                    re.M | re.S)


def pages():
    """The Markdown pages under docs/."""
    return sorted((ROOT / "docs").glob("*.md"))


def markers(text):
    """(command, body, match) of each marker in ``text``."""
    return [(match.group("command"), match.group("body"), match) for match in MARKER.finditer(text)]


def cpu_model():
    """The CPU's model name as lscpu gives it (or /proc/cpuinfo, or platform)."""
    try:
        output = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
        for line in output.splitlines():
            if line.startswith("Model name:"):
                return line.split(":", 1)[1].strip()
    except (OSError, subprocess.CalledProcessError):
        pass
    import platform

    return platform.processor() or platform.machine()


def machine():
    cores = os.cpu_count() or 1
    model = cpu_model()
    article = "an" if model[:1].upper() in "AEIOU" else "a"
    return f"{cores} cores of {article} {model}"


def heading(command, today):
    return f"`{command}`, on {machine()}, {today}:"


def run(command, workdir):
    """What ``command`` prints on stdout, run in ``workdir``; raises on failure."""
    argv = shlex.split(command)
    if argv[0] == "python":
        argv[0] = sys.executable
    # help text is wrapped at COLUMNS: the same width wherever this runs
    environment = dict(os.environ, COLUMNS="88")
    completed = subprocess.run(argv, cwd=workdir, capture_output=True, text=True,
                               env=environment)
    if completed.returncode != 0:
        raise RuntimeError(f"{command}: exit status {completed.returncode}\n"
                           f"{completed.stderr.strip()[-2000:]}")
    # paths of this machine (the repository, the temporary directory) as the reader's
    output = completed.stdout.replace(f"{ROOT}{os.sep}", "").replace(f"{workdir}{os.sep}", "")
    return output.rstrip("\n")


def block(command, output, today):
    """What goes between the markers."""
    if "--markdown" in shlex.split(command):
        return f"{heading(command, today)}\n\n{output}\n"
    return f"{heading(command, today)}\n\n```text\n{output}\n```\n"


def workspace():
    """A temporary directory holding a link to each of the repository's folders."""
    directory = tempfile.TemporaryDirectory(prefix="photonmap-docs-")
    for entry in ROOT.iterdir():
        if entry.is_dir() and not entry.name.startswith("."):
            os.symlink(entry, Path(directory.name) / entry.name)
    return directory


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("pages", nargs="*", type=Path,
                        help="the pages to update (default: every page under docs/)")
    parser.add_argument("--match", default="",
                        help="only the markers whose command holds this text")
    parser.add_argument("--list", action="store_true",
                        help="list the markers and their commands, and run nothing")
    arguments = parser.parse_args(argv)
    chosen = [path.resolve() for path in arguments.pages] or pages()
    today = datetime.date.today().isoformat()
    failed = []
    with workspace() as workdir:
        for page in chosen:
            text = page.read_text(encoding="utf-8")
            found = [m for m in markers(text) if arguments.match in m[0]]
            if arguments.list:
                for command, _, _ in found:
                    print(f"{page.relative_to(ROOT)}: {command}")
                continue
            for command, _, _ in found:
                start = time.perf_counter()
                print(f"{page.relative_to(ROOT)}: {command} ...", end=" ", flush=True)
                try:
                    output = run(command, workdir)
                except RuntimeError as error:
                    print("failed")
                    failed.append(str(error))
                    continue
                print(f"{time.perf_counter() - start:.0f} s", flush=True)
                # the page as it is now, in case the command rewrote another block of it
                text = page.read_text(encoding="utf-8")
                match = next(m for c, _, m in markers(text) if c == command)
                text = (text[:match.start("body")] + block(command, output, today)
                        + text[match.end("body"):])
                page.write_text(text, encoding="utf-8")
    for error in failed:
        print(error, file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
