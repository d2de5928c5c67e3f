"""How the renderer spends its samples and what noise they leave, without Mitsuba.

Motion blur: the shutter interval is cut into sub-frames (:func:`plan_subframes`) that
share the ``spp`` samples. Every sub-frame is rendered as two parts with independent
seeds; their difference measures the Monte Carlo noise floor (:func:`noise_floor`),
before and after :func:`denoise` (Intel Open Image Denoise). Luminance in cd/m^2
(:func:`synth.units.luminance_cd_m2`).
"""

from __future__ import annotations

import math

import numpy as np

from ..units import luminance_cd_m2
from .determinism import round_significand


def blur_px(scene, width: int, height: int) -> float:
    """Largest image-space displacement (px) of a moving object over the exposure."""
    cam = scene.camera
    t = cam.exposure_time_s
    worst = 0.0
    for obj in scene.objects:
        if not obj.moving:
            continue
        h = float(obj.params.get("height_m", 1.0))
        p = np.asarray(obj.pose.position_m) + np.array([0.0, 0.5 * h, 0.0])
        v = np.asarray(obj.velocity_m_s)
        uv, depth = cam.project(np.stack([p - v * t / 2, p + v * t / 2]), width, height)
        if (depth > 0.1).all():
            worst = max(worst, float(np.linalg.norm(uv[1] - uv[0])))
    return worst


