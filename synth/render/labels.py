"""Instance-id image -> detection labels (boxes, visible pixels, truncation, occlusion).

The renderer casts one ray per pixel centre through the centre of the lens (a sharp
pinhole view at mid-exposure) and records which object it hits first: the instance image
(H x W uint16, 0 = background / street, else ``SceneObject.id``). From it:

- ``box``: tight box of the object's visible pixels, ``[x1, y1, x2, y2]`` in pixel-edge
  coordinates (x2, y2 exclusive; torchvision's convention, docs/dataset-format.md). Boxes
  therefore do NOT include depth-of-field or motion-blur spread.
- ``visible_pixels``: how many pixels show the object.
- ``occlusion``: ``1 - visible / footprint``, where the footprint is the object's own
  silhouette rasterised at the same pixel centres with nothing in front (so 0 for an
  unoccluded object, up to pixel-centre ties).
- ``truncated``: the object's full silhouette is cut by the image border (or reaches
  behind the camera).
- the thresholds are fractions of the frame's area, so that the same scene gets the same
  labels at every rendered resolution: objects with fewer visible pixels than
  ``drop_below_frame_fraction`` of the frame (at least :data:`MIN_LABEL_PIXELS`) are left out;
  below ``difficult_below_frame_fraction`` (default 0.001: smaller than a W/32 x H/32 patch,
  one cell of the detector's stride-32 level; 60 px at 300 x 200, 240 px at 600 x 400) or
  more occluded than ``difficult_above_occlusion`` (the share of the object's own silhouette
  hidden by other geometry) they are kept with ``difficult: true``. Detectors train with
  difficult boxes as ignore regions and evaluation ignores them, as in PASCAL VOC.

>>> ids = np.zeros((4, 6), np.uint16); ids[1:3, 2:5] = 7
>>> instance_boxes(ids)
{7: ([2, 1, 5, 3], 6)}
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

NEAR_CLIP_M = 0.05


def instance_boxes(instances: np.ndarray) -> dict[int, tuple[list[int], int]]:
    """``{id: ([x1, y1, x2, y2], pixel_count)}`` for every non-zero id in an H x W image."""
    from scipy import ndimage

    inst = np.asarray(instances)
    if inst.ndim != 2:
        raise ValueError(f"instances must be H x W, got shape {inst.shape}")
    labels = inst.astype(np.int64)
    counts = np.bincount(labels.ravel())
    out: dict[int, tuple[list[int], int]] = {}
    for i, sl in enumerate(ndimage.find_objects(labels), start=1):
        if sl is None:
            continue
        ys, xs = sl
        out[i] = ([int(xs.start), int(ys.start), int(xs.stop), int(ys.stop)], int(counts[i]))
    return out


def rasterize_triangles(uv: np.ndarray, width: int, height: int) -> np.ndarray:
    """Union of 2-D triangles (T x 3 x 2, pixel coordinates) sampled at pixel centres.

    A pixel (r, c) is covered when its centre (c + 0.5, r + 0.5) lies inside a triangle
    (half-open rows, inclusive columns). Vectorised scanline fill; returns H x W bool.

    >>> m = rasterize_triangles(np.array([[[0, 0], [4, 0], [0, 4]]], float), 4, 4)
    >>> m.sum(axis=1).tolist()
    [4, 3, 2, 1]
    """
    mask_diff = np.zeros((height, width + 1), np.int32)
    tri = np.asarray(uv, np.float64).reshape(-1, 3, 2)
    if len(tri) == 0:
        return np.zeros((height, width), bool)
    ys = tri[:, :, 1]
    r0 = np.ceil(ys.min(axis=1) - 0.5).astype(np.int64)
    r1 = np.floor(ys.max(axis=1) - 0.5).astype(np.int64)
    r0 = np.clip(r0, 0, height)
    r1 = np.clip(r1, -1, height - 1)
    n = np.maximum(r1 - r0 + 1, 0)
    total = int(n.sum())
    if total == 0:
        return np.zeros((height, width), bool)
    idx = np.repeat(np.arange(len(tri)), n)
    start = np.cumsum(n) - n
    rows = r0[idx] + (np.arange(total) - start[idx])
    yc = rows + 0.5
    t = tri[idx]
    xl = np.full(total, np.inf)
    xr = np.full(total, -np.inf)
    for a, b in ((0, 1), (1, 2), (2, 0)):
        xa, ya = t[:, a, 0], t[:, a, 1]
        xb, yb = t[:, b, 0], t[:, b, 1]
        cross = ((ya <= yc) & (yc < yb)) | ((yb <= yc) & (yc < ya))
        with np.errstate(divide="ignore", invalid="ignore"):
            x = xa + (yc - ya) * (xb - xa) / (yb - ya)
        x = np.where(cross, x, np.nan)
        xl = np.fmin(xl, x)
        xr = np.fmax(xr, x)
    ok = np.isfinite(xl) & np.isfinite(xr)
    c0 = np.ceil(xl[ok] - 0.5).astype(np.int64)
    c1 = np.floor(xr[ok] - 0.5).astype(np.int64)
    rows = rows[ok]
    c0 = np.clip(c0, 0, width)
    c1 = np.clip(c1, -1, width - 1)
    good = c0 <= c1
    np.add.at(mask_diff, (rows[good], c0[good]), 1)
    np.add.at(mask_diff, (rows[good], c1[good] + 1), -1)
    return np.cumsum(mask_diff, axis=1)[:, :width] > 0


@dataclass(frozen=True)
class Footprint:
    """An object's unoccluded silhouette in the image."""

    pixels: int  # silhouette pixels inside the frame
    truncated: bool  # silhouette cut by the frame or the camera plane
    full_box: tuple[float, float, float, float] | None  # projected extent (may exceed frame)


