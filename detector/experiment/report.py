"""Tables (Markdown, CSV) and figures (matplotlib PNG) of the experiments.

Statistics over seeds: the mean and the sample standard deviation (``n - 1`` in the
denominator; none for a single seed). Values that are ``None`` (a class without ground
truth in the test set) are left out of both, and ``n`` counts what was used.

>>> mean_std([0.25, 0.35])
(0.3, 0.07071067811865474, 2)
>>> mean_std([0.5])
(0.5, None, 1)
>>> mean_std([None])
(None, None, 0)
>>> fmt_mean_std(0.30001, 0.0707)
'0.3000 ± 0.0707'
"""

from __future__ import annotations

import csv
import io
import math
import os
from pathlib import Path
from typing import Any, Mapping, Sequence

from rawsight_format.atomic import atomic_path

from ..model.kinds import KINDS

METRICS = ("map_50", "map_75", "map")
METRIC_TITLES = {"map_50": "mAP@0.5", "map_75": "mAP@0.75", "map": "mAP@[.5:.95]"}


def mean_std(values: Sequence[float | None]) -> tuple[float | None, float | None, int]:
    """``(mean, sample std, n)`` of the values that are not ``None``."""
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    if not v:
        return None, None, 0
    m = sum(v) / len(v)
    if len(v) < 2:
        return m, None, len(v)
    var = sum((x - m) ** 2 for x in v) / (len(v) - 1)
    return m, math.sqrt(var), len(v)


def fmt(v: float | None, digits: int = 4) -> str:
    return "-" if v is None else f"{v:.{digits}f}"


def fmt_mean_std(mean: float | None, std: float | None, digits: int = 4) -> str:
    if mean is None:
        return "-"
    return fmt(mean, digits) if std is None else f"{mean:.{digits}f} ± {std:.{digits}f}"


def fmt_signed(mean: float | None, std: float | None, digits: int = 4) -> str:
    if mean is None:
        return "-"
    s = f"{mean:+.{digits}f}"
    return s if std is None else f"{s} ± {std:.{digits}f}"


def csv_value(v: Any) -> str:
    """Full precision (``repr`` of floats) so a CSV reads back to the same numbers."""
    if v is None:
        return ""
    if isinstance(v, float):
        return repr(v)
    return str(v)


def write_csv(path: str | os.PathLike, rows: Sequence[Mapping[str, Any]],
              columns: Sequence[str]) -> Path:
    """Write ``rows`` (dicts) with ``columns`` atomically."""
    from rawsight_format.atomic import atomic_write_text

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([csv_value(r.get(c)) for c in columns])
    return atomic_write_text(path, buf.getvalue())


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """A GitHub-flavoured Markdown table.

    >>> print(markdown_table(["a", "b"], [[1, "x"]]))
    | a | b |
    |---|---|
    | 1 | x |
    """
    def cell(v):
        return str(v).replace("|", "\\|")

    lines = ["| " + " | ".join(cell(h) for h in headers) + " |",
             "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(cell(v) for v in r) + " |" for r in rows]
    return "\n".join(lines)


# --------------------------------------------------------------------------- figures


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: str | os.PathLike, dpi: int = 120) -> Path:
    """Save a matplotlib figure atomically as PNG and close it."""
    plt = _pyplot()
    path = Path(path)
    try:
        with atomic_path(path, suffix=".tmp.png") as tmp:
            fig.savefig(tmp, dpi=dpi)
    finally:
        plt.close(fig)
    return path


def _wrap(text: str, width: int = 70) -> str:
    import textwrap

    return "\n".join(textwrap.wrap(text, width)) or text


KIND_COLOURS = {name: spec.colour for name, spec in KINDS.items()}


def colour_for(label: str, k: int) -> str:
    base = label.split(" ")[0]
    if base in KIND_COLOURS and label == base:
        return KIND_COLOURS[base]
    palette = ["#4C72B0", "#DD8452", "#55A868", "#C44E52", "#8172B3", "#937860", "#DA8BC3",
               "#8C8C8C", "#CCB974", "#64B5CD"]
    return palette[k % len(palette)]


