"""``synth assets``: the asset library (Sweet Home 3D models from a pinned Debian package).

``synth assets install`` fetches the package with apt, checks its hash and caches the
manifest's models (:mod:`synth.library.install`); ``synth assets status`` says what is
installed. The library folder is ``--dir``, else ``$RAWSIGHT_ASSETS_DIR``, else
``~/.cache/rawsight/assets``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..library.cache import library_dir, library_status
from ..library.install import install
from ..library.manifest import load_manifest


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "assets",
        help="install or inspect the asset library (Sweet Home 3D models, Debian package)",
        description="The asset library: CC-BY / CC0 car, person, bicycle and street models "
                    "from Debian's sweethome3d-furniture, pinned and hash-checked.",
    )
    actions = p.add_subparsers(dest="action", metavar="ACTION")
    actions.required = True
    inst = actions.add_parser("install", help="fetch the pinned package, cache its models")
    inst.add_argument("--deb", type=Path, default=None,
                      help="use this .deb instead of downloading it with apt-get")
    inst.add_argument("--force", action="store_true", help="rebuild even when current")
    stat = actions.add_parser("status", help="say what is installed")
    for q in (inst, stat):
        q.add_argument("--dir", default=None, help="library folder (default: "
                       "$RAWSIGHT_ASSETS_DIR, else ~/.cache/rawsight/assets)")
        q.add_argument("--manifest", default=None,
                       help="asset manifest (default scenes/assets/sweethome3d.yaml)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    manifest = load_manifest(args.manifest)
    root = library_dir(args.dir)
    if args.action == "status":
        print(describe(library_status(root, manifest), manifest))
        return 0
    result = install(manifest, root, deb=args.deb, force=args.force)
    word = "up to date" if result["status"] == "current" else "installed"
    print(f"asset library {word}: {result['assets']} assets of {manifest.package.name} "
          f"{manifest.package.version} in {root} ({result['seconds']:.1f} s)")
    return 0


def describe(status: dict, manifest) -> str:
    """One line: which assets scenes can use (for ``synth assets status`` and the doctor)."""
    if not status["installed"]:
        return (f"procedural only (no asset library in {status['dir']}; "
                "'synth assets install' adds it)")
    counts = ", ".join(f"{n} {c}" for c, n in sorted(status["counts"].items()))
    stale = "" if status["current"] else " (not current: run 'synth assets install')"
    return f"library {status['package']} in {status['dir']}: {counts}{stale}"
