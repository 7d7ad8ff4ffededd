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
    parser.add_argument("--debug", action="store_true",
                        help="print the traceback of an unexpected error (anywhere on the line)")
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
    """Run one command. Usage errors (bad arguments) exit 2 with argparse's message; any other
    failure prints one line ``manikin <command>: error: ...`` and exits 1 (``--debug``, given
    anywhere on the line, prints the traceback instead)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    debug = "--debug" in argv
    argv = [a for a in argv if a != "--debug"]
    command = next((a for a in argv if a in COMMANDS), None)
    _one_line_warnings(lambda: command)
    try:
        parser = build_parser()
        args = parser.parse_args(argv)
        if not getattr(args, "func", None):
            parser.print_help()
            return 2
        command = args.command
        return int(args.func(args) or 0)
    except BrokenPipeError:  # `manikin positions ... | head`: the reader left, not an error
        import os

        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except KeyboardInterrupt:
        return 130
    except SystemExit:
        raise
    except Exception as exc:  # noqa: BLE001 - the last line of defence: one line, no traceback
        if debug:
            import traceback

            traceback.print_exc()
        expected = isinstance(exc, (ManikinError, OSError))  # a user's mistake
        what = str(exc) if expected else f"{type(exc).__name__}: {exc}"
        if not expected and not debug:
            what += " (an unexpected failure: rerun with --debug for the traceback)"
        prefix = f"manikin {command}" if command else "manikin"
        print(f"{prefix}: error: {' '.join(what.split())}", file=sys.stderr)
        return 1


def _one_line_warnings(command) -> None:
    """Show a ``ManikinWarning`` (something a reader skipped) as ``manikin <cmd>: warning: ...``
    instead of Python's two-line format; other warnings as Python shows them."""
    import warnings

    from .errors import ManikinWarning

    default = warnings.showwarning
    default = getattr(default, "python_default", default)  # installed once, not stacked

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, ManikinWarning):
            prefix = f"manikin {command()}" if command() else "manikin"
            print(f"{prefix}: warning: {message}", file=sys.stderr)
        else:
            default(message, category, filename, lineno, file, line)

    show.python_default = default
    warnings.showwarning = show


if __name__ == "__main__":
    sys.exit(main())
