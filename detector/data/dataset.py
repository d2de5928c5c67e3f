"""A torch ``Dataset`` over any canonical dataset (prepared PASCAL RAW or synthetic).

Each item is ``(image, target, camera)``:

- ``image``: float32 ``C x H x W``, normalised ``(value - black_level) / (white_level -
  black_level)`` and clipped to [0, 1] (``clip=False`` keeps values below black / above
  white). ``mosaic``: ``1 x H x W`` RGGB mosaic (the paper's input); ``packed``:
  ``4 x H/2 x W/2`` planes R, G1, G2, B (:func:`detector.data.bayer.pack_rggb`); ``rgb``:
  ``3 x H x W`` from ``rgb/ID.png`` divided by 255.
- ``target`` (torchvision detection format): ``boxes`` float32 ``[N, 4]`` ``x1, y1, x2, y2``
  in the returned image's own pixel coordinates (continuous, exclusive right/bottom edges;
  halved for ``packed``), ``labels`` int64 ``[N]`` (1 car, 2 person, 3 bicycle),
  ``image_id`` int64 scalar (position of the id in ``manifest.json``'s ``ids``, from 1, as in
  ``coco.json``), ``area`` float32 ``[N]``, ``iscrowd`` int64 ``[N]`` (1 for VOC difficult).
- ``camera``: float32 ``[4]`` physical settings ``iso, exposure_time_s, f_number,
  focal_length_mm`` (not normalised; see :class:`detector.data.camera.CameraStats`).

All meta files are read and checked when the dataset is built, so a bad dataset fails
early with one sentence naming the file; images are read per item.

A transform with ``takes_sample = True`` (the copy-paste / re-exposure pipeline of
:mod:`detector.data.recipe`) gets the whole item as a :class:`detector.data.sample.
ItemSample` (camera settings, NoiseProfile, level span, instance mask when it
``needs_masks``) and the dataset itself (to load the other image of a copy-paste); the
camera vector it returns is the item's ``camera``.
"""

from __future__ import annotations

import bisect
import os
from pathlib import Path
from typing import Callable, Literal, Mapping, Sequence

import numpy as np
import torch
from torch.utils.data import ConcatDataset, Dataset

from rawsight_format.camera import CAMERA_KEYS, is_camera_value, parse_camera_value
from rawsight_format.folder import read_item_meta
from rawsight_format.manifest import read_id_list, read_manifest
from rawsight_format.rawmeta import (
    MAX_RAW_PIXELS,
    RawFileError,
    describe_exception,
    read_with_libraw,
)
from rawsight_format.schema import CATEGORY_IDS, check_id
from rawsight_format.voc import VocAnnotation, read_voc

from ..errors import InputError
from .bayer import pack_rggb
from .camera import FillPolicy, camera_vector

Representation = Literal["mosaic", "packed", "rgb"]
REPRESENTATIONS: tuple[str, ...] = ("mosaic", "packed", "rgb")

def _check_stored_shape(shape: Sequence[int], expect: tuple[int, int] | None,
                        where: str) -> None:
    """Refuse a stored mosaic whose header claims another or an absurd shape, before its
    data are read (a corrupt header may claim 100000 x 100000)."""
    shape = tuple(int(v) for v in shape)
    if len(shape) != 2:
        raise InputError(f"{where}: raw data has shape {shape}, expected H x W")
    if expect is not None and shape != tuple(expect):
        raise InputError(f"{where}: raw data is {shape[0]} x {shape[1]}, but its meta file "
                         f"says {expect[0]} x {expect[1]}")
    if shape[0] * shape[1] > MAX_RAW_PIXELS:
        raise InputError(f"{where}: raw data claims {shape[0]} x {shape[1]} sites, more than "
                         f"{MAX_RAW_PIXELS / 1e6:.0f} megapixels; not read")


def _npy_header(path: Path, where: str) -> tuple[tuple[int, ...], np.dtype]:
    """Shape and dtype from a ``.npy`` header, without reading the data."""
    from numpy.lib import format as npy_format

    try:
        with open(path, "rb") as fh:
            version = npy_format.read_magic(fh)
            read = (npy_format.read_array_header_1_0 if version == (1, 0)
                    else npy_format.read_array_header_2_0)
            shape, _, dtype = read(fh)
    except FileNotFoundError:
        raise InputError(f"{where}: no such raw file") from None
    except Exception as exc:  # noqa: BLE001 - numpy on a corrupt header: many kinds
        raise InputError(f"{where}: not a readable .npy array "
                         f"({describe_exception(exc)})") from None
    return tuple(shape), dtype


