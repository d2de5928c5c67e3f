"""Regenerate docs/textured-intersection.png: a textured scene of scenes/street-library.yaml
with a cross street close ahead (``intersection_probability`` 1, distance 12-16 m), to check
by eye that the cross street has asphalt and the sidewalks stop at it.

The committed picture is two renders side by side: left the same command run on the code
before the fix (``--out before.png`` on that checkout), right this code; ``--before PNG``
puts such a render to the left. Small (default 300 x 200, 16 spp) to keep the CPU low.

    PYTHONPATH=. python benchmarks/preview_textured_intersection.py [--seed 3] [--before PNG] [--out PNG]
"""

from __future__ import annotations

import argparse
import copy
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def intersection_config() -> dict:
    """scenes/street-library.yaml with a cross street 12-16 m ahead in every scene."""
    from synth.scene import load_scene_config

    cfg = copy.deepcopy(load_scene_config(ROOT / "scenes" / "street-library.yaml"))
    cfg["context"]["intersection_probability"] = 1.0
    cfg["context"]["cross_street_distance_m"] = [12.0, 16.0]
    return cfg


def render(seed: int, width: int, height: int, spp: int) -> np.ndarray:
    """The tone-mapped preview (H x W x 3 uint8) of the scene of ``seed``."""
    from synth.library.scenes import scene_library
    from synth.render.io import tonemap_preview
    from synth.render.renderer import Renderer
    from synth.scene import sample_scene

    cfg = intersection_config()
    scene = sample_scene(cfg, np.random.default_rng(seed), seed=seed,
                         library=scene_library(cfg, "scenes/street-library.yaml"))
    t0 = time.perf_counter()
    res = Renderer.from_config(cfg).render(scene, width=width, height=height, spp=spp, seed=seed)
    print(f"seed {seed}: cross street {scene.street.layout['cross_street']}, "
          f"{time.perf_counter() - t0:.1f} s", flush=True)
    return tonemap_preview(res.radiance)


def main() -> int:
    from PIL import Image

    from rawsight_format.atomic import atomic_path

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=3)
    p.add_argument("--width", type=int, default=300)
    p.add_argument("--height", type=int, default=200)
    p.add_argument("--spp", type=int, default=16)
    p.add_argument("--before", type=Path, default=None,
                   help="a render of the old code to put on the left")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "textured-intersection.png")
    args = p.parse_args()
    img = render(args.seed, args.width, args.height, args.spp)
    if args.before is not None:
        before = np.asarray(Image.open(args.before).convert("RGB"))
        gap = np.full((args.height, 4, 3), 255, np.uint8)
        img = np.concatenate([before, gap, img], axis=1)
    with atomic_path(args.out) as tmp:
        Image.fromarray(img).save(tmp, format="PNG", optimize=True)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
