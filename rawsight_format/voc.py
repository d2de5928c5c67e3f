"""``annotations/ID.xml``: PASCAL VOC XML in PASCAL RAW's conventions (the one reader and writer).

Coordinates (see ``docs/dataset-format.md``). Internally a box is ``[x1, y1, x2, y2]`` in
continuous pixel coordinates: origin at the top-left corner of the top-left pixel, pixel
(row r, column c) covering ``[c, c + 1) x [r, r + 1)``, so ``x2``/``y2`` are exclusive
edges (torchvision's format). PASCAL RAW's XML, like PASCAL VOC's, holds 1-based
*inclusive* integer pixel indices. The conversion is::

    x1 = xmin - 1    y1 = ymin - 1    x2 = xmax    y2 = ymax       (reading)
    xmin = x1 + 1    ymin = y1 + 1    xmax = x2    ymax = y2       (writing)

so a box over pixel columns 0..9 is ``xmin=1, xmax=10`` in XML and ``x1=0, x2=10`` here,
and a box touching the right border of a 600-wide image has ``xmax = 600``.

Quirks of the real PASCAL RAW files this reader accepts: ``<filename>`` says ``.png``
(there are no PNGs in the distribution), ``<size>`` is the 600 x 400 annotation
resolution in sensor orientation, ``<depth>`` is 1 or 3, child order varies.
"""

from __future__ import annotations

import math
import os
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Sequence

from .atomic import atomic_write_bytes
from .errors import InputError
from .schema import CATEGORY_IDS

MAX_XML_BYTES = 5_000_000


@dataclass
class VocObject:
    """One labelled object. ``box`` is ``(x1, y1, x2, y2)``, continuous, exclusive edges."""

    name: str
    box: tuple[float, float, float, float]
    difficult: bool = False
    truncated: bool = False
    occluded: bool = False
    pose: str = "Unspecified"


@dataclass
class VocAnnotation:
    """The contents of one VOC XML file."""

    filename: str
    width: int
    height: int
    depth: int = 3
    objects: list[VocObject] = field(default_factory=list)
    folder: str | None = None
    #: ``<source>`` children in order (``database``, ``annotation``, ``image``), if any.
    source: dict[str, str] | None = None


def _text(elem: ET.Element | None) -> str | None:
    if elem is None or elem.text is None:
        return None
    return elem.text.strip()


def _number(parent: ET.Element, tag: str, where: str) -> float:
    raw = _text(parent.find(tag))
    if raw is None:
        raise InputError(f"{where}: <{tag}> is missing")
    try:
        v = float(raw)
    except ValueError:
        raise InputError(f"{where}: <{tag}> is {raw!r}, not a number") from None
    if not math.isfinite(v):
        raise InputError(f"{where}: <{tag}> is {raw!r}, not a finite number")
    return v


def _flag(parent: ET.Element, tag: str, where: str) -> bool:
    raw = _text(parent.find(tag))
    if raw is None or raw == "":
        return False
    try:
        return bool(int(float(raw)))
    except (ValueError, OverflowError):  # "abc", "inf"
        raise InputError(f"{where}: <{tag}> is {raw!r}, not 0 or 1") from None


def parse_voc(data: bytes, where: str = "annotation", *,
              classes: Mapping[str, int] | None = CATEGORY_IDS,
              check_bounds: bool = True) -> VocAnnotation:
    """Parse VOC XML bytes; ``where`` names the source in error messages.

    ``classes``: allowed object names (``None`` accepts any). ``check_bounds``: every box
    must lie inside ``<size>`` and be at least one pixel wide and high. Any problem raises
    :class:`InputError` naming ``where``, the object and the problem.
    """
    if len(data) > MAX_XML_BYTES:
        raise InputError(f"{where}: {len(data)} bytes is too large for an annotation file")
    head = data[:4096].upper()
    if b"<!DOCTYPE" in head or b"<!ENTITY" in data.upper():
        raise InputError(f"{where}: XML with a DOCTYPE or entities is not accepted")
    try:
        root = ET.fromstring(data)
    except ET.ParseError as exc:
        raise InputError(f"{where}: the XML does not parse ({exc})") from None
    if root.tag != "annotation":
        raise InputError(f"{where}: root element is <{root.tag}>, expected <annotation>")
    size = root.find("size")
    if size is None:
        raise InputError(f"{where}: <size> is missing")
    width, height = _number(size, "width", where), _number(size, "height", where)
    depth_raw = _text(size.find("depth"))
    if width <= 0 or height <= 0 or width != int(width) or height != int(height):
        raise InputError(f"{where}: <size> {width:g} x {height:g} is not a positive integer size")
    try:
        depth = int(depth_raw) if depth_raw else 3
    except ValueError:
        raise InputError(f"{where}: <depth> is {depth_raw!r}, not an integer") from None
    source_elem = root.find("source")
    source = ({child.tag: child.text or "" for child in source_elem}
              if source_elem is not None else None)
    ann = VocAnnotation(filename=_text(root.find("filename")) or "", width=int(width),
                        height=int(height), depth=depth, folder=_text(root.find("folder")),
                        source=source)
    for k, obj in enumerate(root.findall("object")):
        name = (_text(obj.find("name")) or "").lower()
        what = f"{where}: object {k + 1} ({name or 'no name'})"
        if not name:
            raise InputError(f"{what}: <name> is missing")
        if classes is not None and name not in classes:
            raise InputError(f"{what}: unknown class {name!r}; known classes are "
                             f"{', '.join(sorted(classes))}")
        bb = obj.find("bndbox")
        if bb is None:
            raise InputError(f"{what}: <bndbox> is missing")
        xmin, ymin = _number(bb, "xmin", what), _number(bb, "ymin", what)
        xmax, ymax = _number(bb, "xmax", what), _number(bb, "ymax", what)
        box = (xmin - 1.0, ymin - 1.0, xmax, ymax)
        if check_bounds:
            if not (box[0] < box[2] and box[1] < box[3]):
                raise InputError(f"{what}: empty box xmin={xmin:g} xmax={xmax:g} "
                                 f"ymin={ymin:g} ymax={ymax:g}")
            if box[0] < 0 or box[1] < 0 or box[2] > width or box[3] > height:
                raise InputError(f"{what}: box xmin={xmin:g} ymin={ymin:g} xmax={xmax:g} "
                                 f"ymax={ymax:g} lies outside the {int(width)} x {int(height)} "
                                 "image (1-based inclusive coordinates)")
        ann.objects.append(VocObject(
            name=name, box=box, difficult=_flag(obj, "difficult", what),
            truncated=_flag(obj, "truncated", what), occluded=_flag(obj, "occluded", what),
            pose=_text(obj.find("pose")) or "Unspecified"))
    return ann


