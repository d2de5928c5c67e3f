"""Draft the asset manifest from the package (a maintainer's tool, run once per package
version; the result is committed as ``scenes/assets/sweethome3d.yaml`` and reviewed by hand).

``python -m synth.library.draft --deb sweethome3d-furniture_1.8-1_all.deb --out FILE``

It reads the catalogs and the chosen models (:data:`CHOSEN`: catalog id -> class and kind),
guesses each material's role and BSDF family from its name and MTL values (:func:`guess_part`),
and takes sizes, creators and licences from the package's catalogs and copyright file.
"""

from __future__ import annotations

import argparse
import hashlib
import re
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import yaml

from .catalog import CATALOG_NAME, catalog_items, parse_mtl, parse_properties
from .install import deb_members, model_files
from .meshes import model_extent, read_obj

PACKAGE = {"name": "sweethome3d-furniture", "version": "1.8-1",
           "deb": "sweethome3d-furniture_1.8-1_all.deb"}
#: archive -> (licence key, copyright holder as the package's copyright file names it)
ARCHIVES = {
    "KatorLegaz.sh3f": ("CC-BY-3.0-US", "2003-2008, Andrew Kator & Jennifer Legaz"),
    "Reallusion.sh3f": ("CC-BY-3.0-US", "2008-2011, Reallusion <http://www.reallusion.com>"),
    "Scopia.sh3f": ("CC-BY-3.0", ("2010-2012, Scopia Visual Interfaces Systems, s.l. "
                                  "<http://www.scopia.es>")),
    "BlendSwap-CC-BY.sh3f": ("CC-BY-3.0", "The BlendSwap contributors"),
    "BlendSwap-CC-0.sh3f": ("CC0-1.0", ("2014, Emmanuel PUYBARET eTeks <info@eteks.com> and "
                                        "other contributors")),
}
LICENCES = {
    "CC-BY-3.0": {"name": "Creative Commons Attribution 3.0 Unported",
                  "url": "https://creativecommons.org/licenses/by/3.0/", "attribution": True},
    "CC-BY-3.0-US": {"name": "Creative Commons Attribution 3.0 United States",
                     "url": "https://creativecommons.org/licenses/by/3.0/us/",
                     "attribution": True},
    "CC0-1.0": {"name": "Creative Commons Zero 1.0 (public domain dedication)",
                "url": "https://creativecommons.org/publicdomain/zero/1.0/",
                "attribution": False},
}
_CARS = ("Blend Swap CC-BY#fordFocus", "Kator Legaz#concept-sedan-01v1",
         "Kator Legaz#concept-sedan-01v2", "Kator Legaz#VW-new-beetle", "Scopia#seat_leon",
         "Scopia#peugeot-308", "Scopia#renault-scenic", "Scopia#suv", "Scopia#chevrolet",
         "Scopia#van", "Scopia#smart-car")
_CAR_KINDS = {"Scopia#suv": "suv", "Scopia#renault-scenic": "van", "Scopia#van": "van",
              "Scopia#smart-car": "small", "Kator Legaz#VW-new-beetle": "small"}
_PERSONS = tuple(f"Reallusion#{n}" for n in (
    "female01", "female02", "female03", "male01", "male02", "male03", "boyStanding",
    "girlStanding", "holdingMale01", "holdingFemale01", "holdingFemale02", "holdingFemale03"
)) + ("Kator Legaz#female-01-casual-clothing", "Kator Legaz#male-01-suit",
      "Scopia#mannequinMale", "Scopia#mannequinBrunette")
