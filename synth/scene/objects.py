"""Seeded draws for street scenes: value draws, colours, and each object's shape and materials.

Every function takes the scene's ONE ``numpy.random.Generator`` and draws from it in a
fixed order (:func:`synth.scene.sampler.sample_scene` calls them in a fixed order too), so
the same seed gives the same scene. Colours are linear RGB in [0, 1]; lengths in metres.

>>> rng = np.random.default_rng(0)
>>> car = sample_car_shape(rng, "van")
>>> car["style"], 4.8 <= car["length_m"] <= 5.6
('van', True)
"""

from __future__ import annotations

import colorsys
import math
from collections.abc import Mapping, Sequence

import numpy as np

from .data import Material

#: Bounds of every reflectance the renderer is given, per channel (linear RGB): flat colours
#: (:func:`jitter_color`, the library's fixed parts) and every texel of a texture atlas
#: (:mod:`synth.render.tiles`). Real surfaces lie inside it (fresh snow ~0.9, black
#: velvet / soot ~0.01-0.02).
ALBEDO_RANGE = (0.002, 0.92)


# --------------------------------------------------------------------------- value draws
def uniform_in(rng: np.random.Generator, lohi: Sequence[float], log: bool = False) -> float:
    """A value drawn uniformly (log-uniformly with ``log``) from ``[lo, hi]``; ``lo`` when
    the range is empty (no draw then)."""
    lo, hi = float(lohi[0]), float(lohi[1])
    if hi <= lo:
        return lo
    if log:
        return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))
    return float(rng.uniform(lo, hi))


def count_in(rng: np.random.Generator, lohi: Sequence[int]) -> int:
    """An integer drawn uniformly from ``[lo, hi]`` (both included)."""
    return int(rng.integers(int(lohi[0]), int(lohi[1]) + 1))


def choose_weighted(rng: np.random.Generator, weights: Mapping[str, float]) -> str:
    """One name of ``weights`` (name -> weight >= 0), drawn with probability by weight."""
    names = list(weights)
    w = np.asarray([weights[n] for n in names], dtype=np.float64)
    return names[int(rng.choice(len(names), p=w / w.sum()))]


def srgb_to_linear(c) -> tuple[float, float, float]:
    """sRGB-encoded colour in [0, 1] to linear RGB (the renderer's reflectance)."""
    c = np.clip(np.asarray(c, dtype=np.float64), 0.0, 1.0)
    lin = np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)
    return tuple(float(v) for v in lin)  # type: ignore[return-value]


def hsv_color(hue: float, saturation: float, value: float) -> tuple[float, float, float]:
    """Linear RGB of an sRGB colour given as hue (turns), saturation and value in [0, 1]."""
    return srgb_to_linear(colorsys.hsv_to_rgb(hue % 1.0, saturation, value))


def jitter_color(rng: np.random.Generator, color, amount: float = 0.08,
                 ) -> tuple[float, float, float]:
    """``color`` with each channel scaled by ``exp(N(0, amount))``, clipped to an albedo in
    [0.002, 0.92]."""
    c = np.asarray(color) * np.exp(rng.normal(0.0, amount, 3))
    return tuple(float(v) for v in np.clip(c, *ALBEDO_RANGE))  # type: ignore[return-value]


# --------------------------------------------------------------------------- materials
# Car paint colours (sRGB) and their market shares, roughly.
CAR_PALETTE = (
    ("white", (0.93, 0.93, 0.92), 0.23), ("black", (0.04, 0.04, 0.045), 0.19),
    ("grey", (0.42, 0.43, 0.45), 0.16), ("silver", (0.72, 0.73, 0.75), 0.13),
    ("blue", (0.10, 0.22, 0.55), 0.09), ("red", (0.62, 0.05, 0.05), 0.08),
    ("beige", (0.70, 0.62, 0.48), 0.03), ("brown", (0.32, 0.20, 0.12), 0.03),
    ("green", (0.12, 0.35, 0.18), 0.02), ("yellow", (0.90, 0.72, 0.10), 0.02),
    ("orange", (0.85, 0.38, 0.08), 0.01), ("dark_blue", (0.05, 0.08, 0.22), 0.01),
)


