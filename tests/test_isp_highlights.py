"""The RGB baseline's ISP at saturated edges (issue 23 part 5): clipped sites are white
balanced and clipped to the white-balanced white before the demosaic, and the demosaic's
colour errors next to them are suppressed, so a saturated lane marking has no zippers."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter

from synth.sensor.isp import camera_to_srgb_matrix, clip_highlights, render_srgb8, srgb_encode
from synth.sensor.profiles import load_profile

CHANNEL = {"R": 0, "G": 1, "B": 2}


def bar_scene(neutral: np.ndarray, blur_px: float, tint=(1.0, 1.0, 1.0)) -> np.ndarray:
    """``64 x 64 x 3`` camera RGB (1 = white level): a bar at 4x white on a 5 % background,
    blurred by a Gaussian of ``blur_px`` (the lens), ``tint`` times the neutral."""
    level = np.full((64, 64), 0.05)
    level[:, 29:37] = 4.0
    if blur_px:
        level = gaussian_filter(level, blur_px)
    return level[..., None] * neutral * np.asarray(tint)


def mosaic_of(camera_rgb: np.ndarray, white_dn: float = 4000.0) -> np.ndarray:
    """RGGB mosaic in DN (black 0) of camera RGB, each site clipped at the white level."""
    mosaic = np.zeros(camera_rgb.shape[:2])
    for k, letter in enumerate("RGGB"):
        dy, dx = divmod(k, 2)
        mosaic[dy::2, dx::2] = camera_rgb[dy::2, dx::2, CHANNEL[letter]]
    return np.round(np.clip(mosaic, 0.0, 1.0) * white_dn)


def three_chip_truth(camera_rgb, neutral, color_matrix) -> np.ndarray:
    """What the ISP would give with all three channels at every site (no demosaic)."""
    gains = neutral[1] / neutral
    balanced = clip_highlights(np.clip(camera_rgb, 0.0, 1.0) * gains, gains.min()) / gains.min()
    return np.round(srgb_encode(balanced @ camera_to_srgb_matrix(color_matrix, neutral).T) * 255)


def chroma_error(rgb: np.ndarray, truth: np.ndarray) -> np.ndarray:
    """Per pixel: the largest deviation of one channel's error from the mean error (8-bit
    steps); 0 where the rendition differs from the truth by a grey only."""
    err = rgb.astype(float) - truth
    return np.abs(err - err.mean(axis=2, keepdims=True)).max(axis=2)


@pytest.mark.parametrize("blur_px", [0.0, 0.7, 1.5])
def test_saturated_neutral_bar_has_no_colour_zippers(blur_px):
    """A white lane marking far over the white level: before (demosaic, then clip) the edge
    columns have colour errors of 70-136 steps; after, under 8."""
    p = load_profile("nikon-d3200")
    neutral = np.asarray(p.as_shot_neutral)
    scene = bar_scene(neutral, blur_px)
    mosaic = mosaic_of(scene)
    truth = three_chip_truth(scene, neutral, p.color_matrix)
    edges = (slice(4, -4), slice(22, 44))
    kwargs = dict(black_level=0, white_level=4000, as_shot_neutral=neutral,
                  color_matrix=p.color_matrix)
    before = chroma_error(render_srgb8(mosaic, clip_before_demosaic=False, **kwargs), truth)[edges]
    after = chroma_error(render_srgb8(mosaic, **kwargs), truth)[edges]
    print(f"\nblur {blur_px} px: edge chroma error max {before.max():.1f} -> {after.max():.1f}, "
          f"mean {before.mean():.2f} -> {after.mean():.2f}")
    assert before.max() > 50  # the zippers the old order made (the test can see them)
    assert after.max() < 8 and after.mean() < 1.0


def test_clipped_area_is_white_and_far_pixels_are_untouched():
    """Inside the saturated bar the rendition is white; 6 sites from it the suppression
    leaves the colour alone (the same as the three-chip truth within demosaic rounding)."""
    p = load_profile("nikon-d3200")
    neutral = np.asarray(p.as_shot_neutral)
    scene = bar_scene(neutral, 1.0, tint=(1.0, 0.8, 0.5))  # a warm lamp on a warm wall
    rgb = render_srgb8(mosaic_of(scene), black_level=0, white_level=4000,
                       as_shot_neutral=neutral, color_matrix=p.color_matrix)
    truth = three_chip_truth(scene, neutral, p.color_matrix)
    assert (rgb[:, 31:35] == 255).all()
    far = np.r_[0:20, 46:64]
    assert np.abs(rgb[4:-4, far].astype(float) - truth[4:-4, far]).max() <= 1
    assert np.ptp(rgb[30, 10].astype(float)) > 20  # the background keeps its colour
