"""Lazy package attributes: a package names what it exports and which module defines it, and
that module is imported on first use (so ``import manikin`` and its packages stay light)."""

from __future__ import annotations

import importlib
import sys


def lazy_getattr(package: str, exports: dict[str, str], submodules=()):
    """The module ``__getattr__`` of ``package``: ``exports`` maps a public name to the module
    (relative to ``package``) that defines it; ``submodules`` are names imported as modules.
    A value once looked up is kept in the package's globals, so each is imported once."""

    def __getattr__(name: str):
        if name in exports:
            value = getattr(importlib.import_module(f".{exports[name]}", package), name)
        elif name in submodules:
            value = importlib.import_module(f".{name}", package)
        else:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        setattr(sys.modules[package], name, value)
        return value

    return __getattr__
