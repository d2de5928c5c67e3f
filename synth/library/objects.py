"""Library assets as scene objects: a mesh-asset reference in a :class:`synth.scene.SceneObject`.

A library object has ``asset = "library"`` and ``params = {"asset_id": ID}``; its
``materials`` map every part (MTL material name) to a :class:`synth.scene.Material`:
parts whose manifest ``role`` is a procedural part name get the material the procedural
asset's sampler draws for that name (:func:`library_materials`: a car's ``body`` gets a
random paint, like a procedural car's), ``fixed`` parts their manifest colour and BSDF
family. :func:`library_mesh` is the mesh builder ``synth.render.assets`` calls for it: the cached
arrays (:mod:`synth.library.cache`) in the object frame, which is the asset frame.

>>> import numpy as np
>>> from synth.library.manifest import load_manifest
>>> spec = load_manifest().asset("sh3d/scopia/suv")
>>> mats = library_materials(spec, np.random.default_rng(0))
>>> sorted(mats) == sorted(spec.parts), mats["firstcolor"].kind.startswith("paint")
(True, True)
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from ..errors import InputError
from ..scene.data import Material
from ..scene.objects import ALBEDO_RANGE, bicycle_materials, car_materials, person_materials
from .cache import asset_folder, library_dir, load_asset
from .manifest import AssetSpec
from .meshes import AssetPart

_DRAWS = {"car": lambda rng, lights: car_materials(rng, lights),
          "person": lambda rng, lights: person_materials(rng),
          "bicycle": lambda rng, lights: bicycle_materials(rng)}


def library_materials(spec: AssetSpec, rng: np.random.Generator, lights: tuple | None = None
                      ) -> dict[str, Material]:
    """Materials of every part of ``spec``: drawn from ``rng`` for role parts (one draw of
    the class's procedural materials, in its fixed order, whatever the parts), the
    manifest's colour (clipped to :data:`ALBEDO_RANGE`) and kind for ``fixed`` ones.
    ``lights``: (headlight, taillight) emission of a car with its lights on."""
    drawn = _DRAWS[spec.cls](rng, lights) if spec.cls in _DRAWS else {}
    out = {}
    for name, part in spec.parts.items():
        if part.role != "fixed" and part.role in drawn:
            out[name] = drawn[part.role]
        else:
            color = tuple(float(c) for c in np.clip(part.color, *ALBEDO_RANGE))
            out[name] = Material(part.kind, color)  # type: ignore[arg-type]
    return out


def library_mesh(params: Mapping) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """``{part: (vertices float64 N x 3, faces int64 M x 3)}`` of the library asset
    ``params["asset_id"]``, from the library folder (``$RAWSIGHT_ASSETS_DIR`` or the
    default, :func:`synth.library.cache.library_dir`)."""
    parts = load_asset(library_dir(), str(params["asset_id"]))
    return {name: (p.vertices.astype(np.float64), p.faces.astype(np.int64))
            for name, p in parts.items()}


def library_parts(params: Mapping) -> dict[str, AssetPart]:
    """The cached parts (:class:`synth.library.meshes.AssetPart`: vertices, faces, normals,
    ``uv``, ``texture``) of the library asset ``params["asset_id"]``, in the object frame."""
    return load_asset(library_dir(), str(params["asset_id"]))


def texture_rgba(asset_id: str, texture: str) -> np.ndarray:
    """A library texture as an ``H x W x 4`` uint8 RGBA array (row 0 at the image's top).

    ``texture`` is a file name of the asset's folder (from its cached ``mesh.npz``); a name
    that would leave the folder, or an unreadable image, is refused in one sentence."""
    from PIL import Image

    folder = asset_folder(library_dir(), asset_id)
    path = folder / texture
    if "/" in texture or "\\" in texture or texture in ("", ".", "..") \
            or path.resolve().parent != folder.resolve():
        raise InputError(f"{folder / 'mesh.npz'}: texture name {texture!r} leaves the asset's "
                         "folder; run 'synth assets install' again")
    try:
        with Image.open(path) as img:
            return np.asarray(img.convert("RGBA"))
    except OSError as exc:
        raise InputError(f"{path}: not a readable texture ({exc}); run 'synth assets install' "
                         "again")
