"""``detector``: the command line of rawsight's detector package.

Each subcommand lives in its own module under ``detector.commands`` exposing
``register(subparsers)``, which adds its parser and sets ``func(args) -> int``.
The CLI is a thin layer: it parses, validates, calls library code, and turns
:class:`detector.errors.InputError` (and other bad-input errors) into one sentence
on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .errors import InputError

# Subcommand modules, in the order ``--help`` lists them.
COMMAND_MODULES = (
    "detector.commands.inspect",
    "detector.commands.prepare",
    "detector.commands.stats",
    "detector.commands.train",
    "detector.commands.evaluate",
    "detector.commands.predict",
    "detector.commands.export",
    "detector.commands.experiment",
    "detector.commands.view",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="detector",
        description="rawsight detector: raw-image object detection with camera parameters.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except InputError as exc:
        print(f"detector {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"detector {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
