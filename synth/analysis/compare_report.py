"""The one-page PNG of ``synth compare`` (:func:`plot_report`), read at a glance.

Ten panels, A solid / B dashed (or left / right bars), each titled with its distance:
noise std against level per ISO (log-log, green channel), level histograms per channel,
clipped fractions, the four camera settings, class counts and box sizes.
"""

from __future__ import annotations

import io
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

COLOURS = {"R": "tab:red", "G": "tab:green", "B": "tab:blue"}
TITLES = {"noise": "noise std vs level (G)", "levels": "raw level / white",
          "clipped_black": "clipped at black", "clipped_white": "clipped at white",
          "iso": "ISO", "exposure_time_s": "exposure time (s)", "f_number": "F-number",
          "focal_length_mm": "focal length (mm)", "classes": "objects per class",
          "box_size": "box size sqrt(area) / image"}


def title(ax, key: str, panel: Mapping[str, Any]) -> None:
    d = panel.get("distance")
    ax.set_title(f"{TITLES[key]}\nd = {'n/a' if d is None else f'{d:.4g}'}", fontsize=9)


def plot_noise(ax, panel: Mapping[str, Any]) -> None:
    cmap = __import__("matplotlib").colormaps["viridis"]
    isos = sorted(set(panel["data"]["a"]) | set(panel["data"]["b"]), key=float)
    for i, iso in enumerate(isos):
        colour = cmap(i / max(len(isos) - 1, 1))
        for side, style in (("a", "-"), ("b", "--")):
            curve = panel["data"][side].get(iso, {}).get("G")
            if curve is None:
                continue
            x = np.geomspace(max(curve["x_range"][0], 1e-4), max(curve["x_range"][1], 2e-4), 48)
            ax.plot(x, np.sqrt(curve["S"] * x + curve["O"] + curve.get("P", 0.0) * x * x), style,
                    color=colour,
                    label=f"ISO {iso}" if side == "a" else None, lw=1.2)
            pts = curve["points"]
            ax.plot(pts["x"], np.sqrt(pts["variance"]), "o" if side == "a" else "x",
                    color=colour, ms=2, alpha=0.5)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("x (fraction of white)", fontsize=8)
    if isos:
        ax.legend(fontsize=6)


def plot_levels(ax, panel: Mapping[str, Any]) -> None:
    centres = panel["data"]["bin_centres"]
    for c, letter in enumerate("RGB"):
        ax.plot(centres, panel["data"]["a"][c], "-", color=COLOURS[letter], lw=1.2)
        ax.plot(centres, panel["data"]["b"][c], "--", color=COLOURS[letter], lw=1.2)
    ax.set_yscale("log")
    ax.set_xlabel("x", fontsize=8)


def plot_clipping(ax, panels: Mapping[str, Any]) -> None:
    keys = ("clipped_black", "clipped_white")
    means = [[float(np.mean(panels[k]["data"][s])) if panels[k]["data"][s] else 0.0
              for k in keys] for s in ("a", "b")]
    pos = np.arange(2)
    ax.bar(pos - 0.2, means[0], 0.4, label="A", color="0.3")
    ax.bar(pos + 0.2, means[1], 0.4, label="B", color="0.7", hatch="//")
    ax.set_xticks(pos, ["black", "white"])
    ax.legend(fontsize=6)
    d = [panels[k]["distance"] for k in keys]
    ax.set_title("mean clipped fraction\nd = " + " / ".join("n/a" if v is None else f"{v:.3g}"
                                                          for v in d), fontsize=9)


def plot_hist(ax, panel: Mapping[str, Any], *, log2_axis: bool = True) -> None:
    a, b = panel["data"]["a"], panel["data"]["b"]
    values = list(a) + list(b)
    if not values:
        ax.text(0.5, 0.5, panel.get("note", "no data"), ha="center", va="center", fontsize=7,
                transform=ax.transAxes)
        return
    lo, hi = min(values), max(values)
    edges = np.linspace(lo - 0.25, hi + 0.25, 21)
    ax.hist(a, bins=edges, density=True, histtype="stepfilled", alpha=0.5, color="0.3", label="A")
    ax.hist(b, bins=edges, density=True, histtype="step", lw=1.5, ls="--", color="k", label="B")
    if log2_axis:
        ticks = np.unique(np.round(np.linspace(lo, hi, 4), 1))
        ax.set_xticks(ticks, [f"{2 ** t:.3g}" for t in ticks], fontsize=7)


def plot_classes(ax, panel: Mapping[str, Any]) -> None:
    a, b = panel["data"]["a"], panel["data"]["b"]
    names = sorted(set(a) | set(b))
    pos = np.arange(len(names))
    ax.bar(pos - 0.2, [a.get(n, 0) for n in names], 0.4, color="0.3", label="A")
    ax.bar(pos + 0.2, [b.get(n, 0) for n in names], 0.4, color="0.7", hatch="//", label="B")
    ax.set_xticks(pos, names, fontsize=7)
    if not names:
        ax.text(0.5, 0.5, panel.get("note", "no labels"), ha="center", va="center", fontsize=7,
                transform=ax.transAxes)


def plot_report(result: Mapping[str, Any], path: str | os.PathLike, dpi: int = 72) -> Path:
    """Draw the comparison (``compare.json``'s content) into one PNG; returns its path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from rawsight_format.atomic import atomic_write_bytes

    panels = result["panels"]
    fig, axes = plt.subplots(2, 5, figsize=(17, 6.4))
    plot_noise(axes[0, 0], panels["noise"])
    title(axes[0, 0], "noise", panels["noise"])
    plot_levels(axes[0, 1], panels["levels"])
    title(axes[0, 1], "levels", panels["levels"])
    plot_clipping(axes[0, 2], panels)
    plot_classes(axes[0, 3], panels["classes"])
    title(axes[0, 3], "classes", panels["classes"])
    plot_hist(axes[0, 4], panels["box_size"])
    title(axes[0, 4], "box_size", panels["box_size"])
    for ax, key in zip(axes[1, :4], ("iso", "exposure_time_s", "f_number", "focal_length_mm")):
        plot_hist(ax, panels[key])
        title(ax, key, panels[key])
    summary = axes[1, 4]
    summary.axis("off")
    lines = [f"A: {result['a']['source']} ({result['a']['images']} images)",
             f"B: {result['b']['source']} ({result['b']['images']} images)",
             "A solid / dark, B dashed / light", ""]
    lines += [f"{k}: {'n/a' if v is None else f'{v:.4g}'}" for k, v in result["distances"].items()]
    summary.text(0.0, 1.0, "\n".join(lines), va="top", fontsize=8, family="monospace",
                 transform=summary.transAxes, wrap=True)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())