CHOSEN: dict[str, tuple[str, str]] = {
    **{c: ("car", _CAR_KINDS.get(c, "sedan")) for c in _CARS},
    **{c: ("person", "standing") for c in _PERSONS},
    "Blend Swap CC-BY#bike": ("bicycle", "city"), "Scopia#bicycle": ("bicycle", "city"),
    "Scopia#truck": ("truck", "box_truck"), "Blend Swap CC-BY#dafTruck": ("truck", "semi"),
    "Scopia#bus": ("bus", "coach"), "Scopia#cityBus": ("bus", "city"),
    "Scopia#yamaha-yzr-r6": ("motorbike", "sport"), "Scopia#scooter2": ("motorbike", "scooter"),
    "Scopia#cypress": ("tree", "cypress"), "Scopia#bamboo": ("tree", "bamboo"),
    "Scopia#pine": ("tree", "pine"), "Scopia#poplar": ("tree", "poplar"),
    "Scopia#bush": ("hedge", "bush"), "Scopia#hedge": ("hedge", "hedge"),
    "Scopia#high-hedge": ("hedge", "high_hedge"),
    "Kator Legaz#concrete-bench": ("bench", "concrete"),
    "Kator Legaz#painted-bench": ("bench", "painted"), "Blend Swap CC-0#bench": ("bench", "park"),
    "Scopia#wood_bank": ("bench", "wood"), "Kator Legaz#park-trashcan": ("bin", "park"),
    "Kator Legaz#residential-trashcan": ("bin", "wheelie"),
    "Kator Legaz#fire-hydrant": ("hydrant", "hydrant"),
    "Kator Legaz#classic-lamppost": ("street_lamp", "classic"),
    "Scopia#farola1": ("street_lamp", "lantern"), "Scopia#candelabre": ("street_lamp", "arm"),
    "Blend Swap CC-0#mofx_mailbox": ("mailbox", "post"),
    "Scopia#letters_box": ("mailbox", "wall"),
    "Blend Swap CC-0#pedestrianRailing1": ("railing", "railing"),
    "Blend Swap CC-0#pedestrianRailing2": ("railing", "railing"),
    "Blend Swap CC-0#fence": ("fence", "victorian"), "Blend Swap CC-0#plantie": ("planter", "box"),
    "Blend Swap CC-0#rock1": ("rock", "rock"), "Scopia#cone": ("cone", "traffic_cone"),
}

#: Hand review of the guesses: catalog id -> {material: (role, kind)}.
OVERRIDES = {
    "Scopia#renault-scenic": {"color-beige-green": ("body", "paint")},  # textured paint
}

_WORDS = {  # (class or "*", role, kind): name fragments, checked in this order
    "glass": ("glass", "cristal", "window", "whiteglass"),
    "chrome": ("chrome", "mirror", "aluminum", "stainless", "steel", "metal", "iron", "hierro"),
    "rubber": ("tire", "tyre", "rubber", "neumatic", "tread"),
    "head": ("headlight", "front-light", "front_light", "faros_blan", "luz", "lamp"),
    "tail": ("taillight", "tail", "back-light", "rear-light", "brake", "faros_rojos", "redlight",
             "red-light", "glass_red"),
    "plate": ("plate", "license", "car-number"),
    "interior": ("interior", "asiento", "seat", "color_inside", "steering", "floor", "column"),
    "rim": ("wheel", "llanta", "rim", "radius"),
    "paint": ("firstcolor", "first-color", "carpaint", "car", "paint", "chapa", "color-exterior",
              "color-beige", "body", "cabin", "accent", "secondcolor", "second-color"),
    "skin": ("skin", "lips", "face", "hand", "leg", "neck", "foot", "nail"),
    "hair": ("hair",),
    "top": ("shirt", "suit", "upper", "tie", "dress", "top"),
    "bottom": ("skirt", "pant", "lower", "trouser", "jean"),
    "shoes": ("shoe", "sole", "insole", "lace", "sock", "strap"),
}


def _has(name: str, group: str) -> bool:
    return any(w in name for w in _WORDS[group])


