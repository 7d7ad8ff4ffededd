"""Exceptions raised by manikin; every one is a ``ManikinError``."""

from __future__ import annotations

from collections.abc import Iterable


class ManikinError(Exception):
    """Base class of every error manikin raises on purpose."""


class ShapeError(ManikinError, ValueError):
    """An array argument has the wrong shape, dtype or non-finite values."""


class SkeletonError(ManikinError, ValueError):
    """A skeleton description is invalid (cycle, unknown parent, duplicate name, bad limit...)."""


class UnknownJointError(ManikinError, KeyError):
    """A joint name that the skeleton does not have; the message lists close and valid names."""

    def __init__(self, name: str, valid: Iterable[str], what: str = "joint"):
        import difflib

        valid = list(valid)
        close = difflib.get_close_matches(name, valid, n=3)
        hint = f" Did you mean {', '.join(map(repr, close))}?" if close else ""
        shown = ", ".join(valid[:40]) + (" ..." if len(valid) > 40 else "")
        self.name = name
        self.valid = valid
        super().__init__(f"unknown {what} {name!r}.{hint} Valid names: {shown}")

    def __str__(self) -> str:  # KeyError would repr() the message
        return self.args[0]


class KeyframeError(ManikinError, ValueError):
    """Keyframes that cannot be interpolated: times not strictly increasing, NaN keys, ..."""


class ParseError(ManikinError, ValueError):
    """A file could not be read; names the file and, where known, the line (1-based)."""

    def __init__(self, message: str, path: str | None = None, line: int | None = None):
        self.path = path
        self.line = line
        self.message = message
        where = ""
        if path is not None:
            where = f"{path}:{line}: " if line is not None else f"{path}: "
        elif line is not None:
            where = f"line {line}: "
        super().__init__(where + message)


class ManikinWarning(UserWarning):
    """Something manikin read and skipped or repaired (e.g. a ``USE`` of an undefined name in an
    H-Anim file's geometry); the message names the file and line."""
