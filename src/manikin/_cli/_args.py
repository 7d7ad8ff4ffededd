"""Argument types shared by the sub-commands: a bad value is a usage error (argparse, exit 2)."""

from __future__ import annotations

import argparse
import math

#: bounds of --scale (a length factor) and --fps (frames per second)
SCALE_RANGE = (1e-6, 1e6)
FPS_RANGE = (1e-3, 10_000.0)


def bounded(lo: float, hi: float):
    """An argparse type: a finite number ``lo <= v <= hi``."""

    def convert(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not (math.isfinite(v) and lo <= v <= hi):
            raise argparse.ArgumentTypeError(f"expected a number from {lo:g} to {hi:g}, got "
                                             f"{text!r}")
        return v

    convert.__name__ = "number"
    return convert


scale = bounded(*SCALE_RANGE)
fps = bounded(*FPS_RANGE)


def positive(text: str) -> float:
    """A finite number > 0."""
    try:
        v = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
    if not (v > 0 and math.isfinite(v)):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return v


def count(text: str) -> int:
    """A whole number >= 0."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected 0 or more, got {text!r}")
    return v


def port(text: str) -> int:
    """A TCP port 0..65535 (0: any free port)."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a port number, got {text!r}") from None
    if not 0 <= v <= 65535:
        raise argparse.ArgumentTypeError(f"expected a port from 0 to 65535, got {text!r}")
    return v


def check_output(src, out, input_text: str) -> None:
    """Refuse, before any work, an output that is a folder, has no writable extension, lies in
    a missing folder, or is the input itself (also through links, ./, ../)."""
    from ..errors import ManikinError
    from ..io.formats import WRITE_FORMATS

    if out.is_dir():
        raise ManikinError(f"{out}: is a folder; give a file name such as {out / 'clip.bvh'}")
    if out.suffix.lower() not in WRITE_FORMATS:
        raise ManikinError(f"{out}: cannot write {out.suffix or 'files without an extension'!r};"
                           f" writable: {', '.join(WRITE_FORMATS)}")
    if not out.parent.is_dir():
        raise ManikinError(f"{out}: the folder {out.parent} does not exist")
    if src.exists() and out.exists() and src.samefile(out):
        raise ManikinError(f"{out}: the output is the input file {input_text}; write to "
                           f"another file (nothing was written)")
