"""Issue 21's levers: large-scale jitter (Bayer phase kept), copy-paste from instance masks,
re-exposure in raw, weight averaging; the --augment recipe; same seed same bytes."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from detector.data.augment import Compose, RandomHorizontalFlip, default_train_transforms
from detector.data.bayer import pack_rggb, unpack_rggb
from detector.data.jitter import LargeScaleJitter, jitter
from detector.data.recipe import AugmentOptions, parse_augment, train_transforms
from detector.errors import InputError

#: Site colours of a labelled mosaic: R, G1 (beside R), G2 (below R), B.
COLOUR_VALUES = (1.0, 2.0, 3.0, 4.0)


def labelled_mosaic(h: int = 24, w: int = 36) -> torch.Tensor:
    """``1 x h x w`` mosaic whose every site holds its colour's label (R 1, G1 2, G2 3, B 4)."""
    m = torch.zeros(1, h, w)
    m[0, 0::2, 0::2], m[0, 0::2, 1::2] = COLOUR_VALUES[0], COLOUR_VALUES[1]
    m[0, 1::2, 0::2], m[0, 1::2, 1::2] = COLOUR_VALUES[2], COLOUR_VALUES[3]
    return m


def target_of(boxes, labels=None) -> dict:
    boxes = torch.tensor(boxes, dtype=torch.float32).reshape(-1, 4)
    n = len(boxes)
    return {"boxes": boxes,
            "labels": torch.tensor(labels or [1] * n, dtype=torch.int64),
            "iscrowd": torch.zeros(n, dtype=torch.int64),
            "image_id": torch.tensor(1)}


# -- lever 1: jitter -----------------------------------------------------------------------

@pytest.mark.parametrize("seed", range(12))
def test_jitter_keeps_every_site_its_colour(seed):
    """All four colours checked at every output site: a jittered mosaic whose sites hold their
    colour label holds, at each site, its own colour's label, or 0 where it is padding."""
    m = labelled_mosaic()
    out, _ = LargeScaleJitter(0.3, 2.0)(m, target_of([[2, 2, 10, 10]]),
                                        rng=np.random.default_rng(seed),
                                        representation="mosaic")
    assert out.shape == m.shape
    planes = pack_rggb(out[0])
    for k, value in enumerate(COLOUR_VALUES):
        vals = planes[k]
        lit = vals != 0
        assert lit.any(), f"no {k} sites left"
        assert torch.allclose(vals[lit], torch.full_like(vals[lit], value), atol=1e-5), \
            (k, vals[lit].unique())


def test_a_plain_resize_would_break_the_phase():
    """The check above can fail: resizing the mosaic as one image mixes the colours."""
    import torch.nn.functional as F

    m = labelled_mosaic()
    plain = F.interpolate(m[None], size=(16, 24), mode="bilinear", antialias=True)[0]
    assert not torch.allclose(pack_rggb(plain[0])[0], torch.ones(8, 12))


def test_jitter_moves_boxes_with_the_pixels():
    """A bright rectangle's box follows it through the resize and the placement, in every
    representation; cut boxes become ignore regions or go."""
    m = torch.zeros(1, 40, 60)
    m[0, 8:16, 20:32] = 1.0
    t = target_of([[20, 8, 32, 16], [0, 30, 8, 40]], [1, 2])
    for size, offset in (((20, 30), (4, 6)), ((80, 120), (-20, -30))):
        out, tt = jitter(m, t, "mosaic", size, offset, min_visible=0.3)
        ys, xs = torch.nonzero(out[0] > 0.5, as_tuple=True)
        got = [float(xs.min()), float(ys.min()), float(xs.max() + 1), float(ys.max() + 1)]
        assert tt["boxes"][0].tolist() == pytest.approx(got, abs=1.0)
    # (80, 120) at (-20, -30): box 2 maps to [-30, 40, -14, 60]: outside -> dropped
    assert tt["labels"].tolist() == [1]
    # a box half out of the frame: kept; 20% in: ignore region
    out, tt = jitter(m, target_of([[50, 0, 70, 10], [56, 0, 76, 10]]), "mosaic", (40, 60),
                     (0, 0))
    assert tt["iscrowd"].tolist() == [0, 1]
    assert tt["boxes"].tolist() == [[50, 0, 60, 10], [56, 0, 60, 10]]


