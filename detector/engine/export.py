"""ONNX export of a trained detector, and its onnxruntime session.

:func:`export_onnx` writes one ``.onnx`` file per checkpoint, for every kind:

Inputs:
    ``image``: ``C x H x W`` float32 in [0, 1], exactly what :meth:`Detector.detect` takes
        for one image (C = 3 sRGB for ``rgb``; for raw kinds the normalised mosaic, 1 x H x W,
        or the packed RGGB planes, 4 x H/2 x W/2). ``H`` and ``W`` are dynamic axes
        (``height``, ``width``); the model pads to a multiple of 32 inside the graph and
        never resamples raw input. The model's per-image level normalisation
        (``input_level_percentile``), ``input_transform`` (``sqrt``) and normalisation are
        inside the graph.
    ``cameras`` (``raw-cam`` only): ``1 x 4`` float32 PHYSICAL settings (``iso``,
        ``exposure_time_s``, ``f_number``, ``focal_length_mm``), all finite and positive;
        the log-space standardisation is inside the graph.
Outputs (``K`` = detections kept, dynamic, at most ``box_detections_per_img``):
    ``boxes`` ``K x 4`` float32 ``x1, y1, x2, y2`` in the input image's pixels,
    ``labels`` ``K`` int64 (1 car, 2 person, 3 bicycle), ``scores`` ``K`` float32.

Camera settings a file lacks (``raw-cam``): the export keeps the training statistics'
fill values in the ONNX file's metadata (``rawsight.camera_fill``), and
:func:`onnx_cameras` builds the ``cameras`` input as ``detector predict`` does
(``--camera`` values, the file's, then the fill), with each value's source.

One image per call (torchvision's detection export handles the image list of a fixed
length); the exporter is torch's TorchScript-based one (``dynamo=False``), the path
torchvision's detection models are tested with.
"""

from __future__ import annotations

import os
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import Tensor, nn

from ..errors import InputError

OUTPUT_NAMES = ("boxes", "labels", "scores")
CAMERA_FILL_KEY = "rawsight.camera_fill"  #: ONNX metadata: JSON {"values", "from"}
DEFAULT_OPSET = 17


class OnnxDetector(nn.Module):
    """A :class:`~detector.model.detector.Detector` in evaluation mode with tensor-only I/O:
    ``forward(image: C x H x W, cameras: 1 x 4 | None) -> (boxes, labels, scores)``."""

    def __init__(self, model: nn.Module) -> None:
        super().__init__()
        self.model = model.eval()

    def forward(self, image: Tensor, cameras: Tensor | None = None
                ) -> tuple[Tensor, Tensor, Tensor]:
        det = self.model([image], cameras if self.model.uses_camera else None)[0]
        return det["boxes"], det["labels"], det["scores"]


def input_names(model) -> list[str]:
    """``["image", "cameras"]`` for raw-cam, ``["image"]`` for the others."""
    return ["image", "cameras"] if model.uses_camera else ["image"]


def example_image(model, height: int, width: int, seed: int = 0) -> Tensor:
    """A seeded ``C x H x W`` input of the model's representation (``H x W`` in photosites;
    packed input is ``H/2 x W/2``)."""
    g = torch.Generator().manual_seed(seed)
    if model.representation == "packed":
        height, width = height // 2, width // 2
    return torch.rand(model.in_channels, height, width, generator=g)


EXAMPLE_CAMERA = torch.tensor([[400.0, 1 / 250, 5.6, 35.0]])


def export_onnx(model, path: str | os.PathLike, *, height: int = 400, width: int = 600,
                opset: int = DEFAULT_OPSET) -> dict[str, Any]:
    """Export ``model`` (a ``Detector``, on the CPU) to ``path`` (written atomically).

    ``height`` x ``width`` is the tracing example's size; the exported graph takes any size.
    Returns ``{"path", "inputs", "outputs", "opset"}``.
    """
    if height < 32 or width < 32:
        raise InputError(f"--height/--width must be at least 32 pixels, got {height} x {width}")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    wrapper = OnnxDetector(model.cpu()).eval()
    names = input_names(model)
    args: tuple = (example_image(model, height, width),)
    if model.uses_camera:
        args = args + (EXAMPLE_CAMERA,)
    dynamic = {"image": {1: "height", 2: "width"}}
    dynamic.update({k: {0: "detections"} for k in OUTPUT_NAMES})
    from rawsight_format.atomic import atomic_path

    # the temporary keeps the .onnx suffix; it is renamed onto ``path`` when complete
    # traced with autograd on: no_grad would take MultiheadAttention's fused fast path
    # (aten::_native_multi_head_attention), which has no ONNX export
    with atomic_path(path, suffix=".tmp.onnx") as tmp, warnings.catch_warnings():
        warnings.simplefilter("ignore")  # tracer warnings on torchvision's size checks
        torch.onnx.export(wrapper, args, str(tmp), dynamo=False, opset_version=opset,
                          input_names=names, output_names=list(OUTPUT_NAMES),
                          dynamic_axes=dynamic)
        if model.uses_camera and model.camera_stats is not None:
            add_camera_fill_metadata(tmp, model.camera_stats)
    return {"path": str(path), "inputs": names, "outputs": list(OUTPUT_NAMES), "opset": opset}


def add_camera_fill_metadata(path: str | os.PathLike, stats) -> None:
    """Store ``stats.fill_values()`` (a :class:`~detector.data.camera.CameraStats`) in the
    ONNX file's metadata under :data:`CAMERA_FILL_KEY`."""
    import json

    import onnx

    values, what = stats.fill_values()
    proto = onnx.load(os.fspath(path))
    entry = proto.metadata_props.add()
    entry.key, entry.value = CAMERA_FILL_KEY, json.dumps({"values": values, "from": what},
                                                         sort_keys=True)
    onnx.save(proto, os.fspath(path))


