"""Seeded fuzz of the raw-file readers: corrupted copies of the real camera files in
``tests/data/realraw`` through ``detector inspect``, ``detector prepare`` and ``detector
predict``. However broken the file, each gets one row or one sentence naming it, the
batch goes on, and nothing else reaches the terminal: no traceback, no LibRaw noise.

The commands run in this process (``detector.cli.main``); ``capfd`` captures file
descriptors 1 and 2, so whatever LibRaw's C code prints would show up too.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import torch

from detector.checkpoint import save_checkpoint
from detector.cli import main
from detector.data.camera import CameraStats
from detector.engine.predict import fit_crop
from detector.model import build_model
from rawsight_format.rawmeta import read_raw_metadata

SEED = 12
#: corrupted variants per kind of the DNG, and the share of that for the RW2 (whose 10 MP
#: LibRaw decodes ten times slower): 160 + 40 = 200 files
PER_KIND = {"truncated": 52, "bit-flipped": 52, "zeroed": 52, "emptied": 4}
SOURCES = {"canon-350d.dng": 1.0, "panasonic-lx3.rw2": 0.25}
FACTOR = 80  # predict and prepare down-sample 80x: a small model input, a fast test


def corrupt(data: bytes, kind: str, rng: np.random.Generator) -> bytes:
    """One corrupted copy of ``data``: ``truncated`` at a random length, 1-16 random bits
    ``bit-flipped`` (half the time inside the first 2 KiB, where the headers are), a
    random run of up to 2 KiB ``zeroed``, or ``emptied`` (no bytes at all)."""
    arr = np.frombuffer(data, np.uint8).copy()
    if kind == "truncated":
        return arr[: int(rng.integers(0, arr.size))].tobytes()
    if kind == "bit-flipped":
        span = min(2048, arr.size) if rng.random() < 0.5 else arr.size
        pos = rng.integers(0, span, int(rng.integers(1, 17)))
        arr[pos] ^= (1 << rng.integers(0, 8, pos.size)).astype(np.uint8)
        return arr.tobytes()
    if kind == "zeroed":
        start = int(rng.integers(0, arr.size))
        arr[start: start + int(rng.integers(1, 2049))] = 0
        return arr.tobytes()
    assert kind == "emptied"
    return b""


@pytest.fixture(scope="module")
def variants(tmp_path_factory, realraw) -> list[Path]:
    rng = np.random.default_rng(SEED)
    out = tmp_path_factory.mktemp("fuzz")
    paths = []
    for name, share in SOURCES.items():
        data = (realraw / name).read_bytes()
        stem, ext = name.rsplit(".", 1)
        for kind, n in PER_KIND.items():
            for k in range(max(1, round(n * share))):
                p = out / f"{stem}-{kind}-{k:02d}.{ext}"
                p.write_bytes(corrupt(data, kind, rng))
                paths.append(p)
    return paths


def test_enough_variants_of_both_files(variants):
    assert len(variants) >= 200
    assert {p.suffix for p in variants} == {".dng", ".rw2"}


def assert_only_our_lines(err: str, command: str) -> list[str]:
    """Every stderr line is one of ours; returns them."""
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip()]
    strangers = [ln for ln in lines if not ln.startswith(f"detector {command}: ")]
    assert not strangers, strangers[:5]
    return lines


def test_inspect_gives_one_entry_or_sentence_per_variant(variants, capfd):
    rc = main(["inspect", "--json", *map(str, variants)])
    out, err = capfd.readouterr()
    entries = json.loads(out)
    assert [e["path"] for e in entries] == [str(p) for p in variants]
    failed = [e for e in entries if e["error"]]
    assert rc == (2 if failed else 0)
    lines = assert_only_our_lines(err, "inspect")
    errors = [ln for ln in lines if ": error: " in ln]
    assert len(errors) == len(failed)
    for e, line in zip(failed, errors, strict=True):
        assert e["error"].startswith(f"{e['path']}: ") and line.endswith(e["error"])
    for e in entries:
        if not e["error"]:  # a row: some camera setting came out
            assert any(e[k] is not None for k in ("iso", "exposure_time_s", "f_number",
                                                  "focal_length_mm"))
    # both outcomes occur: the fuzz reaches past the headers
    assert 0 < len(failed) < len(entries)


def _pascalraw_tree(root: Path, variants: list[Path], annotations: Path) -> Path:
    xmls = sorted(annotations.glob("*.xml"))
    (root / "original" / "raw").mkdir(parents=True)
    (root / "annotations").mkdir()
    for k, p in enumerate(variants):
        stem = f"2014_{k:06d}"
        shutil.copyfile(p, root / "original" / "raw" / f"{stem}{p.suffix}")
        shutil.copyfile(xmls[k % len(xmls)], root / "annotations" / f"{stem}.xml")
    return root


@pytest.mark.parametrize("suffix", [".dng", ".rw2"])
def test_prepare_reports_every_bad_variant_and_goes_on(variants, realraw, pascalraw_annotations,
                                                        tmp_path, capfd, suffix):
    chosen = [p for p in variants if p.suffix == suffix]
    good = next(realraw.glob(f"*{suffix}"))
    meta = read_raw_metadata(good)
    crop = fit_crop((meta.height, meta.width), FACTOR, (6, 6, 16, 18))
    # the unchanged file last: the RW2 must still be prepared after all the bad ones (not
    # the DNG: LibRaw takes its black level from uninitialised memory, see test_prepare)
    root = _pascalraw_tree(tmp_path / "tree", [*chosen, good], pascalraw_annotations)
    out = tmp_path / "out"
    rc = main(["prepare", "pascalraw", "--root", str(root), "--out", str(out), "--no-progress",
               "--factor", str(FACTOR), "--crop", *map(str, crop)])
    _, err = capfd.readouterr()
    report = json.loads((out / "prepare-report.json").read_text())
    counts = report["counts"]
    assert counts["found"] == len(chosen) + 1
    assert counts["prepared"] + counts["skipped"] == counts["found"]
    assert rc == (2 if counts["skipped"] else 0)
    # it goes on: every file not reported as skipped was prepared, some after a bad one
    ids = json.loads((out / "manifest.json").read_text())["ids"]
    skipped_stems = {Path(s["file"]).stem for s in report["skipped"]}
    assert len(ids) == counts["prepared"] > 0
    assert sorted(ids) == sorted(f"2014_{k:06d}" for k in range(len(chosen) + 1)
                                 if f"2014_{k:06d}" not in skipped_stems)
    first_bad = min(int(s.split("_")[1]) for s in skipped_stems)
    assert max(int(i.split("_")[1]) for i in ids) > first_bad
    if suffix == ".rw2":
        assert f"2014_{len(chosen):06d}" in ids
    lines = assert_only_our_lines(err, "prepare")
    skipped = [ln for ln in lines if " skipped " in ln]
    assert len(skipped) == counts["skipped"]
    for s in report["skipped"]:  # one sentence naming the file
        assert s["problem"].startswith(f"{s['file']}: ") and "\n" not in s["problem"], s


@pytest.fixture(scope="module")
def tiny_checkpoint(tmp_path_factory) -> Path:
    torch.manual_seed(0)
    # tiny: the fuzz is about the readers, not the model
    model = build_model("raw-cam", representation="mosaic", camera_stats=CameraStats.identity(),
                        backbone="resnet18", box_head_width=32, fpn_channels=64,
                        rpn_pre_nms_top_n_test=50,
                        rpn_post_nms_top_n_test=20, box_detections_per_img=10)
    return save_checkpoint(tmp_path_factory.mktemp("ckpt") / "raw-cam.pt", model)


def test_predict_reports_every_bad_variant_and_goes_on(variants, realraw, tiny_checkpoint,
                                                       tmp_path, capfd):
    good = realraw / "panasonic-lx3.rw2"  # (the DNG's black level is not reliable)
    inputs = [*variants, good]
    out = tmp_path / "pred"
    rc = main(["predict", "--checkpoint", str(tiny_checkpoint), *map(str, inputs),
               "--out", str(out), "--factor", str(FACTOR), "--quiet"])
    stdout, err = capfd.readouterr()
    summary = json.loads((out / "predictions.json").read_text())
    written = {w["source"] for w in summary["written"]}
    failed = summary["failed"]
    assert written | set(failed) == {str(p) for p in inputs} and not written & set(failed)
    assert str(good) in written
    assert rc == (2 if failed else 0)
    for source, message in failed.items():
        assert message.startswith(f"{source}: "), message
    lines = assert_only_our_lines(err, "predict")
    assert len([ln for ln in lines if ": error: " in ln]) == len(failed)
    assert len([ln for ln in stdout.splitlines() if " detections -> " in ln]) == len(written)


def test_libraw_noise_is_summarised_not_printed(realraw, tmp_path, capfd):
    """A one-bit change that makes LibRaw print "Unexpected end of file" to stderr."""
    data = bytearray((realraw / "canon-350d.dng").read_bytes())
    data[12114] ^= 0x02
    bad = tmp_path / "noisy.dng"
    bad.write_bytes(bytes(data))
    m = read_raw_metadata(bad)
    out, err = capfd.readouterr()
    assert (out, err) == ("", "")
    assert m.libraw_messages == 'LibRaw reported "Unexpected end of file"'
    assert m.error is None and not m.decodable and m.iso == 400  # EXIF still read
    assert main(["inspect", str(bad)]) == 0
    _, err = capfd.readouterr()
    assert err.strip() == (f"detector inspect: warning: {bad}: LibRaw reported "
                           '"Unexpected end of file"')


def test_header_claiming_a_huge_image_is_refused_before_decoding(tmp_path, capfd):
    """A DNG whose header claims 60000 x 60000 photosites (7.2 GB of data) that LibRaw
    opens: refused from the header's numbers, nothing allocated."""
    import struct

    import tifffile

    from detector.data.dataset import read_raw_array
    from detector.data.rawio import downsample_raw_file
    from detector.errors import InputError
    from synth.sensor.dng import write_dng

    path = write_dng(tmp_path / "huge.dng", np.full((40, 60), 100, np.uint16), iso=100,
                     exposure_time_s=0.01, f_number=4, focal_length_mm=50)
    data = bytearray(path.read_bytes())
    with tifffile.TiffFile(path) as tf:
        tags = tf.pages[0].tags
        entries = [(tags[256].offset, tags[256].dtype), (tags[257].offset, tags[257].dtype)]
    for offset, dtype in entries:  # ImageWidth, ImageLength: LONG values in the entry
        assert int(dtype) == 4
        struct.pack_into("<I", data, offset + 8, 60000)
    path.write_bytes(bytes(data))
    with pytest.raises(InputError, match="claims 60000 x 60000 photosites"):
        downsample_raw_file(path)
    with pytest.raises(InputError, match="claims 60000 x 60000 sites"):
        read_raw_array(path)
    m = read_raw_metadata(path)
    assert m.iso == 100 and not m.decodable  # the camera settings still come out
    assert capfd.readouterr() == ("", "")


