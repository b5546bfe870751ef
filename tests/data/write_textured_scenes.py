"""Write the texture and the textured OBJ that the texture tests read.

    python tests/data/write_textured_scenes.py

- ``textures/checker.png``: 16 x 8 texels, 8-bit sRGB, no gamma or colour-profile chunk
  (Mitsuba 3 and photonmap both read it as sRGB). Texel (column i, row j, row 0 at the
  top) has the sRGB bytes red ``20 + 15 i`` (a ramp across u), green ``220 - 30 j`` (a
  ramp down the image, so a v read upside down shows), blue 180 or 8 in a checker of
  4 x 4 texel blocks (8 is in the sRGB curve's linear toe, below 0.04045 of 255). Width
  and height differ, so a look-up that swaps them shows too.
- ``obj/textured-box.obj`` and ``.mtl``: the floor, the back wall and the tall box of
  ``scenes/cornell.toml``, as quads with ``vt``, all of one material ``checker``
  (``Kd 1 1 1``, ``map_Kd ../textures/checker.png``). The back wall takes the image once,
  (0, 0) at its lower left; the floor twice each way (u and v from 0 to 2: the image
  wraps around); each face of the tall box u from -0.5 to 0.5 and v from 0 to 2
  (negative coordinates wrap as well). Coordinates are written with Python's ``repr``,
  which reads back to the same float64; faces name their corners by positive indices
  (Mitsuba 3's OBJ reader takes no negative ones).
- ``obj/textured-box-flat.toml``: ``obj/textured-box.toml`` (written by hand) with the
  OBJ's faces given one flat colour instead, the texture's mean (the mean of its linear
  texels): the untextured twin whose error the textured scene's is held to.
"""

from pathlib import Path

import numpy as np
from PIL import Image

from photonmap.scene import load_scene
from photonmap.scene.texture import read_texture

HERE = Path(__file__).resolve().parent
WIDTH, HEIGHT = 16, 8


def checker_bytes():
    """(8, 16, 3) uint8, the sRGB bytes of textures/checker.png."""
    column = np.arange(WIDTH)[None, :]
    row = np.arange(HEIGHT)[:, None]
    red = np.broadcast_to(20 + 15 * column, (HEIGHT, WIDTH))
    green = np.broadcast_to(220 - 30 * row, (HEIGHT, WIDTH))
    blue = np.where((column // 4 + row // 4) % 2 == 0, 180, 8)
    return np.stack([red, green, blue], axis=2).astype(np.uint8)


def quads_of(scene, name):
    """The quads (c0, c1, c2, c3) of a shape of cornell.toml: its triangle pairs
    (c0, c1, c2), (c0, c2, c3), as the rectangle and the cube make them."""
    shape = next(shape for shape in scene.shapes if shape.name == name)
    triangles = scene.triangles[shape.start:shape.stop]
    quads = []
    for first, second in zip(triangles[0::2], triangles[1::2]):
        assert (first[0] == second[0]).all() and (first[2] == second[1]).all()
        quads.append([first[0], first[1], first[2], second[2]])
    return quads


def main():
    (HERE / "textures").mkdir(exist_ok=True)
    Image.fromarray(checker_bytes()).save(HERE / "textures" / "checker.png")
    cornell = load_scene("cornell")
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])   # c0 ... c3
    pieces = [("back", quads_of(cornell, "back"), square),
              ("floor", quads_of(cornell, "floor"), 2.0 * square),
              ("tall_box", quads_of(cornell, "large box"), square * [1.0, 2.0] - [0.5, 0.0])]
    lines = ["# The floor, back wall and tall box of scenes/cornell.toml, textured",
             "# (tests/data/write_textured_scenes.py)", "mtllib textured-box.mtl", ""]
    written = 0
    for name, quads, uv in pieces:
        lines += [f"g {name}", "usemtl checker"]
        for quad in quads:
            lines += ["v " + " ".join(repr(float(c)) for c in corner) for corner in quad]
            lines += ["vt " + " ".join(repr(float(c)) for c in corner) for corner in uv]
            lines += ["f " + " ".join(f"{written + k}/{written + k}" for k in range(1, 5)), ""]
            written += 4
    (HERE / "obj" / "textured-box.obj").write_text("\n".join(lines))
    (HERE / "obj" / "textured-box.mtl").write_text(
        "# One textured material (tests/data/write_textured_scenes.py)\n"
        "newmtl checker\nKd 1 1 1\nillum 1\nmap_Kd ../textures/checker.png\n")
    write_flat_twin()


def write_flat_twin():
    mean = read_texture(HERE / "textures" / "checker.png").texels.astype(np.float64)
    mean = mean.reshape(-1, 3).mean(axis=0)
    text = (HERE / "obj" / "textured-box.toml").read_text()
    body = text[text.index("[camera]"):]
    shape = 'file = "textured-box.obj"    # its material from textured-box.mtl\n'
    assert shape in body
    body = body.replace(shape, 'file = "textured-box.obj"\nmaterial = "checker_mean"\n')
    body = body.replace("[materials.white]", "[materials.checker_mean]\ndiffuse = ["
                        + ", ".join(f"{c:.6f}" for c in mean) + "]    # the texture's mean"
                        + "\n\n[materials.white]")
    header = ("# textured-box.toml with the OBJ's faces one flat colour, the mean of\n"
              "# ../textures/checker.png's linear texels: the untextured twin\n"
              "# (../write_textured_scenes.py writes it from textured-box.toml).\n\n")
    (HERE / "obj" / "textured-box-flat.toml").write_text(header + body)


if __name__ == "__main__":
    main()
