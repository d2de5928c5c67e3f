"""Regenerate docs/street-clouds-slopes.png: the same seeds of scenes/street-library.yaml
with the sky clear and the street flat (top row) and with clouds and a slope (bottom row).

The clouds and the grade are the sampler's last draws, so the two rows hold the same
street, objects, lighting and camera; the bottom row forces both on (``probability`` 1)
and alternates the grade's sign (uphill, downhill) across the columns. Renders are small
(default 300 x 200, 16 spp, denoised) to keep the CPU low.

    PYTHONPATH=. python benchmarks/preview_clouds_slopes.py [--seeds 1,4] [--out PNG]
"""

from __future__ import annotations

import argparse
import copy
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def configs(grade: float) -> tuple[dict, dict]:
    """``(plain, with clouds and a slope of ``grade``)`` from scenes/street-library.yaml."""
    from synth.scene import load_scene_config

    base = load_scene_config(ROOT / "scenes" / "street-library.yaml")
    plain = copy.deepcopy(base)
    plain["context"].pop("clouds", None)
    plain["context"].pop("slope", None)
    both = copy.deepcopy(plain)
    both["context"]["clouds"] = {"probability": 1.0, "cover": [0.35, 0.55]}
    both["context"]["slope"] = {"probability": 1.0, "grade": [grade, grade]}
    return plain, both


def render_row(seeds, width: int, height: int, spp: int, sloped: bool) -> list[np.ndarray]:
    from synth.library.scenes import scene_library
    from synth.render.io import tonemap_preview
    from synth.render.renderer import Renderer
    from synth.scene import sample_scene

    out, renderer = [], None
    for k, seed in enumerate(seeds):
        plain, both = configs(0.07 if k % 2 == 0 else -0.07)
        cfg = both if sloped else plain
        scene = sample_scene(cfg, np.random.default_rng(seed), seed=seed,
                             library=scene_library(cfg, "scenes/street-library.yaml"))
        renderer = renderer or Renderer.from_config(cfg)
        t0 = time.perf_counter()
        res = renderer.render(scene, width=width, height=height, spp=spp, seed=seed)
        grade = scene.street.layout.get("grade", 0.0)
        print(f"seed {seed} {'clouds + slope' if sloped else 'plain'}: {scene.lighting.kind}, "
              f"grade {grade:+.3f}, clouds {scene.lighting.clouds}, "
              f"{time.perf_counter() - t0:.1f} s", flush=True)
        out.append(tonemap_preview(res.radiance))
    return out


def main() -> int:
    from PIL import Image

    from rawsight_format.atomic import atomic_path

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seeds", default="1,4")
    p.add_argument("--width", type=int, default=300)
    p.add_argument("--height", type=int, default=200)
    p.add_argument("--spp", type=int, default=16)
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "street-clouds-slopes.png")
    args = p.parse_args()
    seeds = [int(s) for s in args.seeds.split(",")]
    rows = [render_row(seeds, args.width, args.height, args.spp, sloped)
            for sloped in (False, True)]
    gap = 4
    grid = np.full((2 * args.height + gap, len(seeds) * (args.width + gap) - gap, 3), 255,
                   np.uint8)
    for r, row in enumerate(rows):
        for c, img in enumerate(row):
            y, x = r * (args.height + gap), c * (args.width + gap)
            grid[y:y + args.height, x:x + args.width] = img
    with atomic_path(args.out) as tmp:
        Image.fromarray(grid).save(tmp, format="PNG", optimize=True)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