def test_jitter_gives_the_same_geometry_in_every_representation():
    """One seed, one geometry: boxes agree between mosaic, rgb and packed (halved)."""
    m = torch.rand(1, 40, 60)
    t = target_of([[10, 10, 30, 20], [40, 4, 58, 36]], [1, 2])
    for seed in range(6):
        a, ta = LargeScaleJitter()(m, t, rng=np.random.default_rng(seed), representation="mosaic")
        p, tp = LargeScaleJitter()(pack_rggb(m[0]), dict(t, boxes=t["boxes"] / 2),
                                   rng=np.random.default_rng(seed), representation="packed")
        r, tr = LargeScaleJitter()(m.expand(3, -1, -1), t, rng=np.random.default_rng(seed),
                                   representation="rgb")
        assert torch.allclose(tp["boxes"] * 2, ta["boxes"], atol=1e-4)
        assert torch.allclose(tr["boxes"], ta["boxes"])
        assert torch.allclose(unpack_rggb(p), a[0], atol=1e-6)


def test_augment_spec_is_canonical_and_flip_stays_todays():
    assert parse_augment("flip,jitter,paste,reexpose") == "paste,reexpose,jitter,flip"
    assert repr(train_transforms("flip")) == repr(default_train_transforms())
    assert train_transforms("none") is None
    with pytest.raises(InputError, match="each at most once"):
        parse_augment("flip,flip")
    with pytest.raises(InputError, match="unknown augmentation option 'scale'"):
        AugmentOptions.from_dict({"scale": 2})
    with pytest.raises(InputError, match="min <= max"):
        AugmentOptions.from_dict({"jitter_scale_min": 2.0, "jitter_scale_max": 1.0})
    assert isinstance(train_transforms("jitter,flip"), Compose)
    assert isinstance(train_transforms("jitter,flip").transforms[-1], RandomHorizontalFlip)


# -- lever 3: re-exposure ------------------------------------------------------------------

def _flat_planes(levels, profile, size=128, seed=0):
    """4 x size x size planes R, G1, G2, B, flat at ``levels`` with the noise of ``profile``."""
    from detector.data.sample import plane_noise

    s, o = plane_noise(profile)
    x = torch.tensor(levels, dtype=torch.float32).view(4, 1, 1).expand(4, size, size)
    rng = np.random.default_rng(seed)
    noise = torch.from_numpy(rng.standard_normal((4, size, size)).astype(np.float32))
    return x + noise * (s * x + o).sqrt()


@pytest.mark.parametrize("darken_stops,iso_stops", [(2.0, 0.0), (1.0, 1.0), (0.5, 2.0),
                                                    (0.0, 1.5)])
@pytest.mark.parametrize("levels", [(0.2, 0.3, 0.3, 0.15), (0.02, 0.04, 0.03, 0.015)])
def test_reexposure_gives_the_target_noise_variance(darken_stops, iso_stops, levels):
    """Flat patches per colour: after re-exposure by d stops of time and g stops of ISO the
    mean is a b x and the variance the target capture's b S (a b x) + b^2 O, within 5 %."""
    from detector.data.reexpose import reexpose_planes
    from fixtures_canonical import MASKED_NOISE_PROFILE as P

    planes = _flat_planes(levels, P)
    a, b = 2.0 ** -darken_stops, 2.0 ** iso_stops
    out = reexpose_planes(planes, P, a, b, level_span=65535.0, rng=np.random.default_rng(1))
    s = np.array([P[0], P[2], P[2], P[4]])
    o = np.array([P[1], P[3], P[3], P[5]])
    x = a * b * np.array(levels)
    want = b * s * x + b * b * o
    got = out.double().reshape(4, -1).var(dim=1).numpy()
    assert out.double().reshape(4, -1).mean(dim=1).numpy() == pytest.approx(x, rel=0.01)
    assert got == pytest.approx(want, rel=0.05), (got / want)
    before = planes.double().reshape(4, -1).var(dim=1).numpy() * (a * b) ** 2
    assert (got >= before * 0.95).all()  # never cleaner than the scaled original