def _read_npy(path: Path, expect: tuple[int, int] | None, where: str) -> np.ndarray:
    shape, dtype = _npy_header(path, where)
    if not (np.issubdtype(dtype, np.floating) or np.issubdtype(dtype, np.integer)):
        raise InputError(f"{where}: raw array has dtype {dtype}, expected numbers")
    _check_stored_shape(shape, expect, where)
    try:
        # memory-mapped: a file shorter than its header claims fails here, unread
        return np.array(np.load(path, mmap_mode="r", allow_pickle=False))
    except Exception as exc:  # noqa: BLE001 - numpy on corrupt data, an I/O error, ...
        raise InputError(f"{where}: not a readable .npy array "
                         f"({describe_exception(exc)})") from None


def read_raw_array(path: Path, where: str | None = None,
                   expect: tuple[int, int] | None = None) -> np.ndarray:
    """The stored mosaic of one item: ``raw/ID.npy`` (float) or ``raw/ID.dng`` (uint16).

    ``expect``: the ``(H, W)`` the meta file gives; a file claiming another shape (or more
    than :data:`rawsight_format.rawmeta.MAX_RAW_PIXELS`) is refused before its data are read. Any
    failure is an :class:`InputError` naming the file.
    """
    where = where or str(path)
    if path.suffix.lower() == ".npy":
        return _read_npy(path, expect, where)
    if not path.is_file():
        raise InputError(f"{where}: no such raw file")
    arr = _read_plain_cfa_dng(path, where, expect)
    if arr is not None:
        return arr
    try:
        arr, _ = read_with_libraw(str(path), lambda raw: raw.raw_image_visible.copy())
    except RawFileError as exc:
        raise InputError(f"{where}: {exc.problem}") from None
    _check_stored_shape(arr.shape, expect, where)
    return arr


_RGGB_CFA_TAG = bytes([0, 1, 1, 2])


def _read_plain_cfa_dng(path: Path, where: str,
                        expect: tuple[int, int] | None = None) -> np.ndarray | None:
    """The mosaic of a DNG whose first IFD is the whole CFA image (what ``synth`` writes).

    Read with tifffile: faster than LibRaw for small files, and free of LibRaw's OpenMP,
    which is not safe in forked DataLoader workers. ``None`` for any other DNG layout
    (raw data in a sub-IFD, an ActiveArea), which then goes through LibRaw.
    """
    import logging

    import tifffile

    logging.getLogger("tifffile").setLevel(logging.CRITICAL)  # logs every odd tag it meets
    try:
        with tifffile.TiffFile(path) as tf:
            page = tf.pages[0]
            if int(page.photometric) != 32803 or 50829 in page.tags or page.ndim != 2:
                return None
            cfa = page.tags.get(33422)
            if cfa is not None and bytes(cfa.value) != _RGGB_CFA_TAG:
                letters = "".join("RGB"[b] if b < 3 else "?" for b in bytes(cfa.value)[:4])
                raise InputError(f"{where}: the stored mosaic is {letters}; canonical mosaics "
                                 "are RGGB")
            _check_stored_shape(page.shape, expect, where)
            return page.asarray()
    except InputError:
        raise
    except Exception as exc:  # noqa: BLE001 - tifffile / numpy on a corrupt file: many kinds
        raise InputError(f"{where}: not a readable DNG ({describe_exception(exc)})") from None


def _takes_rng(fn: Callable) -> bool:
    """Whether ``fn`` accepts the ``rng`` and ``representation`` keywords."""
    import inspect

    try:
        params = inspect.signature(fn).parameters.values()
    except (TypeError, ValueError):
        return False
    names = {p.name for p in params}
    return any(p.kind is p.VAR_KEYWORD for p in params) or {"rng", "representation"} <= names


