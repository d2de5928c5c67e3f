"""``synth``: the command line of rawsight's synthetic raw-data generator.

Each subcommand lives in its own module under ``synth.commands`` exposing
``register(subparsers)``, which adds its parser and sets ``func(args) -> int``.
:class:`synth.errors.InputError` becomes one sentence on stderr and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .errors import InputError

# Subcommand modules, in the order ``--help`` lists them.
COMMAND_MODULES = (
    "synth.commands.doctor",
    "synth.commands.render",
    "synth.commands.generate",
    "synth.commands.sweep",
    "synth.commands.flatfield",
    "synth.commands.calibrate",
    "synth.commands.compare",
    "synth.commands.assets",
    "synth.commands.verify",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="synth",
        description="rawsight synth: synthetic raw Bayer data from Mitsuba 3 street scenes.",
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
        print(f"synth {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"synth {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
