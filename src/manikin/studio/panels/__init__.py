"""The side panel of one client (built with ``client.gui``, so every user has their own).

Above the tabs: undo / redo (naming the step) and the figure and joint pickers. Then one tab
per task, each in its own module: *Pose* (``pose.py``: mode, the selected joint's name, kind and
one slider per DOF, reset; ``ik.py``: IK drag settings: method, precision, sensitivity, base,
pins, the last solve), *Animate* (``animate.py``: the timeline: keys, interpolation, play, loop,
scrub; a loaded clip's frame), *Figures* (``figures.py``: pose library, avatar claims), *Files*
(``files.py``: export / import, retarget onto a figure, project save), *View* and *Help*
(``view.py``: framing, display, units, limits, the 3D menu; ``help.py``'s text). The 3D menu
(``menu.py``) offers the mode, solver and actions again in 3D. ``session.ClientSession``
combines them.

Every widget only sends commands to the ``StudioState``; what it shows comes back from the state
(``refresh``), so the sliders always show the values the server kept after the limits.
"""

from __future__ import annotations

from .pose import MODE_HELP, MODES
from .session import ClientSession

__all__ = ["MODES", "MODE_HELP", "ClientSession"]
