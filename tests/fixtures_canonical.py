"""Builders of small test datasets (importable by any test: ``from fixtures_canonical import ...``).

- :func:`make_canonical_dataset`: a tiny canonical dataset (docs/dataset-format.md) as
  ``synth generate`` or ``detector prepare`` would write it, through the same writer
  (:class:`rawsight_format.folder.DatasetFolder`): raw (DNG uint16 with black level, or
  float32 ``.npy`` above black), rgb PNG, VOC XML, meta JSON, coco.json, manifest.json,
  splits. Objects are bright rectangles at even coordinates, so boxes can be
  checked against the pixels.
- :func:`make_pascalraw_tree`: a PASCAL-RAW-shaped tree: DNG files (RGGB, full 4012 x 6034)
  named ``original/raw/ID.nef`` standing in for NEFs, VOC XML in ``annotations/``, JPGs in
  ``original/jpg/``, ``ImageSets/Main`` lists.
"""

from __future__ import annotations

import shutil
from dataclasses import dataclass, field
from pathlib import Path
from typing import Sequence

import numpy as np

from detector.data.bayer import pack_rggb
from rawsight_format.folder import DatasetFolder, npy_bytes, png_bytes
from rawsight_format.manifest import write_id_list
from rawsight_format.schema import CATEGORIES
from rawsight_format.voc import VocAnnotation, VocObject
from synth.sensor.dng import write_dng

ISOS = (100, 200, 400, 800, 1600, 3200)
EXPOSURES = (1 / 1000, 1 / 250, 1 / 60, 1 / 15)
F_NUMBERS = (2.8, 4.0, 5.6, 8.0)
FOCALS = (18.0, 35.0, 55.0)


def _rgb_from_mosaic(mosaic: np.ndarray, black: float, white: float) -> np.ndarray:
    """Crude rendition for tests: per-cell colour, nearest up-sampled, 8 bit."""
    p = (pack_rggb(mosaic.astype(np.float64)) - black) / (white - black)
    rgb = np.stack([p[0], (p[1] + p[2]) / 2, p[3]], axis=-1)
    rgb = np.repeat(np.repeat(rgb, 2, axis=0), 2, axis=1)
    return (np.clip(rgb, 0, 1) * 255 + 0.5).astype(np.uint8)


