"""converge: the error measures, the reference handling, the table, the plot, the CLI."""

import csv
import math

import numpy as np
import pytest

from photonmap import load_scene
from photonmap.__main__ import main
from photonmap.measure.converge import ConvergeSettings, block_average, converge, measure
from photonmap.measure.report import read_csv
from photonmap.scene import SceneError


def test_bias_and_variance_are_recovered_from_seeds():
    # Images = reference + bias + Gaussian noise, 4 seeds, 64x64x3 values, seed 0. The
    # weighted variance estimate has a relative standard error of sqrt(2 / (3 * 12288))
    # ~ 0.7%, the bias estimate ~1%; 5% is well outside that.
    rng = np.random.default_rng(0)
    reference = rng.random((64, 64, 3))
    bias = 0.05 * rng.standard_normal((64, 64, 3))
    sigma = 0.1 * (1.0 + reference)
    images = [reference + bias + sigma * rng.standard_normal((64, 64, 3))
              for _ in range(4)]
    row = measure("ppm", "passes=1", 1, images, [1.0, 3.0], reference)
    weight = 1.0 / (reference**2 + 0.01)
    assert row.variance == pytest.approx(np.mean(weight * sigma**2), rel=0.05)
    assert row.bias2 == pytest.approx(np.mean(weight * bias**2), rel=0.05)
    # relative MSE of one run = bias^2 + variance, on average over the seeds
    assert row.relative_mse == pytest.approx(row.bias2 + row.variance, rel=0.05)
    assert row.seconds == 2.0 and row.seeds == 4
    single = measure("ppm", "passes=1", 1, images[:1], [1.0], reference)
    assert math.isnan(single.bias2) and math.isnan(single.variance)


def test_block_average_is_the_box_filter_at_the_smaller_size():
    # A pixel at the smaller size is the mean of the pixels it covers
    image = np.arange(8 * 8 * 3, dtype=float).reshape(8, 8, 3)
    small = block_average(image, 2, 2, "test")
    np.testing.assert_allclose(small[0, 1], image[:4, 4:].mean(axis=(0, 1)))
    assert block_average(image, 8, 8, "test") is image
    with pytest.raises(SceneError, match="does not divide"):
        block_average(image, 3, 3, "test")


def test_converge_writes_the_table_and_the_plot(tmp_path):
    # plane-point at 16x16 against its closed form, 2 seeds, 1 s a method, in this
    # process (worker processes take longer than that to start). The path tracer is
    # unbiased: its relative MSE keeps falling, at least as 1/spp, a log-log slope of -1
    # (measured from spp = 1 to the last step; 0.3 is several times the scatter of a
    # relative MSE over 768 values); faster here, about -1.6, since its pixel jitter is
    # stratified (measure/pixel_samples.py), and the light is a point: a biased
    # method levels off instead.
    scene = load_scene("plane-point")
    printed = []
    settings = ConvergeSettings(methods=("ppm", "path"), seconds=1.0, seeds=2, width=16,
                                height=16, ppm_photons=10_000, workers=1)
    rows, written = converge(scene, settings, out=tmp_path, say=printed.append)
    csv_path, png_path = written
    assert csv_path.name == "plane-point-converge.csv" and png_path.suffix == ".png"
    assert png_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with open(csv_path, newline="") as file:
        header = next(csv.reader(file))
    assert header == ["scene", "method", "setting", "effort", "seeds", "seconds", "rmse",
                      "relative_mse", "bias2", "variance"]
    for read, row in zip(read_csv(csv_path), rows, strict=True):   # 6 digits kept
        assert (read.method, read.setting, read.seeds) == (row.method, row.setting, 2)
        assert read.seconds == pytest.approx(row.seconds, abs=1e-4)
        assert [read.rmse, read.relative_mse, read.bias2, read.variance] == pytest.approx(
            [row.rmse, row.relative_mse, row.bias2, row.variance], rel=1e-5)
    assert {row.method for row in rows} == {"ppm", "path"}
    assert any("closed form" in line for line in printed)
    assert sum(line.startswith(("ppm", "path")) for line in printed) == len(rows)

    path = [row for row in rows if row.method == "path"]
    assert len(path) >= 4
    slope = np.polyfit(np.log([r.effort for r in path]),
                       np.log([r.relative_mse for r in path]), 1)[0]
    assert slope < -0.7
    # Unbiased: the bias estimate is noise about 0, a few per cent of the variance
    # a row (1 degree of freedom per value over 768 values, heavy-tailed at low spp)
    assert np.mean([r.bias2 / r.variance for r in path]) < 0.15
    ppm = [row for row in rows if row.method == "ppm"]
    assert ppm[-1].relative_mse < ppm[0].relative_mse
    assert all(a.seconds < b.seconds for a, b in zip(ppm, ppm[1:]))


def test_cornell_reference_is_block_averaged_to_the_size(tmp_path):
    printed = []
    settings = ConvergeSettings(methods=("path",), seconds=0.5, seeds=1, width=32,
                                height=32)
    rows, _ = converge(load_scene("cornell"), settings, out=None, say=printed.append)
    assert any("cornell-256.npy" in line for line in printed)
    # 2 spp (the first reading with 2 workers) of 32x32 against the (exact) 8x8 block
    # means of Mitsuba's image: the error is noise of the order of 0.1, not a
    # misaligned image (which gives > 1)
    assert rows[0].setting == "spp=2" and rows[0].relative_mse < 0.5


def test_command_line(tmp_path, capsys):
    out = tmp_path / "out"
    assert main(["converge", "plane-square", "--size", "8x8", "--seconds", "0.3",
                 "--methods", "path", "--seeds", "1", "--out", str(out)]) == 0
    assert (out / "plane-square-converge.csv").exists()
    assert (out / "plane-square-converge.png").exists()
    with open(out / "plane-square-converge.csv", newline="") as file:
        assert all(row["bias2"] == "" for row in csv.DictReader(file))   # one seed

    assert main(["reference", "plane-square", "--spp", "2", "--size", "8x8", "--out",
                 str(tmp_path / "ref.png"), "--no-progress"]) == 0
    assert all((tmp_path / f"ref{ext}").exists() for ext in (".png", ".npy", ".hdr"))
    assert np.load(tmp_path / "ref.npy").shape == (8, 8, 3)

    assert main(["render", "plane-point", "--progressive", "--passes", "2",
                 "--pass-photons", "5000", "--size", "8x8", "--out",
                 str(tmp_path / "ppm.png"), "--no-progress"]) == 0
    assert np.load(tmp_path / "ppm.npy").shape == (8, 8, 3)
    assert "2 passes" in capsys.readouterr().out


@pytest.mark.parametrize("arguments, message", [
    (["--methods", "path,nope"], "unknown method 'nope'"),
    (["--reference", "missing.npy"], "missing.npy: --reference: no such file"),
    (["--size", "30x30", "--methods", "path"], "does not divide"),
    (["--seconds", "0"], "--seconds"),
])
def test_command_line_errors_are_one_line_and_status_2(arguments, message, capsys,
                                                       tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["converge", "cornell", "--out", str(tmp_path)] + arguments) == 2
    error = capsys.readouterr().err.strip()
    assert message in error and "\n" not in error and "Traceback" not in error


def test_a_reference_of_the_wrong_shape_is_refused(tmp_path, capsys):
    np.save(tmp_path / "flat.npy", np.zeros((5, 5)))
    assert main(["converge", "plane-point", "--reference", str(tmp_path / "flat.npy"),
                 "--out", str(tmp_path)]) == 2
    assert "is not (height, width, 3)" in capsys.readouterr().err
