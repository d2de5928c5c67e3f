"""The committed asset manifest (``scenes/assets/sweethome3d.yaml``): which library models
rawsight uses, and everything needed to use them honestly.

Per asset: ``id`` (``sh3d/<archive>/<model>``), ``class`` (a target class of
:data:`synth.scene.data.CLASSES` or a prop kind of :data:`PROP_CLASSES`), ``kind`` (style,
e.g. ``suv``), where it is in the package (``archive``, ``model``, ``catalog_id``), its
``creator``, ``licence`` (a key of the manifest's ``licences``) and ``attribution`` (the
CC-BY credit line), ``size_m`` (x, y, z = the catalog's width, height, depth, in metres),
``rotation`` (the catalog's ``modelRotation``, 9 numbers row by row, or null),
``mesh_extent`` (x, y, z in the model's units after rotation: the install checks it),
``up_axis`` (``+y``), ``front_axis`` (``+z``), ``ground`` (``lowest_vertex``: the model stands
on its lowest point), ``faces`` and ``parts``: MTL material name -> ``{role, kind, color,
texture}``. ``role`` is a part name of the procedural asset of that class (its material is
drawn per scene like theirs, e.g. a car's ``body``: the paint stays randomisable) or
``fixed`` (the model's own colour or texture); ``kind`` is a BSDF family of
:data:`synth.scene.data.MATERIAL_KINDS`; ``color`` is the MTL's diffuse colour (as written; for a
textured part times the texture's mean linear colour); ``texture``: whether the part has an image texture and UVs.

>>> m = load_manifest()
>>> m.package.name, len(m.assets) > 0, all(a.licence in m.licences for a in m.assets)
('sweethome3d-furniture', True, True)
"""

from __future__ import annotations

import hashlib
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

from rawsight_format.yamlio import read_yaml

from ..errors import InputError
from ..scene.data import CLASSES, MATERIAL_KINDS

DEFAULT_MANIFEST_PATH = Path(__file__).resolve().parents[2] / "scenes" / "assets" / "sweethome3d.yaml"
#: Library classes that are not detection targets (they render as distractors).
PROP_CLASSES = ("truck", "bus", "motorbike", "tree", "hedge", "bench", "bin", "hydrant",
                "street_lamp", "mailbox", "railing", "fence", "planter", "rock", "cone")
#: Roles a part may take per class: the procedural asset's part names, plus ``fixed``.
ROLES = {
    "car": ("body", "glass", "interior", "tyre", "rim", "trim", "headlight", "taillight",
            "plate"),
    "person": ("skin", "top", "bottom", "hair", "shoes", "bag"),
    "bicycle": ("frame", "tyre", "metal", "saddle"),
}
_ID = re.compile(r"^[a-z0-9][a-z0-9_.-]*(/[A-Za-z0-9][A-Za-z0-9_.-]*)+$")


@dataclass(frozen=True)
class PartSpec:
    role: str
    kind: str
    color: tuple[float, float, float]
    texture: bool = False


@dataclass(frozen=True)
class AssetSpec:
    id: str
    name: str
    cls: str
    kind: str
    archive: str
    model: str
    catalog_id: str
    creator: str
    licence: str
    attribution: str
    size_m: tuple[float, float, float]
    rotation: tuple[float, ...] | None
    mesh_extent: tuple[float, float, float]
    faces: int
    parts: dict

    @property
    def target(self) -> bool:
        """Whether the asset is of a detection target class (else a distractor)."""
        return self.cls in CLASSES


@dataclass(frozen=True)
class PackageSpec:
    name: str
    version: str
    deb: str
    sha256: str


