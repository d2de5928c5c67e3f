"""synth calibrate --paired on plain raw files (no synth meta): frames of one static scene
shot at the same settings group by their contents, and the paired estimate meets the truth
on a scene whose texture defeats the frame-by-frame path."""

from __future__ import annotations

import json

import numpy as np
import pytest

from synth.analysis.calibration.calibrate import calibrate
from synth.analysis.calibration.grouping import (
    MAX_DIFFERENCE_EXCESS,
    agreement,
    cyclic_pairs,
    pair_frames,
)
from synth.analysis.calibration.rawfile import RawImage
from synth.analysis.calibration.testframes import textured_field, write_textured_frames
from synth.cli import main as synth_main
from synth.errors import InputError
from synth.sensor.dng import read_noise_profile
from synth.sensor.profiles import load_profile

SIZE, TEXTURE = (192, 288), 0.2
S_TOLERANCE, O_TOLERANCE = 0.10, 0.30


@pytest.fixture(scope="module")
def shots(tmp_path_factory):
    """Plain DNGs: three frames of a textured scene at ISO 200 and three at ISO 1600 (the
    smooth blocks chosen on a third frame), and one frame of another scene at ISO 1600
    (same settings, same brightness). Fits' standard errors: S 3-5 %, O 5-12 %."""
    d = tmp_path_factory.mktemp("tripod")
    profile = load_profile("nikon-d3200")
    paths = write_textured_frames(d, profile, (200,), frames_per_iso=3, size=SIZE,
                                  texture=TEXTURE, seed=1)
    paths += write_textured_frames(d, profile, (1600,), frames_per_iso=3, size=SIZE,
                                   texture=TEXTURE, seed=2)
    paths += write_textured_frames(d, profile, (1600,), frames_per_iso=1, size=SIZE,
                                   texture=TEXTURE, scene_seed=1, seed=3, prefix="other")
    assert not list(d.rglob("*.json"))  # no synth meta: what a camera gives
    return d, paths


def ratios(summary: dict, paths) -> dict[tuple[int, str], tuple[float, float]]:
    """(ISO, channel) -> (S, O) estimate / the frames' NoiseProfile tag."""
    out = {}
    for iso_text, entry in summary["iso"].items():
        tag = read_noise_profile(next(p for p in paths if f"iso{int(float(iso_text)):05d}" in p.name))
        for c, letter in enumerate("RGB"):
            curve = entry["curves"].get(letter)
            if curve is not None:
                out[int(float(iso_text)), letter] = (curve["S"] / tag[2 * c],
                                                     curve["O"] / tag[2 * c + 1])
    return out


def test_single_frame_path_is_far_off_on_this_texture(shots, tmp_path):
    _, paths = shots
    summary = calibrate(paths, tmp_path / "single.yaml", base="nikon-d3200")
    got = ratios(summary, paths)
    print("\nframe by frame, estimate / tag:", {k: tuple(round(v, 3) for v in r) for k, r in got.items()})
    assert max(abs(got.get((200, c), (9.0, 9.0))[0] - 1) for c in "RGB") > 0.25


def test_paired_meets_truth_and_says_who_paired(shots, tmp_path):
    _, paths = shots
    summary = calibrate(paths, tmp_path / "paired.yaml", base="nikon-d3200", paired=True)
    got = ratios(summary, paths)
    print("\npaired, estimate / tag:", {k: tuple(round(v, 3) for v in r) for k, r in got.items()})
    assert set(got) == {(iso, c) for iso in (200, 1600) for c in "RGB"}
    misses = [f"ISO {iso} {c}: S x{s:.3f} O x{o:.3f}" for (iso, c), (s, o) in got.items()
              if abs(s - 1) > S_TOLERANCE or abs(o - 1) > O_TOLERANCE]
    assert not misses, misses
    pairing = summary["pairing"]
    groups = pairing["groups"]
    assert sorted(sorted(g["files"]) for g in groups) == [
        sorted(str(p) for p in paths if f"shot_iso{iso:05d}" in p.name) for iso in (200, 1600)]
    assert all(g["how"] == "contents" for g in groups)
    assert all(a["agrees"] and a["difference_excess"] < MAX_DIFFERENCE_EXCESS
               for g in groups for a in g["agreement"])
    for group in groups:  # each frame with the next, the smooth blocks on the one after
        three = sorted(group["files"])
        assert [(p["file"], p["partner"], p["selector"]) for p in group["pairs"]] == [
            (three[0], three[1], three[2]), (three[1], three[2], three[0]),
            (three[2], three[0], three[1])]
    [alone] = pairing["alone"]
    assert alone["file"].endswith("other_iso01600_0.dng") and "not noise alone" in alone["reason"]
    assert summary["iso"]["1600"]["files"] == 3  # the other scene's frame does not pool
    assert summary["iso"]["1600"]["paired_files"] == 3


