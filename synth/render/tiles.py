"""Procedural texture tiles (numpy + scipy.ndimage): asphalt, pavers, facades, car paint,
clothing, and the asset library's own textures resampled into a tile.

Every generator is a pure function of its arguments: the scene's texture generator ``rng``
(one ``numpy.random.Generator``, passed down; each call draws from it in a fixed order),
the tile size ``n`` (texels per side) and the material's linear-RGB colour ``tint``. It
returns an ``n x n x 3`` float32 albedo tile, linear RGB, **row 0 at the tile's bottom**
(``t = 0``; Mitsuba's bitmap lookup puts ``v = 0`` at row 0) and column 0 at ``s = 0``,
every texel inside :data:`synth.scene.objects.ALBEDO_RANGE` (the reflectance bounds the
renderer's flat colours obey). Tiles that repeat across a surface (asphalt, pavers) wrap
seamlessly.

>>> rng = np.random.default_rng(0)
>>> t = asphalt_tile(rng, 32, (0.08, 0.08, 0.085), "manhole")
>>> t.shape, t.dtype.name, bool(t.min() >= ALBEDO_RANGE[0] and t.max() <= ALBEDO_RANGE[1])
((32, 32, 3), 'float32', True)
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from scipy import ndimage

from ..scene.objects import ALBEDO_RANGE, hsv_color

ASPHALT_VARIANTS = ("cracks", "patch", "manhole", "worn")
PAVER_PATTERNS = ("square", "running_bond")
CLOTH_PATTERNS = ("plain", "stripes", "checks", "dots", "heather")
FACADE_STOREYS = ("upper", "shop", "door")
ROAD_DUST = np.array([0.13, 0.11, 0.085])


def finish(tile: np.ndarray, tint: Sequence[float] | None = None) -> np.ndarray:
    """``tile`` (n x n x 3, or n x n: a brightness factor) times ``tint``, clipped to
    :data:`ALBEDO_RANGE`, as float32."""
    t = np.asarray(tile, np.float64)
    if t.ndim == 2:
        t = t[..., None] * np.ones(3)
    if tint is not None:
        t = t * np.asarray(tint, np.float64)
    return np.clip(t, *ALBEDO_RANGE).astype(np.float32)


def smooth_noise(rng: np.random.Generator, n: int, sigma_px: float) -> np.ndarray:
    """Tileable Gaussian-smoothed white noise (n x n), zero mean, unit standard deviation."""
    field = ndimage.gaussian_filter(rng.standard_normal((n, n)), sigma_px, mode="wrap")
    return (field - field.mean()) / max(float(field.std()), 1e-12)


def _grid(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Texel-centre coordinates ``(s, t)`` in [0, 1], each n x n (rows: t, columns: s)."""
    c = (np.arange(n) + 0.5) / n
    return np.meshgrid(c, c, indexing="xy")


def _crack_mask(rng: np.random.Generator, n: int, count: int) -> np.ndarray:
    """``count`` wandering cracks (random walks with slowly turning heading, wrapping)."""
    mask = np.zeros((n, n), bool)
    for _ in range(count):
        y, x = rng.uniform(0, n, 2)
        heading = rng.uniform(0, 2 * math.pi)
        for _step in range(int(n * rng.uniform(0.4, 1.0))):
            heading += rng.normal(0.0, 0.35)
            x, y = (x + math.cos(heading)) % n, (y + math.sin(heading)) % n
            mask[int(y), int(x)] = True
    return mask


