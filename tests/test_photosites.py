"""Binned output sites (synth.sensor.photosites), DNG identity/levels, several captures per render."""

from __future__ import annotations

import json

import numpy as np
import pytest

from synth.sensor.model import SensorModel, load_profile
from synth.sensor.photosites import (
    Digitiser,
    area_photosites,
    mean_of_photosites,
    parse_photosites,
    photosite_moments,
)


@pytest.fixture(scope="module")
def d3200():
    model = SensorModel(load_profile("nikon-d3200"))
    p = model.profile

    def digitiser(black):
        return Digitiser(model.gain_dn_per_e(100), p.read_noise_pre_e, model.read_noise_post_dn(),
                         black, 2 ** p.adc_bits - 1, p.white_level_dn, p.full_well_e)
    return model, digitiser


def exact_mean(mu, n, d, rng, sites):
    total = np.zeros(sites)
    for _ in range(n):
        e = np.minimum(rng.poisson(np.full(sites, mu)).astype(float), d.full_well_e)
        total += d.digitise(e, np.zeros(sites), rng)
    return total / n


def test_area_model_counts_photosites_of_each_colour_in_the_footprint():
    assert area_photosites(6016, 4000, 300, 200).counts == (100, 201, 100)
    assert area_photosites(6016, 4000, 601, 400).counts == (25, 50, 25)
    assert parse_photosites("single") == (1, 1, 1) and parse_photosites("area") == "area"


def test_issue_case_mean_is_unbiased(d3200):
    """5 e- per G photosite, ISO 100, 50 G photosites, a pedestal of 5 DN: mean 0.858 DN."""
    model, digitiser = d3200
    d = digitiser(5)
    out = mean_of_photosites(np.full(40000, 5.0), np.zeros(40000), 50, d, np.random.default_rng(0))
    assert out.mean() - 5 == pytest.approx(5 * model.gain_dn_per_e(100), rel=0.01)
    # per-photosite variance (read + shot + 1/12 rounding) over 50 photosites
    k, s = model.gain_dn_per_e(100), d.noise_dn
    assert out.var() == pytest.approx((k * k * 5 + s * s + 1 / 12) / 50, rel=0.05)
    assert len(np.unique(out)) > 50  # not re-quantised to two values


def variance_se(x):
    """Monte Carlo standard error of the sample variance of ``x`` (from its 4th moment)."""
    dev2 = (x - x.mean()) ** 2
    return float(np.sqrt(max((dev2 ** 2).mean() - dev2.mean() ** 2, 0.0) / x.size))


@pytest.mark.parametrize("black,mu,sites", [
    (0, 0.0, 20000), (0, 5.0, 20000), (0, 50.0, 20000), (0, 23205.6, 20000), (0, 23440.0, 20000),
    (0, 23800.0, 20000), (0, 24000.0, 200000), (0, 24300.0, 20000), (0, 30000.0, 20000)])
def test_moments_match_a_per_photosite_simulation(d3200, black, mu, sites):
    """Clipping at 0 (black 0) and at white: the mean of n digitised photosites.

    Mean and variance agree within 4 Monte Carlo standard errors (the variance's from the
    samples' 4th moment: near white the distribution is an atom plus a tail, so 200000 sites
    there, where the old 3x variance error is 9 SE; 1e-6 DN floors the mean where no simulated
    photosite escapes the clip). The well holds
    24000 e- and white is 23442 e- at ISO 100: beyond the well every photosite reads white.
    """
    _, digitiser = d3200
    d = digitiser(black)
    rng = np.random.default_rng(1)
    est = mean_of_photosites(np.full(sites, mu), np.zeros(sites), 50, d, rng)
    ref = exact_mean(mu, 50, d, rng, sites)
    se = np.sqrt((est.var() + ref.var()) / est.size)  # Monte Carlo error of the two means
    assert est.mean() == pytest.approx(ref.mean(), abs=1e-6 + 4 * se)
    se_var = np.hypot(variance_se(est), variance_se(ref))
    assert abs(est.var() - ref.var()) <= 4 * se_var
    assert se_var <= 0.1 * ref.var() or ref.var() == 0  # the check has teeth
    m, _ = photosite_moments(np.array([mu]), np.zeros(1), d)
    assert m[0] == pytest.approx(ref.mean(), abs=1e-6 + 4 * se)
    # Sites whose photosites all clipped read exactly white, about as often as simulated (the
    # censored normal's atom is not P(all clipped) exactly: 0.643 against 0.619 at 23800 e-).
    at_white = (est == d.high_dn).mean(), (ref == d.high_dn).mean()
    assert at_white[0] == pytest.approx(at_white[1], abs=0.03 + 4 * np.sqrt(at_white[1] / est.size))