def test_pairs_file_by_hand(shots, tmp_path, capsys):
    d, paths = shots
    by_name = {p.name: p for p in paths}
    pairs = d / "pairs.txt"
    pairs.write_text("# ISO 200, three frames\nshot_iso00200_0.dng shot_iso00200_1.dng "
                     "shot_iso00200_2.dng\nshot_iso01600_0.dng shot_iso01600_1.dng\n"
                     "'shot_iso01600_2.dng'\n")
    pairing = pair_frames(read_images_quiet(paths), pairs)
    assert len(pairing.pairs) == 5
    assert pairing.pairs[str(by_name["shot_iso01600_0.dng"])].partner.path == str(
        by_name["shot_iso01600_1.dng"])
    assert "alone on its line" in pairing.alone[str(by_name["shot_iso01600_2.dng"])]
    assert "not in" in pairing.alone[str(by_name["other_iso01600_0.dng"])]
    # bad files: one sentence naming the file and line
    pairs.write_text("shot_iso00200_0.dng ../elsewhere.dng\n")
    with pytest.raises(InputError, match=r"pairs.txt:1: \.\./elsewhere.dng is not among"):
        pair_frames(read_images_quiet(paths), pairs)
    rc = synth_main(["calibrate", *map(str, paths), "--pairs", str(d / "missing.txt"),
                     "--out", str(tmp_path / "x.yaml")])
    err = capsys.readouterr().err
    assert rc == 2 and "missing.txt" in err and "Traceback" not in err


def read_images_quiet(paths):
    from synth.analysis.calibration.calibrate import read_images

    return read_images(paths, lambda s: None)


def frame_of(level: np.ndarray, rng, path: str, iso: float = 400.0, gain: float = 1.0
             ) -> RawImage:
    """A noisy frame in DN (white 4000) of a level field, shot noise of 0.2 DN/e-."""
    dn = level * 0.6 * 4000.0 * gain
    mosaic = np.clip(np.round(dn + rng.normal(0.0, 1.0, dn.shape) * np.sqrt(0.2 * dn + 9.0)),
                     0, 4000)
    return RawImage(path=path, mosaic=mosaic, cfa_pattern="RGGB", black_level=0.0,
                    white_level=4000.0, camera={"iso": iso, "exposure_time_s": 0.01},
                    make="X", model="Y")


def test_grouping_refuses_moved_flickering_and_duplicate_frames():
    rng = np.random.default_rng(4)
    level = textured_field(128, 192, 0, texture=TEXTURE)
    a, b = frame_of(level, rng, "a"), frame_of(level, rng, "b")
    assert agreement(a, b).agrees
    moved = frame_of(np.roll(level, 1, axis=1), rng, "moved")
    flicker = frame_of(level * (1.0 + 0.03 * (np.arange(128) // 16 % 2))[:, None], rng, "flicker")
    other_iso = frame_of(level, rng, "c", iso=800.0)
    dup = RawImage(**{**a.__dict__, "path": "dup"})
    for odd, why in ((moved, "not noise alone"), (flicker, "not noise alone"),
                     (dup, "identical")):
        assert not agreement(odd, a).agrees
        pairing = pair_frames([a, b, odd])
        assert set(pairing.pairs) == {"a", "b"} and why in pairing.alone[odd.path]
    pairing = pair_frames([a, b, other_iso])
    assert "no other frame of its camera" in pairing.alone["c"]
    assert any(p.startswith("c: not paired") for p in pairing.problems)
    assert cyclic_pairs([b, a])["a"].partner is b and cyclic_pairs([b, a])["a"].selector is b


def test_json_names_the_groups(shots, tmp_path, capsys):
    _, paths = shots
    rc = synth_main(["calibrate", *map(str, paths[:3]), "--paired", "--json", "--base",
                     "nikon-d3200", "--out", str(tmp_path / "p.yaml")])
    out = capsys.readouterr().out
    assert rc == 0
    summary = json.loads(out)
    assert [sorted(g["files"]) for g in summary["pairing"]["groups"]] == [sorted(map(str, paths[:3]))]


def test_partner_scaled_to_the_frame_brightness():
    """Two frames of a textured grey (10 % contrast: the texture's HH is 62 x the noise)
    3 % apart in exposure (a camera's shot-to-shot difference): with the partner scaled by
    the brightness ratio the paired estimate meets the noise within 15 % (x1.01 here; its
    standard error, from the texture, is about 6 %); unscaled, ``-0.03 t^2`` takes it
    below zero (x-0.73)."""
    from dataclasses import replace

    from synth.analysis.calibration.grouping import group_pairs
    from synth.analysis.calibration.sensorfit import image_block_stats

    rng = np.random.default_rng(6)
    level = 0.5 * (1.0 + 0.1 * rng.standard_normal((512, 512)))
    a, b = frame_of(level, rng, "a"), frame_of(level, rng, "b", gain=1.03)
    pair = group_pairs([a, b])["a"]
    assert pair.partner_gain == pytest.approx(1 / 1.03, rel=0.003)

    def estimate_over_truth(p) -> float:
        stats = image_block_stats(a, 4, p)[1]
        truth = (0.2 * 4000.0 * stats.level + 9.0) / 4000.0 ** 2  # frame_of's noise
        return float(stats.paired.sum() / truth.sum())

    assert estimate_over_truth(pair) == pytest.approx(1.0, abs=0.15)
    assert estimate_over_truth(replace(pair, partner_gain=1.0)) < 0.5