def test_corrupted_annotations_and_json_are_one_sentence_each(pascalraw_annotations, tmp_path):
    """The real PASCAL RAW annotations, and a JSON meta file, truncated / bit-flipped /
    zeroed: the readers raise :class:`InputError` naming the file, or parse."""
    from detector.errors import InputError
    from rawsight_format.jsonio import read_json
    from rawsight_format.voc import read_voc

    rng = np.random.default_rng(SEED)
    meta = json.dumps({"id": "000001", "width": 60, "height": 40, "camera": {"iso": 100},
                       "nested": [[[1, 2], {"a": None}]] * 5}).encode()
    sources = [(p.read_bytes(), read_voc, ".xml")
               for p in sorted(pascalraw_annotations.glob("*.xml"))]
    sources.append((meta, read_json, ".json"))
    sources.append((b"[" * 100_000, read_json, ".json"))  # nesting deeper than Python recurses
    outcomes = {"parsed": 0, "refused": 0}
    for k in range(200):
        data, reader, suffix = sources[k % len(sources)]
        kind = ("truncated", "bit-flipped", "zeroed")[k % 3]
        p = tmp_path / f"v{k:03d}{suffix}"
        p.write_bytes(corrupt(data, kind, rng) if len(data) < 50_000 else data)
        try:
            reader(p)
            outcomes["parsed"] += 1
        except InputError as exc:
            assert str(exc).startswith(f"{p}: ") and "\n" not in str(exc)
            outcomes["refused"] += 1
    assert outcomes["parsed"] and outcomes["refused"]


