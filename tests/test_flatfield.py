"""``synth flatfield`` output analysed as EMVA 1288 photon transfer recovers the profile."""

from __future__ import annotations

import json

import pytest
import rawpy

from synth.cli import main
from synth.sensor.dng import read_noise_profile
from synth.sensor.flatfield import analyse_flatfield
from synth.sensor.model import SensorModel, load_profile


@pytest.fixture(scope="module")
def d3200_iso100(tmp_path_factory):
    out = tmp_path_factory.mktemp("ff100")
    assert main(["flatfield", "--sensor", "nikon-d3200", "--iso", "100", "--out", str(out),
                 "--size", "128x128", "--quiet", "--no-analysis"]) == 0
    return out


def test_flatfield_layout_and_pedestal(d3200_iso100):
    rec = json.loads((d3200_iso100 / "flatfield.json").read_text())
    assert len(rec["levels"]) >= 24 and len(rec["dark_frames"]) == 2
    photons = [lv["photons_mean"] for lv in rec["levels"]]
    assert photons[0] == 0 and all(b > a for a, b in zip(photons, photons[1:]))
    assert photons[-1] > 1.2 * rec["nominal"]["saturation_photons"]  # beyond saturation
    for lv in rec["levels"]:
        assert lv["exposure_time_s"] == 0.01 and len(lv["frames"]) == 2
        assert all((d3200_iso100 / f).is_file() for f in lv["frames"])
    model = SensorModel(load_profile("nikon-d3200"))
    assert rec["nominal"]["gain_dn_per_e"] == pytest.approx(model.gain_dn_per_e(100))
    assert rec["nominal"]["read_noise_e"] == pytest.approx(model.read_noise_e(100))
    # D3200 black level is 0: the pedestal holds 5 sigma of dark noise and is the black level
    assert rec["black_level"] == rec["pedestal_dn"] >= 5 * model.dark_noise_dn(100, 0.01)
    with rawpy.imread(str(d3200_iso100 / rec["dark_frames"][0])) as raw:
        assert list(raw.black_level_per_channel) == [rec["black_level"]] * 4
        dark = raw.raw_image_visible
        assert (dark > 0).all()  # nothing clipped at zero


def test_photon_transfer_recovers_gain_read_noise_and_saturation(d3200_iso100):
    a = analyse_flatfield(d3200_iso100, plot=True)
    n = a["nominal"]
    assert a["gain_dn_per_e"] == pytest.approx(n["gain_dn_per_e"], rel=0.05)
    assert a["read_noise_e"] == pytest.approx(n["dark_noise_e"], rel=0.05)
    # EMVA's saturation (the variance peak) sits a little below the clip; both within 5 %
    assert a["saturation_e"] == pytest.approx(n["saturation_e"], rel=0.05)
    assert a["saturation_plateau_e"] == pytest.approx(n["saturation_e"], rel=0.02)
    assert a["quantum_efficiency"] == pytest.approx(n["quantum_efficiency"]["G"], rel=0.05)
    assert (d3200_iso100 / "photon_transfer.png").stat().st_size > 1000


def test_dark_variance_is_read_noise_and_shot_noise_is_poisson(d3200_iso100):
    a = analyse_flatfield(d3200_iso100, plot=False)
    n = a["nominal"]
    k = n["gain_dn_per_e"]
    expect_dark = k * k * n["dark_noise_e"] ** 2 + 1 / 12
    assert a["dark_variance_dn2"] == pytest.approx(expect_dark, rel=0.05)
    checked = 0
    for i in a["linear_range_levels"]:
        lv = a["levels"][i]
        mean_e = (lv["mean_dn"] - a["dark_mean_dn"]) / k
        var_e = (lv["variance_dn2"] - a["dark_variance_dn2"]) / k ** 2
        if mean_e > 1000:
            assert var_e == pytest.approx(mean_e, rel=0.05)
            checked += 1
    assert checked >= 5


def test_high_iso_photon_transfer(tmp_path):
    out = tmp_path / "ff800"
    assert main(["flatfield", "--sensor", "onsemi-ar0132at", "--iso", "800", "--out", str(out),
                 "--size", "96x96", "--levels", "24", "--quiet", "--no-analysis"]) == 0
    a = analyse_flatfield(out, plot=False)
    n = a["nominal"]
    assert a["gain_dn_per_e"] == pytest.approx(n["gain_dn_per_e"], rel=0.05)
    assert a["read_noise_e"] == pytest.approx(n["dark_noise_e"], rel=0.05)
    assert a["saturation_plateau_e"] == pytest.approx(n["saturation_e"], rel=0.02)
    # input-referred read noise at high gain is below that at base gain, as the profile says
    model = SensorModel(load_profile("onsemi-ar0132at"))
    assert a["read_noise_e"] < model.read_noise_e(100) * 0.7


