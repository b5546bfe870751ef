"""What converge writes: its table, its CSV file and its plot.

One row per measurement (:class:`converge.Measurement`): method, setting, seconds, RMSE,
relative MSE, and with two seeds or more the bias squared and the variance. The plot puts
relative MSE and bias squared against seconds, log-log, one line per method, with a 1/t
guide through the path tracer's first point and the reference's own noise.
"""

import csv
import math
import os

from dataclasses import dataclass

import numpy as np

METHODS = ("photons", "jensen", "final-gather", "fixed-radius", "ppm", "path")
LABELS = {"photons": "global map, looked at directly (k nearest)",
          "jensen": "Jensen's render, global map looked up directly",
          "final-gather": "Jensen's render with final gathering",
          "fixed-radius": "fixed-radius photon mapping (alpha = 1)",
          "ppm": "progressive photon mapping (alpha = 2/3)",
          "path": "path tracer"}


@dataclass(frozen=True)
class Measurement:
    """One row of the table: a method at one setting, against the reference.

    Attributes
    ----------
    method, setting : str (setting like ``photons=125000``, ``passes=8``, ``spp=16``)
    effort : float, the number in the setting
    seconds : float, mean wall time of one run [s]
    rmse : float, mean over seeds [W / (m^2 sr)]
    relative_mse : float, mean over seeds
    bias2, variance : float, in relative-MSE units; NaN with one seed
    seeds : int
    """

    method: str
    setting: str
    effort: float
    seconds: float
    rmse: float
    relative_mse: float
    bias2: float
    variance: float
    seeds: int


def table_header():
    return (f"{'method':<14}{'setting':<24}{'seconds':>9}{'RMSE':>11}{'rel. MSE':>11}"
            f"{'bias^2':>11}{'variance':>11}")


def table_row(row):
    def number(value):
        return f"{'-':>11}" if math.isnan(value) else f"{value:11.3g}"
    return (f"{row.method:<14}{row.setting:<24}{row.seconds:9.2f}{number(row.rmse)}"
            f"{number(row.relative_mse)}{number(row.bias2)}{number(row.variance)}")


def write_csv(path, scene, measurements):
    """One row per measurement: scene, method, setting, effort, seeds, seconds, rmse,
    relative_mse, bias2, variance (the last two empty with one seed)."""
    with open(path, "w", newline="", encoding="utf-8") as file:
        writer = csv.writer(file)
        writer.writerow(["scene", "method", "setting", "effort", "seeds", "seconds",
                         "rmse", "relative_mse", "bias2", "variance"])
        for row in measurements:
            writer.writerow([scene.name, row.method, row.setting, f"{row.effort:g}",
                             row.seeds, f"{row.seconds:.4f}", f"{row.rmse:.6g}",
                             f"{row.relative_mse:.6g}",
                             "" if math.isnan(row.bias2) else f"{row.bias2:.6g}",
                             "" if math.isnan(row.variance) else f"{row.variance:.6g}"])
    return path


def read_csv(path):
    """The measurements of a CSV written by :func:`write_csv`."""
    with open(path, newline="", encoding="utf-8") as file:
        return [Measurement(row["method"], row["setting"], float(row["effort"]),
                            float(row["seconds"]), float(row["rmse"]),
                            float(row["relative_mse"]),
                            float(row["bias2"]) if row["bias2"] else math.nan,
                            float(row["variance"]) if row["variance"] else math.nan,
                            int(row["seeds"]))
                for row in csv.DictReader(file)]


def plot(path, scene, measurements, reference, settings):
    """Two log-log panels against seconds, one line per method: relative MSE (with a 1/t
    guide through the path tracer's first point) and, where seeds allow, bias squared."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, (error_axes, bias_axes) = plt.subplots(1, 2, figsize=(11.0, 4.4), dpi=90)
    colours = dict(zip(METHODS, plt.rcParams["axes.prop_cycle"].by_key()["color"]))
    any_bias = False
    for method in METHODS:
        rows = [row for row in measurements if row.method == method]
        if not rows:
            continue
        style = dict(color=colours[method], marker="o", markersize=4, label=LABELS[method])
        error_axes.loglog([r.seconds for r in rows], [r.relative_mse for r in rows], **style)
        biased = [r for r in rows if r.bias2 > 0]          # NaN (one seed) and 0 left out
        if biased:
            bias_axes.loglog([r.seconds for r in biased], [r.bias2 for r in biased], **style)
            any_bias = True
    if not any_bias:
        # Nothing to draw there (one seed gives no bias): say so on a plain, empty panel
        bias_axes.text(0.5, 0.5, "no bias to show: it needs 2 or more seeds", ha="center",
                       va="center", transform=bias_axes.transAxes)
    path_rows = [row for row in measurements if row.method == "path"]
    if path_rows:
        first = path_rows[0]
        t = np.array([first.seconds, max(row.seconds for row in measurements)])
        error_axes.loglog(t, first.relative_mse * first.seconds / t, "k:", linewidth=1,
                          label="1/t")
    for axes in (error_axes, bias_axes):
        if reference.noise > 0 and (axes is error_axes or any_bias):
            axes.axhline(reference.noise, color="grey", linewidth=0.8, linestyle="--",
                         label="the reference's own noise")
        axes.set_xlabel("seconds (wall, one run)")
        axes.grid(True, which="both", linewidth=0.3)
    error_axes.set_ylabel("relative MSE")
    error_axes.set_title(f"{scene.name}: relative MSE against run time", fontsize=10)
    bias_axes.set_ylabel("bias squared (relative)")
    bias_axes.set_title(f"the part no seed removes ({settings.seeds} seeds; "
                        f"{os.cpu_count()} CPUs)", fontsize=10)
    error_axes.legend(fontsize=7.5)
    figure.tight_layout()
    figure.savefig(path)
    plt.close(figure)
    return path
