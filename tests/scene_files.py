"""Small scene files the tests write into a temporary folder."""

QUADS_OBJ = ("mtllib quads.mtl\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 2 0 0\nv 3 0 0\nv 3 1 0\n"
             "v 2 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nusemtl wood\nf 1/1 2/2 3/3 4/4\n"
             "f 5 6 7 8\n")
QUADS_TOML = ('[camera]\nposition = [1.5, 0.5, 4]\nlook_at = [1.5, 0.5, 0]\nfov = 60\nwidth = 8\n'
              'height = 8\n[[shapes]]\nname = "quads"\ntype = "mesh"\nfile = "quads.obj"\n'
              '[[lights]]\nposition = [1.5, 0.5, 2]\nintensity = 1\n')


def write_quads(folder, material_lines):
    """Two unit quads of the MTL material "wood" (``material_lines`` after its newmtl):
    the first (x, y in [0, 1] at z = 0) with vt (u, v) = (x, y), the second (x in
    [2, 3]) without, under a point light. Returns the scene file, quads.toml."""
    (folder / "quads.mtl").write_text("newmtl wood\n" + material_lines)
    (folder / "quads.obj").write_text(QUADS_OBJ)
    scene_file = folder / "quads.toml"
    scene_file.write_text(QUADS_TOML)
    return scene_file
