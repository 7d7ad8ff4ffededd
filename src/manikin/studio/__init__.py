"""``manikin studio``: pose and animate figures together in the browser (built on viser).

``Studio`` is the server (``app.py``), ``StudioState`` the authoritative scene (``state.py``).
Importing this package does not import viser; ``Studio.start()`` does.
"""

from __future__ import annotations

import importlib

_EXPORTS = {
    "Studio": "app",
    "StudioConfigError": "figures",
    "default_family": "figures",
    "load_file_figure": "figures",
    "StudioState": "state",
    "Figure": "state",
    "StudioError": "state",
    "save_project": "persistence",
    "load_project": "persistence",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(importlib.import_module(f".{_EXPORTS[name]}", __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'manikin.studio' has no attribute {name!r}")