class RawDetectionDataset(Dataset):
    """Canonical dataset folder -> ``(image, target, camera)`` items (see module doc).

    Args:
        root: the dataset folder (holds ``manifest.json``).
        representation: ``"mosaic"``, ``"packed"`` or ``"rgb"``.
        split: name of ``splits/NAME.txt``; ``None`` with ``ids=None`` means all items.
        ids: explicit item ids (take precedence over ``split``); each must be in the manifest.
        transforms: ``f(image, target, *, rng, representation) -> (image, target)``, e.g.
            :mod:`detector.data.augment`; ``rng`` is a numpy Generator seeded from
            ``(seed, epoch, index)`` so an item's augmentation does not depend on workers.
            A callable without those keywords is called as ``f(image, target)``.
        fill_policy: ``"error"``: a missing / non-finite / non-positive camera setting is an
            :class:`InputError`; ``"median"``: replaced by the median of that setting over
            the selected items (or by ``camera_fill`` where given).
        camera_fill: explicit fill values per camera key (e.g. the training split's medians
            saved with a model), used with ``fill_policy="median"``.
        camera_given: values that replace the files' for every item (``--camera``); where
            each item's values came from is in :attr:`camera_sources`.
        clip: clip the normalised image to [0, 1].
        seed: base seed of the per-item augmentation generators.
        skip_bad_items: leave out the items whose meta file is unreadable or invalid, and
            keep one sentence per such file in ``problems``, instead of raising on the first
            (for readers that report and go on, such as ``detector stats``).
    """

    def __init__(self, root: str | os.PathLike, representation: Representation = "mosaic",
                 split: str | None = None, ids: Sequence[str] | None = None,
                 transforms: Callable | None = None, fill_policy: FillPolicy = "error", *,
                 camera_fill: Mapping[str, float] | None = None,
                 camera_given: Mapping[str, float] | None = None, clip: bool = True,
                 seed: int = 0, skip_bad_items: bool = False) -> None:
        if representation not in REPRESENTATIONS:
            raise InputError(f"unknown representation {representation!r}; choose one of "
                             f"{', '.join(REPRESENTATIONS)}")
        if fill_policy not in ("error", "median"):
            raise InputError(f"unknown camera fill policy {fill_policy!r}; choose 'error' or "
                             "'median'")
        self.root = Path(root)
        self.representation: str = representation
        self.transforms = transforms
        self._transforms_take_rng = _takes_rng(transforms) if transforms is not None else False
        self.fill_policy = fill_policy
        self.clip = bool(clip)
        self.seed = int(seed)
        self.epoch = 0
        self.manifest = read_manifest(self.root)
        self.source: str | None = self.manifest.get("source")
        all_ids: list[str] = list(self.manifest["ids"])
        self._image_ids = {item_id: k + 1 for k, item_id in enumerate(all_ids)}
        self.split = split
        if ids is not None:
            chosen = [check_id(i, f"{self.root}: ids") for i in ids]
            where = f"{self.root}: ids"
        elif split is not None:
            check_id(split, f"{self.root}: split name")
            path = self.root / "splits" / f"{split}.txt"
            if not path.is_file():
                have = sorted(p.stem for p in (self.root / "splits").glob("*.txt")) \
                    if (self.root / "splits").is_dir() else []
                raise InputError(f"{path}: no such split file (splits here: "
                                 f"{', '.join(have) or 'none'})")
            chosen = read_id_list(path)
            where = str(path)
        else:
            chosen, where = all_ids, str(self.root / "manifest.json")
        unknown = [i for i in chosen if i not in self._image_ids]
        if unknown:
            raise InputError(f"{where}: {len(unknown)} ids are not in {self.root / 'manifest.json'} "
                             f"(first: {unknown[0]!r})")
        if len(set(chosen)) != len(chosen):
            raise InputError(f"{where}: ids are listed more than once")
        self.problems: list[str] = []
        self.ids, self._metas = self._read_metas(chosen, skip_bad_items)
        self.camera_given = dict(camera_given or {})
        self._cameras, self.camera_fill = self._camera_table(camera_fill)
        #: per item, ``{key: "file" | "--camera" | "fill"}``
        self.camera_sources = [self._camera_source(m) for m in self._metas]

    # -- meta ----------------------------------------------------------------------------
    def _read_metas(self, chosen: Sequence[str], skip_bad: bool) -> tuple[list[str], list[dict]]:
        ids, metas = [], []
        for item_id in chosen:
            try:
                metas.append(self._read_meta(item_id))
            except InputError as exc:
                if not skip_bad:
                    raise
                self.problems.append(str(exc))
                continue
            ids.append(item_id)
        return ids, metas

    def _read_meta(self, item_id: str) -> dict:
        m, raw_path, rgb_path = read_item_meta(self.root, item_id)  # the format's checks
        path = self.root / "meta" / f"{item_id}.json"
        where = str(path)
        if self.representation == "rgb":
            if rgb_path is None:
                raise InputError(f"{where}: no rgb_file; the 'rgb' representation needs rgb/"
                                 f"{item_id}.png for every item")
            if not rgb_path.is_file():
                raise InputError(f"{rgb_path}: no such RGB rendition; the 'rgb' representation "
                                 "needs one for every item")
        m["_raw_path"], m["_rgb_path"], m["_path"] = raw_path, rgb_path, path
        return m

    def _camera_table(self, camera_fill: Mapping[str, float] | None
                      ) -> tuple[np.ndarray, dict[str, float] | None]:
        fill = None
        if self.fill_policy == "median":
            fill = {}
            for k, key in enumerate(CAMERA_KEYS):
                if key in self.camera_given:
                    continue
                if camera_fill is not None and key in camera_fill:
                    v = camera_fill[key]
                    if not is_camera_value(v):
                        raise InputError(f"camera fill value for {key} is {v!r}; need a positive "
                                         "finite number")
                    fill[key] = parse_camera_value(v, key, "camera fill value")
                    continue
                vals = [m["camera"].get(key) for m in self._metas]
                good = [parse_camera_value(v, key) for v in vals if is_camera_value(v)]
                if len(good) < len(vals):
                    if not good:
                        raise InputError(f"{self.root}: no item has a valid {key}; the median "
                                         "fill policy has nothing to fill with")
                    fill[key] = float(np.median(good))
        table = np.stack([camera_vector({**m["camera"], **self.camera_given},
                                        where=str(m["_path"]), fill=fill)
                          for m in self._metas]) if self._metas else np.zeros((0, 4))
        return table, fill

    def _camera_source(self, meta: Mapping) -> dict[str, str]:
        return {key: "--camera" if key in self.camera_given
                else "file" if is_camera_value(meta["camera"].get(key)) else "fill"
                for key in CAMERA_KEYS}

    # -- public API ----------------------------------------------------------------------
    def __len__(self) -> int:
        return len(self.ids)

    def meta(self, i: int) -> dict:
        """``meta/ID.json`` of item ``i`` (a copy, without this reader's private keys)."""
        return {k: v for k, v in self._metas[i].items() if not k.startswith("_")}

    def camera_vectors(self) -> np.ndarray:
        """``[len, 4]`` float64 physical camera settings (fill policy applied), no images read."""
        return self._cameras.copy()

    def image_size(self, i: int) -> tuple[int, int]:
        """``(H, W)`` of item ``i``'s returned image before transforms."""
        m = self._metas[i]
        if self.representation == "packed":
            return m["height"] // 2, m["width"] // 2
        return m["height"], m["width"]

    def image_id(self, i: int) -> int:
        return self._image_ids[self.ids[i]]

    def set_epoch(self, epoch: int) -> None:
        """Change the augmentation draws (with non-persistent DataLoader workers)."""
        self.epoch = int(epoch)

    def item_rng(self, i: int) -> np.random.Generator:
        return np.random.default_rng([self.seed, self.epoch, int(i)])

    def annotation(self, i: int) -> VocAnnotation:
        """``annotations/ID.xml`` of item ``i`` (mosaic pixel coordinates), checked."""
        m = self._metas[i]
        path = self.root / "annotations" / f"{self.ids[i]}.xml"
        ann = read_voc(path)
        if (ann.width, ann.height) != (m["width"], m["height"]):
            raise InputError(f"{path}: <size> {ann.width} x {ann.height} differs from the "
                             f"mosaic's {m['width']} x {m['height']} in {m['_path']}")
        return ann

    def normalised_mosaic(self, i: int) -> np.ndarray:
        """``H x W`` float32 mosaic of item ``i`` normalised by its black and white level."""
        m = self._metas[i]
        arr = read_raw_array(m["_raw_path"], expect=(m["height"], m["width"]))
        black, white = float(m["black_level"]), float(m["white_level"])
        out = (arr.astype(np.float32) - np.float32(black)) * np.float32(1.0 / (white - black))
        if not np.isfinite(out).all():
            raise InputError(f"{m['_raw_path']}: raw data holds NaN or infinite values")
        if self.clip:
            np.clip(out, 0.0, 1.0, out=out)
        return out

    def _rgb(self, i: int) -> np.ndarray:
        from PIL import Image, UnidentifiedImageError

        m = self._metas[i]
        path = m["_rgb_path"]
        try:
            with Image.open(path) as im:
                arr = np.array(im.convert("RGB"))
        except FileNotFoundError:
            raise InputError(f"{path}: no such RGB rendition") from None
        except (OSError, UnidentifiedImageError, ValueError) as exc:
            raise InputError(f"{path}: cannot be read as an image ({exc})") from None
        if arr.shape[:2] != (m["height"], m["width"]):
            raise InputError(f"{path}: {arr.shape[1]} x {arr.shape[0]} differs from the mosaic's "
                             f"{m['width']} x {m['height']}")
        return arr

    def _image_and_target(self, i: int) -> tuple[torch.Tensor, dict]:
        """Item ``i``'s image and target before any transform (``i`` in range)."""
        ann = self.annotation(i)
        if self.representation == "rgb":
            image = torch.from_numpy(self._rgb(i)).permute(2, 0, 1).float().div_(255.0)
            scale = 1.0
        else:
            mosaic = torch.from_numpy(self.normalised_mosaic(i))
            if self.representation == "packed":
                image, scale = pack_rggb(mosaic).contiguous(), 0.5
            else:
                image, scale = mosaic.unsqueeze(0), 1.0
        n = len(ann.objects)
        boxes = torch.tensor([o.box for o in ann.objects], dtype=torch.float32).reshape(n, 4)
        target = {
            "boxes": boxes * scale if scale != 1.0 else boxes,
            "labels": torch.tensor([CATEGORY_IDS[o.name] for o in ann.objects],
                                   dtype=torch.int64),
            "image_id": torch.tensor(self.image_id(i), dtype=torch.int64),
            "iscrowd": torch.tensor([int(o.difficult) for o in ann.objects], dtype=torch.int64),
        }
        return image, target

    # -- what the physical augmentations need (issue 21; detector.data.sample) ----------
    def has_mask(self, i: int) -> bool:
        """Whether item ``i`` has an instance mask (``mask_file``) with an id per object."""
        m = self._metas[i]
        objects = m.get("objects")
        return m.get("mask_file") is not None and isinstance(objects, list) and all(
            isinstance(o, dict) and isinstance(o.get("id"), int) for o in objects)

    def noise_profile(self, i: int) -> tuple[float, ...] | None:
        """Item ``i``'s DNG NoiseProfile from ``meta["dng"]["noise_profile"]`` or None."""
        from .sample import parse_noise_profile

        m = self._metas[i]
        dng = m.get("dng") if isinstance(m.get("dng"), dict) else {}
        return parse_noise_profile(dng.get("noise_profile"), str(m["_path"]))

    def instance_mask(self, i: int) -> tuple[np.ndarray, np.ndarray] | None:
        """``(mask H x W uint16, object_ids [N] int64)`` of item ``i`` (mosaic resolution;
        ``object_ids[k]`` is the mask id of annotation object ``k``), or None without one."""
        from rawsight_format.folder import mask_path
        from rawsight_format.masks import read_mask

        if not self.has_mask(i):
            return None
        m = self._metas[i]
        path = mask_path(self.root, m, str(m["_path"]))
        mask = read_mask(path, m["width"], m["height"])
        ids = np.array([int(o["id"]) for o in m["objects"]], dtype=np.int64)
        return mask, ids

    def load_sample(self, i: int, with_mask: bool = False):
        """Item ``i`` before transforms as a :class:`detector.data.sample.ItemSample`."""
        from .sample import ItemSample

        image, target = self._image_and_target(i)
        m = self._metas[i]
        found = self.instance_mask(i) if with_mask else None
        if found is not None and len(found[1]) != len(target["boxes"]):
            raise InputError(f"{m['_path']}: {len(found[1])} objects, but "
                             f"annotations/{self.ids[i]}.xml has {len(target['boxes'])}")
        return ItemSample(index=i, image=image, target=target,
                          camera=self._cameras[i].astype(np.float64),
                          representation=self.representation,
                          noise_profile=self.noise_profile(i) if self.representation != "rgb"
                          else None,
                          level_span=float(m["white_level"]) - float(m["black_level"]),
                          clip=self.clip, mask=found[0] if found else None,
                          object_ids=found[1] if found else None)

    def __getitem__(self, i: int) -> tuple[torch.Tensor, dict, torch.Tensor]:
        if not -len(self) <= i < len(self):
            raise IndexError(f"index {i} out of range for {len(self)} items")
        i = i % len(self)
        camera_values = self._cameras[i]
        if getattr(self.transforms, "takes_sample", False):  # paste / reexpose (issue 21)
            sample = self.transforms(self.load_sample(i, self.transforms.needs_masks),
                                     rng=self.item_rng(i), items=self)
            image, target, camera_values = sample.image, sample.target, sample.camera
        else:
            image, target = self._image_and_target(i)
        if self.transforms is not None and not getattr(self.transforms, "takes_sample", False):
            if self._transforms_take_rng:
                image, target = self.transforms(image, target, rng=self.item_rng(i),
                                                representation=self.representation)
            else:  # a plain f(image, target), e.g. a torchvision transform
                image, target = self.transforms(image, target)
        b = target["boxes"]
        target["area"] = ((b[:, 2] - b[:, 0]) * (b[:, 3] - b[:, 1])).to(torch.float32)
        camera = torch.from_numpy(np.asarray(camera_values).astype(np.float32))
        return image, target, camera

    def __repr__(self) -> str:
        return (f"RawDetectionDataset({str(self.root)!r}, representation={self.representation!r}, "
                f"split={self.split!r}, {len(self)} items)")