def plot_grouped_bars(groups: Sequence[str], series: Sequence[tuple[str, list, list, dict]],
                      path: str | os.PathLike, *, title: str, ylabel: str = "mAP",
                      note: str = "") -> Path:
    """Bars per group (x) for each series ``(name, means, stds, style)``; stds as error bars."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(max(6.0, 1.6 * len(groups) + 2), 4.2))
    n = max(1, len(series))
    width = 0.8 / n
    for k, (name, means, stds, style) in enumerate(series):
        xs = [i - 0.4 + width * (k + 0.5) for i in range(len(groups))]
        ys = [0.0 if m is None else m for m in means]
        err = [0.0 if s is None else s for s in stds]
        bars = ax.bar(xs, ys, width * 0.95, yerr=err if any(err) else None, capsize=3,
                      label=name, **style)
        for b, m in zip(bars, means):
            if m is not None:
                ax.annotate(f"{m:.3f}", (b.get_x() + b.get_width() / 2, b.get_height()),
                            ha="center", va="bottom", fontsize=6, xytext=(0, 2),
                            textcoords="offset points", rotation=90)
    ax.set_xticks(range(len(groups)))
    ax.set_xticklabels(groups)
    ax.set_ylabel(ylabel)
    top = max([0.05] + [(m or 0) + (s or 0) for _, ms, ss, _ in series for m, s in zip(ms, ss)])
    ax.set_ylim(0, min(1.0, top * 1.3))
    ax.set_title(_wrap(title), fontsize=9)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    if note:
        fig.text(0.01, 0.01, note, fontsize=7, color="#555555")
    fig.tight_layout(rect=(0, 0.04 if note else 0, 1, 1))
    return save_figure(fig, path)


def format_setting(param: str, value: float) -> str:
    """Axis label of a camera setting value.

    >>> [format_setting(p, v) for p, v in [("exposure_time_s", 0.004), ("f_number", 5.6),
    ...                                    ("iso", 400.0)]]
    ['1/250', 'f/5.6', '400']
    """
    if param == "exposure_time_s":
        return f"1/{1 / value:.0f}" if value < 0.5 else f"{value:g} s"
    if param == "f_number":
        return f"f/{value:g}"
    if param == "focal_length_mm":
        return f"{value:g} mm"
    return f"{value:g}"


PARAM_TITLES = {"iso": "ISO", "exposure_time_s": "exposure time (s)",
                "f_number": "F-number", "focal_length_mm": "focal length (mm)"}
LOG_PARAMS = ("iso", "exposure_time_s", "f_number")


def plot_lines(param: str, lines: Sequence[tuple[str, list, list, list]],
               path: str | os.PathLike, *, title: str, ylabel: str = "mAP@[.5:.95]",
               note: str = "") -> Path:
    """One line per ``(label, xs, means, stds)`` with error bars; log x for ISO, exposure
    time and F-number (the settings are multiplicative: stops), linear for focal length."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7.0, 4.4))
    xs_all: set[float] = set()
    styles = ["-", "--", "-.", ":"]
    n = len(lines)
    for k, (label, xs, means, stds) in enumerate(lines):
        pts = [(x, m, s) for x, m, s in zip(xs, means, stds) if m is not None]
        if not pts:
            continue
        x, m, s = zip(*pts)
        xs_all.update(x)
        # a small sideways offset per line (2 % of a stop, or of the value) keeps equal
        # lines and their error bars visible
        off = (k - (n - 1) / 2) * 0.03
        xd = [v * 2 ** off for v in x] if param in LOG_PARAMS else \
            [v + off * (max(xs) - min(xs) or 1) * 0.1 for v in x]
        err = [0.0 if v is None else v for v in s]
        ax.errorbar(xd, m, yerr=err if any(err) else None, marker="o", capsize=3,
                    label=label, color=colour_for(label, k), linewidth=1.6, markersize=4,
                    linestyle=styles[k % len(styles)])
    if param in LOG_PARAMS:
        ax.set_xscale("log", base=2)
    ticks = sorted(xs_all)
    if ticks:
        ax.set_xticks(ticks)
        ax.set_xticklabels([format_setting(param, t) for t in ticks], rotation=45 if
                           len(ticks) > 6 else 0, fontsize=8)
        ax.minorticks_off()
    ax.set_xlabel(PARAM_TITLES.get(param, param) + (" (log scale)" if param in LOG_PARAMS
                                                      else ""))
    ax.set_ylabel(ylabel)
    ax.set_ylim(bottom=0)
    ax.set_title(_wrap(title), fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if note:
        fig.text(0.01, 0.01, note, fontsize=7, color="#555555")
    fig.tight_layout(rect=(0, 0.04 if note else 0, 1, 1))
    return save_figure(fig, path)


def plot_share_curve(shares: Sequence[float], means: Sequence, stds: Sequence,
                     refs: Sequence[tuple[str, float | None, float | None]],
                     path: str | os.PathLike, *, title: str,
                     ylabel: str = "mAP@[.5:.95] on the real test split", note: str = "") -> Path:
    """mAP against the synthetic share (error bars), with horizontal reference lines."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.8, 4.2))
    pts = [(x, m, s) for x, m, s in zip(shares, means, stds) if m is not None]
    if pts:
        x, m, s = zip(*pts)
        err = [0.0 if v is None else v for v in s]
        ax.errorbar(x, m, yerr=err if any(err) else None, marker="o", capsize=3,
                    color="#55A868", label="real + synthetic samples")
    styles = ["--", ":", "-."]
    for k, (label, mean, std) in enumerate(refs):
        if mean is None:
            continue
        ax.axhline(mean, linestyle=styles[k % len(styles)], color=colour_for(label, k + 3),
                   label=label + ("" if std is None else f" (± {std:.3f})"))
        if std is not None:
            ax.axhspan(mean - std, mean + std, color=colour_for(label, k + 3), alpha=0.1)
    ax.set_xticks(list(shares))
    ax.set_xticklabels([f"{s:g} %" for s in shares])
    ax.set_xlabel("synthetic share of the training samples")
    ax.set_ylabel(ylabel)
    ax.set_ylim(bottom=0)
    ax.set_title(_wrap(title), fontsize=9)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if note:
        fig.text(0.01, 0.01, note, fontsize=7, color="#555555")
    fig.tight_layout(rect=(0, 0.04 if note else 0, 1, 1))
    return save_figure(fig, path)


__all__ = ["METRICS", "METRIC_TITLES", "mean_std", "fmt", "fmt_mean_std", "fmt_signed",
           "write_csv", "markdown_table", "save_figure", "plot_grouped_bars", "plot_lines",
           "plot_share_curve", "format_setting"]
