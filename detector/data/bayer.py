"""Bayer mosaics: the paper's phase-preserving down-sampling, packing, flips and crops.

All functions are pure and work on ``H x W`` mosaics (numpy arrays; the packing, flip and
crop helpers also take torch tensors with leading dimensions ``... x H x W``). Site
``(row, col)`` of a mosaic has the colour ``pattern[2 * (row % 2) + (col % 2)]``; every
mosaic this project stores or feeds to a model is ``"RGGB"`` (site (0, 0) red).

:func:`downsample_bayer` is the Bayer-preserving D x down-sampling of "Enhanced Object
Detection by Integrating Camera Parameters into Raw Image-Based Faster R-CNN": crop, then
every ``2D x 2D`` block becomes one ``2 x 2`` RGGB cell whose sites are the means of the
photosites of their own colour inside their ``D x D`` quadrant.
"""

from __future__ import annotations

from typing import Literal, Sequence

import numpy as np

CFAPattern = Literal["RGGB", "GRBG", "GBRG", "BGGR"]
PATTERNS: tuple[str, ...] = ("RGGB", "GRBG", "GBRG", "BGGR")
#: Paper's crop of PASCAL RAW's 4012 x 6034 mosaics to 4000 x 6000:
#: rows dropped at top, bottom, columns dropped at left, right.
PAPER_CROP: tuple[int, int, int, int] = (6, 6, 16, 18)
#: Names of the four planes of :func:`pack_rggb`, in order.
PACKED_PLANES: tuple[str, ...] = ("R", "G1", "G2", "B")


def red_offset(pattern: str) -> tuple[int, int]:
    """(row, column) of the red site inside the 2 x 2 cell of ``pattern``.

    >>> red_offset("GRBG"), red_offset("BGGR")
    ((0, 1), (1, 1))
    """
    if pattern not in PATTERNS:
        raise ValueError(f"unknown CFA pattern {pattern!r}; expected one of {', '.join(PATTERNS)}")
    k = pattern.index("R")
    return k // 2, k % 2


def rggb_crop(pattern: str, crop: Sequence[int] = PAPER_CROP,
              shape: tuple[int, int] | None = None) -> tuple[int, int, int, int]:
    """The crop to use on a ``pattern`` mosaic so that the cropped mosaic starts on red.

    ``crop`` is given as for an RGGB sensor (top, bottom, left, right; top and left even).
    For another pattern it is shifted by one row and/or one column (down/right when the
    bottom/right margin allows it, else up/left), keeping the cropped size. A mosaic with
    no margin on either side (``crop`` 0 there, e.g. a Raspberry Pi's 640 x 480 GBRG DNG)
    loses its first and, to keep the size even, its last row (or column): the cropped size
    shrinks by 2 on that axis.

    >>> rggb_crop("RGGB"), rggb_crop("GRBG"), rggb_crop("BGGR")
    ((6, 6, 16, 18), (6, 6, 17, 17), (7, 5, 17, 17))
    >>> rggb_crop("GBRG", (0, 0, 0, 0)), rggb_crop("BGGR", (0, 0, 0, 0))
    ((1, 1, 0, 0), (1, 1, 1, 1))
    """
    dr, dc = red_offset(pattern)
    top, bottom, left, right = check_crop(crop)
    if top % 2 or left % 2:
        raise ValueError(f"crop {tuple(crop)} breaks the 2 x 2 Bayer phase: the rows dropped at "
                         "the top and the columns dropped at the left must be even")

    def shift(a: int, b: int, d: int, what: str) -> tuple[int, int]:
        if d == 0:
            return a, b
        if b >= 1:
            return a + 1, b - 1
        if a >= 1:
            return a - 1, b + 1
        return a + 1, b + 1  # no margin: drop the first and the last row / column

    top, bottom = shift(top, bottom, dr, "row")
    left, right = shift(left, right, dc, "column")
    return top, bottom, left, right


