"""Learning curves from training runs' metrics.csv."""

from __future__ import annotations

import csv

import pytest

from detector.errors import InputError
from detector.experiment.curve import curve_rows, write_curve

HEADER = "epoch,iterations,loss,val_map_50,val_map_75,val_map,seconds,val_seconds\n"


def test_curve_points_count_training_time_only(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    (run / "metrics.csv").write_text(HEADER + "1,10,1.0,0.1,0.01,0.05,30,10\n"
                                     "2,20,0.8,,,,20,\n3,30,0.6,0.3,0.1,0.15,25,5\n")
    rows = curve_rows("raw", run)
    assert [r["step"] for r in rows] == [10, 30]          # epochs without validation skipped
    assert [r["seconds"] for r in rows] == [20.0, 60.0]   # 20, +20, +20: evaluation excluded
    out = tmp_path / "out"
    write_curve({"raw": run}, out)
    with open(out / "curve.csv") as f:
        assert [r["map_50"] for r in csv.DictReader(f)] == ["0.1", "0.3"]
    assert (out / "curve.png").read_bytes()[:4] == b"\x89PNG"
    with pytest.raises(InputError, match="no metrics.csv"):
        curve_rows("rgb", tmp_path / "missing")
