"""Figures a student can move, for the lessons (beyond the slides), each with a static twin.

- :func:`sliders`: a figure drawn again for the values of a few controls (lesson 4: k,
  the radius, the filter and the normal test of the radiance estimate);
- :func:`photon_cloud`: photons in the scene in 3-D, turned with the mouse (lessons 3
  and 5: the photon map and the caustic map).

Each shows its interactive form (ipywidgets, plotly: the optional extra ``lessons``,
``pip install -e '.[lessons]'``) where someone can use it: those packages import, the
code runs in a Jupyter kernel, and the environment variable ``PHOTONMAP_STATIC_FIGURES``
is not set. Everywhere else (a script, the test suite, and the committed notebooks, which
``lessons/build.py`` runs with no one at the controls and that variable set) it shows a
static matplotlib figure in its place: the figure the sliders show at their first values,
and the same photons seen from the same side as the 3-D view starts.

Nothing here computes light: ``draw`` gets the values and calls the lecture's steps.
"""

import importlib.util
import os
from dataclasses import dataclass

import numpy as np

from . import plots

STATIC = "PHOTONMAP_STATIC_FIGURES"


def interactive():
    """True where a widget can be shown and moved (see the module's docstring)."""
    if os.environ.get(STATIC, "") not in ("", "0"):
        return False
    if any(importlib.util.find_spec(name) is None for name in ("ipywidgets", "plotly")):
        return False
    from IPython import get_ipython

    shell = get_ipython()
    return getattr(shell, "kernel", None) is not None     # a Jupyter kernel, not a script


# Sliders

@dataclass(frozen=True)
class Control:
    """One control of :func:`sliders`.

    Attributes
    ----------
    label : str, what it sets
    options : tuple, the values it offers (numbers give a slider, words buttons)
    value : one of ``options``, the value it starts at (the static figure's)
    """

    label: str
    options: tuple
    value: object


def sliders(draw, controls, figsize=(12, 4.5)):
    """Show ``draw(fig, **values)``, with a control for each of ``controls`` ({keyword:
    Control}) where someone can move them: the figure is drawn again for every new value.
    Elsewhere the figure is drawn once, at each control's ``value``."""
    first = {name: control.value for name, control in controls.items()}
    if not interactive():
        show_figure(draw, figsize, first)
        return
    import ipywidgets
    from IPython.display import display

    widgets = {name: control_widget(control) for name, control in controls.items()}

    def redraw(**values):
        show_figure(draw, figsize, values)

    output = ipywidgets.interactive_output(redraw, widgets)
    display(ipywidgets.VBox([ipywidgets.HBox(list(widgets.values())), output]))


def show_figure(draw, figsize, values):
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=figsize)
    draw(fig, **values)
    plt.show()


def control_widget(control):
    """A slider over a control's numbers, or buttons for its words."""
    import ipywidgets

    if all(isinstance(option, str) for option in control.options):
        return ipywidgets.ToggleButtons(options=list(control.options), value=control.value,
                                        description=control.label)
    return ipywidgets.SelectionSlider(
        options=[(f"{option:g}", option) for option in control.options],
        value=control.value, description=control.label, continuous_update=False,
        style={"description_width": "initial"})


# The photon map in 3-D

def photon_cloud(scene, position, colour, title, size=0.6, elevation=12.0, azimuth=-68.0,
                 figsize=(9, 8)):
    """Photons at ``position`` (n, 3), in RGB ``colour`` (n, 3) in [0, 1], inside the
    scene's outlines (lights left out) on a dark ground: a 3-D view that turns where
    someone can turn it, else the matplotlib figure from its first side (``elevation``,
    ``azimuth`` in degrees, as :func:`plots.scene_axes` takes them)."""
    if not interactive():
        import matplotlib.pyplot as plt

        fig = plt.figure(figsize=figsize)
        ax = plots.scene_axes(fig, 111, title, elevation=elevation, azimuth=azimuth)
        plots.dark_background(ax)
        plots.draw_scene(ax, scene, lights=False)
        plots.scatter_points(ax, position, colour, size=size)
        plt.show()
        return
    turnable_cloud(scene, position, colour, title, size, elevation, azimuth).show()


def turnable_cloud(scene, position, colour, title, size, elevation, azimuth):
    """The plotly figure of :func:`photon_cloud`."""
    import plotly.graph_objects as go

    x, y, z = plots.plot_coordinates(position)
    rgb = np.round(np.clip(colour, 0.0, 1.0) * 255).astype(np.int64)      # (n, 3)
    hex_colour = np.char.mod("#%06x", rgb[:, 0] * 65536 + rgb[:, 1] * 256 + rgb[:, 2])
    traces = [go.Scatter3d(x=x, y=y, z=z, mode="markers", name="photons",
                           marker={"size": 1.5 * np.sqrt(size / 0.6), "color": hex_colour},
                           hoverinfo="skip")]
    for outline_colour, _, edges in plots.scene_outlines(scene, lights=False):
        ex, ey, ez = (np.column_stack([axis.reshape(-1, 2), np.full(len(edges), np.nan)])
                      .ravel() for axis in plots.plot_coordinates(edges))
        red, green, blue = np.round(outline_colour * 255).astype(int)
        traces.append(go.Scatter3d(x=ex, y=ey, z=ez, mode="lines", showlegend=False,
                                   line={"color": f"rgb({red},{green},{blue})", "width": 2},
                                   hoverinfo="skip"))
    low, high = scene.bounds
    bx, by, bz = plots.plot_coordinates(np.stack([low, high]))
    centre = np.array([bx.mean(), by.mean(), bz.mean()])
    half = 0.5 * max(np.ptp(bx), np.ptp(by), np.ptp(bz), 1e-9)
    axes = {name: {"range": [c - half, c + half], "title": label, "backgroundcolor":
                   "rgb(31,31,31)", "gridcolor": "rgb(90,90,90)"}
            for name, c, label in zip(("xaxis", "yaxis", "zaxis"), centre,
                                      ("x [m]", "-z [m] (into the box)", "y [m] (up)"))}
    elevation_rad = np.radians(elevation)
    azimuth_rad = np.radians(azimuth)
    eye = 2.0 * np.array([np.cos(elevation_rad) * np.cos(azimuth_rad),
                          np.cos(elevation_rad) * np.sin(azimuth_rad), np.sin(elevation_rad)])
    figure = go.Figure(traces)
    figure.update_layout(title=title, showlegend=False, height=650,
                         margin={"l": 0, "r": 0, "t": 40, "b": 0},
                         scene={**axes, "aspectmode": "cube",
                                "camera": {"eye": dict(zip("xyz", eye))}})
    return figure
