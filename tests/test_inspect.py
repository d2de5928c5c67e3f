"""``detector inspect`` and the raw metadata reader, on real camera files."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from detector.cli import main as detector_main
from rawsight_format.rawmeta import read_raw_metadata
from synth.sensor.dng import write_dng


def run_inspect(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "detector.cli", "inspect", *args],
        capture_output=True, text=True, timeout=120,
    )


def test_canon_dng_exact(realraw):
    m = read_raw_metadata(realraw / "canon-350d.dng")
    assert m.error is None and m.decodable
    assert (m.make, m.iso, m.f_number, m.focal_length_mm) == ("Canon", 400, 8, 55)
    assert m.exposure_time_s == pytest.approx(1 / 15, rel=1e-12)
    assert m.cfa_pattern == "RGGB"
    # LibRaw derives this truncated file's black level from missing masked pixels: it may be
    # unknown (None), but never a value at or above the white level.
    assert m.white_level == 4095
    assert m.black_level is None or 0 <= m.black_level < m.white_level


def test_panasonic_rw2_exact(realraw):
    m = read_raw_metadata(realraw / "panasonic-lx3.rw2")
    assert m.error is None
    assert (m.make, m.iso, m.f_number) == ("Panasonic", 80, 4)
    assert m.exposure_time_s == pytest.approx(1 / 250, rel=1e-12)
    assert m.focal_length_mm == pytest.approx(5.1, rel=1e-9)
    assert m.cfa_pattern in {"RGGB", "GRBG", "GBRG", "BGGR"}


def test_inspect_json_cli(realraw, capsys):
    rc = detector_main(["inspect", "--json", str(realraw / "canon-350d.dng"),
                        str(realraw / "panasonic-lx3.rw2")])
    assert rc == 0
    data = json.loads(capsys.readouterr().out)
    keys = {"path", "make", "model", "iso", "exposure_time_s", "f_number", "focal_length_mm",
            "cfa_pattern", "black_level", "white_level", "width", "height", "decodable", "error",
            "libraw_messages", "predict"}
    assert [set(d) for d in data] == [keys, keys]
    assert [d["iso"] for d in data] == [400, 80]


@pytest.mark.parametrize("name", ["canon-350d.dng", "panasonic-lx3.rw2"])
def test_truncated_copy_gives_params_or_clear_error(realraw, tmp_path, name):
    data = (realraw / name).read_bytes()
    cut = tmp_path / name
    cut.write_bytes(data[: len(data) // 2])
    proc = run_inspect("--json", str(cut))
    assert "Traceback" not in proc.stderr
    (entry,) = json.loads(proc.stdout)
    if entry["error"] is None:
        assert proc.returncode == 0
        assert entry["iso"] and entry["exposure_time_s"] and entry["f_number"]
    else:
        assert proc.returncode == 2
        assert str(cut) in entry["error"] and str(cut) in proc.stderr


def test_text_file_and_missing_path(tmp_path, realraw):
    text = tmp_path / "notes.txt"
    text.write_text("not a raw file\n" * 50)
    missing = tmp_path / "missing.nef"
    proc = run_inspect(str(text), str(missing), str(realraw / "canon-350d.dng"))
    assert proc.returncode == 2
    assert "Traceback" not in proc.stderr
    assert f"{text}: no readable camera parameters" in proc.stderr
    assert f"{missing}: no such file" in proc.stderr
    assert "Canon" in proc.stdout  # the good file is still reported


def test_synthetic_dng_round_trip(tmp_path):
    import rawpy

    mosaic = np.random.default_rng(0).integers(0, 4026, (40, 60)).astype(np.uint16)
    path = write_dng(tmp_path / "a.dng", mosaic, iso=1600, exposure_time_s=1 / 500,
                     f_number=5.6, focal_length_mm=35, make="Nikon", model="D3200",
                     white_level=4025, black_level=0)
    with rawpy.imread(str(path)) as raw:
        assert np.array_equal(raw.raw_image_visible, mosaic)
        assert raw.other.iso_speed == 1600  # from the EXIF sub-IFD, read by LibRaw itself
    m = read_raw_metadata(path)
    assert (m.iso, m.f_number, m.focal_length_mm, m.cfa_pattern) == (1600, 5.6, 35, "RGGB")
    assert m.exposure_time_s == pytest.approx(1 / 500, rel=1e-12)
    assert (m.black_level, m.white_level, m.width, m.height) == (0, 4025, 60, 40)
    assert not list(tmp_path.glob("*.tmp"))


def test_help_on_every_level():
    for args in (["--help"], ["inspect", "--help"]):
        proc = subprocess.run([sys.executable, "-m", "detector.cli", *args],
                              capture_output=True, text=True)
        assert proc.returncode == 0 and "usage" in proc.stdout
    proc = subprocess.run([sys.executable, "-m", "detector.cli", "nonsense"],
                          capture_output=True, text=True)
    assert proc.returncode == 2