def read_voc(path: str | os.PathLike, *, classes: Mapping[str, int] | None = CATEGORY_IDS,
             check_bounds: bool = True) -> VocAnnotation:
    """Read one VOC XML file (see :func:`parse_voc`); errors name the file."""
    path = os.fspath(path)
    try:
        with open(path, "rb") as fh:
            data = fh.read(MAX_XML_BYTES + 1)
    except FileNotFoundError:
        raise InputError(f"{path}: no such annotation file") from None
    except OSError as exc:
        raise InputError(f"{path}: cannot be read ({exc.strerror or exc})") from None
    return parse_voc(data, path, classes=classes, check_bounds=check_bounds)


def voc_box(box: Sequence[float], where: str = "box") -> tuple[int, int, int, int]:
    """Internal ``[x1, y1, x2, y2]`` (x2, y2 exclusive) -> VOC 1-based inclusive indices.

    Edges are rounded to the nearest whole pixel.

    >>> voc_box([0, 0, 10, 5])
    (1, 1, 10, 5)
    """
    values = [float(v) for v in box]
    if len(values) != 4 or not all(math.isfinite(v) for v in values):
        raise InputError(f"{where}: box {list(box)} must be 4 finite numbers")
    x1, y1, x2, y2 = (int(round(v)) for v in values)
    return x1 + 1, y1 + 1, x2, y2


def voc_xml(ann: VocAnnotation) -> bytes:
    """VOC XML bytes for ``ann`` in PASCAL RAW's convention (boxes rounded to pixels).

    Tab-indented, UTF-8, no XML declaration; ``<source>`` only when ``ann.source`` is set.

    >>> a = VocAnnotation("x.png", 60, 40, objects=[VocObject("car", (0.0, 2.0, 10.0, 40.0))])
    >>> b = parse_voc(voc_xml(a))
    >>> b.objects[0].box, (b.width, b.height)
    ((0.0, 2.0, 10.0, 40.0), (60, 40))
    """
    root = ET.Element("annotation")
    ET.SubElement(root, "folder").text = ann.folder or "rawsight"
    ET.SubElement(root, "filename").text = ann.filename
    if ann.source is not None:
        source = ET.SubElement(root, "source")
        for tag, text in ann.source.items():
            ET.SubElement(source, tag).text = text
    size = ET.SubElement(root, "size")
    ET.SubElement(size, "width").text = str(int(ann.width))
    ET.SubElement(size, "height").text = str(int(ann.height))
    ET.SubElement(size, "depth").text = str(int(ann.depth))
    ET.SubElement(root, "segmented").text = "0"
    for k, obj in enumerate(ann.objects):
        o = ET.SubElement(root, "object")
        ET.SubElement(o, "name").text = obj.name
        ET.SubElement(o, "pose").text = obj.pose or "Unspecified"
        ET.SubElement(o, "truncated").text = str(int(bool(obj.truncated)))
        ET.SubElement(o, "occluded").text = str(int(bool(obj.occluded)))
        ET.SubElement(o, "difficult").text = str(int(bool(obj.difficult)))
        bb = ET.SubElement(o, "bndbox")
        xmin, ymin, xmax, ymax = voc_box(obj.box, f"{ann.filename}: object {k + 1}")
        ET.SubElement(bb, "xmin").text = str(xmin)
        ET.SubElement(bb, "ymin").text = str(ymin)
        ET.SubElement(bb, "xmax").text = str(xmax)
        ET.SubElement(bb, "ymax").text = str(ymax)
    ET.indent(root, space="\t")
    return ET.tostring(root, encoding="utf-8", xml_declaration=False) + b"\n"


def write_voc(path: str | os.PathLike, ann: VocAnnotation) -> Path:
    """Write ``ann`` as VOC XML, atomically."""
    return atomic_write_bytes(path, voc_xml(ann))
