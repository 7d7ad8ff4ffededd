"""``--show-map`` of ``manikin retarget`` and ``manikin batch fit``: one table format."""

from __future__ import annotations


def format_map(rig_map, target_label: str, rows, clips: str = "") -> str:
    """The joint map as printed: a header (rig family, how mapped, target; ``clips`` it applies
    to), one line per role ``role  capture joint  ->  target joint``, then the mapping's notes.

    rig_map: the capture's ``manikin.retarget.RigMap``; rows: ``[(role, capture, target)]``.
    """
    head = f"capture: {rig_map.family} ({rig_map.method} map); target: {target_label}"
    lines = [head + (f"; clips: {clips}" if clips else "")]
    w = max((len(r[1]) for r in rows), default=0)
    lines += [f"  {role:<12} {cap:<{w}}  ->  {tgt}" for role, cap, tgt in rows]
    lines += [f"  note: {note}" for note in rig_map.notes]
    return "\n".join(lines)
