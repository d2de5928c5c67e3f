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


def test_clean_aux_and_guide_spp_are_config_keys_recorded_only_when_given():
    """``render.denoiser_clean_aux`` / ``render.guide_spp`` reach the renderer and the
    render's record; a config without them validates to what it did before (so older
    datasets resume and keep their manifests' bytes)."""
    import pytest

    from synth.dataset.item import build_job, sample_item_scene
    from synth.errors import InputError
    from synth.render.renderer import Renderer
    from synth.scene.config import default_config, validate_config

    assert "denoiser_clean_aux" not in validate_config({})["render"]
    assert "guide_spp" not in default_config()["render"]
    cfg = validate_config({"render": {"denoiser_clean_aux": True, "guide_spp": 16}})
    assert (cfg["render"]["denoiser_clean_aux"], cfg["render"]["guide_spp"]) == (True, 16)
    with pytest.raises(InputError, match="render.guide_spp"):
        validate_config({"render": {"guide_spp": 0}})

    job = build_job(width=32, height=24, spp=4, seed=5)
    scene = sample_item_scene(job, 0)[1]
    records = {}
    for name, render in (("default", {}), ("clean", {"denoiser_clean_aux": True,
                                                     "guide_spp": 16})):
        renderer = Renderer.from_config(validate_config({**job.scene_config, "render": {
            **job.scene_config["render"], **render}}))
        res = renderer.render(scene, width=32, height=24, spp=4, seed=1)
        records[name] = (res.stats["denoiser"], res.radiance)
    assert "cleanAux" not in records["default"][0] and "(8 spp)" in records["default"][0]
    assert records["clean"][0].endswith("(16 spp), cleanAux")
    assert not np.array_equal(records["default"][1], records["clean"][1])


def test_the_wide_training_sets_are_their_benchmark_rendered_with_clean_aux():
    """datasets/bench-wide.yaml and bench-v2-wide.yaml copy their benchmark's scene
    sections (the same scene distribution); only `benchmark:` and `render:` differ."""
    from pathlib import Path

    from synth.scene.config import load_scene_config

    root = Path(__file__).resolve().parents[1] / "datasets"
    for wide, base in (("bench-wide.yaml", "bench.yaml"), ("bench-v2-wide.yaml", "bench-v2.yaml")):
        a, b = load_scene_config(root / base), load_scene_config(root / wide)
        assert {k for k in set(a) | set(b) if a.get(k) != b.get(k)} == {"benchmark", "render"}
        assert b["render"] == {**a["render"], "denoiser_clean_aux": True}