def make_canonical_dataset(root: str | Path, n: int = 4, size: tuple[int, int] = (40, 60), *,
                           source: str = "synth", raw_format: str = "dng",
                           with_rgb: bool = True, seed: int = 0,
                           black_level: int = 64, white_level: int = 4095,
                           ids: Sequence[str] | None = None,
                           max_objects: int = 3) -> Path:
    """Write a canonical dataset of ``n`` items of ``size = (H, W)`` to ``root``.

    ``raw_format``: ``"dng"`` (uint16 with ``black_level``) or ``"npy"`` (float32 above
    black, meta black_level 0, white_level = white - black). Splits: ``train`` (the first
    ``n - n // 4`` ids) and ``test`` (the rest). Deterministic in ``seed``.
    """
    root = Path(root)
    H, W = size
    assert H % 2 == 0 and W % 2 == 0 and H >= 8 and W >= 8
    rng = np.random.default_rng(seed)
    ids = list(ids) if ids is not None else [f"{k:06d}" for k in range(n)]
    if raw_format not in ("dng", "npy"):
        raise ValueError(raw_format)
    folder = DatasetFolder(root, raw_suffix=f".{raw_format}")
    for k, item_id in enumerate(ids):
        mosaic = rng.normal(black_level + 200, 20, (H, W))
        objects = []
        for j in range(int(rng.integers(1 if k % 3 else 0, max_objects + 1))):
            bw = 2 * int(rng.integers(2, max(3, W // 6)))
            bh = 2 * int(rng.integers(2, max(3, H // 6)))
            x1 = 2 * int(rng.integers(0, (W - bw) // 2 + 1))
            y1 = 2 * int(rng.integers(0, (H - bh) // 2 + 1))
            label = int(rng.integers(1, 4))
            mosaic[y1:y1 + bh, x1:x1 + bw] = black_level + 500 + 900 * label
            objects.append(VocObject(CATEGORIES[label], (float(x1), float(y1), float(x1 + bw),
                                                         float(y1 + bh)),
                                     difficult=bool(j == 1), truncated=False,
                                     occluded=bool(j == 2), pose="Unspecified"))
        mosaic = np.clip(np.round(mosaic), 0, white_level).astype(np.uint16)
        camera = {"iso": float(ISOS[k % len(ISOS)]),
                  "exposure_time_s": EXPOSURES[int(rng.integers(len(EXPOSURES)))],
                  "f_number": F_NUMBERS[int(rng.integers(len(F_NUMBERS)))],
                  "focal_length_mm": FOCALS[int(rng.integers(len(FOCALS)))]}
        if raw_format == "dng":
            def raw(path, mosaic=mosaic, camera=camera):
                write_dng(path, mosaic, black_level=black_level, white_level=white_level,
                          make="rawsight", model="test", **camera)
            meta_black, meta_white = float(black_level), float(white_level)
        else:
            raw = npy_bytes(mosaic.astype(np.float32) - np.float32(black_level))
            meta_black, meta_white = 0.0, float(white_level - black_level)
        rgb_png = (png_bytes(_rgb_from_mosaic(mosaic, black_level, white_level))
                   if with_rgb else None)
        folder.commit_item(
            item_id, raw=raw, rgb_png=rgb_png,
            annotation=VocAnnotation(f"{item_id}.png", W, H, 3, objects, folder=source),
            meta={"source": source, "width": W, "height": H, "cfa_pattern": "RGGB",
                  "black_level": meta_black, "white_level": meta_white, "camera": camera,
                  "seed": seed * 1000 + k, "software": {"rawsight": "test"}})
    n_train = len(ids) - len(ids) // 4
    folder.finalize(ids, config={"fixture": True, "size": [H, W]}, seed=seed, source=source,
                    splits={"train": ids[:n_train], "test": ids[n_train:]}, version="test")
    return root


@dataclass
class FakeNef:
    """One raw file written by :func:`make_pascalraw_tree`."""

    id: str
    path: Path
    mosaic: np.ndarray
    camera: dict
    black_level: int
    white_level: int
    cfa_pattern: str = "RGGB"
    xml: Path | None = None
    jpg: Path | None = None


@dataclass
class FakeTree:
    root: Path
    nefs: list[FakeNef] = field(default_factory=list)


def make_pascalraw_tree(root: str | Path, annotations: Sequence[Path], *,
                        shape: tuple[int, int] = (4012, 6034), seed: int = 0,
                        black_levels: Sequence[int] = (0,), white_level: int = 4095,
                        jpg_size: tuple[int, int] | None = (600, 400),
                        imagesets: bool = True) -> FakeTree:
    """A PASCAL-RAW-shaped tree with one stand-in NEF (a DNG) per annotation file.

    ``annotations``: VOC files copied to ``root/annotations``; each gets
    ``root/original/raw/ID.nef`` (RGGB DNG of ``shape``, 12-bit, black level cycling over
    ``black_levels``) and, when ``jpg_size`` (W, H) is given, ``root/original/jpg/ID.jpg``.
    ``ImageSets/Main/train.txt`` / ``val.txt`` split the ids in halves.
    """
    root = Path(root)
    rng = np.random.default_rng(seed)
    tree = FakeTree(root)
    (root / "annotations").mkdir(parents=True, exist_ok=True)
    for k, src in enumerate(annotations):
        item_id = Path(src).stem
        xml = root / "annotations" / f"{item_id}.xml"
        shutil.copyfile(src, xml)
        black = int(black_levels[k % len(black_levels)])
        mosaic = rng.integers(black, white_level + 1, shape, dtype=np.uint16)
        camera = {"iso": float(ISOS[k % len(ISOS)]), "exposure_time_s": EXPOSURES[k % 4],
                  "f_number": F_NUMBERS[k % 4], "focal_length_mm": FOCALS[k % 3]}
        path = write_dng(root / "original" / "raw" / f"{item_id}.nef", mosaic,
                         black_level=black, white_level=white_level, make="NIKON CORPORATION",
                         model="NIKON D3200", **camera)
        jpg = None
        if jpg_size is not None:
            from PIL import Image

            jpg = root / "original" / "jpg" / f"{item_id}.jpg"
            jpg.parent.mkdir(parents=True, exist_ok=True)
            w, h = jpg_size
            img = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
            Image.fromarray(img).save(jpg, quality=90)
        tree.nefs.append(FakeNef(item_id, path, mosaic, camera, black, white_level, "RGGB",
                                 xml, jpg))
    if imagesets:
        ids = [n.id for n in tree.nefs]
        half = len(ids) // 2
        write_id_list(root / "ImageSets" / "Main" / "train.txt", ids[:half])
        write_id_list(root / "ImageSets" / "Main" / "val.txt", ids[half:])
    return tree


#: The NoiseProfile of :func:`make_masked_dataset`'s items (S, O per R, G, B; normalised).
MASKED_NOISE_PROFILE = (2.0e-4, 1.0e-6, 1.5e-4, 8.0e-7, 2.5e-4, 1.2e-6)


def make_masked_dataset(root: str | Path, n: int = 4, size: tuple[int, int] = (48, 64), *,
                        seed: int = 0, with_masks: bool = True,
                        noise_profile: Sequence[float] | None = MASKED_NOISE_PROFILE) -> Path:
    """A format-2 dataset written by ``synth``'s :class:`synth.dataset.DatasetWriter`, with
    instance masks (``instances=``) and a DNG noise profile in ``meta["dng"]``.

    Each item holds 2-3 rectangles with ids 1, 2, 3 whose photosites sit at a level of their
    own (rectangle ``k`` of item ``j``: ``0.2 + 0.15 k + 0.02 j`` of the range) over a dim
    background (0.05); the later rectangle covers the earlier where they overlap, and each
    box is the bounding box of its visible mask pixels. Camera settings differ per item.
    """
    from synth.dataset.writer import DatasetWriter

    root = Path(root)
    H, W = size
    rng = np.random.default_rng(seed)
    black, white = 64, 4095
    span = white - black
    writer = DatasetWriter(root)
    ids = [f"{k:06d}" for k in range(n)]
    for j, item_id in enumerate(ids):
        level = np.full((H, W), 0.05)
        inst = np.zeros((H, W), np.uint16)
        for k in range(1, 2 + j % 2 + 1):
            bh, bw = 2 * int(rng.integers(3, H // 5)), 2 * int(rng.integers(3, W // 5))
            y, x = 2 * int(rng.integers(0, (H - bh) // 2)), 2 * int(rng.integers(0, (W - bw) // 2))
            level[y:y + bh, x:x + bw] = 0.2 + 0.15 * k + 0.02 * j
            inst[y:y + bh, x:x + bw] = k
        objects = []
        for k in np.unique(inst[inst > 0]).tolist():
            ys, xs = np.nonzero(inst == k)
            objects.append({"id": int(k), "class": CATEGORIES[1 + (k + j) % 3],
                            "box": [int(xs.min()), int(ys.min()), int(xs.max()) + 1,
                                    int(ys.max()) + 1],
                            "visible_pixels": int(len(xs)), "difficult": False})
        mosaic = np.round(black + span * level).astype(np.uint16)
        camera = {"iso": float(ISOS[j % len(ISOS)]), "exposure_time_s": EXPOSURES[j % 4],
                  "f_number": F_NUMBERS[(j + 1) % 4], "focal_length_mm": 35.0}
        meta = {"seed": seed * 1000 + j, "software": {"rawsight": "test"}}
        if noise_profile is not None:
            meta["dng"] = {"noise_profile": [float(v) for v in noise_profile]}
        writer.write_item(item_id, mosaic=mosaic, cfa_pattern="RGGB", black_level=black,
                          white_level=white, camera=camera, objects=objects, meta=meta,
                          rgb=_rgb_from_mosaic(mosaic, black, white),
                          instances=inst if with_masks else None)
    n_train = n - n // 4
    writer.finalize(ids, config={"fixture": "masked", "size": [H, W]}, seed=seed,
                    source="synth", splits={"train": ids[:n_train], "test": ids[n_train:]},
                    version="test")
    return root