def footprint(meshes: Sequence[tuple[np.ndarray, np.ndarray]], camera, width: int, height: int) -> Footprint:
    """Silhouette of world-space triangle meshes seen by ``camera`` (pinhole, pixel centres)."""
    tris = []
    behind = False
    lo = np.array([np.inf, np.inf])
    hi = -lo
    for v, f in meshes:
        uv, depth = camera.project(v, width, height)
        front = depth > NEAR_CLIP_M
        if not front.all():
            behind = True
        keep = front[f].all(axis=1)
        if keep.any():
            t = uv[f[keep]]
            tris.append(t)
            lo = np.minimum(lo, t.reshape(-1, 2).min(axis=0))
            hi = np.maximum(hi, t.reshape(-1, 2).max(axis=0))
    if not tris:
        return Footprint(0, True, None)
    mask = rasterize_triangles(np.concatenate(tris), width, height)
    cut = bool(lo[0] < -0.5 or lo[1] < -0.5 or hi[0] > width + 0.5 or hi[1] > height + 0.5)
    return Footprint(int(mask.sum()), cut or behind, (float(lo[0]), float(lo[1]), float(hi[0]), float(hi[1])))


def view_pose(obj, camera) -> str:
    """PASCAL VOC pose of an object seen from the camera: Frontal, Rear, Left or Right
    (the way it faces in the image)."""
    heading = obj.pose.heading()
    to_obj = np.asarray(obj.pose.position_m) - np.asarray(camera.position_m)
    to_obj[1] = 0.0
    dist = np.linalg.norm(to_obj)
    if dist < 1e-6:
        return "Unspecified"
    c = float(heading @ (to_obj / dist))
    if c > math.cos(math.radians(45.0)):
        return "Rear"
    if c < -math.cos(math.radians(45.0)):
        return "Frontal"
    _, right, _ = camera.frame()
    return "Right" if float(heading @ right) > 0 else "Left"


#: Fewest visible pixels an object needs for a label at any resolution.
MIN_LABEL_PIXELS = 4


def compute_labels(
    instances: np.ndarray,
    scene,
    meshes: Mapping[int, Sequence[tuple[np.ndarray, np.ndarray]]] | None = None,
    *,
    drop_below_frame_fraction: float = 0.0002,
    difficult_below_frame_fraction: float = 0.001,
    difficult_above_occlusion: float = 0.85,
) -> list[dict]:
    """Labels for the target objects (``cls`` not None) of ``scene`` in an instance image.

    ``meshes``: world-space meshes per object id at mid-exposure (built from the scene
    when None). Returns dicts ``{"id", "class", "box", "visible_pixels", "truncated",
    "occlusion", "difficult", "pose", "distance_m", "footprint_pixels", "moving",
    "rides"}``, sorted by id.
    """
    from . import assets

    height, width = instances.shape
    drop_below = max(MIN_LABEL_PIXELS, drop_below_frame_fraction * height * width)
    difficult_below = difficult_below_frame_fraction * height * width
    boxes = instance_boxes(instances)
    cam = scene.camera
    f, _, _ = cam.frame()
    out = []
    for obj in scene.objects:
        if obj.cls is None or obj.id not in boxes:
            continue
        box, visible = boxes[obj.id]
        if visible < drop_below:
            continue
        parts = meshes.get(obj.id) if meshes is not None else None
        if parts is None:
            parts = list(assets.object_mesh(obj).values())
        fp = footprint(parts, cam, width, height)
        occl = 0.0 if fp.pixels <= 0 else float(np.clip(1.0 - visible / fp.pixels, 0.0, 1.0))
        truncated = fp.truncated or box[0] == 0 or box[1] == 0 or box[2] == width or box[3] == height
        difficult = visible < difficult_below or occl > difficult_above_occlusion
        depth = float((np.asarray(obj.pose.position_m) - np.asarray(cam.position_m)) @ f)
        out.append({
            "id": int(obj.id),
            "class": obj.cls,
            "box": [int(b) for b in box],
            "visible_pixels": int(visible),
            "truncated": bool(truncated),
            "occlusion": round(occl, 4),
            "difficult": bool(difficult),
            "pose": view_pose(obj, cam),
            "distance_m": round(depth, 3),
            "footprint_pixels": int(fp.pixels),
            "moving": bool(obj.moving),
            "rides": obj.rides,
        })
    return out
