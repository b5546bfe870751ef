"""Write scenes/cornell.toml's box as many small triangles: fine-cornell.obj/.mtl/.toml.

    python tests/data/obj/write_fine_cornell.py OUT_DIR [--edge 0.02]

A scene of many small triangles, as a scanned or finely modelled mesh brings: each of
cornell.toml's 36 triangles is cut into s^2 equal triangles by its barycentric grid (s
cuts along each edge, s the least that makes the longest edge at most ``--edge`` metres),
so the surfaces are cornell.toml's own, flat and in the same places, and the Mitsuba
image of cornell.toml (tests/data/cornell-256.npy) is this scene's reference too. At the
default 2 cm, 270,016 triangles; at 200,000 photons a triangle receives about 1.5 of the
photons stored, far fewer than a radiance estimate's k.

The TOML has cornell.toml's camera and no [render] table: the program's defaults render
it. The files are a few MB, so they are written where they are needed (a benchmark's
cache, a test's temporary folder), not kept in the repository.
"""

import argparse
import math
from pathlib import Path

import numpy as np

from photonmap.scene import load_scene


def grid_triangles(corners, cuts):
    """The cuts^2 triangles of one triangle's barycentric grid.

    Parameters
    ----------
    corners : (3, 3) float64, the triangle's vertices v0, v1, v2
    cuts : int, s

    Returns
    -------
    vertices : ((s + 1)(s + 2) / 2, 3) float64, the grid points v0 + (i/s)(v1 - v0) +
        (j/s)(v2 - v0), i + j <= s
    faces : (s^2, 3) int64, rows of ``vertices``, wound as (v0, v1, v2) is
    """
    i, j = np.meshgrid(np.arange(cuts + 1), np.arange(cuts + 1), indexing="ij")
    keep = (i + j) <= cuts
    i = i[keep]
    j = j[keep]
    number = np.full((cuts + 2, cuts + 2), -1, dtype=np.int64)     # grid (i, j) -> row
    number[i, j] = np.arange(len(i))
    vertices = (corners[0] + np.outer(i / cuts, corners[1] - corners[0])
                + np.outer(j / cuts, corners[2] - corners[0]))
    ci, cj = np.meshgrid(np.arange(cuts), np.arange(cuts), indexing="ij")
    lower = (ci + cj) <= cuts - 1                                   # (i, j), (i+1, j), (i, j+1)
    upper = (ci + cj) <= cuts - 2                                   # (i+1, j), (i+1, j+1), (i, j+1)
    faces = [np.stack([number[ci[lower], cj[lower]], number[ci[lower] + 1, cj[lower]],
                       number[ci[lower], cj[lower] + 1]], axis=1),
             np.stack([number[ci[upper] + 1, cj[upper]], number[ci[upper] + 1, cj[upper] + 1],
                       number[ci[upper], cj[upper] + 1]], axis=1)]
    return vertices, np.concatenate(faces)


def write_fine_cornell(folder, edge=0.02):
    """Write fine-cornell.obj, .mtl and .toml into ``folder``; return the .toml's path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    scene = load_scene("cornell")
    obj = ["# scenes/cornell.toml's box as many small triangles (write_fine_cornell.py)",
           "mtllib fine-cornell.mtl"]
    count = 0
    for shape in scene.shapes:
        obj += [f"g {shape.name.replace(' ', '_')}",
                f"usemtl {scene.materials[shape.material].name}"]
        for corners in scene.triangles[shape.start:shape.stop]:
            longest = max(np.linalg.norm(corners[a] - corners[b]) for a, b in
                          ((0, 1), (1, 2), (2, 0)))
            cuts = max(1, math.ceil(longest / edge - 1e-9))
            vertices, faces = grid_triangles(corners, cuts)
            obj += [f"v {x!r} {y!r} {z!r}" for x, y, z in vertices.tolist()]
            # Negative indices: each grid's vertices are the last len(vertices) written
            relative = faces - len(vertices)
            obj += [f"f {a} {b} {c}" for a, b, c in relative.tolist()]
            count += len(faces)
    (folder / "fine-cornell.obj").write_text("\n".join(obj) + "\n")
    mtl = ["# scenes/cornell.toml's materials (write_fine_cornell.py)"]
    for material in scene.materials:
        mtl += ["", f"newmtl {material.name}",
                "Kd " + " ".join(repr(float(c)) for c in material.diffuse)]
        if material.is_emissive:
            mtl += ["Ke " + " ".join(repr(float(c)) for c in material.emission)]
        mtl += ["illum 1"]
    (folder / "fine-cornell.mtl").write_text("\n".join(mtl) + "\n")
    camera = scene.camera
    toml = [f"# scenes/cornell.toml's box as {count:,} triangles of at most {edge} m a side "
            "(write_fine_cornell.py); no [render] table", "",
            "[camera]",
            f"position = {[float(c) for c in camera.position]}",
            f"look_at = {[float(c) for c in camera.look_at]}",
            f"up = {[float(c) for c in camera.up]}",
            f"fov = {float(camera.fov)!r}",
            f"width = {camera.width}",
            f"height = {camera.height}", "",
            "[[shapes]]", 'name = "box"', 'type = "mesh"', 'file = "fine-cornell.obj"', ""]
    path = folder / "fine-cornell.toml"
    path.write_text("\n".join(toml))
    return path


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folder", help="where to write the three files")
    parser.add_argument("--edge", type=float, default=0.02,
                        help="the longest edge of a small triangle [m]")
    arguments = parser.parse_args()
    print(f"wrote {write_fine_cornell(arguments.folder, arguments.edge)}")


if __name__ == "__main__":
    main()
