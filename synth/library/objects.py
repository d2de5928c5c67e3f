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

from ..scene.data import Material
from ..scene.objects import bicycle_materials, car_materials, person_materials
from .cache import library_dir, load_asset
from .manifest import AssetSpec

#: Albedo bounds of the renderer's reflectances (as :func:`synth.scene.objects.jitter_color`).
ALBEDO_RANGE = (0.002, 0.92)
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
