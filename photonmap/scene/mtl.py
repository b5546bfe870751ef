"""Wavefront MTL materials: what each material of an OBJ file is, in photonmap's terms.

``newmtl name`` starts a material; of its keys, ``Kd``, ``Ks``, ``Ke``, ``Ni``, ``d``,
``Tr``, ``Tf`` and ``illum`` are read (:func:`mtl_material` says how). Every other key
(``Ka``, ``Ns``, the texture maps ``map_*``, ``bump``, ...) is left out, and the note on
each material says which.
"""

import numpy as np

from .checks import read_material
from .model import SceneError
from .obj import NO_MATERIAL, read_statements

MTL_KEYS = ("kd", "ks", "ke", "ni", "d", "tr", "tf", "illum")       # what is read
DEFAULT_DIFFUSE = 0.8          # Kd of a material the files do not define


def read_mtl(path):
    """{material name: {key: [words]}} of an MTL file, as written."""
    materials = {}
    current = None
    for number, keyword, arguments in read_statements(path):
        if keyword == "newmtl":
            current = materials.setdefault(" ".join(arguments), {})
        elif current is None:
            raise SceneError(path, f"line {number}", f"{keyword} before any newmtl")
        else:
            current[keyword] = arguments
    return materials


def mtl_numbers(keys, key, default):
    """An MTL key's numbers (one number is grey: it fills the three channels)."""
    if key not in keys:
        return list(default)
    values = [float(x) for x in keys[key]]
    if not values:
        raise ValueError(f"{key} has no value")
    return values * 3 if len(values) == 1 and len(default) == 3 else values[:len(default)]


def mtl_material(path, entry, name, keys):
    """A :class:`Material` from one MTL material's keys, and the words saying how.

    - ``Kd`` diffuse reflectance (0.8 if not given); ``Ke`` emitted radiance;
    - ``Ks`` with ``illum`` 3 or 5: a mirror of reflectance Ks (with any other illum, Ks
      is a highlight, which photon mapping leaves out);
    - glass where ``illum`` is 4, 6 or 7, or ``d`` < 1, or ``Tr`` > 0: a dielectric of
      index ``Ni`` (1.5 if not given) whose transmission is ``Tf`` (1 if not given)
      times the transparency (``1 - d``, else ``Tr``, else 1), the diffuse part Kd times
      what is left.

    Returns
    -------
    (Material, kind, left_out): kind is "diffuse", "mirror", "glass" (with its index and
    transmission: :func:`glass_reading`) or a mixture joined by " + ", with "emitter"
    where Ke > 0; left_out lists the keys not read.
    """
    written = keys
    keys = {key.lower(): value for key, value in keys.items()}
    try:
        kd = mtl_numbers(keys, "kd", [DEFAULT_DIFFUSE] * 3)
        ks = mtl_numbers(keys, "ks", [0.0] * 3)
        ke = mtl_numbers(keys, "ke", [0.0] * 3)
        tf = mtl_numbers(keys, "tf", [1.0] * 3)
        ni, d, tr = (mtl_numbers(keys, key, [value])[0]
                     for key, value in (("ni", 1.5), ("d", 1.0), ("tr", 0.0)))
        illum = int(mtl_numbers(keys, "illum", [2.0])[0])
    except (TypeError, ValueError) as error:
        raise SceneError(path, entry, f"material {name}: a key is not a number "
                                      f"({error})") from None
    table = {"diffuse": kd, "emission": ke, "ior": ni}
    left_out = [key for key in written if key.lower() not in MTL_KEYS]
    if illum in (4, 6, 7) or d < 1.0 or tr > 0.0:
        transparency = 1.0 - d if d < 1.0 else (tr if tr > 0.0 else 1.0)
        table["transmission"] = [transparency * t for t in tf]
        table["diffuse"] = [(1.0 - transparency) * k for k in kd]
        if any(k > 0 for k in ks):
            left_out.insert(0, "Ks (glass reflects as Fresnel says)")
    elif illum in (3, 5):
        table["specular"] = ks
    elif any(k > 0 for k in ks):
        left_out.insert(0, f"Ks (a highlight with illum {illum})")
    material = read_material(path, f"{entry} (MTL material {name})", name, table)
    parts = [kind for kind, colour in (("diffuse", material.diffuse),
                                       ("mirror", material.specular),
                                       (glass_reading(keys, material), material.transmission))
             if np.any(colour > 0)]
    parts += ["emitter"] if material.is_emissive else []
    return material, " + ".join(parts) or "black", left_out


def glass_reading(keys, material):
    """What the glass was read as, and from which keys, so that a dark or odd glass shows
    why: "glass, index 2.5, transmission 0.1 (Tf)"."""
    index = f"{material.ior:g}" + ("" if "ni" in keys else " (no Ni)")
    levels = np.unique(material.transmission)
    amount = (f"{levels[0]:g}" if len(levels) == 1
              else "(" + ", ".join(f"{t:g}" for t in material.transmission) + ")")
    sources = ["Tf"] if "tf" in keys else []
    if mtl_numbers(keys, "d", [1.0])[0] < 1.0:
        sources.append("(1 - d)" if sources else "1 - d")
    elif mtl_numbers(keys, "tr", [0.0])[0] > 0.0:
        sources.append("Tr")
    source = " x ".join(sources) or "no Tf, d or Tr: clear"
    return f"glass, index {index}, transmission {amount} ({source})"


def obj_materials(path, entry, obj_file, mesh):
    """The Materials of an OBJ's material names, from its MTL files, and what was read.

    A name no MTL file defines (the file missing, or the name not in it) and the faces
    before any usemtl get grey diffuse Kd 0.8, and the description says so.

    Returns
    -------
    materials : list of Material, one per ``mesh.material_names``
    descriptions : list of str, for each: how it was read and what was left out
    notes : list of str, about the MTL files (missing, or none named)
    """
    defined = {}
    notes = []
    for library in mesh.mtllibs:
        mtl_file = obj_file.parent / library
        if mtl_file.exists():
            defined.update(read_mtl(mtl_file))
        else:
            notes.append(f"MTL file {library} not found beside {obj_file.name}")
    if not mesh.mtllibs:
        notes.append(f"{obj_file.name} names no MTL file (mtllib)")
    materials = []
    descriptions = []
    for name in mesh.material_names:
        if name in defined:
            material, kind, left_out = mtl_material(path, entry, name, defined[name])
            description = kind + (f" (left out: {', '.join(left_out)})" if left_out else "")
        else:
            material = read_material(path, entry, name, {"diffuse": DEFAULT_DIFFUSE})
            why = "faces before any usemtl" if name == NO_MATERIAL else "not in any MTL file"
            description = f"{why}: grey diffuse Kd {DEFAULT_DIFFUSE}"
        materials.append(material)
        descriptions.append(description)
    return materials, descriptions, notes
