"""``manikin retarget IN OUT``: retarget a capture onto a humanoid figure, a robot or a character.

The capture's joints are mapped automatically (names and hierarchy; ``--map`` for a preset or
JSON map) and the motion is carried over by segment directions, with planted feet kept on the
ground (``docs/retargeting.md``). The target is the H-Anim adult at the capture's stature by
default, ``--figure child``, a given ``--stature``, or ``--target FILE`` (a URDF robot such as
the Unitree H1, an MJCF humanoid, any humanoid BVH/glTF character). OUT is any format manikin
writes (``.bvh .x3d .x3dv .wrl .gltf .glb``; a Z-up robot is turned to +Y up for viewing);
for a robot, ``<OUT stem>.joints.csv`` and ``.joints.npy`` hold its joint trajectories in its
own joint order (radians; CSV with a ``time`` column and one per joint).
"""

from __future__ import annotations

import sys

from . import _args


def add_parser(subparsers) -> None:
    p = subparsers.add_parser(
        "retarget", help="retarget a capture onto a humanoid, a robot (URDF/MJCF) or a character",
        description=__doc__.split("\n\n", 1)[1] if __doc__ else None)
    p.add_argument("input", metavar="IN", help="the capture (.bvh .gltf .glb .x3d ...)")
    p.add_argument("output", metavar="OUT", help="output file (.bvh .x3d .x3dv .wrl .gltf .glb)")
    p.add_argument("--figure", choices=("adult", "child"), default="adult",
                   help="H-Anim figure to retarget onto (default adult)")
    p.add_argument("--stature", type=_args.positive, default=None,
                   help="stature of the figure in metres (default: the capture's for the "
                        "adult, 1.15 m for the child)")
    p.add_argument("--target", default=None, metavar="FILE",
                   help="retarget onto this skeleton instead: .urdf, .xml (MJCF), .bvh, .gltf")
    p.add_argument("--proportions", choices=("target", "capture"), default="target",
                   help="the figure's own bone lengths (default) or the capture's")
    p.add_argument("--keep", choices=("hands",), action="append", default=None,
                   help="also hold the wrists at the capture's world positions")
    p.add_argument("--map", default=None, metavar="FILE",
                   help="the capture's joint-name map: a JSON file or a preset (cmu, cmu-max, "
                        "lafan1, mixamo); default automatic")
    p.add_argument("--scale", type=_args.positive, default=None,
                   help="metres per capture unit (default: estimated from its size)")
    p.add_argument("--up", choices=("Y", "Z", "X", "y", "z", "x"), default=None,
                   help="the capture's up axis (default: from the motion)")
    p.add_argument("--limits", choices=("on", "off"), default=None,
                   help="hold the target's joint limits (default: on for robots and "
                        "characters, off for the H-Anim figures)")
    p.add_argument("--no-contacts", action="store_true", help="do not pin planted feet")
    p.add_argument("--show-map", action="store_true",
                   help="print which capture joint drives which target joint")
    p.add_argument("-q", "--quiet", action="store_true", help="print nothing on success")
    p.set_defaults(func=run)


def run(args) -> int:
    from pathlib import Path

    import numpy as np

    from ..errors import ManikinError
    from ..io.formats import change_up, load, save, to_motion
    from ..retarget import retarget

    src, out = Path(args.input), Path(args.output)
    if not src.exists():
        raise ManikinError(f"{args.input}: no such file")
    _args.check_output(src, out, args.input)
    if args.target is not None and (args.stature is not None or args.figure != "adult"):
        raise ManikinError("--figure and --stature choose an H-Anim figure; not with --target")
    motion = to_motion(load(src))
    target = args.target if args.target is not None else args.figure
    limits = None if args.limits is None else args.limits == "on"
    r = retarget(motion, target, name_map=args.map, scale=args.scale, up=args.up,
                 stature=args.stature, proportions=args.proportions, keep=tuple(args.keep or ()),
                 contacts=not args.no_contacts, limits=limits)
    if args.show_map:
        from ._showmap import format_map

        print(format_map(r.source_map, r.target_label, r.map_table()))
    m = r.motion
    up = str(r.skeleton.metadata.get("up", "Y")).upper()
    save(change_up(m, up) if up != "Y" else m, out)
    written = [out.name]
    if r.joint_names and not r.skeleton.metadata.get("model") == "humanoid":
        stem = out.with_suffix("")
        np.save(f"{stem}.joints.npy", r.configuration)
        t = np.arange(m.n_frames) * m.frame_time
        header = ",".join(("time",) + r.joint_names)
        np.savetxt(f"{stem}.joints.csv", np.column_stack([t, r.configuration]), delimiter=",",
                   header=header, comments="", fmt="%.9g")
        written += [f"{stem.name}.joints.npy", f"{stem.name}.joints.csv"]
    if not args.quiet:
        print(f"{src} -> {', '.join(written)}: {m.n_frames} frames onto {r.target_label}, "
              f"leg ratio {r.ratio:.3f}, {int(sum(c.sum() for c in r.contacts.values()))} "
              f"foot-contact frames", file=sys.stderr)
    return 0
