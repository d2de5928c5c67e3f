"""The denoiser's cleanAux option reaches Open Image Denoise (issue 24), and off by default."""

from __future__ import annotations

import numpy as np

from synth.render.sampling import denoise


def test_clean_aux_changes_the_denoised_image_and_defaults_off():
    rng = np.random.default_rng(3)
    h, w = 24, 32
    albedo = np.zeros((h, w, 3), np.float32)
    albedo[:, w // 2:] = 0.8
    albedo[:, : w // 2] = 0.2
    normal = np.zeros((h, w, 3), np.float32)
    normal[..., 2] = 1.0
    radiance = (albedo * rng.gamma(2.0, 0.5, (h, w, 3))).astype(np.float32)
    geometry = np.ones((h, w), bool)

    def run(**kw):
        return denoise(radiance, albedo, normal, None, geometry, [8, 8], {}, False, **kw)

    default, off, on = run(), run(clean_aux=False), run(clean_aux=True)
    assert np.array_equal(default, off)
    assert not np.array_equal(on, off)
    assert np.isfinite(on).all() and (on >= 0).all()