def test_reexposure_maps_each_mosaic_site_to_its_colour_noise():
    """On a mosaic, each site gets its own colour's profile (R, G, G, B differ here)."""
    from detector.data.reexpose import reexpose
    from detector.data.sample import ItemSample

    P = (4e-4, 0.0, 1e-4, 0.0, 9e-4, 0.0)
    mosaic = torch.full((1, 256, 256), 0.5)
    sample = ItemSample(index=0, image=mosaic, target=target_of([]),
                        camera=np.array([200.0, 0.01, 4.0, 35.0]), representation="mosaic",
                        noise_profile=P, level_span=65535.0)
    out = reexpose(sample, darken_stops=1.0, iso_stops=0.0, rng=np.random.default_rng(0))
    var = pack_rggb(out.image[0]).double().reshape(4, -1).var(dim=1).numpy()
    # clean input: the whole target variance S x' (1 - a) with a = 1/2, x' = 0.25
    want = np.array([P[0], P[2], P[2], P[4]]) * 0.25 * 0.5
    assert var == pytest.approx(want, rel=0.05)
    assert out.camera.tolist() == [200.0, 0.005, 4.0, 35.0]


def test_the_camera_vector_changes_as_the_settings_do(tmp_path):
    """Items re-exposed in the dataset: ISO x 2^g and exposure time x 2^-d with the item's
    own draws, the image darker by the same factor; items without a profile pass."""
    from detector.data.dataset import RawDetectionDataset
    from fixtures_canonical import make_masked_dataset

    root = make_masked_dataset(tmp_path / "ds", n=4)
    opts = {"reexpose_probability": 1.0, "reexpose_max_darken_stops": 2.0,
            "reexpose_max_iso_stops": 2.0}
    plain = RawDetectionDataset(root, "packed")
    aug = RawDetectionDataset(root, "packed", transforms=train_transforms("reexpose", opts),
                              seed=3)
    for i in range(len(plain)):
        rng = aug.item_rng(i)
        rng.random()
        d, g = rng.uniform(0, 2.0), rng.uniform(0, 2.0)
        image0, _, cam0 = plain[i]
        image1, _, cam1 = aug[i]
        assert cam1[0].item() == pytest.approx(cam0[0].item() * 2 ** g, rel=1e-6)
        assert cam1[1].item() == pytest.approx(cam0[1].item() * 2 ** -d, rel=1e-6)
        assert cam1[2:].tolist() == cam0[2:].tolist()
        ratio = float(image1.clamp(max=0.99).mean() / image0.mean())
        if float(image0.max()) * 2 ** (g - d) < 0.99:  # nothing clipped at white
            assert ratio == pytest.approx(2 ** (g - d), rel=0.02)
    aug.set_epoch(1)
    assert not torch.equal(aug[0][2], aug.__class__(root, "packed", transforms=aug.transforms,
                                                     seed=3)[0][2])  # new draws per epoch
    bare = RawDetectionDataset(make_masked_dataset(tmp_path / "np", n=2, noise_profile=None),
                               "packed", transforms=train_transforms("reexpose", opts))
    assert torch.equal(bare[0][2], RawDetectionDataset(tmp_path / "np", "packed")[0][2])


# -- lever 2: copy-paste -------------------------------------------------------------------

@pytest.fixture(scope="module")
def masked(tmp_path_factory):
    from fixtures_canonical import make_masked_dataset

    return make_masked_dataset(tmp_path_factory.mktemp("masked") / "ds", n=6, size=(48, 64))


def _boxes_agree_with_mask(sample):
    """Every box with a mask id is the bounding box of that id's pixels (halved for packed)."""
    from detector.data.copy_paste import mask_box

    scale = 0.5 if sample.representation == "packed" else 1.0
    checked = 0
    for box, o in zip(sample.target["boxes"].tolist(), sample.object_ids.tolist()):
        if o > 0:
            assert box == pytest.approx([v * scale for v in mask_box(sample.mask, o)]), o
            checked += 1
    return checked


