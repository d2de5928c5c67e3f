"""What keeps a model working on another sensor (issue 21, lever 6): channel-gain jitter in
raw (``--augment gain``) and the per-image level normalisation of the model input
(``--input-level-percentile``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from detector.data.bayer import pack_rggb
from detector.data.gain import (
    DEFAULT_BLUE_GAIN_RANGE,
    DEFAULT_RED_GAIN_RANGE,
    RandomChannelGain,
    apply_channel_gains,
)
from detector.data.recipe import AugmentOptions, parse_augment, train_transforms
from detector.data.sample import ItemSample
from detector.errors import InputError
from detector.model.input_transform import LEVEL_CLIP, LEVEL_FLOOR, normalise_level

SPAN = 4031.0  # white 4095 - black 64, the fixtures' level span
#: Normalised levels of the sites of a labelled mosaic: R, G1 (beside R), G2 (below R), B.
SITE_LEVELS = (0.10, 0.20, 0.30, 0.40)


def labelled_sample(representation: str = "mosaic", h: int = 8, w: int = 12) -> ItemSample:
    """A sample whose every site holds its colour's level (R .1, G1 .2, G2 .3, B .4)."""
    m = torch.zeros(1, h, w)
    m[0, 0::2, 0::2], m[0, 0::2, 1::2] = SITE_LEVELS[0], SITE_LEVELS[1]
    m[0, 1::2, 0::2], m[0, 1::2, 1::2] = SITE_LEVELS[2], SITE_LEVELS[3]
    image = pack_rggb(m[0]) if representation == "packed" else m
    target = {"boxes": torch.tensor([[2.0, 2.0, 6.0, 6.0]]), "labels": torch.tensor([1])}
    return ItemSample(index=0, image=image, target=target,
                      camera=np.array([400.0, 0.01, 4.0, 35.0]), representation=representation,
                      noise_profile=None, level_span=SPAN)


def quantised(v: float) -> float:
    return round(v * SPAN) / SPAN


# -- channel gains ------------------------------------------------------------------------

@pytest.mark.parametrize("representation", ["mosaic", "packed"])
def test_gains_reach_each_site_of_its_colour_only(representation):
    out = apply_channel_gains(labelled_sample(representation), 1.5, 0.5)
    planes = out.image if representation == "packed" else pack_rggb(out.image[0])
    want = (quantised(0.15), 0.20, 0.30, quantised(0.20))  # R x 1.5, greens kept, B x 0.5
    for k, level in enumerate(want):
        assert torch.allclose(planes[k], torch.full_like(planes[k], level), atol=1e-7), k
    assert out.image.shape == labelled_sample(representation).image.shape
    assert out.camera.tolist() == [400.0, 0.01, 4.0, 35.0]
    assert torch.equal(out.target["boxes"], torch.tensor([[2.0, 2.0, 6.0, 6.0]]))


def test_white_clips_and_saturated_sites_stay_white():
    planes = torch.tensor([1.0, 0.9, 0.5, 1.0]).view(4, 1, 1).repeat(1, 2, 2)
    s = labelled_sample("packed").replace(image=planes.clone())
    up = apply_channel_gains(s, 1.3, 1.3).image  # R was white, G as is
    assert up[0].eq(1.0).all() and up[3].eq(1.0).all() and up[1].eq(0.9).all()
    s = s.replace(image=torch.tensor([0.9, 0.5, 0.5, 1.0]).view(4, 1, 1).repeat(1, 2, 2))
    out = apply_channel_gains(s, 1.3, 0.7).image
    assert out[0].eq(1.0).all()            # 0.9 x 1.3 = 1.17: clipped at white
    assert out[3].eq(1.0).all()            # saturated: its true value is unknown, stays white
    assert out.max() <= 1.0
    s = s.replace(image=torch.tensor([0.5, 0.5, 0.5, 0.2]).view(4, 1, 1).repeat(1, 2, 2))
    assert apply_channel_gains(s, 0.7, 0.7).image[0, 0, 0].item() == pytest.approx(
        quantised(0.35), abs=1e-7)


def test_drawn_gains_stay_in_their_ranges_and_fill_them():
    lever = RandomChannelGain(1.0, (0.8, 1.25), (0.6, 1.5))
    ratios = []
    for seed in range(300):
        out = lever(labelled_sample("packed"), rng=np.random.default_rng(seed))
        r = float(out.image[0, 0, 0]) / 0.10
        b = float(out.image[3, 0, 0]) / 0.40
        ratios.append((r, b))
        rng = np.random.default_rng(seed)  # the lever's draws: coin, g_R, g_B
        rng.random()
        g_r = math.exp(rng.uniform(math.log(0.8), math.log(1.25)))
        assert r == pytest.approx(g_r, abs=1.0 / (0.10 * SPAN))  # one stored step
    r, b = np.array(ratios).T
    step_r, step_b = 1.0 / (0.10 * SPAN), 1.0 / (0.40 * SPAN)
    assert r.min() >= 0.8 - step_r and r.max() <= 1.25 + step_r
    assert b.min() >= 0.6 - step_b and b.max() <= 1.5 + step_b
    assert r.min() < 0.82 and r.max() > 1.22 and b.min() < 0.63 and b.max() > 1.45
    # log-uniform: as many draws below 1 as above for a range symmetric in stops
    assert 0.4 < float(np.mean(r < 1.0)) < 0.6


