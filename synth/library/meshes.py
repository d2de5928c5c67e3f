"""One model's OBJ + MTL + textures to plain arrays in the asset frame.

:func:`read_obj` loads a model from its files (the model's folder of a ``.sh3f`` zip, as a
``{file name: bytes}`` mapping) with trimesh, one part per material; :func:`to_asset_frame`
rotates (the catalog's ``modelRotation``), scales (catalog size over mesh extent, per axis,
as Sweet Home 3D does), centres it in ``x`` / ``z`` and stands it on ``y = 0``.

An :class:`AssetPart` holds ``vertices`` (N x 3 float32, metres), ``faces`` (M x 3 int32,
counter-clockwise seen from outside), ``normals`` (N x 3 float32, unit), ``uv`` (N x 2
float32 in OBJ convention: ``v = 0`` is the image's bottom row; None when the part has no
texture coordinates), ``material`` (the MTL material name, also the part name) and
``texture`` (an image file name, or None).

>>> import numpy as np
>>> part = AssetPart(np.array([[0, 0, 0], [2, 0, 0], [0, 4, 2]], np.float32),
...                  np.array([[0, 1, 2]], np.int32), np.zeros((3, 3), np.float32), None, "m")
>>> moved, extent = to_asset_frame({"m": part}, size_m=(1.0, 2.0, 1.0))
>>> extent.tolist(), moved["m"].vertices.min(axis=0).tolist(), moved["m"].vertices.max(axis=0).tolist()
([2.0, 4.0, 2.0], [-0.5, 0.0, -0.5], [0.5, 2.0, 0.5])
"""

from __future__ import annotations

import io
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..errors import InputError


@dataclass(frozen=True)
class AssetPart:
    """One material's triangles of an asset (see the module docstring for shapes)."""

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    uv: np.ndarray | None
    material: str
    texture: str | None = None

    def __post_init__(self):
        v, f = self.vertices, self.faces
        if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3:
            raise InputError(f"part {self.material!r}: vertices must be N x 3 and faces M x 3")
        if len(f) and (f.min() < 0 or f.max() >= len(v)):
            raise InputError(f"part {self.material!r}: a face indexes a missing vertex")
        if self.normals.shape != v.shape:
            raise InputError(f"part {self.material!r}: normals must be N x 3 like the vertices")
        if self.uv is not None and self.uv.shape != (len(v), 2):
            raise InputError(f"part {self.material!r}: uv must be N x 2")
        if not (np.isfinite(v).all() and np.isfinite(self.normals).all()):
            raise InputError(f"part {self.material!r}: vertices or normals are not finite")


def read_obj(files: Mapping[str, bytes], obj_name: str, where: str = "model"
             ) -> tuple[dict[str, AssetPart], dict[str, object]]:
    """Parts of the OBJ ``obj_name`` among ``files`` (its MTL and textures looked up there),
    in the model's own units and axes, and the textures as PIL images by file name.

    Raises :class:`InputError` naming ``where`` when the OBJ is missing or unreadable.
    """
    import trimesh

    if obj_name not in files:
        raise InputError(f"{where}: no file {obj_name!r} in the model's folder")
    resolver = trimesh.resolvers.ZipResolver({k: io.BytesIO(v) for k, v in files.items()})
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # trimesh warns on parts without texture coords
            scene = trimesh.load(io.BytesIO(files[obj_name]), file_type="obj", force="scene",
                                 resolver=resolver, process=False)
    except Exception as exc:  # noqa: BLE001 (trimesh raises many types on bad files; say which)
        raise InputError(f"{where}: cannot read {obj_name} ({type(exc).__name__}: {exc})")
    parts: dict[str, AssetPart] = {}
    images: dict[str, object] = {}
    for name in sorted(scene.geometry):
        part, image = _part_of(scene.geometry[name], where)
        if part is None:
            continue
        if part.material in parts:  # one part per material
            part = _concat(parts[part.material], part)
        parts[part.material] = part
        if image is not None and part.texture is not None:
            images[part.texture] = image
    if not parts:
        raise InputError(f"{where}: {obj_name} holds no triangles")
    return parts, images


