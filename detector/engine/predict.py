"""Prediction: detections on raw files or canonical datasets, drawn for a person to check.

Inputs (each one of):
- a camera raw file (NEF, DNG, CR2, RW2, ...): decoded with LibRaw and down-sampled with
  the same function as ``detector prepare`` (:func:`detector.data.rawio.downsample_raw_file`,
  the paper's Bayer-preserving 10x average; ``factor=1`` reads the mosaic as it is, for
  files already at the model's resolution such as ``synth`` DNGs); the camera settings come
  from the file's metadata. Only raw models take raw files.
- a canonical dataset folder or spec (``PATH[#SPLIT]``): every selected item, in the
  model's representation, camera settings from ``meta/ID.json``; ground-truth boxes are
  drawn too (thin white).
- an RGB image (PNG, JPEG, TIFF): only for ``rgb`` models.

Outputs per input item, in ``out_dir``: ``NAME.png`` (boxes, class names and scores on a
display rendition: the dataset's sRGB PNG, or the mosaic demosaiced with a grey-world white
balance and an sRGB curve) and ``NAME.json`` (the detections; boxes ``[x1, y1, x2, y2]`` in
the pixels of the model's input, e.g. the 400 x 600 down-sampled mosaic; ``packed`` models
report mosaic pixels too).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Sequence

import numpy as np

from rawsight_format.atomic import atomic_path

from ..data import CATEGORIES
from ..data.bayer import fit_crop  # noqa: F401  (re-exported: predict's default crop)
from ..errors import InputError
from ..model.kinds import MODEL_KINDS, kind_spec

IMAGE_SUFFIXES = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".bmp")
COLOURS = {1: (255, 64, 64), 2: (64, 220, 64), 3: (80, 160, 255)}
MIN_INPUT_SIDE = 8  #: smallest model-input side (sites) predict runs on


@dataclass
class PredictItem:
    """One image ready for the model, with what is needed to draw and report it."""

    name: str                      # output file stem
    source: str                    # input path (and id)
    image: Any                     # torch tensor C x H x W in [0, 1]
    camera: dict[str, float | None]
    display: np.ndarray            # H_d x W_d x 3 uint8
    box_scale: float = 1.0         # model-input pixels -> display (mosaic) pixels
    ground_truth: list[dict] = field(default_factory=list)  # boxes in display pixels
    info: dict[str, Any] = field(default_factory=dict)


def display_from_mosaic(mosaic: np.ndarray) -> np.ndarray:
    """``H x W`` RGGB mosaic in [0, 1] -> ``H x W x 3`` uint8 for display only.

    Bilinear demosaicing (colour-demosaicing), grey-world white balance, exposure scaled so
    the 99th percentile is at 90 %, sRGB transfer curve. Not a colour-accurate ISP.
    """
    from colour_demosaicing import demosaicing_CFA_Bayer_bilinear

    rgb = np.asarray(demosaicing_CFA_Bayer_bilinear(mosaic.astype(np.float64), "RGGB"))
    means = rgb.reshape(-1, 3).mean(0)
    rgb = rgb * (means.mean() / np.maximum(means, 1e-9))
    p99 = float(np.percentile(rgb, 99)) or 1.0
    rgb = np.clip(rgb * (0.9 / p99), 0, 1)
    srgb = np.where(rgb <= 0.0031308, 12.92 * rgb, 1.055 * np.power(rgb, 1 / 2.4) - 0.055)
    return (srgb * 255 + 0.5).astype(np.uint8)


def _model_image(mosaic01: np.ndarray, representation: str):
    import torch

    from ..data.bayer import pack_rggb

    t = torch.from_numpy(np.ascontiguousarray(mosaic01, dtype=np.float32))
    if representation == "packed":
        return pack_rggb(t).contiguous(), 2.0
    return t.unsqueeze(0), 1.0


def raw_file_item(path: str | os.PathLike, representation: str, *, factor: int = 10,
                  crop: Sequence[int] | None = None) -> PredictItem:
    """A raw camera file, down-sampled like ``detector prepare``, ready for a raw model."""

    from ..data.bayer import PAPER_CROP
    from ..data.rawio import downsample_raw_file, read_raw_mosaic

    path = os.fspath(path)
    if factor == 1:
        img = read_raw_mosaic(path)
        mosaic = img.mosaic
        dr, dc = divmod(img.cfa_pattern.index("R"), 2)
        h, w = mosaic.shape
        # start on red; a side left odd loses its last row / column
        eff_crop = (dr, (h - dr) % 2, dc, (w - dc) % 2)
        mosaic = mosaic[dr:h - eff_crop[1], dc:w - eff_crop[3]]
    else:
        img = downsample_raw_file(path, factor=factor,
                                  crop=tuple(crop) if crop is not None else PAPER_CROP,
                                  fit_to_sensor=crop is None)
        mosaic, eff_crop = img.mosaic, img.crop
    if mosaic.shape[0] < MIN_INPUT_SIDE or mosaic.shape[1] < MIN_INPUT_SIDE:
        raise InputError(f"{path}: the model input would be {mosaic.shape[0]} x "
                         f"{mosaic.shape[1]} sites, too small to detect in (at least "
                         f"{MIN_INPUT_SIDE} per side)")
    mosaic01 = np.clip(mosaic / np.float32(img.white_level), 0.0, 1.0)
    image, scale = _model_image(mosaic01, representation)
    stem = Path(path).name.replace(".", "_")
    return PredictItem(name=stem, source=path, image=image, camera=dict(img.camera),
                       display=display_from_mosaic(mosaic01), box_scale=scale,
                       info={"make": img.make, "model": img.model, "factor": factor,
                             "crop": list(eff_crop) if eff_crop else None,
                             "source_shape": list(img.source_shape or ()),
                             "source_cfa_pattern": img.source_cfa_pattern,
                             "libraw_messages": img.libraw_messages})


def rgb_file_item(path: str | os.PathLike) -> PredictItem:
    import torch
    from PIL import Image, UnidentifiedImageError

    path = os.fspath(path)
    try:
        with Image.open(path) as im:
            arr = np.array(im.convert("RGB"))
    except (OSError, UnidentifiedImageError) as exc:
        raise InputError(f"{path}: cannot be read as an image ({exc})") from None
    image = torch.from_numpy(arr).permute(2, 0, 1).float().div_(255.0)
    return PredictItem(name=Path(path).name.replace(".", "_"), source=path, image=image,
                       camera={}, display=arr)


def dataset_items(spec: str, representation: str,
                  failed: dict[str, str] | None = None) -> Iterator[PredictItem]:
    """Every selected item of a canonical dataset (spec ``PATH[#SPLIT]``).

    With ``failed``, an item whose files are bad is recorded there (``"PATH:ID"`` -> one
    sentence naming the file) and the other items still come; without, it raises.
    """
    from PIL import Image

    from ..data.dataset import RawDetectionDataset
    from ..data.spec import parse_data_spec

    s = parse_data_spec(spec)
    ds = RawDetectionDataset(s.path, representation=representation, split=s.split,
                             skip_bad_items=failed is not None)
    for problem in ds.problems:
        failed[problem.split(": ", 1)[0]] = problem  # type: ignore[index]  # by file
    for i in range(len(ds)):
        try:
            image, target, _ = ds[i]
        except InputError as exc:
            if failed is None:
                raise
            failed[f"{s.path}:{ds.ids[i]}"] = str(exc)
            continue
        meta = ds.meta(i)
        scale = 2.0 if representation == "packed" else 1.0
        rgb_rel = meta.get("rgb_file")
        display = None
        if representation == "rgb":
            display = (image.permute(1, 2, 0).numpy() * 255 + 0.5).astype(np.uint8)
        elif rgb_rel and (Path(s.path) / rgb_rel).is_file():
            with Image.open(Path(s.path) / rgb_rel) as im:
                display = np.array(im.convert("RGB"))
        if display is None:
            display = display_from_mosaic(ds.normalised_mosaic(i))
        gt = [{"label": CATEGORIES.get(int(lab), str(int(lab))),
               "box": [float(v) * scale for v in b]}
              for b, lab in zip(target["boxes"].tolist(), target["labels"].tolist())]
        yield PredictItem(name=ds.ids[i], source=f"{s.path}:{ds.ids[i]}", image=image,
                          camera=dict(meta.get("camera") or {}), display=display,
                          box_scale=scale, ground_truth=gt,
                          info={"dataset": str(s.path), "id": ds.ids[i]})


def _is_dataset(path: str) -> bool:
    from ..data.spec import parse_data_spec

    try:
        p = parse_data_spec(path).path
    except InputError:
        return False
    return (Path(p) / "manifest.json").is_file()


def check_input_kind(path: str, kind: str) -> str:
    """``"dataset" | "raw" | "rgb"`` for an input path; an :class:`InputError` when the
    model cannot take it (an RGB model given a raw file, a raw model given a PNG)."""
    if _is_dataset(path):
        return "dataset"
    p = Path(path)
    if p.is_dir():
        raise InputError(f"{path}: a folder without manifest.json is not a canonical dataset")
    if not p.exists():
        raise InputError(f"{path}: no such file")
    raw_input = kind_spec(kind).raw_input
    if p.suffix.lower() in IMAGE_SUFFIXES:
        if raw_input:
            raise InputError(f"{path}: an RGB image, but the checkpoint's model is a {kind} model "
                             "that reads raw Bayer data; give it a raw file or a canonical "
                             "dataset")
        return "rgb"
    if not raw_input:
        raw_kinds = [k for k in MODEL_KINDS if kind_spec(k).raw_input]
        raise InputError(f"{path}: a raw file, but the checkpoint's model is an RGB model (it "
                         "reads sRGB images); give it an RGB image or a canonical dataset "
                         f"with rgb/ renditions, or use a {' or '.join(raw_kinds)} checkpoint")
    return "raw"


def draw_detections(item: PredictItem, detections: list[dict], path: str | os.PathLike, *,
                    title: str = "", min_width: int = 600) -> Path:
    """PNG of the display rendition with boxes, class names and scores (upscaled for
    small images so the labels stay readable)."""
    from PIL import Image, ImageDraw, ImageFont

    img = Image.fromarray(item.display)
    up = max(1, int(np.ceil(min_width / img.width)))
    if up > 1:
        img = img.resize((img.width * up, img.height * up), Image.NEAREST)
    s = up  # boxes are in display (mosaic / RGB image) pixels
    draw = ImageDraw.Draw(img)
    font = ImageFont.load_default()
    for g in item.ground_truth:
        x1, y1, x2, y2 = (v * s for v in g["box"])
        draw.rectangle([x1, y1, max(x1, x2 - 1), max(y1, y2 - 1)], outline=(255, 255, 255),
                       width=1)
    for d in detections:
        x1, y1, x2, y2 = (v * s for v in d["box"])
        colour = COLOURS.get(d["category_id"], (255, 255, 0))
        draw.rectangle([x1, y1, max(x1, x2 - 1), max(y1, y2 - 1)], outline=colour, width=2)
        text = f"{d['label']} {d['score']:.2f}"
        tb = draw.textbbox((x1, y1), text, font=font)
        ty = y1 - (tb[3] - tb[1]) - 3 if y1 - (tb[3] - tb[1]) - 3 >= 0 else y1 + 1
        draw.rectangle([x1, ty, x1 + tb[2] - tb[0] + 4, ty + tb[3] - tb[1] + 2], fill=colour)
        draw.text((x1 + 2, ty), text, fill=(0, 0, 0), font=font)
    if title:
        tb = draw.textbbox((0, 0), title, font=font)
        draw.rectangle([0, img.height - (tb[3] - tb[1]) - 6, tb[2] + 8, img.height], fill=(0, 0, 0))
        draw.text((4, img.height - (tb[3] - tb[1]) - 4), title, fill=(255, 255, 255), font=font)
    path = Path(path)
    with atomic_path(path, suffix=".tmp.png") as tmp:
        img.save(tmp)
    return path


def format_camera(camera: dict, sources: dict | None = None) -> str:
    """``ISO 400, 1/15 s, f/8, 55 mm`` (missing settings left out); with ``sources``, each
    value is followed by where it came from.

    >>> format_camera({"iso": 400.0, "exposure_time_s": 1 / 15, "f_number": 8.0,
    ...                "focal_length_mm": 55.0})
    'ISO 400, 1/15 s, f/8, 55 mm'
    >>> format_camera({"iso": 800.0, "f_number": 2.8}, {"iso": "--camera", "f_number": "fill"})
    'ISO 800 (--camera), f/2.8 (fill)'
    """
    parts = []
    iso, t = camera.get("iso"), camera.get("exposure_time_s")
    n, f = camera.get("f_number"), camera.get("focal_length_mm")
    sources = sources or {}

    def add(key: str, text: str) -> None:
        parts.append(f"{text} ({sources[key]})" if key in sources else text)

    if isinstance(iso, (int, float)):
        add("iso", f"ISO {iso:g}")
    if isinstance(t, (int, float)) and t > 0:
        add("exposure_time_s", f"1/{1 / t:.3g} s" if t < 1 else f"{t:.3g} s")
    if isinstance(n, (int, float)):
        add("f_number", f"f/{n:g}")
    if isinstance(f, (int, float)):
        add("focal_length_mm", f"{f:.3g} mm")
    return ", ".join(parts)


def model_camera_fill(model, fill_policy: str) -> tuple[dict[str, float] | None, dict | None]:
    """``(fill values, record)`` for ``--fill-policy`` (``error``: ``(None, None)``): the
    training statistics saved in the checkpoint (:meth:`CameraStats.fill_values`)."""
    if fill_policy not in ("error", "median"):
        raise InputError(f"unknown camera fill policy {fill_policy!r}; choose 'error' or "
                         "'median'")
    if fill_policy == "error" or getattr(model, "camera_stats", None) is None:
        return None, None
    values, what = model.camera_stats.fill_values()
    return values, {"policy": fill_policy, "values": values, "from": what}


def item_camera(item: PredictItem, uses_camera: bool, given: dict[str, float] | None,
                fill: dict[str, float] | None) -> tuple[dict[str, float], dict[str, str]]:
    """The settings used for ``item`` and their sources (:func:`resolve_camera`); a model
    without a camera branch takes what there is, for the caption only."""
    from rawsight_format.camera import is_camera_value

    from ..data.camera import resolve_camera

    if uses_camera:
        return resolve_camera(item.camera, given, fill, where=item.source)
    values = {k: float(v) for k, v in item.camera.items() if is_camera_value(v)}
    sources = {k: "file" for k in values}
    for k, v in (given or {}).items():
        values[k], sources[k] = float(v), "--camera"
    return values, sources


def _unique(name: str, used: set[str]) -> str:
    base, k = name, 1
    while name in used:
        k += 1
        name = f"{base}-{k}"
    used.add(name)
    return name


def predict_inputs(model, inputs: Sequence[str], out_dir: str | os.PathLike, *,
                   factor: int = 10, crop: Sequence[int] | None = None,
                   score_thresh: float = 0.5, device=None, checkpoint: str | None = None,
                   progress: bool = False, camera: dict[str, float] | None = None,
                   fill_policy: str = "error") -> dict:
    """Detect on every input and write ``NAME.png`` + ``NAME.json`` per item.

    ``camera``: settings that replace the inputs' own (``--camera``); ``fill_policy``
    ``"median"`` fills a setting an input lacks from the checkpoint's training statistics.
    Each record's ``camera_source`` says per setting ``file``, ``--camera`` or ``fill``, and
    so does the PNG's caption.

    Returns ``{"written": [{"png", "json", "source", "detections"}], "failed": {input:
    message}}``; a bad input is reported and the others go on. In a dataset input a bad
    item is reported on its own (key ``"PATH:ID"``, or the bad meta file's path) and the
    dataset's other items still run.
    """
    import torch

    from rawsight_format.jsonio import write_report_json
    from rawsight_format.progress import progress_bar
    from rawsight_format.rawmeta import describe_exception

    from ..data.camera import camera_vector

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    device = device or next(model.parameters()).device
    written, failed = [], {}
    used: set[str] = set()
    fill, fill_record = model_camera_fill(model, fill_policy)

    def items_of(inp: str) -> Iterator[PredictItem]:
        what = check_input_kind(inp, model.kind)
        if what == "dataset":
            yield from dataset_items(inp, model.representation, failed)
        elif what == "raw":
            yield raw_file_item(inp, model.representation, factor=factor, crop=crop)
        else:
            yield rgb_file_item(inp)

    for inp in progress_bar(list(inputs), desc="predict", unit="input", disable=not progress):
        try:
            for item in items_of(inp):
                cams = None
                values, sources = item_camera(item, model.uses_camera, camera, fill)
                if model.uses_camera:
                    vec = camera_vector(values, where=item.source)
                    cams = torch.tensor(vec[None], dtype=torch.float32, device=device)
                out = model.detect([item.image.to(device)], cams)[0]
                keep = out["scores"] >= score_thresh
                dets = [{"label": CATEGORIES.get(int(lab), str(int(lab))),
                         "category_id": int(lab), "score": round(float(sc), 4),
                         "box": [round(float(v) * item.box_scale, 2) for v in b]}
                        for b, lab, sc in zip(out["boxes"][keep].tolist(),
                                              out["labels"][keep].tolist(),
                                              out["scores"][keep].tolist())]
                name = _unique(item.name, used)
                h, w = item.image.shape[-2:]
                title = f"{model.kind} | {item.source} | {format_camera(values, sources)}"
                png = draw_detections(item, dets, out_dir / f"{name}.png", title=title)
                record = {
                    "source": item.source, "checkpoint": checkpoint, "model": model.kind,
                    "representation": model.representation,
                    "image_size": [int(h * item.box_scale), int(w * item.box_scale)],
                    "coordinates": "x1, y1, x2, y2 in pixels of the (down-sampled) mosaic / "
                                   "RGB image; exclusive right and bottom edges",
                    "camera": values, "camera_source": sources, "camera_in_file": item.camera,
                    "camera_fill": fill_record if "fill" in sources.values() else None,
                    "caption": title, "score_thresh": score_thresh, "info": item.info,
                    "detections": dets, "ground_truth": item.ground_truth,
                }
                js = write_report_json(out_dir / f"{name}.json", record)
                written.append({"source": item.source, "png": str(png), "json": str(js),
                                "detections": len(dets)})
        except InputError as exc:
            failed[inp] = str(exc)
        except Exception as exc:  # noqa: BLE001 - one input must not end the batch
            failed[inp] = f"{inp}: cannot be processed ({describe_exception(exc)})"
    write_report_json(out_dir / "predictions.json", {"written": written, "failed": failed})
    return {"written": written, "failed": failed}

