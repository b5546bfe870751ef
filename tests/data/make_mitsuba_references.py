"""Render photonmap's scenes with Mitsuba 3: the references the tests hold photonmap to.

    pip install mitsuba
    python tests/data/make_mitsuba_references.py [NAME ...] [--spp 8192] [--runs 8]

NAME is a key of ``REFERENCES`` (default: all). Each scene is read by photonmap, so both
renderers see the same triangles, normals and materials (photonmap's reading of the
scene file, and of the OBJ and MTL); ``photonmap.measure.mitsuba`` converts it (two-sided
diffuse, mirror, glass and GGX glossy BSDFs, one-sided area emitters, box pixel filter, Mitsuba's path
tracer of unbounded depth, ``scalar_rgb``). The runs use seeds 0, 1, ...; their mean is
written (linear RGB, float32, (height, width, 3), row 0 at the top), and the relative MSE
between the means of the even and the odd runs, divided by 4, estimates the reference's
own relative MSE against the truth. Both are printed; the README beside each file keeps
them.

The textured scenes (``MITSUBA_READS_THE_OBJ``) are not converted whole: the textured OBJ
is read by Mitsuba's own OBJ reader and its ``map_Kd`` image by Mitsuba's ``bitmap``
texture (``twosided`` ``diffuse``, flat normals), so the texture coordinates, their v
direction, the sRGB decoding and the bilinear wrapping look-up are Mitsuba's, not
photonmap's; the rest of the scene is converted as above. A glossy MTL material with a
``map_Ks`` (``glossy-floor``) is written here from its MTL keys, not from photonmap's
reading: a ``blendbsdf`` of weight Ks (grey) of a two-sided ``diffuse`` of Kd / (1 - Ks)
and a two-sided GGX ``roughconductor`` of alpha sqrt(2 / (Ns + 2)) whose reflectance is a
``bitmap`` of the map, so that f = Kd / pi + Ks T f_GGX.
"""

import argparse
import time
import tomllib
from pathlib import Path

import numpy as np

from photonmap.measure import mitsuba
from photonmap.scene import load_scene, scene_from_dict
from photonmap.scene.mtl import find_texture, read_map, read_mtl
from photonmap.support.image import relative_mse

DATA = Path(__file__).resolve().parent
REFERENCES = {   # name: (scene, file written, width, height)
    "CornellBox-Original": (DATA / "obj" / "CornellBox-Original.toml",
                            DATA / "obj" / "CornellBox-Original-mitsuba.npy", 128, 128),
    "CornellBox-Original-bare": (DATA / "obj" / "CornellBox-Original.obj",
                                 DATA / "obj" / "CornellBox-Original-bare-mitsuba.npy", 256, 256),
    "cornell_box": (DATA / "obj" / "cornell_box.toml",
                    DATA / "obj" / "cornell_box-mitsuba.npy", 128, 128),
    "cornell-twosided": ("cornell", DATA / "cornell-twosided-256.npy", 256, 256),
    "cornell-spheres": ("cornell-spheres", DATA / "cornell-spheres-128.npy", 128, 128),
    "cornell-glossy": (DATA / "cornell-glossy.toml", DATA / "cornell-glossy-128.npy", 128, 128),
    "cornell-materials": ("cornell-materials", DATA / "cornell-materials-128.npy", 128, 128),
    "textured-box": (DATA / "obj" / "textured-box.toml",
                     DATA / "obj" / "textured-box-mitsuba.npy", 128, 128),
    "textured-box-flat": (DATA / "obj" / "textured-box-flat.toml",
                          DATA / "obj" / "textured-box-flat-mitsuba.npy", 128, 128),
    "glossy-floor": (DATA / "obj" / "glossy-floor.toml",
                     DATA / "obj" / "glossy-floor-mitsuba.npy", 128, 128),
}
MITSUBA_READS_THE_OBJ = {"textured-box", "textured-box-flat", "glossy-floor"}