def asphalt_tile(rng: np.random.Generator, n: int, tint: Sequence[float], variant: str
                 ) -> np.ndarray:
    """Asphalt: aggregate speckle over a slow tonal variation, with ``variant`` one of
    :data:`ASPHALT_VARIANTS`: ``cracks`` (1-3 dark wandering cracks and oil stains),
    ``patch`` (a rectangular repair, darker or lighter, with a sealed seam), ``manhole`` (a
    cast-iron cover, 0.6 m on a 4 m tile: dark disc, bright rim, grid), ``worn`` (paler,
    polished wheel tracks); every variant scaled to a median of 1 x tint. Albedo: tint x
    0.45-1.6 (about 0.03-0.15 for the sampled asphalt tints of ~0.08)."""
    s, t = _grid(n)
    factor = 1.0 + 0.10 * smooth_noise(rng, n, n / 8) + 0.12 * rng.standard_normal((n, n))
    if variant == "cracks":
        cracks = ndimage.binary_dilation(_crack_mask(rng, n, int(rng.integers(1, 4))),
                                         iterations=int(rng.integers(0, 2)))
        factor = np.where(cracks, factor * 0.45, factor)
        stains = smooth_noise(rng, n, n / 14) > 1.6
        factor = np.where(stains, factor * 0.7, factor)
    elif variant == "patch":
        s0, t0 = rng.uniform(0.05, 0.5, 2)
        s1, t1 = s0 + rng.uniform(0.25, 0.45), t0 + rng.uniform(0.25, 0.45)
        inside = (s >= s0) & (s <= s1) & (t >= t0) & (t <= t1)
        seam = inside & ~((s >= s0 + 1.5 / n) & (s <= s1 - 1.5 / n)
                          & (t >= t0 + 1.5 / n) & (t <= t1 - 1.5 / n))
        factor = np.where(inside, factor * rng.uniform(0.7, 1.35), factor)
        factor = np.where(seam, factor * 0.5, factor)
    elif variant == "manhole":
        r = np.hypot(s - 0.5, t - 0.5)
        radius = 0.075
        lid = r < radius
        grid = (np.sin(s * n * 1.6) > 0.6) | (np.sin(t * n * 1.6) > 0.6)
        iron = np.where(grid, 0.11, 0.06) / max(float(np.mean(tint)), 1e-3)
        factor = np.where(lid, iron, factor)
        factor = np.where((r >= radius) & (r < radius + 1.2 / n), 1.6, factor)
    elif variant == "worn":
        tracks = np.exp(-((s % 0.5 - 0.25) / 0.08) ** 2)
        factor = factor * (1.0 + 0.15 * tracks)
    else:
        raise ValueError(f"asphalt variant {variant!r} is not one of {ASPHALT_VARIANTS}")
    factor = factor / np.median(factor)  # neighbouring cells of any variants match in tone
    return finish(np.clip(factor, 0.45, 1.6), tint)


def paver_tile(rng: np.random.Generator, n: int, tint: Sequence[float], pattern: str
               ) -> np.ndarray:
    """Sidewalk pavers: 4 x 4 square slabs or 8 rows of running-bond bricks
    (``pattern`` in :data:`PAVER_PATTERNS`), joints darker (x 0.55), each paver's
    brightness jittered (x exp N(0, 0.08)), fine speckle and a few stains (x 0.75). Tiles
    wrap. Albedo: tint x 0.5-1.3 (about 0.15-0.6 for the sampled sidewalk tints)."""
    s, t = _grid(n)
    rows = 4 if pattern == "square" else 8
    cols = 4
    row = np.floor(t * rows).astype(int)
    offset = 0.5 * (row % 2) / cols if pattern == "running_bond" else 0.0
    col = np.floor((s + offset) * cols).astype(int) % cols
    joint_s = np.abs(((s + offset) * cols + 0.5) % 1.0 - 0.5) > 0.5 - 0.9 * cols / n
    joint_t = np.abs((t * rows + 0.5) % 1.0 - 0.5) > 0.5 - 0.9 * rows / n
    brightness = np.exp(rng.normal(0.0, 0.08, (rows, cols)))[row % rows, col]
    factor = brightness * (1.0 + 0.06 * rng.standard_normal((n, n)))
    factor = np.where(joint_s | joint_t, 0.55, factor)
    factor = np.where(smooth_noise(rng, n, n / 12) > 1.7, factor * 0.75, factor)
    return finish(np.clip(factor, 0.5, 1.3), tint)


def concrete_tile(rng: np.random.Generator, n: int, tint: Sequence[float]) -> np.ndarray:
    """Plain concrete (curbs): mottling and speckle. Albedo: tint x 0.75-1.2."""
    factor = 1.0 + 0.06 * smooth_noise(rng, n, n / 10) + 0.05 * rng.standard_normal((n, n))
    return finish(np.clip(factor, 0.75, 1.2), tint)


def _wall(rng: np.random.Generator, n: int, brick: bool, rows_per_tile: int) -> np.ndarray:
    """A wall's brightness (n x n): brick courses with mortar, or mottled plaster."""
    s, t = _grid(n)
    factor = 1.0 + 0.05 * smooth_noise(rng, n, n / 10) + 0.04 * rng.standard_normal((n, n))
    if brick:
        row = np.floor(t * rows_per_tile).astype(int)
        u = s * rows_per_tile / 3.0 + 0.5 * (row % 2)
        mortar = (np.abs((t * rows_per_tile) % 1.0 - 0.5) > 0.38) | (np.abs(u % 1.0 - 0.5) > 0.46)
        factor = factor * np.exp(rng.normal(0.0, 0.07, (rows_per_tile, 1)))[row % rows_per_tile, 0]
        factor = np.where(mortar, 1.25, factor)
    return factor