def fit_crop(shape: tuple[int, int], factor: int, crop: Sequence[int] = PAPER_CROP,
             pattern: str = "RGGB") -> tuple[int, int, int, int]:
    """``crop`` (RGGB terms, as :func:`rggb_crop` takes it) when, on a ``pattern`` mosaic of
    ``shape`` (H, W), it leaves sides that are multiples of ``2 * factor``; else a centred
    crop (even top and left) that does, for cameras other than PASCAL RAW's.

    Where ``pattern`` needs a one-row (column) shift and the sensor has no spare rows
    (H a multiple of ``2 * factor``), one block of ``2 * factor`` rows is given up so the
    shifted crop still fits.

    >>> fit_crop((4012, 6034), 10, (6, 6, 16, 18))
    (6, 6, 16, 18)
    >>> fit_crop((2328, 3516), 10, (6, 6, 16, 18))
    (4, 4, 8, 8)
    >>> fit_crop((480, 640), 10, (6, 6, 16, 18), "GBRG")
    (10, 10, 0, 0)
    >>> rggb_crop("GBRG", (10, 10, 0, 0))
    (11, 9, 0, 0)
    """
    h, w = shape
    block = 2 * int(factor)
    dr, dc = red_offset(pattern)

    def fits(c: Sequence[int]) -> bool:
        top, bottom, left, right = rggb_crop(pattern, c)
        hc, wc = h - top - bottom, w - left - right
        return hc >= block and wc >= block and hc % block == 0 and wc % block == 0

    if fits(crop):
        return tuple(int(v) for v in crop)  # type: ignore[return-value]

    def centred(n: int, shifted: int) -> tuple[int, int]:
        extra = n % block
        if shifted and extra < 1:
            extra += block
        lo = (extra // 2) & ~1
        return lo, extra - lo

    return (*centred(h, dr), *centred(w, dc))


def check_crop(crop: Sequence[int]) -> tuple[int, int, int, int]:
    try:
        vals = tuple(int(v) for v in crop)
        ok = len(vals) == 4 and all(int(v) == v for v in crop)
    except (TypeError, ValueError):
        ok = False
    if not ok or min(vals) < 0:
        raise ValueError(f"crop must be 4 non-negative integers (top, bottom, left, right), "
                         f"got {crop!r}")
    return vals  # type: ignore[return-value]


def check_factor(factor: int) -> int:
    if isinstance(factor, bool) or not isinstance(factor, (int, np.integer)) or factor < 2 \
            or factor % 2:
        raise ValueError(f"factor must be an even integer >= 2 (each D x D quadrant must hold "
                         f"whole 2 x 2 cells), got {factor!r}")
    return int(factor)


def downsample_bayer(mosaic: np.ndarray, pattern: CFAPattern = "RGGB", factor: int = 10,
                     crop: Sequence[int] = PAPER_CROP) -> np.ndarray:
    """Bayer-preserving ``factor`` x down-sampling of a raw mosaic to an RGGB mosaic.

    Args:
        mosaic: ``H x W`` raw values (any real dtype), colour of site (0, 0) given by
            ``pattern``.
        pattern: the CFA pattern of ``mosaic``. For patterns other than RGGB the crop is
            shifted by one row/column (:func:`rggb_crop`) so the output is RGGB.
        factor: D, even. Each ``D x D`` quadrant of the cropped mosaic becomes one site.
        crop: rows dropped at top, bottom, columns dropped at left, right (RGGB terms; top
            and left even). The cropped size must be a positive multiple of ``2 D``.

    Returns:
        ``(H - top - bottom) / D x (W - left - right) / D`` float32 RGGB mosaic in the
        input's units: site ``(i, j)`` is the mean of the photosites of its own colour in
        rows ``D i .. D i + D - 1`` and columns ``D j .. D j + D - 1`` of the crop
        (``D^2 / 4`` samples for R and B, both greens of every cell, ``D^2 / 2``, for G).

    Raises:
        ValueError: odd factor, crop breaking the phase, a mosaic too small for the crop.

    >>> m = np.tile(np.array([[1, 2], [2, 3]], dtype=np.uint16), (8, 8))  # R=1 G=2 B=3
    >>> downsample_bayer(m, factor=4, crop=(4, 4, 0, 0)).tolist()
    [[1.0, 2.0, 1.0, 2.0], [2.0, 3.0, 2.0, 3.0]]
    """
    mosaic = np.asarray(mosaic)
    factor = check_factor(factor)
    if mosaic.ndim != 2:
        raise ValueError(f"mosaic must be H x W, got shape {mosaic.shape}")
    if not (np.issubdtype(mosaic.dtype, np.integer) or np.issubdtype(mosaic.dtype, np.floating)):
        raise ValueError(f"mosaic must hold real numbers, got dtype {mosaic.dtype}")
    top, bottom, left, right = rggb_crop(pattern, crop)
    H, W = mosaic.shape
    hc, wc = H - top - bottom, W - left - right
    block = 2 * factor
    if hc < block or wc < block or hc % block or wc % block:
        raise ValueError(
            f"a {H} x {W} mosaic cropped by {tuple(crop)} (as {pattern}: "
            f"{(top, bottom, left, right)}) leaves {hc} x {wc} photosites; both sides must be "
            f"positive multiples of 2 x factor = {block}")
    ho, wo = hc // factor, wc // factor
    k = factor // 2  # 2 x 2 cells per quadrant side

    # Accumulate exactly: float32 holds integer sums below 2**24.
    small_ints = (np.issubdtype(mosaic.dtype, np.integer) and mosaic.dtype.itemsize <= 2
                  and 2 * k * k * 65535 < 2 ** 24)
    if small_ints or mosaic.dtype == np.float32:
        acc = np.float32
    else:
        acc = np.float64

    # Stage 1 (rows): full-width rows of the row crop are contiguous, so quadrant row
    # (i, a, p) = crop row D i + 2 a + p is a view; sum the k cells of each row phase p.
    rows = mosaic[top:top + hc]
    if not rows.flags.c_contiguous:
        rows = np.ascontiguousarray(rows)
    r = np.add.reduce(rows.reshape(ho, k, 2 * W), axis=1, dtype=acc).reshape(ho, 2, W)
    # Stage 2 (columns): crop column D j + 2 b + q; sum the k cells of each column phase q.
    c = r[:, :, left:left + wc].reshape(ho, 2, wo, k, 2)
    s = c[:, :, :, 0].copy()
    for b in range(1, k):
        s += c[:, :, :, b]
    # s[i, p, j, q]: sum of the k*k photosites of phase (p, q) in quadrant (i, j); the crop
    # starts on R so phase (0, 0) is R, (0, 1) and (1, 0) are G, (1, 1) is B.
    n_rb, n_g = 1.0 / (k * k), 1.0 / (2 * k * k)
    out = np.empty((ho, wo), dtype=np.float32)
    out[0::2, 0::2] = s[0::2, 0, 0::2, 0] * n_rb
    out[1::2, 1::2] = s[1::2, 1, 1::2, 1] * n_rb
    out[0::2, 1::2] = (s[0::2, 0, 1::2, 1] + s[0::2, 1, 1::2, 0]) * n_g
    out[1::2, 0::2] = (s[1::2, 0, 0::2, 1] + s[1::2, 1, 0::2, 0]) * n_g
    return out


def downsample_bayer_loop(mosaic: np.ndarray, pattern: CFAPattern = "RGGB", factor: int = 10,
                          crop: Sequence[int] = PAPER_CROP) -> np.ndarray:
    """Reference implementation of :func:`downsample_bayer` with plain Python loops.

    Slow (one Python iteration per photosite); for tests and benchmarks only.
    """
    mosaic = np.asarray(mosaic)
    factor = check_factor(factor)
    top, bottom, left, right = rggb_crop(pattern, crop)
    H, W = mosaic.shape
    hc, wc = H - top - bottom, W - left - right
    if hc < 2 * factor or wc < 2 * factor or hc % (2 * factor) or wc % (2 * factor):
        raise ValueError("mosaic too small for the crop and factor")
    out = np.zeros((hc // factor, wc // factor), dtype=np.float64)
    for i in range(hc // factor):
        for j in range(wc // factor):
            want = "RGGB"[2 * (i % 2) + (j % 2)]
            total, count = 0.0, 0
            for y in range(factor * i, factor * i + factor):
                for x in range(factor * j, factor * j + factor):
                    row, col = top + y, left + x
                    if pattern[2 * (row % 2) + (col % 2)] == want:
                        total += float(mosaic[row, col])
                        count += 1
            out[i, j] = total / count
    return out.astype(np.float32)


# -- packing -------------------------------------------------------------------------------

def _is_torch(x) -> bool:
    return type(x).__module__.startswith("torch")


def _check_even(x, what: str = "mosaic") -> None:
    if x.ndim < 2 or x.shape[-1] % 2 or x.shape[-2] % 2:
        raise ValueError(f"{what} must be ... x H x W with even H and W, got shape "
                         f"{tuple(x.shape)}")


def pack_rggb(mosaic):
    """``... x H x W`` RGGB mosaic -> ``... x 4 x H/2 x W/2`` planes R, G1, G2, B.

    G1 is the green beside red (row 0, column 1 of each cell), G2 the green below it.
    Works on numpy arrays and torch tensors.

    >>> m = np.arange(16).reshape(4, 4)
    >>> pack_rggb(m)[:, 0, 0].tolist()
    [0, 1, 4, 5]
    """
    _check_even(mosaic)
    planes = [mosaic[..., 0::2, 0::2], mosaic[..., 0::2, 1::2],
              mosaic[..., 1::2, 0::2], mosaic[..., 1::2, 1::2]]
    if _is_torch(mosaic):
        import torch

        return torch.stack(planes, dim=-3)
    return np.stack(planes, axis=-3)


def unpack_rggb(packed):
    """Inverse of :func:`pack_rggb`: ``... x 4 x h x w`` planes -> ``... x 2h x 2w`` mosaic.

    >>> m = np.arange(24).reshape(4, 6)
    >>> bool((unpack_rggb(pack_rggb(m)) == m).all())
    True
    """
    if packed.ndim < 3 or packed.shape[-3] != 4:
        raise ValueError(f"packed planes must be ... x 4 x h x w, got shape {tuple(packed.shape)}")
    h, w = packed.shape[-2], packed.shape[-1]
    lead = tuple(packed.shape[:-3])
    if _is_torch(packed):
        import torch

        out = torch.empty(lead + (2 * h, 2 * w), dtype=packed.dtype, device=packed.device)
    else:
        out = np.empty(lead + (2 * h, 2 * w), dtype=packed.dtype)
    out[..., 0::2, 0::2] = packed[..., 0, :, :]
    out[..., 0::2, 1::2] = packed[..., 1, :, :]
    out[..., 1::2, 0::2] = packed[..., 2, :, :]
    out[..., 1::2, 1::2] = packed[..., 3, :, :]
    return out


#: Short name for :func:`unpack_rggb`.
unpack = unpack_rggb


# -- phase-preserving geometry -------------------------------------------------------------

def flip_horizontal(mosaic):
    """Mirror a ``... x H x W`` RGGB mosaic left-right and keep it RGGB.

    A plain flip of an even-width RGGB mosaic gives GRBG. Here whole 2 x 2 cells are
    mirrored (cell column ``k`` -> ``W/2 - 1 - k``) and each cell keeps its inner layout,
    so site (0, 0) stays red. Continuous x maps to ``W - x`` (exact for even x, within one
    photosite otherwise). Equivalent to flipping each plane of :func:`pack_rggb`.

    >>> m = np.tile(np.array([[1, 2], [2, 3]]), (2, 3))
    >>> bool((flip_horizontal(m) == m).all())
    True
    """
    _check_even(mosaic)
    W = mosaic.shape[-1]
    cells = mosaic.reshape(tuple(mosaic.shape[:-1]) + (W // 2, 2))
    if _is_torch(mosaic):
        return cells.flip(-2).reshape(mosaic.shape)
    return np.ascontiguousarray(cells[..., ::-1, :]).reshape(mosaic.shape)


def flip_vertical(mosaic):
    """Mirror a ``... x H x W`` RGGB mosaic top-bottom by whole 2 x 2 cells (stays RGGB).

    >>> m = np.tile(np.array([[1, 2], [2, 3]]), (3, 2))
    >>> bool((flip_vertical(m) == m).all())
    True
    """
    _check_even(mosaic)
    H, W = mosaic.shape[-2], mosaic.shape[-1]
    cells = mosaic.reshape(tuple(mosaic.shape[:-2]) + (H // 2, 2, W))
    if _is_torch(mosaic):
        return cells.flip(-3).reshape(mosaic.shape)
    return np.ascontiguousarray(cells[..., ::-1, :, :]).reshape(mosaic.shape)


def crop_mosaic(mosaic, top: int, left: int, height: int, width: int):
    """The ``height x width`` window at (``top``, ``left``) of a ``... x H x W`` mosaic.

    All four must be even so the window keeps the mosaic's Bayer phase.

    >>> crop_mosaic(np.arange(36).reshape(6, 6), 2, 2, 2, 4).tolist()
    [[14, 15, 16, 17], [20, 21, 22, 23]]
    """
    H, W = mosaic.shape[-2], mosaic.shape[-1]
    if any(int(v) != v or v % 2 for v in (top, left, height, width)):
        raise ValueError(f"a Bayer crop needs even offsets and sizes, got top={top} left={left} "
                         f"height={height} width={width}")
    if top < 0 or left < 0 or height <= 0 or width <= 0 or top + height > H or left + width > W:
        raise ValueError(f"crop window top={top} left={left} {height} x {width} does not fit "
                         f"a {H} x {W} mosaic")
    return mosaic[..., top:top + height, left:left + width]