def guess_part(cls: str, name: str, mtl: dict) -> dict:
    """Role and BSDF family of one material (a draft: reviewed by hand)."""
    n = name.lower()
    color = [round(min(max(float(c), 0.0), 1.0), 4) for c in mtl.get("Kd", [0.8] * 3)]
    textured = mtl.get("map_Kd") is not None
    glossy = float(mtl.get("Ns", 0.0)) > 60.0
    role, kind = "fixed", "plastic" if glossy else "matte"
    if cls == "car":
        if "mirror" in n:
            role, kind = "fixed", "chrome"
        elif _has(n, "tail"):
            role, kind = "taillight", "plastic"
        elif _has(n, "head"):
            role, kind = "headlight", "plastic"
        elif "line" in n:
            role, kind = "trim", "plastic"
        elif _has(n, "glass") or float(mtl.get("d", 1.0)) < 0.9:
            role, kind = "glass", "glass"
        elif _has(n, "rubber"):
            role, kind = "tyre", "rubber"
        elif _has(n, "interior"):
            role, kind = "interior", "matte"
        elif _has(n, "rim"):
            role, kind = "rim", "metal"
        elif _has(n, "chrome"):
            role, kind = "fixed", "chrome"
        elif _has(n, "plate"):
            role, kind = "plate", "matte"
        elif _has(n, "paint") and not textured and "black" not in n and "shadeless" not in n:
            role, kind = "body", "paint"
        elif not textured:
            role, kind = "trim", "plastic"
    elif cls == "person":
        for group, k in (("hair", "cloth"), ("shoes", "rubber"), ("bottom", "cloth"),
                         ("top", "cloth"), ("skin", "skin")):
            if _has(n, group) and not textured:
                role, kind = group, k
                break
        else:
            kind = "cloth" if textured else "matte"
    elif cls == "bicycle":
        if _has(n, "rubber"):
            role, kind = "tyre", "rubber"
        elif "seat" in n or "saddle" in n:
            role, kind = "saddle", "plastic"
        elif _has(n, "chrome"):
            role, kind = "metal", "metal"
        elif "firstcolor" in n or (not textured and n.startswith("material") and n == "material"):
            role, kind = "frame", "paint"
    elif cls in ("tree", "hedge", "planter"):
        kind = "matte"
    if role == "fixed" and kind in ("plastic", "matte") and cls != "person":
        if "mirror" in n:
            kind = "chrome"
        elif _has(n, "glass"):
            kind = "glass"
        elif _has(n, "chrome"):
            kind = "metal"
    return {"role": role, "kind": kind, "color": color, "texture": textured}


def _attribution(spec: dict, archive: str, item: dict, licence: str) -> str:
    name, creator = item["name"], item.get("creator", "")
    source = {
        "KatorLegaz.sh3f": "Andrew Kator & Jennifer Legaz",
        "Reallusion.sh3f": "Reallusion (www.reallusion.com)",
        "Scopia.sh3f": "Scopia Visual Interfaces Systems (www.scopia.es)",
    }.get(archive, f"{creator} (Blend Swap; converted by Emmanuel Puybaret / eTeks)")
    lic = LICENCES[licence]["name"]
    return (f"\"{name}\" by {source}, {lic} ({LICENCES[licence]['url']}), from Sweet Home 3D's "
            f"furniture library (Debian package {PACKAGE['name']} {PACKAGE['version']}); "
            "rescaled and recoloured by rawsight")


def draft(deb: Path) -> dict:
    """The manifest as a plain dict (see the module docstring)."""
    sha = hashlib.sha256(deb.read_bytes()).hexdigest()
    assets = []
    with tempfile.TemporaryDirectory() as tmp:
        paths = deb_members(deb, ARCHIVES, Path(tmp))
        for archive, path in paths.items():
            with zipfile.ZipFile(path) as z:
                items = catalog_items(parse_properties(z.read(CATALOG_NAME).decode("latin-1")))
                for cid, (cls, kind) in CHOSEN.items():
                    if cid in items:
                        assets.append(_draft_asset(z, archive, items[cid], cls, kind))
    missing = set(CHOSEN) - {a["catalog_id"] for a in assets}
    if missing:
        raise SystemExit(f"not in the package: {sorted(missing)}")
    order = {c: i for i, c in enumerate(CHOSEN)}
    assets.sort(key=lambda a: order[a["catalog_id"]])
    return {
        "format": 1,
        "package": {**PACKAGE, "sha256": sha},
        "licences": LICENCES,
        "debian_copyright": [
            {"files": f"{a.removesuffix('.sh3f')}/*", "copyright": c, "license": lic}
            for a, (lic, c) in ARCHIVES.items()],
        "assets": assets,
    }


