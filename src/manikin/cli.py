"""The ``manikin`` command. Each sub-command lives in ``manikin._cli.<name>``."""

from __future__ import annotations

import argparse
import importlib
import sys

from .errors import ManikinError

# sub-command modules, in the order ``manikin --help`` lists them
COMMANDS = ("info", "positions", "convert", "retarget", "study", "studio", "batch")


def build_parser() -> argparse.ArgumentParser:
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="manikin", description="Human body kinematics: inspect, convert, pose and animate."
    )
    parser.add_argument("--version", action="version", version=f"manikin {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"._cli.{name}", __package__)
        except ModuleNotFoundError as exc:
            if exc.name == f"{__package__}._cli.{name}":
                continue  # command not built yet
            raise
        module.add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except BrokenPipeError:  # `manikin positions ... | head`: the reader left, not an error
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (ManikinError, OSError) as exc:  # a user's mistake: one clear line, no traceback
        print(f"manikin {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
