"""Synthetic items into the canonical dataset format (``docs/dataset-format.md``).

The format itself (layout, commit order, VOC / COCO / manifest / splits files) is
:mod:`rawsight_format`; this module turns one simulated capture into an item of it: the
renderer's labels become VOC objects (boxes snapped outwards to whole pixels), the mosaic
becomes ``raw/ID.dng`` (:func:`synth.sensor.dng.write_dng`), the rendition ``rgb/ID.png``.

Renderer boxes are ``[x1, y1, x2, y2]`` in continuous pixel coordinates with exclusive
``x2, y2`` (torchvision's format).

>>> snap_box([0.2, 0, 9.5, 5])
(0, 0, 10, 5)
"""

from __future__ import annotations

import math
from typing import Any, Mapping, Sequence

import numpy as np

from rawsight_format.camera import CameraSettings
from rawsight_format.folder import DatasetFolder, png_bytes
from rawsight_format.masks import instance_mask, mask_png_bytes
from rawsight_format.schema import CATEGORY_IDS, check_id
from rawsight_format.voc import VocAnnotation, VocObject

from ..errors import InputError

#: A renderer's occlusion fraction above which VOC's ``occluded`` flag is set.
OCCLUDED_FRACTION = 0.25
#: ``<source>`` of every synthetic annotation.
VOC_SOURCE = {"database": "rawsight synthetic", "annotation": "rawsight synth",
              "image": "rawsight synth (Mitsuba 3 + sensor model)"}


def snap_box(box: Sequence[float]) -> tuple[int, int, int, int]:
    """Snap a renderer box to the pixel grid (outwards), x2/y2 exclusive."""
    x1, y1, x2, y2 = (float(v) for v in box)
    if not all(math.isfinite(v) for v in (x1, y1, x2, y2)):
        raise InputError(f"box {list(box)} holds NaN or infinite values")
    return int(math.floor(x1)), int(math.floor(y1)), int(math.ceil(x2)), int(math.ceil(y2))


def normalise_object(obj: Mapping[str, Any], width: int, height: int, where: str) -> dict[str, Any]:
    """One renderer label -> the object record stored in ``meta/ID.json``.

    Input keys (``synth.render`` contract): ``id``, ``class``, ``box`` ``[x1, y1, x2, y2]``
    (pixel edges, x2/y2 exclusive), ``visible_pixels``, ``truncated``, ``occlusion``,
    ``difficult``, and ``asset_id`` for a library model (kept). The box is snapped outwards to whole pixels and clipped to the image.
    """
    cls = obj.get("class")
    if cls not in CATEGORY_IDS:
        raise InputError(f"{where}: unknown object class {cls!r}; known: {', '.join(CATEGORY_IDS)}")
    box = obj.get("box")
    if not isinstance(box, (list, tuple)) or len(box) != 4:
        raise InputError(f"{where}: object box must be [x1, y1, x2, y2], got {box!r}")
    x1, y1, x2, y2 = snap_box(box)
    x1, y1 = max(0, x1), max(0, y1)
    x2, y2 = min(width, x2), min(height, y2)
    if x2 <= x1 or y2 <= y1:
        raise InputError(f"{where}: object box {list(box)} is empty inside the {width} x {height} image")
    occ = obj.get("occlusion", 0.0)
    occ_f = float(occ) if not isinstance(occ, bool) else (1.0 if occ else 0.0)
    return {
        "id": int(obj.get("id", 0)),
        "class": cls,
        "category_id": CATEGORY_IDS[cls],
        "box": [x1, y1, x2, y2],
        "visible_pixels": int(obj.get("visible_pixels", 0)),
        "truncated": bool(obj.get("truncated", False)),
        "occlusion": round(occ_f, 6),
        "occluded": bool(occ) if isinstance(occ, bool) else occ_f > OCCLUDED_FRACTION,
        "difficult": bool(obj.get("difficult", False)),
        # a library model's asset id (synth.library); absent for procedural objects
        **({"asset_id": str(obj["asset_id"])} if obj.get("asset_id") else {}),
    }


