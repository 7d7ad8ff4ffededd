"""``manikin studio``: pose and animate figures together in the browser (built on viser).

``Studio`` is the server (``app.py``), ``StudioState`` the authoritative scene (``state.py``).
Importing this package does not import viser; ``Studio.start()`` does.
"""

from __future__ import annotations

from .._lazy import lazy_getattr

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
__getattr__ = lazy_getattr(__name__, _EXPORTS)
