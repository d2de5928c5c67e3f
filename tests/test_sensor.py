"""The physical sensor model, its profiles, the exposure rules, the ISP and DNG round trips.

Tiny synthetic radiance arrays (synth.units), no Mitsuba. Consistency checks between two
computations (model formulas vs statistics of simulated frames), not golden pixels.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from synth import units
from synth.errors import InputError
from synth.sensor.exposure import (
    F_NUMBER_THIRDS,
    ISO_THIRDS,
    SHUTTER_THIRDS_S,
    check_rule_against_profile,
    choose_exposure,
    ev100_from_luminance,
    exposure_value,
    meter_luminance,
    parse_exposure_config,
)
from synth.sensor.model import (
    CFA_PATTERNS,
    CameraSettings,
    SensorModel,
    available_profiles,
    cfa_channel_map,
    load_profile,
)

PROFILES = available_profiles()
SUN_LUX = 100_000.0  # clear-sky midday sun + sky on a horizontal card
GREY = 0.18


def model_of(name: str) -> SensorModel:
    return SensorModel(load_profile(name))


def uniform(lum_cd_m2: float, shape=(64, 64)) -> np.ndarray:
    return np.broadcast_to(units.radiance_from_luminance(lum_cd_m2), (*shape, 3)).copy()


def site_mean(frame, channel: int) -> float:
    ch = cfa_channel_map(frame.cfa_pattern, *frame.mosaic.shape)
    return float(frame.mosaic[ch == channel].astype(np.float64).mean() - frame.black_level)


def temporal_var_dn(a, b) -> float:
    d = a.mosaic.astype(np.float64) - b.mosaic.astype(np.float64)
    return 0.5 * float(d.var())


# --------------------------------------------------------------------------- profiles


def test_shipped_profiles_include_d3200_and_an_automotive_sensor():
    assert "nikon-d3200" in PROFILES
    assert "onsemi-ar0132at" in PROFILES
    d3200 = load_profile("nikon-d3200")
    assert (d3200.black_level_dn, d3200.white_level_dn, d3200.adc_bits) == (0, 4025, 12)
    assert d3200.cfa_pattern == "RGGB" and d3200.pixel_pitch_um == pytest.approx(3.85)
    # LibRaw colordata.cpp: { 7013,-1408,-635,-5268,12902,2640,-1470,2801,7379 } / 10000
    assert d3200.color_matrix[:3] == pytest.approx((0.7013, -0.1408, -0.0635))


@pytest.mark.parametrize("name", PROFILES)
def test_every_profile_value_has_a_source_and_a_consistent_iso(name):
    profile = load_profile(name)
    for key, src in profile.sources.items():
        assert src.strip(), key
    assert "full_well_e" in profile.sources and "color_matrix" in profile.sources
    # ISO calibration: the model's ISO 12232 saturation speed within 1/3 stop of base ISO.
    s = SensorModel(profile).saturation_iso()
    assert abs(math.log2(s / profile.iso_base)) < 1 / 3


def test_unknown_sensor_is_a_clear_error():
    with pytest.raises(InputError, match="unknown sensor 'nikon-d9'.*nikon-d3200"):
        load_profile("nikon-d9")


def test_a_profile_value_without_source_is_refused(tmp_path):
    text = (load_profile("nikon-d3200").path and
            open(load_profile("nikon-d3200").path).read())
    start = text.index("white_level_dn:\n  value: 4025\n") + len("white_level_dn:\n  value: 4025\n")
    end = text.index("\ncolor_matrix:", start) + 1
    bad = text[:start] + text[end:]  # white_level_dn without its source
    assert bad != text
    (tmp_path / "bad.yaml").write_text(bad)
    with pytest.raises(InputError, match="white_level_dn.*'value' and 'source'"):
        load_profile(tmp_path / "bad.yaml")
    inverted = text.replace("value: 4025", "value: 8").replace("black_level_dn:\n  value: 0",
                                                               "black_level_dn:\n  value: 10")
    (tmp_path / "inv.yaml").write_text(inverted)
    with pytest.raises(InputError, match="black_level_dn < white_level_dn"):
        load_profile(tmp_path / "inv.yaml")


# --------------------------------------------------------------------------- exposure physics


@pytest.mark.parametrize("name", PROFILES)
def test_sunny_16_puts_a_grey_card_at_the_meter_target(name):
    model = model_of(name)
    card = uniform(GREY * SUN_LUX / math.pi)
    cam = CameraSettings(iso=100, exposure_time_s=1 / 100, f_number=16, focal_length_mm=50)
    frame = model.expose(card, cam, np.random.default_rng(0), vignetting=False)
    p = model.profile
    frac = site_mean(frame, 1) / (p.white_level_dn - p.black_level_dn)
    assert 0.10 <= frac <= 0.25, frac
    # and sunny 16 is within a stop of what the ISO 2720 meter equation says for this card
    # (K = 12.5: EV 15.48 for its 5730 cd/m^2; sunny 16 at ISO 100 is EV 14.64)
    card_cd_m2 = float(units.luminance_cd_m2(card).mean())
    assert card_cd_m2 == pytest.approx(GREY * SUN_LUX / math.pi, rel=1e-6)
    assert abs(exposure_value(16, 1 / 100) - ev100_from_luminance(card_cd_m2)) <= 1.0


def test_doubling_exposure_time_doubles_the_signal_below_saturation():
    model = model_of("nikon-d3200")
    scene = uniform(400.0)
    sig = []
    for t in (1 / 200, 1 / 100):
        f = model.expose(scene, CameraSettings(200, t, 5.6, 35), np.random.default_rng(1))
        assert f.stats["saturated_fraction"] == 0
        sig.append(site_mean(f, 1))
    assert sig[1] / sig[0] == pytest.approx(2.0, rel=0.01)


def test_raising_iso_raises_signal_and_lowers_input_referred_read_noise():
    model = model_of("nikon-d3200")
    scene = uniform(50.0)
    dark = np.zeros((128, 128, 3))
    signal, noise_e = {}, {}
    for iso in (100, 800):
        f = model.expose(scene, CameraSettings(iso, 1 / 500, 8, 35), np.random.default_rng(2))
        signal[iso] = site_mean(f, 1)
        # dark pair with a pedestal (black 0 clips half of the noise), differenced: temporal only
        a, b = (model.photons_to_raw(dark, iso, 1e-3, np.random.default_rng(s), black_level=40)
                for s in (3, 4))
        k = model.gain_dn_per_e(iso)
        noise_e[iso] = math.sqrt(temporal_var_dn(a, b) - 1 / 12) / k
        assert noise_e[iso] == pytest.approx(model.read_noise_e(iso), rel=0.05)
    assert signal[800] / signal[100] == pytest.approx(8.0, rel=0.02)
    assert noise_e[800] < 0.6 * noise_e[100]


def test_shot_noise_is_poisson_in_electrons():
    model = model_of("nikon-d3200")
    iso = 400
    k = model.gain_dn_per_e(iso)
    for photons_mean in (500.0, 4000.0):
        photons = np.zeros((128, 128, 3))
        photons[..., 1] = photons_mean
        a, b = (model.photons_to_raw(photons, iso, 1e-3, np.random.default_rng(s), black_level=40)
                for s in (5, 6))
        dark_a, dark_b = (model.photons_to_raw(np.zeros_like(photons), iso, 1e-3,
                                               np.random.default_rng(s), black_level=40)
                          for s in (7, 8))
        ch = cfa_channel_map("RGGB", 128, 128) == 1
        mean_e = (0.5 * (a.mosaic[ch].mean() + b.mosaic[ch].mean()) - dark_a.mosaic[ch].mean()) / k
        d = a.mosaic[ch].astype(float) - b.mosaic[ch]
        dd = dark_a.mosaic[ch].astype(float) - dark_b.mosaic[ch]
        var_e = (0.5 * d.var() - 0.5 * dd.var()) / k ** 2
        assert var_e == pytest.approx(mean_e, rel=0.04)


@pytest.mark.parametrize("pattern", CFA_PATTERNS)
def test_each_site_samples_its_own_cfa_channel(pattern):
    """Pure single-band light: each site's mean is its channel's QE for that band."""
    model = model_of("nikon-d3200")
    qe = np.asarray(model.profile.colour_response)
    for band in range(3):
        photons = np.zeros((64, 64, 3))
        photons[..., band] = 3000.0
        f = model.photons_to_raw(photons, 400, 1e-3, np.random.default_rng(band),
                                 cfa_pattern=pattern, black_level=30)
        assert f.cfa_pattern == pattern
        k = model.gain_dn_per_e(400)
        for c in range(3):
            expect = qe[c, band] * 3000.0 * k
            assert site_mean(f, c) == pytest.approx(expect, rel=0.03, abs=0.3)


def test_full_well_and_white_level_clip():
    model = model_of("nikon-d3200")
    f = model.expose(uniform(1e6, (8, 8)), CameraSettings(100, 1 / 10, 4, 35),
                     np.random.default_rng(0))
    assert (f.mosaic == 4025).all()
    # The AR0132's full well reads 168 + 0.1603 * 24500 = 4095.35 DN, just above its white
    # (4095): a saturating frame reaches the clip, and read noise after the well (0.93 DN)
    # leaves some sites at 4094 and below, as often as the Gaussian says.
    p = load_profile("onsemi-ar0132at")
    m = SensorModel(p)
    f = m.expose(uniform(1e7), CameraSettings(100, 0.02, 2, 6), np.random.default_rng(0))
    assert f.mosaic.max() == p.white_level_dn
    well_dn = p.black_level_dn + m.gain_dn_per_e(100) * p.full_well_e
    noise_dn = math.hypot(m.gain_dn_per_e(100) * p.read_noise_pre_e, m.read_noise_post_dn())
    at_white = 0.5 * math.erfc(-(well_dn - (p.white_level_dn - 0.5)) / noise_dn / math.sqrt(2))
    assert (f.mosaic == p.white_level_dn).mean() == pytest.approx(
        at_white, abs=4 * math.sqrt(at_white * (1 - at_white) / f.mosaic.size))
    assert f.mosaic.min() >= well_dn - 6 * noise_dn  # all saturated, none far below


def test_cos4_falloff_darkens_the_corners():
    model = model_of("nikon-d3200")
    cam = CameraSettings(100, 1 / 100, 8, 18)
    photons = model.photons_per_site(uniform(1000.0, (40, 60)), cam)
    ratio = photons[0, 0, 1] / photons[20, 30, 1]
    half_w, half_h = model.profile.sensor_width_mm / 2, model.profile.sensor_width_mm * 40 / 60 / 2
    r2 = (half_w * 59 / 60) ** 2 + (half_h * 39 / 40) ** 2
    assert ratio == pytest.approx((18 ** 2 / (18 ** 2 + r2)) ** 2, rel=0.02)
    assert ratio < 0.5


def test_fixed_pattern_is_the_sensors_own_and_noise_is_the_generators():
    model = model_of("onsemi-ar0132at")
    photons = np.full((32, 32, 3), 2000.0)
    a = model.photons_to_raw(photons, 100, 0.01, np.random.default_rng(1))
    b = model.photons_to_raw(photons, 100, 0.01, np.random.default_rng(1))
    c = model.photons_to_raw(photons, 100, 0.01, np.random.default_rng(2))
    assert np.array_equal(a.mosaic, b.mosaic)
    assert not np.array_equal(a.mosaic, c.mosaic)
    prnu1, dsnu1 = model.fixed_patterns(32, 32)
    prnu2, dsnu2 = model.fixed_patterns(32, 32)
    assert np.array_equal(prnu1, prnu2) and np.array_equal(dsnu1, dsnu2)


def test_averaging_photosites_lowers_noise_by_its_square_root():
    model = model_of("nikon-d3200")
    photons = np.zeros((128, 128, 3))
    photons[..., 1] = 2000.0
    var = {}
    for n in (1, 25):
        a, b = (model.photons_to_raw(photons, 800, 1e-3, np.random.default_rng(s),
                                     black_level=20, photosites_averaged=n) for s in (1, 2))
        ch = cfa_channel_map("RGGB", 128, 128) == 1
        var[n] = 0.5 * (a.mosaic_dn()[ch] - b.mosaic_dn()[ch]).var()
    # Each photosite is rounded before the mean (its 1/12 DN^2 averages down with it).
    assert var[25] == pytest.approx(var[1] / 25, rel=0.15)


@pytest.mark.parametrize("photosites", [1, (4, 8, 4)])
def test_the_one_analytic_noise_is_what_dark_frames_show_and_what_the_dng_says(photosites):
    import dataclasses

    from synth.sensor.flatfield import site_nominal

    # the D3200 with some row noise, so that every term of the variance is in play
    model = SensorModel(dataclasses.replace(load_profile("nikon-d3200"), row_noise_e=1.0))
    iso, t_s, size = 1600, 0.05, 192
    a, b = (model.photons_to_raw(np.zeros((size, size, 3)), iso, t_s, np.random.default_rng(s),
                                 black_level=200, photosites_averaged=photosites) for s in (1, 2))
    noise = model.site_noise(iso, t_s, a.photosites, a.dn_scale)
    dark = noise.dark_variance_dn2()
    for c in (0, 1, 2):  # R, G, B: temporal variance of a dark site from a frame difference
        ch = cfa_channel_map("RGGB", size, size) == c
        measured = 0.5 * (a.mosaic_dn()[ch] - b.mosaic_dn()[ch]).var()
        # sampling error of a variance: 2 / N of the sites, and of the row share 2 / rows
        row_share = noise.gain_dn_per_e ** 2 * noise.row_noise_e2[c] / dark[c]
        rel_sd = math.sqrt(2.0 / ch.sum() + row_share ** 2 * 2.0 / (size // 2))
        assert measured == pytest.approx(dark[c], rel=4 * rel_sd)
    # the DNG NoiseProfile and flatfield's nominal are that one variance, normalised or not
    tag = model.noise_profile(a, t_s)
    span = (a.white_level - a.black_level) / a.dn_scale
    gains = noise.site_gain_dn_per_e()
    assert tag[0::2] == pytest.approx([g / span for g in gains], rel=1e-12)
    assert tag[1::2] == pytest.approx([d / span ** 2 for d in dark], rel=1e-12)
    nominal = site_nominal(model, a.photosites, iso, t_s, a.dn_scale)
    assert [nominal["dark_variance_dn2"][c] for c in "RGB"] == list(dark)
    assert [nominal["gain_dn_per_e"][c] for c in "RGB"] == list(gains)


def test_bad_physical_inputs_are_clear_errors():
    model = model_of("nikon-d3200")
    cam = CameraSettings(100, 0.01, 8, 35)
    rng = np.random.default_rng(0)
    bad = uniform(10.0, (4, 4))
    bad[0, 0, 0] = np.nan
    with pytest.raises(InputError, match="NaN"):
        model.expose(bad, cam, rng)
    with pytest.raises(InputError, match="negative"):
        model.expose(-uniform(10.0, (4, 4)), cam, rng)
    with pytest.raises(InputError, match="ISO 50 is outside the nikon-d3200 range 100..12800"):
        model.expose(uniform(10.0, (4, 4)), CameraSettings(50, 0.01, 8, 35), rng)
    with pytest.raises(InputError, match="exposure_time_s is -0.01; need a positive"):
        CameraSettings(100, -0.01, 8, 35)
    with pytest.raises(InputError, match="outside the nikon-d3200 range"):
        model.expose(uniform(10.0, (4, 4)), CameraSettings(100, 60.0, 8, 35), rng)
    with pytest.raises(InputError, match="even"):
        model.expose(uniform(10.0, (3, 4)), cam, rng)


# --------------------------------------------------------------------------- exposure rules


def test_auto_exposure_follows_a_program_line_within_the_profile():
    profile = load_profile("nikon-d3200")
    rule = parse_exposure_config({"mode": "auto", "ev_compensation": 0.0,
                                  "program_shift_stops": 0.0})
    rng = np.random.default_rng(0)
    choices = {}
    for lum in (5000.0, 300.0, 20.0, 0.5):
        c = choose_exposure(rule, profile, focal_length_mm=35, scene_f_number=8,
                            scene_exposure_time_s=0.01, rng=rng, metered_luminance_cd_m2=lum)
        n_lo, n_hi = profile.f_number_limits(35)
        assert n_lo <= c.f_number <= n_hi and c.f_number in F_NUMBER_THIRDS
        assert c.exposure_time_s in SHUTTER_THIRDS_S and c.iso in ISO_THIRDS
        assert profile.iso_min <= c.iso <= 3200
        choices[lum] = c
    sun, room, night = choices[5000.0], choices[20.0], choices[0.5]
    # bright: small aperture and short time at base ISO, correctly exposed (within 1/3 stop)
    assert sun.iso == 100 and sun.f_number >= 8 and sun.exposure_time_s <= 1 / 250
    ev_needed = math.log2(5000.0 * sun.iso / 12.5)
    assert abs(exposure_value(sun.f_number, sun.exposure_time_s) - ev_needed) < 0.34
    # dim: widest aperture, ISO raised before the shutter drops below hand-holding
    assert room.f_number == pytest.approx(profile.f_number_limits(35)[0], abs=0.3)
    assert room.iso > 100 and room.exposure_time_s <= 1 / 50
    # dark: auto-ISO maxed out, then a slow shutter
    assert night.iso == 3200 and night.exposure_time_s > 1 / 50


def test_fixed_and_sampled_exposure_and_their_errors():
    profile = load_profile("nikon-d3200")
    rng = np.random.default_rng(0)
    fixed = parse_exposure_config({"mode": "fixed", "iso": 400, "exposure_time_s": 0.004})
    c = choose_exposure(fixed, profile, focal_length_mm=35, scene_f_number=5.6,
                        scene_exposure_time_s=0.01, rng=rng)
    assert (c.iso, c.exposure_time_s, c.f_number) == (400, 0.004, 5.6)
    sampled = parse_exposure_config({"mode": "sampled", "iso": {"log_uniform": [100, 1600]},
                                     "exposure_time_s": {"choice": [0.001, 0.01]}})
    for _ in range(20):
        c = choose_exposure(sampled, profile, focal_length_mm=35, scene_f_number=5.6,
                            scene_exposure_time_s=0.01, rng=rng)
        assert 100 <= c.iso <= 1600 and c.iso in ISO_THIRDS
        assert c.exposure_time_s in (1 / 1000, 1 / 100)
    with pytest.raises(InputError, match="unknown key.*shutter"):
        parse_exposure_config({"mode": "fixed", "shutter": 0.01})
    with pytest.raises(InputError, match="exposure.exposure_time_s: must be positive"):
        parse_exposure_config({"mode": "fixed", "exposure_time_s": -0.01})
    with pytest.raises(InputError, match="exposure.iso: ISO 25600 is outside"):
        check_rule_against_profile(parse_exposure_config({"mode": "fixed", "iso": 25600}), profile)


def test_centre_weighted_metering_favours_the_centre():
    img = uniform(100.0, (40, 60))
    img[15:25, 22:38] *= 10
    assert meter_luminance(img, "centre_weighted") > meter_luminance(img, "average") > 100.0


# --------------------------------------------------------------------------- DNG and ISP


def test_dng_round_trip_through_rawpy_and_detector_inspect(tmp_path):
    import rawpy

    from rawsight_format.rawmeta import read_raw_metadata
    from synth.sensor.dng import write_dng

    model = model_of("nikon-d3200")
    p = model.profile
    cam = CameraSettings(iso=800, exposure_time_s=1 / 250, f_number=5.6, focal_length_mm=35)
    frame = model.expose(uniform(300.0, (40, 60)), cam, np.random.default_rng(0))
    path = write_dng(tmp_path / "x.dng", frame.mosaic, cfa_pattern="RGGB",
                     black_level=frame.black_level, white_level=frame.white_level,
                     make=p.make, model=p.model, color_matrix=p.color_matrix,
                     as_shot_neutral=p.as_shot_neutral, **cam.to_dict())
    with rawpy.imread(str(path)) as raw:
        assert np.array_equal(raw.raw_image_visible, frame.mosaic)
        assert raw.white_level == 4025
        assert list(raw.black_level_per_channel) == [0, 0, 0, 0]
        np.testing.assert_allclose(np.asarray(raw.rgb_xyz_matrix)[:3].ravel(), p.color_matrix,
                                   atol=1e-4)
    meta = read_raw_metadata(path)
    assert meta.error is None and meta.decodable
    assert meta.camera() == {"iso": 800.0, "exposure_time_s": 1 / 250, "f_number": 5.6,
                             "focal_length_mm": 35.0}
    assert (meta.cfa_pattern, meta.black_level, meta.white_level) == ("RGGB", 0.0, 4025.0)
    assert (meta.make, meta.model, meta.width, meta.height) == (p.make, p.model, 60, 40)


def test_isp_renders_grey_as_neutral_and_colours_as_themselves():
    from synth.sensor.isp import render_srgb8

    model = model_of("nikon-d3200")
    p = model.profile
    img = uniform(3000.0, (48, 64))
    img[:, 32:] = units.radiance_from_luminance(3000.0, chroma=(1.0, 0.15, 0.15))
    cam = CameraSettings(100, 1 / 100, 8, 50)
    f = model.expose(img, cam, np.random.default_rng(0), vignetting=False)
    rgb = render_srgb8(f.mosaic, cfa_pattern="RGGB", black_level=f.black_level,
                       white_level=f.white_level, as_shot_neutral=p.as_shot_neutral,
                       color_matrix=p.color_matrix).astype(float)
    grey = rgb[4:-4, 4:28].reshape(-1, 3).mean(0)
    red = rgb[4:-4, 36:-4].reshape(-1, 3).mean(0)
    assert np.ptp(grey) < 4 and 60 < grey.mean() < 200
    assert red[0] > red[1] + 60 and red[0] > red[2] + 60


def test_fixed_patterns_are_drawn_once_per_shape_and_read_only():
    """The captures of a scene share one model (issue 24): its fixed patterns are drawn once
    per frame shape, equal to a fresh model's, and cannot be changed by a caller."""
    model = SensorModel(load_profile("nikon-d3200"))
    prnu, dsnu = model.fixed_patterns(8, 12)
    again = model.fixed_patterns(8, 12)
    assert again[0] is prnu and again[1] is dsnu
    fresh = SensorModel(load_profile("nikon-d3200")).fixed_patterns(8, 12)
    assert fresh[0].tobytes() == prnu.tobytes() and fresh[1].tobytes() == dsnu.tobytes()
    other = model.fixed_patterns(6, 4)
    assert other[0].shape == (6, 4) and model.fixed_patterns(8, 12)[0].tobytes() == prnu.tobytes()
    with pytest.raises(ValueError):
        prnu[0, 0] = 2.0