def obj_read_by_mitsuba(toml_file, width, height):
    """The Mitsuba scene of a TOML scene whose ``mesh`` shape is an OBJ of one material:
    Mitsuba reads that OBJ itself, with a bitmap texture of its MTL's ``map_Kd`` (or the
    scene file's flat colour, where the shape names a TOML material); photonmap
    converts the other shapes."""
    with open(toml_file, "rb") as file:
        data = tomllib.load(file)
    (mesh,) = [shape for shape in data["shapes"] if shape["type"] == "mesh"]
    assert not set(mesh) & {"translate", "rotate", "scale", "matrix"}   # placed as written
    rest = dict(data, shapes=[shape for shape in data["shapes"] if shape is not mesh])
    rest["materials"] = {name: table for name, table in data["materials"].items()
                         if name != mesh.get("material")}
    result = mitsuba.scene_dict(scene_from_dict(rest, path=toml_file), width=width,
                                height=height)
    obj_file = Path(toml_file).parent / mesh["file"]
    if "material" in mesh:
        bsdf = diffuse_bsdf(mitsuba.rgb(data["materials"][mesh["material"]]["diffuse"]))
    else:
        mtl_file = obj_file.with_suffix(".mtl")
        ((name, keys),) = read_mtl(mtl_file).items()
        bsdf = glossy_map_bsdf(mtl_file, keys) if "map_Ks" in keys else textured_bsdf(
            mtl_file, keys)
    result["mesh-obj"] = {"type": "obj", "filename": str(obj_file), "face_normals": True,
                          "bsdf": bsdf}
    return result


def diffuse_bsdf(reflectance):
    return {"type": "twosided", "bsdf": {"type": "diffuse", "reflectance": reflectance}}


def textured_bsdf(mtl_file, keys):
    """A map_Kd material of Kd 1: the map is the reflectance itself."""
    assert keys["Kd"] == ["1", "1", "1"]
    image = find_texture(mtl_file, read_map(keys["map_Kd"])[0])
    return diffuse_bsdf({"type": "bitmap", "filename": str(image)})   # bilinear, repeat, sRGB


def glossy_map_bsdf(mtl_file, keys):
    """Kd and a grey Ks with map_Ks (illum 2, Ns): f = Kd / pi + Ks T f_GGX."""
    assert keys["illum"] == ["2"] and "map_Kd" not in keys and "map_Ns" not in keys
    ks = {float(k) for k in keys["Ks"]}
    assert len(ks) == 1                                # one grey: the blend's weight
    (ks,) = ks
    kd = [float(k) / (1.0 - ks) for k in keys["Kd"]]
    alpha = float(np.sqrt(2.0 / (float(keys["Ns"][0]) + 2.0)))
    image = find_texture(mtl_file, read_map(keys["map_Ks"])[0])
    lobe = {"type": "twosided", "bsdf": {
        "type": "roughconductor", "distribution": "ggx", "alpha": alpha, "material": "none",
        "specular_reflectance": {"type": "bitmap", "filename": str(image)}}}
    return {"type": "blendbsdf", "weight": ks, "bsdf_0": diffuse_bsdf(mitsuba.rgb(kd)),
            "bsdf_1": lobe}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--spp", type=int, default=8192, help="samples per pixel in all")
    parser.add_argument("--runs", type=int, default=8, help="runs (seeds) they are cut in")
    parser.add_argument("names", nargs="*", default=list(REFERENCES))
    arguments = parser.parse_args()
    for name in arguments.names:
        scene_name, out, width, height = REFERENCES[name]
        if name in MITSUBA_READS_THE_OBJ:
            loaded = mitsuba.load(obj_read_by_mitsuba(scene_name, width, height))
        else:
            loaded = mitsuba.load(load_scene(scene_name), width=width, height=height)
        start = time.perf_counter()
        images = [mitsuba.render(loaded, arguments.spp // arguments.runs, seed=seed)[0]
                  for seed in range(arguments.runs)]
        seconds = time.perf_counter() - start
        mean = np.mean(images, axis=0)
        noise = relative_mse(np.mean(images[0::2], axis=0), np.mean(images[1::2], axis=0)) / 4
        np.save(out, mean.astype(np.float32))
        print(f"{name}: {width}x{height}, {arguments.spp} spp in {arguments.runs} runs, "
              f"{seconds:.0f} s; channel means {np.round(mean.mean(axis=(0, 1)), 5).tolist()};"
              f" its own relative MSE about {noise:.2g}; wrote {out}", flush=True)


if __name__ == "__main__":
    main()
