"""synth compare: panels and distances on two small fixtures with known differences."""

from __future__ import annotations

import json

import pytest

from synth.analysis.calibration.testframes import write_smooth_dataset
from synth.analysis.compare import compare, read_source
from synth.cli import main as synth_main
from synth.sensor.profiles import load_profile

UNCHANGED_BY_LIGHT = ("clipped_black", "clipped_white", "iso", "exposure_time_s", "f_number",
                      "focal_length_mm", "classes", "box_size")


@pytest.fixture(scope="module")
def fixtures(tmp_path_factory):
    """A: six smooth frames at ISO 400 / 1600; B: the same scenes and settings, 1.6 x the light."""
    d = tmp_path_factory.mktemp("compare")
    profile = load_profile("nikon-d3200")
    a = write_smooth_dataset(d / "a", profile, seed=5)
    b = write_smooth_dataset(d / "b", profile, seed=5, brightness=1.6)
    return d, a, b


def test_dataset_against_itself_is_zero(fixtures, tmp_path):
    _, a, _ = fixtures
    result = compare(a, a, tmp_path / "self")
    assert set(result["distances"]) == {"noise", "levels", *UNCHANGED_BY_LIGHT}
    assert all(v == 0.0 for v in result["distances"].values()), result["distances"]
    assert (tmp_path / "self" / "compare.png").stat().st_size > 10_000
    on_disk = json.loads((tmp_path / "self" / "compare.json").read_text())
    assert on_disk["distances"] == result["distances"]
    assert set(on_disk["panels"]["noise"]["data"]["a"]) == {"400", "1600"}


def test_brighter_copy_moves_only_the_levels(fixtures, tmp_path):
    _, a, b = fixtures
    d = compare(a, b, tmp_path / "bright", plot=False)["distances"]
    print(f"\nA vs 1.6 x brighter A: {d}")
    # 1.6 x the light moves every level by 0.6 x itself: W1 = 0.6 x the mean level of A.
    levels = compare(a, a, tmp_path / "self", plot=False)["panels"]["levels"]["data"]
    centres = levels["bin_centres"]
    mean_a = sum(sum(c * p for c, p in zip(centres, ch)) for ch in levels["a"]) / 3
    assert d["levels"] == pytest.approx(0.6 * mean_a, rel=0.15)
    assert d["levels"] > 0.01
    for key in UNCHANGED_BY_LIGHT:
        assert d[key] == 0.0, key
    # The same sensor at the same ISOs: the noise-level curves agree (sampling noise only).
    assert d["noise"] < 0.1


def test_raw_folder_has_no_label_panels(fixtures, tmp_path, capsys):
    _, a, _ = fixtures
    rc = synth_main(["compare", str(a), str(a / "raw"), "--out", str(tmp_path / "r"), "--no-plot"])
    assert rc == 0
    result = json.loads((tmp_path / "r" / "compare.json").read_text())
    assert result["distances"]["classes"] is None and result["distances"]["box_size"] is None
    assert "labels on one side only" in result["panels"]["classes"]["note"]
    assert result["distances"]["levels"] == 0.0 and result["distances"]["iso"] == 0.0
    assert "box_size" in capsys.readouterr().out


def test_bad_sources_are_one_sentence(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    rc = synth_main(["compare", str(tmp_path / "empty"), str(tmp_path / "nothing"),
                     "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert rc == 2 and "neither a dataset" in err and "Traceback" not in err


def test_paths_in_meta_files_never_escape(fixtures, tmp_path):
    import shutil

    _, a, _ = fixtures
    evil = tmp_path / "evil"
    shutil.copytree(a, evil)
    meta_path = evil / "meta" / "000000.json"
    meta = json.loads(meta_path.read_text())
    meta["raw_file"] = "../../etc/passwd"
    meta_path.write_text(json.dumps(meta))
    said = []
    items = read_source(evil, said.append)
    assert "000000" not in [i.name for i in items] and len(items) == len(read_source(a)) - 1
    assert len(said) == 1 and "000000.json" in said[0] and "leaves the dataset folder" in said[0]


def test_bad_item_is_reported_and_skipped(fixtures, tmp_path):
    import shutil

    _, a, _ = fixtures
    broken = tmp_path / "broken"
    shutil.copytree(a, broken)
    (broken / "meta" / "000001.json").write_text("{not json")
    (broken / "raw" / "000002.dng").write_bytes(b"garbage")
    messages = []
    result = compare(broken, a, tmp_path / "o", plot=False, report=messages.append)
    assert result["a"]["images"] == 4
    assert any("000001.json" in m for m in messages) and any("000002.dng" in m for m in messages)