def _part_of(geom, where: str) -> tuple[AssetPart | None, object]:
    """A trimesh geometry as an :class:`AssetPart` (unreferenced vertices dropped)."""
    faces = np.asarray(geom.faces, np.int64).reshape(-1, 3)
    if not len(faces):
        return None, None
    material = getattr(geom.visual, "material", None)
    mat_name = str(getattr(material, "name", None) or "default")
    uv = getattr(geom.visual, "uv", None)
    used, inverse = np.unique(faces, return_inverse=True)
    vertices = np.asarray(geom.vertices, np.float64)[used]
    normals = np.asarray(geom.vertex_normals, np.float64)[used]
    uv_used = None if uv is None or len(uv) != len(geom.vertices) else np.asarray(uv)[used]
    image = getattr(material, "image", None)
    texture = f"{_safe(mat_name)}.png" if image is not None and uv_used is not None else None
    part = AssetPart(vertices.astype(np.float32), inverse.reshape(-1, 3).astype(np.int32),
                     normals.astype(np.float32),
                     None if uv_used is None else uv_used.astype(np.float32), mat_name, texture)
    return part, image


def _safe(name: str) -> str:
    """A file-name-safe version of a material name."""
    return "".join(c if c.isalnum() or c in "-_." else "_" for c in name).strip(".") or "m"


def _concat(a: AssetPart, b: AssetPart) -> AssetPart:
    uv = None if a.uv is None or b.uv is None else np.concatenate([a.uv, b.uv])
    return AssetPart(np.concatenate([a.vertices, b.vertices]),
                     np.concatenate([a.faces, b.faces + len(a.vertices)]),
                     np.concatenate([a.normals, b.normals]), uv, a.material,
                     a.texture if uv is not None else None)


def model_extent(parts: Mapping[str, AssetPart], rotation: Sequence[float] | None = None
                 ) -> np.ndarray:
    """Bounding-box size (x, y, z) of all parts after ``rotation`` (9 numbers, row by
    row), in the model's units."""
    v = _rotated(np.concatenate([p.vertices for p in parts.values()]), rotation)
    return v.max(axis=0) - v.min(axis=0)


def _rotated(v: np.ndarray, rotation: Sequence[float] | None) -> np.ndarray:
    v = np.asarray(v, np.float64)
    if rotation is None:
        return v
    r = np.asarray(rotation, np.float64).reshape(3, 3)
    return v @ r.T


def to_asset_frame(parts: Mapping[str, AssetPart], size_m: Sequence[float],
                   rotation: Sequence[float] | None = None
                   ) -> tuple[dict[str, AssetPart], np.ndarray]:
    """Parts moved into the asset frame (module docstring of :mod:`synth.library`):
    rotated by ``rotation``, scaled per axis to ``size_m`` (x, y, z: width, height,
    depth in metres), centred in x / z, lowest point on y = 0. Returns the parts and the
    model's extent (x, y, z, model units, after rotation)."""
    allv = _rotated(np.concatenate([p.vertices for p in parts.values()]), rotation)
    lo, hi = allv.min(axis=0), allv.max(axis=0)
    extent = hi - lo
    if np.any(extent <= 0):
        raise InputError(f"model is flat (extent {extent.tolist()}): cannot scale it")
    scale = np.asarray(size_m, np.float64) / extent
    offset = -np.array([(lo[0] + hi[0]) / 2, lo[1], (lo[2] + hi[2]) / 2]) * scale
    mirror = 1.0 if rotation is None else np.linalg.det(np.reshape(rotation, (3, 3)))
    out = {}
    for name, p in parts.items():
        v = _rotated(p.vertices, rotation) * scale + offset
        n = _rotated(p.normals, rotation) / scale  # normals: inverse transpose of the scale
        length = np.linalg.norm(n, axis=1, keepdims=True)
        n = np.where(length > 1e-12, n / np.maximum(length, 1e-12), np.array([0.0, 1.0, 0.0]))
        faces = p.faces if mirror >= 0 else p.faces[:, ::-1]  # a reflection flips winding
        out[name] = AssetPart(v.astype(np.float32), faces, n.astype(np.float32), p.uv,
                              p.material, p.texture)
    return out, extent
