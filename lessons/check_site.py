"""Look at the course site as a browser shows it: a screenshot of every page, offline.

    python lessons/check_site.py OUT        # build the site into OUT, then OUT/shots/

Builds the site (``lessons/build.py --site``) and has headless Chromium (Debian's
``chromium``) load each page with every host name unresolvable, so a page that needed the
network (a math renderer from a CDN, a remote font) would show it. Each page's screenshot
is cut into tiles of a screen's height, ``OUT/shots/NN_name-MM.png``, for a person to
look at: every figure shown, every equation typeset (MathML, not ``$$...$$``). The script
fails if Chromium cannot load a page or a page is blank.
"""

import argparse
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from PIL import Image

LESSONS = Path(__file__).resolve().parent
WIDTH = 1000
TALLEST = 30_000            # the browser window's height: taller than any lesson page
TILE = 1400


def screenshot(page, target):
    """Chromium's screenshot of ``page`` into ``target``, no host name resolvable."""
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        sys.exit("check_site: no chromium on PATH (Debian: apt-get install chromium)")
    subprocess.run([browser, "--headless", "--no-sandbox", "--disable-gpu",
                    "--disable-background-networking", "--hide-scrollbars",
                    "--host-resolver-rules=MAP * ~NOTFOUND",
                    f"--window-size={WIDTH},{TALLEST}", f"--screenshot={target}",
                    page.resolve().as_uri()],
                   check=True, capture_output=True, timeout=300)


def tiles(shot, stem, folder):
    """Cut a page's screenshot, below its last non-white row, into tiles."""
    image = np.asarray(Image.open(shot).convert("RGB"))
    used = np.flatnonzero((image < 250).any(axis=(1, 2)))
    if len(used) == 0:
        sys.exit(f"check_site: {stem} is blank")
    image = image[:used[-1] + 20]
    written = []
    for number, top in enumerate(range(0, len(image), TILE), start=1):
        target = folder / f"{stem}-{number:02d}.png"
        Image.fromarray(image[top:top + TILE]).save(target)
        written.append(target)
    return written


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="the folder for the site and its screenshots")
    arguments = parser.parse_args(argv)
    subprocess.run([sys.executable, str(LESSONS / "build.py"), "--site", str(arguments.out)],
                   check=True)
    folder = arguments.out / "shots"
    folder.mkdir(exist_ok=True)
    for page in sorted(arguments.out.glob("*.html")):
        with tempfile.TemporaryDirectory() as scratch:
            shot = Path(scratch) / "page.png"
            screenshot(page, shot)
            written = tiles(shot, page.stem, folder)
        print(f"{page.name}: {len(written)} screenshots, {written[0]} ...")
    return 0


if __name__ == "__main__":
    sys.exit(main())
