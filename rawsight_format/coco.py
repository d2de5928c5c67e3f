"""``coco.json``: every label of a dataset in COCO detection format (the one writer).

Built from the VOC annotations of the items, so it always agrees with them. Image ids are
the 1-based position of the item id in ``manifest.json``'s ``ids``; ``bbox`` is
``[x1, y1, x2 - x1, y2 - y1]`` of the internal box; categories are :data:`CATEGORIES`
with :data:`SUPERCATEGORIES`.

Difficult boxes (VOC ``<difficult>1``) carry ``iscrowd: 1`` and ``ignore: 1``: COCO tools
(pycocotools) then neither reward nor punish a detection on them. rawsight's own
evaluator reads the VOC flag instead and applies VOC's rule (a difficult box is ignored
and absorbs at most one detection); ``docs/dataset-format.md`` explains the difference.

>>> from rawsight_format.voc import VocAnnotation, VocObject
>>> a = VocAnnotation("a.png", 60, 40, objects=[VocObject("person", (1, 2, 11, 22), True)])
>>> c = coco_dataset(["a"], {"a": a}, {"a": "rgb/a.png"})
>>> c["annotations"][0]["bbox"], c["annotations"][0]["iscrowd"], c["images"][0]["id"]
([1.0, 2.0, 10.0, 20.0], 1, 1)
"""

from __future__ import annotations

from typing import Any, Mapping, Sequence

from .schema import CATEGORIES, CATEGORY_IDS, FORMAT_VERSION, SUPERCATEGORIES
from .voc import VocAnnotation


def coco_dataset(ids: Sequence[str], annotations: Mapping[str, VocAnnotation],
                 file_names: Mapping[str, str],
                 segmentations: Mapping[str, Sequence[dict] | None] | None = None
                 ) -> dict[str, Any]:
    """The ``coco.json`` dict of the items ``ids`` (in manifest order).

    ``annotations``: each id's VOC annotation; ``file_names``: each id's image file
    relative to the dataset folder (``rgb/ID.png``, or the raw file when there is none);
    ``segmentations``: per id, None or one COCO RLE per annotation object (in order),
    written as the objects' ``segmentation`` (``area`` stays the box area, so COCO's
    small / medium / large ranges do not depend on whether a dataset has masks).
    """
    segmentations = segmentations or {}
    images, coco_annotations = [], []
    next_annotation_id = 1
    for image_id, item_id in enumerate(ids, start=1):
        ann = annotations[item_id]
        rles = segmentations.get(item_id)
        if rles is not None and len(rles) != len(ann.objects):
            raise ValueError(f"{item_id}: {len(rles)} masks for {len(ann.objects)} objects")
        images.append({"id": image_id, "file_name": file_names[item_id],
                       "width": int(ann.width), "height": int(ann.height),
                       "rawsight_id": item_id})
        for k, obj in enumerate(ann.objects):
            x1, y1, x2, y2 = (float(v) for v in obj.box)
            w, h = x2 - x1, y2 - y1
            entry = {"id": next_annotation_id, "image_id": image_id,
                     "category_id": CATEGORY_IDS[obj.name], "bbox": [x1, y1, w, h],
                     "area": float(w * h), "iscrowd": int(bool(obj.difficult)),
                     "truncated": int(bool(obj.truncated)), "occluded": int(bool(obj.occluded))}
            if obj.difficult:
                entry["ignore"] = 1
            if rles is not None:
                entry["segmentation"] = rles[k]
            coco_annotations.append(entry)
            next_annotation_id += 1
    categories = [{"id": cid, "name": name, "supercategory": SUPERCATEGORIES[name]}
                  for cid, name in sorted(CATEGORIES.items())]
    return {"info": {"description": "rawsight canonical dataset", "version": str(FORMAT_VERSION)},
            "licenses": [], "images": images, "annotations": coco_annotations,
            "categories": categories}
