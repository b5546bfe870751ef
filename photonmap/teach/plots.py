"""Plots the lesson notebooks share (lessons/*.ipynb): images, scenes and photons in 3-D.

Nothing here computes light; it only draws what the lecture steps return.

- :func:`show_image` shows a linear radiance image as the PNG would: sRGB tone mapping
  (:func:`image.linear_to_srgb`) after an exposure scale.
- The 3-D plots put the scene's up axis (+y) up and look into the box the way the scene's
  camera does: the scene's point (x, y, z) is drawn at (x, -z, y), so the Cornell box's red
  wall (x = -1) is on the left and its open side faces the viewer.
"""

import numpy as np

from ..support.image import linear_to_srgb


# Images

def show_image(ax, linear, title=None, exposure=1.0):
    """Show a (h, w, 3) linear radiance image with sRGB tone mapping, no axes."""
    ax.imshow(linear_to_srgb(np.asarray(linear, dtype=np.float64) * exposure),
              interpolation="nearest")
    ax.set_xticks([])
    ax.set_yticks([])
    if title:
        ax.set_title(title)
    return ax


# The scene in 3-D

def plot_coordinates(points):
    """Scene points (n, 3) as the (x, -z, y) the 3-D axes draw, y up."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    return points[:, 0], -points[:, 2], points[:, 1]


def scene_axes(fig, position=111, title=None, elevation=12.0, azimuth=-68.0):
    """3-D axes labelled in metres, looking into the scene from the camera's side."""
    ax = fig.add_subplot(position, projection="3d")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("-z [m] (into the box)")
    ax.set_zlabel("y [m] (up)")
    ax.view_init(elev=elevation, azim=azimuth)
    if title:
        ax.set_title(title)
    return ax


def dark_background(ax, grey=0.12):
    """Dark panes for 3-D axes (or a dark face for 2-D ones), so light points show."""
    if hasattr(ax, "zaxis"):
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_pane_color((grey, grey, grey, 1.0))
    else:
        ax.set_facecolor((grey, grey, grey))
    return ax


def draw_scene(ax, scene, alpha=0.05, lights=True, shapes=None):
    """The scene's shapes: their outlines (feature edges) in their material's colour,
    and their faces faintly. Emitters are drawn in yellow, unless ``lights`` is False;
    ``shapes``, a list of names, draws only those.
    """
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    for colour, triangles, edges in scene_outlines(scene, lights, shapes):
        x, y, z = plot_coordinates(triangles)
        faces = np.stack([x, y, z], axis=1).reshape(-1, 3, 3)
        ax.add_collection3d(Poly3DCollection(faces, facecolor=(*colour, alpha),
                                             edgecolor="none"))
        if len(edges):
            x, y, z = plot_coordinates(edges)
            ax.add_collection3d(Line3DCollection(
                np.stack([x, y, z], axis=1).reshape(-1, 2, 3), colors=[colour],
                linewidths=1.0))
    low, high = scene.bounds
    set_equal_box(ax, low, high)
    return ax


def scene_outlines(scene, lights=True, shapes=None):
    """(colour (3,), triangles (t, 3, 3), feature edges (e, 2, 3)) of each shape drawn:
    what :func:`draw_scene` and the 3-D views of :mod:`photonmap.teach.widgets` draw."""
    outlines = []
    for shape in scene.shapes:
        if shapes is not None and shape.name not in shapes:
            continue
        triangles = scene.triangles[shape.start:shape.stop]          # (t, 3, 3)
        colour = np.clip(scene.diffuse[shape.material] + scene.specular[shape.material]
                         + scene.transmission[shape.material], 0.0, 1.0) * 0.8
        if scene.emission[shape.material].max() > 0:
            if not lights:
                continue
            colour = np.array([1.0, 0.75, 0.0])
        outlines.append((colour, triangles, feature_edges(triangles)))
    return outlines


def feature_edges(triangles, degrees=20.0):
    """The edges (e, 2, 3) that outline a shape: those of one triangle only, and those
    between two triangles whose planes bend by more than ``degrees`` (so a square's
    diagonal and a sphere's facets are left out).
    """
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]],
                            triangles[:, [2, 0]]])                     # (3t, 2, 3)
    cross = np.cross(triangles[:, 1] - triangles[:, 0], triangles[:, 2] - triangles[:, 0])
    normal = cross / np.maximum(np.linalg.norm(cross, axis=1, keepdims=True), 1e-300)
    normal = np.concatenate([normal, normal, normal])                  # (3t, 3)
    # The same edge in two triangles: the same two end points, in either order
    a = np.round(edges[:, 0], 9)
    b = np.round(edges[:, 1], 9)
    difference = a - b
    first_axis = np.argmax(difference != 0, axis=1)
    swap = difference[np.arange(len(a)), first_axis] > 0
    key = np.concatenate([np.where(swap[:, None], b, a), np.where(swap[:, None], a, b)],
                         axis=1)                                        # (3t, 6)
    _, first, group, count = np.unique(key, axis=0, return_index=True,
                                       return_inverse=True, return_counts=True)
    group = group.ravel()
    normal_sum = np.zeros((len(count), 3))
    np.add.at(normal_sum, group, normal)
    partner = normal_sum[group] - normal                                # the other face's
    bend = np.einsum("ij,ij->i", normal, partner) < np.cos(np.radians(degrees))
    single = count[group] == 1
    shared_bend = (count[group] == 2) & bend
    is_first = np.zeros(len(group), dtype=bool)
    is_first[first] = True
    return edges[is_first & (single | shared_bend)]


def set_equal_box(ax, low, high):
    """Equal scales on the three axes over the scene box [low, high] (scene coordinates)."""
    x, y, z = plot_coordinates(np.stack([low, high]))
    centre = np.array([x.mean(), y.mean(), z.mean()])
    half = 0.5 * max(np.ptp(x), np.ptp(y), np.ptp(z), 1e-9)
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)
    ax.set_zlim(centre[2] - half, centre[2] + half)
    ax.set_box_aspect((1, 1, 1))


def scatter_points(ax, points, colour, size=2.0, **options):
    """Points (n, 3) of the scene as a 3-D scatter."""
    x, y, z = plot_coordinates(points)
    return ax.scatter(x, y, z, c=colour, s=size, depthshade=False, **options)


def draw_arrows(ax, start, direction, length=0.3, colour="tab:orange", **options):
    """Arrows from ``start`` (n, 3) along unit ``direction`` (n, 3), ``length`` [m] long."""
    x, y, z = plot_coordinates(start)
    u, v, w = plot_coordinates(direction)
    return ax.quiver(x, y, z, u, v, w, length=length, color=colour, linewidth=0.6,
                     arrow_length_ratio=0.25, **options)


def power_colours(power):
    """Each photon's RGB power scaled so its brightest channel is 1: the colour it carries."""
    power = np.asarray(power, dtype=np.float64)
    peak = power.max(axis=1, keepdims=True)
    return np.clip(power / np.where(peak > 0, peak, 1.0), 0.0, 1.0)
