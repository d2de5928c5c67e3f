"""``synth generate``: a canonical raw dataset (DNG + labels) from sampled street scenes."""

from __future__ import annotations

import argparse
import sys

from ..errors import InputError


def add_common_arguments(p: argparse.ArgumentParser) -> None:
    """Options shared by ``synth generate`` and ``synth sweep``."""
    p.add_argument("--out", required=True, help="output dataset folder")
    p.add_argument("--config", default=None,
                   help="scene config YAML (default: scenes/street-library.yaml when the "
                        "asset library is installed, else scenes/street.yaml, procedural); its "
                        "top-level 'exposure' section chooses auto / fixed / sampled exposure")
    p.add_argument("--sensor", default="nikon-d3200",
                   help="sensor profile name in scenes/sensors/ or a profile .yaml path "
                        "(default: nikon-d3200)")
    p.add_argument("--width", type=int, default=600, help="image width in pixels (even; default 600)")
    p.add_argument("--height", type=int, default=400, help="image height in pixels (even; default 400)")
    p.add_argument("--spp", type=int, default=64, help="samples per pixel (default 64)")
    p.add_argument("--seed", type=int, default=0, help="dataset seed (default 0)")
    p.add_argument("--photosites-averaged", default="area",
                   metavar="area|single|N|R,G,B|pascalraw",
                   help="photosites each output site is the mean of: 'area' (default) the "
                        "same-colour photosites of its footprint on the sensor (profile "
                        "resolution / output size, as PASCAL RAW's down-sampling); 'single' one "
                        "photosite (a full-resolution crop's noise); N or R,G,B given counts; "
                        "'pascalraw' = 25,50,25")
    p.add_argument("--no-rgb", action="store_true", help="do not write the rgb/ID.png rendition")
    p.add_argument("--workers", type=int, default=1, help="worker processes (default 1)")
    p.add_argument("--ray", default=None, metavar="auto|ADDRESS",
                   help="run the items as Ray tasks: 'auto' joins or starts a local cluster, "
                        "else a cluster address (needs: pip install 'rawsight[distributed]')")
    p.add_argument("--force", action="store_true",
                   help="replace a dataset in --out that was made with another config")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def config_from_args(args: argparse.Namespace) -> str:
    """``--config``, or the default scene config (the library's when it is installed,
    else the procedural one), saying in one line (stderr) which it chose."""
    if args.config is not None:
        return args.config
    from ..library.scenes import default_config_note, default_scene_config, shown_path

    path, library = default_scene_config()
    print(default_config_note(path, library), file=sys.stderr)
    return shown_path(path)


def build_job_from_args(args: argparse.Namespace):
    from ..dataset.item import build_job

    return build_job(sensor=args.sensor, config_path=config_from_args(args), width=args.width,
                     height=args.height, spp=args.spp, seed=args.seed,
                     photosites_averaged=args.photosites_averaged, rgb=not args.no_rgb,
                     captures_per_scene=getattr(args, "captures_per_scene", 1),
                     scene_sensor=getattr(args, "scene_sensor", None))


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "generate",
        help="make a canonical raw dataset (DNG + RGB + VOC + COCO) of N street scenes",
        description="Sample N street scenes, choose each exposure, render with Mitsuba 3, "
                    "apply the physical sensor model and write a canonical dataset "
                    "(docs/dataset-format.md). Rerun to resume after an interruption.",
    )
    p.add_argument("--n", type=int, required=True, help="number of scenes (renders)")
    p.add_argument("--captures-per-scene", type=int, default=1, metavar="K",
                   help="raw captures per render, each with its own exposure decision; ids "
                        "SCENE_cJ when K > 1 (default 1: one item per scene, ids SCENE)")
    p.add_argument("--scenes", default=None, metavar="FILE|split:NAME",
                   help="render only these of the --n scenes, each from the seed it has in the "
                        "full dataset: a file of scene or capture ids, one a line (e.g. "
                        "datasets/bench/splits/test.txt), or split:NAME (the scenes of split "
                        "NAME of the full dataset, train or test); the subset keeps the full "
                        "dataset's splits")
    p.add_argument("--scene-sensor", default=None, metavar="PROFILE",
                   help="sample the scenes for this profile's sensor (as a dataset made with "
                        "--sensor PROFILE samples them) and capture them with --sensor at the "
                        "same field of view (focal length scaled by the ratio of the sensor "
                        "widths); default: the scenes are sampled for --sensor")
    add_common_arguments(p)
    p.set_defaults(func=run)


def dataset_asset_line(job, out) -> str:
    """One line: which assets the dataset's scenes use (procedural, or the library and
    where its credits are)."""
    if job.library is None:
        return "assets: procedural only (the scene config has no assets section)"
    from pathlib import Path

    from ..library.credits import CREDITS_NAME

    return (f"assets: library {job.library.manifest.package.name} "
            f"{job.library.manifest.package.version} mixed with procedural ones "
            f"(assets.library_share); credits in {Path(out) / CREDITS_NAME}")


def run(args: argparse.Namespace) -> int:
    from ..dataset.folder_guard import guarded_generate

    if args.n is None or args.n < 1:
        raise InputError(f"--n must be a positive integer, got {args.n}")
    job = build_job_from_args(args)
    scenes = None
    if args.scenes is not None:
        from ..dataset.subset import scene_subset

        scenes = scene_subset(args.scenes, args.n, job.captures_per_scene, job.seed)
    report = guarded_generate(job, args.out, args.n, workers=args.workers, ray_address=args.ray,
                              force=args.force, progress=not args.quiet, scenes=scenes)
    made, kept, failed = report["made"], report["kept"], report["failed"]
    print(f"synth generate: {args.out}: {len(made)} made, {len(kept)} kept, {len(failed)} failed")
    print(f"  {dataset_asset_line(job, args.out)}")
    if failed:
        for iid, why in failed.items():
            print(f"  {iid}: {why}", file=sys.stderr)
        print("rerun the same command to retry the failed items", file=sys.stderr)
        return 1
    m = report["manifest"]
    print(f"  {m['count']} images, {m['counts']['objects']} objects "
          f"({', '.join(f'{k} {v}' for k, v in m['counts']['per_category'].items())}); "
          f"splits train {m['counts']['splits']['train']} / test {m['counts']['splits']['test']}")
    print(f"  dataset digest (sha256, synth verify): {m['digests']['dataset']}")
    return 0
