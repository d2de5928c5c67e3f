"""synth calibrate: noise estimation from ordinary frames, against frames of known noise."""

from __future__ import annotations

import math

import numpy as np
import pytest

from synth.analysis.calibration.calibrate import calibrate
from synth.analysis.calibration.noise import (
    BlockStats,
    binned_points,
    block_stats,
    clipped_moments,
    fit_noise_curve,
    rounded_floor_moments,
)
from synth.analysis.calibration.testframes import write_smooth_frames
from synth.cli import main as synth_main
from synth.errors import InputError
from synth.sensor.dng import read_noise_profile
from synth.sensor.profiles import load_profile

ISOS = (100, 200, 400, 800, 1600, 3200, 6400)
S_TOLERANCE, O_TOLERANCE = 0.10, 0.30


@pytest.fixture(scope="module")
def truth_run(tmp_path_factory):
    """Two 384 x 512 frames per ISO from the D3200 model, calibrated with --base nikon-d3200."""
    d = tmp_path_factory.mktemp("truth")
    paths = write_smooth_frames(d, load_profile("nikon-d3200"), ISOS, frames_per_iso=2,
                                size=(384, 512), seed=3)
    summary = calibrate(paths, d / "calibrated.yaml", base="nikon-d3200")
    truth = {iso: read_noise_profile(p) for iso, p in zip(ISOS, paths[::2])}
    return d, summary, truth


def test_truth_noise_curves_per_iso(truth_run):
    """S within 10 % and O within 30 % of the frames' NoiseProfile tag at every ISO."""
    _, summary, truth = truth_run
    assert sorted(float(k) for k in summary["iso"]) == list(ISOS)
    lines, failures = [], []
    for iso in ISOS:
        curves = summary["iso"][f"{iso:g}"]["curves"]
        assert set(curves) == {"R", "G", "B"}
        cells = []
        for c, letter in enumerate("RGB"):
            s_ratio = curves[letter]["S"] / truth[iso][2 * c]
            o_ratio = curves[letter]["O"] / truth[iso][2 * c + 1]
            cells.append(f"{letter} S {s_ratio:.3f} O {o_ratio:.3f} ({curves[letter]['blocks']} blocks)")
            if abs(s_ratio - 1) > S_TOLERANCE or abs(o_ratio - 1) > O_TOLERANCE:
                failures.append(f"ISO {iso} {letter}: S x{s_ratio:.3f}, O x{o_ratio:.3f}")
        lines.append(f"ISO {iso:>4}: " + "  ".join(cells))
    print("\nestimate / NoiseProfile tag:\n" + "\n".join(lines))
    assert not failures, failures


def test_truth_sensor_fit_and_profile(truth_run):
    d, summary, _ = truth_run
    base = load_profile("nikon-d3200")
    profile = load_profile(d / "calibrated.yaml")
    gain = summary["fits"]["conversion_gain_dn_per_e_at_base_iso"]
    read = summary["fits"]["read_noise_e"]["value"]
    print(f"\nK_base {gain['value']:.4f} (true {base.gain_dn_per_e_at_base_iso}), read noise pre "
          f"{read['pre_amplifier']:.3f} e- (true {base.read_noise_pre_e}), post "
          f"{read['post_amplifier_at_base_iso']:.3f} e- (true {base.read_noise_post_e_at_base_iso})")
    assert gain["files"] == 2 * len(ISOS)
    assert profile.gain_dn_per_e_at_base_iso == pytest.approx(base.gain_dn_per_e_at_base_iso, rel=0.05)
    assert profile.read_noise_pre_e == pytest.approx(base.read_noise_pre_e, rel=0.25)
    assert profile.read_noise_post_e_at_base_iso == pytest.approx(base.read_noise_post_e_at_base_iso,
                                                                  rel=0.15)
    # Estimated values lose their assumption mark; the rest keep the base's.
    assert "conversion_gain_dn_per_e_at_base_iso" not in profile.assumptions
    assert "read_noise_e" not in profile.assumptions
    assert set(profile.assumptions) == set(base.assumptions) - {
        "conversion_gain_dn_per_e_at_base_iso", "read_noise_e"}
    assert profile.sources["pixel_pitch_um"] == base.sources["pixel_pitch_um"]


