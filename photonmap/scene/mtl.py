"""Wavefront MTL materials: what each material of an OBJ file is, in photonmap's terms.

``newmtl name`` starts a material; of its keys, ``Kd``, ``Ks``, ``Ke``, ``Ni``, ``d``,
``Tr``, ``Tf`` and ``illum`` are read, and ``Ns`` where ``Ks`` is a glossy highlight
(:func:`mtl_material` says how), and the texture maps ``map_Kd`` and, on a glossy lobe,
``map_Ks`` and ``map_Ns`` (:func:`material_maps`, :func:`textured_material`). Every other
key (``Ka``, the other maps ``map_Ka``, ``map_d``, ``bump``, ...) is left out, and the
note on each material says which.
"""

from dataclasses import replace
from pathlib import Path

import numpy as np

from .checks import MIN_ROUGHNESS, read_material
from .model import SceneError
from .obj import NO_MATERIAL, is_number, read_statements
from .texture import TextureError, read_texture, roughness_range

MTL_KEYS = ("kd", "ks", "ke", "ni", "d", "tr", "tf", "illum")       # what is read (and Ns
                                                                    # with a glossy Ks)
DEFAULT_DIFFUSE = 0.8          # Kd of a material the files do not define
# The texture maps read: each multiplies its key ("the map_Kd value is multiplied by the
# Kd value"), and is decoded from sRGB if it is a colour
MAP_KEYS = {"map_kd": ("Kd", True), "map_ks": ("Ks", True), "map_ns": ("Ns", False)}
# A map statement's options (MTL specification), each with how many words it takes
# (-o, -s and -t take 1 to 3 numbers); they are read over and left out
MAP_OPTIONS = {"-blendu": 1, "-blendv": 1, "-bm": 1, "-boost": 1, "-cc": 1, "-clamp": 1,
               "-imfchan": 1, "-mm": 2, "-o": 3, "-s": 3, "-t": 3, "-texres": 1}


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


def roughness_from_shininess(shininess):
    """GGX's alpha from an MTL Phong exponent Ns: ``alpha = sqrt(2 / (Ns + 2))``."""
    return np.sqrt(2.0 / (np.asarray(shininess, dtype=np.float64) + 2.0))


def mtl_material(path, entry, name, keys, source=None):
    """A :class:`Material` from one MTL material's keys, and the words saying how.

    - ``Kd`` diffuse reflectance (0.8 if not given); ``Ke`` emitted radiance;
    - ``Ks`` with ``illum`` 3 or 5: a mirror of reflectance Ks;
    - ``Ks`` with ``illum`` 2 (or no illum) and ``Ns``: a glossy lobe of reflectance Ks,
      GGX of alpha = sqrt(2 / (Ns + 2)) (:mod:`photonmap.glossy`); where Kd + Ks exceeds
      1 in a channel, both are scaled down to sum to 1 there, and the kind says so (with
      any other illum, or without Ns, Ks is left out);
    - glass where ``illum`` is 4, 6 or 7, or ``d`` < 1, or ``Tr`` > 0: a dielectric of
      index ``Ni`` (1.5 if not given) whose transmission is ``Tf`` (1 if not given)
      times the transparency (``1 - d``, else ``Tr``, else 1), the diffuse part Kd times
      what is left.

    ``source`` is the MTL file's name, for the words on a glossy lobe.

    Returns
    -------
    (Material, kind, left_out): kind is "diffuse", "mirror", "glass" (with its index and
    transmission: :func:`glass_reading`), "glossy" or a mixture joined by " + ", with
    "emitter" where Ke > 0, and a glossy lobe's alpha and Ns (and any scaling) after it;
    left_out lists the keys not read.
    """
    written = keys
    keys = {key.lower(): value for key, value in keys.items()}
    try:
        # Kd multiplies map_Kd: where a map is given without Kd, the map is rho_d
        kd = mtl_numbers(keys, "kd", [1.0 if "map_kd" in keys else DEFAULT_DIFFUSE] * 3)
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
    glossy_note = ""
    left_out = [key for key in written if key.lower() not in MTL_KEYS + tuple(MAP_KEYS)]
    glass = illum in (4, 6, 7) or d < 1.0 or tr > 0.0
    if glass:
        transparency = 1.0 - d if d < 1.0 else (tr if tr > 0.0 else 1.0)
        table["transmission"] = [transparency * t for t in tf]
        table["diffuse"] = [(1.0 - transparency) * k for k in kd]
        if any(k > 0 for k in ks):
            left_out.insert(0, "Ks (glass reflects as Fresnel says)")
    elif illum in (3, 5):
        table["specular"] = ks
    elif illum == 2 and any(k > 0 for k in ks) and "ns" in keys:
        glossy_note = mtl_glossy(path, entry, name, keys, table, ks, left_out, source)
    elif any(k > 0 for k in ks):
        without = " but no Ns" if illum == 2 else ""
        left_out.insert(0, f"Ks (a highlight with illum {illum}{without})")
    if not glass:
        # the index and the transmission filter act on glass alone
        left_out += [f"{key} (not glass)" for key in written if key.lower() in ("ni", "tf")]
    material = read_material(path, f"{entry} (MTL material {name})", name, table)
    parts = [kind for kind, colour in (("diffuse", material.diffuse),
                                       ("mirror", material.specular),
                                       (glass_reading(keys, material), material.transmission),
                                       ("glossy", material.glossy)) if np.any(colour > 0)]
    parts += ["emitter"] if material.is_emissive else []
    kind = " + ".join(parts) or "black"
    if np.any(material.glossy > 0):
        kind += f" ({glossy_note})"
    return material, kind, left_out


