"""Learning curves: test-split mAP against SGD steps, read from training runs' ``metrics.csv``.

A run trained with ``--val`` on the test split evaluates every ``--val-every`` epochs;
:func:`curve_rows` turns those rows into one point each (``kind, step, map_50, map_75, map,
seconds``), ``seconds`` being the run's cumulative *training* time up to that point
(evaluation excluded). :func:`write_curve` writes ``curve.csv`` and ``curve.png`` (mAP@0.5
and mAP@[.5:.95] against steps, one line per run) atomically. Runs may still be going: the
curve holds their finished epochs only.
"""

from __future__ import annotations

import csv
import io
import os
from pathlib import Path
from typing import Mapping

from rawsight_format.atomic import atomic_path, atomic_write_text

from ..errors import InputError

CURVE_COLUMNS = ("kind", "run", "step", "epoch", "map_50", "map_75", "map", "seconds")


def _float(v: str | None) -> float | None:
    return None if v in (None, "") else float(v)


def curve_rows(kind: str, run_dir: str | os.PathLike) -> list[dict]:
    """The evaluated epochs of one run as curve points (see the module doc)."""
    path = Path(run_dir) / "metrics.csv"
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(f"{path}: no metrics.csv (has the run started?)") from None
    rows, seconds = [], 0.0
    for rec in csv.DictReader(io.StringIO(text)):
        try:
            seconds += float(rec["seconds"]) - (_float(rec.get("val_seconds")) or 0.0)
            point = {"kind": kind, "run": str(run_dir), "step": int(rec["iterations"]),
                     "epoch": int(rec["epoch"]), "map_50": _float(rec.get("val_map_50")),
                     "map_75": _float(rec.get("val_map_75")), "map": _float(rec.get("val_map")),
                     "seconds": round(seconds, 1)}
        except (KeyError, ValueError) as exc:
            raise InputError(f"{path}: not a training metrics file ({exc})") from None
        if point["map_50"] is not None:
            rows.append(point)
    return rows


def _plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharex=True)
    for (kind, run) in dict.fromkeys((r["kind"], r["run"]) for r in rows):
        pts = [r for r in rows if r["kind"] == kind and r["run"] == run]
        steps = [r["step"] for r in pts]
        for ax, key in zip(axes, ("map_50", "map")):
            ax.plot(steps, [r[key] for r in pts], marker="o", ms=3, label=kind)
    for ax, title in zip(axes, ("mAP@0.5", "mAP@[.5:.95]")):
        ax.set_xlabel("SGD steps")
        ax.set_title(f"test-split {title}")
        ax.grid(alpha=0.3)
        ax.set_ylim(bottom=0)
    axes[0].legend()
    fig.tight_layout()
    try:
        with atomic_path(path, suffix=".tmp.png") as tmp:
            fig.savefig(tmp, dpi=110)
    finally:
        plt.close(fig)


def write_curve(runs: Mapping[str, str | os.PathLike], out: str | os.PathLike) -> list[dict]:
    """``curve.csv`` and ``curve.png`` of ``runs`` (``{kind: run folder}``) into ``out``."""
    rows = [r for kind, run in runs.items() for r in curve_rows(kind, run)]
    if not rows:
        raise InputError("no evaluated epoch in any of the runs yet (train with --val)")
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CURVE_COLUMNS, lineterminator="\n")
    w.writeheader()
    w.writerows(rows)
    atomic_write_text(out / "curve.csv", buf.getvalue())
    _plot(rows, out / "curve.png")
    return rows


__all__ = ["curve_rows", "write_curve", "CURVE_COLUMNS"]
