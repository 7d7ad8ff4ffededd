"""The text of the studio's *Help* tab: the tabs, the modes, the hotkeys and the mouse."""

from __future__ import annotations

#: what each tab holds, in the panel's order
TABS_HELP = (
    ("Pose", "the mode, the selected joint's sliders (type a value and press Enter), reset, "
             "and in *IK drag* mode the solver, precision, chain base and pins"),
    ("Animate", "the timeline: time, the chart of the selected joint's angles over time, "
                "*Play* / *Pause* of the selected figure, *Set key*, a *Key* picked, moved "
                "(*Key time*, *Move key*) or deleted, interpolation, length, loop, *Onion "
                "skins*, *Play all* / *Pause all*; a loaded clip's frame"),
    ("Figures", "the pose library (save, apply, mirror) and avatar claims"),
    ("Files", "export the selected figure, import a file, retarget a capture onto a figure, "
              "save the project"),
    ("View", "frame selected / all, *Display* (body, skeleton or both; yours only), units, "
             "joint limits, the 3D menu"),
)

#: mouse gestures in the 3D view
MOUSE_HELP = (
    ("click a joint", "select it (the label names it and its neighbours)"),
    ("drag a ring", "turn that DOF within its limits (*rings* mode)"),
    ("drag a joint", "its parent turns so the bone follows (*free rotate* mode)"),
    ("drag the arrows", "move the IK target; the chain, drawn in orange, follows (*IK drag*)"),
    ("left drag on empty space", "orbit the camera"),
    ("right drag / Shift+drag", "pan"),
    ("wheel", "zoom"),
)


def hotkey_text(key: str, modifier: str | None) -> str:
    """``("Z", "cmd/ctrl+shift")`` -> ``"Ctrl+Shift+Z"`` (as the help tab shows it)."""
    parts = [] if not modifier else [
        {"cmd/ctrl": "Ctrl", "shift": "Shift", "alt": "Alt"}.get(m, m.capitalize())
        for m in modifier.split("+")]
    return "+".join(parts + [key.capitalize() if len(key) > 1 else key.upper()])


def help_markdown(modes: dict[str, str], hotkeys) -> str:
    """The help tab's markdown: ``modes`` name -> what it does, ``hotkeys`` (keys, action)."""
    lines = ["**Tabs**", ""]
    lines += [f"- **{name}**: {text}" for name, text in TABS_HELP]
    lines += ["", "**Modes**", ""]
    lines += [f"- **{name}**: {text}" for name, text in modes.items()]
    lines += ["", "**Hotkeys** (click the 3D view first; the command palette lists them too)",
              "", "| keys | does |", "|---|---|"]
    lines += [f"| {keys} | {what} |" for keys, what in hotkeys]
    lines += ["", "**Mouse**", "", "| gesture | does |", "|---|---|"]
    lines += [f"| {gesture} | {what} |" for gesture, what in MOUSE_HELP]
    lines += ["", "Undo and redo are per user: another user's edit is never undone by yours."]
    return "\n".join(lines)
