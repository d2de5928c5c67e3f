"""Digests in manifest.json and ``synth verify`` (issue 24): which items of two builds
differ, and by how much."""

from __future__ import annotations

import hashlib
import json
import shutil
from pathlib import Path

import pytest
from test_generate import StandInRenderer

from synth.cli import main
from synth.dataset.generate import generate_dataset
from synth.dataset.item import build_job


@pytest.fixture(scope="module")
def build(tmp_path_factory) -> Path:
    """A 2-scene x 2-capture dataset (stand-in renderer: real sensor model and files)."""
    out = tmp_path_factory.mktemp("digest") / "a"
    job = build_job(width=32, height=24, spp=2, seed=5, captures_per_scene=2)
    report = generate_dataset(job, out, 2, renderer=StandInRenderer(), progress=False)
    assert report["manifest"] is not None
    return out


def sha256sum_listing(root: Path, rels: list[str]) -> str:
    """What ``find ... | sort | xargs sha256sum | sha256sum`` gives for these files."""
    lines = "".join(f"{hashlib.sha256((root / r).read_bytes()).hexdigest()}  {r}\n"
                    for r in sorted(rels))
    return hashlib.sha256(lines.encode()).hexdigest()


def test_the_manifest_holds_a_digest_per_item_file_and_one_of_the_dataset(build):
    m = json.loads((build / "manifest.json").read_text())
    d = m["digests"]
    assert d["algorithm"] == "sha256" and sorted(d["items"]) == sorted(m["ids"])
    rels = ["coco.json", "splits/test.txt", "splits/train.txt"]
    for item_id, kinds in d["items"].items():
        assert set(kinds) == {"raw", "rgb", "mask", "annotation", "meta"}
        paths = {"raw": f"raw/{item_id}.dng", "rgb": f"rgb/{item_id}.png",
                 "mask": f"masks/{item_id}.png", "annotation": f"annotations/{item_id}.xml",
                 "meta": f"meta/{item_id}.json"}
        for kind, rel in paths.items():
            assert kinds[kind] == hashlib.sha256((build / rel).read_bytes()).hexdigest()
        rels += paths.values()
    # Every file of the folder but the manifest is covered, and the digest is sha256sum's.
    on_disk = sorted(p.relative_to(build).as_posix() for p in build.rglob("*")
                     if p.is_file() and p.name != "manifest.json" and not p.name.startswith("."))
    assert sorted(rels) == on_disk
    assert d["dataset"] == sha256sum_listing(build, rels)


def test_verify_same_builds_and_the_digest(build, tmp_path, capsys):
    copy = tmp_path / "b"
    shutil.copytree(build, copy)
    digest = json.loads((build / "manifest.json").read_text())["digests"]["dataset"]
    assert main(["verify", str(build), str(copy)]) == 0
    out = capsys.readouterr().out
    assert "same bytes" in out and digest in out
    assert main(["verify", str(build), "--digest", digest]) == 0
    assert main(["verify", str(build), "--digest", "0" * 64]) == 1
    assert "DIFFERS" in capsys.readouterr().out


def test_verify_lists_the_items_that_differ_with_max_dn_and_sites(build, tmp_path, capsys):
    import rawpy

    from synth.sensor.dng import write_dng

    other = tmp_path / "b"
    shutil.copytree(build, other)
    meta = json.loads((other / "meta" / "000001_c0.json").read_text())
    scale = meta["raw_storage"]["dn_scale"]
    with rawpy.imread(str(other / "raw" / "000001_c0.dng")) as raw:
        mosaic = raw.raw_image_visible.copy()
    mosaic[0, 0] += 5 * scale  # 5 DN
    mosaic[3, 7] += 2 * scale
    mosaic[10, 1] -= scale // 2  # half a DN
    cam = meta["camera"]
    write_dng(other / "raw" / "000001_c0.dng", mosaic, black_level=int(meta["black_level"]),
              white_level=int(meta["white_level"]), iso=cam["iso"],
              exposure_time_s=cam["exposure_time_s"], f_number=cam["f_number"],
              focal_length_mm=cam["focal_length_mm"])
    ann = other / "annotations" / "000000_c1.xml"
    ann.write_bytes(ann.read_bytes().replace(b"<folder>", b"<folder>x"))
    assert main(["verify", str(build), str(other)]) == 1
    out = capsys.readouterr().out
    assert "2 of 4 items differ" in out
    assert "000001_c0: raw (raw: max 5 DN, 3 of 768 sites differ)" in out
    assert "000000_c1: annotation\n" in out
    # B's own manifest recorded the files before they were changed.
    assert f"{other}: 000001_c0: raw changed since the manifest was written" in out
    assert f"{build}: every file matches the digests its manifest recorded" in out


def test_verify_of_a_folder_without_a_manifest_is_one_sentence(tmp_path, capsys):
    assert main(["verify", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "manifest.json" in err and "Traceback" not in err