def onnx_camera_fill(session) -> tuple[dict[str, float] | None, str | None]:
    """``(fill values, what they are)`` an exported raw-cam file keeps, or ``(None, None)``."""
    import json

    text = session.get_modelmeta().custom_metadata_map.get(CAMERA_FILL_KEY)
    if not text:
        return None, None
    try:
        record = json.loads(text)
        return dict(record["values"]), str(record["from"])
    except (ValueError, KeyError, TypeError):
        raise InputError(f"the ONNX file's {CAMERA_FILL_KEY} metadata is malformed") from None


def onnx_cameras(session, file_camera, given=None, fill_policy: str = "error", *,
                 where: str = "") -> tuple[np.ndarray, dict[str, float], dict[str, str]]:
    """The ``1 x 4`` float32 ``cameras`` input for ``run_onnx`` from a file's settings,
    ``given`` (as ``--camera``) and, with ``fill_policy="median"``, the fill values the
    export stored; with the values and each one's source (``file``, ``--camera``,
    ``fill``), as ``detector predict`` reports them."""
    from ..data.camera import CAMERA_KEYS, resolve_camera

    fill = None
    if fill_policy == "median":
        fill, _ = onnx_camera_fill(session)
        if fill is None:
            raise InputError("this ONNX file keeps no camera fill values (exported from a "
                             "model without camera statistics, or by an older rawsight)")
    elif fill_policy != "error":
        raise InputError(f"unknown camera fill policy {fill_policy!r}; choose 'error' or "
                         "'median'")
    values, sources = resolve_camera(file_camera, given, fill, where=where)
    vec = np.array([[values[k] for k in CAMERA_KEYS]], dtype=np.float32)
    return vec, values, sources


def onnx_session(path: str | os.PathLike, threads: int | None = None):
    """An onnxruntime CPU ``InferenceSession`` for an exported file."""
    try:
        import onnxruntime as ort
    except ImportError:
        raise InputError("onnxruntime is not installed (pip install 'rawsight[onnx]')") from None
    opts = ort.SessionOptions()
    if threads:
        opts.intra_op_num_threads = int(threads)
        opts.inter_op_num_threads = 1
    try:
        return ort.InferenceSession(os.fspath(path), sess_options=opts,
                                    providers=["CPUExecutionProvider"])
    except Exception as exc:  # onnxruntime raises its own Fail/InvalidGraph types
        raise InputError(f"{path}: onnxruntime cannot load it ({str(exc)[:200]})") from None


def run_onnx(session, image, cameras=None) -> dict[str, np.ndarray]:
    """Detections of one image (``C x H x W`` array or tensor) from an onnxruntime session."""
    feeds = {"image": np.ascontiguousarray(np.asarray(image, dtype=np.float32))}
    if any(i.name == "cameras" for i in session.get_inputs()):
        if cameras is None:
            raise InputError("this ONNX model is raw-cam: it needs the camera settings (1 x 4)")
        feeds["cameras"] = np.asarray(cameras, dtype=np.float32).reshape(1, 4)
    return dict(zip(OUTPUT_NAMES, session.run(list(OUTPUT_NAMES), feeds)))


def compare_detections(reference: dict, candidate: dict, *, iou: float = 0.99,
                       score_atol: float = 1e-3) -> dict[str, Any]:
    """How far ``candidate`` detections are from ``reference`` (both ``boxes`` K x 4 xyxy,
    ``labels``, ``scores``): counts, the largest score difference of the score-sorted lists,
    and the share of reference boxes matched by a candidate box of the same label with IoU
    at least ``iou``."""
    from torchvision.ops import box_iou

    ref = {k: torch.as_tensor(np.asarray(v)) for k, v in reference.items()}
    cand = {k: torch.as_tensor(np.asarray(v)) for k, v in candidate.items()}
    n_ref, n_cand = len(ref["scores"]), len(cand["scores"])
    out: dict[str, Any] = {"reference": n_ref, "candidate": n_cand}
    if n_ref == 0 or n_cand == 0:
        out.update(matched=float(n_ref == n_cand), ok=n_ref == n_cand,
                   max_score_diff=0.0 if n_ref == n_cand else float("inf"))
        return out
    n = min(n_ref, n_cand)
    s_ref = ref["scores"].float().sort(descending=True).values[:n]
    s_cand = cand["scores"].float().sort(descending=True).values[:n]
    out["max_score_diff"] = float((s_ref - s_cand).abs().max())
    overlap = box_iou(ref["boxes"].float(), cand["boxes"].float())
    same = ref["labels"][:, None] == cand["labels"][None, :]
    best = torch.where(same, overlap, torch.zeros_like(overlap)).max(dim=1).values
    out["matched"] = float((best >= iou).float().mean())
    out["min_iou"] = float(best.min())
    out["ok"] = bool(n_ref == n_cand and out["matched"] == 1.0
                     and out["max_score_diff"] <= score_atol)
    return out


__all__ = [
    "CAMERA_FILL_KEY",
    "EXAMPLE_CAMERA",
    "add_camera_fill_metadata",
    "onnx_camera_fill",
    "onnx_cameras",
    "OUTPUT_NAMES",
    "OnnxDetector",
    "compare_detections",
    "example_image",
    "export_onnx",
    "input_names",
    "onnx_session",
    "run_onnx",
]