def test_default_ranges_cover_the_ar0132_against_the_d3200():
    """The AR0132 profile's D65 neutral over the D3200's lies inside the default ranges."""
    from synth.sensor.model import load_profile  # test-only: the two profiles' neutrals

    ar, d = load_profile("onsemi-ar0132at").as_shot_neutral, load_profile("nikon-d3200").as_shot_neutral
    g_r, g_b = ar[0] / d[0], ar[2] / d[2]
    assert DEFAULT_RED_GAIN_RANGE[0] < g_r < DEFAULT_RED_GAIN_RANGE[1]
    assert DEFAULT_BLUE_GAIN_RANGE[0] < g_b < DEFAULT_BLUE_GAIN_RANGE[1]
    opts = AugmentOptions()
    assert (opts.gain_red_min, opts.gain_red_max) == DEFAULT_RED_GAIN_RANGE
    assert (opts.gain_blue_min, opts.gain_blue_max) == DEFAULT_BLUE_GAIN_RANGE


def test_gain_in_the_dataset_repeats_its_bytes_and_leaves_rgb(tmp_path, capsys):
    from fixtures_canonical import make_masked_dataset

    from detector.data.dataset import RawDetectionDataset
    from detector.data.recipe import augmentation_notes

    root = make_masked_dataset(tmp_path / "ds", n=3)
    opts = {"gain_probability": 1.0}
    assert parse_augment("flip,gain,paste") == "paste,gain,flip"

    def ds(rep="mosaic", seed=3, augment="gain"):
        return RawDetectionDataset(root, rep, transforms=train_transforms(augment, opts),
                                   seed=seed)

    a, b, plain = ds(), ds(), RawDetectionDataset(root, "mosaic")
    for i in range(3):
        assert torch.equal(a[i][0], b[i][0])  # same seed, same bytes
        assert not torch.equal(a[i][0], plain[i][0])
        assert torch.equal(a[i][2], plain[i][2])  # the camera vector is unchanged
        assert torch.equal(a[i][1]["boxes"], plain[i][1]["boxes"])
        g = a[i][0][0, 0::2, 1::2]  # G1 sites: gain 1
        assert torch.equal(g, plain[i][0][0, 0::2, 1::2])
    assert not torch.equal(ds(seed=4)[0][0], a[0][0])
    rgb = ds("rgb")
    assert torch.equal(rgb[0][0], RawDetectionDataset(root, "rgb")[0][0])
    assert any("channel gains are off" in n for n in augmentation_notes(rgb, "gain"))
    with pytest.raises(InputError, match="gain_red_min/max"):
        AugmentOptions.from_dict({"gain_red_min": 1.5, "gain_red_max": 1.2})


# -- per-image level normalisation ---------------------------------------------------------

def test_level_normalisation_is_the_percentile_with_floor_and_clip():
    x = torch.rand(1, 30, 40, generator=torch.Generator().manual_seed(0)) ** 3
    for p in (50.0, 99.0, 100.0):
        q = torch.quantile(x.flatten(), p / 100.0)
        assert torch.allclose(normalise_level(x, p), (x / q).clamp_max(LEVEL_CLIP), atol=1e-6)
    # scale-free: the same input at half the level gives the same result, exactly
    assert torch.equal(normalise_level(x * 0.5, 99.0), normalise_level(x, 99.0))
    assert torch.equal(normalise_level(torch.zeros(4, 4), 99.0), torch.zeros(4, 4))
    tiny = torch.full((4, 4), LEVEL_FLOOR / 8)
    assert torch.allclose(normalise_level(tiny, 99.0), tiny / LEVEL_FLOOR)


def test_level_option_is_checked():
    from detector.model import ModelConfig

    assert ModelConfig(kind="raw").input_level_percentile is None
    assert ModelConfig(kind="raw", input_level_percentile=99).input_level_percentile == 99.0
    for bad in (0, 101, True, "99"):
        with pytest.raises(ValueError, match="input_level_percentile"):
            ModelConfig(kind="raw", input_level_percentile=bad)
    with pytest.raises(ValueError, match="raw input"):
        ModelConfig(kind="rgb", input_level_percentile=99.0)


def test_evaluate_and_predict_take_the_level_normalisation_from_the_checkpoint(tmp_path):
    """A checkpoint made with the option gives a model (what evaluate, predict and export
    load) whose detections do not change when the raw level halves; without it they do."""
    from detector.checkpoint import model_from_checkpoint, save_checkpoint
    from detector.model import build_model

    tiny = dict(backbone="resnet18", fpn_channels=32, box_head_width=32, box_score_thresh=0.0,
                rpn_pre_nms_top_n_test=100, rpn_post_nms_top_n_test=50)
    x = torch.rand(1, 64, 96, generator=torch.Generator().manual_seed(1)) * 0.4
    got = {}
    for name, level in (("with", 99.0), ("without", None)):
        torch.manual_seed(0)
        model = build_model("raw", input_level_percentile=level, **tiny)
        path = save_checkpoint(tmp_path / f"{name}.pt", model)
        loaded = model_from_checkpoint(path)
        assert loaded.config["input_level_percentile"] == level
        got[name] = [loaded.detect([x])[0]["scores"], loaded.detect([x * 0.5])[0]["scores"]]
    assert len(got["with"][0]) > 5 and torch.equal(got["with"][0], got["with"][1])
    assert not torch.equal(got["without"][0], got["without"][1])


def test_train_options_reach_the_config():
    from detector.cli import build_parser
    from detector.commands.train import config_from_args

    args = build_parser().parse_args(
        ["train", "--data", "d", "--out", "o", "--augment", "gain,flip",
         "--gain-red-max", "1.3", "--input-level-percentile", "99",
         "--set", "augment_options.gain_blue_min=0.6"])
    cfg, _ = config_from_args(args)
    assert cfg.augment == "gain,flip"
    assert cfg.augment_options == {"gain_red_max": 1.3, "gain_blue_min": 0.6}
    assert cfg.model_options == {"input_level_percentile": 99.0}
