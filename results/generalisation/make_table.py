"""Write results/generalisation/table.csv and table.md from finished runs.

Usage (from the repository root):
    python results/generalisation/make_table.py NAME=RUN_DIR [NAME=RUN_DIR ...]

An argument ``mean:LABEL=NAME|NAME|...`` adds a row of the means over those (already named)
runs, and ``table.md`` gives their spread (sample standard deviation) beside each mean.

Each RUN_DIR is a finished `detector train` folder that also holds `eval-train/metrics.json`
and `eval-test/metrics.json` (`detector evaluate --checkpoint RUN/last.pt --data
datasets/bench#train|#test --out RUN/eval-train|eval-test`), and optionally
`eval-test-ema/metrics.json` (the same for `ema.pt`) and `eval-other-sensor/metrics.json`
(`last.pt` on `datasets/bench-ar0132-test`, the test scenes captured with the AR0132
profile: datasets/README.md). Reads only those files and
`metrics.csv`; a run without them is refused (no partial numbers).
"""

from __future__ import annotations

import csv
import io
import json
import sys
from pathlib import Path

COLUMNS = ["lever", "test_map_50", "test_map_75", "test_map", "train_map_50", "gap",
           "other_sensor_test_map_50", "train_minutes", "test_car_map_50",
           "test_person_map_50", "test_bicycle_map_50", "ema_test_map_50", "run"]


def row(name: str, run: Path) -> dict:
    test = json.loads((run / "eval-test" / "metrics.json").read_text())
    train = json.loads((run / "eval-train" / "metrics.json").read_text())
    with open(run / "metrics.csv", newline="") as f:
        epochs = list(csv.DictReader(f))
    seconds = sum(float(e["seconds"]) - float(e.get("val_seconds") or 0) for e in epochs)
    ema = run / "eval-test-ema" / "metrics.json"
    other = run / "eval-other-sensor" / "metrics.json"
    per = test["per_class"]
    return {
        "lever": name, "test_map_50": test["overall"]["map_50"],
        "test_map_75": test["overall"]["map_75"], "test_map": test["overall"]["map"],
        "train_map_50": train["overall"]["map_50"],
        "gap": train["overall"]["map_50"] - test["overall"]["map_50"],
        "other_sensor_test_map_50":
            json.loads(other.read_text())["overall"]["map_50"] if other.exists() else "",
        "train_minutes": seconds / 60,
        **{f"test_{c}_map_50": per[c]["map_50"] for c in ("car", "person", "bicycle")},
        "ema_test_map_50": json.loads(ema.read_text())["overall"]["map_50"] if ema.exists() else "",
        "run": str(run),
    }


NUMERIC = [c for c in COLUMNS if c not in ("lever", "run")]


def mean_row(label: str, members: list[dict]) -> dict:
    """The mean of each number over ``members`` (runs of one recipe, other seeds), and its
    sample standard deviation under ``sd``; a column some member lacks stays empty."""
    from statistics import mean, stdev

    out, spread = {"lever": label, "run": "mean of " + ", ".join(m["lever"] for m in members)}, {}
    for c in NUMERIC:
        values = [m[c] for m in members]
        if any(v == "" for v in values):
            out[c] = ""
            continue
        out[c] = mean(values)
        spread[c] = stdev(values) if len(values) > 1 else 0.0
    out["sd"] = spread
    return out


def cell(r: dict, key: str) -> str:
    if r[key] == "":
        return ""
    sd = r.get("sd", {}).get(key)
    return f"{r[key]:.3f}" + (f" ± {sd:.3f}" if sd is not None else "")


def fmt(v) -> str:
    return f"{v:.4f}" if isinstance(v, float) else str(v)


def main(argv: list[str]) -> int:
    rows = []
    for spec in argv:
        name, _, value = spec.partition("=")
        if name.startswith("mean:"):
            named = {r["lever"]: r for r in rows}
            rows.append(mean_row(name[len("mean:"):], [named[n] for n in value.split("|")]))
        else:
            rows.append(row(name, Path(value)))
    out = Path(__file__).resolve().parent
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=COLUMNS, lineterminator="\n")
    w.writeheader()
    for r in rows:
        w.writerow({k: fmt(v) for k, v in r.items() if k != "sd"})
    (out / "table.csv").write_text(buf.getvalue())
    head = ["lever", "test mAP@0.5", "@0.75", "@[.5:.95]", "train mAP@0.5", "gap",
            "AR0132 test mAP@0.5", "minutes", "car / person / bicycle", "EMA test mAP@0.5"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        lines.append("| " + " | ".join([
            r["lever"], *(cell(r, k) for k in ("test_map_50", "test_map_75", "test_map",
                                               "train_map_50", "gap",
                                               "other_sensor_test_map_50")),
            f"{r['train_minutes']:.1f}",
            " / ".join(f"{r[f'test_{c}_map_50']:.3f}" for c in ("car", "person", "bicycle")),
            cell(r, "ema_test_map_50")]) + " |")
    (out / "table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