def mtl_glossy(path, entry, name, keys, table, ks, left_out, source):
    """Ks and Ns as a glossy lobe in ``table`` (Kd and Ks scaled to sum to at most 1 in
    each channel); Ns is taken off ``left_out``. Returns the words saying how."""
    try:
        shininess = mtl_numbers(keys, "ns", [0.0])[0]
    except ValueError as error:
        raise SceneError(path, entry, f"material {name}: Ns is not a number ({error})") from None
    alpha = float(roughness_from_shininess(max(shininess, 0.0)))
    if not shininess >= 0.0 or alpha < MIN_ROUGHNESS:
        raise SceneError(path, entry, f"material {name}: Ns must lie between 0 and "
                                      f"{2.0 / MIN_ROUGHNESS**2 - 2.0:.0f}, not {shininess}")
    left_out[:] = [key for key in left_out if key.lower() != "ns"]
    kd = np.array(table["diffuse"], dtype=np.float64)
    ks = np.array(ks, dtype=np.float64)
    total = kd + ks
    over = total > 1.0
    scale = np.where(over, 1.0 / np.where(over, total, 1.0), 1.0)
    table.update(diffuse=list(kd * scale), glossy=list(ks * scale), roughness=alpha)
    words = f"GGX alpha {alpha:.4g} from Ns {shininess:g}" + (f" in {source}" if source else "")
    if np.any(over):
        channels = ", ".join(c for c, o in zip(("red", "green", "blue"), over) if o)
        words += (f"; Kd + Ks = {' '.join(f'{t:g}' for t in total)} exceeds 1 in {channels}:"
                  " both scaled down to sum to 1 there")
    return words


def read_map(words):
    """A map statement's words as (the image file as written, [options left out]).

    ``map_Kd -s 2 2 1 -clamp on wood grain.png`` gives ``("wood grain.png", ["-s",
    "-clamp"])``: the options come first, the file name is the rest (it may hold spaces).
    """
    options = []
    rest = list(words)
    while rest and rest[0].lower() in MAP_OPTIONS:
        option = rest.pop(0).lower()
        options.append(option)
        taken = 0
        while rest and taken < MAP_OPTIONS[option] and (
                option not in ("-o", "-s", "-t") or is_number(rest[0])):
            rest.pop(0)
            taken += 1
    return " ".join(rest), options


def find_texture(mtl_file, written):
    """The image file a map names: beside the MTL file, as written (a Windows ``\\`` read
    as ``/``), else its bare file name beside the MTL file (archives often carry the path
    of the machine that wrote them). The first candidate if neither exists."""
    name = written.replace("\\", "/")
    candidates = [Path(mtl_file).parent / name, Path(mtl_file).parent / Path(name).name]
    return next((candidate for candidate in candidates if candidate.is_file()), candidates[0])


