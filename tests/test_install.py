"""photonmap installs like a package: its scenes, their meshes and the reference images
ship inside it, so a plain ``pip install .`` finds them from any directory.

The repository keeps ``scenes/`` and ``tests/data/`` at its top; ``pyproject.toml`` maps
them into the package as ``photonmap.scenes`` and ``photonmap.data``. The quick tests check
that mapping against the files the scenes read; the install test does what a new user
does: a clean clone, ``pip install`` (not editable) into a fresh venv, the clone deleted,
then ``scenes``, a tiny ``render cornell`` and a student's ``assignment`` and ``check``
from another directory (most of the time goes to installing NumPy, SciPy and the rest).
"""

import fnmatch
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np

from photonmap.measure.converge import REFERENCE_FILES
from photonmap.scene import SCENE_DIR, list_scenes, load_scene

ROOT = Path(__file__).resolve().parent.parent


def setuptools_table():
    with open(ROOT / "pyproject.toml", "rb") as file:
        return tomllib.load(file)["tool"]["setuptools"]


def test_every_package_of_photonmap_is_listed():
    # pyproject lists the packages (package-dir needs it): a new sub-package must be added,
    # and so must each folder of scenes/ that holds package data (setuptools warns of a
    # data folder that is not listed)
    found = {".".join(init.parent.relative_to(ROOT).parts)
             for init in (ROOT / "photonmap").rglob("__init__.py")}
    scene_folders = {f"photonmap.scenes.{folder.name}" for folder in SCENE_DIR.iterdir()
                     if folder.is_dir() and folder.name != "__pycache__"}
    assert set(setuptools_table()["packages"]) == (found | {"photonmap.scenes", "photonmap.data"}
                                                   | scene_folders)


def test_every_file_a_scene_reads_is_package_data():
    table = setuptools_table()
    assert table["package-dir"] == {"photonmap.scenes": "scenes", "photonmap.data": "tests/data"}
    assert SCENE_DIR == ROOT / "scenes"         # this checkout: the editable install
    patterns = table["package-data"]["photonmap.scenes"]
    needed = [path.name for path in SCENE_DIR.glob("*.toml")]
    for name, _ in list_scenes():
        scene = load_scene(name)
        needed += [str(Path(shape).relative_to(SCENE_DIR)) for shape in mesh_files(name)]
        assert scene.triangles.size                         # it loads from the package
    assert len(needed) > len(list_scenes())                 # the meshes are among them
    assert "textures/tiles.png" in needed                   # and the textures
    for file in needed:
        assert any(fnmatch.fnmatch(file, pattern) for pattern in patterns), file
    data = table["package-data"]["photonmap.data"]
    for path in REFERENCE_FILES.values():
        assert path.exists() and path.name in data


def mesh_files(name):
    """The mesh files (and their MTL files) and the texture images a scene of the package
    reads."""
    with open(SCENE_DIR / f"{name}.toml", "rb") as file:
        data = tomllib.load(file)
    shapes = data.get("shapes", [])
    files = [(SCENE_DIR / material[key]).resolve()
             for material in data.get("materials", {}).values()
             for key in ("texture", "glossy_texture") if key in material]
    for shape in shapes:
        if "file" in shape:
            mesh = (SCENE_DIR / shape["file"]).resolve()
            files.append(mesh)
            files += [mesh.parent / line.split(None, 1)[1].strip()
                      for line in mesh.read_text().splitlines() if line.startswith("mtllib")]
    return files


def run(command, cwd):
    done = subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=900)
    assert done.returncode == 0, f"{' '.join(map(str, command))}:\n{done.stdout}\n{done.stderr}"
    return done.stdout


def test_a_plain_install_from_a_deleted_clone_finds_its_scenes(tmp_path):
    # A clean clone of what is committed, installed into a fresh venv, not editable
    clone = tmp_path / "clone"
    run(["git", "clone", "--quiet", "--no-hardlinks", str(ROOT), str(clone)], tmp_path)
    venv = tmp_path / "venv"
    run([sys.executable, "-m", "venv", str(venv)], tmp_path)
    python = venv / "bin" / "python"
    environment_pip = dict(os.environ, PIP_DISABLE_PIP_VERSION_CHECK="1")
    done = subprocess.run([python, "-m", "pip", "install", "--quiet", str(clone)],
                          cwd=tmp_path, capture_output=True, text=True, timeout=900,
                          env=environment_pip)
    assert done.returncode == 0, done.stderr
    shutil.rmtree(clone)

    # From another directory: the package's own files, its scenes, its reference
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = run([python, "-c", "import photonmap, photonmap.scene as s, photonmap.measure."
                 "converge as c; print(photonmap.__file__); print(s.SCENE_DIR); "
                 "print(c.REFERENCE_FILES['cornell'].exists())"], elsewhere).split()
    assert all(str(venv) in line for line in where[:2]) and where[2] == "True"
    listed = run([python, "-m", "photonmap", "scenes"], elsewhere).splitlines()
    assert sorted(line.split()[0] for line in listed) == sorted(n for n, _ in list_scenes())
    printed = run([python, "-m", "photonmap", "render", "cornell", "--photons", "2000",
                   "--spp", "1", "--size", "16x16", "--no-progress"], elsewhere)
    assert "plan:" in printed
    image = np.load(elsewhere / "cornell.npy")
    assert image.shape == (16, 16, 3) and np.all(np.isfinite(image)) and image.mean() > 0
    assert (elsewhere / "cornell.png").stat().st_size > 0
    # A scene that reads a texture image from the package
    printed = run([python, "-m", "photonmap", "render", "cornell-materials", "--photons",
                   "2000", "--caustic-photons", "2000", "--spp", "1", "--size", "16x16",
                   "--no-progress"], elsewhere)
    assert "texture textures/tiles.png (128x128 texels, sRGB) on 2 of its 2" in printed
    assert np.all(np.isfinite(np.load(elsewhere / "cornell-materials.npy")))

    # A student's step, with the checks the package ships: the skeleton is not written
    # yet; the installed reference module, given as the student's file, passes
    printed = run([python, "-m", "photonmap", "assignment", "2C", "--out", "my_gather.py"],
                  elsewhere)
    assert "python -m photonmap check gather my_gather.py" in printed
    done = subprocess.run([python, "-m", "photonmap", "check", "gather", "my_gather.py"],
                          cwd=elsewhere, capture_output=True, text=True, timeout=900)
    assert done.returncode == 1, done.stdout + done.stderr
    assert done.stdout.splitlines()[0] == "2C.1 filter_weights: not written yet"
    installed = Path(where[0]).parent / "gather.py"
    printed = run([python, "-m", "photonmap", "check", "gather", str(installed)], elsewhere)
    assert printed.splitlines()[-1] == "2C: all 3 functions pass: the step is done."