def test_profile_values_carry_files_and_residual(truth_run):
    import yaml

    d, _, _ = truth_run
    data = yaml.safe_load((d / "calibrated.yaml").read_text())
    for key in ("conversion_gain_dn_per_e_at_base_iso", "read_noise_e", "black_level_dn",
                "white_level_dn", "cfa_pattern"):
        assert data[key]["files"] == 2 * len(ISOS), key
        assert 0 <= data[key]["residual"] < 0.3, key
    assert "files" not in data["full_well_e"]
    points = data["calibration"]["iso"]["400"]["curves"]["G"]["points"]
    assert len(points["x"]) == len(points["blocks"]) >= 6 and min(points["blocks"]) >= 8


def test_calibrated_profile_drives_generate(truth_run):
    import json

    import yaml
    from test_generate import StandInRenderer

    from synth.dataset.generate import generate_dataset
    from synth.dataset.item import build_job

    d, _, _ = truth_run
    data = yaml.safe_load((d / "calibrated.yaml").read_text())
    gain_base = data["conversion_gain_dn_per_e_at_base_iso"]["value"]
    read = data["read_noise_e"]["value"]
    job = build_job(sensor=str(d / "calibrated.yaml"), width=64, height=48, spp=1)
    p = job.profile
    assert p.name == "calibrated"
    assert p.gain_dn_per_e_at_base_iso == gain_base
    assert (p.read_noise_pre_e, p.read_noise_post_e_at_base_iso) == (
        read["pre_amplifier"], read["post_amplifier_at_base_iso"])
    assert gain_base != load_profile("nikon-d3200").gain_dn_per_e_at_base_iso  # it is the fit's
    generate_dataset(job, d / "gen", 1, renderer=StandInRenderer(), progress=False)
    meta = json.loads((d / "gen" / "meta" / "000000.json").read_text())
    iso, t_s = meta["camera"]["iso"], meta["camera"]["exposure_time_s"]
    k = gain_base * iso / data["iso"]["value"]["base"]  # DN/e- at the capture's ISO
    var_e2 = (read["pre_amplifier"] ** 2 + (read["post_amplifier_at_base_iso"] * gain_base / k) ** 2
              + data["dark_current_e_per_s"]["value"] * t_s)
    span = data["white_level_dn"]["value"] - data["black_level_dn"]["value"]
    scale = meta["raw_storage"]["dn_scale"]
    expected = []
    for n in meta["sensor"]["photosites_averaged"]:  # R, G, B; no row noise in this profile
        expected += [k / (n * span), (k * k * var_e2 + 1 / 12) / (n * span * span)
                     + (1 / (12 * scale * scale * span * span) if scale > 1 else 0.0)]
    assert data["row_noise_e"]["value"] == 0
    assert read_noise_profile(d / "gen" / "raw" / "000000.dng") == pytest.approx(expected, rel=1e-6)


def test_without_base_copied_values_become_assumptions(tmp_path):
    paths = write_smooth_frames(tmp_path, load_profile("nikon-d3200"), (400, 1600), size=(256, 384))
    calibrate(paths, tmp_path / "mine.yaml")
    profile = load_profile(tmp_path / "mine.yaml")
    assert "pixel_pitch_um" in profile.assumptions and "lens" in profile.assumptions
    assert "conversion_gain_dn_per_e_at_base_iso" not in profile.assumptions
    assert "white_level_dn" not in profile.assumptions


def test_real_files_give_one_sentence(realraw, capsys, tmp_path):
    """The shipped real raw files are truncated (no image data; LibRaw fills the missing
    Canon data with zeros or leftover memory): one clear sentence each, no profile."""
    for name in ("canon-350d.dng", "panasonic-lx3.rw2"):
        with pytest.raises(InputError, match="no ISO had enough smooth area|could be read"):
            calibrate([realraw / name], tmp_path / "never-written.yaml")
        assert not (tmp_path / "never-written.yaml").exists()
        rc = synth_main(["calibrate", str(realraw / name), "--out", str(tmp_path / "x.yaml")])
        err = capsys.readouterr().err
        # LibRaw decodes these truncated files to zeros or leftover memory: never a traceback.
        assert rc == 2 and name in err and "Traceback" not in err
        assert err.strip().splitlines()[-1].startswith("synth calibrate: error: ")


