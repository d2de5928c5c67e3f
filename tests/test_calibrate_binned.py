"""calibrate on binned raw and on paired frames: the mean of clipped photosites, the paired
noise estimate, and which frames pair (the street-scene truth test is in
tests/test_calibrate_scenes.py)."""

from __future__ import annotations

import numpy as np
import pytest

from synth.analysis.calibration.frames import pair_partners
from synth.analysis.calibration.noise import block_stats, clipped_variance_at
from synth.analysis.calibration.rawfile import RawImage

WHITE_DN, SCALE = 4025, 16


@pytest.mark.parametrize("mu_dn", [0.0, 2.0, 6.0, 30.0])
def test_mean_of_clipped_photosites_matches_monte_carlo(mu_dn):
    """58 photosites of about 5.5 DN of dark noise (a D3200 at ISO 1600), each rounded and
    clipped at 0 before the average, the mean stored in 1/16 DN: the model's variance at
    the observed mean is within 4 % of the simulation's (20000 sites: 1 % standard error);
    the site-level censored normal is off by far more near black."""
    rng = np.random.default_rng(7)
    n, sites = 58, 20000
    s_p, o_p = 2.75 / WHITE_DN, (5.5 / WHITE_DN) ** 2
    sd_dn = np.sqrt(s_p * mu_dn / WHITE_DN + o_p) * WHITE_DN
    photosites = np.clip(np.round(rng.normal(mu_dn, sd_dn, (sites, n))), 0, WHITE_DN)
    stored = np.round(photosites.mean(axis=1) * SCALE) / (SCALE * WHITE_DN)
    step = 1.0 / (SCALE * WHITE_DN)
    params = [s_p / n, o_p / n + step * step / 12.0, 0.0]
    x = np.array([stored.mean()])
    model = clipped_variance_at(x, params, 0.0, 1.0, step, n, 1.0 / WHITE_DN)[0]
    assert model == pytest.approx(stored.var(), rel=0.04)
    if mu_dn <= 2.0:
        site_level = clipped_variance_at(x, params, 0.0, 1.0, step)[0]
        assert abs(site_level / stored.var() - 1) > 0.3


def test_paired_estimate_cancels_shared_texture():
    """Three frames of one textured plane (texture 30 x the noise of the quietest) at
    noise variances 1, 4 and 16 units: the paired estimate (partner 4, selector 16) gives
    frame 1's noise within 5 %, the frame's own HH is dominated by the texture."""
    rng = np.random.default_rng(3)
    shape = (256, 256)
    texture = rng.normal(0.0, np.sqrt(30.0), shape) * 1e-3 + 0.2
    frames = [texture + rng.normal(0.0, np.sqrt(v), shape) * 1e-3 for v in (1.0, 4.0, 16.0)]
    stats = block_stats(frames[0], 4, partner=frames[1], selector=frames[2])
    assert stats.paired.mean() / 1e-6 == pytest.approx(1.0, rel=0.05)
    assert stats.hh.mean() / 1e-6 > 20


def frame(path: str, iso: float, key: str | None, level: float = 0.2) -> RawImage:
    mosaic = np.full((32, 32), level * 4000.0)
    return RawImage(path=path, mosaic=mosaic, cfa_pattern="RGGB", black_level=0.0,
                    white_level=4000.0, camera={"iso": iso}, scene_key=key)


def test_frames_pair_by_scene_nearest_gain_and_noisiest_selector():
    images = [frame("a400", 400, "s"), frame("a1600", 1600, "s"), frame("a6400", 6400, "s"),
              frame("b400", 400, "t"), frame("b400dark", 400, "t", level=0.1),
              frame("c800", 800, None)]
    pairs, problems = pair_partners(images)
    assert (pairs["a400"].partner.path, pairs["a400"].selector.path) == ("a1600", "a6400")
    assert (pairs["a1600"].partner.path, pairs["a1600"].selector.path) == ("a400", "a6400")
    assert (pairs["a6400"].partner.path, pairs["a6400"].selector.path) == ("a400", "a1600")
    assert "b400" not in pairs and "c800" not in pairs  # another brightness; no scene
    assert any("b400" in p and "same brightness" in p for p in problems)


def test_synth_meta_gives_photosites_and_scene(tmp_path):
    """A synth DNG's meta file gives its photosite counts, the ADC span and its render; a
    broken meta file is named in one sentence; another dataset's meta changes nothing."""
    import json

    from synth.analysis.calibration.frames import apply_synth_meta

    (tmp_path / "raw").mkdir()
    (tmp_path / "meta").mkdir()
    meta = {"source": "synth", "seed": 5, "render_seed": 9,
            "sensor": {"photosites": {"counts_rgb": [58, 116, 58]}},
            "raw_storage": {"white_level_dn": 4025.0, "black_level_dn": 0.0}}
    (tmp_path / "meta" / "a.json").write_text(json.dumps(meta))
    image = frame(str(tmp_path / "raw" / "a.dng"), 400, None)
    assert apply_synth_meta(image) is None
    assert image.photosites == (58, 116, 58) and image.photosite_span == 4025.0
    assert image.scene_key.startswith("5:9:")
    (tmp_path / "meta" / "b.json").write_text("{not json")
    broken = frame(str(tmp_path / "raw" / "b.dng"), 400, None)
    message = apply_synth_meta(broken)
    assert "b.json" in message and broken.photosites == (1, 1, 1)
    (tmp_path / "meta" / "c.json").write_text(json.dumps({"source": "pascalraw"}))
    other = frame(str(tmp_path / "raw" / "c.dng"), 400, None)
    assert apply_synth_meta(other) is None and other.photosites == (1, 1, 1)
