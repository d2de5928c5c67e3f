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