def test_binned_frame_is_stored_scaled_and_rawpy_reads_every_level(tmp_path):
    import rawpy

    from synth.sensor.dng import read_noise_profile, write_dng
    from synth.sensor.model import CameraSettings

    model = SensorModel(load_profile("nikon-d3200"))
    sites = area_photosites(6016, 4000, 96, 64)
    f = model.expose(np.full((64, 96, 3), 2e-4), CameraSettings(800, 0.01, 4, 35),
                     np.random.default_rng(0), photosites_averaged=sites)
    assert f.dn_scale == 16 and f.white_level == 4025 * 16 and f.black_level == 0
    nprof = [1e-5, 1e-7, 2e-5, 2e-7, 1e-5, 1e-7]
    path = write_dng(tmp_path / "x.dng", f.mosaic, black_level=f.black_level,
                     white_level=f.white_level, iso=800, exposure_time_s=0.01, f_number=4,
                     focal_length_mm=35, make="rawsight", model="rawsight synth nikon-d3200",
                     unique_camera_model="NIKON CORPORATION NIKON D3200", noise_profile=nprof)
    with rawpy.imread(str(path)) as raw:
        assert list(raw.black_level_per_channel) == [0, 0, 0, 0]
        assert raw.white_level == 4025 * 16
        cw = raw.camera_white_level_per_channel
        assert cw is None or list(cw) == [4025 * 16] * 4
        assert np.array_equal(raw.raw_image_visible, f.mosaic)
    assert read_noise_profile(path) == pytest.approx(nprof)


def test_captures_per_scene_ids_splits_resume(tmp_path):
    from test_generate import StandInRenderer, tree

    from synth.dataset.generate import generate_dataset
    from synth.dataset.item import build_job

    job = build_job(width=32, height=24, spp=2, seed=5, captures_per_scene=3)
    a = generate_dataset(job, tmp_path / "a", 4, renderer=StandInRenderer(), progress=False)
    ids = a["manifest"]["ids"]
    assert ids[:3] == ["000000_c0", "000000_c1", "000000_c2"] and len(ids) == 12
    test = (tmp_path / "a" / "splits" / "test.txt").read_text().split()
    scenes_test = {i.split("_")[0] for i in test}
    assert all(i in test for s in scenes_test for i in ids if i.startswith(s))
    metas = [json.loads((tmp_path / "a" / "meta" / f"{i}.json").read_text()) for i in ids[:3]]
    assert {m["capture"]["scene_id"] for m in metas} == {"000000"}
    assert len({(m["camera"]["iso"], m["camera"]["exposure_time_s"]) for m in metas}) > 1
    assert len({m["camera"]["f_number"] for m in metas}) == 1
    # resume a partly written scene: drop one capture's meta (uncommitted) and rerun
    (tmp_path / "a" / "meta" / "000002_c1.json").unlink()
    r = StandInRenderer()
    b = generate_dataset(job, tmp_path / "a", 4, renderer=r, progress=False)
    assert b["made"] == ["000002_c1"] and r.render_calls == 1
    generate_dataset(job, tmp_path / "c", 4, renderer=StandInRenderer(), progress=False)
    assert tree(tmp_path / "a") == tree(tmp_path / "c")
    # K = 1 keeps the plain ids
    one = generate_dataset(build_job(width=32, height=24, spp=2, seed=5), tmp_path / "one", 2,
                           renderer=StandInRenderer(), progress=False)
    assert one["manifest"]["ids"] == ["000000", "000001"]