def facade_tile(rng: np.random.Generator, n: int, tint: Sequence[float],
                window: Sequence[float] | None, storey: str, brick: bool) -> np.ndarray:
    """One bay of one storey of a facade: a brick or plaster wall (only that when
    ``window`` is None) around the window ``window = (s0, s1, t0, t1)`` (the window
    geometry sits there in front of the wall),
    with ``storey`` in :data:`FACADE_STOREYS`: ``upper`` (a frame around the window, a
    sill below it and a weathering streak under the sill), ``shop`` (a shop front: dark
    pilasters, a coloured signage band above the display window with light lettering
    blocks, a kick plate below) or ``door`` (a framed doorway and a step). Albedo: tint x
    0.35-1.3 for the wall (0.1-0.9 for the facade tints); signage colours 0.05-0.7."""
    s, t = _grid(n)
    factor = _wall(rng, n, brick, 12)
    rgb = factor[..., None] * np.asarray(tint, np.float64)
    if window is None:
        return finish(rgb)
    s0, s1, t0, t1 = window
    frame_w = 0.035
    around = (s >= s0 - frame_w) & (s <= s1 + frame_w) & (t >= t0 - frame_w) & (t <= t1 + frame_w)
    frame_tone = np.asarray(tint) * (0.6 if rng.uniform() < 0.5 else 1.25)
    if storey == "upper":
        rgb[around] = frame_tone
        sill = (s >= s0 - 2 * frame_w) & (s <= s1 + 2 * frame_w) & (t >= t0 - 2.2 * frame_w) \
            & (t < t0 - frame_w)
        rgb[sill] = np.asarray(tint) * 1.3
        streak = (s >= s0) & (s <= s1) & (t < t0 - 2.2 * frame_w)
        depth = np.clip((t0 - 2.2 * frame_w - t) / 0.35, 0.0, 1.0)
        rgb = np.where(streak[..., None], rgb * (0.7 + 0.3 * depth)[..., None], rgb)
    elif storey == "shop":
        band = (t > t1 + frame_w) & (t < min(t1 + 0.22, 0.97))
        sign = np.asarray(hsv_color(rng.uniform(), rng.uniform(0.4, 0.9), rng.uniform(0.3, 0.8)))
        rgb[band] = sign
        letters = band & (np.sin(s * n * rng.uniform(0.9, 1.6)) > 0.3) \
            & (np.abs(t - (t1 + 0.11)) < 0.04) & (s > 0.2) & (s < 0.8)
        rgb[letters] = 0.8
        rgb[around & ~band] = np.asarray(tint) * 0.35
        rgb[(t < t0 - frame_w) & (s >= s0 - frame_w) & (s <= s1 + frame_w)] = np.asarray(tint) * 0.5
    elif storey == "door":
        rgb[around] = frame_tone
        rgb[(t < 0.06) & (s > s0 - 0.1) & (s < s1 + 0.1)] = np.asarray(tint) * 1.2
    else:
        raise ValueError(f"facade storey {storey!r} is not one of {FACADE_STOREYS}")
    return finish(np.clip(rgb, 0.0, None))


def paint_tile(rng: np.random.Generator, n: int, tint: Sequence[float]) -> np.ndarray:
    """A car's paint seen from the side (``s`` rear to front, ``t`` ground to roof):
    road dirt rising from the sills (towards :data:`ROAD_DUST` over the lower 25-45 %,
    its reach and strength drawn per car), faint mottling and a few light scratches.
    Albedo: between the tint and road dust (0.085-0.13), x 0.9-1.1."""
    _, t = _grid(n)
    height = rng.uniform(0.25, 0.45)
    amount = rng.uniform(0.2, 0.8)
    dirt = amount * np.clip(1.0 - t / height, 0.0, 1.0) ** 2
    dirt = np.clip(dirt * (1.0 + 0.5 * smooth_noise(rng, n, n / 16)), 0.0, 1.0)
    rgb = (1.0 - dirt[..., None]) * np.asarray(tint) + dirt[..., None] * ROAD_DUST
    rgb = rgb * (1.0 + 0.03 * smooth_noise(rng, n, n / 6))[..., None]
    scratches = _crack_mask(rng, n, int(rng.integers(0, 3))) & (t > 0.3) & (t < 0.7)
    rgb[scratches] = np.clip(rgb[scratches] * 1.6 + 0.05, 0.0, 0.9)
    return finish(rgb)