@pytest.mark.parametrize("representation", ["mosaic", "packed", "rgb"])
def test_pasted_boxes_and_masks_agree(masked, representation):
    from detector.data.copy_paste import RandomCopyPaste
    from detector.data.dataset import RawDetectionDataset

    ds = RawDetectionDataset(masked, representation)
    t = RandomCopyPaste(probability=1.0, object_probability=0.7, max_shift_fraction=0.3)
    pasted = 0
    for i in range(len(ds)):
        for seed in range(4):
            before = ds.load_sample(i, with_mask=True)
            after = t(before, rng=np.random.default_rng([seed, i]), items=ds)
            assert len(after.target["boxes"]) == len(after.target["labels"]) \
                == len(after.target["iscrowd"]) == len(after.object_ids)
            assert _boxes_agree_with_mask(after) >= 1
            pasted += len(after.object_ids) > len(before.object_ids)
    assert pasted >= 10


def test_paste_scales_by_the_exposure_ratio_and_keeps_the_phase(masked):
    """Pasted photosites are the other capture's, moved by an even offset, times
    H_target / H_source (ISO x t / N^2), clipped at white; the rest is untouched."""
    from detector.data.copy_paste import exposure, paste
    from detector.data.dataset import RawDetectionDataset

    ds = RawDetectionDataset(masked, "mosaic")
    tgt, src = ds.load_sample(0, with_mask=True), ds.load_sample(3, with_mask=True)
    ratio = exposure(tgt.camera) / exposure(src.camera)
    assert ratio != pytest.approx(1.0)
    top, left = 2, -4
    out = paste(tgt, src, src.object_ids.tolist(), (top, left), flip=False, min_visible=0.0)
    region = out.mask > max(tgt.mask.max(), tgt.object_ids.max())
    assert region.any()
    ys, xs = np.nonzero(region)
    want = (src.image[0, ys - top, xs - left] * ratio).clamp(max=1.0)
    assert torch.allclose(out.image[0, ys, xs], want)
    assert torch.equal(out.image[0][~torch.from_numpy(region)],
                       tgt.image[0][~torch.from_numpy(region)])
    assert (src.mask[ys - top, xs - left] > 0).all()
    with pytest.raises(ValueError, match="even offset"):
        paste(tgt, src, src.object_ids.tolist(), (1, 0), flip=False)


def test_occluded_objects_shrink_become_ignore_regions_or_go():
    from detector.data.copy_paste import paste
    from detector.data.sample import ItemSample

    H, W = 20, 40
    mask = np.zeros((H, W), np.uint16)
    mask[2:10, 2:12] = 1      # 80 px: will be fully covered -> dropped
    mask[2:10, 20:30] = 2     # 80 px: 64 covered -> 16 left, 0.2 < 0.3 -> ignore
    mask[12:18, 20:30] = 3    # 60 px: 30 covered -> box shrinks, stays a training box
    src_mask = np.zeros((H, W), np.uint16)
    src_mask[0:12, 0:14] = 5
    src_mask[2:10, 20:28] = 6
    src_mask[12:18, 20:25] = 7
    cam = np.array([100.0, 0.01, 4.0, 35.0])
    boxes = [[2, 2, 12, 10], [20, 2, 30, 10], [20, 12, 30, 18]]

    def sample(m, ids, value):
        return ItemSample(index=0, image=torch.full((1, H, W), value), target=target_of(
            boxes, [1, 2, 3]), camera=cam, representation="mosaic", noise_profile=None,
            level_span=4000.0, mask=m, object_ids=np.array(ids, np.int64))

    out = paste(sample(mask, [1, 2, 3], 0.1), sample(src_mask, [5, 6, 7], 0.6), [5, 6, 7],
                (0, 0), flip=False, min_visible=0.3)
    assert out.target["labels"].tolist() == [2, 3, 1, 2, 3]
    assert out.target["iscrowd"].tolist() == [1, 0, 0, 0, 0]
    assert out.target["boxes"][:2].tolist() == [[28, 2, 30, 10], [25, 12, 30, 18]]
    assert out.target["boxes"][2:].tolist() == [[0, 0, 14, 12], [20, 2, 28, 10],
                                                [20, 12, 25, 18]]
    assert _boxes_agree_with_mask(out) == 5


