"""Files of a render: ``radiance.exr`` (OpenEXR float32), ``instances.png`` (16-bit ids),
``scene.json``, ``labels.json`` and the tone-mapped ``preview.png`` with boxes drawn;
every file written atomically (temporary name, then rename)."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from rawsight_format.atomic import atomic_path, atomic_write_bytes

from ..units import K_LUMINANCE, RADIANCE_UNIT, luminance_cd_m2

if TYPE_CHECKING:
    from .backend import RenderOutput

CLASS_COLOURS = {"car": (255, 80, 60), "person": (60, 230, 90), "bicycle": (70, 160, 255)}


def write_exr(path: str | Path, rgb: np.ndarray, attributes: Mapping[str, str] | None = None) -> Path:
    """Write an H x W x 3 float32 image as OpenEXR (ZIP, channels R G B), atomically."""
    import OpenEXR

    path = Path(path)
    rgb = np.ascontiguousarray(np.asarray(rgb, np.float32))
    if rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"expected H x W x 3, got {rgb.shape}")
    header = {"compression": OpenEXR.ZIP_COMPRESSION, "type": OpenEXR.scanlineimage}
    for k, v in (attributes or {}).items():
        header[k] = str(v)
    with atomic_path(path, suffix=".tmp.exr") as tmp, OpenEXR.File(header, {"RGB": rgb}) as f:
        f.write(str(tmp))
    return path


def read_exr(path: str | Path) -> np.ndarray:
    """Read an RGB OpenEXR file to H x W x 3 float32."""
    import OpenEXR

    with OpenEXR.File(str(path)) as f:
        ch = f.channels()
        if "RGB" in ch:
            return np.asarray(ch["RGB"].pixels, np.float32)
        return np.stack([np.asarray(ch[c].pixels, np.float32) for c in "RGB"], axis=-1)


def tonemap_preview(radiance: np.ndarray, key: float = 0.18) -> np.ndarray:
    """8-bit sRGB view of linear radiance, for people to look at (not for training).

    Grey-world white balance (the radiance itself keeps the light's colour); auto
    exposure: the log-average luminance maps to ``key``, but never so bright that more
    than 10 % of the pixels reach white (night scenes: a dark sky must not blow out the
    lit street); then a soft shoulder and sRGB encoding.
    """
    radiance = np.asarray(radiance, np.float64)
    means = radiance.reshape(-1, 3).mean(axis=0)
    if means.min() > 0:
        radiance = radiance * np.clip(means[1] / means, 0.5, 2.0)
    y = luminance_cd_m2(radiance)
    pos = y[y > 0]
    if pos.size == 0:
        return np.zeros(radiance.shape, np.uint8)
    log_avg = float(np.exp(np.mean(np.log(np.clip(pos, np.percentile(pos, 1), None)))))
    p90 = float(np.percentile(y, 90))
    scale = key / log_avg
    if p90 > 0:
        scale = min(scale, 2.0 / p90)  # p90 lands at ~0.67 after the shoulder
    x = radiance * (scale * K_LUMINANCE)
    x = x / (1.0 + x / 4.0)  # soft shoulder, white at ~4
    x = np.clip(x * 1.25, 0.0, 1.0)
    srgb = np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)
    return (np.clip(srgb, 0, 1) * 255 + 0.5).astype(np.uint8)


def draw_boxes(image: np.ndarray, labels: list) -> object:
    """PIL image with the label boxes drawn (class colour; thin for difficult)."""
    from PIL import Image, ImageDraw

    im = Image.fromarray(image)
    d = ImageDraw.Draw(im)
    for lab in labels:
        x1, y1, x2, y2 = lab["box"]
        col = CLASS_COLOURS.get(lab["class"], (255, 255, 0))
        if lab.get("difficult"):
            col = tuple(int(c * 0.6) for c in col)
        d.rectangle([x1, y1, x2 - 1, y2 - 1], outline=col, width=1 if lab.get("difficult") else 2)
        text = f"{lab['class']}{' ?' if lab.get('difficult') else ''}"
        ty = y1 - 11 if y1 >= 11 else y2 + 1
        d.text((x1 + 1, ty), text, fill=col)
    return im


def write_render(result: RenderOutput, scene, out_dir) -> dict[str, Path]:
    """Write ``radiance.exr``, ``instances.png`` (16-bit), ``scene.json``, ``labels.json``
    and ``preview.png`` into ``out_dir`` (created); every file written atomically."""
    import io

    from PIL import Image

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    paths = {name: out / name for name in
             ("radiance.exr", "instances.png", "scene.json", "labels.json", "preview.png")}
    write_exr(paths["radiance.exr"], result.radiance,
              {"rawsight_radiance_unit": RADIANCE_UNIT, "rawsight_seed": str(scene.seed)})
    buf = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(result.instances.astype(np.uint16))).save(buf, format="PNG")
    atomic_write_bytes(paths["instances.png"], buf.getvalue())
    h, w = result.instances.shape
    doc = scene.to_dict()
    doc["summary"] = scene.summary()
    doc["render"] = result.stats
    atomic_write_bytes(paths["scene.json"], (json.dumps(doc, indent=1) + "\n").encode())
    lab = {"width": w, "height": h,
           "box_format": "[x1, y1, x2, y2] pixel-edge coordinates, x2/y2 exclusive "
                         "(docs/dataset-format.md)",
           "labels": result.labels}
    atomic_write_bytes(paths["labels.json"], (json.dumps(lab, indent=1) + "\n").encode())
    buf = io.BytesIO()
    draw_boxes(tonemap_preview(result.radiance), result.labels).save(buf, format="PNG")
    atomic_write_bytes(paths["preview.png"], buf.getvalue())
    return paths
