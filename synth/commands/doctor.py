"""``synth doctor``: versions, the Mitsuba variant that will run and why, CPU threads,
which assets scenes can use."""

from __future__ import annotations

import argparse
import importlib
import os
import platform

from ..render.variant import choose_variant

PACKAGES = ("torch", "torchvision", "mitsuba", "drjit", "rawpy", "numpy")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "doctor",
        help="report versions, the Mitsuba variant that will be used and why, CPU threads",
        description="Check the installation: package versions, Mitsuba variant, CPU threads.",
    )
    p.add_argument("--no-import", action="store_true",
                   help="do not import Mitsuba to check the chosen variant starts")
    p.set_defaults(func=run)


def package_version(name: str) -> str:
    try:
        mod = importlib.import_module(name)
    except Exception as exc:  # report any import failure, never crash the doctor
        return f"not importable ({type(exc).__name__}: {exc})"
    return str(getattr(mod, "__version__", "unknown"))


def run(args: argparse.Namespace) -> int:
    print("rawsight doctor")
    print(f"  python       {platform.python_version()} ({platform.machine()})")
    for name in PACKAGES:
        if name == "mitsuba":
            continue
        print(f"  {name:<12} {package_version(name)}")
    choice = choose_variant()
    mitsuba_line = "not checked"
    if not args.no_import:
        from ..render.variant import load_mitsuba

        try:
            mi, choice = load_mitsuba(choice)
            mitsuba_line = mi.__version__
        except Exception as exc:  # a broken install is what the doctor reports
            mitsuba_line = f"not importable ({type(exc).__name__}: {exc})"
    print(f"  {'mitsuba':<12} {mitsuba_line}")
    print(f"  variant      {choice.variant}: {choice.reason}")
    if choice.llvm_path:
        print(f"  libLLVM      {choice.llvm_path}")
    threads = os.cpu_count() or 1
    try:
        threads = len(os.sched_getaffinity(0))
    except AttributeError:
        pass
    print(f"  cpu threads  {threads}")
    print(f"  assets       {asset_line()}")
    print(f"  scenes       {default_scenes_line()}")
    return 0


def default_scenes_line() -> str:
    """Which scene config ``synth generate`` / ``render`` use without ``--config``."""
    from ..library.scenes import default_scene_config, shown_path

    path, library = default_scene_config()
    what = "library models mixed in" if library else "procedural: no current asset library"
    return f"{shown_path(path)} without --config ({what})"


def asset_line() -> str:
    """Which assets scenes can use: the library (how many per class) or procedural only."""
    from ..library.cache import library_dir, library_status
    from ..library.manifest import load_manifest
    from .assets import describe

    try:
        manifest = load_manifest()
        return describe(library_status(library_dir(), manifest), manifest)
    except Exception as exc:  # a broken library is what the doctor reports
        return f"procedural only (asset library unreadable: {type(exc).__name__}: {exc})"