def material_maps(path, entry, mtl_file, name, keys):
    """The texture maps one MTL material names, read: {"Kd" | "Ks" | "Ns": (Texture,
    the file name as written, [options left out])}.

    Raises
    ------
    SceneError
        naming the scene file and entry, then the MTL file, the material and the map,
        and the reason, for a map without a file name and for an image file that is
        missing or cannot be read.
    """
    maps = {}
    for key, words in keys.items():
        if key.lower() not in MAP_KEYS:
            continue
        what, srgb = MAP_KEYS[key.lower()]
        written, options = read_map(words)
        where = f"{mtl_file}: material {name}: {key} {' '.join(words)}"
        if not written:
            raise SceneError(path, entry, f"{where}: names no image file")
        try:
            texture = read_texture(find_texture(mtl_file, written), srgb=srgb)
        except TextureError as error:
            raise SceneError(path, entry, f"{where}: {error}") from None
        maps[what] = (texture, written, options)
    return maps


def unplaced_maps(keys):
    """What is said of the maps of a material none of whose faces has texture coordinates
    (``vt``): nowhere to place them, so they are left out, each with its file."""
    return [f"{key} {read_map(words)[0]} (no face of it has texture coordinates, vt)"
            for key, words in keys.items() if key.lower() in MAP_KEYS]


def textured_material(path, entry, mtl_file, name, keys, material, placed):
    """The material with the maps its MTL entry names, and the words saying what was read.

    ``map_Kd`` multiplies Kd; ``map_Ks`` and ``map_Ns`` multiply Ks and Ns where they are
    a glossy lobe (:func:`scene.texture.glossy_lobe`), and are left out, and said, on a
    material that has none. ``placed`` (t,) bool: which of the material's triangles have
    texture coordinates; the others take Kd (and Ks and Ns) alone, and the words say how
    many.
    """
    maps = material_maps(path, entry, mtl_file, name, keys)
    glossy = bool(np.any(material.glossy > 0))
    if not glossy:
        maps = {what: read for what, read in maps.items() if what == "Kd"}
    material = replace(material, texture=maps.get("Kd", (None,))[0],
                       glossy_texture=maps.get("Ks", (None,))[0],
                       exponent_texture=maps.get("Ns", (None,))[0])
    said = [map_words(what, read, mtl_file, material) for what, read in maps.items()]
    said += [f"map_{key[4:]} {read_map(words)[0]} left out (no glossy lobe: Ks and Ns with "
             "illum 2)" for key, words in keys.items()
             if not glossy and key.lower() in ("map_ks", "map_ns")]
    if not said:
        return material, ""
    if maps and not np.all(placed):
        said.append(f"on {int(placed.sum()):,} of its {len(placed):,} triangles (the others "
                    f"have no vt and take {' and '.join(maps)} alone)")
    return material, ", textured: " + "; ".join(said)


def map_words(what, read, mtl_file, material):
    """What a map that is applied was read as: its file, its texels, what it multiplies
    (for map_Ns, the alphas it gives over its texels)."""
    texture, written, options = read
    found = "" if texture.file == mtl_file.parent / written else (
        f", found as {texture.file.name} beside {mtl_file.name}")
    text = f"map_{what} {written} ({texture.describe()}{found})"
    if what == "Ks":
        text += ": Ks times it"
    elif what == "Ns":
        least, largest = roughness_range(material)
        text += (f": Ns times its luminance, GGX alpha {least:.4g} to {largest:.4g} over "
                 "its texels")
    return text + (f" (options left out: {' '.join(options)})" if options else "")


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
    source = {}                       # material name: the MTL file that defines it
    for library in mesh.mtllibs:
        mtl_file = obj_file.parent / library
        if mtl_file.exists():
            read = read_mtl(mtl_file)
            defined.update(read)
            source.update(dict.fromkeys(read, mtl_file))
        else:
            notes.append(f"MTL file {library} not found beside {obj_file.name}")
    if not mesh.mtllibs:
        notes.append(f"{obj_file.name} names no MTL file (mtllib)")
    materials = []
    descriptions = []
    for number, name in enumerate(mesh.material_names):
        if name in defined:
            material, kind, left_out = mtl_material(path, entry, name, defined[name],
                                                    source[name].name)
            placed = mesh.has_uv[mesh.material == number]
            if np.any(placed):
                material, said = textured_material(path, entry, source[name], name,
                                                   defined[name], material, placed)
                kind += said
            else:
                left_out += unplaced_maps(defined[name])
            description = kind + (f" (left out: {', '.join(left_out)})" if left_out else "")
        else:
            material = read_material(path, entry, name, {"diffuse": DEFAULT_DIFFUSE})
            why = "faces before any usemtl" if name == NO_MATERIAL else "not in any MTL file"
            description = f"{why}: grey diffuse Kd {DEFAULT_DIFFUSE}"
        materials.append(material)
        descriptions.append(description)
    return materials, descriptions, notes