@dataclass(frozen=True)
class Manifest:
    package: PackageSpec
    licences: dict
    assets: tuple[AssetSpec, ...]
    digest: str  # sha256 of the manifest file's bytes
    path: str

    def asset(self, asset_id: str) -> AssetSpec:
        for a in self.assets:
            if a.id == asset_id:
                return a
        raise InputError(f"{self.path}: no asset {asset_id!r}")

    def by_class(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for a in self.assets:
            counts[a.cls] = counts.get(a.cls, 0) + 1
        return counts


def load_manifest(path: str | Path | None = None) -> Manifest:
    """Read and check a manifest (default: :data:`DEFAULT_MANIFEST_PATH`).

    Raises :class:`InputError` naming the file and the problem.
    """
    path = Path(path) if path is not None else DEFAULT_MANIFEST_PATH
    doc = read_yaml(path, "asset manifest")   # the project's guarded YAML reader
    data = path.read_bytes()
    if not isinstance(doc, Mapping):
        raise InputError(f"{path}: expected a mapping with package, licences and assets")
    try:
        return _manifest_from(doc, str(path), hashlib.sha256(data).hexdigest())
    except (KeyError, TypeError, ValueError) as exc:
        raise InputError(f"{path}: not a valid asset manifest ({type(exc).__name__}: {exc})")


def _manifest_from(doc: Mapping, where: str, digest: str) -> Manifest:
    p = doc["package"]
    sha = str(p["sha256"]).lower()
    if not re.fullmatch(r"[0-9a-f]{64}", sha):
        raise InputError(f"{where}: package.sha256 must be 64 hex digits")
    package = PackageSpec(str(p["name"]), str(p["version"]), _plain_name(p["deb"], where), sha)
    licences = {str(k): dict(v) for k, v in doc["licences"].items()}
    assets, seen = [], set()
    for a in doc["assets"]:
        spec = _asset_from(a, where, licences)
        if spec.id in seen:
            raise InputError(f"{where}: asset id {spec.id!r} appears twice")
        seen.add(spec.id)
        assets.append(spec)
    return Manifest(package, licences, tuple(assets), digest, where)


def _plain_name(name, where: str) -> str:
    name = str(name)
    if not name or "/" in name or "\\" in name or name in (".", "..") or name.startswith("."):
        raise InputError(f"{where}: {name!r} must be a plain file name")
    return name


def _relative_path(path, where: str) -> str:
    path = str(path)
    parts = path.split("/")
    if path.startswith("/") or "\\" in path or any(s in ("", ".", "..") for s in parts):
        raise InputError(f"{where}: model path {path!r} must be relative, without '..'")
    return path


def _triple(x, what: str, where: str) -> tuple[float, float, float]:
    v = tuple(float(a) for a in x)
    if len(v) != 3 or not all(0 < a < 1e6 for a in v):
        raise InputError(f"{where}: {what} must be 3 positive numbers, got {x!r}")
    return v  # type: ignore[return-value]


def _asset_from(a: Mapping, where: str, licences: Mapping) -> AssetSpec:
    asset_id = str(a["id"])
    at = f"{where}: asset {asset_id}"
    if not _ID.match(asset_id):
        raise InputError(f"{at}: the id must look like sh3d/<archive>/<model>")
    cls = str(a["class"])
    if cls not in CLASSES and cls not in PROP_CLASSES:
        raise InputError(f"{at}: class {cls!r} is not one of {CLASSES + PROP_CLASSES}")
    if str(a["licence"]) not in licences:
        raise InputError(f"{at}: licence {a['licence']!r} is not in the manifest's licences")
    for key, value in (("up_axis", "+y"), ("front_axis", "+z"), ("ground", "lowest_vertex")):
        if a.get(key, value) != value:
            raise InputError(f"{at}: {key} must be {value!r} (the loader's only convention)")
    rotation = a.get("rotation")
    if rotation is not None:
        rotation = tuple(float(r) for r in rotation)
        if len(rotation) != 9:
            raise InputError(f"{at}: rotation must be 9 numbers (3 x 3, row by row)")
    parts = {str(name): _part_from(p, cls, f"{at}: part {name!r}") for name, p in a["parts"].items()}
    if not parts:
        raise InputError(f"{at}: no parts")
    return AssetSpec(
        id=asset_id, name=str(a["name"]), cls=cls, kind=str(a.get("kind", cls)),
        archive=_plain_name(a["archive"], at), model=_relative_path(a["model"], at),
        catalog_id=str(a["catalog_id"]), creator=str(a["creator"]), licence=str(a["licence"]),
        attribution=str(a["attribution"]), size_m=_triple(a["size_m"], "size_m", at),
        rotation=rotation, mesh_extent=_triple(a["mesh_extent"], "mesh_extent", at),
        faces=int(a["faces"]), parts=parts)


def _part_from(p: Mapping, cls: str, at: str) -> PartSpec:
    role, kind = str(p["role"]), str(p["kind"])
    allowed = ROLES.get(cls, ()) + ("fixed",)
    if role not in allowed:
        raise InputError(f"{at}: role {role!r} is not one of {allowed}")
    if kind not in MATERIAL_KINDS:
        raise InputError(f"{at}: kind {kind!r} is not one of {MATERIAL_KINDS}")
    color = tuple(float(c) for c in p["color"])
    if len(color) != 3 or not all(0.0 <= c <= 1.0 for c in color):
        raise InputError(f"{at}: color must be 3 numbers in [0, 1]")
    return PartSpec(role, kind, color, bool(p.get("texture", False)))  # type: ignore[arg-type]