def _draft_asset(z: zipfile.ZipFile, archive: str, item: dict, cls: str, kind: str) -> dict:
    model = item["model"].lstrip("/")
    files = model_files(z, model, model)
    parts, images = read_obj(files, model.rsplit("/", 1)[1], model)
    mtl_name = next(n for n in files if n.endswith(".mtl"))
    mtls = parse_mtl(files[mtl_name].decode("latin-1"), mtl_name)
    rotation = [float(x) for x in item["modelRotation"].split()] if item.get("modelRotation") \
        else None
    extent = model_extent(parts, rotation)
    licence = ARCHIVES[archive][0]
    folder = model.split("/")[0]
    return {
        "id": f"sh3d/{folder}/{model.split('/')[1]}",
        "name": item["name"], "class": cls, "kind": kind, "archive": archive, "model": model,
        "catalog_id": item["id"], "creator": item.get("creator", ""), "licence": licence,
        "attribution": _attribution(item, archive, item, licence),
        "size_m": [round(float(item[k]) / 100.0, 5) for k in ("width", "height", "depth")],
        "rotation": rotation,
        "mesh_extent": [round(float(e), 5) for e in extent],
        "up_axis": "+y", "front_axis": "+z", "ground": "lowest_vertex",
        "faces": int(sum(len(p.faces) for p in parts.values())),
        "parts": _parts(cls, parts, _with_texture_colours(parts, images, mtls),
                        OVERRIDES.get(item["id"], {})),
    }


def _with_texture_colours(parts: dict, images: dict, mtls: dict) -> dict:
    """MTL values by material, with a textured part's ``Kd`` times its texture's mean
    linear colour (what a one-colour rendering of that part should show)."""
    out = {name: dict(mtls.get(name, {})) for name in parts}
    for name, part in parts.items():
        image = images.get(part.texture) if part.texture else None
        if image is None:
            continue
        texels = np.asarray(image.convert("RGB"), np.float64).reshape(-1, 3) / 255.0
        linear = np.where(texels <= 0.04045, texels / 12.92, ((texels + 0.055) / 1.055) ** 2.4)
        kd = np.asarray(out[name].get("Kd", [1.0, 1.0, 1.0]), np.float64)
        out[name]["Kd"] = (kd * linear.mean(axis=0)).tolist()
        out[name]["map_Kd"] = part.texture
    return out


def _parts(cls: str, parts: dict, mtls: dict, overrides: dict) -> dict:
    """Every material's guessed role; a person with any textured part keeps all its parts
    fixed (a photo-textured face next to a randomised hand colour would not match)."""
    out = {name: guess_part(cls, name, mtls.get(name, {})) for name in sorted(parts)}
    if cls == "person" and any(p["texture"] for p in out.values()):
        for p in out.values():
            p["role"] = "fixed"
    for name, (role, kind) in overrides.items():
        out[name].update(role=role, kind=kind)
    return out


HEADER = """\
# rawsight's asset manifest: the Sweet Home 3D furniture models that `synth assets install`
# takes from Debian's sweethome3d-furniture package (pinned below, sha256-checked).
# Drafted by `python -m synth.library.draft`, then reviewed by hand (docs/assets.md).
# Licences: only CC-BY 3.0 and CC0 models (no GPL, no share-alike); the debian_copyright
# stanzas are the package's own copyright file, per archive.
"""


class _Dumper(yaml.SafeDumper):
    """Lists of numbers and part entries on one line each (a readable manifest)."""


def _flow_list(dumper, data):
    flow = all(isinstance(x, (int, float)) for x in data)
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


def _flow_dict(dumper, data):
    flow = "role" in data
    return dumper.represent_mapping("tag:yaml.org,2002:map", data.items(), flow_style=flow)


_Dumper.add_representer(list, _flow_list)
_Dumper.add_representer(dict, _flow_dict)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--deb", required=True, type=Path)
    ap.add_argument("--out", required=True, type=Path)
    args = ap.parse_args(argv)
    text = yaml.dump(draft(args.deb), Dumper=_Dumper, sort_keys=False, width=100,
                     allow_unicode=True)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(HEADER + re.sub(r"\n(  - id:)", r"\n\n\1", text))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