def test_bad_file_is_skipped_and_named(tmp_path):
    paths = write_smooth_frames(tmp_path, load_profile("nikon-d3200"), (800,), size=(256, 384))
    bad = tmp_path / "broken.dng"
    bad.write_bytes(b"not a raw file")
    messages = []
    summary = calibrate([bad, *paths], tmp_path / "p.yaml", report=messages.append)
    assert summary["files_read"] == 1
    assert any("broken.dng" in m and "LibRaw" in m for m in messages)


# --------------------------------------------------------------------------- the estimator


def test_haar_hh_of_white_noise_is_its_variance():
    rng = np.random.default_rng(0)
    stats = block_stats(0.3 + 0.01 * rng.standard_normal((256, 256)))
    assert stats.hh.mean() == pytest.approx(1e-4, rel=0.03)
    assert stats.level.mean() == pytest.approx(0.3, abs=1e-3)
    assert stats.smooth().mean() > 0.95


def test_a_lone_spike_is_not_smooth():
    plane = np.zeros((64, 64))
    plane[5, 7] = 0.3  # one glitch in a black block
    rng = np.random.default_rng(2)
    stats = block_stats(plane + 0.01 * rng.standard_normal((64, 64)) * (np.arange(64) >= 32)[None, :])
    smooth = stats.smooth().reshape(4, 4)
    assert stats.lh[0] <= 2 * stats.hh[0] and stats.hl[0] <= 2 * stats.hh[0]  # ratios pass
    assert stats.peak[0] > 0.9 and not smooth[0, 0]
    assert smooth[:, 2:].all()


def test_edges_are_not_smooth_but_gradients_are():
    rng = np.random.default_rng(1)
    x = np.mgrid[0:256, 0:256][1]
    plane = 0.1 + 0.001 * x + 0.01 * rng.standard_normal((256, 256))  # a linear gradient
    plane[:, 137:] += 0.1  # a step edge inside block column 8 (plane columns 128..143)
    smooth = block_stats(plane).smooth().reshape(16, 16)
    assert not smooth[:, 8].any()
    assert smooth[:, [0, 3, 6, 10, 15]].mean() > 0.95


@pytest.mark.parametrize("mu,sigma", [(0.0, 1.0), (0.5, 1.0), (2.0, 0.7), (9.5, 1.0)])
def test_clipped_moments_match_monte_carlo(mu, sigma):
    rng = np.random.default_rng(2)
    y = np.clip(mu + sigma * rng.standard_normal(400_000), 0.0, 10.0)
    mean, var = clipped_moments(np.array([mu]), np.array([sigma ** 2]), 0.0, 10.0)
    assert mean[0] == pytest.approx(y.mean(), abs=0.01)
    assert var[0] == pytest.approx(y.var(), rel=0.01)


@pytest.mark.parametrize("mu", [0.0, 0.4, 2.0])
def test_rounded_floor_moments_match_monte_carlo(mu):
    rng = np.random.default_rng(3)
    y = np.maximum(np.floor(mu + 0.8 * rng.standard_normal(400_000) + 0.5), 0.0)
    mean, var = rounded_floor_moments(np.array([mu]), np.array([0.64 + 1 / 12]), 0.0, 1.0)
    assert mean[0] == pytest.approx(y.mean(), abs=0.01)
    assert var[0] == pytest.approx(y.var(), rel=0.02)


def test_fit_is_clipping_aware_near_white():
    """Levels up to and beyond white: the clipped model recovers S and O, a plain line would not."""
    rng = np.random.default_rng(4)
    s_true, o_true = 2e-3, 4e-5
    parts = []
    for mu in np.linspace(0.02, 1.05, 60):
        y = np.clip(mu + math.sqrt(s_true * mu + o_true) * rng.standard_normal((32, 32)), 0, 1)
        parts.append(block_stats(y, block=8))
    points = binned_points(BlockStats.concatenate(parts), min_blocks=4)
    curve = fit_noise_curve(points, quadratic=False)
    assert curve.S == pytest.approx(s_true, rel=0.1)
    assert curve.O == pytest.approx(o_true, rel=0.3)
    # a plain line through the same points (variance = S x + O, least squares) does not
    s_line, o_line = np.polyfit(points.x, points.variance, 1)
    assert s_line != pytest.approx(s_true, rel=0.1) and o_line != pytest.approx(o_true, rel=0.3)