def _car_paint(rng: np.random.Generator) -> Material:
    """A paint colour drawn by market share, and its finish (metallic, gloss, matte)."""
    shares = np.asarray([share for _, _, share in CAR_PALETTE])
    name, srgb, _ = CAR_PALETTE[int(rng.choice(len(CAR_PALETTE), p=shares / shares.sum()))]
    color = jitter_color(rng, srgb_to_linear(srgb), 0.1)
    finish = rng.uniform()
    if name in ("silver", "grey"):
        kind = "paint_metallic" if finish < 0.8 else "paint"
    else:
        kind = "paint_metallic" if finish < 0.3 else ("paint_matte" if finish > 0.95 else "paint")
    return Material(kind, color)


def _cloth(rng: np.random.Generator, dark_bias: float = 0.5) -> Material:
    """Cloth of a random hue; albedos from ~0.02 (black) to ~0.8 (white), many dark."""
    value = float(rng.uniform(0.08, 0.95) ** (1.0 + dark_bias))
    saturation = float(rng.uniform(0.0, 0.85))
    return Material("cloth", hsv_color(rng.uniform(), saturation, value))


def _skin(rng: np.random.Generator) -> Material:
    """A skin tone between a dark and a light albedo."""
    tone = rng.uniform()
    dark = np.array([0.10, 0.055, 0.035])
    light = np.array([0.62, 0.43, 0.33])
    return Material("skin", jitter_color(rng, dark + (light - dark) * tone, 0.06))


def _hair(rng: np.random.Generator) -> Material:
    """Black, brown, blond, grey or red hair."""
    options = ((0.012, 0.010, 0.009), (0.06, 0.035, 0.02), (0.25, 0.16, 0.07),
               (0.35, 0.34, 0.33), (0.15, 0.06, 0.03))
    return Material("cloth", jitter_color(rng, options[int(rng.integers(len(options)))], 0.15))


# --------------------------------------------------------------------------- objects
def sample_car_shape(rng: np.random.Generator, style: str) -> dict:
    """Shape parameters of a car of ``style`` (:data:`synth.scene.data.CAR_STYLES`):
    length, width and height in metres, cabin and beltline as fractions."""
    if style == "sedan":
        length = rng.uniform(4.2, 5.0)
        width, height = rng.uniform(1.72, 1.88), rng.uniform(1.38, 1.50)
        cabin = (rng.uniform(0.30, 0.36), rng.uniform(0.62, 0.70))  # start, end (fraction)
        belt = rng.uniform(0.60, 0.68)  # beltline as fraction of height
    elif style == "suv":
        length = rng.uniform(4.3, 4.95)
        width, height = rng.uniform(1.80, 1.98), rng.uniform(1.62, 1.85)
        cabin = (rng.uniform(0.12, 0.18), rng.uniform(0.64, 0.72))
        belt = rng.uniform(0.56, 0.62)
    else:  # van
        length = rng.uniform(4.8, 5.6)
        width, height = rng.uniform(1.90, 2.05), rng.uniform(1.90, 2.30)
        cabin = (rng.uniform(0.02, 0.06), rng.uniform(0.76, 0.82))
        belt = rng.uniform(0.48, 0.55)
    wheel_radius_m = {"sedan": (0.30, 0.34), "suv": (0.35, 0.39), "van": (0.33, 0.37)}[style]
    return {
        "style": style, "length_m": float(length), "width_m": float(width),
        "height_m": float(height),
        "cabin_start": float(cabin[0]), "cabin_end": float(cabin[1]), "belt": float(belt),
        "wheel_radius_m": float(rng.uniform(*wheel_radius_m)),
        "wheelbase_frac": float(rng.uniform(0.58, 0.64)),
        "clearance_m": float(rng.uniform(0.13, 0.22) if style != "sedan"
                             else rng.uniform(0.11, 0.16)),
        "windshield_rake": float(rng.uniform(0.45, 0.75) if style != "van"
                                 else rng.uniform(0.25, 0.45)),
        "rear_rake": float(rng.uniform(0.35, 0.7) if style == "sedan"
                           else rng.uniform(0.05, 0.2)),
        "cargo_windows": bool(style != "van" or rng.uniform() < 0.4),
        "lights_on": False,
    }