def voc_annotation(item_id: str, width: int, height: int,
                   objects: Sequence[Mapping[str, Any]]) -> VocAnnotation:
    """The VOC annotation of a synthetic item from its normalised object records."""
    return VocAnnotation(
        filename=f"{item_id}.png", width=int(width), height=int(height), depth=3,
        folder="rawsight", source=dict(VOC_SOURCE),
        objects=[VocObject(name=o["class"], box=tuple(float(v) for v in o["box"]),
                           difficult=bool(o["difficult"]), truncated=bool(o["truncated"]),
                           occluded=bool(o["occluded"])) for o in objects])


class DatasetWriter(DatasetFolder):
    """A canonical dataset folder that synthetic captures are written into (``raw/ID.dng``)."""

    def __init__(self, root):
        super().__init__(root, raw_suffix=".dng")

    def write_item(self, item_id: str, *, mosaic: np.ndarray, cfa_pattern: str,
                   black_level: int, white_level: int, camera: Mapping[str, float],
                   objects: Sequence[Mapping[str, Any]], meta: Mapping[str, Any],
                   rgb: np.ndarray | None = None, instances: np.ndarray | None = None,
                   make: str = "rawsight",
                   model: str = "synthetic", color_matrix: Sequence[float] | None = None,
                   as_shot_neutral: Sequence[float] = (1.0, 1.0, 1.0),
                   unique_camera_model: str | None = None,
                   noise_profile: Sequence[float] | None = None) -> dict[str, Any]:
        """Write one item: DNG, PNG, mask, VOC XML, then (commit) ``meta/ID.json``.

        ``mosaic``: ``H x W`` uint16 RGGB DN (black level included). ``objects``: renderer
        labels (see :func:`normalise_object`). ``instances``: the render's ``H x W`` object
        ids; written as ``masks/ID.png`` with every id that is not one of ``objects`` set to
        0 (:func:`rawsight_format.masks.instance_mask`). ``meta``: extra keys for the meta file
        (scene, sensor, seed, software, ...); the format's own keys are filled in here.
        Returns the meta dict written.
        """
        from ..sensor.dng import write_dng

        check_id(item_id, str(self.root))
        mosaic = np.asarray(mosaic)
        if mosaic.ndim != 2:
            raise InputError(f"{item_id}: mosaic must be H x W, got {mosaic.shape}")
        if cfa_pattern != "RGGB":
            raise InputError(f"{item_id}: canonical datasets are RGGB, got {cfa_pattern}")
        h, w = mosaic.shape
        objs = [normalise_object(o, w, h, f"{item_id}") for o in objects]
        if rgb is not None and np.asarray(rgb).shape[:2] != (h, w):
            raise InputError(f"{item_id}: the RGB rendition must match the mosaic's {h} x {w}")
        mask_png = None
        if instances is not None:
            if np.shape(instances) != (h, w):
                raise InputError(f"{item_id}: the instance ids must match the mosaic's {h} x {w}")
            mask_png = mask_png_bytes(instance_mask(instances, [o["id"] for o in objs]))
        cam = CameraSettings.from_mapping(camera, f"{item_id}: camera").to_dict()
        record = dict(meta)
        record.update({
            "source": record.get("source", "synth"),
            "width": int(w), "height": int(h),
            "cfa_pattern": cfa_pattern,
            "black_level": float(black_level), "white_level": float(white_level),
            "camera": cam,
            "objects": objs,
        })

        def write_raw(path):
            write_dng(path, mosaic, cfa_pattern=cfa_pattern, black_level=int(black_level),
                      white_level=int(white_level), iso=cam["iso"],
                      exposure_time_s=cam["exposure_time_s"], f_number=cam["f_number"],
                      focal_length_mm=cam["focal_length_mm"], make=make, model=model,
                      color_matrix=color_matrix, as_shot_neutral=as_shot_neutral,
                      unique_camera_model=unique_camera_model, noise_profile=noise_profile)

        return self.commit_item(item_id, meta=record, annotation=voc_annotation(item_id, w, h, objs),
                                raw=write_raw, rgb_png=png_bytes(rgb) if rgb is not None else None,
                                mask_png=mask_png)
