"""Reading camera raw files (NEF, DNG, CR2, ...) as float mosaics, and the paper's 10x
down-sampling of a raw file: the one path both ``detector prepare`` and ``detector
predict`` use, so a model sees the same numbers at training and at inference.

Decoding is LibRaw's (rawpy); the camera settings come from :mod:`rawsight_format.rawmeta`.
Raw data stays in sensor orientation (LibRaw's ``raw_image_visible``), never EXIF-rotated.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence, TypeVar

import numpy as np

from rawsight_format.rawmeta import (
    RawFileError,
    RawMetadata,
    cfa_pattern_string,
    metadata_of_open_file,
    read_with_libraw,
)

from ..errors import InputError
from .bayer import PAPER_CROP, PATTERNS, downsample_bayer, fit_crop, rggb_crop

T = TypeVar("T")


@dataclass
class RawImage:
    """A decoded raw mosaic.

    ``mosaic`` is ``H x W`` float32 in DN *above black* (each site's black level
    subtracted), so 0 is black and ``white_level`` is saturation. ``cfa_pattern`` is
    the colour layout of ``mosaic`` (``"RGGB"`` after :func:`downsample_raw_file`).
    """

    path: str
    mosaic: np.ndarray
    cfa_pattern: str
    white_level: float
    black_level: float                     #: of the file, mean over the four sites (DN)
    black_level_per_site: tuple[float, float, float, float]  #: sites (0,0) (0,1) (1,0) (1,1)
    file_white_level: float                #: of the file (DN, black included)
    camera: dict[str, float | None] = field(default_factory=dict)
    make: str | None = None
    model: str | None = None
    source_shape: tuple[int, int] | None = None  #: H x W of the file's visible raw area
    factor: int | None = None              #: down-sampling factor, None if not down-sampled
    crop: tuple[int, int, int, int] | None = None  #: crop applied (top, bottom, left, right)
    source_cfa_pattern: str | None = None  #: CFA pattern of the file's visible raw area
    libraw_messages: str | None = None     #: what LibRaw printed while decoding, summarised

    def normalised(self) -> np.ndarray:
        """The mosaic divided by the white level: 0 = black, 1 = saturation."""
        return self.mosaic / np.float32(self.white_level)


def _libraw(path: str, read: Callable[[Any], T]) -> tuple[T, str | None]:
    """:func:`rawsight_format.rawmeta.read_with_libraw`, its failures as :class:`InputError`."""
    if not os.path.exists(path):
        raise InputError(f"{path}: no such file")
    if os.path.isdir(path):
        raise InputError(f"{path}: is a folder, not a raw file")
    try:
        return read_with_libraw(path, read)
    except RawFileError as exc:
        raise InputError(str(exc)) from None


@dataclass
class _Decoded:
    """What :func:`_decode` takes from LibRaw while the file is open."""

    mosaic: np.ndarray          # float32: the visible area, or its down-sample
    pattern: str                # CFA pattern of the visible area's site (0, 0)
    site_black: tuple[float, float, float, float]
    white: float
    shape: tuple[int, int]      # H x W of the visible area
    meta: RawMetadata           # camera settings, make, model (read while the file is open)
    crop: tuple[int, int, int, int] | None = None


def _decode(path: str, raw, factor: int | None = None,
            crop: Sequence[int] = PAPER_CROP, fit_to_sensor: bool = False) -> _Decoded:
    """The visible mosaic of an opened file as float32 (down-sampled with ``factor``).

    Raises :class:`RawFileError` for a file that is not a usable Bayer raw; LibRaw's own
    failures are turned into one by :func:`rawsight_format.rawmeta.read_with_libraw`.
    """
    pattern_shape = np.asarray(raw.raw_pattern).shape
    if raw.num_colors != 3 or pattern_shape != (2, 2):
        raise RawFileError(path, f"not a 2 x 2 Bayer sensor (LibRaw reports {raw.num_colors} "
                                 f"colours, a {pattern_shape} pattern)")
    img = raw.raw_image_visible
    if img is None or img.ndim != 2 or img.shape[0] < 2 or img.shape[1] < 2:
        raise RawFileError(path, "LibRaw returned no raw image data")
    # colour indices of the visible area's first 2 x 2 sites (raw_color takes full-raw
    # coordinates; raw_colors_visible would build a whole-image array for 4 numbers)
    top, left = int(raw.sizes.top_margin), int(raw.sizes.left_margin)
    colors = np.array([[raw.raw_color(top + r, left + c) for c in (0, 1)] for r in (0, 1)])
    pattern = cfa_pattern_string(colors, raw.color_desc)
    if pattern not in PATTERNS:
        raise RawFileError(path, f"CFA pattern {pattern!r} is not one of {', '.join(PATTERNS)}")
    blacks = list(raw.black_level_per_channel)
    site_black = tuple(float(blacks[int(c)]) if 0 <= int(c) < len(blacks) else 0.0
                       for c in colors.reshape(-1))
    white = float(raw.white_level)
    if not (math.isfinite(white) and white > max(site_black)):
        raise RawFileError(path, f"white level {white:g} is not above the black level "
                                 f"{max(site_black):g}")
    shape = (int(img.shape[0]), int(img.shape[1]))
    meta = metadata_of_open_file(path, raw)
    if factor is None:
        return _Decoded(img.astype(np.float32), pattern, site_black, white, shape, meta)
    try:
        if fit_to_sensor:
            crop = fit_crop(shape, factor, crop, pattern)
        eff_crop = rggb_crop(pattern, crop)
        out = downsample_bayer(img, pattern, factor, crop)
    except ValueError as exc:
        raise RawFileError(path, str(exc)) from None
    return _Decoded(out, pattern, site_black, white, shape, meta, eff_crop)


def read_raw_mosaic(path: str | os.PathLike) -> RawImage:
    """Decode a raw file to a float32 ``H x W`` mosaic above black, in sensor orientation.

    The mosaic keeps the camera's own CFA pattern (``cfa_pattern``); each site's black
    level (LibRaw's ``black_level_per_channel``) is subtracted, and ``white_level`` is the
    file's white level minus the mean black level. Raises :class:`InputError` naming the
    file when LibRaw cannot open or decode it (of any kind: :mod:`rawsight_format.rawmeta`);
    ``libraw_messages`` summarises what LibRaw printed.
    """
    path = os.fspath(path)
    dec, messages = _libraw(path, lambda raw: _decode(path, raw))
    mosaic = dec.mosaic
    for k, b in enumerate(dec.site_black):
        if b:
            mosaic[k // 2::2, k % 2::2] -= np.float32(b)
    black = float(np.mean(dec.site_black))
    return RawImage(path=path, mosaic=mosaic, cfa_pattern=dec.pattern,
                    white_level=dec.white - black, black_level=black,
                    black_level_per_site=dec.site_black, file_white_level=dec.white,
                    camera=dec.meta.camera(), make=dec.meta.make, model=dec.meta.model,
                    source_shape=dec.shape, source_cfa_pattern=dec.pattern,
                    libraw_messages=messages)


def downsample_raw_file(path: str | os.PathLike, factor: int = 10,
                        crop: Sequence[int] = PAPER_CROP, *,
                        fit_to_sensor: bool = False) -> RawImage:
    """The paper's Bayer-preserving down-sampling of a raw file: an RGGB mosaic above black.

    Reads the file's CFA pattern and shifts ``crop`` (given in RGGB terms, rows dropped at
    top, bottom, columns at left, right) by one row/column where needed so the output
    starts on red (:func:`detector.data.bayer.rggb_crop`); then
    :func:`detector.data.bayer.downsample_bayer`. Black levels are subtracted per colour
    after averaging (exact: every output site averages one colour, G sites equal numbers of
    both greens). A PASCAL RAW NEF (4012 x 6034) becomes 400 x 600. A mosaic with no
    margin that needs the shift loses its first and last row / column
    (:func:`~detector.data.bayer.rggb_crop`). ``fit_to_sensor``: replace a ``crop`` that
    does not fit the file by a centred one that does (:func:`~detector.data.bayer.fit_crop`).

    Returns a :class:`RawImage` with ``cfa_pattern == "RGGB"``, ``factor`` and the
    effective ``crop``. Raises :class:`InputError` naming the file for an undecodable file
    or a crop/factor that does not fit it.
    """
    path = os.fspath(path)
    dec, messages = _libraw(path, lambda raw: _decode(path, raw, factor, crop, fit_to_sensor))
    pattern, site_black, white, out = dec.pattern, dec.site_black, dec.white, dec.mosaic
    # Black of each output colour: sites of the source pattern with that colour.
    by_colour: dict[str, list[float]] = {"R": [], "G": [], "B": []}
    for letter, b in zip(pattern, site_black):
        by_colour[letter].append(b)
    b_r, b_g, b_b = (float(np.mean(by_colour[c])) for c in "RGB")
    if b_r:
        out[0::2, 0::2] -= np.float32(b_r)
    if b_g:
        out[0::2, 1::2] -= np.float32(b_g)
        out[1::2, 0::2] -= np.float32(b_g)
    if b_b:
        out[1::2, 1::2] -= np.float32(b_b)
    black = float(np.mean(site_black))
    return RawImage(path=path, mosaic=out, cfa_pattern="RGGB", white_level=white - black,
                    black_level=black, black_level_per_site=site_black, file_white_level=white,
                    camera=dec.meta.camera(), make=dec.meta.make, model=dec.meta.model,
                    source_shape=dec.shape, factor=int(factor), crop=dec.crop,
                    source_cfa_pattern=pattern, libraw_messages=messages)


__all__ = ["RawImage", "downsample_raw_file", "read_raw_mosaic"]