def test_stats_reports_bad_items_and_counts_the_rest(tmp_path, capfd):
    from fixtures_canonical import make_canonical_dataset

    root = make_canonical_dataset(tmp_path / "ds", n=6, seed=4)
    meta = root / "meta" / "000001.json"
    meta.write_bytes(meta.read_bytes()[:20])
    ann = root / "annotations" / "000004.xml"
    ann.write_bytes(ann.read_bytes().replace(b"<size>", b"<size><<"))
    rc = main(["stats", str(root), "--out", str(tmp_path / "st")])
    out, err = capfd.readouterr()
    assert rc == 2
    lines = assert_only_our_lines(err, "stats")
    assert len(lines) == 2
    assert lines[0].startswith(f"detector stats: error: {meta}: ")
    assert lines[1].startswith(f"detector stats: error: {ann}: ")
    stats = json.loads((tmp_path / "st" / "stats.json").read_text())
    assert stats["images"] == 4 and len(stats["problems"]) == 2
    assert out.startswith("4 images")


def test_corrupted_scene_configs_and_sensor_profiles_are_one_sentence_each(tmp_path):
    """``synth`` reading its own YAML: the shipped scene config and sensor profiles,
    corrupted, are :class:`synth.errors.InputError` naming the file, or load."""
    from synth.errors import InputError
    from synth.scene import load_scene_config
    from synth.sensor.profiles import load_profile

    scenes = Path(__file__).resolve().parents[1] / "scenes"
    sources = [(scenes / "street.yaml", load_scene_config)]
    sources += [(p, load_profile) for p in sorted((scenes / "sensors").glob("*.yaml"))]
    rng = np.random.default_rng(SEED)
    outcomes = {"loaded": 0, "refused": 0}
    for k in range(60):
        src, load = sources[k % len(sources)]
        p = tmp_path / f"v{k:02d}-{src.name}"
        p.write_bytes(corrupt(src.read_bytes(), ("truncated", "bit-flipped", "zeroed")[k % 3],
                              rng))
        try:
            load(p)
            outcomes["loaded"] += 1
        except InputError as exc:
            assert str(exc).startswith(f"{p}: ") and "\n" not in str(exc), str(exc)
            outcomes["refused"] += 1
    assert outcomes["refused"]


