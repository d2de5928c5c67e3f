"""synth calibrate on rendered street scenes, against the NoiseProfile each DNG records.

One ``synth sweep --param iso --pair`` per photosite mode renders three street scenes of
seed 3 (overcast, night, overcast: a night frame gives the smooth area near black that pins
``O``) once and exposes each at ISO 400, 1600 and 6400 at the same brightness. Small frames
and 4 spp keep the module at two sweeps of three renders each. Single photosites meet the
targets frame by frame; the default binned output meets them with ``paired=True``
(``--paired``: the three frames of one render pair up), not frame by frame (strict xfail).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from synth.analysis.calibration.calibrate import calibrate
from synth.cli import main as synth_main
from synth.sensor.dng import read_noise_profile

ISOS = (400, 1600, 6400)
WIDTH, HEIGHT, SPP, SEED, SCENES = 400, 260, 4, 3, 3
S_TOLERANCE, O_TOLERANCE = 0.10, 0.30


def sweep_raw_files(out: Path, photosites: str) -> list[Path]:
    rc = synth_main(["sweep", "--param", "iso", "--values", ",".join(map(str, ISOS)), "--pair",
                     "--base-iso", "1600", "--scenes", str(SCENES), "--seed", str(SEED),
                     "--width", str(WIDTH), "--height", str(HEIGHT), "--spp", str(SPP),
                     "--photosites-averaged", photosites, "--no-rgb", "--quiet",
                     "--config", str(Path(__file__).resolve().parents[1] / "scenes" / "street.yaml"),
                     "--out", str(out)])
    assert rc == 0
    paths = sorted(out.glob("iso=*/raw/*.dng"))
    assert len(paths) == SCENES * len(ISOS)
    return paths


def iso_of(path: Path) -> int:
    return int(float(path.parent.parent.name.split("=")[1]))


@pytest.fixture(scope="module")
def scenes(tmp_path_factory):
    """photosite mode -> (folder, DNG paths) of one sweep each."""
    root = tmp_path_factory.mktemp("scenes")
    return {mode: (root / mode, sweep_raw_files(root / mode, mode)) for mode in ("single", "area")}


def truth_table(summary: dict, paths: list[Path]) -> tuple[list[str], list[str]]:
    """Printable rows of estimate / NoiseProfile tag per ISO and channel, and the cells that
    miss a target (S always, O where the frames pin it); a missing curve is a failure."""
    truth = {iso_of(p): read_noise_profile(p) for p in paths}
    lines, failures = [], []
    for iso in ISOS:
        entry = summary["iso"].get(f"{iso:g}", {"curves": {}, "blocks": {}})
        cells = []
        for c, letter in enumerate("RGB"):
            if letter not in entry["curves"]:
                failures.append(f"ISO {iso} {letter}: no curve")
                continue
            curve, blocks = entry["curves"][letter], entry["blocks"][letter]
            s_ratio = curve["S"] / truth[iso][2 * c]
            o_ratio = curve["O"] / truth[iso][2 * c + 1]
            pinned = blocks["O_pinned"]
            cells.append(f"{letter} S {s_ratio:.3f} O {o_ratio:.3f}{'' if pinned else ' (not pinned)'}"
                         f" ({curve['blocks']} blocks of {blocks['block']})")
            if abs(s_ratio - 1) > S_TOLERANCE or (pinned and abs(o_ratio - 1) > O_TOLERANCE):
                failures.append(f"ISO {iso} {letter}: S x{s_ratio:.3f}, O x{o_ratio:.3f}")
        lines.append(f"ISO {iso:>4}: " + "  ".join(cells))
    return lines, failures


def test_single_photosites_meet_the_targets(scenes):
    """One photosite per raw value: S within 10 % and O within 30 % of the NoiseProfile tag
    at every ISO and channel, every O pinned (the night frame's dark sky)."""
    d, paths = scenes["single"]
    messages: list[str] = []
    summary = calibrate(paths, d / "calibrated.yaml", base="nikon-d3200", report=messages.append)
    lines, failures = truth_table(summary, paths)
    print("\nstreet scenes, single photosites, estimate / NoiseProfile tag:\n" + "\n".join(lines))
    assert not failures, (failures, messages)
    assert all(b["O_pinned"] for e in summary["iso"].values() for b in e["blocks"].values()), messages
    assert (d / "calibrated.yaml").is_file()


def test_single_photosites_explain_their_blocks(scenes):
    d, paths = scenes["single"]
    summary = calibrate(paths[:3], d / "one-iso.yaml", base="nikon-d3200")
    for blocks in summary["iso"][next(iter(summary["iso"]))]["blocks"].values():
        dropped = {k: v for k, v in blocks["dropped"].items() if k != "outlier_points"}
        assert blocks["smooth"] + sum(dropped.values()) == blocks["total"]
        assert dropped["edge"] > 0 and blocks["block"] in (4, 8)


def test_binned_output_meets_the_targets_paired(scenes, tmp_path):
    """The default binned output (about 58 R / 116 G photosites a site at 400 x 260), paired
    by render (``--paired``): each frame's noise is what it does not share with a frame of
    the same render at another ISO, so texture and render residual cancel, and every site is
    fitted as the mean of photosites each clipped at raw 0 (counts from the meta files).
    S within 10 % everywhere, O within 30 % where pinned, pinned at ISO 1600 and 6400."""
    _, paths = scenes["area"]
    messages: list[str] = []
    summary = calibrate(paths, tmp_path / "binned.yaml", base="nikon-d3200", paired=True,
                        report=messages.append)
    lines, failures = truth_table(summary, paths)
    print("\nstreet scenes, binned output, paired, estimate / NoiseProfile tag:\n" + "\n".join(lines))
    assert not failures, (failures, messages)
    for iso in ("400", "1600", "6400"):
        entry = summary["iso"][iso]
        assert entry["paired_files"] == SCENES and entry["photosites_rgb"] == [58, 116, 58]
    assert all(b["O_pinned"] for iso in ("1600", "6400")
               for b in summary["iso"][iso]["blocks"].values()), messages


@pytest.mark.xfail(strict=True, raises=AssertionError, reason=(
    "binned output, one frame at a time (no --paired): with the clipped-photosite model the "
    "estimates are S x0.80-1.21 and O x1.05-1.35 of the tag (O not pinned at ISO 400): "
    "scene texture and render residual that pass the block tests are no longer small "
    "against noise averaged over 58-116 photosites; pairing frames of one render removes them"))
def test_binned_output_single_frames_miss_the_targets(scenes, tmp_path):
    _, paths = scenes["area"]
    summary = calibrate(paths, tmp_path / "binned-single.yaml", base="nikon-d3200")
    lines, failures = truth_table(summary, paths)
    print("\nstreet scenes, binned output, single frames, estimate / NoiseProfile tag:\n"
          + "\n".join(lines))
    assert not failures, failures
