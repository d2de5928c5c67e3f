"""Camera metadata of raw files: the one reader both ``synth`` and ``detector`` use.

The camera-settings schema (the keys of ``detector inspect --json``) is used
unchanged in dataset meta files, DNG EXIF, the model's camera vector and evaluation bins:

``iso``, ``exposure_time_s``, ``f_number``, ``focal_length_mm``.

Reading goes through rawpy/LibRaw (``raw.other``, ``raw_pattern``, black and white
levels). Where LibRaw cannot decode the image data (a truncated file, an unsupported
variant), the EXIF tags are read with ``exifread`` so the four camera parameters still
come out, with ``decodable=False``. This module never imports Mitsuba.

Files come from strangers, so every LibRaw call goes through :func:`read_with_libraw`:
the size the header claims is checked before anything is decoded (a corrupt header may
claim 100000 x 100000 photosites), any failure of any type becomes one sentence naming
the file (:class:`RawFileError`), and what LibRaw prints on stderr ("data corrupted at
...") is captured and summarised per file (``libraw_messages``) instead of reaching the
user's terminal.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from fractions import Fraction
from typing import Any, Callable, Iterator, Sequence, TypeVar

from .camera import CAMERA_KEYS
COLOR_LETTERS = {0: "R", 1: "G", 2: "B", 3: "G"}
#: Photosites above which a header's claimed size is not believed (and not allocated): the
#: largest raw files (Hasselblad's 400 MP multi-shot) stay below it.
MAX_RAW_PIXELS = 500_000_000
MAX_CAPTURED_BYTES = 65536
T = TypeVar("T")


@dataclass
class RawMetadata:
    """What ``detector inspect`` reports for one file (``None`` where unknown)."""

    path: str
    make: str | None = None
    model: str | None = None
    iso: float | None = None
    exposure_time_s: float | None = None
    f_number: float | None = None
    focal_length_mm: float | None = None
    cfa_pattern: str | None = None
    black_level: float | None = None
    white_level: float | None = None
    width: int | None = None
    height: int | None = None
    decodable: bool = False
    error: str | None = None
    libraw_messages: str | None = None  #: what LibRaw printed while reading, summarised

    def camera(self) -> dict[str, float | None]:
        """The four camera settings, keyed by the shared schema."""
        return {k: getattr(self, k) for k in CAMERA_KEYS}

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def _positive_or_none(value: Any) -> float | None:
    try:
        v = float(value)
    except (TypeError, ValueError, ZeroDivisionError):
        return None
    if not math.isfinite(v) or v <= 0:
        return None
    return v


def cfa_pattern_string(raw_pattern, color_desc: bytes | str = b"RGBG") -> str | None:
    """2x2 CFA pattern as a string such as ``"RGGB"`` from rawpy's ``raw_pattern``.

    >>> import numpy as np
    >>> cfa_pattern_string(np.array([[0, 1], [3, 2]]))
    'RGGB'
    """
    if raw_pattern is None:
        return None
    if isinstance(color_desc, bytes):
        color_desc = color_desc.decode("ascii", "replace")
    try:
        flat = [int(v) for v in list(raw_pattern[0][:2]) + list(raw_pattern[1][:2])]
    except (TypeError, IndexError):
        return None
    letters = []
    for v in flat:
        if 0 <= v < len(color_desc):
            letters.append(color_desc[v])
        else:
            letters.append(COLOR_LETTERS.get(v, "?"))
    s = "".join(letters)
    return s if set(s) <= {"R", "G", "B"} else None


def describe_exception(exc: BaseException, limit: int = 200) -> str:
    """``"TypeName: first line of the message"``, at most ``limit`` characters."""
    text = str(exc).strip().splitlines()
    return f"{type(exc).__name__}: {text[0]}"[:limit] if text else type(exc).__name__


class RawFileError(ValueError):
    """A raw file LibRaw cannot open or decode. ``str()`` is one sentence naming the file;
    ``problem`` is the same without the file name."""

    def __init__(self, path: str, problem: str) -> None:
        super().__init__(f"{path}: {problem}")
        self.path, self.problem = path, problem


@contextmanager
def captured_stderr() -> Iterator[list[str]]:
    """Send what C libraries write to file descriptor 2 (LibRaw's "data corrupted at ...",
    "Unexpected end of file") to a temporary file instead of the user's terminal.

    Yields a list that holds the captured lines once the block has ended. Where there is no
    file descriptor 2 to redirect, nothing is captured.
    """
    lines: list[str] = []
    sys.stderr.flush()
    try:
        saved = os.dup(2)
    except OSError:
        yield lines
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield lines
        finally:
            sys.stderr.flush()
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            text = tmp.read(MAX_CAPTURED_BYTES).decode("utf-8", "replace")
            lines.extend(line.strip() for line in text.splitlines() if line.strip())


def summarise_libraw_messages(lines: Sequence[str], path: str) -> str | None:
    """One clause for what LibRaw printed while reading ``path``, ``None`` if nothing.

    >>> summarise_libraw_messages(["a.nef: data corrupted at 100", "a.nef: data corrupted at 100",
    ...                            "Unexpected end of file"], "a.nef")
    'LibRaw reported "data corrupted at 100" (2 times), "Unexpected end of file"'
    """
    counts: dict[str, int] = {}
    for line in lines:
        msg = line[len(path) + 1:].strip() if line.startswith(f"{path}:") else line
        counts[msg[:120]] = counts.get(msg[:120], 0) + 1
    if not counts:
        return None
    shown = [f'"{m}"' + (f" ({n} times)" if n > 1 else "")
             for m, n in list(counts.items())[:3]]
    more = f" and {len(counts) - 3} other messages" if len(counts) > 3 else ""
    return f"LibRaw reported {', '.join(shown)}{more}"


def check_claimed_size(path: str, raw, max_pixels: int = MAX_RAW_PIXELS) -> None:
    """Refuse a file whose header claims an empty or absurd image, before LibRaw allocates it
    (a corrupted header may claim 100000 x 100000 photosites)."""
    try:
        sizes = raw.sizes
        dims = [(int(sizes.raw_width), int(sizes.raw_height)),
                (int(sizes.width), int(sizes.height))]
    except Exception as exc:  # noqa: BLE001 - any failure of a stranger's header
        raise RawFileError(path, f"LibRaw cannot read the image size ({describe_exception(exc)})"
                           ) from None
    for width, height in dims:
        if width <= 0 or height <= 0:
            raise RawFileError(path, f"the header claims an image of {width} x {height} "
                                     "photosites")
        if width * height > max_pixels:
            raise RawFileError(path, f"the header claims {width} x {height} photosites "
                                     f"({width * height / 1e6:.0f} megapixels), more than the "
                                     f"{max_pixels / 1e6:.0f} a raw file is believed to hold; "
                                     "not decoded")


def read_with_libraw(path: str, read: Callable[[Any], T], *,
                     max_pixels: int = MAX_RAW_PIXELS) -> tuple[T, str | None]:
    """Open ``path`` with LibRaw, check the size its header claims, return ``read(raw)`` and
    a summary of what LibRaw printed (:func:`summarise_libraw_messages`, ``None`` if nothing).

    LibRaw's stderr never reaches the user. Any failure (LibRaw's errors, rawpy's
    ``NotImplementedError`` for odd CFA layouts, numpy errors, out of memory, or a
    :class:`RawFileError` that ``read`` raises itself) is a :class:`RawFileError` naming the
    file, with LibRaw's messages appended.
    """
    import rawpy

    with captured_stderr() as printed:
        try:
            try:
                raw = rawpy.imread(path)
            except Exception as exc:  # noqa: BLE001 - not a raw file LibRaw knows
                raise RawFileError(path, f"LibRaw cannot open it ({describe_exception(exc)})"
                                   ) from None
            with raw:
                check_claimed_size(path, raw, max_pixels)
                try:
                    result = read(raw)
                except RawFileError:
                    raise
                except Exception as exc:  # noqa: BLE001 - LibRaw, rawpy or numpy on bad data
                    raise RawFileError(path, "LibRaw cannot decode the image data "
                                             f"({describe_exception(exc)})") from None
        except RawFileError as exc:
            failure = exc
        else:
            failure = None
    summary = summarise_libraw_messages(printed, path)
    if failure is not None:
        raise RawFileError(path, failure.problem + (f"; {summary}" if summary else "")) from None
    return result, summary


def _try(read: Callable[[], T]) -> T | None:
    """``read()``, or ``None`` when LibRaw / rawpy fails on this one field."""
    try:
        return read()
    except Exception:  # noqa: BLE001 - e.g. raw_pattern: NotImplementedError "filters: 4"
        return None


def _libraw_fields(raw) -> dict[str, Any]:
    """What LibRaw knows of an opened file; a field it fails on is left out. (rawpy decodes
    the image data for most of them, ``raw.other`` included.)"""
    out: dict[str, Any] = {}
    other = _try(lambda: raw.other)
    if other is not None:
        for key, attr in (("iso", "iso_speed"), ("exposure_time_s", "shutter_speed"),
                          ("f_number", "aperture"), ("focal_length_mm", "focal_length")):
            out[key] = _positive_or_none(_try(lambda name=attr: getattr(other, name)))
    sizes = _try(lambda: (int(raw.sizes.width), int(raw.sizes.height)))
    if sizes is not None:
        out["width"], out["height"] = sizes
    out["cfa_pattern"] = _try(lambda: cfa_pattern_string(raw.raw_pattern, raw.color_desc))
    blacks = _try(lambda: [float(v) for v in raw.black_level_per_channel])
    white = _try(lambda: float(raw.white_level))
    out["black_level"] = float(sum(blacks) / len(blacks)) if blacks else None
    out["white_level"] = white if white is not None and math.isfinite(white) else None
    if out["black_level"] is not None and not (
            out["white_level"] is not None and 0 <= out["black_level"] < out["white_level"]):
        # LibRaw computes some black levels from masked pixels; in a truncated file
        # those are missing and the value is garbage. Say "unknown", not a lie.
        out["black_level"] = None
    try:
        img = raw.raw_image_visible
        out["decodable"] = img is not None and img.ndim == 2 and img.size > 0
        if out["decodable"]:
            out["height"], out["width"] = int(img.shape[0]), int(img.shape[1])
    except Exception as exc:  # noqa: BLE001 - LibRaw refuses the image data
        out["decodable"] = False
        out["decode_problem"] = f"LibRaw cannot decode the image data ({describe_exception(exc)})"
    return out


def metadata_of_open_file(path: str, raw) -> RawMetadata:
    """:func:`read_raw_metadata` of a file already open in LibRaw (inside
    :func:`read_with_libraw`), so a caller that decodes the image does not decode it twice."""
    meta = RawMetadata(path=path)
    fields = _libraw_fields(raw)
    problem = fields.pop("decode_problem", None)
    for key, value in fields.items():
        setattr(meta, key, value)
    return _combine(path, meta, problem, read_exif_camera(path))


def visible_size(path: str) -> tuple[int, int]:
    """``(H, W)`` of the visible raw area from the file's header, without decoding the image
    (raises :class:`RawFileError`)."""
    sizes, _ = read_with_libraw(path, lambda raw: (int(raw.sizes.height), int(raw.sizes.width)))
    return sizes


def _read_with_rawpy(path: str, meta: RawMetadata) -> str | None:
    """Fill ``meta`` from LibRaw; return the problem (without the file name) when LibRaw
    refuses the file or its image data."""
    try:
        fields, meta.libraw_messages = read_with_libraw(path, _libraw_fields)
    except RawFileError as exc:
        return exc.problem
    problem = fields.pop("decode_problem", None)
    for key, value in fields.items():
        setattr(meta, key, value)
    if problem and meta.libraw_messages:
        problem = f"{problem}; {meta.libraw_messages}"
    return problem


def _ratio(value: Any) -> float | None:
    """A float from an exifread value (Ratio, int, list of them)."""
    try:
        values = value.values
    except AttributeError:
        values = value
    if isinstance(values, (list, tuple)):
        if not values:
            return None
        values = values[0]
    try:
        if hasattr(values, "numerator"):
            den = values.denominator
            return _positive_or_none(Fraction(values.numerator, den)) if den else None
        return _positive_or_none(values)
    except (TypeError, ValueError, ZeroDivisionError):
        return None


def read_exif_camera(path: str) -> dict[str, Any]:
    """The camera settings and make/model from EXIF tags (exifread), ``{}`` if none.

    Looks at the EXIF sub-IFD first, then IFD0 (where some DNG writers put them).
    """
    import logging

    import exifread

    logging.getLogger("exifread").setLevel(logging.CRITICAL)  # it logs "File format not recognized."
    try:
        with open(path, "rb") as fh:
            tags = exifread.process_file(fh, details=False, extract_thumbnail=False)
    except Exception:  # exifread raises many kinds on garbage input
        return {}
    if not tags:
        return {}

    def first(*names):
        for n in names:
            if n in tags:
                return tags[n]
        return None

    out: dict[str, Any] = {}
    iso = first("EXIF ISOSpeedRatings", "EXIF PhotographicSensitivity",
                "Image ISOSpeedRatings", "EXIF RecommendedExposureIndex")
    out["iso"] = _ratio(iso) if iso is not None else None
    exp = first("EXIF ExposureTime", "Image ExposureTime")
    out["exposure_time_s"] = _ratio(exp) if exp is not None else None
    fn = first("EXIF FNumber", "Image FNumber")
    out["f_number"] = _ratio(fn) if fn is not None else None
    fl = first("EXIF FocalLength", "Image FocalLength")
    out["focal_length_mm"] = _ratio(fl) if fl is not None else None
    make = first("Image Make")
    model = first("Image Model")
    for key, value in (("make", make), ("model", model)):
        if value is not None:  # a corrupt tag may hold control characters
            out[key] = "".join(c for c in str(value) if c.isprintable()).strip()[:64] or None
    return out


def read_raw_metadata(path: str | os.PathLike) -> RawMetadata:
    """Camera metadata of one raw file; never raises for a bad file.

    On failure ``error`` holds one sentence naming the file and the problem. A file LibRaw
    cannot decode still yields its EXIF camera settings with ``decodable=False``.
    """
    path = os.fspath(path)
    meta = RawMetadata(path=path)
    if not os.path.exists(path):
        meta.error = f"{path}: no such file"
        return meta
    if os.path.isdir(path):
        meta.error = f"{path}: is a folder, not a raw file"
        return meta
    try:
        size = os.path.getsize(path)
    except OSError as exc:
        meta.error = f"{path}: cannot be read ({exc.strerror})"
        return meta
    if size == 0:
        meta.error = f"{path}: the file is empty"
        return meta

    try:
        return _combine(path, meta, _read_with_rawpy(path, meta), read_exif_camera(path))
    except Exception as exc:  # noqa: BLE001 - a stranger's file must not end a batch
        return RawMetadata(path=path, error=f"{path}: cannot be read "
                                            f"({describe_exception(exc)})")


def _combine(path: str, meta: RawMetadata, libraw_problem: str | None,
             exif: dict[str, Any]) -> RawMetadata:
    """``meta`` (from LibRaw) completed with the EXIF values; ``error`` set if no camera
    setting came out."""
    # EXIF fills what LibRaw left out, and gives exact rationals (1/15 s, not the float32
    # LibRaw stores) where both agree to float32 precision.
    for key in CAMERA_KEYS:
        ours, theirs = getattr(meta, key), exif.get(key)
        if theirs is None:
            continue
        if ours is None or abs(ours - theirs) <= 1e-5 * max(abs(theirs), 1e-12):
            setattr(meta, key, float(theirs))
    for key in ("make", "model"):
        if getattr(meta, key) is None and exif.get(key):
            setattr(meta, key, exif[key])

    have_params = any(getattr(meta, k) is not None for k in CAMERA_KEYS)
    if not have_params:
        why = libraw_problem or "it holds no ISO, exposure time, F-number or focal length"
        meta.error = f"{path}: no readable camera parameters; {why}"
    return meta
