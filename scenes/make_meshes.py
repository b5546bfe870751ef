"""Write the Wavefront OBJ/MTL meshes of the caustic scenes (run from anywhere).

    python scenes/make_meshes.py

- ``meshes/caustic-ring.obj``: a metal ring, a thin-walled open cylinder of radius 0.5 m,
  height 0.35 m and wall 5 mm, a mirror inside and dull metal outside (a coffee cup's
  wall: under caustic-ring.toml's far light its caustic is a nephroid);
- ``meshes/pepper-shaker.obj``: a glass pepper shaker, walls 24 cm thick around a cavity
  of radius 6 cm and an 8 cm glass bottom, with a mirror cap; its ``.mtl`` gives the glass (``illum 7``, ``Ni 1.5``) and
  the mirror (``illum 3``, ``Ks``).

Every piece is a surface of revolution about the y axis, written with its vertex normals
(smooth around the axis, flat across the piece's ends) and wound so that the geometric
normal points out of the solid, as the dielectric's inside/outside test needs.
"""

from pathlib import Path

import numpy as np

MESHES = Path(__file__).resolve().parent / "meshes"
SEGMENTS = 256          # around the axis


# Pieces: (vertices (v, 3), normals (v, 3), faces (f, 3))

def ring_points(radius, y, segments):
    angle = 2.0 * np.pi * np.arange(segments) / segments
    return np.stack([radius * np.cos(angle), np.full(segments, y), -radius * np.sin(angle)],
                    axis=1)


def wound(vertices, faces, normals):
    """Flip the faces whose winding disagrees with their vertex normals."""
    v = vertices[faces]
    face_normal = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    wrong = np.einsum("ij,ij->i", face_normal, normals[faces].mean(axis=1)) < 0
    faces = faces.copy()
    faces[wrong] = faces[wrong][:, [0, 2, 1]]
    return faces


def cylinder_wall(radius, y0, y1, outward, segments=SEGMENTS):
    """The side of a cylinder; normals radial, outward or towards the axis."""
    vertices = np.concatenate([ring_points(radius, y0, segments),
                               ring_points(radius, y1, segments)])
    normals = vertices * [1.0, 0.0, 1.0] / radius * (1.0 if outward else -1.0)
    i = np.arange(segments)
    j = (i + 1) % segments
    faces = np.concatenate([np.stack([i, j, j + segments], axis=1),
                            np.stack([i, j + segments, i + segments], axis=1)])
    return vertices, normals, wound(vertices, faces, normals)


def annulus(inner, outer, y, up, segments=SEGMENTS):
    """A flat ring (a disc if inner == 0) at height y, facing up or down."""
    if inner == 0:
        vertices = np.concatenate([[[0.0, y, 0.0]], ring_points(outer, y, segments)])
        i = np.arange(segments)
        faces = np.stack([np.zeros(segments, int), 1 + i, 1 + (i + 1) % segments], axis=1)
    else:
        vertices = np.concatenate([ring_points(inner, y, segments),
                                   ring_points(outer, y, segments)])
        i = np.arange(segments)
        j = (i + 1) % segments
        faces = np.concatenate([np.stack([i, j, j + segments], axis=1),
                                np.stack([i, j + segments, i + segments], axis=1)])
    normals = np.tile([0.0, 1.0 if up else -1.0, 0.0], (len(vertices), 1))
    return vertices, normals, wound(vertices, faces, normals)


# Writing OBJ and MTL

def write_obj(path, mtl_name, groups):
    """groups: list of (material name, [pieces]); one ``usemtl`` block each."""
    lines = [f"# written by scenes/make_meshes.py", f"mtllib {mtl_name}"]
    offset = 0
    for material, pieces in groups:
        lines.append(f"usemtl {material}")
        for vertices, normals, faces in pieces:
            lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in vertices]
            lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in normals]
            lines += [f"f {a}//{a} {b}//{b} {c}//{c}" for a, b, c in faces + offset + 1]
            offset += len(vertices)
    path.write_text("\n".join(lines) + "\n")


def caustic_ring():
    radius, height, wall = 0.5, 0.35, 0.005
    mirror = [cylinder_wall(radius, 0.0, height, outward=False)]        # the inside
    metal = [cylinder_wall(radius + wall, 0.0, height, outward=True),
             annulus(radius, radius + wall, height, up=True)]
    write_obj(MESHES / "caustic-ring.obj", "caustic-ring.mtl",
              [("mirror", mirror), ("metal", metal)])
    (MESHES / "caustic-ring.mtl").write_text(
        "# the inside: polished metal, a mirror (illum 3) of reflectance Ks\n"
        "newmtl mirror\nKd 0 0 0\nKs 0.95 0.93 0.88\nillum 3\n"
        "# the outside and the rim: dull metal, diffuse\n"
        "newmtl metal\nKd 0.3 0.3 0.3\nillum 2\n")


def pepper_shaker():
    # Walls 24 cm thick around a 6 cm cavity: the rays that miss the cavity cross solid
    # glass and focus just behind the shaker; those through the cavity spread into a fan
    # whose edges (the rays that graze the cavity) are bright lines in the shadow.
    outer, inner, height, bottom = 0.3, 0.06, 0.8, 0.08
    cap_radius, cap_height = 0.305, 0.16
    glass = [cylinder_wall(outer, 0.0, height, outward=True),
             cylinder_wall(inner, bottom, height, outward=False),
             annulus(inner, outer, height, up=True),                      # the top rim
             annulus(0.0, outer, 0.0, up=False),                          # the base
             annulus(0.0, inner, bottom, up=True)]                        # the inner floor
    cap = [cylinder_wall(cap_radius, height + 0.001, height + cap_height, outward=True),
           annulus(0.0, cap_radius, height + cap_height, up=True),
           annulus(0.0, cap_radius, height + 0.001, up=False)]
    write_obj(MESHES / "pepper-shaker.obj", "pepper-shaker.mtl",
              [("glass", glass), ("cap", cap)])
    (MESHES / "pepper-shaker.mtl").write_text(
        "# the shaker: clear glass (illum 7: refraction with Fresnel), index Ni\n"
        "newmtl glass\nKd 0 0 0\nKs 1 1 1\nNi 1.5\nTf 1 1 1\nillum 7\n"
        "# the cap: polished metal, a mirror (illum 3) of reflectance Ks\n"
        "newmtl cap\nKd 0 0 0\nKs 0.9 0.9 0.9\nillum 3\n")


if __name__ == "__main__":
    MESHES.mkdir(exist_ok=True)
    caustic_ring()
    pepper_shaker()
    for path in sorted(MESHES.iterdir()):
        print(f"wrote {path} ({path.stat().st_size:,} bytes)")