def test_flatfield_dngs_say_what_made_them_and_carry_the_noise_profile(d3200_iso100):
    """Make/Model the simulator's (as generate writes them); the NoiseProfile is the measured."""
    import tifffile

    rec = json.loads((d3200_iso100 / "flatfield.json").read_text())
    frame = d3200_iso100 / rec["levels"][5]["frames"][0]
    with tifffile.TiffFile(frame) as tf:
        tags = tf.pages[0].tags
        ident = {k: tags[k].value for k in ("Make", "Model", "UniqueCameraModel")}
    assert ident == {"Make": "rawsight", "Model": "rawsight synth nikon-d3200",
                     "UniqueCameraModel": "NIKON CORPORATION NIKON D3200"}
    with rawpy.imread(str(frame)) as raw:  # single photosites: stored in DN
        assert raw.white_level == rec["white_level"] == 4025 and rec["dn_scale"] == 1
        assert list(raw.black_level_per_channel) == [rec["black_level"]] * 4
    tag = read_noise_profile(frame)
    assert tag == rec["dng"]["noise_profile"] and len(tag) == 6
    a = analyse_flatfield(d3200_iso100, plot=False)
    m, t = a["noise_profile"]["measured"], a["noise_profile"]["tag"]
    assert t == {"S": tag[2], "O": tag[3]}  # the G plane
    assert m["S"] == pytest.approx(t["S"], rel=0.03)
    assert m["O"] == pytest.approx(t["O"], rel=0.05)


@pytest.mark.parametrize("averaged, size, n_g", [
    ("4", "96x96", 4),                # simulated photosite by photosite
    ("pascalraw", "128x128", 50),     # (25, 50, 25): by moments
    ("area", "300x200", 201),         # the 300 x 200 benchmark's footprint (100, 201, 100)
])
def test_photon_transfer_slope_of_an_n_photosite_mean_is_gain_over_n(tmp_path, averaged, size,
                                                                     n_g):
    out = tmp_path / "ff"
    assert main(["flatfield", "--sensor", "nikon-d3200", "--iso", "400", "--out", str(out),
                 "--size", size, "--quiet", "--no-analysis",
                 "--photosites-averaged", averaged]) == 0
    rec = json.loads((out / "flatfield.json").read_text())
    assert rec["photosites"]["counts_rgb"][1] == n_g and rec["dn_scale"] == 16
    a = analyse_flatfield(out, plot=False)
    n = a["nominal"]
    k = SensorModel(load_profile("nikon-d3200")).gain_dn_per_e(400)
    assert a["photosites_averaged"] == n_g
    # variance vs mean in DN of the stored (averaged) values: the photosite's gain / n
    assert a["gain_dn_per_e"] == pytest.approx(k / n_g, rel=0.03)
    assert n["site"]["gain_dn_per_e"]["G"] == pytest.approx(k / n_g)
    assert a["photosite_gain_dn_per_e"] == pytest.approx(n["gain_dn_per_e"], rel=0.03)
    assert a["dark_variance_dn2"] == pytest.approx(n["site"]["dark_variance_dn2"]["G"], rel=0.05)
    assert a["read_noise_e"] == pytest.approx(n["dark_noise_e"], rel=0.05)
    assert a["saturation_plateau_e"] == pytest.approx(n["saturation_e"], rel=0.02)
    assert a["quantum_efficiency"] == pytest.approx(n["quantum_efficiency"]["G"], rel=0.05)
    # stored as generate stores averaged sites: 16 units per DN, black and white scaled
    with rawpy.imread(str(out / rec["dark_frames"][0])) as raw:
        assert raw.white_level == 4025 * 16
        assert list(raw.black_level_per_channel) == [rec["black_level"] * 16] * 4
    m, t = a["noise_profile"]["measured"], a["noise_profile"]["tag"]
    assert m["S"] == pytest.approx(t["S"], rel=0.03)
    assert m["O"] == pytest.approx(t["O"], rel=0.05)


@pytest.mark.parametrize("argv, message", [
    (["--sensor", "nikon-d9", "--iso", "100"], "unknown sensor"),
    (["--sensor", "nikon-d3200", "--iso", "50"], "ISO 50 is outside"),
    (["--sensor", "nikon-d3200", "--iso", "100", "--exposure-time-s", "-1"], "positive"),
    (["--sensor", "nikon-d3200", "--iso", "100", "--size", "127x128"], "even"),
    (["--sensor", "nikon-d3200", "--iso", "100", "--photosites-averaged", "0"], "1..100000"),
])
def test_bad_input_exits_2_and_writes_nothing(tmp_path, capsys, argv, message):
    out = tmp_path / "never"
    assert main(["flatfield", *argv, "--out", str(out), "--quiet"]) == 2
    assert message in capsys.readouterr().err
    assert not out.exists()