def car_materials(rng: np.random.Generator, lights: tuple | None) -> dict:
    """Materials of a car; ``lights`` = (headlight, taillight) emission when they are on
    (one pair per scene, so that the renderer merges all car lights into few emitters)."""
    paint = _car_paint(rng)
    tyre = Material("rubber", jitter_color(rng, (0.025, 0.025, 0.027), 0.1))
    rim = Material("metal", jitter_color(rng, (0.6, 0.6, 0.62), 0.15)) if rng.uniform() < 0.7 \
        else Material("plastic", (0.03, 0.03, 0.03))
    trim = Material("plastic", jitter_color(rng, (0.03, 0.03, 0.032), 0.2)) \
        if rng.uniform() < 0.7 else paint
    head_em, tail_em = lights if lights else (None, None)
    return {
        "body": paint,
        "glass": Material("glass", (0.9, 0.9, 0.9)),
        "interior": Material("matte", jitter_color(rng, (0.03, 0.03, 0.03), 0.2)),
        "tyre": tyre, "rim": rim, "trim": trim,
        "headlight": Material("lamp" if head_em else "plastic", (0.8, 0.8, 0.78), head_em),
        "taillight": Material("lamp" if tail_em else "plastic", (0.45, 0.02, 0.02), tail_em),
        "plate": Material("matte", (0.75, 0.75, 0.72)),
    }


def sample_person_shape(rng: np.random.Generator, height_m: float, posture: str) -> dict:
    """Shape parameters of a person ``height_m`` tall: gait phase, build, clothes, hair."""
    return {
        "height_m": float(height_m),
        "posture": posture,  # standing | walking | riding
        "phase": float(rng.uniform(0.0, 2 * math.pi)),
        "stride": float(rng.uniform(0.7, 1.0)),
        "build": float(rng.uniform(0.85, 1.2)),  # girth scale
        "shoulder": float(rng.uniform(0.22, 0.26)),  # shoulder width / height
        "arm_spread_deg": float(rng.uniform(3.0, 12.0)),
        "sleeves": "long" if rng.uniform() < 0.55 else "short",
        "legwear": ["trousers", "shorts", "skirt"][int(rng.choice(3, p=[0.7, 0.15, 0.15]))],
        "hair": ["short", "long", "none", "hat"][int(rng.choice(4, p=[0.5, 0.3, 0.1, 0.1]))],
        "backpack": bool(rng.uniform() < 0.2),
        "head_scale": float(rng.uniform(0.95, 1.06)),
    }


def person_materials(rng: np.random.Generator) -> dict:
    """Materials of a person: skin, clothes (top, bottom, bag), hair and shoes."""
    top = _cloth(rng, 0.6)
    bottom = _cloth(rng, 0.9) if rng.uniform() < 0.6 else \
        Material("cloth", jitter_color(rng, srgb_to_linear((0.18, 0.24, 0.40)), 0.12))  # jeans
    return {
        "skin": _skin(rng), "top": top, "bottom": bottom, "hair": _hair(rng),
        "shoes": Material("rubber", jitter_color(rng, (0.03, 0.03, 0.03), 0.5)),
        "bag": _cloth(rng, 1.0),
    }


def sample_bicycle_shape(rng: np.random.Generator) -> dict:
    """Shape parameters of a bicycle (metres): wheels, frame style, seat and bar."""
    return {
        "wheel_radius_m": float(rng.uniform(0.31, 0.355)),
        "wheelbase_m": float(rng.uniform(1.0, 1.12)),
        "frame": ["diamond", "step_through", "sloping"][int(rng.choice(3, p=[0.5, 0.25, 0.25]))],
        "seat_height_m": float(rng.uniform(0.85, 1.0)),
        "bar_height_m": float(rng.uniform(0.95, 1.12)),
        "bar_width_m": float(rng.uniform(0.5, 0.64)),
        "spokes": int(rng.choice([12, 16, 18])),
        "crank_phase": float(rng.uniform(0.0, 2 * math.pi)),
        "basket": bool(rng.uniform() < 0.15),
    }


def bicycle_materials(rng: np.random.Generator) -> dict:
    """Materials of a bicycle: frame paint (black / white or a colour), tyres, metal, saddle."""
    if rng.uniform() < 0.35:
        frame = Material("paint", jitter_color(rng, (0.02, 0.02, 0.02) if rng.uniform() < 0.5
                                               else (0.7, 0.7, 0.7), 0.1))
    else:
        frame = Material("paint", hsv_color(rng.uniform(), rng.uniform(0.5, 1.0),
                                            rng.uniform(0.3, 0.9)))
    return {
        "frame": frame,
        "tyre": Material("rubber", (0.025, 0.025, 0.025)),
        "metal": Material("metal", jitter_color(rng, (0.55, 0.55, 0.57), 0.1)),
        "saddle": Material("plastic", jitter_color(rng, (0.02, 0.02, 0.02), 0.3)),
    }