# ------------------------------------------------- block selection on photo-like content


def test_texture_and_bent_shading_are_not_smooth_but_noise_is():
    """Fine texture (sparse strong dots: gravel, foliage) fails the MAD test, shading that
    bends inside a block fails the flatness test; plain noise, even on a gradient, passes."""
    rng = np.random.default_rng(5)
    noise = 0.01 * rng.standard_normal((256, 256))
    y, x = np.mgrid[0:256, 0:256]
    plane = 0.2 + 0.0005 * x + noise  # gradient: smooth everywhere
    plane[:, :64] += 0.1 * ((x[:, :64] % 5) == 0) * ((y[:, :64] % 5) == 0)  # sparse dots
    plane[128:, 128:] += 0.08 * np.sin(2 * np.pi * y[128:, 128:] / 16.0)  # bends in a block
    stats = block_stats(plane)
    reasons = {k: v.reshape(16, 16) for k, v in stats.rejections().items()}
    smooth = stats.smooth().reshape(16, 16)
    assert reasons["texture"][:, :4].mean() > 0.8
    assert reasons["not_flat"][8:, 8:].mean() + reasons["edge"][8:, 8:].mean() > 0.95
    assert smooth[:8, 4:].mean() > 0.95
    counts = stats.rejection_counts()
    assert sum(counts.values()) + int(smooth.sum()) == 256


def test_outlier_points_are_left_out_of_the_fit():
    """Points of textured blocks far above the curve: dropped and refitted without."""
    from synth.analysis.calibration.noise import NoisePoints, fit_without_outliers

    x = np.linspace(0.02, 0.8, 30)
    s_true, o_true = 2e-3, 4e-5
    variance = s_true * x + o_true
    variance[[5, 17, 26]] *= 8.0  # three points of texture
    points = NoisePoints(x, variance, np.full(30, 20), 64)
    curve, dropped = fit_without_outliers(points, quadratic=False)
    assert sorted(dropped.x.tolist()) == sorted(x[[5, 17, 26]].tolist())
    assert curve.S == pytest.approx(s_true, rel=0.02) and curve.O == pytest.approx(o_true, rel=0.1)
    assert curve.residual < 0.01


def test_summary_says_why_blocks_were_dropped(tmp_path):
    paths = write_smooth_frames(tmp_path, load_profile("nikon-d3200"), (800,), size=(256, 384))
    summary = calibrate(paths, tmp_path / "p.yaml")
    blocks = summary["iso"]["800"]["blocks"]["G"]
    dropped = blocks["dropped"]
    assert set(dropped) == {"constant", "edge", "spike", "texture", "not_flat", "outlier_points"}
    assert blocks["smooth"] + sum(v for k, v in dropped.items() if k != "outlier_points") \
        == blocks["total"]
    curve = summary["iso"]["800"]["curves"]["G"]
    assert sum(curve["points"]["blocks"]) == curve["blocks"]
    assert curve["blocks"] + dropped["outlier_points"] <= blocks["smooth"]


@pytest.mark.parametrize("block", [8, 4])
def test_kept_blocks_median_factor_matches_white_noise(block):
    """The median HH mean square of white-noise blocks that pass the smooth tests, over the
    variance, is SMOOTH_MEDIAN_FACTOR's (for 16 coefficients it is 7.6 % above the plain
    chi-square median the tests would otherwise leave as a bias in S and O)."""
    from synth.analysis.calibration.noise import median_chi2_factor, smooth_median_factor

    rng = np.random.default_rng(11)
    stats = BlockStats.concatenate([block_stats(0.3 + 0.01 * rng.standard_normal((512, 512)), block)
                                    for _ in range(4)])
    kept = stats.hh[stats.smooth()] / 1e-4
    k = block * block
    se = 1.2533 * math.sqrt(2.0 / k) / math.sqrt(len(kept))
    assert float(np.median(kept)) == pytest.approx(smooth_median_factor(k), abs=4 * se)
    if block == 4:  # the chi-square median alone would be off by more than the noise
        assert abs(float(np.median(kept)) - median_chi2_factor(k)) > 10 * se