def cloth_tile(rng: np.random.Generator, n: int, tint: Sequence[float], pattern: str
               ) -> np.ndarray:
    """A garment's fabric (``s`` across, ``t`` up the body part) with ``pattern`` in
    :data:`CLOTH_PATTERNS`: ``plain`` (weave texture), ``stripes`` (horizontal, 3-10 per
    tile), ``checks``, ``dots`` or ``heather`` (mottled). The second colour is a darker or
    lighter shade of the tint or another hue. Albedo: the tint and its second colour
    (0.02-0.8, as :func:`synth.scene.objects` draws cloth) x 0.85-1.15."""
    s, t = _grid(n)
    tint = np.asarray(tint, np.float64)
    if rng.uniform() < 0.5:
        other = tint * rng.uniform(0.3, 0.6) if tint.mean() > 0.15 else np.minimum(tint * 4 + 0.1, 0.85)
    else:
        other = np.asarray(hsv_color(rng.uniform(), rng.uniform(0.2, 0.8), rng.uniform(0.3, 0.95)))
    weave = 1.0 + 0.07 * rng.standard_normal((n, n))
    if pattern == "plain":
        mix = np.zeros((n, n))
    elif pattern == "stripes":
        k = int(rng.integers(3, 11))
        mix = ((t * k) % 1.0 < rng.uniform(0.2, 0.5)).astype(float)
    elif pattern == "checks":
        k = int(rng.integers(3, 8))
        mix = 0.5 * (((s * k) % 1.0 < 0.5).astype(float) + ((t * k) % 1.0 < 0.5).astype(float))
    elif pattern == "dots":
        k = int(rng.integers(4, 9))
        mix = (np.hypot((s * k) % 1.0 - 0.5, (t * k) % 1.0 - 0.5) < 0.2).astype(float)
    elif pattern == "heather":
        mix = np.clip(0.5 + 0.4 * smooth_noise(rng, n, 1.0), 0.0, 1.0)
    else:
        raise ValueError(f"cloth pattern {pattern!r} is not one of {CLOTH_PATTERNS}")
    rgb = ((1.0 - mix)[..., None] * tint + mix[..., None] * other) * weave[..., None]
    return finish(rgb)


def srgb_decode(u8: np.ndarray) -> np.ndarray:
    """8-bit sRGB values to linear [0, 1]."""
    c = np.asarray(u8, np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def image_tile(rgba: np.ndarray, n: int, mean_color: Sequence[float]) -> np.ndarray:
    """A library texture (an ``H x W x 3|4`` uint8 image, row 0 at the top, as PNGs store
    it) as an ``n x n`` tile: sRGB-decoded, texels under 50 % alpha replaced by the mean
    colour of the opaque ones (the renderer has no cut-outs: a leaf card shows its leaves'
    mean colour there), resampled (area means over whole blocks of texels, then linear
    interpolation to ``n``), flipped so that row 0 is the bottom (OBJ: ``v = 0`` at the
    image's bottom row) and scaled per channel so that its mean is ``mean_color`` (the
    manifest's colour of the part, Kd x the texture's mean linear colour: what the flat
    rendering shows). Albedo: the image's own pattern around that mean, clipped to
    :data:`ALBEDO_RANGE`."""
    img = np.asarray(rgba)
    lin = srgb_decode(img[..., :3])
    alpha = img[..., 3] / 255.0 if img.shape[-1] == 4 else np.ones(img.shape[:2])
    opaque = alpha >= 0.5
    fill = lin[opaque].mean(axis=0) if opaque.any() else lin.reshape(-1, 3).mean(axis=0)
    lin = np.where(opaque[..., None], lin, fill)
    block = max(1, min(lin.shape[0], lin.shape[1]) // n)
    h, w = (lin.shape[0] // block) * block, (lin.shape[1] // block) * block
    lin = lin[:h, :w].reshape(h // block, block, w // block, block, 3).mean(axis=(1, 3))
    zoomed = ndimage.zoom(lin, (n / lin.shape[0], n / lin.shape[1], 1), order=1,
                          grid_mode=True, mode="grid-mirror")[::-1]
    scale = np.asarray(mean_color, np.float64) / np.maximum(zoomed.reshape(-1, 3).mean(axis=0),
                                                            1e-6)
    return finish(zoomed * scale)
