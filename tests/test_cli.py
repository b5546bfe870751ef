"""The command line as a user meets it: render writes PNG, .npy and .hdr and reports the
plan and the seconds per pass; bad input is one line and exit status 2."""

import subprocess
import sys

import matplotlib.image
import numpy as np
import pytest

from photonmap.__main__ import main
from photonmap.support.image import read_hdr, to_png_bytes


def test_render_writes_png_npy_and_hdr(tmp_path, capsys):
    out = tmp_path / "small.png"
    status = main(["render", "cornell", "--photons", "20000", "--spp", "2", "--size",
                   "48x32", "--seed", "3", "--out", str(out), "--no-progress"])
    assert status == 0
    linear = np.load(tmp_path / "small.npy")
    assert linear.shape == (32, 48, 3) and linear.dtype == np.float32
    assert np.all(np.isfinite(linear))
    png = matplotlib.image.imread(out)
    assert png.shape[:2] == (32, 48)
    # The PNG holds the linear image's sRGB bytes, exactly
    assert np.array_equal(np.round(255 * png[..., :3]).astype(np.uint8), to_png_bytes(linear))
    hdr = read_hdr(tmp_path / "small.hdr")
    # RGBE keeps 8 bits of mantissa: within 1% of the brightest channel of each pixel
    assert np.all(np.abs(hdr - linear) <= 0.01 * linear.max(axis=2, keepdims=True) + 1e-6)
    printed = capsys.readouterr().out
    for expected in ("plan:", "caustic map: left out", "emit + scatter", "total (wall)",
                     "wrote"):
        assert expected in printed


def test_scenes_lists_each_scene_on_a_line(capsys):
    assert main(["scenes"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert any(line.startswith("cornell ") for line in lines)


@pytest.mark.parametrize("arguments, message", [
    (["render", "no-such-scene"], "no such scene"),
    (["render", "cornell", "--cluster", "no-port"], "--cluster no-port: not a scheduler"),
])
def test_bad_input_is_one_line_and_exit_status_2(arguments, message, capsys):
    assert main(arguments + ["--no-progress"]) == 2
    error = capsys.readouterr().err.strip()
    assert message in error and len(error.splitlines()) == 1


@pytest.mark.parametrize("arguments", [
    ["render", "cornell", "--spp", "0"], ["render", "cornell", "--k", "0"],
    ["render", "cornell", "--gather-spp", "0"], ["render", "cornell", "--workers", "0"],
    ["render", "cornell", "--progressive", "--passes", "0"],
    ["render", "cornell", "--progressive", "--pass-photons", "0"],
    ["reference", "cornell", "--spp", "0"], ["converge", "cornell", "--seeds", "0"],
    ["render", "cornell", "--photons", "-1"]])
def test_counts_that_cannot_be_zero_are_refused_by_the_parser(arguments, capsys):
    # One line from the option table, exit status 2, before any scene is read
    with pytest.raises(SystemExit) as exit_:
        main(arguments)
    assert exit_.value.code == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1
    assert f"argument {arguments[-2]}" in error


def test_zero_is_a_count_where_it_means_none():
    from photonmap.__main__ import build_parser

    parsed = build_parser().parse_args(["render", "cornell", "--photons", "0",
                                        "--caustic-photons", "0", "--gather-rays", "0",
                                        "--seed", "0"])
    assert (parsed.photons, parsed.caustic_photons, parsed.gather_rays, parsed.seed) == (
        0, 0, 0, 0)


def test_a_bad_size_is_refused_by_the_parser(capsys):
    with pytest.raises(SystemExit) as exit_:
        main(["render", "cornell", "--size", "0x10"])
    assert exit_.value.code == 2
    assert "--size" in capsys.readouterr().err


def test_help_explains_every_option(capsys):
    with pytest.raises(SystemExit):
        main(["render", "--help"])
    text = capsys.readouterr().out
    for option in ("--photons", "--k", "--spp", "--size", "--seed", "--out", "--mode"):
        assert option in text


def test_a_reader_that_stops_early_gets_no_traceback(tmp_path):
    # `python -m photonmap render ... | head -1`: the pipe closes before the report is
    # printed; the command stops quietly (status 1), as Unix tools do
    process = subprocess.Popen(
        [sys.executable, "-m", "photonmap", "render", "cornell", "--photons", "2000",
         "--spp", "1", "--size", "8x8", "--out", "x.png", "--no-progress"],
        cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    process.stdout.close()                 # nothing reads it: the first print breaks the pipe
    stderr = process.stderr.read()
    assert process.wait(timeout=120) == 1
    assert "Traceback" not in stderr and "BrokenPipeError" not in stderr, stderr
    assert (tmp_path / "x.png").exists()   # the images were written before the report


def test_python_dash_m_from_another_directory(tmp_path):
    completed = subprocess.run(
        [sys.executable, "-m", "photonmap", "render", "cornell", "--photons", "5000",
         "--spp", "1", "--size", "16x16", "--out", "x.png", "--no-progress"],
        cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert completed.returncode == 0, completed.stderr
    assert (tmp_path / "x.png").exists() and (tmp_path / "x.hdr").exists()
