"""``synth verify``: are two builds (or a build and a digest) the same bytes?"""

from __future__ import annotations

import argparse


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "verify",
        help="check a dataset against its manifest's digests, another build or a digest",
        description="Recompute the SHA-256 of every file manifest.json covers and compare it "
                    "with the digests the manifest recorded, with another dataset folder "
                    "(which items differ: max DN and sites for raw files, which files for the "
                    "rest) and / or with a dataset digest. Exit code 0: the same; 1: differs.",
    )
    p.add_argument("a", help="dataset folder (manifest.json)")
    p.add_argument("b", nargs="?", default=None, help="another build of the same dataset")
    p.add_argument("--digest", default=None, metavar="HEX",
                   help="the dataset digest A should have (e.g. from datasets/README.md)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..analysis.verify import verify

    report = verify(args.a, args.b, args.digest)
    for line in report.lines:
        print(line)
    return 0 if report.same else 1
