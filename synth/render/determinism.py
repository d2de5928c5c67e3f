"""Same seed, same bytes: the renderer's guards against thread-schedule-dependent floats.

Used by :mod:`synth.render`, so that a render is the same whatever the process,
kernel-cache state, thread or worker count (docs/rendering.md, "Same seed, same bytes";
``tests/test_determinism.py``):

- scene updates run with Dr.Jit's thread pool at one thread (:func:`jit_thread_count`):
  Mitsuba builds Embree's BVH on that pool, and on several threads the tree (and which of
  two triangles sharing an edge a ray hits) depends on thread scheduling;
- every ``mi.render`` call takes a power-of-two sample count (:func:`spp_chunks`), so that
  no pixel's samples straddle two of Dr.Jit's 16,384-lane blocks, whose atomic film sums
  would otherwise be added in a schedule-dependent order;
- the colour estimate and the denoiser's guides are rounded to :data:`SIGNIFICANT_BITS`
  fraction bits (:func:`round_significand`: relative error <= 1.2e-4, ~800x below the
  Monte Carlo noise of a raw 64-spp render) before the denoiser, or without denoising
  before the sensor model, as a guard against any remaining ulp-level drift. Open Image
  Denoise itself is deterministic on one kind of CPU, given the same inputs.
"""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np

#: Significand bits kept of the images the path tracer hands on (:func:`round_significand`).
SIGNIFICANT_BITS = 12


def round_significand(x: np.ndarray, bits: int = SIGNIFICANT_BITS) -> np.ndarray:
    """``x`` as float32 with only ``bits`` of the 23 fraction bits kept (round half to even).

    The step is ``2**-bits`` of the value's power of two, so the relative error is at most
    ``2**-(bits + 1)`` (1.2e-4 for 12 bits; rms ~5e-5), far below the Monte Carlo noise
    of any render (see docs/rendering.md, "Same seed, same bytes"). A value that a
    floating-point source moved by an ulp or two keeps its rounded value unless it sits
    within those ulps of a rounding boundary (probability ~2**(bits - 23) per value).
    Exact integer arithmetic on the bit pattern, so the result itself is bit-stable.

    >>> round_significand(np.float32([1 + 2**-13, 1 + 3 * 2**-13, -1.7]), 12).tolist()
    [1.0, 1.00048828125, -1.699951171875]
    """
    if not 0 <= bits <= 23:
        raise ValueError(f"bits = {bits!r}; allowed: 0..23")
    u = np.ascontiguousarray(x, dtype=np.float32).view(np.uint32)
    drop = 23 - bits
    if drop == 0:
        return u.view(np.float32).copy()
    lowest_kept = (u >> np.uint32(drop)) & np.uint32(1)
    keep_mask = np.uint32((0xFFFFFFFF >> drop) << drop)
    rounded = (u + np.uint32((1 << (drop - 1)) - 1) + lowest_kept) & keep_mask
    return rounded.view(np.float32)


#: Largest sample count of one ``mi.render`` call (a power of two, see :func:`spp_chunks`).
MAX_CHUNK_SPP = 1024


def spp_chunks(spp: int, seed: int) -> list[tuple[int, int]]:
    """``spp`` samples per pixel as ``mi.render`` calls: ``[(samples, seed), ...]``.

    Mitsuba lays a pixel's samples out in consecutive lanes and adds them into the film
    with atomic scatter-adds; Dr.Jit's LLVM backend runs the lanes in blocks of 16,384 on
    its thread pool. A pixel whose samples straddle two blocks is summed by two threads in
    a schedule-dependent order (float addition does not associate), so its value changes
    in the last bits from run to run. With a power-of-two count per call (at most
    :data:`MAX_CHUNK_SPP`) no pixel straddles a block. The chunks are the binary digits of
    ``spp``, largest first; the first keeps ``seed`` (a power-of-two ``spp`` is one
    unchanged call), the others get seeds derived from it.

    >>> [n for n, _ in spp_chunks(11, 7)], spp_chunks(11, 7)[0][1], spp_chunks(64, 7)
    ([8, 2, 1], 7, [(64, 7)])
    """
    sizes = [MAX_CHUNK_SPP] * (spp // MAX_CHUNK_SPP)
    rest = spp % MAX_CHUNK_SPP
    sizes += [1 << b for b in reversed(range(rest.bit_length())) if rest >> b & 1]
    extra = np.random.SeedSequence([seed, 0xC4A7]).generate_state(max(len(sizes) - 1, 1),
                                                                   dtype=np.uint32)
    seeds = [int(seed)] + [int(x) for x in extra[: len(sizes) - 1]]
    return list(zip(sizes, seeds))


@contextmanager
def jit_thread_count(dr, threads: int):
    """Run the block with Dr.Jit's thread pool at ``threads`` threads, then restore it.

    Mitsuba builds its Embree BVH on this pool (``rtcJoinCommitScene`` from every pool
    thread) whenever scene parameters change; on more than one thread the tree, and with
    it which of two triangles sharing an edge a ray hits, depends on thread scheduling.
    The renderer therefore updates scenes on one thread and renders on all.
    """
    old = int(dr.thread_count())
    if old == threads:
        yield
        return
    dr.set_thread_count(int(threads))
    try:
        yield
    finally:
        dr.set_thread_count(old)


def denoiser_guides(aux: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Albedo (clipped to [0, 1]) and unit normals (0 where none) from the H x W x 6 AOV
    sum, both rounded to :data:`SIGNIFICANT_BITS`."""
    albedo = np.clip(aux[..., 0:3], 0.0, 1.0).astype(np.float32)
    nrm = aux[..., 3:6]
    nlen = np.linalg.norm(nrm, axis=-1, keepdims=True)
    normal = np.where(nlen > 1e-6, nrm / np.maximum(nlen, 1e-6), 0.0).astype(np.float32)
    return round_significand(albedo), round_significand(normal)


__all__ = [
    "MAX_CHUNK_SPP",
    "SIGNIFICANT_BITS",
    "denoiser_guides",
    "jit_thread_count",
    "round_significand",
    "spp_chunks",
]
