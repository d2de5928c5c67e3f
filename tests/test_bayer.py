"""Bayer-preserving down-sampling, packing, phase-preserving flips and crops."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from detector.data.augment import (
    Compose,
    RandomBayerCrop,
    RandomHorizontalFlip,
    crop,
    crop_boxes,
    hflip,
    hflip_boxes,
)
from detector.data.bayer import (
    PATTERNS,
    crop_mosaic,
    downsample_bayer,
    downsample_bayer_loop,
    flip_horizontal,
    flip_vertical,
    pack_rggb,
    rggb_crop,
    unpack,
    unpack_rggb,
)

VALUES = {"R": 100.0, "G": 200.0, "B": 300.0}


def constant_mosaic(pattern: str, shape: tuple[int, int], dtype=np.uint16) -> np.ndarray:
    """Every site holds its colour's value (R 100, G 200, B 300)."""
    cell = np.array([[VALUES[pattern[0]], VALUES[pattern[1]]],
                     [VALUES[pattern[2]], VALUES[pattern[3]]]])
    reps = (shape[0] // 2 + 1, shape[1] // 2 + 1)
    return np.tile(cell, reps)[:shape[0], :shape[1]].astype(dtype)


def assert_rggb_constant(m: np.ndarray) -> None:
    assert np.all(m[0::2, 0::2] == VALUES["R"])
    assert np.all(m[0::2, 1::2] == VALUES["G"])
    assert np.all(m[1::2, 0::2] == VALUES["G"])
    assert np.all(m[1::2, 1::2] == VALUES["B"])


@pytest.mark.parametrize("pattern", PATTERNS)
@pytest.mark.parametrize("factor,shape,crop", [
    (2, (24, 36), (2, 2, 4, 0)),
    (4, (44, 86), (2, 2, 2, 4)),
    (10, (46, 66), (2, 4, 4, 2)),
])
def test_vectorised_equals_loop(pattern, factor, shape, crop):
    rng = np.random.default_rng([PATTERNS.index(pattern), factor])  # fixed per case
    m = rng.integers(0, 4096, shape).astype(np.uint16)
    fast = downsample_bayer(m, pattern, factor, crop)
    slow = downsample_bayer_loop(m, pattern, factor, crop)
    assert fast.dtype == np.float32
    assert fast.shape == ((shape[0] - crop[0] - crop[1]) // factor,
                          (shape[1] - crop[2] - crop[3]) // factor)
    np.testing.assert_allclose(fast, slow, rtol=1e-6)
    # float input: same answer in the input's units
    np.testing.assert_allclose(downsample_bayer(m.astype(np.float64) / 7, pattern, factor, crop),
                               slow / 7, rtol=1e-5)


@pytest.mark.parametrize("pattern", PATTERNS)
def test_constant_per_channel_stays_constant(pattern):
    m = constant_mosaic(pattern, (4 * 20 + 12, 6 * 20 + 34))
    out = downsample_bayer(m, pattern, 10, (6, 6, 16, 18))
    assert out.shape == (8, 12)
    assert_rggb_constant(out)


def test_paper_size_and_counts():
    # 4012 x 6034 -> 400 x 600; each R site averages its 25 reds, each G 50 greens.
    m = np.zeros((4012, 6034), dtype=np.uint16)
    m[6:16, 16:26][0::2, 0::2] = 25   # the 25 reds of quadrant (0, 0) of the crop
    m[6:16, 26:36][0::2, 1::2] = 50   # G1 of quadrant (0, 1) (25 sites) ...
    m[6:16, 26:36][1::2, 0::2] = 50   # ... and G2 (25 more)
    m[6:16, 16:26][1::2, 1::2] = 999  # blues in a red quadrant are not used
    out = downsample_bayer(m)
    assert out.shape == (400, 600)
    assert out[0, 0] == 25 and out[0, 1] == 50
    assert out.sum() == 75


def test_pattern_shifts_crop():
    assert rggb_crop("RGGB") == (6, 6, 16, 18)
    assert rggb_crop("GRBG") == (6, 6, 17, 17)
    assert rggb_crop("GBRG") == (7, 5, 16, 18)
    assert rggb_crop("BGGR") == (7, 5, 17, 17)
    # no margin below: shift up instead
    assert rggb_crop("GBRG", (2, 0, 0, 0)) == (1, 1, 0, 0)
    # no margin on either side: drop the first and the last column (row)
    assert rggb_crop("GRBG", (0, 0, 0, 0)) == (0, 0, 1, 1)
    assert rggb_crop("BGGR", (0, 0, 2, 0)) == (1, 1, 1, 1)


@pytest.mark.parametrize("kwargs,match", [
    ({"factor": 3}, "even integer"),
    ({"factor": 0}, "even integer"),
    ({"crop": (1, 5, 0, 0)}, "breaks the 2 x 2 Bayer phase"),
    ({"crop": (0, 0, 3, 1)}, "breaks the 2 x 2 Bayer phase"),
    ({"crop": (0, 0, 0)}, "4 non-negative integers"),
    ({"crop": (0, 0, 0, -2)}, "4 non-negative integers"),
    ({"crop": (2, 0, 0, 0)}, "multiples of 2 x factor"),
    ({"factor": 40}, "multiples of 2 x factor"),
    ({"pattern": "RGBG"}, "unknown CFA pattern"),
])
def test_bad_arguments_are_clear_value_errors(kwargs, match):
    m = np.zeros((40, 60), dtype=np.uint16)
    args = dict(pattern="RGGB", factor=10, crop=(0, 0, 0, 0)) | kwargs
    with pytest.raises(ValueError, match=match):
        downsample_bayer(m, **args)


def test_too_small_and_wrong_rank():
    with pytest.raises(ValueError, match="leaves 8 x 8"):
        downsample_bayer(np.zeros((20, 20), np.uint16), factor=10, crop=(6, 6, 6, 6))
    with pytest.raises(ValueError, match="H x W"):
        downsample_bayer(np.zeros((2, 40, 40), np.uint16), factor=10, crop=(0, 0, 0, 0))


def test_pack_unpack_numpy_and_torch():
    m = np.arange(6 * 8).reshape(6, 8)
    p = pack_rggb(m)
    assert p.shape == (4, 3, 4)
    assert p[:, 1, 2].tolist() == [m[2, 4], m[2, 5], m[3, 4], m[3, 5]]
    assert np.array_equal(unpack_rggb(p), m) and unpack is unpack_rggb
    t = torch.from_numpy(m).float().reshape(1, 1, 6, 8)
    pt = pack_rggb(t)
    assert pt.shape == (1, 1, 4, 3, 4)
    assert torch.equal(pt[0, 0], torch.from_numpy(p).float())
    assert torch.equal(unpack_rggb(pt), t)
    with pytest.raises(ValueError):
        pack_rggb(np.zeros((5, 8)))
    with pytest.raises(ValueError):
        unpack_rggb(np.zeros((3, 2, 2)))


@pytest.mark.parametrize("as_torch", [False, True])
def test_flip_keeps_red_at_origin(as_torch):
    """Each flip mirrors every colour plane (as flipping the packed planes) on a mosaic whose
    sites all differ: site (0, 0) stays red and every value lands where its plane's flip says."""
    m = np.arange(2 * 8 * 12, dtype=np.float32).reshape(2, 8, 12)  # a batch of two, all distinct
    for f, axis in ((flip_horizontal, -1), (flip_vertical, -2)):
        out = f(torch.from_numpy(m) if as_torch else m)
        out = out.numpy() if as_torch else out
        expected = np.empty_like(m)
        for dy in (0, 1):
            for dx in (0, 1):
                expected[..., dy::2, dx::2] = np.flip(m[..., dy::2, dx::2], axis=axis)
        assert out.shape == m.shape and np.array_equal(out, expected), f.__name__
        assert not np.array_equal(out, m)
        assert np.array_equal(f(out), m)  # its own inverse
    # by hand: the red site (2, 4) and the blue of its cell (3, 5), 8 x 12
    h = flip_horizontal(m[0])
    assert h[2, 12 - 2 - 4] == m[0, 2, 4] and h[3, 12 - 2 - 4 + 1] == m[0, 3, 5]
    v = flip_vertical(m[0])
    assert v[8 - 2 - 2, 4] == m[0, 2, 4] and v[8 - 2 - 2 + 1, 5] == m[0, 3, 5]
    # a plain numpy flip would not keep the phase: its (0, 0) is a green site
    assert np.fliplr(m[0])[0, 0] == m[0, 0, 11]


def test_crop_mosaic_even_only():
    m = np.arange(100).reshape(10, 10)
    assert crop_mosaic(m, 2, 4, 4, 6).shape == (4, 6)
    with pytest.raises(ValueError, match="even"):
        crop_mosaic(m, 1, 0, 4, 4)
    with pytest.raises(ValueError, match="does not fit"):
        crop_mosaic(m, 8, 0, 4, 4)


def _box_image(H, W, box, rep):
    """Image whose nonzero pixels are exactly ``box`` (in the image's coordinates)."""
    x1, y1, x2, y2 = box
    C = {"mosaic": 1, "packed": 4, "rgb": 3}[rep]
    img = torch.zeros(C, H, W)
    img[:, y1:y2, x1:x2] = 1.0
    return img


@pytest.mark.parametrize("rep", ["mosaic", "packed", "rgb"])
def test_hflip_boxes_follow_pixels(rep):
    H, W = 20, 30
    box = (4, 2, 10, 8)  # even edges: the cell flip is exact
    img = _box_image(H, W, box, rep)
    target = {"boxes": torch.tensor([box], dtype=torch.float32), "labels": torch.tensor([1])}
    out, t = hflip(img, target, rep)
    ys, xs = torch.nonzero(out[0], as_tuple=True)
    assert [xs.min().item(), ys.min().item(), xs.max().item() + 1, ys.max().item() + 1] == \
        t["boxes"][0].tolist() == [W - 10, 2, W - 4, 8]
    assert torch.equal(t["labels"], target["labels"])


def test_mosaic_flip_keeps_phase_and_matches_packed_flip():
    m = torch.from_numpy(constant_mosaic("RGGB", (20, 30), np.float32)).unsqueeze(0)
    m = m + torch.rand(1, 20, 30)  # content
    tgt = {"boxes": torch.zeros(0, 4)}
    fm, _ = hflip(m, tgt, "mosaic")
    fp, _ = hflip(pack_rggb(m), tgt, "packed")
    assert torch.equal(pack_rggb(fm), fp)
    # channel identity kept: R sites still hold R-range values (100..101)
    assert bool(((fm[0, 0::2, 0::2] >= 100) & (fm[0, 0::2, 0::2] < 101)).all())
    assert bool(((fm[0, 1::2, 1::2] >= 300) & (fm[0, 1::2, 1::2] < 301)).all())


def test_crop_boxes_and_random_crop():
    b, keep = crop_boxes(torch.tensor([[10., 10., 30., 20.], [0., 0., 4., 4.], [18., 4., 40., 12.]]),
                         top=8, left=20, height=20, width=20, min_visible=0.25)
    assert keep.tolist() == [True, False, True]
    assert b.tolist() == [[0., 2., 10., 12.], [0., 0., 20., 4.]]

    H, W = 40, 60
    img = _box_image(H, W, (20, 10, 32, 24), "mosaic")
    target = {"boxes": torch.tensor([[20., 10., 32., 24.]]), "labels": torch.tensor([2]),
              "iscrowd": torch.tensor([0])}
    t = Compose([RandomBayerCrop(30, 40, min_visible=0.0), RandomHorizontalFlip(1.0)])
    seen = set()
    for seed in range(6):
        out, tt = t(img, target, rng=np.random.default_rng(seed), representation="mosaic")
        assert out.shape == (1, 30, 40)
        if len(tt["boxes"]):
            ys, xs = torch.nonzero(out[0], as_tuple=True)
            assert [xs.min().item(), ys.min().item(), xs.max().item() + 1,
                    ys.max().item() + 1] == tt["boxes"][0].tolist()
            assert len(tt["labels"]) == len(tt["iscrowd"]) == 1
        seen.add(tuple(tt["boxes"].reshape(-1).tolist()))
    assert len(seen) > 1  # different draws give different windows
    # same generator state, same output
    a = t(img, target, rng=np.random.default_rng(3), representation="mosaic")
    b2 = t(img, target, rng=np.random.default_rng(3), representation="mosaic")
    assert torch.equal(a[0], b2[0]) and torch.equal(a[1]["boxes"], b2[1]["boxes"])
    with pytest.raises(ValueError, match="even"):
        RandomBayerCrop(31, 40)(img, target, rng=np.random.default_rng(0),
                                representation="mosaic")
    with pytest.raises(ValueError, match="even"):
        crop(img, target, "mosaic", 1, 0, 10, 10)


def test_hflip_boxes_formula():
    assert hflip_boxes(torch.tensor([[0., 1., 10., 5.]]), 60).tolist() == [[50., 1., 60., 5.]]
