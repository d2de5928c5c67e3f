"""The model kinds: one table that the model, the CLI, the presets, the experiments, export
and the reports read. Adding a kind is one :class:`KindSpec` entry here plus its model code
(:func:`detector.model.build_from_config`).

>>> [k.name for k in KINDS.values()], DEFAULT_KIND
(['rgb', 'raw', 'raw-cam'], 'raw-cam')
>>> kind_spec("raw").representations, kind_spec("raw-cam").camera
(('mosaic', 'packed'), True)
>>> kind_spec("yuv")
Traceback (most recent call last):
...
rawsight_format.errors.InputError: unknown model kind 'yuv'; kinds: rgb, raw, raw-cam
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import InputError


@dataclass(frozen=True)
class KindSpec:
    """One model kind.

    Attributes:
        name: the kind's name (``--model``).
        representations: the input representations it takes; the first is its default.
        camera: camera-conditioned (takes the B x 4 camera settings beside the images).
        raw_input: reads the dataset's raw mosaic (``raw/``); ``False``: its sRGB renditions
            (``rgb/``), already gamma-encoded (no ``input_transform``, may be resized).
        summary: what it reads, for ``--help``.
        colour: its colour in the experiments' plots.
    """

    name: str
    representations: tuple[str, ...]
    camera: bool
    raw_input: bool
    summary: str
    colour: str

    @property
    def default_representation(self) -> str:
        return self.representations[0]


#: Every kind, in the order the experiments and reports list them.
KINDS: dict[str, KindSpec] = {spec.name: spec for spec in (
    KindSpec("rgb", ("rgb",), camera=False, raw_input=False,
             summary="'rgb' on the sRGB renditions", colour="#4C72B0"),
    KindSpec("raw", ("mosaic", "packed"), camera=False, raw_input=True,
             summary="'raw' on the Bayer mosaic", colour="#DD8452"),
    KindSpec("raw-cam", ("mosaic", "packed"), camera=True, raw_input=True,
             summary="'raw-cam' on the mosaic plus ISO, exposure time, F-number and focal "
                     "length (the paper's camera branch)", colour="#55A868"),
)}
MODEL_KINDS: tuple[str, ...] = tuple(KINDS)
#: The kind ``detector train`` and ``detector experiment mix`` train without ``--model``.
DEFAULT_KIND = "raw-cam"
#: Every representation any kind takes (``--representation``).
ALL_REPRESENTATIONS: tuple[str, ...] = tuple(dict.fromkeys(
    r for spec in KINDS.values() for r in spec.representations))


def kind_spec(name: str) -> KindSpec:
    """The :class:`KindSpec` of ``name`` (an :class:`InputError` for an unknown kind)."""
    try:
        return KINDS[name]
    except (KeyError, TypeError):
        raise InputError(f"unknown model kind {name!r}; kinds: {', '.join(MODEL_KINDS)}") \
            from None


def kinds_phrase(conjunction: str = "or") -> str:
    """``"rgb, raw or raw-cam"``: the kinds for a message."""
    *head, last = MODEL_KINDS
    return f"{', '.join(head)} {conjunction} {last}" if head else last


__all__ = ["KindSpec", "KINDS", "MODEL_KINDS", "DEFAULT_KIND", "ALL_REPRESENTATIONS",
           "kind_spec", "kinds_phrase"]