@pytest.mark.parametrize("black", [0, 150])
def test_dark_sites_fast_path_gives_the_same_bits(d3200, black, monkeypatch):
    """Where the top clip is out of reach, the clipped moments skip its special functions,
    exactly 1 and 0 in float64 (issue 24): bit-identical to the full expression, for the
    Gaussian moments of bright sites and the Poisson terms of dark ones, and the fast path
    must be taken."""
    import synth.sensor.photosites as ph

    _, digitiser = d3200
    d = digitiser(black)
    rng = np.random.default_rng(7)
    kk, s_dn = d.gain_dn_per_e, d.noise_dn
    mu = rng.uniform(12.0, 5e3, 100)
    offset = rng.normal(0.0, 3.0, (400, 1))
    cases = [(black + kk * offset[:100, 0] + kk * mu, np.sqrt(kk * kk * mu + s_dn * s_dn)),
             (black + kk * offset + kk * np.arange(49.0)[None, :], s_dn)]
    calls = []
    real_ndtr = ph._ndtr
    monkeypatch.setattr(ph, "_ndtr", lambda x: calls.append(1) or real_ndtr(x))
    for m, s in cases:
        calls.clear()
        fast = ph._clipped_moments(m, s, float(d.high_dn))
        fast_calls = len(calls)
        with monkeypatch.context() as patch:
            patch.setattr(ph, "TOP_CLIP_OUT_OF_REACH_SD", float("inf"))
            calls.clear()
            full = ph._clipped_moments(m, s, float(d.high_dn))
        assert fast_calls < len(calls)
        for a, b in zip(fast, full):
            assert a.tobytes() == b.tobytes()


# --- the Poisson mixture on each site's own range (issue 24) -----------------------------

#: The Poisson mass beyond ceil(mu + 8 sqrt(mu) + 8) is below this for every mu < 12 e-
#: (scipy.special.pdtrc on a grid: 1.50e-15 at mu = 11.67).
POISSON_TAIL_MASS = 1.5e-15


def dark_sites(d, rng, n=3000):
    """Means 0 .. 12 e- (most of them dark, as a night frame's), offsets of a few e- (DSNU,
    rows): around the bottom clip for black 0, around the top one for a black near white."""
    mu = np.concatenate([[0.0, 1e-9, 11.999], 12.0 * rng.uniform(0.0, 1.0, n) ** 2])
    return mu, d.black_dn + d.gain_dn_per_e * rng.normal(0.0, 3.0, mu.size)


def left_out_bounds(mu, base, d):
    """Upper bounds of what the terms k > K = ceil(mu + 8 sqrt(mu) + 8) add to E[q] and
    E[q^2]: E[q | k] <= |base| + K k + s + 0.5 (q <= max(X, 0) + 0.5 for X ~ N(base + K k,
    s^2); 2 s + 1 covers the Euler-Maclaurin terms too) summed with the Poisson tail's
    P(X > K), E[X; X > K] = mu P(X > K - 1), E[X^2; X > K] = mu^2 P(X > K - 2) + mu P(X > K - 1)."""
    from scipy.special import pdtrc  # P(X > k), X ~ Poisson(mu)

    last_k = np.ceil(mu + 8.0 * np.sqrt(mu) + 8.0)
    tail0, tail1, tail2 = (pdtrc(last_k - j, mu) for j in (0, 1, 2))
    gain, a = d.gain_dn_per_e, np.abs(base) + 2.0 * d.noise_dn + 1.0
    first = a * tail0 + gain * mu * tail1
    second = 2.0 * a * a * tail0 + 2.0 * gain * gain * (mu * mu * tail2 + mu * tail1)
    return first, second