@pytest.mark.parametrize("raw_format", ["dng", "npy"])
def test_predict_on_a_dataset_reports_bad_items_and_goes_on(tiny_checkpoint, tmp_path, capfd,
                                                            raw_format):
    """A canonical dataset with a bad meta file and three corrupted raw files (truncated,
    header claiming 100000 x 100000, emptied): the good items are still predicted."""
    from fixtures_canonical import make_canonical_dataset

    root = make_canonical_dataset(tmp_path / "ds", n=6, size=(40, 60), seed=5,
                                  raw_format=raw_format)
    (root / "meta" / "000000.json").write_text("{\"id\": ")
    raws = {i: root / "raw" / f"{i}.{raw_format}" for i in ("000001", "000002", "000003")}
    raws["000001"].write_bytes(raws["000001"].read_bytes()[:300])
    data = raws["000002"].read_bytes()
    if raw_format == "npy":  # the header's shape
        data = data.replace(b"(40, 60)", b"(100000, 100000)")
    else:  # ImageWidth / ImageLength, LONG entries of IFD0
        import tifffile

        with tifffile.TiffFile(raws["000002"]) as tf:
            offsets = [tf.pages[0].tags[t].offset for t in (256, 257)]
        data = bytearray(data)
        for off in offsets:
            data[off + 8: off + 12] = (100000).to_bytes(4, "little")
        data = bytes(data)
    raws["000002"].write_bytes(data)
    raws["000003"].write_bytes(b"")
    out = tmp_path / "pred"
    rc = main(["predict", "--checkpoint", str(tiny_checkpoint), str(root), "--out", str(out),
               "--quiet"])
    _, err = capfd.readouterr()
    summary = json.loads((out / "predictions.json").read_text())
    assert rc == 2
    assert [w["source"] for w in summary["written"]] == [f"{root}:000004", f"{root}:000005"]
    failed = summary["failed"]
    assert len(failed) == 4
    meta = root / "meta" / "000000.json"
    assert failed[str(meta)].startswith(f"{meta}: ")
    for i, path in raws.items():
        assert failed[f"{root}:{i}"].startswith(f"{path}: "), failed[f"{root}:{i}"]
    assert "100000" in failed[f"{root}:000002"]
    assert len(assert_only_our_lines(err, "predict")) == 4


class _Touches:
    """Unpickling this would create a file: the stranger's code a checkpoint must not run."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __reduce__(self):
        return (Path.touch, (self.path,))


def test_a_file_that_is_not_a_checkpoint_gets_our_sentence_alone(realraw, tmp_path, capfd):
    marker = tmp_path / "the-pickle-ran"
    fake = tmp_path / "fake.pt"
    fake.write_text("not a checkpoint\n")
    evil = tmp_path / "evil.pt"
    torch.save({"format": "rawsight-checkpoint", "payload": _Touches(marker)}, evil)
    truncated = tmp_path / "truncated.pt"
    truncated.write_bytes(evil.read_bytes()[:200])
    for path in (fake, evil, truncated, realraw / "canon-350d.dng"):
        rc = main(["predict", "--checkpoint", str(path), str(realraw / "canon-350d.dng"),
                   "--out", str(tmp_path / "pred"), "--quiet"])
        out, err = capfd.readouterr()
        assert rc == 2 and out == ""
        (line,) = err.splitlines()
        assert line.startswith(f"detector predict: error: {path}: not a readable checkpoint")
        assert "weights_only" not in line and "trust" not in line
    assert not marker.exists()