def test_copy_paste_is_off_without_masks_and_says_so(tmp_path):
    from detector.data.dataset import RawDetectionDataset
    from detector.data.recipe import augmentation_notes
    from fixtures_canonical import make_masked_dataset

    root = make_masked_dataset(tmp_path / "nomask", n=3, with_masks=False)
    spec = "paste,flip"
    ds = RawDetectionDataset(root, "mosaic", transforms=train_transforms(
        spec, {"paste_probability": 1.0}), seed=2)
    notes = augmentation_notes(ds, spec)
    assert len(notes) == 1 and "copy-paste is off" in notes[0] and "3 of 3" in notes[0]
    flip_only = RawDetectionDataset(root, "mosaic", transforms=train_transforms("flip"), seed=2)
    for i in range(3):  # only the flip's draws differ from none: the same coin decides
        assert ds[i][1]["boxes"].shape == flip_only[i][1]["boxes"].shape


# -- all levers: same seed, same bytes; resume; workers ------------------------------------

ALL = "flip,jitter,paste,reexpose"
ALL_ON = {"paste_probability": 1.0, "reexpose_probability": 1.0}


def test_every_lever_draws_from_the_item_generator_only(masked):
    """Two datasets, any order, 0 or 2 workers: the same items to the byte; another epoch
    draws anew."""
    from detector.data.dataset import RawDetectionDataset, collate

    def items(workers=0, order=None, epoch=0):
        ds = RawDetectionDataset(masked, "packed", transforms=train_transforms(ALL, ALL_ON),
                                 seed=11)
        ds.set_epoch(epoch)
        order = order or list(range(len(ds)))
        loader = torch.utils.data.DataLoader(ds, batch_size=None, sampler=order,
                                             num_workers=workers)
        got = {i: item for i, item in zip(order, loader)}
        return [got[i] for i in range(len(ds))]

    def same(a, b):
        return all(torch.equal(x[0], y[0]) and torch.equal(x[2], y[2])
                   and all(torch.equal(x[1][k], y[1][k]) for k in x[1]) for x, y in zip(a, b))

    ref = items()
    assert same(ref, items(order=[5, 2, 0, 4, 1, 3]))
    assert same(ref, items(workers=2))
    assert not same(ref, items(epoch=1))
    plain = RawDetectionDataset(masked, "packed")
    assert any(len(r[1]["boxes"]) > len(plain[i][1]["boxes"]) for i, r in enumerate(ref))
    assert collate(ref[:2])[2].shape == (2, 4)


class KillAt:
    def __init__(self, epoch, step):
        self.at = (epoch, step)

    def on_step(self, epoch, step, losses):
        if (epoch, step) == self.at:
            raise KeyboardInterrupt("simulated kill")

    def on_epoch_end(self, epoch, record):
        return None


def test_a_run_with_every_lever_repeats_its_bytes_and_resumes_to_the_same_weights(
        masked, tmp_path, capsys):
    from detector.checkpoint import load_checkpoint
    from detector.engine.train import TrainConfig, train

    tiny = {"box_batch_size_per_image": 16, "box_head_width": 32, "rpn_batch_size_per_image": 32,
            "rpn_pre_nms_top_n_train": 100, "rpn_post_nms_top_n_train": 50}

    def cfg(out):
        return TrainConfig(data=[f"{masked}#train"], out=str(out), model="raw-cam",
                           representation="packed", backbone="mobilenet_v3", epochs=2, batch=2,
                           lr=0.005, warmup_iters=1, model_options=tiny, progress=False, seed=9,
                           augment=ALL, augment_options=ALL_ON, ema_decay=0.9)

    a = train(cfg(tmp_path / "a"))
    b = train(cfg(tmp_path / "b"))
    with pytest.raises(KeyboardInterrupt):
        train(cfg(tmp_path / "c"), hooks=KillAt(epoch=1, step=1))
    c = train(cfg(tmp_path / "c"), resume=True)
    sa, sb, sc = (load_checkpoint(r.last_checkpoint) for r in (a, b, c))
    for k in sa["state_dict"]:
        assert torch.equal(sa["state_dict"][k], sb["state_dict"][k]), k
        assert torch.equal(sa["state_dict"][k], sc["state_dict"][k]), k
    for k in sa["ema"]["shadow"]:
        assert torch.equal(sa["ema"]["shadow"][k], sc["ema"]["shadow"][k]), k
    assert sa["train_config"]["augment"] == "paste,reexpose,jitter,flip"
    assert "note:" not in capsys.readouterr().out  # masks and noise profiles on every item
