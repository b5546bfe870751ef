"""photonmap.teach.widgets: the lessons' sliders and 3-D views, and their static figures.

Without a front end (here, and wherever the ``lessons`` extra is not installed) each
widget is a static matplotlib figure: the sliders' figure at the controls' first values,
and the photons seen from the side the 3-D view starts from. The interactive forms need
ipywidgets and plotly (the ``lessons`` extra); their tests run where it is installed.
"""

import matplotlib.pyplot as plt
import numpy as np
import pytest

from photonmap import load_scene
from photonmap.teach import plots, widgets


@pytest.fixture
def shown(monkeypatch):
    """The figures plt.show() is asked to show, kept instead of shown."""
    figures = []
    monkeypatch.setattr(plt, "show", lambda: figures.append(plt.gcf()))
    yield figures
    plt.close("all")


def test_no_front_end_means_static(monkeypatch):
    monkeypatch.setenv(widgets.STATIC, "1")
    assert not widgets.interactive()
    monkeypatch.delenv(widgets.STATIC)
    assert not widgets.interactive()         # a test run is no Jupyter kernel


def test_sliders_draw_once_at_the_first_values(shown, monkeypatch):
    monkeypatch.setenv(widgets.STATIC, "1")
    calls = []

    def draw(fig, k, kind):
        calls.append((k, kind))
        fig.subplots().plot([0, k])

    widgets.sliders(draw, {"k": widgets.Control("k", (10, 100, 1000), 100),
                           "kind": widgets.Control("filter", ("box", "cone"), "cone")})
    assert calls == [(100, "cone")]
    assert len(shown) == 1 and len(shown[0].axes) == 1


def test_photon_cloud_is_the_map_from_its_first_side(shown, monkeypatch):
    monkeypatch.setenv(widgets.STATIC, "1")
    scene = load_scene("cornell")
    rng = np.random.default_rng(1)
    position = rng.uniform(-1, 1, (500, 3))
    colour = rng.uniform(0, 1, (500, 3))
    widgets.photon_cloud(scene, position, colour, "the map", elevation=20.0, azimuth=-60.0)
    [fig] = shown
    [ax] = fig.axes
    assert ax.name == "3d" and ax.get_title() == "the map"
    assert (ax.elev, ax.azim) == (20.0, -60.0)
    points = [c for c in ax.collections if c.get_offsets().shape[0] == 500]
    assert len(points) == 1
    drawn = points[0].get_facecolors()[:, :3]     # in the order of their depth, as drawn
    nearest = np.abs(drawn[:, None, :] - colour[None, :, :]).max(axis=2).min(axis=1)
    assert len(drawn) >= 0.99 * len(colour) and nearest.max() < 1e-9


def test_the_turnable_view_starts_where_the_static_figure_is():
    pytest.importorskip("plotly", reason="the lessons extra is not installed")
    scene = load_scene("cornell")
    rng = np.random.default_rng(2)
    position = rng.uniform(-1, 1, (300, 3))
    colour = rng.uniform(0, 1, (300, 3))
    figure = widgets.turnable_cloud(scene, position, colour, "the map", 0.6, 20.0, -60.0)
    photons = figure.data[0]
    x, y, z = plots.plot_coordinates(position)
    np.testing.assert_allclose(photons.x, x)
    np.testing.assert_allclose(photons.y, y)
    np.testing.assert_allclose(photons.z, z)
    expected = ["#%02x%02x%02x" % tuple(c) for c in np.round(colour * 255).astype(int)]
    assert list(photons.marker.color) == expected
    eye = figure.layout.scene.camera.eye
    direction = np.array([eye.x, eye.y, eye.z]) / np.linalg.norm([eye.x, eye.y, eye.z])
    elevation, azimuth = np.radians(20.0), np.radians(-60.0)
    np.testing.assert_allclose(direction, [np.cos(elevation) * np.cos(azimuth),
                                           np.cos(elevation) * np.sin(azimuth),
                                           np.sin(elevation)], atol=1e-12)
    # the scene's outlines, one line trace a shape (the light left out, as in the figure)
    assert len(figure.data) == 1 + len(plots.scene_outlines(scene, lights=False))


def test_controls_are_sliders_for_numbers_and_buttons_for_words():
    pytest.importorskip("ipywidgets", reason="the lessons extra is not installed")
    slider = widgets.control_widget(widgets.Control("k", (10, 100, 1000), 100))
    buttons = widgets.control_widget(widgets.Control("filter", ("box", "cone"), "cone"))
    assert type(slider).__name__ == "SelectionSlider" and slider.value == 100
    assert type(buttons).__name__ == "ToggleButtons" and buttons.value == "cone"
