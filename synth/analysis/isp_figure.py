"""``python -m synth.analysis.isp_figure DATASET ITEM OUT.png``: before / after crops of the ISP's
highlight handling (docs/isp-highlights.png).

Renders one item's raw DNG twice with :func:`synth.sensor.isp.render_srgb8`, the earlier order
(demosaic, then white balance and clip) and the current one (clip to the white-balanced
white before the demosaic, colour errors next to clipped sites suppressed), finds the
``crops`` windows with the most clipped sites at their edges, and writes them side by side,
enlarged ``zoom`` times (nearest neighbour, so each pixel stays visible).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..errors import InputError


def read_item_mosaic(dataset: Path, item: str) -> tuple[np.ndarray, dict]:
    """The item's raw mosaic (``H x W`` DN), its levels (rawpy) and the colour matrix and
    neutral of the sensor profile its meta file names (as ``synth generate`` rendered it)."""
    import json

    import rawpy

    from ..sensor.profiles import load_profile

    path = dataset / "raw" / f"{item}.dng"
    if not path.is_file():
        raise InputError(f"{path}: no such raw file")
    with rawpy.imread(str(path)) as raw:
        mosaic = np.asarray(raw.raw_image_visible, dtype=np.float64).copy()
        info = {"black_level": float(np.mean(raw.black_level_per_channel)),
                "white_level": float(raw.white_level),
                }
    try:
        meta = json.loads((dataset / "meta" / f"{item}.json").read_text())
        profile = load_profile(meta["sensor"]["name"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise InputError(f"{dataset}: item {item}'s meta file names no sensor profile "
                         f"({exc})") from None
    info.update(color_matrix=profile.color_matrix, as_shot_neutral=profile.as_shot_neutral)
    return mosaic, info


def item_exposure_gain(dataset: Path, item: str) -> float:
    """The rendition gain ``synth generate`` used (meta ``isp.exposure_gain``), else the
    ISO 12232 default."""
    import json

    from ..sensor.isp import sos_exposure_gain

    try:
        meta = json.loads((dataset / "meta" / f"{item}.json").read_text())
        return float(meta["isp"]["exposure_gain"])
    except (OSError, ValueError, KeyError, TypeError):
        return sos_exposure_gain()


def edge_windows(clipped: np.ndarray, size: int, count: int) -> list[tuple[int, int]]:
    """Top-left corners of ``count`` non-overlapping ``size x size`` windows holding the
    most clipped sites that border unclipped ones, with 10-70 % of their area clipped
    (ranked on a ``size / 2`` grid)."""
    from scipy.ndimage import binary_dilation

    border = clipped & binary_dilation(~clipped)
    h, w = clipped.shape
    step = size // 2
    scored = []
    for y in range(0, h - size + 1, step):
        for x in range(0, w - size + 1, step):
            share = float(clipped[y:y + size, x:x + size].mean())
            if 0.1 <= share <= 0.7:
                scored.append((int(border[y:y + size, x:x + size].sum()), y, x))
    chosen: list[tuple[int, int]] = []
    for score, y, x in sorted(scored, reverse=True):
        if score == 0 or len(chosen) == count:
            break
        if all(abs(y - cy) >= size or abs(x - cx) >= size for cy, cx in chosen):
            chosen.append((y, x))
    return chosen


def clipped_in_rendition(mosaic: np.ndarray, info: dict, exposure_gain: float) -> np.ndarray:
    """``H x W`` bool: sites whose white-balanced value reaches the rendition's white."""
    from ..sensor.isp import highlight_clip_level, normalise_raw, white_balance_cfa

    balanced = white_balance_cfa(normalise_raw(mosaic, info["black_level"], info["white_level"]),
                                 "RGGB", info["as_shot_neutral"])
    return balanced >= highlight_clip_level(info["as_shot_neutral"], exposure_gain)


def figure(dataset: str | os.PathLike, item: str, out: str | os.PathLike, *, size: int = 48,
           zoom: int = 5, crops: int = 3, exposure_gain: float | None = None) -> Path:
    """Write the before (top) / after (bottom) crops; returns ``out``."""
    from PIL import Image

    from ..sensor.isp import render_srgb8

    mosaic, info = read_item_mosaic(Path(dataset), item)
    gain = exposure_gain if exposure_gain is not None else item_exposure_gain(Path(dataset), item)
    renders = [render_srgb8(mosaic, cfa_pattern="RGGB", exposure_gain=gain,
                            clip_before_demosaic=flag, **info) for flag in (False, True)]
    windows = edge_windows(clipped_in_rendition(mosaic, info, gain), size, crops)
    if not windows:
        raise InputError(f"{dataset}: item {item} has no clipped sites")
    gap = 4
    rows = [np.concatenate([np.pad(r[y:y + size, x:x + size], ((0, 0), (0, gap), (0, 0)),
                                   constant_values=255) for y, x in windows], axis=1)
            for r in renders]
    grid = np.concatenate([rows[0], np.full((gap, rows[0].shape[1], 3), 255, np.uint8), rows[1]])
    image = Image.fromarray(grid).resize((grid.shape[1] * zoom, grid.shape[0] * zoom),
                                         Image.NEAREST)
    out = Path(out)
    from rawsight_format.atomic import atomic_path

    with atomic_path(out, suffix=".tmp.png") as tmp:
        image.save(tmp, format="PNG")
    return out


def main(argv: Sequence[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("dataset", type=Path)
    ap.add_argument("item")
    ap.add_argument("out", type=Path)
    ap.add_argument("--size", type=int, default=48, help="crop side in pixels")
    ap.add_argument("--crops", type=int, default=3)
    args = ap.parse_args(argv)
    path = figure(args.dataset, args.item, args.out, size=args.size, crops=args.crops)
    print(f"wrote {path} (top: before, bottom: after)")
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