@pytest.mark.parametrize("iso,black", [(100, 0), (6400, 0), (800, 150), (3200, 4010)])
def test_per_site_poisson_range_matches_the_plane_wide_sum(d3200, iso, black):
    """Summing each site's Poisson terms only to its own K = ceil(mu + 8 sqrt(mu) + 8)
    leaves out less than POISSON_TAIL_MASS of its Poisson mass: E[q] and E[q^2] move from
    the sum to the plane's largest mean by at most what those terms can add
    (:func:`left_out_bounds`), plus float rounding (the sums run over other terms)."""
    from synth.sensor.photosites import poisson_mixture_moments

    model, _ = d3200
    p = model.profile
    d = Digitiser(model.gain_dn_per_e(iso), p.read_noise_pre_e, model.read_noise_post_dn(),
                  black, 2 ** p.adc_bits - 1, p.white_level_dn, p.full_well_e)
    mu, base = dark_sites(d, np.random.default_rng(iso + black))
    e1, e2 = poisson_mixture_moments(mu, base, d)
    r1, r2 = poisson_mixture_moments(mu, base, d, per_site_range=False)
    bound1, bound2 = left_out_bounds(mu, base, d)
    from scipy.special import pdtrc

    assert pdtrc(np.ceil(mu + 8.0 * np.sqrt(mu) + 8.0), mu).max() <= POISSON_TAIL_MASS
    # Rounding: the new sums take the terms in other groupings and (away from the top
    # clip) in another algebraic form, so allow 256 ulps of the terms' sizes (|m| + s and
    # m^2 + s^2 with the Poisson weights; measured: up to 22 and 100) before the clip's
    # cancellation.
    eps = np.finfo(np.float64).eps
    m_abs = np.abs(base) + d.gain_dn_per_e * mu
    size1 = m_abs + d.noise_dn + 1.0
    size2 = m_abs ** 2 + d.gain_dn_per_e ** 2 * mu + d.noise_dn ** 2 + 1.0
    assert np.all(np.abs(e1 - r1) <= bound1 + 256 * eps * size1)
    assert np.all(np.abs(e2 - r2) <= bound2 + 256 * eps * size2)
    high = float(d.high_dn)
    assert np.all(r1 > 0) and np.all(r1 < high)  # inside the clips: neither side saturates
    if black > high / 2:  # the top clip is within reach of these sites (the full expression)
        assert np.min(high - r1) < 5 * d.noise_dn
    # the bound is far below the 1/16 DN a stored value resolves
    assert np.max(bound1) < 1e-10


def test_per_site_poisson_range_leaves_the_bright_sites_bit_identical(d3200):
    """Sites of 12 e- and more keep their Gaussian moments to the bit, and a dark site's
    moments depend on that site alone (not on the largest mean in the plane)."""
    import synth.sensor.photosites as ph

    _, digitiser = d3200
    d = digitiser(0)
    rng = np.random.default_rng(3)
    mu = np.concatenate([rng.uniform(0.0, 12.0, 300), rng.uniform(12.0, 3e4, 300)])
    offset = rng.normal(0.0, 3.0, mu.size)
    m, v = photosite_moments(mu, offset, d)
    bright = mu >= ph.POISSON_MIXTURE_MAX_E
    kk = d.gain_dn_per_e
    # the whole plane through the Gaussian expression, as before the cut
    gm, gq = ph._clipped_moments(d.black_dn + kk * offset + kk * mu,
                                 np.sqrt(kk * kk * mu + d.noise_dn ** 2), float(d.high_dn))
    assert m[bright].tobytes() == gm[bright].tobytes()
    assert v[bright].tobytes() == np.maximum(gq - gm * gm, 0.0)[bright].tobytes()
    dim = np.flatnonzero(mu < 1.0)  # their own range is short: the plane's would be 49 terms
    alone = photosite_moments(mu[dim], offset[dim], d)
    assert alone[0].tobytes() == m[dim].tobytes() and alone[1].tobytes() == v[dim].tobytes()


def test_per_site_poisson_range_frame_in_all_four_phases(d3200):
    """A dark frame at ISO 6400 (every CFA phase averages its own photosites): the stored
    mosaic of the per-site range and of the plane-wide one differ in at most 1 site in
    10,000, by at most one stored unit (1/16 DN)."""
    import functools

    import synth.sensor.photosites as ph
    from synth.sensor.model import CameraSettings

    model, _ = d3200
    sites = area_photosites(6016, 4000, 96, 64)
    radiance = np.random.default_rng(5).uniform(0.0, 5e-6, (64, 96, 3))
    camera = CameraSettings(6400, 0.01, 4, 35)
    new = model.expose(radiance, camera, np.random.default_rng(0), photosites_averaged=sites)
    real = ph.poisson_mixture_moments
    ph.poisson_mixture_moments = functools.partial(real, per_site_range=False)
    try:
        old = model.expose(radiance, camera, np.random.default_rng(0), photosites_averaged=sites)
    finally:
        ph.poisson_mixture_moments = real
    diff = np.abs(new.mosaic.astype(np.int64) - old.mosaic)
    assert diff.max() <= 1 and (diff > 0).mean() <= 1e-4
    assert new.stats["mean_signal_e"] < 6.0  # most sites in the mixture's domain (< 12 e-)