class MixedDataset(ConcatDataset):
    """Several :class:`RawDetectionDataset` in a row, with the dataset API delegated.

    ``camera_vectors()``, ``meta(i)``, ``image_size(i)``, ``image_id(i)`` work across the
    parts; ``ids`` are ``"ROOT:ID"``; ``datasets`` are the parts, ``specs`` their specs.
    Built by :func:`detector.data.spec.build_dataset`.
    """

    def __init__(self, datasets: Sequence[RawDetectionDataset], specs: Sequence = ()) -> None:
        super().__init__(list(datasets))
        reps = {d.representation for d in self.datasets}
        if len(reps) != 1:
            raise InputError(f"a mix needs one representation, got {sorted(reps)}")
        self.specs = list(specs)
        self.representation: str = reps.pop()

    def locate(self, i: int) -> tuple[RawDetectionDataset, int]:
        """The part holding item ``i`` and the index inside it."""
        if i < 0:
            i += len(self)
        if not 0 <= i < len(self):
            raise IndexError(f"index {i} out of range for {len(self)} items")
        k = bisect.bisect_right(self.cumulative_sizes, i)
        start = self.cumulative_sizes[k - 1] if k else 0
        return self.datasets[k], i - start

    @property
    def ids(self) -> list[str]:
        return [f"{d.root}:{i}" for d in self.datasets for i in d.ids]

    def camera_vectors(self) -> np.ndarray:
        return np.concatenate([d.camera_vectors() for d in self.datasets], axis=0)

    @property
    def camera_sources(self) -> list[dict[str, str]]:
        """Per item, where each camera value came from (``file``, ``--camera``, ``fill``)."""
        return [src for d in self.datasets for src in d.camera_sources]

    def meta(self, i: int) -> dict:
        d, j = self.locate(i)
        return d.meta(j)

    def image_size(self, i: int) -> tuple[int, int]:
        d, j = self.locate(i)
        return d.image_size(j)

    def image_id(self, i: int) -> int:
        d, j = self.locate(i)
        return d.image_id(j)

    def set_epoch(self, epoch: int) -> None:
        for d in self.datasets:
            d.set_epoch(epoch)


def collate(batch: Sequence[tuple[torch.Tensor, dict, torch.Tensor]]
            ) -> tuple[list[torch.Tensor], list[dict], torch.Tensor]:
    """Batch of items -> (images list, targets list, cameras ``B x 4``)."""
    images = [b[0] for b in batch]
    targets = [b[1] for b in batch]
    cameras = torch.stack([b[2] for b in batch]) if batch else torch.zeros((0, 4))
    return images, targets, cameras
