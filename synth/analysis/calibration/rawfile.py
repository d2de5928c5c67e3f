"""One raw file as normalised CFA planes: :func:`read_raw_image` (rawpy/LibRaw and EXIF).

``x = (v - black) / (white - black)``: the value as a fraction of the white level, the
DNG NoiseProfile's convention. Planes are split by the 2 x 2 CFA phase: ``planes[c]`` is
the list of ``h/2 x w/2`` float64 arrays of channel ``c`` (R, G, B; green has two).
Canonical datasets' ``.npy`` mosaics (float32, black subtracted, RGGB) are read too, with
black and white levels from their meta file.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from rawsight_format.camera import CAMERA_KEYS

from ...errors import InputError
from ...sensor.profiles import CFA_PATTERNS, CHANNEL_INDEX

CHANNELS = "RGB"
#: More raw values than this share above the white level means corrupt image data.
MAX_ABOVE_WHITE = 0.001


@dataclass
class RawImage:
    """A raw mosaic and what the noise analysis needs about it.

    ``mosaic``: ``H x W`` float64 stored values (black level included); ``black_level`` and
    ``white_level`` in the same units; ``camera``: ISO, exposure time (s), F-number, focal
    length (mm), ``None`` where the file does not say. ``photosites``: photosites each stored
    value averages, R, G, B (1: a camera's own raw file); ``photosite_span``: white minus
    black of one photosite in ADC units (``None``: ``span``, one photosite per value);
    ``scene_key``: frames with the same key show the same static scene (synth: one render),
    ``None`` when unknown. :func:`synth.analysis.calibration.frames.apply_synth_meta` fills
    the last three from a synth dataset's meta file.
    """

    path: str
    mosaic: np.ndarray
    cfa_pattern: str
    black_level: float
    white_level: float
    camera: dict[str, float | None] = field(default_factory=dict)
    make: str | None = None
    model: str | None = None
    color_matrix: list[float] | None = None
    photosites: tuple[int, int, int] = (1, 1, 1)
    photosite_span: float | None = None
    scene_key: str | None = None

    @property
    def span(self) -> float:
        return float(self.white_level - self.black_level)

    @property
    def photosite_step(self) -> float:
        """One ADC unit of one photosite, normalised (``1 / span`` for one photosite a value)."""
        return 1.0 / (self.photosite_span or self.span)

    def normalised(self) -> np.ndarray:
        """``H x W`` ``(v - black) / (white - black)``."""
        return (self.mosaic - self.black_level) / self.span

    def planes(self) -> dict[int, list[np.ndarray]]:
        """Channel index (0 R, 1 G, 2 B) -> its CFA planes, normalised, even sides."""
        x = self.normalised()
        h, w = (x.shape[0] // 4) * 2, (x.shape[1] // 4) * 2
        out: dict[int, list[np.ndarray]] = {0: [], 1: [], 2: []}
        for k, letter in enumerate(self.cfa_pattern):
            dy, dx = divmod(k, 2)
            out[CHANNEL_INDEX[letter]].append(x[dy:dy + 2 * h:2, dx:dx + 2 * w:2][:h, :w])
        return out


def _positive(value: Any) -> float | None:
    try:
        v = float(value)
    except (TypeError, ValueError):
        return None
    return v if math.isfinite(v) and v > 0 else None


def read_raw_image(path: str | os.PathLike) -> RawImage:
    """Read a raw file LibRaw knows (DNG, NEF, CR2, RW2, ...) through rawpy.

    Raises :class:`InputError` with one sentence naming the file when it cannot be read,
    has no 2 x 2 RGB Bayer pattern, or holds no image data.
    """
    from rawsight_format.rawmeta import (
        RawFileError,
        cfa_pattern_string,
        read_exif_camera,
        read_with_libraw,
    )

    path = os.fspath(path)
    if not os.path.isfile(path):
        raise InputError(f"{path}: no such file")

    def decode(raw):
        cm = np.asarray(raw.rgb_xyz_matrix, dtype=np.float64)[:3].ravel()
        return {"mosaic": np.asarray(raw.raw_image_visible, dtype=np.float64).copy(),
                "pattern": cfa_pattern_string(raw.raw_pattern, raw.color_desc),
                "color_desc": raw.color_desc,
                "black": float(np.mean(raw.black_level_per_channel)),
                "white": float(raw.white_level), "cm": cm,
                "other": {"iso": _positive(raw.other.iso_speed),
                          "exposure_time_s": _positive(raw.other.shutter_speed),
                          "f_number": _positive(raw.other.aperture),
                          "focal_length_mm": _positive(raw.other.focal_length)}}

    try:
        got, _ = read_with_libraw(path, decode)
    except RawFileError as exc:
        raise InputError(str(exc)) from None
    mosaic, black, white, cm, other = (got[k] for k in ("mosaic", "black", "white", "cm", "other"))
    pattern = got["pattern"] if got["pattern"] in CFA_PATTERNS else None
    if pattern is None:
        raise InputError(f"{path}: not a 2 x 2 RGB Bayer raw file (LibRaw pattern "
                         f"{got['pattern']!r} of {got['color_desc']!r})")
    if not 0 <= black < white:
        raise InputError(f"{path}: impossible black / white levels {black:g} / {white:g}")
    if mosaic.ndim != 2 or min(mosaic.shape) < 4:
        raise InputError(f"{path}: the raw image is empty")
    above = float((mosaic > white).mean())
    if above > MAX_ABOVE_WHITE:
        raise InputError(f"{path}: {100 * above:.1f} % of its raw values exceed its white level "
                         f"{white:g}; the image data is corrupt (a truncated file?)")
    exif = read_exif_camera(path)
    camera = {k: exif.get(k) or other[k] for k in CAMERA_KEYS}
    return RawImage(path=path, mosaic=mosaic, cfa_pattern=pattern, black_level=black,
                    white_level=white, camera=camera, make=exif.get("make"),
                    model=exif.get("model"),
                    color_matrix=[float(v) for v in cm] if np.abs(cm).sum() > 0 else None)


def read_npy_mosaic(path: str | os.PathLike, meta: dict[str, Any]) -> RawImage:
    """A canonical dataset's ``.npy`` mosaic (black subtracted, RGGB) with its meta file."""
    path = os.fspath(path)
    try:
        mosaic = np.load(path, allow_pickle=False).astype(np.float64)
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read the mosaic ({exc})") from None
    if mosaic.ndim != 2:
        raise InputError(f"{path}: the mosaic must be H x W, got shape {mosaic.shape}")
    black = float(meta.get("black_level") or 0.0)
    white = _positive(meta.get("white_level"))
    if white is None or white <= black:
        raise InputError(f"{path}: its meta file gives no usable white level")
    camera = {k: _positive((meta.get("camera") or {}).get(k)) for k in CAMERA_KEYS}
    return RawImage(path=path, mosaic=mosaic, cfa_pattern=str(meta.get("cfa_pattern", "RGGB")),
                    black_level=black, white_level=white, camera=camera)