def plan_subframes(scene, width: int, height: int, spp: int, subframe_blur_px: float,
                   max_subframes: int) -> tuple[int, list[list[int]], float]:
    """Sub-frames and samples: ``(K, [[n_a, n_b] per sub-frame], blur_px)``.

    K grows with the blur length (one sub-frame per ``subframe_blur_px``), capped by
    ``max_subframes`` and by ``spp / 2``; the ``spp`` samples are split between the two
    parts (one part when ``spp`` is 1) and each part's samples between the K sub-frames
    in power-of-two counts (:func:`power_of_two_split`), so that every sub-frame of a part
    is one ``mi.render`` call (:func:`synth.determinism.spp_chunks`). Each sub-frame
    weighs 1 / K in the image whatever its count.
    """
    blur = blur_px(scene, width, height)
    k = max(1, math.ceil(blur / subframe_blur_px)) if blur > 0 else 1
    k = min(k, max_subframes, max(1, spp // 2))
    parts = 2 if spp >= 2 else 1
    per_part = [spp - spp // 2, spp // 2] if parts == 2 else [spp]
    columns = [power_of_two_split(n, k) for n in per_part]
    return k, [[col[i] for col in columns] for i in range(k)], blur


def power_of_two_split(n: int, k: int) -> list[int]:
    """``n`` samples as ``k`` counts that are powers of two where they can be (largest
    first): the binary digits of ``n``, the largest halved until there are ``k``.

    >>> power_of_two_split(16, 5), power_of_two_split(16, 1), power_of_two_split(12, 3)
    ([4, 4, 4, 2, 2], [16], [4, 4, 4])
    >>> power_of_two_split(7, 2)  # more binary digits than sub-frames: an even split
    [4, 3]
    """
    pieces = [1 << b for b in reversed(range(n.bit_length())) if n >> b & 1]
    if len(pieces) > k:
        return [n // k + (1 if i < n % k else 0) for i in range(k)]
    while len(pieces) < k:
        pieces.sort(reverse=True)
        if pieces[0] == 1:
            break
        big = pieces.pop(0)
        pieces += [big // 2, big // 2]
    pieces.sort(reverse=True)
    return pieces + [0] * (k - len(pieces))


def noise_floor(a: np.ndarray, b: np.ndarray, mask: np.ndarray | None = None,
                n_a: int = 1, n_b: int = 1) -> dict:
    """Monte Carlo noise of the sample-weighted mean of two independent renders.

    ``a`` and ``b`` are unbiased estimates of the same image with ``n_a`` and ``n_b``
    samples per pixel. The error of their mean ``m = (n_a a + n_b b) / (n_a + n_b)`` has
    the distribution of ``(a - b) sqrt(n_a n_b) / (n_a + n_b)``, so the median of
    ``|Y_a - Y_b| sqrt(n_a n_b) / (n_a + n_b) / Y_m`` (luminance) is the median
    per-pixel relative error of ``m``. ``mask`` selects the pixels (default: all with
    signal).

    >>> rng = np.random.default_rng(0)
    >>> grey = np.ones((300, 300, 3))  # a grey image with 10 % noise per render
    >>> a = grey * (1 + rng.normal(0, 0.1, (300, 300, 1)))
    >>> b = grey * (1 + rng.normal(0, 0.1, (300, 300, 1)))
    >>> expected = 0.6745 * 0.1 / np.sqrt(2)  # median |error| of the mean of the two
    >>> round(float(noise_floor(a, b)["median_rel_error"] / expected), 1)
    1.0
    """
    ya = luminance_cd_m2(a)
    yb = luminance_cd_m2(b)
    ym = (n_a * ya + n_b * yb) / (n_a + n_b)
    ok = ym > 1e-12 * max(float(np.abs(ym).max()), 1e-30)
    if mask is not None:
        ok &= mask
    if not ok.any():
        return {"median_rel_error": None, "p90_rel_error": None, "pixels": 0}
    rel = np.abs(ya - yb)[ok] * (math.sqrt(n_a * n_b) / (n_a + n_b)) / ym[ok]
    return {
        "median_rel_error": round(float(np.median(rel)), 6),
        "p90_rel_error": round(float(np.percentile(rel, 90)), 6),
        "pixels": int(ok.sum()),
    }


def mean_of_parts(acc: list, counts: list) -> tuple[np.ndarray, list[int], int]:
    """The image from its parts: ``(radiance, samples per part, non-finite pixels)``.

    ``acc``: one H x W x 3 mean per part; ``counts``: ``[[n_a, n_b] per sub-frame]``.
    The radiance (float32) is the sample-weighted mean, non-finite values set to 0,
    clipped at 0 and rounded (:func:`synth.render.determinism.round_significand`).
    """
    parts = len(acc)
    n_parts = [sum(c[h] for c in counts) for h in range(parts)]
    radiance = sum(a * (n / sum(n_parts)) for a, n in zip(acc, n_parts)).astype(np.float32)
    bad = ~np.isfinite(radiance)
    nonfinite = int(bad.any(axis=-1).sum())
    radiance[bad] = 0.0
    return round_significand(np.maximum(radiance, 0.0)), n_parts, nonfinite


def raw_noise(acc: list, geometry: np.ndarray, n_parts: list, spp: int
              ) -> tuple[dict, tuple | None]:
    """The noise-floor record of the undenoised image (``raw``: None with one part) and
    the two rounded parts (None with one part)."""
    noise: dict = {
        "method": "median over pixels showing geometry of |Y_a - Y_b| sqrt(n_a n_b) / "
                  "(n_a + n_b) / Y, with a and b two renders with independent seeds and "
                  "n_a + n_b = spp samples (= median relative error of the image)",
        "spp": spp,
        "raw": None,
    }
    halves = None
    if len(acc) == 2:
        halves = tuple(round_significand(np.nan_to_num(x).astype(np.float32)) for x in acc)
        noise["raw"] = noise_floor(*halves, geometry, n_parts[0], n_parts[1])
    return noise, halves


def denoise(radiance: np.ndarray, albedo: np.ndarray, normal: np.ndarray,
            halves: tuple | None, geometry: np.ndarray, n_parts: list, noise: dict,
            measure_parts: bool = True, clean_aux: bool = False) -> np.ndarray:
    """The denoised radiance (H x W x 3 float32, finite, >= 0), guided by the ``albedo``
    and ``normal`` AOVs; with ``measure_parts`` (and two parts in ``halves``) also
    records the denoised noise floor in ``noise``. ``clean_aux``: Open Image Denoise's
    ``cleanAux`` (the guides are taken as noise-free: not prefiltered, followed closely)."""
    import pyoidn

    den = pyoidn.denoise(radiance, albedo, normal, hdr=True, quality="high",
                         clean_aux=clean_aux)
    if halves is not None and measure_parts:
        da, db = (pyoidn.denoise(np.maximum(x, 0.0), albedo, normal, hdr=True,
                                 quality="high", clean_aux=clean_aux) for x in halves)
        half = noise_floor(da, db, geometry, n_parts[0], n_parts[1])
        noise["denoised_parts"] = half
        # The denoised parts have about spp/2 samples each; with residual noise
        # falling as 1/sqrt(samples), the full-spp denoised image has about this
        # noise (an estimate: a denoiser's error is not purely random).
        if half["median_rel_error"] is not None:
            noise["denoised"] = {
                "median_rel_error": half["median_rel_error"],
                "p90_rel_error": half["p90_rel_error"],
                "estimate": "same formula on the two denoised parts",
            }
    return np.maximum(np.nan_to_num(den, nan=0.0, posinf=0.0), 0.0).astype(np.float32)
